//! The transit tables: the crossing-error decomposition of the chain
//! (docs/transit-signals.md), the Cramér–Rao bound of `paper` and the ML fit against it
//! (docs/transit-crb.md), and the filter Monte Carlo (the dual-filter claim and the
//! tuning loop).

use super::{header, Args, Opt, Table};
use radnav_transit::chain::{
    calibrate, filter_channel, process, times_at_level, ChainConfig, FilterKind, FilteredChannel,
};
use radnav_transit::crb::{ml_fit, pass_bound, Amplitudes, CrbOptions, SignalModel};
use radnav_transit::geometry::{letter, Channel};
use radnav_transit::montecarlo::{run, wrap_deg, MonteCarloParams};
use radnav_transit::pass::StraightPass;
use radnav_transit::scenario::Scenario;
use std::fmt::Write as _;

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Sums of one filter's crossing-error parts over the passes (`error_parts`).
#[derive(Default)]
struct Parts {
    /// (a) the threshold set from the noisy maximum, by entries | exits.
    a: [f64; 2],
    /// (b) the filter's deterministic bias, by entries | exits.
    b: [f64; 2],
    /// (c) the rest, by entries | exits.
    c: [f64; 2],
    /// Σ c², Σ e² (total error), Σ σ of the crossing formula, crossings.
    c2: f64,
    e2: f64,
    sf: f64,
    cnt: f64,
    /// The calibration's bias by entries | exits; Σ its σ; Σ z², Σ z; calibrated crossings.
    bias: [f64; 2],
    sc: f64,
    z2: f64,
    z1: f64,
    nz: f64,
    /// Σ relative duration error, raw and calibrated; durations.
    d_raw: f64,
    d_cal: f64,
    nd: f64,
    /// Passes that gave every crossing.
    used: usize,
}

/// One pass's contribution to `acc` for `kind`; Ok(false) when a stage gave no pulse.
fn error_parts_of_pass(
    sp: &StraightPass,
    s: &Scenario,
    cfg: &ChainConfig,
    kind: FilterKind,
    seed: u64,
    pass: u64,
    acc: &mut Parts,
) -> Result<bool, String> {
    let off = s.offsets().map_err(err)?;
    let p = sp
        .simulate(seed, pass, s.processing.threshold, 0.0, 0.0)
        .map_err(err)?;
    let ch = [&p.channels[0][..], &p.channels[1][..], &p.channels[2][..]];
    let Ok(out) = process(ch, p.t0_s, p.dt_s, off, kind, cfg) else {
        return Ok(false);
    };
    let lt = s.processing.threshold * p.truth.peak;
    let Ok(t_true_level) = times_at_level(&out.channels, lt, p.t0_s, p.dt_s, cfg) else {
        return Ok(false);
    };
    let nf = Channel::ALL
        .iter()
        .map(|&c| {
            let y: Vec<f64> = (0..sp.samples)
                .map(|k| sp.noise_free(c, sp.time_s(k)))
                .collect();
            filter_channel(kind, &y, p.dt_s, out.noise_sigma, cfg).map_err(err)
        })
        .collect::<Result<Vec<FilteredChannel>, String>>()?;
    let nf: [FilteredChannel; 3] = nf.try_into().map_err(|_| "three channels".to_string())?;
    let Ok(t_nf) = times_at_level(&nf, lt, p.t0_s, p.dt_s, cfg) else {
        return Ok(false);
    };
    let cal = calibrate(ch, p.t0_s, p.dt_s, out.noise_sigma, kind, cfg).ok();
    acc.used += 1;
    for k in 0..6 {
        let t = p.truth.times_s[k];
        let e = out.measured_times_s[k] - t;
        let ea = out.measured_times_s[k] - t_true_level[k];
        let eb = t_nf[k] - t;
        let ec = e - ea - eb;
        acc.a[k % 2] += ea;
        acc.b[k % 2] += eb;
        acc.c2 += ec * ec;
        acc.c[k % 2] += ec;
        acc.e2 += e * e;
        // The crossing formula's σ: the processed σ over the slope.
        let f = &out.channels[k / 2];
        let i = ((out.measured_times_s[k] - p.t0_s) / p.dt_s) as usize;
        let slope = (f.samples[i + 1] - f.samples[i]) / p.dt_s;
        acc.sf += f.sigma / slope.abs();
        acc.cnt += 1.0;
        if let Some(c) = &cal {
            acc.bias[k % 2] += c.bias_s[k];
            let sg = c.covariance_s2[k][k].sqrt();
            acc.sc += sg;
            let z = (e - c.bias_s[k]) / sg;
            acc.z2 += z * z;
            acc.z1 += z;
            acc.nz += 1.0;
        }
    }
    for c in 0..3 {
        let td = p.truth.durations_s[c];
        acc.d_raw += (out.measured_times_s[2 * c + 1] - out.measured_times_s[2 * c]) / td - 1.0;
        if let Some(cl) = &cal {
            let t = |k: usize| out.measured_times_s[k] - cl.bias_s[k];
            acc.d_cal += (t(2 * c + 1) - t(2 * c)) / td - 1.0;
        }
        acc.nd += 1.0;
    }
    Ok(true)
}

