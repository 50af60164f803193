//! Part A: beams, velocity, surface normal, range ambiguity resolution, and the descent
//! simulation (the statistical trial is [`crate::trial`]).

use crate::{chain_msg, detached, json_to_py, param_msg, value_error, Out};
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2, PyFixedUnicode, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radnav_io::lander::columns::{Column, ColumnSink, Table};
use radnav_io::lander::presets::preset;
use radnav_io::lander::scenario::Scenario;
use radnav_io::simulate::SimulationOutput;
use radnav_lander::ambiguity::crt::Ratios;
use radnav_lander::ambiguity::{
    ml, seed, CrtResolver, MlResolver, Observation, Prior, Resolution, Resolver, SeedResolver,
    Status,
};
use radnav_lander::beams::BeamSet;
use radnav_lander::descent::{standard_resolver, CycleRecord, Descent, DescentSink, SlotRecord};
use radnav_lander::surface::{lsq_plane, seed_normal, SeedVariant};
use radnav_lander::velocity::solve_velocity;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(beams, m)?)?;
    m.add_function(wrap_pyfunction!(velocity, m)?)?;
    m.add_function(wrap_pyfunction!(normal, m)?)?;
    m.add_function(wrap_pyfunction!(resolve, m)?)?;
    m.add_function(wrap_pyfunction!(rust_resolve_loop_ns, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(preset_names, m)?)?;
    m.add_function(wrap_pyfunction!(preset_text, m)?)?;
    Ok(())
}

/// The beam set of ψ (one value or one per beam) and φ, degrees, with the command line's
/// checks and messages (`--psi-deg`, `--phi-deg`).
pub(crate) fn beam_set(psi_deg: &[f64], phi_deg: &[f64]) -> Result<BeamSet, String> {
    let phi = phi_deg.to_vec();
    let psi: Vec<f64> = match psi_deg.len() {
        1 => vec![psi_deg[0]; phi.len()],
        n if n == phi.len() => psi_deg.to_vec(),
        n => {
            return Err(format!(
                "--psi-deg has {n} values but there are {} beams (--phi-deg)",
                phi.len()
            ))
        }
    };
    if phi.len() < 3 {
        return Err(format!(
            "--phi-deg: {} beam(s), at least 3 needed",
            phi.len()
        ));
    }
    if let Some(bad) = psi.iter().find(|x| !x.is_finite()) {
        return Err(format!("--psi-deg: beam angles must be finite, got {bad}"));
    }
    if let Some(bad) = phi.iter().find(|x| !x.is_finite()) {
        return Err(format!("--phi-deg: beam angles must be finite, got {bad}"));
    }
    if let Some(bad) = psi.iter().find(|x| !(0.0 < **x && **x < 90.0)) {
        return Err(format!("--psi-deg: each ψ must be in (0, 90)°, got {bad}"));
    }
    let angles: Vec<(f64, f64)> = psi
        .iter()
        .zip(&phi)
        .map(|(p, f)| (p.to_radians(), f.to_radians()))
        .collect();
    BeamSet::new(&angles).map_err(|e| chain_msg("--psi-deg/--phi-deg", &e))
}

/// A resolver's construction error as `radnav lander resolve` words it: a refused
/// setting by the command's flag ([`radnav_io::flags::resolve_flag`]).
fn resolver_msg(context: &str, e: radnav_lander::ambiguity::AmbiguityError) -> String {
    let flag = radnav_io::flags::resolve_flag;
    let param = e.invalid_parameter().map(|(p, r)| (p, r.to_string()));
    param_msg(context, &e, param, flag)
}

/// A row-major (rows, cols) float64 array as a slice, or an error naming `what`.
fn rows<'a>(a: &'a PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<(&'a [f64], usize, usize)> {
    let shape = a.shape();
    let s = a
        .as_slice()
        .map_err(|_| value_error(format!("{what}: the array must be C-contiguous")))?;
    Ok((s, shape[0], shape[1]))
}

