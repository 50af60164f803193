//! Partial results and checkpoints read back (`lander merge`, `lander montecarlo
//! --checkpoint`): a file whose slice, counters or wall time do not hang together is
//! refused with a message naming the file and the field, never merged into a summary.
//! The inputs are the fuzz seed corpus's genuine files (written by `montecarlo`) with
//! one field changed.

use radnav_io::lander::trial_file::{parse_partial, Partial};
use serde_json::{json, Value};

mod common;
use common::{radnav, reseal};

const PART: &str = include_str!("../../../fuzz/corpus/partial/part-shard0.json");
const CHECKPOINT: &str = include_str!("../../../fuzz/corpus/partial/checkpoint.json");

/// The genuine part with one field changed, its checksum recomputed, so that the checks
/// behind the checksum are the ones tested (an edit the struct cannot even hold is left
/// unsealed: the parser refuses it before the checksum).
fn changed(f: impl FnOnce(&mut Value)) -> String {
    let mut v: Value = serde_json::from_str(PART).unwrap();
    f(&mut v);
    let text = v.to_string();
    match serde_json::from_str::<Partial>(&text) {
        Ok(p) => reseal(&serde_json::to_string(&p).unwrap()),
        Err(_) => text,
    }
}

/// Refused, with a message naming the file, the check that failed and `what` it found.
fn assert_refused(text: &str, what: &str) {
    let e = parse_partial(text, "p.json").expect_err("a corrupt partial result was accepted");
    let m = format!("{:#}", anyhow::Error::new(e));
    assert!(
        m.contains("p.json") && m.contains("check failed") && m.contains(what),
        "the message should name the file, the check and {what:?}: {m}"
    );
}

#[test]
fn genuine_parts_and_checkpoints_are_accepted() {
    parse_partial(PART, "part.json").unwrap();
    parse_partial(CHECKPOINT, "cp.json").unwrap();
}

#[test]
fn next_run_outside_the_slice_is_refused() {
    assert_refused(&changed(|v| v["next_run"] = json!(5)), "slice");
    assert_refused(
        &changed(|v| {
            v["runs"] = json!([1, 2]);
            v["next_run"] = json!(0);
            v["config"]["descents"] = json!(2);
        }),
        "slice",
    );
}

#[test]
fn a_slice_past_the_trial_is_refused() {
    assert_refused(
        &changed(|v| {
            v["runs"] = json!([0, 9]);
            v["next_run"] = json!(1);
        }),
        "slice",
    );
    assert_refused(&changed(|v| v["runs"] = json!([2, 1])), "slice");
}

#[test]
fn counters_of_another_number_of_descents_are_refused() {
    assert_refused(
        &changed(|v| v["counts"]["descents"] = json!(u64::MAX)),
        "descents",
    );
}

#[test]
fn counters_of_the_wrong_shape_are_refused() {
    assert_refused(&changed(|v| v["counts"]["beams"] = json!([])), "beam");
    assert_refused(
        &changed(|v| v["counts"]["beams"][0]["pairs"] = json!([])),
        "pair",
    );
    assert_refused(
        &changed(|v| {
            let p = v["counts"]["beams"][1]["pairs"].as_array_mut().unwrap();
            p.pop();
        }),
        "pair",
    );
    assert_refused(
        &changed(|v| v["counts"]["beams"][2]["bands"] = json!([])),
        "band",
    );
}

#[test]
fn a_negative_wall_time_is_refused() {
    assert_refused(&changed(|v| v["wall_s"] = json!(-1e308)), "wall_s");
}

#[test]
fn merge_refuses_a_corrupt_part_naming_it() {
    let dir = std::env::temp_dir().join(format!("radnav-partial-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let part = dir.join("part.json");
    std::fs::write(
        &part,
        changed(|v| {
            // A whole trial of 1 descent whose counters claim another count.
            v["config"]["descents"] = json!(1);
            v["shard"] = Value::Null;
            v["counts"]["descents"] = json!(u64::MAX);
        }),
    )
    .unwrap();
    let out = radnav()
        .args(["lander", "merge", part.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {err}");
    assert!(out.stdout.is_empty(), "a summary was printed");
    assert!(
        err.contains("part.json") && err.contains("check failed"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
