#![allow(clippy::needless_range_loop)]
use super::search::HORIZON_DEG;
use super::*;
use crate::topocentric::Site;
use proptest::prelude::*;

const ISS: &str = include_str!("../../../../scenarios/elements/iss-2008.tle");
const ISS_OMM: &str = include_str!("../../../../scenarios/elements/iss-2008.omm.json");
const VALLADO: &str = include_str!("../../../../scenarios/elements/vallado-leo.tle");
const ORACLE: &str = include_str!("../../../../scenarios/elements/oracle-python-sgp4.json");

fn set(text: &str, object: Option<&str>) -> ElementSet {
    select(parse_element_sets(text, "t.tle").unwrap(), object, "t.tle").unwrap()
}

#[test]
fn sgp4_matches_vallado_verification_output() {
    // Vallado's tcppver.out (via the sgp4 crate's tests/test_cases.toml): km, km/s.
    let cases = [
        (
            "DELTA 1 DEB",
            0.0,
            [3988.31022699, 5498.96657235, 0.90055879],
            [-3.290032738, 2.357652820, 6.496623475],
        ),
        (
            "DELTA 1 DEB",
            120.0,
            [-3935.69800083, 409.10980837, 5471.33577327],
            [-3.374784183, -6.635211043, -1.942056221],
        ),
        (
            "CBERS 2",
            0.0,
            [-2715.28237486, -6619.26436889, -0.01341443],
            [-1.008587273, 0.422782003, 7.385272942],
        ),
    ];
    for (name, t, r, v) in cases {
        let s = set(VALLADO, Some(name)).teme(t).unwrap();
        for k in 0..3 {
            assert!(
                (s.position_m[k] - r[k] * 1e3).abs() < 1e-3,
                "{name} {t} r{k}"
            );
            assert!(
                (s.velocity_mps[k] - v[k] * 1e3).abs() < 1e-6,
                "{name} {t} v{k}"
            );
        }
    }
}

#[test]
fn frames_match_the_python_oracle() {
    // tests/python/check_orbit_sgp4.py: pip sgp4 + its own GMST, ECEF and ENU formulas.
    let o: serde_json::Value = serde_json::from_str(ORACLE).unwrap();
    let site = Site {
        latitude_deg: o["site"]["latitude_deg"].as_f64().unwrap(),
        longitude_deg: o["site"]["longitude_deg"].as_f64().unwrap(),
        height_m: o["site"]["height_m"].as_f64().unwrap(),
    };
    let frame = SiteFrame::new(site).unwrap();
    let arr = |v: &serde_json::Value| -> [f64; 3] { [0, 1, 2].map(|i| v[i].as_f64().unwrap()) };
    let mut n = 0;
    for s in o["sets"].as_array().unwrap() {
        let text = if s["file"].as_str().unwrap().ends_with("iss-2008.tle") {
            ISS
        } else {
            VALLADO
        };
        let es = set(text, s["name"].as_str());
        for st in s["states"].as_array().unwrap() {
            let t = st["minutes"].as_f64().unwrap();
            let teme = es.teme(t).unwrap();
            let want = arr(&st["teme_position_km"]).map(|x| x * 1e3);
            for k in 0..3 {
                // Same algorithm, two implementations: sub-millimetre.
                assert!(
                    (teme.position_m[k] - want[k]).abs() < 1e-3,
                    "{} {t}",
                    es.name()
                );
            }
            // IAU-82 GMST reaches ~2e7 rad before the modulo: f64 leaves a few 1e-9
            // rad, i.e. a few cm at LEO radius, in either implementation.
            assert!((es.gmst_rad(t) - st["gmst_rad"].as_f64().unwrap()).abs() < 1e-8);
            let ecef = es.ecef(t).unwrap();
            let (wp, wv) = (arr(&st["ecef_position_m"]), arr(&st["ecef_velocity_mps"]));
            for k in 0..3 {
                assert!((ecef.position_m[k] - wp[k]).abs() < 0.1);
                assert!((ecef.velocity_mps[k] - wv[k]).abs() < 1e-4);
            }
            let enu = frame.enu(&ecef);
            let (wp, wv) = (arr(&st["enu_position_m"]), arr(&st["enu_velocity_mps"]));
            for k in 0..3 {
                assert!((enu.position_m[k] - wp[k]).abs() < 0.1);
                assert!((enu.velocity_mps[k] - wv[k]).abs() < 1e-4);
            }
            let (az, el, r) = look_angles(enu.position_m);
            // 0.1 m at up to 8000 km: < 1e-6 degree.
            assert!((el - st["elevation_deg"].as_f64().unwrap()).abs() < 1e-6);
            assert!((az - st["azimuth_deg"].as_f64().unwrap()).abs() < 1e-6);
            assert!((r - st["range_m"].as_f64().unwrap()).abs() < 0.1);
            n += 1;
        }
    }
    assert_eq!(n, 15);
}

