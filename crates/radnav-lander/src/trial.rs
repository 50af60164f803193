//! The statistical trial: many descents, streaming counters, deterministic in parallel
//! (SPEC A.4, A.7).
//!
//! A trial flies descents `0..N` of a scenario with seed S; descent r draws every random
//! number from its own streams keyed by (S, r, stream) ([`radnav_core::rng::Stream`]), so
//! its outcome does not depend on which thread, shard or process flies it. Every counter
//! is an integer — the sums of squared range errors and of predicted failure
//! probabilities are fixed-point integers ([`SQ_SCALE`], [`P_SCALE`]) — so merging
//! partial results is exactly associative and commutative: the answer is bit-identical
//! on any number of threads, for any sharding and after any checkpoint/resume.
//! Partial results are still merged in run-index order ([`TrialRunner::run`]).
//!
//! What is counted, per beam (so that `--beams 1` can report the seed's one-beam count
//! from the same descents), in O(1) memory:
//! - `measurements`: every slot with a return (first, resolved or failed; f4 included);
//! - `resolution_errors`: every output range whose integer is wrong (f4 included);
//! - per frequency pair (older, newer) of the rotation — `f1f2`, `f2f3`, `f3f1` — the
//!   pair resolutions, their errors and the errors predicted by SPEC A.4's pairwise
//!   rounding formula P_fail = 1 − P_s = erfc(M/(2√2·σ_e)), σ_e = √(σ1² + σ2²), with σ1,
//!   σ2 the standard deviations of the two residues' noise (from the true ranges), M the
//!   largest common step of the pair ([`common_step_m`]); exact for pairwise rounding
//!   (`crt` on two frequencies), an upper bound for `seed` on the pairs where D_last
//!   decides, and for `seed` on (f1,f2), where δ decides, 0.26 % (σ_rel 0.03) to 2.2 %
//!   (0.01) low: on the printed half-wavelengths δ's decision boundaries lie at
//!   ±(L1 − L2)/2 = ±304.5 m, not ±M/2 (docs/REPRODUCTION.md,
//!   `tests/python/seed_pair_lattice.py`);
//! - per altitude band of [`BAND_M`] metres: measurements, errors and the RMS range error
//!   of the correctly resolved ranges (against the true, pattern-mean range);
//! - per descent: the switch to f4 and whether it came early (a wrong latest range below
//!   600 m, SPEC A.2) — `premature_f4_switches`.
//!
//! Execution: two engines give the same per-slot decisions. The general one is
//! [`Descent::run`] with a counting sink (any terrain). The fast path, used on a plane
//! terrain without dropout when every direction of every beam hits it, precomputes per
//! beam and run the direction cosines c_k = n·q_k, so the beam range is
//! D_b(t) = Σ_k (−h(t)/c_k)/K (h the height above the plane, SPEC A.3) — evaluated in the
//! engine's operation order, bit for bit; it draws only the range-noise stream (the
//! others do not touch the resolutions), wraps without `fmod` (exact for the presets'
//! integer half-wavelengths), and runs the seed's scan (SPEC A.4 (a)) inline in the
//! operation order of [`crate::ambiguity::SeedResolver`] (floor through truncation,
//! which is exact). It matches the general engine slot by slot and counter by counter
//! (tests `fast_path_slots_match_the_engine`, `fast_path_matches_the_general_engine`).
//! Bit-identity matters: in the seed method D_last is the older residue's own resolved
//! range n·L1 + B1, so when the two best candidates are n ± 1 the D_last test meets an
//! exact tie in real arithmetic, decided by the rounding of the f64 evaluation.
//!
//! [`TrialRunner`] flies its batches through [`Trial::fly_batch`], which flies the
//! fast-path descents [`LANES`] at a time in lock step (module `lanes`: the same per-lane
//! operations, bit-identical counts; tests `lanes_match_the_scalar_fast_path`,
//! `batch_equals_single_descents`).
//!
//! The trial turns the cycle estimates (velocity, normal) off: it counts resolutions, and
//! the f4 residue is resolved against D_last unpropagated (at 2 m/s the propagation
//! moves the prediction by 0.33 m per cycle against a ±400 m rounding window).

use crate::ambiguity::{
    AmbiguityError, Observation, Resolution, Resolver, SeedResolver, Status, MAX_FREQS as RES_MAX,
};
use crate::descent::{round_fast, wrap_fast};
use crate::descent::{
    standard_resolver, BoxedResolver, Descent, DescentParams, DescentSink, ResolverParams,
    SlotRecord, SlotStatus, MAX_BEAMS,
};

use crate::pattern::{five_directions, PatternParams};
use crate::schedule::MAX_FREQS;
use crate::sim_error::SimError;
use crate::terrain::Terrain;
use crate::trajectory::GroundVector;
use radnav_core::rng::{Stream, StreamId};
use radnav_core::InstrumentVector;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::{ControlFlow, Range};
use thiserror::Error;

mod lanes;
pub use lanes::LANES;

/// Width of an altitude band, m.
pub const BAND_M: f64 = 500.0;
/// Number of altitude bands: [0, 500), [500, 1000), …, [4500, ∞).
pub const N_BANDS: usize = 10;
/// Fixed-point scale of the summed squared range errors: 1 unit = 2⁻³² m².
pub const SQ_SCALE: f64 = 4_294_967_296.0;
/// Fixed-point scale of the summed predicted failure probabilities: 1 unit = 2⁻⁶².
pub const P_SCALE: f64 = 4_611_686_018_427_387_904.0;
/// Descents per batch: the unit of parallel work and of checkpointing (one lane group
/// of [`LANES`]).
pub const BATCH_DESCENTS: u64 = LANES as u64;

/// Errors of the trial.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrialError {
    /// The scenario or a trial parameter is unusable.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A trial parameter is out of its domain.
    #[error("{param}: {reason}")]
    InvalidParameter {
        /// The parameter (CLI flag or scenario key).
        param: &'static str,
        /// Why.
        reason: String,
    },
    /// Partial results that cannot be merged.
    #[error("cannot merge: {0}")]
    Merge(String),
}

/// The resolution method of a trial (SPEC A.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrialMethod {
    /// The seed's scan, k = 4, Δ = 0.05, D̃ = 7300 m (SPEC A.4 (a)).
    Seed,
    /// Pairwise robust CRT (closed-form rounding) on the two residues of each pair
    /// ([`PairCrt`], SPEC A.4 (b) for two frequencies).
    Crt,
    /// The descent engine's joint maximum likelihood over the beam's latest residues with
    /// the propagated prior (SPEC A.4 (c)); flown by the general engine only. The
    /// scenario's `ml` parameters are used when it has them, else D̃ = 7300 m, failure
    /// rate 0.005, σ_rate 0.5 m/s. No pair prediction applies (reported as 0).
    Ml,
}

impl TrialMethod {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            TrialMethod::Seed => "seed",
            TrialMethod::Crt => "crt",
            TrialMethod::Ml => "ml",
        }
    }
}

/// Counters of one frequency pair (or of the f4 / other resolutions).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairCounts {
    /// Resolutions made.
    pub measurements: u64,
    /// Of which with a wrong integer.
    pub errors: u64,
    /// Σ P_fail over the resolutions, fixed point ([`P_SCALE`]).
    pub predicted_fx: u128,
}

impl PairCounts {
    fn add(&mut self, o: &Self) {
        self.measurements += o.measurements;
        self.errors += o.errors;
        self.predicted_fx += o.predicted_fx;
    }
    /// The predicted number of errors.
    pub fn predicted_errors(&self) -> f64 {
        self.predicted_fx as f64 / P_SCALE
    }
}

/// Counters of one altitude band.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandCounts {
    /// Measurements (slots with a return) in the band.
    pub measurements: u64,
    /// Wrong integers in the band.
    pub errors: u64,
    /// Correctly resolved ranges in the band.
    pub resolved_ok: u64,
    /// Σ (D̂ − D)² of those, fixed point ([`SQ_SCALE`]).
    pub sq_error_fx: u128,
}

impl BandCounts {
    fn add(&mut self, o: &Self) {
        self.measurements += o.measurements;
        self.errors += o.errors;
        self.resolved_ok += o.resolved_ok;
        self.sq_error_fx += o.sq_error_fx;
    }
    /// RMS range error of the correctly resolved ranges, m (NaN when none).
    pub fn rms_error_m(&self) -> f64 {
        if self.resolved_ok == 0 {
            f64::NAN
        } else {
            (self.sq_error_fx as f64 / SQ_SCALE / self.resolved_ok as f64).sqrt()
        }
    }
}

/// Counters of one beam.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamCounts {
    /// Slots with a return.
    pub measurements: u64,
    /// Wrong integers (all resolutions).
    pub resolution_errors: u64,
    /// Slots without an earlier residue to pair with.
    pub first: u64,
    /// Resolver failures (no range).
    pub failed: u64,
    /// Epochs held on the prediction (flagged, `ml`): no integer claimed.
    #[serde(default)]
    pub held: u64,
    /// Per consecutive rotation pair (index = older frequency), then "other" (pairs out
    /// of turn, e.g. after a dropout), then "final" (f4).
    pub pairs: Vec<PairCounts>,
    /// Per altitude band.
    pub bands: Vec<BandCounts>,
}

impl BeamCounts {
    fn new(n_rotation: usize) -> Self {
        Self {
            pairs: vec![PairCounts::default(); n_rotation + 2],
            bands: vec![BandCounts::default(); N_BANDS],
            ..Default::default()
        }
    }
    fn add(&mut self, o: &Self) {
        self.add_parts(
            [
                o.measurements,
                o.resolution_errors,
                o.first,
                o.failed,
                o.held,
            ],
            &o.pairs,
            &o.bands,
        );
    }

