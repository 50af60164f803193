//! The outputs of `radnav lander simulate`: a [`DescentSink`] that writes the CSV files,
//! accumulates error statistics by altitude band and keeps what the figures need; then
//! [`SimulationOutput::finish`] writes the figures (SVG) and `summary.json`.

use crate::lander::descent_csv::{
    write_estimate, write_measurement, ESTIMATE_HEADER, MEASUREMENT_HEADER,
};
use crate::lander::scenario::Scenario;
use crate::svg::{Plot, Series, Style};
use radnav_lander::descent::{
    CycleRecord, Descent, DescentOutcome, DescentSink, SlotRecord, SlotStatus,
};
use radnav_lander::noise::RangeNoise;
use radnav_lander::schedule::Schedule;
use serde_json::{json, Value};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Altitude band edges (m) of the summary statistics; the last band is open.
pub const BAND_EDGES_M: [f64; 9] = [
    0.0, 50.0, 100.0, 200.0, 600.0, 1000.0, 2000.0, 3000.0, 4000.0,
];

/// Streaming moments of one quantity.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    /// Count.
    pub n: u64,
    sum: f64,
    sum_sq: f64,
    max_abs: f64,
}

impl Moments {
    /// Add one value.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum_sq += x * x;
        self.max_abs = self.max_abs.max(x.abs());
    }
    /// Mean (NaN when empty).
    pub fn mean(&self) -> f64 {
        self.sum / self.n as f64
    }
    /// Root mean square (NaN when empty).
    pub fn rms(&self) -> f64 {
        (self.sum_sq / self.n as f64).sqrt()
    }
    /// JSON object {n, mean, rms, max_abs} (nulls when empty).
    pub fn to_json(&self) -> Value {
        if self.n == 0 {
            return json!({"n": 0, "mean": null, "rms": null, "max_abs": null});
        }
        json!({"n": self.n, "mean": self.mean(), "rms": self.rms(), "max_abs": self.max_abs})
    }
}

/// Statistics of one altitude band.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BandStats {
    /// Slots in the band.
    pub slots: u64,
    /// Resolved slots.
    pub resolved: u64,
    /// Wrong integers.
    pub resolution_errors: u64,
    /// Range error (range − true), correctly resolved slots, m.
    pub range_error_m: Moments,
    /// Relative range error, correctly resolved slots.
    pub range_error_rel: Moments,
    /// The noise model's σ of the same slots (RMS is the expected range-error RMS), m.
    pub noise_sigma_m: Moments,
    /// Velocity error components, m/s.
    pub velocity_error_mps: [Moments; 3],
    /// θ_xy, θ_xz errors, degrees.
    pub angle_error_deg: [Moments; 2],
    /// Height error, m.
    pub height_error_m: Moments,
}

fn band_of(alt: f64) -> usize {
    BAND_EDGES_M.iter().rposition(|e| alt >= *e).unwrap_or(0)
}

/// Points kept for the figures (altitude, value).
#[derive(Debug, Default)]
struct FigureData {
    range: Vec<(f64, f64)>,
    truth: Vec<(f64, f64)>,
    error: Vec<(f64, f64)>,
    rel_error_pct: Vec<(f64, f64)>,
    sigma: Vec<(f64, f64)>,
    wrong_range: Vec<(f64, f64)>,
    wrong_error: Vec<(f64, f64)>,
    v_err: [Vec<(f64, f64)>; 3],
    a_err: [Vec<(f64, f64)>; 2],
}

/// The output sink of a simulated descent.
pub struct SimulationOutput {
    dir: PathBuf,
    meas: BufWriter<File>,
    est: BufWriter<File>,
    carrier_hz: f64,
    noise: RangeNoise,
    bands: Vec<BandStats>,
    overall: BandStats,
    fig: FigureData,
    io_error: Option<io::Error>,
}

impl SimulationOutput {
    /// Create `dir` (if needed) and open the CSV files in it.
    pub fn create(dir: &Path, descent: &Descent, carrier_hz: f64) -> io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let mut meas = BufWriter::new(File::create(dir.join("measurements.csv"))?);
        let mut est = BufWriter::new(File::create(dir.join("estimates.csv"))?);
        writeln!(meas, "{MEASUREMENT_HEADER}")?;
        writeln!(est, "{ESTIMATE_HEADER}")?;
        Ok(Self {
            dir: dir.to_path_buf(),
            meas,
            est,
            carrier_hz,
            noise: descent.params().noise.range,
            bands: vec![BandStats::default(); BAND_EDGES_M.len()],
            overall: BandStats::default(),
            fig: FigureData::default(),
            io_error: None,
        })
    }

    fn note(&mut self, r: io::Result<()>) {
        if let (Err(e), None) = (r, &self.io_error) {
            self.io_error = Some(e);
        }
    }
}

