//! The error type of the descent simulation (truth, schedule, noise, engine).

use crate::ambiguity::AmbiguityError;
use crate::error::Param;
use crate::LanderError;
use thiserror::Error;

/// What can go wrong when a descent simulation is set up or run. Parameter errors name
/// the parameter ([`Param`]; a scenario loader reports it by its file key) and say why.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A parameter is out of its domain.
    #[error("{param}: {reason}")]
    InvalidParameter {
        /// The parameter.
        param: Param,
        /// Why it is invalid, with the value.
        reason: String,
    },
    /// A terrain height map is unusable.
    #[error("height map: {0}")]
    InvalidHeightMap(String),
    /// An error of the beam geometry or the velocity/surface solvers.
    #[error(transparent)]
    Lander(#[from] LanderError),
    /// An error of an ambiguity resolver: the resolver's error is the source, so that
    /// the message says once where it arose and once what it is.
    #[error("ambiguity resolver")]
    Ambiguity(#[from] AmbiguityError),
}

impl SimError {
    /// Shorthand for [`SimError::InvalidParameter`].
    pub fn param(param: Param, reason: impl Into<String>) -> Self {
        SimError::InvalidParameter {
            param,
            reason: reason.into(),
        }
    }

    /// The parameter a value error names and why it is refused, here or in the nested
    /// resolver error; `None` for other errors.
    pub fn invalid_parameter(&self) -> Option<(Param, &str)> {
        match self {
            SimError::InvalidParameter { param, reason } => Some((*param, reason)),
            SimError::Ambiguity(e) => e.invalid_parameter(),
            SimError::InvalidHeightMap(_) | SimError::Lander(_) => None,
        }
    }
}
