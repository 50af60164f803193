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

use crate::ambiguity::{MlResolver, Observation, Prior, Resolver, SeedResolver};
use crate::error::Param;
use crate::fastmath::round_fast;
use crate::noise::wrap;
use crate::pattern::{five_directions, Omega, PatternParams};
use crate::schedule::{Schedule, MAX_FREQS};
use crate::sim_error::SimError;
use crate::surface::{lsq_plane, seed_normal, SeedVariant};
use crate::terrain::Terrain;
use crate::trajectory::{GroundVector, Trajectory};
use crate::velocity::solve_velocity;
use kernel::{
    start_range_m, BeamDirections, Decided, Decider, LaneSlot, Pairing, PlaneBeam, Sequence, Slot,
    SlotBody, Switches, Tracks,
};
use radnav_core::rng::{Stream, StreamId};
use radnav_core::InstrumentVector;

pub(crate) mod kernel;
mod params;
mod presets;
mod records;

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

/// The latest cycle estimates the predictions propagate with.
struct Estimates {
    /// The latest velocity estimate (instrument frame).
    velocity: Option<InstrumentVector>,
    /// The latest surface normal (instrument frame; the x axis before the first).
    normal: InstrumentVector,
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

    /// The cycle's estimates (SPEC A.5, A.6) and the truth at its epoch `t`.
    fn estimate(
        &self,
        st: &[BeamState; MAX_BEAMS],
        cycle: u64,
        t: f64,
        f: usize,
        est: &mut Estimates,
    ) -> Result<CycleRecord, SimError> {
        let p = &self.params;
        let beams = &p.beams;
        let nb = beams.len();
        let rates: Vec<Option<f64>> = st.iter().take(nb).map(|s| s.cycle_rate).collect();
        let vel = solve_velocity(beams, &rates).ok();
        if let Some(v) = &vel {
            est.velocity = Some(v.velocity_mps);
        }
        let mut normal = est.normal;
        let n_iter = if p.processing.propagate_to_epoch && vel.is_some() {
            3
        } else {
            1
        };
        let mut surface = None;
        for _ in 0..n_iter {
            let ranges: Vec<Option<f64>> = st
                .iter()
                .take(nb)
                .enumerate()
                .map(|(i, s)| {
                    s.cycle_range.map(|(d, ti)| match &vel {
                        Some(v) if p.processing.propagate_to_epoch => {
                            let c = -normal.dot(beams.u(i));
                            if c > 0.0 {
                                d + normal.dot(v.velocity_mps) / c * (t - ti)
                            } else {
                                d
                            }
                        }
                        _ => d,
                    })
                })
                .collect();
            let est = match p.processing.surface_method {
                SurfaceMethod::Seed => seed_normal(beams, &ranges, SeedVariant::Corrected),
                SurfaceMethod::SeedLiteral => seed_normal(beams, &ranges, SeedVariant::Literal),
                SurfaceMethod::Lsq => lsq_plane(beams, &ranges),
            };
            match est {
                Ok(e) => {
                    normal = e.normal;
                    surface = Some(e);
                }
                Err(_) => {
                    surface = None;
                    break;
                }
            }
        }
        if let Some(s) = &surface {
            est.normal = s.normal;
        }
        let state = self.trajectory.state(t);
        let att = self.trajectory.attitude();
        let truth = p.terrain.truth_below(state.position_m);
        Ok(CycleRecord {
            cycle,
            t_s: t,
            altitude_m: state.position_m.x(),
            freq: f,
            velocity_mps: vel.as_ref().map(|v| v.velocity_mps),
            error_velocity_mps: vel.as_ref().and_then(|v| v.error_velocity_mps),
            true_velocity_mps: att.to_instrument(state.velocity_mps),
            surface,
            true_normal: truth.map(|(n, _)| att.to_instrument(n)),
            true_height_m: truth.map(|(_, h)| h),
        })
    }
}