impl DescentSink for SimulationOutput {
    fn slot(&mut self, r: &SlotRecord) {
        let res = write_measurement(&mut self.meas, r, self.carrier_hz);
        self.note(res);
        let alt = r.altitude_m;
        let b = band_of(alt);
        let sigma = r
            .true_range_m
            .map(|d| self.noise.sigma_m(d, r.half_wavelength_m));
        for st in [&mut self.bands[b], &mut self.overall] {
            st.slots += 1;
            if let (Some(range), Some(truth)) = (r.range_m, r.true_range_m) {
                st.resolved += 1;
                if r.resolution_error {
                    st.resolution_errors += 1;
                } else {
                    st.range_error_m.push(range - truth);
                    st.range_error_rel.push((range - truth) / truth);
                    if let Some(s) = sigma {
                        st.noise_sigma_m.push(s);
                    }
                }
            }
        }
        if let Some(t) = r.true_range_m {
            if r.beam == 0 {
                self.fig.truth.push((alt, t));
                if let Some(s) = sigma {
                    self.fig.sigma.push((alt, s));
                }
            }
        }
        if let (Some(range), Some(truth)) = (r.range_m, r.true_range_m) {
            if r.resolution_error {
                self.fig.wrong_range.push((alt, range));
                self.fig.wrong_error.push((alt, range - truth));
            } else {
                self.fig.range.push((alt, range));
                self.fig.error.push((alt, range - truth));
                self.fig
                    .rel_error_pct
                    .push((alt, 100.0 * (range - truth) / truth));
            }
        }
    }

    fn cycle(&mut self, c: &CycleRecord) {
        let res = write_estimate(&mut self.est, c);
        self.note(res);
        let alt = c.altitude_m;
        let b = band_of(alt);
        let tv = c.true_velocity_mps.to_array();
        let ve = c.velocity_mps.map(|v| {
            let v = v.to_array();
            [v[0] - tv[0], v[1] - tv[1], v[2] - tv[2]]
        });
        let ae = match (c.surface, c.true_angles_rad()) {
            (Some(s), Some((a, b))) => Some([
                (s.theta_xy_rad - a).to_degrees(),
                (s.theta_xz_rad - b).to_degrees(),
            ]),
            _ => None,
        };
        let he = match (c.surface, c.true_height_m) {
            (Some(s), Some(h)) => Some(s.height_m - h),
            _ => None,
        };
        for st in [&mut self.bands[b], &mut self.overall] {
            if let Some(e) = ve {
                for (m, x) in st.velocity_error_mps.iter_mut().zip(e) {
                    m.push(x);
                }
            }
            if let Some(e) = ae {
                for (m, x) in st.angle_error_deg.iter_mut().zip(e) {
                    m.push(x);
                }
            }
            if let Some(e) = he {
                st.height_error_m.push(e);
            }
        }
        if let Some(e) = ve {
            for (k, x) in e.iter().enumerate() {
                self.fig.v_err[k].push((alt, *x));
            }
        }
        if let Some(e) = ae {
            for (k, x) in e.iter().enumerate() {
                self.fig.a_err[k].push((alt, *x));
            }
        }
    }
}

fn band_json(lo: f64, hi: Option<f64>, s: &BandStats) -> Value {
    json!({
        "altitude_min_m": lo,
        "altitude_max_m": hi,
        "slots": s.slots,
        "resolved": s.resolved,
        "resolution_errors": s.resolution_errors,
        "range_error_m": s.range_error_m.to_json(),
        "range_error_relative": s.range_error_rel.to_json(),
        "noise_model_rms_m": if s.noise_sigma_m.n > 0 { json!(s.noise_sigma_m.rms()) } else { Value::Null },
        "velocity_error_mps": {
            "x": s.velocity_error_mps[0].to_json(),
            "y": s.velocity_error_mps[1].to_json(),
            "z": s.velocity_error_mps[2].to_json(),
        },
        "theta_xy_error_deg": s.angle_error_deg[0].to_json(),
        "theta_xz_error_deg": s.angle_error_deg[1].to_json(),
        "height_error_m": s.height_error_m.to_json(),
    })
}

/// Keep the points with x in [lo, hi].
fn window(p: &[(f64, f64)], lo: f64, hi: f64) -> Vec<(f64, f64)> {
    p.iter()
        .copied()
        .filter(|q| q.0 >= lo && q.0 <= hi)
        .collect()
}

