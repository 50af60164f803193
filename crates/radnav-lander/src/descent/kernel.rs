//! The descent kernel (SPEC A.2, A.3, A.4): the slot sequence, the per-beam resolution
//! state and the stages of a slot, generic over a lane width W (W descents in lock
//! step; W = 1 is the scalar path), shared by the descent engine ([`super::Descent::run`],
//! W = 1, with estimation and sinks) and the trial's lane kernel (`crate::trial`, with
//! counters), so that one copy of each exists:
//! - sequence — [`fly`]: per cycle each lane's frequency (the rotation's until the lane's
//!   switch to f4), the slots of the cycle's beams in order, after a complete cycle the
//!   switch test ([`Tracks`]) and the path's end of cycle; a path supplies its slot as a
//!   [`SlotBody`];
//! - state — [`Tracks`]: per beam and lane the latest frequency and residue, D_last,
//!   whether it has resolved and whether its latest range was wrong; every update of
//!   them is one of its methods (one lane, selected lanes, every lane);
//! - decision — [`resolve_lanes`]: per lane the [`Pairing`] from the beam's latest
//!   frequency, the path's [`Decider`] (the engine's resolvers, the trial's tables), the
//!   integer against the true one, then the state; the trial's branch-free common cases
//!   (every lane on the same pair, every lane on f4) decide across the lanes and update
//!   the same [`Tracks`];
//! - truth — [`BeamDirections`]: each beam's pattern directions for a run (ω drawn per
//!   beam and run) and, over a plane, [`PlaneBeam`]: the pattern-mean range factor f̄ and
//!   the mean direction q̄ of the directions that return, so that a slot's range is h·f̄
//!   (h the height above the plane) and its range rate −(V, q̄);
//! - measurement — [`measure`]: range D and noise σ·ξ → residue B = (D + σξ) mod L and
//!   (D + σξ − B)/L, whose nearest integer is the true n; W lanes at once;
//! - pairing — [`pairing`]: the slot's frequency and the beam's latest residue → which
//!   resolution applies ([`Pairing`]).
//!
//! Bit-identity of the engine and the trial rests on these stages: the seed method's
//! D_last test meets exact ties in real arithmetic (D_last is the older residue's own
//! resolved range), decided by the rounding of the f64 evaluation, so the truth and the
//! residues must be the same f64 operations in the same order everywhere. The sequence
//! and the state are shared code; the trial's tests compare every lane's integers with
//! the engine's slot by slot (`fast_path_slots_match_the_engine`) at widths 1 and 4.

// Lane loops index several `[_; W]` arrays by the lane: the shape LLVM vectorises.
#![allow(clippy::needless_range_loop)]

use super::params::DescentParams;
use super::MAX_BEAMS;
use crate::fastmath::wrap_fast;
use crate::pattern::{five_directions, PatternParams};
use crate::sim_error::SimError;
use crate::trajectory::{Attitude, GroundVector};
use radnav_core::rng::{Stream, StreamId};
use radnav_core::InstrumentVector;

/// The range expected at start altitude `h0_m` over level ground along the beam axis
/// `u`, h0/(−u_x): a beam's D_last before its first resolution (SPEC A.4 (a)).
#[inline]
pub(crate) fn start_range_m(h0_m: f64, u: InstrumentVector) -> f64 {
    h0_m / (-u.x()).max(1e-6)
}

/// The pattern directions of every beam for one run, in the instrument and the ground
/// frame (the attitude is constant over a descent).
#[derive(Debug, Clone)]
pub(crate) struct BeamDirections {
    /// Per beam: the directions q_k in the instrument frame.
    pub(crate) instrument: [[InstrumentVector; 5]; MAX_BEAMS],
    /// Per beam: the same directions in the ground frame.
    pub(crate) ground: [[GroundVector; 5]; MAX_BEAMS],
    /// Directions per beam: 1 (the axis) or 5 (the five-direction model).
    pub(crate) n_dirs: usize,
    /// The ω drawn per beam (five-direction model; empty for the axis model).
    pub(crate) omega_rad: Vec<f64>,
}

