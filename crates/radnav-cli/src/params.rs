//! Library parameters as the command line names them: the library's value errors carry
//! a typed [`Param`]; this module words them with the flag that sets the parameter, or,
//! for a parameter that comes from a scenario file, its key there.

pub use radnav_io::flags::{resolve_flag, transit_sim_flag, transit_solve_flag, trial_flag};
use radnav_io::lander::scenario::scenario_key;
use radnav_lander::Param;
use radnav_transit::Param as TransitParam;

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
