//! `radnav filter …`: estimation building blocks on JSON lines.

use clap::Subcommand;
use std::process::ExitCode;

/// Filter commands.
#[derive(Subcommand, Debug)]
pub enum FilterCmd {}

pub fn run(cmd: FilterCmd) -> anyhow::Result<ExitCode> {
    match cmd {}
}
