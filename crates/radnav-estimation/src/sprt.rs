//! Wald's sequential probability ratio test choosing between two Kalman filters run side by
//! side on the same samples (SPEC B.6): a narrow-band filter (small process noise, smooth
//! but lagging at fast changes) and a wide-band one (large process noise, follows fast
//! changes but noisy).
//!
//! Per sample i the test takes the log-likelihood ratio of the two filters' innovations
//!
//! ```text
//! S(i) = ln √(det P_z¹ / det P_z²) + ½ z¹ᵀ(P_z¹)⁻¹z¹ − ½ z²ᵀ(P_z²)⁻¹z²
//!      = ln N(z²; 0, P_z²) − ln N(z¹; 0, P_z¹)
//! ```
//!
//! (filter 1 narrow, filter 2 wide) and sums it from the sample j after the last decision:
//!
//! ```text
//! Σ_{k=j..i} S(k) ≥ ln A = ln((1 − β)/α)   → output the wide filter,   restart (j = i + 1)
//! Σ_{k=j..i} S(k) ≤ ln B = ln(β/(1 − α))   → output the narrow filter, restart (j = i + 1)
//! otherwise                               → keep the current output
//! ```
//!
//! α = P(output wide | narrow model true), β = P(output narrow | wide model true). The
//! output starts on the narrow filter. A decision takes effect at the sample that made it
//! (sample i's output is already the decided filter's estimate). A decision that picks the
//! filter already in use is logged but is not a switch.

use crate::error::{EstimationError, Param, Result};
use crate::kalman::{Innovation, KalmanFilter, LinearModel};
use nalgebra::{SMatrix, SVector};
use serde::Serialize;

/// Which filter's estimate is output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Choice {
    /// Filter 1, the narrow-band (small q) filter.
    Narrow,
    /// Filter 2, the wide-band (large q) filter.
    Wide,
}

/// Wald's two thresholds ln A > 0 > ln B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaldThresholds {
    ln_a: f64,
    ln_b: f64,
}

impl WaldThresholds {
    /// ln A = ln((1 − β)/α), ln B = ln(β/(1 − α)) (SPEC B.6). Needs 0 < α, 0 < β and
    /// α + β < 1 (otherwise ln A ≤ ln B and the test cannot decide consistently).
    ///
    /// ```
    /// use radnav_estimation::sprt::WaldThresholds;
    /// let t = WaldThresholds::from_error_rates(0.05, 0.05).unwrap();
    /// assert!((t.ln_a() - 19f64.ln()).abs() < 1e-15);
    /// assert!((t.ln_b() + 19f64.ln()).abs() < 1e-15);
    /// ```
    pub fn from_error_rates(alpha: f64, beta: f64) -> Result<Self> {
        for (param, v) in [(Param::Alpha, alpha), (Param::Beta, beta)] {
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                return Err(EstimationError::InvalidParameter {
                    param,
                    reason: format!("error rate must lie in (0, 1), got {v}"),
                });
            }
        }
        if alpha + beta >= 1.0 {
            return Err(EstimationError::InvalidParameter {
                param: Param::Alpha,
                reason: format!("alpha + beta must be < 1, got {alpha} + {beta}"),
            });
        }
        Ok(Self {
            ln_a: ((1.0 - beta) / alpha).ln(),
            ln_b: (beta / (1.0 - alpha)).ln(),
        })
    }

    /// ln A, the upper (choose wide) threshold.
    pub fn ln_a(&self) -> f64 {
        self.ln_a
    }
    /// ln B, the lower (choose narrow) threshold.
    pub fn ln_b(&self) -> f64 {
        self.ln_b
    }
}

/// One decision of the sequential test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Decision {
    /// Sample index i at which the sum crossed a threshold (0-based).
    pub index: u64,
    /// First sample j of the sum that decided.
    pub start: u64,
    /// The filter chosen from sample i on.
    pub choice: Choice,
    /// The sum Σ_{k=j..i} S(k) that crossed the threshold.
    pub sum: f64,
    /// Whether the decision changed the output filter (a switch).
    pub changed: bool,
}

/// The sequential test's running state (no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaldTest {
    thresholds: WaldThresholds,
    sum: f64,
    current: Choice,
    start: u64,
    next: u64,
}

