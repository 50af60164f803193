//! Element sets (step 1's input): TLE and OMM parsing, the mean elements' domain checks,
//! and the choice of one object from a file.

use super::{invalid, OrbitError};
use crate::Param;

/// One element set, ready to propagate.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementSet {
    pub(super) elements: sgp4::Elements,
    pub(super) constants: sgp4::Constants,
    /// UT1 − UTC for the Earth-rotation angle, s (0 unless set).
    pub(super) ut1_minus_utc_s: f64,
    /// Where it came from, `file:line`.
    pub source: String,
}

/// The largest |UT1 − UTC| accepted, s: the IERS keeps it below 0.9 s by leap seconds.
pub const UT1_MINUS_UTC_MAX_S: f64 = 0.9;

impl ElementSet {
    fn new(elements: sgp4::Elements, source: String) -> Result<Self, OrbitError> {
        let constants = sgp4::Constants::from_elements_afspc_compatibility_mode(&elements)
            .map_err(|e| OrbitError::File {
                source_name: source.clone(),
                message: format!("elements rejected by SGP4: {e}"),
            })?;
        Ok(Self {
            elements,
            constants,
            ut1_minus_utc_s: 0.0,
            source,
        })
    }

    /// The same set with UT1 − UTC = `seconds` for the sidereal time (IERS Bulletin A's
    /// DUT1 of the day; |DUT1| ≤ [`UT1_MINUS_UTC_MAX_S`]).
    pub fn with_ut1_minus_utc(self, seconds: f64) -> Result<Self, OrbitError> {
        if !(seconds.is_finite() && seconds.abs() <= UT1_MINUS_UTC_MAX_S) {
            return Err(invalid(
                Param::Ut1MinusUtc,
                format!(
                    "must be finite and within ±{UT1_MINUS_UTC_MAX_S} s (IERS keeps |UT1 - UTC| below that), got {seconds}"
                ),
            ));
        }
        Ok(Self {
            ut1_minus_utc_s: seconds,
            ..self
        })
    }

    /// UT1 − UTC used for the sidereal time, s.
    pub fn ut1_minus_utc_s(&self) -> f64 {
        self.ut1_minus_utc_s
    }

    /// The object's name (the 3LE title or OMM OBJECT_NAME), else `NORAD <id>`.
    pub fn name(&self) -> String {
        match &self.elements.object_name {
            Some(n) if !n.trim().is_empty() => n.trim().to_string(),
            _ => format!("NORAD {}", self.elements.norad_id),
        }
    }

    /// The NORAD catalogue number.
    pub fn norad_id(&self) -> u64 {
        self.elements.norad_id
    }

    /// The epoch, UTC, ISO 8601.
    pub fn epoch_utc(&self) -> String {
        format!(
            "{}Z",
            self.elements.datetime.format("%Y-%m-%dT%H:%M:%S%.6f")
        )
    }
}

/// One element SGP4 is given: its TLE field (line 2 columns), its OMM keyword, its value
/// and the interval it must lie in.
struct ElementCheck {
    tle_field: &'static str,
    omm_key: &'static str,
    value: f64,
    domain: &'static str,
    ok: bool,
}

/// The mean elements' domains: inclination in [0°, 180°], eccentricity in [0, 1), mean
/// motion > 0, the angles (right ascension of the ascending node, argument of perigee,
/// mean anomaly) in [0°, 360°), and every number finite. SGP4 propagates values outside
/// them without complaint (an inclination of 251.6° is an orbit of 108.4° with the node
/// turned round), so a set holding one is a typing or transcription error, refused with
/// the field named rather than silently flown.
fn element_checks(e: &sgp4::Elements) -> [ElementCheck; 9] {
    let angle = |v: f64| (0.0..360.0).contains(&v);
    [
        ElementCheck {
            tle_field: "inclination (line 2, columns 9-16)",
            omm_key: "INCLINATION",
            value: e.inclination,
            domain: "[0, 180] deg",
            ok: (0.0..=180.0).contains(&e.inclination),
        },
        ElementCheck {
            tle_field: "right ascension of the ascending node (line 2, columns 18-25)",
            omm_key: "RA_OF_ASC_NODE",
            value: e.right_ascension,
            domain: "[0, 360) deg",
            ok: angle(e.right_ascension),
        },
        ElementCheck {
            tle_field: "eccentricity (line 2, columns 27-33)",
            omm_key: "ECCENTRICITY",
            value: e.eccentricity,
            domain: "[0, 1)",
            ok: (0.0..1.0).contains(&e.eccentricity),
        },
        ElementCheck {
            tle_field: "argument of perigee (line 2, columns 35-42)",
            omm_key: "ARG_OF_PERICENTER",
            value: e.argument_of_perigee,
            domain: "[0, 360) deg",
            ok: angle(e.argument_of_perigee),
        },
        ElementCheck {
            tle_field: "mean anomaly (line 2, columns 44-51)",
            omm_key: "MEAN_ANOMALY",
            value: e.mean_anomaly,
            domain: "[0, 360) deg",
            ok: angle(e.mean_anomaly),
        },
        ElementCheck {
            tle_field: "mean motion (line 2, columns 53-63)",
            omm_key: "MEAN_MOTION",
            value: e.mean_motion,
            domain: "(0, inf) rev/day",
            ok: e.mean_motion.is_finite() && e.mean_motion > 0.0,
        },
        ElementCheck {
            tle_field: "B* drag term (line 1, columns 54-61)",
            omm_key: "BSTAR",
            value: e.drag_term,
            domain: "finite numbers",
            ok: e.drag_term.is_finite(),
        },
        ElementCheck {
            tle_field: "first derivative of the mean motion (line 1, columns 34-43)",
            omm_key: "MEAN_MOTION_DOT",
            value: e.mean_motion_dot,
            domain: "finite numbers",
            ok: e.mean_motion_dot.is_finite(),
        },
        ElementCheck {
            tle_field: "second derivative of the mean motion (line 1, columns 45-52)",
            omm_key: "MEAN_MOTION_DDOT",
            value: e.mean_motion_ddot,
            domain: "finite numbers",
            ok: e.mean_motion_ddot.is_finite(),
        },
    ]
}

