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
//! [`SeedResolver::scan`] is this scan, literally, and `SeedResolver::decide` steps 4–5:
//! the only code that decides. [`SeedResolver::resolve_pair`] reaches the same answer
//! through the accelerators of `accel` (a bucket table, a grid stage, a two-pass scan),
//! each of which returns exactly the scan's best and second or hands the pair on.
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

mod accel;
#[cfg(test)]
mod tests;

use crate::error::Param;
use crate::fastmath::floor_exact;
pub(crate) use accel::BucketRows;
use accel::{BucketTable, GRID_MAX};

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

/// The scan's parameters: the integer k, the margin Δ and the range bound D̃ (SPEC A.4 (a)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedParams {
    /// The seed's integer k (≥ −1).
    pub k: i64,
    /// The margin Δ, in (0, 1).
    pub delta: f64,
    /// The range bound D̃, m.
    pub max_range_m: f64,
}

impl SeedParams {
    /// The values of the seed's simulation (SPEC A.4 (a), A.7): k = 4, Δ = 0.05,
    /// D̃ = 7300 m. The single source for every default that means "the seed's scan".
    pub const PAPER: SeedParams = SeedParams {
        k: 4,
        delta: 0.05,
        max_range_m: 7300.0,
    };
}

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
        check_half_wavelengths(&[l1_m, l2_m], Param::HalfWavelengths)?;
        if k < -1 {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::K,
                reason: format!("must be an integer ≥ -1, got {k}"),
            });
        }
        check_max_range(max_range_m)?;
        check_unambiguous(&[l1_m, l2_m], max_range_m)?;
        if !(delta > 0.0 && delta < 1.0) {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::Delta,
                reason: format!("must lie in (0, 1), got {delta}"),
            });
        }
        let q1 = (max_range_m / l1_m).floor();
        let q2 = (max_range_m / l2_m).floor();
        let limit = MAX_SEED_CANDIDATES as f64;
        if q1 > limit || q2 > limit {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::MaxRange,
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
                    param: Param::K,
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
                param: Param::K,
                reason: format!(
                    "L1 + k·L2 = {den} (k = {k}, L1 = {l1_m}, L2 = {l2_m}): no scan possible"
                ),
            });
        }
        // The accelerators' tables (accel.rs): the two-pass scan's and the grid stage's.
        let (fast_n, x_l2, x_f) = accel::fast_scan_tables(x_lo, x_hi, k, l1_m, l2_m, den);
        let (grid_g, grid_slot, grid_bound) = accel::grid_tables(fast_n, x_lo, x_hi, l2_m, den);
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

    /// [`Self::new`] with the parameters `p` (e.g. [`SeedParams::PAPER`]).
    pub fn with_params(l1_m: f64, l2_m: f64, p: SeedParams) -> Result<Self, AmbiguityError> {
        Self::new(l1_m, l2_m, p.k, p.max_range_m, p.delta)
    }

    /// The scan's parameters.
    pub fn params(&self) -> SeedParams {
        SeedParams {
            k: self.k,
            delta: self.delta,
            max_range_m: self.max_range_m,
        }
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

    #[cfg(any(test, feature = "bench-internals"))]
    /// [`Self::resolve_pair`] by the full scan of every candidate ([`Self::scan`]): the
    /// reference the fast scan is tested against (same answer, slower).
    pub fn resolve_pair_full_scan(&self, b1: f64, b2: f64, d_last: Option<f64>) -> Resolution {
        let scan = self.scan(b1, b2);
        self.decide(&scan, b1, d_last)
    }

    /// Steps 4–5 given the scan and D_last (if any), for residue `b1`.
    #[inline]
    pub(super) fn decide(&self, scan: &SeedScan, b1: f64, d_last: Option<f64>) -> Resolution {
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
