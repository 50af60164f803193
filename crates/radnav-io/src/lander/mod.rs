//! Part A's files: descent scenarios and presets, the work bounds, height maps, the
//! descent's CSV tables and the trial summary.

pub mod bounds;
pub mod columns;
pub mod descent_csv;
pub mod heightmap;
pub mod presets;
pub mod scenario;
pub mod trial_summary;
