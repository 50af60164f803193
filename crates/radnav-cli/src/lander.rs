//! `radnav lander …`: Part A, the four-beam landing radar.

use crate::jsonl;
use anyhow::{bail, Context};
use clap::{Args, Subcommand, ValueEnum};
use radnav_lander::ambiguity::crt::Ratios;
use radnav_lander::ambiguity::seed::SeedParams;
use radnav_lander::ambiguity::{
    CrtResolver, MlResolver, Observation, Prior, Resolution, Resolver, SeedResolver, Status,
};
use radnav_lander::beams::{BeamSet, DEFAULT_PHI_DEG};
use radnav_lander::surface::{lsq_plane, seed_normal, SeedVariant};
use radnav_lander::velocity::solve_velocity;
use serde::{Deserialize, Serialize};
use std::process::ExitCode;

/// Part A commands.
#[derive(Subcommand, Debug)]
pub enum LanderCmd {
    /// Velocity vector from beam range rates (SPEC A.5), JSON lines in and out.
    ///
    /// Input line: {"beam_range_rates_mps": [V1, V2, V3, V4]}, a lost beam as null.
    /// Output line: {"velocity_mps": [vx, vy, vz], "error_velocity_mps": e,
    /// "residuals_mps": [...], "beams_used": n}.
    ///
    /// null in the output: e with three beams (no redundancy: any three rates fit
    /// exactly), and the residual of a lost beam; nowhere else.
    ///
    /// Input is strict: a key other than "beam_range_rates_mps" and "id" is an error on
    /// that line naming the known ones; "id" (a string or a number) is echoed unchanged
    /// in that line's answer, error objects included. A line that is not valid UTF-8 or
    /// not a JSON object is an error line and the stream goes on. Every number printed is
    /// finite: an answer that would overflow is an error line. Exit code 1 at the end if
    /// any line was an error.
    #[command(after_help = "Example (level descent at 2 m/s, ψ = 70°):\n  \
        echo '{\"beam_range_rates_mps\": [-1.8794, -1.8794, -1.8794, -1.8794]}' | radnav lander velocity --psi-deg 70\n  \
        echo '{\"beam_range_rates_mps\": [-1.8794, null, -1.8794, -1.8794]}' | radnav lander velocity")]
    Velocity(VelocityArgs),
    /// Surface normal and tilt angles from beam slant ranges (SPEC A.6), JSON lines.
    ///
    /// Input line: {"ranges_m": [D1, D2, D3, D4]} (null for a lost beam, `lsq` only).
    /// Output line: {"normal": [nx, ny, nz], "theta_xy_deg": a, "theta_xz_deg": b,
    /// "height_m": h, "planarity": p, "beams_used": n}; the normal is a unit vector toward
    /// the instrument.
    ///
    /// null in the output: p with three beams (no redundancy: a plane fits any three
    /// points); nowhere else.
    ///
    /// Input is strict: a key other than "ranges_m" and "id" is an error on that line
    /// naming the known ones; "id" (a string or a number) is echoed unchanged in that
    /// line's answer, error objects included. A line that is not valid UTF-8 or not a
    /// JSON object is an error line and the stream goes on. Every number printed is
    /// finite: an answer that would overflow is an error line. Exit code 1 at the end if
    /// any line was an error.
    #[command(after_help = "Example (level ground 1000 m below, ψ = 70°):\n  \
        echo '{\"ranges_m\": [1064.178, 1064.178, 1064.178, 1064.178]}' | radnav lander normal --method lsq")]
    Normal(NormalArgs),
    /// Range ambiguity resolution (SPEC A.4), JSON lines in and out.
    ///
    /// Input line: {"residues_m": [B1, B2, ...], "prior_m": D?, "prior_sigma_m": s?,
    /// "sigmas_m": [...]?}. Output line: {"range_m": D, "n": [n1, n2, ...],
    /// "status": "fixed"|"prior"|"held"|"failed", "margin": x, "method": ...} plus
    /// method-specific fields. `held`, `prior` and `failed` are answers (exit 0).
    ///
    /// seed: two frequencies (older first), `prior_m` is D_last, range n1·L1 + B1, margin
    /// |δ_best − δ_second|. crt: margin is the distance (m of residue error) of the
    /// decision from the edge of the guaranteed region, `inside` says whether it lay
    /// inside. ml: margin is the ratio-test statistic; `prior_m` needs `prior_sigma_m`.
    ///
    /// null in the output: "range_m" only when the status is "failed" and there is no
    /// candidate range; "margin" when there is no second candidate to compare with (a
    /// single candidate within the bound, or none); ml's "cost_best" only when "failed"
    /// without a candidate and "cost_second" when there is no second candidate; nowhere
    /// else. Any other value that is not a finite number makes the line an error.
    ///
    /// Input is strict: a key other than "residues_m", "prior_m", "prior_sigma_m",
    /// "sigmas_m" and "id" is an error on that line naming the known ones; "id" (a string
    /// or a number) is echoed unchanged in that line's answer, error objects included. A
    /// line that is not valid UTF-8 or not a JSON object is an error line and the stream
    /// goes on. Every number printed is finite: an answer that would not be is an error
    /// line. Exit code 1 at the end if any line was an error.
    #[command(after_help = "Examples (3000 m, noise-free):\n  \
        echo '{\"residues_m\": [562, 1171]}' | radnav lander resolve --method seed --half-wavelengths-m 2438,1829\n  \
        echo '{\"residues_m\": [562, 1171, 74]}' | radnav lander resolve --method crt --half-wavelengths-m 2438,1829,1463\n  \
        echo '{\"residues_m\": [562, 1171, 74], \"sigmas_m\": [30, 30, 30]}' | radnav lander resolve --method ml --half-wavelengths-m 2438,1829,1463\n  \
        The older k = -1 variant: --k=-1")]
    Resolve(ResolveArgs),
    /// Statistical trial: many descents, error counts with confidence intervals beside the
    /// SPEC A.4 predictions (SPEC A.7); deterministic on any thread count, shardable,
    /// resumable.
    #[command(after_help = "Examples:\n  \
        radnav lander montecarlo --preset paper-2mps --descents 1000 --seed 1 --json\n  \
        radnav lander montecarlo --preset paper-2mps --descents 200000 --seed 1 --checkpoint trial.ckpt --out trial.json\n  \
        radnav lander montecarlo --preset paper-2mps --descents 200000 --seed 1 --shard 0/3 --out part0.json\n  \
        radnav lander merge part0.json part1.json part2.json --json")]
    Montecarlo(crate::lander_trial::MontecarloArgs),
    /// Merge the partial results of `montecarlo --shard I/N --out FILE` into the
    /// single-machine answer.
    Merge(crate::lander_trial::MergeArgs),
    /// Fly a simulated descent and process it (SPEC A.2, A.3, A.7): writes
    /// measurements.csv, estimates.csv, summary.json and the figures (SVG) to --out.
    #[command(after_help = "Examples:\n  \
        radnav lander simulate                       # the default preset paper-2mps, into radnav-out/\n  \
        radnav lander simulate --preset paper-50mps --seed 7 --out runs/50mps --json\n  \
        radnav lander preset paper-2mps > my.toml && radnav lander simulate --scenario my.toml")]
    Simulate(crate::lander_sim::SimulateArgs),
    /// Error analysis and the seed's figures (SPEC A.2, A.4, A.7): `unambiguous-range`
    /// (n_max and the range of every frequency pair and the triple), `success` (failure
    /// probability against noise and altitude, formula beside Monte Carlo for seed, crt
    /// and ml) and `descent` (seed Fig. 1, 3–7 from the 2 m/s and 50 m/s descents).
    #[command(after_help = "Examples:\n  \
        radnav lander analyze unambiguous-range --json\n  \
        radnav lander analyze success --trials 20000 --out analysis/\n  \
        radnav lander analyze descent --seed 1 --out analysis/")]
    Analyze(crate::lander_analyze::AnalyzeArgs),
    /// List the built-in scenarios.
    Presets,
    /// Print a built-in scenario as an editable TOML file.
    Preset(crate::lander_sim::PresetArgs),
}

