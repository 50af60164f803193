//! The error type of the transit-radar algorithms, and [`Param`], the typed name of a
//! parameter that a value error refuses.

use std::fmt;
use thiserror::Error;

/// A parameter of the transit-radar library, as a value error names it.
///
/// Library errors carry a `Param` rather than a string, so that each front end names the
/// parameter in its own terms: the scenario files by their TOML key (`radnav-io`), the
/// command line by its flag. [`Param::name`] is the library's own name: for a value of a
/// [`Scenario`](crate::scenario::Scenario), its section and field (`signal.snr`,
/// `orbit.search_span_min`, the fields of the `[orbit]` section under `orbit`); for a
/// value of another library type, the field or argument that holds it (`site.latitude_deg`
/// of a [`Site`](crate::topocentric::Site), `radius_m` of [`Beams::new`](crate::Beams::new)).
/// The slant range, the radial velocity and the picture-plane velocity and their σ are
/// the pass's wherever they are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Param {
    /// The receive beams' full half-power width, degrees.
    BeamWidth,
    /// The transmit beam's full half-power width, degrees.
    TransmitBeamWidth,
    /// The beam-centre offset a along OY, m.
    BeamA,
    /// The beam-centre offset b along OX, m.
    BeamB,
    /// The slant range D, m.
    SlantRange,
    /// The radial velocity V_D, m/s.
    RadialVelocity,
    /// The picture-plane velocity l along OX, m/s.
    L,
    /// The picture-plane velocity m along OY, m/s.
    M,
    /// The pass's track point X0 at t = 0, m.
    X0,
    /// The pass's track point Y0 at t = 0, m.
    Y0,
    /// The start of a straight pass's recording, s.
    TStart,
    /// The end of a straight pass's recording, s.
    TEnd,
    /// The 1-σ noise of the measured slant range, m.
    SigmaRange,
    /// The 1-σ noise of the measured radial velocity, m/s.
    SigmaRadialVelocity,
    /// The orbit of a scenario as a whole (its `[orbit]` section).
    Orbit,
    /// The orbit site's latitude, degrees.
    OrbitLatitude,
    /// The orbit site's longitude, degrees.
    OrbitLongitude,
    /// The orbit site's height, m.
    OrbitHeight,
    /// Where the radio axis points (closest, time or elevation).
    Pointing,
    /// The pointing time, minutes after the epoch.
    PointingTime,
    /// The pointing elevation, degrees.
    PointingElevation,
    /// The pass search's start, minutes after the epoch.
    SearchStart,
    /// The pass search's length, minutes.
    SearchSpan,
    /// The least culmination elevation of an accepted pass, degrees.
    MinPeakElevation,
    /// UT1 − UTC, s.
    Ut1MinusUtc,
    /// The orbit's picture-plane point X at the pointing time, m.
    OffsetX,
    /// The orbit's picture-plane point Y at the pointing time, m.
    OffsetY,
    /// The start of an orbit pass's recording, s from the pointing time.
    OrbitTStart,
    /// The end of an orbit pass's recording, s from the pointing time.
    OrbitTEnd,
    /// The SNR (peak amplitude over the noise σ).
    Snr,
    /// The sampling rate, Hz.
    SampleRate,
    /// The noise σ per quadrature component.
    NoiseSigma,
    /// The threshold, a fraction of the largest peak.
    Threshold,
    /// The hysteresis half-band, noise σ.
    Hysteresis,
    /// The narrow-band filter's q, σ²/s³.
    QNarrow,
    /// The wide-band filter's q, σ²/s³.
    QWide,
    /// Wald's α.
    Alpha,
    /// Wald's β.
    Beta,
    /// The IMM's switching probability per sample.
    ImmSwitchProb,
    /// A beam pattern's full half-power width, radians.
    PatternWidth,
    /// The common beam radius R, m.
    BeamRadius,
    /// A track's point X, m.
    TrackPointX,
    /// A track's point Y, m.
    TrackPointY,
    /// The time at a track's point, s.
    TrackTime,
    /// A track's signed offset from the origin, m.
    TrackOffset,
    /// A track's time of closest approach to the origin, s.
    TrackTca,
    /// The picture-plane speed V_f, m/s.
    PictureSpeed,
    /// The closed form's reference line X0, m.
    ReferenceX,
    /// The closed form's reference line Y0, m.
    ReferenceY,
    /// A site's latitude, degrees.
    SiteLatitude,
    /// A site's longitude, degrees.
    SiteLongitude,
    /// A site's height, m.
    SiteHeight,
    /// The radio axis's azimuth, degrees.
    AxisAzimuth,
    /// The radio axis's elevation, degrees.
    AxisElevation,
    /// The epoch of a topocentric state, s.
    Epoch,
    /// The crossing times' standard deviations, s.
    TimingSigma,
    /// The crossing times' covariance, s².
    TimingCovariance,
    /// A beam's full angular width Q of the straight-line error, radians.
    StraightWidth,
    /// A propagation time, minutes after the epoch.
    PropagationTime,
    /// The filter choice.
    Filter,
    /// The sampling interval, s.
    SamplingInterval,
    /// A channel's samples.
    Samples,
    /// The channels of a pass (three).
    Channels,
    /// The calibration's replica count.
    CalibrationReplicas,
    /// A start point of the maximum-likelihood fit.
    MlStart,
    /// A trial count.
    Trials,
    /// A pass count.
    Passes,
    /// The relative timing errors of a sensitivity study.
    TimingRelErrors,
    /// The samples per pulse of a sampling study.
    SamplesPerPulse,
}

