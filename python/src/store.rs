//! Reading a results store (read-only: safe while a sweep writes) into
//! columns that python/roost/store.py turns into DataFrames, and
//! `roost.report`.

use std::collections::HashMap;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use roost_store::{read_cells, read_sweep_info, Reader, RunRow};

use crate::{args, json_to_py, store_err};

/// The `sweep` row and the planned cells.
#[pyfunction]
fn _store_info<'py>(py: Python<'py>, path: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let path = args::path("store", path)?;
    let (info, cells) = py
        .detach(|| Ok((read_sweep_info(&path)?, read_cells(&path)?)))
        .map_err(store_err)?;
    let d = PyDict::new(py);
    d.set_item("plan_toml", info.plan_toml)?;
    d.set_item("plan_hash", info.plan_hash)?;
    d.set_item("roost_version", info.roost_version)?;
    d.set_item("git_commit", info.git_commit)?;
    d.set_item("master_seed", info.master_seed)?;
    d.set_item("total_runs", info.total_runs)?;
    d.set_item("created_at", info.created_at)?;
    d.set_item("command", info.command)?;
    let list = PyList::empty(py);
    for c in cells {
        let cd = PyDict::new(py);
        cd.set_item("cell", c.cell)?;
        cd.set_item("cell_index", c.index)?;
        cd.set_item("arena", c.arena)?;
        cd.set_item("robots", c.robots)?;
        cd.set_item("informed", c.informed)?;
        cd.set_item("profile", c.profile)?;
        cd.set_item("replicates", c.replicates)?;
        cd.set_item("scenario_toml", c.scenario_toml)?;
        list.append(cd)?;
    }
    d.set_item("cells", list)?;
    Ok(d)
}

fn column<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    rows: &[RunRow],
    f: impl Fn(&RunRow) -> T,
) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_vec(py, rows.iter().map(f).collect())
}

/// The tidy runs table (`roost_store::record::tidy_runs`, the table `roost
/// export` writes), as a list of `(name, kind, values)`: kind is `u32`,
/// `u64`, `f64`, `num` (axis values as the plan wrote them) or `text`;
/// values a numpy array for a column that cannot lack a value (reals:
/// always, with NaN for none), else a list with None.
#[pyfunction]
fn _store_table<'py>(py: Python<'py>, path: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyList>> {
    use roost_store::record::TidyData;
    let path = args::path("store", path)?;
    let rows = py
        .detach(|| Reader::open(&path)?.runs())
        .map_err(store_err)?;
    let table = roost_store::record::tidy_runs(&rows);
    let out = PyList::empty(py);
    for c in &table {
        let gaps = c.nullable;
        let (kind, values): (&str, Bound<'py, PyAny>) = match &c.data {
            TidyData::U32(v) if !gaps => (
                "u32",
                PyArray1::from_vec(py, v.iter().map(|x| x.unwrap_or(0)).collect()).into_any(),
            ),
            TidyData::U64(v) if !gaps => (
                "u64",
                PyArray1::from_vec(py, v.iter().map(|x| x.unwrap_or(0)).collect()).into_any(),
            ),
            TidyData::U32(v) => ("u32", v.clone().into_pyobject(py)?.into_any()),
            TidyData::U64(v) => ("u64", v.clone().into_pyobject(py)?.into_any()),
            TidyData::F64(v) => (
                "f64",
                PyArray1::from_vec(py, v.iter().map(|x| x.unwrap_or(f64::NAN)).collect())
                    .into_any(),
            ),
            TidyData::Num(v) => {
                let list = PyList::empty(py);
                for x in v {
                    match x {
                        Some(n) => {
                            list.append(json_to_py(py, &serde_json::Value::Number(n.clone()))?)?
                        }
                        None => list.append(py.None())?,
                    }
                }
                ("num", list.into_any())
            }
            TidyData::Text(v) => ("text", v.clone().into_pyobject(py)?.into_any()),
        };
        out.append((c.name.as_str(), kind, values))?;
    }
    Ok(out)
}

