//! `radnav lander resolve` (SPEC section 6, A.4): JSON lines in and out.

use assert_cmd::Command;
use serde_json::Value;

mod common;
use common::run_stdin;

fn run(args: &[&str], input: &str) -> (bool, Vec<Value>) {
    let mut a = vec!["lander", "resolve"];
    a.extend_from_slice(args);
    run_stdin(&a, input)
}

fn residues(d: f64, l: &[f64]) -> String {
    let r: Vec<String> = l.iter().map(|x| format!("{}", d % x)).collect();
    r.join(", ")
}

#[test]
fn seed_resolves_3000_m() {
    let (ok, out) = run(
        &["--method", "seed", "--half-wavelengths-m", "2438,1829"],
        &format!(
            "{{\"residues_m\": [{}]}}\n",
            residues(3000.0, &[2438.0, 1829.0])
        ),
    );
    assert!(ok);
    let o = &out[0];
    assert!((o["range_m"].as_f64().unwrap() - 3000.0).abs() < 1e-9);
    assert_eq!(o["n"], serde_json::json!([1, 1]));
    assert_eq!(o["status"], "fixed");
    assert!(o["margin"].as_f64().unwrap() >= 0.05);
}

#[test]
fn seed_prior_decides_on_f2_f3_and_k_minus_one_parses() {
    let l = [1829.0, 1463.0];
    let line = format!(
        "{{\"residues_m\": [{}], \"prior_m\": 3100}}\n{{\"residues_m\": [{}]}}\n",
        residues(3000.0, &l),
        residues(3000.0, &l)
    );
    let (ok, out) = run(
        &["--method", "seed", "--half-wavelengths-m", "1829,1463"],
        &line,
    );
    assert!(ok, "prior/failed are answers, not errors");
    assert_eq!(out[0]["status"], "prior");
    assert!((out[0]["range_m"].as_f64().unwrap() - 3000.0).abs() < 1e-9);
    assert_eq!(out[1]["status"], "failed");
    let (ok, out) = run(
        &[
            "--method",
            "seed",
            "--k=-1",
            "--half-wavelengths-m",
            "2438,1829",
        ],
        &format!(
            "{{\"residues_m\": [{}]}}\n",
            residues(3000.0, &[2438.0, 1829.0])
        ),
    );
    assert!(ok);
    assert!((out[0]["range_m"].as_f64().unwrap() - 3000.0).abs() < 1e-9);
}

#[test]
fn bad_lines_are_error_objects_and_exit_nonzero() {
    let input = "{\"residues_m\": [3000, 10]}\n{\"residues_m\": [562, 1171]}\n{\"residues_m\": [1]}\nnot json\n";
    let (ok, out) = run(
        &["--method", "seed", "--half-wavelengths-m", "2438,1829"],
        input,
    );
    assert!(!ok);
    assert_eq!(out.len(), 4);
    assert!(out[0]["error"].as_str().unwrap().contains("residue 1"));
    assert_eq!(out[1]["status"], "fixed");
    assert!(out[2]["error"].is_string());
    assert!(out[3]["error"].is_string());
}

#[test]
fn bad_parameters_are_usage_errors() {
    for args in [
        vec!["--method", "seed", "--half-wavelengths-m", "2438"],
        vec![
            "--method",
            "seed",
            "--half-wavelengths-m",
            "2438,1829",
            "--k=-2",
        ],
        vec![
            "--method",
            "seed",
            "--half-wavelengths-m",
            "2438,1829",
            "--delta",
            "1.5",
        ],
        vec!["--method", "seed", "--half-wavelengths-m", "2438,-1829"],
        vec!["--method", "seed", "--half-wavelengths-m", "2438,nan"],
    ] {
        let out = Command::cargo_bin("radnav")
            .unwrap()
            .args(["lander", "resolve"])
            .args(&args)
            .write_stdin("{\"residues_m\": [562, 1171]}\n")
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(!out.stderr.is_empty());
    }
}

