//! The truth block: the slots' common geometry and, per lane, the right resolution's
//! integer, range and fixed squared error, computed ahead of the slot loop.

use super::*;

/// Slots per truth block.
pub(super) const BLOCK: usize = 32;

/// What the truth of a slot depends on besides the lane: the descent's common geometry.
pub(super) struct BlockGeometry<'a> {
    pub(super) traj: &'a crate::trajectory::Trajectory,
    pub(super) normal: GroundVector,
    pub(super) slot_s: f64,
    pub(super) nb: usize,
    pub(super) n_rot: usize,
    pub(super) len: [f64; MAX_FREQS],
    pub(super) inv_l: [f64; MAX_FREQS],
}

/// The slots' truth, noise and residues, computed [`BLOCK`] slots ahead of the decisions
/// (they do not depend on them): per slot the altitude and the height above the plane,
/// per slot and lane the normal draw ξ and, on the slot's rotation frequency, the
/// scalar path's D, σ, B and (D + σξ − B)/L, in its operation order. A lane already
/// on f4 recomputes its values from D and ξ in the slot loop.
pub(super) struct TruthBlock<const W: usize> {
    pub(super) start: u64,
    pub(super) end: u64,
    pub(super) alt: [f64; BLOCK],
    pub(super) h: [f64; BLOCK],
    pub(super) beam: [usize; BLOCK],
    pub(super) freq: [usize; BLOCK],
    pub(super) xi: [[f64; W]; BLOCK],
    pub(super) dtrue: [[f64; W]; BLOCK],
    pub(super) sigma: [[f64; W]; BLOCK],
    pub(super) bres: [[f64; W]; BLOCK],
    pub(super) ntf: [[f64; W]; BLOCK],
    /// The resolution's checks when it is right, computed ahead (valid where `right_ok`):
    /// the true integer n (`same_integer(n, ntf)` ⇔ n = `n_true`), the range n·L + B and
    /// `fixed(e²·SQ_SCALE)` of its error e = n·L + B − D, as the slot loop computes them.
    pub(super) n_true: [[i64; W]; BLOCK],
    pub(super) range_right: [[f64; W]; BLOCK],
    pub(super) sq_right: [[u64; W]; BLOCK],
    /// Per slot: the sum of `sq_right` over the lanes (each < 2⁵¹ where `right_ok`).
    pub(super) sq_sum: [u64; BLOCK],
    /// Per slot: the three above are exact for every lane (|ntf| + ½ < 2⁵¹ and the fixed
    /// value's argument below 2⁵¹; otherwise the slot loop computes them itself).
    pub(super) right_ok: [bool; BLOCK],
}

impl<const W: usize> TruthBlock<W> {
    pub(super) fn new() -> Box<Self> {
        Box::new(Self {
            start: 0,
            end: 0,
            alt: [0.0; BLOCK],
            h: [0.0; BLOCK],
            beam: [0; BLOCK],
            freq: [0; BLOCK],
            xi: [[0.0; W]; BLOCK],
            dtrue: [[0.0; W]; BLOCK],
            sigma: [[0.0; W]; BLOCK],
            bres: [[0.0; W]; BLOCK],
            ntf: [[0.0; W]; BLOCK],
            n_true: [[0; W]; BLOCK],
            range_right: [[0.0; W]; BLOCK],
            sq_right: [[0; W]; BLOCK],
            sq_sum: [0; BLOCK],
            right_ok: [false; BLOCK],
        })
    }

