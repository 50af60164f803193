//! The SPEC B.6 filters on batches of sample series: one Kalman filter, the dual filter
//! (two Kalman filters and Wald's test) and the IMM estimator. Series run in parallel
//! with the GIL released; each writes straight into its slice of the output arrays.

use crate::{chain_msg, detached, value_error};
use numpy::prelude::*;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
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
fn start(x0: &[f64], p0: &[f64]) -> Result<(Vector2<f64>, Matrix2<f64>), String> {
    if x0.len() != 2 {
        return Err(format!(
            "--x0 needs two comma-separated values (amplitude,rate), got {}",
            x0.len()
        ));
    }
    if p0.len() != 4 {
        return Err(format!(
            "p0: a scalar or a 2×2 matrix, got {} values",
            p0.len()
        ));
    }
    if let Some(bad) = p0.iter().find(|x| !x.is_finite()) {
        return Err(format!("--p0 must be finite and > 0, got {bad}"));
    }
    Ok((
        Vector2::new(x0[0], x0[1]),
        Matrix2::new(p0[0], p0[1], p0[2], p0[3]),
    ))
}

/// The samples, (M, S) row-major.
fn series<'a>(y: &'a PyReadonlyArray2<'_, f64>) -> PyResult<(&'a [f64], usize, usize)> {
    let shape = y.shape();
    let s = y
        .as_slice()
        .map_err(|_| value_error("y: the array must be C-contiguous"))?;
    Ok((s, shape[0], shape[1]))
}

/// Run `f` on every series in parallel; the first failing series' error (by index).
fn par_series<F>(m: usize, f: F) -> Result<(), String>
where
    F: Fn(usize) -> Result<(), String> + Sync,
{
    let err = (0..m)
        .into_par_iter()
        .filter_map(|i| f(i).err().map(|e| (i, e)))
        .min_by_key(|(i, _)| *i);
    match err {
        Some((i, e)) => Err(format!("series {i}: {e}")),
        None => Ok(()),
    }
}

/// A raw pointer to an output buffer that the series write in disjoint ranges.
#[derive(Clone, Copy)]
struct Out(*mut f64);
// SAFETY: every series writes only its own range [i·len, (i+1)·len) of the buffer, the
// buffer outlives the parallel loop, and nothing reads it until the loop is over.
unsafe impl Send for Out {}
unsafe impl Sync for Out {}

