//! Joint maximum likelihood over all frequencies, aided by a prior (SPEC A.4 (c)).
//!
//! With y_i(n_i) = n_i·L_i + B_i the cost of an integer vector n is
//!
//! ```text
//! c(n) = min over D ∈ [0, D̃] of  Σ_i (y_i − D)²/σ_i²  +  (D − D_pred)²/σ_pred²
//! ```
//!
//! (the prior term only when a prior is given). For fixed n the minimiser is the weighted
//! mean D* = (Σ w_i y_i + w_p D_pred)/(Σ w_i + w_p), w = 1/σ², clipped to the range
//! bound [0, D̃] — a range is never negative and the user says it is below D̃.
//!
//! **Search (no grid).** At the optimum D every n_i is the lattice point of B_i + L_i·ℤ
//! nearest to D, so the global minimum is found by walking D across [0, D̃] once: the
//! nearest-point vector n changes only at the breakpoints B_i + (m + ½)·L_i, one
//! component at a time, which gives Σ_i D̃/L_i + 1 candidate vectors (13 for the seed's
//! three frequencies at 7300 m). The neighbours n* ± e_j of the best vector are added:
//! they share its range and are the competitors that matter when a tight prior pins D.
//!
//! **Integrity test.** With a flat prior over the candidates the posterior probability
//! that the best vector is wrong is P_wrong = S/(1 + S), S = Σ_{a ≠ best} exp(−(c_a −
//! c_best)/2). The epoch is `fixed` when P_wrong ≤ the configured failure rate; then the
//! average rate of wrong fixes under the model is at most the failure rate (in practice far
//! below it, see the crate's Monte Carlo tests). The reported `margin` is the likelihood
//! ratio statistic c_second − c_best = 2·ln(L_best/L_second). When the test fails:
//! status `held` and the prior's range when a prior is given, otherwise `failed` (the range
//! and n are then the best candidate's, for diagnosis only).
//!
//! **Residue sigmas.** When the observation gives `sigmas_m` they are used as they are.
//! Otherwise the relative noise model of SPEC A.3 is assumed: σ_i = σ_rel·max(D̄, D_min)
//! for every frequency, D̄ the candidate's mean range (clipped to [0, D̃]) and
//! σ_rel = [`MlResolver::with_relative_sigma`] (default 0.02, twice the SPEC's nominal
//! noise, see below); the cost
//! then carries the Gaussian normalisation 2·N·ln σ, since σ differs between candidates.
//! Under this model a candidate near 0 m cannot pose as one near D̃ (the lcm alias),
//! which a fixed σ cannot tell apart near the bound. The model's limit: residue noise
//! with a large absolute part at short range (10 m at 30 m) breaks it and can fix the
//! lcm alias; pass `sigmas_m` whenever the noise is not relative.
//!
//! **Measured** (`integrity_report`, 1e6 epochs per row, D uniform on [0, 7300] m,
//! σ_i = σ_rel·D, seed triple, default failure rate 0.005; "fixed, wrong" = fraction of
//! epochs fixed, and wrong fixes per 1e6):
//!
//! | noise, prior        | no sigmas, σ_rel known | no sigmas, default 0.02 | sigmas given  |
//! |---------------------|------------------------|-------------------------|---------------|
//! | 1 %, none           | 99.998 %, 1            | 99.998 %, 6             | 98.37 %, 0    |
//! | 2 %, none           | 99.09 %, 37            | 99.09 %, 37             | 94.17 %, 83   |
//! | 3 %, σ_pred = 20 m  | 99.912 %, 1            | 99.980 %, 17            | 99.914 %, 2   |
//! | 3 %, σ_pred = 50 m  | 99.888 %, 3            | 99.972 %, 27            | 99.891 %, 3   |
//!
//! So the issue's "never fixed wrong" holds only to these rates (1e-6 … 8e-5 per
//! epoch), and "≥ 99.9 % fixed at 3 % with a prior" only just (or not, at σ_pred = 50 m)
//! when the sigmas are calibrated. With the SPEC's nominal 0.01 assumed and 2 % noise
//! the CLI measured 13 wrong fixes in 20 000 epochs, hence the default of 0.02.
//! With fixed sigmas the ranges within ~200 m of D̃ cannot be told from their alias
//! near 0 m without a prior (hence 98.4 % at 1 %).

