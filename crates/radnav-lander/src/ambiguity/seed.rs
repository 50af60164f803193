//! The seed's scan over candidates (SPEC A.4 (a)), two frequencies.
//!
//! Half-wavelengths L1 (the older measurement) and L2 (the newer), residues B1, B2, an
//! integer k ≥ −1, a range bound D̃, a margin Δ ∈ (0, 1) and the previous range D_last:
//!
//! 1. x runs over 0..=x_max with x_max = k·⌊D̃/L1⌋ + ⌊D̃/L2⌋ (k = 0: ⌊D̃/L2⌋); for k = −1
//!    it runs over −⌊D̃/L1⌋..=⌊D̃/L2⌋.
//! 2. For each x: n̄1 = (x·L2 + B2 − B1)/(L1 + k·L2), n1 = ⌊n̄1 + ½⌋, δ = n̄1 − n1,
//!    n2 = x − k·n1; a candidate is dropped when n1 < 0, n2 < 0 or n1·L1 + B1 > D̃.
//! 3. best = smallest |δ|, second = next smallest; an exact tie goes to the smaller x.
//! 4. If |δ_best − δ_second| ≥ Δ the best is taken (status `fixed`); otherwise the one of
//!    D_best = n1_best·L1 + B1 and D_second closer to D_last is taken (status `prior`).
//! 5. The range is D = n1·L1 + B1 (the older measurement's).
//!
//! Every step is evaluated in f64 in exactly this operation order (n̄1 is
//! `((x·L2) + B2) − B1` divided by `L1 + k·L2`), so the decision is bit-for-bit that of a
//! literal implementation of the SPEC, including near and exact ties.
//!
//! Speed ([`SeedResolver::resolve_pair`], used by [`Resolver::resolve`] and by the
//! statistical trial): when the scan has at most [`FAST_SCAN_MAX`] candidates and k ≥ 0,
//! up to three stages decide, each returning exactly the full scan's best and second.
//!
//! *Grid stage.* n̄1(x) = α·x + β with α = L2/(L1 + k·L2), β = (B2 − B1)/(L1 + k·L2). With
//! α ≈ P/G (coprime, G ≤ 64, every x of the scan on its own class j = x·P mod G, drift
//! G·|α − P/G|·max|x| ≤ 0.05; 3/16, 4/21, 5/23 for the seed's pairs at k = 4),
//! G·|δ(x)| is the circular distance of j from t = −G·β mod G, within the drift. The four
//! classes nearest to t are evaluated approximately; every other candidate lies at least
//! 2 classes from t, so its |δ| ≥ (2 − 0.05)/G. When the second best of the four is below
//! that bound, best and second are among them: if they are clearly ordered (by more than
//! 1e-9, with no third candidate that close) they are evaluated exactly (two divisions),
//! otherwise all that close are, in increasing x (ties to the smaller x). Else:
//!
//! *Bucket table* (opt-in, [`SeedResolver::with_bucket_table`]; the statistical trial,
//! the descent engine and `radnav lander resolve` use it). With β = (B2 − B1)/(L1 + k·L2)
//! each |δ(x)| is a triangle wave in β of slope ±1: its zero where n̄1(x) is an integer,
//! its peak (where n1 changes) half a period away, and |δ(x)| = |δ(x')| only at the two
//! midpoints of their zeros. Between consecutive *events* — a crossing or a peak that
//! involves one of the four best-ranked candidates there — the order of the top four,
//! their n1 and n2, and the Δ test (|δ_best − δ_second| does not depend on β while the n1
//! are fixed) are all constant. The table cuts c = B2 − B1 ∈ [−L1, L2] into equal buckets
//! and stores, for each bucket that no event comes within 1e-6 m of, the first two
//! candidates with n1, n2 ≥ 0 in that order and whether Δ decides (their margin more than
//! 1e-9 from Δ). A query finds the bucket (one multiplication), checks the range bound
//! n1·L1 + B1 ≤ D̃ of both — in the SPEC's expression, the only test that depends on B1
//! itself — and compares D_best and D_second with D_last exactly as step 4 does; the
//! margin it reports is computed exactly from the two candidates. Away from events by
//! 1e-6 m the order is decided by at least 2e-10 in |δ| (or by the distance between two
//! zeros, ≥ 1e-6 — else there is no table), far above the 1e-12 rounding of n̄1, so the
//! answer is the full scan's bit for bit. With 4096 buckets 99.5 % of the seed's pairs
//! settle; the rest (and a failed bound test) take the grid stage.
//!
//! *Two-pass scan.* (1) With n̄1' = (x·L2 + (B2 − B1))·(1/(L1 + k·L2)) — within 1e-12 of the
//! exact n̄1 — it finds the approximate |δ'| of every admissible x and the second
//! smallest, s'. (2) It evaluates exactly, in the SPEC's operation order and in increasing
//! x, only the candidates with |δ'| ≤ s' + 1e-9, and selects best and second among them.
//! The exact best and second lie in that set (their |δ| ≤ s' + 1e-12), and every candidate
//! left out has |δ| above the exact second, so the selection (ties to the smaller x
//! included) is the full scan's. Admissibility depends on n1, which the approximation can
//! get wrong only where |δ| ≈ ½; when s' > 0.45, or fewer than two candidates are
//! admissible, the exact full scan runs instead. Tests compare the fast stages with the
//! full scan on random, trial-like (D_last on a candidate: exact ties in real arithmetic)
//! and exact-tie residues.
//!
//! Cases the SPEC leaves open, and what this implementation does:
//! - a single admissible candidate: it is taken, status `fixed`, margin `+∞` (there is
//!   nothing to confuse it with inside the bound);
//! - no admissible candidate: status `failed`, `n` empty, range and margin NaN;
//! - the Δ test fails and there is no prior: status `failed`; the range and `n` are those
//!   of the best candidate (shown for diagnosis, not a claim), margin as usual;
//! - D_last exactly halfway between D_best and D_second: the best candidate is kept.
//!
//! **Construction rule.** [`SeedResolver::new`] refuses a bound D̃ at or past the pair's
//! unambiguous range ([`super::first_alias`]; an error with both numbers): with equal or
//! near-equal half-wavelengths, or D̃ past their lcm, several candidates inside D̃ share
//! one δ, the best two by x need not contain the truth and D_last cannot repair it. The
//! seed's pairs at 7300 m (lcm 7314–7316 m, 7309–7310 m with the exact c) are accepted.
//!
//! **Tolerance of an answer** (`fixed` or `prior`): D = n1·L1 + B1 reproduces residue 1
//! exactly; residue 2 is n2·L2 + B2 = D + δ·(L1 + k·L2) for the chosen candidate, so it
//! agrees within |δ_best|·|L1 + k·L2| when `fixed` (within |L1 + k·L2|/2 when `prior`
//! took the second); D ∈ [0, D̃] (the scan drops candidates outside). With noise-free
//! residues of a range inside D̃ the true candidate has δ = 0 (to rounding), so a `fixed`
//! answer is that range. The margin is finite, or +∞ for a single candidate.

use crate::fastmath::{floor_exact, floor_small, rint_small, rint_to_int};

use super::{
    check_half_wavelengths, check_max_range, check_observation, check_unambiguous, AmbiguityError,
    Observation, Resolution, Resolver, Status, MAX_FREQS,
};

/// The largest number of candidates x one scan may visit (a guard against absurd
/// parameters such as D̃ = 1e12 m).
pub const MAX_SEED_CANDIDATES: i64 = 1_000_000;

/// The bucket count the library's users take ([`SeedResolver::with_bucket_table`]): the
/// statistical trial, the descent engine's standard resolver, `radnav lander resolve`.
/// About 80 kB per resolver; 99.5 % of the seed's residue pairs settle in it.
pub const DEFAULT_BUCKETS: usize = 4096;

/// The largest number of scan candidates the two-pass fast scan handles (fixed-size
/// tables; above it the full scan runs).
pub const FAST_SCAN_MAX: usize = 32;

/// One admissible candidate of the seed's scan (SPEC A.4 (a) step 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedCandidate {
    /// The scan index x.
    pub x: i64,
    /// n̄1 = (x·L2 + B2 − B1)/(L1 + k·L2).
    pub n1_bar: f64,
    /// n1 = ⌊n̄1 + ½⌋.
    pub n1: i64,
    /// n2 = x − k·n1.
    pub n2: i64,
    /// δ = n̄1 − n1.
    pub delta: f64,
}

/// Keep the two candidates of smallest |δ| (SPEC A.4 (a) step 3). Candidates arrive in
/// increasing x, so "strictly smaller" keeps the smaller x on exact ties.
#[inline(always)]
fn keep_best_two(
    best: &mut Option<SeedCandidate>,
    second: &mut Option<SeedCandidate>,
    c: SeedCandidate,
) {
    let a = c.delta.abs();
    match *best {
        Some(b) if a >= b.delta.abs() => {
            if second.map_or(true, |s| a < s.delta.abs()) {
                *second = Some(c);
            }
        }
        _ => {
            *second = *best;
            *best = Some(c);
        }
    }
}

