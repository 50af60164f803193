//! `radnav lander analyze STUDY`: the landing radar's error analysis and the seed's
//! figures (SPEC A.2, A.4, A.7) as [`Study`] values — wiring and presentation only; the
//! numbers come from `radnav_lander::analysis`, the descent engine and `radnav_io`.
//!
//! Studies:
//! - `unambiguous-range`: n_max and the unambiguous range of every rotation pair and of
//!   the triple (SPEC A.7.1);
//! - `success`: failure probability of `seed`, `crt` and `ml` against σ_rel and against
//!   altitude, Monte Carlo beside the SPEC A.4 formulas;
//! - `descent`: the seed's Fig. 1 and 3–7 (SPEC A.7.2), from the 2 m/s and 50 m/s descents;
//!   figure names from `radnav_io::figures`.

use crate::staging::StagedDir;
use crate::study::{Study, StudyFile};
use anyhow::{anyhow, bail, Context};
use clap::builder::PossibleValuesParser;
use clap::Args;
use radnav_io::figures::{self, DescentFigure, FigureName, Reproduction};
use radnav_io::lander::presets::{preset, PRESETS};
use radnav_io::lander::scenario::Scenario;
use radnav_io::simulate::SimulationOutput;
use radnav_io::svg::{palette, Plot, Series, Shape, Style};
use radnav_lander::ambiguity::probability::{
    bootstrap_success_lower_bound, pair_failure_probability,
};
use radnav_lander::ambiguity::seed::SeedParams;
use radnav_lander::ambiguity::{CrtResolver, MlResolver, Resolver, SeedResolver};
use radnav_lander::analysis::{
    monte_carlo_failures, unambiguous_ranges, BandAccumulator, BandSummary, UnambiguousRange,
};
use radnav_lander::descent::{
    standard_resolver, CycleRecord, Descent, DescentParams, DescentSink, ResolverParams, SlotRecord,
};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};

/// The studies of `radnav lander analyze`.
pub const STUDIES: &[&str] = &["unambiguous-range", "success", "descent"];

/// What a study runs on and how much work it may do.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyzeOptions {
    /// The preset whose instrument, noise and resolver settings are analysed
    /// (`unambiguous-range`, `success`). `descent` always flies both `paper-2mps` and
    /// `paper-50mps` (the seed's Fig. 1, 3–6 and Fig. 7), whatever this says.
    pub preset: String,
    /// The seed of every random stream (Monte Carlo and descents).
    pub seed: u64,
    /// `success`: Monte Carlo trials per point and method.
    pub trials: u64,
}

impl Default for AnalyzeOptions {
    /// paper-2mps, seed 1, 20 000 trials per point (the `success` study resolves
    /// 19 points × 3 methods × 20 000 epochs in about a second in a release build).
    fn default() -> Self {
        Self {
            preset: "paper-2mps".into(),
            seed: 1,
            trials: 20_000,
        }
    }
}

/// Arguments of `radnav lander analyze`.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// The study: unambiguous-range, success or descent.
    #[arg(value_parser = PossibleValuesParser::new(STUDIES))]
    study: String,
    /// Print the study as one compact JSON line (last on stdout):
    /// {"study", "system", "title", "rows", "parameters", "files", "seed_claim",
    /// "measured", "difference"}.
    #[arg(long)]
    json: bool,
    /// Write the study's figures (SVG) and tables (CSV) into DIR (created if needed;
    /// files of the same name are replaced, others kept); all or nothing: a failed run
    /// leaves DIR as it was.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The preset analysed (unambiguous-range, success); `descent` flies both
    /// paper-2mps and paper-50mps.
    #[arg(long, default_value = "paper-2mps", value_parser = PossibleValuesParser::new(PRESETS.map(|p| p.name)))]
    preset: String,
    /// The seed of the Monte Carlo and of the descents.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// `success`: Monte Carlo trials per point and method.
    #[arg(long, default_value_t = 20_000)]
    trials: u64,
}

