//! `radnav transit analyze <study>`: the seed 001 error analysis (SPEC B.8) as figures,
//! tables and JSON, over the computations of `radnav_transit::analysis`.
//!
//! [`study`] is the in-process entry point (the report calls it); the command prints
//! `study.to_json()` with `--json`, writes the files with `--out DIR`, and otherwise prints
//! a short table.

use crate::staging::StagedDir;
use crate::study::{Assessment, Study, StudyFile, Verdict};
use anyhow::{bail, Context};
use clap::Args;
use radnav_io::figures;
use radnav_io::svg::{palette, Plot, Series, Style};
use radnav_transit::analysis::{self, SEED_FILTER_TABLE};
use radnav_transit::chain::FilterKind;
use radnav_transit::crb::{threshold_curve, PassBound};
use radnav_transit::scenario::Scenario;
use serde::Serialize;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// The studies of SPEC B.8, in report order.
pub const STUDIES: &[&str] = &[
    "sensitivity",
    "beamwidth",
    "threshold",
    "filters",
    "interpolation",
    "signals",
];

/// Options of a study. [`Default`]: preset `paper`, seed 1, and a budget under which each
/// study finishes in a few seconds in a release build on one core.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyzeOptions {
    /// Transit preset name (used unless `scenario` is given).
    pub preset: String,
    /// A scenario file instead of the preset.
    pub scenario: Option<PathBuf>,
    /// Seed of the random streams.
    pub seed: u64,
    /// Simulated passes per point (`threshold`, `filters`).
    pub passes: usize,
    /// Monte Carlo draws per point (`sensitivity`) and sampling phases per point
    /// (`interpolation`).
    pub trials: usize,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        Self {
            preset: "paper".into(),
            scenario: None,
            seed: 1,
            passes: 50,
            trials: 2000,
        }
    }
}

/// `radnav transit analyze` arguments.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// sensitivity | beamwidth | threshold | filters | interpolation | signals.
    study: String,
    /// Print the study as one compact JSON line (last on stdout): {"study", "rows", ...}.
    #[arg(long)]
    json: bool,
    /// Write STUDY.svg and STUDY.csv into this directory (created if absent; files of the
    /// same name replaced, others kept); all or nothing: a failed run leaves it as it was.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Transit preset (`paper`).
    #[arg(long, default_value = "paper", conflicts_with = "scenario")]
    preset: String,
    /// A transit scenario file (TOML) instead of the preset.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Seed of the random streams.
    #[arg(long, default_value = "1")]
    seed: u64,
    /// Simulated passes per point for `threshold` and `filters` (default 50).
    #[arg(long)]
    passes: Option<usize>,
    /// Monte Carlo draws per point for `sensitivity` (default 2000) and sampling phases
    /// per point for `interpolation` (a tenth of it).
    #[arg(long)]
    trials: Option<usize>,
}

fn load(opts: &AnalyzeOptions) -> anyhow::Result<Scenario> {
    match &opts.scenario {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("reading scenario {}", p.display()))?;
            Ok(radnav_io::transit::scenario::from_toml(
                &text,
                &p.display().to_string(),
            )?)
        }
        None => Ok(radnav_io::transit::presets::preset(&opts.preset)?),
    }
}

/// Run study `name` (one of [`STUDIES`]).
pub fn study(name: &str, opts: &AnalyzeOptions) -> anyhow::Result<Study> {
    if !STUDIES.contains(&name) {
        bail!(
            "unknown transit study {name:?}; valid studies: {}",
            STUDIES.join(", ")
        );
    }
    if opts.passes == 0 {
        bail!("passes must be at least 1");
    }
    if opts.trials == 0 {
        bail!("trials must be at least 1");
    }
    let s = load(opts)?;
    let mut st = match name {
        "sensitivity" => sensitivity(&s, opts)?,
        "beamwidth" => beamwidth()?,
        "threshold" => threshold(&s, opts)?,
        "filters" => filters(&s, opts)?,
        "signals" => signals(&s, opts)?,
        _ => interpolation(&s, opts)?,
    };
    st.name = name.to_string();
    st.system = "transit".into();
    if let Value::Object(m) = &mut st.parameters {
        m.insert("scenario".into(), json!(s.name));
        m.insert("seed".into(), json!(opts.seed));
        m.insert("snr".into(), json!(s.signal.snr));
        m.insert("snr_db".into(), json!(20.0 * s.signal.snr.log10()));
    }
    Ok(st)
}

