//! Output integrity (SPEC section 6): a failed write to stdout — a full disk, a pipe whose
//! reader has gone, a closed stdout — ends the program with one line on stderr and exit
//! code 1, never a panic and never exit 0; and a command that writes a directory of
//! outputs either replaces them all or leaves the previous ones untouched.

mod common;

use common::tmpdir;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn bin() -> PathBuf {
    assert_cmd::cargo::cargo_bin("radnav")
}

/// How stdout is broken.
#[derive(Debug, Clone, Copy)]
enum Broken {
    /// stdout is /dev/full: every write fails with ENOSPC.
    Full,
    /// stdout is a pipe whose reader is closed before radnav starts (the child shell
    /// waits half a second, then execs radnav): writes fail with EPIPE.
    Pipe,
    /// stdout is closed (`>&-`).
    Closed,
}

const ALL: [Broken; 3] = [Broken::Full, Broken::Pipe, Broken::Closed];

/// Run radnav with `args`, stdin from `stdin` (or empty), stdout broken as `how`.
fn run_broken(args: &[String], stdin: Option<&Path>, how: Broken) -> Output {
    let (mut cmd, script) = match how {
        Broken::Full => (Command::new(bin()), None),
        Broken::Pipe => (Command::new("sh"), Some("sleep 0.5; exec \"$0\" \"$@\"")),
        Broken::Closed => (Command::new("sh"), Some("exec \"$0\" \"$@\" >&-")),
    };
    if let Some(s) = script {
        cmd.arg("-c").arg(s).arg(bin());
    }
    cmd.args(args);
    cmd.stdin(match stdin {
        Some(p) => Stdio::from(fs::File::open(p).unwrap()),
        None => Stdio::null(),
    });
    cmd.stderr(Stdio::piped());
    match how {
        Broken::Full => {
            let full = fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .unwrap();
            cmd.stdout(full);
        }
        Broken::Pipe => {
            cmd.stdout(Stdio::piped());
        }
        Broken::Closed => {
            cmd.stdout(Stdio::null());
        }
    }
    let mut child = cmd.spawn().unwrap();
    // The reader goes before radnav writes anything.
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

/// Exit 1, exactly one error line on stderr and it is the last (notes printed before the
/// run started, such as montecarlo's work total, may precede it), no panic.
fn assert_failed_cleanly(out: &Output, what: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{what}: status {:?}, stderr {err}",
        out.status
    );
    assert!(!err.contains("panicked"), "{what}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    let errors = lines.iter().filter(|l| l.contains("error")).count();
    assert_eq!(
        errors, 1,
        "{what}: stderr should hold one error line: {err}"
    );
    assert!(
        lines
            .last()
            .is_some_and(|l| l.starts_with("radnav: error: ")),
        "{what}: {err}"
    );
    assert!(
        lines[..lines.len() - 1]
            .iter()
            .all(|l| l.starts_with("radnav: montecarlo: ")),
        "{what}: only the work note may precede the error: {err}"
    );
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Every file under `dir` (relative path → bytes).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, m: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in fs::read_dir(dir).unwrap() {
            let e = e.unwrap();
            let p = e.path();
            if e.file_type().unwrap().is_dir() {
                walk(root, &p, m);
            } else {
                m.insert(
                    p.strip_prefix(root).unwrap().to_path_buf(),
                    fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut m = BTreeMap::new();
    walk(dir, dir, &mut m);
    m
}

/// Assert that `dir` holds exactly the files of `before`, byte for byte; names the
/// files that differ (not their bytes).
fn assert_unchanged(dir: &Path, before: &BTreeMap<PathBuf, Vec<u8>>, what: &str) {
    let after = snapshot(dir);
    let differ: Vec<&PathBuf> = before
        .keys()
        .chain(after.keys())
        .filter(|k| before.get(*k) != after.get(*k))
        .collect();
    assert!(differ.is_empty(), "{what}: these files changed: {differ:?}");
}

/// Names under `dir` (recursively) that look like a staging directory.
fn staging_leftovers(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        if e.file_name().to_string_lossy().contains(".radnav-tmp-") {
            v.push(e.path());
        }
        if e.file_type().unwrap().is_dir() {
            v.extend(staging_leftovers(&e.path()));
        }
    }
    v
}

fn ok(args: &[&str]) -> Output {
    let out = Command::new(bin()).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn commands_with_a_broken_stdout_fail_with_one_line_and_no_panic() {
    let d = tmpdir("broken-stdout");
    let s = |p: &Path| p.display().to_string();
    // Inputs for merge and process.
    let (p0, p1) = (d.join("p0.json"), d.join("p1.json"));
    for (i, p) in [&p0, &p1].iter().enumerate() {
        ok(&[
            "lander",
            "montecarlo",
            "--preset",
            "paper-50mps",
            "--descents",
            "2",
            "--seed",
            "1",
            "--shard",
            &format!("{i}/2"),
            "--out",
            &s(p),
        ]);
    }
    let pass = d.join("pass");
    ok(&[
        "transit",
        "simulate",
        "--preset",
        "paper",
        "--out",
        &s(&pass),
    ]);
    let echoes = s(&pass.join("echoes.csv"));
    ok(&[
        "transit", "process", &echoes, "--a-m", "4000", "--b-m", "4000", "--json",
    ]);
    let lander_out = s(&d.join("lander-out"));
    let transit_out = s(&d.join("transit-out"));
    let commands: Vec<Vec<String>> = vec![
        strings(&["lander", "presets"]),
        strings(&["lander", "preset", "paper-2mps"]),
        strings(&[
            "lander",
            "simulate",
            "--preset",
            "paper-50mps",
            "--out",
            &lander_out,
        ]),
        strings(&[
            "lander",
            "montecarlo",
            "--preset",
            "paper-50mps",
            "--descents",
            "1",
            "--seed",
            "1",
        ]),
        strings(&["lander", "merge", &s(&p0), &s(&p1)]),
        strings(&["lander", "analyze", "unambiguous-range"]),
        strings(&[
            "transit",
            "simulate",
            "--preset",
            "paper",
            "--out",
            &transit_out,
        ]),
        strings(&["transit", "montecarlo", "--passes", "2"]),
        strings(&["transit", "analyze", "sensitivity"]),
        strings(&[
            "transit", "process", &echoes, "--a-m", "4000", "--b-m", "4000", "--json",
        ]),
        strings(&["--help"]),
        strings(&["--version"]),
        strings(&["lander", "simulate", "--help"]),
    ];
    for args in &commands {
        for how in ALL {
            let out = run_broken(args, None, how);
            assert_failed_cleanly(&out, &format!("{args:?} with stdout {how:?}"));
        }
    }
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_report_with_a_closed_stdout_is_refused_before_it_runs() {
    let d = tmpdir("report-closed");
    let out = d.join("r");
    let args = strings(&["report", "--quick", "--out", &out.display().to_string()]);
    let r = run_broken(&args, None, Broken::Closed);
    assert_failed_cleanly(&r, "report with stdout closed");
    assert!(
        !out.exists(),
        "no work is done when the summary cannot be printed"
    );
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_long_json_lines_run_with_a_broken_stdout_does_not_exit_0() {
    let d = tmpdir("broken-jsonl");
    let input = d.join("in.jsonl");
    let line = "{\"beam_range_rates_mps\": [-1.8794, -1.8794, -1.8794, -1.8794]}\n";
    fs::write(&input, line.repeat(100_000)).unwrap();
    for how in ALL {
        let out = run_broken(&strings(&["lander", "velocity"]), Some(&input), how);
        assert_failed_cleanly(&out, &format!("lander velocity with stdout {how:?}"));
    }
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_closed_stdout_is_named_and_dev_null_is_still_fine() {
    let out = run_broken(&strings(&["lander", "presets"]), None, Broken::Closed);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("standard output is closed"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // `/dev/null` discards the output on purpose: exit 0, whether it is opened write-only
    // (`> /dev/null`) or read-write (`1<> /dev/null`, as Python's `subprocess.DEVNULL`
    // and the runtime's own reopening of a closed stream do).
    for redirect in ["> /dev/null", "1<> /dev/null"] {
        let out = Command::new("sh")
            .arg("-c")
            .arg(format!("exec \"$0\" lander presets {redirect}"))
            .arg(bin())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{redirect}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.stderr.is_empty(), "{redirect}");
    }
}

#[test]
fn usage_errors_keep_exit_2_and_help_exits_0() {
    let out = Command::new(bin())
        .args(["lander", "--bogus"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    // Usage errors go to stderr: a full stdout does not change them.
    let out = run_broken(&strings(&["lander", "--bogus"]), None, Broken::Full);
    assert_eq!(out.status.code(), Some(2));
    let out = ok(&["--help"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("radnav"));
}

#[test]
fn a_full_stderr_does_not_stop_a_run() {
    let d = tmpdir("full-stderr");
    let full = || {
        fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    // transit analyze announces each file on stderr.
    let out = Command::new(bin())
        .args(["transit", "analyze", "sensitivity", "--out"])
        .arg(d.join("a"))
        .stderr(full())
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("seed:"));
    assert!(d.join("a").read_dir().unwrap().count() > 0);
    // A failure still exits 1 when its message cannot be written.
    let out = Command::new(bin())
        .args(["lander", "simulate", "--scenario"])
        .arg(d.join("missing.toml"))
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    fs::remove_dir_all(&d).unwrap();
}

/// Run `radnav ARGS` with writes past about 100 KB per file failing (EFBIG), as a full
/// disk would fail them midway.
fn run_with_small_disk(args: &[&str]) -> Output {
    run_with_file_limit("200", args)
}

/// Run `radnav ARGS` with files limited to `blocks` blocks (sh's `ulimit -f`) and writes
/// past it failing with EFBIG.
fn run_with_file_limit(blocks: &str, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f {blocks}; exec \"$0\" \"$@\""
        ))
        .arg(bin())
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_lander_simulate_that_fails_midway_leaves_the_previous_outputs_intact() {
    let d = tmpdir("sim-fails");
    let out = d.join("out");
    let o = out.display().to_string();
    ok(&["lander", "simulate", "--preset", "paper-50mps", "--out", &o]);
    fs::write(out.join("notes.txt"), "mine").unwrap();
    let before = snapshot(&out);
    assert!(before[Path::new("measurements.csv")].len() > 200_000);
    let r = run_with_small_disk(&[
        "lander",
        "simulate",
        "--preset",
        "paper-50mps",
        "--seed",
        "2",
        "--out",
        &o,
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("File too large") && !err.contains("panicked"),
        "{err}"
    );
    assert_unchanged(&out, &before, "the previous outputs must be untouched");
    assert!(
        staging_leftovers(&d).is_empty(),
        "{:?}",
        staging_leftovers(&d)
    );
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_lander_simulate_into_an_existing_directory_replaces_its_files_and_keeps_the_others() {
    let d = tmpdir("sim-fill");
    let out = d.join("out");
    fs::create_dir_all(&out).unwrap();
    fs::write(out.join("notes.txt"), "mine").unwrap();
    fs::write(out.join("summary.json"), "stale").unwrap();
    let o = out.display().to_string();
    let r = ok(&[
        "lander",
        "simulate",
        "--preset",
        "paper-50mps",
        "--out",
        &o,
        "--json",
    ]);
    let summary = common::last_json(&r.stdout);
    assert_eq!(fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    let written: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(written["seed"], summary["seed"]);
    for f in summary["files"].as_array().unwrap() {
        assert!(out.join(f.as_str().unwrap()).is_file(), "{f}");
    }
    assert!(
        staging_leftovers(&d).is_empty(),
        "{:?}",
        staging_leftovers(&d)
    );
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_transit_simulate_that_fails_midway_leaves_the_previous_outputs_intact() {
    let d = tmpdir("tsim-fails");
    let out = d.join("out");
    let o = out.display().to_string();
    ok(&["transit", "simulate", "--preset", "paper", "--out", &o]);
    let before = snapshot(&out);
    assert!(before[Path::new("echoes.csv")].len() > 200_000);
    let r = run_with_small_disk(&[
        "transit", "simulate", "--preset", "paper", "--seed", "2", "--out", &o,
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert_unchanged(&out, &before, "the previous outputs must be untouched");
    assert!(
        staging_leftovers(&d).is_empty(),
        "{:?}",
        staging_leftovers(&d)
    );
    // The default --out is the working directory: a successful run fills it.
    let r = Command::new(bin())
        .args(["transit", "simulate", "--preset", "paper", "--seed", "3"])
        .current_dir(&out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(snapshot(&out) != before, "the third run replaces the files");
    assert!(
        staging_leftovers(&d).is_empty(),
        "{:?}",
        staging_leftovers(&d)
    );
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_analyze_that_cannot_write_one_file_leaves_the_previous_outputs_intact() {
    let d = tmpdir("analyze-fails");
    // lander analyze success writes success_sigma_rel.svg, success_altitude.svg and
    // success.csv; a directory where the CSV goes makes the run fail after the figures.
    let out = d.join("out");
    let o = out.display().to_string();
    let args = |seed: &str| {
        strings(&[
            "lander", "analyze", "success", "--trials", "100", "--seed", seed, "--out", &o,
        ])
    };
    let first = Command::new(bin()).args(args("3")).output().unwrap();
    assert!(first.status.success());
    fs::remove_file(out.join("success.csv")).unwrap();
    fs::create_dir(out.join("success.csv")).unwrap();
    fs::write(out.join("success.csv").join("inner"), "user data").unwrap();
    let before = snapshot(&out);
    let r = Command::new(bin()).args(args("4")).output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("success.csv") && !err.contains("panicked"),
        "{err}"
    );
    assert_unchanged(&out, &before, "no mix of old and new figures");
    assert!(
        staging_leftovers(&d).is_empty(),
        "{:?}",
        staging_leftovers(&d)
    );
    // transit analyze: the same, through a file where the output directory goes.
    let t = d.join("t");
    fs::write(&t, "not a directory").unwrap();
    let r = Command::new(bin())
        .args(["transit", "analyze", "sensitivity", "--out"])
        .arg(&t)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert_eq!(fs::read_to_string(&t).unwrap(), "not a directory");
    assert!(
        staging_leftovers(&d).is_empty(),
        "{:?}",
        staging_leftovers(&d)
    );
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_montecarlo_result_that_cannot_be_written_leaves_no_temporary_file() {
    let d = tmpdir("mc-out-fails");
    let part = d.join("part.json");
    fs::write(&part, "previous").unwrap();
    let p = part.display().to_string();
    let r = run_with_file_limit(
        "1",
        &[
            "lander",
            "montecarlo",
            "--preset",
            "paper-50mps",
            "--descents",
            "1",
            "--seed",
            "1",
            "--out",
            &p,
        ],
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert_eq!(fs::read_to_string(&part).unwrap(), "previous");
    let names: Vec<String> = fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["part.json"], "a partial temporary file was left");
    fs::remove_dir_all(&d).unwrap();
}
