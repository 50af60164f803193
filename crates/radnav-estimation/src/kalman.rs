//! A linear Kalman filter of fixed size (SPEC B.6): state dimension `N`, measurement
//! dimension `M`, both compile-time constants, so every step runs on stack matrices and
//! allocates nothing.
//!
//! Model (time-invariant, discrete):
//!
//! ```text
//! x(i) = Φ x(i−1) + w(i),   w ~ N(0, Q)
//! y(i) = H x(i)   + v(i),   v ~ N(0, R)
//! ```
//!
//! One step is a prediction followed by an update (SPEC B.6, eq. 15):
//!
//! ```text
//! x(i|i−1) = Φ x(i−1|i−1),           P(i|i−1) = Φ P(i−1|i−1) Φᵀ + Q
//! z(i)     = y(i) − H x(i|i−1),      P_z(i)   = H P(i|i−1) Hᵀ + R
//! K(i)     = P(i|i−1) Hᵀ P_z(i)⁻¹    (solved through the Cholesky factor of P_z, not inverted)
//! x(i|i)   = x(i|i−1) + K(i) z(i)
//! P(i|i)   = (I − K H) P(i|i−1) (I − K H)ᵀ + K R Kᵀ      (Joseph form)
//! ```
//!
//! Every step reports the innovation z, its covariance P_z, the normalised innovation
//! squared NIS = zᵀ P_z⁻¹ z and the Gaussian log-likelihood
//! ln N(z; 0, P_z) = −½ (NIS + ln det P_z + M ln 2π). The predicted and updated
//! covariances and P_z are checked for positive definiteness; when one stops being so the
//! step returns [`EstimationError::NotPositiveDefinite`] and the filter is left as it was
//! before the step.

use crate::error::{EstimationError, Param, Result};
use nalgebra::{Cholesky, SMatrix, SVector};

/// ln(2π).
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// A time-invariant linear Gaussian model: transition Φ (N×N), measurement matrix H (M×N),
/// process noise covariance Q (N×N, symmetric positive semi-definite) and measurement noise
/// covariance R (M×M, symmetric positive definite). Units are the caller's: for the
/// constant-velocity model of SPEC B.6 the state is [amplitude, amplitude per second].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearModel<const N: usize, const M: usize> {
    phi: SMatrix<f64, N, N>,
    h: SMatrix<f64, M, N>,
    q: SMatrix<f64, N, N>,
    r: SMatrix<f64, M, M>,
    /// H = [1, 0, …] (the first state is measured directly).
    h_is_e0: bool,
    /// N = 2 and Φ = [[1, φ₀₁], [0, 1]] (constant velocity).
    phi_is_cv: bool,
}

impl<const N: usize, const M: usize> LinearModel<N, M> {
    /// Build a model, checking that every entry is finite, that Q and R are symmetric, that
    /// Q is positive semi-definite and R positive definite.
    pub fn new(
        phi: SMatrix<f64, N, N>,
        h: SMatrix<f64, M, N>,
        q: SMatrix<f64, N, N>,
        r: SMatrix<f64, M, M>,
    ) -> Result<Self> {
        check_finite_matrix(Param::Phi, "transition matrix Φ", phi.as_slice())?;
        check_finite_matrix(Param::H, "measurement matrix H", h.as_slice())?;
        check_finite_matrix(Param::Q, "process noise Q", q.as_slice())?;
        check_finite_matrix(Param::R, "measurement noise R", r.as_slice())?;
        check_symmetric(Param::Q, &q)?;
        check_symmetric(Param::R, &r)?;
        if !is_positive_semidefinite(&q) {
            return Err(EstimationError::InvalidParameter {
                param: Param::Q,
                reason: format!("process noise covariance must be positive semi-definite, got {q}"),
            });
        }
        if !is_positive_definite(&r) {
            return Err(EstimationError::InvalidParameter {
                param: Param::R,
                reason: "measurement noise covariance R is not positive definite".into(),
            });
        }
        // Structure the hot paths exploit. Multiplying by 1 or 0 and adding ±0 are exact in
        // IEEE arithmetic, so the structured paths give the same numbers as the general ones
        // (test `structured_paths_are_exact`).
        let h_is_e0 = M == 1 && (0..N).all(|j| h[(0, j)] == if j == 0 { 1.0 } else { 0.0 });
        let phi_is_cv = N == 2 && phi[(0, 0)] == 1.0 && phi[(1, 0)] == 0.0 && phi[(1, 1)] == 1.0;
        Ok(Self {
            phi,
            h,
            q,
            r,
            h_is_e0,
            phi_is_cv,
        })
    }

