//! A pass from a real orbit over a site (SPEC B.5, with B.3's frames and B.4's
//! straight-line question made measurable).
//!
//! The chain, each step its own function so that each can be checked on its own:
//!
//! 1. **Element set → TEME state.** A TLE (two- or three-line) or an OMM (JSON) element
//!    set is propagated by the `sgp4` crate in its AFSPC-compatibility mode (WGS72
//!    constants, the model TLEs are fitted with and the one Vallado's verification file
//!    `SGP4-VER.TLE` / `tcppver.out` was computed with). The output is the True Equator,
//!    Mean Equinox (TEME) position and velocity.
//! 2. **TEME → ECEF.** Convention (Vallado, *Fundamentals of Astrodynamics*, §3.7; the
//!    "pseudo-Earth-fixed" frame): a rotation about z by the IAU-82 Greenwich mean sidereal
//!    time θ of the instant's UT1, UTC + ΔUT1 with ΔUT1 = UT1 − UTC given
//!    ([`ElementSet::with_ut1_minus_utc`], the scenario key `ut1_minus_utc_s`) or 0;
//!    polar motion is neglected:
//!
//!    ```text
//!    r_ecef = R3(θ)·r_teme,      v_ecef = R3(θ)·v_teme − ω⊕ × r_ecef,
//!    R3(θ) = [[cos θ, sin θ, 0], [−sin θ, cos θ, 0], [0, 0, 1]],   ω⊕ = 7.292115146706979e-5 rad/s
//!    ```
//!
//!    θ is `sgp4::iau_epoch_to_sidereal_time` of the instant's Julian years since J2000
//!    (θ = 67310.54841 s + (876600 h + 8640184.812866 s)·T + 0.093104 s·T² − 6.2e-6 s·T³,
//!    T in Julian centuries, converted at 240 s per degree).
//!
//!    *What a wrong ΔUT1 costs.* An error ε in ΔUT1 turns the object's ECEF position about
//!    the Earth's axis by δθ = ω⊕·ε, and the site does not move: the site-relative position
//!    is off by δθ·ρ, ρ = √(x² + y²) the object's distance from the Earth's axis — not
//!    the site's, and not bounded by a LEO figure. At the largest |ε| = 0.9 s
//!    (δθ = 6.6e-5 rad = 13.5″) that is up to 0.45 km in LEO (ρ ≤ 6 800 km), 2.8 km at
//!    GEO (ρ = 42 164 km) and ~3 km near a Molniya apogee (|r| ≈ 46 000 km; MOLNIYA
//!    2-14 at its culmination over 50° N with its epoch's ε = 0.196 s: 314 m, ρ =
//!    22 000 km). Seen from the site, ΔUT1 = ε is exactly the site moved east by ω⊕·ε in
//!    longitude with its ENU frame (ω⊕·ε·ρ_site ≤ 0.42 km along its parallel), so look
//!    angles are off by up to δθ·ρ/range (0.06° at a LEO range of 400 km, 0.004° at GEO)
//!    and a pass's times by up to ~ε. Polar motion (≤ 0.6″ = 3e-6 rad) adds at most
//!    3e-6·|r|: 20 m in LEO, 130 m at GEO.
//! 3. **ECEF → the site's ENU.** The WGS84 geodetic site and the ECEF → ENU rigid-body
//!    transform are `sguaba`'s (as in [`crate::topocentric`]); velocities are rotated only
//!    (the site is fixed in ECEF).
//! 4. **ENU → the radar's antenna frame.** The radio axis e_r is pointed at one point of
//!    the pass (the closest approach, a given time, or a given elevation on the rising
//!    side), optionally offset so that the object passes the picture-plane point
//!    (X0, Y0) at that instant; (e_x, e_y) are SPEC B.3's picture-plane axes of that axis
//!    (built by [`crate::topocentric::Station`]). The object's antenna-frame coordinates
//!    are X = r·e_x, Y = r·e_y, Z = r·e_r; the echo model ([`crate::pass`]) takes the
//!    angles θ_i(t) between r(t) and each beam axis (c_ix, c_iy, D), D = Z at the pointing
//!    time, exactly as for a straight pass.
//!
//! The straight track of SPEC B.1 is the first-order Taylor expansion of this motion at the
//! pointing time (X0 + l·t, Y0 + m·t, D + V_D·t with l = Ẋ, m = Ẏ, V_D = Ż there); the
//! orbit's curvature (gravity, the site's rotation, the changing perspective) is what the
//! straight model leaves out, and [`crate::pass::OrbitPass`] measures what it costs.

use sguaba::math::RigidBodyTransform;
use sguaba::systems::Ecef as SgEcef;
use sguaba::Coordinate;
use thiserror::Error;
use uom::si::f64::{Length, Velocity};
use uom::si::length::meter;
use uom::si::velocity::meter_per_second;

use crate::topocentric::{ecef_to_site_enu, Site, SiteEnu, Station};
use crate::Param;

/// Earth's rotation rate ω⊕ for the TEME → ECEF velocity, rad/s (Vallado).
pub const EARTH_ROTATION_RAD_S: f64 = 7.292_115_146_706_979e-5;

/// Minutes in a Julian year (365.25 days).
const MINUTES_PER_JULIAN_YEAR: f64 = 525_960.0;

/// What can go wrong with an element set or an orbit pass.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OrbitError {
    /// A line of an element-set file is malformed.
    #[error("{source_name}: line {line}: {message}")]
    Line {
        /// The file (or preset) name.
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file as a whole is unusable (empty, no such object, bad OMM JSON).
    #[error("{source_name}: {message}")]
    File {
        /// The file name.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// SGP4 failed (e.g. the orbit decayed) at a time.
    #[error("{object}: SGP4 failed {minutes} min after the epoch: {message}")]
    Propagation {
        /// The object's name.
        object: String,
        /// Minutes since the element set's epoch.
        minutes: f64,
        /// sgp4's message.
        message: String,
    },
    /// No pass, or no point of the pass, satisfies the request.
    #[error("no pass: {0}")]
    NoPass(String),
    /// A parameter is out of its domain.
    #[error("invalid {param}: {reason}")]
    Invalid {
        /// The parameter.
        param: Param,
        /// Why.
        reason: String,
    },
    /// A step of the pass search cannot go on (e.g. a pass with no samples).
    #[error("invalid {stage}: {reason}")]
    Failed {
        /// The step.
        stage: &'static str,
        /// Why.
        reason: String,
    },
}

impl OrbitError {
    /// The parameter a value error names and why it is refused; `None` for other errors.
    pub fn invalid_parameter(&self) -> Option<(Param, String)> {
        match self {
            OrbitError::Invalid { param, reason } => Some((*param, reason.clone())),
            _ => None,
        }
    }
}

fn invalid(param: Param, reason: impl Into<String>) -> OrbitError {
    OrbitError::Invalid {
        param,
        reason: reason.into(),
    }
}

fn failed(stage: &'static str, reason: impl Into<String>) -> OrbitError {
    OrbitError::Failed {
        stage,
        reason: reason.into(),
    }
}

/// A position and velocity in one frame (which one is said where it is used), m and m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateVector {
    /// Position, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_mps: [f64; 3],
}

/// One element set, ready to propagate.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementSet {
    elements: sgp4::Elements,
    constants: sgp4::Constants,
    /// UT1 − UTC for the Earth-rotation angle, s (0 unless set).
    ut1_minus_utc_s: f64,
    /// Where it came from, `file:line`.
    pub source: String,
}

/// The largest |UT1 − UTC| accepted, s: the IERS keeps it below 0.9 s by leap seconds.
pub const UT1_MINUS_UTC_MAX_S: f64 = 0.9;

impl ElementSet {
    fn new(elements: sgp4::Elements, source: String) -> Result<Self, OrbitError> {
        let constants = sgp4::Constants::from_elements_afspc_compatibility_mode(&elements)
            .map_err(|e| OrbitError::File {
                source_name: source.clone(),
                message: format!("elements rejected by SGP4: {e}"),
            })?;
        Ok(Self {
            elements,
            constants,
            ut1_minus_utc_s: 0.0,
            source,
        })
    }

    /// The same set with UT1 − UTC = `seconds` for the sidereal time (IERS Bulletin A's
    /// DUT1 of the day; |DUT1| ≤ [`UT1_MINUS_UTC_MAX_S`]).
    pub fn with_ut1_minus_utc(self, seconds: f64) -> Result<Self, OrbitError> {
        if !(seconds.is_finite() && seconds.abs() <= UT1_MINUS_UTC_MAX_S) {
            return Err(invalid(
                Param::Ut1MinusUtc,
                format!(
                    "must be finite and within ±{UT1_MINUS_UTC_MAX_S} s (IERS keeps |UT1 - UTC| below that), got {seconds}"
                ),
            ));
        }
        Ok(Self {
            ut1_minus_utc_s: seconds,
            ..self
        })
    }

    /// UT1 − UTC used for the sidereal time, s.
    pub fn ut1_minus_utc_s(&self) -> f64 {
        self.ut1_minus_utc_s
    }

    /// The object's name (the 3LE title or OMM OBJECT_NAME), else `NORAD <id>`.
    pub fn name(&self) -> String {
        match &self.elements.object_name {
            Some(n) if !n.trim().is_empty() => n.trim().to_string(),
            _ => format!("NORAD {}", self.elements.norad_id),
        }
    }

    /// The NORAD catalogue number.
    pub fn norad_id(&self) -> u64 {
        self.elements.norad_id
    }

    /// The epoch, UTC, ISO 8601.
    pub fn epoch_utc(&self) -> String {
        format!(
            "{}Z",
            self.elements.datetime.format("%Y-%m-%dT%H:%M:%S%.6f")
        )
    }

    /// The UTC instant `minutes` after the epoch, ISO 8601 (None if out of range).
    pub fn utc_at(&self, minutes: f64) -> Option<String> {
        self.elements
            .minutes_since_epoch_to_datetime(&sgp4::MinutesSinceEpoch(minutes))
            .ok()
            .map(|d| format!("{}Z", d.format("%Y-%m-%dT%H:%M:%S%.6f")))
    }

