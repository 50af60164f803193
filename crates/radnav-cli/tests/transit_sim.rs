//! CLI tests of `radnav transit simulate | process | montecarlo` (SPEC B.5–B.7, issue 7).

use serde_json::Value;
use std::path::Path;

mod common;
use common::{last_json, output, tmpdir};

fn simulate(dir: &Path, seed: &str) -> Value {
    let truth = common::simulate_paper_pass(dir, seed);
    serde_json::from_str(&std::fs::read_to_string(truth).unwrap()).unwrap()
}

#[test]
fn simulate_writes_echoes_and_truth_deterministically() {
    let (d1, d2) = (tmpdir("a"), tmpdir("b"));
    let t1 = simulate(&d1, "3");
    let t2 = simulate(&d2, "3");
    let csv1 = std::fs::read_to_string(d1.join("echoes.csv")).unwrap();
    let csv2 = std::fs::read_to_string(d2.join("echoes.csv")).unwrap();
    assert_eq!(csv1, csv2);
    assert_eq!(t1, t2);
    assert!(csv1.starts_with("t_s,ch1,ch2,ch3\n"));
    assert_eq!(csv1.lines().count(), 4002); // header + 8 s at 500 Hz + 1
    for key in [
        "a_m",
        "b_m",
        "l_mps",
        "m_mps",
        "x0_m",
        "y0_m",
        "slant_range_m",
        "radial_velocity_mps",
        "measured_slant_range_m",
        "measured_radial_velocity_mps",
    ] {
        assert!(t1[key].is_number(), "{key} missing");
    }
    assert_eq!(t1["times_s"].as_array().unwrap().len(), 6);
    let d3 = tmpdir("c");
    simulate(&d3, "4");
    assert_ne!(
        csv1,
        std::fs::read_to_string(d3.join("echoes.csv")).unwrap()
    );
}

#[test]
fn process_dual_recovers_the_track() {
    let d = tmpdir("p");
    let truth = simulate(&d, "7");
    let csv = d.join("echoes.csv");
    let svg = d.join("plot.svg");
    let out = output(&[
        "transit",
        "process",
        csv.to_str().unwrap(),
        "--a-m",
        "4000",
        "--b-m",
        "4000",
        "--threshold",
        "0.5",
        "--filter",
        "dual",
        "--json",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out.stdout);
    let vf_true = truth["l_mps"]
        .as_f64()
        .unwrap()
        .hypot(truth["m_mps"].as_f64().unwrap());
    let vf = v["v_f_mps"].as_f64().unwrap();
    assert!((vf / vf_true - 1.0).abs() < 0.05, "V_f {vf} vs {vf_true}");
    let mu = v["mu_deg"].as_f64().unwrap();
    assert!(
        (mu - truth["mu_deg"].as_f64().unwrap()).abs() < 3.0,
        "mu {mu}"
    );
    for k in [
        "l_mps", "m_mps", "r_m", "t_a_s", "t_b_s", "t_c_s", "t_d_s", "t_e_s", "t_f_s",
    ] {
        assert!(v[k].is_number(), "{k}");
    }
    // The times are near the noise-free ones (within 5 % of a duration).
    let tt = truth["times_s"].as_array().unwrap();
    let dur = truth["durations_s"][0].as_f64().unwrap();
    for (k, t) in v["times_s"].as_array().unwrap().iter().enumerate() {
        let e = t.as_f64().unwrap() - tt[k].as_f64().unwrap();
        assert!(e.abs() < 0.05 * dur, "time {k} off by {e}");
    }
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<svg") && s.matches("<polyline").count() == 6);
    // The six crossings, in the palette's vermillion.
    let crossing = format!("stroke=\"{}\"", radnav_io::svg::palette::VERMILLION);
    assert_eq!(s.matches(crossing.as_str()).count(), 6);
}

#[test]
fn process_every_filter_and_text_output() {
    let d = tmpdir("f");
    simulate(&d, "9");
    let csv = d.join("echoes.csv");
    for f in ["raw", "narrow", "wide", "dual", "imm", "narrow-rts"] {
        let out = output(&[
            "transit",
            "process",
            csv.to_str().unwrap(),
            "--a-m",
            "4000",
            "--b-m",
            "4000",
            "--filter",
            f,
        ]);
        assert!(
            out.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(String::from_utf8_lossy(&out.stdout).contains("V_f ="));
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let d = tmpdir("bad");
    let f = d.join("bad.csv");
    std::fs::write(&f, "t,x\n0,1\n").unwrap();
    let out = output(&[
        "transit",
        "process",
        f.to_str().unwrap(),
        "--a-m",
        "1",
        "--b-m",
        "1",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 1"));
    std::fs::write(&f, "t_s,ch1,ch2,ch3\n0,1,1,1\n0.1,x,1,1\n0.2,1,1,1\n").unwrap();
    let out = output(&[
        "transit",
        "process",
        f.to_str().unwrap(),
        "--a-m",
        "1",
        "--b-m",
        "1",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 3"));
    let out = output(&[
        "transit",
        "simulate",
        "--preset",
        "nope",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown preset"));
    let sc = d.join("s.toml");
    std::fs::write(&sc, "name = 1\n").unwrap();
    let out = output(&["transit", "simulate", "--scenario", sc.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 1"));
}

#[test]
fn montecarlo_json_summary() {
    let out = output(&[
        "transit",
        "montecarlo",
        "--preset",
        "paper",
        "--passes",
        "3",
        "--seed",
        "5",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out.stdout);
    assert_eq!(v["passes"], 3);
    assert!(v["samples"].as_u64().unwrap() > 0 && v["wall_s"].as_f64().unwrap() > 0.0);
    for f in ["raw", "narrow", "wide", "dual", "imm"] {
        for k in ["duration_rel_err_rms", "v_f_rel_err_rms"] {
            let x = v["filters"][f][k].as_f64().unwrap_or(f64::NAN);
            assert!(x.is_finite() && x > 0.0, "{f}.{k} = {x}");
        }
    }
    assert!(v["filters"]["dual"]["switches"].as_u64().unwrap() > 0);
    // Filtering helps over the raw signal.
    let raw = v["filters"]["raw"]["duration_rel_err_rms"]
        .as_f64()
        .unwrap();
    let dual = v["filters"]["dual"]["duration_rel_err_rms"]
        .as_f64()
        .unwrap();
    assert!(dual < raw, "dual {dual} raw {raw}");
}

#[test]
fn montecarlo_progress_in_a_log_is_whole_lines_without_carriage_returns() {
    // stderr is a pipe here, as in a log: one whole line per second of work, never `\r`.
    let out = output(&[
        "transit",
        "montecarlo",
        "--preset",
        "paper",
        "--passes",
        "12",
        "--seed",
        "2",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains('\r'), "carriage return in a log: {err:?}");
    let wall = last_json(&out.stdout)["wall_s"].as_f64().unwrap();
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("radnav: transit montecarlo: "))
        .collect();
    if wall > 1.5 {
        assert!(
            !lines.is_empty(),
            "no progress line in {wall:.1} s: {err:?}"
        );
        assert!(
            lines.len() as f64 <= wall + 2.0,
            "{} lines in {wall:.1} s",
            lines.len()
        );
        assert!(
            lines.last().unwrap().contains("12/12 passes (100 %)"),
            "{err}"
        );
    }
}
