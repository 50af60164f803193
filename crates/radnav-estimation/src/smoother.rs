//! Rauch–Tung–Striebel fixed-interval smoother (SPEC B.6's filters, run forward, then
//! backward): the estimate of each state from all samples, past and future.
//!
//! Forward: the Kalman filter of [`crate::kalman`] from (x0, P0), one predict + update per
//! sample, storing x(i|i−1), P(i|i−1), x(i|i), P(i|i). Backward, for i = n−2 … 0:
//!
//! ```text
//! C(i)   = P(i|i) Φᵀ P(i+1|i)⁻¹                 (solved through a Cholesky factor)
//! x(i|n) = x(i|i) + C(i) [x(i+1|n) − x(i+1|i)]
//! P(i|n) = P(i|i) + C(i) [P(i+1|n) − P(i+1|i)] C(i)ᵀ
//! ```
//!
//! Index i here is the i-th sample (0-based); x0, P0 describe the state one step before
//! the first sample, as in [`crate::kalman::KalmanFilter::step`].

use crate::error::{EstimationError, Result};
use crate::kalman::{is_positive_definite, predict_raw, symmetrise, update_raw, LinearModel};
use nalgebra::{Cholesky, SMatrix, SVector};

/// Filtered and smoothed estimates, one per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Smoothed<const N: usize> {
    /// x(i|n).
    pub x: Vec<SVector<f64, N>>,
    /// P(i|n).
    pub p: Vec<SMatrix<f64, N, N>>,
    /// x(i|i), the forward filter's estimates.
    pub filtered_x: Vec<SVector<f64, N>>,
    /// P(i|i).
    pub filtered_p: Vec<SMatrix<f64, N, N>>,
}

/// Smooth the samples `ys` with the model (see the module docs for the equations).
/// An empty input gives empty output.
pub fn rts_smooth<const N: usize, const M: usize>(
    model: &LinearModel<N, M>,
    x0: SVector<f64, N>,
    p0: SMatrix<f64, N, N>,
    ys: &[SVector<f64, M>],
) -> Result<Smoothed<N>> {
    // Validates x0 and P0.
    let start = crate::kalman::KalmanFilter::new(*model, x0, p0)?;
    let n = ys.len();
    let mut xp = Vec::with_capacity(n);
    let mut pp = Vec::with_capacity(n);
    let mut xf = Vec::with_capacity(n);
    let mut pf = Vec::with_capacity(n);
    let (mut x, mut p) = (*start.state(), *start.covariance());
    for (i, y) in ys.iter().enumerate() {
        let (xpi, ppi) = predict_raw(model, &x, &p);
        if !is_positive_definite(&ppi) {
            return Err(EstimationError::NotPositiveDefinite {
                what: "predicted covariance",
                step: Some(i as u64),
            });
        }
        let u = update_raw(model, &xpi, &ppi, y, i as u64)?;
        let (xi, pi) = (u.x, u.p);
        xp.push(xpi);
        pp.push(ppi);
        xf.push(xi);
        pf.push(pi);
        x = xi;
        p = pi;
    }
    let mut xs = xf.clone();
    let mut ps = pf.clone();
    for i in (0..n.saturating_sub(1)).rev() {
        let chol = Cholesky::new(pp[i + 1]).ok_or(EstimationError::NotPositiveDefinite {
            what: "predicted covariance (smoother)",
            step: Some(i as u64 + 1),
        })?;
        // Cᵀ = P(i+1|i)⁻¹ Φ P(i|i)   (both covariances symmetric)
        let c = chol.solve(&(model.phi() * pf[i])).transpose();
        xs[i] = xf[i] + c * (xs[i + 1] - xp[i + 1]);
        ps[i] = symmetrise(pf[i] + c * (ps[i + 1] - pp[i + 1]) * c.transpose());
    }
    Ok(Smoothed {
        x: xs,
        p: ps,
        filtered_x: xf,
        filtered_p: pf,
    })
}

#[cfg(test)]
mod tests;
