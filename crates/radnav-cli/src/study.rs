//! What the analysis commands and `radnav report` share: the studies' errors worded with
//! the command line's flags, and a study printed for a terminal.

use radnav_studies::{Error, Study, StudyOption};

/// The flag that sets a study option.
pub fn option_flag(option: StudyOption) -> &'static str {
    match option {
        StudyOption::Study => "STUDY",
        StudyOption::Trials => "--trials",
        StudyOption::Passes => "--passes",
        StudyOption::Preset => "--preset",
        StudyOption::Descents => "--descents",
        StudyOption::Only => "--only",
        _ => "an option",
    }
}

/// A study error as the command line reports it: an option by its flag, a descent's
/// parameter by its scenario key ([`crate::params::scenario_error`]), anything else as
/// the library words it.
pub fn study_error(e: Error) -> anyhow::Error {
    match e {
        Error::InvalidOption { option, reason } => {
            anyhow::anyhow!("{}: {reason}", option_flag(option))
        }
        Error::Lander(e) => crate::params::scenario_error(e),
        other => anyhow::Error::new(other),
    }
}

/// A study for a terminal: the title, the `columns` of its rows (all when empty) as an
/// aligned table, and the seed's claim, the measurement and the difference.
pub fn text_summary(s: &Study, columns: &[&str]) -> String {
    let all: Vec<&str> = s.rows.columns.iter().map(String::as_str).collect();
    let cols = if columns.is_empty() {
        &all[..]
    } else {
        columns
    };
    format!(
        "{} — {}\n{}verdict:  {} ({})\nseed:     {}\nmeasured: {}\nnote:     {}\n",
        s.name,
        s.title,
        s.rows.to_text(cols),
        s.assessment.verdict.as_str(),
        s.assessment.reason,
        s.seed_claim,
        s.measured,
        s.difference
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_option_error_names_the_flag() {
        let e = radnav_studies::lander::study(
            "success",
            &radnav_studies::lander::Options {
                trials: 0,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert_eq!(study_error(e).to_string(), "--trials: must be at least 1");
    }
}
