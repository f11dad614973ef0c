//! `roost.run`: one simulation, exactly as `roost run` makes it.

use std::ops::ControlFlow;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use roost_core::run::{run_until, Stepping};

use crate::args;

/// Runs one simulation (the Python layer wraps the outcome in
/// `roost.RunResult`). Returns a dict: `json` (the text of `roost run
/// --json`), `counts` (samples × sites, uint32), `ticks` (the sampled
/// ticks, uint64), `colours` (per site) and `scenario_toml`.
#[pyfunction]
#[pyo3(signature = (*, arena=None, robots=None, informed=None, profile=None, scenario=None, seed=None, ticks=None, sample_every=None, params=None, threads=0, controller=None))]
#[allow(clippy::too_many_arguments)]
fn _run<'py>(
    py: Python<'py>,
    arena: Option<&Bound<'py, PyAny>>,
    robots: Option<&Bound<'py, PyAny>>,
    informed: Option<f64>,
    profile: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    ticks: Option<&Bound<'py, PyAny>>,
    sample_every: Option<&Bound<'py, PyAny>>,
    params: Option<&Bound<'py, PyAny>>,
    threads: usize,
    controller: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = args::run_options(
        arena,
        robots,
        informed,
        profile,
        scenario,
        ticks,
        sample_every,
        params,
    )?;
    let seed = seed.filter(|s| !s.is_none()).map_or(Ok(1), args::seed)?;
    let controller = crate::controller::registered(controller)?;
    let mut scenario = py.detach(|| opts.scenario()).map_err(crate::scenario_err)?;
    if let Some(c) = &controller {
        scenario.controller = c.spec();
    }
    crate::check_limits(threads, &scenario)?;
    let pool = crate::pool(threads)?;
    // Ctrl-C: the run checks for a signal every few tens of milliseconds
    // (taking the GIL back for an instant) and stops if one came.
    let every = crate::ticks_per_check(scenario.robots as usize);
    let mut countdown = every;
    let mut interrupt: Option<PyErr> = None;
    let outcome = py.detach(|| {
        run_until(&scenario, seed, Stepping::Pool(&pool), |_| {
            countdown -= 1;
            if countdown > 0 {
                return ControlFlow::Continue(());
            }
            countdown = every;
            match Python::attach(|py| py.check_signals()) {
                Ok(()) => ControlFlow::Continue(()),
                Err(e) => {
                    interrupt = Some(e);
                    ControlFlow::Break(())
                }
            }
        })
    });
    let result = match outcome.map_err(|e| crate::controller::raised(py, crate::scenario_err(e)))? {
        Some(r) => r,
        None => {
            return Err(interrupt.unwrap_or_else(|| {
                pyo3::exceptions::PyKeyboardInterrupt::new_err("run interrupted")
            }))
        }
    };
    let json = roost_input::run::result_json(&scenario, &result).to_string();
    let series = &result.series;
    let counts = PyArray1::from_slice(py, &series.counts).reshape([series.len(), series.sites])?;
    let out = PyDict::new(py);
    out.set_item("json", json)?;
    out.set_item("counts", counts)?;
    out.set_item("ticks", PyArray1::from_slice(py, &series.ticks))?;
    out.set_item(
        "colours",
        scenario
            .arena
            .sites
            .iter()
            .map(|s| scenario.arena.kinds[usize::from(s.kind)].name.as_str())
            .collect::<Vec<_>>(),
    )?;
    out.set_item("scenario_toml", roost_input::scenario_to_toml(&scenario))?;
    Ok(out)
}

/// The scenario that these options describe, as scenario-file TOML (what
/// `roost.run` and `roost.World` would simulate).
#[pyfunction]
#[pyo3(signature = (*, arena=None, robots=None, informed=None, profile=None, scenario=None, ticks=None, sample_every=None, params=None))]
#[allow(clippy::too_many_arguments)]
fn _scenario_toml(
    arena: Option<&Bound<'_, PyAny>>,
    robots: Option<&Bound<'_, PyAny>>,
    informed: Option<f64>,
    profile: Option<&Bound<'_, PyAny>>,
    scenario: Option<&Bound<'_, PyAny>>,
    ticks: Option<&Bound<'_, PyAny>>,
    sample_every: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let opts = args::run_options(
        arena,
        robots,
        informed,
        profile,
        scenario,
        ticks,
        sample_every,
        params,
    )?;
    let s = opts.scenario().map_err(crate::scenario_err)?;
    Ok(roost_input::scenario_to_toml(&s))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_run, m)?)?;
    m.add_function(wrap_pyfunction!(_scenario_toml, m)?)?;
    Ok(())
}