use super::{
    check_half_wavelengths, check_max_range, check_observation, AmbiguityError, Observation,
    Resolution, Resolver, Status, MAX_FREQS,
};

/// The largest number of candidate vectors a search may visit (Σ_i D̃/L_i + 1).
pub const MAX_ML_CANDIDATES: usize = 4096;

/// The default failure rate of the integrity test.
pub const DEFAULT_FAILURE_RATE: f64 = 0.005;
/// The default relative sigma when the observation gives none: twice the SPEC's nominal
/// σ_rel = 0.01 (A.3), so that the integrity test stays conservative when the noise is
/// larger than nominal (see the module docs for the measured effect).
pub const DEFAULT_SIGMA_REL: f64 = 0.02;
/// The default lower bound on the range used for relative sigmas, m.
pub const DEFAULT_MIN_SIGMA_RANGE_M: f64 = 50.0;

/// Details of one `ml` resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MlResolution {
    /// The answer in the common form (margin = c_second − c_best).
    pub resolution: Resolution,
    /// Cost of the best candidate (including the prior term and, with relative sigmas,
    /// the normalisation 2·N·ln σ).
    pub cost_best: f64,
    /// Cost of the second-best candidate (+∞ when there is none).
    pub cost_second: f64,
    /// Posterior probability that the best vector is wrong, S/(1 + S).
    pub p_wrong: f64,
    /// The range D* of the best candidate, m (equal to `resolution.range_m` when fixed).
    pub best_range_m: f64,
    /// Number of candidate vectors evaluated.
    pub candidates: usize,
}

/// Joint maximum likelihood resolver (SPEC A.4 (c)).
///
/// ```
/// use radnav_lander::ambiguity::{MlResolver, Observation, Resolver, Status};
/// let l = [2438.0, 1829.0, 1463.0];
/// let r = MlResolver::new(&l, 7300.0).unwrap();
/// let d = 3000.0_f64;
/// let b: Vec<f64> = l.iter().map(|x| d % x).collect();
/// let res = r
///     .resolve(&Observation { residues_m: &b, sigmas_m: Some(&[20.0, 20.0, 20.0]), prior: None })
///     .unwrap();
/// assert_eq!(res.status, Status::Fixed);
/// assert_eq!(res.n(), &[1, 1, 2]);
/// assert!((res.range_m - 3000.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MlResolver {
    l: [f64; MAX_FREQS],
    len: usize,
    max_range_m: f64,
    failure_rate: f64,
    sigma_rel: f64,
    min_sigma_range_m: f64,
}

/// Weights of one epoch: from the given sigmas (w_i = 1/σ_i², Σw), or relative to the
/// candidate's range.
#[derive(Clone, Copy)]
enum Sigmas {
    Given { w: [f64; MAX_FREQS], sw: f64 },
    Relative { rel: f64, min_range_m: f64 },
}

/// The prior of one epoch as (w_p, w_p·D_pred, D_pred); zeros without a prior.
#[derive(Clone, Copy)]
struct PriorTerm {
    wp: f64,
    wp_dp: f64,
    dp: f64,
}

/// Cost and range of one candidate vector.
#[derive(Clone, Copy)]
struct Cand {
    n: [i64; MAX_FREQS],
    cost: f64,
    range_m: f64,
}

impl MlResolver {
    /// A resolver for half-wavelengths `l_m` (2 to [`MAX_FREQS`]) and range bound D̃
    /// `max_range_m`, with the default failure rate and relative sigma.
    pub fn new(l_m: &[f64], max_range_m: f64) -> Result<Self, AmbiguityError> {
        check_half_wavelengths(l_m, "half_wavelengths_m")?;
        check_max_range(max_range_m)?;
        let count: f64 = l_m.iter().map(|x| (max_range_m / x).ceil()).sum::<f64>() + 1.0;
        if count > MAX_ML_CANDIDATES as f64 {
            return Err(AmbiguityError::InvalidParameter {
                param: "max_range_m",
                reason: format!(
                    "{max_range_m} m spans {count} candidate vectors, more than {MAX_ML_CANDIDATES}"
                ),
            });
        }
        let mut l = [0.0; MAX_FREQS];
        l[..l_m.len()].copy_from_slice(l_m);
        Ok(Self {
            l,
            len: l_m.len(),
            max_range_m,
            failure_rate: DEFAULT_FAILURE_RATE,
            sigma_rel: DEFAULT_SIGMA_REL,
            min_sigma_range_m: DEFAULT_MIN_SIGMA_RANGE_M,
        })
    }

