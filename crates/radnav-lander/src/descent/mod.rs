//! The descent engine: truth → schedule → measurements → resolution → estimates
//! (SPEC A.2, A.3, A.4, A.5, A.6).
//!
//! A [`Descent`] is built once per scenario (everything constant over a descent is
//! precomputed there). [`Descent::run`] flies one descent for a (seed, run index) and
//! reports every slot ([`SlotRecord`]) and every four-beam cycle ([`CycleRecord`]) to a
//! [`DescentSink`]: the CSV writers are one sink, a statistical trial's streaming counters
//! another. The per-slot path allocates nothing and does no I/O. The slot sequence, the
//! per-beam resolution state and the per-slot decision are the descent kernel's
//! (`kernel`: `fly`, `Tracks`, `resolve_lanes`), at one lane; the statistical trial runs
//! the same kernel over W lanes.
//!
//! Per slot k (t_k = k·T_slot, beam b = k mod N, frequency from the schedule):
//! 1. truth at t_k: the beam's range D and Doppler range rate, each the mean over the beam
//!    pattern's directions (SPEC A.3) — every measurement from the truth at its own
//!    instant;
//! 2. dropout draw; range noise ε and residue B = (D + ε) mod L; range rate + noise;
//! 3. resolution (SPEC A.4 (a), the seed's pairing): the new residue against the same
//!    beam's previous one, older measurement as (L1, B1), newer as (L2, B2), prior D_last
//!    the beam's previous resolved range (on the first pair, the range expected at the
//!    start altitude over level ground, h0/(−u_x)); the slot's range is n2·L2 + B2. On the
//!    final frequency (f4), and whenever the previous residue was on the same frequency,
//!    the residue is resolved against the predicted range D_pred:
//!    n = max(0, round((D_pred − B)/L)) — while D < L this is the residue itself.
//!    D_pred is D_last propagated by the slant-range rate dD_i/dt = (n·V)/(−n·u_i) (SPEC
//!    A.4 (c)) from the latest velocity and normal estimates, when propagation is on.
//! 4. after the last beam of a cycle: the switch test (SPEC A.2), then — if estimation is
//!    on — the velocity vector by least squares from the cycle's range rates (SPEC A.5) and
//!    the surface (SPEC A.6) from the cycle's ranges, propagated to the cycle's epoch (the
//!    last slot's time stamp) by their slant-range rates (option, on by default; off
//!    reproduces the seed, which treats the four ranges as simultaneous).
//!
//! Files: this one holds [`Descent`], its construction and the per-slot stages (truth,
//! measurement, resolution, prediction); `engine.rs` the slot body and decider that run
//! them on the kernel, `estimation.rs` step 4's estimates, `params.rs`, `presets.rs` and
//! `records.rs` the parameters, the presets and the records and sink.

use crate::ambiguity::{MlResolver, Observation, Prior, Resolver, SeedResolver};
use crate::error::Param;
use crate::fastmath::round_fast;
use crate::noise::wrap;
use crate::pattern::{five_directions, Omega, PatternParams};
use crate::schedule::{Schedule, MAX_FREQS};
use crate::sim_error::SimError;
use crate::terrain::Terrain;
use crate::trajectory::{GroundVector, Trajectory};
use kernel::{start_range_m, BeamDirections, Decided, LaneSlot, PlaneBeam, Sequence, Tracks};
use radnav_core::rng::{Stream, StreamId};
use radnav_core::InstrumentVector;

mod engine;
mod estimation;
pub(crate) mod kernel;
mod params;
mod presets;
mod records;
#[cfg(test)]
mod tests;

use engine::{EngineDecider, EngineSlots};
use estimation::Estimates;

pub use params::{DescentParams, ProcessingParams, ResolverParams, SurfaceMethod};
pub use records::{CycleRecord, DescentOutcome, DescentSink, SlotRecord, SlotStatus, SwitchEvent};

/// A boxed resolver.
pub type BoxedResolver = Box<dyn Resolver + Send + Sync>;

/// Builds a resolver for a list of half-wavelengths: for `seed` the pair (older L1,
/// newer L2); for `ml` the slot's frequency first, then the older ones.
pub type ResolverFactory<'a> =
    dyn Fn(&ResolverParams, &[f64]) -> Result<BoxedResolver, SimError> + 'a;

