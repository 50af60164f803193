//! `radnav lander montecarlo` and `radnav lander merge`: the statistical trial (SPEC A.4,
//! A.7) — wiring, files, progress; the trial itself is `radnav_lander::trial`.

use crate::params::scenario_error;
use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use radnav_io::lander::presets::{preset, DEFAULT_PRESET};
use radnav_io::lander::scenario::Scenario;
use radnav_io::lander::trial_file::{
    merge_parts, parse_shard, read_partial, scenario_sha256, sharded_run_status, Partial,
    SliceState, TrialConfig,
};
use radnav_io::lander::trial_summary::trial_summary;
use radnav_lander::noise::RangeNoise;
use radnav_lander::trial::{
    shard_runs, Trial, TrialMethod, TrialRunner, TrialSetup, BATCH_DESCENTS,
};
use serde_json::{json, Value};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The radnav version, part of a trial's identity.
const RADNAV_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The resolution method.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodArg {
    /// The seed's scan, k = 4, Δ = 0.05, D̃ = 7300 m (SPEC A.4 a).
    Seed,
    /// Pairwise robust CRT (closed-form rounding, SPEC A.4 b on two frequencies).
    Crt,
    /// Joint maximum likelihood with the propagated prior (SPEC A.4 c), by the general
    /// descent engine (slower).
    Ml,
}

/// `radnav lander montecarlo`.
#[derive(Args, Debug, Clone)]
pub struct MontecarloArgs {
    /// A built-in scenario (default paper-2mps, the seed's 2 m/s descent from 4500 m;
    /// `radnav lander presets` lists them).
    #[arg(long, conflicts_with = "scenario")]
    preset: Option<String>,
    /// A scenario file (TOML).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Number of descents of the whole trial (all shards together).
    #[arg(long)]
    descents: u64,
    /// The trial's seed: descent r draws from streams keyed by (seed, r, stream).
    #[arg(long)]
    seed: u64,
    /// Worker threads (0: all cores; more than the machine's parallelism is capped to it,
    /// with a note). The result does not depend on it.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Resolution method.
    #[arg(long, value_enum, default_value = "seed")]
    method: MethodArg,
    /// Beams counted: 4 (all) or 1 (beam 1 only, as the seed counted). The descents fly
    /// all four beams either way.
    #[arg(long, default_value_t = 4)]
    beams: usize,
    /// Override the scenario's range noise by relative noise σ_rel (ε = D·ξ, ξ ~ N(0, σ²)).
    #[arg(long)]
    noise_rel: Option<f64>,
    /// Write the result (or this shard's partial result) as JSON to FILE (atomically; a
    /// directory is refused); partial results combine with `radnav lander merge`, which
    /// verifies their format version, trial identity, checksum and counters.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary as one compact JSON line (last line of stdout).
    #[arg(long)]
    json: bool,
    /// Run only shard I of N (0 ≤ I < N): the I-th contiguous slice of the descents.
    #[arg(long)]
    shard: Option<String>,
    /// Save progress to FILE (atomically, after every round of batches) and resume from
    /// it when it exists; a checkpoint made with other arguments is refused.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Testing aid: stop (exit 0, no summary) after at least this many batches of this
    /// run, as if killed.
    #[arg(long, hide = true)]
    stop_after_batches: Option<u64>,
    #[command(flatten)]
    work: crate::work::WorkArgs,
}

/// `radnav lander merge`.
#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// Partial results written by `montecarlo --shard I/N --out FILE`.
    #[arg(required_unless_present = "status", conflicts_with = "status")]
    parts: Vec<PathBuf>,
    /// Instead of merging, list the slices of the sharded run in DIR: done (a valid
    /// `part-I.json`), running (a `part-I.ckpt` checkpoint), missing or invalid, with
    /// the descents still to fly.
    #[arg(long, value_name = "DIR")]
    status: Option<PathBuf>,
    /// With --status: the directory of the `part-I.ckpt` checkpoints (default: DIR).
    #[arg(long, value_name = "DIR", requires = "status")]
    checkpoints: Option<PathBuf>,
    /// Print the summary as one compact JSON line.
    #[arg(long)]
    json: bool,
    /// Also write the merged result as JSON.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The scenario's text, its label and the directory its relative paths start from.
