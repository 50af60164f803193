use super::*;
use crate::pass::simulate_scenario;
use radnav_core::rng::Stream;
use rand::Rng;
use rand_distr::StandardNormal;

#[test]
fn noise_free_pass_gives_the_truth() {
    // With (almost) no noise every filter choice must return the simulated track.
    let mut s = Scenario::paper();
    s.signal.snr = 1.0e6;
    let p = simulate_scenario(&s, 1, 0).unwrap();
    let cfg = ChainConfig::from_scenario(&s);
    let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
    let out = process(
        ch,
        p.t0_s,
        p.dt_s,
        s.offsets().unwrap(),
        FilterKind::Raw,
        &cfg,
    )
    .unwrap();
    for k in 0..6 {
        assert!((out.times_s[k] - p.truth.times_s[k]).abs() < 1e-4, "{k}");
    }
    assert!((out.track.v_f_mps / p.truth.v_f_mps - 1.0).abs() < 1e-3);
    assert!((out.track.mu_deg - p.truth.mu_deg).abs() < 0.05);
    assert!((out.track.r_m / p.truth.r_m - 1.0).abs() < 1e-3);
    let est = estimate_noise_sigma(ch).unwrap();
    assert!(est < 1e-3 * p.truth.peak);
}

fn noise_free_vf_error(s: &Scenario) -> (f64, f64) {
    let p = simulate_scenario(s, 1, 0).unwrap();
    let mut cfg = ChainConfig::from_scenario(s);
    cfg.noise_sigma = Some(s.signal.noise_sigma);
    let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
    let out = process(
        ch,
        p.t0_s,
        p.dt_s,
        s.offsets().unwrap(),
        FilterKind::Raw,
        &cfg,
    )
    .unwrap();
    (
        out.track.v_f_mps / p.truth.v_f_mps - 1.0,
        out.track.mu_deg - p.truth.mu_deg,
    )
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(12))]
    /// Round trip: a noise-free simulated pass (independent exact-angle model)
    /// processed back gives the track it was simulated with.
    #[test]
    fn simulate_then_process_round_trip(
        l in 3000.0f64..8000.0, m in -3000.0f64..3000.0, y0 in -2000.0f64..2000.0,
        airy in proptest::bool::ANY,
    ) {
        let mut s = Scenario::paper();
        s.signal.snr = 1.0e6;
        s.signal.sample_rate_hz = 100.0;
        s.pass.t_start_s = -8.0;
        s.pass.t_end_s = 8.0;
        s.pass.l_mps = l;
        s.pass.m_mps = m;
        s.pass.y0_m = y0;
        if airy {
            s.beams.pattern = crate::scenario::PatternKind::Airy;
        }
        let (ev, emu) = noise_free_vf_error(&s);
        proptest::prop_assert!(ev.abs() < 2e-3, "V_f error {}", ev);
        proptest::prop_assert!(emu.abs() < 0.1, "mu error {} deg", emu);
    }
}

#[test]
fn transmit_pattern_biases_the_solution() {
    // A transmit beam centred on the radio axis tilts each channel's product pattern
    // toward the axis: the contours are no longer circles about the beam centres, and
    // the B.2 solution (which assumes them) is biased even without noise.
    let mut s = Scenario::paper();
    s.signal.snr = 1.0e6;
    let (even_v, even_mu) = noise_free_vf_error(&s);
    s.beams.transmit_theta_3db_deg = Some(1.5);
    let (tx_v, tx_mu) = noise_free_vf_error(&s);
    assert!(
        tx_v.abs() > 10.0 * even_v.abs() || tx_mu.abs() > 10.0 * even_mu.abs(),
        "even ({even_v}, {even_mu}) transmit ({tx_v}, {tx_mu})"
    );
}

#[test]
fn noise_sigma_estimate_is_close() {
    let s = Scenario::paper();
    let p = simulate_scenario(&s, 2, 0).unwrap();
    let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
    let est = estimate_noise_sigma(ch).unwrap();
    assert!((est / s.signal.noise_sigma - 1.0).abs() < 0.1, "{est}");
}

#[test]
fn fit_pulse_recovers_a_gaussian_pulse_in_rician_noise() {
    let truth = PulseFit {
        amplitude: 14.0,
        centre_s: 0.3,
        width_s: 1.5,
    };
    let (t0, dt) = (-4.0, 0.002);
    // At SNR 14 within a few of its own standard errors (about 0.5 % and 5 ms), at SNR
    // 140 ten times closer.
    for (sigma, rel, dt_c) in [(1.0, 0.02, 0.02), (0.1, 0.002, 0.002)] {
        let mut rng = Stream::from_key(5);
        let y: Vec<f64> = (0..4001)
            .map(|k| {
                let s = truth.value(t0 + k as f64 * dt);
                let (i, q): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
                ((s + sigma * i).powi(2) + (sigma * q).powi(2)).sqrt()
            })
            .collect();
        let f = fit_pulse(&y, t0, dt, sigma).unwrap();
        assert!(
            (f.amplitude / truth.amplitude - 1.0).abs() < rel / 2.0,
            "{f:?}"
        );
        assert!((f.centre_s - truth.centre_s).abs() < dt_c, "{f:?}");
        assert!((f.width_s / truth.width_s - 1.0).abs() < rel, "{f:?}");
    }
    let f = truth;
    // Its crossings are the exact ones of the model.
    let (a, b) = f.crossings(0.5 * f.amplitude).unwrap();
    assert!((f.value(a) / f.amplitude - 0.5).abs() < 1e-12);
    assert!((f.value(b) / f.amplitude - 0.5).abs() < 1e-12);
    assert!(f.crossings(2.0 * f.amplitude).is_none());
    // Noise only: no pulse to fit, or no top.
    let flat: Vec<f64> = (0..4001).map(|k| 1.0 + 1e-3 * (k % 7) as f64).collect();
    assert!(fit_pulse(&flat[..40], t0, dt, 1.0).is_err());
}

