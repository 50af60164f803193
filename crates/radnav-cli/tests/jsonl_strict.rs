//! The strict JSON-lines contract of SPEC section 6, through the binary: unknown fields,
//! the echoed "id", non-UTF-8 and non-object lines, finite output, and `null` only where
//! the contract defines it. Also the command line's beam-angle checks.

mod common;
use common::radnav;
use serde_json::{json, Value};

/// Every JSON-lines command with arguments that make a valid run, and one good input.
fn commands() -> Vec<(Vec<&'static str>, Value)> {
    let vi = -2.0 * 70f64.to_radians().sin();
    let d = 1000.0 / 70f64.to_radians().sin();
    vec![
        (
            vec!["lander", "velocity"],
            json!({"beam_range_rates_mps": [vi, vi, vi, vi]}),
        ),
        (vec!["lander", "normal"], json!({"ranges_m": [d, d, d, d]})),
        (
            vec!["lander", "normal", "--method", "lsq"],
            json!({"ranges_m": [d, d, d, d]}),
        ),
        (
            vec![
                "lander",
                "resolve",
                "--method",
                "seed",
                "--half-wavelengths-m",
                "2438,1829",
            ],
            json!({"residues_m": [562.0, 1171.0]}),
        ),
        (
            vec![
                "lander",
                "resolve",
                "--method",
                "crt",
                "--half-wavelengths-m",
                "2438,1829,1463",
            ],
            json!({"residues_m": [562.0, 1171.0, 74.0]}),
        ),
        (
            vec![
                "lander",
                "resolve",
                "--method",
                "ml",
                "--half-wavelengths-m",
                "2438,1829,1463",
            ],
            json!({"residues_m": [562.0, 1171.0, 74.0], "sigmas_m": [5.0, 5.0, 5.0]}),
        ),
        (
            vec!["transit", "solve", "--a-m", "300", "--b-m", "400"],
            json!({"times_s": [-0.341619, 1.141619, -0.341619, 1.141619, -1.141619, 0.341619]}),
        ),
        (
            vec![
                "filter", "kalman", "--dt", "0.01", "--q", "1", "--r", "0.1", "--x0", "0,0",
                "--p0", "1",
            ],
            json!({"y": 1.0}),
        ),
        (
            vec![
                "filter",
                "dual",
                "--dt",
                "0.001",
                "--q-narrow",
                "1",
                "--q-wide",
                "1e6",
                "--r",
                "0.01",
                "--x0",
                "0,0",
                "--p0",
                "1",
            ],
            json!({"y": 1.0}),
        ),
        (
            vec![
                "filter",
                "imm",
                "--dt",
                "0.001",
                "--q-narrow",
                "1",
                "--q-wide",
                "1e6",
                "--r",
                "0.01",
                "--x0",
                "0,0",
                "--p0",
                "1",
            ],
            json!({"y": 1.0}),
        ),
    ]
}

/// Run `radnav ARGS` with raw stdin bytes: (exit code, stdout lines as JSON).
fn run_bytes(args: &[&str], stdin: &[u8]) -> (i32, Vec<Value>) {
    let out = radnav()
        .args(args)
        .write_stdin(stdin.to_vec())
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).expect("stdout is UTF-8");
    let lines = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect();
    (out.status.code().unwrap_or(-1), lines)
}

fn error_of(v: &Value) -> &str {
    v["error"]
        .as_str()
        .unwrap_or_else(|| panic!("expected an error object, got {v}"))
}

/// Assert that every number in `v` is finite and every `null` sits at one of `allowed`
/// (paths like "margin" or "residuals_mps[]").
fn assert_nulls_only_at(v: &Value, allowed: &[&str], path: &str) {
    match v {
        Value::Null => assert!(allowed.contains(&path), "null at {path}"),
        Value::Number(n) => assert!(n.as_f64().unwrap().is_finite(), "{path}"),
        Value::Array(a) => a
            .iter()
            .for_each(|x| assert_nulls_only_at(x, allowed, &format!("{path}[]"))),
        Value::Object(m) => m.iter().for_each(|(k, x)| {
            let p = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            assert_nulls_only_at(x, allowed, &p)
        }),
        _ => {}
    }
}

