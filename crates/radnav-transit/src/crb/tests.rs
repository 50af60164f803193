use super::ml::bessel_i_log0_ratio;
use super::model::CHANNELS;
use super::*;
use crate::chain::{process, ChainConfig, FilterKind};
use crate::echo::{bessel_j1, BeamPattern, EchoModel, Illumination};

fn paper() -> (Scenario, StraightPass) {
    let s = Scenario::paper();
    let p = StraightPass::from_scenario(&s).unwrap();
    (s, p)
}

/// The paper pass with an Airy receive pattern and a Gaussian transmit pattern (both
/// derivative branches, and the illumination term).
fn airy_lit() -> StraightPass {
    let (_, mut p) = paper();
    let w = 1f64.to_radians();
    p.echo = EchoModel::new(
        BeamPattern::airy(w).unwrap(),
        Illumination::Pattern(BeamPattern::gaussian(2.0 * w).unwrap()),
        14.0,
        1.0,
    )
    .unwrap();
    p
}

/// θ = (X0, Y0, l, m, A, w) written into a copy of the pass.
fn with_params(p: &StraightPass, th: &[f64]) -> StraightPass {
    let mut q = *p;
    q.point_m = [th[0], th[1]];
    q.velocity_mps = [th[2], th[3]];
    q.echo.amplitude = th[4];
    q.echo.receive = match p.echo.receive {
        BeamPattern::Gaussian { .. } => BeamPattern::gaussian(th[5]).unwrap(),
        BeamPattern::Airy { .. } => BeamPattern::airy(th[5]).unwrap(),
    };
    q
}

const WIDTH: CrbOptions = CrbOptions {
    amplitudes: Amplitudes::Common,
    estimate_beam_width: true,
};

fn steps(th: &[f64]) -> Vec<f64> {
    // 1 m, 1 mm/s-ish, 1e-5 relative of the amplitude and width.
    vec![1.0, 1.0, 0.01, 0.01, 1e-5 * th[4], 1e-6 * th[5]]
}

#[test]
fn bessel_functions_match_tabulated_values() {
    // Abramowitz & Stegun table 9.1; J₂ = 2J₁/x − J₀.
    for (n, x, v) in [
        (0, 1.0, 0.765_197_686_557_966_6),
        (2, 1.0, 0.114_903_484_931_900_5),
        (0, 5.0, -0.177_596_771_314_338_3),
        (0, 15.0, -0.014_224_472_826_780_77),
        (2, 15.0, 0.041_571_677_975_253_06),
    ] {
        assert!(
            (bessel_j(n, x) - v).abs() < 1e-9,
            "J{n}({x}) = {}",
            bessel_j(n, x)
        );
    }
    // echo's J₁ truncates the asymptotic series after four terms (≈1e-8 at x = 12).
    for (x, tol) in [
        (0.3, 1e-12),
        (2.0, 1e-12),
        (7.0, 1e-12),
        (11.9, 1e-12),
        (12.1, 3e-8),
        (20.0, 1e-9),
        (-3.0, 1e-12),
    ] {
        assert!(
            (bessel_j(1, x) - bessel_j1(x)).abs() < tol,
            "{x}: {}",
            bessel_j(1, x) - bessel_j1(x)
        );
    }
    // I₀(1) = 1.2660658777520082, I₁(1) = 0.5651591039924851.
    let (l0, r) = bessel_i_log0_ratio(1.0);
    assert!((l0 - 1.266_065_877_752_008_2f64.ln()).abs() < 1e-13);
    assert!((r - 0.565_159_103_992_485_1 / 1.266_065_877_752_008_2).abs() < 1e-13);
    // The two branches meet at 50.
    let (a, b) = (bessel_i_log0_ratio(50.0), bessel_i_log0_ratio(50.000_001));
    assert!(
        (a.0 - b.0).abs() < 1e-5 && (a.1 - b.1).abs() < 1e-9,
        "{a:?} {b:?}"
    );
}

