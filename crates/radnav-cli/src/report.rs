//! `radnav report`: run the seed presets of both systems and write one self-contained
//! `index.html` — every figure inline (SVG as a data URI, no network, no fonts needed)
//! and also beside it as files, each seed claim next to radnav's measured figure and the
//! difference explained. It is docs/REPRODUCTION.md made live: the numbers on the page
//! are computed by the run that wrote it.
//!
//! The page carries a small script that, once the page has loaded, counts the figures
//! that decoded and the tables present and writes the counts into `#radnav-check`; the
//! headless-browser test (tests/report.rs) reads them back.

use crate::staging::StagedDir;
use crate::study::{Study, StudyFile};
use anyhow::{bail, Context};
use clap::Args;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// `radnav report` options.
#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Output directory (created if absent; index.html and the figure/CSV files replaced,
    /// other files kept). The files are moved in together when complete: a failed run
    /// leaves the directory as it was.
    #[arg(long, default_value = "radnav-report")]
    pub out: PathBuf,
    /// Seed of every random stream in the report.
    #[arg(long, default_value = "1")]
    pub seed: u64,
    /// Descents in the live statistical trial (SPEC A.7.3; the seed ran 200 000).
    #[arg(long, default_value = "200")]
    pub descents: u64,
    /// Smaller budgets everywhere (for tests and a first look); the page says so.
    #[arg(long)]
    pub quick: bool,
    /// Print the summary as one compact JSON line (last on stdout).
    #[arg(long)]
    pub json: bool,
}

/// A part of the report: one seed paper.
pub struct Section {
    /// Anchor id, e.g. `seed-000`.
    pub id: String,
    /// Heading.
    pub title: String,
    /// One paragraph of context.
    pub intro: String,
    /// The studies, each with the seed figure it reproduces.
    pub items: Vec<Item>,
}

/// One study placed in the report.
pub struct Item {
    /// The seed's figure or table (e.g. "Fig. 4–7", "Table").
    pub seed_ref: String,
    /// The study.
    pub study: Study,
    /// The command that reproduces it on its own.
    pub command: String,
}

/// Everything the page needs.
pub struct Report {
    /// Sections in order.
    pub sections: Vec<Section>,
    /// Seed used.
    pub seed: u64,
    /// Quick mode?
    pub quick: bool,
    /// Wall time per study, seconds (name, s).
    pub timings: Vec<(String, f64)>,
}

