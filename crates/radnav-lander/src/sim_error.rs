//! The error type of the descent simulation (truth, schedule, noise, engine).

use crate::ambiguity::AmbiguityError;
use crate::LanderError;
use thiserror::Error;

/// What can go wrong when a descent simulation is set up or run. Parameter errors name
/// the parameter (by its scenario-file key where there is one) and say why.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A parameter is out of its domain.
    #[error("{param}: {reason}")]
    InvalidParameter {
        /// The parameter, named as in the scenario file (e.g. `trajectory.descent_rate_mps`).
        param: &'static str,
        /// Why it is invalid, with the value.
        reason: String,
    },
    /// A terrain height map is unusable.
    #[error("height map: {0}")]
    InvalidHeightMap(String),
    /// An error of the beam geometry or the velocity/surface solvers.
    #[error(transparent)]
    Lander(#[from] LanderError),
    /// An error of an ambiguity resolver.
    #[error("ambiguity resolver: {0}")]
    Ambiguity(#[from] AmbiguityError),
}

impl SimError {
    /// Shorthand for [`SimError::InvalidParameter`].
    pub fn param(param: &'static str, reason: impl Into<String>) -> Self {
        SimError::InvalidParameter {
            param,
            reason: reason.into(),
        }
    }
}
