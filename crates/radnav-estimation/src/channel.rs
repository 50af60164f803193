//! One call to filter a whole channel of echo-envelope samples with any of the SPEC B.6
//! choices — raw, narrow, wide, dual (Wald's test) or IMM — for the transit pipeline
//! (`--filter raw|narrow|wide|dual|imm`).
//!
//! All filters use the constant-velocity model of SPEC B.6 on the state
//! [amplitude, rate] with the sampling interval h, the measurement noise variance r and
//! process noise densities q_narrow < q_wide. Every filter starts at x0 = [y_0, 0] (the
//! first sample, no rate) with P0 = diag(r, p0_rate).

use crate::error::{EstimationError, Result};
use crate::imm::Imm;
use crate::kalman::{constant_velocity, KalmanFilter, LinearModel};
use crate::sprt::{Decision, DualFilter, WaldThresholds};
use nalgebra::{Matrix2, Vector2};

/// Which signal to output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelFilter {
    /// The samples themselves.
    Raw,
    /// The narrow-band (q_narrow) Kalman filter alone.
    Narrow,
    /// The wide-band (q_wide) Kalman filter alone.
    Wide,
    /// Both filters with Wald's test choosing the output (SPEC B.6).
    Dual,
    /// The IMM estimator over the same two models.
    Imm,
}

/// Parameters of the two models, the test and the IMM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoModelConfig {
    /// Sampling interval h, seconds (> 0).
    pub h_s: f64,
    /// Measurement noise variance r = σ² (> 0), amplitude².
    pub r: f64,
    /// Process noise density of the narrow filter (≥ 0), amplitude²/s³.
    pub q_narrow: f64,
    /// Process noise density of the wide filter (> q_narrow), amplitude²/s³.
    pub q_wide: f64,
    /// Wald's α = P(output wide | narrow model true).
    pub alpha: f64,
    /// Wald's β = P(output narrow | wide model true).
    pub beta: f64,
    /// IMM probability of switching model between two samples (0 < p < 1); the Markov
    /// matrix is [[1 − p, p], [p, 1 − p]].
    pub imm_switch_prob: f64,
    /// Initial variance of the rate, (amplitude/s)² (> 0).
    pub p0_rate: f64,
}

/// A filtered channel.
#[derive(Debug, Clone, PartialEq)]
pub struct FilteredChannel {
    /// The output amplitude per sample.
    pub amplitude: Vec<f64>,
    /// Wald's decisions (dual only; empty otherwise).
    pub decisions: Vec<Decision>,
    /// Decisions that changed the output filter (dual only; 0 otherwise).
    pub switches: usize,
    /// Per sample, 1 when the dual filter output the wide filter, or the IMM's probability
    /// of the wide model (empty for raw, narrow and wide).
    pub wide_weight: Vec<f64>,
}

impl TwoModelConfig {
    /// The narrow and wide models, checked.
    pub fn models(&self) -> Result<(LinearModel<2, 1>, LinearModel<2, 1>)> {
        if self.q_wide.partial_cmp(&self.q_narrow) != Some(std::cmp::Ordering::Greater) {
            return Err(EstimationError::InvalidParameter {
                name: "q_wide",
                reason: format!(
                    "the wide filter's q ({}) must exceed the narrow one's ({})",
                    self.q_wide, self.q_narrow
                ),
            });
        }
        Ok((
            constant_velocity(self.h_s, self.q_narrow, self.r)?,
            constant_velocity(self.h_s, self.q_wide, self.r)?,
        ))
    }

    fn start(&self, samples: &[f64]) -> Result<(Vector2<f64>, Matrix2<f64>)> {
        let y0 = match samples.first() {
            Some(&y) if y.is_finite() => y,
            Some(&y) => {
                return Err(EstimationError::NonFinite {
                    what: "sample",
                    value: y,
                    step: Some(0),
                })
            }
            None => {
                return Err(EstimationError::InvalidInput(
                    "the channel has no samples".into(),
                ))
            }
        };
        if !(self.p0_rate.is_finite() && self.p0_rate > 0.0) {
            return Err(EstimationError::InvalidParameter {
                name: "p0_rate",
                reason: format!(
                    "initial rate variance must be finite and > 0, got {}",
                    self.p0_rate
                ),
            });
        }
        Ok((
            Vector2::new(y0, 0.0),
            Matrix2::new(self.r, 0.0, 0.0, self.p0_rate),
        ))
    }
}

