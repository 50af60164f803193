//! Monte Carlo over passes (SPEC B.8 item 4): N passes of a scenario, each with its own
//! noise (pass index i seeds the streams, so a run is deterministic per seed and pass i
//! is the same whatever N), processed with every filter choice.
//!
//! Per filter: the RMS over passes and channels of the relative duration error
//! (t_meas − t_true)/t_true against the noise-free durations at the same threshold
//! fraction; the RMS relative errors of V_f and R; the RMS error of μ (degrees); the
//! passes that failed (no pulse, no track); for `dual` the switches of the sequential test.

use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

use crate::chain::{process, ChainConfig, FilterKind};
use crate::pass::ScenarioPass;
use crate::scenario::Scenario;
use crate::signal_error::SignalError;

/// Error statistics of one filter choice.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct FilterStats {
    /// RMS relative duration error over passes and channels.
    pub duration_rel_err_rms: f64,
    /// Mean relative duration error (bias).
    pub duration_rel_err_mean: f64,
    /// RMS error of the offsets t_CA, t_CE relative to the mean true duration.
    pub offset_rel_err_rms: f64,
    /// RMS relative error of V_f.
    pub v_f_rel_err_rms: f64,
    /// RMS error of μ, degrees.
    pub mu_err_rms_deg: f64,
    /// RMS relative error of R.
    pub r_rel_err_rms: f64,
    /// Passes processed without error.
    pub passes_ok: usize,
    /// Passes that failed, and the first failure's message.
    pub failures: usize,
    /// The first failure's message.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_failure: Option<String>,
    /// Output-filter changes of the sequential test (dual only), over all passes.
    pub switches: usize,
    /// Switches per pass (dual only).
    pub switches_per_pass: f64,
}

/// The Monte Carlo summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Seed of the run.
    pub seed: u64,
    /// Passes simulated.
    pub passes: usize,
    /// Samples processed (all channels, all filter choices).
    pub samples: u64,
    /// Wall time of simulating and processing, s.
    pub wall_s: f64,
    /// Samples per second of wall time.
    pub samples_per_s: f64,
    /// SNR of the scenario.
    pub snr: f64,
    /// Threshold fraction.
    pub threshold: f64,
    /// Per filter choice.
    pub filters: BTreeMap<&'static str, FilterStats>,
}

#[derive(Default)]
struct Acc {
    d2: f64,
    d1: f64,
    nd: usize,
    o2: f64,
    no: usize,
    v2: f64,
    mu2: f64,
    r2: f64,
    ok: usize,
    fail: usize,
    first: Option<String>,
    switches: usize,
}