// ------------------------------------------------------------------------------------
// Helpers

/// The second SNR of the `threshold` and `filters` studies, as a multiple of the
/// scenario's: at the preset's SNR 14 a threshold of 0.1 (1.4 σ) lies on the Rician noise
/// floor (mean 1.25 σ), so those rows fail; at 4× the threshold is 5.6 σ.
pub const HIGH_SNR_FACTOR: f64 = 4.0;

fn with_snr(s: &Scenario, snr: f64) -> Scenario {
    let mut out = s.clone();
    out.signal.snr = snr;
    out
}

/// "x %", or "no track (N passes failed)" for an RMS with no pass behind it.
fn pct_or_failed(x: f64, failures: usize) -> String {
    if x.is_finite() {
        pct(x)
    } else {
        format!("no track ({failures} passes failed)")
    }
}

// The colour-blind-safe palette of every radnav figure (radnav_io::svg::palette).
const BLUE: &str = palette::BLUE;
const RED: &str = palette::VERMILLION;
const GREEN: &str = palette::BLUISH_GREEN;
const PURPLE: &str = palette::REDDISH_PURPLE;
const ORANGE: &str = palette::ORANGE;
const GREY: &str = palette::GREY;

/// A bound figure of a [`PassBound`] for a plot: its value, already in the plot's units.
type BoundField = fn(&PassBound) -> f64;

/// Cramér–Rao lines (docs/transit-crb.md) drawn in `style` over `thresholds` at each SNR:
/// one series per (label, field, colour) and SNR; a threshold without a bound (no
/// crossing) breaks the line.
fn crb_lines(
    s: &Scenario,
    snrs: &[f64],
    thresholds: &[f64],
    fields: &[(&str, BoundField, &str)],
    style: Style,
) -> Vec<Series> {
    let mut out = Vec::new();
    for &snr in snrs {
        let curve = threshold_curve(&with_snr(s, snr), thresholds);
        for &(name, f, c) in fields {
            let pts = curve
                .iter()
                .map(|(th, b)| (*th, b.as_ref().map_or(f64::NAN, f)))
                .collect();
            out.push(Series::new(
                format!("{name} Cramér–Rao bound, SNR {snr}"),
                pts,
                style,
                c,
            ));
        }
    }
    out
}

fn to_rows<T: Serialize>(rows: &[T]) -> anyhow::Result<Vec<Value>> {
    rows.iter()
        .map(|r| serde_json::to_value(r).context("serialising a row"))
        .collect()
}

