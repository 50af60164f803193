//! `radnav report`: the page is written, self-contained, every study has a verdict and
//! reproduce commands that regenerate its files as pasted, and — opened in a real headless
//! browser at a phone's width (400 px) and a desktop's (1400 px) — every figure decodes,
//! the tables are there and nothing reaches past the window's edge (wide tables scroll in
//! their own box). Screenshots of both widths are left in the test's temporary directory.
//!
//! The browser is Debian's `chromium` (installed by `.ci/run`; `apt-get install chromium`
//! on a workstation), or the one named by `RADNAV_BROWSER`. Without a browser the page is
//! still written and checked, and the test says loudly on the terminal that the browser
//! part did not run, so that a newcomer's first `cargo test` passes; with
//! `RADNAV_REQUIRE_BROWSER` set (as `.ci/run` sets it) a missing browser is a failure, so
//! CI never passes without opening the page.

mod common;
use common::radnav;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn browser() -> Option<PathBuf> {
    if let Ok(b) = std::env::var("RADNAV_BROWSER") {
        return Some(PathBuf::from(b));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser", "google-chrome", "chrome"] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// `radnav report --quick --json --seed 3` into a directory of the test's, once per test
/// process (the tests share it and leave it in place for a look): the directory and the
/// summary line.
fn report() -> &'static (PathBuf, Value) {
    static REPORT: OnceLock<(PathBuf, Value)> = OnceLock::new();
    REPORT.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report");
        let _ = std::fs::remove_dir_all(&dir);
        let out = radnav()
            .args(["report", "--quick", "--json", "--seed", "3", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "radnav report failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s = String::from_utf8_lossy(&out.stdout);
        let summary = serde_json::from_str(s.lines().last().unwrap_or("")).unwrap();
        (dir, summary)
    })
}

/// The attribute `name` of the `<div id="radnav-check" …>` element in a dumped DOM.
fn check_attr<'a>(dom: &'a str, name: &str) -> Option<&'a str> {
    let start = dom.find("id=\"radnav-check\"")?;
    let tag_end = start + dom[start..].find('>')?;
    let tag = &dom[start..tag_end];
    let key = format!("{name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = i + tag[i..].find('"')?;
    Some(&tag[i..j])
}

/// Chromium's flags for a headless run that touches no network.
const HEADLESS: &[&str] = &[
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-dev-shm-usage",
    "--disable-background-networking",
    "--disable-extensions",
    "--no-first-run",
    "--hide-scrollbars",
    "--allow-file-access-from-files",
    "--virtual-time-budget=10000",
];

