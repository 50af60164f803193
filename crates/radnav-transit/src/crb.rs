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

// Index loops read like the matrix algebra they implement.
#![allow(clippy::needless_range_loop)]

use radnav_estimation::nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::echo::{angle_between, BeamPattern, Illumination, AIRY_U_HALF_POWER};
use crate::geometry::Channel;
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

// ------------------------------------------------------------------------------------
// Patterns with their derivatives

/// J_n(x) by its power series (|x| < 12) or Hankel's asymptotic expansion (beyond).
pub fn bessel_j(n: u32, x: f64) -> f64 {
    let ax = x.abs();
    let v = if ax < 12.0 {
        let h = 0.5 * ax;
        let mut term = h.powi(n as i32) / (1..=n).map(f64::from).product::<f64>();
        let mut sum = term;
        for k in 0..80 {
            let kf = k as f64;
            term *= -h * h / ((kf + 1.0) * (kf + 1.0 + n as f64));
            sum += term;
            if term.abs() < 1e-17 * sum.abs().max(1e-300) {
                break;
            }
        }
        sum
    } else {
        let mu = 4.0 * (n as f64).powi(2);
        let z = 8.0 * ax;
        let (mut p, mut q) = (0.0, 0.0);
        let mut term = 1.0;
        for k in 0..8 {
            // term = Π_{j<k} (μ − (2j+1)²) / (k!·z^k)
            if k % 2 == 0 {
                p += if k % 4 == 0 { term } else { -term };
            } else {
                q += if k % 4 == 1 { term } else { -term };
            }
            let o = (2 * k + 1) as f64;
            term *= (mu - o * o) / ((k + 1) as f64 * z);
        }
        let chi = ax - (0.5 * n as f64 + 0.25) * std::f64::consts::PI;
        (2.0 / (std::f64::consts::PI * ax)).sqrt() * (p * chi.cos() - q * chi.sin())
    };
    if x < 0.0 && n % 2 == 1 {
        -v
    } else {
        v
    }
}

/// g(θ; w), (dg/dθ)/sin θ and ∂g/∂w of a pattern of width `w` at the angle `th` (≥ 0).
fn pattern_derivs(p: BeamPattern, w: f64, th: f64) -> (f64, f64, f64) {
    let th_over_sin = if th < 1e-8 { 1.0 } else { th / th.sin() };
    match p {
        BeamPattern::Gaussian { .. } => {
            let c = 2.0 * std::f64::consts::LN_2;
            let g = (-c * (th / w).powi(2)).exp();
            (
                g,
                -2.0 * c * g / (w * w) * th_over_sin,
                2.0 * c * th * th / (w * w * w) * g,
            )
        }
        BeamPattern::Airy { .. } => {
            let k = 2.0 * AIRY_U_HALF_POWER;
            let u = k * th / w;
            let (g, j2_over_u2) = if u < 1e-4 {
                (1.0 - u * u / 8.0, 1.0 / 8.0 - u * u / 96.0)
            } else {
                (2.0 * bessel_j(1, u) / u, bessel_j(2, u) / (u * u))
            };
            // dg/du = −2·J₂(u)/u, du/dθ = k/w, du/dw = −u/w.
            (
                g,
                -2.0 * j2_over_u2 * (k / w).powi(2) * th_over_sin,
                2.0 * j2_over_u2 * u * u / w,
            )
        }
    }
}

/// g at angle `th` between r and `axis`, and ∂g/∂r; ∂g/∂w.
fn beam_gain(p: BeamPattern, w: f64, r: [f64; 3], axis: [f64; 3]) -> (f64, [f64; 3], f64) {
    let th = angle_between(r, axis);
    let (g, h, dw) = pattern_derivs(p, w, th);
    let rn = norm(r);
    let an = norm(axis);
    let c = th.cos();
    // ∂θ/∂r = −(â − cos θ·r̂)/(|r| sin θ), so ∂g/∂r = −h·(â − cos θ·r̂)/|r|.
    let d: [f64; 3] = core::array::from_fn(|j| -h * (axis[j] / an - c * r[j] / rn) / rn);
    (g, d, dw)
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

// ------------------------------------------------------------------------------------
// The signal model

/// The parametrised signal model of a straight pass.
#[derive(Debug, Clone, Copy)]
pub struct SignalModel<'a> {
    /// The pass (beams, D, V_D, echo model, sampling; its track and amplitude are the
    /// true θ).
    pub pass: &'a StraightPass,
    /// What is unknown.
    pub options: CrbOptions,
}

const CHANNELS: [Channel; 3] = Channel::ALL;

impl<'a> SignalModel<'a> {
    /// The model of `pass` with the unknowns of `options`.
    pub fn new(pass: &'a StraightPass, options: CrbOptions) -> Self {
        Self { pass, options }
    }

