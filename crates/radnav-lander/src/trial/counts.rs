//! The trial's counters (SPEC A.7): integers only, the sums of squares and of predicted
//! probabilities in fixed point, so that merging partial results is exact.

use super::TrialError;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Width of an altitude band, m.
pub const BAND_M: f64 = 500.0;
/// Number of altitude bands: [0, 500), [500, 1000), …, [4500, ∞).
pub const N_BANDS: usize = 10;
/// Fixed-point scale of the summed squared range errors: 1 unit = 2⁻³² m².
pub const SQ_SCALE: f64 = 4_294_967_296.0;
/// Fixed-point scale of the summed predicted failure probabilities: 1 unit = 2⁻⁶².
pub const P_SCALE: f64 = 4_611_686_018_427_387_904.0;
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
    pub(super) fn new(n_rotation: usize) -> Self {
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
    pub(super) fn add_parts(
        &mut self,
        scalars: [u64; 5],
        pairs: &[PairCounts],
        bands: &[BandCounts],
    ) {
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

/// A non-negative value rounded to the nearest integer (half up), for the fixed-point
/// sums; saturates at 2⁶³ − 1 (far above any term: P ≤ 1 is 2⁶², a 2 km error 2⁵⁴).
/// Through i64: one conversion instruction on baseline x86-64 (u64 needs a compare and
/// a fix-up).
#[inline(always)]
pub(super) fn fixed(v: f64) -> u128 {
    (v + 0.5).max(0.0) as i64 as u64 as u128
}

/// Count one resolution (the three loops: scalar, lanes, the engine's sink): its pair's
/// measurement and prediction, and either an error (pair, beam, band) or the band's
/// squared range error `e_m` of a right one.
#[inline(always)]
pub(super) fn count_resolution(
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

/// Altitude band of `alt_m`: the band of `radnav_core::bands::Bands::uniform(BAND_M,
/// N_BANDS)` (open-ended), computed by division because it runs once per slot (a test
/// holds the two equal at every edge).
#[inline]
pub(super) fn band_index(alt_m: f64) -> usize {
    let i = (alt_m.max(0.0) / BAND_M) as usize;
    i.min(N_BANDS - 1)
}

#[cfg(test)]
mod band_tests {
    use super::*;
    use radnav_core::bands::Bands;

    #[test]
    fn band_index_is_the_uniform_bands_rule() {
        let bands = Bands::uniform(BAND_M, N_BANDS).unwrap();
        let mut xs = vec![-1.0, -0.0, 0.0, 1e-300, 1e9, f64::INFINITY];
        for i in 0..=N_BANDS {
            let edge = i as f64 * BAND_M;
            xs.extend([edge, edge + 1e-9, edge - 1e-9, edge + 0.5, edge - 0.5]);
            let (mut up, mut down) = (edge, edge);
            for _ in 0..16 {
                up = f64::from_bits(up.to_bits() + 1);
                if down > 0.0 {
                    down = f64::from_bits(down.to_bits() - 1);
                }
                xs.extend([up, down]);
            }
        }
        for x in xs {
            assert_eq!(Some(band_index(x)), bands.index(x), "{x:e}");
        }
    }
}
