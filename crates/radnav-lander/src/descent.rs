//! The descent engine: truth → schedule → measurements → resolution → estimates
//! (SPEC A.2, A.3, A.4, A.5, A.6).
//!
//! A [`Descent`] is built once per scenario (everything constant over a descent is
//! precomputed there). [`Descent::run`] flies one descent for a (seed, run index) and
//! reports every slot ([`SlotRecord`]) and every four-beam cycle ([`CycleRecord`]) to a
//! [`DescentSink`]: the CSV writers are one sink, a statistical trial's streaming counters
//! another. The per-slot path allocates nothing and does no I/O.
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

use crate::ambiguity::{MlResolver, Observation, Prior, Resolver, SeedResolver, Status};
use crate::beams::BeamSet;
use crate::noise::{wrap, NoiseParams};
use crate::pattern::{five_directions, Omega, PatternParams};
use crate::schedule::{Schedule, ScheduleParams, MAX_FREQS};
use crate::sim_error::SimError;
use crate::surface::{lsq_plane, seed_normal, SeedVariant, SurfaceEstimate};
use crate::terrain::Terrain;
use crate::trajectory::{GroundVector, Trajectory, TrajectoryParams};
use crate::velocity::solve_velocity;
use radnav_core::rng::{Stream, StreamId};
use radnav_core::InstrumentVector;

/// Which resolver pairs the residues (SPEC A.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ResolverParams {
    /// The seed's scan on consecutive residues of a beam (SPEC A.4 (a)).
    Seed {
        /// The integer k (k ≥ −1; the seed's simulation used 4).
        k: i64,
        /// The margin Δ (0.05).
        delta: f64,
        /// The range bound D̃, m (7300).
        max_range_m: f64,
    },
    /// Joint maximum likelihood over the beam's latest residue on every rotation
    /// frequency, with the predicted range as prior (SPEC A.4 (c)). Older residues are
    /// carried to the slot's time by the predicted slant-range rate
    /// dD_i/dt = (n·V)/(−n·u_i) (not the Doppler rate). The prior's σ grows with the time
    /// since the beam's last fix: σ_pred² = σ_D(D_last)² + (σ_rate·Δt)².
    Ml {
        /// The range bound D̃, m.
        max_range_m: f64,
        /// The integrity test's failure rate, in (0, 1).
        failure_rate: f64,
        /// σ_rate of the predicted slant-range rate, m/s.
        prior_rate_sigma_mps: f64,
    },
}

/// The surface estimator of each cycle (SPEC A.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceMethod {
    /// The seed's averaged cross products, corrected triangle list.
    Seed,
    /// The seed's printed triangle list.
    SeedLiteral,
    /// Least-squares plane fit (also gives the height).
    Lsq,
}

/// Processing choices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcessingParams {
    /// The resolver.
    pub resolver: ResolverParams,
    /// Propagate ranges to a common epoch (and the prior to the slot) by their slant-range
    /// rates; off reproduces the seed.
    pub propagate_to_epoch: bool,
    /// The surface estimator.
    pub surface_method: SurfaceMethod,
    /// Estimate velocity and surface every cycle (a trial that only counts resolutions may
    /// turn this off).
    pub estimate: bool,
    /// Remove the beam pattern's bias from the ranges and range rates fed to the velocity
    /// and surface estimates (SPEC A.3's optional calibration): each beam's range is
    /// divided by c_D = mean_k(−1/q_k,x)/(−1/u_x) and its rate by c_V = mean_k(q_k,x)/u_x,
    /// the factors of the nominal pattern (ω at the middle of its range) over level
    /// ground below a level instrument. Off by default (the seed does not correct). The
    /// per-slot `range_m` and `range_rate_mps` stay as measured.
    pub calibrate_pattern: bool,
}

