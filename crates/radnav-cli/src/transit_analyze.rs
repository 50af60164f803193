//! `radnav transit analyze STUDY`: the transit radar's studies
//! ([`radnav_studies::transit`]) — option mapping and printing.

use crate::staging::StagedDir;
use crate::study::{study_error, text_summary};
use clap::Args;
use radnav_studies::transit;
use std::path::PathBuf;
use std::process::ExitCode;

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

/// `radnav transit analyze`.
pub fn run(args: AnalyzeArgs) -> anyhow::Result<ExitCode> {
    let d = transit::Options::default();
    let opts = transit::Options {
        preset: args.preset.clone(),
        scenario: args.scenario.clone(),
        seed: args.seed,
        passes: args.passes.unwrap_or(d.passes),
        trials: args.trials.unwrap_or(d.trials),
    };
    let st = transit::study(&args.study, &opts).map_err(study_error)?;
    if let Some(dir) = &args.out {
        let stage = StagedDir::new(dir)?;
        let written = st.write(&stage.path()).map_err(study_error)?;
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
    out!("{}", text_summary(&st, &[]))?;
    Ok(ExitCode::SUCCESS)
}
