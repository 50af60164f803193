//! The parameters of a transit pass (SPEC B.5–B.7) and the built-in presets.
//!
//! A scenario fixes the radar (beam pattern and width, beam offsets), the pass (slant
//! range, radial velocity, picture-plane track, time window), the signal (SNR, sampling
//! rate) and the processing (threshold, filters, sequential test). [`Scenario::validate`]
//! checks every value's domain and names the parameter by its dotted key
//! (`signal.snr`). Files are read by `radnav_io::transit::scenario`, which maps those keys
//! to the file's lines.
//!
//! A scenario has either a straight picture-plane track (SPEC B.1) or an orbit (a TLE/OMM
//! element set over a site, [`crate::orbit`]). For an orbit the pass is found and the radio
//! axis pointed when the scenario is built ([`OrbitScenario::resolve`]); the scenario's
//! `pass` then holds the tangent straight track at the pointing time
//! ([`PassSection::tangent`]: the straight-line approximation of the pass, what the
//! processing assumes), and `orbit` what the simulation uses.
//!
//! The presets are [`Scenario::paper`], [`Scenario::iss`] and [`Scenario::debris`]; the
//! files `scenarios/transit-{paper,iss,debris}.toml` hold the same values with comments
//! on every choice, and radnav-io's tests hold the two equal.

use crate::echo::{BeamPattern, EchoModel, Illumination};
use crate::geometry::{BeamOffsets, PlaneVector};
use crate::orbit::{
    parse_element_sets, select, ElementSet, OrbitTrack, PassSearch, PassWindow, Pointing,
};
use crate::pass::tangent_track;
use crate::signal_error::{finite, invalid, positive, SignalError};
use crate::topocentric::Site;
use crate::Param;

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

/// Beam pattern family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PatternKind {
    /// exp(−2·ln2·(θ/θ_3dB)²).
    #[default]
    Gaussian,
    /// 2·J₁(u)/u.
    Airy,
}

/// The radar's receive (and transmit) beams (the file's `[beams]`).
#[derive(Debug, Clone, PartialEq)]
pub struct BeamsSection {
    /// Receive pattern family.
    pub pattern: PatternKind,
    /// Full half-power width of each receive beam, degrees.
    pub theta_3db_deg: f64,
    /// Beam-centre offset a along OY in the picture plane, m.
    pub a_m: f64,
    /// Beam-centre offset b along OX in the picture plane, m.
    pub b_m: f64,
    /// Transmit pattern: absent for even illumination.
    pub transmit_theta_3db_deg: Option<f64>,
    /// Transmit pattern family (with `transmit_theta_3db_deg`).
    pub transmit_pattern: PatternKind,
}

/// A straight picture-plane track (SPEC B.1; the file's `[pass]`).
#[derive(Debug, Clone, PartialEq)]
pub struct PassSection {
    /// Slant range D of the picture plane at t = 0, m.
    pub slant_range_m: f64,
    /// Radial velocity V_D (range rate, positive receding), m/s.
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
    pub sigma_range_m: f64,
    /// 1-σ noise of the measured radial velocity, m/s.
    pub sigma_radial_velocity_mps: f64,
}

/// Which point of an orbit pass the radio axis is pointed at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PointingKind {
    /// The closest approach of the first pass culminating above `min_peak_elevation_deg`.
    #[default]
    Closest,
    /// The object's position at `pointing_time_min`.
    Time,
    /// The instant that pass rises through `pointing_elevation_deg`.
    Elevation,
}

