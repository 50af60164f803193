//! # radnav-lander — Part A: the four-beam lunar-landing radar
//!
//! The instrument measures, per beam, a range rate (Doppler) and a slant range known only
//! modulo a half-wavelength (phase ranging). This crate holds the physics and algorithms,
//! free of files and terminals:
//!
//! - [`beams`]: the instrument frame and beam unit vectors (SPEC A.1);
//! - [`velocity`]: the velocity vector from beam range rates by least squares, the
//!   symmetric four-beam closed form and the error velocity (SPEC A.5);
//! - [`surface`]: the surface normal by the seed's averaged cross products and by a
//!   least-squares plane fit with height and planarity residual (SPEC A.6);
//! - the descent simulation (SPEC A.2, A.3): [`trajectory`] (truth motion and attitude),
//!   [`terrain`] (plane and height map), [`pattern`] (finite beam width), [`schedule`]
//!   (slots and frequencies), [`noise`] (range, range-rate noise, dropout) and
//!   [`descent`] (the engine and the processing chain, reporting each slot to a sink);
//! - [`analysis`]: the error analysis behind `radnav lander analyze` (unambiguous ranges,
//!   failure probability by Monte Carlo beside the SPEC A.4 formulas, descent errors by
//!   altitude band; SPEC A.7).
//!
//! ```
//! use radnav_lander::beams::BeamSet;
//! use radnav_lander::velocity::solve_velocity;
//! use radnav_core::InstrumentVector;
//!
//! let beams = BeamSet::default_four(70f64.to_radians());
//! // A level descent at 2 m/s: V = (-2, 0, 0) in the instrument frame.
//! let v = InstrumentVector::new(-2.0, 0.0, 0.0);
//! let rates: Vec<Option<f64>> = beams.range_rates(v).into_iter().map(Some).collect();
//! let sol = solve_velocity(&beams, &rates).unwrap();
//! assert!((sol.velocity_mps - v).norm() < 1e-12);
//! assert!(sol.error_velocity_mps.unwrap().abs() < 1e-12);
//! ```

#![deny(clippy::undocumented_unsafe_blocks)]

pub mod ambiguity;
pub mod analysis;
pub mod beams;
pub mod descent;
pub mod error;
pub(crate) mod fastmath;
pub mod linalg;
pub mod noise;
pub mod pattern;
pub mod schedule;
pub mod sim_error;
pub mod surface;
pub mod terrain;
pub mod trajectory;
pub mod trial;
pub mod velocity;

pub use error::LanderError;