/// The outcome of the scan (steps 1–3): the best and second-best admissible candidates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedScan {
    /// The candidate with the smallest |δ| (ties: smaller x), if any is admissible.
    pub best: Option<SeedCandidate>,
    /// The next one in that order, if there are at least two.
    pub second: Option<SeedCandidate>,
    /// How many candidates were admissible.
    pub admissible: usize,
}

/// The seed's two-frequency scan (SPEC A.4 (a)).
///
/// ```
/// use radnav_lander::ambiguity::{Observation, Resolver, SeedResolver, Status};
/// let r = SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.05).unwrap();
/// let d = 3000.0_f64;
/// let res = r
///     .resolve(&Observation { residues_m: &[d % 2438.0, d % 1829.0], sigmas_m: None, prior: None })
///     .unwrap();
/// assert_eq!(res.status, Status::Fixed);
/// assert_eq!(res.n(), &[1, 1]);
/// assert!((res.range_m - 3000.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SeedResolver {
    l: [f64; 2],
    k: i64,
    max_range_m: f64,
    delta: f64,
    /// Scan range of x, inclusive.
    x_lo: i64,
    x_hi: i64,
    /// L1 + k·L2.
    den: f64,
    /// k as f64 (exact).
    k_f: f64,
    /// Fast scan (0: off): the number of candidates, x·L2 and x as f64 for each x of the
    /// scan range (padded with NaN: a padded lane is never admissible), 1/(L1 + k·L2).
    fast_n: usize,
    /// (256 entries: any u8 index is in bounds, so the hot loop has no bounds checks.)
    x_l2: [f64; 256],
    x_f: [f64; 256],
    inv_den: f64,
    /// Grid stage (module docs; `grid_g` = 0: off): α = L2/(L1 + k·L2) ≈ P/G, the
    /// candidate index on each residue class j = x·P mod G (three periods; none: the NaN
    /// lane [`FAST_SCAN_MAX`]),
    /// and the certificate bound (2 − drift)/G on |δ| of every candidate not visited.
    grid_g: usize,
    grid_gf: f64,
    grid_inv_g: f64,
    grid_slot: [u8; 3 * GRID_MAX],
    grid_bound: f64,
    /// Bucket table (module docs; None: off, see [`SeedResolver::with_bucket_table`]).
    buckets: Option<Box<BucketTable>>,
}

/// The largest grid period G of the grid stage.
const GRID_MAX: usize = 64;

/// The grid stage's approximate evaluation of one residue pair ([`SeedResolver::grid_eval`]).
#[derive(Debug, Clone, Copy)]
struct GridEval {
    /// |δ'| of the four visited candidates (∞: not admissible; NaN: empty class).
    a: [f64; 4],
    /// Their scan indices.
    idx: [usize; 4],
    /// The smallest and second smallest |δ'|, and their scan indices.
    m1: f64,
    m2: f64,
    i1: usize,
    i2: usize,
}

/// One bucket of the bucket table: over its c = B2 − B1 interval the order of the
/// candidates by |δ| (top four), their n1 and the Δ test are constant. `mode`: 0 — not
/// settled (near an event: the caller takes the grid route), [`BUCKET_FIXED`] — the best
/// and second differ by ≥ Δ, [`BUCKET_PRIOR`] — by < Δ (D_last decides).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Bucket {
    /// n1·L1 of the first two admissible candidates (before the bound test), the product
    /// as the scan computes it (so D = n1·L1 + B1 is bit for bit the scan's).
    nl_b: f64,
    nl_s: f64,
    /// Their n1 and n2 (small integers: no float→int conversion at query time).
    n1_b: i32,
    n2_b: i32,
    n1_s: i32,
    n2_s: i32,
    /// Their scan indices.
    i_b: u8,
    i_s: u8,
    mode: u8,
}

const BUCKET_FIXED: u8 = 1;
const BUCKET_PRIOR: u8 = 2;

/// The bucket table's n2 route ([`SeedResolver::resolve_pair_n2`], the statistical
/// trial's call, also run over a lane group of descents at once): one 32-byte row per bucket (one
/// cache line per lookup), with the mode folded in so that [`Self::lookup`] is the same
/// few operations for every bucket — an unsettled bucket has D = +∞ (it fails the bound
/// test D ≤ D̃ as [`SeedResolver::bucket`] rejects it), and a fixed one has n2_b in both
/// halves of `n2` (so that the D_last comparison cannot change its answer).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BucketRows {
    /// −L1 + w/2 (the centre of the first bucket, whose lower edge is −L1), and 1/w (w
    /// the bucket width).
    pub(crate) c_mid0: f64,
    pub(crate) inv_w: f64,
    /// D̃.
    max_range_m: f64,
    rows: Vec<BucketRow>,
}

/// A row of [`BucketRows`]: n1·L1 of the best and the second candidate, and their n2
/// packed as two i32 (best in the low half, second in the high half).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
struct BucketRow {
    nl_b: f64,
    nl_s: f64,
    n2: u64,
    _pad: u64,
}

impl BucketRows {
    /// Whether the table has no rows (never, by construction).
    #[inline(always)]
    pub(crate) fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The bucket index of (B1, B2): ⌊(c − c0)/w⌋ as rint((c − c0)/w − ½), by the bit
    /// pattern (no float→int conversion), clamped to the table (residues outside [0, L)
    /// are the caller's error; no panic). The two differ only when (c − c0)/w lies
    /// within rounding of an integer, i.e. c on a bucket edge: a settled bucket has no
    /// event within its 1e-6 m pad, so either neighbour that is settled decides that c
    /// as the scan does.
    #[inline(always)]
    fn index(&self, b1: f64, b2: f64) -> usize {
        let q = rint_to_int((b2 - b1 - self.c_mid0) * self.inv_w);
        (q.max(0) as usize).min(self.rows.len().saturating_sub(1))
    }

    /// (n2, settled): the decision of [`SeedResolver::resolve_pair_n2`] when the bucket
    /// of (B1, B2) settles it and both its candidates pass the bound test (settled), bit
    /// for bit; branch-free. With settled false the n2 is meaningless.
    #[inline(always)]
    pub(crate) fn lookup(&self, b1: f64, b2: f64, d_last: f64) -> (i64, bool) {
        // (the table is never empty: at least 16 buckets; a caller that checks
        // `!is_empty()` before a loop of lookups lets the compiler drop this bound check)
        let row = &self.rows[self.index(b1, b2)];
        let d_best = row.nl_b + b1;
        let d_second = row.nl_s + b1;
        // fl(x + B1) is monotone in x: both pass the bound test iff the larger one does
        // (an unsettled bucket's D = +∞ fails it; NaN fails it too)
        let d_max = if d_second > d_best { d_second } else { d_best };
        let settled = d_max <= self.max_range_m;
        let best = (d_best - d_last).abs() <= (d_second - d_last).abs();
        let half = if best { row.n2 } else { row.n2 >> 32 };
        (i64::from(half as u32 as i32), settled)
    }
}

/// The bucket table: c = B2 − B1 ∈ [−L1, L2] cut into equal buckets; per bucket the
/// full route's [`Bucket`] and the n2 route's row (the same index, from [`BucketRows`]).
#[derive(Clone, PartialEq)]
struct BucketTable {
    buckets: Vec<Bucket>,
    rows: BucketRows,
}

impl std::fmt::Debug for BucketTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let settled = self.buckets.iter().filter(|b| b.mode != 0).count();
        write!(
            f,
            "BucketTable({} buckets, {settled} settled)",
            self.buckets.len()
        )
    }
}

/// The decision of the settled grid route ([`SeedResolver::pick_settled`]): n1, n2 (as
/// exact f64 integers), the status and the margin |δ_best − δ_second|.
#[derive(Debug, Clone, Copy)]
struct PairPick {
    n1: f64,
    n2: f64,
    status: Status,
    margin: f64,
}

