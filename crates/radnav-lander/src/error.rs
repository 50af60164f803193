//! The error type of the landing-radar algorithms.

use thiserror::Error;

/// Everything that can go wrong in Part A's algorithms on bad input or impossible geometry.
/// Beam indices in messages are 1-based, as in the SPEC.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LanderError {
    /// A beam definition is unusable (non-finite angle, or the set is too small).
    #[error("invalid beam set: {0}")]
    InvalidBeamSet(String),
    /// The number of measurements does not match the number of beams.
    #[error("expected {expected} values (one per beam), got {got}")]
    BeamCountMismatch { expected: usize, got: usize },
    /// Fewer valid beams than the solution needs.
    #[error("{valid} valid beam(s), at least {needed} needed")]
    TooFewBeams { valid: usize, needed: usize },
    /// The valid beams do not span three dimensions (e.g. coplanar beams).
    #[error("degenerate beam geometry: the valid beams {beams:?} do not span 3-D (condition {condition:.3e})")]
    DegenerateGeometry { beams: Vec<usize>, condition: f64 },
    /// A measurement is NaN or infinite.
    #[error("{what} of beam {beam} is not finite ({value})")]
    NonFinite {
        what: &'static str,
        beam: usize,
        value: f64,
    },
    /// A slant range is zero or negative.
    #[error("range of beam {beam} must be positive, got {value} m")]
    NonPositiveRange { beam: usize, value: f64 },
    /// The ranges do not describe a surface below the instrument.
    #[error("ranges give no surface below the instrument: {0}")]
    NoSurface(String),
}