impl Param {
    /// Every parameter, in declaration order.
    pub const ALL: [Param; 69] = [
        Param::BeamWidth,
        Param::TransmitBeamWidth,
        Param::BeamA,
        Param::BeamB,
        Param::SlantRange,
        Param::RadialVelocity,
        Param::L,
        Param::M,
        Param::X0,
        Param::Y0,
        Param::TStart,
        Param::TEnd,
        Param::SigmaRange,
        Param::SigmaRadialVelocity,
        Param::Orbit,
        Param::OrbitLatitude,
        Param::OrbitLongitude,
        Param::OrbitHeight,
        Param::Pointing,
        Param::PointingTime,
        Param::PointingElevation,
        Param::SearchStart,
        Param::SearchSpan,
        Param::MinPeakElevation,
        Param::Ut1MinusUtc,
        Param::OffsetX,
        Param::OffsetY,
        Param::OrbitTStart,
        Param::OrbitTEnd,
        Param::Snr,
        Param::SampleRate,
        Param::NoiseSigma,
        Param::Threshold,
        Param::Hysteresis,
        Param::QNarrow,
        Param::QWide,
        Param::Alpha,
        Param::Beta,
        Param::ImmSwitchProb,
        Param::PatternWidth,
        Param::BeamRadius,
        Param::TrackPointX,
        Param::TrackPointY,
        Param::TrackTime,
        Param::TrackOffset,
        Param::TrackTca,
        Param::PictureSpeed,
        Param::ReferenceX,
        Param::ReferenceY,
        Param::SiteLatitude,
        Param::SiteLongitude,
        Param::SiteHeight,
        Param::AxisAzimuth,
        Param::AxisElevation,
        Param::Epoch,
        Param::TimingSigma,
        Param::TimingCovariance,
        Param::StraightWidth,
        Param::PropagationTime,
        Param::Filter,
        Param::SamplingInterval,
        Param::Samples,
        Param::Channels,
        Param::CalibrationReplicas,
        Param::MlStart,
        Param::Trials,
        Param::Passes,
        Param::TimingRelErrors,
        Param::SamplesPerPulse,
    ];