/// The beam set: the seed's four beams by default.
#[derive(Args, Debug, Clone)]
pub struct BeamArgs {
    /// Beam angle ψ to the plane OYZ, degrees, each in (0, 90): one value for all beams, or
    /// one per beam (comma-separated).
    #[arg(
        long = "psi-deg",
        value_delimiter = ',',
        default_value = "70",
        allow_negative_numbers = true
    )]
    psi_deg: Vec<f64>,
    /// Beam azimuths φ in the OYZ plane, degrees, one per beam (comma-separated); default
    /// the seed's 135,45,-45,-135. Negative values need the `--phi-deg=…` form.
    #[arg(long = "phi-deg", value_delimiter = ',', allow_negative_numbers = true)]
    phi_deg: Option<Vec<f64>>,
}

impl BeamArgs {
    /// Build the beam set, with an error that names the flag.
    pub fn beam_set(&self) -> anyhow::Result<BeamSet> {
        let phi: Vec<f64> = self
            .phi_deg
            .clone()
            .unwrap_or_else(|| DEFAULT_PHI_DEG.to_vec());
        let psi: Vec<f64> = match self.psi_deg.len() {
            1 => vec![self.psi_deg[0]; phi.len()],
            n if n == phi.len() => self.psi_deg.clone(),
            n => bail!(
                "--psi-deg has {n} values but there are {} beams (--phi-deg)",
                phi.len()
            ),
        };
        if phi.len() < 3 {
            bail!("--phi-deg: {} beam(s), at least 3 needed", phi.len());
        }
        if let Some(bad) = psi.iter().find(|x| !x.is_finite()) {
            bail!("--psi-deg: beam angles must be finite, got {bad}");
        }
        if let Some(bad) = phi.iter().find(|x| !x.is_finite()) {
            bail!("--phi-deg: beam angles must be finite, got {bad}");
        }
        // The scenario loader's check (instrument.psi_deg): a beam at or beyond the plane
        // OYZ, or along OX, does not look at the ground below.
        if let Some(bad) = psi.iter().find(|x| !(0.0 < **x && **x < 90.0)) {
            bail!("--psi-deg: each ψ must be in (0, 90)°, got {bad}");
        }
        let angles: Vec<(f64, f64)> = psi
            .iter()
            .zip(&phi)
            .map(|(p, f)| (p.to_radians(), f.to_radians()))
            .collect();
        BeamSet::new(&angles).context("--psi-deg/--phi-deg")
    }
}

