//! The efficiency of an estimator over Monte Carlo passes: its RMS errors over the bound.

use serde::Serialize;

use super::PassBound;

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
