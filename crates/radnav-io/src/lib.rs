//! # radnav-io — files and pictures at the edge of radnav
//!
//! - [`scenario`]: versioned TOML scenario files, every key checked, errors with file,
//!   line and key;
//! - [`bounds`]: the work a scenario asks for (slots, output bytes, time), checked
//!   against stated limits before it runs;
//! - [`presets`]: the built-in scenarios (`scenarios/*.toml`, embedded);
//! - [`heightmap`]: height-map CSV files for the terrain;
//! - [`csv`]: the descent's CSV writers; [`columns`]: the same tables as columns in
//!   memory;
//! - [`svg`]: a small self-contained SVG line/scatter plot (axes, ticks, labels, legend;
//!   no fonts needed to write it, generic `sans-serif` to show it);
//! - [`simulate`]: the descent's output sink (CSV, statistics by altitude band, figures,
//!   summary);
//! - [`trial_summary`]: the summary of a statistical trial (`lander montecarlo --json`);
//! - [`transit_process`]: the result of processing a transit pass (`transit process --json`).

#![forbid(unsafe_code)]

pub mod bounds;
pub mod columns;
pub mod csv;
pub mod heightmap;
pub mod presets;
pub mod scenario;
pub mod simulate;
pub mod svg;
pub mod transit_process;
pub mod trial_summary;

pub use presets::{preset, Preset, DEFAULT_PRESET, PRESETS};
pub use scenario::{scenario_key, scenario_message, Scenario, ScenarioError};
pub use simulate::SimulationOutput;
pub use trial_summary::{TrialLabel, TrialSummaryError};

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
    pub use crate::presets::{preset, Preset, DEFAULT_PRESET};
    pub use crate::scenario::{Scenario, ScenarioError};
    pub use crate::simulate::SimulationOutput;
    pub use crate::trial_summary::{trial_summary, TrialLabel};
}
