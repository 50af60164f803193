//! CLI tests of `radnav transit …` (SPEC section 6).

use assert_cmd::Command;
use serde_json::Value;

mod common;
use common::run_stdin;

/// Exact crossing times of a straight track through three circles of radius `r`
/// (centres (b, a), (b, −a), (−b, −a)), computed here independently of the library.
fn crossings(a: f64, b: f64, r: f64, p0: (f64, f64), v: (f64, f64)) -> Vec<f64> {
    let s = v.0 * v.0 + v.1 * v.1;
    let mut out = Vec::new();
    for (cx, cy) in [(b, a), (b, -a), (-b, -a)] {
        // |p0 + v t − c|² = r²  →  s t² + 2 (p0 − c)·v t + |p0 − c|² − r² = 0
        let (dx, dy) = (p0.0 - cx, p0.1 - cy);
        let bq = dx * v.0 + dy * v.1;
        let cq = dx * dx + dy * dy - r * r;
        let disc = (bq * bq - s * cq).sqrt();
        out.push((-bq - disc) / s);
        out.push((-bq + disc) / s);
    }
    out
}

fn num(v: &Value, k: &str) -> f64 {
    v[k].as_f64()
        .unwrap_or_else(|| panic!("field {k} missing in {v}"))
}

#[test]
fn solve_recovers_tracks_in_every_direction() {
    let (a, b, r) = (300.0, 400.0, 800.0);
    let mut input = String::new();
    let mut truth = Vec::new();
    for k in 0..16 {
        let mu = k as f64 * std::f64::consts::PI / 8.0; // includes exactly OX and OY
        let v = (1500.0 * mu.cos(), 1500.0 * mu.sin());
        let p0 = (30.0, -20.0);
        let t = crossings(a, b, r, p0, v);
        input += &serde_json::json!({"times_s": t}).to_string();
        input.push('\n');
        truth.push((mu, v, p0));
    }
    let (ok, lines) = run_stdin(
        &[
            "transit",
            "solve",
            "--a-m",
            "300",
            "--b-m",
            "400",
            "--x0-m=-50",
            "--y0-m=-10",
        ],
        &input,
    );
    assert!(ok);
    assert_eq!(lines.len(), truth.len());
    for (o, (mu, v, p0)) in lines.iter().zip(&truth) {
        assert!((num(o, "l_mps") - v.0).abs() < 1e-6 * 1500.0, "{o}");
        assert!((num(o, "m_mps") - v.1).abs() < 1e-6 * 1500.0, "{o}");
        assert!((num(o, "r_m") - r).abs() < 1e-6 * r, "{o}");
        assert!((num(o, "v_f_mps") - 1500.0).abs() < 1e-6 * 1500.0, "{o}");
        let dmu = (num(o, "mu_deg").to_radians() - mu).rem_euclid(2.0 * std::f64::consts::PI);
        assert!(dmu.min(2.0 * std::f64::consts::PI - dmu) < 1e-9, "{o}");
        // (x0, y0) on the true track, passed at t0.
        let (x0, y0, t0) = (num(o, "x0_m"), num(o, "y0_m"), num(o, "t0_s"));
        let (ex, ey) = (p0.0 + v.0 * t0 - x0, p0.1 + v.1 * t0 - y0);
        assert!(ex.hypot(ey) < 1e-6 * r, "{o}");
        match o["pair"].as_str().unwrap() {
            "1-2" => assert_eq!(x0, -50.0),
            "2-3" => assert_eq!(y0, -10.0),
            p => panic!("pair {p}"),
        }
    }
}

#[test]
fn solve_gamma_from_radial_velocity() {
    let t = crossings(300.0, 400.0, 800.0, (0.0, 0.0), (1000.0, 0.0));
    let line = serde_json::json!({"times_s": t, "radial_velocity_mps": -1000.0}).to_string();
    let (ok, lines) = run_stdin(&["transit", "solve", "--a-m", "300", "--b-m", "400"], &line);
    assert!(ok);
    assert!((num(&lines[0], "gamma_deg") - 45.0).abs() < 1e-9);
}

