//! Part B: the track solution from six crossing times, a simulated pass, and the echo
//! processing chain (threshold, filters, crossings, track).

use crate::{chain_msg, detached, json_to_py, param_msg, value_error};
use numpy::prelude::*;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radnav_io::flags::{transit_sim_flag as process_flag, transit_solve_flag as solve_flag};
use radnav_io::transit::{presets, scenario as scenario_file, truth_json};
use radnav_transit::chain::{process as chain_process, ChainConfig, FilterKind};
use radnav_transit::errors::{
    closed_form_derived_covariance, derived_values, lsq_derived_covariance, sigmas, Reference,
};
use radnav_transit::geometry::{BeamOffsets, CrossingTimes};
use radnav_transit::lsq::{solve_lsq, LsqOptions};
use radnav_transit::pass::simulate_scenario;
use radnav_transit::scenario::Scenario;
use radnav_transit::solve::{check_closure, closed_form, ChannelPair};
use radnav_transit::Param;
use rayon::prelude::*;
use std::path::Path;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(process, m)?)?;
    Ok(())
}

/// The names of the per-row outputs of `solve`, in the order of [`SolveRow`]'s values.
const SOLVE_KEYS: [&str; 10] = [
    "l_mps",
    "m_mps",
    "x0_m",
    "y0_m",
    "t0_s",
    "r_m",
    "v_f_mps",
    "mu_deg",
    "offset_m",
    "closure_s",
];
/// With a timing sigma: the closed form's 1-σ errors and the least-squares fit.
const SIGMA_KEYS: [&str; 18] = [
    "sigma_v_f_mps",
    "sigma_mu_deg",
    "sigma_r_m",
    "sigma_x0_m",
    "sigma_y0_m",
    "sigma_t0_s",
    "lsq_l_mps",
    "lsq_m_mps",
    "lsq_offset_m",
    "lsq_r_m",
    "lsq_x0_m",
    "lsq_y0_m",
    "lsq_t0_s",
    "lsq_v_f_mps",
    "lsq_mu_deg",
    "lsq_chi2",
    "lsq_p_value",
    "lsq_iterations",
];

struct SolveRow {
    v: [f64; 10],
    pair: &'static str,
    s: Option<[f64; 18]>,
}

/// A transit library error as the command line words it ([`param_msg`]).
fn transit_msg(
    e: impl Into<radnav_transit::Error>,
    flag: impl Fn(Param) -> Option<&'static str>,
) -> String {
    let e = e.into();
    param_msg("", &e, e.invalid_parameter(), flag)
}

fn solve_row(
    offsets: BeamOffsets,
    t: &[f64],
    sigma_t: Option<&[f64]>,
    x0_m: f64,
    y0_m: f64,
    closure_tol: f64,
) -> Result<SolveRow, String> {
    let arr: [f64; 6] = t
        .try_into()
        .map_err(|_| "times_s must hold 6 times".to_string())?;
    let times = CrossingTimes::new(arr).map_err(|e| chain_msg("", &e))?;
    let sol = closed_form(offsets, times, x0_m, y0_m).map_err(|e| chain_msg("", &e))?;
    let s = match sigma_t {
        None => {
            check_closure(&sol, times, closure_tol).map_err(|e| chain_msg("", &e))?;
            None
        }
        Some(st) => {
            let st: [f64; 6] = st
                .try_into()
                .map_err(|_| "sigma_t_s must hold 6 values".to_string())?;
            let cov =
                closed_form_derived_covariance(offsets, &sol, st).map_err(|e| chain_msg("", &e))?;
            let sd = sigmas(&cov);
            let (sx, sy) = match sol.pair {
                ChannelPair::OneTwo => (f64::NAN, sd[3]),
                ChannelPair::TwoThree => (sd[3], f64::NAN),
            };
            let reference = Reference::for_pair(sol.pair, x0_m, y0_m);
            let ls = solve_lsq(offsets, times, st, LsqOptions::default())
                .map_err(|e| chain_msg("least squares", &e))?;
            let y = derived_values(&ls.track, ls.r_m, reference).map_err(|e| chain_msg("", &e))?;
            let point = match reference {
                Reference::AtX(x) => (x, y[3]),
                Reference::AtY(yy) => (y[3], yy),
            };
            // The least-squares covariance must exist (a degenerate fit is an error).
            lsq_derived_covariance(&ls, reference).map_err(|e| chain_msg("", &e))?;
            let th = ls.params();
            Some([
                sd[0],
                sd[1].to_degrees(),
                sd[2],
                sx,
                sy,
                sd[4],
                th[0],
                th[1],
                th[2],
                th[3],
                point.0,
                point.1,
                y[4],
                y[0],
                y[1].to_degrees(),
                ls.chi2,
                ls.p_value,
                ls.iterations as f64,
            ])
        }
    };
    Ok(SolveRow {
        v: [
            sol.l_mps(),
            sol.m_mps(),
            sol.point_m.x + 0.0,
            sol.point_m.y + 0.0,
            sol.t0_s,
            sol.r_m,
            sol.v_f_mps(),
            sol.mu_rad().to_degrees(),
            sol.track.offset_m(),
            sol.closure_s,
        ],
        pair: sol.pair.name(),
        s,
    })
}

