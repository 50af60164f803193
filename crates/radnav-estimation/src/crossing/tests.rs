use super::*;
use approx::assert_relative_eq;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;

fn opts(threshold: f64, method: Interpolation) -> CrossingOptions {
    CrossingOptions {
        threshold,
        hysteresis: 0.0,
        method,
        noise_sigma: 0.0,
    }
}

fn sample(f: impl Fn(f64) -> f64, t0: f64, h: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| f(t0 + k as f64 * h)).collect()
}

/// A Gaussian pulse exp(−t²/(2w²)) crosses 0.5 at ±w√(2 ln 2). The step method is off by
/// less than one sample, linear interpolation by less than its bound h²·max|p''|/(8|p'|),
/// and Lagrange of degree 3 and 5 do much better still.
#[test]
fn gaussian_pulse_crossings() {
    let w = 0.02;
    let h = 1e-3;
    let t0 = -0.1 + 0.000_37; // off-grid
    let s = sample(|t| (-0.5 * (t / w).powi(2)).exp(), t0, h, 200);
    let t_star = w * (2.0 * 2f64.ln()).sqrt();
    let err = |m: Interpolation| {
        let c = find_crossings(&s, t0, h, &opts(0.5, m)).unwrap();
        assert_eq!(c.len(), 2, "{m:?}");
        assert_eq!(c[0].direction, Direction::Rising);
        assert_eq!(c[1].direction, Direction::Falling);
        ((c[0].time_s + t_star).abs()).max((c[1].time_s - t_star).abs())
    };
    let e_step = err(Interpolation::Step);
    let e_lin = err(Interpolation::Linear);
    let e_l3 = err(Interpolation::Lagrange { degree: 3 });
    let e_l5 = err(Interpolation::Lagrange { degree: 5 });
    assert!(e_step <= h, "step {e_step}");
    // |p''| ≤ 1/w², |p'| at the crossing = t*/w² · 0.5.
    let slope = 0.5 * t_star / (w * w);
    let bound = h * h / (8.0 * w * w) / slope;
    assert!(e_lin < bound, "linear {e_lin} bound {bound}");
    assert!(e_l3 < e_lin / 50.0, "lagrange3 {e_l3} linear {e_lin}");
    assert!(e_l5 < e_l3, "lagrange5 {e_l5} lagrange3 {e_l3}");
}

/// A polynomial of degree n is reproduced exactly by the Lagrange interpolant of degree n,
/// so the crossing is its root to rounding; lower degrees are not exact.
#[test]
fn lagrange_is_exact_on_polynomials_of_its_degree() {
    // p(t) − c = (t − t*)(1 + (t − 1)²)·(1 + 0.1 t) — one real root t* in range, rising.
    let t_star = 2.345_678;
    let c = 0.7;
    let f = |t: f64| c + (t - t_star) * (1.0 + (t - 1.0).powi(2)) * (1.0 + 0.1 * t);
    let (t0, h) = (0.0, 0.25);
    let s = sample(f, t0, h, 30);
    let cr = find_crossings(&s, t0, h, &opts(c, Interpolation::Lagrange { degree: 4 })).unwrap();
    assert_eq!(cr.len(), 1);
    assert_relative_eq!(cr[0].time_s, t_star, epsilon = 1e-12);
    let cr3 = find_crossings(&s, t0, h, &opts(c, Interpolation::Lagrange { degree: 3 })).unwrap();
    assert!((cr3[0].time_s - t_star).abs() > 1e-6);
    // Degree 2 on a parabola, near the start of the signal (window shifted inward).
    let g = |t: f64| 0.3 + (t - 0.11) * (t + 2.0);
    let s = sample(g, 0.0, 0.1, 10);
    let cr = find_crossings(
        &s,
        0.0,
        0.1,
        &opts(0.3, Interpolation::Lagrange { degree: 2 }),
    )
    .unwrap();
    assert_eq!(cr.len(), 1);
    assert_relative_eq!(cr[0].time_s, 0.11, epsilon = 1e-13);
    // …and near the end (a falling edge at t = 0.87 of 10 samples up to 0.9).
    let g = |t: f64| 0.3 - (t - 0.87) * (t + 1.0);
    let s = sample(g, 0.0, 0.1, 10);
    let cr = find_crossings(
        &s,
        0.0,
        0.1,
        &opts(0.3, Interpolation::Lagrange { degree: 3 }),
    )
    .unwrap();
    assert_eq!(cr.len(), 1);
    assert_eq!(cr[0].direction, Direction::Falling);
    assert_relative_eq!(cr[0].time_s, 0.87, epsilon = 1e-13);
}