impl BeamDirections {
    /// The directions of run `run` of seed `seed`: ω drawn per beam, in beam order, from
    /// the run's beam-pattern stream.
    pub(crate) fn draw(
        p: &DescentParams,
        att: &Attitude,
        seed: u64,
        run: u64,
    ) -> Result<Self, SimError> {
        let nb = p.beams.len();
        let mut omega_rng = Stream::new(seed, run, StreamId::BEAM_PATTERN);
        let mut d = Self {
            instrument: [[InstrumentVector::zero(); 5]; MAX_BEAMS],
            ground: [[GroundVector::zero(); 5]; MAX_BEAMS],
            n_dirs: 1,
            omega_rad: Vec::new(),
        };
        match p.pattern {
            PatternParams::Axis => {
                for b in 0..nb {
                    d.instrument[b][0] = p.beams.u(b);
                }
            }
            PatternParams::FiveDirection { vectors, .. } => {
                for b in 0..nb {
                    let w = p.pattern.draw_omega(&mut omega_rng).unwrap_or(0.0);
                    d.omega_rad.push(w);
                    d.instrument[b] = five_directions(p.beams.u(b), w, vectors)?;
                }
                d.n_dirs = 5;
            }
        }
        for b in 0..nb {
            for k in 0..d.n_dirs {
                d.ground[b][k] = att.to_ground(d.instrument[b][k]);
            }
        }
        Ok(d)
    }

    /// The index of the beam axis among the directions (the last in both models).
    pub(crate) fn axis(&self) -> usize {
        self.n_dirs - 1
    }

    /// Beam `b` over a plane of unit normal `n` (see [`PlaneBeam`]); `None` when no
    /// direction returns.
    pub(crate) fn plane(&self, b: usize, n: GroundVector) -> Option<PlaneBeam> {
        let (mut fsum, mut qsum, mut hits, mut f_axis) =
            (0.0, InstrumentVector::zero(), 0usize, f64::NAN);
        for k in 0..self.n_dirs {
            let c = n.dot(self.ground[b][k]);
            if c < 0.0 {
                fsum += -1.0 / c;
                qsum = qsum + self.instrument[b][k];
                hits += 1;
                if k == self.axis() {
                    f_axis = -1.0 / c;
                }
            }
        }
        (hits > 0).then(|| {
            let inv = 1.0 / hits as f64;
            PlaneBeam {
                f_mean: fsum * inv,
                f_axis,
                qbar: qsum * inv,
                all_return: hits == self.n_dirs,
            }
        })
    }
}

/// A beam over a plane: for direction q the range is (n·p)·(−1/(n·q)) when n·q < 0, so
/// the pattern mean of the directions that return is h·f̄ (h = n·p the height above the
/// plane) and the mean range rate −(V, q̄), constant factors over a run.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlaneBeam {
    /// f̄ = Σ_k (−1/(n·q_k)) / K over the K directions that return, in this order.
    pub(crate) f_mean: f64,
    /// −1/(n·u) of the axis (NaN when the axis does not return).
    pub(crate) f_axis: f64,
    /// q̄, the mean of the directions that return (instrument frame).
    pub(crate) qbar: InstrumentVector,
    /// Every direction returns.
    pub(crate) all_return: bool,
}

impl PlaneBeam {
    /// The slot's truth at height `h` above the plane and instrument-frame velocity
    /// `v_i`: (pattern-mean range, its rate, the axis range); all `None` at or below the
    /// plane.
    #[inline]
    pub(crate) fn truth(
        &self,
        h: f64,
        v_i: InstrumentVector,
    ) -> (Option<f64>, Option<f64>, Option<f64>) {
        if h > 0.0 {
            (
                Some(plane_range(h, self.f_mean)),
                Some(-v_i.dot(self.qbar)),
                self.f_axis.is_finite().then_some(h * self.f_axis),
            )
        } else {
            (None, None, None)
        }
    }
}

