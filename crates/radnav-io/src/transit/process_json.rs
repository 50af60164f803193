//! The result of processing one transit pass as JSON (`radnav transit process --json`,
//! SPEC section 6), shared by the command line and the Python package so that both print
//! the same keys and values. The command adds what only it knows (`plot`, `truth`,
//! `error`, `z`).

use radnav_transit::chain::{ChainOutput, FilterKind};
use serde_json::{json, Value};

/// The keys of the six crossing times, in SPEC B.2 order.
pub const TIME_KEYS: [&str; 6] = ["t_a_s", "t_b_s", "t_c_s", "t_d_s", "t_e_s", "t_f_s"];

/// The pass's track, crossing times and processing figures. The σ fields (`sigma`,
/// `chi2`, `sigmas_t_s`, `timing_bias_s`, `timing_covariance_s2`,
/// `calibration_replicas`) are present only when the filter's errors are calibrated;
/// otherwise `uncalibrated` gives the reason and no σ is printed.
pub fn process_json(
    out: &ChainOutput,
    filter: FilterKind,
    threshold: f64,
) -> Result<Value, serde_json::Error> {
    let tr = &out.track;
    let mut v = json!({
        "filter": filter.name(),
        "l_mps": tr.l_mps, "m_mps": tr.m_mps, "v_f_mps": tr.v_f_mps, "mu_deg": tr.mu_deg,
        "r_m": tr.r_m, "x0_m": tr.x0_m, "y0_m": tr.y0_m, "t0_s": tr.t0_s,
        "method": tr.method,
        "times_s": out.times_s,
        "measured_times_s": out.measured_times_s,
        "durations_s": out.durations_s,
        "offsets_s": {"t_ca_s": out.offsets_s[0], "t_ce_s": out.offsets_s[1]},
        "threshold": threshold,
        "threshold_level": out.threshold_level,
        "peak": out.peak,
        "noise_sigma": out.noise_sigma,
        "switches": out.switches(),
        "samples": out.samples,
    });
    match (&out.sigmas_t_s, &out.calibration) {
        (Some(st), Some(c)) => {
            v["sigma"] = json!({
                "l_mps": tr.sigma_l_mps, "m_mps": tr.sigma_m_mps, "v_f_mps": tr.sigma_v_f_mps,
                "mu_deg": tr.sigma_mu_deg, "r_m": tr.sigma_r_m,
            });
            v["chi2"] = json!(tr.chi2);
            v["sigmas_t_s"] = json!(st);
            v["timing_bias_s"] = json!(c.bias_s);
            v["timing_covariance_s2"] = json!(c.covariance_s2);
            v["calibration_replicas"] = json!(c.replicas);
        }
        _ => {
            v["uncalibrated"] = json!(out
                .uncalibrated
                .clone()
                .unwrap_or_else(|| "uncalibrated".to_string()));
        }
    }
    for (k, name) in TIME_KEYS.iter().enumerate() {
        v[*name] = json!(out.times_s[k]);
    }
    if let Some(c) = &out.closed_form {
        v["closed_form"] = json!({
            "l_mps": c.l_mps(), "m_mps": c.m_mps(), "v_f_mps": c.v_f_mps(),
            "mu_deg": c.mu_rad().to_degrees(), "r_m": c.r_m, "closure_s": c.closure_s,
        });
    }
    if let Some(l) = &out.lsq_track {
        v["lsq"] = serde_json::to_value(l)?;
    }
    if let Some(e) = &out.closed_form_error {
        v["closed_form_error"] = json!(e);
    }
    if let Some(e) = &out.lsq_error {
        v["lsq_error"] = json!(e);
    }
    Ok(v)
}
