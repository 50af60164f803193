//! CLI tests of `radnav lander analyze <study>` (SPEC A.2, A.4, A.7).

use serde_json::Value;
use std::path::PathBuf;

mod common;
use common::radnav;

/// Run `radnav lander analyze ARGS --json` and parse the last stdout line.
fn analyze_json(args: &[&str]) -> Value {
    let out = radnav()
        .args(["lander", "analyze"])
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "radnav lander analyze {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let last = stdout.lines().last().expect("no output");
    serde_json::from_str(last).unwrap_or_else(|e| panic!("not JSON ({e}): {last}"))
}

/// The preset's rotation half-wavelengths, read from `radnav lander preset NAME`.
fn preset_half_wavelengths(name: &str) -> Vec<f64> {
    let out = radnav().args(["lander", "preset", name]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("rotation_half_wavelengths_m"))
        .expect("no rotation_half_wavelengths_m in the preset");
    let list = &line[line.find('[').unwrap() + 1..line.find(']').unwrap()];
    list.split(',').map(|x| x.trim().parse().unwrap()).collect()
}

/// Independent n_max of a set of half-wavelengths: the smallest n ≥ 1 for which n whole
/// longest half-wavelengths are within `tol` of a whole number of each other one (the
/// residues of D and D + n·L_max then agree).
fn brute_force_n_max(l: &[f64], tol: f64) -> (i64, f64) {
    let lmax = l.iter().copied().fold(0.0, f64::max);
    (1..1000)
        .map(|n| (n, n as f64 * lmax))
        .find(|(_, r)| {
            l.iter().all(|&li| {
                let x = r.rem_euclid(li);
                x.min(li - x) < tol
            })
        })
        .unwrap()
}