    /// The same model without the structure flags (general code paths), for tests.
    #[cfg(test)]
    pub(crate) fn unstructured(mut self) -> Self {
        self.h_is_e0 = false;
        self.phi_is_cv = false;
        self
    }

    /// The transition matrix Φ.
    pub fn phi(&self) -> &SMatrix<f64, N, N> {
        &self.phi
    }
    /// The measurement matrix H.
    pub fn h(&self) -> &SMatrix<f64, M, N> {
        &self.h
    }
    /// The process noise covariance Q.
    pub fn q(&self) -> &SMatrix<f64, N, N> {
        &self.q
    }
    /// The measurement noise covariance R.
    pub fn r(&self) -> &SMatrix<f64, M, M> {
        &self.r
    }
}

/// The constant-velocity ("amplitude and rate") model of SPEC B.6:
///
/// ```text
/// Φ = [[1, h], [0, 1]],  H = [1, 0],  Q = q·[[h³/3, h²/2], [h²/2, h]],  R = r
/// ```
///
/// `h_s` is the sampling interval in seconds (> 0), `q` the spectral density of the white
/// noise driving the rate (≥ 0, amplitude²/s³), `r` the measurement noise variance σ² (> 0,
/// amplitude²). The same model serves a range/range-rate filter (Part A) with the state
/// [range_m, range_rate_mps].
///
/// ```
/// use radnav_estimation::kalman::constant_velocity;
/// let m = constant_velocity(0.01, 1.0, 0.1).unwrap();
/// assert_eq!(m.phi()[(0, 1)], 0.01);
/// assert!((m.q()[(0, 0)] - 1e-6 / 3.0).abs() < 1e-20);
/// ```
pub fn constant_velocity(h_s: f64, q: f64, r: f64) -> Result<LinearModel<2, 1>> {
    if !(h_s.is_finite() && h_s > 0.0) {
        return Err(EstimationError::InvalidParameter {
            param: Param::Dt,
            reason: format!("sampling interval must be finite and > 0, got {h_s}"),
        });
    }
    if !(q.is_finite() && q >= 0.0) {
        return Err(EstimationError::InvalidParameter {
            param: Param::Q,
            reason: format!("process noise density must be finite and >= 0, got {q}"),
        });
    }
    if !(r.is_finite() && r > 0.0) {
        return Err(EstimationError::InvalidParameter {
            param: Param::R,
            reason: format!("measurement noise variance must be finite and > 0, got {r}"),
        });
    }
    let h2 = h_s * h_s;
    let phi = SMatrix::<f64, 2, 2>::new(1.0, h_s, 0.0, 1.0);
    let hm = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    let qm = SMatrix::<f64, 2, 2>::new(h2 * h_s / 3.0, h2 / 2.0, h2 / 2.0, h_s) * q;
    let rm = SMatrix::<f64, 1, 1>::new(r);
    LinearModel::new(phi, hm, qm, rm)
}

/// What one update reports about the measurement it absorbed. The log-likelihood and
/// ln det P_z are methods (computed on demand: a logarithm costs as much as the rest of a
/// 2-state step, and Wald's test needs only one per sample for both filters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Innovation<const M: usize> {
    /// z = y − H x(i|i−1).
    pub z: SVector<f64, M>,
    /// P_z = H P(i|i−1) Hᵀ + R.
    pub s: SMatrix<f64, M, M>,
    /// det P_z (> 0).
    pub det_s: f64,
    /// Normalised innovation squared zᵀ P_z⁻¹ z (χ² with M degrees of freedom when the
    /// model is right).
    pub nis: f64,
}

impl<const M: usize> Innovation<M> {
    /// ln det P_z.
    #[inline]
    pub fn ln_det_s(&self) -> f64 {
        self.det_s.ln()
    }
    /// ln N(z; 0, P_z) = −½ (NIS + ln det P_z + M ln 2π).
    #[inline]
    pub fn log_likelihood(&self) -> f64 {
        -0.5 * (self.nis + self.ln_det_s() + M as f64 * LN_2PI)
    }
}

