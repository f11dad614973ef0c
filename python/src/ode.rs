//! `roost.ode`: the macroscopic model's analysis, as `roost ode` runs it,
//! returning dicts of numpy arrays. Errors carry the library's message
//! (`rho = 1.5: ...`), which the command line prints after the flag
//! (`--rho: rho = 1.5: ...`).

use std::path::PathBuf;

use numpy::{Complex64, PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use roost_ode::bifurcation::{panel, paper_params, Panel};
use roost_ode::equilibria::{equilibria, Equilibrium, Stability};
use roost_ode::foldcurve::{fold_curve, Vary};
use roost_ode::integrate::{integrate, Tolerances};
use roost_ode::model::validate_rho;
use roost_ode::{plot, Model, ModelKind, OdeError, Params, System};

use crate::args;

fn ode_err(e: OdeError) -> PyErr {
    match &e {
        OdeError::Io { cause, .. } => crate::os_error(cause.kind(), e.to_string()),
        OdeError::Plot { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn kind(model: &str) -> PyResult<ModelKind> {
    match model {
        "paper" => Ok(ModelKind::Paper),
        "two-population" => Ok(ModelKind::TwoPopulation),
        other => Err(args::value_error(
            "model",
            format!("{other:?}"),
            "\"paper\" or \"two-population\"",
        )),
    }
}

/// The model's parameters: the given ones over the defaults.
fn params(mu: Option<f64>, eps: Option<f64>, gamma: Option<f64>, sigma: Option<f64>) -> Params {
    let d = Params::default();
    Params {
        mu: mu.unwrap_or(d.mu),
        eps: eps.unwrap_or(d.eps),
        gamma: gamma.unwrap_or(d.gamma),
        sigma: sigma.unwrap_or(d.sigma),
    }
}

fn stability(s: Stability) -> &'static str {
    match s {
        Stability::Stable => "stable",
        Stability::Unstable => "unstable",
    }
}

fn f64s<'py>(py: Python<'py>, v: impl IntoIterator<Item = f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, v.into_iter().collect())
}

fn panel_dict<'py>(py: Python<'py>, p: &Panel) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("model", p.model)?;
    d.set_item("mu", p.mu)?;
    d.set_item("eps", p.eps)?;
    d.set_item("gamma", p.gamma)?;
    d.set_item("sigma", p.sigma)?;
    d.set_item("rho_min", p.rho_min)?;
    d.set_item("rho_max", p.rho_max)?;
    let branches = PyList::empty(py);
    for b in &p.branches {
        let bd = PyDict::new(py);
        bd.set_item("rho", f64s(py, b.iter().map(|q| q.rho)))?;
        bd.set_item("phi_b", f64s(py, b.iter().map(|q| q.phi_b)))?;
        bd.set_item("phi_w", f64s(py, b.iter().map(|q| q.phi_w)))?;
        bd.set_item(
            "stable",
            PyArray1::from_vec(
                py,
                b.iter().map(|q| q.stability == Stability::Stable).collect(),
            ),
        )?;
        branches.append(bd)?;
    }
    d.set_item("branches", branches)?;
    let folds = PyList::empty(py);
    for f in &p.folds {
        let fd = PyDict::new(py);
        fd.set_item("rho", f.rho)?;
        fd.set_item("phi_b", f.phi_b)?;
        fd.set_item("phi_w", f.phi_w)?;
        folds.append(fd)?;
    }
    d.set_item("folds", folds)?;
    Ok(d)
}

