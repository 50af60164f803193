//! The seed's error analysis of the transit radar, as computations (SPEC B.4, B.7, B.8).
//!
//! Each study is a pure function of a [`Scenario`] and a seed that returns one row per
//! plotted point; `radnav transit analyze <study>` turns the rows into a figure, a CSV and
//! JSON. Every stage reuses the crate's own solver and signal chain:
//!
//! - [`sensitivity`] (SPEC B.8 item 1, seed 001 Fig. 1): relative errors of V_f, μ and R
//!   against the relative timing error, for the scenario's beam spacing (a, b) and for
//!   (2a, 2b). Monte Carlo through the closed form of SPEC B.2 ([`crate::solve`]), beside
//!   the first-order prediction of [`crate::errors`] (Jacobian propagation) — two
//!   independent routes to the same numbers.
//! - [`beamwidth`] (SPEC B.4 / B.8 item 2, Fig. 2): E_t against the full beam width Q, from
//!   the formula and measured on a simulated uniform circular motion.
//! - [`threshold`] (SPEC B.8 item 3, Fig. 3): errors of V_f, Y0 and R against the threshold
//!   level, simulated passes through [`crate::chain::process`].
//! - [`filters`] (SPEC B.8 item 4, the seed's table): relative duration errors per filter
//!   at two thresholds, through [`crate::montecarlo::run`].
//! - [`interpolation`] (SPEC B.7): RMS duration error of step, linear and Lagrange crossing
//!   interpolation against the number of samples per pulse.
//!
//! # Definitions used throughout
//! - **Relative timing error** δ: each of the six crossing times gets an independent
//!   Gaussian error of standard deviation σ_t = δ·T̄, T̄ the mean of the three true pulse
//!   durations (so δ is the timing error relative to a pulse's duration).
//! - **Relative error** of a quantity x: the RMS over trials of (x̂ − x)/x. For μ the
//!   relative figure is RMS(μ̂ − μ)/|μ| (μ is an angle; its error in degrees is reported
//!   too). "Y0" is the ordinate of the track at X = 0 (the closed form's default X0).
//! - Durations errors are relative to the noise-free duration at the same threshold
//!   fraction (the truth of [`crate::pass`]).

use rand::Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use crate::chain::{process, ChainConfig, FilterKind};
use crate::echo::{angle_between, stream_rng, TransitStream};
use crate::errors::{closed_form_derived_covariance, derived_values, sigmas, Reference};
use crate::geometry::{crossing_times, BeamOffsets, Beams, Channel, PlaneVector, Track};
use crate::montecarlo;
use crate::pass::StraightPass;
use crate::scenario::Scenario;
use crate::signal_error::{failed, invalid, SignalError};
use crate::solve::closed_form;
use crate::Param;
use radnav_estimation::crossing::{find_crossings, longest_pulse, CrossingOptions, Interpolation};

// ------------------------------------------------------------------------------------
// Shared helpers

/// The scenario's straight track: through (X0, Y0) at t = 0 with velocity (l, m).
pub fn scenario_track(s: &Scenario) -> Result<Track, SignalError> {
    Ok(Track::through(
        PlaneVector::new(s.pass.x0_m, s.pass.y0_m),
        0.0,
        s.velocity_mps(),
    )?)
}