    /// SGP4 state in TEME `minutes` after the epoch (step 1), m and m/s.
    pub fn teme(&self, minutes: f64) -> Result<StateVector, OrbitError> {
        if !minutes.is_finite() {
            return Err(invalid(
                Param::PropagationTime,
                format!("must be finite, got {minutes} min"),
            ));
        }
        let p = self
            .constants
            .propagate_afspc_compatibility_mode(sgp4::MinutesSinceEpoch(minutes))
            .map_err(|e| OrbitError::Propagation {
                object: self.name(),
                minutes,
                message: e.to_string(),
            })?;
        // SGP4 can return a non-finite state for elements that parse but do not describe
        // an orbit it can propagate (found by the `elements` fuzz target): no claim.
        if !p.position.iter().chain(&p.velocity).all(|x| x.is_finite()) {
            return Err(OrbitError::Propagation {
                object: self.name(),
                minutes,
                message: "the propagated state is not finite (elements outside SGP4's domain)"
                    .to_string(),
            });
        }
        Ok(StateVector {
            position_m: p.position.map(|x| x * 1e3),
            velocity_mps: p.velocity.map(|x| x * 1e3),
        })
    }

    /// IAU-82 GMST of the UTC instant `minutes` after the epoch, radians in [0, 2π): of its
    /// UT1 instant, UTC + [`ElementSet::ut1_minus_utc_s`].
    pub fn gmst_rad(&self, minutes: f64) -> f64 {
        let ut1_min = minutes + self.ut1_minus_utc_s / 60.0;
        sgp4::iau_epoch_to_sidereal_time(self.elements.epoch() + ut1_min / MINUTES_PER_JULIAN_YEAR)
    }

    /// ECEF (pseudo-Earth-fixed) state `minutes` after the epoch (steps 1–2).
    pub fn ecef(&self, minutes: f64) -> Result<StateVector, OrbitError> {
        Ok(teme_to_ecef(self.teme(minutes)?, self.gmst_rad(minutes)))
    }
}

/// TEME → ECEF at sidereal angle `gmst_rad` (step 2 of the module docs).
pub fn teme_to_ecef(s: StateVector, gmst_rad: f64) -> StateVector {
    let (sn, c) = gmst_rad.sin_cos();
    let rot = |v: [f64; 3]| [c * v[0] + sn * v[1], -sn * v[0] + c * v[1], v[2]];
    let r = rot(s.position_m);
    let v = rot(s.velocity_mps);
    let w = EARTH_ROTATION_RAD_S;
    StateVector {
        position_m: r,
        // v − ω × r with ω = (0, 0, w): ω × r = (−w·y, w·x, 0).
        velocity_mps: [v[0] + w * r[1], v[1] - w * r[0], v[2]],
    }
}

/// ECEF → TEME, the inverse of [`teme_to_ecef`].
pub fn ecef_to_teme(s: StateVector, gmst_rad: f64) -> StateVector {
    let (sn, c) = gmst_rad.sin_cos();
    let rot_t = |v: [f64; 3]| [c * v[0] - sn * v[1], sn * v[0] + c * v[1], v[2]];
    let r = s.position_m;
    let w = EARTH_ROTATION_RAD_S;
    let v = [
        s.velocity_mps[0] - w * r[1],
        s.velocity_mps[1] + w * r[0],
        s.velocity_mps[2],
    ];
    StateVector {
        position_m: rot_t(r),
        velocity_mps: rot_t(v),
    }
}

/// One element SGP4 is given: its TLE field (line 2 columns), its OMM keyword, its value
/// and the interval it must lie in.
struct ElementCheck {
    tle_field: &'static str,
    omm_key: &'static str,
    value: f64,
    domain: &'static str,
    ok: bool,
}

/// The mean elements' domains: inclination in [0°, 180°], eccentricity in [0, 1), mean
/// motion > 0, the angles (right ascension of the ascending node, argument of perigee,
/// mean anomaly) in [0°, 360°), and every number finite. SGP4 propagates values outside
/// them without complaint (an inclination of 251.6° is an orbit of 108.4° with the node
/// turned round), so a set holding one is a typing or transcription error, refused with
/// the field named rather than silently flown.
fn element_checks(e: &sgp4::Elements) -> [ElementCheck; 9] {
    let angle = |v: f64| (0.0..360.0).contains(&v);
    [
        ElementCheck {
            tle_field: "inclination (line 2, columns 9-16)",
            omm_key: "INCLINATION",
            value: e.inclination,
            domain: "[0, 180] deg",
            ok: (0.0..=180.0).contains(&e.inclination),
        },
        ElementCheck {
            tle_field: "right ascension of the ascending node (line 2, columns 18-25)",
            omm_key: "RA_OF_ASC_NODE",
            value: e.right_ascension,
            domain: "[0, 360) deg",
            ok: angle(e.right_ascension),
        },
        ElementCheck {
            tle_field: "eccentricity (line 2, columns 27-33)",
            omm_key: "ECCENTRICITY",
            value: e.eccentricity,
            domain: "[0, 1)",
            ok: (0.0..1.0).contains(&e.eccentricity),
        },
        ElementCheck {
            tle_field: "argument of perigee (line 2, columns 35-42)",
            omm_key: "ARG_OF_PERICENTER",
            value: e.argument_of_perigee,
            domain: "[0, 360) deg",
            ok: angle(e.argument_of_perigee),
        },
        ElementCheck {
            tle_field: "mean anomaly (line 2, columns 44-51)",
            omm_key: "MEAN_ANOMALY",
            value: e.mean_anomaly,
            domain: "[0, 360) deg",
            ok: angle(e.mean_anomaly),
        },
        ElementCheck {
            tle_field: "mean motion (line 2, columns 53-63)",
            omm_key: "MEAN_MOTION",
            value: e.mean_motion,
            domain: "(0, inf) rev/day",
            ok: e.mean_motion.is_finite() && e.mean_motion > 0.0,
        },
        ElementCheck {
            tle_field: "B* drag term (line 1, columns 54-61)",
            omm_key: "BSTAR",
            value: e.drag_term,
            domain: "finite numbers",
            ok: e.drag_term.is_finite(),
        },
        ElementCheck {
            tle_field: "first derivative of the mean motion (line 1, columns 34-43)",
            omm_key: "MEAN_MOTION_DOT",
            value: e.mean_motion_dot,
            domain: "finite numbers",
            ok: e.mean_motion_dot.is_finite(),
        },
        ElementCheck {
            tle_field: "second derivative of the mean motion (line 1, columns 45-52)",
            omm_key: "MEAN_MOTION_DDOT",
            value: e.mean_motion_ddot,
            domain: "finite numbers",
            ok: e.mean_motion_ddot.is_finite(),
        },
    ]
}

/// The 1-based line of the `k`-th (0-based) occurrence of the JSON key `"key"` in `text`
/// (OMM records are flat objects, each with its keys once, in file order).
fn json_key_line(text: &str, key: &str, k: usize) -> Option<usize> {
    let pat = format!("\"{key}\"");
    let mut seen = 0;
    let mut from = 0;
    while let Some(i) = text[from..].find(&pat) {
        let at = from + i;
        from = at + pat.len();
        let escaped = text[..at].ends_with('\\');
        let is_key = text[from..].trim_start().starts_with(':');
        if escaped || !is_key {
            continue;
        }
        if seen == k {
            return Some(text[..at].matches('\n').count() + 1);
        }
        seen += 1;
    }
    None
}

/// Parse every element set of a file: TLEs (two-line, or three-line with a title line,
/// a leading `0 ` of the title dropped; blank lines and `#` comments skipped) or OMM
/// JSON (one object or an array, as CelesTrak's `FORMAT=json`). Errors name the file and
/// the line; checksums, the NORAD number of both lines (the `sgp4` parser) and the
/// elements' domains (inclination in [0°, 180°], eccentricity in [0, 1), mean motion > 0,
/// node, perigee and mean anomaly in [0°, 360°)) are checked, an element out of its domain
/// named by its field (TLE) or keyword (OMM).
pub fn parse_element_sets(text: &str, source_name: &str) -> Result<Vec<ElementSet>, OrbitError> {
    let head = text.trim_start();
    if head.starts_with('[') || head.starts_with('{') {
        return parse_omm(text, source_name);
    }
    if head.starts_with('<') || head.starts_with("CCSDS_OMM_VERS") {
        return Err(OrbitError::File {
            source_name: source_name.to_string(),
            message: "an OMM in XML or KVN; element sets are read as TLEs or OMM JSON (CelesTrak's FORMAT=json)".into(),
        });
    }
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end()))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .collect();
    let line_err = |line: usize, message: String| OrbitError::Line {
        source_name: source_name.to_string(),
        line,
        message,
    };
    let mut out = Vec::new();
    let mut title: Option<(usize, String)> = None;
    let mut i = 0;
    while i < lines.len() {
        let (n1, l1) = lines[i];
        if l1.starts_with("1 ") {
            let Some(&(n2, l2)) = lines.get(i + 1) else {
                return Err(line_err(
                    n1,
                    "TLE line 1 is not followed by a line 2".into(),
                ));
            };
            if !l2.starts_with("2 ") {
                return Err(line_err(
                    n2,
                    format!(
                        "expected TLE line 2 (starting `2 `) after line 1 at line {n1}, got `{l2}`"
                    ),
                ));
            }
            // Column 69 is the checksum digit; the sgp4 crate subtracts b'0' from it
            // unchecked, so anything else is refused here.
            for (n, l) in [(n1, l1), (n2, l2)] {
                if let Some(&c) = l.as_bytes().get(68).filter(|c| !c.is_ascii_digit()) {
                    return Err(line_err(
                        n,
                        format!(
                            "column 69 (the checksum) must be a digit, got `{}`",
                            c.escape_ascii()
                        ),
                    ));
                }
            }
            let name = title.take().map(|(_, t)| t);
            let e = sgp4::Elements::from_tle(name, l1.as_bytes(), l2.as_bytes()).map_err(|e| {
                let msg = e.to_string();
                let at = if msg.contains("line 2") { n2 } else { n1 };
                line_err(at, msg)
            })?;
            if let Some(c) = element_checks(&e).into_iter().find(|c| !c.ok) {
                let at = if c.tle_field.contains("line 1") {
                    n1
                } else {
                    n2
                };
                return Err(line_err(
                    at,
                    format!("{} {} is outside {}", c.tle_field, c.value, c.domain),
                ));
            }
            out.push(ElementSet::new(e, format!("{source_name}:{n1}"))?);
            i += 2;
        } else if l1.starts_with("2 ") {
            return Err(line_err(n1, "TLE line 2 without a line 1 before it".into()));
        } else {
            if let Some((nt, t)) = &title {
                return Err(line_err(
                    *nt,
                    format!("title line `{t}` is not followed by TLE line 1 (line {n1} is `{l1}`)"),
                ));
            }
            let t = l1.trim();
            let t = t.strip_prefix("0 ").unwrap_or(t);
            title = Some((n1, t.to_string()));
            i += 1;
        }
    }
    if let Some((nt, t)) = title {
        return Err(line_err(
            nt,
            format!("title line `{t}` is not followed by TLE line 1"),
        ));
    }
    if out.is_empty() {
        return Err(OrbitError::File {
            source_name: source_name.to_string(),
            message: "no element set found".into(),
        });
    }
    Ok(out)
}

