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
//!    time θ of the UTC instant (UT1 = UTC and polar motion neglected: together below
//!    ~0.5 km at the worst |UT1 − UTC| = 0.9 s, a common shift of the whole pass that
//!    does not change its shape):
//!
//!    ```text
//!    r_ecef = R3(θ)·r_teme,      v_ecef = R3(θ)·v_teme − ω⊕ × r_ecef,
//!    R3(θ) = [[cos θ, sin θ, 0], [−sin θ, cos θ, 0], [0, 0, 1]],   ω⊕ = 7.292115146706979e-5 rad/s
//!    ```
//!
//!    θ is `sgp4::iau_epoch_to_sidereal_time` of the instant's Julian years since J2000
//!    (θ = 67310.54841 s + (876600 h + 8640184.812866 s)·T + 0.093104 s·T² − 6.2e-6 s·T³,
//!    T in Julian centuries, converted at 240 s per degree).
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
use sguaba::systems::{Ecef as SgEcef, Wgs84};
use sguaba::Coordinate;
use thiserror::Error;
use uom::si::angle::degree;
use uom::si::f64::{Angle, Length, Velocity};
use uom::si::length::meter;
use uom::si::velocity::meter_per_second;

use crate::topocentric::{Site, Station};

sguaba::system!(
    /// The site's local east-north-up frame (sguaba's type, internal).
    struct SiteEnu using ENU
);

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
    #[error("invalid {what}: {reason}")]
    Invalid {
        /// The parameter.
        what: String,
        /// Why.
        reason: String,
    },
}

