//! `radnav filter …`: estimation building blocks on JSON lines.

use crate::jsonl;
use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use radnav_estimation::imm::Imm;
use radnav_estimation::kalman::{constant_velocity, KalmanFilter, LinearModel};
use radnav_estimation::nalgebra::{Matrix2, Vector1, Vector2};
use radnav_estimation::sprt::{Choice, Decision, DualFilter, WaldThresholds};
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
    /// A bad line (or a covariance that stops being positive definite, or an answer that
    /// would not be finite, e.g. an overflowing sample) gives an error object on that line
    /// and leaves the filter as it was; exit code 1 at the end.
    ///
    /// Input is strict: a key other than "y" and "id" is an error on that line naming the
    /// known ones; "id" (a string or a number) is echoed unchanged in that line's answer,
    /// error objects included. A line that is not valid UTF-8 or not a JSON object is an
    /// error line and the stream goes on. Every number printed is finite; the output has
    /// no null.
    #[command(
        after_help = "Example (h = 0.01 s, q = 1, r = 0.1, start at 0 with P0 = I):\n  \
        printf '{\"y\": 1.0}\\n{\"y\": 1.2}\\n' | radnav filter kalman --dt 0.01 --q 1 --r 0.1 --x0 0,0 --p0 1\n  \
        A negative start needs the = form: --x0=-1,0"
    )]
    Kalman(KalmanArgs),
    /// The dual filter of SPEC B.6 (narrow and wide Kalman filters, Wald's test choosing
    /// the output) on JSON lines.
    ///
    /// Input line: {"y": sample}. Output line: {"x": [amplitude, rate] (the chosen
    /// filter's), "choice": "narrow"|"wide", "llr": S(i), "sum": Σ S since the last
    /// decision, "decision": null or {"index", "start", "choice", "sum", "changed"},
    /// "switches": decisions so far that changed the output, "x_narrow", "x_wide",
    /// "innovation_narrow", "innovation_var_narrow", "innovation_wide",
    /// "innovation_var_wide"}. The output starts on the narrow filter.
    ///
    /// null in the output: "decision" on a sample where the test did not decide; nowhere
    /// else. A bad line, or one whose answer would not be finite, is an error object on
    /// that line and leaves the filters as they were; exit code 1 at the end.
    ///
    /// Input is strict: a key other than "y" and "id" is an error on that line naming the
    /// known ones; "id" (a string or a number) is echoed unchanged in that line's answer,
    /// error objects included. A line that is not valid UTF-8 or not a JSON object is an
    /// error line and the stream goes on.
    #[command(after_help = "Example:\n  \
        printf '{\"y\": 1.0}\\n{\"y\": 1.2}\\n' | radnav filter dual --dt 0.001 --q-narrow 1 --q-wide 1e6 --r 0.01 --alpha 0.01 --beta 0.01 --x0 0,0 --p0 1")]
    Dual(DualArgs),
    /// The IMM estimator (Blom & Bar-Shalom) over the narrow and wide models on JSON lines.
    ///
    /// Markov matrix [[1 − p, p], [p, 1 − p]] with p = --switch-prob, initial mode
    /// probabilities ½, ½. Input line: {"y": sample}. Output line: {"x": [..], "p": [[..],
    /// [..]] (combined), "mu": [narrow, wide], "log_likelihood": ln p(y | past)}.
    ///
    /// A bad line, or one whose answer would not be finite, is an error object on that
    /// line and leaves the estimator as it was; exit code 1 at the end. The output has no
    /// null. Input is strict: a key other than "y" and "id" is an error on that line
    /// naming the known ones; "id" (a string or a number) is echoed unchanged in that
    /// line's answer, error objects included. A line that is not valid UTF-8 or not a JSON
    /// object is an error line and the stream goes on.
    #[command(after_help = "Example:\n  \
        printf '{\"y\": 1.0}\\n' | radnav filter imm --dt 0.001 --q-narrow 1 --q-wide 1e6 --r 0.01 --switch-prob 0.01 --x0 0,0 --p0 1")]
    Imm(ImmArgs),
}

