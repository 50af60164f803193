//! Joint maximum likelihood over all frequencies, aided by a prior (SPEC A.4 (c)).
//!
//! With y_i(n) = n_i·L_i + B_i (n_i ≥ 0, SPEC A.4: D + ε_i = n_i·L_i + B_i) the cost of an
//! integer vector n is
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
//! nearest to D (or 0, n_i ≥ 0), so the minimum is found by walking D once across
//! [0, D̃ + e] (e = min(L_max, 8·σ_max), so that noise carrying the measured ranges past D̃
//! is covered): the nearest-point vector changes only at the breakpoints B_i + (m + ½)·L_i,
//! one component at a time, which gives Σ_i (D̃ + e)/L_i + 1 walk vectors (13–15 for the
//! seed's triple at 7300 m). The costs are updated incrementally (two running sums).
//!
//! **Competitors off the walk.** A vector m that is not a walk vector differs from the walk
//! vector nearest at its own D*_m in some set O of components, each off by ≥ L_i/2, so
//! c(m) ≥ Σ_{i∈O} q_i with q_i = L_i²/(4σ_i²), and c(m) ≥ c(walk vector at D*_m). So every
//! candidate within the decision window W of the best (see below) is a walk vector within
//! W, or one of those walk vectors with |O| components changed by ±1 where the |O|
//! smallest q_i sum below c_best + W. The resolver adds the ±1 (and, when the bound says
//! so, the ±1±1 and ±2) neighbours of every walk vector inside the window, and refuses to
//! fix when three or more components could be off (noise of the order of L/3).
//!
//! **Fast path (sigmas given, no prior, 2–4 frequencies).** The walk's answer is usually decided by
//! a handful of its vectors. The fast path finds them without walking: an anchor vector
//! (the (n_1, n_2) pair whose n_1·L_1 − n_2·L_2 is nearest to B_2 − B_1, the other n_i
//! rounded at that range), then integer differences Δ from a table built once per (L, D̃),
//! sorted by ‖P(Δ∘L)‖ (P removes the mean) and bucketed by the anchor's mean range. Since
//! √c(a + Δ) ≥ √w_min·‖P(Δ∘L)‖ − √c_u(a) (c_u the cost with D free and no prior, a
//! seminorm), the scan stops once that bound passes max(c_best + W, c_second); every
//! vector met is tested for walk membership and costed with the walk's own exact
//! formula, then ranked and tested by the same code as the walk. It hands the epoch to
//! the walk whenever the walk could decide otherwise: off-walk neighbours needed, a walk
//! longer than its near list, a candidate cost within rounding of the window edge, a walk
//! membership or walk length within rounding of a breakpoint. Status, n, range, χ², S and
//! the candidate count are then bit-identical to the walk (`MlResolver::resolve_reference`, a test-only entry point),
//! and so is the margin when a second candidate lies inside the window; otherwise the
//! walk's margin uses its runner-up's incremental cost and the fast path the exact one,
//! ≈ 1e-14 of Σ w·y² apart (checked to 1e-9 relative on 4e5 random epochs by
//! `fast_path_equals_the_reference`, on 2e6 with `ML_FAST_TRIALS=2000000`).
//!
//! The scan costs each vector before testing its walk membership: one costing more than
//! T = max(c_best + W, c_second) + slack (T only falls during the scan) can be neither
//! inside the final window nor the runner-up, so it is neither tested nor kept.
//! `resolve` (the trait method) takes a lean route to it: the checks inline (bad input
//! goes to the checked route, which names it), no [`MlResolution`], the walk length not
//! computed when no residues could make the walk longer than its near list
//! (`walk_free_reach`: for the seed's triple while σ_max ≤ 93 m), and the χ² fit test
//! decided from the best cost — equal to the fit statistic but for the rounding of its
//! range, bounded in `lean` — except within 4e-9 relative of the quantile, where the
//! statistic itself is computed. `lean_route_equals_the_reference_near_thresholds`
//! checks `resolve` against the walk on 2e5 epochs aimed at those thresholds.
//!
//! **Integrity test.** With a flat prior over the candidates the posterior probability
//! that the best vector is wrong is P_wrong = S/(1 + S), S = Σ_{a ≠ best} exp(−(c_a −
//! c_best)/2). The epoch is `fixed` when P_wrong ≤ α (the failure rate, default 1e-6), the
//! candidate search was complete, and the best vector fits: the χ² of its residues about
//! their own weighted mean (prior left out) is below the χ² quantile of N − 1 degrees of
//! freedom at probability α — a residue set that no candidate explains (noise far above
//! the stated sigma, or a measured D + ε < 0 that the SPEC's n ≥ 0 excludes) is never
//! fixed. With a prior the same test applies to the prior-aided best vector: a prior that
//! pulls the answer away from what the residues say (a wrong prediction with a small
//! sigma) fails it, and the epoch is then resolved from the residues alone, fixed only if
//! they decide by themselves, else `held`. So a descent that feeds held ranges back into
//! its prediction is not locked out by a prior gone wrong: the first epoch whose residues
//! decide alone re-acquires. (The descent engine turns this off,
//! [`MlResolver::with_prior_fit_test`]: its paired residues come from different slots and
//! disagree beyond their nominal sigmas by model error, so there the prior is the
//! independent check and every decision is counted against the truth.) Under the model the rate of wrong fixes is E[P_wrong; fixed] ≤ α; the
//! Monte Carlo tests measure it far below α (see the table). Candidates with
//! c_a − c_best ≥ W = 2·ln(1000·K/s), s = α/(1 − α), K the largest candidate count, add
//! less than s/1000 to S and are not looked at. The reported `margin` is the likelihood
//! ratio statistic c_second − c_best = 2·ln(L_best/L_second).
//! When the test fails: status `held` and the prior's range when a prior is given,
//! otherwise `failed` (the range and n are then the best candidate's, for diagnosis only).
//!
//! **Accepted inputs.** [`MlResolver::new`] refuses a bound D̃ at or past the unambiguous
//! range of the half-wavelengths ([`super::first_alias`], an error with both numbers) and
//! D̃ + L_max above [`MAX_ML_RANGE_M`]. Every sigma — `sigmas_m`, the prior's, and the
//! relative σ_rel·D over [D_min, D̃] — must lie in [[`MIN_ML_SIGMA_M`], [`MAX_ML_SIGMA_M`]]
//! = [1e-6, 1e9] m and |prior range| ≤ [`MAX_ML_RANGE_M`]; otherwise `resolve` returns an
//! error naming the field (`sigmas_m[i]`, `prior_sigma_m`, `prior_m`). In that domain
//! every cost is finite (1/σ² overflows near σ = 1e-154 and made the costs NaN); as a
//! backstop a non-finite cost or range is never `fixed`.
//!
//! **Tolerance of a `fixed` answer.** D ∈ [0, D̃] and finite. Without a prior the fit test
//! holds: every reconstruction n_i·L_i + B_i lies within √χ²_best·σ_i ≤ √χ²_max·σ_i of the
//! range (χ²_max the quantile of N − 1 degrees of freedom at α), with or without a prior
//! (the χ² is taken about the residues' own weighted mean; a fixed range with a prior is
//! pulled toward it by at most √c_best·σ_i). The ratio test guarantees, under the model
//! (prior included), a posterior probability of a wrong n of at most α; noise-free
//! residues give their true n or no claim, whatever the prior. `margin` is c_second − c_best, +∞ when no other vector
//! exists in the walk.
//!
//! **Residue sigmas.** When the observation gives `sigmas_m` they are used as they are
//! (absolute noise, known). Otherwise the relative noise model of SPEC A.3 is assumed:
//! σ_i = σ_rel·max(D̄, D_min) for every frequency, D̄ the candidate's mean range (clipped
//! to [0, D̃]) and σ_rel = [`MlResolver::with_relative_sigma`] (default 0.02, twice the
//! SPEC's nominal noise); the cost then carries the Gaussian normalisation, since σ differs
//! between candidates: −2 ln ∫ Π N(y_i; D, σ²)·N(D; D_pred, σ_pred²) dD = χ² +
//! ln(σ^(2N−2)·(N + w_p·σ²)) + const. The guarantee holds when the true σ_rel is at most the
//! assumed one; pass `sigmas_m` whenever the noise is not relative.
//!
//! **What the lattice allows.** Without a prior the competitors of the seed's triple are
//! the vectors ±(1,1,1) (and (2,3,4) ≈ (3,4,5) − (1,1,1)): their residue pattern lies
//! d = 697 m from the truth's in the space orthogonal to (1,1,1). A test that fixes only
//! when the cost difference to such a competitor is ≥ T wrongly fixes with probability
//! Q(d/(2σ) + Tσ/(2d)) (≤ Q(√T) for every σ) and fixes with probability
//! ≈ Φ(d/(2σ) − Tσ/(2d)), σ the residue sigma; thresholding the posterior P_wrong is the
//! best trade-off between the two (Neyman–Pearson). With σ = 2 %·D and D uniform on
//! [0, 7300] m no resolver fixes 95 % of the epochs with fewer than ≈ 1e-5 wrong; over
//! [0, 4500] m (σ ≤ 90 m) one can. With a prior the nearest competitor is one component
//! off by L_3 = 1463 m (the prior pins D); near 7300 m at 3 % (σ = 219 m, L_3/σ = 6.7)
//! even a perfect prior leaves ≈ 2Q(3.34) ≈ 1e-3 of those epochs wrong at full fix.
//! Without sigmas the resolver must assume a noise level: the guarantee holds for noise up
//! to the assumption (2 % by default), and a pure relative model cannot fix D ≲ 350 m
//! without a prior (the lcm alias just past D̃, seen with σ_rel·D̃, has posterior
//! ≈ (σ(D)/σ(D̃))² ≈ 5e-5). Assuming less noise than there is fixes more and, at half the
//! true level, fixes wrong; assuming more costs fixes near D̃ (the (1,1,1) aliases) and
//! below ≈ 350 m. The default is twice the nominal noise, so that noise up to twice
//! nominal is inside the assumption.
//!
//! The measured fix and wrong-fix rates (the trade-off frontier, every setting of the
//! integrity Monte Carlo, and the assumed-σ_rel study) are in docs/ml-integrity.md, with
//! the commands that produce them.
//!
//! **Layout.** `cost` holds the cost models, `walk` the reference search and the
//! integrity test (the code that decides), `fast` the fast path's tables and scan, which
//! returns the walk's answer or hands the epoch to the walk.

