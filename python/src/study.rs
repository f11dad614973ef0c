//! The study's commands from Python: `roost.paper`, `roost.study`,
//! `roost.report`, `roost.calibrate` and `roost.compare`, each the
//! pipeline's call of the same name (as the command line makes it), run
//! by `pipeline::drive`. They return plain dicts; `python/roost/` wraps
//! them.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use roost_input::scenario::ArenaPreset;
use roost_pipeline::{
    CalibrateOptions, CompareOptions, PaperOptions, ReportRequest, ReportSummary, StudyOptions,
    StudyOutcome,
};

use crate::args;
use crate::pipeline::{drive, pipeline_err};

fn paths(files: &[PathBuf]) -> Vec<String> {
    files.iter().map(|f| f.display().to_string()).collect()
}

fn report_dict<'py>(py: Python<'py>, summary: &ReportSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", summary.index.display().to_string())?;
    d.set_item("files", paths(&summary.files))?;
    d.set_item("runs", summary.runs)?;
    let missing = PyList::empty(py);
    for (cell, found, expected) in &summary.missing_cells {
        let m = PyDict::new(py);
        m.set_item("arena", cell.arena)?;
        m.set_item("robots", cell.robots)?;
        m.set_item("informed", f64::from(cell.rho_milli) / 1000.0)?;
        m.set_item("found", found)?;
        m.set_item("expected", expected)?;
        missing.append(m)?;
    }
    d.set_item("missing_cells", missing)?;
    let checks = PyList::empty(py);
    for c in &summary.checks {
        let m = PyDict::new(py);
        m.set_item("id", &c.id)?;
        m.set_item("claim", &c.claim)?;
        m.set_item("paper", &c.paper)?;
        m.set_item("ours", &c.ours)?;
        m.set_item("interval", &c.interval)?;
        m.set_item("verdict", c.verdict.name())?;
        checks.append(m)?;
    }
    d.set_item("checks", checks)?;
    Ok(d)
}

fn outcome_dict<'py>(py: Python<'py>, o: &StudyOutcome) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("store", o.store.display().to_string())?;
    match &o.sweep {
        Some(s) => d.set_item("sweep", crate::sweep::summary_dict(py, s)?)?,
        None => d.set_item("sweep", py.None())?,
    }
    match &o.report {
        Some(r) => d.set_item("report", report_dict(py, r)?)?,
        None => d.set_item("report", py.None())?,
    }
    d.set_item("seconds", o.seconds)?;
    d.set_item("interrupted", o.interrupted())?;
    Ok(d)
}

/// `roost_pipeline::paper`, as `roost paper`.
#[pyfunction]
#[pyo3(signature = (*, out, quick=false, profile=None, jobs=0, report_only=false, ode_bootstrap=200, runs=None, ticks=None, observer=None, command=None))]
#[allow(clippy::too_many_arguments)]
fn _paper<'py>(
    py: Python<'py>,
    out: &Bound<'py, PyAny>,
    quick: bool,
    profile: Option<&Bound<'py, PyAny>>,
    jobs: usize,
    report_only: bool,
    ode_bootstrap: usize,
    runs: Option<u32>,
    ticks: Option<u64>,
    observer: Option<Bound<'py, PyAny>>,
    command: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = PaperOptions {
        quick,
        profile: args::profile(profile)?.unwrap_or(roost_core::Profile::Paper),
        out: args::path("out", out)?,
        jobs,
        report_only,
        ode_bootstrap,
        runs_per_cell: runs,
        ticks,
        command: command.unwrap_or_default(),
    };
    let o = drive(py, observer, move |observe, stop| {
        roost_pipeline::paper(&opts, observe, stop)
    })?
    .map_err(pipeline_err)?;
    outcome_dict(py, &o)
}

/// `roost_pipeline::study`, as `roost study`.
#[pyfunction]
#[pyo3(signature = (plan, *, out, quick=false, jobs=0, report_only=false, observer=None, command=None))]
#[allow(clippy::too_many_arguments)]
fn _study<'py>(
    py: Python<'py>,
    plan: &Bound<'py, PyAny>,
    out: &Bound<'py, PyAny>,
    quick: bool,
    jobs: usize,
    report_only: bool,
    observer: Option<Bound<'py, PyAny>>,
    command: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let source = crate::sweep::plan_source(plan)?;
    let plan = py
        .detach(|| source.load(None, quick))
        .map_err(crate::sweep::plan_err)?;
    let opts = StudyOptions {
        plan,
        out: args::path("out", out)?,
        jobs,
        report_only,
        command: command.unwrap_or_default(),
    };
    let o = drive(py, observer, move |observe, stop| {
        roost_pipeline::study(&opts, observe, stop)
    })?
    .map_err(pipeline_err)?;
    outcome_dict(py, &o)
}

