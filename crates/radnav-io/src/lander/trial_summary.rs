//! The summary of a statistical trial (`radnav lander montecarlo --json`, `radnav lander
//! merge --json`, the `summary` of a result file): the counters of
//! `radnav_lander::trial` beside the SPEC A.4 predictions (SPEC A.7), as one JSON object.
//! The command line and the Python package print the same object.

use radnav_core::stats::{clopper_pearson, StatsError};
use radnav_lander::schedule::Schedule;
use radnav_lander::trial::{TrialCounts, TrialError, BAND_M, N_BANDS};
use serde_json::{json, Value};
use thiserror::Error;

/// What identifies the trial in its summary (informative fields, copied as given).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialLabel<'a> {
    /// "preset:NAME" or "scenario:PATH".
    pub scenario: &'a str,
    /// The resolution method's name (`TrialMethod::as_str`).
    pub method: &'a str,
    /// The trial's seed.
    pub seed: u64,
    /// Beams counted: 1 (beam 1 only) or all the scenario's.
    pub beams: usize,
    /// The `--noise-rel` override, if any.
    pub noise_rel: Option<f64>,
}

/// Why a summary cannot be made from the counters.
#[derive(Debug, Error)]
pub enum TrialSummaryError {
    /// The counters do not add up (overflow, no beam).
    #[error(transparent)]
    Counts(#[from] TrialError),
    /// The confidence interval cannot be computed from the counts.
    #[error(transparent)]
    Stats(#[from] StatsError),
}

/// The summary (SPEC A.7 beside the SPEC A.4 predictions). `wall_s` of merged parts is
/// their sum (machine time, not elapsed time) and `threads` their maximum; `slots` the
/// slots simulated (all beams), for the throughput; `shard` the "I/N" label, if any.
pub fn trial_summary(
    c: &TrialLabel<'_>,
    counts: &TrialCounts,
    wall_s: f64,
    threads: usize,
    slots: u64,
    shard: Option<&str>,
) -> Result<Value, TrialSummaryError> {
    let nb = if c.beams == 1 { 1 } else { counts.beams.len() };
    let s = counts.try_sum_beams(0..nb)?;
    let n_rot = s.pairs.len().saturating_sub(2);
    let label = |f: usize| Schedule::label(f);
    let mut by_pair = serde_json::Map::new();
    let mut predicted = 0.0;
    for (fo, pc) in s.pairs.iter().take(n_rot).enumerate() {
        let p = pc.predicted_errors();
        predicted += p;
        by_pair.insert(
            format!("{}{}", label(fo), label((fo + 1) % n_rot)),
            json!({"measurements": pc.measurements, "errors": pc.errors, "predicted_errors": p}),
        );
    }
    let other = &s.pairs[n_rot];
    let fin = &s.pairs[n_rot + 1];
    // No measurements (an empty shard): the interval of 0 of 0 is the whole [0, 1].
    let (lo, hi) = if s.measurements == 0 {
        (0.0, 1.0)
    } else {
        clopper_pearson(s.resolution_errors, s.measurements, 0.95)?
    };
    let bands: Vec<Value> = s
        .bands
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let top = if i + 1 == N_BANDS {
                Value::Null
            } else {
                json!((i + 1) as f64 * BAND_M)
            };
            json!({
                "altitude_m": [i as f64 * BAND_M, top],
                "measurements": b.measurements,
                "errors": b.errors,
                "rms_error_m": if b.resolved_ok > 0 { json!(b.rms_error_m()) } else { Value::Null },
            })
        })
        .collect();
    let rate = if s.measurements > 0 {
        s.resolution_errors as f64 / s.measurements as f64
    } else {
        0.0
    };
    let ns = if slots > 0 {
        wall_s * threads as f64 * 1e9 / slots as f64
    } else {
        f64::NAN
    };
    Ok(json!({
        "descents": counts.descents,
        "measurements": s.measurements,
        "resolution_errors": s.resolution_errors,
        "failure_rate": rate,
        "failure_rate_ci95": [lo, hi],
        "predicted_errors": predicted,
        "by_pair": by_pair,
        "other_pairs": {"measurements": other.measurements, "errors": other.errors},
        "final_frequency": {"measurements": fin.measurements, "errors": fin.errors},
        "first": s.first,
        "failed": s.failed,
        "held": s.held,
        "premature_f4_switches": counts.premature_f4_switches,
        "switches": counts.switches,
        "by_band": bands,
        "measurements_per_descent": if counts.descents > 0 { s.measurements as f64 / counts.descents as f64 } else { 0.0 },
        "slots_simulated": slots,
        "ns_per_slot_per_core": if ns.is_finite() { json!(ns) } else { Value::Null },
        "wall_s": wall_s,
        "threads": threads,
        "method": c.method,
        "seed": c.seed,
        "beams": c.beams,
        "noise_rel": c.noise_rel,
        "scenario": c.scenario,
        "shard": shard,
    }))
}
