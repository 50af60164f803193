//! The error type of the estimation algorithms, and [`Param`], the typed name of a
//! parameter that a value error refuses.

use std::fmt;
use thiserror::Error;

/// A parameter of the estimators, as a value error names it.
///
/// Errors carry a `Param` rather than a string, so that each front end names the
/// parameter in its own terms (the command line by its flag, the Python package by its
/// argument). [`Param::name`] is the library's own name: the argument of the constructor
/// or function that takes it (`q` of [`constant_velocity`](crate::constant_velocity),
/// `fraction` of [`crossing::threshold_from_peak`](crate::crossing::threshold_from_peak)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Param {
    /// A model's transition matrix Φ.
    Phi,
    /// A model's measurement matrix H.
    H,
    /// The process noise: a model's covariance Q, or the white-acceleration density q.
    Q,
    /// The measurement noise: a model's covariance R, or the variance r.
    R,
    /// The sampling interval of a constant-velocity model, s.
    Dt,
    /// A filter's initial state x0.
    X0,
    /// A filter's initial covariance P0.
    P0,
    /// An IMM's models.
    Models,
    /// An IMM's mode transition matrix.
    Transition,
    /// An IMM's initial mode probabilities.
    Mu0,
    /// Wald's α = P(output wide | narrow model true).
    Alpha,
    /// Wald's β = P(output narrow | wide model true).
    Beta,
    /// The threshold as a fraction of the peak.
    Fraction,
    /// The sampling interval of a crossing search, s.
    SampleInterval,
    /// The time of a crossing search's first sample, s.
    StartTime,
    /// A crossing search's threshold.
    Threshold,
    /// A crossing search's hysteresis half-band.
    Hysteresis,
    /// A crossing search's noise σ.
    NoiseSigma,
    /// A Lagrange interpolation's degree.
    Degree,
}

impl Param {
    /// Every parameter, in declaration order.
    pub const ALL: [Param; 19] = [
        Param::Phi,
        Param::H,
        Param::Q,
        Param::R,
        Param::Dt,
        Param::X0,
        Param::P0,
        Param::Models,
        Param::Transition,
        Param::Mu0,
        Param::Alpha,
        Param::Beta,
        Param::Fraction,
        Param::SampleInterval,
        Param::StartTime,
        Param::Threshold,
        Param::Hysteresis,
        Param::NoiseSigma,
        Param::Degree,
    ];

    /// The library's name of the parameter (see [`Param`]).
    pub fn name(self) -> &'static str {
        match self {
            Param::Phi => "phi",
            Param::H => "h",
            Param::Q => "q",
            Param::R => "r",
            Param::Dt => "dt",
            Param::X0 => "x0",
            Param::P0 => "p0",
            Param::Models => "models",
            Param::Transition => "transition",
            Param::Mu0 => "mu0",
            Param::Alpha => "alpha",
            Param::Beta => "beta",
            Param::Fraction => "fraction",
            Param::SampleInterval => "dt_s",
            Param::StartTime => "t0_s",
            Param::Threshold => "threshold",
            Param::Hysteresis => "hysteresis",
            Param::NoiseSigma => "noise_sigma",
            Param::Degree => "degree",
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything that can go wrong in the estimators on bad input or numerical breakdown.
/// Sample indices in messages are 0-based positions in the input sequence.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EstimationError {
    /// A model or filter parameter is out of its domain (e.g. a negative variance, an error
    /// rate outside (0, 1), a non-finite step, an initial covariance that is not positive
    /// definite).
    #[error("invalid parameter {param}: {reason}")]
    InvalidParameter {
        /// The parameter.
        param: Param,
        /// What is wrong with it, with the value.
        reason: String,
    },
    /// A matrix that must be symmetric positive definite has stopped being so inside a
    /// run (through rounding or divergence).
    #[error("{what} is not positive definite{}", at_step(*step))]
    NotPositiveDefinite {
        /// Which matrix: `"predicted covariance"`, `"updated covariance"`,
        /// `"innovation variance"`, ….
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
    /// A sample of a signal is NaN or infinite.
    #[error("{}sample {index} is not finite ({value})", channel.map_or(String::new(), |c| format!("channel {c} ")))]
    NonFiniteSample {
        /// The channel (1-based), when the input has several.
        channel: Option<usize>,
        /// The sample's index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A signal is shorter than the operation needs.
    #[error("the signal has {got} samples, the method needs at least {needed}")]
    TooFewSamples {
        /// The samples given.
        got: usize,
        /// The fewest the operation takes.
        needed: usize,
    },
    /// No sample is positive: a threshold relative to the peak has no peak.
    #[error("the largest sample over all channels is {peak}, not positive: no peak to take a fraction of")]
    NoPeak {
        /// The largest sample.
        peak: f64,
    },
    /// An internal inconsistency of an algorithm on valid input (a bug to report).
    #[error("internal: {0}")]
    Internal(String),
}

impl EstimationError {
    /// The parameter a value error names and why it is refused; `None` for errors of
    /// the data or of a run.
    pub fn invalid_parameter(&self) -> Option<(Param, &str)> {
        match self {
            EstimationError::InvalidParameter { param, reason } => Some((*param, reason)),
            _ => None,
        }
    }
}

fn at_step(step: Option<u64>) -> String {
    match step {
        Some(s) => format!(" at step {s}"),
        None => String::new(),
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, EstimationError>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn param_names_are_distinct() {
        let names: std::collections::BTreeSet<&str> = Param::ALL.iter().map(|p| p.name()).collect();
        assert_eq!(names.len(), Param::ALL.len());
        assert!(Param::ALL.windows(2).all(|w| w[0] < w[1]));
    }

    /// The crate's errors nest none: `{:#}` prints each message once, as its `Display`.
    #[test]
    fn errors_have_no_nested_source_to_repeat() {
        use std::error::Error as _;
        let errors = [
            crate::constant_velocity(0.0, 1.0, 1.0).unwrap_err(),
            EstimationError::TooFewSamples { got: 2, needed: 4 },
            EstimationError::NonFiniteSample {
                channel: Some(2),
                index: 7,
                value: f64::NAN,
            },
        ];
        for e in errors {
            assert!(e.source().is_none(), "{e}");
        }
    }

    #[test]
    fn a_value_error_carries_the_typed_parameter() {
        let e = crate::constant_velocity(0.0, 1.0, 1.0).unwrap_err();
        assert_eq!(
            e.invalid_parameter(),
            Some((Param::Dt, "sampling interval must be finite and > 0, got 0"))
        );
        assert_eq!(
            e.to_string(),
            "invalid parameter dt: sampling interval must be finite and > 0, got 0"
        );
    }
}
