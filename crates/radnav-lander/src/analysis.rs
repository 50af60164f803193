//! Error analysis of the landing radar (SPEC A.2, A.4, A.7): the numbers behind
//! `radnav lander analyze <study>`, as pure computations (no files, no terminal).
//!
//! - [`unambiguous_ranges`]: n_max and the unambiguous range of every rotation pair and
//!   of the whole rotation set (SPEC A.2, A.4; seed claim A.7.1: n_max = 3 for (f1, f2),
//!   about 7300 m).
//! - [`monte_carlo_failures`]: the failure count of any [`Resolver`] on residues drawn
//!   at one true range with Gaussian residue errors, beside the formulas of
//!   [`crate::ambiguity::probability`] (SPEC A.4).
//! - [`BandAccumulator`]: a [`DescentSink`] that gathers the range error of a descent by
//!   altitude band (SPEC A.7.2: about 450 m near 4000 m, 1.5 m at 100 m, centimetres near
//!   the ground, zero resolution errors).
//!
//! ## n_max and the unambiguous range
//! The seed defines n_max for a pair by max(L1, L2)·n_max = min(L1, L2)·(n_max + 1), i.e.
//! n_max = min/(max − min): the number of whole longer half-wavelengths after which the
//! two residues line up again. That reading holds only for ratios (n + 1) : n. In
//! general, with L_i = Γ_i·M (integer Γ_i, gcd 1, found from the values by
//! [`Ratios::find`] so that the unambiguous range covers D̃, SPEC A.4 (b)), the residue
//! vector repeats after lcm(Γ)·M, so
//!
//! ```text
//! n_max = lcm(Γ)/Γ_max,     range = n_max·L_max  (≈ lcm(Γ)·M),
//! ```
//!
//! which is the seed's n_max for (f1, f2) (4 : 3 → 3, 3·2438 = 7314 m), 4 for (f2, f3)
//! (5 : 4) and 3 for (f3, f1) (3 : 5, where the seed's formula would give 1.5), and 3 for
//! the triple 20 : 15 : 12 (lcm 60). The tests check it against a brute force that knows
//! nothing of ratios: the smallest whole number of longest half-wavelengths that is
//! within a tolerance of a whole number of every other half-wavelength.

use crate::ambiguity::crt::Ratios;
use crate::ambiguity::{AmbiguityError, Observation, Resolver, SeedResolver, Status};
use crate::descent::{DescentSink, SlotRecord};
use crate::error::Param;
use radnav_core::bands::{Bands, Ends, Moments};
use radnav_core::rng::{Stream, StreamId};
use radnav_core::stats::{clopper_pearson, StatsError};
use thiserror::Error;

/// The random stream of the ambiguity Monte Carlo's residue errors.
pub const MC_STREAM: StreamId = StreamId(0x414E_414C); // "ANAL"

