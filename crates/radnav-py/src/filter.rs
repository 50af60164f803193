//! The SPEC B.6 filters on batches of sample series: one Kalman filter, the dual filter
//! (two Kalman filters and Wald's test) and the IMM estimator. One batch runner
//! ([`run_batch`]) serves the three: series run in parallel with the GIL released, each
//! writing straight into its part of numpy's output arrays; a NaN sample is missing
//! (predict only, no update).

use crate::{chain_msg, detached, value_error, Out};
use numpy::prelude::*;
use numpy::{PyArray1, PyArrayDyn, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radnav_estimation::imm::Imm;
use radnav_estimation::kalman::{constant_velocity, KalmanFilter, LinearModel};
use radnav_estimation::nalgebra::{Matrix2, Vector1, Vector2};
use radnav_estimation::sprt::{Choice, DualFilter, WaldThresholds};
use rayon::prelude::*;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(kalman, m)?)?;
    m.add_function(wrap_pyfunction!(dual, m)?)?;
    m.add_function(wrap_pyfunction!(imm, m)?)?;
    Ok(())
}

/// x0 (2 values) and P0 (2×2, row-major), with the command line's messages.
fn start(
    x0: &PyReadonlyArray1<'_, f64>,
    p0: &PyReadonlyArray2<'_, f64>,
) -> PyResult<(Vector2<f64>, Matrix2<f64>)> {
    let (x0, p0) = (x0.as_slice()?, p0.as_slice()?);
    if x0.len() != 2 {
        return Err(value_error(format!(
            "--x0 needs two comma-separated values (amplitude,rate), got {}",
            x0.len()
        )));
    }
    if p0.len() != 4 {
        return Err(value_error(format!(
            "p0: a scalar or a 2×2 matrix, got {} values",
            p0.len()
        )));
    }
    if let Some(bad) = p0.iter().find(|x| !x.is_finite()) {
        return Err(value_error(format!(
            "--p0 must be finite and > 0, got {bad}"
        )));
    }
    Ok((
        Vector2::new(x0[0], x0[1]),
        Matrix2::new(p0[0], p0[1], p0[2], p0[3]),
    ))
}

/// One per-sample output of a batched filter.
struct Col {
    key: &'static str,
    /// The shape of one sample's value (empty for a number).
    dims: &'static [usize],
    /// Returned as bool (written as 0 or 1).
    boolean: bool,
    /// Depends only on which samples are missing, not on their values (a covariance):
    /// when none is missing every series has the same, so the first series alone writes
    /// it and it is returned with a leading dimension of 1 (the Python front broadcasts).
    shared: bool,
}

impl Col {
    const fn f64(key: &'static str, dims: &'static [usize]) -> Self {
        Self {
            key,
            dims,
            boolean: false,
            shared: false,
        }
    }
    const fn shared(key: &'static str, dims: &'static [usize]) -> Self {
        Self {
            shared: true,
            ..Self::f64(key, dims)
        }
    }
    const fn boolean(key: &'static str) -> Self {
        Self {
            boolean: true,
            ..Self::f64(key, &[])
        }
    }
    fn width(&self) -> usize {
        self.dims.iter().product()
    }
}

/// A filter run over each series of a batch, one sample at a time.
trait SeriesFilter: Copy + Send + Sync {
    /// Per-series outputs (int64), written by [`finish`](Self::finish) in this order.
    const SERIES_KEYS: &'static [&'static str] = &[];

    /// One sample: predict only when `y` is NaN (a missing sample), else predict and
    /// update; then write sample `k`'s values into `out`, one slice per column (the
    /// series' part of it, empty for a shared column this series does not write).
    fn sample(&mut self, y: f64, k: usize, out: &mut [&mut [f64]]) -> Result<(), String>;

    /// The per-series outputs once the series is done.
    fn finish(&self, _out: &mut [i64]) {}
}

/// Write `v` as sample `k` of a column of `v.len()` values per sample.
#[inline(always)]
fn put(col: &mut [f64], k: usize, v: &[f64]) {
    col[k * v.len()..(k + 1) * v.len()].copy_from_slice(v);
}

fn mat(p: &Matrix2<f64>) -> [f64; 4] {
    [p[(0, 0)], p[(0, 1)], p[(1, 0)], p[(1, 1)]]
}