/// The scenario with its recording window widened (never narrowed) so that the
/// noise-free pulses at `threshold` fit with a noise-only margin of a quarter of the mean
/// duration on each side; the widening is needed at low thresholds (at 0.1 the preset's
/// pulses last about 7 s, its window is 8 s). Errors when a channel is not crossed at
/// this threshold.
pub fn with_window_for(s: &Scenario, threshold: f64) -> Result<Scenario, SignalError> {
    if !(threshold > 0.0 && threshold < 1.0) {
        return Err(invalid(
            Param::Threshold,
            format!("must lie in (0, 1), got {threshold}"),
        ));
    }
    let mut out = s.clone();
    out.processing.threshold = threshold;
    let sp = StraightPass::from_scenario(&out)?;
    // The peak lies near the track's closest approach to a beam centre, inside the
    // scenario's window for any sensible scenario; R from the pattern at that level.
    let r = sp.radius_at(threshold * sp.peak());
    let beams = Beams::new(sp.offsets, r)?;
    let ct = crossing_times(&beams, &scenario_track(&out)?).map_err(|e| {
        invalid(
            Param::Threshold,
            format!("at threshold {threshold} (beam radius {r:.1} m): {e}"),
        )
    })?;
    let t = ct.to_array();
    let mean = Channel::ALL.iter().map(|&c| ct.duration_s(c)).sum::<f64>() / 3.0;
    let lo = t.iter().copied().fold(f64::INFINITY, f64::min) - 0.25 * mean;
    let hi = t.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 0.25 * mean;
    out.pass.t_start_s = out.pass.t_start_s.min(lo);
    out.pass.t_end_s = out.pass.t_end_s.max(hi);
    out.validate()?;
    Ok(out)
}

/// The ordinate at X = 0 of the track through (x, y) with velocity (l, m), m (NaN when
/// l = 0).
fn y_at_x0(x: f64, y: f64, l: f64, m: f64) -> f64 {
    y - x * m / l
}

fn rms(sum_sq: f64, n: usize) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        (sum_sq / n as f64).sqrt()
    }
}

// ------------------------------------------------------------------------------------
// Sensitivity (Fig. 1)

/// One point of the sensitivity study: errors at one relative timing error, one spacing,
/// by one method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityRow {
    /// `"base"` (a, b of the scenario) or `"doubled"` (2a, 2b).
    pub spacing: &'static str,
    /// Beam offset a, m.
    pub a_m: f64,
    /// Beam offset b, m.
    pub b_m: f64,
    /// `"mc"` (Monte Carlo through the closed form) or `"linear"` (Jacobian propagation).
    pub method: &'static str,
    /// Relative timing error δ (σ_t / T̄), a fraction (0.01 = 1 %).
    pub timing_rel_err: f64,
    /// σ_t = δ·T̄, s.
    pub sigma_t_s: f64,
    /// RMS relative error of V_f.
    pub v_f_rel_err: f64,
    /// RMS error of μ, degrees.
    pub mu_err_deg: f64,
    /// RMS error of μ over |μ|.
    pub mu_rel_err: f64,
    /// RMS relative error of R.
    pub r_rel_err: f64,
    /// RMS error of the solved track coordinate (Y0 for pair 1-2, X0 for pair 2-3), m.
    pub cross_err_m: f64,
    /// Monte Carlo draws (0 for `linear`).
    pub trials: usize,
    /// Draws where the closed form failed (left out of the RMS).
    pub failures: usize,
}

/// The geometry of the sensitivity study: offsets, beam radius at the scenario's
/// threshold, and the scenario's track.
fn sensitivity_geometry(s: &Scenario) -> Result<(BeamOffsets, f64, Track), SignalError> {
    let sp = StraightPass::from_scenario(s)?;
    let r = sp.radius_at(s.processing.threshold * sp.peak());
    Ok((sp.offsets, r, scenario_track(s)?))
}