impl Out {
    fn new(v: &mut [f64]) -> Self {
        Self(v.as_mut_ptr())
    }
    /// The range of series `i` of `len` values.
    ///
    /// # Safety
    /// Distinct series only, within the buffer (see the `Send` impl).
    #[allow(clippy::mut_from_ref)]
    unsafe fn part(&self, i: usize, len: usize) -> &mut [f64] {
        // SAFETY: the caller keeps ranges disjoint and in bounds.
        unsafe { std::slice::from_raw_parts_mut(self.0.add(i * len), len) }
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
    let (x0, p0) = start(x0.as_slice()?, p0.as_slice()?).map_err(value_error)?;
    let kf0 =
        KalmanFilter::new(model, x0, p0).map_err(|e| value_error(chain_msg("--x0/--p0", &e)))?;
    let (ys, m, s) = series(&y)?;
    let shared = !ys.iter().any(|v| v.is_nan());
    let per = if shared { 0 } else { 1 };
    // Shared: P and the innovation variance of one series (m = 1 rows); else of each.
    let rows_p = if shared { m.min(1) } else { m };
    let mut x = vec![0.0; m * s * 2];
    let mut p = vec![0.0; rows_p * s * 4];
    let mut nis = vec![0.0; m * s];
    let mut z = vec![0.0; if innovations { m * s } else { 0 }];
    let mut sv = vec![0.0; if innovations { rows_p * s } else { 0 }];
    let (ox, op, on, oz, os) = (
        Out::new(&mut x),
        Out::new(&mut p),
        Out::new(&mut nis),
        Out::new(&mut z),
        Out::new(&mut sv),
    );
    detached(py, || {
        par_series(m, |i| {
            // Series i writes its own ranges of x, nis and z; P and the innovation
            // variance only when it owns a row of them (series 0 when shared).
            let own_p = !shared || i == 0;
            let ip = i * per;
            // SAFETY: distinct series write distinct ranges (row ip of P is written by
            // series i alone: ip = i, or ip = 0 written by series 0 only).
            let (x, nis) = unsafe { (ox.part(i, s * 2), on.part(i, s)) };
            let mut z = innovations.then(|| unsafe { oz.part(i, s) });
            let mut p = own_p.then(|| unsafe { op.part(ip, s * 4) });
            let mut sv = (own_p && innovations).then(|| unsafe { os.part(ip, s) });
            let mut kf = kf0;
            for (k, &yk) in ys[i * s..(i + 1) * s].iter().enumerate() {
                let (nk, zk, sk) = if yk.is_nan() {
                    kf.predict().map_err(|e| format!("sample {k}: {e}"))?;
                    (f64::NAN, f64::NAN, f64::NAN)
                } else {
                    let inn = kf
                        .step(&Vector1::new(yk))
                        .map_err(|e| format!("sample {k}: {e}"))?;
                    (inn.nis, inn.z[0], inn.s[(0, 0)])
                };
                nis[k] = nk;
                let st = kf.state();
                x[2 * k] = st[0];
                x[2 * k + 1] = st[1];
                if let Some(z) = z.as_deref_mut() {
                    z[k] = zk;
                }
                if let Some(p) = p.as_deref_mut() {
                    let c = kf.covariance();
                    p[4 * k..4 * k + 4].copy_from_slice(&[
                        c[(0, 0)],
                        c[(0, 1)],
                        c[(1, 0)],
                        c[(1, 1)],
                    ]);
                }
                if let Some(sv) = sv.as_deref_mut() {
                    sv[k] = sk;
                }
            }
            Ok(())
        })
    })?;
    let d = PyDict::new(py);
    d.set_item("x", x.into_pyarray(py).reshape([m, s, 2])?)?;
    d.set_item("P", p.into_pyarray(py).reshape([rows_p, s, 2, 2])?)?;
    d.set_item("nis", nis.into_pyarray(py).reshape([m, s])?)?;
    if innovations {
        d.set_item("innovation", z.into_pyarray(py).reshape([m, s])?)?;
        d.set_item("innovation_var", sv.into_pyarray(py).reshape([rows_p, s])?)?;
    }
    d.set_item("shared", shared)?;
    Ok(d)
}

/// The narrow and wide models of SPEC B.6, with the command line's checks.
fn two_models(
    dt: f64,
    q_narrow: f64,
    q_wide: f64,
    r: f64,
) -> Result<(LinearModel<2, 1>, LinearModel<2, 1>), String> {
    if q_wide.partial_cmp(&q_narrow) != Some(std::cmp::Ordering::Greater) {
        return Err(format!(
            "--q-wide ({q_wide}) must exceed --q-narrow ({q_narrow})"
        ));
    }
    let narrow =
        constant_velocity(dt, q_narrow, r).map_err(|e| chain_msg("--dt/--q-narrow/--r", &e))?;
    let wide = constant_velocity(dt, q_wide, r).map_err(|e| chain_msg("--dt/--q-wide/--r", &e))?;
    Ok((narrow, wide))
}

fn no_nan(y: &[f64], s: usize, what: &str) -> Result<(), String> {
    match y.iter().position(|v| !v.is_finite()) {
        Some(k) => Err(format!(
            "y[{}, {}] is {}: {what} takes no missing samples",
            k / s.max(1),
            k % s.max(1),
            y[k]
        )),
        None => Ok(()),
    }
}

/// The dual filter per series.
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
    let (narrow, wide) = two_models(dt, q_narrow, q_wide, r).map_err(value_error)?;
    let (x0, p0) = start(x0.as_slice()?, p0.as_slice()?).map_err(value_error)?;
    let t = WaldThresholds::from_error_rates(alpha, beta)
        .map_err(|e| value_error(chain_msg("--alpha/--beta", &e)))?;
    let d0 = DualFilter::new(narrow, wide, x0, p0, t)
        .map_err(|e| value_error(chain_msg("--x0/--p0", &e)))?;
    let (ys, m, s) = series(&y)?;
    no_nan(ys, s, "dual").map_err(value_error)?;
    let mut x = vec![0.0; m * s * 2];
    let mut xn = vec![0.0; m * s * 2];
    let mut xw = vec![0.0; m * s * 2];
    let mut wide_on = vec![0.0; m * s];
    let mut llr = vec![0.0; m * s];
    let mut decided = vec![0.0; m * s];
    let mut switches = vec![0.0; m];
    let o = [
        Out::new(&mut x),
        Out::new(&mut xn),
        Out::new(&mut xw),
        Out::new(&mut wide_on),
        Out::new(&mut llr),
        Out::new(&mut decided),
        Out::new(&mut switches),
    ];
    detached(py, || {
        par_series(m, |i| {
            // SAFETY: series i writes only its own ranges.
            let (x, xn, xw, wd, llr, dec, sw) = unsafe {
                (
                    o[0].part(i, 2 * s),
                    o[1].part(i, 2 * s),
                    o[2].part(i, 2 * s),
                    o[3].part(i, s),
                    o[4].part(i, s),
                    o[5].part(i, s),
                    o[6].part(i, 1),
                )
            };
            let mut f = d0;
            let mut n_sw = 0u64;
            for (k, &yk) in ys[i * s..(i + 1) * s].iter().enumerate() {
                let st = f
                    .step(&Vector1::new(yk))
                    .map_err(|e| format!("sample {k}: {e}"))?;
                let (a, b) = (f.narrow().state(), f.wide().state());
                x[2 * k..2 * k + 2].copy_from_slice(&[st.x[0], st.x[1]]);
                xn[2 * k..2 * k + 2].copy_from_slice(&[a[0], a[1]]);
                xw[2 * k..2 * k + 2].copy_from_slice(&[b[0], b[1]]);
                wd[k] = f64::from(u8::from(st.choice == Choice::Wide));
                llr[k] = st.llr;
                dec[k] = f64::from(u8::from(st.decision.is_some()));
                n_sw += u64::from(st.decision.is_some_and(|d| d.changed));
            }
            sw[0] = n_sw as f64;
            Ok(())
        })
    })?;
    let d = PyDict::new(py);
    d.set_item("x", x.into_pyarray(py).reshape([m, s, 2])?)?;
    d.set_item("x_narrow", xn.into_pyarray(py).reshape([m, s, 2])?)?;
    d.set_item("x_wide", xw.into_pyarray(py).reshape([m, s, 2])?)?;
    let wide_b: Vec<bool> = wide_on.iter().map(|v| *v != 0.0).collect();
    d.set_item("wide", wide_b.into_pyarray(py).reshape([m, s])?)?;
    d.set_item("llr", llr.into_pyarray(py).reshape([m, s])?)?;
    let dec_b: Vec<bool> = decided.iter().map(|v| *v != 0.0).collect();
    d.set_item("decision", dec_b.into_pyarray(py).reshape([m, s])?)?;
    let sw: Vec<i64> = switches.iter().map(|v| *v as i64).collect();
    d.set_item("switches", sw.into_pyarray(py))?;
    Ok(d)
}