    /// Compute slots `k0..min(k0 + BLOCK, n_slots)`, drawing each lane's normals in slot
    /// order (one per slot, as the scalar path), on the rotation frequency of each slot,
    /// or on `final_f` for every slot (every lane has switched to it). Inlined into the
    /// slot loop, so that the AVX2 loop's copy computes [`Self::arith`] with AVX2.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn fill(
        &mut self,
        k0: u64,
        n_slots: u64,
        rng: &mut StreamLanes<W>,
        f_mean: &[[f64; W]; MAX_BEAMS],
        geo: &BlockGeometry<'_>,
        sigma_of: impl Fn(f64, f64) -> f64 + Copy,
        final_f: Option<usize>,
    ) {
        let n = (n_slots - k0).min(BLOCK as u64) as usize;
        self.start = k0;
        self.end = k0 + n as u64;
        let (nb, n_rot) = (geo.nb.max(1), geo.n_rot.max(1));
        // slot k is beam k mod nb of cycle k / nb, on rotation frequency cycle mod n_rot
        let mut b = (k0 % nb as u64) as usize;
        let mut rot = ((k0 / nb as u64) % n_rot as u64) as usize;
        for j in 0..n {
            let k = k0 + j as u64;
            let t = k as f64 * geo.slot_s;
            let pos = geo.traj.state(t).position_m;
            self.alt[j] = pos.x();
            self.h[j] = geo.normal.dot(pos);
            self.beam[j] = b;
            self.freq[j] = final_f.unwrap_or(rot);
            b += 1;
            if b == nb {
                b = 0;
                rot = if rot + 1 == n_rot { 0 } else { rot + 1 };
            }
        }
        // each lane's normals in slot order, one per slot (as the scalar path)
        rng.fill_normals(&mut self.xi[..n]);
        self.arith(n, f_mean, geo, sigma_of);
    }

    /// D = h·f_b, σ, D + σξ, B = wrap(D + σξ), (D + σξ − B)/L for the first `n` slots, as
    /// `wrap_fast` (⌊x/L⌋ by the rounding trick; a value with |x/L| ≥ 2⁵¹ or NaN
    /// recomputed by `wrap_fast` itself).
    #[inline(always)]
    pub(super) fn arith(
        &mut self,
        n: usize,
        f_mean: &[[f64; W]; MAX_BEAMS],
        geo: &BlockGeometry<'_>,
        sigma_of: impl Fn(f64, f64) -> f64 + Copy,
    ) {
        for j in 0..n {
            let h = self.h[j];
            let fm = &f_mean[self.beam[j] % MAX_BEAMS];
            let f = self.freq[j] % MAX_FREQS;
            let (l, il) = (geo.len[f], geo.inv_l[f]);
            let mut d = [0.0; W];
            let mut sg = [0.0; W];
            for w in 0..W {
                d[w] = plane_range(h, fm[w]);
                sg[w] = sigma_of(d[w], l);
            }
            let (bres, ntf) = measure::<W>(&d, &sg, &self.xi[j], l, il);
            self.dtrue[j] = d;
            self.sigma[j] = sg;
            self.bres[j] = bres;
            self.ntf[j] = ntf;
        }
        // The right resolution's values ([`same_integer`]'s n, its range, the fixed
        // squared error of `count_resolution`), branch-free: n = ±⌊|v| + ½⌋ (− when v < 0)
        // and the fixed value ⌊y⌋, y = e²·SQ_SCALE + ½ (`fixed` truncates y > 0), both
        // exact below 2⁵¹ (a slot with a larger value is left to the slot loop).
        for j in 0..n {
            let l = geo.len[self.freq[j] % MAX_FREQS];
            let mut bad = false;
            let mut sq_sum = 0u64;
            for w in 0..W {
                let v = self.ntf[j][w];
                let a = v.abs() + 0.5;
                let fl = floor_nonneg(a);
                let nf = if v < 0.0 { -fl } else { fl };
                self.n_true[j][w] = rint_to_int(nf);
                let range = nf * l + self.bres[j][w];
                self.range_right[j][w] = range;
                let e = range - self.dtrue[j][w];
                let y = e * e * SQ_SCALE + 0.5;
                let sq = int_bits(floor_nonneg(y));
                self.sq_right[j][w] = sq;
                sq_sum = sq_sum.wrapping_add(sq);
                // (NaN fails both tests)
                bad |= !((a < TWO_51) & (y < TWO_51));
            }
            self.right_ok[j] = !bad;
            self.sq_sum[j] = sq_sum;
        }
    }
}

impl Trial {
    /// The per-beam pattern factors g_b of run `run`, when the fast path applies (plane
    /// terrain, no dropout, every direction hits the plane).
    pub(in crate::trial) fn fast_setup(
        &self,
        seed: u64,
        run: u64,
    ) -> Result<Option<FastGeom>, TrialError> {
        let p = self.descent.params();
        let Some(n) = self.plane_normal else {
            return Ok(None);
        };
        if self.method == TrialMethod::Ml || p.noise.dropout_probability > 0.0 {
            return Ok(None);
        }
        let dirs = BeamDirections::draw(p, self.descent.trajectory().attitude(), seed, run)?;
        let mut g = FastGeom {
            f_mean: [0.0; MAX_BEAMS],
        };
        for (b, fm) in g.f_mean.iter_mut().enumerate().take(self.n_beams) {
            match dirs.plane(b, n) {
                Some(pb) if pb.all_return => *fm = pb.f_mean,
                _ => return Ok(None),
            }
        }
        Ok(Some(g))
    }

    /// The common geometry of the lanes' truth blocks.
    pub(super) fn block_geometry(&self) -> BlockGeometry<'_> {
        let d = &self.descent;
        let sch = d.schedule();
        let mut len = [0.0; MAX_FREQS];
        let mut inv_l = [0.0; MAX_FREQS];
        for fi in 0..sch.n_freqs().min(MAX_FREQS) {
            len[fi] = sch.half_wavelength_m(fi);
            inv_l[fi] = 1.0 / len[fi];
        }
        BlockGeometry {
            traj: d.trajectory(),
            normal: self
                .plane_normal
                .unwrap_or(GroundVector::new(1.0, 0.0, 0.0)),
            slot_s: sch.slot_s(),
            nb: self.n_beams,
            n_rot: self.n_rotation,
            len,
            inv_l,
        }
    }
}