// Parallel fixed-size arrays (n, y, L, w) are indexed together throughout.
#![allow(clippy::needless_range_loop)]

mod cost;
mod fast;
#[cfg(test)]
mod tests;
mod walk;

use super::{
    check_half_wavelengths, check_max_range, check_observation, check_unambiguous, AmbiguityError,
    Observation, Resolution, Resolver, Status, MAX_FREQS,
};
use crate::error::Param;
use fast::{walk_free_reach, FastTable};
use radnav_core::special::chi2_isf;
use std::sync::Arc;

/// The largest number of walk vectors a search may visit (Σ_i (D̃ + L_max)/L_i + 1).
pub const MAX_ML_CANDIDATES: usize = 4096;

/// The default failure rate α of the integrity test (posterior probability of a wrong
/// vector, and the χ² fit test's false-alarm probability).
pub const DEFAULT_FAILURE_RATE: f64 = 1e-6;
/// The default relative sigma when the observation gives none: twice the SPEC's nominal
/// σ_rel = 0.01 (A.3), so that the integrity test stays conservative when the noise is
/// larger than nominal.
pub const DEFAULT_SIGMA_REL: f64 = 0.02;
/// The default lower bound on the range used for relative sigmas, m.
pub const DEFAULT_MIN_SIGMA_RANGE_M: f64 = 50.0;