/// The track of every row of six crossing times (M, 6).
#[pyfunction]
#[pyo3(signature = (times_s, a_m, b_m, sigma_t_s, x0_m, y0_m, closure_tol))]
#[allow(clippy::too_many_arguments)]
fn solve<'py>(
    py: Python<'py>,
    times_s: PyReadonlyArray2<'py, f64>,
    a_m: f64,
    b_m: f64,
    sigma_t_s: Option<PyReadonlyArray2<'py, f64>>,
    x0_m: f64,
    y0_m: f64,
    closure_tol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let offsets =
        BeamOffsets::new(a_m, b_m).map_err(|e| value_error(transit_msg(e, solve_flag)))?;
    if !(x0_m.is_finite() && y0_m.is_finite()) {
        return Err(value_error("--x0-m and --y0-m must be finite"));
    }
    if closure_tol.is_nan() || closure_tol < 0.0 {
        return Err(value_error(format!(
            "--closure-tol must be ≥ 0, got {closure_tol}"
        )));
    }
    let shape = times_s.shape();
    let (m, k) = (shape[0], shape[1]);
    if k != 6 {
        return Err(value_error(format!(
            "times_s must hold 6 times [tA, tB, tC, tD, tE, tF] per row, got {k}"
        )));
    }
    let t = times_s
        .as_slice()
        .map_err(|_| value_error("times_s: the array must be C-contiguous"))?;
    let sig = match &sigma_t_s {
        Some(a) => {
            let s = a
                .as_slice()
                .map_err(|_| value_error("sigma_t_s: the array must be C-contiguous"))?;
            if s.len() != m * 6 {
                return Err(value_error(format!(
                    "sigma_t_s: {} values, expected {}",
                    s.len(),
                    m * 6
                )));
            }
            if let Some(bad) = s.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
                return Err(value_error(format!(
                    "--sigma-t-s must be positive and finite, got {bad}"
                )));
            }
            Some(s)
        }
        None => None,
    };
    let rows = detached(py, || {
        let out: Vec<Result<SolveRow, String>> = (0..m)
            .into_par_iter()
            .with_min_len(64)
            .map(|i| {
                solve_row(
                    offsets,
                    &t[i * 6..(i + 1) * 6],
                    sig.map(|s| &s[i * 6..(i + 1) * 6]),
                    x0_m,
                    y0_m,
                    closure_tol,
                )
            })
            .collect();
        let mut v = Vec::with_capacity(m);
        for (i, r) in out.into_iter().enumerate() {
            v.push(r.map_err(|e| format!("row {i}: {e}"))?);
        }
        Ok(v)
    })?;
    let d = PyDict::new(py);
    for (j, key) in SOLVE_KEYS.iter().enumerate() {
        let col: Vec<f64> = rows.iter().map(|r| r.v[j]).collect();
        d.set_item(*key, col.into_pyarray(py))?;
    }
    d.set_item("pair", rows.iter().map(|r| r.pair).collect::<Vec<_>>())?;
    if sig.is_some() {
        for (j, key) in SIGMA_KEYS.iter().enumerate() {
            let col: Vec<f64> = rows
                .iter()
                .map(|r| r.s.map_or(f64::NAN, |s| s[j]))
                .collect();
            d.set_item(*key, col.into_pyarray(py))?;
        }
    }
    Ok(d)
}

/// A transit scenario: `scenario` a path or TOML text, else the preset.
fn load_scenario(preset: &str, scenario: Option<&str>) -> Result<(Scenario, String), String> {
    match scenario {
        Some(s) if s.contains('\n') || s.contains('=') => Ok((
            scenario_file::from_toml(s, "<text>").map_err(|e| chain_msg("", &e))?,
            "<text>".into(),
        )),
        Some(path) => Ok((
            scenario_file::from_file(Path::new(path)).map_err(|e| chain_msg("", &e))?,
            path.to_string(),
        )),
        None => Ok((
            presets::preset(preset).map_err(|e| chain_msg("", &e))?,
            format!("preset {preset}"),
        )),
    }
}

