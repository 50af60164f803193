//! The error type of the estimation algorithms.

use thiserror::Error;

/// Everything that can go wrong in the estimators on bad input or numerical breakdown.
/// Sample indices in messages are 0-based positions in the input sequence.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EstimationError {
    /// A model or filter parameter is out of its domain (e.g. a negative variance, an error
    /// rate outside (0, 1), a non-finite step).
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter, as the caller knows it (e.g. `"q"`, `"alpha"`).
        name: &'static str,
        /// What is wrong with it, with the value.
        reason: String,
    },
    /// A matrix that must be symmetric positive definite is not (or has stopped being so
    /// through rounding).
    #[error("{what} is not positive definite{}", at_step(*step))]
    NotPositiveDefinite {
        /// Which matrix: `"initial covariance"`, `"predicted covariance"`,
        /// `"updated covariance"`, `"innovation variance"`, `"process noise"`, ….
        what: &'static str,
        /// The filter step (number of updates done before this one), when inside a run.
        step: Option<u64>,
    },
    /// A measurement or a state value is NaN or infinite.
    #[error("{what} is not finite ({value}){}", at_step(*step))]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// The offending value.
        value: f64,
        /// The filter step or sample index, when known.
        step: Option<u64>,
    },
    /// A sequence is too short or the wrong shape for the requested operation.
    #[error("invalid input: {0}")]
    InvalidInput(String),
}

fn at_step(step: Option<u64>) -> String {
    match step {
        Some(s) => format!(" at step {s}"),
        None => String::new(),
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, EstimationError>;