/// The Markdown row of one filter's sums.
fn error_parts_row(kind: FilterKind, p: &Parts) -> String {
    let h = p.cnt / 2.0;
    let ms = 1e3;
    let nz = p.nz.max(1.0);
    let hz = (p.nz / 2.0).max(1.0);
    format!(
        "| {} | {:+.2} \\| {:+.2} | {:+.2} \\| {:+.2} | {:+.2} \\| {:+.2} | {:.2} | {:.2} | {:.3} | {:+.2} \\| {:+.2} | {:.2} | {:.2} ({:+.2}) | {:+.4} → {:+.4} | {} |",
        kind.name(),
        ms * p.a[0] / h,
        ms * p.a[1] / h,
        ms * p.b[0] / h,
        ms * p.b[1] / h,
        ms * p.c[0] / h,
        ms * p.c[1] / h,
        ms * (p.c2 / p.cnt).sqrt(),
        ms * (p.e2 / p.cnt).sqrt(),
        ms * p.sf / p.cnt,
        ms * p.bias[0] / hz,
        ms * p.bias[1] / hz,
        ms * p.sc / nz,
        (p.z2 / nz).sqrt(),
        p.z1 / nz,
        p.d_raw / p.nd,
        p.d_cal / p.nd,
        p.used
    )
}

/// `paper` with `--snr` and `--threshold` applied when given.
fn paper_with(a: &Args) -> Result<Scenario, String> {
    let mut s = Scenario::paper();
    if let Some(v) = a.get_opt("snr")? {
        s.signal.snr = v;
    }
    if let Some(v) = a.get_opt("threshold")? {
        s.processing.threshold = v;
    }
    Ok(s)
}

fn error_parts(a: &Args) -> Result<String, String> {
    let n: u64 = a.get("passes")?;
    let seed: u64 = a.get("seed")?;
    let s = paper_with(a)?;
    let sp = StraightPass::from_scenario(&s).map_err(err)?;
    let cfg = ChainConfig::from_scenario(&s);
    let mut out = format!(
        "SNR {}, threshold {}, {n} passes, seed {seed}; ms, entries \\| exits.\n\n",
        s.signal.snr, s.processing.threshold
    );
    out += &header(&[
        "filter",
        "(a) peak",
        "(b) lag / curvature",
        "(c) other mean",
        "(c) RMS",
        "total RMS",
        "σ formula",
        "calibration bias",
        "bootstrap σ",
        "z after: RMS (mean)",
        "duration error mean, raw → calibrated",
        "passes",
    ]);
    for kind in FilterKind::ALL {
        let mut acc = Parts::default();
        for pass in 0..n {
            error_parts_of_pass(&sp, &s, &cfg, kind, seed, pass, &mut acc)?;
        }
        out += &error_parts_row(kind, &acc);
        out.push('\n');
    }
    Ok(out)
}

/// The unknowns of the bound, as the docs name them.
fn unknowns(o: CrbOptions) -> &'static str {
    match (o.amplitudes, o.estimate_beam_width) {
        (Amplitudes::Common, false) => "A (default)",
        (Amplitudes::Common, true) => "A, w",
        (Amplitudes::PerChannel, false) => "A₁, A₂, A₃",
        (Amplitudes::PerChannel, true) => "A₁, A₂, A₃, w",
    }
}