#[test]
fn omm_and_tle_give_the_same_orbit() {
    let a = set(ISS, None);
    let b = set(ISS_OMM, None);
    assert_eq!(a.norad_id(), 25544);
    assert_eq!(b.name(), "ISS (ZARYA)");
    assert_eq!(a.epoch_utc(), "2008-09-20T12:25:40.104192Z");
    for t in [0.0, 90.0] {
        let (x, y) = (a.teme(t).unwrap(), b.teme(t).unwrap());
        for k in 0..3 {
            assert!((x.position_m[k] - y.position_m[k]).abs() < 1e-6);
        }
    }
}

#[test]
fn bad_element_sets_name_file_and_line() {
    // A wrong checksum on line 2 of the TLE (file line 3).
    let bad = ISS.replace("15.72125391563537", "15.72125391563538");
    let e = parse_element_sets(&bad, "iss.tle").unwrap_err().to_string();
    assert!(
        e.starts_with("iss.tle: line 3:") && e.contains("checksum"),
        "{e}"
    );
    let bad = ISS.replace(
        "1 25544U 98067A   08264.51782528",
        "1 25544U 98067A   08264.5178x528",
    );
    let e = parse_element_sets(&bad, "iss.tle").unwrap_err().to_string();
    assert!(e.starts_with("iss.tle: line 2:"), "{e}");
    let only1: String = ISS.lines().take(2).collect::<Vec<_>>().join("\n");
    let e = parse_element_sets(&only1, "a.tle").unwrap_err().to_string();
    assert!(e.contains("a.tle: line 2") && e.contains("line 2"), "{e}");
    let e = parse_element_sets("# nothing\n\n", "e.tle")
        .unwrap_err()
        .to_string();
    assert!(e.contains("e.tle") && e.contains("no element set"), "{e}");
    let e = parse_element_sets("[{\"OBJECT_NAME\": 3}]", "o.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("o.json") && e.contains("OMM record 1"), "{e}");
    let e = parse_element_sets("[{\n\"OBJECT_NAME\": }]", "o.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("o.json: line 2"), "{e}");
    let sets = parse_element_sets(VALLADO, "v.tle").unwrap();
    let e = select(sets.clone(), None, "v.tle").unwrap_err().to_string();
    assert!(e.contains("DELTA 1 DEB") && e.contains("object"), "{e}");
    assert_eq!(
        select(sets.clone(), Some("28057"), "v.tle").unwrap().name(),
        "CBERS 2"
    );
    assert!(select(sets, Some("hubble"), "v.tle").is_err());
}

/// `line` with its checksum (column 69) recomputed: the digits' sum plus one per
/// minus sign, modulo 10.
fn with_checksum(line: &str) -> String {
    let body = &line[..68];
    let sum: u32 = body
        .chars()
        .map(|c| c.to_digit(10).unwrap_or(u32::from(c == '-')))
        .sum();
    format!("{body}{}", sum % 10)
}

#[test]
fn out_of_range_elements_are_refused_naming_line_and_field() {
    let l2 = "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537";
    let cases = [
        (
            "  51.6416",
            " 251.6416",
            "inclination (line 2, columns 9-16) 251.6416",
        ),
        (
            "247.4627",
            "360.0000",
            "right ascension of the ascending node",
        ),
        (
            "130.5360",
            "365.0000",
            "argument of perigee (line 2, columns 35-42) 365",
        ),
        (
            "325.0288",
            "400.0000",
            "mean anomaly (line 2, columns 44-51) 400",
        ),
        (
            "15.72125391",
            "00.00000000",
            "mean motion (line 2, columns 53-63) 0",
        ),
    ];
    for (from, to, want) in cases {
        let bad = with_checksum(&l2.replacen(from, to, 1));
        assert_eq!(bad.len(), 69, "{bad}");
        let text = ISS.replace(l2, &bad);
        let e = parse_element_sets(&text, "iss.tle")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("iss.tle: line 3: "), "{e}");
        assert!(e.contains(want) && e.contains("is outside"), "{e}");
    }
    // Negative ones, which the fixed-width fields also hold.
    let bad = with_checksum(&l2.replacen("  51.6416", " -51.6416", 1));
    let e = parse_element_sets(&ISS.replace(l2, &bad), "iss.tle")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 3") && e.contains("inclination") && e.contains("[0, 180]"),
        "{e}"
    );
    // A wrong checksum on line 1 too (the sgp4 parser's check).
    let bad = ISS.replace("0  2927", "0  2928");
    let e = parse_element_sets(&bad, "iss.tle").unwrap_err().to_string();
    assert!(
        e.starts_with("iss.tle: line 2:") && e.contains("checksum"),
        "{e}"
    );
    // OMM: the line of the keyword.
    for (from, to, line, key) in [
        (
            "\"INCLINATION\": 51.6416",
            "\"INCLINATION\": 251.6",
            7,
            "INCLINATION 251.6",
        ),
        (
            "\"ECCENTRICITY\": 0.0006703",
            "\"ECCENTRICITY\": 1.2",
            6,
            "ECCENTRICITY 1.2",
        ),
        (
            "\"MEAN_MOTION\": 15.72125391",
            "\"MEAN_MOTION\": -15.7",
            5,
            "MEAN_MOTION -15.7",
        ),
        (
            "\"RA_OF_ASC_NODE\": 247.4627",
            "\"RA_OF_ASC_NODE\": \"-1\"",
            8,
            "RA_OF_ASC_NODE -1",
        ),
    ] {
        let text = ISS_OMM.replace(from, to);
        assert_ne!(text, ISS_OMM);
        let e = parse_element_sets(&text, "iss.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!("iss.json: line {line}: OMM record 1: {key}")),
            "{e}"
        );
    }
    // The second record of an array is named as such, at its own line.
    let one = ISS_OMM.trim().trim_start_matches('[').trim_end_matches(']');
    let two = format!("[{one},\n{}]", one.replace("51.6416", "190.0"));
    let e = parse_element_sets(&two, "two.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("two.json: line 26: OMM record 2: INCLINATION 190"),
        "{e}"
    );
    // XML and KVN OMMs are named as such.
    for text in ["<?xml version=\"1.0\"?>\n<omm/>", "CCSDS_OMM_VERS = 2.0\n"] {
        let e = parse_element_sets(text, "x.omm").unwrap_err().to_string();
        assert!(e.contains("x.omm") && e.contains("XML or KVN"), "{e}");
    }
    // In range at the edges.
    let edge = with_checksum(&l2.replacen("  51.6416", " 180.0000", 1));
    assert!(parse_element_sets(&ISS.replace(l2, &edge), "iss.tle").is_ok());
}

