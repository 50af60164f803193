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
//! the candidate count are then bit-identical to the walk ([`MlResolver::resolve_reference`]),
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
//! [0, 7300] m the frontier (Python oracle over all integer vectors, 2e5 epochs, sigmas
//! given) is: fixed 97 % ↔ 1e-4 wrong per epoch, 93 % ↔ 1.4e-5, 89 % ↔ 2.7e-6,
//! 77 % ↔ 2e-8. So the issue's "95 % fixed at 2 % and never wrong" cannot both hold over
//! the whole [0, 7300] m for any resolver; over [0, 4500] m (σ ≤ 90 m) it does. With a
//! prior the nearest competitor is one component off by L_3 = 1463 m (the prior pins D);
//! near 7300 m at 3 % (σ = 219 m, L_3/σ = 6.7) even a perfect prior leaves
//! ≈ 2Q(3.34) ≈ 1e-3 of those epochs wrong at full fix, so "99.9 % at 3 %" needs ≈ 3e-6
//! wrong per epoch over [0, 7300] m. Without sigmas the resolver must assume a noise
//! level: the guarantee holds for noise up to the assumption (2 % by default), and a
//! pure relative model cannot fix D ≲ 350 m without a prior (the lcm alias just past D̃,
//! seen with σ_rel·D̃, has posterior ≈ (σ(D)/σ(D̃))² ≈ 5e-5).
//!
//! **Measured** (`integrity_report`, 2e5 epochs per row, seed's printed half-wavelengths;
//! the exact-c ones agree to 0.03 %; relative noise σ_i = σ_rel·D on every residue, D
//! uniform on [0, D_hi); α = 1e-6; "est" = E[P_wrong; fixed], the model's own wrong-fix
//! rate per epoch):
//!
//! | noise | prior σ | sigmas | D_hi | fixed | wrong | est |
//! |---|---|---|---|---|---|---|
//! | 1 % | none | given | 7300 | 99.975 % | 0 | 3e-11 |
//! | 1 % | none | relative 2 % | 7300 | 82.9 % | 0 | 9e-8 |
//! | 2 % | none | given | 7300 | 77.4 % | 0 | 2e-8 |
//! | 2 % | none | given | 4500 | 99.77 % | 0 | 1e-9 |
//! | 2 % | none | relative 2 % | 7300 | 72.3 % | 0 | 9e-8 |
//! | 3 % | 20 m | given | 7300 | 98.18 % | 0 | 6e-9 |
//! | 3 % | 50 m | given | 7300 | 97.69 % | 0 | 8e-9 |
//! | 3 % | 100 m | given | 7300 | 96.2 % | 0 | 1e-8 |
//! | 3 % | 3 %·D | given | 7300 | 93.6 % | 0 | 2e-8 |
//! | 3 % | 50 m | given | 4500 | 99.999 % | 0 | 2e-12 |
//! | 3 % | 50 m | relative 2 % (under-assumed) | 7300 | 99.80 % | 1 | — |
//! | 3 % | 3 %·D | relative 2 % (under-assumed) | 7300 | 99.32 % | 2 | — |
//!
//! The old resolver (α = 0.005, n ≥ −1, one neighbour set) fixed 98.4 % / 94.2 % (sigmas
//! given, 1 % / 2 %) with 0 / 83 wrong per 1e6.
//!
//! **Choosing the assumed σ_rel** (no sigmas, no prior; the printed triple, 2e5 epochs per
//! row, α = 1e-6; `integrity_vs_assumed_sigma`): assuming less noise than there is fixes
//! more and, at half the true level, fixes wrong; assuming more costs fixes near D̃
//! (the (1,1,1) aliases) and below ≈ 350 m (the lcm alias past D̃, module docs above).
//!
//! | assumed | true | D_hi | fixed | wrong | est |
//! |---|---|---|---|---|---|
//! | 1 % | 1 % | 7300 | 98.02 % | 0 | 2e-9 |
//! | 1 % | 2 % | 7300 | 94.49 % | **20** | 2e-9 |
//! | 1 % | 2 % | 4500 | 93.22 % | **8** | 2e-9 |
//! | 1.5 % | 1 % | 7300 | 96.77 % | 0 | 4e-9 |
//! | 1.5 % | 2 % | 7300 | 93.57 % | 0 | 1e-8 |
//! | 2 % (default) | 1 % | 7300 | 82.94 % | 0 | 9e-8 |
//! | 2 % (default) | 2 % | 7300 | 72.33 % | 0 | 9e-8 |
//!
//! No assumed level reaches the issue's 99.9 % (1 %) or 95 % (2 %) without sigmas: pass
//! `sigmas_m` (99.975 % at 1 %, table above). The default stays at twice the nominal
//! noise, so that noise up to twice nominal is inside the assumption; 1.5 % fixed no epoch
//! wrong at 2 % true noise in 2e5 too, but there the guarantee rests on the χ² fit test
//! catching the under-assumed noise, not on the posterior.

// Parallel fixed-size arrays (n, y, L, w) are indexed together throughout.
#![allow(clippy::needless_range_loop)]

use super::{
    check_half_wavelengths, check_max_range, check_observation, check_unambiguous, AmbiguityError,
    Observation, Resolution, Resolver, Status, MAX_FREQS,
};
use crate::fastmath::{rint_small, rint_to_int};
use radnav_core::stats::normal_sf;
use std::sync::{Arc, Mutex, OnceLock};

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
    /// The fast path's tables (sigmas given, 2 to [`FAST_MAX_FREQS`] frequencies).
    fast: Option<Arc<FastTable>>,
    /// The walk cannot visit more than NEAR_CAP vectors while its reach D̃ + e is at
    /// most this, m, whatever the residues (see [`walk_free_reach`]).
    walk_free_hi: f64,
}

/// One evaluated candidate.
#[derive(Clone, Copy)]
struct Cand<const N: usize> {
    n: [i64; N],
    cost: f64,
    chi2: f64,
    range_m: f64,
}

/// A cost model: absolute sigmas given, or relative sigmas. `Acc` holds the running sums
/// the walk updates when one component steps up by L_j.
trait Model<const N: usize> {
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
struct Given<const N: usize> {
    l: [f64; N],
    w: [f64; N],
    wl: [f64; N],
    wt: f64,
    inv_wt: f64,
    wp: f64,
    dp: f64,
    dmax: f64,
}

#[derive(Clone, Copy)]
struct GivenAcc {
    s1: f64,
    s2: f64,
}

impl<const N: usize> Given<N> {
    /// [`Model::exact`]'s (cost, range) without a prior (w_p = 0, the fast path's case):
    /// the prior term w_p·(D − D_p)² is +0 there, and each w·(y − D)² is +0 or positive
    /// (y − D is never −0), so the sum started at the first of these has the same bits —
    /// and the compiler, held to signed zeros, would not drop the term itself.
    #[inline(always)]
    fn exact_no_prior(&self, y: &[f64; N]) -> (f64, f64) {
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
        // Σw(y − D)² + w_p(D − D_p)² = s2 − 2D·s1 + D²·W. (`clamp` here, not
        // `clamp_range`: in the walk's loop it compiles shorter.)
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
struct Relative<const N: usize> {
    l: [f64; N],
    rel: f64,
    dmin: f64,
    dcap: f64,
    wp: f64,
    dp: f64,
    dmax: f64,
}

#[derive(Clone, Copy)]
struct RelAcc {
    sy: f64,
    syy: f64,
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

/// ln x to ~1e-12 without a library call (x positive; falls back to `ln` otherwise).
/// x = 2^e·m, m ∈ [√½, √2): ln x = e·ln 2 + 2·atanh(t), t = (m − 1)/(m + 1), |t| ≤ 0.172.
#[inline(always)]
fn fast_ln(x: f64) -> f64 {
    if !(f64::MIN_POSITIVE..f64::INFINITY).contains(&x) {
        return x.ln();
    }
    let bits = x.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let p = 2.0
        + t2 * (2.0 / 3.0
            + t2 * (2.0 / 5.0
                + t2 * (2.0 / 7.0 + t2 * (2.0 / 9.0 + t2 * (2.0 / 11.0 + t2 * (2.0 / 13.0))))));
    e as f64 * std::f64::consts::LN_2 + t * p
}

/// Survival function of the χ² distribution with k ≥ 1 integer degrees of freedom.
fn chi2_sf(x: f64, k: usize) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let h = 0.5 * x;
    if k % 2 == 0 {
        // e^{−x/2} Σ_{j < k/2} (x/2)^j / j!
        let (mut term, mut sum) = (1.0, 1.0);
        for j in 1..k / 2 {
            term *= h / j as f64;
            sum += term;
        }
        (-h).exp() * sum
    } else {
        // 2Q(√x) + 2φ(√x) Σ_{r=1}^{(k−1)/2} x^{r−½}/(1·3·…·(2r−1))
        let z = x.sqrt();
        let phi = (-h).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let (mut term, mut sum) = (z, 0.0);
        for r in 1..=(k - 1) / 2 {
            if r > 1 {
                term *= x / (2 * r - 1) as f64;
            }
            sum += term;
        }
        2.0 * normal_sf(z) + 2.0 * phi * sum
    }
}

/// The χ² quantile with upper tail probability p (bisection on [`chi2_sf`]).
fn chi2_isf(p: f64, k: usize) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while chi2_sf(hi, k) > p && hi < 1e6 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_sf(mid, k) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// Frequencies up to which the fast path's difference table is built.
const FAST_MAX_FREQS: usize = 4;
/// The largest difference table the fast path builds (entries).
const FAST_MAX_ENTRIES: usize = 1 << 18;
/// Distinct (L, D̃) whose fast-path tables are kept for the process.
const FAST_CACHE: usize = 64;
/// Cells of the anchor's pair table.
const PAIR_CELLS: usize = 1024;
/// Width of the fast path's anchor-mean buckets, m.
const BUCKET_M: f64 = 128.0;
/// Entries kept per bucket (a search that needs more goes to the walk).
const BUCKET_CAP: usize = 192;
/// Walk vectors the fast path evaluates before it hands the epoch to the walk.
const FAST_CAP: usize = 6;

/// One integer difference Δ (anchor → candidate) of the fast path's table.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DiffEntry {
    /// ‖P(Δ∘L)‖, m: the spread of Δ_i·L_i about their mean (P projects out (1, …, 1)).
    norm: f64,
    /// mean_i Δ_i·L_i, m.
    mean: f64,
    d: [i8; FAST_MAX_FREQS],
}

/// Tables of the fast path, built once per resolver (they depend on L and D̃ only).
///
/// **Anchor.** The pair (n_1, n_2) whose n_1·L_1 − n_2·L_2 is nearest to B_2 − B_1 (a
/// sorted table, binary search), the other n_i rounded at the pair's mean range. It
/// only has to be a lattice vector of small unconstrained cost; it need not be a walk
/// vector nor the best.
///
/// **Differences.** Every Δ that can separate the anchor from a walk vector, sorted by
/// ‖P(Δ∘L)‖. For the unconstrained cost c_u(n) = min over D ∈ ℝ of Σ w_i (y_i − D)²
/// (a squared seminorm of y, prior left out) the triangle inequality gives
/// √c(a + Δ) ≥ √c_u(a + Δ) ≥ √w_min·‖P(Δ∘L)‖ − √c_u(a), so once
/// ‖P(Δ∘L)‖ > (√T + √c_u(a))·σ_max no later entry can cost less than T (clipping D to
/// [0, D̃] and the prior term only add to c).
#[derive(Clone, PartialEq)]
struct FastTable {
    /// n_1·L_1 − n_2·L_2, ascending, padded with +∞ to a power of two (≥ one pad).
    pair_v: Vec<f64>,
    pair_n: Vec<[i64; 2]>,
    /// The pair nearest to the centre of each of PAIR_CELLS cells of x = B_2 − B_1 over
    /// [−L_1, L_2] (within a cell width of the nearest one for every x in the cell).
    /// (Until 2026-12-13 the span was [−L_2, L_1]: for L_1 > L_2 an x below −L_2 took
    /// cell 0's pair, up to 609 m off for the seed's triple against the 309 m the
    /// difference table allows for.)
    pair_lut: Vec<u16>,
    /// −L_1 and PAIR_CELLS/(L_1 + L_2).
    pair_x0: f64,
    pair_scale: f64,
    /// Walk vector means lie in [−reach_lo, walk_hi + reach_hi], m.
    reach_lo: f64,
    reach_hi: f64,
    /// G: the anchor pair's |n_1·L_1 − n_2·L_2 − x| is at most this for every x in
    /// [−L_1, L_2] (the table's radii allow for G/2 on each of the pair's components).
    pair_g: f64,
    /// Box the anchor always lies in (component bounds, inclusive).
    a_lo: [i64; FAST_MAX_FREQS],
    a_hi: [i64; FAST_MAX_FREQS],
    /// 1/L_i.
    inv_l: [f64; FAST_MAX_FREQS],
    /// Start of the anchor-mean buckets, m.
    y0: f64,
    /// Per bucket: (first entry, entry count, whether all qualifying entries fit).
    bucket: Vec<(u32, u32, bool)>,
    /// The buckets' entries, each bucket's in order of norm.
    entries: Vec<DiffEntry>,
}

impl std::fmt::Debug for FastTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "FastTable {{ pairs: {}, buckets: {}, entries: {} }}",
            self.pair_n.len(),
            self.bucket.len(),
            self.entries.len()
        )
    }
}