fn parse_omm(text: &str, source_name: &str) -> Result<Vec<ElementSet>, OrbitError> {
    let err = |e: serde_json::Error| OrbitError::Line {
        source_name: source_name.to_string(),
        line: e.line(),
        message: format!("OMM JSON: {e}"),
    };
    let v: serde_json::Value = serde_json::from_str(text).map_err(err)?;
    let items = match v {
        serde_json::Value::Array(a) => a,
        o => vec![o],
    };
    let mut out = Vec::new();
    for (k, item) in items.into_iter().enumerate() {
        let e: sgp4::Elements = serde_json::from_value(item).map_err(|e| OrbitError::File {
            source_name: source_name.to_string(),
            message: format!("OMM record {}: {e}", k + 1),
        })?;
        if let Some(c) = element_checks(&e).into_iter().find(|c| !c.ok) {
            let message = format!(
                "OMM record {}: {} {} is outside {}",
                k + 1,
                c.omm_key,
                c.value,
                c.domain
            );
            return Err(match json_key_line(text, c.omm_key, k) {
                Some(line) => OrbitError::Line {
                    source_name: source_name.to_string(),
                    line,
                    message,
                },
                None => OrbitError::File {
                    source_name: source_name.to_string(),
                    message,
                },
            });
        }
        out.push(ElementSet::new(e, format!("{source_name}#{}", k + 1))?);
    }
    if out.is_empty() {
        return Err(OrbitError::File {
            source_name: source_name.to_string(),
            message: "no element set found".into(),
        });
    }
    Ok(out)
}

/// Pick one element set: by name (case-insensitive) or NORAD number; with `None` the file
/// must hold exactly one.
pub fn select(
    sets: Vec<ElementSet>,
    object: Option<&str>,
    source_name: &str,
) -> Result<ElementSet, OrbitError> {
    let names = || sets.iter().map(|s| s.name()).collect::<Vec<_>>().join(", ");
    match object {
        None if sets.len() == 1 => sets.into_iter().next().ok_or_else(|| OrbitError::File {
            source_name: source_name.to_string(),
            message: "no element set found".into(),
        }),
        None => Err(OrbitError::File {
            source_name: source_name.to_string(),
            message: format!(
                "holds {} element sets ({}); name one with `object`",
                sets.len(),
                names()
            ),
        }),
        Some(o) => {
            let want = o.trim();
            let id: Option<u64> = want.parse().ok();
            let all = names();
            sets.into_iter()
                .find(|s| s.name().eq_ignore_ascii_case(want) || Some(s.norad_id()) == id)
                .ok_or_else(|| OrbitError::File {
                    source_name: source_name.to_string(),
                    message: format!("no object {want:?} (holds: {all})"),
                })
        }
    }
}

/// The site's frame (step 3): the WGS84 site and its ECEF → ENU transform (the ENU system of
/// [`Station`], built by the topocentric module).
#[derive(Debug, Clone)]
pub struct SiteFrame {
    site: Site,
    ecef_to_enu: RigidBodyTransform<SgEcef, SiteEnu>,
}

impl SiteFrame {
    /// The frame at `site` (latitude in [−90, 90], all finite).
    pub fn new(site: Site) -> Result<Self, OrbitError> {
        for (k, v) in [
            (Param::SiteLatitude, site.latitude_deg),
            (Param::SiteLongitude, site.longitude_deg),
            (Param::SiteHeight, site.height_m),
        ] {
            if !v.is_finite() {
                return Err(invalid(k, format!("must be finite, got {v}")));
            }
        }
        let ecef_to_enu = ecef_to_site_enu(site).ok_or_else(|| {
            invalid(
                Param::SiteLatitude,
                format!("{} is outside [-90, 90]", site.latitude_deg),
            )
        })?;
        Ok(Self { site, ecef_to_enu })
    }

    /// The site.
    pub fn site(&self) -> Site {
        self.site
    }

    /// An ECEF state → the site's ENU (position relative to the site; velocity rotated).
    pub fn enu(&self, s: &StateVector) -> StateVector {
        let [x, y, z] = s.position_m.map(Length::new::<meter>);
        let c = sguaba::coordinate!(x = x, y = y, z = z; in SgEcef);
        let p = self.ecef_to_enu.transform(c);
        let pe = (p - Coordinate::<SiteEnu>::origin()).to_cartesian();
        let [vx, vy, vz] = s.velocity_mps.map(Velocity::new::<meter_per_second>);
        let v = sguaba::vector!(x = vx, y = vy, z = vz; in SgEcef);
        let ve = self.ecef_to_enu.transform(v).to_cartesian();
        StateVector {
            position_m: pe.map(|l| l.get::<meter>()),
            velocity_mps: ve.map(|l| l.get::<meter_per_second>()),
        }
    }
}

/// Azimuth (from north toward east, [0, 360)), elevation and range of an ENU position.
pub fn look_angles(enu_m: [f64; 3]) -> (f64, f64, f64) {
    let [e, n, u] = enu_m;
    let az = e.atan2(n).to_degrees().rem_euclid(360.0);
    let el = u.atan2(e.hypot(n)).to_degrees();
    (az, el, norm(enu_m))
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Which point of the pass the radio axis is pointed at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pointing {
    /// The closest approach (least range) of the first pass found.
    Closest,
    /// A given instant, minutes after the epoch (the object must be above the horizon).
    Time {
        /// Minutes since the element set's epoch.
        minutes: f64,
    },
    /// The instant the object rises through this elevation in the first pass found.
    Elevation {
        /// Elevation, degrees (at most the pass's culmination).
        elevation_deg: f64,
    },
}

/// Where to look for a pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassSearch {
    /// Start, minutes after the epoch.
    pub start_min: f64,
    /// Length of the search, minutes.
    pub span_min: f64,
    /// Least culmination elevation of an accepted pass, degrees.
    pub min_peak_elevation_deg: f64,
}

/// A pass over the site.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassWindow {
    /// Rise (elevation 0), minutes after the epoch (the search start if already up).
    pub rise_min: f64,
    /// Set, minutes after the epoch (the search end if still up).
    pub set_min: f64,
    /// Culmination: the instant of the greatest elevation between rise and set, minutes
    /// after the epoch.
    pub culmination_min: f64,
    /// The greatest elevation, degrees (what `min_peak_elevation_deg` is compared with).
    pub culmination_elevation_deg: f64,
    /// Closest approach (least range between rise and set), minutes after the epoch.
    pub closest_min: f64,
    /// Elevation at the closest approach, degrees.
    pub closest_elevation_deg: f64,
    /// Range at the closest approach, m.
    pub closest_range_m: f64,
}

/// The step of the pass search's scan, minutes (15 s).
///
/// Elevation and range are smooth on this scale for every orbit SGP4 models (a LEO pass
/// above the horizon lasts minutes; a pass shorter than a step culminates below ~0.1°), so
/// each of their extrema lies within one step of a sampled local extremum.
pub const PASS_SCAN_STEP_MIN: f64 = 0.25;

/// The pass search stops refining an instant when its bracket is below this, minutes
/// (6 µs); elevation and range are then limited by their own rounding noise (see
/// [`Observer::find_pass`]).
const REFINE_TOLERANCE_MIN: f64 = 1e-7;

/// An elevation this close to 0 is on the horizon (a rise or set found by bisection),
/// degrees.
const HORIZON_DEG: f64 = 1e-6;

/// The longest pass search, minutes (one year of 15 s samples: 2.1 million SGP4
/// evaluations, about 4 s in an unoptimised build, where 10 days take 0.1 s; an element
/// set is not meant to be propagated further from its epoch).
pub const PASS_SEARCH_MAX_SPAN_MIN: f64 = 527_040.0;

/// One sample of the pass search: time (minutes after the epoch), elevation (degrees) and
/// range (m).
#[derive(Debug, Clone, Copy)]
struct PassSample {
    t: f64,
    el: f64,
    r: f64,
}

/// The look of the object from a site over time.
#[derive(Debug, Clone)]
pub struct Observer {
    /// The element set.
    pub set: ElementSet,
    /// The site frame.
    pub frame: SiteFrame,
}

impl Observer {
    /// ENU state `minutes` after the epoch.
    pub fn enu(&self, minutes: f64) -> Result<StateVector, OrbitError> {
        Ok(self.frame.enu(&self.set.ecef(minutes)?))
    }
    fn elevation(&self, minutes: f64) -> Result<f64, OrbitError> {
        Ok(look_angles(self.enu(minutes)?.position_m).1)
    }
    fn range(&self, minutes: f64) -> Result<f64, OrbitError> {
        Ok(norm(self.enu(minutes)?.position_m))
    }
    fn sample(&self, minutes: f64) -> Result<PassSample, OrbitError> {
        let (_, el, r) = look_angles(self.enu(minutes)?.position_m);
        Ok(PassSample { t: minutes, el, r })
    }