/// SPEC B.8 item 1 (seed 001 Fig. 1): for the scenario's track and beam radius (at its
/// threshold), the exact crossing times of the circle model (SPEC B.1) are perturbed by
/// independent N(0, (δ·T̄)²) errors and solved by the closed form (SPEC B.2), `trials`
/// draws per δ; beside each, the first-order prediction σ_y = √(G·A·Σ_t·Aᵀ·Gᵀ) of
/// [`crate::errors`]. Both for (a, b) and (2a, 2b) with the same track and R.
///
/// The draws are common random numbers: the same standard normal vectors (seeded from
/// `seed` and the spacing) are scaled by each δ, so the curves are smooth in δ and any
/// departure from a straight line is the estimator's nonlinearity, not sampling noise.
pub fn sensitivity(
    s: &Scenario,
    timing_rel_errs: &[f64],
    trials: usize,
    seed: u64,
) -> Result<Vec<SensitivityRow>, SignalError> {
    if trials == 0 {
        return Err(invalid(Param::Trials, "must be at least 1"));
    }
    if let Some(d) = timing_rel_errs
        .iter()
        .find(|d| !(d.is_finite() && **d >= 0.0))
    {
        return Err(invalid(
            Param::TimingRelErrors,
            format!("must be finite and >= 0, got {d}"),
        ));
    }
    let (base, r_m, track) = sensitivity_geometry(s)?;
    let doubled = BeamOffsets::new(2.0 * base.a_m(), 2.0 * base.b_m())?;
    let mut rows = Vec::new();
    for (k, (name, off)) in [("base", base), ("doubled", doubled)]
        .into_iter()
        .enumerate()
    {
        let beams = Beams::new(off, r_m)?;
        let exact = crossing_times(&beams, &track).map_err(|e| {
            failed(
                "sensitivity geometry",
                format!(
                    "with {name} spacing (a = {} m, b = {} m): {e}",
                    off.a_m(),
                    off.b_m()
                ),
            )
        })?;
        let te = exact.to_array();
        let t_mean = Channel::ALL
            .iter()
            .map(|&c| exact.duration_s(c))
            .sum::<f64>()
            / 3.0;
        let sol0 = closed_form(off, exact, s.pass.x0_m, s.pass.y0_m)?;
        let reference = Reference::for_pair(sol0.pair, s.pass.x0_m, s.pass.y0_m);
        let truth = derived_values(&track, r_m, reference)?;
        let (vf, mu, r) = (truth[0], truth[1], truth[2]);
        // Common random numbers for every δ of this spacing.
        let mut rng = stream_rng(seed, 0x5e45_0000 + k as u64, TransitStream::Channel1);
        let draws: Vec<[f64; 6]> = (0..trials)
            .map(|_| core::array::from_fn(|_| rng.sample(StandardNormal)))
            .collect();
        for &delta in timing_rel_errs {
            let sigma_t = delta * t_mean;
            // Linear prediction (zero at δ = 0, where the covariance is not defined).
            let sd = if sigma_t > 0.0 {
                sigmas(&closed_form_derived_covariance(off, &sol0, [sigma_t; 6])?)
            } else {
                [0.0; 5]
            };
            rows.push(SensitivityRow {
                spacing: name,
                a_m: off.a_m(),
                b_m: off.b_m(),
                method: "linear",
                timing_rel_err: delta,
                sigma_t_s: sigma_t,
                v_f_rel_err: sd[0] / vf,
                mu_err_deg: sd[1].to_degrees(),
                mu_rel_err: sd[1] / mu.abs(),
                r_rel_err: sd[2] / r,
                cross_err_m: sd[3],
                trials: 0,
                failures: 0,
            });
            // Monte Carlo.
            let (mut sv, mut smu, mut sr, mut sc, mut ok, mut fail) =
                (0.0, 0.0, 0.0, 0.0, 0usize, 0usize);
            for z in &draws {
                let t: [f64; 6] = core::array::from_fn(|i| te[i] + sigma_t * z[i]);
                let y = crate::geometry::CrossingTimes::new(t)
                    .and_then(|ct| closed_form(off, ct, s.pass.x0_m, s.pass.y0_m))
                    .and_then(|sol| derived_values(&sol.track, sol.r_m, reference));
                match y {
                    Ok(y) => {
                        let dmu = (y[1] - mu + core::f64::consts::PI)
                            .rem_euclid(2.0 * core::f64::consts::PI)
                            - core::f64::consts::PI;
                        sv += (y[0] / vf - 1.0).powi(2);
                        smu += dmu * dmu;
                        sr += (y[2] / r - 1.0).powi(2);
                        sc += (y[3] - truth[3]).powi(2);
                        ok += 1;
                    }
                    Err(_) => fail += 1,
                }
            }
            let mu_rms = rms(smu, ok);
            rows.push(SensitivityRow {
                spacing: name,
                a_m: off.a_m(),
                b_m: off.b_m(),
                method: "mc",
                timing_rel_err: delta,
                sigma_t_s: sigma_t,
                v_f_rel_err: rms(sv, ok),
                mu_err_deg: mu_rms.to_degrees(),
                mu_rel_err: mu_rms / mu.abs(),
                r_rel_err: rms(sr, ok),
                cross_err_m: rms(sc, ok),
                trials,
                failures: fail,
            });
        }
    }
    Ok(rows)
}

