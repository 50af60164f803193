//! Property checks for radnav's file parsers, one function per fuzz target
//! (docs/FUZZING.md). Each takes arbitrary bytes, runs the parser in-process and panics
//! when a property fails; a parser's own panic is a finding too. The properties: no
//! panic, no hang (the runner's per-input time limit), errors carry a message, and an
//! `Ok` result is valid — every number finite, the shapes the consumers index consistent,
//! and a value written back out parses to the same value.
//!
//! The scenario, OMM and partial-result targets are also structure-aware: an input that
//! starts with [`EDIT`] is a list of edits to one of the seed files (see `apply_edits`),
//! so that coverage guidance explores the values behind a valid syntax and not only the
//! syntax. Plain inputs are parsed as they are.
//!
//! The libFuzzer binaries in `fuzz_targets/` and the `replay` binary call these.

use std::path::Path;

/// A fuzz target: arbitrary bytes in, a panic when a property fails.
pub type Target = fn(&[u8]);

/// The targets by name, as the runner and `replay` know them.
pub const TARGETS: &[(&str, Target)] = &[
    ("lander_scenario", lander_scenario),
    ("transit_scenario", transit_scenario),
    ("heightmap", heightmap),
    ("elements", elements),
    ("echoes", echoes),
    ("partial", partial),
];

/// The target called `name`.
pub fn target(name: &str) -> Option<Target> {
    TARGETS.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
}

/// The first byte of a structure-aware input: not valid UTF-8 at the start of a text, so
/// never a file the CLI could read.
pub const EDIT: u8 = 0xEE;

/// Values an edit writes into a template.
fn edit_value(k: u8) -> serde_json::Value {
    use serde_json::json;
    match k % 24 {
        0 => json!(0),
        1 => json!(1),
        2 => json!(-1),
        3 => json!(u64::MAX),
        4 => json!(i64::MIN),
        5 => json!(1e308),
        6 => json!(-1e308),
        7 => json!(5e-324),
        8 => json!(1e-300),
        9 => json!(0.5),
        10 => json!(""),
        11 => json!("x"),
        12 => json!(null),
        13 => json!(true),
        14 => json!([]),
        15 => json!({}),
        16 => json!([0]),
        17 => json!(9_007_199_254_740_993u64),
        18 => json!(1e20),
        19 => json!(-0.0),
        20 => json!(2),
        21 => json!(1e9),
        22 => json!(-1e-9),
        _ => json!(100_000),
    }
}

/// A variant of a number: ±1, ×10, ÷10, negated, ×1e300, nudged by one ulp.
fn nudge(v: &serde_json::Value, k: u8) -> serde_json::Value {
    use serde_json::json;
    if let Some(i) = v.as_u64() {
        return match k % 4 {
            0 => json!(i.wrapping_add(1)),
            1 => json!(i.wrapping_sub(1)),
            2 => json!(i.wrapping_mul(10)),
            _ => json!(i / 10),
        };
    }
    let x = v.as_f64().unwrap_or(0.0);
    let y = match k % 7 {
        0 => x + 1.0,
        1 => x - 1.0,
        2 => x * 10.0,
        3 => x / 10.0,
        4 => -x,
        5 => x * 1e300,
        _ => f64::from_bits(x.to_bits().wrapping_add(1)),
    };
    if y.is_finite() {
        json!(y)
    } else {
        json!(x)
    }
}

/// JSON pointers of every node of `v` (containers and leaves), in document order.
fn pointers(v: &serde_json::Value, at: String, out: &mut Vec<(String, bool)>) {
    let escape = |k: &str| k.replace('~', "~0").replace('/', "~1");
    match v {
        serde_json::Value::Object(o) => {
            out.push((at.clone(), false));
            for (k, x) in o {
                pointers(x, format!("{at}/{}", escape(k)), out);
            }
        }
        serde_json::Value::Array(a) => {
            out.push((at.clone(), false));
            for (i, x) in a.iter().enumerate() {
                pointers(x, format!("{at}/{i}"), out);
            }
        }
        _ => out.push((at, true)),
    }
}

