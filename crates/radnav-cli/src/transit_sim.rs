//! `radnav transit simulate | process | montecarlo`: the echo signal chain of Part B
//! (SPEC B.5–B.7), over radnav-transit's `pass`, `chain` and `montecarlo` modules.

use crate::staging::StagedDir;
use anyhow::{bail, Context};
use clap::Args;
use radnav_io::transit::echo_figure::processed_echoes_svg;
use radnav_io::transit::{echoes_csv, presets, scenario as scenario_file, truth_json};
use radnav_transit::chain::{process, ChainConfig, FilterKind};
use radnav_transit::geometry::BeamOffsets;
use radnav_transit::montecarlo;
use radnav_transit::pass::simulate_scenario;
use radnav_transit::scenario::Scenario;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Where the scenario comes from.
#[derive(Args, Debug)]
pub struct ScenarioArgs {
    /// A built-in preset (`paper`; `iss`, `debris`: passes from real orbits).
    #[arg(long, conflicts_with = "scenario")]
    preset: Option<String>,
    /// A scenario file (TOML; see scenarios/transit-paper.toml, and
    /// scenarios/transit-iss.toml for a pass from a TLE over a site).
    #[arg(long)]
    scenario: Option<PathBuf>,
}

impl ScenarioArgs {
    /// The scenario file's path, or `preset NAME`, for messages.
    fn label(&self) -> String {
        match (&self.preset, &self.scenario) {
            (_, Some(path)) => path.display().to_string(),
            (Some(name), None) => format!("preset {name}"),
            (None, None) => "preset paper".into(),
        }
    }

    fn load(&self) -> anyhow::Result<Scenario> {
        match (&self.preset, &self.scenario) {
            // An [orbit]'s element file is relative to the scenario file.
            (_, Some(path)) => Ok(scenario_file::from_file(path)?),
            (Some(name), None) => Ok(presets::preset(name)?),
            (None, None) => Ok(presets::preset("paper")?),
        }
    }
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Seed of the random streams.
    #[arg(long, default_value = "1")]
    seed: u64,
    /// Pass index (a second key of the random streams, as in montecarlo).
    #[arg(long, default_value = "0")]
    pass: u64,
    /// Output directory (created if absent; echoes.csv and truth.json replaced, other
    /// files kept). Both files are moved in together when complete: a failed run leaves
    /// the directory as it was.
    #[arg(long, default_value = ".")]
    out: PathBuf,
    /// Print the summary as one compact JSON line.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    work: crate::work::TransitWorkArgs,
}

#[derive(Args, Debug)]
pub struct ProcessArgs {
    /// echoes.csv with the header `t_s,ch1,ch2,ch3` and uniformly spaced times.
    file: PathBuf,
    /// Beam offset a along OY, metres.
    #[arg(long = "a-m")]
    a_m: f64,
    /// Beam offset b along OX, metres.
    #[arg(long = "b-m")]
    b_m: f64,
    /// Threshold as a fraction of the largest peak over the channels (default: the
    /// scenario's).
    #[arg(long)]
    threshold: Option<f64>,
    /// raw | narrow | wide | dual | imm | narrow-rts. Every filter but `raw` reports
    /// calibrated σ: the crossing bias (filter lag and curvature, the threshold from a
    /// noise-raised peak) is removed and the full covariance of the six times, found by
    /// processing replicas of the fitted pulses with the measured noise, weights the
    /// generalised least squares that gives the track's σ. `raw` is uncalibrated (its
    /// noise crosses the threshold many times near each edge): no σ is printed and the
    /// JSON has an `uncalibrated` reason instead of the σ fields.
    #[arg(long, default_value = "dual")]
    filter: String,
    /// Noise σ of the raw samples (default: estimated from the data).
    #[arg(long = "noise-sigma")]
    noise_sigma: Option<f64>,
    /// Filter tuning (q's, α, β, hysteresis) from this preset or scenario (default paper).
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Print the result as one compact JSON line (last on stdout).
    #[arg(long)]
    json: bool,
    /// Write an SVG of the channels raw and filtered with the crossings marked (default
    /// path: FILE with the extension replaced by `-<filter>.svg`).
    #[arg(long, num_args = 0..=1)]
    #[allow(clippy::option_option)]
    plot: Option<Option<PathBuf>>,
    /// A truth.json of this pass (from `transit simulate`): print each estimate's error
    /// and z = (estimate − truth)/σ. The file must match the processing: its `threshold`,
    /// `a_m`, `b_m`, `sample_rate_hz` and, with --preset/--scenario, `scenario`, and its
    /// crossing times must lie within a pulse duration of the measured ones.
    #[arg(long)]
    truth: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct MonteCarloArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Number of passes.
    #[arg(long)]
    passes: usize,
    /// Seed.
    #[arg(long, default_value = "1")]
    seed: u64,
    /// Threshold as a fraction of the largest peak (default: the scenario's); the truth's
    /// crossing times are taken at the same fraction.
    #[arg(long)]
    threshold: Option<f64>,
    /// Print the summary as one compact JSON line (last on stdout).
    #[arg(long)]
    json: bool,
}

