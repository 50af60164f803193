//! The error type of the signal chain (echo simulation, scenarios, processing;
//! SPEC B.5–B.7).

use radnav_estimation::EstimationError;
use thiserror::Error;

use crate::TransitError;

/// Everything that can go wrong while simulating or processing a pass.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalError {
    /// A parameter is out of its domain; `what` names it as the scenario or caller knows it.
    #[error("invalid {what}: {reason}")]
    Invalid {
        /// The parameter (e.g. `"signal.snr"`).
        what: String,
        /// What is wrong, with the value.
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
    #[error("filter: {0}")]
    Estimation(#[from] EstimationError),
    /// The track solution failed.
    #[error("track solution: {0}")]
    Transit(#[from] TransitError),
}

pub(crate) fn invalid(what: &str, reason: impl Into<String>) -> SignalError {
    SignalError::Invalid {
        what: what.to_string(),
        reason: reason.into(),
    }
}

/// `value` finite and > 0, else an [`SignalError::Invalid`] naming `what`.
pub(crate) fn positive(what: &str, value: f64) -> Result<f64, SignalError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(invalid(
            what,
            format!("must be positive and finite, got {value}"),
        ))
    }
}

/// `value` finite, else an [`SignalError::Invalid`] naming `what`.
pub(crate) fn finite(what: &str, value: f64) -> Result<f64, SignalError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(invalid(what, format!("must be finite, got {value}")))
    }
}