/// The pattern-mean range h·f̄ of a beam at height `h` over a plane.
#[inline(always)]
pub(crate) fn plane_range(h: f64, f_mean: f64) -> f64 {
    h * f_mean
}

/// The measurement of W lanes on one half-wavelength `l` (1/L = `inv_l`): from the true
/// range D, the noise σ and the normal draw ξ, the residue B = (D + σξ) mod L in [0, L)
/// and (D + σξ − B)/L (the true integer n is its nearest integer). The same residue as
/// [`wrap_fast`] bit for bit: ⌊x/L⌋ by the rounding trick with `wrap_fast`'s corrections
/// as selects (branch-free: the lanes' loop vectorises); a lane with |x/L| ≥ 2⁵¹ or NaN
/// is recomputed by `wrap_fast` itself.
#[inline(always)]
pub(crate) fn measure<const W: usize>(
    d: &[f64; W],
    sigma: &[f64; W],
    xi: &[f64; W],
    l: f64,
    inv_l: f64,
) -> ([f64; W], [f64; W]) {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    const TWO_51: f64 = 2_251_799_813_685_248.0;
    let mut bres = [0.0; W];
    let mut ntf = [0.0; W];
    let mut off = false;
    for w in 0..W {
        let noisy = d[w] + sigma[w] * xi[w];
        let v = noisy * inv_l;
        let r = (v + MAGIC) - MAGIC;
        let fl = r - if r > v { 1.0 } else { 0.0 };
        off |= v.is_nan() | (v.abs() >= TWO_51);
        let b = noisy - fl * l;
        // b < 0 and b ≥ L exclude each other for L > 0; NaN keeps b
        let (lo, hi) = (b < 0.0, b >= l);
        let bh = if hi { b - l } else { b };
        let b = if lo { b + l } else { bh };
        bres[w] = b;
        ntf[w] = (noisy - b) * inv_l;
    }
    if off {
        for w in 0..W {
            let noisy = d[w] + sigma[w] * xi[w];
            let b = wrap_fast(noisy, l, inv_l);
            bres[w] = b;
            ntf[w] = (noisy - b) * inv_l;
        }
    }
    (bres, ntf)
}

/// How a slot's residue is resolved (SPEC A.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Pairing {
    /// The beam's first residue: nothing to pair with (status `First`).
    First,
    /// On the predicted range, n = max(0, round((D_pred − B)/L)): on the final frequency
    /// (f4), and after a residue on the same frequency or on f4. `with` is the frequency
    /// the resolution is counted against (f itself on f4, else the older one).
    Prediction {
        /// The paired frequency.
        with: usize,
    },
    /// The pair resolver on (older residue, this one), prior D_last.
    Pair {
        /// The older residue's frequency.
        older: usize,
    },
    /// `ml`: jointly with the beam's latest residue on every other rotation frequency.
    Joint,
}

/// The pairing of a slot on frequency `f` whose beam's latest residue was on `older`
/// (`None` before its first), with final frequency `final_f` and the `ml` resolver when
/// `joint`.
#[inline(always)]
pub(crate) fn pairing(
    f: usize,
    older: Option<usize>,
    final_f: Option<usize>,
    joint: bool,
) -> Pairing {
    if Some(f) == final_f {
        return Pairing::Prediction { with: f };
    }
    if joint {
        return Pairing::Joint;
    }
    match older {
        Some(fo) if fo == f || Some(fo) == final_f => Pairing::Prediction { with: fo },
        Some(fo) => Pairing::Pair { older: fo },
        None => Pairing::First,
    }
}

/// "No frequency yet": a beam's latest frequency before its first residue.
pub(crate) const NONE: usize = usize::MAX;

/// "The lanes differ": a per-lane frequency summarised over the lanes.
pub(crate) const MIXED: usize = usize::MAX - 1;

/// The lanes' common value of `v`, or [`MIXED`] when they differ.
#[inline(always)]
pub(crate) fn common<const W: usize>(v: &[usize; W]) -> usize {
    let mut one = true;
    for w in 1..W {
        one &= v[w] == v[0];
    }
    if one {
        v[0]
    } else {
        MIXED
    }
}

