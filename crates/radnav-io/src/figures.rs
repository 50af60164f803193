//! The names of every figure radnav writes, in one table: the file name, the seed figure
//! it reproduces and its title.
//!
//! A figure that reproduces a seed figure is named after it, `seedSSS_figN_…` (seed 000
//! Fig. 4 is `seed000_fig4_…`); a figure of radnav's own studies has no seed prefix. The
//! descent figures of `radnav lander simulate` reproduce a seed figure only when the
//! scenario is the seed's descent ([`Reproduction`]): the same plot of another scenario is
//! radnav's own and carries the plain name.

use crate::lander::presets::preset;
use crate::lander::scenario::Scenario;
use radnav_lander::descent::DescentParams;
use std::path::Path;

/// One figure: its file, the seed figure it reproduces, its title.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FigureName {
    /// File name, no directory.
    pub file: &'static str,
    /// The seed figure reproduced, as `"SEED:N"` (`"000:4"` is seed 000 Fig. 4), or
    /// `None` for a figure of radnav's own.
    pub seed_figure: Option<&'static str>,
    /// The figure's title (what is plotted against what).
    pub title: &'static str,
}

impl FigureName {
    /// The seed figure as a reader writes it (`"seed 000 Fig. 4"`), or `None`.
    pub fn seed_reference(&self) -> Option<String> {
        self.seed_figure.map(|s| {
            let (seed, fig) = s.split_once(':').unwrap_or((s, ""));
            format!("seed {seed} Fig. {fig}")
        })
    }
}

const fn own(file: &'static str, title: &'static str) -> FigureName {
    FigureName {
        file,
        seed_figure: None,
        title,
    }
}

const fn seed(file: &'static str, seed_figure: &'static str, title: &'static str) -> FigureName {
    FigureName {
        file,
        seed_figure: Some(seed_figure),
        title,
    }
}

/// Which seed descent a simulated descent is, if any.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reproduction {
    /// Seed 000's descent at 2 m/s (Fig. 1, 3–6): the `paper-2mps` preset's parameters.
    Seed2mps,
    /// Seed 000's descent at 50 m/s (Fig. 7): the `paper-50mps` preset's parameters.
    Seed50mps,
    /// Any other scenario.
    Own,
}

/// Which seed descent `params` is: the parameters of the `paper-2mps` or `paper-50mps`
/// preset (whatever the random seed, which is not a parameter), or neither.
pub fn reproduction(params: &DescentParams) -> Reproduction {
    for (name, r) in [
        ("paper-2mps", Reproduction::Seed2mps),
        ("paper-50mps", Reproduction::Seed50mps),
    ] {
        let Some(p) = preset(name) else { continue };
        let same = Scenario::parse(p.text, name)
            .ok()
            .and_then(|sc| sc.to_params(p.text, name, Path::new(".")).ok())
            .is_some_and(|pp| &pp == params);
        if same {
            return r;
        }
    }
    Reproduction::Own
}

/// The figures of one simulated descent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DescentFigure {
    /// The residues (ambiguous ranges) of every frequency against altitude.
    Residues,
    /// The fractional parts δ of n̄1 of the seed's scan, every x, near 4000 m.
    FractionalParts,
    /// The resolved range against altitude.
    Range,
    /// The resolved range near the top of the descent, coloured by frequency pair.
    RangeByPair,
    /// The range error over the whole descent.
    RangeError,
    /// The range error over the top 500 m.
    RangeErrorTop,
    /// The range error below 200 m.
    RangeErrorLow,
    /// The relative range error.
    RelativeRangeError,
    /// The velocity error per cycle.
    VelocityError,
    /// The surface-angle error per cycle.
    AngleError,
}

impl DescentFigure {
    /// Every descent figure, in the order `simulate` writes them.
    pub const ALL: [DescentFigure; 10] = [
        DescentFigure::Residues,
        DescentFigure::FractionalParts,
        DescentFigure::Range,
        DescentFigure::RangeByPair,
        DescentFigure::RangeError,
        DescentFigure::RangeErrorTop,
        DescentFigure::RangeErrorLow,
        DescentFigure::RelativeRangeError,
        DescentFigure::VelocityError,
        DescentFigure::AngleError,
    ];

