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
pub(crate) mod linalg;
pub mod noise;
pub mod pattern;
pub mod schedule;
pub mod sim_error;
pub mod surface;
pub mod terrain;
pub mod trajectory;
pub mod trial;
pub mod velocity;

pub use ambiguity::{
    AmbiguityError, CrtResolver, MlResolver, Observation, PairCrt, Prior, Resolution, Resolver,
    SeedResolver, Status,
};
pub use analysis::AnalysisError;
pub use beams::BeamSet;
pub use descent::{
    standard_resolver, CycleRecord, Descent, DescentOutcome, DescentParams, DescentSink,
    SlotRecord, SlotStatus,
};
pub use error::{Error, LanderError, Param};
pub use sim_error::SimError;
pub use surface::{lsq_plane, seed_normal, SeedVariant, SurfaceEstimate};
pub use trial::{Trial, TrialCounts, TrialError, TrialMethod, TrialRunner, TrialSetup};
pub use velocity::{solve_velocity, VelocitySolution};

/// The names most programs need, for a glob import: beams and the velocity and surface
/// solutions, the resolvers and their observation and answer, the descent engine with
/// its sink and records, the statistical trial, and [`Param`]. The crate's [`Error`]
/// stays out of it, so that the preludes of several radnav crates glob-import together.
///
/// ```
/// use radnav_lander::prelude::*;
///
/// let seed = SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.05)?;
/// let r = seed.resolve(&Observation {
///     residues_m: &[3000.0 % 2438.0, 3000.0 % 1829.0],
///     sigmas_m: None,
///     prior: None,
/// })?;
/// assert!((r.range_m - 3000.0).abs() < 1e-9);
/// # Ok::<(), radnav_lander::Error>(())
/// ```
pub mod prelude {
    pub use crate::ambiguity::{
        CrtResolver, MlResolver, Observation, PairCrt, Prior, Resolution, Resolver, SeedResolver,
        Status,
    };
    pub use crate::beams::BeamSet;
    pub use crate::descent::{
        standard_resolver, CycleRecord, Descent, DescentOutcome, DescentParams, DescentSink,
        SlotRecord, SlotStatus,
    };
    pub use crate::surface::{lsq_plane, seed_normal, SeedVariant, SurfaceEstimate};
    pub use crate::trial::{Trial, TrialCounts, TrialMethod, TrialRunner, TrialSetup};
    pub use crate::velocity::{solve_velocity, VelocitySolution};
    pub use crate::Param;
    pub use radnav_core::InstrumentVector;
}