#[test]
fn crt_and_ml_resolve_3000_m() {
    let l = [2438.0, 1829.0, 1463.0];
    let line = format!(
        "{{\"residues_m\": [{}], \"prior_m\": 2990.0, \"prior_sigma_m\": 20.0, \"sigmas_m\": [5, 5, 5]}}\n",
        residues(3000.0, &l)
    );
    for m in ["crt", "ml"] {
        let (ok, out) = run(
            &["--method", m, "--half-wavelengths-m", "2438,1829,1463"],
            &line,
        );
        assert!(ok, "{m}");
        let o = &out[0];
        // ml's range includes the prior (2990 ± 20 m against 5 m residues): 2999.80 m.
        let tol = if m == "ml" { 0.25 } else { 1e-6 };
        assert!(
            (o["range_m"].as_f64().unwrap() - 3000.0).abs() < tol,
            "{m}: {o}"
        );
        assert_eq!(o["n"], serde_json::json!([1, 1, 2]), "{m}");
        assert_eq!(o["status"], "fixed", "{m}");
        assert!(o["margin"].as_f64().unwrap() > 0.0, "{m}");
    }
    let (_, out) = run(
        &["--method", "crt", "--half-wavelengths-m", "2438,1829,1463"],
        &line,
    );
    assert_eq!(out[0]["inside"], true);
    assert!((out[0]["bound_m"].as_f64().unwrap() - 120.4).abs() < 1.0);
}

#[test]
fn ml_holds_on_the_prior_and_fails_without() {
    // Two residues 600 m apart at sigma 300 m: nothing is convincing.
    let input = "{\"residues_m\": [1000, 1600], \"sigmas_m\": [300, 300], \"prior_m\": 1234, \"prior_sigma_m\": 2000}\n\
                 {\"residues_m\": [1000, 1600], \"sigmas_m\": [300, 300]}\n\
                 {\"residues_m\": [1000, 1600], \"prior_m\": 1234}\n";
    let (ok, out) = run(
        &["--method", "ml", "--half-wavelengths-m", "2438,1829"],
        input,
    );
    assert!(!ok, "the third line lacks prior_sigma_m");
    assert_eq!(out[0]["status"], "held");
    assert_eq!(out[0]["range_m"], 1234.0);
    assert_eq!(out[1]["status"], "failed");
    assert!(out[2]["error"].as_str().unwrap().contains("prior_sigma_m"));
}

#[test]
fn crt_takes_explicit_ratios() {
    // 400:300 = 4:3 repeats at 1200 m: the bound lies below it
    let (ok, out) = run(
        &[
            "--method",
            "crt",
            "--half-wavelengths-m",
            "400,300",
            "--ratios",
            "4,3",
            "--max-range-m",
            "1199",
        ],
        &format!(
            "{{\"residues_m\": [{}]}}\n",
            residues(1000.0, &[400.0, 300.0])
        ),
    );
    assert!(ok);
    assert_eq!(out[0]["n"], serde_json::json!([2, 3]));
    let (ok, _) = run(
        &[
            "--method",
            "crt",
            "--half-wavelengths-m",
            "400,300",
            "--ratios",
            "4,2",
        ],
        "{\"residues_m\": [1, 1]}\n",
    );
    assert!(!ok);
}

