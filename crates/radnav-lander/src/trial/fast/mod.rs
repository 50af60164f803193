//! The trial's kernel: W descents flown in lock step, W = 1 the scalar path (SPEC A.4,
//! A.7), on the descent kernel ([`crate::descent::kernel`]) that the engine also runs:
//! its slot sequence (`kernel::fly`, this module's `LaneSlots` as the slot body), the
//! per-beam state (`Tracks`), the per-lane decision (`kernel::resolve_lanes`, with
//! `LaneDecider`) and the stages (truth h·f̄, the measurement, the pairing). This module
//! adds the counters and the lane-parallel decisions; the AVX2 builds are in
//! [`super::simd`].
//!
//! Each descent is a serial chain (a beam's D_last feeds its next decision), but
//! different descents are independent, and on the fast path (plane terrain, no dropout)
//! they share everything but the beam-pattern factors (ω per beam and run) and the noise
//! stream: the trajectory, the schedule and hence the slot count, the slots' times, heights
//! and altitude bands are the same for every run. [`Trial::fly_lanes`] keeps the state of
//! W descents side by side (structure of arrays, `[f64; W]` per quantity) and walks the
//! slots once for all of them: the common work (time, position, height, band, loop
//! control) is done once per slot, the per-descent arithmetic as short loops over the
//! lanes, and the independent chains give the core W times the work to overlap.
//!
//! Every lane does exactly the operations of a lone descent (W = 1, the scalar path) on
//! its own descent, in the same order: the same f64 expressions (no FMA: the default target
//! has none, the AVX2 copy does not enable it, and Rust never fuses a·b + c), its own
//! range-noise stream
//! `Stream::new(seed, run, RANGE_NOISE)` drawn once per slot, its own frequency (the
//! switch to f4 comes at a different cycle in different descents: frequencies, pairings
//! and decisions are per lane). Counters are integers (the fixed-point sums included), so
//! summing the lanes' counts in any order gives the scalar path's counts exactly
//! (tests `lanes_match_the_scalar_fast_path`, `batch_equals_single_descents`).
//!
//! Shape of a slot (`LaneSlots::slot`, each case a function of at most ~100 lines,
//! inlined): the common case (every lane resolving the same rotation pair, i.e.
//! everything but the first cycle and the cycles around the lanes' switches to f4) takes
//! a specialised branch (`slot_common_pair`), every lane on f4 another
//! (`slot_on_final`); any divergence (different frequencies or pairings across the
//! lanes) goes lane by lane through `kernel::resolve_lanes`, the code the engine and the
//! scalar path run (`slot_per_lane`). The SPEC A.4 prediction
//! of the common case is not evaluated in the slot loop but queued and evaluated
//! [`QUEUE`](queue::QUEUE) values at a time in flat, branch-free loops ([`PfQueue`]),
//! with the erfc table index and the fixed-point value computed without float→int
//! conversions ([`int_bits`], [`floor_u63`](queue::floor_u63); exact on their ranges, the
//! scalar functions outside).
//!
//! Lane-parallel pieces besides the queue (tested bit for bit against their scalar
//! originals): the normal draws ([`StreamLanes`]: the W xoshiro streams stepped as
//! arrays, the ziggurat's fast test over the lanes), the right resolution's integer,
//! range and fixed squared error computed ahead in the truth block, the seed's bucket
//! lookup ([`seed_lanes`], from the table as 32-byte rows) and the pair CRT
//! ([`crt_lanes`]), both over the scalar routes' own per-lane code; a common slot whose
//! lanes all resolve right is counted in one copy, and once every lane is on f4 the block
//! is computed on f4 and its slots resolve on their predictions branch-free. The whole
//! loop is compiled for AVX2 (without FMA) and picked at run time.
//!

// Lane loops index several `[_; W]` arrays by the lane: the shape LLVM vectorises.
#![allow(clippy::needless_range_loop)]