#[test]
fn model_is_the_simulated_signal_and_its_truth() {
    for p in [paper().1, airy_lit()] {
        let m = SignalModel::new(&p, WIDTH);
        let th = m.truth();
        let mut g = vec![0.0; th.len()];
        for ch in 0..3 {
            for t in [-3.1, -0.7, 0.0, 0.4, 2.9] {
                let (s, _) = m.eval(ch, t, &th, &mut g);
                let want = p.noise_free(CHANNELS[ch], t);
                assert!((s - want).abs() < 1e-12 * p.echo.amplitude, "{s} {want}");
            }
        }
        let (peak, _, _) = m.peak(&th);
        assert!((peak - p.peak()).abs() < 1e-9 * peak);
        let times = m.times(&th, 0.5).unwrap();
        let want = p.noise_free_times(0.5 * p.peak()).unwrap();
        for k in 0..6 {
            assert!((times[k] - want[k]).abs() < 1e-9, "{k}");
        }
        let (r, _) = m.radius(&th, 0.5).unwrap();
        assert!((r - p.radius_at(0.5 * p.peak())).abs() < 1e-6, "{r}");
    }
}

/// ∇s and I(θ) against central differences of the simulation's own noise-free
/// signal (`StraightPass::noise_free` with θ written into the pass).
#[test]
fn fisher_information_matches_finite_differences() {
    for p in [paper().1, airy_lit()] {
        let m = SignalModel::new(&p, WIDTH);
        let th = m.truth();
        let n = th.len();
        let h = steps(&th);
        let info = m.fisher(&th);
        let mut num = DMatrix::<f64>::zeros(n, n);
        let mut g = vec![0.0; n];
        for ch in 0..3 {
            for k in 0..p.samples {
                let t = p.time_s(k);
                let fd: Vec<f64> = (0..n)
                    .map(|a| {
                        let (mut hi, mut lo) = (th.clone(), th.clone());
                        hi[a] += h[a];
                        lo[a] -= h[a];
                        (with_params(&p, &hi).noise_free(CHANNELS[ch], t)
                            - with_params(&p, &lo).noise_free(CHANNELS[ch], t))
                            / (2.0 * h[a])
                    })
                    .collect();
                if k % 97 == 0 {
                    let (_, sdot) = m.eval(ch, t, &th, &mut g);
                    let dt = 1e-4;
                    let fdt = (p.noise_free(CHANNELS[ch], t + dt)
                        - p.noise_free(CHANNELS[ch], t - dt))
                        / (2.0 * dt);
                    assert!((sdot - fdt).abs() < 1e-6 * p.echo.amplitude, "{sdot} {fdt}");
                }
                for a in 0..n {
                    for b in 0..n {
                        num[(a, b)] += fd[a] * fd[b];
                    }
                }
            }
        }
        num /= p.echo.noise_sigma.powi(2);
        for a in 0..n {
            for b in 0..n {
                let scale = (info[(a, a)] * info[(b, b)]).sqrt();
                assert!(
                    (info[(a, b)] - num[(a, b)]).abs() < 1e-6 * scale,
                    "I[{a}][{b}] = {} vs {}",
                    info[(a, b)],
                    num[(a, b)]
                );
            }
        }
    }
}

#[test]
fn crossing_time_and_radius_gradients_match_finite_differences() {
    for opts in [
        WIDTH,
        CrbOptions {
            amplitudes: Amplitudes::PerChannel,
            estimate_beam_width: false,
        },
    ] {
        for p in [paper().1, airy_lit()] {
            let m = SignalModel::new(&p, opts);
            let th = m.truth();
            let (_, jac) = m.times_gradient(&th, 0.5).unwrap();
            let (_, rg) = m.radius(&th, 0.5).unwrap();
            for a in 0..th.len() {
                let h = if a < 4 {
                    [1.0, 1.0, 0.01, 0.01][a]
                } else {
                    1e-6 * th[a].abs()
                };
                let (mut hi, mut lo) = (th.clone(), th.clone());
                hi[a] += h;
                lo[a] -= h;
                let (t1, t0) = (m.times(&hi, 0.5).unwrap(), m.times(&lo, 0.5).unwrap());
                for k in 0..6 {
                    let fd = (t1[k] - t0[k]) / (2.0 * h);
                    let tol = 1e-5 * jac.row(k).amax() + 1e-9;
                    assert!(
                        (jac[(k, a)] - fd).abs() < tol,
                        "t{k}/θ{a}: {} vs {fd}",
                        jac[(k, a)]
                    );
                }
                let fd =
                    (m.radius(&hi, 0.5).unwrap().0 - m.radius(&lo, 0.5).unwrap().0) / (2.0 * h);
                let tol = 1e-5 * rg.iter().fold(0.0f64, |x, v| x.max(v.abs())) + 1e-9;
                assert!((rg[a] - fd).abs() < tol, "R/θ{a}: {} vs {fd}", rg[a]);
            }
        }
    }
}

