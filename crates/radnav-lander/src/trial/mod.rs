//! The statistical trial: many descents, streaming counters, deterministic in parallel
//! (SPEC A.4, A.7).
//!
//! A trial flies descents `0..N` of a scenario with seed S; descent r draws every random
//! number from its own streams keyed by (S, r, stream) ([`radnav_core::rng::Stream`]), so
//! its outcome does not depend on which thread, shard or process flies it. Every counter
//! is an integer — the sums of squared range errors and of predicted failure
//! probabilities are fixed-point integers ([`SQ_SCALE`], [`P_SCALE`]) — so merging
//! partial results is exactly associative and commutative: the answer is bit-identical
//! on any number of threads, for any sharding and after any checkpoint/resume.
//! Partial results are still merged in run-index order ([`TrialRunner::run`]).
//!
//! What is counted, per beam (so that `--beams 1` can report the seed's one-beam count
//! from the same descents), in O(1) memory:
//! - `measurements`: every slot with a return (first, resolved or failed; f4 included);
//! - `resolution_errors`: every output range whose integer is wrong (f4 included);
//! - per frequency pair (older, newer) of the rotation — `f1f2`, `f2f3`, `f3f1` — the
//!   pair resolutions, their errors and the errors predicted by SPEC A.4's pairwise
//!   rounding formula P_fail = 1 − P_s = erfc(M/(2√2·σ_e)), σ_e = √(σ1² + σ2²), with σ1,
//!   σ2 the standard deviations of the two residues' noise (from the true ranges), M the
//!   largest common step of the pair ([`common_step_m`]); exact for pairwise rounding
//!   (`crt` on two frequencies), an upper bound for `seed` on the pairs where D_last
//!   decides, and for `seed` on (f1,f2), where δ decides, 0.26 % (σ_rel 0.03) to 2.2 %
//!   (0.01) low: on the printed half-wavelengths δ's decision boundaries lie at
//!   ±(L1 − L2)/2 = ±304.5 m, not ±M/2 (docs/REPRODUCTION.md,
//!   `tests/python/seed_pair_lattice.py`);
//! - per altitude band of [`BAND_M`] metres: measurements, errors and the RMS range error
//!   of the correctly resolved ranges (against the true, pattern-mean range);
//! - per descent: the switch to f4 and whether it came early (a wrong latest range below
//!   600 m, SPEC A.2) — `premature_f4_switches`.
//!
//! Execution: two engines give the same per-slot decisions. The general one is
//! [`Descent::run`] with a counting sink (any terrain). The kernel (module `fast`), used
//! on a plane terrain without dropout when every direction of every beam hits it, flies
//! W descents in lock step (W = 1 is the scalar path; [`Trial::fly_batch`] flies groups
//! of [`LANES`], a remainder as groups of 8, 4 and single descents). It computes each
//! slot with the engine's stages (`descent::kernel`): the truth h·f̄ from the
//! per-run pattern factors, the residue and true integer by the same measurement, the
//! pairing by the same table; it draws only the range-noise stream (the others do not
//! touch the resolutions) and runs the seed's scan (SPEC A.4 (a)) through the resolver's
//! own bucket table and two-pass scan. It matches the engine slot by slot and counter by
//! counter, at every width (tests `fast_path_slots_match_the_engine`,
//! `fast_path_matches_the_general_engine`, `lanes_match_the_scalar_fast_path`,
//! `batch_equals_single_descents`). Bit-identity matters: in the seed method D_last is
//! the older residue's own resolved range n·L1 + B1, so when the two best candidates are
//! n ± 1 the D_last test meets an exact tie in real arithmetic, decided by the rounding
//! of the f64 evaluation.
//!
//! The trial turns the cycle estimates (velocity, normal) off: it counts resolutions, and
//! the f4 residue is resolved against D_last unpropagated (at 2 m/s the propagation
//! moves the prediction by 0.33 m per cycle against a ±400 m rounding window).

use crate::ambiguity::seed::SeedParams;
use crate::ambiguity::SeedResolver;
use crate::descent::{
    standard_resolver, BoxedResolver, Descent, DescentParams, DescentSink, ResolverParams,
    SlotRecord, SlotStatus, MAX_BEAMS,
};

use crate::error::Param;
use crate::schedule::MAX_FREQS;
use crate::sim_error::SimError;
use crate::terrain::Terrain;
use crate::trajectory::GroundVector;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::{ControlFlow, Range};
use thiserror::Error;

mod counts;
mod fast;
mod prediction;
mod simd;

