//! CLI tests of the calibration output: `transit process --truth` (errors and z beside
//! each estimate, mismatched truth refused) and `transit montecarlo`'s z and NEES fields.

use serde_json::Value;
use std::path::Path;

mod common;
use common::{last_json, output, simulate_paper_pass as simulate, tmpdir};

fn process(echoes: &Path, truth: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "transit",
        "process",
        echoes.to_str().unwrap(),
        "--a-m",
        "4000",
        "--b-m",
        "4000",
        "--filter",
        "dual",
        "--truth",
        truth.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    output(&args)
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn process_truth_prints_error_and_z() {
    let dir = tmpdir("calib-process");
    let truth = simulate(&dir, "7");
    let echoes = dir.join("echoes.csv");
    let out = process(&echoes, &truth, &["--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out.stdout);
    let t: Value = serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
    // z = (estimate − truth)/σ from the printed numbers.
    for k in 0..6 {
        let est = num(&v["times_s"][k]);
        let tru = num(&t["times_s"][k]);
        let sig = num(&v["sigmas_t_s"][k]);
        assert_eq!(num(&v["truth"]["times_s"][k]), tru);
        assert!((num(&v["error"]["times_s"][k]) - (est - tru)).abs() < 1e-12);
        assert!((num(&v["z"]["times"][k]) - (est - tru) / sig).abs() < 1e-9);
    }
    for (key, sk, zk) in [
        ("v_f_mps", "v_f_mps", "v_f"),
        ("r_m", "r_m", "r"),
        ("l_mps", "l_mps", "l"),
        ("m_mps", "m_mps", "m"),
    ] {
        let e = num(&v[key]) - num(&t[key]);
        assert!((num(&v["error"][key]) - e).abs() < 1e-9, "{key}");
        assert!(
            (num(&v["z"][zk]) - e / num(&v["sigma"][sk])).abs() < 1e-9,
            "{key}"
        );
    }
    assert!(num(&v["z"]["nees_l_m_r"]) > 0.0);
    // The text output shows them too.
    let out = process(&echoes, &truth, &[]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("against the truth"), "{text}");
    assert!(
        text.contains("t_B: true") && text.contains("V_f: true"),
        "{text}"
    );
    assert!(text.contains("NEES of (l, m, R)"), "{text}");
}

#[test]
fn process_refuses_a_mismatched_truth() {
    let dir = tmpdir("calib-mismatch");
    let truth = simulate(&dir, "3");
    let echoes = dir.join("echoes.csv");
    let orig: Value = serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
    let bad = dir.join("bad.json");
    let refuse = |v: &Value, extra: &[&str], field: &str| {
        std::fs::write(&bad, serde_json::to_string(v).unwrap()).unwrap();
        let out = process(&echoes, &bad, extra);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{field}: accepted");
        assert!(
            err.contains("bad.json") && err.contains(field),
            "{field}: {err}"
        );
    };
    // Another threshold than the processing's.
    refuse(&orig, &["--threshold", "0.7"], "`threshold`");
    // A missing field.
    let mut v = orig.clone();
    v.as_object_mut().unwrap().remove("v_f_mps");
    refuse(&v, &[], "`v_f_mps`");
    // Other beam offsets, another sample rate, another scenario.
    let mut v = orig.clone();
    v["a_m"] = serde_json::json!(3000.0);
    refuse(&v, &[], "`a_m`");
    let mut v = orig.clone();
    v["sample_rate_hz"] = serde_json::json!(5000.0);
    refuse(&v, &[], "`sample_rate_hz`");
    let mut v = orig.clone();
    v["scenario"] = serde_json::json!("iss");
    refuse(&v, &["--preset", "paper"], "`scenario`");
    // Crossing times of another pass (shifted by 1.5 s, within the record).
    let mut v = orig.clone();
    for k in 0..6 {
        v["times_s"][k] = serde_json::json!(num(&orig["times_s"][k]) + 1.5);
    }
    refuse(&v, &[], "`times_s[");
    // A wrong-length times array.
    let mut v = orig.clone();
    v["times_s"] = serde_json::json!([1.0, 2.0]);
    refuse(&v, &[], "`times_s`");
    // The original is accepted.
    let out = process(&echoes, &truth, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn montecarlo_json_has_finite_calibration_for_every_filter() {
    let out = output(&[
        "transit",
        "montecarlo",
        "--preset",
        "paper",
        "--passes",
        "4",
        "--seed",
        "9",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out.stdout);
    let filters = v["filters"].as_object().unwrap();
    assert_eq!(filters.len(), 6);
    for (name, f) in filters {
        let c = &f["calibration"];
        if name == "raw" {
            // The raw signal has no error model: a reason, and no z from a σ.
            assert!(
                f["uncalibrated"]
                    .as_str()
                    .unwrap()
                    .starts_with("uncalibrated"),
                "{f}"
            );
            for q in ["times", "v_f", "mu", "r"] {
                assert_eq!(num(&c[q]["n"]), 0.0, "raw {q}");
            }
            continue;
        }
        assert!(f.get("uncalibrated").is_none(), "{name}: {f}");
        for q in ["times", "v_f", "mu", "r"] {
            for s in ["rms", "mean"] {
                let x = num(&c[q][s]);
                assert!(x.is_finite(), "{name} {q} {s}: {x}");
            }
            assert!(num(&c[q]["n"]) > 0.0, "{name} {q}");
        }
        assert_eq!(num(&c["nees"]["dim"]), 3.0);
        let m = num(&c["nees"]["mean"]);
        assert!(m.is_finite() && m > 0.0, "{name}: {m}");
        let fr: Vec<f64> = ["within_1sigma", "within_2sigma", "within_3sigma"]
            .iter()
            .map(|k| num(&c["nees"][k]))
            .collect();
        assert!(fr.iter().all(|x| (0.0..=1.0).contains(x)), "{name}: {fr:?}");
        assert!(fr[0] <= fr[1] && fr[1] <= fr[2], "{name}: {fr:?}");
    }
    // The text summary has the calibration table.
    let out = output(&[
        "transit",
        "montecarlo",
        "--preset",
        "paper",
        "--passes",
        "2",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("calibration:") && text.contains("in 1/2/3 sigma"),
        "{text}"
    );
    assert!(text.contains("raw uncalibrated"), "{text}");
}

#[test]
fn raw_filter_says_uncalibrated_and_prints_no_sigma() {
    let dir = tmpdir("calib-raw");
    let truth = simulate(&dir, "5");
    let echoes = dir.join("echoes.csv");
    let mut args = vec![
        "transit",
        "process",
        echoes.to_str().unwrap(),
        "--a-m",
        "4000",
        "--b-m",
        "4000",
        "--filter",
        "raw",
        "--truth",
        truth.to_str().unwrap(),
    ];
    let text_out = output(&args);
    assert!(text_out.status.success());
    let text = String::from_utf8_lossy(&text_out.stdout);
    assert!(
        text.contains("t_A = ") && text.contains("(uncalibrated)"),
        "{text}"
    );
    assert!(!text.contains(" ± "), "a σ was printed: {text}");
    assert!(text.contains("z none (no σ)"), "{text}");
    args.push("--json");
    let out = output(&args);
    assert!(out.status.success());
    let v = last_json(&out.stdout);
    assert!(
        v["uncalibrated"].as_str().unwrap().contains("uncalibrated"),
        "{v}"
    );
    for key in ["sigma", "sigmas_t_s", "chi2", "timing_covariance_s2"] {
        assert!(v.get(key).is_none(), "{key} present: {v}");
    }
    assert!(
        v["z"]["v_f"].is_null() && v["z"]["times"][0].is_null(),
        "{v}"
    );
    // A calibrated filter has the σ fields and no reason.
    let pos = args.iter().position(|a| *a == "raw").unwrap();
    args[pos] = "narrow";
    let v = last_json(&output(&args).stdout);
    assert!(v.get("uncalibrated").is_none(), "{v}");
    assert_eq!(v["sigmas_t_s"].as_array().unwrap().len(), 6);
    assert_eq!(v["timing_covariance_s2"].as_array().unwrap().len(), 6);
    // The help says which filter is uncalibrated.
    let help = output(&["transit", "process", "--help"]);
    let h = String::from_utf8_lossy(&help.stdout);
    assert!(h.contains("`raw` is uncalibrated"), "{h}");
}