/// The engine's side of [`kernel::fly`]: per slot the truth, the draws, the
/// measurement and its resolution reported to the sink, per cycle the switch event and
/// the estimates.
struct EngineSlots<'a> {
    d: &'a Descent,
    geo: RunGeometry,
    noise_rng: Stream,
    rate_rng: Stream,
    drop_rng: Stream,
    st: [BeamState; MAX_BEAMS],
    est: Estimates,
    out: DescentOutcome,
    sink: &'a mut dyn DescentSink,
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
struct EngineDecider<'a> {
    d: &'a Descent,
    s: &'a mut BeamState,
    rec: &'a mut SlotRecord,
    out: &'a mut DescentOutcome,
    /// D_pred and the predicted slant-range rate.
    pred: f64,
    pred_rate: f64,
    /// `ml`'s prior range-rate σ.
    sigma_rate: f64,
    /// The beam's range calibration c_D.
    calib_d: f64,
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
fn resolve_on_prediction(pred: f64, b: f64, l: f64, fo: usize) -> Resolved {
    let n = round_fast((pred - b) / l).max(0);
    let status = if n == 0 && pred < l {
        SlotStatus::Fixed
    } else {
        SlotStatus::Prior
    };
    let margin = 0.5 - ((pred - b) / l - n as f64).abs();
    resolved(n as f64 * l + b, n, fo, status, margin)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::{AmbiguityError, Resolution, Status, MAX_FREQS as RES_MAX};
    use crate::fastmath::{floor_exact as floor_fast, wrap_fast};
    use crate::noise::NoiseParams;
    use crate::noise::RangeNoise;
    use crate::pattern::{Omega, SideVectors};
    use crate::terrain::{HeightMap, Plane};

    /// A private, SPEC A.4 (a)-literal seed resolver for these tests only (the library's
    /// resolvers live in `ambiguity`; this one is an independent transcription of the
    /// SPEC's steps 1–5).
    struct SpecSeed {
        l: [f64; 2],
        k: i64,
        delta: f64,
        dmax: f64,
    }

    impl Resolver for SpecSeed {
        fn half_wavelengths_m(&self) -> &[f64] {
            &self.l
        }
        fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
            let [l1, l2] = self.l;
            let (b1, b2) = (obs.residues_m[0], obs.residues_m[1]);
            let k = self.k;
            let (x_lo, x_hi) = if k == -1 {
                (
                    -((self.dmax / l1).floor() as i64),
                    (self.dmax / l2).floor() as i64,
                )
            } else {
                (
                    0,
                    k * (self.dmax / l1).floor() as i64 + (self.dmax / l2).floor() as i64,
                )
            };
            // (|δ|, δ, x, n1, n2), best and second.
            let mut best: Option<(f64, f64, i64, i64, i64)> = None;
            let mut second: Option<(f64, f64, i64, i64, i64)> = None;
            for x in x_lo..=x_hi {
                let nbar = (x as f64 * l2 + b2 - b1) / (l1 + k as f64 * l2);
                let n1 = (nbar + 0.5).floor() as i64;
                let d = nbar - n1 as f64;
                let n2 = x - k * n1;
                if n1 < 0 || n2 < 0 || n1 as f64 * l1 + b1 > self.dmax {
                    continue;
                }
                let c = (d.abs(), d, x, n1, n2);
                if best.map_or(true, |bb| c.0 < bb.0) {
                    second = best;
                    best = Some(c);
                } else if second.map_or(true, |s| c.0 < s.0) {
                    second = Some(c);
                }
            }
            let mk = |n1: i64, n2: i64, status, margin| {
                let mut n = [0; RES_MAX];
                n[0] = n1;
                n[1] = n2;
                Resolution {
                    range_m: n1 as f64 * l1 + b1,
                    n,
                    n_len: 2,
                    status,
                    margin,
                }
            };
            Ok(match (best, second) {
                (None, _) => mk(0, 0, Status::Failed, f64::NAN),
                (Some(b), None) => mk(b.3, b.4, Status::Fixed, f64::INFINITY),
                (Some(b), Some(s)) => {
                    let margin = (b.1 - s.1).abs();
                    if margin >= self.delta {
                        mk(b.3, b.4, Status::Fixed, margin)
                    } else {
                        let d_last = obs.prior.map_or(0.0, |p| p.range_m);
                        let db = b.3 as f64 * l1 + b1;
                        let ds = s.3 as f64 * l1 + b1;
                        if (db - d_last).abs() <= (ds - d_last).abs() {
                            mk(b.3, b.4, Status::Prior, margin)
                        } else {
                            mk(s.3, s.4, Status::Prior, margin)
                        }
                    }
                }
            })
        }
    }

    /// The engine's tests run the library's resolver ...
    fn factory(p: &ResolverParams, l: &[f64]) -> Result<BoxedResolver, SimError> {
        standard_resolver(p, l)
    }

    /// ... and this independent transcription, as an oracle.
    fn spec_factory(p: &ResolverParams, l: &[f64]) -> Result<BoxedResolver, SimError> {
        let (
            ResolverParams::Seed {
                k,
                delta,
                max_range_m,
            },
            [l1, l2],
        ) = (*p, l)
        else {
            return Err(SimError::param(Param::Resolver, "the oracle is seed-only"));
        };
        Ok(Box::new(SpecSeed {
            l: [*l1, *l2],
            k,
            delta,
            dmax: max_range_m,
        }))
    }

    #[test]
    fn library_seed_resolver_matches_the_spec_transcription() {
        for rate in [2.0, 50.0] {
            let mut p = paper(
                NoiseParams::default(),
                PatternParams::FiveDirection {
                    omega: Omega::Uniform {
                        lo: 7f64.to_radians(),
                        hi: 8f64.to_radians(),
                    },
                    vectors: SideVectors::Unit,
                },
            );
            p.trajectory.descent_rate_mps = rate;
            let a = Descent::new(p.clone(), &factory).unwrap();
            let b = Descent::new(p, &spec_factory).unwrap();
            let (mut ca, mut cb) = (Collect::default(), Collect::default());
            let oa = a.run(5, 2, &mut ca).unwrap();
            let ob = b.run(5, 2, &mut cb).unwrap();
            assert_eq!(oa, ob);
            assert_eq!(ca.slots.len(), cb.slots.len());
            for (x, y) in ca.slots.iter().zip(&cb.slots) {
                // NaN margins compare unequal; compare the rest.
                assert_eq!(
                    (x.range_m, x.n, x.status),
                    (y.range_m, y.n, y.status),
                    "slot {}",
                    x.index
                );
            }
        }
    }

    /// A pair resolver that refuses a prior whose σ is not finite and positive (the
    /// strict check of the `ml` resolver), around the library's seed.
    struct StrictPrior(SeedResolver);

    impl Resolver for StrictPrior {
        fn half_wavelengths_m(&self) -> &[f64] {
            self.0.half_wavelengths_m()
        }
        fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
            match obs.prior {
                Some(p) if !(p.sigma_m.is_finite() && p.sigma_m > 0.0) => Err(
                    AmbiguityError::InvalidObservation(format!("prior sigma {} m", p.sigma_m)),
                ),
                _ => self.0.resolve(obs),
            }
        }
    }

    /// The engine gives a pair resolver a finite, positive prior σ for every noise model
    /// (none, relative, absolute, SNR) and with dropout, so the seed resolver needs no
    /// adapter for a NaN σ.
    #[test]
    fn pair_resolvers_get_a_finite_positive_prior_sigma() {
        let strict = |p: &ResolverParams, l: &[f64]| -> Result<BoxedResolver, SimError> {
            let (
                ResolverParams::Seed {
                    k,
                    delta,
                    max_range_m,
                },
                [l1, l2],
            ) = (*p, l)
            else {
                return Err(SimError::param(Param::Resolver, "seed only"));
            };
            Ok(Box::new(StrictPrior(SeedResolver::new(
                *l1,
                *l2,
                k,
                max_range_m,
                delta,
            )?)))
        };
        for range in [
            RangeNoise::None,
            RangeNoise::Relative { sigma_rel: 0.03 },
            RangeNoise::Absolute { sigma_m: 0.5 },
            RangeNoise::Snr {
                snr_db_at_reference: 20.0,
                reference_range_m: 1000.0,
            },
        ] {
            let noise = NoiseParams {
                range,
                dropout_probability: 0.1,
                ..NoiseParams::default()
            };
            let mut p = paper(noise, PatternParams::Axis);
            p.trajectory.descent_rate_mps = 50.0;
            let d = Descent::new(p, &strict).unwrap();
            let out = d.run(3, 1, &mut ()).unwrap();
            assert!(out.pair_resolutions.iter().flatten().sum::<u64>() > 0);
        }
    }

    /// The preset `paper-2mps` with `noise` and `pattern`.
    fn paper(noise: NoiseParams, pattern: PatternParams) -> DescentParams {
        DescentParams {
            pattern,
            noise,
            ..DescentParams::paper_2mps()
        }
    }

    #[derive(Default)]
    struct Collect {
        slots: Vec<SlotRecord>,
        cycles: Vec<CycleRecord>,
    }
    impl DescentSink for Collect {
        fn slot(&mut self, r: &SlotRecord) {
            self.slots.push(*r);
        }
        fn cycle(&mut self, r: &CycleRecord) {
            self.cycles.push(*r);
        }
    }

    fn check_exact(params: DescentParams, expect_switch: bool) {
        check_exact_from(params, expect_switch, 1)
    }

    /// Every range from cycle `from` on is exact, velocity and angles to 1e-9.
    fn check_exact_from(params: DescentParams, expect_switch: bool, from: u64) {
        let d = Descent::new(params, &factory).unwrap();
        let mut c = Collect::default();
        let out = d.run(7, 0, &mut c).unwrap();
        assert_eq!(out.resolution_errors(), 0);
        let nb = d.params().beams.len();
        for r in &c.slots {
            if r.cycle == 0 {
                assert_eq!(r.status, SlotStatus::First, "{r:?}");
                continue;
            }
            assert!(
                matches!(r.status, SlotStatus::Fixed | SlotStatus::Prior),
                "{r:?}"
            );
            if r.cycle < from {
                continue;
            }
            let (got, want) = (r.range_m.unwrap(), r.true_range_m.unwrap());
            assert!(
                (got - want).abs() < 1e-9 * want.max(1.0),
                "slot {}: {got} vs {want}",
                r.index
            );
            assert!((r.range_rate_mps.unwrap() - r.true_range_rate_mps.unwrap()).abs() < 1e-12);
        }
        assert_eq!(out.status_counts[SlotStatus::First.index()], nb as u64);
        assert_eq!(out.switch.is_some(), expect_switch);
        for cy in c.cycles.iter().filter(|cy| cy.cycle >= from) {
            let v = cy.velocity_mps.unwrap();
            assert!(
                (v - cy.true_velocity_mps).norm() < 1e-9,
                "cycle {}: {v:?}",
                cy.cycle
            );
            let s = cy.surface.unwrap();
            let (txy, txz) = cy.true_angles_rad().unwrap();
            assert!(
                (s.theta_xy_rad - txy).abs() < 1e-9,
                "cycle {} θxy {} vs {}",
                cy.cycle,
                s.theta_xy_rad,
                txy
            );
            assert!(
                (s.theta_xz_rad - txz).abs() < 1e-9,
                "cycle {} θxz",
                cy.cycle
            );
            let h = cy.true_height_m.unwrap();
            assert!(
                (s.height_m - h).abs() < 1e-9 * h.max(1.0),
                "cycle {} h {} vs {h}",
                cy.cycle,
                s.height_m
            );
        }
    }

    #[test]
    fn noise_free_level_descent_is_exact() {
        let p = paper(NoiseParams::none(), PatternParams::Axis);
        let d = Descent::new(p.clone(), &factory).unwrap();
        assert_eq!(d.slot_count(), 54_889);
        check_exact(p, true);
    }

    #[test]
    fn noise_free_sloped_moving_tilted_descent_is_exact() {
        for method in [SurfaceMethod::Seed, SurfaceMethod::Lsq] {
            let mut p = paper(NoiseParams::none(), PatternParams::Axis);
            p.terrain = Terrain::Plane(Plane::from_slope(0.08, -0.05).unwrap());
            p.trajectory.horizontal_velocity_mps = [1.5, -0.7];
            p.trajectory.tilt_rad = [0.03, 0.02];
            p.trajectory.descent_rate_mps = 20.0;
            p.processing.surface_method = method;
            check_exact(p, true);
        }
    }

    #[test]
    fn without_propagation_a_moving_descent_is_not_exact() {
        // The seed treats the four ranges as simultaneous; at 50 m/s that shows.
        let mut p = paper(NoiseParams::none(), PatternParams::Axis);
        p.trajectory.descent_rate_mps = 50.0;
        p.terrain = Terrain::Plane(Plane::from_slope(0.1, 0.0).unwrap());
        p.processing.propagate_to_epoch = false;
        let d = Descent::new(p, &factory).unwrap();
        let mut c = Collect::default();
        d.run(1, 0, &mut c).unwrap();
        let worst = c.cycles[1..]
            .iter()
            .map(|cy| (cy.surface.unwrap().theta_xy_rad - cy.true_angles_rad().unwrap().0).abs())
            .fold(0.0, f64::max);
        assert!(worst > 1e-4, "worst θxy error {worst}");
    }

    #[test]
    fn noisy_paper_descent_has_the_noise_scale() {
        let p = paper(
            NoiseParams::default(),
            PatternParams::FiveDirection {
                omega: Omega::Uniform {
                    lo: 7f64.to_radians(),
                    hi: 8f64.to_radians(),
                },
                vectors: SideVectors::Unit,
            },
        );
        let d = Descent::new(p, &factory).unwrap();
        let mut c = Collect::default();
        let out = d.run(11, 0, &mut c).unwrap();
        assert_eq!(out.omega_rad.len(), 4);
        // Relative range error of correctly resolved slots above 600 m: σ ≈ 0.01.
        let (mut ss, mut n) = (0.0, 0u64);
        for r in c
            .slots
            .iter()
            .filter(|r| r.altitude_m > 600.0 && !r.resolution_error)
        {
            if let (Some(got), Some(t)) = (r.range_m, r.true_range_m) {
                ss += ((got - t) / t).powi(2);
                n += 1;
            }
        }
        let rel = (ss / n as f64).sqrt();
        assert!((rel - 0.01).abs() < 0.0005, "relative RMS {rel}");
        let sw = out.switch.unwrap();
        assert!(
            !sw.early && sw.altitude_m < 600.0 && sw.altitude_m > 500.0,
            "{sw:?}"
        );
        // Below the switch every slot is on f4.
        assert!(c
            .slots
            .iter()
            .filter(|r| r.cycle >= sw.cycle)
            .all(|r| r.freq == 3));
        // Resolution errors are rare (the seed's method fails now and then, SPEC A.7).
        assert!(
            out.resolution_errors() < 50,
            "{} errors",
            out.resolution_errors()
        );
        // Same seed, same numbers; another seed, others.
        let again = d.run(11, 0, &mut ()).unwrap();
        assert_eq!(again, out);
        let other = d.run(12, 0, &mut ()).unwrap();
        assert_ne!(other.omega_rad, out.omega_rad);
    }

    #[test]
    fn dropout_and_misses_are_survived() {
        let mut p = paper(NoiseParams::default(), PatternParams::Axis);
        p.noise.dropout_probability = 0.1;
        p.trajectory.descent_rate_mps = 50.0;
        let d = Descent::new(p, &factory).unwrap();
        let mut c = Collect::default();
        let out = d.run(3, 0, &mut c).unwrap();
        let frac = out.status_counts[SlotStatus::Dropout.index()] as f64 / out.slots as f64;
        assert!((frac - 0.1).abs() < 0.02, "dropout fraction {frac}");
        assert!(
            c.cycles
                .iter()
                .filter(|cy| cy.velocity_mps.is_some())
                .count()
                > c.cycles.len() / 2
        );
        // A steep slope on a tilted lander: some beams miss, nothing panics.
        let mut p = paper(NoiseParams::default(), PatternParams::Axis);
        p.terrain = Terrain::Plane(Plane::from_slope(1.4, 0.0).unwrap());
        p.trajectory.descent_rate_mps = 50.0;
        let d = Descent::new(p, &factory).unwrap();
        let out = d.run(3, 0, &mut ()).unwrap();
        assert!(out.status_counts[SlotStatus::Miss.index()] > 0);
    }

    #[test]
    fn endless_descent_is_refused() {
        let mut p = paper(NoiseParams::none(), PatternParams::Axis);
        p.trajectory.descent_rate_mps = 1e-300;
        let e = Descent::new(p, &factory).unwrap_err().to_string();
        assert!(
            e.contains("trajectory.descent_rate_mps") && e.contains("2^53"),
            "{e}"
        );
    }

    #[test]
    fn height_map_descent_runs() {
        // A 2 km square with a 30 m crater-like dip below the landing point.
        let (ny, nz, dsp) = (81, 81, 25.0);
        let mut h = Vec::with_capacity(ny * nz);
        for i in 0..ny {
            for j in 0..nz {
                let (y, z) = (-1000.0 + i as f64 * dsp, -1000.0 + j as f64 * dsp);
                let r2 = (y * y + z * z) / (200.0f64 * 200.0);
                h.push(-30.0 * (-r2).exp());
            }
        }
        let hm = HeightMap::new(h, ny, nz, dsp, [-1000.0, -1000.0]).unwrap();
        let mut p = paper(NoiseParams::none(), PatternParams::Axis);
        p.terrain = Terrain::HeightMap(hm);
        p.trajectory.start_altitude_m = 1500.0;
        p.trajectory.end_altitude_m = 10.0;
        p.trajectory.descent_rate_mps = 50.0;
        let d = Descent::new(p, &factory).unwrap();
        let mut c = Collect::default();
        let out = d.run(3, 0, &mut c).unwrap();
        assert_eq!(out.resolution_errors(), 0);
        let last = c.cycles.last().unwrap();
        // Near the bottom of the dip the normal is nearly vertical and the true height is
        // the altitude minus the dip depth.
        assert!((last.true_height_m.unwrap() - (last.altitude_m + 30.0)).abs() < 1.0);
        assert!(c
            .slots
            .iter()
            .filter(|r| r.cycle > 0)
            .all(|r| (r.range_m.unwrap() - r.true_range_m.unwrap()).abs() < 1e-6));
    }

    #[test]
    fn fast_helpers_match_std() {
        for v in [
            -3.5,
            -2.5,
            -0.5,
            -0.49,
            0.0,
            0.49,
            0.5,
            1.5,
            2.5,
            1e9 + 0.5,
            -7.2,
            7.2,
        ] {
            assert_eq!(round_fast(v), v.round() as i64, "{v}");
            assert_eq!(floor_fast(v), v.floor(), "{v}");
        }
        for x in [0.0, 1.0, 799.9999, 800.0, 4257.3, -10.0, 7299.0, 1e-300] {
            for l in [800.0, 1463.0, 2438.0] {
                let a = wrap_fast(x, l, 1.0 / l);
                assert!((0.0..l).contains(&a), "{x} {l} {a}");
                let b = wrap(x, l);
                let d = (a - b).abs();
                assert!(d < 1e-9 || (l - d).abs() < 1e-9, "{x} {l}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn pattern_calibration_removes_the_velocity_bias() {
        let five = PatternParams::FiveDirection {
            omega: Omega::Fixed(7.5f64.to_radians()),
            vectors: SideVectors::Unit,
        };
        let mean_vx_err = |calibrate: bool| {
            let mut p = paper(NoiseParams::none(), five);
            p.trajectory.descent_rate_mps = 50.0;
            p.processing.calibrate_pattern = calibrate;
            let d = Descent::new(p, &factory).unwrap();
            let mut c = Collect::default();
            d.run(1, 0, &mut c).unwrap();
            let e: Vec<f64> = c.cycles[1..]
                .iter()
                .map(|cy| cy.velocity_mps.unwrap().x() - cy.true_velocity_mps.x())
                .collect();
            let h: Vec<f64> = c.cycles[1..]
                .iter()
                .map(|cy| cy.surface.unwrap().height_m / cy.true_height_m.unwrap() - 1.0)
                .collect();
            (
                e.iter().sum::<f64>() / e.len() as f64,
                h.iter().sum::<f64>() / h.len() as f64,
            )
        };
        let (raw_v, raw_h) = mean_vx_err(false);
        // −0.68 % of the −50 m/s fall: +0.342 m/s; the height +0.78 %.
        assert!(
            (raw_v - 50.0 * 0.8 * (1.0 - 7.5f64.to_radians().cos())).abs() < 1e-6,
            "{raw_v}"
        );
        assert!((raw_h - 0.0078).abs() < 0.0003, "{raw_h}");
        let (cal_v, cal_h) = mean_vx_err(true);
        assert!(cal_v.abs() < 1e-9 && cal_h.abs() < 1e-9, "{cal_v} {cal_h}");
    }

    fn ml_params() -> ResolverParams {
        ResolverParams::Ml {
            max_range_m: 7300.0,
            failure_rate: 0.005,
            prior_rate_sigma_mps: 0.5,
        }
    }

    #[test]
    fn ml_noise_free_descent_is_exact() {
        let mut p = paper(NoiseParams::none(), PatternParams::Axis);
        p.processing.resolver = ml_params();
        p.terrain = Terrain::Plane(Plane::from_slope(0.05, -0.03).unwrap());
        p.trajectory.descent_rate_mps = 20.0;
        p.trajectory.horizontal_velocity_mps = [0.5, -0.3];
        // The joint range is a weighted mean with the prediction and the older residues
        // carried by the predicted rate: exact once velocity and normal are (from the
        // second cycle with ranges on).
        check_exact_from(p, true, 2);
    }

    #[test]
    fn ml_noisy_descent_resolves_and_beats_one_frequency() {
        let mut p = paper(NoiseParams::default(), PatternParams::Axis);
        p.processing.resolver = ml_params();
        let d = Descent::new(p, &factory).unwrap();
        let mut c = Collect::default();
        let out = d.run(21, 0, &mut c).unwrap();
        assert_eq!(out.resolution_errors(), 0, "{:?}", out.pair_errors);
        let held = out.status_counts[SlotStatus::Held.index()];
        assert!(held < out.slots / 100, "{held} held");
        // The joint range averages up to three residues and the prior: its error is well
        // below the single residue's 1 % above the switch.
        let (mut ss, mut n) = (0.0, 0u64);
        for r in c
            .slots
            .iter()
            .filter(|r| r.altitude_m > 700.0 && r.status == SlotStatus::Fixed)
        {
            let t = r.true_range_m.unwrap();
            ss += ((r.range_m.unwrap() - t) / t).powi(2);
            n += 1;
        }
        let rel = (ss / n as f64).sqrt();
        assert!(rel < 0.0075 && rel > 0.002, "relative RMS {rel}");
        assert!(!out.switch.unwrap().early);
    }

    #[test]
    fn bad_parameters_are_errors() {
        let mut p = paper(NoiseParams::default(), PatternParams::Axis);
        p.noise.range = RangeNoise::Relative { sigma_rel: 2.0 };
        assert!(Descent::new(p, &factory)
            .unwrap_err()
            .to_string()
            .contains("noise.range.sigma_rel"));
        let mut p = paper(NoiseParams::default(), PatternParams::Axis);
        p.trajectory.descent_rate_mps = -1.0;
        assert!(Descent::new(p, &factory).is_err());
    }
}
