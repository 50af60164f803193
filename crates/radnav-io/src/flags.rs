//! The command line's names of the library parameters its commands set: the flags of
//! `radnav lander resolve`, `lander montecarlo`, `transit solve` and `transit process`.
//! The `radnav` binary and the Python package word a refused value alike (`--k: must be
//! …`), so both read these tables; a parameter without a flag is named by its scenario
//! key ([`crate::lander::scenario::scenario_key`],
//! [`crate::transit::scenario::scenario_key`]) or by the library.

use radnav_lander::Param;
use radnav_transit::Param as TransitParam;

/// The flag of a trial (`radnav lander montecarlo`) that sets a library parameter; the
/// other parameters of a trial come from its scenario.
pub fn trial_flag(param: Param) -> Option<&'static str> {
    match param {
        Param::Threads => Some("--threads"),
        Param::Shard => Some("--shard"),
        _ => None,
    }
}

/// The flag of `radnav lander resolve` that sets a resolver's parameter.
pub fn resolve_flag(param: Param) -> Option<&'static str> {
    Some(match param {
        Param::HalfWavelengths => "--half-wavelengths-m",
        Param::MaxRange => "--max-range-m",
        Param::UnambiguousRange => "--half-wavelengths-m with --max-range-m",
        Param::K => "--k",
        Param::Delta => "--delta",
        Param::Ratios => "--ratios",
        Param::FailureRate => "--failure-rate",
        Param::SigmaRel => "--sigma-rel",
        Param::MinSigmaRange => "--sigma-min-range-m",
        _ => return None,
    })
}

/// The flag of `radnav transit solve`, or the field of its input line, that sets a
/// transit library parameter.
pub fn transit_solve_flag(param: TransitParam) -> Option<&'static str> {
    Some(match param {
        TransitParam::BeamA => "--a-m",
        TransitParam::BeamB => "--b-m",
        TransitParam::ReferenceX => "--x0-m",
        TransitParam::ReferenceY => "--y0-m",
        TransitParam::SiteLatitude => "--site-lat-deg",
        TransitParam::SiteLongitude => "--site-lon-deg",
        TransitParam::SiteHeight => "--site-height-m",
        TransitParam::AxisAzimuth => "--axis-az-deg",
        TransitParam::AxisElevation => "--axis-el-deg",
        // The flag `--sigma-t-s` is checked before the library sees it: a library error
        // comes from the input line's list.
        TransitParam::TimingSigma => "sigmas_t_s",
        TransitParam::SlantRange => "slant_range_m",
        TransitParam::RadialVelocity => "radial_velocity_mps",
        TransitParam::SigmaRange => "sigma_range_m",
        TransitParam::SigmaRadialVelocity => "sigma_radial_velocity_mps",
        TransitParam::Epoch => "epoch_s",
        _ => return None,
    })
}

/// The flag of `radnav transit process` (and, for the threshold and the pass count,
/// `montecarlo`) that sets a transit library parameter; `threshold_flag` says whether `--threshold` was given (else the threshold
/// is the scenario's, and an error names its key).
pub fn transit_sim_flag(param: TransitParam, threshold_flag: bool) -> Option<&'static str> {
    Some(match param {
        TransitParam::BeamA => "--a-m",
        TransitParam::BeamB => "--b-m",
        TransitParam::Threshold if threshold_flag => "--threshold",
        TransitParam::NoiseSigma => "--noise-sigma",
        TransitParam::Filter => "--filter",
        TransitParam::Passes => "--passes",
        _ => return None,
    })
}
