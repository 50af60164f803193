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
//! A pass from a real orbit ([`OrbitPass`], SPEC B.5 with [`crate::orbit`]) replaces the
//! straight r(t) by the SGP4 motion seen in the antenna frame, the radio axis pointed at
//! one point of the pass; everything else (beams, echo model, sampling, truth crossing
//! times) is the same code. Its truth reports the instantaneous (l, m, D, V_D) at the
//! pointing time and the measured cost of the straight-line approximation
//! ([`StraightLineError`]).
//!
//! The noise-free crossing times (the truth) are found on the continuous noise-free
//! signal: bracketed on the sample grid and refined by bisection to 1e-12 s, at the
//! threshold fraction × the largest noise-free peak over the three channels (the peak
//! refined by golden-section search).

use rand::Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use crate::echo::{angle_between, stream_rng, EchoModel, TransitStream};
use crate::geometry::{BeamOffsets, Channel, CrossingTimes};
use crate::orbit::{look_angles, OrbitTrack};
use crate::scenario::Scenario;
use crate::signal_error::{failed, invalid, SignalError};
use crate::solve::closed_form;
use crate::Param;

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
    /// For a pass from a real orbit: where it came from and what the straight-line
    /// approximation costs (absent for a straight pass). The fields above are then the
    /// true instantaneous quantities at the pointing time (t = 0) and the crossing times
    /// of the true, curved motion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orbit: Option<OrbitTruth>,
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
        noise_free_at(self, ch, self.position_m(t_s))
    }

    /// Sample time k, s.
    pub fn time_s(&self, k: usize) -> f64 {
        self.t_start_s + k as f64 * self.dt_s
    }

    /// The largest noise-free amplitude over the three channels in the window.
    pub fn peak(&self) -> f64 {
        peak(self)
    }

    /// Noise-free crossing times of the level `level` (signal units): for each channel
    /// the first rising and the last falling crossing in the window.
    pub fn noise_free_times(&self, level: f64) -> Result<[f64; 6], SignalError> {
        noise_free_times(self, level)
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
        simulate(
            self,
            seed,
            pass,
            threshold,
            sigma_range_m,
            sigma_radial_velocity_mps,
        )
    }
}

/// What the echo simulation needs of a pass: the object's antenna-frame position over
/// time, and (from [`Geometry::base`]) the beams, slant range D, echo model and sampling.
trait Geometry {
    /// Antenna-frame position (X, Y, Z) at `t_s` (NaN where it cannot be computed).
    fn position(&self, t_s: f64) -> [f64; 3];
    /// The position at sample `k` (may be cached).
    fn position_at_sample(&self, k: usize) -> [f64; 3] {
        self.position(self.base().time_s(k))
    }
    /// Beams, D, echo model, sampling, and the straight-track truth values.
    fn base(&self) -> &StraightPass;
}

impl Geometry for StraightPass {
    fn position(&self, t_s: f64) -> [f64; 3] {
        self.position_m(t_s)
    }
    fn base(&self) -> &StraightPass {
        self
    }
}

/// A(θ_i, θ_0) of channel `ch` for the object at antenna-frame position `r` (SPEC B.5).
fn noise_free_at(b: &StraightPass, ch: Channel, r: [f64; 3]) -> f64 {
    let th = angle_between(r, b.beam_axis(ch));
    let th0 = angle_between(r, [0.0, 0.0, 1.0]);
    b.echo.noise_free(th, th0)
}

fn nf(g: &impl Geometry, ch: Channel, t_s: f64) -> f64 {
    noise_free_at(g.base(), ch, g.position(t_s))
}

/// The largest noise-free amplitude over the three channels in the window (sample grid,
/// then golden-section refinement).
fn peak(g: &impl Geometry) -> f64 {
    let b = g.base();
    let mut best = (0.0f64, Channel::One, 0usize);
    for k in 0..b.samples {
        let r = g.position_at_sample(k);
        for ch in CHANNELS {
            let v = noise_free_at(b, ch, r);
            if v > best.0 {
                best = (v, ch, k);
            }
        }
    }
    // Golden-section refinement on [t_{k−1}, t_{k+1}].
    let (_, ch, k) = best;
    let t = b.time_s(k);
    let tm = golden_section_max(|x| nf(g, ch, x), t - b.dt_s, t + b.dt_s);
    nf(g, ch, tm).max(best.0)
}

