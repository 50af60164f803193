//! Weighted least squares on all six crossing times (SPEC B.2, last paragraph).
//!
//! The parameters are θ = (l, m, p, R, t_ca): picture-plane velocity, the track's signed
//! offset from the origin, the beam radius and the time of closest approach to the origin
//! (the clock origin of the measured times is the fifth unknown). Six times and five
//! unknowns leave one degree of freedom. Gauss–Newton from the closed form minimises
//!
//! ```text
//! χ²(θ) = Σ_k (t_k − t_k(θ))² / σ_k²
//! ```
//!
//! with t_k(θ) the forward model of [`crate::geometry`] and its analytic Jacobian J; each
//! step solves the normal equations (JᵀWJ) δ = JᵀW r (W = diag(1/σ_k²)) by a scaled
//! Cholesky factor, halving the step while χ² would grow. [`solve_gls`] is the generalised
//! form for correlated times: with their full 6×6 covariance C, W = C⁻¹ and
//! χ²(θ) = rᵀ C⁻¹ r (a common error of all six times, such as that of a threshold set
//! from an estimated peak, is then weighted as what it is instead of as six independent
//! ones). At the minimum the covariance
//! of θ is (JᵀWJ)⁻¹ and χ² follows a χ² law with one degree of freedom when the times are
//! unbiased with the stated covariance: its upper-tail probability
//! `p = P(χ²₁ ≥ χ²) = erfc(√(χ²/2))` is the consistency figure (a small p flags times
//! that do not fit one straight track through three equal circles).

// Index loops read like the matrix algebra they implement.
#![allow(clippy::needless_range_loop)]

use crate::geometry::{
    crossing_jacobian, crossing_times, BeamOffsets, Beams, CrossingTimes, PlaneVector, Track,
    N_PARAMS,
};
use crate::solve::closed_form;
use crate::TransitError;
use radnav_core::linalg::ScaledCholesky;

/// Names of the least-squares parameters, in order.
pub const PARAM_NAMES: [&str; N_PARAMS] = ["l_mps", "m_mps", "offset_m", "r_m", "t_ca_s"];

/// The least-squares track solution.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LsqSolution {
    /// The fitted track.
    pub track: Track,
    /// Fitted beam radius R, m.
    pub r_m: f64,
    /// Covariance of θ = (l, m, p, R, t_ca) (units m/s, m/s, m, m, s).
    pub covariance: [[f64; N_PARAMS]; N_PARAMS],
    /// Residuals measured − fitted, s, t_A … t_F.
    pub residuals_s: [f64; 6],
    /// χ² = Σ (residual/σ)².
    pub chi2: f64,
    /// Degrees of freedom (6 − 5 = 1).
    pub dof: usize,
    /// P(χ²₁ ≥ χ²): the probability of a χ² this large from consistent times.
    pub p_value: f64,
    /// Gauss–Newton iterations taken.
    pub iterations: usize,
}

impl LsqSolution {
    /// θ = (l, m, p, R, t_ca).
    pub fn params(&self) -> [f64; N_PARAMS] {
        let v = self.track.velocity_mps();
        [
            v.x,
            v.y,
            self.track.offset_m(),
            self.r_m,
            self.track.t_ca_s(),
        ]
    }
    /// Standard deviations of θ.
    pub fn sigmas(&self) -> [f64; N_PARAMS] {
        core::array::from_fn(|i| self.covariance[i][i].max(0.0).sqrt())
    }
}

/// Options of the Gauss–Newton iteration.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LsqOptions {
    /// Largest number of iterations.
    pub max_iterations: usize,
    /// Stop when every step component is below this fraction of its standard deviation.
    pub step_tolerance: f64,
}

impl Default for LsqOptions {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            step_tolerance: 1e-6,
        }
    }
}