    /// The figure's name for a descent that is `r`.
    pub fn name(self, r: Reproduction) -> &'static FigureName {
        use DescentFigure as F;
        use Reproduction as R;
        match (self, r) {
            (F::Residues, R::Seed2mps) => &SEED000_FIG1_RESIDUES,
            (F::FractionalParts, R::Seed2mps) => &SEED000_FIG3_FRACTIONAL_PARTS,
            (F::Range, R::Seed2mps) => &SEED000_FIG4_RANGE,
            (F::Range, R::Seed50mps) => &SEED000_FIG7_RANGE_50MPS,
            (F::RangeByPair, R::Seed2mps) => &SEED000_FIG5_RANGE_BY_PAIR,
            (F::RangeErrorLow, R::Seed2mps) => &SEED000_FIG6_RANGE_ERROR_LOW,
            (F::Residues, _) => &RESIDUES,
            (F::FractionalParts, _) => &FRACTIONAL_PARTS,
            (F::Range, _) => &RANGE,
            (F::RangeByPair, _) => &RANGE_BY_PAIR,
            (F::RangeError, _) => &RANGE_ERROR,
            (F::RangeErrorTop, _) => &RANGE_ERROR_TOP,
            (F::RangeErrorLow, _) => &RANGE_ERROR_LOW,
            (F::RelativeRangeError, _) => &RELATIVE_RANGE_ERROR,
            (F::VelocityError, _) => &VELOCITY_ERROR,
            (F::AngleError, _) => &ANGLE_ERROR,
        }
    }
}

// --- seed 000: the landing radar -------------------------------------------------------

/// Seed 000 Fig. 1: the residues on the four frequencies.
pub const SEED000_FIG1_RESIDUES: FigureName = seed(
    "seed000_fig1_residues_vs_altitude.svg",
    "000:1",
    "Residues (ambiguous ranges) on the four frequencies against altitude",
);
/// Seed 000 Fig. 3: the fractional parts of n̄1 near 4000 m.
pub const SEED000_FIG3_FRACTIONAL_PARTS: FigureName = seed(
    "seed000_fig3_fractional_parts_4000m.svg",
    "000:3",
    "Fractional parts δ of n̄1 against the scan index x",
);
/// Seed 000 Fig. 4: the resolved range of the 2 m/s descent.
pub const SEED000_FIG4_RANGE: FigureName = seed(
    "seed000_fig4_range_vs_altitude.svg",
    "000:4",
    "Resolved range against altitude, 2 m/s from 4500 m",
);
/// Seed 000 Fig. 5: the resolved range at 4000–4500 m by frequency pair.
pub const SEED000_FIG5_RANGE_BY_PAIR: FigureName = seed(
    "seed000_fig5_range_by_pair_4000_4500m.svg",
    "000:5",
    "Resolved range at 4000–4500 m by frequency pair, 2 m/s",
);
/// Seed 000 Fig. 6: the range error at low altitude.
pub const SEED000_FIG6_RANGE_ERROR_LOW: FigureName = seed(
    "seed000_fig6_range_error_below_200m.svg",
    "000:6",
    "Range error below 200 m, 2 m/s",
);
/// Seed 000 Fig. 7: the resolved range of the 50 m/s descent.
pub const SEED000_FIG7_RANGE_50MPS: FigureName = seed(
    "seed000_fig7_range_vs_altitude.svg",
    "000:7",
    "Resolved range against altitude, 50 m/s from 4500 m to 500 m",
);

// --- radnav's own descent figures ----------------------------------------------------

/// The residues of any descent.
pub const RESIDUES: FigureName = own(
    "residues_vs_altitude.svg",
    "Residues (ambiguous ranges) on every frequency against altitude",
);
/// The seed scan's fractional parts of any descent.
pub const FRACTIONAL_PARTS: FigureName = own(
    "fractional_parts.svg",
    "Fractional parts δ of n̄1 against the scan index x",
);
/// The resolved range of any descent.
pub const RANGE: FigureName = own("range_vs_altitude.svg", "Resolved range against altitude");
/// The resolved range by frequency pair over the top 500 m of any descent.
pub const RANGE_BY_PAIR: FigureName = own(
    "range_by_pair_top_500m.svg",
    "Resolved range over the top 500 m by frequency pair",
);
/// The range error over the whole descent.
pub const RANGE_ERROR: FigureName = own(
    "range_error_vs_altitude.svg",
    "Range error against altitude, whole descent",
);
/// The range error over the top 500 m.
pub const RANGE_ERROR_TOP: FigureName =
    own("range_error_top_500m.svg", "Range error over the top 500 m");
/// The range error below 200 m of any descent.
pub const RANGE_ERROR_LOW: FigureName =
    own("range_error_below_200m.svg", "Range error below 200 m");