impl Default for ProcessingParams {
    /// The seed's processing: seed resolver k = 4, Δ = 0.05, D̃ = 7300 m, propagation on,
    /// the seed's normal.
    fn default() -> Self {
        Self {
            resolver: ResolverParams::Seed {
                k: 4,
                delta: 0.05,
                max_range_m: 7300.0,
            },
            propagate_to_epoch: true,
            surface_method: SurfaceMethod::Seed,
            estimate: true,
            calibrate_pattern: false,
        }
    }
}

/// Everything that defines a descent, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct DescentParams {
    /// The beams (SPEC A.1).
    pub beams: BeamSet,
    /// The schedule and frequencies (SPEC A.2).
    pub schedule: ScheduleParams,
    /// The trajectory (SPEC A.3).
    pub trajectory: TrajectoryParams,
    /// The terrain (SPEC A.3).
    pub terrain: Terrain,
    /// The beam pattern (SPEC A.3).
    pub pattern: PatternParams,
    /// Noise and dropout (SPEC A.3).
    pub noise: NoiseParams,
    /// Processing choices.
    pub processing: ProcessingParams,
}

/// What happened to one slot's measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SlotStatus {
    /// A residue with no earlier residue of the beam to pair with (the first cycle).
    First,
    /// Resolved; the resolver's decision was its own (`seed`: the Δ test decided).
    Fixed,
    /// Resolved with the prior's help (`seed`: D_last chose; f4: the prediction).
    Prior,
    /// Held on the prior (flagged, `ml`).
    Held,
    /// The resolver failed: no range.
    Failed,
    /// The beam missed the terrain: no return.
    Miss,
    /// The return was lost (dropout).
    Dropout,
}

impl SlotStatus {
    /// All statuses, in the order of [`SlotStatus::index`].
    pub const ALL: [SlotStatus; 7] = [
        SlotStatus::First,
        SlotStatus::Fixed,
        SlotStatus::Prior,
        SlotStatus::Held,
        SlotStatus::Failed,
        SlotStatus::Miss,
        SlotStatus::Dropout,
    ];
    /// Lower-case name for CSV/JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            SlotStatus::First => "first",
            SlotStatus::Fixed => "fixed",
            SlotStatus::Prior => "prior",
            SlotStatus::Held => "held",
            SlotStatus::Failed => "failed",
            SlotStatus::Miss => "miss",
            SlotStatus::Dropout => "dropout",
        }
    }
    /// Index into [`SlotStatus::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
    fn from_resolver(s: Status) -> Self {
        match s {
            Status::Fixed => SlotStatus::Fixed,
            Status::Prior => SlotStatus::Prior,
            Status::Held => SlotStatus::Held,
            Status::Failed => SlotStatus::Failed,
        }
    }
}

/// One slot: the truth at its instant, the measurement and its resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlotRecord {
    /// Slot index k.
    pub index: u64,
    /// Cycle index (k / N).
    pub cycle: u64,
    /// Time stamp t_k, s.
    pub t_s: f64,
    /// True altitude above the datum at t_k, m.
    pub altitude_m: f64,
    /// Beam, 0-based.
    pub beam: usize,
    /// Frequency, 0-based (f1 = 0).
    pub freq: usize,
    /// Its half-wavelength, m.
    pub half_wavelength_m: f64,
    /// True beam range (the pattern mean), m; `None` on a miss.
    pub true_range_m: Option<f64>,
    /// True range along the beam axis, m.
    pub axis_range_m: Option<f64>,
    /// True beam range rate (the pattern mean of −(V, q)), m/s.
    pub true_range_rate_mps: Option<f64>,
    /// The range noise ε drawn for this slot, m.
    pub epsilon_m: f64,
    /// The measured residue B, m.
    pub residue_m: Option<f64>,
    /// The resolved range, m.
    pub range_m: Option<f64>,
    /// The measured range rate, m/s.
    pub range_rate_mps: Option<f64>,
    /// Outcome.
    pub status: SlotStatus,
    /// The resolved integer n of this slot's frequency.
    pub n: Option<i64>,
    /// The true integer ⌊(D + ε)/L⌋.
    pub n_true: Option<i64>,
    /// The frequency of the older residue it was paired with (the same as `freq` for a
    /// resolution against the prediction).
    pub paired_with: Option<usize>,
    /// The resolver's margin (NaN when none).
    pub margin: f64,
    /// True when a range was output with the wrong integer.
    pub resolution_error: bool,
}

