//! The outputs of `radnav lander simulate`. [`DescentRecorder`] is a [`DescentSink`] that
//! accumulates error statistics by altitude band and keeps what the figures need, in
//! memory; [`DescentRecorder::finish`] returns the summary and the figures as values
//! ([`Simulated`]). [`SimulationOutput`] is the same recorder with the CSV files beside
//! it, and [`SimulationOutput::finish`] writes the figures (SVG) and `summary.json`.

mod plots;
mod record;
mod summary;

pub use plots::DescentPlot;
pub use radnav_core::bands::Moments;
pub use record::{BandStats, DescentRecorder, BAND_EDGES_M};
pub use summary::Simulated;

use crate::lander::descent_csv::{
    write_estimate, write_measurement, ESTIMATE_HEADER, MEASUREMENT_HEADER,
};
use crate::lander::scenario::Scenario;
use radnav_lander::descent::{CycleRecord, Descent, DescentOutcome, DescentSink, SlotRecord};
use serde_json::{json, Value};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The output sink of a simulated descent: the CSV files, and a [`DescentRecorder`].
pub struct SimulationOutput {
    dir: PathBuf,
    meas: BufWriter<File>,
    est: BufWriter<File>,
    carrier_hz: f64,
    recorder: DescentRecorder,
    io_error: Option<io::Error>,
}

impl SimulationOutput {
    /// Create `dir` (if needed) and open the CSV files in it. The figures are named after
    /// the seed figures they reproduce when the descent is a seed's
    /// ([`crate::figures::reproduction`]).
    pub fn create(dir: &Path, descent: &Descent, carrier_hz: f64) -> io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let mut meas = BufWriter::new(File::create(dir.join("measurements.csv"))?);
        let mut est = BufWriter::new(File::create(dir.join("estimates.csv"))?);
        writeln!(meas, "{MEASUREMENT_HEADER}")?;
        writeln!(est, "{ESTIMATE_HEADER}")?;
        Ok(Self {
            dir: dir.to_path_buf(),
            meas,
            est,
            carrier_hz,
            recorder: DescentRecorder::new(descent),
            io_error: None,
        })
    }

    fn note(&mut self, r: io::Result<()>) {
        if let (Err(e), None) = (r, &self.io_error) {
            self.io_error = Some(e);
        }
    }

    /// Flush the CSV files, write the figures and `summary.json`; return the summary.
    pub fn finish(
        mut self,
        descent: &Descent,
        outcome: &DescentOutcome,
        scenario: &Scenario,
        seed: u64,
        source: &str,
    ) -> io::Result<Value> {
        self.meas.flush()?;
        self.est.flush()?;
        if let Some(e) = self.io_error.take() {
            return Err(e);
        }
        let sim = self
            .recorder
            .finish(descent, outcome, scenario, seed, source);
        let mut files = vec!["measurements.csv".to_string(), "estimates.csv".to_string()];
        for f in &sim.figures {
            std::fs::write(self.dir.join(f.file), f.plot.to_svg())?;
            files.push(f.file.to_string());
        }
        files.push("summary.json".into());
        let mut summary = sim.summary;
        summary["files"] = json!(files);
        let text = serde_json::to_string_pretty(&summary).map_err(io::Error::other)?;
        std::fs::write(self.dir.join("summary.json"), text + "\n")?;
        Ok(summary)
    }
}

impl DescentSink for SimulationOutput {
    fn slot(&mut self, r: &SlotRecord) {
        let res = write_measurement(&mut self.meas, r, self.carrier_hz);
        self.note(res);
        self.recorder.slot(r);
    }

    fn cycle(&mut self, c: &CycleRecord) {
        let res = write_estimate(&mut self.est, c);
        self.note(res);
        self.recorder.cycle(c);
    }
}
