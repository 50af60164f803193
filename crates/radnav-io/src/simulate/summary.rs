//! The summary of a simulated descent (`summary.json`).

use super::plots::DescentPlot;
use super::record::{moments_json, BandStats, DescentRecorder, BAND_EDGES_M};
use crate::lander::scenario::Scenario;
use radnav_lander::descent::{Descent, DescentOutcome, SlotStatus};
use radnav_lander::schedule::Schedule;
use serde_json::{json, Value};

fn band_json(lo: f64, hi: Option<f64>, s: &BandStats) -> Value {
    json!({
        "altitude_min_m": lo,
        "altitude_max_m": hi,
        "slots": s.slots,
        "resolved": s.resolved,
        "resolution_errors": s.resolution_errors,
        "range_error_m": moments_json(&s.range_error_m),
        "range_error_relative": moments_json(&s.range_error_rel),
        "range_error_vs_axis_m": moments_json(&s.range_error_axis_m),
        "range_error_vs_axis_relative": moments_json(&s.range_error_axis_rel),
        "noise_model_rms_m": if s.noise_sigma_m.count() > 0 { json!(s.noise_sigma_m.rms()) } else { Value::Null },
        "velocity_error_mps": {
            "x": moments_json(&s.velocity_error_mps[0]),
            "y": moments_json(&s.velocity_error_mps[1]),
            "z": moments_json(&s.velocity_error_mps[2]),
        },
        "theta_xy_error_deg": moments_json(&s.angle_error_deg[0]),
        "theta_xz_error_deg": moments_json(&s.angle_error_deg[1]),
        "height_error_m": moments_json(&s.height_error_m),
    })
}

/// A finite number as JSON, NaN and infinities as null.
fn finite_or_null(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// What the mean velocity error is, in words (the summary and the velocity figure).
fn velocity_bias_cause(calibrated: bool) -> &'static str {
    if calibrated {
        "pattern calibration on (calibrate_pattern = true): the beam pattern's range-rate bias is removed, the mean error is noise"
    } else {
        "pattern calibration off (calibrate_pattern = false, as the seed): the beam-pattern mean shortens every range rate by about 0.68 % at omega = 7.5 deg (SPEC A.3), so vx is biased by about +0.68 % of the descent rate, uncorrected; each beam draws its own omega, so the four rates are shortened unequally and vy, vz carry smaller biases of the same origin"
    }
}

/// A simulated descent in memory: the summary (`summary.json` without its `files`) and
/// the figures that have data.
#[derive(Debug)]
pub struct Simulated {
    /// The summary: counts, band statistics, biases, `figures_not_written` (each with
    /// its reason).
    pub summary: Value,
    /// The figures drawn, in the order of [`crate::figures::DescentFigure::ALL`].
    pub figures: Vec<DescentPlot>,
}

impl Simulated {
    /// The figure of `kind`, if it was drawn.
    pub fn figure(&self, kind: crate::figures::DescentFigure) -> Option<&DescentPlot> {
        self.figures.iter().find(|f| f.kind == kind)
    }

    /// Why the figure `file` was not drawn, as the summary's `figures_not_written` says.
    pub fn not_written_reason(&self, file: &str) -> Option<&str> {
        self.summary["figures_not_written"]
            .as_array()?
            .iter()
            .find(|n| n["file"] == file)?["reason"]
            .as_str()
    }
}

impl DescentRecorder {
    /// The summary and the figures of the recorded descent (`outcome` is what
    /// [`Descent::run`] returned; `source` names the scenario, e.g. `preset:NAME`).
    pub fn finish(
        &self,
        descent: &Descent,
        outcome: &DescentOutcome,
        scenario: &Scenario,
        seed: u64,
        source: &str,
    ) -> Simulated {
        let sched = descent.schedule();
        let tag = format!("{} (seed {seed})", scenario.name);
        let mut figures = Vec::new();
        let mut not_written = Vec::new();
        for (kind, plot) in self.figures(descent, &tag) {
            let file = kind.name(self.reproduction).file;
            match plot {
                Ok(plot) if !plot.is_empty() => figures.push(DescentPlot { kind, file, plot }),
                Ok(_) => not_written.push(json!({"file": file, "reason": "no data"})),
                Err(reason) => not_written.push(json!({"file": file, "reason": reason})),
            }
        }
        let calibrated = descent.params().processing.calibrate_pattern;
        let v = &self.overall.velocity_error_mps;
        let velocity_bias = json!({
            "x": moments_json(&v[0])["mean"],
            "y": moments_json(&v[1])["mean"],
            "z": moments_json(&v[2])["mean"],
            "standard_error": [finite_or_null(v[0].std_error()), finite_or_null(v[1].std_error()), finite_or_null(v[2].std_error())],
            "calibrate_pattern": calibrated,
            "cause": velocity_bias_cause(calibrated),
        });

        let mut pairs = serde_json::Map::new();
        for fo in 0..sched.n_freqs() {
            for fnew in 0..sched.n_freqs() {
                let n = outcome.pair_resolutions[fo][fnew];
                if n > 0 {
                    pairs.insert(
                        format!("{}-{}", Schedule::label(fo), Schedule::label(fnew)),
                        json!({"resolutions": n, "errors": outcome.pair_errors[fo][fnew]}),
                    );
                }
            }
        }
        let mut status = serde_json::Map::new();
        for s in SlotStatus::ALL {
            status.insert(s.as_str().into(), json!(outcome.status_counts[s.index()]));
        }
        let measured = outcome.slots
            - outcome.status_counts[SlotStatus::Miss.index()]
            - outcome.status_counts[SlotStatus::Dropout.index()];
        let bands: Vec<Value> = BAND_EDGES_M
            .iter()
            .enumerate()
            .filter(|(i, _)| self.bands[*i].slots > 0)
            .map(|(i, lo)| band_json(*lo, BAND_EDGES_M.get(i + 1).copied(), &self.bands[i]))
            .collect();
        let summary = json!({
            "radnav_version": env!("CARGO_PKG_VERSION"),
            "command": "lander simulate",
            "scenario_source": source,
            "scenario_name": scenario.name,
            "seed": seed,
            "run": 0,
            "slot_s": sched.slot_s(),
            "duration_s": descent.trajectory().end_time_s(),
            "slots": outcome.slots,
            "expected_slots": descent.slot_count(),
            "cycles": outcome.cycles,
            "measurements": measured,
            "resolved": outcome.pair_resolutions.iter().flatten().sum::<u64>(),
            "status_counts": status,
            "resolution_errors": outcome.resolution_errors(),
            "resolution_errors_by_pair": pairs,
            "switch_to_final": outcome.switch.map(|s| json!({
                "cycle": s.cycle, "t_s": s.t_s, "altitude_m": s.altitude_m,
                "true_max_range_m": s.true_max_range_m, "early": s.early,
            })),
            "omega_deg": outcome.omega_rad.iter().map(|w| w.to_degrees()).collect::<Vec<_>>(),
            "overall": band_json(0.0, None, &self.overall),
            "velocity_bias_mps": velocity_bias,
            "range_truth": "range errors are against the beam-pattern-mean range (the range the instrument measures, SPEC A.3); range_error_vs_axis is against the geometric beam-axis range",
            "figures_not_written": not_written,
            "bands": bands,
            "scenario": scenario,
        });
        Simulated { summary, figures }
    }
}
