//! The store's schema: the tables (`runs` from the run record, [`crate::record`]), the marks that make a file a roost store, and the upgrades of stores made by older roosts.

use std::path::Path;

use rusqlite::{params, Connection};

use crate::{
    corrupt, default_kind_stats, record, sql_err, StoreError, APPLICATION_ID, SCHEMA_VERSION,
};

pub(crate) const SCHEMA: &str = "
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE sweep(
  id INTEGER PRIMARY KEY CHECK (id = 1),
  plan_toml TEXT NOT NULL, plan_hash TEXT NOT NULL, roost_version TEXT NOT NULL,
  git_commit TEXT, master_seed INTEGER NOT NULL, total_runs INTEGER NOT NULL,
  created_at TEXT NOT NULL, command TEXT NOT NULL);
CREATE TABLE cells(
  cell TEXT PRIMARY KEY, cell_index INTEGER NOT NULL UNIQUE, arena TEXT,
  robots INTEGER NOT NULL, informed REAL NOT NULL, informed_count INTEGER NOT NULL,
  profile TEXT NOT NULL, replicates INTEGER NOT NULL, params_json TEXT NOT NULL,
  scenario_toml TEXT NOT NULL);
CREATE TABLE series(
  run_id INTEGER PRIMARY KEY REFERENCES runs(run_id), sites INTEGER NOT NULL,
  samples INTEGER NOT NULL, count_bytes INTEGER NOT NULL, counts BLOB NOT NULL);
";

/// The `results` view (version 2).
pub(crate) const RESULTS_VIEW: &str = "
CREATE VIEW results AS
  SELECT run_id, cell, arena, robots, informed, informed_count, profile, replicate,
         seed, phi_b, phi_w, max(phi_b, phi_w) AS phi_max, winner AS consensus,
         first_tick_over_90, wall_seconds
  FROM runs;
";

/// Upgrades a store to what this build writes, in one transaction: a
/// version-1 store gets `site_colours` renamed, `winner` and `kinds_json`
/// (derived from the final counts) and the new `results` view; any store
/// gets the record's columns it lacks ([`add_missing_columns`]).
pub(crate) fn upgrade(conn: &mut Connection, path: &Path) -> Result<(), StoreError> {
    let e = sql_err(path);
    let tx = conn.transaction().map_err(&e)?;
    let version: i64 = tx
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .map_err(&e)?;
    if version != 1 {
        add_missing_columns(&tx, path)?;
        return tx.commit().map_err(&e);
    }
    tx.execute_batch(
        "DROP VIEW IF EXISTS results;
         ALTER TABLE runs RENAME COLUMN site_colours TO site_kinds;
         ALTER TABLE runs ADD COLUMN winner TEXT;
         ALTER TABLE runs ADD COLUMN kinds_json TEXT;",
    )
    .map_err(&e)?;
    add_missing_columns(&tx, path)?;
    tx.execute_batch(RESULTS_VIEW).map_err(&e)?;
    backfill(&tx, path)?;
    tx.execute(
        "UPDATE meta SET value = ?1 WHERE key = 'schema_version'",
        [SCHEMA_VERSION.to_string()],
    )
    .map_err(&e)?;
    tx.execute_batch(&format!("PRAGMA user_version = {SCHEMA_VERSION};"))
        .map_err(&e)?;
    tx.commit().map_err(&e)
}