/// The 1-based line of the `k`-th (0-based) occurrence of the JSON key `"key"` in `text`
/// (OMM records are flat objects, each with its keys once, in file order).
fn json_key_line(text: &str, key: &str, k: usize) -> Option<usize> {
    let pat = format!("\"{key}\"");
    let mut seen = 0;
    let mut from = 0;
    while let Some(i) = text[from..].find(&pat) {
        let at = from + i;
        from = at + pat.len();
        let escaped = text[..at].ends_with('\\');
        let is_key = text[from..].trim_start().starts_with(':');
        if escaped || !is_key {
            continue;
        }
        if seen == k {
            return Some(text[..at].matches('\n').count() + 1);
        }
        seen += 1;
    }
    None
}

/// Parse every element set of a file: TLEs (two-line, or three-line with a title line,
/// a leading `0 ` of the title dropped; blank lines and `#` comments skipped) or OMM
/// JSON (one object or an array, as CelesTrak's `FORMAT=json`). Errors name the file and
/// the line; checksums, the NORAD number of both lines (the `sgp4` parser) and the
/// elements' domains (inclination in [0°, 180°], eccentricity in [0, 1), mean motion > 0,
/// node, perigee and mean anomaly in [0°, 360°)) are checked, an element out of its domain
/// named by its field (TLE) or keyword (OMM).
pub fn parse_element_sets(text: &str, source_name: &str) -> Result<Vec<ElementSet>, OrbitError> {
    let head = text.trim_start();
    if head.starts_with('[') || head.starts_with('{') {
        return parse_omm(text, source_name);
    }
    if head.starts_with('<') || head.starts_with("CCSDS_OMM_VERS") {
        return Err(OrbitError::File {
            source_name: source_name.to_string(),
            message: "an OMM in XML or KVN; element sets are read as TLEs or OMM JSON (CelesTrak's FORMAT=json)".into(),
        });
    }
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end()))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .collect();
    let line_err = |line: usize, message: String| OrbitError::Line {
        source_name: source_name.to_string(),
        line,
        message,
    };
    let mut out = Vec::new();
    let mut title: Option<(usize, String)> = None;
    let mut i = 0;
    while i < lines.len() {
        let (n1, l1) = lines[i];
        if l1.starts_with("1 ") {
            let Some(&(n2, l2)) = lines.get(i + 1) else {
                return Err(line_err(
                    n1,
                    "TLE line 1 is not followed by a line 2".into(),
                ));
            };
            if !l2.starts_with("2 ") {
                return Err(line_err(
                    n2,
                    format!(
                        "expected TLE line 2 (starting `2 `) after line 1 at line {n1}, got `{l2}`"
                    ),
                ));
            }
            let name = title.take().map(|(_, t)| t);
            out.push(parse_tle(source_name, name, (n1, l1), (n2, l2))?);
            i += 2;
        } else if l1.starts_with("2 ") {
            return Err(line_err(n1, "TLE line 2 without a line 1 before it".into()));
        } else {
            if let Some((nt, t)) = &title {
                return Err(line_err(
                    *nt,
                    format!("title line `{t}` is not followed by TLE line 1 (line {n1} is `{l1}`)"),
                ));
            }
            let t = l1.trim();
            let t = t.strip_prefix("0 ").unwrap_or(t);
            title = Some((n1, t.to_string()));
            i += 1;
        }
    }
    if let Some((nt, t)) = title {
        return Err(line_err(
            nt,
            format!("title line `{t}` is not followed by TLE line 1"),
        ));
    }
    if out.is_empty() {
        return Err(OrbitError::File {
            source_name: source_name.to_string(),
            message: "no element set found".into(),
        });
    }
    Ok(out)
}

