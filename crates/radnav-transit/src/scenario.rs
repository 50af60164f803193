//! Transit-pass scenarios (TOML) and the built-in presets (SPEC B.5–B.7).
//!
//! A scenario fixes the radar (beam pattern and width, beam offsets), the pass (slant
//! range, radial velocity, picture-plane track, time window), the signal (SNR, sampling
//! rate) and the processing (threshold, filters, sequential test). Unknown keys are
//! errors; parse errors name the key and the line (from the `toml` parser).
//!
//! The preset `paper` is `scenarios/transit-paper.toml`, embedded at build time; its
//! comments document every choice.
//!
//! A scenario has either a `[pass]` section (SPEC B.1's straight picture-plane track) or
//! an `[orbit]` section (a TLE/OMM element set over a site, [`crate::orbit`]). For an orbit
//! the element file is read (relative to the scenario file, see [`Scenario::from_file`]),
//! the pass found and the radio axis pointed when the scenario is loaded; the scenario's
//! `pass` then holds the tangent straight track at the pointing time (the straight-line
//! approximation of the pass: what the processing assumes), and `orbit` what the
//! simulation uses. The presets `iss` and `debris` are `scenarios/transit-iss.toml` and
//! `scenarios/transit-debris.toml` with their element files embedded.

use serde::Deserialize;
use std::path::Path;

use crate::echo::{BeamPattern, EchoModel, Illumination};
use crate::geometry::{BeamOffsets, PlaneVector};
use crate::orbit::{
    parse_element_sets, select, ElementSet, OrbitTrack, PassSearch, PassWindow, Pointing,
};
use crate::pass::tangent_track;
use crate::signal_error::{finite, invalid, positive, SignalError};
use crate::topocentric::Site;

/// The text of the preset `paper`.
pub const PAPER_TOML: &str = include_str!("../../../scenarios/transit-paper.toml");
/// The text of the preset `iss` (an ISS pass over a site; SPEC B.5 orbit pass).
pub const ISS_TOML: &str = include_str!("../../../scenarios/transit-iss.toml");
/// The text of the preset `debris` (a debris object rising through 30°).
pub const DEBRIS_TOML: &str = include_str!("../../../scenarios/transit-debris.toml");

/// Element files embedded for the presets, by their path relative to `scenarios/`.
pub const EMBEDDED_ELEMENTS: [(&str, &str); 3] = [
    (
        "elements/iss-2008.tle",
        include_str!("../../../scenarios/elements/iss-2008.tle"),
    ),
    (
        "elements/iss-2008.omm.json",
        include_str!("../../../scenarios/elements/iss-2008.omm.json"),
    ),
    (
        "elements/vallado-leo.tle",
        include_str!("../../../scenarios/elements/vallado-leo.tle"),
    ),
];

/// The speed of light, m/s: the bound of every speed in a scenario.
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;
/// The largest slant range, m (1e9 m, beyond the Moon).
pub const MAX_SLANT_RANGE_M: f64 = 1e9;
/// The largest full half-power beam width, degrees (the picture plane is a small-angle
/// model).
pub const MAX_BEAM_WIDTH_DEG: f64 = 90.0;
/// The largest SNR (amplitude over noise σ: 120 dB).
pub const MAX_SNR: f64 = 1e6;
/// The noise σ lies in [1e-100, 1e100], so that squared amplitudes stay finite.
pub const NOISE_SIGMA_RANGE: (f64, f64) = (1e-100, 1e100);
/// The largest process-noise density q, in σ²/s³.
pub const MAX_Q: f64 = 1e12;
/// The longest pass search, minutes (30 days).
pub const MAX_SEARCH_SPAN_MIN: f64 = 43_200.0;
/// The site height lies in [−11 km, 100 km].
pub const SITE_HEIGHT_RANGE_M: (f64, f64) = (-11_000.0, 100_000.0);

/// Names of the built-in presets.
pub const PRESETS: [&str; 3] = ["paper", "iss", "debris"];

/// Beam pattern family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum PatternKind {
    /// exp(−2·ln2·(θ/θ_3dB)²).
    #[default]
    Gaussian,
    /// 2·J₁(u)/u.
    Airy,
}

/// `[beams]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamsSection {
    /// Receive pattern family.
    #[serde(default)]
    pub pattern: PatternKind,
    /// Full half-power width of each receive beam, degrees.
    pub theta_3db_deg: f64,
    /// Beam-centre offset a along OY in the picture plane, m.
    pub a_m: f64,
    /// Beam-centre offset b along OX in the picture plane, m.
    pub b_m: f64,
    /// Transmit pattern: absent for even illumination.
    #[serde(default)]
    pub transmit_theta_3db_deg: Option<f64>,
    /// Transmit pattern family (with `transmit_theta_3db_deg`).
    #[serde(default)]
    pub transmit_pattern: PatternKind,
}

