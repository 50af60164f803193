//! Transit-pass scenarios (TOML) and the built-in presets (SPEC B.5–B.7).
//!
//! A scenario fixes the radar (beam pattern and width, beam offsets), the pass (slant
//! range, radial velocity, picture-plane track, time window), the signal (SNR, sampling
//! rate) and the processing (threshold, filters, sequential test). Unknown keys are
//! errors; parse errors name the key and the line (from the `toml` parser).
//!
//! The preset `paper` is `scenarios/transit-paper.toml`, embedded at build time; its
//! comments document every choice.

use serde::Deserialize;

use crate::echo::{BeamPattern, EchoModel, Illumination};
use crate::geometry::{BeamOffsets, PlaneVector};
use crate::signal_error::{finite, invalid, positive, SignalError};

/// The text of the preset `paper`.
pub const PAPER_TOML: &str = include_str!("../../../scenarios/transit-paper.toml");

/// Names of the built-in presets.
pub const PRESETS: [&str; 1] = ["paper"];

/// Beam pattern family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum PatternKind {
    /// exp(−2·ln2·(θ/θ_3dB)²).
    #[default]
    Gaussian,
    /// 2·J₁(u)/u.
    Airy,
}

/// `[beams]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamsSection {
    /// Receive pattern family.
    #[serde(default)]
    pub pattern: PatternKind,
    /// Full half-power width of each receive beam, degrees.
    pub theta_3db_deg: f64,
    /// Beam-centre offset a along OY in the picture plane, m.
    pub a_m: f64,
    /// Beam-centre offset b along OX in the picture plane, m.
    pub b_m: f64,
    /// Transmit pattern: absent for even illumination.
    #[serde(default)]
    pub transmit_theta_3db_deg: Option<f64>,
    /// Transmit pattern family (with `transmit_theta_3db_deg`).
    #[serde(default)]
    pub transmit_pattern: PatternKind,
}

/// `[pass]`: a straight picture-plane track.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassSection {
    /// Slant range D of the picture plane at t = 0, m.
    pub slant_range_m: f64,
    /// Radial velocity V_D (range rate, positive receding), m/s.
    #[serde(default)]
    pub radial_velocity_mps: f64,
    /// Picture-plane velocity l along OX, m/s.
    pub l_mps: f64,
    /// Picture-plane velocity m along OY, m/s.
    pub m_mps: f64,
    /// Track point X0 at t = 0, m.
    pub x0_m: f64,
    /// Track point Y0 at t = 0, m.
    pub y0_m: f64,
    /// Start of the recording, s.
    pub t_start_s: f64,
    /// End of the recording, s.
    pub t_end_s: f64,
    /// 1-σ noise of the measured slant range, m.
    #[serde(default)]
    pub sigma_range_m: f64,
    /// 1-σ noise of the measured radial velocity, m/s.
    #[serde(default)]
    pub sigma_radial_velocity_mps: f64,
}

/// `[signal]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalSection {
    /// Peak amplitude over the noise σ per quadrature component.
    pub snr: f64,
    /// Sampling rate f_s, Hz.
    pub sample_rate_hz: f64,
    /// Noise σ per quadrature component, signal units (amplitude A = snr·σ).
    #[serde(default = "one")]
    pub noise_sigma: f64,
}

fn one() -> f64 {
    1.0
}

/// `[processing]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessingSection {
    /// Threshold as a fraction of the largest peak over the three channels.
    pub threshold: f64,
    /// Hysteresis half-band in units of the processed signal's noise σ.
    pub hysteresis_sigmas: f64,
    /// Narrow-band filter's q in units of σ²/s³ (σ² the measurement noise variance).
    pub q_narrow: f64,
    /// Wide-band filter's q in units of σ²/s³.
    pub q_wide: f64,
    /// Wald's α = P(output wide | narrow model true).
    pub alpha: f64,
    /// Wald's β = P(output narrow | wide model true).
    pub beta: f64,
    /// IMM: probability per sample of switching model.
    pub imm_switch_prob: f64,
}

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A name for reports.
    #[serde(default)]
    pub name: String,
    /// The radar's beams.
    pub beams: BeamsSection,
    /// The pass.
    pub pass: PassSection,
    /// The signal.
    pub signal: SignalSection,
    /// The processing.
    pub processing: ProcessingSection,
}

