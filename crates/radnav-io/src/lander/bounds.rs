//! Work bounds of a descent (SPEC section 6): how many slots a scenario asks for, how many
//! bytes `radnav lander simulate` would write and about how long it would take, checked
//! before anything runs.
//!
//! A descent of more than [`MAX_SLOTS_PER_DESCENT`] slots (the paper presets need 54 889
//! and 1 952), or whose `simulate` outputs would exceed [`MAX_OUTPUT_BYTES`], is refused
//! with an error that gives the numbers and the key to change, unless the caller allows
//! large work (`--allow-large`). Beyond [`HARD_MAX_SLOTS`] (2⁵³: slot time stamps k·T are
//! no longer exact) nothing runs, allowed or not.
//!
//! The byte and time figures are estimates from the paper-2mps preset's measured average
//! row widths and costs (within about 10 % for the presets); they scale linearly with the
//! slots.

use crate::lander::scenario::{fmt_num, locate_key, Scenario, ScenarioError};
use radnav_lander::descent::{DescentParams, ResolverParams};
use radnav_lander::schedule::Schedule;
use radnav_lander::terrain::Terrain;
use radnav_lander::trajectory::Trajectory;

/// The most slots one descent may need without `--allow-large`.
pub const MAX_SLOTS_PER_DESCENT: u64 = 100_000_000;
/// The most bytes `simulate` may write without `--allow-large` (2 GB).
pub const MAX_OUTPUT_BYTES: u64 = 2_000_000_000;
/// No descent runs beyond 2⁵³ slots, allowed or not.
pub const HARD_MAX_SLOTS: u64 = 1 << 53;

/// Bytes per slot of `measurements.csv` plus the figures' points (paper-2mps: 228 + 32).
pub const BYTES_PER_SLOT: u64 = 262;
/// Bytes per cycle of `estimates.csv` (paper-2mps: 221).
pub const BYTES_PER_CYCLE: u64 = 225;
/// Fixed bytes: `summary.json`, figure frames.
pub const BYTES_FIXED: u64 = 20_000;
/// Wall time per slot of `simulate` (release build, with the CSV and figure writing), s.
pub const SIMULATE_S_PER_SLOT: f64 = 12e-6;
/// CPU time per slot of the trial's fast path (plane terrain, `seed` or `crt`), s.
pub const TRIAL_FAST_S_PER_SLOT: f64 = 90e-9;
/// CPU time per slot of the trial through the descent engine (`ml`, height maps), s.
pub const TRIAL_ENGINE_S_PER_SLOT: f64 = 600e-9;

/// What a scenario's descent costs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkEstimate {
    /// Slots of one descent (as f64: it may exceed any integer type).
    pub slots: f64,
    /// Four-beam (N-beam) cycles of one descent.
    pub cycles: f64,
    /// Bytes `simulate` would write.
    pub simulate_bytes: f64,
    /// Estimated `simulate` wall time, s (release build).
    pub simulate_s: f64,
    /// Estimated trial CPU time per descent, s (release build, one core).
    pub trial_cpu_s_per_descent: f64,
}

impl WorkEstimate {
    /// The estimate for validated descent parameters; `None` when the trajectory or the
    /// schedule is invalid (their own checks report that).
    pub fn of(params: &DescentParams) -> Option<Self> {
        let tr = Trajectory::new(params.trajectory).ok()?;
        let n_beams = params.beams.len();
        let sc = Schedule::new(&params.schedule, n_beams).ok()?;
        let slots = (tr.end_time_s() / sc.slot_s()).ceil().max(0.0);
        let cycles = (slots / n_beams as f64).ceil();
        let simulate_bytes =
            slots * BYTES_PER_SLOT as f64 + cycles * BYTES_PER_CYCLE as f64 + BYTES_FIXED as f64;
        let engine = matches!(params.terrain, Terrain::HeightMap(_))
            || matches!(params.processing.resolver, ResolverParams::Ml { .. });
        let per_slot = if engine {
            TRIAL_ENGINE_S_PER_SLOT
        } else {
            TRIAL_FAST_S_PER_SLOT
        };
        Some(Self {
            slots,
            cycles,
            simulate_bytes,
            simulate_s: slots * SIMULATE_S_PER_SLOT,
            trial_cpu_s_per_descent: slots * per_slot,
        })
    }

    /// Slots as an integer (saturating).
    pub fn slots_u64(&self) -> u64 {
        self.slots as u64
    }
}

/// Which limit a check applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Work {
    /// `lander simulate`: the slot limit and the output-size limit.
    Simulate,
    /// `lander montecarlo`: the slot limit per descent (the outputs are counters).
    Trial,
}

/// The key whose value most enlarges the slot count against the paper-2mps preset
/// (4500 m drop at 2 m/s in 40.992 ms slots), and a sentence naming the others.
fn culprit(sc: &Scenario) -> (&'static str, String) {
    let t = &sc.trajectory;
    let drop = (t.start_altitude_m - t.end_altitude_m).max(0.0);
    let factors = [
        ("trajectory.descent_rate_mps", 2.0 / t.descent_rate_mps),
        ("instrument.slot_ms", 40.992 / sc.instrument.slot_ms),
        ("trajectory.start_altitude_m", drop / 4500.0),
    ];
    let key = factors
        .iter()
        .copied()
        .filter(|(_, f)| !f.is_nan())
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or("trajectory.descent_rate_mps", |(k, _)| k);
    let how = format!(
        "{} m drop (trajectory.start_altitude_m − end_altitude_m) at {} m/s \
         (trajectory.descent_rate_mps) in {} ms slots (instrument.slot_ms)",
        fmt_num(drop),
        fmt_num(t.descent_rate_mps),
        fmt_num(sc.instrument.slot_ms)
    );
    (key, how)
}

