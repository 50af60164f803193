//! `radnav report`: the page is written, self-contained, and — opened in a real
//! headless browser — every figure decodes and the tables are there.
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

fn write_report(dir: &Path) -> Value {
    let out = radnav()
        .args(["report", "--quick", "--json", "--seed", "3", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "radnav report failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(s.lines().last().unwrap_or("")).unwrap()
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

#[test]
fn report_opens_in_a_headless_browser_with_every_figure_loaded() {
    let dir = std::env::temp_dir().join(format!("radnav-report-{}", std::process::id()));
    let summary = write_report(&dir);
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
    let out = std::process::Command::new(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--disable-background-networking",
            "--disable-extensions",
            "--no-first-run",
            "--virtual-time-budget=10000",
            "--dump-dom",
        ])
        .arg(format!("file://{}", index.display()))
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", browser.display()));
    assert!(
        out.status.success(),
        "{} failed: {}",
        browser.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let dom = String::from_utf8_lossy(&out.stdout);
    let images: usize = check_attr(&dom, "data-images")
        .unwrap_or_else(|| panic!("the page's load check did not run; DOM: {dom:.2000}"))
        .parse()
        .unwrap();
    let loaded: usize = check_attr(&dom, "data-loaded").unwrap().parse().unwrap();
    let tables: usize = check_attr(&dom, "data-tables").unwrap().parse().unwrap();
    assert_eq!(images, figures, "the browser saw another number of images");
    assert_eq!(
        loaded,
        images,
        "figures that did not decode: {}",
        check_attr(&dom, "data-failed").unwrap_or("?")
    );
    // The summary, one claims table per study, the timings.
    let studies = summary["studies"].as_array().unwrap().len();
    assert!(
        tables >= studies + 2,
        "{tables} tables for {studies} studies"
    );
    std::fs::remove_dir_all(&dir).unwrap();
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
    "fig-transit-signals-0",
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
