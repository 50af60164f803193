//! Measurement noise and dropout (SPEC A.3).
//!
//! - Range noise ε, added to the true range before wrapping (B = (D + ε) mod L), drawn
//!   independently for each beam and each slot (hence each frequency):
//!   `relative` ε = D·ξ, ξ ~ N(0, σ_rel²) (the seed's model, σ_rel = 0.01); `absolute`
//!   ε ~ N(0, σ²); `snr` — phase noise from a radar-equation SNR that falls as 1/D²:
//!   SNR(D) = SNR_ref·(D_ref/D)² (power ratio), σ_φ = 1/√(2·SNR) rad (high-SNR phase
//!   noise of a complex sample), σ_B = L·σ_φ/(2π).
//! - Range-rate noise N(0, σ_v²), default σ_v = 0.05 m/s.
//! - Dropout: each slot's return is lost with probability p.

use crate::error::Param;
use crate::sim_error::SimError;

/// The range-noise model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RangeNoise {
    /// No range noise.
    None,
    /// ε = D·ξ, ξ ~ N(0, σ_rel²).
    Relative {
        /// σ_rel (dimensionless).
        sigma_rel: f64,
    },
    /// ε ~ N(0, σ²).
    Absolute {
        /// σ, m.
        sigma_m: f64,
    },
    /// Phase noise from a 1/D² SNR.
    Snr {
        /// SNR at the reference range, dB (power).
        snr_db_at_reference: f64,
        /// The reference range, m.
        reference_range_m: f64,
    },
}

impl RangeNoise {
    /// Standard deviation of ε for a true range `d_m` measured on half-wavelength `l_m`.
    #[inline]
    pub fn sigma_m(&self, d_m: f64, l_m: f64) -> f64 {
        match *self {
            RangeNoise::None => 0.0,
            RangeNoise::Relative { sigma_rel } => sigma_rel * d_m,
            RangeNoise::Absolute { sigma_m } => sigma_m,
            RangeNoise::Snr {
                snr_db_at_reference,
                reference_range_m,
            } => {
                let r = reference_range_m / d_m;
                let snr = 10f64.powf(snr_db_at_reference / 10.0) * r * r;
                l_m / (2.0 * std::f64::consts::PI) / (2.0 * snr).sqrt()
            }
        }
    }
}

/// All noise parameters of a descent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseParams {
    /// Range noise model.
    pub range: RangeNoise,
    /// Range-rate noise σ_v, m/s.
    pub range_rate_sigma_mps: f64,
    /// Probability that a slot's return is lost.
    pub dropout_probability: f64,
}

impl Default for NoiseParams {
    /// The seed's noise: σ_rel = 0.01, σ_v = 0.05 m/s, no dropout.
    fn default() -> Self {
        Self {
            range: RangeNoise::Relative { sigma_rel: 0.01 },
            range_rate_sigma_mps: 0.05,
            dropout_probability: 0.0,
        }
    }
}

impl NoiseParams {
    /// No noise at all (for exactness tests).
    pub fn none() -> Self {
        Self {
            range: RangeNoise::None,
            range_rate_sigma_mps: 0.0,
            dropout_probability: 0.0,
        }
    }

    /// Check every parameter's domain.
    pub fn validate(&self) -> Result<(), SimError> {
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        match self.range {
            RangeNoise::None => {}
            RangeNoise::Relative { sigma_rel } if !(nonneg(sigma_rel) && sigma_rel < 1.0) => {
                return Err(SimError::param(
                    Param::NoiseSigmaRel,
                    format!("must be in [0, 1), got {sigma_rel}"),
                ))
            }
            RangeNoise::Absolute { sigma_m } if !nonneg(sigma_m) => {
                return Err(SimError::param(
                    Param::NoiseSigma,
                    format!("must be finite and ≥ 0, got {sigma_m}"),
                ))
            }
            RangeNoise::Snr {
                snr_db_at_reference,
                reference_range_m,
            } => {
                if !snr_db_at_reference.is_finite() {
                    return Err(SimError::param(Param::NoiseSnr, "must be finite"));
                }
                if !(reference_range_m.is_finite() && reference_range_m > 0.0) {
                    return Err(SimError::param(
                        Param::NoiseReferenceRange,
                        format!("must be finite and > 0, got {reference_range_m}"),
                    ));
                }
            }
            _ => {}
        }
        if !nonneg(self.range_rate_sigma_mps) {
            return Err(SimError::param(
                Param::RangeRateSigma,
                format!("must be finite and ≥ 0, got {}", self.range_rate_sigma_mps),
            ));
        }
        if !(0.0..=1.0).contains(&self.dropout_probability) {
            return Err(SimError::param(
                Param::DropoutProbability,
                format!("must be in [0, 1], got {}", self.dropout_probability),
            ));
        }
        Ok(())
    }
}

/// The residue B = x mod L in [0, L) (guarding the rounding of rem_euclid at −0).
#[inline]
pub fn wrap(x_m: f64, l_m: f64) -> f64 {
    let b = x_m.rem_euclid(l_m);
    if b >= l_m {
        0.0
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn sigmas() {
        assert_eq!(
            RangeNoise::Relative { sigma_rel: 0.01 }.sigma_m(4257.0, 2438.0),
            42.57
        );
        assert_eq!(
            RangeNoise::Absolute { sigma_m: 3.0 }.sigma_m(4257.0, 2438.0),
            3.0
        );
        let snr = RangeNoise::Snr {
            snr_db_at_reference: 20.0,
            reference_range_m: 1000.0,
        };
        // SNR 100 at 1 km: σ_φ = 1/√200 rad; σ_B = L σ_φ / 2π.
        let want = 800.0 / (2.0 * std::f64::consts::PI) / 200f64.sqrt();
        assert_abs_diff_eq!(snr.sigma_m(1000.0, 800.0), want, epsilon = 1e-12);
        // Doubling the range quarters the SNR and doubles σ.
        assert_abs_diff_eq!(snr.sigma_m(2000.0, 800.0), 2.0 * want, epsilon = 1e-12);
    }

    #[test]
    fn wrap_is_in_range() {
        assert_eq!(wrap(-1e-17, 800.0), 0.0);
        assert_abs_diff_eq!(wrap(4257.0, 2438.0), 1819.0, epsilon = 1e-12);
        assert_abs_diff_eq!(wrap(-10.0, 800.0), 790.0, epsilon = 1e-12);
    }

    #[test]
    fn validation() {
        assert!(NoiseParams::default().validate().is_ok());
        let p = NoiseParams {
            dropout_probability: 1.5,
            ..Default::default()
        };
        assert!(p.validate().is_err());
        let p = NoiseParams {
            range: RangeNoise::Relative { sigma_rel: -0.1 },
            ..Default::default()
        };
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("noise.range.sigma_rel"));
    }
}
