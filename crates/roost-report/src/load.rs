//! Reading a results store (roost-sweep's SQLite file) into a [`Study`]:
//! the finished runs, the sweep's provenance, the cells its plan asks for,
//! and the time courses of the runs figure 3 shows. A store that a sweep is
//! still writing reads fine (read-only connection); runs not yet there show
//! up as missing.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use roost_core::Experiment;
use roost_store::{read_cells, read_runs, read_series, read_sweep_info, RunRow};

use crate::study::{variant_of, CellKey, RunRecord, Study, StudyInfo};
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
        site_kinds: r.site_kinds.clone(),
        kinds: r.kinds.clone(),
        winner: r.winner.clone(),
        cell: r.cell.clone(),
        variant: 0,
    }
}

/// Reads the store at `path`; loads the time courses of the runs in the
/// cells (`series_arena`, `series_robots`, each of `series_rhos`).
pub fn load(
    path: &Path,
    series_arena: Experiment,
    series_robots: u32,
    series_rhos: &[f64],
) -> Result<Study, ReportError> {
    let store_err = |e: roost_store::StoreError| ReportError::Store {
        path: path.to_path_buf(),
        cause: Box::new(e),
    };
    let info = read_sweep_info(path).map_err(store_err)?;
    let cells = read_cells(path).map_err(store_err)?;
    let rows = read_runs(path).map_err(store_err)?;
    // Variants in plan order, and the planned cells of the paper's arenas.
    let mut variants: Vec<String> = Vec::new();
    let mut variant_of_cell: HashMap<&str, u16> = HashMap::new();
    let mut expected = BTreeMap::new();
    for c in &cells {
        let name = variant_of(&c.cell);
        let v = match variants.iter().position(|n| *n == name) {
            Some(v) => v,
            None => {
                variants.push(name);
                variants.len() - 1
            }
        } as u16;
        variant_of_cell.insert(&c.cell, v);
        if let Some(a) = arena_of(c.arena.as_deref()) {
            let key = CellKey {
                variant: v,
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
            variant: variant_of_cell.get(r.cell.as_str()).copied().unwrap_or(0),
            ..record(r)
        })
        .collect();
    // Time courses of the wanted cells of every variant.
    let wanted = |k: CellKey| {
        series_rhos.iter().any(|&r| {
            k == CellKey {
                variant: k.variant,
                ..CellKey::new(series_arena, series_robots, r)
            }
        })
    };
    let ids: Vec<u64> = runs
        .iter()
        .filter(|r| r.cell().is_some_and(wanted))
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
        planned: cells
            .iter()
            .map(|c| (c.cell.clone(), c.replicates))
            .collect(),
    })
}
