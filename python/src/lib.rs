//! `roost._roost`, the compiled half of the Python package `roost`
//! (python/roost/ holds the Python half: results, stores, progress bars,
//! pandas). Every function here maps Python arguments onto the library
//! crates' own option types, so that Python and the command line share one
//! mapping and give the same bits, and maps the libraries' errors onto
//! Python exceptions with their messages unchanged.
//!
//! Long calls release the GIL; they poll `Python::check_signals` from the
//! calling (main) thread every few tens of milliseconds, so that Ctrl-C
//! raises KeyboardInterrupt (after the runs in flight of a sweep are
//! stored, as the command line does).

use std::sync::{Arc, Mutex, OnceLock};

use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

mod args;
mod controller;
mod ode;
mod pipeline;
mod run;
mod store;
mod study;
mod sweep;
mod world;

/// Robot-ticks between two checks for Ctrl-C: about 15–70 ms of stepping.
pub(crate) const CHECK_ROBOT_TICKS: u64 = 1 << 20;

/// Ticks between two checks for Ctrl-C in a swarm of `robots`.
pub(crate) fn ticks_per_check(robots: usize) -> u64 {
    (CHECK_ROBOT_TICKS / (robots as u64).max(1)).max(1)
}

/// A Python exception for an operating-system error: FileNotFoundError,
/// PermissionError or OSError, with `message`.
pub(crate) fn os_error(kind: std::io::ErrorKind, message: String) -> PyErr {
    match kind {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// A scenario error as Python sees it: a file that cannot be read is an
/// OSError, anything else (a field out of range, bad TOML) a ValueError.
pub(crate) fn scenario_err(e: roost_core::ScenarioError) -> PyErr {
    use roost_core::ScenarioError as E;
    let mut inner = &e;
    while let E::InFile { inner: i, .. } = inner {
        inner = i;
    }
    match inner {
        E::Io { cause, .. } => os_error(cause.kind(), e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// A store error: SQLite and I/O failures are OSError (the command line's
/// exit code 1), a missing store FileNotFoundError, the rest (another
/// plan's store, not a store, corrupt) ValueError (exit code 2).
pub(crate) fn store_err(e: roost_store::StoreError) -> PyErr {
    use roost_store::StoreError as E;
    let message = e.to_string();
    match &e {
        E::Missing { .. } => PyFileNotFoundError::new_err(message),
        E::Io { cause, .. } | E::CreateDir { cause, .. } => os_error(cause.kind(), message),
        E::Sqlite { .. } => PyOSError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// A serde_json value as a Python object (null → None, objects → dict).
pub(crate) fn json_to_py<'py>(
    py: Python<'py>,
    v: &serde_json::Value,
) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let list = PyList::empty(py);
            for x in a {
                list.append(json_to_py(py, x)?)?;
            }
            list.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// The limits `roost run` checks, with its messages: threads (at most 4 per
/// core and 1,024) and the memory the world needs.
pub(crate) fn check_limits(threads: usize, scenario: &roost_core::Scenario) -> PyResult<()> {
    roost_pipeline::limits::check_threads("threads", threads)
        .and_then(|()| roost_pipeline::limits::check_memory(scenario))
        .map_err(pipeline::pipeline_err)
}

/// The shared rayon pools, one per thread count (0: all cores), so that
/// many short runs do not each start threads.
pub(crate) fn pool(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    type Pools = Vec<(usize, Arc<rayon::ThreadPool>)>;
    static POOLS: OnceLock<Mutex<Pools>> = OnceLock::new();
    let pools = POOLS.get_or_init(|| Mutex::new(Vec::new()));
    let mut pools = pools.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(t, _)| *t == threads) {
        return Ok(p.clone());
    }
    let p = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("roost-step-{i}"))
        .build()
        .map(Arc::new)
        .map_err(|e| PyOSError::new_err(format!("cannot start {threads} worker threads: {e}")))?;
    pools.push((threads, p.clone()));
    Ok(p)
}

#[pymodule]
fn _roost(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("git_commit", roost_sweep::git_commit())?;
    run::register(m)?;
    world::register(m)?;
    sweep::register(m)?;
    store::register(m)?;
    study::register(m)?;
    ode::register(m)?;
    Ok(())
}
