//! The one loader: a results store (roost-sweep's SQLite file) read into a
//! [`Study`]: the finished runs, the sweep's provenance, the planned cells
//! with their typed axis values (from the stored cell parameters, in the
//! plan's axis order; never parsed back out of key strings), and the time
//! courses of the cells a caller asks for. A store that a sweep is still
//! writing reads fine (read-only connection); runs not yet there show up as
//! missing. The report, the ODE page ([`crate::confront`]), the comparison
//! with reference runs ([`crate::compare`]) and the calibration all read
//! through it.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use roost_core::Experiment;
use roost_store::{read_cells, read_runs, read_series, read_sweep_info, RunRow, StoredCell};

use crate::study::{AxisValue, CellKey, RunRecord, Study, StudyCell, StudyInfo};
use crate::ReportError;

fn arena_of(s: Option<&str>) -> Option<Experiment> {
    match s? {
        "I" | "1" => Some(Experiment::I),
        "II" | "2" => Some(Experiment::II),
        "III" | "3" => Some(Experiment::III),
        _ => None,
    }
}

/// A store row as the report's record (variant 0 until the loader places
/// it).
pub fn record(r: &RunRow) -> RunRecord {
    RunRecord {
        run_id: r.run_id,
        arena: arena_of(r.arena.as_deref()),
        robots: r.robots,
        informed: r.informed,
        seed: r.seed,
        ticks: r.ticks,
        sample_every: r.sample_every,
        phi_b: r.phi_b,
        phi_w: r.phi_w,
        first_tick_over_90: r.first_tick_over_90,
        final_counts: r.final_counts.clone(),
        site_kinds: r.site_kinds.clone(),
        kinds: r.kinds.clone(),
        winner: r.winner.clone(),
        cell: r.cell.clone(),
        variant: 0,
        flock: flock_record(r),
    }
}

/// The `flock_*` metrics of a stored run, if it had lights.
fn flock_record(r: &RunRow) -> Option<crate::study::FlockRecord> {
    use roost_store::record::Datum;
    let get = |name: &str| r.metrics.iter().find(|(n, _)| *n == name).map(|(_, v)| v);
    let real = |name: &str| match get(name) {
        Some(Datum::Real(x)) => Some(*x),
        _ => None,
    };
    let uint = |name: &str| match get(name) {
        Some(Datum::UInt(x)) => Some(*x),
        _ => None,
    };
    Some(crate::study::FlockRecord {
        polarisation: real("flock_polarisation")?,
        cohesion: real("flock_cohesion")?,
        light_distance: real("flock_light_distance")?,
        groups: uint("flock_groups")? as u32,
        reach_tick: uint("flock_reach_tick"),
        light: uint("flock_light").map(|l| l as u32),
        bearing: real("flock_bearing"),
    })
}

/// The axis values of a stored cell in the plan's axis order (`order`;
/// keys the plan does not name follow, sorted).
fn typed_axes(c: &StoredCell, order: &[String]) -> Vec<(String, AxisValue)> {
    let Some(map) = c.params.as_object() else {
        return Vec::new();
    };
    let mut axes: Vec<(String, AxisValue)> = order
        .iter()
        .filter_map(|k| map.get(k).map(|v| (k.clone(), AxisValue(v.clone()))))
        .collect();
    for (k, v) in map {
        if !order.contains(k) {
            axes.push((k.clone(), AxisValue(v.clone())));
        }
    }
    axes
}

/// Reads the store at `path` into a study; loads the time courses of the
/// runs of the cells `series` picks.
pub fn load_study(path: &Path, series: impl Fn(&StudyCell) -> bool) -> Result<Study, ReportError> {
    let store_err = |e: roost_store::StoreError| ReportError::Store {
        path: path.to_path_buf(),
        cause: Box::new(e),
    };
    let info = read_sweep_info(path).map_err(store_err)?;
    let stored = read_cells(path).map_err(store_err)?;
    let rows = read_runs(path).map_err(store_err)?;
    // The plan's axis order, from the plan the store keeps.
    let order: Vec<String> = roost_input::plan::Plan::from_toml_str(&info.plan_toml)
        .map(|p| p.axes.iter().map(|a| a.key.clone()).collect())
        .unwrap_or_default();
    // Cells and variants in plan order.
    let mut variants: Vec<String> = Vec::new();
    let mut cells: Vec<StudyCell> = Vec::with_capacity(stored.len());
    for c in &stored {
        let mut cell = StudyCell {
            key: c.cell.clone(),
            index: c.index,
            arena: arena_of(c.arena.as_deref()),
            robots: c.robots,
            informed: c.informed,
            profile: c.profile.clone(),
            replicates: c.replicates,
            axes: typed_axes(c, &order),
            variant: 0,
            scenario_toml: c.scenario_toml.clone(),
        };
        let name = cell.variant_name();
        cell.variant = match variants.iter().position(|n| *n == name) {
            Some(v) => v,
            None => {
                variants.push(name);
                variants.len() - 1
            }
        } as u16;
        cells.push(cell);
    }
    let cell_of: HashMap<&str, &StudyCell> = cells.iter().map(|c| (c.key.as_str(), c)).collect();
    let mut expected = BTreeMap::new();
    for c in &cells {
        if let Some(a) = c.arena {
            let key = CellKey {
                variant: c.variant,
                ..CellKey::new(a, c.robots, c.informed)
            };
            *expected.entry(key).or_insert(0) += c.replicates;
        }
    }
    let mut profiles: Vec<String> = rows.iter().map(|r| r.profile.clone()).collect();
    profiles.sort();
    profiles.dedup();
    let runs: Vec<RunRecord> = rows
        .iter()
        .map(|r| RunRecord {
            variant: cell_of.get(r.cell.as_str()).map_or(0, |c| c.variant),
            ..record(r)
        })
        .collect();
    let ids: Vec<u64> = rows
        .iter()
        .filter(|r| cell_of.get(r.cell.as_str()).is_some_and(|c| series(c)))
        .map(|r| r.run_id)
        .collect();
    let series = read_series(path, &ids)
        .map_err(store_err)?
        .into_iter()
        .collect();
    Ok(Study {
        info: Some(StudyInfo {
            command: info.command,
            roost_version: info.roost_version,
            git_commit: info.git_commit,
            plan_toml: info.plan_toml,
            plan_hash: info.plan_hash,
            master_seed: info.master_seed,
            total_runs: info.total_runs,
            created_at: info.created_at,
            profiles,
        }),
        runs,
        expected,
        series,
        variants,
        cells,
    })
}

/// Reads the store at `path` for the report: the time courses of the runs
/// in the cells (`series_arena`, `series_robots`, each of `series_rhos`).
pub fn load(
    path: &Path,
    series_arena: Experiment,
    series_robots: u32,
    series_rhos: &[f64],
) -> Result<Study, ReportError> {
    load_study(path, |c| {
        c.arena == Some(series_arena)
            && c.robots == series_robots
            && series_rhos.iter().any(|&r| {
                CellKey::new(series_arena, series_robots, r)
                    == CellKey::new(series_arena, c.robots, c.informed)
            })
    })
}
