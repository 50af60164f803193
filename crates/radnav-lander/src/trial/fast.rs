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
//! [`QUEUE`] values at a time in flat, branch-free loops ([`PfQueue`]), with the erfc
//! table index and the fixed-point value computed without float→int conversions
//! ([`int_bits`], [`floor_u63`]; exact on their ranges, the scalar functions outside).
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

/// 2⁵².
const TWO_52: f64 = 4_503_599_627_370_496.0;
/// 2⁵¹.
const TWO_51: f64 = 2_251_799_813_685_248.0;
/// 2⁶³.
const TWO_63: f64 = 9_223_372_036_854_775_808.0;

/// ⌊v⌋ as an integer for ½ ≤ v < 2⁶³ (`v as i64 as u64`), exactly, without a float→int
/// conversion (AVX2 has none for 64-bit integers): v = m·2^e with the 53-bit significand
/// m (the implicit bit set) and e = exponent − 1075 ∈ [−53, 10], so ⌊v⌋ = m·2^e for
/// e ≥ 0 and m >> −e for e < 0 — both (m·2¹¹) >> (11 − e), exactly (m·2¹¹ < 2⁶⁴, and
/// the right shift drops only bits below the point), a count in [1, 64] (64, i.e.
/// v < 1, gives 0): one variable shift, so the lanes' loop vectorises.
#[inline(always)]
fn floor_u63(v: f64) -> u64 {
    let bits = v.to_bits();
    let e = (bits >> 52) as i64 - 1075;
    let m = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
    (m << 11).checked_shr((11 - e) as u32).unwrap_or(0)
}

/// The integer value of an integral `v` ∈ [0, 2⁵²) without a float→int conversion: the
/// bits of v + 2⁵² are those of 2⁵² plus v.
#[inline(always)]
fn int_bits(v: f64) -> u64 {
    (v + TWO_52).to_bits() - TWO_52.to_bits()
}

/// Values (slot × lane) of the prediction queue.
const QUEUE: usize = 256;

/// The SPEC A.4 predictions of the common slots, deferred and evaluated [`QUEUE`] values
/// at a time in flat loops (structure of arrays: LLVM vectorises them), away from the
/// serial resolution chain; an integer sum, so when it is added does not matter. Per
/// value: the pair's M, σ_e² = σ1² + σ2² of the older and the newer residue, whether the lane
/// resolved (only those count); per slot: the counter (beam, pair index).
pub(super) struct PfQueue {
    m: [f64; QUEUE],
    se2: [f64; QUEUE],
    ok: [bool; QUEUE],
    target: [(usize, usize); QUEUE],
    n: usize,
    slots: usize,
    // scratch of `flush`
    x: [f64; QUEUE],
    t: [f64; QUEUE],
    idx: [u64; QUEUE],
    keep: [f64; QUEUE],
    fx: [u64; QUEUE],
}

impl PfQueue {
    fn new() -> Box<Self> {
        Box::new(Self {
            m: [0.0; QUEUE],
            se2: [0.0; QUEUE],
            ok: [false; QUEUE],
            target: [(0, 0); QUEUE],
            n: 0,
            slots: 0,
            x: [0.0; QUEUE],
            t: [0.0; QUEUE],
            idx: [0; QUEUE],
            keep: [0.0; QUEUE],
            fx: [0; QUEUE],
        })
    }

    /// Queue one slot's W values (flushing first when full).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn push<const W: usize>(
        &mut self,
        target: (usize, usize),
        m: f64,
        se2: &[f64; W],
        ok: &[bool; W],
        loc: &mut [LocalBeam],
        table: &[[f64; 4]],
    ) {
        if self.n + W > QUEUE {
            self.flush::<W>(loc, table);
        }
        let n = self.n;
        if let (Some(dm), Some(de), Some(dk)) = (
            self.m.get_mut(n..n + W),
            self.se2.get_mut(n..n + W),
            self.ok.get_mut(n..n + W),
        ) {
            dm.fill(m);
            de.copy_from_slice(se2);
            dk.copy_from_slice(ok);
            self.target[self.slots] = target;
            self.n += W;
            self.slots += 1;
        }
    }

    /// Evaluate the queued predictions, add them to `loc`, empty the queue:
    /// `fixed(pair_failure_probability(m, s1, s2) · P_SCALE)` per value (from the queued
    /// σ_e² = s1² + s2²), bit for bit
    /// (the erfc table's index and fraction and the fixed-point value without a
    /// float→int conversion: s = z·256 ∈ [0, 1664), [`floor_u63`] for the fixed values);
    /// a value off these ranges (|z| ≥ 6.5 where the cut-off does not apply, NaN, a
    /// fixed value at 2⁶³) sends the batch to the scalar functions.
    #[inline(never)]
    fn flush<const W: usize>(&mut self, loc: &mut [LocalBeam], table: &[[f64; 4]]) {
        simd::flush::<W>(self, loc, table);
    }

    #[inline(always)]
    pub(super) fn flush_generic<const W: usize>(
        &mut self,
        loc: &mut [LocalBeam],
        table: &[[f64; 4]],
    ) {
        let n = self.n.min(QUEUE);
        // Branch-free loops over f64 arrays (selects; the cut-off as a 0/1 factor; the
        // off-range test as a count) so that they vectorise; the gather apart.
        let mut off = 0u64;
        {
            let (m, se2) = (&self.m[..n], &self.se2[..n]);
            let (x, keep) = (&mut self.x[..n], &mut self.keep[..n]);
            let (t, idx) = (&mut self.t[..n], &mut self.idx[..n]);
            for i in 0..n {
                let se2 = se2[i];
                let zi = (se2 <= 0.0) | (m[i] * m[i] > Z2_CUT * se2);
                x[i] = m[i] / (2.0 * std::f64::consts::SQRT_2 * se2.sqrt());
                let z = x[i].abs();
                off += u64::from(!(zi | (z < ERFC_Z_MAX)));
                keep[i] = if zi { 0.0 } else { 1.0 };
                let si = if zi { 0.0 } else { z * ERFC_PER_UNIT };
                let fl = floor_nonneg(si);
                t[i] = si - fl;
                idx[i] = int_bits(fl);
            }
        }
        // (an empty table, never: the scalar functions then)
        off += u64::from(table.is_empty());
        if let (0, Some(last)) = (off, table.len().checked_sub(1)) {
            // each value's table row read in place; the index is inside the table when
            // off = 0, the clamp only spares a branch
            let idx = &self.idx[..n];
            let (x, t, keep) = (&self.x[..n], &self.t[..n], &self.keep[..n]);
            let ok = &self.ok[..n];
            let fx = &mut self.fx[..n];
            for i in 0..n {
                let ti = t[i];
                let ci = &table[(idx[i] as usize).min(last)];
                let v = ((ci[3] * ti + ci[2]) * ti + ci[1]) * ti + ci[0];
                let v = if x[i] >= 0.0 { v } else { 2.0 - v };
                // the cut-off: pf = 0 exactly (v·0 may be −0: the same fixed value 0)
                let pf = v * keep[i];
                // (held to ½ rather than 0, for `floor_u63`: the same ⌊y⌋ = 0 below 1)
                let y = (pf * P_SCALE + 0.5).max(0.5);
                off += u64::from(y.is_nan() | (y >= TWO_63));
                // only the lanes that resolved count
                fx[i] = if ok[i] { floor_u63(y) } else { 0 };
            }
        }
        if off > 0 {
            for i in 0..n {
                self.fx[i] = if self.ok[i] {
                    fixed(pair_failure_probability_se2(self.m[i], self.se2[i]) * P_SCALE) as u64
                } else {
                    0
                };
            }
        }
        let slots = self.slots.min(QUEUE / W.max(1));
        for (chunk, &(b, p)) in self.fx[..slots * W]
            .chunks_exact(W)
            .zip(&self.target[..slots])
        {
            let sum: u128 = chunk.iter().map(|&v| u128::from(v)).sum();
            if let Some(pc) = loc.get_mut(b).and_then(|lb| lb.pairs.get_mut(p)) {
                pc.predicted_fx += sum;
            }
        }
        self.n = 0;
        self.slots = 0;
    }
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