/// Reads an element file named as in the scenario: (text, name for errors), or a message.
pub type ElementReader<'a> = dyn Fn(&str) -> Result<(String, String), String> + 'a;

fn read_file(p: &Path) -> Result<(String, String), String> {
    std::fs::read_to_string(p)
        .map(|t| (t, p.display().to_string()))
        .map_err(|e| format!("cannot read {}: {e}", p.display()))
}

/// `[pass]`: a straight picture-plane track.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassSection {
    /// Slant range D of the picture plane at t = 0, m.
    pub slant_range_m: f64,
    /// Radial velocity V_D (range rate, positive receding), m/s.
    #[serde(default)]
    pub radial_velocity_mps: f64,
    /// Picture-plane velocity l along OX, m/s.
    pub l_mps: f64,
    /// Picture-plane velocity m along OY, m/s.
    pub m_mps: f64,
    /// Track point X0 at t = 0, m.
    pub x0_m: f64,
    /// Track point Y0 at t = 0, m.
    pub y0_m: f64,
    /// Start of the recording, s.
    pub t_start_s: f64,
    /// End of the recording, s.
    pub t_end_s: f64,
    /// 1-σ noise of the measured slant range, m.
    #[serde(default)]
    pub sigma_range_m: f64,
    /// 1-σ noise of the measured radial velocity, m/s.
    #[serde(default)]
    pub sigma_radial_velocity_mps: f64,
}

/// Which point of an orbit pass the radio axis is pointed at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum PointingKind {
    /// The closest approach of the first pass culminating above `min_peak_elevation_deg`.
    #[default]
    Closest,
    /// The object's position at `pointing_time_min`.
    Time,
    /// The instant that pass rises through `pointing_elevation_deg`.
    Elevation,
}

/// `[orbit]`: a pass from a real orbit over a site (instead of `[pass]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitSection {
    /// TLE (2- or 3-line) or OMM JSON file, relative to the scenario file.
    pub elements_file: String,
    /// Object name or NORAD number (required when the file holds several sets).
    #[serde(default)]
    pub object: Option<String>,
    /// Site WGS84 latitude, degrees.
    pub latitude_deg: f64,
    /// Site longitude, degrees east.
    pub longitude_deg: f64,
    /// Site height above the ellipsoid, m.
    #[serde(default)]
    pub height_m: f64,
    /// Where the radio axis points.
    #[serde(default)]
    pub pointing: PointingKind,
    /// With `pointing = "time"`: minutes after the element set's epoch.
    #[serde(default)]
    pub pointing_time_min: Option<f64>,
    /// With `pointing = "elevation"`: the rising elevation, degrees.
    #[serde(default)]
    pub pointing_elevation_deg: Option<f64>,
    /// Pass search start, minutes after the epoch.
    #[serde(default)]
    pub search_start_min: f64,
    /// Pass search length, minutes.
    #[serde(default = "one_day_min")]
    pub search_span_min: f64,
    /// Least culmination elevation of an accepted pass, degrees.
    #[serde(default = "ten")]
    pub min_peak_elevation_deg: f64,
    /// UT1 − UTC for the Earth's rotation angle, s (IERS Bulletin A's DUT1; 0 takes
    /// UT1 = UTC).
    #[serde(default)]
    pub ut1_minus_utc_s: f64,
    /// Picture-plane point (X0, Y0) of the object at the pointing time, m.
    #[serde(default)]
    pub offset_x_m: f64,
    /// See `offset_x_m`.
    #[serde(default)]
    pub offset_y_m: f64,
    /// Start of the recording, s from the pointing time.
    pub t_start_s: f64,
    /// End of the recording, s from the pointing time.
    pub t_end_s: f64,
    /// 1-σ noise of the measured slant range, m.
    #[serde(default)]
    pub sigma_range_m: f64,
    /// 1-σ noise of the measured radial velocity, m/s.
    #[serde(default)]
    pub sigma_radial_velocity_mps: f64,
}

fn one_day_min() -> f64 {
    1440.0
}
fn ten() -> f64 {
    10.0
}

