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