/// Track from parameters θ; errors on an unusable θ.
pub fn track_from_params(
    offsets: BeamOffsets,
    th: &[f64; N_PARAMS],
) -> Result<(Beams, Track), TransitError> {
    let beams = Beams::new(offsets, th[3])?;
    let track = Track::from_offset(th[2], th[4], PlaneVector::new(th[0], th[1]))?;
    Ok((beams, track))
}

/// The weight matrix W = C⁻¹ of the six times.
type Weights = [[f64; 6]; 6];

fn chi2_of(
    offsets: BeamOffsets,
    th: &[f64; N_PARAMS],
    t: &[f64; 6],
    w: &Weights,
) -> Option<(f64, [f64; 6])> {
    let (beams, track) = track_from_params(offsets, th).ok()?;
    let pred = crossing_times(&beams, &track).ok()?.to_array();
    let r: [f64; 6] = core::array::from_fn(|k| t[k] - pred[k]);
    let mut c = 0.0;
    for i in 0..6 {
        for j in 0..6 {
            c += r[i] * w[i][j] * r[j];
        }
    }
    c.is_finite().then_some((c, r))
}

/// JᵀWJ and J.
type Information = ([[f64; N_PARAMS]; N_PARAMS], [[f64; N_PARAMS]; 6]);

/// The information matrix JᵀWJ at θ (errors when a beam is missed or touched).
fn information(
    offsets: BeamOffsets,
    th: &[f64; N_PARAMS],
    w: &Weights,
) -> Result<Information, TransitError> {
    let (beams, track) = track_from_params(offsets, th)?;
    let j = crossing_jacobian(&beams, &track)?;
    let mut n = [[0.0; N_PARAMS]; N_PARAMS];
    for k in 0..6 {
        for q in 0..6 {
            if w[k][q] == 0.0 {
                continue;
            }
            for a in 0..N_PARAMS {
                for b in 0..N_PARAMS {
                    n[a][b] += j[k][a] * w[k][q] * j[q][b];
                }
            }
        }
    }
    Ok((n, j))
}

/// Weighted least-squares track from six times with standard deviations `sigma_t_s`
/// (s, each > 0), started from the closed form of [`crate::solve`].
///
/// Errors: a σ not positive; closed-form errors; a singular information matrix (a track
/// tangent to a beam); no convergence.
pub fn solve_lsq(
    offsets: BeamOffsets,
    times: CrossingTimes,
    sigma_t_s: [f64; 6],
    opts: LsqOptions,
) -> Result<LsqSolution, TransitError> {
    for &s in &sigma_t_s {
        crate::error::positive(crate::Param::TimingSigma, s)?;
    }
    let mut w = [[0.0; 6]; 6];
    for k in 0..6 {
        w[k][k] = 1.0 / (sigma_t_s[k] * sigma_t_s[k]);
    }
    fit(offsets, times, &w, opts)
}

/// Generalised least-squares track from six times with the full covariance
/// `covariance_s2` (s², symmetric positive definite), started from the closed form.
///
/// Errors: a covariance that is not symmetric positive definite (named as such); else as
/// [`solve_lsq`].
pub fn solve_gls(
    offsets: BeamOffsets,
    times: CrossingTimes,
    covariance_s2: [[f64; 6]; 6],
    opts: LsqOptions,
) -> Result<LsqSolution, TransitError> {
    for i in 0..6 {
        for j in 0..6 {
            let (a, b) = (covariance_s2[i][j], covariance_s2[j][i]);
            if !a.is_finite() || (a - b).abs() > 1e-9 * (a.abs() + b.abs()) {
                return Err(TransitError::Invalid {
                    param: crate::Param::TimingCovariance,
                    reason: format!("not a finite symmetric matrix at ({i}, {j}): {a} vs {b}"),
                });
            }
        }
    }
    let ch = ScaledCholesky::new(&covariance_s2, 1e-12).ok_or_else(|| TransitError::Invalid {
        param: crate::Param::TimingCovariance,
        reason: "not positive definite".into(),
    })?;
    fit(offsets, times, &ch.inverse(), opts)
}