/// Slots per truth block.
const BLOCK: usize = 32;

/// What the truth of a slot depends on besides the lane: the descent's common geometry.
struct BlockGeometry<'a> {
    traj: &'a crate::trajectory::Trajectory,
    normal: GroundVector,
    slot_s: f64,
    nb: usize,
    n_rot: usize,
    len: [f64; MAX_FREQS],
    inv_l: [f64; MAX_FREQS],
}

/// The slots' truth, noise and residues, computed [`BLOCK`] slots ahead of the decisions
/// (they do not depend on them): per slot the altitude and the height above the plane,
/// per slot and lane the normal draw ξ and, on the slot's rotation frequency, the
/// scalar path's D, σ, B and (D + σξ − B)/L, in its operation order. A lane already
/// on f4 recomputes its values from D and ξ in the slot loop.
struct TruthBlock<const W: usize> {
    start: u64,
    end: u64,
    alt: [f64; BLOCK],
    h: [f64; BLOCK],
    beam: [usize; BLOCK],
    freq: [usize; BLOCK],
    xi: [[f64; W]; BLOCK],
    dtrue: [[f64; W]; BLOCK],
    sigma: [[f64; W]; BLOCK],
    bres: [[f64; W]; BLOCK],
    ntf: [[f64; W]; BLOCK],
    /// The resolution's checks when it is right, computed ahead (valid where `right_ok`):
    /// the true integer n (`same_integer(n, ntf)` ⇔ n = `n_true`), the range n·L + B and
    /// `fixed(e²·SQ_SCALE)` of its error e = n·L + B − D, as the slot loop computes them.
    n_true: [[i64; W]; BLOCK],
    range_right: [[f64; W]; BLOCK],
    sq_right: [[u64; W]; BLOCK],
    /// Per slot: the sum of `sq_right` over the lanes (each < 2⁵¹ where `right_ok`).
    sq_sum: [u64; BLOCK],
    /// Per slot: the three above are exact for every lane (|ntf| + ½ < 2⁵¹ and the fixed
    /// value's argument below 2⁵¹; otherwise the slot loop computes them itself).
    right_ok: [bool; BLOCK],
}

impl<const W: usize> TruthBlock<W> {
    fn new() -> Box<Self> {
        Box::new(Self {
            start: 0,
            end: 0,
            alt: [0.0; BLOCK],
            h: [0.0; BLOCK],
            beam: [0; BLOCK],
            freq: [0; BLOCK],
            xi: [[0.0; W]; BLOCK],
            dtrue: [[0.0; W]; BLOCK],
            sigma: [[0.0; W]; BLOCK],
            bres: [[0.0; W]; BLOCK],
            ntf: [[0.0; W]; BLOCK],
            n_true: [[0; W]; BLOCK],
            range_right: [[0.0; W]; BLOCK],
            sq_right: [[0; W]; BLOCK],
            sq_sum: [0; BLOCK],
            right_ok: [false; BLOCK],
        })
    }

    /// Compute slots `k0..min(k0 + BLOCK, n_slots)`, drawing each lane's normals in slot
    /// order (one per slot, as the scalar path), on the rotation frequency of each slot,
    /// or on `final_f` for every slot (every lane has switched to it). Inlined into the
    /// slot loop, so that the AVX2 loop's copy computes [`Self::arith`] with AVX2.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn fill(
        &mut self,
        k0: u64,
        n_slots: u64,
        rng: &mut StreamLanes<W>,
        f_mean: &[[f64; W]; MAX_BEAMS],
        geo: &BlockGeometry<'_>,
        sigma_of: impl Fn(f64, f64) -> f64 + Copy,
        final_f: Option<usize>,
    ) {
        let n = (n_slots - k0).min(BLOCK as u64) as usize;
        self.start = k0;
        self.end = k0 + n as u64;
        let (nb, n_rot) = (geo.nb.max(1), geo.n_rot.max(1));
        // slot k is beam k mod nb of cycle k / nb, on rotation frequency cycle mod n_rot
        let mut b = (k0 % nb as u64) as usize;
        let mut rot = ((k0 / nb as u64) % n_rot as u64) as usize;
        for j in 0..n {
            let k = k0 + j as u64;
            let t = k as f64 * geo.slot_s;
            let pos = geo.traj.state(t).position_m;
            self.alt[j] = pos.x();
            self.h[j] = geo.normal.dot(pos);
            self.beam[j] = b;
            self.freq[j] = final_f.unwrap_or(rot);
            b += 1;
            if b == nb {
                b = 0;
                rot = if rot + 1 == n_rot { 0 } else { rot + 1 };
            }
        }
        // each lane's normals in slot order, one per slot (as the scalar path)
        rng.fill_normals(&mut self.xi[..n]);
        self.arith(n, f_mean, geo, sigma_of);
    }

    /// D = h·f_b, σ, D + σξ, B = wrap(D + σξ), (D + σξ − B)/L for the first `n` slots, as
    /// `wrap_fast` (⌊x/L⌋ by the rounding trick; a value with |x/L| ≥ 2⁵¹ or NaN
    /// recomputed by `wrap_fast` itself).
    #[inline(always)]
    fn arith(
        &mut self,
        n: usize,
        f_mean: &[[f64; W]; MAX_BEAMS],
        geo: &BlockGeometry<'_>,
        sigma_of: impl Fn(f64, f64) -> f64 + Copy,
    ) {
        for j in 0..n {
            let h = self.h[j];
            let fm = &f_mean[self.beam[j] % MAX_BEAMS];
            let f = self.freq[j] % MAX_FREQS;
            let (l, il) = (geo.len[f], geo.inv_l[f]);
            let mut d = [0.0; W];
            let mut sg = [0.0; W];
            for w in 0..W {
                d[w] = plane_range(h, fm[w]);
                sg[w] = sigma_of(d[w], l);
            }
            let (bres, ntf) = measure::<W>(&d, &sg, &self.xi[j], l, il);
            self.dtrue[j] = d;
            self.sigma[j] = sg;
            self.bres[j] = bres;
            self.ntf[j] = ntf;
        }
        // The right resolution's values ([`same_integer`]'s n, its range, the fixed
        // squared error of `count_resolution`), branch-free: n = ±⌊|v| + ½⌋ (− when v < 0)
        // and the fixed value ⌊y⌋, y = e²·SQ_SCALE + ½ (`fixed` truncates y > 0), both
        // exact below 2⁵¹ (a slot with a larger value is left to the slot loop).
        for j in 0..n {
            let l = geo.len[self.freq[j] % MAX_FREQS];
            let mut bad = false;
            let mut sq_sum = 0u64;
            for w in 0..W {
                let v = self.ntf[j][w];
                let a = v.abs() + 0.5;
                let fl = floor_nonneg(a);
                let nf = if v < 0.0 { -fl } else { fl };
                self.n_true[j][w] = rint_to_int(nf);
                let range = nf * l + self.bres[j][w];
                self.range_right[j][w] = range;
                let e = range - self.dtrue[j][w];
                let y = e * e * SQ_SCALE + 0.5;
                let sq = int_bits(floor_nonneg(y));
                self.sq_right[j][w] = sq;
                sq_sum = sq_sum.wrapping_add(sq);
                // (NaN fails both tests)
                bad |= !((a < TWO_51) & (y < TWO_51));
            }
            self.right_ok[j] = !bad;
            self.sq_sum[j] = sq_sum;
        }
    }
}

