//! Processing a pass (SPEC B.5–B.7): from three echo envelopes to the track.
//!
//! 1. **Noise σ.** Unless given, estimated from the raw samples where a 51-sample moving
//!    average is above half its largest value over the channels (there the Rician
//!    envelope is close to A·g + n_I; selecting on the average, not on the samples, keeps
//!    the noise's tails): σ̂ = MAD(Δ²y)/(0.6745·√6), Δ²y the second differences (the
//!    pulse's own curvature is negligible at the sampling rates used).
//! 2. **Filtering** per channel with the constant-rate model of SPEC B.6 (R = σ̂²,
//!    q = q_scenario·σ̂²): `raw` (none), `narrow`, `wide`, `dual` (both with Wald's test
//!    choosing the output, radnav-estimation's `DualFilter`), `imm` (the IMM over the same
//!    two models), `narrow-rts` (the narrow model smoothed forward–backward, an extra
//!    option: it has no lag).
//! 3. **One threshold** for all channels: the fraction × the largest processed sample over
//!    the three channels (SPEC B.5).
//! 4. **Crossing times** by linear interpolation (SPEC B.7 eq. 23) with a Schmitt trigger
//!    of half-band `hysteresis_sigmas` × the processed signal's noise σ; each channel's
//!    longest pulse gives its entry and exit.
//! 5. **Calibration** (every filter but `raw`, below): the bias of the six times is
//!    removed and their full 6×6 covariance estimated.
//! 6. **Track** by the generalised least squares on the six calibrated times with that
//!    covariance (`lsq::solve_gls`), whose parameter covariance gives the reported
//!    uncertainties (V_f's and μ's by first-order propagation); the closed form of SPEC
//!    B.2 on the same times is reported beside it (and is the track, without σ, for `raw`).
//!
//! **The error of a crossing.** On the processed signal y(t) = s(t) + b(t) + e(t) (s the
//! pulse, b the processing's deterministic error, e its noise) the crossing of the level
//! c = f·M̂ (f the threshold fraction, M̂ the largest processed sample) differs from the
//! true crossing of f·M by, to first order,
//!
//! ```text
//! t̂ − t ≈ [ f·(M̂ − M) − b(t) − e(t) ] / s'(t)
//! ```
//!
//! (a) f·(M̂ − M) is common to all six crossings: M̂ is the maximum of a noisy signal, so
//! it reads high (by about 2σ_e on the preset), the level is high, entries come late and
//! exits early together. (b) b is the filter's lag / curvature bias (below). (c) The
//! detector's envelope |s + n| is Rician, its mean √(s² + 2σ²)-like, about s + σ²/s at the
//! crossing: a level error that lengthens every pulse. (d) e is the random part, of
//! variance P (the output error variance of the filter actually used) and correlated
//! over the filter's memory, divided by the slope s'; the slope is that of the pulse, not
//! of two noisy samples. Channels have independent noise, so apart from the common term
//! (a) the times of different channels are uncorrelated; the entry and exit of a channel
//! are seconds apart, beyond the filters' memory.
//!
//! **Calibration.** (a)–(c) depend on the pulse shape and on the filter (and for `dual`
//! and `imm` on their data-driven switching, which has no closed form), so they are
//! measured on the pass itself by a parametric bootstrap: each channel's pulse is fitted
//! ([`fit_pulse`]: a Gaussian pulse in time, what a straight track through a Gaussian beam
//! gives), K replicas of the three channels are simulated from the fitted pulses with
//! Rician noise of the pass's noise σ (seeded from a digest of the data, so a pass's
//! calibration is reproducible and independent of other passes'), and each replica goes
//! through the same filter, threshold and crossing detector. The replicas' mean crossing
//! times minus the fitted pulses' exact crossings at the same fraction of their largest
//! peak is the bias (a)+(b)+(c), subtracted from the measured times; their sample
//! covariance is the 6×6 covariance of the corrected times, the common term (a) included.
//! This holds to first order in the difference between the fitted and the true pulse (the
//! bias depends on the pulse's slope and curvature, which the fit gets to a few %). `raw`
//! is not calibrated: there the noise crosses the threshold many times near each edge,
//! and the crossing the trigger keeps has a heavy-tailed error no σ describes; its times
//! are reported as found, without σ, with the reason.
//!
//! **Filter lag.** A causal filter is late on a changing signal. The constant-rate model
//! follows a ramp without lag; what it cannot follow is curvature, and its error there is
//! a level bias whose sign follows the curvature, the same on both edges of a pulse. At the
//! 0.5 level of a Gaussian beam the curvature is positive, so a sluggish (narrow) filter
//! reads low on both edges: the rising crossing comes late and the falling one early, and
//! the duration is **shortened** (it does not cancel), while the mid-time of a pulse — and
//! so the offsets t_CA, t_CE that carry μ — stays nearly unbiased. A pure delay τ would do
//! the opposite: durations exact, every time late by τ (which cancels in the offsets too).
//! `narrow-rts` removes both effects at the cost of being non-causal.

use radnav_core::rng::Stream;
use radnav_estimation::crossing::{
    find_crossings, longest_pulse, threshold_from_peak, CrossingOptions, Interpolation,
};
use radnav_estimation::imm::Imm;
use radnav_estimation::kalman::{constant_velocity, KalmanFilter, LinearModel};
use radnav_estimation::nalgebra::{Matrix2, SVector, Vector2};
use radnav_estimation::smoother::rts_smooth;
use radnav_estimation::sprt::{DualFilter, WaldThresholds};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use crate::geometry::{BeamOffsets, CrossingTimes, PlaneVector};
use crate::lsq::{solve_gls, LsqOptions, LsqSolution};
use crate::scenario::Scenario;
use crate::signal_error::{failed, invalid, positive, SignalError};
use crate::solve::{closed_form, ClosedForm};
use crate::Param;

/// Which signal the crossings are found on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterKind {
    /// The raw envelope.
    Raw,
    /// The narrow-band Kalman filter (small q).
    Narrow,
    /// The wide-band Kalman filter (large q).
    Wide,
    /// Both, Wald's sequential test choosing the output (SPEC B.6).
    Dual,
    /// The IMM estimator over the two models.
    Imm,
    /// The narrow model, RTS-smoothed (forward–backward; no lag; not causal).
    NarrowRts,
}

impl FilterKind {
    /// The five filter choices of SPEC B.8 item 4 plus the IMM, in report order.
    pub const MAIN: [FilterKind; 5] = [Self::Raw, Self::Narrow, Self::Wide, Self::Dual, Self::Imm];
    /// Every choice.
    pub const ALL: [FilterKind; 6] = [
        Self::Raw,
        Self::Narrow,
        Self::Wide,
        Self::Dual,
        Self::Imm,
        Self::NarrowRts,
    ];
    /// Whether the crossing times of this filter get an error model (module docs,
    /// "Calibration"). `raw` does not: on the unfiltered envelope the noise crosses the
    /// threshold many times around each edge, the Schmitt trigger's choice among those
    /// crossings has a heavy-tailed, far from Gaussian error, and no σ describes it.
    pub fn calibrated(self) -> bool {
        self != Self::Raw
    }