fn invalid(what: &str, reason: impl Into<String>) -> OrbitError {
    OrbitError::Invalid {
        what: what.into(),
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
    /// Where it came from, `file:line`.
    pub source: String,
}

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
            source,
        })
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
            return Err(invalid("propagation time", format!("{minutes} min")));
        }
        let p = self
            .constants
            .propagate_afspc_compatibility_mode(sgp4::MinutesSinceEpoch(minutes))
            .map_err(|e| OrbitError::Propagation {
                object: self.name(),
                minutes,
                message: e.to_string(),
            })?;
        Ok(StateVector {
            position_m: p.position.map(|x| x * 1e3),
            velocity_mps: p.velocity.map(|x| x * 1e3),
        })
    }

    /// IAU-82 GMST of the UTC instant `minutes` after the epoch, radians in [0, 2π).
    pub fn gmst_rad(&self, minutes: f64) -> f64 {
        sgp4::iau_epoch_to_sidereal_time(self.elements.epoch() + minutes / MINUTES_PER_JULIAN_YEAR)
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

/// Parse every element set of a file: TLEs (two-line, or three-line with a title line,
/// a leading `0 ` of the title dropped; blank lines and `#` comments skipped) or OMM
/// JSON (one object or an array, as CelesTrak's `FORMAT=json`). Errors name the file and
/// the line.
pub fn parse_element_sets(text: &str, source_name: &str) -> Result<Vec<ElementSet>, OrbitError> {
    let head = text.trim_start();
    if head.starts_with('[') || head.starts_with('{') {
        return parse_omm(text, source_name);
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

/// The site's frame: WGS84 site and the ECEF → ENU transform (sguaba; step 3).
#[derive(Debug, Clone)]
pub struct SiteFrame {
    site: Site,
    ecef_to_enu: RigidBodyTransform<SgEcef, SiteEnu>,
}

impl SiteFrame {
    /// The frame at `site` (latitude in [−90, 90], all finite).
    pub fn new(site: Site) -> Result<Self, OrbitError> {
        for (k, v) in [
            ("site latitude_deg", site.latitude_deg),
            ("site longitude_deg", site.longitude_deg),
            ("site height_m", site.height_m),
        ] {
            if !v.is_finite() {
                return Err(invalid(k, format!("must be finite, got {v}")));
            }
        }
        let wgs = Wgs84::builder()
            .latitude(Angle::new::<degree>(site.latitude_deg))
            .ok_or_else(|| {
                invalid(
                    "site latitude_deg",
                    format!("{} is outside [-90, 90]", site.latitude_deg),
                )
            })?
            .longitude(Angle::new::<degree>(site.longitude_deg))
            .altitude(Length::new::<meter>(site.height_m))
            .build();
        // SAFETY (sguaba's sense: frame typing, not memory): SiteEnu is by construction
        // the ENU frame at this site.
        let ecef_to_enu = unsafe { RigidBodyTransform::<SgEcef, SiteEnu>::ecef_to_enu_at(&wgs) };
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
    /// Closest approach, minutes after the epoch.
    pub closest_min: f64,
    /// Elevation at the closest approach, degrees.
    pub closest_elevation_deg: f64,
    /// Range at the closest approach, m.
    pub closest_range_m: f64,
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

    /// The first pass in `search` whose closest approach is above
    /// `min_peak_elevation_deg`: scanned at 15 s, the closest approach refined by
    /// golden-section search, rise and set by bisection.
    pub fn find_pass(&self, search: &PassSearch) -> Result<PassWindow, OrbitError> {
        let PassSearch {
            start_min,
            span_min,
            min_peak_elevation_deg,
        } = *search;
        if !(start_min.is_finite() && span_min.is_finite() && span_min > 0.0) {
            return Err(invalid(
                "pass search",
                format!("start {start_min} min, span {span_min} min"),
            ));
        }
        let step = 0.25;
        let n = (span_min / step).ceil() as usize;
        let end = start_min + span_min;
        let mut best: Option<(f64, f64)> = None; // (range, t) of the current above-horizon run
        let mut rise = start_min;
        let mut prev_up = false;
        let mut tried = Vec::new();
        for k in 0..=n {
            let t = (start_min + k as f64 * step).min(end);
            let p = self.enu(t)?.position_m;
            let (_, el, r) = look_angles(p);
            let up = el > 0.0;
            if up && !prev_up {
                rise = if k == 0 {
                    t
                } else {
                    bisect(|x| self.elevation(x), t - step, t)?
                };
                best = None;
            }
            if up && best.is_none_or(|(br, _)| r < br) {
                best = Some((r, t));
            }
            let last = k == n;
            if (prev_up && !up) || (up && last) {
                let set = if up {
                    t
                } else {
                    bisect(|x| self.elevation(x), t - step, t)?
                };
                if let Some((_, tb)) = best {
                    let lo = (tb - step).max(rise);
                    let hi = (tb + step).min(set);
                    // Closest approach: the root of the range rate r·v (exact), else
                    // (no sign change at a window edge) the golden-section minimum.
                    let rdot = |x: f64| -> Result<f64, OrbitError> {
                        let s = self.enu(x)?;
                        Ok(dot(s.position_m, s.velocity_mps))
                    };
                    let tc = if rdot(lo)? < 0.0 && rdot(hi)? > 0.0 {
                        bisect(rdot, lo, hi)?
                    } else {
                        golden_min(|x| self.range(x), lo, hi)?
                    };
                    let (_, elc, rc) = look_angles(self.enu(tc)?.position_m);
                    if elc >= min_peak_elevation_deg {
                        return Ok(PassWindow {
                            rise_min: rise,
                            set_min: set,
                            closest_min: tc,
                            closest_elevation_deg: elc,
                            closest_range_m: rc,
                        });
                    }
                    tried.push(format!("{elc:.1}"));
                }
            }
            prev_up = up;
        }
        Err(OrbitError::NoPass(format!(
            "{} over ({}, {}) between {start_min} and {end} min after the epoch: no pass culminates at or above {min_peak_elevation_deg} deg (culminations found: [{}] deg)",
            self.set.name(),
            self.frame.site.latitude_deg,
            self.frame.site.longitude_deg,
            tried.join(", ")
        )))
    }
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
                (p.closest_min, Some(p))
            }
            Pointing::Elevation { elevation_deg } => {
                if !(elevation_deg.is_finite() && elevation_deg > 0.0 && elevation_deg < 90.0) {
                    return Err(invalid(
                        "pointing_elevation_deg",
                        format!("must lie in (0, 90), got {elevation_deg}"),
                    ));
                }
                let p = observer.find_pass(search)?;
                if p.closest_elevation_deg < elevation_deg {
                    return Err(OrbitError::NoPass(format!(
                        "the pass culminates at {:.2} deg, below the pointing elevation {elevation_deg} deg",
                        p.closest_elevation_deg
                    )));
                }
                let t = bisect(
                    |x| Ok(observer.elevation(x)? - elevation_deg),
                    p.rise_min,
                    p.closest_min,
                )?;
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
        for (k, v) in [("offset_x_m", offset_m[0]), ("offset_y_m", offset_m[1])] {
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
    Station::new(site, az, el).map_err(|e| invalid("radio axis", e.to_string()))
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

/// The minimiser of a unimodal `f` on [lo, hi] by golden-section search (100 steps).
fn golden_min(
    f: impl Fn(f64) -> Result<f64, OrbitError>,
    mut lo: f64,
    mut hi: f64,
) -> Result<f64, OrbitError> {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let a = hi - g * (hi - lo);
        let b = lo + g * (hi - lo);
        if f(a)? < f(b)? {
            hi = b;
        } else {
            lo = a;
        }
    }
    Ok(0.5 * (lo + hi))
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
        // On the axis at t = 0, and at closest approach the range rate vanishes.
        let a = tr.antenna(0.0).unwrap();
        assert!(a.position_m[0].abs() < 1e-6 && a.position_m[1].abs() < 1e-6);
        assert!((a.position_m[2] - r).abs() < 1e-6);
        assert!(a.velocity_mps[2].abs() < 1e-3, "{:?}", a.velocity_mps);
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
