//! Pairwise robust CRT, the statistical trial's `crt` method (SPEC A.4 (b) for two
//! frequencies).

use super::{AmbiguityError, Observation, Resolution, Resolver, SeedParams, Status, MAX_FREQS};
use crate::error::Param;
use crate::fastmath::round_half_away_small;
use radnav_core::integer::near_ratio;

/// The near-integer ratio L1 : L2 ≈ p : q (coprime, q ≤ 12, relative mismatch below
/// 1e-3) and the pair's largest common step M = (L1/p + L2/q)/2 (SPEC A.4: 609.6 m for
/// 2438 : 1829 = 4 : 3; 365.8 m for 1829 : 1463 = 5 : 4; 487.7 m for 1463 : 2438 = 3 : 5).
/// The printed half-wavelengths are only close to the ratios; the mean of the two steps
/// is used (they differ by 0.17 m out of 609 for (f1,f2)).
pub fn common_step_m(l1_m: f64, l2_m: f64) -> Result<(i64, i64, f64), AmbiguityError> {
    near_ratio(l1_m, l2_m, 12, 1e-3).ok_or_else(|| AmbiguityError::InvalidParameter {
        param: Param::HalfWavelengths,
        reason: format!("{l1_m} m : {l2_m} m is not close to a ratio of integers ≤ 12"),
    })
}

/// Pairwise robust CRT on two residues (SPEC A.4 (b) for two frequencies): with
/// L1 ≈ p·M, L2 ≈ q·M (p, q coprime), n1·p − n2·q = r is recovered by rounding,
/// r = round((B2 − B1)/M), then n1 ≡ r·p⁻¹ (mod q) in [0, q), n2 = (n1·p − r)/q (shifted
/// by one period (q, p) if negative). Exact while |ε1 − ε2| < M/2 and D below the lcm
/// p·q·M; the failure probability is exactly the pairwise formula. The range is the
/// newer measurement's n2·L2 + B2; `margin` is M/2 − |B2 − B1 − r·M| (m), the distance
/// from the edge of the guaranteed region.
#[derive(Debug, Clone, PartialEq)]
pub struct PairCrt {
    l: [f64; 2],
    p: i64,
    q: i64,
    m: f64,
    /// p⁻¹ mod q.
    p_inv: i64,
    /// n2 of [`Self::solve`] for r = −R ..= R, R = [`Self::r_max`] (the r of residues
    /// in [0, L) lie in [−p, q]).
    n2_of_r: Vec<i64>,
}

impl PairCrt {
    /// A resolver for older `l1_m`, newer `l2_m`, for ranges up to the seed's bound
    /// D̃ = [`SeedParams::PAPER`]`.max_range_m` (the statistical trial's); see
    /// [`Self::with_max_range`].
    pub fn new(l1_m: f64, l2_m: f64) -> Result<Self, AmbiguityError> {
        Self::with_max_range(l1_m, l2_m, SeedParams::PAPER.max_range_m)
    }

