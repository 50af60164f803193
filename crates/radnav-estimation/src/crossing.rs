//! Threshold crossing times of a uniformly sampled signal (SPEC B.7), raw or filtered.
//!
//! The samples are p_k = p(t_k), t_k = t_0 + k·h. A crossing of the threshold c lies in
//! the sample interval [t_k, t_{k+1}] with p_k < c ≤ p_{k+1} (rising) or
//! p_k ≥ c > p_{k+1} (falling); its time is found by one of
//!
//! * **step** (hold the sample): t = t_{k+1}, the first sample on the far side. Quantised to
//!   the grid: biased late by h/2 on average (the bias cancels in a duration), variance
//!   h²/12 added to the noise term;
//! * **linear** (SPEC B.7 eq. 23): p(t) = p_k + (p_{k+1} − p_k)(t − t_k)/h, so
//!   t = t_k + h·(c − p_k)/(p_{k+1} − p_k);
//! * **Lagrange of degree n** (eq. 22 with the misprint of SPEC §5 corrected: n + 1 nodes):
//!   the interpolating polynomial through the n + 1 samples around the interval
//!   (nodes k − ⌊(n−1)/2⌋ … k − ⌊(n−1)/2⌋ + n, shifted inward at the ends of the signal);
//!   the crossing is the root of p(t) − c inside [t_k, t_{k+1}], found by safeguarded
//!   Newton iteration on the bracket. Degree 1 is the linear method.
//!
//! **Variance.** With independent noise of standard deviation σ on each sample, the time
//! is a function of the samples used, t = t(p_j), and to first order
//! ∂t/∂p_j = −L_j(t)/p'(t), with L_j the Lagrange basis polynomials, so
//!
//! ```text
//! var t = σ² Σ_j L_j(t)² / p'(t)²
//! ```
//!
//! (linear: σ² h² ((1 − u)² + u²)/(p_{k+1} − p_k)², u = (t − t_k)/h). For a filtered signal
//! pass the filtered signal's σ; its samples are correlated, so the figure is then a guide
//! only, and a poor one on a noisy output: the slope p'(t) is that of the interpolant
//! through the noisy samples, whose sample-to-sample noise can exceed the pulse's own
//! change and make the variance far too small. It also leaves out every bias (a threshold
//! set from a noisy peak, filter lag, the Rician envelope); radnav-transit's chain
//! calibrates its crossing times instead (its module docs).
//!
//! **Hysteresis.** Noise around the threshold makes many crossings. With a band w ≥ 0 the
//! detector is a Schmitt trigger: below the threshold it waits until a sample reaches
//! c + w, above it until a sample falls below c − w; each confirmed change gives one
//! crossing, placed at the last crossing of c itself before the confirming sample (so the
//! rising and falling edges are biased alike and a duration is not). w = 0 reports every
//! crossing of c.

use crate::error::{EstimationError, Param, Result};
use serde::Serialize;

/// Largest Lagrange degree accepted (equispaced high-degree interpolation is unstable).
pub const MAX_LAGRANGE_DEGREE: usize = 10;

/// How to place a crossing between two samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Hold the sample: the time of the first sample past the threshold.
    Step,
    /// Straight line between the two samples (eq. 23).
    Linear,
    /// Polynomial through `degree` + 1 samples (1 ≤ degree ≤ [`MAX_LAGRANGE_DEGREE`]).
    Lagrange {
        /// Polynomial degree n.
        degree: usize,
    },
}

/// Direction of a crossing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// From below to at-or-above the threshold (a pulse's leading edge, entry).
    Rising,
    /// From at-or-above to below (trailing edge, exit).
    Falling,
}

/// One threshold crossing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossing {
    /// Crossing time, seconds on the signal's clock.
    pub time_s: f64,
    /// Rising or falling.
    pub direction: Direction,
    /// Index k of the sample before the crossing (the crossing lies in [t_k, t_{k+1}]).
    pub index: usize,
    /// Slope of the interpolant at the crossing, signal units per second.
    pub slope_per_s: f64,
    /// Variance of the time, s² (see the module docs).
    pub variance_s2: f64,
}

