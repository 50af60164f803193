//! `radnav transit …`: Part B, the three-beam transit radar.

use crate::jsonl;
use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use radnav_transit::errors::{
    closed_form_derived_covariance, closed_form_param_covariance, derived_values,
    lsq_derived_covariance, sigmas, Reference,
};
use radnav_transit::geometry::{BeamOffsets, CrossingTimes};
use radnav_transit::lsq::{solve_lsq, LsqOptions};
use radnav_transit::solve::{check_closure, closed_form, inclination_rad, ChannelPair};
use radnav_transit::topocentric::{Site, Station};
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
    ///
    /// With --sigma-t-s S (or an input field "sigmas_t_s": [6 values]) the line also has
    /// "sigma": the closed form's 1-σ errors by Jacobian propagation, and "lsq": the
    /// weighted least-squares fit of all six times (l_mps, m_mps, offset_m, r_m, t_ca_s,
    /// x0_m, y0_m, t0_s, v_f_mps, mu_deg), "covariance" of (l, m, offset, R) in
    /// "covariance_order", its own "sigma", "chi2" (1 degree of freedom), "p_value" and
    /// "consistent" (p_value ≥ --alpha).
    ///
    /// With the station options (--site-lat-deg, --site-lon-deg, --site-height-m,
    /// --axis-az-deg, --axis-el-deg) and input fields "slant_range_m" and
    /// "radial_velocity_mps" (range rate, positive receding), the line also has
    /// "topocentric" (SPEC B.3): the closed-form state at "epoch_s" (input field, default
    /// t0_s) as position_enu_m, velocity_enu_mps, azimuth_deg, elevation_deg, range_m,
    /// position_ecef_m, velocity_ecef_mps; with a timing sigma also their 1-σ errors
    /// (optional input fields "sigma_range_m", "sigma_radial_velocity_mps", default 0).
    ///
    /// Input is strict: a key other than the input fields named above and "id" is an
    /// error on that line naming the known ones; "id" (a string or a number) is echoed
    /// unchanged in that line's answer, error objects included. A line that is not valid
    /// UTF-8 or not a JSON object is an error line and the stream goes on. Every number
    /// printed is finite: an answer that would not be (overflow, a degenerate fit) is an
    /// error line; the output has no null (absent optional parts are left out). Exit code
    /// 1 at the end if any line was an error.
    #[command(after_help = "Example (track along OX at 1000 m/s, R = 800 m):\n  \
        echo '{\"times_s\": [-0.341619, 1.141619, -0.341619, 1.141619, -1.141619, 0.341619]}' | radnav transit solve --a-m 300 --b-m 400\n  \
        Negative option values need the --flag=value form: --x0-m=-100")]
    Solve(SolveArgs),
    /// Simulate a pass (SPEC B.5): writes echoes.csv (t_s, ch1, ch2, ch3) and truth.json.
    #[command(
        after_help = "Example:\n  radnav transit simulate --preset paper --seed 7 --out /tmp/pass"
    )]
    Simulate(crate::transit_sim::SimulateArgs),
    /// Process an echoes.csv (SPEC B.6-B.7): threshold, filter, crossing times, track.
    #[command(
        after_help = "Example:\n  radnav transit process /tmp/pass/echoes.csv --a-m 4000 --b-m 4000 --threshold 0.5 --filter dual --json --plot"
    )]
    Process(crate::transit_sim::ProcessArgs),
    /// Simulate and process N passes with every filter choice; error statistics.
    ///
    /// Per filter also the calibration of the reported σ: the RMS and mean of
    /// z = (estimate − truth)/σ for the crossing times, V_f, μ and R, and the NEES of
    /// (l, m, R); each filter's RMS error over the Cramér–Rao bound of the pass
    /// (docs/transit-crb.md). `raw` is uncalibrated (no σ, so no z; JSON: an `uncalibrated` reason).
    #[command(
        after_help = "Example:\n  radnav transit montecarlo --preset paper --passes 100 --seed 1 --json"
    )]
    Montecarlo(crate::transit_sim::MonteCarloArgs),
    /// The seed's error analysis (SPEC B.8): sensitivity | beamwidth | threshold |
    /// filters | interpolation — a figure, a CSV and JSON rows per study.
    #[command(
        after_help = "Examples:\n  radnav transit analyze beamwidth --json\n  radnav transit analyze filters --passes 100 --out /tmp/analysis"
    )]
    Analyze(crate::transit_analyze::AnalyzeArgs),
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
    /// Standard deviation of each crossing time, seconds: adds error propagation and the
    /// least-squares solution with covariance and χ².
    #[arg(long = "sigma-t-s")]
    sigma_t_s: Option<f64>,
    /// Significance level of the χ² consistency flag.
    #[arg(long = "alpha", default_value = "0.001")]
    alpha: f64,
    /// Station latitude (WGS84, degrees): enables the topocentric output.
    #[arg(long = "site-lat-deg", allow_negative_numbers = true, requires_all = ["site_lon_deg", "axis_az_deg", "axis_el_deg"])]
    site_lat_deg: Option<f64>,
    /// Station longitude, degrees east.
    #[arg(long = "site-lon-deg", allow_negative_numbers = true)]
    site_lon_deg: Option<f64>,
    /// Station height above the WGS84 ellipsoid, metres.
    #[arg(
        long = "site-height-m",
        default_value = "0",
        allow_negative_numbers = true
    )]
    site_height_m: f64,
    /// Radio-axis azimuth, degrees from north toward east.
    #[arg(long = "axis-az-deg", allow_negative_numbers = true)]
    axis_az_deg: Option<f64>,
    /// Radio-axis elevation, degrees.
    #[arg(long = "axis-el-deg", allow_negative_numbers = true)]
    axis_el_deg: Option<f64>,
}

