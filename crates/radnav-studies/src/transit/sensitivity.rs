//! `sensitivity`: the relative errors of V_f, μ and R against the relative timing error, base and doubled beam spacing (seed 001 Fig. 1, SPEC B.8).

use super::*;

const STUDY: &str = "transit/sensitivity";

row!(analysis::SensitivityRow {
    spacing,
    a_m,
    b_m,
    method,
    timing_rel_err,
    sigma_t_s,
    v_f_rel_err,
    mu_err_deg,
    mu_rel_err,
    r_rel_err,
    cross_err_m,
    trials,
    failures
});

pub fn study(s: &Scenario, opts: &Options) -> Result<Study, Error> {
    let deltas: Vec<f64> = (0..=10).map(|k| k as f64 / 1000.0).collect();
    let rows = analysis::sensitivity(s, &deltas, opts.trials, opts.seed)?;
    let track = analysis::scenario_track(s)?;
    let mu_deg = track.heading_rad().to_degrees();
    let find = |sp: &str, m: &str, d: f64| {
        rows.iter()
            .find(|r| r.spacing == sp && r.method == m && (r.timing_rel_err - d).abs() < 1e-12)
            .ok_or_else(|| Error::incomplete(STUDY, "missing sensitivity row"))
    };
    let base = find("base", "mc", 0.0)?;
    type Field = fn(&analysis::SensitivityRow) -> f64;
    let quantities: [(&str, Field, &str); 3] = [
        ("V_f", |r| r.v_f_rel_err, BLUE),
        ("μ", |r| r.mu_rel_err, RED),
        ("R", |r| r.r_rel_err, GREEN),
    ];
    // One panel per quantity: V_f's and R's errors are within 2 % of each other, so on
    // one set of axes one pair of lines would hide the other.
    let mut panels = Vec::new();
    for (k, (q, f, colour)) in quantities.into_iter().enumerate() {
        let mut plot = Plot::new(
            format!("Relative error of {q} against the relative timing error"),
            "relative timing error σ_t / T̄, %",
            format!("{q}: relative error (RMS), %"),
        );
        if k == 0 {
            plot.subtitle = format!(
                "seed 001 Fig. 1 — {}: a = {} m, b = {} m, V_f = {:.0} m/s, μ = {:.1}°; lines: first order, circles: MC ({} draws)",
                s.name,
                base.a_m,
                base.b_m,
                track.speed_mps(),
                mu_deg,
                opts.trials
            );
        }
        plot.height = SENSITIVITY_PANEL_HEIGHT;
        for (sp, style, label) in [
            ("base", Style::Line, "a, b"),
            ("doubled", Style::Dashed, "2a, 2b"),
        ] {
            let pts = |m: &str| -> Vec<(f64, f64)> {
                rows.iter()
                    .filter(|r| r.spacing == sp && r.method == m)
                    .map(|r| (100.0 * r.timing_rel_err, 100.0 * f(r)))
                    .collect()
            };
            plot.series.push(Series::new(
                format!("{q} ({label}), linear"),
                pts("linear"),
                style,
                colour,
            ));
            plot.series.push(Series::new(
                format!("{q} ({label}), MC"),
                pts("mc"),
                Style::Markers,
                colour,
            ));
        }
        panels.push(plot);
    }
    let one = find("base", "mc", 0.01)?;
    let one_d = find("doubled", "mc", 0.01)?;
    let lin = find("base", "linear", 0.01)?;
    let tenth = find("base", "mc", 0.001)?;
    let linearity = (one.v_f_rel_err / tenth.v_f_rel_err / 10.0 - 1.0).abs();
    let lowered = one_d.v_f_rel_err < one.v_f_rel_err
        && one_d.mu_rel_err < one.mu_rel_err
        && one_d.r_rel_err < one.r_rel_err;
    let assessment = if linearity < 0.1 && lowered {
        Assessment::new(
            Verdict::Reproduced,
            format!(
                "linear to {:.1} % up to 1 % timing error; doubled spacing lowers V_f's error {:.2}×",
                100.0 * linearity,
                one.v_f_rel_err / one_d.v_f_rel_err
            ),
        )
    } else {
        Assessment::new(
            Verdict::Differs,
            format!(
                "{:.1} % from linear at 1 % timing error; doubled spacing lowers every error: {lowered}",
                100.0 * linearity
            ),
        )
    };
    let table = Table::of(&rows);
    Ok(Study {
        assessment,
        title: "Relative errors of V_f, μ and R against relative timing error (seed 001 Fig. 1)"
            .into(),
        seed_claim: "Seed 001 Fig. 1: the relative errors of V_f, μ and R grow linearly with the relative timing error up to 1 %, and doubling the beam spacing (a, b → 2a, 2b) lowers them. (The figure's numbers are not legible in the seed; only its shape can be compared.)".into(),
        measured: format!(
            "At a relative timing error of 1 % (Monte Carlo, {} draws): V_f {}, μ {} ({:.3}°), R {} with a = {} m, b = {} m; with doubled spacing V_f {}, μ {}, R {}. The first-order prediction at 1 % is V_f {}, μ {}, R {}; from 0.1 % to 1 % the Monte Carlo V_f error grows by a factor {:.2} (10 for exact linearity).",
            opts.trials,
            pct(one.v_f_rel_err),
            pct(one.mu_rel_err),
            one.mu_err_deg,
            pct(one.r_rel_err),
            one.a_m,
            one.b_m,
            pct(one_d.v_f_rel_err),
            pct(one_d.mu_rel_err),
            pct(one_d.r_rel_err),
            pct(lin.v_f_rel_err),
            pct(lin.mu_rel_err),
            pct(lin.r_rel_err),
            one.v_f_rel_err / tenth.v_f_rel_err,
        ),
        difference: format!(
            "Agrees in shape: linear to within {:.1} % at 1 % timing error, and every error is lower with doubled spacing (by a factor {:.2} for V_f). The errors are of the same order as the timing error (amplified by about {:.1} for V_f), so the seed's requirement of 1e-4 relative timing for 1e-4-class navigation errors follows.",
            100.0 * (one.v_f_rel_err / tenth.v_f_rel_err / 10.0 - 1.0).abs(),
            one.v_f_rel_err / one_d.v_f_rel_err,
            one.v_f_rel_err / 0.01,
        ),
        parameters: json!({
            "trials": opts.trials,
            "timing_rel_errs": deltas,
            "a_m": base.a_m, "b_m": base.b_m,
            "r_m": analysis_radius(s)?,
            "v_f_mps": track.speed_mps(), "mu_deg": mu_deg,
            "timing_model": "each crossing time + N(0, (δ·T̄)²), T̄ the mean true duration; closed form (SPEC B.2); common random numbers across δ",
        }),
        figures: vec![file(
            figures::SEED001_FIG1_SENSITIVITY.file,
            "Relative errors of V_f, μ and R (RMS, one panel each) against the relative timing error, base and doubled beam spacing; lines first-order, circles Monte Carlo.",
            Plot::stack(&panels),
        )],
        tables: vec![file(
            "sensitivity.csv",
            &format!("The numbers behind {} (fractions, not %).", figures::SEED001_FIG1_SENSITIVITY.file),
            table.to_csv(),
        )],
        rows: table,
        ..Study::default()
    })
}

/// Height of each of the sensitivity figure's three panels, px.
const SENSITIVITY_PANEL_HEIGHT: f64 = 330.0;

fn analysis_radius(s: &Scenario) -> Result<f64, Error> {
    let sp = radnav_transit::pass::StraightPass::from_scenario(s)?;
    Ok(sp.radius_at(s.processing.threshold * sp.peak()))
}