/// The two models of SPEC B.6 and the start.
#[derive(Args, Debug)]
pub struct TwoModelArgs {
    /// Sampling interval h, seconds (> 0).
    #[arg(long, allow_negative_numbers = true)]
    dt: f64,
    /// Process noise density of the narrow filter (≥ 0).
    #[arg(long = "q-narrow", allow_negative_numbers = true)]
    q_narrow: f64,
    /// Process noise density of the wide filter (> q-narrow).
    #[arg(long = "q-wide", allow_negative_numbers = true)]
    q_wide: f64,
    /// Measurement noise variance R = σ² (> 0).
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

impl TwoModelArgs {
    fn build(
        &self,
    ) -> anyhow::Result<(
        LinearModel<2, 1>,
        LinearModel<2, 1>,
        Vector2<f64>,
        Matrix2<f64>,
    )> {
        if self.q_wide.partial_cmp(&self.q_narrow) != Some(std::cmp::Ordering::Greater) {
            bail!(
                "--q-wide ({}) must exceed --q-narrow ({})",
                self.q_wide,
                self.q_narrow
            );
        }
        let narrow =
            constant_velocity(self.dt, self.q_narrow, self.r).context("--dt/--q-narrow/--r")?;
        let wide = constant_velocity(self.dt, self.q_wide, self.r).context("--dt/--q-wide/--r")?;
        let (x0, p0) = start(&self.x0, self.p0)?;
        Ok((narrow, wide, x0, p0))
    }
}

#[derive(Args, Debug)]
pub struct DualArgs {
    #[command(flatten)]
    models: TwoModelArgs,
    /// Wald's α = P(output wide | narrow model true), in (0, 1).
    #[arg(long, default_value = "0.01")]
    alpha: f64,
    /// Wald's β = P(output narrow | wide model true), in (0, 1), α + β < 1.
    #[arg(long, default_value = "0.01")]
    beta: f64,
}

#[derive(Args, Debug)]
pub struct ImmArgs {
    #[command(flatten)]
    models: TwoModelArgs,
    /// Probability of switching model between two samples, in (0, 1).
    #[arg(long = "switch-prob", default_value = "0.01")]
    switch_prob: f64,
}

fn start(x0: &[f64], p0: f64) -> anyhow::Result<(Vector2<f64>, Matrix2<f64>)> {
    if x0.len() != 2 {
        bail!(
            "--x0 needs two comma-separated values (amplitude,rate), got {}",
            x0.len()
        );
    }
    if !(p0.is_finite() && p0 > 0.0) {
        bail!("--p0 must be finite and > 0, got {p0}");
    }
    Ok((Vector2::new(x0[0], x0[1]), Matrix2::identity() * p0))
}

#[derive(Serialize)]
struct DualOut {
    x: [f64; 2],
    choice: Choice,
    llr: f64,
    sum: f64,
    decision: Option<Decision>,
    switches: u64,
    x_narrow: [f64; 2],
    x_wide: [f64; 2],
    innovation_narrow: f64,
    innovation_var_narrow: f64,
    innovation_wide: f64,
    innovation_var_wide: f64,
}

#[derive(Serialize)]
struct ImmOut {
    x: [f64; 2],
    p: [[f64; 2]; 2],
    mu: [f64; 2],
    log_likelihood: f64,
}

fn dual(args: DualArgs) -> anyhow::Result<ExitCode> {
    let (narrow, wide, x0, p0) = args.models.build()?;
    let t = WaldThresholds::from_error_rates(args.alpha, args.beta).context("--alpha/--beta")?;
    let mut d = DualFilter::new(narrow, wide, x0, p0, t).context("--x0/--p0")?;
    let mut switches = 0u64;
    jsonl::run(move |input: KalmanIn| {
        let before = d;
        let st = d.step(&Vector1::new(input.y)).inspect_err(|_| d = before)?;
        let (xn, xw) = (d.narrow().state(), d.wide().state());
        let changed = st.decision.is_some_and(|dec| dec.changed);
        let out = DualOut {
            x: [st.x[0], st.x[1]],
            choice: st.choice,
            llr: st.llr,
            sum: d.test().sum(),
            decision: st.decision,
            switches: switches + u64::from(changed),
            x_narrow: [xn[0], xn[1]],
            x_wide: [xw[0], xw[1]],
            innovation_narrow: st.narrow.z[0],
            innovation_var_narrow: st.narrow.s[(0, 0)],
            innovation_wide: st.wide.z[0],
            innovation_var_wide: st.wide.s[(0, 0)],
        };
        // A step whose answer would not be finite is an error line; the filter stays.
        if let Err(e) = jsonl::check_finite(&out) {
            d = before;
            return Err(e.into());
        }
        switches = out.switches;
        Ok(out)
    })
}

fn imm(args: ImmArgs) -> anyhow::Result<ExitCode> {
    let (narrow, wide, x0, p0) = args.models.build()?;
    let p = args.switch_prob;
    if !(p.is_finite() && p > 0.0 && p < 1.0) {
        bail!("--switch-prob must lie in (0, 1), got {p}");
    }
    let pi = Matrix2::new(1.0 - p, p, p, 1.0 - p);
    let mut f =
        Imm::new([narrow, wide], pi, Vector2::new(0.5, 0.5), x0, p0).context("--x0/--p0")?;
    jsonl::run(move |input: KalmanIn| {
        let before = f;
        let st = f.step(&Vector1::new(input.y)).inspect_err(|_| f = before)?;
        let out = ImmOut {
            x: [st.x[0], st.x[1]],
            p: [[st.p[(0, 0)], st.p[(0, 1)]], [st.p[(1, 0)], st.p[(1, 1)]]],
            mu: [st.mu[0], st.mu[1]],
            log_likelihood: st.log_likelihood,
        };
        // A step whose answer would not be finite is an error line; the filter stays.
        if let Err(e) = jsonl::check_finite(&out) {
            f = before;
            return Err(e.into());
        }
        Ok(out)
    })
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
        FilterCmd::Dual(args) => dual(args),
        FilterCmd::Imm(args) => imm(args),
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
        let before = kf;
        let inn = kf
            .step(&Vector1::new(input.y))
            .inspect_err(|_| kf = before)?;
        let x = kf.state();
        let p = kf.covariance();
        // K = P(i|i) Hᵀ R⁻¹ (equal to P(i|i−1) Hᵀ S⁻¹).
        let gain = [p[(0, 0)] / args.r, p[(1, 0)] / args.r];
        let out = KalmanOut {
            x: [x[0], x[1]],
            p: [[p[(0, 0)], p[(0, 1)]], [p[(1, 0)], p[(1, 1)]]],
            innovation: inn.z[0],
            innovation_var: inn.s[(0, 0)],
            nis: inn.nis,
            log_likelihood: inn.log_likelihood(),
            gain,
            step: kf.steps(),
        };
        // A step whose answer overflows is an error line; the filter stays as it was.
        if let Err(e) = jsonl::check_finite(&out) {
            kf = before;
            return Err(e.into());
        }
        Ok(out)
    })
}
