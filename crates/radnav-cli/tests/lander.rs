//! CLI tests of `radnav lander velocity` and `radnav lander normal` (SPEC section 6).

mod common;
use common::{json_lines, radnav};

fn beam_rates(v: [f64; 3], psi_deg: f64) -> Vec<f64> {
    let psi = psi_deg.to_radians();
    [135.0f64, 45.0, -45.0, -135.0]
        .iter()
        .map(|phi| {
            let phi = phi.to_radians();
            let u = [-psi.sin(), psi.cos() * phi.cos(), -psi.cos() * phi.sin()];
            -(v[0] * u[0] + v[1] * u[1] + v[2] * u[2])
        })
        .collect()
}

#[test]
fn help_lists_both_systems() {
    let out = radnav()
        .arg("--help")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8_lossy(&out);
    assert!(
        text.contains("lander") && text.contains("transit"),
        "{text}"
    );
}

#[test]
fn velocity_four_and_three_beams() {
    let v = [-2.0, 0.7, -0.3];
    let r = beam_rates(v, 60.0);
    let input = format!(
        "{}\n{}\n",
        serde_json::json!({"beam_range_rates_mps": r}),
        serde_json::json!({"beam_range_rates_mps": [r[0], r[1], null, r[3]]})
    );
    let out = radnav()
        .args(["lander", "velocity", "--psi-deg", "60"])
        .write_stdin(input)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let out = json_lines(&out);
    assert_eq!(out.len(), 2);
    for o in &out {
        let got: Vec<f64> = o["velocity_mps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        for (g, e) in got.iter().zip(v) {
            assert!((g - e).abs() < 1e-12, "{o}");
        }
    }
    assert!(out[0]["error_velocity_mps"].as_f64().unwrap().abs() < 1e-12);
    assert_eq!(out[1]["beams_used"], 3);
    // Three beams: no redundancy, so no error velocity.
    assert!(out[1]["error_velocity_mps"].is_null(), "{}", out[1]);
}

#[test]
fn bad_lines_get_error_objects_and_exit_code() {
    let r = beam_rates([-2.0, 0.0, 0.0], 70.0);
    let good = serde_json::json!({"beam_range_rates_mps": r}).to_string();
    let input = format!(
        "{good}\nnot json\n{{\"beam_range_rates_mps\": [1, 2]}}\n{{\"beam_range_rates_mps\": [1, null, null, 2]}}\n{good}\n"
    );
    let assert = radnav()
        .args(["lander", "velocity"])
        .write_stdin(input)
        .assert()
        .code(1);
    let out = json_lines(&assert.get_output().stdout);
    assert_eq!(out.len(), 5);
    assert!(out[0].get("velocity_mps").is_some());
    for (i, o) in out[1..4].iter().enumerate() {
        let msg = o["error"].as_str().unwrap();
        assert!(msg.starts_with(&format!("line {}", i + 2)), "{msg}");
    }
    assert!(out[3]["error"].as_str().unwrap().contains("2 valid beam"));
    assert!(out[4].get("velocity_mps").is_some());
}

#[test]
fn normal_both_methods_on_a_tilted_plane() {
    // Plane with normal n (toward +X) 900 m below; ranges D_i = -h/(n·u_i).
    let (txy, txz) = (0.12f64, -0.07f64);
    let n = {
        let v = [1.0, txy.tan(), txz.tan()];
        let s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / s, v[1] / s, v[2] / s]
    };
    let psi = 70f64.to_radians();
    let ranges: Vec<f64> = [135.0f64, 45.0, -45.0, -135.0]
        .iter()
        .map(|phi| {
            let phi = phi.to_radians();
            let u = [-psi.sin(), psi.cos() * phi.cos(), -psi.cos() * phi.sin()];
            -900.0 / (n[0] * u[0] + n[1] * u[1] + n[2] * u[2])
        })
        .collect();
    for method in ["seed", "lsq", "seed-literal"] {
        let out = radnav()
            .args(["lander", "normal", "--method", method])
            .write_stdin(format!("{}\n", serde_json::json!({"ranges_m": ranges})))
            .assert()
            .success()
            .get_output()
            .stdout
            .clone();
        let o = &json_lines(&out)[0];
        for (c, e) in o["normal"].as_array().unwrap().iter().zip(n) {
            assert!((c.as_f64().unwrap() - e).abs() < 1e-12, "{method}: {o}");
        }
        assert!((o["theta_xy_deg"].as_f64().unwrap() - txy.to_degrees()).abs() < 1e-10);
        assert!((o["theta_xz_deg"].as_f64().unwrap() - txz.to_degrees()).abs() < 1e-10);
        assert!((o["height_m"].as_f64().unwrap() - 900.0).abs() < 1e-9);
    }
}

#[test]
fn normal_rejects_non_positive_range() {
    let assert = radnav()
        .args(["lander", "normal", "--method", "lsq"])
        .write_stdin("{\"ranges_m\": [1000, -5, 1000, 1000]}\n")
        .assert()
        .code(1);
    let o = &json_lines(&assert.get_output().stdout)[0];
    assert!(o["error"].as_str().unwrap().contains("beam 2"), "{o}");
}

#[test]
fn custom_beam_set_and_usage_errors() {
    // Five beams given by angle; velocity recovered.
    let out = radnav()
        .args([
            "lander",
            "velocity",
            "--psi-deg=70,70,70,70,80",
            "--phi-deg=135,45,-45,-135,0",
        ])
        .write_stdin("{\"beam_range_rates_mps\": [0.5, 0.5, 0.5, 0.5, 0.5]}\n")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let o = &json_lines(&out)[0];
    assert_eq!(o["beams_used"], 5);
    // Mismatched counts are a usage error naming the flag.
    radnav()
        .args(["lander", "velocity", "--psi-deg=70,70", "--phi-deg=1,2,3"])
        .write_stdin("")
        .assert()
        .code(1)
        .stderr(predicates::str::contains("--psi-deg"));
    // Unknown method: clap usage error, exit 2.
    radnav()
        .args(["lander", "normal", "--method", "nope"])
        .assert()
        .code(2);
}