// ------------------------------------------------------------------------------------
// Beam width (Fig. 2)

/// One point of the beam-width study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BeamwidthRow {
    /// Full beam width Q, degrees.
    pub beam_width_deg: f64,
    /// E_t = (Q/2 − tan(Q/2))/tan(Q/2), SPEC B.4 (negative).
    pub e_t: f64,
    /// The leading term −Q²/12.
    pub e_t_leading: f64,
    /// E_t measured on a simulated motion (see [`straight_line_error_measured`]).
    pub e_t_measured: f64,
}

/// E_t measured on geometry, independently of the closed formula: an object moves at
/// constant slant range D and constant angular rate ω across a beam of full width Q
/// (axis along +Z). Its entry and exit times are found by bisection on the angle to the
/// axis (= Q/2); the straight-line model of SPEC B.1 moves it uniformly at the
/// picture-plane speed it has on the axis (X'(0), by a central difference of the gnomonic
/// projection X = D·x/z), so its picture-plane chord is X'(0)·(t_exit − t_entry). The
/// measured E_t is that chord over the true projected chord X(t_exit) − X(t_entry), minus 1.
pub fn straight_line_error_measured(q_rad: f64) -> Result<f64, SignalError> {
    if !(q_rad > 0.0 && q_rad < 3.0) {
        return Err(invalid(
            Param::StraightWidth,
            format!("must lie in (0, 3) rad, got {q_rad}"),
        ));
    }
    let (d, omega) = (1.0e6, 1.0e-2); // m, rad/s: any values give the same ratio
    let pos = |t: f64| [d * (omega * t).sin(), 0.0, d * (omega * t).cos()];
    let axis = [0.0, 0.0, 1.0];
    let proj_x = |t: f64| {
        let p = pos(t);
        d * p[0] / p[2]
    };
    let half = 0.5 * q_rad;
    // Angle to the axis grows monotonically with |t| on (0, π/(2ω)).
    let edge = |sign: f64| {
        let (mut lo, mut hi) = (0.0, sign * 0.5 * core::f64::consts::PI / omega * 0.999);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if angle_between(pos(mid), axis) < half {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let (t_in, t_out) = (edge(-1.0), edge(1.0));
    let h = 1.0e-3 / omega * half.min(1.0);
    let v0 = (proj_x(h) - proj_x(-h)) / (2.0 * h);
    let straight = v0 * (t_out - t_in);
    let actual = proj_x(t_out) - proj_x(t_in);
    Ok(straight / actual - 1.0)
}

/// SPEC B.4 / B.8 item 2: E_t at each full beam width (degrees).
pub fn beamwidth(widths_deg: &[f64]) -> Result<Vec<BeamwidthRow>, SignalError> {
    widths_deg
        .iter()
        .map(|&w| {
            let q = w.to_radians();
            Ok(BeamwidthRow {
                beam_width_deg: w,
                e_t: crate::errors::straight_line_error(q)?,
                e_t_leading: -q * q / 12.0,
                e_t_measured: straight_line_error_measured(q)?,
            })
        })
        .collect()
}

// ------------------------------------------------------------------------------------
// Threshold (Fig. 3)

/// One point of the threshold study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThresholdRow {
    /// Threshold fraction of the largest peak.
    pub threshold: f64,
    /// Filter used.
    pub filter: &'static str,
    /// SNR = A/σ of the simulated passes.
    pub snr: f64,
    /// RMS relative error of V_f.
    pub v_f_rel_err: f64,
    /// RMS error of Y0 (the track's ordinate at X = 0), m.
    pub y0_err_m: f64,
    /// RMS error of Y0 over the true |Y0|.
    pub y0_rel_err: f64,
    /// True Y0, m.
    pub y0_true_m: f64,
    /// RMS relative error of R (against the true R at this threshold).
    pub r_rel_err: f64,
    /// True beam radius R at this threshold, m.
    pub r_true_m: f64,
    /// RMS error of μ, degrees.
    pub mu_err_deg: f64,
    /// RMS relative duration error.
    pub duration_rel_err_rms: f64,
    /// Passes processed without error.
    pub passes: usize,
    /// Passes that failed (no pulse, no track).
    pub failures: usize,
}

/// SPEC B.8 item 3 (seed 001 Fig. 3): `passes` simulated passes of the scenario at each
/// threshold fraction (window widened by [`with_window_for`]), processed by the signal
/// chain with `filter`; RMS errors of V_f, Y0, R against the noise-free truth at the same
/// threshold. Pass i of every threshold has the same noise (pass index i seeds it).
pub fn threshold(
    s: &Scenario,
    thresholds: &[f64],
    passes: usize,
    seed: u64,
    filter: FilterKind,
) -> Result<Vec<ThresholdRow>, SignalError> {
    if passes == 0 {
        return Err(invalid(Param::Passes, "must be at least 1"));
    }
    let mut rows = Vec::new();
    for &th in thresholds {
        let sc = with_window_for(s, th)?;
        let sp = StraightPass::from_scenario(&sc)?;
        let offsets = sc.offsets()?;
        let cfg = ChainConfig::from_scenario(&sc);
        let (mut sv, mut sy, mut sr, mut smu, mut sd, mut nd) = (0.0, 0.0, 0.0, 0.0, 0.0, 0);
        let (mut ok, mut fail) = (0usize, 0usize);
        let (mut y0_true, mut r_true) = (f64::NAN, f64::NAN);
        for i in 0..passes {
            let p = sp.simulate(
                seed,
                i as u64,
                th,
                sc.pass.sigma_range_m,
                sc.pass.sigma_radial_velocity_mps,
            )?;
            let tr = &p.truth;
            y0_true = y_at_x0(tr.x0_m, tr.y0_m, tr.l_mps, tr.m_mps);
            r_true = tr.r_m;
            let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
            match process(ch, p.t0_s, p.dt_s, offsets, filter, &cfg) {
                Ok(out) => {
                    let e = &out.track;
                    let y0 = y_at_x0(e.x0_m, e.y0_m, e.l_mps, e.m_mps);
                    sv += (e.v_f_mps / tr.v_f_mps - 1.0).powi(2);
                    sy += (y0 - y0_true).powi(2);
                    sr += (e.r_m / tr.r_m - 1.0).powi(2);
                    let dmu = (e.mu_deg - tr.mu_deg + 180.0).rem_euclid(360.0) - 180.0;
                    smu += dmu * dmu;
                    for c in 0..3 {
                        sd += (out.durations_s[c] / tr.durations_s[c] - 1.0).powi(2);
                        nd += 1;
                    }
                    ok += 1;
                }
                Err(_) => fail += 1,
            }
        }
        let y0_rms = rms(sy, ok);
        rows.push(ThresholdRow {
            threshold: th,
            filter: filter.name(),
            snr: sc.signal.snr,
            v_f_rel_err: rms(sv, ok),
            y0_err_m: y0_rms,
            y0_rel_err: y0_rms / y0_true.abs(),
            y0_true_m: y0_true,
            r_rel_err: rms(sr, ok),
            r_true_m: r_true,
            mu_err_deg: rms(smu, ok),
            duration_rel_err_rms: rms(sd, nd),
            passes: ok,
            failures: fail,
        });
    }
    Ok(rows)
}

// ------------------------------------------------------------------------------------
// Filters (the seed's table)

/// The seed's table (seed 001, text after Fig. 6; SPEC B.8 item 4): relative timing
/// errors of the durations at thresholds 0.1 and 0.7 for the raw signal, the narrow
/// filter, the wide filter and both with the sequential test (`dual`), as fractions.
/// The seed has no IMM column.
pub const SEED_FILTER_TABLE: [(f64, &str, f64); 8] = [
    (0.1, "raw", 0.08),
    (0.1, "narrow", 0.04),
    (0.1, "wide", 0.05),
    (0.1, "dual", 0.0005),
    (0.7, "raw", 0.08),
    (0.7, "narrow", 0.02),
    (0.7, "wide", 0.005),
    (0.7, "dual", 0.0001),
];

/// The seed's value for (threshold, filter), if it gives one.
pub fn seed_filter_value(threshold: f64, filter: &str) -> Option<f64> {
    SEED_FILTER_TABLE
        .iter()
        .find(|(t, f, _)| (t - threshold).abs() < 1e-9 && *f == filter)
        .map(|r| r.2)
}

/// One cell of the filter table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FilterRow {
    /// Threshold fraction.
    pub threshold: f64,
    /// raw | narrow | wide | dual | imm.
    pub filter: &'static str,
    /// RMS relative duration error over passes and channels.
    pub duration_rel_err_rms: f64,
    /// Mean relative duration error (bias).
    pub duration_rel_err_mean: f64,
    /// RMS relative error of V_f.
    pub v_f_rel_err: f64,
    /// The seed's value (fraction), if any.
    pub seed_value: Option<f64>,
    /// SNR = A/σ.
    pub snr: f64,
    /// 20·log10(SNR), dB.
    pub snr_db: f64,
    /// Passes processed without error.
    pub passes: usize,
    /// Passes that failed.
    pub failures: usize,
    /// Switches of the sequential test per pass (dual only).
    pub switches_per_pass: f64,
}

