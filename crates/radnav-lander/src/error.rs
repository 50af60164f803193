//! The errors of the landing-radar library: [`Error`](enum@Error), the crate's one
//! error type, with each module's error nested in it, and [`Param`], the typed name of a
//! parameter that a value error refuses.

use crate::ambiguity::AmbiguityError;
use crate::analysis::AnalysisError;
use crate::sim_error::SimError;
use crate::trial::TrialError;
use std::fmt;
use thiserror::Error;

/// Everything that can go wrong in Part A's algorithms on bad input or impossible geometry.
/// Beam indices in messages are 1-based, as in the SPEC.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LanderError {
    /// A beam definition is unusable (non-finite angle, or the set is too small).
    #[error("invalid beam set: {0}")]
    InvalidBeamSet(String),
    /// The number of measurements does not match the number of beams.
    #[error("expected {expected} values (one per beam), got {got}")]
    BeamCountMismatch { expected: usize, got: usize },
    /// Fewer valid beams than the solution needs.
    #[error("{valid} valid beam(s), at least {needed} needed")]
    TooFewBeams { valid: usize, needed: usize },
    /// The valid beams do not span three dimensions (e.g. coplanar beams).
    #[error("degenerate beam geometry: the valid beams {beams:?} do not span 3-D (condition {condition:.3e})")]
    DegenerateGeometry { beams: Vec<usize>, condition: f64 },
    /// A measurement is NaN or infinite.
    #[error("{what} of beam {beam} is not finite ({value})")]
    NonFinite {
        what: &'static str,
        beam: usize,
        value: f64,
    },
    /// A slant range is zero or negative.
    #[error("range of beam {beam} must be positive, got {value} m")]
    NonPositiveRange { beam: usize, value: f64 },
    /// The ranges do not describe a surface below the instrument.
    #[error("ranges give no surface below the instrument: {0}")]
    NoSurface(String),
}

/// A parameter of the landing-radar library, as a value error names it.
///
/// Library errors carry a `Param` rather than a string, so that each front end names the
/// parameter in its own terms: the scenario files by their TOML key (`radnav-io`), the
/// command line by its flag. [`Param::name`] is the library's own name: the field path
/// in [`DescentParams`](crate::descent::DescentParams) (e.g. `schedule.slot_s`), or the
/// argument of a resolver's or study's constructor (e.g. `max_range_m`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Param {
    /// The beam set (count and angles).
    Beams,
    /// The fixed five-direction pattern angle ω.
    PatternOmega,
    /// The range [ω_min, ω_max] of the five-direction pattern angle.
    PatternOmegaRange,
    /// The slot length, s.
    SlotS,
    /// The rotation half-wavelengths, m.
    RotationHalfWavelengths,
    /// The final (low-altitude) half-wavelength, m.
    FinalHalfWavelength,
    /// The range at which the schedule switches to the final frequency, m.
    SwitchRange,
    /// The start altitude, m.
    StartAltitude,
    /// The end altitude, m.
    EndAltitude,
    /// The descent rate, m/s.
    DescentRate,
    /// The deceleration, m/s².
    Deceleration,
    /// The horizontal velocity, m/s.
    HorizontalVelocity,
    /// The attitude tilt, rad.
    Tilt,
    /// The plane terrain's slope, rad.
    TerrainSlope,
    /// A height map's grid spacing, m.
    TerrainSpacing,
    /// A height map's origin, m.
    TerrainOrigin,
    /// Relative range noise σ_rel.
    NoiseSigmaRel,
    /// Absolute range noise σ, m.
    NoiseSigma,
    /// The SNR at the reference range, dB.
    NoiseSnr,
    /// The reference range of the SNR noise model, m.
    NoiseReferenceRange,
    /// The range-rate noise σ, m/s.
    RangeRateSigma,
    /// The dropout probability.
    DropoutProbability,
    /// The resolver choice of the processing.
    Resolver,
    /// The resolver method and the frequencies it pairs.
    ResolverMethod,
    /// The `ml` resolver's prior rate sigma, m/s.
    PriorRateSigma,
    /// The surface method of the processing.
    SurfaceMethod,
    /// A resolver's half-wavelengths L_i, m.
    HalfWavelengths,
    /// A resolver's range bound D̃, m.
    MaxRange,
    /// A resolver's half-wavelengths together with its range bound (their unambiguous
    /// range must exceed the bound).
    UnambiguousRange,
    /// The seed's integer k.
    K,
    /// The seed's margin Δ.
    Delta,
    /// The CRT's integer ratios Γ_i.
    Ratios,
    /// The `ml` resolver's failure rate.
    FailureRate,
    /// The `ml` resolver's relative residue sigma.
    SigmaRel,
    /// The smallest range the `ml` resolver's relative sigma applies to, m.
    MinSigmaRange,
    /// Residue standard deviations, m.
    Sigmas,
    /// A pair's common step M, m.
    Step,
    /// The older residue's standard deviation of a pair, m.
    Sigma1,
    /// The newer residue's standard deviation of a pair, m.
    Sigma2,
    /// The frequencies of a study.
    Freqs,
    /// A true range, m.
    Range,
    /// A trial count.
    Trials,
    /// Altitude band edges, m.
    BandEdges,
    /// The worker thread count of a trial.
    Threads,
    /// The shard I/N of a trial.
    Shard,
}

