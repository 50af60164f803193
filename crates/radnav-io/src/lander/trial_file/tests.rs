//! The format's round trip and each check failing on a damaged text.

use super::*;
use serde_json::json;

fn config(descents: u64) -> TrialConfig {
    TrialConfig {
        scenario: "preset:paper-50mps".into(),
        scenario_sha256: "ab".repeat(32),
        seed: 4242,
        descents,
        method: "seed".into(),
        beams: 4,
        noise_rel: Some(0.04),
        radnav_version: "0.1.0".into(),
    }
}

/// Shard `label` of a `descents`-descent trial with `flown` descents flown (counters
/// of no measurement, consistent), 7 slots each.
fn part(descents: u64, label: &str, flown: u64) -> Partial {
    let (i, n) = parse_shard(label).unwrap();
    let runs = shard_runs(descents, i, n).unwrap();
    let mut p = Partial::new(
        config(descents),
        runs,
        Some(label.into()),
        2,
        TrialCounts::new(4, 3),
    );
    p.next_run += flown;
    p.counts.descents = flown;
    p.counts.switches = flown;
    p.slots_simulated = 7 * flown;
    // A float that parses back to its value only by correct rounding (serde_json's
    // `float_roundtrip`): the checksum of the content read back depends on it.
    p.wall_s = 985.6906946328695;
    p
}

/// `p`'s file text with `f` applied to its JSON and the checksum recomputed, so that the
/// check behind the checksum is the one tested.
fn sealed(p: &Partial, f: impl FnOnce(&mut Value)) -> String {
    let mut v = serde_json::to_value(p).unwrap();
    f(&mut v);
    let edited: Partial = serde_json::from_value(v).unwrap();
    edited.to_file_text(false).unwrap()
}

/// Refused by `check`, the message naming the file, "check failed" and `what`.
fn refused(text: &str, check: FileCheck, what: &str) -> TrialFileError {
    let e = parse_partial(text, "p.json").expect_err("a damaged file was accepted");
    let m = radnav_core::error_chain::text(&e);
    assert_eq!(e.check(), Some(check), "{m}");
    assert!(
        m.starts_with("p.json: ") && m.contains(what),
        "the message should name the file and {what:?}: {m}"
    );
    e
}

#[test]
fn a_written_file_parses_to_the_same_partial() {
    let p = part(30, "1/3", 4);
    for pretty in [false, true] {
        let text = p.to_file_text(pretty).unwrap();
        let q = parse_partial(&text, "p.json").unwrap();
        assert_eq!(q.config(), p.config());
        assert_eq!(q.trial_id(), p.config().trial_id());
        assert_eq!((q.runs(), q.shard()), ([10, 20], Some("1/3")));
        assert_eq!((q.next_run, q.threads), (14, 2));
        assert_eq!(q.wall_s.to_bits(), p.wall_s.to_bits());
        assert_eq!(q.slots_simulated, 28);
        assert_eq!(q.counts, p.counts);
        assert_eq!(q.to_file_text(pretty).unwrap(), text);
    }
    // A complete checkpoint (compact) and its part (pretty) carry the same checksum.
    let compact: Value = serde_json::from_str(&p.to_file_text(false).unwrap()).unwrap();
    let pretty: Value = serde_json::from_str(&p.to_file_text(true).unwrap()).unwrap();
    assert_eq!(compact["checksum"], pretty["checksum"]);
}

#[test]
fn a_flipped_checksum_is_refused() {
    let text = part(30, "0/3", 2).to_file_text(false).unwrap();
    let at = text.find("\"checksum\":\"sha256:").unwrap() + 20;
    let mut bytes = text.into_bytes();
    bytes[at] = if bytes[at] == b'0' { b'1' } else { b'0' };
    let e = refused(
        std::str::from_utf8(&bytes).unwrap(),
        FileCheck::Checksum,
        "checksum check failed (recorded sha256:",
    );
    assert!(e.to_string().ends_with("the file was altered or damaged"));
    // An edited counter under the old checksum.
    let text = part(30, "0/3", 2).to_file_text(false).unwrap();
    refused(
        &text.replacen("\"switches\":2", "\"switches\":1", 1),
        FileCheck::Checksum,
        "checksum check failed",
    );
    // No checksum at all.
    let bare = serde_json::to_string(&part(30, "0/3", 2)).unwrap();
    refused(&bare, FileCheck::Checksum, "(no checksum)");
}

#[test]
fn another_format_tag_is_refused() {
    let text = part(30, "0/3", 2).to_file_text(true).unwrap();
    refused(
        &text.replace(FORMAT, "radnav-montecarlo-partial/1"),
        FileCheck::Format,
        "format check failed: format \"radnav-montecarlo-partial/1\", expected \"radnav-montecarlo-partial/2\"",
    );
    refused(
        &text.replacen(&format!("\"{FORMAT}\""), "2", 1),
        FileCheck::Format,
        "format check failed: no \"format\" string",
    );
}

