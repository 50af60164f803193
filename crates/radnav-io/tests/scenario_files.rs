//! Good and bad scenario files (tests/scenarios/): every good file loads and converts to
//! descent parameters; every bad file fails with the error listed in
//! tests/scenarios/expected_errors.txt (file name, then the exact message).

use radnav_io::lander::scenario::Scenario;
use std::collections::BTreeMap;
use std::path::Path;

fn dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenarios"))
}

fn load(name: &str) -> Result<(), String> {
    let path = dir().join(name);
    let text = std::fs::read_to_string(&path).map_err(|e| e.to_string())?;
    let sc = Scenario::parse(&text, name).map_err(|e| e.to_string())?;
    sc.to_params(&text, name, dir())
        .map_err(|e| e.to_string())?;
    Ok(())
}

fn expected() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(dir().join("expected_errors.txt")).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (f, m) = l.split_once(" => ").expect("`file => message` lines");
            (f.trim().to_string(), m.trim().to_string())
        })
        .collect()
}

#[test]
fn good_files_load() {
    let mut n = 0;
    for e in std::fs::read_dir(dir()).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if name.starts_with("good_") && name.ends_with(".toml") {
            load(&name).unwrap_or_else(|e| panic!("{name}: {e}"));
            n += 1;
        }
    }
    assert!(n >= 3);
}

#[test]
fn bad_files_fail_with_their_expected_errors() {
    let exp = expected();
    let mut seen = 0;
    for e in std::fs::read_dir(dir()).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if !(name.starts_with("bad_") && name.ends_with(".toml")) {
            continue;
        }
        let want = exp
            .get(&name)
            .unwrap_or_else(|| panic!("{name} has no expected error"));
        let got = load(&name).expect_err(&name);
        assert_eq!(&got, want, "{name}");
        seen += 1;
    }
    assert_eq!(seen, exp.len(), "every expected error has its file");
}

/// Each library parameter that a scenario sets maps to a key of the scenario files: a
/// key that the good files and the presets hold, so that an error of the simulation's
/// own checks can point at its line.
#[test]
fn scenario_parameters_map_to_file_keys() {
    use radnav_io::lander::scenario::{locate_key, scenario_key};
    use radnav_lander::Param;
    let mut texts: Vec<String> = radnav_io::lander::presets::PRESETS
        .iter()
        .map(|p| p.text.to_string())
        .collect();
    for e in std::fs::read_dir(dir()).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if name.starts_with("good_") && name.ends_with(".toml") {
            texts.push(std::fs::read_to_string(dir().join(name)).unwrap());
        }
    }
    // The absolute range-noise model, which no good file uses.
    texts.push(texts[0].replace(
        "model = \"relative\"\nsigma_rel = 0.01",
        "model = \"absolute\"\nsigma_m = 1.0",
    ));
    // The parameters no scenario file sets: a resolver's or a study's constructor
    // arguments, and the trial's command-line options.
    let not_in_files = [
        Param::Ratios,
        Param::SigmaRel,
        Param::MinSigmaRange,
        Param::Sigmas,
        Param::Step,
        Param::Sigma1,
        Param::Sigma2,
        Param::Freqs,
        Param::Range,
        Param::Trials,
        Param::BandEdges,
        Param::Threads,
        Param::Shard,
    ];
    for p in Param::ALL.into_iter().filter(|p| !not_in_files.contains(p)) {
        let key = scenario_key(p);
        assert!(
            texts.iter().any(|t| locate_key(t, key).is_some()),
            "{p:?}: no file has the key {key}"
        );
    }
}
