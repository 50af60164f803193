//! The prediction queue: the SPEC A.4 predictions of the common slots, evaluated in flat,
//! branch-free loops, with the float→int conversions they need done on the bits.

use super::*;

/// 2⁵².
pub(super) const TWO_52: f64 = 4_503_599_627_370_496.0;
/// 2⁵¹.
pub(super) const TWO_51: f64 = 2_251_799_813_685_248.0;
/// 2⁶³.
pub(super) const TWO_63: f64 = 9_223_372_036_854_775_808.0;

/// ⌊v⌋ as an integer for ½ ≤ v < 2⁶³ (`v as i64 as u64`), exactly, without a float→int
/// conversion (AVX2 has none for 64-bit integers): v = m·2^e with the 53-bit significand
/// m (the implicit bit set) and e = exponent − 1075 ∈ [−53, 10], so ⌊v⌋ = m·2^e for
/// e ≥ 0 and m >> −e for e < 0 — both (m·2¹¹) >> (11 − e), exactly (m·2¹¹ < 2⁶⁴, and
/// the right shift drops only bits below the point), a count in [1, 64] (64, i.e.
/// v < 1, gives 0): one variable shift, so the lanes' loop vectorises.
#[inline(always)]
pub(super) fn floor_u63(v: f64) -> u64 {
    let bits = v.to_bits();
    let e = (bits >> 52) as i64 - 1075;
    let m = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
    (m << 11).checked_shr((11 - e) as u32).unwrap_or(0)
}

/// The integer value of an integral `v` ∈ [0, 2⁵²) without a float→int conversion: the
/// bits of v + 2⁵² are those of 2⁵² plus v.
#[inline(always)]
pub(super) fn int_bits(v: f64) -> u64 {
    (v + TWO_52).to_bits() - TWO_52.to_bits()
}

/// Values (slot × lane) of the prediction queue.
pub(super) const QUEUE: usize = 256;

/// The SPEC A.4 predictions of the common slots, deferred and evaluated [`QUEUE`] values
/// at a time in flat loops (structure of arrays: LLVM vectorises them), away from the
/// serial resolution chain; an integer sum, so when it is added does not matter. Per
/// value: the pair's M, σ_e² = σ1² + σ2² of the older and the newer residue, whether the lane
/// resolved (only those count); per slot: the counter (beam, pair index).
pub(in crate::trial) struct PfQueue {
    pub(super) m: [f64; QUEUE],
    pub(super) se2: [f64; QUEUE],
    pub(super) ok: [bool; QUEUE],
    pub(super) target: [(usize, usize); QUEUE],
    pub(super) n: usize,
    pub(super) slots: usize,
    // scratch of `flush`
    pub(super) x: [f64; QUEUE],
    pub(super) t: [f64; QUEUE],
    pub(super) idx: [u64; QUEUE],
    pub(super) keep: [f64; QUEUE],
    pub(super) fx: [u64; QUEUE],
}

impl PfQueue {
    pub(super) fn new() -> Box<Self> {
        Box::new(Self {
            m: [0.0; QUEUE],
            se2: [0.0; QUEUE],
            ok: [false; QUEUE],
            target: [(0, 0); QUEUE],
            n: 0,
            slots: 0,
            x: [0.0; QUEUE],
            t: [0.0; QUEUE],
            idx: [0; QUEUE],
            keep: [0.0; QUEUE],
            fx: [0; QUEUE],
        })
    }

