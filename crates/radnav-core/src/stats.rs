//! Statistics shared by the ambiguity analysis and the statistical trials: exact binomial
//! (Clopper–Pearson) confidence intervals and Welford running moments that merge (so
//! parallel Monte Carlo batches can be combined in run-index order). The normal
//! distribution lives in [`crate::special`] and is re-exported here.

pub use crate::special::{normal_cdf, normal_isf, normal_quantile, normal_sf};

use std::f64::consts::PI;

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms; relative error ~1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // reflection
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Stirling remainder ln Γ(x) − [(x − ½)·ln x − x + ½·ln 2π].
fn stirling_corr(x: f64) -> f64 {
    if x >= 10.0 {
        let r = 1.0 / x;
        let r2 = r * r;
        r * (1.0 / 12.0 - r2 * (1.0 / 360.0 - r2 * (1.0 / 1260.0 - r2 / 1680.0)))
    } else {
        ln_gamma(x) - ((x - 0.5) * x.ln() - x + 0.5 * (2.0 * PI).ln())
    }
}

/// ln B(a, b), arranged so that huge b (binomial trials of 1e9) loses no precision:
/// ln B = (a − ½)ln a − a·ln(a + b) − (b − ½)·ln1p(a/b) + ½ln 2π + corrections (a ≤ b).
fn ln_beta(a: f64, b: f64) -> f64 {
    let (a, b) = if a <= b { (a, b) } else { (b, a) };
    (a - 0.5) * a.ln() - a * (a + b).ln() - (b - 0.5) * (a / b).ln_1p()
        + 0.5 * (2.0 * PI).ln()
        + stirling_corr(a)
        + stirling_corr(b)
        - stirling_corr(a + b)
}

/// Continued fraction of the incomplete beta (modified Lentz).
fn beta_cf(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..100_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

/// The regularized incomplete beta I_x(a, b) and its complement 1 − I_x(a, b), each
/// computed without cancellation.
pub fn inc_beta(x: f64, a: f64, b: f64) -> (f64, f64) {
    if x <= 0.0 {
        return (0.0, 1.0);
    }
    if x >= 1.0 {
        return (1.0, 0.0);
    }
    let ln_front = a * x.ln() + b * (-x).ln_1p() - ln_beta(a, b);
    if x < (a + 1.0) / (a + b + 2.0) {
        let v = (ln_front - a.ln()).exp() * beta_cf(x, a, b);
        (v, 1.0 - v)
    } else {
        let v = (ln_front - b.ln()).exp() * beta_cf(1.0 - x, b, a);
        (1.0 - v, v)
    }
}

/// x with I_x(a, b) = t (`upper` false) or 1 − I_x(a, b) = t (`upper` true), by bisection.
fn inc_beta_inv(a: f64, b: f64, t: f64, upper: bool) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..1100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let (i, c) = inc_beta(mid, a, b);
        let below = if upper { c > t } else { i < t };
        if below {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Error of the binomial interval functions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    /// k > n or n = 0, or a confidence outside (0, 1).
    #[error("invalid binomial interval request: {0}")]
    InvalidInterval(String),
    /// Band edges that are not at least two finite, strictly increasing values.
    #[error("invalid band edges: {0}")]
    InvalidBands(String),
}

fn check_binomial(k: u64, n: u64, confidence: f64) -> Result<(), StatsError> {
    if n == 0 || k > n {
        return Err(StatsError::InvalidInterval(format!(
            "need 0 ≤ k ≤ n and n > 0, got k = {k}, n = {n}"
        )));
    }
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(StatsError::InvalidInterval(format!(
            "confidence must lie in (0, 1), got {confidence}"
        )));
    }
    Ok(())
}

/// The two-sided Clopper–Pearson interval for k successes in n trials at `confidence`
/// (e.g. 0.95): lower = B⁻¹(α/2; k, n − k + 1), upper = B⁻¹(1 − α/2; k + 1, n − k).
///
/// ```
/// use radnav_core::stats::clopper_pearson;
/// let (lo, hi) = clopper_pearson(0, 2_809_400_000, 0.95).unwrap();
/// assert_eq!(lo, 0.0);
/// assert!((hi / 1.313_048_854_450_094_8e-9 - 1.0).abs() < 1e-12);
/// ```
pub fn clopper_pearson(k: u64, n: u64, confidence: f64) -> Result<(f64, f64), StatsError> {
    check_binomial(k, n, confidence)?;
    let alpha = 1.0 - confidence;
    let (kf, nf) = (k as f64, n as f64);
    let lower = if k == 0 {
        0.0
    } else if k == n {
        ((0.5 * alpha).ln() / nf).exp()
    } else {
        inc_beta_inv(kf, nf - kf + 1.0, 0.5 * alpha, false)
    };
    let upper = if k == n {
        1.0
    } else if k == 0 {
        -((0.5 * alpha).ln() / nf).exp_m1()
    } else {
        inc_beta_inv(kf + 1.0, nf - kf, 0.5 * alpha, true)
    };
    Ok((lower, upper))
}

