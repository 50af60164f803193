//! The stages of a descent's slot (SPEC A.3, A.4), pure functions shared by the descent
//! engine ([`super::Descent::run`]) and the trial's lane kernel (`crate::trial`), so
//! that both compute a slot's truth, residue and pairing with the same code:
//! - truth — [`BeamDirections`]: each beam's pattern directions for a run (ω drawn per
//!   beam and run) and, over a plane, [`PlaneBeam`]: the pattern-mean range factor f̄ and
//!   the mean direction q̄ of the directions that return, so that a slot's range is h·f̄
//!   (h the height above the plane) and its range rate −(V, q̄);
//! - measurement — [`measure`]: range D and noise σ·ξ → residue B = (D + σξ) mod L and
//!   (D + σξ − B)/L, whose nearest integer is the true n; W lanes at once (W = 1 for the
//!   engine);
//! - pairing — [`pairing`]: the slot's frequency and the beam's latest residue → which
//!   resolution applies ([`Pairing`]).
//!
//! Bit-identity of the engine and the trial rests on these stages: the seed method's
//! D_last test meets exact ties in real arithmetic (D_last is the older residue's own
//! resolved range), decided by the rounding of the f64 evaluation, so the truth and the
//! residues must be the same f64 operations in the same order everywhere.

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
