//! The report's page: one HTML document with every figure inline, and a small script
//! that, once the page has loaded, counts the figures that decoded and the tables
//! present, measures whether anything reaches past the window's right edge (wide tables
//! scroll inside their own box), and writes the results into `#radnav-check`; the
//! headless-browser test (radnav-cli's tests/report.rs) reads them back.

use super::{file_path, Item, Report, Section};
use crate::table::Table;
use crate::Verdict;
use std::fmt::Write as _;

/// Escape text for HTML.
pub(crate) fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => o.push(c),
        }
    }
    o
}

/// Standard base64 (RFC 4648, with padding), for data URIs.
pub fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        o.push(T[(n >> 18) as usize & 63] as char);
        o.push(T[(n >> 12) as usize & 63] as char);
        o.push(if chunk.len() > 1 {
            T[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        o.push(if chunk.len() > 2 {
            T[n as usize & 63] as char
        } else {
            '='
        });
    }
    o
}

/// The rows of a study as an HTML table, its columns in order.
fn rows_table(rows: &Table) -> String {
    let mut s = String::from("<table class=\"rows\"><thead><tr>");
    for c in &rows.columns {
        let _ = write!(s, "<th>{}</th>", esc(c));
    }
    s.push_str("</tr></thead><tbody>");
    for r in &rows.rows {
        s.push_str("<tr>");
        for c in r {
            let _ = write!(s, "<td>{}</td>", esc(&c.to_text()));
        }
        s.push_str("</tr>");
    }
    s.push_str("</tbody></table>");
    s
}

/// Text with `code` spans (the studies' prose marks commands and names so) as HTML.
fn inline(s: &str) -> String {
    // An unpaired backtick stays a backtick, escaped as text.
    if s.matches('`').count() % 2 == 1 {
        return esc(s);
    }
    let mut o = String::with_capacity(s.len() + 16);
    for (k, part) in s.split('`').enumerate() {
        if k % 2 == 1 {
            let _ = write!(o, "<code>{}</code>", esc(part));
        } else {
            o.push_str(&esc(part));
        }
    }
    o
}

/// A table in a box of its own that scrolls sideways when the table is wider than the
/// page (the page itself never does).
fn scroll(table: &str) -> String {
    format!("<div class=\"scroll\">{table}</div>")
}

const STYLE: &str = "*{box-sizing:border-box}
body{font-family:sans-serif;max-width:1100px;margin:0 auto;padding:1em;color:#222;line-height:1.45;overflow-wrap:anywhere}
h1{font-size:1.6em}h2{border-bottom:2px solid #0072b2;padding-bottom:.2em;margin-top:2em}h3{margin:1.6em 0 .2em}
.scroll{overflow-x:auto;max-width:100%;margin:.6em 0}
table{border-collapse:collapse;font-size:.88em}th,td{border:1px solid #ccc;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f0f4f8}table.summary,table.claims{width:100%}table.claims td:first-child{width:8.5em;font-weight:bold;overflow-wrap:normal}
table.rows td,table.rows th{white-space:nowrap}
figure{margin:1em 0}figure img{display:block;max-width:100%;height:auto;border:1px solid #ddd}figcaption{font-size:.9em;color:#444}
code{background:#f4f4f4;padding:0 .2em;overflow-wrap:anywhere}pre{overflow-x:auto;white-space:pre-wrap;font-size:.85em}
td.cmd code{display:block;margin:.2em 0}
details{margin:.5em 0}.meta{color:#555;font-size:.9em;margin:.2em 0 .6em}
.verdict{display:inline-block;padding:0 .45em;border-radius:.3em;font-weight:bold;white-space:nowrap;border:1px solid}
.v-reproduced{background:#d9f2ea;border-color:#009e73}.v-differs{background:#fdf0d5;border-color:#e69f00}
.v-not-reproduced{background:#fbe0d2;border-color:#d55e00}.v-no-claim{background:#eee;border-color:#999}
.quoted{font-style:italic}
@media (max-width:600px){body{padding:.5em}table{font-size:.8em}table.claims td:first-child{width:6.5em}}";

/// A verdict as a labelled badge (the word carries the meaning; the colour repeats it).
fn badge(v: Verdict) -> String {
    format!(
        "<span class=\"verdict v-{}\">{}</span>",
        v.as_str().replace(' ', "-"),
        v.as_str()
    )
}

/// The seed figures of an item as text, e.g. "seed 000 Fig. 4–7".
fn seed_label(sec: &Section, it: &Item) -> String {
    format!("{} {}", sec.id.replace("seed-", "seed "), it.seed_ref)
}

/// Render the page; figure ids are `fig-SYSTEM-STUDY-K`.
pub fn render(report: &Report) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>radnav reproduction report</title><style>{STYLE}</style></head><body>\n"
    );
    let _ = writeln!(
        h,
        "<h1>radnav reproduction report</h1><p class=\"meta\">radnav {} · seed {} · {} (<code>radnav report --seed {}{}</code>). The measured numbers, the figures and the tables were computed by the run that wrote this page; the seeds' claims, SPEC's predictions and the rows marked <em>quoted</em> cite the seeds, docs/SPEC.md and docs/REPRODUCTION.md.</p>",
        env!("CARGO_PKG_VERSION"),
        report.seed,
        if report.quick { "QUICK mode: reduced budgets, wider intervals" } else { "full budgets" },
        report.seed,
        if report.quick { " --quick" } else { "" }
    );
    // Summary table: one line per study, the verdict first.
    h.push_str("<h2 id=\"summary\">Summary</h2><p class=\"meta\">Verdicts: ");
    h.push_str(
        &Verdict::ALL
            .iter()
            .map(|v| badge(*v))
            .collect::<Vec<_>>()
            .join(" "),
    );
    h.push_str(" — the reason names the deciding numbers; each study below has the seed's claim, radnav's measurement and the commands that reproduce it.</p>");
    let mut summary = String::from("<table class=\"summary\"><thead><tr><th>seed figure</th><th>study</th><th>verdict</th><th>reason</th></tr></thead><tbody>");
    for sec in &report.sections {
        for it in &sec.items {
            let _ = write!(
                summary,
                "<tr><td>{}</td><td><a href=\"#{}-{}\">{}/{}</a></td><td>{}</td><td>{}</td></tr>",
                esc(&seed_label(sec, it)),
                esc(&it.study.system),
                esc(&it.study.name),
                esc(&it.study.system),
                esc(&it.study.name),
                badge(it.study.assessment.verdict),
                inline(&it.study.assessment.reason)
            );
        }
    }
    summary.push_str("</tbody></table>");
    h.push_str(&scroll(&summary));
    h.push('\n');
    for sec in &report.sections {
        let _ = writeln!(
            h,
            "<h2 id=\"{}\">{}</h2><p>{}</p>",
            esc(&sec.id),
            esc(&sec.title),
            inline(&sec.intro)
        );
        for it in &sec.items {
            let st = &it.study;
            let _ = write!(
                h,
                "<section class=\"study\" id=\"{sys}-{name}\"><h3>{title}</h3><p class=\"meta\">{seed} · <code>{sys}/{name}</code> · {badge}</p>",
                sys = esc(&st.system),
                name = esc(&st.name),
                title = esc(&st.title),
                seed = esc(&seed_label(sec, it)),
                badge = badge(it.study.assessment.verdict),
            );
            let mut claims = format!(
                "<table class=\"claims\"><tr><td>verdict</td><td>{} {}</td></tr><tr><td>seed claim</td><td>{}</td></tr><tr><td>radnav measured</td><td>{}</td></tr><tr><td>difference</td><td>{}</td></tr>",
                badge(it.study.assessment.verdict),
                inline(&it.study.assessment.reason),
                inline(&st.seed_claim),
                inline(&st.measured),
                inline(&st.difference),
            );
            if let Some(q) = &it.quoted {
                let _ = write!(
                    claims,
                    "<tr><td>quoted</td><td class=\"quoted\">{} (not computed by this run)</td></tr>",
                    inline(q)
                );
            }
            let _ = write!(
                claims,
                "<tr><td>reproduce</td><td class=\"cmd\">{}</td></tr></table>",
                it.reproduce
                    .iter()
                    .map(|c| format!("<code>{}</code>", esc(c)))
                    .collect::<String>()
            );
            h.push_str(&claims);
            for (k, f) in st.figures.iter().enumerate() {
                let _ = write!(
                    h,
                    "<figure id=\"fig-{}-{}-{k}\"><img alt=\"{}\" src=\"data:image/svg+xml;base64,{}\"><figcaption>{} <a href=\"{}\">{}</a></figcaption></figure>",
                    esc(&st.system),
                    esc(&st.name),
                    esc(&f.caption),
                    base64(f.contents.as_bytes()),
                    inline(&f.caption),
                    esc(&file_path(st, &f.name)),
                    esc(&f.name)
                );
            }
            if !st.rows.is_empty() {
                let open = if st.rows.len() <= 12 { " open" } else { "" };
                let _ = write!(
                    h,
                    "<details{open}><summary>numbers behind the figure ({} rows{})</summary>{}</details>",
                    st.rows.len(),
                    st.tables
                        .iter()
                        .map(|t| format!(", <a href=\"{}\">{}</a>", esc(&file_path(st, &t.name)), esc(&t.name)))
                        .collect::<String>(),
                    scroll(&rows_table(&st.rows))
                );
            }
            if !st.parameters.is_null() {
                let _ = write!(
                    h,
                    "<details><summary>parameters</summary><pre>{}</pre></details>",
                    esc(&serde_json::to_string_pretty(&st.parameters).unwrap_or_default())
                );
            }
            h.push_str("</section>\n");
        }
    }
    let mut timings =
        String::from("<table><thead><tr><th>study</th><th>wall time (s)</th></tr></thead><tbody>");
    for (n, t) in &report.timings {
        let _ = write!(timings, "<tr><td>{}</td><td>{t:.2}</td></tr>", esc(n));
    }
    timings.push_str("</tbody></table>");
    h.push_str("<h2 id=\"timings\">Run</h2>");
    h.push_str(&scroll(&timings));
    h.push('\n');
    h.push_str(CHECK_SCRIPT);
    h.push_str("</body></html>\n");
    h
}

/// The page's self-check (read back by the browser test): images decoded, tables
/// present, and anything reaching past the window's edges. An element inside a sideways
/// scrolling box is judged by its box; the contents of closed `<details>` are opened for
/// the measurement and closed again within the same script run, so nothing is drawn
/// differently.
const CHECK_SCRIPT: &str = r#"<div id="radnav-check"></div>
<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; });
  var c = document.getElementById('radnav-check');
  c.setAttribute('data-images', String(imgs.length));
  c.setAttribute('data-loaded', String(ok.length));
  c.setAttribute('data-tables', String(document.querySelectorAll('table').length));
  c.setAttribute('data-failed', imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); }).map(function (i) { return i.parentNode.id; }).join(' '));
  var closed = Array.prototype.slice.call(document.querySelectorAll('details:not([open])'));
  closed.forEach(function (d) { d.open = true; });
  var vw = document.documentElement.clientWidth;
  var bad = [];
  var boxes = 0;
  document.querySelectorAll('h1, h2, h3, p, table, figure, img, pre, code, summary, .scroll').forEach(function (e) {
    var box = e.parentElement && e.parentElement.closest('.scroll');
    if (box) { return; }
    boxes += 1;
    var r = e.getBoundingClientRect();
    if (r.width > 0 && (r.left < -0.5 || r.right > vw + 0.5)) {
      var id = e.id || (e.closest('[id]') || {}).id || '';
      bad.push(e.tagName.toLowerCase() + '#' + id + ' ' + Math.round(r.left) + '..' + Math.round(r.right));
    }
  });
  var sw = document.documentElement.scrollWidth;
  closed.forEach(function (d) { d.open = false; });
  c.setAttribute('data-viewport', String(vw));
  c.setAttribute('data-scroll-width', String(sw));
  c.setAttribute('data-measured', String(boxes));
  c.setAttribute('data-overflow', bad.join(' | '));
});
</script>
"#;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Cell;
    use crate::{Assessment, Study, StudyFile};

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o, "{i:?}");
        }
    }

    #[test]
    fn html_is_escaped() {
        assert_eq!(esc("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }

    #[test]
    fn page_has_one_figure_element_per_figure_and_the_claims() {
        let st = Study {
            name: "demo".into(),
            system: "transit".into(),
            title: "Demo <1>".into(),
            rows: Table {
                columns: vec!["x".into(), "y".into()],
                rows: vec![vec![Cell::Float(1.5), Cell::Float(2e-9)]],
            },
            assessment: Assessment::new(Verdict::Differs, "the `x` differs"),
            figures: vec![
                StudyFile {
                    name: "a.svg".into(),
                    caption: "A".into(),
                    contents: "<svg xmlns=\"http://www.w3.org/2000/svg\"/>".into(),
                },
                StudyFile {
                    name: "b.svg".into(),
                    caption: "B".into(),
                    contents: "<svg xmlns=\"http://www.w3.org/2000/svg\"/>".into(),
                },
            ],
            seed_claim: "claim".into(),
            measured: "measured".into(),
            difference: "difference".into(),
            ..Study::default()
        };
        let r = Report {
            sections: vec![Section {
                id: "seed-001".into(),
                title: "T".into(),
                intro: "I".into(),
                items: vec![Item {
                    seed_ref: "Fig. 1".into(),
                    seed_figures: vec!["001:1".into()],
                    study: st,
                    reproduce: vec!["radnav x --out radnav-repro/transit".into()],
                    quoted: None,
                }],
            }],
            seed: 1,
            quick: true,
            timings: vec![],
        };
        let h = render(&r);
        assert_eq!(h.matches("<figure ").count(), 2);
        assert!(h.contains("id=\"fig-transit-demo-1\""));
        assert!(h.contains("Demo &lt;1&gt;"));
        assert!(h.contains("2.0000e-9"));
        assert!(h.contains("<td>1.5</td>"));
        // Self-contained: nothing is fetched from a network.
        assert!(!h.contains("src=\"http") && !h.contains("href=\"http"));
    }
}
