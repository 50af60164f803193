//! `descent`: the seed's Fig. 1 and 3–7 (SPEC A.7.2) from the 2 m/s and 50 m/s descents,
//! with the range error by altitude band. The figures are drawn in memory by the same
//! [`DescentRecorder`] as `radnav lander simulate`'s, under the names of
//! [`radnav_io::figures`].

use super::{fmt_g, load_preset, Options};
use crate::table::Table;
use crate::{row, Assessment, Error, Study, StudyFile, Verdict};
use radnav_io::figures::{self, DescentFigure, FigureName, Reproduction};
use radnav_io::simulate::{BandStats, DescentRecorder};
use radnav_lander::analysis::{BandAccumulator, BandSummary};
use radnav_lander::descent::{
    standard_resolver, CycleRecord, Descent, DescentOutcome, DescentSink, SlotRecord,
};
use serde_json::{json, Value};

const STUDY: &str = "lander/descent";

/// One altitude band of one descent (correctly resolved slots; resolution errors counted
/// apart).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// `2mps` or `50mps`.
    pub descent: &'static str,
    /// The scenario's name.
    pub preset: String,
    /// The band's lower altitude, m.
    pub band_lo_m: f64,
    /// The band's upper altitude, m.
    pub band_hi_m: f64,
    /// Slots in the band (all beams).
    pub slots: u64,
    /// Measured slots.
    pub measurements: u64,
    /// Wrong integers.
    pub resolution_errors: u64,
    /// Pair resolutions.
    pub pair_resolutions: u64,
    /// RMS range error, m.
    pub range_err_rms_m: f64,
    /// Largest absolute range error, m.
    pub range_err_max_m: f64,
    /// Mean range error, m.
    pub range_err_mean_m: f64,
    /// The noise model's RMS σ over the same slots, m.
    pub noise_model_rms_m: f64,
    /// The largest disagreement ε2 − ε1 of a pair's two residues, m.
    pub residue_disagreement_max_m: f64,
}
row!(Row {
    descent,
    preset,
    band_lo_m,
    band_hi_m,
    slots,
    measurements,
    resolution_errors,
    pair_resolutions,
    range_err_rms_m,
    range_err_max_m,
    range_err_mean_m,
    noise_model_rms_m,
    residue_disagreement_max_m,
});

impl Row {
    fn of(descent: &'static str, preset: &str, b: &BandSummary) -> Self {
        Row {
            descent,
            preset: preset.to_string(),
            band_lo_m: b.lo_m,
            band_hi_m: b.hi_m,
            slots: b.slots,
            measurements: b.measurements,
            resolution_errors: b.resolution_errors,
            pair_resolutions: b.pair_resolutions,
            range_err_rms_m: b.range_err_rms_m,
            range_err_max_m: b.range_err_max_m,
            range_err_mean_m: b.range_err_mean_m,
            noise_model_rms_m: b.noise_rms_m,
            residue_disagreement_max_m: b.residue_disagreement_max_m,
        }
    }
}

/// The seed's "about 450 m near 4000 m": the largest range error of the bands from
/// 4000 m up, over both descents, within 100 m of 450 m.
pub fn assess(rows: &[Row]) -> Result<Assessment, Error> {
    let top = rows
        .iter()
        .filter(|r| r.band_lo_m >= 4000.0)
        .map(|r| r.range_err_max_m)
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max);
    if !top.is_finite() {
        return Err(Error::incomplete(
            STUDY,
            "no band from 4000 m up with a range error",
        ));
    }
    Ok(if (top - 450.0).abs() <= 100.0 {
        Assessment::new(
            Verdict::Reproduced,
            format!("largest range error from 4000 m up is {top:.0} m, near the seed's 450 m"),
        )
    } else {
        Assessment::new(
            Verdict::NotReproduced,
            format!("largest range error from 4000 m up is {top:.0} m, not about 450 m (the seed's 450 m is the disagreement of two residues)"),
        )
    })
}

/// Forwards every record to two sinks.
struct Tee<'a, A: DescentSink, B: DescentSink> {
    a: &'a mut A,
    b: &'a mut B,
}

impl<A: DescentSink, B: DescentSink> DescentSink for Tee<'_, A, B> {
    fn slot(&mut self, r: &SlotRecord) {
        self.a.slot(r);
        self.b.slot(r);
    }
    fn cycle(&mut self, c: &CycleRecord) {
        self.a.cycle(c);
        self.b.cycle(c);
    }
}

/// One flown descent: band summaries, the simulate summary and statistics, and the
/// figures asked for (kind, SVG).
struct Flown {
    name: String,
    bands: Vec<BandSummary>,
    outcome: DescentOutcome,
    overall: BandStats,
    summary: Value,
    svgs: Vec<(DescentFigure, String)>,
}

