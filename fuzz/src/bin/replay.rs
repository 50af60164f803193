//! Replay files through the property checks in-process, without libFuzzer: the seed
//! corpus in CI's quick check, a saved crash when reproducing it.
//!
//! `replay TARGET PATH...` (files, or folders of files), or `replay --corpus DIR`, which
//! replays `DIR/<target>/` for every target. Exit 1 when any input fails.

use std::panic;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn files(p: &Path) -> Vec<PathBuf> {
    if p.is_dir() {
        let mut v: Vec<PathBuf> = std::fs::read_dir(p)
            .unwrap_or_else(|e| panic!("reading {}: {e}", p.display()))
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect();
        v.sort();
        v
    } else {
        vec![p.to_path_buf()]
    }
}

fn replay(name: &str, paths: &[PathBuf]) -> (usize, usize) {
    let Some(f) = radnav_fuzz::target(name) else {
        eprintln!(
            "replay: unknown target {name:?}; known: {}",
            radnav_fuzz::TARGETS
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        );
        std::process::exit(2);
    };
    let (mut n, mut failed) = (0, 0);
    for file in paths.iter().flat_map(|p| files(p)) {
        let data = std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        n += 1;
        if panic::catch_unwind(|| f(&data)).is_err() {
            failed += 1;
            eprintln!("replay: {name}: {} FAILED (message above)", file.display());
        }
    }
    (n, failed)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut failed = 0;
    match args.as_slice() {
        [flag, dir] if flag == "--corpus" => {
            for (name, _) in radnav_fuzz::TARGETS {
                let d = Path::new(dir).join(name);
                let (n, f) = replay(name, &[d]);
                println!("replay {name}: {n} inputs, {f} failed");
                failed += f;
            }
        }
        [name, paths @ ..] if !paths.is_empty() => {
            let paths: Vec<PathBuf> = paths.iter().map(PathBuf::from).collect();
            let (n, f) = replay(name, &paths);
            println!("replay {name}: {n} inputs, {f} failed");
            failed += f;
        }
        _ => {
            eprintln!("usage: replay TARGET PATH... | replay --corpus DIR");
            return ExitCode::from(2);
        }
    }
    if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