/// The true values of a truth.json checked against the processing (see
/// `ProcessArgs::truth`); every error names the file and the field.
fn read_truth(
    path: &Path,
    args: &ProcessArgs,
    scenario_name: &str,
    threshold: f64,
    t0: f64,
    dt: f64,
    samples: usize,
) -> anyhow::Result<montecarlo::TrackTruth> {
    let p = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {p}"))?;
    let v = truth_json::TruthJson::parse(&text, &p.to_string())?;
    let num = |key: &str| v.number(key);
    let times_s = v.times_s()?;
    let close = |a: f64, b: f64, rel: f64| (a - b).abs() <= rel * a.abs().max(b.abs());
    let th = num("threshold")?;
    if !close(th, threshold, 1e-9) {
        bail!(
            "{p}: field `threshold` is {th} but the echoes are processed at threshold {threshold}: its crossing times are of another threshold (pass --threshold {th})"
        );
    }
    let a = num("a_m")?;
    if !close(a, args.a_m, 1e-9) {
        bail!("{p}: field `a_m` is {a} but --a-m is {}", args.a_m);
    }
    let b = num("b_m")?;
    if !close(b, args.b_m, 1e-9) {
        bail!("{p}: field `b_m` is {b} but --b-m is {}", args.b_m);
    }
    let fs = num("sample_rate_hz")?;
    if !close(fs, 1.0 / dt, 1e-6) {
        bail!(
            "{p}: field `sample_rate_hz` is {fs} but {} is sampled at {} Hz",
            args.file.display(),
            1.0 / dt
        );
    }
    if args.scenario.preset.is_some() || args.scenario.scenario.is_some() {
        if let Some(name) = v.scenario() {
            if name.as_str() != Some(scenario_name) {
                bail!("{p}: field `scenario` is {name} but the processing scenario is `{scenario_name}`");
            }
        }
    }
    let t_end = t0 + (samples.saturating_sub(1)) as f64 * dt;
    for (k, &t) in times_s.iter().enumerate() {
        if !(t0..=t_end).contains(&t) {
            bail!(
                "{p}: field `times_s[{k}]` = {t} s lies outside the record of {} ({t0} … {t_end} s)",
                args.file.display()
            );
        }
    }
    Ok(v.track_truth()?)
}

/// Refuses a truth whose crossing times are further than the shortest true pulse
/// duration from the measured ones: it is the truth of another pass.
fn check_truth_times(
    path: &Path,
    truth: &montecarlo::TrackTruth,
    measured: &[f64; 6],
) -> anyhow::Result<()> {
    let t = truth.times_s;
    let shortest = [t[1] - t[0], t[3] - t[2], t[5] - t[4]]
        .into_iter()
        .fold(f64::INFINITY, f64::min)
        .abs();
    for k in 0..6 {
        if (measured[k] - t[k]).abs() > shortest {
            bail!(
                "{}: field `times_s[{k}]` = {} s is {:.3} s from the measured crossing {} s, more than a pulse duration ({shortest:.3} s): the truth is of another pass",
                path.display(),
                t[k],
                (measured[k] - t[k]).abs(),
                measured[k]
            );
        }
    }
    Ok(())
}

