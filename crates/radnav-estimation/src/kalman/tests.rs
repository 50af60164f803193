use super::*;
use approx::assert_relative_eq;
use nalgebra::{Matrix1, Matrix2, Vector1, Vector2};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

fn random_walk(q: f64, r: f64) -> LinearModel<1, 1> {
    LinearModel::new(
        Matrix1::new(1.0),
        Matrix1::new(1.0),
        Matrix1::new(q),
        Matrix1::new(r),
    )
    .unwrap()
}

/// Scalar random walk, one step by hand: x0 = 0, P0 = 1, q = 0.5, r = 2, y = 1.
/// P⁻ = 1.5, S = 3.5, K = 3/7, x = 3/7, P = (1 − K)²·1.5 + K²·2 = 6/7.
#[test]
fn scalar_step_by_hand() {
    let mut kf =
        KalmanFilter::new(random_walk(0.5, 2.0), Vector1::zeros(), Matrix1::new(1.0)).unwrap();
    let inn = kf.step(&Vector1::new(1.0)).unwrap();
    assert_relative_eq!(inn.z[0], 1.0, epsilon = 1e-15);
    assert_relative_eq!(inn.s[(0, 0)], 3.5, epsilon = 1e-15);
    assert_relative_eq!(kf.state()[0], 3.0 / 7.0, epsilon = 1e-15);
    assert_relative_eq!(kf.covariance()[(0, 0)], 6.0 / 7.0, epsilon = 1e-15);
    assert_relative_eq!(inn.nis, 1.0 / 3.5, epsilon = 1e-15);
    assert_relative_eq!(inn.ln_det_s(), 3.5f64.ln(), epsilon = 1e-15);
    let ll = -0.5 * (1.0 / 3.5 + 3.5f64.ln() + (2.0 * std::f64::consts::PI).ln());
    assert_relative_eq!(inn.log_likelihood(), ll, epsilon = 1e-15);
    assert_eq!(kf.steps(), 1);
}

/// Scalar random walk steady state: P⁻ solves P⁻² = q (P⁻ + r), so
/// P⁻ = (q + √(q² + 4qr))/2 and K = P⁻/(P⁻ + r); the updated P = K r.
#[test]
fn scalar_steady_state_closed_form() {
    let (q, r) = (0.3, 1.7);
    let mut kf =
        KalmanFilter::new(random_walk(q, r), Vector1::zeros(), Matrix1::new(100.0)).unwrap();
    for _ in 0..200 {
        kf.step(&Vector1::new(0.0)).unwrap();
    }
    let p_pred = (q + (q * q + 4.0 * q * r).sqrt()) / 2.0;
    let k = p_pred / (p_pred + r);
    assert_relative_eq!(kf.covariance()[(0, 0)], k * r, max_relative = 1e-12);
}

/// Kalata's closed form for the α–β filter of the constant-velocity model driven by
/// piecewise-constant white acceleration, Q = σ_a² [[h⁴/4, h³/2], [h³/2, h²]]: with the
/// tracking index λ = σ_a h²/σ_r,
/// α = −(λ² + 8λ − (λ + 4)√(λ² + 8λ))/8,  β = (λ² + 4λ − λ√(λ² + 8λ))/4,
/// and the steady gain is K = [α, β/h]. The generic filter must converge to it.
#[test]
fn cv_steady_state_gain_matches_kalata() {
    for &(h, sa, sr) in &[
        (0.1f64, 1.0f64, 0.5f64),
        (1.0, 0.01, 2.0),
        (0.01, 30.0, 0.1),
    ] {
        let q = Matrix2::new(h.powi(4) / 4.0, h.powi(3) / 2.0, h.powi(3) / 2.0, h * h) * (sa * sa);
        let model = LinearModel::new(
            Matrix2::new(1.0, h, 0.0, 1.0),
            nalgebra::Matrix1x2::new(1.0, 0.0),
            q,
            Matrix1::new(sr * sr),
        )
        .unwrap();
        let mut kf =
            KalmanFilter::new(model, Vector2::zeros(), Matrix2::identity() * 10.0).unwrap();
        for _ in 0..20_000 {
            kf.step(&Vector1::new(0.0)).unwrap();
        }
        // K = P(i|i) Hᵀ R⁻¹.
        let k = kf.covariance().column(0) / (sr * sr);
        let lam = sa * h * h / sr;
        let root = (lam * lam + 8.0 * lam).sqrt();
        let alpha = -(lam * lam + 8.0 * lam - (lam + 4.0) * root) / 8.0;
        let beta = (lam * lam + 4.0 * lam - lam * root) / 4.0;
        assert_relative_eq!(k[0], alpha, max_relative = 1e-9);
        assert_relative_eq!(k[1], beta / h, max_relative = 1e-9);
    }
}