fn crb_bound(_: &Args) -> Result<String, String> {
    let mut out = header(&[
        "SNR",
        "threshold",
        "unknowns",
        "times σ (RMS of 6), ms",
        "times σ t_A … t_F, ms",
        "durations (rel., RMS)",
        "V_f, m/s (rel.)",
        "μ, deg",
        "R, m (rel.)",
    ]);
    for (snr, th) in [(14.0, 0.5), (140.0, 0.5), (14.0, 0.7), (56.0, 0.5)] {
        let mut s = Scenario::paper();
        s.signal.snr = snr;
        let p = StraightPass::from_scenario(&s).map_err(err)?;
        for opts in [
            CrbOptions::default(),
            CrbOptions {
                amplitudes: Amplitudes::PerChannel,
                estimate_beam_width: false,
            },
            CrbOptions {
                amplitudes: Amplitudes::Common,
                estimate_beam_width: true,
            },
        ] {
            let b = pass_bound(&p, th, opts).map_err(err)?;
            let times: Vec<String> = b
                .times_sigma_s
                .iter()
                .map(|v| format!("{:.3}", v * 1e3))
                .collect();
            let _ = writeln!(
                out,
                "| {snr} | {th} | {} | {:.3} | {} | {:.2e} | {:.3} ({:.2e}) | {:.4} | {:.2} ({:.2e}) |",
                unknowns(opts),
                b.times_sigma_rms_s * 1e3,
                times.join(", "),
                b.duration_rel_sigma_rms,
                b.sigma_v_f_mps,
                b.sigma_v_f_mps / b.v_f_mps,
                b.sigma_mu_deg,
                b.sigma_r_m,
                b.sigma_r_m / b.r_m
            );
        }
    }
    Ok(out)
}

/// Start of the ML fit from a product filter's track (narrow-rts): the track at t = 0
/// and the amplitude from the filtered peak over the start's geometric peak.
fn start_from_chain(
    model: &SignalModel,
    ch: [&[f64]; 3],
    s: &Scenario,
) -> Result<Vec<f64>, String> {
    let p = model.pass;
    let cfg = ChainConfig::from_scenario(s);
    let out = process(
        ch,
        p.t_start_s,
        p.dt_s,
        p.offsets,
        FilterKind::NarrowRts,
        &cfg,
    )
    .map_err(err)?;
    let tr = out.track;
    let mut th = vec![
        tr.x0_m - tr.l_mps * tr.t0_s,
        tr.y0_m - tr.m_mps * tr.t0_s,
        tr.l_mps,
        tr.m_mps,
        1.0,
    ];
    th[4] = out.peak / model.peak(&th).0;
    Ok(th)
}

fn ml_fit_table(a: &Args) -> Result<String, String> {
    let snr_factor: f64 = a.get("snr-factor")?;
    let n: u64 = a.get("passes")?;
    let seed: u64 = a.get("seed")?;
    let mut s = Scenario::paper();
    s.signal.snr *= snr_factor;
    let p = StraightPass::from_scenario(&s).map_err(err)?;
    let f = s.processing.threshold;
    let opts = CrbOptions::default();
    let b = pass_bound(&p, f, opts).map_err(err)?;
    let model = SignalModel::new(&p, opts);
    // Sums of squared and plain errors: six times, then V_f, μ, R.
    let (mut e2, mut e1) = ([0.0; 9], [0.0; 9]);
    for i in 0..n {
        let sim = p.simulate(seed, i, f, 0.0, 0.0).map_err(err)?;
        let ch = [
            &sim.channels[0][..],
            &sim.channels[1][..],
            &sim.channels[2][..],
        ];
        let start = start_from_chain(&model, ch, &s)?;
        let fit = ml_fit(&p, ch, f, opts, &start).map_err(err)?;
        let tr = &sim.truth;
        let mut e = [0.0; 9];
        for (e, (fit, truth)) in e.iter_mut().zip(fit.times_s.iter().zip(&tr.times_s)) {
            *e = fit - truth;
        }
        e[6] = fit.v_f_mps - tr.v_f_mps;
        e[7] = wrap_deg(fit.mu_deg - tr.mu_deg);
        e[8] = fit.r_m - tr.r_m;
        for j in 0..9 {
            e2[j] += e[j] * e[j];
            e1[j] += e[j];
        }
    }
    let mut sigma = [0.0; 9];
    sigma[..6].copy_from_slice(&b.times_sigma_s);
    sigma[6] = b.sigma_v_f_mps;
    sigma[7] = b.sigma_mu_deg;
    sigma[8] = b.sigma_r_m;
    let nf = n as f64;
    let mut cols: Vec<String> = vec![String::new()];
    cols.extend((0..6).map(|k| format!("t_{}", letter(k))));
    cols.extend(["V_f", "μ", "R"].map(String::from));
    let cols: Vec<&str> = cols.iter().map(String::as_str).collect();
    let mut out = format!(
        "SNR {}, threshold {f}, {n} passes, seed {seed}; the bound with the common amplitude \
unknown (the default).\n\n",
        s.signal.snr
    );
    out += &header(&cols);
    let rms: Vec<String> = (0..9)
        .map(|j| format!("{:.3}", (e2[j] / nf).sqrt() / sigma[j]))
        .collect();
    let mean: Vec<String> = (0..9)
        .map(|j| format!("{:+.3}", e1[j] / nf / sigma[j]))
        .collect();
    let _ = writeln!(out, "| RMS/CRB | {} |", rms.join(" | "));
    let _ = writeln!(out, "| mean/CRB | {} |", mean.join(" | "));
    Ok(out)
}

