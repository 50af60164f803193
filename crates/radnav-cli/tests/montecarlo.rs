//! CLI tests of `radnav lander montecarlo` and `radnav lander merge`: determinism over
//! threads, sharding + merge, checkpoint/resume (stopped and SIGKILLed), refusals.

use serde_json::Value;
use std::path::Path;

mod common;
use common::radnav;

/// Run and parse the last stdout line as the JSON summary.
fn summary(args: &[&str]) -> Value {
    let out = radnav()
        .args(args)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    let last = text.lines().last().expect("no output");
    serde_json::from_str(last).unwrap()
}

/// The summary without the fields that legitimately differ between runs (timing, thread
/// count, shard label).
fn counts_only(mut v: Value) -> Value {
    let o = v.as_object_mut().unwrap();
    for k in ["wall_s", "threads", "ns_per_slot_per_core", "shard"] {
        o.remove(k);
    }
    v
}

const BASE: &[&str] = &[
    "lander",
    "montecarlo",
    "--preset",
    "paper-50mps",
    "--seed",
    "4242",
    "--noise-rel",
    "0.04",
    "--json",
];

fn with<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v: Vec<&str> = BASE.to_vec();
    v.extend_from_slice(extra);
    v
}

#[test]
fn one_and_two_threads_agree_and_counts_follow_the_schedule() {
    let a = summary(&with(&["--descents", "40", "--threads", "1"]));
    let b = summary(&with(&["--descents", "40", "--threads", "2"]));
    assert_eq!(counts_only(a.clone()), counts_only(b));
    // The preset flies 4500 m → 500 m at 50 m/s: 80 s / 40.992 ms → 1952 slots per
    // descent, all with a return.
    assert_eq!(a["descents"], 40);
    assert_eq!(a["measurements"], 40 * 1952);
    assert!(
        a["resolution_errors"].as_u64().unwrap() > 0,
        "σ 0.04 must fail sometimes"
    );
    for k in ["f1f2", "f2f3", "f3f1"] {
        assert!(a["by_pair"][k]["measurements"].as_u64().unwrap() > 0);
    }
    let ci = a["failure_rate_ci95"].as_array().unwrap();
    let rate = a["failure_rate"].as_f64().unwrap();
    assert!(ci[0].as_f64().unwrap() <= rate && rate <= ci[1].as_f64().unwrap());
    // One beam counts a quarter of the slots of the same descents.
    let one = summary(&with(&["--descents", "40", "--beams", "1"]));
    assert_eq!(one["measurements"], 40 * 488);
}

#[test]
fn three_shards_merge_to_the_single_run() {
    let dir = tempdir("shards");
    let whole = summary(&with(&["--descents", "50"]));
    let mut parts = Vec::new();
    for i in 0..3 {
        let f = dir.join(format!("part{i}.json"));
        let shard = format!("{i}/3");
        let s = summary(&with(&[
            "--descents",
            "50",
            "--shard",
            &shard,
            "--out",
            f.to_str().unwrap(),
        ]));
        assert!(s["descents"].as_u64().unwrap() >= 16);
        parts.push(f);
    }
    // Merge in a scrambled order: the answer does not depend on it.
    let mut args = vec!["lander", "merge", "--json"];
    for i in [2, 0, 1] {
        args.push(parts[i].to_str().unwrap());
    }
    let merged = summary(&args);
    assert_eq!(counts_only(merged), counts_only(whole));
    // A missing part is refused.
    radnav()
        .args(["lander", "merge", "--json"])
        .arg(&parts[0])
        .arg(&parts[2])
        .assert()
        .failure()
        .stderr(predicates::str::contains("missing"));
}

#[test]
fn checkpoint_resume_after_a_stop_is_identical() {
    let dir = tempdir("ckpt");
    let cp = dir.join("trial.ckpt");
    let cps = cp.to_str().unwrap();
    // (one round on one thread is four batches of 16 descents: 120 stops mid-way)
    let whole = summary(&with(&["--descents", "120", "--threads", "1"]));
    // Stop early, as if killed after the first rounds.
    radnav()
        .args(with(&[
            "--descents",
            "120",
            "--threads",
            "1",
            "--checkpoint",
            cps,
            "--stop-after-batches",
            "2",
        ]))
        .assert()
        .success();
    let saved: Value = serde_json::from_str(&std::fs::read_to_string(&cp).unwrap()).unwrap();
    let next = saved["next_run"].as_u64().unwrap();
    assert!(next > 0 && next < 120, "checkpoint at {next}");
    // Resume on another thread count.
    let resumed = summary(&with(&[
        "--descents",
        "120",
        "--threads",
        "2",
        "--checkpoint",
        cps,
    ]));
    assert_eq!(counts_only(resumed), counts_only(whole));
    // Other arguments are refused with a message naming the difference.
    radnav()
        .args(with(&["--descents", "61", "--checkpoint", cps]))
        .assert()
        .failure()
        .stderr(predicates::str::contains("other arguments"))
        .stderr(predicates::str::contains("descents"));
}