/// A robust estimate of the white-noise standard deviation σ of a sampled signal, from
/// its first differences: for a signal that varies slowly against the sampling interval,
/// Δy_k = y_{k+1} − y_k is dominated by noise with standard deviation σ√2, and the
/// median absolute difference is robust to the pulses:
///
/// ```text
/// σ ≈ 1.4826 · median |Δy_k − median Δy| / √2
/// ```
///
/// (1.4826 = 1/Φ⁻¹(3/4) makes the MAD consistent for a Gaussian.) Use it for r = σ² of
/// the filters and for the crossing variances. Needs at least 3 finite samples.
/// Allocates a copy of the differences.
pub fn estimate_noise_sigma(samples: &[f64]) -> Result<f64> {
    if samples.len() < 3 {
        return Err(EstimationError::InvalidInput(format!(
            "noise estimate needs at least 3 samples, got {}",
            samples.len()
        )));
    }
    if let Some((i, v)) = samples.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(EstimationError::NonFinite {
            what: "sample",
            value: *v,
            step: Some(i as u64),
        });
    }
    let mut d: Vec<f64> = samples.windows(2).map(|w| w[1] - w[0]).collect();
    let med = median(&mut d);
    let mut dev: Vec<f64> = d.iter().map(|v| (v - med).abs()).collect();
    Ok(1.482_602_218_505_602 * median(&mut dev) / std::f64::consts::SQRT_2)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Filter one channel with the chosen filter (see the module docs).
