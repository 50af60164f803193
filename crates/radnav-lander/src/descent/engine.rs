//! [`Descent::run`]'s side of the descent kernel at one lane: the per-slot body (truth,
//! draws, measurement, resolution, the sink's records) and the per-beam decider.

use radnav_core::rng::Stream;

use super::kernel::{Decider, LaneSlot, Pairing, Slot, SlotBody, Switches, Tracks};
use super::{
    resolved, BeamState, Descent, DescentOutcome, DescentSink, Estimates, Resolved, RunGeometry,
    SlotRecord, SlotStatus, SwitchEvent, MAX_BEAMS,
};
use crate::ambiguity::{Observation, Prior};
use crate::fastmath::round_fast;
use crate::sim_error::SimError;

/// The engine's side of [`kernel::fly`](super::kernel::fly): per slot the truth, the draws, the
/// measurement and its resolution reported to the sink, per cycle the switch event and
/// the estimates.
pub(super) struct EngineSlots<'a> {
    pub(super) d: &'a Descent,
    pub(super) geo: RunGeometry,
    pub(super) noise_rng: Stream,
    pub(super) rate_rng: Stream,
    pub(super) drop_rng: Stream,
    pub(super) st: [BeamState; MAX_BEAMS],
    pub(super) est: Estimates,
    pub(super) out: DescentOutcome,
    pub(super) sink: &'a mut dyn DescentSink,
}

impl SlotBody<1> for EngineSlots<'_> {
    type Error = SimError;

    fn slot(&mut self, s: &Slot<1>, tracks: &mut Tracks<1>) -> Result<(), SimError> {
        let d = self.d;
        let p = &d.params;
        let (k, cycle, b, f) = (s.k, s.cycle, s.beam, s.freq[0]);
        let t = d.schedule.slot_time_s(k);
        let state = d.trajectory.state(t);
        let v_i = d.trajectory.attitude().to_instrument(state.velocity_mps);
        if b == 0 {
            for bs in self.st.iter_mut().take(p.beams.len()) {
                bs.cycle_range = None;
                bs.cycle_rate = None;
            }
        }
        // 1. Truth: the mean over the directions that return.
        let (true_range, true_rate, axis) = d.truth(&self.geo, b, state.position_m, v_i);
        // 2. Draws (always drawn, so that streams stay aligned slot by slot).
        let lost = self.drop_rng.bernoulli(p.noise.dropout_probability);
        let xi = self.noise_rng.normal();
        let xi_v = self.rate_rng.normal();
        let mut rec = SlotRecord {
            index: k,
            cycle,
            t_s: t,
            altitude_m: state.position_m.x(),
            beam: b,
            freq: f,
            half_wavelength_m: d.schedule.half_wavelength_m(f),
            true_range_m: true_range,
            axis_range_m: axis,
            true_range_rate_mps: true_rate,
            epsilon_m: 0.0,
            residue_m: None,
            range_m: None,
            range_rate_mps: None,
            status: SlotStatus::Miss,
            n: None,
            n_true: None,
            paired_with: None,
            margin: f64::NAN,
            resolution_error: false,
        };
        if let Some(dr) = true_range {
            self.st[b].true_range = dr;
        }
        match (true_range, true_rate) {
            (Some(dr), Some(vd)) if !lost => {
                // 3. Measurement and resolution.
                d.measure_and_resolve(
                    tracks,
                    &mut self.st[b],
                    &mut rec,
                    &mut self.out,
                    &self.geo,
                    (dr, vd),
                    (xi, xi_v),
                    &self.est,
                )?;
            }
            (Some(_), _) => rec.status = SlotStatus::Dropout,
            _ => rec.status = SlotStatus::Miss,
        }
        self.out.status_counts[rec.status.index()] += 1;
        self.out.slots += 1;
        self.sink.slot(&rec);
        Ok(())
    }

    /// Stage 4, the end of a cycle: the switch event of the cycle whose test switched,
    /// then the estimates (at the epoch of the cycle's last slot).
    fn cycle_end(
        &mut self,
        last: &Slot<1>,
        sw: &Switches<1>,
        _tracks: &Tracks<1>,
    ) -> Result<(), SimError> {
        let d = self.d;
        let t = d.schedule.slot_time_s(last.k);
        self.out.cycles += 1;
        if sw.cycle[0] == last.cycle + 1 {
            let nb = d.params.beams.len();
            self.out.switch = Some(SwitchEvent {
                cycle: last.cycle + 1,
                t_s: t,
                altitude_m: d.trajectory.state(t).position_m.x(),
                true_max_range_m: self.st[..nb]
                    .iter()
                    .map(|s| s.true_range)
                    .fold(0.0, f64::max),
                early: sw.early[0],
            });
        }
        if d.params.processing.estimate {
            let crec = d.estimate(&self.st, last.cycle, t, last.freq[0], &mut self.est)?;
            self.sink.cycle(&crec);
        }
        Ok(())
    }
}

