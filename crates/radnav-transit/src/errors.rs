//! Error propagation from timing errors to the track solution (SPEC B.2, B.4, B.8).
//!
//! Two linearisations, both built on the analytic Jacobian J = ∂t/∂θ of the forward model
//! ([`crate::geometry::crossing_jacobian`], θ = (l, m, p, R, t_ca)):
//!
//! - **closed form**: the closed form of SPEC B.2 reads only five combinations c = M·t of
//!   the six times — the three mid-pulse times and the two durations of the pair it uses —
//!   and inverts them exactly, so its sensitivity is ∂θ/∂t = (M·J)⁻¹·M and
//!   Cov(θ) = A·Σ_t·Aᵀ with A = (M·J)⁻¹·M;
//! - **least squares**: Cov(θ) = (JᵀWJ)⁻¹ ([`crate::lsq`]).
//!
//! Either is carried to the derived quantities y = (V_f, μ, R, Y0 or X0, t0) by their
//! analytic Jacobian G = ∂y/∂θ: Cov(y) = G·Cov(θ)·Gᵀ. Tests check G and A against finite
//! differences and Cov(y) against a Monte Carlo of the estimators.
//!
//! SPEC B.4: the straight-line approximation error of a track crossing a beam of full
//! width Q is [`straight_line_error`].

// Index loops read like the matrix algebra they implement.
#![allow(clippy::needless_range_loop)]

use crate::geometry::{
    crossing_jacobian, BeamOffsets, Beams, Channel, CrossingTimes, Track, N_PARAMS,
};
use crate::lsq::LsqSolution;
use crate::solve::{ChannelPair, ClosedForm};
use crate::TransitError;
use radnav_core::linalg::solve_general;

/// Number of derived quantities.
pub const N_DERIVED: usize = 5;
/// Names of the derived quantities y, in order (`cross_m` is Y0 for a reference at a given
/// X0, X0 for a reference at a given Y0).
pub const DERIVED_NAMES: [&str; N_DERIVED] = ["v_f_mps", "mu_rad", "r_m", "cross_m", "t0_s"];

/// Where the reported track point is pinned: at a given X0 (Y0 solved, pair 1–2) or at a
/// given Y0 (X0 solved, pair 2–3) (SPEC B.2).
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Reference {
    /// X0 given, m.
    AtX(f64),
    /// Y0 given, m.
    AtY(f64),
}

impl Reference {
    /// The reference a closed form with `pair` uses for the given X0 and Y0.
    pub fn for_pair(pair: ChannelPair, x0_m: f64, y0_m: f64) -> Self {
        match pair {
            ChannelPair::OneTwo => Reference::AtX(x0_m),
            ChannelPair::TwoThree => Reference::AtY(y0_m),
        }
    }
}

/// y = (V_f, μ, R, cross coordinate, t0) of a track and radius (see [`DERIVED_NAMES`]).
/// Errors when the track is parallel to the reference line (l = 0 with `AtX`, m = 0 with
/// `AtY`).
pub fn derived_values(
    track: &Track,
    r_m: f64,
    reference: Reference,
) -> Result<[f64; N_DERIVED], TransitError> {
    let point = match reference {
        Reference::AtX(x) => track.point_at_x(x),
        Reference::AtY(y) => track.point_at_y(y),
    }
    .ok_or_else(|| {
        TransitError::Inconsistent(format!(
            "the track is parallel to the reference line of {reference:?}"
        ))
    })?;
    let cross = match reference {
        Reference::AtX(_) => point.y,
        Reference::AtY(_) => point.x,
    };
    Ok([
        track.speed_mps(),
        track.heading_rad(),
        r_m,
        cross,
        track.time_at(point),
    ])
}