    /// Add `o` by checked arithmetic (same shape); `ctx` names the beam in an error.
    fn checked_add(&mut self, o: &Self, ctx: &str) -> Result<(), TrialError> {
        self.measurements = add_u64(self.measurements, o.measurements, ctx)?;
        self.resolution_errors = add_u64(self.resolution_errors, o.resolution_errors, ctx)?;
        self.first = add_u64(self.first, o.first, ctx)?;
        self.failed = add_u64(self.failed, o.failed, ctx)?;
        self.held = add_u64(self.held, o.held, ctx)?;
        for (a, b) in self.pairs.iter_mut().zip(&o.pairs) {
            a.measurements = add_u64(a.measurements, b.measurements, ctx)?;
            a.errors = add_u64(a.errors, b.errors, ctx)?;
            a.predicted_fx = a
                .predicted_fx
                .checked_add(b.predicted_fx)
                .ok_or_else(|| overflow(ctx))?;
        }
        for (a, b) in self.bands.iter_mut().zip(&o.bands) {
            a.measurements = add_u64(a.measurements, b.measurements, ctx)?;
            a.errors = add_u64(a.errors, b.errors, ctx)?;
            a.resolved_ok = add_u64(a.resolved_ok, b.resolved_ok, ctx)?;
            a.sq_error_fx = a
                .sq_error_fx
                .checked_add(b.sq_error_fx)
                .ok_or_else(|| overflow(ctx))?;
        }
        Ok(())
    }

    /// Add counters given by parts: [measurements, resolution_errors, first, failed,
    /// held], the pairs and the bands (also the lanes' fixed-size per-beam counters).
    fn add_parts(&mut self, scalars: [u64; 5], pairs: &[PairCounts], bands: &[BandCounts]) {
        let [m, e, f, fl, h] = scalars;
        self.measurements += m;
        self.resolution_errors += e;
        self.first += f;
        self.failed += fl;
        self.held += h;
        for (a, b) in self.pairs.iter_mut().zip(pairs) {
            a.add(b);
        }
        for (a, b) in self.bands.iter_mut().zip(bands) {
            a.add(b);
        }
    }
}

fn overflow(ctx: &str) -> TrialError {
    TrialError::Merge(format!(
        "counter overflow ({ctx}): the sum exceeds the counter's range"
    ))
}

/// The sum of `it` by checked arithmetic (an overflow error names `ctx`).
fn sum_u64(it: impl Iterator<Item = u64>, ctx: &str) -> Result<u64, TrialError> {
    it.into_iter().try_fold(0u64, |acc, x| add_u64(acc, x, ctx))
}

/// `a + b`, or an overflow error naming `ctx`.
fn add_u64(a: u64, b: u64, ctx: &str) -> Result<u64, TrialError> {
    a.checked_add(b).ok_or_else(|| overflow(ctx))
}

/// The counters of a set of descents (mergeable, integer-only).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialCounts {
    /// Descents flown.
    pub descents: u64,
    /// Descents that switched to f4.
    pub switches: u64,
    /// Descents whose switch to f4 came early (a wrong latest range, SPEC A.2).
    pub premature_f4_switches: u64,
    /// Per beam.
    pub beams: Vec<BeamCounts>,
}

impl TrialCounts {
    /// Empty counters for `n_beams` beams and `n_rotation` rotation frequencies.
    pub fn new(n_beams: usize, n_rotation: usize) -> Self {
        Self {
            descents: 0,
            switches: 0,
            premature_f4_switches: 0,
            beams: vec![BeamCounts::new(n_rotation); n_beams],
        }
    }

    /// Add `o` (same shape) to `self`, every counter by checked arithmetic: on a shape
    /// mismatch or an overflow `self` is left as it was and the error names the counter.
    pub fn merge(&mut self, o: &TrialCounts) -> Result<(), TrialError> {
        if self.beams.len() != o.beams.len()
            || self
                .beams
                .iter()
                .zip(&o.beams)
                .any(|(a, b)| a.pairs.len() != b.pairs.len() || a.bands.len() != b.bands.len())
        {
            return Err(TrialError::Merge(
                "the partial results count different beams or frequencies".into(),
            ));
        }
        let mut m = self.clone();
        m.descents = add_u64(m.descents, o.descents, "descents")?;
        m.switches = add_u64(m.switches, o.switches, "switches")?;
        m.premature_f4_switches = add_u64(
            m.premature_f4_switches,
            o.premature_f4_switches,
            "premature_f4_switches",
        )?;
        for (i, (a, b)) in m.beams.iter_mut().zip(&o.beams).enumerate() {
            a.checked_add(b, &format!("beam {}", i + 1))?;
        }
        *self = m;
        Ok(())
    }

    /// Check that the counters are consistent with each other: every beam counts the
    /// rotation pairs plus "other" and "final" and [`N_BANDS`] bands; a beam's
    /// measurements are partitioned by `first + failed + held + Σ pairs` and by the
    /// bands; its resolution errors equal the pairs' and the bands' errors; the bands'
    /// errors and right resolutions sum to the pairs' resolutions; no pair has more
    /// errors than resolutions or a prediction above one per resolution; premature
    /// switches ≤ switches ≤ descents. The error names the first counter that fails.
    pub fn check_consistency(&self) -> Result<(), TrialError> {
        let bad = |what: String| Err(TrialError::Merge(format!("inconsistent counters: {what}")));
        if self.switches > self.descents {
            return bad(format!(
                "switches {} > descents {}",
                self.switches, self.descents
            ));
        }
        if self.premature_f4_switches > self.switches {
            return bad(format!(
                "premature_f4_switches {} > switches {}",
                self.premature_f4_switches, self.switches
            ));
        }
        let Some(first) = self.beams.first() else {
            return bad("no beam counters (a trial counts at least one beam)".into());
        };
        let n_pairs = first.pairs.len();
        for (i, b) in self.beams.iter().enumerate() {
            let beam = i + 1;
            if b.pairs.len() != n_pairs || n_pairs < 2 || b.bands.len() != N_BANDS {
                return bad(format!(
                    "beam {beam} has {} pair and {} band counters (expected {n_pairs} ≥ 2 and {N_BANDS})",
                    b.pairs.len(),
                    b.bands.len()
                ));
            }
            let ctx = format!("beam {beam}");
            let pair_m = sum_u64(b.pairs.iter().map(|p| p.measurements), &ctx)?;
            let pair_e = sum_u64(b.pairs.iter().map(|p| p.errors), &ctx)?;
            let parts = sum_u64([b.first, b.failed, b.held, pair_m].into_iter(), &ctx)?;
            if parts != b.measurements {
                return bad(format!(
                    "beam {beam}: first + failed + held + Σ pairs = {parts}, measurements {}",
                    b.measurements
                ));
            }
            let band_m = sum_u64(b.bands.iter().map(|x| x.measurements), &ctx)?;
            if band_m != b.measurements {
                return bad(format!(
                    "beam {beam}: Σ bands measurements = {band_m}, measurements {}",
                    b.measurements
                ));
            }
            let band_e = sum_u64(b.bands.iter().map(|x| x.errors), &ctx)?;
            if pair_e != b.resolution_errors || band_e != b.resolution_errors {
                return bad(format!(
                    "beam {beam}: resolution_errors {}, Σ pairs errors {pair_e}, Σ bands errors {band_e}",
                    b.resolution_errors
                ));
            }
            let band_ok = sum_u64(b.bands.iter().map(|x| x.resolved_ok), &ctx)?;
            if add_u64(band_e, band_ok, &ctx)? != pair_m {
                return bad(format!(
                    "beam {beam}: Σ bands (errors + resolved_ok) = {}, Σ pairs measurements {pair_m}",
                    band_e as u128 + band_ok as u128
                ));
            }
            for (j, p) in b.pairs.iter().enumerate() {
                if p.errors > p.measurements {
                    return bad(format!(
                        "beam {beam} pair {j}: errors {} > measurements {}",
                        p.errors, p.measurements
                    ));
                }
                if p.predicted_fx > p.measurements as u128 * (1u128 << 62) {
                    return bad(format!(
                        "beam {beam} pair {j}: predicted errors above one per resolution"
                    ));
                }
            }
            for (j, x) in b.bands.iter().enumerate() {
                if x.errors as u128 + x.resolved_ok as u128 > x.measurements as u128 {
                    return bad(format!(
                        "beam {beam} band {j}: errors + resolved_ok > measurements {}",
                        x.measurements
                    ));
                }
            }
        }
        Ok(())
    }

    /// [`Self::sum_beams`] by checked arithmetic (an overflow names the counter).
    pub fn try_sum_beams(&self, beams: Range<usize>) -> Result<BeamCounts, TrialError> {
        let n_rot = self
            .beams
            .first()
            .map_or(0, |b| b.pairs.len().saturating_sub(2));
        let mut s = BeamCounts::new(n_rot);
        for b in self.beams.iter().take(beams.end).skip(beams.start) {
            s.checked_add(b, "the summed beams")?;
        }
        Ok(s)
    }

    /// The counters of the beams `beams` (0-based) summed into one.
    pub fn sum_beams(&self, beams: Range<usize>) -> BeamCounts {
        let n_rot = self
            .beams
            .first()
            .map_or(0, |b| b.pairs.len().saturating_sub(2));
        let mut s = BeamCounts::new(n_rot);
        for b in self.beams.iter().take(beams.end).skip(beams.start) {
            s.add(b);
        }
        s
    }
}

/// Intervals per unit of z of the erfc table.
const ERFC_PER_UNIT: f64 = 256.0;
/// The table covers z ∈ [0, ERFC_Z_MAX); beyond, the accurate function is called.
const ERFC_Z_MAX: f64 = 6.5;

