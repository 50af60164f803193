//! # radnav-bench
//!
//! The workspace's benchmarks, kept out of the library crates (`publish = false`):
//!
//! * `criterion/`: criterion benches (wall clock) of the ambiguity resolvers, a whole
//!   descent, the Kalman filters and the transit track solution —
//!   `cargo bench -p radnav-bench --bench {ambiguity,descent,kalman,track}`;
//! * `drivers/`: binaries that time the same work by the thread's CPU time (so a loaded
//!   machine does not inflate the figure) or run a bare loop for cachegrind —
//!   `cargo run --release -p radnav-bench --bin NAME`;
//! * [`tables`]: the measured tables of the docs, as Markdown, one subcommand each of the
//!   `tables` binary — `cargo run --release -p radnav-bench --bin tables -- --list`;
//! * `compare/`: the numpy trial and the FilterPy filters, the independent
//!   implementations radnav is timed against (`bench_trial.sh`, `kalman_benchmarks.sh`).
//!
//! docs/PERFORMANCE.md gives each command, the current figures and the targets. This
//! library holds what the benches and drivers share.

#![forbid(unsafe_code)]

pub mod cpu;
pub mod epochs;
pub mod tables;
