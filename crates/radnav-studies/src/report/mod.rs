//! The reproduction report: run the seed presets' studies of both systems and write one
//! self-contained `index.html` — every figure inline (SVG as a data URI, no network, no
//! fonts needed) and also beside it as files, each seed claim next to radnav's measured
//! figure and the difference explained. It is docs/REPRODUCTION.md made live: the
//! measured numbers, the figures and the tables on the page are computed by the run that
//! wrote it; the seeds' claims, SPEC's predictions and the rows marked "quoted" cite
//! their sources.
//!
//! Every study has a verdict against the seed (`reproduced`, `differs`, `not
//! reproduced`, `no claim`) with a one-line reason, the seed figures it stands for, and
//! the shell commands that regenerate its files on their own (`report.json`: `verdict`,
//! `verdict_reason`, `seed_figures`, `reproduce`). Those commands run as pasted from any
//! directory and write under `radnav-repro/`, each file at the same path relative to it
//! as in the report's directory (`lander/…`, `transit/…`).
//!
//! [`build`] runs the studies, [`html::render`] draws the page, [`write()`] writes it all.

pub mod html;

use crate::lander::{self, trial};
use crate::{transit, Error, Study, StudyOption};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the report runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Seed of every random stream in the report.
    pub seed: u64,
    /// Descents in the live statistical trial (SPEC A.7.3; the seed ran 200 000); at
    /// most 20 in quick mode.
    pub descents: u64,
    /// Smaller budgets everywhere (for tests and a first look); the page says so.
    pub quick: bool,
    /// Only these studies, as `system/study` (empty: all).
    pub only: Vec<String>,
    /// Worker threads of the trial (0: every core).
    pub threads: usize,
}

impl Default for Options {
    /// Seed 1, a 200-descent trial, full budgets, every study, every core.
    fn default() -> Self {
        Self {
            seed: 1,
            descents: 200,
            quick: false,
            only: Vec::new(),
            threads: 0,
        }
    }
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
    /// The study, with its verdict against the seed.
    pub study: Study,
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
fn selected(only: &[String]) -> Result<Vec<&'static Planned>, Error> {
    let known: Vec<String> = PLAN
        .iter()
        .map(|p| format!("{}/{}", p.system, p.name))
        .collect();
    for o in only {
        if !known.contains(o) {
            return Err(Error::option(
                StudyOption::Only,
                format!("unknown study {o:?}; valid studies: {}", known.join(", ")),
            ));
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
///
/// `progress` is told the name (`system/study`) of each study as it starts.
pub fn build(args: &Options, progress: &mut dyn FnMut(&str)) -> Result<Report, Error> {
    if args.descents == 0 {
        return Err(Error::option(StudyOption::Descents, "must be at least 1"));
    }
    let plan = selected(&args.only)?;
    let mut timings = Vec::new();
    let mut timed = |name: &str, f: &mut dyn FnMut() -> Result<Study, Error>| {
        progress(name);
        let t = Instant::now();
        let s = f()?;
        timings.push((name.to_string(), t.elapsed().as_secs_f64()));
        Ok::<_, Error>(s)
    };
    let lopts = lander::Options {
        seed: args.seed,
        trials: if args.quick { 2_000 } else { 20_000 },
        ..lander::Options::default()
    };
    let topts = transit::Options {
        seed: args.seed,
        passes: if args.quick { 8 } else { 50 },
        trials: if args.quick { 300 } else { 2000 },
        ..transit::Options::default()
    };
    let trial_opts = trial::TrialOptions {
        descents: if args.quick {
            args.descents.min(20)
        } else {
            args.descents
        },
        seed: args.seed,
        threads: args.threads,
    };
    let quick = if args.quick { " --quick" } else { "" };
    let mut lander_items = Vec::new();
    let mut transit_items = Vec::new();
    for p in plan {
        let label = format!("{}/{}", p.system, p.name);
        let (study, reproduce, quoted) = match p.runner {
            Runner::LanderAnalyze => (
                timed(&label, &mut || lander::study(p.name, &lopts))?,
                vec![format!(
                    "radnav lander analyze {} --seed {} --trials {} --out {REPRODUCE_DIR}/lander",
                    p.name, lopts.seed, lopts.trials
                )],
                None,
            ),
            Runner::Trial => (
                timed(&label, &mut || trial::study(&trial_opts))?,
                vec![format!(
                    "radnav report --only lander/trial --seed {} --descents {}{quick} --out {REPRODUCE_DIR}",
                    args.seed, args.descents
                )],
                Some(trial::QUOTED.to_string()),
            ),
            Runner::TransitAnalyze => {
                let study = timed(&label, &mut || transit::study(p.name, &topts))?;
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
        let item = Item {
            seed_ref: p.seed_ref.to_string(),
            seed_figures: p.seed_figures.iter().map(|f| f.to_string()).collect(),
            study,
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

/// Where a study's file goes, relative to index.html.
pub(crate) fn file_path(st: &Study, name: &str) -> String {
    format!("{}/{}", st.system, name)
}

/// A study's entry in report.json: the study's JSON with the verdict, the seed figures
/// and the reproduce commands.
fn item_json(it: &Item) -> Value {
    let mut j = it.study.to_json();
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

/// Write index.html, report.json and every study's files (under `<system>/`) into
/// `dir`; the paths written.
pub fn write(report: &Report, dir: &Path) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    let mut written = Vec::new();
    let mut studies = Vec::new();
    for it in report.sections.iter().flat_map(|s| &s.items) {
        written.extend(it.study.write(&dir.join(&it.study.system))?);
        studies.push(item_json(it));
    }
    let index = dir.join("index.html");
    std::fs::write(&index, html::render(report)).map_err(|e| Error::write(&index, e))?;
    written.push(index);
    let j = dir.join("report.json");
    let v = json!({
        "seed": report.seed,
        "quick": report.quick,
        "reproduce_dir": REPRODUCE_DIR,
        "studies": studies,
    });
    let text = serde_json::to_string_pretty(&v).expect("a JSON value serialises") + "\n";
    std::fs::write(&j, text).map_err(|e| Error::write(&j, e))?;
    written.push(j);
    Ok(written)
}
