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
    assert_relative_eq!(inn.ln_det_s, 3.5f64.ln(), epsilon = 1e-15);
    let ll = -0.5 * (1.0 / 3.5 + 3.5f64.ln() + (2.0 * std::f64::consts::PI).ln());
    assert_relative_eq!(inn.log_likelihood, ll, epsilon = 1e-15);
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
        Err(EstimationError::InvalidParameter { name: "dt", .. })
    ));
    assert!(matches!(
        constant_velocity(0.1, -1.0, 1.0),
        Err(EstimationError::InvalidParameter { name: "q", .. })
    ));
    assert!(matches!(
        constant_velocity(0.1, 1.0, 0.0),
        Err(EstimationError::InvalidParameter { name: "r", .. })
    ));
    assert!(constant_velocity(f64::NAN, 1.0, 1.0).is_err());
    let m = constant_velocity(0.1, 1.0, 1.0).unwrap();
    // Not positive definite.
    let e = KalmanFilter::new(m, Vector2::zeros(), Matrix2::new(1.0, 2.0, 2.0, 1.0)).unwrap_err();
    assert!(
        matches!(e, EstimationError::NotPositiveDefinite { .. }),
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
        matches!(e, EstimationError::NotPositiveDefinite { .. }),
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