/// The resolution state of every beam of W descents, lanes innermost (W = 1 for the
/// engine): what a slot's pairing reads and its resolution writes (SPEC A.4), and what
/// the switch test reads (SPEC A.2). Every path updates it through these methods only.
#[derive(Debug, Clone)]
pub(crate) struct Tracks<const W: usize> {
    /// The frequency of the beam's latest residue ([`NONE`] before its first).
    pub(crate) last_f: [[usize; W]; MAX_BEAMS],
    /// Per beam: the lanes' common `last_f`, or [`MIXED`] (kept by [`Self::sync`] and
    /// [`Self::residues_on`]).
    pub(crate) last_f_all: [usize; MAX_BEAMS],
    /// The beam's latest residue B.
    pub(crate) last_b: [[f64; W]; MAX_BEAMS],
    /// D_last: the beam's latest resolved range; before its first, the start range.
    pub(crate) d_last: [[f64; W]; MAX_BEAMS],
    /// Whether the beam has resolved a range.
    pub(crate) resolved_once: [[bool; W]; MAX_BEAMS],
    /// Whether the beam's latest resolved range had a wrong integer.
    pub(crate) last_wrong: [[bool; W]; MAX_BEAMS],
}

impl<const W: usize> Tracks<W> {
    /// Every beam before its first slot, D_last = `d_last0` per beam
    /// ([`start_range_m`]).
    pub(crate) fn new(d_last0: &[f64; MAX_BEAMS]) -> Self {
        Self {
            last_f: [[NONE; W]; MAX_BEAMS],
            last_f_all: [NONE; MAX_BEAMS],
            last_b: [[0.0; W]; MAX_BEAMS],
            d_last: std::array::from_fn(|b| [d_last0[b]; W]),
            resolved_once: [[false; W]; MAX_BEAMS],
            last_wrong: [[false; W]; MAX_BEAMS],
        }
    }

    /// The [`Pairing`] of lane `w`'s slot on frequency `f` of beam `b`.
    #[inline(always)]
    pub(crate) fn pairing(
        &self,
        b: usize,
        w: usize,
        f: usize,
        final_f: Option<usize>,
        joint: bool,
    ) -> Pairing {
        let fo = self.last_f[b][w];
        pairing(f, (fo != NONE).then_some(fo), final_f, joint)
    }

    /// The pairing shared by every lane of a slot of beam `b` on frequency `f_all` (the
    /// lanes' common frequency, [`common`]): `None` when the frequencies or the older
    /// ones differ across the lanes.
    #[inline(always)]
    pub(crate) fn common_pairing(
        &self,
        b: usize,
        f_all: usize,
        final_f: Option<usize>,
    ) -> Option<Pairing> {
        let fo = self.last_f_all[b];
        (f_all != MIXED && fo != MIXED)
            .then(|| pairing(f_all, (fo != NONE).then_some(fo), final_f, false))
    }

    /// Lane `w` of beam `b` resolved `range`, its integer wrong or not: the new D_last.
    #[inline(always)]
    pub(crate) fn resolved(&mut self, b: usize, w: usize, range: f64, wrong: bool) {
        self.d_last[b][w] = range;
        self.resolved_once[b][w] = true;
        self.last_wrong[b][w] = wrong;
    }

    /// Every lane of beam `b` resolved its right integer, the ranges `range`.
    #[inline(always)]
    pub(crate) fn resolved_right(&mut self, b: usize, range: &[f64; W]) {
        self.d_last[b] = *range;
        self.resolved_once[b] = [true; W];
        self.last_wrong[b] = [false; W];
    }

    /// The lanes `res` of beam `b` resolved `range`, wrong or not (`wrong`); the other
    /// lanes keep their state (selects: the loop vectorises).
    #[inline(always)]
    pub(crate) fn resolved_lanes(
        &mut self,
        b: usize,
        res: &[bool; W],
        range: &[f64; W],
        wrong: &[bool; W],
    ) {
        for w in 0..W {
            let r = res[w];
            self.d_last[b][w] = if r { range[w] } else { self.d_last[b][w] };
            self.resolved_once[b][w] |= r;
            self.last_wrong[b][w] = if r { wrong[w] } else { self.last_wrong[b][w] };
        }
    }

