//! The accelerators of the seed's scan. Each returns exactly the scan's best and second
//! (so [`SeedResolver::decide`] decides as on the full scan) or hands the residue pair to
//! the next: [`SeedResolver::resolve_pair`] (behind
//! [`Resolver::resolve`](super::Resolver::resolve) and the statistical trial) asks the
//! bucket table first, then the grid stage, then the two-pass scan, and falls back on the
//! full scan. They apply when the scan has at most [`FAST_SCAN_MAX`] candidates and k ≥ 0.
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

use super::{keep_best_two, SeedCandidate, SeedResolver, SeedScan, FAST_SCAN_MAX};
use crate::ambiguity::{Resolution, Status, MAX_FREQS};
use crate::fastmath::{floor_exact, floor_small, rint_small, rint_to_int};
use radnav_core::integer::gcd;

/// The largest grid period G of the grid stage.
pub(super) const GRID_MAX: usize = 64;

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
pub(super) struct Bucket {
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
    pub(super) mode: u8,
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
pub(super) struct BucketTable {
    pub(super) buckets: Vec<Bucket>,
    pub(super) rows: BucketRows,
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

/// The two-pass scan's tables: the number of candidates (0: off — k = −1, more than
/// [`FAST_SCAN_MAX`] candidates, or |n̄1| above 1e3, where the approximate n̄1' is no
/// longer within 1e-12 of the exact one), and x·L2 and x as f64 for each x of the scan
/// range (padded with NaN: a padded lane is never admissible).
pub(super) fn fast_scan_tables(
    x_lo: i64,
    x_hi: i64,
    k: i64,
    l1_m: f64,
    l2_m: f64,
    den: f64,
) -> (usize, [f64; 256], [f64; 256]) {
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
    (fast_n, x_l2, x_f)
}

/// The grid stage's tables (module docs): α = L2/(L1 + k·L2) ≈ P/G with the x·P mod G
/// distinct over the scan (nx ≤ G, gcd(P, G) = 1) and a drift G·|α − P/G|·max|x| ≤ 0.05
/// of a grid step; (G, the candidate index on each residue class over three periods,
/// the certificate bound (2 − drift)/G). G = 0: off (no fast scan, or no such P/G).
pub(super) fn grid_tables(
    fast_n: usize,
    x_lo: i64,
    x_hi: i64,
    l2_m: f64,
    den: f64,
) -> (usize, [u8; 3 * GRID_MAX], f64) {
    let nx = (x_hi - x_lo + 1) as usize;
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
    (grid_g, grid_slot, grid_bound)
}

impl SeedResolver {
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

    #[cfg(any(test, feature = "bench-internals"))]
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
        let [l1, l2] = self.l;
        let alpha = l2 / self.den;
        let ax: Vec<f64> = (0..self.fast_n).map(|i| alpha * self.x_f[i]).collect();
        let relevant = self.relevant_events(&ax)?;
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
            if let Some(b) = self.settled_bucket(&ax, (c_lo + 0.5 * w) / self.den) {
                *bk = b;
            }
        }
        let rows = buckets.iter().map(bucket_row).collect();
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

