//! The `radnav` command-line tool as a library: argument parsing, option mapping and
//! printing; the algorithms live in the library crates. The binary (`src/main.rs`) calls
//! [`main_entry`]; fuzz targets and tests reach the parsers here in-process. Exit codes:
//! 0 ok, 1 failure (including any bad JSON line), 2 bad usage.
//!
//! Output is checked: every write to standard output goes through [`write_stdout`] (the
//! `outln!`/`out!` macros), whose failure (a closed pipe, a full disk) ends the program
//! with one line on stderr and exit code 1; a closed standard output is refused before
//! any work starts ([`check_stdout`]); stdout is flushed explicitly at the end. Notes on
//! stderr (`note!`) never fail the run: a closed or full stderr only loses them.

#![forbid(unsafe_code)]

use clap::{Parser, Subcommand};
use std::io::Write as _;
use std::process::ExitCode;

/// `println!` on standard output, returning `anyhow::Result<()>` instead of panicking.
macro_rules! outln {
    () => {
        $crate::write_stdout(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` on standard output, returning `anyhow::Result<()>` instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::write_stdout(format_args!($($arg)*))
    };
}

/// `eprintln!` that never panics: a closed or full stderr loses the note, nothing more.
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

pub mod filter;
pub mod jsonl;
pub mod lander;
pub mod lander_analyze;
pub mod lander_sim;
pub mod lander_trial;
pub mod params;
pub mod progress;
pub mod report;
pub mod staging;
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
///
/// Exit codes: 0 when the command succeeded and all its output was written; 1 on any
/// failure, including a failed write to stdout; 2 for bad usage. `--help` and
/// `--version` exit 0 only when their text was written.
pub fn main_entry() -> ExitCode {
    if let Err(e) = check_stdout() {
        note!("radnav: error: {e:#}");
        return ExitCode::from(1);
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(&e),
    };
    let result = match cli.system {
        System::Lander(cmd) => lander::run(cmd),
        System::Transit(cmd) => transit::run(cmd),
        System::Filter(cmd) => filter::run(cmd),
        System::Report(args) => report::run(&args),
    }
    .and_then(|code| flush_stdout().map(|()| code));
    match result {
        Ok(code) => code,
        Err(e) => {
            note!("radnav: error: {e:#}");
            ExitCode::from(1)
        }
    }
}

/// Print clap's help, version or usage error and choose the exit code: a usage error
/// (on stderr) keeps clap's code 2; help and version (on stdout) exit 0 only if the text
/// was written, else 1 with a message.
fn clap_exit(e: &clap::Error) -> ExitCode {
    let printed = e.print();
    if e.use_stderr() {
        return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
    }
    match printed.map_err(stdout_error).and_then(|()| flush_stdout()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            note!("radnav: error: {err:#}");
            ExitCode::from(1)
        }
    }
}

fn stdout_error(e: std::io::Error) -> anyhow::Error {
    anyhow::anyhow!("writing to standard output: {e}")
}

/// Write formatted text to standard output (the `outln!`/`out!` macros). A failed write
/// — a pipe whose reader has gone, a full disk — is an error naming standard output.
pub fn write_stdout(args: std::fmt::Arguments<'_>) -> anyhow::Result<()> {
    std::io::stdout()
        .lock()
        .write_fmt(args)
        .map_err(stdout_error)
}

/// Flush standard output, reporting a failure (std's buffer is otherwise flushed at
/// exit with errors ignored).
pub fn flush_stdout() -> anyhow::Result<()> {
    std::io::stdout().flush().map_err(stdout_error)
}

static STDOUT_CLOSED_AT_START: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Record whether descriptor 1 was closed when the process started. The binary calls
/// this from a constructor that runs before the Rust runtime reopens closed standard
/// streams on `/dev/null` (see `src/main.rs`); a program that embeds the library and
/// never calls it is taken to have a usable stdout.
pub fn record_stdout_closed_at_start(closed: bool) {
    STDOUT_CLOSED_AT_START.store(closed, std::sync::atomic::Ordering::Relaxed);
}

/// Refuse a closed standard output before any work starts: the parent left descriptor 1
/// closed (`>&-`), so every answer would be lost. A deliberate `/dev/null`
/// (`> /dev/null`, `Stdio::null()`, Python's `subprocess.DEVNULL`) is a usable stdout.
pub fn check_stdout() -> anyhow::Result<()> {
    if STDOUT_CLOSED_AT_START.load(std::sync::atomic::Ordering::Relaxed) {
        anyhow::bail!(
            "standard output is closed (the output would be lost; use `> /dev/null` to discard it)"
        );
    }
    Ok(())
}