    /// The library's name of the parameter (see [`Param`]).
    pub fn name(self) -> &'static str {
        match self {
            Param::BeamWidth => "beams.theta_3db_deg",
            Param::TransmitBeamWidth => "beams.transmit_theta_3db_deg",
            Param::BeamA => "beams.a_m",
            Param::BeamB => "beams.b_m",
            Param::SlantRange => "pass.slant_range_m",
            Param::RadialVelocity => "pass.radial_velocity_mps",
            Param::L => "pass.l_mps",
            Param::M => "pass.m_mps",
            Param::X0 => "pass.x0_m",
            Param::Y0 => "pass.y0_m",
            Param::TStart => "pass.t_start_s",
            Param::TEnd => "pass.t_end_s",
            Param::SigmaRange => "pass.sigma_range_m",
            Param::SigmaRadialVelocity => "pass.sigma_radial_velocity_mps",
            Param::Orbit => "orbit",
            Param::OrbitLatitude => "orbit.latitude_deg",
            Param::OrbitLongitude => "orbit.longitude_deg",
            Param::OrbitHeight => "orbit.height_m",
            Param::Pointing => "orbit.pointing",
            Param::PointingTime => "orbit.pointing_time_min",
            Param::PointingElevation => "orbit.pointing_elevation_deg",
            Param::SearchStart => "orbit.search_start_min",
            Param::SearchSpan => "orbit.search_span_min",
            Param::MinPeakElevation => "orbit.min_peak_elevation_deg",
            Param::Ut1MinusUtc => "orbit.ut1_minus_utc_s",
            Param::OffsetX => "orbit.offset_x_m",
            Param::OffsetY => "orbit.offset_y_m",
            Param::OrbitTStart => "orbit.t_start_s",
            Param::OrbitTEnd => "orbit.t_end_s",
            Param::Snr => "signal.snr",
            Param::SampleRate => "signal.sample_rate_hz",
            Param::NoiseSigma => "signal.noise_sigma",
            Param::Threshold => "processing.threshold",
            Param::Hysteresis => "processing.hysteresis_sigmas",
            Param::QNarrow => "processing.q_narrow",
            Param::QWide => "processing.q_wide",
            Param::Alpha => "processing.alpha",
            Param::Beta => "processing.beta",
            Param::ImmSwitchProb => "processing.imm_switch_prob",
            Param::PatternWidth => "theta_3db_rad",
            Param::BeamRadius => "radius_m",
            Param::TrackPointX => "point_m.x",
            Param::TrackPointY => "point_m.y",
            Param::TrackTime => "time_s",
            Param::TrackOffset => "offset_m",
            Param::TrackTca => "t_ca_s",
            Param::PictureSpeed => "v_f_mps",
            Param::ReferenceX => "x0_m",
            Param::ReferenceY => "y0_m",
            Param::SiteLatitude => "site.latitude_deg",
            Param::SiteLongitude => "site.longitude_deg",
            Param::SiteHeight => "site.height_m",
            Param::AxisAzimuth => "azimuth_deg",
            Param::AxisElevation => "elevation_deg",
            Param::Epoch => "t_s",
            Param::TimingSigma => "sigma_t_s",
            Param::TimingCovariance => "covariance_s2",
            Param::StraightWidth => "q_rad",
            Param::PropagationTime => "minutes",
            Param::Filter => "filter",
            Param::SamplingInterval => "dt_s",
            Param::Samples => "samples",
            Param::Channels => "channels",
            Param::CalibrationReplicas => "calibration_replicas",
            Param::MlStart => "start",
            Param::Trials => "trials",
            Param::Passes => "passes",
            Param::TimingRelErrors => "timing_rel_errs",
            Param::SamplesPerPulse => "samples_per_pulse",
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything that can go wrong in Part B's track solution on bad input or impossible
/// geometry. Channels are numbered 1–3 and crossing times lettered A–F, as in SPEC B.1.
/// A value error reads `param: reason`; [`TransitError::invalid_parameter`] gives the two
/// apart.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TransitError {
    /// A parameter (a, b, R, a slant range…) is zero, negative or not finite.
    #[error("{param}: must be positive and finite, got {value}")]
    NonPositive { param: Param, value: f64 },
    /// A parameter that may be zero (a σ) is negative or not finite.
    #[error("{param}: must be finite and >= 0, got {value}")]
    Negative { param: Param, value: f64 },
    /// A parameter is NaN or infinite.
    #[error("{param}: must be finite, got {value}")]
    NonFinite { param: Param, value: f64 },
    /// A parameter lies outside its closed range.
    #[error("{param}: {value} is outside [{min}, {max}]")]
    OutOfRange {
        param: Param,
        value: f64,
        min: f64,
        max: f64,
    },
    /// A parameter is unusable for another reason, said in `reason`.
    #[error("{param}: {reason}")]
    Invalid { param: Param, reason: String },
    /// A crossing time is NaN or infinite.
    #[error("crossing time t_{crossing} is not finite ({value})")]
    NonFiniteTime { crossing: char, value: f64 },
    /// A channel's exit time is earlier than its entry time.
    #[error("channel {channel}: exit time t_{exit} = {exit_s} s is before entry time t_{entry} = {entry_s} s")]
    ExitBeforeEntry {
        channel: u8,
        entry: char,
        exit: char,
        entry_s: f64,
        exit_s: f64,
    },
    /// The track does not meet a beam's cross-section circle (forward model).
    #[error("the track misses channel {channel}: its distance to the centre {distance_m} m exceeds R = {radius_m} m")]
    MissesBeam {
        channel: u8,
        distance_m: f64,
        radius_m: f64,
    },
    /// The picture-plane velocity is zero or not finite.
    #[error("track velocity must be non-zero and finite, got (l, m) = ({l_mps}, {m_mps}) m/s")]
    BadVelocity { l_mps: f64, m_mps: f64 },
    /// The times cannot come from one straight track through three equal circles; the
    /// message says which consistency failed.
    #[error("times are inconsistent with one straight track through three equal circles: {0}")]
    Inconsistent(String),
    /// The least-squares problem is singular or did not converge; the message says how.
    #[error("least squares failed: {0}")]
    LeastSquares(String),
    /// The geodesy of a valid site and axis has no answer (no line of sight, an object
    /// at the site); the message says which.
    #[error("topocentric conversion: {0}")]
    Topocentric(String),
}

impl TransitError {
    /// The parameter a value error names and why it is refused (the message after
    /// `param: `); `None` for errors of the input data or the geometry.
    pub fn invalid_parameter(&self) -> Option<(Param, String)> {
        let param = match self {
            TransitError::NonPositive { param, .. }
            | TransitError::Negative { param, .. }
            | TransitError::NonFinite { param, .. }
            | TransitError::OutOfRange { param, .. }
            | TransitError::Invalid { param, .. } => *param,
            _ => return None,
        };
        let text = self.to_string();
        let reason = text
            .strip_prefix(param.name())
            .and_then(|r| r.strip_prefix(": "))
            .unwrap_or(&text);
        Some((param, reason.to_string()))
    }
}

/// Check that `value` is finite and > 0.
pub(crate) fn positive(param: Param, value: f64) -> Result<f64, TransitError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(TransitError::NonPositive { param, value })
    }
}

/// Check that `value` is finite.
pub(crate) fn finite(param: Param, value: f64) -> Result<f64, TransitError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(TransitError::NonFinite { param, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn param_names_are_distinct_and_all_is_complete() {
        let names: std::collections::BTreeSet<&str> = Param::ALL.iter().map(|p| p.name()).collect();
        assert_eq!(names.len(), Param::ALL.len());
        // Declaration order: the derived order of the enum.
        assert!(Param::ALL.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn a_value_error_splits_into_param_and_reason() {
        let e = positive(Param::BeamA, -300.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "beams.a_m: must be positive and finite, got -300"
        );
        assert_eq!(
            e.invalid_parameter(),
            Some((
                Param::BeamA,
                "must be positive and finite, got -300".to_string()
            ))
        );
        let e = TransitError::OutOfRange {
            param: Param::SiteLatitude,
            value: 95.0,
            min: -90.0,
            max: 90.0,
        };
        assert_eq!(
            e.invalid_parameter(),
            Some((Param::SiteLatitude, "95 is outside [-90, 90]".to_string()))
        );
        assert_eq!(
            TransitError::Inconsistent("x".into()).invalid_parameter(),
            None
        );
    }
}