impl SeedResolver {
    /// A resolver for the older half-wavelength `l1_m` and the newer `l2_m`, with the
    /// seed's integer `k` (≥ −1), range bound D̃ `max_range_m` (m) and margin Δ `delta`
    /// (in (0, 1)).
    pub fn new(
        l1_m: f64,
        l2_m: f64,
        k: i64,
        max_range_m: f64,
        delta: f64,
    ) -> Result<Self, AmbiguityError> {
        check_half_wavelengths(&[l1_m, l2_m], "half_wavelengths_m")?;
        if k < -1 {
            return Err(AmbiguityError::InvalidParameter {
                param: "k",
                reason: format!("must be an integer ≥ -1, got {k}"),
            });
        }
        check_max_range(max_range_m)?;
        check_unambiguous(&[l1_m, l2_m], max_range_m)?;
        if !(delta > 0.0 && delta < 1.0) {
            return Err(AmbiguityError::InvalidParameter {
                param: "delta",
                reason: format!("must lie in (0, 1), got {delta}"),
            });
        }
        let q1 = (max_range_m / l1_m).floor();
        let q2 = (max_range_m / l2_m).floor();
        let limit = MAX_SEED_CANDIDATES as f64;
        if q1 > limit || q2 > limit {
            return Err(AmbiguityError::InvalidParameter {
                param: "max_range_m",
                reason: format!(
                    "{max_range_m} m is more than {MAX_SEED_CANDIDATES} half-wavelengths"
                ),
            });
        }
        let (q1, q2) = (q1 as i64, q2 as i64);
        let (x_lo, x_hi) = if k == -1 {
            (-q1, q2)
        } else {
            let hi = k
                .checked_mul(q1)
                .and_then(|v| v.checked_add(q2))
                .filter(|&v| v <= MAX_SEED_CANDIDATES)
                .ok_or_else(|| AmbiguityError::InvalidParameter {
                    param: "k",
                    reason: format!(
                        "k = {k} gives more than {MAX_SEED_CANDIDATES} candidates for D̃ = {max_range_m} m"
                    ),
                })?;
            (0, hi)
        };
        let k_f = k as f64;
        let den = l1_m + k_f * l2_m;
        if den == 0.0 || !den.is_finite() {
            return Err(AmbiguityError::InvalidParameter {
                param: "k",
                reason: format!(
                    "L1 + k·L2 = {den} (k = {k}, L1 = {l1_m}, L2 = {l2_m}): no scan possible"
                ),
            });
        }
        // The fast scan: few candidates, and |n̄1| small enough (≤ 1e3) that the
        // approximate n̄1' is within 1e-12 of the exact one.
        let nx = (x_hi - x_lo + 1) as usize;
        let nbar_max = ((x_lo.abs().max(x_hi.abs()) + 1) as f64 * l2_m + l1_m) / den.abs();
        let fast_n = if k >= 0 && nx <= FAST_SCAN_MAX && nbar_max <= 1e3 {
            nx
        } else {
            0
        };
        let mut x_l2 = [f64::NAN; 256];
        let mut x_f = [f64::NAN; 256];
        for i in 0..fast_n {
            let x = (x_lo + i as i64) as f64;
            x_l2[i] = x * l2_m;
            x_f[i] = x;
        }
        // The grid stage: α ≈ P/G with the x·P mod G distinct over the scan (nx ≤ G,
        // gcd(P, G) = 1) and a drift G·|α − P/G|·max|x| ≤ 0.05 of a grid step.
        let mut grid_g = 0usize;
        // empty classes point at the NaN lane FAST_SCAN_MAX
        let mut grid_slot = [FAST_SCAN_MAX as u8; 3 * GRID_MAX];
        let mut grid_bound = 0.0;
        if fast_n > 0 {
            let alpha = l2_m / den;
            let xmax = x_lo.abs().max(x_hi.abs()) as f64;
            for g in nx.max(8)..=GRID_MAX {
                let p = (alpha * g as f64).round() as i64;
                if p < 1 || gcd(p, g as i64) != 1 {
                    continue;
                }
                let drift = (g as f64) * (alpha - p as f64 / g as f64).abs() * xmax;
                if drift <= 0.05 {
                    for i in 0..nx {
                        let j = ((x_lo + i as i64) * p).rem_euclid(g as i64) as usize;
                        for period in 0..3 {
                            grid_slot[j + period * g] = i as u8;
                        }
                    }
                    grid_g = g;
                    grid_bound = (2.0 - 0.05) / g as f64 - 1e-9;
                    break;
                }
            }
        }
        Ok(Self {
            l: [l1_m, l2_m],
            k,
            max_range_m,
            delta,
            x_lo,
            x_hi,
            den,
            k_f,
            fast_n,
            x_l2,
            x_f,
            inv_den: 1.0 / den,
            grid_g,
            grid_gf: grid_g as f64,
            grid_inv_g: if grid_g > 0 { 1.0 / grid_g as f64 } else { 0.0 },
            grid_slot,
            grid_bound,
            buckets: None,
        })
    }

    /// The seed's integer k.
    pub fn k(&self) -> i64 {
        self.k
    }

    /// The margin Δ.
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// The range bound D̃, m.
    pub fn max_range_m(&self) -> f64 {
        self.max_range_m
    }

    /// The scan range of x (step 1), inclusive.
    pub fn x_range(&self) -> (i64, i64) {
        (self.x_lo, self.x_hi)
    }

    /// Steps 1–3 on residues `b1`, `b2` (not checked here; [`Resolver::resolve`] checks).
    #[inline]
    pub fn scan(&self, b1: f64, b2: f64) -> SeedScan {
        let [l1, l2] = self.l;
        let mut best: Option<SeedCandidate> = None;
        let mut second: Option<SeedCandidate> = None;
        let mut admissible = 0usize;
        // Two passes per chunk: the divisions first (a branch-free loop the compiler can
        // vectorise), then the admissibility and ranking. Same arithmetic, same order.
        const CHUNK: usize = 32;
        let mut nbar = [0.0f64; CHUNK];
        let mut x0 = self.x_lo;
        while x0 <= self.x_hi {
            let m = ((self.x_hi - x0 + 1) as usize).min(CHUNK);
            for (t, v) in nbar[..m].iter_mut().enumerate() {
                // The SPEC's operation order, literally: ((x·L2) + B2) − B1, then ÷ (L1 + k·L2).
                *v = (((x0 + t as i64) as f64) * l2 + b2 - b1) / self.den;
            }
            for (t, &n1_bar) in nbar[..m].iter().enumerate() {
                let x = x0 + t as i64;
                let n1_f = floor_exact(n1_bar + 0.5);
                let delta = n1_bar - n1_f;
                let n1 = n1_f as i64;
                let n2 = x - self.k * n1;
                if n1 < 0 || n2 < 0 || n1_f * l1 + b1 > self.max_range_m {
                    continue;
                }
                admissible += 1;
                let c = SeedCandidate {
                    x,
                    n1_bar,
                    n1,
                    n2,
                    delta,
                };
                keep_best_two(&mut best, &mut second, c);
            }
            x0 += m as i64;
        }
        SeedScan {
            best,
            second,
            admissible,
        }
    }

    /// Steps 1–3 by the fast stages (module docs): the best and second candidates,
    /// identical to [`Self::scan`]'s (`admissible` is 2 when both exist — the fast scan
    /// does not count them all). Falls back on the full scan when it cannot decide.
    #[inline]
    pub fn scan_top2(&self, b1: f64, b2: f64) -> SeedScan {
        let nx = self.fast_n;
        if nx == 0 {
            return self.scan(b1, b2);
        }
        let [l1, _] = self.l;
        let c = b2 - b1;
        let (k_f, dt, inv_den) = (self.k_f, self.max_range_m, self.inv_den);
        if self.grid_g > 0 {
            if let Some(sc) = self.grid_top2(b1, b2) {
                return sc;
            }
        }
        // Pass 1: approximate |δ'| per candidate (∞ when not admissible), branch-free:
        // n1' = rint(n̄1') (equal to ⌊n̄1' + ½⌋ except at |δ'| = ½, which never passes
        // the 0.45 screen below), admissibility as a mask.
        let mut a = [f64::INFINITY; FAST_SCAN_MAX];
        let n4 = (nx + 3) & !3;
        for (ai, (&xl2, &xf)) in a[..n4].iter_mut().zip(self.x_l2.iter().zip(&self.x_f)) {
            let nb = (xl2 + c) * inv_den;
            let n1 = rint_small(nb);
            let d = (nb - n1).abs();
            let n2 = xf - k_f * n1;
            // NaN (padding) fails every comparison: not admissible.
            let ok = (n1 >= 0.0) & (n2 >= 0.0) & (n1 * l1 + b1 <= dt);
            *ai = if ok { d } else { f64::INFINITY };
        }
        // The two smallest, in four independent lanes (no serial chain), then merged.
        let (mut m1, mut m2) = ([f64::INFINITY; 4], [f64::INFINITY; 4]);
        for ch in a[..n4].chunks_exact(4) {
            for j in 0..4 {
                let v = ch[j];
                let hi = if v < m1[j] { m1[j] } else { v };
                m1[j] = if v < m1[j] { v } else { m1[j] };
                m2[j] = if hi < m2[j] { hi } else { m2[j] };
            }
        }
        let (mut b, mut s) = (f64::INFINITY, f64::INFINITY);
        for j in 0..4 {
            for v in [m1[j], m2[j]] {
                let hi = if v < b { b } else { v };
                b = if v < b { v } else { b };
                s = if hi < s { hi } else { s };
            }
        }
        if s.is_nan() || s > 0.45 {
            return self.scan(b1, b2);
        }
        // Pass 2: the candidates that can be best or second, in increasing x, exactly.
        let thr = s + 1e-9;
        let mut keep = [0u8; FAST_SCAN_MAX];
        let mut nk = 0usize;
        for (i, &ai) in a[..nx].iter().enumerate() {
            keep[nk] = i as u8;
            nk += (ai <= thr) as usize;
        }
        self.exact_top2(&keep[..nk], b1, b2)
    }

