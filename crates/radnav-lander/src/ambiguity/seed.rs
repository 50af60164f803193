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

use super::{
    check_half_wavelengths, check_max_range, check_observation, AmbiguityError, Observation,
    Resolution, Resolver, Status, MAX_FREQS,
};

/// The largest number of candidates x one scan may visit (a guard against absurd
/// parameters such as D̃ = 1e12 m).
pub const MAX_SEED_CANDIDATES: i64 = 1_000_000;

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
    x_l2: [f64; FAST_SCAN_MAX + 1],
    x_f: [f64; FAST_SCAN_MAX + 1],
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
}

/// The largest grid period G of the grid stage.
const GRID_MAX: usize = 64;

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
        let mut x_l2 = [f64::NAN; FAST_SCAN_MAX + 1];
        let mut x_f = [f64::NAN; FAST_SCAN_MAX + 1];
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

    /// The grid stage (module docs): visit the four residue classes nearest to the one
    /// where δ = 0, and certify that every other candidate has |δ| above the second best.
    /// None: not certified (the caller scans).
    #[inline]
    fn grid_top2(&self, b1: f64, b2: f64) -> Option<SeedScan> {
        let [l1, _] = self.l;
        let c = b2 - b1;
        let g = self.grid_gf;
        // t = (−G·β) mod G, β = (B2 − B1)/den: the class j where δ would vanish.
        let u = -(c * self.inv_den) * g;
        let t = u - g * floor_small(u * self.grid_inv_g);
        let j0 = floor_small(t);
        // Classes j0 − 1 … j0 + 2 (j0 ∈ [−1, G] after rounding; the table has 3 periods;
        // an empty class points at a NaN lane, never admissible).
        let base =
            (j0 as i64 + self.grid_g as i64 - 1).clamp(0, 2 * self.grid_g as i64 - 1) as usize;
        let mut a = [f64::INFINITY; 4];
        let mut idx = [0usize; 4];
        for o in 0..4 {
            let i = self.grid_slot[base + o] as usize;
            let nb = (self.x_l2[i] + c) * self.inv_den;
            let n1 = rint_small(nb);
            let d = (nb - n1).abs();
            let n2 = self.x_f[i] - self.k_f * n1;
            let ok = (n1 >= 0.0) & (n2 >= 0.0) & (n1 * l1 + b1 <= self.max_range_m);
            a[o] = if ok { d } else { f64::INFINITY };
            idx[o] = i;
        }
        // The two smallest, with their candidates (selects, no branches).
        let (mut m1, mut m2) = (f64::INFINITY, f64::INFINITY);
        let (mut i1, mut i2) = (0usize, 0usize);
        for o in 0..4 {
            let v = a[o];
            let lt1 = v < m1;
            let lt2 = v < m2;
            // new second: old best when v < m1, v when m1 ≤ v < m2, else unchanged
            m2 = if lt1 {
                m1
            } else if lt2 {
                v
            } else {
                m2
            };
            i2 = if lt1 {
                i1
            } else if lt2 {
                idx[o]
            } else {
                i2
            };
            m1 = if lt1 { v } else { m1 };
            i1 = if lt1 { idx[o] } else { i1 };
        }
        if m2.is_nan() || m2 >= self.grid_bound {
            return None;
        }
        let thr = m2 + 1e-9;
        let near = a.iter().filter(|&&v| v <= thr).count();
        if m2 - m1 > 1e-9 && near == 2 {
            // Clearly ordered (no third candidate near the second either): the best and
            // second are these two, whatever the rounding
            // of the exact evaluation (|δ − δ'| ≤ 1e-12), and equally admissible there
            // (same n1 away from |δ| = ½, same n2, the same bound test).
            let cand = |i: usize| {
                let x = self.x_lo + i as i64;
                let n1_bar = (self.x_l2[i] + b2 - b1) / self.den;
                let n1_f = floor_small(n1_bar + 0.5);
                let n1 = n1_f as i64;
                SeedCandidate {
                    x,
                    n1_bar,
                    n1,
                    n2: x - self.k * n1,
                    delta: n1_bar - n1_f,
                }
            };
            return Some(SeedScan {
                best: Some(cand(i1)),
                second: Some(cand(i2)),
                admissible: 2,
            });
        }
        // Near tie: every candidate within reach of the second, exactly, in increasing x.
        let mut keep = [0u8; 4];
        let mut nk = 0usize;
        for o in 0..4 {
            if a[o] <= thr {
                let mut p = nk;
                while p > 0 && keep[p - 1] as usize > idx[o] {
                    keep[p] = keep[p - 1];
                    p -= 1;
                }
                keep[p] = idx[o] as u8;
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
            let x = self.x_lo + i as i64;
            // The SPEC's operation order, literally: ((x·L2) + B2) − B1, then ÷ (L1 + k·L2).
            let n1_bar = (self.x_l2[i] + b2 - b1) / self.den;
            let n1_f = floor_small(n1_bar + 0.5);
            let delta = n1_bar - n1_f;
            let n1 = n1_f as i64;
            let n2 = x - self.k * n1;
            if n1 < 0 || n2 < 0 || n1_f * l1 + b1 > dt {
                continue;
            }
            let cand = SeedCandidate {
                x,
                n1_bar,
                n1,
                n2,
                delta,
            };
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
    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
        check_observation(&self.l, obs, false)?;
        let (b1, b2) = (obs.residues_m[0], obs.residues_m[1]);
        Ok(self.resolve_pair(b1, b2, obs.prior.map(|p| p.range_m)))
    }
}

/// rint(v) (nearest, ties to even) exactly for |v| < 2⁵¹ (NaN stays NaN), by the
/// 2⁵²+2⁵¹ trick: the sum lies in [2⁵², 2⁵³), where the spacing of f64 is 1.
#[inline(always)]
fn rint_small(v: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    (v + MAGIC) - MAGIC
}

/// ⌊v⌋ exactly for |v| < 2⁵¹ (NaN stays NaN), without a libm call: [`rint_small`]
/// corrected by one when it rounded up — a 0/1 subtraction, not a branch (the rounding
/// direction is random data, a branch would be mispredicted half the time).
#[inline(always)]
fn floor_small(v: f64) -> f64 {
    let r = rint_small(v);
    r - f64::from(u8::from(r > v))
}

/// ⌊v⌋ exactly for every v: [`floor_small`] for |v| < 2⁵¹, `floor` beyond (and for NaN).
#[inline(always)]
fn floor_exact(v: f64) -> f64 {
    if v.abs() < 2_251_799_813_685_248.0 {
        floor_small(v)
    } else {
        v.floor()
    }
}

fn gcd(a: i64, b: i64) -> i64 {
    if b == 0 {
        a.abs()
    } else {
        gcd(b, a % b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::Prior;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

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
            let dt = if l1 < 10.0 { 12.0 } else { 7300.0 };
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
            for &(l1, l2) in pairs.iter() {
                let r = SeedResolver::new(l1, l2, 4, 7300.0, 0.05).unwrap();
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
        assert!(checked > 1_190_000, "{checked}");
        // The fast pass decides nearly everywhere (the fallback is for degenerate cases).
        assert!(fast_used > checked * 99 / 100, "{fast_used} of {checked}");
    }

    /// Exact ties on a coarse grid, many k, bounds and Δ: fast scan = full scan.
    #[test]
    fn fast_scan_equals_the_full_scan_on_exact_ties() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let small: [(f64, f64); 3] = [(4.0, 3.0), (5.0, 4.0), (3.0, 5.0)];
        for &(l1, l2) in small.iter().chain(PAIRS.iter().take(3)) {
            let dt = if l1 < 10.0 { 12.0 } else { 7300.0 };
            for k in [0, 1, 2, 4] {
                for big_delta in [0.05, 0.5] {
                    let r = SeedResolver::new(l1, l2, k, dt, big_delta).unwrap();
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
