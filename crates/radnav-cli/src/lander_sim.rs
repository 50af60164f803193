//! `radnav lander simulate | presets | preset`: the descent simulation (SPEC A.2, A.3,
//! A.7) — parsing and wiring only; the engine is `radnav_lander::descent`, the files and
//! figures `radnav_io`.

use crate::staging::StagedDir;
use anyhow::{anyhow, Context};
use clap::builder::PossibleValuesParser;
use clap::Args;
use radnav_io::lander::presets::{preset, DEFAULT_PRESET, PRESETS};
use radnav_io::lander::scenario::Scenario;
use radnav_io::simulate::SimulationOutput;
use radnav_lander::descent::{standard_resolver, CycleRecord, Descent, DescentSink, SlotRecord};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `radnav lander simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// A built-in scenario (default paper-2mps); see `radnav lander presets`.
    #[arg(long, value_parser = PossibleValuesParser::new(PRESETS.map(|p| p.name)), conflicts_with = "scenario")]
    preset: Option<String>,
    /// A scenario file (TOML); start from `radnav lander preset paper-2mps > my.toml`.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Override the scenario's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Output directory (created if needed; files of the same name are replaced, others
    /// kept). All or nothing: the files are staged beside it and moved in when complete,
    /// so a failed run leaves it as it was.
    #[arg(long, default_value = "radnav-out")]
    out: PathBuf,
    /// Also write the summary as one compact JSON line, last on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    work: crate::work::WorkArgs,
}

/// Arguments of `radnav lander preset`.
#[derive(Args, Debug)]
pub struct PresetArgs {
    /// The preset's name.
    #[arg(value_parser = PossibleValuesParser::new(PRESETS.map(|p| p.name)))]
    name: String,
}

/// `radnav lander presets`: one line per preset, name and description.
pub fn run_presets() -> anyhow::Result<ExitCode> {
    for p in &PRESETS {
        let sc = Scenario::parse(p.text, p.name).map_err(|e| anyhow!("built-in preset: {e}"))?;
        let mark = if p.name == DEFAULT_PRESET {
            " (default)"
        } else {
            ""
        };
        outln!("{}{mark}\t{}", p.name, sc.description)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `radnav lander preset NAME`: print the preset as an editable scenario file.
pub fn run_preset(args: &PresetArgs) -> anyhow::Result<ExitCode> {
    let p = preset(&args.name).ok_or_else(|| anyhow!("no preset {:?}", args.name))?;
    out!("{}", p.text)?;
    Ok(ExitCode::SUCCESS)
}

/// Forwards records to the output files and moves the progress line.
struct WithProgress<'a> {
    out: &'a mut SimulationOutput,
    bar: &'a crate::progress::Progress,
}

impl DescentSink for WithProgress<'_> {
    fn slot(&mut self, r: &SlotRecord) {
        self.out.slot(r);
        if r.index % 1024 == 0 {
            self.bar.set(r.index);
        }
    }
    fn cycle(&mut self, c: &CycleRecord) {
        self.out.cycle(c);
    }
}

/// `radnav lander simulate`.
pub fn run_simulate(args: &SimulateArgs) -> anyhow::Result<ExitCode> {
    let (text, name, base): (String, String, PathBuf) = match (&args.scenario, &args.preset) {
        (Some(path), _) => (
            std::fs::read_to_string(path)
                .with_context(|| format!("cannot read scenario {}", path.display()))?,
            path.display().to_string(),
            path.parent()
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        ),
        (None, name) => {
            let name = name.as_deref().unwrap_or(DEFAULT_PRESET);
            let p = preset(name).ok_or_else(|| anyhow!("no preset {name:?}"))?;
            (
                p.text.to_string(),
                format!("preset:{name}"),
                PathBuf::from("."),
            )
        }
    };
    let mut scenario = Scenario::parse(&text, &name)?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    let params = scenario.to_params(&text, &name, &base)?;
    if let Some(code) =
        crate::work::gate_simulate(&args.work, args.json, &scenario, &params, &text, &name)?
    {
        return Ok(code);
    }
    let descent = Descent::new(params, &standard_resolver)
        .map_err(crate::params::scenario_error)
        .with_context(|| format!("scenario {name}"))?;
    let out_dir = &args.out;
    let stage = StagedDir::new(out_dir)?;
    let mut out = SimulationOutput::create(
        &stage.path(),
        &descent,
        scenario.instrument.carrier_mhz * 1e6,
    )
    .with_context(|| format!("cannot write to {}", out_dir.display()))?;
    let bar = crate::progress::Progress::stderr(
        &format!("lander simulate {}", scenario.name),
        descent.slot_count(),
        "slots",
    );
    let outcome = descent.run(
        scenario.seed,
        0,
        &mut WithProgress {
            out: &mut out,
            bar: &bar,
        },
    )?;
    bar.finish(descent.slot_count());
    let summary = out
        .finish(&descent, &outcome, &scenario, scenario.seed, &name)
        .with_context(|| format!("cannot write to {}", out_dir.display()))?;
    stage.commit()?;
    if args.json {
        outln!("{}", serde_json::to_string(&summary)?)?;
    } else {
        let o = &summary["overall"];
        outln!(
            "{}: {} slots ({} cycles), {} resolved, {} resolution errors, seed {}",
            scenario.name,
            outcome.slots,
            outcome.cycles,
            summary["resolved"],
            outcome.resolution_errors(),
            scenario.seed
        )?;
        if let Some(s) = outcome.switch {
            outln!(
                "switch to f4 at t = {:.1} s, altitude {:.1} m{}",
                s.t_s,
                s.altitude_m,
                if s.early {
                    " (EARLY: triggered by a wrong resolution)"
                } else {
                    ""
                }
            )?;
        }
        outln!(
            "range error RMS {:.3} m (relative {:.4}); velocity error RMS x {:.4}, y {:.4}, z {:.4} m/s",
            o["range_error_m"]["rms"].as_f64().unwrap_or(f64::NAN),
            o["range_error_relative"]["rms"].as_f64().unwrap_or(f64::NAN),
            o["velocity_error_mps"]["x"]["rms"].as_f64().unwrap_or(f64::NAN),
            o["velocity_error_mps"]["y"]["rms"].as_f64().unwrap_or(f64::NAN),
            o["velocity_error_mps"]["z"]["rms"].as_f64().unwrap_or(f64::NAN),
        )?;
        let b = &summary["velocity_bias_mps"];
        outln!(
            "velocity mean error (bias) x {:+.4}, y {:+.4}, z {:+.4} m/s: {}",
            b["x"].as_f64().unwrap_or(f64::NAN),
            b["y"].as_f64().unwrap_or(f64::NAN),
            b["z"].as_f64().unwrap_or(f64::NAN),
            b["cause"].as_str().unwrap_or("")
        )?;
        outln!(
            "range error against the geometric beam axis: mean {:+.3} % (the pattern-mean range lies that far above it)",
            100.0 * o["range_error_vs_axis_relative"]["mean"].as_f64().unwrap_or(f64::NAN),
        )?;
        outln!(
            "wrote {} files to {}",
            summary["files"].as_array().map_or(0, Vec::len),
            out_dir.display()
        )?;
    }
    // A figure with nothing to show is not written; say which and why (stderr, so that
    // `--json` keeps its one line; after the results, so that a failed write of those
    // stays the one error line).
    for f in summary["figures_not_written"]
        .as_array()
        .into_iter()
        .flatten()
    {
        note!(
            "radnav: simulate: figure {} not written: {}",
            f["file"].as_str().unwrap_or("?"),
            f["reason"].as_str().unwrap_or("?")
        );
    }
    Ok(ExitCode::SUCCESS)
}