    /// The events (module docs) in β = c/(L1 + k·L2) over the table's span, sorted: the
    /// peaks of |δ_i| (n1 changes) and the points where |δ_i| = |δ_j| (midpoints of the
    /// zeros, mod ½), of candidates that rank among the [`BUCKET_TOP`] best there. None
    /// when two candidates have (nearly) the same zero: they keep a (nearly) constant |δ|
    /// difference, and no bucket could certify their order. `ax[i]` = α·x_i.
    fn relevant_events(&self, ax: &[f64]) -> Option<Vec<f64>> {
        let [l1, l2] = self.l;
        let n = ax.len();
        let zero = |i: usize| (-ax[i]).rem_euclid(1.0);
        for i in 0..n {
            for j in i + 1..n {
                let d = (zero(i) - zero(j)).rem_euclid(1.0);
                if d.min(1.0 - d) < 1e-6 {
                    return None;
                }
            }
        }
        // Events mod 1 in β, with the candidates involved (i = j: a peak of |δ_i|).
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
                let pe = if i == j { 0.5 } else { abs_delta(ax, i, e) };
                let rank = (0..n)
                    .filter(|&q| q != i && q != j && abs_delta(ax, q, e) < pe - 1e-9)
                    .count();
                if rank < BUCKET_TOP {
                    relevant.push(e);
                }
            }
        }
        relevant.sort_by(f64::total_cmp);
        Some(relevant)
    }

    /// The bucket whose interval has no relevant event, evaluated at its centre β = `mid`:
    /// the first two admissible (n1, n2 ≥ 0) of the [`BUCKET_TOP`] candidates by (|δ|, x)
    /// and whether Δ decides. None (not settled) when fewer than two are admissible, the
    /// margin lies within 1e-9 of Δ, or an integer is too large for the table.
    fn settled_bucket(&self, ax: &[f64], mid: f64) -> Option<Bucket> {
        let [l1, _] = self.l;
        let n = ax.len();
        let mut ph = [0.0f64; FAST_SCAN_MAX];
        for (i, p) in ph.iter_mut().enumerate().take(n) {
            *p = abs_delta(ax, i, mid);
        }
        let order = first_by_value::<BUCKET_TOP>(&ph[..n]);
        let cand = |i: usize| {
            let v = ax[i] + mid;
            let n1 = floor_exact(v + 0.5);
            (n1, self.x_f[i] - self.k_f * n1, v - n1)
        };
        let mut adm = [0usize; 2];
        let mut n_adm = 0usize;
        for &i in &order[..BUCKET_TOP.min(n)] {
            let (n1, n2, _) = cand(i);
            if n1 >= 0.0 && n2 >= 0.0 && n_adm < 2 {
                adm[n_adm] = i;
                n_adm += 1;
            }
        }
        if n_adm < 2 {
            return None;
        }
        let ((n1b, n2b, db), (n1s, n2s, ds)) = (cand(adm[0]), cand(adm[1]));
        let margin = (db - ds).abs();
        let mode = if margin >= self.delta + 1e-9 {
            BUCKET_FIXED
        } else if margin <= self.delta - 1e-9 {
            BUCKET_PRIOR
        } else {
            return None;
        };
        if [n1b, n2b, n1s, n2s].iter().any(|v| v.abs() > 1e6) {
            return None;
        }
        Some(Bucket {
            nl_b: n1b * l1,
            nl_s: n1s * l1,
            n1_b: n1b as i32,
            n2_b: n2b as i32,
            n1_s: n1s as i32,
            n2_s: n2s as i32,
            i_b: adm[0] as u8,
            i_s: adm[1] as u8,
            mode,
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
    /// The bucket-table route of [`Self::resolve_pair`] (None: not settled by the table,
    /// or no table), small enough to inline into every caller.
    #[inline(always)]
    pub(super) fn resolve_pair_table(
        &self,
        b1: f64,
        b2: f64,
        d_last: Option<f64>,
    ) -> Option<Resolution> {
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
    pub(super) fn resolve_pair_untabled(
        &self,
        b1: f64,
        b2: f64,
        d_last: Option<f64>,
    ) -> Resolution {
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

    #[cfg(any(test, feature = "bench-internals"))]
    /// Whether [`Self::resolve_pair`] uses the two-pass fast scan (else the full scan).
    pub fn has_fast_scan(&self) -> bool {
        self.fast_n > 0
    }
}

/// Candidates ranked per bucket: events of candidates below this rank are relevant.
const BUCKET_TOP: usize = 4;

/// |δ_i| at β for the candidate with α·x_i = `ax[i]` (real arithmetic to ~1e-15; the
/// events are padded by 1e-10).
fn abs_delta(ax: &[f64], i: usize, beta: f64) -> f64 {
    let v = ax[i] + beta;
    (v - floor_exact(v + 0.5)).abs()
}

/// The n2 route's row of a bucket ([`BucketRows`]): an unsettled bucket has D = +∞, a
/// fixed one takes its best whatever D_last (n2_b in both halves).
fn bucket_row(b: &Bucket) -> BucketRow {
    match b.mode {
        0 => BucketRow {
            nl_b: f64::INFINITY,
            nl_s: f64::INFINITY,
            n2: 0,
            _pad: 0,
        },
        mode => {
            let second = if mode == BUCKET_FIXED { b.n2_b } else { b.n2_s };
            BucketRow {
                nl_b: b.nl_b,
                nl_s: b.nl_s,
                n2: u64::from(b.n2_b as u32) | u64::from(second as u32) << 32,
                _pad: 0,
            }
        }
    }
}

/// The indices of the `T` smallest values of `v` (no NaN: the construction's |δ| are
/// finite) in increasing order, ties to the lower index; fewer when `v` is shorter, the
/// rest `usize::MAX`. The order of `T` rounds of "take the first smallest not yet
/// taken", in one pass (a stable insertion into `T` places): the bucket table's
/// construction ran those rounds per bucket, most of its time.
pub(super) fn first_by_value<const T: usize>(v: &[f64]) -> [usize; T] {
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