    /// The grid stage's approximate part (module docs): the four residue classes nearest
    /// to the one where δ = 0, their candidates' |δ'| (∞: not admissible; NaN: an empty
    /// class) and the two smallest. Branch-free.
    #[inline(always)]
    fn grid_eval(&self, b1: f64, b2: f64) -> GridEval {
        let [l1, _] = self.l;
        let c = b2 - b1;
        let g = self.grid_gf;
        // t = (−G·β) mod G, β = (B2 − B1)/den: the class j where δ would vanish.
        let u = -(c * self.inv_den) * g;
        let t = u - g * floor_small(u * self.grid_inv_g);
        let j0 = floor_small(t);
        // Classes j0 − 1 … j0 + 2 (j0 ∈ [−1, G] after rounding; the table has 3 periods;
        // an empty class points at a NaN lane, never admissible).
        // (the `min` is a no-op, 2G − 1 ≤ 127, that lets the compiler drop bounds checks)
        let base = ((j0 as i64 + self.grid_g as i64 - 1).clamp(0, 2 * self.grid_g as i64 - 1)
            as usize)
            .min(3 * GRID_MAX - 4);
        let mut e = GridEval {
            a: [f64::INFINITY; 4],
            idx: [0; 4],
            m1: f64::INFINITY,
            m2: f64::INFINITY,
            i1: 0,
            i2: 0,
        };
        for o in 0..4 {
            let i = self.grid_slot[base + o] as usize;
            let nb = (self.x_l2[i] + c) * self.inv_den;
            let n1 = rint_small(nb);
            let d = (nb - n1).abs();
            let n2 = self.x_f[i] - self.k_f * n1;
            let ok = (n1 >= 0.0) & (n2 >= 0.0) & (n1 * l1 + b1 <= self.max_range_m);
            e.a[o] = if ok { d } else { f64::INFINITY };
            e.idx[o] = i;
        }
        // The two smallest, with their candidates (selects, no branches).
        for o in 0..4 {
            let v = e.a[o];
            let lt1 = v < e.m1;
            let lt2 = v < e.m2;
            // new second: old best when v < m1, v when m1 ≤ v < m2, else unchanged
            e.m2 = if lt1 {
                e.m1
            } else if lt2 {
                v
            } else {
                e.m2
            };
            e.i2 = if lt1 {
                e.i1
            } else if lt2 {
                e.idx[o]
            } else {
                e.i2
            };
            e.m1 = if lt1 { v } else { e.m1 };
            e.i1 = if lt1 { e.idx[o] } else { e.i1 };
        }
        e
    }

    /// Whether the grid evaluation is certified (the second best of the four lies below
    /// the bound on every candidate not visited) — else the caller scans.
    #[inline(always)]
    fn grid_certified(&self, e: &GridEval) -> bool {
        !(e.m2.is_nan() || e.m2 >= self.grid_bound)
    }

    /// Whether a certified evaluation is also clearly ordered: the best and second differ
    /// by more than 1e-9 and no third candidate is that close to the second. Then they are
    /// the exact best and second, whatever the rounding of the exact evaluation
    /// (|δ − δ'| ≤ 1e-12), and equally admissible there (same n1 away from |δ| = ½, same
    /// n2, the same bound test).
    #[inline(always)]
    fn grid_clear(&self, e: &GridEval) -> bool {
        let thr = e.m2 + 1e-9;
        let near = e.a.iter().filter(|&&v| v <= thr).count();
        self.grid_certified(e) && e.m2 - e.m1 > 1e-9 && near == 2
    }

    /// The exact candidate of scan index `i` given its n̄1 computed in the SPEC's order,
    /// `((x·L2) + B2 − B1) / (L1 + k·L2)` (see [`Self::exact_nbar`]).
    #[inline(always)]
    fn exact_candidate(&self, i: usize, n1_bar: f64) -> SeedCandidate {
        let x = self.x_lo + i as i64;
        let n1_f = floor_small(n1_bar + 0.5);
        let n1 = n1_f as i64;
        SeedCandidate {
            x,
            n1_bar,
            n1,
            n2: x - self.k * n1,
            delta: n1_bar - n1_f,
        }
    }

    /// n̄1 of scan index `i`, exactly in the SPEC's operation order.
    #[inline(always)]
    fn exact_nbar(&self, i: usize, b1: f64, b2: f64) -> f64 {
        (self.x_l2[i] + b2 - b1) / self.den
    }

    /// The same resolver with a bucket table of `n_buckets` buckets (module docs: a
    /// lookup that settles most residue pairs without evaluating a candidate; building
    /// it costs about a millisecond, so it is opt-in — the statistical trial uses it).
    /// Unchanged when the grid stage is off (k = −1, too many candidates).
    pub fn with_bucket_table(mut self, n_buckets: usize) -> Self {
        self.buckets = self
            .build_buckets(n_buckets.clamp(16, 1 << 20))
            .map(Box::new);
        self
    }

    /// The bucket table's n2 route ([`BucketRows`]; None without a table): the
    /// statistical trial's lanes look a lane group of descents up at once.
    pub(crate) fn bucket_rows(&self) -> Option<&BucketRows> {
        self.buckets.as_deref().map(|t| &t.rows)
    }

    /// The fraction of buckets that settle (0 without a table).
    pub fn bucket_table_settled_fraction(&self) -> f64 {
        self.buckets.as_ref().map_or(0.0, |t| {
            t.buckets.iter().filter(|b| b.mode != 0).count() as f64 / t.buckets.len() as f64
        })
    }

    fn build_buckets(&self, nb: usize) -> Option<BucketTable> {
        if self.grid_g == 0 || self.fast_n == 0 || self.den.is_nan() || self.den <= 0.0 {
            return None;
        }
        const TOP: usize = 4;
        let [l1, l2] = self.l;
        let n = self.fast_n;
        let alpha = l2 / self.den;
        let ax: Vec<f64> = (0..n).map(|i| alpha * self.x_f[i]).collect();
        // |δ_i| at β = c/den (real arithmetic to ~1e-15; events are padded by 1e-10).
        let phi = |i: usize, beta: f64| {
            let v = ax[i] + beta;
            (v - floor_exact(v + 0.5)).abs()
        };
        // Events, mod 1 in β: the peaks of |δ_i| (n1 changes) and the points where
        // |δ_i| = |δ_j| (midpoints of the zeros, mod ½).
        let zero = |i: usize| (-ax[i]).rem_euclid(1.0);
        // Two candidates with (nearly) the same zero keep a (nearly) constant |δ|
        // difference: no bucket could certify their order.
        for i in 0..n {
            for j in i + 1..n {
                let d = (zero(i) - zero(j)).rem_euclid(1.0);
                if d.min(1.0 - d) < 1e-6 {
                    return None;
                }
            }
        }
        let mut base: Vec<(f64, usize, usize)> = Vec::new();
        for i in 0..n {
            base.push(((zero(i) + 0.5).rem_euclid(1.0), i, i));
            for j in i + 1..n {
                let m = 0.5 * (zero(i) + zero(j));
                base.push((m.rem_euclid(1.0), i, j));
                base.push(((m + 0.5).rem_euclid(1.0), i, j));
            }
        }
        let (b_lo, b_hi) = (-l1 / self.den, l2 / self.den);
        let mut relevant: Vec<f64> = Vec::new();
        for &(e0, i, j) in &base {
            let mut m = (b_lo - 1.0).floor();
            while m <= b_hi + 1.0 {
                let e = e0 + m;
                m += 1.0;
                if e < b_lo - 1e-3 || e > b_hi + 1e-3 {
                    continue;
                }
                // the rank of the event's candidates there: only candidates clearly better
                // count, so the rank is a lower bound (ties make more events relevant: safe)
                let pe = if i == j { 0.5 } else { phi(i, e) };
                let rank = (0..n)
                    .filter(|&q| q != i && q != j && phi(q, e) < pe - 1e-9)
                    .count();
                if rank < TOP {
                    relevant.push(e);
                }
            }
        }
        relevant.sort_by(f64::total_cmp);
        let w = (l1 + l2) / nb as f64;
        let pad = 1e-6 / self.den + 1e-10;
        let mut buckets = vec![Bucket::default(); nb];
        for (q, bk) in buckets.iter_mut().enumerate() {
            let c_lo = -l1 + q as f64 * w;
            let (lo, hi) = (c_lo / self.den - pad, (c_lo + w) / self.den + pad);
            let first = relevant.partition_point(|&e| e < lo);
            if first < relevant.len() && relevant[first] <= hi {
                continue;
            }
            let mid = (c_lo + 0.5 * w) / self.den;
            // the first TOP candidates by (|δ|, x)
            let mut ph = [0.0f64; FAST_SCAN_MAX];
            for (i, p) in ph.iter_mut().enumerate().take(n) {
                *p = phi(i, mid);
            }
            let order = first_by_value::<TOP>(&ph[..n]);
            let cand = |i: usize| {
                let v = ax[i] + mid;
                let n1 = floor_exact(v + 0.5);
                (n1, self.x_f[i] - self.k_f * n1, v - n1)
            };
            let mut adm = [0usize; 2];
            let mut n_adm = 0usize;
            for &i in &order[..TOP.min(n)] {
                let (n1, n2, _) = cand(i);
                if n1 >= 0.0 && n2 >= 0.0 && n_adm < 2 {
                    adm[n_adm] = i;
                    n_adm += 1;
                }
            }
            if n_adm < 2 {
                continue;
            }
            let ((n1b, n2b, db), (n1s, n2s, ds)) = (cand(adm[0]), cand(adm[1]));
            let margin = (db - ds).abs();
            let mode = if margin >= self.delta + 1e-9 {
                BUCKET_FIXED
            } else if margin <= self.delta - 1e-9 {
                BUCKET_PRIOR
            } else {
                continue;
            };
            if [n1b, n2b, n1s, n2s].iter().any(|v| v.abs() > 1e6) {
                continue;
            }
            *bk = Bucket {
                nl_b: n1b * l1,
                nl_s: n1s * l1,
                n1_b: n1b as i32,
                n2_b: n2b as i32,
                n1_s: n1s as i32,
                n2_s: n2s as i32,
                i_b: adm[0] as u8,
                i_s: adm[1] as u8,
                mode,
            };
        }
        let rows = buckets
            .iter()
            .map(|b| match b.mode {
                0 => BucketRow {
                    nl_b: f64::INFINITY,
                    nl_s: f64::INFINITY,
                    n2: 0,
                    _pad: 0,
                },
                mode => {
                    // a fixed bucket takes its best whatever D_last: both halves n2_b
                    let second = if mode == BUCKET_FIXED { b.n2_b } else { b.n2_s };
                    BucketRow {
                        nl_b: b.nl_b,
                        nl_s: b.nl_s,
                        n2: u64::from(b.n2_b as u32) | u64::from(second as u32) << 32,
                        _pad: 0,
                    }
                }
            })
            .collect();
        Some(BucketTable {
            buckets,
            rows: BucketRows {
                c_mid0: -l1 + 0.5 * w,
                inv_w: 1.0 / w,
                max_range_m: self.max_range_m,
                rows,
            },
        })
    }