/// Human-readable bytes (B, kB, MB, GB; powers of 1000).
pub fn human_bytes(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.2} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else if b >= 1e3 {
        format!("{:.1} kB", b / 1e3)
    } else {
        format!("{b:.0} B")
    }
}

/// Refuse a descent beyond the limits (unless `allow_large`, and never beyond
/// [`HARD_MAX_SLOTS`]); the error names the file, the key to change and its line.
pub fn check(
    est: &WorkEstimate,
    work: Work,
    sc: &Scenario,
    text: &str,
    file: &str,
    allow_large: bool,
) -> Result<(), ScenarioError> {
    let (key, how) = culprit(sc);
    let fail = |message: String| {
        Err(ScenarioError {
            file: file.to_string(),
            line: locate_key(text, key),
            key: key.to_string(),
            message,
        })
    };
    if est.slots.is_nan() || est.slots > HARD_MAX_SLOTS as f64 {
        return fail(format!(
            "the descent needs {:.3e} slots ({how}), beyond 2^53 = {HARD_MAX_SLOTS}, where \
             slot time stamps are no longer exact; no descent this long can run",
            est.slots
        ));
    }
    if allow_large {
        return Ok(());
    }
    if est.slots > MAX_SLOTS_PER_DESCENT as f64 {
        return fail(format!(
            "the descent needs {} slots ({how}), more than the limit of {MAX_SLOTS_PER_DESCENT} \
             (the paper presets need 54889); change {key}, or give --allow-large to run it",
            est.slots_u64()
        ));
    }
    if work == Work::Simulate && est.simulate_bytes > MAX_OUTPUT_BYTES as f64 {
        return fail(format!(
            "the outputs would be about {} ({} slots, {how}), more than the limit of {}; \
             change {key}, or give --allow-large to write them",
            human_bytes(est.simulate_bytes),
            est.slots_u64(),
            human_bytes(MAX_OUTPUT_BYTES as f64)
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lander::presets::PRESETS;
    use std::path::Path;

    fn estimate(text: &str) -> (Scenario, WorkEstimate) {
        let sc = Scenario::parse(text, "t.toml").unwrap();
        let p = sc.to_params(text, "t.toml", Path::new(".")).unwrap();
        let e = WorkEstimate::of(&p).unwrap();
        (sc, e)
    }

    #[test]
    fn presets_are_within_the_limits() {
        for p in &PRESETS {
            let (sc, e) = estimate(p.text);
            check(&e, Work::Simulate, &sc, p.text, p.name, false).unwrap();
        }
        let (_, e) = estimate(PRESETS[0].text);
        assert_eq!(e.slots_u64(), 54_889);
        assert_eq!(e.cycles, 13_723.0);
        // The measured outputs of paper-2mps are 16.97 MB.
        assert!((e.simulate_bytes / 16.97e6 - 1.0).abs() < 0.1, "{e:?}");
    }

    #[test]
    fn slow_descent_is_refused_with_numbers_and_key() {
        let text = PRESETS[0]
            .text
            .replace("descent_rate_mps = 2.0", "descent_rate_mps = 1e-9");
        let (sc, e) = estimate(&text);
        let err = check(&e, Work::Trial, &sc, &text, "t.toml", false)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("t.toml:26: trajectory.descent_rate_mps: the descent needs"),
            "{err}"
        );
        assert!(
            err.contains("100000000") && err.contains("--allow-large"),
            "{err}"
        );
        assert!(check(&e, Work::Trial, &sc, &text, "t.toml", true).is_ok());
        // 1e-300 m/s: beyond 2^53 slots, refused even when allowed.
        let text = PRESETS[0]
            .text
            .replace("descent_rate_mps = 2.0", "descent_rate_mps = 1e-300");
        let (sc, e) = estimate(&text);
        let err = check(&e, Work::Trial, &sc, &text, "t.toml", true)
            .unwrap_err()
            .to_string();
        assert!(err.contains("2^53"), "{err}");
    }

    #[test]
    fn large_outputs_are_refused_for_simulate_only() {
        // 1e6 m at 2 m/s: 1.2e7 slots, under the slot limit, about 3.8 GB of outputs.
        let text = PRESETS[0]
            .text
            .replace("start_altitude_m = 4500.0", "start_altitude_m = 1e6")
            .replace("max_range_m = 7300.0", "max_range_m = 2e6");
        let (sc, e) = estimate(&text);
        assert!(e.slots < MAX_SLOTS_PER_DESCENT as f64);
        let err = check(&e, Work::Simulate, &sc, &text, "t.toml", false)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("t.toml:24: trajectory.start_altitude_m: the outputs would be about"),
            "{err}"
        );
        assert!(check(&e, Work::Trial, &sc, &text, "t.toml", false).is_ok());
        // Tiny slots name instrument.slot_ms.
        let text = PRESETS[0]
            .text
            .replace("slot_ms = 40.992", "slot_ms = 1e-6");
        let (sc, e) = estimate(&text);
        let err = check(&e, Work::Trial, &sc, &text, "t.toml", false)
            .unwrap_err()
            .to_string();
        assert!(err.contains(": instrument.slot_ms: "), "{err}");
    }
}