pub fn filter_channel(
    kind: ChannelFilter,
    cfg: &TwoModelConfig,
    samples: &[f64],
) -> Result<FilteredChannel> {
    let (narrow, wide) = cfg.models()?;
    let (x0, p0) = cfg.start(samples)?;
    let plain = |amplitude: Vec<f64>| FilteredChannel {
        amplitude,
        decisions: Vec::new(),
        switches: 0,
        wide_weight: Vec::new(),
    };
    match kind {
        ChannelFilter::Raw => {
            if let Some((i, v)) = samples.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(EstimationError::NonFinite {
                    what: "sample",
                    value: *v,
                    step: Some(i as u64),
                });
            }
            Ok(plain(samples.to_vec()))
        }
        ChannelFilter::Narrow | ChannelFilter::Wide => {
            let model = if kind == ChannelFilter::Narrow {
                narrow
            } else {
                wide
            };
            let mut kf = KalmanFilter::new(model, x0, p0)?;
            let xs = kf.run_channel(samples)?;
            Ok(plain(xs.iter().map(|x| x[0]).collect()))
        }
        ChannelFilter::Dual => {
            let t = WaldThresholds::from_error_rates(cfg.alpha, cfg.beta)?;
            let mut d = DualFilter::new(narrow, wide, x0, p0, t)?;
            let run = d.run_channel(samples)?;
            Ok(FilteredChannel {
                amplitude: run.output_component(0),
                wide_weight: run
                    .choice
                    .iter()
                    .map(|c| {
                        if *c == crate::sprt::Choice::Wide {
                            1.0
                        } else {
                            0.0
                        }
                    })
                    .collect(),
                decisions: run.decisions,
                switches: run.switches,
            })
        }
        ChannelFilter::Imm => {
            let p = cfg.imm_switch_prob;
            if !(p.is_finite() && p > 0.0 && p < 1.0) {
                return Err(EstimationError::InvalidParameter {
                    name: "imm_switch_prob",
                    reason: format!("must lie in (0, 1), got {p}"),
                });
            }
            let pi = Matrix2::new(1.0 - p, p, p, 1.0 - p);
            let mut imm = Imm::new([narrow, wide], pi, Vector2::new(0.5, 0.5), x0, p0)?;
            let steps = imm.run_channel(samples)?;
            Ok(FilteredChannel {
                amplitude: steps.iter().map(|s| s.x[0]).collect(),
                wide_weight: steps.iter().map(|s| s.mu[1]).collect(),
                decisions: Vec::new(),
                switches: 0,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> TwoModelConfig {
        TwoModelConfig {
            h_s: 1e-3,
            r: 0.05 * 0.05,
            q_narrow: 1.0,
            q_wide: 1e6,
            alpha: 0.01,
            beta: 0.01,
            imm_switch_prob: 0.01,
            p0_rate: 1.0,
        }
    }

    #[test]
    fn every_filter_runs_and_has_one_output_per_sample() {
        let y: Vec<f64> = (0..2000)
            .map(|i| {
                let t = i as f64 * 1e-3 - 1.0;
                (-0.5 * (t / 0.02).powi(2)).exp() + 0.05 * ((i * 7919 % 101) as f64 / 50.0 - 1.0)
            })
            .collect();
        for kind in [
            ChannelFilter::Raw,
            ChannelFilter::Narrow,
            ChannelFilter::Wide,
            ChannelFilter::Dual,
            ChannelFilter::Imm,
        ] {
            let f = filter_channel(kind, &cfg(), &y).unwrap();
            assert_eq!(f.amplitude.len(), y.len(), "{kind:?}");
            match kind {
                ChannelFilter::Dual => {
                    assert_eq!(f.wide_weight.len(), y.len());
                    assert!(f.switches >= 1);
                }
                ChannelFilter::Imm => {
                    assert!(f.wide_weight.iter().all(|w| (0.0..=1.0).contains(w)))
                }
                _ => assert!(f.wide_weight.is_empty()),
            }
        }
        assert_eq!(
            filter_channel(ChannelFilter::Raw, &cfg(), &y)
                .unwrap()
                .amplitude,
            y
        );
    }

    #[test]
    fn bad_config_and_samples_are_errors() {
        let y = [0.0, 1.0, 0.5];
        let c = TwoModelConfig {
            q_wide: 0.5,
            ..cfg()
        };
        assert!(filter_channel(ChannelFilter::Dual, &c, &y)
            .unwrap_err()
            .to_string()
            .contains("q_wide"));
        assert!(filter_channel(ChannelFilter::Narrow, &cfg(), &[]).is_err());
        let e = filter_channel(ChannelFilter::Raw, &cfg(), &[0.0, f64::NAN]).unwrap_err();
        assert!(e.to_string().contains("step 1"), "{e}");
        let c = TwoModelConfig {
            imm_switch_prob: 1.0,
            ..cfg()
        };
        assert!(filter_channel(ChannelFilter::Imm, &c, &y).is_err());
        let c = TwoModelConfig {
            alpha: 0.7,
            beta: 0.5,
            ..cfg()
        };
        assert!(filter_channel(ChannelFilter::Dual, &c, &y).is_err());
    }

    /// Gaussian noise of σ = 0.07 on a slow pulse: the estimate is within 3 % (50 000
    /// samples: the MAD's relative standard error is ≈ 1.1/√n ≈ 0.5 %).
    #[test]
    fn noise_sigma_estimate() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(17);
        let noise = Normal::new(0.0, 0.07).unwrap();
        let y: Vec<f64> = (0..50_000)
            .map(|i| {
                let t = i as f64 * 1e-4 - 2.5;
                3.0 * (-0.5 * (t / 0.3).powi(2)).exp() + noise.sample(&mut rng)
            })
            .collect();
        let s = estimate_noise_sigma(&y).unwrap();
        assert!((s / 0.07 - 1.0).abs() < 0.03, "sigma {s}");
        assert!(estimate_noise_sigma(&[1.0, 2.0]).is_err());
        assert!(estimate_noise_sigma(&[1.0, f64::NAN, 2.0]).is_err());
    }

    /// KalmanFilter::run_channel equals stepping by hand.
    #[test]
    fn run_channel_equals_steps() {
        let (narrow, _) = cfg().models().unwrap();
        let y = [0.1, 0.3, 0.2, 0.8, 1.1];
        let mut a = KalmanFilter::new(narrow, Vector2::zeros(), Matrix2::identity()).unwrap();
        let mut b = a;
        let xs = a.run_channel(&y).unwrap();
        for (x, &v) in xs.iter().zip(&y) {
            b.step_scalar(v).unwrap();
            assert_eq!(x, b.state());
        }
    }
}