#[test]
fn ut1_minus_utc_turns_the_object_by_the_earth_rotation_angle() {
    // A DUT1 error ε turns the object's ECEF position about the axis by ω⊕·ε: the
    // site-relative position moves by ω⊕·ε·ρ, ρ the object's distance from the axis.
    let w = EARTH_ROTATION_RAD_S;
    for (name, lat, lon, t, eps, at_least_m) in [
        // Near apogee (the pass's culmination, 939.45 min, ρ = 22 000 km): 314 m at
        // the DUT1 of its epoch, 0.196 s.
        ("MOLNIYA 2-14", 50.0, 30.5, 939.45, 0.196, 300.0),
        // Geosynchronous at the largest |DUT1|: 2.8 km, not "~0.5 km".
        ("NORAD 24208", -33.9, 151.2, 1072.1, 0.9, 2700.0),
    ] {
        let a = observer(HIGH, name, lat, lon);
        let b = Observer {
            set: a.set.clone().with_ut1_minus_utc(eps).unwrap(),
            frame: a.frame.clone(),
        };
        let (pa, pb) = (a.enu(t).unwrap().position_m, b.enu(t).unwrap().position_m);
        let moved = norm([0, 1, 2].map(|i| pb[i] - pa[i]));
        let e = a.set.ecef(t).unwrap().position_m;
        let want = w * eps * e[0].hypot(e[1]);
        assert!(
            (moved / want - 1.0).abs() < 1e-4,
            "{name}: {moved} vs {want}"
        );
        assert!(moved > at_least_m, "{name}: {moved} m");
        // Exactly the pass seen from the site moved east by ω⊕·ε in longitude.
        let east = Observer {
            set: a.set.clone(),
            frame: SiteFrame::new(Site {
                latitude_deg: lat,
                longitude_deg: lon + (w * eps).to_degrees(),
                height_m: 0.0,
            })
            .unwrap(),
        };
        for dt in [-30.0, 0.0, 30.0] {
            let (pb, pe) = (
                b.enu(t + dt).unwrap().position_m,
                east.enu(t + dt).unwrap().position_m,
            );
            let d = norm([0, 1, 2].map(|i| pb[i] - pe[i]));
            assert!(d < 1e-2, "{name} {dt}: {d} m");
        }
    }
    // Zero leaves the sidereal time of UT1 = UTC; outside ±0.9 s, or not finite, refused.
    let s = set(ISS, None);
    let z = s.clone().with_ut1_minus_utc(0.0).unwrap();
    assert_eq!(z.gmst_rad(123.4).to_bits(), s.gmst_rad(123.4).to_bits());
    for bad in [0.95, -1.0, f64::NAN, f64::INFINITY] {
        let e = s.clone().with_ut1_minus_utc(bad).unwrap_err().to_string();
        assert!(e.contains("ut1_minus_utc_s") && e.contains("0.9"), "{e}");
    }
}

