//! A simulated pass (SPEC B.5): the object moving along a straight track across the
//! three receive beams, sampled at f_s through the echo model of [`crate::echo`].
//!
//! Antenna frame: e_x, e_y the picture-plane axes (OX, OY of SPEC B.1), e_r the radio
//! axis. The object is at r(t) = (X0 + l·t, Y0 + m·t, D + V_D·t); beam i's axis points at
//! its centre (c_ix, c_iy) of the picture plane at slant range D, i.e. along
//! (c_ix, c_iy, D). θ_i(t) is the exact angle between r(t) and that axis and θ_0(t) the
//! angle from e_r (for a transmit pattern). With V_D = 0 the picture-plane track is
//! exactly straight and uniform; the detection contours at one threshold are then cones
//! about the beam axes, which meet the plane z = D in near-circles of radius
//! R = D·tan θ_R (g(θ_R) = threshold level / A), equal to first order in the offsets/D.
//!
//! The noise-free crossing times (the truth) are found on the continuous noise-free
//! signal: bracketed on the sample grid and refined by bisection to 1e-12 s, at the
//! threshold fraction × the largest noise-free peak over the three channels (the peak
//! refined by golden-section search).

use rand::Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use crate::echo::{angle_between, stream_rng, EchoModel, Stream};
use crate::geometry::{BeamOffsets, Channel, CrossingTimes};
use crate::scenario::Scenario;
use crate::signal_error::{invalid, SignalError};

const CHANNELS: [Channel; 3] = [Channel::One, Channel::Two, Channel::Three];

/// A straight pass across the beams with its echo model and sampling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StraightPass {
    /// Beam offsets (a, b).
    pub offsets: BeamOffsets,
    /// Slant range D at t = 0, m.
    pub slant_range_m: f64,
    /// Radial velocity V_D, m/s.
    pub radial_velocity_mps: f64,
    /// (l, m), m/s.
    pub velocity_mps: [f64; 2],
    /// (X0, Y0) at t = 0, m.
    pub point_m: [f64; 2],
    /// First sample time, s.
    pub t_start_s: f64,
    /// Number of samples per channel.
    pub samples: usize,
    /// Sampling interval h = 1/f_s, s.
    pub dt_s: f64,
    /// The echo model.
    pub echo: EchoModel,
}

/// The truth of a simulated pass (written as `truth.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Truth {
    /// Beam offset a, m.
    pub a_m: f64,
    /// Beam offset b, m.
    pub b_m: f64,
    /// Picture-plane velocity l, m/s.
    pub l_mps: f64,
    /// Picture-plane velocity m, m/s.
    pub m_mps: f64,
    /// Track point X0 at t = 0, m.
    pub x0_m: f64,
    /// Track point Y0 at t = 0, m.
    pub y0_m: f64,
    /// V_f = √(l² + m²), m/s.
    pub v_f_mps: f64,
    /// μ = atan2(m, l), degrees.
    pub mu_deg: f64,
    /// Slant range D at t = 0, m.
    pub slant_range_m: f64,
    /// Radial velocity V_D, m/s.
    pub radial_velocity_mps: f64,
    /// Measured slant range (D plus noise), m.
    pub measured_slant_range_m: f64,
    /// Measured radial velocity (V_D plus noise), m/s.
    pub measured_radial_velocity_mps: f64,
    /// SNR = A/σ.
    pub snr: f64,
    /// Noise σ per quadrature component.
    pub noise_sigma: f64,
    /// Sampling rate, Hz.
    pub sample_rate_hz: f64,
    /// Threshold fraction of the largest peak.
    pub threshold: f64,
    /// The largest noise-free peak over the channels, signal units.
    pub peak: f64,
    /// The beam radius at the threshold, R = D·tan θ_R, m.
    pub r_m: f64,
    /// Noise-free crossing times t_A … t_F, s.
    pub times_s: [f64; 6],
    /// Noise-free durations t_AB, t_CD, t_EF, s.
    pub durations_s: [f64; 3],
}

/// A simulated pass: samples and truth.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedPass {
    /// First sample time, s.
    pub t0_s: f64,
    /// Sampling interval, s.
    pub dt_s: f64,
    /// Envelope samples of channels 1, 2, 3.
    pub channels: [Vec<f64>; 3],
    /// The truth.
    pub truth: Truth,
}