/// The command's stderr and whether it succeeded, for a configuration error.
fn run_err(args: &[&str], input: &str) -> (bool, String, String) {
    let out = Command::cargo_bin("radnav")
        .unwrap()
        .args(["lander", "resolve"])
        .args(args)
        .write_stdin(input.to_string())
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn crt_exact_ratios_below_the_default_bound_and_k_with_space() {
    // 500:400 m repeats at 2000 m, below the default --max-range-m 7300: refused (an
    // answer modulo 2000 m would be a wrong range marked good); below 2000 m it resolves.
    let line = format!(
        "{{\"residues_m\": [{}]}}\n",
        residues(1234.0, &[500.0, 400.0])
    );
    let (ok, stdout, stderr) = run_err(
        &["--method", "crt", "--half-wavelengths-m", "500,400"],
        &line,
    );
    assert!(!ok && stdout.is_empty(), "{stdout}");
    assert!(
        stderr.contains("2000.0 m") && stderr.contains("7300"),
        "{stderr}"
    );
    let (ok, out) = run(
        &[
            "--method",
            "crt",
            "--half-wavelengths-m",
            "500,400",
            "--max-range-m",
            "1999",
        ],
        &line,
    );
    assert!(ok);
    assert!((out[0]["range_m"].as_f64().unwrap() - 1234.0).abs() < 1e-9);
    let (ok, out) = run(
        &[
            "--method",
            "seed",
            "--k",
            "-1",
            "--half-wavelengths-m",
            "2438,1829",
        ],
        &format!(
            "{{\"residues_m\": [{}]}}\n",
            residues(3000.0, &[2438.0, 1829.0])
        ),
    );
    assert!(ok);
    assert!((out[0]["range_m"].as_f64().unwrap() - 3000.0).abs() < 1e-9);
}

/// A bound past the pair's lcm (7315 m) cannot be resolved (a noise-free 3000 m would
/// alias to 866.5 m), and neither can equal half-wavelengths: both are errors at start-up
/// that give the unambiguous range and the bound, for every method.
#[test]
fn unresolvable_configurations_are_refused_with_the_numbers() {
    let line = "{\"residues_m\": [562, 1171]}\n";
    for m in ["crt", "seed", "ml"] {
        let (ok, stdout, stderr) = run_err(
            &[
                "--method",
                m,
                "--half-wavelengths-m",
                "2438,1829",
                "--max-range-m",
                "8000",
            ],
            line,
        );
        assert!(!ok && stdout.is_empty(), "{m}: {stdout}");
        assert!(
            stderr.contains("unambiguous range")
                && stderr.contains("7315.0 m")
                && stderr.contains("8000"),
            "{m}: {stderr}"
        );
        assert_eq!(stderr.trim().lines().count(), 1, "{m}: {stderr}");
        let (ok, stdout, stderr) =
            run_err(&["--method", m, "--half-wavelengths-m", "1829,1829"], line);
        assert!(!ok && stdout.is_empty(), "{m}: {stdout}");
        assert!(
            stderr.contains("1829.0 m") && stderr.contains("7300"),
            "{m}: {stderr}"
        );
    }
    // the seed's pair at its own bound still resolves the noise-free 3000 m
    let (ok, out) = run(
        &["--method", "crt", "--half-wavelengths-m", "2438,1829"],
        line,
    );
    assert!(ok);
    assert_eq!(out[0]["status"], "fixed");
    assert!((out[0]["range_m"].as_f64().unwrap() - 3000.0).abs() < 1e-9);
}

/// `prior_sigma_m` 1e-160 printed `"range_m": null, "status": "fixed"`, sigmas of 1e-200
/// a null range with exit 0: sigmas outside the accepted range are error lines naming
/// the field, and the stream goes on.
#[test]
fn ml_sigmas_outside_the_accepted_range_are_error_lines() {
    let b = residues(3000.0, &[2438.0, 1829.0, 1463.0]);
    let input = format!(
        "{{\"residues_m\": [{b}], \"prior_m\": 3000, \"prior_sigma_m\": 1e-160}}\n\
         {{\"residues_m\": [{b}], \"sigmas_m\": [1e-200, 1e-200, 1e-200]}}\n\
         {{\"residues_m\": [{b}], \"sigmas_m\": [5, 5, 1e200]}}\n\
         {{\"residues_m\": [{b}], \"sigmas_m\": [5, 5, 5]}}\n"
    );
    let (ok, out) = run(
        &["--method", "ml", "--half-wavelengths-m", "2438,1829,1463"],
        &input,
    );
    assert!(!ok, "error lines exit non-zero");
    assert_eq!(out.len(), 4);
    assert!(
        out[0]["error"].as_str().unwrap().contains("prior_sigma_m"),
        "{}",
        out[0]
    );
    assert!(
        out[1]["error"].as_str().unwrap().contains("sigmas_m[0]"),
        "{}",
        out[1]
    );
    assert!(
        out[2]["error"].as_str().unwrap().contains("sigmas_m[2]"),
        "{}",
        out[2]
    );
    assert_eq!(out[3]["status"], "fixed");
    assert!((out[3]["range_m"].as_f64().unwrap() - 3000.0).abs() < 1e-6);
}

/// A resolver's construction error names the command's flag, not the library's
/// parameter name.
#[test]
fn configuration_errors_name_the_flag() {
    let line = "{\"residues_m\": [562, 1171]}\n";
    for (args, want) in [
        (
            &[
                "--method",
                "seed",
                "--half-wavelengths-m",
                "2438,1829",
                "--k=-3",
            ][..],
            "--method seed: --k: must be an integer ≥ -1, got -3",
        ),
        (
            &[
                "--method",
                "ml",
                "--half-wavelengths-m",
                "2438,1829",
                "--failure-rate",
                "2",
            ][..],
            "--method ml: --failure-rate: must lie in (0, 1), got 2",
        ),
        (
            &[
                "--method",
                "crt",
                "--half-wavelengths-m",
                "2438,1829",
                "--max-range-m",
                "8000",
            ][..],
            "--method crt: --half-wavelengths-m with --max-range-m: the unambiguous range",
        ),
        (
            &["--method", "seed", "--half-wavelengths-m", "2438,-1829"][..],
            "--method seed: --half-wavelengths-m: half-wavelength 2",
        ),
    ] {
        let (ok, _, stderr) = run_err(args, line);
        assert!(!ok, "{args:?}");
        assert!(stderr.contains(want), "{args:?}: {stderr}");
        assert!(
            !stderr.contains("max_range_m") && !stderr.contains("half_wavelengths_m"),
            "{args:?}: {stderr}"
        );
    }
}