/// One cycle's estimates beside the truth at the cycle's epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleRecord {
    /// Cycle index.
    pub cycle: u64,
    /// Epoch: the last slot's time stamp, s.
    pub t_s: f64,
    /// True altitude at the epoch, m.
    pub altitude_m: f64,
    /// The cycle's frequency (0-based).
    pub freq: usize,
    /// Estimated velocity (instrument frame), m/s.
    pub velocity_mps: Option<InstrumentVector>,
    /// Error velocity, m/s (SPEC A.5); `None` without a velocity solution or with three
    /// beams (no redundancy).
    pub error_velocity_mps: Option<f64>,
    /// True velocity (instrument frame), m/s.
    pub true_velocity_mps: InstrumentVector,
    /// Estimated surface.
    pub surface: Option<SurfaceEstimate>,
    /// True unit normal (instrument frame), `None` off a height map.
    pub true_normal: Option<InstrumentVector>,
    /// True height above the (tangent) plane below, m.
    pub true_height_m: Option<f64>,
}

impl CycleRecord {
    /// True θ_xy, θ_xz of the normal, radians.
    pub fn true_angles_rad(&self) -> Option<(f64, f64)> {
        self.true_normal
            .map(|n| (n.y().atan2(n.x()), n.z().atan2(n.x())))
    }
}

/// The switch to the final frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchEvent {
    /// The cycle from which the final frequency is used.
    pub cycle: u64,
    /// Time of the decision (end of the previous cycle), s.
    pub t_s: f64,
    /// True altitude then, m.
    pub altitude_m: f64,
    /// The largest true beam range then, m.
    pub true_max_range_m: f64,
    /// True when the switch came early: one of the latest resolved ranges it was decided
    /// on had a wrong integer (SPEC A.2's hazard: 3000 m resolved one L1 short reads
    /// 562 m).
    pub early: bool,
}

/// Counts of one descent.
#[derive(Debug, Clone, PartialEq)]
pub struct DescentOutcome {
    /// Slots flown.
    pub slots: u64,
    /// Cycles completed.
    pub cycles: u64,
    /// Slots per status, indexed by [`SlotStatus::index`].
    pub status_counts: [u64; 7],
    /// Resolutions per (older frequency, newer frequency).
    pub pair_resolutions: [[u64; MAX_FREQS]; MAX_FREQS],
    /// Wrong integers per (older frequency, newer frequency).
    pub pair_errors: [[u64; MAX_FREQS]; MAX_FREQS],
    /// The switch to the final frequency, if it happened.
    pub switch: Option<SwitchEvent>,
    /// The beam half-widths ω drawn for this run, radians (empty for the axis model).
    pub omega_rad: Vec<f64>,
}

impl DescentOutcome {
    /// Total wrong integers.
    pub fn resolution_errors(&self) -> u64 {
        self.pair_errors.iter().flatten().sum()
    }
}

/// Receives the records of a descent.
pub trait DescentSink {
    /// One slot.
    fn slot(&mut self, _rec: &SlotRecord) {}
    /// One completed cycle.
    fn cycle(&mut self, _rec: &CycleRecord) {}
}

/// A sink that ignores everything.
impl DescentSink for () {}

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
                    "processing.resolver.method",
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