/// Apply edits (3 bytes each: kind, node, value) to a template: replace a leaf by an
/// edge value, nudge a number, remove a node, copy one leaf onto another, add an unknown
/// key. The mutation engine's byte changes become changes of a valid file's values, so
/// the checks behind the syntax are reached as often as the syntax itself.
fn apply_edits(v: &mut serde_json::Value, ops: &[u8]) {
    // At most 16 edits: each recomputes the node list, and more would only slow the run.
    for op in ops.chunks_exact(3).take(16) {
        let (kind, node, val) = (op[0], op[1] as usize, op[2]);
        let mut nodes = Vec::new();
        pointers(v, String::new(), &mut nodes);
        let leaves: Vec<&String> = nodes.iter().filter(|n| n.1).map(|n| &n.0).collect();
        if leaves.is_empty() {
            return;
        }
        let leaf = leaves[node % leaves.len()].clone();
        match kind % 5 {
            0 => {
                if let Some(x) = v.pointer_mut(&leaf) {
                    *x = edit_value(val);
                }
            }
            1 => {
                if let Some(x) = v.pointer_mut(&leaf) {
                    *x = nudge(x, val);
                }
            }
            2 => {
                let (p, _) = &nodes[node % nodes.len()];
                if let Some((parent, key)) = p.rsplit_once('/') {
                    let key = key.replace("~1", "/").replace("~0", "~");
                    match v.pointer_mut(parent) {
                        Some(serde_json::Value::Object(o)) => {
                            o.remove(&key);
                        }
                        Some(serde_json::Value::Array(a)) => {
                            if let Ok(i) = key.parse::<usize>() {
                                if i < a.len() {
                                    a.remove(i);
                                }
                            }
                        }
                        _ => {}
                    }
                }
            }
            3 => {
                let from = leaves[val as usize % leaves.len()].clone();
                if let Some(x) = v.pointer(&from).cloned() {
                    if let Some(y) = v.pointer_mut(&leaf) {
                        *y = x;
                    }
                }
            }
            _ => {
                let (p, _) = &nodes[node % nodes.len()];
                if let Some(serde_json::Value::Object(o)) = v.pointer_mut(p) {
                    o.insert(format!("unknown_{val}"), edit_value(val));
                }
            }
        }
    }
}

/// The text a target parses: the input itself, or for a structure-aware input
/// (`EDIT`, template number, edits…) a template edited. `None`: not text.
fn input_text(data: &[u8], templates: &[&str], toml: bool) -> Option<String> {
    if data.first() != Some(&EDIT) || templates.is_empty() {
        return text(data).map(str::to_string);
    }
    let t = templates[*data.get(1).unwrap_or(&0) as usize % templates.len()];
    let ops = data.get(2..).unwrap_or(&[]);
    if toml {
        let tv: toml::Value = toml::from_str(t).expect("a template is valid TOML");
        let mut v = serde_json::to_value(tv).expect("TOML maps to JSON");
        apply_edits(&mut v, ops);
        // TOML has no null: an edit that wrote one leaves the file as it was there.
        let back: toml::Value = toml::Value::try_from(strip_nulls(v)).ok()?;
        toml::to_string(&back).ok()
    } else {
        let mut v: serde_json::Value = serde_json::from_str(t).expect("a template is JSON");
        apply_edits(&mut v, ops);
        Some(v.to_string())
    }
}

fn strip_nulls(v: serde_json::Value) -> serde_json::Value {
    match v {
        serde_json::Value::Object(o) => serde_json::Value::Object(
            o.into_iter()
                .filter(|(_, x)| !x.is_null())
                .map(|(k, x)| (k, strip_nulls(x)))
                .collect(),
        ),
        serde_json::Value::Array(a) => serde_json::Value::Array(
            a.into_iter()
                .filter(|x| !x.is_null())
                .map(strip_nulls)
                .collect(),
        ),
        x => x,
    }
}