/// `radnav lander analyze`.
pub fn run_analyze(args: &AnalyzeArgs) -> anyhow::Result<ExitCode> {
    let opts = AnalyzeOptions {
        preset: args.preset.clone(),
        seed: args.seed,
        trials: args.trials,
    };
    let s = study(&args.study, &opts)?;
    if let Some(dir) = &args.out {
        let stage = StagedDir::new(dir)?;
        let written = s.write(&stage.path())?;
        stage.commit()?;
        let msg = format!("wrote {} files to {}", written.len(), dir.display());
        if args.json {
            note!("{msg}");
        } else {
            outln!("{msg}")?;
        }
    }
    if args.json {
        let mut summary = s.to_json();
        if args.out.is_none() {
            // Nothing was written: `files` lists only files that exist.
            summary["files"] = serde_json::json!([]);
        }
        outln!("{}", serde_json::to_string(&summary)?)?;
    } else {
        out!("{}", human_table(&s))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Run one study by name (one of [`STUDIES`]).
pub fn study(name: &str, opts: &AnalyzeOptions) -> anyhow::Result<Study> {
    match name {
        "unambiguous-range" => unambiguous_range_study(opts),
        "success" => success_study(opts),
        "descent" => descent_study(opts),
        other => bail!(
            "unknown lander study {other:?}; valid studies: {}",
            STUDIES.join(", ")
        ),
    }
}

/// A preset's scenario and its SI parameters, with the seed overridden.
fn load_preset(name: &str, seed: u64) -> anyhow::Result<(Scenario, DescentParams)> {
    let p = preset(name).ok_or_else(|| {
        anyhow!(
            "no preset {name:?}; presets: {}",
            PRESETS.map(|p| p.name).join(", ")
        )
    })?;
    let source = format!("preset:{name}");
    let mut sc = Scenario::parse(p.text, &source)?;
    sc.seed = seed;
    let params = sc.to_params(p.text, &source, Path::new("."))?;
    Ok((sc, params))
}

/// The seed-scan settings (k, Δ, D̃) of a scenario; an `ml` scenario gives its D̃ and the
/// seed's k = 4, Δ = 0.05.
fn seed_settings(p: &DescentParams) -> (i64, f64, f64) {
    match p.processing.resolver {
        ResolverParams::Seed {
            k,
            delta,
            max_range_m,
        } => (k, delta, max_range_m),
        ResolverParams::Ml { max_range_m, .. } => {
            (SeedParams::PAPER.k, SeedParams::PAPER.delta, max_range_m)
        }
    }
}

/// A number with about four significant digits (scientific when tiny or huge).
fn fmt_g(x: f64) -> String {
    if !x.is_finite() {
        "NaN".into()
    } else if x == 0.0 {
        "0".into()
    } else if x.abs() < 1e-3 || x.abs() >= 1e6 {
        format!("{x:.3e}")
    } else {
        let dec = (3 - x.abs().log10().floor() as i32).clamp(0, 6) as usize;
        format!("{x:.dec$}")
    }
}

fn csv_of(header: &[&str], rows: &[Value]) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let cells: Vec<String> = header
            .iter()
            .map(|k| match &r[*k] {
                Value::Null => String::new(),
                Value::String(t) => {
                    if t.contains(',') {
                        format!("\"{t}\"")
                    } else {
                        t.clone()
                    }
                }
                v => v.to_string(),
            })
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

// ---------------------------------------------------------------------------------------
// unambiguous-range

fn ratio_text(u: &UnambiguousRange) -> String {
    u.gamma
        .iter()
        .map(|g| g.to_string())
        .collect::<Vec<_>>()
        .join(":")
}

fn unambiguous_range_study(opts: &AnalyzeOptions) -> anyhow::Result<Study> {
    let (sc, params) = load_preset(&opts.preset, opts.seed)?;
    let l = &params.schedule.rotation_half_wavelengths_m;
    let (k, delta, dmax) = seed_settings(&params);
    let rows_u = unambiguous_ranges(l, k, dmax, delta)
        .with_context(|| format!("unambiguous ranges of preset {}", opts.preset))?;
    // The same with the exact speed of light (SPEC A.2), for the comparison.
    const C: f64 = 299_792_458.0;
    let exact: Vec<f64> = [61.52e3, 82.03e3, 102.50e3]
        .iter()
        .map(|f| C / (2.0 * f))
        .collect();
    let rows_exact = unambiguous_ranges(&exact, k, dmax, delta).ok();
    let rows: Vec<Value> = rows_u
        .iter()
        .map(|u| {
            let scan = u.seed_scan.as_ref();
            json!({
                "pair": u.label,
                "n_max": u.n_max,
                "range_m": u.range_m,
                "half_wavelengths_m": u.half_wavelengths_m,
                "ratio": ratio_text(u),
                "step_m": u.step_m,
                "lcm_m": u.lcm_m,
                "n_max_seed_formula": u.n_max_seed_formula,
                "crt_bound_m": u.crt_bound_m,
                "mismatch_m": u.mismatch_m,
                "seed_x_max": scan.map(|s| s.x_range.1),
                "seed_delta_spacing": scan.map(|s| s.delta_spacing),
                "seed_decided_by": scan.map(|s| if s.decided_by_delta { "delta" } else { "D_last" }),
            })
        })
        .collect();
    let header = [
        "pair",
        "n_max",
        "range_m",
        "ratio",
        "step_m",
        "lcm_m",
        "n_max_seed_formula",
        "crt_bound_m",
        "mismatch_m",
        "seed_x_max",
        "seed_delta_spacing",
        "seed_decided_by",
    ];

    let first = &rows_u[0];
    let mut measured = format!(
        "{}: n_max = {}, range {}·{:.0} m = {:.1} m (lcm(Γ)·M = {:.1} m)",
        first.label,
        first.n_max,
        first.n_max,
        first.half_wavelengths_m.iter().copied().fold(0.0, f64::max),
        first.range_m,
        first.lcm_m
    );
    for u in &rows_u[1..] {
        let _ = write!(
            measured,
            "; {}: n_max = {}, {:.1} m ({})",
            u.label,
            u.n_max,
            u.range_m,
            ratio_text(u)
        );
    }
    measured.push_str(&format!(
        " — preset {} (half-wavelengths with c = 3e8)",
        sc.name
    ));
    if let Some(ex) = &rows_exact {
        let _ = write!(
            measured,
            "; with exact c: {}",
            ex.iter()
                .map(|u| format!("{} n_max = {}, {:.1} m", u.label, u.n_max, u.range_m))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    measured.push('.');
    let seed_formula_mismatch: Vec<String> = rows_u
        .iter()
        .filter_map(|u| {
            u.n_max_seed_formula
                .filter(|f| f.floor() as i64 != u.n_max)
                .map(|f| {
                    format!(
                        "{} ({} : {}, formula {:.3})",
                        u.label, u.gamma[0], u.gamma[1], f
                    )
                })
        })
        .collect();
    let agrees = first.n_max == 3 && (first.range_m - 7300.0).abs() < 50.0;
    let difference = format!(
        "{} The seed's 7300 m is its range bound D̃ (SPEC A.4 (a)), {:.0} m inside the true \
         repeat; every pair and the triple repeat after about the same {:.0}–{:.0} m because \
         L1 : L2 : L3 ≈ 20 : 15 : 12. radnav's n_max is lcm(Γ)/Γ_max, the whole longest \
         half-wavelengths before the residues line up again; the seed's min/(max − min) is \
         the same only for ratios (n + 1) : n{}. Frequency f4 (L4 = {} m) is used alone \
         below the switch (range < L4, so its residue is the range, SPEC A.2) and is paired \
         with nothing.",
        if agrees {
            "Agrees: n_max = 3 for (f1, f2), about 7300 m."
        } else {
            "Does NOT agree with the seed's n_max = 3 / 7300 m for (f1, f2) on this preset."
        },
        first.range_m - dmax,
        rows_u
            .iter()
            .map(|u| u.range_m)
            .fold(f64::INFINITY, f64::min),
        rows_u.iter().map(|u| u.range_m).fold(0.0, f64::max),
        if seed_formula_mismatch.is_empty() {
            String::new()
        } else {
            format!(
                " (it gives the wrong answer for {})",
                seed_formula_mismatch.join(", ")
            )
        },
        params
            .schedule
            .final_half_wavelength_m
            .map_or("none".to_string(), |x| format!("{x}")),
    );
    Ok(Study {
        assessment: None,
        name: "unambiguous-range".into(),
        system: "lander".into(),
        title: "n_max and the unambiguous range of each frequency pair and the triple".into(),
        rows: rows.clone(),
        // A table, not a figure: four numbers on a categorical axis say nothing a row
        // does not say better.
        figures: vec![],
        tables: vec![StudyFile {
            name: "unambiguous_range.csv".into(),
            caption: format!(
                "n_max, unambiguous range n_max·L_max, integer ratios, CRT bound and the seed \
                 scan's δ spacing per frequency set (rotation pairs older first, and the \
                 triple), {} half-wavelengths, beside the range bound D̃ = {dmax} m.",
                sc.name
            ),
            contents: csv_of(&header, &rows),
        }],
        seed_claim: "Seed 000 §2 (SPEC A.7.1): n_max = 3 for (f1, f2), i.e. the range can be \
                     recovered up to about 7300 m."
            .into(),
        measured,
        difference,
        parameters: json!({
            "preset": sc.name,
            "rotation_half_wavelengths_m": l,
            "final_half_wavelength_m": params.schedule.final_half_wavelength_m,
            "k": k,
            "delta": delta,
            "max_range_m": dmax,
            "exact_c_half_wavelengths_m": exact,
        }),
    })
}

// ---------------------------------------------------------------------------------------
// success

/// The smallest failure bound reported for `ml` (2ε): 1 − P_IB is not resolved below it.
const ML_BOUND_FLOOR: f64 = 2.0 * f64::EPSILON;

/// One method of the success study: the resolver and its formula.
struct Method {
    name: &'static str,
    resolver: Box<dyn Resolver>,
    /// "exact", "upper bound" or "approximate".
    formula_kind: &'static str,
    freqs: &'static str,
    color: &'static str,
    shape: Shape,
}

fn success_study(opts: &AnalyzeOptions) -> anyhow::Result<Study> {
    if opts.trials == 0 {
        bail!("--trials must be at least 1");
    }
    let (sc, params) = load_preset(&opts.preset, opts.seed)?;
    let l = params.schedule.rotation_half_wavelengths_m.clone();
    if l.len() < 2 {
        bail!("preset {} has fewer than two rotation frequencies", sc.name);
    }
    let (k, delta, dmax) = seed_settings(&params);
    let pair = [l[0], l[1]];
    let methods = [
        Method {
            name: "seed",
            resolver: Box::new(SeedResolver::new(pair[0], pair[1], k, dmax, delta)?),
            // δ decides, but the printed L move its boundaries off ±M/2 and 4 of the 16
            // lattice points are empty: a little above the formula at moderate noise,
            // below it at high noise (docs/analysis-lander.md)
            formula_kind: "approximate",
            freqs: "f1,f2",
            color: palette::BLUE,
            shape: Shape::Circle,
        },
        Method {
            name: "crt",
            resolver: Box::new(CrtResolver::new(&pair, dmax)?),
            formula_kind: "exact",
            freqs: "f1,f2",
            color: palette::BLUISH_GREEN,
            shape: Shape::Square,
        },
        Method {
            name: "ml",
            resolver: Box::new(MlResolver::new(&l, dmax)?),
            formula_kind: "upper bound",
            freqs: if l.len() == 3 { "f1,f2,f3" } else { "rotation" },
            color: palette::VERMILLION,
            shape: Shape::TriangleUp,
        },
    ];
    let step = radnav_lander::ambiguity::crt::Ratios::find(&pair, dmax)?.step_m;
    let formula = |m: &Method, sig: &[f64]| -> anyhow::Result<f64> {
        Ok(if m.name == "ml" {
            // 1 − P_IB cannot be resolved below a few ulps of 1 in f64: report 2ε there,
            // still an upper bound.
            (1.0 - bootstrap_success_lower_bound(&l, sig, dmax)?).max(ML_BOUND_FLOOR)
        } else {
            pair_failure_probability(step, sig[0], sig[1])?
        })
    };
    let ux = params.beams.u(0).x();
    if ux.is_nan() || ux >= 0.0 {
        bail!(
            "beam 1 of preset {} does not point toward the ground",
            sc.name
        );
    }
    let slant = |h: f64| h / -ux; // level ground, beam 1's axis (SPEC A.3)
    let h0 = params.trajectory.start_altitude_m;
    let d_ref = slant(h0);
    let sigma_rels = [
        0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.04, 0.05, 0.06, 0.08,
    ];
    let noise = params.noise.range;
    let switch = params.schedule.switch_range_m;
    let mut altitudes: Vec<f64> = [
        600.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0, 3500.0, 4000.0,
    ]
    .into_iter()
    .filter(|h| *h < h0)
    .collect();
    altitudes.push(h0);
    // (x_kind, x, range, sigmas)
    let mut points: Vec<(&str, f64, f64, Vec<f64>)> = Vec::new();
    for &s in &sigma_rels {
        points.push(("sigma_rel", s, d_ref, vec![s * d_ref; l.len()]));
    }
    for &h in &altitudes {
        let d = slant(h);
        let sig: Vec<f64> = l.iter().map(|li| noise.sigma_m(d, *li)).collect();
        if sig.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            bail!(
                "preset {}: the range-noise model gives σ = {:?} m at {d:.0} m; the success \
                 study needs positive noise",
                sc.name,
                sig
            );
        }
        points.push(("altitude_m", h, d, sig));
    }
    let mut rows = Vec::new();
    for (pi, (kind, x, d, sig)) in points.iter().enumerate() {
        for (mi, m) in methods.iter().enumerate() {
            let sig_m = &sig[..m.resolver.half_wavelengths_m().len()];
            let c = monte_carlo_failures(
                m.resolver.as_ref(),
                *d,
                sig_m,
                opts.trials,
                opts.seed,
                (pi * methods.len() + mi) as u64,
            )?;
            let (lo, hi) = c.ci95()?;
            rows.push(json!({
                "x_kind": kind,
                "x": x,
                "method": m.name,
                "p_fail_mc": c.p_fail(),
                "p_fail_formula": formula(m, sig_m)?,
                "formula_kind": m.formula_kind,
                "trials": c.trials,
                "failures": c.wrong,
                "flagged": c.flagged,
                "undetected_failures": c.wrong_fixed,
                "ci95_lo": lo,
                "ci95_hi": hi,
                "range_m": d,
                "sigma_m": sig_m[0],
                "frequencies": m.freqs,
            }));
        }
    }

    // Figures: log10 of the failure probability, formulas as curves, Monte Carlo as
    // markers with their 95 % intervals.
    let floor = -10.0;
    let lg = |p: f64| {
        if p > 0.0 {
            p.log10().max(floor - 1.0)
        } else {
            floor - 1.0
        }
    };
    let make_plot = |kind: &str, title: &str, x_label: &str, curve_x: Vec<f64>| {
        let mut p = Plot::new(title, x_label, "log10 failure probability");
        p.subtitle = format!(
            "{}: formulas (lines) and Monte Carlo (markers, {} trials per point, bars: 95 % \
             Clopper–Pearson intervals)",
            sc.name, opts.trials
        );
        // Formula curves.
        let curve = |m: &Method| -> Vec<(f64, f64)> {
            curve_x
                .iter()
                .filter_map(|&x| {
                    let sig: Vec<f64> = if kind == "sigma_rel" {
                        vec![x * d_ref; l.len()]
                    } else {
                        let d = slant(x);
                        l.iter().map(|li| noise.sigma_m(d, *li)).collect()
                    };
                    let n = m.resolver.half_wavelengths_m().len();
                    formula(m, &sig[..n]).ok().map(|f| (x, lg(f)))
                })
                .collect()
        };
        p.series.push(Series::new(
            "pair formula 2Q(M/(2√(σ1²+σ2²))), f1,f2: exact for crt, ≈ for seed",
            curve(&methods[1]),
            Style::Line,
            palette::BLACK,
        ));
        p.series.push(Series::new(
            "1 − P_IB (integer bootstrapping), f1,f2,f3: bound for ml",
            curve(&methods[2]),
            Style::Dashed,
            palette::VERMILLION,
        ));
        // Zero failures: only the 95 % upper bound is known (the same for every method
        // with the same trials), drawn once as a grey tick.
        let mut zero_ticks = Vec::new();
        let mut zero_count = 0usize;
        for m in &methods {
            let mine: Vec<&Value> = rows
                .iter()
                .filter(|r| r["x_kind"] == kind && r["method"] == m.name)
                .collect();
            let mut bars = Vec::new();
            let mut pts = Vec::new();
            for r in &mine {
                let x = r["x"].as_f64().unwrap_or(f64::NAN);
                let lo = r["ci95_lo"].as_f64().unwrap_or(0.0);
                let hi = r["ci95_hi"].as_f64().unwrap_or(1.0);
                let ph = r["p_fail_mc"].as_f64().unwrap_or(0.0);
                if ph > 0.0 {
                    pts.push((x, lg(ph)));
                    bars.extend([(x, lg(lo).max(floor)), (x, lg(hi)), (f64::NAN, f64::NAN)]);
                } else {
                    zero_count += 1;
                    zero_ticks.extend([(x, lg(hi) - 0.3), (x, lg(hi)), (f64::NAN, f64::NAN)]);
                }
            }
            // Open markers of three shapes: seed and crt share the pair formula and often
            // a value, and both stay visible where they coincide.
            p.series.push(
                Series::new(
                    format!("{} Monte Carlo ({})", m.name, m.freqs),
                    pts,
                    Style::Markers,
                    m.color,
                )
                .with_shape(m.shape),
            );
            p.series.push(Series::new("", bars, Style::Line, m.color));
        }
        if zero_count > 0 {
            p.series.push(Series::new(
                format!(
                    "no failure in {} trials: 95 % upper bound ({zero_count} method·points)",
                    opts.trials
                ),
                zero_ticks,
                Style::Line,
                palette::GREY,
            ));
        }
        p.y_range = Some((floor, 0.2));
        p
    };
    let dense = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..=n)
            .map(|i| lo + (hi - lo) * i as f64 / n as f64)
            .collect()
    };
    let fig_sigma = make_plot(
        "sigma_rel",
        &format!("Ambiguity failure probability against relative range noise, D = {d_ref:.0} m"),
        "σ_rel (range noise / range)",
        dense(sigma_rels[0], sigma_rels[sigma_rels.len() - 1], 80),
    );
    let fig_alt = make_plot(
        "altitude_m",
        &format!(
            "Ambiguity failure probability against altitude, {} noise model",
            sc.name
        ),
        "altitude (m), level ground (beam 1 slant range = altitude / sin ψ)",
        dense(altitudes[0], h0, 80),
    );

    // Sentences from the measured rows.
    let get = |kind: &str, x: f64, m: &str| -> Option<&Value> {
        rows.iter()
            .find(|r| r["x_kind"] == kind && r["method"] == m && r["x"].as_f64() == Some(x))
    };
    let crt_rows: Vec<&Value> = rows.iter().filter(|r| r["method"] == "crt").collect();
    let inside = |r: &&&Value| {
        let f = r["p_fail_formula"].as_f64().unwrap_or(f64::NAN);
        f >= r["ci95_lo"].as_f64().unwrap_or(1.0) && f <= r["ci95_hi"].as_f64().unwrap_or(0.0)
    };
    let crt_inside = crt_rows.iter().filter(inside).count();
    let bound_rows: Vec<&Value> = rows.iter().filter(|r| r["method"] != "crt").collect();
    let bound_violations: Vec<String> = bound_rows
        .iter()
        .filter(|r| {
            r["ci95_lo"].as_f64().unwrap_or(0.0) > r["p_fail_formula"].as_f64().unwrap_or(1.0)
        })
        .map(|r| format!("{} at {} = {}", r["method"], r["x_kind"], r["x"]))
        .collect();
    let desc = |r: Option<&Value>| -> String {
        r.map_or("n/a".into(), |r| {
            format!(
                "{} {}/{} = {} [{}, {}] vs formula {}",
                r["method"].as_str().unwrap_or(""),
                r["failures"],
                r["trials"],
                fmt_g(r["p_fail_mc"].as_f64().unwrap_or(f64::NAN)),
                fmt_g(r["ci95_lo"].as_f64().unwrap_or(f64::NAN)),
                fmt_g(r["ci95_hi"].as_f64().unwrap_or(f64::NAN)),
                fmt_g(r["p_fail_formula"].as_f64().unwrap_or(f64::NAN)),
            )
        })
    };
    let s_hi = 0.05;
    let measured = format!(
        "At σ_rel = {s_hi} (D = {d_ref:.0} m, σ = {:.0} m per residue): {}; {}; {}. With the \
         preset's own noise at {h0:.0} m altitude: {}; {}; {}. Monte Carlo with {} trials \
         per point and method, seed {}.",
        s_hi * d_ref,
        desc(get("sigma_rel", s_hi, "crt")),
        desc(get("sigma_rel", s_hi, "seed")),
        desc(get("sigma_rel", s_hi, "ml")),
        desc(get("altitude_m", h0, "crt")),
        desc(get("altitude_m", h0, "seed")),
        desc(get("altitude_m", h0, "ml")),
        opts.trials,
        opts.seed
    );
    let difference = format!(
        "crt on (f1, f2): the exact pair formula lies inside the 95 % interval at {crt_inside} \
         of {} points (about 95 % are expected to). seed on (f1, f2): the formula is a bound, \
         not exact as the SPEC says — the scan's 12 candidates occupy only 12 of the 16 δ \
         lattice points, so some errors beyond M/2 still decide right. ml on (f1, f2, f3): 1 − P_IB \
         bounds its failures from above; counted here are wrong integers whether or not the \
         ratio test flagged them (`undetected_failures` are the unflagged ones). {} The \
         seed reports no failure curve; its trial (SPEC A.7.3) claims zero errors at \
         σ_rel = 0.01, where the formula gives {} per (f1, f2) resolution at {h0:.0} m — \
         too rare for {} trials, see `radnav lander montecarlo`.",
        crt_rows.len(),
        if bound_violations.is_empty() {
            "No Monte Carlo interval lies above its bound.".to_string()
        } else {
            format!(
                "The bound is exceeded (interval entirely above it) at: {}.",
                bound_violations.join(", ")
            )
        },
        fmt_g(
            get("altitude_m", h0, "crt")
                .and_then(|r| r["p_fail_formula"].as_f64())
                .unwrap_or(f64::NAN)
        ),
        opts.trials
    );
    let header = [
        "x_kind",
        "x",
        "method",
        "frequencies",
        "range_m",
        "sigma_m",
        "trials",
        "failures",
        "flagged",
        "undetected_failures",
        "p_fail_mc",
        "ci95_lo",
        "ci95_hi",
        "p_fail_formula",
        "formula_kind",
    ];
    Ok(Study {
        assessment: None,
        name: "success".into(),
        system: "lander".into(),
        title: "Ambiguity failure probability against noise and altitude: formula and Monte Carlo"
            .into(),
        figures: vec![
            StudyFile {
                name: figures::SUCCESS_SIGMA_REL.file.into(),
                caption: format!(
                    "Failure probability of seed, crt (f1, f2) and ml (f1, f2, f3) against \
                     σ_rel at D = {d_ref:.0} m: SPEC A.4 formulas (lines) and Monte Carlo \
                     (markers, 95 % intervals)."
                ),
                contents: fig_sigma.to_svg(),
            },
            StudyFile {
                name: figures::SUCCESS_ALTITUDE.file.into(),
                caption: format!(
                    "Failure probability against altitude with the {} noise model \
                     (level ground, beam 1): formulas and Monte Carlo.",
                    sc.name
                ),
                contents: fig_alt.to_svg(),
            },
        ],
        tables: vec![StudyFile {
            name: "success.csv".into(),
            caption: "Monte Carlo failure counts with 95 % Clopper–Pearson intervals beside \
                      the SPEC A.4 formulas."
                .into(),
            contents: csv_of(&header, &rows),
        }],
        rows,
        seed_claim: "Seed 000 gives no failure curve; SPEC A.4 gives P_s = 2Φ(M/(2√(σ1² + \
                     σ2²))) − 1 for pairwise rounding, exact for crt on two frequencies and \
                     for the seed's scan where δ decides, and the seed's trial (SPEC A.7.3) \
                     claims zero resolution errors at σ_rel = 0.01."
            .into(),
        measured,
        difference,
        parameters: json!({
            "preset": sc.name,
            "seed": opts.seed,
            "trials_per_point": opts.trials,
            "pair_half_wavelengths_m": pair,
            "rotation_half_wavelengths_m": l,
            "pair_step_m": step,
            "k": k,
            "delta": delta,
            "max_range_m": dmax,
            "sigma_rel_sweep_range_m": d_ref,
            "altitudes_m": altitudes,
            "switch_range_m": switch,
            "noise_model": format!("{noise:?}"),
            "ml_failure_rate": radnav_lander::ambiguity::ml::DEFAULT_FAILURE_RATE,
            "ml_bound_floor": ML_BOUND_FLOOR,
            "truth": "fixed true range per point; residue errors independent N(0, σ_i²); no prior",
        }),
    })
}

// ---------------------------------------------------------------------------------------
// descent

/// Forwards every record to two sinks.
struct Tee<'a, A: DescentSink, B: DescentSink> {
    a: &'a mut A,
    b: &'a mut B,
}

