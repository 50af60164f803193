//! What a descent reports: one record per slot and per cycle, to a [`DescentSink`].

use crate::ambiguity::Status;
use crate::schedule::MAX_FREQS;
use crate::surface::SurfaceEstimate;
use radnav_core::InstrumentVector;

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
    pub(super) fn from_resolver(s: Status) -> Self {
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
