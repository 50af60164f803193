use super::*;

fn paper() -> Scenario {
    Scenario::paper()
}

#[test]
fn beamwidth_matches_the_formula_and_the_measured_geometry() {
    let rows = beamwidth(&[0.25, 1.0, 2.0, 5.0, 10.0]).unwrap();
    for r in &rows {
        let q = r.beam_width_deg.to_radians();
        let t = (q / 2.0).tan();
        assert!(r.e_t < 0.0);
        assert!((r.e_t - (q / 2.0 - t) / t).abs() < 1e-15);
        // |E_t| ≈ Q²/12 (next term Q⁴/720 relative Q²/60).
        assert!((r.e_t / r.e_t_leading - 1.0).abs() < q * q / 40.0, "{r:?}");
        // The measured motion gives the same number (the two agree exactly in theory).
        assert!(
            (r.e_t_measured - r.e_t).abs() < 1e-4 * r.e_t.abs(),
            "{} deg: measured {} formula {}",
            r.beam_width_deg,
            r.e_t_measured,
            r.e_t
        );
    }
    let two = &rows[2];
    assert!((two.e_t.abs() - 1.0e-4).abs() < 0.02e-4, "{}", two.e_t);
    assert!(beamwidth(&[0.0]).is_err());
    assert!(beamwidth(&[f64::NAN]).is_err());
}

#[test]
fn sensitivity_mc_agrees_with_linear_and_doubling_helps() {
    let deltas = [0.0, 0.001, 0.005, 0.01];
    let rows = sensitivity(&paper(), &deltas, 2000, 3).unwrap();
    assert_eq!(rows.len(), 2 * 2 * deltas.len());
    let get = |sp: &str, m: &str, d: f64| {
        rows.iter()
            .find(|r| r.spacing == sp && r.method == m && r.timing_rel_err == d)
            .unwrap()
    };
    for sp in ["base", "doubled"] {
        let z = get(sp, "mc", 0.0);
        assert!(z.v_f_rel_err < 1e-12 && z.r_rel_err < 1e-12, "{z:?}");
        // Small errors: Monte Carlo RMS within 10 % of the Jacobian σ (2000 draws: the
        // RMS has a relative standard error of about 1.6 %).
        let (mc, lin) = (get(sp, "mc", 0.001), get(sp, "linear", 0.001));
        assert_eq!(mc.failures, 0);
        for (a, b, what) in [
            (mc.v_f_rel_err, lin.v_f_rel_err, "V_f"),
            (mc.mu_err_deg, lin.mu_err_deg, "mu"),
            (mc.r_rel_err, lin.r_rel_err, "R"),
            (mc.cross_err_m, lin.cross_err_m, "Y0"),
        ] {
            assert!((a / b - 1.0).abs() < 0.1, "{sp} {what}: mc {a} linear {b}");
        }
        // Linear in δ up to 1 %: the MC RMS at 1 % is ten times that at 0.1 % within 10 %.
        let (hi, lo) = (get(sp, "mc", 0.01), get(sp, "mc", 0.001));
        for (a, b, what) in [
            (hi.v_f_rel_err, lo.v_f_rel_err, "V_f"),
            (hi.mu_err_deg, lo.mu_err_deg, "mu"),
            (hi.r_rel_err, lo.r_rel_err, "R"),
        ] {
            assert!((a / b / 10.0 - 1.0).abs() < 0.1, "{sp} {what}: {a} vs {b}");
        }
    }
    // Doubling the spacing lowers every error (seed 001 Fig. 1).
    for d in [0.001, 0.005, 0.01] {
        for m in ["mc", "linear"] {
            let (b, w) = (get("base", m, d), get("doubled", m, d));
            assert!(w.v_f_rel_err < b.v_f_rel_err, "{m} {d}");
            assert!(w.mu_err_deg < b.mu_err_deg, "{m} {d}");
            assert!(w.r_rel_err < b.r_rel_err, "{m} {d}");
        }
    }
    assert!(sensitivity(&paper(), &[-0.1], 10, 1).is_err());
    assert!(sensitivity(&paper(), &[0.01], 0, 1).is_err());
}

#[test]
fn window_is_widened_for_low_thresholds_and_misses_are_errors() {
    let s = paper();
    let w = with_window_for(&s, 0.1).unwrap();
    assert!(w.pass.t_end_s - w.pass.t_start_s > s.pass.t_end_s - s.pass.t_start_s);
    let p = StraightPass::from_scenario(&w).unwrap();
    assert!(p.noise_free_times(0.1 * p.peak()).is_ok());
    // The preset's track passes 6.0 km from channel 2's centre; at 0.9 R is 4.8 km.
    let e = with_window_for(&s, 0.9).unwrap_err().to_string();
    assert!(
        e.contains("threshold 0.9") && e.contains("channel 2"),
        "{e}"
    );
    assert!(with_window_for(&s, 1.5).is_err());
}

