//! The statistical trial's partial results and checkpoints (`lander montecarlo --out` and
//! `--checkpoint`, the input of `lander merge`): format `radnav-montecarlo-partial/2`
//! (docs/TRIALS.md, "File format").
//!
//! - [`TrialConfig`]: the trial's identity and its SHA-256 `trial_id`;
//! - [`Partial`]: one file's content, written by [`Partial::to_file_text`] (checksum set)
//!   and read by [`parse_partial`] / [`read_partial`], which verify the format tag, the
//!   checksum, the identity, the slice and the counters' consistency, in that order;
//! - [`merge_parts`]: complete parts that tile a trial, combined into the whole;
//!   [`Partial::resume_from`]: a checkpoint that continues a run;
//! - [`sharded_run_status`]: the slices of a sharded run in a directory of `part-I.json`
//!   parts and `part-I.ckpt` checkpoints;
//! - [`write_atomic`]: a temporary file beside the target, then a rename.
//!
//! Every error names the file and the check that failed ([`error`]).

pub mod error;
mod merge;
mod status;
#[cfg(test)]
mod tests;

pub use error::{FileCheck, MergeError, ResumeError, ShardLabelError, SliceError, TrialFileError};
pub use merge::merge_parts;
pub use status::{shard_files, sharded_run_status, RunStatus, SliceState, SliceStatus};

use crate::lander::trial_summary::TrialLabel;
use radnav_lander::descent::DescentParams;
use radnav_lander::trial::{shard_runs, TrialCounts};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The format tag of partial results and checkpoints.
pub const FORMAT: &str = "radnav-montecarlo-partial/2";

/// The trial's configuration: everything but `scenario` is its identity, on which parts
/// and checkpoints must agree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialConfig {
    /// "preset:NAME" or "scenario:PATH" (informative: the same content under another
    /// name or path is the same trial).
    pub scenario: String,
    /// SHA-256 of the canonical form of the descent parameters actually flown (the
    /// scenario's content after parsing, with `--noise-rel` applied):
    /// [`scenario_sha256`].
    pub scenario_sha256: String,
    /// The trial's seed.
    pub seed: u64,
    /// Descents of the whole trial (all shards together).
    pub descents: u64,
    /// The resolution method (`TrialMethod::as_str`).
    pub method: String,
    /// Beams counted: 1 or all the scenario's.
    pub beams: usize,
    /// The `--noise-rel` override, if any.
    pub noise_rel: Option<f64>,
    /// The radnav version that flew the descents.
    pub radnav_version: String,
}

impl TrialConfig {
    /// The identity fields (all but the scenario's label), as a JSON object with sorted
    /// keys.
    pub fn identity(&self) -> Value {
        let mut v = json!(self);
        if let Some(o) = v.as_object_mut() {
            o.remove("scenario");
        }
        v
    }

    /// SHA-256 (hex) of the compact JSON of [`Self::identity`].
    pub fn trial_id(&self) -> String {
        sha256_hex(self.identity().to_string().as_bytes())
    }

    /// The first identity field in which `self` and `other` differ, in key order.
    pub fn first_difference(&self, other: &TrialConfig) -> Option<IdentityDifference> {
        let (va, vb) = (self.identity(), other.identity());
        let (ma, mb) = (va.as_object()?, vb.as_object()?);
        ma.iter().find_map(|(k, x)| {
            let y = mb.get(k).cloned().unwrap_or(Value::Null);
            (&y != x).then(|| IdentityDifference {
                field: k.clone(),
                this: x.clone(),
                other: y,
            })
        })
    }

    /// The summary's label of this trial.
    pub fn label(&self) -> TrialLabel<'_> {
        TrialLabel {
            scenario: &self.scenario,
            method: &self.method,
            seed: self.seed,
            beams: self.beams,
            noise_rel: self.noise_rel,
        }
    }
}

/// SHA-256 (hex) of the canonical form of the descent parameters flown (their `Debug`
/// text: every field, floats printed to round-trip): [`TrialConfig::scenario_sha256`].
pub fn scenario_sha256(params: &DescentParams) -> String {
    sha256_hex(format!("{params:?}").as_bytes())
}

/// An identity field in which two configurations differ.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentityDifference {
    /// The field's name.
    pub field: String,
    /// Its value in the configuration compared.
    pub this: Value,
    /// Its value in the other.
    pub other: Value,
}

