//! Parts against each other: the merge of complete parts into their trial, and a
//! checkpoint against the run that resumes it.

use super::{MergeError, Partial, ResumeError};
use radnav_lander::trial::TrialCounts;
use std::path::{Path, PathBuf};

/// Merge verified parts (each from [`super::read_partial`], with its path) into the
/// whole trial: every part complete, all of one trial, no shard label twice, their
/// slices tiling 0..descents (empty slices cover nothing and neither overlap nor leave
/// gaps); the counters and slots added by checked arithmetic, the wall times summed
/// (machine time) and the largest thread count kept. The result is an unlabelled
/// complete [`Partial`] of descents 0..descents, without a summary.
pub fn merge_parts(mut parts: Vec<(PathBuf, Partial)>) -> Result<Partial, MergeError> {
    let Some((first_path, first)) = parts.first() else {
        return Err(MergeError::NoParts);
    };
    let (first_path, config) = (first_path.clone(), first.config.clone());
    for (p, part) in &parts {
        if !part.is_complete() {
            return Err(MergeError::Incomplete {
                path: p.clone(),
                start: part.runs[0],
                next_run: part.next_run,
                end: part.runs[1],
            });
        }
    }
    for (p, part) in &parts {
        if part.trial_id != first.trial_id {
            return Err(MergeError::OtherTrial {
                path: p.clone(),
                first: first_path,
                difference: part.config.first_difference(&config).map(Box::new),
            });
        }
    }
    for (i, (p, part)) in parts.iter().enumerate() {
        for (q, other) in &parts[..i] {
            if let Some(label) = part
                .shard
                .as_ref()
                .filter(|&s| other.shard.as_ref() == Some(s))
            {
                return Err(MergeError::SameShard {
                    first: q.clone(),
                    second: p.clone(),
                    label: label.clone(),
                });
            }
        }
    }
    parts.sort_by_key(|(_, p)| (p.runs[0], p.runs[1]));
    // `expect` is the end of the slices so far, `last` the part that reaches it.
    let mut expect = 0u64;
    let mut last: Option<&(PathBuf, Partial)> = None;
    for entry in &parts {
        let (p, part) = entry;
        let [s, e] = part.runs;
        if s == e {
            continue;
        }
        if s > expect {
            return Err(MergeError::Gap {
                start: expect,
                end: s,
                previous: last.map(|(q, _)| q.clone()),
                next: p.clone(),
            });
        }
        if s < expect {
            let (q, other) = last.expect("an earlier non-empty part reaches `expect`");
            return Err(MergeError::Overlap {
                first: q.clone(),
                first_runs: other.runs,
                second: p.clone(),
                second_runs: part.runs,
                overlap_end: e.min(expect),
            });
        }
        expect = e;
        last = Some(entry);
    }
    if expect != config.descents {
        return Err(MergeError::MissingEnd {
            covered: expect,
            descents: config.descents,
        });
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
            .map_err(|source| MergeError::Counters {
                path: p.clone(),
                source,
            })?;
        wall += part.wall_s;
        slots = slots
            .checked_add(part.slots_simulated)
            .ok_or_else(|| MergeError::SlotsOverflow { path: p.clone() })?;
        threads = threads.max(part.threads);
    }
    if counts.descents != config.descents {
        return Err(MergeError::Count {
            counted: counts.descents,
            descents: config.descents,
        });
    }
    let mut whole = Partial::new(config, 0..expect, None, threads, counts);
    whole.next_run = expect;
    whole.wall_s = wall;
    whole.slots_simulated = slots;
    Ok(whole)
}

impl Partial {
    /// Continue from `checkpoint` (read from `path`, verified): it must be of this
    /// part's trial and slice, count the same beams and frequencies, and record the
    /// slots of the descents it flew (`slots_per_descent` each). Then its progress
    /// (`next_run`, wall time, slots, counters) becomes this part's.
    pub fn resume_from(
        &mut self,
        checkpoint: Partial,
        path: &Path,
        slots_per_descent: u64,
    ) -> Result<(), ResumeError> {
        if checkpoint.trial_id != self.trial_id {
            return Err(ResumeError::OtherTrial {
                path: path.into(),
                difference: self
                    .config
                    .first_difference(&checkpoint.config)
                    .map(Box::new),
            });
        }
        if checkpoint.runs != self.runs {
            return Err(ResumeError::OtherSlice {
                path: path.into(),
                checkpoint: checkpoint.runs,
                run: self.runs,
            });
        }
        let shape = |c: &TrialCounts| {
            c.beams
                .iter()
                .map(|b| (b.pairs.len(), b.bands.len()))
                .collect::<Vec<_>>()
        };
        if shape(&checkpoint.counts) != shape(&self.counts) {
            return Err(ResumeError::Shape { path: path.into() });
        }
        let flown = checkpoint.next_run - checkpoint.runs[0];
        if flown.checked_mul(slots_per_descent) != Some(checkpoint.slots_simulated) {
            return Err(ResumeError::Slots {
                path: path.into(),
                slots: checkpoint.slots_simulated,
                flown,
                slots_per_descent,
            });
        }
        self.next_run = checkpoint.next_run;
        self.wall_s = checkpoint.wall_s;
        self.slots_simulated = checkpoint.slots_simulated;
        self.counts = checkpoint.counts;
        Ok(())
    }
}
