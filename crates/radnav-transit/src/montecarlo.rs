//! Monte Carlo over passes (SPEC B.8 item 4): N passes of a scenario, each with its own
//! noise (pass index i seeds the streams, so a run is deterministic per seed and pass i
//! is the same whatever N), processed with every filter choice.
//!
//! Per filter: the RMS over passes and channels of the relative duration error
//! (t_meas − t_true)/t_true against the noise-free durations at the same threshold
//! fraction; the RMS relative errors of V_f and R; the RMS error of μ (degrees); the
//! passes that failed (no pulse, no track); for `dual` the switches of the sequential test.
//!
//! Calibration (whether the reported σ describe the real errors): per filter the RMS and
//! mean of z = (estimate − truth)/σ over passes for the six crossing times (pooled), V_f,
//! μ and R, and the NEES of the track, ε = eᵀ C⁻¹ e with e = (l̂ − l, m̂ − m, R̂ − R) and C
//! the (l, m, R) block of the least-squares covariance, as the fractions of passes with ε
//! below the χ²₃ quantiles of probability 68.27 %, 95.45 % and 99.73 % (the 1σ, 2σ, 3σ
//! coverages of a Gaussian). Calibrated σ give RMS z ≈ 1, mean z ≈ 0 and fractions near
//! those probabilities. An estimate without a σ (no lsq fit, or a σ that is not positive
//! and finite) contributes no z; a filter with no σ at all reports none (`null`), not 0.
//!
//! Efficiency: per filter the RMS errors of the crossing times (pooled), V_f, μ and R over
//! their Cramér–Rao bound σ ([`crate::crb`]), computed once for the scenario's pass.

use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

use crate::chain::{process, ChainConfig, ChainOutput, FilterKind};
use crate::crb::{pass_bound, CrbOptions, Efficiency, EfficiencyAcc, PassBound};
use crate::geometry::BeamOffsets;
use crate::pass::{ScenarioPass, StraightPass, Truth};
use crate::scenario::Scenario;
use crate::signal_error::SignalError;

/// What a Monte Carlo run simulates and how it processes each pass.
#[derive(Debug, Clone)]
pub struct MonteCarloParams {
    /// A name for the summary.
    pub name: String,
    /// The pass simulated (straight or from an orbit).
    pub pass: ScenarioPass,
    /// The straight pass whose Cramér–Rao bound the errors are set against: the pass
    /// itself, or an orbit's tangent straight track (the orbit's curvature is a model
    /// error, not noise).
    pub bound_pass: StraightPass,
    /// The beam offsets the track is solved with.
    pub offsets: BeamOffsets,
    /// The processing; its threshold fraction is also the truth's.
    pub chain: ChainConfig,
    /// SNR of the echoes (for the summary).
    pub snr: f64,
    /// 1-σ noise of the measured slant range, m.
    pub sigma_range_m: f64,
    /// 1-σ noise of the measured radial velocity, m/s.
    pub sigma_radial_velocity_mps: f64,
}

impl MonteCarloParams {
    /// The run of scenario `s`: its pass, offsets, processing (noise σ estimated) and
    /// measurement noise.
    pub fn from_scenario(s: &Scenario) -> Result<Self, SignalError> {
        Ok(Self {
            name: s.name.clone(),
            pass: ScenarioPass::from_scenario(s)?,
            bound_pass: StraightPass::from_scenario(s)?,
            offsets: s.offsets()?,
            chain: ChainConfig::from_scenario(s),
            snr: s.signal.snr,
            sigma_range_m: s.pass.sigma_range_m,
            sigma_radial_velocity_mps: s.pass.sigma_radial_velocity_mps,
        })
    }
}