#[test]
fn truncated_unknown_or_mistyped_content_is_refused() {
    let text = part(30, "0/3", 2).to_file_text(true).unwrap();
    refused(&text[..text.len() / 2], FileCheck::Json, "truncated");
    let e = refused(
        &text.replacen('{', "{\"extra\":1,", 1),
        FileCheck::Json,
        "not a valid radnav-montecarlo-partial/2 file",
    );
    assert!(radnav_core::error_chain::text(&e).contains("extra"));
}

#[test]
fn a_trial_id_of_another_configuration_is_refused() {
    let p = part(30, "0/3", 2);
    // The seed edited, trial_id left: the configuration is another trial's.
    let text = sealed(&p, |v| v["config"]["seed"] = json!(4243));
    refused(
        &text,
        FileCheck::Identity,
        "trial identity check failed: trial_id does not match the configuration",
    );
    // The label is not part of the identity.
    let text = sealed(&p, |v| v["config"]["scenario"] = json!("scenario:p2.toml"));
    parse_partial(&text, "p.json").unwrap();
}

#[test]
fn a_slice_outside_the_trial_or_its_shard_is_refused() {
    let p = part(30, "0/3", 2);
    let e = refused(
        &sealed(&p, |v| {
            v["runs"] = json!([0, 31]);
            v["shard"] = Value::Null;
        }),
        FileCheck::Slice,
        "p.json: slice check failed: descents 0..31 are not a slice of the trial's 0..30",
    );
    assert!(matches!(
        e,
        TrialFileError::Slice {
            source: SliceError::OutsideTrial { .. },
            ..
        }
    ));
    refused(
        &sealed(&p, |v| v["runs"] = json!([2, 1])),
        FileCheck::Slice,
        "not a slice",
    );
    refused(
        &sealed(&p, |v| v["shard"] = json!("1/3")),
        FileCheck::Slice,
        "shard 1/3 of 30 descents is descents 10..20, the file says 0..10",
    );
    refused(
        &sealed(&p, |v| v["shard"] = json!("3/3")),
        FileCheck::Slice,
        "slice check failed: shard label: need 0 ≤ I < N, got 3/3",
    );
    refused(
        &sealed(&p, |v| v["shard"] = Value::Null),
        FileCheck::Slice,
        "descents 0..10 without a shard label (a whole trial is 0..30)",
    );
    refused(
        &sealed(&p, |v| v["next_run"] = json!(11)),
        FileCheck::Slice,
        "next_run 11 is outside the slice 0..10",
    );
    refused(
        &sealed(&p, |v| v["counts"]["descents"] = json!(3)),
        FileCheck::Slice,
        "the counters count 3 descents, descents 0..2 are 2",
    );
    refused(
        &sealed(&p, |v| v["wall_s"] = json!(-1.0)),
        FileCheck::Slice,
        "wall_s -1 / threads 2 out of range",
    );
    refused(
        &sealed(&p, |v| v["threads"] = json!(0)),
        FileCheck::Slice,
        "out of range",
    );
}

#[test]
fn inconsistent_counters_are_refused() {
    let p = part(30, "0/3", 2);
    let e = refused(
        &sealed(&p, |v| v["counts"]["premature_f4_switches"] = json!(3)),
        FileCheck::Consistency,
        "p.json: counter consistency check failed: cannot merge: inconsistent counters",
    );
    assert!(matches!(e, TrialFileError::Consistency { .. }));
    refused(
        &sealed(&p, |v| v["counts"]["beams"] = json!([])),
        FileCheck::Consistency,
        "beam",
    );
}

#[test]
fn shard_labels_are_i_of_n() {
    assert_eq!(parse_shard("2/5"), Ok((2, 5)));
    assert_eq!(parse_shard(" 0 / 1 "), Ok((0, 1)));
    for (label, message) in [
        ("3", "expected I/N (e.g. 0/3), got \"3\""),
        ("x/3", "I in \"x/3\" is not a non-negative integer"),
        ("-1/3", "I in \"-1/3\" is not a non-negative integer"),
        ("1/y", "N in \"1/y\" is not a positive integer"),
        ("3/3", "need 0 ≤ I < N, got 3/3"),
        ("0/0", "need 0 ≤ I < N, got 0/0"),
    ] {
        assert_eq!(parse_shard(label).unwrap_err().to_string(), message);
    }
}

fn complete(descents: u64, label: &str) -> (PathBuf, Partial) {
    let (i, n) = parse_shard(label).unwrap();
    let r = shard_runs(descents, i, n).unwrap();
    (
        PathBuf::from(format!("part-{i}.json")),
        part(descents, label, r.end - r.start),
    )
}