/// A symmetric y-range covering every point given (resolution errors are plotted apart,
/// on the frame, so that they do not flatten the noise).
fn sym_range(p: &[(f64, f64)], extra: &[(f64, f64)]) -> (f64, f64) {
    let mut a: Vec<f64> = p
        .iter()
        .chain(extra)
        .map(|q| q.1.abs())
        .filter(|v| v.is_finite())
        .collect();
    if a.is_empty() {
        return (-1.0, 1.0);
    }
    a.sort_by(|x, y| x.total_cmp(y));
    let q = a[a.len() - 1].max(1e-12) * 1.05;
    (-q, q)
}

impl SimulationOutput {
    /// Flush the CSV files, write the figures and `summary.json`; return the summary.
    pub fn finish(
        mut self,
        descent: &Descent,
        outcome: &DescentOutcome,
        scenario: &Scenario,
        seed: u64,
        source: &str,
    ) -> io::Result<Value> {
        self.meas.flush()?;
        self.est.flush()?;
        if let Some(e) = self.io_error.take() {
            return Err(e);
        }
        let sched = descent.schedule();
        let tag = format!("{} (seed {seed})", scenario.name);
        let mut files = vec!["measurements.csv".to_string(), "estimates.csv".to_string()];
        for (name, plot) in self.figures(&tag) {
            std::fs::write(self.dir.join(name), plot.to_svg())?;
            files.push(name.to_string());
        }
        files.push("summary.json".into());

        let mut pairs = serde_json::Map::new();
        for fo in 0..sched.n_freqs() {
            for fnew in 0..sched.n_freqs() {
                let n = outcome.pair_resolutions[fo][fnew];
                if n > 0 {
                    pairs.insert(
                        format!("{}-{}", Schedule::label(fo), Schedule::label(fnew)),
                        json!({"resolutions": n, "errors": outcome.pair_errors[fo][fnew]}),
                    );
                }
            }
        }
        let mut status = serde_json::Map::new();
        for s in SlotStatus::ALL {
            status.insert(s.as_str().into(), json!(outcome.status_counts[s.index()]));
        }
        let measured = outcome.slots
            - outcome.status_counts[SlotStatus::Miss.index()]
            - outcome.status_counts[SlotStatus::Dropout.index()];
        let bands: Vec<Value> = BAND_EDGES_M
            .iter()
            .enumerate()
            .filter(|(i, _)| self.bands[*i].slots > 0)
            .map(|(i, lo)| band_json(*lo, BAND_EDGES_M.get(i + 1).copied(), &self.bands[i]))
            .collect();
        let summary = json!({
            "radnav_version": env!("CARGO_PKG_VERSION"),
            "command": "lander simulate",
            "scenario_source": source,
            "scenario_name": scenario.name,
            "seed": seed,
            "run": 0,
            "slot_s": sched.slot_s(),
            "duration_s": descent.trajectory().end_time_s(),
            "slots": outcome.slots,
            "expected_slots": descent.slot_count(),
            "cycles": outcome.cycles,
            "measurements": measured,
            "resolved": outcome.pair_resolutions.iter().flatten().sum::<u64>(),
            "status_counts": status,
            "resolution_errors": outcome.resolution_errors(),
            "resolution_errors_by_pair": pairs,
            "switch_to_final": outcome.switch.map(|s| json!({
                "cycle": s.cycle, "t_s": s.t_s, "altitude_m": s.altitude_m,
                "true_max_range_m": s.true_max_range_m, "early": s.early,
            })),
            "omega_deg": outcome.omega_rad.iter().map(|w| w.to_degrees()).collect::<Vec<_>>(),
            "overall": band_json(0.0, None, &self.overall),
            "bands": bands,
            "files": files,
            "scenario": scenario,
        });
        let text = serde_json::to_string_pretty(&summary).map_err(io::Error::other)?;
        std::fs::write(self.dir.join("summary.json"), text + "\n")?;
        Ok(summary)
    }

