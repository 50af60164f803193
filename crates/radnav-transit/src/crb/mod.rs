//! The Cramér–Rao bound (CRB) of a straight pass: the smallest covariance any unbiased
//! estimator of the six crossing times and of V_f, μ, R can reach from the sampled echo
//! envelopes (derivation and assumptions: docs/transit-crb.md; Kay, *Fundamentals of
//! Statistical Signal Processing*, vol. 1, ch. 3).
//!
//! Signal model (the one [`crate::pass`] simulates): channel i at sample time t_k has the
//! noise-free amplitude
//!
//! ```text
//! s_i(t_k; θ) = A_i · g_T(θ_0(t_k)) · g(θ_i(t_k); w),   r(t) = (X0 + l·t, Y0 + m·t, D + V_D·t)
//! ```
//!
//! with θ_i the exact angle between r(t) and beam i's axis (c_ix, c_iy, D). The unknowns
//! are θ = (X0, Y0, l, m, amplitude(s)[, w]): the straight track at t = 0, the peak
//! amplitude (one common A, or one per channel) and, optionally, the receive beam width
//! w = θ_3dB. D, V_D, the beam offsets, the pattern family and the illumination are
//! known. The envelope |s + n_I + j·n_Q| is a function of the complex sample s + n, whose
//! Fisher information about s is 1/σ² (only n_I enters); processing cannot add Fisher
//! information, so the Gaussian information
//!
//! ```text
//! I(θ) = Σ_i Σ_k ∇s_i(t_k) ∇s_i(t_k)ᵀ / σ²
//! ```
//!
//! bounds the envelope's from above (and equals it at high SNR, where the envelope is
//! s + n_I to first order). Its inverse is therefore a valid lower bound for estimators
//! working on the envelopes, tight at high SNR.
//!
//! Functions of θ: V_f = √(l² + m²), μ = atan2(m, l); the peak P = max over channels and
//! time of s (its gradient is ∇s at the argmax, the time derivative vanishing there); the
//! crossing times t_k, where s_i(t_k) = f·P (implicit-function theorem:
//! ∂t_k/∂θ = −(∇s_i(t_k) − f·∇P)/ṡ_i(t_k)); and R = D·tan θ_R with g(θ_R) = f·P/A of the
//! peak channel (the truth of [`crate::pass::Truth::r_m`]). Each bound is G·I⁻¹·Gᵀ with
//! G the gradient of the function.
//!
//! [`ml_fit`] is a reference estimator, not a product filter: the maximum-likelihood fit
//! of the same model to the raw envelopes under the exact Rician likelihood (Fisher
//! scoring), which attains the bound at high SNR; the tests check that it does.
//!
//! Files: this one holds the options and the bound ([`pass_bound`] and its callers);
//! `model.rs` the patterns and the signal model, `ml.rs` the reference estimator,
//! `efficiency.rs` the Monte Carlo efficiency; their public items are re-exported here.

// Index loops read like the matrix algebra they implement.
#![allow(clippy::needless_range_loop)]

use radnav_estimation::nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::pass::StraightPass;
use crate::scenario::Scenario;
use crate::signal_error::{failed, invalid, positive, SignalError};
use crate::Param;

/// Which amplitudes are unknown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Amplitudes {
    /// One peak amplitude A shared by the three channels (equal channel gains, as
    /// simulated).
    #[default]
    Common,
    /// One amplitude per channel (unknown channel gains): a larger bound.
    PerChannel,
}

/// What the bound assumes known.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct CrbOptions {
    /// The nuisance amplitudes.
    pub amplitudes: Amplitudes,
    /// Estimate the receive beam width θ_3dB as well (otherwise it is an instrument
    /// constant, as the echo model states it).
    pub estimate_beam_width: bool,
}

impl CrbOptions {
    /// Number of parameters of θ.
    pub fn n_params(&self) -> usize {
        4 + self.n_amplitudes() + usize::from(self.estimate_beam_width)
    }
    fn n_amplitudes(&self) -> usize {
        match self.amplitudes {
            Amplitudes::Common => 1,
            Amplitudes::PerChannel => 3,
        }
    }
    /// Index in θ of channel `ch`'s amplitude.
    fn amp_index(&self, ch: usize) -> usize {
        match self.amplitudes {
            Amplitudes::Common => 4,
            Amplitudes::PerChannel => 4 + ch,
        }
    }
    /// Index in θ of the beam width, when estimated.
    fn width_index(&self) -> Option<usize> {
        self.estimate_beam_width.then(|| 4 + self.n_amplitudes())
    }
    /// Names of θ's components, in order.
    pub fn param_names(&self) -> Vec<&'static str> {
        let mut v = vec!["x0_m", "y0_m", "l_mps", "m_mps"];
        match self.amplitudes {
            Amplitudes::Common => v.push("amplitude"),
            Amplitudes::PerChannel => v.extend(["amplitude_1", "amplitude_2", "amplitude_3"]),
        }
        if self.estimate_beam_width {
            v.push("theta_3db_rad");
        }
        v
    }
}