fn fit(
    offsets: BeamOffsets,
    times: CrossingTimes,
    w: &Weights,
    opts: LsqOptions,
) -> Result<LsqSolution, TransitError> {
    let t = times.to_array();
    let cf = closed_form(offsets, times, 0.0, 0.0)?;
    let v = cf.track.velocity_mps();
    let mut th = [v.x, v.y, cf.track.offset_m(), cf.r_m, cf.track.t_ca_s()];
    let (mut chi2, _) = chi2_of(offsets, &th, &t, w)
        .ok_or_else(|| TransitError::LeastSquares("the closed-form start misses a beam".into()))?;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < opts.max_iterations {
        iterations += 1;
        let (n, j) = information(offsets, &th, w)?;
        let (_, r) = chi2_of(offsets, &th, &t, w)
            .ok_or_else(|| TransitError::LeastSquares("lost the track".into()))?;
        let mut g = [0.0; N_PARAMS];
        for k in 0..6 {
            let wr: f64 = (0..6).map(|q| w[k][q] * r[q]).sum();
            for a in 0..N_PARAMS {
                g[a] += j[k][a] * wr;
            }
        }
        let ch = ScaledCholesky::new(&n, 1e-15).ok_or_else(|| {
            TransitError::LeastSquares(
                "singular information matrix (is the track tangent to a beam?)".into(),
            )
        })?;
        let delta = ch.solve(&g);
        let cov = ch.inverse();
        // Converged when the step is tiny against the parameters' own σ, or when the
        // χ² decrease it predicts (δᵀJᵀWr) is below rounding.
        let predicted: f64 = (0..N_PARAMS).map(|a| delta[a] * g[a]).sum();
        let small = predicted <= 1e-10 * (1.0 + chi2)
            || (0..N_PARAMS)
                .all(|a| delta[a].abs() <= opts.step_tolerance * cov[a][a].max(0.0).sqrt());
        // Halve the step while χ² grows (or the trial track misses a beam).
        let mut step = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let trial: [f64; N_PARAMS] = core::array::from_fn(|a| th[a] + step * delta[a]);
            if let Some((c, _)) = chi2_of(offsets, &trial, &t, w) {
                if c <= chi2 * (1.0 + 1e-12) + 1e-300 {
                    th = trial;
                    chi2 = c;
                    accepted = true;
                    break;
                }
            }
            step *= 0.5;
        }
        if small || !accepted {
            converged = small || chi2 <= f64::EPSILON;
            if !accepted && !converged {
                // No descent from here: a minimum to working precision.
                converged = true;
            }
            break;
        }
    }
    if !converged {
        return Err(TransitError::LeastSquares(format!(
            "no convergence in {} Gauss–Newton iterations (χ² = {chi2:.3e})",
            opts.max_iterations
        )));
    }
    let (n, _) = information(offsets, &th, w)?;
    let ch = ScaledCholesky::new(&n, 1e-15).ok_or_else(|| {
        TransitError::LeastSquares("singular information matrix at the solution".into())
    })?;
    let (chi2, residuals_s) = chi2_of(offsets, &th, &t, w)
        .ok_or_else(|| TransitError::LeastSquares("solution misses a beam".into()))?;
    let (_, track) = track_from_params(offsets, &th)?;
    Ok(LsqSolution {
        track,
        r_m: th[3],
        covariance: ch.inverse(),
        residuals_s,
        chi2,
        dof: 1,
        p_value: erfc((0.5 * chi2).sqrt()).clamp(0.0, 1.0),
        iterations,
    })
}