/// CSV of `rows` with the columns `header` (a missing or null value is an empty cell).
fn csv(header: &[&str], rows: &[Value]) -> anyhow::Result<String> {
    let mut out = header.join(",");
    out.push('\n');
    for (i, r) in rows.iter().enumerate() {
        let obj = r
            .as_object()
            .with_context(|| format!("row {i} is not an object"))?;
        let cells: Vec<String> = header
            .iter()
            .map(|h| match obj.get(*h) {
                Some(Value::String(s)) => Ok(s.clone()),
                Some(Value::Null) => Ok(String::new()),
                Some(v) => Ok(v.to_string()),
                None => Err(anyhow::anyhow!("row {i} has no column {h}")),
            })
            .collect::<anyhow::Result<_>>()?;
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    Ok(out)
}

fn file(name: &str, caption: &str, contents: String) -> StudyFile {
    StudyFile {
        name: name.into(),
        caption: caption.into(),
        contents,
    }
}

fn pct(x: f64) -> String {
    format!("{:.3} %", 100.0 * x)
}

// ------------------------------------------------------------------------------------
// sensitivity

const SENS_HEADER: &[&str] = &[
    "spacing",
    "a_m",
    "b_m",
    "method",
    "timing_rel_err",
    "sigma_t_s",
    "v_f_rel_err",
    "mu_err_deg",
    "mu_rel_err",
    "r_rel_err",
    "cross_err_m",
    "trials",
    "failures",
];

fn sensitivity(s: &Scenario, opts: &AnalyzeOptions) -> anyhow::Result<Study> {
    let deltas: Vec<f64> = (0..=10).map(|k| k as f64 / 1000.0).collect();
    let rows = analysis::sensitivity(s, &deltas, opts.trials, opts.seed)?;
    let track = analysis::scenario_track(s)?;
    let mu_deg = track.heading_rad().to_degrees();
    let find = |sp: &str, m: &str, d: f64| {
        rows.iter()
            .find(|r| r.spacing == sp && r.method == m && (r.timing_rel_err - d).abs() < 1e-12)
            .context("missing sensitivity row")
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
        panels.push(plot.to_svg());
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
    let row_json = to_rows(&rows)?;
    Ok(Study {
        assessment: Some(assessment),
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
            stack_svgs(&panels),
        )],
        tables: vec![file(
            "sensitivity.csv",
            &format!("The numbers behind {} (fractions, not %).", figures::SEED001_FIG1_SENSITIVITY.file),
            csv(SENS_HEADER, &row_json)?,
        )],
        rows: row_json,
        ..Study::default()
    })
}

/// Height of each of the sensitivity figure's three panels, px.
const SENSITIVITY_PANEL_HEIGHT: f64 = 330.0;

/// SVG figures stacked top to bottom into one. Each part's clip path is renamed so that
/// the ids stay unique in the combined document.
fn stack_svgs(parts: &[String]) -> String {
    let attr = |svg: &str, name: &str| -> f64 {
        let key = format!(" {name}=\"");
        svg.find(&key)
            .and_then(|i| {
                let rest = &svg[i + key.len()..];
                rest[..rest.find('"')?].parse().ok()
            })
            .unwrap_or(0.0)
    };
    let width = parts.iter().map(|p| attr(p, "width")).fold(0.0, f64::max);
    let mut body = String::new();
    let mut y = 0.0;
    for (k, p) in parts.iter().enumerate() {
        let h = attr(p, "height");
        let inner = p
            .replacen("<svg ", &format!("<svg x=\"0\" y=\"{y}\" "), 1)
            .replace("id=\"plot\"", &format!("id=\"plot-{k}\""))
            .replace("url(#plot)", &format!("url(#plot-{k})"));
        body.push_str(&inner);
        y += h;
    }
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{y}\" viewBox=\"0 0 {width} {y}\">\n{body}</svg>\n"
    )
}

fn analysis_radius(s: &Scenario) -> anyhow::Result<f64> {
    let sp = radnav_transit::pass::StraightPass::from_scenario(s)?;
    Ok(sp.radius_at(s.processing.threshold * sp.peak()))
}

// ------------------------------------------------------------------------------------
// beamwidth

const BEAM_HEADER: &[&str] = &["beam_width_deg", "e_t", "e_t_leading", "e_t_measured"];

