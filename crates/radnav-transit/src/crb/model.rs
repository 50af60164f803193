//! The signal model of a straight pass: the beam patterns with their derivatives, the
//! expected envelope of each channel, its Fisher information, and the crossing times and
//! contour radius as functions of θ with their gradients.

use radnav_estimation::nalgebra::DMatrix;

use super::CrbOptions;
use crate::echo::{angle_between, BeamPattern, Illumination, AIRY_U_HALF_POWER};
use crate::geometry::Channel;
use crate::pass::StraightPass;
use crate::signal_error::{failed, SignalError};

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

pub(super) const CHANNELS: [Channel; 3] = Channel::ALL;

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
