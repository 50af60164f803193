//! One analysis study (`radnav transit analyze <study>`, `radnav lander analyze <study>`):
//! the rows behind a figure, the figure itself, the CSV of the same numbers, the notes
//! that compare it with the seed, and the verdict. The report gathers studies into one
//! page, so a study is a value first and files second.

use crate::table::Table;
use crate::Error;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// How a study's measurement compares with the seed's claim (the report's `verdict`
/// column and `report.json`'s `verdict` field).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The seed's claim holds within the stated margin.
    Reproduced,
    /// The claim's shape or trend holds but its numbers do not, or holds under other
    /// conditions than the seed states.
    Differs,
    /// The measurement contradicts the claim.
    NotReproduced,
    /// The seed makes no claim that this study could check (a comparison radnav adds).
    NoClaim,
}

impl Verdict {
    /// Every verdict, in the order of the report's legend.
    pub const ALL: [Verdict; 4] = [
        Verdict::Reproduced,
        Verdict::Differs,
        Verdict::NotReproduced,
        Verdict::NoClaim,
    ];

    /// The verdict as written in the report and its JSON: `reproduced`, `differs`,
    /// `not reproduced`, `no claim`.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Differs => "differs",
            Verdict::NotReproduced => "not reproduced",
            Verdict::NoClaim => "no claim",
        }
    }
}

/// A verdict with its one-line reason (a sentence with the deciding numbers).
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// The verdict.
    pub verdict: Verdict,
    /// Why, in one line: the seed's figure against radnav's.
    pub reason: String,
}

impl Assessment {
    /// An assessment.
    pub fn new(verdict: Verdict, reason: impl Into<String>) -> Self {
        Self {
            verdict,
            reason: reason.into(),
        }
    }
}

/// A named file produced by a study (an SVG figure or a CSV table).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyFile {
    /// File name, no directory (e.g. `sensitivity.svg`).
    pub name: String,
    /// Caption for the report (what is plotted, against what).
    pub caption: String,
    /// File contents (SVG or CSV text).
    pub contents: String,
}

/// The result of one study.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Study {
    /// Study name as typed on the command line (e.g. `sensitivity`).
    pub name: String,
    /// Which system: `"transit"` or `"lander"`.
    pub system: String,
    /// Human title (e.g. "Relative errors of V_f, μ and R against timing error").
    pub title: String,
    /// The numbers behind the figures, one row per plotted point (`--json` prints them
    /// as `{"study", "rows"}`; the CSV table is the same rows).
    pub rows: Table,
    /// SVG figures.
    pub figures: Vec<StudyFile>,
    /// CSV tables (the numbers behind the figures).
    pub tables: Vec<StudyFile>,
    /// The seed's claim for this study (for the report), with the seed figure named.
    pub seed_claim: String,
    /// What radnav measured, in one or two sentences with numbers.
    pub measured: String,
    /// Why the two differ (or "agrees" with the margin), for the report.
    pub difference: String,
    /// Parameters used (SNR, passes, seed, …), reported beside the rows.
    pub parameters: Value,
    /// The verdict against the seed, decided from the typed rows.
    pub assessment: Assessment,
}

impl Default for Assessment {
    fn default() -> Self {
        Assessment::new(Verdict::NoClaim, "")
    }
}

impl Study {
    /// The `--json` summary: `{"study": NAME, "rows": [...], ..., "verdict",
    /// "verdict_reason"}`.
    pub fn to_json(&self) -> Value {
        json!({
            "study": self.name,
            "system": self.system,
            "title": self.title,
            "rows": self.rows.to_json(),
            "parameters": self.parameters,
            "files": self
                .figures
                .iter()
                .chain(&self.tables)
                .map(|f| f.name.clone())
                .collect::<Vec<_>>(),
            "seed_claim": self.seed_claim,
            "measured": self.measured,
            "difference": self.difference,
            "verdict": self.assessment.verdict.as_str(),
            "verdict_reason": self.assessment.reason,
        })
    }

    /// Write the figures and tables into `dir` (created if missing; files of the same
    /// name replaced). Returns the paths written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, Error> {
        std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
        let mut written = Vec::new();
        for f in self.figures.iter().chain(&self.tables) {
            let path = dir.join(&f.name);
            std::fs::write(&path, &f.contents).map_err(|e| Error::write(&path, e))?;
            written.push(path);
        }
        Ok(written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::{Cell, Table};

    #[test]
    fn json_has_study_and_rows_and_files_are_written() {
        let s = Study {
            name: "demo".into(),
            system: "transit".into(),
            rows: Table {
                columns: vec!["x".into()],
                rows: vec![vec![Cell::Float(1.0)]],
            },
            figures: vec![StudyFile {
                name: "demo.svg".into(),
                caption: "c".into(),
                contents: "<svg/>".into(),
            }],
            tables: vec![StudyFile {
                name: "demo.csv".into(),
                caption: "c".into(),
                contents: "x\n1\n".into(),
            }],
            ..Study::default()
        };
        let j = s.to_json();
        assert_eq!(j["study"], "demo");
        assert_eq!(j["rows"][0]["x"], 1.0);
        let dir = std::env::temp_dir().join(format!("radnav-study-{}", std::process::id()));
        let paths = s.write(&dir).unwrap();
        assert_eq!(paths.len(), 2);
        assert_eq!(std::fs::read_to_string(&paths[1]).unwrap(), "x\n1\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