/// Errors of the analysis computations.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// A resolver or a probability formula refused its input.
    #[error(transparent)]
    Ambiguity(#[from] AmbiguityError),
    /// A confidence interval could not be formed.
    #[error(transparent)]
    Stats(#[from] StatsError),
    /// A parameter of the analysis itself is unusable.
    #[error("invalid analysis parameter {param}: {reason}")]
    InvalidParameter {
        /// The parameter.
        param: Param,
        /// Why it is refused, with the value.
        reason: String,
    },
}

impl AnalysisError {
    /// The parameter a value error names and why it is refused, here or in the nested
    /// resolver error; `None` for other errors.
    pub fn invalid_parameter(&self) -> Option<(Param, &str)> {
        match self {
            AnalysisError::InvalidParameter { param, reason } => Some((*param, reason)),
            AnalysisError::Ambiguity(e) => e.invalid_parameter(),
            AnalysisError::Stats(_) => None,
        }
    }
}

fn bad(param: Param, reason: String) -> AnalysisError {
    AnalysisError::InvalidParameter { param, reason }
}

/// How the seed's scan (SPEC A.4 (a)) behaves on one pair (older L1, newer L2).
#[derive(Debug, Clone, PartialEq)]
pub struct SeedScanInfo {
    /// The seed's k.
    pub k: i64,
    /// The scan range of x, inclusive (step 1).
    pub x_range: (i64, i64),
    /// The δ spacing of neighbouring candidates, M/(L1 + k·L2).
    pub delta_spacing: f64,
    /// True when the spacing is at least Δ, so the Δ test decides (pure rounding); false
    /// when the scan always falls back on D_last.
    pub decided_by_delta: bool,
}

/// n_max and the unambiguous range of one set of frequencies (a pair or more).
#[derive(Debug, Clone, PartialEq)]
pub struct UnambiguousRange {
    /// Frequency indices (0-based) in the order used (a pair: older first).
    pub freqs: Vec<usize>,
    /// Label such as "f1,f2" or "f1,f2,f3" (1-based).
    pub label: String,
    /// The half-wavelengths, m, in that order.
    pub half_wavelengths_m: Vec<f64>,
    /// The integer ratios Γ_i (gcd 1).
    pub gamma: Vec<i64>,
    /// The common step M (least squares), m.
    pub step_m: f64,
    /// n_max = lcm(Γ)/Γ_max: whole longest half-wavelengths in the unambiguous range.
    pub n_max: i64,
    /// The unambiguous range n_max·L_max, m.
    pub range_m: f64,
    /// lcm(Γ)·M, m (differs from `range_m` by the ratio mismatch).
    pub lcm_m: f64,
    /// For a pair, the seed's formula min/(max − min) as printed (not rounded): equals
    /// n_max only for ratios (n + 1) : n.
    pub n_max_seed_formula: Option<f64>,
    /// The robust-CRT bound τ = M·max_r min_j gcd(Γ_r, Γ_j)/4, m (SPEC A.4 (b)).
    pub crt_bound_m: f64,
    /// The ratio mismatch μ that shrinks the guaranteed region, m.
    pub mismatch_m: f64,
    /// The seed's scan on this pair (pairs only).
    pub seed_scan: Option<SeedScanInfo>,
}

fn freq_label(idx: &[usize]) -> String {
    idx.iter()
        .map(|i| format!("f{}", i + 1))
        .collect::<Vec<_>>()
        .join(",")
}

/// n_max and the unambiguous range of the frequencies `freqs` (indices into `l_m`), with
/// ratios found for the range bound D̃ `max_range_m`; pairs also get the seed's scan with
/// `k` and margin `delta` (older = first index).
pub fn unambiguous_range(
    l_m: &[f64],
    freqs: &[usize],
    k: i64,
    max_range_m: f64,
    delta: f64,
) -> Result<UnambiguousRange, AnalysisError> {
    if freqs.len() < 2 {
        return Err(bad(
            Param::Freqs,
            format!("need at least two frequencies, got {}", freqs.len()),
        ));
    }
    let mut l = Vec::with_capacity(freqs.len());
    for &i in freqs {
        let li = *l_m.get(i).ok_or_else(|| {
            bad(
                Param::Freqs,
                format!("frequency f{} but only {} given", i + 1, l_m.len()),
            )
        })?;
        l.push(li);
    }
    let ratios = Ratios::find(&l, max_range_m)?;
    let (imax, &gmax) = ratios
        .gamma
        .iter()
        .enumerate()
        .max_by_key(|(_, g)| **g)
        .ok_or_else(|| bad(Param::Freqs, "no ratios".into()))?;
    let lcm = ratios.gamma.iter().fold(1i64, |a, &g| a / gcd(a, g) * g);
    let n_max = lcm / gmax;
    let (n_max_seed_formula, seed_scan) = if let [l1, l2] = l[..] {
        let (hi, lo) = (l1.max(l2), l1.min(l2));
        let seed = SeedResolver::new(l1, l2, k, max_range_m, delta)?;
        let spacing = ratios.step_m / (l1 + k as f64 * l2);
        (
            Some(lo / (hi - lo)),
            Some(SeedScanInfo {
                k,
                x_range: seed.x_range(),
                delta_spacing: spacing,
                decided_by_delta: spacing.abs() >= delta,
            }),
        )
    } else {
        (None, None)
    };
    Ok(UnambiguousRange {
        freqs: freqs.to_vec(),
        label: freq_label(freqs),
        half_wavelengths_m: l.clone(),
        gamma: ratios.gamma.clone(),
        step_m: ratios.step_m,
        n_max,
        range_m: n_max as f64 * l[imax],
        lcm_m: ratios.lcm_m,
        n_max_seed_formula,
        crt_bound_m: ratios.tau_m,
        mismatch_m: ratios.mismatch_m,
        seed_scan,
    })
}

fn gcd(mut a: i64, mut b: i64) -> i64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a.abs()
}

