//! Work bounds at the command line: `--dry-run`, `--allow-large` and the `--threads` cap
//! (SPEC section 6). The limits and estimates are `radnav_io::bounds`.

use anyhow::Context;
use clap::Args;
use radnav_io::bounds::{
    check, human_bytes, Work, WorkEstimate, HARD_MAX_SLOTS, MAX_OUTPUT_BYTES, MAX_SLOTS_PER_DESCENT,
};
use radnav_io::scenario::Scenario;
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
        eprintln!("radnav: montecarlo: {line}");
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
        eprintln!(
            "radnav: note: --threads {requested} capped to {avail}, the machine's parallelism \
             (the results do not depend on it)"
        );
        avail
    } else {
        requested
    }
}