#[derive(Args, Debug)]
pub struct VelocityArgs {
    #[command(flatten)]
    beams: BeamArgs,
}

#[derive(Copy, Clone, Debug, ValueEnum)]
enum NormalMethod {
    /// The seed's averaged cross products, corrected triangle list (SPEC A.6).
    Seed,
    /// The seed's printed triangle list (n_214 in place of n_213).
    SeedLiteral,
    /// Least-squares plane fit; gives the height above the plane too.
    Lsq,
}

#[derive(Args, Debug)]
pub struct NormalArgs {
    #[command(flatten)]
    beams: BeamArgs,
    /// Estimator of the normal.
    #[arg(long, value_enum, default_value = "seed")]
    method: NormalMethod,
}

#[derive(Copy, Clone, Debug, ValueEnum)]
enum ResolveMethod {
    /// The seed's scan over candidates, two frequencies (SPEC A.4 a).
    Seed,
    /// Closed-form robust CRT (SPEC A.4 b), two or more frequencies.
    Crt,
    /// Joint maximum likelihood with prior and integrity test (SPEC A.4 c).
    Ml,
}

#[derive(Args, Debug)]
pub struct ResolveArgs {
    /// Resolution method.
    #[arg(long, value_enum)]
    method: ResolveMethod,
    /// Half-wavelengths L_i, m, comma-separated, in the order of the residues (seed: the
    /// older measurement first).
    #[arg(long = "half-wavelengths-m", value_delimiter = ',', required = true)]
    half_wavelengths_m: Vec<f64>,
    /// Range bound D̃, m. It must lie below the unambiguous range of the half-wavelengths
    /// (where all their residues repeat: 7315 m for 2438,1829); a bound at or past it, as
    /// with equal half-wavelengths, is refused at start-up. ml accepts sigmas in
    /// [1e-6, 1e9] m.
    #[arg(long = "max-range-m", default_value_t = SeedParams::PAPER.max_range_m)]
    max_range_m: f64,
    /// seed: the integer k ≥ -1 (write negative values as --k=-1).
    #[arg(long, default_value_t = SeedParams::PAPER.k, allow_negative_numbers = true)]
    k: i64,
    /// seed: the margin Δ in (0, 1).
    #[arg(long, default_value_t = SeedParams::PAPER.delta)]
    delta: f64,
    /// crt: integer ratios Γ_i of the half-wavelengths (default: found from the values,
    /// e.g. 20,15,12 for the seed's triple).
    #[arg(long, value_delimiter = ',')]
    ratios: Option<Vec<i64>>,
    /// ml: failure rate of the integrity (ratio) test: fixed only when the posterior
    /// probability of a wrong integer vector is at most this.
    #[arg(long = "failure-rate", default_value_t = radnav_lander::ambiguity::ml::DEFAULT_FAILURE_RATE)]
    failure_rate: f64,
    /// ml: relative residue sigma used when a line gives no `sigmas_m`
    /// (σ_i = σ_rel·max(D, --sigma-min-range-m), SPEC A.3 relative noise).
    #[arg(long = "sigma-rel", default_value_t = radnav_lander::ambiguity::ml::DEFAULT_SIGMA_REL)]
    sigma_rel: f64,
    /// ml: the smallest range the relative sigma is applied to, m.
    #[arg(long = "sigma-min-range-m", default_value_t = radnav_lander::ambiguity::ml::DEFAULT_MIN_SIGMA_RANGE_M)]
    sigma_min_range_m: f64,
}

