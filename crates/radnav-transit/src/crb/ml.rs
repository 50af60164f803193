//! The reference estimator: the maximum-likelihood fit of the signal model to the raw
//! envelopes under the Rician law.

use radnav_estimation::nalgebra::DVector;
use serde::Serialize;

use super::{invert, CrbOptions, SignalModel};
use crate::pass::StraightPass;
use crate::signal_error::{failed, invalid, SignalError};
use crate::Param;

/// ln I₀(x) and I₁(x)/I₀(x) for x ≥ 0 (power series to 50, asymptotic expansion beyond).
pub(super) fn bessel_i_log0_ratio(x: f64) -> (f64, f64) {
    if x <= 50.0 {
        let h2 = 0.25 * x * x;
        let (mut t0, mut s0) = (1.0, 1.0);
        let (mut t1, mut s1) = (0.5 * x, 0.5 * x);
        for k in 1..200 {
            let kf = k as f64;
            t0 *= h2 / (kf * kf);
            t1 *= h2 / (kf * (kf + 1.0));
            s0 += t0;
            s1 += t1;
            if t0 < 1e-17 * s0 {
                break;
            }
        }
        (s0.ln(), s1 / s0)
    } else {
        // I_ν(x) ~ eˣ/√(2πx)·Σ_k (−1)^k a_k(ν)/x^k, a_k = Π_{j≤k}(4ν² − (2j−1)²)/(k!·8^k).
        let series = |nu: f64| {
            let mu = 4.0 * nu * nu;
            let mut term = 1.0;
            let mut sum = 1.0;
            for k in 1..8 {
                let o = (2 * k - 1) as f64;
                term *= -(mu - o * o) / (k as f64 * 8.0 * x);
                sum += term;
            }
            sum
        };
        let (a0, a1) = (series(0.0), series(1.0));
        (
            x - 0.5 * (2.0 * std::f64::consts::PI * x).ln() + a0.ln(),
            a1 / a0,
        )
    }
}

/// The maximum-likelihood fit of one pass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MlFit {
    /// θ̂.
    pub params: Vec<f64>,
    /// Crossing times t_k(θ̂) at the threshold fraction, s.
    pub times_s: [f64; 6],
    /// V_f(θ̂), m/s.
    pub v_f_mps: f64,
    /// μ(θ̂), degrees.
    pub mu_deg: f64,
    /// R(θ̂), m.
    pub r_m: f64,
    /// Fisher-scoring iterations.
    pub iterations: usize,
}

/// Rician log-likelihood Σ [ln y − (y² + s²)/(2σ²) + ln I₀(y·s/σ²)] − const, with its
/// score ∂ℓ/∂θ.
fn loglik(model: &SignalModel, th: &[f64], y: [&[f64]; 3], score: &mut [f64]) -> f64 {
    let n = th.len();
    let s2 = model.pass.echo.noise_sigma.powi(2);
    let mut g = vec![0.0; n];
    score.iter_mut().for_each(|v| *v = 0.0);
    let mut ll = 0.0;
    for ch in 0..3 {
        for (k, &yk) in y[ch].iter().enumerate() {
            let (s, _) = model.eval(ch, model.pass.time_s(k), th, &mut g);
            // The envelope's law depends on |s|; I₁/I₀ is odd, so the score keeps s's sign
            // (the Airy pattern's sidelobes are negative).
            let (li0, ratio) = bessel_i_log0_ratio((yk * s / s2).abs());
            ll += -(s * s) / (2.0 * s2) + li0;
            let ds = (yk * ratio * s.signum() - s) / s2;
            for a in 0..n {
                score[a] += ds * g[a];
            }
        }
    }
    ll
}

/// ML fit of the signal model to the raw envelopes `channels` of `pass` (σ known), by
/// Fisher scoring from `start` (θ as [`CrbOptions::param_names`]), the crossing times,
/// V_f, μ and R then evaluated at θ̂ (the ML estimate of a function is the function of
/// the ML estimate). Errors when the channels do not match the pass's sampling or the
/// iteration fails.
pub fn ml_fit(
    pass: &StraightPass,
    channels: [&[f64]; 3],
    threshold: f64,
    options: CrbOptions,
    start: &[f64],
) -> Result<MlFit, SignalError> {
    let model = SignalModel::new(pass, options);
    let n = options.n_params();
    if start.len() != n {
        return Err(invalid(
            Param::MlStart,
            format!("expected {n} parameters, got {}", start.len()),
        ));
    }
    if let Some(c) = channels.iter().position(|c| c.len() != pass.samples) {
        return Err(invalid(
            Param::Channels,
            format!(
                "channel {} has {} samples, the pass {}",
                c + 1,
                channels[c].len(),
                pass.samples
            ),
        ));
    }
    let mut th = start.to_vec();
    let mut score = vec![0.0; n];
    let mut ll = loglik(&model, &th, channels, &mut score);
    let mut iterations = 0;
    for it in 0..100 {
        iterations = it + 1;
        let cov = invert(&model.fisher(&th))?;
        let step = &cov * DVector::from_column_slice(&score);
        let mut lambda = 1.0;
        let mut accepted = false;
        let mut trial = th.clone();
        let mut trial_score = vec![0.0; n];
        for _ in 0..30 {
            for a in 0..n {
                trial[a] = th[a] + lambda * step[a];
            }
            let tl = loglik(&model, &trial, channels, &mut trial_score);
            if tl.is_finite() && tl >= ll - 1e-9 * ll.abs().max(1.0) {
                accepted = true;
                ll = tl;
                break;
            }
            lambda *= 0.5;
        }
        if !accepted {
            return Err(failed("ml fit", "no step increases the likelihood"));
        }
        th.clone_from(&trial);
        score.clone_from(&trial_score);
        let small = (0..n).all(|a| (lambda * step[a]).abs() <= 1e-6 * cov[(a, a)].sqrt());
        if small {
            break;
        }
        if it == 99 {
            return Err(failed("ml fit", "no convergence in 100 iterations"));
        }
    }
    let times_s = model.times(&th, threshold)?;
    let (r_m, _) = model.radius(&th, threshold)?;
    Ok(MlFit {
        times_s,
        v_f_mps: th[2].hypot(th[3]),
        mu_deg: th[3].atan2(th[2]).to_degrees(),
        r_m,
        params: th,
        iterations,
    })
}