/// Every consecutive pair of the rotation in the seed's order (older first: (f1, f2),
/// (f2, f3), …, (f_N, f1); SPEC A.4 (a)) and then the whole rotation set.
pub fn unambiguous_ranges(
    rotation_l_m: &[f64],
    k: i64,
    max_range_m: f64,
    delta: f64,
) -> Result<Vec<UnambiguousRange>, AnalysisError> {
    let n = rotation_l_m.len();
    if n < 2 {
        return Err(bad(
            Param::RotationHalfWavelengths,
            format!("need at least two frequencies, got {n}"),
        ));
    }
    let mut out = Vec::new();
    // Two frequencies: one pair only.
    let pairs = if n == 2 { 1 } else { n };
    for i in 0..pairs {
        out.push(unambiguous_range(
            rotation_l_m,
            &[i, (i + 1) % n],
            k,
            max_range_m,
            delta,
        )?);
    }
    if n > 2 {
        let all: Vec<usize> = (0..n).collect();
        out.push(unambiguous_range(
            rotation_l_m,
            &all,
            k,
            max_range_m,
            delta,
        )?);
    }
    Ok(out)
}

/// The Monte Carlo count of one resolver at one true range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailureCount {
    /// Trials.
    pub trials: u64,
    /// Trials whose integers n were not all right (flagged or not).
    pub wrong: u64,
    /// Trials not reported `fixed` (prior, held or failed).
    pub flagged: u64,
    /// Trials reported `fixed` with a wrong n (undetected failures).
    pub wrong_fixed: u64,
}

impl FailureCount {
    /// The failure fraction wrong/trials.
    pub fn p_fail(&self) -> f64 {
        self.wrong as f64 / self.trials as f64
    }
    /// The two-sided 95 % Clopper–Pearson interval of the failure probability.
    pub fn ci95(&self) -> Result<(f64, f64), AnalysisError> {
        Ok(clopper_pearson(self.wrong, self.trials, 0.95)?)
    }
}