#[test]
fn lagrange_degree_one_is_linear() {
    let s = sample(|t| (3.0 * t).sin(), 0.0, 0.07, 100);
    let a = find_crossings(&s, 0.0, 0.07, &opts(0.3, Interpolation::Linear)).unwrap();
    let b = find_crossings(
        &s,
        0.0,
        0.07,
        &opts(0.3, Interpolation::Lagrange { degree: 1 }),
    )
    .unwrap();
    assert_eq!(a.len(), b.len());
    assert!(a.len() > 2);
    for (x, y) in a.iter().zip(&b) {
        assert_relative_eq!(x.time_s, y.time_s, epsilon = 1e-14);
        assert_relative_eq!(x.variance_s2, y.variance_s2, max_relative = 1e-12);
    }
}

/// Step: the first sample on the far side.
#[test]
fn step_holds_the_sample() {
    let s = [0.0, 0.2, 0.6, 1.0, 0.6, 0.2];
    let c = find_crossings(&s, 10.0, 0.5, &opts(0.5, Interpolation::Step)).unwrap();
    assert_eq!(c.len(), 2);
    assert_eq!((c[0].time_s, c[0].index), (11.0, 1));
    assert_eq!((c[1].time_s, c[1].index), (12.5, 4));
    // A sample exactly at the threshold counts as at-or-above.
    let s = [0.0, 0.5, 1.0];
    let c = find_crossings(&s, 0.0, 1.0, &opts(0.5, Interpolation::Linear)).unwrap();
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].time_s, 1.0);
}

/// Chatter around the threshold: every crossing without hysteresis, one per edge with it,
/// placed at the last crossing of the threshold before the confirming sample.
#[test]
fn hysteresis_suppresses_multiple_crossings() {
    // A slow ramp up and down with ±0.05 alternating chatter.
    let n = 200;
    let s: Vec<f64> = (0..n)
        .map(|k| {
            let base = 1.0 - ((k as f64 - 100.0) / 100.0).abs();
            base + if k % 2 == 0 { 0.05 } else { -0.05 }
        })
        .collect();
    let plain = find_crossings(&s, 0.0, 1.0, &opts(0.5, Interpolation::Linear)).unwrap();
    assert!(plain.len() > 2, "{}", plain.len());
    let hyst = CrossingOptions {
        hysteresis: 0.1,
        ..opts(0.5, Interpolation::Linear)
    };
    let c = find_crossings(&s, 0.0, 1.0, &hyst).unwrap();
    assert_eq!(c.len(), 2);
    assert_eq!(c[0].direction, Direction::Rising);
    assert_eq!(c[1].direction, Direction::Falling);
    // The last plain rising crossing before the rise was confirmed, and likewise falling.
    let last_rising = plain
        .iter()
        .rfind(|x| x.direction == Direction::Rising && x.time_s < 100.0)
        .unwrap();
    let last_falling = plain
        .iter()
        .rfind(|x| x.direction == Direction::Falling)
        .unwrap();
    assert_eq!(c[0].time_s, last_rising.time_s);
    assert_eq!(c[1].time_s, last_falling.time_s);
    // The clean ramp crosses at t = 50 and 150; the chatter (±0.05 on a slope of 0.01 per
    // sample) spreads crossings over ±5 samples. Both edges are placed late alike, so the
    // duration is much closer to 100 than either edge is to its clean time.
    assert!((c[0].time_s - 50.0).abs() < 5.0 && (c[1].time_s - 150.0).abs() < 5.0);
    assert!((c[1].time_s - c[0].time_s - 100.0).abs() < 1.5, "{c:?}");
    let ps = pulses(&c);
    assert_eq!(ps.len(), 1);
    assert_eq!(
        longest_pulse(&plain).map(|p| p.0.direction),
        Some(Direction::Rising)
    );
}