#[test]
fn unknown_field_is_an_error_naming_it_and_the_known_ones() {
    // "prior" for "prior_m": the prior must not be dropped silently.
    let (code, out) = run_bytes(
        &[
            "lander",
            "resolve",
            "--method",
            "seed",
            "--half-wavelengths-m",
            "2438,1829",
        ],
        b"{\"residues_m\": [562, 1171], \"prior\": 2990}\n{\"residues_m\": [562, 1171], \"prior_m\": 2990}\n",
    );
    assert_eq!(code, 1);
    assert_eq!(out.len(), 2);
    let e = error_of(&out[0]);
    assert!(e.contains("unknown field `prior`"), "{e}");
    for known in ["residues_m", "prior_m", "prior_sigma_m", "sigmas_m", "id"] {
        assert!(e.contains(&format!("`{known}`")), "{known} missing in {e}");
    }
    assert_eq!(out[1]["status"], "fixed");
    // Every JSON-lines command: a good line is answered, the same line with an extra key
    // is an error that names the key.
    for (args, good) in commands() {
        let mut bad = good.clone();
        bad["bogus_key"] = json!(1);
        let input = format!("{good}\n{bad}\n{good}\n");
        let (code, out) = run_bytes(&args, input.as_bytes());
        assert_eq!(code, 1, "{args:?}");
        assert_eq!(out.len(), 3, "{args:?}");
        assert!(out[0].get("error").is_none(), "{args:?}: {}", out[0]);
        assert!(out[2].get("error").is_none(), "{args:?}: {}", out[2]);
        let e = error_of(&out[1]);
        assert!(
            e.contains("`bogus_key`") && e.contains("`id`"),
            "{args:?}: {e}"
        );
        for k in good.as_object().unwrap().keys() {
            assert!(
                e.contains(&format!("`{k}`")),
                "{args:?}: {k} missing in {e}"
            );
        }
    }
}

#[test]
fn duplicate_field_is_an_error() {
    let (code, out) = run_bytes(
        &[
            "filter", "kalman", "--dt", "0.01", "--q", "1", "--r", "0.1", "--p0", "1",
        ],
        b"{\"y\": 1, \"y\": 2}\n",
    );
    assert_eq!(code, 1);
    assert!(error_of(&out[0]).contains("duplicate field `y`"));
}

#[test]
fn id_is_echoed_in_answers_and_error_lines() {
    for (args, good) in commands() {
        let with = |id: &str| {
            let mut s = good.to_string();
            s.insert_str(1, &format!("\"id\": {id}, "));
            s
        };
        let mut bad = good.clone();
        bad["bogus_key"] = json!(1);
        let mut bad = bad.to_string();
        bad.insert_str(1, "\"id\": \"b-2\", ");
        let input = format!(
            "{}\n{}\n{bad}\n{}\n{}\n{}\n",
            with("\"a-1\""),
            with("17"),
            with("{\"x\": 1}"),
            with("true"),
            with("null")
        );
        let (code, out) = run_bytes(&args, input.as_bytes());
        assert_eq!(code, 1, "{args:?}");
        assert_eq!(out.len(), 6, "{args:?}");
        assert_eq!(out[0]["id"], "a-1", "{args:?}");
        assert!(out[0].get("error").is_none(), "{args:?}: {}", out[0]);
        assert_eq!(out[1]["id"], 17, "{args:?}");
        assert_eq!(out[2]["id"], "b-2", "{args:?}");
        error_of(&out[2]);
        for o in &out[3..] {
            assert!(error_of(o).contains("\"id\" must be a string or a finite number"));
            assert!(o.get("id").is_none(), "{args:?}: {o}");
        }
    }
    // The id is copied byte for byte, not re-formatted.
    let out = radnav()
        .args(["filter", "kalman", "--dt", "0.01", "--q", "1", "--r", "0.1", "--p0", "1"])
        .write_stdin("{\"y\": 1, \"id\": 1.50}\n{\"id\": 123456789012345678901234567890, \"y\": 1}\n{\"id\": \"\\u00e9\", \"y\": 1e400}\n")
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("{\"id\":1.50,\"x\":"), "{}", lines[0]);
    assert!(
        lines[1].starts_with("{\"id\":123456789012345678901234567890,\"x\":"),
        "{}",
        lines[1]
    );
    // An invalid line still echoes a valid id.
    assert!(
        lines[2].starts_with("{\"id\":\"\\u00e9\",\"error\":"),
        "{}",
        lines[2]
    );
}