/// One simulated pass: sample times, three channels and the truth.
#[pyfunction(name = "simulate_pass")]
#[pyo3(signature = (preset, scenario, seed, pass_index))]
fn simulate<'py>(
    py: Python<'py>,
    preset: &str,
    scenario: Option<&str>,
    seed: u64,
    pass_index: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let (p, truth) = detached(py, || {
        let (s, _) = load_scenario(preset, scenario)?;
        let p = simulate_scenario(&s, seed, pass_index).map_err(|e| chain_msg("", &e))?;
        let truth =
            truth_json::to_json(&p.truth, &s.name, seed, pass_index).map_err(|e| e.to_string())?;
        Ok((p, truth))
    })?;
    let n = p.channels[0].len();
    let t: Vec<f64> = (0..n).map(|k| p.t0_s + k as f64 * p.dt_s).collect();
    let mut ch = Vec::with_capacity(3 * n);
    for c in &p.channels {
        ch.extend_from_slice(c);
    }
    let d = PyDict::new(py);
    d.set_item("t_s", t.into_pyarray(py))?;
    d.set_item("channels", ch.into_pyarray(py).reshape([3, n])?)?;
    d.set_item("truth", json_to_py(py, &truth)?)?;
    Ok(d)
}

/// The first time and the sampling interval of uniformly spaced times, with the checks
/// of the command line's echoes reader.
fn uniform_grid(t: &[f64]) -> Result<(f64, f64), String> {
    if t.len() < 3 {
        return Err("t_s: fewer than 3 samples".into());
    }
    if let Some(k) = t.iter().position(|x| !x.is_finite()) {
        return Err(format!("t_s[{k}] is not a finite number"));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        return Err("t_s: times must increase".into());
    }
    for (k, &tk) in t.iter().enumerate() {
        let want = t[0] + k as f64 * dt;
        if (tk - want).abs() > 1e-3 * dt {
            return Err(format!(
                "t_s[{k}]: time {tk} is off the uniform grid (expected {want}; sampling must be uniform)"
            ));
        }
    }
    Ok((t[0], dt))
}

/// The echo processing chain on one pass: the command line's `--json` result.
#[pyfunction]
#[pyo3(signature = (t_s, channels, a_m, b_m, threshold, filter, noise_sigma, preset, scenario))]
#[allow(clippy::too_many_arguments)]
fn process<'py>(
    py: Python<'py>,
    t_s: PyReadonlyArray1<'py, f64>,
    channels: PyReadonlyArray2<'py, f64>,
    a_m: f64,
    b_m: f64,
    threshold: Option<f64>,
    filter: &str,
    noise_sigma: Option<f64>,
    preset: &str,
    scenario: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = t_s
        .as_slice()
        .map_err(|_| value_error("t_s: the array must be C-contiguous"))?;
    let shape = channels.shape();
    if shape[0] != 3 || shape[1] != t.len() {
        return Err(value_error(format!(
            "channels must have shape (3, {}) (one row per channel, one column per t_s), got ({}, {})",
            t.len(),
            shape[0],
            shape[1]
        )));
    }
    let ch = channels
        .as_slice()
        .map_err(|_| value_error("channels: the array must be C-contiguous"))?;
    let n = t.len();
    if let Some(k) = ch.iter().position(|x| !x.is_finite()) {
        return Err(value_error(format!(
            "channels[{}, {}] is not a finite number",
            k / n,
            k % n
        )));
    }
    let (v, filtered) = detached(py, || {
        let (s, _) = load_scenario(preset, scenario)?;
        let flag = |p| process_flag(p, threshold.is_some());
        let kind: FilterKind = filter.parse().map_err(|e| transit_msg(e, flag))?;
        let offsets = BeamOffsets::new(a_m, b_m).map_err(|e| transit_msg(e, flag))?;
        let mut cfg = ChainConfig::from_scenario(&s);
        if let Some(th) = threshold {
            if !(th > 0.0 && th < 1.0) {
                return Err(format!("--threshold must lie in (0, 1), got {th}"));
            }
            cfg.threshold = th;
        }
        if let Some(x) = noise_sigma {
            if !(x.is_finite() && x > 0.0) {
                return Err(format!(
                    "--noise-sigma must be positive and finite, got {x}"
                ));
            }
            cfg.noise_sigma = Some(x);
        }
        let (t0, dt) = uniform_grid(t)?;
        let refs = [&ch[..n], &ch[n..2 * n], &ch[2 * n..]];
        let out =
            chain_process(refs, t0, dt, offsets, kind, &cfg).map_err(|e| transit_msg(e, flag))?;
        let v = radnav_io::transit::process_json::process_json(&out, kind, cfg.threshold)
            .map_err(|e| e.to_string())?;
        let mut filtered = Vec::with_capacity(3 * n);
        for c in &out.channels {
            filtered.extend_from_slice(&c.samples);
        }
        Ok((v, filtered))
    })?;
    let d = json_to_py(py, &v)?.cast_into::<PyDict>()?;
    let m = filtered.len() / 3;
    d.set_item("filtered", filtered.into_pyarray(py).reshape([3, m])?)?;
    Ok(d)
}