/// G = ∂y/∂θ, analytic (y as in [`derived_values`], θ = (l, m, p, R, t_ca)).
pub fn derived_jacobian(
    track: &Track,
    reference: Reference,
) -> Result<[[f64; N_PARAMS]; N_DERIVED], TransitError> {
    let v2 = track.velocity_mps();
    let (l, m, p) = (v2.x, v2.y, track.offset_m());
    let s = l * l + m * m;
    let v = s.sqrt();
    let mut g = [[0.0; N_PARAMS]; N_DERIVED];
    g[0] = [l / v, m / v, 0.0, 0.0, 0.0];
    g[1] = [-m / s, l / s, 0.0, 0.0, 0.0];
    g[2] = [0.0, 0.0, 0.0, 1.0, 0.0];
    // Points of the track satisfy X·m − Y·l = p·v.
    let (dcross, dq) = match reference {
        Reference::AtX(x0) => {
            if l == 0.0 {
                return Err(TransitError::Inconsistent(
                    "track parallel to OY with a reference at fixed X0".into(),
                ));
            }
            let num = x0 * m - p * v;
            let y0 = num / l;
            let dnum = [-p * l / v, x0 - p * m / v, -v];
            let dy = [
                (dnum[0] * l - num) / (l * l),
                dnum[1] / l,
                dnum[2] / l,
                0.0,
                0.0,
            ];
            // q = P·u = X0·l + Y0·m
            let dq: [f64; N_PARAMS] =
                core::array::from_fn(|i| m * dy[i] + [x0, y0, 0.0, 0.0, 0.0][i]);
            (dy, (dq, x0 * l + y0 * m))
        }
        Reference::AtY(y0) => {
            if m == 0.0 {
                return Err(TransitError::Inconsistent(
                    "track parallel to OX with a reference at fixed Y0".into(),
                ));
            }
            let num = y0 * l + p * v;
            let x0 = num / m;
            let dnum = [y0 + p * l / v, p * m / v, v];
            let dx = [
                dnum[0] / m,
                (dnum[1] * m - num) / (m * m),
                dnum[2] / m,
                0.0,
                0.0,
            ];
            let dq: [f64; N_PARAMS] =
                core::array::from_fn(|i| l * dx[i] + [x0, y0, 0.0, 0.0, 0.0][i]);
            (dx, (dq, x0 * l + y0 * m))
        }
    };
    g[3] = dcross;
    // t0 = t_ca + q/s
    let (dq, q) = dq;
    let ds = [2.0 * l, 2.0 * m, 0.0, 0.0, 0.0];
    for i in 0..N_PARAMS {
        g[4][i] = dq[i] / s - q * ds[i] / (s * s);
    }
    g[4][4] += 1.0;
    Ok(g)
}

/// The 5×6 matrix M of the combinations the closed form reads: mid-pulse times of
/// channels 1–3, then the durations of the pair's two channels.
fn combination_matrix(pair: ChannelPair) -> [[f64; 6]; 5] {
    let mut mm = [[0.0; 6]; 5];
    for ch in Channel::ALL {
        let i = ch.index();
        mm[i][2 * i] = 0.5;
        mm[i][2 * i + 1] = 0.5;
    }
    let durs = match pair {
        ChannelPair::OneTwo => [Channel::One, Channel::Two],
        ChannelPair::TwoThree => [Channel::Two, Channel::Three],
    };
    for (r, ch) in durs.iter().enumerate() {
        mm[3 + r][2 * ch.index()] = -1.0;
        mm[3 + r][2 * ch.index() + 1] = 1.0;
    }
    mm
}

/// A = ∂θ/∂t of the closed form with `pair` at the solution (`track`, `r_m`):
/// (M·J)⁻¹·M, 5×6.
pub fn closed_form_sensitivity(
    offsets: BeamOffsets,
    track: &Track,
    r_m: f64,
    pair: ChannelPair,
) -> Result<[[f64; 6]; N_PARAMS], TransitError> {
    let beams = Beams::new(offsets, r_m)?;
    let j = crossing_jacobian(&beams, track)?;
    let mm = combination_matrix(pair);
    let mut mj = [[0.0; N_PARAMS]; 5];
    for a in 0..5 {
        for b in 0..N_PARAMS {
            mj[a][b] = (0..6).map(|k| mm[a][k] * j[k][b]).sum();
        }
    }
    let mut out = [[0.0; 6]; N_PARAMS];
    for k in 0..6 {
        let col: [f64; 5] = core::array::from_fn(|a| mm[a][k]);
        let x = solve_general(&mj, &col).ok_or_else(|| {
            TransitError::Inconsistent("the closed form's combinations are singular here".into())
        })?;
        for a in 0..N_PARAMS {
            out[a][k] = x[a];
        }
    }
    Ok(out)
}