fn slice1<'a>(a: &'a PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| value_error(format!("{what}: the array must be C-contiguous")))
}

/// A NaN as a lost beam.
fn opt_row(row: &[f64]) -> Vec<Option<f64>> {
    row.iter().map(|x| (!x.is_nan()).then_some(*x)).collect()
}

/// Map rows in parallel; the first failing row's error, prefixed with its index.
fn par_rows<T: Send>(
    m: usize,
    f: impl Fn(usize) -> Result<T, String> + Sync,
) -> Result<Vec<T>, String> {
    let out: Vec<Result<T, String>> = (0..m).into_par_iter().with_min_len(256).map(&f).collect();
    let mut v = Vec::with_capacity(m);
    for (i, r) in out.into_iter().enumerate() {
        v.push(r.map_err(|e| format!("row {i}: {e}"))?);
    }
    Ok(v)
}

/// The unit vectors of the beams, (N, 3), instrument frame.
#[pyfunction]
fn beams<'py>(
    py: Python<'py>,
    psi_deg: Vec<f64>,
    phi_deg: Vec<f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let b = beam_set(&psi_deg, &phi_deg).map_err(value_error)?;
    let v: Vec<f64> = (0..b.len()).flat_map(|i| b.u(i).to_array()).collect();
    Ok(v.into_pyarray(py))
}

/// Velocity by least squares per row of range rates (M, N); NaN is a lost beam.
#[pyfunction]
fn velocity<'py>(
    py: Python<'py>,
    range_rates_mps: PyReadonlyArray2<'py, f64>,
    psi_deg: Vec<f64>,
    phi_deg: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let b = beam_set(&psi_deg, &phi_deg).map_err(value_error)?;
    let (data, m, n) = rows(&range_rates_mps, "range_rates_mps")?;
    if n != b.len() {
        return Err(value_error(format!(
            "range_rates_mps has {n} columns but there are {} beams",
            b.len()
        )));
    }
    let sols = detached(py, || {
        par_rows(m, |i| {
            let rates = opt_row(&data[i * n..(i + 1) * n]);
            solve_velocity(&b, &rates).map_err(|e| chain_msg("", &e))
        })
    })?;
    let d = PyDict::new(py);
    let mut v = Vec::with_capacity(3 * m);
    let mut e = Vec::with_capacity(m);
    let mut r = Vec::with_capacity(n * m);
    let mut used = Vec::with_capacity(m);
    for s in &sols {
        v.extend(s.velocity_mps.to_array());
        e.push(s.error_velocity_mps.unwrap_or(f64::NAN));
        r.extend(s.residuals_mps.iter().map(|x| x.unwrap_or(f64::NAN)));
        used.push(s.beams_used as i64);
    }
    d.set_item("velocity_mps", v.into_pyarray(py))?;
    d.set_item("error_velocity_mps", e.into_pyarray(py))?;
    d.set_item("residuals_mps", r.into_pyarray(py))?;
    d.set_item("beams_used", used.into_pyarray(py))?;
    Ok(d)
}