pub use crate::ambiguity::{common_step_m, PairCrt};
pub use counts::{
    BandCounts, BeamCounts, PairCounts, TrialCounts, BAND_M, N_BANDS, P_SCALE, SQ_SCALE,
};
pub use fast::LANES;
pub use prediction::pair_failure_probability;

use counts::{band_index, count_resolution};
use fast::{FastGeom, FastPair, LazySeed};

/// Descents per batch: the unit of parallel work and of checkpointing (one lane group
/// of [`LANES`]).
pub const BATCH_DESCENTS: u64 = LANES as u64;

/// Errors of the trial.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrialError {
    /// The scenario or a trial parameter is unusable.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A trial parameter is out of its domain.
    #[error("{param}: {reason}")]
    InvalidParameter {
        /// The parameter.
        param: Param,
        /// Why.
        reason: String,
    },
    /// Partial results that cannot be merged.
    #[error("cannot merge: {0}")]
    Merge(String),
}

impl TrialError {
    /// The parameter a value error names and why it is refused, here or in the nested
    /// scenario error; `None` for other errors.
    pub fn invalid_parameter(&self) -> Option<(Param, &str)> {
        match self {
            TrialError::InvalidParameter { param, reason } => Some((*param, reason)),
            TrialError::Sim(e) => e.invalid_parameter(),
            TrialError::Merge(_) => None,
        }
    }
}

/// The resolution method of a trial (SPEC A.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrialMethod {
    /// The seed's scan, k = 4, Δ = 0.05, D̃ = 7300 m (SPEC A.4 (a)).
    Seed,
    /// Pairwise robust CRT (closed-form rounding) on the two residues of each pair
    /// ([`PairCrt`], SPEC A.4 (b) for two frequencies).
    Crt,
    /// The descent engine's joint maximum likelihood over the beam's latest residues with
    /// the propagated prior (SPEC A.4 (c)); flown by the general engine only. The
    /// scenario's `ml` parameters are used when it has them, else D̃ = 7300 m, failure
    /// rate 0.005, σ_rate 0.5 m/s. No pair prediction applies (reported as 0).
    Ml,
}

impl TrialMethod {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            TrialMethod::Seed => "seed",
            TrialMethod::Crt => "crt",
            TrialMethod::Ml => "ml",
        }
    }
}

/// The seed method's parameters in a trial: the seed's own ([`SeedParams::PAPER`], SPEC
/// A.4 (a): k = 4, Δ = 0.05, D̃ = 7300 m).
pub const SEED_K: i64 = SeedParams::PAPER.k;
/// Δ of the seed method.
pub const SEED_DELTA: f64 = SeedParams::PAPER.delta;
/// D̃ of the seed method, m.
pub const SEED_MAX_RANGE_M: f64 = SeedParams::PAPER.max_range_m;
/// Buckets of the seed's table in a trial: four times the library's default
/// ([`crate::ambiguity::seed::DEFAULT_BUCKETS`]), because the trial makes billions of
/// lookups. On `paper-2mps` at σ_rel 0.01, 0.36 % of the lane lookups miss the table and
/// take the scan, against 2.4 % with the default. The cost is about 25
/// million instructions more to build each pair table, done once per trial (the three
/// pairs of the rotation in `Trial::new`, the others on first use: `LazySeed`). The
/// decisions are the scan's at any bucket count.
pub const TRIAL_SEED_BUCKETS: usize = 4 * crate::ambiguity::seed::DEFAULT_BUCKETS;

/// A trial's setup: the scenario (as descent parameters) and the method.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSetup {
    /// The scenario's descent parameters (the trial turns `processing.estimate` off).
    pub params: DescentParams,
    /// The resolver.
    pub method: TrialMethod,
}

/// A trial, ready to fly descents.
pub struct Trial {
    descent: Descent,
    method: TrialMethod,
    n_beams: usize,
    n_rotation: usize,
    final_f: Option<usize>,
    /// M per (old, new) rotation pair.
    step_m: [[f64; MAX_FREQS]; MAX_FREQS],
    /// Fast-path pairs, indexed \[old\]\[new\].
    fast: Vec<Vec<Option<FastPair>>>,
    /// [`Self::pair_index`] for every (old, new), precomputed (no division in the loop).
    pair_idx: [[usize; MAX_FREQS]; MAX_FREQS],
    plane_normal: Option<GroundVector>,
}

impl std::fmt::Debug for Trial {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trial")
            .field("method", &self.method)
            .field("descent", &self.descent)
            .finish()
    }
}