/// Q(z) = P(N(0,1) > z) by Simpson integration of the density on [z, z + 12]
/// (independent of radnav's erfc).
fn q_simpson(z: f64) -> f64 {
    let n = 20_000;
    let h = 12.0 / n as f64;
    let f = |x: f64| (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let mut s = f(z) + f(z + 12.0);
    for i in 1..n {
        let x = z + i as f64 * h;
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(x);
    }
    s * h / 3.0
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "radnav-test-lander-analyze-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn unambiguous_range_rows_and_n_max_against_an_independent_count() {
    let j = analyze_json(&["unambiguous-range"]);
    assert_eq!(j["study"], "unambiguous-range");
    assert_eq!(j["system"], "lander");
    let rows = j["rows"].as_array().unwrap();
    let pairs: Vec<&str> = rows.iter().map(|r| r["pair"].as_str().unwrap()).collect();
    assert_eq!(pairs, ["f1,f2", "f2,f3", "f3,f1", "f1,f2,f3"]);
    let l = preset_half_wavelengths("paper-2mps");
    for r in rows {
        let idx: Vec<usize> = r["pair"]
            .as_str()
            .unwrap()
            .split(',')
            .map(|f| f[1..].parse::<usize>().unwrap() - 1)
            .collect();
        let li: Vec<f64> = idx.iter().map(|&i| l[i]).collect();
        let (n, range) = brute_force_n_max(&li, 20.0);
        assert_eq!(r["n_max"].as_i64().unwrap(), n, "row {r}");
        assert!(
            (r["range_m"].as_f64().unwrap() - range).abs() < 1e-6,
            "row {r}: brute-force range {range}"
        );
    }
    // The seed's claim (SPEC A.7.1), from the preset's values computed here:
    // (f1, f2) is 2438 : 1829 ≈ 4 : 3, so n_max = 1829/(2438 − 1829) rounded down = 3.
    let f12 = (l[1].min(l[0]) / (l[0] - l[1]).abs()).floor() as i64;
    assert_eq!(rows[0]["n_max"].as_i64().unwrap(), f12);
    assert_eq!(f12, 3);
    assert!((rows[0]["range_m"].as_f64().unwrap() - 7300.0).abs() < 20.0);
    for key in ["seed_claim", "measured", "difference"] {
        assert!(j[key].as_str().unwrap().len() > 20, "{key}");
    }
    assert!(j["measured"].as_str().unwrap().contains("n_max = 3"));
}

#[test]
fn success_rows_are_probabilities_and_crt_matches_the_pair_formula() {
    let trials = 2000u64;
    let j = analyze_json(&["success", "--trials", &trials.to_string(), "--seed", "3"]);
    let rows = j["rows"].as_array().unwrap();
    assert!(!rows.is_empty());
    let l = preset_half_wavelengths("paper-2mps");
    // The (f1, f2) common step of 4 : 3, least squares, as SPEC A.4 (b).
    let m = (4.0 * l[0] + 3.0 * l[1]) / 25.0;
    let mut kinds = std::collections::BTreeSet::new();
    let mut methods = std::collections::BTreeSet::new();
    let mut crt_inside = 0;
    let mut crt_total = 0;
    for r in rows {
        kinds.insert(r["x_kind"].as_str().unwrap().to_string());
        methods.insert(r["method"].as_str().unwrap().to_string());
        let get = |k: &str| {
            r[k].as_f64()
                .unwrap_or_else(|| panic!("{k} missing or not a number in {r}"))
        };
        let (p, f, lo, hi) = (
            get("p_fail_mc"),
            get("p_fail_formula"),
            get("ci95_lo"),
            get("ci95_hi"),
        );
        for v in [p, f, lo, hi] {
            assert!(v.is_finite() && (0.0..=1.0).contains(&v), "{r}");
        }
        assert!(lo <= p && p <= hi, "{r}");
        assert_eq!(r["trials"].as_u64().unwrap(), trials);
        assert!(
            (p - r["failures"].as_f64().unwrap() / trials as f64).abs() < 1e-12,
            "{r}"
        );
        if r["method"] == "crt" {
            crt_total += 1;
            // The formula, computed here: 2Q(M/(2√(σ1² + σ2²))), σ1 = σ2 = sigma_m.
            let s = get("sigma_m");
            let z = m / (2.0 * s * std::f64::consts::SQRT_2);
            let mine = 2.0 * q_simpson(z);
            assert!(
                (f - mine).abs() <= 2e-3 * mine + 1e-15,
                "{r}: formula {f} vs independent {mine}"
            );
            // Monte Carlo within 4 binomial standard deviations (plus one count) of it.
            let sd = (f * (1.0 - f) / trials as f64).sqrt();
            assert!(
                (p - f).abs() <= 4.0 * sd + 1.0 / trials as f64,
                "crt {r}: MC {p} vs formula {f}"
            );
            if lo <= f && f <= hi {
                crt_inside += 1;
            }
        }
    }
    assert_eq!(
        kinds.into_iter().collect::<Vec<_>>(),
        ["altitude_m", "sigma_rel"]
    );
    assert_eq!(
        methods.into_iter().collect::<Vec<_>>(),
        ["crt", "ml", "seed"]
    );
    // 95 % intervals: most contain the exact value.
    assert!(
        crt_inside * 10 >= crt_total * 8,
        "{crt_inside}/{crt_total} crt intervals contain the formula"
    );
    // At the largest noise the failures are frequent enough to be seen.
    assert!(rows
        .iter()
        .any(|r| r["method"] == "crt" && r["failures"].as_u64().unwrap() > 50));
}

#[test]
fn descent_rows_for_both_descents() {
    let dir = temp_dir("descent-rows");
    let j = analyze_json(&["descent", "--seed", "2", "--out", dir.to_str().unwrap()]);
    let rows = j["rows"].as_array().unwrap();
    for d in ["2mps", "50mps"] {
        let mine: Vec<&Value> = rows.iter().filter(|r| r["descent"] == d).collect();
        assert!(!mine.is_empty(), "no rows for {d}");
        let top = mine
            .iter()
            .find(|r| r["band_lo_m"].as_f64() == Some(4000.0))
            .unwrap_or_else(|| panic!("{d}: no 4000–4500 m band"));
        assert_eq!(top["band_hi_m"].as_f64(), Some(4500.0));
        assert!(top["measurements"].as_u64().unwrap() > 0);
        assert!(top["resolution_errors"].as_u64().is_some());
        let rms = top["range_err_rms_m"].as_f64().unwrap();
        // σ_rel = 0.01 at a 4.3–4.8 km slant range: an RMS of some tens of metres.
        assert!((20.0..80.0).contains(&rms), "{d}: rms {rms}");
        assert!(top["range_err_max_m"].as_f64().unwrap() >= rms);
    }
    // The 2 m/s descent reaches the ground: centimetres in the lowest band.
    let ground = rows
        .iter()
        .find(|r| r["descent"] == "2mps" && r["band_lo_m"].as_f64() == Some(0.0))
        .expect("no 0–1 m band");
    assert!(ground["range_err_max_m"].as_f64().unwrap() < 0.1);
    // The 50 m/s descent stops at 500 m: no band below.
    assert!(!rows
        .iter()
        .any(|r| r["descent"] == "50mps" && r["band_hi_m"].as_f64().unwrap() <= 500.0));
    let files: Vec<&str> = j["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert!(files.contains(&"seed000_fig4_range_vs_altitude.svg"));
    assert!(files.contains(&"seed000_fig7_range_vs_altitude.svg"));
    for f in &files {
        assert!(dir.join(f).is_file(), "{f} listed but not written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn out_writes_the_figures_and_tables() {
    let dir = temp_dir("out");
    radnav()
        .args(["lander", "analyze", "unambiguous-range", "--out"])
        .arg(&dir)
        .assert()
        .success()
        .stdout(predicates::str::contains("n_max"));
    // Four numbers are a table, not a figure: the CSV only.
    let written: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(written, ["unambiguous_range.csv"]);
    let csv = std::fs::read_to_string(dir.join("unambiguous_range.csv")).unwrap();
    assert!(csv.starts_with("pair,n_max,range_m"));
    assert_eq!(csv.lines().count(), 5);
    // success with a small budget writes its two figures and its table.
    radnav()
        .args([
            "lander", "analyze", "success", "--trials", "50", "--json", "--out",
        ])
        .arg(&dir)
        .assert()
        .success();
    for f in [
        "success_sigma_rel.svg",
        "success_altitude.svg",
        "success.csv",
    ] {
        assert!(dir.join(f).is_file(), "{f} not written");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn descent_out_writes_the_seed_figures() {
    let dir = temp_dir("descent");
    radnav()
        .args(["lander", "analyze", "descent", "--json", "--out"])
        .arg(&dir)
        .assert()
        .success();
    // Each seed figure under its seed's name, titled after it.
    for (f, title) in [
        ("seed000_fig1_residues_vs_altitude.svg", "seed 000 Fig. 1"),
        ("seed000_fig3_fractional_parts_4000m.svg", "seed 000 Fig. 3"),
        ("seed000_fig4_range_vs_altitude.svg", "seed 000 Fig. 4"),
        (
            "seed000_fig5_range_by_pair_4000_4500m.svg",
            "seed 000 Fig. 5",
        ),
        ("seed000_fig6_range_error_below_200m.svg", "seed 000 Fig. 6"),
        ("seed000_fig7_range_vs_altitude.svg", "seed 000 Fig. 7"),
    ] {
        let svg = std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(svg.contains("<svg") && svg.contains(title), "{f}");
        // No other seed figure's number in its title.
        assert_eq!(svg.matches("seed 000 Fig.").count(), 1, "{f}");
    }
    // Fig. 5 is coloured by frequency pair, as in the seed.
    let fig5 =
        std::fs::read_to_string(dir.join("seed000_fig5_range_by_pair_4000_4500m.svg")).unwrap();
    for pair in ["f1,f2", "f2,f3", "f3,f1"] {
        assert!(fig5.contains(pair), "no {pair} in Fig. 5");
    }
    // radnav's own figures carry no seed prefix.
    for f in [
        "range_error_top_500m.svg",
        "range_error_vs_altitude_50mps.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("descent_bands.csv")).unwrap();
    assert!(csv.starts_with("descent,preset,band_lo_m"));
    // Nothing but the study's files (the descents' CSVs stay in the temporary directory).
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 9);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unknown_study_is_refused_with_the_valid_names() {
    radnav()
        .args(["lander", "analyze", "nope"])
        .assert()
        .failure()
        .stderr(predicates::str::contains("unambiguous-range"))
        .stderr(predicates::str::contains("success"))
        .stderr(predicates::str::contains("descent"));
    radnav()
        .args(["lander", "analyze", "success", "--trials", "0"])
        .assert()
        .failure()
        .stderr(predicates::str::contains("--trials"));
}

/// `--json` lists the files written: none without `--out`, each one (and it exists) with.
#[test]
fn json_files_are_only_the_files_written() {
    let out = common::output(&["lander", "analyze", "unambiguous-range", "--json"]);
    assert!(out.status.success());
    let j = common::last_json(&out.stdout);
    assert_eq!(j["files"], serde_json::json!([]), "{j}");
    let dir = std::env::temp_dir().join(format!("radnav-analyze-files-{}", std::process::id()));
    let out = common::output(&[
        "lander",
        "analyze",
        "unambiguous-range",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let j = common::last_json(&out.stdout);
    let files = j["files"].as_array().unwrap();
    assert!(!files.is_empty(), "{j}");
    for f in files {
        assert!(dir.join(f.as_str().unwrap()).is_file(), "{f} not written");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The descent study draws its figures in memory: it needs no temporary directory, and
/// a run without one (TMPDIR under /dev/null, where no directory can be made) gives the same figures as a run with one.
#[test]
fn descent_figures_need_no_temporary_directory() {
    let with_tmp = analyze_json(&["descent", "--seed", "3"]);
    let out = radnav()
        .args(["lander", "analyze", "descent", "--seed", "3", "--json"])
        .env("TMPDIR", "/dev/null/radnav-no-tmp")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let without: Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(with_tmp["rows"], without["rows"]);
    assert_eq!(with_tmp["verdict"], without["verdict"]);
}

/// Every printed number is finite: the terminal table of each study holds no NaN.
#[test]
fn text_tables_print_no_nan() {
    for study in ["unambiguous-range", "success", "descent"] {
        let out = radnav()
            .args(["lander", "analyze", study, "--trials", "200"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{study}");
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(
            !text.contains("NaN") && !text.contains("inf"),
            "{study}: {text}"
        );
        assert!(text.contains("verdict:"), "{study}: {text}");
    }
}
