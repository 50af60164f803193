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
    // The summary states that bias and its cause.
    let bias = &s["velocity_bias_mps"];
    assert_eq!(bias["x"], v["x"]["mean"]);
    assert_eq!(bias["calibrate_pattern"], false);
    assert!(bias["cause"].as_str().unwrap().contains("uncorrected"));
    assert!(bias["standard_error"][0].as_f64().unwrap() < 0.001);
    // Against the geometric beam axis the resolved range is the pattern's +0.77 % higher.
    let axis = s["overall"]["range_error_vs_axis_relative"]["mean"]
        .as_f64()
        .unwrap();
    assert!((axis - 0.0077).abs() < 0.0008, "range vs axis {axis}");
    assert!(s["figures_not_written"].as_array().unwrap().is_empty());
    // The files: the seed's figures under the seed's names, radnav's own without.
    for f in [
        "measurements.csv",
        "estimates.csv",
        "seed000_fig1_residues_vs_altitude.svg",
        "seed000_fig3_fractional_parts_4000m.svg",
        "seed000_fig4_range_vs_altitude.svg",
        "seed000_fig5_range_by_pair_4000_4500m.svg",
        "seed000_fig6_range_error_below_200m.svg",
        "range_error_vs_altitude.svg",
        "range_error_top_500m.svg",
        "relative_range_error.svg",
        "velocity_error_vs_altitude.svg",
        "angle_error_vs_altitude.svg",
    ] {
        let p = out.join(f);
        assert!(p.is_file(), "{f} missing");
        if f.ends_with(".svg") {
            let t = std::fs::read_to_string(&p).unwrap();
            assert!(
                t.starts_with("<svg")
                    && t.trim_end().ends_with("</svg>")
                    && (t.contains("altitude (m)") || t.contains("scan index x")),
                "{f}"
            );
        }
    }
    let files: Vec<&str> = s["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert_eq!(files.iter().filter(|f| f.ends_with(".svg")).count(), 10);
    for f in &files {
        assert!(out.join(f).is_file(), "{f} listed, not written");
    }
    // Every range-error figure shows the geometric truth beside the pattern mean, and
    // the velocity figure states the bias.
    for f in [
        "range_error_vs_altitude.svg",
        "range_error_top_500m.svg",
        "seed000_fig6_range_error_below_200m.svg",
        "relative_range_error.svg",
    ] {
        let t = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(t.contains("geometric beam-axis range"), "{f}");
    }
    let t = std::fs::read_to_string(out.join("velocity_error_vs_altitude.svg")).unwrap();
    assert!(
        t.contains("vx mean error +0.01") && t.contains("calibrate_pattern = false"),
        "velocity figure"
    );
    assert_figures_keep_to_the_palette(&out);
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

/// Every SVG in `dir` uses only the colour-blind-safe palette and its greys.
fn assert_figures_keep_to_the_palette(dir: &Path) {
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "svg") {
            let t = std::fs::read_to_string(&p).unwrap();
            for c in radnav_io::svg::palette::colours_in(&t) {
                assert!(
                    radnav_io::svg::palette::contains(&c),
                    "{}: colour {c} is not in the palette",
                    p.display()
                );
            }
            n += 1;
        }
    }
    assert!(n > 0, "no figure in {}", dir.display());
}

#[test]
fn paper_50mps_writes_no_empty_figure_and_says_why() {
    let out = tmpdir("50mps-figures");
    let o = radnav()
        .args(["lander", "simulate", "--preset", "paper-50mps", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8(o.stderr).unwrap();
    // The descent stops at 500 m: nothing below 200 m, and the command says so.
    assert!(
        err.contains("figure range_error_below_200m.svg not written")
            && err.contains("between 0 and 200 m")
            && err.contains("resolved slots span 50"),
        "{err}"
    );
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert!(
        stdout.contains("velocity mean error (bias) x +0.3"),
        "{stdout}"
    );
    assert!(!out.join("range_error_below_200m.svg").exists());
    assert!(!out.join("seed000_fig6_range_error_below_200m.svg").exists());
    // At 50 m/s the range figure is the seed's Fig. 7, not Fig. 4.
    let fig7 = std::fs::read_to_string(out.join("seed000_fig7_range_vs_altitude.svg")).unwrap();
    assert!(fig7.contains("seed 000 Fig. 7") && !fig7.contains("Fig. 4"));
    assert!(!out.join("seed000_fig4_range_vs_altitude.svg").exists());
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let skipped = s["figures_not_written"].as_array().unwrap();
    assert_eq!(skipped.len(), 1, "{skipped:?}");
    assert_eq!(skipped[0]["file"], "range_error_below_200m.svg");
    // The uncorrected velocity bias, 0.68 % of 50 m/s.
    let bx = s["velocity_bias_mps"]["x"].as_f64().unwrap();
    assert!((bx - 0.34).abs() < 0.03, "vx bias {bx}");
    // What is not written is not listed.
    let files = s["files"].as_array().unwrap();
    assert!(!files.iter().any(|f| f == "range_error_below_200m.svg"));
    assert_figures_keep_to_the_palette(&out);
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
    // Not a seed's descent: its figures are radnav's own, without a seed prefix.
    for f in s["files"].as_array().unwrap() {
        assert!(!f.as_str().unwrap().starts_with("seed"), "{f}");
    }
    assert!(out.join("range_vs_altitude.svg").is_file());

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