    /// Lane `w` of beam `b` measured residue `bres` on frequency `f`; the lanes' common
    /// frequency is left to [`Self::sync`].
    #[inline(always)]
    pub(crate) fn residue(&mut self, b: usize, w: usize, f: usize, bres: f64) {
        self.last_f[b][w] = f;
        self.last_b[b][w] = bres;
    }

    /// Every lane of beam `b` measured its residue `bres` on frequency `f`.
    #[inline(always)]
    pub(crate) fn residues_on(&mut self, b: usize, f: usize, bres: &[f64; W]) {
        self.last_f[b] = [f; W];
        self.last_f_all[b] = f;
        self.last_b[b] = *bres;
    }

    /// Recompute beam `b`'s common frequency after per-lane [`Self::residue`]s.
    #[inline(always)]
    pub(crate) fn sync(&mut self, b: usize) {
        self.last_f_all[b] = common(&self.last_f[b]);
    }

    /// The switch test after cycle `cycle` (SPEC A.2), per lane not yet switched: every
    /// one of the `nb` beams resolved once and the largest D_last (a fold from 0 in the
    /// beams' order) below `switch_range_m` switches to f4 from the next cycle, early
    /// when a latest range had a wrong integer.
    #[inline(always)]
    fn switch_test(&self, nb: usize, switch_range_m: f64, cycle: u64, sw: &mut Switches<W>) {
        // the lanes side by side, beams outer: the loops vectorise
        let mut all = [true; W];
        let mut dmax = [0.0f64; W];
        for b in 0..nb.min(MAX_BEAMS) {
            for w in 0..W {
                all[w] &= self.resolved_once[b][w];
                dmax[w] = dmax[w].max(self.d_last[b][w]);
            }
        }
        // the lanes that switch now, decided once (the rare switch then lane by lane)
        let mut due = [false; W];
        let mut any = false;
        for w in 0..W {
            due[w] = (sw.cycle[w] == u64::MAX) & all[w] & (dmax[w] < switch_range_m);
            any |= due[w];
        }
        if any {
            self.switch_lanes(nb, cycle, &due, sw);
        }
    }

    /// The lanes `due` switch to f4 from cycle `cycle + 1`, early when a latest range of
    /// one of the `nb` beams had a wrong integer.
    #[inline(never)]
    fn switch_lanes(&self, nb: usize, cycle: u64, due: &[bool; W], sw: &mut Switches<W>) {
        for w in 0..W {
            if due[w] {
                sw.cycle[w] = cycle + 1;
                sw.early[w] = (0..nb.min(MAX_BEAMS)).any(|b| self.last_wrong[b][w]);
            }
        }
    }
}

/// What fixes a descent's slot sequence (SPEC A.2): slot k is beam k mod `nb` of cycle
/// k / `nb`, on rotation frequency cycle mod `n_rot` until the lane's switch to
/// `final_f`, `n_slots` slots in all.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sequence {
    /// Beams (≥ 1).
    pub(crate) nb: usize,
    /// Rotation frequencies (≥ 1).
    pub(crate) n_rot: usize,
    /// Slots of the descent.
    pub(crate) n_slots: u64,
    /// The final frequency (f4), if any.
    pub(crate) final_f: Option<usize>,
    /// The switch range, m.
    pub(crate) switch_range_m: f64,
}

/// One slot of W lanes: its index, cycle, beam and each lane's frequency.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Slot<const W: usize> {
    /// Slot index k.
    pub(crate) k: u64,
    /// Cycle k / nb.
    pub(crate) cycle: u64,
    /// Beam k mod nb.
    pub(crate) beam: usize,
    /// Per lane: the cycle's frequency (the rotation's, or f4 after the lane's switch).
    pub(crate) freq: [usize; W],
    /// The lanes' common frequency, or [`MIXED`].
    pub(crate) freq_all: usize,
}

