//! Steps 1–2 of the chain: the noise σ from the raw samples, and each channel's filter.

use radnav_estimation::crossing::threshold_from_peak;
use radnav_estimation::imm::Imm;
use radnav_estimation::kalman::{constant_velocity, KalmanFilter, LinearModel};
use radnav_estimation::nalgebra::{Matrix2, SVector, Vector2};
use radnav_estimation::smoother::rts_smooth;
use radnav_estimation::sprt::{DualFilter, WaldThresholds};

use super::{ChainConfig, FilterKind, FilteredChannel};
use crate::signal_error::{invalid, positive, SignalError};
use crate::Param;

/// Centred moving average over 2·`half` + 1 samples (0 within `half` of either end).
pub(super) fn moving_average(samples: &[f64], half: usize) -> Vec<f64> {
    let n = samples.len();
    let mut avg = vec![0.0; n];
    if n < 2 * half + 1 {
        return avg;
    }
    let mut acc: f64 = samples[..2 * half + 1].iter().sum();
    for k in half..n - half {
        if k > half {
            acc += samples[k + half] - samples[k - half - 1];
        }
        avg[k] = acc / (2 * half + 1) as f64;
    }
    avg
}

/// Noise σ from the raw samples (module docs, step 1).
pub fn estimate_noise_sigma(channels: [&[f64]; 3]) -> Result<f64, SignalError> {
    // Select on a moving average, not on the samples themselves: a test of each sample
    // against a level keeps those whose noise is high near that level and so cuts the
    // tails of the differences (4.5 % low on the preset when the samples were tested).
    const HALF: usize = 25;
    let avgs: Vec<Vec<f64>> = channels.iter().map(|ch| moving_average(ch, HALF)).collect();
    let top = avgs
        .iter()
        .flat_map(|a| a.iter())
        .fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    threshold_from_peak(&channels, 1.0)?;
    let half = 0.5 * top;
    let mut d2: Vec<f64> = Vec::new();
    for (ch, avg) in channels.iter().zip(&avgs) {
        for (k, w) in ch.windows(3).enumerate() {
            if avg[k + 1] > half {
                d2.push((w[2] - 2.0 * w[1] + w[0]).abs());
            }
        }
    }
    if d2.len() < 10 {
        return Err(invalid(
            Param::NoiseSigma,
            format!(
                "only {} sample triples where the smoothed signal is above half its peak: too few to estimate the noise; give it explicitly",
                d2.len()
            ),
        ));
    }
    let mid = d2.len() / 2;
    let (_, med, _) = d2.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let s = *med / (0.674_489_750_196_081_7 * 6f64.sqrt());
    positive(Param::NoiseSigma, s)
}

/// Steady-state √P₀₀ of a filter (the Riccati recursion does not depend on the data).
fn steady_sigma(model: LinearModel<2, 1>, p0: Matrix2<f64>) -> Result<f64, SignalError> {
    let mut kf = KalmanFilter::new(model, Vector2::zeros(), p0)?;
    for _ in 0..20_000 {
        let before = kf.covariance()[(0, 0)];
        kf.step_scalar(0.0)?;
        let after = kf.covariance()[(0, 0)];
        if (after - before).abs() <= 1e-13 * after {
            break;
        }
    }
    Ok(kf.covariance()[(0, 0)].max(0.0).sqrt())
}

/// Filter one channel with `kind` (module docs, step 2).
pub fn filter_channel(
    kind: FilterKind,
    samples: &[f64],
    dt_s: f64,
    noise_sigma: f64,
    cfg: &ChainConfig,
) -> Result<FilteredChannel, SignalError> {
    filter_channel_with(kind, samples, dt_s, noise_sigma, cfg, None)
}

/// [`filter_channel`], with the processed signal's σ given when already known (it depends
/// on the models only, and its Riccati recursion costs more than filtering a channel).
pub(super) fn filter_channel_with(
    kind: FilterKind,
    samples: &[f64],
    dt_s: f64,
    noise_sigma: f64,
    cfg: &ChainConfig,
    known_sigma: Option<f64>,
) -> Result<FilteredChannel, SignalError> {
    let steady_sigma = |model, p0| match known_sigma {
        Some(s) => Ok(s),
        None => steady_sigma(model, p0),
    };
    positive(Param::SamplingInterval, dt_s)?;
    positive(Param::NoiseSigma, noise_sigma)?;
    let Some(&first) = samples.first() else {
        return Err(invalid(Param::Samples, "the channel is empty"));
    };
    let r = noise_sigma * noise_sigma;
    let narrow = constant_velocity(dt_s, cfg.q_narrow * r, r)?;
    let wide = constant_velocity(dt_s, cfg.q_wide * r, r)?;
    let x0 = Vector2::new(first, 0.0);
    let rate_sd = noise_sigma / dt_s;
    let p0 = Matrix2::new(r, 0.0, 0.0, rate_sd * rate_sd);
    let mut out = FilteredChannel {
        samples: Vec::new(),
        sigma: noise_sigma,
        switches: 0,
        decisions: 0,
    };
    match kind {
        FilterKind::Raw => out.samples = samples.to_vec(),
        FilterKind::Narrow | FilterKind::Wide => {
            let model = if kind == FilterKind::Narrow {
                narrow
            } else {
                wide
            };
            let mut kf = KalmanFilter::new(model, x0, p0)?;
            out.samples.reserve_exact(samples.len());
            for &y in samples {
                kf.step_scalar(y)?;
                out.samples.push(kf.state()[0]);
            }
            out.sigma = steady_sigma(model, p0)?;
        }
        FilterKind::Dual => {
            let th = WaldThresholds::from_error_rates(cfg.alpha, cfg.beta)?;
            let mut f = DualFilter::new(narrow, wide, x0, p0, th)?;
            let run = f.run_channel(samples)?;
            out.samples = run.output_component(0);
            out.switches = run.switches;
            out.decisions = run.decisions.len();
            out.sigma = steady_sigma(wide, p0)?;
        }
        FilterKind::Imm => {
            let p = cfg.imm_switch_prob;
            let tr = Matrix2::new(1.0 - p, p, p, 1.0 - p);
            let mut imm = Imm::new([narrow, wide], tr, SVector::from([0.5, 0.5]), x0, p0)?;
            out.samples.reserve_exact(samples.len());
            for &y in samples {
                let st = imm.step(&SVector::<f64, 1>::new(y))?;
                out.samples.push(st.x[0]);
            }
            out.sigma = steady_sigma(wide, p0)?;
        }
        FilterKind::NarrowRts => {
            let ys: Vec<SVector<f64, 1>> = samples.iter().map(|&y| SVector::from([y])).collect();
            let sm = rts_smooth(&narrow, x0, p0, &ys)?;
            out.samples = sm.x.iter().map(|x| x[0]).collect();
            // The smoothed σ is below the filtered one; the filtered figure is the guide.
            out.sigma = steady_sigma(narrow, p0)?;
        }
    }
    Ok(out)
}