/// The library's resolvers (SPEC A.4): `seed` builds [`SeedResolver`] for the pair
/// (older L1, newer L2), `ml` an [`MlResolver`] over the list. Pass this to
/// [`Descent::new`] unless testing another resolver.
pub fn standard_resolver(p: &ResolverParams, l_m: &[f64]) -> Result<BoxedResolver, SimError> {
    match *p {
        ResolverParams::Seed {
            k,
            delta,
            max_range_m,
        } => {
            let [l1, l2] = l_m else {
                return Err(SimError::param(
                    Param::ResolverMethod,
                    format!("seed pairs two frequencies, got {}", l_m.len()),
                ));
            };
            Ok(Box::new(
                SeedResolver::new(*l1, *l2, k, max_range_m, delta)?
                    .with_bucket_table(crate::ambiguity::seed::DEFAULT_BUCKETS),
            ))
        }
        ResolverParams::Ml {
            max_range_m,
            failure_rate,
            ..
        } => Ok(Box::new(
            MlResolver::new(l_m, max_range_m)?
                .with_failure_rate(failure_rate)?
                .with_prior_fit_test(false),
        )),
    }
}

/// One resolution inside the engine, with its status and margin.
type Resolved = Decided<(SlotStatus, f64)>;

/// A [`Resolved`]: `held` when the status is [`SlotStatus::Held`].
#[inline]
fn resolved(range: f64, n: i64, with: usize, status: SlotStatus, margin: f64) -> Resolved {
    Decided {
        range,
        n,
        with,
        held: status == SlotStatus::Held,
        extra: (status, margin),
    }
}

/// The most slots a descent can have (2^53: slot time stamps k·T stay exact).
pub const MAX_DESCENT_SLOTS: u64 = 1 << 53;

/// The most beams a descent handles (fixed-size per-beam state).
pub const MAX_BEAMS: usize = 16;

/// A descent, ready to fly (parameters validated, resolvers built).
pub struct Descent {
    params: DescentParams,
    trajectory: Trajectory,
    schedule: Schedule,
    resolvers: ResolverTable,
    n_slots: u64,
}

impl std::fmt::Debug for Descent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Descent")
            .field("params", &self.params)
            .field("n_slots", &self.n_slots)
            .finish()
    }
}

/// The resolvers of a descent, one table per kind of resolver (SPEC A.4).
enum ResolverTable {
    /// `seed` (or another pair resolver): `pairs[old][new]` for rotation frequencies
    /// old ≠ new, over (L_old, L_new).
    Pairs(Vec<Vec<Option<BoxedResolver>>>),
    /// `ml`: `joint[f][mask]` over [L_f, then the older frequencies in `mask`, most
    /// recent first] (`None` where `mask` is empty or holds f).
    Joint(Vec<Vec<Option<BoxedResolver>>>),
}

impl ResolverTable {
    /// The pair resolver (older `fo`, newer `f`).
    fn pair(&self, fo: usize, f: usize) -> Result<&BoxedResolver, SimError> {
        match self {
            Self::Pairs(t) => t
                .get(fo)
                .and_then(|row| row.get(f))
                .and_then(Option::as_ref),
            Self::Joint(_) => None,
        }
        .ok_or_else(|| SimError::param(Param::Resolver, "missing pair resolver"))
    }

    /// The `ml` resolver of frequency `f` with the older frequencies in `mask`.
    fn joint(&self, f: usize, mask: usize) -> Result<&BoxedResolver, SimError> {
        match self {
            Self::Joint(t) => t
                .get(f)
                .and_then(|row| row.get(mask))
                .and_then(Option::as_ref),
            Self::Pairs(_) => None,
        }
        .ok_or_else(|| SimError::param(Param::Resolver, "missing ml resolver"))
    }
}

/// What is constant over one run ([`Descent::run_geometry`]).
struct RunGeometry {
    /// The beams' pattern directions.
    dirs: BeamDirections,
    /// On a plane terrain: its normal and each beam's plane factors.
    plane: Option<(GroundVector, [Option<PlaneBeam>; MAX_BEAMS])>,
    /// The pattern calibration (c_D, c_V) per beam.
    calib: [(f64, f64); MAX_BEAMS],
    /// 1/L per frequency.
    inv_l: [f64; MAX_FREQS],
}