    /// Why [`Self::calibrated`] is false, for the output.
    pub fn uncalibrated_reason(self) -> Option<&'static str> {
        (!self.calibrated()).then_some(
            "uncalibrated: on the unfiltered envelope the noise crosses the threshold many times \
             near each edge; the crossing picked has a heavy-tailed error no σ describes",
        )
    }

    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Raw => "raw",
            Self::Narrow => "narrow",
            Self::Wide => "wide",
            Self::Dual => "dual",
            Self::Imm => "imm",
            Self::NarrowRts => "narrow-rts",
        }
    }
}

impl std::str::FromStr for FilterKind {
    type Err = SignalError;
    fn from_str(s: &str) -> Result<Self, SignalError> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                invalid(
                    Param::Filter,
                    format!("unknown filter {s:?}; use raw|narrow|wide|dual|imm|narrow-rts"),
                )
            })
    }
}

/// Processing parameters (the `[processing]` section of a scenario).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainConfig {
    /// Threshold fraction of the largest peak, in (0, 1).
    pub threshold: f64,
    /// Schmitt half-band in units of the processed signal's noise σ.
    pub hysteresis_sigmas: f64,
    /// Narrow filter's q, in σ²/s³.
    pub q_narrow: f64,
    /// Wide filter's q, in σ²/s³.
    pub q_wide: f64,
    /// Wald's α.
    pub alpha: f64,
    /// Wald's β.
    pub beta: f64,
    /// IMM switching probability per sample.
    pub imm_switch_prob: f64,
    /// Noise σ of the raw samples; `None`: estimate it (module docs).
    pub noise_sigma: Option<f64>,
    /// Replicas of the timing calibration (module docs, step 5; at least
    /// [`MIN_CALIBRATION_REPLICAS`]).
    pub calibration_replicas: usize,
}

/// Replicas of the timing calibration unless configured: the relative error of a variance
/// estimated from K replicas is √(2/(K − 1)), 20 % at 50 (10 % on a σ).
pub const DEFAULT_CALIBRATION_REPLICAS: usize = 50;

/// Fewest replicas accepted: the 6×6 sample covariance must be well conditioned.
pub const MIN_CALIBRATION_REPLICAS: usize = 20;

impl ChainConfig {
    /// The processing of a scenario (noise σ estimated).
    pub fn from_scenario(s: &Scenario) -> Self {
        let p = &s.processing;
        Self {
            threshold: p.threshold,
            hysteresis_sigmas: p.hysteresis_sigmas,
            q_narrow: p.q_narrow,
            q_wide: p.q_wide,
            alpha: p.alpha,
            beta: p.beta,
            imm_switch_prob: p.imm_switch_prob,
            noise_sigma: None,
            calibration_replicas: DEFAULT_CALIBRATION_REPLICAS,
        }
    }
}

/// One channel's processed signal.
#[derive(Debug, Clone, PartialEq)]
pub struct FilteredChannel {
    /// The processed samples (amplitude estimates).
    pub samples: Vec<f64>,
    /// Noise σ of the processed signal (steady-state √P₀₀ of the filter; for `dual` and
    /// `imm` that of the wide filter, the larger).
    pub sigma: f64,
    /// Output-filter changes of the sequential test (`dual` only).
    pub switches: usize,
    /// Decisions of the sequential test (`dual` only).
    pub decisions: usize,
}

/// The track solution with its uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackEstimate {
    /// "gls" (the generalised least squares on the calibrated times) or "closed_form"
    /// (a filter without calibration: no σ).
    pub method: &'static str,
    /// l, m/s.
    pub l_mps: f64,
    /// m, m/s.
    pub m_mps: f64,
    /// Track point X0, m.
    pub x0_m: f64,
    /// Track point Y0, m.
    pub y0_m: f64,
    /// Time at which (X0, Y0) is passed, s.
    pub t0_s: f64,
    /// Beam radius R, m.
    pub r_m: f64,
    /// V_f, m/s.
    pub v_f_mps: f64,
    /// μ, degrees.
    pub mu_deg: f64,
    /// 1-σ of l, m/s (from the lsq covariance; `None` without an lsq fit).
    pub sigma_l_mps: Option<f64>,
    /// 1-σ of m, m/s.
    pub sigma_m_mps: Option<f64>,
    /// 1-σ of R, m.
    pub sigma_r_m: Option<f64>,
    /// 1-σ of V_f, m/s.
    pub sigma_v_f_mps: Option<f64>,
    /// 1-σ of μ, degrees.
    pub sigma_mu_deg: Option<f64>,
    /// χ² of the lsq fit (1 degree of freedom).
    pub chi2: Option<f64>,
}

/// Everything [`process`] finds.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainOutput {
    /// The filter choice.
    pub filter: FilterKind,
    /// Noise σ of the raw samples (given or estimated).
    pub noise_sigma: f64,
    /// The processed channels.
    pub channels: [FilteredChannel; 3],
    /// The largest processed sample over the channels.
    pub peak: f64,
    /// The threshold level, signal units.
    pub threshold_level: f64,
    /// t_A … t_F, s: the crossings of the processed signal with the modelled bias
    /// ([`TimingCalibration::bias_s`]) removed; without a calibration the crossings as
    /// found.
    pub times_s: [f64; 6],
    /// The crossings as found on the processed signal, s.
    pub measured_times_s: [f64; 6],
    /// 1-σ of `times_s`, s (`None` without a calibration).
    pub sigmas_t_s: Option<[f64; 6]>,
    /// The timing calibration (bias and full covariance of the six times).
    pub calibration: Option<TimingCalibration>,
    /// Why there is no calibration (and so no σ), if there is none.
    pub uncalibrated: Option<String>,
    /// Durations t_AB, t_CD, t_EF of `times_s`, s.
    pub durations_s: [f64; 3],
    /// Offsets t_CA = t_A − t_C and t_CE = t_E − t_C of `times_s`, s.
    pub offsets_s: [f64; 2],
    /// The closed form (SPEC B.2) on the six times.
    pub closed_form: Option<ClosedForm>,
    /// Why the closed form failed, if it did.
    pub closed_form_error: Option<String>,
    /// The generalised least-squares fit with the calibration's covariance.
    pub lsq: Option<LsqSolution>,
    /// The lsq fit as a track estimate.
    pub lsq_track: Option<TrackEstimate>,
    /// Why the least squares failed or was not run, if so.
    pub lsq_error: Option<String>,
    /// The reported track: the generalised least squares (efficient for the calibrated
    /// covariance; its σ are the reported ones) when it succeeded, else the closed form
    /// without σ.
    pub track: TrackEstimate,
    /// Samples processed (all channels).
    pub samples: usize,
}