/// Error statistics of one filter choice.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct FilterStats {
    /// RMS relative duration error over passes and channels (of the reported times: for a
    /// calibrated filter with the modelled bias removed).
    pub duration_rel_err_rms: f64,
    /// Mean relative duration error (bias).
    pub duration_rel_err_mean: f64,
    /// RMS relative duration error of the crossings as found on the processed signal
    /// (before the bias removal; the same as `duration_rel_err_rms` for `raw`).
    pub measured_duration_rel_err_rms: f64,
    /// Their mean.
    pub measured_duration_rel_err_mean: f64,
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
    /// z-scores and NEES of the reported σ against the truth.
    pub calibration: Calibration,
    /// RMS errors over the Cramér–Rao bound ([`Summary::crb`]).
    pub efficiency: Efficiency,
    /// Why the filter reports no σ (its z and NEES are then empty), if it does not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uncalibrated: Option<&'static str>,
}

/// RMS and mean of the z-scores of one quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct ZStats {
    /// Number of z-scores (estimates that had a σ).
    pub n: usize,
    /// RMS z (`None` when no estimate had a σ).
    pub rms: Option<f64>,
    /// Mean z (`None` when no estimate had a σ).
    pub mean: Option<f64>,
}

/// The NEES of the (l, m, R) error against the χ²₃ quantiles.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct NeesStats {
    /// Dimension of the error vector (l, m, R).
    pub dim: usize,
    /// Passes with a NEES (an lsq covariance that is positive definite).
    pub n: usize,
    /// Mean NEES (≈ dim when calibrated).
    pub mean: Option<f64>,
    /// Fraction of passes with NEES ≤ the χ²₃ quantile of probability 0.6827.
    pub within_1sigma: Option<f64>,
    /// Fraction with NEES ≤ the χ²₃ quantile of probability 0.9545.
    pub within_2sigma: Option<f64>,
    /// Fraction with NEES ≤ the χ²₃ quantile of probability 0.9973.
    pub within_3sigma: Option<f64>,
}

/// Calibration of one filter choice over the passes.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Calibration {
    /// z of the six crossing times, pooled over times and passes.
    pub times: ZStats,
    /// z of V_f.
    pub v_f: ZStats,
    /// z of μ (error wrapped to (−180°, 180°]).
    pub mu: ZStats,
    /// z of R.
    pub r: ZStats,
    /// NEES of (l, m, R).
    pub nees: NeesStats,
}

/// χ²₃ quantiles at the Gaussian 1σ, 2σ, 3σ probabilities (0.682689, 0.954500,
/// 0.997300); the test `chi2_3_quantiles_have_the_gaussian_probabilities` checks them
/// against the closed-form χ²₃ CDF.
pub const CHI2_3_QUANTILES: [f64; 3] = [3.526_741, 8.024_882, 14.156_413];

/// z = (estimate − truth)/σ, or `None` when σ is absent, not finite or not positive.
pub fn z_score(estimate: f64, truth: f64, sigma: Option<f64>) -> Option<f64> {
    let s = sigma.filter(|s| s.is_finite() && *s > 0.0)?;
    let z = (estimate - truth) / s;
    z.is_finite().then_some(z)
}

/// An angle difference in degrees wrapped to [−180, 180).
pub fn wrap_deg(d: f64) -> f64 {
    (d + 180.0).rem_euclid(360.0) - 180.0
}