#[test]
fn solve_bad_lines_are_errors_not_panics() {
    let good =
        serde_json::json!({"times_s": crossings(300.0, 400.0, 800.0, (0.0, 0.0), (1000.0, 0.0))})
            .to_string();
    let mut stretched = crossings(300.0, 400.0, 800.0, (0.0, 50.0), (1000.0, 100.0));
    stretched[5] += 0.1;
    let input = [
        good.clone(),
        r#"{"times_s": [0, 1, 2]}"#.to_string(),
        r#"{"times_s": [0, 1, 2, 1.5, 0, 1]}"#.to_string(),
        serde_json::json!({"times_s": stretched}).to_string(),
        r#"{"times_s": [0, 1, 0, 1, 0, 1]}"#.to_string(),
        "not json".to_string(),
        good,
    ]
    .join("\n");
    let (ok, lines) = run_stdin(
        &["transit", "solve", "--a-m", "300", "--b-m", "400"],
        &input,
    );
    assert!(!ok);
    assert_eq!(lines.len(), 7);
    assert!(lines[0].get("error").is_none());
    let err = |i: usize| lines[i]["error"].as_str().unwrap_or("").to_string();
    assert!(err(1).contains("6 times"), "{}", err(1));
    assert!(err(2).contains("channel 2"), "{}", err(2));
    assert!(err(3).contains("channel 3"), "{}", err(3));
    assert!(err(4).contains("mid-time"), "{}", err(4));
    assert!(err(5).contains("invalid input"), "{}", err(5));
    assert!(lines[6].get("error").is_none());
}

#[test]
fn solve_rejects_bad_offsets() {
    let out = Command::cargo_bin("radnav")
        .unwrap()
        .args(["transit", "solve", "--a-m=-300", "--b-m", "400"])
        .write_stdin("")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("--a-m: must be positive and finite, got -300"),
        "{err}"
    );
}

#[test]
fn solve_names_the_station_flag_of_a_bad_site() {
    let out = Command::cargo_bin("radnav")
        .unwrap()
        .args([
            "transit",
            "solve",
            "--a-m",
            "300",
            "--b-m",
            "400",
            "--site-lat-deg",
            "95",
            "--site-lon-deg",
            "30",
            "--axis-az-deg",
            "0",
            "--axis-el-deg",
            "45",
        ])
        .write_stdin("")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("station: --site-lat-deg: 95 is outside [-90, 90]"),
        "{err}"
    );
}

#[test]
fn solve_with_sigma_adds_lsq_covariance_and_chi2() {
    let (a, b, r) = (300.0, 400.0, 800.0);
    let exact = crossings(a, b, r, (10.0, 40.0), (1200.0, -300.0));
    let mut bad = exact.clone();
    bad[5] += 50e-6; // channel 3 exit 50 σ late
    let input = format!(
        "{}\n{}\n",
        serde_json::json!({"times_s": exact}),
        serde_json::json!({"times_s": bad})
    );
    let (ok, lines) = run_stdin(
        &[
            "transit",
            "solve",
            "--a-m",
            "300",
            "--b-m",
            "400",
            "--sigma-t-s",
            "1e-6",
        ],
        &input,
    );
    assert!(ok, "{lines:?}");
    let good = &lines[0];
    let lsq = &good["lsq"];
    assert!((num(lsq, "l_mps") - 1200.0).abs() < 1e-6, "{lsq}");
    assert!((num(lsq, "r_m") - r).abs() < 1e-6, "{lsq}");
    assert!(num(lsq, "chi2") < 1e-9);
    assert_eq!(lsq["consistent"], Value::Bool(true));
    let cov = lsq["covariance"].as_array().unwrap();
    assert_eq!(cov.len(), 4);
    // Symmetric, positive diagonal, and consistent with the reported sigma of R.
    let c = |i: usize, j: usize| cov[i][j].as_f64().unwrap();
    assert!((c(0, 1) - c(1, 0)).abs() <= 1e-12 * c(0, 0).max(c(1, 1)));
    assert!((c(3, 3).sqrt() - num(&lsq["sigma"], "r_m")).abs() < 1e-12 * c(3, 3).sqrt().max(1.0));
    // The closed form ignores one duration, so its R error is not smaller.
    assert!(num(&good["sigma"], "r_m") >= num(&lsq["sigma"], "r_m") * (1.0 - 1e-9));
    let flagged = &lines[1]["lsq"];
    assert!(num(flagged, "chi2") > 100.0, "{flagged}");
    assert_eq!(flagged["consistent"], Value::Bool(false));
}