const LANDER_TEMPLATES: &[&str] = &[
    include_str!("../corpus/lander_scenario/paper-2mps.toml"),
    include_str!("../corpus/lander_scenario/good_ml.toml"),
    include_str!("../corpus/lander_scenario/good_heightmap.toml"),
    include_str!("../corpus/lander_scenario/good_snr_lsq_tilted.toml"),
];
const TRANSIT_TEMPLATES: &[&str] = &[
    include_str!("../corpus/transit_scenario/transit-paper.toml"),
    include_str!("../corpus/transit_scenario/transit-iss.toml"),
    include_str!("../corpus/transit_scenario/transit-debris.toml"),
];
const OMM_TEMPLATES: &[&str] = &[include_str!("../corpus/elements/iss-2008.omm.json")];
const PARTIAL_TEMPLATES: &[&str] = &[
    include_str!("../corpus/partial/part-shard0.json"),
    include_str!("../corpus/partial/checkpoint.json"),
];

/// The files the CLI reads are read as UTF-8 text (`read_to_string`), which refuses
/// other bytes before any parser sees them.
fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// The folder a lander scenario's relative height-map path starts from: a small height
/// map `crater.csv` lives there.
fn data_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data"))
}

fn assert_message(what: &str, message: &str) {
    assert!(
        !message.trim().is_empty(),
        "{what}: an error without a message"
    );
}

fn assert_finite(what: &str, x: f64) {
    assert!(x.is_finite(), "{what}: accepted a non-finite value {x}");
}

/// Every float of a TOML value is finite; names the key path of the first that is not.
fn assert_toml_finite(path: &str, v: &toml::Value) {
    match v {
        toml::Value::Float(x) => assert_finite(path, *x),
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                assert_toml_finite(&format!("{path}[{i}]"), x);
            }
        }
        toml::Value::Table(t) => {
            for (k, x) in t {
                assert_toml_finite(&format!("{path}.{k}"), x);
            }
        }
        _ => {}
    }
}

/// Lander scenario TOML (`radnav_io::lander::scenario`): parse, then the checks
/// `simulate` and `montecarlo` run before flying (`to_params`). An accepted scenario has
/// only finite numbers and writes back to TOML that parses to the same scenario.
pub fn lander_scenario(data: &[u8]) {
    use radnav_io::lander::scenario::Scenario;
    let Some(text) = input_text(data, LANDER_TEMPLATES, true) else {
        return;
    };
    let text = text.as_str();
    match Scenario::parse(text, "fuzz.toml") {
        Err(e) => assert_message("lander scenario", &e.to_string()),
        Ok(s) => {
            let value = toml::Value::try_from(&s).expect("a parsed scenario serialises");
            assert_toml_finite("scenario", &value);
            let back = toml::to_string(&s).expect("a parsed scenario serialises");
            match Scenario::parse(&back, "roundtrip.toml") {
                Ok(again) => assert_eq!(again, s, "the scenario does not round-trip:\n{back}"),
                Err(e) => panic!("the scenario written back is refused: {e}\n{back}"),
            }
            if let Err(e) = s.to_params(text, "fuzz.toml", data_dir()) {
                assert_message("lander scenario to_params", &e.to_string());
            }
        }
    }
}

/// The element files a transit scenario's `[orbit]` may name: the presets' embedded ones.
fn embedded_elements(p: &str) -> Result<(String, String), String> {
    radnav_io::transit::presets::EMBEDDED_ELEMENTS
        .iter()
        .find(|(k, _)| *k == p)
        .map(|(k, v)| (v.to_string(), k.to_string()))
        .ok_or_else(|| format!("no element file {p:?}"))
}