/// A resolved `[orbit]`: the section, its element set and the pointing found.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitScenario {
    /// The section as written.
    pub section: OrbitSection,
    /// The element set selected.
    pub elements: ElementSet,
    /// Pointing instant, minutes after the epoch.
    pub pointing_min: f64,
    /// The pass found (None when pointing at a given time).
    pub pass: Option<PassWindow>,
}

impl OrbitScenario {
    /// The site.
    pub fn site(&self) -> Site {
        Site {
            latitude_deg: self.section.latitude_deg,
            longitude_deg: self.section.longitude_deg,
            height_m: self.section.height_m,
        }
    }

    /// The radar looking at the pass (axis pointed as resolved).
    pub fn track(&self) -> Result<OrbitTrack, SignalError> {
        OrbitTrack::at_time(
            self.elements.clone(),
            self.site(),
            self.pointing_min,
            self.pass,
            [self.section.offset_x_m, self.section.offset_y_m],
        )
        .map_err(|e| invalid("orbit", e.to_string()))
    }

    fn resolve(
        section: OrbitSection,
        source_name: &str,
        read: &ElementReader<'_>,
    ) -> Result<(Self, OrbitTrack), SignalError> {
        let o = &section;
        for (k, v) in [
            ("orbit.latitude_deg", o.latitude_deg),
            ("orbit.longitude_deg", o.longitude_deg),
            ("orbit.height_m", o.height_m),
            ("orbit.search_start_min", o.search_start_min),
            ("orbit.min_peak_elevation_deg", o.min_peak_elevation_deg),
            ("orbit.offset_x_m", o.offset_x_m),
            ("orbit.offset_y_m", o.offset_y_m),
            ("orbit.t_start_s", o.t_start_s),
            ("orbit.t_end_s", o.t_end_s),
        ] {
            finite(k, v)?;
        }
        positive("orbit.search_span_min", o.search_span_min)?;
        if o.search_span_min > MAX_SEARCH_SPAN_MIN {
            return Err(invalid(
                "orbit.search_span_min",
                format!(
                    "at most {MAX_SEARCH_SPAN_MIN} min (30 days; the search steps every 15 s), got {}",
                    o.search_span_min
                ),
            ));
        }
        if !(-360.0..=360.0).contains(&o.longitude_deg) {
            return Err(invalid(
                "orbit.longitude_deg",
                format!("must lie in [-360, 360], got {}", o.longitude_deg),
            ));
        }
        if !(SITE_HEIGHT_RANGE_M.0..=SITE_HEIGHT_RANGE_M.1).contains(&o.height_m) {
            return Err(invalid(
                "orbit.height_m",
                format!(
                    "must lie in [{}, {}] m, got {}",
                    SITE_HEIGHT_RANGE_M.0, SITE_HEIGHT_RANGE_M.1, o.height_m
                ),
            ));
        }
        if !(-90.0..=90.0).contains(&o.min_peak_elevation_deg) {
            return Err(invalid(
                "orbit.min_peak_elevation_deg",
                format!("must lie in [-90, 90], got {}", o.min_peak_elevation_deg),
            ));
        }
        if !(-90.0..=90.0).contains(&o.latitude_deg) {
            return Err(invalid(
                "orbit.latitude_deg",
                format!("must lie in [-90, 90], got {}", o.latitude_deg),
            ));
        }
        let pointing = match (o.pointing, o.pointing_time_min, o.pointing_elevation_deg) {
            (PointingKind::Closest, None, None) => Pointing::Closest,
            (PointingKind::Time, Some(m), None) => Pointing::Time {
                minutes: finite("orbit.pointing_time_min", m)?,
            },
            (PointingKind::Elevation, None, Some(e)) => Pointing::Elevation {
                elevation_deg: finite("orbit.pointing_elevation_deg", e)?,
            },
            (kind, _, _) => {
                return Err(invalid(
                    "orbit.pointing",
                    format!(
                        "{kind:?} pointing: give pointing_time_min only with pointing = \"time\" (and then it is required), pointing_elevation_deg only with pointing = \"elevation\" (likewise)"
                    ),
                ))
            }
        };
        let (text, file_name) = read(&o.elements_file).map_err(|e| SignalError::Scenario {
            source_name: source_name.to_string(),
            message: format!("orbit.elements_file {:?}: {e}", o.elements_file),
        })?;
        let scen_err = |e: crate::orbit::OrbitError| SignalError::Scenario {
            source_name: source_name.to_string(),
            message: format!("orbit: {e}"),
        };
        let sets = parse_element_sets(&text, &file_name).map_err(scen_err)?;
        let set = select(sets, o.object.as_deref(), &file_name)
            .map_err(scen_err)?
            .with_ut1_minus_utc(o.ut1_minus_utc_s)
            .map_err(|e| match e {
                crate::orbit::OrbitError::Invalid { reason, .. } => {
                    invalid("orbit.ut1_minus_utc_s", reason)
                }
                e => scen_err(e),
            })?;
        let site = Site {
            latitude_deg: o.latitude_deg,
            longitude_deg: o.longitude_deg,
            height_m: o.height_m,
        };
        let search = PassSearch {
            start_min: o.search_start_min,
            span_min: o.search_span_min,
            min_peak_elevation_deg: o.min_peak_elevation_deg,
        };
        let track = OrbitTrack::new(
            set.clone(),
            site,
            pointing,
            &search,
            [o.offset_x_m, o.offset_y_m],
        )
        .map_err(scen_err)?;
        let r = Self {
            pointing_min: track.pointing_min,
            pass: track.pass,
            section,
            elements: set,
        };
        Ok((r, track))
    }
}