use super::counts::{
    band_index, count_resolution, fixed, BandCounts, PairCounts, TrialCounts, N_BANDS, P_SCALE,
    SQ_SCALE,
};
use super::prediction::{
    erfc_table, pair_failure_probability, pair_failure_probability_se2, ERFC_PER_UNIT, ERFC_Z_MAX,
    Z2_CUT,
};
use super::{simd, PairCrt, Trial, TrialError, TrialMethod, TRIAL_SEED_BUCKETS};
use crate::ambiguity::seed::BucketRows;
use crate::ambiguity::SeedResolver;
use crate::descent::kernel::{
    self, measure, plane_range, BeamDirections, Decided, Decider, LaneSlot, Pairing, Slot,
    SlotBody, Switches, Tracks,
};
use crate::descent::MAX_BEAMS;
use crate::error::Param;
// ⌊v⌋ for 0 ≤ v < 2⁵¹, exactly (the 2⁵²+2⁵¹ rounding trick corrected by one)
use crate::fastmath::floor_small as floor_nonneg;
use crate::fastmath::{rint_to_int, round_fast};
use crate::schedule::MAX_FREQS;
use crate::sim_error::SimError;
use crate::trajectory::GroundVector;
use radnav_core::rng::{Stream, StreamId, StreamLanes};
use std::ops::Range;

mod lanes;
mod queue;
#[cfg(test)]
mod tests;
mod truth;

use queue::int_bits;
pub(in crate::trial) use queue::PfQueue;
use queue::TWO_51;
use truth::{BlockGeometry, TruthBlock};

/// Per-pair data of the fast path: the pair's resolver, called without the trait's
/// input checks (the fast path's residues lie in [0, L) by construction).
#[derive(Debug, Clone)]
pub(super) struct FastPair {
    pub(super) crt: Option<PairCrt>,
    pub(super) seed: Option<LazySeed>,
}

/// A pair's seed resolver whose bucket table ([`TRIAL_SEED_BUCKETS`], tens of millions
/// of instructions to build) is built on first use: the fast path pairs only consecutive
/// frequencies of the rotation, whose tables `Trial::new` builds; the three other
/// ordered pairs are built only if a descent needs one (a beam that missed a slot). The
/// table changes no decision, only how fast it is found.
#[derive(Debug, Clone)]
pub(super) struct LazySeed {
    pub(super) plain: SeedResolver,
    pub(super) tabled: std::sync::OnceLock<SeedResolver>,
}

impl LazySeed {
    pub(super) fn new(plain: SeedResolver) -> Self {
        Self {
            plain,
            tabled: std::sync::OnceLock::new(),
        }
    }

    /// The resolver with its bucket table (built now if not yet).
    #[inline]
    pub(super) fn get(&self) -> &SeedResolver {
        self.tabled
            .get_or_init(|| self.plain.clone().with_bucket_table(TRIAL_SEED_BUCKETS))
    }
}

/// Per-run geometry of the fast path: c_k = n·q_k per beam and direction.
#[derive(Debug, Clone, Copy)]
pub(super) struct FastGeom {
    /// The pattern-mean range factor per beam, Σ_k (−1/c_k) · (1/K), in the engine's
    /// operation order (the engine's plane fast path), so the truth is h·f bit for bit.
    pub(super) f_mean: [f64; MAX_BEAMS],
}

/// Descents per lane group of [`Trial::fly_batch`]: 16, so that the per-slot work is
/// shared by more lanes (with the kernel in its AVX2 build, 32 lanes were no faster); the
/// runner's batches are [`super::BATCH_DESCENTS`] = `LANES`.
pub const LANES: usize = 16;

/// A beam's counters of a lane group, in fixed-size arrays (no `Vec` indexing in the
/// slot loop); added into [`TrialCounts`] at the end.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct LocalBeam {
    measurements: u64,
    resolution_errors: u64,
    first: u64,
    failed: u64,
    pairs: [PairCounts; MAX_FREQS + 2],
    bands: [BandCounts; N_BANDS],
}

/// `n == round_fast(v)` without a float→integer conversion or a floor, for |n| < 2⁵²
/// (the pair resolvers' integers: n·L ≤ a few times D̃). round_fast(v) is the saturating
/// i64 of R = ±⌊a⌋, a = |v| + 0.5 (the same f64 sum; − when v < 0; NaN → 0). With
/// s = ±n (the same sign), n = R ⇔ ⌊a⌋ = s ⇔ s ≤ a < s + 1 (s an integer, s + 1
/// exact); a saturated R (|R| ≥ 2⁶³, ∞) fails the test as it fails n = R.
#[inline(always)]
fn same_integer(n: i64, v: f64) -> bool {
    let a = v.abs() + 0.5;
    let nf = n as f64;
    let s = if v < 0.0 { -nf } else { nf };
    ((s <= a) & (a < s + 1.0)) | (a.is_nan() & (n == 0))
}