/// Per-beam state of a run besides its [`Tracks`]: what the predictions, `ml` and the
/// cycle's estimates need.
#[derive(Debug, Clone, Copy)]
struct BeamState {
    /// Latest residue on each frequency: (B, t).
    residues: [Option<(f64, f64)>; MAX_FREQS],
    /// The time of the latest resolved range (D_last's).
    t_last: f64,
    /// This cycle's range (value, t) and rate.
    cycle_range: Option<(f64, f64)>,
    cycle_rate: Option<f64>,
    /// The latest true beam range.
    true_range: f64,
}

impl Descent {
    /// Validate the parameters and build the resolvers with `factory`.
    pub fn new(params: DescentParams, factory: &ResolverFactory<'_>) -> Result<Self, SimError> {
        let trajectory = Trajectory::new(params.trajectory)?;
        let n_beams = params.beams.len();
        if n_beams > MAX_BEAMS {
            return Err(SimError::param(
                Param::Beams,
                format!("at most {MAX_BEAMS} beams, got {n_beams}"),
            ));
        }
        let schedule = Schedule::new(&params.schedule, n_beams)?;
        params.pattern.validate()?;
        params.noise.validate()?;
        if matches!(
            params.processing.surface_method,
            SurfaceMethod::Seed | SurfaceMethod::SeedLiteral
        ) && n_beams != 4
        {
            return Err(SimError::param(
                Param::SurfaceMethod,
                format!("the seed's normal needs exactly 4 beams, the set has {n_beams}"),
            ));
        }
        let m = schedule.n_rotation();
        let resolvers = match params.processing.resolver {
            ResolverParams::Ml {
                prior_rate_sigma_mps,
                ..
            } => {
                if !(prior_rate_sigma_mps.is_finite() && prior_rate_sigma_mps > 0.0) {
                    return Err(SimError::param(
                        Param::PriorRateSigma,
                        format!("must be finite and > 0, got {prior_rate_sigma_mps}"),
                    ));
                }
                let mut joint = Vec::with_capacity(m);
                for f in 0..m {
                    let mut row = Vec::with_capacity(1 << m);
                    for mask in 0..(1usize << m) {
                        if mask == 0 || mask & (1 << f) != 0 {
                            row.push(None);
                            continue;
                        }
                        let mut l = vec![schedule.half_wavelength_m(f)];
                        l.extend(
                            Self::older_order(f, m)
                                .filter(|j| mask & (1 << j) != 0)
                                .map(|j| schedule.half_wavelength_m(j)),
                        );
                        row.push(Some(factory(&params.processing.resolver, &l)?));
                    }
                    joint.push(row);
                }
                ResolverTable::Joint(joint)
            }
            ResolverParams::Seed { .. } => {
                let mut pairs = Vec::with_capacity(m);
                for old in 0..m {
                    let mut row = Vec::with_capacity(m);
                    for new in 0..m {
                        row.push(if old == new {
                            None
                        } else {
                            Some(factory(
                                &params.processing.resolver,
                                &[
                                    schedule.half_wavelength_m(old),
                                    schedule.half_wavelength_m(new),
                                ],
                            )?)
                        });
                    }
                    pairs.push(row);
                }
                ResolverTable::Pairs(pairs)
            }
        };
        // Slot time stamps k·T are exact up to 2^53 slots; a longer descent cannot run.
        let slots = (trajectory.end_time_s() / schedule.slot_s()).ceil();
        if slots.is_nan() || slots > MAX_DESCENT_SLOTS as f64 {
            return Err(SimError::param(
                Param::DescentRate,
                format!(
                    "the descent needs {slots:e} slots ({:e} s in {} ms slots), beyond 2^53",
                    trajectory.end_time_s(),
                    schedule.slot_s() * 1e3
                ),
            ));
        }
        let n_slots = schedule.slot_count(trajectory.end_time_s());
        Ok(Self {
            params,
            trajectory,
            schedule,
            resolvers,
            n_slots,
        })
    }

    /// The rotation frequencies other than `f`, most recently measured first
    /// (f−1, f−2, … modulo the rotation).
    fn older_order(f: usize, m: usize) -> impl Iterator<Item = usize> {
        (1..m).map(move |d| (f + m - d) % m)
    }

