//! The landing radar's studies (`radnav lander analyze STUDY`): its error analysis and the
//! seed's figures (SPEC A.2, A.4, A.7) as [`Study`] values, from `radnav_lander::analysis`,
//! the descent engine and the statistical trial.
//!
//! - [`unambiguous`]: n_max and the unambiguous range of every rotation pair and of the
//!   triple (SPEC A.7.1);
//! - [`success`]: failure probability of `seed`, `crt` and `ml` against σ_rel and against
//!   altitude, Monte Carlo beside the SPEC A.4 formulas;
//! - [`descent`]: the seed's Fig. 1 and 3–7 (SPEC A.7.2), from the 2 m/s and 50 m/s
//!   descents, figures built in memory by [`radnav_io::simulate::DescentRecorder`];
//! - [`trial`]: the statistical trial of the seed's resolver (SPEC A.7.3), the report's
//!   live run.

pub mod descent;
pub mod success;
pub mod trial;
pub mod unambiguous;

use crate::{Error, Study, StudyOption};
use radnav_io::lander::presets::{preset, PRESETS};
use radnav_io::lander::scenario::Scenario;
use radnav_lander::ambiguity::seed::SeedParams;
use radnav_lander::descent::{DescentParams, ResolverParams};
use std::path::Path;

/// The studies of `radnav lander analyze`, in report order.
pub const STUDIES: &[&str] = &["unambiguous-range", "success", "descent"];

/// What a study runs on and how much work it may do.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The preset whose instrument, noise and resolver settings are analysed
    /// (`unambiguous-range`, `success`). `descent` always flies both `paper-2mps` and
    /// `paper-50mps` (the seed's Fig. 1, 3–6 and Fig. 7), whatever this says.
    pub preset: String,
    /// The seed of every random stream (Monte Carlo and descents).
    pub seed: u64,
    /// `success`: Monte Carlo trials per point and method.
    pub trials: u64,
}

impl Default for Options {
    /// paper-2mps, seed 1, 20 000 trials per point (the `success` study resolves
    /// 19 points × 3 methods × 20 000 epochs in about a second in a release build).
    fn default() -> Self {
        Self {
            preset: "paper-2mps".into(),
            seed: 1,
            trials: 20_000,
        }
    }
}

/// Run one study by name (one of [`STUDIES`]).
pub fn study(name: &str, opts: &Options) -> Result<Study, Error> {
    match name {
        "unambiguous-range" => unambiguous::study(opts),
        "success" => success::study(opts),
        "descent" => descent::study(opts),
        other => Err(Error::option(
            StudyOption::Study,
            format!(
                "unknown lander study {other:?}; valid studies: {}",
                STUDIES.join(", ")
            ),
        )),
    }
}

/// A preset's scenario and its SI parameters, with the seed overridden.
pub(crate) fn load_preset(name: &str, seed: u64) -> Result<(Scenario, DescentParams), Error> {
    let p = preset(name).ok_or_else(|| {
        Error::option(
            StudyOption::Preset,
            format!(
                "no preset {name:?}; presets: {}",
                PRESETS.map(|p| p.name).join(", ")
            ),
        )
    })?;
    let source = format!("preset:{name}");
    let mut sc = Scenario::parse(p.text, &source)?;
    sc.seed = seed;
    let params = sc.to_params(p.text, &source, Path::new("."))?;
    Ok((sc, params))
}

/// The seed-scan settings (k, Δ, D̃) of a scenario; an `ml` scenario gives its D̃ and the
/// seed's k = 4, Δ = 0.05.
pub(crate) fn seed_settings(p: &DescentParams) -> (i64, f64, f64) {
    match p.processing.resolver {
        ResolverParams::Seed {
            k,
            delta,
            max_range_m,
        } => (k, delta, max_range_m),
        ResolverParams::Ml { max_range_m, .. } => {
            (SeedParams::PAPER.k, SeedParams::PAPER.delta, max_range_m)
        }
    }
}

/// A number with about four significant digits (scientific when tiny or huge), "n/a"
/// when not finite.
pub(crate) fn fmt_g(x: f64) -> String {
    if !x.is_finite() {
        "n/a".into()
    } else if x == 0.0 {
        "0".into()
    } else if x.abs() < 1e-3 || x.abs() >= 1e6 {
        format!("{x:.3e}")
    } else {
        let dec = (3 - x.abs().log10().floor() as i32).clamp(0, 6) as usize;
        format!("{x:.dec$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Verdict;

    fn band(lo: f64, max: f64) -> descent::Row {
        descent::Row {
            descent: "2mps",
            preset: "p".into(),
            band_lo_m: lo,
            band_hi_m: lo + 500.0,
            slots: 1,
            measurements: 1,
            resolution_errors: 0,
            pair_resolutions: 1,
            range_err_rms_m: max / 3.0,
            range_err_max_m: max,
            range_err_mean_m: 0.0,
            noise_model_rms_m: 1.0,
            residue_disagreement_max_m: 0.0,
        }
    }

    #[test]
    fn the_450_m_verdict_reads_the_bands_from_4000_m_up() {
        let rows = [band(3000.0, 900.0), band(4000.0, 120.0)];
        let a = descent::assess(&rows).unwrap();
        assert_eq!(a.verdict, Verdict::NotReproduced);
        assert!(a.reason.contains("120 m"), "{}", a.reason);
        let a = descent::assess(&[band(4000.0, 430.0)]).unwrap();
        assert_eq!(a.verdict, Verdict::Reproduced);
        assert!(descent::assess(&[band(0.0, 1.0)]).is_err());
    }

    #[test]
    fn the_n_max_verdict_reads_the_f1_f2_row() {
        let st = study("unambiguous-range", &Options::default()).unwrap();
        assert_eq!(st.assessment.verdict, Verdict::Reproduced);
        assert!(st.assessment.reason.contains("n_max = 3"));
        assert_eq!(st.rows.get(0, "n_max").as_f64(), Some(3.0));
    }

    #[test]
    fn fmt_g_prints_no_nan() {
        assert_eq!(fmt_g(f64::NAN), "n/a");
        assert_eq!(fmt_g(12.345678), "12.35");
    }
}