/// The cubic Hermite pieces of erfc on [0, 6.5): per interval [z_i, z_i + h],
/// h = 1/256, the coefficients of p(t) = c0 + c1·t + c2·t² + c3·t³, t ∈ [0, 1), matching
/// erfc and its derivative −(2/√π)·e^(−z²) at both ends (values from radnav-core's
/// accurate Q(x): erfc(z) = 2·Q(√2·z)).
fn erfc_table() -> &'static [[f64; 4]] {
    static TABLE: std::sync::OnceLock<Vec<[f64; 4]>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let n = (ERFC_Z_MAX * ERFC_PER_UNIT) as usize;
        let h = 1.0 / ERFC_PER_UNIT;
        let f = |z: f64| 2.0 * radnav_core::stats::normal_sf(z * std::f64::consts::SQRT_2);
        let df = |z: f64| -std::f64::consts::FRAC_2_SQRT_PI * (-z * z).exp();
        (0..n)
            .map(|i| {
                let (z0, z1) = (i as f64 * h, (i + 1) as f64 * h);
                let (f0, f1, d0, d1) = (f(z0), f(z1), h * df(z0), h * df(z1));
                [
                    f0,
                    d0,
                    3.0 * (f1 - f0) - 2.0 * d0 - d1,
                    2.0 * (f0 - f1) + d0 + d1,
                ]
            })
            .collect()
    })
}

/// The complementary error function erfc(x), for the predicted counts of the per-slot
/// hot loop: a cubic Hermite table on |x| < 6.5 (interval 1/256; relative error below
/// 3e-8 there, see `erfc_table_is_accurate`), radnav-core's accurate Q beyond;
/// erfc(−z) = 2 − erfc(z). About a quarter of the cost of an `exp`; the accurate Φ and
/// the Clopper–Pearson interval of the summaries are radnav-core's `stats`.
#[inline]
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let v = if z < ERFC_Z_MAX {
        let s = z * ERFC_PER_UNIT;
        let i = s as usize;
        let t = s - i as f64;
        let c = erfc_table()[i];
        ((c[3] * t + c[2]) * t + c[1]) * t + c[0]
    } else if z.is_nan() {
        return f64::NAN;
    } else {
        2.0 * radnav_core::stats::normal_sf(z * std::f64::consts::SQRT_2)
    };
    if x >= 0.0 {
        v
    } else {
        2.0 - v
    }
}

/// x.round() (half away from zero) exactly for |x| < 2⁵¹ without libm (baseline x86-64
/// has no rounding instruction: `round` is a call): ±(⌊a⌋ + [a − ⌊a⌋ ≥ ½]), a = |x|; the
/// difference a − ⌊a⌋ is exact. Larger |x| and NaN give some value or NaN (callers
/// check the range).
#[inline(always)]
pub(crate) fn round_half_away_small(x: f64) -> f64 {
    let a = x.abs();
    let fl = crate::fastmath::floor_small(a);
    let r = fl + if a - fl >= 0.5 { 1.0 } else { 0.0 };
    if x < 0.0 {
        -r
    } else {
        r
    }
}

/// SPEC A.4: the probability that pairwise rounding fails,
/// 1 − P_s = 1 − (2Φ(M/(2√(σ1² + σ2²))) − 1) = erfc(M/(2√2·√(σ1² + σ2²))).
/// Returns 0 when the argument exceeds 6.5 (erfc(6.5) ≈ 4e-20: below the fixed-point
/// resolution of the sums).
#[inline]
pub fn pair_failure_probability(m_m: f64, sigma1_m: f64, sigma2_m: f64) -> f64 {
    pair_failure_probability_se2(m_m, sigma1_m * sigma1_m + sigma2_m * sigma2_m)
}

/// [`pair_failure_probability`] from σ_e² = σ1² + σ2² (as it computes it).
#[inline]
pub(crate) fn pair_failure_probability_se2(m_m: f64, se2: f64) -> f64 {
    // z² = M²/(8σ_e²) > 42.25 ⇔ z > 6.5
    if se2 <= 0.0 || m_m * m_m > 338.0 * se2 {
        return 0.0;
    }
    erfc(m_m / (2.0 * std::f64::consts::SQRT_2 * se2.sqrt()))
}

/// The near-integer ratio L1 : L2 ≈ p : q (coprime, q ≤ 12, relative mismatch below
/// 1e-3) and the pair's largest common step M = (L1/p + L2/q)/2 (SPEC A.4: 609.6 m for
/// 2438 : 1829 = 4 : 3; 365.8 m for 1829 : 1463 = 5 : 4; 487.7 m for 1463 : 2438 = 3 : 5).
/// The printed half-wavelengths are only close to the ratios; the mean of the two steps
/// is used (they differ by 0.17 m out of 609 for (f1,f2)).
pub fn common_step_m(l1_m: f64, l2_m: f64) -> Result<(i64, i64, f64), TrialError> {
    for q in 1..=12i64 {
        let p = (l1_m / l2_m * q as f64).round() as i64;
        if p < 1 {
            continue;
        }
        let (m1, m2) = (l1_m / p as f64, l2_m / q as f64);
        if (m1 - m2).abs() < 1e-3 * m1 && gcd(p, q) == 1 {
            return Ok((p, q, 0.5 * (m1 + m2)));
        }
    }
    Err(TrialError::InvalidParameter {
        param: "instrument.rotation_half_wavelengths_m",
        reason: format!("{l1_m} m : {l2_m} m is not close to a ratio of integers ≤ 12"),
    })
}

fn gcd(a: i64, b: i64) -> i64 {
    if b == 0 {
        a.abs()
    } else {
        gcd(b, a % b)
    }
}

/// Pairwise robust CRT on two residues (SPEC A.4 (b) for two frequencies): with
/// L1 ≈ p·M, L2 ≈ q·M (p, q coprime), n1·p − n2·q = r is recovered by rounding,
/// r = round((B2 − B1)/M), then n1 ≡ r·p⁻¹ (mod q) in [0, q), n2 = (n1·p − r)/q (shifted
/// by one period (q, p) if negative). Exact while |ε1 − ε2| < M/2 and D below the lcm
/// p·q·M; the failure probability is exactly the pairwise formula. The range is the
/// newer measurement's n2·L2 + B2; `margin` is M/2 − |B2 − B1 − r·M| (m), the distance
/// from the edge of the guaranteed region.
#[derive(Debug, Clone, PartialEq)]
pub struct PairCrt {
    l: [f64; 2],
    p: i64,
    q: i64,
    m: f64,
    /// p⁻¹ mod q.
    p_inv: i64,
    /// n2 of [`Self::solve`] for r = −R ..= R, R = [`Self::r_max`] (the r of residues
    /// in [0, L) lie in [−p, q]).
    n2_of_r: Vec<i64>,
}

impl PairCrt {
    /// A resolver for older `l1_m`, newer `l2_m`, for ranges up to the trial's bound
    /// [`SEED_MAX_RANGE_M`]: refused (an error with the numbers) when the pair's
    /// unambiguous range does not exceed it — equal or near-equal half-wavelengths, or an
    /// lcm p·q·M at or below the bound — since ranges past the lcm would be answered
    /// modulo it.
    pub fn new(l1_m: f64, l2_m: f64) -> Result<Self, TrialError> {
        crate::ambiguity::check_unambiguous(&[l1_m, l2_m], SEED_MAX_RANGE_M)
            .map_err(SimError::from)?;
        let (p, q, m) = common_step_m(l1_m, l2_m)?;
        let lcm_m = (p * q) as f64 * m;
        if lcm_m <= SEED_MAX_RANGE_M {
            return Err(TrialError::InvalidParameter {
                param: "instrument.rotation_half_wavelengths_m",
                reason: format!(
                    "{l1_m} m : {l2_m} m ≈ {p} : {q} has the unambiguous range p·q·M = \
                     {lcm_m:.1} m, not above the range bound {SEED_MAX_RANGE_M} m"
                ),
            });
        }
        let p_inv = (0..q)
            .find(|&i| (i * p).rem_euclid(q) == 1 % q)
            .unwrap_or(0);
        let mut c = Self {
            l: [l1_m, l2_m],
            p,
            q,
            m,
            p_inv,
            n2_of_r: Vec::new(),
        };
        let r_max = c.r_max();
        c.n2_of_r = (-r_max..=r_max).map(|r| c.n_of_r(r).1).collect();
        Ok(c)
    }

    /// The largest |r| the table [`Self::n2_of_r`] covers: p + q + 1.
    pub(crate) fn r_max(&self) -> i64 {
        self.p + self.q + 1
    }

    /// The pair step M (m).
    #[cfg(test)]
    pub(crate) fn step_m(&self) -> f64 {
        self.m
    }

    /// (n1, n2) for the rounded difference r.
    #[inline]
    fn n_of_r(&self, r: i64) -> (i64, i64) {
        let mut n1 = (r * self.p_inv).rem_euclid(self.q);
        let mut n2 = (n1 * self.p - r).div_euclid(self.q);
        if n2 < 0 {
            n1 += self.q;
            n2 += self.p;
        }
        (n1, n2)
    }

    /// n2 of [`Self::solve`], bit for bit, without its integer divisions or a libm
    /// `round` when its table (r = −R ..= R) covers the residues; other x (|r| > R, NaN) by
    /// `solve`.
    #[inline]
    pub fn solve_n2(&self, b1: f64, b2: f64) -> i64 {
        match self.table_n2(b1, b2) {
            (n2, true) => n2,
            _ => self.solve(b1, b2).1,
        }
    }