    /// The parameters.
    pub fn params(&self) -> &DescentParams {
        &self.params
    }
    /// The schedule.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }
    /// The trajectory.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }
    /// Number of slots of the descent.
    pub fn slot_count(&self) -> u64 {
        self.n_slots
    }

    /// Fly run `run` of a scenario with seed `seed`, reporting to `sink`: the slot
    /// sequence of `descent::kernel` (its `fly`, one lane), per slot the truth, the draws,
    /// the measurement and its resolution, per cycle the switch test and the estimates
    /// (module docs).
    pub fn run(
        &self,
        seed: u64,
        run: u64,
        sink: &mut dyn DescentSink,
    ) -> Result<DescentOutcome, SimError> {
        let geo = self.run_geometry(seed, run)?;
        let out = DescentOutcome {
            slots: 0,
            cycles: 0,
            status_counts: [0; 7],
            pair_resolutions: [[0; MAX_FREQS]; MAX_FREQS],
            pair_errors: [[0; MAX_FREQS]; MAX_FREQS],
            switch: None,
            omega_rad: geo.dirs.omega_rad.clone(),
        };
        let mut body = EngineSlots {
            d: self,
            noise_rng: Stream::new(seed, run, StreamId::RANGE_NOISE),
            rate_rng: Stream::new(seed, run, StreamId::RANGE_RATE_NOISE),
            drop_rng: Stream::new(seed, run, StreamId::DROPOUT),
            st: self.initial_beam_states(),
            est: Estimates {
                velocity: None,
                normal: InstrumentVector::new(1.0, 0.0, 0.0),
            },
            geo,
            out,
            sink,
        };
        let mut tracks = Tracks::<1>::new(&self.start_ranges());
        kernel::fly(&self.sequence(), &mut tracks, &mut body)?;
        Ok(body.out)
    }

    /// What is constant over run `run`: the beam directions (ω drawn per beam), the
    /// plane factors when the terrain is a plane, the pattern calibration and 1/L.
    fn run_geometry(&self, seed: u64, run: u64) -> Result<RunGeometry, SimError> {
        let p = &self.params;
        let nb = p.beams.len();
        let dirs = BeamDirections::draw(p, self.trajectory.attitude(), seed, run)?;
        let plane = match &p.terrain {
            Terrain::Plane(pl) => {
                let n = pl.normal();
                let mut beams = [None; MAX_BEAMS];
                for (b, pb) in beams.iter_mut().enumerate().take(nb) {
                    *pb = dirs.plane(b, n);
                }
                Some((n, beams))
            }
            Terrain::HeightMap(_) => None,
        };
        let mut inv_l = [0.0; MAX_FREQS];
        for (f, il) in inv_l.iter_mut().enumerate().take(self.schedule.n_freqs()) {
            *il = 1.0 / self.schedule.half_wavelength_m(f);
        }
        Ok(RunGeometry {
            dirs,
            plane,
            calib: self.calibration()?,
            inv_l,
        })
    }

    /// The pattern calibration factors (c_D, c_V) per beam, from the nominal ω
    /// ([`ProcessingParams::calibrate_pattern`]); (1, 1) when off.
    fn calibration(&self) -> Result<[(f64, f64); MAX_BEAMS], SimError> {
        let p = &self.params;
        let mut calib = [(1.0f64, 1.0f64); MAX_BEAMS];
        if let (true, PatternParams::FiveDirection { omega, vectors }) =
            (p.processing.calibrate_pattern, p.pattern)
        {
            let w = match omega {
                Omega::Fixed(w) => w,
                Omega::Uniform { lo, hi } => 0.5 * (lo + hi),
            };
            for (b, c) in calib.iter_mut().enumerate().take(p.beams.len()) {
                let u = p.beams.u(b);
                let q = five_directions(u, w, vectors)?;
                let cd = q.iter().map(|qk| -1.0 / qk.x()).sum::<f64>() / 5.0 / (-1.0 / u.x());
                let cv = q.iter().map(|qk| qk.x()).sum::<f64>() / 5.0 / u.x();
                if cd.is_finite() && cv.is_finite() && cd > 0.0 && cv > 0.0 {
                    *c = (cd, cv);
                }
            }
        }
        Ok(calib)
    }