impl Trial {
    /// The per-beam pattern factors g_b of run `run`, when the fast path applies (plane
    /// terrain, no dropout, every direction hits the plane).
    pub(super) fn fast_setup(&self, seed: u64, run: u64) -> Result<Option<FastGeom>, TrialError> {
        let p = self.descent.params();
        let Some(n) = self.plane_normal else {
            return Ok(None);
        };
        if self.method == TrialMethod::Ml || p.noise.dropout_probability > 0.0 {
            return Ok(None);
        }
        let dirs = BeamDirections::draw(p, self.descent.trajectory().attitude(), seed, run)?;
        let mut g = FastGeom {
            f_mean: [0.0; MAX_BEAMS],
        };
        for (b, fm) in g.f_mean.iter_mut().enumerate().take(self.n_beams) {
            match dirs.plane(b, n) {
                Some(pb) if pb.all_return => *fm = pb.f_mean,
                _ => return Ok(None),
            }
        }
        Ok(Some(g))
    }

    /// The common geometry of the lanes' truth blocks.
    fn block_geometry(&self) -> BlockGeometry<'_> {
        let d = &self.descent;
        let sch = d.schedule();
        let mut len = [0.0; MAX_FREQS];
        let mut inv_l = [0.0; MAX_FREQS];
        for fi in 0..sch.n_freqs().min(MAX_FREQS) {
            len[fi] = sch.half_wavelength_m(fi);
            inv_l[fi] = 1.0 / len[fi];
        }
        BlockGeometry {
            traj: d.trajectory(),
            normal: self
                .plane_normal
                .unwrap_or(GroundVector::new(1.0, 0.0, 0.0)),
            slot_s: sch.slot_s(),
            nb: self.n_beams,
            n_rot: self.n_rotation,
            len,
            inv_l,
        }
    }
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

impl Trial {
    /// Fly descents `runs`, adding to `acc`: the fast-path descents in lock-step groups
    /// of [`LANES`] (module docs), a remainder of fewer than [`LANES`] as groups of eight
    /// and of four (if there are as many) and the rest one at a time (W = 1), the others by
    /// the general engine. The counts are those of
    /// `fly` on each run (integer sums: the grouping does not change them).
    pub fn fly_batch(
        &self,
        seed: u64,
        runs: Range<u64>,
        acc: &mut TrialCounts,
    ) -> Result<(), TrialError> {
        let mut group: Vec<(u64, FastGeom)> = Vec::with_capacity(LANES);
        for run in runs {
            match self.fast_setup(seed, run)? {
                Some(g) => {
                    group.push((run, g));
                    if group.len() == LANES {
                        let r: [u64; LANES] = std::array::from_fn(|w| group[w].0);
                        let g: [FastGeom; LANES] = std::array::from_fn(|w| group[w].1);
                        self.fly_lanes(seed, &r, &g, acc, &mut ())?;
                        group.clear();
                    }
                }
                None => self.fly_general(seed, run, acc)?,
            }
        }
        // the remainder: eight, then four in lock step if there are, the rest one by one
        let mut rest = &group[..];
        if rest.len() >= 8 {
            let r: [u64; 8] = std::array::from_fn(|w| rest[w].0);
            let g: [FastGeom; 8] = std::array::from_fn(|w| rest[w].1);
            self.fly_lanes(seed, &r, &g, acc, &mut ())?;
            rest = &rest[8..];
        }
        if rest.len() >= 4 {
            let r: [u64; 4] = std::array::from_fn(|w| rest[w].0);
            let g: [FastGeom; 4] = std::array::from_fn(|w| rest[w].1);
            self.fly_lanes(seed, &r, &g, acc, &mut ())?;
            rest = &rest[4..];
        }
        for (run, g) in rest {
            self.fly_lanes::<1, _>(seed, &[*run], &[*g], acc, &mut ())?;
        }
        Ok(())
    }

    /// W fast-path descents `runs` (geometry `g` from `fast_setup`) in lock step, adding
    /// to `acc`. See the module docs.
    pub(super) fn fly_lanes<const W: usize, O: SlotObserver>(
        &self,
        seed: u64,
        runs: &[u64; W],
        g: &[FastGeom; W],
        acc: &mut TrialCounts,
        obs: &mut O,
    ) -> Result<(), TrialError> {
        simd::lanes(self, seed, runs, g, acc, obs)
    }

    /// The kernel for the scenario's noise model (`Relative`, the presets', inlined as
    /// σ = σ_rel·D).
    #[inline(always)]
    pub(super) fn lanes_noise<const W: usize, O: SlotObserver>(
        &self,
        seed: u64,
        runs: &[u64; W],
        g: &[FastGeom; W],
        acc: &mut TrialCounts,
        noise: crate::noise::RangeNoise,
        obs: &mut O,
    ) -> Result<(), TrialError> {
        match noise {
            crate::noise::RangeNoise::Relative { sigma_rel } => {
                self.lanes_inner(seed, runs, g, acc, move |d, _| sigma_rel * d, obs)
            }
            _ => self.lanes_inner(seed, runs, g, acc, move |d, l| noise.sigma_m(d, l), obs),
        }
    }

    #[inline(always)]
    fn lanes_inner<const W: usize, O: SlotObserver>(
        &self,
        seed: u64,
        runs: &[u64; W],
        g: &[FastGeom; W],
        acc: &mut TrialCounts,
        sigma_of: impl Fn(f64, f64) -> f64 + Copy,
        obs: &mut O,
    ) -> Result<(), TrialError> {
        let seq = self.descent.sequence();
        let streams: [Stream; W] =
            std::array::from_fn(|w| Stream::new(seed, runs[w], StreamId::RANGE_NOISE));
        let mut body = LaneSlots {
            trial: self,
            n_slots: seq.n_slots,
            final_f: seq.final_f,
            ff: seq.final_f.unwrap_or(kernel::NONE),
            rng: StreamLanes::new(&streams),
            // the pattern factors, lanes innermost
            f_mean: std::array::from_fn(|b| std::array::from_fn(|w| g[w].f_mean[b])),
            last_sigma: [[0.0; W]; MAX_BEAMS],
            loc: vec![LocalBeam::default(); seq.nb],
            table: erfc_table(),
            queue: PfQueue::new(),
            geo: self.block_geometry(),
            blk: TruthBlock::<W>::new(),
            sigma_of,
            obs,
        };
        let mut tracks = Tracks::<W>::new(&self.descent.start_ranges());
        let sw = kernel::fly(&seq, &mut tracks, &mut body)?;
        body.finish(acc, &sw);
        Ok(())
    }
}