pub fn simulate(args: SimulateArgs) -> anyhow::Result<ExitCode> {
    let s = args.scenario.load()?;
    if let Some(code) =
        crate::work::gate_transit_simulate(&args.work, args.json, &s, &args.scenario.label())?
    {
        return Ok(code);
    }
    let p = simulate_scenario(&s, args.seed, args.pass)?;
    let stage = StagedDir::new(&args.out)?;
    let dir = stage.path();
    let csv_path = args.out.join("echoes.csv");
    let csv = echoes_csv::to_csv(
        p.t0_s,
        p.dt_s,
        [&p.channels[0], &p.channels[1], &p.channels[2]],
    );
    std::fs::write(dir.join("echoes.csv"), csv)
        .with_context(|| format!("writing {}", csv_path.display()))?;
    let truth_path = args.out.join("truth.json");
    std::fs::write(
        dir.join("truth.json"),
        truth_json::to_string(&p.truth, &s.name, args.seed, args.pass)?,
    )
    .with_context(|| format!("writing {}", truth_path.display()))?;
    stage.commit()?;
    let summary = json!({
        "echoes": csv_path.display().to_string(),
        "truth": truth_path.display().to_string(),
        "samples": p.channels[0].len(),
        "seed": args.seed,
        "scenario": s.name,
    });
    if args.json {
        outln!("{}", serde_json::to_string(&summary)?)?;
    } else {
        outln!(
            "wrote {} ({} samples per channel) and {}",
            csv_path.display(),
            p.channels[0].len(),
            truth_path.display()
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

/// (t0, dt, channels) of an echoes.csv.
fn read_echoes(path: &Path) -> anyhow::Result<(f64, f64, [Vec<f64>; 3])> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let e = echoes_csv::parse(&text, &path.display().to_string())?;
    Ok((e.t0_s, e.dt_s, e.channels))
}

pub fn process_cmd(args: ProcessArgs) -> anyhow::Result<ExitCode> {
    let s = args.scenario.load()?;
    let flag = |p| crate::params::transit_sim_flag(p, args.threshold.is_some());
    let lib_err = |e: radnav_transit::SignalError| crate::params::transit_error(e, flag);
    let kind: FilterKind = args.filter.parse().map_err(lib_err)?;
    let offsets =
        BeamOffsets::new(args.a_m, args.b_m).map_err(|e| crate::params::transit_error(e, flag))?;
    let mut cfg = ChainConfig::from_scenario(&s);
    if let Some(th) = args.threshold {
        if !(th > 0.0 && th < 1.0) {
            bail!("--threshold must lie in (0, 1), got {th}");
        }
        cfg.threshold = th;
    }
    if let Some(n) = args.noise_sigma {
        if !(n.is_finite() && n > 0.0) {
            bail!("--noise-sigma must be positive and finite, got {n}");
        }
        cfg.noise_sigma = Some(n);
    }
    let (t0, dt, ch) = read_echoes(&args.file)?;
    let refs = [&ch[0][..], &ch[1][..], &ch[2][..]];
    let truth = match &args.truth {
        Some(path) => Some((
            path,
            read_truth(path, &args, &s.name, cfg.threshold, t0, dt, ch[0].len())?,
        )),
        None => None,
    };
    let out = process(refs, t0, dt, offsets, kind, &cfg).map_err(lib_err)?;
    let pz = match &truth {
        Some((path, t)) => {
            check_truth_times(path, t, &out.times_s)?;
            Some((path, t, montecarlo::pass_z(&out, t)))
        }
        None => None,
    };
    let mut plot_path = None;
    if let Some(p) = &args.plot {
        let path = match p {
            Some(p) => p.clone(),
            None => {
                let stem = args.file.with_extension("");
                PathBuf::from(format!("{}-{}.svg", stem.display(), kind.name()))
            }
        };
        let svg =
            processed_echoes_svg(&refs, t0, dt, &out, truth.as_ref().map(|(_, t)| &t.times_s));
        std::fs::write(&path, svg).with_context(|| format!("writing {}", path.display()))?;
        plot_path = Some(path.display().to_string());
    }
    let tr = &out.track;
    let mut v = radnav_io::transit::process_json::process_json(&out, kind, cfg.threshold)?;
    if let Some(p) = &plot_path {
        v["plot"] = json!(p);
    }
    if let Some((path, t, z)) = &pz {
        let mut tv = serde_json::to_value(t)?;
        tv["file"] = json!(path.display().to_string());
        v["truth"] = tv;
        v["error"] = json!({
            "times_s": z.times_err_s, "l_mps": z.l_err_mps, "m_mps": z.m_err_mps,
            "v_f_mps": z.v_f_err_mps, "mu_deg": z.mu_err_deg, "r_m": z.r_err_m,
        });
        v["z"] = json!({
            "times": z.times_z, "l": z.l_z, "m": z.m_z, "v_f": z.v_f_z, "mu": z.mu_z,
            "r": z.r_z, "nees_l_m_r": z.nees,
        });
    }
    let zs = |z: Option<f64>| match z {
        Some(z) => format!("z {z:+.2}"),
        None => "z none (no σ)".to_string(),
    };
    if args.json {
        outln!("{}", serde_json::to_string(&v)?)?;
    } else {
        outln!(
            "filter {}  noise sigma {:.4}  threshold {:.4} (fraction {} of peak {:.4})",
            kind.name(),
            out.noise_sigma,
            out.threshold_level,
            cfg.threshold,
            out.peak
        )?;
        for (i, name) in ["A", "B", "C", "D", "E", "F"].iter().enumerate() {
            match &out.sigmas_t_s {
                Some(st) => outln!("t_{name} = {:.6} s ± {:.2e}", out.times_s[i], st[i])?,
                None => outln!("t_{name} = {:.6} s (uncalibrated)", out.times_s[i])?,
            }
        }
        if let Some(r) = &out.uncalibrated {
            outln!("sigma: {r}")?;
        }
        outln!(
            "durations t_AB, t_CD, t_EF = {:.6}, {:.6}, {:.6} s",
            out.durations_s[0],
            out.durations_s[1],
            out.durations_s[2]
        )?;
        outln!(
            "offsets t_CA, t_CE = {:.6}, {:.6} s",
            out.offsets_s[0],
            out.offsets_s[1]
        )?;
        let pm = |x: Option<f64>| x.map(|s| format!(" ± {s:.3}")).unwrap_or_default();
        outln!(
            "track ({}): l = {:.3}{} m/s, m = {:.3}{} m/s",
            tr.method,
            tr.l_mps,
            pm(tr.sigma_l_mps),
            tr.m_mps,
            pm(tr.sigma_m_mps)
        )?;
        outln!(
            "  V_f = {:.3}{} m/s, mu = {:.3}{} deg, R = {:.1}{} m",
            tr.v_f_mps,
            pm(tr.sigma_v_f_mps),
            tr.mu_deg,
            pm(tr.sigma_mu_deg),
            tr.r_m,
            pm(tr.sigma_r_m)
        )?;
        outln!(
            "  point ({:.1}, {:.1}) m at t0 = {:.6} s; switches {}",
            tr.x0_m,
            tr.y0_m,
            tr.t0_s,
            out.switches()
        )?;
        if let Some(p) = &plot_path {
            outln!("plot: {p}")?;
        }
        if let Some((path, t, z)) = &pz {
            outln!("against the truth {}:", path.display())?;
            for (i, name) in ["A", "B", "C", "D", "E", "F"].iter().enumerate() {
                outln!(
                    "  t_{name}: true {:.6} s, error {:+.3e} s, {}",
                    t.times_s[i],
                    z.times_err_s[i],
                    zs(z.times_z[i])
                )?;
            }
            for (name, tv, e, unit, zz) in [
                ("l", t.l_mps, z.l_err_mps, "m/s", z.l_z),
                ("m", t.m_mps, z.m_err_mps, "m/s", z.m_z),
                ("V_f", t.v_f_mps, z.v_f_err_mps, "m/s", z.v_f_z),
                ("mu", t.mu_deg, z.mu_err_deg, "deg", z.mu_z),
                ("R", t.r_m, z.r_err_m, "m", z.r_z),
            ] {
                outln!(
                    "  {name}: true {tv:.3} {unit}, error {e:+.3} {unit}, {}",
                    zs(zz)
                )?;
            }
            match z.nees {
                Some(q) => outln!("  NEES of (l, m, R): {q:.2} (chi2 with 3 degrees of freedom; 1σ/2σ/3σ at {:.2}/{:.2}/{:.2})",
                    montecarlo::CHI2_3_QUANTILES[0], montecarlo::CHI2_3_QUANTILES[1], montecarlo::CHI2_3_QUANTILES[2])?,
                None => outln!("  NEES of (l, m, R): none (no lsq covariance)")?,
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn montecarlo_cmd(args: MonteCarloArgs) -> anyhow::Result<ExitCode> {
    if args.passes == 0 {
        bail!("--passes must be at least 1");
    }
    let mut s = args.scenario.load()?;
    if let Some(th) = args.threshold {
        if !(th > 0.0 && th < 1.0) {
            bail!("--threshold must lie in (0, 1), got {th}");
        }
        s.processing.threshold = th;
    }
    let n = args.passes;
    // The scenario sets the beams and the noise here; only the threshold may be a flag's.
    let flag = |p| match p {
        radnav_transit::Param::Threshold | radnav_transit::Param::Passes => {
            crate::params::transit_sim_flag(p, args.threshold.is_some())
        }
        _ => None,
    };
    let params = montecarlo::MonteCarloParams::from_scenario(&s)
        .map_err(|e| crate::params::transit_error(e, flag))?;
    let progress = crate::progress::Progress::stderr("transit montecarlo", n as u64, "passes");
    let mut done = 0;
    let summary = montecarlo::run(&params, n, args.seed, &FilterKind::ALL, |i| {
        done = i as u64 + 1;
        progress.set(done);
    });
    progress.finish(done);
    let summary = summary?;
    if args.json {
        outln!("{}", serde_json::to_string(&summary)?)?;
    } else {
        outln!(
            "{} passes of {} (SNR {}, threshold {}), seed {}: {} samples in {:.2} s ({:.3e} samples/s)",
            summary.passes, summary.scenario, summary.snr, summary.threshold, summary.seed,
            summary.samples, summary.wall_s, summary.samples_per_s
        )?;
        outln!(
            "{:>10} {:>12} {:>12} {:>10} {:>10} {:>9} {:>9} {:>6} {:>9}",
            "filter",
            "dur_rel_rms",
            "dur_rel_mean",
            "off_rel",
            "V_f_rel",
            "mu_deg",
            "R_rel",
            "fail",
            "sw/pass"
        )?;
        for k in FilterKind::ALL {
            if let Some(f) = summary.filters.get(k.name()) {
                outln!(
                    "{:>10} {:>12.5} {:>12.5} {:>10.5} {:>10.5} {:>9.3} {:>9.5} {:>6} {:>9.2}",
                    k.name(),
                    f.duration_rel_err_rms,
                    f.duration_rel_err_mean,
                    f.offset_rel_err_rms,
                    f.v_f_rel_err_rms,
                    f.mu_err_rms_deg,
                    f.r_rel_err_rms,
                    f.failures,
                    f.switches_per_pass
                )?;
            }
        }
        outln!("calibration: z = (estimate - truth)/sigma, RMS (mean); NEES of (l, m, R) against chi2_3, fraction within 1/2/3 sigma (calibrated: 0.683/0.954/0.997)")?;
        outln!(
            "{:>10} {:>17} {:>17} {:>17} {:>17} {:>8} {:>17}",
            "filter",
            "times",
            "V_f",
            "mu",
            "R",
            "NEES",
            "in 1/2/3 sigma"
        )?;
        let zc = |z: &montecarlo::ZStats| match (z.rms, z.mean) {
            (Some(r), Some(m)) => format!("{r:.2} ({m:+.2})"),
            _ => "no sigma".to_string(),
        };
        for k in FilterKind::ALL {
            if let Some(f) = summary.filters.get(k.name()) {
                let c = &f.calibration;
                if f.uncalibrated.is_some() {
                    outln!("{:>10} uncalibrated (no sigma is reported)", k.name())?;
                    continue;
                }
                let (nees, within) = match (
                    c.nees.mean,
                    c.nees.within_1sigma,
                    c.nees.within_2sigma,
                    c.nees.within_3sigma,
                ) {
                    (Some(m), Some(a), Some(b), Some(d)) => {
                        (format!("{m:.1}"), format!("{a:.2}/{b:.2}/{d:.2}"))
                    }
                    _ => ("none".to_string(), "no covariance".to_string()),
                };
                outln!(
                    "{:>10} {:>17} {:>17} {:>17} {:>17} {:>8} {:>17}",
                    k.name(),
                    zc(&c.times),
                    zc(&c.v_f),
                    zc(&c.mu),
                    zc(&c.r),
                    nees,
                    within
                )?;
            }
        }
        print_efficiency(&summary)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The Cramér–Rao bound of the run's pass and each filter's RMS error over it.
fn print_efficiency(summary: &montecarlo::Summary) -> anyhow::Result<()> {
    let Some(b) = &summary.crb else {
        outln!(
            "Cramer-Rao bound: not computed ({})",
            summary.crb_error.as_deref().unwrap_or("no reason given")
        )?;
        return Ok(());
    };
    outln!(
        "Cramer-Rao bound (docs/transit-crb.md; any unbiased estimator from these samples): times {:.3} ms (RMS of the six), durations {:.2e} relative, V_f {:.3} m/s, mu {:.4} deg, R {:.2} m",
        1e3 * b.times_sigma_rms_s,
        b.duration_rel_sigma_rms,
        b.sigma_v_f_mps,
        b.sigma_mu_deg,
        b.sigma_r_m
    )?;
    outln!("efficiency: RMS error / bound (1 = the best possible; bias counts in the RMS)")?;
    outln!(
        "{:>10} {:>9} {:>9} {:>9} {:>9}",
        "filter",
        "times",
        "V_f",
        "mu",
        "R"
    )?;
    let r = |v: Option<f64>| v.map_or("none".to_string(), |v| format!("{v:.1}"));
    for k in FilterKind::ALL {
        if let Some(f) = summary.filters.get(k.name()) {
            let e = &f.efficiency;
            outln!(
                "{:>10} {:>9} {:>9} {:>9} {:>9}",
                k.name(),
                r(e.times),
                r(e.v_f),
                r(e.mu),
                r(e.r)
            )?;
        }
    }
    Ok(())
}
