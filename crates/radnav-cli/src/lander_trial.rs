//! `radnav lander montecarlo` and `radnav lander merge`: the statistical trial (SPEC A.4,
//! A.7) — wiring, files, progress; the trial itself is `radnav_lander::trial`.

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use radnav_io::presets::{preset, DEFAULT_PRESET};
use radnav_io::scenario::Scenario;
use radnav_lander::noise::RangeNoise;
use radnav_lander::schedule::Schedule;
use radnav_lander::trial::{
    shard_runs, Trial, TrialCounts, TrialMethod, TrialRunner, TrialSetup, BAND_M, BATCH_DESCENTS,
    N_BANDS,
};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The format tag of partial results and checkpoints.
const FORMAT: &str = "radnav-montecarlo-partial/1";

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
    /// Worker threads (0: all cores). The result does not depend on it.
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
    /// Write the result (or this shard's partial result) as JSON to FILE; partial results
    /// combine with `radnav lander merge`.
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
}

/// `radnav lander merge`.
#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// Partial results written by `montecarlo --shard I/N --out FILE`.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// Print the summary as one compact JSON line.
    #[arg(long)]
    json: bool,
    /// Also write the merged result as JSON.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// What identifies a trial: parts and checkpoints must agree on all of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct RunConfig {
    /// "preset:NAME" or "scenario:PATH".
    scenario: String,
    /// FNV-1a hash of the descent parameters actually flown.
    params_hash: String,
    seed: u64,
    descents: u64,
    method: String,
    beams: usize,
    noise_rel: Option<f64>,
}

/// A (partial) result: the counters of descents `runs[0]..next_run`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Partial {
    format: String,
    config: RunConfig,
    /// This part's slice of descents [start, end).
    runs: [u64; 2],
    /// The next descent not yet flown (`runs[1]` when complete).
    next_run: u64,
    /// Shard "I/N", if any.
    shard: Option<String>,
    threads: usize,
    /// Wall time spent on this part's descents so far (summed over resumptions), s.
    wall_s: f64,
    /// Slots simulated (all beams), for throughput.
    slots_simulated: u64,
    counts: TrialCounts,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    summary: Option<Value>,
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

fn fnv1a(s: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn parse_shard(s: &str) -> anyhow::Result<(u64, u64)> {
    let (i, n) = s
        .split_once('/')
        .with_context(|| format!("--shard: expected I/N (e.g. 0/3), got {s:?}"))?;
    let i: u64 = i
        .trim()
        .parse()
        .with_context(|| format!("--shard: I in {s:?} is not a non-negative integer"))?;
    let n: u64 = n
        .trim()
        .parse()
        .with_context(|| format!("--shard: N in {s:?} is not a positive integer"))?;
    if n == 0 || i >= n {
        bail!("--shard: need 0 ≤ I < N, got {i}/{n}");
    }
    Ok((i, n))
}

fn read_partial(path: &Path) -> anyhow::Result<Partial> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse_partial(&text, &path.display().to_string())
}

/// Parse a partial result or checkpoint (`--out`/`--checkpoint` of `montecarlo`, the
/// input of `merge`); errors name `name`.
pub fn parse_partial(text: &str, name: &str) -> anyhow::Result<Partial> {
    let p: Partial = serde_json::from_str(text)
        .with_context(|| format!("{name}: not a radnav montecarlo result"))?;
    if p.format != FORMAT {
        bail!("{name}: format {:?}, expected {FORMAT:?}", p.format);
    }
    check_partial(&p).map_err(|m| anyhow::anyhow!("{name}: {m}"))?;
    Ok(p)
}

/// What resuming and `merge` rely on: the slice lies in the trial, the counters are of
/// the descents flown and have one shape, the wall time is a time.
fn check_partial(p: &Partial) -> Result<(), String> {
    let [start, end] = p.runs;
    if start > end || end > p.config.descents {
        return Err(format!(
            "runs {start}..{end} is not a slice of the trial's {} descents",
            p.config.descents
        ));
    }
    if !(start..=end).contains(&p.next_run) {
        return Err(format!(
            "next_run {} lies outside runs {start}..{end}",
            p.next_run
        ));
    }
    if p.counts.descents != p.next_run - start {
        return Err(format!(
            "counts.descents is {}, but descents {start}..{} were flown",
            p.counts.descents, p.next_run
        ));
    }
    if !(p.wall_s.is_finite() && p.wall_s >= 0.0) {
        return Err(format!("wall_s must be finite and ≥ 0, got {}", p.wall_s));
    }
    let beams = &p.counts.beams;
    let Some(first) = beams.first() else {
        return Err("counts.beams is empty".into());
    };
    if first.pairs.len() < 2 || beams.iter().any(|b| b.pairs.len() != first.pairs.len()) {
        return Err(
            "counts.beams[].pairs: every beam needs the same pair counters, \
             the rotation pairs then \"other\" and \"final\""
                .into(),
        );
    }
    if beams.iter().any(|b| b.bands.len() != N_BANDS) {
        return Err(format!(
            "counts.beams[].bands: every beam needs {N_BANDS} altitude bands"
        ));
    }
    Ok(())
}