/// A Kalman filter over a [`LinearModel`], holding the current estimate x and its
/// covariance P. Cheap to copy (all stack matrices).
///
/// **Steady state.** The covariance recursion P(i−1|i−1) → P(i|i) does not depend on the
/// data. With a scalar measurement, when one [`step`](Self::step) returns exactly (bit for
/// bit) the covariance it started from, every later step would recompute the same
/// P(i|i−1), P_z and K; the filter then keeps them and updates only the state. The results
/// are identical to the full computation (the test `steady_state_shortcut_is_exact`
/// compares them bit for bit); it only saves time on long channels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanFilter<const N: usize, const M: usize> {
    model: LinearModel<N, M>,
    x: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
    steps: u64,
    steady: Option<Steady<N, M>>,
    shortcut: bool,
}

/// The mutable part of a [`KalmanFilter`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Snapshot<const N: usize, const M: usize> {
    x: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
    steps: u64,
    steady: Option<Steady<N, M>>,
}

/// The cached covariance-side quantities of a converged filter.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Steady<const N: usize, const M: usize> {
    k: SMatrix<f64, N, M>,
    s: SMatrix<f64, M, M>,
    inv_s: f64,
}

impl<const N: usize, const M: usize> KalmanFilter<N, M> {
    /// A filter starting from the estimate `x0` with covariance `p0` (symmetric positive
    /// definite).
    pub fn new(
        model: LinearModel<N, M>,
        x0: SVector<f64, N>,
        p0: SMatrix<f64, N, N>,
    ) -> Result<Self> {
        check_finite_matrix(Param::X0, "initial state x0", x0.as_slice())?;
        check_finite_matrix(Param::P0, "initial covariance P0", p0.as_slice())?;
        check_symmetric(Param::P0, &p0)?;
        if !is_positive_definite(&p0) {
            return Err(EstimationError::InvalidParameter {
                param: Param::P0,
                reason: "initial covariance P0 is not positive definite".into(),
            });
        }
        Ok(Self {
            model,
            x: x0,
            p: p0,
            steps: 0,
            steady: None,
            shortcut: true,
        })
    }

    /// The model.
    pub fn model(&self) -> &LinearModel<N, M> {
        &self.model
    }
    /// The current estimate x.
    pub fn state(&self) -> &SVector<f64, N> {
        &self.x
    }
    /// The covariance P of the current estimate.
    pub fn covariance(&self) -> &SMatrix<f64, N, N> {
        &self.p
    }
    /// Number of updates done so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Whether the covariance has reached its floating-point fixed point (see the type's
    /// docs), so steps update only the state.
    pub fn is_steady(&self) -> bool {
        self.steady.is_some()
    }

    /// Turn the steady-state shortcut off (every step recomputes the covariance; the
    /// results are the same, only slower). For benchmarks and tests.
    pub fn without_steady_shortcut(mut self) -> Self {
        self.shortcut = false;
        self.steady = None;
        self
    }

    /// Replace the estimate (used by the IMM mixing step). `p` is trusted to be symmetric
    /// positive definite; the next step checks it.
    pub(crate) fn set_estimate(&mut self, x: SVector<f64, N>, p: SMatrix<f64, N, N>) {
        self.x = x;
        self.p = p;
        self.steady = None;
    }

    /// The mutable part of the filter, to undo a step (the dual filter's transactions).
    #[inline]
    pub(crate) fn snapshot(&self) -> Snapshot<N, M> {
        Snapshot {
            x: self.x,
            p: self.p,
            steps: self.steps,
            steady: self.steady,
        }
    }

    /// Go back to a [`snapshot`](Self::snapshot).
    #[inline]
    pub(crate) fn restore(&mut self, s: Snapshot<N, M>) {
        self.x = s.x;
        self.p = s.p;
        self.steps = s.steps;
        self.steady = s.steady;
    }

    /// Count one more update (used when a step was computed outside the filter).
    pub(crate) fn bump_steps(&mut self) {
        self.steps += 1;
    }

    /// Time update: x ← Φ x, P ← Φ P Φᵀ + Q. Fails (leaving the filter unchanged) when the
    /// predicted covariance is not positive definite.
    pub fn predict(&mut self) -> Result<()> {
        let (x, p) = predict_raw(&self.model, &self.x, &self.p);
        if !is_positive_definite(&p) {
            return Err(EstimationError::NotPositiveDefinite {
                what: "predicted covariance",
                step: Some(self.steps),
            });
        }
        self.x = x;
        self.p = p;
        self.steady = None;
        Ok(())
    }