/// The smallest sigma (residue, prior, or relative σ_rel·D) the resolver accepts, m.
/// With every weight 1/σ² ≤ 1e12 m⁻² and every range below [`MAX_ML_RANGE_M`] the costs
/// are below 1e31 and finite; the walk's running sums round to about 5e-6·w_max (m²
/// terms of 1e8 m²), far below the cost gap of any two vectors whose residue patterns
/// differ by more than a millimetre, which the construction rule guarantees
/// ([`super::first_alias`]).
pub const MIN_ML_SIGMA_M: f64 = 1e-6;
/// The largest sigma the resolver accepts, m (weights stay normal numbers; a sigma
/// this large carries no information on a range below [`MAX_ML_RANGE_M`]).
pub const MAX_ML_SIGMA_M: f64 = 1e9;
/// The largest D̃ + L_max, and the largest |prior range|, the resolver accepts, m.
pub const MAX_ML_RANGE_M: f64 = 1e9;

/// Walk vectors kept inside the decision window (more: the epoch is not fixed).
const NEAR_CAP: usize = 16;
/// Off-walk neighbours evaluated (more: the epoch is not fixed).
const EXTRA_CAP: usize = 96;
/// Cost differences beyond this are left out of the reported S (e^-30 ≈ 1e-13).
const S_CUTOFF: f64 = 60.0;
/// "No component" marker for the walk's entering / leaving components.
const NONE: u8 = u8::MAX;