fn factory(
    method: TrialMethod,
) -> impl Fn(&ResolverParams, &[f64]) -> Result<BoxedResolver, SimError> {
    move |p: &ResolverParams, l: &[f64]| -> Result<BoxedResolver, SimError> {
        let pair = || -> Result<(f64, f64), SimError> {
            match *l {
                [l1, l2] => Ok((l1, l2)),
                _ => Err(SimError::param(
                    Param::Resolver,
                    format!("a pair resolver takes two frequencies, got {}", l.len()),
                )),
            }
        };
        match (method, *p) {
            (
                TrialMethod::Seed,
                ResolverParams::Seed {
                    k,
                    delta,
                    max_range_m,
                },
            ) => {
                // Without a bucket table: the general engine flies only the descents
                // off the fast path, and the table changes no decision.
                let (l1, l2) = pair()?;
                Ok(Box::new(SeedResolver::new(l1, l2, k, max_range_m, delta)?))
            }
            (TrialMethod::Crt, _) => {
                let (l1, l2) = pair()?;
                Ok(Box::new(PairCrt::new(l1, l2)?))
            }
            _ => standard_resolver(p, l),
        }
    }
}

impl Trial {
    /// Build the trial (validates the scenario, builds resolvers).
    #[allow(clippy::needless_range_loop)]
    pub fn new(setup: TrialSetup) -> Result<Self, TrialError> {
        let mut params = setup.params;
        params.processing.estimate = false;
        match setup.method {
            TrialMethod::Seed | TrialMethod::Crt => {
                params.processing.resolver = ResolverParams::Seed {
                    k: SEED_K,
                    delta: SEED_DELTA,
                    max_range_m: SEED_MAX_RANGE_M,
                };
            }
            TrialMethod::Ml => {
                if !matches!(params.processing.resolver, ResolverParams::Ml { .. }) {
                    params.processing.resolver = ResolverParams::Ml {
                        max_range_m: SEED_MAX_RANGE_M,
                        failure_rate: 0.005,
                        prior_rate_sigma_mps: 0.5,
                    };
                }
            }
        }
        let descent = Descent::new(params, &factory(setup.method))?;
        let sch = descent.schedule();
        let n_rotation = sch.n_rotation();
        let mut step_m = [[f64::NAN; MAX_FREQS]; MAX_FREQS];
        let mut fast = Vec::with_capacity(n_rotation);
        for old in 0..n_rotation {
            let mut row = Vec::with_capacity(n_rotation);
            for new in 0..n_rotation {
                if old == new {
                    row.push(None);
                    continue;
                }
                let (l1, l2) = (sch.half_wavelength_m(old), sch.half_wavelength_m(new));
                step_m[old][new] = match common_step_m(l1, l2) {
                    Ok(v) => v.2,
                    Err(e) if setup.method != TrialMethod::Ml => {
                        return Err(SimError::from(e).into())
                    }
                    Err(_) => f64::NAN,
                };
                let fp = match setup.method {
                    TrialMethod::Seed => {
                        let seed = SeedResolver::new(l1, l2, SEED_K, SEED_MAX_RANGE_M, SEED_DELTA)
                            .map_err(SimError::from)?;
                        let seed = LazySeed::new(seed);
                        // the rotation's consecutive pairs, which every descent uses,
                        // built here (not in the timed loop)
                        if new == (old + 1) % n_rotation {
                            seed.get();
                        }
                        FastPair {
                            seed: Some(seed),
                            crt: None,
                        }
                    }
                    TrialMethod::Crt | TrialMethod::Ml => FastPair {
                        crt: PairCrt::new(l1, l2).ok(),
                        seed: None,
                    },
                };
                row.push(Some(fp));
            }
            fast.push(row);
        }
        let plane_normal = match &descent.params().terrain {
            Terrain::Plane(pl) => Some(pl.normal()),
            Terrain::HeightMap(_) => None,
        };
        let mut t = Self {
            n_beams: descent.params().beams.len(),
            final_f: sch.final_index(),
            n_rotation,
            step_m,
            fast,
            pair_idx: [[0; MAX_FREQS]; MAX_FREQS],
            plane_normal,
            method: setup.method,
            descent,
        };
        for fo in 0..MAX_FREQS {
            for f in 0..MAX_FREQS {
                t.pair_idx[fo][f] = t.pair_index(fo, f);
            }
        }
        Ok(t)
    }