    /// The bucket of (B1, B2) when it settles the scan and both its candidates pass the
    /// bound test n1·L1 + B1 ≤ D̃: (bucket, D_best, D_second) with D = n1·L1 + B1.
    #[inline(always)]
    fn bucket(&self, b1: f64, b2: f64) -> Option<(&Bucket, f64, f64)> {
        let t = self.buckets.as_deref()?;
        let bk = t.buckets.get(t.rows.index(b1, b2))?;
        let d_best = bk.nl_b + b1;
        let d_second = bk.nl_s + b1;
        // fl(x + B1) is monotone in x: both pass the bound test iff the larger one does
        let d_max = if d_second > d_best { d_second } else { d_best };
        (bk.mode != 0 && d_max <= self.max_range_m).then_some((bk, d_best, d_second))
    }

    /// Steps 2–5 when the grid stage settles the scan outright (the common case), in f64
    /// throughout (no integer conversions, no candidate structs): the decision of
    /// [`Self::decide`] on the grid stage's best and second, bit for bit. None: the grid
    /// stage does not settle it (the caller takes the full route).
    #[inline(always)]
    fn pick_settled(&self, b1: f64, b2: f64, d_last: Option<f64>) -> Option<PairPick> {
        let e = self.grid_eval(b1, b2);
        if !self.grid_clear(&e) {
            return None;
        }
        let l1 = self.l[0];
        let nb_b = self.exact_nbar(e.i1, b1, b2);
        let nb_s = self.exact_nbar(e.i2, b1, b2);
        let n1_b = floor_small(nb_b + 0.5);
        let n1_s = floor_small(nb_s + 0.5);
        let margin = ((nb_b - n1_b) - (nb_s - n1_s)).abs();
        let (take_best, status) = if margin >= self.delta {
            (true, Status::Fixed)
        } else if let Some(dl) = d_last {
            let d_best = n1_b * l1 + b1;
            let d_second = n1_s * l1 + b1;
            ((d_best - dl).abs() <= (d_second - dl).abs(), Status::Prior)
        } else {
            (true, Status::Failed)
        };
        let (n1, x) = if take_best {
            (n1_b, self.x_f[e.i1])
        } else {
            (n1_s, self.x_f[e.i2])
        };
        Some(PairPick {
            n1,
            n2: x - self.k_f * n1,
            status,
            margin,
        })
    }

    /// The newer measurement's integer n2 of [`Self::resolve_pair`] (None: status
    /// `failed`), without building the [`Resolution`]: the statistical trial's call.
    #[inline(always)]
    pub fn resolve_pair_n2(&self, b1: f64, b2: f64, d_last: f64) -> Option<i64> {
        if let Some(rows) = self.bucket_rows() {
            if let (n2, true) = rows.lookup(b1, b2, d_last) {
                return Some(n2);
            }
        }
        self.resolve_pair_n2_untabled(b1, b2, d_last)
    }

    /// [`Self::resolve_pair_n2`] after the table (out of line, as
    /// [`Self::resolve_pair_untabled`]).
    #[inline(never)]
    fn resolve_pair_n2_untabled(&self, b1: f64, b2: f64, d_last: f64) -> Option<i64> {
        let settled = if self.grid_g > 0 {
            self.pick_settled(b1, b2, Some(d_last))
        } else {
            None
        };
        match settled {
            Some(p) => (p.status != Status::Failed).then_some(p.n2 as i64),
            None => {
                let r = self.decide(&self.scan_top2(b1, b2), b1, Some(d_last));
                (r.status != Status::Failed).then_some(r.n[1])
            }
        }
    }

    /// The grid stage (module docs): visit the four residue classes nearest to the one
    /// where δ = 0, and certify that every other candidate has |δ| above the second best.
    /// None: not certified (the caller scans).
    #[inline]
    fn grid_top2(&self, b1: f64, b2: f64) -> Option<SeedScan> {
        let e = self.grid_eval(b1, b2);
        if !self.grid_certified(&e) {
            return None;
        }
        if self.grid_clear(&e) {
            return Some(SeedScan {
                best: Some(self.exact_candidate(e.i1, self.exact_nbar(e.i1, b1, b2))),
                second: Some(self.exact_candidate(e.i2, self.exact_nbar(e.i2, b1, b2))),
                admissible: 2,
            });
        }
        // Near tie: every candidate within reach of the second, exactly, in increasing x.
        let thr = e.m2 + 1e-9;
        let mut keep = [0u8; 4];
        let mut nk = 0usize;
        for o in 0..4 {
            if e.a[o] <= thr {
                let mut p = nk;
                while p > 0 && keep[p - 1] as usize > e.idx[o] {
                    keep[p] = keep[p - 1];
                    p -= 1;
                }
                keep[p] = e.idx[o] as u8;
                nk += 1;
            }
        }
        Some(self.exact_top2(&keep[..nk], b1, b2))
    }

    /// Steps 2–3 exactly, over the candidates `keep` (indices into the scan range, in
    /// increasing x), in the SPEC's operation order.
    #[inline]
    fn exact_top2(&self, keep: &[u8], b1: f64, b2: f64) -> SeedScan {
        let [l1, _] = self.l;
        let dt = self.max_range_m;
        let mut best: Option<SeedCandidate> = None;
        let mut second: Option<SeedCandidate> = None;
        for &i in keep {
            let i = i as usize;
            let cand = self.exact_candidate(i, self.exact_nbar(i, b1, b2));
            if cand.n1 < 0 || cand.n2 < 0 || cand.n1 as f64 * l1 + b1 > dt {
                continue;
            }
            keep_best_two(&mut best, &mut second, cand);
        }
        SeedScan {
            best,
            second,
            admissible: best.is_some() as usize + second.is_some() as usize,
        }
    }

    /// SPEC A.4 (a) on residues `b1` (older), `b2` (newer) and D_last, without input
    /// checks and without allocation: the hot path of [`Resolver::resolve`] (which checks
    /// the residues first) and of the statistical trial. The caller guarantees
    /// B_i ∈ [0, L_i) and a finite D_last; otherwise the answer is unspecified (but there
    /// is no panic).
    #[inline]
    pub fn resolve_pair(&self, b1: f64, b2: f64, d_last: Option<f64>) -> Resolution {
        match self.resolve_pair_table(b1, b2, d_last) {
            Some(r) => r,
            None => self.resolve_pair_untabled(b1, b2, d_last),
        }
    }