/// Run the browser on `page` in a window of `width` × `height` px with `extra` flags;
/// its stdout.
fn chromium(browser: &Path, page: &Path, width: u32, height: u32, extra: &[String]) -> String {
    let out = std::process::Command::new(browser)
        .args(HEADLESS)
        .arg(format!("--window-size={width},{height}"))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", browser.display()));
    assert!(
        out.status.success(),
        "{} failed: {}",
        browser.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A page beside index.html that shows it in a frame `width` px wide (headless Chromium
/// will not make a window narrower than 500 px) and copies the frame's check results into
/// its own `#radnav-check`, where `--dump-dom` sees them.
fn frame_page(dir: &Path, width: u32) -> PathBuf {
    let page = dir.join(format!("frame-{width}.html"));
    std::fs::write(
        &page,
        format!(
            r#"<!DOCTYPE html><html><head><meta charset="utf-8"><style>body{{margin:0}}iframe{{border:0;display:block}}</style></head><body>
<iframe id="frame" src="index.html" style="width:{width}px;height:2400px"></iframe>
<div id="radnav-check"></div>
<script>
document.getElementById('frame').addEventListener('load', function () {{
  var src = this.contentDocument.getElementById('radnav-check');
  var dst = document.getElementById('radnav-check');
  for (var i = 0; i < src.attributes.length; i++) {{
    var a = src.attributes[i];
    if (a.name.indexOf('data-') === 0) {{ dst.setAttribute(a.name, a.value); }}
  }}
}});
</script></body></html>
"#
        ),
    )
    .unwrap();
    page
}

/// `html` without the blocks from `open` to `close`.
fn strip_blocks(html: &str, open: &str, close: &str) -> String {
    let mut kept = String::new();
    let mut rest = html;
    while let Some(i) = rest.find(open) {
        kept.push_str(&rest[..i]);
        rest = rest[i..]
            .find(close)
            .map_or("", |j| &rest[i + j + close.len()..]);
    }
    kept.push_str(rest);
    kept
}

/// The page's visible text: tags, scripts and styles removed.
fn visible_text(html: &str) -> String {
    let h = strip_blocks(
        &strip_blocks(html, "<script", "</script>"),
        "<style",
        "</style>",
    );
    let mut text = String::new();
    let mut in_tag = false;
    for c in h.chars() {
        match c {
            '<' => in_tag = true,
            '>' => in_tag = false,
            _ if !in_tag => text.push(c),
            _ => {}
        }
    }
    text
}

#[test]
fn report_opens_in_a_headless_browser_with_every_figure_loaded() {
    let (dir, summary) = report();
    let index = dir.join("index.html");
    let html = std::fs::read_to_string(&index).unwrap();

    // Self-contained: no fetch from a network, every figure inline.
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    let figures = html.matches("<figure ").count();
    assert_eq!(figures as u64, summary["figures"].as_u64().unwrap());
    assert_eq!(
        html.matches("src=\"data:image/svg+xml;base64,").count(),
        figures
    );
    // Each of the seed's required figures has at least one figure on the page.
    for id in REQUIRED_FIGURES {
        assert!(
            html.contains(&format!("id=\"{id}")),
            "no figure {id} in the report"
        );
    }
    check_text(&html);

    let Some(browser) = browser() else {
        let how = "install Debian's chromium (apt-get install chromium) \
                   or set RADNAV_BROWSER to a Chromium-compatible binary";
        if std::env::var_os("RADNAV_REQUIRE_BROWSER").is_some() {
            panic!("no headless browser found (RADNAV_REQUIRE_BROWSER is set): {how}");
        }
        // Written to the terminal directly: libtest captures only the print macros.
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr().lock(),
            "\n*** report test: NOT opened in a browser (none found); the page was written \
             and checked, the browser check did not run: {how} ***\n"
        );
        return;
    };
    let shots = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report-screenshots");
    std::fs::create_dir_all(&shots).unwrap();
    let studies = summary["studies"].as_array().unwrap().len();
    for width in [400u32, 1400] {
        let page = frame_page(dir, width);
        let window = width + 20;
        let dom = chromium(&browser, &page, window, 900, &["--dump-dom".to_string()]);
        let attr = |name: &str| {
            check_attr(&dom, name)
                .unwrap_or_else(|| panic!("the page's load check did not run; DOM: {dom:.2000}"))
        };
        let count = |name: &str| -> usize { attr(name).parse().unwrap() };
        assert_eq!(
            count("data-images"),
            figures,
            "{width} px: the browser saw another number of images"
        );
        assert_eq!(
            count("data-loaded"),
            figures,
            "{width} px: figures that did not decode: {}",
            attr("data-failed")
        );
        // The summary, one claims table per study, the timings.
        let tables = count("data-tables");
        assert!(
            tables >= studies + 2,
            "{tables} tables for {studies} studies"
        );
        // Nothing is cut off: the page is no wider than the window, and every heading,
        // paragraph, table box, figure and code span lies within it.
        assert_eq!(count("data-viewport"), width as usize, "window width");
        assert!(
            count("data-scroll-width") <= width as usize,
            "{width} px: the page is {} px wide",
            attr("data-scroll-width")
        );
        assert!(
            count("data-measured") > 5 * studies,
            "too few elements measured"
        );
        assert_eq!(
            attr("data-overflow"),
            "",
            "{width} px: elements past the window's edge"
        );

        let png = shots.join(format!("report-{width}px.png"));
        let _ = std::fs::remove_file(&png);
        chromium(
            &browser,
            &page,
            window,
            2400,
            &[format!("--screenshot={}", png.display())],
        );
        let bytes =
            std::fs::read(&png).unwrap_or_else(|e| panic!("no screenshot {}: {e}", png.display()));
        assert!(
            bytes.starts_with(b"\x89PNG"),
            "{} is not a PNG",
            png.display()
        );
        // The PNG's width (IHDR) is the window's.
        let w = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
        assert_eq!(w, window, "screenshot width");
    }
    use std::io::Write as _;
    let _ = writeln!(
        std::io::stderr().lock(),
        "report test: screenshots in {}",
        shots.display()
    );
}

/// The page's text: Markdown code marks rendered, the banner true to what is computed,
/// the summary's verdict column, one seed reference per heading, the trial in seed 000 §6.
fn check_text(html: &str) {
    let text = visible_text(html);
    assert!(
        !text.contains('`'),
        "raw Markdown backticks on the page: {}",
        {
            let i = text.find('`').unwrap();
            &text[i.saturating_sub(80)..(i + 80).min(text.len())]
        }
    );
    assert!(
        !text.contains("every number on this page was computed"),
        "the banner claims every number is computed, but some are quoted"
    );
    assert!(
        html.contains("<td>quoted</td>"),
        "quoted numbers are not marked"
    );
    assert!(
        html.contains("<th>verdict</th><th>reason</th>"),
        "no verdict column"
    );
    for h3 in html.split("<h3>").skip(1) {
        let heading = &h3[..h3.find("</h3>").unwrap()];
        assert!(
            heading.matches("seed").count() <= 1,
            "a heading names the seed twice: {heading}"
        );
    }
    assert!(!text.contains("§5, statistical trial") && !text.contains("(seed 000 §5)"));
    assert!(text.contains("§6, statistical trial"));
}

#[test]
fn every_study_has_a_verdict_and_reproduce_commands_that_regenerate_its_files() {
    let (dir, _) = report();
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let studies = report["studies"].as_array().unwrap();
    assert_eq!(studies.len(), 10, "studies in the report");
    let reproduce_dir = report["reproduce_dir"].as_str().unwrap();
    let verdicts = ["reproduced", "differs", "not reproduced", "no claim"];
    let mut seen = std::collections::BTreeMap::new();
    for st in studies {
        let name = format!(
            "{}/{}",
            st["system"].as_str().unwrap(),
            st["study"].as_str().unwrap()
        );
        let v = st["verdict"]
            .as_str()
            .unwrap_or_else(|| panic!("{name}: no verdict"));
        assert!(verdicts.contains(&v), "{name}: verdict {v:?}");
        let reason = st["verdict_reason"].as_str().unwrap();
        assert!(
            !reason.is_empty() && !reason.contains('\n'),
            "{name}: reason {reason:?}"
        );
        let figs = st["seed_figures"]
            .as_array()
            .unwrap_or_else(|| panic!("{name}: no seed_figures"));
        for f in figs {
            let f = f.as_str().unwrap();
            assert!(
                f.starts_with("000:") || f.starts_with("001:"),
                "{name}: seed figure {f}"
            );
        }
        // Every file named after a seed figure (`seedSSS_figN…`) is listed in seed_figures.
        for file in st["files"].as_array().into_iter().flatten() {
            let base = file.as_str().unwrap().rsplit('/').next().unwrap();
            let Some(rest) = base.strip_prefix("seed") else {
                continue;
            };
            let (seed, fig) = rest.split_once("_fig").unwrap();
            let n: String = fig.chars().take_while(char::is_ascii_digit).collect();
            let id = format!("{seed}:{n}");
            assert!(
                figs.iter().any(|f| f.as_str() == Some(id.as_str())),
                "{name}: {base} reproduces {id}, not in seed_figures {figs:?}"
            );
        }
        let cmds = st["reproduce"]
            .as_array()
            .unwrap_or_else(|| panic!("{name}: no reproduce"));
        assert!(!cmds.is_empty(), "{name}: no reproduce command");
        seen.insert(name, v.to_string());
    }
    // The seed's three claims that radnav does not reproduce say so in the summary.
    for name in ["lander/descent", "lander/trial", "transit/filters"] {
        assert_eq!(seen[name], "not reproduced", "{name}");
    }
    assert_eq!(
        studies.iter().find(|s| s["study"] == "descent").unwrap()["seed_figures"],
        serde_json::json!(["000:1", "000:3", "000:4", "000:5", "000:6", "000:7"])
    );

    // Every command, exactly as printed, from a directory of its own with `radnav` on PATH.
    let bin = assert_cmd::cargo::cargo_bin("radnav");
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let cwd = dir.with_extension("repro");
    let _ = std::fs::remove_dir_all(&cwd);
    std::fs::create_dir_all(&cwd).unwrap();
    for st in studies {
        for cmd in st["reproduce"].as_array().unwrap() {
            let cmd = cmd.as_str().unwrap();
            assert!(
                cmd.contains(&format!("{reproduce_dir}/"))
                    || cmd.contains(&format!("--out {reproduce_dir}")),
                "{cmd}: writes under {reproduce_dir}"
            );
            let out = std::process::Command::new("bash")
                .args(["-c", cmd])
                .current_dir(&cwd)
                .env("PATH", &path)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "`{cmd}` failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        // The study's files, regenerated byte for byte at the same relative path.
        let files = st["files"].as_array().unwrap();
        assert!(!files.is_empty(), "{}: no files", st["study"]);
        for f in files {
            let f = f.as_str().unwrap();
            let want = std::fs::read(dir.join(f)).unwrap();
            let got = std::fs::read(cwd.join(reproduce_dir).join(f))
                .unwrap_or_else(|e| panic!("{f} not regenerated under {reproduce_dir}: {e}"));
            assert!(
                got == want,
                "{f}: the reproduce commands wrote other contents"
            );
        }
    }
    std::fs::remove_dir_all(&cwd).unwrap();
}

#[test]
fn report_only_runs_the_named_study_and_refuses_an_unknown_one() {
    let out = radnav()
        .args(["report", "--only", "lander/nope", "--out"])
        .arg(std::env::temp_dir().join("radnav-report-never"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("lander/nope") && err.contains("transit/signals"),
        "{err}"
    );
}

/// Figure ids (prefixes) that must be on the page: seed 000 Fig. 1 and 3–7 (descents),
/// seed 001 Fig. 1–3 and 6.
const REQUIRED_FIGURES: &[&str] = &[
    // seed 000 Fig. 1 (residues), 3 (fractional parts), 4 (range vs altitude, 2 m/s),
    // 5 (by frequency pair at 4000–4500 m), the errors there, 6 (low altitude), 7 (50 m/s):
    // the descent study's figures in that order. unambiguous-range is a table.
    "fig-lander-descent-0",
    "fig-lander-descent-1",
    "fig-lander-descent-2",
    "fig-lander-descent-3",
    "fig-lander-descent-4",
    "fig-lander-descent-5",
    "fig-lander-descent-6",
    "fig-lander-success-0",
    // seed 001 Fig. 1, 2, 3 and 6.
    "fig-transit-sensitivity-0",
    "fig-transit-beamwidth-0",
    "fig-transit-threshold-0",
    "fig-transit-filters-0",
    "fig-transit-interpolation-0",
    // seed 001 Fig. 6: the model signal, then the narrow, wide and dual filter panels.
    "fig-transit-signals-0",
    "fig-transit-signals-1",
    "fig-transit-signals-2",
    "fig-transit-signals-3",
];

#[test]
fn report_rejects_zero_descents() {
    let out = radnav()
        .args(["report", "--descents", "0", "--out"])
        .arg(std::env::temp_dir().join("radnav-report-never"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--descents"));
}