    /// The table route of [`Self::solve_n2`], branch-free (the statistical trial's lanes
    /// run it over a lane group of descents at once): r = round((B2 − B1)/M) half away
    /// from zero as ±(⌊a⌋ + [a − ⌊a⌋ ≥ ½]), a = |x| (exact for a < 2⁵¹), then n2 from the
    /// table over r; and whether |r| ≤ R (false also for NaN), i.e. whether that n2 is
    /// `solve`'s.
    #[inline(always)]
    pub(crate) fn table_n2(&self, b1: f64, b2: f64) -> (i64, bool) {
        let r = round_half_away_small((b2 - b1) / self.m);
        let r_max = self.r_max();
        let inside = r.abs() <= r_max as f64;
        let i = crate::fastmath::rint_to_int(if inside { r } else { 0.0 }) + r_max;
        // (the table has 2R + 1 ≥ 5 entries by construction, so i ∈ [0, 2R] when inside;
        // the clamp keeps an outside lane's index in range without a branch, and a
        // caller that checks `!table_is_empty()` before a loop of these lets the
        // compiler drop the bound check)
        let t = &self.n2_of_r;
        let n2 = t[(i.max(0) as usize).min(t.len().saturating_sub(1))];
        (n2, inside)
    }

    /// Whether the table of [`Self::table_n2`] is empty (never, by construction).
    #[inline(always)]
    pub(crate) fn table_is_empty(&self) -> bool {
        self.n2_of_r.is_empty()
    }

    /// (n1, n2, margin) for residues b1 (older), b2 (newer).
    #[inline]
    pub fn solve(&self, b1: f64, b2: f64) -> (i64, i64, f64) {
        let x = (b2 - b1) / self.m;
        let r = x.round() as i64;
        let (n1, n2) = self.n_of_r(r);
        (n1, n2, 0.5 * self.m - (x - r as f64).abs() * self.m)
    }
}

impl Resolver for PairCrt {
    fn half_wavelengths_m(&self) -> &[f64] {
        &self.l
    }
    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
        let r = obs.residues_m;
        if r.len() != 2 || !(r[0] >= 0.0 && r[0] < self.l[0] && r[1] >= 0.0 && r[1] < self.l[1]) {
            return Err(AmbiguityError::InvalidObservation(format!(
                "pair CRT needs two residues in [0, L), got {r:?}"
            )));
        }
        let (n1, n2, margin) = self.solve(r[0], r[1]);
        let mut n = [0i64; RES_MAX];
        n[0] = n1;
        n[1] = n2;
        Ok(Resolution {
            range_m: n2 as f64 * self.l[1] + r[1],
            n,
            n_len: 2,
            status: Status::Fixed,
            margin,
        })
    }
}

/// The seed method's parameters in a trial (SPEC A.4 (a): k = 4, Δ = 0.05, D̃ = 7300 m).
pub const SEED_K: i64 = 4;
/// Δ of the seed method.
pub const SEED_DELTA: f64 = 0.05;
/// D̃ of the seed method, m.
pub const SEED_MAX_RANGE_M: f64 = 7300.0;
/// Buckets of the seed's table in a trial: four times the library's default
/// ([`crate::ambiguity::seed::DEFAULT_BUCKETS`]), because the trial makes billions of
/// lookups. On `paper-2mps` at σ_rel 0.01, 0.36 % of the lane lookups miss the table and
/// take the scan, against 2.4 % with the default. That is 2.9 instructions per
/// measurement fewer (callgrind, docs/BENCHMARKS.md, session 7). The cost is about 25
/// million instructions more to build each pair table, done once per trial (the three
/// pairs of the rotation in `Trial::new`, the others on first use: `LazySeed`). The
/// decisions are the scan's at any bucket count.
pub const TRIAL_SEED_BUCKETS: usize = 4 * crate::ambiguity::seed::DEFAULT_BUCKETS;

/// "No frequency yet" (a beam's last frequency before its first slot), in the fast
/// path's loops.
const NONE: usize = usize::MAX;

/// A trial's setup: the scenario (as descent parameters) and the method.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSetup {
    /// The scenario's descent parameters (the trial turns `processing.estimate` off).
    pub params: DescentParams,
    /// The resolver.
    pub method: TrialMethod,
}

/// Per-pair data of the fast path: the pair's resolver, called without the trait's
/// input checks (the fast path's residues lie in [0, L) by construction).
#[derive(Debug, Clone)]
struct FastPair {
    crt: Option<PairCrt>,
    seed: Option<LazySeed>,
}

/// A pair's seed resolver whose bucket table ([`TRIAL_SEED_BUCKETS`], tens of millions
/// of instructions to build) is built on first use: the fast path pairs only consecutive
/// frequencies of the rotation, whose tables `Trial::new` builds; the three other
/// ordered pairs are built only if a descent needs one (a beam that missed a slot). The
/// table changes no decision, only how fast it is found.
#[derive(Debug, Clone)]
struct LazySeed {
    plain: SeedResolver,
    tabled: std::sync::OnceLock<SeedResolver>,
}

impl LazySeed {
    fn new(plain: SeedResolver) -> Self {
        Self {
            plain,
            tabled: std::sync::OnceLock::new(),
        }
    }

    /// The resolver with its bucket table (built now if not yet).
    #[inline]
    fn get(&self) -> &SeedResolver {
        self.tabled
            .get_or_init(|| self.plain.clone().with_bucket_table(TRIAL_SEED_BUCKETS))
    }
}

/// Per-run geometry of the fast path: c_k = n·q_k per beam and direction.
#[derive(Debug, Clone, Copy)]
struct FastGeom {
    c: [[f64; 5]; MAX_BEAMS],
    n_dirs: usize,
    /// The pattern-mean range factor per beam, Σ_k (−1/c_k) · (1/K), in the engine's
    /// operation order (the engine's plane fast path), so the truth is h·f bit for bit.
    f_mean: [f64; MAX_BEAMS],
}

/// The per-trial constants of the two fast slot loops (the scalar [`Trial::fly_fast`]
/// and the lanes), computed once in one place so both loops start from the same values.
#[derive(Clone, Copy)]
struct LoopConsts<'a> {
    traj: &'a crate::trajectory::Trajectory,
    /// The plane's unit normal (the ground's x axis when there is none).
    normal: GroundVector,
    nb: usize,
    n_slots: u64,
    slot_s: f64,
    final_f: Option<usize>,
    switch_range_m: f64,
    /// L and 1/L per frequency (0 beyond the schedule's frequencies).
    len: [f64; MAX_FREQS],
    inv_l: [f64; MAX_FREQS],
    /// The first D_last per beam: the range expected at the start altitude (SPEC A.4 a).
    d_last0: [f64; MAX_BEAMS],
}

/// A trial, ready to fly descents.
pub struct Trial {
    descent: Descent,
    method: TrialMethod,
    n_beams: usize,
    n_rotation: usize,
    final_f: Option<usize>,
    /// M per (old, new) rotation pair.
    step_m: [[f64; MAX_FREQS]; MAX_FREQS],
    /// Fast-path pairs [old][new].
    fast: Vec<Vec<Option<FastPair>>>,
    /// [`Self::pair_index`] for every (old, new), precomputed (no division in the loop).
    pair_idx: [[usize; MAX_FREQS]; MAX_FREQS],
    plane_normal: Option<GroundVector>,
}

impl std::fmt::Debug for Trial {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trial")
            .field("method", &self.method)
            .field("descent", &self.descent)
            .finish()
    }
}

fn factory(
    method: TrialMethod,
) -> impl Fn(&ResolverParams, &[f64]) -> Result<BoxedResolver, SimError> {
    move |p: &ResolverParams, l: &[f64]| -> Result<BoxedResolver, SimError> {
        let pair = || -> Result<(f64, f64), SimError> {
            match *l {
                [l1, l2] => Ok((l1, l2)),
                _ => Err(SimError::param(
                    "processing.resolver",
                    format!("a pair resolver takes two frequencies, got {}", l.len()),
                )),
            }
        };
        match (method, *p) {
            (
                TrialMethod::Seed,
                ResolverParams::Seed {
                    k,
                    delta,
                    max_range_m,
                },
            ) => {
                // Without a bucket table: the general engine flies only the descents
                // off the fast path, and the table changes no decision.
                let (l1, l2) = pair()?;
                Ok(Box::new(SeedResolver::new(l1, l2, k, max_range_m, delta)?))
            }
            (TrialMethod::Crt, _) => {
                let (l1, l2) = pair()?;
                Ok(Box::new(PairCrt::new(l1, l2).map_err(|e| {
                    SimError::param("processing.resolver", e.to_string())
                })?))
            }
            _ => standard_resolver(p, l),
        }
    }
}