/// The seed's pair decision ([`SeedResolver::resolve_pair_n2`]) of W lanes, by
/// [`BucketRows::lookup`] lane by lane (branch-free: the loop vectorises): each lane's n2
/// when its bucket settles it, and a bit mask of the lanes whose bucket does not (the
/// caller resolves those by `resolve_pair_n2`, which then takes the untabled route).
#[inline(always)]
pub(super) fn seed_lanes<const W: usize>(
    t: &BucketRows,
    b1: &[f64; W],
    b2: &[f64; W],
    d_last: &[f64; W],
    n2: &mut [i64; W],
) -> u64 {
    if t.is_empty() {
        return u64::MAX;
    }
    let mut miss = 0u64;
    for w in 0..W {
        let (n, settled) = t.lookup(b1[w], b2[w], d_last[w]);
        n2[w] = n;
        miss |= u64::from(!settled) << (w % 64);
    }
    miss
}

/// [`PairCrt::solve_n2`] for W lanes at once, by [`PairCrt::table_n2`] lane by lane
/// (branch-free: the loop vectorises); a bit mask of the lanes whose r falls outside the
/// table (or is NaN), which the caller resolves by `solve_n2`.
#[inline(always)]
pub(super) fn crt_lanes<const W: usize>(
    c: &PairCrt,
    b1: &[f64; W],
    b2: &[f64; W],
    n2: &mut [i64; W],
) -> u64 {
    if c.table_is_empty() {
        return u64::MAX;
    }
    let mut miss = 0u64;
    for w in 0..W {
        let (n, inside) = c.table_n2(b1[w], b2[w]);
        n2[w] = n;
        miss |= u64::from(!inside) << (w % 64);
    }
    miss
}

/// Sees every slot's outcome per lane: the integer n of the range output, or `None`
/// (first slot of a beam, a failed pairing, below the plane). The trial flies with `()`,
/// which sees nothing and compiles to nothing; tests record the slots to compare them with
/// the engine's [`crate::descent::SlotRecord::n`].
pub(crate) trait SlotObserver {
    /// Whether [`Self::slot`] is called at all (a constant, so the calls fold away).
    const ACTIVE: bool;
    /// Slot `k` of lane `lane` output integer `n`.
    fn slot(&mut self, k: u64, lane: usize, n: Option<i64>);
}

impl SlotObserver for () {
    const ACTIVE: bool = false;
    #[inline(always)]
    fn slot(&mut self, _k: u64, _lane: usize, _n: Option<i64>) {}
}

/// Resolve against the prediction: n = max(0, round((D_pred − B)/L)) (as the engine).
#[inline]
fn on_prediction(pred: f64, b: f64, l: f64) -> (f64, i64) {
    let n = match prediction_n_small(pred, b, l) {
        (n, true) => n,
        _ => round_fast((pred - b) / l).max(0),
    };
    (n as f64 * l + b, n)
}

/// The n of [`on_prediction`], branch-free (the statistical trial's lanes run it over a
/// lane group at once): ±⌊|v| + ½⌋, v = (D_pred − B)/L, without a float→int conversion,
/// then max(0); and whether it is exact (|v| + ½ < 2⁵¹; false for NaN). With false the
/// n is meaningless.
#[inline(always)]
pub(crate) fn prediction_n_small(pred: f64, b: f64, l: f64) -> (i64, bool) {
    let v = (pred - b) / l;
    let a = v.abs() + 0.5;
    let fl = crate::fastmath::floor_small(a);
    let n = crate::fastmath::rint_to_int(if v < 0.0 { -fl } else { fl }).max(0);
    (n, a < 2_251_799_813_685_248.0)
}

/// The seed method's decision for the fast path: n2 of the newer residue (None: failed),
/// by [`SeedResolver::resolve_pair`] — the resolver's own two-pass scan, so the fast
/// path and the engine share one implementation.
#[inline(always)]
pub(super) fn seed_n2(r: &SeedResolver, b1: f64, b2: f64, d_last: f64) -> Option<i64> {
    r.resolve_pair_n2(b1, b2, d_last)
}