    /// The true θ of the pass.
    pub fn truth(&self) -> Vec<f64> {
        let p = self.pass;
        let mut v = vec![
            p.point_m[0],
            p.point_m[1],
            p.velocity_mps[0],
            p.velocity_mps[1],
        ];
        v.extend(std::iter::repeat_n(
            p.echo.amplitude,
            self.options.n_amplitudes(),
        ));
        if self.options.estimate_beam_width {
            v.push(p.echo.receive.theta_3db_rad());
        }
        v
    }

    fn width(&self, th: &[f64]) -> f64 {
        match self.options.width_index() {
            Some(i) => th[i],
            None => self.pass.echo.receive.theta_3db_rad(),
        }
    }

    fn position(&self, th: &[f64], t: f64) -> [f64; 3] {
        [
            th[0] + th[2] * t,
            th[1] + th[3] * t,
            self.pass.slant_range_m + self.pass.radial_velocity_mps * t,
        ]
    }

    /// s_i(t; θ), its gradient ∇_θ s (written into `grad`, length n_params) and its time
    /// derivative ṡ.
    pub fn eval(&self, ch: usize, t: f64, th: &[f64], grad: &mut [f64]) -> (f64, f64) {
        let p = self.pass;
        let w = self.width(th);
        let r = self.position(th, t);
        let axis = p.beam_axis(CHANNELS[ch]);
        let (g, dg, dgw) = beam_gain(p.echo.receive, w, r, axis);
        let (gt, dgt) = match p.echo.transmit {
            Illumination::Even => (1.0, [0.0; 3]),
            Illumination::Pattern(tp) => {
                let (gt, d, _) = beam_gain(tp, tp.theta_3db_rad(), r, [0.0, 0.0, 1.0]);
                (gt, d)
            }
        };
        let ai = self.options.amp_index(ch);
        let a = th[ai];
        let ds: [f64; 3] = core::array::from_fn(|j| a * (gt * dg[j] + g * dgt[j]));
        grad.iter_mut().for_each(|v| *v = 0.0);
        grad[0] = ds[0];
        grad[1] = ds[1];
        grad[2] = ds[0] * t;
        grad[3] = ds[1] * t;
        grad[ai] = gt * g;
        if let Some(wi) = self.options.width_index() {
            grad[wi] = a * gt * dgw;
        }
        let s_dot = ds[0] * th[2] + ds[1] * th[3] + ds[2] * p.radial_velocity_mps;
        (a * gt * g, s_dot)
    }

    fn value(&self, ch: usize, t: f64, th: &[f64]) -> f64 {
        let mut g = vec![0.0; self.options.n_params()];
        self.eval(ch, t, th, &mut g).0
    }

    /// I(θ) = Σ ∇s ∇sᵀ / σ² over the three channels' samples.
    pub fn fisher(&self, th: &[f64]) -> DMatrix<f64> {
        let n = self.options.n_params();
        let mut info = DMatrix::<f64>::zeros(n, n);
        let mut g = vec![0.0; n];
        for ch in 0..3 {
            for k in 0..self.pass.samples {
                self.eval(ch, self.pass.time_s(k), th, &mut g);
                for a in 0..n {
                    for b in 0..=a {
                        info[(a, b)] += g[a] * g[b];
                    }
                }
            }
        }
        let s2 = self.pass.echo.noise_sigma.powi(2);
        for a in 0..n {
            for b in 0..=a {
                let v = info[(a, b)] / s2;
                info[(a, b)] = v;
                info[(b, a)] = v;
            }
        }
        info
    }

    /// The peak P over channels and time in the window: (P, channel, time).
    pub fn peak(&self, th: &[f64]) -> (f64, usize, f64) {
        let p = self.pass;
        let mut best = (f64::NEG_INFINITY, 0usize, 0usize);
        for k in 0..p.samples {
            for ch in 0..3 {
                let v = self.value(ch, p.time_s(k), th);
                if v > best.0 {
                    best = (v, ch, k);
                }
            }
        }
        let (_, ch, k) = best;
        let t = p.time_s(k);
        let tm = crate::pass::golden_section_max(|x| self.value(ch, x, th), t - p.dt_s, t + p.dt_s);
        (self.value(ch, tm, th).max(best.0), ch, tm)
    }

