//! `filters`: the duration errors of the narrow, wide and dual filters against the threshold, beside the seed's table (after seed 001 Fig. 6).

use super::*;
use std::fmt::Write as _;

row!(analysis::FilterRow {
    threshold,
    filter,
    duration_rel_err_rms,
    duration_rel_err_mean,
    v_f_rel_err,
    seed_value,
    snr,
    snr_db,
    passes,
    failures,
    switches_per_pass
});

/// Horizontal spacing of the filters' markers within a threshold's cluster (threshold
/// units) in the `filters` figures.
const FILTER_DODGE: f64 = 0.022;

pub fn study(s: &Scenario, opts: &Options) -> Result<Study, Error> {
    let ths = [0.1, 0.7];
    let snrs = [s.signal.snr, HIGH_SNR_FACTOR * s.signal.snr];
    let mut rows = Vec::new();
    for snr in snrs {
        rows.extend(analysis::filters(
            &with_snr(s, snr),
            &ths,
            opts.passes,
            opts.seed,
        )?);
    }
    let figure = |snr: f64| {
        let mut plot = Plot::new(
            format!("Relative duration errors by filter at thresholds 0.1 and 0.7, SNR {snr}"),
            "threshold, fraction of the largest peak",
            "log10 of the RMS relative duration error",
        );
        plot.subtitle = format!(
            "seed 001 table — {}, SNR {snr} ({:.1} dB), {} passes per cell; circles: radnav, bars: the seed, orange dashes: the Cramér–Rao bound",
            s.name,
            20.0 * snr.log10(),
            opts.passes
        );
        // Two thresholds only: each is a cluster of one marker per filter, side by side,
        // with no line between the thresholds (nothing was measured in between).
        plot.x_range = Some((0.0, 0.8));
        let colours = [GREY, BLUE, GREEN, RED, PURPLE];
        let n = FilterKind::MAIN.len() as f64;
        let dodge = |k: usize| FILTER_DODGE * (k as f64 - 0.5 * (n - 1.0));
        for (k, (kind, c)) in FilterKind::MAIN.iter().zip(colours).enumerate() {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.filter == kind.name() && r.snr == snr)
                .map(|r| (r.threshold + dodge(k), r.duration_rel_err_rms.log10()))
                .collect();
            let missing = pts.iter().filter(|p| !p.1.is_finite()).count();
            let label = if missing > 0 {
                format!("{} ({missing} cell without a track)", kind.name())
            } else {
                kind.name().to_string()
            };
            plot.series.push(Series::new(label, pts, Style::Markers, c));
            // The seed's value: a short bar at the filter's place in the cluster.
            let mut seed_pts = Vec::new();
            for (t, _, v) in SEED_FILTER_TABLE
                .iter()
                .filter(|(_, f, _)| *f == kind.name())
            {
                let x = t + dodge(k);
                let y = v.log10();
                seed_pts.extend([(x - 0.4 * FILTER_DODGE, y), (x + 0.4 * FILTER_DODGE, y)]);
                seed_pts.push((f64::NAN, f64::NAN));
            }
            if !seed_pts.is_empty() {
                plot.series.push(Series::new(
                    format!("{} (seed)", kind.name()),
                    seed_pts,
                    Style::Line,
                    c,
                ));
            }
        }
        // The Cramér–Rao bound of each threshold, across its cluster.
        let half = 0.5 * (n + 1.0) * FILTER_DODGE;
        let mut bound = Vec::new();
        for (t, b) in threshold_curve(&with_snr(s, snr), &ths) {
            if let Ok(b) = b {
                let y = b.duration_rel_sigma_rms.log10();
                bound.extend([(t - half, y), (t + half, y), (f64::NAN, f64::NAN)]);
            }
        }
        plot.series.push(Series::new(
            format!("duration Cramér–Rao bound, SNR {snr}"),
            bound,
            Style::Dashed,
            ORANGE,
        ));
        plot.to_svg()
    };
    let row = |snr: f64, t: f64, f: &str| {
        rows.iter()
            .find(|r| r.snr == snr && (r.threshold - t).abs() < 1e-9 && r.filter == f)
    };
    let cell =
        |snr: f64, t: f64, f: &str| row(snr, t, f).map_or(f64::NAN, |r| r.duration_rel_err_rms);
    let line = |snr: f64, t: f64| {
        let cells = ["raw", "narrow", "wide", "dual", "imm"]
            .iter()
            .map(|f| {
                let fails = row(snr, t, f).map_or(0, |r| r.failures);
                let mut c = format!("{f} {}", pct_or_failed(cell(snr, t, f), fails));
                if fails > 0 && cell(snr, t, f).is_finite() {
                    let _ = write!(c, " ({fails} passes failed)");
                }
                c
            })
            .collect::<Vec<_>>()
            .join(", ");
        // The Cramér–Rao bound of the durations and each filter's RMS over it.
        let bound = threshold_curve(&with_snr(s, snr), &[t])
            .pop()
            .and_then(|(_, b)| b.ok())
            .map(|b| b.duration_rel_sigma_rms);
        match bound {
            Some(b) => {
                let eff = ["raw", "narrow", "wide", "dual", "imm"]
                    .iter()
                    .filter(|f| cell(snr, t, f).is_finite())
                    .map(|f| format!("{f} {:.1}", cell(snr, t, f) / b))
                    .collect::<Vec<_>>()
                    .join(", ");
                format!("{cells}; Cramér–Rao bound {} (RMS over it: {eff})", pct(b))
            }
            None => format!("{cells}; no Cramér–Rao bound at this threshold"),
        }
    };
    let ratio =
        |snr: f64, t: f64| cell(snr, t, "dual") / cell(snr, t, "narrow").min(cell(snr, t, "wide"));
    let (lo, hi) = (snrs[0], snrs[1]);
    let gains = [ratio(lo, 0.7), ratio(hi, 0.1), ratio(hi, 0.7)];
    let best = gains
        .iter()
        .copied()
        .filter(|g| g.is_finite())
        .fold(f64::INFINITY, f64::min);
    // The seed's switched pair is 80–250× better than its better single filter
    // (4 % → 0.05 %, 0.5 % → 0.01 %): a tenth is a generous margin for "reproduced".
    let assessment = if best <= 0.1 {
        Assessment::new(
            Verdict::Reproduced,
            format!("dual filter's duration error down to {best:.2}× the better single filter's (seed: about 0.01×)"),
        )
    } else {
        Assessment::new(
            Verdict::NotReproduced,
            format!("dual filter's duration error is at best {best:.2}× the better single filter's, not the seed's 0.01× (0.05 % against 4 %)"),
        )
    };
    let table = Table::of(&rows);
    Ok(Study {
        assessment,
        title: "Relative duration errors by filter at thresholds 0.1 and 0.7 (seed 001 table)".into(),
        seed_claim: "Seed 001 (after Fig. 6), a real low-sensitivity recording: relative timing errors of the durations at threshold 0.1 — raw 8 %, narrow filter 4 %, wide filter 5 %, both with the sequential test 0.05 %; at 0.7 — 8 %, 2 %, 0.5 %, 0.01 %.".into(),
        measured: format!(
            "Simulated passes, {} per cell, RMS over passes and channels. SNR {lo} ({:.1} dB): threshold 0.1: {}; threshold 0.7: {}. SNR {hi} ({:.1} dB): threshold 0.1: {}; threshold 0.7: {}.",
            opts.passes,
            20.0 * lo.log10(),
            line(lo, 0.1),
            line(lo, 0.7),
            20.0 * hi.log10(),
            line(hi, 0.1),
            line(hi, 0.7),
        ),
        difference: format!(
            "Raw ≫ filtered holds where the raw signal gives a track, but the seed's two orders of magnitude between the single filters and the switched pair do not: the dual filter's error over the better single filter's is {:.2} (threshold 0.7, SNR {lo}), {:.2} (0.1, SNR {hi}) and {:.2} (0.7, SNR {hi}) — not 0.01. The durations are those reported, with each filter's bias (lag on the pulse's curvature, the threshold from a noise-raised peak, the Rician envelope) measured on the pass and removed (docs/transit-signals.md, Calibration): what remains is a filter's noise, so the narrow filter is best and Wald's test, switching to the noisier wide filter at times, cannot fall below it. At SNR {lo} a threshold of 0.1 (1.4 σ) lies on the Rician noise floor (mean 1.25 σ), so most passes give no pulse there. The seed's 0.05 % and 0.01 % came from one real recording and are not reproduced; the IMM (not in the seed) is given for comparison.",
            ratio(lo, 0.7),
            ratio(hi, 0.1),
            ratio(hi, 0.7),
        ),
        parameters: json!({
            "passes": opts.passes, "thresholds": ths, "snrs": snrs,
            "q_narrow": s.processing.q_narrow, "q_wide": s.processing.q_wide,
            "alpha": s.processing.alpha, "beta": s.processing.beta,
            "sample_rate_hz": s.signal.sample_rate_hz,
            "window": "widened per threshold so that the noise-free pulses fit with a quarter-duration margin",
        }),
        figures: vec![
            file(
                figures::FILTERS.file,
                &format!("log10 of the RMS relative duration error per filter at thresholds 0.1 and 0.7, SNR {hi} (every cell has a track), with the seed's values dashed."),
                figure(hi),
            ),
            file(
                figures::FILTERS_SNR_LOW.file,
                &format!("The same at the scenario's SNR {lo}: at threshold 0.1 most filters find no pulse."),
                figure(lo),
            ),
        ],
        tables: vec![file(
            "filters.csv",
            "The table: RMS relative duration error per threshold and filter, with the seed's value.",
            table.to_csv(),
        )],
        rows: table,
        ..Study::default()
    })
}