impl Scenario {
    /// Parse and check a scenario; `source_name` names it in errors.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Self, SignalError> {
        let s: Scenario = toml::from_str(text).map_err(|e| SignalError::Scenario {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })?;
        s.validate()?;
        Ok(s)
    }

    /// A built-in preset by name.
    pub fn preset(name: &str) -> Result<Self, SignalError> {
        match name {
            "paper" => Self::from_toml(PAPER_TOML, "preset paper"),
            _ => Err(invalid(
                "preset",
                format!("unknown preset {name:?}; known: {}", PRESETS.join(", ")),
            )),
        }
    }

    /// Check every value's domain; errors name the key.
    pub fn validate(&self) -> Result<(), SignalError> {
        let b = &self.beams;
        positive("beams.theta_3db_deg", b.theta_3db_deg)?;
        positive("beams.a_m", b.a_m)?;
        positive("beams.b_m", b.b_m)?;
        if let Some(t) = b.transmit_theta_3db_deg {
            positive("beams.transmit_theta_3db_deg", t)?;
        }
        let p = &self.pass;
        positive("pass.slant_range_m", p.slant_range_m)?;
        for (k, v) in [
            ("pass.radial_velocity_mps", p.radial_velocity_mps),
            ("pass.l_mps", p.l_mps),
            ("pass.m_mps", p.m_mps),
            ("pass.x0_m", p.x0_m),
            ("pass.y0_m", p.y0_m),
            ("pass.t_start_s", p.t_start_s),
            ("pass.t_end_s", p.t_end_s),
        ] {
            finite(k, v)?;
        }
        if p.l_mps == 0.0 && p.m_mps == 0.0 {
            return Err(invalid("pass.l_mps", "l and m are both zero: no track"));
        }
        if p.t_end_s <= p.t_start_s {
            return Err(invalid(
                "pass.t_end_s",
                format!(
                    "must exceed pass.t_start_s = {}, got {}",
                    p.t_start_s, p.t_end_s
                ),
            ));
        }
        for (k, v) in [
            ("pass.sigma_range_m", p.sigma_range_m),
            (
                "pass.sigma_radial_velocity_mps",
                p.sigma_radial_velocity_mps,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(k, format!("must be finite and >= 0, got {v}")));
            }
        }
        let s = &self.signal;
        positive("signal.snr", s.snr)?;
        positive("signal.sample_rate_hz", s.sample_rate_hz)?;
        positive("signal.noise_sigma", s.noise_sigma)?;
        let n = (p.t_end_s - p.t_start_s) * s.sample_rate_hz;
        if !(2.0..=5.0e7).contains(&n) {
            return Err(invalid(
                "signal.sample_rate_hz",
                format!("the window gives {n:.0} samples per channel; need 2 ..= 5e7"),
            ));
        }
        let q = &self.processing;
        if !(q.threshold > 0.0 && q.threshold < 1.0) {
            return Err(invalid(
                "processing.threshold",
                format!("must lie in (0, 1), got {}", q.threshold),
            ));
        }
        if !(q.hysteresis_sigmas.is_finite() && q.hysteresis_sigmas >= 0.0) {
            return Err(invalid(
                "processing.hysteresis_sigmas",
                format!("must be finite and >= 0, got {}", q.hysteresis_sigmas),
            ));
        }
        positive("processing.q_narrow", q.q_narrow)?;
        positive("processing.q_wide", q.q_wide)?;
        for (k, v) in [("processing.alpha", q.alpha), ("processing.beta", q.beta)] {
            if !(v > 0.0 && v < 0.5) {
                return Err(invalid(k, format!("must lie in (0, 0.5), got {v}")));
            }
        }
        if !(q.imm_switch_prob > 0.0 && q.imm_switch_prob < 1.0) {
            return Err(invalid(
                "processing.imm_switch_prob",
                format!("must lie in (0, 1), got {}", q.imm_switch_prob),
            ));
        }
        Ok(())
    }

    /// The beam offsets (a, b).
    pub fn offsets(&self) -> Result<BeamOffsets, SignalError> {
        Ok(BeamOffsets::new(self.beams.a_m, self.beams.b_m)?)
    }

    /// The echo model of the scenario.
    pub fn echo_model(&self) -> Result<EchoModel, SignalError> {
        let pattern = |kind: PatternKind, deg: f64| match kind {
            PatternKind::Gaussian => BeamPattern::gaussian(deg.to_radians()),
            PatternKind::Airy => BeamPattern::airy(deg.to_radians()),
        };
        let receive = pattern(self.beams.pattern, self.beams.theta_3db_deg)?;
        let transmit = match self.beams.transmit_theta_3db_deg {
            None => Illumination::Even,
            Some(t) => Illumination::Pattern(pattern(self.beams.transmit_pattern, t)?),
        };
        EchoModel::new(receive, transmit, self.signal.snr, self.signal.noise_sigma)
    }

    /// Track velocity (l, m).
    pub fn velocity_mps(&self) -> PlaneVector {
        PlaneVector::new(self.pass.l_mps, self.pass.m_mps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_preset_parses_and_validates() {
        let s = Scenario::preset("paper").unwrap();
        assert_eq!(s.name, "paper");
        assert!(s.echo_model().is_ok());
        assert!(Scenario::preset("nope").is_err());
    }

    #[test]
    fn errors_name_key_and_line() {
        let bad = PAPER_TOML.replacen("snr =", "snrr =", 1);
        let e = Scenario::from_toml(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("snrr") && e.contains("line"), "{e}");
        let bad = PAPER_TOML.replacen("theta_3db_deg =", "theta_3db_deg = \"wide\" #", 1);
        let e = Scenario::from_toml(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("line") && e.contains("x.toml"), "{e}");
        let mut s = Scenario::preset("paper").unwrap();
        s.signal.snr = -1.0;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("signal.snr"), "{e}");
    }
}
