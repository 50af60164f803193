//! CLI tests of the Cramér–Rao bound in `transit montecarlo`: the bound and each filter's
//! efficiency (RMS error over the bound) in the JSON and the text output.

use serde_json::Value;

mod common;
use common::{last_json, output};

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn montecarlo_reports_the_bound_and_each_filters_efficiency() {
    let args = [
        "transit",
        "montecarlo",
        "--preset",
        "paper",
        "--passes",
        "2",
        "--seed",
        "17",
    ];
    let mut json_args = args.to_vec();
    json_args.push("--json");
    let out = output(&json_args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out.stdout);
    let b = &v["crb"];
    for k in [
        "times_sigma_rms_s",
        "sigma_v_f_mps",
        "sigma_mu_deg",
        "sigma_r_m",
    ] {
        let x = num(&b[k]);
        assert!(x.is_finite() && x > 0.0, "{k}: {x}");
    }
    assert_eq!(b["times_sigma_s"].as_array().unwrap().len(), 6);
    assert_eq!(num(&b["threshold"]), 0.5);
    for (name, f) in v["filters"].as_object().unwrap() {
        let e = &f["efficiency"];
        assert_eq!(num(&e["n"]), 2.0, "{name}");
        for q in ["times", "v_f", "mu", "r"] {
            let x = num(&e[q]);
            assert!(x.is_finite() && x > 0.0, "{name} {q}: {x}");
        }
    }
    // The bound follows the threshold.
    let mut th = json_args.clone();
    th.extend(["--threshold", "0.7"]);
    let out = output(&th);
    assert!(out.status.success());
    let w = last_json(&out.stdout);
    assert_eq!(num(&w["crb"]["threshold"]), 0.7);
    assert_ne!(w["crb"]["times_sigma_s"], v["crb"]["times_sigma_s"]);
    // Text: the bound and an efficiency row per filter.
    let out = output(&args);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Cramer-Rao bound"), "{text}");
    let eff = text.split("efficiency:").nth(1).expect(&text);
    for f in ["raw", "narrow", "wide", "dual", "imm", "narrow-rts"] {
        assert!(
            eff.lines()
                .any(|l| l.trim_start().starts_with(&format!("{f} "))),
            "{f}: {eff}"
        );
    }
}

#[test]
fn analyze_error_plots_draw_the_bound() {
    let dir = std::env::temp_dir().join(format!("radnav-tcrb-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    for (study, files, label) in [
        (
            "threshold",
            &["seed001_fig3_threshold.svg"][..],
            "V_f Cramér–Rao bound, SNR 14",
        ),
        (
            "filters",
            &["filters.svg", "filters-snr-low.svg"][..],
            "duration Cramér–Rao bound, SNR",
        ),
    ] {
        let out = output(&["transit", "analyze", study, "--passes", "1", "--out", d]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        if study == "filters" {
            // The study's text gives the bound and each filter's RMS over it.
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(
                text.contains("Cramér–Rao bound") && text.contains("RMS over it: "),
                "{text}"
            );
        }
        for f in files {
            let svg = std::fs::read_to_string(dir.join(f)).unwrap();
            assert!(svg.contains(label), "{f} has no {label:?}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
