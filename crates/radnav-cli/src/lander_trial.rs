//! `radnav lander montecarlo` and `radnav lander merge`: the statistical trial (SPEC A.4,
//! A.7) — wiring, files, progress; the trial itself is `radnav_lander::trial`.

use crate::params::scenario_error;
use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use radnav_io::lander::presets::{preset, DEFAULT_PRESET};
use radnav_io::lander::scenario::Scenario;
use radnav_io::lander::trial_summary::{trial_summary, TrialLabel};
use radnav_lander::noise::RangeNoise;
use radnav_lander::trial::{
    shard_runs, Trial, TrialCounts, TrialMethod, TrialRunner, TrialSetup, BATCH_DESCENTS,
};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The format tag of partial results and checkpoints (docs/TRIALS.md, "File format").
const FORMAT: &str = "radnav-montecarlo-partial/2";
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

/// The trial's configuration: everything but `scenario` is its identity, on which parts
/// and checkpoints must agree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunConfig {
    /// "preset:NAME" or "scenario:PATH" (informative: the same content under another
    /// name or path is the same trial).
    scenario: String,
    /// SHA-256 of the canonical form of the descent parameters actually flown (the
    /// scenario's content after parsing, with `--noise-rel` applied).
    scenario_sha256: String,
    seed: u64,
    descents: u64,
    method: String,
    beams: usize,
    noise_rel: Option<f64>,
    radnav_version: String,
}

impl RunConfig {
    /// The identity fields (all but the scenario's label), as a JSON object with sorted
    /// keys.
    fn identity(&self) -> Value {
        let mut v = json!(self);
        if let Some(o) = v.as_object_mut() {
            o.remove("scenario");
        }
        v
    }
    /// SHA-256 of the compact JSON of [`Self::identity`].
    fn trial_id(&self) -> String {
        sha256_hex(self.identity().to_string().as_bytes())
    }
}

/// A (partial) result: the counters of descents `runs[0]..next_run`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Partial {
    format: String,
    /// [`RunConfig::trial_id`] of `config`.
    trial_id: String,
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
    /// "sha256:HEX" of the compact JSON of this object with `checksum` empty.
    #[serde(default)]
    checksum: String,
}