    /// A resolver for older `l1_m`, newer `l2_m`, for ranges up to `max_range_m`:
    /// refused (an error with the numbers) when the pair's unambiguous range does not
    /// exceed the bound — equal or near-equal half-wavelengths, or an lcm p·q·M at or
    /// below it — since ranges past the lcm would be answered modulo it.
    pub fn with_max_range(l1_m: f64, l2_m: f64, max_range_m: f64) -> Result<Self, AmbiguityError> {
        super::check_half_wavelengths(&[l1_m, l2_m], Param::HalfWavelengths)?;
        super::check_max_range(max_range_m)?;
        super::check_unambiguous(&[l1_m, l2_m], max_range_m)?;
        let (p, q, m) = common_step_m(l1_m, l2_m)?;
        let lcm_m = (p * q) as f64 * m;
        if lcm_m <= max_range_m {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::HalfWavelengths,
                reason: format!(
                    "{l1_m} m : {l2_m} m ≈ {p} : {q} has the unambiguous range p·q·M = \
                     {lcm_m:.1} m, not above the range bound {max_range_m} m"
                ),
            });
        }
        let p_inv = (0..q)
            .find(|&i| (i * p).rem_euclid(q) == 1 % q)
            .unwrap_or(0);
        let mut c = Self {
            l: [l1_m, l2_m],
            p,
            q,
            m,
            p_inv,
            n2_of_r: Vec::new(),
        };
        let r_max = c.r_max();
        c.n2_of_r = (-r_max..=r_max).map(|r| c.n_of_r(r).1).collect();
        Ok(c)
    }

    /// The largest |r| the table [`Self::n2_of_r`] covers: p + q + 1.
    pub(crate) fn r_max(&self) -> i64 {
        self.p + self.q + 1
    }

    /// The pair step M (m).
    #[cfg(test)]
    pub(crate) fn step_m(&self) -> f64 {
        self.m
    }

    /// (n1, n2) for the rounded difference r.
    #[inline]
    fn n_of_r(&self, r: i64) -> (i64, i64) {
        let mut n1 = (r * self.p_inv).rem_euclid(self.q);
        let mut n2 = (n1 * self.p - r).div_euclid(self.q);
        if n2 < 0 {
            n1 += self.q;
            n2 += self.p;
        }
        (n1, n2)
    }

    /// n2 of [`Self::solve`], bit for bit, without its integer divisions or a libm
    /// `round` when its table (r = −R ..= R) covers the residues; other x (|r| > R, NaN) by
    /// `solve`.
    #[inline]
    pub(crate) fn solve_n2(&self, b1: f64, b2: f64) -> i64 {
        match self.table_n2(b1, b2) {
            (n2, true) => n2,
            _ => self.solve(b1, b2).1,
        }
    }

    /// The table route of [`Self::solve_n2`], branch-free (the statistical trial's lanes
    /// run it over a lane group of descents at once): r = round((B2 − B1)/M) half away
    /// from zero as ±(⌊a⌋ + [a − ⌊a⌋ ≥ ½]), a = |x| (exact for a < 2⁵¹), then n2 from the
    /// table over r; and whether |r| ≤ R (false also for NaN), i.e. whether that n2 is
    /// `solve`'s.
    #[inline(always)]
    pub(crate) fn table_n2(&self, b1: f64, b2: f64) -> (i64, bool) {
        let r = round_half_away_small((b2 - b1) / self.m);
        let r_max = self.r_max();
        let inside = r.abs() <= r_max as f64;
        let i = crate::fastmath::rint_to_int(if inside { r } else { 0.0 }) + r_max;
        // (the table has 2R + 1 ≥ 5 entries by construction, so i ∈ [0, 2R] when inside;
        // the clamp keeps an outside lane's index in range without a branch, and a
        // caller that checks `!table_is_empty()` before a loop of these lets the
        // compiler drop the bound check)
        let t = &self.n2_of_r;
        let n2 = t[(i.max(0) as usize).min(t.len().saturating_sub(1))];
        (n2, inside)
    }

    /// Whether the table of [`Self::table_n2`] is empty (never, by construction).
    #[inline(always)]
    pub(crate) fn table_is_empty(&self) -> bool {
        self.n2_of_r.is_empty()
    }

    /// (n1, n2, margin) for residues b1 (older), b2 (newer).
    #[inline]
    pub fn solve(&self, b1: f64, b2: f64) -> (i64, i64, f64) {
        let x = (b2 - b1) / self.m;
        let r = x.round() as i64;
        let (n1, n2) = self.n_of_r(r);
        (n1, n2, 0.5 * self.m - (x - r as f64).abs() * self.m)
    }
}

impl Resolver for PairCrt {
    fn half_wavelengths_m(&self) -> &[f64] {
        &self.l
    }
    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
        let r = obs.residues_m;
        if r.len() != 2 || !(r[0] >= 0.0 && r[0] < self.l[0] && r[1] >= 0.0 && r[1] < self.l[1]) {
            return Err(AmbiguityError::InvalidObservation(format!(
                "pair CRT needs two residues in [0, L), got {r:?}"
            )));
        }
        let (n1, n2, margin) = self.solve(r[0], r[1]);
        let mut n = [0i64; MAX_FREQS];
        n[0] = n1;
        n[1] = n2;
        Ok(Resolution {
            range_m: n2 as f64 * self.l[1] + r[1],
            n,
            n_len: 2,
            status: Status::Fixed,
            margin,
        })
    }
}