/// Bifurcation diagrams of Φ_b against ρ_I: the paper's six panels when
/// no parameter is given, else one panel. Draws bifurcation.svg/.png into
/// `out` if given.
#[pyfunction]
#[pyo3(signature = (*, model="paper", mu=None, eps=None, gamma=None, sigma=None, rho_min=0.0, rho_max=1.0, out=None))]
#[allow(clippy::too_many_arguments)]
fn _ode_bifurcation<'py>(
    py: Python<'py>,
    model: &str,
    mu: Option<f64>,
    eps: Option<f64>,
    gamma: Option<f64>,
    sigma: Option<f64>,
    rho_min: f64,
    rho_max: f64,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyList>> {
    let kind = kind(model)?;
    let any = mu.is_some() || eps.is_some() || gamma.is_some() || sigma.is_some();
    let panels = py
        .detach(|| -> Result<Vec<Panel>, OdeError> {
            let models: Vec<Model> = if any {
                vec![Model::new(kind, params(mu, eps, gamma, sigma))?]
            } else {
                paper_params()
                    .into_iter()
                    .map(|p| Model::new(kind, p))
                    .collect::<Result<_, _>>()?
            };
            let panels = models
                .iter()
                .map(|m| panel(m, rho_min, rho_max))
                .collect::<Result<Vec<_>, _>>()?;
            if let Some(dir) = &out {
                plot::bifurcation_figure(
                    &panels,
                    &dir.join("bifurcation.svg"),
                    &dir.join("bifurcation.png"),
                )?;
            }
            Ok(panels)
        })
        .map_err(ode_err)?;
    let list = PyList::empty(py);
    for p in &panels {
        list.append(panel_dict(py, p)?)?;
    }
    Ok(list)
}

fn equilibrium_dict<'py>(py: Python<'py>, e: &Equilibrium) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("rho", e.rho)?;
    d.set_item("phi_b", e.phi_b)?;
    d.set_item("phi_w", e.phi_w)?;
    d.set_item("state", PyArray1::from_slice(py, &e.state))?;
    d.set_item(
        "eigenvalues",
        PyArray1::from_vec(
            py,
            e.eigenvalues
                .iter()
                .map(|c| Complex64::new(c.0, c.1))
                .collect(),
        ),
    )?;
    d.set_item("stability", stability(e.stability))?;
    d.set_item("residual", e.residual)?;
    Ok(d)
}

/// Every equilibrium in the simplex at one ρ_I, with eigenvalues (1/s).
#[pyfunction]
#[pyo3(signature = (rho, *, model="paper", mu=None, eps=None, gamma=None, sigma=None))]
fn _ode_equilibria<'py>(
    py: Python<'py>,
    rho: f64,
    model: &str,
    mu: Option<f64>,
    eps: Option<f64>,
    gamma: Option<f64>,
    sigma: Option<f64>,
) -> PyResult<Bound<'py, PyList>> {
    let m = Model::new(kind(model)?, params(mu, eps, gamma, sigma)).map_err(ode_err)?;
    validate_rho("rho", rho).map_err(ode_err)?;
    let eq = py.detach(|| equilibria(&m, rho));
    let list = PyList::empty(py);
    for e in &eq {
        list.append(equilibrium_dict(py, e)?)?;
    }
    Ok(list)
}

/// The time course from (Φ_b, Φ_w) = `from_` at t = 0 to `until` s.
#[pyfunction]
#[pyo3(signature = (rho, from_, until, *, model="paper", mu=None, eps=None, gamma=None, sigma=None, rtol=1e-7, atol=1e-10, max_steps=1_000_000))]
#[allow(clippy::too_many_arguments)]
fn _ode_integrate<'py>(
    py: Python<'py>,
    rho: f64,
    from_: (f64, f64),
    until: f64,
    model: &str,
    mu: Option<f64>,
    eps: Option<f64>,
    gamma: Option<f64>,
    sigma: Option<f64>,
    rtol: f64,
    atol: f64,
    max_steps: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let m = Model::new(kind(model)?, params(mu, eps, gamma, sigma)).map_err(ode_err)?;
    validate_rho("rho", rho).map_err(ode_err)?;
    for (name, v) in [("rtol", rtol), ("atol", atol)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(args::value_error(name, v, "a finite number > 0"));
        }
    }
    let u0 = m.state_from_phi(from_.0, from_.1, rho).map_err(ode_err)?;
    let tol = Tolerances {
        rtol,
        atol,
        max_steps,
    };
    let tr = py
        .detach(|| integrate(&m, &u0, rho, until, &tol))
        .map_err(ode_err)?;
    let n = m.dim();
    let phis: Vec<(f64, f64)> = tr.u.iter().map(|u| m.phi(u)).collect();
    let d = PyDict::new(py);
    d.set_item("model", m.kind.name())?;
    d.set_item("rho", rho)?;
    d.set_item("t", PyArray1::from_slice(py, &tr.t))?;
    d.set_item("phi_b", f64s(py, phis.iter().map(|p| p.0)))?;
    d.set_item("phi_w", f64s(py, phis.iter().map(|p| p.1)))?;
    let state: Vec<f64> = tr.u.iter().flat_map(|u| u[..n].to_vec()).collect();
    d.set_item(
        "state",
        PyArray1::from_vec(py, state).reshape([tr.t.len(), n])?,
    )?;
    Ok(d)
}