/// Surface normal per row of slant ranges (M, N); NaN is a lost beam (`lsq` only).
#[pyfunction]
fn normal<'py>(
    py: Python<'py>,
    ranges_m: PyReadonlyArray2<'py, f64>,
    method: &str,
    psi_deg: Vec<f64>,
    phi_deg: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let b = beam_set(&psi_deg, &phi_deg).map_err(value_error)?;
    let variant = match method {
        "seed" => Some(SeedVariant::Corrected),
        "seed-literal" => Some(SeedVariant::Literal),
        "lsq" => None,
        other => {
            return Err(value_error(format!(
                "method: unknown method {other:?}; use seed|seed-literal|lsq"
            )))
        }
    };
    let (data, m, n) = rows(&ranges_m, "ranges_m")?;
    if n != b.len() {
        return Err(value_error(format!(
            "ranges_m has {n} columns but there are {} beams",
            b.len()
        )));
    }
    let ests = detached(py, || {
        par_rows(m, |i| {
            let r = opt_row(&data[i * n..(i + 1) * n]);
            let used = r.iter().flatten().count();
            let est = match variant {
                Some(v) => seed_normal(&b, &r, v),
                None => lsq_plane(&b, &r),
            }
            .map_err(|e| chain_msg("", &e))?;
            Ok((est, used))
        })
    })?;
    let d = PyDict::new(py);
    let mut nv = Vec::with_capacity(3 * m);
    let (mut txy, mut txz, mut h, mut p, mut used) = (
        Vec::with_capacity(m),
        Vec::with_capacity(m),
        Vec::with_capacity(m),
        Vec::with_capacity(m),
        Vec::with_capacity(m),
    );
    for (est, u) in &ests {
        nv.extend(est.normal.to_array());
        txy.push(est.theta_xy_rad.to_degrees());
        txz.push(est.theta_xz_rad.to_degrees());
        h.push(est.height_m);
        p.push(if *u > 3 { est.planarity } else { f64::NAN });
        used.push(*u as i64);
    }
    d.set_item("normal", nv.into_pyarray(py))?;
    d.set_item("theta_xy_deg", txy.into_pyarray(py))?;
    d.set_item("theta_xz_deg", txz.into_pyarray(py))?;
    d.set_item("height_m", h.into_pyarray(py))?;
    d.set_item("planarity", p.into_pyarray(py))?;
    d.set_item("beams_used", used.into_pyarray(py))?;
    Ok(d)
}

/// The configured resolver of one `resolve` call.
enum AnyResolver {
    Seed(Box<SeedResolver>),
    Crt(Box<CrtResolver>),
    Ml(Box<MlResolver>),
}

/// One row's answer: range, n, status code, margin and three method-specific values
/// (crt: inside, bound; ml: cost_best, cost_second, p_wrong).
type RowOut = (f64, [i64; 8], u8, f64, [f64; 3]);

fn status_code(s: Status) -> u8 {
    match s {
        Status::Fixed => 0,
        Status::Prior => 1,
        Status::Held => 2,
        Status::Failed => 3,
    }
}

/// The command line's null rules: NaN where it prints null, an error for any other
/// non-finite value.
fn absent_if(x: f64, absent_ok: bool, field: &str) -> Result<f64, String> {
    if x.is_finite() {
        Ok(x)
    } else if absent_ok {
        Ok(f64::NAN)
    } else {
        Err(format!(
            "{field} is {x}: the resolution is not a finite number (degenerate input)"
        ))
    }
}

fn common(res: &Resolution) -> Result<(f64, [i64; 8], u8, f64), String> {
    let failed = res.status == Status::Failed;
    let range = absent_if(res.range_m, failed, "range_m")?;
    let margin = absent_if(
        res.margin,
        res.margin == f64::INFINITY || (failed && res.margin.is_nan()),
        "margin",
    )?;
    Ok((range, res.n, status_code(res.status), margin))
}

