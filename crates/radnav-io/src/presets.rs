//! Built-in presets: the scenario files in `scenarios/` at the repository root, embedded.

/// A built-in scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Preset {
    /// Its name (`--preset NAME`).
    pub name: &'static str,
    /// The TOML text, an editable scenario file.
    pub text: &'static str,
}

/// All presets; the first is the default.
pub const PRESETS: [Preset; 2] = [
    Preset {
        name: "paper-2mps",
        text: include_str!("../../../scenarios/paper-2mps.toml"),
    },
    Preset {
        name: "paper-50mps",
        text: include_str!("../../../scenarios/paper-50mps.toml"),
    },
];

/// The default preset's name.
pub const DEFAULT_PRESET: &str = "paper-2mps";

/// The preset called `name`.
pub fn preset(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use std::path::Path;

    #[test]
    fn presets_parse_and_match_their_names() {
        for p in &PRESETS {
            let sc = Scenario::parse(p.text, p.name).unwrap();
            assert_eq!(sc.name, p.name);
            sc.to_params(p.text, p.name, Path::new(".")).unwrap();
        }
        assert!(preset("nope").is_none());
        assert_eq!(preset(DEFAULT_PRESET).unwrap().name, "paper-2mps");
    }
}