impl WaldTest {
    /// A test at the start of a sequence: sum 0, output on the narrow filter.
    pub fn new(thresholds: WaldThresholds) -> Self {
        Self {
            thresholds,
            sum: 0.0,
            current: Choice::Narrow,
            start: 0,
            next: 0,
        }
    }

    /// The thresholds.
    pub fn thresholds(&self) -> &WaldThresholds {
        &self.thresholds
    }
    /// The filter currently output.
    pub fn current(&self) -> Choice {
        self.current
    }
    /// The running sum since the last decision.
    pub fn sum(&self) -> f64 {
        self.sum
    }
    /// Index the next sample will have.
    pub fn next_index(&self) -> u64 {
        self.next
    }

    /// Add S(i) for the next sample; returns the decision if the sum crossed a threshold.
    /// A NaN S is an error (the sum would be poisoned forever); ±∞ decides at once.
    #[inline]
    pub fn push(&mut self, s: f64) -> Result<Option<Decision>> {
        if s.is_nan() {
            return Err(EstimationError::NonFinite {
                what: "log-likelihood ratio S",
                value: s,
                step: Some(self.next),
            });
        }
        let i = self.next;
        self.next += 1;
        self.sum += s;
        let choice = if self.sum >= self.thresholds.ln_a {
            Choice::Wide
        } else if self.sum <= self.thresholds.ln_b {
            Choice::Narrow
        } else {
            return Ok(None);
        };
        let d = Decision {
            index: i,
            start: self.start,
            choice,
            sum: self.sum,
            changed: choice != self.current,
        };
        self.current = choice;
        self.sum = 0.0;
        self.start = i + 1;
        Ok(Some(d))
    }
}

/// S(i) of SPEC B.6 from the two filters' innovations (filter 1 narrow, filter 2 wide):
/// ln √(det P_z¹ / det P_z²) + ½ (NIS¹ − NIS²) (one logarithm).
#[inline]
pub fn log_likelihood_ratio<const M: usize>(narrow: &Innovation<M>, wide: &Innovation<M>) -> f64 {
    0.5 * (narrow.det_s / wide.det_s).ln() + 0.5 * (narrow.nis - wide.nis)
}

/// What one step of the dual filter gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualStep<const N: usize, const M: usize> {
    /// The output estimate (the chosen filter's x(i|i)).
    pub x: SVector<f64, N>,
    /// The chosen filter for this sample.
    pub choice: Choice,
    /// S(i).
    pub llr: f64,
    /// The decision made at this sample, if any.
    pub decision: Option<Decision>,
    /// The narrow filter's innovation.
    pub narrow: Innovation<M>,
    /// The wide filter's innovation.
    pub wide: Innovation<M>,
}

/// Two Kalman filters on the same samples with Wald's test choosing the output (SPEC B.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualFilter<const N: usize, const M: usize> {
    narrow: KalmanFilter<N, M>,
    wide: KalmanFilter<N, M>,
    test: WaldTest,
}

impl<const N: usize, const M: usize> DualFilter<N, M> {
    /// Both filters start from `x0`, `p0`; the test from its initial state.
    pub fn new(
        narrow: LinearModel<N, M>,
        wide: LinearModel<N, M>,
        x0: SVector<f64, N>,
        p0: SMatrix<f64, N, N>,
        thresholds: WaldThresholds,
    ) -> Result<Self> {
        Ok(Self {
            narrow: KalmanFilter::new(narrow, x0, p0)?,
            wide: KalmanFilter::new(wide, x0, p0)?,
            test: WaldTest::new(thresholds),
        })
    }

    /// Both filters without the steady-state shortcut (see [`KalmanFilter`]); same
    /// results, slower. For benchmarks and tests.
    pub fn without_steady_shortcut(mut self) -> Self {
        self.narrow = self.narrow.without_steady_shortcut();
        self.wide = self.wide.without_steady_shortcut();
        self
    }

    /// The narrow (filter 1) filter.
    pub fn narrow(&self) -> &KalmanFilter<N, M> {
        &self.narrow
    }
    /// The wide (filter 2) filter.
    pub fn wide(&self) -> &KalmanFilter<N, M> {
        &self.wide
    }
    /// The sequential test.
    pub fn test(&self) -> &WaldTest {
        &self.test
    }

