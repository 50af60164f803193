//! Transit scenario files (TOML; SPEC B.5–B.7): `[beams]`, `[pass]` or `[orbit]`,
//! `[signal]`, `[processing]`, read into radnav-transit's [`Scenario`].
//!
//! Unknown keys are errors; parse errors name the key and the line (from the `toml`
//! parser), and a value out of its domain ([`Scenario::validate`], which names the dotted
//! key) is reported with the file and the key's line.
//!
//! For an `[orbit]` the element file is read (relative to the scenario file, see
//! [`from_file`]), the pass found and the radio axis pointed when the scenario is loaded
//! ([`OrbitScenario::resolve`]); the scenario's `pass` then holds the tangent straight
//! track at the pointing time ([`PassSection::tangent`]).
//!
//! The file's keys are the fields of radnav-transit's parameter structs, declared here
//! field for field (serde's remote derive), so the compiler holds the two equal; the
//! defaults of optional keys are the file format's and live here.

use serde::Deserialize;
use std::path::Path;

use radnav_transit::scenario::{
    BeamsSection, OrbitScenario, OrbitSection, PassSection, PatternKind, PointingKind,
    ProcessingSection, Scenario, SignalSection,
};
use radnav_transit::signal_error::SignalError;
use radnav_transit::Param;

/// Reads an element file named as in the scenario: (text, name for errors), or a message.
pub type ElementReader<'a> = dyn Fn(&str) -> Result<(String, String), String> + 'a;

fn read_file(p: &Path) -> Result<(String, String), String> {
    std::fs::read_to_string(p)
        .map(|t| (t, p.display().to_string()))
        .map_err(|e| format!("cannot read {}: {e}", p.display()))
}

#[derive(Deserialize)]
#[serde(remote = "PatternKind", rename_all = "lowercase")]
enum PatternKindDef {
    Gaussian,
    Airy,
}

#[derive(Deserialize)]
#[serde(remote = "PointingKind", rename_all = "lowercase")]
enum PointingKindDef {
    Closest,
    Time,
    Elevation,
}

/// `[beams]`.
#[derive(Deserialize)]
#[serde(remote = "BeamsSection", deny_unknown_fields)]
struct BeamsDef {
    #[serde(default, with = "PatternKindDef")]
    pattern: PatternKind,
    theta_3db_deg: f64,
    a_m: f64,
    b_m: f64,
    #[serde(default)]
    transmit_theta_3db_deg: Option<f64>,
    #[serde(default, with = "PatternKindDef")]
    transmit_pattern: PatternKind,
}

/// `[pass]`: a straight picture-plane track.
#[derive(Deserialize)]
#[serde(remote = "PassSection", deny_unknown_fields)]
struct PassDef {
    slant_range_m: f64,
    #[serde(default)]
    radial_velocity_mps: f64,
    l_mps: f64,
    m_mps: f64,
    x0_m: f64,
    y0_m: f64,
    t_start_s: f64,
    t_end_s: f64,
    #[serde(default)]
    sigma_range_m: f64,
    #[serde(default)]
    sigma_radial_velocity_mps: f64,
}

fn one_day_min() -> f64 {
    1440.0
}
fn ten() -> f64 {
    10.0
}
fn one() -> f64 {
    1.0
}

/// `[orbit]`: a pass from a real orbit over a site (instead of `[pass]`).
#[derive(Deserialize)]
#[serde(remote = "OrbitSection", deny_unknown_fields)]
struct OrbitDef {
    elements_file: String,
    #[serde(default)]
    object: Option<String>,
    latitude_deg: f64,
    longitude_deg: f64,
    #[serde(default)]
    height_m: f64,
    #[serde(default, with = "PointingKindDef")]
    pointing: PointingKind,
    #[serde(default)]
    pointing_time_min: Option<f64>,
    #[serde(default)]
    pointing_elevation_deg: Option<f64>,
    #[serde(default)]
    search_start_min: f64,
    #[serde(default = "one_day_min")]
    search_span_min: f64,
    #[serde(default = "ten")]
    min_peak_elevation_deg: f64,
    #[serde(default)]
    ut1_minus_utc_s: f64,
    #[serde(default)]
    offset_x_m: f64,
    #[serde(default)]
    offset_y_m: f64,
    t_start_s: f64,
    t_end_s: f64,
    #[serde(default)]
    sigma_range_m: f64,
    #[serde(default)]
    sigma_radial_velocity_mps: f64,
}

/// `[signal]`.
#[derive(Deserialize)]
#[serde(remote = "SignalSection", deny_unknown_fields)]
struct SignalDef {
    snr: f64,
    sample_rate_hz: f64,
    #[serde(default = "one")]
    noise_sigma: f64,
}

