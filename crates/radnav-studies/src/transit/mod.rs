//! The transit radar's studies (`radnav transit analyze STUDY`): the seed 001 error
//! analysis (SPEC B.8) as [`Study`] values over the computations of
//! `radnav_transit::analysis`, the Cramér–Rao bound and the echo chain. Each study is one
//! file; its rows are the library's row types, listed column by column with [`row!`](crate::row!).

pub mod beamwidth;
pub mod filters;
pub mod interpolation;
pub mod sensitivity;
pub mod signals;
pub mod threshold;

pub(crate) use crate::table::Table;
pub(crate) use crate::{row, Assessment, Error, Study, StudyFile, StudyOption, Verdict};
pub(crate) use radnav_io::figures;
pub(crate) use radnav_io::svg::{palette, Plot, Series, Style};
pub(crate) use radnav_io::transit::echo_figure::processed_echoes_svg;
pub(crate) use radnav_transit::analysis::{self, SEED_FILTER_TABLE};
pub(crate) use radnav_transit::chain::FilterKind;
pub(crate) use radnav_transit::crb::{threshold_curve, PassBound};
pub(crate) use radnav_transit::scenario::Scenario;
pub(crate) use serde_json::{json, Value};
use std::path::PathBuf;

/// The studies of SPEC B.8, in report order.
pub const STUDIES: &[&str] = &[
    "sensitivity",
    "beamwidth",
    "threshold",
    "filters",
    "interpolation",
    "signals",
];

/// Options of a study. [`Default`]: preset `paper`, seed 1, and a budget under which each
/// study finishes in a few seconds in a release build on one core.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Transit preset name (used unless `scenario` is given).
    pub preset: String,
    /// A scenario file instead of the preset.
    pub scenario: Option<PathBuf>,
    /// Seed of the random streams.
    pub seed: u64,
    /// Simulated passes per point (`threshold`, `filters`).
    pub passes: usize,
    /// Monte Carlo draws per point (`sensitivity`) and sampling phases per point
    /// (`interpolation`).
    pub trials: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            preset: "paper".into(),
            scenario: None,
            seed: 1,
            passes: 50,
            trials: 2000,
        }
    }
}

fn load(opts: &Options) -> Result<Scenario, Error> {
    Ok(match &opts.scenario {
        Some(p) => radnav_io::transit::scenario::from_file(p)?,
        None => radnav_io::transit::presets::preset(&opts.preset)?,
    })
}

/// Run study `name` (one of [`STUDIES`]).
pub fn study(name: &str, opts: &Options) -> Result<Study, Error> {
    if !STUDIES.contains(&name) {
        return Err(Error::option(
            StudyOption::Study,
            format!(
                "unknown transit study {name:?}; valid studies: {}",
                STUDIES.join(", ")
            ),
        ));
    }
    if opts.passes == 0 {
        return Err(Error::option(StudyOption::Passes, "must be at least 1"));
    }
    if opts.trials == 0 {
        return Err(Error::option(StudyOption::Trials, "must be at least 1"));
    }
    let s = load(opts)?;
    let mut st = match name {
        "sensitivity" => sensitivity::study(&s, opts)?,
        "beamwidth" => beamwidth::study()?,
        "threshold" => threshold::study(&s, opts)?,
        "filters" => filters::study(&s, opts)?,
        "signals" => signals::study(&s, opts)?,
        _ => interpolation::study(&s, opts)?,
    };
    st.name = name.to_string();
    st.system = "transit".into();
    if let Value::Object(m) = &mut st.parameters {
        m.insert("scenario".into(), json!(s.name));
        m.insert("seed".into(), json!(opts.seed));
        m.insert("snr".into(), json!(s.signal.snr));
        m.insert("snr_db".into(), json!(20.0 * s.signal.snr.log10()));
    }
    Ok(st)
}

// ------------------------------------------------------------------------------------
// Helpers

/// The second SNR of the `threshold` and `filters` studies, as a multiple of the
/// scenario's: at the preset's SNR 14 a threshold of 0.1 (1.4 σ) lies on the Rician noise
/// floor (mean 1.25 σ), so those rows fail; at 4× the threshold is 5.6 σ.
pub const HIGH_SNR_FACTOR: f64 = 4.0;

pub(crate) fn with_snr(s: &Scenario, snr: f64) -> Scenario {
    let mut out = s.clone();
    out.signal.snr = snr;
    out
}

/// "x %", or "no track (N passes failed)" for an RMS with no pass behind it.
pub(crate) fn pct_or_failed(x: f64, failures: usize) -> String {
    if x.is_finite() {
        pct(x)
    } else {
        format!("no track ({failures} passes failed)")
    }
}

// The colour-blind-safe palette of every radnav figure (radnav_io::svg::palette).
pub(crate) const BLUE: &str = palette::BLUE;
pub(crate) const RED: &str = palette::VERMILLION;
pub(crate) const GREEN: &str = palette::BLUISH_GREEN;
pub(crate) const PURPLE: &str = palette::REDDISH_PURPLE;
pub(crate) const ORANGE: &str = palette::ORANGE;
pub(crate) const GREY: &str = palette::GREY;

/// A bound figure of a [`PassBound`] for a plot: its value, already in the plot's units.
pub(crate) type BoundField = fn(&PassBound) -> f64;

/// Cramér–Rao lines (docs/transit-crb.md) drawn in `style` over `thresholds` at each SNR:
/// one series per (label, field, colour) and SNR; a threshold without a bound (no
/// crossing) breaks the line.
pub(crate) fn crb_lines(
    s: &Scenario,
    snrs: &[f64],
    thresholds: &[f64],
    fields: &[(&str, BoundField, &str)],
    style: Style,
) -> Vec<Series> {
    let mut out = Vec::new();
    for &snr in snrs {
        let curve = threshold_curve(&with_snr(s, snr), thresholds);
        for &(name, f, c) in fields {
            let pts = curve
                .iter()
                .map(|(th, b)| (*th, b.as_ref().map_or(f64::NAN, f)))
                .collect();
            out.push(Series::new(
                format!("{name} Cramér–Rao bound, SNR {snr}"),
                pts,
                style,
                c,
            ));
        }
    }
    out
}

pub(crate) fn file(name: &str, caption: &str, contents: String) -> StudyFile {
    StudyFile {
        name: name.into(),
        caption: caption.into(),
        contents,
    }
}

pub(crate) fn pct(x: f64) -> String {
    format!("{:.3} %", 100.0 * x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_json_and_rows_show_the_same_columns() {
        let o = Options {
            passes: 1,
            trials: 20,
            ..Options::default()
        };
        for name in ["sensitivity", "beamwidth", "interpolation"] {
            let st = study(name, &o).unwrap();
            let csv = &st.tables[0].contents;
            assert_eq!(
                csv.lines().next().unwrap(),
                st.rows.columns.join(","),
                "{name}"
            );
            assert_eq!(csv.lines().count(), st.rows.len() + 1, "{name}");
            let j = st.to_json();
            let keys: Vec<&String> = j["rows"][0].as_object().unwrap().keys().collect();
            assert_eq!(keys.len(), st.rows.columns.len(), "{name}");
            assert!(!st.assessment.reason.is_empty(), "{name}");
        }
        let e = study("nope", &o).unwrap_err().to_string();
        assert!(
            e.contains("sensitivity") && e.contains("interpolation"),
            "{e}"
        );
    }
}