impl AnyResolver {
    #[allow(clippy::too_many_arguments)]
    fn build(
        method: &str,
        l: &[f64],
        max_range_m: f64,
        k: i64,
        delta: f64,
        failure_rate: f64,
        sigma_rel: f64,
        sigma_min_range_m: f64,
        ratios: Option<Vec<i64>>,
    ) -> Result<Self, String> {
        match method {
            "seed" => {
                if l.len() != 2 {
                    return Err(format!(
                        "--method seed takes exactly two half-wavelengths (older, newer), got {}",
                        l.len()
                    ));
                }
                let r = SeedResolver::new(l[0], l[1], k, max_range_m, delta)
                    .map_err(|e| resolver_msg("--method seed", e))?
                    .with_bucket_table(seed::DEFAULT_BUCKETS);
                Ok(Self::Seed(Box::new(r)))
            }
            "crt" => {
                let r = match &ratios {
                    Some(g) => Ratios::from_gamma(l, g)
                        .and_then(|g| CrtResolver::with_ratios(l, g, max_range_m)),
                    None => CrtResolver::new(l, max_range_m),
                }
                .map_err(|e| resolver_msg("--method crt", e))?;
                Ok(Self::Crt(Box::new(r)))
            }
            "ml" => {
                let r = MlResolver::new(l, max_range_m)
                    .and_then(|r| r.with_failure_rate(failure_rate))
                    .and_then(|r| r.with_relative_sigma(sigma_rel, sigma_min_range_m))
                    .map_err(|e| resolver_msg("--method ml", e))?;
                Ok(Self::Ml(Box::new(r)))
            }
            other => Err(format!("method: unknown method {other:?}; use seed|crt|ml")),
        }
    }

    fn n_freqs(&self) -> usize {
        match self {
            Self::Seed(r) => r.half_wavelengths_m().len(),
            Self::Crt(r) => r.half_wavelengths_m().len(),
            Self::Ml(r) => r.half_wavelengths_m().len(),
        }
    }

    /// One epoch, with the command line's checks of the prior.
    fn one(
        &self,
        b: &[f64],
        sigmas: Option<&[f64]>,
        prior: f64,
        prior_sigma: f64,
    ) -> Result<RowOut, String> {
        if !prior_sigma.is_nan() && prior.is_nan() {
            return Err("prior_sigma_m given without prior_m".into());
        }
        let obs = Observation {
            residues_m: b,
            sigmas_m: sigmas,
            prior: (!prior.is_nan()).then(|| Prior {
                range_m: prior,
                sigma_m: if prior_sigma.is_nan() {
                    0.0
                } else {
                    prior_sigma
                },
            }),
        };
        let nan3 = [f64::NAN; 3];
        match self {
            Self::Seed(r) => {
                let res = r.resolve(&obs).map_err(|e| e.to_string())?;
                let (a, n, s, m) = common(&res)?;
                Ok((a, n, s, m, nan3))
            }
            Self::Crt(r) => {
                let (res, inside) = r.resolve_detailed(&obs).map_err(|e| e.to_string())?;
                let (a, n, s, m) = common(&res)?;
                Ok((
                    a,
                    n,
                    s,
                    m,
                    [
                        f64::from(u8::from(inside)),
                        r.guaranteed_bound_m(),
                        f64::NAN,
                    ],
                ))
            }
            Self::Ml(r) => {
                if !prior.is_nan() && prior_sigma.is_nan() {
                    return Err("ml needs prior_sigma_m with prior_m".into());
                }
                let det = r.resolve_detailed(&obs).map_err(|e| e.to_string())?;
                let (a, n, s, m) = common(&det.resolution)?;
                let failed = det.resolution.status == Status::Failed;
                let cb = absent_if(det.cost_best, failed, "cost_best")?;
                let cs = absent_if(
                    det.cost_second,
                    det.cost_second == f64::INFINITY,
                    "cost_second",
                )?;
                Ok((a, n, s, m, [cb, cs, det.p_wrong]))
            }
        }
    }
}

/// Inputs of one `resolve` call, as slices.
struct ResolveIn<'a> {
    b: &'a [f64],
    k: usize,
    prior: Option<&'a [f64]>,
    prior_sigma: Option<&'a [f64]>,
    sigmas: Option<&'a [f64]>,
}

impl ResolveIn<'_> {
    #[inline]
    fn row(&self, r: &AnyResolver, i: usize) -> Result<RowOut, String> {
        let k = self.k;
        r.one(
            &self.b[i * k..(i + 1) * k],
            self.sigmas.map(|s| &s[i * k..(i + 1) * k]),
            self.prior.map_or(f64::NAN, |p| p[i]),
            self.prior_sigma.map_or(f64::NAN, |p| p[i]),
        )
    }
}