#[test]
fn solve_rejects_bad_sigma() {
    let t = crossings(300.0, 400.0, 800.0, (0.0, 0.0), (1000.0, 0.0));
    let line = serde_json::json!({"times_s": t, "sigmas_t_s": [1e-6, 1e-6, 0.0, 1e-6, 1e-6, 1e-6]})
        .to_string();
    let (ok, lines) = run_stdin(&["transit", "solve", "--a-m", "300", "--b-m", "400"], &line);
    assert!(!ok);
    assert!(
        lines[0]["error"].as_str().unwrap().contains("sigma"),
        "{}",
        lines[0]
    );
    let out = Command::cargo_bin("radnav")
        .unwrap()
        .args([
            "transit",
            "solve",
            "--a-m",
            "300",
            "--b-m",
            "400",
            "--sigma-t-s=-1",
        ])
        .write_stdin("")
        .output()
        .unwrap();
    assert!(!out.status.success());
}

#[test]
fn solve_with_station_gives_topocentric_state() {
    // Track through the picture-plane origin at t = 0: at epoch 0 the object is on the
    // radio axis, so its bearing is the axis and its range the slant range.
    let t = crossings(300.0, 400.0, 800.0, (0.0, 0.0), (1000.0, 500.0));
    let line =
        serde_json::json!({"times_s": t, "slant_range_m": 4.0e5, "radial_velocity_mps": 120.0,
                                  "epoch_s": 0.0, "sigma_range_m": 3.0})
        .to_string();
    let (ok, lines) = run_stdin(
        &[
            "transit",
            "solve",
            "--a-m",
            "300",
            "--b-m",
            "400",
            "--sigma-t-s",
            "1e-6",
            "--site-lat-deg=-33.9",
            "--site-lon-deg=18.4",
            "--site-height-m",
            "50",
            "--axis-az-deg",
            "210",
            "--axis-el-deg",
            "35",
        ],
        &line,
    );
    assert!(ok, "{lines:?}");
    let topo = &lines[0]["topocentric"];
    assert!((num(topo, "azimuth_deg") - 210.0).abs() < 1e-6, "{topo}");
    assert!((num(topo, "elevation_deg") - 35.0).abs() < 1e-6, "{topo}");
    assert!((num(topo, "range_m") - 4.0e5).abs() < 1e-6);
    let p: Vec<f64> = topo["position_enu_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 4.0e5).abs() < 1e-6);
    // |velocity| = √(V_f² + V_D²).
    let v: Vec<f64> = topo["velocity_enu_mps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    assert!((speed - (1000.0f64.hypot(500.0)).hypot(120.0)).abs() < 1e-6);
    // The range error dominates the along-axis position error: every ENU sigma is ≤ 3 m
    // plus the small timing part, and at least one is close to its share of 3 m.
    let sp: Vec<f64> = topo["sigma_position_enu_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let total = (sp[0] * sp[0] + sp[1] * sp[1] + sp[2] * sp[2]).sqrt();
    assert!((3.0..3.1).contains(&total), "{sp:?}");
}

#[test]
fn slant_range_without_station_is_an_error() {
    let t = crossings(300.0, 400.0, 800.0, (0.0, 0.0), (1000.0, 500.0));
    let line =
        serde_json::json!({"times_s": t, "slant_range_m": 4.0e5, "radial_velocity_mps": 1.0})
            .to_string();
    let (ok, lines) = run_stdin(&["transit", "solve", "--a-m", "300", "--b-m", "400"], &line);
    assert!(!ok);
    assert!(
        lines[0]["error"].as_str().unwrap().contains("station"),
        "{}",
        lines[0]
    );
}
