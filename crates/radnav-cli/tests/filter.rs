//! CLI tests of `radnav filter kalman` (SPEC section 6).

use serde_json::Value;

mod common;
use common::radnav;

fn run_lines(args: &[&str], input: &str) -> (Vec<Value>, i32, String) {
    let out = radnav()
        .args(args)
        .write_stdin(input.to_string())
        .output()
        .unwrap();
    let lines = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (
        lines,
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// An independent scalar-arithmetic Kalman filter of the SPEC B.6 model (short-form
/// covariance update, which equals the Joseph form for the optimal gain), as the oracle.
struct Oracle {
    h: f64,
    q: f64,
    r: f64,
    x: [f64; 2],
    p: [f64; 3], // p11, p12, p22
}

impl Oracle {
    fn step(&mut self, y: f64) -> (f64, f64) {
        let (h, q) = (self.h, self.q);
        let [p11, p12, p22] = self.p;
        let xp = [self.x[0] + h * self.x[1], self.x[1]];
        let m11 = p11 + 2.0 * h * p12 + h * h * p22 + q * h.powi(3) / 3.0;
        let m12 = p12 + h * p22 + q * h * h / 2.0;
        let m22 = p22 + q * h;
        let s = m11 + self.r;
        let z = y - xp[0];
        let (k1, k2) = (m11 / s, m12 / s);
        self.x = [xp[0] + k1 * z, xp[1] + k2 * z];
        self.p = [(1.0 - k1) * m11, (1.0 - k1) * m12, m22 - k2 * m12];
        (z, s)
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[test]
fn contract_example_first_innovation() {
    let (lines, code, _) = run_lines(
        &[
            "filter", "kalman", "--dt", "0.01", "--q", "1", "--r", "0.1", "--x0", "0,0", "--p0",
            "1",
        ],
        "{\"y\": 1.0}\n",
    );
    assert_eq!(code, 0);
    assert_eq!(lines.len(), 1);
    let o = &lines[0];
    for f in [
        "x",
        "p",
        "innovation",
        "innovation_var",
        "nis",
        "log_likelihood",
    ] {
        assert!(o.get(f).is_some(), "missing {f} in {o}");
    }
    assert_eq!(o["innovation"].as_f64().unwrap(), 1.0);
    // S = P⁻₁₁ + r = (1 + h²) + q h³/3 + r.
    let s = 1.0 + 1e-4 + 1e-6 / 3.0 + 0.1;
    assert!(close(o["innovation_var"].as_f64().unwrap(), s, 1e-14));
    assert!(close(o["nis"].as_f64().unwrap(), 1.0 / s, 1e-14));
}

#[test]
fn many_lines_match_an_independent_filter() {
    let (h, q, r) = (0.02, 3.0, 0.05);
    let ys: Vec<f64> = (0..200)
        .map(|i| (i as f64 * 0.07).sin() + 0.1 * ((i * 7919 % 13) as f64 - 6.0) / 6.0)
        .collect();
    let input: String = ys.iter().map(|y| format!("{{\"y\": {y}}}\n")).collect();
    let (lines, code, _) = run_lines(
        &[
            "filter",
            "kalman",
            "--dt",
            "0.02",
            "--q",
            "3",
            "--r",
            "0.05",
            "--x0=-1,0.5",
            "--p0",
            "2",
        ],
        &input,
    );
    assert_eq!(code, 0);
    assert_eq!(lines.len(), ys.len());
    let mut o = Oracle {
        h,
        q,
        r,
        x: [-1.0, 0.5],
        p: [2.0, 0.0, 2.0],
    };
    for (i, (y, l)) in ys.iter().zip(&lines).enumerate() {
        let (z, s) = o.step(*y);
        let x: Vec<f64> = l["x"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let p = &l["p"];
        let g = |a: usize, b: usize| p[a][b].as_f64().unwrap();
        assert!(
            close(l["innovation"].as_f64().unwrap(), z, 1e-12),
            "line {i}"
        );
        assert!(
            close(l["innovation_var"].as_f64().unwrap(), s, 1e-12),
            "line {i}"
        );
        assert!(
            close(x[0], o.x[0], 1e-12) && close(x[1], o.x[1], 1e-12),
            "line {i}: {x:?} vs {:?}",
            o.x
        );
        assert!(
            close(g(0, 0), o.p[0], 1e-10)
                && close(g(0, 1), o.p[1], 1e-10)
                && close(g(1, 1), o.p[2], 1e-10),
            "line {i}"
        );
        assert_eq!(g(0, 1), g(1, 0));
        assert_eq!(l["step"].as_u64().unwrap(), i as u64 + 1);
    }
}

#[test]
fn negative_x0_with_equals_form() {
    let (lines, code, _) = run_lines(
        &[
            "filter",
            "kalman",
            "--dt",
            "0.01",
            "--q",
            "1",
            "--r",
            "0.1",
            "--x0=-1,0",
            "--p0",
            "1",
        ],
        "{\"y\": 0.5}\n",
    );
    assert_eq!(code, 0);
    assert_eq!(lines[0]["innovation"].as_f64().unwrap(), 1.5);
}

#[test]
fn bad_line_gives_error_object_and_exit_1() {
    let (lines, code, _) = run_lines(
        &[
            "filter", "kalman", "--dt", "0.01", "--q", "1", "--r", "0.1", "--x0", "0,0", "--p0",
            "1",
        ],
        "{\"y\": 1.0}\n{\"y\": \"x\"}\nnot json\n{\"z\": 1}\n{\"y\": 1.0}\n",
    );
    assert_eq!(code, 1);
    assert_eq!(lines.len(), 5);
    assert!(lines[0].get("x").is_some());
    for (i, l) in lines.iter().enumerate().take(4).skip(1) {
        assert_eq!(l["line"].as_u64().unwrap(), i as u64 + 1, "{l}");
        assert!(l["error"]
            .as_str()
            .unwrap()
            .contains(&format!("line {}", i + 1)));
    }
    // The bad lines did not advance the filter.
    assert_eq!(lines[4]["step"].as_u64().unwrap(), 2);
}

#[test]
fn bad_options_are_errors() {
    let base = [
        "filter", "kalman", "--q", "1", "--r", "0.1", "--x0", "0,0", "--p0", "1",
    ];
    for (extra, want) in [
        (vec!["--dt", "0"], "sampling interval"),
        (vec!["--dt=-0.1"], "sampling interval"),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(extra);
        let out = radnav()
            .args(&args)
            .write_stdin("{\"y\": 1}\n")
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.contains(want), "{err}");
    }
    let out = radnav()
        .args([
            "filter", "kalman", "--dt", "0.1", "--q", "1", "--r", "-1", "--x0", "0,0", "--p0", "1",
        ])
        .write_stdin("{\"y\": 1}\n")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8(out.stderr).unwrap().contains("--r"));
    let out = radnav()
        .args([
            "filter", "kalman", "--dt", "0.1", "--q", "1", "--r", "1", "--x0", "1", "--p0", "1",
        ])
        .write_stdin("{\"y\": 1}\n")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8(out.stderr)
        .unwrap()
        .contains("--x0 needs two"));
    let out = radnav()
        .args([
            "filter", "kalman", "--dt", "0.1", "--q", "1", "--r", "1", "--x0", "0,0", "--p0", "0",
        ])
        .write_stdin("{\"y\": 1}\n")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    // Missing a required option is bad usage: exit 2.
    let out = radnav()
        .args(["filter", "kalman", "--dt", "0.1"])
        .write_stdin("")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// A flat noisy signal with a fast pulse: `filter dual` switches to the wide filter on the
/// pulse and back, the switch count matches the decisions that changed the choice, and the
/// output is always the chosen filter's state.
#[test]
fn dual_switches_on_a_pulse() {
    let n = 3000;
    let ys: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * 1e-3 - 1.5;
            // deterministic pseudo-noise of amplitude ~0.05
            let noise = 0.05 * (((i * 7919) % 1000) as f64 / 500.0 - 1.0);
            (-0.5 * (t / 0.02).powi(2)).exp() + noise
        })
        .collect();
    let input: String = ys.iter().map(|y| format!("{{\"y\": {y}}}\n")).collect();
    let (lines, code, _) = run_lines(
        &[
            "filter",
            "dual",
            "--dt",
            "0.001",
            "--q-narrow",
            "1",
            "--q-wide",
            "1e6",
            "--r",
            "0.0008",
            "--alpha",
            "0.01",
            "--beta",
            "0.01",
            "--x0",
            "0,0",
            "--p0",
            "1",
        ],
        &input,
    );
    assert_eq!(code, 0);
    assert_eq!(lines.len(), n);
    let mut switches = 0;
    let mut choice = "narrow".to_string();
    for l in &lines {
        if let Some(d) = l["decision"].as_object() {
            let c = d["choice"].as_str().unwrap();
            assert_eq!(d["changed"].as_bool().unwrap(), c != choice);
            if c != choice {
                switches += 1;
            }
            choice = c.to_string();
        }
        assert_eq!(l["choice"].as_str().unwrap(), choice);
        assert_eq!(l["switches"].as_u64().unwrap(), switches);
        let key = if choice == "narrow" {
            "x_narrow"
        } else {
            "x_wide"
        };
        assert_eq!(l["x"], l[key]);
    }
    assert!(switches >= 2, "switches {switches}");
    assert_eq!(lines[500]["choice"], "narrow");
    assert!(lines[1450..1550].iter().any(|l| l["choice"] == "wide"));
}

#[test]
fn imm_probabilities_sum_to_one() {
    let input: String = (0..200)
        .map(|i| format!("{{\"y\": {}}}\n", (i as f64 * 0.05).sin()))
        .collect();
    let (lines, code, _) = run_lines(
        &[
            "filter",
            "imm",
            "--dt",
            "0.01",
            "--q-narrow",
            "0.1",
            "--q-wide",
            "1e4",
            "--r",
            "0.01",
            "--switch-prob",
            "0.02",
            "--x0=-0.1,0",
            "--p0",
            "1",
        ],
        &input,
    );
    assert_eq!(code, 0);
    assert_eq!(lines.len(), 200);
    for l in &lines {
        let mu: Vec<f64> = l["mu"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert!((mu[0] + mu[1] - 1.0).abs() < 1e-12);
        assert!(l["log_likelihood"].as_f64().unwrap().is_finite());
    }
}

#[test]
fn two_model_bad_options() {
    for (args, want) in [
        (
            vec![
                "filter",
                "dual",
                "--dt",
                "0.01",
                "--q-narrow",
                "10",
                "--q-wide",
                "1",
                "--r",
                "0.1",
                "--p0",
                "1",
            ],
            "--q-wide",
        ),
        (
            vec![
                "filter",
                "dual",
                "--dt",
                "0.01",
                "--q-narrow",
                "1",
                "--q-wide",
                "10",
                "--r",
                "0.1",
                "--p0",
                "1",
                "--alpha",
                "0.6",
                "--beta",
                "0.5",
            ],
            "--alpha/--beta",
        ),
        (
            vec![
                "filter",
                "imm",
                "--dt",
                "0.01",
                "--q-narrow",
                "1",
                "--q-wide",
                "10",
                "--r",
                "0.1",
                "--p0",
                "1",
                "--switch-prob",
                "0",
            ],
            "--switch-prob",
        ),
    ] {
        let out = radnav()
            .args(&args)
            .write_stdin("{\"y\": 1}\n")
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.contains(want), "{args:?}: {err}");
    }
}
