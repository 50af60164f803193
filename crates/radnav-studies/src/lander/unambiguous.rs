//! `unambiguous-range`: n_max and the unambiguous range of every rotation pair and of
//! the triple (SPEC A.7.1), a table: four numbers on a categorical axis say nothing a row
//! does not say better.

use super::{load_preset, seed_settings, Options};
use crate::table::Table;
use crate::{row, Assessment, Error, Study, StudyFile, Verdict};
use radnav_lander::analysis::{unambiguous_ranges, UnambiguousRange};
use serde_json::json;
use std::fmt::Write as _;

/// One frequency set: a rotation pair (older frequency first) or the triple.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The set, e.g. `(f1, f2)`.
    pub pair: String,
    /// Whole longest half-wavelengths before the residues repeat: lcm(Γ)/Γ_max.
    pub n_max: i64,
    /// The unambiguous range n_max·L_max, m.
    pub range_m: f64,
    /// The set's half-wavelengths, m.
    pub half_wavelengths_m: Vec<f64>,
    /// The integer ratios Γ, as `a:b`.
    pub ratio: String,
    /// The common step M, m.
    pub step_m: f64,
    /// lcm(Γ)·M, m.
    pub lcm_m: f64,
    /// The seed's formula min/(max − min), for a pair.
    pub n_max_seed_formula: Option<f64>,
    /// The CRT's range bound, m.
    pub crt_bound_m: f64,
    /// How far the half-wavelengths are from exact integer ratios, m.
    pub mismatch_m: f64,
    /// The seed scan's largest index x, for a pair.
    pub seed_x_max: Option<i64>,
    /// The spacing of the scan's δ lattice, for a pair.
    pub seed_delta_spacing: Option<f64>,
    /// What decides the scan on this pair: `delta` or `D_last`.
    pub seed_decided_by: Option<&'static str>,
}
row!(Row {
    pair,
    n_max,
    range_m,
    half_wavelengths_m,
    ratio,
    step_m,
    lcm_m,
    n_max_seed_formula,
    crt_bound_m,
    mismatch_m,
    seed_x_max,
    seed_delta_spacing,
    seed_decided_by,
});

impl Row {
    fn of(u: &UnambiguousRange) -> Self {
        let scan = u.seed_scan.as_ref();
        Row {
            pair: u.label.clone(),
            n_max: u.n_max,
            range_m: u.range_m,
            half_wavelengths_m: u.half_wavelengths_m.clone(),
            ratio: ratio_text(u),
            step_m: u.step_m,
            lcm_m: u.lcm_m,
            n_max_seed_formula: u.n_max_seed_formula,
            crt_bound_m: u.crt_bound_m,
            mismatch_m: u.mismatch_m,
            seed_x_max: scan.map(|s| s.x_range.1),
            seed_delta_spacing: scan.map(|s| s.delta_spacing),
            seed_decided_by: scan.map(|s| {
                if s.decided_by_delta {
                    "delta"
                } else {
                    "D_last"
                }
            }),
        }
    }
}

/// The seed's claim: n_max = 3 for (f1, f2).
pub fn assess(rows: &[Row]) -> Result<Assessment, Error> {
    let is_f1f2 = |r: &&Row| {
        r.pair
            .chars()
            .filter(char::is_ascii_alphanumeric)
            .collect::<String>()
            == "f1f2"
    };
    let pair = rows
        .iter()
        .find(is_f1f2)
        .ok_or_else(|| Error::incomplete("lander/unambiguous-range", "no (f1, f2) row"))?;
    Ok(if pair.n_max == 3 {
        Assessment::new(
            Verdict::Reproduced,
            format!(
                "n_max = 3 for (f1, f2): unambiguous to {:.0} m",
                pair.range_m
            ),
        )
    } else {
        Assessment::new(
            Verdict::NotReproduced,
            format!("n_max = {} for (f1, f2), not 3", pair.n_max),
        )
    })
}

fn ratio_text(u: &UnambiguousRange) -> String {
    u.gamma
        .iter()
        .map(|g| g.to_string())
        .collect::<Vec<_>>()
        .join(":")
}

