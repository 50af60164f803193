//! `radnav report`: run the seed presets of both systems and write one self-contained
//! `index.html` — every figure inline (SVG as a data URI, no network, no fonts needed)
//! and also beside it as files, each seed claim next to radnav's measured figure and the
//! difference explained. It is docs/REPRODUCTION.md made live: the measured numbers, the
//! figures and the tables on the page are computed by the run that wrote it; the seeds'
//! claims, SPEC's predictions and the rows marked "quoted" cite their sources.
//!
//! Every study has a verdict against the seed (`reproduced`, `differs`, `not reproduced`,
//! `no claim`) with a one-line reason, the seed figures it stands for, and the shell
//! commands that regenerate its files on their own (`report.json`: `verdict`,
//! `verdict_reason`, `seed_figures`, `reproduce`). Those commands run as pasted from any
//! directory and write under `radnav-repro/`, each file at the same path relative to it
//! as in the report's directory (`lander/…`, `transit/…`).
//!
//! The page carries a small script that, once the page has loaded, counts the figures
//! that decoded and the tables present, measures whether anything reaches past the
//! window's right edge (wide tables scroll inside their own box), and writes the results
//! into `#radnav-check`; the headless-browser test (tests/report.rs) reads them back.

use crate::staging::StagedDir;
use crate::study::{Assessment, Study, StudyFile, Verdict};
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
    /// Run only this study, as SYSTEM/STUDY (e.g. `lander/trial`); repeat for more.
    /// The page and report.json then hold only those studies.
    #[arg(long, value_name = "SYSTEM/STUDY")]
    pub only: Vec<String>,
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
    /// The seed's figure or table in words (e.g. "Fig. 1, 3–7", "table after Fig. 6").
    pub seed_ref: String,
    /// The seed figures the study stands for, as `SEED:FIGURE` (`000:4`, `001:table`).
    pub seed_figures: Vec<String>,
    /// The study.
    pub study: Study,
    /// Its verdict against the seed.
    pub assessment: Assessment,
    /// Shell commands that regenerate the study's files on their own, as pasted, from any
    /// directory (with `radnav` on PATH), under `radnav-repro/`.
    pub reproduce: Vec<String>,
    /// A sentence quoted from the docs (not computed by this run), with its source.
    pub quoted: Option<String>,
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

/// How a study of the report is computed.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Runner {
    /// `radnav lander analyze NAME`.
    LanderAnalyze,
    /// The statistical trial (`radnav lander montecarlo`).
    Trial,
    /// `radnav transit analyze NAME`.
    TransitAnalyze,
}

/// One study of the report and the seed figures it stands for.
struct Planned {
    system: &'static str,
    name: &'static str,
    runner: Runner,
    seed_ref: &'static str,
    seed_figures: &'static [&'static str],
}

/// The report's studies, in page order.
const PLAN: &[Planned] = &[
    Planned {
        system: "lander",
        name: "descent",
        runner: Runner::LanderAnalyze,
        seed_ref: "Fig. 1, 3–7",
        seed_figures: &["000:1", "000:3", "000:4", "000:5", "000:6", "000:7"],
    },
    Planned {
        system: "lander",
        name: "unambiguous-range",
        runner: Runner::LanderAnalyze,
        seed_ref: "§2, n_max (SPEC A.7.1)",
        seed_figures: &["000:§2"],
    },
    Planned {
        system: "lander",
        name: "success",
        runner: Runner::LanderAnalyze,
        seed_ref: "no figure; SPEC A.4's failure probability",
        seed_figures: &[],
    },
    Planned {
        system: "lander",
        name: "trial",
        runner: Runner::Trial,
        seed_ref: "§6, statistical trial (SPEC A.7.3)",
        seed_figures: &["000:§6"],
    },
    Planned {
        system: "transit",
        name: "sensitivity",
        runner: Runner::TransitAnalyze,
        seed_ref: "Fig. 1",
        seed_figures: &["001:1"],
    },
    Planned {
        system: "transit",
        name: "beamwidth",
        runner: Runner::TransitAnalyze,
        seed_ref: "Fig. 2",
        seed_figures: &["001:2"],
    },
    Planned {
        system: "transit",
        name: "threshold",
        runner: Runner::TransitAnalyze,
        seed_ref: "Fig. 3",
        seed_figures: &["001:3"],
    },
    Planned {
        system: "transit",
        name: "filters",
        runner: Runner::TransitAnalyze,
        seed_ref: "table of duration errors (after Fig. 6)",
        seed_figures: &["001:table"],
    },
    Planned {
        system: "transit",
        name: "interpolation",
        runner: Runner::TransitAnalyze,
        seed_ref: "eq. 22–23, interpolation of crossing times",
        seed_figures: &["001:eq. 22", "001:eq. 23"],
    },
    Planned {
        system: "transit",
        name: "signals",
        runner: Runner::TransitAnalyze,
        seed_ref: "Fig. 6",
        seed_figures: &["001:6"],
    },
];