#[derive(Deserialize)]
struct ResolveIn {
    residues_m: Vec<f64>,
    #[serde(default)]
    prior_m: Option<f64>,
    #[serde(default)]
    prior_sigma_m: Option<f64>,
    #[serde(default)]
    sigmas_m: Option<Vec<f64>>,
}

#[derive(Serialize)]
struct ResolveOut {
    /// `None` (null) only when the status is `failed` with no candidate.
    range_m: Option<f64>,
    n: Vec<i64>,
    status: &'static str,
    /// `None` (null) when there is no second candidate to compare with (a single
    /// candidate within the bound, or none).
    margin: Option<f64>,
    method: &'static str,
    /// crt: whether the decision lay inside the guaranteed region.
    #[serde(skip_serializing_if = "Option::is_none")]
    inside: Option<bool>,
    /// crt: the guaranteed bound τ − μ on every residue error, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    bound_m: Option<f64>,
    /// ml: costs of the best and second-best integer vectors; each null when there is no
    /// such candidate (absent for the other methods).
    #[serde(skip_serializing_if = "Option::is_none")]
    cost_best: Option<Option<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    cost_second: Option<Option<f64>>,
    /// ml: posterior probability that the best vector is wrong.
    #[serde(skip_serializing_if = "Option::is_none")]
    p_wrong: Option<f64>,
}

#[derive(Deserialize)]
struct VelocityIn {
    beam_range_rates_mps: Vec<Option<f64>>,
}

