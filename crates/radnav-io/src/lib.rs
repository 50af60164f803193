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
pub mod lander;
pub mod simulate;
pub mod svg;
pub mod transit;