/// G·C·Gᵀ for a k×n G and an n×n C.
pub fn sandwich<const K: usize, const N: usize>(
    g: &[[f64; N]; K],
    c: &[[f64; N]; N],
) -> [[f64; K]; K] {
    let mut gc = [[0.0; N]; K];
    for i in 0..K {
        for j in 0..N {
            gc[i][j] = (0..N).map(|k| g[i][k] * c[k][j]).sum();
        }
    }
    let mut out = [[0.0; K]; K];
    for i in 0..K {
        for j in 0..K {
            out[i][j] = (0..N).map(|k| gc[i][k] * g[j][k]).sum();
        }
    }
    out
}

/// Covariance of θ = (l, m, p, R, t_ca) of the closed form from independent timing errors
/// with standard deviations `sigma_t_s` (s).
pub fn closed_form_param_covariance(
    offsets: BeamOffsets,
    sol: &ClosedForm,
    sigma_t_s: [f64; 6],
) -> Result<[[f64; N_PARAMS]; N_PARAMS], TransitError> {
    for &s in &sigma_t_s {
        crate::error::positive(crate::Param::TimingSigma, s)?;
    }
    let a = closed_form_sensitivity(offsets, &sol.track, sol.r_m, sol.pair)?;
    let mut st = [[0.0; 6]; 6];
    for k in 0..6 {
        st[k][k] = sigma_t_s[k] * sigma_t_s[k];
    }
    Ok(sandwich(&a, &st))
}

/// Covariance of y = (V_f, μ, R, cross, t0) of the closed form (reference as the closed
/// form reported it).
pub fn closed_form_derived_covariance(
    offsets: BeamOffsets,
    sol: &ClosedForm,
    sigma_t_s: [f64; 6],
) -> Result<[[f64; N_DERIVED]; N_DERIVED], TransitError> {
    let c = closed_form_param_covariance(offsets, sol, sigma_t_s)?;
    let reference = Reference::for_pair(sol.pair, sol.point_m.x, sol.point_m.y);
    Ok(sandwich(&derived_jacobian(&sol.track, reference)?, &c))
}

/// Covariance of y = (V_f, μ, R, cross, t0) of a least-squares solution.
pub fn lsq_derived_covariance(
    sol: &LsqSolution,
    reference: Reference,
) -> Result<[[f64; N_DERIVED]; N_DERIVED], TransitError> {
    Ok(sandwich(
        &derived_jacobian(&sol.track, reference)?,
        &sol.covariance,
    ))
}

/// Standard deviations (square roots of the diagonal).
pub fn sigmas<const K: usize>(c: &[[f64; K]; K]) -> [f64; K] {
    core::array::from_fn(|i| c[i][i].max(0.0).sqrt())
}

/// SPEC B.4: the relative error of treating a track across a beam of full angular width
/// `q_rad` as straight, E_t = (Q/2 − tan(Q/2))/tan(Q/2) (negative; |E_t| ≈ Q²/12).
pub fn straight_line_error(q_rad: f64) -> Result<f64, TransitError> {
    if !(q_rad > 0.0 && q_rad < core::f64::consts::PI) {
        return Err(TransitError::Invalid {
            param: crate::Param::StraightWidth,
            reason: format!("must lie in (0, π) rad, got {q_rad}"),
        });
    }
    let t = (0.5 * q_rad).tan();
    Ok((0.5 * q_rad - t) / t)
}