    /// Predict and update both filters with `y`, then advance the test. Transactional: on
    /// error nothing changes.
    #[inline]
    pub fn step(&mut self, y: &SVector<f64, M>) -> Result<DualStep<N, M>> {
        let (n_snap, w_snap) = (self.narrow.snapshot(), self.wide.snapshot());
        let stepped = self.narrow.step(y).and_then(|n| {
            let w = self.wide.step(y)?;
            let llr = log_likelihood_ratio(&n, &w);
            Ok((n, w, llr, self.test.push(llr)?))
        });
        let (n_inn, w_inn, llr, decision) = match stepped {
            Ok(v) => v,
            Err(e) => {
                self.narrow.restore(n_snap);
                self.wide.restore(w_snap);
                return Err(e);
            }
        };
        let choice = self.test.current();
        let x = match choice {
            Choice::Narrow => *self.narrow.state(),
            Choice::Wide => *self.wide.state(),
        };
        Ok(DualStep {
            x,
            choice,
            llr,
            decision,
            narrow: n_inn,
            wide: w_inn,
        })
    }
}

impl<const N: usize, const M: usize> DualFilter<N, M> {
    /// A missing sample: both filters predict, the test and the choice stay as they are
    /// (no S(i) to add). The output estimate is then the chosen filter's prediction.
    /// Transactional: on error nothing changes.
    pub fn predict(&mut self) -> Result<()> {
        let n_snap = self.narrow.snapshot();
        self.narrow.predict()?;
        if let Err(e) = self.wide.predict() {
            self.narrow.restore(n_snap);
            return Err(e);
        }
        Ok(())
    }

    /// The output estimate: the chosen filter's state.
    pub fn state(&self) -> &SVector<f64, N> {
        match self.test.current() {
            Choice::Narrow => self.narrow.state(),
            Choice::Wide => self.wide.state(),
        }
    }
}

/// A whole channel through the dual filter: every sample's three estimates, the choice,
/// S(i), the decision log and the number of switches.
#[derive(Debug, Clone, PartialEq)]
pub struct DualRun<const N: usize> {
    /// The output estimate per sample (the chosen filter's).
    pub output: Vec<SVector<f64, N>>,
    /// The narrow filter's estimate per sample.
    pub narrow: Vec<SVector<f64, N>>,
    /// The wide filter's estimate per sample.
    pub wide: Vec<SVector<f64, N>>,
    /// The chosen filter per sample.
    pub choice: Vec<Choice>,
    /// S(i) per sample.
    pub llr: Vec<f64>,
    /// Every decision, in order.
    pub decisions: Vec<Decision>,
    /// Number of decisions that changed the output filter.
    pub switches: usize,
}

impl<const N: usize> DualRun<N> {
    /// Component `c` of the output estimate per sample (component 0 is the filtered
    /// amplitude for the model of SPEC B.6). Empty when `c ≥ N`.
    pub fn output_component(&self, c: usize) -> Vec<f64> {
        component(&self.output, c)
    }
    /// Component `c` of the narrow filter's estimate per sample.
    pub fn narrow_component(&self, c: usize) -> Vec<f64> {
        component(&self.narrow, c)
    }
    /// Component `c` of the wide filter's estimate per sample.
    pub fn wide_component(&self, c: usize) -> Vec<f64> {
        component(&self.wide, c)
    }
}

fn component<const N: usize>(v: &[SVector<f64, N>], c: usize) -> Vec<f64> {
    if c >= N {
        return Vec::new();
    }
    v.iter().map(|x| x[c]).collect()
}

impl<const N: usize> DualFilter<N, 1> {
    /// Run the dual filter over a channel of scalar samples (e.g. one echo envelope).
    /// An error names the sample index.
    pub fn run_channel(&mut self, samples: &[f64]) -> Result<DualRun<N>> {
        let n = samples.len();
        let mut run = DualRun {
            output: Vec::with_capacity(n),
            narrow: Vec::with_capacity(n),
            wide: Vec::with_capacity(n),
            choice: Vec::with_capacity(n),
            llr: Vec::with_capacity(n),
            decisions: Vec::new(),
            switches: 0,
        };
        for &y in samples {
            let st = self.step(&SVector::<f64, 1>::new(y))?;
            run.output.push(st.x);
            run.narrow.push(*self.narrow.state());
            run.wide.push(*self.wide.state());
            run.choice.push(st.choice);
            run.llr.push(st.llr);
            if let Some(d) = st.decision {
                if d.changed {
                    run.switches += 1;
                }
                run.decisions.push(d);
            }
        }
        Ok(run)
    }
}

#[cfg(test)]
mod tests;