/// A slot's values per lane on the lane's frequency: the true range D, σ, the residue B
/// and (D + σξ − B)/L.
struct Meas<const W: usize> {
    dtrue: [f64; W],
    sigma: [f64; W],
    bres: [f64; W],
    ntf: [f64; W],
}

/// The trial's side of [`kernel::fly`] for W lanes: the truth blocks, the lanes'
/// decisions (the common cases branch-free across the lanes, any divergence lane by lane
/// through [`kernel::resolve_lanes`]) and the counters.
struct LaneSlots<'a, const W: usize, F, O> {
    trial: &'a Trial,
    n_slots: u64,
    /// The final frequency (f4), and its index or [`kernel::NONE`].
    final_f: Option<usize>,
    ff: usize,
    rng: StreamLanes<W>,
    f_mean: [[f64; W]; MAX_BEAMS],
    /// Per beam: σ of the latest residue's noise (the pair prediction's σ1).
    last_sigma: [[f64; W]; MAX_BEAMS],
    loc: Vec<LocalBeam>,
    table: &'static [[f64; 4]],
    queue: Box<PfQueue>,
    geo: BlockGeometry<'a>,
    blk: Box<TruthBlock<W>>,
    sigma_of: F,
    obs: &'a mut O,
}

impl<const W: usize, F: Fn(f64, f64) -> f64 + Copy, O: SlotObserver> SlotBody<W>
    for LaneSlots<'_, W, F, O>
{
    type Error = TrialError;

    /// The slot's truth from the block (filled [`BLOCK`] slots ahead), then the first
    /// case that applies: every lane on f4 on its prediction, every lane on the same
    /// rotation pair, or lane by lane.
    #[inline(always)]
    fn slot(&mut self, s: &Slot<W>, tr: &mut Tracks<W>) -> Result<(), TrialError> {
        let (k, b) = (s.k, s.beam);
        let (final_f, ff) = (self.final_f, self.ff);
        if k >= self.blk.end {
            // every lane on f4 (switches are never undone): the block on f4
            let on_final = final_f.filter(|&f| s.freq_all == f);
            let (rng, f_mean, geo) = (&mut self.rng, &self.f_mean, &self.geo);
            self.blk
                .fill(k, self.n_slots, rng, f_mean, geo, self.sigma_of, on_final);
        }
        let j = (k - self.blk.start) as usize;
        if self.blk.h[j] <= 0.0 {
            // below the plane: a miss for every direction (as the engine)
            if O::ACTIVE {
                for w in 0..W {
                    self.obs.slot(k, w, None);
                }
            }
            return Ok(());
        }
        let m = self.measurement(j, &s.freq);
        let band = band_index(self.blk.alt[j]);
        let bc = &mut self.loc[b];
        bc.measurements += W as u64;
        bc.bands[band].measurements += W as u64;
        if self.blk.freq[j] == ff
            && self.blk.right_ok[j]
            && s.freq_all == ff
            && self.slot_on_final(k, j, b, band, &m, tr)
        {
            return Ok(());
        }
        if let Some(Pairing::Pair { older }) = tr.common_pairing(b, s.freq_all, final_f) {
            return self.slot_common_pair(k, j, (b, band), (older, s.freq_all), &m, tr);
        }
        self.slot_per_lane(k, (b, band), &s.freq, &m, tr)
    }

    #[inline(always)]
    fn cycle_end(
        &mut self,
        _last: &Slot<W>,
        _sw: &Switches<W>,
        _tracks: &Tracks<W>,
    ) -> Result<(), TrialError> {
        Ok(())
    }
}