/// The maximiser of a unimodal `f` on [lo, hi] by 80 golden-section steps (the bracket
/// shrinks by 0.618 per step, far below f64 resolution), as the midpoint of the last bracket.
pub(crate) fn golden_section_max(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        let x = hi - gr * (hi - lo);
        let y = lo + gr * (hi - lo);
        if f(x) > f(y) {
            hi = y;
        } else {
            lo = x;
        }
    }
    0.5 * (lo + hi)
}

/// Noise-free crossing times of `level`: per channel the first rising and the last
/// falling crossing in the window, bracketed on the grid and bisected.
fn noise_free_times(g: &impl Geometry, level: f64) -> Result<[f64; 6], SignalError> {
    let b = g.base();
    let mut out = [0.0; 6];
    for ch in CHANNELS {
        let f = |t: f64| nf(g, ch, t) - level;
        let mut entry = None;
        let mut exit = None;
        let mut prev = noise_free_at(b, ch, g.position_at_sample(0)) - level;
        for k in 1..b.samples {
            let (t0, t1) = (b.time_s(k - 1), b.time_s(k));
            let cur = noise_free_at(b, ch, g.position_at_sample(k)) - level;
            if prev < 0.0 && cur >= 0.0 && entry.is_none() {
                entry = Some(bisect(&f, t0, t1));
            }
            if prev >= 0.0 && cur < 0.0 {
                exit = Some(bisect(&f, t0, t1));
            }
            prev = cur;
        }
        match (entry, exit) {
            (Some(a), Some(e)) => {
                out[2 * ch.index()] = a;
                out[2 * ch.index() + 1] = e;
            }
            _ => {
                return Err(failed(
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

fn simulate(
    g: &impl Geometry,
    seed: u64,
    pass: u64,
    threshold: f64,
    sigma_range_m: f64,
    sigma_radial_velocity_mps: f64,
) -> Result<SimulatedPass, SignalError> {
    let b = g.base();
    let mut channels: [Vec<f64>; 3] = Default::default();
    let mut rngs = [
        TransitStream::Channel1,
        TransitStream::Channel2,
        TransitStream::Channel3,
    ]
    .map(|stream| stream_rng(seed, pass, stream));
    for v in channels.iter_mut() {
        v.reserve_exact(b.samples);
    }
    // One position per sample for the three channels; each channel draws from its own
    // stream in sample order (the same numbers as channel-by-channel).
    for k in 0..b.samples {
        let r = g.position_at_sample(k);
        for ch in CHANNELS {
            let s = noise_free_at(b, ch, r);
            if !s.is_finite() {
                return Err(failed(
                    "pass",
                    format!("no position at t = {} s (sample {k})", b.time_s(k)),
                ));
            }
            let i = ch.index();
            channels[i].push(b.echo.envelope(s, &mut rngs[i]));
        }
    }
    let peak = peak(g);
    let level = threshold * peak;
    let times_s = noise_free_times(g, level)?;
    let ct = CrossingTimes::new(times_s)?;
    let mut rng = stream_rng(seed, pass, TransitStream::RangeDoppler);
    let nr: f64 = rng.sample(StandardNormal);
    let nv: f64 = rng.sample(StandardNormal);
    let [l, m] = b.velocity_mps;
    let truth = Truth {
        a_m: b.offsets.a_m(),
        b_m: b.offsets.b_m(),
        l_mps: l,
        m_mps: m,
        x0_m: b.point_m[0],
        y0_m: b.point_m[1],
        v_f_mps: l.hypot(m),
        mu_deg: m.atan2(l).to_degrees(),
        slant_range_m: b.slant_range_m,
        radial_velocity_mps: b.radial_velocity_mps,
        measured_slant_range_m: b.slant_range_m + sigma_range_m * nr,
        measured_radial_velocity_mps: b.radial_velocity_mps + sigma_radial_velocity_mps * nv,
        snr: b.echo.snr(),
        noise_sigma: b.echo.noise_sigma,
        sample_rate_hz: 1.0 / b.dt_s,
        threshold,
        peak,
        r_m: b.radius_at(level),
        times_s,
        durations_s: CHANNELS.map(|c| ct.duration_s(c)),
        orbit: None,
    };
    Ok(SimulatedPass {
        t0_s: b.t_start_s,
        dt_s: b.dt_s,
        channels,
        truth,
    })
}

/// The site of an orbit pass (truth.json).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SiteTruth {
    /// WGS84 latitude, degrees.
    pub latitude_deg: f64,
    /// Longitude, degrees east.
    pub longitude_deg: f64,
    /// Height above the ellipsoid, m.
    pub height_m: f64,
}

/// The pass found over the site (minutes after the element set's epoch).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PassTruth {
    /// Rise, min.
    pub rise_min: f64,
    /// Set, min.
    pub set_min: f64,
    /// Culmination (the greatest elevation of the pass, which `min_peak_elevation_deg`
    /// is compared with), min.
    pub culmination_min: f64,
    /// Elevation at the culmination, degrees.
    pub culmination_elevation_deg: f64,
    /// Closest approach (least range), min.
    pub closest_min: f64,
    /// Elevation at the closest approach, degrees.
    pub closest_elevation_deg: f64,
    /// Range at the closest approach, m.
    pub closest_range_m: f64,
}

/// What the straight-line approximation costs on this pass, measured (SPEC B.4).
///
/// The straight pass compared with is the tangent one: the orbit's antenna-frame motion
/// expanded to first order at the pointing time (same D, V_D, l, m, X0, Y0, beams, echo
/// and sampling), with its own noise-free crossing times at the same threshold fraction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StraightLineError {
    /// SPEC B.4's E_t = (Q/2 − tan(Q/2))/tan(Q/2) at Q = θ_3dB, for comparison.
    pub e_t_spec_b4: f64,
    /// Noise-free crossing times of the tangent straight pass, s.
    pub straight_times_s: [f64; 6],
    /// Orbit minus straight crossing times, s.
    pub times_err_s: [f64; 6],
    /// Orbit durations over the straight durations, minus 1.
    pub duration_rel_err: [f64; 3],
    /// max |Δt| over the six times / mean straight duration.
    pub max_time_err_rel: f64,
    /// V_f of the closed form (SPEC B.2) on the orbit's noise-free times, m/s.
    pub solved_v_f_mps: f64,
    /// μ of the closed form on the orbit's noise-free times, degrees.
    pub solved_mu_deg: f64,
    /// solved V_f / true V_f − 1 on the orbit's noise-free times.
    pub v_f_rel_err: f64,
    /// solved μ − true μ on the orbit's noise-free times, degrees.
    pub mu_err_deg: f64,
    /// The same two on the straight pass's noise-free times: the floor of the circle
    /// model itself (cones meet the picture plane in near-circles), not curvature.
    pub straight_v_f_rel_err: f64,
    /// See `straight_v_f_rel_err`, degrees.
    pub straight_mu_err_deg: f64,
    /// Largest picture-plane distance between the orbit's and the straight pass's
    /// apparent positions D·(X/Z, Y/Z) over the crossings [min t, max t], m.
    pub track_deviation_m: f64,
    /// `track_deviation_m` over the apparent chord length over the crossings.
    pub track_deviation_rel: f64,
    /// Largest distance of the orbit's apparent track from its chord over the
    /// crossings (its bending alone), m.
    pub sagitta_m: f64,
    /// `sagitta_m` over the chord length.
    pub sagitta_rel: f64,
}

/// Where an orbit pass came from (truth.json `orbit`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrbitTruth {
    /// Object name.
    pub object: String,
    /// NORAD catalogue number.
    pub norad_id: u64,
    /// The element set, `file:line`.
    pub elements: String,
    /// Element-set epoch, UTC.
    pub epoch_utc: String,
    /// Pointing instant (t = 0), minutes after the epoch.
    pub pointing_min: f64,
    /// Pointing instant, UTC.
    pub pointing_utc: String,
    /// UT1 − UTC used for the Earth's rotation angle, s.
    pub ut1_minus_utc_s: f64,
    /// The site.
    pub site: SiteTruth,
    /// Radio-axis azimuth, degrees from north toward east.
    pub axis_azimuth_deg: f64,
    /// Radio-axis elevation, degrees.
    pub axis_elevation_deg: f64,
    /// Object azimuth at t = 0, degrees.
    pub object_azimuth_deg: f64,
    /// Object elevation at t = 0, degrees.
    pub object_elevation_deg: f64,
    /// Object range at t = 0, m.
    pub range_m: f64,
    /// Object ENU position at t = 0, m.
    pub enu_position_m: [f64; 3],
    /// Object ENU velocity at t = 0, m/s.
    pub enu_velocity_mps: [f64; 3],
    /// Picture-plane point (X0, Y0) requested at t = 0, m.
    pub offset_x_m: f64,
    /// See `offset_x_m`.
    pub offset_y_m: f64,
    /// The pass searched for (absent when pointing at a given time).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pass: Option<PassTruth>,
    /// The straight-line approximation's cost.
    pub straight_line: StraightLineError,
}

/// A pass from a real orbit: the SGP4 motion in the antenna frame through the echo model.
#[derive(Debug, Clone)]
pub struct OrbitPass {
    /// The orbit, site and pointing.
    pub track: OrbitTrack,
    /// The tangent straight pass at t = 0 (first-order expansion; also holds the beams,
    /// echo model and sampling used for the orbit).
    pub tangent: StraightPass,
    /// The requested picture-plane point at t = 0.
    pub offset_m: [f64; 2],
    grid: Vec<[f64; 3]>,
}

impl Geometry for OrbitPass {
    fn position(&self, t_s: f64) -> [f64; 3] {
        self.position_m(t_s)
    }
    fn position_at_sample(&self, k: usize) -> [f64; 3] {
        self.grid.get(k).copied().unwrap_or([f64::NAN; 3])
    }
    fn base(&self) -> &StraightPass {
        &self.tangent
    }
}

/// The tangent (first-order) straight track of `track` at t = 0 in the antenna frame:
/// ((X0, Y0), (l, m), D, V_D) = ((X, Y), (Ẋ, Ẏ), Z, Ż) at the pointing time.
pub fn tangent_track(track: &OrbitTrack) -> Result<([f64; 2], [f64; 2], f64, f64), SignalError> {
    let a = track.antenna(0.0)?;
    let [x, y, z] = a.position_m;
    let [vx, vy, vz] = a.velocity_mps;
    Ok(([x, y], [vx, vy], z, vz))
}

impl OrbitPass {
    /// The pass of `track` seen through `offsets`/`echo`, sampled at `dt_s` from
    /// `t_start_s` to `t_end_s` (s after the pointing instant).
    pub fn new(
        track: OrbitTrack,
        offset_m: [f64; 2],
        offsets: BeamOffsets,
        echo: EchoModel,
        t_start_s: f64,
        t_end_s: f64,
        dt_s: f64,
    ) -> Result<Self, SignalError> {
        let (point_m, velocity_mps, d, vd) = tangent_track(&track)?;
        let samples = ((t_end_s - t_start_s) / dt_s).floor() as usize + 1;
        let tangent = StraightPass {
            offsets,
            slant_range_m: d,
            radial_velocity_mps: vd,
            velocity_mps,
            point_m,
            t_start_s,
            samples,
            dt_s,
            echo,
        };
        let mut grid = Vec::with_capacity(samples);
        for k in 0..samples {
            let t = tangent.time_s(k);
            let a = track.antenna(t).map_err(|e| {
                failed("orbit", format!("at t = {t} s from the pointing time: {e}"))
            })?;
            grid.push(a.position_m);
        }
        Ok(Self {
            track,
            tangent,
            offset_m,
            grid,
        })
    }

    /// The orbit pass of scenario `s` (which must have an `[orbit]` section).
    pub fn from_scenario(s: &Scenario) -> Result<Self, SignalError> {
        s.validate()?;
        let o = s
            .orbit
            .as_ref()
            .ok_or_else(|| invalid(Param::Orbit, "the scenario has no [orbit] section"))?;
        let track = o.track()?;
        Self::new(
            track,
            [o.section.offset_x_m, o.section.offset_y_m],
            s.offsets()?,
            s.echo_model()?,
            s.pass.t_start_s,
            s.pass.t_end_s,
            1.0 / s.signal.sample_rate_hz,
        )
    }

    /// Antenna-frame position at `t_s` after the pointing instant (NaN if SGP4 fails).
    pub fn position_m(&self, t_s: f64) -> [f64; 3] {
        self.track
            .antenna(t_s)
            .map(|a| a.position_m)
            .unwrap_or([f64::NAN; 3])
    }

    /// Noise-free amplitude of channel `ch` at `t_s`.
    pub fn noise_free(&self, ch: Channel, t_s: f64) -> f64 {
        nf(self, ch, t_s)
    }

    /// The largest noise-free amplitude over the channels in the window.
    pub fn peak(&self) -> f64 {
        peak(self)
    }

    /// Noise-free crossing times of `level` on the orbit's motion.
    pub fn noise_free_times(&self, level: f64) -> Result<[f64; 6], SignalError> {
        noise_free_times(self, level)
    }

    /// Apparent picture-plane position D·(X/Z, Y/Z) at `t_s` (where the beams' cones are
    /// met in the plane at D).
    fn apparent(&self, r: [f64; 3]) -> [f64; 2] {
        let d = self.tangent.slant_range_m;
        [d * r[0] / r[2], d * r[1] / r[2]]
    }

    /// Measure the straight-line approximation's cost at threshold fraction `threshold`,
    /// given the orbit's noise-free times `orbit_times_s` and true (l, m).
    pub fn straight_line_error(
        &self,
        threshold: f64,
        orbit_times_s: [f64; 6],
    ) -> Result<StraightLineError, SignalError> {
        let st = &self.tangent;
        let straight_times_s = st.noise_free_times(threshold * st.peak())?;
        let mut times_err_s = [0.0; 6];
        for k in 0..6 {
            times_err_s[k] = orbit_times_s[k] - straight_times_s[k];
        }
        let dur = |t: &[f64; 6], c: usize| t[2 * c + 1] - t[2 * c];
        let duration_rel_err =
            [0, 1, 2].map(|c| dur(&orbit_times_s, c) / dur(&straight_times_s, c) - 1.0);
        let mean_dur = (0..3).map(|c| dur(&straight_times_s, c)).sum::<f64>() / 3.0;
        let max_time_err_rel = times_err_s.iter().fold(0.0f64, |a, e| a.max(e.abs())) / mean_dur;
        let [l, m] = st.velocity_mps;
        let (v_true, mu_true) = (l.hypot(m), m.atan2(l).to_degrees());
        let wrap = |d: f64| (d + 180.0).rem_euclid(360.0) - 180.0;
        let solve = |t: [f64; 6]| -> Result<(f64, f64), SignalError> {
            let c = closed_form(st.offsets, CrossingTimes::new(t)?, 0.0, 0.0)?;
            Ok((c.v_f_mps(), c.mu_rad().to_degrees()))
        };
        let (v_o, mu_o) = solve(orbit_times_s)?;
        let (v_s, mu_s) = solve(straight_times_s)?;
        // Apparent tracks over the crossings.
        let t0 = orbit_times_s.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        let t1 = orbit_times_s
            .iter()
            .fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let n = 400;
        let pts: Vec<([f64; 2], [f64; 2])> = (0..=n)
            .map(|i| {
                let t = t0 + (t1 - t0) * i as f64 / n as f64;
                (
                    self.apparent(self.position_m(t)),
                    self.apparent(st.position_m(t)),
                )
            })
            .collect();
        let dist = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        let track_deviation_m = pts.iter().fold(0.0f64, |a, (o, s)| a.max(dist(*o, *s)));
        let (a, b) = (pts[0].0, pts[n].0);
        let chord = dist(a, b);
        let sagitta_m = pts.iter().fold(0.0f64, |acc, (o, _)| {
            let cross = (b[0] - a[0]) * (o[1] - a[1]) - (b[1] - a[1]) * (o[0] - a[0]);
            acc.max(cross.abs() / chord)
        });
        if !(track_deviation_m.is_finite() && sagitta_m.is_finite() && chord > 0.0) {
            return Err(failed(
                "orbit",
                "the apparent track is not finite over the crossings",
            ));
        }
        let q = st.echo.receive.theta_3db_rad();
        let tq = (0.5 * q).tan();
        Ok(StraightLineError {
            e_t_spec_b4: (0.5 * q - tq) / tq,
            straight_times_s,
            times_err_s,
            duration_rel_err,
            max_time_err_rel,
            solved_v_f_mps: v_o,
            solved_mu_deg: mu_o,
            v_f_rel_err: v_o / v_true - 1.0,
            mu_err_deg: wrap(mu_o - mu_true),
            straight_v_f_rel_err: v_s / v_true - 1.0,
            straight_mu_err_deg: wrap(mu_s - mu_true),
            track_deviation_m,
            track_deviation_rel: track_deviation_m / chord,
            sagitta_m,
            sagitta_rel: sagitta_m / chord,
        })
    }

    /// Simulate pass `pass` of the run seeded `seed` (as [`StraightPass::simulate`]),
    /// with the orbit's truth.
    pub fn simulate(
        &self,
        seed: u64,
        pass: u64,
        threshold: f64,
        sigma_range_m: f64,
        sigma_radial_velocity_mps: f64,
    ) -> Result<SimulatedPass, SignalError> {
        let mut p = simulate(
            self,
            seed,
            pass,
            threshold,
            sigma_range_m,
            sigma_radial_velocity_mps,
        )?;
        let tr = &self.track;
        let set = tr.set();
        let s0 = tr.enu(0.0)?;
        let (oaz, oel, range) = look_angles(s0.position_m);
        let (az, el) = tr.station().axis_rad();
        let site = tr.site();
        p.truth.orbit = Some(OrbitTruth {
            object: set.name(),
            norad_id: set.norad_id(),
            elements: set.source.clone(),
            epoch_utc: set.epoch_utc(),
            pointing_min: tr.pointing_min,
            pointing_utc: set.utc_at(tr.pointing_min).unwrap_or_default(),
            ut1_minus_utc_s: set.ut1_minus_utc_s(),
            site: SiteTruth {
                latitude_deg: site.latitude_deg,
                longitude_deg: site.longitude_deg,
                height_m: site.height_m,
            },
            axis_azimuth_deg: az.to_degrees().rem_euclid(360.0),
            axis_elevation_deg: el.to_degrees(),
            object_azimuth_deg: oaz,
            object_elevation_deg: oel,
            range_m: range,
            enu_position_m: s0.position_m,
            enu_velocity_mps: s0.velocity_mps,
            offset_x_m: self.offset_m[0],
            offset_y_m: self.offset_m[1],
            pass: tr.pass.map(|w| PassTruth {
                rise_min: w.rise_min,
                set_min: w.set_min,
                culmination_min: w.culmination_min,
                culmination_elevation_deg: w.culmination_elevation_deg,
                closest_min: w.closest_min,
                closest_elevation_deg: w.closest_elevation_deg,
                closest_range_m: w.closest_range_m,
            }),
            straight_line: self.straight_line_error(threshold, p.truth.times_s)?,
        });
        Ok(p)
    }
}

/// The pass a scenario describes: a straight track, or a real orbit over a site.
#[derive(Debug, Clone)]
pub enum ScenarioPass {
    /// SPEC B.1's straight picture-plane track.
    Straight(StraightPass),
    /// A TLE/OMM orbit over a site.
    Orbit(Box<OrbitPass>),
}

impl ScenarioPass {
    /// The pass of scenario `s`: an orbit if it has an `[orbit]` section.
    pub fn from_scenario(s: &Scenario) -> Result<Self, SignalError> {
        if s.orbit.is_some() {
            Ok(Self::Orbit(Box::new(OrbitPass::from_scenario(s)?)))
        } else {
            Ok(Self::Straight(StraightPass::from_scenario(s)?))
        }
    }

    /// Simulate (see [`StraightPass::simulate`], [`OrbitPass::simulate`]).
    pub fn simulate(
        &self,
        seed: u64,
        pass: u64,
        threshold: f64,
        sigma_range_m: f64,
        sigma_radial_velocity_mps: f64,
    ) -> Result<SimulatedPass, SignalError> {
        match self {
            Self::Straight(p) => p.simulate(
                seed,
                pass,
                threshold,
                sigma_range_m,
                sigma_radial_velocity_mps,
            ),
            Self::Orbit(p) => p.simulate(
                seed,
                pass,
                threshold,
                sigma_range_m,
                sigma_radial_velocity_mps,
            ),
        }
    }
}

/// Simulate pass `pass` of scenario `s` with `seed` (a straight track or an orbit).
pub fn simulate_scenario(s: &Scenario, seed: u64, pass: u64) -> Result<SimulatedPass, SignalError> {
    ScenarioPass::from_scenario(s)?.simulate(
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
        let s = Scenario::paper();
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
        let s = Scenario::paper();
        let a = simulate_scenario(&s, 5, 0).unwrap();
        let b = simulate_scenario(&s, 5, 0).unwrap();
        let c = simulate_scenario(&s, 6, 0).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.channels[0], c.channels[0]);
        assert_eq!(a.truth.times_s, c.truth.times_s);
    }
}

#[cfg(test)]
mod orbit_tests {
    use super::*;

    fn iss(theta_deg: f64) -> Scenario {
        let mut s = Scenario::iss().unwrap();
        let k = theta_deg / s.beams.theta_3db_deg;
        s.beams.theta_3db_deg = theta_deg;
        s.beams.a_m *= k;
        s.beams.b_m *= k;
        s.pass.t_start_s *= k;
        s.pass.t_end_s *= k;
        s
    }

    #[test]
    fn orbit_pass_truth_is_the_tangent_at_the_pointing_time() {
        let s = Scenario::iss().unwrap();
        let p = OrbitPass::from_scenario(&s).unwrap();
        // The scenario's derived straight track is the pass's tangent.
        assert_eq!(p.tangent.velocity_mps, [s.pass.l_mps, s.pass.m_mps]);
        assert_eq!(p.tangent.slant_range_m, s.pass.slant_range_m);
        // At t = 0 orbit and tangent coincide; 1 s later they differ by the curvature
        // (~½·a·t², a few m) but not by more than ~10 m.
        let (a, b) = (p.position_m(0.0), p.tangent.position_m(0.0));
        assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-6));
        let (a, b) = (p.position_m(1.0), p.tangent.position_m(1.0));
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        assert!(d > 0.5 && d < 10.0, "{d}");
        // The requested offset (0, 300 m) is where the object is at t = 0.
        assert!(p.tangent.point_m[0].abs() < 1e-6 && (p.tangent.point_m[1] - 300.0).abs() < 1e-6);
        let sim = simulate_scenario(&s, 1, 0).unwrap();
        let o = sim.truth.orbit.as_ref().unwrap();
        assert!(o.object_elevation_deg > 50.0 && o.pass.is_some());
        assert_eq!(
            sim.truth.times_s,
            p.noise_free_times(s.processing.threshold * p.peak())
                .unwrap()
        );
        // Deterministic per seed, and the same pass through ScenarioPass.
        assert_eq!(
            sim,
            ScenarioPass::from_scenario(&s)
                .unwrap()
                .simulate(1, 0, 0.5, 15.0, 0.5)
                .unwrap()
        );
    }

    #[test]
    fn straight_line_error_is_real_and_of_the_order_of_e_t() {
        let mut rows = Vec::new();
        for q in [1.0, 2.0] {
            let s = iss(q);
            let p = OrbitPass::from_scenario(&s).unwrap();
            let th = s.processing.threshold;
            let times = p.noise_free_times(th * p.peak()).unwrap();
            let e = p.straight_line_error(th, times).unwrap();
            eprintln!("Q = {q} deg: {e:?}");
            rows.push(e);
        }
        for e in &rows {
            let et = e.e_t_spec_b4.abs();
            // Measured, not assumed: the curved pass's crossing times differ from the
            // tangent track's by ~1e-4 of a duration, within a factor 10 of B.4's E_t.
            assert!(
                e.max_time_err_rel > et / 10.0 && e.max_time_err_rel < 10.0 * et,
                "{e:?}"
            );
            assert!(
                e.sagitta_rel > et / 10.0 && e.sagitta_rel < 10.0 * et,
                "{e:?}"
            );
            // V_f from the noise-free curved times is off by more than the circle model's
            // own floor on the straight times.
            assert!(e.v_f_rel_err.abs() > e.straight_v_f_rel_err.abs(), "{e:?}");
            assert!(e.v_f_rel_err.abs() < 2e-3, "{e:?}");
        }
        // A wider beam: a longer crossing bends more.
        assert!(rows[1].sagitta_rel > 1.5 * rows[0].sagitta_rel);
        assert!(rows[1].e_t_spec_b4 < 3.9 * rows[0].e_t_spec_b4);
    }
}