impl Trial {
    /// Build the trial (validates the scenario, builds resolvers).
    #[allow(clippy::needless_range_loop)]
    pub fn new(setup: TrialSetup) -> Result<Self, TrialError> {
        let mut params = setup.params;
        params.processing.estimate = false;
        match setup.method {
            TrialMethod::Seed | TrialMethod::Crt => {
                params.processing.resolver = ResolverParams::Seed {
                    k: SEED_K,
                    delta: SEED_DELTA,
                    max_range_m: SEED_MAX_RANGE_M,
                };
            }
            TrialMethod::Ml => {
                if !matches!(params.processing.resolver, ResolverParams::Ml { .. }) {
                    params.processing.resolver = ResolverParams::Ml {
                        max_range_m: SEED_MAX_RANGE_M,
                        failure_rate: 0.005,
                        prior_rate_sigma_mps: 0.5,
                    };
                }
            }
        }
        let descent = Descent::new(params, &factory(setup.method))?;
        let sch = descent.schedule();
        let n_rotation = sch.n_rotation();
        let mut step_m = [[f64::NAN; MAX_FREQS]; MAX_FREQS];
        let mut fast = Vec::with_capacity(n_rotation);
        for old in 0..n_rotation {
            let mut row = Vec::with_capacity(n_rotation);
            for new in 0..n_rotation {
                if old == new {
                    row.push(None);
                    continue;
                }
                let (l1, l2) = (sch.half_wavelength_m(old), sch.half_wavelength_m(new));
                step_m[old][new] = match common_step_m(l1, l2) {
                    Ok(v) => v.2,
                    Err(e) if setup.method != TrialMethod::Ml => return Err(e),
                    Err(_) => f64::NAN,
                };
                let fp = match setup.method {
                    TrialMethod::Seed => {
                        let seed = SeedResolver::new(l1, l2, SEED_K, SEED_MAX_RANGE_M, SEED_DELTA)
                            .map_err(SimError::from)?;
                        let seed = LazySeed::new(seed);
                        // the rotation's consecutive pairs, which every descent uses,
                        // built here (not in the timed loop)
                        if new == (old + 1) % n_rotation {
                            seed.get();
                        }
                        FastPair {
                            seed: Some(seed),
                            crt: None,
                        }
                    }
                    TrialMethod::Crt | TrialMethod::Ml => FastPair {
                        crt: PairCrt::new(l1, l2).ok(),
                        seed: None,
                    },
                };
                row.push(Some(fp));
            }
            fast.push(row);
        }
        let plane_normal = match &descent.params().terrain {
            Terrain::Plane(pl) => Some(pl.normal()),
            Terrain::HeightMap(_) => None,
        };
        let mut t = Self {
            n_beams: descent.params().beams.len(),
            final_f: sch.final_index(),
            n_rotation,
            step_m,
            fast,
            pair_idx: [[0; MAX_FREQS]; MAX_FREQS],
            plane_normal,
            method: setup.method,
            descent,
        };
        for fo in 0..MAX_FREQS {
            for f in 0..MAX_FREQS {
                t.pair_idx[fo][f] = t.pair_index(fo, f);
            }
        }
        Ok(t)
    }

    /// The number of beams.
    pub fn n_beams(&self) -> usize {
        self.n_beams
    }
    /// The number of rotation frequencies.
    pub fn n_rotation(&self) -> usize {
        self.n_rotation
    }
    /// The method.
    pub fn method(&self) -> TrialMethod {
        self.method
    }
    /// The descent engine (the oracle).
    pub fn descent(&self) -> &Descent {
        &self.descent
    }
    /// Empty counters of this trial's shape.
    pub fn empty_counts(&self) -> TrialCounts {
        TrialCounts::new(self.n_beams, self.n_rotation)
    }

    /// Counter index of a resolution paired (older `fo`, newer `f`).
    #[inline]
    fn pair_index(&self, fo: usize, f: usize) -> usize {
        if Some(f) == self.final_f || Some(fo) == self.final_f {
            self.n_rotation + 1
        } else if fo != f && (fo + 1) % self.n_rotation == f {
            fo
        } else {
            self.n_rotation
        }
    }

    /// Fly descent `run` with the general engine, adding to `acc`.
    pub fn fly_general(
        &self,
        seed: u64,
        run: u64,
        acc: &mut TrialCounts,
    ) -> Result<(), TrialError> {
        let mut sink = CountSink {
            trial: self,
            acc,
            last: [None; MAX_BEAMS],
            err: None,
        };
        let out = self.descent.run(seed, run, &mut sink)?;
        if let Some(e) = sink.err.take() {
            return Err(e);
        }
        acc.descents += 1;
        if let Some(sw) = out.switch {
            acc.switches += 1;
            if sw.early {
                acc.premature_f4_switches += 1;
            }
        }
        Ok(())
    }

    /// Fly descent `run`, by the fast path when it applies, adding to `acc`.
    pub fn fly(&self, seed: u64, run: u64, acc: &mut TrialCounts) -> Result<(), TrialError> {
        match self.fast_setup(seed, run)? {
            Some(g) => self.fly_fast(seed, run, &g, acc, &mut |_, _| {}),
            None => self.fly_general(seed, run, acc),
        }
    }

    /// The per-beam pattern factors g_b of run `run`, when the fast path applies (plane
    /// terrain, no dropout, every direction hits the plane).
    fn fast_setup(&self, seed: u64, run: u64) -> Result<Option<FastGeom>, TrialError> {
        let p = self.descent.params();
        let Some(n) = self.plane_normal else {
            return Ok(None);
        };
        if self.method == TrialMethod::Ml {
            return Ok(None);
        }
        if p.noise.dropout_probability > 0.0 {
            return Ok(None);
        }
        let att = *self.descent.trajectory().attitude();
        let mut omega_rng = Stream::new(seed, run, StreamId::BEAM_PATTERN);
        let mut g = FastGeom {
            c: [[0.0; 5]; MAX_BEAMS],
            n_dirs: 1,
            f_mean: [0.0; MAX_BEAMS],
        };
        for (b, gb) in g.c.iter_mut().enumerate().take(self.n_beams) {
            let u = p.beams.u(b);
            let dirs: Vec<InstrumentVector> = match p.pattern {
                PatternParams::Axis => vec![u],
                PatternParams::FiveDirection { vectors, .. } => {
                    let w = p.pattern.draw_omega(&mut omega_rng).unwrap_or(0.0);
                    five_directions(u, w, vectors)?.to_vec()
                }
            };
            for (ck, q) in gb.iter_mut().zip(&dirs) {
                *ck = n.dot(att.to_ground(*q));
                if *ck >= 0.0 {
                    return Ok(None);
                }
            }
            g.n_dirs = dirs.len();
            let fsum: f64 = gb[..dirs.len()].iter().fold(0.0, |acc, &c| acc + -1.0 / c);
            g.f_mean[b] = fsum * (1.0 / dirs.len() as f64);
        }
        Ok(Some(g))
    }