impl ChainOutput {
    /// Switches of the sequential test over the three channels.
    pub fn switches(&self) -> usize {
        self.channels.iter().map(|c| c.switches).sum()
    }
}

/// Centred moving average over 2·`half` + 1 samples (0 within `half` of either end).
fn moving_average(samples: &[f64], half: usize) -> Vec<f64> {
    let n = samples.len();
    let mut avg = vec![0.0; n];
    if n < 2 * half + 1 {
        return avg;
    }
    let mut acc: f64 = samples[..2 * half + 1].iter().sum();
    for k in half..n - half {
        if k > half {
            acc += samples[k + half] - samples[k - half - 1];
        }
        avg[k] = acc / (2 * half + 1) as f64;
    }
    avg
}

/// Noise σ from the raw samples (module docs, step 1).
pub fn estimate_noise_sigma(channels: [&[f64]; 3]) -> Result<f64, SignalError> {
    // Select on a moving average, not on the samples themselves: a test of each sample
    // against a level keeps those whose noise is high near that level and so cuts the
    // tails of the differences (4.5 % low on the preset when the samples were tested).
    const HALF: usize = 25;
    let avgs: Vec<Vec<f64>> = channels.iter().map(|ch| moving_average(ch, HALF)).collect();
    let top = avgs
        .iter()
        .flat_map(|a| a.iter())
        .fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    threshold_from_peak(&channels, 1.0)?;
    let half = 0.5 * top;
    let mut d2: Vec<f64> = Vec::new();
    for (ch, avg) in channels.iter().zip(&avgs) {
        for (k, w) in ch.windows(3).enumerate() {
            if avg[k + 1] > half {
                d2.push((w[2] - 2.0 * w[1] + w[0]).abs());
            }
        }
    }
    if d2.len() < 10 {
        return Err(invalid(
            Param::NoiseSigma,
            format!(
                "only {} sample triples where the smoothed signal is above half its peak: too few to estimate the noise; give it explicitly",
                d2.len()
            ),
        ));
    }
    let mid = d2.len() / 2;
    let (_, med, _) = d2.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let s = *med / (0.674_489_750_196_081_7 * 6f64.sqrt());
    positive(Param::NoiseSigma, s)
}

/// Steady-state √P₀₀ of a filter (the Riccati recursion does not depend on the data).
fn steady_sigma(model: LinearModel<2, 1>, p0: Matrix2<f64>) -> Result<f64, SignalError> {
    let mut kf = KalmanFilter::new(model, Vector2::zeros(), p0)?;
    for _ in 0..20_000 {
        let before = kf.covariance()[(0, 0)];
        kf.step_scalar(0.0)?;
        let after = kf.covariance()[(0, 0)];
        if (after - before).abs() <= 1e-13 * after {
            break;
        }
    }
    Ok(kf.covariance()[(0, 0)].max(0.0).sqrt())
}

/// Filter one channel with `kind` (module docs, step 2).
pub fn filter_channel(
    kind: FilterKind,
    samples: &[f64],
    dt_s: f64,
    noise_sigma: f64,
    cfg: &ChainConfig,
) -> Result<FilteredChannel, SignalError> {
    filter_channel_with(kind, samples, dt_s, noise_sigma, cfg, None)
}

/// [`filter_channel`], with the processed signal's σ given when already known (it depends
/// on the models only, and its Riccati recursion costs more than filtering a channel).
fn filter_channel_with(
    kind: FilterKind,
    samples: &[f64],
    dt_s: f64,
    noise_sigma: f64,
    cfg: &ChainConfig,
    known_sigma: Option<f64>,
) -> Result<FilteredChannel, SignalError> {
    let steady_sigma = |model, p0| match known_sigma {
        Some(s) => Ok(s),
        None => steady_sigma(model, p0),
    };
    positive(Param::SamplingInterval, dt_s)?;
    positive(Param::NoiseSigma, noise_sigma)?;
    let Some(&first) = samples.first() else {
        return Err(invalid(Param::Samples, "the channel is empty"));
    };
    let r = noise_sigma * noise_sigma;
    let narrow = constant_velocity(dt_s, cfg.q_narrow * r, r)?;
    let wide = constant_velocity(dt_s, cfg.q_wide * r, r)?;
    let x0 = Vector2::new(first, 0.0);
    let rate_sd = noise_sigma / dt_s;
    let p0 = Matrix2::new(r, 0.0, 0.0, rate_sd * rate_sd);
    let mut out = FilteredChannel {
        samples: Vec::new(),
        sigma: noise_sigma,
        switches: 0,
        decisions: 0,
    };
    match kind {
        FilterKind::Raw => out.samples = samples.to_vec(),
        FilterKind::Narrow | FilterKind::Wide => {
            let model = if kind == FilterKind::Narrow {
                narrow
            } else {
                wide
            };
            let mut kf = KalmanFilter::new(model, x0, p0)?;
            out.samples.reserve_exact(samples.len());
            for &y in samples {
                kf.step_scalar(y)?;
                out.samples.push(kf.state()[0]);
            }
            out.sigma = steady_sigma(model, p0)?;
        }
        FilterKind::Dual => {
            let th = WaldThresholds::from_error_rates(cfg.alpha, cfg.beta)?;
            let mut f = DualFilter::new(narrow, wide, x0, p0, th)?;
            let run = f.run_channel(samples)?;
            out.samples = run.output_component(0);
            out.switches = run.switches;
            out.decisions = run.decisions.len();
            out.sigma = steady_sigma(wide, p0)?;
        }
        FilterKind::Imm => {
            let p = cfg.imm_switch_prob;
            let tr = Matrix2::new(1.0 - p, p, p, 1.0 - p);
            let mut imm = Imm::new([narrow, wide], tr, SVector::from([0.5, 0.5]), x0, p0)?;
            out.samples.reserve_exact(samples.len());
            for &y in samples {
                let st = imm.step(&SVector::<f64, 1>::new(y))?;
                out.samples.push(st.x[0]);
            }
            out.sigma = steady_sigma(wide, p0)?;
        }
        FilterKind::NarrowRts => {
            let ys: Vec<SVector<f64, 1>> = samples.iter().map(|&y| SVector::from([y])).collect();
            let sm = rts_smooth(&narrow, x0, p0, &ys)?;
            out.samples = sm.x.iter().map(|x| x[0]).collect();
            // The smoothed σ is below the filtered one; the filtered figure is the guide.
            out.sigma = steady_sigma(narrow, p0)?;
        }
    }
    Ok(out)
}

