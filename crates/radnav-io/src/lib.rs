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
//! - [`figures`]: the name, seed figure and title of every figure radnav writes;
//! - [`svg`]: a small self-contained SVG line/scatter plot (axes, ticks, labels, legend;
//!   no fonts needed to write it, generic `sans-serif` to show it; one colour-blind-safe
//!   palette and distinct marker shapes);
//! - [`simulate`]: the descent's output sink (CSV, statistics by altitude band, figures,
//!   summary);
//! - [`trial_summary`]: the summary of a statistical trial (`lander montecarlo --json`);
//! - [`transit_process`]: the result of processing a transit pass (`transit process --json`).

#![forbid(unsafe_code)]

pub mod bounds;
pub mod columns;
pub mod csv;
pub mod figures;
pub mod heightmap;
pub mod presets;
pub mod scenario;
pub mod simulate;
pub mod svg;
pub mod transit_process;
pub mod trial_summary;