/// Details of one `ml` resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MlResolution {
    /// The answer in the common form (margin = c_second − c_best).
    pub resolution: Resolution,
    /// Cost of the best candidate (including the prior term and, with relative sigmas,
    /// the normalisation term).
    pub cost_best: f64,
    /// Cost of the second-best candidate (+∞ when there is none).
    pub cost_second: f64,
    /// Posterior probability that the best vector is wrong, S/(1 + S) (candidates inside
    /// the decision window).
    pub p_wrong: f64,
    /// χ² statistic of the best vector's residues about their own weighted mean (prior
    /// left out, N − 1 degrees of freedom): the fit test's statistic.
    pub chi2_best: f64,
    /// Whether the best vector passed the χ² fit test (with a prior: the prior-aided best
    /// vector, unless the residues alone then decided, in which case theirs; always true
    /// with a prior when [`MlResolver::with_prior_fit_test`] is off).
    pub fit_ok: bool,
    /// Whether the candidate search was provably complete inside the decision window.
    pub complete: bool,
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
    l_max: f64,
    max_range_m: f64,
    failure_rate: f64,
    /// S threshold α/(1 − α).
    s_max: f64,
    /// Decision window W.
    window: f64,
    /// χ² threshold of the fit test (N − 1 degrees of freedom, probability α).
    chi2_max: f64,
    sigma_rel: f64,
    min_sigma_range_m: f64,
    /// Whether the fit test also blocks a prior-aided decision (see
    /// [`MlResolver::with_prior_fit_test`]).
    prior_fit_test: bool,
    /// The fast path's tables (sigmas given, 2 to [`FAST_MAX_FREQS`](fast::FAST_MAX_FREQS) frequencies).
    fast: Option<Arc<FastTable>>,
    /// The walk cannot visit more than NEAR_CAP vectors while its reach D̃ + e is at
    /// most this, m, whatever the residues (see [`walk_free_reach`]).
    walk_free_hi: f64,
}