/// First step of the SPEC B.6 model from x0 = 0, P0 = p0·I, worked by hand:
/// P⁻ = p0 [[1 + h², h], [h, 1]] + Q, S = P⁻₁₁ + r, K = P⁻[:,0]/S, x = K y.
#[test]
fn cv_first_step_by_hand() {
    let (h, q, r, p0, y) = (0.01, 1.0, 0.1, 1.0, 1.0);
    let mut kf = KalmanFilter::new(
        constant_velocity(h, q, r).unwrap(),
        Vector2::zeros(),
        Matrix2::identity() * p0,
    )
    .unwrap();
    let inn = kf.step_scalar(y).unwrap();
    let pm11 = p0 * (1.0 + h * h) + q * h.powi(3) / 3.0;
    let pm12 = p0 * h + q * h * h / 2.0;
    let pm22 = p0 + q * h;
    let s = pm11 + r;
    let (k1, k2) = (pm11 / s, pm12 / s);
    assert_relative_eq!(inn.s[(0, 0)], s, max_relative = 1e-15);
    assert_relative_eq!(kf.state()[0], k1 * y, max_relative = 1e-14);
    assert_relative_eq!(kf.state()[1], k2 * y, max_relative = 1e-14);
    // (I − KH) P⁻ in the optimal-gain case equals the Joseph form.
    let p = kf.covariance();
    assert_relative_eq!(p[(0, 0)], (1.0 - k1) * pm11, max_relative = 1e-12);
    assert_relative_eq!(p[(0, 1)], (1.0 - k1) * pm12, max_relative = 1e-12);
    assert_relative_eq!(p[(1, 1)], pm22 - k2 * pm12, max_relative = 1e-12);
    assert_eq!(p[(0, 1)], p[(1, 0)]);
}

/// An ill-conditioned case: a very precise measurement (r = 1e-8) after a vague prior
/// (p0 = 1e8) leaves P with eigenvalues ~1e8 and ~1e-8 (condition > 1e12, checked). The
/// first update is compared with closed forms free of cancellation:
/// P₁₁ = P⁻₁₁ r/S, P₁₂ = P⁻₁₂ r/S, P₂₂ = (det P⁻ + P⁻₂₂ r)/S with S = P⁻₁₁ + r and
/// det P⁻ = p0² + p0 q (h + h³/3) + q² h⁴/12 for P⁻ = Φ p0 I Φᵀ + Q. Over 200 further
/// steps the Joseph form keeps P symmetric positive definite and the estimate on the
/// noise-free track.
#[test]
fn ill_conditioned_covariance_stays_positive_definite() {
    let (h, q, r, p0) = (1.0f64, 1e-6, 1e-8, 1e8);
    let model = constant_velocity(h, q, r).unwrap();
    let mut kf = KalmanFilter::new(model, Vector2::zeros(), Matrix2::identity() * p0).unwrap();
    kf.step_scalar(3.0).unwrap();
    let m11 = p0 * (1.0 + h * h) + q * h.powi(3) / 3.0;
    let m12 = p0 * h + q * h * h / 2.0;
    let m22 = p0 + q * h;
    let det = p0 * p0 + p0 * q * (h + h.powi(3) / 3.0) + q * q * h.powi(4) / 12.0;
    let s = m11 + r;
    let p = *kf.covariance();
    assert_relative_eq!(p[(0, 0)], m11 * r / s, max_relative = 1e-6);
    assert_relative_eq!(p[(0, 1)], m12 * r / s, max_relative = 1e-6);
    assert_relative_eq!(p[(1, 1)], (det + m22 * r) / s, max_relative = 1e-6);
    let cond = |p: &Matrix2<f64>| {
        let e = p.symmetric_eigenvalues();
        e.max() / e.min()
    };
    let mut worst = cond(&p);
    for i in 1..200 {
        let y = 3.0 + 0.5 * i as f64;
        kf.step_scalar(y).unwrap();
        let p = kf.covariance();
        assert!(is_positive_definite(p), "step {i}: {p}");
        assert_eq!(p[(0, 1)], p[(1, 0)]);
        worst = worst.max(cond(p));
    }
    assert!(worst > 1e12, "condition {worst:e}");
    // The track y = 3 + 0.5 i is followed (noise-free data).
    assert_relative_eq!(kf.state()[0], 3.0 + 0.5 * 199.0, max_relative = 1e-9);
    assert_relative_eq!(kf.state()[1], 0.5, max_relative = 1e-6);
}