const BAND_EDGES_M: [f64; 12] = [
    0.0, 1.0, 10.0, 50.0, 90.0, 110.0, 200.0, 600.0, 1000.0, 2000.0, 3000.0, 4000.0,
];

fn fly(preset_name: &str, seed: u64, figures: &[DescentFigure]) -> Result<Flown, Error> {
    let (sc, params) = load_preset(preset_name, seed)?;
    let top = params.trajectory.start_altitude_m;
    let mut edges: Vec<f64> = BAND_EDGES_M.iter().copied().filter(|e| *e < top).collect();
    edges.push(top);
    let noise = params.noise.range;
    let mut bands = BandAccumulator::new(&edges, move |d, l| noise.sigma_m(d, l))?;
    let descent = Descent::new(params, &standard_resolver)?;
    let mut recorder = DescentRecorder::new(&descent);
    let outcome = descent.run(
        seed,
        0,
        &mut Tee {
            a: &mut recorder,
            b: &mut bands,
        },
    )?;
    let sim = recorder.finish(
        &descent,
        &outcome,
        &sc,
        seed,
        &format!("preset:{preset_name}"),
    );
    let svgs = figures
        .iter()
        .map(|&kind| match sim.figure(kind) {
            Some(f) => Ok((kind, f.plot.to_svg())),
            None => {
                let file = kind.name(figures::reproduction(descent.params())).file;
                Err(Error::incomplete(
                    STUDY,
                    format!(
                        "preset {preset_name}: figure {file}: {}",
                        sim.not_written_reason(file).unwrap_or("not drawn")
                    ),
                ))
            }
        })
        .collect::<Result<_, _>>()?;
    Ok(Flown {
        name: sc.name,
        bands: bands.summaries(),
        outcome,
        overall: recorder.overall().clone(),
        summary: sim.summary,
        svgs,
    })
}

fn band_of(f: &Flown, lo: f64) -> Option<&BandSummary> {
    f.bands.iter().find(|b| b.lo_m == lo && b.slots > 0)
}

/// Run the study.
pub fn study(opts: &Options) -> Result<Study, Error> {
    use DescentFigure as F;
    let d2 = fly(
        "paper-2mps",
        opts.seed,
        &[
            F::Residues,
            F::FractionalParts,
            F::Range,
            F::RangeByPair,
            F::RangeErrorTop,
            F::RangeErrorLow,
        ],
    )?;
    let d50 = fly("paper-50mps", opts.seed, &[F::Range, F::RangeError])?;
    let rows: Vec<Row> = [("2mps", &d2), ("50mps", &d50)]
        .into_iter()
        .flat_map(|(tag, f)| {
            f.bands
                .iter()
                .filter(|b| b.slots > 0)
                .map(move |b| Row::of(tag, &f.name, b))
        })
        .collect();
    let figures = study_figures(&d2, &d50);
    let (measured, difference) = sentences(&d2, &d50, opts.seed);
    let table = Table::of(&rows);
    Ok(Study {
        assessment: assess(&rows)?,
        name: "descent".into(),
        system: "lander".into(),
        title: "Descents at 2 m/s and 50 m/s: residues, the scan's fractional parts, resolved \
                range and its error by altitude (seed Fig. 1, 3–7)"
            .into(),
        figures,
        tables: vec![StudyFile {
            name: "descent_bands.csv".into(),
            caption: "Range error by altitude band for both descents (correctly resolved \
                      slots; resolution errors counted apart)."
                .into(),
            contents: table.to_csv(),
        }],
        rows: table,
        seed_claim: "Seed 000 Fig. 1 and 3 (the residues on the four frequencies, the scan's \
                     fractional parts at 4000 m) and Fig. 4–7 (SPEC A.7.2): descents from 4500 m at 2 m/s (to the \
                     ground) and 50 m/s (to 500 m), σ_rel = 0.01, k = 4, Δ = 0.05: error up \
                     to about 450 m near 4000 m, about 1.5 m at 100 m after the switch to \
                     f4, centimetres near the ground; range restored without errors."
            .into(),
        measured,
        difference,
        parameters: json!({
            "presets": [d2.name, d50.name],
            "seed": opts.seed,
            "band_edges_m": BAND_EDGES_M,
            "note": "descent always flies paper-2mps and paper-50mps; --preset is not used",
            "errors_over": "correctly resolved slots (resolution errors counted apart)",
            "switch_to_final_2mps": d2.summary["switch_to_final"],
            "range_error_vs_axis_relative_mean_2mps": d2.overall.range_error_axis_rel.mean(),
            "range_error_vs_axis_relative_mean_50mps": d50.overall.range_error_axis_rel.mean(),
            "velocity_bias_mps_2mps": d2.summary["velocity_bias_mps"],
            "velocity_bias_mps_50mps": d50.summary["velocity_bias_mps"],
            "resolution_errors_by_pair_2mps": d2.summary["resolution_errors_by_pair"],
            "resolution_errors_by_pair_50mps": d50.summary["resolution_errors_by_pair"],
        }),
    })
}