/// A status as numpy's `<U6` (the width of the longest, "failed").
const fn status_str(s: &[u8]) -> PyFixedUnicode<6> {
    let mut a = [0; 6];
    let mut i = 0;
    while i < s.len() {
        a[i] = s[i] as u32;
        i += 1;
    }
    PyFixedUnicode(a)
}

/// The statuses, in the order of their codes ([`status_code`]).
const STATUS_STR: [PyFixedUnicode<6>; 4] = [
    status_str(b"fixed"),
    status_str(b"prior"),
    status_str(b"held"),
    status_str(b"failed"),
];

/// The output columns of one `resolve` call: the buffers of the numpy arrays returned,
/// filled in place (no copy, no conversion after the call).
struct ResolveOut {
    range: Out<f64>,
    /// (M, K), row-major.
    n: Out<i64>,
    status: Out<PyFixedUnicode<6>>,
    margin: Out<f64>,
    /// crt: `inside`.
    inside: Option<Out<bool>>,
    /// crt: `bound_m`; ml: `cost_best`, `cost_second`, `p_wrong`.
    extra: Vec<Out<f64>>,
}

/// Resolve every row into `out`, chunk by chunk in parallel; the first failing row's
/// error, prefixed with its index.
fn resolve_all(
    r: &AnyResolver,
    inp: &ResolveIn<'_>,
    m: usize,
    out: &ResolveOut,
    threads: usize,
) -> Result<(), String> {
    const CHUNK: usize = 4096;
    let k = inp.k;
    let work = |c: usize| -> Option<(usize, String)> {
        let lo = c * CHUNK;
        let len = CHUNK.min(m - lo);
        // SAFETY: chunk c alone writes rows lo..lo + len of every column.
        let (range, n, status, margin) = unsafe {
            (
                out.range.part(lo, len),
                out.n.part(lo * k, len * k),
                out.status.part(lo, len),
                out.margin.part(lo, len),
            )
        };
        // SAFETY: as above.
        let mut inside = out.inside.as_ref().map(|o| unsafe { o.part(lo, len) });
        let mut extra: Vec<&mut [f64]> = out
            .extra
            .iter()
            .map(|o| unsafe { o.part(lo, len) })
            .collect();
        // crt's first extra value is `inside`, which has its own column.
        let skip = usize::from(inside.is_some());
        for j in 0..len {
            let (a, nn, s, mg, ex) = match inp.row(r, lo + j) {
                Ok(v) => v,
                Err(e) => return Some((lo + j, e)),
            };
            range[j] = a;
            n[j * k..(j + 1) * k].copy_from_slice(&nn[..k]);
            status[j] = STATUS_STR[usize::from(s)];
            margin[j] = mg;
            if let Some(inside) = inside.as_deref_mut() {
                inside[j] = ex[0] != 0.0;
            }
            for (col, v) in extra.iter_mut().zip(&ex[skip..]) {
                col[j] = *v;
            }
        }
        None
    };
    let chunks = m.div_ceil(CHUNK);
    let run = || {
        (0..chunks)
            .into_par_iter()
            .filter_map(work)
            .min_by_key(|(i, _)| *i)
    };
    let first_err = if threads == 0 {
        run()
    } else {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| format!("threads: {e}"))?
            .install(run)
    };
    match first_err {
        Some((i, e)) => Err(format!("row {i}: {e}")),
        None => Ok(()),
    }
}