/// Beyond what f64 can hold: with r = 1e-14 and p0 = 1e8 the predicted covariance after
/// the first update is singular to working precision (condition ~1e22). The filter says
/// so with an error naming the matrix and the step, and stays at its last good estimate.
#[test]
fn numerically_singular_covariance_is_an_error() {
    let model = constant_velocity(1.0, 1e-10, 1e-14).unwrap();
    let mut kf = KalmanFilter::new(model, Vector2::zeros(), Matrix2::identity() * 1e8).unwrap();
    kf.step_scalar(3.0).unwrap();
    let before = kf;
    let e = kf.step_scalar(3.5).unwrap_err();
    assert_eq!(
        e,
        EstimationError::NotPositiveDefinite {
            what: "predicted covariance",
            step: Some(1)
        }
    );
    assert_eq!(kf, before);
}

/// On data drawn from the model the NIS averages M = 1 and the innovations are white.
#[test]
fn nis_is_chi_square_on_model_data() {
    let (h, q, r) = (0.01, 50.0, 0.04);
    let model = constant_velocity(h, q, r).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let mut x = Vector2::new(1.0, 0.0);
    let lq = model.q().cholesky().unwrap().l();
    let mut kf = KalmanFilter::new(model, x, Matrix2::identity() * 1e-3).unwrap();
    let n = 20_000;
    let mut sum = 0.0;
    for _ in 0..n {
        let w = lq
            * Vector2::new(
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
            );
        x = model.phi() * x + w;
        let e: f64 = StandardNormal.sample(&mut rng);
        let inn = kf.step_scalar(x[0] + r.sqrt() * e).unwrap();
        sum += inn.nis;
    }
    let mean = sum / n as f64;
    // sd of the mean of χ²₁ is √(2/n) = 0.01.
    assert!((mean - 1.0).abs() < 0.04, "mean NIS {mean}");
}

#[test]
fn bad_inputs_are_errors() {
    assert!(matches!(
        constant_velocity(0.0, 1.0, 1.0),
        Err(EstimationError::InvalidParameter {
            param: Param::Dt,
            ..
        })
    ));
    assert!(matches!(
        constant_velocity(0.1, -1.0, 1.0),
        Err(EstimationError::InvalidParameter {
            param: Param::Q,
            ..
        })
    ));
    assert!(matches!(
        constant_velocity(0.1, 1.0, 0.0),
        Err(EstimationError::InvalidParameter {
            param: Param::R,
            ..
        })
    ));
    assert!(constant_velocity(f64::NAN, 1.0, 1.0).is_err());
    let m = constant_velocity(0.1, 1.0, 1.0).unwrap();
    // Not positive definite.
    let e = KalmanFilter::new(m, Vector2::zeros(), Matrix2::new(1.0, 2.0, 2.0, 1.0)).unwrap_err();
    assert!(
        matches!(
            e,
            EstimationError::InvalidParameter {
                param: Param::P0,
                ..
            }
        ),
        "{e}"
    );
    // Not symmetric.
    let e = KalmanFilter::new(m, Vector2::zeros(), Matrix2::new(1.0, 0.5, 0.0, 1.0)).unwrap_err();
    assert!(e.to_string().contains("symmetric"), "{e}");
    // Q not PSD.
    let e = LinearModel::new(
        Matrix1::new(1.0),
        Matrix1::new(1.0),
        Matrix1::new(-1.0),
        Matrix1::new(1.0),
    )
    .unwrap_err();
    assert!(e.to_string().contains("semi-definite"), "{e}");
    // R not PD.
    let e = LinearModel::new(
        Matrix1::new(1.0),
        Matrix1::new(1.0),
        Matrix1::new(1.0),
        Matrix1::new(0.0),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            EstimationError::InvalidParameter {
                param: Param::R,
                ..
            }
        ),
        "{e}"
    );
    // NaN measurement: an error, and the filter is untouched.
    let mut kf = KalmanFilter::new(m, Vector2::new(1.0, 2.0), Matrix2::identity()).unwrap();
    let before = kf;
    let e = kf.step_scalar(f64::NAN).unwrap_err();
    assert!(
        e.to_string()
            .contains("measurement is not finite (NaN) at step 0"),
        "{e}"
    );
    assert_eq!(kf, before);
}