/// Every finished run, as columns (numpy arrays, or lists where a value
/// may be missing or is not a number), in run-id order.
#[pyfunction]
fn _store_runs<'py>(py: Python<'py>, path: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let path = args::path("store", path)?;
    let rows = py
        .detach(|| Reader::open(&path)?.runs())
        .map_err(store_err)?;
    let d = PyDict::new(py);
    d.set_item("run_id", column(py, &rows, |r| r.run_id))?;
    d.set_item(
        "run_key",
        rows.iter()
            .map(|r| format!("{};rep={}", r.cell, r.replicate))
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "cell",
        rows.iter().map(|r| r.cell.as_str()).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "arena",
        rows.iter().map(|r| r.arena.as_deref()).collect::<Vec<_>>(),
    )?;
    d.set_item("robots", column(py, &rows, |r| r.robots))?;
    d.set_item("informed", column(py, &rows, |r| r.informed))?;
    d.set_item("informed_count", column(py, &rows, |r| r.informed_count))?;
    d.set_item(
        "profile",
        rows.iter().map(|r| r.profile.as_str()).collect::<Vec<_>>(),
    )?;
    d.set_item("replicate", column(py, &rows, |r| r.replicate))?;
    d.set_item("seed", column(py, &rows, |r| r.seed))?;
    d.set_item("ticks", column(py, &rows, |r| r.ticks))?;
    d.set_item("sample_every", column(py, &rows, |r| r.sample_every))?;
    let params = PyList::empty(py);
    for r in &rows {
        params.append(json_to_py(py, &r.params)?)?;
    }
    d.set_item("params", params)?;
    d.set_item("phi_b", column(py, &rows, |r| r.phi_b))?;
    d.set_item("phi_w", column(py, &rows, |r| r.phi_w))?;
    d.set_item(
        "first_tick_over_90",
        rows.iter()
            .map(|r| r.first_tick_over_90)
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "final_counts",
        rows.iter()
            .map(|r| r.final_counts.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "winner",
        rows.iter().map(|r| r.winner.as_deref()).collect::<Vec<_>>(),
    )?;
    // Per run and kind of its arena (`kinds_json`): name, reading,
    // largest, phi.
    let kinds = PyList::empty(py);
    for r in &rows {
        let per_run = PyList::empty(py);
        for k in &r.kinds {
            let d = PyDict::new(py);
            d.set_item("name", &k.name)?;
            d.set_item("reading", k.reading)?;
            d.set_item("largest", k.largest)?;
            d.set_item("phi", k.phi)?;
            per_run.append(d)?;
        }
        kinds.append(per_run)?;
    }
    d.set_item("kinds", kinds)?;
    d.set_item(
        "site_colours",
        rows.iter()
            .map(|r| r.site_kinds.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("wall_seconds", column(py, &rows, |r| r.wall_seconds))?;
    Ok(d)
}

/// The sampled series of the given runs (all finished runs if None), one
/// row per run × sample: run_id, tick, phi_b, phi_w (numpy arrays),
/// counts (rows × the most sites of any run, uint32, 0-padded) and sites
/// (the number of sites of each row's run).
#[pyfunction]
#[pyo3(signature = (path, run_ids=None))]
fn _store_series<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
    run_ids: Option<Vec<u64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let path = args::path("store", path)?;
    struct Cols {
        run_id: Vec<u64>,
        tick: Vec<u64>,
        phi_b: Vec<f64>,
        phi_w: Vec<f64>,
        counts: Vec<u32>,
        sites: Vec<u8>,
        width: usize,
        kind_names: Vec<String>,
        kind_phi: Vec<f64>,
    }
    let cols = py.detach(|| -> Result<Cols, PyErr> {
        let reader = Reader::open(&path).map_err(store_err)?;
        let rows = reader.runs().map_err(store_err)?;
        let by_id: HashMap<u64, &RunRow> = rows.iter().map(|r| (r.run_id, r)).collect();
        let wanted: Vec<&RunRow> = match &run_ids {
            None => rows.iter().collect(),
            Some(ids) => ids
                .iter()
                .map(|id| {
                    by_id.get(id).copied().ok_or_else(|| {
                        PyValueError::new_err(format!(
                            "run_ids: run {id} is not in the store {}",
                            path.display()
                        ))
                    })
                })
                .collect::<PyResult<_>>()?,
        };
        let width = wanted
            .iter()
            .map(|r| r.final_counts.len())
            .max()
            .unwrap_or(0);
        let mut c = Cols {
            run_id: Vec::new(),
            tick: Vec::new(),
            phi_b: Vec::new(),
            phi_w: Vec::new(),
            counts: Vec::new(),
            sites: Vec::new(),
            width,
            kind_names: kind_names(wanted.iter().copied()),
            kind_phi: Vec::new(),
        };
        for r in wanted {
            let s = reader.series(r.run_id).map_err(store_err)?;
            for k in 0..s.len() {
                let counts = s.sample(k);
                let phi = |name: &str| phi_of(counts, r, name);
                let (b, w) = (phi("black").unwrap_or(0.0), phi("white").unwrap_or(0.0));
                for name in &c.kind_names {
                    c.kind_phi.push(phi(name).unwrap_or(f64::NAN));
                }
                c.run_id.push(r.run_id);
                c.tick.push(s.ticks[k]);
                c.phi_b.push(b);
                c.phi_w.push(w);
                c.counts.extend_from_slice(counts);
                c.counts
                    .extend(std::iter::repeat_n(0, width - counts.len()));
                c.sites.push(s.sites as u8);
            }
        }
        Ok(c)
    })?;
    let rows = cols.run_id.len();
    let d = PyDict::new(py);
    d.set_item("run_id", PyArray1::from_vec(py, cols.run_id))?;
    d.set_item("tick", PyArray1::from_vec(py, cols.tick))?;
    d.set_item("phi_b", PyArray1::from_vec(py, cols.phi_b))?;
    d.set_item("phi_w", PyArray1::from_vec(py, cols.phi_w))?;
    d.set_item(
        "counts",
        PyArray1::from_vec(py, cols.counts).reshape([rows, cols.width])?,
    )?;
    d.set_item("sites", PyArray1::from_vec(py, cols.sites))?;
    let kinds = cols.kind_names.len();
    d.set_item("kind_names", cols.kind_names)?;
    d.set_item(
        "kind_phi",
        PyArray1::from_vec(py, cols.kind_phi).reshape([rows, kinds])?,
    )?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_store_info, m)?)?;
    m.add_function(wrap_pyfunction!(_store_runs, m)?)?;
    m.add_function(wrap_pyfunction!(_store_table, m)?)?;
    m.add_function(wrap_pyfunction!(_store_series, m)?)?;
    Ok(())
}

/// The kinds met in `rows`, in order of first appearance (the export's).
fn kind_names<'a>(rows: impl IntoIterator<Item = &'a RunRow>) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        for k in &r.kinds {
            if !names.contains(&k.name) {
                names.push(k.name.clone());
            }
        }
    }
    names
}

/// Φ of kind `name` in one sample of run `r` (`None`: no site of it).
fn phi_of(counts: &[u32], r: &RunRow, name: &str) -> Option<f64> {
    counts
        .iter()
        .zip(&r.site_kinds)
        .filter(|(_, k)| k.as_str() == name)
        .map(|(&c, _)| c)
        .max()
        .map(|c| f64::from(c) / f64::from(r.robots))
}