impl StraightPass {
    /// The pass of a scenario.
    pub fn from_scenario(s: &Scenario) -> Result<Self, SignalError> {
        s.validate()?;
        let dt_s = 1.0 / s.signal.sample_rate_hz;
        let samples = ((s.pass.t_end_s - s.pass.t_start_s) / dt_s).floor() as usize + 1;
        Ok(Self {
            offsets: s.offsets()?,
            slant_range_m: s.pass.slant_range_m,
            radial_velocity_mps: s.pass.radial_velocity_mps,
            velocity_mps: [s.pass.l_mps, s.pass.m_mps],
            point_m: [s.pass.x0_m, s.pass.y0_m],
            t_start_s: s.pass.t_start_s,
            samples,
            dt_s,
            echo: s.echo_model()?,
        })
    }

    /// Object position (X, Y, Z) in the antenna frame at `t_s`, m.
    pub fn position_m(&self, t_s: f64) -> [f64; 3] {
        [
            self.point_m[0] + self.velocity_mps[0] * t_s,
            self.point_m[1] + self.velocity_mps[1] * t_s,
            self.slant_range_m + self.radial_velocity_mps * t_s,
        ]
    }

    /// Beam `ch`'s axis (c_x, c_y, D) (not normalised).
    pub fn beam_axis(&self, ch: Channel) -> [f64; 3] {
        let c = self.offsets.centre(ch);
        [c.x, c.y, self.slant_range_m]
    }

    /// Noise-free amplitude of channel `ch` at `t_s`.
    pub fn noise_free(&self, ch: Channel, t_s: f64) -> f64 {
        let r = self.position_m(t_s);
        let th = angle_between(r, self.beam_axis(ch));
        let th0 = angle_between(r, [0.0, 0.0, 1.0]);
        self.echo.noise_free(th, th0)
    }

    /// Sample time k, s.
    pub fn time_s(&self, k: usize) -> f64 {
        self.t_start_s + k as f64 * self.dt_s
    }

    /// The largest noise-free amplitude over the three channels in the window.
    pub fn peak(&self) -> f64 {
        let mut best = (0.0f64, Channel::One, 0usize);
        for ch in CHANNELS {
            for k in 0..self.samples {
                let v = self.noise_free(ch, self.time_s(k));
                if v > best.0 {
                    best = (v, ch, k);
                }
            }
        }
        // Golden-section refinement on [t_{k−1}, t_{k+1}].
        let (_, ch, k) = best;
        let t = self.time_s(k);
        let (mut lo, mut hi) = (t - self.dt_s, t + self.dt_s);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let a = hi - g * (hi - lo);
            let b = lo + g * (hi - lo);
            if self.noise_free(ch, a) > self.noise_free(ch, b) {
                hi = b;
            } else {
                lo = a;
            }
        }
        self.noise_free(ch, 0.5 * (lo + hi)).max(best.0)
    }

    /// Noise-free crossing times of the level `level` (signal units): for each channel
    /// the first rising and the last falling crossing in the window.
    pub fn noise_free_times(&self, level: f64) -> Result<[f64; 6], SignalError> {
        let mut out = [0.0; 6];
        for ch in CHANNELS {
            let f = |t: f64| self.noise_free(ch, t) - level;
            let mut entry = None;
            let mut exit = None;
            let mut prev = f(self.time_s(0));
            for k in 1..self.samples {
                let (t0, t1) = (self.time_s(k - 1), self.time_s(k));
                let cur = f(t1);
                if prev < 0.0 && cur >= 0.0 && entry.is_none() {
                    entry = Some(bisect(&f, t0, t1));
                }
                if prev >= 0.0 && cur < 0.0 {
                    exit = Some(bisect(&f, t0, t1));
                }
                prev = cur;
            }
            match (entry, exit) {
                (Some(a), Some(b)) => {
                    out[2 * ch.index()] = a;
                    out[2 * ch.index() + 1] = b;
                }
                _ => {
                    return Err(invalid(
                        "pass",
                        format!(
                            "channel {}: the noise-free pulse does not rise above and fall below the threshold inside the window",
                            ch.number()
                        ),
                    ))
                }
            }
        }
        Ok(out)
    }

    /// R = D·tan θ_R with g(θ_R) = `level`/A (even illumination; with a transmit pattern
    /// the contours are not circles and this is the receive-only figure).
    pub fn radius_at(&self, level: f64) -> f64 {
        let target = level / self.echo.amplitude;
        let g = |th: f64| self.echo.receive.amplitude(th) - target;
        // g decreases from 1 at 0 to its first null (Airy) or 0 (Gaussian) by 1.2·θ_3dB.
        let th = bisect(&g, 0.0, 1.2 * self.echo.receive.theta_3db_rad());
        self.slant_range_m * th.tan()
    }

    /// Simulate pass number `pass` of the run seeded `seed` at the threshold fraction
    /// `threshold` (for the truth's crossing times).
    pub fn simulate(
        &self,
        seed: u64,
        pass: u64,
        threshold: f64,
        sigma_range_m: f64,
        sigma_radial_velocity_mps: f64,
    ) -> Result<SimulatedPass, SignalError> {
        let mut channels: [Vec<f64>; 3] = Default::default();
        for (ch, stream) in
            CHANNELS
                .into_iter()
                .zip([Stream::Channel1, Stream::Channel2, Stream::Channel3])
        {
            let mut rng = stream_rng(seed, pass, stream);
            let v = &mut channels[ch.index()];
            v.reserve_exact(self.samples);
            for k in 0..self.samples {
                let s = self.noise_free(ch, self.time_s(k));
                v.push(self.echo.envelope(s, &mut rng));
            }
        }
        let peak = self.peak();
        let level = threshold * peak;
        let times_s = self.noise_free_times(level)?;
        let ct = CrossingTimes::new(times_s)?;
        let mut rng = stream_rng(seed, pass, Stream::RangeDoppler);
        let nr: f64 = rng.sample(StandardNormal);
        let nv: f64 = rng.sample(StandardNormal);
        let [l, m] = self.velocity_mps;
        let truth = Truth {
            a_m: self.offsets.a_m(),
            b_m: self.offsets.b_m(),
            l_mps: l,
            m_mps: m,
            x0_m: self.point_m[0],
            y0_m: self.point_m[1],
            v_f_mps: l.hypot(m),
            mu_deg: m.atan2(l).to_degrees(),
            slant_range_m: self.slant_range_m,
            radial_velocity_mps: self.radial_velocity_mps,
            measured_slant_range_m: self.slant_range_m + sigma_range_m * nr,
            measured_radial_velocity_mps: self.radial_velocity_mps + sigma_radial_velocity_mps * nv,
            snr: self.echo.snr(),
            noise_sigma: self.echo.noise_sigma,
            sample_rate_hz: 1.0 / self.dt_s,
            threshold,
            peak,
            r_m: self.radius_at(level),
            times_s,
            durations_s: CHANNELS.map(|c| ct.duration_s(c)),
        };
        Ok(SimulatedPass {
            t0_s: self.t_start_s,
            dt_s: self.dt_s,
            channels,
            truth,
        })
    }
}

