//! The `radnav` command-line tool as a library: argument parsing, option mapping and
//! printing; the algorithms live in the library crates. The binary (`src/main.rs`) calls
//! [`main_entry`]; fuzz targets and tests reach the parsers here in-process. Exit codes:
//! 0 ok, 1 failure (including any bad JSON line), 2 bad usage.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub mod filter;
pub mod jsonl;
pub mod lander;
pub mod lander_analyze;
pub mod lander_sim;
pub mod lander_trial;
pub mod report;
pub mod study;
pub mod transit;
pub mod transit_analyze;
pub mod transit_sim;
pub mod work;

/// radnav: simulate and process radar navigation measurements.
///
/// Part A (`lander`): a four-beam lunar-landing radar — velocity vector, surface normal,
/// range ambiguity, descents and statistical trials. Part B (`transit`): a three-beam
/// ground radar crossed by a space object — track solution and echo processing.
#[derive(Parser, Debug)]
#[command(name = "radnav", version)]
#[command(after_help = "Examples:\n  \
  echo '{\"beam_range_rates_mps\": [-1.8794, -1.8794, -1.8794, -1.8794]}' | radnav lander velocity\n  \
  echo '{\"ranges_m\": [1064.2, 1064.2, 1064.2, 1064.2]}' | radnav lander normal --method lsq")]
pub struct Cli {
    #[command(subcommand)]
    system: System,
}

#[derive(Subcommand, Debug)]
enum System {
    /// Part A: the four-beam lunar-landing radar.
    #[command(subcommand)]
    Lander(lander::LanderCmd),
    /// Part B: the three-beam transit radar.
    #[command(subcommand)]
    Transit(transit::TransitCmd),
    /// Estimation building blocks (Kalman filter) on JSON lines, for checking against
    /// other tools.
    #[command(subcommand)]
    Filter(filter::FilterCmd),
    /// Run the seed presets of both systems and write a self-contained HTML report
    /// (index.html with every figure inline, the figures and CSV files beside it).
    #[command(
        after_help = "Example:\n  radnav report --out radnav-report\n  radnav report --quick --out /tmp/r   (reduced budgets)"
    )]
    Report(report::ReportArgs),
}

/// Parse the command line and run the command; the process's exit code.
pub fn main_entry() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.system {
        System::Lander(cmd) => lander::run(cmd),
        System::Transit(cmd) => transit::run(cmd),
        System::Filter(cmd) => filter::run(cmd),
        System::Report(args) => report::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("radnav: error: {e:#}");
            ExitCode::from(1)
        }
    }
}