    /// The crossing times of level `f`·P: per channel the first rising and the last
    /// falling crossing in the window (as the truth of [`crate::pass`]).
    pub fn times(&self, th: &[f64], f: f64) -> Result<[f64; 6], SignalError> {
        let p = self.pass;
        let level = f * self.peak(th).0;
        let mut out = [0.0; 6];
        for ch in 0..3 {
            let fun = |t: f64| self.value(ch, t, th) - level;
            let (mut entry, mut exit) = (None, None);
            let mut prev = fun(p.time_s(0));
            for k in 1..p.samples {
                let (t0, t1) = (p.time_s(k - 1), p.time_s(k));
                let cur = fun(t1);
                if prev < 0.0 && cur >= 0.0 && entry.is_none() {
                    entry = Some(bisect(&fun, t0, t1));
                }
                if prev >= 0.0 && cur < 0.0 {
                    exit = Some(bisect(&fun, t0, t1));
                }
                prev = cur;
            }
            match (entry, exit) {
                (Some(a), Some(e)) => {
                    out[2 * ch] = a;
                    out[2 * ch + 1] = e;
                }
                _ => {
                    return Err(failed(
                        "crb",
                        format!(
                            "channel {}: the model pulse does not rise above and fall below the threshold inside the window",
                            ch + 1
                        ),
                    ))
                }
            }
        }
        Ok(out)
    }

    /// Gradients of the six crossing times at level `f`·P (rows), with the times.
    pub fn times_gradient(
        &self,
        th: &[f64],
        f: f64,
    ) -> Result<([f64; 6], DMatrix<f64>), SignalError> {
        let n = self.options.n_params();
        let times = self.times(th, f)?;
        let (_, pch, pt) = self.peak(th);
        let mut gp = vec![0.0; n];
        self.eval(pch, pt, th, &mut gp);
        let mut jac = DMatrix::<f64>::zeros(6, n);
        let mut g = vec![0.0; n];
        for k in 0..6 {
            let (_, sdot) = self.eval(k / 2, times[k], th, &mut g);
            if sdot.abs() < 1e-300 || !sdot.is_finite() {
                return Err(failed(
                    "crb",
                    format!("crossing {k}: the pulse is flat at the threshold"),
                ));
            }
            for a in 0..n {
                jac[(k, a)] = -(g[a] - f * gp[a]) / sdot;
            }
        }
        Ok((times, jac))
    }

    /// R = D·tan θ_R with g(θ_R) = f·P/A of the peak channel, and its gradient.
    pub fn radius(&self, th: &[f64], f: f64) -> Result<(f64, Vec<f64>), SignalError> {
        let n = self.options.n_params();
        let p = self.pass;
        let w = self.width(th);
        let (peak, pch, pt) = self.peak(th);
        let mut gp = vec![0.0; n];
        self.eval(pch, pt, th, &mut gp);
        let ai = self.options.amp_index(pch);
        let a = th[ai];
        let rho = peak / a;
        // ∇ρ = (∇P − ρ·e_A)/A.
        let mut drho: Vec<f64> = gp.iter().map(|v| v / a).collect();
        drho[ai] -= rho / a;
        let target = f * rho;
        let fun = |x: f64| pattern_derivs(p.echo.receive, w, x).0 - target;
        let th_r = bisect(&fun, 0.0, 1.2 * w);
        let (_, h, dgw) = pattern_derivs(p.echo.receive, w, th_r);
        let dg_dth = h * th_r.sin();
        if dg_dth.abs() < 1e-300 {
            return Err(failed("crb", "the pattern is flat at the threshold radius"));
        }
        let d = p.slant_range_m;
        let sec2 = 1.0 / th_r.cos().powi(2);
        let mut grad: Vec<f64> = drho.iter().map(|v| d * sec2 * f * v / dg_dth).collect();
        if let Some(wi) = self.options.width_index() {
            grad[wi] -= d * sec2 * dgw / dg_dth;
        }
        Ok((d * th_r.tan(), grad))
    }
}