/// Draw `trials` epochs at the true range `range_m`: on frequency i, D + ε_i with
/// ε_i ~ N(0, σ_i²) independently (SPEC A.3), the residue B_i = (D + ε_i) mod L_i and the
/// true integer n_i = ⌊(D + ε_i)/L_i⌋ (SPEC A.4); resolve with `resolver` (its own
/// half-wavelengths, `sigmas_m` passed as the observation's sigmas, no prior) and count
/// the epochs whose n are not all right. Deterministic in (`seed`, `run`): stream
/// [`MC_STREAM`] of radnav's portable generator.
pub fn monte_carlo_failures(
    resolver: &dyn Resolver,
    range_m: f64,
    sigmas_m: &[f64],
    trials: u64,
    seed: u64,
    run: u64,
) -> Result<FailureCount, AnalysisError> {
    let l = resolver.half_wavelengths_m();
    if sigmas_m.len() != l.len() {
        return Err(bad(
            Param::Sigmas,
            format!("{} sigmas for {} frequencies", sigmas_m.len(), l.len()),
        ));
    }
    if let Some(s) = sigmas_m.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
        return Err(bad(
            Param::Sigmas,
            format!("must be finite and positive, got {s}"),
        ));
    }
    if !(range_m.is_finite() && range_m > 0.0) {
        return Err(bad(
            Param::Range,
            format!("must be finite and positive, got {range_m}"),
        ));
    }
    if trials == 0 {
        return Err(bad(Param::Trials, "must be at least 1".into()));
    }
    let mut rng = Stream::new(seed, run, MC_STREAM);
    let nf = l.len();
    let mut b = [0.0f64; crate::ambiguity::MAX_FREQS];
    let mut n_true = [0i64; crate::ambiguity::MAX_FREQS];
    let mut c = FailureCount {
        trials,
        wrong: 0,
        flagged: 0,
        wrong_fixed: 0,
    };
    for _ in 0..trials {
        for i in 0..nf {
            let m = range_m + sigmas_m[i] * rng.normal();
            let mut ni = (m / l[i]).floor();
            let mut bi = m - ni * l[i];
            // Rounding can put the residue on L itself: that is residue 0 of the next zone.
            if bi >= l[i] {
                bi -= l[i];
                ni += 1.0;
            }
            b[i] = bi.max(0.0);
            n_true[i] = ni as i64;
        }
        let obs = Observation {
            residues_m: &b[..nf],
            sigmas_m: Some(sigmas_m),
            prior: None,
        };
        let r = resolver.resolve(&obs)?;
        let wrong = r.n() != &n_true[..nf];
        let fixed = r.status == Status::Fixed;
        c.wrong += u64::from(wrong);
        c.flagged += u64::from(!fixed);
        c.wrong_fixed += u64::from(wrong && fixed);
    }
    Ok(c)
}

/// Range-error statistics of one altitude band of a descent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandSummary {
    /// Lower edge, m (inclusive).
    pub lo_m: f64,
    /// Upper edge, m (exclusive, except for the top band, which includes it).
    pub hi_m: f64,
    /// Slots whose truth altitude lies in the band.
    pub slots: u64,
    /// Slots with a resolved range (and a true range to compare with).
    pub measurements: u64,
    /// Resolved slots with a wrong integer.
    pub resolution_errors: u64,
    /// RMS of resolved − true range over the correctly resolved slots, m (NaN if none).
    pub range_err_rms_m: f64,
    /// Largest |resolved − true range| over the correctly resolved slots, m (NaN if none).
    pub range_err_max_m: f64,
    /// Mean of resolved − true range (the beam-pattern bias shows here), m.
    pub range_err_mean_m: f64,
    /// RMS of the noise model's σ over the same slots (the expected error RMS without the
    /// beam-pattern bias), m.
    pub noise_rms_m: f64,
    /// Largest |ε_new − ε_old| of the two residues a rotation pair was resolved from, m —
    /// the quantity the seed's "450 m" plots (SPEC A.7.2). NaN if no pair was resolved.
    pub residue_disagreement_max_m: f64,
    /// Pair resolutions in the band.
    pub pair_resolutions: u64,
}

#[derive(Debug, Clone, Copy, Default)]
struct BandAcc {
    slots: u64,
    measurements: u64,
    errors: u64,
    /// Resolved − true range of the correctly resolved slots.
    error: Moments,
    /// The noise model's σ of the same slots.
    sigma: Moments,
    disagree_max: f64,
    pairs: u64,
}

/// A [`DescentSink`] that gathers range errors by altitude band (see [`BandSummary`]).
/// `sigma_m` gives the noise model's σ for (true range, half-wavelength).
pub struct BandAccumulator<F: Fn(f64, f64) -> f64> {
    bands: Bands,
    acc: Vec<BandAcc>,
    last_eps: Vec<Option<f64>>,
    sigma_m: F,
}