/// The variance formula against Monte Carlo: noise σ on a ramp crossing mid-interval,
/// 4000 draws; the sample variance of the crossing time agrees within 10 %.
#[test]
fn variance_matches_monte_carlo() {
    let (h, slope, sigma) = (0.01, 40.0, 0.002);
    let t_star = 0.123_4;
    let clean = sample(|t| slope * (t - t_star), 0.0, h, 30);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let noise = Normal::new(0.0, sigma).unwrap();
    for method in [Interpolation::Linear, Interpolation::Lagrange { degree: 3 }] {
        let o = CrossingOptions {
            noise_sigma: sigma,
            ..opts(0.0, method)
        };
        let predicted = find_crossings(&clean, 0.0, h, &o).unwrap()[0].variance_s2;
        let times: Vec<f64> = (0..4000)
            .map(|_| {
                let s: Vec<f64> = clean.iter().map(|v| v + noise.sample(&mut rng)).collect();
                let c = find_crossings(&s, 0.0, h, &o).unwrap();
                assert_eq!(c.len(), 1);
                c[0].time_s
            })
            .collect();
        let mean = times.iter().sum::<f64>() / times.len() as f64;
        let var = times.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / (times.len() - 1) as f64;
        assert!(
            (var / predicted - 1.0).abs() < 0.1,
            "{method:?}: MC {var} predicted {predicted}"
        );
        assert!((mean - t_star).abs() < 4.0 * (predicted / 4000.0).sqrt());
    }
}

#[test]
fn threshold_helper_and_bad_inputs() {
    let a = [0.1, 3.0, 0.2];
    let b = [0.0, 1.0];
    assert_relative_eq!(threshold_from_peak(&[&a, &b], 0.1).unwrap(), 0.3);
    assert!(threshold_from_peak(&[&a], 0.0).is_err());
    assert!(threshold_from_peak(&[&a], 1.5).is_err());
    assert!(threshold_from_peak(&[], 0.5).is_err());
    assert!(threshold_from_peak(&[&[-1.0, -2.0]], 0.5).is_err());
    let e = threshold_from_peak(&[&a, &[1.0, f64::NAN]], 0.5).unwrap_err();
    assert!(e.to_string().contains("channel 2 sample 1"), "{e}");

    let s = [0.0, 1.0, 0.0];
    let o = opts(0.5, Interpolation::Linear);
    assert!(find_crossings(&s, 0.0, 0.0, &o).is_err());
    assert!(find_crossings(&s, f64::NAN, 1.0, &o).is_err());
    assert!(find_crossings(&[0.0], 0.0, 1.0, &o).is_err());
    assert!(find_crossings(&s, 0.0, 1.0, &opts(f64::NAN, Interpolation::Linear)).is_err());
    assert!(find_crossings(
        &s,
        0.0,
        1.0,
        &CrossingOptions {
            hysteresis: -1.0,
            ..o
        }
    )
    .is_err());
    assert!(find_crossings(
        &s,
        0.0,
        1.0,
        &CrossingOptions {
            noise_sigma: -1.0,
            ..o
        }
    )
    .is_err());
    assert!(find_crossings(
        &s,
        0.0,
        1.0,
        &opts(0.5, Interpolation::Lagrange { degree: 0 })
    )
    .is_err());
    assert!(find_crossings(
        &s,
        0.0,
        1.0,
        &opts(0.5, Interpolation::Lagrange { degree: 11 })
    )
    .is_err());
    let e = find_crossings(
        &s,
        0.0,
        1.0,
        &opts(0.5, Interpolation::Lagrange { degree: 3 }),
    )
    .unwrap_err();
    assert!(e.to_string().contains("needs at least 4"), "{e}");
    let e = find_crossings(&[0.0, f64::INFINITY, 0.0], 0.0, 1.0, &o).unwrap_err();
    assert!(e.to_string().contains("sample 1"), "{e}");
}

proptest! {
    /// Round trip: a straight line sampled on any grid crosses c at (c − a)/b, and the
    /// linear and Lagrange methods (which reproduce lines exactly) return it.
    #[test]
    fn line_crossing_round_trip(
        a in -10.0f64..10.0,
        b in prop_oneof![-50.0f64..-0.1, 0.1f64..50.0],
        t0 in -5.0f64..5.0,
        h in 1e-3f64..0.5,
        frac in 0.05f64..0.95,
        degree in 1usize..6,
    ) {
        let n = 40;
        let t_star = t0 + (n as f64 / 2.0 + frac) * h;
        let c = a + b * t_star;
        let s = sample(|t| a + b * t, t0, h, n);
        for m in [Interpolation::Linear, Interpolation::Lagrange { degree }] {
            let cr = find_crossings(&s, t0, h, &opts(c, m)).unwrap();
            prop_assert_eq!(cr.len(), 1);
            prop_assert!((cr[0].time_s - t_star).abs() < 1e-9 * (1.0 + t_star.abs()), "{:?} {} {}", m, cr[0].time_s, t_star);
            prop_assert_eq!(cr[0].direction, if b > 0.0 { Direction::Rising } else { Direction::Falling });
            prop_assert!((cr[0].slope_per_s - b).abs() < 1e-6 * b.abs().max(1.0));
        }
    }
}