#[test]
fn pass_selection_matches_skyfield() {
    // tests/python/check_orbit_sgp4.py --write-passes: skyfield's `find_events` and
    // its own altitude and distance (TEME -> ITRS -> a WGS84 topocentre), refined;
    // the same UT1 - UTC given to both.
    const SKYFIELD: &str =
        include_str!("../../../../scenarios/elements/oracle-skyfield-passes.json");
    let o: serde_json::Value = serde_json::from_str(SKYFIELD).unwrap();
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let mut n = 0;
    for c in o["cases"].as_array().unwrap() {
        let file = c["file"].as_str().unwrap();
        let text = match file.rsplit('/').next().unwrap() {
            "iss-2008.tle" => ISS,
            "vallado-leo.tle" => VALLADO,
            "vallado-high.tle" => HIGH,
            other => panic!("{other}"),
        };
        let sky = &c["skyfield"];
        let es = set(text, c["object"].as_str())
            .with_ut1_minus_utc(f(&sky["ut1_minus_utc_s"]))
            .unwrap();
        let name = es.name();
        let obs = Observer {
            set: es,
            frame: SiteFrame::new(Site {
                latitude_deg: f(&c["site"]["latitude_deg"]),
                longitude_deg: f(&c["site"]["longitude_deg"]),
                height_m: f(&c["site"]["height_m"]),
            })
            .unwrap(),
        };
        let p = obs
            .find_pass(&PassSearch {
                start_min: f(&c["search_start_min"]),
                span_min: f(&c["search_span_min"]),
                min_peak_elevation_deg: f(&c["min_peak_elevation_deg"]),
            })
            .unwrap();
        let d_el = p.culmination_elevation_deg - f(&sky["culmination_elevation_deg"]);
        let d_tc = (p.culmination_min - f(&sky["culmination_min"])) * 60.0;
        let d_fe = (p.culmination_min - f(&sky["find_events"]["culmination_min"])) * 60.0;
        let d_rise = (p.rise_min - f(&sky["rise_min"])) * 60.0;
        let d_set = (p.set_min - f(&sky["set_min"])) * 60.0;
        let curv = f(&sky["elevation_second_derivative_degps2"]).abs();
        let why = format!("{name} ({}): {p:?}", c["why"]);
        // The two chains agree to ~1e-10° (measured 4e-10°); two maximisers of
        // functions that agree to δ = 1e-9° may differ by √(2δ/|ë|) in time: 0.3 ms
        // on a LEO pass, 0.1 s on the flat top of a Molniya apogee (measured 0.02 s).
        assert!(d_el.abs() < 1e-8, "culmination elevation {d_el} deg: {why}");
        let tol_tc = (2.0 * 1e-9 / curv).sqrt().max(1e-4);
        assert!(
            d_tc.abs() < tol_tc,
            "culmination {d_tc} s (tol {tol_tc}): {why}"
        );
        // find_events itself stops at half a second.
        assert!(d_fe.abs() < 0.5, "find_events culmination {d_fe} s: {why}");
        // Rise and set are steep: 2e-5 s measured.
        assert!(
            d_rise.abs() < 1e-4 && d_set.abs() < 1e-4,
            "rise {d_rise} s, set {d_set} s: {why}"
        );
        match sky["closest"].as_object() {
            Some(cl) => {
                let d_t = (p.closest_min - f(&cl["closest_min"])) * 60.0;
                let d_r = p.closest_range_m - f(&cl["closest_range_m"]);
                // Ranges agree to ~1e-5 m, the noise δ of either: √(2δ/r̈) in time
                // (0.6 ms in LEO, 0.06 s at the 5 mm/s² of an inclined GEO orbit).
                let rdd = f(&cl["range_second_derivative_mps2"]);
                let tol_t = (2.0 * 1e-5 / rdd).sqrt().max(1e-4);
                assert!(d_t.abs() < tol_t, "closest {d_t} s (tol {tol_t}): {why}");
                assert!(d_r.abs() < 1e-3, "least range {d_r} m: {why}");
            }
            // The least range at the rise or set, on the horizon.
            None => assert!(p.closest_elevation_deg.abs() < HORIZON_DEG, "{why}"),
        }
        n += 1;
    }
    assert_eq!(n, 10);
}