/// Options of [`find_crossings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossingOptions {
    /// The threshold c, in signal units (see [`threshold_from_peak`]).
    pub threshold: f64,
    /// Hysteresis half-band w ≥ 0, signal units (0: every crossing).
    pub hysteresis: f64,
    /// Interpolation method.
    pub method: Interpolation,
    /// Noise standard deviation σ ≥ 0 of one sample, signal units, for the variances.
    pub noise_sigma: f64,
}

/// One threshold for all channels: `fraction` × the largest sample over all channels
/// (SPEC B.5, B.7). `fraction` must lie in (0, 1]; the peak must be positive.
///
/// ```
/// use radnav_estimation::crossing::threshold_from_peak;
/// let a = [0.0, 2.0, 1.0];
/// let b = [0.0, 4.0, 0.5];
/// assert_eq!(threshold_from_peak(&[&a[..], &b[..]], 0.5).unwrap(), 2.0);
/// ```
pub fn threshold_from_peak(channels: &[&[f64]], fraction: f64) -> Result<f64> {
    if !(fraction.is_finite() && fraction > 0.0 && fraction <= 1.0) {
        return Err(EstimationError::InvalidParameter {
            param: Param::Fraction,
            reason: format!("threshold fraction must lie in (0, 1], got {fraction}"),
        });
    }
    let mut peak = f64::NEG_INFINITY;
    for (c, ch) in channels.iter().enumerate() {
        for (i, &v) in ch.iter().enumerate() {
            if !v.is_finite() {
                return Err(EstimationError::NonFiniteSample {
                    channel: Some(c + 1),
                    index: i,
                    value: v,
                });
            }
            peak = peak.max(v);
        }
    }
    if peak == f64::NEG_INFINITY {
        return Err(EstimationError::TooFewSamples { got: 0, needed: 1 });
    }
    if peak <= 0.0 {
        return Err(EstimationError::NoPeak { peak });
    }
    Ok(fraction * peak)
}

/// All crossings of `opts.threshold` by the signal `samples` taken at t_k = `t0_s` + k·`dt_s`,
/// in time order, with the hysteresis and method of `opts` (see the module docs).
///
/// The state at the first sample is "above" when it is ≥ the threshold, "below" otherwise;
/// no crossing is reported for the start.
///
/// ```
/// use radnav_estimation::crossing::{find_crossings, CrossingOptions, Interpolation, Direction};
/// let s = [0.0, 1.0, 2.0, 1.0, 0.0];
/// let opts = CrossingOptions { threshold: 1.5, hysteresis: 0.0, method: Interpolation::Linear, noise_sigma: 0.0 };
/// let c = find_crossings(&s, 0.0, 1.0, &opts).unwrap();
/// assert_eq!(c.len(), 2);
/// assert_eq!(c[0].direction, Direction::Rising);
/// assert!((c[0].time_s - 1.5).abs() < 1e-15 && (c[1].time_s - 2.5).abs() < 1e-15);
/// ```
pub fn find_crossings(
    samples: &[f64],
    t0_s: f64,
    dt_s: f64,
    opts: &CrossingOptions,
) -> Result<Vec<Crossing>> {
    validate(samples, t0_s, dt_s, opts)?;
    let c = opts.threshold;
    let (hi, lo) = (c + opts.hysteresis, c - opts.hysteresis);
    let mut above = samples[0] >= c;
    let mut last_event = 0usize;
    let mut out = Vec::new();
    for i in 1..samples.len() {
        let v = samples[i];
        let confirmed = if above { v < lo } else { v >= hi };
        if !confirmed {
            continue;
        }
        // The last crossing of c itself in (last_event, i].
        let mut k = i - 1;
        let found = loop {
            let (a, b) = (samples[k], samples[k + 1]);
            let crosses = if above {
                a >= c && b < c
            } else {
                a < c && b >= c
            };
            if crosses {
                break Some(k);
            }
            if k == last_event {
                break None;
            }
            k -= 1;
        };
        // A crossing of c always exists between the sample that entered the state and the
        // confirming one (module docs); guard anyway rather than panic.
        let k = match found {
            Some(k) => k,
            None => {
                return Err(EstimationError::Internal(format!(
                    "no crossing of the threshold before sample {i}"
                )))
            }
        };
        let direction = if above {
            Direction::Falling
        } else {
            Direction::Rising
        };
        out.push(locate(samples, k, t0_s, dt_s, direction, opts)?);
        above = !above;
        last_event = i;
    }
    Ok(out)
}