    /// The first pass in `search` whose culmination (greatest elevation) is at or above
    /// `min_peak_elevation_deg`.
    ///
    /// The search window is scanned every [`PASS_SCAN_STEP_MIN`]; rise and set are refined
    /// by bisection on the elevation. Within a pass, every local maximum of the sampled
    /// elevation is refined by golden-section search over its two neighbouring steps and
    /// the highest is the culmination (a Molniya pass can have two), and likewise every
    /// local minimum of the sampled range for the closest approach. Both use the
    /// positions only: the least range is the minimum of the range itself, not a root of
    /// r·v with SGP4's velocity (which is not the derivative of SGP4's position to the
    /// precision a range rate near zero needs: on eccentric sets that root is up to
    /// 0.2 s from the least range). Each search stops at a bracket of 1e-7 min; what
    /// limits the instant is then the rounding noise δ of the range (~1e-5 m), at
    /// δt ≈ √(2δ/r̈): below 1 ms for LEO passes and for Molniya passes near perigee
    /// (checked against a least-squares fit of the range in the tests), more on the
    /// flat minima of high orbits, where the least range is ill-defined in time but its
    /// value is not. The culmination's elevation is good to ~1e-9° for the same reason.
    ///
    /// A pass already up at the search start, or still up at its end, is cut there
    /// (rise or set at the window's edge), and its culmination and closest approach are
    /// those within the window.
    pub fn find_pass(&self, search: &PassSearch) -> Result<PassWindow, OrbitError> {
        let PassSearch {
            start_min,
            span_min,
            min_peak_elevation_deg,
        } = *search;
        if !start_min.is_finite() {
            return Err(invalid(
                Param::SearchStart,
                format!("must be finite, got {start_min} min"),
            ));
        }
        if !(span_min.is_finite() && span_min > 0.0) {
            return Err(invalid(
                Param::SearchSpan,
                format!("must be positive and finite, got {span_min} min"),
            ));
        }
        if span_min > PASS_SEARCH_MAX_SPAN_MIN {
            return Err(invalid(
                Param::SearchSpan,
                format!(
                    "{span_min} min is longer than {PASS_SEARCH_MAX_SPAN_MIN} min (one year of 15 s samples)"
                ),
            ));
        }
        if !min_peak_elevation_deg.is_finite() {
            return Err(invalid(
                Param::MinPeakElevation,
                format!("must be finite, got {min_peak_elevation_deg}"),
            ));
        }
        let step = PASS_SCAN_STEP_MIN;
        let n = (span_min / step).ceil() as usize;
        let end = start_min + span_min;
        // The samples of the current above-horizon run, its rise first.
        let mut run: Vec<PassSample> = Vec::new();
        let mut prev: Option<PassSample> = None;
        let mut tried = Vec::new();
        for k in 0..=n {
            let t = (start_min + k as f64 * step).min(end);
            let s = self.sample(t)?;
            let up = s.el > 0.0;
            let prev_up = prev.is_some_and(|p| p.el > 0.0);
            if up && !prev_up {
                run.clear();
                if let Some(p) = prev {
                    let rise = bisect(|x| self.elevation(x), p.t, t)?;
                    run.push(self.sample(rise)?);
                }
            }
            if up {
                run.push(s);
            }
            let last = k == n;
            if (prev_up && !up) || (up && last) {
                if !up {
                    if let Some(p) = prev {
                        let set = bisect(|x| self.elevation(x), p.t, t)?;
                        run.push(self.sample(set)?);
                    }
                }
                let w = self.window(&run)?;
                if w.culmination_elevation_deg >= min_peak_elevation_deg {
                    return Ok(w);
                }
                tried.push(format!("{:.1}", w.culmination_elevation_deg));
            }
            prev = Some(s);
        }
        Err(OrbitError::NoPass(format!(
            "{} over ({}, {}) between {start_min} and {end} min after the epoch: no pass culminates at or above {min_peak_elevation_deg} deg (culminations found: [{}] deg)",
            self.set.name(),
            self.frame.site.latitude_deg,
            self.frame.site.longitude_deg,
            tried.join(", ")
        )))
    }

