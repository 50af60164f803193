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
//! - [`echo`], [`pass`], [`scenario`]: echo simulation of a pass (SPEC B.5);
//! - [`chain`]: from echoes to the track (threshold, filters, crossings; SPEC B.6–B.7);
//! - [`montecarlo`]: many passes, errors per filter choice;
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

pub mod error;
pub mod errors;
pub mod geometry;
pub mod linalg;
pub mod lsq;
pub mod solve;
pub mod topocentric;

// Signal chain (SPEC B.5–B.7).
pub mod chain;
pub mod echo;
pub mod montecarlo;
pub mod pass;
pub mod scenario;
pub mod signal_error;

pub use error::TransitError;