    /// Measurement update with `y` (Joseph form). Fails, leaving the filter unchanged, on a
    /// non-finite measurement or when P_z or the updated covariance is not positive definite.
    pub fn update(&mut self, y: &SVector<f64, M>) -> Result<Innovation<M>> {
        let u = update_raw(&self.model, &self.x, &self.p, y, self.steps)?;
        self.x = u.x;
        self.p = u.p;
        self.steps += 1;
        self.steady = None;
        Ok(u.innovation)
    }

    /// One full step: [`predict`](Self::predict) then [`update`](Self::update). On error the
    /// filter is left as it was before the step (the prediction is not kept either).
    #[inline(always)]
    pub fn step(&mut self, y: &SVector<f64, M>) -> Result<Innovation<M>> {
        if let Some(st) = self.steady {
            check_measurement(y, self.steps)?;
            let xp = predict_state(&self.model, &self.x);
            let (x, z, nis) = state_update(&self.model, &xp, y, &st.k, st.inv_s);
            self.x = x;
            self.steps += 1;
            return Ok(Innovation {
                z,
                s: st.s,
                det_s: st.s[(0, 0)],
                nis,
            });
        }
        let (xp, pp) = predict_raw(&self.model, &self.x, &self.p);
        if !is_positive_definite(&pp) {
            return Err(EstimationError::NotPositiveDefinite {
                what: "predicted covariance",
                step: Some(self.steps),
            });
        }
        let u = update_raw(&self.model, &xp, &pp, y, self.steps)?;
        if M == 1 && self.shortcut && u.p == self.p {
            self.steady = Some(Steady {
                k: u.k,
                s: u.innovation.s,
                inv_s: u.inv_s,
            });
        }
        self.x = u.x;
        self.p = u.p;
        self.steps += 1;
        Ok(u.innovation)
    }
}

impl<const N: usize> KalmanFilter<N, 1> {
    /// [`step`](Self::step) with a scalar measurement.
    #[inline]
    pub fn step_scalar(&mut self, y: f64) -> Result<Innovation<1>> {
        self.step(&SVector::<f64, 1>::new(y))
    }

    /// Filter a whole channel of scalar samples: x(i|i) per sample (component 0 is the
    /// filtered amplitude for the model of SPEC B.6). An error names the sample (step).
    pub fn run_channel(&mut self, samples: &[f64]) -> Result<Vec<SVector<f64, N>>> {
        let mut out = Vec::with_capacity(samples.len());
        for &y in samples {
            self.step_scalar(y)?;
            out.push(self.x);
        }
        Ok(out)
    }
}

/// Φ x (written out for two states; one formula shared by every path so that results
/// agree bit for bit).
#[inline]
fn predict_state<const N: usize, const M: usize>(
    model: &LinearModel<N, M>,
    x: &SVector<f64, N>,
) -> SVector<f64, N> {
    if N == 2 {
        let f = &model.phi;
        let mut xp = *x;
        xp[0] = f[(0, 0)] * x[0] + f[(0, 1)] * x[1];
        xp[1] = f[(1, 0)] * x[0] + f[(1, 1)] * x[1];
        xp
    } else {
        model.phi * x
    }
}