/// The IMM estimator per series.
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
    let (narrow, wide) = two_models(dt, q_narrow, q_wide, r).map_err(value_error)?;
    let (x0, p0) = start(x0.as_slice()?, p0.as_slice()?).map_err(value_error)?;
    let p = switch_prob;
    if !(p.is_finite() && p > 0.0 && p < 1.0) {
        return Err(value_error(format!(
            "--switch-prob must lie in (0, 1), got {p}"
        )));
    }
    let pi = Matrix2::new(1.0 - p, p, p, 1.0 - p);
    let f0 = Imm::new([narrow, wide], pi, Vector2::new(0.5, 0.5), x0, p0)
        .map_err(|e| value_error(chain_msg("--x0/--p0", &e)))?;
    let (ys, m, s) = series(&y)?;
    no_nan(ys, s, "imm").map_err(value_error)?;
    let mut x = vec![0.0; m * s * 2];
    let mut pp = vec![0.0; m * s * 4];
    let mut mu = vec![0.0; m * s * 2];
    let mut ll = vec![0.0; m * s];
    let o = [
        Out::new(&mut x),
        Out::new(&mut pp),
        Out::new(&mut mu),
        Out::new(&mut ll),
    ];
    detached(py, || {
        par_series(m, |i| {
            // SAFETY: series i writes only its own ranges.
            let (x, pp, mu, ll) = unsafe {
                (
                    o[0].part(i, 2 * s),
                    o[1].part(i, 4 * s),
                    o[2].part(i, 2 * s),
                    o[3].part(i, s),
                )
            };
            let mut f = f0;
            for (k, &yk) in ys[i * s..(i + 1) * s].iter().enumerate() {
                let st = f
                    .step(&Vector1::new(yk))
                    .map_err(|e| format!("sample {k}: {e}"))?;
                x[2 * k..2 * k + 2].copy_from_slice(&[st.x[0], st.x[1]]);
                pp[4 * k..4 * k + 4].copy_from_slice(&[
                    st.p[(0, 0)],
                    st.p[(0, 1)],
                    st.p[(1, 0)],
                    st.p[(1, 1)],
                ]);
                mu[2 * k..2 * k + 2].copy_from_slice(&[st.mu[0], st.mu[1]]);
                ll[k] = st.log_likelihood;
            }
            Ok(())
        })
    })?;
    let d = PyDict::new(py);
    d.set_item("x", x.into_pyarray(py).reshape([m, s, 2])?)?;
    d.set_item("P", pp.into_pyarray(py).reshape([m, s, 2, 2])?)?;
    d.set_item("mu", mu.into_pyarray(py).reshape([m, s, 2])?)?;
    d.set_item("log_likelihood", ll.into_pyarray(py).reshape([m, s])?)?;
    Ok(d)
}
