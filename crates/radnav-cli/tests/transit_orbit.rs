//! CLI tests of orbit passes: `radnav transit simulate --scenario scenarios/transit-iss.toml`
//! then `radnav transit process` (SPEC B.5 orbit pass).

use serde_json::Value;

mod common;
use common::{last_json, radnav, repo, tmpdir};

#[test]
fn iss_scenario_simulates_and_processes_to_the_truth() {
    let dir = tmpdir("iss");
    let scen = repo().join("scenarios/transit-iss.toml");
    let out = radnav()
        .args(["transit", "simulate", "--scenario"])
        .arg(&scen)
        .args(["--seed", "11", "--json", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let truth: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap();
    let o = &truth["orbit"];
    assert_eq!(o["norad_id"], 25544);
    assert!(o["object_elevation_deg"].as_f64().unwrap() > 0.0);
    let sl = &o["straight_line"];
    for k in [
        "v_f_rel_err",
        "max_time_err_rel",
        "sagitta_rel",
        "e_t_spec_b4",
    ] {
        assert!(sl[k].as_f64().unwrap().is_finite(), "{k}");
    }
    let out = radnav()
        .args(["transit", "process"])
        .arg(dir.join("echoes.csv"))
        .args([
            "--a-m",
            "1700",
            "--b-m",
            "1700",
            "--threshold",
            "0.5",
            "--filter",
            "dual",
        ])
        .arg("--scenario")
        .arg(&scen)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out.stdout);
    let vf = v["v_f_mps"].as_f64().unwrap();
    let vt = truth["v_f_mps"].as_f64().unwrap();
    assert!((vf / vt - 1.0).abs() < 0.05, "V_f {vf} vs {vt}");
    let dmu = (v["mu_deg"].as_f64().unwrap() - truth["mu_deg"].as_f64().unwrap() + 180.0)
        .rem_euclid(360.0)
        - 180.0;
    assert!(dmu.abs() < 3.0, "mu off by {dmu} deg");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_element_file_is_named_with_its_line() {
    let dir = tmpdir("bad");
    let tle = std::fs::read_to_string(repo().join("scenarios/elements/iss-2008.tle")).unwrap();
    std::fs::create_dir_all(dir.join("elements")).unwrap();
    std::fs::write(
        dir.join("elements/iss-2008.tle"),
        tle.replace("15.72125391563537", "15.7212539156353x"),
    )
    .unwrap();
    let scen = std::fs::read_to_string(repo().join("scenarios/transit-iss.toml")).unwrap();
    std::fs::write(dir.join("s.toml"), scen).unwrap();
    let out = radnav()
        .args(["transit", "simulate", "--scenario"])
        .arg(dir.join("s.toml"))
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("iss-2008.tle: line 3"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn orbit_presets_run() {
    let dir = tmpdir("preset");
    for p in ["iss", "debris"] {
        let out = radnav()
            .args(["transit", "simulate", "--preset", p, "--json", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{p}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(last_json(&out.stdout)["scenario"], p);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A copy of `scenarios/transit-iss.toml` and its elements in a fresh directory, with
/// `edit` applied to the scenario and `tle` to the element file.
fn iss_copy(
    tag: &str,
    edit: impl Fn(&str) -> String,
    tle: impl Fn(&str) -> String,
) -> std::path::PathBuf {
    let dir = tmpdir(tag);
    std::fs::create_dir_all(dir.join("elements")).unwrap();
    let t = std::fs::read_to_string(repo().join("scenarios/elements/iss-2008.tle")).unwrap();
    std::fs::write(dir.join("elements/iss-2008.tle"), tle(&t)).unwrap();
    let scen = std::fs::read_to_string(repo().join("scenarios/transit-iss.toml")).unwrap();
    std::fs::write(dir.join("s.toml"), edit(&scen)).unwrap();
    dir
}

fn simulate(dir: &std::path::Path) -> std::process::Output {
    radnav()
        .args(["transit", "simulate", "--scenario"])
        .arg(dir.join("s.toml"))
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap()
}

#[test]
fn ut1_minus_utc_is_a_scenario_key_recorded_in_the_truth() {
    let with = |v: &'static str| {
        move |s: &str| {
            assert!(s.contains("ut1_minus_utc_s = 0.0"));
            s.replace("ut1_minus_utc_s = 0.0", &format!("ut1_minus_utc_s = {v}"))
        }
    };
    let same = |t: &str| t.to_string();
    let truth = |dir: &std::path::Path| -> Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/truth.json")).unwrap()).unwrap()
    };
    let a = iss_copy("ut1a", with("0"), same);
    let b = iss_copy("ut1b", with("-0.5"), same);
    for d in [&a, &b] {
        let out = simulate(d);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let (ta, tb) = (truth(&a), truth(&b));
    assert_eq!(ta["orbit"]["ut1_minus_utc_s"], 0.0);
    assert_eq!(tb["orbit"]["ut1_minus_utc_s"], -0.5);
    // The pass is the same object seen a little further west: its culmination is
    // reported, and the pointing instant moves by a fraction of a second.
    let p = &tb["orbit"]["pass"];
    assert!(p["culmination_elevation_deg"].as_f64().unwrap() >= 20.0);
    let dt_s = (tb["orbit"]["pointing_min"].as_f64().unwrap()
        - ta["orbit"]["pointing_min"].as_f64().unwrap())
        * 60.0;
    assert!(dt_s != 0.0 && dt_s.abs() < 1.0, "{dt_s} s");
    // Out of range: refused naming the key.
    let c = iss_copy("ut1c", with("2.0"), same);
    let out = simulate(&c);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("orbit.ut1_minus_utc_s") && err.contains("0.9"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    for d in [a, b, c] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn an_inclination_of_251_degrees_is_refused_naming_file_line_and_field() {
    let l2 = "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537";
    // Inclination 251.6416 with the line's checksum kept right (the digits' sum + 2).
    let bad = "2 25544 251.6416 247.4627 0006703 130.5360 325.0288 15.72125391563539";
    let d = iss_copy("incl", |s| s.to_string(), |t| t.replace(l2, bad));
    let out = simulate(&d);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("iss-2008.tle: line 3")
            && err.contains("inclination")
            && err.contains("251.6416")
            && err.contains("[0, 180]"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_molniya_pass_is_selected_by_its_culmination() {
    // MOLNIYA 2-14 from 50° N culminates at 65.5° but its least range is at its rise: with
    // `min_peak_elevation_deg = 30` the pass is found (a limit tested at the least range,
    // 0°, would skip it), and pointing at that least range is refused with the
    // reason rather than aimed at the horizon.
    let dir = tmpdir("molniya");
    std::fs::create_dir_all(dir.join("elements")).unwrap();
    std::fs::copy(
        repo().join("scenarios/elements/vallado-high.tle"),
        dir.join("elements/vallado-high.tle"),
    )
    .unwrap();
    let scen = std::fs::read_to_string(repo().join("scenarios/transit-iss.toml"))
        .unwrap()
        .replace(
            "elements_file = \"elements/iss-2008.tle\"",
            "elements_file = \"elements/vallado-high.tle\"\nobject = \"MOLNIYA 2-14\"",
        )
        .replace("search_start_min = 0.0", "search_start_min = 600.0")
        .replace("search_span_min = 1440.0", "search_span_min = 840.0")
        .replace(
            "min_peak_elevation_deg = 20.0",
            "min_peak_elevation_deg = 30.0",
        );
    std::fs::write(dir.join("s.toml"), scen).unwrap();
    let out = simulate(&dir);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("MOLNIYA 2-14") && err.contains("on the horizon") && err.contains("65.54"),
        "{err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("no pass culminates"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
