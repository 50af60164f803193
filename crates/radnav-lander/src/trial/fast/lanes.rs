//! The lock-step flight of W descents: the slot body of the descent kernel with the
//! trial's counters (`LaneSlots`) and the per-lane decider (`LaneDecider`).

use super::*;

impl Trial {
    /// Fly descents `runs`, adding to `acc`: the fast-path descents in lock-step groups
    /// of [`LANES`] (module docs), a remainder of fewer than [`LANES`] as groups of eight
    /// and of four (if there are as many) and the rest one at a time (W = 1), the others by
    /// the general engine. The counts are those of
    /// `fly` on each run (integer sums: the grouping does not change them).
    pub fn fly_batch(
        &self,
        seed: u64,
        runs: Range<u64>,
        acc: &mut TrialCounts,
    ) -> Result<(), TrialError> {
        let mut group: Vec<(u64, FastGeom)> = Vec::with_capacity(LANES);
        for run in runs {
            match self.fast_setup(seed, run)? {
                Some(g) => {
                    group.push((run, g));
                    if group.len() == LANES {
                        let r: [u64; LANES] = std::array::from_fn(|w| group[w].0);
                        let g: [FastGeom; LANES] = std::array::from_fn(|w| group[w].1);
                        self.fly_lanes(seed, &r, &g, acc, &mut ())?;
                        group.clear();
                    }
                }
                None => self.fly_general(seed, run, acc)?,
            }
        }
        // the remainder: eight, then four in lock step if there are, the rest one by one
        let mut rest = &group[..];
        if rest.len() >= 8 {
            let r: [u64; 8] = std::array::from_fn(|w| rest[w].0);
            let g: [FastGeom; 8] = std::array::from_fn(|w| rest[w].1);
            self.fly_lanes(seed, &r, &g, acc, &mut ())?;
            rest = &rest[8..];
        }
        if rest.len() >= 4 {
            let r: [u64; 4] = std::array::from_fn(|w| rest[w].0);
            let g: [FastGeom; 4] = std::array::from_fn(|w| rest[w].1);
            self.fly_lanes(seed, &r, &g, acc, &mut ())?;
            rest = &rest[4..];
        }
        for (run, g) in rest {
            self.fly_lanes::<1, _>(seed, &[*run], &[*g], acc, &mut ())?;
        }
        Ok(())
    }

    /// W fast-path descents `runs` (geometry `g` from `fast_setup`) in lock step, adding
    /// to `acc`. See the module docs.
    pub(in crate::trial) fn fly_lanes<const W: usize, O: SlotObserver>(
        &self,
        seed: u64,
        runs: &[u64; W],
        g: &[FastGeom; W],
        acc: &mut TrialCounts,
        obs: &mut O,
    ) -> Result<(), TrialError> {
        simd::lanes(self, seed, runs, g, acc, obs)
    }

    /// The kernel for the scenario's noise model (`Relative`, the presets', inlined as
    /// σ = σ_rel·D).
    #[inline(always)]
    pub(in crate::trial) fn lanes_noise<const W: usize, O: SlotObserver>(
        &self,
        seed: u64,
        runs: &[u64; W],
        g: &[FastGeom; W],
        acc: &mut TrialCounts,
        noise: crate::noise::RangeNoise,
        obs: &mut O,
    ) -> Result<(), TrialError> {
        match noise {
            crate::noise::RangeNoise::Relative { sigma_rel } => {
                self.lanes_inner(seed, runs, g, acc, move |d, _| sigma_rel * d, obs)
            }
            _ => self.lanes_inner(seed, runs, g, acc, move |d, l| noise.sigma_m(d, l), obs),
        }
    }