/// The bound of one pass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PassBound {
    /// What the bound assumes.
    pub options: CrbOptions,
    /// Names of the parameters θ.
    pub param_names: Vec<&'static str>,
    /// The true θ.
    pub params: Vec<f64>,
    /// The CRB of θ, I⁻¹ (units of θ squared).
    pub param_covariance: Vec<Vec<f64>>,
    /// SNR = A/σ of the scenario.
    pub snr: f64,
    /// Noise σ per quadrature component.
    pub noise_sigma: f64,
    /// Sampling rate, Hz.
    pub sample_rate_hz: f64,
    /// Threshold fraction f.
    pub threshold: f64,
    /// True crossing times t_A … t_F at level f·P, s.
    pub times_s: [f64; 6],
    /// CRB of the six crossing times, s².
    pub times_covariance_s2: [[f64; 6]; 6],
    /// Their bound σ, s.
    pub times_sigma_s: [f64; 6],
    /// RMS of the six bound σ, s (what a pooled RMS time error is compared with).
    pub times_sigma_rms_s: f64,
    /// Bound σ of the durations t_AB, t_CD, t_EF relative to their true values.
    pub durations_rel_sigma: [f64; 3],
    /// RMS of the three relative duration bounds.
    pub duration_rel_sigma_rms: f64,
    /// True V_f, m/s.
    pub v_f_mps: f64,
    /// True μ, degrees.
    pub mu_deg: f64,
    /// True R at the threshold, m.
    pub r_m: f64,
    /// CRB of (V_f, μ, R) in m/s, degrees and m.
    pub track_covariance: [[f64; 3]; 3],
    /// Bound σ of V_f, m/s.
    pub sigma_v_f_mps: f64,
    /// Bound σ of μ, degrees.
    pub sigma_mu_deg: f64,
    /// Bound σ of R, m.
    pub sigma_r_m: f64,
    /// True ordinate of the track at X = 0, m (NaN for a track parallel to OY).
    pub y0_at_x0_m: f64,
    /// Its bound σ, m.
    pub sigma_y0_at_x0_m: f64,
}

mod efficiency;
mod ml;
mod model;
#[cfg(test)]
mod tests;

pub use efficiency::{Efficiency, EfficiencyAcc};
pub use ml::{ml_fit, MlFit};
pub use model::{bessel_j, SignalModel};

fn quad(g: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    g * c * g.transpose()
}

fn invert(info: &DMatrix<f64>) -> Result<DMatrix<f64>, SignalError> {
    // Jacobi scaling: θ mixes metres, m/s, amplitudes and radians.
    let n = info.nrows();
    let d = DVector::from_iterator(n, (0..n).map(|i| 1.0 / info[(i, i)].max(1e-300).sqrt()));
    let scaled = DMatrix::from_fn(n, n, |i, j| info[(i, j)] * d[i] * d[j]);
    let chol = scaled.cholesky().ok_or_else(|| {
        failed(
            "crb",
            "the Fisher information is singular: the echoes do not determine the track",
        )
    })?;
    let inv = chol.inverse();
    Ok(DMatrix::from_fn(n, n, |i, j| inv[(i, j)] * d[i] * d[j]))
}

/// Gradient rows of V_f (m/s) and μ (degrees) with respect to θ.
fn speed_heading_gradient(th: &[f64], n: usize) -> DMatrix<f64> {
    let (l, m) = (th[2], th[3]);
    let s = l * l + m * m;
    let v = s.sqrt();
    let mut g = DMatrix::<f64>::zeros(2, n);
    g[(0, 2)] = l / v;
    g[(0, 3)] = m / v;
    g[(1, 2)] = (-m / s).to_degrees();
    g[(1, 3)] = (l / s).to_degrees();
    g
}