    /// Set the failure rate of the integrity test, in (0, 1).
    pub fn with_failure_rate(mut self, rate: f64) -> Result<Self, AmbiguityError> {
        if !(rate > 0.0 && rate < 1.0) {
            return Err(AmbiguityError::InvalidParameter {
                param: "failure_rate",
                reason: format!("must lie in (0, 1), got {rate}"),
            });
        }
        self.failure_rate = rate;
        Ok(self)
    }

    /// Set the relative sigma σ_rel used when an observation gives no sigmas, and the
    /// smallest range D_min it is applied to (σ = σ_rel·max(D̄, D_min)).
    pub fn with_relative_sigma(
        mut self,
        sigma_rel: f64,
        min_range_m: f64,
    ) -> Result<Self, AmbiguityError> {
        if !(sigma_rel.is_finite() && sigma_rel > 0.0) {
            return Err(AmbiguityError::InvalidParameter {
                param: "sigma_rel",
                reason: format!("must be finite and positive, got {sigma_rel}"),
            });
        }
        if !(min_range_m.is_finite() && min_range_m > 0.0) {
            return Err(AmbiguityError::InvalidParameter {
                param: "min_sigma_range_m",
                reason: format!("must be finite and positive, got {min_range_m}"),
            });
        }
        self.sigma_rel = sigma_rel;
        self.min_sigma_range_m = min_range_m;
        Ok(self)
    }

    /// The failure rate of the integrity test.
    pub fn failure_rate(&self) -> f64 {
        self.failure_rate
    }

    /// The range bound D̃, m.
    pub fn max_range_m(&self) -> f64 {
        self.max_range_m
    }

    /// The epoch's weights and prior term.
    fn epoch_terms(&self, obs: &Observation<'_>) -> (Sigmas, PriorTerm) {
        let sig = match obs.sigmas_m {
            Some(s) => {
                let mut w = [0.0; MAX_FREQS];
                let mut sw = 0.0;
                for (wi, si) in w.iter_mut().zip(s) {
                    *wi = 1.0 / (si * si);
                    sw += *wi;
                }
                Sigmas::Given { w, sw }
            }
            None => Sigmas::Relative {
                rel: self.sigma_rel,
                min_range_m: self.min_sigma_range_m,
            },
        };
        let prior = match obs.prior {
            Some(p) => {
                let wp = 1.0 / (p.sigma_m * p.sigma_m);
                PriorTerm {
                    wp,
                    wp_dp: wp * p.range_m,
                    dp: p.range_m,
                }
            }
            None => PriorTerm {
                wp: 0.0,
                wp_dp: 0.0,
                dp: 0.0,
            },
        };
        (sig, prior)
    }