impl IdentityDifference {
    /// "FIELD: THIS in A, OTHER in B" (A holds `this`), or "the configuration".
    pub fn named(d: Option<&Self>, a: &Path, b: &Path) -> String {
        d.map_or_else(
            || "the configuration".into(),
            |d| {
                format!(
                    "{}: {} in {}, {} in {}",
                    d.field,
                    d.this,
                    a.display(),
                    d.other,
                    b.display()
                )
            },
        )
    }

    /// "FIELD: OTHER there, THIS now" (`this` the current run's), or "the configuration".
    pub fn then_now(d: Option<&Self>) -> String {
        d.map_or_else(
            || "the configuration".into(),
            |d| format!("{}: {} there, {} now", d.field, d.other, d.this),
        )
    }
}

/// A (partial) result: the counters of descents `runs[0]..next_run`.
///
/// The identity (`config`, `trial_id`) and the slice (`runs`, `shard`) are fixed at
/// [`Partial::new`]; the progress fields are public.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Partial {
    format: String,
    /// [`TrialConfig::trial_id`] of `config`.
    trial_id: String,
    config: TrialConfig,
    /// This part's slice of descents [start, end).
    runs: [u64; 2],
    /// The next descent not yet flown (`runs[1]` when complete).
    pub next_run: u64,
    /// Shard "I/N", if any.
    shard: Option<String>,
    /// Worker threads (of merged parts: the largest count).
    pub threads: usize,
    /// Wall time spent on this part's descents so far (summed over resumptions and
    /// merged parts), s.
    pub wall_s: f64,
    /// Slots simulated (all beams), for throughput.
    pub slots_simulated: u64,
    /// The counters of descents `runs[0]..next_run`.
    pub counts: TrialCounts,
    /// The summary (`radnav_io::lander::trial_summary`), in a complete file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub summary: Option<Value>,
    /// "sha256:HEX" of the compact JSON of this object with `checksum` empty.
    #[serde(default)]
    checksum: String,
}

impl Partial {
    /// A part of `config`'s trial for descents `runs` (shard `shard`, if any) with no
    /// descent flown yet: `counts` empty, `next_run` at the start.
    pub fn new(
        config: TrialConfig,
        runs: Range<u64>,
        shard: Option<String>,
        threads: usize,
        counts: TrialCounts,
    ) -> Self {
        Partial {
            format: FORMAT.into(),
            trial_id: config.trial_id(),
            config,
            runs: [runs.start, runs.end],
            next_run: runs.start,
            shard,
            threads,
            wall_s: 0.0,
            slots_simulated: 0,
            counts,
            summary: None,
            checksum: String::new(),
        }
    }

    /// The trial's configuration.
    pub fn config(&self) -> &TrialConfig {
        &self.config
    }
    /// The trial's identity, [`TrialConfig::trial_id`].
    pub fn trial_id(&self) -> &str {
        &self.trial_id
    }
    /// This part's slice of descents [start, end).
    pub fn runs(&self) -> [u64; 2] {
        self.runs
    }
    /// The shard label "I/N", if any.
    pub fn shard(&self) -> Option<&str> {
        self.shard.as_deref()
    }
    /// The shard (I, N) of the label; (0, 1) for a whole trial.
    pub fn shard_index(&self) -> Result<(u64, u64), ShardLabelError> {
        self.shard.as_deref().map_or(Ok((0, 1)), parse_shard)
    }
    /// Every descent of the slice is flown.
    pub fn is_complete(&self) -> bool {
        self.next_run == self.runs[1]
    }

    /// The checksum this object's content calls for.
    pub fn content_checksum(&self) -> Result<String, TrialFileError> {
        let bare = Partial {
            checksum: String::new(),
            ..self.clone()
        };
        let text = serde_json::to_string(&bare).map_err(TrialFileError::Serialise)?;
        Ok(format!("sha256:{}", sha256_hex(text.as_bytes())))
    }

    /// The file's text: pretty (`--out`) or compact (checkpoints) JSON, checksum set.
    pub fn to_file_text(&self, pretty: bool) -> Result<String, TrialFileError> {
        let mut p = self.clone();
        p.checksum = p.content_checksum()?;
        if pretty {
            serde_json::to_string_pretty(&p)
        } else {
            serde_json::to_string(&p)
        }
        .map_err(TrialFileError::Serialise)
    }

    /// Write [`Self::to_file_text`] to `path` atomically ([`write_atomic`]).
    pub fn write(&self, path: &Path, pretty: bool) -> Result<(), TrialFileError> {
        write_atomic(path, &self.to_file_text(pretty)?)
    }