/// ⌊x⌋ for |x| < 2^51 without a library call or a saturating float→int conversion
/// (baseline x86-64 has no `roundsd`): rint by the 2⁵²+2⁵¹ bit pattern, minus one when
/// it rounded up. (Outside that range: some integer, no panic; the callers' arguments are
/// bounded by the residues' [0, L) and D̃.)
#[inline(always)]
fn floor_i64(x: f64) -> i64 {
    let k = rint_to_int(x);
    k - i64::from(rint_small(x) > x)
}

/// The largest walk reach w ≤ `w_max` for which the walk visits at most NEAR_CAP vectors
/// whatever the residues: it visits 1 + Σ_i #{m ≥ 0 : B_i + (m + ½)·L_i < w} ≤ 1 +
/// Σ_i max(⌈w/L_i − ½⌉, 0) of them (B_i ≥ 0), plus at most one per frequency for its
/// incremental breakpoints' rounding. (Bisection on that monotone bound; 0 when even
/// w = 0 exceeds it.)
fn walk_free_reach(l: &[f64], w_max: f64) -> f64 {
    let bound = |w: f64| {
        1 + l.len()
            + l.iter()
                .map(|x| (w / x - 0.5).ceil().max(0.0) as usize)
                .sum::<usize>()
    };
    if bound(w_max) <= NEAR_CAP {
        return w_max;
    }
    if bound(0.0) > NEAR_CAP {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f64, w_max);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if bound(mid) <= NEAR_CAP {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // (A hair below the last good w: the bound's steps are exact in w/L_i.)
    lo * (1.0 - 1e-12)
}

/// a + Δ for a difference-table entry's Δ (first N components).
#[inline(always)]
fn add_diff<const N: usize>(a: &[i64; N], d: &[i8; FAST_MAX_FREQS]) -> [i64; N] {
    let mut m = *a;
    for i in 0..N {
        m[i] += i64::from(d[i]);
    }
    m
}

/// `x.clamp(0.0, dmax)` (the same value for every x, NaN and −0 included: `clamp` is
/// the two compares below) without the `min ≤ max` assertion, which kept `clamp` out of
/// line here.
#[inline(always)]
fn clamp_range(x: f64, dmax: f64) -> f64 {
    let mut v = x;
    if v < 0.0 {
        v = 0.0;
    }
    if v > dmax {
        v = dmax;
    }
    v
}

/// Every Δ with a common t (inside `t_range`) such that |Δ_i·L_i − t| ≤ r_i for all i,
/// depth-first over the components (`d[..i]` fixed). None when the table would be too
/// large or a Δ_i would not fit an i8.
fn collect_differences(
    l: &[f64],
    r: &[f64; FAST_MAX_FREQS],
    (t_lo, t_hi): (f64, f64),
    i: usize,
    d: &mut [i8; FAST_MAX_FREQS],
    out: &mut Vec<DiffEntry>,
) -> Option<()> {
    let nf = l.len();
    if i == nf {
        if out.len() >= FAST_MAX_ENTRIES {
            return None;
        }
        let mut v = [0.0; FAST_MAX_FREQS];
        for k in 0..nf {
            v[k] = d[k] as f64 * l[k];
        }
        let mean = v[..nf].iter().sum::<f64>() / nf as f64;
        let norm = v[..nf]
            .iter()
            .map(|x| (x - mean) * (x - mean))
            .sum::<f64>()
            .sqrt();
        out.push(DiffEntry { norm, mean, d: *d });
        return Some(());
    }
    let lo = ((t_lo - r[i]) / l[i]).ceil() as i64;
    let hi = ((t_hi + r[i]) / l[i]).floor() as i64;
    for di in lo..=hi {
        let c = di as f64 * l[i];
        let (a, b) = (t_lo.max(c - r[i]), t_hi.min(c + r[i]));
        if a > b {
            continue;
        }
        d[i] = i8::try_from(di).ok()?;
        collect_differences(l, r, (a, b), i + 1, d, out)?;
    }
    Some(())
}

impl FastTable {
    /// The tables for (L, D̃), built once per process and shared: a descent or a Monte
    /// Carlo builds a resolver per run, the tables (≈ 0.1 ms to build) depend on L and D̃
    /// only.
    fn shared(l: &[f64], max_range_m: f64, l_max: f64) -> Option<Arc<FastTable>> {
        type Cache = Mutex<Vec<(Vec<u64>, Option<Arc<FastTable>>)>>;
        static CACHE: OnceLock<Cache> = OnceLock::new();
        let mut key: Vec<u64> = l.iter().map(|x| x.to_bits()).collect();
        key.push(max_range_m.to_bits());
        let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
        // A poisoned lock still holds valid tables (they are written whole).
        let mut c = cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, t)) = c.iter().find(|(k, _)| *k == key) {
            return t.clone();
        }
        let t = FastTable::build(l, max_range_m, l_max).map(Arc::new);
        if c.len() < FAST_CACHE {
            c.push((key, t.clone()));
        }
        t
    }

    /// The tables for half-wavelengths `l` and bound D̃, or None when the fast path does
    /// not apply (more than [`FAST_MAX_FREQS`] frequencies, or a table too large).
    fn build(l: &[f64], max_range_m: f64, l_max: f64) -> Option<FastTable> {
        let nf = l.len();
        if !(2..=FAST_MAX_FREQS).contains(&nf) {
            return None;
        }
        // The walk reaches at most D̃ + L_max; its vectors have n_i ≤ mw_i.
        let hi = max_range_m + l_max;
        let mut mw = [0i64; FAST_MAX_FREQS];
        for i in 0..nf {
            mw[i] = (hi / l[i]).ceil() as i64 + 1;
        }
        let mut pairs: Vec<(f64, [i64; 2])> = Vec::new();
        let mut d_hi = 0.0f64;
        for a in 0..=mw[0] {
            for c in 0..=mw[1] {
                let (ya, yc) = (a as f64 * l[0], c as f64 * l[1]);
                pairs.push((ya - yc, [a, c]));
                // The anchor's range estimate, with residues below L: ≤ this.
                d_hi = d_hi.max(0.5 * (ya + yc + l[0] + l[1]));
            }
        }
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
        let size = (pairs.len() + 1).next_power_of_two();
        let mut pair_v: Vec<f64> = pairs.iter().map(|p| p.0).collect();
        let pair_n: Vec<[i64; 2]> = pairs.iter().map(|p| p.1).collect();
        pair_v.resize(size, f64::INFINITY);
        // Anchor box: the pair from the table, the others rounded from a range estimate
        // in [0, d_hi] (residues in [0, L) make the rounded value ≥ −1).
        let mut a_lo = [0i64; FAST_MAX_FREQS];
        let mut a_hi = [0i64; FAST_MAX_FREQS];
        a_hi[0] = mw[0];
        a_hi[1] = mw[1];
        for i in 2..nf {
            a_lo[i] = -1;
            a_hi[i] = (d_hi / l[i]).ceil() as i64 + 1;
        }
        // Differences Δ = walk vector − anchor. A walk vector m at a range D' in its own
        // interval has |y_i(m) − D'| ≤ L_i (≤ L_i/2 when m_i > 0; y_i = B_i < L_i and
        // D' ≤ B_i + L_i/2 when m_i = 0), and the anchor has |y_i(a) − D_est| ≤ E_i
        // (L_i/2 for the rounded components, half the pair mismatch |v − x| ≤ G for the
        // pair), so Δ_i·L_i lies within R_i = L_i + E_i of t = D' − D_est for every i.
        let mut g = 0.0f64;
        // x = B_2 − B_1 ∈ (−L_1, L_2) for residues in [0, L).
        let (x_lo, x_hi) = (-l[0], l[1]);
        let near = |x: f64| {
            pair_v[..pair_n.len()]
                .iter()
                .fold(f64::INFINITY, |m, v| m.min((x - v).abs()))
        };
        g = g.max(near(x_lo)).max(near(x_hi));
        for w in pair_v[..pair_n.len()].windows(2) {
            let mid = 0.5 * (w[0] + w[1]);
            if (x_lo..=x_hi).contains(&mid) {
                g = g.max(0.5 * (w[1] - w[0]));
            }
        }
        // The anchor's pair comes from a cell table: within a cell width of the nearest.
        let cell = (x_hi - x_lo) / PAIR_CELLS as f64;
        g += cell;
        let mut r = [0.0; FAST_MAX_FREQS];
        for i in 0..nf {
            let e = if i < 2 { 0.5 * g } else { 0.5 * l[i] };
            r[i] = l[i] + e + 1e-6 * (1.0 + hi);
        }
        let mut entries = Vec::new();
        let mut d = [0i8; FAST_MAX_FREQS];
        collect_differences(l, &r, (-d_hi - 1.0, hi + 1.0), 0, &mut d, &mut entries)?;
        entries.sort_by(|x, y| x.norm.total_cmp(&y.norm));
        let mut inv_l = [0.0; FAST_MAX_FREQS];
        for i in 0..nf {
            inv_l[i] = 1.0 / l[i];
        }
        // Walk vector means: a walk vector m is the nearest (n ≥ 0) vector at some
        // D' ∈ [0, walk_hi], so y_i ≥ D' − L_i/2 for every i (|y_i − D'| ≤ L_i/2 when
        // m_i > 0; y_i = B_i with D' ≤ B_i + L_i/2 when m_i = 0), and y_i ≤ D' + L_i/2
        // (m_i > 0) or y_i = B_i < L_i ≤ walk_hi + L_i/2 + max(0, L_max/2 − D̃) (m_i = 0):
        // its mean lies in [−L̄/2, walk_hi + L̄/2 + max(0, L_max/2 − D̃)].
        let l_bar = l.iter().sum::<f64>() / nf as f64;
        let reach_lo = 0.5 * l_bar;
        let reach_hi = 0.5 * l_bar + (0.5 * l_max - max_range_m).max(0.0);
        // Per anchor-mean bucket, the entries whose range test can pass there (walk_hi
        // ≤ D̃ + L_max), in norm order, at most BUCKET_CAP of them.
        let (mut y0, mut y1) = (0.0, 0.0);
        for i in 0..nf {
            y0 += a_lo[i] as f64 * l[i];
            y1 += (a_hi[i] + 1) as f64 * l[i];
        }
        let (y0, y1) = (y0 / nf as f64, y1 / nf as f64);
        let nb = ((y1 - y0) / BUCKET_M).ceil() as usize + 1;
        let mut bucket = Vec::with_capacity(nb);
        let mut flat = Vec::new();
        for k in 0..nb {
            let u = y0 + k as f64 * BUCKET_M;
            let lo = -reach_lo - u - BUCKET_M - 1.0;
            let hi = max_range_m + l_max + reach_hi - u + 1.0;
            let start = flat.len();
            let mut all = true;
            for e in entries.iter().filter(|e| (lo..=hi).contains(&e.mean)) {
                if flat.len() - start == BUCKET_CAP {
                    all = false;
                    break;
                }
                flat.push(*e);
            }
            bucket.push((start as u32, (flat.len() - start) as u32, all));
        }
        let mut t = FastTable {
            pair_v,
            pair_n,
            pair_lut: Vec::new(),
            pair_x0: x_lo,
            pair_scale: PAIR_CELLS as f64 / (x_hi - x_lo),
            pair_g: g,
            reach_lo,
            reach_hi,
            a_lo,
            a_hi,
            inv_l,
            y0,
            bucket,
            entries: flat,
        };
        if t.pair_n.len() > u16::MAX as usize {
            return None;
        }
        t.pair_lut = (0..PAIR_CELLS)
            .map(|c| t.nearest_pair(x_lo + (c as f64 + 0.5) * cell) as u16)
            .collect();
        Some(t)
    }

    /// The anchor pair for x = B_2 − B_1 (see `pair_lut`).
    #[inline(always)]
    fn anchor_pair(&self, x: f64) -> [i64; 2] {
        // (x is inside (−L_1, L_2) for valid residues; the clamp keeps any x in the table.)
        let c = floor_i64((x - self.pair_x0) * self.pair_scale).clamp(0, PAIR_CELLS as i64 - 1)
            as usize;
        self.pair_n[self.pair_lut[c] as usize]
    }

    /// The entries for an anchor of mean range `mean_a` (and whether they are all of
    /// them), or None outside the tabulated span.
    #[inline(always)]
    fn bucket(&self, mean_a: f64) -> Option<(&[DiffEntry], bool)> {
        let k = floor_i64((mean_a - self.y0) * (1.0 / BUCKET_M));
        let &(start, len, all) = self.bucket.get(usize::try_from(k).ok()?)?;
        let (start, len) = (start as usize, len as usize);
        Some((self.entries.get(start..start + len)?, all))
    }

    /// Index of the pair whose n_1·L_1 − n_2·L_2 is nearest to x.
    #[inline(always)]
    fn nearest_pair(&self, x: f64) -> usize {
        let v = &self.pair_v;
        // k = number of entries < x (at most len − 1: the last entry is a pad).
        let mut k = 0usize;
        let mut step = v.len() / 2;
        while step > 0 {
            k += if v[k + step - 1] < x { step } else { 0 };
            step /= 2;
        }
        if k > 0 && x - v[k - 1] < v[k] - x {
            k - 1
        } else {
            k
        }
    }
}

