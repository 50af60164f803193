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
//!
//! The steps live in their own files: `elements.rs` (TLE and OMM parsing, the domain
//! checks, the choice of an object), `propagate.rs` (SGP4, TEME ↔ ECEF, the site frame),
//! `search.rs` (the pass search and its root finders) and `track.rs` (the pointed radio
//! axis and the antenna-frame motion); their public items are re-exported here.

use thiserror::Error;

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

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

mod elements;
mod propagate;
mod search;
#[cfg(test)]
mod tests;
mod track;

pub use elements::{parse_element_sets, select, ElementSet, UT1_MINUS_UTC_MAX_S};
pub use propagate::{ecef_to_teme, look_angles, teme_to_ecef, SiteFrame};
pub use search::{
    Observer, PassSearch, PassWindow, Pointing, PASS_SCAN_STEP_MIN, PASS_SEARCH_MAX_SPAN_MIN,
};
pub use track::OrbitTrack;
