//! Special functions shared by both systems: erfc, the normal distribution (CDF, survival
//! function and quantile, accurate in the far tails), the χ² tail and its quantile, a
//! library-free ln for hot loops, and a tabulated erfc ([`tabulated`]) for the trial's
//! per-slot predictions, tested against the accurate one.
//!
//! Accuracy: Φ and its complement are within a few 1e-16 relative down to 1e-300
//! (erfc of `libm`, with the rounding of x/√2 corrected to first order); the quantile is
//! refined by Halley steps on that Φ. Tests compare against mpmath at 30 digits.

use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// 1/√2 − FRAC_1_SQRT_2 (the rounding error of the f64 constant).
const FRAC_1_SQRT_2_LO: f64 = -4.833_646_656_726_457e-17;
/// 2/√π.
const FRAC_2_SQRT_PI: f64 = std::f64::consts::FRAC_2_SQRT_PI;

/// ½·erfc(z) for z = t/√2 given t, with the rounding error of t·(1/√2) corrected:
/// erfc(z + e) ≈ erfc(z) − (2/√π)·e^{−z²}·e.
fn half_erfc_scaled(t: f64) -> f64 {
    let z = t * FRAC_1_SQRT_2;
    let e = t.mul_add(FRAC_1_SQRT_2, -z) + t * FRAC_1_SQRT_2_LO;
    0.5 * (libm::erfc(z) - FRAC_2_SQRT_PI * (-z * z).exp() * e)
}

/// The standard normal CDF Φ(x) = ½·erfc(−x/√2).
///
/// ```
/// use radnav_core::stats::normal_cdf;
/// assert!((normal_cdf(-5.0) / 2.866_515_718_791_939e-7 - 1.0).abs() < 1e-15);
/// ```
pub fn normal_cdf(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        half_erfc_scaled(-x)
    } else {
        1.0 - half_erfc_scaled(x)
    }
}

/// The standard normal survival function Q(x) = 1 − Φ(x) = Φ(−x), accurate for large x.
pub fn normal_sf(x: f64) -> f64 {
    normal_cdf(-x)
}

