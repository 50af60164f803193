//! The progress of a sharded run from its files (`lander merge --status`): a directory of
//! parts `part-I.json` and one of checkpoints `part-I.ckpt`, shard I of the run in each.

use super::{read_partial, IdentityDifference, Partial, TrialFileError};
use radnav_lander::trial::shard_runs;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The state of one slice of a sharded run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SliceState {
    /// A valid complete part.
    Done,
    /// A valid checkpoint (and no valid complete part).
    Running,
    /// No file.
    Missing,
    /// Only files that fail a check, or an incomplete part.
    Invalid,
}

impl SliceState {
    /// "done", "running", "missing" or "invalid".
    pub fn as_str(self) -> &'static str {
        match self {
            SliceState::Done => "done",
            SliceState::Running => "running",
            SliceState::Missing => "missing",
            SliceState::Invalid => "invalid",
        }
    }
}

/// One slice's state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SliceStatus {
    /// The shard's index I.
    pub shard: u64,
    /// Its state.
    pub state: SliceState,
    /// Its slice of descents (None when unknown: no valid file names the trial's size).
    pub runs: Option<[u64; 2]>,
    /// The next descent to fly.
    pub next_run: Option<u64>,
    /// Descents of the slice not yet flown (None when unknown).
    pub to_fly: Option<u64>,
    /// The file that gives the state (done: the part, running: the checkpoint).
    pub file: Option<String>,
    /// Why the slice's files are refused ("; " between files).
    pub error: Option<String>,
}

/// The slices of a sharded run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunStatus {
    /// The trial's identity (that of the first valid part, else checkpoint, in shard
    /// order), if any file is valid.
    pub trial_id: Option<String>,
    /// The trial's descents, if known.
    pub descents: Option<u64>,
    /// The number of shards (that of the reference file; else the largest index + 1).
    pub shards: u64,
    /// Every shard's slice, by index.
    pub slices: Vec<SliceStatus>,
}

impl RunStatus {
    /// The number of slices in `state`.
    pub fn count(&self, state: SliceState) -> usize {
        self.slices.iter().filter(|x| x.state == state).count()
    }
    /// The descents still to fly (None when unknown).
    pub fn to_fly(&self) -> Option<u64> {
        self.slices.iter().map(|x| x.to_fly).sum()
    }
}

/// The `part-I.EXT` files of `dir` (`ext` with its dot), by I.
pub fn shard_files(dir: &Path, ext: &str) -> Result<Vec<(u64, PathBuf)>, TrialFileError> {
    let err = |source| TrialFileError::ReadDir {
        dir: dir.into(),
        source,
    };
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).map_err(err)? {
        let e = e.map_err(err)?;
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

/// Which slices of the sharded run in `dir` (parts `part-I.json`, checkpoints
/// `part-I.ckpt` in `ckpt_dir`) are done, running, missing or invalid. Every file is
/// verified and must be shard I of the trial and shard count of the first valid file.
pub fn sharded_run_status(dir: &Path, ckpt_dir: &Path) -> Result<RunStatus, TrialFileError> {
    let parts = shard_files(dir, ".json")?;
    let ckpts = shard_files(ckpt_dir, ".ckpt")?;
    let read = |i: u64, p: &Path| -> Result<Partial, String> {
        let part = read_partial(p).map_err(|e| radnav_core::error_chain::text(&e))?;
        match part.shard_index() {
            Ok((j, _)) if part.shard.is_some() && j == i => Ok(part),
            _ => Err(TrialFileError::ShardName {
                path: p.into(),
                label: part.shard.clone(),
                index: i,
            }
            .to_string()),
        }
    };
    let read_all = |files: &[(u64, PathBuf)]| -> Vec<(u64, PathBuf, Result<Partial, String>)> {
        files
            .iter()
            .map(|(i, p)| (*i, p.clone(), read(*i, p)))
            .collect()
    };
    let (read_parts, read_ckpts) = (read_all(&parts), read_all(&ckpts));
    let reference = read_parts
        .iter()
        .chain(&read_ckpts)
        .find_map(|(_, _, r)| r.as_ref().ok());
    let (shards, descents, trial_id) = match reference {
        Some(r) => {
            let (_, n) = r.shard_index().expect("a verified part's shard label");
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
        match reference {
            Some(rf)
                if part.trial_id != rf.trial_id
                    || part.shard_index().ok().map(|(_, n)| n) != Some(shards) =>
            {
                Err(format!(
                    "{}: trial identity check failed: another trial or shard count than the directory's first valid file ({})",
                    p.display(),
                    IdentityDifference::named(
                        part.config.first_difference(&rf.config).as_ref(),
                        p,
                        Path::new("that file")
                    )
                ))
            }
            _ => Ok(part),
        }
    };
    let mut slices = Vec::new();
    for i in 0..shards {
        let runs = descents.and_then(|d| shard_runs(d, i, shards).ok());
        let mut st = SliceStatus {
            shard: i,
            state: SliceState::Missing,
            runs: runs.as_ref().map(|r| [r.start, r.end]),
            next_run: runs.as_ref().map(|r| r.start),
            to_fly: runs.as_ref().map(|r| r.end - r.start),
            file: None,
            error: None,
        };
        let mut errors = Vec::new();
        if let Some((_, p, r)) = read_parts.iter().find(|(j, _, _)| *j == i) {
            match belongs(r, p) {
                Ok(x) if x.is_complete() => {
                    st.state = SliceState::Done;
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
        if st.state != SliceState::Done {
            if let Some((_, p, r)) = read_ckpts.iter().find(|(j, _, _)| *j == i) {
                match belongs(r, p) {
                    Ok(x) => {
                        st.state = SliceState::Running;
                        st.next_run = Some(x.next_run);
                        st.to_fly = Some(x.runs[1] - x.next_run);
                        st.file = Some(p.display().to_string());
                    }
                    Err(e) => errors.push(e),
                }
            }
        }
        if !errors.is_empty() {
            if st.state == SliceState::Missing {
                st.state = SliceState::Invalid;
            }
            st.error = Some(errors.join("; "));
        }
        slices.push(st);
    }
    Ok(RunStatus {
        trial_id,
        descents,
        shards,
        slices,
    })
}