    /// Every beam's state before its first slot (besides its [`Tracks`]).
    fn initial_beam_states(&self) -> [BeamState; MAX_BEAMS] {
        [BeamState {
            residues: [None; MAX_FREQS],
            t_last: 0.0,
            cycle_range: None,
            cycle_rate: None,
            true_range: f64::NAN,
        }; MAX_BEAMS]
    }

    /// Every beam's D_last before its first resolution: the range expected at the start
    /// altitude over level ground, h0/(−u_x) ([`start_range_m`]).
    pub(crate) fn start_ranges(&self) -> [f64; MAX_BEAMS] {
        let mut d = [0.0; MAX_BEAMS];
        let h0 = self.params.trajectory.start_altitude_m;
        for (b, dl) in d.iter_mut().enumerate().take(self.params.beams.len()) {
            *dl = start_range_m(h0, self.params.beams.u(b));
        }
        d
    }

    /// The slot sequence of a descent (beams, rotation, slots, f4 and its switch range).
    pub(crate) fn sequence(&self) -> Sequence {
        Sequence {
            nb: self.params.beams.len(),
            n_rot: self.schedule.n_rotation(),
            n_slots: self.n_slots,
            final_f: self.schedule.final_index(),
            switch_range_m: self.schedule.switch_range_m(),
        }
    }

    /// Stage 1, truth: beam `b`'s pattern-mean range, range rate and axis range at
    /// position `pos` (ground frame) and velocity `v_i` (instrument frame), over the
    /// directions that return; `None` when none does.
    #[inline]
    fn truth(
        &self,
        geo: &RunGeometry,
        b: usize,
        pos: GroundVector,
        v_i: InstrumentVector,
    ) -> (Option<f64>, Option<f64>, Option<f64>) {
        if let Some((n, beams)) = &geo.plane {
            return match &beams[b] {
                Some(pb) => pb.truth(n.dot(pos), v_i),
                None => (None, None, None),
            };
        }
        let (mut sum_d, mut sum_v, mut hits) = (0.0, 0.0, 0u32);
        let mut axis = None;
        for kk in 0..geo.dirs.n_dirs {
            if let Some(d) = self.params.terrain.range(pos, geo.dirs.ground[b][kk]) {
                sum_d += d;
                sum_v -= v_i.dot(geo.dirs.instrument[b][kk]);
                hits += 1;
                if kk == geo.dirs.axis() {
                    axis = Some(d);
                }
            }
        }
        if hits > 0 {
            let inv = 1.0 / hits as f64;
            (Some(sum_d * inv), Some(sum_v * inv), axis)
        } else {
            (None, None, None)
        }
    }