fn scenario_source(a: &MontecarloArgs) -> anyhow::Result<(String, String, PathBuf)> {
    match (&a.scenario, &a.preset) {
        (Some(_), Some(_)) => bail!("give either --preset or --scenario, not both"),
        (Some(path), None) => Ok((
            std::fs::read_to_string(path)
                .with_context(|| format!("cannot read scenario {}", path.display()))?,
            format!("scenario:{}", path.display()),
            path.parent()
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        )),
        (None, name) => {
            let name = name.as_deref().unwrap_or(DEFAULT_PRESET);
            let p = preset(name).ok_or_else(|| {
                anyhow::anyhow!("unknown preset {name:?}; `radnav lander presets` lists them")
            })?;
            Ok((
                p.text.to_string(),
                format!("preset:{name}"),
                PathBuf::from("."),
            ))
        }
    }
}

/// The `--shard` argument, (I, N).
fn shard_arg(s: &str) -> anyhow::Result<(u64, u64)> {
    parse_shard(s).context("--shard")
}

/// `radnav lander montecarlo`.
pub fn run_montecarlo(a: &MontecarloArgs) -> anyhow::Result<ExitCode> {
    let (text, label, base) = scenario_source(a)?;
    let scenario = Scenario::parse(&text, &label)?;
    let mut params = scenario.to_params(&text, &label, &base)?;
    if let Some(s) = a.noise_rel {
        if !(s.is_finite() && (0.0..1.0).contains(&s)) {
            bail!("--noise-rel: must be in [0, 1), got {s}");
        }
        params.noise.range = RangeNoise::Relative { sigma_rel: s };
    }
    let method = match a.method {
        MethodArg::Seed => TrialMethod::Seed,
        MethodArg::Crt => TrialMethod::Crt,
        MethodArg::Ml => TrialMethod::Ml,
    };
    if a.descents == 0 {
        bail!("--descents: must be at least 1");
    }
    let n_all_beams = params.beams.len();
    if !(a.beams == 1 || a.beams == n_all_beams) {
        bail!(
            "--beams: 1 or {n_all_beams} (the scenario's beams), got {}",
            a.beams
        );
    }
    let threads = crate::work::cap_threads(a.threads);
    let est_threads = match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    };
    let runs = match &a.shard {
        Some(s) => {
            let (i, n) = shard_arg(s)?;
            shard_runs(a.descents, i, n).map_err(scenario_error)?
        }
        None => 0..a.descents,
    };
    if let Some(code) = crate::work::gate_trial(
        &a.work,
        a.json,
        &scenario,
        &params,
        &text,
        &label,
        runs.end - runs.start,
        est_threads,
    )? {
        return Ok(code);
    }
    let trial = Trial::new(TrialSetup {
        params: params.clone(),
        method,
    })
    .map_err(scenario_error)
    .context("setting up the trial")?;
    let config = TrialConfig {
        scenario: label,
        scenario_sha256: scenario_sha256(trial.descent().params()),
        seed: a.seed,
        descents: a.descents,
        method: method.as_str().into(),
        beams: a.beams,
        noise_rel: a.noise_rel,
        radnav_version: RADNAV_VERSION.into(),
    };
    let runner = TrialRunner::new(&trial, a.seed, threads).map_err(scenario_error)?;
    let mut part = Partial::new(
        config,
        runs.clone(),
        a.shard.clone(),
        runner.threads(),
        trial.empty_counts(),
    );
    let slots_per_descent = trial.descent().slot_count();
    if let Some(cp) = &a.checkpoint {
        if cp.exists() {
            let old = read_partial(cp)?;
            part.resume_from(old, cp, slots_per_descent)?;
            note!(
                "radnav: resuming from {} at descent {} of {}..{}",
                cp.display(),
                part.next_run,
                runs.start,
                runs.end
            );
        }
    }
    let pb =
        crate::progress::Progress::stderr("lander montecarlo", runs.end - runs.start, "descents")
            .resumed_at(part.next_run - runs.start);
    let start_run = part.next_run;
    let t0 = Instant::now();
    let wall_before = part.wall_s;
    let mut io_err: Option<anyhow::Error> = None;
    let mut stopped = false;
    let mut counts = std::mem::replace(&mut part.counts, trial.empty_counts());
    let ran = runner.run(part.next_run..runs.end, &mut counts, &mut |acc, next| {
        pb.set(next - runs.start);
        if let Some(cp) = &a.checkpoint {
            let mut snapshot = part.clone();
            snapshot.next_run = next;
            snapshot.wall_s = wall_before + t0.elapsed().as_secs_f64();
            snapshot.slots_simulated += (next - start_run) * slots_per_descent;
            snapshot.counts = acc.clone();
            if let Err(e) = snapshot.write(cp, false) {
                io_err = Some(e.into());
                return ControlFlow::Break(());
            }
        }
        if let Some(n) = a.stop_after_batches {
            if (next - start_run) >= n * BATCH_DESCENTS {
                stopped = true;
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    });
    let next = match ran {
        Ok(next) => next,
        Err(e) => {
            pb.finish(part.next_run - runs.start);
            return Err(e.into());
        }
    };
    pb.finish(next - runs.start);
    if let Some(e) = io_err {
        return Err(e);
    }
    part.counts = counts;
    part.slots_simulated += (next - start_run) * slots_per_descent;
    part.wall_s = wall_before + t0.elapsed().as_secs_f64();
    part.next_run = next;
    if stopped && next < runs.end {
        note!(
            "radnav: stopped at descent {next} of {}..{} (--stop-after-batches)",
            runs.start,
            runs.end
        );
        return Ok(ExitCode::SUCCESS);
    }
    let summary = summarize(&part)?;
    part.summary = Some(summary.clone());
    if let Some(out) = &a.out {
        part.write(out, true)?;
    }
    if let Some(cp) = &a.checkpoint {
        part.write(cp, false)?;
    }
    print_summary(&summary, a.json)?;
    Ok(ExitCode::SUCCESS)
}

/// `radnav lander merge`.
pub fn run_merge(a: &MergeArgs) -> anyhow::Result<ExitCode> {
    if let Some(dir) = &a.status {
        return run_status(dir, a.checkpoints.as_deref().unwrap_or(dir), a.json);
    }
    let parts = a
        .parts
        .iter()
        .map(|p| Ok((p.clone(), read_partial(p)?)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut whole = merge_parts(parts)?;
    let summary = summarize(&whole)?;
    whole.summary = Some(summary.clone());
    if let Some(out) = &a.out {
        whole.write(out, true)?;
    }
    print_summary(&summary, a.json)?;
    Ok(ExitCode::SUCCESS)
}

/// `radnav lander merge --status DIR`: which slices are done, running or missing.
fn run_status(dir: &Path, ckpt_dir: &Path, as_json: bool) -> anyhow::Result<ExitCode> {
    let st = sharded_run_status(dir, ckpt_dir).context("--status")?;
    let slices = &st.slices;
    let (n_shards, descents) = (st.shards, st.descents);
    let count = |s| st.count(s);
    let to_fly = st.to_fly();
    if as_json {
        outln!(
            "{}",
            json!({
                "directory": dir.display().to_string(),
                "checkpoints": ckpt_dir.display().to_string(),
                "trial_id": st.trial_id,
                "descents": descents,
                "shards": n_shards,
                "done": count(SliceState::Done),
                "running": count(SliceState::Running),
                "missing": count(SliceState::Missing),
                "invalid": count(SliceState::Invalid),
                "descents_to_fly": to_fly,
                "slices": slices,
            })
        )?;
        return Ok(ExitCode::SUCCESS);
    }
    let opt = |v: Option<u64>| v.map_or_else(|| "?".to_string(), |v| v.to_string());
    outln!(
        "{}: {n_shards} shards of {} descents: {} done, {} running, {} missing, {} invalid; {} descents to fly",
        dir.display(),
        opt(descents),
        count(SliceState::Done),
        count(SliceState::Running),
        count(SliceState::Missing),
        count(SliceState::Invalid),
        opt(to_fly)
    )?;
    for x in slices {
        let range = x
            .runs
            .map_or_else(|| "?".to_string(), |[a, b]| format!("{a}..{b}"));
        let detail = match x.state {
            SliceState::Running => {
                format!("  at {} ({} to fly)", opt(x.next_run), opt(x.to_fly))
            }
            SliceState::Done => String::new(),
            _ => format!("  ({} to fly)", opt(x.to_fly)),
        };
        outln!("  {:>4}  {:<8} {range}{detail}", x.shard, x.state.as_str())?;
        if let Some(e) = &x.error {
            outln!("        {e}")?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The summary (`radnav_io::lander::trial_summary`) of a part's counters.
fn summarize(p: &Partial) -> anyhow::Result<Value> {
    Ok(trial_summary(
        &p.config().label(),
        &p.counts,
        p.wall_s,
        p.threads,
        p.slots_simulated,
        p.shard(),
    )?)
}

fn print_summary(s: &Value, as_json: bool) -> anyhow::Result<()> {
    if as_json {
        outln!("{}", serde_json::to_string(s)?)?;
        return Ok(());
    }
    let g = |k: &str| s.get(k).cloned().unwrap_or(Value::Null);
    outln!(
        "{} descents, {} measurements ({} beams counted), method {}, seed {}",
        g("descents"),
        g("measurements"),
        g("beams"),
        g("method").as_str().unwrap_or(""),
        g("seed")
    )?;
    outln!(
        "resolution errors {}  (rate {}, 95 % CI [{}, {}]); predicted by the pair formula {}{}",
        g("resolution_errors"),
        num(&g("failure_rate"), |x| format!("{x:.3e}")),
        num(&s["failure_rate_ci95"][0], |x| format!("{x:.3e}")),
        num(&s["failure_rate_ci95"][1], |x| format!("{x:.3e}")),
        num(&g("predicted_errors"), |x| format!("{x:.2}")),
        // SPEC A.4: the formula is exact where rounding decides (crt, the seed's (f1, f2));
        // the seed's other pairs fall back on D_last, which the formula does not model.
        if g("method").as_str() == Some("seed") {
            " (an upper bound: exact for pairs decided by δ, not for those decided by D_last)"
        } else {
            ""
        }
    )?;
    if let Some(m) = s["by_pair"].as_object() {
        for (k, v) in m {
            outln!(
                "  {k}: {} resolutions, {} errors, {} predicted",
                v["measurements"],
                v["errors"],
                num(&v["predicted_errors"], |x| format!("{x:.2}"))
            )?;
        }
    }
    outln!(
        "premature f4 switches {}; wall {} s on {} threads ({})",
        g("premature_f4_switches"),
        num(&g("wall_s"), |x| format!("{x:.2}")),
        g("threads"),
        match g("ns_per_slot_per_core").as_f64() {
            Some(ns) if ns.is_finite() => format!("{ns:.2} ns per slot per core"),
            _ => "no slots flown".to_string(),
        }
    )?;
    Ok(())
}

/// A summary number as text: `fmt` of a finite value, "n/a" where the summary has none
/// (SPEC section 6: no NaN or infinity is printed).
fn num(v: &Value, fmt: impl Fn(f64) -> String) -> String {
    match v.as_f64() {
        Some(x) if x.is_finite() => fmt(x),
        _ => "n/a".to_string(),
    }
}