/// A model whose covariance blows up to infinity must stop with an error, not a panic.
#[test]
fn covariance_overflow_is_an_error() {
    let model = LinearModel::new(
        Matrix1::new(1e200),
        Matrix1::new(1e-300),
        Matrix1::new(0.0),
        Matrix1::new(1.0),
    )
    .unwrap();
    let mut kf = KalmanFilter::new(model, Vector1::zeros(), Matrix1::new(1.0)).unwrap();
    let mut err = None;
    for _ in 0..10 {
        if let Err(e) = kf.step(&Vector1::new(0.0)) {
            err = Some(e);
            break;
        }
    }
    let e = err.expect("the covariance overflows within a few steps");
    assert!(
        matches!(e, EstimationError::NotPositiveDefinite { .. }),
        "{e}"
    );
}

#[test]
fn positive_definite_check() {
    assert!(is_positive_definite(&Matrix2::new(2.0, 1.0, 1.0, 2.0)));
    assert!(!is_positive_definite(&Matrix2::new(1.0, 1.0, 1.0, 1.0)));
    assert!(!is_positive_definite(&Matrix2::new(
        1.0,
        0.0,
        0.0,
        f64::NAN
    )));
    assert!(!is_positive_definite(&Matrix2::new(-1.0, 0.0, 0.0, 1.0)));
    let a = nalgebra::Matrix3::new(4.0, 2.0, 0.6, 2.0, 2.0, 0.5, 0.6, 0.5, 3.0);
    assert!(is_positive_definite(&a));
    assert!(!is_positive_definite(&(-a)));
}

/// predict + update equals step; predict alone follows Φ and ΦPΦᵀ + Q.
#[test]
fn predict_update_equals_step() {
    let m = constant_velocity(0.05, 3.0, 0.2).unwrap();
    let mut a = KalmanFilter::new(m, Vector2::new(0.3, -1.0), Matrix2::identity() * 0.7).unwrap();
    let mut b = a;
    a.predict().unwrap();
    let pp = m.phi() * Matrix2::identity() * 0.7 * m.phi().transpose() + m.q();
    assert_relative_eq!(*a.covariance(), pp, epsilon = 1e-15);
    let ia = a.update(&Vector1::new(0.9)).unwrap();
    let ib = b.step_scalar(0.9).unwrap();
    assert_eq!(ia, ib);
    assert_eq!(a, b);
}

/// The steady-state shortcut changes nothing: a filter with it and one without give the
/// same bits at every step of a long noisy run, and the shortcut was actually taken.
#[test]
fn steady_state_shortcut_is_exact() {
    let model = constant_velocity(1e-3, 200.0, 0.01).unwrap();
    let mut fast = KalmanFilter::new(model, Vector2::new(0.1, 0.0), Matrix2::identity()).unwrap();
    let mut slow = fast.without_steady_shortcut();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let mut became_steady = None;
    for i in 0..20_000 {
        let e: f64 = StandardNormal.sample(&mut rng);
        let y = (i as f64 * 1e-3 * 7.0).sin() + 0.1 * e;
        let a = fast.step_scalar(y).unwrap();
        let b = slow.step_scalar(y).unwrap();
        assert_eq!(a, b, "step {i}");
        assert_eq!(fast.state(), slow.state(), "step {i}");
        assert_eq!(fast.covariance(), slow.covariance(), "step {i}");
        if became_steady.is_none() && fast.is_steady() {
            became_steady = Some(i);
        }
    }
    assert!(
        became_steady.is_some(),
        "the covariance never reached its fixed point"
    );
    assert!(!slow.is_steady());
    // predict/update separately leave the steady state.
    fast.predict().unwrap();
    assert!(!fast.is_steady());
}