/// Per lane: the cycle from which it is on f4 (`u64::MAX`: not switched) and whether
/// the switch came early (SPEC A.2).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Switches<const W: usize> {
    /// The first cycle on f4.
    pub(crate) cycle: [u64; W],
    /// A latest range had a wrong integer at the switch.
    pub(crate) early: [bool; W],
}

/// What a path does with the slots of [`fly`]: the measurement and resolution of a
/// slot (through [`Tracks`], e.g. by [`resolve_lanes`]) and the end of a cycle.
pub(crate) trait SlotBody<const W: usize> {
    /// The path's error.
    type Error;
    /// Measure and resolve slot `s`.
    fn slot(&mut self, s: &Slot<W>, tracks: &mut Tracks<W>) -> Result<(), Self::Error>;
    /// After the last slot `last` of a complete cycle and its switch test (`sw`).
    fn cycle_end(
        &mut self,
        last: &Slot<W>,
        sw: &Switches<W>,
        tracks: &Tracks<W>,
    ) -> Result<(), Self::Error>;
}

/// Fly W descents in lock step (SPEC A.2): per cycle each lane's frequency, the slots
/// of its beams in order ([`SlotBody::slot`]), and after a complete cycle the switch
/// test (with a final frequency) and [`SlotBody::cycle_end`]. Returns the switches.
#[inline(always)]
pub(crate) fn fly<const W: usize, S: SlotBody<W>>(
    seq: &Sequence,
    tracks: &mut Tracks<W>,
    body: &mut S,
) -> Result<Switches<W>, S::Error> {
    let ff = seq.final_f.unwrap_or(NONE);
    let mut sw = Switches {
        cycle: [u64::MAX; W],
        early: [false; W],
    };
    let (mut k, mut cycle, mut rot) = (0u64, 0u64, 0usize);
    // some lane still to switch (switches are never undone: once every lane is on f4
    // the test has nothing to do)
    let mut pending = seq.final_f.is_some();
    while k < seq.n_slots {
        let mut freq = [0usize; W];
        for w in 0..W {
            freq[w] = if seq.final_f.is_some() && cycle >= sw.cycle[w] {
                ff
            } else {
                rot
            };
        }
        let mut s = Slot {
            k,
            cycle,
            beam: 0,
            freq,
            freq_all: common(&freq),
        };
        let mut beams_done = 0usize;
        for b in 0..seq.nb {
            if k >= seq.n_slots {
                break;
            }
            beams_done += 1;
            s.k = k;
            s.beam = b;
            body.slot(&s, tracks)?;
            k += 1;
        }
        if beams_done == seq.nb {
            if pending {
                tracks.switch_test(seq.nb, seq.switch_range_m, cycle, &mut sw);
                pending = sw.cycle.contains(&u64::MAX);
            }
            body.cycle_end(&s, &sw, tracks)?;
        }
        cycle += 1;
        rot = if rot + 1 == seq.n_rot { 0 } else { rot + 1 };
    }
    Ok(sw)
}

/// One lane's slot as a [`Decider`] sees it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LaneSlot {
    /// The lane.
    pub(crate) lane: usize,
    /// The slot's frequency.
    pub(crate) f: usize,
    /// The slot's residue.
    pub(crate) bres: f64,
    /// The beam's latest residue (meaningful when the pairing has an older one).
    pub(crate) b_old: f64,
    /// The beam's D_last.
    pub(crate) d_last: f64,
    /// Whether the beam has resolved a range.
    pub(crate) resolved_once: bool,
}

/// A resolved slot: range n·L + B (or the resolver's range), the integer n of the
/// slot's frequency, the frequency it is counted against, whether it is held (output,
/// flagged, but claiming no n: D_last stays), and what the path keeps besides.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Decided<X> {
    /// The output range, m.
    pub(crate) range: f64,
    /// The integer of the slot's frequency.
    pub(crate) n: i64,
    /// The paired frequency.
    pub(crate) with: usize,
    /// Held: no new D_last.
    pub(crate) held: bool,
    /// The path's extra (the engine's status and margin, the trial's predicted P_fail).
    pub(crate) extra: X,
}

