//! The SPEC A.4 pairwise-rounding prediction of the trial's pair counters: the failure
//! probability erfc(M/(2√2·σ_e)) with a tabulated erfc for the per-slot loop.

/// Intervals per unit of z of the erfc table.
pub(super) const ERFC_PER_UNIT: f64 = 256.0;
/// The table covers z ∈ [0, ERFC_Z_MAX); beyond, the accurate function is called.
pub(super) const ERFC_Z_MAX: f64 = 6.5;

/// The cubic Hermite pieces of erfc on [0, 6.5): per interval [z_i, z_i + h],
/// h = 1/256, the coefficients of p(t) = c0 + c1·t + c2·t² + c3·t³, t ∈ [0, 1), matching
/// erfc and its derivative −(2/√π)·e^(−z²) at both ends (values from radnav-core's
/// accurate Q(x): erfc(z) = 2·Q(√2·z)).
pub(super) fn erfc_table() -> &'static [[f64; 4]] {
    static TABLE: std::sync::OnceLock<Vec<[f64; 4]>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let n = (ERFC_Z_MAX * ERFC_PER_UNIT) as usize;
        let h = 1.0 / ERFC_PER_UNIT;
        let f = |z: f64| 2.0 * radnav_core::stats::normal_sf(z * std::f64::consts::SQRT_2);
        let df = |z: f64| -std::f64::consts::FRAC_2_SQRT_PI * (-z * z).exp();
        (0..n)
            .map(|i| {
                let (z0, z1) = (i as f64 * h, (i + 1) as f64 * h);
                let (f0, f1, d0, d1) = (f(z0), f(z1), h * df(z0), h * df(z1));
                [
                    f0,
                    d0,
                    3.0 * (f1 - f0) - 2.0 * d0 - d1,
                    2.0 * (f0 - f1) + d0 + d1,
                ]
            })
            .collect()
    })
}

/// The complementary error function erfc(x), for the predicted counts of the per-slot
/// hot loop: a cubic Hermite table on |x| < 6.5 (interval 1/256; relative error below
/// 3e-8 there, see `erfc_table_is_accurate`), radnav-core's accurate Q beyond;
/// erfc(−z) = 2 − erfc(z). About a quarter of the cost of an `exp`; the accurate Φ and
/// the Clopper–Pearson interval of the summaries are radnav-core's `stats`.
#[inline]
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let v = if z < ERFC_Z_MAX {
        let s = z * ERFC_PER_UNIT;
        let i = s as usize;
        let t = s - i as f64;
        let c = erfc_table()[i];
        ((c[3] * t + c[2]) * t + c[1]) * t + c[0]
    } else if z.is_nan() {
        return f64::NAN;
    } else {
        2.0 * radnav_core::stats::normal_sf(z * std::f64::consts::SQRT_2)
    };
    if x >= 0.0 {
        v
    } else {
        2.0 - v
    }
}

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
    // z² = M²/(8σ_e²) > 42.25 ⇔ z > 6.5
    if se2 <= 0.0 || m_m * m_m > 338.0 * se2 {
        return 0.0;
    }
    erfc(m_m / (2.0 * std::f64::consts::SQRT_2 * se2.sqrt()))
}