#[test]
fn a_pass_search_longer_than_a_year_is_refused() {
    let obs = observer(ISS, "ISS (ZARYA)", 50.0, 30.5);
    for (span, min) in [(1e9, 20.0), (f64::INFINITY, 20.0), (1440.0, f64::NAN)] {
        let e = obs
            .find_pass(&PassSearch {
                start_min: 0.0,
                span_min: span,
                min_peak_elevation_deg: min,
            })
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("invalid "), "{e}");
    }
    let e = obs
        .find_pass(&PassSearch {
            start_min: 0.0,
            span_min: 1e9,
            min_peak_elevation_deg: 20.0,
        })
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("search_span_min") && e.contains("one year"),
        "{e}"
    );
}

#[test]
fn site_enu_matches_the_textbook_rotation() {
    // ENU = R(lat, lon)·(r − r_site), r_site from the WGS84 ellipsoid formula.
    let site = Site {
        latitude_deg: -33.9,
        longitude_deg: 151.2,
        height_m: 40.0,
    };
    let f = SiteFrame::new(site).unwrap();
    let (lat, lon) = (
        site.latitude_deg.to_radians(),
        site.longitude_deg.to_radians(),
    );
    let a = 6_378_137.0;
    let fl = 1.0 / 298.257_223_563;
    let e2 = fl * (2.0 - fl);
    let nn = a / (1.0 - e2 * lat.sin().powi(2)).sqrt();
    let rs = [
        (nn + site.height_m) * lat.cos() * lon.cos(),
        (nn + site.height_m) * lat.cos() * lon.sin(),
        (nn * (1.0 - e2) + site.height_m) * lat.sin(),
    ];
    let p = [-4.0e6, 3.0e6, -4.5e6];
    let d = [0, 1, 2].map(|i| p[i] - rs[i]);
    let want = [
        -lon.sin() * d[0] + lon.cos() * d[1],
        -lat.sin() * lon.cos() * d[0] - lat.sin() * lon.sin() * d[1] + lat.cos() * d[2],
        lat.cos() * lon.cos() * d[0] + lat.cos() * lon.sin() * d[1] + lat.sin() * d[2],
    ];
    let got = f.enu(&StateVector {
        position_m: p,
        velocity_mps: [0.0; 3],
    });
    for k in 0..3 {
        assert!((got.position_m[k] - want[k]).abs() < 1e-6, "{k}");
    }
    assert!(SiteFrame::new(Site {
        latitude_deg: 91.0,
        ..site
    })
    .is_err());
}

proptest! {
    #[test]
    fn teme_ecef_round_trip(
        x in -8e6..8e6f64, y in -8e6..8e6f64, z in -8e6..8e6f64,
        vx in -8e3..8e3f64, vy in -8e3..8e3f64, vz in -8e3..8e3f64,
        th in 0.0..std::f64::consts::TAU,
    ) {
        let s = StateVector { position_m: [x, y, z], velocity_mps: [vx, vy, vz] };
        let e = teme_to_ecef(s, th);
        let b = ecef_to_teme(e, th);
        for k in 0..3 {
            prop_assert!((b.position_m[k] - s.position_m[k]).abs() < 1e-8);
            prop_assert!((b.velocity_mps[k] - s.velocity_mps[k]).abs() < 1e-11);
        }
        // A rotation keeps |r|; the z components are unchanged.
        let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        prop_assert!((n(e.position_m) - n(s.position_m)).abs() < 1e-8);
        prop_assert_eq!(e.position_m[2], z);
    }
}