/// x(i|i−1), P(i|i−1) from x(i−1|i−1), P(i−1|i−1) (symmetrised).
#[inline]
pub(crate) fn predict_raw<const N: usize, const M: usize>(
    model: &LinearModel<N, M>,
    x: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
    let xp = predict_state(model, x);
    if N == 2 {
        // Φ P Φᵀ + Q written out for two states (the SPEC B.6 hot path); same algebra as
        // the generic line below.
        let f = &model.phi;
        let (f00, f01, f10, f11) = (f[(0, 0)], f[(0, 1)], f[(1, 0)], f[(1, 1)]);
        let (a, b, c) = (p[(0, 0)], p[(1, 0)], p[(1, 1)]);
        let q = &model.q;
        if model.phi_is_cv {
            // f00 = f11 = 1, f10 = 0: the same sums with the exact products dropped.
            let (g00, g01) = (a + f01 * b, b + f01 * c);
            let (g10, g11) = (b, c);
            let mut pp = *p;
            pp[(0, 0)] = (g00 + g01 * f01) + q[(0, 0)];
            let off = 0.5 * ((g01 + q[(0, 1)]) + ((g10 + g11 * f01) + q[(1, 0)]));
            pp[(0, 1)] = off;
            pp[(1, 0)] = off;
            pp[(1, 1)] = g11 + q[(1, 1)];
            return (xp, pp);
        }
        // G = Φ P
        let (g00, g01, g10, g11) = (
            f00 * a + f01 * b,
            f00 * b + f01 * c,
            f10 * a + f11 * b,
            f10 * b + f11 * c,
        );
        let mut pp = *p;
        pp[(0, 0)] = g00 * f00 + g01 * f01 + q[(0, 0)];
        let off = 0.5 * ((g00 * f10 + g01 * f11 + q[(0, 1)]) + (g10 * f00 + g11 * f01 + q[(1, 0)]));
        pp[(0, 1)] = off;
        pp[(1, 0)] = off;
        pp[(1, 1)] = g10 * f10 + g11 * f11 + q[(1, 1)];
        return (xp, pp);
    }
    let pp = model.phi * p * model.phi.transpose() + model.q;
    (xp, symmetrise(pp))
}

/// The result of a measurement update.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Updated<const N: usize, const M: usize> {
    pub x: SVector<f64, N>,
    pub p: SMatrix<f64, N, N>,
    pub k: SMatrix<f64, N, M>,
    /// 1/P_z when M = 1 (unused otherwise).
    pub inv_s: f64,
    pub innovation: Innovation<M>,
}

#[inline]
fn check_measurement<const M: usize>(y: &SVector<f64, M>, step: u64) -> Result<()> {
    match y.iter().find(|v| !v.is_finite()) {
        Some(&bad) => Err(EstimationError::NonFinite {
            what: "measurement",
            value: bad,
            step: Some(step),
        }),
        None => Ok(()),
    }
}

/// The state half of a scalar-measurement update: z = y − H x(i|i−1), x = x(i|i−1) + K z,
/// NIS = z²/P_z. Shared by the full and the steady paths.
#[inline]
fn state_update<const N: usize, const M: usize>(
    model: &LinearModel<N, M>,
    xp: &SVector<f64, N>,
    y: &SVector<f64, M>,
    k: &SMatrix<f64, N, M>,
    inv_s: f64,
) -> (SVector<f64, N>, SVector<f64, M>, f64) {
    let z = if model.h_is_e0 {
        y[0] - xp[0] // the sum below with its exact terms dropped
    } else {
        let mut hx = 0.0;
        for j in 0..N {
            hx += model.h[(0, j)] * xp[j];
        }
        y[0] - hx
    };
    let mut x = *xp;
    for j in 0..N {
        x[j] += k[(j, 0)] * z;
    }
    let mut zv = SVector::<f64, M>::zeros();
    zv[0] = z;
    (x, zv, z * z * inv_s)
}

/// The measurement update (Joseph form) of a predicted estimate; pure.
#[inline]
pub(crate) fn update_raw<const N: usize, const M: usize>(
    model: &LinearModel<N, M>,
    xp: &SVector<f64, N>,
    pp: &SMatrix<f64, N, N>,
    y: &SVector<f64, M>,
    step: u64,
) -> Result<Updated<N, M>> {
    check_measurement(y, step)?;
    if M == 1 {
        return update_scalar(model, xp, pp, y, step);
    }
    let z = y - model.h * xp;
    let pht = pp * model.h.transpose(); // N×M
    let s = symmetrise(model.h * pht + model.r);
    let chol = match Cholesky::new(s) {
        Some(c) => c,
        None => {
            return Err(EstimationError::NotPositiveDefinite {
                what: "innovation variance",
                step: Some(step),
            })
        }
    };
    // Kᵀ = P_z⁻¹ (P Hᵀ)ᵀ, since P_z is symmetric.
    let k = chol.solve(&pht.transpose()).transpose(); // N×M
    let nis = z.dot(&chol.solve(&z));
    let l = chol.l_dirty();
    let mut diag_prod = 1.0;
    for i in 0..M {
        diag_prod *= l[(i, i)];
    }
    let x = xp + k * z;
    let p = joseph(model, pp, &k);
    if !is_positive_definite(&p) {
        return Err(EstimationError::NotPositiveDefinite {
            what: "updated covariance",
            step: Some(step),
        });
    }
    Ok(Updated {
        x,
        p,
        k,
        inv_s: f64::NAN,
        innovation: Innovation {
            z,
            s,
            det_s: diag_prod * diag_prod,
            nis,
        },
    })
}