/// The directory every reproduce command writes under (relative to where it runs).
pub const REPRODUCE_DIR: &str = "radnav-repro";

/// Check `--only` against the plan: the selected studies, in page order.
fn selected(only: &[String]) -> anyhow::Result<Vec<&'static Planned>> {
    let known: Vec<String> = PLAN
        .iter()
        .map(|p| format!("{}/{}", p.system, p.name))
        .collect();
    for o in only {
        if !known.contains(o) {
            bail!(
                "--only: unknown study {o:?}; valid studies: {}",
                known.join(", ")
            );
        }
    }
    Ok(PLAN
        .iter()
        .zip(&known)
        .filter(|(_, k)| only.is_empty() || only.contains(k))
        .map(|(p, _)| p)
        .collect())
}

/// Run every selected study of the report.
fn build(args: &ReportArgs) -> anyhow::Result<Report> {
    let plan = selected(&args.only)?;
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
    let topts = crate::transit_analyze::AnalyzeOptions {
        seed: args.seed,
        passes: if args.quick { 8 } else { 50 },
        trials: if args.quick { 300 } else { 2000 },
        ..crate::transit_analyze::AnalyzeOptions::default()
    };
    let quick = if args.quick { " --quick" } else { "" };
    let mut lander_items = Vec::new();
    let mut transit_items = Vec::new();
    for p in plan {
        let label = format!("{}/{}", p.system, p.name);
        let (study, reproduce, quoted) = match p.runner {
            Runner::LanderAnalyze => (
                timed(&label, &mut || crate::lander_analyze::study(p.name, &lopts))?,
                vec![format!(
                    "radnav lander analyze {} --seed {} --trials {} --out {REPRODUCE_DIR}/lander",
                    p.name, lopts.seed, lopts.trials
                )],
                None,
            ),
            Runner::Trial => (
                timed(&label, &mut || trial_study(args))?,
                vec![format!(
                    "radnav report --only lander/trial --seed {} --descents {}{quick} --out {REPRODUCE_DIR}",
                    args.seed, args.descents
                )],
                Some(TRIAL_QUOTED.to_string()),
            ),
            Runner::TransitAnalyze => {
                let study = timed(&label, &mut || crate::transit_analyze::study(p.name, &topts))?;
                let mut reproduce = vec![format!(
                    "radnav transit analyze {} --seed {} --passes {} --trials {} --out {REPRODUCE_DIR}/transit",
                    p.name, topts.seed, topts.passes, topts.trials
                )];
                if p.name == "signals" {
                    reproduce.push(one_pass_commands(&study, topts.seed));
                }
                (study, reproduce, None)
            }
        };
        let assessment = match &study.assessment {
            Some(a) => a.clone(),
            None => lander_assessment(&study)?,
        };
        let item = Item {
            seed_ref: p.seed_ref.to_string(),
            seed_figures: p.seed_figures.iter().map(|f| f.to_string()).collect(),
            study,
            assessment,
            reproduce,
            quoted,
        };
        if p.system == "lander" {
            lander_items.push(item);
        } else {
            transit_items.push(item);
        }
    }
    let mut sections = Vec::new();
    if !lander_items.is_empty() {
        sections.push(Section {
            id: "seed-000".into(),
            title: "Seed 000 — the four-beam lunar-landing radar (Part A)".into(),
            intro: "Phase ranging on four modulation frequencies, the range ambiguity resolved by the seed's scan (SPEC A.4 a), descents of the preset scenarios and the statistical trial.".into(),
            items: lander_items,
        });
    }
    if !transit_items.is_empty() {
        sections.push(Section {
            id: "seed-001".into(),
            title: "Seed 001 — the three-beam transit radar (Part B)".into(),
            intro: "An object crossing three fixed, overlapping receive beams: the track from six crossing times (SPEC B.2), the error analysis (B.8) and the echo signal chain with two Kalman filters chosen by Wald's test (B.5–B.7).".into(),
            items: transit_items,
        });
    }
    Ok(Report {
        sections,
        seed: args.seed,
        quick: args.quick,
        timings,
    })
}