impl<F: Fn(f64, f64) -> f64> BandAccumulator<F> {
    /// Bands between consecutive `edges_m` (strictly increasing, finite, at least two).
    pub fn new(edges_m: &[f64], sigma_m: F) -> Result<Self, AnalysisError> {
        let bands = Bands::new(edges_m, Ends::Closed).map_err(|e| match e {
            StatsError::InvalidBands(reason) => bad(Param::BandEdges, reason),
            other => bad(Param::BandEdges, other.to_string()),
        })?;
        Ok(Self {
            acc: vec![BandAcc::default(); bands.len()],
            bands,
            last_eps: Vec::new(),
            sigma_m,
        })
    }

    /// The band summaries, bottom band first.
    pub fn summaries(&self) -> Vec<BandSummary> {
        self.acc
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let (lo_m, hi_m) = self.bands.range(i);
                BandSummary {
                    lo_m,
                    hi_m,
                    slots: a.slots,
                    measurements: a.measurements,
                    resolution_errors: a.errors,
                    range_err_rms_m: a.error.rms(),
                    range_err_max_m: a.error.max_abs(),
                    range_err_mean_m: a.error.mean(),
                    noise_rms_m: a.sigma.rms(),
                    residue_disagreement_max_m: if a.pairs == 0 {
                        f64::NAN
                    } else {
                        a.disagree_max
                    },
                    pair_resolutions: a.pairs,
                }
            })
            .collect()
    }
}