/// The engine's resolution of a slot (SPEC A.4): the prediction, the pair resolvers
/// with prior D_last, or `ml`; records the outcome in the slot's record, the outcome's
/// counters and the beam's state.
pub(super) struct EngineDecider<'a> {
    pub(super) d: &'a Descent,
    pub(super) s: &'a mut BeamState,
    pub(super) rec: &'a mut SlotRecord,
    pub(super) out: &'a mut DescentOutcome,
    /// D_pred and the predicted slant-range rate.
    pub(super) pred: f64,
    pub(super) pred_rate: f64,
    /// `ml`'s prior range-rate σ.
    pub(super) sigma_rate: f64,
    /// The beam's range calibration c_D.
    pub(super) calib_d: f64,
}

impl Decider for EngineDecider<'_> {
    type Extra = (SlotStatus, f64);
    type Error = SimError;

    fn decide(&mut self, ls: &LaneSlot, pairing: Pairing) -> Result<Option<Resolved>, SimError> {
        let d = self.d;
        let (t, l) = (self.rec.t_s, self.rec.half_wavelength_m);
        Ok(match pairing {
            Pairing::Prediction { with } => {
                Some(resolve_on_prediction(self.pred, ls.bres, l, with))
            }
            Pairing::Joint => {
                let r =
                    d.resolve_ml(self.s, ls, t, (self.pred, self.pred_rate), self.sigma_rate)?;
                match r {
                    None => self.rec.status = SlotStatus::First,
                    Some(r) if r.extra.0 == SlotStatus::Failed => {
                        self.rec.status = SlotStatus::Failed;
                        self.rec.paired_with = Some(r.with);
                        self.rec.margin = r.extra.1;
                    }
                    _ => {}
                }
                r.filter(|x| x.extra.0 != SlotStatus::Failed)
            }
            Pairing::Pair { older: fo } => {
                let res = d.resolvers.pair(fo, ls.f)?.resolve(&Observation {
                    residues_m: &[ls.b_old, ls.bres],
                    sigmas_m: None,
                    prior: Some(Prior {
                        range_m: ls.d_last,
                        sigma_m: d
                            .params
                            .noise
                            .range
                            .sigma_m(ls.d_last, d.schedule.half_wavelength_m(fo))
                            .max(1e-3),
                    }),
                })?;
                let status = SlotStatus::from_resolver(res.status);
                if matches!(status, SlotStatus::Failed) || res.n_len < 2 {
                    self.rec.status = SlotStatus::Failed;
                    self.rec.paired_with = Some(fo);
                    self.rec.margin = res.margin;
                    None
                } else {
                    let n2 = res.n[1];
                    Some(resolved(
                        n2 as f64 * l + ls.bres,
                        n2,
                        fo,
                        status,
                        res.margin,
                    ))
                }
            }
            Pairing::First => {
                self.rec.status = SlotStatus::First;
                None
            }
        })
    }

    fn record(&mut self, ls: &LaneSlot, r: Option<&Resolved>, wrong: bool) {
        let (f, t) = (ls.f, self.rec.t_s);
        if let Some(r) = r {
            let rec = &mut *self.rec;
            rec.range_m = Some(r.range);
            rec.n = Some(r.n);
            rec.paired_with = Some(r.with);
            (rec.status, rec.margin) = r.extra;
            self.s.cycle_range = Some((r.range / self.calib_d, t));
            // A held epoch outputs the prediction, flagged; it claims no n.
            if !r.held {
                rec.resolution_error = wrong;
                self.out.pair_resolutions[r.with][f] += 1;
                if wrong {
                    self.out.pair_errors[r.with][f] += 1;
                }
                self.s.t_last = t;
            }
        }
        self.s.residues[f] = Some((ls.bres, t));
    }
}

/// Resolve a residue against a predicted range: n = max(0, round((D_pred − B)/L)).
/// Status `Fixed` when the prediction lies inside the first interval (the residue is the
/// range itself, D_pred < L), `Prior` otherwise.
#[inline]
pub(super) fn resolve_on_prediction(pred: f64, b: f64, l: f64, fo: usize) -> Resolved {
    let n = round_fast((pred - b) / l).max(0);
    let status = if n == 0 && pred < l {
        SlotStatus::Fixed
    } else {
        SlotStatus::Prior
    };
    let margin = 0.5 - ((pred - b) / l - n as f64).abs();
    resolved(n as f64 * l + b, n, fo, status, margin)
}