#[test]
fn efficiency_by_hand_and_in_the_monte_carlo() {
    let (s, _) = paper();
    let b = scenario_bound(&s).unwrap();
    let mut acc = EfficiencyAcc::default();
    // Times 2σ on one pass, 0 on the other: √(24σ²/12)/σ = √2; V_f 3σ and σ: √5;
    // μ ±σ: 1; R exact: 0.
    acc.push(
        &[2.0 * b.times_sigma_rms_s; 6],
        3.0 * b.sigma_v_f_mps,
        -b.sigma_mu_deg,
        0.0,
    );
    acc.push(&[0.0; 6], b.sigma_v_f_mps, b.sigma_mu_deg, 0.0);
    let e = acc.stats(Some(&b));
    assert_eq!(e.n, 2);
    assert!((e.times.unwrap() - 2f64.sqrt()).abs() < 1e-12);
    assert!((e.v_f.unwrap() - 5f64.sqrt()).abs() < 1e-12);
    assert!((e.mu.unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(e.r, Some(0.0));
    let none = acc.stats(None);
    assert_eq!((none.n, none.times, none.v_f), (2, None, None));
    assert_eq!(EfficiencyAcc::default().stats(Some(&b)).times, None);
    // The Monte Carlo carries the scenario's bound and each filter's ratios.
    let params = crate::montecarlo::MonteCarloParams::from_scenario(&s).unwrap();
    let sum = crate::montecarlo::run(
        &params,
        2,
        3,
        &[crate::chain::FilterKind::NarrowRts],
        |_| {},
    )
    .unwrap();
    assert_eq!(sum.crb.as_ref(), Some(&b));
    assert_eq!(sum.crb_error, None);
    let f = &sum.filters["narrow-rts"];
    assert_eq!(f.efficiency.n, 2);
    for v in [
        f.efficiency.times,
        f.efficiency.v_f,
        f.efficiency.mu,
        f.efficiency.r,
    ] {
        assert!(
            v.is_some_and(|v| v.is_finite() && v > 0.0),
            "{:?}",
            f.efficiency
        );
    }
    // V_f's ratio is its relative RMS error over the relative bound.
    let want = f.v_f_rel_err_rms * b.v_f_mps / b.sigma_v_f_mps;
    assert!((f.efficiency.v_f.unwrap() - want).abs() < 1e-9 * want);
}

#[test]
fn threshold_curve_is_the_bound_of_the_widened_scenario() {
    let (s, _) = paper();
    let c = threshold_curve(&s, &[0.5, 0.3, 0.95]);
    assert_eq!(c[0].1.as_ref().unwrap(), &scenario_bound(&s).unwrap());
    let w = crate::analysis::with_window_for(&s, 0.3).unwrap();
    assert!(w.pass.t_end_s > s.pass.t_end_s);
    assert_eq!(c[1].1.as_ref().unwrap(), &scenario_bound(&w).unwrap());
    // At 0.95 the contour no longer reaches the track on some channel.
    assert!(c[2].1.is_err());
}

#[test]
fn bad_inputs_are_errors_naming_them() {
    let (_, p) = paper();
    let opts = CrbOptions::default();
    let th = SignalModel::new(&p, opts).truth();
    let ch = vec![0.0; p.samples];
    let short = vec![0.0; p.samples - 1];
    let e = ml_fit(&p, [&ch, &short, &ch], 0.5, opts, &th).unwrap_err();
    assert!(e.to_string().contains("channel 2"), "{e}");
    let e = ml_fit(&p, [&ch, &ch, &ch], 0.5, opts, &th[..4]).unwrap_err();
    assert!(e.to_string().contains("expected 5 parameters"), "{e}");
    let e = pass_bound(&p, 0.0, opts).unwrap_err();
    assert!(e.to_string().contains("threshold"), "{e}");
    // A window that misses the pulses: no crossing, an error naming the channel.
    let mut q = p;
    q.t_start_s = 10.0;
    let e = pass_bound(&q, 0.5, opts).unwrap_err();
    assert!(e.to_string().contains("channel"), "{e}");
}

fn sigmas(b: &PassBound) -> Vec<f64> {
    let mut v = b.times_sigma_s.to_vec();
    v.extend([b.sigma_v_f_mps, b.sigma_mu_deg, b.sigma_r_m]);
    v.extend(b.durations_rel_sigma);
    v.push(b.sigma_y0_at_x0_m);
    v
}

#[test]
fn bound_scales_as_sigma_and_as_one_over_root_sample_rate() {
    let (s, p) = paper();
    let th = s.processing.threshold;
    let base = sigmas(&pass_bound(&p, th, CrbOptions::default()).unwrap());
    assert!(base.iter().all(|v| v.is_finite() && *v > 0.0), "{base:?}");
    // Twice the noise at the same amplitude: every σ doubles (exactly: I ∝ 1/σ²).
    let mut q = p;
    q.echo.noise_sigma *= 2.0;
    let b2 = sigmas(&pass_bound(&q, th, CrbOptions::default()).unwrap());
    for (a, b) in base.iter().zip(&b2) {
        assert!((b / a - 2.0).abs() < 1e-9, "{a} {b}");
    }
    // Four times the sample rate over the same window: half the σ (dense sampling,
    // the sum becomes f_s × an integral).
    let mut q = p;
    q.dt_s = p.dt_s / 4.0;
    q.samples = (p.samples - 1) * 4 + 1;
    let b4 = sigmas(&pass_bound(&q, th, CrbOptions::default()).unwrap());
    for (a, b) in base.iter().zip(&b4) {
        assert!((b / a - 0.5).abs() < 0.005, "{a} {b}");
    }
    // More unknowns never lower the bound.
    for opts in [
        WIDTH,
        CrbOptions {
            amplitudes: Amplitudes::PerChannel,
            estimate_beam_width: true,
        },
    ] {
        let b = sigmas(&pass_bound(&p, th, opts).unwrap());
        for (a, b) in base.iter().zip(&b) {
            assert!(*b >= a * (1.0 - 1e-9), "{opts:?}: {a} {b}");
        }
    }
    assert!(pass_bound(&p, 1.0, CrbOptions::default()).is_err());
}

/// Start of the ML fit from a product filter's track (narrow-rts): the track at
/// t = 0 and the amplitude from the filtered peak over the start's geometric peak.
fn start_from_chain(model: &SignalModel, ch: [&[f64]; 3], s: &Scenario) -> Vec<f64> {
    let p = model.pass;
    let cfg = ChainConfig::from_scenario(s);
    let out = process(
        ch,
        p.t_start_s,
        p.dt_s,
        p.offsets,
        FilterKind::NarrowRts,
        &cfg,
    )
    .unwrap();
    let tr = out.track;
    let mut th = vec![
        tr.x0_m - tr.l_mps * tr.t0_s,
        tr.y0_m - tr.m_mps * tr.t0_s,
        tr.l_mps,
        tr.m_mps,
        1.0,
    ];
    th[4] = out.peak / model.peak(&th).0;
    th
}

/// The ML fit's RMS errors over 200 passes at SNR 140 (ten times `paper`'s) against
/// the bound: within 15 % for each crossing time, V_f, μ and R. The tolerance is
/// statistical: a sample RMS of N Gaussian errors has a relative standard error of
/// 1/√(2N) = 5 % at N = 200, so 15 % is three standard errors; the ML's own excess
/// at this SNR (the Rician envelope's information loss, second-order bias) is far
/// smaller. An estimator 20 % worse than the bound, or a bound 20 % off, fails it.
/// Per quantity (t_A … t_F, V_f, μ, R): (name, RMS error, mean error, bound σ) of the
/// ML fit over `n` passes of `paper` at `snr_factor` × its SNR, seed `seed`.
fn ml_errors(snr_factor: f64, n: u64, seed: u64) -> Vec<(String, f64, f64, f64)> {
    let mut s = Scenario::paper();
    s.signal.snr *= snr_factor;
    let p = StraightPass::from_scenario(&s).unwrap();
    let f = s.processing.threshold;
    let opts = CrbOptions::default();
    let b = pass_bound(&p, f, opts).unwrap();
    let model = SignalModel::new(&p, opts);
    let (mut t2, mut t1) = ([0.0; 6], [0.0; 6]);
    let (mut y2, mut y1) = ([0.0; 3], [0.0; 3]);
    for i in 0..n {
        let sim = p.simulate(seed, i, f, 0.0, 0.0).unwrap();
        let ch = [
            &sim.channels[0][..],
            &sim.channels[1][..],
            &sim.channels[2][..],
        ];
        let start = start_from_chain(&model, ch, &s);
        let fit = ml_fit(&p, ch, f, opts, &start).unwrap();
        let tr = &sim.truth;
        for k in 0..6 {
            let e = fit.times_s[k] - tr.times_s[k];
            t2[k] += e * e;
            t1[k] += e;
        }
        let e = [
            fit.v_f_mps - tr.v_f_mps,
            crate::montecarlo::wrap_deg(fit.mu_deg - tr.mu_deg),
            fit.r_m - tr.r_m,
        ];
        for j in 0..3 {
            y2[j] += e[j] * e[j];
            y1[j] += e[j];
        }
    }
    let nf = n as f64;
    let mut out: Vec<(String, f64, f64, f64)> = (0..6)
        .map(|k| {
            (
                format!("t_{}", crate::geometry::letter(k)),
                (t2[k] / nf).sqrt(),
                t1[k] / nf,
                b.times_sigma_s[k],
            )
        })
        .collect();
    for (j, (name, sigma)) in [
        ("V_f", b.sigma_v_f_mps),
        ("mu", b.sigma_mu_deg),
        ("R", b.sigma_r_m),
    ]
    .into_iter()
    .enumerate()
    {
        out.push((name.to_string(), (y2[j] / nf).sqrt(), y1[j] / nf, sigma));
    }
    out
}

/// The ML fit's RMS errors over 200 passes at SNR 140 (ten times `paper`'s) against
/// the bound: within 15 % for each crossing time, V_f, μ and R, and each mean error
/// within three standard errors of zero. The tolerance is statistical: a sample RMS of
/// N Gaussian errors has a relative standard error of 1/√(2N) = 5 % at N = 200, so
/// 15 % is three standard errors; the ML's own excess at this SNR (the Rician
/// envelope's information loss, second-order bias) is far smaller. An estimator 20 %
/// worse than the bound, or a bound 20 % off, fails it.
#[test]
fn ml_fit_attains_the_bound_at_high_snr() {
    let n = 200;
    let mut ok = true;
    let mut report = Vec::new();
    let errors = ml_errors(10.0, n, 41);
    for (name, rms, mean, sigma) in &errors {
        report.push(format!(
            "{name}: RMS/CRB {:.3}, mean/CRB {:+.3}",
            rms / sigma,
            mean / sigma
        ));
        ok &= (rms / sigma - 1.0).abs() <= 0.15 && mean.abs() <= 3.0 * rms / (n as f64).sqrt();
    }
    eprintln!("{}", report.join("\n"));
    assert!(ok, "{}", report.join("; "));
    // The criterion discriminates: against the bound of a model with the beam width
    // unknown (V_f's 2.8× larger) the same errors are far outside it.
    let mut s = Scenario::paper();
    s.signal.snr *= 10.0;
    let p = StraightPass::from_scenario(&s).unwrap();
    let wide = CrbOptions {
        amplitudes: Amplitudes::Common,
        estimate_beam_width: true,
    };
    let loose = pass_bound(&p, s.processing.threshold, wide).unwrap();
    let v_f_rms = errors.iter().find(|e| e.0 == "V_f").unwrap().1;
    let r = v_f_rms / loose.sigma_v_f_mps;
    assert!(r < 0.5, "{r}");
}
