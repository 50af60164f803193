//! Built-in presets: the scenario files in `scenarios/` at the repository root, embedded.
//! The same values are radnav-lander's constructors
//! [`DescentParams::paper_2mps`](radnav_lander::descent::DescentParams::paper_2mps) and
//! [`DescentParams::paper_50mps`](radnav_lander::descent::DescentParams::paper_50mps); the
//! tests below hold each file equal to its constructor.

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
        text: include_str!("../../../../scenarios/paper-2mps.toml"),
    },
    Preset {
        name: "paper-50mps",
        text: include_str!("../../../../scenarios/paper-50mps.toml"),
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
    use crate::lander::scenario::Scenario;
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

    /// Each preset file converts to exactly the value of its Rust constructor.
    #[test]
    fn preset_files_equal_the_constructors() {
        use radnav_lander::descent::DescentParams;
        for (name, want) in [
            ("paper-2mps", DescentParams::paper_2mps()),
            ("paper-50mps", DescentParams::paper_50mps()),
        ] {
            let p = preset(name).unwrap();
            let got = Scenario::parse(p.text, p.name)
                .unwrap()
                .to_params(p.text, p.name, Path::new("."))
                .unwrap();
            assert_eq!(got, want, "{name}");
        }
    }
}