impl MlResolver {
    /// A resolver for half-wavelengths `l_m` (2 to [`MAX_FREQS`]) and range bound D̃
    /// `max_range_m`, with the default failure rate and relative sigma.
    pub fn new(l_m: &[f64], max_range_m: f64) -> Result<Self, AmbiguityError> {
        check_half_wavelengths(l_m, "half_wavelengths_m")?;
        check_max_range(max_range_m)?;
        let l_max = l_m.iter().fold(0.0f64, |a, &x| a.max(x));
        if max_range_m + l_max > MAX_ML_RANGE_M {
            return Err(AmbiguityError::InvalidParameter {
                param: "max_range_m",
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
                param: "max_range_m",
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
                param: "failure_rate",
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
        // σ = σ_rel·clamp(D̄, D_min, max(D̃, D_min)) must stay in the accepted sigma range.
        let (s_lo, s_hi) = (
            sigma_rel * min_range_m,
            sigma_rel * self.max_range_m.max(min_range_m),
        );
        if !(s_lo >= MIN_ML_SIGMA_M && s_hi <= MAX_ML_SIGMA_M) {
            return Err(AmbiguityError::InvalidParameter {
                param: "sigma_rel",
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

    /// Cost, χ² and range of the integer vector `n` for an observation (the exact cost
    /// the search minimises; for tests and diagnosis).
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

    fn given_model<const N: usize>(&self, s: &[f64], obs: &Observation<'_>) -> Given<N> {
        let (wp, dp) = Self::prior_terms(obs);
        self.given_from(s, wp, dp)
    }

    /// The model of sigmas `s` (one per frequency) and prior terms (w_p, D_pred).
    #[inline(always)]
    fn given_from<const N: usize>(&self, s: &[f64], wp: f64, dp: f64) -> Given<N> {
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

    fn relative_model<const N: usize>(&self, obs: &Observation<'_>) -> Relative<N> {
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
    #[doc(hidden)]
    pub fn resolve_reference(&self, obs: &Observation<'_>) -> Result<MlResolution, AmbiguityError> {
        self.resolve_with(obs, false)
    }

    /// The fast path (sigmas given, no prior) with the integrity test, in full
    /// (`resolve_detailed`): [`Self::fast_scan`], then [`Self::conclude`]. None when the
    /// epoch needs the walk.
    ///
    /// Identical to the walk (`resolve_reference`) in status, n, range, χ², S and
    /// candidate count; the margin too, except when no other candidate lies inside the
    /// window: then the walk reports its runner-up's incremental cost and the fast path
    /// its exact cost (they differ by rounding, ≈ 1e-14 of Σ w·y²).
    #[inline(always)]
    fn fast_given<const N: usize>(
        &self,
        t: &FastTable,
        b: &[f64; N],
        sig: &[f64],
        model: &Given<N>,
        obs: &Observation<'_>,
    ) -> Option<MlResolution> {
        // With a prior the runner-up is usually pinned by the prior term, which the
        // norm bound ignores: the scan grows past the walk's cost (measured), so the
        // walk decides.
        if N > FAST_MAX_FREQS || sig.len() != N || obs.prior.is_some() {
            return None;
        }
        let (ranked, count) = self.fast_scan(t, b, sig, model, true)?;
        let mut l = [0.0; N];
        l.copy_from_slice(&self.l[..N]);
        Some(self.conclude(b, &l, model, obs, ranked, true, count))
    }

    /// `resolve` for its common case — sigmas given, no prior, 2 to [`FAST_MAX_FREQS`]
    /// frequencies, every input valid — through [`Self::fast_scan`], returning only the
    /// [`Resolution`] (what `conclude` would put in it, by the same operations). None:
    /// the checked route decides (and names bad input).
    #[inline(always)]
    fn resolve_lean(&self, obs: &Observation<'_>) -> Option<Resolution> {
        if obs.prior.is_some() {
            return None;
        }
        let s = obs.sigmas_m?;
        let t = self.fast.as_deref()?;
        match self.len {
            2 => self.lean::<2>(t, obs.residues_m, s),
            3 => self.lean::<3>(t, obs.residues_m, s),
            4 => self.lean::<4>(t, obs.residues_m, s),
            _ => None,
        }
    }

    /// The residues and sigmas of an observation the fast path can take (N of each,
    /// every one valid; the caller has checked that sigmas are given and no prior), or
    /// None: `check_observation`'s tests (residue in [0, L), sigma finite and positive;
    /// NaN fails both), without building its messages.
    #[inline(always)]
    fn fast_inputs<'o, const N: usize>(
        &self,
        r: &'o [f64],
        s: &'o [f64],
    ) -> Option<(&'o [f64; N], &'o [f64; N])> {
        let b: &[f64; N] = r.try_into().ok()?;
        let sig: &[f64; N] = s.try_into().ok()?;
        // (Σσ < ∞ with every σ > 0 holds exactly when every σ is finite, short of an
        // overflow of the sum, which the checked route then accepts. Written so, not as
        // `is_finite` per σ, which compiles to a bit-pattern test of a dozen
        // instructions each.)
        let mut ok = true;
        let mut sum = 0.0;
        for i in 0..N {
            ok &= (b[i] >= 0.0)
                & (b[i] < self.l[i])
                & (sig[i] >= MIN_ML_SIGMA_M)
                & (sig[i] <= MAX_ML_SIGMA_M);
            sum += sig[i];
        }
        (ok & (sum < f64::INFINITY)).then_some((b, sig))
    }

    /// `resolve_detailed` through the fast path: Err(()) when the observation is not
    /// the fast path's (no sigmas, a prior, another frequency count, or bad input: the
    /// checked route decides), Ok(None) when the fast path hands it to the walk.
    #[inline(always)]
    fn detailed_fast<const N: usize>(
        &self,
        obs: &Observation<'_>,
    ) -> Result<Option<MlResolution>, ()> {
        let (Some(s), None, Some(t)) = (obs.sigmas_m, obs.prior, self.fast.as_deref()) else {
            return Err(());
        };
        let (b, sig) = self.fast_inputs::<N>(obs.residues_m, s).ok_or(())?;
        let model = self.given_from::<N>(sig, 0.0, 0.0);
        Ok(self.fast_given(t, b, sig, &model, obs))
    }

    #[inline(always)]
    fn lean<const N: usize>(&self, t: &FastTable, r: &[f64], s: &[f64]) -> Option<Resolution> {
        let (b, sig) = self.fast_inputs::<N>(r, s)?;
        let model = self.given_from::<N>(sig, 0.0, 0.0);
        let ((best, second, s), _) = self.fast_scan(t, b, sig, &model, false)?;
        // `conclude` without a prior (complete: the fast path hands incomplete searches to
        // the walk). Its χ² fit statistic, data_chi2, is the best cost but for its range
        // d' = clamp(Σw·y / Σw) where the cost has d = clamp(Σw·y · (1/Σw)): |d − d'| ≤
        // δ = 3.01·2⁻⁵³·D̃, so (f(x) = Σ w (y − x)², |f'| ≤ 2√(W·f), 2ab ≤ a²/ε + ε·b² with
        // ε = 1e-9, and each evaluation good to 8·2⁻⁵³ relative) the two differ by less
        // than 1.2e-22·W·D̃² + 1.01e-9·f. Only within the tolerance below of the threshold
        // is the statistic computed.
        let c = best.cost;
        let tol =
            1e-21 * model.wt * self.max_range_m * self.max_range_m + 4e-9 * (c + self.chi2_max);
        let fit_ok = if c + tol < self.chi2_max {
            true
        } else if c - tol > self.chi2_max {
            false
        } else {
            let mut yb = [0.0; N];
            for i in 0..N {
                yb[i] = best.n[i] as f64 * self.l[i] + b[i];
            }
            model.data_chi2(&yb) <= self.chi2_max
        };
        let finite = best.cost.is_finite() && best.range_m.is_finite() && !second.is_nan();
        let status = if fit_ok && s <= self.s_max && finite {
            Status::Fixed
        } else {
            Status::Failed
        };
        let mut n = [0i64; MAX_FREQS];
        n[..N].copy_from_slice(&best.n);
        Some(Resolution {
            range_m: best.range_m,
            n,
            n_len: N,
            status,
            margin: second - best.cost,
        })
    }

    /// The fast path's search (sigmas given, no prior): the walk vectors that can matter,
    /// found from an anchor through the sorted difference table ([`FastTable`]), then the
    /// walk's own ranking: ((best, second cost, S), walk length). None when the epoch needs
    /// the walk: the window calls for off-walk neighbours, the walk is longer than the
    /// near list, more than [`FAST_CAP`] walk vectors come into question, or a decision
    /// lies within rounding of a threshold (window edge, walk membership, the walk's end)
    /// where the walk's incremental sums could decide otherwise.
    #[inline(always)]
    fn fast_scan<const N: usize>(
        &self,
        t: &FastTable,
        b: &[f64; N],
        sig: &[f64],
        model: &Given<N>,
        need_count: bool,
    ) -> Option<((Cand<N>, f64, f64), usize)> {
        let mut l = [0.0; N];
        l.copy_from_slice(&self.l[..N]);
        let window = self.window;
        let mut s_hi = 0.0f64;
        for &x in sig {
            if x > s_hi {
                s_hi = x;
            }
        }
        // The walk's reach, with max σ_i for its 1/√(min w_i) (equal up to rounding; the
        // reach is only compared with allowances below). (L_max.min(8σ) by a plain
        // compare: σ is finite here.)
        let e8 = 8.0 * s_hi;
        let walk_hi = self.max_range_m + if e8 < self.l_max { e8 } else { self.l_max };
        // Rounding allowances: incremental costs carry ≲ 1e-14·Σ w·y², incremental
        // breakpoints ≲ 1e-11 m.
        let span = walk_hi + self.l_max;
        let slack = 1e-10 * (model.wt * span * span + model.wp * model.dp * model.dp);
        let eps_m = 1e-9 * span;

        // --- Walk length: 1 + Σ_i #{m ≥ 0 : B_i + (m + ½)L_i < walk_hi} = 1 + Σ_i
        // max(⌈x_i⌉, 0), x_i = (walk_hi − B_i)/L_i − ½; x_i within 1e-9 of an integer is
        // left to the walk (its incremental breakpoints could count it either way).
        // (Not needed when the caller does not report it and no residues could make the
        // walk longer than the near list; 0 then.)
        let mut count = 0i64;
        if need_count || walk_hi > self.walk_free_hi {
            count = 1;
            let mut edge = false;
            for i in 0..N {
                let x = (walk_hi - b[i]) * t.inv_l[i] - 0.5;
                let k = rint_small(x);
                edge |= (k - x).abs() < 1e-9;
                let c = rint_to_int(x) + i64::from(k < x);
                count += c.max(0);
            }
            if edge || count > NEAR_CAP as i64 {
                return None;
            }
        }

        // --- Anchor, its unconstrained cost (two-pass, prior left out) and mean.
        let p = t.anchor_pair(b[1] - b[0]);
        let mut a = [0i64; N];
        a[0] = p[0];
        a[1] = p[1];
        let d_est = 0.5 * (p[0] as f64 * l[0] + b[0] + p[1] as f64 * l[1] + b[1]);
        for i in 2..N {
            a[i] = floor_i64((d_est - b[i]) * t.inv_l[i] + 0.5);
        }
        let mut ya = [0.0; N];
        let (mut swy, mut sy) = (0.0, 0.0);
        let mut outside = false;
        for i in 0..N {
            outside |= a[i] < t.a_lo[i] || a[i] > t.a_hi[i];
            ya[i] = a[i] as f64 * l[i] + b[i];
            swy += model.w[i] * ya[i];
            sy += ya[i];
        }
        if outside {
            return None;
        }
        // (Without a prior 1/Σw is the model's 1/W.)
        let ma = swy * model.inv_wt;
        let mut cu = 0.0;
        for i in 0..N {
            cu += model.w[i] * (ya[i] - ma) * (ya[i] - ma);
        }
        let r0 = cu.sqrt();
        // A walk vector's mean y lies in [−L̄/2, walk_hi + L̄/2 + max(0, L_max/2 − D̃)]
        // (see `FastTable::build`), here with the breakpoints' rounding allowance.
        let mean_a = sy * (1.0 / N as f64);
        let (mean_lo, mean_hi) = (-t.reach_lo - eps_m, walk_hi + t.reach_hi + eps_m);

        // --- Walk vectors in order of the bound, until it passes T = max(best + W,
        // second) + slack. Each evaluated vector is kept as (cost, range, entry).
        let mut fc = [0.0f64; FAST_CAP];
        let mut fr = [0.0f64; FAST_CAP];
        let mut fd = [[0i8; FAST_MAX_FREQS]; FAST_CAP];
        let mut fk = [0i64; FAST_CAP];
        let mut nf = 0usize;
        let (mut c1, mut c2) = (f64::INFINITY, f64::INFINITY);
        // T = max(c1 + W, c2) + slack and the norm bound it gives; both only fall.
        let mut tt = f64::INFINITY;
        let mut lim = f64::INFINITY;
        let (entries, _) = t.bucket(mean_a)?;
        let mut exhausted = true;
        for e in entries {
            if e.norm > lim {
                exhausted = false;
                break;
            }
            let my = mean_a + e.mean;
            if my < mean_lo || my > mean_hi {
                continue;
            }
            let mut m = [0i64; N];
            let mut neg = false;
            for i in 0..N {
                m[i] = a[i] + i64::from(e.d[i]);
                neg |= m[i] < 0;
            }
            if neg {
                continue;
            }
            let mut y = [0.0; N];
            for i in 0..N {
                // (m_i is inside the anchor box plus an i8: `as i32` is exact, and its
                // conversion to f64 is one instruction, the i64 one several.)
                y[i] = f64::from(m[i] as i32) * l[i] + b[i];
            }
            // A vector costing more than T can be neither inside the final window nor
            // the runner-up (T only falls), walk vector or not: not kept.
            let (cost, range_m) = model.exact_no_prior(&y);
            if cost > tt {
                continue;
            }
            // Walk membership: the D intervals where each m_i is the nearest n ≥ 0 meet
            // inside [0, walk_hi].
            let (mut lo, mut hi) = (0.0f64, walk_hi);
            for i in 0..N {
                // (Plain comparisons: `f64::max` spends seven instructions on NaN, and
                // nothing here is NaN.)
                let enter = y[i] - 0.5 * l[i];
                if m[i] > 0 && enter > lo {
                    lo = enter;
                }
                let leave = y[i] + 0.5 * l[i];
                if leave < hi {
                    hi = leave;
                }
            }
            if lo > hi + eps_m {
                continue;
            }
            if lo > hi - eps_m || nf == FAST_CAP {
                return None;
            }
            fc[nf] = cost;
            fr[nf] = range_m;
            fk[nf] = m.iter().sum();
            fd[nf] = e.d;
            nf += 1;
            if cost < c1 {
                c2 = c1;
                c1 = cost;
            } else if cost < c2 {
                c2 = cost;
            } else {
                continue;
            }
            // T = max(c1 + W, c2) + slack (plain compare: nothing here is NaN).
            let e1 = c1 + window;
            tt = if e1 > c2 { e1 } else { c2 } + slack;
            lim = (tt.sqrt() + r0) * s_hi * (1.0 + 1e-12);
        }
        if exhausted || nf == 0 {
            // The bucket's list ended before the bound (or held no walk vector): the walk
            // decides. (With every entry kept the list would hold every walk vector, but
            // the vectors above T are not counted, so that cannot be checked here.)
            return None;
        }

        // --- The window's walk vectors, in walk order (Σ n rises by one per step).
        let edge = c1 + window;
        let mut ci = [0u8; FAST_CAP];
        let mut ck = [0i64; FAST_CAP];
        let mut nc = 0usize;
        for k in 0..nf {
            if (fc[k] - edge).abs() <= slack {
                return None;
            }
            if fc[k] < edge {
                let key = fk[k];
                let mut j = nc;
                while j > 0 && ck[j - 1] > key {
                    ci[j] = ci[j - 1];
                    ck[j] = ck[j - 1];
                    j -= 1;
                }
                ci[j] = k as u8;
                ck[j] = key;
                nc += 1;
            }
        }
        let cand = |k: usize| Cand {
            n: add_diff(&a, &fd[k]),
            cost: fc[k],
            chi2: fc[k],
            range_m: fr[k],
        };
        let mut ib = 0usize;
        for j in 1..nc {
            if fc[ci[j] as usize] < fc[ci[ib] as usize] {
                ib = j;
            }
        }
        let best = cand(ci[ib] as usize);
        let (q, level) = model.q_bound((best.cost, best.chi2, best.range_m), window);
        if q.iter().any(|&x| x < level) {
            // Off-walk neighbours could matter: the walk's neighbour search decides.
            return None;
        }
        let (best, mut second, s) = if nc == 1 {
            // `rank` over the best alone.
            (best, f64::INFINITY, 0.0)
        } else {
            let mut cands = [best; FAST_CAP];
            for j in 0..nc {
                cands[j] = cand(ci[j] as usize);
            }
            rank(&cands[..nc], &[], best)
        };
        if !second.is_finite() {
            // c2.max(best.cost), by a plain compare (neither is NaN).
            second = if c2 > best.cost { c2 } else { best.cost };
        }
        // No overflow (the walk fits in the near list), no neighbours needed: complete.
        Some(((best, second, s), count as usize))
    }

    /// The walk, the off-walk neighbours and the integrity test (module docs).
    fn solve<const N: usize, M: Model<N>>(
        &self,
        b: &[f64; N],
        model: &M,
        obs: &Observation<'_>,
    ) -> MlResolution {
        let mut l = [0.0; N];
        l.copy_from_slice(&self.l[..N]);
        let window = self.window;
        let walk_hi = self.max_range_m + self.l_max.min(8.0 * model.sigma_top());

        // --- Walk D over [0, D̃ + e], nearest n ≥ 0 at each D.
        let mut n = [0i64; N];
        let mut y = *b;
        let mut next = [0.0; N];
        for i in 0..N {
            next[i] = b[i] + 0.5 * l[i];
        }
        let mut acc = model.init(&y);
        let mut best_c = model.cost(&acc);
        let mut second_c = f64::INFINITY;
        let mut near_c = [0.0f64; NEAR_CAP];
        let mut near_n = [[0i64; N]; NEAR_CAP];
        let mut near_in = [NONE; NEAR_CAP];
        let mut near_out = [NONE; NEAR_CAP];
        near_c[0] = best_c;
        let mut near_len = 1usize;
        // Index in the near list of the previous walk vector (NEAR_CAP: not there).
        let mut last = 0usize;
        let mut overflow = false;
        let mut count = 1usize;
        loop {
            let mut j = 0;
            for i in 1..N {
                if next[i] < next[j] {
                    j = i;
                }
            }
            if next[j] >= walk_hi || count >= MAX_ML_CANDIDATES {
                break;
            }
            if last < NEAR_CAP {
                near_out[last] = j as u8;
            }
            let y_old = y[j];
            y[j] += l[j];
            n[j] += 1;
            next[j] += l[j];
            model.step(&mut acc, j, y_old);
            let c = model.cost(&acc);
            count += 1;
            if c < best_c {
                second_c = best_c;
                best_c = c;
            } else if c < second_c {
                second_c = c;
            }
            last = NEAR_CAP;
            if c < best_c + window {
                if near_len == NEAR_CAP {
                    // Drop the entries the improved best has pushed out of the window.
                    let mut k = 0;
                    for i in 0..near_len {
                        if near_c[i] < best_c + window {
                            near_c[k] = near_c[i];
                            near_n[k] = near_n[i];
                            near_in[k] = near_in[i];
                            near_out[k] = near_out[i];
                            k += 1;
                        }
                    }
                    near_len = k;
                }
                let slot = if near_len < NEAR_CAP {
                    near_len += 1;
                    near_len - 1
                } else {
                    // Full of candidates inside the window: not decidable here. Keep the
                    // best vector in the list by replacing the worst entry.
                    overflow = true;
                    let mut w = 0;
                    for i in 1..NEAR_CAP {
                        if near_c[i] > near_c[w] {
                            w = i;
                        }
                    }
                    if c < near_c[w] {
                        w
                    } else {
                        NEAR_CAP
                    }
                };
                if slot < NEAR_CAP {
                    near_c[slot] = c;
                    near_n[slot] = n;
                    near_in[slot] = j as u8;
                    near_out[slot] = NONE;
                    last = slot;
                }
            }
        }

        // --- Exact costs of the walk vectors inside the window.
        let mut cands = [Cand {
            n: [0i64; N],
            cost: f64::INFINITY,
            chi2: f64::INFINITY,
            range_m: 0.0,
        }; NEAR_CAP];
        let mut nc = 0usize;
        let mut ib = 0usize;
        for k in 0..near_len {
            if near_c[k] >= best_c + window {
                continue;
            }
            let mut yk = [0.0; N];
            for i in 0..N {
                yk[i] = near_n[k][i] as f64 * l[i] + b[i];
            }
            let (cost, chi2, range_m) = model.exact(&yk);
            cands[nc] = Cand {
                n: near_n[k],
                cost,
                chi2,
                range_m,
            };
            near_in[nc] = near_in[k];
            near_out[nc] = near_out[k];
            if cost < cands[ib].cost {
                ib = nc;
            }
            nc += 1;
        }
        let best = cands[ib];

        // --- Off-walk neighbours of the walk vectors inside the window.
        let (q, level) = model.q_bound((best.cost, best.chi2, best.range_m), window);
        let mut qs = q;
        qs.sort_by(f64::total_cmp);
        let one = qs[0] < level;
        let two = qs[0] + qs[1] < level;
        let three = N >= 3 && qs.iter().take(3).sum::<f64>() < level;
        let mut complete = !overflow && !three;
        let (best, mut second, s, ne) = if one {
            self.neighbours(
                &cands[..nc],
                &near_in[..nc],
                &near_out[..nc],
                best,
                (&q, level, two),
                (b, &l, walk_hi),
                model,
                &mut complete,
            )
        } else {
            let (best, second, s) = rank(&cands[..nc], &[], best);
            (best, second, s, 0)
        };
        if !second.is_finite() {
            // Nothing else inside the window: the walk's runner-up (beyond the window,
            // incremental cost).
            second = second_c.max(best.cost);
        }
        self.conclude(b, &l, model, obs, (best, second, s), complete, count + ne)
    }

    /// The integrity test on the ranked candidates and the answer (shared by the walk and
    /// the fast path, so that both decide with the same operations).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn conclude<const N: usize, M: Model<N>>(
        &self,
        b: &[f64; N],
        l: &[f64; N],
        model: &M,
        obs: &Observation<'_>,
        (best, second, s): (Cand<N>, f64, f64),
        complete: bool,
        candidates: usize,
    ) -> MlResolution {
        let p_wrong = s / (1.0 + s);
        let mut yb = [0.0; N];
        for i in 0..N {
            yb[i] = best.n[i] as f64 * l[i] + b[i];
        }
        let chi2_data = model.data_chi2(&yb);
        // The fit test guards every decision: with a prior too (unless the caller turned
        // that off), a best vector whose reconstructions disagree beyond their sigmas is
        // no claim (`resolve_with` then asks the residues alone).
        let fit_ok = chi2_data <= self.chi2_max || (obs.prior.is_some() && !self.prior_fit_test);
        // (a backstop: with the accepted sigmas and ranges every cost is finite; a
        // non-finite one never makes a claim)
        let finite = best.cost.is_finite() && best.range_m.is_finite() && !second.is_nan();
        let fixed = complete && fit_ok && s <= self.s_max && finite;
        let (status, range_m) = if fixed {
            (Status::Fixed, best.range_m)
        } else if let Some(p) = obs.prior {
            (Status::Held, p.range_m)
        } else {
            (Status::Failed, best.range_m)
        };
        let mut nn = [0i64; MAX_FREQS];
        nn[..N].copy_from_slice(&best.n);
        MlResolution {
            resolution: Resolution {
                range_m,
                n: nn,
                n_len: N,
                status,
                margin: second - best.cost,
            },
            cost_best: best.cost,
            cost_second: second,
            p_wrong,
            chi2_best: chi2_data,
            fit_ok,
            complete,
            best_range_m: best.range_m,
            candidates,
        }
    }

    /// The off-walk ±1 (±1±1, ±2) neighbours of the window's walk vectors, then the
    /// ranking over all of them: (best, second cost, S, neighbours evaluated).
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn neighbours<const N: usize, M: Model<N>>(
        &self,
        cands: &[Cand<N>],
        near_in: &[u8],
        near_out: &[u8],
        best: Cand<N>,
        (q, level, two): (&[f64; N], f64, bool),
        (b, l, walk_hi): (&[f64; N], &[f64; N], f64),
        model: &M,
        complete: &mut bool,
    ) -> (Cand<N>, f64, f64, usize) {
        let nc = cands.len();
        let mut complete_here = *complete;
        let mut extra = [Cand {
            n: [0i64; N],
            cost: f64::INFINITY,
            chi2: f64::INFINITY,
            range_m: 0.0,
        }; EXTRA_CAP];
        let mut ne = 0usize;
        let push = |m: [i64; N], extra: &mut [Cand<N>; EXTRA_CAP], ne: &mut usize| -> bool {
            if m.iter().any(|&x| x < 0) || self.is_walk_vector(&m, b, l, walk_hi) {
                return true;
            }
            if extra[..*ne].iter().any(|c| c.n == m) {
                return true;
            }
            if *ne == EXTRA_CAP {
                return false;
            }
            let mut ym = [0.0; N];
            for i in 0..N {
                ym[i] = m[i] as f64 * l[i] + b[i];
            }
            let (cost, chi2, range_m) = model.exact(&ym);
            extra[*ne] = Cand {
                n: m,
                cost,
                chi2,
                range_m,
            };
            *ne += 1;
            true
        };
        for k in 0..nc {
            let a = cands[k].n;
            for jj in 0..N {
                for s in [-1i64, 1] {
                    // a − e_in and a + e_out are the walk's own neighbours.
                    if (s == -1 && near_in[k] as usize == jj)
                        || (s == 1 && near_out[k] as usize == jj)
                    {
                        continue;
                    }
                    if q[jj] >= level {
                        continue;
                    }
                    let mut m = a;
                    m[jj] += s;
                    complete_here &= push(m, &mut extra, &mut ne);
                    if two && 9.0 * q[jj] < level {
                        m[jj] += s;
                        complete_here &= push(m, &mut extra, &mut ne);
                    }
                }
                if two {
                    for kk in jj + 1..N {
                        if q[jj] + q[kk] >= level {
                            continue;
                        }
                        for (s1, s2) in [(-1i64, -1i64), (-1, 1), (1, -1), (1, 1)] {
                            let mut m = a;
                            m[jj] += s1;
                            m[kk] += s2;
                            complete_here &= push(m, &mut extra, &mut ne);
                        }
                    }
                }
            }
        }
        *complete = complete_here;
        let (best, second, s) = rank(cands, &extra[..ne], best);
        (best, second, s, ne)
    }

    /// Whether `m` is a vector the walk visits: the D intervals on which each m_i is the
    /// nearest (n ≥ 0) integer meet inside [0, walk_hi].
    #[inline]
    fn is_walk_vector<const N: usize>(
        &self,
        m: &[i64; N],
        b: &[f64; N],
        l: &[f64; N],
        walk_hi: f64,
    ) -> bool {
        let (mut lo, mut hi) = (0.0f64, walk_hi);
        for i in 0..N {
            let mi = m[i] as f64;
            if m[i] > 0 {
                lo = lo.max(b[i] + (mi - 0.5) * l[i]);
            }
            hi = hi.min(b[i] + (mi + 0.5) * l[i]);
        }
        lo <= hi
    }
}

/// Best, second-best cost and S = Σ_{a ≠ best} exp(−Δc/2) over the candidates inside
/// the window (`best` is the walk's best; a neighbour can only tie it within rounding).
fn rank<const N: usize>(
    cands: &[Cand<N>],
    extra: &[Cand<N>],
    best: Cand<N>,
) -> (Cand<N>, f64, f64) {
    let mut best = best;
    for c in extra {
        if c.cost < best.cost {
            best = *c;
        }
    }
    let mut s = 0.0;
    let mut second = f64::INFINITY;
    for c in cands.iter().chain(extra) {
        if c.n == best.n {
            continue;
        }
        let d = c.cost - best.cost;
        if d < S_CUTOFF {
            s += (-0.5 * d).exp();
        }
        if c.cost < second {
            second = c.cost;
        }
    }
    (best, second, s)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::{CrtResolver, Prior, SeedResolver};
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, StandardNormal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The seed's printed half-wavelengths (c = 3e8) and the exact-c ones (SPEC A.2).
    const L3: [f64; 3] = [2438.0, 1829.0, 1463.0];
    const L3C: [f64; 3] = [2436.5446846553964, 1827.3342557600877, 1462.4022341463415];
    const L4: [f64; 4] = [2438.0, 1829.0, 1463.0, 800.0];

    fn resid(d: f64, l: &[f64]) -> Vec<f64> {
        l.iter().map(|x| d.rem_euclid(*x)).collect()
    }

    fn gauss(rng: &mut Xoshiro256PlusPlus) -> f64 {
        StandardNormal.sample(rng)
    }

    /// Residues of D + ε_i (ε_i = s·z) and the true integers, or None when D + ε < 0.
    fn draw(
        rng: &mut Xoshiro256PlusPlus,
        d: f64,
        s: f64,
        l: &[f64],
    ) -> Option<(Vec<f64>, Vec<i64>)> {
        let mut b = Vec::with_capacity(l.len());
        let mut nt = Vec::with_capacity(l.len());
        for &li in l {
            let m = d + s * gauss(rng);
            if m < 0.0 {
                return None;
            }
            let mut k = (m / li).floor();
            let mut r = m - k * li;
            if r >= li {
                r = 0.0;
                k += 1.0;
            }
            b.push(r);
            nt.push(k as i64);
        }
        Some((b, nt))
    }

    /// Brute force over every n ≥ 0 in a box that holds all ranges up to D̃ + L_max + L:
    /// the best cost and vector and S = Σ_{a ≠ best} exp(−Δc/2).
    fn brute(r: &MlResolver, obs: &Observation<'_>) -> (f64, Vec<i64>, f64, f64) {
        let l = r.half_wavelengths_m().to_vec();
        let hi: Vec<i64> = l
            .iter()
            .map(|x| ((r.max_range_m + 2.0 * r.l_max) / x).ceil() as i64)
            .collect();
        let mut all = Vec::new();
        let mut n = vec![0i64; l.len()];
        'outer: loop {
            let (c, chi2, _) = r.cost_of(&n, obs).unwrap();
            all.push((c, n.clone(), chi2));
            let mut i = 0;
            loop {
                if i == l.len() {
                    break 'outer;
                }
                n[i] += 1;
                if n[i] <= hi[i] {
                    break;
                }
                n[i] = 0;
                i += 1;
            }
        }
        let ib = (0..all.len())
            .min_by(|&a, &b| all[a].0.total_cmp(&all[b].0))
            .unwrap();
        let cb = all[ib].0;
        let s: f64 = all
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != ib)
            .map(|(_, a)| (-(a.0 - cb) / 2.0).exp())
            .sum();
        (cb, all[ib].1.clone(), s, all[ib].2)
    }

    /// The fast path alone (None: it hands the epoch to the walk).
    fn fast_only(r: &MlResolver, obs: &Observation<'_>) -> Option<MlResolution> {
        let t = r.fast.as_ref()?;
        let s = obs.sigmas_m?;
        fn go<const N: usize>(
            r: &MlResolver,
            t: &FastTable,
            s: &[f64],
            obs: &Observation<'_>,
        ) -> Option<MlResolution> {
            let mut b = [0.0; N];
            b.copy_from_slice(obs.residues_m);
            r.fast_given(t, &b, s, &r.given_model::<N>(s, obs), obs)
        }
        match r.len {
            2 => go::<2>(r, t, s, obs),
            3 => go::<3>(r, t, s, obs),
            4 => go::<4>(r, t, s, obs),
            _ => None,
        }
    }

    /// The fast path makes the walk's decisions: on random epochs (1 %, 2 %, 3 % noise;
    /// no prior, a 20 m prior, a 3 %·D prior; equal, unequal and no sigmas; D uniform on
    /// [0, 7300] m and near 0 and near D̃; printed and exact-c triples, four and two
    /// frequencies) the public path and the walk agree bit for bit in status, n, range,
    /// best cost, χ², P_wrong, completeness and candidate count, and in the margin except
    /// where the walk reports its runner-up's incremental cost (then within 1e-9
    /// relative). `ML_FAST_TRIALS` sets the epoch count (default 400 000).
    #[test]
    fn fast_path_equals_the_reference() {
        let trials: usize = env_or("ML_FAST_TRIALS", 400_000);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2026);
        let sets: [&[f64]; 4] = [&L3, &L3C, &L4, &L3[..2]];
        let rs: Vec<MlResolver> = sets
            .iter()
            .map(|l| MlResolver::new(l, 7300.0).unwrap())
            .collect();
        let (mut done, mut fast, mut margin_exact, mut fixed) = (0usize, 0usize, 0usize, 0usize);
        // Epochs of the benchmarked kind (seed's triple, 1 %, sigmas given, no prior) and
        // how many of them the fast path took.
        let (mut common, mut common_fast) = (0usize, 0usize);
        let mut margin_rel = 0.0f64;
        while done < trials {
            // Mostly the seed's triple (the benchmarked case).
            let which = [0, 0, 0, 0, 1, 2, 3][rng.random_range(0..7)];
            let (l, r) = (sets[which], &rs[which]);
            let d: f64 = match rng.random_range(0..10) {
                0 => rng.random_range(0.0..30.0),
                1 => rng.random_range(7250.0..7300.0),
                _ => rng.random_range(0.0..7300.0),
            };
            let rel = [0.01, 0.02, 0.03][rng.random_range(0..3)];
            let s = rel * d + 1.0;
            let Some((b, _)) = draw(&mut rng, d, s, l) else {
                continue;
            };
            done += 1;
            let sig: Vec<f64> = match rng.random_range(0..3) {
                0 => l.iter().map(|_| s * rng.random_range(0.5..2.0)).collect(),
                _ => vec![s; l.len()],
            };
            // Half without a prior (the fast path's case; with one the walk decides).
            let prior = match rng.random_range(0..4) {
                0 | 1 => None,
                2 => Some(20.0),
                _ => Some(0.03 * d + 1.0),
            }
            .map(|ps| Prior {
                range_m: d + ps * gauss(&mut rng),
                sigma_m: ps,
            });
            let given = rng.random_range(0..5) > 0;
            let obs = Observation {
                residues_m: &b,
                sigmas_m: given.then_some(&sig[..]),
                prior,
            };
            let want = r.resolve_reference(&obs).unwrap();
            let got = r.resolve_detailed(&obs).unwrap();
            let took = fast_only(r, &obs).is_some();
            fast += took as usize;
            if which == 0 && rel == 0.01 && given && prior.is_none() {
                common += 1;
                common_fast += took as usize;
            }
            let (w, g) = (&want.resolution, &got.resolution);
            let ctx = || {
                format!("L={l:?} D={d} b={b:?} sig={sig:?} given={given} prior={prior:?}\nwant {want:?}\ngot  {got:?}")
            };
            assert_eq!(g.status, w.status, "{}", ctx());
            assert_eq!(g.n(), w.n(), "{}", ctx());
            assert_eq!(g.range_m.to_bits(), w.range_m.to_bits(), "{}", ctx());
            assert_eq!(
                got.cost_best.to_bits(),
                want.cost_best.to_bits(),
                "{}",
                ctx()
            );
            assert_eq!(
                got.chi2_best.to_bits(),
                want.chi2_best.to_bits(),
                "{}",
                ctx()
            );
            assert_eq!(got.p_wrong.to_bits(), want.p_wrong.to_bits(), "{}", ctx());
            assert_eq!(
                got.best_range_m.to_bits(),
                want.best_range_m.to_bits(),
                "{}",
                ctx()
            );
            assert_eq!(
                (got.fit_ok, got.complete),
                (want.fit_ok, want.complete),
                "{}",
                ctx()
            );
            assert_eq!(got.candidates, want.candidates, "{}", ctx());
            // `resolve` (its lean route when sigmas are given without a prior) returns
            // exactly `resolve_detailed`'s resolution.
            let lean = r.resolve(&obs).unwrap();
            assert_eq!(
                (
                    lean.status,
                    lean.n(),
                    lean.range_m.to_bits(),
                    lean.margin.to_bits()
                ),
                (g.status, g.n(), g.range_m.to_bits(), g.margin.to_bits()),
                "lean {lean:?}: {}",
                ctx()
            );
            if g.margin.to_bits() == w.margin.to_bits() {
                margin_exact += 1;
            } else {
                margin_rel = margin_rel.max((g.margin - w.margin).abs() / w.margin.abs().max(1.0));
                assert!(
                    (g.margin - w.margin).abs() <= 1e-9 * w.margin.abs().max(1.0),
                    "margin {} vs {}: {}",
                    g.margin,
                    w.margin,
                    ctx()
                );
            }
            fixed += (g.status == Status::Fixed) as usize;
        }
        println!(
            "{done} epochs: fast path {fast}, margin bit-identical {margin_exact} (largest \
             relative difference otherwise {margin_rel:.1e}), fixed {fixed}; \
             seed's triple at 1 % with sigmas, no prior: fast path {common_fast} of {common}"
        );
        // The fast path must carry the common case (it is the point of it).
        assert!(
            common_fast * 100 >= common * 90,
            "{common_fast} of {common}"
        );
    }

    /// `resolve`'s lean route (sigmas given, no prior) against the walk, near the
    /// thresholds it decides with shortcuts: the χ² fit test (the stated sigmas scaled
    /// so that the true vector's χ² lies within 1e-17 … 1e-2 relative of the quantile, on
    /// both sides), the integrity test's S (2 % and 3 % noise near D̃, where the ±(1,1,1)
    /// aliases come within the window), D near 0 and near D̃, equal and unequal sigmas;
    /// the four resolvers of `fast_path_equals_the_reference`. Status, n and range bit
    /// for bit, the margin as there (bit for bit against `resolve_detailed`).
    /// `ML_LEAN_TRIALS` sets the epoch count (default 200 000).
    #[test]
    fn lean_route_equals_the_reference_near_thresholds() {
        let trials: usize = env_or("ML_LEAN_TRIALS", 200_000);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2027);
        let sets: [&[f64]; 4] = [&L3, &L3C, &L4, &L3[..2]];
        let rs: Vec<MlResolver> = sets
            .iter()
            .map(|l| MlResolver::new(l, 7300.0).unwrap())
            .collect();
        let (mut done, mut fast, mut near_chi2, mut near_chi2_fast) = (0usize, 0, 0, 0);
        let (mut fixed, mut failed, mut in_window) = (0usize, 0, 0);
        while done < trials {
            let which = [0, 0, 0, 1, 2, 3][rng.random_range(0..6)];
            let (l, r) = (sets[which], &rs[which]);
            let d: f64 = match rng.random_range(0..10) {
                0 | 1 => rng.random_range(0.0..30.0),
                2 | 3 => rng.random_range(7200.0..7300.0),
                _ => rng.random_range(0.0..7300.0),
            };
            let rel = [0.01, 0.02, 0.03][rng.random_range(0..3)];
            let s = rel * d + 1.0;
            let Some((b, nt)) = draw(&mut rng, d, s, l) else {
                continue;
            };
            let mut sig: Vec<f64> = match rng.random_range(0..3) {
                0 => l.iter().map(|_| s * rng.random_range(0.5..2.0)).collect(),
                _ => vec![s; l.len()],
            };
            if rng.random_range(0..2) == 0 {
                // Scale the sigmas so that the true vector's χ² is chi2_max·(1 + ε).
                let obs = Observation {
                    residues_m: &b,
                    sigmas_m: Some(&sig),
                    prior: None,
                };
                let (_, chi2_true, _) = r.cost_of(&nt, &obs).unwrap();
                if chi2_true > 0.0 {
                    let eps = 10f64.powf(rng.random_range(-17.0..-2.0))
                        * if rng.random::<bool>() { 1.0 } else { -1.0 };
                    let k = (chi2_true / (r.chi2_max * (1.0 + eps))).sqrt();
                    sig.iter_mut().for_each(|x| *x *= k);
                }
            }
            done += 1;
            let obs = Observation {
                residues_m: &b,
                sigmas_m: Some(&sig),
                prior: None,
            };
            let want = r.resolve_reference(&obs).unwrap();
            let det = r.resolve_detailed(&obs).unwrap();
            let got = r.resolve(&obs).unwrap();
            let took = fast_only(r, &obs).is_some();
            fast += took as usize;
            let near = (want.chi2_best / r.chi2_max - 1.0).abs() < 1e-6;
            near_chi2 += near as usize;
            near_chi2_fast += (near && took) as usize;
            in_window += (want.p_wrong > 0.0) as usize;
            fixed += (got.status == Status::Fixed) as usize;
            failed += (got.status == Status::Failed) as usize;
            let w = &want.resolution;
            let ctx = || format!("L={l:?} D={d} b={b:?} sig={sig:?}\nwant {want:?}\ngot  {got:?}");
            assert_eq!(got.status, w.status, "{}", ctx());
            assert_eq!(got.n(), w.n(), "{}", ctx());
            assert_eq!(got.range_m.to_bits(), w.range_m.to_bits(), "{}", ctx());
            assert!(
                (got.margin - w.margin).abs() <= 1e-9 * w.margin.abs().max(1.0),
                "margin: {}",
                ctx()
            );
            assert_eq!(
                (
                    got.status,
                    got.n(),
                    got.range_m.to_bits(),
                    got.margin.to_bits()
                ),
                (
                    det.resolution.status,
                    det.resolution.n(),
                    det.resolution.range_m.to_bits(),
                    det.resolution.margin.to_bits()
                ),
                "{}",
                ctx()
            );
        }
        println!(
            "{done} epochs: fast path {fast}, χ² within 1e-6 of the quantile {near_chi2} \
             ({near_chi2_fast} on the fast path), a competitor inside the window {in_window}, \
             fixed {fixed}, failed {failed}"
        );
        // The thresholds were exercised, on the fast path too.
        assert!(near_chi2_fast * 50 >= trials, "{near_chi2_fast}");
        assert!(
            fixed * 4 >= trials && failed * 4 >= trials,
            "{fixed} {failed}"
        );
        assert!(in_window * 100 >= trials, "{in_window}");
    }

    /// The anchor's pair is within the G the difference table is built for, for every
    /// x = B_2 − B_1 that residues in [0, L) can give (both orders of L_1, L_2).
    #[test]
    fn anchor_pair_is_within_the_tables_allowance() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let rev = [L3[2], L3[1], L3[0]];
        let sets: [&[f64]; 6] = [&L3, &L3C, &L4, &L3[..2], &rev, &L3[1..]];
        for l in sets {
            let r = MlResolver::new(l, 7300.0).unwrap();
            let t = r.fast.as_ref().unwrap();
            let check = |x: f64| {
                let p = t.anchor_pair(x);
                let v = p[0] as f64 * l[0] - p[1] as f64 * l[1];
                assert!(
                    (v - x).abs() <= t.pair_g,
                    "L={l:?} x={x}: pair {p:?} ({v}) off by {} > G {}",
                    (v - x).abs(),
                    t.pair_g
                );
            };
            for k in 0..=20_000 {
                check(-l[0] + (l[0] + l[1]) * k as f64 / 20_000.0);
            }
            for _ in 0..20_000 {
                let b0: f64 = rng.random_range(0.0..l[0]);
                let b1: f64 = rng.random_range(0.0..l[1]);
                check(b1 - b0);
            }
        }
    }

    #[test]
    fn fast_ln_matches_ln() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        for _ in 0..100_000 {
            let x: f64 = 10f64.powf(rng.random_range(-300.0..300.0));
            let (a, b) = (fast_ln(x), x.ln());
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{x}: {a} vs {b}");
        }
        for x in [1.0, 2.0, std::f64::consts::SQRT_2, 0.5, 1e-310, f64::MAX] {
            assert!(
                (fast_ln(x) - x.ln()).abs() <= 1e-12 * x.ln().abs().max(1.0),
                "{x}"
            );
        }
    }

    #[test]
    fn chi2_quantiles_match_scipy() {
        // scipy.stats.chi2.isf(1e-6, k) and chi2.sf(10, k).
        for (k, q, sf10) in [
            (1, 23.928126976934827, 0.001565402258002549),
            (2, 27.631021115928547, 0.006737946999085468),
            (3, 30.664849706213598, 0.01856613546304325),
            (4, 33.37684158171984, 0.04042768199451279),
            (5, 35.888186879672865, 0.07523524614651217),
        ] {
            assert!((chi2_isf(1e-6, k) - q).abs() < 1e-6 * q, "k={k}");
            assert!((chi2_sf(10.0, k) - sf10).abs() < 1e-12, "k={k}");
        }
    }

    /// The walk finds the global minimum, and the window holds every candidate the
    /// integrity test needs: the decision agrees with a brute force over all integer
    /// vectors, with and without sigmas and prior, at noise from 0.5 % to 4 %.
    #[test]
    fn search_agrees_with_brute_force() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let (mut checked, mut fixed, mut incomplete) = (0, 0, 0);
        for l in [&L3[..], &L3C[..], &L4[..], &L3[..2]] {
            let r = MlResolver::new(l, 7300.0).unwrap();
            for _ in 0..400 {
                let d: f64 = rng.random_range(0.0..7300.0);
                let rel = rng.random_range(0.005..0.04);
                let s = rel * d + 0.5;
                let Some((b, _)) = draw(&mut rng, d, s, l) else {
                    continue;
                };
                let sig = vec![s; l.len()];
                let prior = rng.random::<bool>().then(|| {
                    let ps = [20.0, 100.0, 0.03 * d + 1.0][rng.random_range(0..3)];
                    Prior {
                        range_m: d + ps * gauss(&mut rng),
                        sigma_m: ps,
                    }
                });
                for given in [true, false] {
                    let obs = Observation {
                        residues_m: &b,
                        sigmas_m: given.then_some(&sig[..]),
                        prior,
                    };
                    let got = r.resolve_detailed(&obs).unwrap();
                    let (cb, nb, s_all, chi2) = brute(&r, &obs);
                    checked += 1;
                    assert!(
                        (got.cost_best - cb).abs() <= 1e-9 * cb.abs().max(1.0),
                        "L={l:?} D={d} s={s} given={given}: walk {} {:?} brute {cb} {nb:?}",
                        got.cost_best,
                        got.resolution.n()
                    );
                    // The fit test looks at the best vector only (the same one, asserted below).
                    let _ = chi2;
                    let brute_fix = s_all <= r.s_max && got.fit_ok;
                    let got_fix = got.resolution.status == Status::Fixed;
                    if got_fix {
                        fixed += 1;
                        // Never fixed where the complete candidate set says no.
                        assert!(
                            s_all <= r.s_max * 1.001,
                            "L={l:?} D={d} s={s} given={given}: fixed with S {s_all} (window {})",
                            got.p_wrong
                        );
                        assert_eq!(got.resolution.n(), nb.as_slice());
                    } else if brute_fix && s_all < 0.999 * r.s_max {
                        assert!(!got.complete, "L={l:?} D={d} s={s} given={given}: {got:?}");
                        incomplete += 1;
                    }
                }
            }
        }
        println!(
            "checked {checked}, fixed {fixed}, not fixed for an incomplete search {incomplete}"
        );
        assert!(incomplete * 100 <= checked, "{incomplete} of {checked}");
    }

