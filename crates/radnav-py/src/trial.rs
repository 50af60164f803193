//! `lander.montecarlo`: the statistical trial (SPEC A.4, A.7) on the library's
//! `TrialRunner`, with the GIL released, Ctrl-C checked between rounds of batches, an
//! optional progress bar on stderr, and the command line's `--json` summary
//! (`radnav_io::lander::trial_summary`).

use crate::lander::scenario_source;
use crate::{chain_msg, json_to_py, value_error};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use radnav_io::lander::bounds::{check, Work, WorkEstimate};
use radnav_io::lander::scenario::Scenario;
use radnav_io::lander::trial_summary::{trial_summary, TrialLabel};
use radnav_lander::noise::RangeNoise;
use radnav_lander::trial::{shard_runs, Trial, TrialMethod, TrialRunner, TrialSetup};
use std::ops::ControlFlow;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(montecarlo, m)?)?;
    Ok(())
}

/// "I/N" → (I, N), with the command line's messages.
fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("--shard: expected I/N (e.g. 0/3), got {s:?}"))?;
    let i: u64 = i
        .trim()
        .parse()
        .map_err(|_| format!("--shard: I in {s:?} is not a non-negative integer"))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|_| format!("--shard: N in {s:?} is not a positive integer"))?;
    if n == 0 || i >= n {
        return Err(format!("--shard: need 0 ≤ I < N, got {i}/{n}"));
    }
    Ok((i, n))
}

/// How a run ended early.
enum Stop {
    /// Ctrl-C (or another signal handler raising): the exception to re-raise.
    Signal(PyErr),
}

/// Many descents: the command line's `--json` summary as a dict.
#[pyfunction]
#[pyo3(signature = (preset, scenario, descents, seed, method, noise_rel, beams, threads, shard, progress, allow_large))]
#[allow(clippy::too_many_arguments)]
fn montecarlo<'py>(
    py: Python<'py>,
    preset: &str,
    scenario: Option<&str>,
    descents: u64,
    seed: u64,
    method: &str,
    noise_rel: Option<f64>,
    beams: usize,
    threads: Option<usize>,
    shard: Option<&str>,
    progress: bool,
    allow_large: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let (text, label, base) = scenario_source(preset, scenario, true).map_err(value_error)?;
    let sc = Scenario::parse(&text, &label)
        .map_err(|e| chain_msg("", &e))
        .map_err(value_error)?;
    let mut params = sc
        .to_params(&text, &label, &base)
        .map_err(|e| value_error(chain_msg("", &e)))?;
    if let Some(s) = noise_rel {
        if !(s.is_finite() && (0.0..1.0).contains(&s)) {
            return Err(value_error(format!(
                "--noise-rel: must be in [0, 1), got {s}"
            )));
        }
        params.noise.range = RangeNoise::Relative { sigma_rel: s };
    }
    let method = match method {
        "seed" => TrialMethod::Seed,
        "crt" => TrialMethod::Crt,
        "ml" => TrialMethod::Ml,
        other => {
            return Err(value_error(format!(
                "method: unknown method {other:?}; use seed|crt|ml"
            )))
        }
    };
    if descents == 0 {
        return Err(value_error("--descents: must be at least 1"));
    }
    let n_all = params.beams.len();
    if !(beams == 1 || beams == n_all) {
        return Err(value_error(format!(
            "--beams: 1 or {n_all} (the scenario's beams), got {beams}"
        )));
    }
    // 0 or None: all cores; more than the machine's parallelism is capped to it.
    let avail = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = threads.unwrap_or(0).min(avail);
    let runs = match shard {
        Some(s) => {
            let (i, n) = parse_shard(s).map_err(value_error)?;
            shard_runs(descents, i, n).map_err(|e| value_error(chain_msg("", &e)))?
        }
        None => 0..descents,
    };
    let est = WorkEstimate::of(&params)
        .ok_or_else(|| value_error(format!("scenario {label}: invalid trajectory")))?;
    check(&est, Work::Trial, &sc, &text, &label, allow_large)
        .map_err(|e| value_error(chain_msg("", &e)))?;
    if est.slots * (runs.end - runs.start) as f64 >= u64::MAX as f64 {
        return Err(value_error(format!(
            "--descents: {descents} descents × {} slots overflows the slot counter; run fewer descents (or shard the trial)",
            est.slots
        )));
    }
    let trial = Trial::new(TrialSetup { params, method })
        .map_err(|e| value_error(chain_msg("setting up the trial", &e)))?;
    let runner =
        TrialRunner::new(&trial, seed, threads).map_err(|e| value_error(chain_msg("", &e)))?;
    let pb = if progress {
        let pb = ProgressBar::with_draw_target(
            Some(runs.end - runs.start),
            ProgressDrawTarget::stderr_with_hz(4),
        );
        pb.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} descents  {per_sec}  elapsed {elapsed}  ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        pb
    } else {
        ProgressBar::hidden()
    };
    let t0 = Instant::now();
    let mut counts = trial.empty_counts();
    let mut stop: Option<Stop> = None;
    let start = runs.start;
    let result = py.detach(|| {
        catch_unwind(AssertUnwindSafe(|| {
            runner.run(runs.clone(), &mut counts, &mut |_, next| {
                pb.set_position(next - start);
                // Between rounds: take the GIL for a moment and run the signal handlers
                // (Ctrl-C raises KeyboardInterrupt there).
                match Python::attach(|py| py.check_signals()) {
                    Ok(()) => ControlFlow::Continue(()),
                    Err(e) => {
                        stop = Some(Stop::Signal(e));
                        ControlFlow::Break(())
                    }
                }
            })
        }))
    });
    pb.finish_and_clear();
    let next = match result {
        Ok(r) => r.map_err(|e| value_error(chain_msg("", &e)))?,
        Err(_) => {
            return Err(PyRuntimeError::new_err(
                "radnav internal error (please report): a panic in the trial",
            ))
        }
    };
    if let Some(Stop::Signal(e)) = stop {
        return Err(e);
    }
    debug_assert_eq!(next, runs.end);
    let wall_s = t0.elapsed().as_secs_f64();
    let slots = (runs.end - runs.start) * trial.descent().slot_count();
    let summary = trial_summary(
        &TrialLabel {
            scenario: &label,
            method: method.as_str(),
            seed,
            beams,
            noise_rel,
        },
        &counts,
        wall_s,
        runner.threads(),
        slots,
        shard,
    )
    .map_err(|e| value_error(chain_msg("", &e)))?;
    json_to_py(py, &summary)
}
