//! `threshold`: the track errors against the registration threshold at two SNRs, beside the Cramér–Rao bound (seed 001 Fig. 3).

use super::*;

row!(analysis::ThresholdRow {
    threshold,
    filter,
    snr,
    v_f_rel_err,
    y0_err_m,
    y0_rel_err,
    y0_true_m,
    r_rel_err,
    r_true_m,
    mu_err_deg,
    duration_rel_err_rms,
    passes,
    failures
});

pub fn study(s: &Scenario, opts: &Options) -> Result<Study, Error> {
    let ths: Vec<f64> = (1..=8).map(|k| k as f64 / 10.0).collect();
    let filter = FilterKind::Dual;
    let snrs = [s.signal.snr, HIGH_SNR_FACTOR * s.signal.snr];
    let mut rows = Vec::new();
    for snr in snrs {
        rows.extend(analysis::threshold(
            &with_snr(s, snr),
            &ths,
            opts.passes,
            opts.seed,
            filter,
        )?);
    }
    let mut plot = Plot::new(
        "Relative errors of V_f, Y0 and R against the threshold level",
        "threshold, fraction of the largest peak",
        "relative error (RMS), %",
    );
    plot.subtitle = format!(
        "seed 001 Fig. 3 — {}, {} filter, {} passes per point; solid: SNR {}, dashed: SNR {}, dots: the Cramér–Rao bound; Y0 relative to its true {:.0} m",
        s.name,
        filter.name(),
        opts.passes,
        snrs[0],
        snrs[1],
        rows.first().map_or(f64::NAN, |r| r.y0_true_m)
    );
    type Field = fn(&analysis::ThresholdRow) -> f64;
    let series: [(&str, Field, &str); 3] = [
        ("V_f", |r| r.v_f_rel_err, BLUE),
        ("Y0", |r| r.y0_rel_err, RED),
        ("R", |r| r.r_rel_err, GREEN),
    ];
    for (name, f, c) in series {
        for (snr, style) in [(snrs[0], Style::Line), (snrs[1], Style::Dashed)] {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.snr == snr)
                .map(|r| (r.threshold, 100.0 * f(r)))
                .collect();
            plot.series.push(Series::new(
                format!("{name}, SNR {snr}"),
                pts.clone(),
                style,
                c,
            ));
            plot.series.push(Series::new("", pts, Style::Markers, c));
        }
    }
    plot.series.extend(crb_lines(
        s,
        &snrs,
        &ths,
        &[
            ("V_f", |b| 100.0 * b.sigma_v_f_mps / b.v_f_mps, BLUE),
            (
                "Y0",
                |b| 100.0 * b.sigma_y0_at_x0_m / b.y0_at_x0_m.abs(),
                RED,
            ),
            ("R", |b| 100.0 * b.sigma_r_m / b.r_m, GREEN),
        ],
        Style::Dots,
    ));
    let fmt_row = |r: &analysis::ThresholdRow| {
        if r.passes == 0 {
            format!(
                "{:.1}: no track ({} passes failed)",
                r.threshold, r.failures
            )
        } else {
            format!(
                "{:.1}: V_f {}, Y0 {:.0} m ({}), R {}",
                r.threshold,
                pct(r.v_f_rel_err),
                r.y0_err_m,
                pct(r.y0_rel_err),
                pct(r.r_rel_err)
            )
        }
    };
    let summary = |snr: f64| {
        let sel: Vec<&analysis::ThresholdRow> = rows.iter().filter(|r| r.snr == snr).collect();
        let best = sel
            .iter()
            .filter(|r| r.v_f_rel_err.is_finite())
            .min_by(|a, b| a.v_f_rel_err.total_cmp(&b.v_f_rel_err))
            .map_or("none".to_string(), |r| format!("{:.1}", r.threshold));
        let failures: usize = sel.iter().map(|r| r.failures).sum();
        format!(
            "SNR {snr}: at threshold {}; at {}; at {}; smallest V_f error at {best}; {failures} of {} passes failed",
            sel.first().map_or(String::new(), |r| fmt_row(r)),
            sel.get(sel.len() / 2).map_or(String::new(), |r| fmt_row(r)),
            sel.last().map_or(String::new(), |r| fmt_row(r)),
            opts.passes * sel.len()
        )
    };
    // The seed's one legible statement: R's error grows with the threshold. Judged at
    // the higher SNR, where every threshold gives a track.
    let tracked: Vec<&analysis::ThresholdRow> = rows
        .iter()
        .filter(|r| r.snr == snrs[1] && r.passes > 0 && r.r_rel_err.is_finite())
        .collect();
    let assessment = match (tracked.first(), tracked.last()) {
        (Some(a), Some(b)) if b.r_rel_err > a.r_rel_err => Assessment::new(
            Verdict::Reproduced,
            format!(
                "trend only (the seed's curves are illegible): R's error grows from {} at threshold {:.1} to {} at {:.1} (SNR {})",
                pct(a.r_rel_err), a.threshold, pct(b.r_rel_err), b.threshold, snrs[1]
            ),
        ),
        (Some(a), Some(b)) => Assessment::new(
            Verdict::Differs,
            format!(
                "R's error does not grow with the threshold: {} at {:.1}, {} at {:.1} (SNR {})",
                pct(a.r_rel_err), a.threshold, pct(b.r_rel_err), b.threshold, snrs[1]
            ),
        ),
        _ => Assessment::new(Verdict::Differs, format!("no threshold gives a track at SNR {}", snrs[1])),
    };
    let table = Table::of(&rows);
    Ok(Study {
        assessment,
        title: "Relative errors of V_f, Y0 and R against threshold level (seed 001 Fig. 3)".into(),
        seed_claim: "Seed 001 Fig. 3: the relative errors of V_f and Y0 depend on the choice of the registration threshold, and the error of the beam radius R grows with it; a start threshold with a signal-to-noise ratio above 0.8 is advised (conclusion 5).".into(),
        measured: format!(
            "Simulated passes of the {} scenario through the signal chain ({} filter). {}. {}.",
            s.name,
            filter.name(),
            summary(snrs[0]),
            summary(snrs[1]),
        ),
        difference: "The seed's curves are not legible (figure lost in the text), so only trends compare. Here the errors come from the echo noise through filters and crossings, not from a fixed timing error. At SNR 14 a threshold of 0.1 (1.4 σ) sits on the Rician noise floor (1.25 σ) and no pulse is found; the second SNR shows the curve there. Thresholds above 0.8 are not shown: on this geometry the track passes 6.0 km from channel 2's centre and at 0.9 the beam radius (4.8 km) no longer reaches it.".into(),
        parameters: json!({
            "passes": opts.passes, "filter": filter.name(), "thresholds": ths, "snrs": snrs,
            "y0": "ordinate of the track at X = 0; relative to the true Y0",
            "window": "widened per threshold so that the noise-free pulses fit with a quarter-duration margin",
        }),
        figures: vec![file(
            figures::SEED001_FIG3_THRESHOLD.file,
            "RMS relative errors of V_f, Y0 and R against the threshold fraction, simulated passes through the dual filter.",
            plot.to_svg(),
        )],
        tables: vec![file(
            "threshold.csv",
            &format!("The numbers behind {} (fractions, not %).", figures::SEED001_FIG3_THRESHOLD.file),
            table.to_csv(),
        )],
        rows: table,
        ..Study::default()
    })
}
