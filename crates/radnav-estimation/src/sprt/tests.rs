use super::*;
use crate::kalman::constant_velocity;
use approx::assert_relative_eq;
use nalgebra::{Matrix2, Vector2};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;

#[test]
fn thresholds_from_error_rates() {
    let t = WaldThresholds::from_error_rates(0.01, 0.1).unwrap();
    assert_relative_eq!(t.ln_a(), (0.9f64 / 0.01).ln(), epsilon = 1e-15);
    assert_relative_eq!(t.ln_b(), (0.1f64 / 0.99).ln(), epsilon = 1e-15);
    assert!(WaldThresholds::from_error_rates(0.0, 0.1).is_err());
    assert!(WaldThresholds::from_error_rates(0.1, 1.0).is_err());
    assert!(WaldThresholds::from_error_rates(0.6, 0.5).is_err());
    assert!(WaldThresholds::from_error_rates(f64::NAN, 0.1).is_err());
}

/// A constructed sequence of known S(k) with α = β = 0.05, so ln A = ln 19 ≈ 2.944 and
/// ln B = −ln 19. Decisions, restarts, and switches are checked sample by sample.
#[test]
fn decisions_on_a_constructed_sequence() {
    let t = WaldThresholds::from_error_rates(0.05, 0.05).unwrap();
    let mut w = WaldTest::new(t);
    assert_eq!(w.current(), Choice::Narrow);
    // i: 0..=2 → sum 1, 2, 3 ≥ 2.944 at i = 2: wide, a switch.
    // i: 3..=5 → −1, −2, −3 ≤ −2.944 at i = 5: narrow, a switch.
    // i: 6..=8 → −2, −2.5 (≤ −2.944? no), −3.0 at i = 8: narrow again, not a switch.
    // i: 9..=10 → 2.9 (no), then 2.9 + 0.1 = 3.0 at i = 10: wide.
    // i: 11 → +∞-like 100: sum restarted at 11, so 100 ≥ ln A: wide, not a switch.
    let seq = [
        1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -2.0, -0.5, -0.5, 2.9, 0.1, 100.0,
    ];
    let mut log = Vec::new();
    let mut current = Vec::new();
    for &s in &seq {
        if let Some(d) = w.push(s).unwrap() {
            log.push(d);
        }
        current.push(w.current());
    }
    let got: Vec<(u64, u64, Choice, bool)> = log
        .iter()
        .map(|d| (d.index, d.start, d.choice, d.changed))
        .collect();
    assert_eq!(
        got,
        vec![
            (2, 0, Choice::Wide, true),
            (5, 3, Choice::Narrow, true),
            (8, 6, Choice::Narrow, false),
            (10, 9, Choice::Wide, true),
            (11, 11, Choice::Wide, false),
        ]
    );
    assert_relative_eq!(log[0].sum, 3.0);
    assert_relative_eq!(log[3].sum, 3.0);
    use Choice::{Narrow as N, Wide as W};
    assert_eq!(current, vec![N, N, W, W, W, N, N, N, N, N, W, W]);
    assert_eq!(w.sum(), 0.0);
    assert!(w.push(f64::NAN).is_err());
}

/// The sum exactly at a threshold decides (≥, ≤ as in SPEC B.6).
#[test]
fn threshold_equality_decides() {
    let t = WaldThresholds::from_error_rates(0.2, 0.2).unwrap(); // ln A = ln 4
    let mut w = WaldTest::new(t);
    assert!(w.push(t.ln_a() - 1e-12).unwrap().is_none());
    let mut w = WaldTest::new(t);
    assert_eq!(
        w.push(t.ln_a()).unwrap().map(|d| d.choice),
        Some(Choice::Wide)
    );
    let mut w = WaldTest::new(t);
    assert_eq!(
        w.push(t.ln_b()).unwrap().map(|d| d.choice),
        Some(Choice::Narrow)
    );
}

/// S(i) equals the difference of the two filters' log-likelihoods (the 2π terms cancel).
#[test]
fn llr_is_log_likelihood_difference() {
    let narrow = constant_velocity(0.01, 0.1, 0.05).unwrap();
    let wide = constant_velocity(0.01, 1e4, 0.05).unwrap();
    let t = WaldThresholds::from_error_rates(0.01, 0.01).unwrap();
    let mut d = DualFilter::new(narrow, wide, Vector2::zeros(), Matrix2::identity(), t).unwrap();
    for y in [0.3, 0.1, -0.2, 1.5, 2.0] {
        let st = d.step(&nalgebra::Vector1::new(y)).unwrap();
        assert_relative_eq!(
            st.llr,
            st.wide.log_likelihood() - st.narrow.log_likelihood(),
            epsilon = 1e-12
        );
    }
}