/// The bound of `pass` at threshold fraction `threshold` with the unknowns `options`.
pub fn pass_bound(
    pass: &StraightPass,
    threshold: f64,
    options: CrbOptions,
) -> Result<PassBound, SignalError> {
    if !(threshold > 0.0 && threshold < 1.0) {
        return Err(invalid(
            Param::Threshold,
            format!("must lie in (0, 1), got {threshold}"),
        ));
    }
    positive(Param::NoiseSigma, pass.echo.noise_sigma)?;
    let model = SignalModel::new(pass, options);
    let th = model.truth();
    let n = th.len();
    let cov = invert(&model.fisher(&th))?;
    let (times, tj) = model.times_gradient(&th, threshold)?;
    let tc = quad(&tj, &cov);
    let (r, rg) = model.radius(&th, threshold)?;
    let mut yg = DMatrix::<f64>::zeros(3, n);
    let sh = speed_heading_gradient(&th, n);
    for a in 0..n {
        yg[(0, a)] = sh[(0, a)];
        yg[(1, a)] = sh[(1, a)];
        yg[(2, a)] = rg[a];
    }
    let yc = quad(&yg, &cov);
    // Y0 at X = 0: Y0 − X0·m/l.
    let (x0, y0, l, m) = (th[0], th[1], th[2], th[3]);
    let mut g0 = DMatrix::<f64>::zeros(1, n);
    g0[(0, 0)] = -m / l;
    g0[(0, 1)] = 1.0;
    g0[(0, 2)] = x0 * m / (l * l);
    g0[(0, 3)] = -x0 / l;
    let y0_var = quad(&g0, &cov)[(0, 0)];
    let times_covariance_s2: [[f64; 6]; 6] =
        core::array::from_fn(|i| core::array::from_fn(|j| tc[(i, j)]));
    let times_sigma_s: [f64; 6] = core::array::from_fn(|i| tc[(i, i)].max(0.0).sqrt());
    let durations_rel_sigma: [f64; 3] = core::array::from_fn(|c| {
        let (e, x) = (2 * c, 2 * c + 1);
        let var = tc[(e, e)] + tc[(x, x)] - 2.0 * tc[(e, x)];
        var.max(0.0).sqrt() / (times[x] - times[e])
    });
    let track_covariance: [[f64; 3]; 3] =
        core::array::from_fn(|i| core::array::from_fn(|j| yc[(i, j)]));
    Ok(PassBound {
        options,
        param_names: options.param_names(),
        params: th,
        param_covariance: (0..n)
            .map(|i| (0..n).map(|j| cov[(i, j)]).collect())
            .collect(),
        snr: pass.echo.snr(),
        noise_sigma: pass.echo.noise_sigma,
        sample_rate_hz: 1.0 / pass.dt_s,
        threshold,
        times_s: times,
        times_covariance_s2,
        times_sigma_s,
        times_sigma_rms_s: (times_sigma_s.iter().map(|s| s * s).sum::<f64>() / 6.0).sqrt(),
        durations_rel_sigma,
        duration_rel_sigma_rms: (durations_rel_sigma.iter().map(|s| s * s).sum::<f64>() / 3.0)
            .sqrt(),
        v_f_mps: l.hypot(m),
        mu_deg: m.atan2(l).to_degrees(),
        r_m: r,
        track_covariance,
        sigma_v_f_mps: yc[(0, 0)].max(0.0).sqrt(),
        sigma_mu_deg: yc[(1, 1)].max(0.0).sqrt(),
        sigma_r_m: yc[(2, 2)].max(0.0).sqrt(),
        y0_at_x0_m: y0 - x0 * m / l,
        sigma_y0_at_x0_m: y0_var.max(0.0).sqrt(),
    })
}

/// The bound of scenario `s` at its threshold, with one common amplitude and the beam
/// width known (the model radnav simulates). For an orbit scenario it is the bound of
/// the tangent straight pass (the orbit's curvature is a model error, not noise).
pub fn scenario_bound(s: &Scenario) -> Result<PassBound, SignalError> {
    let pass = StraightPass::from_scenario(s)?;
    pass_bound(&pass, s.processing.threshold, CrbOptions::default())
}

/// The bound of scenario `s` at each of `thresholds`, its window widened as the threshold
/// studies widen it ([`crate::analysis::with_window_for`]); an error per threshold where
/// a channel is not crossed.
pub fn threshold_curve(
    s: &Scenario,
    thresholds: &[f64],
) -> Vec<(f64, Result<PassBound, SignalError>)> {
    thresholds
        .iter()
        .map(|&th| {
            let b = crate::analysis::with_window_for(s, th).and_then(|w| scenario_bound(&w));
            (th, b)
        })
        .collect()
}