/// A root of `f` in [lo, hi] by bisection (f(lo), f(hi) of opposite sign or zero).
fn bisect(f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let neg_lo = f(lo) < 0.0;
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

// ------------------------------------------------------------------------------------
// The reference estimator

/// ln I₀(x) and I₁(x)/I₀(x) for x ≥ 0 (power series to 50, asymptotic expansion beyond).
fn bessel_i_log0_ratio(x: f64) -> (f64, f64) {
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

// ------------------------------------------------------------------------------------
// Efficiency of an estimator over Monte Carlo passes

/// Each estimate's RMS error over its bound σ (≈ 1 for an efficient unbiased estimator;
/// a biased one may fall below 1, the bound holding for unbiased estimators only).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Efficiency {
    /// Passes compared.
    pub n: usize,
    /// RMS error of the six crossing times (pooled) over the RMS of their bound σ.
    pub times: Option<f64>,
    /// RMS error of V_f over its bound σ.
    pub v_f: Option<f64>,
    /// RMS error of μ over its bound σ.
    pub mu: Option<f64>,
    /// RMS error of R over its bound σ.
    pub r: Option<f64>,
}

/// Accumulates squared errors for an [`Efficiency`].
#[derive(Debug, Clone, Default)]
pub struct EfficiencyAcc {
    t2: f64,
    v2: f64,
    mu2: f64,
    r2: f64,
    n: usize,
}

impl EfficiencyAcc {
    /// Add one pass's errors: times (s), V_f (m/s), μ (deg), R (m).
    pub fn push(&mut self, times_err_s: &[f64; 6], v_f_err: f64, mu_err_deg: f64, r_err: f64) {
        self.t2 += times_err_s.iter().map(|e| e * e).sum::<f64>();
        self.v2 += v_f_err * v_f_err;
        self.mu2 += mu_err_deg * mu_err_deg;
        self.r2 += r_err * r_err;
        self.n += 1;
    }
    /// RMS errors over `bound`'s σ (`None` without passes or without a bound).
    pub fn stats(&self, bound: Option<&PassBound>) -> Efficiency {
        let n = self.n;
        let ratio = |s2: f64, k: usize, sigma: f64| {
            (n > 0 && sigma > 0.0).then(|| (s2 / (n * k) as f64).sqrt() / sigma)
        };
        match bound {
            Some(b) => Efficiency {
                n,
                times: ratio(self.t2, 6, b.times_sigma_rms_s),
                v_f: ratio(self.v2, 1, b.sigma_v_f_mps),
                mu: ratio(self.mu2, 1, b.sigma_mu_deg),
                r: ratio(self.r2, 1, b.sigma_r_m),
            },
            None => Efficiency {
                n,
                ..Efficiency::default()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::echo::{bessel_j1, EchoModel};

    fn paper() -> (Scenario, StraightPass) {
        let s = Scenario::paper();
        let p = StraightPass::from_scenario(&s).unwrap();
        (s, p)
    }

    /// The paper pass with an Airy receive pattern and a Gaussian transmit pattern (both
    /// derivative branches, and the illumination term).
    fn airy_lit() -> StraightPass {
        let (_, mut p) = paper();
        let w = 1f64.to_radians();
        p.echo = EchoModel::new(
            BeamPattern::airy(w).unwrap(),
            Illumination::Pattern(BeamPattern::gaussian(2.0 * w).unwrap()),
            14.0,
            1.0,
        )
        .unwrap();
        p
    }

    /// θ = (X0, Y0, l, m, A, w) written into a copy of the pass.
    fn with_params(p: &StraightPass, th: &[f64]) -> StraightPass {
        let mut q = *p;
        q.point_m = [th[0], th[1]];
        q.velocity_mps = [th[2], th[3]];
        q.echo.amplitude = th[4];
        q.echo.receive = match p.echo.receive {
            BeamPattern::Gaussian { .. } => BeamPattern::gaussian(th[5]).unwrap(),
            BeamPattern::Airy { .. } => BeamPattern::airy(th[5]).unwrap(),
        };
        q
    }

    const WIDTH: CrbOptions = CrbOptions {
        amplitudes: Amplitudes::Common,
        estimate_beam_width: true,
    };

    fn steps(th: &[f64]) -> Vec<f64> {
        // 1 m, 1 mm/s-ish, 1e-5 relative of the amplitude and width.
        vec![1.0, 1.0, 0.01, 0.01, 1e-5 * th[4], 1e-6 * th[5]]
    }

    #[test]
    fn bessel_functions_match_tabulated_values() {
        // Abramowitz & Stegun table 9.1; J₂ = 2J₁/x − J₀.
        for (n, x, v) in [
            (0, 1.0, 0.765_197_686_557_966_6),
            (2, 1.0, 0.114_903_484_931_900_5),
            (0, 5.0, -0.177_596_771_314_338_3),
            (0, 15.0, -0.014_224_472_826_780_77),
            (2, 15.0, 0.041_571_677_975_253_06),
        ] {
            assert!(
                (bessel_j(n, x) - v).abs() < 1e-9,
                "J{n}({x}) = {}",
                bessel_j(n, x)
            );
        }
        // echo's J₁ truncates the asymptotic series after four terms (≈1e-8 at x = 12).
        for (x, tol) in [
            (0.3, 1e-12),
            (2.0, 1e-12),
            (7.0, 1e-12),
            (11.9, 1e-12),
            (12.1, 3e-8),
            (20.0, 1e-9),
            (-3.0, 1e-12),
        ] {
            assert!(
                (bessel_j(1, x) - bessel_j1(x)).abs() < tol,
                "{x}: {}",
                bessel_j(1, x) - bessel_j1(x)
            );
        }
        // I₀(1) = 1.2660658777520082, I₁(1) = 0.5651591039924851.
        let (l0, r) = bessel_i_log0_ratio(1.0);
        assert!((l0 - 1.266_065_877_752_008_2f64.ln()).abs() < 1e-13);
        assert!((r - 0.565_159_103_992_485_1 / 1.266_065_877_752_008_2).abs() < 1e-13);
        // The two branches meet at 50.
        let (a, b) = (bessel_i_log0_ratio(50.0), bessel_i_log0_ratio(50.000_001));
        assert!(
            (a.0 - b.0).abs() < 1e-5 && (a.1 - b.1).abs() < 1e-9,
            "{a:?} {b:?}"
        );
    }

    #[test]
    fn model_is_the_simulated_signal_and_its_truth() {
        for p in [paper().1, airy_lit()] {
            let m = SignalModel::new(&p, WIDTH);
            let th = m.truth();
            let mut g = vec![0.0; th.len()];
            for ch in 0..3 {
                for t in [-3.1, -0.7, 0.0, 0.4, 2.9] {
                    let (s, _) = m.eval(ch, t, &th, &mut g);
                    let want = p.noise_free(CHANNELS[ch], t);
                    assert!((s - want).abs() < 1e-12 * p.echo.amplitude, "{s} {want}");
                }
            }
            let (peak, _, _) = m.peak(&th);
            assert!((peak - p.peak()).abs() < 1e-9 * peak);
            let times = m.times(&th, 0.5).unwrap();
            let want = p.noise_free_times(0.5 * p.peak()).unwrap();
            for k in 0..6 {
                assert!((times[k] - want[k]).abs() < 1e-9, "{k}");
            }
            let (r, _) = m.radius(&th, 0.5).unwrap();
            assert!((r - p.radius_at(0.5 * p.peak())).abs() < 1e-6, "{r}");
        }
    }

    /// ∇s and I(θ) against central differences of the simulation's own noise-free
    /// signal (`StraightPass::noise_free` with θ written into the pass).
    #[test]
    fn fisher_information_matches_finite_differences() {
        for p in [paper().1, airy_lit()] {
            let m = SignalModel::new(&p, WIDTH);
            let th = m.truth();
            let n = th.len();
            let h = steps(&th);
            let info = m.fisher(&th);
            let mut num = DMatrix::<f64>::zeros(n, n);
            let mut g = vec![0.0; n];
            for ch in 0..3 {
                for k in 0..p.samples {
                    let t = p.time_s(k);
                    let fd: Vec<f64> = (0..n)
                        .map(|a| {
                            let (mut hi, mut lo) = (th.clone(), th.clone());
                            hi[a] += h[a];
                            lo[a] -= h[a];
                            (with_params(&p, &hi).noise_free(CHANNELS[ch], t)
                                - with_params(&p, &lo).noise_free(CHANNELS[ch], t))
                                / (2.0 * h[a])
                        })
                        .collect();
                    if k % 97 == 0 {
                        let (_, sdot) = m.eval(ch, t, &th, &mut g);
                        let dt = 1e-4;
                        let fdt = (p.noise_free(CHANNELS[ch], t + dt)
                            - p.noise_free(CHANNELS[ch], t - dt))
                            / (2.0 * dt);
                        assert!((sdot - fdt).abs() < 1e-6 * p.echo.amplitude, "{sdot} {fdt}");
                    }
                    for a in 0..n {
                        for b in 0..n {
                            num[(a, b)] += fd[a] * fd[b];
                        }
                    }
                }
            }
            num /= p.echo.noise_sigma.powi(2);
            for a in 0..n {
                for b in 0..n {
                    let scale = (info[(a, a)] * info[(b, b)]).sqrt();
                    assert!(
                        (info[(a, b)] - num[(a, b)]).abs() < 1e-6 * scale,
                        "I[{a}][{b}] = {} vs {}",
                        info[(a, b)],
                        num[(a, b)]
                    );
                }
            }
        }
    }

    #[test]
    fn crossing_time_and_radius_gradients_match_finite_differences() {
        for opts in [
            WIDTH,
            CrbOptions {
                amplitudes: Amplitudes::PerChannel,
                estimate_beam_width: false,
            },
        ] {
            for p in [paper().1, airy_lit()] {
                let m = SignalModel::new(&p, opts);
                let th = m.truth();
                let (_, jac) = m.times_gradient(&th, 0.5).unwrap();
                let (_, rg) = m.radius(&th, 0.5).unwrap();
                for a in 0..th.len() {
                    let h = if a < 4 {
                        [1.0, 1.0, 0.01, 0.01][a]
                    } else {
                        1e-6 * th[a].abs()
                    };
                    let (mut hi, mut lo) = (th.clone(), th.clone());
                    hi[a] += h;
                    lo[a] -= h;
                    let (t1, t0) = (m.times(&hi, 0.5).unwrap(), m.times(&lo, 0.5).unwrap());
                    for k in 0..6 {
                        let fd = (t1[k] - t0[k]) / (2.0 * h);
                        let tol = 1e-5 * jac.row(k).amax() + 1e-9;
                        assert!(
                            (jac[(k, a)] - fd).abs() < tol,
                            "t{k}/θ{a}: {} vs {fd}",
                            jac[(k, a)]
                        );
                    }
                    let fd =
                        (m.radius(&hi, 0.5).unwrap().0 - m.radius(&lo, 0.5).unwrap().0) / (2.0 * h);
                    let tol = 1e-5 * rg.iter().fold(0.0f64, |x, v| x.max(v.abs())) + 1e-9;
                    assert!((rg[a] - fd).abs() < tol, "R/θ{a}: {} vs {fd}", rg[a]);
                }
            }
        }
    }

    #[test]
    fn efficiency_by_hand_and_in_the_monte_carlo() {
        let (s, _) = paper();
        let b = scenario_bound(&s).unwrap();
        let mut acc = EfficiencyAcc::default();
        // Times 2σ on one pass, 0 on the other: √(24σ²/12)/σ = √2; V_f 3σ and σ: √5;
        // μ ±σ: 1; R exact: 0.
        acc.push(
            &[2.0 * b.times_sigma_rms_s; 6],
            3.0 * b.sigma_v_f_mps,
            -b.sigma_mu_deg,
            0.0,
        );
        acc.push(&[0.0; 6], b.sigma_v_f_mps, b.sigma_mu_deg, 0.0);
        let e = acc.stats(Some(&b));
        assert_eq!(e.n, 2);
        assert!((e.times.unwrap() - 2f64.sqrt()).abs() < 1e-12);
        assert!((e.v_f.unwrap() - 5f64.sqrt()).abs() < 1e-12);
        assert!((e.mu.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(e.r, Some(0.0));
        let none = acc.stats(None);
        assert_eq!((none.n, none.times, none.v_f), (2, None, None));
        assert_eq!(EfficiencyAcc::default().stats(Some(&b)).times, None);
        // The Monte Carlo carries the scenario's bound and each filter's ratios.
        let params = crate::montecarlo::MonteCarloParams::from_scenario(&s).unwrap();
        let sum = crate::montecarlo::run(
            &params,
            2,
            3,
            &[crate::chain::FilterKind::NarrowRts],
            |_| {},
        )
        .unwrap();
        assert_eq!(sum.crb.as_ref(), Some(&b));
        assert_eq!(sum.crb_error, None);
        let f = &sum.filters["narrow-rts"];
        assert_eq!(f.efficiency.n, 2);
        for v in [
            f.efficiency.times,
            f.efficiency.v_f,
            f.efficiency.mu,
            f.efficiency.r,
        ] {
            assert!(
                v.is_some_and(|v| v.is_finite() && v > 0.0),
                "{:?}",
                f.efficiency
            );
        }
        // V_f's ratio is its relative RMS error over the relative bound.
        let want = f.v_f_rel_err_rms * b.v_f_mps / b.sigma_v_f_mps;
        assert!((f.efficiency.v_f.unwrap() - want).abs() < 1e-9 * want);
    }

    #[test]
    fn threshold_curve_is_the_bound_of_the_widened_scenario() {
        let (s, _) = paper();
        let c = threshold_curve(&s, &[0.5, 0.3, 0.95]);
        assert_eq!(c[0].1.as_ref().unwrap(), &scenario_bound(&s).unwrap());
        let w = crate::analysis::with_window_for(&s, 0.3).unwrap();
        assert!(w.pass.t_end_s > s.pass.t_end_s);
        assert_eq!(c[1].1.as_ref().unwrap(), &scenario_bound(&w).unwrap());
        // At 0.95 the contour no longer reaches the track on some channel.
        assert!(c[2].1.is_err());
    }

    #[test]
    fn bad_inputs_are_errors_naming_them() {
        let (_, p) = paper();
        let opts = CrbOptions::default();
        let th = SignalModel::new(&p, opts).truth();
        let ch = vec![0.0; p.samples];
        let short = vec![0.0; p.samples - 1];
        let e = ml_fit(&p, [&ch, &short, &ch], 0.5, opts, &th).unwrap_err();
        assert!(e.to_string().contains("channel 2"), "{e}");
        let e = ml_fit(&p, [&ch, &ch, &ch], 0.5, opts, &th[..4]).unwrap_err();
        assert!(e.to_string().contains("expected 5 parameters"), "{e}");
        let e = pass_bound(&p, 0.0, opts).unwrap_err();
        assert!(e.to_string().contains("threshold"), "{e}");
        // A window that misses the pulses: no crossing, an error naming the channel.
        let mut q = p;
        q.t_start_s = 10.0;
        let e = pass_bound(&q, 0.5, opts).unwrap_err();
        assert!(e.to_string().contains("channel"), "{e}");
    }

    fn sigmas(b: &PassBound) -> Vec<f64> {
        let mut v = b.times_sigma_s.to_vec();
        v.extend([b.sigma_v_f_mps, b.sigma_mu_deg, b.sigma_r_m]);
        v.extend(b.durations_rel_sigma);
        v.push(b.sigma_y0_at_x0_m);
        v
    }

    #[test]
    fn bound_scales_as_sigma_and_as_one_over_root_sample_rate() {
        let (s, p) = paper();
        let th = s.processing.threshold;
        let base = sigmas(&pass_bound(&p, th, CrbOptions::default()).unwrap());
        assert!(base.iter().all(|v| v.is_finite() && *v > 0.0), "{base:?}");
        // Twice the noise at the same amplitude: every σ doubles (exactly: I ∝ 1/σ²).
        let mut q = p;
        q.echo.noise_sigma *= 2.0;
        let b2 = sigmas(&pass_bound(&q, th, CrbOptions::default()).unwrap());
        for (a, b) in base.iter().zip(&b2) {
            assert!((b / a - 2.0).abs() < 1e-9, "{a} {b}");
        }
        // Four times the sample rate over the same window: half the σ (dense sampling,
        // the sum becomes f_s × an integral).
        let mut q = p;
        q.dt_s = p.dt_s / 4.0;
        q.samples = (p.samples - 1) * 4 + 1;
        let b4 = sigmas(&pass_bound(&q, th, CrbOptions::default()).unwrap());
        for (a, b) in base.iter().zip(&b4) {
            assert!((b / a - 0.5).abs() < 0.005, "{a} {b}");
        }
        // More unknowns never lower the bound.
        for opts in [
            WIDTH,
            CrbOptions {
                amplitudes: Amplitudes::PerChannel,
                estimate_beam_width: true,
            },
        ] {
            let b = sigmas(&pass_bound(&p, th, opts).unwrap());
            for (a, b) in base.iter().zip(&b) {
                assert!(*b >= a * (1.0 - 1e-9), "{opts:?}: {a} {b}");
            }
        }
        assert!(pass_bound(&p, 1.0, CrbOptions::default()).is_err());
    }
}

#[cfg(test)]
mod efficiency_tests {
    use super::*;
    use crate::chain::{process, ChainConfig, FilterKind};

    /// Start of the ML fit from a product filter's track (narrow-rts): the track at
    /// t = 0 and the amplitude from the filtered peak over the start's geometric peak.
    fn start_from_chain(model: &SignalModel, ch: [&[f64]; 3], s: &Scenario) -> Vec<f64> {
        let p = model.pass;
        let cfg = ChainConfig::from_scenario(s);
        let out = process(
            ch,
            p.t_start_s,
            p.dt_s,
            p.offsets,
            FilterKind::NarrowRts,
            &cfg,
        )
        .unwrap();
        let tr = out.track;
        let mut th = vec![
            tr.x0_m - tr.l_mps * tr.t0_s,
            tr.y0_m - tr.m_mps * tr.t0_s,
            tr.l_mps,
            tr.m_mps,
            1.0,
        ];
        th[4] = out.peak / model.peak(&th).0;
        th
    }

    /// The ML fit's RMS errors over 200 passes at SNR 140 (ten times `paper`'s) against
    /// the bound: within 15 % for each crossing time, V_f, μ and R. The tolerance is
    /// statistical: a sample RMS of N Gaussian errors has a relative standard error of
    /// 1/√(2N) = 5 % at N = 200, so 15 % is three standard errors; the ML's own excess
    /// at this SNR (the Rician envelope's information loss, second-order bias) is far
    /// smaller. An estimator 20 % worse than the bound, or a bound 20 % off, fails it.
    /// Per quantity (t_A … t_F, V_f, μ, R): (name, RMS error, mean error, bound σ) of the
    /// ML fit over `n` passes of `paper` at `snr_factor` × its SNR, seed `seed`.
    fn ml_errors(snr_factor: f64, n: u64, seed: u64) -> Vec<(String, f64, f64, f64)> {
        let mut s = Scenario::paper();
        s.signal.snr *= snr_factor;
        let p = StraightPass::from_scenario(&s).unwrap();
        let f = s.processing.threshold;
        let opts = CrbOptions::default();
        let b = pass_bound(&p, f, opts).unwrap();
        let model = SignalModel::new(&p, opts);
        let (mut t2, mut t1) = ([0.0; 6], [0.0; 6]);
        let (mut y2, mut y1) = ([0.0; 3], [0.0; 3]);
        for i in 0..n {
            let sim = p.simulate(seed, i, f, 0.0, 0.0).unwrap();
            let ch = [
                &sim.channels[0][..],
                &sim.channels[1][..],
                &sim.channels[2][..],
            ];
            let start = start_from_chain(&model, ch, &s);
            let fit = ml_fit(&p, ch, f, opts, &start).unwrap();
            let tr = &sim.truth;
            for k in 0..6 {
                let e = fit.times_s[k] - tr.times_s[k];
                t2[k] += e * e;
                t1[k] += e;
            }
            let e = [
                fit.v_f_mps - tr.v_f_mps,
                crate::montecarlo::wrap_deg(fit.mu_deg - tr.mu_deg),
                fit.r_m - tr.r_m,
            ];
            for j in 0..3 {
                y2[j] += e[j] * e[j];
                y1[j] += e[j];
            }
        }
        let nf = n as f64;
        let mut out: Vec<(String, f64, f64, f64)> = (0..6)
            .map(|k| {
                (
                    format!("t_{}", crate::geometry::letter(k)),
                    (t2[k] / nf).sqrt(),
                    t1[k] / nf,
                    b.times_sigma_s[k],
                )
            })
            .collect();
        for (j, (name, sigma)) in [
            ("V_f", b.sigma_v_f_mps),
            ("mu", b.sigma_mu_deg),
            ("R", b.sigma_r_m),
        ]
        .into_iter()
        .enumerate()
        {
            out.push((name.to_string(), (y2[j] / nf).sqrt(), y1[j] / nf, sigma));
        }
        out
    }

    /// The ML fit's RMS errors over 200 passes at SNR 140 (ten times `paper`'s) against
    /// the bound: within 15 % for each crossing time, V_f, μ and R, and each mean error
    /// within three standard errors of zero. The tolerance is statistical: a sample RMS of
    /// N Gaussian errors has a relative standard error of 1/√(2N) = 5 % at N = 200, so
    /// 15 % is three standard errors; the ML's own excess at this SNR (the Rician
    /// envelope's information loss, second-order bias) is far smaller. An estimator 20 %
    /// worse than the bound, or a bound 20 % off, fails it.
    #[test]
    fn ml_fit_attains_the_bound_at_high_snr() {
        let n = 200;
        let mut ok = true;
        let mut report = Vec::new();
        let errors = ml_errors(10.0, n, 41);
        for (name, rms, mean, sigma) in &errors {
            report.push(format!(
                "{name}: RMS/CRB {:.3}, mean/CRB {:+.3}",
                rms / sigma,
                mean / sigma
            ));
            ok &= (rms / sigma - 1.0).abs() <= 0.15 && mean.abs() <= 3.0 * rms / (n as f64).sqrt();
        }
        eprintln!("{}", report.join("\n"));
        assert!(ok, "{}", report.join("; "));
        // The criterion discriminates: against the bound of a model with the beam width
        // unknown (V_f's 2.8× larger) the same errors are far outside it.
        let mut s = Scenario::paper();
        s.signal.snr *= 10.0;
        let p = StraightPass::from_scenario(&s).unwrap();
        let wide = CrbOptions {
            amplitudes: Amplitudes::Common,
            estimate_beam_width: true,
        };
        let loose = pass_bound(&p, s.processing.threshold, wide).unwrap();
        let v_f_rms = errors.iter().find(|e| e.0 == "V_f").unwrap().1;
        let r = v_f_rms / loose.sigma_v_f_mps;
        assert!(r < 0.5, "{r}");
    }

    /// The same at `paper`'s own SNR (figures of docs/transit-crb.md): `cargo test -p
    /// radnav-transit --lib ml_fit_at_paper_snr -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn ml_fit_at_paper_snr() {
        for (name, rms, mean, sigma) in ml_errors(1.0, 200, 41) {
            println!(
                "{name}: RMS/CRB {:.3}, mean/CRB {:+.3}",
                rms / sigma,
                mean / sigma
            );
        }
    }
}

#[cfg(test)]
mod print_tests {
    use super::*;

    /// The figures of docs/transit-crb.md: `cargo test -p radnav-transit --lib
    /// print_paper_bound -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn print_paper_bound() {
        let s = Scenario::paper();
        for (snr, th) in [(14.0, 0.5), (140.0, 0.5), (14.0, 0.7), (56.0, 0.5)] {
            let mut s = s.clone();
            s.signal.snr = snr;
            let p = StraightPass::from_scenario(&s).unwrap();
            for opts in [
                CrbOptions::default(),
                CrbOptions {
                    amplitudes: Amplitudes::PerChannel,
                    estimate_beam_width: false,
                },
                CrbOptions {
                    amplitudes: Amplitudes::Common,
                    estimate_beam_width: true,
                },
            ] {
                let b = pass_bound(&p, th, opts).unwrap();
                println!(
                    "SNR {snr} th {th} {opts:?}: times σ {:.3e} (RMS; {:?}); duration rel {:.2e} (RMS); V_f {:.3} m/s ({:.2e}); μ {:.4} deg; R {:.2} m ({:.2e})",
                    b.times_sigma_rms_s,
                    b.times_sigma_s.map(|v| (v * 1e6).round() / 1e3),
                    b.duration_rel_sigma_rms,
                    b.sigma_v_f_mps,
                    b.sigma_v_f_mps / b.v_f_mps,
                    b.sigma_mu_deg,
                    b.sigma_r_m,
                    b.sigma_r_m / b.r_m
                );
            }
        }
    }
}