/// `[processing]`.
#[derive(Deserialize)]
#[serde(remote = "ProcessingSection", deny_unknown_fields)]
struct ProcessingDef {
    threshold: f64,
    hysteresis_sigmas: f64,
    q_narrow: f64,
    q_wide: f64,
    alpha: f64,
    beta: f64,
    imm_switch_prob: f64,
}

#[derive(Deserialize)]
#[serde(transparent)]
struct PassFile(#[serde(with = "PassDef")] PassSection);

#[derive(Deserialize)]
#[serde(transparent)]
struct OrbitFile(#[serde(with = "OrbitDef")] OrbitSection);

/// The file layout: `[pass]` or `[orbit]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(default)]
    name: String,
    #[serde(with = "BeamsDef")]
    beams: BeamsSection,
    #[serde(default)]
    pass: Option<PassFile>,
    #[serde(default)]
    orbit: Option<OrbitFile>,
    #[serde(with = "SignalDef")]
    signal: SignalSection,
    #[serde(with = "ProcessingDef")]
    processing: ProcessingSection,
}

/// The 1-based line of the dotted key `path` (`pass.l_mps`) in a scenario's text.
fn line_of_key(text: &str, path: &str) -> Option<usize> {
    let mut table = String::new();
    for (i, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if l.starts_with('#') || l.is_empty() {
            continue;
        }
        if l.starts_with('[') {
            if let Some(end) = l.find(']') {
                table = l[1..end].trim().to_string();
            }
            continue;
        }
        if let Some(eq) = l.find('=') {
            let key = l[..eq].trim();
            if !table.is_empty() && format!("{table}.{key}") == path {
                return Some(i + 1);
            }
        }
    }
    None
}

/// The scenario file's key of a library parameter: the library's name
/// ([`Param::name`]), which is the file's section and key for every value a scenario
/// holds, except a site's coordinates, which the file gives in `[orbit]`. A parameter
/// that no file sets (a beam radius, a track point of the solution) keeps the library's
/// name.
pub fn scenario_key(param: Param) -> &'static str {
    match param {
        Param::SiteLatitude => Param::OrbitLatitude.name(),
        Param::SiteLongitude => Param::OrbitLongitude.name(),
        Param::SiteHeight => Param::OrbitHeight.name(),
        other => other.name(),
    }
}

/// A value error of a scenario file, with the file's name, the parameter's key
/// ([`scenario_key`]) and the key's line (keys derived from an `[orbit]` have no line).
fn locate(e: SignalError, text: &str, source_name: &str) -> SignalError {
    match e.invalid_parameter() {
        Some((param, reason)) => {
            let key = scenario_key(param);
            SignalError::Scenario {
                source_name: source_name.to_string(),
                message: match line_of_key(text, key) {
                    Some(n) => format!("line {n}: {key}: {reason}"),
                    None => format!("{key}: {reason}"),
                },
            }
        }
        None => e,
    }
}

/// Parse and check a scenario; `source_name` names it in errors. An `[orbit]`'s element
/// file is read relative to the current directory (see [`from_file`]).
pub fn from_toml(text: &str, source_name: &str) -> Result<Scenario, SignalError> {
    from_toml_with(text, source_name, &|p| read_file(Path::new(p)))
}

/// Read and check a scenario file; an `[orbit]`'s element file is relative to it.
pub fn from_file(path: &Path) -> Result<Scenario, SignalError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SignalError::Scenario {
        source_name: name.clone(),
        message: format!("cannot read: {e}"),
    })?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    from_toml_with(&text, &name, &|p| read_file(&dir.join(p)))
}