    /// Noise-free residues: the exact range for every range below D̃, fixed, with 1 m
    /// sigmas given or with the relative model told σ_rel = 0.1 %. (With the default 2 %
    /// the best candidate is still exact, but a 2 % noise level makes the ±(1,1,1)
    /// competitor 697 m away too likely to fix at α = 1e-6 above ≈ 4800 m, and the lcm
    /// alias just past D̃ below ≈ 350 m — see the module docs.)
    #[test]
    fn noise_free_residues_give_the_range_for_every_range_below_the_bound() {
        for l in [&L3[..], &L3C[..], &L4[..], &L3[..2], &L3[1..], &L3C[1..]] {
            let r = MlResolver::new(l, 7300.0).unwrap();
            let tight = r
                .clone()
                .with_relative_sigma(0.001, DEFAULT_MIN_SIGMA_RANGE_M)
                .unwrap();
            let mut d = 0.0;
            while d < 7300.0 {
                let b = resid(d, l);
                let sig = vec![1.0; l.len()];
                let o = |s| Observation {
                    residues_m: &b,
                    sigmas_m: s,
                    prior: None,
                };
                // The lcm of each pair is above D̃ (7314 m, 7316 m; exact c 7310 m).
                for (k, res) in [
                    r.resolve(&o(Some(&sig))).unwrap(),
                    tight.resolve(&o(None)).unwrap(),
                    r.resolve(&o(None)).unwrap(),
                ]
                .into_iter()
                .enumerate()
                {
                    // k = 1 (tight relative) below 50 m: with exact c the lcm alias lies
                    // 9.6 m past D̃, 1.3 σ at σ_rel = 0.1 %: a real competitor (S ≈ 2e-6).
                    if k == 0 || (k == 1 && d >= 50.0) {
                        assert_eq!(res.status, Status::Fixed, "L={l:?} D={d} case {k}: {res:?}");
                    }
                    assert!(
                        (res.range_m - d).abs() < 1e-6,
                        "L={l:?} D={d} case {k}: {res:?}"
                    );
                }
                d += 0.7;
            }
        }
    }

