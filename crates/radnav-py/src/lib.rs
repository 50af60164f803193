//! `radnav._radnav`: the extension module of the radnav Python package.
//!
//! It binds the library crates (radnav-lander, radnav-transit, radnav-estimation,
//! radnav-io) on numpy arrays; the package's pure-Python modules (`radnav.lander`,
//! `radnav.transit`, `radnav.filter`) check and shape the arguments, carry the docstrings
//! and call these functions. Every function here:
//!
//! - takes float64 arrays with a leading batch dimension (the Python front adds it) and
//!   returns new arrays, NaN where the command line prints `null` or an empty cell;
//! - runs its work with the GIL released (batches in parallel where the rows are
//!   independent);
//! - reports bad arguments as `ValueError` with the library's message (the command line's
//!   where it adds the check), naming the row of a batch;
//! - never lets a panic reach Python: the work runs under `catch_unwind` and a panic
//!   becomes a `RuntimeError`.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::fmt::Display;
use std::panic::{catch_unwind, AssertUnwindSafe};

mod filter;
mod lander;
mod transit;
mod trial;

/// A `ValueError` with `msg`.
pub(crate) fn value_error(msg: impl Display) -> PyErr {
    PyValueError::new_err(msg.to_string())
}

/// Run `f` with the GIL released and panics caught. `f` returns a plain `Result` with a
/// message (a `PyErr` is made once the GIL is held again).
pub(crate) fn detached<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, String> + Send,
) -> PyResult<T> {
    let r = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    match r {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(msg)) => Err(PyValueError::new_err(msg)),
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "radnav internal error (please report): {what}"
            )))
        }
    }
}

/// A raw view of an output buffer that parallel work items write in disjoint ranges
/// (numpy arrays filled in place, without the GIL).
#[derive(Clone, Copy)]
pub(crate) struct Out<T> {
    ptr: *mut T,
    len: usize,
}
// SAFETY: every work item writes only its own ranges of the buffer (the callers of
// `part` keep them disjoint), the buffer outlives the parallel loop, and nothing reads it
// until the loop is over.
unsafe impl<T: Send> Send for Out<T> {}
unsafe impl<T: Send> Sync for Out<T> {}

impl<T> Out<T> {
    pub(crate) fn new(v: &mut [T]) -> Self {
        Self {
            ptr: v.as_mut_ptr(),
            len: v.len(),
        }
    }

    /// The `len` values from `start`.
    ///
    /// # Safety
    /// No two live results overlap (see the `Send` impl).
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn part(&self, start: usize, len: usize) -> &mut [T] {
        assert!(
            start <= self.len && len <= self.len - start,
            "output range out of bounds"
        );
        // SAFETY: in bounds (checked); the caller keeps the ranges disjoint.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), len) }
    }
}

/// An error and its sources as one line (`error: cause: cause`).
pub(crate) fn chain_msg(context: &str, e: &dyn std::error::Error) -> String {
    let chain = radnav_core::error_chain::text(e);
    if context.is_empty() {
        chain
    } else {
        format!("{context}: {chain}")
    }
}

/// A library error as the command line words it (the package's messages are the
/// command's): a value error of a parameter that `flag` names as `FLAG: reason` after
/// `context`, any other error with its sources ([`chain_msg`]).
pub(crate) fn param_msg<P: Copy>(
    context: &str,
    e: &dyn std::error::Error,
    param: Option<(P, String)>,
    flag: impl Fn(P) -> Option<&'static str>,
) -> String {
    match param.and_then(|(p, reason)| flag(p).map(|f| (f, reason))) {
        Some((f, reason)) if context.is_empty() => format!("{f}: {reason}"),
        Some((f, reason)) => format!("{context}: {f}: {reason}"),
        None => chain_msg(context, e),
    }
}

/// A `serde_json::Value` as Python objects (dict, list, float, int, str, bool, None).
pub(crate) fn json_to_py<'py>(
    py: Python<'py>,
    v: &serde_json::Value,
) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::types::{PyDict, PyList};
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => pyo3::types::PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// The extension module.
#[pymodule]
fn _radnav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    lander::register(m)?;
    trial::register(m)?;
    transit::register(m)?;
    filter::register(m)?;
    Ok(())
}
