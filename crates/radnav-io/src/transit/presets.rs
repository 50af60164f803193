//! The built-in transit presets: `scenarios/transit-*.toml` at the repository root and
//! the element files they name, embedded. The same values are radnav-transit's
//! constructors [`Scenario::paper`], [`Scenario::iss`] and [`Scenario::debris`]; the tests
//! below hold each file equal to its constructor.

use radnav_transit::scenario::Scenario;
use radnav_transit::signal_error::SignalError;

use super::scenario::from_toml_with;

/// The text of the preset `paper`.
pub const PAPER_TOML: &str = include_str!("../../../../scenarios/transit-paper.toml");
/// The text of the preset `iss` (an ISS pass over a site; SPEC B.5 orbit pass).
pub const ISS_TOML: &str = include_str!("../../../../scenarios/transit-iss.toml");
/// The text of the preset `debris` (a debris object rising through 30°).
pub const DEBRIS_TOML: &str = include_str!("../../../../scenarios/transit-debris.toml");

/// Element files embedded for the presets, by their path relative to `scenarios/`.
pub const EMBEDDED_ELEMENTS: [(&str, &str); 3] = [
    (
        "elements/iss-2008.tle",
        include_str!("../../../../scenarios/elements/iss-2008.tle"),
    ),
    (
        "elements/iss-2008.omm.json",
        include_str!("../../../../scenarios/elements/iss-2008.omm.json"),
    ),
    (
        "elements/vallado-leo.tle",
        include_str!("../../../../scenarios/elements/vallado-leo.tle"),
    ),
];

/// Names of the built-in presets.
pub const PRESETS: [&str; 3] = ["paper", "iss", "debris"];

/// A built-in preset by name, loaded from its embedded file (element files named
/// `scenarios/<path>` in errors and element sources).
pub fn preset(name: &str) -> Result<Scenario, SignalError> {
    let embedded = |p: &str| {
        EMBEDDED_ELEMENTS
            .iter()
            .find(|(k, _)| *k == p)
            .map(|(k, v)| (v.to_string(), format!("scenarios/{k}")))
            .ok_or_else(|| format!("no embedded element file {p:?}"))
    };
    match name {
        "paper" => from_toml_with(PAPER_TOML, "preset paper", &embedded),
        "iss" => from_toml_with(ISS_TOML, "preset iss", &embedded),
        "debris" => from_toml_with(DEBRIS_TOML, "preset debris", &embedded),
        _ => Err(SignalError::Scenario {
            source_name: name.to_string(),
            message: format!("unknown preset {name:?}; known: {}", PRESETS.join(", ")),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each preset file loads to exactly the value of its Rust constructor.
    #[test]
    fn preset_files_equal_the_constructors() {
        assert_eq!(preset("paper").unwrap(), Scenario::paper());
        assert_eq!(preset("iss").unwrap(), Scenario::iss().unwrap());
        assert_eq!(preset("debris").unwrap(), Scenario::debris().unwrap());
        let e = preset("nope").unwrap_err().to_string();
        assert!(
            e.contains("unknown preset \"nope\"; known: paper, iss, debris"),
            "{e}"
        );
    }
}