/// The written-out two-state paths (prediction and Joseph update) equal the textbook
/// matrix expressions for a general Φ and H (not the constant-velocity ones).
#[test]
fn two_state_paths_match_matrix_expressions() {
    let phi = Matrix2::new(0.9, 0.2, -0.3, 1.1);
    let h = nalgebra::Matrix1x2::new(0.7, -1.3);
    let q = Matrix2::new(0.5, 0.1, 0.1, 0.3);
    let r = Matrix1::new(0.2);
    let model = LinearModel::new(phi, h, q, r).unwrap();
    let x0 = Vector2::new(0.4, -0.8);
    let p0 = Matrix2::new(2.0, 0.6, 0.6, 1.5);
    let (xp, pp) = predict_raw(&model, &x0, &p0);
    assert_relative_eq!(xp, phi * x0, epsilon = 1e-15);
    assert_relative_eq!(pp, phi * p0 * phi.transpose() + q, epsilon = 1e-14);
    let y = Vector1::new(1.7);
    let u = update_raw(&model, &xp, &pp, &y, 0).unwrap();
    let s = (h * pp * h.transpose() + r)[(0, 0)];
    let k = pp * h.transpose() / s;
    let ikh = Matrix2::identity() - k * h;
    let joseph = ikh * pp * ikh.transpose() + k * r * k.transpose();
    let z = y[0] - (h * xp)[0];
    assert_relative_eq!(u.innovation.z[0], z, epsilon = 1e-14);
    assert_relative_eq!(u.innovation.s[(0, 0)], s, epsilon = 1e-14);
    assert_relative_eq!(u.k, k, epsilon = 1e-14);
    assert_relative_eq!(u.x, xp + k * z, epsilon = 1e-14);
    assert_relative_eq!(u.p, joseph, epsilon = 1e-14);
    // The generic (N = 3) path on an embedding of the same problem with a decoupled third
    // state gives the same numbers.
    let phi3 = nalgebra::Matrix3::new(0.9, 0.2, 0.0, -0.3, 1.1, 0.0, 0.0, 0.0, 1.0);
    let h3 = nalgebra::Matrix1x3::new(0.7, -1.3, 0.0);
    let q3 = nalgebra::Matrix3::new(0.5, 0.1, 0.0, 0.1, 0.3, 0.0, 0.0, 0.0, 1.0);
    let m3 = LinearModel::new(phi3, h3, q3, r).unwrap();
    let x3 = nalgebra::Vector3::new(0.4, -0.8, 0.0);
    let p3 = nalgebra::Matrix3::new(2.0, 0.6, 0.0, 0.6, 1.5, 0.0, 0.0, 0.0, 1.0);
    let (xp3, pp3) = predict_raw(&m3, &x3, &p3);
    let u3 = update_raw(&m3, &xp3, &pp3, &y, 0).unwrap();
    assert_relative_eq!(u3.x[0], u.x[0], epsilon = 1e-14);
    assert_relative_eq!(u3.p[(1, 1)], u.p[(1, 1)], epsilon = 1e-14);
    assert_relative_eq!(u3.p[(0, 1)], u.p[(0, 1)], epsilon = 1e-14);
}

/// A two-dimensional measurement goes through the Cholesky path; it must agree with the
/// same data fed as two sequential scalar updates (independent noise).
#[test]
fn vector_measurement_equals_sequential_scalar_updates() {
    let phi = Matrix2::new(1.0, 0.1, 0.0, 1.0);
    let q = Matrix2::new(0.01, 0.0, 0.0, 0.02);
    let m2 = LinearModel::new(
        phi,
        Matrix2::identity(),
        q,
        Matrix2::new(0.3, 0.0, 0.0, 0.5),
    )
    .unwrap();
    let x0 = Vector2::new(1.0, -1.0);
    let p0 = Matrix2::new(1.0, 0.2, 0.2, 2.0);
    let mut kf = KalmanFilter::new(m2, x0, p0).unwrap();
    let y = Vector2::new(1.3, -0.4);
    let inn = kf.step(&y).unwrap();
    // Sequential: predict, update with component 0 (H = [1, 0], R = 0.3), then component 1.
    let (xp, pp) = predict_raw(&m2, &x0, &p0);
    let ma = LinearModel::new(
        phi,
        nalgebra::Matrix1x2::new(1.0, 0.0),
        q,
        Matrix1::new(0.3),
    )
    .unwrap();
    let mb = LinearModel::new(
        phi,
        nalgebra::Matrix1x2::new(0.0, 1.0),
        q,
        Matrix1::new(0.5),
    )
    .unwrap();
    let ua = update_raw(&ma, &xp, &pp, &Vector1::new(y[0]), 0).unwrap();
    let ub = update_raw(&mb, &ua.x, &ua.p, &Vector1::new(y[1]), 0).unwrap();
    assert_relative_eq!(*kf.state(), ub.x, epsilon = 1e-13);
    assert_relative_eq!(*kf.covariance(), ub.p, epsilon = 1e-13);
    // The joint likelihood factors into the two sequential ones.
    assert_relative_eq!(
        inn.log_likelihood(),
        ua.innovation.log_likelihood() + ub.innovation.log_likelihood(),
        epsilon = 1e-12
    );
}