/// A flat noisy signal with a fast pulse in the middle: the test outputs the narrow filter
/// on the flat parts and switches to the wide one on the pulse, and back; the dual output
/// is closer to the truth than either filter alone.
#[test]
fn dual_filter_switches_on_a_pulse() {
    let h = 1e-3;
    let sigma = 0.05;
    let n = 3000;
    let truth: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * h - 1.5;
            (-0.5 * (t / 0.02).powi(2)).exp()
        })
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let noise = Normal::new(0.0, sigma).unwrap();
    let y: Vec<f64> = truth.iter().map(|v| v + noise.sample(&mut rng)).collect();
    let narrow = constant_velocity(h, 1.0, sigma * sigma).unwrap();
    let wide = constant_velocity(h, 1e6, sigma * sigma).unwrap();
    let t = WaldThresholds::from_error_rates(0.01, 0.01).unwrap();
    let mut d = DualFilter::new(narrow, wide, Vector2::zeros(), Matrix2::identity(), t).unwrap();
    let run = d.run_channel(&y).unwrap();
    assert_eq!(run.output.len(), n);
    assert!(run.switches >= 2, "switches {}", run.switches);
    assert_eq!(
        run.switches,
        run.decisions.iter().filter(|d| d.changed).count()
    );
    // Narrow far from the pulse, wide somewhere on it.
    assert_eq!(run.choice[500], Choice::Narrow);
    assert_eq!(run.choice[2800], Choice::Narrow);
    assert!(run.choice[1450..1550].contains(&Choice::Wide));
    let rms = |est: &[f64]| {
        (est.iter()
            .zip(&truth)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt()
    };
    let (e_dual, e_narrow, e_wide) = (
        rms(&run.output_component(0)),
        rms(&run.narrow_component(0)),
        rms(&run.wide_component(0)),
    );
    assert!(
        e_dual < e_narrow && e_dual < e_wide,
        "dual {e_dual} narrow {e_narrow} wide {e_wide}"
    );
    // Each output sample is the chosen filter's.
    for i in 0..n {
        let want = match run.choice[i] {
            Choice::Narrow => run.narrow[i],
            Choice::Wide => run.wide[i],
        };
        assert_eq!(run.output[i], want);
    }
}

#[test]
fn dual_step_error_leaves_state() {
    let m = constant_velocity(0.01, 1.0, 0.1).unwrap();
    let t = WaldThresholds::from_error_rates(0.05, 0.05).unwrap();
    let mut d = DualFilter::new(m, m, Vector2::zeros(), Matrix2::identity(), t).unwrap();
    d.step(&nalgebra::Vector1::new(0.5)).unwrap();
    let before = d;
    assert!(d.run_channel(&[1.0, f64::INFINITY]).is_err());
    // The first sample of the failed run was absorbed; the bad one was not.
    assert_eq!(d.narrow().steps(), before.narrow().steps() + 1);
}

/// A missing sample (`predict`): both filters predict, the test is untouched and the
/// output is the chosen filter's prediction.
#[test]
fn dual_predict_moves_both_filters_not_the_test() {
    let narrow = constant_velocity(0.01, 1.0, 0.1).unwrap();
    let wide = constant_velocity(0.01, 1e4, 0.1).unwrap();
    let t = WaldThresholds::from_error_rates(0.05, 0.05).unwrap();
    let mut d = DualFilter::new(narrow, wide, Vector2::zeros(), Matrix2::identity(), t).unwrap();
    for y in [0.1, 0.4, 0.2] {
        d.step(&nalgebra::Vector1::new(y)).unwrap();
    }
    let before = d;
    d.predict().unwrap();
    let (mut n, mut w) = (*before.narrow(), *before.wide());
    n.predict().unwrap();
    w.predict().unwrap();
    assert_eq!(*d.narrow(), n);
    assert_eq!(*d.wide(), w);
    assert_eq!(*d.test(), *before.test());
    assert_eq!(d.state(), d.narrow().state());
    assert_eq!(d.test().current(), Choice::Narrow);
}