/// The pass of the `signals` study through the public commands: simulate it, then process
/// the echoes with the dual filter against its truth, with a plot.
fn one_pass_commands(signals: &Study, seed: u64) -> String {
    let p = &signals.parameters;
    let dir = format!("{REPRODUCE_DIR}/pass");
    format!(
        "radnav transit simulate --preset paper --seed {seed} --out {dir} && radnav transit process {dir}/echoes.csv --a-m {} --b-m {} --threshold {} --filter dual --truth {dir}/truth.json --plot {dir}/echoes-dual.svg",
        p["a_m"], p["b_m"], p["threshold"]
    )
}

/// The verdict of a lander study from its rows (the lander studies do not assess
/// themselves).
fn lander_assessment(st: &Study) -> anyhow::Result<Assessment> {
    let num = |r: &Value, k: &str| r[k].as_f64().unwrap_or(f64::NAN);
    match st.name.as_str() {
        "descent" => {
            // The seed's "about 450 m near 4000 m": the largest range error of the bands
            // from 4000 m up, over both descents.
            let top = st
                .rows
                .iter()
                .filter(|r| num(r, "band_lo_m") >= 4000.0)
                .map(|r| num(r, "range_err_max_m"))
                .filter(|x| x.is_finite())
                .fold(f64::NAN, f64::max);
            if !top.is_finite() {
                bail!("descent study: no band from 4000 m up with a range error");
            }
            Ok(if (top - 450.0).abs() <= 100.0 {
                Assessment::new(
                    Verdict::Reproduced,
                    format!(
                        "largest range error from 4000 m up is {top:.0} m, near the seed's 450 m"
                    ),
                )
            } else {
                Assessment::new(
                    Verdict::NotReproduced,
                    format!("largest range error from 4000 m up is {top:.0} m, not about 450 m (the seed's 450 m is the disagreement of two residues)"),
                )
            })
        }
        "unambiguous-range" => {
            let pair = st
                .rows
                .iter()
                .find(|r| {
                    r["pair"].as_str().is_some_and(|p| {
                        p.chars()
                            .filter(char::is_ascii_alphanumeric)
                            .collect::<String>()
                            == "f1f2"
                    })
                })
                .context("unambiguous-range study: no (f1, f2) row")?;
            let n_max = pair["n_max"].as_i64().unwrap_or(-1);
            let range = num(pair, "range_m");
            Ok(if n_max == 3 {
                Assessment::new(
                    Verdict::Reproduced,
                    format!("n_max = 3 for (f1, f2): unambiguous to {range:.0} m"),
                )
            } else {
                Assessment::new(
                    Verdict::NotReproduced,
                    format!("n_max = {n_max} for (f1, f2), not 3"),
                )
            })
        }
        "success" => Ok(Assessment::new(
            Verdict::NoClaim,
            "the seed gives no failure curve; SPEC A.4's formula is set beside the Monte Carlo",
        )),
        other => bail!("no verdict for lander study {other:?}"),
    }
}