/// The seeds of a comma-separated list.
fn seeds(a: &Args) -> Result<Vec<u64>, String> {
    let list: String = a.get("seeds")?;
    list.split(',')
        .map(|w| {
            w.trim()
                .parse()
                .map_err(|_| format!("--seeds: cannot parse {w:?}"))
        })
        .collect()
}

fn dual_filter(a: &Args) -> Result<String, String> {
    let n: usize = a.get("passes")?;
    let s = Scenario::paper();
    let p = MonteCarloParams::from_scenario(&s).map_err(err)?;
    let names: Vec<&str> = FilterKind::ALL.iter().map(|k| k.name()).collect();
    let mut cols = vec!["seed"];
    cols.extend(&names);
    cols.extend([
        "dual switches/pass",
        "dual ≤ 1.1·min(narrow, wide) and < raw",
    ]);
    let mut out = format!("{n} passes per seed.\n\n");
    out += &header(&cols);
    for seed in seeds(a)? {
        let r = run(&p, n, seed, &FilterKind::ALL, |_| {}).map_err(err)?;
        let d = |k: &str| r.filters[k].measured_duration_rel_err_rms;
        let row: Vec<String> = names.iter().map(|k| format!("{:.4}", d(k))).collect();
        let holds = d("dual") <= 1.1 * d("narrow").min(d("wide"))
            && d("dual") < d("raw")
            && r.filters["dual"].switches > 0;
        let _ = writeln!(
            out,
            "| {seed} | {} | {:.2} | {} |",
            row.join(" | "),
            r.filters["dual"].switches_per_pass,
            if holds { "yes" } else { "**no**" }
        );
    }
    Ok(out)
}

fn tune(a: &Args) -> Result<String, String> {
    let n: usize = a.get("passes")?;
    let seed: u64 = a.get("seed")?;
    let mut s = paper_with(a)?;
    if let Some(v) = a.get_opt("q-narrow")? {
        s.processing.q_narrow = v;
    }
    if let Some(v) = a.get_opt("q-wide")? {
        s.processing.q_wide = v;
    }
    if let Some(v) = a.get_opt("alpha-beta")? {
        s.processing.alpha = v;
        s.processing.beta = v;
    }
    let p = MonteCarloParams::from_scenario(&s).map_err(err)?;
    let r = run(&p, n, seed, &FilterKind::ALL, |_| {}).map_err(err)?;
    let mut out = format!(
        "q_narrow {}, q_wide {}, α = {}, β = {}, SNR {}, threshold {}; {n} passes, seed {seed}; \
wall {:.2} s.\n\n",
        s.processing.q_narrow,
        s.processing.q_wide,
        s.processing.alpha,
        s.processing.beta,
        s.signal.snr,
        s.processing.threshold,
        r.wall_s
    );
    out += &header(&[
        "filter",
        "duration RMS",
        "duration mean",
        "as found RMS",
        "offset RMS",
        "V_f rel. RMS",
        "μ RMS, deg",
        "R rel. RMS",
        "failures",
        "switches/pass",
    ]);
    for (k, f) in &r.filters {
        let _ = writeln!(
            out,
            "| {k} | {:.5} | {:+.5} | {:.5} | {:.5} | {:.5} | {:.3} | {:.5} | {} | {:.1} |",
            f.duration_rel_err_rms,
            f.duration_rel_err_mean,
            f.measured_duration_rel_err_rms,
            f.offset_rel_err_rms,
            f.v_f_rel_err_rms,
            f.mu_err_rms_deg,
            f.r_rel_err_rms,
            f.failures,
            f.switches_per_pass
        );
    }
    Ok(out)
}