/// Transit scenario TOML (`radnav_io::transit::scenario`): parse (which validates), then
/// what `simulate` builds from it. An accepted scenario re-validates, its beams, echo
/// model and velocity exist and are finite, and an orbit's track either builds or fails
/// with a message.
pub fn transit_scenario(data: &[u8]) {
    use radnav_io::transit::scenario::from_toml_with;
    let Some(text) = input_text(data, TRANSIT_TEMPLATES, true) else {
        return;
    };
    let text = text.as_str();
    match from_toml_with(text, "fuzz.toml", &embedded_elements) {
        Err(e) => assert_message("transit scenario", &e.to_string()),
        Ok(s) => {
            if let Err(e) = s.validate() {
                panic!("an accepted scenario does not re-validate: {e}");
            }
            let p = &s.pass;
            for (k, x) in [
                ("pass.slant_range_m", p.slant_range_m),
                ("pass.radial_velocity_mps", p.radial_velocity_mps),
                ("pass.l_mps", p.l_mps),
                ("pass.m_mps", p.m_mps),
                ("pass.x0_m", p.x0_m),
                ("pass.y0_m", p.y0_m),
                ("pass.t_start_s", p.t_start_s),
                ("pass.t_end_s", p.t_end_s),
            ] {
                assert_finite(k, x);
            }
            if let Err(e) = s.offsets() {
                panic!("an accepted scenario has no beam offsets: {e}");
            }
            if let Err(e) = s.echo_model() {
                panic!("an accepted scenario has no echo model: {e}");
            }
            let v = s.velocity_mps();
            assert_finite("velocity_mps.x", v.x);
            assert_finite("velocity_mps.y", v.y);
            if let Some(o) = &s.orbit {
                if let Err(e) = o.track() {
                    assert_message("orbit track", &e.to_string());
                }
            }
        }
    }
}

/// Height-map CSV (`radnav_io::lander::heightmap`): an accepted map is rows × columns of
/// finite heights, at least one node.
pub fn heightmap(data: &[u8]) {
    let Some(text) = text(data) else { return };
    match radnav_io::lander::heightmap::parse_height_map_csv(text, "fuzz.csv") {
        Err(e) => assert_message("height map", &e),
        Ok((h, rows, cols)) => {
            assert!(
                rows >= 1 && cols >= 1,
                "an empty map accepted: {rows}×{cols}"
            );
            assert_eq!(h.len(), rows * cols, "heights do not fill {rows}×{cols}");
            for (i, &x) in h.iter().enumerate() {
                assert_finite(&format!("height {i}"), x);
            }
        }
    }
}

/// TLE / 3LE / OMM JSON (`radnav_transit::orbit::parse_element_sets`): an accepted set
/// has a name and an epoch and propagates at its epoch to a finite state, or says why
/// not.
pub fn elements(data: &[u8]) {
    let Some(text) = input_text(data, OMM_TEMPLATES, false) else {
        return;
    };
    let text = text.as_str();
    match radnav_transit::orbit::parse_element_sets(text, "fuzz.tle") {
        Err(e) => assert_message("element sets", &e.to_string()),
        Ok(sets) => {
            for set in &sets {
                let _ = (set.name(), set.norad_id(), set.epoch_utc());
                assert!(!set.source.is_empty(), "an element set without a source");
                for minutes in [0.0, 90.0] {
                    match set.teme(minutes) {
                        Ok(sv) => {
                            for x in sv.position_m.iter().chain(&sv.velocity_mps) {
                                assert_finite("TEME state", *x);
                            }
                            assert_finite("GMST", set.gmst_rad(minutes));
                        }
                        Err(e) => assert_message("propagation", &e.to_string()),
                    }
                }
            }
        }
    }
}

