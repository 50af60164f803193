//! Calibration of the transit radar's reported σ over many passes: `transit montecarlo`
//! at the thresholds 0.5 and 0.7 and at the `paper` SNR (14) and four times it (56), 100
//! passes each, every filter.
//!
//! Each calibrated filter must have, for the pooled crossing times and for V_f, μ and R,
//! an RMS z = (estimate − truth)/σ in [0.7, 1.4] and a |mean z| of at most 0.35; `raw`
//! must say it is uncalibrated and report no z. The durations' mean relative error must
//! lie within 0.35 of their RMS (the bias removed). The seeds (7301–7304) are used by no
//! other test.
//!
//! **Probability of a spurious failure.** With exactly calibrated σ the mean of 100
//! independent z has a standard error of 0.10 (the σ are estimated from 50 replicas, which
//! widens z's law to a Student t and adds a few %), so |mean z| > 0.35 has a probability
//! of about 5e-4 per check; for the pooled times the six z of a pass share the common
//! threshold term, which leaves their mean's standard error near 0.1 too. The RMS z of
//! 100 values has a standard error of 0.075 for Gaussian z (about 0.1 with t's heavier
//! tails): below 0.7 is a 4σ (3σ) event, 3e-5 (1e-3) per check; above 1.4 is rarer. The
//! durations' mean of 300 relative errors against their RMS has a standard error below
//! 0.1, so exceeding 0.35 is a 3.5σ event. Over 80 mean checks, 80 RMS checks (5 filters
//! × 4 quantities × 4 settings) and 20 duration checks the union bound is about 4 % + 0.3
//! to 8 % + 0.5 %, i.e. 5 % to 12 %; the checks of one setting share its passes and move
//! together, so the independent chances are fewer and about 5 % is the likelier figure.
//! The fixed seeds make a given build pass or fail deterministically.
//!
//! Expensive (each pass is calibrated by 50 replicas per filter; `transit montecarlo` runs
//! its passes on all cores): about a minute on 2 cores with `cargo test --release`.

use serde_json::Value;
use std::path::Path;

mod common;
use common::{last_json, output, repo, tmpdir};

const CALIBRATED: [&str; 5] = ["narrow", "wide", "dual", "imm", "narrow-rts"];

fn scenario_with_snr(dir: &Path, snr: f64) -> String {
    let text = std::fs::read_to_string(repo().join("scenarios/transit-paper.toml")).unwrap();
    assert!(text.contains("snr = 14.0"), "the preset's SNR moved");
    let path = dir.join(format!("paper-snr{snr}.toml"));
    std::fs::write(
        &path,
        text.replace("snr = 14.0", &format!("snr = {snr:.1}")),
    )
    .unwrap();
    path.to_str().unwrap().to_string()
}

fn montecarlo(scenario: &str, threshold: &str, seed: &str) -> Value {
    let out = output(&[
        "transit",
        "montecarlo",
        "--scenario",
        scenario,
        "--passes",
        "100",
        "--seed",
        seed,
        "--threshold",
        threshold,
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    last_json(&out.stdout)
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn sigmas_cover_the_errors_at_two_thresholds_and_two_snrs() {
    let dir = tmpdir("calib-mc");
    let mut bad = Vec::new();
    let mut table = String::new();
    for (snr, threshold, seed) in [
        (14.0, "0.5", "7301"),
        (14.0, "0.7", "7302"),
        (56.0, "0.5", "7303"),
        (56.0, "0.7", "7304"),
    ] {
        let sc = scenario_with_snr(&dir, snr);
        let v = montecarlo(&sc, threshold, seed);
        let filters = &v["filters"];
        let raw = &filters["raw"];
        assert!(
            raw["uncalibrated"]
                .as_str()
                .is_some_and(|r| r.starts_with("uncalibrated")),
            "raw: {raw}"
        );
        for q in ["times", "v_f", "mu", "r"] {
            assert_eq!(num(&raw["calibration"][q]["n"]), 0.0, "raw {q}");
        }
        for f in CALIBRATED {
            let s = &filters[f];
            assert!(s.get("uncalibrated").is_none(), "{f}: {s}");
            assert_eq!(num(&s["failures"]), 0.0, "{f}: {}", s["first_failure"]);
            // The durations' bias is gone too: their mean relative error within 0.35 of
            // their RMS (which is at least their σ, so this is |mean| ≤ 0.35σ or tighter).
            let (dm, dr) = (
                num(&s["duration_rel_err_mean"]),
                num(&s["duration_rel_err_rms"]),
            );
            table.push_str(&format!(
                "SNR {snr} th {threshold} {f:>10} durations: mean/RMS {:+.2}\n",
                dm / dr
            ));
            if dm.abs() > 0.35 * dr {
                bad.push(format!(
                    "SNR {snr} threshold {threshold} {f} durations: mean {dm:+.5} against RMS {dr:.5}"
                ));
            }
            for q in ["times", "v_f", "mu", "r"] {
                let c = &s["calibration"][q];
                let n = num(&c["n"]);
                let rms = num(&c["rms"]);
                let mean = num(&c["mean"]);
                let want_n = if q == "times" { 600.0 } else { 100.0 };
                table.push_str(&format!(
                    "SNR {snr} th {threshold} {f:>10} {q:>5}: RMS z {rms:.2} mean z {mean:+.2} (n {n})\n"
                ));
                if n != want_n || !(0.7..=1.4).contains(&rms) || mean.abs() > 0.35 {
                    bad.push(format!(
                        "SNR {snr} threshold {threshold} {f} {q}: n {n}, RMS z {rms:.3}, mean z {mean:+.3}"
                    ));
                }
            }
        }
    }
    println!("{table}");
    assert!(
        bad.is_empty(),
        "uncalibrated σ:\n{}\n{table}",
        bad.join("\n")
    );
}