    /// The bucket-table route of [`Self::resolve_pair`] (None: not settled by the table,
    /// or no table), small enough to inline into every caller.
    #[inline(always)]
    fn resolve_pair_table(&self, b1: f64, b2: f64, d_last: Option<f64>) -> Option<Resolution> {
        let (bk, d_best, d_second) = self.bucket(b1, b2)?;
        {
            // the exact margin |δ_best − δ_second| (n1 is the bucket's, by construction)
            let nb_b = self.exact_nbar(bk.i_b as usize, b1, b2);
            let nb_s = self.exact_nbar(bk.i_s as usize, b1, b2);
            let margin = ((nb_b - f64::from(bk.n1_b)) - (nb_s - f64::from(bk.n1_s))).abs();
            let (best, status) = if bk.mode == BUCKET_FIXED {
                (true, Status::Fixed)
            } else if let Some(dl) = d_last {
                ((d_best - dl).abs() <= (d_second - dl).abs(), Status::Prior)
            } else {
                (true, Status::Failed)
            };
            let (n1, n2, range_m) = if best {
                (bk.n1_b, bk.n2_b, d_best)
            } else {
                (bk.n1_s, bk.n2_s, d_second)
            };
            let mut n = [0i64; MAX_FREQS];
            n[0] = i64::from(n1);
            n[1] = i64::from(n2);
            Some(Resolution {
                range_m,
                n,
                n_len: 2,
                status,
                margin,
            })
        }
    }

    /// The routes of [`Self::resolve_pair`] after the table: the grid stage, then the
    /// two-pass scan (out of line: rare with a table, and kept out of the callers' code).
    #[inline(never)]
    fn resolve_pair_untabled(&self, b1: f64, b2: f64, d_last: Option<f64>) -> Resolution {
        if self.grid_g > 0 {
            if let Some(p) = self.pick_settled(b1, b2, d_last) {
                let mut n = [0i64; MAX_FREQS];
                n[0] = p.n1 as i64;
                n[1] = p.n2 as i64;
                return Resolution {
                    range_m: p.n1 * self.l[0] + b1,
                    n,
                    n_len: 2,
                    status: p.status,
                    margin: p.margin,
                };
            }
        }
        let scan = self.scan_top2(b1, b2);
        self.decide(&scan, b1, d_last)
    }

    /// [`Self::resolve_pair`] by the full scan of every candidate ([`Self::scan`]): the
    /// reference the fast scan is tested against (same answer, slower).
    pub fn resolve_pair_full_scan(&self, b1: f64, b2: f64, d_last: Option<f64>) -> Resolution {
        let scan = self.scan(b1, b2);
        self.decide(&scan, b1, d_last)
    }

    /// Whether [`Self::resolve_pair`] uses the two-pass fast scan (else the full scan).
    pub fn has_fast_scan(&self) -> bool {
        self.fast_n > 0
    }

    /// Steps 4–5 given the scan and D_last (if any), for residue `b1`.
    #[inline]
    fn decide(&self, scan: &SeedScan, b1: f64, d_last: Option<f64>) -> Resolution {
        let l1 = self.l[0];
        let out = |c: &SeedCandidate, status: Status, margin: f64| {
            let mut n = [0i64; MAX_FREQS];
            n[0] = c.n1;
            n[1] = c.n2;
            Resolution {
                range_m: (c.n1 as f64) * l1 + b1,
                n,
                n_len: 2,
                status,
                margin,
            }
        };
        match (scan.best, scan.second) {
            (None, _) => Resolution {
                range_m: f64::NAN,
                n: [0; MAX_FREQS],
                n_len: 0,
                status: Status::Failed,
                margin: f64::NAN,
            },
            (Some(b), None) => out(&b, Status::Fixed, f64::INFINITY),
            (Some(b), Some(s)) => {
                let margin = (b.delta - s.delta).abs();
                if margin >= self.delta {
                    out(&b, Status::Fixed, margin)
                } else if let Some(dl) = d_last {
                    let d_best = (b.n1 as f64) * l1 + b1;
                    let d_second = (s.n1 as f64) * l1 + b1;
                    if (d_best - dl).abs() <= (d_second - dl).abs() {
                        out(&b, Status::Prior, margin)
                    } else {
                        out(&s, Status::Prior, margin)
                    }
                } else {
                    out(&b, Status::Failed, margin)
                }
            }
        }
    }
}

impl Resolver for SeedResolver {
    fn half_wavelengths_m(&self) -> &[f64] {
        &self.l
    }

    /// SPEC A.4 (a). `obs.prior` is D_last (its sigma is ignored); `obs.sigmas_m` is
    /// ignored. The range is n1·L1 + B1.
    #[inline]
    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
        // The common case is checked inline (the same conditions as `check_observation`);
        // anything else gets the full check and its error message.
        let [l1, l2] = self.l;
        let plain = match (obs.residues_m, obs.sigmas_m, obs.prior) {
            (&[b1, b2], None, prior) => {
                b1 >= 0.0
                    && b1 < l1
                    && b2 >= 0.0
                    && b2 < l2
                    && prior.map_or(true, |p| p.range_m.is_finite() && !p.sigma_m.is_nan())
            }
            _ => false,
        };
        if !plain {
            check_observation(&self.l, obs, false)?;
        }
        let (b1, b2) = match *obs.residues_m {
            [b1, b2] => (b1, b2),
            _ => {
                return Err(AmbiguityError::InvalidObservation(
                    "two residues needed".into(),
                ))
            }
        };
        Ok(self.resolve_pair(b1, b2, obs.prior.map(|p| p.range_m)))
    }
}

fn gcd(a: i64, b: i64) -> i64 {
    if b == 0 {
        a.abs()
    } else {
        gcd(b, a % b)
    }
}