/// The one-sided Clopper–Pearson upper bound: B⁻¹(confidence; k + 1, n − k). For k = 0
/// it is 1 − (1 − confidence)^{1/n} ≈ −ln(1 − confidence)/n (1.07e-9 for the seed's
/// 2 809 400 000 measurements at 95 %).
pub fn clopper_pearson_upper(k: u64, n: u64, confidence: f64) -> Result<f64, StatsError> {
    check_binomial(k, n, confidence)?;
    let alpha = 1.0 - confidence;
    let (kf, nf) = (k as f64, n as f64);
    Ok(if k == n {
        1.0
    } else if k == 0 {
        -(alpha.ln() / nf).exp_m1()
    } else {
        inc_beta_inv(kf + 1.0, nf - kf, alpha, true)
    })
}

/// Running mean and variance (Welford), mergeable (Chan et al.): merging batch
/// accumulators in a fixed order gives results independent of the thread count.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Welford {
    n: u64,
    mean: f64,
    m2: f64,
}

impl Welford {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add one value.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    /// Merge another accumulator into this one.
    pub fn merge(&mut self, o: &Welford) {
        if o.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *o;
            return;
        }
        let n = self.n + o.n;
        let d = o.mean - self.mean;
        let (na, nb) = (self.n as f64, o.n as f64);
        self.mean += d * nb / n as f64;
        self.m2 += o.m2 + d * d * na * nb / n as f64;
        self.n = n;
    }

    /// Number of values.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// Mean (NaN when empty).
    pub fn mean(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.mean
        }
    }

    /// Unbiased sample variance (NaN with fewer than two values).
    pub fn variance(&self) -> f64 {
        if self.n < 2 {
            f64::NAN
        } else {
            self.m2 / (self.n - 1) as f64
        }
    }

    /// Population variance (NaN when empty).
    pub fn population_variance(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.m2 / self.n as f64
        }
    }

    /// Sample standard deviation.
    pub fn std_dev(&self) -> f64 {
        self.variance().sqrt()
    }
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // reference values as printed by mpmath
mod tests {
    /// The crate's error nests none: `{:#}` prints its message once, as its `Display`.
    #[test]
    fn the_error_has_no_nested_source_to_repeat() {
        use std::error::Error as _;
        let e = clopper_pearson(3, 2, 0.95).unwrap_err();
        assert!(e.source().is_none(), "{e}");
        assert_eq!(
            e.to_string(),
            "invalid binomial interval request: need 0 ≤ k ≤ n and n > 0, got k = 3, n = 2"
        );
    }

    use super::*;
    use proptest::prelude::*;

    /// (x, Φ(x)) from mpmath at 40 digits.
    const CDF: [(f64, f64); 16] = [
        (-37.5, 4.605_353_009_581_954_8e-308),
        (-30.0, 4.906_713_927_148_187e-198),
        (-20.0, 2.753_624_118_606_233_7e-89),
        (-10.0, 7.619_853_024_160_526e-24),
        (-8.0, 6.220_960_574_271_784e-16),
        (-6.0, 9.865_876_450_376_981e-10),
        (-5.0, 2.866_515_718_791_939_2e-7),
        (-3.0, 0.001_349_898_031_630_094_5),
        (-1.0, 0.158_655_253_931_457_05),
        (-0.5, 0.308_537_538_725_986_9),
        (0.0, 0.5),
        (0.3, 0.617_911_422_188_952_6),
        (1.0, 0.841_344_746_068_542_9),
        (2.5, 0.993_790_334_674_223_9),
        (5.0, 0.999_999_713_348_428_1),
        (8.0, 0.999_999_999_999_999_4),
    ];

    #[test]
    fn cdf_matches_mpmath() {
        for (x, want) in CDF {
            let got = normal_cdf(x);
            let rel = ((got - want) / want).abs();
            assert!(rel < 2e-15, "Φ({x}) = {got:e}, want {want:e} (rel {rel:e})");
            assert!(((normal_sf(-x) - want) / want).abs() < 2e-15);
        }
    }