    /// Queue one slot's W values (flushing first when full).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn push<const W: usize>(
        &mut self,
        target: (usize, usize),
        m: f64,
        se2: &[f64; W],
        ok: &[bool; W],
        loc: &mut [LocalBeam],
        table: &[[f64; 4]],
    ) {
        if self.n + W > QUEUE {
            self.flush::<W>(loc, table);
        }
        let n = self.n;
        if let (Some(dm), Some(de), Some(dk)) = (
            self.m.get_mut(n..n + W),
            self.se2.get_mut(n..n + W),
            self.ok.get_mut(n..n + W),
        ) {
            dm.fill(m);
            de.copy_from_slice(se2);
            dk.copy_from_slice(ok);
            self.target[self.slots] = target;
            self.n += W;
            self.slots += 1;
        }
    }

    /// Evaluate the queued predictions, add them to `loc`, empty the queue:
    /// `fixed(pair_failure_probability(m, s1, s2) · P_SCALE)` per value (from the queued
    /// σ_e² = s1² + s2²), bit for bit
    /// (the erfc table's index and fraction and the fixed-point value without a
    /// float→int conversion: s = z·256 ∈ [0, 1664), [`floor_u63`] for the fixed values);
    /// a value off these ranges (|z| ≥ 6.5 where the cut-off does not apply, NaN, a
    /// fixed value at 2⁶³) sends the batch to the scalar functions.
    #[inline(never)]
    pub(super) fn flush<const W: usize>(&mut self, loc: &mut [LocalBeam], table: &[[f64; 4]]) {
        simd::flush::<W>(self, loc, table);
    }

    #[inline(always)]
    pub(in crate::trial) fn flush_generic<const W: usize>(
        &mut self,
        loc: &mut [LocalBeam],
        table: &[[f64; 4]],
    ) {
        let n = self.n.min(QUEUE);
        // Branch-free loops over f64 arrays (selects; the cut-off as a 0/1 factor; the
        // off-range test as a count) so that they vectorise; the gather apart.
        let mut off = 0u64;
        {
            let (m, se2) = (&self.m[..n], &self.se2[..n]);
            let (x, keep) = (&mut self.x[..n], &mut self.keep[..n]);
            let (t, idx) = (&mut self.t[..n], &mut self.idx[..n]);
            for i in 0..n {
                let se2 = se2[i];
                let zi = (se2 <= 0.0) | (m[i] * m[i] > Z2_CUT * se2);
                x[i] = m[i] / (2.0 * std::f64::consts::SQRT_2 * se2.sqrt());
                let z = x[i].abs();
                off += u64::from(!(zi | (z < ERFC_Z_MAX)));
                keep[i] = if zi { 0.0 } else { 1.0 };
                let si = if zi { 0.0 } else { z * ERFC_PER_UNIT };
                let fl = floor_nonneg(si);
                t[i] = si - fl;
                idx[i] = int_bits(fl);
            }
        }
        // (an empty table, never: the scalar functions then)
        off += u64::from(table.is_empty());
        if let (0, Some(last)) = (off, table.len().checked_sub(1)) {
            // each value's table row read in place; the index is inside the table when
            // off = 0, the clamp only spares a branch
            let idx = &self.idx[..n];
            let (x, t, keep) = (&self.x[..n], &self.t[..n], &self.keep[..n]);
            let ok = &self.ok[..n];
            let fx = &mut self.fx[..n];
            for i in 0..n {
                let ti = t[i];
                let ci = &table[(idx[i] as usize).min(last)];
                let v = ((ci[3] * ti + ci[2]) * ti + ci[1]) * ti + ci[0];
                let v = if x[i] >= 0.0 { v } else { 2.0 - v };
                // the cut-off: pf = 0 exactly (v·0 may be −0: the same fixed value 0)
                let pf = v * keep[i];
                // (held to ½ rather than 0, for `floor_u63`: the same ⌊y⌋ = 0 below 1)
                let y = (pf * P_SCALE + 0.5).max(0.5);
                off += u64::from(y.is_nan() | (y >= TWO_63));
                // only the lanes that resolved count
                fx[i] = if ok[i] { floor_u63(y) } else { 0 };
            }
        }
        if off > 0 {
            for i in 0..n {
                self.fx[i] = if self.ok[i] {
                    fixed(pair_failure_probability_se2(self.m[i], self.se2[i]) * P_SCALE) as u64
                } else {
                    0
                };
            }
        }
        let slots = self.slots.min(QUEUE / W.max(1));
        for (chunk, &(b, p)) in self.fx[..slots * W]
            .chunks_exact(W)
            .zip(&self.target[..slots])
        {
            let sum: u128 = chunk.iter().map(|&v| u128::from(v)).sum();
            if let Some(pc) = loc.get_mut(b).and_then(|lb| lb.pairs.get_mut(p)) {
                pc.predicted_fx += sum;
            }
        }
        self.n = 0;
        self.slots = 0;
    }
}