#[test]
fn non_utf8_line_is_an_error_line_and_the_stream_goes_on() {
    for (args, good) in commands() {
        let mut input = Vec::new();
        input.extend_from_slice(format!("{good}\n").as_bytes());
        input.extend_from_slice(b"{\"y\": \"\xff\xfe\"}\n");
        input.extend_from_slice(b"\xc3\x28\n");
        input.extend_from_slice(format!("{good}\r\n{good}").as_bytes());
        let (code, out) = run_bytes(&args, &input);
        assert_eq!(code, 1, "{args:?}");
        assert_eq!(out.len(), 5, "{args:?}: {out:?}");
        for i in [1, 2] {
            assert!(error_of(&out[i]).contains("not valid UTF-8"), "{args:?}");
            assert_eq!(out[i]["line"], i + 1);
        }
        for i in [0, 3, 4] {
            assert!(out[i].get("error").is_none(), "{args:?}: {}", out[i]);
        }
    }
}

#[test]
fn valid_json_that_is_not_an_object_is_an_error_line() {
    for (args, good) in commands() {
        let input = format!("[1, 2]\n5\n\"text\"\nnull\ntrue\n{good}\n");
        let (code, out) = run_bytes(&args, input.as_bytes());
        assert_eq!(code, 1, "{args:?}");
        assert_eq!(out.len(), 6, "{args:?}");
        for o in &out[..5] {
            assert!(error_of(o).contains("JSON object"), "{args:?}: {o}");
        }
        assert!(out[5].get("error").is_none(), "{args:?}");
    }
}

#[test]
fn velocity_overflow_is_an_error_line() {
    let (code, out) = run_bytes(
        &["lander", "velocity"],
        b"{\"beam_range_rates_mps\": [1e308, 1e308, 1e308, 1e308]}\n\
          {\"beam_range_rates_mps\": [1e308, -1e308, 1e308, null]}\n\
          {\"beam_range_rates_mps\": [-1.8794, -1.8794, -1.8794, -1.8794]}\n",
    );
    assert_eq!(code, 1);
    assert_eq!(out.len(), 3);
    for o in &out[..2] {
        assert!(error_of(o).contains("not a finite number"), "{o}");
    }
    assert!(out[2].get("error").is_none());
}

#[test]
fn kalman_overflow_is_an_error_line_and_leaves_the_filter() {
    let args = [
        "filter", "kalman", "--dt", "0.01", "--q", "1", "--r", "0.1", "--x0", "0,0", "--p0", "1",
    ];
    let (code, with) = run_bytes(&args, b"{\"y\": 1}\n{\"y\": 1e160}\n{\"y\": 1.2}\n");
    assert_eq!(code, 1);
    assert_eq!(with.len(), 3);
    assert!(error_of(&with[1]).contains("not a finite number"));
    let (code, without) = run_bytes(&args, b"{\"y\": 1}\n{\"y\": 1.2}\n");
    assert_eq!(code, 0);
    assert_eq!(with[0], without[0]);
    assert_eq!(
        with[2], without[1],
        "the overflowing line changed the filter"
    );
}

#[test]
fn filter_overflow_is_an_error_line_for_every_filter() {
    for (args, _) in commands().into_iter().filter(|(a, _)| a[0] == "filter") {
        let (code, out) = run_bytes(&args, b"{\"y\": 1e160}\n{\"y\": 1}\n");
        assert_eq!(code, 1, "{args:?}");
        error_of(&out[0]);
        assert!(out[1].get("error").is_none(), "{args:?}");
    }
}