    #[test]
    fn quantile_matches_mpmath() {
        let cases = [
            (1e-300, -37.047_096_299_361_2),
            (1e-100, -21.273_453_560_965_324),
            (1e-20, -9.262_340_089_798_408),
            (1e-9, -5.997_807_015_007_687),
            (1e-6, -4.753_424_308_822_899),
            (0.001, -3.090_232_306_167_813_5),
            (0.02425, -1.972_961_051_311_885),
            (0.1, -1.281_551_565_544_600_4),
            (0.3, -0.524_400_512_708_040_8),
            (0.5, 0.0),
            (0.7, 0.524_400_512_708_040_8),
            (0.975, 1.959_963_984_540_054_2),
        ];
        for (p, want) in cases {
            let got = normal_quantile(p);
            let err = (got - want).abs();
            // 0.7 and 0.975 carry the rounding of p itself (1 − p is exact but p is not)
            let tol = if p > 0.5 {
                1e-15 * 4.0
            } else {
                2e-15 * want.abs().max(1e-300)
            };
            assert!(err <= tol, "Φ⁻¹({p}) = {got}, want {want} (err {err:e})");
        }
        assert!((normal_isf(1e-9) - 5.997_807_015_007_687).abs() < 1e-14);
        assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
        assert!(normal_quantile(1.5).is_nan());
    }

    proptest! {
        #[test]
        fn quantile_inverts_cdf(x in -37.0f64..8.0) {
            let p = normal_cdf(x);
            let back = normal_quantile(p);
            // dx = dp/φ: relative precision of p (~1e-16) over the slope.
            let tol = if x <= 0.0 { 1e-13 * x.abs().max(1.0) } else { 1e-15 / (normal_sf(x) * x.max(1.0)).max(1e-300) * 4.0 };
            prop_assert!((back - x).abs() <= tol, "x = {x}, back = {back}");
        }
    }

    #[test]
    fn clopper_pearson_matches_mpmath() {
        let cases = [
            (0u64, 10u64, 0.95, 0.0, 0.308_497_107_818_760_7),
            (
                3,
                10,
                0.95,
                0.066_739_511_177_734_49,
                0.652_452_850_059_997_2,
            ),
            (10, 10, 0.95, 0.691_502_892_181_239_2, 1.0),
            (
                5,
                100,
                0.99,
                0.010_940_333_584_790_032,
                0.135_144_682_535_623_5,
            ),
            (
                1000,
                2_809_400_000,
                0.95,
                3.342_254_675_158_287e-7,
                3.787_115_127_452_822e-7,
            ),
            (0, 2_809_400_000, 0.95, 0.0, 1.313_048_854_450_094_8e-9),
        ];
        for (k, n, c, lo, hi) in cases {
            let (l, h) = clopper_pearson(k, n, c).unwrap();
            assert!(
                (l - lo).abs() <= 1e-10 * lo,
                "k={k} n={n}: lower {l:e} want {lo:e}"
            );
            assert!(
                (h - hi).abs() <= 1e-10 * hi,
                "k={k} n={n}: upper {h:e} want {hi:e}"
            );
        }
        let u = clopper_pearson_upper(0, 2_809_400_000, 0.95).unwrap();
        assert!((u / 1.066_324_578_898_262_5e-9 - 1.0).abs() < 1e-10);
        let u = clopper_pearson_upper(1000, 2_809_400_000, 0.95).unwrap();
        assert!((u / 3.750_278_038_307_002_7e-7 - 1.0).abs() < 1e-10);
        assert!(clopper_pearson(11, 10, 0.95).is_err());
        assert!(clopper_pearson(0, 0, 0.95).is_err());
        assert!(clopper_pearson(1, 10, 1.0).is_err());
    }

    #[test]
    fn ln_gamma_known_values() {
        assert!((ln_gamma(1.0)).abs() < 1e-15);
        assert!((ln_gamma(0.5) - 0.5 * PI.ln()).abs() < 1e-15);
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-13);
        assert!((ln_gamma(100.0) - 359.134_205_369_575_4).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn welford_merge_equals_sequential(xs in proptest::collection::vec(-1e3f64..1e3, 0..60), split in 0usize..60) {
            let split = split.min(xs.len());
            let mut all = Welford::new();
            xs.iter().for_each(|&x| all.push(x));
            let (mut a, mut b) = (Welford::new(), Welford::new());
            xs[..split].iter().for_each(|&x| a.push(x));
            xs[split..].iter().for_each(|&x| b.push(x));
            a.merge(&b);
            prop_assert_eq!(a.count(), all.count());
            if xs.len() >= 2 {
                let mean = xs.iter().sum::<f64>() / xs.len() as f64;
                let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (xs.len() - 1) as f64;
                prop_assert!((a.mean() - mean).abs() < 1e-9);
                prop_assert!((a.variance() - var).abs() < 1e-9 * var.max(1.0));
                prop_assert!((all.variance() - var).abs() < 1e-9 * var.max(1.0));
            }
        }
    }
}