pub(super) const ERROR_PARTS: Table = Table {
    name: "transit-error-parts",
    title: "Transit chain: the parts of each filter's crossing error",
    about: "Each filter's crossing error t̂ − t split into (a) the common shift of the \
threshold set from the noisy processed maximum, t̂(f·M̂) − t̂(f·M) on the same processed \
signal; (b) the filter's deterministic bias, the crossing of f·M on the filtered \
noise-free signal minus the truth; (c) the rest, the random part (its mean and its RMS). \
\"σ formula\" is the mean per-crossing σ of the crossing formula on the filter's \
steady-state σ (σ over the slope of two adjacent processed samples); the calibration \
columns are its mean bias, mean bootstrap σ and the z of the calibrated times; the \
duration column the mean relative duration error before and after the calibration. \
Passes of preset `paper` (SNR and threshold as given, else the preset's).",
    opts: &[
        Opt {
            key: "passes",
            default: "40",
            help: "passes",
        },
        Opt {
            key: "seed",
            default: "900",
            help: "random seed",
        },
        Opt {
            key: "snr",
            default: "-",
            help: "SNR (- for the preset's)",
        },
        Opt {
            key: "threshold",
            default: "-",
            help: "threshold fraction (- for the preset's)",
        },
    ],
    run: error_parts,
};

pub(super) const CRB_BOUND: Table = Table {
    name: "transit-crb-bound",
    title: "Transit: the Cramér–Rao bound of preset `paper`",
    about: "The bound of one straight pass of `paper` (θ_3dB = 1°, 500 Hz, 4001 samples per \
channel) at each SNR and threshold, for three sets of unknowns: the track and a common \
amplitude A (the default), per-channel amplitudes, and A with the beam width w.",
    opts: &[],
    run: crb_bound,
};

pub(super) const ML_FIT: Table = Table {
    name: "transit-ml-fit",
    title: "Transit: the ML fit's errors against the Cramér–Rao bound",
    about: "`ml_fit` on passes of `paper` (SNR times the factor given), started from the \
`narrow-rts` chain's track: each quantity's RMS and mean error over the passes divided by \
its bound σ. A sample RMS of N Gaussian errors has a relative standard error 1/√(2N) \
(5 % at N = 200).",
    opts: &[
        Opt {
            key: "snr-factor",
            default: "1",
            help: "the SNR as a multiple of the preset's (14)",
        },
        Opt {
            key: "passes",
            default: "200",
            help: "passes",
        },
        Opt {
            key: "seed",
            default: "41",
            help: "random seed",
        },
    ],
    run: ml_fit_table,
};

pub(super) const DUAL_FILTER: Table = Table {
    name: "transit-dual-filter",
    title: "Transit: the dual filter against the single filters",
    about: "The transit Monte Carlo on preset `paper`: each filter's RMS relative duration \
error on the crossings as found (before the calibration removes their bias, \
`measured_duration_rel_err_rms`), and whether the dual filter's is within 10 % of the \
better single filter's, below the raw signal's, with switches made.",
    opts: &[
        Opt {
            key: "passes",
            default: "100",
            help: "passes per seed",
        },
        Opt {
            key: "seeds",
            default: "1,2",
            help: "comma-separated seeds",
        },
    ],
    run: dual_filter,
};

pub(super) const TUNE: Table = Table {
    name: "transit-tune",
    title: "Transit: the filter tuning loop",
    about: "The transit Monte Carlo on preset `paper` with the filter parameters given \
(- keeps the preset's), every filter: relative duration error after the calibration (RMS, \
mean) and as found, offset, V_f, μ and R errors, failures and switches per pass.",
    opts: &[
        Opt {
            key: "passes",
            default: "30",
            help: "passes",
        },
        Opt {
            key: "seed",
            default: "1",
            help: "random seed",
        },
        Opt {
            key: "q-narrow",
            default: "-",
            help: "narrow filter's process noise",
        },
        Opt {
            key: "q-wide",
            default: "-",
            help: "wide filter's process noise",
        },
        Opt {
            key: "alpha-beta",
            default: "-",
            help: "the Wald test's α = β",
        },
        Opt {
            key: "snr",
            default: "-",
            help: "SNR",
        },
        Opt {
            key: "threshold",
            default: "-",
            help: "threshold fraction",
        },
    ],
    run: tune,
};