/// How a path resolves one lane's residue once its [`Pairing`] is known, and what it
/// records of the outcome.
pub(crate) trait Decider {
    /// Kept with a resolution ([`Decided::extra`]).
    type Extra;
    /// The path's error.
    type Error;
    /// Resolve lane `s` by `pairing`: `None` when it gives no range (first, failed).
    fn decide(
        &mut self,
        s: &LaneSlot,
        pairing: Pairing,
    ) -> Result<Option<Decided<Self::Extra>>, Self::Error>;
    /// Record lane `s`'s outcome `r` (its integer wrong or not), after [`Tracks`] has
    /// taken it.
    fn record(&mut self, s: &LaneSlot, r: Option<&Decided<Self::Extra>>, wrong: bool);
}

/// The resolution of a slot of beam `b`, lane by lane: each lane's pairing from its
/// frequency `f` and the beam's latest one, the decision by `d`, its integer against
/// `n_true`, then the beam's state: a range that is not held is the new D_last, and the
/// residue is the beam's latest.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn resolve_lanes<const W: usize, D: Decider>(
    tracks: &mut Tracks<W>,
    b: usize,
    f: &[usize; W],
    bres: &[f64; W],
    n_true: &[i64; W],
    final_f: Option<usize>,
    joint: bool,
    d: &mut D,
) -> Result<(), D::Error> {
    for w in 0..W {
        let s = LaneSlot {
            lane: w,
            f: f[w],
            bres: bres[w],
            b_old: tracks.last_b[b][w],
            d_last: tracks.d_last[b][w],
            resolved_once: tracks.resolved_once[b][w],
        };
        let r = d.decide(&s, tracks.pairing(b, w, f[w], final_f, joint))?;
        let wrong = r.as_ref().is_some_and(|r| r.n != n_true[w]);
        if let Some(r) = r.as_ref().filter(|r| !r.held) {
            tracks.resolved(b, w, r.range, wrong);
        }
        d.record(&s, r.as_ref(), wrong);
        tracks.residue(b, w, f[w], bres[w]);
    }
    tracks.sync(b);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fastmath::round_fast;

    /// The lanes' measurement equals `wrap_fast` and the engine's true integer, lane by
    /// lane, at every width, also for values off the rounding trick's range and NaN.
    #[test]
    fn measure_equals_wrap_fast() {
        let mut rng = Stream::new(3, 4, StreamId(90));
        for &l in &[2438.0, 1829.0, 1463.0, 150.0, 0.3] {
            for i in 0..20_000 {
                let scale = [1.0, 1e4, 1e12, 1e17][i % 4];
                let d: [f64; 4] = std::array::from_fn(|_| scale * rng.uniform());
                let s: [f64; 4] = std::array::from_fn(|_| 0.05 * d[0]);
                let mut xi: [f64; 4] = std::array::from_fn(|_| rng.normal());
                if i == 7 {
                    xi[2] = f64::NAN;
                }
                let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || a.is_nan() && b.is_nan();
                let il = 1.0 / l;
                let (b, n) = measure::<4>(&d, &s, &xi, l, il);
                for w in 0..4 {
                    let noisy = d[w] + s[w] * xi[w];
                    let want = wrap_fast(noisy, l, il);
                    assert!(same(b[w], want), "{noisy} {l}");
                    assert!(same(n[w], (noisy - want) * il), "{noisy} {l}");
                    let (b1, n1) = measure::<1>(&[d[w]], &[s[w]], &[xi[w]], l, il);
                    assert!(same(b1[0], want) && same(n1[0], n[w]), "{noisy} {l}");
                    assert_eq!(round_fast(n1[0]), round_fast(n[w]));
                }
            }
        }
    }

    /// The slot sequence: slot k is beam k mod N of cycle k / N, each lane on the
    /// rotation frequency cycle mod M until its switch (the cycle after the first
    /// complete cycle whose every beam resolved and whose largest D_last is below the
    /// switch range), then on f4; a cycle's end only after its last beam; a lane whose
    /// latest range was wrong at its switch switches early; switches are per lane.
    #[test]
    fn the_sequence_follows_the_schedule() {
        struct Rec {
            slots: Vec<(u64, u64, usize, [usize; 2])>,
            ends: Vec<u64>,
        }
        impl SlotBody<2> for Rec {
            type Error = ();
            fn slot(&mut self, s: &Slot<2>, tr: &mut Tracks<2>) -> Result<(), ()> {
                self.slots.push((s.k, s.cycle, s.beam, s.freq));
                // lane 0 below 600 m from cycle 2 on (beam 3 wrong in cycle 2), lane 1
                // from cycle 4 on, both resolving every slot
                for w in 0..2 {
                    let low = s.cycle >= [2, 4][w];
                    let wrong = w == 0 && s.cycle == 2 && s.beam == 3;
                    tr.resolved(s.beam, w, if low { 500.0 } else { 900.0 }, wrong);
                    tr.residue(s.beam, w, s.freq[w], 1.0);
                }
                tr.sync(s.beam);
                Ok(())
            }
            fn cycle_end(
                &mut self,
                last: &Slot<2>,
                _sw: &Switches<2>,
                _tr: &Tracks<2>,
            ) -> Result<(), ()> {
                assert_eq!(last.beam, 3);
                self.ends.push(last.cycle);
                Ok(())
            }
        }
        let seq = Sequence {
            nb: 4,
            n_rot: 3,
            n_slots: 30,
            final_f: Some(3),
            switch_range_m: 600.0,
        };
        let mut rec = Rec {
            slots: Vec::new(),
            ends: Vec::new(),
        };
        let mut tr = Tracks::<2>::new(&[7000.0; MAX_BEAMS]);
        let sw = fly(&seq, &mut tr, &mut rec).unwrap();
        assert_eq!(sw.cycle, [3, 5]);
        assert_eq!(sw.early, [true, false]);
        assert_eq!(rec.ends, (0..7).collect::<Vec<u64>>());
        assert_eq!(rec.slots.len(), 30);
        for (i, &(k, cycle, beam, freq)) in rec.slots.iter().enumerate() {
            assert_eq!((k, cycle, beam), (i as u64, k / 4, (k % 4) as usize));
            for w in 0..2 {
                let want = if cycle >= sw.cycle[w] {
                    3
                } else {
                    (cycle % 3) as usize
                };
                assert_eq!(freq[w], want, "slot {k} lane {w}");
            }
        }
        // without a final frequency nobody switches
        let mut rec = Rec {
            slots: Vec::new(),
            ends: Vec::new(),
        };
        let mut tr = Tracks::<2>::new(&[7000.0; MAX_BEAMS]);
        let no_f4 = Sequence {
            final_f: None,
            ..seq
        };
        let sw = fly(&no_f4, &mut tr, &mut rec).unwrap();
        assert_eq!(sw.cycle, [u64::MAX; 2]);
        assert!(rec.slots.iter().all(|s| s.3 == [(s.1 % 3) as usize; 2]));
    }

    /// The pairing table of SPEC A.4: f4 on the prediction, ml jointly, the same
    /// frequency or f4 before on the prediction, the first residue alone, else the pair.
    #[test]
    fn pairing_follows_the_spec() {
        use Pairing::*;
        let f4 = Some(3);
        assert_eq!(pairing(3, Some(1), f4, false), Prediction { with: 3 });
        assert_eq!(pairing(3, None, f4, true), Prediction { with: 3 });
        assert_eq!(pairing(0, Some(2), f4, true), Joint);
        assert_eq!(pairing(1, Some(1), f4, false), Prediction { with: 1 });
        assert_eq!(pairing(1, Some(3), f4, false), Prediction { with: 3 });
        assert_eq!(pairing(1, None, f4, false), First);
        assert_eq!(pairing(1, Some(0), f4, false), Pair { older: 0 });
        assert_eq!(pairing(1, Some(0), None, false), Pair { older: 0 });
    }
}
