use super::*;
use crate::kalman::constant_velocity;
use approx::assert_relative_eq;
use nalgebra::{Matrix2, Vector1, Vector2};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;

fn two_model_imm(h: f64, sigma: f64) -> Imm<2, 1, 2> {
    let narrow = constant_velocity(h, 1e-2, sigma * sigma).unwrap();
    let wide = constant_velocity(h, 1e5, sigma * sigma).unwrap();
    let pi = Matrix2::new(0.98, 0.02, 0.02, 0.98);
    Imm::new(
        [narrow, wide],
        pi,
        Vector2::new(0.5, 0.5),
        Vector2::zeros(),
        Matrix2::identity(),
    )
    .unwrap()
}

/// Constructed data: a quiet flat segment (the narrow model is right), then a segment of
/// strong random accelerations (only the wide model explains it), then quiet again. The
/// mode probabilities sum to 1 at every step and follow the segments.
#[test]
fn mode_probabilities_track_the_right_model() {
    let h = 1e-3;
    let sigma = 0.01;
    let mut imm = two_model_imm(h, sigma);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let meas = Normal::new(0.0, sigma).unwrap();
    let acc = Normal::new(0.0, (1e5f64 / h).sqrt()).unwrap();
    let (mut x, mut v) = (0.0f64, 0.0f64);
    let mut mu_wide = Vec::new();
    for i in 0..3000 {
        if (1000..2000).contains(&i) {
            v += acc.sample(&mut rng) * h;
        } else {
            v = 0.0;
        }
        x += v * h;
        let st = imm.step(&Vector1::new(x + meas.sample(&mut rng))).unwrap();
        assert_relative_eq!(st.mu.sum(), 1.0, epsilon = 1e-12);
        assert!(st.mu.iter().all(|m| (0.0..=1.0).contains(m)));
        mu_wide.push(st.mu[1]);
    }
    let mean = |r: std::ops::Range<usize>| mu_wide[r.clone()].iter().sum::<f64>() / r.len() as f64;
    assert!(
        mean(200..1000) < 0.2,
        "quiet: P(wide) = {}",
        mean(200..1000)
    );
    assert!(
        mean(1100..2000) > 0.8,
        "agile: P(wide) = {}",
        mean(1100..2000)
    );
    assert!(
        mean(2300..3000) < 0.2,
        "quiet again: P(wide) = {}",
        mean(2300..3000)
    );
}

/// With two identical models the IMM is the single Kalman filter: the mixing changes
/// nothing, the probabilities stay at their start, the estimate equals the filter's.
#[test]
fn identical_models_reduce_to_one_filter() {
    let m = constant_velocity(0.01, 2.0, 0.3).unwrap();
    let pi = Matrix2::new(0.9, 0.1, 0.3, 0.7);
    let mut imm = Imm::new(
        [m, m],
        pi,
        Vector2::new(0.25, 0.75),
        Vector2::new(1.0, 0.0),
        Matrix2::identity(),
    )
    .unwrap();
    let mut kf =
        crate::kalman::KalmanFilter::new(m, Vector2::new(1.0, 0.0), Matrix2::identity()).unwrap();
    let mut mu = Vector2::new(0.25, 0.75);
    for y in [1.1, 0.9, 1.4, 2.0, 1.7, 1.2] {
        let st = imm.step(&Vector1::new(y)).unwrap();
        let inn = kf.step_scalar(y).unwrap();
        mu = pi.transpose() * mu; // equal likelihoods: μ follows the chain alone
        assert_relative_eq!(st.x, *kf.state(), epsilon = 1e-12);
        assert_relative_eq!(st.p, *kf.covariance(), epsilon = 1e-12);
        assert_relative_eq!(st.mu, mu, epsilon = 1e-12);
        assert_relative_eq!(st.log_likelihood, inn.log_likelihood(), epsilon = 1e-12);
    }
}

#[test]
fn bad_parameters_are_errors() {
    let m = constant_velocity(0.01, 2.0, 0.3).unwrap();
    let x0 = Vector2::zeros();
    let p0 = Matrix2::identity();
    let e = Imm::new(
        [m, m],
        Matrix2::new(0.9, 0.2, 0.1, 0.9),
        Vector2::new(0.5, 0.5),
        x0,
        p0,
    )
    .unwrap_err();
    assert!(e.to_string().contains("row 0 sums to"), "{e}");
    let e = Imm::new(
        [m, m],
        Matrix2::new(1.1, -0.1, 0.1, 0.9),
        Vector2::new(0.5, 0.5),
        x0,
        p0,
    )
    .unwrap_err();
    assert!(e.to_string().contains(">= 0"), "{e}");
    let e = Imm::new([m, m], Matrix2::identity(), Vector2::new(0.5, 0.6), x0, p0).unwrap_err();
    assert!(e.to_string().contains("mu0"), "{e}");
    let mut imm = Imm::new([m, m], Matrix2::identity(), Vector2::new(0.5, 0.5), x0, p0).unwrap();
    let before = imm;
    assert!(imm.step(&Vector1::new(f64::NAN)).is_err());
    assert_eq!(imm, before);
}

/// A missing sample (`predict`): with identical models the IMM is the single Kalman
/// filter predicting without an update, and the mode probabilities follow the chain.
#[test]
fn predict_without_update_follows_the_filter_and_the_chain() {
    let m = constant_velocity(0.01, 2.0, 0.3).unwrap();
    let pi = Matrix2::new(0.9, 0.1, 0.3, 0.7);
    let mut imm = Imm::new(
        [m, m],
        pi,
        Vector2::new(0.25, 0.75),
        Vector2::new(1.0, 0.0),
        Matrix2::identity(),
    )
    .unwrap();
    let mut kf =
        crate::kalman::KalmanFilter::new(m, Vector2::new(1.0, 0.0), Matrix2::identity()).unwrap();
    let mut mu = Vector2::new(0.25, 0.75);
    for y in [Some(1.1), None, None, Some(1.4), None, Some(1.7)] {
        match y {
            Some(y) => {
                imm.step(&Vector1::new(y)).unwrap();
                kf.step_scalar(y).unwrap();
            }
            None => {
                imm.predict().unwrap();
                kf.predict().unwrap();
            }
        }
        mu = pi.transpose() * mu;
        assert_relative_eq!(*imm.state(), *kf.state(), epsilon = 1e-12);
        assert_relative_eq!(*imm.covariance(), *kf.covariance(), epsilon = 1e-12);
        assert_relative_eq!(*imm.mode_probabilities(), mu, epsilon = 1e-12);
    }
}

/// With distinct models a prediction is the μ-weighted mixture of the models' own
/// predictions from the mixed starts; the probabilities still sum to 1.
#[test]
fn predict_mixes_the_model_predictions() {
    let mut imm = two_model_imm(1e-3, 0.01);
    for y in [0.0, 0.01, 0.05, 0.2, 0.5] {
        imm.step(&Vector1::new(y)).unwrap();
    }
    let before = imm;
    imm.predict().unwrap();
    let cbar = before.transition.transpose() * before.mu;
    assert_relative_eq!(*imm.mode_probabilities(), cbar, epsilon = 1e-15);
    assert_relative_eq!(imm.mode_probabilities().sum(), 1.0, epsilon = 1e-12);
    let mut x = Vector2::zeros();
    for j in 0..2 {
        let (xp, _) = before.mixed_prediction(j, &cbar).unwrap();
        assert_eq!(*imm.filters()[j].state(), xp);
        x += xp * cbar[j];
    }
    assert_relative_eq!(*imm.state(), x, epsilon = 1e-12);
}