fn beamwidth() -> anyhow::Result<Study> {
    let widths: Vec<f64> = (1..=40).map(|k| k as f64 * 0.25).collect();
    let rows = analysis::beamwidth(&widths)?;
    let mut plot = Plot::new(
        "Straight-line approximation error E_t against beam width",
        "full beam width Q, degrees",
        "E_t, units of 1e-4",
    );
    plot.subtitle =
        "seed 001 Fig. 2 — E_t = (Q/2 − tan(Q/2))/tan(Q/2) (SPEC B.4); markers: measured on a circular motion"
            .into();
    plot.series.push(Series::new(
        "E_t (formula)",
        rows.iter()
            .map(|r| (r.beam_width_deg, 1e4 * r.e_t))
            .collect(),
        Style::Line,
        BLUE,
    ));
    plot.series.push(Series::new(
        "−Q²/12",
        rows.iter()
            .map(|r| (r.beam_width_deg, 1e4 * r.e_t_leading))
            .collect(),
        Style::Dashed,
        ORANGE,
    ));
    plot.series.push(Series::new(
        "measured on the geometry",
        rows.iter()
            .step_by(2)
            .map(|r| (r.beam_width_deg, 1e4 * r.e_t_measured))
            .collect(),
        Style::Markers,
        RED,
    ));
    plot.series.push(Series::new(
        "−1e-4 (required timing accuracy)",
        vec![(0.0, -1.0), (10.0, -1.0)],
        Style::Dashed,
        GREY,
    ));
    let at = |w: f64| {
        rows.iter()
            .find(|r| (r.beam_width_deg - w).abs() < 1e-9)
            .context("missing beam width")
    };
    let (two, ten) = (at(2.0)?, at(10.0)?);
    let worst = rows
        .iter()
        .map(|r| (r.e_t_measured / r.e_t - 1.0).abs())
        .fold(0.0f64, f64::max);
    // Widest beam with |E_t| ≤ 1e-4.
    let limit = rows
        .iter()
        .filter(|r| r.e_t.abs() <= 1e-4)
        .map(|r| r.beam_width_deg)
        .fold(0.0f64, f64::max);
    // "Narrower than two degrees" holds if |E_t| reaches 1e-4 within a grid step of 2°.
    let assessment = if (1.75..=2.0).contains(&limit) {
        Assessment::new(
            Verdict::Reproduced,
            format!(
                "|E_t| = {:.3e} at 2°: the 1e-4 limit lies just below two degrees",
                two.e_t.abs()
            ),
        )
    } else {
        Assessment::new(
            Verdict::Differs,
            format!("|E_t| ≤ 1e-4 up to {limit}°, not up to two degrees"),
        )
    };
    let row_json = to_rows(&rows)?;
    Ok(Study {
        assessment: Some(assessment),
        title: "Straight-line approximation error E_t against beam width (seed 001 Fig. 2)".into(),
        seed_claim: "Seed 001 Fig. 2 and eq. 13: E_t = (Q/2 − tan(Q/2))/tan(Q/2); for beams narrower than two degrees the approximation error does not exceed the required relative timing error of 1e-4.".into(),
        measured: format!(
            "E_t = {:.4e} at Q = 2° ({:.4e} for −Q²/12) and {:.4e} at 10°; the largest width on the 0.25° grid with |E_t| ≤ 1e-4 is {limit}°. The motion-based measurement agrees with the formula to {:.1e} (relative) over 0.25°–10°.",
            two.e_t, two.e_t_leading, ten.e_t, worst
        ),
        difference: format!(
            "Agrees: |E_t| crosses 1e-4 just below 2° ({:.4e} at 2°, so \"less than two degrees\" is right to within 1.5 %).",
            two.e_t.abs()
        ),
        parameters: json!({"beam_widths_deg": widths, "measured": "constant range and angular rate; entry/exit by bisection on the angle to the axis; chord of the uniform picture-plane motion over the true gnomonic chord"}),
        figures: vec![file(
            figures::SEED001_FIG2_BEAMWIDTH.file,
            "E_t (units of 1e-4) against the full beam width, formula, −Q²/12 and the geometric measurement.",
            plot.to_svg(),
        )],
        tables: vec![file(
            "beamwidth.csv",
            &format!("The numbers behind {}.", figures::SEED001_FIG2_BEAMWIDTH.file),
            csv(BEAM_HEADER, &row_json)?,
        )],
        rows: row_json,
        ..Study::default()
    })
}

// ------------------------------------------------------------------------------------
// threshold

const THRESH_HEADER: &[&str] = &[
    "threshold",
    "filter",
    "snr",
    "v_f_rel_err",
    "y0_err_m",
    "y0_rel_err",
    "y0_true_m",
    "r_rel_err",
    "r_true_m",
    "mu_err_deg",
    "duration_rel_err_rms",
    "passes",
    "failures",
];

