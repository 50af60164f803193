//! The timing calibration (module docs, "Calibration"): the pulse fit and the parametric
//! bootstrap of each pass's crossing-time bias and covariance.

use radnav_core::rng::Stream;
use rand::Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use super::filter::{filter_channel_with, moving_average};
use super::{
    crossing_times_of, ChainConfig, FilterKind, FilteredChannel, MIN_CALIBRATION_REPLICAS,
};
use crate::signal_error::{failed, invalid, SignalError};
use crate::Param;

/// One channel's pulse model, the Gaussian A·exp(−(t − c)²/(2w²)) that a straight track
/// through a Gaussian beam gives in the small-angle limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PulseFit {
    /// Peak amplitude A, signal units.
    pub amplitude: f64,
    /// Peak time c, s.
    pub centre_s: f64,
    /// Width w (the pulse's standard deviation in time), s.
    pub width_s: f64,
}

impl PulseFit {
    /// The model at `t_s`.
    pub fn value(&self, t_s: f64) -> f64 {
        let u = (t_s - self.centre_s) / self.width_s;
        self.amplitude * (-0.5 * u * u).exp()
    }

    /// The rising and falling times of `level` (`None` when the peak is below it).
    pub fn crossings(&self, level: f64) -> Option<(f64, f64)> {
        if !(level > 0.0 && level < self.amplitude) {
            return None;
        }
        let half = self.width_s * (2.0 * (self.amplitude / level).ln()).sqrt();
        Some((self.centre_s - half, self.centre_s + half))
    }
}

/// Fit [`PulseFit`] to one channel's raw envelope: the samples where a 51-sample moving
/// average exceeds 0.35 of its maximum (the contiguous run around it) are corrected for
/// the Rician mean (E y² = s² + 2σ², so s ≈ √(y² − 2σ²)) and fitted by the weighted
/// log-quadratic least squares of Caruana and Guo (weights ŝ², the inverse variance of
/// ln y; three passes, each weighting by the previous fit).
pub fn fit_pulse(
    samples: &[f64],
    t0_s: f64,
    dt_s: f64,
    noise_sigma: f64,
) -> Result<PulseFit, SignalError> {
    const HALF: usize = 25;
    let n = samples.len();
    if n < 2 * HALF + 1 {
        return Err(failed(
            "pulse fit",
            format!("{n} samples: too few to fit a pulse"),
        ));
    }
    let avg = moving_average(samples, HALF);
    let (kmax, &amax) = avg
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| failed("pulse fit", "no samples"))?;
    let cut = 0.35 * amax;
    let mut lo = kmax;
    while lo > HALF && avg[lo - 1] > cut {
        lo -= 1;
    }
    let mut hi = kmax;
    while hi + 1 < n - HALF && avg[hi + 1] > cut {
        hi += 1;
    }
    if hi - lo < 10 {
        return Err(failed(
            "pulse fit",
            format!("only {} samples above 0.35 of the pulse's top", hi - lo + 1),
        ));
    }
    let s2 = 2.0 * noise_sigma * noise_sigma;
    let mid = t0_s + 0.5 * (lo + hi) as f64 * dt_s;
    let scale = 0.5 * (hi - lo) as f64 * dt_s;
    let pts: Vec<(f64, f64, f64)> = (lo..=hi)
        .map(|k| {
            let y = samples[k];
            let s = (y * y - s2).max(0.01 * y * y).sqrt().max(f64::MIN_POSITIVE);
            ((t0_s + k as f64 * dt_s - mid) / scale, s, s.ln())
        })
        .collect();
    let mut coef: Option<[f64; 3]> = None;
    for _ in 0..3 {
        let mut nm = [[0.0; 3]; 3];
        let mut rhs = [0.0; 3];
        for &(u, s, ln) in &pts {
            let w = match coef {
                None => s * s,
                Some(c) => (2.0 * (c[0] + c[1] * u + c[2] * u * u)).exp(),
            };
            let b = [1.0, u, u * u];
            for i in 0..3 {
                rhs[i] += w * b[i] * ln;
                for j in 0..3 {
                    nm[i][j] += w * b[i] * b[j];
                }
            }
        }
        coef = Some(
            radnav_core::linalg::solve_general(&nm, &rhs)
                .ok_or_else(|| failed("pulse fit", "singular normal equations"))?,
        );
    }
    let [a, b, c] = coef.unwrap_or([0.0; 3]);
    if c.is_nan() || c >= 0.0 {
        return Err(failed(
            "pulse fit",
            "the envelope has no top (no negative curvature)",
        ));
    }
    let centre_u = -b / (2.0 * c);
    let fit = PulseFit {
        amplitude: (a - b * b / (4.0 * c)).exp(),
        centre_s: mid + centre_u * scale,
        width_s: scale * (-1.0 / (2.0 * c)).sqrt(),
    };
    if !(fit.amplitude.is_finite() && fit.centre_s.is_finite() && fit.width_s > 0.0) {
        return Err(failed("pulse fit", format!("unusable fit {fit:?}")));
    }
    Ok(fit)
}

