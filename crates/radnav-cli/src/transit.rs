//! `radnav transit …`: Part B, the three-beam transit radar.

use crate::jsonl;
use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use radnav_transit::geometry::{BeamOffsets, CrossingTimes};
use radnav_transit::solve::{check_closure, closed_form, inclination_rad};
use serde::{Deserialize, Serialize};
use std::process::ExitCode;

/// Part B commands.
#[derive(Subcommand, Debug)]
pub enum TransitCmd {
    /// Track, velocity and beam radius from six crossing times (SPEC B.2), JSON lines.
    ///
    /// Input line: {"times_s": [tA, tB, tC, tD, tE, tF]} and optionally
    /// "radial_velocity_mps" (V_D, for the inclination γ).
    /// Output line: {"l_mps", "m_mps", "x0_m", "y0_m", "t0_s", "r_m", "v_f_mps", "mu_deg",
    /// "offset_m", "pair", "closure_s", "gamma_deg"?}: (x0, y0) is a point of the track
    /// passed at t0; pair "1-2" keeps --x0-m and solves y0, pair "2-3" (tracks nearer OY,
    /// |m| > |l|) keeps --y0-m and solves x0. offset_m is the track's signed distance from
    /// the origin (positive with the origin to the left of travel).
    ///
    /// Without --sigma-t-s the redundant channel's duration must match the closed form
    /// to --closure-tol (relative to the mean duration), else the line is an error.
    #[command(after_help = "Example (track along OX at 1000 m/s, R = 800 m):\n  \
        echo '{\"times_s\": [-0.341619, 1.141619, -0.341619, 1.141619, -1.141619, 0.341619]}' | radnav transit solve --a-m 300 --b-m 400\n  \
        Negative option values need the --flag=value form: --x0-m=-100")]
    Solve(SolveArgs),
}

#[derive(Args, Debug)]
pub struct SolveArgs {
    /// Beam offset a along OY, metres (> 0).
    #[arg(long = "a-m", allow_negative_numbers = true)]
    a_m: f64,
    /// Beam offset b along OX, metres (> 0).
    #[arg(long = "b-m", allow_negative_numbers = true)]
    b_m: f64,
    /// X0 of the reported track point when channels 1–2 are used, metres.
    #[arg(long = "x0-m", default_value = "0", allow_negative_numbers = true)]
    x0_m: f64,
    /// Y0 of the reported track point when channels 2–3 are used, metres.
    #[arg(long = "y0-m", default_value = "0", allow_negative_numbers = true)]
    y0_m: f64,
    /// Largest accepted mismatch of the redundant duration, relative to the mean duration
    /// (closed form only; ignored with --sigma-t-s, which reports a χ² instead).
    #[arg(long = "closure-tol", default_value = "1e-3")]
    closure_tol: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SolveIn {
    times_s: Vec<f64>,
    radial_velocity_mps: Option<f64>,
}

#[derive(Serialize)]
struct SolveOut {
    l_mps: f64,
    m_mps: f64,
    x0_m: f64,
    y0_m: f64,
    t0_s: f64,
    r_m: f64,
    v_f_mps: f64,
    mu_deg: f64,
    offset_m: f64,
    pair: &'static str,
    closure_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    gamma_deg: Option<f64>,
}

fn times6(v: &[f64]) -> anyhow::Result<CrossingTimes> {
    let arr: [f64; 6] = v.try_into().map_err(|_| {
        anyhow::anyhow!(
            "times_s must hold 6 times [tA, tB, tC, tD, tE, tF], got {}",
            v.len()
        )
    })?;
    Ok(CrossingTimes::new(arr)?)
}

pub fn run(cmd: TransitCmd) -> anyhow::Result<ExitCode> {
    match cmd {
        TransitCmd::Solve(args) => {
            let offsets = BeamOffsets::new(args.a_m, args.b_m).context("--a-m/--b-m")?;
            if !(args.x0_m.is_finite() && args.y0_m.is_finite()) {
                bail!("--x0-m and --y0-m must be finite");
            }
            if args.closure_tol.is_nan() || args.closure_tol < 0.0 {
                bail!("--closure-tol must be ≥ 0, got {}", args.closure_tol);
            }
            jsonl::run(|inp: SolveIn| {
                let times = times6(&inp.times_s)?;
                let sol = closed_form(offsets, times, args.x0_m, args.y0_m)?;
                check_closure(&sol, times, args.closure_tol)?;
                let gamma_deg = match inp.radial_velocity_mps {
                    Some(vd) => Some(inclination_rad(sol.v_f_mps(), vd)?.to_degrees()),
                    None => None,
                };
                Ok(SolveOut {
                    l_mps: sol.l_mps(),
                    m_mps: sol.m_mps(),
                    x0_m: sol.point_m.x,
                    y0_m: sol.point_m.y,
                    t0_s: sol.t0_s,
                    r_m: sol.r_m,
                    v_f_mps: sol.v_f_mps(),
                    mu_deg: sol.mu_rad().to_degrees(),
                    offset_m: sol.track.offset_m(),
                    pair: sol.pair.name(),
                    closure_s: sol.closure_s,
                    gamma_deg,
                })
            })
        }
    }
}