/// One resolution inside the engine: (range, n of the slot's frequency, the older
/// frequency it was paired with, status, margin).
type Resolved = (f64, i64, usize, SlotStatus, f64);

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
        .ok_or_else(|| SimError::param("processing.resolver", "missing pair resolver"))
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
        .ok_or_else(|| SimError::param("processing.resolver", "missing ml resolver"))
    }
}

/// Per-beam state of a run.
#[derive(Debug, Clone, Copy)]
struct BeamState {
    /// Latest residue: (frequency, B, t).
    last_residue: Option<(usize, f64, f64)>,
    /// Latest residue on each frequency: (B, t).
    residues: [Option<(f64, f64)>; MAX_FREQS],
    /// Latest resolved range and its time.
    d_last: f64,
    t_last: f64,
    resolved_once: bool,
    /// This cycle's range (value, t) and rate.
    cycle_range: Option<(f64, f64)>,
    cycle_rate: Option<f64>,
    /// The latest true beam range.
    true_range: f64,
    /// Whether the latest resolved range had a wrong integer.
    last_wrong: bool,
}

impl Descent {
    /// Validate the parameters and build the resolvers with `factory`.
    pub fn new(params: DescentParams, factory: &ResolverFactory<'_>) -> Result<Self, SimError> {
        let trajectory = Trajectory::new(params.trajectory)?;
        let n_beams = params.beams.len();
        if n_beams > MAX_BEAMS {
            return Err(SimError::param(
                "instrument.psi_deg",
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
                "processing.surface_method",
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
                        "processing.resolver.prior_rate_sigma_mps",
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
                "trajectory.descent_rate_mps",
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

    /// Fly run `run` of a scenario with seed `seed`, reporting to `sink`.
    pub fn run(
        &self,
        seed: u64,
        run: u64,
        sink: &mut dyn DescentSink,
    ) -> Result<DescentOutcome, SimError> {
        let p = &self.params;
        let beams = &p.beams;
        let nb = beams.len();
        let att = *self.trajectory.attitude();
        // Per-run beam directions (ω drawn per beam and run).
        let mut omega_rng = Stream::new(seed, run, StreamId::BEAM_PATTERN);
        let mut omega_rad = Vec::new();
        let mut dirs_i = [[InstrumentVector::zero(); 5]; MAX_BEAMS];
        let mut dirs_g = [[GroundVector::zero(); 5]; MAX_BEAMS];
        let n_dirs = match p.pattern {
            PatternParams::Axis => 1,
            PatternParams::FiveDirection { vectors, .. } => {
                for (b, d) in dirs_i.iter_mut().enumerate().take(nb) {
                    let w = p.pattern.draw_omega(&mut omega_rng).unwrap_or(0.0);
                    omega_rad.push(w);
                    *d = five_directions(beams.u(b), w, vectors)?;
                }
                5
            }
        };
        for b in 0..nb {
            if n_dirs == 1 {
                dirs_i[b][0] = beams.u(b);
            }
            for k in 0..n_dirs {
                dirs_g[b][k] = att.to_ground(dirs_i[b][k]);
            }
        }
        // The axis is the last direction in both models.
        let axis_k = n_dirs - 1;
        // Plane fast path, constant over the run (constant attitude): for direction q the
        // range is (n·p)·(−1/(n·q)) when n·q < 0, so the pattern mean is (n·p) times the
        // mean factor over the directions that return, and the mean range rate is
        // −(V, q̄) with q̄ the mean of those directions.
        let mut plane_fast: [Option<(f64, f64, InstrumentVector)>; MAX_BEAMS] = [None; MAX_BEAMS];
        let plane_normal = match &p.terrain {
            Terrain::Plane(pl) => Some(pl.normal()),
            Terrain::HeightMap(_) => None,
        };
        if let Some(n) = plane_normal {
            for (b, pf) in plane_fast.iter_mut().enumerate().take(nb) {
                let (mut fsum, mut qsum, mut hits, mut axis_f) =
                    (0.0, InstrumentVector::zero(), 0u32, f64::NAN);
                for kk in 0..n_dirs {
                    let c = n.dot(dirs_g[b][kk]);
                    if c < 0.0 {
                        fsum += -1.0 / c;
                        qsum = qsum + dirs_i[b][kk];
                        hits += 1;
                        if kk == axis_k {
                            axis_f = -1.0 / c;
                        }
                    }
                }
                if hits > 0 {
                    let inv = 1.0 / hits as f64;
                    *pf = Some((fsum * inv, axis_f, qsum * inv));
                }
            }
        }
        let mut noise_rng = Stream::new(seed, run, StreamId::RANGE_NOISE);
        let mut rate_rng = Stream::new(seed, run, StreamId::RANGE_RATE_NOISE);
        let mut drop_rng = Stream::new(seed, run, StreamId::DROPOUT);

        let h0 = p.trajectory.start_altitude_m;
        let mut st = [BeamState {
            last_residue: None,
            residues: [None; MAX_FREQS],
            d_last: 0.0,
            t_last: 0.0,
            resolved_once: false,
            cycle_range: None,
            cycle_rate: None,
            true_range: f64::NAN,
            last_wrong: false,
        }; MAX_BEAMS];
        for (b, s) in st.iter_mut().enumerate().take(nb) {
            // The range expected at the start altitude over level ground.
            s.d_last = h0 / (-beams.u(b).x()).max(1e-6);
        }
        let mut out = DescentOutcome {
            slots: 0,
            cycles: 0,
            status_counts: [0; 7],
            pair_resolutions: [[0; MAX_FREQS]; MAX_FREQS],
            pair_errors: [[0; MAX_FREQS]; MAX_FREQS],
            switch: None,
            omega_rad,
        };
        let mut switch_cycle: Option<u64> = None;
        let mut last_velocity: Option<InstrumentVector> = None;
        let mut last_normal = InstrumentVector::new(1.0, 0.0, 0.0);
        let propagate = p.processing.propagate_to_epoch;
        let final_f = self.schedule.final_index();
        let sigma_v = p.noise.range_rate_sigma_mps;
        // Pattern calibration factors (c_D, c_V) per beam, from the nominal ω.
        let mut calib = [(1.0f64, 1.0f64); MAX_BEAMS];
        if let (true, PatternParams::FiveDirection { omega, vectors }) =
            (p.processing.calibrate_pattern, p.pattern)
        {
            let w = match omega {
                Omega::Fixed(w) => w,
                Omega::Uniform { lo, hi } => 0.5 * (lo + hi),
            };
            for (b, c) in calib.iter_mut().enumerate().take(nb) {
                let u = beams.u(b);
                let q = five_directions(u, w, vectors)?;
                let cd = q.iter().map(|qk| -1.0 / qk.x()).sum::<f64>() / 5.0 / (-1.0 / u.x());
                let cv = q.iter().map(|qk| qk.x()).sum::<f64>() / 5.0 / u.x();
                if cd.is_finite() && cv.is_finite() && cd > 0.0 && cv > 0.0 {
                    *c = (cd, cv);
                }
            }
        }
        let mut inv_l = [0.0; MAX_FREQS];
        for (f, il) in inv_l.iter_mut().enumerate().take(self.schedule.n_freqs()) {
            *il = 1.0 / self.schedule.half_wavelength_m(f);
        }
        let sigma_rate = match p.processing.resolver {
            ResolverParams::Ml {
                prior_rate_sigma_mps,
                ..
            } => Some(prior_rate_sigma_mps),
            ResolverParams::Seed { .. } => None,
        };

        for k in 0..self.n_slots {
            let t = self.schedule.slot_time_s(k);
            let (b, cycle) = self.schedule.beam_and_cycle(k);
            let f = self.schedule.frequency(cycle, switch_cycle);
            let l = self.schedule.half_wavelength_m(f);
            let state = self.trajectory.state(t);
            let v_i = att.to_instrument(state.velocity_mps);
            if b == 0 {
                for s in st.iter_mut().take(nb) {
                    s.cycle_range = None;
                    s.cycle_rate = None;
                }
            }
            // 1. Truth: mean over the directions that return.
            let (true_range, true_rate, axis) = if let Some(n) = plane_normal {
                let h = n.dot(state.position_m);
                match plane_fast[b] {
                    Some((f_mean, f_axis, qbar)) if h > 0.0 => (
                        Some(h * f_mean),
                        Some(-v_i.dot(qbar)),
                        f_axis.is_finite().then_some(h * f_axis),
                    ),
                    _ => (None, None, None),
                }
            } else {
                let (mut sum_d, mut sum_v, mut hits) = (0.0, 0.0, 0u32);
                let mut axis = None;
                for kk in 0..n_dirs {
                    if let Some(d) = p.terrain.range(state.position_m, dirs_g[b][kk]) {
                        sum_d += d;
                        sum_v -= v_i.dot(dirs_i[b][kk]);
                        hits += 1;
                        if kk == axis_k {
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
            };
            // 2. Draws (always drawn, so that streams stay aligned slot by slot).
            let lost = drop_rng.bernoulli(p.noise.dropout_probability);
            let xi = noise_rng.normal();
            let xi_v = rate_rng.normal();
            let mut rec = SlotRecord {
                index: k,
                cycle,
                t_s: t,
                altitude_m: state.position_m.x(),
                beam: b,
                freq: f,
                half_wavelength_m: l,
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
            if let Some(d) = true_range {
                st[b].true_range = d;
            }
            match (true_range, true_rate) {
                (Some(d), Some(vd)) if !lost => {
                    let eps = p.noise.range.sigma_m(d, l) * xi;
                    let noisy = d + eps;
                    let bres = wrap_fast(noisy, l, inv_l[f]);
                    let rate = vd + sigma_v * xi_v;
                    rec.epsilon_m = eps;
                    rec.residue_m = Some(bres);
                    rec.range_rate_mps = Some(rate);
                    rec.n_true = Some(round_fast((noisy - bres) * inv_l[f]));
                    st[b].cycle_rate = Some(rate / calib[b].1);
                    // 3. Resolution.
                    let (pred, pred_rate) =
                        self.predict(&st[b], b, t, last_velocity, last_normal, propagate);
                    let resolved: Option<Resolved> = match st[b].last_residue {
                        _ if Some(f) == final_f => Some(resolve_on_prediction(pred, bres, l, f)),
                        _ if sigma_rate.is_some() => {
                            let r = self.resolve_ml(
                                &st[b],
                                f,
                                bres,
                                t,
                                pred,
                                pred_rate,
                                sigma_rate.unwrap_or(1.0),
                            )?;
                            match r {
                                None => rec.status = SlotStatus::First,
                                Some((_, _, fo, SlotStatus::Failed, margin)) => {
                                    rec.status = SlotStatus::Failed;
                                    rec.paired_with = Some(fo);
                                    rec.margin = margin;
                                }
                                _ => {}
                            }
                            r.filter(|x| x.3 != SlotStatus::Failed)
                        }
                        Some((fo, _, _)) if fo == f || Some(fo) == final_f => {
                            Some(resolve_on_prediction(pred, bres, l, fo))
                        }
                        Some((fo, bo, _)) => {
                            let r = self.resolvers.pair(fo, f)?;
                            let res = r.resolve(&Observation {
                                residues_m: &[bo, bres],
                                sigmas_m: None,
                                prior: Some(Prior {
                                    range_m: st[b].d_last,
                                    sigma_m: p
                                        .noise
                                        .range
                                        .sigma_m(st[b].d_last, self.schedule.half_wavelength_m(fo))
                                        .max(1e-3),
                                }),
                            })?;
                            let status = SlotStatus::from_resolver(res.status);
                            if matches!(status, SlotStatus::Failed) || res.n_len < 2 {
                                rec.status = SlotStatus::Failed;
                                rec.paired_with = Some(fo);
                                rec.margin = res.margin;
                                None
                            } else {
                                let n2 = res.n[1];
                                Some((n2 as f64 * l + bres, n2, fo, status, res.margin))
                            }
                        }
                        None => {
                            rec.status = SlotStatus::First;
                            None
                        }
                    };
                    if let Some((range, n, fo, status, margin)) = resolved {
                        rec.range_m = Some(range);
                        rec.n = Some(n);
                        rec.paired_with = Some(fo);
                        rec.status = status;
                        rec.margin = margin;
                        st[b].cycle_range = Some((range / calib[b].0, t));
                        // A held epoch outputs the prediction, flagged; it claims no n.
                        if status != SlotStatus::Held {
                            rec.resolution_error = rec.n_true != Some(n);
                            out.pair_resolutions[fo][f] += 1;
                            if rec.resolution_error {
                                out.pair_errors[fo][f] += 1;
                            }
                            st[b].d_last = range;
                            st[b].t_last = t;
                            st[b].resolved_once = true;
                            st[b].last_wrong = rec.resolution_error;
                        }
                    }
                    st[b].last_residue = Some((f, bres, t));
                    st[b].residues[f] = Some((bres, t));
                }
                (Some(_), _) => rec.status = SlotStatus::Dropout,
                _ => rec.status = SlotStatus::Miss,
            }
            out.status_counts[rec.status.index()] += 1;
            out.slots += 1;
            sink.slot(&rec);

            // 4. End of a cycle.
            if b + 1 == nb {
                out.cycles += 1;
                if switch_cycle.is_none() && final_f.is_some() {
                    let all = st.iter().take(nb).all(|s| s.resolved_once);
                    let dmax = st.iter().take(nb).map(|s| s.d_last).fold(0.0, f64::max);
                    if all && dmax < self.schedule.switch_range_m() {
                        let true_max = st.iter().take(nb).map(|s| s.true_range).fold(0.0, f64::max);
                        switch_cycle = Some(cycle + 1);
                        out.switch = Some(SwitchEvent {
                            cycle: cycle + 1,
                            t_s: t,
                            altitude_m: state.position_m.x(),
                            true_max_range_m: true_max,
                            early: st.iter().take(nb).any(|s| s.last_wrong),
                        });
                    }
                }
                if p.processing.estimate {
                    let crec =
                        self.estimate(&st, cycle, t, f, &mut last_velocity, &mut last_normal)?;
                    sink.cycle(&crec);
                }
            }
        }
        Ok(out)
    }

    /// The predicted range of beam `b` at time `t` and the predicted slant-range rate:
    /// D_last propagated by dD_b/dt = (n·V)/(−n·u_b) (SPEC A.4 (c)) when propagation is on
    /// and a velocity estimate exists; otherwise D_last and rate 0.
    #[inline]
    fn predict(
        &self,
        s: &BeamState,
        b: usize,
        t: f64,
        velocity: Option<InstrumentVector>,
        normal: InstrumentVector,
        propagate: bool,
    ) -> (f64, f64) {
        match velocity {
            Some(v) if propagate && s.resolved_once => {
                let c = -normal.dot(self.params.beams.u(b));
                if c > 0.0 {
                    let rate = normal.dot(v) / c;
                    (s.d_last + rate * (t - s.t_last), rate)
                } else {
                    (s.d_last, 0.0)
                }
            }
            _ => (s.d_last, 0.0),
        }
    }

    /// `ml` (SPEC A.4 (c)): resolve the slot's residue `bres` (frequency `f`) jointly with
    /// the beam's latest residues on the other rotation frequencies, carried to `t` by the
    /// predicted slant-range rate, and the prior D_pred. Returns (range, n of f, most
    /// recent older frequency, status, margin), or `None` when no older residue exists.
    #[allow(clippy::too_many_arguments)]
    fn resolve_ml(
        &self,
        s: &BeamState,
        f: usize,
        bres: f64,
        t: f64,
        pred: f64,
        rate: f64,
        sigma_rate: f64,
    ) -> Result<Option<Resolved>, SimError> {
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
        let s_last = if s.resolved_once {
            noise.sigma_m(s.d_last.max(1.0), self.schedule.half_wavelength_m(f))
        } else {
            // The range expected at the start altitude: a rough guess.
            0.1 * s.d_last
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
        Ok(Some((res.range_m, res.n[0], fo, status, res.margin)))
    }

    /// The cycle's estimates (SPEC A.5, A.6) and the truth at its epoch `t`.
    fn estimate(
        &self,
        st: &[BeamState; MAX_BEAMS],
        cycle: u64,
        t: f64,
        f: usize,
        last_velocity: &mut Option<InstrumentVector>,
        last_normal: &mut InstrumentVector,
    ) -> Result<CycleRecord, SimError> {
        let p = &self.params;
        let beams = &p.beams;
        let nb = beams.len();
        let rates: Vec<Option<f64>> = st.iter().take(nb).map(|s| s.cycle_rate).collect();
        let vel = solve_velocity(beams, &rates).ok();
        if let Some(v) = &vel {
            *last_velocity = Some(v.velocity_mps);
        }
        let mut normal = *last_normal;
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
            *last_normal = s.normal;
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

/// ⌊v⌋ exactly for every v (branch-free for |v| < 2⁵¹: [`crate::fastmath::floor_exact`]).
#[inline]
pub(crate) fn floor_fast(v: f64) -> f64 {
    crate::fastmath::floor_exact(v)
}

/// The nearest integer (halves away from zero, as `f64::round`), for |v| < 2⁵³.
#[inline]
pub(crate) fn round_fast(v: f64) -> i64 {
    let r = floor_fast(v.abs() + 0.5);
    (if v < 0.0 { -r } else { r }) as i64
}

/// x mod L in [0, L) with a precomputed 1/L (the same residue as [`wrap`] to rounding).
#[inline]
pub(crate) fn wrap_fast(x: f64, l: f64, inv_l: f64) -> f64 {
    let b = x - floor_fast(x * inv_l) * l;
    if b < 0.0 {
        b + l
    } else if b >= l {
        b - l
    } else {
        b
    }
}

/// Resolve a residue against a predicted range: n = max(0, round((D_pred − B)/L)).
/// Status `Fixed` when the prediction lies inside the first interval (the residue is the
/// range itself, D_pred < L), `Prior` otherwise.
#[inline]
fn resolve_on_prediction(
    pred: f64,
    b: f64,
    l: f64,
    fo: usize,
) -> (f64, i64, usize, SlotStatus, f64) {
    let n = round_fast((pred - b) / l).max(0);
    let status = if n == 0 && pred < l {
        SlotStatus::Fixed
    } else {
        SlotStatus::Prior
    };
    let margin = 0.5 - ((pred - b) / l - n as f64).abs();
    (n as f64 * l + b, n, fo, status, margin)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::{AmbiguityError, Resolution, MAX_FREQS as RES_MAX};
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
            return Err(SimError::param(
                "processing.resolver",
                "the oracle is seed-only",
            ));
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
                return Err(SimError::param("processing.resolver", "seed only"));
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

    fn paper(noise: NoiseParams, pattern: PatternParams) -> DescentParams {
        DescentParams {
            beams: BeamSet::default(),
            schedule: ScheduleParams::seed_printed(),
            trajectory: TrajectoryParams::default(),
            terrain: Terrain::Plane(Plane::level()),
            pattern,
            noise,
            processing: ProcessingParams::default(),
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