/// One TLE: its title, and its two lines with their 1-based line numbers in the file. The
/// checksum column, the `sgp4` parse and the elements' domains are checked, errors naming
/// the line.
fn parse_tle(
    source_name: &str,
    title: Option<String>,
    (n1, l1): (usize, &str),
    (n2, l2): (usize, &str),
) -> Result<ElementSet, OrbitError> {
    let line_err = |line: usize, message: String| OrbitError::Line {
        source_name: source_name.to_string(),
        line,
        message,
    };
    // Column 69 is the checksum digit; the sgp4 crate subtracts b'0' from it
    // unchecked, so anything else is refused here.
    for (n, l) in [(n1, l1), (n2, l2)] {
        if let Some(&c) = l.as_bytes().get(68).filter(|c| !c.is_ascii_digit()) {
            return Err(line_err(
                n,
                format!(
                    "column 69 (the checksum) must be a digit, got `{}`",
                    c.escape_ascii()
                ),
            ));
        }
    }
    let e = sgp4::Elements::from_tle(title, l1.as_bytes(), l2.as_bytes()).map_err(|e| {
        let msg = e.to_string();
        let at = if msg.contains("line 2") { n2 } else { n1 };
        line_err(at, msg)
    })?;
    if let Some(c) = element_checks(&e).into_iter().find(|c| !c.ok) {
        let at = if c.tle_field.contains("line 1") {
            n1
        } else {
            n2
        };
        return Err(line_err(
            at,
            format!("{} {} is outside {}", c.tle_field, c.value, c.domain),
        ));
    }
    ElementSet::new(e, format!("{source_name}:{n1}"))
}

fn parse_omm(text: &str, source_name: &str) -> Result<Vec<ElementSet>, OrbitError> {
    let err = |e: serde_json::Error| OrbitError::Line {
        source_name: source_name.to_string(),
        line: e.line(),
        message: format!("OMM JSON: {e}"),
    };
    let v: serde_json::Value = serde_json::from_str(text).map_err(err)?;
    let items = match v {
        serde_json::Value::Array(a) => a,
        o => vec![o],
    };
    let mut out = Vec::new();
    for (k, item) in items.into_iter().enumerate() {
        let e: sgp4::Elements = serde_json::from_value(item).map_err(|e| OrbitError::File {
            source_name: source_name.to_string(),
            message: format!("OMM record {}: {e}", k + 1),
        })?;
        if let Some(c) = element_checks(&e).into_iter().find(|c| !c.ok) {
            let message = format!(
                "OMM record {}: {} {} is outside {}",
                k + 1,
                c.omm_key,
                c.value,
                c.domain
            );
            return Err(match json_key_line(text, c.omm_key, k) {
                Some(line) => OrbitError::Line {
                    source_name: source_name.to_string(),
                    line,
                    message,
                },
                None => OrbitError::File {
                    source_name: source_name.to_string(),
                    message,
                },
            });
        }
        out.push(ElementSet::new(e, format!("{source_name}#{}", k + 1))?);
    }
    if out.is_empty() {
        return Err(OrbitError::File {
            source_name: source_name.to_string(),
            message: "no element set found".into(),
        });
    }
    Ok(out)
}

/// Pick one element set: by name (case-insensitive) or NORAD number; with `None` the file
/// must hold exactly one.
pub fn select(
    sets: Vec<ElementSet>,
    object: Option<&str>,
    source_name: &str,
) -> Result<ElementSet, OrbitError> {
    let names = || sets.iter().map(|s| s.name()).collect::<Vec<_>>().join(", ");
    match object {
        None if sets.len() == 1 => sets.into_iter().next().ok_or_else(|| OrbitError::File {
            source_name: source_name.to_string(),
            message: "no element set found".into(),
        }),
        None => Err(OrbitError::File {
            source_name: source_name.to_string(),
            message: format!(
                "holds {} element sets ({}); name one with `object`",
                sets.len(),
                names()
            ),
        }),
        Some(o) => {
            let want = o.trim();
            let id: Option<u64> = want.parse().ok();
            let all = names();
            sets.into_iter()
                .find(|s| s.name().eq_ignore_ascii_case(want) || Some(s.norad_id()) == id)
                .ok_or_else(|| OrbitError::File {
                    source_name: source_name.to_string(),
                    message: format!("no object {want:?} (holds: {all})"),
                })
        }
    }
}
