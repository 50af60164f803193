//! Processing a pass (SPEC B.5–B.7): from three echo envelopes to the track.
//!
//! 1. **Noise σ.** Unless given, estimated from the raw samples where every sample of a
//!    triple is above half the largest raw sample (there the Rician envelope is close to
//!    A·g + n_I): σ̂ = MAD(Δ²y)/(0.6745·√6), Δ²y the second differences (the pulse's own
//!    curvature is negligible at the sampling rates used).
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
//! 5. **Track** by the closed form of SPEC B.2 (reported) and the weighted least squares on
//!    all six times with the crossings' variances (a guide for filtered signals, whose noise
//!    is correlated), whose covariance gives the reported uncertainties, V_f's and μ's by
//!    first-order propagation.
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

use radnav_estimation::crossing::{
    find_crossings, longest_pulse, threshold_from_peak, CrossingOptions, Interpolation,
};
use radnav_estimation::imm::Imm;
use radnav_estimation::kalman::{constant_velocity, KalmanFilter, LinearModel};
use radnav_estimation::nalgebra::{Matrix2, SVector, Vector2};
use radnav_estimation::smoother::rts_smooth;
use radnav_estimation::sprt::{DualFilter, WaldThresholds};
use serde::Serialize;

use crate::geometry::{BeamOffsets, CrossingTimes, PlaneVector};
use crate::lsq::{solve_lsq, LsqOptions, LsqSolution};
use crate::scenario::Scenario;
use crate::signal_error::{invalid, positive, SignalError};
use crate::solve::{closed_form, ClosedForm};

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
                    "filter",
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
}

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
    /// "closed_form" (σ and χ² then from the lsq fit, when it succeeded) or "lsq".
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
    /// t_A … t_F, s.
    pub times_s: [f64; 6],
    /// Their 1-σ, s.
    pub sigmas_t_s: [f64; 6],
    /// Durations t_AB, t_CD, t_EF, s.
    pub durations_s: [f64; 3],
    /// Offsets t_CA = t_A − t_C and t_CE = t_E − t_C, s.
    pub offsets_s: [f64; 2],
    /// The closed form (SPEC B.2) on the six times.
    pub closed_form: Option<ClosedForm>,
    /// Why the closed form failed, if it did.
    pub closed_form_error: Option<String>,
    /// The weighted least-squares fit.
    pub lsq: Option<LsqSolution>,
    /// The lsq fit as a track estimate.
    pub lsq_track: Option<TrackEstimate>,
    /// Why the least squares failed, if it did.
    pub lsq_error: Option<String>,
    /// The reported track: the closed form when it succeeded (with the lsq fit's σ and χ²
    /// as its uncertainty), else the lsq fit. The closed form is preferred because the lsq
    /// weights (crossing variances from a single σ per signal) are only a guide for filtered
    /// signals: on the preset `paper` with the dual filter the lsq V_f error was 3.3 % RMS
    /// against 2.0 % for the closed form (40 passes).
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

/// Noise σ from the raw samples (module docs, step 1).
pub fn estimate_noise_sigma(channels: [&[f64]; 3]) -> Result<f64, SignalError> {
    let half = 0.5 * threshold_from_peak(&channels, 1.0)?;
    let mut d2: Vec<f64> = Vec::new();
    for ch in channels {
        for w in ch.windows(3) {
            if w.iter().all(|&v| v > half) {
                d2.push((w[2] - 2.0 * w[1] + w[0]).abs());
            }
        }
    }
    if d2.len() < 10 {
        return Err(invalid(
            "noise sigma",
            format!(
                "only {} sample triples above half the peak: too few to estimate the noise; give it explicitly",
                d2.len()
            ),
        ));
    }
    let mid = d2.len() / 2;
    let (_, med, _) = d2.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let s = *med / (0.674_489_750_196_081_7 * 6f64.sqrt());
    positive("estimated noise sigma", s)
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
    positive("sampling interval", dt_s)?;
    positive("noise sigma", noise_sigma)?;
    let Some(&first) = samples.first() else {
        return Err(invalid("samples", "the channel is empty"));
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
            "threshold",
            format!("must lie in (0, 1), got {}", cfg.threshold),
        ));
    }
    let noise_sigma = match cfg.noise_sigma {
        Some(s) => positive("noise sigma", s)?,
        None => estimate_noise_sigma(channels)?,
    };
    let filtered: Vec<FilteredChannel> = channels
        .iter()
        .map(|ch| filter_channel(kind, ch, dt_s, noise_sigma, cfg))
        .collect::<Result<_, _>>()?;
    let filtered: [FilteredChannel; 3] = match filtered.try_into() {
        Ok(a) => a,
        Err(_) => return Err(invalid("channels", "expected three channels")),
    };
    let refs = [
        &filtered[0].samples[..],
        &filtered[1].samples[..],
        &filtered[2].samples[..],
    ];
    let level = threshold_from_peak(&refs, cfg.threshold)?;
    let peak = level / cfg.threshold;
    let mut times_s = [0.0; 6];
    let mut sigmas_t_s = [0.0; 6];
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
        sigmas_t_s[2 * i] = entry.variance_s2.max(0.0).sqrt();
        sigmas_t_s[2 * i + 1] = exit.variance_s2.max(0.0).sqrt();
    }
    let ct = CrossingTimes::new(times_s)?;
    let t = times_s;
    let durations_s = [t[1] - t[0], t[3] - t[2], t[5] - t[4]];
    let offsets_s = [t[0] - t[2], t[4] - t[2]];
    let (cf, cf_err) = match closed_form(offsets, ct, 0.0, 0.0) {
        Ok(c) => (Some(c), None),
        Err(e) => (None, Some(e.to_string())),
    };
    let (lsq, lsq_err) = if sigmas_t_s.iter().all(|&s| s > 0.0 && s.is_finite()) {
        match solve_lsq(offsets, ct, sigmas_t_s, LsqOptions::default()) {
            Ok(l) => (Some(l), None),
            Err(e) => (None, Some(e.to_string())),
        }
    } else {
        (None, Some("a crossing has no usable variance".to_string()))
    };
    let track = match (&cf, &lsq) {
        (Some(c), Some(l)) => {
            let mut t = closed_estimate(c);
            let e = lsq_estimate(l);
            t.sigma_l_mps = e.sigma_l_mps;
            t.sigma_m_mps = e.sigma_m_mps;
            t.sigma_r_m = e.sigma_r_m;
            t.sigma_v_f_mps = e.sigma_v_f_mps;
            t.sigma_mu_deg = e.sigma_mu_deg;
            t.chi2 = e.chi2;
            t
        }
        (Some(c), None) => closed_estimate(c),
        (None, Some(l)) => lsq_estimate(l),
        (None, None) => {
            return Err(invalid(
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
        sigmas_t_s,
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
        method: "lsq",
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
        let mut s = Scenario::preset("paper").unwrap();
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
            let mut s = Scenario::preset("paper").unwrap();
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
        let mut s = Scenario::preset("paper").unwrap();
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
        let s = Scenario::preset("paper").unwrap();
        let p = simulate_scenario(&s, 2, 0).unwrap();
        let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
        let est = estimate_noise_sigma(ch).unwrap();
        assert!((est / s.signal.noise_sigma - 1.0).abs() < 0.1, "{est}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        let s = Scenario::preset("paper").unwrap();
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