impl Partial {
    /// The checksum this object's content calls for.
    fn content_checksum(&self) -> anyhow::Result<String> {
        let bare = Partial {
            checksum: String::new(),
            ..self.clone()
        };
        let text = serde_json::to_string(&bare).context("serialising a partial result")?;
        Ok(format!("sha256:{}", sha256_hex(text.as_bytes())))
    }
    /// The file's text: pretty (`--out`) or compact (checkpoints) JSON, checksum set.
    fn to_file_text(&self, pretty: bool) -> anyhow::Result<String> {
        let mut p = self.clone();
        p.checksum = p.content_checksum()?;
        Ok(if pretty {
            serde_json::to_string_pretty(&p)?
        } else {
            serde_json::to_string(&p)?
        })
    }
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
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
/// input of `merge`) and verify it: format version, checksum, trial identity, the slice
/// and the counters' consistency. Errors name `name` and the check that failed.
pub fn parse_partial(text: &str, name: &str) -> anyhow::Result<Partial> {
    #[derive(Deserialize)]
    struct Tag {
        format: Option<Value>,
    }
    let tag: Tag = serde_json::from_str(text).with_context(|| {
        format!("{name}: not a radnav montecarlo result (not JSON, or truncated)")
    })?;
    match tag.format.as_ref().and_then(Value::as_str) {
        Some(FORMAT) => {}
        Some(f) => bail!("{name}: format check failed: format {f:?}, expected {FORMAT:?}"),
        None => bail!("{name}: format check failed: no \"format\" string, expected {FORMAT:?}"),
    }
    let p: Partial =
        serde_json::from_str(text).with_context(|| format!("{name}: not a valid {FORMAT} file"))?;
    let want = p.content_checksum()?;
    if p.checksum != want {
        bail!(
            "{name}: checksum check failed ({}): the file was altered or damaged",
            if p.checksum.is_empty() {
                "no checksum".to_string()
            } else {
                format!("recorded {}, content {want}", p.checksum)
            }
        );
    }
    if p.trial_id != p.config.trial_id() {
        bail!("{name}: trial identity check failed: trial_id does not match the configuration");
    }
    p.check_slice()
        .with_context(|| format!("{name}: slice check failed"))?;
    p.counts
        .check_consistency()
        .with_context(|| format!("{name}: counter consistency check failed"))?;
    Ok(p)
}

impl Partial {
    /// The slice is inside the trial and matches its shard label, and the counters count
    /// exactly the descents flown, `runs[0]..next_run`.
    fn check_slice(&self) -> anyhow::Result<()> {
        let [a, b] = self.runs;
        let n = self.config.descents;
        if !(a <= b && b <= n) {
            bail!("descents {a}..{b} are not a slice of the trial's 0..{n}");
        }
        if let Some(s) = &self.shard {
            let (i, k) = parse_shard(s)?;
            let want = shard_runs(n, i, k).map_err(scenario_error)?;
            if want != (a..b) {
                bail!(
                    "shard {s} of {n} descents is descents {}..{}, the file says {a}..{b}",
                    want.start,
                    want.end
                );
            }
        } else if (a, b) != (0, n) {
            bail!("descents {a}..{b} without a shard label (a whole trial is 0..{n})");
        }
        if !(a <= self.next_run && self.next_run <= b) {
            bail!("next_run {} is outside the slice {a}..{b}", self.next_run);
        }
        if self.counts.descents != self.next_run - a {
            bail!(
                "the counters count {} descents, descents {a}..{} are {}",
                self.counts.descents,
                self.next_run,
                self.next_run - a
            );
        }
        if !(self.wall_s.is_finite() && self.wall_s >= 0.0) || self.threads == 0 {
            bail!(
                "wall_s {} / threads {} out of range",
                self.wall_s,
                self.threads
            );
        }
        Ok(())
    }
}

/// Write atomically: a temporary file beside the target, then rename over it. A target
/// that is a directory is refused before anything is written.
fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    if path.is_dir() {
        bail!("{}: is a directory; give a file name", path.display());
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let res = std::fs::write(&tmp, text)
        .with_context(|| format!("writing {}", tmp.display()))
        .and_then(|()| {
            std::fs::rename(&tmp, path)
                .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
        });
    if res.is_err() {
        // A failed write leaves the target as it was and no partial temporary file.
        let _ = std::fs::remove_file(&tmp);
    }
    res
}

/// The first identity field in which `a` and `b` differ: (field, a's value, b's value).
fn differing_field(a: &RunConfig, b: &RunConfig) -> Option<(String, Value, Value)> {
    let (va, vb) = (a.identity(), b.identity());
    let (ma, mb) = (va.as_object()?, vb.as_object()?);
    ma.iter().find_map(|(k, x)| {
        let y = mb.get(k).cloned().unwrap_or(Value::Null);
        (&y != x).then(|| (k.clone(), x.clone(), y))
    })
}

/// `a` is the current run's configuration, `b` a checkpoint's.
fn first_difference(a: &RunConfig, b: &RunConfig) -> String {
    differing_field(a, b).map_or_else(
        || "the configuration".into(),
        |(k, x, y)| format!("{k}: {y} there, {x} now"),
    )
}

/// The first difference of two files' configurations, naming the files.
fn first_difference_named(a: &RunConfig, an: &Path, b: &RunConfig, bn: &Path) -> String {
    differing_field(a, b).map_or_else(
        || "the configuration".into(),
        |(k, x, y)| format!("{k}: {x} in {}, {y} in {}", an.display(), bn.display()),
    )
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
    let n_desc = match &a.shard {
        Some(s) => {
            let (i, n) = parse_shard(s)?;
            let r = shard_runs(a.descents, i, n).map_err(scenario_error)?;
            r.end - r.start
        }
        None => a.descents,
    };
    if let Some(code) = crate::work::gate_trial(
        &a.work,
        a.json,
        &scenario,
        &params,
        &text,
        &label,
        n_desc,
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
    let config = RunConfig {
        scenario: label,
        scenario_sha256: sha256_hex(format!("{:?}", trial.descent().params()).as_bytes()),
        seed: a.seed,
        descents: a.descents,
        method: method.as_str().into(),
        beams: a.beams,
        noise_rel: a.noise_rel,
        radnav_version: RADNAV_VERSION.into(),
    };
    let runs = match &a.shard {
        Some(s) => {
            let (i, n) = parse_shard(s)?;
            shard_runs(a.descents, i, n).map_err(scenario_error)?
        }
        None => 0..a.descents,
    };
    let runner = TrialRunner::new(&trial, a.seed, threads).map_err(scenario_error)?;
    let mut part = Partial {
        format: FORMAT.into(),
        trial_id: config.trial_id(),
        config: config.clone(),
        runs: [runs.start, runs.end],
        next_run: runs.start,
        shard: a.shard.clone(),
        threads: runner.threads(),
        wall_s: 0.0,
        slots_simulated: 0,
        counts: trial.empty_counts(),
        summary: None,
        checksum: String::new(),
    };
    let slots_per_descent = trial.descent().slot_count();
    if let Some(cp) = &a.checkpoint {
        if cp.exists() {
            let old = read_partial(cp)?;
            if old.trial_id != part.trial_id {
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
            let shape = |c: &TrialCounts| {
                c.beams
                    .iter()
                    .map(|b| (b.pairs.len(), b.bands.len()))
                    .collect::<Vec<_>>()
            };
            if shape(&old.counts) != shape(&part.counts) {
                bail!(
                    "checkpoint {}: counter consistency check failed: it counts other beams or frequencies than this trial",
                    cp.display()
                );
            }
            let flown = old.next_run - old.runs[0];
            if flown.checked_mul(slots_per_descent) != Some(old.slots_simulated) {
                bail!(
                    "checkpoint {}: slice check failed: {} slots simulated for {flown} descents of {slots_per_descent} slots",
                    cp.display(),
                    old.slots_simulated
                );
            }
            note!(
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
            let snapshot = Partial {
                next_run: next,
                wall_s: wall_before + t0.elapsed().as_secs_f64(),
                slots_simulated: part.slots_simulated + (next - start_run) * slots_per_descent,
                counts: acc.clone(),
                ..part.clone()
            };
            let res = snapshot
                .to_file_text(false)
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
        write_atomic(out, &part.to_file_text(true)?)?;
    }
    if let Some(cp) = &a.checkpoint {
        write_atomic(cp, &part.to_file_text(false)?)?;
    }
    print_summary(&summary, a.json)?;
    Ok(ExitCode::SUCCESS)
}

/// `radnav lander merge`.
pub fn run_merge(a: &MergeArgs) -> anyhow::Result<ExitCode> {
    if let Some(dir) = &a.status {
        return run_status(dir, a.checkpoints.as_deref().unwrap_or(dir), a.json);
    }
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
        if part.trial_id != parts[0].1.trial_id {
            bail!(
                "{}: trial identity check failed: it belongs to another trial than {} ({})",
                p.display(),
                parts[0].0.display(),
                first_difference_named(&part.config, p, &config, &parts[0].0)
            );
        }
    }
    for (i, (p, part)) in parts.iter().enumerate() {
        for (q, other) in &parts[..i] {
            if part.shard.is_some() && part.shard == other.shard {
                bail!(
                    "{} and {} are both shard {}",
                    q.display(),
                    p.display(),
                    part.shard.as_deref().unwrap_or("")
                );
            }
        }
    }
    parts.sort_by_key(|(_, p)| (p.runs[0], p.runs[1]));
    // Tile 0..descents: `expect` is the end of the slices so far, `last` the part that
    // reaches it (empty slices cover nothing and neither overlap nor leave gaps).
    let mut expect = 0u64;
    let mut last: Option<&(PathBuf, Partial)> = None;
    for entry in &parts {
        let (p, part) = entry;
        let [s, e] = part.runs;
        if s == e {
            continue;
        }
        if s > expect {
            bail!(
                "descents {expect}..{s} are missing: no part covers them ({})",
                match last {
                    Some((q, _)) => format!("between {} and {}", q.display(), p.display()),
                    None => format!("before {}", p.display()),
                }
            );
        }
        if s < expect {
            let (q, other) = last.expect("an earlier non-empty part reaches `expect`");
            bail!(
                "{} (descents {}..{}) and {} (descents {s}..{e}) both cover descents {s}..{}",
                q.display(),
                other.runs[0],
                other.runs[1],
                p.display(),
                e.min(expect)
            );
        }
        expect = e;
        last = Some(entry);
    }
    if expect != config.descents {
        bail!(
            "descents {expect}..{} are missing: no part covers them (the parts cover 0..{expect} of the trial's {})",
            config.descents,
            config.descents
        );
    }
    let mut counts = parts[0].1.counts.clone();
    let (mut wall, mut slots, mut threads) = (
        parts[0].1.wall_s,
        parts[0].1.slots_simulated,
        parts[0].1.threads,
    );
    for (p, part) in &parts[1..] {
        counts
            .merge(&part.counts)
            .with_context(|| format!("adding {}", p.display()))?;
        wall += part.wall_s;
        slots = slots
            .checked_add(part.slots_simulated)
            .with_context(|| format!("adding {}: slots_simulated overflows", p.display()))?;
        threads = threads.max(part.threads);
    }
    if counts.descents != config.descents {
        bail!(
            "the parts count {} descents, the trial has {}",
            counts.descents,
            config.descents
        );
    }
    let summary = summarize(&config, &counts, wall, threads, slots, &None)?;
    if let Some(out) = &a.out {
        let whole = Partial {
            format: FORMAT.into(),
            trial_id: config.trial_id(),
            config,
            runs: [0, expect],
            next_run: expect,
            shard: None,
            threads,
            wall_s: wall,
            slots_simulated: slots,
            counts,
            summary: Some(summary.clone()),
            checksum: String::new(),
        };
        write_atomic(out, &whole.to_file_text(true)?)?;
    }
    print_summary(&summary, a.json)?;
    Ok(ExitCode::SUCCESS)
}

/// One slice's state for `merge --status`.
#[derive(Debug, Serialize)]
struct SliceStatus {
    shard: u64,
    /// "done", "running", "missing" or "invalid".
    state: &'static str,
    runs: Option<[u64; 2]>,
    next_run: Option<u64>,
    /// Descents of the slice not yet flown (None when unknown: no valid file names the
    /// trial's size).
    to_fly: Option<u64>,
    file: Option<String>,
    error: Option<String>,
}

/// The `part-I.EXT` files of `dir`, by I.
fn shard_files(dir: &Path, ext: &str) -> anyhow::Result<Vec<(u64, PathBuf)>> {
    let mut v = Vec::new();
    let rd =
        std::fs::read_dir(dir).with_context(|| format!("--status: reading {}", dir.display()))?;
    for e in rd {
        let e = e.with_context(|| format!("--status: reading {}", dir.display()))?;
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(i) = name
            .strip_prefix("part-")
            .and_then(|r| r.strip_suffix(ext))
            .and_then(|i| i.parse::<u64>().ok())
        else {
            continue;
        };
        v.push((i, e.path()));
    }
    v.sort();
    Ok(v)
}

/// `radnav lander merge --status DIR`: which slices are done, running or missing.
fn run_status(dir: &Path, ckpt_dir: &Path, as_json: bool) -> anyhow::Result<ExitCode> {
    let parts = shard_files(dir, ".json")?;
    let ckpts = shard_files(ckpt_dir, ".ckpt")?;
    let read = |i: u64, p: &Path| -> Result<Partial, String> {
        let part = read_partial(p).map_err(|e| format!("{e:#}"))?;
        match &part.shard {
            Some(s) if parse_shard(s).map(|(j, _)| j).ok() == Some(i) => Ok(part),
            s => Err(format!(
                "{}: shard check failed: the file is shard {}, its name says {i}",
                p.display(),
                s.as_deref().unwrap_or("(none)")
            )),
        }
    };
    let read_parts: Vec<(u64, PathBuf, Result<Partial, String>)> = parts
        .iter()
        .map(|(i, p)| (*i, p.clone(), read(*i, p)))
        .collect();
    let read_ckpts: Vec<(u64, PathBuf, Result<Partial, String>)> = ckpts
        .iter()
        .map(|(i, p)| (*i, p.clone(), read(*i, p)))
        .collect();
    // The trial: that of the first valid part (else checkpoint), in shard order.
    let reference = read_parts
        .iter()
        .chain(&read_ckpts)
        .find_map(|(_, _, r)| r.as_ref().ok())
        .cloned();
    let (n_shards, descents, trial_id) = match &reference {
        Some(r) => {
            let (_, n) = parse_shard(r.shard.as_deref().unwrap_or("0/1"))?;
            (n, Some(r.config.descents), Some(r.trial_id.clone()))
        }
        None => (
            parts
                .iter()
                .chain(&ckpts)
                .map(|(i, _)| i + 1)
                .max()
                .unwrap_or(0),
            None,
            None,
        ),
    };
    let belongs = |r: &Result<Partial, String>, p: &Path| -> Result<Partial, String> {
        let part = r.clone()?;
        match &reference {
            Some(rf) if part.trial_id != rf.trial_id || part.shard.as_deref().map(parse_shard).and_then(Result::ok).map(|(_, n)| n) != Some(n_shards) => Err(format!(
                "{}: trial identity check failed: another trial or shard count than the directory's first valid file ({})",
                p.display(),
                first_difference_named(&part.config, p, &rf.config, Path::new("that file"))
            )),
            _ => Ok(part),
        }
    };
    let mut slices = Vec::new();
    for i in 0..n_shards {
        let runs = descents.and_then(|d| shard_runs(d, i, n_shards).ok());
        let full = runs.as_ref().map(|r| r.end - r.start);
        let mut st = SliceStatus {
            shard: i,
            state: "missing",
            runs: runs.as_ref().map(|r| [r.start, r.end]),
            next_run: runs.as_ref().map(|r| r.start),
            to_fly: full,
            file: None,
            error: None,
        };
        let part = read_parts.iter().find(|(j, _, _)| *j == i);
        let ckpt = read_ckpts.iter().find(|(j, _, _)| *j == i);
        let mut errors = Vec::new();
        if let Some((_, p, r)) = part {
            match belongs(r, p) {
                Ok(x) if x.next_run == x.runs[1] => {
                    st.state = "done";
                    st.next_run = Some(x.next_run);
                    st.to_fly = Some(0);
                    st.file = Some(p.display().to_string());
                }
                Ok(x) => errors.push(format!(
                    "{}: incomplete (descents {}..{} of {}..{})",
                    p.display(),
                    x.runs[0],
                    x.next_run,
                    x.runs[0],
                    x.runs[1]
                )),
                Err(e) => errors.push(e),
            }
        }
        if st.state != "done" {
            if let Some((_, p, r)) = ckpt {
                match belongs(r, p) {
                    Ok(x) => {
                        st.state = "running";
                        st.next_run = Some(x.next_run);
                        st.to_fly = Some(x.runs[1] - x.next_run);
                        st.file = Some(p.display().to_string());
                    }
                    Err(e) => errors.push(e),
                }
            }
        }
        if st.state == "missing" && !errors.is_empty() {
            st.state = "invalid";
        }
        if !errors.is_empty() {
            st.error = Some(errors.join("; "));
        }
        slices.push(st);
    }
    let count = |s: &str| slices.iter().filter(|x| x.state == s).count();
    let to_fly: Option<u64> = slices.iter().map(|x| x.to_fly).sum();
    if as_json {
        outln!(
            "{}",
            json!({
                "directory": dir.display().to_string(),
                "checkpoints": ckpt_dir.display().to_string(),
                "trial_id": trial_id,
                "descents": descents,
                "shards": n_shards,
                "done": count("done"),
                "running": count("running"),
                "missing": count("missing"),
                "invalid": count("invalid"),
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
        count("done"),
        count("running"),
        count("missing"),
        count("invalid"),
        opt(to_fly)
    )?;
    for x in &slices {
        let range = x
            .runs
            .map_or_else(|| "?".to_string(), |[a, b]| format!("{a}..{b}"));
        let detail = match x.state {
            "running" => format!("  at {} ({} to fly)", opt(x.next_run), opt(x.to_fly)),
            "done" => String::new(),
            _ => format!("  ({} to fly)", opt(x.to_fly)),
        };
        outln!("  {:>4}  {:<8} {range}{detail}", x.shard, x.state)?;
        if let Some(e) = &x.error {
            outln!("        {e}")?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The summary (`radnav_io::lander::trial_summary`) of a configuration's counters.
fn summarize(
    c: &RunConfig,
    counts: &TrialCounts,
    wall_s: f64,
    threads: usize,
    slots: u64,
    shard: &Option<String>,
) -> anyhow::Result<Value> {
    let label = TrialLabel {
        scenario: &c.scenario,
        method: &c.method,
        seed: c.seed,
        beams: c.beams,
        noise_rel: c.noise_rel,
    };
    Ok(trial_summary(
        &label,
        counts,
        wall_s,
        threads,
        slots,
        shard.as_deref(),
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
