//! CLI tests of `radnav transit analyze <study>` (SPEC B.4, B.7, B.8; issue 8). Small
//! budgets (--passes, --trials) keep them fast; the assertions are the ones that hold at
//! any budget.

use serde_json::Value;

mod common;
use common::output;

fn study(args: &[&str]) -> Value {
    let mut a = vec!["transit", "analyze"];
    a.extend_from_slice(args);
    a.push("--json");
    let out = output(&a);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = String::from_utf8_lossy(&out.stdout);
    let line = s.lines().last().unwrap_or("");
    let v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("not JSON ({e}): {s}"));
    assert_eq!(v["study"], args[0]);
    assert!(v["rows"].is_array());
    for k in ["seed_claim", "measured", "difference"] {
        assert!(v[k].as_str().is_some_and(|t| t.len() > 20), "{k}: {v}");
    }
    assert!(v["parameters"]["snr"].as_f64().is_some());
    v
}

fn rows(v: &Value) -> &Vec<Value> {
    v["rows"].as_array().unwrap()
}

fn f(r: &Value, k: &str) -> f64 {
    r[k].as_f64()
        .unwrap_or_else(|| panic!("{k} missing or not a number in {r}"))
}

#[test]
fn beamwidth_rows_match_the_formula_computed_here() {
    let v = study(&["beamwidth"]);
    let rs = rows(&v);
    assert!(rs.len() >= 20);
    for r in rs {
        let q = f(r, "beam_width_deg").to_radians();
        let t = (q / 2.0).tan();
        let want = (q / 2.0 - t) / t;
        let e = f(r, "e_t");
        assert!(e < 0.0, "{r}");
        assert!((e - want).abs() <= 1e-12 * want.abs(), "{r}: {want}");
        assert!((f(r, "e_t_measured") / want - 1.0).abs() < 1e-4, "{r}");
    }
    let two = rs
        .iter()
        .find(|r| f(r, "beam_width_deg") == 2.0)
        .expect("a row at 2 degrees");
    assert!((f(two, "e_t") + 1.0154e-4).abs() < 0.0001e-4, "{two}");
}

#[test]
fn sensitivity_grows_with_timing_error_and_doubling_helps() {
    let v = study(&["sensitivity", "--trials", "300", "--seed", "4"]);
    let rs = rows(&v);
    assert_eq!(rs.len(), 2 * 2 * 11);
    let sel = |sp: &str, m: &str| -> Vec<&Value> {
        rs.iter()
            .filter(|r| r["spacing"] == sp && r["method"] == m)
            .collect()
    };
    for sp in ["base", "doubled"] {
        for m in ["mc", "linear"] {
            let s = sel(sp, m);
            assert_eq!(s.len(), 11);
            for w in s.windows(2) {
                assert!(f(w[1], "timing_rel_err") > f(w[0], "timing_rel_err"));
                for k in ["v_f_rel_err", "mu_rel_err", "r_rel_err"] {
                    assert!(
                        f(w[1], k).is_finite() && f(w[1], k) > f(w[0], k),
                        "{sp} {m} {k}"
                    );
                }
            }
        }
        // Monte Carlo beside the first-order prediction (300 draws: ±4 % on an RMS).
        for (a, b) in sel(sp, "mc").iter().zip(sel(sp, "linear")).skip(1) {
            for k in ["v_f_rel_err", "mu_err_deg", "r_rel_err"] {
                assert!((f(a, k) / f(b, k) - 1.0).abs() < 0.2, "{sp} {k}: {a} {b}");
            }
        }
    }
    for (b, d) in sel("base", "mc").iter().zip(sel("doubled", "mc")).skip(1) {
        for k in ["v_f_rel_err", "mu_rel_err", "r_rel_err"] {
            assert!(f(d, k) < f(b, k), "{k}: doubled {d} base {b}");
        }
    }
}

#[test]
fn threshold_rows_have_the_fields_and_sane_values() {
    let v = study(&["threshold", "--passes", "2"]);
    let rs = rows(&v);
    assert_eq!(rs.len(), 16, "8 thresholds × 2 SNRs");
    for r in rs {
        for k in ["threshold", "snr", "r_true_m", "y0_true_m"] {
            assert!(f(r, k).is_finite(), "{k}: {r}");
        }
        assert_eq!(
            r["passes"].as_u64().unwrap() + r["failures"].as_u64().unwrap(),
            2
        );
        if r["passes"].as_u64().unwrap() > 0 {
            for k in ["v_f_rel_err", "y0_err_m", "y0_rel_err", "r_rel_err"] {
                let x = f(r, k);
                assert!(x.is_finite() && x >= 0.0, "{k}: {r}");
            }
            assert!(f(r, "v_f_rel_err") < 0.5, "{r}");
        }
    }
    // The beam radius at the threshold shrinks as the threshold rises.
    let snr0 = f(&rs[0], "snr");
    let radii: Vec<f64> = rs
        .iter()
        .filter(|r| f(r, "snr") == snr0)
        .map(|r| f(r, "r_true_m"))
        .collect();
    assert!(radii.windows(2).all(|w| w[1] < w[0]), "{radii:?}");
}