#[test]
fn parts_that_tile_the_trial_merge_into_it() {
    let parts = vec![
        complete(30, "2/3"),
        complete(30, "0/3"),
        complete(30, "1/3"),
    ];
    let whole = merge_parts(parts).unwrap();
    assert_eq!(
        (whole.runs(), whole.next_run, whole.shard()),
        ([0, 30], 30, None)
    );
    assert_eq!(whole.counts.descents, 30);
    assert_eq!(whole.slots_simulated, 7 * 30);
    assert_eq!(whole.trial_id(), config(30).trial_id());
    let text = whole.to_file_text(true).unwrap();
    parse_partial(&text, "whole.json").unwrap();
}

#[test]
fn parts_that_do_not_tile_the_trial_are_named() {
    let msg = |parts: Vec<(PathBuf, Partial)>| merge_parts(parts).unwrap_err().to_string();
    let [a, b, c] = ["0/3", "1/3", "2/3"].map(|s| complete(30, s));
    assert_eq!(
        msg(vec![a.clone(), c.clone()]),
        "descents 10..20 are missing: no part covers them (between part-0.json and part-2.json)"
    );
    assert_eq!(
        msg(vec![b.clone(), c.clone()]),
        "descents 0..10 are missing: no part covers them (before part-1.json)"
    );
    assert_eq!(
        msg(vec![a.clone(), b.clone()]),
        "descents 20..30 are missing: no part covers them (the parts cover 0..20 of the trial's 30)"
    );
    assert_eq!(
        msg(vec![a.clone(), b.clone(), b.clone(), c.clone()]),
        "part-1.json and part-1.json are both shard 1/3"
    );
    let (_, half) = complete(30, "0/2");
    assert_eq!(
        msg(vec![b.clone(), ("h.json".into(), half), c.clone()]),
        "h.json (descents 0..15) and part-1.json (descents 10..20) both cover descents 10..15"
    );
    let (p, mut incomplete) = c.clone();
    incomplete.next_run -= 1;
    incomplete.counts.descents -= 1;
    assert!(msg(vec![a.clone(), b.clone(), (p, incomplete)])
        .starts_with("part-2.json: incomplete (descents 20..29 of 20..30 done)"));
    let mut other = c.1.clone();
    other.config.seed = 4243;
    other.trial_id = other.config.trial_id();
    assert_eq!(
        msg(vec![a, b, ("o.json".into(), other)]),
        "o.json: trial identity check failed: it belongs to another trial than part-0.json (seed: 4243 in o.json, 4242 in part-0.json)"
    );
    assert_eq!(msg(Vec::new()), "no parts to merge");
}

#[test]
fn a_checkpoint_resumes_only_its_own_run() {
    let fresh = || part(30, "1/3", 0);
    let mut run = fresh();
    run.resume_from(part(30, "1/3", 4), Path::new("c.ckpt"), 7)
        .unwrap();
    assert_eq!(
        (run.next_run, run.slots_simulated, run.counts.descents),
        (14, 28, 4)
    );
    let msg = |cp: Partial, slots| {
        fresh()
            .resume_from(cp, Path::new("c.ckpt"), slots)
            .unwrap_err()
            .to_string()
    };
    let mut other = part(30, "1/3", 4);
    other.config.seed = 1;
    other.trial_id = other.config.trial_id();
    assert_eq!(
        msg(other, 7),
        "checkpoint c.ckpt was made with other arguments (seed: 1 there, 4242 now); remove it or give another --checkpoint"
    );
    assert!(msg(part(30, "2/3", 4), 7)
        .starts_with("checkpoint c.ckpt covers descents 20..30, this run 10..20"));
    assert_eq!(
        msg(part(30, "1/3", 4), 8),
        "checkpoint c.ckpt: slice check failed: 28 slots simulated for 4 descents of 8 slots"
    );
    let mut shape = part(30, "1/3", 4);
    shape.counts.beams.pop();
    assert!(msg(shape, 7).contains("counter consistency check failed"));
}

#[test]
fn an_atomic_write_replaces_the_file_and_refuses_a_directory() {
    let dir = std::env::temp_dir().join(format!("radnav-io-trial-file-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("d")).unwrap();
    let p = part(30, "0/3", 10);
    let target = dir.join("part-0.json");
    std::fs::write(&target, "old").unwrap();
    p.write(&target, true).unwrap();
    assert_eq!(read_partial(&target).unwrap().counts, p.counts);
    let e = p.write(&dir.join("d"), true).unwrap_err();
    assert!(
        e.to_string()
            .ends_with("d: is a directory; give a file name"),
        "{e}"
    );
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["d", "part-0.json"]);
    assert_eq!(shard_files(&dir, ".json").unwrap(), [(0, target)]);
    std::fs::remove_dir_all(&dir).unwrap();
}