/// The critical ρ_I of the saddle-node against one parameter, over
/// `points` values geometrically spaced from `from_` to `to`.
#[pyfunction]
#[pyo3(signature = (vary, from_, to, *, points=200, model="paper", mu=None, eps=None, gamma=None, sigma=None, out=None))]
#[allow(clippy::too_many_arguments)]
fn _ode_fold_curve<'py>(
    py: Python<'py>,
    vary: &str,
    from_: f64,
    to: f64,
    points: usize,
    model: &str,
    mu: Option<f64>,
    eps: Option<f64>,
    gamma: Option<f64>,
    sigma: Option<f64>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let vary = match vary {
        "gamma" => Vary::Gamma,
        "mu" => Vary::Mu,
        "sigma" => Vary::Sigma,
        other => {
            return Err(args::value_error(
                "vary",
                format!("{other:?}"),
                "\"gamma\", \"mu\" or \"sigma\"",
            ))
        }
    };
    let kind = kind(model)?;
    let base = params(mu, eps, gamma, sigma);
    base.validate().map_err(ode_err)?;
    let fc = py
        .detach(|| {
            let fc = fold_curve(kind, base, vary, from_, to, points)?;
            if let Some(dir) = &out {
                let stem = format!("fold-curve-{}", vary.name());
                plot::fold_curve_figure(
                    &fc,
                    &dir.join(format!("{stem}.svg")),
                    &dir.join(format!("{stem}.png")),
                )?;
            }
            Ok(fc)
        })
        .map_err(ode_err)?;
    let d = PyDict::new(py);
    d.set_item("model", fc.model)?;
    d.set_item("vary", fc.vary.name())?;
    d.set_item("from", fc.from)?;
    d.set_item("to", fc.to)?;
    let b = PyDict::new(py);
    b.set_item("mu", fc.base.mu)?;
    b.set_item("eps", fc.base.eps)?;
    b.set_item("gamma", fc.base.gamma)?;
    b.set_item("sigma", fc.base.sigma)?;
    d.set_item("base", b)?;
    let curves = PyList::empty(py);
    for c in &fc.curves {
        let cd = PyDict::new(py);
        cd.set_item("value", f64s(py, c.iter().map(|p| p.value)))?;
        cd.set_item("mu_over_eps", f64s(py, c.iter().map(|p| p.mu_over_eps)))?;
        cd.set_item("rho", f64s(py, c.iter().map(|p| p.rho)))?;
        cd.set_item("phi_b", f64s(py, c.iter().map(|p| p.phi_b)))?;
        cd.set_item("phi_w", f64s(py, c.iter().map(|p| p.phi_w)))?;
        curves.append(cd)?;
    }
    d.set_item("curves", curves)?;
    Ok(d)
}

fn fsm_options(packing: &str, seed: u64) -> PyResult<roost_ode::fsm::Options> {
    Ok(roost_ode::fsm::Options {
        packing: roost_ode::fsm::Packing::parse(packing).map_err(ode_err)?,
        seed,
        ..roost_ode::fsm::Options::default()
    })
}

/// The settings of an analysis of a store, checked as the command line
/// checks its flags.
fn store_settings(
    pool: &str,
    grid: usize,
    draws: u32,
    seed: u64,
    packing: &str,
    measure: u32,
) -> PyResult<roost_report::stochastic::Settings> {
    roost_ode::master::check_horizon(1.0, grid).map_err(ode_err)?;
    Ok(roost_report::stochastic::Settings {
        pools: roost_ode::master::Pool::parse(pool).map_err(ode_err)?,
        grid,
        draws,
        seed,
        fsm: fsm_options(packing, seed)?,
        measure_runs: measure,
        ..roost_report::stochastic::Settings::default()
    })
}