/// Pair each rising crossing with the next falling one: the pulses (entry, exit) in order.
/// A falling crossing before the first rising one, or a rising one with no falling after
/// it, is left out.
pub fn pulses(crossings: &[Crossing]) -> Vec<(Crossing, Crossing)> {
    let mut out = Vec::new();
    let mut open: Option<Crossing> = None;
    for c in crossings {
        match (c.direction, open) {
            (Direction::Rising, _) => open = Some(*c),
            (Direction::Falling, Some(r)) => {
                out.push((r, *c));
                open = None;
            }
            (Direction::Falling, None) => {}
        }
    }
    out
}

/// The longest pulse (entry, exit) of [`pulses`], if any.
pub fn longest_pulse(crossings: &[Crossing]) -> Option<(Crossing, Crossing)> {
    pulses(crossings)
        .into_iter()
        .max_by(|a, b| (a.1.time_s - a.0.time_s).total_cmp(&(b.1.time_s - b.0.time_s)))
}

fn validate(samples: &[f64], t0_s: f64, dt_s: f64, opts: &CrossingOptions) -> Result<()> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(EstimationError::InvalidParameter {
            param: Param::SampleInterval,
            reason: format!("sampling interval must be finite and > 0, got {dt_s}"),
        });
    }
    if !t0_s.is_finite() {
        return Err(EstimationError::InvalidParameter {
            param: Param::StartTime,
            reason: format!("start time must be finite, got {t0_s}"),
        });
    }
    if !opts.threshold.is_finite() {
        return Err(EstimationError::InvalidParameter {
            param: Param::Threshold,
            reason: format!("must be finite, got {}", opts.threshold),
        });
    }
    if !(opts.hysteresis.is_finite() && opts.hysteresis >= 0.0) {
        return Err(EstimationError::InvalidParameter {
            param: Param::Hysteresis,
            reason: format!("must be finite and >= 0, got {}", opts.hysteresis),
        });
    }
    if !(opts.noise_sigma.is_finite() && opts.noise_sigma >= 0.0) {
        return Err(EstimationError::InvalidParameter {
            param: Param::NoiseSigma,
            reason: format!("must be finite and >= 0, got {}", opts.noise_sigma),
        });
    }
    let needed = match opts.method {
        Interpolation::Step | Interpolation::Linear => 2,
        Interpolation::Lagrange { degree } => {
            if !(1..=MAX_LAGRANGE_DEGREE).contains(&degree) {
                return Err(EstimationError::InvalidParameter {
                    param: Param::Degree,
                    reason: format!(
                        "Lagrange degree must lie in 1..={MAX_LAGRANGE_DEGREE}, got {degree}"
                    ),
                });
            }
            degree + 1
        }
    };
    if samples.len() < needed {
        return Err(EstimationError::TooFewSamples {
            got: samples.len(),
            needed,
        });
    }
    if let Some((i, v)) = samples.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(EstimationError::NonFiniteSample {
            channel: None,
            index: i,
            value: *v,
        });
    }
    Ok(())
}