/// A figure of the study: its name (by the descent it comes from) and its caption.
fn caption(r: Reproduction, kind: DescentFigure) -> (&'static FigureName, &'static str) {
    use DescentFigure as F;
    match (r, kind) {
        (Reproduction::Seed2mps, F::Residues) => (
            kind.name(r),
            "The residues B = (D + ε) mod L of every measurement on f1, f2, f3 and, below \
         the switch, f4, 2 m/s from 4500 m (all beams).",
        ),
        (Reproduction::Seed2mps, F::FractionalParts) => (
            kind.name(r),
            "The fractional parts δ of n̄1 (formula 8, k = 4) for every scan index x, for \
         the (f1, f2) pairs resolved near 4000 m in the 2 m/s descent; the candidate \
         the scan ranks first (smallest |δ|) marked.",
        ),
        (Reproduction::Seed2mps, F::Range) => (
            kind.name(r),
            "Resolved slant range against altitude, 2 m/s from 4500 m (all beams; wrong \
         resolutions marked), beside the pattern-mean and the geometric beam-axis \
         true range.",
        ),
        (Reproduction::Seed2mps, F::RangeByPair) => (
            kind.name(r),
            "Resolved range at 4000–4500 m coloured by the frequency pair it was resolved \
         from, 2 m/s, beside the true range (black: pattern mean; dashed: beam axis).",
        ),
        (Reproduction::Seed2mps, F::RangeErrorTop) => (
            kind.name(r),
            "Range error (resolved − pattern-mean range) at 4000–4500 m, 2 m/s, with ±1σ of \
         the noise model and the mean error against the geometric beam-axis range.",
        ),
        (Reproduction::Seed2mps, F::RangeErrorLow) => (
            kind.name(r),
            "Range error below 200 m (after the switch to f4), 2 m/s, down to the ground, \
         against the pattern-mean and (mean) the beam-axis range.",
        ),
        (_, F::Range) => (
            kind.name(r),
            "Resolved slant range against altitude, 50 m/s from 4500 m to 500 m, beside the \
         pattern-mean and the geometric beam-axis true range.",
        ),
        _ => (
            &figures::RANGE_ERROR_50MPS,
            "Range error against altitude for the 50 m/s descent (no seed figure), against \
         the pattern-mean and (mean) the beam-axis range.",
        ),
    }
}

/// The figures of both descents, named and captioned.
fn study_figures(d2: &Flown, d50: &Flown) -> Vec<StudyFile> {
    [(Reproduction::Seed2mps, d2), (Reproduction::Seed50mps, d50)]
        .iter()
        .flat_map(|(r, f)| {
            f.svgs.iter().map(|(kind, svg)| {
                let (name, caption) = caption(*r, *kind);
                StudyFile {
                    name: name.file.to_string(),
                    caption: caption.to_string(),
                    contents: svg.clone(),
                }
            })
        })
        .collect()
}