pub fn run(args: &ReportArgs) -> anyhow::Result<ExitCode> {
    if args.descents == 0 {
        bail!("--descents: must be at least 1");
    }
    let t0 = Instant::now();
    let report = build(args)?;
    let stage = StagedDir::new(&args.out)?;
    let written = write(&report, &stage.path())?;
    stage.commit()?;
    let figures: usize = report
        .sections
        .iter()
        .flat_map(|s| &s.items)
        .map(|i| i.study.figures.len())
        .sum();
    let summary = json!({
        "index": args.out.join("index.html").display().to_string(),
        "files": written.len(),
        "figures": figures,
        "studies": report.sections.iter().flat_map(|s| &s.items).map(|i| format!("{}/{}", i.study.system, i.study.name)).collect::<Vec<_>>(),
        "seed": args.seed,
        "quick": args.quick,
        "wall_s": t0.elapsed().as_secs_f64(),
    });
    if args.json {
        outln!("{}", serde_json::to_string(&summary)?)?;
    } else {
        outln!(
            "wrote {} ({} figures, {} files) in {:.1} s",
            args.out.join("index.html").display(),
            figures,
            written.len(),
            t0.elapsed().as_secs_f64()
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Run every study of the report.
fn build(args: &ReportArgs) -> anyhow::Result<Report> {
    let mut timings = Vec::new();
    let mut timed = |name: &str, f: &mut dyn FnMut() -> anyhow::Result<Study>| {
        note!("report: {name} …");
        let t = Instant::now();
        let s = f().with_context(|| format!("report study {name}"))?;
        timings.push((name.to_string(), t.elapsed().as_secs_f64()));
        anyhow::Ok(s)
    };
    let lopts = crate::lander_analyze::AnalyzeOptions {
        seed: args.seed,
        trials: if args.quick { 2_000 } else { 20_000 },
        ..crate::lander_analyze::AnalyzeOptions::default()
    };
    let lander_study = |name: &str, seed_ref: &str| -> (String, String, String) {
        (
            name.to_string(),
            seed_ref.to_string(),
            format!(
                "radnav lander analyze {name} --seed {} --trials {} --out DIR",
                lopts.seed, lopts.trials
            ),
        )
    };
    let mut lander_items = Vec::new();
    for (name, seed_ref, command) in [
        lander_study("descent", "Fig. 1, 3–7"),
        lander_study("unambiguous-range", "§2, n_max (SPEC A.7.1)"),
        lander_study(
            "success",
            "§2, probability of correct resolution (SPEC A.4)",
        ),
    ] {
        lander_items.push(Item {
            seed_ref,
            study: timed(&format!("lander/{name}"), &mut || {
                crate::lander_analyze::study(&name, &lopts)
            })?,
            command,
        });
    }
    lander_items.push(Item {
        seed_ref: "§5, statistical trial (SPEC A.7.3)".into(),
        study: timed("lander/trial", &mut || trial_study(args))?,
        command: format!(
            "radnav lander montecarlo --preset paper-2mps --descents {} --seed {} --method seed --json",
            args.descents, args.seed
        ),
    });
    let topts = crate::transit_analyze::AnalyzeOptions {
        seed: args.seed,
        passes: if args.quick { 8 } else { 50 },
        trials: if args.quick { 300 } else { 2000 },
        ..crate::transit_analyze::AnalyzeOptions::default()
    };
    let mut transit_items = Vec::new();
    for (name, seed_ref) in [
        ("sensitivity", "Fig. 1"),
        ("beamwidth", "Fig. 2"),
        ("threshold", "Fig. 3"),
        ("filters", "table of duration errors (§4)"),
        (
            "interpolation",
            "eq. 22–23, interpolation of crossing times",
        ),
    ] {
        transit_items.push(Item {
            seed_ref: seed_ref.into(),
            study: timed(&format!("transit/{name}"), &mut || {
                crate::transit_analyze::study(name, &topts)
            })?,
            command: format!(
                "radnav transit analyze {name} --seed {} --passes {} --trials {} --out DIR",
                topts.seed, topts.passes, topts.trials
            ),
        });
    }
    transit_items.push(Item {
        seed_ref: "Fig. 6".into(),
        study: timed("transit/signals", &mut || signals_study(args.seed))?,
        command: format!(
            "radnav transit simulate --preset paper --seed {s} --out pass && radnav transit process pass/echoes.csv --a-m A --b-m B --threshold 0.5 --filter dual --plot",
            s = args.seed
        ),
    });
    Ok(Report {
        sections: vec![
            Section {
                id: "seed-000".into(),
                title: "Seed 000 — the four-beam lunar-landing radar (Part A)".into(),
                intro: "Phase ranging on four modulation frequencies, the range ambiguity resolved by the seed's scan (SPEC A.4 a), descents of the preset scenarios and the statistical trial.".into(),
                items: lander_items,
            },
            Section {
                id: "seed-001".into(),
                title: "Seed 001 — the three-beam transit radar (Part B)".into(),
                intro: "An object crossing three fixed, overlapping receive beams: the track from six crossing times (SPEC B.2), the error analysis (B.8) and the echo signal chain with two Kalman filters chosen by Wald's test (B.5–B.7).".into(),
                items: transit_items,
            },
        ],
        seed: args.seed,
        quick: args.quick,
        timings,
    })
}

/// The live statistical trial, run through the public `lander montecarlo` command (the
/// same path a user's script takes), so the page shows exactly what the CLI reports.
fn trial_study(args: &ReportArgs) -> anyhow::Result<Study> {
    let exe = std::env::current_exe().context("locating the radnav binary")?;
    let descents = if args.quick {
        args.descents.min(20)
    } else {
        args.descents
    };
    let out = std::process::Command::new(&exe)
        .args([
            "lander",
            "montecarlo",
            "--preset",
            "paper-2mps",
            "--method",
            "seed",
        ])
        .args(["--descents", &descents.to_string()])
        .args(["--seed", &args.seed.to_string(), "--json"])
        .output()
        .with_context(|| format!("running {} lander montecarlo", exe.display()))?;
    if !out.status.success() {
        bail!(
            "lander montecarlo failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout
        .lines()
        .last()
        .context("lander montecarlo printed nothing")?;
    let v: Value = serde_json::from_str(last).context("lander montecarlo --json output")?;
    let num = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    let mut rows = Vec::new();
    for pair in ["f1f2", "f2f3", "f3f1"] {
        let p = &v["by_pair"][pair];
        rows.push(json!({
            "pair": pair,
            "measurements": p["measurements"],
            "errors": p["errors"],
            "predicted_errors": p["predicted_errors"],
        }));
    }
    rows.push(json!({
        "pair": "all (f4 slots included)",
        "measurements": v["measurements"],
        "errors": v["resolution_errors"],
        "predicted_errors": v["predicted_errors"],
    }));
    let mut csv = String::from("pair,measurements,errors,predicted_errors\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{}",
            r["pair"].as_str().unwrap_or(""),
            r["measurements"],
            r["errors"],
            r["predicted_errors"]
        );
    }
    let ci = &v["failure_rate_ci95"];
    let f12 = &v["by_pair"]["f1f2"];
    let measured = format!(
        "{} descents (4 beams, seed {}): {} resolution errors in {} measurements, failure rate {:.3e} (95 % CI [{:.2e}, {:.2e}]). On (f1,f2), where the Δ test decides, {} errors against {:.1} predicted by the SPEC A.4 pair formula; summed over all pairs the formula gives {:.1}, an upper bound for the seed's scan, which falls back on D_last on (f2,f3) and (f3,f1). Premature f4 switches: {}; {:.1} s on {} threads.",
        descents,
        args.seed,
        v["resolution_errors"],
        v["measurements"],
        num("failure_rate"),
        ci[0].as_f64().unwrap_or(f64::NAN),
        ci[1].as_f64().unwrap_or(f64::NAN),
        f12["errors"],
        f12["predicted_errors"].as_f64().unwrap_or(f64::NAN),
        num("predicted_errors"),
        v["premature_f4_switches"],
        num("wall_s"),
        v["threads"],
    );
    Ok(Study {
        name: "trial".into(),
        system: "lander".into(),
        title: "Statistical trial of the seed's resolver on paper-2mps".into(),
        rows,
        figures: vec![],
        tables: vec![StudyFile {
            name: "trial.csv".into(),
            caption: "Measurements, resolution errors and predicted errors per frequency pair".into(),
            contents: csv,
        }],
        seed_claim: "200 000 descents from 4500 m at 2 m/s, 2 809 400 000 measurements, zero resolution errors (seed 000 §5).".into(),
        measured,
        difference: "Under the noise model of SPEC A.3 (σ_rel = 0.01) the seed's scan fails now and then on (f1,f2), where the Δ test decides, at the rate the A.4 pair formula predicts; zero errors in 2.8e9 measurements would bound the rate below 1.1e-9, which the model does not support. The full 200 000-descent four-beam trial (docs/REPRODUCTION.md) measured 1 323 errors in 1.098e10 measurements, CI [1.14e-7, 1.27e-7]; the seed's count of 14 047 per descent is one beam at 0.160 s, not the 163.968 ms cycle (13 722).".into(),
        parameters: json!({"descents": descents, "seed": args.seed, "method": "seed", "preset": "paper-2mps", "beams": 4, "summary": v}),
    })
}

/// Seed 001 Fig. 6: the model signal (noise-free, from the beam pattern and the track),
/// the noisy signal, and the signal after the dual filter with the crossings marked.
fn signals_study(seed: u64) -> anyhow::Result<Study> {
    use radnav_transit::chain::{process, ChainConfig, FilterKind};
    use radnav_transit::pass::{simulate_scenario, StraightPass};
    use radnav_transit::scenario::Scenario;
    let s = Scenario::paper();
    let sim = simulate_scenario(&s, seed, 0)?;
    let pass = StraightPass::from_scenario(&s)?;
    let cfg = ChainConfig::from_scenario(&s);
    let offsets = s.offsets()?;
    let refs = [
        &sim.channels[0][..],
        &sim.channels[1][..],
        &sim.channels[2][..],
    ];
    let out = process(refs, sim.t0_s, sim.dt_s, offsets, FilterKind::Dual, &cfg)?;
    let n = sim.channels[0].len();
    let step = (n / 1500).max(1);
    let colours = ["#1f77b4", "#2ca02c", "#9467bd"];
    let mut series = Vec::new();
    for (c, ch) in radnav_transit::geometry::Channel::ALL.iter().enumerate() {
        let pts: Vec<(f64, f64)> = (0..n)
            .step_by(step)
            .map(|k| {
                let t = sim.t0_s + k as f64 * sim.dt_s;
                (t, pass.noise_free(*ch, t))
            })
            .collect();
        series.push(radnav_io::svg::Series::new(
            format!("channel {}", c + 1),
            pts,
            radnav_io::svg::Style::Line,
            colours[c],
        ));
    }
    let mut plot = radnav_io::svg::Plot::new(
        "Model signal: beam pattern along the true track (noise-free)",
        "time t (s)",
        "envelope (signal units)",
    );
    plot.subtitle = format!("preset paper, SNR {}", s.signal.snr);
    plot.series = series;
    let model = plot.to_svg();
    let processed = crate::transit_sim::plot_svg(&refs, sim.t0_s, sim.dt_s, &out);
    let tr = &out.track;
    let truth = &sim.truth;
    let v_f_err = tr.v_f_mps / truth.v_f_mps - 1.0;
    let mu_err = tr.mu_deg - truth.mu_deg;
    let rows = vec![json!({
        "filter": "dual",
        "v_f_mps": tr.v_f_mps, "v_f_true_mps": truth.v_f_mps, "v_f_rel_err": v_f_err,
        "mu_deg": tr.mu_deg, "mu_true_deg": truth.mu_deg, "mu_err_deg": mu_err,
        "r_m": tr.r_m, "times_s": out.times_s,
    })];
    Ok(Study {
        name: "signals".into(),
        system: "transit".into(),
        title: "Echo signals: model, noisy, and after the dual filter".into(),
        rows,
        figures: vec![
            StudyFile {
                name: radnav_io::figures::SEED001_FIG6A_MODEL_SIGNAL.file.into(),
                caption: "Fig. 6 a — the model signal of the three channels computed from the beam pattern and the true track.".into(),
                contents: model,
            },
            StudyFile {
                name: radnav_io::figures::SEED001_FIG6BC_PROCESSED_SIGNALS.file.into(),
                caption: "Fig. 6 b, c — the noisy envelope (grey) and the dual-filter output (colour) per channel, the threshold (dashed) and the six crossing times (red).".into(),
                contents: processed,
            },
        ],
        tables: vec![],
        seed_claim: "Fig. 6: a model signal, a real signal recorded at low sensitivity, and the same signal after the two Kalman filters with the sequential test; the track is recovered from the filtered signal.".into(),
        measured: format!(
            "One simulated pass of preset paper (SNR {}, seed {seed}) with the dual filter at threshold {}: V_f {:.1} m/s against {:.1} m/s true ({:+.2} %), μ {:.2}° against {:.2}° ({:+.2}°).",
            s.signal.snr, cfg.threshold, tr.v_f_mps, truth.v_f_mps, 100.0 * v_f_err, tr.mu_deg, truth.mu_deg, mu_err
        ),
        difference: "The seed's Fig. 6 b is a real recording; here the noisy signal is simulated (Rician envelope, SPEC B.5) at the stated SNR, so only the shape of the processing can be compared.".into(),
        parameters: json!({"preset": "paper", "seed": seed, "snr": s.signal.snr, "threshold": cfg.threshold}),
    })
}

/// Escape text for HTML.
fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => o.push(c),
        }
    }
    o
}

/// Standard base64 (RFC 4648, with padding), for data URIs.
pub fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        o.push(T[(n >> 18) as usize & 63] as char);
        o.push(T[(n >> 12) as usize & 63] as char);
        o.push(if chunk.len() > 1 {
            T[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        o.push(if chunk.len() > 2 {
            T[n as usize & 63] as char
        } else {
            '='
        });
    }
    o
}

/// A JSON value as a table cell.
fn cell(v: &Value) -> String {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => {
                if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) {
                    format!("{x:.4e}")
                } else {
                    format!("{x:.6}")
                        .trim_end_matches('0')
                        .trim_end_matches('.')
                        .to_string()
                }
            }
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        Value::Null => "—".into(),
        Value::Array(a) => format!("[{}]", a.iter().map(cell).collect::<Vec<_>>().join(", ")),
        other => other.to_string(),
    }
}