/// `[signal]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalSection {
    /// Peak amplitude over the noise σ per quadrature component.
    pub snr: f64,
    /// Sampling rate f_s, Hz.
    pub sample_rate_hz: f64,
    /// Noise σ per quadrature component, signal units (amplitude A = snr·σ).
    #[serde(default = "one")]
    pub noise_sigma: f64,
}

fn one() -> f64 {
    1.0
}

/// `[processing]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessingSection {
    /// Threshold as a fraction of the largest peak over the three channels.
    pub threshold: f64,
    /// Hysteresis half-band in units of the processed signal's noise σ.
    pub hysteresis_sigmas: f64,
    /// Narrow-band filter's q in units of σ²/s³ (σ² the measurement noise variance).
    pub q_narrow: f64,
    /// Wide-band filter's q in units of σ²/s³.
    pub q_wide: f64,
    /// Wald's α = P(output wide | narrow model true).
    pub alpha: f64,
    /// Wald's β = P(output narrow | wide model true).
    pub beta: f64,
    /// IMM: probability per sample of switching model.
    pub imm_switch_prob: f64,
}

/// A whole scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// A name for reports.
    pub name: String,
    /// The radar's beams.
    pub beams: BeamsSection,
    /// The pass: as written, or for an orbit scenario its tangent straight track at the
    /// pointing time (derived).
    pub pass: PassSection,
    /// The orbit, when the scenario has an `[orbit]` section.
    pub orbit: Option<OrbitScenario>,
    /// The signal.
    pub signal: SignalSection,
    /// The processing.
    pub processing: ProcessingSection,
}

/// The file layout: `[pass]` or `[orbit]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(default)]
    name: String,
    beams: BeamsSection,
    #[serde(default)]
    pass: Option<PassSection>,
    #[serde(default)]
    orbit: Option<OrbitSection>,
    signal: SignalSection,
    processing: ProcessingSection,
}

/// The 1-based line of the dotted key `path` (`pass.l_mps`) in a scenario's text.
fn line_of_key(text: &str, path: &str) -> Option<usize> {
    let mut table = String::new();
    for (i, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if l.starts_with('#') || l.is_empty() {
            continue;
        }
        if l.starts_with('[') {
            if let Some(end) = l.find(']') {
                table = l[1..end].trim().to_string();
            }
            continue;
        }
        if let Some(eq) = l.find('=') {
            let key = l[..eq].trim();
            if !table.is_empty() && format!("{table}.{key}") == path {
                return Some(i + 1);
            }
        }
    }
    None
}

/// A value error of a scenario file, with the file's name and the key's line (keys
/// derived from an `[orbit]` have no line).
fn locate(e: SignalError, text: &str, source_name: &str) -> SignalError {
    match e {
        SignalError::Invalid { what, reason } => SignalError::Scenario {
            source_name: source_name.to_string(),
            message: match line_of_key(text, &what) {
                Some(n) => format!("line {n}: {what}: {reason}"),
                None => format!("{what}: {reason}"),
            },
        },
        other => other,
    }
}

impl Scenario {
    /// Parse and check a scenario; `source_name` names it in errors. An `[orbit]`'s
    /// element file is read relative to the current directory (see [`Self::from_file`]).
    pub fn from_toml(text: &str, source_name: &str) -> Result<Self, SignalError> {
        Self::from_toml_with(text, source_name, &|p| read_file(Path::new(p)))
    }