    /// The pass of one above-horizon run of samples (rise first, set last).
    fn window(&self, run: &[PassSample]) -> Result<PassWindow, OrbitError> {
        let (first, last) = match (run.first(), run.last()) {
            (Some(a), Some(b)) => (*a, *b),
            _ => return Err(failed("pass search", "an empty pass")),
        };
        let (culmination_min, culmination_elevation_deg) =
            best_extremum(run, |s| s.el, |x| Ok(-self.elevation(x)?), Extremum::Max)?;
        let (closest_min, closest_range_m) =
            best_extremum(run, |s| s.r, |x| self.range(x), Extremum::Min)?;
        Ok(PassWindow {
            rise_min: first.t,
            set_min: last.t,
            culmination_min,
            culmination_elevation_deg,
            closest_min,
            closest_elevation_deg: self.elevation(closest_min)?,
            closest_range_m,
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Extremum {
    Max,
    Min,
}

/// The best extremum of a sampled smooth function over a run of samples: every sampled
/// local extremum (the run's ends included, compared with their one neighbour) refined
/// by golden-section search of `cost` (the function, negated for a maximum) over the
/// neighbouring steps, then to its stationary point ([`stationary_point`]); the instant
/// and the function's value there.
fn best_extremum(
    run: &[PassSample],
    value: impl Fn(&PassSample) -> f64,
    cost: impl Fn(f64) -> Result<f64, OrbitError>,
    kind: Extremum,
) -> Result<(f64, f64), OrbitError> {
    let sign = if kind == Extremum::Max { -1.0 } else { 1.0 };
    let c = |i: usize| sign * value(&run[i]);
    let mut best: Option<(f64, f64)> = None; // (cost, t)
    for i in 0..run.len() {
        let left_ok = i == 0 || c(i) <= c(i - 1);
        let right_ok = i + 1 == run.len() || c(i) <= c(i + 1);
        if !(left_ok && right_ok) {
            continue;
        }
        let lo = run[i.saturating_sub(1)].t;
        let hi = run[(i + 1).min(run.len() - 1)].t;
        let (t, f) = golden_min(&cost, lo, hi, (run[i].t, c(i)))?;
        let (t, f) = stationary_point(&cost, t, run[0].t, run[run.len() - 1].t)?.unwrap_or((t, f));
        if best.is_none_or(|(bf, _)| f < bf) {
            best = Some((f, t));
        }
    }
    let (f, t) = best.ok_or_else(|| failed("pass search", "no extremum in a pass"))?;
    Ok((t, sign * f))
}

/// The radar looking at a pass: the radio axis pointed at one point of it, and the
/// object's antenna-frame motion (steps 1–4).
#[derive(Debug, Clone)]
pub struct OrbitTrack {
    observer: Observer,
    station: Station,
    /// Pointing instant, minutes after the epoch (t = 0 of the pass clock).
    pub pointing_min: f64,
    /// The pass searched for (None when pointing at a given time).
    pub pass: Option<PassWindow>,
    e_r: [f64; 3],
    e_x: [f64; 3],
    e_y: [f64; 3],
}

impl OrbitTrack {
    /// Point the radio axis at `pointing`, offset so that the object is at the
    /// picture-plane point `offset_m` = (X0, Y0) at that instant.
    pub fn new(
        set: ElementSet,
        site: Site,
        pointing: Pointing,
        search: &PassSearch,
        offset_m: [f64; 2],
    ) -> Result<Self, OrbitError> {
        let observer = Observer {
            set,
            frame: SiteFrame::new(site)?,
        };
        let (pointing_min, pass) = match pointing {
            Pointing::Time { minutes } => (minutes, None),
            Pointing::Closest => {
                let p = observer.find_pass(search)?;
                // At a rise or set the bisected elevation is 0 to ~1e-13°.
                if p.closest_elevation_deg < HORIZON_DEG {
                    return Err(OrbitError::NoPass(format!(
                        "the least range of {}'s pass ({:.2} to {:.2} min, culminating at {:.2} deg at {:.2} min) is on the horizon, at its rise or set: point at an elevation or a time instead",
                        observer.set.name(),
                        p.rise_min,
                        p.set_min,
                        p.culmination_elevation_deg,
                        p.culmination_min
                    )));
                }
                (p.closest_min, Some(p))
            }
            Pointing::Elevation { elevation_deg } => {
                if !(elevation_deg.is_finite() && elevation_deg > 0.0 && elevation_deg < 90.0) {
                    return Err(invalid(
                        Param::PointingElevation,
                        format!("must lie in (0, 90), got {elevation_deg}"),
                    ));
                }
                let p = observer.find_pass(search)?;
                if p.culmination_elevation_deg < elevation_deg {
                    return Err(OrbitError::NoPass(format!(
                        "the pass culminates at {:.2} deg, below the pointing elevation {elevation_deg} deg",
                        p.culmination_elevation_deg
                    )));
                }
                // The first crossing after the rise: scanned up to the culmination (where
                // the elevation is at least the target), then bisected.
                let step = PASS_SCAN_STEP_MIN;
                let mut lo = p.rise_min;
                if observer.elevation(lo)? >= elevation_deg {
                    return Err(OrbitError::NoPass(format!(
                        "{} is already above the pointing elevation {elevation_deg} deg at the search start ({lo} min): it does not rise through it in this window",
                        observer.set.name()
                    )));
                }
                let mut hi = (lo + step).min(p.culmination_min);
                while observer.elevation(hi)? < elevation_deg && hi < p.culmination_min {
                    lo = hi;
                    hi = (hi + step).min(p.culmination_min);
                }
                let t = bisect(|x| Ok(observer.elevation(x)? - elevation_deg), lo, hi)?;
                (t, Some(p))
            }
        };
        Self::at(observer, pointing_min, pass, offset_m)
    }

    /// Point the radio axis at the object's position `pointing_min` after the epoch
    /// (offset by `offset_m` as in [`OrbitTrack::new`]); `pass` is kept for reports.
    pub fn at_time(
        set: ElementSet,
        site: Site,
        pointing_min: f64,
        pass: Option<PassWindow>,
        offset_m: [f64; 2],
    ) -> Result<Self, OrbitError> {
        let observer = Observer {
            set,
            frame: SiteFrame::new(site)?,
        };
        Self::at(observer, pointing_min, pass, offset_m)
    }

    fn at(
        observer: Observer,
        pointing_min: f64,
        pass: Option<PassWindow>,
        offset_m: [f64; 2],
    ) -> Result<Self, OrbitError> {
        let site = observer.frame.site;
        let s = observer.enu(pointing_min)?;
        let r = s.position_m;
        let (_, el, range) = look_angles(r);
        if el <= 0.0 {
            return Err(OrbitError::NoPass(format!(
                "{} is below the horizon ({el:.3} deg) at {pointing_min} min after the epoch",
                observer.set.name()
            )));
        }
        for (k, v) in [(Param::OffsetX, offset_m[0]), (Param::OffsetY, offset_m[1])] {
            if !(v.is_finite() && v.abs() < 0.1 * range) {
                return Err(invalid(
                    k,
                    format!("must be finite and below 0.1 x range, got {v}"),
                ));
            }
        }
        // Fixed point: e_r = normalize(r − X0·e_x(e_r) − Y0·e_y(e_r)), so that
        // r = Z·e_r + X0·e_x + Y0·e_y with Z = r·e_r.
        let mut axis = r.map(|x| x / range);
        let mut station = station_along(site, axis)?;
        for _ in 0..50 {
            let (_, ex, ey) = axes(&station);
            let w = [0, 1, 2].map(|i| r[i] - offset_m[0] * ex[i] - offset_m[1] * ey[i]);
            let nw = norm(w);
            let next = w.map(|x| x / nw);
            let change = norm([0, 1, 2].map(|i| next[i] - axis[i]));
            axis = next;
            station = station_along(site, axis)?;
            if change < 1e-15 {
                break;
            }
        }
        let (e_r, e_x, e_y) = axes(&station);
        Ok(Self {
            observer,
            station,
            pointing_min,
            pass,
            e_r,
            e_x,
            e_y,
        })
    }

    /// The element set.
    pub fn set(&self) -> &ElementSet {
        &self.observer.set
    }
    /// The site.
    pub fn site(&self) -> Site {
        self.observer.frame.site
    }
    /// The station (radio axis and picture-plane axes, SPEC B.3).
    pub fn station(&self) -> &Station {
        &self.station
    }

    /// ENU state `t_s` seconds after the pointing instant.
    pub fn enu(&self, t_s: f64) -> Result<StateVector, OrbitError> {
        self.observer.enu(self.pointing_min + t_s / 60.0)
    }

    /// Antenna-frame state (components along e_x, e_y, e_r) `t_s` after the pointing
    /// instant.
    pub fn antenna(&self, t_s: f64) -> Result<StateVector, OrbitError> {
        let s = self.enu(t_s)?;
        let f = |v: [f64; 3]| [dot(v, self.e_x), dot(v, self.e_y), dot(v, self.e_r)];
        Ok(StateVector {
            position_m: f(s.position_m),
            velocity_mps: f(s.velocity_mps),
        })
    }
}

fn station_along(site: Site, u: [f64; 3]) -> Result<Station, OrbitError> {
    let (az, el, _) = look_angles(u);
    Station::new(site, az, el).map_err(|e| failed("radio axis", e.to_string()))
}

fn axes(st: &Station) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let (r, x, y) = st.axes();
    (r.to_array(), x.to_array(), y.to_array())
}

/// A root of `f` in [lo, hi] (signs differ or one is zero), 100 halvings.
fn bisect(
    f: impl Fn(f64) -> Result<f64, OrbitError>,
    mut lo: f64,
    mut hi: f64,
) -> Result<f64, OrbitError> {
    let neg_lo = f(lo)? < 0.0;
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if (f(mid)? < 0.0) == neg_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Central-difference step of [`stationary_point`], minutes (0.1 s).
const STATIONARY_STEP_MIN: f64 = 0.1 / 60.0;
/// The step of its curvature estimate, minutes (1 s).
const CURVATURE_STEP_MIN: f64 = 1.0 / 60.0;

/// The stationary point of `f` near `t` (a golden-section minimum) by Newton steps on the
/// central difference of `f` itself, (f(t + h) − f(t − h))/2h with h = 0.1 s, and its
/// curvature over 1 s, all evaluated inside [lo, hi] (the pass); None within 1 s of an
/// end, where the curvature is not positive or where the steps do not settle within 1 s
/// of `t`.
///
/// The golden-section search alone is limited by the rounding noise δ of `f`
/// (δt ≈ √(2δ/f̈)); the difference's root by δ/(2h·f̈) and by its truncation,
/// h²·|f⃛|/(6 f̈), both below a microsecond on LEO and Molniya passes.
fn stationary_point(
    f: impl Fn(f64) -> Result<f64, OrbitError>,
    t: f64,
    lo: f64,
    hi: f64,
) -> Result<Option<(f64, f64)>, OrbitError> {
    let (h, big) = (STATIONARY_STEP_MIN, CURVATURE_STEP_MIN);
    let inside = |x: f64| x - big >= lo && x + big <= hi;
    let mut x = t;
    for _ in 0..8 {
        if !inside(x) {
            return Ok(None);
        }
        let f0 = f(x)?;
        let slope = (f(x + h)? - f(x - h)?) / (2.0 * h);
        let curvature = (f(x + big)? + f(x - big)? - 2.0 * f0) / (big * big);
        if !(curvature > 0.0 && slope.is_finite()) {
            return Ok(None);
        }
        let dx = -slope / curvature;
        x += dx;
        if (x - t).abs() > big || !x.is_finite() {
            return Ok(None);
        }
        if dx.abs() < REFINE_TOLERANCE_MIN {
            return Ok(if inside(x) { Some((x, f(x)?)) } else { None });
        }
    }
    Ok(None)
}

/// The minimum of `f` on [lo, hi] by golden-section search, started from a known point
/// `inside` = (t, f(t)) of the bracket (a sample), to a bracket of
/// [`REFINE_TOLERANCE_MIN`]: the instant and f there. `f` is taken to be unimodal on the
/// bracket; the result is never worse than `inside` (nor than the ends, which a minimum at
/// an end converges to).
fn golden_min(
    f: impl Fn(f64) -> Result<f64, OrbitError>,
    mut lo: f64,
    mut hi: f64,
    inside: (f64, f64),
) -> Result<(f64, f64), OrbitError> {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut best = inside;
    let mut keep = |t: f64, v: f64| {
        if v < best.1 {
            best = (t, v);
        }
    };
    let mut a = hi - g * (hi - lo);
    let mut b = lo + g * (hi - lo);
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    keep(a, fa);
    keep(b, fb);
    for _ in 0..200 {
        if hi - lo <= REFINE_TOLERANCE_MIN {
            break;
        }
        if fa < fb {
            hi = b;
            b = a;
            fb = fa;
            a = hi - g * (hi - lo);
            fa = f(a)?;
            keep(a, fa);
        } else {
            lo = a;
            a = b;
            fa = fb;
            b = lo + g * (hi - lo);
            fb = f(b)?;
            keep(b, fb);
        }
    }
    for t in [lo, hi] {
        let v = f(t)?;
        keep(t, v);
    }
    Ok(best)
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const ISS: &str = include_str!("../../../scenarios/elements/iss-2008.tle");
    const ISS_OMM: &str = include_str!("../../../scenarios/elements/iss-2008.omm.json");
    const VALLADO: &str = include_str!("../../../scenarios/elements/vallado-leo.tle");
    const ORACLE: &str = include_str!("../../../scenarios/elements/oracle-python-sgp4.json");

    fn set(text: &str, object: Option<&str>) -> ElementSet {
        select(parse_element_sets(text, "t.tle").unwrap(), object, "t.tle").unwrap()
    }

    #[test]
    fn sgp4_matches_vallado_verification_output() {
        // Vallado's tcppver.out (via the sgp4 crate's tests/test_cases.toml): km, km/s.
        let cases = [
            (
                "DELTA 1 DEB",
                0.0,
                [3988.31022699, 5498.96657235, 0.90055879],
                [-3.290032738, 2.357652820, 6.496623475],
            ),
            (
                "DELTA 1 DEB",
                120.0,
                [-3935.69800083, 409.10980837, 5471.33577327],
                [-3.374784183, -6.635211043, -1.942056221],
            ),
            (
                "CBERS 2",
                0.0,
                [-2715.28237486, -6619.26436889, -0.01341443],
                [-1.008587273, 0.422782003, 7.385272942],
            ),
        ];
        for (name, t, r, v) in cases {
            let s = set(VALLADO, Some(name)).teme(t).unwrap();
            for k in 0..3 {
                assert!(
                    (s.position_m[k] - r[k] * 1e3).abs() < 1e-3,
                    "{name} {t} r{k}"
                );
                assert!(
                    (s.velocity_mps[k] - v[k] * 1e3).abs() < 1e-6,
                    "{name} {t} v{k}"
                );
            }
        }
    }

    #[test]
    fn frames_match_the_python_oracle() {
        // tests/python/check_orbit_sgp4.py: pip sgp4 + its own GMST, ECEF and ENU formulas.
        let o: serde_json::Value = serde_json::from_str(ORACLE).unwrap();
        let site = Site {
            latitude_deg: o["site"]["latitude_deg"].as_f64().unwrap(),
            longitude_deg: o["site"]["longitude_deg"].as_f64().unwrap(),
            height_m: o["site"]["height_m"].as_f64().unwrap(),
        };
        let frame = SiteFrame::new(site).unwrap();
        let arr = |v: &serde_json::Value| -> [f64; 3] { [0, 1, 2].map(|i| v[i].as_f64().unwrap()) };
        let mut n = 0;
        for s in o["sets"].as_array().unwrap() {
            let text = if s["file"].as_str().unwrap().ends_with("iss-2008.tle") {
                ISS
            } else {
                VALLADO
            };
            let es = set(text, s["name"].as_str());
            for st in s["states"].as_array().unwrap() {
                let t = st["minutes"].as_f64().unwrap();
                let teme = es.teme(t).unwrap();
                let want = arr(&st["teme_position_km"]).map(|x| x * 1e3);
                for k in 0..3 {
                    // Same algorithm, two implementations: sub-millimetre.
                    assert!(
                        (teme.position_m[k] - want[k]).abs() < 1e-3,
                        "{} {t}",
                        es.name()
                    );
                }
                // IAU-82 GMST reaches ~2e7 rad before the modulo: f64 leaves a few 1e-9
                // rad, i.e. a few cm at LEO radius, in either implementation.
                assert!((es.gmst_rad(t) - st["gmst_rad"].as_f64().unwrap()).abs() < 1e-8);
                let ecef = es.ecef(t).unwrap();
                let (wp, wv) = (arr(&st["ecef_position_m"]), arr(&st["ecef_velocity_mps"]));
                for k in 0..3 {
                    assert!((ecef.position_m[k] - wp[k]).abs() < 0.1);
                    assert!((ecef.velocity_mps[k] - wv[k]).abs() < 1e-4);
                }
                let enu = frame.enu(&ecef);
                let (wp, wv) = (arr(&st["enu_position_m"]), arr(&st["enu_velocity_mps"]));
                for k in 0..3 {
                    assert!((enu.position_m[k] - wp[k]).abs() < 0.1);
                    assert!((enu.velocity_mps[k] - wv[k]).abs() < 1e-4);
                }
                let (az, el, r) = look_angles(enu.position_m);
                // 0.1 m at up to 8000 km: < 1e-6 degree.
                assert!((el - st["elevation_deg"].as_f64().unwrap()).abs() < 1e-6);
                assert!((az - st["azimuth_deg"].as_f64().unwrap()).abs() < 1e-6);
                assert!((r - st["range_m"].as_f64().unwrap()).abs() < 0.1);
                n += 1;
            }
        }
        assert_eq!(n, 15);
    }

    #[test]
    fn omm_and_tle_give_the_same_orbit() {
        let a = set(ISS, None);
        let b = set(ISS_OMM, None);
        assert_eq!(a.norad_id(), 25544);
        assert_eq!(b.name(), "ISS (ZARYA)");
        assert_eq!(a.epoch_utc(), "2008-09-20T12:25:40.104192Z");
        for t in [0.0, 90.0] {
            let (x, y) = (a.teme(t).unwrap(), b.teme(t).unwrap());
            for k in 0..3 {
                assert!((x.position_m[k] - y.position_m[k]).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn bad_element_sets_name_file_and_line() {
        // A wrong checksum on line 2 of the TLE (file line 3).
        let bad = ISS.replace("15.72125391563537", "15.72125391563538");
        let e = parse_element_sets(&bad, "iss.tle").unwrap_err().to_string();
        assert!(
            e.starts_with("iss.tle: line 3:") && e.contains("checksum"),
            "{e}"
        );
        let bad = ISS.replace(
            "1 25544U 98067A   08264.51782528",
            "1 25544U 98067A   08264.5178x528",
        );
        let e = parse_element_sets(&bad, "iss.tle").unwrap_err().to_string();
        assert!(e.starts_with("iss.tle: line 2:"), "{e}");
        let only1: String = ISS.lines().take(2).collect::<Vec<_>>().join("\n");
        let e = parse_element_sets(&only1, "a.tle").unwrap_err().to_string();
        assert!(e.contains("a.tle: line 2") && e.contains("line 2"), "{e}");
        let e = parse_element_sets("# nothing\n\n", "e.tle")
            .unwrap_err()
            .to_string();
        assert!(e.contains("e.tle") && e.contains("no element set"), "{e}");
        let e = parse_element_sets("[{\"OBJECT_NAME\": 3}]", "o.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("o.json") && e.contains("OMM record 1"), "{e}");
        let e = parse_element_sets("[{\n\"OBJECT_NAME\": }]", "o.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("o.json: line 2"), "{e}");
        let sets = parse_element_sets(VALLADO, "v.tle").unwrap();
        let e = select(sets.clone(), None, "v.tle").unwrap_err().to_string();
        assert!(e.contains("DELTA 1 DEB") && e.contains("object"), "{e}");
        assert_eq!(
            select(sets.clone(), Some("28057"), "v.tle").unwrap().name(),
            "CBERS 2"
        );
        assert!(select(sets, Some("hubble"), "v.tle").is_err());
    }

    /// `line` with its checksum (column 69) recomputed: the digits' sum plus one per
    /// minus sign, modulo 10.
    fn with_checksum(line: &str) -> String {
        let body = &line[..68];
        let sum: u32 = body
            .chars()
            .map(|c| c.to_digit(10).unwrap_or(u32::from(c == '-')))
            .sum();
        format!("{body}{}", sum % 10)
    }

    #[test]
    fn out_of_range_elements_are_refused_naming_line_and_field() {
        let l2 = "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537";
        let cases = [
            (
                "  51.6416",
                " 251.6416",
                "inclination (line 2, columns 9-16) 251.6416",
            ),
            (
                "247.4627",
                "360.0000",
                "right ascension of the ascending node",
            ),
            (
                "130.5360",
                "365.0000",
                "argument of perigee (line 2, columns 35-42) 365",
            ),
            (
                "325.0288",
                "400.0000",
                "mean anomaly (line 2, columns 44-51) 400",
            ),
            (
                "15.72125391",
                "00.00000000",
                "mean motion (line 2, columns 53-63) 0",
            ),
        ];
        for (from, to, want) in cases {
            let bad = with_checksum(&l2.replacen(from, to, 1));
            assert_eq!(bad.len(), 69, "{bad}");
            let text = ISS.replace(l2, &bad);
            let e = parse_element_sets(&text, "iss.tle")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("iss.tle: line 3: "), "{e}");
            assert!(e.contains(want) && e.contains("is outside"), "{e}");
        }
        // Negative ones, which the fixed-width fields also hold.
        let bad = with_checksum(&l2.replacen("  51.6416", " -51.6416", 1));
        let e = parse_element_sets(&ISS.replace(l2, &bad), "iss.tle")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3") && e.contains("inclination") && e.contains("[0, 180]"),
            "{e}"
        );
        // A wrong checksum on line 1 too (the sgp4 parser's check).
        let bad = ISS.replace("0  2927", "0  2928");
        let e = parse_element_sets(&bad, "iss.tle").unwrap_err().to_string();
        assert!(
            e.starts_with("iss.tle: line 2:") && e.contains("checksum"),
            "{e}"
        );
        // OMM: the line of the keyword.
        for (from, to, line, key) in [
            (
                "\"INCLINATION\": 51.6416",
                "\"INCLINATION\": 251.6",
                7,
                "INCLINATION 251.6",
            ),
            (
                "\"ECCENTRICITY\": 0.0006703",
                "\"ECCENTRICITY\": 1.2",
                6,
                "ECCENTRICITY 1.2",
            ),
            (
                "\"MEAN_MOTION\": 15.72125391",
                "\"MEAN_MOTION\": -15.7",
                5,
                "MEAN_MOTION -15.7",
            ),
            (
                "\"RA_OF_ASC_NODE\": 247.4627",
                "\"RA_OF_ASC_NODE\": \"-1\"",
                8,
                "RA_OF_ASC_NODE -1",
            ),
        ] {
            let text = ISS_OMM.replace(from, to);
            assert_ne!(text, ISS_OMM);
            let e = parse_element_sets(&text, "iss.json")
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(&format!("iss.json: line {line}: OMM record 1: {key}")),
                "{e}"
            );
        }
        // The second record of an array is named as such, at its own line.
        let one = ISS_OMM.trim().trim_start_matches('[').trim_end_matches(']');
        let two = format!("[{one},\n{}]", one.replace("51.6416", "190.0"));
        let e = parse_element_sets(&two, "two.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("two.json: line 26: OMM record 2: INCLINATION 190"),
            "{e}"
        );
        // XML and KVN OMMs are named as such.
        for text in ["<?xml version=\"1.0\"?>\n<omm/>", "CCSDS_OMM_VERS = 2.0\n"] {
            let e = parse_element_sets(text, "x.omm").unwrap_err().to_string();
            assert!(e.contains("x.omm") && e.contains("XML or KVN"), "{e}");
        }
        // In range at the edges.
        let edge = with_checksum(&l2.replacen("  51.6416", " 180.0000", 1));
        assert!(parse_element_sets(&ISS.replace(l2, &edge), "iss.tle").is_ok());
    }

    #[test]
    fn ut1_minus_utc_turns_the_object_by_the_earth_rotation_angle() {
        // A DUT1 error ε turns the object's ECEF position about the axis by ω⊕·ε: the
        // site-relative position moves by ω⊕·ε·ρ, ρ the object's distance from the axis.
        let w = EARTH_ROTATION_RAD_S;
        for (name, lat, lon, t, eps, at_least_m) in [
            // Near apogee (the pass's culmination, 939.45 min, ρ = 22 000 km): 314 m at
            // the DUT1 of its epoch, 0.196 s.
            ("MOLNIYA 2-14", 50.0, 30.5, 939.45, 0.196, 300.0),
            // Geosynchronous at the largest |DUT1|: 2.8 km, not "~0.5 km".
            ("NORAD 24208", -33.9, 151.2, 1072.1, 0.9, 2700.0),
        ] {
            let a = observer(HIGH, name, lat, lon);
            let b = Observer {
                set: a.set.clone().with_ut1_minus_utc(eps).unwrap(),
                frame: a.frame.clone(),
            };
            let (pa, pb) = (a.enu(t).unwrap().position_m, b.enu(t).unwrap().position_m);
            let moved = norm([0, 1, 2].map(|i| pb[i] - pa[i]));
            let e = a.set.ecef(t).unwrap().position_m;
            let want = w * eps * e[0].hypot(e[1]);
            assert!(
                (moved / want - 1.0).abs() < 1e-4,
                "{name}: {moved} vs {want}"
            );
            assert!(moved > at_least_m, "{name}: {moved} m");
            // Exactly the pass seen from the site moved east by ω⊕·ε in longitude.
            let east = Observer {
                set: a.set.clone(),
                frame: SiteFrame::new(Site {
                    latitude_deg: lat,
                    longitude_deg: lon + (w * eps).to_degrees(),
                    height_m: 0.0,
                })
                .unwrap(),
            };
            for dt in [-30.0, 0.0, 30.0] {
                let (pb, pe) = (
                    b.enu(t + dt).unwrap().position_m,
                    east.enu(t + dt).unwrap().position_m,
                );
                let d = norm([0, 1, 2].map(|i| pb[i] - pe[i]));
                assert!(d < 1e-2, "{name} {dt}: {d} m");
            }
        }
        // Zero leaves the sidereal time of UT1 = UTC; outside ±0.9 s, or not finite, refused.
        let s = set(ISS, None);
        let z = s.clone().with_ut1_minus_utc(0.0).unwrap();
        assert_eq!(z.gmst_rad(123.4).to_bits(), s.gmst_rad(123.4).to_bits());
        for bad in [0.95, -1.0, f64::NAN, f64::INFINITY] {
            let e = s.clone().with_ut1_minus_utc(bad).unwrap_err().to_string();
            assert!(e.contains("ut1_minus_utc_s") && e.contains("0.9"), "{e}");
        }
    }

    #[test]
    fn pass_selection_matches_skyfield() {
        // tests/python/check_orbit_sgp4.py --write-passes: skyfield's `find_events` and
        // its own altitude and distance (TEME -> ITRS -> a WGS84 topocentre), refined;
        // the same UT1 - UTC given to both.
        const SKYFIELD: &str =
            include_str!("../../../scenarios/elements/oracle-skyfield-passes.json");
        let o: serde_json::Value = serde_json::from_str(SKYFIELD).unwrap();
        let f = |v: &serde_json::Value| v.as_f64().unwrap();
        let mut n = 0;
        for c in o["cases"].as_array().unwrap() {
            let file = c["file"].as_str().unwrap();
            let text = match file.rsplit('/').next().unwrap() {
                "iss-2008.tle" => ISS,
                "vallado-leo.tle" => VALLADO,
                "vallado-high.tle" => HIGH,
                other => panic!("{other}"),
            };
            let sky = &c["skyfield"];
            let es = set(text, c["object"].as_str())
                .with_ut1_minus_utc(f(&sky["ut1_minus_utc_s"]))
                .unwrap();
            let name = es.name();
            let obs = Observer {
                set: es,
                frame: SiteFrame::new(Site {
                    latitude_deg: f(&c["site"]["latitude_deg"]),
                    longitude_deg: f(&c["site"]["longitude_deg"]),
                    height_m: f(&c["site"]["height_m"]),
                })
                .unwrap(),
            };
            let p = obs
                .find_pass(&PassSearch {
                    start_min: f(&c["search_start_min"]),
                    span_min: f(&c["search_span_min"]),
                    min_peak_elevation_deg: f(&c["min_peak_elevation_deg"]),
                })
                .unwrap();
            let d_el = p.culmination_elevation_deg - f(&sky["culmination_elevation_deg"]);
            let d_tc = (p.culmination_min - f(&sky["culmination_min"])) * 60.0;
            let d_fe = (p.culmination_min - f(&sky["find_events"]["culmination_min"])) * 60.0;
            let d_rise = (p.rise_min - f(&sky["rise_min"])) * 60.0;
            let d_set = (p.set_min - f(&sky["set_min"])) * 60.0;
            let curv = f(&sky["elevation_second_derivative_degps2"]).abs();
            let why = format!("{name} ({}): {p:?}", c["why"]);
            // The two chains agree to ~1e-10° (measured 4e-10°); two maximisers of
            // functions that agree to δ = 1e-9° may differ by √(2δ/|ë|) in time: 0.3 ms
            // on a LEO pass, 0.1 s on the flat top of a Molniya apogee (measured 0.02 s).
            assert!(d_el.abs() < 1e-8, "culmination elevation {d_el} deg: {why}");
            let tol_tc = (2.0 * 1e-9 / curv).sqrt().max(1e-4);
            assert!(
                d_tc.abs() < tol_tc,
                "culmination {d_tc} s (tol {tol_tc}): {why}"
            );
            // find_events itself stops at half a second.
            assert!(d_fe.abs() < 0.5, "find_events culmination {d_fe} s: {why}");
            // Rise and set are steep: 2e-5 s measured.
            assert!(
                d_rise.abs() < 1e-4 && d_set.abs() < 1e-4,
                "rise {d_rise} s, set {d_set} s: {why}"
            );
            match sky["closest"].as_object() {
                Some(cl) => {
                    let d_t = (p.closest_min - f(&cl["closest_min"])) * 60.0;
                    let d_r = p.closest_range_m - f(&cl["closest_range_m"]);
                    // Ranges agree to ~1e-5 m, the noise δ of either: √(2δ/r̈) in time
                    // (0.6 ms in LEO, 0.06 s at the 5 mm/s² of an inclined GEO orbit).
                    let rdd = f(&cl["range_second_derivative_mps2"]);
                    let tol_t = (2.0 * 1e-5 / rdd).sqrt().max(1e-4);
                    assert!(d_t.abs() < tol_t, "closest {d_t} s (tol {tol_t}): {why}");
                    assert!(d_r.abs() < 1e-3, "least range {d_r} m: {why}");
                }
                // The least range at the rise or set, on the horizon.
                None => assert!(p.closest_elevation_deg.abs() < HORIZON_DEG, "{why}"),
            }
            n += 1;
        }
        assert_eq!(n, 10);
    }

    #[test]
    fn a_pass_search_longer_than_a_year_is_refused() {
        let obs = observer(ISS, "ISS (ZARYA)", 50.0, 30.5);
        for (span, min) in [(1e9, 20.0), (f64::INFINITY, 20.0), (1440.0, f64::NAN)] {
            let e = obs
                .find_pass(&PassSearch {
                    start_min: 0.0,
                    span_min: span,
                    min_peak_elevation_deg: min,
                })
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("invalid "), "{e}");
        }
        let e = obs
            .find_pass(&PassSearch {
                start_min: 0.0,
                span_min: 1e9,
                min_peak_elevation_deg: 20.0,
            })
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("search_span_min") && e.contains("one year"),
            "{e}"
        );
    }

    #[test]
    fn site_enu_matches_the_textbook_rotation() {
        // ENU = R(lat, lon)·(r − r_site), r_site from the WGS84 ellipsoid formula.
        let site = Site {
            latitude_deg: -33.9,
            longitude_deg: 151.2,
            height_m: 40.0,
        };
        let f = SiteFrame::new(site).unwrap();
        let (lat, lon) = (
            site.latitude_deg.to_radians(),
            site.longitude_deg.to_radians(),
        );
        let a = 6_378_137.0;
        let fl = 1.0 / 298.257_223_563;
        let e2 = fl * (2.0 - fl);
        let nn = a / (1.0 - e2 * lat.sin().powi(2)).sqrt();
        let rs = [
            (nn + site.height_m) * lat.cos() * lon.cos(),
            (nn + site.height_m) * lat.cos() * lon.sin(),
            (nn * (1.0 - e2) + site.height_m) * lat.sin(),
        ];
        let p = [-4.0e6, 3.0e6, -4.5e6];
        let d = [0, 1, 2].map(|i| p[i] - rs[i]);
        let want = [
            -lon.sin() * d[0] + lon.cos() * d[1],
            -lat.sin() * lon.cos() * d[0] - lat.sin() * lon.sin() * d[1] + lat.cos() * d[2],
            lat.cos() * lon.cos() * d[0] + lat.cos() * lon.sin() * d[1] + lat.sin() * d[2],
        ];
        let got = f.enu(&StateVector {
            position_m: p,
            velocity_mps: [0.0; 3],
        });
        for k in 0..3 {
            assert!((got.position_m[k] - want[k]).abs() < 1e-6, "{k}");
        }
        assert!(SiteFrame::new(Site {
            latitude_deg: 91.0,
            ..site
        })
        .is_err());
    }

    proptest! {
        #[test]
        fn teme_ecef_round_trip(
            x in -8e6..8e6f64, y in -8e6..8e6f64, z in -8e6..8e6f64,
            vx in -8e3..8e3f64, vy in -8e3..8e3f64, vz in -8e3..8e3f64,
            th in 0.0..std::f64::consts::TAU,
        ) {
            let s = StateVector { position_m: [x, y, z], velocity_mps: [vx, vy, vz] };
            let e = teme_to_ecef(s, th);
            let b = ecef_to_teme(e, th);
            for k in 0..3 {
                prop_assert!((b.position_m[k] - s.position_m[k]).abs() < 1e-8);
                prop_assert!((b.velocity_mps[k] - s.velocity_mps[k]).abs() < 1e-11);
            }
            // A rotation keeps |r|; the z components are unchanged.
            let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            prop_assert!((n(e.position_m) - n(s.position_m)).abs() < 1e-8);
            prop_assert_eq!(e.position_m[2], z);
        }
    }

    #[test]
    fn pass_over_the_site_points_above_the_horizon() {
        let site = Site {
            latitude_deg: 50.0,
            longitude_deg: 30.5,
            height_m: 180.0,
        };
        let search = PassSearch {
            start_min: 0.0,
            span_min: 1440.0,
            min_peak_elevation_deg: 20.0,
        };
        let tr =
            OrbitTrack::new(set(ISS, None), site, Pointing::Closest, &search, [0.0, 0.0]).unwrap();
        let p = tr.pass.unwrap();
        // The python scan (15 s steps) finds this pass's closest sample at 360.00 min, 57.4°.
        assert!((p.closest_min - 360.0).abs() < 0.25, "{p:?}");
        assert!((p.closest_elevation_deg - 57.4).abs() < 0.5, "{p:?}");
        assert!(p.rise_min < p.closest_min && p.closest_min < p.set_min);
        let s = tr.enu(0.0).unwrap();
        let (_, el, r) = look_angles(s.position_m);
        assert!(el > 0.0 && (el - p.closest_elevation_deg).abs() < 1e-9);
        // On the axis at t = 0, and at closest approach the range's own rate vanishes
        // (its central difference over ±0.1 s; SGP4's velocity, not quite the derivative
        // of its position, leaves a few mm/s of range rate there).
        let a = tr.antenna(0.0).unwrap();
        assert!(a.position_m[0].abs() < 1e-6 && a.position_m[1].abs() < 1e-6);
        assert!((a.position_m[2] - r).abs() < 1e-6);
        let range = |t: f64| norm(tr.enu(t).unwrap().position_m);
        let rate = (range(0.1) - range(-0.1)) / 0.2;
        assert!(rate.abs() < 1e-3, "{rate} m/s");
        assert!(a.velocity_mps[2].abs() < 1e-2, "{:?}", a.velocity_mps);
        // Rising through 30°: elevation 30° there, range decreasing.
        let tr = OrbitTrack::new(
            set(ISS, None),
            site,
            Pointing::Elevation {
                elevation_deg: 30.0,
            },
            &search,
            [0.0, 0.0],
        )
        .unwrap();
        let (_, el, _) = look_angles(tr.enu(0.0).unwrap().position_m);
        assert!((el - 30.0).abs() < 1e-9);
        assert!(tr.antenna(0.0).unwrap().velocity_mps[2] < -1000.0);
        // An offset axis: the object at (X0, Y0) in the picture plane at t = 0.
        let tr = OrbitTrack::new(
            set(ISS, None),
            site,
            Pointing::Closest,
            &search,
            [1500.0, -700.0],
        )
        .unwrap();
        let a = tr.antenna(0.0).unwrap();
        assert!((a.position_m[0] - 1500.0).abs() < 1e-6 && (a.position_m[1] + 700.0).abs() < 1e-6);
        // Below the horizon / no pass high enough: errors.
        assert!(OrbitTrack::new(
            set(ISS, None),
            site,
            Pointing::Time { minutes: 0.0 },
            &search,
            [0.0; 2]
        )
        .is_err());
        let high = PassSearch {
            min_peak_elevation_deg: 89.0,
            ..search
        };
        let e =
            OrbitTrack::new(set(ISS, None), site, Pointing::Closest, &high, [0.0; 2]).unwrap_err();
        assert!(e.to_string().contains("no pass"), "{e}");
    }

    const HIGH: &str = include_str!("../../../scenarios/elements/vallado-high.tle");

    fn observer(text: &str, object: &str, latitude_deg: f64, longitude_deg: f64) -> Observer {
        Observer {
            set: set(text, Some(object)),
            frame: SiteFrame::new(Site {
                latitude_deg,
                longitude_deg,
                height_m: 0.0,
            })
            .unwrap(),
        }
    }

    /// The least-range instant found independently: a least-squares cubic through the
    /// range (from SGP4 positions only) sampled every 10 ms over ±`w_s` around `t_min`,
    /// and the root of its derivative nearest `t_min` (minutes).
    fn least_range_by_fit(obs: &Observer, t_min: f64, w_s: f64) -> f64 {
        let n = 401;
        let mut ata = [[0.0f64; 4]; 4];
        let mut atb = [0.0f64; 4];
        for i in 0..n {
            let u = -w_s + 2.0 * w_s * i as f64 / (n - 1) as f64;
            let r = obs.range(t_min + u / 60.0).unwrap();
            let row = [1.0, u, u * u, u * u * u];
            for a in 0..4 {
                for b in 0..4 {
                    ata[a][b] += row[a] * row[b];
                }
                atb[a] += row[a] * r;
            }
        }
        for c in 0..4 {
            for r in c + 1..4 {
                let f = ata[r][c] / ata[c][c];
                for k in 0..4 {
                    ata[r][k] -= f * ata[c][k];
                }
                atb[r] -= f * atb[c];
            }
        }
        let mut x = [0.0; 4];
        for c in (0..4).rev() {
            let s: f64 = (c + 1..4).map(|k| ata[c][k] * x[k]).sum();
            x[c] = (atb[c] - s) / ata[c][c];
        }
        // x1 + 2·x2·u + 3·x3·u² = 0.
        let (a, b, c) = (3.0 * x[3], 2.0 * x[2], x[1]);
        let d = (b * b - 4.0 * a * c).sqrt();
        let u = [(-b + d) / (2.0 * a), (-b - d) / (2.0 * a), -c / b]
            .into_iter()
            .filter(|u| u.is_finite())
            .fold(
                f64::INFINITY,
                |m: f64, u| if u.abs() < m.abs() { u } else { m },
            );
        t_min + u / 60.0
    }

    #[test]
    fn a_molniya_pass_culminating_above_the_limit_is_found() {
        // MOLNIYA 2-14 from 50° N, 30.5° E: the pass from 713.4 to 1360.3 min climbs to
        // 65.5° near apogee (python skyfield `find_events`: culmination 939.4 min, 65.5°),
        // but its least range is at the rise, on the horizon. The elevation limit is a
        // limit on the culmination.
        let obs = observer(HIGH, "MOLNIYA 2-14", 50.0, 30.5);
        let search = PassSearch {
            start_min: 600.0,
            span_min: 840.0,
            min_peak_elevation_deg: 30.0,
        };
        let p = obs
            .find_pass(&search)
            .expect("the pass culminating at 65.5 deg");
        assert!((p.rise_min - 713.38).abs() < 0.01, "{p:?}");
        assert!((p.set_min - 1360.3).abs() < 0.05, "{p:?}");
        assert!((p.culmination_min - 939.4).abs() < 0.1, "{p:?}");
        assert!((p.culmination_elevation_deg - 65.5).abs() < 0.05, "{p:?}");
        assert!(p.closest_elevation_deg < HORIZON_DEG, "{p:?}");
        assert_is_the_greatest_elevation(&obs, &p);
        // Pointing at the closest approach of that pass would look at the horizon: refused
        // with the reason; pointing at a rising elevation finds it on the way up to the
        // culmination.
        let e = OrbitTrack::new(
            obs.set.clone(),
            obs.frame.site(),
            Pointing::Closest,
            &search,
            [0.0; 2],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("on the horizon") && e.contains("65.5"), "{e}");
        let tr = OrbitTrack::new(
            obs.set.clone(),
            obs.frame.site(),
            Pointing::Elevation {
                elevation_deg: 60.0,
            },
            &search,
            [0.0; 2],
        )
        .unwrap();
        assert!(tr.pointing_min > p.rise_min && tr.pointing_min < p.culmination_min);
        assert!((obs.elevation(tr.pointing_min).unwrap() - 60.0).abs() < 1e-9);
    }

    /// The culmination is the greatest elevation of the pass: no instant of a 1 s scan
    /// of the whole pass is higher, and the elevation falls on both sides of it.
    fn assert_is_the_greatest_elevation(obs: &Observer, p: &PassWindow) {
        let el = |t: f64| obs.elevation(t).unwrap();
        let top = p.culmination_elevation_deg;
        assert!((el(p.culmination_min) - top).abs() < 1e-12, "{p:?}");
        let n = ((p.set_min - p.rise_min) * 60.0) as usize;
        for i in 0..=n {
            let t = p.rise_min + i as f64 / 60.0;
            assert!(el(t) <= top + 1e-9, "{t}: {} above {top}", el(t));
        }
        for dt_s in [0.01, 1.0, 10.0] {
            for t in [
                p.culmination_min - dt_s / 60.0,
                p.culmination_min + dt_s / 60.0,
            ] {
                if t > p.rise_min && t < p.set_min {
                    assert!(el(t) < top + 1e-10, "{t}");
                }
            }
        }
    }

    #[test]
    fn the_culmination_is_the_higher_of_two_peaks() {
        // MOLNIYA 1-36 from 50° N, 30.5° E: one pass (713.0 to 1369.6 min) with two
        // maxima (skyfield `find_events`: 68.0° at 874.1 min, 64.7° at 1213.8 min).
        let obs = observer(HIGH, "MOLNIYA 1-36", 50.0, 30.5);
        let search = PassSearch {
            start_min: 600.0,
            span_min: 840.0,
            min_peak_elevation_deg: 66.0,
        };
        let p = obs.find_pass(&search).unwrap();
        assert!((p.culmination_min - 874.1).abs() < 0.1, "{p:?}");
        assert!((p.culmination_elevation_deg - 68.0).abs() < 0.05, "{p:?}");
        assert_is_the_greatest_elevation(&obs, &p);
        // A LEO pass: culmination and closest approach within a second of each other.
        let obs = observer(ISS, "ISS (ZARYA)", 50.0, 30.5);
        let p = obs
            .find_pass(&PassSearch {
                start_min: 0.0,
                span_min: 1440.0,
                min_peak_elevation_deg: 20.0,
            })
            .unwrap();
        assert!(
            (p.culmination_min - p.closest_min).abs() * 60.0 < 1.0,
            "{p:?}"
        );
        assert!(p.culmination_elevation_deg >= p.closest_elevation_deg);
        assert_is_the_greatest_elevation(&obs, &p);
    }

    #[test]
    fn closest_approach_is_the_least_range_of_the_positions() {
        // (file, set, site, search start): eccentric passes, where SGP4's velocity is not
        // the derivative of its position to the precision a range rate near zero needs,
        // and LEO ones.
        let cases = [
            (HIGH, "MOLNIYA 1-83", 0.0, 60.0, 680.0),
            (HIGH, "MOLNIYA 2-14", 40.0, -75.0, 600.0),
            (HIGH, "MOLNIYA 1-83", 60.0, 90.0, 700.0),
            (HIGH, "MOLNIYA 2-14", -30.0, -70.0, 580.0),
            (HIGH, "MOLNIYA 1-36", -30.0, -70.0, 600.0),
            (ISS, "ISS (ZARYA)", 50.0, 30.5, 300.0),
            (VALLADO, "DELTA 1 DEB", 40.0, -75.0, 1200.0),
        ];
        for (text, name, lat, lon, start) in cases {
            let obs = observer(text, name, lat, lon);
            let search = PassSearch {
                start_min: start,
                span_min: 1440.0 - start,
                min_peak_elevation_deg: 0.0,
            };
            let p = obs.find_pass(&search).unwrap();
            assert!(p.closest_min > p.rise_min + 0.1 && p.closest_min < p.set_min - 0.1);
            let want = least_range_by_fit(&obs, p.closest_min, 2.0);
            let err_s = (p.closest_min - want) * 60.0;
            // Found to ~1 µs (the fit agrees to 5e-6 s); r·v = 0 with SGP4's velocity is
            // 0.02–0.16 s off on these passes.
            assert!(
                err_s.abs() < 1e-4,
                "{name} ({lat}, {lon}): {err_s} s from the least range"
            );
        }
    }

    #[test]
    fn a_checksum_column_that_is_not_a_digit_is_an_error_naming_the_line() {
        // Found by the `elements` fuzz target: the sgp4 crate computes `byte − b'0'` on
        // column 69 and overflows (a panic wherever overflow checks are on).
        let mut lines: Vec<String> = ISS.lines().map(str::to_string).collect();
        for (line, c) in [(2usize, '('), (2, '"'), (1, '/')] {
            let mut bad = lines.clone();
            bad[line].replace_range(68..69, &c.to_string());
            let text = bad.join("\n");
            let e = parse_element_sets(&text, "t.tle").unwrap_err().to_string();
            assert!(
                e.contains(&format!("t.tle: line {}:", line + 1)) && e.contains("checksum"),
                "{e}"
            );
        }
        lines.truncate(3);
        parse_element_sets(&lines.join("\n"), "t.tle").unwrap();
    }
}