/// Process a pass: channels 1–3 sampled at t_k = `t0_s` + k·`dt_s` (module docs).
pub fn process(
    channels: [&[f64]; 3],
    t0_s: f64,
    dt_s: f64,
    offsets: BeamOffsets,
    kind: FilterKind,
    cfg: &ChainConfig,
) -> Result<ChainOutput, SignalError> {
    if !(cfg.threshold > 0.0 && cfg.threshold < 1.0) {
        return Err(invalid(
            Param::Threshold,
            format!("must lie in (0, 1), got {}", cfg.threshold),
        ));
    }
    let noise_sigma = match cfg.noise_sigma {
        Some(s) => positive(Param::NoiseSigma, s)?,
        None => estimate_noise_sigma(channels)?,
    };
    let filtered: Vec<FilteredChannel> = channels
        .iter()
        .map(|ch| filter_channel(kind, ch, dt_s, noise_sigma, cfg))
        .collect::<Result<_, _>>()?;
    let filtered: [FilteredChannel; 3] = match filtered.try_into() {
        Ok(a) => a,
        Err(_) => return Err(invalid(Param::Channels, "expected three channels")),
    };
    let (level, measured_times_s) = crossing_times_of(&filtered, t0_s, dt_s, cfg)?;
    let peak = level / cfg.threshold;
    let (calibration, uncalibrated) = match kind.uncalibrated_reason() {
        Some(r) => (None, Some(r.to_string())),
        None => match calibrate(channels, t0_s, dt_s, noise_sigma, kind, cfg) {
            Ok(c) => (Some(c), None),
            Err(e) => (None, Some(format!("uncalibrated: {e}"))),
        },
    };
    let times_s: [f64; 6] = match &calibration {
        Some(c) => core::array::from_fn(|k| measured_times_s[k] - c.bias_s[k]),
        None => measured_times_s,
    };
    let sigmas_t_s = calibration
        .as_ref()
        .map(|c| core::array::from_fn(|k| c.covariance_s2[k][k].max(0.0).sqrt()));
    let ct = CrossingTimes::new(times_s)?;
    let t = times_s;
    let durations_s = [t[1] - t[0], t[3] - t[2], t[5] - t[4]];
    let offsets_s = [t[0] - t[2], t[4] - t[2]];
    let (cf, cf_err) = match closed_form(offsets, ct, 0.0, 0.0) {
        Ok(c) => (Some(c), None),
        Err(e) => (None, Some(e.to_string())),
    };
    let (lsq, lsq_err) = match (&calibration, &uncalibrated) {
        (Some(c), _) => match solve_gls(offsets, ct, c.covariance_s2, LsqOptions::default()) {
            Ok(l) => (Some(l), None),
            Err(e) => (None, Some(e.to_string())),
        },
        (None, r) => (None, r.clone()),
    };
    let track = match (&cf, &lsq) {
        (_, Some(l)) => lsq_estimate(l),
        (Some(c), None) => closed_estimate(c),
        (None, None) => {
            return Err(failed(
                "track",
                format!(
                    "neither the closed form ({}) nor the least squares ({}) gave a track",
                    cf_err.unwrap_or_default(),
                    lsq_err.unwrap_or_default()
                ),
            ))
        }
    };
    Ok(ChainOutput {
        filter: kind,
        noise_sigma,
        samples: channels.iter().map(|c| c.len()).sum(),
        channels: filtered,
        peak,
        threshold_level: level,
        times_s,
        measured_times_s,
        sigmas_t_s,
        calibration,
        uncalibrated,
        durations_s,
        offsets_s,
        closed_form: cf,
        closed_form_error: cf_err,
        lsq_track: lsq.as_ref().map(lsq_estimate),
        lsq,
        lsq_error: lsq_err,
        track,
    })
}

/// The threshold level (the fraction × the largest processed sample) and the six crossing
/// times (each channel's longest pulse) of three processed channels (module docs, 3–4).
pub fn crossing_times_of(
    filtered: &[FilteredChannel; 3],
    t0_s: f64,
    dt_s: f64,
    cfg: &ChainConfig,
) -> Result<(f64, [f64; 6]), SignalError> {
    let refs = [
        &filtered[0].samples[..],
        &filtered[1].samples[..],
        &filtered[2].samples[..],
    ];
    let level = threshold_from_peak(&refs, cfg.threshold)?;
    Ok((level, times_at_level(filtered, level, t0_s, dt_s, cfg)?))
}

/// The six crossing times of `level` (each channel's longest pulse).
pub fn times_at_level(
    filtered: &[FilteredChannel; 3],
    level: f64,
    t0_s: f64,
    dt_s: f64,
    cfg: &ChainConfig,
) -> Result<[f64; 6], SignalError> {
    let mut times_s = [0.0; 6];
    for (i, f) in filtered.iter().enumerate() {
        let opts = CrossingOptions {
            threshold: level,
            hysteresis: cfg.hysteresis_sigmas * f.sigma,
            method: Interpolation::Linear,
            noise_sigma: f.sigma,
        };
        let cs = find_crossings(&f.samples, t0_s, dt_s, &opts)?;
        let (entry, exit) = longest_pulse(&cs).ok_or(SignalError::NoPulse {
            channel: i as u8 + 1,
            threshold: level,
        })?;
        times_s[2 * i] = entry.time_s;
        times_s[2 * i + 1] = exit.time_s;
    }
    Ok(times_s)
}

/// One channel's pulse model, the Gaussian A·exp(−(t − c)²/(2w²)) that a straight track
/// through a Gaussian beam gives in the small-angle limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PulseFit {
    /// Peak amplitude A, signal units.
    pub amplitude: f64,
    /// Peak time c, s.
    pub centre_s: f64,
    /// Width w (the pulse's standard deviation in time), s.
    pub width_s: f64,
}

impl PulseFit {
    /// The model at `t_s`.
    pub fn value(&self, t_s: f64) -> f64 {
        let u = (t_s - self.centre_s) / self.width_s;
        self.amplitude * (-0.5 * u * u).exp()
    }

    /// The rising and falling times of `level` (`None` when the peak is below it).
    pub fn crossings(&self, level: f64) -> Option<(f64, f64)> {
        if !(level > 0.0 && level < self.amplitude) {
            return None;
        }
        let half = self.width_s * (2.0 * (self.amplitude / level).ln()).sqrt();
        Some((self.centre_s - half, self.centre_s + half))
    }
}