/// The indices of the `T` smallest values of `v` (no NaN: the construction's |δ| are
/// finite) in increasing order, ties to the lower index; fewer when `v` is shorter, the
/// rest `usize::MAX`. The order of `T` rounds of "take the first smallest not yet
/// taken", in one pass (a stable insertion into `T` places): the bucket table's
/// construction ran those rounds per bucket, most of its time.
fn first_by_value<const T: usize>(v: &[f64]) -> [usize; T] {
    debug_assert!(v.iter().all(|x| !x.is_nan()));
    let mut order = [usize::MAX; T];
    let mut kept = [0.0f64; T];
    let mut len = 0usize;
    for (i, &x) in v.iter().enumerate() {
        // (the common case: not below the last of T kept values)
        if len == T && T > 0 && x >= kept[T - 1] {
            continue;
        }
        // after every kept entry not above x (so an equal value keeps its lower index)
        let mut p = len;
        while p > 0 && x < kept[p - 1] {
            p -= 1;
        }
        if p < T {
            let mut q = if len < T { len } else { T - 1 };
            while q > p {
                order[q] = order[q - 1];
                kept[q] = kept[q - 1];
                q -= 1;
            }
            order[p] = i;
            kept[p] = x;
            len = (len + 1).min(T);
        }
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::Prior;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// `first_by_value` gives the order of repeated selection of the first smallest
    /// untaken value (the construction's former loop), ties and short inputs included.
    #[test]
    fn first_by_value_equals_repeated_selection() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(41);
        for case in 0..20_000 {
            let n = rng.random_range(0..=FAST_SCAN_MAX);
            // few distinct values in some cases, so that ties are common
            let levels = if case % 2 == 0 { 4 } else { 1 << 20 };
            let v: Vec<f64> = (0..n)
                .map(|_| rng.random_range(0..levels) as f64 / levels as f64 * 0.5)
                .collect();
            let mut taken = vec![false; n];
            let mut want = [usize::MAX; 4];
            for slot in want.iter_mut().take(4.min(n)) {
                let mut best = usize::MAX;
                for i in 0..n {
                    if !taken[i] && (best == usize::MAX || v[i] < v[best]) {
                        best = i;
                    }
                }
                taken[best] = true;
                *slot = best;
            }
            assert_eq!(first_by_value::<4>(&v), want, "{v:?}");
        }
    }

    /// A literal transcription of SPEC A.4 (a): build every candidate, sort them by
    /// (|δ|, x), take the first two. Deliberately different in shape from the streaming
    /// scan of the resolver.
    #[allow(clippy::too_many_arguments)]
    fn reference(
        l1: f64,
        l2: f64,
        k: i64,
        dt: f64,
        big_delta: f64,
        b1: f64,
        b2: f64,
        d_last: Option<f64>,
    ) -> (Status, Option<(i64, i64)>, f64) {
        let (lo, hi) = if k == -1 {
            (-((dt / l1).floor() as i64), (dt / l2).floor() as i64)
        } else if k == 0 {
            (0, (dt / l2).floor() as i64)
        } else {
            (0, k * (dt / l1).floor() as i64 + (dt / l2).floor() as i64)
        };
        let mut cands: Vec<(f64, i64, i64, i64, f64)> = Vec::new(); // (|δ|, x, n1, n2, δ)
        for x in lo..=hi {
            let nb = (x as f64 * l2 + b2 - b1) / (l1 + k as f64 * l2);
            let n1 = (nb + 0.5).floor() as i64;
            let d = nb - n1 as f64;
            let n2 = x - k * n1;
            if n1 < 0 || n2 < 0 || n1 as f64 * l1 + b1 > dt {
                continue;
            }
            cands.push((d.abs(), x, n1, n2, d));
        }
        cands.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap().then(a.1.cmp(&b.1)));
        match cands.len() {
            0 => (Status::Failed, None, f64::NAN),
            1 => (Status::Fixed, Some((cands[0].2, cands[0].3)), f64::INFINITY),
            _ => {
                let (b, s) = (cands[0], cands[1]);
                let m = (b.4 - s.4).abs();
                if m >= big_delta {
                    (Status::Fixed, Some((b.2, b.3)), m)
                } else if let Some(dl) = d_last {
                    let db = b.2 as f64 * l1 + b1;
                    let ds = s.2 as f64 * l1 + b1;
                    if (db - dl).abs() <= (ds - dl).abs() {
                        (Status::Prior, Some((b.2, b.3)), m)
                    } else {
                        (Status::Prior, Some((s.2, s.3)), m)
                    }
                } else {
                    (Status::Failed, Some((b.2, b.3)), m)
                }
            }
        }
    }

    fn obs<'a>(r: &'a [f64], prior: Option<f64>) -> Observation<'a> {
        Observation {
            residues_m: r,
            sigmas_m: None,
            prior: prior.map(|p| Prior {
                range_m: p,
                sigma_m: 0.0,
            }),
        }
    }

    fn check_same(r: &SeedResolver, b1: f64, b2: f64, d_last: Option<f64>) {
        let [l1, l2] = r.l;
        let got = r.resolve(&obs(&[b1, b2], d_last)).unwrap();
        let (st, n, m) = reference(l1, l2, r.k, r.max_range_m, r.delta, b1, b2, d_last);
        assert_eq!(
            got.status, st,
            "L=({l1},{l2}) k={} B=({b1},{b2}) D_last={d_last:?}",
            r.k
        );
        match n {
            Some((n1, n2)) => {
                assert_eq!(got.n(), &[n1, n2], "L=({l1},{l2}) k={} B=({b1},{b2})", r.k);
                assert_eq!(got.range_m.to_bits(), (n1 as f64 * l1 + b1).to_bits());
            }
            None => assert_eq!(got.n_len, 0),
        }
        assert!(got.margin.to_bits() == m.to_bits() || (got.margin.is_nan() && m.is_nan()));
    }

    /// c/(2f) for f1, f2, f3: 2436.5, 1827.3, 1462.4 m.
    const C: f64 = radnav_core::SPEED_OF_LIGHT_MPS;
    const PAIRS: [(f64, f64); 6] = [
        (2438.0, 1829.0),
        (1829.0, 1463.0),
        (1463.0, 2438.0),
        (C / 123_040.0, C / 164_060.0),
        (C / 164_060.0, C / 205_000.0),
        (C / 205_000.0, C / 123_040.0),
    ];

    #[test]
    fn matches_literal_reference_on_noisy_cases() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0xA4A);
        for &(l1, l2) in &PAIRS {
            for k in [-1, 0, 1, 2, 4, 7] {
                let r = SeedResolver::new(l1, l2, k, 7300.0, 0.05).unwrap();
                for _ in 0..20_000 {
                    let d: f64 = rng.random_range(0.0..7300.0);
                    let s = 0.01 * d;
                    let e1 = s * (rng.random::<f64>() - 0.5) * 3.4;
                    let e2 = s * (rng.random::<f64>() - 0.5) * 3.4;
                    let b1 = (d + e1).rem_euclid(l1);
                    let b2 = (d + e2).rem_euclid(l2);
                    if b1 >= l1 || b2 >= l2 {
                        continue; // rem_euclid can round up to L
                    }
                    let dl = if rng.random::<bool>() {
                        Some(d + rng.random_range(-300.0..300.0))
                    } else {
                        None
                    };
                    check_same(&r, b1, b2, dl);
                }
            }
        }
    }

    /// Exact ties: residues on a coarse grid make many candidates share |δ| exactly, and
    /// D_last halfway between two candidate ranges.
    #[test]
    fn matches_literal_reference_on_exact_ties() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let small: [(f64, f64); 3] = [(4.0, 3.0), (5.0, 4.0), (3.0, 5.0)];
        for &(l1, l2) in small.iter().chain(PAIRS.iter().take(3)) {
            // (below the lcm 12 m of (4, 3): the unambiguous range)
            let dt = if l1 < 10.0 { 11.875 } else { 7300.0 };
            for k in [-1, 0, 1, 4] {
                for big_delta in [0.05, 0.25, 0.5] {
                    let r = SeedResolver::new(l1, l2, k, dt, big_delta).unwrap();
                    let step = if l1 < 10.0 { 0.125 } else { 0.5 };
                    for _ in 0..3_000 {
                        let b1 = step * rng.random_range(0..(l1 / step) as i64) as f64;
                        let b2 = step * rng.random_range(0..(l2 / step) as i64) as f64;
                        let dl = match rng.random_range(0..3) {
                            0 => None,
                            1 => Some(step * rng.random_range(0..(dt / step) as i64) as f64),
                            // halfway between two candidate ranges of L1
                            _ => Some(b1 + l1 * (rng.random_range(0..4) as f64 + 0.5)),
                        };
                        check_same(&r, b1, b2, dl);
                    }
                }
            }
        }
    }

    /// The two-pass fast scan decides exactly as the full scan (the same Resolution, bit
    /// for bit), on uniform residues and on the trial's systematic case — small noise and
    /// D_last on a candidate of the older residue, where the two best candidates meet an
    /// exact tie in real arithmetic — for every pair of the seed's rotation, both in the
    /// printed and in the exact half-wavelengths (600 000 cases per set).
    #[test]
    fn fast_scan_equals_the_full_scan() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0xFA57);
        let mut fast_used = 0usize;
        let mut checked = 0usize;
        for (set, pairs) in [&PAIRS[..3], &PAIRS[3..]].iter().enumerate() {
            for (&(l1, l2), table) in pairs.iter().flat_map(|p| [(p, false), (p, true)]) {
                let mut r = SeedResolver::new(l1, l2, 4, 7300.0, 0.05).unwrap();
                if table {
                    r = r.with_bucket_table(8192);
                    assert!(r.bucket_table_settled_fraction() > 0.9);
                }
                assert!(r.has_fast_scan());
                for i in 0..200_000 {
                    let (b1, b2, dl) = if i % 2 == 0 {
                        (
                            rng.random::<f64>() * l1,
                            rng.random::<f64>() * l2,
                            rng.random::<f64>() * 7300.0,
                        )
                    } else {
                        let d = rng.random::<f64>() * 7000.0;
                        let e1: f64 = 200.0 * (rng.random::<f64>() - 0.5);
                        let e2: f64 = 200.0 * (rng.random::<f64>() - 0.5);
                        let b1 = (d + e1).rem_euclid(l1);
                        let b2 = (d + e2).rem_euclid(l2);
                        if b1 >= l1 || b2 >= l2 {
                            continue;
                        }
                        let n = rng.random_range(0..4) as f64;
                        (b1, b2, n * l1 + b1)
                    };
                    let dl = (i % 5 != 1).then_some(dl);
                    let fast = r.resolve_pair(b1, b2, dl);
                    let full = r.resolve_pair_full_scan(b1, b2, dl);
                    if let Some(d) = dl {
                        let n2 = (full.status != Status::Failed).then_some(full.n[1]);
                        assert_eq!(r.resolve_pair_n2(b1, b2, d), n2, "B=({b1},{b2}) {d}");
                    }
                    assert_eq!(
                        fast.status, full.status,
                        "set {set} L=({l1},{l2}) B=({b1},{b2}) {dl:?}"
                    );
                    assert_eq!(
                        fast.n(),
                        full.n(),
                        "set {set} L=({l1},{l2}) B=({b1},{b2}) {dl:?}"
                    );
                    assert!(
                        fast.range_m.to_bits() == full.range_m.to_bits()
                            || (fast.range_m.is_nan() && full.range_m.is_nan())
                    );
                    assert!(
                        fast.margin.to_bits() == full.margin.to_bits()
                            || (fast.margin.is_nan() && full.margin.is_nan())
                    );
                    let sc = r.scan(b1, b2);
                    fast_used += (sc.second.is_some_and(|c| c.delta.abs() <= 0.45)) as usize;
                    checked += 1;
                }
            }
        }
        assert!(checked > 2_380_000, "{checked}");
        // The fast pass decides nearly everywhere (the fallback is for degenerate cases).
        assert!(fast_used > checked * 99 / 100, "{fast_used} of {checked}");
    }

    /// Exact ties on a coarse grid, many k, bounds and Δ: fast scan = full scan.
    #[test]
    fn fast_scan_equals_the_full_scan_on_exact_ties() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let small: [(f64, f64); 3] = [(4.0, 3.0), (5.0, 4.0), (3.0, 5.0)];
        for &(l1, l2) in small.iter().chain(PAIRS.iter().take(3)) {
            // (below the lcm 12 m of (4, 3): the unambiguous range)
            let dt = if l1 < 10.0 { 11.875 } else { 7300.0 };
            for k in [0, 1, 2, 4] {
                for (big_delta, table) in [(0.05, false), (0.5, false), (0.05, true), (0.5, true)] {
                    let mut r = SeedResolver::new(l1, l2, k, dt, big_delta).unwrap();
                    if table {
                        r = r.with_bucket_table(1024);
                    }
                    let step = if l1 < 10.0 { 0.125 } else { 0.5 };
                    for _ in 0..3_000 {
                        let b1 = step * rng.random_range(0..(l1 / step) as i64) as f64;
                        let b2 = step * rng.random_range(0..(l2 / step) as i64) as f64;
                        let dl = match rng.random_range(0..3) {
                            0 => None,
                            1 => Some(step * rng.random_range(0..(dt / step) as i64) as f64),
                            _ => Some(b1 + l1 * (rng.random_range(0..4) as f64 + 0.5)),
                        };
                        let fast = r.resolve_pair(b1, b2, dl);
                        let full = r.resolve_pair_full_scan(b1, b2, dl);
                        if let Some(d) = dl {
                            let n2 = (full.status != Status::Failed).then_some(full.n[1]);
                            assert_eq!(r.resolve_pair_n2(b1, b2, d), n2, "B=({b1},{b2}) {d}");
                        }
                        assert_eq!(
                            (fast.status, fast.n()),
                            (full.status, full.n()),
                            "L=({l1},{l2}) k={k} B=({b1},{b2}) {dl:?}"
                        );
                        assert!(
                            fast.margin.to_bits() == full.margin.to_bits()
                                || (fast.margin.is_nan() && full.margin.is_nan())
                        );
                    }
                }
            }
        }
    }

    /// The bucket table where it is most exposed: residue differences at the edges of
    /// settled buckets that border an unsettled one (an event lies within that unsettled
    /// bucket, at least 1e-6 m away), for many B1 — the table's answer is the full
    /// scan's, bit for bit, and so is `resolve_pair_n2`.
    #[test]
    fn bucket_table_is_exact_next_to_events() {
        let mut checked = 0usize;
        for &(l1, l2) in &PAIRS {
            for nb in [256usize, 4096] {
                let r = SeedResolver::new(l1, l2, 4, 7300.0, 0.05)
                    .unwrap()
                    .with_bucket_table(nb);
                let t = r.buckets.as_deref().unwrap();
                let w = 1.0 / t.rows.inv_w;
                let settled = |q: usize| t.buckets[q].mode != 0;
                for q in 1..nb - 1 {
                    if !settled(q) || (settled(q - 1) && settled(q + 1)) {
                        continue;
                    }
                    let lo = -l1 + q as f64 * w;
                    let mut cs = Vec::new();
                    for eps in [0.0, 1e-12, 1e-9, 1e-7, 1e-4] {
                        if !settled(q - 1) {
                            cs.push(lo + eps);
                        }
                        if !settled(q + 1) {
                            cs.push(lo + w - eps - 1e-12);
                        }
                    }
                    for c in cs {
                        for m in 0..40 {
                            let b1 = (m as f64 + 0.37) / 40.0 * l1;
                            let b2 = b1 + c;
                            if !(0.0..l2).contains(&b2) {
                                continue;
                            }
                            for dl in [None, Some(b1 + 1.5 * l1), Some(b1 + 0.5 * l1)] {
                                let got = r.resolve_pair(b1, b2, dl);
                                let want = r.resolve_pair_full_scan(b1, b2, dl);
                                assert_eq!(
                                    (got.status, got.n()),
                                    (want.status, want.n()),
                                    "L=({l1},{l2}) nb={nb} q={q} B=({b1},{b2}) {dl:?}"
                                );
                                assert!(
                                    got.margin.to_bits() == want.margin.to_bits()
                                        || (got.margin.is_nan() && want.margin.is_nan())
                                );
                                if let Some(d) = dl {
                                    let n2 = (want.status != Status::Failed).then_some(want.n[1]);
                                    assert_eq!(r.resolve_pair_n2(b1, b2, d), n2);
                                }
                                checked += 1;
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 10_000, "{checked}");
    }

    #[test]
    fn noise_free_residues_give_the_range_for_every_range_below_the_bound() {
        // k = 4 on (f1, f2): δ decides everywhere (candidate spacing 0.0625 > Δ).
        let r = SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.05).unwrap();
        let mut d = 0.0;
        while d < 7300.0 {
            let res = r.resolve(&obs(&[d % 2438.0, d % 1829.0], None)).unwrap();
            assert_eq!(res.status, Status::Fixed, "D = {d}");
            assert!(
                (res.range_m - d).abs() < 1e-9,
                "D = {d}: got {}",
                res.range_m
            );
            d += 0.75;
        }
        // The other pairs fall back on D_last; a prior within a few hundred metres decides.
        for (l1, l2) in [(1829.0, 1463.0), (1463.0, 2438.0)] {
            let r = SeedResolver::new(l1, l2, 4, 7300.0, 0.05).unwrap();
            let mut d = 0.0;
            while d < 7300.0 {
                let res = r.resolve(&obs(&[d % l1, d % l2], Some(d + 150.0))).unwrap();
                assert!(
                    (res.range_m - d).abs() < 1e-9,
                    "L=({l1},{l2}) D = {d}: {res:?}"
                );
                d += 0.75;
            }
        }
    }

    #[test]
    fn documented_edge_cases() {
        // Δ test fails without a prior: failed, best candidate shown.
        let r = SeedResolver::new(1829.0, 1463.0, 4, 7300.0, 0.05).unwrap();
        let res = r
            .resolve(&obs(&[3000.0 % 1829.0, 3000.0 % 1463.0], None))
            .unwrap();
        assert_eq!(res.status, Status::Failed);
        assert!(res.margin < 0.05);
        // With k = 0 and a tiny bound there is a single candidate.
        let r = SeedResolver::new(2438.0, 1829.0, 0, 1000.0, 0.05).unwrap();
        let res = r.resolve(&obs(&[500.0, 500.0], None)).unwrap();
        assert_eq!(res.status, Status::Fixed);
        assert_eq!(res.margin, f64::INFINITY);
        assert_eq!(res.n(), &[0, 0]);
        // No admissible candidate: B1 above the bound.
        let r = SeedResolver::new(2438.0, 1829.0, 4, 100.0, 0.05).unwrap();
        let res = r.resolve(&obs(&[500.0, 500.0], None)).unwrap();
        assert_eq!(res.status, Status::Failed);
        assert_eq!(res.n_len, 0);
        assert!(res.range_m.is_nan());
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(SeedResolver::new(2438.0, 1829.0, -2, 7300.0, 0.05).is_err());
        assert!(SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.0).is_err());
        assert!(SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 1.0).is_err());
        assert!(SeedResolver::new(2438.0, 1829.0, 4, 7300.0, f64::NAN).is_err());
        assert!(SeedResolver::new(0.0, 1829.0, 4, 7300.0, 0.05).is_err());
        assert!(SeedResolver::new(f64::INFINITY, 1829.0, 4, 7300.0, 0.05).is_err());
        assert!(SeedResolver::new(2438.0, 1829.0, 4, f64::NAN, 0.05).is_err());
        assert!(SeedResolver::new(2438.0, 1829.0, 4, 1e12, 0.05).is_err());
        assert!(SeedResolver::new(1829.0, 1829.0, -1, 7300.0, 0.05).is_err());
        let r = SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.05).unwrap();
        assert!(r.resolve(&obs(&[2438.0, 10.0], None)).is_err());
        assert!(r.resolve(&obs(&[-1.0, 10.0], None)).is_err());
        assert!(r.resolve(&obs(&[f64::NAN, 10.0], None)).is_err());
        assert!(r.resolve(&obs(&[1.0], None)).is_err());
        assert!(r.resolve(&obs(&[1.0, 2.0, 3.0], None)).is_err());
        assert!(r.resolve(&obs(&[1.0, 2.0], Some(f64::NAN))).is_err());
    }
}