/// Range ambiguity resolution of every row of residues (M, K).
#[pyfunction]
#[pyo3(signature = (residues_m, half_wavelengths_m, method, prior_m, prior_sigma_m, sigmas_m, max_range_m, k, delta, failure_rate, sigma_rel, sigma_min_range_m, ratios, threads))]
#[allow(clippy::too_many_arguments)]
fn resolve<'py>(
    py: Python<'py>,
    residues_m: PyReadonlyArray2<'py, f64>,
    half_wavelengths_m: Vec<f64>,
    method: &str,
    prior_m: Option<PyReadonlyArray1<'py, f64>>,
    prior_sigma_m: Option<PyReadonlyArray1<'py, f64>>,
    sigmas_m: Option<PyReadonlyArray2<'py, f64>>,
    max_range_m: f64,
    k: i64,
    delta: f64,
    failure_rate: Option<f64>,
    sigma_rel: Option<f64>,
    sigma_min_range_m: Option<f64>,
    ratios: Option<Vec<i64>>,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let r = AnyResolver::build(
        method,
        &half_wavelengths_m,
        max_range_m,
        k,
        delta,
        failure_rate.unwrap_or(ml::DEFAULT_FAILURE_RATE),
        sigma_rel.unwrap_or(ml::DEFAULT_SIGMA_REL),
        sigma_min_range_m.unwrap_or(ml::DEFAULT_MIN_SIGMA_RANGE_M),
        ratios,
    )
    .map_err(value_error)?;
    let (b, m, kk) = rows(&residues_m, "residues_m")?;
    if kk != r.n_freqs() {
        return Err(value_error(format!(
            "residues_m has {kk} columns but there are {} half-wavelengths",
            r.n_freqs()
        )));
    }
    let prior = prior_m.as_ref().map(|a| slice1(a, "prior_m")).transpose()?;
    let prior_sigma = prior_sigma_m
        .as_ref()
        .map(|a| slice1(a, "prior_sigma_m"))
        .transpose()?;
    let sig = sigmas_m
        .as_ref()
        .map(|a| rows(a, "sigmas_m").map(|x| x.0))
        .transpose()?;
    for (name, len, want) in [
        ("prior_m", prior.map(<[f64]>::len), m),
        ("prior_sigma_m", prior_sigma.map(<[f64]>::len), m),
        ("sigmas_m", sig.map(<[f64]>::len), m * kk),
    ] {
        if let Some(l) = len {
            if l != want {
                return Err(value_error(format!("{name}: {l} values, expected {want}")));
            }
        }
    }
    let inp = ResolveIn {
        b,
        k: kk,
        prior,
        prior_sigma,
        sigmas: sig,
    };
    // The outputs are numpy's own arrays (its allocator, large pages for large arrays),
    // written in place while the GIL is released.
    let range = PyArray1::<f64>::zeros(py, m, false);
    let n = PyArray2::<i64>::zeros(py, [m, kk], false);
    let status = PyArray1::<PyFixedUnicode<6>>::zeros(py, m, false);
    let margin = PyArray1::<f64>::zeros(py, m, false);
    let (inside, extra_names): (_, &[&str]) = match r {
        AnyResolver::Seed(_) => (None, &[]),
        AnyResolver::Crt(_) => (Some(PyArray1::<bool>::zeros(py, m, false)), &["bound_m"]),
        AnyResolver::Ml(_) => (None, &["cost_best", "cost_second", "p_wrong"]),
    };
    let extra: Vec<_> = extra_names
        .iter()
        .map(|_| PyArray1::<f64>::zeros(py, m, false))
        .collect();
    {
        let mut range_w = range.readwrite();
        let mut n_w = n.readwrite();
        let mut status_w = status.readwrite();
        let mut margin_w = margin.readwrite();
        let mut inside_w = inside.as_ref().map(|a| a.readwrite());
        let mut extra_w: Vec<_> = extra.iter().map(|a| a.readwrite()).collect();
        let out = ResolveOut {
            range: Out::new(range_w.as_slice_mut()?),
            n: Out::new(n_w.as_slice_mut()?),
            status: Out::new(status_w.as_slice_mut()?),
            margin: Out::new(margin_w.as_slice_mut()?),
            inside: inside_w
                .as_mut()
                .map(|a| a.as_slice_mut().map(Out::new))
                .transpose()?,
            extra: extra_w
                .iter_mut()
                .map(|a| a.as_slice_mut().map(Out::new))
                .collect::<Result<_, _>>()?,
        };
        detached(py, || resolve_all(&r, &inp, m, &out, threads))?;
    }
    let d = PyDict::new(py);
    d.set_item("range_m", range)?;
    d.set_item("n", n)?;
    d.set_item("status", status)?;
    d.set_item("margin", margin)?;
    if let Some(inside) = inside {
        d.set_item("inside", inside)?;
    }
    for (name, a) in extra_names.iter().zip(extra) {
        d.set_item(name, a)?;
    }
    Ok(d)
}