/// Write atomically: a temporary file beside the target, then rename over it.
fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
    Ok(())
}

fn first_difference(a: &RunConfig, b: &RunConfig) -> String {
    let (va, vb) = (json!(a), json!(b));
    if let (Some(ma), Some(mb)) = (va.as_object(), vb.as_object()) {
        for (k, x) in ma {
            if mb.get(k) != Some(x) {
                return format!(
                    "{k}: {} there, {} now",
                    mb.get(k).unwrap_or(&Value::Null),
                    x
                );
            }
        }
    }
    "the configuration".into()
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
    let trial = Trial::new(TrialSetup {
        params: params.clone(),
        method,
    })
    .context("setting up the trial")?;
    let config = RunConfig {
        scenario: label,
        params_hash: fnv1a(&format!("{:?}", trial.descent().params())),
        seed: a.seed,
        descents: a.descents,
        method: method.as_str().into(),
        beams: a.beams,
        noise_rel: a.noise_rel,
    };
    let runs = match &a.shard {
        Some(s) => {
            let (i, n) = parse_shard(s)?;
            shard_runs(a.descents, i, n)?
        }
        None => 0..a.descents,
    };
    let runner = TrialRunner::new(&trial, a.seed, a.threads)?;
    let mut part = Partial {
        format: FORMAT.into(),
        config: config.clone(),
        runs: [runs.start, runs.end],
        next_run: runs.start,
        shard: a.shard.clone(),
        threads: runner.threads(),
        wall_s: 0.0,
        slots_simulated: 0,
        counts: trial.empty_counts(),
        summary: None,
    };
    if let Some(cp) = &a.checkpoint {
        if cp.exists() {
            let old = read_partial(cp)?;
            if old.config != config {
                bail!(
                    "checkpoint {} was made with other arguments ({}); remove it or give another --checkpoint",
                    cp.display(),
                    first_difference(&config, &old.config)
                );
            }
            if old.runs != part.runs {
                bail!(
                    "checkpoint {} covers descents {}..{}, this run {}..{} (another --shard); remove it or give another --checkpoint",
                    cp.display(),
                    old.runs[0],
                    old.runs[1],
                    part.runs[0],
                    part.runs[1]
                );
            }
            eprintln!(
                "radnav: resuming from {} at descent {} of {}..{}",
                cp.display(),
                old.next_run,
                old.runs[0],
                old.runs[1]
            );
            part.next_run = old.next_run;
            part.wall_s = old.wall_s;
            part.slots_simulated = old.slots_simulated;
            part.counts = old.counts;
        }
    }
    let slots_per_descent = trial.descent().slot_count();
    let pb = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(
            Some(runs.end - runs.start),
            ProgressDrawTarget::stderr_with_hz(4),
        )
    } else {
        ProgressBar::hidden()
    };
    pb.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} descents  {per_sec}  elapsed {elapsed}  ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_position(part.next_run - runs.start);
    let start_run = part.next_run;
    let t0 = Instant::now();
    let wall_before = part.wall_s;
    let mut io_err: Option<anyhow::Error> = None;
    let mut stopped = false;
    let mut counts = std::mem::replace(&mut part.counts, trial.empty_counts());
    let next = runner.run(part.next_run..runs.end, &mut counts, &mut |acc, next| {
        pb.set_position(next - runs.start);
        if let Some(cp) = &a.checkpoint {
            let snapshot = Partial {
                next_run: next,
                wall_s: wall_before + t0.elapsed().as_secs_f64(),
                slots_simulated: part.slots_simulated + (next - start_run) * slots_per_descent,
                counts: acc.clone(),
                ..part.clone()
            };
            let res = serde_json::to_string(&snapshot)
                .context("serialising the checkpoint")
                .and_then(|t| write_atomic(cp, &t));
            if let Err(e) = res {
                io_err = Some(e);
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
    })?;
    pb.finish_and_clear();
    if let Some(e) = io_err {
        return Err(e);
    }
    part.counts = counts;
    part.slots_simulated += (next - start_run) * slots_per_descent;
    part.wall_s = wall_before + t0.elapsed().as_secs_f64();
    part.next_run = next;
    if stopped && next < runs.end {
        eprintln!(
            "radnav: stopped at descent {next} of {}..{} (--stop-after-batches)",
            runs.start, runs.end
        );
        return Ok(ExitCode::SUCCESS);
    }
    let summary = summarize(
        &part.config,
        &part.counts,
        part.wall_s,
        part.threads,
        part.slots_simulated,
        &a.shard,
    )?;
    part.summary = Some(summary.clone());
    if let Some(out) = &a.out {
        write_atomic(out, &serde_json::to_string_pretty(&part)?)?;
    }
    if let Some(cp) = &a.checkpoint {
        write_atomic(cp, &serde_json::to_string(&part)?)?;
    }
    print_summary(&summary, a.json)?;
    Ok(ExitCode::SUCCESS)
}

/// `radnav lander merge`.
pub fn run_merge(a: &MergeArgs) -> anyhow::Result<ExitCode> {
    let mut parts = Vec::with_capacity(a.parts.len());
    for p in &a.parts {
        let part = read_partial(p)?;
        if part.next_run != part.runs[1] {
            bail!(
                "{}: incomplete (descents {}..{} of {}..{} done); finish it with the same arguments and --checkpoint",
                p.display(),
                part.runs[0],
                part.next_run,
                part.runs[0],
                part.runs[1]
            );
        }
        parts.push((p.clone(), part));
    }
    let config = parts[0].1.config.clone();
    for (p, part) in &parts {
        if part.config != config {
            bail!(
                "{} belongs to another trial than {} ({})",
                p.display(),
                parts[0].0.display(),
                first_difference(&part.config, &config)
            );
        }
    }
    parts.sort_by_key(|(_, p)| p.runs[0]);
    let mut expect = 0u64;
    for (p, part) in &parts {
        if part.runs[0] != expect {
            bail!(
                "{} covers descents {}..{}, but descents from {} are {}",
                p.display(),
                part.runs[0],
                part.runs[1],
                expect,
                if part.runs[0] > expect {
                    "missing"
                } else {
                    "covered twice"
                }
            );
        }
        expect = part.runs[1];
    }
    if expect != config.descents {
        bail!(
            "the parts cover descents 0..{expect} of the trial's {}",
            config.descents
        );
    }
    let mut counts = parts[0].1.counts.clone();
    let (mut wall, mut slots, mut threads) = (
        parts[0].1.wall_s,
        parts[0].1.slots_simulated,
        parts[0].1.threads,
    );
    for (_, part) in &parts[1..] {
        counts.merge(&part.counts)?;
        wall += part.wall_s;
        slots += part.slots_simulated;
        threads = threads.max(part.threads);
    }
    let summary = summarize(&config, &counts, wall, threads, slots, &None)?;
    if let Some(out) = &a.out {
        let whole = Partial {
            format: FORMAT.into(),
            config,
            runs: [0, expect],
            next_run: expect,
            shard: None,
            threads,
            wall_s: wall,
            slots_simulated: slots,
            counts,
            summary: Some(summary.clone()),
        };
        write_atomic(out, &serde_json::to_string_pretty(&whole)?)?;
    }
    print_summary(&summary, a.json)?;
    Ok(ExitCode::SUCCESS)
}

/// The summary (SPEC A.7 beside the SPEC A.4 predictions). `wall_s` of merged parts is
/// their sum (machine time, not elapsed time) and `threads` their maximum.
fn summarize(
    c: &RunConfig,
    counts: &TrialCounts,
    wall_s: f64,
    threads: usize,
    slots: u64,
    shard: &Option<String>,
) -> anyhow::Result<Value> {
    let nb = if c.beams == 1 { 1 } else { counts.beams.len() };
    let s = counts.sum_beams(0..nb);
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
    let (lo, hi) = radnav_core::stats::clopper_pearson(s.resolution_errors, s.measurements, 0.95)?;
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

fn print_summary(s: &Value, as_json: bool) -> anyhow::Result<()> {
    if as_json {
        println!("{}", serde_json::to_string(s)?);
        return Ok(());
    }
    let g = |k: &str| s.get(k).cloned().unwrap_or(Value::Null);
    println!(
        "{} descents, {} measurements ({} beams counted), method {}, seed {}",
        g("descents"),
        g("measurements"),
        g("beams"),
        g("method").as_str().unwrap_or(""),
        g("seed")
    );
    println!(
        "resolution errors {}  (rate {:.3e}, 95 % CI [{:.3e}, {:.3e}]); predicted by the pair formula {:.2}",
        g("resolution_errors"),
        g("failure_rate").as_f64().unwrap_or(f64::NAN),
        s["failure_rate_ci95"][0].as_f64().unwrap_or(f64::NAN),
        s["failure_rate_ci95"][1].as_f64().unwrap_or(f64::NAN),
        g("predicted_errors").as_f64().unwrap_or(f64::NAN)
    );
    if let Some(m) = s["by_pair"].as_object() {
        for (k, v) in m {
            println!(
                "  {k}: {} resolutions, {} errors, {:.2} predicted",
                v["measurements"],
                v["errors"],
                v["predicted_errors"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    println!(
        "premature f4 switches {}; wall {:.2} s on {} threads ({:.2} ns per slot per core)",
        g("premature_f4_switches"),
        g("wall_s").as_f64().unwrap_or(f64::NAN),
        g("threads"),
        g("ns_per_slot_per_core").as_f64().unwrap_or(f64::NAN)
    );
    Ok(())
}
