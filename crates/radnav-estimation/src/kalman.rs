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

use crate::error::{EstimationError, Result};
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
        check_finite_matrix("transition matrix Φ", phi.as_slice())?;
        check_finite_matrix("measurement matrix H", h.as_slice())?;
        check_finite_matrix("process noise Q", q.as_slice())?;
        check_finite_matrix("measurement noise R", r.as_slice())?;
        check_symmetric("q", &q)?;
        check_symmetric("r", &r)?;
        if !is_positive_semidefinite(&q) {
            return Err(EstimationError::InvalidParameter {
                name: "q",
                reason: format!("process noise covariance must be positive semi-definite, got {q}"),
            });
        }
        if !is_positive_definite(&r) {
            return Err(EstimationError::NotPositiveDefinite {
                what: "measurement noise covariance R",
                step: None,
            });
        }
        Ok(Self { phi, h, q, r })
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
            name: "dt",
            reason: format!("sampling interval must be finite and > 0, got {h_s}"),
        });
    }
    if !(q.is_finite() && q >= 0.0) {
        return Err(EstimationError::InvalidParameter {
            name: "q",
            reason: format!("process noise density must be finite and >= 0, got {q}"),
        });
    }
    if !(r.is_finite() && r > 0.0) {
        return Err(EstimationError::InvalidParameter {
            name: "r",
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

/// What one update reports about the measurement it absorbed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Innovation<const M: usize> {
    /// z = y − H x(i|i−1).
    pub z: SVector<f64, M>,
    /// P_z = H P(i|i−1) Hᵀ + R.
    pub s: SMatrix<f64, M, M>,
    /// ln det P_z.
    pub ln_det_s: f64,
    /// Normalised innovation squared zᵀ P_z⁻¹ z (χ² with M degrees of freedom when the
    /// model is right).
    pub nis: f64,
    /// ln N(z; 0, P_z) = −½ (NIS + ln det P_z + M ln 2π).
    pub log_likelihood: f64,
}

/// A Kalman filter over a [`LinearModel`], holding the current estimate x and its
/// covariance P. Cheap to copy (all stack matrices).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanFilter<const N: usize, const M: usize> {
    model: LinearModel<N, M>,
    x: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
    steps: u64,
}

impl<const N: usize, const M: usize> KalmanFilter<N, M> {
    /// A filter starting from the estimate `x0` with covariance `p0` (symmetric positive
    /// definite).
    pub fn new(
        model: LinearModel<N, M>,
        x0: SVector<f64, N>,
        p0: SMatrix<f64, N, N>,
    ) -> Result<Self> {
        check_finite_matrix("initial state x0", x0.as_slice())?;
        check_finite_matrix("initial covariance P0", p0.as_slice())?;
        check_symmetric("p0", &p0)?;
        if !is_positive_definite(&p0) {
            return Err(EstimationError::NotPositiveDefinite {
                what: "initial covariance P0",
                step: None,
            });
        }
        Ok(Self {
            model,
            x: x0,
            p: p0,
            steps: 0,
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

    /// Replace the estimate (used by the IMM mixing step). `p` is trusted to be symmetric
    /// positive definite; the next step checks it.
    pub(crate) fn set_estimate(&mut self, x: SVector<f64, N>, p: SMatrix<f64, N, N>) {
        self.x = x;
        self.p = p;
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
        Ok(())
    }

    /// Measurement update with `y` (Joseph form). Fails, leaving the filter unchanged, on a
    /// non-finite measurement or when P_z or the updated covariance is not positive definite.
    pub fn update(&mut self, y: &SVector<f64, M>) -> Result<Innovation<M>> {
        let (x, p, inn) = update_raw(&self.model, &self.x, &self.p, y, self.steps)?;
        self.x = x;
        self.p = p;
        self.steps += 1;
        Ok(inn)
    }

    /// One full step: [`predict`](Self::predict) then [`update`](Self::update). On error the
    /// filter is left as it was before the step (the prediction is not kept either).
    pub fn step(&mut self, y: &SVector<f64, M>) -> Result<Innovation<M>> {
        let (xp, pp) = predict_raw(&self.model, &self.x, &self.p);
        if !is_positive_definite(&pp) {
            return Err(EstimationError::NotPositiveDefinite {
                what: "predicted covariance",
                step: Some(self.steps),
            });
        }
        let (x, p, inn) = update_raw(&self.model, &xp, &pp, y, self.steps)?;
        self.x = x;
        self.p = p;
        self.steps += 1;
        Ok(inn)
    }
}

impl<const N: usize> KalmanFilter<N, 1> {
    /// [`step`](Self::step) with a scalar measurement.
    pub fn step_scalar(&mut self, y: f64) -> Result<Innovation<1>> {
        self.step(&SVector::<f64, 1>::new(y))
    }
}

/// x(i|i−1), P(i|i−1) from x(i−1|i−1), P(i−1|i−1) (symmetrised).
#[inline]
pub(crate) fn predict_raw<const N: usize, const M: usize>(
    model: &LinearModel<N, M>,
    x: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
    let xp = model.phi * x;
    let pp = model.phi * p * model.phi.transpose() + model.q;
    (xp, symmetrise(pp))
}

/// The measurement update (Joseph form) of a predicted estimate; pure.
#[inline]
pub(crate) fn update_raw<const N: usize, const M: usize>(
    model: &LinearModel<N, M>,
    xp: &SVector<f64, N>,
    pp: &SMatrix<f64, N, N>,
    y: &SVector<f64, M>,
    step: u64,
) -> Result<(SVector<f64, N>, SMatrix<f64, N, N>, Innovation<M>)> {
    if let Some(&bad) = y.iter().find(|v| !v.is_finite()) {
        return Err(EstimationError::NonFinite {
            what: "measurement",
            value: bad,
            step: Some(step),
        });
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
    let x = xp + k * z;
    let ikh = SMatrix::<f64, N, N>::identity() - k * model.h;
    let p = symmetrise(ikh * pp * ikh.transpose() + k * model.r * k.transpose());
    if !is_positive_definite(&p) {
        return Err(EstimationError::NotPositiveDefinite {
            what: "updated covariance",
            step: Some(step),
        });
    }
    let nis = z.dot(&chol.solve(&z));
    let l = chol.l_dirty();
    let mut diag_prod = 1.0;
    for i in 0..M {
        diag_prod *= l[(i, i)];
    }
    let ln_det_s = 2.0 * diag_prod.ln();
    let log_likelihood = -0.5 * (nis + ln_det_s + M as f64 * LN_2PI);
    Ok((
        x,
        p,
        Innovation {
            z,
            s,
            ln_det_s,
            nis,
            log_likelihood,
        },
    ))
}

/// ½ (A + Aᵀ).
#[inline]
pub(crate) fn symmetrise<const N: usize>(a: SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    (a + a.transpose()) * 0.5
}

/// Positive definiteness by an LDLᵀ factorisation without square roots: every pivot must be
/// finite and strictly positive (Sylvester's criterion in factored form). Assumes symmetry
/// (reads the lower triangle). No allocation.
pub fn is_positive_definite<const N: usize>(a: &SMatrix<f64, N, N>) -> bool {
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

fn check_finite_matrix(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(EstimationError::NonFinite {
            what,
            value,
            step: None,
        }),
        None => Ok(()),
    }
}

fn check_symmetric<const N: usize>(name: &'static str, a: &SMatrix<f64, N, N>) -> Result<()> {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..N {
        for j in 0..i {
            if (a[(i, j)] - a[(j, i)]).abs() > 1e-12 * scale {
                return Err(EstimationError::InvalidParameter {
                    name,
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
