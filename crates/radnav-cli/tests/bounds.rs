//! Work bounds and degenerate settings at the command line (SPEC section 6): `--dry-run`,
//! `--allow-large`, the slot and output limits, the trial's total on stderr, the
//! `--threads` cap, and scenario values that are refused with their key.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod common;
use common::{radnav, repo, tmpdir};

/// The paper-2mps preset with `from` replaced by `to`, written into `dir` as `name`.
fn variant(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = radnav_io::lander::presets::preset("paper-2mps")
        .unwrap()
        .text
        .to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Run radnav with a time limit; (exit code, stdout, stderr).
fn run(args: &[&str], limit_s: u64) -> (Option<i32>, String, String) {
    let o = radnav()
        .args(args)
        .timeout(Duration::from_secs(limit_s))
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn dry_run_prints_the_estimate_and_writes_nothing() {
    let out = tmpdir("dry-run").join("never");
    let o = out.to_str().unwrap();
    let (code, stdout, _) = run(
        &["lander", "simulate", "--dry-run", "--json", "--out", o],
        60,
    );
    assert_eq!(code, Some(0));
    let v: Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["dry_run"], true);
    assert_eq!(v["slots_per_descent"], 54889.0);
    assert_eq!(v["within_limits"], true);
    let bytes = v["output_bytes"].as_f64().unwrap();
    assert!(bytes > 1e7 && bytes < 3e7, "{bytes}");
    assert!(v["estimated_s"].as_f64().unwrap() > 0.0);
    assert!(!out.exists(), "a dry run writes nothing");
    // Text form.
    let (code, stdout, _) = run(&["lander", "simulate", "--dry-run", "--out", o], 60);
    assert_eq!(code, Some(0));
    assert!(stdout.contains("54889 slots per descent"), "{stdout}");
    assert!(!out.exists());
    // The trial: descents × slots.
    let (code, stdout, _) = run(
        &[
            "lander",
            "montecarlo",
            "--descents",
            "1000",
            "--seed",
            "1",
            "--dry-run",
            "--json",
        ],
        60,
    );
    assert_eq!(code, Some(0));
    let v: Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["total_slots"], 54_889_000.0);
    assert_eq!(v["descents"], 1000);
}

#[test]
fn slow_descent_is_refused_quickly_unless_allowed() {
    let dir = tmpdir("slow");
    let sc = variant(
        &dir,
        "slow.toml",
        &[("descent_rate_mps = 2.0", "descent_rate_mps = 1e-9")],
    );
    let s = sc.to_str().unwrap();
    let out = dir.join("out");
    let t0 = Instant::now();
    let (code, _, err) = run(
        &[
            "lander",
            "simulate",
            "--scenario",
            s,
            "--out",
            out.to_str().unwrap(),
        ],
        30,
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains(
            "slow.toml:26: trajectory.descent_rate_mps: the descent needs 109777517564403 slots"
        ),
        "{err}"
    );
    assert!(
        err.contains("--allow-large") && err.contains("100000000"),
        "{err}"
    );
    assert!(!out.join("measurements.csv").exists());
    let (code, _, err) = run(
        &[
            "lander",
            "montecarlo",
            "--scenario",
            s,
            "--descents",
            "2",
            "--seed",
            "1",
        ],
        30,
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("trajectory.descent_rate_mps: the descent needs"),
        "{err}"
    );
    assert!(t0.elapsed() < Duration::from_secs(20));
    // The dry run reports the refusal and exits 0.
    let (code, stdout, _) = run(
        &["lander", "simulate", "--scenario", s, "--dry-run", "--json"],
        30,
    );
    assert_eq!(code, Some(0));
    let v: Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["within_limits"], false);
    assert!(v["refusal"].as_str().unwrap().contains("descent_rate_mps"));
    // With --allow-large the limit is lifted (the dry run says so).
    let (code, stdout, _) = run(
        &[
            "lander",
            "simulate",
            "--scenario",
            s,
            "--dry-run",
            "--json",
            "--allow-large",
        ],
        30,
    );
    assert_eq!(code, Some(0));
    let v: Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["within_limits"], true);
}