/// SPEC B.8 item 4: [`montecarlo::run`] of `passes` passes at each threshold (window
/// widened by [`with_window_for`]) with the five main filter choices.
pub fn filters(
    s: &Scenario,
    thresholds: &[f64],
    passes: usize,
    seed: u64,
) -> Result<Vec<FilterRow>, SignalError> {
    if passes == 0 {
        return Err(invalid(Param::Passes, "must be at least 1"));
    }
    let mut rows = Vec::new();
    for &th in thresholds {
        let sc = with_window_for(s, th)?;
        let params = montecarlo::MonteCarloParams::from_scenario(&sc)?;
        let sum = montecarlo::run(&params, passes, seed, &FilterKind::MAIN, |_| {})?;
        for k in FilterKind::MAIN {
            let name = k.name();
            let Some(f) = sum.filters.get(name) else {
                continue;
            };
            rows.push(FilterRow {
                threshold: th,
                filter: name,
                duration_rel_err_rms: f.duration_rel_err_rms,
                duration_rel_err_mean: f.duration_rel_err_mean,
                v_f_rel_err: f.v_f_rel_err_rms,
                seed_value: seed_filter_value(th, name),
                snr: sc.signal.snr,
                snr_db: 20.0 * sc.signal.snr.log10(),
                passes: f.passes_ok,
                failures: f.failures,
                switches_per_pass: f.switches_per_pass,
            });
        }
    }
    Ok(rows)
}

