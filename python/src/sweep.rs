//! `roost.sweep` and `roost.plan_info`: plans from Python (a preset name, a
//! file, a dict), and the pipeline's sweep on a worker thread
//! (`pipeline::drive`).

use std::path::PathBuf;

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use roost_input::plan::{PlanError, PlanSource};
use roost_sweep::SweepSummary;

use crate::args;

/// A plan error: an unreadable plan or scenario file is an OSError, the
/// rest a ValueError (the command line's exit code 2).
pub fn plan_err(e: PlanError) -> PyErr {
    let mut inner = &e;
    while let PlanError::InFile { inner: i, .. } = inner {
        inner = i;
    }
    match inner {
        PlanError::Io { cause, .. } => crate::os_error(cause.kind(), e.to_string()),
        PlanError::Cell {
            cause: roost_core::ScenarioError::Io { .. },
            ..
        } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Where a plan comes from: a dict (the layout of a plan file), a preset
/// name, or a path (os.PathLike, or a str ending in .toml or naming a
/// folder).
pub fn plan_source(plan: &Bound<'_, PyAny>) -> PyResult<PlanSource> {
    if let Ok(d) = plan.cast::<PyDict>() {
        return Ok(PlanSource::Toml(args::dict_to_toml("plan", d)?));
    }
    if let Ok(s) = plan.cast::<PyString>() {
        let s = s.to_cow()?;
        let s = s.as_ref();
        let is_path =
            s.ends_with(".toml") || s.contains('/') || s.contains(std::path::MAIN_SEPARATOR);
        return Ok(if is_path {
            PlanSource::File(PathBuf::from(s))
        } else {
            PlanSource::Preset(s.to_string())
        });
    }
    Ok(PlanSource::File(args::path("plan", plan)?))
}

pub(crate) fn summary_dict<'py>(py: Python<'py>, s: &SweepSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("done_now", s.done_now)?;
    d.set_item("already_present", s.already_present)?;
    d.set_item("total", s.total)?;
    d.set_item("plan_total", s.plan_total)?;
    d.set_item("wall_seconds", s.wall_seconds)?;
    d.set_item("robot_ticks", s.robot_ticks)?;
    d.set_item("interrupted", s.interrupted)?;
    Ok(d)
}

/// Runs the missing runs of a plan into a store (`roost_pipeline::sweep`,
/// as `roost sweep`). `observer` is called on the calling thread with
/// `(kind, payload)` (see `pipeline::drive`). Returns the summary dict.
#[pyfunction]
#[pyo3(signature = (plan, *, store, profile=None, quick=false, jobs=0, shard=None, observer=None, command=None, controller=None))]
#[allow(clippy::too_many_arguments)]
fn _sweep<'py>(
    py: Python<'py>,
    plan: &Bound<'py, PyAny>,
    store: &Bound<'py, PyAny>,
    profile: Option<&Bound<'py, PyAny>>,
    quick: bool,
    jobs: usize,
    shard: Option<(u32, u32)>,
    observer: Option<Bound<'py, PyAny>>,
    command: Option<String>,
    controller: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let controller = crate::controller::registered(controller)?;
    let mut source = plan_source(plan)?;
    if let (Some(c), PlanSource::Toml(text)) = (&controller, &source) {
        source = PlanSource::Toml(crate::controller::with_controller(text, c)?);
    }
    let profile = args::profile(profile)?;
    let store = args::path("store", store)?;
    let plan = py
        .detach(|| source.load(profile, quick))
        .map_err(plan_err)?;
    if let Some(c) = &controller {
        crate::controller::check_plan(&plan, c)?;
    }
    let req = roost_pipeline::SweepRequest {
        jobs,
        shard,
        command: command.unwrap_or_default(),
    };
    let outcome = crate::pipeline::drive(py, observer, move |observe, stop| {
        roost_pipeline::sweep(&plan, &store, &req, observe, stop)
    })?;
    summary_dict(
        py,
        &outcome.map_err(|e| crate::controller::raised(py, crate::pipeline::pipeline_err(e)))?,
    )
}

/// The canonical TOML and the run count of a plan (what `roost.sweep`
/// would run), without running anything.
#[pyfunction]
#[pyo3(signature = (plan, *, profile=None, quick=false))]
fn _plan_info<'py>(
    py: Python<'py>,
    plan: &Bound<'py, PyAny>,
    profile: Option<&Bound<'py, PyAny>>,
    quick: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let source = plan_source(plan)?;
    let profile = args::profile(profile)?;
    let plan = py
        .detach(|| source.load(profile, quick))
        .map_err(plan_err)?;
    let d = PyDict::new(py);
    d.set_item("plan_toml", plan.to_toml())?;
    d.set_item("plan_hash", plan.hash())?;
    d.set_item("total_runs", plan.total_runs())?;
    d.set_item("cells", plan.cell_specs().len())?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(_plan_info, m)?)?;
    Ok(())
}
