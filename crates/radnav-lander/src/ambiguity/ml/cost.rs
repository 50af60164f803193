//! The cost models of the `ml` search: absolute sigmas given ([`Given`]) or relative
//! sigmas ([`Relative`]), each with an optional prior. Both give the incremental cost the
//! walk updates one component at a time and the exact (two-pass) cost every decision is
//! taken on.

#[cfg(test)]
use super::check_ml_ranges;
use super::MlResolver;
use crate::ambiguity::Observation;
#[cfg(test)]
use crate::ambiguity::{check_observation, AmbiguityError, MAX_FREQS};
use radnav_core::special::fast_ln;

/// One evaluated candidate.
#[derive(Clone, Copy)]
pub(super) struct Cand<const N: usize> {
    pub(super) n: [i64; N],
    pub(super) cost: f64,
    pub(super) chi2: f64,
    pub(super) range_m: f64,
}

/// A cost model: absolute sigmas given, or relative sigmas. `Acc` holds the running sums
/// the walk updates when one component steps up by L_j.
pub(super) trait Model<const N: usize> {
    type Acc: Copy;
    fn init(&self, y: &[f64; N]) -> Self::Acc;
    fn step(&self, acc: &mut Self::Acc, j: usize, y_old: f64);
    fn cost(&self, acc: &Self::Acc) -> f64;
    /// Exact (two-pass) cost, χ² and range of the vector with ranges y.
    fn exact(&self, y: &[f64; N]) -> (f64, f64, f64);
    /// The q_i = L_i²/(4σ_i²) bound and the cost level below which an off-walk vector
    /// could lie inside the window, given the best (cost, χ², range).
    fn q_bound(&self, best: (f64, f64, f64), window: f64) -> ([f64; N], f64);
    /// The largest residue sigma, m (sets the walk's reach past D̃).
    fn sigma_top(&self) -> f64;
    /// χ² of the residues alone about their own (clipped) weighted mean, no prior.
    fn data_chi2(&self, y: &[f64; N]) -> f64;
}

/// Absolute sigmas (w_i = 1/σ_i²) with an optional prior (w_p, D_pred).
pub(super) struct Given<const N: usize> {
    pub(super) l: [f64; N],
    pub(super) w: [f64; N],
    pub(super) wl: [f64; N],
    pub(super) wt: f64,
    pub(super) inv_wt: f64,
    pub(super) wp: f64,
    pub(super) dp: f64,
    pub(super) dmax: f64,
}

#[derive(Clone, Copy)]
pub(super) struct GivenAcc {
    pub(super) s1: f64,
    pub(super) s2: f64,
}

impl<const N: usize> Given<N> {
    /// [`Model::exact`]'s (cost, range) without a prior (w_p = 0, the fast path's case):
    /// the prior term w_p·(D − D_p)² is +0 there, and each w·(y − D)² is +0 or positive
    /// (y − D is never −0), so the sum started at the first of these has the same bits —
    /// and the compiler, held to signed zeros, would not drop the term itself.
    #[inline(always)]
    pub(super) fn exact_no_prior(&self, y: &[f64; N]) -> (f64, f64) {
        debug_assert!(self.wp == 0.0);
        let mut s1 = self.wp * self.dp;
        for i in 0..N {
            s1 += self.w[i] * y[i];
        }
        let d = clamp_range(s1 * self.inv_wt, self.dmax);
        let mut c = self.w[0] * (y[0] - d) * (y[0] - d);
        for i in 1..N {
            c += self.w[i] * (y[i] - d) * (y[i] - d);
        }
        (c, d)
    }
}