/// The error model of one pass's crossing times (module docs, "Calibration").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimingCalibration {
    /// The fitted pulse of each channel (the replicas' noise-free signal).
    pub pulses: [PulseFit; 3],
    /// Replicas processed.
    pub replicas: usize,
    /// Replicas in which a channel gave no pulse (left out).
    pub failed_replicas: usize,
    /// Mean crossing time of the replicas minus the fitted pulses' exact crossings at the
    /// same fraction of their largest peak, s: the processing's bias (filter lag and
    /// curvature, the threshold from a noise-raised peak, the trigger), removed from the
    /// reported times.
    pub bias_s: [f64; 6],
    /// Sample covariance of the replicas' six times, s² (the common term of the
    /// threshold level included).
    pub covariance_s2: [[f64; 6]; 6],
}

/// A 64-bit digest of the raw samples, so that each pass's replicas draw their own noise
/// (and the same data always give the same calibration).
fn digest(channels: [&[f64]; 3]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for ch in channels {
        for v in ch {
            h ^= v.to_bits();
            h = h.wrapping_mul(0x0000_0100_0000_01b3).rotate_left(17);
        }
    }
    h
}

/// The timing calibration of a pass (module docs, "Calibration").
pub fn calibrate(
    channels: [&[f64]; 3],
    t0_s: f64,
    dt_s: f64,
    noise_sigma: f64,
    kind: FilterKind,
    cfg: &ChainConfig,
) -> Result<TimingCalibration, SignalError> {
    let k_rep = cfg.calibration_replicas;
    if k_rep < MIN_CALIBRATION_REPLICAS {
        return Err(invalid(
            Param::CalibrationReplicas,
            format!("at least {MIN_CALIBRATION_REPLICAS}, got {k_rep}"),
        ));
    }
    let (pulses, exact) = fitted_pulses(channels, t0_s, dt_s, noise_sigma, cfg.threshold)?;
    let clean: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            (0..channels[i].len())
                .map(|k| pulses[i].value(t0_s + k as f64 * dt_s))
                .collect()
        })
        .collect();
    let mut rcfg = *cfg;
    rcfg.noise_sigma = Some(noise_sigma);
    let base = digest(channels);
    let mut sum = [0.0; 6];
    let mut all: Vec<[f64; 6]> = Vec::with_capacity(k_rep);
    let mut failed = 0;
    let mut known_sigma = None;
    for r in 0..k_rep {
        let key = base ^ (r as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let fc = filtered_replica(
            &clean,
            key,
            noise_sigma,
            kind,
            dt_s,
            &rcfg,
            &mut known_sigma,
        )?;
        match crossing_times_of(&fc, t0_s, dt_s, &rcfg) {
            Ok((_, t)) => {
                for k in 0..6 {
                    sum[k] += t[k] - exact[k];
                }
                all.push(t);
            }
            Err(SignalError::NoPulse { .. }) => failed += 1,
            Err(e) => return Err(e),
        }
    }
    let n = all.len();
    if n < MIN_CALIBRATION_REPLICAS || failed * 10 > k_rep {
        return Err(crate::signal_error::failed(
            "calibration",
            format!("{failed} of {k_rep} replicas lost a pulse"),
        ));
    }
    let mean: [f64; 6] = core::array::from_fn(|k| exact[k] + sum[k] / n as f64);
    let cov = sample_covariance(&all, &mean);
    Ok(TimingCalibration {
        pulses,
        replicas: n,
        failed_replicas: failed,
        bias_s: core::array::from_fn(|k| mean[k] - exact[k]),
        covariance_s2: cov,
    })
}