// ------------------------------------------------------------------------------------
// Interpolation (SPEC B.7)

/// The interpolation methods compared, with their names in rows.
pub const INTERPOLATIONS: [(&str, Interpolation); 4] = [
    ("step", Interpolation::Step),
    ("linear", Interpolation::Linear),
    ("lagrange2", Interpolation::Lagrange { degree: 2 }),
    ("lagrange3", Interpolation::Lagrange { degree: 3 }),
];

/// One point of the interpolation study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InterpolationRow {
    /// `"noise-free"` or `"noisy"`.
    pub case: &'static str,
    /// step | linear | lagrange2 | lagrange3.
    pub method: &'static str,
    /// Samples per mean pulse duration, T̄·f_s.
    pub samples_per_pulse: f64,
    /// Sampling rate f_s, Hz.
    pub sample_rate_hz: f64,
    /// SNR of the noisy case (`None` for noise-free).
    pub snr: Option<f64>,
    /// RMS relative duration error over trials and channels.
    pub duration_rel_err_rms: f64,
    /// Mean relative duration error.
    pub duration_rel_err_mean: f64,
    /// Trials (random sampling phases; noise realisations for `noisy`).
    pub trials: usize,
    /// Channel-trials with no pulse found (left out).
    pub failures: usize,
}

