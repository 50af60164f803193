//! The error type of the signal chain (echo simulation, scenarios, processing;
//! SPEC B.5–B.7).

use radnav_estimation::EstimationError;
use thiserror::Error;

use crate::{OrbitError, Param, TransitError};

/// Everything that can go wrong while simulating or processing a pass.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalError {
    /// A parameter is out of its domain.
    #[error("invalid {param}: {reason}")]
    Invalid {
        /// The parameter (a scenario loader reports it by its file key).
        param: Param,
        /// What is wrong, with the value.
        reason: String,
    },
    /// A step of the simulation or processing cannot go on with these data (a pulse fit,
    /// a calibration, an orbit's propagation).
    #[error("invalid {stage}: {reason}")]
    Failed {
        /// The step (e.g. `"pulse fit"`).
        stage: &'static str,
        /// What went wrong.
        reason: String,
    },
    /// A scenario file could not be parsed (the message names the key and line).
    #[error("scenario {source_name}: {message}")]
    Scenario {
        /// The file name or preset name.
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// A channel has no pulse above the threshold.
    #[error("channel {channel}: no pulse crosses the threshold {threshold}")]
    NoPulse {
        /// Channel 1–3.
        channel: u8,
        /// The threshold in signal units.
        threshold: f64,
    },
    /// The filters failed.
    #[error(transparent)]
    Estimation(#[from] EstimationError),
    /// The track solution failed.
    #[error(transparent)]
    Transit(#[from] TransitError),
    /// An element set or orbit pass is unusable.
    #[error(transparent)]
    Orbit(#[from] OrbitError),
}

impl SignalError {
    /// The parameter a value error names and why it is refused, here or in the nested
    /// track-solution or orbit error; `None` for other errors.
    pub fn invalid_parameter(&self) -> Option<(Param, String)> {
        match self {
            SignalError::Invalid { param, reason } => Some((*param, reason.clone())),
            SignalError::Transit(e) => e.invalid_parameter(),
            SignalError::Orbit(e) => e.invalid_parameter(),
            _ => None,
        }
    }
}

pub(crate) fn invalid(param: Param, reason: impl Into<String>) -> SignalError {
    SignalError::Invalid {
        param,
        reason: reason.into(),
    }
}

pub(crate) fn failed(stage: &'static str, reason: impl Into<String>) -> SignalError {
    SignalError::Failed {
        stage,
        reason: reason.into(),
    }
}

/// `value` finite and > 0, else an [`SignalError::Invalid`] naming `param`.
pub(crate) fn positive(param: Param, value: f64) -> Result<f64, SignalError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(invalid(
            param,
            format!("must be positive and finite, got {value}"),
        ))
    }
}

/// `value` finite, else an [`SignalError::Invalid`] naming `param`.
pub(crate) fn finite(param: Param, value: f64) -> Result<f64, SignalError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(invalid(param, format!("must be finite, got {value}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wrapper does not repeat the message of the error it nests: no message of the
    /// chain holds a later one.
    #[test]
    fn nested_errors_do_not_repeat_their_message() {
        let track = crate::BeamOffsets::new(-1.0, 1.0).unwrap_err();
        let filter = radnav_estimation::kalman::constant_velocity(0.0, 1.0, 1.0).unwrap_err();
        for e in [
            crate::Error::from(SignalError::from(track)),
            crate::Error::from(SignalError::from(filter)),
        ] {
            let lines = radnav_core::error_chain::messages(&e);
            for (i, l) in lines.iter().enumerate() {
                for later in &lines[i + 1..] {
                    assert!(!l.contains(later.as_str()), "{lines:?}");
                }
            }
            assert!(lines[0].contains("must be"), "{lines:?}");
        }
    }
}