/// Run the study.
pub fn study(opts: &Options) -> Result<Study, Error> {
    let (sc, params) = load_preset(&opts.preset, opts.seed)?;
    let l = &params.schedule.rotation_half_wavelengths_m;
    let (k, delta, dmax) = seed_settings(&params);
    let rows_u = unambiguous_ranges(l, k, dmax, delta)?;
    // The same with the exact speed of light (SPEC A.2), for the comparison.
    const C: f64 = 299_792_458.0;
    let exact: Vec<f64> = [61.52e3, 82.03e3, 102.50e3]
        .iter()
        .map(|f| C / (2.0 * f))
        .collect();
    let rows_exact = unambiguous_ranges(&exact, k, dmax, delta).ok();
    let rows: Vec<Row> = rows_u.iter().map(Row::of).collect();

    let first = &rows_u[0];
    let mut measured = format!(
        "{}: n_max = {}, range {}·{:.0} m = {:.1} m (lcm(Γ)·M = {:.1} m)",
        first.label,
        first.n_max,
        first.n_max,
        first.half_wavelengths_m.iter().copied().fold(0.0, f64::max),
        first.range_m,
        first.lcm_m
    );
    for u in &rows_u[1..] {
        let _ = write!(
            measured,
            "; {}: n_max = {}, {:.1} m ({})",
            u.label,
            u.n_max,
            u.range_m,
            ratio_text(u)
        );
    }
    measured.push_str(&format!(
        " — preset {} (half-wavelengths with c = 3e8)",
        sc.name
    ));
    if let Some(ex) = &rows_exact {
        let _ = write!(
            measured,
            "; with exact c: {}",
            ex.iter()
                .map(|u| format!("{} n_max = {}, {:.1} m", u.label, u.n_max, u.range_m))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    measured.push('.');
    let seed_formula_mismatch: Vec<String> = rows_u
        .iter()
        .filter_map(|u| {
            u.n_max_seed_formula
                .filter(|f| f.floor() as i64 != u.n_max)
                .map(|f| {
                    format!(
                        "{} ({} : {}, formula {:.3})",
                        u.label, u.gamma[0], u.gamma[1], f
                    )
                })
        })
        .collect();
    let agrees = first.n_max == 3 && (first.range_m - 7300.0).abs() < 50.0;
    let difference = format!(
        "{} The seed's 7300 m is its range bound D̃ (SPEC A.4 (a)), {:.0} m inside the true \
         repeat; every pair and the triple repeat after about the same {:.0}–{:.0} m because \
         L1 : L2 : L3 ≈ 20 : 15 : 12. radnav's n_max is lcm(Γ)/Γ_max, the whole longest \
         half-wavelengths before the residues line up again; the seed's min/(max − min) is \
         the same only for ratios (n + 1) : n{}. Frequency f4 (L4 = {} m) is used alone \
         below the switch (range < L4, so its residue is the range, SPEC A.2) and is paired \
         with nothing.",
        if agrees {
            "Agrees: n_max = 3 for (f1, f2), about 7300 m."
        } else {
            "Does NOT agree with the seed's n_max = 3 / 7300 m for (f1, f2) on this preset."
        },
        first.range_m - dmax,
        rows_u
            .iter()
            .map(|u| u.range_m)
            .fold(f64::INFINITY, f64::min),
        rows_u.iter().map(|u| u.range_m).fold(0.0, f64::max),
        if seed_formula_mismatch.is_empty() {
            String::new()
        } else {
            format!(
                " (it gives the wrong answer for {})",
                seed_formula_mismatch.join(", ")
            )
        },
        params
            .schedule
            .final_half_wavelength_m
            .map_or("none".to_string(), |x| format!("{x}")),
    );
    let table = Table::of(&rows);
    Ok(Study {
        assessment: assess(&rows)?,
        name: "unambiguous-range".into(),
        system: "lander".into(),
        title: "n_max and the unambiguous range of each frequency pair and the triple".into(),
        // A table, not a figure: four numbers on a categorical axis say nothing a row
        // does not say better.
        figures: vec![],
        tables: vec![StudyFile {
            name: "unambiguous_range.csv".into(),
            caption: format!(
                "n_max, unambiguous range n_max·L_max, integer ratios, CRT bound and the seed \
                 scan's δ spacing per frequency set (rotation pairs older first, and the \
                 triple), {} half-wavelengths, beside the range bound D̃ = {dmax} m.",
                sc.name
            ),
            contents: table.to_csv(),
        }],
        rows: table,
        seed_claim: "Seed 000 §2 (SPEC A.7.1): n_max = 3 for (f1, f2), i.e. the range can be \
                     recovered up to about 7300 m."
            .into(),
        measured,
        difference,
        parameters: json!({
            "preset": sc.name,
            "rotation_half_wavelengths_m": l,
            "final_half_wavelength_m": params.schedule.final_half_wavelength_m,
            "k": k,
            "delta": delta,
            "max_range_m": dmax,
            "exact_c_half_wavelengths_m": exact,
        }),
    })
}
