//! Library parameters as the command line names them: the library's value errors carry
//! a typed [`Param`]; this module words them with the flag that sets the parameter, or,
//! for a parameter that comes from a scenario file, its key there.

use radnav_io::lander::scenario::scenario_key;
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

/// A landing-radar library error of a scenario's descent or trial, as the command line
/// reports it: a value error as `NAME: reason`, NAME the trial's flag
/// ([`trial_flag`]) or else the scenario key ([`scenario_key`]); any other error as the
/// library words it.
pub fn scenario_error(e: impl Into<radnav_lander::Error>) -> anyhow::Error {
    let e = e.into();
    match e.invalid_parameter() {
        Some((param, reason)) => {
            let name = trial_flag(param).unwrap_or_else(|| scenario_key(param));
            anyhow::anyhow!("{name}: {reason}")
        }
        None => anyhow::Error::new(e),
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

/// A landing-radar library error as the command line reports it: a value error of a
/// parameter that `flag` names as `FLAG: reason`; any other error as the library words
/// it.
pub fn lander_error(
    e: impl Into<radnav_lander::Error>,
    flag: impl Fn(Param) -> Option<&'static str>,
) -> anyhow::Error {
    let e = e.into();
    match e.invalid_parameter() {
        Some((param, reason)) => match flag(param) {
            Some(name) => anyhow::anyhow!("{name}: {reason}"),
            None => anyhow::Error::new(e),
        },
        None => anyhow::Error::new(e),
    }
}

/// A transit library error as the command line reports it: a value error of a parameter
/// that `flag` names (a flag, or a field of the input line) as `NAME: reason`; any other
/// error as the library words it.
pub fn transit_error(
    e: impl Into<radnav_transit::Error>,
    flag: impl Fn(TransitParam) -> Option<&'static str>,
) -> anyhow::Error {
    let e = e.into();
    match e.invalid_parameter() {
        Some((param, reason)) => match flag(param) {
            Some(name) => anyhow::anyhow!("{name}: {reason}"),
            None => anyhow::Error::new(e),
        },
        None => anyhow::Error::new(e),
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use radnav_lander::trial::shard_runs;

    /// The long flags of a subcommand (`["lander", "resolve"]`).
    fn long_flags(path: &[&str]) -> Vec<String> {
        use clap::CommandFactory;
        let mut cmd = crate::Cli::command();
        for p in path {
            cmd = cmd.find_subcommand(p).expect("a subcommand").clone();
        }
        cmd.get_arguments()
            .filter_map(|a| a.get_long().map(|l| format!("--{l}")))
            .collect()
    }

    /// Every flag a mapping names is a flag of its command.
    #[test]
    fn mapped_flags_are_flags_of_their_command() {
        let check = |path: &[&str], names: Vec<&'static str>| {
            let flags = long_flags(path);
            for n in names {
                for f in n.split(" with ") {
                    assert!(flags.iter().any(|x| x == f), "{path:?}: no flag {f}");
                }
            }
        };
        check(
            &["lander", "resolve"],
            Param::ALL.into_iter().filter_map(resolve_flag).collect(),
        );
        check(
            &["transit", "solve"],
            TransitParam::ALL
                .into_iter()
                .filter_map(transit_solve_flag)
                .filter(|f| f.starts_with("--"))
                .collect(),
        );
        for cmd in ["process", "montecarlo"] {
            let flags = long_flags(&["transit", cmd]);
            for p in TransitParam::ALL {
                if let Some(f) = transit_sim_flag(p, true) {
                    let used = match cmd {
                        "process" => p != TransitParam::Passes,
                        _ => matches!(p, TransitParam::Passes | TransitParam::Threshold),
                    };
                    assert!(!used || flags.iter().any(|x| x == f), "{cmd}: no flag {f}");
                }
            }
        }
        check(
            &["lander", "montecarlo"],
            Param::ALL.into_iter().filter_map(trial_flag).collect(),
        );
    }

    #[test]
    fn a_transit_flag_names_the_parameter() {
        let e = radnav_transit::BeamOffsets::new(300.0, -400.0).unwrap_err();
        assert_eq!(
            format!("{:#}", transit_error(e.clone(), transit_solve_flag)),
            "--b-m: must be positive and finite, got -400"
        );
        // A parameter no flag sets keeps the library's words.
        assert_eq!(
            format!("{:#}", transit_error(e, |_| None)),
            "beams.b_m: must be positive and finite, got -400"
        );
    }

    #[test]
    fn a_trial_flag_names_the_parameter() {
        let e = scenario_error(shard_runs(10, 3, 3).unwrap_err());
        assert_eq!(e.to_string(), "--shard: need I/N with 0 ≤ I < N, got 3/3");
    }

    #[test]
    fn a_scenario_parameter_is_named_by_its_key() {
        let p = radnav_lander::schedule::ScheduleParams {
            slot_s: -1.0,
            ..radnav_lander::schedule::ScheduleParams::seed_printed()
        };
        let e = radnav_lander::schedule::Schedule::new(&p, 4).unwrap_err();
        assert_eq!(
            format!("{:#}", scenario_error(e)),
            "instrument.slot_ms: must be finite and > 0, got -1000 ms"
        );
    }
}
