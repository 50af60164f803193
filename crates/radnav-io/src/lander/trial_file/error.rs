//! The errors of the trial's files: one file that fails a check ([`TrialFileError`]), its
//! slice ([`SliceError`]) or shard label ([`ShardLabelError`]); parts that do not merge
//! ([`MergeError`]); a checkpoint that does not continue a run ([`ResumeError`]).
//!
//! Each names the file and the check that failed; the detail of a check is the error's
//! source (so `{:#}` of an `anyhow` chain prints "FILE: slice check failed: DETAIL").

use super::{IdentityDifference, FORMAT};
use radnav_lander::trial::TrialError;
use std::num::ParseIntError;
use std::path::PathBuf;
use thiserror::Error;

/// The check of docs/TRIALS.md ("File format") a file failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileCheck {
    /// The format tag names another version, or there is none.
    Format,
    /// Not JSON, truncated, or JSON that does not hold a partial result.
    Json,
    /// The recorded checksum is not that of the content.
    Checksum,
    /// `trial_id` is not that of the configuration.
    Identity,
    /// The slice, `next_run`, the descents counted or the wall time.
    Slice,
    /// The counters do not partition the measurements consistently.
    Consistency,
    /// The shard label against the file's name (`merge --status`).
    Shard,
}

/// A partial result or checkpoint that cannot be read, verified or written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TrialFileError {
    /// The file cannot be read.
    #[error("reading {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not JSON, or truncated.
    #[error("{name}: not a radnav montecarlo result (not JSON, or truncated)")]
    NotJson {
        /// The file.
        name: String,
        /// The JSON error.
        source: serde_json::Error,
    },
    /// The format tag is another version's, or missing (`found` is `None`).
    #[error(
        "{name}: format check failed: {}, expected {FORMAT:?}",
        found.as_ref().map_or_else(|| "no \"format\" string".to_string(), |f| format!("format {f:?}"))
    )]
    Format {
        /// The file.
        name: String,
        /// The format tag the file gives, if a string.
        found: Option<String>,
    },
    /// JSON of the right format tag that does not hold a partial result (a missing,
    /// mistyped or unknown field).
    #[error("{name}: not a valid {FORMAT} file")]
    Invalid {
        /// The file.
        name: String,
        /// The JSON error (names the field).
        source: serde_json::Error,
    },
    /// The recorded checksum is not that of the content (`recorded` empty: none).
    #[error(
        "{name}: checksum check failed ({}): the file was altered or damaged",
        if recorded.is_empty() { "no checksum".to_string() } else { format!("recorded {recorded}, content {content}") }
    )]
    Checksum {
        /// The file.
        name: String,
        /// The checksum the file records.
        recorded: String,
        /// The checksum its content calls for.
        content: String,
    },
    /// `trial_id` does not match the configuration.
    #[error("{name}: trial identity check failed: trial_id does not match the configuration")]
    Identity {
        /// The file.
        name: String,
    },
    /// The slice check failed.
    #[error("{name}: slice check failed")]
    Slice {
        /// The file.
        name: String,
        /// What is wrong with the slice.
        source: SliceError,
    },
    /// The counter consistency check failed.
    #[error("{name}: counter consistency check failed")]
    Consistency {
        /// The file.
        name: String,
        /// The inconsistency radnav-lander finds.
        source: TrialError,
    },
    /// A `part-I` file whose shard label is not shard I.
    #[error("{}: shard check failed: the file is shard {}, its name says {index}", path.display(), label.as_deref().unwrap_or("(none)"))]
    ShardName {
        /// The file.
        path: PathBuf,
        /// Its shard label, if any.
        label: Option<String>,
        /// The index its name gives.
        index: u64,
    },
    /// A partial result cannot be serialised.
    #[error("serialising a partial result")]
    Serialise(#[source] serde_json::Error),
    /// The target of a write is a directory (refused before anything is written).
    #[error("{}: is a directory; give a file name", path.display())]
    IsADirectory {
        /// The target.
        path: PathBuf,
    },
    /// Writing the temporary file failed.
    #[error("writing {}", path.display())]
    Write {
        /// The temporary file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Renaming the temporary file over the target failed.
    #[error("renaming {} to {}", from.display(), to.display())]
    Rename {
        /// The temporary file.
        from: PathBuf,
        /// The target.
        to: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A directory of shard files cannot be listed.
    #[error("reading {}", dir.display())]
    ReadDir {
        /// The directory.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

impl TrialFileError {
    /// The check that failed; `None` for reading, writing and serialising.
    pub fn check(&self) -> Option<FileCheck> {
        match self {
            Self::NotJson { .. } | Self::Invalid { .. } => Some(FileCheck::Json),
            Self::Format { .. } => Some(FileCheck::Format),
            Self::Checksum { .. } => Some(FileCheck::Checksum),
            Self::Identity { .. } => Some(FileCheck::Identity),
            Self::Slice { .. } => Some(FileCheck::Slice),
            Self::Consistency { .. } => Some(FileCheck::Consistency),
            Self::ShardName { .. } => Some(FileCheck::Shard),
            Self::Read { .. }
            | Self::Serialise(_)
            | Self::IsADirectory { .. }
            | Self::Write { .. }
            | Self::Rename { .. }
            | Self::ReadDir { .. } => None,
        }
    }
}

/// A shard label that is not "I/N" with 0 ≤ I < N.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ShardLabelError {
    /// No "/".
    #[error("expected I/N (e.g. 0/3), got {0:?}")]
    Syntax(String),
    /// I is not a non-negative integer.
    #[error("I in {label:?} is not a non-negative integer")]
    Index {
        /// The label.
        label: String,
        /// The parse error.
        source: ParseIntError,
    },
    /// N is not a positive integer.
    #[error("N in {label:?} is not a positive integer")]
    Count {
        /// The label.
        label: String,
        /// The parse error.
        source: ParseIntError,
    },
    /// N = 0 or I ≥ N.
    #[error("need 0 ≤ I < N, got {index}/{count}")]
    Range {
        /// I.
        index: u64,
        /// N.
        count: u64,
    },
}

/// A slice that does not hang together (the detail of [`TrialFileError::Slice`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SliceError {
    /// `runs` is not inside 0..descents.
    #[error("descents {start}..{end} are not a slice of the trial's 0..{descents}")]
    OutsideTrial {
        /// `runs[0]`.
        start: u64,
        /// `runs[1]`.
        end: u64,
        /// The trial's descents.
        descents: u64,
    },
    /// The shard label is unusable.
    #[error("shard label")]
    Label(#[source] ShardLabelError),
    /// The shard's slice cannot be computed.
    #[error(transparent)]
    Shard(TrialError),
    /// `runs` is not the slice the shard label names.
    #[error("shard {label} of {descents} descents is descents {}..{}, the file says {start}..{end}", want[0], want[1])]
    NotTheShard {
        /// The shard label.
        label: String,
        /// The trial's descents.
        descents: u64,
        /// The shard's slice.
        want: [u64; 2],
        /// `runs[0]`.
        start: u64,
        /// `runs[1]`.
        end: u64,
    },
    /// A slice other than the whole trial without a shard label.
    #[error("descents {start}..{end} without a shard label (a whole trial is 0..{descents})")]
    Unlabelled {
        /// `runs[0]`.
        start: u64,
        /// `runs[1]`.
        end: u64,
        /// The trial's descents.
        descents: u64,
    },
    /// `next_run` is outside `runs`.
    #[error("next_run {next_run} is outside the slice {start}..{end}")]
    NextRun {
        /// `next_run`.
        next_run: u64,
        /// `runs[0]`.
        start: u64,
        /// `runs[1]`.
        end: u64,
    },
    /// The counters count another number of descents than `runs[0]..next_run`.
    #[error("the counters count {counted} descents, descents {start}..{next_run} are {}", next_run - start)]
    Counted {
        /// `counts.descents`.
        counted: u64,
        /// `runs[0]`.
        start: u64,
        /// `next_run`.
        next_run: u64,
    },
    /// A negative or non-finite wall time, or no thread.
    #[error("wall_s {wall_s} / threads {threads} out of range")]
    WallOrThreads {
        /// `wall_s`.
        wall_s: f64,
        /// `threads`.
        threads: usize,
    },
}

/// Parts that do not merge into their trial.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum MergeError {
    /// No part was given.
    #[error("no parts to merge")]
    NoParts,
    /// A part whose slice is not flown to its end.
    #[error("{}: incomplete (descents {start}..{next_run} of {start}..{end} done); finish it with the same arguments and --checkpoint", path.display())]
    Incomplete {
        /// The part.
        path: PathBuf,
        /// `runs[0]`.
        start: u64,
        /// `next_run`.
        next_run: u64,
        /// `runs[1]`.
        end: u64,
    },
    /// A part of another trial than the first part.
    #[error(
        "{}: trial identity check failed: it belongs to another trial than {} ({})",
        path.display(), first.display(), IdentityDifference::named(difference.as_deref(), path, first)
    )]
    OtherTrial {
        /// The part.
        path: PathBuf,
        /// The first part.
        first: PathBuf,
        /// The first identity field that differs (the part's value, the first part's).
        difference: Option<Box<IdentityDifference>>,
    },
    /// Two parts with the same shard label.
    #[error("{} and {} are both shard {label}", first.display(), second.display())]
    SameShard {
        /// The earlier part.
        first: PathBuf,
        /// The later part.
        second: PathBuf,
        /// Their shard label.
        label: String,
    },
    /// Descents that no part covers, before `next` (after `previous`, if any).
    #[error(
        "descents {start}..{end} are missing: no part covers them ({})",
        match previous { Some(q) => format!("between {} and {}", q.display(), next.display()), None => format!("before {}", next.display()) }
    )]
    Gap {
        /// The first descent missing.
        start: u64,
        /// The end of the gap.
        end: u64,
        /// The part that reaches `start`, if any.
        previous: Option<PathBuf>,
        /// The part that starts at `end`.
        next: PathBuf,
    },
    /// Descents past the last part that no part covers.
    #[error("descents {covered}..{descents} are missing: no part covers them (the parts cover 0..{covered} of the trial's {descents})")]
    MissingEnd {
        /// The descents the parts cover, 0..covered.
        covered: u64,
        /// The trial's descents.
        descents: u64,
    },
    /// Two parts whose slices overlap.
    #[error(
        "{} (descents {}..{}) and {} (descents {}..{}) both cover descents {}..{}",
        first.display(), first_runs[0], first_runs[1], second.display(), second_runs[0], second_runs[1],
        second_runs[0], overlap_end
    )]
    Overlap {
        /// The earlier part.
        first: PathBuf,
        /// Its slice.
        first_runs: [u64; 2],
        /// The later part.
        second: PathBuf,
        /// Its slice.
        second_runs: [u64; 2],
        /// The end of the descents both cover (from `second_runs[0]`).
        overlap_end: u64,
    },
    /// The counters of a part cannot be added (an overflow, another shape).
    #[error("adding {}", path.display())]
    Counters {
        /// The part.
        path: PathBuf,
        /// radnav-lander's error.
        source: TrialError,
    },
    /// The slots simulated overflow.
    #[error("adding {}: slots_simulated overflows", path.display())]
    SlotsOverflow {
        /// The part.
        path: PathBuf,
    },
    /// The merged counters count another number of descents than the trial's.
    #[error("the parts count {counted} descents, the trial has {descents}")]
    Count {
        /// The descents counted.
        counted: u64,
        /// The trial's descents.
        descents: u64,
    },
}