impl MlResolver {
    /// A resolver for half-wavelengths `l_m` (2 to [`MAX_FREQS`]) and range bound D̃
    /// `max_range_m`, with the default failure rate and relative sigma.
    pub fn new(l_m: &[f64], max_range_m: f64) -> Result<Self, AmbiguityError> {
        check_half_wavelengths(l_m, Param::HalfWavelengths)?;
        check_max_range(max_range_m)?;
        let l_max = l_m.iter().fold(0.0f64, |a, &x| a.max(x));
        if max_range_m + l_max > MAX_ML_RANGE_M {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::MaxRange,
                reason: format!(
                    "the range bound {max_range_m} m plus the largest half-wavelength {l_max} m \
                     must not exceed {MAX_ML_RANGE_M:e} m"
                ),
            });
        }
        let count: f64 = l_m
            .iter()
            .map(|x| ((max_range_m + l_max) / x).ceil())
            .sum::<f64>()
            + 1.0;
        if count > MAX_ML_CANDIDATES as f64 {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::MaxRange,
                reason: format!(
                    "{max_range_m} m spans {count} candidate vectors, more than {MAX_ML_CANDIDATES}"
                ),
            });
        }
        check_unambiguous(l_m, max_range_m)?;
        let mut l = [0.0; MAX_FREQS];
        l[..l_m.len()].copy_from_slice(l_m);
        let r = Self {
            l,
            len: l_m.len(),
            l_max,
            max_range_m,
            failure_rate: DEFAULT_FAILURE_RATE,
            prior_fit_test: true,
            s_max: 0.0,
            window: 0.0,
            chi2_max: 0.0,
            sigma_rel: DEFAULT_SIGMA_REL,
            min_sigma_range_m: DEFAULT_MIN_SIGMA_RANGE_M,
            fast: FastTable::shared(l_m, max_range_m, l_max),
            walk_free_hi: walk_free_reach(l_m, max_range_m + l_max),
        };
        Ok(r.with_rate(DEFAULT_FAILURE_RATE))
    }

    /// Derived thresholds for failure rate `rate`.
    fn with_rate(mut self, rate: f64) -> Self {
        let nf = self.len;
        self.failure_rate = rate;
        self.s_max = rate / (1.0 - rate);
        // K: walk vectors × (1 + ±1 and ±1±1/±2 neighbours), generously.
        let walk: f64 = self.l[..nf]
            .iter()
            .map(|x| ((self.max_range_m + self.l_max) / x).ceil())
            .sum::<f64>()
            + 1.0;
        let k = walk * (1 + 2 * nf + 2 * nf * nf) as f64;
        self.window = 2.0 * (1000.0 * k / self.s_max).ln();
        self.chi2_max = chi2_isf(rate, nf - 1);
        self
    }

    /// Set the failure rate α of the integrity test, in (0, 1).
    pub fn with_failure_rate(self, rate: f64) -> Result<Self, AmbiguityError> {
        if !(rate > 0.0 && rate < 1.0) {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::FailureRate,
                reason: format!("must lie in (0, 1), got {rate}"),
            });
        }
        Ok(self.with_rate(rate))
    }

    /// Whether the χ² fit test also blocks a decision aided by a prior (default true).
    ///
    /// With the test, a prior that pulls the answer away from what the residues say (a
    /// wrong prediction with a small sigma) makes no claim, and the epoch is resolved from
    /// the residues alone (module docs). A caller whose residues are not the model's — the
    /// descent engine pairs residues measured in different slots, and its noise-free and
    /// pattern-mean residues disagree with each other beyond their nominal sigmas — turns
    /// it off and takes the prior as the independent check, as the ratio test's model
    /// does; the descent then counts every decision against the truth.
    pub fn with_prior_fit_test(mut self, on: bool) -> Self {
        self.prior_fit_test = on;
        self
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
                param: Param::SigmaRel,
                reason: format!("must be finite and positive, got {sigma_rel}"),
            });
        }
        if !(min_range_m.is_finite() && min_range_m > 0.0) {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::MinSigmaRange,
                reason: format!("must be finite and positive, got {min_range_m}"),
            });
        }
        // σ = σ_rel·clamp(D̄, D_min, max(D̃, D_min)) must stay in the accepted sigma range.
        let (s_lo, s_hi) = (
            sigma_rel * min_range_m,
            sigma_rel * self.max_range_m.max(min_range_m),
        );
        if !(s_lo >= MIN_ML_SIGMA_M && s_hi <= MAX_ML_SIGMA_M) {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::SigmaRel,
                reason: format!(
                    "the relative sigmas σ_rel·D = {s_lo:e} … {s_hi:e} m (σ_rel = {sigma_rel}, \
                     D from {min_range_m} m to the bound) must lie in \
                     [{MIN_ML_SIGMA_M:e}, {MAX_ML_SIGMA_M:e}] m"
                ),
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

    /// Resolve one epoch with all details (see the module docs).
    pub fn resolve_detailed(&self, obs: &Observation<'_>) -> Result<MlResolution, AmbiguityError> {
        // The fast path first, outside the walk's large frame.
        let fast = match self.len {
            2 => self.detailed_fast::<2>(obs),
            3 => self.detailed_fast::<3>(obs),
            4 => self.detailed_fast::<4>(obs),
            _ => Err(()),
        };
        match fast {
            Ok(Some(r)) => Ok(r),
            // Valid, and the fast path declined: the walk alone.
            Ok(None) => self.resolve_with(obs, false),
            Err(()) => self.resolve_with(obs, true),
        }
    }

    /// Check, then dispatch on the frequency count (`fast`: try the fast path first).
    fn resolve_with(
        &self,
        obs: &Observation<'_>,
        fast: bool,
    ) -> Result<MlResolution, AmbiguityError> {
        check_observation(&self.l[..self.len], obs, true)?;
        check_ml_ranges(obs)?;
        let aided = self.dispatch_len(obs, fast);
        if obs.prior.is_none() || aided.fit_ok || !self.prior_fit_test {
            return Ok(aided);
        }
        // The best vector with the prior does not fit the residues: the prior contradicts
        // the data (or the data their sigmas). The prior-aided answer makes no claim; the
        // residues alone may still decide, so that a caller whose prior went wrong (a
        // descent feeding its held ranges back) recovers at the first epoch that does.
        let alone = self.dispatch_len(
            &Observation {
                prior: None,
                ..*obs
            },
            fast,
        );
        Ok(if alone.resolution.status == Status::Fixed {
            alone
        } else {
            aided
        })
    }

    /// Dispatch on the frequency count.
    fn dispatch_len(&self, obs: &Observation<'_>, fast: bool) -> MlResolution {
        match self.len {
            2 => self.dispatch::<2>(obs, fast),
            3 => self.dispatch::<3>(obs, fast),
            4 => self.dispatch::<4>(obs, fast),
            5 => self.dispatch::<5>(obs, fast),
            6 => self.dispatch::<6>(obs, fast),
            7 => self.dispatch::<7>(obs, fast),
            _ => self.dispatch::<8>(obs, fast),
        }
    }

    fn dispatch<const N: usize>(&self, obs: &Observation<'_>, fast: bool) -> MlResolution {
        let mut b = [0.0; N];
        b.copy_from_slice(&obs.residues_m[..N]);
        match obs.sigmas_m {
            Some(s) => {
                let model = self.given_model::<N>(s, obs);
                if let (true, Some(t)) = (fast, &self.fast) {
                    if let Some(r) = self.fast_given(t, &b, s, &model, obs) {
                        return r;
                    }
                }
                self.solve(&b, &model, obs)
            }
            None => self.solve(&b, &self.relative_model::<N>(obs), obs),
        }
    }

    /// The reference path: the walk of the module docs for every observation, without
    /// the fast path (kept to check the fast path against; same answers, see
    /// `fast_path_equals_the_reference`).
    #[cfg(any(test, feature = "bench-internals"))]
    pub fn resolve_reference(&self, obs: &Observation<'_>) -> Result<MlResolution, AmbiguityError> {
        self.resolve_with(obs, false)
    }
}