impl<A: DescentSink, B: DescentSink> DescentSink for Tee<'_, A, B> {
    fn slot(&mut self, r: &SlotRecord) {
        self.a.slot(r);
        self.b.slot(r);
    }
    fn cycle(&mut self, c: &CycleRecord) {
        self.a.cycle(c);
        self.b.cycle(c);
    }
}

/// A fresh temporary directory for one descent's files.
fn temp_dir() -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    std::env::temp_dir().join(format!(
        "radnav-lander-analyze-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ))
}

/// One flown descent: band summaries, the simulate summary and the figures asked for
/// (kind, SVG).
struct Flown {
    name: String,
    bands: Vec<BandSummary>,
    summary: Value,
    svgs: Vec<(DescentFigure, String)>,
}

const BAND_EDGES_M: [f64; 12] = [
    0.0, 1.0, 10.0, 50.0, 90.0, 110.0, 200.0, 600.0, 1000.0, 2000.0, 3000.0, 4000.0,
];

fn fly(preset_name: &str, seed: u64, figures: &[DescentFigure]) -> anyhow::Result<Flown> {
    let (sc, params) = load_preset(preset_name, seed)?;
    let top = params.trajectory.start_altitude_m;
    let mut edges: Vec<f64> = BAND_EDGES_M.iter().copied().filter(|e| *e < top).collect();
    edges.push(top);
    let noise = params.noise.range;
    let reproduction = figures::reproduction(&params);
    let mut bands = BandAccumulator::new(&edges, move |d, l| noise.sigma_m(d, l))?;
    let descent = Descent::new(params, &standard_resolver)
        .map_err(crate::params::scenario_error)
        .with_context(|| format!("preset {preset_name}"))?;
    let dir = temp_dir();
    let result = (|| -> anyhow::Result<(Value, Vec<(DescentFigure, String)>)> {
        let mut out = SimulationOutput::create(&dir, &descent, sc.instrument.carrier_mhz * 1e6)
            .with_context(|| format!("cannot write to {}", dir.display()))?;
        let outcome = descent.run(
            seed,
            0,
            &mut Tee {
                a: &mut out,
                b: &mut bands,
            },
        )?;
        let summary = out
            .finish(
                &descent,
                &outcome,
                &sc,
                seed,
                &format!("preset:{preset_name}"),
            )
            .with_context(|| format!("cannot write to {}", dir.display()))?;
        let mut svgs = Vec::new();
        for f in figures {
            let name = f.name(reproduction).file;
            let path = dir.join(name);
            if !path.exists() {
                let why = summary["figures_not_written"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .find(|n| n["file"] == name)
                    .and_then(|n| n["reason"].as_str())
                    .unwrap_or("not written");
                bail!("preset {preset_name}: figure {name}: {why}");
            }
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            svgs.push((*f, text));
        }
        Ok((summary, svgs))
    })();
    // Best effort: the directory is ours and temporary.
    let _ = std::fs::remove_dir_all(&dir);
    let (summary, svgs) = result?;
    Ok(Flown {
        name: sc.name,
        bands: bands.summaries(),
        summary,
        svgs,
    })
}

fn band_of(f: &Flown, lo: f64) -> Option<&BandSummary> {
    f.bands.iter().find(|b| b.lo_m == lo && b.slots > 0)
}

fn descent_study(opts: &AnalyzeOptions) -> anyhow::Result<Study> {
    use DescentFigure as F;
    let d2 = fly(
        "paper-2mps",
        opts.seed,
        &[
            F::Residues,
            F::FractionalParts,
            F::Range,
            F::RangeByPair,
            F::RangeErrorTop,
            F::RangeErrorLow,
        ],
    )?;
    let d50 = fly("paper-50mps", opts.seed, &[F::Range, F::RangeError])?;
    let mut rows = Vec::new();
    for (tag, f) in [("2mps", &d2), ("50mps", &d50)] {
        for b in f.bands.iter().filter(|b| b.slots > 0) {
            rows.push(json!({
                "descent": tag,
                "preset": f.name,
                "band_lo_m": b.lo_m,
                "band_hi_m": b.hi_m,
                "range_err_rms_m": b.range_err_rms_m,
                "range_err_max_m": b.range_err_max_m,
                "range_err_mean_m": b.range_err_mean_m,
                "noise_model_rms_m": b.noise_rms_m,
                "residue_disagreement_max_m": b.residue_disagreement_max_m,
                "measurements": b.measurements,
                "resolution_errors": b.resolution_errors,
                "slots": b.slots,
                "pair_resolutions": b.pair_resolutions,
            }));
        }
    }
    // (descent, figure kind) → the study's name for it and the caption.
    let caption = |r: Reproduction, kind: DescentFigure| -> (&'static FigureName, &'static str) {
        match (r, kind) {
            (Reproduction::Seed2mps, F::Residues) => (
                kind.name(r),
                "The residues B = (D + ε) mod L of every measurement on f1, f2, f3 and, below \
                 the switch, f4, 2 m/s from 4500 m (all beams).",
            ),
            (Reproduction::Seed2mps, F::FractionalParts) => (
                kind.name(r),
                "The fractional parts δ of n̄1 (formula 8, k = 4) for every scan index x, for \
                 the (f1, f2) pairs resolved near 4000 m in the 2 m/s descent; the candidate \
                 the scan ranks first (smallest |δ|) marked.",
            ),
            (Reproduction::Seed2mps, F::Range) => (
                kind.name(r),
                "Resolved slant range against altitude, 2 m/s from 4500 m (all beams; wrong \
                 resolutions marked), beside the pattern-mean and the geometric beam-axis \
                 true range.",
            ),
            (Reproduction::Seed2mps, F::RangeByPair) => (
                kind.name(r),
                "Resolved range at 4000–4500 m coloured by the frequency pair it was resolved \
                 from, 2 m/s, beside the true range (black: pattern mean; dashed: beam axis).",
            ),
            (Reproduction::Seed2mps, F::RangeErrorTop) => (
                kind.name(r),
                "Range error (resolved − pattern-mean range) at 4000–4500 m, 2 m/s, with ±1σ of \
                 the noise model and the mean error against the geometric beam-axis range.",
            ),
            (Reproduction::Seed2mps, F::RangeErrorLow) => (
                kind.name(r),
                "Range error below 200 m (after the switch to f4), 2 m/s, down to the ground, \
                 against the pattern-mean and (mean) the beam-axis range.",
            ),
            (_, F::Range) => (
                kind.name(r),
                "Resolved slant range against altitude, 50 m/s from 4500 m to 500 m, beside the \
                 pattern-mean and the geometric beam-axis true range.",
            ),
            _ => (
                &figures::RANGE_ERROR_50MPS,
                "Range error against altitude for the 50 m/s descent (no seed figure), against \
                 the pattern-mean and (mean) the beam-axis range.",
            ),
        }
    };
    let figures: Vec<StudyFile> = [
        (Reproduction::Seed2mps, &d2),
        (Reproduction::Seed50mps, &d50),
    ]
    .iter()
    .flat_map(|(r, f)| {
        f.svgs.iter().map(|(kind, svg)| {
            let (name, caption) = caption(*r, *kind);
            StudyFile {
                name: name.file.to_string(),
                caption: caption.to_string(),
                contents: svg.clone(),
            }
        })
    })
    .collect();

    let errs = |f: &Flown| f.summary["resolution_errors"].as_u64().unwrap_or(0);
    let axis_rel = |f: &Flown| {
        f.summary["overall"]["range_error_vs_axis_relative"]["mean"]
            .as_f64()
            .unwrap_or(f64::NAN)
    };
    let axis_pct = |f: &Flown| format!("{:.2} %", 100.0 * axis_rel(f));
    let vx_bias = |f: &Flown| {
        let b = &f.summary["velocity_bias_mps"];
        format!(
            "{:+.4} ± {:.4}",
            b["x"].as_f64().unwrap_or(f64::NAN),
            b["standard_error"][0].as_f64().unwrap_or(f64::NAN)
        )
    };
    let meas = |f: &Flown| f.bands.iter().map(|b| b.measurements).sum::<u64>();
    let cm = |x: f64| format!("{:.1} cm", 100.0 * x);
    let top = band_of(&d2, 4000.0);
    let at100 = band_of(&d2, 90.0);
    let ground = band_of(&d2, 0.0);
    let switch_alt = d2.summary["switch_to_final"]["altitude_m"].as_f64();
    let measured = format!(
        "2 m/s (seed {seed}): at 4000–4500 m the range error is RMS {} m, max {} m, and the \
         two residues of a pair disagree by up to {} m (ε2 − ε1); at 90–110 m RMS {} m, max \
         {} m; below 1 m RMS {}, max {}; switch to f4 at {} m; {} resolution errors in {} \
         measurements. 50 m/s: at 4000–4500 m RMS {} m, max {} m, disagreement up to {} m; \
         {} resolution errors in {} measurements.",
        top.map_or("n/a".into(), |b| fmt_g(b.range_err_rms_m)),
        top.map_or("n/a".into(), |b| fmt_g(b.range_err_max_m)),
        top.map_or("n/a".into(), |b| fmt_g(b.residue_disagreement_max_m)),
        at100.map_or("n/a".into(), |b| fmt_g(b.range_err_rms_m)),
        at100.map_or("n/a".into(), |b| fmt_g(b.range_err_max_m)),
        ground.map_or("n/a".into(), |b| cm(b.range_err_rms_m)),
        ground.map_or("n/a".into(), |b| cm(b.range_err_max_m)),
        switch_alt.map_or("n/a".into(), |a| format!("{a:.0}")),
        errs(&d2),
        meas(&d2),
        band_of(&d50, 4000.0).map_or("n/a".into(), |b| fmt_g(b.range_err_rms_m)),
        band_of(&d50, 4000.0).map_or("n/a".into(), |b| fmt_g(b.range_err_max_m)),
        band_of(&d50, 4000.0).map_or("n/a".into(), |b| fmt_g(b.residue_disagreement_max_m)),
        errs(&d50),
        meas(&d50),
        seed = opts.seed,
    );
    let dis = top.map_or(f64::NAN, |b| b.residue_disagreement_max_m);
    let sig_top = top.map_or(f64::NAN, |b| b.noise_rms_m);
    let e100 = at100.map_or(f64::NAN, |b| b.range_err_max_m);
    let rms100 = at100.map_or(f64::NAN, |b| b.range_err_rms_m);
    let sig100 = at100.map_or(f64::NAN, |b| b.noise_rms_m);
    let seed100 = 1.5;
    let where100 = if seed100 < rms100 {
        format!("below the measured RMS ({} m)", fmt_g(rms100))
    } else if seed100 <= e100 {
        format!(
            "between the measured RMS ({} m) and the largest error ({} m) of the band, \
             about {:.1}σ of the noise model (σ ≈ {} m, 1 % of the ≈106 m slant range)",
            fmt_g(rms100),
            fmt_g(e100),
            seed100 / sig100,
            fmt_g(sig100)
        )
    } else {
        format!("above the largest measured error ({} m)", fmt_g(e100))
    };
    let ground_ok = ground.is_some_and(|b| b.range_err_max_m < 0.1);
    let difference = format!(
        "Near 4000 m: the seed's 450 m is ε2 − ε1, the disagreement of the two residues, not \
         the range error (which is ε of one residue, σ ≈ {} m there; its spread is √2·σ ≈ \
         {} m). The largest of the {} pair disagreements in 4000–4500 m is {} m here — {} \
         the seed's 450 m; ±225 m would be {:.1}σ of one residue, rare in one descent at \
         σ_rel = 0.01. At 100 m the seed's 1.5 m lies {where100}. {} Resolution errors: {} at \
         2 m/s and {} at 50 m/s; the seed claims none. One descent is too short to see the \
         rare (f1, f2) rounding failures of SPEC A.7.3 (of the order of 1 000 over 200 000 \
         four-beam descents, about 0.005 per descent; see the success study and `radnav \
         lander montecarlo`). The errors above are measured against the true \
         pattern-mean range (the range the instrument measures), so the beam pattern's bias \
         (SPEC A.3) is in that truth, not in the error: against the geometric beam-axis \
         range the resolved range is {} higher on average (2 m/s; {} at 50 m/s), about {:.0} m \
         at the 4789 m slant range of 4500 m; every range figure shows both truths. The \
         vertical velocity carries the pattern's range-rate bias the same way, uncorrected \
         because pattern calibration is off in both presets (as in the seed): mean vx error \
         {} m/s at 2 m/s and {} m/s at 50 m/s.",
        fmt_g(sig_top),
        fmt_g(std::f64::consts::SQRT_2 * sig_top),
        top.map_or(0, |b| b.pair_resolutions),
        fmt_g(dis),
        if dis.is_finite() && (dis - 450.0).abs() < 100.0 {
            "close to"
        } else if dis < 450.0 {
            "below"
        } else {
            "above"
        },
        225.0 / sig_top,
        if ground_ok {
            "Near the ground the error falls to centimetres, as the seed says."
        } else {
            "Near the ground the error does NOT fall to centimetres (see the 0–1 m row)."
        },
        errs(&d2),
        errs(&d50),
        axis_pct(&d2),
        axis_pct(&d50),
        4789.0 * axis_rel(&d2),
        vx_bias(&d2),
        vx_bias(&d50),
    );
    let header = [
        "descent",
        "preset",
        "band_lo_m",
        "band_hi_m",
        "slots",
        "measurements",
        "resolution_errors",
        "pair_resolutions",
        "range_err_rms_m",
        "range_err_max_m",
        "range_err_mean_m",
        "noise_model_rms_m",
        "residue_disagreement_max_m",
    ];
    Ok(Study {
        assessment: None,
        name: "descent".into(),
        system: "lander".into(),
        title: "Descents at 2 m/s and 50 m/s: residues, the scan's fractional parts, resolved \
                range and its error by altitude (seed Fig. 1, 3–7)"
            .into(),
        figures,
        tables: vec![StudyFile {
            name: "descent_bands.csv".into(),
            caption: "Range error by altitude band for both descents (correctly resolved \
                      slots; resolution errors counted apart)."
                .into(),
            contents: csv_of(&header, &rows),
        }],
        rows,
        seed_claim: "Seed 000 Fig. 1 and 3 (the residues on the four frequencies, the scan's \
                     fractional parts at 4000 m) and Fig. 4–7 (SPEC A.7.2): descents from 4500 m at 2 m/s (to the \
                     ground) and 50 m/s (to 500 m), σ_rel = 0.01, k = 4, Δ = 0.05: error up \
                     to about 450 m near 4000 m, about 1.5 m at 100 m after the switch to \
                     f4, centimetres near the ground; range restored without errors."
            .into(),
        measured,
        difference,
        parameters: json!({
            "presets": [d2.name, d50.name],
            "seed": opts.seed,
            "band_edges_m": BAND_EDGES_M,
            "note": "descent always flies paper-2mps and paper-50mps; --preset is not used",
            "errors_over": "correctly resolved slots (resolution errors counted apart)",
            "switch_to_final_2mps": d2.summary["switch_to_final"],
            "range_error_vs_axis_relative_mean_2mps": axis_rel(&d2),
            "range_error_vs_axis_relative_mean_50mps": axis_rel(&d50),
            "velocity_bias_mps_2mps": d2.summary["velocity_bias_mps"],
            "velocity_bias_mps_50mps": d50.summary["velocity_bias_mps"],
            "resolution_errors_by_pair_2mps": d2.summary["resolution_errors_by_pair"],
            "resolution_errors_by_pair_50mps": d50.summary["resolution_errors_by_pair"],
        }),
    })
}

// ---------------------------------------------------------------------------------------

/// A short human-readable table of a study (without `--json`).
fn human_table(s: &Study) -> String {
    let mut out = format!("{} — {}\n", s.name, s.title);
    let cols: &[&str] = match s.name.as_str() {
        "unambiguous-range" => &[
            "pair",
            "ratio",
            "n_max",
            "range_m",
            "crt_bound_m",
            "seed_decided_by",
        ],
        "success" => &[
            "x_kind",
            "x",
            "method",
            "failures",
            "trials",
            "p_fail_mc",
            "ci95_hi",
            "p_fail_formula",
        ],
        _ => &[
            "descent",
            "band_lo_m",
            "band_hi_m",
            "measurements",
            "resolution_errors",
            "range_err_rms_m",
            "range_err_max_m",
            "residue_disagreement_max_m",
        ],
    };
    let cell = |v: &Value| match v {
        Value::Number(n) => n.as_f64().map_or_else(
            || n.to_string(),
            |x| {
                if x.fract() == 0.0 && x.abs() < 1e15 {
                    format!("{x:.0}")
                } else {
                    fmt_g(x)
                }
            },
        ),
        Value::String(t) => t.clone(),
        Value::Null => "-".into(),
        other => other.to_string(),
    };
    let table: Vec<Vec<String>> = std::iter::once(cols.iter().map(|c| c.to_string()).collect())
        .chain(
            s.rows
                .iter()
                .map(|r| cols.iter().map(|c| cell(&r[*c])).collect()),
        )
        .collect();
    let widths: Vec<usize> = (0..cols.len())
        .map(|i| {
            table
                .iter()
                .map(|r| r[i].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for r in &table {
        let line: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect();
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
    }
    let _ = writeln!(out, "seed:     {}", s.seed_claim);
    let _ = writeln!(out, "measured: {}", s.measured);
    let _ = writeln!(out, "note:     {}", s.difference);
    out
}
