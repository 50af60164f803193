//! CLI tests of the statistical trial's files (docs/TRIALS.md, "File format"): parts and
//! checkpoints that are tampered with, truncated, edited (with and without a recomputed
//! checksum), overflowing or of another trial are refused naming the file and the check;
//! empty shards write mergeable parts; slices that overlap or are missing are named;
//! `merge --status` lists the slices of a sharded run.

use serde_json::Value;
use std::path::{Path, PathBuf};

mod common;
use common::{radnav, reseal};

const BASE: &[&str] = &[
    "lander",
    "montecarlo",
    "--preset",
    "paper-50mps",
    "--seed",
    "4242",
    "--noise-rel",
    "0.04",
    "--threads",
    "1",
    "--json",
];

fn with<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v: Vec<&str> = BASE.to_vec();
    v.extend_from_slice(extra);
    v
}

fn tempdir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("trial-files-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run and parse the last stdout line as JSON.
fn summary(args: &[&str]) -> Value {
    let out = radnav()
        .args(args)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    serde_json::from_str(text.lines().last().expect("no output")).unwrap()
}

/// The summary without the fields that legitimately differ between runs.
fn counts_only(mut v: Value) -> Value {
    let o = v.as_object_mut().unwrap();
    for k in ["wall_s", "threads", "ns_per_slot_per_core", "shard"] {
        o.remove(k);
    }
    v
}

/// Shard `i`/`n` of a `descents`-descent trial: its checkpoint (compact, the final
/// result once complete) `dir/part-I.ckpt` and part `dir/part-I.json`.
fn shard(dir: &Path, descents: u64, i: u64, n: u64) -> (PathBuf, PathBuf) {
    let (cp, out) = (
        dir.join(format!("part-{i}.ckpt")),
        dir.join(format!("part-{i}.json")),
    );
    let (d, s) = (descents.to_string(), format!("{i}/{n}"));
    radnav()
        .args(with(&[
            "--descents",
            &d,
            "--shard",
            &s,
            "--checkpoint",
            cp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]))
        .assert()
        .success();
    (cp, out)
}

/// `radnav lander merge FILES --json`: (success, stdout, stderr).
fn merge(files: &[&Path]) -> (bool, String, String) {
    let out = radnav()
        .args(["lander", "merge", "--json"])
        .args(files)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn assert_refused(files: &[&Path], file: &Path, check: &str) {
    let (ok, _, err) = merge(files);
    assert!(!ok, "merge accepted {}", file.display());
    let name = file.display().to_string();
    assert!(err.contains(&name), "error does not name {name}: {err}");
    assert!(err.contains(check), "error does not name {check:?}: {err}");
}

/// Replace the number of the first `"key":N` after `anchor` by `f(N)`.
fn edit_number(text: &str, anchor: &str, key: &str, f: impl Fn(u128) -> u128) -> String {
    let a = text.find(anchor).unwrap_or_else(|| panic!("no {anchor}"));
    let pat = format!("\"{key}\":");
    let mut k = a + text[a..].find(&pat).unwrap_or_else(|| panic!("no {key}")) + pat.len();
    while text[k..].starts_with(' ') {
        k += 1;
    }
    let len = text[k..].find(|c: char| !c.is_ascii_digit()).unwrap();
    let n: u128 = text[k..k + len].parse().unwrap();
    format!("{}{}{}", &text[..k], f(n), &text[k + len..])
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap()
}

fn write(p: &Path, s: &str) {
    std::fs::write(p, s).unwrap();
}

#[test]
fn reseal_reproduces_the_written_checksum() {
    let dir = tempdir("reseal");
    let (cp, _) = shard(&dir, 8, 0, 2);
    let text = read(&cp);
    assert_eq!(reseal(&text), text);
}

#[test]
fn tampered_and_truncated_parts_are_refused() {
    let dir = tempdir("tamper");
    let (_, p0) = shard(&dir, 24, 0, 2);
    let (_, p1) = shard(&dir, 24, 1, 2);
    assert!(merge(&[&p0, &p1]).0);
    let good = read(&p1);
    // One counter changed, the checksum left as it was.
    write(
        &p1,
        &edit_number(&good, "\"beams\"", "measurements", |n| n + 1),
    );
    assert_refused(&[&p0, &p1], &p1, "checksum check failed");
    // Truncated (a copy cut short).
    write(&p1, &good[..good.len() / 2]);
    assert_refused(&[&p0, &p1], &p1, "truncated");
    // A byte flipped inside the counters.
    let mut bytes = good.clone().into_bytes();
    let at = good.find("\"switches\"").unwrap() + 12;
    bytes[at] = if bytes[at] == b'1' { b'2' } else { b'1' };
    write(&p1, std::str::from_utf8(&bytes).unwrap());
    assert_refused(&[&p0, &p1], &p1, "check failed");
    // Another format version.
    write(
        &p1,
        &good.replace("radnav-montecarlo-partial/2", "radnav-montecarlo-partial/1"),
    );
    assert_refused(&[&p0, &p1], &p1, "format check failed");
    // An added field is not covered by the checksum: refused too.
    write(&p1, &good.replacen('{', "{\"extra\":1,", 1));
    assert_refused(&[&p0, &p1], &p1, "extra");
}

#[test]
fn edited_next_run_is_refused_with_or_without_a_recomputed_checksum() {
    let dir = tempdir("next-run");
    let cp = dir.join("trial.ckpt");
    let cps = cp.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = with(&["--descents", "400", "--checkpoint", cps]);
        args.extend_from_slice(extra);
        radnav().args(args).output().unwrap()
    };
    assert!(run(&["--stop-after-batches", "2"]).status.success());
    let saved = read(&cp);
    let next: Value = serde_json::from_str(&saved).unwrap();
    assert!(next["next_run"].as_u64().unwrap() < 400);
    for (to, resealed, check) in [
        (5000u128, false, "checksum check failed"),
        (5000, true, "slice check failed"),
        (8, false, "checksum check failed"),
        (8, true, "slice check failed"),
    ] {
        let mut t = edit_number(&saved, "\"runs\"", "next_run", |_| to);
        if resealed {
            t = reseal(&t);
        }
        write(&cp, &t);
        let out = run(&[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success(),
            "next_run {to} (resealed {resealed}) accepted"
        );
        assert!(err.contains(cps) && err.contains(check), "{err}");
    }
}

#[test]
fn edited_counters_with_a_recomputed_checksum_are_inconsistent() {
    let dir = tempdir("counters");
    let (c0, _) = shard(&dir, 24, 0, 2);
    let (c1, _) = shard(&dir, 24, 1, 2);
    let good = read(&c1);
    // A beam's measurements no longer partitioned by its pairs, first, failed, held.
    write(
        &c1,
        &reseal(&edit_number(&good, "\"beams\"", "measurements", |n| {
            n + 1000
        })),
    );
    assert_refused(&[&c0, &c1], &c1, "counter consistency check failed");
    // An error added to a pair only.
    write(
        &c1,
        &reseal(&edit_number(&good, "\"pairs\"", "errors", |n| n + 1)),
    );
    assert_refused(&[&c0, &c1], &c1, "counter consistency check failed");
    // The descent count of a part against its slice (12 descents claimed as 854).
    write(
        &c1,
        &reseal(&edit_number(&good, "\"counts\"", "descents", |n| n + 842)),
    );
    assert_refused(&[&c0, &c1], &c1, "slice check failed");
    // The trial identity edited (another seed) without its trial_id.
    write(
        &c1,
        &reseal(&edit_number(&good, "\"config\"", "seed", |n| n + 1)),
    );
    assert_refused(&[&c0, &c1], &c1, "trial identity check failed");
}

#[test]
fn overflowing_counters_are_refused_by_merge() {
    let dir = tempdir("overflow");
    let (c0, _) = shard(&dir, 16, 0, 2);
    let (c1, _) = shard(&dir, 16, 1, 2);
    // Each part stays consistent (measurements, first and band 0 grown alike) and within
    // u64, but their sum is past u64::MAX.
    let big = 1u128 << 63;
    for c in [&c0, &c1] {
        let t = read(c);
        let t = edit_number(&t, "\"beams\"", "measurements", |n| n + big);
        let t = edit_number(&t, "\"beams\"", "first", |n| n + big);
        let t = edit_number(&t, "\"bands\"", "measurements", |n| n + big);
        write(c, &reseal(&t));
    }
    let (ok, out, err) = merge(&[&c0, &c1]);
    assert!(!ok, "merged to {out}");
    assert!(
        err.contains("overflow") && err.contains(c1.to_str().unwrap()),
        "{err}"
    );
}

#[test]
fn parts_of_another_trial_are_refused() {
    let dir = tempdir("identity");
    let (_, p0) = shard(&dir, 20, 0, 2);
    let other = dir.join("other.json");
    radnav()
        .args([
            "lander",
            "montecarlo",
            "--preset",
            "paper-50mps",
            "--seed",
            "4243",
            "--noise-rel",
            "0.04",
            "--threads",
            "1",
            "--json",
            "--descents",
            "20",
            "--shard",
            "1/2",
            "--out",
        ])
        .arg(&other)
        .assert()
        .success();
    assert_refused(&[&p0, &other], &other, "trial identity check failed");
    let (_, _, err) = merge(&[&p0, &other]);
    assert!(
        err.contains("seed: 4243 in ") && err.contains("4242 in "),
        "{err}"
    );
}

#[test]
fn a_scenario_file_is_the_same_trial_under_any_path_and_as_its_preset() {
    let dir = tempdir("paths");
    let text = include_str!("../../../scenarios/paper-50mps.toml");
    write(&dir.join("p2.toml"), text);
    let run = |scenario: &str, extra: &[&str]| {
        let mut args = vec![
            "lander",
            "montecarlo",
            "--scenario",
            scenario,
            "--seed",
            "7",
            "--threads",
            "1",
            "--descents",
            "40",
            "--json",
        ];
        args.extend_from_slice(extra);
        radnav().current_dir(&dir).args(args).output().unwrap()
    };
    assert!(run("p2.toml", &["--shard", "0/2", "--out", "a.json"])
        .status
        .success());
    assert!(run("./p2.toml", &["--shard", "1/2", "--out", "b.json"])
        .status
        .success());
    let (ok, _, err) = merge(&[&dir.join("a.json"), &dir.join("b.json")]);
    assert!(ok, "{err}");
    // A checkpoint made with `p2.toml` resumes with `./p2.toml`.
    let stop = run(
        "p2.toml",
        &["--checkpoint", "t.ckpt", "--stop-after-batches", "1"],
    );
    assert!(stop.status.success());
    let resumed = run("./p2.toml", &["--checkpoint", "t.ckpt"]);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    // The preset of the same content is the same trial.
    let preset = summary(&[
        "lander",
        "montecarlo",
        "--preset",
        "paper-50mps",
        "--seed",
        "7",
        "--threads",
        "1",
        "--descents",
        "40",
        "--json",
    ]);
    let text = String::from_utf8(resumed.stdout).unwrap();
    let resumed: Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    let strip = |v: Value| {
        let mut v = counts_only(v);
        v.as_object_mut().unwrap().remove("scenario");
        v
    };
    assert_eq!(strip(resumed), strip(preset));
}

#[test]
fn overlapping_and_missing_slices_are_named() {
    let dir = tempdir("slices");
    let halves = tempdir("slices-halves");
    let (_, h0) = shard(&halves, 30, 0, 2); // 0..15
    let (_, t0) = shard(&dir, 30, 0, 3); // 0..10
    let (_, t1) = shard(&dir, 30, 1, 3); // 10..20
    let (_, t2) = shard(&dir, 30, 2, 3); // 20..30
    let (ok, _, err) = merge(&[&t1, &h0, &t2]);
    assert!(!ok);
    assert!(
        err.contains("both cover descents 10..15")
            && err.contains(h0.to_str().unwrap())
            && err.contains(t1.to_str().unwrap()),
        "{err}"
    );
    let (ok, _, err) = merge(&[&t0, &t2]);
    assert!(!ok);
    assert!(err.contains("descents 10..20 are missing"), "{err}");
    let (ok, _, err) = merge(&[&t0, &t1]);
    assert!(!ok);
    assert!(err.contains("descents 20..30 are missing"), "{err}");
    let (ok, _, err) = merge(&[&t0, &t1, &t1, &t2]);
    assert!(!ok);
    assert!(err.contains("are both shard 1/3"), "{err}");
    let (ok, _, err) = merge(&[&t0, &t1, &t2]);
    assert!(ok, "{err}");
}

#[test]
fn empty_shards_write_mergeable_parts() {
    let dir = tempdir("empty");
    let whole = summary(&with(&["--descents", "2"]));
    let mut parts = Vec::new();
    for i in 0..5 {
        let (_, p) = shard(&dir, 2, i, 5);
        parts.push(p);
    }
    // Shards 0, 1 and 3 of 2 descents in 5 are empty; their summary has no data.
    let empty: Value = serde_json::from_str(&read(&parts[0])).unwrap();
    assert_eq!(empty["counts"]["descents"], 0);
    assert_eq!(
        empty["summary"]["failure_rate_ci95"],
        serde_json::json!([0.0, 1.0])
    );
    let refs: Vec<&Path> = parts.iter().map(PathBuf::as_path).collect();
    let (ok, out, err) = merge(&refs);
    assert!(ok, "{err}");
    let merged: Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(counts_only(merged), counts_only(whole));
}

/// The text summary of a shard with no descents prints no NaN: a number it cannot
/// compute (the time per slot of no slots) is named as such.
#[test]
fn empty_shard_text_summary_is_finite() {
    let out = common::output(&[
        "lander",
        "montecarlo",
        "--preset",
        "paper-50mps",
        "--descents",
        "2",
        "--seed",
        "1",
        "--shard",
        "0/5",
        "--threads",
        "1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("0 descents"), "{text}");
    for bad in ["NaN", "inf", "null"] {
        assert!(!text.contains(bad), "{bad} in the summary:\n{text}");
    }
}

#[test]
fn no_temporary_file_is_left_on_success_or_failure() {
    let dir = tempdir("tmp");
    let target = dir.join("out");
    std::fs::create_dir(&target).unwrap();
    radnav()
        .args(with(&[
            "--descents",
            "2",
            "--out",
            target.to_str().unwrap(),
        ]))
        .assert()
        .failure()
        .stderr(predicates::str::contains("is a directory"));
    let f = dir.join("trial.json");
    let cp = dir.join("trial.ckpt");
    radnav()
        .args(with(&[
            "--descents",
            "40",
            "--out",
            f.to_str().unwrap(),
            "--checkpoint",
            cp.to_str().unwrap(),
        ]))
        .assert()
        .success();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["out", "trial.ckpt", "trial.json"]);
    assert_eq!(std::fs::read_dir(&target).unwrap().count(), 0);
}

#[test]
fn status_lists_done_running_missing_and_invalid_slices() {
    let dir = tempdir("status");
    shard(&dir, 400, 0, 5); // done (part-0.json; its checkpoint is complete)
    std::fs::remove_file(dir.join("part-0.ckpt")).unwrap();
    // Shard 1: stopped part-way, a checkpoint only.
    radnav()
        .args(with(&[
            "--descents",
            "400",
            "--shard",
            "1/5",
            "--checkpoint",
            dir.join("part-1.ckpt").to_str().unwrap(),
            "--stop-after-batches",
            "0",
        ]))
        .assert()
        .success();
    let ck: Value = serde_json::from_str(&read(&dir.join("part-1.ckpt"))).unwrap();
    let next = ck["next_run"].as_u64().unwrap();
    assert!((80..160).contains(&next), "{next}");
    // Shard 3: a damaged part.
    let (_, p3) = shard(&dir, 400, 3, 5);
    std::fs::remove_file(dir.join("part-3.ckpt")).unwrap();
    let t = read(&p3);
    write(&p3, &t[..t.len() - 10]);
    // Shards 2 and 4: nothing.
    let s = summary(&[
        "lander",
        "merge",
        "--status",
        dir.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(s["shards"], 5);
    assert_eq!(s["descents"], 400);
    let states: Vec<&str> = s["slices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["state"].as_str().unwrap())
        .collect();
    assert_eq!(states, ["done", "running", "missing", "invalid", "missing"]);
    assert_eq!(s["slices"][1]["next_run"], next);
    assert_eq!(s["slices"][1]["to_fly"], 160 - next);
    assert_eq!(s["descents_to_fly"], (160 - next) + 3 * 80);
    assert!(s["slices"][3]["error"]
        .as_str()
        .unwrap()
        .contains("truncated"));
    // The text view names the states.
    let out = radnav()
        .args(["lander", "merge", "--status"])
        .arg(&dir)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    assert!(
        text.contains("1 done, 1 running, 2 missing, 1 invalid"),
        "{text}"
    );
    // Checkpoints in another directory.
    let ck_dir = tempdir("status-ckpt");
    std::fs::rename(dir.join("part-1.ckpt"), ck_dir.join("part-1.ckpt")).unwrap();
    let s = summary(&[
        "lander",
        "merge",
        "--status",
        dir.to_str().unwrap(),
        "--checkpoints",
        ck_dir.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(s["slices"][1]["state"], "running");
}
