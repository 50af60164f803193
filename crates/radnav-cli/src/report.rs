//! `radnav report`: run the seed presets of both systems and write the reproduction
//! report ([`radnav_studies::report`]) — option mapping and printing.

use crate::staging::StagedDir;
use crate::study::study_error;
use clap::Args;
use radnav_studies::report;
use serde_json::json;
use std::path::PathBuf;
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

/// `radnav report`.
pub fn run(args: &ReportArgs) -> anyhow::Result<ExitCode> {
    let t0 = Instant::now();
    let opts = report::Options {
        seed: args.seed,
        descents: args.descents,
        quick: args.quick,
        only: args.only.clone(),
        threads: 0,
    };
    let report =
        report::build(&opts, &mut |name| note!("report: {name} …")).map_err(study_error)?;
    let stage = StagedDir::new(&args.out)?;
    let written = report::write(&report, &stage.path()).map_err(study_error)?;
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