/// `roost_pipeline::report`, as `roost report`.
#[pyfunction]
#[pyo3(signature = (store, out, *, time_course_arena=None, time_course_robots=100, ode=true, ode_bootstrap=200, observer=None, command=None))]
#[allow(clippy::too_many_arguments)]
fn _report<'py>(
    py: Python<'py>,
    store: &Bound<'py, PyAny>,
    out: &Bound<'py, PyAny>,
    time_course_arena: Option<&Bound<'py, PyAny>>,
    time_course_robots: u32,
    ode: bool,
    ode_bootstrap: usize,
    observer: Option<Bound<'py, PyAny>>,
    command: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let arena = match args::arena("time_course_arena", time_course_arena) {
        Ok(None) => roost_core::Experiment::I,
        Ok(Some(ArenaPreset::Paper(e))) => e,
        // Only the paper's arenas have its time courses.
        _ => {
            let v = time_course_arena.expect("an arena was given");
            let shown = match v.extract::<String>() {
                Ok(s) => format!("{s:?}"),
                Err(_) => v.str().map_or_else(|_| "?".into(), |s| s.to_string()),
            };
            return Err(args::value_error(
                "time_course_arena",
                shown,
                "1, 2 or 3 (experiments I, II, III)",
            ));
        }
    };
    let req = ReportRequest {
        store: args::path("store", store)?,
        out: args::path("out", out)?,
        time_course_arena: arena,
        time_course_robots,
        ode_page: ode,
        ode_bootstrap,
        command: command.unwrap_or_default(),
    };
    let summary = drive(py, observer, move |observe, _| {
        roost_pipeline::report(&req, observe)
    })?
    .map_err(pipeline_err)?;
    report_dict(py, &summary)
}

/// `roost_pipeline::calibrate`, as `roost calibrate`.
#[pyfunction]
#[pyo3(signature = (*, out, target=None, screen_runs=20, refine_runs=40, confirm_runs=60, refine_factors=4, reading="drawn", ticks=100_000, jobs=0, observer=None, command=None))]
#[allow(clippy::too_many_arguments)]
fn _calibrate<'py>(
    py: Python<'py>,
    out: &Bound<'py, PyAny>,
    target: Option<&Bound<'py, PyAny>>,
    screen_runs: u32,
    refine_runs: u32,
    confirm_runs: u32,
    refine_factors: usize,
    reading: &str,
    ticks: u64,
    jobs: usize,
    observer: Option<Bound<'py, PyAny>>,
    command: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let reading = roost_report::calibrate::Reading::from_name(reading).ok_or_else(|| {
        args::value_error("reading", format!("{reading:?}"), "\"drawn\" or \"strict\"")
    })?;
    let opts = CalibrateOptions {
        out: args::path("out", out)?,
        target: target.map(|t| args::path("target", t)).transpose()?,
        screen_runs,
        refine_runs,
        confirm_runs,
        refine_factors,
        reading,
        ticks,
        jobs,
        command: command.unwrap_or_default(),
    };
    let c = drive(py, observer, move |observe, stop| {
        roost_pipeline::calibrate(&opts, observe, stop)
    })?
    .map_err(pipeline_err)?;
    let d = PyDict::new(py);
    d.set_item("summary", &c.summary)?;
    d.set_item("best", &c.best)?;
    d.set_item("files", paths(&c.files))?;
    d.set_item("interrupted", c.interrupted)?;
    Ok(d)
}

/// `roost_pipeline::score_stores`, as `roost calibrate --score`: one dict
/// per configuration.
#[pyfunction]
#[pyo3(signature = (stores, *, target=None))]
fn _score_stores<'py>(
    py: Python<'py>,
    stores: Vec<Bound<'py, PyAny>>,
    target: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let stores = stores
        .iter()
        .map(|s| args::path("stores", s))
        .collect::<PyResult<Vec<_>>>()?;
    let target = target.map(|t| args::path("target", t)).transpose()?;
    let (scores, text) = py
        .detach(|| roost_pipeline::score_stores(&stores, target.as_deref()))
        .map_err(pipeline_err)?;
    let rows = PyList::empty(py);
    for s in &scores {
        let row = PyDict::new(py);
        row.set_item("store", s.store.display().to_string())?;
        row.set_item("configuration", &s.variant)?;
        row.set_item("runs", s.runs)?;
        for (name, r) in [("drawn", &s.drawn), ("strict", &s.strict)] {
            let d = PyDict::new(py);
            d.set_item("deviance", r.deviance)?;
            d.set_item("interval", r.interval)?;
            d.set_item("reproduced", r.reproduced)?;
            d.set_item("decided", r.decided)?;
            row.set_item(name, d)?;
        }
        rows.append(row)?;
    }
    let d = PyDict::new(py);
    d.set_item("scores", rows)?;
    d.set_item("text", text)?;
    Ok(d)
}

/// `roost_pipeline::compare`, as `roost compare`.
#[pyfunction]
#[pyo3(signature = (store, references, *, out=None, observer=None))]
fn _compare<'py>(
    py: Python<'py>,
    store: &Bound<'py, PyAny>,
    references: Vec<Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyAny>>,
    observer: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = CompareOptions {
        store: args::path("store", store)?,
        references: references
            .iter()
            .map(|r| args::path("references", r))
            .collect::<PyResult<_>>()?,
        out: out.map(|o| args::path("out", o)).transpose()?,
    };
    let c = drive(py, observer, move |observe, _| {
        roost_pipeline::compare(&opts, observe)
    })?
    .map_err(pipeline_err)?;
    let d = PyDict::new(py);
    d.set_item("table", &c.text)?;
    d.set_item("csv", c.table.to_csv())?;
    d.set_item("pooled_csv", c.pooled.to_csv())?;
    d.set_item("files", paths(&c.files))?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_paper, m)?)?;
    m.add_function(wrap_pyfunction!(_study, m)?)?;
    m.add_function(wrap_pyfunction!(_report, m)?)?;
    m.add_function(wrap_pyfunction!(_calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(_score_stores, m)?)?;
    m.add_function(wrap_pyfunction!(_compare, m)?)?;
    Ok(())
}