    /// The number of beams.
    pub fn n_beams(&self) -> usize {
        self.n_beams
    }
    /// The number of rotation frequencies.
    pub fn n_rotation(&self) -> usize {
        self.n_rotation
    }
    /// The method.
    pub fn method(&self) -> TrialMethod {
        self.method
    }
    /// The descent engine (the oracle).
    pub fn descent(&self) -> &Descent {
        &self.descent
    }
    /// Empty counters of this trial's shape.
    pub fn empty_counts(&self) -> TrialCounts {
        TrialCounts::new(self.n_beams, self.n_rotation)
    }

    /// Counter index of a resolution paired (older `fo`, newer `f`).
    #[inline]
    fn pair_index(&self, fo: usize, f: usize) -> usize {
        if Some(f) == self.final_f || Some(fo) == self.final_f {
            self.n_rotation + 1
        } else if fo != f && (fo + 1) % self.n_rotation == f {
            fo
        } else {
            self.n_rotation
        }
    }

    /// Fly descent `run` with the general engine, adding to `acc`.
    pub fn fly_general(
        &self,
        seed: u64,
        run: u64,
        acc: &mut TrialCounts,
    ) -> Result<(), TrialError> {
        let mut sink = CountSink {
            trial: self,
            acc,
            last: [None; MAX_BEAMS],
            err: None,
        };
        let out = self.descent.run(seed, run, &mut sink)?;
        if let Some(e) = sink.err.take() {
            return Err(e);
        }
        acc.descents += 1;
        if let Some(sw) = out.switch {
            acc.switches += 1;
            if sw.early {
                acc.premature_f4_switches += 1;
            }
        }
        Ok(())
    }

    /// Fly descent `run`, by the fast path when it applies, adding to `acc`.
    pub fn fly(&self, seed: u64, run: u64, acc: &mut TrialCounts) -> Result<(), TrialError> {
        match self.fast_setup(seed, run)? {
            Some(g) => self.fly_lanes::<1, _>(seed, &[run], &[g], acc, &mut ()),
            None => self.fly_general(seed, run, acc),
        }
    }
}

/// The counting sink of the general engine.
struct CountSink<'a> {
    trial: &'a Trial,
    acc: &'a mut TrialCounts,
    /// Per beam: σ of the latest residue's noise.
    last: [Option<f64>; MAX_BEAMS],
    err: Option<TrialError>,
}

impl DescentSink for CountSink<'_> {
    fn slot(&mut self, r: &SlotRecord) {
        if matches!(r.status, SlotStatus::Miss | SlotStatus::Dropout) {
            return;
        }
        let t = self.trial;
        let Some(dtrue) = r.true_range_m else { return };
        let sigma = t
            .descent
            .params()
            .noise
            .range
            .sigma_m(dtrue, r.half_wavelength_m);
        let prev = self.last[r.beam].replace(sigma);
        let bc = &mut self.acc.beams[r.beam];
        bc.measurements += 1;
        let band = band_index(r.altitude_m);
        bc.bands[band].measurements += 1;
        match r.status {
            SlotStatus::First => bc.first += 1,
            SlotStatus::Failed => bc.failed += 1,
            SlotStatus::Held => bc.held += 1,
            _ => {
                let (Some(fo), Some(range)) = (r.paired_with, r.range_m) else {
                    self.err = Some(TrialError::Merge(format!(
                        "slot {} resolved without a pairing",
                        r.index
                    )));
                    return;
                };
                let idx = t.pair_index(fo, r.freq);
                let pf = if idx < t.n_rotation && t.method != TrialMethod::Ml {
                    pair_failure_probability(t.step_m[fo][r.freq], prev.unwrap_or(0.0), sigma)
                } else {
                    0.0
                };
                count_resolution(
                    &mut bc.pairs[idx],
                    &mut bc.bands[band],
                    &mut bc.resolution_errors,
                    r.resolution_error,
                    pf,
                    range - dtrue,
                );
            }
        }
    }
}

/// Runs a range of descents in fixed batches on a thread pool.
#[derive(Debug)]
pub struct TrialRunner<'a> {
    trial: &'a Trial,
    seed: u64,
    pool: rayon::ThreadPool,
    threads: usize,
}