#[test]
fn three_beam_error_velocity_is_null_not_zero() {
    let vi = -2.0 * 70f64.to_radians().sin();
    let input = format!(
        "{}\n{}\n",
        json!({"beam_range_rates_mps": [vi, vi, vi, vi]}),
        json!({"beam_range_rates_mps": [vi + 0.3, null, vi, vi]}),
    );
    let (code, out) = run_bytes(&["lander", "velocity"], input.as_bytes());
    assert_eq!(code, 0);
    assert!(out[0]["error_velocity_mps"].as_f64().unwrap().abs() < 1e-12);
    assert_nulls_only_at(&out[0], &[], "");
    assert_eq!(out[1]["beams_used"], 3);
    assert_eq!(out[1]["error_velocity_mps"], Value::Null, "{}", out[1]);
    assert_eq!(out[1]["residuals_mps"][1], Value::Null);
    assert_nulls_only_at(&out[1], &["error_velocity_mps", "residuals_mps[]"], "");
}

#[test]
fn three_beam_planarity_is_null() {
    let d = 1000.0 / 70f64.to_radians().sin();
    let input = format!(
        "{}\n{}\n",
        json!({"ranges_m": [d, d, d, d]}),
        json!({"ranges_m": [d, d, null, d]})
    );
    let (code, out) = run_bytes(&["lander", "normal", "--method", "lsq"], input.as_bytes());
    assert_eq!(code, 0);
    assert!(out[0]["planarity"].as_f64().unwrap().abs() < 1e-12);
    assert_nulls_only_at(&out[0], &[], "");
    assert_eq!(out[1]["planarity"], Value::Null);
    assert_nulls_only_at(&out[1], &["planarity"], "");
}

#[test]
fn resolve_prints_null_only_where_defined() {
    let run = |args: &[&str], line: Value| {
        let mut a = vec!["lander", "resolve"];
        a.extend_from_slice(args);
        let (code, out) = run_bytes(&a, format!("{line}\n").as_bytes());
        assert_eq!(code, 0, "{args:?} {line}: {out:?}");
        out.into_iter().next().unwrap()
    };
    let seed = ["--method", "seed", "--half-wavelengths-m", "2438,1829"];
    // A single candidate within the bound: fixed, no second candidate, margin null.
    let mut a = seed.to_vec();
    a.extend(["--max-range-m", "1000"]);
    let o = run(&a, json!({"residues_m": [100.0, 100.0]}));
    assert_eq!(o["status"], "fixed");
    assert_eq!(o["range_m"], 100.0);
    assert_eq!(o["margin"], Value::Null);
    assert_nulls_only_at(&o, &["margin"], "");
    // No candidate: failed, range null.
    let o = run(&a, json!({"residues_m": [2000.0, 100.0]}));
    assert_eq!(o["status"], "failed");
    assert_eq!(o["range_m"], Value::Null);
    assert_nulls_only_at(&o, &["range_m", "margin"], "");
    // crt, inconsistent congruences: failed, no range.
    let o = run(
        &["--method", "crt", "--half-wavelengths-m", "2438,1829,1463"],
        json!({"residues_m": [562.0, 1171.0, 900.0]}),
    );
    assert_eq!(o["status"], "failed");
    assert_eq!(o["range_m"], Value::Null);
    assert_nulls_only_at(&o, &["range_m", "margin"], "");
    // ml, a single candidate within the bound: no second cost, margin null.
    let o = run(
        &[
            "--method",
            "ml",
            "--half-wavelengths-m",
            "2438,1829,1463",
            "--max-range-m",
            "100",
        ],
        json!({"residues_m": [5.0, 5.0, 5.0]}),
    );
    assert_eq!(o["status"], "fixed");
    assert_eq!(o["cost_second"], Value::Null);
    assert_eq!(o["margin"], Value::Null);
    assert!(o["cost_best"].as_f64().unwrap().is_finite());
    assert_nulls_only_at(&o, &["margin", "cost_second"], "");
}