#[test]
fn calibration_removes_the_peak_bias_and_is_reproducible() {
    // On the preset the threshold from the noisy maximum shortens every duration; the
    // calibrated times must not be (mean over the three channels of one pass within
    // a third of the σ of a duration), and the same data give the same calibration.
    let s = Scenario::paper();
    let p = simulate_scenario(&s, 4, 0).unwrap();
    let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
    let cfg = ChainConfig::from_scenario(&s);
    let off = s.offsets().unwrap();
    let a = process(ch, p.t0_s, p.dt_s, off, FilterKind::Wide, &cfg).unwrap();
    let b = process(ch, p.t0_s, p.dt_s, off, FilterKind::Wide, &cfg).unwrap();
    assert_eq!(a.calibration, b.calibration);
    let c = a.calibration.as_ref().unwrap();
    // Entries late and exits early before the correction: a positive bias on entries.
    for k in 0..3 {
        assert!(
            c.bias_s[2 * k] > 0.0 && c.bias_s[2 * k + 1] < 0.0,
            "{:?}",
            c.bias_s
        );
    }
    let err = |t: &[f64; 6]| -> f64 {
        (0..3)
            .map(|k| (t[2 * k + 1] - t[2 * k]) - p.truth.durations_s[k])
            .sum::<f64>()
            / 3.0
    };
    let st = a.sigmas_t_s.unwrap();
    let sd = (st[0] * st[0] + st[1] * st[1]).sqrt();
    assert!(
        err(&a.measured_times_s) < -sd,
        "{} {sd}",
        err(&a.measured_times_s)
    );
    assert!(err(&a.times_s).abs() < err(&a.measured_times_s).abs() / 3.0);
    // The covariance is symmetric positive definite, with the common term: the entry
    // and exit of a channel are anticorrelated (the level moves them apart together).
    for i in 0..6 {
        for j in 0..6 {
            assert_eq!(c.covariance_s2[i][j], c.covariance_s2[j][i]);
        }
    }
    assert!(radnav_core::linalg::ScaledCholesky::new(&c.covariance_s2, 1e-12).is_some());
    assert_eq!(a.track.method, "gls");
    assert!(a.track.sigma_v_f_mps.unwrap() > 0.0);
    // Too few replicas is refused, naming the field; raw has no calibration.
    let mut few = cfg;
    few.calibration_replicas = 3;
    let e = calibrate(ch, p.t0_s, p.dt_s, 1.0, FilterKind::Wide, &few).unwrap_err();
    assert!(e.to_string().contains("calibration_replicas"), "{e}");
    let r = process(ch, p.t0_s, p.dt_s, off, FilterKind::Raw, &cfg).unwrap();
    assert!(r.sigmas_t_s.is_none() && r.calibration.is_none());
    assert!(r.uncalibrated.unwrap().starts_with("uncalibrated"));
    assert!(r.track.sigma_v_f_mps.is_none());
}

#[test]
fn noise_sigma_estimate_is_unbiased_over_passes() {
    // One pass's estimate has a standard error near 1.5 %; the mean of 30 is good to
    // 0.3 %, so a 1.5 % bias (a selection that cuts the noise's tails) shows.
    let s = Scenario::paper();
    let sp = crate::pass::StraightPass::from_scenario(&s).unwrap();
    let n = 30;
    let mean = (0..n)
        .map(|i| {
            let p = sp.simulate(31, i, 0.5, 0.0, 0.0).unwrap();
            let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
            estimate_noise_sigma(ch).unwrap() / s.signal.noise_sigma
        })
        .sum::<f64>()
        / n as f64;
    assert!((mean - 1.0).abs() < 0.015, "mean σ̂/σ = {mean}");
}

#[test]
fn bad_inputs_are_errors() {
    let s = Scenario::paper();
    let cfg = ChainConfig::from_scenario(&s);
    let z = vec![0.0; 100];
    let off = s.offsets().unwrap();
    assert!(process([&z, &z, &z], 0.0, 0.01, off, FilterKind::Dual, &cfg).is_err());
    assert!("bogus".parse::<FilterKind>().is_err());
    assert_eq!(
        "narrow-rts".parse::<FilterKind>().unwrap(),
        FilterKind::NarrowRts
    );
}