/// The full trial's figures, quoted from docs/REPRODUCTION.md (a run of hours).
const TRIAL_QUOTED: &str = "The full 200 000-descent four-beam trial measured 1 323 errors in 1.098e10 measurements, CI [1.14e-7, 1.27e-7] (docs/REPRODUCTION.md).";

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
    let errors = v["resolution_errors"].as_u64().unwrap_or(0);
    let predicted = v["by_pair"]["f1f2"]["predicted_errors"]
        .as_f64()
        .unwrap_or(f64::NAN);
    // Zero errors where SPEC A.4 predicts fewer than three says nothing either way: the
    // verdict then rests on the full trial, quoted (and marked so).
    let assessment = if errors > 0 {
        Assessment::new(
            Verdict::NotReproduced,
            format!(
                "{errors} resolution errors in {} measurements of {descents} descents, not zero; {predicted:.1} predicted on (f1,f2) by SPEC A.4",
                v["measurements"]
            ),
        )
    } else if predicted < 3.0 {
        Assessment::new(
            Verdict::NotReproduced,
            format!(
                "no error in this run's {descents} descents, where SPEC A.4 predicts {predicted:.2}: too few to tell; the full 200 000-descent trial finds 1 323 (quoted, docs/REPRODUCTION.md)"
            ),
        )
    } else {
        Assessment::new(
            Verdict::Reproduced,
            format!(
                "no resolution error in {} measurements of {descents} descents, where SPEC A.4 predicts {predicted:.1}",
                v["measurements"]
            ),
        )
    };
    let ci = &v["failure_rate_ci95"];
    let f12 = &v["by_pair"]["f1f2"];
    let measured = format!(
        "`radnav lander montecarlo --preset paper-2mps --method seed --descents {descents} --seed {}`: {} descents (4 beams): {} resolution errors in {} measurements, failure rate {:.3e} (95 % CI [{:.2e}, {:.2e}]). On (f1,f2), where the Δ test decides, {} errors against {:.1} predicted by the SPEC A.4 pair formula; summed over all pairs the formula gives {:.1}, an upper bound for the seed's scan, which falls back on D_last on (f2,f3) and (f3,f1). Premature f4 switches: {}; {:.1} s on {} threads.",
        args.seed,
        descents,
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
        seed_claim: "200 000 descents from 4500 m at 2 m/s, 2 809 400 000 measurements, zero resolution errors (seed 000 §6).".into(),
        measured,
        difference: "Under the noise model of SPEC A.3 (σ_rel = 0.01) the seed's scan fails now and then on (f1,f2), where the Δ test decides, at the rate the A.4 pair formula predicts; zero errors in 2.8e9 measurements would bound the rate below 1.1e-9, which the model does not support. The seed's count of 14 047 measurements per descent is one beam at 0.160 s, not the 163.968 ms cycle (13 722).".into(),
        assessment: Some(assessment),
        parameters: json!({"descents": descents, "seed": args.seed, "method": "seed", "preset": "paper-2mps", "beams": 4, "summary": v}),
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

/// Text with `code` spans (the studies' prose marks commands and names so) as HTML.
fn inline(s: &str) -> String {
    // An unpaired backtick stays a backtick, escaped as text.
    if s.matches('`').count() % 2 == 1 {
        return esc(s);
    }
    let mut o = String::with_capacity(s.len() + 16);
    for (k, part) in s.split('`').enumerate() {
        if k % 2 == 1 {
            let _ = write!(o, "<code>{}</code>", esc(part));
        } else {
            o.push_str(&esc(part));
        }
    }
    o
}

/// A table in a box of its own that scrolls sideways when the table is wider than the
/// page (the page itself never does).
fn scroll(table: &str) -> String {
    format!("<div class=\"scroll\">{table}</div>")
}

const STYLE: &str = "*{box-sizing:border-box}
body{font-family:sans-serif;max-width:1100px;margin:0 auto;padding:1em;color:#222;line-height:1.45;overflow-wrap:anywhere}
h1{font-size:1.6em}h2{border-bottom:2px solid #0072b2;padding-bottom:.2em;margin-top:2em}h3{margin:1.6em 0 .2em}
.scroll{overflow-x:auto;max-width:100%;margin:.6em 0}
table{border-collapse:collapse;font-size:.88em}th,td{border:1px solid #ccc;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f0f4f8}table.summary,table.claims{width:100%}table.claims td:first-child{width:8.5em;font-weight:bold;overflow-wrap:normal}
table.rows td,table.rows th{white-space:nowrap}
figure{margin:1em 0}figure img{display:block;max-width:100%;height:auto;border:1px solid #ddd}figcaption{font-size:.9em;color:#444}
code{background:#f4f4f4;padding:0 .2em;overflow-wrap:anywhere}pre{overflow-x:auto;white-space:pre-wrap;font-size:.85em}
td.cmd code{display:block;margin:.2em 0}
details{margin:.5em 0}.meta{color:#555;font-size:.9em;margin:.2em 0 .6em}
.verdict{display:inline-block;padding:0 .45em;border-radius:.3em;font-weight:bold;white-space:nowrap;border:1px solid}
.v-reproduced{background:#d9f2ea;border-color:#009e73}.v-differs{background:#fdf0d5;border-color:#e69f00}
.v-not-reproduced{background:#fbe0d2;border-color:#d55e00}.v-no-claim{background:#eee;border-color:#999}
.quoted{font-style:italic}
@media (max-width:600px){body{padding:.5em}table{font-size:.8em}table.claims td:first-child{width:6.5em}}";

/// A verdict as a labelled badge (the word carries the meaning; the colour repeats it).
fn badge(v: Verdict) -> String {
    format!(
        "<span class=\"verdict v-{}\">{}</span>",
        v.as_str().replace(' ', "-"),
        v.as_str()
    )
}

/// The seed figures of an item as text, e.g. "seed 000 Fig. 4–7".
fn seed_label(sec: &Section, it: &Item) -> String {
    format!("{} {}", sec.id.replace("seed-", "seed "), it.seed_ref)
}

/// Render the page; figure ids are `fig-SYSTEM-STUDY-K`.
pub fn render(report: &Report) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>radnav reproduction report</title><style>{STYLE}</style></head><body>\n"
    );
    let _ = writeln!(
        h,
        "<h1>radnav reproduction report</h1><p class=\"meta\">radnav {} · seed {} · {} (<code>radnav report --seed {}{}</code>). The measured numbers, the figures and the tables were computed by the run that wrote this page; the seeds' claims, SPEC's predictions and the rows marked <em>quoted</em> cite the seeds, docs/SPEC.md and docs/REPRODUCTION.md.</p>",
        env!("CARGO_PKG_VERSION"),
        report.seed,
        if report.quick { "QUICK mode: reduced budgets, wider intervals" } else { "full budgets" },
        report.seed,
        if report.quick { " --quick" } else { "" }
    );
    // Summary table: one line per study, the verdict first.
    h.push_str("<h2 id=\"summary\">Summary</h2><p class=\"meta\">Verdicts: ");
    h.push_str(
        &Verdict::ALL
            .iter()
            .map(|v| badge(*v))
            .collect::<Vec<_>>()
            .join(" "),
    );
    h.push_str(" — the reason names the deciding numbers; each study below has the seed's claim, radnav's measurement and the commands that reproduce it.</p>");
    let mut summary = String::from("<table class=\"summary\"><thead><tr><th>seed figure</th><th>study</th><th>verdict</th><th>reason</th></tr></thead><tbody>");
    for sec in &report.sections {
        for it in &sec.items {
            let _ = write!(
                summary,
                "<tr><td>{}</td><td><a href=\"#{}-{}\">{}/{}</a></td><td>{}</td><td>{}</td></tr>",
                esc(&seed_label(sec, it)),
                esc(&it.study.system),
                esc(&it.study.name),
                esc(&it.study.system),
                esc(&it.study.name),
                badge(it.assessment.verdict),
                inline(&it.assessment.reason)
            );
        }
    }
    summary.push_str("</tbody></table>");
    h.push_str(&scroll(&summary));
    h.push('\n');
    for sec in &report.sections {
        let _ = writeln!(
            h,
            "<h2 id=\"{}\">{}</h2><p>{}</p>",
            esc(&sec.id),
            esc(&sec.title),
            inline(&sec.intro)
        );
        for it in &sec.items {
            let st = &it.study;
            let _ = write!(
                h,
                "<section class=\"study\" id=\"{sys}-{name}\"><h3>{title}</h3><p class=\"meta\">{seed} · <code>{sys}/{name}</code> · {badge}</p>",
                sys = esc(&st.system),
                name = esc(&st.name),
                title = esc(&st.title),
                seed = esc(&seed_label(sec, it)),
                badge = badge(it.assessment.verdict),
            );
            let mut claims = format!(
                "<table class=\"claims\"><tr><td>verdict</td><td>{} {}</td></tr><tr><td>seed claim</td><td>{}</td></tr><tr><td>radnav measured</td><td>{}</td></tr><tr><td>difference</td><td>{}</td></tr>",
                badge(it.assessment.verdict),
                inline(&it.assessment.reason),
                inline(&st.seed_claim),
                inline(&st.measured),
                inline(&st.difference),
            );
            if let Some(q) = &it.quoted {
                let _ = write!(
                    claims,
                    "<tr><td>quoted</td><td class=\"quoted\">{} (not computed by this run)</td></tr>",
                    inline(q)
                );
            }
            let _ = write!(
                claims,
                "<tr><td>reproduce</td><td class=\"cmd\">{}</td></tr></table>",
                it.reproduce
                    .iter()
                    .map(|c| format!("<code>{}</code>", esc(c)))
                    .collect::<String>()
            );
            h.push_str(&claims);
            for (k, f) in st.figures.iter().enumerate() {
                let _ = write!(
                    h,
                    "<figure id=\"fig-{}-{}-{k}\"><img alt=\"{}\" src=\"data:image/svg+xml;base64,{}\"><figcaption>{} <a href=\"{}\">{}</a></figcaption></figure>",
                    esc(&st.system),
                    esc(&st.name),
                    esc(&f.caption),
                    base64(f.contents.as_bytes()),
                    inline(&f.caption),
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
                    scroll(&rows_table(&st.rows))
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
    let mut timings =
        String::from("<table><thead><tr><th>study</th><th>wall time (s)</th></tr></thead><tbody>");
    for (n, t) in &report.timings {
        let _ = write!(timings, "<tr><td>{}</td><td>{t:.2}</td></tr>", esc(n));
    }
    timings.push_str("</tbody></table>");
    h.push_str("<h2 id=\"timings\">Run</h2>");
    h.push_str(&scroll(&timings));
    h.push('\n');
    h.push_str(CHECK_SCRIPT);
    h.push_str("</body></html>\n");
    h
}

/// The page's self-check (read back by the browser test): images decoded, tables
/// present, and anything reaching past the window's edges. An element inside a sideways
/// scrolling box is judged by its box; the contents of closed `<details>` are opened for
/// the measurement and closed again within the same script run, so nothing is drawn
/// differently.
const CHECK_SCRIPT: &str = r#"<div id="radnav-check"></div>
<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; });
  var c = document.getElementById('radnav-check');
  c.setAttribute('data-images', String(imgs.length));
  c.setAttribute('data-loaded', String(ok.length));
  c.setAttribute('data-tables', String(document.querySelectorAll('table').length));
  c.setAttribute('data-failed', imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); }).map(function (i) { return i.parentNode.id; }).join(' '));
  var closed = Array.prototype.slice.call(document.querySelectorAll('details:not([open])'));
  closed.forEach(function (d) { d.open = true; });
  var vw = document.documentElement.clientWidth;
  var bad = [];
  var boxes = 0;
  document.querySelectorAll('h1, h2, h3, p, table, figure, img, pre, code, summary, .scroll').forEach(function (e) {
    var box = e.parentElement && e.parentElement.closest('.scroll');
    if (box) { return; }
    boxes += 1;
    var r = e.getBoundingClientRect();
    if (r.width > 0 && (r.left < -0.5 || r.right > vw + 0.5)) {
      var id = e.id || (e.closest('[id]') || {}).id || '';
      bad.push(e.tagName.toLowerCase() + '#' + id + ' ' + Math.round(r.left) + '..' + Math.round(r.right));
    }
  });
  var sw = document.documentElement.scrollWidth;
  closed.forEach(function (d) { d.open = false; });
  c.setAttribute('data-viewport', String(vw));
  c.setAttribute('data-scroll-width', String(sw));
  c.setAttribute('data-measured', String(boxes));
  c.setAttribute('data-overflow', bad.join(' | '));
});
</script>
"#;

/// Where a study's file goes, relative to index.html.
fn file_path(st: &Study, name: &str) -> String {
    format!("{}/{}", st.system, name)
}

/// A study's entry in report.json: the study's JSON with the verdict, the seed figures
/// and the reproduce commands.
fn item_json(it: &Item) -> Value {
    let mut j = it.study.to_json();
    j["verdict"] = json!(it.assessment.verdict.as_str());
    j["verdict_reason"] = json!(it.assessment.reason);
    j["seed_figures"] = json!(it.seed_figures);
    j["reproduce"] = json!(it.reproduce);
    j["files"] = json!(it
        .study
        .figures
        .iter()
        .chain(&it.study.tables)
        .map(|f| file_path(&it.study, &f.name))
        .collect::<Vec<_>>());
    if let Some(q) = &it.quoted {
        j["quoted"] = json!(q);
    }
    j
}

/// Write index.html, report.json and every study's files (under `<system>/`).
fn write(report: &Report, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    let mut written = Vec::new();
    let mut studies = Vec::new();
    for it in report.sections.iter().flat_map(|s| &s.items) {
        written.extend(it.study.write(&dir.join(&it.study.system))?);
        studies.push(item_json(it));
    }
    let index = dir.join("index.html");
    std::fs::write(&index, render(report))
        .with_context(|| format!("cannot write {}", index.display()))?;
    written.push(index);
    let j = dir.join("report.json");
    let v = json!({
        "seed": report.seed,
        "quick": report.quick,
        "reproduce_dir": REPRODUCE_DIR,
        "studies": studies,
    });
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
                    seed_figures: vec!["001:1".into()],
                    study: st,
                    assessment: Assessment::new(Verdict::Differs, "the `x` differs"),
                    reproduce: vec!["radnav x --out radnav-repro/transit".into()],
                    quoted: None,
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