/// The closed form's pair and derived quantities y = (V_f, μ, R, cross, t0) straight from
/// six times (reference as [`Reference::for_pair`]).
pub fn closed_form_derived(
    offsets: BeamOffsets,
    times: CrossingTimes,
    x0_m: f64,
    y0_m: f64,
) -> Result<(ChannelPair, [f64; N_DERIVED]), TransitError> {
    let sol = crate::solve::closed_form(offsets, times, x0_m, y0_m)?;
    let reference = Reference::for_pair(sol.pair, x0_m, y0_m);
    Ok((sol.pair, derived_values(&sol.track, sol.r_m, reference)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{crossing_times, PlaneVector};
    use crate::lsq::{solve_lsq, track_from_params, LsqOptions};
    use crate::solve::closed_form;
    use approx::assert_relative_eq;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn offsets() -> BeamOffsets {
        BeamOffsets::new(300.0, 400.0).unwrap()
    }

    #[test]
    fn straight_line_error_values() {
        let q = 2f64.to_radians();
        let e = straight_line_error(q).unwrap();
        assert!(e < 0.0);
        assert_relative_eq!(e, -q * q / 12.0, max_relative = 1e-3);
        assert!((e.abs() - 1.0e-4).abs() < 0.02e-4, "{e}");
        assert!(straight_line_error(0.0).is_err());
        assert!(straight_line_error(f64::NAN).is_err());
    }

    #[test]
    fn derived_jacobian_matches_finite_differences() {
        let th = [640.0, -410.0, 37.0, 800.0, 2.5];
        for reference in [Reference::AtX(-120.0), Reference::AtY(55.0)] {
            let f = |t: [f64; 5]| {
                let (_, tr) = track_from_params(offsets(), &t).unwrap();
                derived_values(&tr, t[3], reference).unwrap()
            };
            let (_, tr) = track_from_params(offsets(), &th).unwrap();
            let g = derived_jacobian(&tr, reference).unwrap();
            for p in 0..N_PARAMS {
                let h = 1e-6 * th[p].abs().max(1.0);
                let mut hi = th;
                hi[p] += h;
                let mut lo = th;
                lo[p] -= h;
                let (a, b) = (f(hi), f(lo));
                for i in 0..N_DERIVED {
                    let fd = (a[i] - b[i]) / (2.0 * h);
                    assert_relative_eq!(g[i][p], fd, epsilon = 1e-8, max_relative = 1e-5);
                }
            }
        }
    }

    #[test]
    fn closed_form_sensitivity_matches_finite_differences() {
        let beams = Beams::new(offsets(), 800.0).unwrap();
        for v in [
            PlaneVector::new(900.0, -300.0),
            PlaneVector::new(200.0, 950.0),
        ] {
            let tr = Track::from_offset(40.0, 3.0, v).unwrap();
            let t0 = crossing_times(&beams, &tr).unwrap().to_array();
            let sol = closed_form(offsets(), CrossingTimes::new(t0).unwrap(), 0.0, 0.0).unwrap();
            let a = closed_form_sensitivity(offsets(), &sol.track, sol.r_m, sol.pair).unwrap();
            let theta = |t: [f64; 6]| {
                let s = closed_form(offsets(), CrossingTimes::new(t).unwrap(), 0.0, 0.0).unwrap();
                let v = s.track.velocity_mps();
                [v.x, v.y, s.track.offset_m(), s.r_m, s.track.t_ca_s()]
            };
            for k in 0..6 {
                let h = 1e-7;
                let mut hi = t0;
                hi[k] += h;
                let mut lo = t0;
                lo[k] -= h;
                let (p, q) = (theta(hi), theta(lo));
                for i in 0..N_PARAMS {
                    let fd = (p[i] - q[i]) / (2.0 * h);
                    let scale = a[i].iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    assert!(
                        (a[i][k] - fd).abs() <= 1e-5 * scale,
                        "θ{i} t{k}: {} vs {fd}",
                        a[i][k]
                    );
                }
            }
        }
    }

    /// Monte Carlo of the closed form and of least squares against the linearised
    /// covariances: standard deviations within 10 % (4000 draws: sampling error ≈ 1 %).
    #[test]
    fn monte_carlo_matches_jacobian_propagation() {
        let off = offsets();
        let beams = Beams::new(off, 800.0).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x7a5e_0006);
        for v in [
            PlaneVector::new(900.0, -300.0),
            PlaneVector::new(-250.0, 1000.0),
        ] {
            let tr = Track::from_offset(40.0, 3.0, v).unwrap();
            let exact = crossing_times(&beams, &tr).unwrap();
            let te = exact.to_array();
            // 1e-5 relative timing error on the mean duration: "small errors".
            let dur = Channel::ALL
                .iter()
                .map(|&c| exact.duration_s(c))
                .sum::<f64>()
                / 3.0;
            let sigma = [1e-5 * dur; 6];
            let sol = closed_form(off, exact, 0.0, 0.0).unwrap();
            let reference = Reference::for_pair(sol.pair, 0.0, 0.0);
            let cov_cf = closed_form_derived_covariance(off, &sol, sigma).unwrap();
            let lsq0 = solve_lsq(off, exact, sigma, LsqOptions::default()).unwrap();
            let cov_ls = lsq_derived_covariance(&lsq0, reference).unwrap();
            let n = Normal::new(0.0, sigma[0]).unwrap();
            let draws = 4000;
            let mut cf = vec![[0.0; N_DERIVED]; draws];
            let mut ls = vec![[0.0; N_DERIVED]; draws];
            let (mut chi2_sum, mut below_5pc) = (0.0, 0usize);
            for d in 0..draws {
                let t: [f64; 6] = core::array::from_fn(|k| te[k] + n.sample(&mut rng));
                let times = CrossingTimes::new(t).unwrap();
                let s = closed_form(off, times, 0.0, 0.0).unwrap();
                cf[d] = derived_values(&s.track, s.r_m, reference).unwrap();
                let l = solve_lsq(off, times, sigma, LsqOptions::default()).unwrap();
                ls[d] = derived_values(&l.track, l.r_m, reference).unwrap();
                chi2_sum += l.chi2;
                below_5pc += usize::from(l.p_value < 0.05);
            }
            // χ² of consistent times follows χ²₁: mean 1 (s.e. √2/√4000 ≈ 0.022), and
            // p < 0.05 in 5 % of draws (s.e. ≈ 0.35 %).
            let mean_chi2 = chi2_sum / draws as f64;
            assert!((mean_chi2 - 1.0).abs() < 0.1, "mean χ² {mean_chi2}");
            let frac = below_5pc as f64 / draws as f64;
            assert!((frac - 0.05).abs() < 0.015, "P(p < 0.05) = {frac}");
            for (samples, cov, what) in [(&cf, &cov_cf, "closed form"), (&ls, &cov_ls, "lsq")] {
                let sd = sigmas(cov);
                for i in 0..N_DERIVED {
                    let mean = samples.iter().map(|s| s[i]).sum::<f64>() / draws as f64;
                    let var = samples.iter().map(|s| (s[i] - mean).powi(2)).sum::<f64>()
                        / (draws - 1) as f64;
                    let ratio = var.sqrt() / sd[i];
                    assert!(
                        (ratio - 1.0).abs() < 0.1,
                        "{what} {}: MC σ {} vs Jacobian σ {} (ratio {ratio})",
                        DERIVED_NAMES[i],
                        var.sqrt(),
                        sd[i]
                    );
                }
            }
            // Least squares uses the redundant duration too: never worse than the closed form.
            let (a, b) = (sigmas(&cov_ls), sigmas(&cov_cf));
            for i in 0..N_DERIVED {
                assert!(
                    a[i] <= b[i] * (1.0 + 1e-9),
                    "{}: {} > {}",
                    DERIVED_NAMES[i],
                    a[i],
                    b[i]
                );
            }
        }
    }
}