/// Fit [`PulseFit`] to one channel's raw envelope: the samples where a 51-sample moving
/// average exceeds 0.35 of its maximum (the contiguous run around it) are corrected for
/// the Rician mean (E y² = s² + 2σ², so s ≈ √(y² − 2σ²)) and fitted by the weighted
/// log-quadratic least squares of Caruana and Guo (weights ŝ², the inverse variance of
/// ln y; three passes, each weighting by the previous fit).
pub fn fit_pulse(
    samples: &[f64],
    t0_s: f64,
    dt_s: f64,
    noise_sigma: f64,
) -> Result<PulseFit, SignalError> {
    const HALF: usize = 25;
    let n = samples.len();
    if n < 2 * HALF + 1 {
        return Err(failed(
            "pulse fit",
            format!("{n} samples: too few to fit a pulse"),
        ));
    }
    let avg = moving_average(samples, HALF);
    let (kmax, &amax) = avg
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| failed("pulse fit", "no samples"))?;
    let cut = 0.35 * amax;
    let mut lo = kmax;
    while lo > HALF && avg[lo - 1] > cut {
        lo -= 1;
    }
    let mut hi = kmax;
    while hi + 1 < n - HALF && avg[hi + 1] > cut {
        hi += 1;
    }
    if hi - lo < 10 {
        return Err(failed(
            "pulse fit",
            format!("only {} samples above 0.35 of the pulse's top", hi - lo + 1),
        ));
    }
    let s2 = 2.0 * noise_sigma * noise_sigma;
    let mid = t0_s + 0.5 * (lo + hi) as f64 * dt_s;
    let scale = 0.5 * (hi - lo) as f64 * dt_s;
    let pts: Vec<(f64, f64, f64)> = (lo..=hi)
        .map(|k| {
            let y = samples[k];
            let s = (y * y - s2).max(0.01 * y * y).sqrt().max(f64::MIN_POSITIVE);
            ((t0_s + k as f64 * dt_s - mid) / scale, s, s.ln())
        })
        .collect();
    let mut coef: Option<[f64; 3]> = None;
    for _ in 0..3 {
        let mut nm = [[0.0; 3]; 3];
        let mut rhs = [0.0; 3];
        for &(u, s, ln) in &pts {
            let w = match coef {
                None => s * s,
                Some(c) => (2.0 * (c[0] + c[1] * u + c[2] * u * u)).exp(),
            };
            let b = [1.0, u, u * u];
            for i in 0..3 {
                rhs[i] += w * b[i] * ln;
                for j in 0..3 {
                    nm[i][j] += w * b[i] * b[j];
                }
            }
        }
        coef = Some(
            crate::linalg::solve_general(&nm, &rhs)
                .ok_or_else(|| failed("pulse fit", "singular normal equations"))?,
        );
    }
    let [a, b, c] = coef.unwrap_or([0.0; 3]);
    if c.is_nan() || c >= 0.0 {
        return Err(failed(
            "pulse fit",
            "the envelope has no top (no negative curvature)",
        ));
    }
    let centre_u = -b / (2.0 * c);
    let fit = PulseFit {
        amplitude: (a - b * b / (4.0 * c)).exp(),
        centre_s: mid + centre_u * scale,
        width_s: scale * (-1.0 / (2.0 * c)).sqrt(),
    };
    if !(fit.amplitude.is_finite() && fit.centre_s.is_finite() && fit.width_s > 0.0) {
        return Err(failed("pulse fit", format!("unusable fit {fit:?}")));
    }
    Ok(fit)
}

/// The error model of one pass's crossing times (module docs, "Calibration").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimingCalibration {
    /// The fitted pulse of each channel (the replicas' noise-free signal).
    pub pulses: [PulseFit; 3],
    /// Replicas processed.
    pub replicas: usize,
    /// Replicas in which a channel gave no pulse (left out).
    pub failed_replicas: usize,
    /// Mean crossing time of the replicas minus the fitted pulses' exact crossings at the
    /// same fraction of their largest peak, s: the processing's bias (filter lag and
    /// curvature, the threshold from a noise-raised peak, the trigger), removed from the
    /// reported times.
    pub bias_s: [f64; 6],
    /// Sample covariance of the replicas' six times, s² (the common term of the
    /// threshold level included).
    pub covariance_s2: [[f64; 6]; 6],
}

/// A 64-bit digest of the raw samples, so that each pass's replicas draw their own noise
/// (and the same data always give the same calibration).
fn digest(channels: [&[f64]; 3]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for ch in channels {
        for v in ch {
            h ^= v.to_bits();
            h = h.wrapping_mul(0x0000_0100_0000_01b3).rotate_left(17);
        }
    }
    h
}