    /// The slice is inside the trial and matches its shard label, the counters count
    /// exactly the descents flown, `runs[0]..next_run`, and the wall time and thread
    /// count are in range.
    pub fn check_slice(&self) -> Result<(), SliceError> {
        let [a, b] = self.runs;
        let n = self.config.descents;
        if !(a <= b && b <= n) {
            return Err(SliceError::OutsideTrial {
                start: a,
                end: b,
                descents: n,
            });
        }
        if let Some(s) = &self.shard {
            let (i, k) = parse_shard(s).map_err(SliceError::Label)?;
            let want = shard_runs(n, i, k).map_err(SliceError::Shard)?;
            if want != (a..b) {
                return Err(SliceError::NotTheShard {
                    label: s.clone(),
                    descents: n,
                    want: [want.start, want.end],
                    start: a,
                    end: b,
                });
            }
        } else if (a, b) != (0, n) {
            return Err(SliceError::Unlabelled {
                start: a,
                end: b,
                descents: n,
            });
        }
        if !(a <= self.next_run && self.next_run <= b) {
            return Err(SliceError::NextRun {
                next_run: self.next_run,
                start: a,
                end: b,
            });
        }
        if self.counts.descents != self.next_run - a {
            return Err(SliceError::Counted {
                counted: self.counts.descents,
                start: a,
                next_run: self.next_run,
            });
        }
        if !(self.wall_s.is_finite() && self.wall_s >= 0.0) || self.threads == 0 {
            return Err(SliceError::WallOrThreads {
                wall_s: self.wall_s,
                threads: self.threads,
            });
        }
        Ok(())
    }
}

/// Parse a partial result or checkpoint and verify it: format version, JSON, checksum,
/// trial identity, the slice and the counters' consistency. Errors name `name` and the
/// check that failed.
pub fn parse_partial(text: &str, name: &str) -> Result<Partial, TrialFileError> {
    #[derive(Deserialize)]
    struct Tag {
        format: Option<Value>,
    }
    let tag: Tag = serde_json::from_str(text).map_err(|source| TrialFileError::NotJson {
        name: name.into(),
        source,
    })?;
    match tag.format.as_ref().and_then(Value::as_str) {
        Some(FORMAT) => {}
        found => {
            return Err(TrialFileError::Format {
                name: name.into(),
                found: found.map(str::to_string),
            })
        }
    }
    let p: Partial = serde_json::from_str(text).map_err(|source| TrialFileError::Invalid {
        name: name.into(),
        source,
    })?;
    let want = p.content_checksum()?;
    if p.checksum != want {
        return Err(TrialFileError::Checksum {
            name: name.into(),
            recorded: p.checksum,
            content: want,
        });
    }
    if p.trial_id != p.config.trial_id() {
        return Err(TrialFileError::Identity { name: name.into() });
    }
    p.check_slice().map_err(|source| TrialFileError::Slice {
        name: name.into(),
        source,
    })?;
    p.counts
        .check_consistency()
        .map_err(|source| TrialFileError::Consistency {
            name: name.into(),
            source,
        })?;
    Ok(p)
}

/// Read and verify ([`parse_partial`]) the file at `path`.
pub fn read_partial(path: &Path) -> Result<Partial, TrialFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| TrialFileError::Read {
        path: path.into(),
        source,
    })?;
    parse_partial(&text, &path.display().to_string())
}

/// Parse a shard label "I/N" (0 ≤ I < N).
pub fn parse_shard(s: &str) -> Result<(u64, u64), ShardLabelError> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| ShardLabelError::Syntax(s.into()))?;
    let i: u64 = i.trim().parse().map_err(|source| ShardLabelError::Index {
        label: s.into(),
        source,
    })?;
    let n: u64 = n.trim().parse().map_err(|source| ShardLabelError::Count {
        label: s.into(),
        source,
    })?;
    if n == 0 || i >= n {
        return Err(ShardLabelError::Range { index: i, count: n });
    }
    Ok((i, n))
}

/// Write atomically: a temporary file beside the target (`PATH.tmp`), then rename over
/// it. A target that is a directory is refused before anything is written; a failed
/// write leaves the target as it was and no temporary file.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), TrialFileError> {
    if path.is_dir() {
        return Err(TrialFileError::IsADirectory { path: path.into() });
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let res = std::fs::write(&tmp, text)
        .map_err(|source| TrialFileError::Write {
            path: tmp.clone(),
            source,
        })
        .and_then(|()| {
            std::fs::rename(&tmp, path).map_err(|source| TrialFileError::Rename {
                from: tmp.clone(),
                to: path.into(),
                source,
            })
        });
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