/// Run `f0` over every series (row) of `y` in parallel, with the GIL released, into the
/// columns `cols` (shape (M, S, dims…)) and the per-series outputs. The first failing
/// series' error names the series and the sample. The dict has a key `shared`: whether
/// the shared columns were computed once (no sample missing).
fn run_batch<'py, F: SeriesFilter>(
    py: Python<'py>,
    y: &PyReadonlyArray2<'py, f64>,
    f0: F,
    cols: &[Col],
) -> PyResult<Bound<'py, PyDict>> {
    let ys = y
        .as_slice()
        .map_err(|_| value_error("y: the array must be C-contiguous"))?;
    let (m, s) = (y.shape()[0], y.shape()[1]);
    let complete = !ys.iter().any(|v| v.is_nan());
    let rows = |c: &Col| if c.shared && complete { m.min(1) } else { m };
    let arrays: Vec<Bound<'py, PyArrayDyn<f64>>> = cols
        .iter()
        .map(|c| {
            let mut shape = vec![rows(c), s];
            shape.extend_from_slice(c.dims);
            PyArrayDyn::<f64>::zeros(py, shape, false)
        })
        .collect();
    let series_out = numpy::PyArray2::<i64>::zeros(py, [m, F::SERIES_KEYS.len()], false);
    {
        let mut guards: Vec<_> = arrays.iter().map(|a| a.readwrite()).collect();
        let outs: Vec<Out<f64>> = guards
            .iter_mut()
            .map(|g| g.as_slice_mut().map(Out::new))
            .collect::<Result<_, _>>()?;
        let mut series_guard = series_out.readwrite();
        let series_o = Out::new(series_guard.as_slice_mut()?);
        let widths: Vec<usize> = cols.iter().map(|c| s * c.width()).collect();
        let run = |i: usize| -> Result<(), String> {
            // SAFETY: series i alone writes row i of each column, and of a shared column
            // written once, series 0 alone writes its one row.
            let mut out: Vec<&mut [f64]> = cols
                .iter()
                .zip(&outs)
                .zip(&widths)
                .map(|((c, o), &w)| {
                    if c.shared && complete && i != 0 {
                        Default::default()
                    } else {
                        unsafe { o.part(i * w, w) }
                    }
                })
                .collect();
            let mut f = f0;
            for (k, &yk) in ys[i * s..(i + 1) * s].iter().enumerate() {
                f.sample(yk, k, &mut out)
                    .map_err(|e| format!("sample {k}: {e}"))?;
            }
            let n = F::SERIES_KEYS.len();
            // SAFETY: series i alone writes row i.
            f.finish(unsafe { series_o.part(i * n, n) });
            Ok(())
        };
        detached(py, || {
            let err = (0..m)
                .into_par_iter()
                .filter_map(|i| run(i).err().map(|e| (i, e)))
                .min_by_key(|(i, _)| *i);
            match err {
                Some((i, e)) => Err(format!("series {i}: {e}")),
                None => Ok(()),
            }
        })?;
    }
    let d = PyDict::new(py);
    for (c, a) in cols.iter().zip(arrays) {
        if c.boolean {
            d.set_item(c.key, a.call_method1("astype", ("bool",))?)?;
        } else {
            d.set_item(c.key, a)?;
        }
    }
    for (j, key) in F::SERIES_KEYS.iter().enumerate() {
        let col: Vec<i64> = series_out.readonly().as_array().column(j).to_vec();
        d.set_item(key, PyArray1::from_vec(py, col))?;
    }
    d.set_item("shared", complete)?;
    Ok(d)
}

/// One Kalman filter per series.
#[derive(Clone, Copy)]
struct KalmanSeries {
    kf: KalmanFilter<2, 1>,
    /// R, for the gain.
    r: f64,
    innovations: bool,
}

/// `x`, `P`, `nis`, then with innovations the rest of the command line's line:
/// `innovation`, `innovation_var`, `log_likelihood`, `gain`.
const KALMAN_COLS: [Col; 7] = [
    Col::f64("x", &[2]),
    Col::shared("P", &[2, 2]),
    Col::f64("nis", &[]),
    Col::f64("innovation", &[]),
    Col::shared("innovation_var", &[]),
    Col::f64("log_likelihood", &[]),
    Col::shared("gain", &[2]),
];