/// Complementary error function, |relative error| < 1.2e-7 everywhere (Chebyshev fit,
/// Numerical Recipes `erfcc`); enough for a p-value.
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn setup() -> (BeamOffsets, Beams, Track) {
        let off = BeamOffsets::new(300.0, 400.0).unwrap();
        let beams = Beams::new(off, 800.0).unwrap();
        let tr = Track::from_offset(60.0, 1.0, PlaneVector::new(900.0, -450.0)).unwrap();
        (off, beams, tr)
    }

    #[test]
    fn erfc_values() {
        assert_relative_eq!(erfc(0.0), 1.0, max_relative = 2e-7);
        assert_relative_eq!(erfc(1.0), 0.157_299_207_050_285_1, max_relative = 2e-7);
        assert_relative_eq!(erfc(2.0), 0.004_677_734_981_047_266, max_relative = 2e-7);
        assert_relative_eq!(erfc(-1.0), 1.842_700_792_949_715, max_relative = 2e-7);
    }

    #[test]
    fn exact_times_fit_with_zero_chi2() {
        let (off, beams, tr) = setup();
        let t = crossing_times(&beams, &tr).unwrap();
        let sol = solve_lsq(off, t, [1e-6; 6], LsqOptions::default()).unwrap();
        assert!(sol.chi2 < 1e-12, "{}", sol.chi2);
        assert!(sol.p_value > 0.999);
        assert_relative_eq!(sol.r_m, 800.0, max_relative = 1e-10);
        assert_relative_eq!(sol.track.offset_m(), 60.0, max_relative = 1e-9);
    }

    #[test]
    fn a_stretched_channel_is_flagged_by_chi2() {
        let (off, beams, tr) = setup();
        let mut t = crossing_times(&beams, &tr).unwrap().to_array();
        t[5] += 1e-4; // channel 3 exit late by 100 σ
        let t = CrossingTimes::new(t).unwrap();
        let sol = solve_lsq(off, t, [1e-6; 6], LsqOptions::default()).unwrap();
        assert!(sol.chi2 > 100.0, "{}", sol.chi2);
        assert!(sol.p_value < 1e-6);
    }

    #[test]
    fn chi2_of_one_perturbed_time_matches_the_redundancy() {
        // With one degree of freedom, χ² is the squared projection of the (whitened)
        // perturbation on the left null vector of J: perturbing t_k by δ gives
        // χ² = (δ/σ)² · ŵ_k², with ŵ the unit left null vector. Check against a null
        // vector computed here by Gram–Schmidt, independent of the fit.
        let (off, beams, tr) = setup();
        let j = crossing_jacobian(&beams, &tr).unwrap();
        // Orthonormal basis of the column space, then the residual of e_k.
        let mut q: Vec<[f64; 6]> = Vec::new();
        for c in 0..N_PARAMS {
            let mut v: [f64; 6] = core::array::from_fn(|k| j[k][c]);
            for b in &q {
                let d: f64 = (0..6).map(|k| v[k] * b[k]).sum();
                for k in 0..6 {
                    v[k] -= d * b[k];
                }
            }
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            q.push(core::array::from_fn(|k| v[k] / n));
        }
        let t0 = crossing_times(&beams, &tr).unwrap().to_array();
        for k in [0usize, 3, 5] {
            let mut e = [0.0; 6];
            e[k] = 1.0;
            let mut res = e;
            for b in &q {
                let d: f64 = (0..6).map(|i| e[i] * b[i]).sum();
                for i in 0..6 {
                    res[i] -= d * b[i];
                }
            }
            let wk2: f64 = res.iter().map(|x| x * x).sum();
            let mut t = t0;
            t[k] += 3e-6;
            let sol = solve_lsq(
                off,
                CrossingTimes::new(t).unwrap(),
                [1e-6; 6],
                LsqOptions::default(),
            )
            .unwrap();
            assert_relative_eq!(sol.chi2, 9.0 * wk2, max_relative = 1e-3);
        }
    }

    #[test]
    fn bad_sigma_is_an_error() {
        let (off, beams, tr) = setup();
        let t = crossing_times(&beams, &tr).unwrap();
        let mut s = [1e-6; 6];
        s[2] = 0.0;
        assert!(solve_lsq(off, t, s, LsqOptions::default()).is_err());
    }

    #[test]
    fn gls_with_a_diagonal_covariance_is_the_weighted_fit() {
        let (off, beams, tr) = setup();
        let mut t = crossing_times(&beams, &tr).unwrap().to_array();
        t[1] += 2e-6;
        t[4] -= 1e-6;
        let t = CrossingTimes::new(t).unwrap();
        let s = [1e-6, 2e-6, 1.5e-6, 1e-6, 3e-6, 1e-6];
        let mut c = [[0.0; 6]; 6];
        for k in 0..6 {
            c[k][k] = s[k] * s[k];
        }
        let a = solve_lsq(off, t, s, LsqOptions::default()).unwrap();
        let b = solve_gls(off, t, c, LsqOptions::default()).unwrap();
        assert_relative_eq!(a.chi2, b.chi2, max_relative = 1e-9);
        assert_relative_eq!(a.r_m, b.r_m, max_relative = 1e-12);
        for i in 0..N_PARAMS {
            assert_relative_eq!(a.covariance[i][i], b.covariance[i][i], max_relative = 1e-9);
        }
    }

    #[test]
    fn gls_removes_a_known_common_error() {
        // C = σ²I + κ²ggᵀ with g an inward shift of every crossing (entries late, exits
        // early): as κ grows the fit must allow for that common error, and R (which an
        // inward shift changes) loses precision; at κ = 0 it is the diagonal fit.
        let (off, beams, tr) = setup();
        let t0 = crossing_times(&beams, &tr).unwrap().to_array();
        let g = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0];
        let sigma = 1e-6;
        let mut t = t0;
        t[2] += 2e-6;
        let t = CrossingTimes::new(t).unwrap();
        let diag = solve_lsq(off, t, [sigma; 6], LsqOptions::default()).unwrap();
        let mk = |kappa: f64| {
            let mut c = [[0.0; 6]; 6];
            for i in 0..6 {
                for j in 0..6 {
                    c[i][j] =
                        kappa * kappa * g[i] * g[j] + if i == j { sigma * sigma } else { 0.0 };
                }
            }
            solve_gls(off, t, c, LsqOptions::default()).unwrap()
        };
        let zero = mk(0.0);
        assert_relative_eq!(zero.chi2, diag.chi2, max_relative = 1e-9);
        assert_relative_eq!(zero.r_m, diag.r_m, max_relative = 1e-12);
        let big = mk(100.0 * sigma);
        assert!(
            big.sigmas()[3] > 5.0 * diag.sigmas()[3],
            "{} {}",
            big.sigmas()[3],
            diag.sigmas()[3]
        );
        // Not positive definite: refused.
        let mut bad = [[0.0; 6]; 6];
        bad[0][0] = 1.0;
        assert!(solve_gls(off, t, bad, LsqOptions::default()).is_err());
    }

    proptest::proptest! {
        /// Exact times of random tracks (every direction, offsets that hit all three
        /// beams, several spacings): least squares returns the truth with χ² ≈ 0.
        #[test]
        fn lsq_round_trip((a, b, r, tr, _x0, _y0) in crate::solve::tests::arb_case()) {
            let off = BeamOffsets::new(a, b).unwrap();
            let beams = Beams::new(off, r).unwrap();
            let t = crossing_times(&beams, &tr).unwrap();
            let dur = t.duration_s(crate::geometry::Channel::Two);
            let sol = solve_lsq(off, t, [1e-3 * dur; 6], LsqOptions::default()).unwrap();
            let v = tr.speed_mps();
            let len = a.max(b).max(r);
            proptest::prop_assert!((sol.track.velocity_mps() - tr.velocity_mps()).norm() <= 1e-8 * v);
            proptest::prop_assert!((sol.r_m - r).abs() <= 1e-8 * r);
            proptest::prop_assert!((sol.track.offset_m() - tr.offset_m()).abs() <= 1e-8 * len);
            proptest::prop_assert!((sol.track.t_ca_s() - tr.t_ca_s()).abs() <= 1e-8 * len / v);
            proptest::prop_assert!(sol.chi2 < 1e-6, "chi2 {}", sol.chi2);
        }
    }
}