    #[inline(always)]
    pub(super) fn lanes_inner<const W: usize, O: SlotObserver>(
        &self,
        seed: u64,
        runs: &[u64; W],
        g: &[FastGeom; W],
        acc: &mut TrialCounts,
        sigma_of: impl Fn(f64, f64) -> f64 + Copy,
        obs: &mut O,
    ) -> Result<(), TrialError> {
        let seq = self.descent.sequence();
        let streams: [Stream; W] =
            std::array::from_fn(|w| Stream::new(seed, runs[w], StreamId::RANGE_NOISE));
        let mut body = LaneSlots {
            trial: self,
            n_slots: seq.n_slots,
            final_f: seq.final_f,
            ff: seq.final_f.unwrap_or(kernel::NONE),
            rng: StreamLanes::new(&streams),
            // the pattern factors, lanes innermost
            f_mean: std::array::from_fn(|b| std::array::from_fn(|w| g[w].f_mean[b])),
            last_sigma: [[0.0; W]; MAX_BEAMS],
            loc: vec![LocalBeam::default(); seq.nb],
            table: erfc_table(),
            queue: PfQueue::new(),
            geo: self.block_geometry(),
            blk: TruthBlock::<W>::new(),
            sigma_of,
            obs,
        };
        let mut tracks = Tracks::<W>::new(&self.descent.start_ranges());
        let sw = kernel::fly(&seq, &mut tracks, &mut body)?;
        body.finish(acc, &sw);
        Ok(())
    }
}

/// A slot's values per lane on the lane's frequency: the true range D, σ, the residue B
/// and (D + σξ − B)/L.
pub(super) struct Meas<const W: usize> {
    pub(super) dtrue: [f64; W],
    pub(super) sigma: [f64; W],
    pub(super) bres: [f64; W],
    pub(super) ntf: [f64; W],
}

/// The trial's side of [`kernel::fly`] for W lanes: the truth blocks, the lanes'
/// decisions (the common cases branch-free across the lanes, any divergence lane by lane
/// through [`kernel::resolve_lanes`]) and the counters.
pub(super) struct LaneSlots<'a, const W: usize, F, O> {
    pub(super) trial: &'a Trial,
    pub(super) n_slots: u64,
    /// The final frequency (f4), and its index or [`kernel::NONE`].
    pub(super) final_f: Option<usize>,
    pub(super) ff: usize,
    pub(super) rng: StreamLanes<W>,
    pub(super) f_mean: [[f64; W]; MAX_BEAMS],
    /// Per beam: σ of the latest residue's noise (the pair prediction's σ1).
    pub(super) last_sigma: [[f64; W]; MAX_BEAMS],
    pub(super) loc: Vec<LocalBeam>,
    pub(super) table: &'static [[f64; 4]],
    pub(super) queue: Box<PfQueue>,
    pub(super) geo: BlockGeometry<'a>,
    pub(super) blk: Box<TruthBlock<W>>,
    pub(super) sigma_of: F,
    pub(super) obs: &'a mut O,
}

impl<const W: usize, F: Fn(f64, f64) -> f64 + Copy, O: SlotObserver> SlotBody<W>
    for LaneSlots<'_, W, F, O>
{
    type Error = TrialError;

    /// The slot's truth from the block (filled [`BLOCK`](super::truth::BLOCK) slots ahead), then the first
    /// case that applies: every lane on f4 on its prediction, every lane on the same
    /// rotation pair, or lane by lane.
    #[inline(always)]
    fn slot(&mut self, s: &Slot<W>, tr: &mut Tracks<W>) -> Result<(), TrialError> {
        let (k, b) = (s.k, s.beam);
        let (final_f, ff) = (self.final_f, self.ff);
        if k >= self.blk.end {
            // every lane on f4 (switches are never undone): the block on f4
            let on_final = final_f.filter(|&f| s.freq_all == f);
            let (rng, f_mean, geo) = (&mut self.rng, &self.f_mean, &self.geo);
            self.blk
                .fill(k, self.n_slots, rng, f_mean, geo, self.sigma_of, on_final);
        }
        let j = (k - self.blk.start) as usize;
        if self.blk.h[j] <= 0.0 {
            // below the plane: a miss for every direction (as the engine)
            if O::ACTIVE {
                for w in 0..W {
                    self.obs.slot(k, w, None);
                }
            }
            return Ok(());
        }
        let m = self.measurement(j, &s.freq);
        let band = band_index(self.blk.alt[j]);
        let bc = &mut self.loc[b];
        bc.measurements += W as u64;
        bc.bands[band].measurements += W as u64;
        if self.blk.freq[j] == ff
            && self.blk.right_ok[j]
            && s.freq_all == ff
            && self.slot_on_final(k, j, b, band, &m, tr)
        {
            return Ok(());
        }
        if let Some(Pairing::Pair { older }) = tr.common_pairing(b, s.freq_all, final_f) {
            return self.slot_common_pair(k, j, (b, band), (older, s.freq_all), &m, tr);
        }
        self.slot_per_lane(k, (b, band), &s.freq, &m, tr)
    }

    #[inline(always)]
    fn cycle_end(
        &mut self,
        _last: &Slot<W>,
        _sw: &Switches<W>,
        _tracks: &Tracks<W>,
    ) -> Result<(), TrialError> {
        Ok(())
    }
}

