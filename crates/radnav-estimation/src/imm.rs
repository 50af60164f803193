//! Interacting multiple model estimator (Blom & Bar-Shalom, 1988) over `K` linear models
//! with a Markov switching chain — the modern alternative to the hard switch of Wald's
//! test (SPEC B.6). With K = 2 and the narrow/wide models it runs over the same two models.
//!
//! One cycle, with p_ij = P(model j now | model i before) and mode probabilities μ_i:
//!
//! ```text
//! mixing:      c̄_j = Σ_i p_ij μ_i,   μ_{i|j} = p_ij μ_i / c̄_j
//!              x⁰_j = Σ_i μ_{i|j} x_i,   P⁰_j = Σ_i μ_{i|j} [P_i + (x_i − x⁰_j)(x_i − x⁰_j)ᵀ]
//! filtering:   each model's Kalman step from (x⁰_j, P⁰_j) with y → x_j, P_j, Λ_j = N(z_j; 0, P_z,j)
//! mode update: μ_j = Λ_j c̄_j / Σ_l Λ_l c̄_l           (in logs: log-sum-exp, no underflow)
//! output:      x = Σ_j μ_j x_j,   P = Σ_j μ_j [P_j + (x_j − x)(x_j − x)ᵀ]
//! ```
//!
//! The mixture's log-likelihood of y is ln Σ_j c̄_j Λ_j.

use crate::error::{EstimationError, Param, Result};
use crate::kalman::{is_positive_definite, predict_raw, update_raw, KalmanFilter, LinearModel};
use nalgebra::{SMatrix, SVector};

/// What one IMM cycle gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImmStep<const N: usize, const K: usize> {
    /// The combined estimate.
    pub x: SVector<f64, N>,
    /// Its covariance (spread of the model estimates included).
    pub p: SMatrix<f64, N, N>,
    /// Mode probabilities after the update (sum to 1).
    pub mu: SVector<f64, K>,
    /// ln p(y | past), the mixture likelihood of the sample.
    pub log_likelihood: f64,
}

/// The IMM estimator state: one Kalman filter per model, the switching matrix and the
/// mode probabilities. No allocation per step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Imm<const N: usize, const M: usize, const K: usize> {
    filters: [KalmanFilter<N, M>; K],
    transition: SMatrix<f64, K, K>,
    mu: SVector<f64, K>,
    x: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
    steps: u64,
}