/// What the two descents measured, and how it differs from the seed, in sentences with
/// the deciding numbers.
fn sentences(d2: &Flown, d50: &Flown, seed: u64) -> (String, String) {
    let errs = |f: &Flown| f.outcome.resolution_errors();
    let axis_rel = |f: &Flown| f.overall.range_error_axis_rel.mean();
    let axis_pct = |f: &Flown| format!("{:.2} %", 100.0 * axis_rel(f));
    let vx_bias = |f: &Flown| {
        let vx = &f.overall.velocity_error_mps[0];
        format!("{:+.4} ± {:.4}", vx.mean(), vx.std_error())
    };
    let meas = |f: &Flown| f.bands.iter().map(|b| b.measurements).sum::<u64>();
    let cm = |x: f64| format!("{:.1} cm", 100.0 * x);
    let top = band_of(d2, 4000.0);
    let at100 = band_of(d2, 90.0);
    let ground = band_of(d2, 0.0);
    let switch_alt = d2.outcome.switch.map(|s| s.altitude_m);
    let measured = format!(
        "2 m/s (seed {seed}): at 4000–4500 m the range error is RMS {} m, max {} m, and the \
         two residues of a pair disagree by up to {} m (ε2 − ε1); at 90–110 m RMS {} m, max \
         {} m; below 1 m RMS {}, max {}; switch to f4 at {} m; {} resolution errors in {} \
         measurements. 50 m/s: at 4000–4500 m RMS {} m, max {} m, disagreement up to {} m; \
         {} resolution errors in {} measurements.",
        top.map_or("n/a".into(), |b| fmt_g(b.range_err_rms_m)),
        top.map_or("n/a".into(), |b| fmt_g(b.range_err_max_m)),
        top.map_or("n/a".into(), |b| fmt_g(b.residue_disagreement_max_m)),
        at100.map_or("n/a".into(), |b| fmt_g(b.range_err_rms_m)),
        at100.map_or("n/a".into(), |b| fmt_g(b.range_err_max_m)),
        ground.map_or("n/a".into(), |b| cm(b.range_err_rms_m)),
        ground.map_or("n/a".into(), |b| cm(b.range_err_max_m)),
        switch_alt.map_or("n/a".into(), |a| format!("{a:.0}")),
        errs(d2),
        meas(d2),
        band_of(d50, 4000.0).map_or("n/a".into(), |b| fmt_g(b.range_err_rms_m)),
        band_of(d50, 4000.0).map_or("n/a".into(), |b| fmt_g(b.range_err_max_m)),
        band_of(d50, 4000.0).map_or("n/a".into(), |b| fmt_g(b.residue_disagreement_max_m)),
        errs(d50),
        meas(d50),
        seed = seed,
    );
    let dis = top.map_or(f64::NAN, |b| b.residue_disagreement_max_m);
    let sig_top = top.map_or(f64::NAN, |b| b.noise_rms_m);
    let e100 = at100.map_or(f64::NAN, |b| b.range_err_max_m);
    let rms100 = at100.map_or(f64::NAN, |b| b.range_err_rms_m);
    let sig100 = at100.map_or(f64::NAN, |b| b.noise_rms_m);
    let seed100 = 1.5;
    let where100 = if seed100 < rms100 {
        format!("below the measured RMS ({} m)", fmt_g(rms100))
    } else if seed100 <= e100 {
        format!(
            "between the measured RMS ({} m) and the largest error ({} m) of the band, \
             about {:.1}σ of the noise model (σ ≈ {} m, 1 % of the ≈106 m slant range)",
            fmt_g(rms100),
            fmt_g(e100),
            seed100 / sig100,
            fmt_g(sig100)
        )
    } else {
        format!("above the largest measured error ({} m)", fmt_g(e100))
    };
    let ground_ok = ground.is_some_and(|b| b.range_err_max_m < 0.1);
    let difference = format!(
        "Near 4000 m: the seed's 450 m is ε2 − ε1, the disagreement of the two residues, not \
         the range error (which is ε of one residue, σ ≈ {} m there; its spread is √2·σ ≈ \
         {} m). The largest of the {} pair disagreements in 4000–4500 m is {} m here — {} \
         the seed's 450 m; ±225 m would be {:.1}σ of one residue, rare in one descent at \
         σ_rel = 0.01. At 100 m the seed's 1.5 m lies {where100}. {} Resolution errors: {} at \
         2 m/s and {} at 50 m/s; the seed claims none. One descent is too short to see the \
         rare (f1, f2) rounding failures of SPEC A.7.3 (of the order of 1 000 over 200 000 \
         four-beam descents, about 0.005 per descent; see the success study and `radnav \
         lander montecarlo`). The errors above are measured against the true \
         pattern-mean range (the range the instrument measures), so the beam pattern's bias \
         (SPEC A.3) is in that truth, not in the error: against the geometric beam-axis \
         range the resolved range is {} higher on average (2 m/s; {} at 50 m/s), about {:.0} m \
         at the 4789 m slant range of 4500 m; every range figure shows both truths. The \
         vertical velocity carries the pattern's range-rate bias the same way, uncorrected \
         because pattern calibration is off in both presets (as in the seed): mean vx error \
         {} m/s at 2 m/s and {} m/s at 50 m/s.",
        fmt_g(sig_top),
        fmt_g(std::f64::consts::SQRT_2 * sig_top),
        top.map_or(0, |b| b.pair_resolutions),
        fmt_g(dis),
        if dis.is_finite() && (dis - 450.0).abs() < 100.0 {
            "close to"
        } else if dis < 450.0 {
            "below"
        } else {
            "above"
        },
        225.0 / sig_top,
        if ground_ok {
            "Near the ground the error falls to centimetres, as the seed says."
        } else {
            "Near the ground the error does NOT fall to centimetres (see the 0–1 m row)."
        },
        errs(d2),
        errs(d50),
        axis_pct(d2),
        axis_pct(d50),
        4789.0 * axis_rel(d2),
        vx_bias(d2),
        vx_bias(d50),
    );
    (measured, difference)
}