/// Place the crossing known to lie in [t_k, t_{k+1}].
fn locate(
    s: &[f64],
    k: usize,
    t0_s: f64,
    h: f64,
    direction: Direction,
    opts: &CrossingOptions,
) -> Result<Crossing> {
    let c = opts.threshold;
    let sigma2 = opts.noise_sigma * opts.noise_sigma;
    let dp = s[k + 1] - s[k];
    let tk = t0_s + k as f64 * h;
    match opts.method {
        Interpolation::Step => {
            let slope = dp / h;
            Ok(Crossing {
                time_s: tk + h,
                direction,
                index: k,
                slope_per_s: slope,
                variance_s2: h * h / 12.0 + sigma2 / (slope * slope),
            })
        }
        Interpolation::Linear => {
            let u = (c - s[k]) / dp;
            Ok(Crossing {
                time_s: tk + u * h,
                direction,
                index: k,
                slope_per_s: dp / h,
                variance_s2: sigma2 * h * h * ((1.0 - u) * (1.0 - u) + u * u) / (dp * dp),
            })
        }
        Interpolation::Lagrange { degree: n } => {
            let half = (n - 1) / 2;
            let start = k.saturating_sub(half).min(s.len() - 1 - n);
            let nodes = &s[start..=start + n];
            let poly = NewtonPoly::new(nodes);
            // Local variable τ = (t − t_start)/h; the bracket is [k − start, k − start + 1].
            let a = (k - start) as f64;
            let tau = poly.root_in(a, a + 1.0, c);
            let (_, dp_dtau) = poly.eval(tau);
            let sum_l2: f64 = (0..=n).map(|j| lagrange_basis(n, j, tau).powi(2)).sum();
            Ok(Crossing {
                time_s: t0_s + (start as f64 + tau) * h,
                direction,
                index: k,
                slope_per_s: dp_dtau / h,
                variance_s2: sigma2 * h * h * sum_l2 / (dp_dtau * dp_dtau),
            })
        }
    }
}

/// The interpolating polynomial through (j, y_j), j = 0..=n, in Newton form.
struct NewtonPoly {
    coef: [f64; MAX_LAGRANGE_DEGREE + 1],
    n: usize,
}

impl NewtonPoly {
    fn new(y: &[f64]) -> Self {
        let n = y.len() - 1;
        let mut coef = [0.0; MAX_LAGRANGE_DEGREE + 1];
        coef[..=n].copy_from_slice(y);
        // Divided differences on unit-spaced nodes 0..=n.
        for order in 1..=n {
            for j in (order..=n).rev() {
                coef[j] = (coef[j] - coef[j - 1]) / order as f64;
            }
        }
        Self { coef, n }
    }

    /// p(τ) and p'(τ) by nested multiplication.
    fn eval(&self, tau: f64) -> (f64, f64) {
        let mut p = self.coef[self.n];
        let mut d = 0.0;
        for j in (0..self.n).rev() {
            d = d * (tau - j as f64) + p;
            p = p * (tau - j as f64) + self.coef[j];
        }
        (p, d)
    }

    /// A root of p(τ) − c in [a, b], where p(a) − c and p(b) − c have opposite signs or one
    /// is zero (the nodes a, b are samples, so this holds by construction). Newton steps,
    /// falling back to bisection when a step leaves the bracket.
    fn root_in(&self, a: f64, b: f64, c: f64) -> f64 {
        let (mut lo, mut hi) = (a, b);
        let f_lo = self.eval(lo).0 - c;
        let f_hi = self.eval(hi).0 - c;
        if f_lo == 0.0 {
            return lo;
        }
        if f_hi == 0.0 {
            return hi;
        }
        let rising = f_hi > 0.0;
        // Start from the linear interpolate.
        let mut t = lo - f_lo * (hi - lo) / (f_hi - f_lo);
        for _ in 0..100 {
            let (p, d) = self.eval(t);
            let f = p - c;
            if f == 0.0 {
                return t;
            }
            if (f > 0.0) == rising {
                hi = t;
            } else {
                lo = t;
            }
            let newton = t - f / d;
            let next = if d != 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if (next - t).abs() <= 4.0 * f64::EPSILON * next.abs().max(1.0) {
                return next;
            }
            t = next;
        }
        t
    }
}

/// L_j(τ) = Π_{m≠j} (τ − m)/(j − m) on nodes 0..=n.
fn lagrange_basis(n: usize, j: usize, tau: f64) -> f64 {
    let mut l = 1.0;
    for m in 0..=n {
        if m != j {
            l *= (tau - m as f64) / (j as f64 - m as f64);
        }
    }
    l
}

#[cfg(test)]
mod tests;