impl<const W: usize, F: Fn(f64, f64) -> f64 + Copy, O: SlotObserver> LaneSlots<'_, W, F, O> {
    /// Slot `j` of the block on each lane's frequency `fw`: the block's values, a lane
    /// past its switch to f4 in a block on the rotation frequency recomputed from D and ξ.
    #[inline(always)]
    pub(super) fn measurement(&self, j: usize, fw: &[usize; W]) -> Meas<W> {
        let blk = &self.blk;
        let mut m = Meas {
            dtrue: blk.dtrue[j],
            sigma: blk.sigma[j],
            bres: blk.bres[j],
            ntf: blk.ntf[j],
        };
        let fb = blk.freq[j];
        let mut other = false;
        for w in 0..W {
            other |= fw[w] != fb;
        }
        if other {
            for w in 0..W {
                if fw[w] != fb {
                    let (l, il) = (self.geo.len[fw[w]], self.geo.inv_l[fw[w]]);
                    m.sigma[w] = (self.sigma_of)(m.dtrue[w], l);
                    let ([b], [n]) =
                        measure::<1>(&[m.dtrue[w]], &[m.sigma[w]], &[blk.xi[j][w]], l, il);
                    m.bres[w] = b;
                    m.ntf[w] = n;
                }
            }
        }
        m
    }

    /// Every lane on f4, in a block on f4 whose right resolutions it checked: each
    /// resolves on its prediction (`prediction_n_small`, `on_prediction`'s route),
    /// branch-free. Returns false (nothing done) when |v| + ½ ≥ 2⁵¹ or NaN in a lane.
    #[inline(always)]
    pub(super) fn slot_on_final(
        &mut self,
        k: u64,
        j: usize,
        b: usize,
        band: usize,
        m: &Meas<W>,
        tr: &mut Tracks<W>,
    ) -> bool {
        let blk = &self.blk;
        let ff = self.ff % MAX_FREQS;
        let l = self.geo.len[ff];
        let nt = &blk.n_true[j];
        let mut n = [0i64; W];
        let (mut exact, mut all_right) = (true, true);
        for w in 0..W {
            let (nw, ok) = prediction_n_small(tr.d_last[b][w], m.bres[w], l);
            n[w] = nw;
            exact &= ok;
            all_right &= nw == nt[w];
        }
        if !exact {
            return false;
        }
        if O::ACTIVE {
            for w in 0..W {
                self.obs.slot(k, w, Some(n[w]));
            }
        }
        let bc = &mut self.loc[b];
        let idx = self.trial.pair_idx[ff][ff];
        if all_right {
            let pc = &mut bc.pairs[idx];
            pc.measurements += W as u64;
            let bd = &mut bc.bands[band];
            bd.resolved_ok += W as u64;
            bd.sq_error_fx += u128::from(blk.sq_sum[j]);
            tr.resolved_right(b, &blk.range_right[j]);
        } else {
            for w in 0..W {
                let range = n[w] as f64 * l + m.bres[w];
                let wrong = n[w] != nt[w];
                count_resolution(
                    &mut bc.pairs[idx],
                    &mut bc.bands[band],
                    &mut bc.resolution_errors,
                    wrong,
                    0.0,
                    range - m.dtrue[w],
                );
                tr.resolved(b, w, range, wrong);
            }
        }
        tr.residues_on(b, ff, &m.bres);
        self.last_sigma[b] = m.sigma;
        true
    }

    /// Every lane resolving the same rotation pair (older `fo`, newer `f`): the n2 of
    /// the lanes at once ([`Self::pair_n2`]), their counts ([`Self::count_pair`]), the
    /// SPEC A.4 predictions queued ([`PfQueue`]).
    #[inline(always)]
    pub(super) fn slot_common_pair(
        &mut self,
        k: u64,
        j: usize,
        (b, band): (usize, usize),
        (fo, f): (usize, usize),
        m: &Meas<W>,
        tr: &mut Tracks<W>,
    ) -> Result<(), TrialError> {
        let t = self.trial;
        let idx = t.pair_idx[fo][f];
        let missing = || SimError::param(Param::Resolver, "missing pair resolver");
        let fp = t.fast[fo][f].as_ref().ok_or_else(missing)?;
        // n2 per lane, and whether the lane resolved (the seed may fail): filled in
        // place (a returned array costs copies in the slot loop)
        let mut n2 = [0i64; W];
        let mut res = [true; W];
        let all_res = self
            .pair_n2(
                fp,
                &tr.last_b[b],
                &m.bres,
                &tr.d_last[b],
                (&mut n2, &mut res),
            )
            .ok_or_else(missing)?;
        if O::ACTIVE {
            for w in 0..W {
                self.obs.slot(k, w, res[w].then_some(n2[w]));
            }
        }
        self.count_pair(
            j,
            (b, band, idx),
            self.geo.len[f],
            (&n2, &res, all_res),
            m,
            tr,
        );
        if idx < t.n_rotation {
            let mm = t.step_m[fo][f];
            // a slot whose every value is cut off (z > 6.5: `flush`'s test on the same
            // σ_e², so exactly its zeros) adds nothing: not queued
            let mut all_cut = true;
            let mut se2 = [0.0f64; W];
            for w in 0..W {
                let (s1, s2) = (self.last_sigma[b][w], m.sigma[w]);
                se2[w] = s1 * s1 + s2 * s2;
                all_cut &= (se2[w] <= 0.0) | (mm * mm > Z2_CUT * se2[w]);
            }
            if !all_cut {
                self.queue
                    .push((b, idx), mm, &se2, &res, &mut self.loc, self.table);
            }
        }
        tr.residues_on(b, f, &m.bres);
        self.last_sigma[b] = m.sigma;
        Ok(())
    }

    /// The pair decision of every lane by the trial's method on the pair `fp`, from the
    /// older residues `b1`, the new ones `b2` and D_last: n2 per lane and whether the
    /// lane resolved (the seed's scan may fail) into `n2` and `res` (`res` all true on
    /// entry); returns whether every lane did (`None`: the pair has no resolver of the
    /// method). The seed's bucket lookup and the CRT table over the lanes, their misses
    /// by the scalar routes.
    #[inline(always)]
    pub(super) fn pair_n2(
        &self,
        fp: &FastPair,
        b1: &[f64; W],
        b2: &[f64; W],
        d_last: &[f64; W],
        (n2, res): (&mut [i64; W], &mut [bool; W]),
    ) -> Option<bool> {
        let mut all_res = true;
        match (self.trial.method, &fp.seed, &fp.crt) {
            (TrialMethod::Seed, Some(seed), _) => {
                let seed = seed.get();
                let miss = match seed.bucket_rows() {
                    Some(rows) => seed_lanes(rows, b1, b2, d_last, n2),
                    None => u64::MAX,
                };
                if miss != 0 {
                    for w in 0..W {
                        if miss >> (w % 64) & 1 != 0 {
                            match seed_n2(seed, b1[w], b2[w], d_last[w]) {
                                Some(n) => n2[w] = n,
                                None => {
                                    res[w] = false;
                                    all_res = false;
                                }
                            }
                        }
                    }
                }
            }
            (TrialMethod::Crt | TrialMethod::Ml, _, Some(crt)) => {
                let miss = crt_lanes(crt, b1, b2, n2);
                if miss != 0 {
                    for w in 0..W {
                        if miss >> (w % 64) & 1 != 0 {
                            n2[w] = crt.solve_n2(b1[w], b2[w]);
                        }
                    }
                }
            }
            _ => return None,
        }
        Some(all_res)
    }

    /// Count the pair resolutions `n2` (of the lanes `res`) of slot `j` on beam `b`,
    /// band `band`, pair counter `idx`, half-wavelength `l`, and take them into the
    /// beam's [`Tracks`]: the lanes' counts summed in registers, then added once
    /// (integer sums: the same totals as lane by lane); the right resolution's values
    /// from the truth block where it checked them.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    pub(super) fn count_pair(
        &mut self,
        j: usize,
        (b, band, idx): (usize, usize, usize),
        l: f64,
        (n2, res, all_res): (&[i64; W], &[bool; W], bool),
        m: &Meas<W>,
        tr: &mut Tracks<W>,
    ) {
        let blk = &self.blk;
        let (mut n_res, mut n_err, mut n_ok) = (0u64, 0u64, 0u64);
        let mut sq_sum = 0u128;
        let nt = &blk.n_true[j];
        // every lane resolved and right (the common slot): no per-lane select
        let mut all_right = all_res & blk.right_ok[j];
        for w in 0..W {
            all_right &= n2[w] == nt[w];
        }
        if all_right {
            n_res = W as u64;
            n_ok = W as u64;
            sq_sum = u128::from(blk.sq_sum[j]);
            tr.resolved_right(b, &blk.range_right[j]);
        } else if blk.right_ok[j] {
            // branch-free over the lanes; each fixed value < 2⁵¹, so eight sum in a u64
            let sq = &blk.sq_right[j];
            let (mut sq64, mut any_wrong) = (0u64, false);
            let mut wrong = [false; W];
            for w in 0..W {
                let r = res[w];
                wrong[w] = n2[w] != nt[w];
                let (rw, rr_ok) = (r & wrong[w], r & !wrong[w]);
                n_res += u64::from(r);
                n_err += u64::from(rw);
                sq64 += if rr_ok { sq[w] } else { 0 };
                any_wrong |= rw;
            }
            tr.resolved_lanes(b, res, &blk.range_right[j], &wrong);
            if any_wrong {
                // a wrong range is n·L + B with the resolver's n
                for w in 0..W {
                    if res[w] && wrong[w] {
                        tr.resolved(b, w, n2[w] as f64 * l + m.bres[w], true);
                    }
                }
            }
            sq_sum = u128::from(sq64);
            n_ok = n_res - n_err;
        } else {
            for w in 0..W {
                if !res[w] {
                    continue;
                }
                let range = n2[w] as f64 * l + m.bres[w];
                let wrong = !same_integer(n2[w], m.ntf[w]);
                n_res += 1;
                if wrong {
                    n_err += 1;
                } else {
                    let e = range - m.dtrue[w];
                    n_ok += 1;
                    sq_sum += fixed(e * e * SQ_SCALE);
                }
                tr.resolved(b, w, range, wrong);
            }
        }
        let bc = &mut self.loc[b];
        bc.failed += W as u64 - n_res;
        bc.resolution_errors += n_err;
        let pc = &mut bc.pairs[idx];
        pc.measurements += n_res;
        pc.errors += n_err;
        let bd = &mut bc.bands[band];
        bd.errors += n_err;
        bd.resolved_ok += n_ok;
        bd.sq_error_fx += sq_sum;
    }

    /// The lanes differ (frequencies or pairings): lane by lane through
    /// [`kernel::resolve_lanes`], as the scalar path.
    #[inline(always)]
    pub(super) fn slot_per_lane(
        &mut self,
        k: u64,
        (b, band): (usize, usize),
        fw: &[usize; W],
        m: &Meas<W>,
        tr: &mut Tracks<W>,
    ) -> Result<(), TrialError> {
        let n_true: [i64; W] = std::array::from_fn(|w| round_fast(m.ntf[w]));
        let mut dec = LaneDecider {
            trial: self.trial,
            len: &self.geo.len,
            sigma_old: &self.last_sigma[b],
            m,
            bc: &mut self.loc[b],
            band,
            k,
            obs: &mut *self.obs,
        };
        let final_f = self.final_f;
        kernel::resolve_lanes(tr, b, fw, &m.bres, &n_true, final_f, false, &mut dec)?;
        self.last_sigma[b] = m.sigma;
        Ok(())
    }

    /// Add the group's counts to `acc`: the queued predictions, every beam's counters,
    /// the descents and their switches `sw`.
    pub(super) fn finish(mut self, acc: &mut TrialCounts, sw: &Switches<W>) {
        self.queue.flush::<W>(&mut self.loc, self.table);
        for (bc, lb) in acc.beams.iter_mut().zip(&self.loc) {
            bc.add_parts(
                [
                    lb.measurements,
                    lb.resolution_errors,
                    lb.first,
                    lb.failed,
                    0,
                ],
                &lb.pairs,
                &lb.bands,
            );
        }
        acc.descents += W as u64;
        for w in 0..W {
            if sw.cycle[w] != u64::MAX {
                acc.switches += 1;
                if sw.early[w] {
                    acc.premature_f4_switches += 1;
                }
            }
        }
    }
}

