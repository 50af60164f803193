//! Work bounds at the command line: `--dry-run`, `--allow-large` and the `--threads` cap
//! (SPEC section 6). The limits and estimates are `radnav_io::lander::bounds`.

use anyhow::Context;
use clap::Args;
use radnav_io::lander::bounds::{
    check, human_bytes, Work, WorkEstimate, HARD_MAX_SLOTS, MAX_OUTPUT_BYTES, MAX_SLOTS_PER_DESCENT,
};
use radnav_io::lander::scenario::Scenario;
use radnav_lander::descent::DescentParams;
use serde_json::{json, Value};
use std::process::ExitCode;

/// The work-bound flags of `lander simulate` and `lander montecarlo`.
#[derive(Args, Debug, Clone, Default)]
pub struct WorkArgs {
    /// Check the scenario and print the slots per descent, the output bytes and the
    /// estimated time (one JSON object with --json), then exit 0 without running.
    #[arg(long)]
    pub dry_run: bool,
    /// Run a descent beyond the limits (more than 1e8 slots, or outputs above 2 GB); the
    /// paper presets need 54 889 slots and 17 MB.
    #[arg(long)]
    pub allow_large: bool,
}

/// The estimate, or an error when the parameters cannot give one.
fn estimate(params: &DescentParams, label: &str) -> anyhow::Result<WorkEstimate> {
    WorkEstimate::of(params).with_context(|| format!("scenario {label}: invalid trajectory"))
}

fn limits() -> Value {
    json!({
        "max_slots_per_descent": MAX_SLOTS_PER_DESCENT,
        "max_output_bytes": MAX_OUTPUT_BYTES,
        "hard_max_slots": HARD_MAX_SLOTS,
    })
}

/// Human-readable seconds.
fn human_s(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.2} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} days", s / 86_400.0)
    }
}

/// `lander simulate`: refuse work beyond the limits; with `--dry-run` print the
/// estimate and return the exit code (the caller returns it without running).
pub fn gate_simulate(
    w: &WorkArgs,
    as_json: bool,
    scenario: &Scenario,
    params: &DescentParams,
    text: &str,
    label: &str,
) -> anyhow::Result<Option<ExitCode>> {
    let est = estimate(params, label)?;
    let verdict = check(&est, Work::Simulate, scenario, text, label, w.allow_large);
    if !w.dry_run {
        verdict?;
        return Ok(None);
    }
    let refusal = verdict.err().map(|e| e.to_string());
    if as_json {
        println!(
            "{}",
            json!({
                "dry_run": true,
                "command": "lander simulate",
                "scenario": label,
                "slots_per_descent": est.slots,
                "cycles_per_descent": est.cycles,
                "output_bytes": est.simulate_bytes,
                "estimated_s": est.simulate_s,
                "limits": limits(),
                "allow_large": w.allow_large,
                "within_limits": refusal.is_none(),
                "refusal": refusal,
            })
        );
    } else {
        println!(
            "{label}: {} slots per descent ({} cycles); outputs about {} ({} bytes); \
             estimated time {} (release build)",
            est.slots,
            est.cycles,
            human_bytes(est.simulate_bytes),
            est.simulate_bytes,
            human_s(est.simulate_s)
        );
        match refusal {
            None => println!("within the limits; dry run, nothing written"),
            Some(r) => println!("would be refused: {r}"),
        }
    }
    Ok(Some(ExitCode::SUCCESS))
}

/// `lander montecarlo`: refuse a descent beyond the limits, print the trial's total
/// (descents × slots) on stderr before it starts; with `--dry-run` print it on stdout and
/// return the exit code.
#[allow(clippy::too_many_arguments)]
pub fn gate_trial(
    w: &WorkArgs,
    as_json: bool,
    scenario: &Scenario,
    params: &DescentParams,
    text: &str,
    label: &str,
    descents: u64,
    threads: usize,
) -> anyhow::Result<Option<ExitCode>> {
    let est = estimate(params, label)?;
    let verdict = check(&est, Work::Trial, scenario, text, label, w.allow_large);
    let total = est.slots * descents as f64;
    if total >= u64::MAX as f64 {
        anyhow::bail!(
            "--descents: {descents} descents × {} slots = {total:e} slots overflows the slot \
             counter; run fewer descents (or shard the trial)",
            est.slots
        );
    }
    let cpu_s = est.trial_cpu_s_per_descent * descents as f64;
    let wall_s = cpu_s / threads.max(1) as f64;
    let line = format!(
        "{descents} descents × {} slots = {total} slots; estimated {} on {threads} thread(s) \
         (release build)",
        est.slots,
        human_s(wall_s)
    );
    if !w.dry_run {
        verdict?;
        note!("radnav: montecarlo: {line}");
        return Ok(None);
    }
    let refusal = verdict.err().map(|e| e.to_string());
    if as_json {
        println!(
            "{}",
            json!({
                "dry_run": true,
                "command": "lander montecarlo",
                "scenario": label,
                "descents": descents,
                "slots_per_descent": est.slots,
                "total_slots": total,
                "threads": threads,
                "output_bytes": 0,
                "estimated_s": wall_s,
                "estimated_cpu_s": cpu_s,
                "limits": limits(),
                "allow_large": w.allow_large,
                "within_limits": refusal.is_none(),
                "refusal": refusal,
            })
        );
    } else {
        println!("{label}: {line}; outputs: the summary only");
        match refusal {
            None => println!("within the limits; dry run, nothing run"),
            Some(r) => println!("would be refused: {r}"),
        }
    }
    Ok(Some(ExitCode::SUCCESS))
}