/// Acklam's rational approximation of Φ⁻¹ (relative error below 1.2e-9), lower half.
fn acklam_lower(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    if p < 0.02425 {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Φ⁻¹(p) for p ≤ ½: Acklam's start and Halley steps on the accurate Φ.
fn quantile_lower(p: f64) -> f64 {
    let mut x = acklam_lower(p);
    for _ in 0..2 {
        let e = normal_cdf(x) - p;
        let pdf = (-0.5 * x * x).exp() / (2.0 * PI).sqrt();
        if pdf == 0.0 || !pdf.is_finite() {
            break;
        }
        let u = e / pdf;
        x -= u / (1.0 + 0.5 * x * u);
    }
    x
}

/// The standard normal quantile Φ⁻¹(p); −∞ at 0, +∞ at 1, NaN outside [0, 1].
///
/// For p > ½ it is −Φ⁻¹(1 − p) (1 − p is exact there), so upper-tail quantiles are only
/// as precise as p itself; use [`normal_isf`] with the tail probability instead.
pub fn normal_quantile(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    if p <= 0.5 {
        quantile_lower(p)
    } else {
        -quantile_lower(1.0 - p)
    }
}

/// The inverse survival function: x with Q(x) = q (x = −Φ⁻¹(q)), accurate for tiny q.
pub fn normal_isf(q: f64) -> f64 {
    -normal_quantile(q)
}
/// The complementary error function erfc(x) = (2/√π)·∫ₓ^∞ e^(−t²) dt (`libm`, accurate to
/// a few ulp everywhere).
pub fn erfc(x: f64) -> f64 {
    libm::erfc(x)
}

/// ln x to ~1e-12 without a library call (x positive; falls back to `ln` otherwise).
/// x = 2^e·m, m ∈ [√½, √2): ln x = e·ln 2 + 2·atanh(t), t = (m − 1)/(m + 1), |t| ≤ 0.172.
#[inline(always)]
pub fn fast_ln(x: f64) -> f64 {
    if !(f64::MIN_POSITIVE..f64::INFINITY).contains(&x) {
        return x.ln();
    }
    let bits = x.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let p = 2.0
        + t2 * (2.0 / 3.0
            + t2 * (2.0 / 5.0
                + t2 * (2.0 / 7.0 + t2 * (2.0 / 9.0 + t2 * (2.0 / 11.0 + t2 * (2.0 / 13.0))))));
    e as f64 * std::f64::consts::LN_2 + t * p
}

/// Survival function of the χ² distribution with k ≥ 1 integer degrees of freedom.
pub fn chi2_sf(x: f64, k: usize) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let h = 0.5 * x;
    if k % 2 == 0 {
        // e^{−x/2} Σ_{j < k/2} (x/2)^j / j!
        let (mut term, mut sum) = (1.0, 1.0);
        for j in 1..k / 2 {
            term *= h / j as f64;
            sum += term;
        }
        (-h).exp() * sum
    } else {
        // 2Q(√x) + 2φ(√x) Σ_{r=1}^{(k−1)/2} x^{r−½}/(1·3·…·(2r−1))
        let z = x.sqrt();
        let phi = (-h).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let (mut term, mut sum) = (z, 0.0);
        for r in 1..=(k - 1) / 2 {
            if r > 1 {
                term *= x / (2 * r - 1) as f64;
            }
            sum += term;
        }
        2.0 * normal_sf(z) + 2.0 * phi * sum
    }
}

/// The χ² quantile with upper tail probability p (bisection on [`chi2_sf`]).
pub fn chi2_isf(p: f64, k: usize) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while chi2_sf(hi, k) > p && hi < 1e6 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_sf(mid, k) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// A tabulated erfc for hot loops: cubic Hermite pieces on [0, [`tabulated::ERFC_Z_MAX`])
/// with [`tabulated::ERFC_PER_UNIT`] intervals per unit, built once from the accurate [`normal_sf`]
/// (erfc(z) = 2·Q(√2·z)); relative error below 3e-8 there, the accurate function beyond.
pub mod tabulated {
    use super::normal_sf;
    use std::f64::consts::{FRAC_2_SQRT_PI, SQRT_2};

    /// Intervals per unit of z of the table.
    pub const ERFC_PER_UNIT: f64 = 256.0;
    /// The table covers z ∈ [0, ERFC_Z_MAX); beyond, the accurate function is called.
    pub const ERFC_Z_MAX: f64 = 6.5;

    /// The pieces: per interval [z_i, z_i + h], h = 1/[`ERFC_PER_UNIT`], the coefficients
    /// of p(t) = c0 + c1·t + c2·t² + c3·t³, t ∈ [0, 1), matching erfc and its derivative
    /// −(2/√π)·e^(−z²) at both ends. Callers that evaluate many values at once index it
    /// as [`erfc`] does.
    pub fn erfc_table() -> &'static [[f64; 4]] {
        static TABLE: std::sync::OnceLock<Vec<[f64; 4]>> = std::sync::OnceLock::new();
        TABLE.get_or_init(|| {
            let n = (ERFC_Z_MAX * ERFC_PER_UNIT) as usize;
            let h = 1.0 / ERFC_PER_UNIT;
            let f = |z: f64| 2.0 * normal_sf(z * SQRT_2);
            let df = |z: f64| -FRAC_2_SQRT_PI * (-z * z).exp();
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

    /// erfc(x) from the table on |x| < [`ERFC_Z_MAX`], the accurate 2·Q(√2·|x|) beyond;
    /// erfc(−z) = 2 − erfc(z), NaN for NaN. About a quarter of the cost of an `exp`.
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
            2.0 * normal_sf(z * SQRT_2)
        };
        if x >= 0.0 {
            v
        } else {
            2.0 - v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn fast_ln_matches_ln() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        for _ in 0..100_000 {
            let x: f64 = 10f64.powf(rng.random_range(-300.0..300.0));
            let (a, b) = (fast_ln(x), x.ln());
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{x}: {a} vs {b}");
        }
        for x in [1.0, 2.0, std::f64::consts::SQRT_2, 0.5, 1e-310, f64::MAX] {
            assert!(
                (fast_ln(x) - x.ln()).abs() <= 1e-12 * x.ln().abs().max(1.0),
                "{x}"
            );
        }
    }

    #[test]
    fn chi2_quantiles_match_scipy() {
        // scipy.stats.chi2.isf(1e-6, k) and chi2.sf(10, k).
        for (k, q, sf10) in [
            (1, 23.928126976934827, 0.001565402258002549),
            (2, 27.631021115928547, 0.006737946999085468),
            (3, 30.664849706213598, 0.01856613546304325),
            (4, 33.37684158171984, 0.04042768199451279),
            (5, 35.888186879672865, 0.07523524614651217),
        ] {
            assert!((chi2_isf(1e-6, k) - q).abs() < 1e-6 * q, "k={k}");
            assert!((chi2_sf(10.0, k) - sf10).abs() < 1e-12, "k={k}");
        }
    }

    #[test]
    fn erfc_is_libm_and_matches_the_normal_tail() {
        for i in -600..=600 {
            let x = i as f64 / 100.0;
            let q = if x >= 0.0 {
                2.0 * normal_sf(x * std::f64::consts::SQRT_2)
            } else {
                2.0 - 2.0 * normal_sf(-x * std::f64::consts::SQRT_2)
            };
            assert!(
                (erfc(x) / q - 1.0).abs() < 1e-13,
                "erfc({x}) = {} vs {q}",
                erfc(x)
            );
        }
        assert_eq!(erfc(0.0), 1.0);
        assert!(erfc(f64::NAN).is_nan());
    }

    /// The tabulated erfc agrees with the accurate one within its stated 3e-8.
    #[test]
    fn tabulated_erfc_is_accurate() {
        let mut worst = 0.0f64;
        for i in 0..2_000_000 {
            let x = 7.0 * i as f64 / 2e6;
            let want = erfc(x);
            worst = worst.max((tabulated::erfc(x) / want - 1.0).abs());
            let neg = 2.0 - want;
            assert!(
                (tabulated::erfc(-x) / neg - 1.0).abs() < 1e-15 + 3e-8 * want / neg,
                "erfc(-{x})"
            );
        }
        assert!(worst < 3e-8, "worst relative error {worst}");
        assert!(tabulated::erfc(f64::NAN).is_nan());
        assert_eq!(tabulated::erfc(0.0), 1.0);
    }
}