#[derive(Serialize)]
struct VelocityOut {
    velocity_mps: [f64; 3],
    /// `None` (null) with three beams: no redundancy.
    error_velocity_mps: Option<f64>,
    /// `None` (null) for a lost beam.
    residuals_mps: Vec<Option<f64>>,
    beams_used: usize,
}

#[derive(Deserialize)]
struct NormalIn {
    ranges_m: Vec<Option<f64>>,
}

#[derive(Serialize)]
struct NormalOut {
    normal: [f64; 3],
    theta_xy_deg: f64,
    theta_xz_deg: f64,
    height_m: f64,
    /// `None` (null) with three beams: no redundancy, a plane fits any three points.
    planarity: Option<f64>,
    method: &'static str,
    beams_used: usize,
}

pub fn run(cmd: LanderCmd) -> anyhow::Result<ExitCode> {
    match cmd {
        LanderCmd::Velocity(args) => {
            let beams = args.beams.beam_set()?;
            jsonl::run(|inp: VelocityIn| {
                let s = solve_velocity(&beams, &inp.beam_range_rates_mps)?;
                Ok(VelocityOut {
                    velocity_mps: s.velocity_mps.to_array(),
                    error_velocity_mps: s.error_velocity_mps,
                    residuals_mps: s.residuals_mps,
                    beams_used: s.beams_used,
                })
            })
        }
        LanderCmd::Normal(args) => {
            let beams = args.beams.beam_set()?;
            let method = args.method;
            jsonl::run(|inp: NormalIn| {
                let (est, name) = match method {
                    NormalMethod::Seed => (
                        seed_normal(&beams, &inp.ranges_m, SeedVariant::Corrected)?,
                        "seed",
                    ),
                    NormalMethod::SeedLiteral => (
                        seed_normal(&beams, &inp.ranges_m, SeedVariant::Literal)?,
                        "seed-literal",
                    ),
                    NormalMethod::Lsq => (lsq_plane(&beams, &inp.ranges_m)?, "lsq"),
                };
                let beams_used = inp.ranges_m.iter().flatten().count();
                Ok(NormalOut {
                    normal: est.normal.to_array(),
                    theta_xy_deg: est.theta_xy_rad.to_degrees(),
                    theta_xz_deg: est.theta_xz_rad.to_degrees(),
                    height_m: est.height_m,
                    planarity: (beams_used > 3).then_some(est.planarity),
                    method: name,
                    beams_used,
                })
            })
        }
        LanderCmd::Resolve(args) => run_resolve(&args),
        LanderCmd::Montecarlo(args) => crate::lander_trial::run_montecarlo(&args),
        LanderCmd::Merge(args) => crate::lander_trial::run_merge(&args),
        LanderCmd::Simulate(args) => crate::lander_sim::run_simulate(&args),
        LanderCmd::Analyze(args) => crate::lander_analyze::run_analyze(&args),
        LanderCmd::Presets => crate::lander_sim::run_presets(),
        LanderCmd::Preset(args) => crate::lander_sim::run_preset(&args),
    }
}

/// A resolver's construction error, naming the command's flag of a refused parameter.
fn resolve_error(e: radnav_lander::ambiguity::AmbiguityError) -> anyhow::Error {
    crate::params::lander_error(e, crate::params::resolve_flag)
}

