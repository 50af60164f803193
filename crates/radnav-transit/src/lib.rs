//! # radnav-transit — Part B: the three-beam transit radar
//!
//! A ground radar has three fixed, partly overlapping receive beams; an object crossing
//! them leaves one echo pulse per channel. From the six pulse edges t_A … t_F this crate
//! solves the object's straight track in the picture plane, its velocity and the beams'
//! cross-section radius, and carries the result to the station's frame (SPEC B.1–B.4):
//!
//! - [`geometry`]: picture plane, beam offsets and radius, channels, tracks, and the
//!   forward model (crossing times of a track and their Jacobian) (SPEC B.1);
//! - [`solve`]: the corrected closed form, V_f, μ, γ (SPEC B.2);
//! - [`lsq`]: weighted Gauss–Newton on all six times, covariance and χ² (SPEC B.2);
//! - [`topocentric`]: site and radio axis → ENU position/velocity, az/el, ECEF (SPEC B.3);
//! - [`errors`]: Jacobian error propagation and the straight-line error E_t (SPEC B.4);
//! - [`echo`], [`pass`]: echo simulation of a pass (SPEC B.5); [`scenario`]: the
//!   parameters of a pass and the presets (`Scenario::paper()`, `iss()`, `debris()`);
//!   their files are read by radnav-io;
//! - [`orbit`]: a pass from a real orbit (TLE/OMM through SGP4, TEME → ECEF → ENU →
//!   antenna frame) for the echo model, so the straight-line error is measured (SPEC B.4–B.5);
//! - [`chain`]: from echoes to the track (threshold, filters, crossings; SPEC B.6–B.7);
//! - [`montecarlo`]: many passes, errors per filter choice;
//! - [`crb`]: the Cramér–Rao bound of a pass from its sampled echoes, and a maximum-
//!   likelihood reference estimator that attains it;
//! - [`analysis`]: the seed's error analysis (SPEC B.4, B.7, B.8) as row-returning studies;
//!
//! # Conventions
//! - Picture plane (SPEC B.1): OX horizontal toward increasing azimuth, OY toward
//!   increasing elevation; channel centres 1 (b, a), 2 (b, −a), 3 (−b, −a); times
//!   `[t_A, t_B, t_C, t_D, t_E, t_F]` are the entry/exit of channels 1, 2, 3. Picture-plane
//!   quantities are [`geometry::PlaneVector`]s; station quantities are
//!   [`topocentric::EnuVector`] / [`topocentric::EcefVector`]: the frames do not mix.
//! - A [`geometry::Track`] is stored as its velocity (l, m), its signed offset p from the
//!   origin (positive with the origin to the left of travel) and the time of closest
//!   approach; any point (X0, Y0) of it and the time t0 it is passed follow.
//! - Six times determine (l, m) with sign (the time order fixes the direction of travel),
//!   the offset with sign (no mirror track gives the same times), R and the clock time of
//!   every point, with one redundant combination (see [`solve`]); not the motion along the
//!   radio axis (that needs the radial velocity) nor the slant range.
//! - Bad input is an `Err(`[`TransitError`]`)` naming what failed, never a panic.
//!
//! ```
//! use radnav_transit::geometry::{crossing_times, BeamOffsets, Beams, PlaneVector, Track};
//! use radnav_transit::solve::closed_form;
//!
//! let offsets = BeamOffsets::new(300.0, 400.0).unwrap();
//! let beams = Beams::new(offsets, 800.0).unwrap();
//! // A track along OX through the origin at 1000 m/s.
//! let truth = Track::through(PlaneVector::new(0.0, 0.0), 0.0, PlaneVector::new(1000.0, 0.0)).unwrap();
//! let times = crossing_times(&beams, &truth).unwrap();
//! let sol = closed_form(offsets, times, 0.0, 0.0).unwrap();
//! assert!((sol.l_mps() - 1000.0).abs() < 1e-9 && sol.m_mps().abs() < 1e-9);
//! assert!((sol.r_m - 800.0).abs() < 1e-9);
//! ```

#![deny(clippy::undocumented_unsafe_blocks)]

pub mod analysis;
pub mod error;
pub mod errors;
pub mod geometry;
pub mod lsq;
pub mod solve;
pub mod topocentric;

// Signal chain (SPEC B.5–B.7).
pub mod chain;
pub mod crb;
pub mod echo;
pub mod montecarlo;
pub mod orbit;
pub mod pass;
pub mod scenario;
pub mod signal_error;

pub use chain::{process, ChainConfig, ChainOutput, FilterKind, TrackEstimate};
pub use error::{Param, TransitError};
pub use geometry::{BeamOffsets, Beams, CrossingTimes, PlaneVector, Track};
pub use lsq::{solve_lsq, LsqSolution};
pub use orbit::OrbitError;
pub use signal_error::SignalError;
pub use solve::{closed_form, ClosedForm};

/// The one error type of the crate: each module's error as a variant, for a caller of
/// several of them. [`std::error::Error::source`] reaches the nested errors (a signal
/// chain's filter or track-solution error).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The track solution and its geometry ([`TransitError`]).
    #[error(transparent)]
    Transit(#[from] TransitError),
    /// Echo simulation and the signal chain ([`SignalError`]).
    #[error(transparent)]
    Signal(#[from] SignalError),
    /// Element sets, SGP4 and pass search ([`OrbitError`]).
    #[error(transparent)]
    Orbit(#[from] OrbitError),
}

impl Error {
    /// The parameter a value error names and why it is refused, wherever in the chain of
    /// nested errors it sits; `None` for errors of the input data or the geometry.
    pub fn invalid_parameter(&self) -> Option<(Param, String)> {
        match self {
            Error::Transit(e) => e.invalid_parameter(),
            Error::Signal(e) => e.invalid_parameter(),
            Error::Orbit(e) => e.invalid_parameter(),
        }
    }
}

/// The names most programs need, for a glob import: the beam geometry and crossing
/// times, the closed-form and least-squares track solutions, and the signal chain. The
/// crate's [`Error`] stays out of it, so that it glob-imports beside other preludes.
///
/// ```
/// use radnav_transit::prelude::*;
///
/// // Beam offsets a = 300 m, b = 400 m; the six crossing times of a track at
/// // 1000 m/s through beams of radius 800 m.
/// let offsets = BeamOffsets::new(300.0, 400.0)?;
/// let times = CrossingTimes::new([-0.3416, 1.1416, -0.3416, 1.1416, -1.1416, 0.3416])?;
/// let sol = closed_form(offsets, times, 0.0, 0.0)?;
/// assert!((sol.v_f_mps() - 1000.0).abs() < 1.0);
/// # Ok::<(), radnav_transit::Error>(())
/// ```
pub mod prelude {
    pub use crate::chain::{process, ChainConfig, ChainOutput, FilterKind, TrackEstimate};
    pub use crate::geometry::{BeamOffsets, Beams, CrossingTimes, PlaneVector, Track};
    pub use crate::lsq::{solve_lsq, LsqSolution};
    pub use crate::solve::{closed_form, ClosedForm};
}