/// Joseph form P(i|i) = (I − KH) P(i|i−1) (I − KH)ᵀ + K R Kᵀ, evaluated in that order
/// (the order FilterPy uses, so the two agree to rounding), symmetrised.
#[inline]
fn joseph<const N: usize, const M: usize>(
    model: &LinearModel<N, M>,
    pp: &SMatrix<f64, N, N>,
    k: &SMatrix<f64, N, M>,
) -> SMatrix<f64, N, N> {
    if N == 2 && M == 1 {
        // Written out for two states and one measurement.
        let (h0, h1, r) = (model.h[(0, 0)], model.h[(0, 1)], model.r[(0, 0)]);
        let (a, b, c) = (pp[(0, 0)], pp[(1, 0)], pp[(1, 1)]);
        let (k0, k1) = (k[(0, 0)], k[(1, 0)]);
        let (kr0, kr1) = (k0 * r, k1 * r);
        if model.h_is_e0 {
            // h0 = 1, h1 = 0: M = [[1 − k0, −0], [−k1, 1]]; the products below with their
            // exact terms dropped.
            let (m00, m10) = (1.0 - k0, -k1);
            let (t00, t01) = (m00 * a, m00 * b);
            let (t10, t11) = (m10 * a + b, m10 * b + c);
            let mut p = *pp;
            p[(0, 0)] = t00 * m00 + kr0 * k0;
            let off = 0.5 * (((t00 * m10 + t01) + kr0 * k1) + (t10 * m00 + kr1 * k0));
            p[(0, 1)] = off;
            p[(1, 0)] = off;
            p[(1, 1)] = (t10 * m10 + t11) + kr1 * k1;
            return p;
        }
        // M = I − K H
        let (m00, m01, m10, m11) = (1.0 - k0 * h0, -(k0 * h1), -(k1 * h0), 1.0 - k1 * h1);
        // T = M P
        let (t00, t01) = (m00 * a + m01 * b, m00 * b + m01 * c);
        let (t10, t11) = (m10 * a + m11 * b, m10 * b + m11 * c);
        // K R Kᵀ: kr0, kr1 above.
        let mut p = *pp;
        p[(0, 0)] = (t00 * m00 + t01 * m01) + kr0 * k0;
        let off =
            0.5 * (((t00 * m10 + t01 * m11) + kr0 * k1) + ((t10 * m00 + t11 * m01) + kr1 * k0));
        p[(0, 1)] = off;
        p[(1, 0)] = off;
        p[(1, 1)] = (t10 * m10 + t11 * m11) + kr1 * k1;
        return p;
    }
    let ikh = SMatrix::<f64, N, N>::identity() - k * model.h;
    symmetrise(ikh * pp * ikh.transpose() + k * model.r * k.transpose())
}

/// [`update_raw`] for a scalar measurement: no factorisation, one reciprocal of P_z.
#[inline]
fn update_scalar<const N: usize, const M: usize>(
    model: &LinearModel<N, M>,
    xp: &SVector<f64, N>,
    pp: &SMatrix<f64, N, N>,
    y: &SVector<f64, M>,
    step: u64,
) -> Result<Updated<N, M>> {
    let mut pht = SMatrix::<f64, N, M>::zeros(); // P Hᵀ
    let mut s00 = model.r[(0, 0)];
    if model.h_is_e0 {
        // The sums below with their exact terms dropped.
        for i in 0..N {
            pht[(i, 0)] = pp[(i, 0)];
        }
        s00 += pp[(0, 0)];
    } else {
        for i in 0..N {
            let mut u = 0.0;
            for j in 0..N {
                u += pp[(i, j)] * model.h[(0, j)];
            }
            pht[(i, 0)] = u;
        }
        let mut hu = 0.0;
        for i in 0..N {
            hu += model.h[(0, i)] * pht[(i, 0)];
        }
        s00 += hu;
    }
    if !(s00 > 0.0 && s00.is_finite()) {
        return Err(EstimationError::NotPositiveDefinite {
            what: "innovation variance",
            step: Some(step),
        });
    }
    let inv_s = 1.0 / s00;
    let k = pht * inv_s;
    let p = joseph(model, pp, &k);
    if !is_positive_definite(&p) {
        return Err(EstimationError::NotPositiveDefinite {
            what: "updated covariance",
            step: Some(step),
        });
    }
    let (x, z, nis) = state_update(model, xp, y, &k, inv_s);
    let mut s = SMatrix::<f64, M, M>::zeros();
    s[(0, 0)] = s00;
    Ok(Updated {
        x,
        p,
        k,
        inv_s,
        innovation: Innovation {
            z,
            s,
            det_s: s00,
            nis,
        },
    })
}

