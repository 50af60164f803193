//! `radnav transit …`: Part B, the three-beam transit radar.

use clap::Subcommand;
use std::process::ExitCode;

/// Part B commands.
#[derive(Subcommand, Debug)]
pub enum TransitCmd {}

pub fn run(cmd: TransitCmd) -> anyhow::Result<ExitCode> {
    match cmd {}
}