/// Simulate pass `pass` of scenario `s` with `seed`.
pub fn simulate_scenario(s: &Scenario, seed: u64, pass: u64) -> Result<SimulatedPass, SignalError> {
    StraightPass::from_scenario(s)?.simulate(
        seed,
        pass,
        s.processing.threshold,
        s.pass.sigma_range_m,
        s.pass.sigma_radial_velocity_mps,
    )
}

/// A root of `f` in [lo, hi] by bisection (f(lo), f(hi) of opposite sign or zero), to
/// 1e-12 relative of the bracket or 200 halvings.
fn bisect(f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let flo = f(lo);
    let neg_lo = flo < 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if (f(mid) < 0.0) == neg_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{crossing_times, Beams, PlaneVector, Track};

    #[test]
    fn noise_free_times_match_the_circle_forward_model() {
        // Independent check: B.1's circles of radius R = D·tan θ_R with the straight track
        // give the same times to the small-angle order (offsets/D)².
        let s = Scenario::preset("paper").unwrap();
        let p = StraightPass::from_scenario(&s).unwrap();
        let level = s.processing.threshold * p.peak();
        let t = p.noise_free_times(level).unwrap();
        let r = p.radius_at(level);
        let beams = Beams::new(p.offsets, r).unwrap();
        let track = Track::through(
            PlaneVector::new(p.point_m[0], p.point_m[1]),
            0.0,
            PlaneVector::new(p.velocity_mps[0], p.velocity_mps[1]),
        )
        .unwrap();
        let want = crossing_times(&beams, &track).unwrap().to_array();
        let dur = t[1] - t[0];
        for k in 0..6 {
            assert!(
                (t[k] - want[k]).abs() < 1e-3 * dur,
                "{k}: {} vs {}",
                t[k],
                want[k]
            );
        }
    }

    #[test]
    fn simulation_is_deterministic_per_seed() {
        let s = Scenario::preset("paper").unwrap();
        let a = simulate_scenario(&s, 5, 0).unwrap();
        let b = simulate_scenario(&s, 5, 0).unwrap();
        let c = simulate_scenario(&s, 6, 0).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.channels[0], c.channels[0]);
        assert_eq!(a.truth.times_s, c.truth.times_s);
    }
}