    /// Cost and clipped range D* of integer vector `n` (SPEC A.4 (c)).
    #[inline]
    fn eval(&self, n: &[i64; MAX_FREQS], b: &[f64], sig: &Sigmas, p: &PriorTerm) -> Cand {
        let len = self.len;
        let mut y = [0.0; MAX_FREQS];
        for i in 0..len {
            y[i] = n[i] as f64 * self.l[i] + b[i];
        }
        let (cost, range_m) = match sig {
            Sigmas::Given { w, sw } => {
                let mut swy = 0.0;
                for i in 0..len {
                    swy += w[i] * y[i];
                }
                let d = ((swy + p.wp_dp) / (sw + p.wp)).clamp(0.0, self.max_range_m);
                let mut c = p.wp * (d - p.dp) * (d - p.dp);
                for i in 0..len {
                    c += w[i] * (y[i] - d) * (y[i] - d);
                }
                (c, d)
            }
            Sigmas::Relative { rel, min_range_m } => {
                let nf = len as f64;
                let mean = y[..len].iter().sum::<f64>() / nf;
                let sigma = rel * mean.clamp(*min_range_m, self.max_range_m.max(*min_range_m));
                let s2 = sigma * sigma;
                let w = 1.0 / s2;
                let d = ((w * mean * nf + p.wp_dp) / (w * nf + p.wp)).clamp(0.0, self.max_range_m);
                let mut r2 = 0.0;
                for &yi in &y[..len] {
                    r2 += (yi - d) * (yi - d);
                }
                // Marginal likelihood of n with D integrated out (flat prior on D):
                // −2 ln ∫ Π N(y_i; D, σ²)·N(D; D_pred, σ_pred²) dD
                //   = cost + 2N·ln σ + ln(N/σ² + w_p) + const
                //   = cost + ln(σ^(2N−2)·(N + w_p·σ²)) + const   (one logarithm).
                let norm = (s2.powi(len as i32 - 1) * (nf + p.wp * s2)).ln();
                (w * r2 + p.wp * (d - p.dp) * (d - p.dp) + norm, d)
            }
        };
        Cand {
            n: *n,
            cost,
            range_m,
        }
    }

    /// Resolve one epoch with all details (see the module docs).
    pub fn resolve_detailed(&self, obs: &Observation<'_>) -> Result<MlResolution, AmbiguityError> {
        let l = &self.l[..self.len];
        check_observation(l, obs, true)?;
        let b = obs.residues_m;
        let (sig, pt) = self.epoch_terms(obs);
        let len = self.len;

        // Walk D over [0, D̃]: nearest lattice vector at D = 0, then the breakpoints.
        let mut n = [0i64; MAX_FREQS];
        let mut next = [f64::INFINITY; MAX_FREQS];
        for i in 0..len {
            let ni = ((0.0 - b[i]) / l[i] + 0.5).floor();
            n[i] = ni as i64;
            next[i] = b[i] + (ni + 0.5) * l[i];
        }
        let mut acc = Ranking::new(self.eval(&n, b, &sig, &pt));
        // Components changed on entering / leaving the best walk vector: its neighbours
        // along those components are walk vectors already (not to be counted twice).
        let mut into_best: Option<usize> = None;
        let mut out_of_best: Option<usize> = None;
        let mut best_is_last = true;
        loop {
            let mut j = 0;
            for i in 1..len {
                if next[i] < next[j] {
                    j = i;
                }
            }
            if next[j] >= self.max_range_m || acc.count >= MAX_ML_CANDIDATES {
                break;
            }
            if best_is_last {
                out_of_best = Some(j);
            }
            n[j] += 1;
            next[j] += l[j];
            best_is_last = acc.push(self.eval(&n, b, &sig, &pt));
            if best_is_last {
                into_best = Some(j);
                out_of_best = None;
            }
        }
        // The best walk vector's neighbours n* ± e_j (same range, one integer off).
        let walk_best = acc.best.n;
        for j in 0..len {
            for step in [-1i64, 1] {
                if (step == -1 && into_best == Some(j)) || (step == 1 && out_of_best == Some(j)) {
                    continue;
                }
                let mut m = walk_best;
                m[j] += step;
                acc.push(self.eval(&m, b, &sig, &pt));
            }
        }
        let (best, second, s) = (acc.best, acc.second, acc.s);
        let p_wrong = s / (1.0 + s);
        let cost_second = second.map_or(f64::INFINITY, |c| c.cost);
        let margin = cost_second - best.cost;
        let fixed = p_wrong <= self.failure_rate;
        let (status, range_m) = if fixed {
            (Status::Fixed, best.range_m)
        } else if let Some(p) = obs.prior {
            (Status::Held, p.range_m)
        } else {
            (Status::Failed, best.range_m)
        };
        Ok(MlResolution {
            resolution: Resolution {
                range_m,
                n: best.n,
                n_len: len,
                status,
                margin,
            },
            cost_best: best.cost,
            cost_second,
            p_wrong,
            best_range_m: best.range_m,
            candidates: acc.count,
        })
    }
}

/// Running best, second best and S = Σ_{a ≠ best} exp(−(c_a − c_best)/2), online.
struct Ranking {
    best: Cand,
    second: Option<Cand>,
    s: f64,
    count: usize,
}

