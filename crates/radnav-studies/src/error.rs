//! The studies' error type.

use std::path::{Path, PathBuf};
use thiserror::Error;

/// An option of a study or of the report, as a value error names it. The command line
/// words it with its flag ([`StudyOption::name`] is the field of the options struct).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum StudyOption {
    /// The study's name.
    Study,
    /// Monte Carlo trials per point ([`crate::lander::Options::trials`],
    /// [`crate::transit::Options::trials`]).
    Trials,
    /// Simulated passes per point ([`crate::transit::Options::passes`]).
    Passes,
    /// The preset a study runs on.
    Preset,
    /// The descents of the report's live trial ([`crate::report::Options::descents`]).
    Descents,
    /// The report's selection of studies ([`crate::report::Options::only`]).
    Only,
}

impl StudyOption {
    /// The option's field name.
    pub fn name(self) -> &'static str {
        match self {
            StudyOption::Study => "study",
            StudyOption::Trials => "trials",
            StudyOption::Passes => "passes",
            StudyOption::Preset => "preset",
            StudyOption::Descents => "descents",
            StudyOption::Only => "only",
        }
    }
}

/// Everything that can stop a study or the report.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// An option is out of its domain.
    #[error("{}: {reason}", option.name())]
    InvalidOption {
        /// Which option.
        option: StudyOption,
        /// What is wrong, with the value.
        reason: String,
    },
    /// The study's preset or scenario cannot run it (too few frequencies, a beam that
    /// does not point down, no noise).
    #[error("{study}: {reason}")]
    Unsuitable {
        /// The study, as `system/name`.
        study: String,
        /// Why, naming the preset.
        reason: String,
    },
    /// A study's computation did not produce a value its text needs (a sweep point
    /// missing, a band without slots).
    #[error("{study}: {reason}")]
    Incomplete {
        /// The study, as `system/name`.
        study: String,
        /// What is missing.
        reason: String,
    },
    /// A landing-radar computation failed.
    #[error(transparent)]
    Lander(#[from] radnav_lander::Error),
    /// A transit-radar computation failed.
    #[error(transparent)]
    Transit(#[from] radnav_transit::Error),
    /// A preset, a scenario file or a trial summary is unusable.
    #[error(transparent)]
    Io(#[from] radnav_io::Error),
    /// A figure or table cannot be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file or directory.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    pub(crate) fn write(path: &Path, source: std::io::Error) -> Self {
        Error::Write {
            path: path.to_path_buf(),
            source,
        }
    }

    pub(crate) fn option(option: StudyOption, reason: impl Into<String>) -> Self {
        Error::InvalidOption {
            option,
            reason: reason.into(),
        }
    }

    pub(crate) fn unsuitable(study: &str, reason: impl Into<String>) -> Self {
        Error::Unsuitable {
            study: study.into(),
            reason: reason.into(),
        }
    }

    pub(crate) fn incomplete(study: &str, reason: impl Into<String>) -> Self {
        Error::Incomplete {
            study: study.into(),
            reason: reason.into(),
        }
    }
}

/// The module errors of the algorithm and io crates convert through their crate's error.
macro_rules! via {
    ($outer:path => $($t:ty),*) => {$(
        impl From<$t> for Error {
            fn from(e: $t) -> Self {
                let outer: $outer = e.into();
                outer.into()
            }
        }
    )*};
}
via!(radnav_lander::Error =>
    radnav_lander::LanderError,
    radnav_lander::ambiguity::AmbiguityError,
    radnav_lander::analysis::AnalysisError,
    radnav_lander::sim_error::SimError,
    radnav_lander::trial::TrialError);
via!(radnav_transit::Error =>
    radnav_transit::TransitError,
    radnav_transit::SignalError,
    radnav_transit::OrbitError);
via!(radnav_io::Error =>
    radnav_io::lander::scenario::ScenarioError,
    radnav_io::lander::trial_summary::TrialSummaryError);