#[test]
fn pass_over_the_site_points_above_the_horizon() {
    let site = Site {
        latitude_deg: 50.0,
        longitude_deg: 30.5,
        height_m: 180.0,
    };
    let search = PassSearch {
        start_min: 0.0,
        span_min: 1440.0,
        min_peak_elevation_deg: 20.0,
    };
    let tr = OrbitTrack::new(set(ISS, None), site, Pointing::Closest, &search, [0.0, 0.0]).unwrap();
    let p = tr.pass.unwrap();
    // The python scan (15 s steps) finds this pass's closest sample at 360.00 min, 57.4°.
    assert!((p.closest_min - 360.0).abs() < 0.25, "{p:?}");
    assert!((p.closest_elevation_deg - 57.4).abs() < 0.5, "{p:?}");
    assert!(p.rise_min < p.closest_min && p.closest_min < p.set_min);
    let s = tr.enu(0.0).unwrap();
    let (_, el, r) = look_angles(s.position_m);
    assert!(el > 0.0 && (el - p.closest_elevation_deg).abs() < 1e-9);
    // On the axis at t = 0, and at closest approach the range's own rate vanishes
    // (its central difference over ±0.1 s; SGP4's velocity, not quite the derivative
    // of its position, leaves a few mm/s of range rate there).
    let a = tr.antenna(0.0).unwrap();
    assert!(a.position_m[0].abs() < 1e-6 && a.position_m[1].abs() < 1e-6);
    assert!((a.position_m[2] - r).abs() < 1e-6);
    let range = |t: f64| norm(tr.enu(t).unwrap().position_m);
    let rate = (range(0.1) - range(-0.1)) / 0.2;
    assert!(rate.abs() < 1e-3, "{rate} m/s");
    assert!(a.velocity_mps[2].abs() < 1e-2, "{:?}", a.velocity_mps);
    // Rising through 30°: elevation 30° there, range decreasing.
    let tr = OrbitTrack::new(
        set(ISS, None),
        site,
        Pointing::Elevation {
            elevation_deg: 30.0,
        },
        &search,
        [0.0, 0.0],
    )
    .unwrap();
    let (_, el, _) = look_angles(tr.enu(0.0).unwrap().position_m);
    assert!((el - 30.0).abs() < 1e-9);
    assert!(tr.antenna(0.0).unwrap().velocity_mps[2] < -1000.0);
    // An offset axis: the object at (X0, Y0) in the picture plane at t = 0.
    let tr = OrbitTrack::new(
        set(ISS, None),
        site,
        Pointing::Closest,
        &search,
        [1500.0, -700.0],
    )
    .unwrap();
    let a = tr.antenna(0.0).unwrap();
    assert!((a.position_m[0] - 1500.0).abs() < 1e-6 && (a.position_m[1] + 700.0).abs() < 1e-6);
    // Below the horizon / no pass high enough: errors.
    assert!(OrbitTrack::new(
        set(ISS, None),
        site,
        Pointing::Time { minutes: 0.0 },
        &search,
        [0.0; 2]
    )
    .is_err());
    let high = PassSearch {
        min_peak_elevation_deg: 89.0,
        ..search
    };
    let e = OrbitTrack::new(set(ISS, None), site, Pointing::Closest, &high, [0.0; 2]).unwrap_err();
    assert!(e.to_string().contains("no pass"), "{e}");
}

const HIGH: &str = include_str!("../../../../scenarios/elements/vallado-high.tle");

fn observer(text: &str, object: &str, latitude_deg: f64, longitude_deg: f64) -> Observer {
    Observer {
        set: set(text, Some(object)),
        frame: SiteFrame::new(Site {
            latitude_deg,
            longitude_deg,
            height_m: 0.0,
        })
        .unwrap(),
    }
}

