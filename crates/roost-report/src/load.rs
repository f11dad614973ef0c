//! Reading a results store (roost-sweep's SQLite file) into a [`Study`]:
//! the finished runs, the sweep's provenance, the cells its plan asks for,
//! and the time courses of the runs figure 3 shows. A store that a sweep is
//! still writing reads fine (read-only connection); runs not yet there show
//! up as missing.

use std::collections::BTreeMap;
use std::path::Path;

use roost_core::Experiment;
use roost_sweep::plan::Plan;
use roost_sweep::store::{read_runs, read_series, read_sweep_info, RunRow};

use crate::study::{CellKey, RunRecord, Study, StudyInfo};
use crate::ReportError;

fn arena_of(s: Option<&str>) -> Option<Experiment> {
    match s? {
        "I" | "1" => Some(Experiment::I),
        "II" | "2" => Some(Experiment::II),
        "III" | "3" => Some(Experiment::III),
        _ => None,
    }
}

/// A store row as the report's record.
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
        site_colours: r.site_colours.clone(),
    }
}

/// The planned cells of a plan (TOML as the store keeps it), with their
/// replicate counts; cells of custom scenarios (no arena) are left out.
/// `None` when the plan cannot be read back.
pub fn planned_cells(plan_toml: &str) -> Option<BTreeMap<CellKey, u32>> {
    let plan = Plan::from_toml_str(plan_toml).ok()?;
    let mut m = BTreeMap::new();
    for c in plan.cell_specs() {
        if let Some(a) = arena_of(c.arena.as_deref()) {
            *m.entry(CellKey::new(a, c.robots, c.informed)).or_insert(0) += c.replicates;
        }
    }
    Some(m)
}

/// Reads the store at `path`; loads the time courses of the runs in the
/// cells (`series_arena`, `series_robots`, each of `series_rhos`).
pub fn load(
    path: &Path,
    series_arena: Experiment,
    series_robots: u32,
    series_rhos: &[f64],
) -> Result<Study, ReportError> {
    let store_err = |e: roost_sweep::store::StoreError| ReportError::Store {
        path: path.to_path_buf(),
        msg: e.to_string(),
    };
    let info = read_sweep_info(path).map_err(store_err)?;
    let rows = read_runs(path).map_err(store_err)?;
    let mut profiles: Vec<String> = rows.iter().map(|r| r.profile.clone()).collect();
    profiles.sort();
    profiles.dedup();
    let expected = planned_cells(&info.plan_toml).unwrap_or_default();
    let runs: Vec<RunRecord> = rows.iter().map(record).collect();
    let wanted: Vec<CellKey> = series_rhos
        .iter()
        .map(|&r| CellKey::new(series_arena, series_robots, r))
        .collect();
    let ids: Vec<u64> = runs
        .iter()
        .filter(|r| r.cell().is_some_and(|k| wanted.contains(&k)))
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
    })
}