#[test]
fn resolve_never_prints_a_null_range_as_an_answer() {
    // A degenerate prior sigma: the range is not a number. Either an error line or a
    // finite range, never `"range_m": null` with a status that claims an answer.
    let (_, out) = run_bytes(
        &[
            "lander",
            "resolve",
            "--method",
            "ml",
            "--half-wavelengths-m",
            "2438,1829,1463",
        ],
        b"{\"residues_m\": [562, 1171, 74], \"prior_m\": 3000, \"prior_sigma_m\": 1e-160}\n",
    );
    let o = &out[0];
    if o.get("error").is_none() {
        assert!(
            o["range_m"].as_f64().is_some() || o["status"] == "failed",
            "{o}"
        );
        assert_nulls_only_at(o, &["range_m", "margin", "cost_best", "cost_second"], "");
    }
}

#[test]
fn resolve_range_is_null_only_for_failed_over_a_grid() {
    // Residues over a grid, each method: whatever the answer, a null range means failed
    // and nothing else is null but the documented fields.
    let mut input = String::new();
    for i in 0..40 {
        for j in 0..40 {
            let (b1, b2, b3) = (
                i as f64 * 61.0,
                j as f64 * 45.7,
                ((i * 7 + j) % 36) as f64 * 40.6,
            );
            input.push_str(&json!({"residues_m": [b1, b2, b3]}).to_string());
            input.push('\n');
        }
    }
    for (method, l) in [
        ("seed", "2438,1829"),
        ("crt", "2438,1829,1463"),
        ("ml", "2438,1829,1463"),
    ] {
        let text = if method == "seed" {
            input
                .lines()
                .map(|line| {
                    let v: Value = serde_json::from_str(line).unwrap();
                    let r = &v["residues_m"];
                    format!("{}\n", json!({"residues_m": [r[0], r[1]]}))
                })
                .collect::<String>()
        } else {
            input.clone()
        };
        let (code, out) = run_bytes(
            &[
                "lander",
                "resolve",
                "--method",
                method,
                "--half-wavelengths-m",
                l,
            ],
            text.as_bytes(),
        );
        assert_eq!(out.len(), 1600, "{method}");
        let answered = out.iter().filter(|o| o.get("error").is_none()).count();
        assert!(
            answered > 0 && (answered == 1600) == (code == 0),
            "{method}"
        );
        for o in &out {
            if o.get("error").is_some() {
                continue;
            }
            if o["range_m"].is_null() {
                assert_eq!(o["status"], "failed", "{method}: {o}");
            }
            assert_nulls_only_at(o, &["range_m", "margin", "cost_best", "cost_second"], "");
            if o["cost_best"].is_null() && method == "ml" {
                assert_eq!(o["status"], "failed", "{method}: {o}");
            }
        }
    }
}

#[test]
fn psi_deg_gets_the_scenario_loaders_checks() {
    for cmd in [vec!["lander", "velocity"], vec!["lander", "normal"]] {
        for bad in [
            "--psi-deg=-70",
            "--psi-deg=0",
            "--psi-deg=90",
            "--psi-deg=95",
            "--psi-deg=70,70,-70,70",
        ] {
            let out = radnav()
                .args(&cmd)
                .arg(bad)
                .write_stdin("{\"ranges_m\": [1064.2, 1064.2, 1064.2, 1064.2]}\n")
                .output()
                .unwrap();
            assert!(!out.status.success(), "{cmd:?} {bad}");
            assert!(out.stdout.is_empty(), "{cmd:?} {bad}");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(
                err.contains("--psi-deg") && err.contains("(0, 90)"),
                "{cmd:?} {bad}: {err}"
            );
        }
        let out = radnav()
            .args(&cmd)
            .arg("--psi-deg=45")
            .write_stdin("")
            .output()
            .unwrap();
        assert!(out.status.success(), "{cmd:?}");
    }
}

#[test]
fn help_states_strictness_id_and_nulls() {
    for (args, _) in commands() {
        let sub: Vec<&str> = args
            .iter()
            .take_while(|a| !a.starts_with("--"))
            .copied()
            .collect();
        let out = radnav().args(&sub).arg("--help").output().unwrap();
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("Input is strict"), "{sub:?}");
        assert!(text.contains("\"id\""), "{sub:?}");
        assert!(text.contains("null"), "{sub:?}");
        assert!(text.contains("UTF-8"), "{sub:?}");
        assert!(text.contains("finite"), "{sub:?}");
    }
}
