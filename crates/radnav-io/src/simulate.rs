//! The outputs of `radnav lander simulate`: a [`DescentSink`] that writes the CSV files,
//! accumulates error statistics by altitude band and keeps what the figures need; then
//! [`SimulationOutput::finish`] writes the figures (SVG) and `summary.json`.

use crate::figures::{reproduction, DescentFigure, Reproduction};
use crate::lander::descent_csv::{
    write_estimate, write_measurement, ESTIMATE_HEADER, MEASUREMENT_HEADER,
};
use crate::lander::scenario::Scenario;
use crate::svg::{palette, Plot, Series, Shape, Style};
use radnav_lander::ambiguity::SeedResolver;
use radnav_lander::descent::{
    CycleRecord, Descent, DescentOutcome, DescentSink, ResolverParams, SlotRecord, SlotStatus,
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
    /// The standard error of the mean, √(variance / n) (NaN with fewer than two values).
    pub fn std_error(&self) -> f64 {
        if self.n < 2 {
            return f64::NAN;
        }
        let n = self.n as f64;
        let var = (self.sum_sq - self.sum * self.sum / n).max(0.0) / (n - 1.0);
        (var / n).sqrt()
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
    /// Range error against the geometric beam-axis range (range − axis range), correctly
    /// resolved slots, m: the pattern-mean error plus the beam pattern's bias.
    pub range_error_axis_m: Moments,
    /// The same relative to the axis range.
    pub range_error_axis_rel: Moments,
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

/// The (altitude, resolved range) points of one (older, newer) frequency pair.
type PairPoints = ((usize, usize), Vec<(f64, f64)>);

/// Points kept for the figures (altitude, value).
#[derive(Debug, Default)]
struct FigureData {
    range: Vec<(f64, f64)>,
    /// Beam 1's pattern-mean true range.
    truth: Vec<(f64, f64)>,
    /// Beam 1's geometric (beam-axis) true range.
    axis_truth: Vec<(f64, f64)>,
    /// Resolved − pattern-mean range, correctly resolved slots.
    error: Vec<(f64, f64)>,
    /// Resolved − beam-axis range, correctly resolved slots.
    axis_error: Vec<(f64, f64)>,
    rel_error_pct: Vec<(f64, f64)>,
    axis_rel_error_pct: Vec<(f64, f64)>,
    sigma: Vec<(f64, f64)>,
    wrong_range: Vec<(f64, f64)>,
    wrong_error: Vec<(f64, f64)>,
    /// Residues per frequency index.
    residues: Vec<Vec<(f64, f64)>>,
    /// Resolved ranges per (older, newer) frequency pair; a slot resolved on its own
    /// (f4, or against the prediction) has older = newer.
    by_pair: Vec<PairPoints>,
    /// (altitude, B1, B2) of every (f1, f2) pair the resolver was given.
    f1f2: Vec<(f64, f64, f64)>,
    /// Each beam's latest residue (frequency, B).
    last_residue: Vec<Option<(usize, f64)>>,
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
    reproduction: Reproduction,
    bands: Vec<BandStats>,
    overall: BandStats,
    fig: FigureData,
    io_error: Option<io::Error>,
}

impl SimulationOutput {
    /// Create `dir` (if needed) and open the CSV files in it. The figures are named after
    /// the seed figures they reproduce when the descent is a seed's
    /// ([`crate::figures::reproduction`]).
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
            reproduction: reproduction(descent.params()),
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
                    if let Some(axis) = r.axis_range_m {
                        st.range_error_axis_m.push(range - axis);
                        st.range_error_axis_rel.push((range - axis) / axis);
                    }
                    if let Some(s) = sigma {
                        st.noise_sigma_m.push(s);
                    }
                }
            }
        }
        let fig = &mut self.fig;
        if r.beam == 0 {
            if let Some(t) = r.true_range_m {
                fig.truth.push((alt, t));
                if let Some(s) = sigma {
                    fig.sigma.push((alt, s));
                }
            }
            if let Some(a) = r.axis_range_m {
                fig.axis_truth.push((alt, a));
            }
        }
        if let (Some(range), Some(truth)) = (r.range_m, r.true_range_m) {
            if r.resolution_error {
                fig.wrong_range.push((alt, range));
                fig.wrong_error.push((alt, range - truth));
            } else {
                fig.range.push((alt, range));
                fig.error.push((alt, range - truth));
                fig.rel_error_pct
                    .push((alt, 100.0 * (range - truth) / truth));
                if let Some(axis) = r.axis_range_m {
                    fig.axis_error.push((alt, range - axis));
                    fig.axis_rel_error_pct
                        .push((alt, 100.0 * (range - axis) / axis));
                }
            }
        }
        if let Some(range) = r.range_m {
            let key = (r.paired_with.unwrap_or(r.freq), r.freq);
            match fig.by_pair.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push((alt, range)),
                None => fig.by_pair.push((key, vec![(alt, range)])),
            }
        }
        if let Some(b) = r.residue_m {
            if fig.residues.len() <= r.freq {
                fig.residues.resize(r.freq + 1, Vec::new());
            }
            fig.residues[r.freq].push((alt, b));
            if fig.last_residue.len() <= r.beam {
                fig.last_residue.resize(r.beam + 1, None);
            }
            // The seed pairs a beam's consecutive residues, older first (SPEC A.4 (a)).
            if r.freq == 1 && r.paired_with == Some(0) {
                if let Some((0, b1)) = fig.last_residue[r.beam] {
                    fig.f1f2.push((alt, b1, b));
                }
            }
            fig.last_residue[r.beam] = Some((r.freq, b));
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
        "range_error_vs_axis_m": s.range_error_axis_m.to_json(),
        "range_error_vs_axis_relative": s.range_error_axis_rel.to_json(),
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

/// The mean of y in `bins` equal bins of x over [lo, hi] (bins with fewer than three
/// points left out, the line broken there), at the bins' centres.
fn binned_mean(p: &[(f64, f64)], lo: f64, hi: f64, bins: usize) -> Vec<(f64, f64)> {
    let width = (hi - lo) / bins as f64;
    if width.is_nan() || width <= 0.0 {
        return Vec::new();
    }
    let mut acc = vec![(0.0f64, 0usize); bins];
    for &(x, y) in p {
        if x >= lo && x <= hi && y.is_finite() {
            let b = (((x - lo) / width) as usize).min(bins - 1);
            acc[b].0 += y;
            acc[b].1 += 1;
        }
    }
    acc.iter()
        .enumerate()
        .map(|(b, &(sum, n))| {
            let x = lo + (b as f64 + 0.5) * width;
            if n >= 3 {
                (x, sum / n as f64)
            } else {
                (f64::NAN, f64::NAN)
            }
        })
        .collect()
}

/// The mean of y over all points (NaN when empty).
fn mean_y(p: &[(f64, f64)]) -> f64 {
    p.iter().map(|q| q.1).sum::<f64>() / p.len() as f64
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

/// A finite number as JSON, NaN and infinities as null.
fn finite_or_null(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// What the mean velocity error is, in words (the summary and the velocity figure).
fn velocity_bias_cause(calibrated: bool) -> &'static str {
    if calibrated {
        "pattern calibration on (calibrate_pattern = true): the beam pattern's range-rate bias is removed, the mean error is noise"
    } else {
        "pattern calibration off (calibrate_pattern = false, as the seed): the beam-pattern mean shortens every range rate by about 0.68 % at omega = 7.5 deg (SPEC A.3), so vx is biased by about +0.68 % of the descent rate, uncorrected; each beam draws its own omega, so the four rates are shortened unequally and vy, vz carry smaller biases of the same origin"
    }
}

/// Why a figure is not written.
fn no_slots_between(lo: f64, hi: f64, span: Option<(f64, f64)>) -> String {
    match span {
        Some((a, b)) => format!(
            "no resolved slot between {lo:.0} and {hi:.0} m altitude: the descent's resolved \
             slots span {a:.0}–{b:.0} m"
        ),
        None => "no slot was resolved".into(),
    }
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
        let mut not_written = Vec::new();
        for (kind, plot) in self.figures(descent, &tag) {
            let name = kind.name(self.reproduction).file;
            match plot {
                Ok(plot) if !plot.is_empty() => {
                    std::fs::write(self.dir.join(name), plot.to_svg())?;
                    files.push(name.to_string());
                }
                Ok(_) => not_written.push(json!({"file": name, "reason": "no data"})),
                Err(reason) => not_written.push(json!({"file": name, "reason": reason})),
            }
        }
        files.push("summary.json".into());
        let calibrated = descent.params().processing.calibrate_pattern;
        let v = &self.overall.velocity_error_mps;
        let velocity_bias = json!({
            "x": v[0].to_json()["mean"],
            "y": v[1].to_json()["mean"],
            "z": v[2].to_json()["mean"],
            "standard_error": [finite_or_null(v[0].std_error()), finite_or_null(v[1].std_error()), finite_or_null(v[2].std_error())],
            "calibrate_pattern": calibrated,
            "cause": velocity_bias_cause(calibrated),
        });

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
            "velocity_bias_mps": velocity_bias,
            "range_truth": "range errors are against the beam-pattern-mean range (the range the instrument measures, SPEC A.3); range_error_vs_axis is against the geometric beam-axis range",
            "figures_not_written": not_written,
            "bands": bands,
            "files": files,
            "scenario": scenario,
        });
        let text = serde_json::to_string_pretty(&summary).map_err(io::Error::other)?;
        std::fs::write(self.dir.join("summary.json"), text + "\n")?;
        Ok(summary)
    }

    /// Every descent figure, or why it cannot be drawn.
    fn figures(&self, descent: &Descent, tag: &str) -> Vec<(DescentFigure, Result<Plot, String>)> {
        let f = &self.fig;
        let r = self.reproduction;
        let title = |kind: DescentFigure, extra: &str| {
            let n = kind.name(r);
            let mut t = format!("{}{extra}", n.title);
            if let Some(s) = n.seed_reference() {
                t.push_str(&format!(" ({s})"));
            }
            t
        };
        let alt = "true altitude (m)";
        let span = f.range.iter().chain(&f.wrong_range).map(|p| p.0).fold(
            None,
            |acc: Option<(f64, f64)>, a| {
                Some(acc.map_or((a, a), |(lo, hi)| (lo.min(a), hi.max(a))))
            },
        );
        let top = f
            .truth
            .iter()
            .map(|p| p.0)
            .fold(descent.params().trajectory.start_altitude_m, f64::max);
        // The pattern bias the error figures state: mean (pattern-mean − axis)/axis range.
        let bias_pct = {
            let e = mean_y(&f.axis_rel_error_pct) - mean_y(&f.rel_error_pct);
            if e.is_finite() {
                format!(
                    "{:.2} % {}",
                    e.abs(),
                    if e >= 0.0 { "below" } else { "above" }
                )
            } else {
                "n/a".into()
            }
        };
        let truth_note = format!(
            "errors against the beam-pattern-mean range; the geometric beam-axis range lies {bias_pct} it"
        );
        let neg: Vec<(f64, f64)> = f.sigma.iter().map(|p| (p.0, -p.1)).collect();
        let err_plot =
            |kind: DescentFigure, extra: &str, lo: f64, hi: f64| -> Result<Plot, String> {
                let e = window(&f.error, lo, hi);
                let wrong = window(&f.wrong_error, lo, hi);
                if e.is_empty() && wrong.is_empty() {
                    return Err(no_slots_between(lo, hi, span));
                }
                let mut p = Plot::new(title(kind, extra), alt, "resolved range − true range (m)");
                p.subtitle = format!("{tag}; all beams; {truth_note}");
                let s = window(&f.sigma, lo, hi);
                let bins = 60;
                let m_pattern = binned_mean(&f.error, lo, hi, bins);
                let m_axis = binned_mean(&f.axis_error, lo, hi, bins);
                p.y_range = Some(sym_range(&e, &[s.clone(), m_axis.clone()].concat()));
                p.x_range = Some((lo, hi));
                p.series.push(
                    Series::new(
                        "resolved − pattern-mean range (correctly resolved)",
                        e,
                        Style::Dots,
                        palette::BLUE,
                    )
                    .with_shape(Shape::Circle),
                );
                p.series.push(Series::new(
                    "its mean (altitude bins)",
                    m_pattern,
                    Style::Line,
                    palette::BLACK,
                ));
                p.series.push(Series::new(
                    "mean of resolved − geometric beam-axis range",
                    m_axis,
                    Style::Line,
                    palette::ORANGE,
                ));
                p.series.push(Series::new(
                    "±1σ of the noise model",
                    s,
                    Style::Dashed,
                    palette::GREY,
                ));
                p.series.push(Series::new(
                    "",
                    window(&neg, lo, hi),
                    Style::Dashed,
                    palette::GREY,
                ));
                p.series.push(
                    Series::new(
                        format!("resolution errors ({})", wrong.len()),
                        wrong,
                        Style::Markers,
                        palette::VERMILLION,
                    )
                    .with_shape(Shape::Diamond),
                );
                Ok(p)
            };
        let lo_zoom = (top - 500.0).max(0.0);
        let mut out = Vec::new();

        // Residues on every frequency (seed 000 Fig. 1).
        out.push((DescentFigure::Residues, {
            let mut p = Plot::new(title(DescentFigure::Residues, ""), alt, "residue B = (D + ε) mod L (m)");
            p.subtitle = format!(
                "{tag}; all beams; while the range is below a half-wavelength the residue is the range itself, so the frequencies coincide there"
            );
            for (k, pts) in f.residues.iter().enumerate() {
                if pts.is_empty() {
                    continue;
                }
                p.series.push(Series::new(
                    format!("{} (L = {} m)", Schedule::label(k), descent.schedule().half_wavelength_m(k)),
                    pts.clone(),
                    Style::Dots,
                    palette::SERIES[k % palette::SERIES.len()],
                ));
            }
            if p.is_empty() {
                Err("no residue was measured".to_string())
            } else {
                Ok(p)
            }
        }));

        // Fractional parts of the seed's scan near 4000 m (seed 000 Fig. 3).
        out.push((
            DescentFigure::FractionalParts,
            self.fractional_parts(descent, tag, &title),
        ));

        // Resolved range (seed 000 Fig. 4; Fig. 7 at 50 m/s).
        out.push((DescentFigure::Range, {
            if f.range.is_empty() && f.wrong_range.is_empty() {
                Err(no_slots_between(0.0, top, span))
            } else {
                let mut p = Plot::new(title(DescentFigure::Range, ""), alt, "slant range (m)");
                p.subtitle = format!("{tag}; all beams");
                p.series.push(
                    Series::new(
                        "resolved range",
                        f.range.clone(),
                        Style::Dots,
                        palette::BLUE,
                    )
                    .with_shape(Shape::Circle),
                );
                p.series.push(Series::new(
                    "true range, beam-pattern mean (beam 1)",
                    f.truth.clone(),
                    Style::Line,
                    palette::BLACK,
                ));
                p.series.push(Series::new(
                    format!(
                        "true range, geometric beam axis (beam 1; {bias_pct} the pattern mean)"
                    ),
                    f.axis_truth.clone(),
                    Style::Dashed,
                    palette::BLACK,
                ));
                p.series.push(
                    Series::new(
                        format!("wrong resolutions ({})", f.wrong_range.len()),
                        f.wrong_range.clone(),
                        Style::Markers,
                        palette::VERMILLION,
                    )
                    .with_shape(Shape::Diamond),
                );
                Ok(p)
            }
        }));

        // Resolved range over the top 500 m by frequency pair (seed 000 Fig. 5).
        out.push((DescentFigure::RangeByPair, {
            let extra = if r == Reproduction::Seed2mps {
                String::new()
            } else {
                format!(" ({lo_zoom:.0}–{top:.0} m)")
            };
            let mut p = Plot::new(title(DescentFigure::RangeByPair, &extra), alt, "slant range (m)");
            p.subtitle = format!("{tag}; all beams; colour: the frequency pair a range was resolved from (older first)");
            p.x_range = Some((lo_zoom, top.max(lo_zoom + 1.0)));
            // The seed's colours by hue (f1,f2 red, f2,f3 green, f3,f1 blue), from the
            // colour-blind-safe palette.
            let colour = |key: (usize, usize)| match key {
                (0, 1) => palette::VERMILLION,
                (1, 2) => palette::BLUISH_GREEN,
                (2, 0) => palette::BLUE,
                _ => palette::REDDISH_PURPLE,
            };
            let mut pairs: Vec<&PairPoints> = f.by_pair.iter().collect();
            pairs.sort_by_key(|(k, _)| *k);
            for (key, pts) in pairs {
                let w = window(pts, lo_zoom, top);
                if w.is_empty() {
                    continue;
                }
                let label = if key.0 == key.1 {
                    format!("{} alone", Schedule::label(key.1))
                } else {
                    format!("{},{}", Schedule::label(key.0), Schedule::label(key.1))
                };
                p.series.push(Series::new(label, w, Style::Dots, colour(*key)));
            }
            if p.is_empty() {
                Err(no_slots_between(lo_zoom, top, span))
            } else {
                p.series.push(Series::new(
                    "true range, beam-pattern mean (beam 1)",
                    window(&f.truth, lo_zoom, top),
                    Style::Line,
                    palette::BLACK,
                ));
                p.series.push(Series::new(
                    "true range, geometric beam axis (beam 1)",
                    window(&f.axis_truth, lo_zoom, top),
                    Style::Dashed,
                    palette::BLACK,
                ));
                p.series.push(
                    Series::new(
                        "wrong resolutions",
                        window(&f.wrong_range, lo_zoom, top),
                        Style::Markers,
                        palette::BLACK,
                    )
                    .with_shape(Shape::Diamond),
                );
                Ok(p)
            }
        }));

        out.push((
            DescentFigure::RangeError,
            err_plot(DescentFigure::RangeError, "", 0.0, top.max(1.0)),
        ));
        out.push((
            DescentFigure::RangeErrorTop,
            err_plot(
                DescentFigure::RangeErrorTop,
                &format!(" ({lo_zoom:.0}–{top:.0} m)"),
                lo_zoom,
                top.max(1.0),
            ),
        ));
        out.push((
            DescentFigure::RangeErrorLow,
            err_plot(DescentFigure::RangeErrorLow, "", 0.0, 200.0),
        ));

        out.push((DescentFigure::RelativeRangeError, {
            if f.rel_error_pct.is_empty() {
                Err(no_slots_between(0.0, top, span))
            } else {
                let mut p = Plot::new(
                    title(DescentFigure::RelativeRangeError, ""),
                    alt,
                    "(resolved − true) / true range (%)",
                );
                p.subtitle = format!("{tag}; correctly resolved slots, all beams; {truth_note}");
                let m_axis = binned_mean(&f.axis_rel_error_pct, 0.0, top, 60);
                p.y_range = Some(sym_range(&f.rel_error_pct, &m_axis));
                p.series.push(
                    Series::new(
                        "relative to the pattern-mean range",
                        f.rel_error_pct.clone(),
                        Style::Dots,
                        palette::BLUE,
                    )
                    .with_shape(Shape::Circle),
                );
                p.series.push(Series::new(
                    "its mean (altitude bins)",
                    binned_mean(&f.rel_error_pct, 0.0, top, 60),
                    Style::Line,
                    palette::BLACK,
                ));
                p.series.push(Series::new(
                    "mean relative to the geometric beam-axis range",
                    m_axis,
                    Style::Line,
                    palette::ORANGE,
                ));
                Ok(p)
            }
        }));

        out.push((DescentFigure::VelocityError, {
            let comp = ["x", "y", "z"];
            let colors = [palette::BLUE, palette::VERMILLION, palette::BLUISH_GREEN];
            let shapes = [Shape::Circle, Shape::Square, Shape::TriangleUp];
            let mut p = Plot::new(
                title(DescentFigure::VelocityError, ""),
                alt,
                "estimated − true velocity (m/s)",
            );
            let v = &self.overall.velocity_error_mps;
            let calibrated = descent.params().processing.calibrate_pattern;
            p.subtitle = format!(
                "{tag}; least squares over each cycle's range rates (SPEC A.5); mean errors x {:+.4}, y {:+.4}, z {:+.4} m/s",
                v[0].mean(),
                v[1].mean(),
                v[2].mean(),
            );
            let all_v: Vec<(f64, f64)> = f.v_err.iter().flatten().copied().collect();
            p.y_range = Some(sym_range(&all_v, &[]));
            for k in [1, 2, 0] {
                p.series.push(
                    Series::new(
                        format!("v{} error", comp[k]),
                        f.v_err[k].clone(),
                        Style::Dots,
                        colors[k],
                    )
                    .with_shape(shapes[k]),
                );
            }
            if v[0].n > 0 {
                let (lo, hi) = f.v_err[0]
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| (a.min(q.0), b.max(q.0)));
                p.series.push(Series::new(
                    format!(
                        "vx mean error {:+.4} ± {:.4} m/s: {}",
                        v[0].mean(),
                        v[0].std_error(),
                        if calibrated {
                            "noise (pattern calibration on)"
                        } else {
                            "the beam pattern's −0.68 % range-rate bias, uncorrected (calibrate_pattern = false)"
                        }
                    ),
                    vec![(lo, v[0].mean()), (hi, v[0].mean())],
                    Style::Line,
                    palette::BLACK,
                ));
            }
            if all_v.is_empty() {
                Err("no cycle had a velocity solution".to_string())
            } else {
                Ok(p)
            }
        }));

        out.push((DescentFigure::AngleError, {
            let mut p = Plot::new(
                title(DescentFigure::AngleError, ""),
                alt,
                "estimated − true angle (deg)",
            );
            p.subtitle = format!("{tag}; normal from the cycle's four ranges (SPEC A.6)");
            let all_a: Vec<(f64, f64)> = f.a_err.iter().flatten().copied().collect();
            p.y_range = Some(sym_range(&all_a, &[]));
            p.series.push(
                Series::new("θxy error", f.a_err[0].clone(), Style::Dots, palette::BLUE)
                    .with_shape(Shape::Circle),
            );
            p.series.push(
                Series::new(
                    "θxz error",
                    f.a_err[1].clone(),
                    Style::Dots,
                    palette::VERMILLION,
                )
                .with_shape(Shape::Square),
            );
            if all_a.is_empty() {
                Err("no cycle had a surface estimate with a true normal".to_string())
            } else {
                Ok(p)
            }
        }));
        out
    }

    /// Seed 000 Fig. 3: the fractional parts δ = n̄1 − ⌊n̄1 + ½⌋ of formula (8) for every
    /// scan index x, for each (f1, f2) pair resolved within 50 m of 4000 m altitude (or
    /// of the top of a lower descent), with the candidate the scan ranks first.
    fn fractional_parts(
        &self,
        descent: &Descent,
        tag: &str,
        title: &dyn Fn(DescentFigure, &str) -> String,
    ) -> Result<Plot, String> {
        let p = descent.params();
        let ResolverParams::Seed {
            k,
            delta,
            max_range_m,
        } = p.processing.resolver
        else {
            return Err("the resolver is not the seed's scan: it has no fractional parts".into());
        };
        let l = &p.schedule.rotation_half_wavelengths_m;
        if l.len() < 2 {
            return Err("fewer than two rotation frequencies: no (f1, f2) pair".into());
        }
        let (l1, l2) = (l[0], l[1]);
        let scan = SeedResolver::new(l1, l2, k, max_range_m, delta).map_err(|e| e.to_string())?;
        let top = self.fig.f1f2.iter().map(|q| q.0).fold(f64::NAN, f64::max);
        let h_ref = 4000.0f64.min(top - 50.0);
        let pairs: Vec<&(f64, f64, f64)> = self
            .fig
            .f1f2
            .iter()
            .filter(|q| (q.0 - h_ref).abs() <= 50.0)
            .collect();
        if pairs.is_empty() {
            return Err("no (f1, f2) pair was resolved near 4000 m".into());
        }
        let (x_lo, x_hi) = scan.x_range();
        let den = l1 + k as f64 * l2;
        let mut admissible = Vec::new();
        let mut other = Vec::new();
        let mut best = Vec::new();
        for &&(_, b1, b2) in &pairs {
            for x in x_lo..=x_hi {
                // Formula (8) of the seed (SPEC A.4 (a) step 2).
                let n1_bar = (x as f64 * l2 + b2 - b1) / den;
                let n1 = (n1_bar + 0.5).floor();
                let d = n1_bar - n1;
                let n2 = x as f64 - k as f64 * n1;
                if n1 < 0.0 || n2 < 0.0 || n1 * l1 + b1 > max_range_m {
                    other.push((x as f64, d));
                } else {
                    admissible.push((x as f64, d));
                }
            }
            if let Some(c) = scan.scan(b1, b2).best {
                best.push((c.x as f64, c.delta));
            }
        }
        let mut plot = Plot::new(
            title(
                DescentFigure::FractionalParts,
                &format!(" ({h_ref:.0} ± 50 m)"),
            ),
            "scan index x = k·n1 + n2",
            "fractional part δ = n̄1 − round(n̄1)",
        );
        plot.subtitle = format!(
            "{tag}; n̄1 = (x·L2 + B2 − B1)/(L1 + k·L2) for {} (f1, f2) pairs, k = {k}, L1 = {l1} m, L2 = {l2} m, D̃ = {max_range_m} m",
            pairs.len()
        );
        plot.x_range = Some((x_lo as f64 - 0.5, x_hi as f64 + 0.5));
        plot.y_range = Some((-0.5, 0.5));
        plot.series.push(
            Series::new(
                "δ of an admissible candidate",
                admissible,
                Style::Dots,
                palette::BLUE,
            )
            .with_shape(Shape::Circle),
        );
        plot.series.push(
            Series::new(
                "δ of an inadmissible candidate (n1 < 0, n2 < 0 or range above D̃)",
                other,
                Style::Dots,
                palette::LIGHT_GREY,
            )
            .with_shape(Shape::Square),
        );
        plot.series.push(
            Series::new(
                "the candidate ranked first",
                best,
                Style::Markers,
                palette::VERMILLION,
            )
            .with_shape(Shape::Diamond),
        );
        Ok(plot)
    }
}