impl SeriesFilter for KalmanSeries {
    #[inline(always)]
    fn sample(&mut self, y: f64, k: usize, out: &mut [&mut [f64]]) -> Result<(), String> {
        let (nis, z, s, ll) = if y.is_nan() {
            self.kf.predict().map_err(|e| e.to_string())?;
            (f64::NAN, f64::NAN, f64::NAN, f64::NAN)
        } else {
            let inn = self.kf.step(&Vector1::new(y)).map_err(|e| e.to_string())?;
            (inn.nis, inn.z[0], inn.s[(0, 0)], inn.log_likelihood())
        };
        let st = self.kf.state();
        put(out[0], k, &[st[0], st[1]]);
        if !out[1].is_empty() {
            put(out[1], k, &mat(self.kf.covariance()));
        }
        out[2][k] = nis;
        if self.innovations {
            out[3][k] = z;
            if !out[4].is_empty() {
                out[4][k] = s;
            }
            out[5][k] = ll;
            if !out[6].is_empty() {
                // K = P(i|i) Hᵀ R⁻¹ (equal to P(i|i−1) Hᵀ S⁻¹), as the command line.
                let p = self.kf.covariance();
                let g = if y.is_nan() {
                    [f64::NAN; 2]
                } else {
                    [p[(0, 0)] / self.r, p[(1, 0)] / self.r]
                };
                put(out[6], k, &g);
            }
        }
        Ok(())
    }
}

/// One Kalman filter per series; NaN samples are missing (predict only).
///
/// The covariance recursion does not depend on the samples, only on which are missing:
/// without a missing sample every series has the same P and innovation variance, which
/// are computed once and returned with `shared` true (the front broadcasts them); with
/// one, each series has its own.
#[pyfunction]
#[pyo3(signature = (y, dt, q, r, x0, p0, innovations))]
#[allow(clippy::too_many_arguments)]
fn kalman<'py>(
    py: Python<'py>,
    y: PyReadonlyArray2<'py, f64>,
    dt: f64,
    q: f64,
    r: f64,
    x0: PyReadonlyArray1<'py, f64>,
    p0: PyReadonlyArray2<'py, f64>,
    innovations: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let model =
        constant_velocity(dt, q, r).map_err(|e| value_error(chain_msg("--dt/--q/--r", &e)))?;
    let (x0, p0) = start(&x0, &p0)?;
    let kf =
        KalmanFilter::new(model, x0, p0).map_err(|e| value_error(chain_msg("--x0/--p0", &e)))?;
    let cols = if innovations {
        &KALMAN_COLS[..]
    } else {
        &KALMAN_COLS[..3]
    };
    run_batch(py, &y, KalmanSeries { kf, r, innovations }, cols)
}

/// The narrow and wide models of SPEC B.6, with the command line's checks.
fn two_models(
    dt: f64,
    q_narrow: f64,
    q_wide: f64,
    r: f64,
) -> PyResult<(LinearModel<2, 1>, LinearModel<2, 1>)> {
    if q_wide.partial_cmp(&q_narrow) != Some(std::cmp::Ordering::Greater) {
        return Err(value_error(format!(
            "--q-wide ({q_wide}) must exceed --q-narrow ({q_narrow})"
        )));
    }
    let narrow = constant_velocity(dt, q_narrow, r)
        .map_err(|e| value_error(chain_msg("--dt/--q-narrow/--r", &e)))?;
    let wide = constant_velocity(dt, q_wide, r)
        .map_err(|e| value_error(chain_msg("--dt/--q-wide/--r", &e)))?;
    Ok((narrow, wide))
}

/// The dual filter per series, and the number of decisions that changed its output.
#[derive(Clone, Copy)]
struct DualSeries {
    f: DualFilter<2, 1>,
    switches: i64,
}

const DUAL_COLS: [Col; 9] = [
    Col::f64("x", &[2]),
    Col::f64("P", &[2, 2]),
    Col::f64("nis", &[]),
    Col::boolean("wide"),
    Col::f64("llr", &[]),
    Col::f64("sum", &[]),
    Col::boolean("decision"),
    Col::f64("x_narrow", &[2]),
    Col::f64("x_wide", &[2]),
];