    fn figures(&self, tag: &str) -> Vec<(&'static str, Plot)> {
        let f = &self.fig;
        let alt = "true altitude (m)";
        let neg: Vec<(f64, f64)> = f.sigma.iter().map(|p| (p.0, -p.1)).collect();
        let err_plot = |title: &str, lo: f64, hi: f64| {
            let mut p = Plot::new(title, alt, "resolved range − true range (m)");
            p.subtitle =
                format!("{tag}; all beams; the dashed lines are ±1σ of the range-noise model");
            let e = window(&f.error, lo, hi);
            let s = window(&f.sigma, lo, hi);
            p.y_range = Some(sym_range(&e, &s));
            p.x_range = Some((lo, hi));
            p.series.push(Series::new(
                "range error (correctly resolved)",
                e,
                Style::Dots,
                "#1f5fbf",
            ));
            p.series.push(Series::new(
                "±1σ of the noise model",
                s,
                Style::Dashed,
                "#222",
            ));
            p.series
                .push(Series::new("", window(&neg, lo, hi), Style::Dashed, "#222"));
            p.series.push(Series::new(
                format!(
                    "resolution errors ({})",
                    window(&f.wrong_error, lo, hi).len()
                ),
                window(&f.wrong_error, lo, hi),
                Style::Markers,
                "#d62728",
            ));
            p
        };
        let top = f.truth.iter().map(|p| p.0).fold(0.0, f64::max);
        let mut fig4 = Plot::new(
            "Resolved range against altitude (seed Fig. 4)",
            alt,
            "slant range (m)",
        );
        fig4.subtitle = format!("{tag}; all beams");
        fig4.series.push(Series::new(
            "resolved range",
            f.range.clone(),
            Style::Dots,
            "#1f5fbf",
        ));
        fig4.series.push(Series::new(
            "true range (beam 1)",
            f.truth.clone(),
            Style::Line,
            "#111",
        ));
        fig4.series.push(Series::new(
            format!("wrong resolutions ({})", f.wrong_range.len()),
            f.wrong_range.clone(),
            Style::Markers,
            "#d62728",
        ));
        let mut rel = Plot::new(
            "Relative range error against altitude",
            alt,
            "(resolved − true) / true range (%)",
        );
        rel.subtitle = format!("{tag}; correctly resolved slots, all beams");
        rel.y_range = Some(sym_range(&f.rel_error_pct, &[]));
        rel.series.push(Series::new(
            "relative range error",
            f.rel_error_pct.clone(),
            Style::Dots,
            "#1f5fbf",
        ));
        let comp = ["x", "y", "z"];
        let colors = ["#1f5fbf", "#2ca02c", "#d62728"];
        let mut vel = Plot::new(
            "Velocity error against altitude (per cycle)",
            alt,
            "estimated − true velocity (m/s)",
        );
        vel.subtitle = format!("{tag}; least squares over the cycle's four range rates (SPEC A.5)");
        let all_v: Vec<(f64, f64)> = f.v_err.iter().flatten().copied().collect();
        vel.y_range = Some(sym_range(&all_v, &[]));
        let mean = |v: &[(f64, f64)]| v.iter().map(|p| p.1).sum::<f64>() / v.len().max(1) as f64;
        vel.subtitle = format!(
            "{tag}; least squares over each cycle's range rates (SPEC A.5); mean errors x {:+.4}, y {:+.4}, z {:+.4} m/s",
            mean(&f.v_err[0]),
            mean(&f.v_err[1]),
            mean(&f.v_err[2])
        );
        for k in [1, 2, 0] {
            vel.series.push(Series::new(
                format!("v{} error", comp[k]),
                f.v_err[k].clone(),
                Style::Dots,
                colors[k],
            ));
        }
        let mut ang = Plot::new(
            "Surface-angle error against altitude (per cycle)",
            alt,
            "estimated − true angle (deg)",
        );
        ang.subtitle = format!("{tag}; normal from the cycle's four ranges (SPEC A.6)");
        let all_a: Vec<(f64, f64)> = f.a_err.iter().flatten().copied().collect();
        ang.y_range = Some(sym_range(&all_a, &[]));
        ang.series.push(Series::new(
            "θxy error",
            f.a_err[0].clone(),
            Style::Dots,
            colors[0],
        ));
        ang.series.push(Series::new(
            "θxz error",
            f.a_err[1].clone(),
            Style::Dots,
            colors[2],
        ));
        let lo_zoom = (top - 500.0).max(0.0);
        vec![
            ("fig4_range_vs_altitude.svg", fig4),
            (
                "fig5_range_error_vs_altitude.svg",
                err_plot(
                    "Range error against altitude, whole descent",
                    0.0,
                    top.max(1.0),
                ),
            ),
            (
                "fig5_range_error_top_500m.svg",
                err_plot(
                    &format!("Range error, {lo_zoom:.0}–{top:.0} m (seed Fig. 5)"),
                    lo_zoom,
                    top.max(1.0),
                ),
            ),
            (
                "fig6_range_error_below_200m.svg",
                err_plot("Range error below 200 m (seed Fig. 6)", 0.0, 200.0),
            ),
            ("fig_relative_range_error.svg", rel),
            ("fig7_velocity_error_vs_altitude.svg", vel),
            ("fig8_angle_error_vs_altitude.svg", ang),
        ]
    }
}