impl<'a> TrialRunner<'a> {
    /// A runner on `threads` threads (0: all cores).
    pub fn new(trial: &'a Trial, seed: u64, threads: usize) -> Result<Self, TrialError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| TrialError::InvalidParameter {
                param: Param::Threads,
                reason: e.to_string(),
            })?;
        let threads = pool.current_num_threads();
        Ok(Self {
            trial,
            seed,
            pool,
            threads,
        })
    }

    /// The number of threads.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Fly descents `runs`, adding to `acc`. Work proceeds in rounds of batches of
    /// [`BATCH_DESCENTS`] descents, each flown by [`Trial::fly_batch`] (batch boundaries
    /// at multiples of [`BATCH_DESCENTS`] from `runs.start`); each round's per-batch counters are merged into `acc` in
    /// run-index order, then `on_round(acc, next_run)` is called — it may stop the run
    /// (checkpointing, progress). Returns the next run index not yet flown.
    pub fn run(
        &self,
        runs: Range<u64>,
        acc: &mut TrialCounts,
        on_round: &mut dyn FnMut(&TrialCounts, u64) -> ControlFlow<()>,
    ) -> Result<u64, TrialError> {
        let round_batches = (self.threads as u64) * 4;
        let mut next = runs.start;
        while next < runs.end {
            let round_end = (next + round_batches * BATCH_DESCENTS).min(runs.end);
            let starts: Vec<u64> = (next..round_end).step_by(BATCH_DESCENTS as usize).collect();
            let parts: Vec<Result<TrialCounts, TrialError>> = self.pool.install(|| {
                starts
                    .par_iter()
                    .map(|&s| {
                        let mut c = self.trial.empty_counts();
                        self.trial.fly_batch(
                            self.seed,
                            s..(s + BATCH_DESCENTS).min(round_end),
                            &mut c,
                        )?;
                        Ok(c)
                    })
                    .collect()
            });
            for p in parts {
                acc.merge(&p?)?;
            }
            next = round_end;
            if on_round(acc, next).is_break() {
                break;
            }
        }
        Ok(next)
    }
}