/// The fitted pulse of each channel and their exact crossings t_A … t_F at the threshold
/// fraction of the largest fitted amplitude.
fn fitted_pulses(
    channels: [&[f64]; 3],
    t0_s: f64,
    dt_s: f64,
    noise_sigma: f64,
    threshold: f64,
) -> Result<([PulseFit; 3], [f64; 6]), SignalError> {
    let pulses = [
        fit_pulse(channels[0], t0_s, dt_s, noise_sigma)?,
        fit_pulse(channels[1], t0_s, dt_s, noise_sigma)?,
        fit_pulse(channels[2], t0_s, dt_s, noise_sigma)?,
    ];
    let top = pulses.iter().map(|p| p.amplitude).fold(0.0, f64::max);
    let level = threshold * top;
    let mut exact = [0.0; 6];
    for (i, p) in pulses.iter().enumerate() {
        let (a, b) = p.crossings(level).ok_or_else(|| {
            failed(
                "calibration",
                format!("channel {}'s fitted pulse stays below the threshold", i + 1),
            )
        })?;
        exact[2 * i] = a;
        exact[2 * i + 1] = b;
    }
    Ok((pulses, exact))
}

/// One replica: Rician noise of σ `noise_sigma` drawn from the stream keyed `key` on each
/// clean channel, each filtered with `kind`. The processed σ (the same for every replica:
/// it depends on the models only) is computed once and kept in `known_sigma`.
fn filtered_replica(
    clean: &[Vec<f64>],
    key: u64,
    noise_sigma: f64,
    kind: FilterKind,
    dt_s: f64,
    rcfg: &ChainConfig,
    known_sigma: &mut Option<f64>,
) -> Result<[FilteredChannel; 3], SignalError> {
    let mut rng = Stream::from_key(key);
    let mut fc: Vec<FilteredChannel> = Vec::with_capacity(3);
    for c in clean {
        let y: Vec<f64> = c
            .iter()
            .map(|&s| {
                let ni: f64 = rng.sample(StandardNormal);
                let nq: f64 = rng.sample(StandardNormal);
                let (i, q) = (s + noise_sigma * ni, noise_sigma * nq);
                (i * i + q * q).sqrt()
            })
            .collect();
        let f = filter_channel_with(kind, &y, dt_s, noise_sigma, rcfg, *known_sigma)?;
        *known_sigma = Some(f.sigma);
        fc.push(f);
    }
    match fc.try_into() {
        Ok(a) => Ok(a),
        Err(_) => Err(invalid(Param::Channels, "expected three channels")),
    }
}

/// The sample covariance (divisor n − 1) of the replicas' six times about `mean`.
fn sample_covariance(all: &[[f64; 6]], mean: &[f64; 6]) -> [[f64; 6]; 6] {
    let n = all.len();
    let mut cov = [[0.0; 6]; 6];
    for t in all {
        for i in 0..6 {
            for j in 0..6 {
                cov[i][j] += (t[i] - mean[i]) * (t[j] - mean[j]);
            }
        }
    }
    for row in cov.iter_mut() {
        for v in row.iter_mut() {
            *v /= (n - 1) as f64;
        }
    }
    cov
}