impl<const N: usize> Model<N> for Given<N> {
    type Acc = GivenAcc;
    #[inline(always)]
    fn init(&self, y: &[f64; N]) -> GivenAcc {
        let mut s1 = self.wp * self.dp;
        let mut s2 = self.wp * self.dp * self.dp;
        for i in 0..N {
            s1 += self.w[i] * y[i];
            s2 += self.w[i] * y[i] * y[i];
        }
        GivenAcc { s1, s2 }
    }
    #[inline(always)]
    fn step(&self, a: &mut GivenAcc, j: usize, y_old: f64) {
        a.s1 += self.wl[j];
        a.s2 += self.wl[j] * (2.0 * y_old + self.l[j]);
    }
    #[inline(always)]
    fn cost(&self, a: &GivenAcc) -> f64 {
        // Σw(y − D)² + w_p(D − D_p)² = s2 − 2D·s1 + D²·W. (`clamp` and `clamp_range` agree
        // for dmax ≥ 0; `clamp` gives the walk's loop the shorter code.)
        let d = (a.s1 * self.inv_wt).clamp(0.0, self.dmax);
        a.s2 + d * (d * self.wt - 2.0 * a.s1)
    }
    #[inline(always)]
    fn exact(&self, y: &[f64; N]) -> (f64, f64, f64) {
        let mut s1 = self.wp * self.dp;
        for i in 0..N {
            s1 += self.w[i] * y[i];
        }
        let d = clamp_range(s1 * self.inv_wt, self.dmax);
        let mut c = self.wp * (d - self.dp) * (d - self.dp);
        for i in 0..N {
            c += self.w[i] * (y[i] - d) * (y[i] - d);
        }
        (c, c, d)
    }
    fn q_bound(&self, best: (f64, f64, f64), window: f64) -> ([f64; N], f64) {
        let mut q = [0.0; N];
        for i in 0..N {
            q[i] = 0.25 * self.w[i] * self.l[i] * self.l[i];
        }
        (q, best.0 + window)
    }
    fn sigma_top(&self) -> f64 {
        let wmin = self.w.iter().fold(f64::INFINITY, |a, &x| a.min(x));
        1.0 / wmin.sqrt()
    }
    #[inline(always)]
    fn data_chi2(&self, y: &[f64; N]) -> f64 {
        let (mut sw, mut swy) = (0.0, 0.0);
        for i in 0..N {
            sw += self.w[i];
            swy += self.w[i] * y[i];
        }
        let d = clamp_range(swy / sw, self.dmax);
        (0..N).map(|i| self.w[i] * (y[i] - d) * (y[i] - d)).sum()
    }
}

/// Relative sigmas σ = σ_rel·clamp(D̄, D_min, D_cap), with an optional prior.
pub(super) struct Relative<const N: usize> {
    pub(super) l: [f64; N],
    pub(super) rel: f64,
    pub(super) dmin: f64,
    pub(super) dcap: f64,
    pub(super) wp: f64,
    pub(super) dp: f64,
    pub(super) dmax: f64,
}

#[derive(Clone, Copy)]
pub(super) struct RelAcc {
    pub(super) sy: f64,
    pub(super) syy: f64,
}

impl<const N: usize> Relative<N> {
    /// (cost, χ², D) from Σy, Σy² of one vector.
    #[inline(always)]
    fn cost_of_sums(&self, sy: f64, syy: f64) -> (f64, f64, f64) {
        let nf = N as f64;
        let sig = self.rel * (sy * (1.0 / nf)).clamp(self.dmin, self.dcap);
        let s2 = sig * sig;
        // D* = (Σy/σ² + w_p·D_p)/(N/σ² + w_p), written with one division.
        let ws = self.wp * s2;
        let d = ((sy + ws * self.dp) / (nf + ws)).clamp(0.0, self.dmax);
        let r2 = (syy - 2.0 * d * sy + nf * d * d).max(0.0);
        let chi2 = r2 / s2 + self.wp * (d - self.dp) * (d - self.dp);
        // −2 ln of the marginal likelihood, constants dropped: χ² + ln(σ^(2N−2)·(N + w_p σ²)).
        let norm = fast_ln(s2.powi(N as i32 - 1) * (nf + ws));
        (chi2 + norm, chi2, d)
    }
}

impl<const N: usize> Model<N> for Relative<N> {
    type Acc = RelAcc;
    #[inline(always)]
    fn init(&self, y: &[f64; N]) -> RelAcc {
        let (mut sy, mut syy) = (0.0, 0.0);
        for &v in y {
            sy += v;
            syy += v * v;
        }
        RelAcc { sy, syy }
    }
    #[inline(always)]
    fn step(&self, a: &mut RelAcc, j: usize, y_old: f64) {
        a.sy += self.l[j];
        a.syy += self.l[j] * (2.0 * y_old + self.l[j]);
    }
    #[inline(always)]
    fn cost(&self, a: &RelAcc) -> f64 {
        self.cost_of_sums(a.sy, a.syy).0
    }
    fn exact(&self, y: &[f64; N]) -> (f64, f64, f64) {
        let nf = N as f64;
        let mean = y.iter().sum::<f64>() / nf;
        // Two-pass second moment about the mean, then the sums (exact to rounding).
        let m2: f64 = y.iter().map(|v| (v - mean) * (v - mean)).sum();
        self.cost_of_sums(mean * nf, m2 + nf * mean * mean)
    }
    fn q_bound(&self, best: (f64, f64, f64), window: f64) -> ([f64; N], f64) {
        // σ of a neighbour is that of a mean within L_max of the best's; bound the χ² part
        // with the largest such σ and the normalisation difference with the smallest.
        let lmax = self.l.iter().fold(0.0f64, |a, &x| a.max(x));
        let s_hi = self.rel * (best.2 + lmax).clamp(self.dmin, self.dcap);
        let s_lo = self.rel * (best.2 - lmax).clamp(self.dmin, self.dcap);
        let s_b = self.rel * best.2.clamp(self.dmin, self.dcap);
        let mut q = [0.0; N];
        for i in 0..N {
            q[i] = 0.25 * self.l[i] * self.l[i] / (s_hi * s_hi);
        }
        let lvl = best.1 + window + 2.0 * (N as f64 - 1.0) * (s_b / s_lo).ln();
        (q, lvl)
    }
    fn sigma_top(&self) -> f64 {
        self.rel * self.dcap
    }
    fn data_chi2(&self, y: &[f64; N]) -> f64 {
        let nf = N as f64;
        let mean = y.iter().sum::<f64>() / nf;
        let sig = self.rel * mean.clamp(self.dmin, self.dcap);
        let d = mean.clamp(0.0, self.dmax);
        y.iter().map(|v| (v - d) * (v - d)).sum::<f64>() / (sig * sig)
    }
}

