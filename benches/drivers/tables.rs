//! The measured tables of the docs as Markdown, one subcommand each
//! (`radnav_bench::tables`):
//!
//! ```text
//! cargo run --release -p radnav-bench --bin tables -- --list
//! cargo run --release -p radnav-bench --bin tables -- ml-integrity --trials 200000 > docs/tables/ml-integrity.md
//! ```

use std::process::ExitCode;

fn main() -> ExitCode {
    let words: Vec<String> = std::env::args().skip(1).collect();
    match radnav_bench::tables::run(&words) {
        Ok(doc) => {
            print!("{doc}");
            ExitCode::SUCCESS
        }
        Err(msg) => {
            eprintln!("{msg}");
            ExitCode::from(2)
        }
    }
}
