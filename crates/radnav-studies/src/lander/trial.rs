//! `trial`: the statistical trial of the seed's resolver on paper-2mps (SPEC A.7.3), flown
//! in-process by the same [`TrialRunner`] as `radnav lander montecarlo`, against the
//! seed's claim of zero resolution errors.

use super::load_preset;
use crate::table::Table;
use crate::{row, Assessment, Error, Study, StudyFile, StudyOption, Verdict};
use radnav_io::lander::trial_summary::{trial_summary, TrialLabel};
use radnav_lander::schedule::Schedule;
use radnav_lander::trial::{Trial, TrialMethod, TrialRunner, TrialSetup};
use serde_json::json;
use std::ops::ControlFlow;
use std::time::Instant;

const STUDY: &str = "lander/trial";
const PRESET: &str = "paper-2mps";

/// One frequency pair's resolutions (the last row: every slot, f4 included).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The pair, older first (e.g. `f1f2`).
    pub pair: String,
    /// Resolutions.
    pub measurements: u64,
    /// Wrong integers.
    pub errors: u64,
    /// The SPEC A.4 pair formula's expected count.
    pub predicted_errors: f64,
}
row!(Row {
    pair,
    measurements,
    errors,
    predicted_errors
});

/// The full trial's figures, quoted from docs/REPRODUCTION.md (a run of hours).
pub const QUOTED: &str = "The full 200 000-descent four-beam trial measured 1 323 errors in 1.098e10 measurements, CI [1.14e-7, 1.27e-7] (docs/REPRODUCTION.md).";

/// What the trial flies: `descents` descents of paper-2mps with the seed's resolver,
/// four beams, on `threads` threads (0: every core; the counters do not depend on it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrialOptions {
    /// Descents flown.
    pub descents: u64,
    /// The trial's seed.
    pub seed: u64,
    /// Worker threads (0: every core).
    pub threads: usize,
}

/// Fly the trial and compare it with the seed's claim of zero errors.
pub fn study(opts: &TrialOptions) -> Result<Study, Error> {
    if opts.descents == 0 {
        return Err(Error::option(StudyOption::Descents, "must be at least 1"));
    }
    let descents = opts.descents;
    let (_, params) = load_preset(PRESET, opts.seed)?;
    let trial = Trial::new(TrialSetup {
        params,
        method: TrialMethod::Seed,
    })?;
    let runner = TrialRunner::new(&trial, opts.seed, opts.threads)?;
    let mut counts = trial.empty_counts();
    let t0 = Instant::now();
    runner.run(0..descents, &mut counts, &mut |_, _| {
        ControlFlow::Continue(())
    })?;
    let wall_s = t0.elapsed().as_secs_f64();
    let label = TrialLabel {
        scenario: &format!("preset:{PRESET}"),
        method: TrialMethod::Seed.as_str(),
        seed: opts.seed,
        beams: counts.beams.len(),
        noise_rel: None,
    };
    let slots = descents * trial.descent().slot_count();
    let v = trial_summary(&label, &counts, wall_s, runner.threads(), slots, None)?;
    let all = counts.try_sum_beams(0..counts.beams.len())?;
    let n_rot = all.pairs.len().saturating_sub(2);
    let mut rows: Vec<Row> = all
        .pairs
        .iter()
        .take(n_rot)
        .enumerate()
        .map(|(fo, pc)| Row {
            pair: format!(
                "{}{}",
                Schedule::label(fo),
                Schedule::label((fo + 1) % n_rot)
            ),
            measurements: pc.measurements,
            errors: pc.errors,
            predicted_errors: pc.predicted_errors(),
        })
        .collect();
    let predicted_all: f64 = rows.iter().map(|r| r.predicted_errors).sum();
    let f12 = rows
        .first()
        .cloned()
        .ok_or_else(|| Error::incomplete(STUDY, "the preset has no rotation pair"))?;
    rows.push(Row {
        pair: "all (f4 slots included)".into(),
        measurements: all.measurements,
        errors: all.resolution_errors,
        predicted_errors: predicted_all,
    });
    let errors = all.resolution_errors;
    let predicted = f12.predicted_errors;
    let measurements = all.measurements;
    let num = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    let table = Table::of(&rows);
    // Zero errors where SPEC A.4 predicts fewer than three says nothing either way: the
    // verdict then rests on the full trial, quoted (and marked so).
    let assessment = if errors > 0 {
        Assessment::new(
            Verdict::NotReproduced,
            format!(
                "{errors} resolution errors in {measurements} measurements of {descents} descents, not zero; {predicted:.1} predicted on (f1,f2) by SPEC A.4"
            ),
        )
    } else if predicted < 3.0 {
        Assessment::new(
            Verdict::NotReproduced,
            format!(
                "no error in this run's {descents} descents, where SPEC A.4 predicts {predicted:.2}: too few to tell; the full 200 000-descent trial finds 1 323 (quoted, docs/REPRODUCTION.md)"
            ),
        )
    } else {
        Assessment::new(
            Verdict::Reproduced,
            format!(
                "no resolution error in {measurements} measurements of {descents} descents, where SPEC A.4 predicts {predicted:.1}"
            ),
        )
    };
    let ci = &v["failure_rate_ci95"];
    let measured = format!(
        "`radnav lander montecarlo --preset paper-2mps --method seed --descents {descents} --seed {}`: {} descents (4 beams): {} resolution errors in {} measurements, failure rate {:.3e} (95 % CI [{:.2e}, {:.2e}]). On (f1,f2), where the Δ test decides, {} errors against {:.1} predicted by the SPEC A.4 pair formula; summed over all pairs the formula gives {:.1}, an upper bound for the seed's scan, which falls back on D_last on (f2,f3) and (f3,f1). Premature f4 switches: {}; {:.1} s on {} threads.",
        opts.seed,
        descents,
        errors,
        measurements,
        num("failure_rate"),
        ci[0].as_f64().unwrap_or(f64::NAN),
        ci[1].as_f64().unwrap_or(f64::NAN),
        f12.errors,
        f12.predicted_errors,
        predicted_all,
        v["premature_f4_switches"],
        num("wall_s"),
        v["threads"],
    );
    Ok(Study {
        name: "trial".into(),
        system: "lander".into(),
        title: "Statistical trial of the seed's resolver on paper-2mps".into(),
        figures: vec![],
        tables: vec![StudyFile {
            name: "trial.csv".into(),
            caption: "Measurements, resolution errors and predicted errors per frequency pair".into(),
            contents: table.to_csv(),
        }],
        rows: table,
        seed_claim: "200 000 descents from 4500 m at 2 m/s, 2 809 400 000 measurements, zero resolution errors (seed 000 §6).".into(),
        measured,
        difference: "Under the noise model of SPEC A.3 (σ_rel = 0.01) the seed's scan fails now and then on (f1,f2), where the Δ test decides, at the rate the A.4 pair formula predicts; zero errors in 2.8e9 measurements would bound the rate below 1.1e-9, which the model does not support. The seed's count of 14 047 measurements per descent is one beam at 0.160 s, not the 163.968 ms cycle (13 722).".into(),
        assessment,
        parameters: json!({"descents": descents, "seed": opts.seed, "method": "seed", "preset": "paper-2mps", "beams": 4, "summary": v}),
    })
}
