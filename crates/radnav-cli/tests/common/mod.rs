//! Helpers shared by the CLI tests: each test file includes them with `mod common;`.
// Every test binary compiles this module and uses a subset of it.
#![allow(dead_code)]

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The `radnav` binary under test.
pub fn radnav() -> Command {
    Command::cargo_bin("radnav").unwrap()
}

/// Run `radnav ARGS` (no stdin) and collect its output.
pub fn output(args: &[&str]) -> std::process::Output {
    radnav().args(args).output().unwrap()
}

/// Every stdout line parsed as JSON (panics, naming the line, on one that is not).
pub fn json_lines(stdout: &[u8]) -> Vec<Value> {
    String::from_utf8_lossy(stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect()
}

/// Run `radnav ARGS` with `stdin`: (exit status success, the JSON lines of stdout).
pub fn run_stdin(args: &[&str], stdin: &str) -> (bool, Vec<Value>) {
    let out = radnav()
        .args(args)
        .write_stdin(stdin.to_string())
        .output()
        .unwrap();
    (out.status.success(), json_lines(&out.stdout))
}

/// The last stdout line parsed as JSON (the `--json` summary).
pub fn last_json(stdout: &[u8]) -> Value {
    let s = String::from_utf8_lossy(stdout);
    let line = s.lines().last().unwrap_or("");
    serde_json::from_str(line).unwrap_or_else(|e| panic!("not JSON ({e}): {s}"))
}

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh, empty temporary directory for this test process, named by `tag`.
pub fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("radnav-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Set the checksum of a compact trial file (partial result or checkpoint) written in the
/// struct's field order to that of its content: SHA-256 of the text with the checksum
/// empty (docs/TRIALS.md, "File format").
pub fn reseal(text: &str) -> String {
    use sha2::{Digest, Sha256};
    let at = text.find("\"checksum\":\"").expect("a checksum field") + "\"checksum\":\"".len();
    let end = at + text[at..].find('"').unwrap();
    let bare = format!("{}{}", &text[..at], &text[end..]);
    let sum: String = Sha256::digest(bare.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    format!("{}sha256:{sum}{}", &text[..at], &text[end..])
}

/// `radnav transit simulate --preset paper --seed SEED --out DIR` (asserting success);
/// the path of the pass's truth.json.
pub fn simulate_paper_pass(dir: &Path, seed: &str) -> PathBuf {
    let out = output(&[
        "transit",
        "simulate",
        "--preset",
        "paper",
        "--seed",
        seed,
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir.join("truth.json")
}