/// eᵀ C⁻¹ e by Cholesky of the lower triangle of the symmetric C, or `None` when C is
/// not positive definite or the result is not finite.
#[allow(clippy::needless_range_loop)]
pub fn nees3(e: [f64; 3], c: [[f64; 3]; 3]) -> Option<f64> {
    let mut l = [[0.0f64; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let mut sum = c[i][j];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                if !sum.is_finite() || sum <= 0.0 {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    // Solve L y = e; then eᵀ C⁻¹ e = |y|².
    let mut y = [0.0f64; 3];
    for i in 0..3 {
        let mut sum = e[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let q = y.iter().map(|v| v * v).sum::<f64>();
    q.is_finite().then_some(q)
}

/// The true values a processed pass is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackTruth {
    /// Noise-free crossing times t_A … t_F at the processing threshold fraction, s.
    pub times_s: [f64; 6],
    /// l, m/s.
    pub l_mps: f64,
    /// m, m/s.
    pub m_mps: f64,
    /// V_f, m/s.
    pub v_f_mps: f64,
    /// μ, degrees.
    pub mu_deg: f64,
    /// R at the threshold, m.
    pub r_m: f64,
}

impl From<&Truth> for TrackTruth {
    fn from(t: &Truth) -> Self {
        Self {
            times_s: t.times_s,
            l_mps: t.l_mps,
            m_mps: t.m_mps,
            v_f_mps: t.v_f_mps,
            mu_deg: t.mu_deg,
            r_m: t.r_m,
        }
    }
}

/// Errors and z-scores of one processed pass against its truth (`None` z: no σ).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PassZ {
    /// Estimate − truth of t_A … t_F, s.
    pub times_err_s: [f64; 6],
    /// z of t_A … t_F.
    pub times_z: [Option<f64>; 6],
    /// l error, m/s, and z.
    pub l_err_mps: f64,
    /// z of l.
    pub l_z: Option<f64>,
    /// m error, m/s.
    pub m_err_mps: f64,
    /// z of m.
    pub m_z: Option<f64>,
    /// V_f error, m/s.
    pub v_f_err_mps: f64,
    /// z of V_f.
    pub v_f_z: Option<f64>,
    /// μ error (wrapped), degrees.
    pub mu_err_deg: f64,
    /// z of μ.
    pub mu_z: Option<f64>,
    /// R error, m.
    pub r_err_m: f64,
    /// z of R.
    pub r_z: Option<f64>,
    /// NEES of (l, m, R) with the lsq covariance block.
    pub nees: Option<f64>,
}

/// Compare the reported track and crossing times of `out` with `truth`.
pub fn pass_z(out: &ChainOutput, truth: &TrackTruth) -> PassZ {
    let tr = &out.track;
    let times_err_s: [f64; 6] = core::array::from_fn(|k| out.times_s[k] - truth.times_s[k]);
    let times_z = core::array::from_fn(|k| {
        z_score(
            out.times_s[k],
            truth.times_s[k],
            out.sigmas_t_s.map(|s| s[k]),
        )
    });
    let mu_err_deg = wrap_deg(tr.mu_deg - truth.mu_deg);
    let e = [
        tr.l_mps - truth.l_mps,
        tr.m_mps - truth.m_mps,
        tr.r_m - truth.r_m,
    ];
    // θ = (l, m, p, R, t_ca): the (l, m, R) block.
    let nees = out.lsq.as_ref().and_then(|l| {
        let idx = [0usize, 1, 3];
        let c = core::array::from_fn(|i| core::array::from_fn(|j| l.covariance[idx[i]][idx[j]]));
        nees3(e, c)
    });
    PassZ {
        times_err_s,
        times_z,
        l_err_mps: e[0],
        l_z: z_score(tr.l_mps, truth.l_mps, tr.sigma_l_mps),
        m_err_mps: e[1],
        m_z: z_score(tr.m_mps, truth.m_mps, tr.sigma_m_mps),
        v_f_err_mps: tr.v_f_mps - truth.v_f_mps,
        v_f_z: z_score(tr.v_f_mps, truth.v_f_mps, tr.sigma_v_f_mps),
        mu_err_deg,
        mu_z: z_score(mu_err_deg, 0.0, tr.sigma_mu_deg),
        r_err_m: e[2],
        r_z: z_score(tr.r_m, truth.r_m, tr.sigma_r_m),
        nees,
    }
}

#[derive(Default)]
struct ZAcc {
    s2: f64,
    s1: f64,
    n: usize,
}

impl ZAcc {
    fn push(&mut self, z: Option<f64>) {
        if let Some(z) = z {
            self.s2 += z * z;
            self.s1 += z;
            self.n += 1;
        }
    }
    fn stats(&self) -> ZStats {
        let n = self.n;
        ZStats {
            n,
            rms: (n > 0).then(|| (self.s2 / n as f64).sqrt()),
            mean: (n > 0).then(|| self.s1 / n as f64),
        }
    }
}

#[derive(Default)]
struct CalAcc {
    times: ZAcc,
    v_f: ZAcc,
    mu: ZAcc,
    r: ZAcc,
    nees_sum: f64,
    nees_in: [usize; 3],
    nees_n: usize,
}

impl CalAcc {
    fn push(&mut self, z: &PassZ) {
        for t in z.times_z {
            self.times.push(t);
        }
        self.v_f.push(z.v_f_z);
        self.mu.push(z.mu_z);
        self.r.push(z.r_z);
        if let Some(q) = z.nees {
            self.nees_n += 1;
            self.nees_sum += q;
            for (c, lim) in self.nees_in.iter_mut().zip(CHI2_3_QUANTILES) {
                if q <= lim {
                    *c += 1;
                }
            }
        }
    }
    fn stats(&self) -> Calibration {
        let n = self.nees_n;
        let frac = |c: usize| (n > 0).then(|| c as f64 / n as f64);
        Calibration {
            times: self.times.stats(),
            v_f: self.v_f.stats(),
            mu: self.mu.stats(),
            r: self.r.stats(),
            nees: NeesStats {
                dim: 3,
                n,
                mean: (n > 0).then(|| self.nees_sum / n as f64),
                within_1sigma: frac(self.nees_in[0]),
                within_2sigma: frac(self.nees_in[1]),
                within_3sigma: frac(self.nees_in[2]),
            },
        }
    }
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
    /// The Cramér–Rao bound of [`MonteCarloParams::bound_pass`] at the threshold
    /// ([`crate::crb::pass_bound`]); `None` with `crb_error` when it cannot be computed.
    pub crb: Option<PassBound>,
    /// Why the bound could not be computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crb_error: Option<String>,
}

#[derive(Default)]
struct Acc {
    d2: f64,
    d1: f64,
    nd: usize,
    md2: f64,
    md1: f64,
    o2: f64,
    no: usize,
    v2: f64,
    mu2: f64,
    r2: f64,
    ok: usize,
    fail: usize,
    first: Option<String>,
    switches: usize,
    cal: CalAcc,
    eff: EfficiencyAcc,
}

/// One filter's errors on one pass.
struct PassRecord {
    dur_rel_err: [f64; 3],
    measured_dur_rel_err: [f64; 3],
    off_rel_err: [f64; 2],
    v_f_rel_err: f64,
    mu_err_deg: f64,
    r_rel_err: f64,
    switches: usize,
    z: PassZ,
}

/// One pass through every filter.
struct PassRecords {
    samples: u64,
    per_filter: Vec<Result<PassRecord, String>>,
}

fn one_pass(
    params: &MonteCarloParams,
    seed: u64,
    i: usize,
    filters: &[FilterKind],
) -> Result<PassRecords, SignalError> {
    let (offsets, cfg) = (params.offsets, &params.chain);
    let p = params.pass.simulate(
        seed,
        i as u64,
        cfg.threshold,
        params.sigma_range_m,
        params.sigma_radial_velocity_mps,
    )?;
    let tr = &p.truth;
    let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
    let mean_dur = tr.durations_s.iter().sum::<f64>() / 3.0;
    let t = tr.times_s;
    let true_off = [t[0] - t[2], t[4] - t[2]];
    let track_truth = TrackTruth::from(tr);
    let mut samples = 0;
    let per_filter = filters
        .iter()
        .map(|k| {
            samples += ch.iter().map(|c| c.len() as u64).sum::<u64>();
            let out = process(ch, p.t0_s, p.dt_s, offsets, *k, cfg).map_err(|e| e.to_string())?;
            let emu = out.track.mu_deg - tr.mu_deg;
            Ok(PassRecord {
                dur_rel_err: core::array::from_fn(|c| out.durations_s[c] / tr.durations_s[c] - 1.0),
                measured_dur_rel_err: core::array::from_fn(|c| {
                    let t = &out.measured_times_s;
                    (t[2 * c + 1] - t[2 * c]) / tr.durations_s[c] - 1.0
                }),
                off_rel_err: core::array::from_fn(|c| (out.offsets_s[c] - true_off[c]) / mean_dur),
                v_f_rel_err: out.track.v_f_mps / tr.v_f_mps - 1.0,
                mu_err_deg: (emu + 180.0).rem_euclid(360.0) - 180.0,
                r_rel_err: out.track.r_m / tr.r_m - 1.0,
                switches: out.switches(),
                z: pass_z(&out, &track_truth),
            })
        })
        .collect();
    Ok(PassRecords {
        samples,
        per_filter,
    })
}

/// Run `passes` passes of `params` with `seed` through `filters`; `progress` is called
/// after each pass with the number of passes finished before it (0, 1, …; passes run on
/// all cores, so they finish out of order).
pub fn run(
    params: &MonteCarloParams,
    passes: usize,
    seed: u64,
    filters: &[FilterKind],
    mut progress: impl FnMut(usize),
) -> Result<Summary, SignalError> {
    let start = Instant::now();
    let mut acc: Vec<Acc> = filters.iter().map(|_| Acc::default()).collect();
    let mut samples = 0u64;
    // Passes are independent: simulate and process them on all cores, then accumulate in
    // pass order, so the sums (and the summary) do not depend on the scheduling.
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(passes.max(1));
    let mut records: Vec<Option<PassRecords>> = (0..passes).map(|_| None).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|scope| -> Result<(), SignalError> {
        let (tx, rx) = std::sync::mpsc::channel();
        for _ in 0..workers {
            let tx = tx.clone();
            let next = &next;
            scope.spawn(move || loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if i >= passes {
                    break;
                }
                let r = one_pass(params, seed, i, filters);
                let stop = r.is_err();
                if tx.send((i, r)).is_err() || stop {
                    break;
                }
            });
        }
        drop(tx);
        for (done, (i, r)) in rx.into_iter().enumerate() {
            records[i] = Some(r?);
            progress(done);
        }
        Ok(())
    })?;
    for (i, rec) in records.into_iter().enumerate() {
        let Some(rec) = rec else {
            return Err(crate::signal_error::failed(
                "montecarlo",
                format!("pass {i} was not run"),
            ));
        };
        samples += rec.samples;
        for (r, a) in rec.per_filter.into_iter().zip(acc.iter_mut()) {
            match r {
                Ok(r) => {
                    a.ok += 1;
                    for e in r.dur_rel_err {
                        a.d2 += e * e;
                        a.d1 += e;
                        a.nd += 1;
                    }
                    for e in r.measured_dur_rel_err {
                        a.md2 += e * e;
                        a.md1 += e;
                    }
                    for e in r.off_rel_err {
                        a.o2 += e * e;
                        a.no += 1;
                    }
                    a.v2 += r.v_f_rel_err * r.v_f_rel_err;
                    a.mu2 += r.mu_err_deg * r.mu_err_deg;
                    a.r2 += r.r_rel_err * r.r_rel_err;
                    a.switches += r.switches;
                    a.eff.push(
                        &r.z.times_err_s,
                        r.z.v_f_err_mps,
                        r.z.mu_err_deg,
                        r.z.r_err_m,
                    );
                    a.cal.push(&r.z);
                }
                Err(e) => {
                    a.fail += 1;
                    if a.first.is_none() {
                        a.first = Some(format!("pass {i}: {e}"));
                    }
                }
            }
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let bound = pass_bound(
        &params.bound_pass,
        params.chain.threshold,
        CrbOptions::default(),
    );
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
                measured_duration_rel_err_rms: rms(a.md2, a.nd),
                measured_duration_rel_err_mean: if a.nd > 0 {
                    a.md1 / a.nd as f64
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
                calibration: a.cal.stats(),
                efficiency: a.eff.stats(bound.as_ref().ok()),
                uncalibrated: k.uncalibrated_reason(),
            },
        );
    }
    Ok(Summary {
        scenario: params.name.clone(),
        seed,
        passes,
        samples,
        wall_s,
        samples_per_s: samples as f64 / wall_s.max(1e-12),
        snr: params.snr,
        threshold: params.chain.threshold,
        filters: map,
        crb_error: bound.as_ref().err().map(|e| e.to_string()),
        crb: bound.ok(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_score_by_hand() {
        // (10.3 − 10.0)/0.1 = 3; (4 − 5)/0.5 = −2.
        assert!((z_score(10.3, 10.0, Some(0.1)).unwrap() - 3.0).abs() < 1e-12);
        assert!((z_score(4.0, 5.0, Some(0.5)).unwrap() + 2.0).abs() < 1e-12);
        assert_eq!(z_score(1.0, 0.0, None), None);
        assert_eq!(z_score(1.0, 0.0, Some(0.0)), None);
        assert_eq!(z_score(1.0, 0.0, Some(f64::NAN)), None);
        assert!((wrap_deg(359.0) + 1.0).abs() < 1e-12);
        assert!((wrap_deg(-181.0) - 179.0).abs() < 1e-12);
    }

    #[test]
    fn nees_by_hand() {
        // Diagonal C = diag(4, 9, 1), e = (2, 3, −1): 4/4 + 9/9 + 1/1 = 3.
        let c = [[4.0, 0.0, 0.0], [0.0, 9.0, 0.0], [0.0, 0.0, 1.0]];
        assert!((nees3([2.0, 3.0, -1.0], c).unwrap() - 3.0).abs() < 1e-12);
        // Correlated 2×2 block [[2, 1], [1, 2]] (inverse [[2, −1], [−1, 2]]/3), unit third
        // axis, e = (1, 1, 2): (2 − 1 − 1 + 2)/3 + 4 = 2/3 + 4.
        let c = [[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 1.0]];
        assert!((nees3([1.0, 1.0, 2.0], c).unwrap() - (2.0 / 3.0 + 4.0)).abs() < 1e-12);
        // Not positive definite.
        let c = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(nees3([1.0, 0.0, 0.0], c), None);
    }

    /// P(χ²₃ ≤ x) = erf(√(x/2)) − √(2x/π)·e^(−x/2) and the Gaussian P(|N| ≤ k) =
    /// erf(k/√2); erf is integrated numerically (Simpson) so the check is independent.
    #[test]
    fn chi2_3_quantiles_have_the_gaussian_probabilities() {
        fn erf(x: f64) -> f64 {
            let n = 20_000;
            let h = x / n as f64;
            let f = |t: f64| (-t * t).exp();
            let mut s = f(0.0) + f(x);
            for i in 1..n {
                s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
            }
            s * h / 3.0 * 2.0 / std::f64::consts::PI.sqrt()
        }
        for (k, q) in CHI2_3_QUANTILES.iter().enumerate() {
            let sig = (k + 1) as f64;
            let want = erf(sig / 2f64.sqrt());
            let cdf =
                erf((q / 2.0).sqrt()) - (2.0 * q / std::f64::consts::PI).sqrt() * (-q / 2.0).exp();
            assert!((cdf - want).abs() < 2e-7, "{k}: {cdf} vs {want}");
        }
    }

    #[test]
    fn pass_z_against_the_chain_output() {
        let s = Scenario::paper();
        let p = crate::pass::simulate_scenario(&s, 3, 0).unwrap();
        let cfg = ChainConfig::from_scenario(&s);
        let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
        let out = process(
            ch,
            p.t0_s,
            p.dt_s,
            s.offsets().unwrap(),
            FilterKind::Dual,
            &cfg,
        )
        .unwrap();
        let z = pass_z(&out, &TrackTruth::from(&p.truth));
        for k in 0..6 {
            let want = (out.times_s[k] - p.truth.times_s[k]) / out.sigmas_t_s.unwrap()[k];
            assert_eq!(z.times_z[k], Some(want));
        }
        let want = (out.track.v_f_mps - p.truth.v_f_mps) / out.track.sigma_v_f_mps.unwrap();
        assert_eq!(z.v_f_z, Some(want));
        assert!(z.nees.unwrap() > 0.0);
    }

    #[test]
    fn deterministic_and_filters_help() {
        let s = Scenario::paper();
        let p = MonteCarloParams::from_scenario(&s).unwrap();
        let a = run(&p, 4, 11, &FilterKind::MAIN, |_| {}).unwrap();
        let b = run(&p, 4, 11, &FilterKind::MAIN, |_| {}).unwrap();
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
}