/// The relative range error.
pub const RELATIVE_RANGE_ERROR: FigureName = own(
    "relative_range_error.svg",
    "Relative range error against altitude",
);
/// The velocity error per cycle.
pub const VELOCITY_ERROR: FigureName = own(
    "velocity_error_vs_altitude.svg",
    "Velocity error against altitude (per cycle)",
);
/// The surface-angle error per cycle.
pub const ANGLE_ERROR: FigureName = own(
    "angle_error_vs_altitude.svg",
    "Surface-angle error against altitude (per cycle)",
);
/// `lander analyze descent`: the range error of the 50 m/s descent (no seed figure).
pub const RANGE_ERROR_50MPS: FigureName = own(
    "range_error_vs_altitude_50mps.svg",
    "Range error against altitude, 50 m/s from 4500 m to 500 m",
);

// --- radnav's own lander studies -------------------------------------------------------

/// `lander analyze success`: failure probability against σ_rel.
pub const SUCCESS_SIGMA_REL: FigureName = own(
    "success_sigma_rel.svg",
    "Ambiguity failure probability against relative range noise",
);
/// `lander analyze success`: failure probability against altitude.
pub const SUCCESS_ALTITUDE: FigureName = own(
    "success_altitude.svg",
    "Ambiguity failure probability against altitude",
);

// --- seed 001: the transit radar -------------------------------------------------------

/// Seed 001 Fig. 1: relative errors against the timing error.
pub const SEED001_FIG1_SENSITIVITY: FigureName = seed(
    "seed001_fig1_sensitivity.svg",
    "001:1",
    "Relative errors of V_f, μ and R against the relative timing error",
);
/// Seed 001 Fig. 2: the straight-line error against beam width.
pub const SEED001_FIG2_BEAMWIDTH: FigureName = seed(
    "seed001_fig2_beamwidth.svg",
    "001:2",
    "Straight-line approximation error E_t against beam width",
);
/// Seed 001 Fig. 3: relative errors against the threshold.
pub const SEED001_FIG3_THRESHOLD: FigureName = seed(
    "seed001_fig3_threshold.svg",
    "001:3",
    "Relative errors of V_f, Y0 and R against the threshold level",
);
/// Seed 001 Fig. 6 a: the model signal.
pub const SEED001_FIG6A_MODEL_SIGNAL: FigureName = seed(
    "seed001_fig6a_model_signal.svg",
    "001:6",
    "Model signal: beam pattern along the true track (noise-free)",
);
/// Seed 001 Fig. 6 b: the noisy signal after the narrow filter.
pub const SEED001_FIG6B_NARROW: FigureName = seed(
    "seed001_fig6b_narrow_filter.svg",
    "001:6",
    "Noisy envelope and narrow-filter output per channel, threshold and crossings",
);
/// Seed 001 Fig. 6 c: the noisy signal after the wide filter.
pub const SEED001_FIG6C_WIDE: FigureName = seed(
    "seed001_fig6c_wide_filter.svg",
    "001:6",
    "Noisy envelope and wide-filter output per channel, threshold and crossings",
);
/// Seed 001 Fig. 6 d: the noisy signal after the two filters with the sequential test.
pub const SEED001_FIG6D_DUAL: FigureName = seed(
    "seed001_fig6d_dual_filter.svg",
    "001:6",
    "Noisy envelope and dual-filter output per channel, threshold and crossings",
);

// --- radnav's own transit studies ------------------------------------------------------

/// `transit analyze filters` at the high SNR (the seed's table as a figure).
pub const FILTERS: FigureName = own(
    "filters.svg",
    "Relative duration error of raw, narrow, wide and dual filters against threshold",
);
/// `transit analyze filters` at the low SNR.
pub const FILTERS_SNR_LOW: FigureName = own(
    "filters-snr-low.svg",
    "Relative duration error of the filters against threshold, low SNR",
);
/// `transit analyze interpolation`.
pub const INTERPOLATION: FigureName = own(
    "interpolation.svg",
    "Crossing-time error of step, linear and Lagrange interpolation",
);