    proptest! {
        #[test]
        fn noise_free_residues_give_the_exact_range(d in 0.0f64..7300.0, exact_c in any::<bool>(), with_f4 in any::<bool>()) {
            let mut l = if exact_c { L3C.to_vec() } else { L3.to_vec() };
            if with_f4 {
                l.push(if exact_c { 799.4465546666667 } else { 800.0 });
            }
            let b = resid(d, &l);
            let r = MlResolver::new(&l, 7300.0).unwrap();
            let tight = r.clone().with_relative_sigma(0.001, DEFAULT_MIN_SIGMA_RANGE_M).unwrap();
            let sig = vec![1.0; l.len()];
            let o = |s| Observation { residues_m: &b, sigmas_m: s, prior: None };
            for (k, res) in [r.resolve(&o(Some(&sig))).unwrap(), tight.resolve(&o(None)).unwrap()].into_iter().enumerate() {
                if k == 0 || d >= 50.0 {
                    prop_assert_eq!(res.status, Status::Fixed);
                }
                prop_assert!((res.range_m - d).abs() < 1e-6, "D={} {:?}", d, res);
            }
            let res = r.resolve(&o(None)).unwrap();
            prop_assert!((res.range_m - d).abs() < 1e-6, "D={} {:?}", d, res);
        }

        /// With small noise ml, crt and seed (k = 4, D_last = truth) give the same integers
        /// (ml with sigmas fixes; without, its best candidate agrees).
        #[test]
        fn ml_agrees_with_crt_and_seed_when_noise_is_small(
            d in 50.0f64..7250.0,
            z in proptest::array::uniform3(-3.0f64..3.0),
        ) {
            let s = 0.002 * d + 1.0;
            let mut b = [0.0; 3];
            for i in 0..3 {
                b[i] = (d + s * z[i]).rem_euclid(L3[i]);
                prop_assume!(b[i] < L3[i]);
            }
            let ml = MlResolver::new(&L3, 7300.0).unwrap();
            let given = ml.resolve(&Observation { residues_m: &b, sigmas_m: Some(&[s; 3]), prior: None }).unwrap();
            let rel = ml.resolve(&Observation { residues_m: &b, sigmas_m: None, prior: None }).unwrap();
            let crt = CrtResolver::new(&L3, 7300.0).unwrap()
                .resolve(&Observation { residues_m: &b, sigmas_m: None, prior: None }).unwrap();
            let seed = SeedResolver::new(L3[0], L3[1], 4, 7300.0, 0.05).unwrap()
                .resolve(&Observation { residues_m: &b[..2], sigmas_m: None, prior: Some(Prior { range_m: d, sigma_m: 0.0 }) }).unwrap();
            prop_assert_eq!(given.status, Status::Fixed);
            prop_assert_eq!(given.n(), crt.n());
            prop_assert_eq!(rel.n(), crt.n());
            prop_assert_eq!(&given.n()[..2], seed.n());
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

    /// A measured D + ε below 0 (absolute noise at a few metres) is outside the SPEC's
    /// n ≥ 0: no candidate fits, and the χ² test refuses to fix the lcm alias near D̃.
    #[test]
    fn negative_measured_range_is_not_fixed() {
        let r = MlResolver::new(&L3, 7300.0).unwrap();
        let b = [L3[0] - 2.0, 4.0, 1.0];
        let det = r
            .resolve_detailed(&Observation {
                residues_m: &b,
                sigmas_m: Some(&[3.0; 3]),
                prior: None,
            })
            .unwrap();
        assert_eq!(det.resolution.status, Status::Failed, "{det:?}");
        assert!(!det.fit_ok);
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
        assert!(r
            .cost_of(
                &[1, 2],
                &Observation {
                    residues_m: &b,
                    sigmas_m: None,
                    prior: None
                }
            )
            .is_err());
    }

    /// One setting of the integrity Monte Carlo: relative noise σ_i = rel·D on every
    /// residue, D uniform on [0, d_hi), the resolver told the sigmas (`given`) or assuming
    /// `assumed` relative noise, an optional prior D + σ_p·z with σ_p = `prior`(D).
    #[derive(Clone, Copy, Debug)]
    struct Setting {
        l: &'static [f64],
        rel: f64,
        prior: Option<fn(f64) -> f64>,
        given: bool,
        assumed: f64,
        d_hi: f64,
    }

    /// (fixed fraction, wrong fixes, E[P_wrong; fixed] per epoch).
    fn integrity_mc(st: Setting, rate: f64, trials: usize, seed: u64) -> (f64, usize, f64) {
        let r = MlResolver::new(st.l, 7300.0)
            .unwrap()
            .with_relative_sigma(st.assumed, DEFAULT_MIN_SIGMA_RANGE_M)
            .unwrap()
            .with_failure_rate(rate)
            .unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let (mut done, mut fixed, mut wrong, mut est) = (0usize, 0usize, 0usize, 0.0);
        while done < trials {
            let d: f64 = rng.random_range(0.0..st.d_hi);
            let s = st.rel * d;
            let Some((b, nt)) = draw(&mut rng, d, s, st.l) else {
                continue;
            };
            done += 1;
            let sig = vec![s.max(1e-3); st.l.len()];
            let prior = st.prior.map(|f| {
                let ps = f(d);
                Prior {
                    range_m: d + ps * gauss(&mut rng),
                    sigma_m: ps,
                }
            });
            let obs = Observation {
                residues_m: &b,
                sigmas_m: st.given.then_some(&sig[..]),
                prior,
            };
            let det = r.resolve_detailed(&obs).unwrap();
            if det.resolution.status == Status::Fixed {
                fixed += 1;
                est += det.p_wrong;
                if det.resolution.n() != nt.as_slice() {
                    wrong += 1;
                    if std::env::var("ML_DEBUG").is_ok() {
                        eprintln!("WRONG {st:?} D={d} b={b:?} nt={nt:?} prior={prior:?} {det:?}");
                    }
                }
            }
        }
        (fixed as f64 / trials as f64, wrong, est / trials as f64)
    }

    const NO_PRIOR: Option<fn(f64) -> f64> = None;

    /// An environment variable's value, or `default` when unset or unparsable (the
    /// trial-count knobs of the Monte Carlo tests).
    fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    }

    /// The issue's settings, ~1e5 epochs each, sigmas given (the honest use of `ml`),
    /// D uniform on [0, 7300) m, default failure rate 1e-6. Zero wrong fixes asserted; the
    /// fix rates asserted are the ones the lattice allows at that integrity (module docs),
    /// a little below the measured figures. A correct implementation fails the zero-wrong
    /// part with probability ≤ Σ trials·E[P_wrong; fixed] ≈ 1e5·(2e-11 + 2e-8 + 1e-8 +
    /// …) < 0.5 % (the estimated rates are printed), and the fix-rate part only if the
    /// binomial fraction falls > 4 standard deviations below the measured rate.
    #[test]
    fn integrity_with_sigmas_at_the_issue_settings() {
        let p50: Option<fn(f64) -> f64> = Some(|_| 50.0);
        for (st, min_fix) in [
            (
                Setting {
                    l: &L3,
                    rel: 0.01,
                    prior: NO_PRIOR,
                    given: true,
                    assumed: 0.02,
                    d_hi: 7300.0,
                },
                0.999,
            ),
            (
                Setting {
                    l: &L3C,
                    rel: 0.01,
                    prior: NO_PRIOR,
                    given: true,
                    assumed: 0.02,
                    d_hi: 7300.0,
                },
                0.999,
            ),
            (
                Setting {
                    l: &L3,
                    rel: 0.02,
                    prior: NO_PRIOR,
                    given: true,
                    assumed: 0.02,
                    d_hi: 7300.0,
                },
                0.76,
            ),
            (
                Setting {
                    l: &L3,
                    rel: 0.03,
                    prior: p50,
                    given: true,
                    assumed: 0.02,
                    d_hi: 7300.0,
                },
                0.975,
            ),
        ] {
            let (f, w, est) = integrity_mc(st, DEFAULT_FAILURE_RATE, 100_000, 7);
            println!("{st:?}: fixed {f:.5}, wrong {w}, E[P_wrong; fixed] {est:.2e}");
            assert_eq!(w, 0, "{st:?}");
            assert!(f >= min_fix, "{st:?}: fixed {f}");
        }
    }

    /// Without sigmas (relative model): zero wrong fixes at 1 % and 2 % with the default
    /// σ_rel = 2 % assumed, and at 3 % with a 50 m prior when the model is told 3 %. (Told
    /// only 2 % at 3 % noise the guarantee does not hold: `integrity_report` measures
    /// 1–2 wrong fixes per 2e5 epochs there.) Fix rates as measured (module docs);
    /// probability of a spurious failure as for the test above (E[P_wrong; fixed] ≈ 1e-7
    /// per epoch → < 3 % over the 3e5 epochs).
    #[test]
    fn integrity_without_sigmas() {
        let p50: Option<fn(f64) -> f64> = Some(|_| 50.0);
        for (st, min_fix) in [
            (
                Setting {
                    l: &L3,
                    rel: 0.01,
                    prior: NO_PRIOR,
                    given: false,
                    assumed: 0.02,
                    d_hi: 7300.0,
                },
                0.80,
            ),
            (
                Setting {
                    l: &L3,
                    rel: 0.02,
                    prior: NO_PRIOR,
                    given: false,
                    assumed: 0.02,
                    d_hi: 7300.0,
                },
                0.70,
            ),
            (
                Setting {
                    l: &L3,
                    rel: 0.03,
                    prior: p50,
                    given: false,
                    assumed: 0.03,
                    d_hi: 7300.0,
                },
                0.88,
            ),
        ] {
            let (f, w, est) = integrity_mc(st, DEFAULT_FAILURE_RATE, 100_000, 8);
            println!("{st:?}: fixed {f:.5}, wrong {w}, E[P_wrong; fixed] {est:.2e}");
            assert_eq!(w, 0, "{st:?}");
            assert!(f >= min_fix, "{st:?}: fixed {f}");
        }
    }

    /// The full figures reported in the docs (slow): run with
    /// `ML_TRIALS=1000000 cargo test --release -p radnav-lander --lib ambiguity::ml::tests::integrity_report -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn integrity_report() {
        let trials: usize = env_or("ML_TRIALS", 1_000_000);
        let rate: f64 = env_or("ML_PF", DEFAULT_FAILURE_RATE);
        let p20: Option<fn(f64) -> f64> = Some(|_| 20.0);
        let p50: Option<fn(f64) -> f64> = Some(|_| 50.0);
        let p100: Option<fn(f64) -> f64> = Some(|_| 100.0);
        let p3: Option<fn(f64) -> f64> = Some(|d| 0.03 * d + 1.0);
        let mut rows = Vec::new();
        for l in [&L3[..], &L3C[..]] {
            for (rel, prior, pname) in [
                (0.01, NO_PRIOR, "none"),
                (0.02, NO_PRIOR, "none"),
                (0.03, p20, "20 m"),
                (0.03, p50, "50 m"),
                (0.03, p100, "100 m"),
                (0.03, p3, "3 %·D"),
            ] {
                for given in [true, false] {
                    for d_hi in [7300.0, 4500.0] {
                        let st = Setting {
                            l: match l.len() {
                                3 if l[0] == L3[0] => &L3,
                                _ => &L3C,
                            },
                            rel,
                            prior,
                            given,
                            assumed: 0.02,
                            d_hi,
                        };
                        let (f, w, est) = integrity_mc(st, rate, trials, 99);
                        let row = format!(
                            "| {} | {:.0} % | {pname} | {} | {d_hi} | {:.3} % | {w} | {est:.1e} |",
                            if l[0] == L3[0] { "printed" } else { "exact c" },
                            rel * 100.0,
                            if given { "given" } else { "relative 2 %" },
                            f * 100.0
                        );
                        println!("{row}");
                        rows.push(row);
                    }
                }
            }
        }
    }

    /// Without sigmas, no prior: fix rate and wrong fixes against the assumed σ_rel
    /// (module docs, "Choosing the assumed σ_rel"). Run:
    /// `cargo test --release -p radnav-lander --lib ambiguity::ml::tests::integrity_vs_assumed_sigma -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn integrity_vs_assumed_sigma() {
        let trials: usize = env_or("ML_TRIALS", 200_000);
        for assumed in [0.01, 0.015, 0.02] {
            for rel in [0.01, 0.02] {
                for d_hi in [7300.0, 4500.0] {
                    let st = Setting {
                        l: &L3,
                        rel,
                        prior: NO_PRIOR,
                        given: false,
                        assumed,
                        d_hi,
                    };
                    let (f, w, est) = integrity_mc(st, DEFAULT_FAILURE_RATE, trials, 99);
                    println!(
                        "| {:.1} % | {:.0} % | {d_hi} | {:.3} % | {w} | {est:.1e} |",
                        assumed * 100.0,
                        rel * 100.0,
                        f * 100.0
                    );
                }
            }
        }
    }
}