/// The worker threads: 0 means all cores; more than the machine's parallelism is capped
/// to it with a note on stderr (results do not depend on the thread count).
pub fn cap_threads(requested: usize) -> usize {
    let avail = std::thread::available_parallelism().map_or(1, |n| n.get());
    if requested > avail {
        note!(
            "radnav: note: --threads {requested} capped to {avail}, the machine's parallelism \
             (the results do not depend on it)"
        );
        avail
    } else {
        requested
    }
}

/// The work-bound flags of `transit simulate`.
#[derive(Args, Debug, Clone, Default)]
pub struct TransitWorkArgs {
    /// Check the scenario and print the samples per channel, the output bytes and the
    /// estimated time (one JSON object with --json), then exit 0 without writing.
    #[arg(long)]
    pub dry_run: bool,
    /// Write echoes.csv even when it would exceed 2 GB.
    #[arg(long)]
    pub allow_large: bool,
}

/// Bytes per sample of `echoes.csv` (the paper preset: 67.9).
const ECHO_BYTES_PER_SAMPLE: f64 = 72.0;
/// Wall time per sample of `transit simulate` (three channels, with the writing), s.
const ECHO_S_PER_SAMPLE: f64 = 2e-6;

/// `transit simulate`: refuse an echoes.csv above 2 GB unless allowed; with `--dry-run`
/// print the estimate and return the exit code.
pub fn gate_transit_simulate(
    w: &TransitWorkArgs,
    as_json: bool,
    scenario: &radnav_transit::scenario::Scenario,
    label: &str,
) -> anyhow::Result<Option<ExitCode>> {
    let p = &scenario.pass;
    let samples = ((p.t_end_s - p.t_start_s) * scenario.signal.sample_rate_hz).floor() + 1.0;
    let bytes = samples * ECHO_BYTES_PER_SAMPLE + 1000.0;
    let est_s = samples * ECHO_S_PER_SAMPLE;
    let refusal = (bytes > MAX_OUTPUT_BYTES as f64 && !w.allow_large).then(|| {
        format!(
            "scenario {label}: signal.sample_rate_hz: echoes.csv would be about {} ({samples} \
             samples per channel from (pass.t_end_s − pass.t_start_s) × signal.sample_rate_hz), \
             more than the limit of {}; lower signal.sample_rate_hz or shorten the window, or \
             give --allow-large",
            human_bytes(bytes),
            human_bytes(MAX_OUTPUT_BYTES as f64)
        )
    });
    if !w.dry_run {
        if let Some(r) = refusal {
            anyhow::bail!(r);
        }
        return Ok(None);
    }
    if as_json {
        println!(
            "{}",
            json!({
                "dry_run": true,
                "command": "transit simulate",
                "scenario": label,
                "samples_per_channel": samples,
                "output_bytes": bytes,
                "estimated_s": est_s,
                "limits": {"max_output_bytes": MAX_OUTPUT_BYTES},
                "allow_large": w.allow_large,
                "within_limits": refusal.is_none(),
                "refusal": refusal,
            })
        );
    } else {
        println!(
            "{label}: {samples} samples per channel; echoes.csv about {} ({bytes} bytes); \
             estimated time {} (release build)",
            human_bytes(bytes),
            human_s(est_s)
        );
        match refusal {
            None => println!("within the limits; dry run, nothing written"),
            Some(r) => println!("would be refused: {r}"),
        }
    }
    Ok(Some(ExitCode::SUCCESS))
}