fn threshold(s: &Scenario, opts: &AnalyzeOptions) -> anyhow::Result<Study> {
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
    let row_json = to_rows(&rows)?;
    Ok(Study {
        assessment: Some(assessment),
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
            csv(THRESH_HEADER, &row_json)?,
        )],
        rows: row_json,
        ..Study::default()
    })
}

// ------------------------------------------------------------------------------------
// filters

const FILTER_HEADER: &[&str] = &[
    "threshold",
    "filter",
    "duration_rel_err_rms",
    "duration_rel_err_mean",
    "v_f_rel_err",
    "seed_value",
    "snr",
    "snr_db",
    "passes",
    "failures",
    "switches_per_pass",
];

/// Horizontal spacing of the filters' markers within a threshold's cluster (threshold
/// units) in the `filters` figures.
const FILTER_DODGE: f64 = 0.022;

fn filters(s: &Scenario, opts: &AnalyzeOptions) -> anyhow::Result<Study> {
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
    let row_json = to_rows(&rows)?;
    Ok(Study {
        assessment: Some(assessment),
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
            csv(FILTER_HEADER, &row_json)?,
        )],
        rows: row_json,
        ..Study::default()
    })
}

// ------------------------------------------------------------------------------------
// interpolation

const INTERP_HEADER: &[&str] = &[
    "case",
    "method",
    "samples_per_pulse",
    "sample_rate_hz",
    "snr",
    "duration_rel_err_rms",
    "duration_rel_err_mean",
    "trials",
    "failures",
];

fn interpolation(s: &Scenario, opts: &AnalyzeOptions) -> anyhow::Result<Study> {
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
    let row_json = to_rows(&rows)?;
    Ok(Study {
        assessment: Some(assessment),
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
            csv(INTERP_HEADER, &row_json)?,
        )],
        rows: row_json,
        ..Study::default()
    })
}

// ------------------------------------------------------------------------------------
// signals

const SIGNALS_HEADER: &[&str] = &[
    "filter",
    "v_f_mps",
    "v_f_true_mps",
    "v_f_rel_err",
    "mu_deg",
    "mu_true_deg",
    "mu_err_deg",
    "r_m",
    "r_true_m",
    "switches",
];

/// The filters of seed 001 Fig. 6's panels, in the seed's order.
const SIGNAL_FILTERS: [FilterKind; 3] = [FilterKind::Narrow, FilterKind::Wide, FilterKind::Dual];