#[cfg(unix)]
#[test]
fn checkpoint_resume_after_sigkill_is_identical() {
    use std::process::{Command as Std, Stdio};
    use std::time::{Duration, Instant};
    let dir = tempdir("kill");
    let cp = dir.join("trial.ckpt");
    let cps = cp.to_str().unwrap();
    let args = with(&["--descents", "3000", "--threads", "2", "--checkpoint", cps]);
    let bin = assert_cmd::cargo::cargo_bin("radnav");
    let mut child = Std::new(&bin)
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill as soon as a checkpoint exists (or after 20 s at the latest).
    let t0 = Instant::now();
    while !cp.exists() && t0.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(30));
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let saved: Value = serde_json::from_str(&std::fs::read_to_string(&cp).unwrap()).unwrap();
    eprintln!(
        "killed with the checkpoint at descent {}",
        saved["next_run"]
    );
    let resumed = summary(&args);
    let whole = summary(&with(&["--descents", "3000", "--threads", "2"]));
    assert_eq!(counts_only(resumed), counts_only(whole));
}

#[test]
fn bad_arguments_are_clear_errors() {
    radnav()
        .args(with(&["--descents", "10", "--shard", "3/3"]))
        .assert()
        .failure()
        .stderr(predicates::str::contains("--shard"));
    radnav()
        .args(with(&["--descents", "10", "--beams", "2"]))
        .assert()
        .failure()
        .stderr(predicates::str::contains("--beams"));
    radnav()
        .args([
            "lander",
            "montecarlo",
            "--preset",
            "nope",
            "--descents",
            "1",
            "--seed",
            "1",
        ])
        .assert()
        .failure()
        .stderr(predicates::str::contains("unknown preset"));
}

#[test]
fn crt_errors_agree_with_the_prediction() {
    let s = summary(&[
        "lander",
        "montecarlo",
        "--preset",
        "paper-50mps",
        "--seed",
        "77",
        "--noise-rel",
        "0.05",
        "--descents",
        "40",
        "--method",
        "crt",
        "--json",
    ]);
    let (mut e, mut p) = (0.0, 0.0);
    for k in ["f1f2", "f2f3", "f3f1"] {
        e += s["by_pair"][k]["errors"].as_f64().unwrap();
        p += s["by_pair"][k]["predicted_errors"].as_f64().unwrap();
    }
    assert!(p > 50.0, "predicted {p}");
    // Neighbouring resolutions share a residue: scatter up to about twice Poisson's.
    let z = (e - p) / (2.0 * p).sqrt();
    assert!(z.abs() < 4.0, "errors {e}, predicted {p}, z {z}");
}

fn tempdir(name: &str) -> std::path::PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("montecarlo-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A scenario whose rotation has a pair with no common step cannot be flown by the pair
/// CRT: the refusal names the scenario key to change, as the scenario checks do.
#[test]
fn crt_refusal_names_the_scenario_key() {
    let dir = tempdir("crt-refusal");
    let text = radnav_io::lander::presets::preset("paper-50mps")
        .unwrap()
        .text
        .replace(
            "rotation_half_wavelengths_m = [2438.0, 1829.0, 1463.0]",
            "rotation_half_wavelengths_m = [2438.0, 1829.0, 1414.2]",
        );
    assert!(text.contains("1414.2"));
    let path = dir.join("irrational.toml");
    std::fs::write(&path, text).unwrap();
    let out = radnav()
        .args([
            "lander",
            "montecarlo",
            "--scenario",
            path.to_str().unwrap(),
            "--descents",
            "8",
            "--seed",
            "1",
            "--method",
            "crt",
        ])
        .assert()
        .failure()
        .get_output()
        .stderr
        .clone();
    let err = String::from_utf8(out).unwrap();
    assert!(
        err.contains("setting up the trial: instrument.rotation_half_wavelengths_m: ")
            && err.contains(" : 1414.2 m is not close to a ratio of integers ≤ 12"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
