//! The SPEC A.4 pairwise-rounding prediction of the trial's pair counters: the failure
//! probability erfc(M/(2√2·σ_e)) with a tabulated erfc for the per-slot loop.

pub use radnav_core::special::tabulated::erfc;
pub(super) use radnav_core::special::tabulated::{erfc_table, ERFC_PER_UNIT, ERFC_Z_MAX};

/// z² = M²/(8σ_e²) above ERFC_Z_MAX² ⇔ M² > Z2_CUT·σ_e²: beyond the table the predicted
/// probability is below the fixed-point resolution of the sums and counts as 0.
pub(super) const Z2_CUT: f64 = 8.0 * ERFC_Z_MAX * ERFC_Z_MAX;

/// SPEC A.4: the probability that pairwise rounding fails,
/// 1 − P_s = 1 − (2Φ(M/(2√(σ1² + σ2²))) − 1) = erfc(M/(2√2·√(σ1² + σ2²))).
/// Returns 0 when the argument exceeds 6.5 (erfc(6.5) ≈ 4e-20: below the fixed-point
/// resolution of the sums).
#[inline]
pub fn pair_failure_probability(m_m: f64, sigma1_m: f64, sigma2_m: f64) -> f64 {
    pair_failure_probability_se2(m_m, sigma1_m * sigma1_m + sigma2_m * sigma2_m)
}

/// [`pair_failure_probability`] from σ_e² = σ1² + σ2² (as it computes it).
#[inline]
pub(crate) fn pair_failure_probability_se2(m_m: f64, se2: f64) -> f64 {
    if se2 <= 0.0 || m_m * m_m > Z2_CUT * se2 {
        return 0.0;
    }
    erfc(m_m / (2.0 * std::f64::consts::SQRT_2 * se2.sqrt()))
}
