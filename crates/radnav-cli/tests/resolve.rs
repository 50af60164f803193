//! `radnav lander resolve` (SPEC section 6, A.4): JSON lines in and out.

use assert_cmd::Command;
use serde_json::Value;

fn run(args: &[&str], input: &str) -> (bool, Vec<Value>) {
    let out = Command::cargo_bin("radnav")
        .unwrap()
        .args(["lander", "resolve"])
        .args(args)
        .write_stdin(input)
        .output()
        .unwrap();
    let lines = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (out.status.success(), lines)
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