/// An arena by its name ("I", "II", "III"), naming the field `arena`.
fn arena_of(name: &str) -> PyResult<roost_core::Experiment> {
    roost_core::Experiment::ALL
        .into_iter()
        .find(|e| e.roman() == name)
        .ok_or_else(|| args::value_error("arena", format!("{name:?}"), "\"I\", \"II\" or \"III\""))
}

/// The FSM model's master equation for one preset scenario, from an empty
/// arena (`roost ode master` without --store, as JSON).
#[pyfunction]
#[pyo3(signature = (*, arena="I", profile="paper", robots=20, informed=0.0, duration=10_000.0, grid=200, pool="both", packing="turnover", seed=1))]
#[allow(clippy::too_many_arguments)]
fn _ode_master<'py>(
    py: Python<'py>,
    arena: &str,
    profile: &str,
    robots: u32,
    informed: f64,
    duration: f64,
    grid: usize,
    pool: &str,
    packing: &str,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    let Some(p) = roost_core::Profile::from_name(profile) else {
        return Err(args::value_error(
            "profile",
            format!("{profile:?}"),
            "\"paper\" or \"argos-2018\"",
        ));
    };
    let arena = arena_of(arena)?;
    let pools = roost_ode::master::Pool::parse(pool).map_err(ode_err)?;
    let fsm = fsm_options(packing, seed)?;
    let v = py
        .detach(|| {
            roost_report::stochastic::forecast_scenario(
                arena, p, robots, informed, duration, grid, &pools, &fsm,
            )
        })
        .map_err(ode_err)?;
    crate::json_to_py(py, &v)
}

// The signature's default of `max_states` is the solver's limit.
const _: () = assert!(roost_ode::master::MAX_STATES == 3_000_000);

/// The FSM model's master equation against every cell of a store in the
/// given arenas (`roost ode master --store`, as its master.json).
#[pyfunction]
#[pyo3(signature = (store, *, pool="both", grid=200, bootstrap=2000, seed=1, packing="turnover", measure=0, arenas=None, max_states=3_000_000))]
#[allow(clippy::too_many_arguments)]
fn _ode_master_store<'py>(
    py: Python<'py>,
    store: PathBuf,
    pool: &str,
    grid: usize,
    bootstrap: u32,
    seed: u64,
    packing: &str,
    measure: u32,
    arenas: Option<Vec<String>>,
    max_states: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let mut set = store_settings(pool, grid, bootstrap, seed, packing, measure)?;
    if let Some(names) = arenas {
        set.arenas = names.iter().map(|n| arena_of(n)).collect::<PyResult<_>>()?;
    }
    set.max_states = max_states;
    let solved = py
        .detach(|| roost_report::stochastic::master_against_store(&store, &set))
        .map_err(|e| crate::pipeline::pipeline_err(e.into()))?;
    let v = serde_json::json!({ "conditions": solved });
    crate::json_to_py(py, &v)
}

/// Where the white state exists in a resting-start store
/// (`roost ode existence --store`, as its existence.json).
#[pyfunction]
#[pyo3(signature = (store, *, pool="exact", grid=200, seed=1, packing="turnover", measure=0))]
fn _ode_existence<'py>(
    py: Python<'py>,
    store: PathBuf,
    pool: &str,
    grid: usize,
    seed: u64,
    packing: &str,
    measure: u32,
) -> PyResult<Bound<'py, PyAny>> {
    let draws = roost_report::stochastic::Settings::default().draws;
    let set = store_settings(pool, grid, draws, seed, packing, measure)?;
    let conds = py
        .detach(|| roost_report::existence::existence(&store, &set))
        .map_err(|e| crate::pipeline::pipeline_err(e.into()))?;
    crate::json_to_py(py, &serde_json::json!({ "conditions": conds }))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_ode_existence, m)?)?;
    m.add_function(wrap_pyfunction!(_ode_master, m)?)?;
    m.add_function(wrap_pyfunction!(_ode_master_store, m)?)?;
    m.add_function(wrap_pyfunction!(_ode_bifurcation, m)?)?;
    m.add_function(wrap_pyfunction!(_ode_equilibria, m)?)?;
    m.add_function(wrap_pyfunction!(_ode_integrate, m)?)?;
    m.add_function(wrap_pyfunction!(_ode_fold_curve, m)?)?;
    Ok(())
}