impl SeriesFilter for DualSeries {
    const SERIES_KEYS: &'static [&'static str] = &["switches"];

    fn sample(&mut self, y: f64, k: usize, out: &mut [&mut [f64]]) -> Result<(), String> {
        // A missing sample adds nothing to the test: no S(i), no decision.
        let (inn, llr, decided) = if y.is_nan() {
            self.f.predict().map_err(|e| e.to_string())?;
            (None, f64::NAN, false)
        } else {
            let st = self.f.step(&Vector1::new(y)).map_err(|e| e.to_string())?;
            self.switches += i64::from(st.decision.is_some_and(|d| d.changed));
            (Some((st.narrow, st.wide)), st.llr, st.decision.is_some())
        };
        let wide = self.f.test().current() == Choice::Wide;
        let chosen = if wide { self.f.wide() } else { self.f.narrow() };
        let nis = inn.map_or(f64::NAN, |(n, w)| if wide { w.nis } else { n.nis });
        let (x, a, b) = (
            chosen.state(),
            self.f.narrow().state(),
            self.f.wide().state(),
        );
        put(out[0], k, &[x[0], x[1]]);
        put(out[1], k, &mat(chosen.covariance()));
        out[2][k] = nis;
        out[3][k] = f64::from(u8::from(wide));
        out[4][k] = llr;
        out[5][k] = self.f.test().sum();
        out[6][k] = f64::from(u8::from(decided));
        put(out[7], k, &[a[0], a[1]]);
        put(out[8], k, &[b[0], b[1]]);
        Ok(())
    }

    fn finish(&self, out: &mut [i64]) {
        out[0] = self.switches;
    }
}

/// The dual filter per series; NaN samples are missing (both filters predict, the test
/// waits).
#[pyfunction]
#[pyo3(signature = (y, dt, q_narrow, q_wide, r, x0, p0, alpha, beta))]
#[allow(clippy::too_many_arguments)]
fn dual<'py>(
    py: Python<'py>,
    y: PyReadonlyArray2<'py, f64>,
    dt: f64,
    q_narrow: f64,
    q_wide: f64,
    r: f64,
    x0: PyReadonlyArray1<'py, f64>,
    p0: PyReadonlyArray2<'py, f64>,
    alpha: f64,
    beta: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (narrow, wide) = two_models(dt, q_narrow, q_wide, r)?;
    let (x0, p0) = start(&x0, &p0)?;
    let t = WaldThresholds::from_error_rates(alpha, beta)
        .map_err(|e| value_error(chain_msg("--alpha/--beta", &e)))?;
    let f = DualFilter::new(narrow, wide, x0, p0, t)
        .map_err(|e| value_error(chain_msg("--x0/--p0", &e)))?;
    run_batch(py, &y, DualSeries { f, switches: 0 }, &DUAL_COLS)
}

/// The IMM estimator per series.
#[derive(Clone, Copy)]
struct ImmSeries(Imm<2, 1, 2>);

const IMM_COLS: [Col; 4] = [
    Col::f64("x", &[2]),
    Col::f64("P", &[2, 2]),
    Col::f64("mu", &[2]),
    Col::f64("log_likelihood", &[]),
];

impl SeriesFilter for ImmSeries {
    fn sample(&mut self, y: f64, k: usize, out: &mut [&mut [f64]]) -> Result<(), String> {
        let ll = if y.is_nan() {
            self.0.predict().map_err(|e| e.to_string())?;
            f64::NAN
        } else {
            let st = self.0.step(&Vector1::new(y)).map_err(|e| e.to_string())?;
            st.log_likelihood
        };
        let (x, mu) = (self.0.state(), self.0.mode_probabilities());
        put(out[0], k, &[x[0], x[1]]);
        put(out[1], k, &mat(self.0.covariance()));
        put(out[2], k, &[mu[0], mu[1]]);
        out[3][k] = ll;
        Ok(())
    }
}

/// The IMM estimator per series; NaN samples are missing (mixing and prediction, the
/// mode probabilities follow the Markov chain).
#[pyfunction]
#[pyo3(signature = (y, dt, q_narrow, q_wide, r, x0, p0, switch_prob))]
#[allow(clippy::too_many_arguments)]
fn imm<'py>(
    py: Python<'py>,
    y: PyReadonlyArray2<'py, f64>,
    dt: f64,
    q_narrow: f64,
    q_wide: f64,
    r: f64,
    x0: PyReadonlyArray1<'py, f64>,
    p0: PyReadonlyArray2<'py, f64>,
    switch_prob: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (narrow, wide) = two_models(dt, q_narrow, q_wide, r)?;
    let (x0, p0) = start(&x0, &p0)?;
    let p = switch_prob;
    if !(p.is_finite() && p > 0.0 && p < 1.0) {
        return Err(value_error(format!(
            "--switch-prob must lie in (0, 1), got {p}"
        )));
    }
    let pi = Matrix2::new(1.0 - p, p, p, 1.0 - p);
    let f = Imm::new([narrow, wide], pi, Vector2::new(0.5, 0.5), x0, p0)
        .map_err(|e| value_error(chain_msg("--x0/--p0", &e)))?;
    run_batch(py, &y, ImmSeries(f), &IMM_COLS)
}