    /// The constants of the fast slot loops.
    fn loop_consts(&self) -> LoopConsts<'_> {
        let d = &self.descent;
        let p = d.params();
        let sch = d.schedule();
        let mut len = [0.0; MAX_FREQS];
        let mut inv_l = [0.0; MAX_FREQS];
        for fi in 0..sch.n_freqs().min(MAX_FREQS) {
            len[fi] = sch.half_wavelength_m(fi);
            inv_l[fi] = 1.0 / len[fi];
        }
        let mut d_last0 = [0.0; MAX_BEAMS];
        let h0 = p.trajectory.start_altitude_m;
        for (b, dl) in d_last0.iter_mut().enumerate().take(self.n_beams) {
            *dl = h0 / (-p.beams.u(b).x()).max(1e-6);
        }
        LoopConsts {
            traj: d.trajectory(),
            normal: self
                .plane_normal
                .unwrap_or(GroundVector::new(1.0, 0.0, 0.0)),
            nb: self.n_beams,
            n_slots: d.slot_count(),
            slot_s: sch.slot_s(),
            final_f: self.final_f,
            switch_range_m: sch.switch_range_m(),
            len,
            inv_l,
            d_last0,
        }
    }

    /// One slot's resolution on the fast path, shared by the scalar loop and the lanes'
    /// per-lane code: on f4, or after the same frequency or f4, by the prediction from
    /// D_last (`on_prediction`); a beam's first slot not at all (counted in `first`);
    /// otherwise the pair (older frequency `fo`, this one `f`) by the trial's method, the
    /// seed's scan possibly failing (counted in `failed`). Returns (range, n, the
    /// paired frequency, the SPEC A.4 pair prediction: 0 on the prediction route and for
    /// a pair outside the rotation, which the formula is not summed over).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn fast_resolution(
        &self,
        (fo, f, is_final): (usize, usize, bool),
        (d_last, b_old, sigma_old): (f64, f64, f64),
        (bres, sigma, l): (f64, f64, f64),
        (first, failed): (&mut u64, &mut u64),
    ) -> Result<Option<(f64, i64, usize, f64)>, TrialError> {
        if is_final || (fo != NONE && (fo == f || Some(fo) == self.final_f)) {
            let fo2 = if is_final { f } else { fo };
            let (r, n) = on_prediction(d_last, bres, l);
            return Ok(Some((r, n, fo2, 0.0)));
        }
        if fo == NONE {
            *first += 1;
            return Ok(None);
        }
        let missing = || SimError::param("processing.resolver", "missing pair resolver");
        let fp = self.fast[fo][f].as_ref().ok_or_else(missing)?;
        let pf = if self.pair_idx[fo][f] < self.n_rotation {
            pair_failure_probability(self.step_m[fo][f], sigma_old, sigma)
        } else {
            0.0
        };
        let n2 = match self.method {
            TrialMethod::Seed => {
                let seed = fp.seed.as_ref().map(LazySeed::get).ok_or_else(missing)?;
                seed_n2(seed, b_old, bres, d_last)
            }
            TrialMethod::Crt | TrialMethod::Ml => {
                let crt = fp.crt.as_ref().ok_or_else(missing)?;
                Some(crt.solve_n2(b_old, bres))
            }
        };
        Ok(match n2 {
            Some(n2) => Some((n2 as f64 * l + bres, n2, fo, pf)),
            None => {
                *failed += 1;
                None
            }
        })
    }

    /// Count a resolution of frequency `f` from [`Self::fast_resolution`] against the
    /// slot's true integer and range (the scalar loop and the lanes' per-lane code):
    /// returns (range, wrong), the beam's new D_last and whether it is wrong.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn count_fast(
        &self,
        pairs: &mut [PairCounts],
        band: &mut BandCounts,
        resolution_errors: &mut u64,
        f: usize,
        (range, n, fo2, pf): (f64, i64, usize, f64),
        n_true: i64,
        dtrue: f64,
    ) -> (f64, bool) {
        let wrong = n != n_true;
        let pc = &mut pairs[self.pair_idx[fo2][f]];
        count_resolution(pc, band, resolution_errors, wrong, pf, range - dtrue);
        (range, wrong)
    }

    /// The fast path (plane terrain): the same slot loop as [`Descent::run`] with
    /// estimation off, specialised. See the module docs.
    fn fly_fast(
        &self,
        seed: u64,
        run: u64,
        g: &FastGeom,
        acc: &mut TrialCounts,
        on_slot: &mut impl FnMut(u64, Option<i64>),
    ) -> Result<(), TrialError> {
        let sch = self.descent.schedule();
        let noise = self.descent.params().noise.range;
        let LoopConsts {
            traj,
            normal,
            nb,
            n_slots,
            slot_s,
            final_f,
            switch_range_m: switch_range,
            inv_l,
            d_last0,
            ..
        } = self.loop_consts();
        let mut noise_rng = Stream::new(seed, run, StreamId::RANGE_NOISE);

        let mut last_f = [NONE; MAX_BEAMS];
        let mut last_b = [0.0f64; MAX_BEAMS];
        let mut last_sigma = [0.0f64; MAX_BEAMS];
        let mut d_last = d_last0;
        let mut resolved_once = [false; MAX_BEAMS];
        let mut last_wrong = [false; MAX_BEAMS];
        let mut switch_cycle: Option<u64> = None;
        let mut early = false;
        let mut k = 0u64;
        let mut cycle = 0u64;
        let n_rot = self.n_rotation;
        // cycle mod n_rotation, kept incrementally (Schedule::frequency without a division)
        let mut rot = 0usize;
        while k < n_slots {
            let f = match (switch_cycle, final_f) {
                (Some(sc), Some(ff)) if cycle >= sc => ff,
                _ => rot,
            };
            debug_assert_eq!(f, sch.frequency(cycle, switch_cycle));
            let l = sch.half_wavelength_m(f);
            let is_final = Some(f) == final_f;
            let mut beams_done = 0usize;
            for b in 0..nb {
                if k >= n_slots {
                    break;
                }
                beams_done += 1;
                let t = k as f64 * slot_s;
                let pos = traj.state(t).position_m;
                let alt = pos.x();
                let h = normal.dot(pos);
                // Drawn every slot, as the engine does, so the stream stays aligned.
                let xi = noise_rng.normal();
                if h <= 0.0 {
                    // Below the plane: a miss for every direction (as the engine).
                    k += 1;
                    continue;
                }
                // The pattern mean h·f_b, as the engine's plane fast path computes it
                // (bit-identical truth: the seed method's D_last test meets exact ties).
                let dtrue = h * g.f_mean[b];
                let sigma = noise.sigma_m(dtrue, l);
                let noisy = dtrue + sigma * xi;
                // The engine's residue and true integer, bit for bit.
                let bres = wrap_fast(noisy, l, inv_l[f]);
                let n_true = round_fast((noisy - bres) * inv_l[f]);
                let bc = &mut acc.beams[b];
                bc.measurements += 1;
                let band = band_index(alt);
                bc.bands[band].measurements += 1;
                let fo = last_f[b];
                let resolved = self.fast_resolution(
                    (fo, f, is_final),
                    (d_last[b], last_b[b], last_sigma[b]),
                    (bres, sigma, l),
                    (&mut bc.first, &mut bc.failed),
                )?;
                on_slot(k, resolved.map(|r| r.1));
                if let Some(r) = resolved {
                    let (range, wrong) = self.count_fast(
                        &mut bc.pairs,
                        &mut bc.bands[band],
                        &mut bc.resolution_errors,
                        f,
                        r,
                        n_true,
                        dtrue,
                    );
                    d_last[b] = range;
                    resolved_once[b] = true;
                    last_wrong[b] = wrong;
                }
                last_f[b] = f;
                last_b[b] = bres;
                last_sigma[b] = sigma;
                k += 1;
            }
            // (k is a multiple of nb exactly when the cycle completed all beams)
            if beams_done == nb && switch_cycle.is_none() && final_f.is_some() {
                let all = resolved_once.iter().take(nb).all(|&r| r);
                let dmax = d_last.iter().take(nb).fold(0.0f64, |a, &v| a.max(v));
                if all && dmax < switch_range {
                    switch_cycle = Some(cycle + 1);
                    early = last_wrong.iter().take(nb).any(|&w| w);
                }
            }
            cycle += 1;
            rot = if rot + 1 == n_rot { 0 } else { rot + 1 };
        }
        acc.descents += 1;
        if switch_cycle.is_some() {
            acc.switches += 1;
            if early {
                acc.premature_f4_switches += 1;
            }
        }
        Ok(())
    }
}

/// A non-negative value rounded to the nearest integer (half up), for the fixed-point
/// sums; saturates at 2⁶³ − 1 (far above any term: P ≤ 1 is 2⁶², a 2 km error 2⁵⁴).
/// Through i64: one conversion instruction on baseline x86-64 (u64 needs a compare and
/// a fix-up).
#[inline(always)]
fn fixed(v: f64) -> u128 {
    (v + 0.5).max(0.0) as i64 as u64 as u128
}

/// Count one resolution (the three loops: scalar, lanes, the engine's sink): its pair's
/// measurement and prediction, and either an error (pair, beam, band) or the band's
/// squared range error `e_m` of a right one.
#[inline(always)]
fn count_resolution(
    pc: &mut PairCounts,
    bd: &mut BandCounts,
    resolution_errors: &mut u64,
    wrong: bool,
    pf: f64,
    e_m: f64,
) {
    pc.measurements += 1;
    pc.predicted_fx += fixed(pf * P_SCALE);
    if wrong {
        pc.errors += 1;
        *resolution_errors += 1;
        bd.errors += 1;
    } else {
        bd.resolved_ok += 1;
        bd.sq_error_fx += fixed(e_m * e_m * SQ_SCALE);
    }
}

/// Altitude band of `alt_m`.
#[inline]
fn band_index(alt_m: f64) -> usize {
    let i = (alt_m.max(0.0) / BAND_M) as usize;
    i.min(N_BANDS - 1)
}

/// Resolve against the prediction: n = max(0, round((D_pred − B)/L)) (as the engine).
#[inline]
fn on_prediction(pred: f64, b: f64, l: f64) -> (f64, i64) {
    let n = match prediction_n_small(pred, b, l) {
        (n, true) => n,
        _ => round_fast((pred - b) / l).max(0),
    };
    (n as f64 * l + b, n)
}

/// The n of [`on_prediction`], branch-free (the statistical trial's lanes run it over a
/// lane group at once): ±⌊|v| + ½⌋, v = (D_pred − B)/L, without a float→int conversion,
/// then max(0); and whether it is exact (|v| + ½ < 2⁵¹; false for NaN). With false the
/// n is meaningless.
#[inline(always)]
pub(crate) fn prediction_n_small(pred: f64, b: f64, l: f64) -> (i64, bool) {
    let v = (pred - b) / l;
    let a = v.abs() + 0.5;
    let fl = crate::fastmath::floor_small(a);
    let n = crate::fastmath::rint_to_int(if v < 0.0 { -fl } else { fl }).max(0);
    (n, a < 2_251_799_813_685_248.0)
}

/// The seed method's decision for the fast path: n2 of the newer residue (None: failed),
/// by [`SeedResolver::resolve_pair`] — the resolver's own two-pass scan, so the fast
/// path and the engine share one implementation.
#[inline(always)]
fn seed_n2(r: &SeedResolver, b1: f64, b2: f64, d_last: f64) -> Option<i64> {
    r.resolve_pair_n2(b1, b2, d_last)
}

/// The counting sink of the general engine.
struct CountSink<'a> {
    trial: &'a Trial,
    acc: &'a mut TrialCounts,
    /// Per beam: σ of the latest residue's noise.
    last: [Option<f64>; MAX_BEAMS],
    err: Option<TrialError>,
}

impl DescentSink for CountSink<'_> {
    fn slot(&mut self, r: &SlotRecord) {
        if matches!(r.status, SlotStatus::Miss | SlotStatus::Dropout) {
            return;
        }
        let t = self.trial;
        let Some(dtrue) = r.true_range_m else { return };
        let sigma = t
            .descent
            .params()
            .noise
            .range
            .sigma_m(dtrue, r.half_wavelength_m);
        let prev = self.last[r.beam].replace(sigma);
        let bc = &mut self.acc.beams[r.beam];
        bc.measurements += 1;
        let band = band_index(r.altitude_m);
        bc.bands[band].measurements += 1;
        match r.status {
            SlotStatus::First => bc.first += 1,
            SlotStatus::Failed => bc.failed += 1,
            SlotStatus::Held => bc.held += 1,
            _ => {
                let (Some(fo), Some(range)) = (r.paired_with, r.range_m) else {
                    self.err = Some(TrialError::Merge(format!(
                        "slot {} resolved without a pairing",
                        r.index
                    )));
                    return;
                };
                let idx = t.pair_index(fo, r.freq);
                let pf = if idx < t.n_rotation && t.method != TrialMethod::Ml {
                    pair_failure_probability(t.step_m[fo][r.freq], prev.unwrap_or(0.0), sigma)
                } else {
                    0.0
                };
                count_resolution(
                    &mut bc.pairs[idx],
                    &mut bc.bands[band],
                    &mut bc.resolution_errors,
                    r.resolution_error,
                    pf,
                    range - dtrue,
                );
            }
        }
    }
}

/// Runs a range of descents in fixed batches on a thread pool.
#[derive(Debug)]
pub struct TrialRunner<'a> {
    trial: &'a Trial,
    seed: u64,
    pool: rayon::ThreadPool,
    threads: usize,
}