/// `x.clamp(0.0, dmax)` (the same value for every x, NaN and −0 included: `clamp` is
/// the two compares below) without the `min ≤ max` assertion, which kept `clamp` out of
/// line here.
#[inline(always)]
pub(super) fn clamp_range(x: f64, dmax: f64) -> f64 {
    let mut v = x;
    if v < 0.0 {
        v = 0.0;
    }
    if v > dmax {
        v = dmax;
    }
    v
}

/// The cost models of an observation.
impl MlResolver {
    /// Cost, χ² and range of the integer vector `n` for an observation (the exact cost
    /// the search minimises; for tests and diagnosis).
    #[cfg(test)]
    pub fn cost_of(
        &self,
        n: &[i64],
        obs: &Observation<'_>,
    ) -> Result<(f64, f64, f64), AmbiguityError> {
        check_observation(&self.l[..self.len], obs, true)?;
        check_ml_ranges(obs)?;
        if n.len() != self.len {
            return Err(AmbiguityError::InvalidObservation(format!(
                "{} integers given for {} half-wavelengths",
                n.len(),
                self.len
            )));
        }
        let mut y = [0.0; MAX_FREQS];
        for i in 0..self.len {
            y[i] = n[i] as f64 * self.l[i] + obs.residues_m[i];
        }
        Ok(match self.len {
            2 => self.exact_any::<2>(&y, obs),
            3 => self.exact_any::<3>(&y, obs),
            4 => self.exact_any::<4>(&y, obs),
            5 => self.exact_any::<5>(&y, obs),
            6 => self.exact_any::<6>(&y, obs),
            7 => self.exact_any::<7>(&y, obs),
            _ => self.exact_any::<8>(&y, obs),
        })
    }

    #[cfg(test)]
    fn exact_any<const N: usize>(
        &self,
        y: &[f64; MAX_FREQS],
        obs: &Observation<'_>,
    ) -> (f64, f64, f64) {
        let mut yy = [0.0; N];
        yy.copy_from_slice(&y[..N]);
        match obs.sigmas_m {
            Some(s) => self.given_model::<N>(s, obs).exact(&yy),
            None => self.relative_model::<N>(obs).exact(&yy),
        }
    }

    fn prior_terms(obs: &Observation<'_>) -> (f64, f64) {
        match obs.prior {
            Some(p) => (1.0 / (p.sigma_m * p.sigma_m), p.range_m),
            None => (0.0, 0.0),
        }
    }

    pub(super) fn given_model<const N: usize>(&self, s: &[f64], obs: &Observation<'_>) -> Given<N> {
        let (wp, dp) = Self::prior_terms(obs);
        self.given_from(s, wp, dp)
    }

    /// The model of sigmas `s` (one per frequency) and prior terms (w_p, D_pred).
    #[inline(always)]
    pub(super) fn given_from<const N: usize>(&self, s: &[f64], wp: f64, dp: f64) -> Given<N> {
        let mut l = [0.0; N];
        l.copy_from_slice(&self.l[..N]);
        let mut w = [0.0; N];
        let mut wl = [0.0; N];
        let mut wt = wp;
        for i in 0..N {
            w[i] = 1.0 / (s[i] * s[i]);
            wl[i] = w[i] * l[i];
            wt += w[i];
        }
        Given {
            l,
            w,
            wl,
            wt,
            inv_wt: 1.0 / wt,
            wp,
            dp,
            dmax: self.max_range_m,
        }
    }

    pub(super) fn relative_model<const N: usize>(&self, obs: &Observation<'_>) -> Relative<N> {
        let (wp, dp) = Self::prior_terms(obs);
        let mut l = [0.0; N];
        l.copy_from_slice(&self.l[..N]);
        Relative {
            l,
            rel: self.sigma_rel,
            dmin: self.min_sigma_range_m,
            dcap: self.max_range_m.max(self.min_sigma_range_m),
            wp,
            dp,
            dmax: self.max_range_m,
        }
    }
}
