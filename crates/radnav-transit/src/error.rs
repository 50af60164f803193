//! The error type of the transit-radar algorithms.

use thiserror::Error;

/// Everything that can go wrong in Part B's track solution on bad input or impossible
/// geometry. Channels are numbered 1–3 and crossing times lettered A–F, as in SPEC B.1.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TransitError {
    /// A geometric parameter (a, b, R, a slant range…) is zero, negative or not finite.
    #[error("{what} must be positive and finite, got {value}")]
    NonPositive { what: &'static str, value: f64 },
    /// An input value is NaN or infinite.
    #[error("{what} is not finite ({value})")]
    NonFinite { what: String, value: f64 },
    /// A channel's exit time is earlier than its entry time.
    #[error("channel {channel}: exit time t_{exit} = {exit_s} s is before entry time t_{entry} = {entry_s} s")]
    ExitBeforeEntry {
        channel: u8,
        entry: char,
        exit: char,
        entry_s: f64,
        exit_s: f64,
    },
    /// The track does not meet a beam's cross-section circle (forward model).
    #[error("the track misses channel {channel}: its distance to the centre {distance_m} m exceeds R = {radius_m} m")]
    MissesBeam {
        channel: u8,
        distance_m: f64,
        radius_m: f64,
    },
    /// The picture-plane velocity is zero or not finite.
    #[error("track velocity must be non-zero and finite, got (l, m) = ({l_mps}, {m_mps}) m/s")]
    BadVelocity { l_mps: f64, m_mps: f64 },
    /// The times cannot come from one straight track through three equal circles; the
    /// message says which consistency failed.
    #[error("times are inconsistent with one straight track through three equal circles: {0}")]
    Inconsistent(String),
    /// The least-squares problem is singular or did not converge.
    #[error("least squares failed: {0}")]
    LeastSquares(String),
    /// The geodesy conversion failed (site or axis out of range).
    #[error("topocentric conversion: {0}")]
    Topocentric(String),
}

/// Check that `value` is finite and > 0.
pub(crate) fn positive(what: &'static str, value: f64) -> Result<f64, TransitError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(TransitError::NonPositive { what, value })
    }
}

/// Check that `value` is finite.
pub(crate) fn finite(what: &str, value: f64) -> Result<f64, TransitError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(TransitError::NonFinite {
            what: what.to_string(),
            value,
        })
    }
}