/// The slice of descents of shard `i` of `n`: [⌊i·N/n⌋, ⌊(i+1)·N/n⌋).
pub fn shard_runs(descents: u64, i: u64, n: u64) -> Result<Range<u64>, TrialError> {
    if n == 0 || i >= n {
        return Err(TrialError::InvalidParameter {
            param: Param::Shard,
            reason: format!("need I/N with 0 ≤ I < N, got {i}/{n}"),
        });
    }
    let at = |j: u64| ((descents as u128 * j as u128) / n as u128) as u64;
    Ok(at(i)..at(i + 1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::{Observation, Resolver, Status};
    use crate::noise::{wrap, RangeNoise};
    use fast::{seed_n2, SlotObserver};
    use prediction::erfc;
    use radnav_core::rng::{Stream, StreamId};

    /// The preset `paper-2mps` at σ_rel = `sigma_rel` and `rate` m/s.
    pub(super) fn paper(sigma_rel: f64, rate: f64) -> DescentParams {
        let mut p = DescentParams::paper_2mps();
        p.trajectory.descent_rate_mps = rate;
        p.noise.range = RangeNoise::Relative { sigma_rel };
        p
    }

    /// The oracle: the fast path and the general engine count exactly the same on the
    /// same seeds, every counter (the fixed-point sums included: the truth is
    /// bit-identical).
    #[test]
    fn fast_path_matches_the_general_engine() {
        for (method, sigma, rate) in [
            (TrialMethod::Seed, 0.01, 50.0),
            (TrialMethod::Seed, 0.06, 50.0),
            (TrialMethod::Crt, 0.06, 50.0),
            (TrialMethod::Seed, 0.03, 20.0),
        ] {
            let t = Trial::new(TrialSetup {
                params: paper(sigma, rate),
                method,
            })
            .unwrap();
            for run in 0..3 {
                assert!(t.fast_setup(5, run).unwrap().is_some());
                let mut a = t.empty_counts();
                let mut b = t.empty_counts();
                t.fly(5, run, &mut a).unwrap();
                t.fly_general(5, run, &mut b).unwrap();
                assert_eq!(a, b, "{method:?} σ {sigma} run {run}");
                if sigma > 0.05 {
                    assert!(a.beams[0].resolution_errors > 0, "the test must see errors");
                }
            }
        }
    }

    /// Slot by slot: the kernel's integers are the engine's, at widths 1 and 4 (each
    /// lane against the engine's run).
    #[test]
    fn fast_path_slots_match_the_engine() {
        struct Ns(Vec<(u64, Option<i64>)>);
        impl DescentSink for Ns {
            fn slot(&mut self, r: &SlotRecord) {
                self.0.push((r.index, r.n));
            }
        }
        struct Lanes(Vec<Vec<(u64, Option<i64>)>>);
        impl SlotObserver for Lanes {
            const ACTIVE: bool = true;
            fn slot(&mut self, k: u64, lane: usize, n: Option<i64>) {
                self.0[lane].push((k, n));
            }
        }
        fn check<const W: usize>(t: &Trial, first_run: u64) {
            let runs: [u64; W] = std::array::from_fn(|w| first_run + w as u64);
            let g: [FastGeom; W] =
                std::array::from_fn(|w| t.fast_setup(5, runs[w]).unwrap().unwrap());
            let mut seen = Lanes(vec![Vec::new(); W]);
            let mut acc = t.empty_counts();
            t.fly_lanes(5, &runs, &g, &mut acc, &mut seen).unwrap();
            for (w, run) in runs.into_iter().enumerate() {
                let mut eng = Ns(Vec::new());
                t.descent().run(5, run, &mut eng).unwrap();
                assert_eq!(seen.0[w].len(), eng.0.len());
                for (a, b) in seen.0[w].iter().zip(&eng.0) {
                    assert_eq!(a, b, "{:?} W {W} run {run}", t.method);
                }
            }
        }
        for (method, sigma) in [(TrialMethod::Seed, 0.06), (TrialMethod::Crt, 0.06)] {
            let t = Trial::new(TrialSetup {
                params: paper(sigma, 50.0),
                method,
            })
            .unwrap();
            for run in 0..3 {
                check::<1>(&t, run);
            }
            check::<4>(&t, 3);
        }
    }

    /// The fast path's seed decision (the resolver's two-pass scan, without input checks)
    /// equals the full scan of every candidate and the checked `resolve`, on random and on
    /// exact-tie residues, for every ordered pair: the rotation's (tables built with the
    /// trial) and the three others (tables built on first use).
    #[test]
    fn fast_seed_equals_the_resolver() {
        let t = Trial::new(TrialSetup {
            params: paper(0.01, 2.0),
            method: TrialMethod::Seed,
        })
        .unwrap();
        let ls = [2438.0, 1829.0, 1463.0];
        let mut rng = Stream::new(1, 2, StreamId(99));
        let mut checked = 0;
        for (o, nw) in [(0, 1), (1, 2), (2, 0), (1, 0), (2, 1), (0, 2)] {
            let lazy = t.fast[o][nw].as_ref().unwrap().seed.as_ref().unwrap();
            let rotation = nw == (o + 1) % 3;
            assert_eq!(lazy.tabled.get().is_some(), rotation, "pair {o}{nw}");
            let fp = lazy.get();
            assert!(fp.bucket_rows().is_some(), "pair {o}{nw}");
            let r = SeedResolver::new(ls[o], ls[nw], 4, 7300.0, 0.05).unwrap();
            for i in 0..if rotation { 200_000 } else { 50_000 } {
                let (b1, b2, dl) = if i % 2 == 0 {
                    (
                        rng.uniform() * ls[o],
                        rng.uniform() * ls[nw],
                        rng.uniform() * 7300.0,
                    )
                } else {
                    // A range with small noise, and D_last on a candidate of the older
                    // residue (the engine's systematic ties).
                    let d = rng.uniform() * 7000.0;
                    let b1 = wrap(d + 200.0 * rng.normal(), ls[o]);
                    let b2 = wrap(d + 200.0 * rng.normal(), ls[nw]);
                    let n = (rng.uniform() * 4.0) as i64;
                    (b1, b2, n as f64 * ls[o] + b1)
                };
                let want = r
                    .resolve(&Observation {
                        residues_m: &[b1, b2],
                        sigmas_m: None,
                        prior: Some(crate::ambiguity::Prior {
                            range_m: dl,
                            sigma_m: 0.0,
                        }),
                    })
                    .unwrap();
                let want = (want.status != Status::Failed).then_some(want.n[1]);
                let full = r.resolve_pair_full_scan(b1, b2, Some(dl));
                let full = (full.status != Status::Failed).then_some(full.n[1]);
                assert_eq!(full, want, "pair {o}{nw}: {b1} {b2} {dl}");
                assert_eq!(
                    seed_n2(fp, b1, b2, dl),
                    want,
                    "pair {o}{nw}: {b1} {b2} {dl}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 750_000);
    }

    #[test]
    fn paper_descent_counts_follow_the_schedule() {
        let t = Trial::new(TrialSetup {
            params: paper(0.01, 2.0),
            method: TrialMethod::Seed,
        })
        .unwrap();
        let mut c = t.empty_counts();
        t.fly(1, 0, &mut c).unwrap();
        let total: u64 = c.beams.iter().map(|b| b.measurements).sum();
        assert_eq!(total, 54_889);
        assert_eq!(c.beams[0].measurements, 13_723);
        assert_eq!(c.beams[3].measurements, 13_722);
        assert_eq!(c.switches, 1);
        let first: u64 = c.beams.iter().map(|b| b.first).sum();
        assert_eq!(first, 4);
    }

    #[test]
    fn crt_errors_match_the_prediction() {
        // σ_rel = 0.05 at 50 m/s: about a hundred pair failures in 20 descents. Neighbouring
        // resolutions share a residue, so the scatter is up to about twice Poisson's.
        let t = Trial::new(TrialSetup {
            params: paper(0.05, 50.0),
            method: TrialMethod::Crt,
        })
        .unwrap();
        let r = TrialRunner::new(&t, 77, 2).unwrap();
        let mut acc = t.empty_counts();
        r.run(0..40, &mut acc, &mut |_, _| ControlFlow::Continue(()))
            .unwrap();
        let s = acc.sum_beams(0..4);
        let (mut e, mut p) = (0u64, 0.0);
        for pc in &s.pairs[..3] {
            e += pc.errors;
            p += pc.predicted_errors();
        }
        assert!(p > 50.0, "predicted {p}");
        let z = (e as f64 - p) / (2.0 * p).sqrt();
        assert!(z.abs() < 4.0, "errors {e}, predicted {p:.1}, z {z:.2}");
    }

    #[test]
    fn runner_is_thread_count_and_split_invariant() {
        let t = Trial::new(TrialSetup {
            params: paper(0.03, 50.0),
            method: TrialMethod::Seed,
        })
        .unwrap();
        let mut one = t.empty_counts();
        TrialRunner::new(&t, 9, 1)
            .unwrap()
            .run(0..30, &mut one, &mut |_, _| ControlFlow::Continue(()))
            .unwrap();
        let mut two = t.empty_counts();
        let r2 = TrialRunner::new(&t, 9, 2).unwrap();
        r2.run(0..30, &mut two, &mut |_, _| ControlFlow::Continue(()))
            .unwrap();
        assert_eq!(one, two);
        let mut split = t.empty_counts();
        for i in 0..3 {
            let mut part = t.empty_counts();
            r2.run(shard_runs(30, i, 3).unwrap(), &mut part, &mut |_, _| {
                ControlFlow::Continue(())
            })
            .unwrap();
            split.merge(&part).unwrap();
        }
        assert_eq!(one, split);
        assert_eq!(one.descents, 30);
    }

    #[test]
    fn pair_crt_round_trips() {
        let c = PairCrt::new(2438.0, 1829.0).unwrap();
        for i in 0..2000 {
            let d = i as f64 * 3.6 + 0.3;
            let (n1, n2, m) = c.solve(d % 2438.0, d % 1829.0);
            assert_eq!((n1, n2), ((d / 2438.0) as i64, (d / 1829.0) as i64), "{d}");
            assert!(m > 0.0);
        }
        let (p, q, m) = common_step_m(1829.0, 1463.0).unwrap();
        assert_eq!((p, q), (5, 4));
        assert!((m - 365.8).abs() < 0.1);
        let (p, q, _) = common_step_m(1463.0, 2438.0).unwrap();
        assert_eq!((p, q), (3, 5));
        assert!(common_step_m(1000.0, 1000.0 / std::f64::consts::SQRT_2).is_err());
    }

    /// The hot loop's erfc fit agrees with radnav-core's normal tail.
    #[test]
    fn erfc_table_is_accurate() {
        use radnav_core::stats;
        let mut worst = 0.0f64;
        for i in 0..2_000_000 {
            let x = 7.0 * i as f64 / 2e6;
            let want = 2.0 * stats::normal_sf(x * std::f64::consts::SQRT_2);
            worst = worst.max((erfc(x) / want - 1.0).abs());
            let neg = 2.0 - want;
            assert!(
                (erfc(-x) / neg - 1.0).abs() < 1e-15 + 3e-8 * want / neg,
                "erfc(-{x})"
            );
        }
        assert!(worst < 3e-8, "worst relative error {worst}");
        assert!(erfc(f64::NAN).is_nan());
        assert_eq!(erfc(0.0), 1.0);
    }

    #[test]
    fn erfc_fit_agrees_with_radnav_core_stats() {
        use radnav_core::stats;
        for x in [0.5, 1.0, 2.0, 4.0, 6.0] {
            let want = 2.0 * stats::normal_sf(x * std::f64::consts::SQRT_2);
            assert!((erfc(x) / want - 1.0).abs() < 2e-7, "erfc({x})");
        }
    }

    /// The trial's reported intervals (radnav-core's Clopper–Pearson) on the trial's
    /// regimes: zero errors in the seed's 2.8e9, small counts, the Poisson regime.
    #[test]
    fn erfc_and_clopper_pearson() {
        let clopper_pearson =
            |k, n, alpha: f64| radnav_core::stats::clopper_pearson(k, n, 1.0 - alpha).unwrap();
        // erfc(1) = 0.157299207050285, erfc(3) = 2.20904969985854e-5.
        assert!((erfc(1.0) / 0.157_299_207_050_285 - 1.0).abs() < 2e-7);
        assert!((erfc(3.0) / 2.209_049_699_858_54e-5 - 1.0).abs() < 2e-7);
        // k = 0: upper = 1 − (α/2)^(1/n); n = 2 809 400 000 → 1.31e-9.
        let (lo, hi) = clopper_pearson(0, 2_809_400_000, 0.05);
        assert_eq!(lo, 0.0);
        let want = 1.0 - 0.025f64.powf(1.0 / 2_809_400_000.0);
        assert!((hi / want - 1.0).abs() < 1e-6, "{hi} vs {want}");
        // k = 5, n = 10: scipy.stats.beta.ppf(0.025, 5, 6) = 0.18708602, ppf(0.975, 6, 5) = 0.81291398.
        let (lo, hi) = clopper_pearson(5, 10, 0.05);
        assert!((lo - 0.187_086_02).abs() < 1e-6, "{lo}");
        assert!((hi - 0.812_913_98).abs() < 1e-6, "{hi}");
        // k = 10, n = 1e9 (Poisson regime): exact Poisson limits 4.7954e-9, 1.8390e-8.
        let (lo, hi) = clopper_pearson(10, 1_000_000_000, 0.05);
        assert!((lo / 4.795_4e-9 - 1.0).abs() < 1e-3, "{lo}");
        assert!((hi / 1.839_0e-8 - 1.0).abs() < 1e-3, "{hi}");
    }

    #[test]
    fn flown_counters_are_consistent_for_every_method() {
        for method in [TrialMethod::Seed, TrialMethod::Crt, TrialMethod::Ml] {
            let t = Trial::new(TrialSetup {
                params: paper(0.05, 50.0),
                method,
            })
            .unwrap();
            let mut c = t.empty_counts();
            c.check_consistency().unwrap();
            let n = if method == TrialMethod::Ml { 1 } else { 9 };
            TrialRunner::new(&t, 5, 1)
                .unwrap()
                .run(0..n, &mut c, &mut |_, _| ControlFlow::Continue(()))
                .unwrap();
            assert!(c.beams[0].measurements > 0);
            c.check_consistency()
                .unwrap_or_else(|e| panic!("{}: {e}", method.as_str()));
        }
    }

    #[test]
    fn edited_counters_are_inconsistent() {
        let t = Trial::new(TrialSetup {
            params: paper(0.05, 50.0),
            method: TrialMethod::Seed,
        })
        .unwrap();
        let mut c = t.empty_counts();
        t.fly(3, 0, &mut c).unwrap();
        let edits: [fn(&mut TrialCounts); 6] = [
            |c| c.beams[1].measurements += 1,
            |c| c.beams[2].pairs[0].errors += 1,
            |c| c.beams[0].bands[3].measurements += 1,
            |c| c.beams[3].resolution_errors += 1,
            |c| c.switches = c.descents + 1,
            |c| c.beams[0].bands.pop().map_or((), drop),
        ];
        for (i, edit) in edits.iter().enumerate() {
            let mut e = c.clone();
            edit(&mut e);
            let err = e.check_consistency().expect_err(&format!("edit {i}"));
            assert!(err.to_string().contains("inconsistent counters"), "{err}");
        }
    }

    #[test]
    fn merge_refuses_overflow_and_leaves_the_counters_as_they_were() {
        let mut a = TrialCounts::new(4, 3);
        a.beams[2].pairs[1].measurements = u64::MAX - 5;
        let before = a.clone();
        let mut b = TrialCounts::new(4, 3);
        b.beams[2].pairs[1].measurements = 6;
        let err = a.merge(&b).unwrap_err();
        assert!(err.to_string().contains("overflow (beam 3)"), "{err}");
        assert_eq!(a, before);
        let mut d = TrialCounts::new(4, 3);
        d.descents = u64::MAX;
        let mut one = TrialCounts::new(4, 3);
        one.descents = 1;
        assert!(d.merge(&one).unwrap_err().to_string().contains("descents"));
        let mut s = TrialCounts::new(4, 3);
        s.beams[0].measurements = u64::MAX;
        s.beams[1].measurements = 1;
        assert!(s.try_sum_beams(0..4).is_err());
    }
}
