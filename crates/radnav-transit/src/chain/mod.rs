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
//!
//! Files: this one holds the types, [`process`] and the track estimates; `filter.rs` steps
//! 1–2 (the noise σ, the filters), `crossings.rs` steps 3–4 (threshold and crossing times),
//! `calibration.rs` the pulse fit and the bootstrap; their public items are re-exported
//! here.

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

mod calibration;
mod crossings;
mod filter;
#[cfg(test)]
mod tests;

pub use calibration::{calibrate, fit_pulse, PulseFit, TimingCalibration};
pub use crossings::{crossing_times_of, times_at_level};
pub use filter::{estimate_noise_sigma, filter_channel};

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
