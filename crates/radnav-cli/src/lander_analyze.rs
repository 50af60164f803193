//! `radnav lander analyze STUDY`: the landing radar's studies
//! ([`radnav_studies::lander`]) — option mapping and printing.

use crate::staging::StagedDir;
use crate::study::{study_error, text_summary};
use clap::builder::PossibleValuesParser;
use clap::Args;
use radnav_io::lander::presets::PRESETS;
use radnav_studies::lander;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `radnav lander analyze`.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// The study: unambiguous-range, success or descent.
    #[arg(value_parser = PossibleValuesParser::new(lander::STUDIES))]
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
    let opts = lander::Options {
        preset: args.preset.clone(),
        seed: args.seed,
        trials: args.trials,
    };
    let s = lander::study(&args.study, &opts).map_err(study_error)?;
    if let Some(dir) = &args.out {
        let stage = StagedDir::new(dir)?;
        let written = s.write(&stage.path()).map_err(study_error)?;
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
        out!("{}", text_summary(&s, text_columns(&s.name)))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The columns of a study's terminal table.
fn text_columns(study: &str) -> &'static [&'static str] {
    match study {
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
    }
}