/// Every figure radnav writes.
pub const FIGURES: &[FigureName] = &[
    SEED000_FIG1_RESIDUES,
    SEED000_FIG3_FRACTIONAL_PARTS,
    SEED000_FIG4_RANGE,
    SEED000_FIG5_RANGE_BY_PAIR,
    SEED000_FIG6_RANGE_ERROR_LOW,
    SEED000_FIG7_RANGE_50MPS,
    RESIDUES,
    FRACTIONAL_PARTS,
    RANGE,
    RANGE_BY_PAIR,
    RANGE_ERROR,
    RANGE_ERROR_TOP,
    RANGE_ERROR_LOW,
    RELATIVE_RANGE_ERROR,
    VELOCITY_ERROR,
    ANGLE_ERROR,
    RANGE_ERROR_50MPS,
    SUCCESS_SIGMA_REL,
    SUCCESS_ALTITUDE,
    SEED001_FIG1_SENSITIVITY,
    SEED001_FIG2_BEAMWIDTH,
    SEED001_FIG3_THRESHOLD,
    SEED001_FIG6A_MODEL_SIGNAL,
    SEED001_FIG6B_NARROW,
    SEED001_FIG6C_WIDE,
    SEED001_FIG6D_DUAL,
    FILTERS,
    FILTERS_SNR_LOW,
    INTERPOLATION,
];

/// The table entry of a file name.
pub fn by_file(file: &str) -> Option<&'static FigureName> {
    FIGURES.iter().find(|f| f.file == file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_exactly_the_seed_figure_they_reproduce() {
        for f in FIGURES {
            match f.seed_figure {
                Some(s) => {
                    let (seed, fig) = s.split_once(':').expect("SEED:N");
                    // "001:6" is Fig. 6 a, b, c: the panel letters follow the number.
                    let prefix = format!("seed{seed}_fig{fig}");
                    assert!(f.file.starts_with(&prefix), "{} is not {prefix}…", f.file);
                    let rest = &f.file[prefix.len()..];
                    assert!(
                        rest.starts_with('_') || rest.starts_with(|c: char| c.is_ascii_lowercase()),
                        "{}",
                        f.file
                    );
                }
                None => assert!(!f.file.starts_with("seed"), "{}", f.file),
            }
            assert!(f.file.ends_with(".svg") && !f.title.is_empty());
        }
        // One file name per figure, and no two figures claim one seed figure twice under
        // one number unless they are panels of it.
        let mut files: Vec<&str> = FIGURES.iter().map(|f| f.file).collect();
        files.sort_unstable();
        files.dedup();
        assert_eq!(files.len(), FIGURES.len());
        assert_eq!(
            SEED000_FIG4_RANGE.seed_reference().as_deref(),
            Some("seed 000 Fig. 4")
        );
    }

    #[test]
    fn the_presets_are_the_seed_descents_and_an_edit_is_not() {
        let params = |text: &str| {
            Scenario::parse(text, "t")
                .unwrap()
                .to_params(text, "t", Path::new("."))
                .unwrap()
        };
        let p2 = preset("paper-2mps").unwrap().text;
        assert_eq!(reproduction(&params(p2)), Reproduction::Seed2mps);
        let p50 = preset("paper-50mps").unwrap().text;
        assert_eq!(reproduction(&params(p50)), Reproduction::Seed50mps);
        // Another seed and another name are the same descent; another rate is not.
        let renamed = p2
            .replace("seed = 1", "seed = 9")
            .replace("name = \"paper-2mps\"", "name = \"mine\"");
        assert_eq!(reproduction(&params(&renamed)), Reproduction::Seed2mps);
        let edited = p2.replace("descent_rate_mps = 2.0", "descent_rate_mps = 3.0");
        assert_ne!(edited, p2);
        assert_eq!(reproduction(&params(&edited)), Reproduction::Own);
    }

    #[test]
    fn a_descent_reproduces_a_seed_figure_only_when_it_is_the_seeds() {
        for f in DescentFigure::ALL {
            assert!(f.name(Reproduction::Own).seed_figure.is_none(), "{f:?}");
            assert!(by_file(f.name(Reproduction::Seed2mps).file).is_some());
        }
        assert_eq!(
            DescentFigure::Range
                .name(Reproduction::Seed2mps)
                .seed_figure,
            Some("000:4")
        );
        assert_eq!(
            DescentFigure::Range
                .name(Reproduction::Seed50mps)
                .seed_figure,
            Some("000:7")
        );
        // The 50 m/s descent stops at 500 m: its low-altitude figure is no seed figure.
        assert!(DescentFigure::RangeErrorLow
            .name(Reproduction::Seed50mps)
            .seed_figure
            .is_none());
        // Each seed 000 figure the descents reproduce is named by exactly one of them.
        for n in ["000:1", "000:3", "000:4", "000:5", "000:6", "000:7"] {
            let count = [Reproduction::Seed2mps, Reproduction::Seed50mps]
                .iter()
                .flat_map(|r| DescentFigure::ALL.map(|f| f.name(*r)))
                .filter(|f| f.seed_figure == Some(n))
                .count();
            assert_eq!(count, 1, "{n}");
        }
    }
}
