//! Library parameters as the command line names them: the library's value errors carry
//! a typed [`Param`]; this module words them with the flag that sets the parameter, or,
//! for a parameter that comes from a scenario file, its key there.

use radnav_io::lander::scenario::scenario_key;
use radnav_lander::Param;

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

#[cfg(test)]
mod tests {
    use super::*;
    use radnav_lander::trial::shard_runs;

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