/// The rows of a study as an HTML table (columns: the union of keys, first-seen order).
fn rows_table(rows: &[Value]) -> String {
    let mut cols: Vec<String> = Vec::new();
    for r in rows {
        if let Value::Object(m) = r {
            for k in m.keys() {
                if !cols.contains(k) {
                    cols.push(k.clone());
                }
            }
        }
    }
    let mut s = String::from("<table class=\"rows\"><thead><tr>");
    for c in &cols {
        let _ = write!(s, "<th>{}</th>", esc(c));
    }
    s.push_str("</tr></thead><tbody>");
    for r in rows {
        s.push_str("<tr>");
        for c in &cols {
            let _ = write!(s, "<td>{}</td>", esc(&cell(&r[c.as_str()])));
        }
        s.push_str("</tr>");
    }
    s.push_str("</tbody></table>");
    s
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:2px solid #1f77b4;padding-bottom:.2em;margin-top:2em}h3{margin-top:1.6em}
table{border-collapse:collapse;margin:.6em 0;font-size:.88em}th,td{border:1px solid #ccc;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f0f4f8}table.claims td:first-child{white-space:nowrap;font-weight:bold}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.9em;color:#444}
code{background:#f4f4f4;padding:0 .2em}details{margin:.5em 0}.meta{color:#666;font-size:.9em}";

/// Render the page; figure ids are `fig-SYSTEM-STUDY-K`.
pub fn render(report: &Report) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>radnav reproduction report</title><style>{STYLE}</style></head><body>\n"
    );
    let _ = writeln!(
        h,
        "<h1>radnav reproduction report</h1><p class=\"meta\">radnav {} · seed {} · {} · every number on this page was computed by the run that wrote it (<code>radnav report --seed {}{}</code>).</p>",
        env!("CARGO_PKG_VERSION"),
        report.seed,
        if report.quick { "QUICK mode: reduced budgets, wider intervals" } else { "full budgets" },
        report.seed,
        if report.quick { " --quick" } else { "" }
    );
    // Summary table.
    h.push_str("<h2 id=\"summary\">Summary</h2><table class=\"summary\"><thead><tr><th>seed figure</th><th>study</th><th>seed claim</th><th>radnav measured</th></tr></thead><tbody>");
    for sec in &report.sections {
        for it in &sec.items {
            let _ = write!(
                h,
                "<tr><td>{} {}</td><td><a href=\"#{}-{}\">{}</a></td><td>{}</td><td>{}</td></tr>",
                esc(&sec.id.replace("seed-", "seed ")),
                esc(&it.seed_ref),
                esc(&it.study.system),
                esc(&it.study.name),
                esc(&it.study.title),
                esc(&it.study.seed_claim),
                esc(&it.study.measured)
            );
        }
    }
    h.push_str("</tbody></table>\n");
    for sec in &report.sections {
        let _ = writeln!(
            h,
            "<h2 id=\"{}\">{}</h2><p>{}</p>",
            esc(&sec.id),
            esc(&sec.title),
            esc(&sec.intro)
        );
        for it in &sec.items {
            let st = &it.study;
            let _ = write!(
                h,
                "<section class=\"study\" id=\"{sys}-{name}\"><h3>{title} <span class=\"meta\">(seed {r})</span></h3>",
                sys = esc(&st.system),
                name = esc(&st.name),
                title = esc(&st.title),
                r = esc(&it.seed_ref)
            );
            let _ = write!(
                h,
                "<table class=\"claims\"><tr><td>seed claim</td><td>{}</td></tr><tr><td>radnav measured</td><td>{}</td></tr><tr><td>difference</td><td>{}</td></tr><tr><td>reproduce</td><td><code>{}</code></td></tr></table>",
                esc(&st.seed_claim),
                esc(&st.measured),
                esc(&st.difference),
                esc(&it.command)
            );
            for (k, f) in st.figures.iter().enumerate() {
                let _ = write!(
                    h,
                    "<figure id=\"fig-{}-{}-{k}\"><img alt=\"{}\" src=\"data:image/svg+xml;base64,{}\"><figcaption>{} <a href=\"{}\">{}</a></figcaption></figure>",
                    esc(&st.system),
                    esc(&st.name),
                    esc(&f.caption),
                    base64(f.contents.as_bytes()),
                    esc(&f.caption),
                    esc(&file_path(st, &f.name)),
                    esc(&f.name)
                );
            }
            if !st.rows.is_empty() {
                let open = if st.rows.len() <= 12 { " open" } else { "" };
                let _ = write!(
                    h,
                    "<details{open}><summary>numbers behind the figure ({} rows{})</summary>{}</details>",
                    st.rows.len(),
                    st.tables
                        .iter()
                        .map(|t| format!(", <a href=\"{}\">{}</a>", esc(&file_path(st, &t.name)), esc(&t.name)))
                        .collect::<String>(),
                    rows_table(&st.rows)
                );
            }
            if !st.parameters.is_null() {
                let _ = write!(
                    h,
                    "<details><summary>parameters</summary><pre>{}</pre></details>",
                    esc(&serde_json::to_string_pretty(&st.parameters).unwrap_or_default())
                );
            }
            h.push_str("</section>\n");
        }
    }
    h.push_str("<h2 id=\"timings\">Run</h2><table><thead><tr><th>study</th><th>wall time (s)</th></tr></thead><tbody>");
    for (n, t) in &report.timings {
        let _ = write!(h, "<tr><td>{}</td><td>{t:.2}</td></tr>", esc(n));
    }
    h.push_str("</tbody></table>\n");
    h.push_str("<div id=\"radnav-check\"></div>\n<script>\nwindow.addEventListener('load', function () {\n  var imgs = Array.prototype.slice.call(document.images);\n  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; });\n  var c = document.getElementById('radnav-check');\n  c.setAttribute('data-images', String(imgs.length));\n  c.setAttribute('data-loaded', String(ok.length));\n  c.setAttribute('data-tables', String(document.querySelectorAll('table').length));\n  c.setAttribute('data-failed', imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); }).map(function (i) { return i.parentNode.id; }).join(' '));\n});\n</script>\n</body></html>\n");
    h
}

/// Where a study's file goes, relative to index.html.
fn file_path(st: &Study, name: &str) -> String {
    format!("{}/{}", st.system, name)
}

/// Write index.html, report.json and every study's files (under `<system>/`).
fn write(report: &Report, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    let mut written = Vec::new();
    let mut studies = Vec::new();
    for it in report.sections.iter().flat_map(|s| &s.items) {
        written.extend(it.study.write(&dir.join(&it.study.system))?);
        studies.push(it.study.to_json());
    }
    let index = dir.join("index.html");
    std::fs::write(&index, render(report))
        .with_context(|| format!("cannot write {}", index.display()))?;
    written.push(index);
    let j = dir.join("report.json");
    let v = json!({"seed": report.seed, "quick": report.quick, "studies": studies});
    std::fs::write(&j, serde_json::to_string_pretty(&v)? + "\n")
        .with_context(|| format!("cannot write {}", j.display()))?;
    written.push(j);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o, "{i:?}");
        }
    }

    #[test]
    fn html_is_escaped() {
        assert_eq!(esc("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }

    #[test]
    fn page_has_one_figure_element_per_figure_and_the_claims() {
        let st = Study {
            name: "demo".into(),
            system: "transit".into(),
            title: "Demo <1>".into(),
            rows: vec![json!({"x": 1.5, "y": 2e-9})],
            figures: vec![
                StudyFile {
                    name: "a.svg".into(),
                    caption: "A".into(),
                    contents: "<svg xmlns=\"http://www.w3.org/2000/svg\"/>".into(),
                },
                StudyFile {
                    name: "b.svg".into(),
                    caption: "B".into(),
                    contents: "<svg xmlns=\"http://www.w3.org/2000/svg\"/>".into(),
                },
            ],
            seed_claim: "claim".into(),
            measured: "measured".into(),
            difference: "difference".into(),
            ..Study::default()
        };
        let r = Report {
            sections: vec![Section {
                id: "seed-001".into(),
                title: "T".into(),
                intro: "I".into(),
                items: vec![Item {
                    seed_ref: "Fig. 1".into(),
                    study: st,
                    command: "radnav x".into(),
                }],
            }],
            seed: 1,
            quick: true,
            timings: vec![],
        };
        let h = render(&r);
        assert_eq!(h.matches("<figure ").count(), 2);
        assert!(h.contains("id=\"fig-transit-demo-1\""));
        assert!(h.contains("Demo &lt;1&gt;"));
        assert!(h.contains("2.0000e-9"));
        assert!(h.contains("<td>1.5</td>"));
        // Self-contained: nothing is fetched from a network.
        assert!(!h.contains("src=\"http") && !h.contains("href=\"http"));
    }
}
