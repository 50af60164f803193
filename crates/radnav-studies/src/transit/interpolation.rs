//! `interpolation`: the crossing-time error of sample-grid and interpolated crossings against samples per pulse (seed 001 eq. 22–23).

use super::*;
use std::fmt::Write as _;

row!(analysis::InterpolationRow {
    case,
    method,
    samples_per_pulse,
    sample_rate_hz,
    snr,
    duration_rel_err_rms,
    duration_rel_err_mean,
    trials,
    failures
});

pub fn study(s: &Scenario, opts: &Options) -> Result<Study, Error> {
    let n = [5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0];
    let trials = (opts.trials / 10).max(1);
    let mut rows = analysis::interpolation(s, &n, trials, opts.seed, false)?;
    rows.extend(analysis::interpolation(s, &n, trials, opts.seed, true)?);
    let mut plot = Plot::new(
        "RMS relative duration error by crossing interpolation",
        "log10 of samples per pulse (T̄·f_s)",
        "log10 of the RMS relative duration error",
    );
    plot.subtitle = format!(
        "SPEC B.7 — {} pulses at threshold {}; solid: noise-free, dashed: raw at SNR {}; {} phases per point",
        s.name,
        s.processing.threshold,
        s.signal.snr,
        trials
    );
    let colours = [ORANGE, BLUE, GREEN, RED];
    for ((name, _), c) in analysis::INTERPOLATIONS.iter().zip(colours) {
        for (case, style) in [("noise-free", Style::Line), ("noisy", Style::Dashed)] {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.method == *name && r.case == case)
                .map(|r| (r.samples_per_pulse.log10(), r.duration_rel_err_rms.log10()))
                .collect();
            plot.series
                .push(Series::new(format!("{name}, {case}"), pts, style, c));
        }
    }
    let (x0, x1) = (n[0].log10(), n[n.len() - 1].log10());
    plot.series.push(Series::new(
        "seed: step 0.0417",
        vec![(x0, 0.0417f64.log10()), (x1, 0.0417f64.log10())],
        Style::Dashed,
        palette::BLACK,
    ));
    plot.series.push(Series::new(
        "seed: linear 5.0493e-6",
        vec![(x0, 5.0493e-6f64.log10()), (x1, 5.0493e-6f64.log10())],
        Style::Dashed,
        palette::SKY_BLUE,
    ));
    let get = |case: &str, m: &str, ni: f64| {
        rows.iter()
            .find(|r| r.case == case && r.method == m && r.samples_per_pulse == ni)
            .map_or(f64::NAN, |r| r.duration_rel_err_rms)
    };
    // Where the noise-free step error comes closest to the seed's 0.0417.
    let n_step = n
        .iter()
        .copied()
        .min_by(|a, b| {
            (get("noise-free", "step", *a).ln() - 0.0417f64.ln())
                .abs()
                .total_cmp(&(get("noise-free", "step", *b).ln() - 0.0417f64.ln()).abs())
        })
        .unwrap_or(10.0);
    let preset_n = n
        .iter()
        .copied()
        .min_by(|a, b| {
            let m = rows
                .first()
                .map_or(1.0, |r| r.sample_rate_hz / r.samples_per_pulse);
            let target = s.signal.sample_rate_hz / m; // samples per pulse at the scenario's f_s
            (a.ln() - target.ln())
                .abs()
                .total_cmp(&(b.ln() - target.ln()).abs())
        })
        .unwrap_or(2000.0);
    let mut measured = String::new();
    let _ = write!(
        measured,
        "Noise-free, {n_step} samples per pulse: step {:.4}, linear {:.3e}, Lagrange-2 {:.3e}, Lagrange-3 {:.3e} (RMS relative duration error). At {preset_n} samples per pulse (near the scenario's {} Hz): step {:.3e}, linear {:.3e}. With the raw envelope at SNR {} and {preset_n} samples per pulse: step {:.4}, linear {:.4}, Lagrange-3 {:.4}.",
        get("noise-free", "step", n_step),
        get("noise-free", "linear", n_step),
        get("noise-free", "lagrange2", n_step),
        get("noise-free", "lagrange3", n_step),
        s.signal.sample_rate_hz,
        get("noise-free", "step", preset_n),
        get("noise-free", "linear", preset_n),
        s.signal.snr,
        get("noisy", "step", preset_n),
        get("noisy", "linear", preset_n),
        get("noisy", "lagrange3", preset_n),
    );
    let assessment = Assessment::new(
        Verdict::Differs,
        format!(
            "step reaches the seed's 0.0417 at {n_step} samples per pulse, where linear gives {:.1e}, not 5.0e-6",
            get("noise-free", "linear", n_step)
        ),
    );
    let table = Table::of(&rows);
    Ok(Study {
        assessment,
        title: "RMS duration error of step, linear and Lagrange crossing interpolation (SPEC B.7)".into(),
        seed_claim: "Seed 001 (SPEC B.7): the RMS error of the durations is 5.0493e-6 with linear interpolation against 0.0417 with the step method, and a polynomial of degree one is enough. The seed states neither the sampling nor the noise.".into(),
        measured,
        difference: format!(
            "Step interpolation reaches the seed's 0.0417 at about {n_step} samples per pulse (its RMS is h·√(c(1−c))/T, c the fractional part of T/h). At that sampling linear interpolation gives {:.1e}, not 5e-6: its error comes from the pulse's curvature and falls as N⁻², the step error only as N⁻¹. The seed's ratio (0.0417/5.0493e-6 ≈ 8 300) is reached at finer sampling: at {preset_n} samples per pulse the ratio is {:.0}, with both errors far below the seed's. Degrees 2–3 help only on noise-free signals; with noise at the preset's SNR all methods give the same error (the noise dominates), which supports the seed's \"degree one is enough\".",
            get("noise-free", "linear", n_step),
            get("noise-free", "step", preset_n) / get("noise-free", "linear", preset_n),
        ),
        parameters: json!({
            "trials": trials, "samples_per_pulse": n,
            "threshold": s.processing.threshold,
            "level": "known: threshold × true noise-free peak (not estimated from samples)",
            "noisy_case": "raw Rician envelope, Schmitt band 3σ, longest pulse per channel, no filter",
        }),
        figures: vec![file(
            figures::INTERPOLATION.file,
            "log10 RMS relative duration error against log10 samples per pulse, per interpolation method, noise-free and noisy.",
            plot.to_svg(),
        )],
        tables: vec![file(
            "interpolation.csv",
            &format!("The numbers behind {}.", figures::INTERPOLATION.file),
            table.to_csv(),
        )],
        rows: table,
        ..Study::default()
    })
}