impl<const W: usize, F: Fn(f64, f64) -> f64 + Copy, O: SlotObserver> LaneSlots<'_, W, F, O> {
    /// Slot `j` of the block on each lane's frequency `fw`: the block's values, a lane
    /// past its switch to f4 in a block on the rotation frequency recomputed from D and ξ.
    #[inline(always)]
    fn measurement(&self, j: usize, fw: &[usize; W]) -> Meas<W> {
        let blk = &self.blk;
        let mut m = Meas {
            dtrue: blk.dtrue[j],
            sigma: blk.sigma[j],
            bres: blk.bres[j],
            ntf: blk.ntf[j],
        };
        let fb = blk.freq[j];
        let mut other = false;
        for w in 0..W {
            other |= fw[w] != fb;
        }
        if other {
            for w in 0..W {
                if fw[w] != fb {
                    let (l, il) = (self.geo.len[fw[w]], self.geo.inv_l[fw[w]]);
                    m.sigma[w] = (self.sigma_of)(m.dtrue[w], l);
                    let ([b], [n]) =
                        measure::<1>(&[m.dtrue[w]], &[m.sigma[w]], &[blk.xi[j][w]], l, il);
                    m.bres[w] = b;
                    m.ntf[w] = n;
                }
            }
        }
        m
    }

    /// Every lane on f4, in a block on f4 whose right resolutions it checked: each
    /// resolves on its prediction (`prediction_n_small`, `on_prediction`'s route),
    /// branch-free. Returns false (nothing done) when |v| + ½ ≥ 2⁵¹ or NaN in a lane.
    #[inline(always)]
    fn slot_on_final(
        &mut self,
        k: u64,
        j: usize,
        b: usize,
        band: usize,
        m: &Meas<W>,
        tr: &mut Tracks<W>,
    ) -> bool {
        let blk = &self.blk;
        let ff = self.ff % MAX_FREQS;
        let l = self.geo.len[ff];
        let nt = &blk.n_true[j];
        let mut n = [0i64; W];
        let (mut exact, mut all_right) = (true, true);
        for w in 0..W {
            let (nw, ok) = prediction_n_small(tr.d_last[b][w], m.bres[w], l);
            n[w] = nw;
            exact &= ok;
            all_right &= nw == nt[w];
        }
        if !exact {
            return false;
        }
        if O::ACTIVE {
            for w in 0..W {
                self.obs.slot(k, w, Some(n[w]));
            }
        }
        let bc = &mut self.loc[b];
        let idx = self.trial.pair_idx[ff][ff];
        if all_right {
            let pc = &mut bc.pairs[idx];
            pc.measurements += W as u64;
            let bd = &mut bc.bands[band];
            bd.resolved_ok += W as u64;
            bd.sq_error_fx += u128::from(blk.sq_sum[j]);
            tr.resolved_right(b, &blk.range_right[j]);
        } else {
            for w in 0..W {
                let range = n[w] as f64 * l + m.bres[w];
                let wrong = n[w] != nt[w];
                count_resolution(
                    &mut bc.pairs[idx],
                    &mut bc.bands[band],
                    &mut bc.resolution_errors,
                    wrong,
                    0.0,
                    range - m.dtrue[w],
                );
                tr.resolved(b, w, range, wrong);
            }
        }
        tr.residues_on(b, ff, &m.bres);
        self.last_sigma[b] = m.sigma;
        true
    }

    /// Every lane resolving the same rotation pair (older `fo`, newer `f`): the n2 of
    /// the lanes at once ([`Self::pair_n2`]), their counts ([`Self::count_pair`]), the
    /// SPEC A.4 predictions queued ([`PfQueue`]).
    #[inline(always)]
    fn slot_common_pair(
        &mut self,
        k: u64,
        j: usize,
        (b, band): (usize, usize),
        (fo, f): (usize, usize),
        m: &Meas<W>,
        tr: &mut Tracks<W>,
    ) -> Result<(), TrialError> {
        let t = self.trial;
        let idx = t.pair_idx[fo][f];
        let missing = || SimError::param(Param::Resolver, "missing pair resolver");
        let fp = t.fast[fo][f].as_ref().ok_or_else(missing)?;
        // n2 per lane, and whether the lane resolved (the seed may fail): filled in
        // place (a returned array costs copies in the slot loop)
        let mut n2 = [0i64; W];
        let mut res = [true; W];
        let all_res = self
            .pair_n2(
                fp,
                &tr.last_b[b],
                &m.bres,
                &tr.d_last[b],
                (&mut n2, &mut res),
            )
            .ok_or_else(missing)?;
        if O::ACTIVE {
            for w in 0..W {
                self.obs.slot(k, w, res[w].then_some(n2[w]));
            }
        }
        self.count_pair(
            j,
            (b, band, idx),
            self.geo.len[f],
            (&n2, &res, all_res),
            m,
            tr,
        );
        if idx < t.n_rotation {
            let mm = t.step_m[fo][f];
            // a slot whose every value is cut off (z > 6.5: `flush`'s test on the same
            // σ_e², so exactly its zeros) adds nothing: not queued
            let mut all_cut = true;
            let mut se2 = [0.0f64; W];
            for w in 0..W {
                let (s1, s2) = (self.last_sigma[b][w], m.sigma[w]);
                se2[w] = s1 * s1 + s2 * s2;
                all_cut &= (se2[w] <= 0.0) | (mm * mm > Z2_CUT * se2[w]);
            }
            if !all_cut {
                self.queue
                    .push((b, idx), mm, &se2, &res, &mut self.loc, self.table);
            }
        }
        tr.residues_on(b, f, &m.bres);
        self.last_sigma[b] = m.sigma;
        Ok(())
    }

    /// The pair decision of every lane by the trial's method on the pair `fp`, from the
    /// older residues `b1`, the new ones `b2` and D_last: n2 per lane and whether the
    /// lane resolved (the seed's scan may fail) into `n2` and `res` (`res` all true on
    /// entry); returns whether every lane did (`None`: the pair has no resolver of the
    /// method). The seed's bucket lookup and the CRT table over the lanes, their misses
    /// by the scalar routes.
    #[inline(always)]
    fn pair_n2(
        &self,
        fp: &FastPair,
        b1: &[f64; W],
        b2: &[f64; W],
        d_last: &[f64; W],
        (n2, res): (&mut [i64; W], &mut [bool; W]),
    ) -> Option<bool> {
        let mut all_res = true;
        match (self.trial.method, &fp.seed, &fp.crt) {
            (TrialMethod::Seed, Some(seed), _) => {
                let seed = seed.get();
                let miss = match seed.bucket_rows() {
                    Some(rows) => seed_lanes(rows, b1, b2, d_last, n2),
                    None => u64::MAX,
                };
                if miss != 0 {
                    for w in 0..W {
                        if miss >> (w % 64) & 1 != 0 {
                            match seed_n2(seed, b1[w], b2[w], d_last[w]) {
                                Some(n) => n2[w] = n,
                                None => {
                                    res[w] = false;
                                    all_res = false;
                                }
                            }
                        }
                    }
                }
            }
            (TrialMethod::Crt | TrialMethod::Ml, _, Some(crt)) => {
                let miss = crt_lanes(crt, b1, b2, n2);
                if miss != 0 {
                    for w in 0..W {
                        if miss >> (w % 64) & 1 != 0 {
                            n2[w] = crt.solve_n2(b1[w], b2[w]);
                        }
                    }
                }
            }
            _ => return None,
        }
        Some(all_res)
    }

    /// Count the pair resolutions `n2` (of the lanes `res`) of slot `j` on beam `b`,
    /// band `band`, pair counter `idx`, half-wavelength `l`, and take them into the
    /// beam's [`Tracks`]: the lanes' counts summed in registers, then added once
    /// (integer sums: the same totals as lane by lane); the right resolution's values
    /// from the truth block where it checked them.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn count_pair(
        &mut self,
        j: usize,
        (b, band, idx): (usize, usize, usize),
        l: f64,
        (n2, res, all_res): (&[i64; W], &[bool; W], bool),
        m: &Meas<W>,
        tr: &mut Tracks<W>,
    ) {
        let blk = &self.blk;
        let (mut n_res, mut n_err, mut n_ok) = (0u64, 0u64, 0u64);
        let mut sq_sum = 0u128;
        let nt = &blk.n_true[j];
        // every lane resolved and right (the common slot): no per-lane select
        let mut all_right = all_res & blk.right_ok[j];
        for w in 0..W {
            all_right &= n2[w] == nt[w];
        }
        if all_right {
            n_res = W as u64;
            n_ok = W as u64;
            sq_sum = u128::from(blk.sq_sum[j]);
            tr.resolved_right(b, &blk.range_right[j]);
        } else if blk.right_ok[j] {
            // branch-free over the lanes; each fixed value < 2⁵¹, so eight sum in a u64
            let sq = &blk.sq_right[j];
            let (mut sq64, mut any_wrong) = (0u64, false);
            let mut wrong = [false; W];
            for w in 0..W {
                let r = res[w];
                wrong[w] = n2[w] != nt[w];
                let (rw, rr_ok) = (r & wrong[w], r & !wrong[w]);
                n_res += u64::from(r);
                n_err += u64::from(rw);
                sq64 += if rr_ok { sq[w] } else { 0 };
                any_wrong |= rw;
            }
            tr.resolved_lanes(b, res, &blk.range_right[j], &wrong);
            if any_wrong {
                // a wrong range is n·L + B with the resolver's n
                for w in 0..W {
                    if res[w] && wrong[w] {
                        tr.resolved(b, w, n2[w] as f64 * l + m.bres[w], true);
                    }
                }
            }
            sq_sum = u128::from(sq64);
            n_ok = n_res - n_err;
        } else {
            for w in 0..W {
                if !res[w] {
                    continue;
                }
                let range = n2[w] as f64 * l + m.bres[w];
                let wrong = !same_integer(n2[w], m.ntf[w]);
                n_res += 1;
                if wrong {
                    n_err += 1;
                } else {
                    let e = range - m.dtrue[w];
                    n_ok += 1;
                    sq_sum += fixed(e * e * SQ_SCALE);
                }
                tr.resolved(b, w, range, wrong);
            }
        }
        let bc = &mut self.loc[b];
        bc.failed += W as u64 - n_res;
        bc.resolution_errors += n_err;
        let pc = &mut bc.pairs[idx];
        pc.measurements += n_res;
        pc.errors += n_err;
        let bd = &mut bc.bands[band];
        bd.errors += n_err;
        bd.resolved_ok += n_ok;
        bd.sq_error_fx += sq_sum;
    }

    /// The lanes differ (frequencies or pairings): lane by lane through
    /// [`kernel::resolve_lanes`], as the scalar path.
    #[inline(always)]
    fn slot_per_lane(
        &mut self,
        k: u64,
        (b, band): (usize, usize),
        fw: &[usize; W],
        m: &Meas<W>,
        tr: &mut Tracks<W>,
    ) -> Result<(), TrialError> {
        let n_true: [i64; W] = std::array::from_fn(|w| round_fast(m.ntf[w]));
        let mut dec = LaneDecider {
            trial: self.trial,
            len: &self.geo.len,
            sigma_old: &self.last_sigma[b],
            m,
            bc: &mut self.loc[b],
            band,
            k,
            obs: &mut *self.obs,
        };
        let final_f = self.final_f;
        kernel::resolve_lanes(tr, b, fw, &m.bres, &n_true, final_f, false, &mut dec)?;
        self.last_sigma[b] = m.sigma;
        Ok(())
    }

    /// Add the group's counts to `acc`: the queued predictions, every beam's counters,
    /// the descents and their switches `sw`.
    fn finish(mut self, acc: &mut TrialCounts, sw: &Switches<W>) {
        self.queue.flush::<W>(&mut self.loc, self.table);
        for (bc, lb) in acc.beams.iter_mut().zip(&self.loc) {
            bc.add_parts(
                [
                    lb.measurements,
                    lb.resolution_errors,
                    lb.first,
                    lb.failed,
                    0,
                ],
                &lb.pairs,
                &lb.bands,
            );
        }
        acc.descents += W as u64;
        for w in 0..W {
            if sw.cycle[w] != u64::MAX {
                acc.switches += 1;
                if sw.early[w] {
                    acc.premature_f4_switches += 1;
                }
            }
        }
    }
}