/// Fills `winner` and `kinds_json` of the runs copied from a version-1
/// store (`kinds_json` NULL): black and white, from the final counts.
pub(crate) fn backfill(conn: &Connection, path: &Path) -> Result<(), StoreError> {
    let e = sql_err(path);
    let mut st = conn
        .prepare(
            "SELECT run_id, robots, final_counts, site_kinds FROM runs WHERE kinds_json IS NULL",
        )
        .map_err(&e)?;
    let rows: Vec<(i64, u32, String, String)> = st
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))
        .map_err(&e)?
        .collect::<Result<_, _>>()
        .map_err(&e)?;
    let mut up = conn
        .prepare("UPDATE runs SET winner = ?2, kinds_json = ?3 WHERE run_id = ?1")
        .map_err(&e)?;
    for (id, robots, counts, kinds) in rows {
        let counts: Vec<u32> = serde_json::from_str(&counts)
            .map_err(|x| corrupt(path, format!("run {id}: final_counts: {x}")))?;
        let kinds: Vec<String> = serde_json::from_str(&kinds)
            .map_err(|x| corrupt(path, format!("run {id}: site_colours: {x}")))?;
        let (stats, winner) = default_kind_stats(&counts, &kinds, robots);
        up.execute(params![
            id,
            winner,
            serde_json::to_string(&stats).expect("kind stats serialise")
        ])
        .map_err(&e)?;
    }
    Ok(())
}

/// Checks the marks of an open database: roost's application id and a
/// schema version this build reads.
/// An SQLite error that says the file or its folder cannot be written
/// (what a WAL reader needs for its `-shm` index).
pub(crate) fn read_only_error(e: &rusqlite::Error) -> bool {
    matches!(
        e.sqlite_error_code(),
        Some(rusqlite::ErrorCode::ReadOnly | rusqlite::ErrorCode::CannotOpen)
    )
}

pub(crate) fn check_marks(conn: &Connection, path: &Path) -> Result<(), StoreError> {
    let not_roost = |why: String| StoreError::NotRoost {
        path: path.display().to_string(),
        why,
    };
    let app: i32 = conn
        .query_row("PRAGMA application_id", [], |r| r.get(0))
        .map_err(|e| {
            // A store that cannot be read as it stands (a read-only folder
            // for its WAL index) is a store: the caller decides.
            if read_only_error(&e) {
                sql_err(path)(e)
            } else {
                not_roost(e.to_string())
            }
        })?;
    if app != APPLICATION_ID {
        return Err(not_roost(format!(
            "application_id {app:#x}, expected {APPLICATION_ID:#x}"
        )));
    }
    let version: i64 = conn
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .map_err(sql_err(path))?;
    if version > SCHEMA_VERSION {
        return Err(StoreError::NewerSchema {
            path: path.display().to_string(),
            found: version,
            supported: SCHEMA_VERSION,
        });
    }
    if version < 1 {
        return Err(not_roost(format!("schema version {version}")));
    }
    Ok(())
}

/// The columns of a store's `runs` table.
pub(crate) fn runs_columns_of(conn: &Connection, path: &Path) -> Result<Vec<String>, StoreError> {
    runs_columns_in(conn, "main", path)
}

/// The columns of the `runs` table of the attached database `schema`.
pub(crate) fn runs_columns_in(
    conn: &Connection,
    schema: &str,
    path: &Path,
) -> Result<Vec<String>, StoreError> {
    let mut st = conn
        .prepare(&format!(
            "SELECT name FROM pragma_table_info('runs', '{schema}')"
        ))
        .map_err(sql_err(path))?;
    let names = st
        .query_map([], |r| r.get::<_, String>(0))
        .map_err(sql_err(path))?
        .collect::<Result<Vec<_>, _>>()
        .map_err(sql_err(path))?;
    Ok(names)
}

/// Adds the record's columns that a store made by an older roost lacks
/// (per-run metrics added since; nullable, so its runs hold NULL).
pub(crate) fn add_missing_columns(conn: &Connection, path: &Path) -> Result<(), StoreError> {
    let have = runs_columns_of(conn, path)?;
    for c in record::RUN_COLUMNS {
        if !have.iter().any(|h| h == c.name) && c.nullable {
            conn.execute_batch(&format!(
                "ALTER TABLE runs ADD COLUMN {} {}",
                c.name,
                c.domain.sql_type()
            ))
            .map_err(sql_err(path))?;
        }
    }
    Ok(())
}