impl Param {
    /// Every parameter, in declaration order (a new variant goes last, in the enum and
    /// here).
    pub const ALL: [Param; 45] = [
        Param::Beams,
        Param::PatternOmega,
        Param::PatternOmegaRange,
        Param::SlotS,
        Param::RotationHalfWavelengths,
        Param::FinalHalfWavelength,
        Param::SwitchRange,
        Param::StartAltitude,
        Param::EndAltitude,
        Param::DescentRate,
        Param::Deceleration,
        Param::HorizontalVelocity,
        Param::Tilt,
        Param::TerrainSlope,
        Param::TerrainSpacing,
        Param::TerrainOrigin,
        Param::NoiseSigmaRel,
        Param::NoiseSigma,
        Param::NoiseSnr,
        Param::NoiseReferenceRange,
        Param::RangeRateSigma,
        Param::DropoutProbability,
        Param::Resolver,
        Param::ResolverMethod,
        Param::PriorRateSigma,
        Param::SurfaceMethod,
        Param::HalfWavelengths,
        Param::MaxRange,
        Param::UnambiguousRange,
        Param::K,
        Param::Delta,
        Param::Ratios,
        Param::FailureRate,
        Param::SigmaRel,
        Param::MinSigmaRange,
        Param::Sigmas,
        Param::Step,
        Param::Sigma1,
        Param::Sigma2,
        Param::Freqs,
        Param::Range,
        Param::Trials,
        Param::BandEdges,
        Param::Threads,
        Param::Shard,
    ];