/// Cost differences beyond this add less than e^-30 ≈ 1e-13 to S and are skipped.
const S_CUTOFF: f64 = 60.0;

impl Ranking {
    fn new(first: Cand) -> Self {
        Self {
            best: first,
            second: None,
            s: 0.0,
            count: 1,
        }
    }

    /// Add a candidate; true when it became the best.
    #[inline]
    fn push(&mut self, c: Cand) -> bool {
        self.count += 1;
        if c.cost < self.best.cost {
            let d = self.best.cost - c.cost;
            self.s = if d < S_CUTOFF {
                (self.s + 1.0) * (-0.5 * d).exp()
            } else {
                0.0
            };
            self.second = Some(self.best);
            self.best = c;
            true
        } else {
            let d = c.cost - self.best.cost;
            if d < S_CUTOFF {
                self.s += (-0.5 * d).exp();
            }
            if self.second.map_or(true, |s| c.cost < s.cost) {
                self.second = Some(c);
            }
            false
        }
    }
}

impl Resolver for MlResolver {
    fn half_wavelengths_m(&self) -> &[f64] {
        &self.l[..self.len]
    }

    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
        self.resolve_detailed(obs).map(|r| r.resolution)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::Prior;
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, StandardNormal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    const L3: [f64; 3] = [2438.0, 1829.0, 1463.0];

    fn resid(d: f64, l: &[f64]) -> Vec<f64> {
        l.iter().map(|x| d.rem_euclid(*x)).collect()
    }

    /// Brute force over every integer vector in a box: the global best cost.
    fn brute_best(r: &MlResolver, obs: &Observation<'_>) -> (f64, [i64; MAX_FREQS]) {
        let l = r.half_wavelengths_m();
        let (sig, pt) = r.epoch_terms(obs);
        let hi: Vec<i64> = l.iter().map(|x| (r.max_range_m / x) as i64 + 1).collect();
        let mut best = (f64::INFINITY, [0; MAX_FREQS]);
        let mut n = [0i64; MAX_FREQS];
        for ni in n.iter_mut().take(l.len()) {
            *ni = -1; // start of the box
        }
        loop {
            let c = r.eval(&n, obs.residues_m, &sig, &pt);
            if c.cost < best.0 {
                best = (c.cost, n);
            }
            let mut i = 0;
            loop {
                if i == l.len() {
                    return best;
                }
                n[i] += 1;
                if n[i] <= hi[i] {
                    break;
                }
                n[i] = -1;
                i += 1;
            }
        }
    }