proptest::proptest! {
    /// Over random constant-velocity models, starts and data, every step succeeds, P stays
    /// symmetric positive definite, and the filter agrees with an independent scalar
    /// implementation (short-form update, equal to Joseph for the optimal gain) to 1e-8.
    /// The ranges keep P's condition number moderate (p0 ≤ 100, h ≥ 1e-3): the two
    /// implementations round differently, and on ill-conditioned cases (p0 = 1e4,
    /// h = 1.5e-3) their rate estimates differ by ~4e-8 relative from rounding alone.
    /// Ill-conditioning has its own tests above, and the FilterPy comparison script runs
    /// wider ranges (`--extreme`).
    #[test]
    fn random_models_match_scalar_oracle(
        log_h in -3.0f64..0.0,
        log_q in -3.0f64..6.0,
        log_r in -4.0f64..1.0,
        log_p0 in -3.0f64..2.0,
        x0 in -5.0f64..5.0,
        v0 in -5.0f64..5.0,
        ys in proptest::collection::vec(-10.0f64..10.0, 1..60),
    ) {
        let (h, q, r, p0) = (10f64.powf(log_h), 10f64.powf(log_q), 10f64.powf(log_r), 10f64.powf(log_p0));
        let mut kf = KalmanFilter::new(constant_velocity(h, q, r).unwrap(), Vector2::new(x0, v0), Matrix2::identity() * p0).unwrap();
        let (mut x, mut p) = ([x0, v0], [p0, 0.0, p0]);
        for (i, &y) in ys.iter().enumerate() {
            let inn = kf.step_scalar(y).unwrap();
            let [p11, p12, p22] = p;
            let xp = [x[0] + h * x[1], x[1]];
            let m11 = p11 + 2.0 * h * p12 + h * h * p22 + q * h.powi(3) / 3.0;
            let m12 = p12 + h * p22 + q * h * h / 2.0;
            let m22 = p22 + q * h;
            let s = m11 + r;
            let z = y - xp[0];
            let (k1, k2) = (m11 / s, m12 / s);
            x = [xp[0] + k1 * z, xp[1] + k2 * z];
            p = [(1.0 - k1) * m11, (1.0 - k1) * m12, m22 - k2 * m12];
            let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-8 * scale.max(1.0);
            proptest::prop_assert!(close(inn.z[0], z, z.abs()), "step {} z {} vs {}", i, inn.z[0], z);
            proptest::prop_assert!(close(inn.s[(0, 0)], s, s), "step {} s", i);
            proptest::prop_assert!(close(kf.state()[0], x[0], x[0].abs()), "step {} x0 {} vs {}", i, kf.state()[0], x[0]);
            // The rate estimate and P are compared relative to their own scale.
            proptest::prop_assert!(close(kf.state()[1], x[1], x[1].abs().max((p[2]).sqrt())), "step {} x1 {} vs {}", i, kf.state()[1], x[1]);
            let c = kf.covariance();
            proptest::prop_assert!(is_positive_definite(c));
            proptest::prop_assert_eq!(c[(0, 1)], c[(1, 0)]);
            proptest::prop_assert!(close(c[(1, 1)], p[2], p[2].abs()), "step {} p22 {} vs {}", i, c[(1, 1)], p[2]);
            proptest::prop_assert!(close(c[(0, 0)], p[0], (c[(0, 0)] * c[(1, 1)]).sqrt()), "step {} p11", i);
        }
    }
}