/// The accepted ranges of an observation's sigmas and prior ([`MIN_ML_SIGMA_M`],
/// [`MAX_ML_SIGMA_M`], [`MAX_ML_RANGE_M`]), after [`check_observation`]: an error naming
/// the field otherwise.
fn check_ml_ranges(obs: &Observation<'_>) -> Result<(), AmbiguityError> {
    let ok = |s: f64| (MIN_ML_SIGMA_M..=MAX_ML_SIGMA_M).contains(&s);
    if let Some(s) = obs.sigmas_m {
        if let Some((i, &x)) = s.iter().enumerate().find(|(_, &x)| !ok(x)) {
            return Err(AmbiguityError::InvalidObservation(format!(
                "sigmas_m[{i}] is {x:e} m, outside the accepted [{MIN_ML_SIGMA_M:e}, \
                 {MAX_ML_SIGMA_M:e}] m"
            )));
        }
    }
    if let Some(p) = obs.prior {
        if !ok(p.sigma_m) {
            return Err(AmbiguityError::InvalidObservation(format!(
                "prior_sigma_m is {:e} m, outside the accepted [{MIN_ML_SIGMA_M:e}, \
                 {MAX_ML_SIGMA_M:e}] m",
                p.sigma_m
            )));
        }
        if p.range_m.abs() > MAX_ML_RANGE_M {
            return Err(AmbiguityError::InvalidObservation(format!(
                "prior_m is {:e} m, outside the accepted ±{MAX_ML_RANGE_M:e} m",
                p.range_m
            )));
        }
    }
    Ok(())
}

impl Resolver for MlResolver {
    fn half_wavelengths_m(&self) -> &[f64] {
        &self.l[..self.len]
    }

    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
        if let Some(r) = self.resolve_lean(obs) {
            return Ok(r);
        }
        self.resolve_detailed(obs).map(|r| r.resolution)
    }
}
