//! `radnav filter …`: estimation building blocks on JSON lines.

use crate::jsonl;
use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use radnav_estimation::kalman::{constant_velocity, KalmanFilter};
use radnav_estimation::nalgebra::{Matrix2, Vector1, Vector2};
use serde::{Deserialize, Serialize};
use std::process::ExitCode;

/// Filter commands.
#[derive(Subcommand, Debug)]
pub enum FilterCmd {
    /// One Kalman filter of the SPEC B.6 constant-velocity model on JSON lines.
    ///
    /// Model: Φ = [[1, h], [0, 1]], H = [1, 0], Q = q·[[h³/3, h²/2], [h²/2, h]], R = r;
    /// start x0, P0 = p0·I. Each input line {"y": sample} is one step: predict, then update
    /// (Joseph form). Output line: {"x": [amplitude, rate], "p": [[..], [..]],
    /// "innovation": z, "innovation_var": s, "nis": z²/s, "log_likelihood": ln N(z; 0, s),
    /// "gain": [k1, k2], "step": n}. "x" and "p" are the updated estimate and covariance.
    /// A bad line (or a covariance that stops being positive definite) gives an error
    /// object on that line and leaves the filter as it was; exit code 1 at the end.
    #[command(
        after_help = "Example (h = 0.01 s, q = 1, r = 0.1, start at 0 with P0 = I):\n  \
        printf '{\"y\": 1.0}\\n{\"y\": 1.2}\\n' | radnav filter kalman --dt 0.01 --q 1 --r 0.1 --x0 0,0 --p0 1\n  \
        A negative start needs the = form: --x0=-1,0"
    )]
    Kalman(KalmanArgs),
}

#[derive(Args, Debug)]
pub struct KalmanArgs {
    /// Sampling interval h, seconds (> 0).
    #[arg(long, allow_negative_numbers = true)]
    dt: f64,
    /// Process noise spectral density q (≥ 0), amplitude²/s³.
    #[arg(long, allow_negative_numbers = true)]
    q: f64,
    /// Measurement noise variance R = σ² (> 0), amplitude².
    #[arg(long, allow_negative_numbers = true)]
    r: f64,
    /// Initial state "amplitude,rate" (use --x0=-1,0 for a negative first value).
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        default_value = "0,0"
    )]
    x0: Vec<f64>,
    /// Initial covariance P0 = p0·I (> 0).
    #[arg(long, allow_negative_numbers = true)]
    p0: f64,
}

#[derive(Deserialize)]
struct KalmanIn {
    y: f64,
}

#[derive(Serialize)]
struct KalmanOut {
    x: [f64; 2],
    p: [[f64; 2]; 2],
    innovation: f64,
    innovation_var: f64,
    nis: f64,
    log_likelihood: f64,
    gain: [f64; 2],
    step: u64,
}

pub fn run(cmd: FilterCmd) -> anyhow::Result<ExitCode> {
    match cmd {
        FilterCmd::Kalman(args) => kalman(args),
    }
}

fn kalman(args: KalmanArgs) -> anyhow::Result<ExitCode> {
    let model = constant_velocity(args.dt, args.q, args.r).context("--dt/--q/--r")?;
    if args.x0.len() != 2 {
        bail!(
            "--x0 needs two comma-separated values (amplitude,rate), got {}",
            args.x0.len()
        );
    }
    if !(args.p0.is_finite() && args.p0 > 0.0) {
        bail!("--p0 must be finite and > 0, got {}", args.p0);
    }
    let x0 = Vector2::new(args.x0[0], args.x0[1]);
    let mut kf =
        KalmanFilter::new(model, x0, Matrix2::identity() * args.p0).context("--x0/--p0")?;
    jsonl::run(move |input: KalmanIn| {
        let inn = kf.step(&Vector1::new(input.y))?;
        let x = kf.state();
        let p = kf.covariance();
        // K = P(i|i) Hᵀ R⁻¹ (equal to P(i|i−1) Hᵀ S⁻¹).
        let gain = [p[(0, 0)] / args.r, p[(1, 0)] / args.r];
        Ok(KalmanOut {
            x: [x[0], x[1]],
            p: [[p[(0, 0)], p[(0, 1)]], [p[(1, 0)], p[(1, 1)]]],
            innovation: inn.z[0],
            innovation_var: inn.s[(0, 0)],
            nis: inn.nis,
            log_likelihood: inn.log_likelihood,
            gain,
            step: kf.steps(),
        })
    })
}