/// A pass from a real orbit over a site, instead of a straight track (the file's
/// `[orbit]`).
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitSection {
    /// TLE (2- or 3-line) or OMM JSON file, relative to the scenario file.
    pub elements_file: String,
    /// Object name or NORAD number (required when the file holds several sets).
    pub object: Option<String>,
    /// Site WGS84 latitude, degrees.
    pub latitude_deg: f64,
    /// Site longitude, degrees east.
    pub longitude_deg: f64,
    /// Site height above the ellipsoid, m.
    pub height_m: f64,
    /// Where the radio axis points.
    pub pointing: PointingKind,
    /// With `pointing = "time"`: minutes after the element set's epoch.
    pub pointing_time_min: Option<f64>,
    /// With `pointing = "elevation"`: the rising elevation, degrees.
    pub pointing_elevation_deg: Option<f64>,
    /// Pass search start, minutes after the epoch.
    pub search_start_min: f64,
    /// Pass search length, minutes.
    pub search_span_min: f64,
    /// Least culmination elevation of an accepted pass, degrees.
    pub min_peak_elevation_deg: f64,
    /// UT1 − UTC for the Earth's rotation angle, s (IERS Bulletin A's DUT1; 0 takes
    /// UT1 = UTC).
    pub ut1_minus_utc_s: f64,
    /// Picture-plane point (X0, Y0) of the object at the pointing time, m.
    pub offset_x_m: f64,
    /// See `offset_x_m`.
    pub offset_y_m: f64,
    /// Start of the recording, s from the pointing time.
    pub t_start_s: f64,
    /// End of the recording, s from the pointing time.
    pub t_end_s: f64,
    /// 1-σ noise of the measured slant range, m.
    pub sigma_range_m: f64,
    /// 1-σ noise of the measured radial velocity, m/s.
    pub sigma_radial_velocity_mps: f64,
}