fn run_resolve(args: &ResolveArgs) -> anyhow::Result<ExitCode> {
    let l = &args.half_wavelengths_m;
    match args.method {
        ResolveMethod::Seed => {
            if l.len() != 2 {
                bail!(
                    "--method seed takes exactly two half-wavelengths (older, newer), got {}",
                    l.len()
                );
            }
            let r = SeedResolver::new(l[0], l[1], args.k, args.max_range_m, args.delta)
                .map_err(resolve_error)
                .context("--method seed")?
                .with_bucket_table(radnav_lander::ambiguity::seed::DEFAULT_BUCKETS);
            jsonl::run(|inp: ResolveIn| {
                let res = r.resolve(&resolve_obs(&inp)?)?;
                resolve_out(&res, "seed")
            })
        }
        ResolveMethod::Crt => {
            let r = match &args.ratios {
                Some(g) => Ratios::from_gamma(l, g)
                    .and_then(|g| CrtResolver::with_ratios(l, g, args.max_range_m)),
                None => CrtResolver::new(l, args.max_range_m),
            }
            .map_err(resolve_error)
            .context("--method crt")?;
            let bound = r.guaranteed_bound_m();
            jsonl::run(|inp: ResolveIn| {
                let (res, inside) = r.resolve_detailed(&resolve_obs(&inp)?)?;
                Ok(ResolveOut {
                    inside: Some(inside),
                    bound_m: Some(bound),
                    ..resolve_out(&res, "crt")?
                })
            })
        }
        ResolveMethod::Ml => {
            let r = MlResolver::new(l, args.max_range_m)
                .and_then(|r| r.with_failure_rate(args.failure_rate))
                .and_then(|r| r.with_relative_sigma(args.sigma_rel, args.sigma_min_range_m))
                .map_err(resolve_error)
                .context("--method ml")?;
            jsonl::run(|inp: ResolveIn| {
                if inp.prior_m.is_some() && inp.prior_sigma_m.is_none() {
                    bail!("ml needs prior_sigma_m with prior_m");
                }
                let det = r.resolve_detailed(&resolve_obs(&inp)?)?;
                let base = resolve_out(&det.resolution, "ml")?;
                let failed = det.resolution.status == Status::Failed;
                Ok(ResolveOut {
                    cost_best: Some(absent_if(det.cost_best, failed, "cost_best")?),
                    cost_second: Some(absent_if(
                        det.cost_second,
                        det.cost_second == f64::INFINITY,
                        "cost_second",
                    )?),
                    p_wrong: Some(det.p_wrong),
                    ..base
                })
            })
        }
    }
}

/// The library observation of one input line (the prior's sigma defaults to 0 for
/// methods that ignore it; `ml` checks it is given).
fn resolve_obs(inp: &ResolveIn) -> anyhow::Result<Observation<'_>> {
    if inp.prior_sigma_m.is_some() && inp.prior_m.is_none() {
        bail!("prior_sigma_m given without prior_m");
    }
    Ok(Observation {
        residues_m: &inp.residues_m,
        sigmas_m: inp.sigmas_m.as_deref(),
        prior: inp.prior_m.map(|d| Prior {
            range_m: d,
            sigma_m: inp.prior_sigma_m.unwrap_or(0.0),
        }),
    })
}

/// The common output fields of a resolution. `range_m` is null only for a `failed`
/// resolution without a candidate and `margin` only when there is no second candidate
/// (the resolvers' +∞) or, for `failed`, no candidate at all; any other non-finite value
/// is an error, never an answer.
fn resolve_out(res: &Resolution, method: &'static str) -> anyhow::Result<ResolveOut> {
    let failed = res.status == Status::Failed;
    Ok(ResolveOut {
        range_m: absent_if(res.range_m, failed, "range_m")?,
        n: res.n().to_vec(),
        status: res.status.as_str(),
        margin: absent_if(
            res.margin,
            res.margin == f64::INFINITY || (failed && res.margin.is_nan()),
            "margin",
        )?,
        method,
        inside: None,
        bound_m: None,
        cost_best: None,
        cost_second: None,
        p_wrong: None,
    })
}

/// `Some(x)` for a finite `x`; `None` for a non-finite one where the output defines null
/// (`absent_ok`); an error naming the field otherwise.
fn absent_if(x: f64, absent_ok: bool, field: &str) -> anyhow::Result<Option<f64>> {
    if x.is_finite() {
        Ok(Some(x))
    } else if absent_ok {
        Ok(None)
    } else {
        bail!("{field} is {x}: the resolution is not a finite number (degenerate input)")
    }
}