/// SPEC B.7: the scenario's noise-free pulses (all three channels) sampled at
/// f_s = N/T̄ for each N in `samples_per_pulse`, each trial with a random sampling phase
/// (uniform over one interval); crossings of the known level threshold × true peak by
/// each method of [`INTERPOLATIONS`] (the same samples for every method); duration
/// errors against the exact noise-free durations. With `noisy`, the raw Rician envelope of
/// the scenario's SNR instead, a Schmitt band of 3 σ, and the longest pulse per channel.
/// No filter: the study isolates the interpolation.
pub fn interpolation(
    s: &Scenario,
    samples_per_pulse: &[f64],
    trials: usize,
    seed: u64,
    noisy: bool,
) -> Result<Vec<InterpolationRow>, SignalError> {
    if trials == 0 {
        return Err(invalid(Param::Trials, "must be at least 1"));
    }
    let sc = with_window_for(s, s.processing.threshold)?;
    let sp = StraightPass::from_scenario(&sc)?;
    let level = sc.processing.threshold * sp.peak();
    let truth = sp.noise_free_times(level)?;
    let durations = [
        truth[1] - truth[0],
        truth[3] - truth[2],
        truth[5] - truth[4],
    ];
    let t_mean = durations.iter().sum::<f64>() / 3.0;
    let (t_lo, t_hi) = (sc.pass.t_start_s, sc.pass.t_end_s);
    let sigma = sp.echo.noise_sigma;
    let mut rows = Vec::new();
    for (ni, &n) in samples_per_pulse.iter().enumerate() {
        if !(2.0..=1.0e5).contains(&n) {
            return Err(invalid(
                Param::SamplesPerPulse,
                format!("must lie in [2, 1e5], got {n}"),
            ));
        }
        let h = t_mean / n;
        let count = ((t_hi - t_lo) / h).floor() as usize;
        let mut acc = [(0.0f64, 0.0f64, 0usize, 0usize); INTERPOLATIONS.len()];
        let mut phase_rng = stream_rng(seed, 0x1e7e_0000 + ni as u64, TransitStream::RangeDoppler);
        let mut buf = vec![0.0; count];
        for trial in 0..trials {
            let t0 = t_lo + phase_rng.random::<f64>() * h;
            for (ci, (ch, stream)) in Channel::ALL
                .into_iter()
                .zip([
                    TransitStream::Channel1,
                    TransitStream::Channel2,
                    TransitStream::Channel3,
                ])
                .enumerate()
            {
                let mut rng = stream_rng(seed, ((ni as u64) << 32) | trial as u64, stream);
                for (k, v) in buf.iter_mut().enumerate() {
                    let a = sp.noise_free(ch, t0 + k as f64 * h);
                    *v = if noisy {
                        sp.echo.envelope(a, &mut rng)
                    } else {
                        a
                    };
                }
                for (m, (_, method)) in INTERPOLATIONS.iter().enumerate() {
                    let opts = CrossingOptions {
                        threshold: level,
                        hysteresis: if noisy { 3.0 * sigma } else { 0.0 },
                        method: *method,
                        noise_sigma: if noisy { sigma } else { 0.0 },
                    };
                    let cs = find_crossings(&buf, t0, h, &opts)?;
                    match longest_pulse(&cs) {
                        Some((a, b)) => {
                            let e = (b.time_s - a.time_s) / durations[ci] - 1.0;
                            acc[m].0 += e * e;
                            acc[m].1 += e;
                            acc[m].2 += 1;
                        }
                        None => acc[m].3 += 1,
                    }
                }
            }
        }
        for (m, (name, _)) in INTERPOLATIONS.iter().enumerate() {
            let (s2, s1, k, fail) = acc[m];
            rows.push(InterpolationRow {
                case: if noisy { "noisy" } else { "noise-free" },
                method: name,
                samples_per_pulse: n,
                sample_rate_hz: 1.0 / h,
                snr: noisy.then_some(sp.echo.snr()),
                duration_rel_err_rms: rms(s2, k),
                duration_rel_err_mean: if k > 0 { s1 / k as f64 } else { f64::NAN },
                trials,
                failures: fail,
            });
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests;
