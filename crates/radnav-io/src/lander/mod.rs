//! Part A's files: descent scenarios and presets, the work bounds, height maps, the
//! descent's CSV tables, the trial summary and the trial's partial-result files.

pub mod bounds;
pub mod columns;
pub mod descent_csv;
pub mod heightmap;
pub mod presets;
pub mod scenario;
pub mod trial_file;
pub mod trial_summary;