impl<const N: usize, const M: usize, const K: usize> Imm<N, M, K> {
    /// An IMM over `models`, every model starting at (`x0`, `p0`), with the Markov matrix
    /// `transition` (entry (i, j) = p_ij; every row a probability vector) and the initial
    /// mode probabilities `mu0` (a probability vector).
    pub fn new(
        models: [LinearModel<N, M>; K],
        transition: SMatrix<f64, K, K>,
        mu0: SVector<f64, K>,
        x0: SVector<f64, N>,
        p0: SMatrix<f64, N, N>,
    ) -> Result<Self> {
        if K == 0 {
            return Err(EstimationError::InvalidParameter {
                param: Param::Models,
                reason: "an IMM needs at least one model".into(),
            });
        }
        for i in 0..K {
            let row = transition.row(i);
            if let Some(&v) = row.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(EstimationError::InvalidParameter {
                    param: Param::Transition,
                    reason: format!("row {i} has entry {v}; entries must be finite and >= 0"),
                });
            }
            let sum: f64 = row.iter().sum();
            if (sum - 1.0).abs() > 1e-9 {
                return Err(EstimationError::InvalidParameter {
                    param: Param::Transition,
                    reason: format!("row {i} sums to {sum}, not 1"),
                });
            }
        }
        if let Some(&v) = mu0.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
            return Err(EstimationError::InvalidParameter {
                param: Param::Mu0,
                reason: format!("mode probabilities must be finite and >= 0, got {v}"),
            });
        }
        let s: f64 = mu0.iter().sum();
        if (s - 1.0).abs() > 1e-9 {
            return Err(EstimationError::InvalidParameter {
                param: Param::Mu0,
                reason: format!("mode probabilities sum to {s}, not 1"),
            });
        }
        let mut filters = [KalmanFilter::new(models[0], x0, p0)?; K];
        for (f, m) in filters.iter_mut().zip(models.iter()) {
            *f = KalmanFilter::new(*m, x0, p0)?;
        }
        Ok(Self {
            filters,
            transition,
            mu: mu0,
            x: x0,
            p: p0,
            steps: 0,
        })
    }

    /// The per-model filters (their estimates after the last update, before mixing).
    pub fn filters(&self) -> &[KalmanFilter<N, M>; K] {
        &self.filters
    }
    /// Current mode probabilities.
    pub fn mode_probabilities(&self) -> &SVector<f64, K> {
        &self.mu
    }
    /// The combined estimate.
    pub fn state(&self) -> &SVector<f64, N> {
        &self.x
    }
    /// The combined covariance.
    pub fn covariance(&self) -> &SMatrix<f64, N, N> {
        &self.p
    }

    /// Model j's prediction from the mixed start (x⁰_j, P⁰_j), with c̄ = `cbar`.
    fn mixed_prediction(
        &self,
        j: usize,
        cbar: &SVector<f64, K>,
    ) -> Result<(SVector<f64, N>, SMatrix<f64, N, N>)> {
        let (x0j, p0j) = if cbar[j] > 0.0 {
            let mut x0 = SVector::<f64, N>::zeros();
            for i in 0..K {
                let w = self.transition[(i, j)] * self.mu[i] / cbar[j];
                x0 += self.filters[i].state() * w;
            }
            let mut p0 = SMatrix::<f64, N, N>::zeros();
            for i in 0..K {
                let w = self.transition[(i, j)] * self.mu[i] / cbar[j];
                let d = self.filters[i].state() - x0;
                p0 += (self.filters[i].covariance() + d * d.transpose()) * w;
            }
            (x0, p0)
        } else {
            // The mode is unreachable: keep its own estimate; its weight stays 0.
            (*self.filters[j].state(), *self.filters[j].covariance())
        };
        let (xp, pp) = predict_raw(self.filters[j].model(), &x0j, &p0j);
        if !is_positive_definite(&pp) {
            return Err(EstimationError::NotPositiveDefinite {
                what: "IMM predicted covariance",
                step: Some(self.steps),
            });
        }
        Ok((xp, pp))
    }

    /// A missing sample: mixing and each model's prediction, no update. The mode
    /// probabilities follow the Markov chain alone (μ ← c̄, μ_j = Σ_i p_ij μ_i) and the
    /// combined estimate is the mixture of the predictions. Transactional: on error
    /// nothing changes.
    pub fn predict(&mut self) -> Result<()> {
        let cbar = self.transition.transpose() * self.mu;
        let mut new = self.filters;
        for (j, f) in new.iter_mut().enumerate() {
            let (xp, pp) = self.mixed_prediction(j, &cbar)?;
            f.set_estimate(xp, pp);
        }
        let (x, p) = combine(&new, &cbar);
        self.filters = new;
        self.mu = cbar;
        self.x = x;
        self.p = p;
        Ok(())
    }

    /// One IMM cycle (mixing, K Kalman steps, mode update, combination) with `y`.
    /// Transactional: on error nothing changes.
    pub fn step(&mut self, y: &SVector<f64, M>) -> Result<ImmStep<N, K>> {
        let step = self.steps;
        // Mixing.
        let cbar = self.transition.transpose() * self.mu;
        let mut new = self.filters;
        let mut ln_w = [0.0f64; K];
        for j in 0..K {
            let (xp, pp) = self.mixed_prediction(j, &cbar)?;
            let model = *self.filters[j].model();
            let u = update_raw(&model, &xp, &pp, y, step)?;
            let inn = u.innovation;
            new[j].set_estimate(u.x, u.p);
            new[j].bump_steps();
            ln_w[j] = if cbar[j] > 0.0 {
                cbar[j].ln() + inn.log_likelihood()
            } else {
                f64::NEG_INFINITY
            };
        }
        // Mode update by log-sum-exp.
        let m = ln_w.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        if !m.is_finite() {
            return Err(EstimationError::NonFinite {
                what: "IMM mode likelihood",
                value: m,
                step: Some(step),
            });
        }
        let mut mu = SVector::<f64, K>::zeros();
        let mut total = 0.0;
        for j in 0..K {
            mu[j] = (ln_w[j] - m).exp();
            total += mu[j];
        }
        mu /= total;
        let log_likelihood = m + total.ln();
        let (x, p) = combine(&new, &mu);
        self.filters = new;
        self.mu = mu;
        self.x = x;
        self.p = p;
        self.steps += 1;
        Ok(ImmStep {
            x,
            p,
            mu,
            log_likelihood,
        })
    }
}

/// The combined estimate of the model filters with weights `mu`: x = Σ_j μ_j x_j,
/// P = Σ_j μ_j [P_j + (x_j − x)(x_j − x)ᵀ].
fn combine<const N: usize, const M: usize, const K: usize>(
    filters: &[KalmanFilter<N, M>; K],
    mu: &SVector<f64, K>,
) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
    let mut x = SVector::<f64, N>::zeros();
    for (f, w) in filters.iter().zip(mu.iter()) {
        x += f.state() * *w;
    }
    let mut p = SMatrix::<f64, N, N>::zeros();
    for (f, w) in filters.iter().zip(mu.iter()) {
        let d = f.state() - x;
        p += (f.covariance() + d * d.transpose()) * *w;
    }
    (x, p)
}

impl<const N: usize, const K: usize> Imm<N, 1, K> {
    /// Run over a channel of scalar samples: the combined estimate and the mode
    /// probabilities per sample.
    pub fn run_channel(&mut self, samples: &[f64]) -> Result<Vec<ImmStep<N, K>>> {
        samples
            .iter()
            .map(|&y| self.step(&SVector::<f64, 1>::new(y)))
            .collect()
    }
}

#[cfg(test)]
mod tests;
