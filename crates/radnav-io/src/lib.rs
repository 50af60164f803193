//! # radnav-io — files and pictures at the edge of radnav
//!
//! Both systems' files, in two parallel wings; the algorithm crates take typed parameters
//! and never parse.
//!
//! - [`lander`] (Part A):
//!   - [`lander::scenario`]: versioned TOML scenario files, every key checked, errors with
//!     file, line and key;
//!   - [`lander::presets`]: the built-in scenarios (`scenarios/paper-*.toml`, embedded);
//!   - [`lander::bounds`]: the work a scenario asks for (slots, output bytes, time),
//!     checked against stated limits before it runs;
//!   - [`lander::heightmap`]: height-map CSV files for the terrain;
//!   - [`lander::descent_csv`]: the descent's CSV writers; [`lander::columns`]: the same
//!     tables as columns in memory;
//!   - [`lander::trial_summary`]: the summary of a statistical trial
//!     (`lander montecarlo --json`);
//!   - [`lander::trial_file`]: the trial's partial results and checkpoints (format,
//!     checksum, identity and slice checks, merge of parts, a sharded run's status);
//! - [`transit`] (Part B):
//!   - [`transit::scenario`]: TOML scenario files (`[pass]` or `[orbit]`), errors with
//!     file, line and key;
//!   - [`transit::presets`]: the built-in scenarios (`scenarios/transit-*.toml` and their
//!     element files, embedded);
//!   - [`transit::echoes_csv`]: `echoes.csv`, the sampled channels of a pass;
//!   - [`transit::truth_json`]: `truth.json`, the truth of a simulated pass;
//!   - [`transit::process_json`]: the result of processing a pass
//!     (`transit process --json`);
//! - figures and sinks shared by both:
//!   - [`figures`]: the name, seed figure and title of every figure radnav writes;
//!   - [`svg`]: a small self-contained SVG line/scatter plot (axes, ticks, labels, legend;
//!     no fonts needed to write it, generic `sans-serif` to show it; one colour-blind-safe
//!     palette and distinct marker shapes);
//!   - [`simulate`]: the descent's output sink (CSV, statistics by altitude band, figures,
//!     summary).

#![forbid(unsafe_code)]

pub mod figures;
pub mod flags;
pub mod lander;
pub mod simulate;
pub mod svg;
pub mod transit;

use lander::scenario::ScenarioError;
use lander::trial_file::{MergeError, ResumeError, TrialFileError};
use lander::trial_summary::TrialSummaryError;

/// The one error type of the crate: each module's error as a variant, for a caller that
/// reads scenarios, writes outputs and summarises trials with one `?`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A scenario file or preset is unusable ([`ScenarioError`]: file, line, key).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A trial summary cannot be made from its counters ([`TrialSummaryError`]).
    #[error(transparent)]
    TrialSummary(#[from] TrialSummaryError),
    /// A partial result or checkpoint is unreadable or fails a check
    /// ([`TrialFileError`]: file and check).
    #[error(transparent)]
    TrialFile(#[from] TrialFileError),
    /// Parts do not merge into their trial ([`MergeError`]).
    #[error(transparent)]
    TrialMerge(#[from] MergeError),
    /// A checkpoint does not continue the run ([`ResumeError`]).
    #[error(transparent)]
    TrialResume(#[from] ResumeError),
    /// Reading or writing a file failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// The names most programs need, for a glob import: the presets, the scenario file and
/// its error, the descent's output files and the trial summary. The crate's [`Error`]
/// stays out of it, so that the preludes of several radnav crates glob-import together.
///
/// ```
/// use radnav_io::prelude::*;
///
/// let p = preset(DEFAULT_PRESET).expect("the default preset");
/// let scenario = Scenario::parse(p.text, p.name)?;
/// let params = scenario.to_params(p.text, p.name, std::path::Path::new("."))?;
/// assert_eq!(params.beams.len(), 4);
/// # Ok::<(), radnav_io::Error>(())
/// ```
pub mod prelude {
    pub use crate::lander::presets::{preset, Preset, DEFAULT_PRESET};
    pub use crate::lander::scenario::{Scenario, ScenarioError};
    pub use crate::lander::trial_summary::{trial_summary, TrialLabel};
    pub use crate::simulate::{DescentRecorder, SimulationOutput};
}

#[cfg(test)]
mod tests {
    use super::*;
    use radnav_lander::ambiguity::AmbiguityError;
    use radnav_lander::{SimError, TrialError};

    /// A wrapper does not repeat the message of the error it nests: the chain that `{:#}`
    /// prints, from the crate's `Error` down to a resolver's, says each message once.
    #[test]
    fn nested_errors_do_not_repeat_their_message() {
        let resolver = AmbiguityError::InvalidObservation("2 residues for 3 frequencies".into());
        let e = Error::from(lander::trial_summary::TrialSummaryError::from(
            TrialError::from(SimError::from(resolver)),
        ));
        let lines = radnav_core::error_chain::messages(&e);
        for (i, l) in lines.iter().enumerate() {
            for later in &lines[i + 1..] {
                assert!(!l.contains(later.as_str()), "{lines:?}");
            }
        }
        assert_eq!(
            lines.join(": "),
            "ambiguity resolver: invalid observation: 2 residues for 3 frequencies"
        );
    }

    /// A scenario's error that names no parameter keeps its nested source's words.
    #[test]
    fn a_scenario_message_keeps_the_nested_source() {
        let resolver = AmbiguityError::InvalidObservation("2 residues for 3 frequencies".into());
        let e = radnav_lander::Error::from(SimError::from(resolver));
        assert_eq!(
            lander::scenario::scenario_message(&e),
            "ambiguity resolver: invalid observation: 2 residues for 3 frequencies"
        );
    }
}
