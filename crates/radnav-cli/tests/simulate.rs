//! `radnav lander simulate | presets | preset` (SPEC A.2, A.3, A.7; section 6).

use serde_json::Value;
use std::path::Path;

mod common;
use common::{radnav, repo, tmpdir};

/// Run a simulation with --json; return the parsed last stdout line.
fn simulate(args: &[&str], out: &Path) -> Value {
    let o = radnav()
        .args(["lander", "simulate"])
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    let last = stdout.lines().last().expect("a JSON line");
    serde_json::from_str(last).unwrap()
}

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn presets_are_listed_and_printed_as_their_files() {
    let o = radnav().args(["lander", "presets"]).output().unwrap();
    assert!(o.status.success());
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(
        s.contains("paper-2mps (default)") && s.contains("paper-50mps"),
        "{s}"
    );
    for name in ["paper-2mps", "paper-50mps"] {
        let o = radnav().args(["lander", "preset", name]).output().unwrap();
        assert!(o.status.success());
        let file = std::fs::read_to_string(repo().join(format!("scenarios/{name}.toml"))).unwrap();
        assert_eq!(String::from_utf8(o.stdout).unwrap(), file);
    }
    radnav().args(["lander", "preset", "nope"]).assert().code(2);
    radnav()
        .args(["lander", "simulate", "--preset", "nope"])
        .assert()
        .code(2);
}

#[test]
fn paper_2mps_matches_the_schedule_and_the_noise_scale() {
    let out = tmpdir("2mps");
    let s = simulate(&["--preset", "paper-2mps", "--seed", "4242"], &out);
    // 4500 m at 2 m/s: 2250 s of 40.992 ms slots (SPEC A.7: ≈ 54 889 four-beam slots).
    assert_eq!(s["slots"], 54_889);
    assert_eq!(s["cycles"], 13_722);
    assert_eq!(s["seed"], 4242);
    let on_disk: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(on_disk, s);
    // Range errors at the noise scale: RMS of correctly resolved slots ≈ 1 % of the range
    // in every band (σ_rel = 0.01); ≈ 40–45 m near 4000 m, ≈ 1 m at 100 m.
    for b in s["bands"].as_array().unwrap() {
        let rel = b["range_error_relative"]["rms"].as_f64().unwrap();
        assert!((rel - 0.01).abs() < 0.0012, "band {b}: relative RMS {rel}");
        let rms = b["range_error_m"]["rms"].as_f64().unwrap();
        let model = b["noise_model_rms_m"].as_f64().unwrap();
        assert!(
            (rms / model - 1.0).abs() < 0.12,
            "band {}: {rms} vs {model}",
            b["altitude_min_m"]
        );
        if b["altitude_min_m"] == 4000.0 {
            assert!((38.0..50.0).contains(&rms), "{rms}");
        }
    }
    // Velocity: vy, vz noise σ_v/(√2 cos ψ) ≈ 0.103 m/s per cycle; vx σ_v/(2 sin ψ) ≈
    // 0.027 m/s plus the beam pattern's −0.68 % range-rate bias (≈ +0.014 m/s of 2 m/s).
    let v = &s["overall"]["velocity_error_mps"];
    let sy = 0.05 / (2f64.sqrt() * 70f64.to_radians().cos());
    for c in ["y", "z"] {
        let rms = v[c]["rms"].as_f64().unwrap();
        assert!((rms / sy - 1.0).abs() < 0.05, "v{c} RMS {rms} vs {sy}");
    }
    let mx = v["x"]["mean"].as_f64().unwrap();
    assert!((mx - 0.0137).abs() < 0.002, "vx mean {mx}");
    // The files.
    for f in [
        "measurements.csv",
        "estimates.csv",
        "fig4_range_vs_altitude.svg",
        "fig5_range_error_vs_altitude.svg",
        "fig5_range_error_top_500m.svg",
        "fig6_range_error_below_200m.svg",
        "fig7_velocity_error_vs_altitude.svg",
        "fig8_angle_error_vs_altitude.svg",
    ] {
        let p = out.join(f);
        assert!(p.is_file(), "{f} missing");
        if f.ends_with(".svg") {
            let t = std::fs::read_to_string(&p).unwrap();
            assert!(
                t.starts_with("<svg")
                    && t.trim_end().ends_with("</svg>")
                    && t.contains("altitude (m)")
            );
        }
    }
    let (h, rows) = csv_rows(&out.join("measurements.csv"));
    assert_eq!(rows.len(), 54_889);
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (t, b, f, st) = (col("t_s"), col("beam"), col("frequency"), col("status"));
    // The schedule of SPEC A.2: beams 1..4 in turn, 40.992 ms apart, f1 f2 f3 per cycle.
    for (k, r) in rows.iter().take(40).enumerate() {
        assert!((r[t].parse::<f64>().unwrap() - k as f64 * 0.040992).abs() < 1e-9);
        assert_eq!(r[b], (k % 4 + 1).to_string());
        assert_eq!(r[f], ["f1", "f2", "f3"][(k / 4) % 3]);
    }
    assert!(rows.iter().take(4).all(|r| r[st] == "first"));
    assert_eq!(rows.last().unwrap()[f], "f4");
    let (h, rows) = csv_rows(&out.join("estimates.csv"));
    assert_eq!(rows.len(), 13_722);
    assert!(h.iter().any(|c| c == "true_theta_xz_deg"));
}

#[test]
fn same_seed_same_files_other_seed_other_numbers() {
    let (a, b, c) = (tmpdir("seed-a"), tmpdir("seed-b"), tmpdir("seed-c"));
    let sa = simulate(&["--preset", "paper-50mps", "--seed", "9"], &a);
    simulate(&["--preset", "paper-50mps", "--seed", "9"], &b);
    simulate(&["--preset", "paper-50mps", "--seed", "10"], &c);
    let read = |d: &Path| std::fs::read(d.join("measurements.csv")).unwrap();
    assert_eq!(read(&a), read(&b));
    assert_ne!(read(&a), read(&c));
    // 50 m/s from 4500 m to 500 m: 80 s = 1952 slots.
    assert_eq!(sa["slots"], 1952);
    // Rerunning into the same directory replaces the files.
    simulate(&["--preset", "paper-50mps", "--seed", "10"], &a);
    assert_eq!(read(&a), read(&c));
}

#[test]
fn scenario_files_run_and_bad_ones_fail_with_file_line_key() {
    let good = repo().join("crates/radnav-io/tests/scenarios/good_heightmap.toml");
    let out = tmpdir("heightmap");
    let s = simulate(&["--scenario", good.to_str().unwrap()], &out);
    assert_eq!(s["scenario"]["terrain"]["model"], "heightmap");
    // 800 m → 20 m at 20 m/s: 39 s = 952 slots.
    assert_eq!(s["slots"], 952);
    assert_eq!(s["resolution_errors"], 0);

    let bad = repo().join("crates/radnav-io/tests/scenarios/bad_sigma_rel.toml");
    let o = radnav()
        .args([
            "lander",
            "simulate",
            "--scenario",
            bad.to_str().unwrap(),
            "--out",
        ])
        .arg(tmpdir("bad"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        err.contains("bad_sigma_rel.toml:55: noise.range.sigma_rel: must be in [0, 1), got 1.5"),
        "{err}"
    );
    radnav()
        .args(["lander", "simulate", "--scenario", "/no/such/file.toml"])
        .assert()
        .code(1)
        .stderr(predicates::str::contains("/no/such/file.toml"));
}