/// Benchmark aid: the per-epoch CPU cost, ns, of the plain Rust loop over the same
/// resolver call `resolve` makes (one thread, no Python, no output arrays), best of
/// `repeats` passes over the rows.
#[pyfunction]
fn rust_resolve_loop_ns(
    py: Python<'_>,
    residues_m: PyReadonlyArray2<'_, f64>,
    half_wavelengths_m: Vec<f64>,
    method: &str,
    repeats: usize,
) -> PyResult<f64> {
    let r = AnyResolver::build(
        method,
        &half_wavelengths_m,
        7300.0,
        4,
        0.05,
        ml::DEFAULT_FAILURE_RATE,
        ml::DEFAULT_SIGMA_REL,
        ml::DEFAULT_MIN_SIGMA_RANGE_M,
        None,
    )
    .map_err(value_error)?;
    let (b, m, k) = rows(&residues_m, "residues_m")?;
    if k != r.n_freqs() || m == 0 {
        return Err(value_error(
            "residues_m: shape does not fit the half-wavelengths",
        ));
    }
    detached(py, || {
        let mut best = f64::INFINITY;
        for _ in 0..repeats.max(1) {
            let t = std::time::Instant::now();
            let mut acc = 0.0;
            for i in 0..m {
                if let Ok(o) = r.one(&b[i * k..(i + 1) * k], None, f64::NAN, f64::NAN) {
                    acc += o.0;
                }
            }
            std::hint::black_box(acc);
            best = best.min(t.elapsed().as_secs_f64() * 1e9 / m as f64);
        }
        Ok(best)
    })
}

/// The names of the built-in lander presets.
#[pyfunction]
fn preset_names() -> Vec<&'static str> {
    radnav_io::lander::presets::PRESETS
        .iter()
        .map(|p| p.name)
        .collect()
}

/// A built-in lander preset's TOML text.
#[pyfunction]
fn preset_text(name: &str) -> PyResult<&'static str> {
    preset(name).map(|p| p.text).ok_or_else(|| {
        value_error(format!(
            "unknown preset {name:?}; `radnav lander presets` lists them"
        ))
    })
}

/// A scenario's text, its label and the directory its relative paths start from:
/// `scenario` is a path to a TOML file or the TOML text itself (it has a newline or an
/// `=`); else the preset `preset`.
pub(crate) fn scenario_source(
    preset_name: &str,
    scenario: Option<&str>,
    label_prefix: bool,
) -> Result<(String, String, PathBuf), String> {
    match scenario {
        Some(s) if s.contains('\n') || s.contains('=') => Ok((
            s.to_string(),
            if label_prefix {
                "scenario:<text>".into()
            } else {
                "<text>".into()
            },
            PathBuf::from("."),
        )),
        Some(path) => {
            let p = Path::new(path);
            let text = std::fs::read_to_string(p)
                .map_err(|e| format!("cannot read scenario {}: {e}", p.display()))?;
            Ok((
                text,
                if label_prefix {
                    format!("scenario:{}", p.display())
                } else {
                    p.display().to_string()
                },
                p.parent()
                    .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
            ))
        }
        None => {
            let p = preset(preset_name).ok_or_else(|| {
                format!("unknown preset {preset_name:?}; `radnav lander presets` lists them")
            })?;
            Ok((
                p.text.to_string(),
                format!("preset:{preset_name}"),
                PathBuf::from("."),
            ))
        }
    }
}