/// Seed 001 Fig. 6: the model signal (noise-free, from the beam pattern and the true
/// track), and the noisy signal after the narrow filter, the wide filter and the two with
/// Wald's test, each with the crossings found and the true ones.
fn signals(s: &Scenario, opts: &AnalyzeOptions) -> anyhow::Result<Study> {
    use radnav_transit::chain::{process, ChainConfig};
    use radnav_transit::geometry::Channel;
    use radnav_transit::pass::{simulate_scenario, ScenarioPass};
    let sim = simulate_scenario(s, opts.seed, 0)?;
    let pass = ScenarioPass::from_scenario(s)?;
    let noise_free = |ch: Channel, t: f64| match &pass {
        ScenarioPass::Straight(p) => p.noise_free(ch, t),
        ScenarioPass::Orbit(p) => p.noise_free(ch, t),
    };
    let cfg = ChainConfig::from_scenario(s);
    let offsets = s.offsets()?;
    let refs = [
        &sim.channels[0][..],
        &sim.channels[1][..],
        &sim.channels[2][..],
    ];
    let n = sim.channels[0].len();
    let step = (n / 1500).max(1);
    let truth = &sim.truth;
    let mut model = Plot::new(
        "Model signal: beam pattern along the true track (noise-free)",
        "time t (s)",
        "envelope (signal units)",
    );
    model.subtitle = format!(
        "seed 001 Fig. 6 a — {}, peak {:.3}, threshold {} of it (dashed)",
        s.name, truth.peak, truth.threshold
    );
    for (c, (ch, colour)) in Channel::ALL.iter().zip([BLUE, GREEN, PURPLE]).enumerate() {
        let pts: Vec<(f64, f64)> = (0..n)
            .step_by(step)
            .map(|k| {
                let t = sim.t0_s + k as f64 * sim.dt_s;
                (t, noise_free(*ch, t))
            })
            .collect();
        model.series.push(Series::new(
            format!("channel {}", c + 1),
            pts,
            Style::Line,
            colour,
        ));
    }
    let t_end = sim.t0_s + (n.saturating_sub(1)) as f64 * sim.dt_s;
    let level = truth.threshold * truth.peak;
    model.series.push(Series::new(
        "threshold",
        vec![(sim.t0_s, level), (t_end, level)],
        Style::Dashed,
        GREY,
    ));
    let mut figures = vec![file(
        figures::SEED001_FIG6A_MODEL_SIGNAL.file,
        "Fig. 6 a — the model signal of the three channels, from the beam pattern and the true track, with the threshold.",
        model.to_svg(),
    )];
    let mut rows = Vec::new();
    let mut dual = None;
    for ((kind, panel), name) in SIGNAL_FILTERS.iter().zip(["b", "c", "d"]).zip([
        figures::SEED001_FIG6B_NARROW,
        figures::SEED001_FIG6C_WIDE,
        figures::SEED001_FIG6D_DUAL,
    ]) {
        let out = process(refs, sim.t0_s, sim.dt_s, offsets, *kind, &cfg)?;
        figures.push(file(
            name.file,
            &format!(
                "Fig. 6 {panel} — the noisy envelope (grey) and the {} filter's output (colour) per channel, the threshold (dashed), the crossings found (red) and the true crossings (black, dashed).",
                kind.name()
            ),
            crate::transit_sim::plot_svg(&refs, sim.t0_s, sim.dt_s, &out, Some(&truth.times_s)),
        ));
        let tr = &out.track;
        rows.push(json!({
            "filter": kind.name(),
            "v_f_mps": tr.v_f_mps, "v_f_true_mps": truth.v_f_mps,
            "v_f_rel_err": tr.v_f_mps / truth.v_f_mps - 1.0,
            "mu_deg": tr.mu_deg, "mu_true_deg": truth.mu_deg,
            "mu_err_deg": tr.mu_deg - truth.mu_deg,
            "r_m": tr.r_m, "r_true_m": truth.r_m,
            "switches": out.switches(),
        }));
        if *kind == FilterKind::Dual {
            dual = Some(out);
        }
    }
    let dual = dual.context("the dual filter's panel")?;
    let tr = &dual.track;
    let v_f_err = tr.v_f_mps / truth.v_f_mps - 1.0;
    let mu_err = tr.mu_deg - truth.mu_deg;
    let (a_m, b_m) = (truth.a_m, truth.b_m);
    Ok(Study {
        assessment: Some(Assessment::new(
            Verdict::NoClaim,
            format!(
                "Fig. 6 shows signals, no numbers; here the dual filter's track has V_f {:+.2} % and μ {mu_err:+.2}° from the truth",
                100.0 * v_f_err
            ),
        )),
        title: "Echo signals: model, and noisy after the narrow, wide and dual filters (seed 001 Fig. 6)".into(),
        seed_claim: "Seed 001 Fig. 6: a model signal, a real signal recorded at low sensitivity, and the same signal after the narrow filter, after the wide filter and after the two with the sequential test; the track is recovered from the filtered signal.".into(),
        measured: format!(
            "One simulated pass of {} (SNR {}, seed {}) at threshold {}: with the dual filter V_f {:.1} m/s against {:.1} m/s true ({:+.2} %), μ {:.2}° against {:.2}° ({mu_err:+.2}°), {} switches between the filters.",
            s.name,
            s.signal.snr,
            opts.seed,
            cfg.threshold,
            tr.v_f_mps,
            truth.v_f_mps,
            100.0 * v_f_err,
            tr.mu_deg,
            truth.mu_deg,
            dual.switches()
        ),
        difference: "The seed's Fig. 6 b is a real recording; here the noisy signal is simulated (Rician envelope, SPEC B.5) at the stated SNR, so only the shape of the processing can be compared.".into(),
        parameters: json!({
            "pass": 0,
            "threshold": cfg.threshold,
            "a_m": a_m,
            "b_m": b_m,
            "filters": SIGNAL_FILTERS.iter().map(|k| k.name()).collect::<Vec<_>>(),
        }),
        figures,
        tables: vec![file(
            "signals.csv",
            "The track of the pass from each filter beside the truth.",
            csv(SIGNALS_HEADER, &rows)?,
        )],
        rows,
        ..Study::default()
    })
}