/// One lane's resolution on the fast path (the lanes' per-lane code and the scalar
/// path): on its prediction from D_last, a beam's first slot not at all (counted in
/// `first`), otherwise the pair (older frequency, this one) by the trial's method, the
/// seed's scan possibly failing (counted in `failed`); each resolution counted against
/// the slot's true integer and range, with the SPEC A.4 pair prediction (0 on the
/// prediction route and for a pair outside the rotation, which the formula is not
/// summed over).
pub(super) struct LaneDecider<'a, const W: usize, O> {
    pub(super) trial: &'a Trial,
    pub(super) len: &'a [f64; MAX_FREQS],
    /// σ of the beam's latest residue per lane.
    pub(super) sigma_old: &'a [f64; W],
    pub(super) m: &'a Meas<W>,
    pub(super) bc: &'a mut LocalBeam,
    pub(super) band: usize,
    pub(super) k: u64,
    pub(super) obs: &'a mut O,
}

impl<const W: usize, O: SlotObserver> Decider for LaneDecider<'_, W, O> {
    /// The SPEC A.4 pair prediction P_fail.
    type Extra = f64;
    type Error = TrialError;

    #[inline(always)]
    fn decide(
        &mut self,
        s: &LaneSlot,
        pairing: Pairing,
    ) -> Result<Option<Decided<f64>>, TrialError> {
        let (w, f) = (s.lane, s.f);
        let l = self.len[f];
        let decided = |range, n, with, pf| Decided {
            range,
            n,
            with,
            held: false,
            extra: pf,
        };
        let fo = match pairing {
            Pairing::Prediction { with } => {
                let (r, n) = on_prediction(s.d_last, s.bres, l);
                return Ok(Some(decided(r, n, with, 0.0)));
            }
            Pairing::First => {
                self.bc.first += 1;
                return Ok(None);
            }
            Pairing::Pair { older } => older,
            Pairing::Joint => {
                return Err(
                    SimError::param(Param::Resolver, "the fast path pairs two frequencies").into(),
                )
            }
        };
        let t = self.trial;
        let missing = || SimError::param(Param::Resolver, "missing pair resolver");
        let fp = t.fast[fo][f].as_ref().ok_or_else(missing)?;
        let pf = if t.pair_idx[fo][f] < t.n_rotation {
            pair_failure_probability(t.step_m[fo][f], self.sigma_old[w], self.m.sigma[w])
        } else {
            0.0
        };
        let n2 = match t.method {
            TrialMethod::Seed => {
                let seed = fp.seed.as_ref().map(LazySeed::get).ok_or_else(missing)?;
                seed_n2(seed, s.b_old, s.bres, s.d_last)
            }
            TrialMethod::Crt | TrialMethod::Ml => {
                let crt = fp.crt.as_ref().ok_or_else(missing)?;
                Some(crt.solve_n2(s.b_old, s.bres))
            }
        };
        Ok(match n2 {
            Some(n2) => Some(decided(n2 as f64 * l + s.bres, n2, fo, pf)),
            None => {
                self.bc.failed += 1;
                None
            }
        })
    }

    #[inline(always)]
    fn record(&mut self, s: &LaneSlot, r: Option<&Decided<f64>>, wrong: bool) {
        if O::ACTIVE {
            self.obs.slot(self.k, s.lane, r.map(|r| r.n));
        }
        if let Some(r) = r {
            let bc = &mut *self.bc;
            count_resolution(
                &mut bc.pairs[self.trial.pair_idx[r.with][s.f]],
                &mut bc.bands[self.band],
                &mut bc.resolution_errors,
                wrong,
                r.extra,
                r.range - self.m.dtrue[s.lane],
            );
        }
    }
}