    /// Read and check a scenario file; an `[orbit]`'s element file is relative to it.
    pub fn from_file(path: &Path) -> Result<Self, SignalError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SignalError::Scenario {
            source_name: name.clone(),
            message: format!("cannot read: {e}"),
        })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml_with(&text, &name, &|p| read_file(&dir.join(p)))
    }

    /// Parse and check a scenario, reading element files with `read` (path as written →
    /// (text, name for errors), or a message).
    pub fn from_toml_with(
        text: &str,
        source_name: &str,
        read: &ElementReader<'_>,
    ) -> Result<Self, SignalError> {
        let f: ScenarioFile = toml::from_str(text).map_err(|e| SignalError::Scenario {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })?;
        let (pass, orbit) = match (f.pass, f.orbit) {
            (Some(p), None) => (p, None),
            (None, Some(o)) => {
                let (o, track) = OrbitScenario::resolve(o, source_name, read)
                    .map_err(|e| locate(e, text, source_name))?;
                let (point, vel, d, vd) = tangent_track(&track)?;
                let sec = &o.section;
                let p = PassSection {
                    slant_range_m: d,
                    radial_velocity_mps: vd,
                    l_mps: vel[0],
                    m_mps: vel[1],
                    x0_m: point[0],
                    y0_m: point[1],
                    t_start_s: sec.t_start_s,
                    t_end_s: sec.t_end_s,
                    sigma_range_m: sec.sigma_range_m,
                    sigma_radial_velocity_mps: sec.sigma_radial_velocity_mps,
                };
                (p, Some(o))
            }
            (Some(_), Some(_)) => {
                return Err(SignalError::Scenario {
                    source_name: source_name.to_string(),
                    message: "give either [pass] (a straight track) or [orbit], not both".into(),
                })
            }
            (None, None) => {
                return Err(SignalError::Scenario {
                    source_name: source_name.to_string(),
                    message: "missing [pass] (a straight track) or [orbit] (a real orbit)".into(),
                })
            }
        };
        let s = Scenario {
            name: f.name,
            beams: f.beams,
            pass,
            orbit,
            signal: f.signal,
            processing: f.processing,
        };
        s.validate().map_err(|e| locate(e, text, source_name))?;
        Ok(s)
    }

    /// A built-in preset by name.
    pub fn preset(name: &str) -> Result<Self, SignalError> {
        let embedded = |p: &str| {
            EMBEDDED_ELEMENTS
                .iter()
                .find(|(k, _)| *k == p)
                .map(|(k, v)| (v.to_string(), format!("scenarios/{k}")))
                .ok_or_else(|| format!("no embedded element file {p:?}"))
        };
        match name {
            "paper" => Self::from_toml(PAPER_TOML, "preset paper"),
            "iss" => Self::from_toml_with(ISS_TOML, "preset iss", &embedded),
            "debris" => Self::from_toml_with(DEBRIS_TOML, "preset debris", &embedded),
            _ => Err(invalid(
                "preset",
                format!("unknown preset {name:?}; known: {}", PRESETS.join(", ")),
            )),
        }
    }

    /// Check every value's domain; errors name the key.
    pub fn validate(&self) -> Result<(), SignalError> {
        let b = &self.beams;
        positive("beams.theta_3db_deg", b.theta_3db_deg)?;
        for (k, w) in [
            ("beams.theta_3db_deg", Some(b.theta_3db_deg)),
            ("beams.transmit_theta_3db_deg", b.transmit_theta_3db_deg),
        ] {
            if let Some(w) = w.filter(|w| *w > MAX_BEAM_WIDTH_DEG) {
                return Err(invalid(
                    k,
                    format!("at most {MAX_BEAM_WIDTH_DEG}° (the picture plane is a small-angle model), got {w}"),
                ));
            }
        }
        positive("beams.a_m", b.a_m)?;
        positive("beams.b_m", b.b_m)?;
        if let Some(t) = b.transmit_theta_3db_deg {
            positive("beams.transmit_theta_3db_deg", t)?;
        }
        let p = &self.pass;
        positive("pass.slant_range_m", p.slant_range_m)?;
        for (k, v) in [
            ("pass.radial_velocity_mps", p.radial_velocity_mps),
            ("pass.l_mps", p.l_mps),
            ("pass.m_mps", p.m_mps),
            ("pass.x0_m", p.x0_m),
            ("pass.y0_m", p.y0_m),
            ("pass.t_start_s", p.t_start_s),
            ("pass.t_end_s", p.t_end_s),
        ] {
            finite(k, v)?;
        }
        if p.l_mps == 0.0 && p.m_mps == 0.0 {
            return Err(invalid("pass.l_mps", "l and m are both zero: no track"));
        }
        if p.slant_range_m > MAX_SLANT_RANGE_M {
            return Err(invalid(
                "pass.slant_range_m",
                format!("at most {MAX_SLANT_RANGE_M:e} m, got {:e}", p.slant_range_m),
            ));
        }
        // Speeds below the speed of light: the picture-plane speed, each component and
        // the radial velocity.
        for (k, v) in [
            ("pass.l_mps", p.l_mps),
            ("pass.m_mps", p.m_mps),
            ("pass.radial_velocity_mps", p.radial_velocity_mps),
            (
                "pass.sigma_radial_velocity_mps",
                p.sigma_radial_velocity_mps,
            ),
        ] {
            if v.abs() >= SPEED_OF_LIGHT_MPS {
                return Err(invalid(
                    k,
                    format!("must be below the speed of light ({SPEED_OF_LIGHT_MPS} m/s) in magnitude, got {v:e}"),
                ));
            }
        }
        let speed = p.l_mps.hypot(p.m_mps);
        if speed >= SPEED_OF_LIGHT_MPS {
            return Err(invalid(
                "pass.l_mps",
                format!("the picture-plane speed hypot(l_mps, m_mps) = {speed:e} m/s must be below the speed of light"),
            ));
        }
        // Picture-plane offsets are small angles: at most the slant range.
        for (k, v) in [
            ("pass.x0_m", p.x0_m),
            ("pass.y0_m", p.y0_m),
            ("beams.a_m", b.a_m),
            ("beams.b_m", b.b_m),
            ("pass.sigma_range_m", p.sigma_range_m),
        ] {
            if v.abs() > p.slant_range_m {
                return Err(invalid(
                    k,
                    format!(
                        "{v:e} m exceeds the slant range pass.slant_range_m = {:e} m (picture-plane offsets are small angles)",
                        p.slant_range_m
                    ),
                ));
            }
        }
        if p.t_end_s <= p.t_start_s {
            return Err(invalid(
                "pass.t_end_s",
                format!(
                    "must exceed pass.t_start_s = {}, got {}",
                    p.t_start_s, p.t_end_s
                ),
            ));
        }
        for (k, v) in [
            ("pass.sigma_range_m", p.sigma_range_m),
            (
                "pass.sigma_radial_velocity_mps",
                p.sigma_radial_velocity_mps,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(k, format!("must be finite and >= 0, got {v}")));
            }
        }
        let s = &self.signal;
        positive("signal.snr", s.snr)?;
        positive("signal.sample_rate_hz", s.sample_rate_hz)?;
        positive("signal.noise_sigma", s.noise_sigma)?;
        if s.snr > MAX_SNR {
            return Err(invalid(
                "signal.snr",
                format!("at most {MAX_SNR:e} (120 dB), got {:e}", s.snr),
            ));
        }
        if !(NOISE_SIGMA_RANGE.0..=NOISE_SIGMA_RANGE.1).contains(&s.noise_sigma) {
            return Err(invalid(
                "signal.noise_sigma",
                format!(
                    "must lie in [{:e}, {:e}] (squared amplitudes stay finite), got {:e}",
                    NOISE_SIGMA_RANGE.0, NOISE_SIGMA_RANGE.1, s.noise_sigma
                ),
            ));
        }
        let n = (p.t_end_s - p.t_start_s) * s.sample_rate_hz;
        if !(2.0..=5.0e7).contains(&n) {
            return Err(invalid(
                "signal.sample_rate_hz",
                format!("the window gives {n:.0} samples per channel; need 2 ..= 5e7"),
            ));
        }
        let q = &self.processing;
        if !(q.threshold > 0.0 && q.threshold < 1.0) {
            return Err(invalid(
                "processing.threshold",
                format!("must lie in (0, 1), got {}", q.threshold),
            ));
        }
        if !(q.hysteresis_sigmas.is_finite() && q.hysteresis_sigmas >= 0.0) {
            return Err(invalid(
                "processing.hysteresis_sigmas",
                format!("must be finite and >= 0, got {}", q.hysteresis_sigmas),
            ));
        }
        positive("processing.q_narrow", q.q_narrow)?;
        positive("processing.q_wide", q.q_wide)?;
        if q.q_wide > MAX_Q {
            return Err(invalid(
                "processing.q_wide",
                format!("at most {MAX_Q:e} σ²/s³, got {:e}", q.q_wide),
            ));
        }
        if q.q_narrow >= q.q_wide {
            return Err(invalid(
                "processing.q_narrow",
                format!(
                    "must be below processing.q_wide: the narrow filter has the smaller process noise (got q_narrow = {}, q_wide = {})",
                    q.q_narrow, q.q_wide
                ),
            ));
        }
        for (k, v) in [("processing.alpha", q.alpha), ("processing.beta", q.beta)] {
            if !(v > 0.0 && v < 0.5) {
                return Err(invalid(k, format!("must lie in (0, 0.5), got {v}")));
            }
        }
        if !(q.imm_switch_prob > 0.0 && q.imm_switch_prob < 1.0) {
            return Err(invalid(
                "processing.imm_switch_prob",
                format!("must lie in (0, 1), got {}", q.imm_switch_prob),
            ));
        }
        // What the run builds from the values must exist too: an accepted scenario always
        // has its beam offsets and echo model.
        self.offsets()?;
        self.echo_model()?;
        Ok(())
    }

    /// The beam offsets (a, b).
    pub fn offsets(&self) -> Result<BeamOffsets, SignalError> {
        Ok(BeamOffsets::new(self.beams.a_m, self.beams.b_m)?)
    }

    /// The echo model of the scenario.
    pub fn echo_model(&self) -> Result<EchoModel, SignalError> {
        let pattern = |kind: PatternKind, deg: f64| match kind {
            PatternKind::Gaussian => BeamPattern::gaussian(deg.to_radians()),
            PatternKind::Airy => BeamPattern::airy(deg.to_radians()),
        };
        let receive = pattern(self.beams.pattern, self.beams.theta_3db_deg)?;
        let transmit = match self.beams.transmit_theta_3db_deg {
            None => Illumination::Even,
            Some(t) => Illumination::Pattern(pattern(self.beams.transmit_pattern, t)?),
        };
        EchoModel::new(receive, transmit, self.signal.snr, self.signal.noise_sigma)
    }

    /// Track velocity (l, m).
    pub fn velocity_mps(&self) -> PlaneVector {
        PlaneVector::new(self.pass.l_mps, self.pass.m_mps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_preset_parses_and_validates() {
        let s = Scenario::preset("paper").unwrap();
        assert_eq!(s.name, "paper");
        assert!(s.echo_model().is_ok());
        assert!(Scenario::preset("nope").is_err());
    }

    #[test]
    fn errors_name_key_and_line() {
        let bad = PAPER_TOML.replacen("snr =", "snrr =", 1);
        let e = Scenario::from_toml(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("snrr") && e.contains("line"), "{e}");
        let bad = PAPER_TOML.replacen("theta_3db_deg =", "theta_3db_deg = \"wide\" #", 1);
        let e = Scenario::from_toml(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("line") && e.contains("x.toml"), "{e}");
        let mut s = Scenario::preset("paper").unwrap();
        s.signal.snr = -1.0;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("signal.snr"), "{e}");
    }

    /// Absurd velocities and geometry, an inverted filter pair and an unbounded pass
    /// search are refused with the file, the key's line and the key.
    #[test]
    fn degenerate_values_are_refused_naming_the_key() {
        for (from, to, want) in [
            (
                "l_mps = 6000.0",
                "l_mps = 1e300",
                "line 24: pass.l_mps: must be below the speed of light",
            ),
            (
                "m_mps = 2000.0",
                "m_mps = 3e8",
                "line 25: pass.m_mps: must be below",
            ),
            (
                "radial_velocity_mps = 0.0",
                "radial_velocity_mps = -3e8",
                "line 23: pass.radial_velocity_mps: must be below",
            ),
            (
                "slant_range_m = 1.0e6",
                "slant_range_m = 1e300",
                "line 22: pass.slant_range_m: at most 1e9 m",
            ),
            (
                "y0_m = 1000.0",
                "y0_m = 1e300",
                "line 27: pass.y0_m: 1e300 m exceeds the slant range",
            ),
            (
                "\nq_narrow = 0.3",
                "\nq_narrow = 2000.0",
                "line 54: processing.q_narrow: must be below processing.q_wide",
            ),
            (
                "q_wide = 1000.0",
                "q_wide = 0.3",
                "processing.q_narrow: must be below processing.q_wide",
            ),
            (
                "q_wide = 1000.0",
                "q_wide = 1e300",
                "line 55: processing.q_wide: at most 1e12",
            ),
            ("snr = 14.0", "snr = 1e300", "signal.snr: at most 1e6"),
            (
                "noise_sigma = 1.0",
                "noise_sigma = 1e300",
                "signal.noise_sigma: must lie in",
            ),
            (
                "theta_3db_deg = 1.0",
                "theta_3db_deg = 1e300",
                "line 10: beams.theta_3db_deg: at most 90",
            ),
        ] {
            assert!(PAPER_TOML.contains(from), "{from}");
            let bad = PAPER_TOML.replacen(from, to, 1);
            let e = Scenario::from_toml(&bad, "x.toml")
                .expect_err(to)
                .to_string();
            assert!(e.starts_with("scenario x.toml: "), "{e}");
            assert!(e.contains(want), "{to}: {e}");
        }
        let mut s = Scenario::preset("paper").unwrap();
        (s.pass.l_mps, s.pass.m_mps) = (2.2e8, 2.2e8);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("pass.l_mps: the picture-plane speed"), "{e}");
        let tle = EMBEDDED_ELEMENTS[0].1;
        let ok = |_: &str| Ok((tle.to_string(), "iss.tle".to_string()));
        let bad = ISS_TOML.replace("search_span_min = 1440.0", "search_span_min = 1e300");
        let e = Scenario::from_toml_with(&bad, "x.toml", &ok)
            .unwrap_err()
            .to_string();
        assert!(e.contains("orbit.search_span_min: at most 43200"), "{e}");
    }

    #[test]
    fn orbit_presets_resolve_and_derive_the_tangent_track() {
        for name in ["iss", "debris"] {
            let s = Scenario::preset(name).unwrap();
            let o = s.orbit.as_ref().unwrap();
            assert!(o.pass.is_some(), "{name}");
            assert!(s.pass.l_mps.hypot(s.pass.m_mps) > 4000.0, "{name}");
            assert!(
                s.pass.slant_range_m > 3.0e5 && s.pass.slant_range_m < 1.0e6,
                "{name}"
            );
        }
        // From the file: the element file is relative to the scenario file.
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/transit-iss.toml");
        let f = Scenario::from_file(&path).unwrap();
        assert_eq!(f, Scenario::preset("iss").unwrap().with_source_of(&f));
    }

    impl Scenario {
        /// The preset with the element source names of `other` (paths differ).
        fn with_source_of(mut self, other: &Scenario) -> Scenario {
            if let (Some(a), Some(b)) = (self.orbit.as_mut(), other.orbit.as_ref()) {
                a.elements.source = b.elements.source.clone();
            }
            self
        }
    }

    #[test]
    fn orbit_scenario_errors_name_file_line_and_key() {
        let tle = EMBEDDED_ELEMENTS[0].1;
        let corrupt = tle.replace("15.72125391563537", "15.72125391563538");
        let read = |_: &str| Ok((corrupt.clone(), "iss-bad.tle".to_string()));
        let e = Scenario::from_toml_with(ISS_TOML, "x.toml", &read)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.toml") && e.contains("iss-bad.tle: line 3") && e.contains("checksum"),
            "{e}"
        );
        let missing = |p: &str| Err(format!("cannot read {p}"));
        let e = Scenario::from_toml_with(ISS_TOML, "x.toml", &missing)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("orbit.elements_file") && e.contains("iss-2008.tle"),
            "{e}"
        );
        let ok = |_: &str| Ok((tle.to_string(), "iss.tle".to_string()));
        let bad = ISS_TOML.replace("pointing = \"closest\"", "pointing = \"time\"");
        let e = Scenario::from_toml_with(&bad, "x.toml", &ok)
            .unwrap_err()
            .to_string();
        assert!(e.contains("orbit.pointing"), "{e}");
        let bad = ISS_TOML.replace("latitude_deg = 50.0", "latitude_deg = 95.0");
        let e = Scenario::from_toml_with(&bad, "x.toml", &ok)
            .unwrap_err()
            .to_string();
        assert!(e.contains("orbit.latitude_deg"), "{e}");
        let bad = ISS_TOML.replace(
            "min_peak_elevation_deg = 20.0",
            "min_peak_elevation_deg = 89.5",
        );
        let e = Scenario::from_toml_with(&bad, "x.toml", &ok)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no pass"), "{e}");
        let both = format!(
            "{PAPER_TOML}\n{}",
            &ISS_TOML[ISS_TOML.find("[orbit]").unwrap()..ISS_TOML.find("[signal]").unwrap()]
        );
        let e = Scenario::from_toml_with(&both, "x.toml", &ok)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not both"), "{e}");
        let neither = PAPER_TOML.replace("[pass]", "[passs]");
        assert!(Scenario::from_toml(&neither, "x.toml").is_err());
    }
}