impl<'a> TrialRunner<'a> {
    /// A runner on `threads` threads (0: all cores).
    pub fn new(trial: &'a Trial, seed: u64, threads: usize) -> Result<Self, TrialError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| TrialError::InvalidParameter {
                param: "--threads",
                reason: e.to_string(),
            })?;
        let threads = pool.current_num_threads();
        Ok(Self {
            trial,
            seed,
            pool,
            threads,
        })
    }

    /// The number of threads.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Fly descents `runs`, adding to `acc`. Work proceeds in rounds of batches of
    /// [`BATCH_DESCENTS`] descents, each flown by [`Trial::fly_batch`] (batch boundaries
    /// at multiples of [`BATCH_DESCENTS`] from `runs.start`); each round's per-batch counters are merged into `acc` in
    /// run-index order, then `on_round(acc, next_run)` is called — it may stop the run
    /// (checkpointing, progress). Returns the next run index not yet flown.
    pub fn run(
        &self,
        runs: Range<u64>,
        acc: &mut TrialCounts,
        on_round: &mut dyn FnMut(&TrialCounts, u64) -> ControlFlow<()>,
    ) -> Result<u64, TrialError> {
        let round_batches = (self.threads as u64) * 4;
        let mut next = runs.start;
        while next < runs.end {
            let round_end = (next + round_batches * BATCH_DESCENTS).min(runs.end);
            let starts: Vec<u64> = (next..round_end).step_by(BATCH_DESCENTS as usize).collect();
            let parts: Vec<Result<TrialCounts, TrialError>> = self.pool.install(|| {
                starts
                    .par_iter()
                    .map(|&s| {
                        let mut c = self.trial.empty_counts();
                        self.trial.fly_batch(
                            self.seed,
                            s..(s + BATCH_DESCENTS).min(round_end),
                            &mut c,
                        )?;
                        Ok(c)
                    })
                    .collect()
            });
            for p in parts {
                acc.merge(&p?)?;
            }
            next = round_end;
            if on_round(acc, next).is_break() {
                break;
            }
        }
        Ok(next)
    }
}