#[test]
fn filters_table_has_every_cell_and_the_seed_values() {
    let v = study(&["filters", "--passes", "2"]);
    let rs = rows(&v);
    assert_eq!(rs.len(), 20, "2 SNRs × 2 thresholds × 5 filters");
    let seed = [
        (0.1, "raw", 0.08),
        (0.1, "narrow", 0.04),
        (0.1, "wide", 0.05),
        (0.1, "dual", 0.0005),
        (0.7, "raw", 0.08),
        (0.7, "narrow", 0.02),
        (0.7, "wide", 0.005),
        (0.7, "dual", 0.0001),
    ];
    for r in rs {
        let th = f(r, "threshold");
        let name = r["filter"].as_str().unwrap();
        let want = seed
            .iter()
            .find(|(t, n, _)| *t == th && *n == name)
            .map(|s| s.2);
        assert_eq!(r["seed_value"].as_f64(), want, "{r}");
        assert!((f(r, "snr_db") - 20.0 * f(r, "snr").log10()).abs() < 1e-9);
        assert_eq!(
            r["passes"].as_u64().unwrap() + r["failures"].as_u64().unwrap(),
            2
        );
    }
    // At the higher SNR and threshold 0.7 every filter gives a track, and filtering
    // beats the raw signal (its peak reads high: durations ~9 % short).
    let hi = rs.iter().map(|r| f(r, "snr")).fold(0.0, f64::max);
    let cell = |name: &str| {
        rs.iter()
            .find(|r| f(r, "snr") == hi && f(r, "threshold") == 0.7 && r["filter"] == name)
            .map(|r| f(r, "duration_rel_err_rms"))
            .unwrap()
    };
    for k in ["narrow", "wide", "dual", "imm"] {
        assert!(
            cell(k) < cell("raw"),
            "{k}: {} vs raw {}",
            cell(k),
            cell("raw")
        );
    }
}

#[test]
fn interpolation_linear_beats_step_without_noise() {
    let v = study(&["interpolation", "--trials", "100"]);
    let rs = rows(&v);
    assert_eq!(rs.len(), 2 * 4 * 9);
    for r in rs.iter().filter(|r| r["case"] == "noise-free") {
        assert!(f(r, "duration_rel_err_rms").is_finite());
        if r["method"] == "linear" {
            let n = f(r, "samples_per_pulse");
            let step = rs
                .iter()
                .find(|s| {
                    s["case"] == "noise-free"
                        && s["method"] == "step"
                        && f(s, "samples_per_pulse") == n
                })
                .unwrap();
            assert!(
                f(r, "duration_rel_err_rms") < f(step, "duration_rel_err_rms"),
                "N {n}"
            );
        }
    }
    assert!(rs
        .iter()
        .filter(|r| r["case"] == "noisy")
        .all(|r| f(r, "snr") > 0.0));
}

#[test]
fn out_writes_the_figure_and_the_csv() {
    let dir = std::env::temp_dir().join(format!("radnav-tanalyze-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let out = output(&["transit", "analyze", "beamwidth", "--out", d]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("beam_width_de") && text.contains("seed:"),
        "{text}"
    );
    let svg = std::fs::read_to_string(dir.join("seed001_fig2_beamwidth.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("full beam width Q, degrees"));
    let csv = std::fs::read_to_string(dir.join("beamwidth.csv")).unwrap();
    assert!(csv.starts_with("beam_width_deg,e_t,"), "{csv}");
    assert_eq!(csv.lines().count(), 41);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unknown_study_and_bad_budget_are_errors() {
    let out = output(&["transit", "analyze", "nope", "--json"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    for s in [
        "nope",
        "sensitivity",
        "beamwidth",
        "threshold",
        "filters",
        "interpolation",
    ] {
        assert!(err.contains(s), "{s}: {err}");
    }
    let out = output(&["transit", "analyze", "threshold", "--passes", "0"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("passes"));
    let out = output(&["transit", "analyze", "beamwidth", "--preset", "nope"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("preset"));
}