/// Echoes CSV (`radnav transit process FILE`, `radnav_io::transit::echoes_csv`): an accepted file is three channels of
/// finite samples on a uniform grid with a positive, finite step.
pub fn echoes(data: &[u8]) {
    let Some(text) = text(data) else { return };
    match radnav_io::transit::echoes_csv::parse(text, "fuzz.csv") {
        Err(e) => assert_message("echoes", &format!("{e:#}")),
        Ok(radnav_io::transit::echoes_csv::Echoes {
            t0_s: t0,
            dt_s: dt,
            channels: ch,
        }) => {
            assert_finite("t0", t0);
            assert_finite("dt", dt);
            assert!(dt > 0.0, "a non-positive sampling interval {dt} accepted");
            let n = ch[0].len();
            assert!(n >= 3, "fewer than 3 samples accepted");
            assert!(
                ch.iter().all(|c| c.len() == n),
                "channels of different lengths"
            );
            for x in ch.iter().flatten() {
                assert_finite("sample", *x);
            }
            assert_finite("last time", t0 + (n - 1) as f64 * dt);
        }
    }
}

fn u64_at(v: &serde_json::Value, ptr: &str) -> u64 {
    v.pointer(ptr)
        .and_then(serde_json::Value::as_u64)
        .unwrap_or_else(|| panic!("partial: {ptr} is not an unsigned integer"))
}

/// Checkpoint and part files (`montecarlo --checkpoint/--out`, `merge`): an accepted file
/// describes a slice `runs[0] ≤ next_run ≤ runs[1] ≤ descents` whose counters have the
/// shape `summarize` and `merge` index (every beam the same number of pair counters,
/// at least the "other" and "final" ones, and one counter per altitude band), a finite
/// non-negative wall time, and it writes back to JSON that parses to the same value.
pub fn partial(data: &[u8]) {
    use radnav_io::lander::trial_file::parse_partial;
    let Some(text) = input_text(data, PARTIAL_TEMPLATES, false) else {
        return;
    };
    let text = text.as_str();
    let p = match parse_partial(text, "fuzz.json") {
        Err(e) => return assert_message("partial", &format!("{e:#}")),
        Ok(p) => p,
    };
    // Through text: the counters include u128 values, which `serde_json::Value` cannot
    // hold exactly (read back they become floats, enough for the checks below).
    let back = serde_json::to_string(&p).expect("a parsed partial serialises");
    match parse_partial(&back, "roundtrip.json") {
        Ok(again) => assert_eq!(
            serde_json::to_string(&again).expect("serialises"),
            back,
            "the partial does not round-trip"
        ),
        Err(e) => panic!("the partial written back is refused: {e:#}\n{back}"),
    }
    let v: serde_json::Value = serde_json::from_str(&back).expect("written JSON reads back");
    let (start, end, next) = (
        u64_at(&v, "/runs/0"),
        u64_at(&v, "/runs/1"),
        u64_at(&v, "/next_run"),
    );
    let descents = u64_at(&v, "/config/descents");
    assert!(
        start <= next && next <= end && end <= descents,
        "partial: accepted runs {start}..{end}, next_run {next}, descents {descents}"
    );
    let flown = u64_at(&v, "/counts/descents");
    assert_eq!(
        flown,
        next - start,
        "partial: accepted counters of {flown} descents for descents {start}..{next}"
    );
    let wall = v.pointer("/wall_s").and_then(serde_json::Value::as_f64);
    assert!(
        wall.is_some_and(|w| w.is_finite() && w >= 0.0),
        "partial: accepted wall_s {wall:?}"
    );
    let beams = v
        .pointer("/counts/beams")
        .and_then(serde_json::Value::as_array)
        .expect("partial: counts.beams is an array");
    assert!(!beams.is_empty(), "partial: accepted counts without beams");
    let shape = |b: &serde_json::Value, k: &str| {
        b.get(k)
            .and_then(serde_json::Value::as_array)
            .map_or(0, Vec::len)
    };
    let pairs = shape(&beams[0], "pairs");
    assert!(
        pairs >= 2,
        "partial: accepted {pairs} pair counters (the \"other\" and \"final\" ones are needed)"
    );
    for b in beams {
        assert_eq!(
            shape(b, "pairs"),
            pairs,
            "partial: beams with different pair counters"
        );
        assert_eq!(
            shape(b, "bands"),
            radnav_lander::trial::N_BANDS,
            "partial: accepted a beam without one counter per altitude band"
        );
    }
}