// ------------------------------------------------------------------------------------
// The command

fn cell_text(v: &Value) -> String {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => {
                if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
                    format!("{x:.4e}")
                } else {
                    format!("{x:.5}")
                }
            }
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        Value::Null => "-".into(),
        other => other.to_string(),
    }
}

/// `radnav transit analyze`.
pub fn run(args: AnalyzeArgs) -> anyhow::Result<ExitCode> {
    let d = AnalyzeOptions::default();
    let opts = AnalyzeOptions {
        preset: args.preset.clone(),
        scenario: args.scenario.clone(),
        seed: args.seed,
        passes: args.passes.unwrap_or(d.passes),
        trials: args.trials.unwrap_or(d.trials),
    };
    let st = study(&args.study, &opts)?;
    if let Some(dir) = &args.out {
        let stage = StagedDir::new(dir)?;
        let written = st.write(&stage.path())?;
        let shown: Vec<_> = written.iter().map(|p| stage.final_path(p)).collect();
        stage.commit()?;
        for p in shown {
            note!("wrote {}", p.display());
        }
    }
    if args.json {
        let mut summary = st.to_json();
        if args.out.is_none() {
            // Nothing was written: `files` lists only files that exist.
            summary["files"] = serde_json::json!([]);
        }
        outln!("{}", serde_json::to_string(&summary)?)?;
        return Ok(ExitCode::SUCCESS);
    }
    outln!("{}", st.title)?;
    let header: Vec<String> = match st.rows.first().and_then(Value::as_object) {
        Some(o) => o.keys().cloned().collect(),
        None => Vec::new(),
    };
    let table_header = match args.study.as_str() {
        "sensitivity" => SENS_HEADER,
        "beamwidth" => BEAM_HEADER,
        "threshold" => THRESH_HEADER,
        "filters" => FILTER_HEADER,
        "signals" => SIGNALS_HEADER,
        _ => INTERP_HEADER,
    };
    let cols: Vec<&str> = table_header
        .iter()
        .copied()
        .filter(|h| header.iter().any(|k| k == h))
        .collect();
    let mut out = String::new();
    for c in &cols {
        let _ = write!(out, "{:>14}", truncate(c, 13));
    }
    outln!("{out}")?;
    for r in &st.rows {
        let mut line = String::new();
        for c in &cols {
            let _ = write!(line, "{:>14}", cell_text(&r[*c]));
        }
        outln!("{line}")?;
    }
    outln!("\nseed:     {}", st.seed_claim)?;
    outln!("measured: {}", st.measured)?;
    outln!("note:     {}", st.difference)?;
    Ok(ExitCode::SUCCESS)
}

fn truncate(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_columns_match_the_rows() {
        let o = AnalyzeOptions {
            passes: 1,
            trials: 20,
            ..AnalyzeOptions::default()
        };
        for (name, header) in [
            ("sensitivity", SENS_HEADER),
            ("beamwidth", BEAM_HEADER),
            ("interpolation", INTERP_HEADER),
        ] {
            let st = study(name, &o).unwrap();
            let keys: Vec<String> = st.rows[0].as_object().unwrap().keys().cloned().collect();
            assert_eq!(keys.len(), header.len(), "{name}");
            for h in header {
                assert!(keys.iter().any(|k| k == h), "{name}: {h}");
            }
            assert_eq!(st.tables[0].contents.lines().count(), st.rows.len() + 1);
        }
        let e = study("nope", &o).unwrap_err().to_string();
        assert!(
            e.contains("sensitivity") && e.contains("interpolation"),
            "{e}"
        );
    }
}