/// The least-range instant found independently: a least-squares cubic through the
/// range (from SGP4 positions only) sampled every 10 ms over ±`w_s` around `t_min`,
/// and the root of its derivative nearest `t_min` (minutes).
fn least_range_by_fit(obs: &Observer, t_min: f64, w_s: f64) -> f64 {
    let n = 401;
    let mut ata = [[0.0f64; 4]; 4];
    let mut atb = [0.0f64; 4];
    for i in 0..n {
        let u = -w_s + 2.0 * w_s * i as f64 / (n - 1) as f64;
        let r = obs.range(t_min + u / 60.0).unwrap();
        let row = [1.0, u, u * u, u * u * u];
        for a in 0..4 {
            for b in 0..4 {
                ata[a][b] += row[a] * row[b];
            }
            atb[a] += row[a] * r;
        }
    }
    for c in 0..4 {
        for r in c + 1..4 {
            let f = ata[r][c] / ata[c][c];
            for k in 0..4 {
                ata[r][k] -= f * ata[c][k];
            }
            atb[r] -= f * atb[c];
        }
    }
    let mut x = [0.0; 4];
    for c in (0..4).rev() {
        let s: f64 = (c + 1..4).map(|k| ata[c][k] * x[k]).sum();
        x[c] = (atb[c] - s) / ata[c][c];
    }
    // x1 + 2·x2·u + 3·x3·u² = 0.
    let (a, b, c) = (3.0 * x[3], 2.0 * x[2], x[1]);
    let d = (b * b - 4.0 * a * c).sqrt();
    let u = [(-b + d) / (2.0 * a), (-b - d) / (2.0 * a), -c / b]
        .into_iter()
        .filter(|u| u.is_finite())
        .fold(
            f64::INFINITY,
            |m: f64, u| if u.abs() < m.abs() { u } else { m },
        );
    t_min + u / 60.0
}

#[test]
fn a_molniya_pass_culminating_above_the_limit_is_found() {
    // MOLNIYA 2-14 from 50° N, 30.5° E: the pass from 713.4 to 1360.3 min climbs to
    // 65.5° near apogee (python skyfield `find_events`: culmination 939.4 min, 65.5°),
    // but its least range is at the rise, on the horizon. The elevation limit is a
    // limit on the culmination.
    let obs = observer(HIGH, "MOLNIYA 2-14", 50.0, 30.5);
    let search = PassSearch {
        start_min: 600.0,
        span_min: 840.0,
        min_peak_elevation_deg: 30.0,
    };
    let p = obs
        .find_pass(&search)
        .expect("the pass culminating at 65.5 deg");
    assert!((p.rise_min - 713.38).abs() < 0.01, "{p:?}");
    assert!((p.set_min - 1360.3).abs() < 0.05, "{p:?}");
    assert!((p.culmination_min - 939.4).abs() < 0.1, "{p:?}");
    assert!((p.culmination_elevation_deg - 65.5).abs() < 0.05, "{p:?}");
    assert!(p.closest_elevation_deg < HORIZON_DEG, "{p:?}");
    assert_is_the_greatest_elevation(&obs, &p);
    // Pointing at the closest approach of that pass would look at the horizon: refused
    // with the reason; pointing at a rising elevation finds it on the way up to the
    // culmination.
    let e = OrbitTrack::new(
        obs.set.clone(),
        obs.frame.site(),
        Pointing::Closest,
        &search,
        [0.0; 2],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("on the horizon") && e.contains("65.5"), "{e}");
    let tr = OrbitTrack::new(
        obs.set.clone(),
        obs.frame.site(),
        Pointing::Elevation {
            elevation_deg: 60.0,
        },
        &search,
        [0.0; 2],
    )
    .unwrap();
    assert!(tr.pointing_min > p.rise_min && tr.pointing_min < p.culmination_min);
    assert!((obs.elevation(tr.pointing_min).unwrap() - 60.0).abs() < 1e-9);
}

/// The culmination is the greatest elevation of the pass: no instant of a 1 s scan
/// of the whole pass is higher, and the elevation falls on both sides of it.
fn assert_is_the_greatest_elevation(obs: &Observer, p: &PassWindow) {
    let el = |t: f64| obs.elevation(t).unwrap();
    let top = p.culmination_elevation_deg;
    assert!((el(p.culmination_min) - top).abs() < 1e-12, "{p:?}");
    let n = ((p.set_min - p.rise_min) * 60.0) as usize;
    for i in 0..=n {
        let t = p.rise_min + i as f64 / 60.0;
        assert!(el(t) <= top + 1e-9, "{t}: {} above {top}", el(t));
    }
    for dt_s in [0.01, 1.0, 10.0] {
        for t in [
            p.culmination_min - dt_s / 60.0,
            p.culmination_min + dt_s / 60.0,
        ] {
            if t > p.rise_min && t < p.set_min {
                assert!(el(t) < top + 1e-10, "{t}");
            }
        }
    }
}