    /// The library's name of the parameter (see [`Param`]).
    pub fn name(self) -> &'static str {
        match self {
            Param::Beams => "beams",
            Param::PatternOmega => "pattern.omega",
            Param::PatternOmegaRange => "pattern.omega_range",
            Param::SlotS => "schedule.slot_s",
            Param::RotationHalfWavelengths => "schedule.rotation_half_wavelengths_m",
            Param::FinalHalfWavelength => "schedule.final_half_wavelength_m",
            Param::SwitchRange => "schedule.switch_range_m",
            Param::StartAltitude => "trajectory.start_altitude_m",
            Param::EndAltitude => "trajectory.end_altitude_m",
            Param::DescentRate => "trajectory.descent_rate_mps",
            Param::Deceleration => "trajectory.deceleration_mps2",
            Param::HorizontalVelocity => "trajectory.horizontal_velocity_mps",
            Param::Tilt => "trajectory.tilt_rad",
            Param::TerrainSlope => "terrain.slope",
            Param::TerrainSpacing => "terrain.spacing_m",
            Param::TerrainOrigin => "terrain.origin_m",
            Param::NoiseSigmaRel => "noise.range.sigma_rel",
            Param::NoiseSigma => "noise.range.sigma_m",
            Param::NoiseSnr => "noise.range.snr_db_at_reference",
            Param::NoiseReferenceRange => "noise.range.reference_range_m",
            Param::RangeRateSigma => "noise.range_rate_sigma_mps",
            Param::DropoutProbability => "noise.dropout_probability",
            Param::Resolver => "processing.resolver",
            Param::ResolverMethod => "processing.resolver (method)",
            Param::PriorRateSigma => "processing.resolver.prior_rate_sigma_mps",
            Param::SurfaceMethod => "processing.surface_method",
            Param::HalfWavelengths => "half_wavelengths_m",
            Param::MaxRange => "max_range_m",
            Param::UnambiguousRange => "half_wavelengths_m with max_range_m",
            Param::K => "k",
            Param::Delta => "delta",
            Param::Ratios => "ratios",
            Param::FailureRate => "failure_rate",
            Param::SigmaRel => "sigma_rel",
            Param::MinSigmaRange => "min_sigma_range_m",
            Param::Sigmas => "sigmas_m",
            Param::Step => "step_m",
            Param::Sigma1 => "sigma1_m",
            Param::Sigma2 => "sigma2_m",
            Param::Freqs => "freqs",
            Param::Range => "range_m",
            Param::Trials => "trials",
            Param::BandEdges => "edges_m",
            Param::Threads => "threads",
            Param::Shard => "shard",
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The one error type of the crate: each module's error as a variant, so that a caller
/// of several modules handles one type. `?` converts every module error into it;
/// [`std::error::Error::source`] reaches the nested errors (a descent error's resolver
/// error, a trial's scenario error).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// Beam geometry, velocity or surface solution ([`LanderError`]).
    #[error(transparent)]
    Geometry(#[from] LanderError),
    /// A range-ambiguity resolver ([`AmbiguityError`]).
    #[error(transparent)]
    Ambiguity(#[from] AmbiguityError),
    /// The descent simulation ([`SimError`]).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The statistical trial ([`TrialError`]).
    #[error(transparent)]
    Trial(#[from] TrialError),
    /// The error analysis ([`AnalysisError`]).
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
}

impl Error {
    /// The parameter a value error names and why it is refused, wherever in the chain of
    /// nested errors it sits; `None` for errors of the input data or the geometry.
    pub fn invalid_parameter(&self) -> Option<(Param, &str)> {
        match self {
            Error::Geometry(_) => None,
            Error::Ambiguity(e) => e.invalid_parameter(),
            Error::Sim(e) => e.invalid_parameter(),
            Error::Trial(e) => e.invalid_parameter(),
            Error::Analysis(e) => e.invalid_parameter(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::{PairCrt, SeedResolver};
    use crate::descent::DescentParams;
    use crate::trial::{shard_runs, Trial, TrialError, TrialMethod, TrialSetup};
    use std::error::Error as _;

    /// Every module error converts into the crate's [`Error`] with `?`.
    fn each_module_error(which: u8) -> Result<(), Error> {
        match which {
            0 => {
                PairCrt::new(1829.0, 1829.0)?;
            }
            1 => {
                SeedResolver::new(2438.0, 1829.0, -3, 7300.0, 0.05)?;
            }
            2 => {
                shard_runs(10, 3, 3)?;
            }
            3 => {
                crate::trajectory::Trajectory::new(crate::trajectory::TrajectoryParams {
                    descent_rate_mps: -1.0,
                    ..Default::default()
                })?;
            }
            _ => {
                crate::beams::BeamSet::new(&[(f64::NAN, 0.0)])?;
            }
        }
        Ok(())
    }

    #[test]
    fn value_errors_carry_the_typed_parameter() {
        let param = |w| {
            each_module_error(w)
                .unwrap_err()
                .invalid_parameter()
                .map(|p| p.0)
        };
        assert_eq!(param(0), Some(Param::UnambiguousRange));
        assert_eq!(param(1), Some(Param::K));
        assert_eq!(param(2), Some(Param::Shard));
        assert_eq!(param(3), Some(Param::DescentRate));
        assert_eq!(param(4), None);
    }

    /// Library messages name parameters by the library's names, never by a command-line
    /// flag.
    #[test]
    fn messages_name_no_flags() {
        for w in 0..5 {
            let e = each_module_error(w).unwrap_err().to_string();
            assert!(!e.contains("--"), "{e}");
        }
        let e = each_module_error(2).unwrap_err();
        assert_eq!(e.to_string(), "shard: need I/N with 0 ≤ I < N, got 3/3");
        assert_eq!(
            e.invalid_parameter(),
            Some((Param::Shard, "need I/N with 0 ≤ I < N, got 3/3"))
        );
    }

    /// A trial's resolver error is reachable two ways: the typed parameter through the
    /// nesting, and the resolver's error itself down the `source` chain.
    #[test]
    fn a_trial_resolver_error_keeps_its_source() {
        let mut params = DescentParams {
            beams: crate::beams::BeamSet::default(),
            schedule: crate::schedule::ScheduleParams::seed_printed(),
            trajectory: Default::default(),
            terrain: crate::terrain::Terrain::Plane(crate::terrain::Plane::level()),
            pattern: crate::pattern::PatternParams::Axis,
            noise: Default::default(),
            processing: Default::default(),
        };
        // 1829 : 1414.2 is no ratio of small integers: the pair CRT has no common step.
        params.schedule.rotation_half_wavelengths_m = vec![2438.0, 1829.0, 1414.2];
        let e = Trial::new(TrialSetup {
            params,
            method: TrialMethod::Crt,
        })
        .unwrap_err();
        let (param, reason) = e.invalid_parameter().expect("a parameter error");
        assert_eq!(param, Param::HalfWavelengths);
        assert!(
            reason.contains("not close to a ratio of integers"),
            "{reason}"
        );
        let mut chain = e.source();
        let mut found = false;
        while let Some(s) = chain {
            found |= s.downcast_ref::<AmbiguityError>().is_some();
            chain = s.source();
        }
        assert!(found, "no AmbiguityError in the source chain of {e:?}");
    }

    /// A wrapper does not repeat the message of the error it nests: no message of the
    /// chain holds a later one, down from the crate's `Error` through a trial's descent
    /// error to a resolver's.
    #[test]
    fn nested_errors_do_not_repeat_their_message() {
        let resolver = AmbiguityError::InvalidObservation("2 residues for 3 frequencies".into());
        let e = Error::from(TrialError::from(crate::SimError::from(resolver)));
        let lines = radnav_core::error_chain::messages(&e);
        for (i, l) in lines.iter().enumerate() {
            for later in &lines[i + 1..] {
                assert!(!l.contains(later.as_str()), "{lines:?}");
            }
        }
        assert_eq!(
            lines.join(": "),
            "ambiguity resolver: invalid observation: 2 residues for 3 frequencies"
        );
    }

    #[test]
    fn param_names_are_distinct() {
        let all = Param::ALL;
        let names: std::collections::BTreeSet<&str> = all.iter().map(|p| p.name()).collect();
        assert_eq!(names.len(), all.len());
    }

    /// `Param::ALL` is the enum in declaration order without gaps: a variant declared
    /// anywhere but after the last one, and missing from ALL, shifts a discriminant here.
    #[test]
    fn param_all_is_in_declaration_order() {
        for (i, p) in Param::ALL.iter().enumerate() {
            assert_eq!(*p as usize, i, "{p:?}");
        }
        assert_eq!(Param::Shard as usize + 1, Param::ALL.len());
    }
}