    /// Stages 2 and 3 of a slot with a return: the measurement (residue, true integer,
    /// noisy range rate) and its resolution ([`kernel::resolve_lanes`] with the
    /// engine's resolvers), recorded in `rec`, `out`, the beam's [`Tracks`] and its
    /// state `s`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn measure_and_resolve(
        &self,
        tracks: &mut Tracks<1>,
        s: &mut BeamState,
        rec: &mut SlotRecord,
        out: &mut DescentOutcome,
        geo: &RunGeometry,
        (d, vd): (f64, f64),
        (xi, xi_v): (f64, f64),
        est: &Estimates,
    ) -> Result<(), SimError> {
        let p = &self.params;
        let (b, f, t, l) = (rec.beam, rec.freq, rec.t_s, rec.half_wavelength_m);
        let sigma = p.noise.range.sigma_m(d, l);
        let ([bres], [ntf]) = kernel::measure::<1>(&[d], &[sigma], &[xi], l, geo.inv_l[f]);
        let rate = vd + p.noise.range_rate_sigma_mps * xi_v;
        let n_true = round_fast(ntf);
        rec.epsilon_m = sigma * xi;
        rec.residue_m = Some(bres);
        rec.range_rate_mps = Some(rate);
        rec.n_true = Some(n_true);
        s.cycle_rate = Some(rate / geo.calib[b].1);
        let (pred, pred_rate) = self.predict(tracks, s, b, t, est);
        let sigma_rate = match p.processing.resolver {
            ResolverParams::Ml {
                prior_rate_sigma_mps,
                ..
            } => Some(prior_rate_sigma_mps),
            ResolverParams::Seed { .. } => None,
        };
        let mut dec = EngineDecider {
            d: self,
            s,
            rec,
            out,
            pred,
            pred_rate,
            sigma_rate: sigma_rate.unwrap_or(1.0),
            calib_d: geo.calib[b].0,
        };
        kernel::resolve_lanes(
            tracks,
            b,
            &[f],
            &[bres],
            &[n_true],
            self.schedule.final_index(),
            sigma_rate.is_some(),
            &mut dec,
        )
    }

    /// The predicted range of beam `b` at time `t` and the predicted slant-range rate:
    /// D_last propagated by dD_b/dt = (n·V)/(−n·u_b) (SPEC A.4 (c)) when propagation is on
    /// and a velocity estimate exists; otherwise D_last and rate 0.
    #[inline]
    fn predict(
        &self,
        tracks: &Tracks<1>,
        s: &BeamState,
        b: usize,
        t: f64,
        est: &Estimates,
    ) -> (f64, f64) {
        let [d_last] = tracks.d_last[b];
        match est.velocity {
            Some(v) if self.params.processing.propagate_to_epoch && tracks.resolved_once[b][0] => {
                let c = -est.normal.dot(self.params.beams.u(b));
                if c > 0.0 {
                    let rate = est.normal.dot(v) / c;
                    (d_last + rate * (t - s.t_last), rate)
                } else {
                    (d_last, 0.0)
                }
            }
            _ => (d_last, 0.0),
        }
    }

    /// `ml` (SPEC A.4 (c)): resolve the slot's residue (lane `ls`, frequency f) jointly
    /// with the beam's latest residues on the other rotation frequencies, carried to `t`
    /// by the predicted slant-range rate, and the prior D_pred. Returns the range, n of
    /// f and the most recent older frequency, or `None` when no older residue exists.
    fn resolve_ml(
        &self,
        s: &BeamState,
        ls: &LaneSlot,
        t: f64,
        (pred, rate): (f64, f64),
        sigma_rate: f64,
    ) -> Result<Option<Resolved>, SimError> {
        let (f, bres) = (ls.f, ls.bres);
        let m = self.schedule.n_rotation();
        let noise = &self.params.noise.range;
        // Older residues used: at most one rotation of cycles old.
        let max_age = (m as f64 + 0.5) * self.schedule.n_beams() as f64 * self.schedule.slot_s();
        let mut res_buf = [0.0; MAX_FREQS];
        let mut sig_buf = [0.0; MAX_FREQS];
        let d_ref = pred.max(1.0);
        res_buf[0] = bres;
        sig_buf[0] = noise
            .sigma_m(d_ref, self.schedule.half_wavelength_m(f))
            .max(1e-3);
        let mut len = 1;
        let mut mask = 0usize;
        let mut newest_older = None;
        for j in Self::older_order(f, m) {
            if let Some((bj, tj)) = s.residues[j] {
                let age = t - tj;
                if age <= max_age {
                    let lj = self.schedule.half_wavelength_m(j);
                    res_buf[len] = wrap(bj + rate * age, lj);
                    let sn = noise.sigma_m(d_ref, lj);
                    sig_buf[len] = (sn * sn + (sigma_rate * age).powi(2)).sqrt().max(1e-3);
                    len += 1;
                    mask |= 1 << j;
                    newest_older.get_or_insert(j);
                }
            }
        }
        let Some(fo) = newest_older else {
            return Ok(None);
        };
        let r = self.resolvers.joint(f, mask)?;
        let dt = t - s.t_last;
        let s_last = if ls.resolved_once {
            noise.sigma_m(ls.d_last.max(1.0), self.schedule.half_wavelength_m(f))
        } else {
            // The range expected at the start altitude: a rough guess.
            0.1 * ls.d_last
        };
        let sigma_pred = (s_last * s_last + (sigma_rate * dt).powi(2))
            .sqrt()
            .max(1e-3);
        let res = r.resolve(&Observation {
            residues_m: &res_buf[..len],
            sigmas_m: Some(&sig_buf[..len]),
            prior: Some(Prior {
                range_m: pred,
                sigma_m: sigma_pred,
            }),
        })?;
        let status = SlotStatus::from_resolver(res.status);
        Ok(Some(resolved(
            res.range_m,
            res.n[0],
            fo,
            status,
            res.margin,
        )))
    }
}