/// One lane's resolution on the fast path (the lanes' per-lane code and the scalar
/// path): on its prediction from D_last, a beam's first slot not at all (counted in
/// `first`), otherwise the pair (older frequency, this one) by the trial's method, the
/// seed's scan possibly failing (counted in `failed`); each resolution counted against
/// the slot's true integer and range, with the SPEC A.4 pair prediction (0 on the
/// prediction route and for a pair outside the rotation, which the formula is not
/// summed over).
struct LaneDecider<'a, const W: usize, O> {
    trial: &'a Trial,
    len: &'a [f64; MAX_FREQS],
    /// σ of the beam's latest residue per lane.
    sigma_old: &'a [f64; W],
    m: &'a Meas<W>,
    bc: &'a mut LocalBeam,
    band: usize,
    k: u64,
    obs: &'a mut O,
}

impl<const W: usize, O: SlotObserver> Decider for LaneDecider<'_, W, O> {
    /// The SPEC A.4 pair prediction P_fail.
    type Extra = f64;
    type Error = TrialError;

    #[inline(always)]
    fn decide(
        &mut self,
        s: &LaneSlot,
        pairing: Pairing,
    ) -> Result<Option<Decided<f64>>, TrialError> {
        let (w, f) = (s.lane, s.f);
        let l = self.len[f];
        let decided = |range, n, with, pf| Decided {
            range,
            n,
            with,
            held: false,
            extra: pf,
        };
        let fo = match pairing {
            Pairing::Prediction { with } => {
                let (r, n) = on_prediction(s.d_last, s.bres, l);
                return Ok(Some(decided(r, n, with, 0.0)));
            }
            Pairing::First => {
                self.bc.first += 1;
                return Ok(None);
            }
            Pairing::Pair { older } => older,
            Pairing::Joint => {
                return Err(
                    SimError::param(Param::Resolver, "the fast path pairs two frequencies").into(),
                )
            }
        };
        let t = self.trial;
        let missing = || SimError::param(Param::Resolver, "missing pair resolver");
        let fp = t.fast[fo][f].as_ref().ok_or_else(missing)?;
        let pf = if t.pair_idx[fo][f] < t.n_rotation {
            pair_failure_probability(t.step_m[fo][f], self.sigma_old[w], self.m.sigma[w])
        } else {
            0.0
        };
        let n2 = match t.method {
            TrialMethod::Seed => {
                let seed = fp.seed.as_ref().map(LazySeed::get).ok_or_else(missing)?;
                seed_n2(seed, s.b_old, s.bres, s.d_last)
            }
            TrialMethod::Crt | TrialMethod::Ml => {
                let crt = fp.crt.as_ref().ok_or_else(missing)?;
                Some(crt.solve_n2(s.b_old, s.bres))
            }
        };
        Ok(match n2 {
            Some(n2) => Some(decided(n2 as f64 * l + s.bres, n2, fo, pf)),
            None => {
                self.bc.failed += 1;
                None
            }
        })
    }

    #[inline(always)]
    fn record(&mut self, s: &LaneSlot, r: Option<&Decided<f64>>, wrong: bool) {
        if O::ACTIVE {
            self.obs.slot(self.k, s.lane, r.map(|r| r.n));
        }
        if let Some(r) = r {
            let bc = &mut *self.bc;
            count_resolution(
                &mut bc.pairs[self.trial.pair_idx[r.with][s.f]],
                &mut bc.bands[self.band],
                &mut bc.resolution_errors,
                wrong,
                r.extra,
                r.range - self.m.dtrue[s.lane],
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::paper;
    use super::*;
    use crate::noise::RangeNoise;
    use crate::trial::{pair_failure_probability, TrialSetup};

    fn trial(method: TrialMethod, sigma: f64, rate: f64) -> Trial {
        Trial::new(TrialSetup {
            params: paper(sigma, rate),
            method,
        })
        .unwrap()
    }

    /// W descents in lock step count exactly what the kernel at W = 1 counts on each,
    /// and that is what the general engine counts (every counter: fixed-point sums,
    /// premature switches), on runs whose switches to f4 come at different cycles.
    fn lanes_equal_scalar<const W: usize>(t: &Trial, seed: u64, first_run: u64) -> TrialCounts {
        let runs: [u64; W] = std::array::from_fn(|w| first_run + w as u64);
        let g: [FastGeom; W] =
            std::array::from_fn(|w| t.fast_setup(seed, runs[w]).unwrap().unwrap());
        let mut lanes = t.empty_counts();
        t.fly_lanes(seed, &runs, &g, &mut lanes, &mut ()).unwrap();
        let mut scalar = t.empty_counts();
        for (r, gr) in runs.iter().zip(&g) {
            t.fly_lanes::<1, _>(seed, &[*r], &[*gr], &mut scalar, &mut ())
                .unwrap();
        }
        assert_eq!(lanes, scalar, "W {W} seed {seed} runs {runs:?}");
        let mut engine = t.empty_counts();
        for r in runs {
            t.fly_general(seed, r, &mut engine).unwrap();
        }
        assert_eq!(
            scalar, engine,
            "W 1 against the engine, seed {seed} runs {runs:?}"
        );
        lanes
    }

    #[test]
    fn lanes_match_the_scalar_fast_path() {
        let mut errors = 0;
        let mut premature = 0;
        for (method, sigma, rate) in [
            (TrialMethod::Seed, 0.06, 50.0),
            (TrialMethod::Crt, 0.06, 50.0),
            (TrialMethod::Seed, 0.01, 50.0),
            (TrialMethod::Crt, 0.03, 20.0),
            (TrialMethod::Seed, 0.15, 50.0),
            (TrialMethod::Crt, 0.15, 50.0),
        ] {
            let t = trial(method, sigma, rate);
            for seed in [5, 1234] {
                let c = lanes_equal_scalar::<4>(&t, seed, 3);
                errors += c.beams.iter().map(|b| b.resolution_errors).sum::<u64>();
                premature += c.premature_f4_switches;
                lanes_equal_scalar::<2>(&t, seed, 0);
                lanes_equal_scalar::<8>(&t, seed, 10);
                lanes_equal_scalar::<16>(&t, seed, 20);
            }
        }
        // A late switch range (3000 m, above the half-wavelengths): a wrong latest range
        // can then lie below it, so switches come early in some descents.
        for method in [TrialMethod::Seed, TrialMethod::Crt] {
            let mut params = paper(0.15, 50.0);
            params.schedule.switch_range_m = 3000.0;
            let t = Trial::new(TrialSetup { params, method }).unwrap();
            for seed in [2, 3] {
                premature += lanes_equal_scalar::<4>(&t, seed, 0).premature_f4_switches;
                premature += lanes_equal_scalar::<8>(&t, seed, 4).premature_f4_switches;
                premature += lanes_equal_scalar::<16>(&t, seed, 12).premature_f4_switches;
            }
        }
        assert!(errors > 0, "the test must see resolution errors");
        assert!(premature > 0, "the test must see premature switches");
    }

    /// The generic (SSE2) loops, which an AVX2 machine does not run, count the same.
    #[test]
    fn generic_loops_match_the_scalar_fast_path() {
        simd::FORCE_GENERIC.with(|c| c.set(true));
        for (method, sigma) in [(TrialMethod::Seed, 0.06), (TrialMethod::Crt, 0.06)] {
            let t = trial(method, sigma, 50.0);
            lanes_equal_scalar::<16>(&t, 21, 0);
            lanes_equal_scalar::<4>(&t, 22, 3);
        }
        let mut params = paper(0.01, 50.0);
        params.noise.range = RangeNoise::Snr {
            snr_db_at_reference: 20.0,
            reference_range_m: 1000.0,
        };
        let t = Trial::new(TrialSetup {
            params,
            method: TrialMethod::Seed,
        })
        .unwrap();
        lanes_equal_scalar::<8>(&t, 23, 0);
        simd::FORCE_GENERIC.with(|c| c.set(false));
    }

    /// Other noise models go through the general `sigma_m` (the SNR model's σ depends on
    /// the half-wavelength, i.e. on each lane's frequency).
    #[test]
    fn lanes_match_with_other_noise_models() {
        for range in [
            RangeNoise::Absolute { sigma_m: 60.0 },
            RangeNoise::Snr {
                snr_db_at_reference: 20.0,
                reference_range_m: 1000.0,
            },
        ] {
            for method in [TrialMethod::Seed, TrialMethod::Crt] {
                let mut params = paper(0.01, 50.0);
                params.noise.range = range;
                let t = Trial::new(TrialSetup { params, method }).unwrap();
                lanes_equal_scalar::<4>(&t, 77, 0);
            }
        }
    }

    /// The batch entry point equals one `fly` per run, for batch sizes that are and are
    /// not multiples of the lane count, and however the runs are split into batches.
    #[test]
    fn batch_equals_single_descents() {
        for (method, sigma) in [(TrialMethod::Seed, 0.05), (TrialMethod::Crt, 0.05)] {
            let t = trial(method, sigma, 50.0);
            for (seed, n) in [
                (0, 2 * LANES as u64 + 3),
                (9, LANES as u64 + 5),
                // a remainder of 13: a group of eight, one of four and one descent
                (7, LANES as u64 + 13),
                (31337, 2 * LANES as u64 + 3),
            ] {
                let mut single = t.empty_counts();
                for r in 0..n {
                    t.fly(seed, r, &mut single).unwrap();
                }
                let mut batch = t.empty_counts();
                t.fly_batch(seed, 0..n, &mut batch).unwrap();
                assert_eq!(batch, single, "{method:?} seed {seed}");
                let mut split = t.empty_counts();
                for r in [0..1, 1..6, 6..n] {
                    t.fly_batch(seed, r, &mut split).unwrap();
                }
                assert_eq!(split, single, "{method:?} seed {seed} split");
                assert_eq!(batch.descents, n);
            }
        }
    }

    /// The lane lookup against the resolver's own `resolve_pair_n2` for the three pairs
    /// of the printed schedule: random residues, residues on and next to bucket edges,
    /// D_last anywhere (and far outside [0, D̃]); AVX2 and generic loops.
    #[test]
    fn seed_lanes_equal_resolve_pair_n2() {
        use crate::ambiguity::seed::DEFAULT_BUCKETS;
        use crate::ambiguity::SeedResolver;
        let ls = [2438.0, 1829.0, 1463.0];
        let mut rng = Stream::new(5, 1, StreamId(79));
        for (a, c) in [(0, 1), (1, 2), (2, 0)] {
            let r = SeedResolver::new(ls[a], ls[c], 4, 7300.0, 0.05)
                .unwrap()
                .with_bucket_table(DEFAULT_BUCKETS);
            let cols = r.bucket_rows().unwrap();
            let w_m = 1.0 / cols.inv_w;
            let (mut hits, mut misses) = (0u64, 0u64);
            for avx2 in [true, false] {
                for _ in 0..20_000 {
                    let mut b1 = [0.0; 8];
                    let mut b2 = [0.0; 8];
                    let mut dl = [0.0; 8];
                    for w in 0..8 {
                        b1[w] = rng.uniform() * ls[a];
                        b2[w] = if w % 2 == 0 {
                            rng.uniform() * ls[c]
                        } else {
                            // near a bucket edge: c = B2 − B1 on an edge ± a few ulps
                            let e = (rng.uniform() * 1000.0).floor();
                            let cc = cols.c_mid0 + (e - 0.5) * w_m;
                            let x = b1[w] + cc + (rng.uniform() - 0.5) * 1e-9;
                            x.clamp(0.0, ls[c] * (1.0 - 1e-16))
                        };
                        dl[w] = (rng.uniform() * 1.2 - 0.1) * 7300.0;
                    }
                    let mut n2 = [0i64; 8];
                    let miss = simd::seed_lanes_as(avx2, cols, &b1, &b2, &dl, &mut n2);
                    for w in 0..8 {
                        if miss >> w & 1 == 0 {
                            hits += 1;
                            assert_eq!(
                                Some(n2[w]),
                                r.resolve_pair_n2(b1[w], b2[w], dl[w]),
                                "{a}{c} b1 {} b2 {} d_last {}",
                                b1[w],
                                b2[w],
                                dl[w]
                            );
                        } else {
                            misses += 1;
                        }
                    }
                }
            }
            assert!(
                hits > 200_000 && misses > 100,
                "{hits} hits, {misses} misses"
            );
        }
    }

    /// The lane CRT and `solve_n2` against `PairCrt::solve` for the three pairs: random
    /// residues and residue differences on and next to the rounding's half-integers
    /// (x = k + ½ and its neighbouring floats); AVX2 and generic loops.
    #[test]
    fn crt_lanes_equal_solve() {
        let ls = [2438.0, 1829.0, 1463.0];
        let mut rng = Stream::new(6, 1, StreamId(80));
        for (a, c) in [(0, 1), (1, 2), (2, 0)] {
            let crt = PairCrt::new(ls[a], ls[c]).unwrap();
            let m = crt.step_m();
            let mut halves = 0u64;
            for avx2 in [true, false] {
                for _ in 0..20_000 {
                    let mut b1 = [0.0; 8];
                    let mut b2 = [0.0; 8];
                    for w in 0..8 {
                        b1[w] = rng.uniform() * ls[a];
                        b2[w] = rng.uniform() * ls[c];
                        if w % 2 == 1 {
                            // B2 − B1 = (k + ½)·M, then one float either side
                            let k = (rng.uniform() * 8.0).floor() - 4.0;
                            let x = b1[w] + (k + 0.5) * m;
                            let steps = (rng.uniform() * 3.0).floor() as i32 - 1;
                            let mut y = x;
                            for _ in 0..steps.abs() {
                                y = if steps > 0 {
                                    y.next_up()
                                } else {
                                    y.next_down()
                                };
                            }
                            if (0.0..ls[c]).contains(&y) {
                                b2[w] = y;
                                let xr = (y - b1[w]) / m;
                                halves += u64::from((xr.abs().fract() - 0.5).abs() < 1e-12);
                            }
                        }
                    }
                    let mut n2 = [0i64; 8];
                    let miss = simd::crt_lanes_as(avx2, &crt, &b1, &b2, &mut n2);
                    for w in 0..8 {
                        let want = crt.solve(b1[w], b2[w]).1;
                        assert_eq!(crt.solve_n2(b1[w], b2[w]), want, "{} {}", b1[w], b2[w]);
                        if miss >> w & 1 == 0 {
                            assert_eq!(n2[w], want, "{a}{c} b1 {} b2 {}", b1[w], b2[w]);
                        }
                    }
                    assert_eq!(miss, 0, "residues in [0, L) stay inside the table");
                }
            }
            assert!(halves > 10_000, "{halves} differences at half-integers");
        }
        // off the table: NaN and huge differences go to the scalar route
        let crt = PairCrt::new(2438.0, 1829.0).unwrap();
        let mut n2 = [0i64; 2];
        let miss = crt_lanes(&crt, &[f64::NAN, 0.0], &[0.0, 1e20], &mut n2);
        assert_eq!(miss, 0b11);
        assert_eq!(crt.solve_n2(f64::NAN, 0.0), crt.solve(f64::NAN, 0.0).1);
        assert_eq!(crt.solve_n2(0.0, 1e20), crt.solve(0.0, 1e20).1);
    }

    /// The conversion helpers equal the conversions they replace, on random values over
    /// their ranges and on the edges (ties, powers of two, the ends of the ranges).
    #[test]
    fn conversion_helpers_are_exact() {
        const TWO_51: f64 = 2_251_799_813_685_248.0;
        let mut rng = Stream::new(3, 1, StreamId(77));
        let mut vals: Vec<f64> = vec![
            0.0,
            f64::from_bits(1),
            f64::MIN_POSITIVE,
            1e-300,
            0.5,
            1.0,
            1.5,
            2.5,
            0.499_999_999_999_999_94,
            4_503_599_627_370_495.5,
            TWO_51 - 0.5,
            TWO_51 - 1.0,
            TWO_52,
            TWO_52 + 1.0,
            4_294_967_295.5,
            4_294_967_296.0,
            TWO_63 - 1024.0,
        ];
        for i in 0..200_000i32 {
            let e = (i % 124) - 62;
            vals.push(rng.uniform() * 2f64.powi(e));
        }
        for &v in &vals {
            if v < TWO_51 {
                assert_eq!(floor_nonneg(v), v.floor(), "{v}");
            }
            if v < TWO_52 && v.fract() == 0.0 {
                assert_eq!(int_bits(v), v as u64, "{v}");
            }
            if (0.5..TWO_63).contains(&v) {
                assert_eq!(floor_u63(v), v as i64 as u64, "{v}");
            }
            // the fixed-point value as `fixed` computes it (`flush`'s y, held to ½)
            for v in [v, -v] {
                let y = (v + 0.5).max(0.5);
                if y < TWO_63 {
                    assert_eq!(u128::from(floor_u63(y)), fixed(v), "{v}");
                }
            }
        }
        // same_integer(n, v) ⇔ n == round_fast(v), near every integer and at the ties
        for n in -5i64..2000 {
            for d in [
                -0.5,
                -0.499_999_999_999,
                -0.25,
                0.0,
                0.25,
                0.499_999_999_999,
                0.5,
            ] {
                for v in [
                    n as f64 + d,
                    -(n as f64) + d,
                    (n as f64 + d) * 1.000_000_000_1,
                ] {
                    for m in [n - 1, n, n + 1, -n] {
                        assert_eq!(same_integer(m, v), m == round_fast(v), "{m} {v}");
                    }
                }
            }
        }
        assert_eq!(same_integer(0, f64::NAN), 0 == round_fast(f64::NAN));
        assert_eq!(same_integer(1, f64::NAN), 1 == round_fast(f64::NAN));
        assert_eq!(
            same_integer(3, f64::INFINITY),
            3 == round_fast(f64::INFINITY)
        );
    }

    /// The queued predictions, by the generic (SSE2) and the dispatched (AVX2 here)
    /// flush, equal the scalar functions' fixed-point sum, value by value: random σ over
    /// the regimes (cut-off, table, large probabilities), zeros, NaN and off-table values.
    #[test]
    fn flush_paths_agree() {
        const W: usize = 8;
        let table = erfc_table();
        let mut rng = Stream::new(8, 2, StreamId(78));
        for round in 0..40 {
            let mut q = [PfQueue::new(), PfQueue::new()];
            let mut want = vec![LocalBeam::default(); 2];
            let mut loc = [vec![LocalBeam::default(); 2], vec![LocalBeam::default(); 2]];
            for slot in 0..(QUEUE / W) {
                let m = [609.6, 365.8, 487.7][slot % 3];
                let scale = 10f64.powf(4.0 * rng.uniform() - 1.0);
                let mut s1: [f64; W] = std::array::from_fn(|_| scale * rng.uniform());
                let s2: [f64; W] = std::array::from_fn(|_| scale * rng.uniform());
                if slot == 5 {
                    s1[0] = 0.0;
                    s1[1] = if round % 2 == 0 { f64::NAN } else { 1e300 };
                }
                let ok: [bool; W] = std::array::from_fn(|_| rng.uniform() < 0.9);
                let target = (slot % 2, slot % 3);
                let mut sum = 0u128;
                for w in 0..W {
                    if ok[w] {
                        sum += fixed(pair_failure_probability(m, s1[w], s2[w]) * P_SCALE);
                    }
                }
                want[target.0].pairs[target.1].predicted_fx += sum;
                for (qi, li) in q.iter_mut().zip(loc.iter_mut()) {
                    let se2: [f64; W] = std::array::from_fn(|w| s1[w] * s1[w] + s2[w] * s2[w]);
                    qi.push(target, m, &se2, &ok, li, table);
                }
            }
            let [q0, q1] = &mut q;
            let [l0, l1] = &mut loc;
            q0.flush_generic::<W>(l0, table);
            q1.flush::<W>(l1, table);
            for b in 0..2 {
                for p in 0..3 {
                    let w = want[b].pairs[p].predicted_fx;
                    assert_eq!(l0[b].pairs[p].predicted_fx, w, "generic, round {round}");
                    assert_eq!(l1[b].pairs[p].predicted_fx, w, "dispatched, round {round}");
                }
            }
        }
    }

    /// Descents outside the fast path (dropout) go to the general engine.
    #[test]
    fn batch_falls_back_to_the_general_engine() {
        let mut params = paper(0.03, 50.0);
        params.noise.dropout_probability = 0.01;
        let t = Trial::new(TrialSetup {
            params,
            method: TrialMethod::Seed,
        })
        .unwrap();
        let mut single = t.empty_counts();
        for r in 0..5 {
            t.fly_general(4, r, &mut single).unwrap();
        }
        let mut batch = t.empty_counts();
        t.fly_batch(4, 0..5, &mut batch).unwrap();
        assert_eq!(batch, single);
    }
}