/// The slice of descents of shard `i` of `n`: [⌊i·N/n⌋, ⌊(i+1)·N/n⌋).
pub fn shard_runs(descents: u64, i: u64, n: u64) -> Result<Range<u64>, TrialError> {
    if n == 0 || i >= n {
        return Err(TrialError::InvalidParameter {
            param: "--shard",
            reason: format!("need I/N with 0 ≤ I < N, got {i}/{n}"),
        });
    }
    let at = |j: u64| ((descents as u128 * j as u128) / n as u128) as u64;
    Ok(at(i)..at(i + 1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beams::BeamSet;
    use crate::descent::ProcessingParams;
    use crate::noise::{wrap, NoiseParams, RangeNoise};
    use crate::pattern::{Omega, SideVectors};
    use crate::schedule::ScheduleParams;
    use crate::terrain::Plane;
    use crate::trajectory::TrajectoryParams;

    pub(super) fn paper(sigma_rel: f64, rate: f64) -> DescentParams {
        DescentParams {
            beams: BeamSet::default(),
            schedule: ScheduleParams::seed_printed(),
            trajectory: TrajectoryParams {
                descent_rate_mps: rate,
                ..Default::default()
            },
            terrain: Terrain::Plane(Plane::level()),
            pattern: PatternParams::FiveDirection {
                omega: Omega::Uniform {
                    lo: 7f64.to_radians(),
                    hi: 8f64.to_radians(),
                },
                vectors: SideVectors::Unit,
            },
            noise: NoiseParams {
                range: RangeNoise::Relative { sigma_rel },
                ..NoiseParams::default()
            },
            processing: ProcessingParams::default(),
        }
    }

    /// The oracle: the fast path and the general engine count exactly the same on the
    /// same seeds, every counter (the fixed-point sums included: the truth is
    /// bit-identical).
    #[test]
    fn fast_path_matches_the_general_engine() {
        for (method, sigma, rate) in [
            (TrialMethod::Seed, 0.01, 50.0),
            (TrialMethod::Seed, 0.06, 50.0),
            (TrialMethod::Crt, 0.06, 50.0),
            (TrialMethod::Seed, 0.03, 20.0),
        ] {
            let t = Trial::new(TrialSetup {
                params: paper(sigma, rate),
                method,
            })
            .unwrap();
            for run in 0..3 {
                assert!(t.fast_setup(5, run).unwrap().is_some());
                let mut a = t.empty_counts();
                let mut b = t.empty_counts();
                t.fly(5, run, &mut a).unwrap();
                t.fly_general(5, run, &mut b).unwrap();
                assert_eq!(a, b, "{method:?} σ {sigma} run {run}");
                if sigma > 0.05 {
                    assert!(a.beams[0].resolution_errors > 0, "the test must see errors");
                }
            }
        }
    }

    /// Slot by slot: the fast path's integers are the engine's.
    #[test]
    fn fast_path_slots_match_the_engine() {
        struct Ns(Vec<(u64, Option<i64>)>);
        impl DescentSink for Ns {
            fn slot(&mut self, r: &SlotRecord) {
                self.0.push((r.index, r.n));
            }
        }
        for (method, sigma) in [(TrialMethod::Seed, 0.06), (TrialMethod::Crt, 0.06)] {
            let t = Trial::new(TrialSetup {
                params: paper(sigma, 50.0),
                method,
            })
            .unwrap();
            for run in 0..3 {
                let g = t.fast_setup(5, run).unwrap().unwrap();
                let mut fast = Vec::new();
                let mut acc = t.empty_counts();
                t.fly_fast(5, run, &g, &mut acc, &mut |k, n| fast.push((k, n)))
                    .unwrap();
                let mut eng = Ns(Vec::new());
                t.descent().run(5, run, &mut eng).unwrap();
                assert_eq!(fast.len(), eng.0.len());
                for (a, b) in fast.iter().zip(&eng.0) {
                    assert_eq!(a, b, "{method:?} run {run}");
                }
            }
        }
    }

    /// The fast path's seed decision (the resolver's two-pass scan, without input checks)
    /// equals the full scan of every candidate and the checked `resolve`, on random and on
    /// exact-tie residues, for every ordered pair: the rotation's (tables built with the
    /// trial) and the three others (tables built on first use).
    #[test]
    fn fast_seed_equals_the_resolver() {
        let t = Trial::new(TrialSetup {
            params: paper(0.01, 2.0),
            method: TrialMethod::Seed,
        })
        .unwrap();
        let ls = [2438.0, 1829.0, 1463.0];
        let mut rng = Stream::new(1, 2, StreamId(99));
        let mut checked = 0;
        for (o, nw) in [(0, 1), (1, 2), (2, 0), (1, 0), (2, 1), (0, 2)] {
            let lazy = t.fast[o][nw].as_ref().unwrap().seed.as_ref().unwrap();
            let rotation = nw == (o + 1) % 3;
            assert_eq!(lazy.tabled.get().is_some(), rotation, "pair {o}{nw}");
            let fp = lazy.get();
            assert!(fp.bucket_rows().is_some(), "pair {o}{nw}");
            let r = SeedResolver::new(ls[o], ls[nw], 4, 7300.0, 0.05).unwrap();
            for i in 0..if rotation { 200_000 } else { 50_000 } {
                let (b1, b2, dl) = if i % 2 == 0 {
                    (
                        rng.uniform() * ls[o],
                        rng.uniform() * ls[nw],
                        rng.uniform() * 7300.0,
                    )
                } else {
                    // A range with small noise, and D_last on a candidate of the older
                    // residue (the engine's systematic ties).
                    let d = rng.uniform() * 7000.0;
                    let b1 = wrap(d + 200.0 * rng.normal(), ls[o]);
                    let b2 = wrap(d + 200.0 * rng.normal(), ls[nw]);
                    let n = (rng.uniform() * 4.0) as i64;
                    (b1, b2, n as f64 * ls[o] + b1)
                };
                let want = r
                    .resolve(&Observation {
                        residues_m: &[b1, b2],
                        sigmas_m: None,
                        prior: Some(crate::ambiguity::Prior {
                            range_m: dl,
                            sigma_m: 0.0,
                        }),
                    })
                    .unwrap();
                let want = (want.status != Status::Failed).then_some(want.n[1]);
                let full = r.resolve_pair_full_scan(b1, b2, Some(dl));
                let full = (full.status != Status::Failed).then_some(full.n[1]);
                assert_eq!(full, want, "pair {o}{nw}: {b1} {b2} {dl}");
                assert_eq!(
                    seed_n2(fp, b1, b2, dl),
                    want,
                    "pair {o}{nw}: {b1} {b2} {dl}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 750_000);
    }

    /// Timing of the fast path against the general engine (release build):
    /// `cargo test --release -p radnav-lander --lib trial::tests::timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn timing_fast_vs_general() {
        let t = Trial::new(TrialSetup {
            params: paper(0.01, 2.0),
            method: TrialMethod::Seed,
        })
        .unwrap();
        let n = 8;
        let slots = (n * t.descent().slot_count()) as f64;
        let mut acc = t.empty_counts();
        let t0 = std::time::Instant::now();
        for r in 0..n {
            t.fly(3, r, &mut acc).unwrap();
        }
        let fast = t0.elapsed().as_secs_f64() * 1e9 / slots;
        let mut acc2 = t.empty_counts();
        let t0 = std::time::Instant::now();
        for r in 0..n {
            t.fly_general(3, r, &mut acc2).unwrap();
        }
        let general = t0.elapsed().as_secs_f64() * 1e9 / slots;
        assert_eq!(acc, acc2);
        eprintln!(
            "fast path {fast:.1} ns/slot, general engine {general:.1} ns/slot (wall, 1 thread)"
        );
    }

    #[test]
    fn paper_descent_counts_follow_the_schedule() {
        let t = Trial::new(TrialSetup {
            params: paper(0.01, 2.0),
            method: TrialMethod::Seed,
        })
        .unwrap();
        let mut c = t.empty_counts();
        t.fly(1, 0, &mut c).unwrap();
        let total: u64 = c.beams.iter().map(|b| b.measurements).sum();
        assert_eq!(total, 54_889);
        assert_eq!(c.beams[0].measurements, 13_723);
        assert_eq!(c.beams[3].measurements, 13_722);
        assert_eq!(c.switches, 1);
        let first: u64 = c.beams.iter().map(|b| b.first).sum();
        assert_eq!(first, 4);
    }

    #[test]
    fn crt_errors_match_the_prediction() {
        // σ_rel = 0.05 at 50 m/s: about a hundred pair failures in 20 descents. Neighbouring
        // resolutions share a residue, so the scatter is up to about twice Poisson's.
        let t = Trial::new(TrialSetup {
            params: paper(0.05, 50.0),
            method: TrialMethod::Crt,
        })
        .unwrap();
        let r = TrialRunner::new(&t, 77, 2).unwrap();
        let mut acc = t.empty_counts();
        r.run(0..40, &mut acc, &mut |_, _| ControlFlow::Continue(()))
            .unwrap();
        let s = acc.sum_beams(0..4);
        let (mut e, mut p) = (0u64, 0.0);
        for pc in &s.pairs[..3] {
            e += pc.errors;
            p += pc.predicted_errors();
        }
        assert!(p > 50.0, "predicted {p}");
        let z = (e as f64 - p) / (2.0 * p).sqrt();
        assert!(z.abs() < 4.0, "errors {e}, predicted {p:.1}, z {z:.2}");
    }

    #[test]
    fn runner_is_thread_count_and_split_invariant() {
        let t = Trial::new(TrialSetup {
            params: paper(0.03, 50.0),
            method: TrialMethod::Seed,
        })
        .unwrap();
        let mut one = t.empty_counts();
        TrialRunner::new(&t, 9, 1)
            .unwrap()
            .run(0..30, &mut one, &mut |_, _| ControlFlow::Continue(()))
            .unwrap();
        let mut two = t.empty_counts();
        let r2 = TrialRunner::new(&t, 9, 2).unwrap();
        r2.run(0..30, &mut two, &mut |_, _| ControlFlow::Continue(()))
            .unwrap();
        assert_eq!(one, two);
        let mut split = t.empty_counts();
        for i in 0..3 {
            let mut part = t.empty_counts();
            r2.run(shard_runs(30, i, 3).unwrap(), &mut part, &mut |_, _| {
                ControlFlow::Continue(())
            })
            .unwrap();
            split.merge(&part).unwrap();
        }
        assert_eq!(one, split);
        assert_eq!(one.descents, 30);
    }

    #[test]
    fn pair_crt_round_trips() {
        let c = PairCrt::new(2438.0, 1829.0).unwrap();
        for i in 0..2000 {
            let d = i as f64 * 3.6 + 0.3;
            let (n1, n2, m) = c.solve(d % 2438.0, d % 1829.0);
            assert_eq!((n1, n2), ((d / 2438.0) as i64, (d / 1829.0) as i64), "{d}");
            assert!(m > 0.0);
        }
        let (p, q, m) = common_step_m(1829.0, 1463.0).unwrap();
        assert_eq!((p, q), (5, 4));
        assert!((m - 365.8).abs() < 0.1);
        let (p, q, _) = common_step_m(1463.0, 2438.0).unwrap();
        assert_eq!((p, q), (3, 5));
        assert!(common_step_m(1000.0, 1000.0 / std::f64::consts::SQRT_2).is_err());
    }

    /// The hot loop's erfc fit agrees with radnav-core's normal tail.
    #[test]
    fn erfc_table_is_accurate() {
        use radnav_core::stats;
        let mut worst = 0.0f64;
        for i in 0..2_000_000 {
            let x = 7.0 * i as f64 / 2e6;
            let want = 2.0 * stats::normal_sf(x * std::f64::consts::SQRT_2);
            worst = worst.max((erfc(x) / want - 1.0).abs());
            let neg = 2.0 - want;
            assert!(
                (erfc(-x) / neg - 1.0).abs() < 1e-15 + 3e-8 * want / neg,
                "erfc(-{x})"
            );
        }
        assert!(worst < 3e-8, "worst relative error {worst}");
        assert!(erfc(f64::NAN).is_nan());
        assert_eq!(erfc(0.0), 1.0);
    }

    #[test]
    fn erfc_fit_agrees_with_radnav_core_stats() {
        use radnav_core::stats;
        for x in [0.5, 1.0, 2.0, 4.0, 6.0] {
            let want = 2.0 * stats::normal_sf(x * std::f64::consts::SQRT_2);
            assert!((erfc(x) / want - 1.0).abs() < 2e-7, "erfc({x})");
        }
    }

    /// The trial's reported intervals (radnav-core's Clopper–Pearson) on the trial's
    /// regimes: zero errors in the seed's 2.8e9, small counts, the Poisson regime.
    #[test]
    fn erfc_and_clopper_pearson() {
        let clopper_pearson =
            |k, n, alpha: f64| radnav_core::stats::clopper_pearson(k, n, 1.0 - alpha).unwrap();
        // erfc(1) = 0.157299207050285, erfc(3) = 2.20904969985854e-5.
        assert!((erfc(1.0) / 0.157_299_207_050_285 - 1.0).abs() < 2e-7);
        assert!((erfc(3.0) / 2.209_049_699_858_54e-5 - 1.0).abs() < 2e-7);
        // k = 0: upper = 1 − (α/2)^(1/n); n = 2 809 400 000 → 1.31e-9.
        let (lo, hi) = clopper_pearson(0, 2_809_400_000, 0.05);
        assert_eq!(lo, 0.0);
        let want = 1.0 - 0.025f64.powf(1.0 / 2_809_400_000.0);
        assert!((hi / want - 1.0).abs() < 1e-6, "{hi} vs {want}");
        // k = 5, n = 10: scipy.stats.beta.ppf(0.025, 5, 6) = 0.18708602, ppf(0.975, 6, 5) = 0.81291398.
        let (lo, hi) = clopper_pearson(5, 10, 0.05);
        assert!((lo - 0.187_086_02).abs() < 1e-6, "{lo}");
        assert!((hi - 0.812_913_98).abs() < 1e-6, "{hi}");
        // k = 10, n = 1e9 (Poisson regime): exact Poisson limits 4.7954e-9, 1.8390e-8.
        let (lo, hi) = clopper_pearson(10, 1_000_000_000, 0.05);
        assert!((lo / 4.795_4e-9 - 1.0).abs() < 1e-3, "{lo}");
        assert!((hi / 1.839_0e-8 - 1.0).abs() < 1e-3, "{hi}");
    }

    #[test]
    fn flown_counters_are_consistent_for_every_method() {
        for method in [TrialMethod::Seed, TrialMethod::Crt, TrialMethod::Ml] {
            let t = Trial::new(TrialSetup {
                params: paper(0.05, 50.0),
                method,
            })
            .unwrap();
            let mut c = t.empty_counts();
            c.check_consistency().unwrap();
            let n = if method == TrialMethod::Ml { 1 } else { 9 };
            TrialRunner::new(&t, 5, 1)
                .unwrap()
                .run(0..n, &mut c, &mut |_, _| ControlFlow::Continue(()))
                .unwrap();
            assert!(c.beams[0].measurements > 0);
            c.check_consistency()
                .unwrap_or_else(|e| panic!("{}: {e}", method.as_str()));
        }
    }

    #[test]
    fn edited_counters_are_inconsistent() {
        let t = Trial::new(TrialSetup {
            params: paper(0.05, 50.0),
            method: TrialMethod::Seed,
        })
        .unwrap();
        let mut c = t.empty_counts();
        t.fly(3, 0, &mut c).unwrap();
        let edits: [fn(&mut TrialCounts); 6] = [
            |c| c.beams[1].measurements += 1,
            |c| c.beams[2].pairs[0].errors += 1,
            |c| c.beams[0].bands[3].measurements += 1,
            |c| c.beams[3].resolution_errors += 1,
            |c| c.switches = c.descents + 1,
            |c| c.beams[0].bands.pop().map_or((), drop),
        ];
        for (i, edit) in edits.iter().enumerate() {
            let mut e = c.clone();
            edit(&mut e);
            let err = e.check_consistency().expect_err(&format!("edit {i}"));
            assert!(err.to_string().contains("inconsistent counters"), "{err}");
        }
    }

    #[test]
    fn merge_refuses_overflow_and_leaves_the_counters_as_they_were() {
        let mut a = TrialCounts::new(4, 3);
        a.beams[2].pairs[1].measurements = u64::MAX - 5;
        let before = a.clone();
        let mut b = TrialCounts::new(4, 3);
        b.beams[2].pairs[1].measurements = 6;
        let err = a.merge(&b).unwrap_err();
        assert!(err.to_string().contains("overflow (beam 3)"), "{err}");
        assert_eq!(a, before);
        let mut d = TrialCounts::new(4, 3);
        d.descents = u64::MAX;
        let mut one = TrialCounts::new(4, 3);
        one.descents = 1;
        assert!(d.merge(&one).unwrap_err().to_string().contains("descents"));
        let mut s = TrialCounts::new(4, 3);
        s.beams[0].measurements = u64::MAX;
        s.beams[1].measurements = 1;
        assert!(s.try_sum_beams(0..4).is_err());
    }
}