/// Run `passes` passes of `scenario` with `seed` through `filters`; `progress` is called
/// after each pass with its index.
pub fn run(
    scenario: &Scenario,
    passes: usize,
    seed: u64,
    filters: &[FilterKind],
    mut progress: impl FnMut(usize),
) -> Result<Summary, SignalError> {
    let start = Instant::now();
    let sp = ScenarioPass::from_scenario(scenario)?;
    let offsets = scenario.offsets()?;
    let cfg = ChainConfig::from_scenario(scenario);
    let mut acc: Vec<Acc> = filters.iter().map(|_| Acc::default()).collect();
    let mut samples = 0u64;
    for i in 0..passes {
        let p = sp.simulate(
            seed,
            i as u64,
            scenario.processing.threshold,
            scenario.pass.sigma_range_m,
            scenario.pass.sigma_radial_velocity_mps,
        )?;
        let tr = &p.truth;
        let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
        let mean_dur = tr.durations_s.iter().sum::<f64>() / 3.0;
        let t = tr.times_s;
        let true_off = [t[0] - t[2], t[4] - t[2]];
        for (k, a) in filters.iter().zip(acc.iter_mut()) {
            samples += ch.iter().map(|c| c.len() as u64).sum::<u64>();
            match process(ch, p.t0_s, p.dt_s, offsets, *k, &cfg) {
                Ok(out) => {
                    a.ok += 1;
                    for c in 0..3 {
                        let e = out.durations_s[c] / tr.durations_s[c] - 1.0;
                        a.d2 += e * e;
                        a.d1 += e;
                        a.nd += 1;
                    }
                    for (o, t) in out.offsets_s.iter().zip(true_off) {
                        let e = (o - t) / mean_dur;
                        a.o2 += e * e;
                        a.no += 1;
                    }
                    let ev = out.track.v_f_mps / tr.v_f_mps - 1.0;
                    let mut emu = out.track.mu_deg - tr.mu_deg;
                    emu = (emu + 180.0).rem_euclid(360.0) - 180.0;
                    let er = out.track.r_m / tr.r_m - 1.0;
                    a.v2 += ev * ev;
                    a.mu2 += emu * emu;
                    a.r2 += er * er;
                    a.switches += out.switches();
                }
                Err(e) => {
                    a.fail += 1;
                    if a.first.is_none() {
                        a.first = Some(format!("pass {i}: {e}"));
                    }
                }
            }
        }
        progress(i);
    }
    let wall_s = start.elapsed().as_secs_f64();
    let rms = |s: f64, n: usize| {
        if n > 0 {
            (s / n as f64).sqrt()
        } else {
            f64::NAN
        }
    };
    let mut map = BTreeMap::new();
    for (k, a) in filters.iter().zip(acc) {
        map.insert(
            k.name(),
            FilterStats {
                duration_rel_err_rms: rms(a.d2, a.nd),
                duration_rel_err_mean: if a.nd > 0 {
                    a.d1 / a.nd as f64
                } else {
                    f64::NAN
                },
                offset_rel_err_rms: rms(a.o2, a.no),
                v_f_rel_err_rms: rms(a.v2, a.ok),
                mu_err_rms_deg: rms(a.mu2, a.ok),
                r_rel_err_rms: rms(a.r2, a.ok),
                passes_ok: a.ok,
                failures: a.fail,
                first_failure: a.first,
                switches: a.switches,
                switches_per_pass: if a.ok > 0 {
                    a.switches as f64 / a.ok as f64
                } else {
                    0.0
                },
            },
        );
    }
    Ok(Summary {
        scenario: scenario.name.clone(),
        seed,
        passes,
        samples,
        wall_s,
        samples_per_s: samples as f64 / wall_s.max(1e-12),
        snr: scenario.signal.snr,
        threshold: scenario.processing.threshold,
        filters: map,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_filters_help() {
        let s = Scenario::preset("paper").unwrap();
        let a = run(&s, 4, 11, &FilterKind::MAIN, |_| {}).unwrap();
        let b = run(&s, 4, 11, &FilterKind::MAIN, |_| {}).unwrap();
        for k in ["raw", "narrow", "wide", "dual", "imm"] {
            assert_eq!(
                a.filters[k].duration_rel_err_rms,
                b.filters[k].duration_rel_err_rms
            );
            assert_eq!(
                a.filters[k].failures, 0,
                "{k}: {:?}",
                a.filters[k].first_failure
            );
        }
    }

    /// The switching claim on the preset (slow: `cargo test --release -p radnav-transit
    /// dual_beats -- --ignored`): over 100 passes the dual filter's duration error is no
    /// worse than either single filter's (within 10 %) and below the raw signal's, with
    /// switches made.
    #[test]
    #[ignore]
    fn dual_beats_single_filters_on_paper() {
        let s = Scenario::preset("paper").unwrap();
        for seed in [1, 2] {
            let r = run(&s, 100, seed, &FilterKind::MAIN, |_| {}).unwrap();
            let d = |k: &str| r.filters[k].duration_rel_err_rms;
            assert!(
                d("dual") <= 1.1 * d("narrow").min(d("wide")),
                "seed {seed}: {:?}",
                r.filters
            );
            assert!(d("dual") < d("raw"));
            assert!(r.filters["dual"].switches > 0);
        }
    }

    /// Tuning aid: `cargo test --release -p radnav-transit tune -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn tune() {
        let mut s = Scenario::preset("paper").unwrap();
        let n: usize = std::env::var("TUNE_N")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(30);
        if let Some(v) = std::env::var("TUNE_QN").ok().and_then(|v| v.parse().ok()) {
            s.processing.q_narrow = v;
        }
        if let Some(v) = std::env::var("TUNE_QW").ok().and_then(|v| v.parse().ok()) {
            s.processing.q_wide = v;
        }
        if let Some(v) = std::env::var("TUNE_AB").ok().and_then(|v| v.parse().ok()) {
            s.processing.alpha = v;
            s.processing.beta = v;
        }
        if let Some(v) = std::env::var("TUNE_SNR").ok().and_then(|v| v.parse().ok()) {
            s.signal.snr = v;
        }
        if let Some(v) = std::env::var("TUNE_TH").ok().and_then(|v| v.parse().ok()) {
            s.processing.threshold = v;
        }
        let r = run(&s, n, 1, &FilterKind::ALL, |_| {}).unwrap();
        println!(
            "qn {} qw {} ab {} snr {} th {}  wall {:.2}s",
            s.processing.q_narrow,
            s.processing.q_wide,
            s.processing.alpha,
            s.signal.snr,
            s.processing.threshold,
            r.wall_s
        );
        for (k, f) in &r.filters {
            println!(
                "{k:>10}: dur rms {:.5} mean {:+.5} off {:.5} vf {:.5} mu {:.3} r {:.5} fail {} sw/pass {:.1}",
                f.duration_rel_err_rms,
                f.duration_rel_err_mean,
                f.offset_rel_err_rms,
                f.v_f_rel_err_rms,
                f.mu_err_rms_deg,
                f.r_rel_err_rms,
                f.failures,
                f.switches_per_pass
            );
        }
    }
}