#[test]
fn tiny_slots_and_high_starts_name_their_keys() {
    let dir = tmpdir("keys");
    let slot = variant(&dir, "slot.toml", &[("slot_ms = 40.992", "slot_ms = 1e-6")]);
    let (code, _, err) = run(
        &[
            "lander",
            "simulate",
            "--scenario",
            slot.to_str().unwrap(),
            "--dry-run",
        ],
        30,
    );
    assert_eq!(code, Some(0));
    let (code2, _, err2) = run(
        &[
            "lander",
            "simulate",
            "--scenario",
            slot.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ],
        30,
    );
    assert_eq!(code2, Some(1), "{err}");
    assert!(
        err2.contains("slot.toml:15: instrument.slot_ms: the descent needs"),
        "{err2}"
    );
    // 1e6 m at 2 m/s: 1.2e7 slots, under the slot limit, but about 3.8 GB of outputs.
    let high = variant(
        &dir,
        "high.toml",
        &[
            ("start_altitude_m = 4500.0", "start_altitude_m = 1e6"),
            ("max_range_m = 7300.0", "max_range_m = 2e6"),
        ],
    );
    let (code, _, err) = run(
        &[
            "lander",
            "simulate",
            "--scenario",
            high.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ],
        30,
    );
    assert_eq!(code, Some(1));
    assert!(
        err.contains("high.toml:24: trajectory.start_altitude_m: the outputs would be about 3."),
        "{err}"
    );
}

#[test]
fn trial_total_is_printed_first_and_threads_are_capped() {
    let (code, stdout, err) = run(
        &[
            "lander",
            "montecarlo",
            "--descents",
            "4",
            "--seed",
            "3",
            "--threads",
            "100000",
            "--json",
        ],
        120,
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("4 descents × 54889 slots = 219556 slots"),
        "{err}"
    );
    let avail = std::thread::available_parallelism().map_or(1, |n| n.get());
    if avail < 100000 {
        assert!(
            err.contains(&format!("--threads 100000 capped to {avail}")),
            "{err}"
        );
    }
    let v: Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(v["threads"], avail);
    // The same counts as on one thread.
    let (_, one, _) = run(
        &[
            "lander",
            "montecarlo",
            "--descents",
            "4",
            "--seed",
            "3",
            "--threads",
            "1",
            "--json",
        ],
        120,
    );
    let w: Value = serde_json::from_str(one.lines().last().unwrap()).unwrap();
    assert_eq!(v["resolution_errors"], w["resolution_errors"]);
    assert_eq!(v["measurements"], w["measurements"]);
}

#[test]
fn degenerate_lander_settings_are_refused_with_their_keys() {
    let dir = tmpdir("degenerate");
    for (name, edits, want) in [
        (
            "eq.toml",
            vec![(
                "[2438.0, 1829.0, 1463.0]",
                "[2438.0, 1829.0, 1829.0]",
            )],
            "eq.toml:18: instrument.rotation_half_wavelengths_m: half-wavelengths 2 and 3 are equal",
        ),
        (
            "bound.toml",
            vec![("max_range_m = 7300.0", "max_range_m = 4000.0")],
            "bound.toml:71: processing.resolver.max_range_m: 4000 m is below the start range 4788.8 m",
        ),
        (
            "fast.toml",
            vec![("descent_rate_mps = 2.0", "descent_rate_mps = 1e300")],
            "fast.toml:26: trajectory.descent_rate_mps: must be below the speed of light, got 1e300",
        ),
    ] {
        let sc = variant(&dir, name, &edits);
        for verb in ["simulate", "montecarlo"] {
            let mut args = vec!["lander", verb, "--scenario", sc.to_str().unwrap(), "--dry-run"];
            if verb == "montecarlo" {
                args.extend(["--descents", "1", "--seed", "1"]);
            }
            let (code, _, err) = run(&args, 30);
            assert_eq!(code, Some(1), "{name} {verb}: {err}");
            assert!(err.contains(want), "{name} {verb}: {err}");
        }
    }
}

