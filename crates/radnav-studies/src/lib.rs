//! radnav's analysis studies and its reproduction report.
//!
//! A [`Study`] is one comparison with a seed: typed rows (each study's own `Row` struct,
//! printed through one [`Table`]), figures built in memory as SVG text, the CSV of the
//! same numbers, the seed's claim beside radnav's measurement, and a verdict
//! ([`Assessment`]) decided from the rows. [`lander`] holds the landing radar's studies,
//! [`transit`] the transit radar's; [`report`] runs them all and renders one
//! self-contained HTML page with `report.json` beside it.
//!
//! Nothing here parses a command line or prints: the `radnav` binary maps its flags to
//! [`lander::Options`], [`transit::Options`] and [`report::Options`] and prints what
//! comes back.
//!
//! ```no_run
//! use radnav_studies::prelude::*;
//!
//! let st = radnav_studies::lander::study("unambiguous-range", &LanderOptions::default())?;
//! println!("{}: {}", st.assessment.verdict.as_str(), st.assessment.reason);
//! print!("{}", st.rows.to_csv());
//! # Ok::<(), radnav_studies::Error>(())
//! ```

#![forbid(unsafe_code)]

pub mod error;
pub mod lander;
pub mod report;
mod study;
pub mod table;
pub mod transit;

pub use error::{Error, StudyOption};
pub use study::{Assessment, Study, StudyFile, Verdict};
pub use table::{Cell, Row, Table};

/// The names a user of the studies needs.
pub mod prelude {
    pub use crate::lander::Options as LanderOptions;
    pub use crate::report::Options as ReportOptions;
    pub use crate::transit::Options as TransitOptions;
    pub use crate::{Assessment, Study, StudyFile, Table, Verdict};
}