#[test]
fn threshold_study_recovers_a_noise_free_pass() {
    // Independent check of the plumbing: at a huge SNR the chain returns the truth.
    let mut s = paper();
    s.signal.snr = 1.0e6;
    let rows = threshold(&s, &[0.2, 0.5, 0.8], 1, 1, FilterKind::Raw).unwrap();
    for r in &rows {
        assert_eq!((r.passes, r.failures), (1, 0), "{r:?}");
        assert!(r.v_f_rel_err < 2e-3 && r.r_rel_err < 2e-3, "{r:?}");
        assert!(r.y0_err_m < 20.0, "{r:?}");
        assert!((r.y0_true_m - 1000.0).abs() < 1e-9);
    }
    // R grows as the threshold falls.
    assert!(rows[0].r_true_m > rows[1].r_true_m && rows[1].r_true_m > rows[2].r_true_m);
}

#[test]
fn threshold_and_filter_studies_on_noisy_passes() {
    let s = paper();
    let rows = threshold(&s, &[0.5], 3, 1, FilterKind::Dual).unwrap();
    assert_eq!(rows[0].passes + rows[0].failures, 3);
    assert!(rows[0].v_f_rel_err.is_finite() && rows[0].v_f_rel_err < 0.2);
    let f = filters(&s, &[0.1, 0.7], 2, 1).unwrap();
    assert_eq!(f.len(), 10);
    for r in &f {
        assert_eq!(r.passes + r.failures, 2);
        assert_eq!(r.seed_value.is_some(), r.filter != "imm");
        assert!((r.snr_db - 20.0 * 14f64.log10()).abs() < 1e-12);
    }
    assert_eq!(seed_filter_value(0.7, "dual"), Some(0.0001));
    assert_eq!(seed_filter_value(0.5, "dual"), None);
}

#[test]
fn interpolation_step_matches_its_closed_form_and_linear_wins() {
    // Step: t = t_{k+1} on both edges with one sampling phase, so the duration error is
    // −c·h or (1 − c)·h with c = frac(T/h): mean 0, variance c(1 − c)h².
    let s = paper();
    let n = [10.0, 20.0];
    let rows = interpolation(&s, &n, 1500, 2, false).unwrap();
    let sc = with_window_for(&s, 0.5).unwrap();
    let sp = StraightPass::from_scenario(&sc).unwrap();
    let t = sp.noise_free_times(0.5 * sp.peak()).unwrap();
    let d = [t[1] - t[0], t[3] - t[2], t[5] - t[4]];
    let tm = d.iter().sum::<f64>() / 3.0;
    for &ni in &n {
        let h = tm / ni;
        let want = (d
            .iter()
            .map(|&di| {
                let c = (di / h).fract();
                c * (1.0 - c) * h * h / (di * di)
            })
            .sum::<f64>()
            / 3.0)
            .sqrt();
        let get = |m: &str| {
            rows.iter()
                .find(|r| r.method == m && r.samples_per_pulse == ni)
                .unwrap()
        };
        let step = get("step");
        assert!(
            (step.duration_rel_err_rms / want - 1.0).abs() < 0.1,
            "N {ni}: step {} closed form {want}",
            step.duration_rel_err_rms
        );
        let lin = get("linear");
        assert!(lin.duration_rel_err_rms < 0.1 * step.duration_rel_err_rms);
        assert!(get("lagrange3").duration_rel_err_rms < lin.duration_rel_err_rms);
        assert_eq!(step.failures + lin.failures, 0);
    }
    // Linear interpolation's error falls with N (about as N⁻²).
    let lin = |ni: f64| {
        rows.iter()
            .find(|r| r.method == "linear" && r.samples_per_pulse == ni)
            .unwrap()
            .duration_rel_err_rms
    };
    assert!(lin(20.0) < 0.5 * lin(10.0));
    assert!(interpolation(&s, &[1.0], 10, 1, false).is_err());
}

#[test]
fn noisy_interpolation_is_dominated_by_noise() {
    let s = paper();
    let rows = interpolation(&s, &[1000.0], 20, 1, true).unwrap();
    let v: Vec<f64> = rows.iter().map(|r| r.duration_rel_err_rms).collect();
    assert!(v.iter().all(|x| x.is_finite() && *x > 0.0));
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(hi < 1.5 * lo, "{v:?}");
}