impl<F: Fn(f64, f64) -> f64> DescentSink for BandAccumulator<F> {
    fn slot(&mut self, r: &SlotRecord) {
        if self.last_eps.len() <= r.beam {
            self.last_eps.resize(r.beam + 1, None);
        }
        let prev = self.last_eps[r.beam];
        if r.residue_m.is_some() {
            self.last_eps[r.beam] = Some(r.epsilon_m);
        }
        let Some(b) = self.bands.index(r.altitude_m) else {
            return;
        };
        let sigma = r
            .true_range_m
            .map(|d| (self.sigma_m)(d, r.half_wavelength_m));
        let a = &mut self.acc[b];
        a.slots += 1;
        if let (Some(range), Some(truth)) = (r.range_m, r.true_range_m) {
            a.measurements += 1;
            if r.resolution_error {
                a.errors += 1;
            } else {
                a.error.push(range - truth);
                if let Some(s) = sigma {
                    a.sigma.push(s);
                }
            }
            if let (Some(_), Some(p)) = (r.paired_with, prev) {
                if r.paired_with != Some(r.freq) {
                    a.pairs += 1;
                    a.disagree_max = a.disagree_max.max((r.epsilon_m - p).abs());
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::probability::{bootstrap_success_lower_bound, pair_failure_probability};
    use crate::ambiguity::{CrtResolver, MlResolver};

    const PRINTED: [f64; 3] = [2438.0, 1829.0, 1463.0];
    const EXACT: [f64; 3] = [2436.5, 1827.3, 1462.4];

    /// Independent brute force: the smallest n ≥ 1 such that n·L_max is within `tol` of a
    /// whole number of every other half-wavelength (the residue vector of D and
    /// D + n·L_max then agree within `tol`), scanning n = 1, 2, ….
    fn brute_force_n_max(l: &[f64], tol: f64) -> (i64, f64) {
        let lmax = l.iter().copied().fold(0.0, f64::max);
        for n in 1..10_000i64 {
            let shift = n as f64 * lmax;
            let repeats = l.iter().all(|&li| {
                let r = shift.rem_euclid(li);
                r.min(li - r) < tol
            });
            if repeats {
                return (n, shift);
            }
        }
        panic!("no repeat found");
    }

    /// Independent brute force over ranges: the first shift R (1 m grid) such that the
    /// residues of R on every frequency are all within `tol` of 0 — the residue vector of
    /// D + R then matches that of D.
    fn brute_force_repeat_range(l: &[f64], tol: f64) -> f64 {
        let lmin = l.iter().copied().fold(f64::INFINITY, f64::min);
        let mut r = lmin / 2.0;
        while r < 1e6 {
            if l.iter().all(|&li| {
                let x = r.rem_euclid(li);
                x.min(li - x) < tol
            }) {
                return r;
            }
            r += 1.0;
        }
        panic!("no repeat");
    }

    #[test]
    fn n_max_matches_brute_force_for_printed_and_exact_half_wavelengths() {
        for l in [PRINTED, EXACT] {
            let rows = unambiguous_ranges(&l, 4, 7300.0, 0.05).unwrap();
            assert_eq!(rows.len(), 4);
            let labels: Vec<&str> = rows.iter().map(|r| r.label.as_str()).collect();
            assert_eq!(labels, ["f1,f2", "f2,f3", "f3,f1", "f1,f2,f3"]);
            for r in &rows {
                let (n_bf, range_bf) = brute_force_n_max(&r.half_wavelengths_m, 20.0);
                assert_eq!(
                    r.n_max, n_bf,
                    "{}: formula {} vs brute force",
                    r.label, r.n_max
                );
                assert!((r.range_m - range_bf).abs() < 1e-9, "{}", r.label);
                // The first 1-m shift at which the residues repeat lies within a few
                // metres (the mismatch) of the range.
                let rep = brute_force_repeat_range(&r.half_wavelengths_m, 20.0);
                assert!(
                    (rep - r.range_m).abs() < 20.0,
                    "{}: repeat at {rep} vs {}",
                    r.label,
                    r.range_m
                );
                assert!((r.lcm_m - r.range_m).abs() <= 3.0, "{}", r.label);
            }
            // The seed's claim: n_max = 3 for (f1, f2), about 7300 m.
            assert_eq!(rows[0].n_max, 3);
            assert!((rows[0].range_m - 7300.0).abs() < 20.0);
            assert_eq!(rows[1].n_max, 4);
            assert_eq!(rows[2].n_max, 3);
            assert_eq!(rows[3].n_max, 3);
            assert_eq!(rows[3].gamma, vec![20, 15, 12]);
        }
    }

    proptest::proptest! {
        /// Exact integer-ratio moduli L_i = Γ_i·M: n_max = lcm(Γ)/Γ_max equals the
        /// brute-force repeat count for random ratios and steps.
        #[test]
        fn n_max_equals_brute_force_for_exact_ratios(
            g in proptest::collection::vec(2i64..9, 2..4),
            m in 50.0f64..400.0,
        ) {
            proptest::prop_assume!(g.iter().fold(0, |a, &x| gcd(a, x)) == 1);
            let l: Vec<f64> = g.iter().map(|&x| x as f64 * m).collect();
            let lcm = g.iter().fold(1i64, |a, &x| a / gcd(a, x) * x);
            let idx: Vec<usize> = (0..l.len()).collect();
            let r = unambiguous_range(&l, &idx, 4, 0.999 * lcm as f64 * m, 0.05).unwrap();
            let (n_bf, range_bf) = brute_force_n_max(&l, 1e-6 * m);
            proptest::prop_assert_eq!(r.n_max, n_bf);
            proptest::prop_assert!((r.range_m - range_bf).abs() < 1e-6 * range_bf);
        }
    }

    #[test]
    fn seed_formula_agrees_only_for_consecutive_ratios() {
        let rows = unambiguous_ranges(&PRINTED, 4, 7300.0, 0.05).unwrap();
        // (f1, f2) is 4 : 3: min/(max − min) = 1829/609 ≈ 3.003.
        let f = rows[0].n_max_seed_formula.unwrap();
        assert!((f - 1829.0 / 609.0).abs() < 1e-12);
        assert_eq!(f.floor() as i64, rows[0].n_max);
        // (f3, f1) is 3 : 5: the formula gives 1.5, the repeat is at 3·L1.
        let f = rows[2].n_max_seed_formula.unwrap();
        assert!((f - 1.5).abs() < 0.01);
        assert!(rows[3].n_max_seed_formula.is_none());
    }

    #[test]
    fn seed_scan_spacing_as_spec() {
        // SPEC A.4 (a): spacing 0.0625 (f1,f2), 0.0476 (f2,f3), 0.0435 (f3,f1) for k = 4.
        let rows = unambiguous_ranges(&PRINTED, 4, 7300.0, 0.05).unwrap();
        let s: Vec<f64> = rows[..3]
            .iter()
            .map(|r| r.seed_scan.as_ref().unwrap().delta_spacing)
            .collect();
        for (got, want) in s.iter().zip([0.0625, 0.0476, 0.0435]) {
            assert!((got - want).abs() < 5e-4, "{got} vs {want}");
        }
        let by: Vec<bool> = rows[..3]
            .iter()
            .map(|r| r.seed_scan.as_ref().unwrap().decided_by_delta)
            .collect();
        assert_eq!(by, [true, false, false]);
        // x runs 0..=4·⌊7300/2438⌋ + ⌊7300/1829⌋ = 0..=11 for (f1, f2).
        assert_eq!(rows[0].seed_scan.as_ref().unwrap().x_range, (0, 11));
        // The CRT bound of (f1, f2) is M/4 ≈ 152 m, of the triple M_triple/4·gcd... ≈ 121.9 m.
        assert!((rows[0].crt_bound_m - 609.56 / 4.0).abs() < 0.5);
        assert!((rows[3].crt_bound_m - 121.9).abs() < 0.5);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(unambiguous_ranges(&[2438.0], 4, 7300.0, 0.05).is_err());
        assert!(unambiguous_range(&PRINTED, &[0, 5], 4, 7300.0, 0.05).is_err());
        assert!(unambiguous_ranges(&[2438.0, f64::NAN], 4, 7300.0, 0.05).is_err());
        let crt = CrtResolver::new(&PRINTED[..2], 7300.0).unwrap();
        assert!(monte_carlo_failures(&crt, 4000.0, &[1.0], 10, 1, 0).is_err());
        assert!(monte_carlo_failures(&crt, 4000.0, &[1.0, -1.0], 10, 1, 0).is_err());
        assert!(monte_carlo_failures(&crt, f64::NAN, &[1.0, 1.0], 10, 1, 0).is_err());
        assert!(monte_carlo_failures(&crt, 4000.0, &[1.0, 1.0], 0, 1, 0).is_err());
        assert!(BandAccumulator::new(&[0.0], |_, _| 0.0).is_err());
        assert!(BandAccumulator::new(&[0.0, 0.0], |_, _| 0.0).is_err());
    }

    #[test]
    fn crt_monte_carlo_agrees_with_the_exact_pair_formula() {
        let l = [PRINTED[0], PRINTED[1]];
        let crt = CrtResolver::new(&l, 7300.0).unwrap();
        let step = crt.ratios().step_m;
        for (i, s) in [120.0, 160.0, 220.0].into_iter().enumerate() {
            let c = monte_carlo_failures(&crt, 4789.0, &[s, s], 20_000, 7, i as u64).unwrap();
            let p = pair_failure_probability(step, s, s).unwrap();
            let sd = (p * (1.0 - p) / c.trials as f64).sqrt();
            assert!(
                (c.p_fail() - p).abs() < 4.0 * sd,
                "σ = {s}: MC {} vs formula {p}",
                c.p_fail()
            );
            let (lo, hi) = c.ci95().unwrap();
            assert!(lo <= c.p_fail() && c.p_fail() <= hi);
        }
    }

    #[test]
    fn seed_and_ml_stay_within_their_bounds() {
        let seed = SeedResolver::new(PRINTED[0], PRINTED[1], 4, 7300.0, 0.05).unwrap();
        let step = Ratios::find(&PRINTED[..2], 7300.0).unwrap().step_m;
        let ml = MlResolver::new(&PRINTED, 7300.0).unwrap();
        for (i, s) in [150.0, 200.0].into_iter().enumerate() {
            let n = 10_000;
            let cs = monte_carlo_failures(&seed, 4789.0, &[s, s], n, 3, i as u64).unwrap();
            let p = pair_failure_probability(step, s, s).unwrap();
            let sd = (p * (1.0 - p) / n as f64).sqrt();
            assert!(cs.p_fail() <= p + 4.0 * sd, "seed σ={s}: {}", cs.p_fail());
            let sig = [s * 0.6; 3];
            let cm = monte_carlo_failures(&ml, 4789.0, &sig, n, 3, 10 + i as u64).unwrap();
            let q = 1.0 - bootstrap_success_lower_bound(&PRINTED, &sig, 7300.0).unwrap();
            let sd = (q * (1.0 - q) / n as f64).sqrt();
            assert!(
                cm.p_fail() <= q + 4.0 * sd,
                "ml σ={s}: {} vs {q}",
                cm.p_fail()
            );
            assert!(cm.wrong_fixed <= cm.wrong);
        }
    }

    #[test]
    fn monte_carlo_is_deterministic_and_noise_free_never_fails() {
        let crt = CrtResolver::new(&PRINTED, 7300.0).unwrap();
        let a = monte_carlo_failures(&crt, 3000.0, &[200.0; 3], 500, 9, 1).unwrap();
        let b = monte_carlo_failures(&crt, 3000.0, &[200.0; 3], 500, 9, 1).unwrap();
        assert_eq!(a, b);
        let c = monte_carlo_failures(&crt, 3000.0, &[1e-3; 3], 500, 9, 1).unwrap();
        assert_eq!(c.wrong, 0);
        assert_eq!(c.flagged, 0);
    }

    fn rec(
        alt: f64,
        beam: usize,
        freq: usize,
        eps: f64,
        err: f64,
        paired: Option<usize>,
    ) -> SlotRecord {
        SlotRecord {
            index: 0,
            cycle: 0,
            t_s: 0.0,
            altitude_m: alt,
            beam,
            freq,
            half_wavelength_m: 2438.0,
            true_range_m: Some(alt),
            axis_range_m: Some(alt),
            true_range_rate_mps: None,
            epsilon_m: eps,
            residue_m: Some(0.0),
            range_m: Some(alt + err),
            range_rate_mps: None,
            status: crate::descent::SlotStatus::Fixed,
            n: Some(0),
            n_true: Some(0),
            paired_with: paired,
            margin: 0.0,
            resolution_error: false,
        }
    }

    #[test]
    fn band_accumulator_statistics() {
        let mut acc = BandAccumulator::new(&[0.0, 100.0, 200.0], |d, _| 0.01 * d).unwrap();
        acc.slot(&rec(150.0, 0, 0, 1.0, 3.0, None));
        acc.slot(&rec(150.0, 0, 1, -2.0, -4.0, Some(0)));
        acc.slot(&rec(50.0, 1, 0, 0.0, 1.0, None));
        let mut wrong = rec(200.0, 1, 1, 0.0, 1829.0, Some(0));
        wrong.resolution_error = true;
        acc.slot(&wrong);
        acc.slot(&rec(250.0, 1, 1, 0.0, 1.0, None)); // outside every band
        let s = acc.summaries();
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].slots, s[0].measurements), (1, 1));
        assert!((s[0].range_err_rms_m - 1.0).abs() < 1e-12);
        assert!(s[0].residue_disagreement_max_m.is_nan());
        // Top band includes its upper edge: 150, 150, 200.
        assert_eq!(
            (s[1].slots, s[1].measurements, s[1].resolution_errors),
            (3, 3, 1)
        );
        assert!((s[1].range_err_rms_m - (12.5f64).sqrt()).abs() < 1e-12);
        assert_eq!(s[1].range_err_max_m, 4.0);
        assert!((s[1].range_err_mean_m + 0.5).abs() < 1e-12);
        assert!((s[1].noise_rms_m - 1.5).abs() < 1e-12);
        // Beam 0: ε −2 paired with the previous ε 1 → 3; beam 1's pair with ε 0, 0 → 0.
        assert_eq!(s[1].pair_resolutions, 2);
        assert!((s[1].residue_disagreement_max_m - 3.0).abs() < 1e-12);
    }
}