/// A checkpoint that does not continue the current run.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ResumeError {
    /// Another trial.
    #[error(
        "checkpoint {} was made with other arguments ({}); remove it or give another --checkpoint",
        path.display(), IdentityDifference::then_now(difference.as_deref())
    )]
    OtherTrial {
        /// The checkpoint.
        path: PathBuf,
        /// The first identity field that differs (the run's value, the checkpoint's).
        difference: Option<Box<IdentityDifference>>,
    },
    /// Another slice (another shard).
    #[error(
        "checkpoint {} covers descents {}..{}, this run {}..{} (another --shard); remove it or give another --checkpoint",
        path.display(), checkpoint[0], checkpoint[1], run[0], run[1]
    )]
    OtherSlice {
        /// The checkpoint.
        path: PathBuf,
        /// Its slice.
        checkpoint: [u64; 2],
        /// The run's slice.
        run: [u64; 2],
    },
    /// Counters of other beams or frequencies.
    #[error("checkpoint {}: counter consistency check failed: it counts other beams or frequencies than this trial", path.display())]
    Shape {
        /// The checkpoint.
        path: PathBuf,
    },
    /// Slots simulated that are not those of the descents flown.
    #[error("checkpoint {}: slice check failed: {slots} slots simulated for {flown} descents of {slots_per_descent} slots", path.display())]
    Slots {
        /// The checkpoint.
        path: PathBuf,
        /// The slots it records.
        slots: u64,
        /// The descents it flew.
        flown: u64,
        /// The slots of one descent.
        slots_per_descent: u64,
    },
}
