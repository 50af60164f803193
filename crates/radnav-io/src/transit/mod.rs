//! Part B's files: transit scenarios and presets, the echoes CSV, the truth JSON and the
//! processing result's JSON.

pub mod echo_figure;
pub mod echoes_csv;
pub mod presets;
pub mod process_json;
pub mod scenario;
pub mod truth_json;

use thiserror::Error;

/// A malformed echoes CSV or truth JSON: the file, the line when known, and what is wrong.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{file}: {}{message}", line.map_or(String::new(), |l| format!("line {l}: ")))]
pub struct FormatError {
    /// The file's name as given.
    pub file: String,
    /// 1-based line, when the fault has one.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl FormatError {
    fn new(file: &str, line: Option<usize>, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            line,
            message: message.into(),
        }
    }
}