/// A resolved orbit: the section, its element set and the pointing found.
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
        .map_err(SignalError::Orbit)
    }

    /// Check the section's values (each error names its key) and the pointing they ask
    /// for; done before the element file is read.
    pub fn check(section: &OrbitSection) -> Result<Pointing, SignalError> {
        let o = section;
        for (k, v) in [
            (Param::OrbitLatitude, o.latitude_deg),
            (Param::OrbitLongitude, o.longitude_deg),
            (Param::OrbitHeight, o.height_m),
            (Param::SearchStart, o.search_start_min),
            (Param::MinPeakElevation, o.min_peak_elevation_deg),
            (Param::OffsetX, o.offset_x_m),
            (Param::OffsetY, o.offset_y_m),
            (Param::OrbitTStart, o.t_start_s),
            (Param::OrbitTEnd, o.t_end_s),
        ] {
            finite(k, v)?;
        }
        positive(Param::SearchSpan, o.search_span_min)?;
        if o.search_span_min > MAX_SEARCH_SPAN_MIN {
            return Err(invalid(
                Param::SearchSpan,
                format!(
                    "at most {MAX_SEARCH_SPAN_MIN} min (30 days; the search steps every 15 s), got {}",
                    o.search_span_min
                ),
            ));
        }
        if !(-360.0..=360.0).contains(&o.longitude_deg) {
            return Err(invalid(
                Param::OrbitLongitude,
                format!("must lie in [-360, 360], got {}", o.longitude_deg),
            ));
        }
        if !(SITE_HEIGHT_RANGE_M.0..=SITE_HEIGHT_RANGE_M.1).contains(&o.height_m) {
            return Err(invalid(
                Param::OrbitHeight,
                format!(
                    "must lie in [{}, {}] m, got {}",
                    SITE_HEIGHT_RANGE_M.0, SITE_HEIGHT_RANGE_M.1, o.height_m
                ),
            ));
        }
        if !(-90.0..=90.0).contains(&o.min_peak_elevation_deg) {
            return Err(invalid(
                Param::MinPeakElevation,
                format!("must lie in [-90, 90], got {}", o.min_peak_elevation_deg),
            ));
        }
        if !(-90.0..=90.0).contains(&o.latitude_deg) {
            return Err(invalid(
                Param::OrbitLatitude,
                format!("must lie in [-90, 90], got {}", o.latitude_deg),
            ));
        }
        let pointing = match (o.pointing, o.pointing_time_min, o.pointing_elevation_deg) {
            (PointingKind::Closest, None, None) => Pointing::Closest,
            (PointingKind::Time, Some(m), None) => Pointing::Time {
                minutes: finite(Param::PointingTime, m)?,
            },
            (PointingKind::Elevation, None, Some(e)) => Pointing::Elevation {
                elevation_deg: finite(Param::PointingElevation, e)?,
            },
            (kind, _, _) => {
                return Err(invalid(
                    Param::Pointing,
                    format!(
                        "{kind:?} pointing: give pointing_time_min only with pointing = \"time\" (and then it is required), pointing_elevation_deg only with pointing = \"elevation\" (likewise)"
                    ),
                ))
            }
        };
        Ok(pointing)
    }

    /// Resolve a checked section ([`Self::check`] gave `pointing`) against the element
    /// sets in `text` (named `file_name` in errors; parsed by
    /// [`crate::orbit::parse_element_sets`]): the set is selected by `object`, given its
    /// UT1 − UTC, the pass found and the axis pointed. `source_name` names the scenario in
    /// errors. Returns the resolved orbit and the radar's track of it.
    pub fn resolve(
        section: OrbitSection,
        pointing: Pointing,
        text: &str,
        file_name: &str,
        source_name: &str,
    ) -> Result<(Self, OrbitTrack), SignalError> {
        let o = &section;
        let scen_err = |e: crate::orbit::OrbitError| SignalError::Scenario {
            source_name: source_name.to_string(),
            message: format!("orbit: {e}"),
        };
        let sets = parse_element_sets(text, file_name).map_err(scen_err)?;
        let set = select(sets, o.object.as_deref(), file_name)
            .map_err(scen_err)?
            .with_ut1_minus_utc(o.ut1_minus_utc_s)
            .map_err(|e| match e {
                crate::orbit::OrbitError::Invalid { param, reason } => invalid(param, reason),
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

impl PassSection {
    /// The tangent straight track of an orbit pass at the pointing time (SPEC B.1's track
    /// as the first-order expansion of the motion), with the recording window and range
    /// noise of `section`.
    pub fn tangent(section: &OrbitSection, track: &OrbitTrack) -> Result<Self, SignalError> {
        let (point, vel, d, vd) = tangent_track(track)?;
        Ok(Self {
            slant_range_m: d,
            radial_velocity_mps: vd,
            l_mps: vel[0],
            m_mps: vel[1],
            x0_m: point[0],
            y0_m: point[1],
            t_start_s: section.t_start_s,
            t_end_s: section.t_end_s,
            sigma_range_m: section.sigma_range_m,
            sigma_radial_velocity_mps: section.sigma_radial_velocity_mps,
        })
    }
}

/// The echo signal: SNR, sampling and noise (the file's `[signal]`).
#[derive(Debug, Clone, PartialEq)]
pub struct SignalSection {
    /// Peak amplitude over the noise σ per quadrature component.
    pub snr: f64,
    /// Sampling rate f_s, Hz.
    pub sample_rate_hz: f64,
    /// Noise σ per quadrature component, signal units (amplitude A = snr·σ).
    pub noise_sigma: f64,
}

/// The processing: threshold, filters, sequential test (the file's `[processing]`).
#[derive(Debug, Clone, PartialEq)]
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

impl Scenario {
    /// Check every value's domain; errors name the key.
    pub fn validate(&self) -> Result<(), SignalError> {
        let b = &self.beams;
        positive(Param::BeamWidth, b.theta_3db_deg)?;
        for (k, w) in [
            (Param::BeamWidth, Some(b.theta_3db_deg)),
            (Param::TransmitBeamWidth, b.transmit_theta_3db_deg),
        ] {
            if let Some(w) = w.filter(|w| *w > MAX_BEAM_WIDTH_DEG) {
                return Err(invalid(
                    k,
                    format!("at most {MAX_BEAM_WIDTH_DEG}° (the picture plane is a small-angle model), got {w}"),
                ));
            }
        }
        positive(Param::BeamA, b.a_m)?;
        positive(Param::BeamB, b.b_m)?;
        if let Some(t) = b.transmit_theta_3db_deg {
            positive(Param::TransmitBeamWidth, t)?;
        }
        let p = &self.pass;
        positive(Param::SlantRange, p.slant_range_m)?;
        for (k, v) in [
            (Param::RadialVelocity, p.radial_velocity_mps),
            (Param::L, p.l_mps),
            (Param::M, p.m_mps),
            (Param::X0, p.x0_m),
            (Param::Y0, p.y0_m),
            (Param::TStart, p.t_start_s),
            (Param::TEnd, p.t_end_s),
        ] {
            finite(k, v)?;
        }
        if p.l_mps == 0.0 && p.m_mps == 0.0 {
            return Err(invalid(Param::L, "l and m are both zero: no track"));
        }
        if p.slant_range_m > MAX_SLANT_RANGE_M {
            return Err(invalid(
                Param::SlantRange,
                format!("at most {MAX_SLANT_RANGE_M:e} m, got {:e}", p.slant_range_m),
            ));
        }
        // Speeds below the speed of light: the picture-plane speed, each component and
        // the radial velocity.
        for (k, v) in [
            (Param::L, p.l_mps),
            (Param::M, p.m_mps),
            (Param::RadialVelocity, p.radial_velocity_mps),
            (Param::SigmaRadialVelocity, p.sigma_radial_velocity_mps),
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
                Param::L,
                format!("the picture-plane speed hypot(l_mps, m_mps) = {speed:e} m/s must be below the speed of light"),
            ));
        }
        // Picture-plane offsets are small angles: at most the slant range.
        for (k, v) in [
            (Param::X0, p.x0_m),
            (Param::Y0, p.y0_m),
            (Param::BeamA, b.a_m),
            (Param::BeamB, b.b_m),
            (Param::SigmaRange, p.sigma_range_m),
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
                Param::TEnd,
                format!(
                    "must exceed pass.t_start_s = {}, got {}",
                    p.t_start_s, p.t_end_s
                ),
            ));
        }
        for (k, v) in [
            (Param::SigmaRange, p.sigma_range_m),
            (Param::SigmaRadialVelocity, p.sigma_radial_velocity_mps),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(k, format!("must be finite and >= 0, got {v}")));
            }
        }
        let s = &self.signal;
        positive(Param::Snr, s.snr)?;
        positive(Param::SampleRate, s.sample_rate_hz)?;
        positive(Param::NoiseSigma, s.noise_sigma)?;
        if s.snr > MAX_SNR {
            return Err(invalid(
                Param::Snr,
                format!("at most {MAX_SNR:e} (120 dB), got {:e}", s.snr),
            ));
        }
        if !(NOISE_SIGMA_RANGE.0..=NOISE_SIGMA_RANGE.1).contains(&s.noise_sigma) {
            return Err(invalid(
                Param::NoiseSigma,
                format!(
                    "must lie in [{:e}, {:e}] (squared amplitudes stay finite), got {:e}",
                    NOISE_SIGMA_RANGE.0, NOISE_SIGMA_RANGE.1, s.noise_sigma
                ),
            ));
        }
        let n = (p.t_end_s - p.t_start_s) * s.sample_rate_hz;
        if !(2.0..=5.0e7).contains(&n) {
            return Err(invalid(
                Param::SampleRate,
                format!("the window gives {n:.0} samples per channel; need 2 ..= 5e7"),
            ));
        }
        let q = &self.processing;
        if !(q.threshold > 0.0 && q.threshold < 1.0) {
            return Err(invalid(
                Param::Threshold,
                format!("must lie in (0, 1), got {}", q.threshold),
            ));
        }
        if !(q.hysteresis_sigmas.is_finite() && q.hysteresis_sigmas >= 0.0) {
            return Err(invalid(
                Param::Hysteresis,
                format!("must be finite and >= 0, got {}", q.hysteresis_sigmas),
            ));
        }
        positive(Param::QNarrow, q.q_narrow)?;
        positive(Param::QWide, q.q_wide)?;
        if q.q_wide > MAX_Q {
            return Err(invalid(
                Param::QWide,
                format!("at most {MAX_Q:e} σ²/s³, got {:e}", q.q_wide),
            ));
        }
        if q.q_narrow >= q.q_wide {
            return Err(invalid(
                Param::QNarrow,
                format!(
                    "must be below processing.q_wide: the narrow filter has the smaller process noise (got q_narrow = {}, q_wide = {})",
                    q.q_narrow, q.q_wide
                ),
            ));
        }
        for (k, v) in [(Param::Alpha, q.alpha), (Param::Beta, q.beta)] {
            if !(v > 0.0 && v < 0.5) {
                return Err(invalid(k, format!("must lie in (0, 0.5), got {v}")));
            }
        }
        if !(q.imm_switch_prob > 0.0 && q.imm_switch_prob < 1.0) {
            return Err(invalid(
                Param::ImmSwitchProb,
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

/// The element file of the preset `iss` (`scenarios/elements/iss-2008.tle`).
const ISS_ELEMENTS: &str = include_str!("../../../scenarios/elements/iss-2008.tle");
/// The element file of the preset `debris` (`scenarios/elements/vallado-leo.tle`).
const DEBRIS_ELEMENTS: &str = include_str!("../../../scenarios/elements/vallado-leo.tle");

/// The receive beams of the presets: Gaussian, 1° wide, even illumination.
fn preset_beams(offset_m: f64) -> BeamsSection {
    BeamsSection {
        pattern: PatternKind::Gaussian,
        theta_3db_deg: 1.0,
        a_m: offset_m,
        b_m: offset_m,
        transmit_theta_3db_deg: None,
        transmit_pattern: PatternKind::Gaussian,
    }
}

/// The signal of the presets: SNR 14 (23 dB) sampled at 500 Hz, unit noise σ.
fn preset_signal() -> SignalSection {
    SignalSection {
        snr: 14.0,
        sample_rate_hz: 500.0,
        noise_sigma: 1.0,
    }
}

/// The processing of the presets with the filter pair (q_narrow, q_wide), σ²/s³.
fn preset_processing(q_narrow: f64, q_wide: f64) -> ProcessingSection {
    ProcessingSection {
        threshold: 0.5,
        hysteresis_sigmas: 3.0,
        q_narrow,
        q_wide,
        alpha: 1e-4,
        beta: 1e-4,
        imm_switch_prob: 1e-3,
    }
}

/// An orbit section over the presets' site (50° N, 30.5° E, 180 m), searched over the
/// element set's first day.
fn preset_orbit(elements_file: &str, t_half_s: f64) -> OrbitSection {
    OrbitSection {
        elements_file: elements_file.to_string(),
        object: None,
        latitude_deg: 50.0,
        longitude_deg: 30.5,
        height_m: 180.0,
        pointing: PointingKind::Closest,
        pointing_time_min: None,
        pointing_elevation_deg: None,
        search_start_min: 0.0,
        search_span_min: 1440.0,
        min_peak_elevation_deg: 20.0,
        ut1_minus_utc_s: 0.0,
        offset_x_m: 0.0,
        offset_y_m: 0.0,
        t_start_s: -t_half_s,
        t_end_s: t_half_s,
        sigma_range_m: 15.0,
        sigma_radial_velocity_mps: 0.5,
    }
}

impl Scenario {
    /// The preset `paper` (`scenarios/transit-paper.toml`): a straight pass at 1000 km,
    /// 6000 m/s along OX and 2000 m/s along OY through (0, 1000) m, beams 1° wide with
    /// offsets a = b = 4000 m, SNR 14 at 500 Hz, threshold 0.5 of the peak.
    pub fn paper() -> Self {
        Self {
            name: "paper".to_string(),
            beams: preset_beams(4000.0),
            pass: PassSection {
                slant_range_m: 1.0e6,
                radial_velocity_mps: 0.0,
                l_mps: 6000.0,
                m_mps: 2000.0,
                x0_m: 0.0,
                y0_m: 1000.0,
                t_start_s: -4.0,
                t_end_s: 4.0,
                sigma_range_m: 15.0,
                sigma_radial_velocity_mps: 0.5,
            },
            orbit: None,
            signal: preset_signal(),
            processing: preset_processing(0.3, 1000.0),
        }
    }

    /// The preset `iss` (`scenarios/transit-iss.toml`): the ISS (a 2008 TLE) at its first
    /// closest approach culminating above 20° over the site, passing 300 m off the axis
    /// along OY, beam offsets 1700 m, a ±3 s record. The pass search runs SGP4, so this
    /// can fail only as [`OrbitScenario::resolve`] does.
    pub fn iss() -> Result<Self, SignalError> {
        let orbit = OrbitSection {
            offset_y_m: 300.0,
            ..preset_orbit("elements/iss-2008.tle", 3.0)
        };
        Self::preset_with_orbit(
            "iss",
            preset_beams(1700.0),
            orbit,
            ISS_ELEMENTS,
            preset_processing(14.0, 46000.0),
        )
    }

    /// The preset `debris` (`scenarios/transit-debris.toml`): DELTA 1 DEB of Vallado's
    /// LEO verification set, pointed where its first pass culminating above 40° rises
    /// through 30°, beam offsets 2400 m, a ±4 s record.
    pub fn debris() -> Result<Self, SignalError> {
        let orbit = OrbitSection {
            object: Some("DELTA 1 DEB".to_string()),
            pointing: PointingKind::Elevation,
            pointing_elevation_deg: Some(30.0),
            min_peak_elevation_deg: 40.0,
            ..preset_orbit("elements/vallado-leo.tle", 4.0)
        };
        Self::preset_with_orbit(
            "debris",
            preset_beams(2400.0),
            orbit,
            DEBRIS_ELEMENTS,
            preset_processing(0.3, 1000.0),
        )
    }

    /// An orbit preset: its element file is named `scenarios/<elements_file>` in errors
    /// and element sources, as the embedded files of radnav-io's presets are.
    fn preset_with_orbit(
        name: &str,
        beams: BeamsSection,
        section: OrbitSection,
        elements: &str,
        processing: ProcessingSection,
    ) -> Result<Self, SignalError> {
        let source_name = format!("preset {name}");
        let file_name = format!("scenarios/{}", section.elements_file);
        let pointing = OrbitScenario::check(&section)?;
        let (orbit, track) =
            OrbitScenario::resolve(section, pointing, elements, &file_name, &source_name)?;
        let s = Self {
            name: name.to_string(),
            beams,
            pass: PassSection::tangent(&orbit.section, &track)?,
            orbit: Some(orbit),
            signal: preset_signal(),
            processing,
        };
        s.validate()?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate() {
        Scenario::paper().validate().unwrap();
        for s in [Scenario::iss().unwrap(), Scenario::debris().unwrap()] {
            let o = s.orbit.as_ref().unwrap();
            assert!(o.pass.is_some(), "{}", s.name);
            assert!(s.pass.l_mps.hypot(s.pass.m_mps) > 4000.0, "{}", s.name);
            assert!(
                s.pass.slant_range_m > 3.0e5 && s.pass.slant_range_m < 1.0e6,
                "{}",
                s.name
            );
        }
    }

    /// Values out of their domain are refused naming the parameter.
    #[test]
    fn validate_names_the_parameter() {
        let mut s = Scenario::paper();
        s.signal.snr = -1.0;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("signal.snr"), "{e}");
        let mut s = Scenario::paper();
        (s.pass.l_mps, s.pass.m_mps) = (2.2e8, 2.2e8);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("pass.l_mps: the picture-plane speed"), "{e}");
        let mut s = Scenario::paper();
        s.processing.q_narrow = 2000.0;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("processing.q_narrow: must be below"), "{e}");
        let mut o = preset_orbit("x.tle", 3.0);
        o.latitude_deg = 95.0;
        let e = OrbitScenario::check(&o).unwrap_err().to_string();
        assert!(e.contains("orbit.latitude_deg"), "{e}");
        let mut o = preset_orbit("x.tle", 3.0);
        o.pointing = PointingKind::Time;
        let e = OrbitScenario::check(&o).unwrap_err().to_string();
        assert!(e.contains("orbit.pointing"), "{e}");
    }
}