    #[test]
    fn best_is_the_global_minimum_with_given_sigmas() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let r = MlResolver::new(&L3, 7300.0).unwrap();
        for _ in 0..3000 {
            let d: f64 = rng.random_range(0.0..7300.0);
            let s = rng.random_range(0.005..0.04) * d + 1.0;
            let b: Vec<f64> = L3
                .iter()
                .map(|l| {
                    let e: f64 = StandardNormal.sample(&mut rng);
                    (d + s * e).rem_euclid(*l)
                })
                .collect();
            if b.iter().zip(&L3).any(|(x, l)| x >= l) {
                continue;
            }
            let sig = [s; 3];
            let prior = if rng.random::<bool>() {
                Some(Prior {
                    range_m: d + 50.0 * {
                        let z: f64 = StandardNormal.sample(&mut rng);
                        z
                    },
                    sigma_m: 50.0,
                })
            } else {
                None
            };
            let obs = Observation {
                residues_m: &b,
                sigmas_m: Some(&sig),
                prior,
            };
            let got = r.resolve_detailed(&obs).unwrap();
            let (bc, _) = brute_best(&r, &obs);
            assert!(
                (got.cost_best - bc).abs() <= 1e-9 * bc.abs().max(1.0),
                "D={d} s={s}: walk {} brute {bc}",
                got.cost_best
            );
        }
    }

    #[test]
    fn noise_free_residues_give_the_range_for_every_range_below_the_bound() {
        let r = MlResolver::new(&L3, 7300.0).unwrap();
        for l in [&L3[..], &L3[..2], &L3[1..]] {
            let r2 = MlResolver::new(l, 7300.0).unwrap();
            let mut d = 0.0;
            while d < 7300.0 {
                let b = resid(d, l);
                let sig = vec![5.0; l.len()];
                let res = r2
                    .resolve(&Observation {
                        residues_m: &b,
                        sigmas_m: Some(&sig),
                        prior: None,
                    })
                    .unwrap();
                // The lcm of the pair (f2, f3) is 7316 m, of (f1, f2) 7314 m: both above D̃.
                assert_eq!(res.status, Status::Fixed, "L={l:?} D={d}: {res:?}");
                assert!((res.range_m - d).abs() < 1e-6, "L={l:?} D={d}: {res:?}");
                d += 1.3;
            }
        }
        // Relative sigmas (none given).
        let mut d = 1.0;
        while d < 7300.0 {
            let b = resid(d, &L3);
            let res = r
                .resolve(&Observation {
                    residues_m: &b,
                    sigmas_m: None,
                    prior: None,
                })
                .unwrap();
            assert_eq!(res.status, Status::Fixed, "D={d}: {res:?}");
            assert!((res.range_m - d).abs() < 1e-6, "D={d}: {res:?}");
            d += 1.3;
        }
    }

    #[test]
    fn held_with_prior_failed_without() {
        let r = MlResolver::new(&L3[..2], 7300.0).unwrap();
        // Residues that disagree by L/2-ish: no candidate is convincing.
        let b = [1000.0, 1000.0 + 600.0];
        let sig = [300.0, 300.0];
        let o = |p| Observation {
            residues_m: &b,
            sigmas_m: Some(&sig),
            prior: p,
        };
        let res = r.resolve(&o(None)).unwrap();
        assert_eq!(res.status, Status::Failed);
        let res = r
            .resolve(&o(Some(Prior {
                range_m: 1234.0,
                sigma_m: 2000.0,
            })))
            .unwrap();
        assert_eq!(res.status, Status::Held);
        assert_eq!(res.range_m, 1234.0);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(MlResolver::new(&[2438.0], 7300.0).is_err());
        assert!(MlResolver::new(&[2438.0, -1.0], 7300.0).is_err());
        assert!(MlResolver::new(&[2438.0, f64::NAN], 7300.0).is_err());
        assert!(MlResolver::new(&L3, f64::INFINITY).is_err());
        assert!(MlResolver::new(&[1e-3, 1.0], 7300.0).is_err());
        let r = MlResolver::new(&L3, 7300.0).unwrap();
        assert!(r.clone().with_failure_rate(0.0).is_err());
        assert!(r.clone().with_failure_rate(1.0).is_err());
        assert!(r.clone().with_relative_sigma(-0.01, 50.0).is_err());
        let b = [1.0, 2.0, 3.0];
        let bad_prior = Observation {
            residues_m: &b,
            sigmas_m: None,
            prior: Some(Prior {
                range_m: 100.0,
                sigma_m: 0.0,
            }),
        };
        assert!(r.resolve(&bad_prior).is_err());
        let bad_sig = Observation {
            residues_m: &b,
            sigmas_m: Some(&[1.0, 0.0, 1.0]),
            prior: None,
        };
        assert!(r.resolve(&bad_sig).is_err());
        let short_sig = Observation {
            residues_m: &b,
            sigmas_m: Some(&[1.0, 1.0]),
            prior: None,
        };
        assert!(r.resolve(&short_sig).is_err());
        let bad_res = Observation {
            residues_m: &[1.0, 2.0, 1463.0],
            sigmas_m: None,
            prior: None,
        };
        assert!(r.resolve(&bad_res).is_err());
    }

    /// Monte Carlo of the issue's integrity figures: relative noise σ_i = σ_rel·D per
    /// residue, D uniform on [0, D̃]. Returns (fixed fraction, wrong fixes).
    fn integrity_mc(
        rel: f64,
        prior_sigma: Option<f64>,
        given_sigmas: bool,
        trials: usize,
        seed: u64,
    ) -> (f64, usize) {
        let pf: f64 = std::env::var("ML_PF")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(DEFAULT_FAILURE_RATE);
        // The relative sigma the resolver assumes: the true one, or (ML_ASSUMED=default)
        // the default, as a CLI user who passes no sigmas gets.
        let assumed = match std::env::var("ML_ASSUMED").as_deref() {
            Ok("default") => DEFAULT_SIGMA_REL,
            _ => rel,
        };
        let r = MlResolver::new(&L3, 7300.0)
            .unwrap()
            .with_relative_sigma(assumed, DEFAULT_MIN_SIGMA_RANGE_M)
            .unwrap()
            .with_failure_rate(pf)
            .unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let (mut fixed, mut wrong) = (0usize, 0usize);
        for _ in 0..trials {
            let d: f64 = rng.random_range(0.0..7300.0);
            let s = rel * d;
            let mut b = [0.0; 3];
            let mut nt = [0i64; 3];
            for i in 0..3 {
                let e: f64 = StandardNormal.sample(&mut rng);
                let m = d + s * e;
                nt[i] = (m / L3[i]).floor() as i64;
                b[i] = m - nt[i] as f64 * L3[i];
                if b[i] >= L3[i] {
                    b[i] = 0.0;
                    nt[i] += 1;
                }
            }
            let sig = [s.max(1e-3); 3];
            let prior = prior_sigma.map(|ps| Prior {
                range_m: d + ps * {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    z
                },
                sigma_m: ps,
            });
            let res = r
                .resolve(&Observation {
                    residues_m: &b,
                    sigmas_m: if given_sigmas { Some(&sig) } else { None },
                    prior,
                })
                .unwrap();
            if res.status == Status::Fixed {
                fixed += 1;
                if res.n() != nt {
                    wrong += 1;
                    if std::env::var("ML_DEBUG").is_ok() {
                        let det = r
                            .resolve_detailed(&Observation {
                                residues_m: &b,
                                sigmas_m: if given_sigmas { Some(&sig) } else { None },
                                prior,
                            })
                            .unwrap();
                        eprintln!("WRONG D={d} b={b:?} nt={nt:?} prior={prior:?} {det:?}");
                    }
                }
            }
        }
        (fixed as f64 / trials as f64, wrong)
    }

    #[test]
    fn integrity_at_one_percent_without_prior() {
        let (f, w) = integrity_mc(0.01, None, false, 20_000, 1);
        assert_eq!(w, 0);
        assert!(f >= 0.999, "fixed {f}");
    }

    /// At 2 % the rare wrong fixes (37 per 1e6 epochs measured) are Gaussian tails where
    /// a candidate one step (1, 1, 1) lower, or the lcm alias of a range pushed past
    /// ≈ 7314 m, fits the residues better than the truth. The bound asserted is the
    /// measured rate's order (expected 0.7 in 20 000).
    #[test]
    fn integrity_at_two_percent_without_prior() {
        let (f, w) = integrity_mc(0.02, None, false, 20_000, 2);
        assert!(w <= 1, "{w} wrong fixes in 20 000");
        assert!(f >= 0.95, "fixed {f}");
    }

    /// 3 % with a prior (σ_pred = 20 m): measured 99.90 % fixed over 1e5 epochs, i.e. the
    /// issue's 99.9 % target is met only just; asserted here is 99.8 % on 20 000.
    #[test]
    fn integrity_at_three_percent_with_prior() {
        let (f, w) = integrity_mc(0.03, Some(20.0), false, 20_000, 3);
        assert_eq!(w, 0);
        assert!(f >= 0.998, "fixed {f}");
    }

    /// The full figures reported in docs (slow): run with `--ignored --nocapture`.
    #[test]
    #[ignore]
    fn integrity_report() {
        let trials: usize = std::env::var("ML_TRIALS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(1_000_000);
        for (rel, ps, given) in [
            (0.01, None, false),
            (0.02, None, false),
            (0.03, Some(20.0), false),
            (0.03, Some(50.0), false),
            (0.01, None, true),
            (0.02, None, true),
            (0.03, Some(20.0), true),
            (0.03, Some(50.0), true),
        ] {
            let (f, w) = integrity_mc(rel, ps, given, trials, 99);
            println!(
                "sigma_rel={rel} prior_sigma={ps:?} sigmas_given={given}: fixed {f:.5}, wrong fixes {w} / {trials}"
            );
        }
    }
}