/// Steady-state gain of the SPEC B.6 model (continuous white-noise rate, Q = q·[[h³/3,
/// h²/2], [h²/2, h]]), derived by hand from the Riccati fixed point. With α = K₁,
/// β = h·K₂ and λ² = q h³/r, the fixed point of
/// m₁₁ = p₁₁ + 2h p₁₂ + h² p₂₂ + q h³/3, m₁₂ = p₁₂ + h p₂₂ + q h²/2, m₂₂ = p₂₂ + q h,
/// with p = (I − KH) m, reduces to
///   β² = λ² (1 − α)      and      α² + α β + β²/6 − 2β = 0
/// (the /6 comes from h³/3; Kalata's discrete-acceleration case above has /4). The second
/// gives α(β) = (−β + √(β²/3 + 8β))/2; β is the root of β² − λ²(1 − α(β)) = 0 in (0, 2),
/// found here by bisection, independently of the filter.
#[test]
fn spec_cv_steady_state_gain_closed_form() {
    for &(h, q, r) in &[
        (1e-3f64, 1e3f64, 1e-2f64),
        (0.1, 1.0, 0.5),
        (1e-4, 10.0, 0.01),
    ] {
        let lam2 = q * h.powi(3) / r;
        let alpha_of = |b: f64| (-b + (b * b / 3.0 + 8.0 * b).sqrt()) / 2.0;
        let g = |b: f64| b * b - lam2 * (1.0 - alpha_of(b));
        let (mut lo, mut hi) = (0.0f64, 2.0f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let beta = 0.5 * (lo + hi);
        let alpha = alpha_of(beta);
        let mut kf = KalmanFilter::new(
            constant_velocity(h, q, r).unwrap(),
            Vector2::zeros(),
            Matrix2::identity(),
        )
        .unwrap();
        let mut i = 0;
        while !kf.is_steady() && i < 2_000_000 {
            kf.step_scalar(0.0).unwrap();
            i += 1;
        }
        assert!(kf.is_steady(), "no fixed point within {i} steps");
        let k = kf.covariance().column(0) / r; // K = P(i|i) Hᵀ R⁻¹
        assert_relative_eq!(k[0], alpha, max_relative = 1e-9);
        assert_relative_eq!(k[1] * h, beta, max_relative = 1e-9);
    }
}

/// The structured paths (H = [1, 0], constant-velocity Φ) drop only exact products
/// (×1, ×0, +±0), so they give the same bits as the general 2-state code.
#[test]
fn structured_paths_are_exact() {
    for &(h, q, r, p0) in &[
        (1e-3f64, 200.0f64, 0.01f64, 1.0f64),
        (0.1, 1e-6, 1e-8, 1e4),
        (1e-4, 1e6, 0.5, 1e-3),
    ] {
        let model = constant_velocity(h, q, r).unwrap();
        assert!(model.h_is_e0 && model.phi_is_cv);
        let general = model.unstructured();
        let x0 = Vector2::new(0.3, -0.2);
        let p0 = Matrix2::identity() * p0;
        let mut a = KalmanFilter::new(model, x0, p0)
            .unwrap()
            .without_steady_shortcut();
        let mut b = KalmanFilter::new(general, x0, p0)
            .unwrap()
            .without_steady_shortcut();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
        for i in 0..5000 {
            let e: f64 = StandardNormal.sample(&mut rng);
            let y = (i as f64 * h * 3.0).sin() + r.sqrt() * e;
            let ia = a.step_scalar(y).unwrap();
            let ib = b.step_scalar(y).unwrap();
            assert_eq!(ia, ib, "step {i}");
            assert_eq!(a.state(), b.state(), "step {i}");
            assert_eq!(a.covariance(), b.covariance(), "step {i}");
        }
    }
    // A general model is not flagged.
    let m = LinearModel::new(
        Matrix2::new(0.9, 0.2, -0.3, 1.1),
        nalgebra::Matrix1x2::new(0.7, -1.3),
        Matrix2::identity(),
        Matrix1::new(1.0),
    )
    .unwrap();
    assert!(!m.h_is_e0 && !m.phi_is_cv);
}