/// One 9000 m node on a flat 10 km map under the paper-2mps descent: the lookups cost
/// the same as over flat ground (the march it replaces took 30–40 s here).
#[test]
fn tall_height_map_node_costs_no_more_than_flat_ground() {
    let dir = tmpdir("spike");
    let n = 101;
    let mut rows = vec![vec!["0".to_string(); n]; n];
    let flat: String = rows.iter().map(|r| r.join(",") + "\n").collect();
    rows[60][60] = "9000".into();
    let spike: String = rows.iter().map(|r| r.join(",") + "\n").collect();
    std::fs::write(dir.join("flat.csv"), flat).unwrap();
    std::fs::write(dir.join("spike.csv"), spike).unwrap();
    let terrain = |file: &str| {
        format!(
            "model = \"heightmap\"\nfile = \"{file}\"\nspacing_m = 100.0\norigin_m = [-5000.0, -5000.0]"
        )
    };
    let plane = "model = \"plane\"\nslope_deg = [0.0, 0.0]";
    let (tf, ts) = (terrain("flat.csv"), terrain("spike.csv"));
    let f = variant(&dir, "flat.toml", &[(plane, tf.as_str())]);
    let s = variant(&dir, "spike.toml", &[(plane, ts.as_str())]);
    let time = |sc: &Path, out: &str| {
        let t0 = Instant::now();
        let (code, _, err) = run(
            &[
                "lander",
                "simulate",
                "--scenario",
                sc.to_str().unwrap(),
                "--out",
                dir.join(out).to_str().unwrap(),
            ],
            120,
        );
        assert_eq!(code, Some(0), "{err}");
        t0.elapsed().as_secs_f64()
    };
    let t_flat = time(&f, "of");
    let t_spike = time(&s, "os");
    assert!(
        t_spike < 3.0 * t_flat + 2.0,
        "spike {t_spike:.2} s against flat {t_flat:.2} s"
    );
}

#[test]
fn transit_degenerate_settings_and_large_outputs_are_refused() {
    let dir = tmpdir("transit-bounds");
    let paper = std::fs::read_to_string(repo().join("scenarios/transit-paper.toml")).unwrap();
    for (from, to, want) in [
        (
            "l_mps = 6000.0",
            "l_mps = 1e300",
            "line 24: pass.l_mps: must be below the speed of light",
        ),
        (
            "\nq_narrow = 0.3",
            "\nq_narrow = 3000.0",
            "line 54: processing.q_narrow: must be below processing.q_wide",
        ),
    ] {
        let path = dir.join("t.toml");
        std::fs::write(&path, paper.replacen(from, to, 1)).unwrap();
        let p = path.to_str().unwrap();
        let (code, _, err) = run(&["transit", "simulate", "--scenario", p, "--dry-run"], 30);
        assert_eq!(code, Some(1), "{to}: {err}");
        assert!(err.contains(want) && err.contains("t.toml"), "{to}: {err}");
        let (code, _, err) = run(
            &["transit", "montecarlo", "--scenario", p, "--passes", "1"],
            30,
        );
        assert_eq!(code, Some(1), "{to}: {err}");
        assert!(err.contains(want), "{to}: {err}");
    }
    // 5 MHz over 8 s: 4e7 samples per channel, about 2.9 GB of echoes.csv.
    let path = dir.join("big.toml");
    std::fs::write(
        &path,
        paper.replacen("sample_rate_hz = 500.0", "sample_rate_hz = 5e6", 1),
    )
    .unwrap();
    let p = path.to_str().unwrap();
    let out = dir.join("out");
    let (code, _, err) = run(
        &[
            "transit",
            "simulate",
            "--scenario",
            p,
            "--out",
            out.to_str().unwrap(),
        ],
        30,
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("signal.sample_rate_hz: echoes.csv would be about 2.88 GB"),
        "{err}"
    );
    assert!(!out.join("echoes.csv").exists());
    let (code, stdout, _) = run(
        &[
            "transit",
            "simulate",
            "--scenario",
            p,
            "--dry-run",
            "--json",
        ],
        30,
    );
    assert_eq!(code, Some(0));
    let v: Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["samples_per_channel"], 40_000_001.0);
    assert_eq!(v["within_limits"], false);
}