/// ½ (A + Aᵀ).
#[inline]
pub(crate) fn symmetrise<const N: usize>(a: SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    (a + a.transpose()) * 0.5
}

/// Positive definiteness by Sylvester's criterion: every leading principal minor finite and
/// strictly positive — computed directly for N ≤ 2, through the pivots of an LDLᵀ
/// factorisation (no square roots) above. Assumes symmetry (reads the lower triangle).
/// No allocation.
#[inline]
pub fn is_positive_definite<const N: usize>(a: &SMatrix<f64, N, N>) -> bool {
    // Small sizes: leading principal minors directly (no division; the hot path of the
    // 2-state filters).
    if N == 1 {
        let a00 = a[(0, 0)];
        return a00 > 0.0 && a00.is_finite();
    }
    if N == 2 {
        let (a00, a10, a11) = (a[(0, 0)], a[(1, 0)], a[(1, 1)]);
        let det = a00 * a11 - a10 * a10;
        // `det.is_finite()` also rejects infinite or NaN entries.
        return a00 > 0.0 && det > 0.0 && det.is_finite();
    }
    let mut l = [[0.0f64; N]; N];
    let mut d = [0.0f64; N];
    for j in 0..N {
        let mut dj = a[(j, j)];
        for k in 0..j {
            dj -= l[j][k] * l[j][k] * d[k];
        }
        // `!(dj > 0.0)` is also true for NaN.
        if !(dj > 0.0 && dj.is_finite()) {
            return false;
        }
        d[j] = dj;
        for i in (j + 1)..N {
            let mut v = a[(i, j)];
            for k in 0..j {
                v -= l[i][k] * l[j][k] * d[k];
            }
            l[i][j] = v / dj;
        }
    }
    true
}

/// Positive semi-definiteness (for Q, which may be zero or singular): an LDLᵀ
/// factorisation in which a pivot may be zero (within 1e-12 × the largest diagonal entry)
/// provided the rest of its column is zero too. Used only when a model is built.
fn is_positive_semidefinite<const N: usize>(a: &SMatrix<f64, N, N>) -> bool {
    let scale = (0..N).fold(0.0f64, |m, i| m.max(a[(i, i)].abs()));
    let tol = 1e-12 * scale;
    let mut l = [[0.0f64; N]; N];
    let mut d = [0.0f64; N];
    for j in 0..N {
        let mut dj = a[(j, j)];
        for k in 0..j {
            dj -= l[j][k] * l[j][k] * d[k];
        }
        if !dj.is_finite() || dj < -tol {
            return false;
        }
        for i in (j + 1)..N {
            let mut v = a[(i, j)];
            for k in 0..j {
                v -= l[i][k] * l[j][k] * d[k];
            }
            if dj > tol {
                l[i][j] = v / dj;
            } else if v.abs() > tol {
                // A zero pivot with a non-zero coupling: a 2×2 minor is negative.
                return false;
            }
        }
        d[j] = dj.max(0.0);
    }
    true
}

fn check_finite_matrix(param: Param, what: &str, values: &[f64]) -> Result<()> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(EstimationError::InvalidParameter {
            param,
            reason: format!("{what} is not finite ({value})"),
        }),
        None => Ok(()),
    }
}

fn check_symmetric<const N: usize>(param: Param, a: &SMatrix<f64, N, N>) -> Result<()> {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..N {
        for j in 0..i {
            if (a[(i, j)] - a[(j, i)]).abs() > 1e-12 * scale {
                return Err(EstimationError::InvalidParameter {
                    param,
                    reason: format!(
                        "matrix must be symmetric, entry ({i},{j}) = {} but ({j},{i}) = {}",
                        a[(i, j)],
                        a[(j, i)]
                    ),
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