/// Parse and check a scenario, reading element files with `read` (path as written →
/// (text, name for errors), or a message).
pub fn from_toml_with(
    text: &str,
    source_name: &str,
    read: &ElementReader<'_>,
) -> Result<Scenario, SignalError> {
    let f: ScenarioFile = toml::from_str(text).map_err(|e| SignalError::Scenario {
        source_name: source_name.to_string(),
        message: e.to_string(),
    })?;
    let (pass, orbit) = match (f.pass, f.orbit) {
        (Some(PassFile(p)), None) => (p, None),
        (None, Some(OrbitFile(o))) => {
            let located = |e| locate(e, text, source_name);
            let pointing = OrbitScenario::check(&o).map_err(located)?;
            let (elements, file_name) =
                read(&o.elements_file).map_err(|e| SignalError::Scenario {
                    source_name: source_name.to_string(),
                    message: format!("orbit.elements_file {:?}: {e}", o.elements_file),
                })?;
            let (o, track) =
                OrbitScenario::resolve(o, pointing, &elements, &file_name, source_name)
                    .map_err(located)?;
            (PassSection::tangent(&o.section, &track)?, Some(o))
        }
        (Some(_), Some(_)) => {
            return Err(SignalError::Scenario {
                source_name: source_name.to_string(),
                message: "give either [pass] (a straight track) or [orbit], not both".into(),
            })
        }
        (None, None) => {
            return Err(SignalError::Scenario {
                source_name: source_name.to_string(),
                message: "missing [pass] (a straight track) or [orbit] (a real orbit)".into(),
            })
        }
    };
    let s = Scenario {
        name: f.name,
        beams: f.beams,
        pass,
        orbit,
        signal: f.signal,
        processing: f.processing,
    };
    s.validate().map_err(|e| locate(e, text, source_name))?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transit::presets::{preset, EMBEDDED_ELEMENTS, ISS_TOML, PAPER_TOML};

    #[test]
    fn paper_preset_parses_and_validates() {
        let s = preset("paper").unwrap();
        assert_eq!(s.name, "paper");
        assert!(s.echo_model().is_ok());
        assert!(preset("nope").is_err());
    }

    /// Every key that [`scenario_key`] gives for a parameter of the file's sections is a
    /// key of a preset file (the ISS preset has an `[orbit]`, the paper preset a `[pass]`).
    #[test]
    fn scenario_keys_are_keys_of_the_files() {
        let files = [ISS_TOML, PAPER_TOML];
        let sections = ["beams.", "pass.", "orbit.", "signal.", "processing."];
        let optional = [
            Param::TransmitBeamWidth,
            Param::PointingTime,
            Param::PointingElevation,
        ];
        let mut checked = 0;
        for p in Param::ALL {
            let key = scenario_key(p);
            if !sections.iter().any(|s| key.starts_with(s)) || optional.contains(&p) {
                continue;
            }
            assert!(
                files.iter().any(|t| line_of_key(t, key).is_some()),
                "{p:?}: no key {key} in the presets"
            );
            checked += 1;
        }
        assert!(checked >= 35, "{checked}");
    }

    /// A site error of an orbit scenario names the file's key, not the library's.
    #[test]
    fn a_site_parameter_is_named_by_its_orbit_key() {
        let e = radnav_transit::topocentric::Station::new(
            radnav_transit::topocentric::Site {
                latitude_deg: 95.0,
                longitude_deg: 0.0,
                height_m: 0.0,
            },
            0.0,
            45.0,
        )
        .unwrap_err();
        let e = locate(SignalError::from(e), ISS_TOML, "iss.toml").to_string();
        assert!(e.starts_with("scenario iss.toml: line "), "{e}");
        assert!(
            e.ends_with(": orbit.latitude_deg: 95 is outside [-90, 90]"),
            "{e}"
        );
    }

    #[test]
    fn errors_name_key_and_line() {
        let bad = PAPER_TOML.replacen("snr =", "snrr =", 1);
        let e = from_toml(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("snrr") && e.contains("line"), "{e}");
        let bad = PAPER_TOML.replacen("theta_3db_deg =", "theta_3db_deg = \"wide\" #", 1);
        let e = from_toml(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("line") && e.contains("x.toml"), "{e}");
        let mut s = preset("paper").unwrap();
        s.signal.snr = -1.0;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("signal.snr"), "{e}");
    }

    /// Absurd velocities and geometry, an inverted filter pair and an unbounded pass
    /// search are refused with the file, the key's line and the key.
    #[test]
    fn degenerate_values_are_refused_naming_the_key() {
        for (from, to, want) in [
            (
                "l_mps = 6000.0",
                "l_mps = 1e300",
                "line 24: pass.l_mps: must be below the speed of light",
            ),
            (
                "m_mps = 2000.0",
                "m_mps = 3e8",
                "line 25: pass.m_mps: must be below",
            ),
            (
                "radial_velocity_mps = 0.0",
                "radial_velocity_mps = -3e8",
                "line 23: pass.radial_velocity_mps: must be below",
            ),
            (
                "slant_range_m = 1.0e6",
                "slant_range_m = 1e300",
                "line 22: pass.slant_range_m: at most 1e9 m",
            ),
            (
                "y0_m = 1000.0",
                "y0_m = 1e300",
                "line 27: pass.y0_m: 1e300 m exceeds the slant range",
            ),
            (
                "\nq_narrow = 0.3",
                "\nq_narrow = 2000.0",
                "line 54: processing.q_narrow: must be below processing.q_wide",
            ),
            (
                "q_wide = 1000.0",
                "q_wide = 0.3",
                "processing.q_narrow: must be below processing.q_wide",
            ),
            (
                "q_wide = 1000.0",
                "q_wide = 1e300",
                "line 55: processing.q_wide: at most 1e12",
            ),
            ("snr = 14.0", "snr = 1e300", "signal.snr: at most 1e6"),
            (
                "noise_sigma = 1.0",
                "noise_sigma = 1e300",
                "signal.noise_sigma: must lie in",
            ),
            (
                "theta_3db_deg = 1.0",
                "theta_3db_deg = 1e300",
                "line 10: beams.theta_3db_deg: at most 90",
            ),
        ] {
            assert!(PAPER_TOML.contains(from), "{from}");
            let bad = PAPER_TOML.replacen(from, to, 1);
            let e = from_toml(&bad, "x.toml").expect_err(to).to_string();
            assert!(e.starts_with("scenario x.toml: "), "{e}");
            assert!(e.contains(want), "{to}: {e}");
        }
        let mut s = preset("paper").unwrap();
        (s.pass.l_mps, s.pass.m_mps) = (2.2e8, 2.2e8);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("pass.l_mps: the picture-plane speed"), "{e}");
        let tle = EMBEDDED_ELEMENTS[0].1;
        let ok = |_: &str| Ok((tle.to_string(), "iss.tle".to_string()));
        let bad = ISS_TOML.replace("search_span_min = 1440.0", "search_span_min = 1e300");
        let e = from_toml_with(&bad, "x.toml", &ok).unwrap_err().to_string();
        assert!(e.contains("orbit.search_span_min: at most 43200"), "{e}");
    }

    #[test]
    fn orbit_presets_resolve_and_derive_the_tangent_track() {
        for name in ["iss", "debris"] {
            let s = preset(name).unwrap();
            let o = s.orbit.as_ref().unwrap();
            assert!(o.pass.is_some(), "{name}");
            assert!(s.pass.l_mps.hypot(s.pass.m_mps) > 4000.0, "{name}");
            assert!(
                s.pass.slant_range_m > 3.0e5 && s.pass.slant_range_m < 1.0e6,
                "{name}"
            );
        }
        // From the file: the element file is relative to the scenario file.
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/transit-iss.toml");
        let f = from_file(&path).unwrap();
        assert_eq!(f, with_source_of(preset("iss").unwrap(), &f));
    }

    /// `s` with the element source names of `other` (paths differ).
    fn with_source_of(mut s: Scenario, other: &Scenario) -> Scenario {
        if let (Some(a), Some(b)) = (s.orbit.as_mut(), other.orbit.as_ref()) {
            a.elements.source = b.elements.source.clone();
        }
        s
    }

    #[test]
    fn orbit_scenario_errors_name_file_line_and_key() {
        let tle = EMBEDDED_ELEMENTS[0].1;
        let corrupt = tle.replace("15.72125391563537", "15.72125391563538");
        let read = |_: &str| Ok((corrupt.clone(), "iss-bad.tle".to_string()));
        let e = from_toml_with(ISS_TOML, "x.toml", &read)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.toml") && e.contains("iss-bad.tle: line 3") && e.contains("checksum"),
            "{e}"
        );
        let missing = |p: &str| Err(format!("cannot read {p}"));
        let e = from_toml_with(ISS_TOML, "x.toml", &missing)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("orbit.elements_file") && e.contains("iss-2008.tle"),
            "{e}"
        );
        let ok = |_: &str| Ok((tle.to_string(), "iss.tle".to_string()));
        let bad = ISS_TOML.replace("pointing = \"closest\"", "pointing = \"time\"");
        let e = from_toml_with(&bad, "x.toml", &ok).unwrap_err().to_string();
        assert!(e.contains("orbit.pointing"), "{e}");
        let bad = ISS_TOML.replace("latitude_deg = 50.0", "latitude_deg = 95.0");
        let e = from_toml_with(&bad, "x.toml", &ok).unwrap_err().to_string();
        assert!(e.contains("orbit.latitude_deg"), "{e}");
        let bad = ISS_TOML.replace(
            "min_peak_elevation_deg = 20.0",
            "min_peak_elevation_deg = 89.5",
        );
        let e = from_toml_with(&bad, "x.toml", &ok).unwrap_err().to_string();
        assert!(e.contains("no pass"), "{e}");
        let both = format!(
            "{PAPER_TOML}\n{}",
            &ISS_TOML[ISS_TOML.find("[orbit]").unwrap()..ISS_TOML.find("[signal]").unwrap()]
        );
        let e = from_toml_with(&both, "x.toml", &ok)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not both"), "{e}");
        let neither = PAPER_TOML.replace("[pass]", "[passs]");
        assert!(from_toml(&neither, "x.toml").is_err());
    }
}