#[derive(Deserialize)]
struct SolveIn {
    times_s: Vec<f64>,
    radial_velocity_mps: Option<f64>,
    sigmas_t_s: Option<Vec<f64>>,
    slant_range_m: Option<f64>,
    epoch_s: Option<f64>,
    sigma_range_m: Option<f64>,
    sigma_radial_velocity_mps: Option<f64>,
}

/// The object's state in the station's frames (SPEC B.3).
#[derive(Serialize)]
struct TopoOut {
    epoch_s: f64,
    position_enu_m: [f64; 3],
    velocity_enu_mps: [f64; 3],
    azimuth_deg: f64,
    elevation_deg: f64,
    range_m: f64,
    position_ecef_m: [f64; 3],
    velocity_ecef_mps: [f64; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    sigma_position_enu_m: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    sigma_velocity_enu_mps: Option<[f64; 3]>,
}

/// 1-σ errors of the derived quantities (SPEC B.2); the solved coordinate of the
/// reference point is `y0_m` for pair 1-2 and `x0_m` for pair 2-3.
#[derive(Serialize)]
struct SigmaOut {
    v_f_mps: f64,
    mu_deg: f64,
    r_m: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    x0_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    y0_m: Option<f64>,
    t0_s: f64,
}

impl SigmaOut {
    fn new(sd: [f64; 5], pair: ChannelPair) -> Self {
        let (x0_m, y0_m) = match pair {
            ChannelPair::OneTwo => (None, Some(sd[3])),
            ChannelPair::TwoThree => (Some(sd[3]), None),
        };
        Self {
            v_f_mps: sd[0],
            mu_deg: sd[1].to_degrees(),
            r_m: sd[2],
            x0_m,
            y0_m,
            t0_s: sd[4],
        }
    }
}

#[derive(Serialize)]
struct LsqOut {
    l_mps: f64,
    m_mps: f64,
    offset_m: f64,
    r_m: f64,
    t_ca_s: f64,
    x0_m: f64,
    y0_m: f64,
    t0_s: f64,
    v_f_mps: f64,
    mu_deg: f64,
    covariance_order: [&'static str; 4],
    covariance: [[f64; 4]; 4],
    sigma: SigmaOut,
    residuals_s: [f64; 6],
    chi2: f64,
    dof: usize,
    p_value: f64,
    consistent: bool,
    iterations: usize,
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
    #[serde(skip_serializing_if = "Option::is_none")]
    sigma: Option<SigmaOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    lsq: Option<LsqOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    topocentric: Option<TopoOut>,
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

/// A library error of `radnav transit solve`, naming the flag or input field of a refused
/// parameter.
fn solve_error(e: impl Into<radnav_transit::Error>) -> anyhow::Error {
    crate::params::transit_error(e, crate::params::transit_solve_flag)
}

pub fn run(cmd: TransitCmd) -> anyhow::Result<ExitCode> {
    match cmd {
        TransitCmd::Simulate(args) => crate::transit_sim::simulate(args),
        TransitCmd::Process(args) => crate::transit_sim::process_cmd(args),
        TransitCmd::Montecarlo(args) => crate::transit_sim::montecarlo_cmd(args),
        TransitCmd::Analyze(args) => crate::transit_analyze::run(args),
        TransitCmd::Solve(args) => {
            let offsets = BeamOffsets::new(args.a_m, args.b_m).map_err(solve_error)?;
            if !(args.x0_m.is_finite() && args.y0_m.is_finite()) {
                bail!("--x0-m and --y0-m must be finite");
            }
            if args.closure_tol.is_nan() || args.closure_tol < 0.0 {
                bail!("--closure-tol must be ≥ 0, got {}", args.closure_tol);
            }
            if let Some(s) = args.sigma_t_s {
                if !(s.is_finite() && s > 0.0) {
                    bail!("--sigma-t-s must be positive and finite, got {s}");
                }
            }
            if !(args.alpha > 0.0 && args.alpha < 1.0) {
                bail!("--alpha must be in (0, 1), got {}", args.alpha);
            }
            let station = match (args.site_lat_deg, args.site_lon_deg, args.axis_az_deg, args.axis_el_deg) {
                (Some(lat), Some(lon), Some(az), Some(el)) => Some(
                    Station::new(
                        Site {
                            latitude_deg: lat,
                            longitude_deg: lon,
                            height_m: args.site_height_m,
                        },
                        az,
                        el,
                    )
                    .map_err(solve_error)
                    .context("station")?,
                ),
                (None, None, None, None) => None,
                _ => bail!("the topocentric output needs all of --site-lat-deg, --site-lon-deg, --axis-az-deg, --axis-el-deg"),
            };
            jsonl::run(|inp: SolveIn| {
                let times = times6(&inp.times_s)?;
                let sol = closed_form(offsets, times, args.x0_m, args.y0_m).map_err(solve_error)?;
                let sigma_t: Option<[f64; 6]> = match (&inp.sigmas_t_s, args.sigma_t_s) {
                    (Some(v), _) => Some(v.as_slice().try_into().map_err(|_| {
                        anyhow::anyhow!("sigmas_t_s must hold 6 values, got {}", v.len())
                    })?),
                    (None, Some(s)) => Some([s; 6]),
                    (None, None) => None,
                };
                let (sigma, lsq) = match sigma_t {
                    None => {
                        check_closure(&sol, times, args.closure_tol)?;
                        (None, None)
                    }
                    Some(st) => {
                        let cov = closed_form_derived_covariance(offsets, &sol, st)
                            .map_err(solve_error)?;
                        let reference = Reference::for_pair(sol.pair, args.x0_m, args.y0_m);
                        let ls = solve_lsq(offsets, times, st, LsqOptions::default())
                            .map_err(solve_error)
                            .context("least squares")?;
                        let y = derived_values(&ls.track, ls.r_m, reference)?;
                        let point = match reference {
                            Reference::AtX(x) => (x, y[3]),
                            Reference::AtY(yy) => (y[3], yy),
                        };
                        let ls_cov = lsq_derived_covariance(&ls, reference)?;
                        let th = ls.params();
                        let c = ls.covariance;
                        let out = LsqOut {
                            l_mps: th[0],
                            m_mps: th[1],
                            offset_m: th[2],
                            r_m: th[3],
                            t_ca_s: th[4],
                            x0_m: point.0,
                            y0_m: point.1,
                            t0_s: y[4],
                            v_f_mps: y[0],
                            mu_deg: y[1].to_degrees(),
                            covariance_order: ["l_mps", "m_mps", "offset_m", "r_m"],
                            covariance: std::array::from_fn(|i| std::array::from_fn(|j| c[i][j])),
                            sigma: SigmaOut::new(sigmas(&ls_cov), sol.pair),
                            residuals_s: ls.residuals_s,
                            chi2: ls.chi2,
                            dof: ls.dof,
                            p_value: ls.p_value,
                            consistent: ls.p_value >= args.alpha,
                            iterations: ls.iterations,
                        };
                        (Some(SigmaOut::new(sigmas(&cov), sol.pair)), Some(out))
                    }
                };
                let gamma_deg = match inp.radial_velocity_mps {
                    Some(vd) => Some(
                        inclination_rad(sol.v_f_mps(), vd)
                            .map_err(solve_error)?
                            .to_degrees(),
                    ),
                    None => None,
                };
                let topocentric = match (&station, inp.slant_range_m) {
                    (Some(st), Some(d)) => {
                        let vd = inp.radial_velocity_mps.ok_or_else(|| {
                            anyhow::anyhow!("the topocentric output needs radial_velocity_mps")
                        })?;
                        let epoch = inp.epoch_s.unwrap_or(sol.t0_s);
                        let s = st.track_state(&sol.track, epoch, d, vd).map_err(solve_error)?;
                        let (sp, sv) = match sigma_t {
                            Some(stt) => {
                                let cth = closed_form_param_covariance(offsets, &sol, stt).map_err(solve_error)?;
                                let c = st.track_state_covariance(
                                    &sol.track,
                                    epoch,
                                    &cth,
                                    d,
                                    inp.sigma_range_m.unwrap_or(0.0),
                                    inp.sigma_radial_velocity_mps.unwrap_or(0.0),
                                )
                                .map_err(solve_error)?;
                                let sd = sigmas(&c);
                                (Some([sd[0], sd[1], sd[2]]), Some([sd[3], sd[4], sd[5]]))
                            }
                            None => (None, None),
                        };
                        Some(TopoOut {
                            epoch_s: epoch,
                            position_enu_m: s.position_enu_m.to_array(),
                            velocity_enu_mps: s.velocity_enu_mps.to_array(),
                            azimuth_deg: s.azimuth_rad.to_degrees(),
                            elevation_deg: s.elevation_rad.to_degrees(),
                            range_m: s.range_m,
                            position_ecef_m: s.position_ecef_m.to_array(),
                            velocity_ecef_mps: s.velocity_ecef_mps.to_array(),
                            sigma_position_enu_m: sp,
                            sigma_velocity_enu_mps: sv,
                        })
                    }
                    (None, Some(_)) => bail!("slant_range_m given but no station: pass --site-lat-deg, --site-lon-deg, --axis-az-deg, --axis-el-deg"),
                    (_, None) => None,
                };
                Ok(SolveOut {
                    l_mps: sol.l_mps(),
                    m_mps: sol.m_mps(),
                    x0_m: sol.point_m.x + 0.0, // no "-0"
                    y0_m: sol.point_m.y + 0.0,
                    t0_s: sol.t0_s,
                    r_m: sol.r_m,
                    v_f_mps: sol.v_f_mps(),
                    mu_deg: sol.mu_rad().to_degrees(),
                    offset_m: sol.track.offset_m(),
                    pair: sol.pair.name(),
                    closure_s: sol.closure_s,
                    gamma_deg,
                    sigma,
                    lsq,
                    topocentric,
                })
            })
        }
    }
}