#[test]
fn the_culmination_is_the_higher_of_two_peaks() {
    // MOLNIYA 1-36 from 50° N, 30.5° E: one pass (713.0 to 1369.6 min) with two
    // maxima (skyfield `find_events`: 68.0° at 874.1 min, 64.7° at 1213.8 min).
    let obs = observer(HIGH, "MOLNIYA 1-36", 50.0, 30.5);
    let search = PassSearch {
        start_min: 600.0,
        span_min: 840.0,
        min_peak_elevation_deg: 66.0,
    };
    let p = obs.find_pass(&search).unwrap();
    assert!((p.culmination_min - 874.1).abs() < 0.1, "{p:?}");
    assert!((p.culmination_elevation_deg - 68.0).abs() < 0.05, "{p:?}");
    assert_is_the_greatest_elevation(&obs, &p);
    // A LEO pass: culmination and closest approach within a second of each other.
    let obs = observer(ISS, "ISS (ZARYA)", 50.0, 30.5);
    let p = obs
        .find_pass(&PassSearch {
            start_min: 0.0,
            span_min: 1440.0,
            min_peak_elevation_deg: 20.0,
        })
        .unwrap();
    assert!(
        (p.culmination_min - p.closest_min).abs() * 60.0 < 1.0,
        "{p:?}"
    );
    assert!(p.culmination_elevation_deg >= p.closest_elevation_deg);
    assert_is_the_greatest_elevation(&obs, &p);
}

#[test]
fn closest_approach_is_the_least_range_of_the_positions() {
    // (file, set, site, search start): eccentric passes, where SGP4's velocity is not
    // the derivative of its position to the precision a range rate near zero needs,
    // and LEO ones.
    let cases = [
        (HIGH, "MOLNIYA 1-83", 0.0, 60.0, 680.0),
        (HIGH, "MOLNIYA 2-14", 40.0, -75.0, 600.0),
        (HIGH, "MOLNIYA 1-83", 60.0, 90.0, 700.0),
        (HIGH, "MOLNIYA 2-14", -30.0, -70.0, 580.0),
        (HIGH, "MOLNIYA 1-36", -30.0, -70.0, 600.0),
        (ISS, "ISS (ZARYA)", 50.0, 30.5, 300.0),
        (VALLADO, "DELTA 1 DEB", 40.0, -75.0, 1200.0),
    ];
    for (text, name, lat, lon, start) in cases {
        let obs = observer(text, name, lat, lon);
        let search = PassSearch {
            start_min: start,
            span_min: 1440.0 - start,
            min_peak_elevation_deg: 0.0,
        };
        let p = obs.find_pass(&search).unwrap();
        assert!(p.closest_min > p.rise_min + 0.1 && p.closest_min < p.set_min - 0.1);
        let want = least_range_by_fit(&obs, p.closest_min, 2.0);
        let err_s = (p.closest_min - want) * 60.0;
        // Found to ~1 µs (the fit agrees to 5e-6 s); r·v = 0 with SGP4's velocity is
        // 0.02–0.16 s off on these passes.
        assert!(
            err_s.abs() < 1e-4,
            "{name} ({lat}, {lon}): {err_s} s from the least range"
        );
    }
}

#[test]
fn a_checksum_column_that_is_not_a_digit_is_an_error_naming_the_line() {
    // Found by the `elements` fuzz target: the sgp4 crate computes `byte − b'0'` on
    // column 69 and overflows (a panic wherever overflow checks are on).
    let mut lines: Vec<String> = ISS.lines().map(str::to_string).collect();
    for (line, c) in [(2usize, '('), (2, '"'), (1, '/')] {
        let mut bad = lines.clone();
        bad[line].replace_range(68..69, &c.to_string());
        let text = bad.join("\n");
        let e = parse_element_sets(&text, "t.tle").unwrap_err().to_string();
        assert!(
            e.contains(&format!("t.tle: line {}:", line + 1)) && e.contains("checksum"),
            "{e}"
        );
    }
    lines.truncate(3);
    parse_element_sets(&lines.join("\n"), "t.tle").unwrap();
}