/// Both tables and the files' sink at once.
struct Tee<'a> {
    cols: &'a mut ColumnSink,
    files: &'a mut SimulationOutput,
}

impl DescentSink for Tee<'_> {
    fn slot(&mut self, r: &SlotRecord) {
        self.cols.slot(r);
        self.files.slot(r);
    }
    fn cycle(&mut self, c: &CycleRecord) {
        self.cols.cycle(c);
        self.files.cycle(c);
    }
}

/// A temporary directory removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> std::io::Result<Self> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static COUNT: AtomicU64 = AtomicU64::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let p = std::env::temp_dir().join(format!(
            "radnav-py-{}-{}-{nanos}",
            std::process::id(),
            COUNT.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir(&p)?;
        Ok(Self(p))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn table_dict<'py>(py: Python<'py>, t: Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, col) in t.columns {
        match col {
            Column::F64(v) => d.set_item(name, v.into_pyarray(py))?,
            Column::I64(v) => d.set_item(name, v.into_pyarray(py))?,
            Column::Str(v) => d.set_item(name, v)?,
        }
    }
    Ok(d)
}

/// Fly and process one descent: the measurement and estimate tables and the summary.
#[pyfunction]
#[pyo3(signature = (preset, scenario, seed, allow_large))]
fn simulate<'py>(
    py: Python<'py>,
    preset: &str,
    scenario: Option<&str>,
    seed: Option<u64>,
    allow_large: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let (cols, summary) = detached(py, || {
        let (text, name, base) = scenario_source(preset, scenario, false)?;
        let mut sc = Scenario::parse(&text, &name).map_err(|e| chain_msg("", &e))?;
        if let Some(s) = seed {
            sc.seed = s;
        }
        let params = sc
            .to_params(&text, &name, &base)
            .map_err(|e| chain_msg("", &e))?;
        let est = radnav_io::lander::bounds::WorkEstimate::of(&params)
            .ok_or_else(|| format!("scenario {name}: invalid trajectory"))?;
        radnav_io::lander::bounds::check(
            &est,
            radnav_io::lander::bounds::Work::Simulate,
            &sc,
            &text,
            &name,
            allow_large,
        )
        .map_err(|e| chain_msg("", &e))?;
        let descent = Descent::new(params, &standard_resolver)
            .map_err(|e| chain_msg(&format!("scenario {name}"), &e))?;
        let dir = TempDir::new().map_err(|e| format!("cannot make a temporary directory: {e}"))?;
        let carrier_hz = sc.instrument.carrier_mhz * 1e6;
        let mut files = SimulationOutput::create(&dir.0, &descent, carrier_hz)
            .map_err(|e| format!("cannot write to {}: {e}", dir.0.display()))?;
        let mut cols = ColumnSink::new(carrier_hz);
        let outcome = descent
            .run(
                sc.seed,
                0,
                &mut Tee {
                    cols: &mut cols,
                    files: &mut files,
                },
            )
            .map_err(|e| chain_msg("", &e))?;
        let mut summary = files
            .finish(&descent, &outcome, &sc, sc.seed, &name)
            .map_err(|e| format!("cannot write to {}: {e}", dir.0.display()))?;
        // The figures and files stay in the temporary directory; the summary names none.
        if let Some(o) = summary.as_object_mut() {
            o.remove("files");
        }
        Ok((cols, summary))
    })?;
    let d = PyDict::new(py);
    d.set_item("measurements", table_dict(py, cols.measurements)?)?;
    d.set_item("estimates", table_dict(py, cols.estimates)?)?;
    d.set_item("summary", json_to_py(py, &summary)?)?;
    Ok(d)
}