/// The timing calibration of a pass (module docs, "Calibration").
pub fn calibrate(
    channels: [&[f64]; 3],
    t0_s: f64,
    dt_s: f64,
    noise_sigma: f64,
    kind: FilterKind,
    cfg: &ChainConfig,
) -> Result<TimingCalibration, SignalError> {
    let k_rep = cfg.calibration_replicas;
    if k_rep < MIN_CALIBRATION_REPLICAS {
        return Err(invalid(
            Param::CalibrationReplicas,
            format!("at least {MIN_CALIBRATION_REPLICAS}, got {k_rep}"),
        ));
    }
    let pulses = [
        fit_pulse(channels[0], t0_s, dt_s, noise_sigma)?,
        fit_pulse(channels[1], t0_s, dt_s, noise_sigma)?,
        fit_pulse(channels[2], t0_s, dt_s, noise_sigma)?,
    ];
    let top = pulses.iter().map(|p| p.amplitude).fold(0.0, f64::max);
    let level = cfg.threshold * top;
    let mut exact = [0.0; 6];
    for (i, p) in pulses.iter().enumerate() {
        let (a, b) = p.crossings(level).ok_or_else(|| {
            failed(
                "calibration",
                format!("channel {}'s fitted pulse stays below the threshold", i + 1),
            )
        })?;
        exact[2 * i] = a;
        exact[2 * i + 1] = b;
    }
    let clean: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            (0..channels[i].len())
                .map(|k| pulses[i].value(t0_s + k as f64 * dt_s))
                .collect()
        })
        .collect();
    let mut rcfg = *cfg;
    rcfg.noise_sigma = Some(noise_sigma);
    let base = digest(channels);
    let mut sum = [0.0; 6];
    let mut all: Vec<[f64; 6]> = Vec::with_capacity(k_rep);
    let mut failed = 0;
    let mut known_sigma = None;
    for r in 0..k_rep {
        let mut rng = Stream::from_key(base ^ (r as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let mut fc: Vec<FilteredChannel> = Vec::with_capacity(3);
        for c in &clean {
            let y: Vec<f64> = c
                .iter()
                .map(|&s| {
                    let ni: f64 = rng.sample(StandardNormal);
                    let nq: f64 = rng.sample(StandardNormal);
                    let (i, q) = (s + noise_sigma * ni, noise_sigma * nq);
                    (i * i + q * q).sqrt()
                })
                .collect();
            let f = filter_channel_with(kind, &y, dt_s, noise_sigma, &rcfg, known_sigma)?;
            known_sigma = Some(f.sigma);
            fc.push(f);
        }
        let fc: [FilteredChannel; 3] = match fc.try_into() {
            Ok(a) => a,
            Err(_) => return Err(invalid(Param::Channels, "expected three channels")),
        };
        match crossing_times_of(&fc, t0_s, dt_s, &rcfg) {
            Ok((_, t)) => {
                for k in 0..6 {
                    sum[k] += t[k] - exact[k];
                }
                all.push(t);
            }
            Err(SignalError::NoPulse { .. }) => failed += 1,
            Err(e) => return Err(e),
        }
    }
    let n = all.len();
    if n < MIN_CALIBRATION_REPLICAS || failed * 10 > k_rep {
        return Err(crate::signal_error::failed(
            "calibration",
            format!("{failed} of {k_rep} replicas lost a pulse"),
        ));
    }
    let mean: [f64; 6] = core::array::from_fn(|k| exact[k] + sum[k] / n as f64);
    let mut cov = [[0.0; 6]; 6];
    for t in &all {
        for i in 0..6 {
            for j in 0..6 {
                cov[i][j] += (t[i] - mean[i]) * (t[j] - mean[j]);
            }
        }
    }
    for row in cov.iter_mut() {
        for v in row.iter_mut() {
            *v /= (n - 1) as f64;
        }
    }
    Ok(TimingCalibration {
        pulses,
        replicas: n,
        failed_replicas: failed,
        bias_s: core::array::from_fn(|k| mean[k] - exact[k]),
        covariance_s2: cov,
    })
}

fn closed_estimate(c: &ClosedForm) -> TrackEstimate {
    let t0_s = c.track.time_at(c.point_m);
    TrackEstimate {
        method: "closed_form",
        l_mps: c.l_mps(),
        m_mps: c.m_mps(),
        x0_m: c.point_m.x,
        y0_m: c.point_m.y,
        t0_s,
        r_m: c.r_m,
        v_f_mps: c.v_f_mps(),
        mu_deg: c.mu_rad().to_degrees(),
        sigma_l_mps: None,
        sigma_m_mps: None,
        sigma_r_m: None,
        sigma_v_f_mps: None,
        sigma_mu_deg: None,
        chi2: None,
    }
}

/// V_f and μ with their σ from the lsq covariance of (l, m):
/// σ²(V_f) = (l²C_ll + 2lm·C_lm + m²C_mm)/s, σ²(μ) = (m²C_ll − 2lm·C_lm + l²C_mm)/s².
fn lsq_estimate(l: &LsqSolution) -> TrackEstimate {
    let v = l.track.velocity_mps();
    let s = v.dot(v);
    let c = &l.covariance;
    let var_vf = (v.x * v.x * c[0][0] + 2.0 * v.x * v.y * c[0][1] + v.y * v.y * c[1][1]) / s;
    let var_mu = (v.y * v.y * c[0][0] - 2.0 * v.x * v.y * c[0][1] + v.x * v.x * c[1][1]) / (s * s);
    let point = if v.x.abs() >= v.y.abs() {
        l.track.point_at_x(0.0)
    } else {
        l.track.point_at_y(0.0)
    }
    .unwrap_or(PlaneVector::new(0.0, 0.0));
    let sig = l.sigmas();
    TrackEstimate {
        method: "gls",
        l_mps: v.x,
        m_mps: v.y,
        x0_m: point.x,
        y0_m: point.y,
        t0_s: l.track.time_at(point),
        r_m: l.r_m,
        v_f_mps: s.sqrt(),
        mu_deg: v.y.atan2(v.x).to_degrees(),
        sigma_l_mps: Some(sig[0]),
        sigma_m_mps: Some(sig[1]),
        sigma_r_m: Some(sig[3]),
        sigma_v_f_mps: Some(var_vf.max(0.0).sqrt()),
        sigma_mu_deg: Some(var_mu.max(0.0).sqrt().to_degrees()),
        chi2: Some(l.chi2),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pass::simulate_scenario;

    #[test]
    fn noise_free_pass_gives_the_truth() {
        // With (almost) no noise every filter choice must return the simulated track.
        let mut s = Scenario::paper();
        s.signal.snr = 1.0e6;
        let p = simulate_scenario(&s, 1, 0).unwrap();
        let cfg = ChainConfig::from_scenario(&s);
        let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
        let out = process(
            ch,
            p.t0_s,
            p.dt_s,
            s.offsets().unwrap(),
            FilterKind::Raw,
            &cfg,
        )
        .unwrap();
        for k in 0..6 {
            assert!((out.times_s[k] - p.truth.times_s[k]).abs() < 1e-4, "{k}");
        }
        assert!((out.track.v_f_mps / p.truth.v_f_mps - 1.0).abs() < 1e-3);
        assert!((out.track.mu_deg - p.truth.mu_deg).abs() < 0.05);
        assert!((out.track.r_m / p.truth.r_m - 1.0).abs() < 1e-3);
        let est = estimate_noise_sigma(ch).unwrap();
        assert!(est < 1e-3 * p.truth.peak);
    }

    fn noise_free_vf_error(s: &Scenario) -> (f64, f64) {
        let p = simulate_scenario(s, 1, 0).unwrap();
        let mut cfg = ChainConfig::from_scenario(s);
        cfg.noise_sigma = Some(s.signal.noise_sigma);
        let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
        let out = process(
            ch,
            p.t0_s,
            p.dt_s,
            s.offsets().unwrap(),
            FilterKind::Raw,
            &cfg,
        )
        .unwrap();
        (
            out.track.v_f_mps / p.truth.v_f_mps - 1.0,
            out.track.mu_deg - p.truth.mu_deg,
        )
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(12))]
        /// Round trip: a noise-free simulated pass (independent exact-angle model)
        /// processed back gives the track it was simulated with.
        #[test]
        fn simulate_then_process_round_trip(
            l in 3000.0f64..8000.0, m in -3000.0f64..3000.0, y0 in -2000.0f64..2000.0,
            airy in proptest::bool::ANY,
        ) {
            let mut s = Scenario::paper();
            s.signal.snr = 1.0e6;
            s.signal.sample_rate_hz = 100.0;
            s.pass.t_start_s = -8.0;
            s.pass.t_end_s = 8.0;
            s.pass.l_mps = l;
            s.pass.m_mps = m;
            s.pass.y0_m = y0;
            if airy {
                s.beams.pattern = crate::scenario::PatternKind::Airy;
            }
            let (ev, emu) = noise_free_vf_error(&s);
            proptest::prop_assert!(ev.abs() < 2e-3, "V_f error {}", ev);
            proptest::prop_assert!(emu.abs() < 0.1, "mu error {} deg", emu);
        }
    }

    #[test]
    fn transmit_pattern_biases_the_solution() {
        // A transmit beam centred on the radio axis tilts each channel's product pattern
        // toward the axis: the contours are no longer circles about the beam centres, and
        // the B.2 solution (which assumes them) is biased even without noise.
        let mut s = Scenario::paper();
        s.signal.snr = 1.0e6;
        let (even_v, even_mu) = noise_free_vf_error(&s);
        s.beams.transmit_theta_3db_deg = Some(1.5);
        let (tx_v, tx_mu) = noise_free_vf_error(&s);
        assert!(
            tx_v.abs() > 10.0 * even_v.abs() || tx_mu.abs() > 10.0 * even_mu.abs(),
            "even ({even_v}, {even_mu}) transmit ({tx_v}, {tx_mu})"
        );
    }

    #[test]
    fn noise_sigma_estimate_is_close() {
        let s = Scenario::paper();
        let p = simulate_scenario(&s, 2, 0).unwrap();
        let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
        let est = estimate_noise_sigma(ch).unwrap();
        assert!((est / s.signal.noise_sigma - 1.0).abs() < 0.1, "{est}");
    }

    /// Measurement aid (`cargo test -p radnav-transit --lib measure_error_parts --
    /// --ignored --nocapture`; MEASURE_N passes, MEASURE_SNR, MEASURE_TH): splits each
    /// filter's crossing error t̂ − t into (a) the common shift of the threshold set from
    /// the noisy processed maximum, t̂(f·M̂) − t̂(f·M); (b) the filter's deterministic bias,
    /// the crossing of f·M on the filtered noise-free signal minus the truth; (c) the rest,
    /// the random part; and compares them with the per-crossing σ of the crossing
    /// formula on the filter's steady-state σ and with the calibration.
    #[test]
    #[ignore]
    fn measure_error_parts() {
        use crate::geometry::Channel;
        use crate::pass::StraightPass;
        let env = |k: &str, d: f64| {
            std::env::var(k)
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(d)
        };
        let n = env("MEASURE_N", 40.0) as u64;
        let mut s = Scenario::paper();
        s.signal.snr = env("MEASURE_SNR", s.signal.snr);
        s.processing.threshold = env("MEASURE_TH", s.processing.threshold);
        let sp = StraightPass::from_scenario(&s).unwrap();
        let cfg = ChainConfig::from_scenario(&s);
        let off = s.offsets().unwrap();
        println!(
            "snr {} threshold {} passes {n}; times in ms; entries | exits",
            s.signal.snr, s.processing.threshold
        );
        println!("filter      a_mean(en|ex)   b_mean(en|ex)  c_mean(en|ex)   c_rms  err_rms  sig_formula  | cal: bias(en|ex) sig  z_rms z_mean | dur_err_mean raw->cal | passes");
        for kind in FilterKind::ALL {
            let mut a = [0.0; 2];
            let mut b = [0.0; 2];
            let mut cm = [0.0; 2];
            let mut used = 0;
            let (mut c2, mut e2, mut sf, mut cnt) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
            let mut bias = [0.0; 2];
            let (mut sc, mut z2, mut z1, mut nz) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
            let (mut d_raw, mut d_cal, mut nd) = (0.0f64, 0.0f64, 0.0f64);
            for pass in 0..n {
                let p = sp
                    .simulate(900, pass, s.processing.threshold, 0.0, 0.0)
                    .unwrap();
                let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
                let Ok(out) = process(ch, p.t0_s, p.dt_s, off, kind, &cfg) else {
                    continue;
                };
                let lt = s.processing.threshold * p.truth.peak;
                let Ok(t_true_level) = times_at_level(&out.channels, lt, p.t0_s, p.dt_s, &cfg)
                else {
                    continue;
                };
                let nf: Vec<FilteredChannel> = [Channel::One, Channel::Two, Channel::Three]
                    .iter()
                    .map(|&c| {
                        let y: Vec<f64> = (0..sp.samples)
                            .map(|k| sp.noise_free(c, sp.time_s(k)))
                            .collect();
                        filter_channel(kind, &y, p.dt_s, out.noise_sigma, &cfg).unwrap()
                    })
                    .collect();
                let nf: [FilteredChannel; 3] = nf.try_into().unwrap();
                let Ok(t_nf) = times_at_level(&nf, lt, p.t0_s, p.dt_s, &cfg) else {
                    continue;
                };
                let cal = calibrate(ch, p.t0_s, p.dt_s, out.noise_sigma, kind, &cfg).ok();
                used += 1;
                for k in 0..6 {
                    let t = p.truth.times_s[k];
                    let e = out.measured_times_s[k] - t;
                    let ea = out.measured_times_s[k] - t_true_level[k];
                    let eb = t_nf[k] - t;
                    let ec = e - ea - eb;
                    a[k % 2] += ea;
                    b[k % 2] += eb;
                    c2 += ec * ec;
                    cm[k % 2] += ec;
                    e2 += e * e;
                    // The crossing formula's σ: the processed σ over the slope.
                    let f = &out.channels[k / 2];
                    let i = ((out.measured_times_s[k] - p.t0_s) / p.dt_s) as usize;
                    let slope = (f.samples[i + 1] - f.samples[i]) / p.dt_s;
                    sf += f.sigma / slope.abs();
                    cnt += 1.0;
                    if let Some(c) = &cal {
                        bias[k % 2] += c.bias_s[k];
                        let sg = c.covariance_s2[k][k].sqrt();
                        sc += sg;
                        let z = (e - c.bias_s[k]) / sg;
                        z2 += z * z;
                        z1 += z;
                        nz += 1.0;
                    }
                }
                for c in 0..3 {
                    let td = p.truth.durations_s[c];
                    d_raw +=
                        (out.measured_times_s[2 * c + 1] - out.measured_times_s[2 * c]) / td - 1.0;
                    if let Some(cl) = &cal {
                        let t = |k: usize| out.measured_times_s[k] - cl.bias_s[k];
                        d_cal += (t(2 * c + 1) - t(2 * c)) / td - 1.0;
                    }
                    nd += 1.0;
                }
            }
            let h = cnt / 2.0;
            let ms = 1e3;
            println!(
                "{:<10} {:+7.2}|{:+7.2}  {:+7.2}|{:+7.2}  {:+7.2}|{:+7.2}  {:6.2}  {:6.2}  {:7.3}      | {:+7.2}|{:+7.2} {:6.2}  {:5.2} {:+5.2} | {:+.4} -> {:+.4} | {used}",
                kind.name(),
                ms * a[0] / h,
                ms * a[1] / h,
                ms * b[0] / h,
                ms * b[1] / h,
                ms * cm[0] / h,
                ms * cm[1] / h,
                ms * (c2 / cnt).sqrt(),
                ms * (e2 / cnt).sqrt(),
                ms * sf / cnt,
                ms * bias[0] / (nz / 2.0).max(1.0),
                ms * bias[1] / (nz / 2.0).max(1.0),
                ms * sc / nz.max(1.0),
                (z2 / nz.max(1.0)).sqrt(),
                z1 / nz.max(1.0),
                d_raw / nd,
                d_cal / nd
            );
        }
    }

    #[test]
    fn fit_pulse_recovers_a_gaussian_pulse_in_rician_noise() {
        let truth = PulseFit {
            amplitude: 14.0,
            centre_s: 0.3,
            width_s: 1.5,
        };
        let (t0, dt) = (-4.0, 0.002);
        // At SNR 14 within a few of its own standard errors (about 0.5 % and 5 ms), at SNR
        // 140 ten times closer.
        for (sigma, rel, dt_c) in [(1.0, 0.02, 0.02), (0.1, 0.002, 0.002)] {
            let mut rng = Stream::from_key(5);
            let y: Vec<f64> = (0..4001)
                .map(|k| {
                    let s = truth.value(t0 + k as f64 * dt);
                    let (i, q): (f64, f64) =
                        (rng.sample(StandardNormal), rng.sample(StandardNormal));
                    ((s + sigma * i).powi(2) + (sigma * q).powi(2)).sqrt()
                })
                .collect();
            let f = fit_pulse(&y, t0, dt, sigma).unwrap();
            assert!(
                (f.amplitude / truth.amplitude - 1.0).abs() < rel / 2.0,
                "{f:?}"
            );
            assert!((f.centre_s - truth.centre_s).abs() < dt_c, "{f:?}");
            assert!((f.width_s / truth.width_s - 1.0).abs() < rel, "{f:?}");
        }
        let f = truth;
        // Its crossings are the exact ones of the model.
        let (a, b) = f.crossings(0.5 * f.amplitude).unwrap();
        assert!((f.value(a) / f.amplitude - 0.5).abs() < 1e-12);
        assert!((f.value(b) / f.amplitude - 0.5).abs() < 1e-12);
        assert!(f.crossings(2.0 * f.amplitude).is_none());
        // Noise only: no pulse to fit, or no top.
        let flat: Vec<f64> = (0..4001).map(|k| 1.0 + 1e-3 * (k % 7) as f64).collect();
        assert!(fit_pulse(&flat[..40], t0, dt, 1.0).is_err());
    }

    #[test]
    fn calibration_removes_the_peak_bias_and_is_reproducible() {
        // On the preset the threshold from the noisy maximum shortens every duration; the
        // calibrated times must not be (mean over the three channels of one pass within
        // a third of the σ of a duration), and the same data give the same calibration.
        let s = Scenario::paper();
        let p = simulate_scenario(&s, 4, 0).unwrap();
        let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
        let cfg = ChainConfig::from_scenario(&s);
        let off = s.offsets().unwrap();
        let a = process(ch, p.t0_s, p.dt_s, off, FilterKind::Wide, &cfg).unwrap();
        let b = process(ch, p.t0_s, p.dt_s, off, FilterKind::Wide, &cfg).unwrap();
        assert_eq!(a.calibration, b.calibration);
        let c = a.calibration.as_ref().unwrap();
        // Entries late and exits early before the correction: a positive bias on entries.
        for k in 0..3 {
            assert!(
                c.bias_s[2 * k] > 0.0 && c.bias_s[2 * k + 1] < 0.0,
                "{:?}",
                c.bias_s
            );
        }
        let err = |t: &[f64; 6]| -> f64 {
            (0..3)
                .map(|k| (t[2 * k + 1] - t[2 * k]) - p.truth.durations_s[k])
                .sum::<f64>()
                / 3.0
        };
        let st = a.sigmas_t_s.unwrap();
        let sd = (st[0] * st[0] + st[1] * st[1]).sqrt();
        assert!(
            err(&a.measured_times_s) < -sd,
            "{} {sd}",
            err(&a.measured_times_s)
        );
        assert!(err(&a.times_s).abs() < err(&a.measured_times_s).abs() / 3.0);
        // The covariance is symmetric positive definite, with the common term: the entry
        // and exit of a channel are anticorrelated (the level moves them apart together).
        for i in 0..6 {
            for j in 0..6 {
                assert_eq!(c.covariance_s2[i][j], c.covariance_s2[j][i]);
            }
        }
        assert!(crate::linalg::ScaledCholesky::new(&c.covariance_s2, 1e-12).is_some());
        assert_eq!(a.track.method, "gls");
        assert!(a.track.sigma_v_f_mps.unwrap() > 0.0);
        // Too few replicas is refused, naming the field; raw has no calibration.
        let mut few = cfg;
        few.calibration_replicas = 3;
        let e = calibrate(ch, p.t0_s, p.dt_s, 1.0, FilterKind::Wide, &few).unwrap_err();
        assert!(e.to_string().contains("calibration_replicas"), "{e}");
        let r = process(ch, p.t0_s, p.dt_s, off, FilterKind::Raw, &cfg).unwrap();
        assert!(r.sigmas_t_s.is_none() && r.calibration.is_none());
        assert!(r.uncalibrated.unwrap().starts_with("uncalibrated"));
        assert!(r.track.sigma_v_f_mps.is_none());
    }

    #[test]
    fn noise_sigma_estimate_is_unbiased_over_passes() {
        // One pass's estimate has a standard error near 1.5 %; the mean of 30 is good to
        // 0.3 %, so a 1.5 % bias (a selection that cuts the noise's tails) shows.
        let s = Scenario::paper();
        let sp = crate::pass::StraightPass::from_scenario(&s).unwrap();
        let n = 30;
        let mean = (0..n)
            .map(|i| {
                let p = sp.simulate(31, i, 0.5, 0.0, 0.0).unwrap();
                let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
                estimate_noise_sigma(ch).unwrap() / s.signal.noise_sigma
            })
            .sum::<f64>()
            / n as f64;
        assert!((mean - 1.0).abs() < 0.015, "mean σ̂/σ = {mean}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        let s = Scenario::paper();
        let cfg = ChainConfig::from_scenario(&s);
        let z = vec![0.0; 100];
        let off = s.offsets().unwrap();
        assert!(process([&z, &z, &z], 0.0, 0.01, off, FilterKind::Dual, &cfg).is_err());
        assert!("bogus".parse::<FilterKind>().is_err());
        assert_eq!(
            "narrow-rts".parse::<FilterKind>().unwrap(),
            FilterKind::NarrowRts
        );
    }
}
