//! The results store: one SQLite file per sweep (or shard), the end of the
//! simulation pipeline and the start of the report.
//!
//! Schema version [`SCHEMA_VERSION`]; the file is marked as a roost store by
//! `PRAGMA application_id` = [`APPLICATION_ID`] ("Roos") and
//! `PRAGMA user_version` = schema version (also in `meta`). Tables:
//!
//! - `meta(key, value)`: `schema_version`, `application`.
//! - `sweep`: one row (`id = 1`): `plan_toml` (canonical plan), `plan_hash`
//!   (digest of the plan and of every cell's resolved scenario),
//!   `roost_version`, `git_commit`, `master_seed`, `total_runs`,
//!   `created_at` (UTC, RFC 3339), `command`.
//! - `cells`: one row per plan cell (`cell` key, axis values, expected
//!   `replicates`, the resolved `scenario_toml`).
//! - `runs`: one row per finished run, `run_id` = its index in the plan.
//!   `seed` holds the u64 seed's bit pattern as a signed 64-bit integer (add
//!   2^64 to negative values). `final_counts`, `site_kinds` (the kind name
//!   of each site) and `params_json` are JSON text; `first_tick_over_90` is
//!   NULL if never. `phi_b` and `phi_w` are the paper's Φ of black and
//!   white (0 for a colour the arena lacks). `kinds_json` holds, per kind of
//!   the arena in its order, `{"name", "reading", "largest", "phi"}`: the
//!   largest aggregate of the kind at the last tick and Φ = largest / N.
//!   `winner` is the kind of a > 90 % aggregate at the last tick, NULL for
//!   none.
//! - `series`: per run, `counts` is a BLOB of little-endian unsigned
//!   integers of `count_bytes` bytes (2, or 4 when N > 65535), sample-major:
//!   sample s, site k at index `s × sites + k`. The sampled ticks are not
//!   stored: they are `sample_every, 2·sample_every, …` up to `ticks`, plus
//!   `ticks` itself when it is not a multiple (`samples` gives the count).
//! - view `results`: runs with `phi_max`, `consensus` (the winner's kind or
//!   NULL: largest aggregate over 90 %) for quick queries.
//!
//! Version 1 (before kinds) had `site_colours` where version 2 has
//! `site_kinds`, and neither `winner` nor `kinds_json`; its arenas were
//! all black and white. [`Reader`] reads it as it is, deriving the
//! missing columns from `final_counts`; opening one to write (resuming a
//! sweep, merging into it) upgrades it in place, in one transaction.
//!
//! Durability: WAL journal with `synchronous = FULL`, one transaction per
//! finished run. FULL costs one fsync per run (runs take 0.1–2 s, so this
//! is far below 1 %) and means a committed run survives a power cut, not
//! only a process crash, as the resume guarantee promises. Readers open the
//! file read-only and see a consistent snapshot while a sweep writes.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Duration;

pub mod lock;
pub mod merge;
pub mod record;

use roost_core::metrics::Series;
use roost_core::Colour;
use rusqlite::types::ValueRef;
use rusqlite::{params, Connection, OpenFlags};
use serde::{Deserialize, Serialize};

/// The schema version this build writes and the newest it reads.
pub const SCHEMA_VERSION: i64 = 2;

/// The kinds outcome of one kind in one run (`kinds_json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KindStat {
    /// The kind's name.
    pub name: String,
    /// Its ground reading.
    pub reading: f64,
    /// Its largest aggregate at the last tick, robots.
    pub largest: u32,
    /// largest / N.
    pub phi: f64,
}

/// Per-kind outcomes and the winner of a run of an arena with only the
/// default kinds (black, white): what a version-1 store implies.
pub fn default_kind_stats(
    final_counts: &[u32],
    site_kinds: &[String],
    robots: u32,
) -> (Vec<KindStat>, Option<String>) {
    let n = f64::from(robots);
    let kinds: Vec<KindStat> = [Colour::Black, Colour::White]
        .iter()
        .map(|c| {
            let largest = final_counts
                .iter()
                .zip(site_kinds)
                .filter(|(_, k)| k.as_str() == c.name())
                .map(|(&x, _)| x)
                .max()
                .unwrap_or(0);
            KindStat {
                name: c.name().to_string(),
                reading: c.reading(),
                largest,
                phi: f64::from(largest) / n,
            }
        })
        .collect();
    let winner = final_counts
        .iter()
        .enumerate()
        .max_by_key(|&(_, c)| *c)
        .filter(|&(_, &c)| f64::from(c) > roost_core::metrics::CONSENSUS_FRACTION * n)
        .and_then(|(k, _)| site_kinds.get(k).cloned());
    (kinds, winner)
}

/// `PRAGMA application_id` of a roost store: "Roos" in ASCII.
pub const APPLICATION_ID: i32 = 0x526f_6f73;

/// What can go wrong with a store. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// SQLite failed (full disk, locked, I/O error, ...).
    // `cause`, not `source`: SQLite's message is complete, and a source
    // would make the binary print it twice in the error chain.
    #[error("store {path}: {cause}")]
    Sqlite {
        /// The store file.
        path: String,
        /// SQLite's error.
        cause: rusqlite::Error,
    },
    /// The store's folder could not be created.
    #[error("cannot create the folder {path} for the store: {cause}")]
    CreateDir {
        /// The folder.
        path: String,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// The folder or file could not be created or read.
    #[error("store {path}: {cause}")]
    Io {
        /// The path that failed.
        path: String,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// The path given for the store cannot be looked at (a file where a
    /// folder of the path should be, no permission): bad input, unlike
    /// [`StoreError::Io`].
    #[error("store {path}: {cause}")]
    Unusable {
        /// The path as given.
        path: String,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// No store at this path.
    #[error("store {path}: no such file")]
    Missing {
        /// The path as given.
        path: String,
    },
    /// The file is not a roost results store.
    #[error("{path} is not a roost results store ({why})")]
    NotRoost {
        /// The file.
        path: String,
        /// What gave it away.
        why: String,
    },
    /// The store was written by a newer roost.
    #[error("store {path} has schema version {found}; this roost reads up to version {supported}: use a newer roost")]
    NewerSchema {
        /// The file.
        path: String,
        /// Its schema version.
        found: i64,
        /// The newest this build reads.
        supported: i64,
    },
    /// The store belongs to another plan.
    #[error("store {path} was made by another plan (plan hash {found}, this plan {expected}): use another --store, or the plan that made it")]
    OtherPlan {
        /// The file.
        path: String,
        /// The store's plan hash.
        found: String,
        /// This plan's hash.
        expected: String,
    },
    /// The path is an empty file: not a store, and not replaced by one.
    #[error("store {path} is an empty file, not a roost results store: remove it, or choose another store path")]
    Empty {
        /// The file.
        path: String,
    },
    /// The path is a folder (or another non-file), not a store file.
    #[error("store {path} is a folder, not a roost results store file: choose a file path such as {path}/roost.sqlite")]
    NotAFile {
        /// The path.
        path: String,
    },
    /// The path is a symbolic link to nothing.
    #[error("store {path} is a symbolic link to {target}, which does not exist: fix the link, or choose another store path")]
    Dangling {
        /// The link.
        path: String,
        /// What it points to.
        target: String,
    },
    /// Another process holds the store's writer lock.
    #[error("store {path} is being written by process {pid}{on} since {since}{hint}")]
    Locked {
        /// The file.
        path: String,
        /// The process holding the lock.
        pid: u32,
        /// ` on host H` when it holds it from another machine, else empty.
        on: String,
        /// When it took the lock (UTC, RFC 3339).
        since: String,
        /// What to do about it.
        hint: String,
    },
    /// A value in the store is not what the schema says.
    #[error("store {path}: {message}")]
    Corrupt {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// One finished run, as the `runs` table holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// Index of the run in the plan.
    pub run_id: u64,
    /// Cell key (axis values), e.g. `arena=I;robots=20;informed=0.1`.
    pub cell: String,
    /// "I", "II", "III", or `None` for a custom arena.
    pub arena: Option<String>,
    /// Swarm size N.
    pub robots: u32,
    /// rho_I.
    pub informed: f64,
    /// round(rho_I N).
    pub informed_count: u32,
    /// Profile name.
    pub profile: String,
    /// Replicate within the cell.
    pub replicate: u32,
    /// The run's seed.
    pub seed: u64,
    /// Ticks simulated.
    pub ticks: u64,
    /// Sampling period, ticks.
    pub sample_every: u64,
    /// The axis values of this run (JSON object).
    pub params: serde_json::Value,
    /// Phi_b at the last tick.
    pub phi_b: f64,
    /// Phi_w at the last tick.
    pub phi_w: f64,
    /// First sampled tick with the largest aggregate above 90 %.
    pub first_tick_over_90: Option<u64>,
    /// Per-site counts at the last tick.
    pub final_counts: Vec<u32>,
    /// The kind (name) of each site.
    pub site_kinds: Vec<String>,
    /// Per kind of the arena, in its order: largest aggregate and Φ.
    pub kinds: Vec<KindStat>,
    /// The kind of a > 90 % aggregate at the last tick, if any.
    pub winner: Option<String>,
    /// Wall time of the stepping, s (timing only, not part of the result).
    pub wall_seconds: f64,
    /// The per-run metrics beyond these fields ([`record::Source::Metric`]),
    /// by column name, in the record's order (NULL where a store made
    /// before a metric existed lacks it).
    pub metrics: Vec<(&'static str, record::Datum)>,
}

/// The `sweep` table: what made this store.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepInfo {
    /// The canonical plan TOML.
    pub plan_toml: String,
    /// Digest of the plan and its resolved scenarios.
    pub plan_hash: String,
    /// roost version that created the store.
    pub roost_version: String,
    /// Git commit of the build, if known.
    pub git_commit: Option<String>,
    /// Master seed.
    pub master_seed: u64,
    /// Runs in the whole plan (all shards).
    pub total_runs: u64,
    /// When the store was created (UTC, RFC 3339).
    pub created_at: String,
    /// The command line that created it.
    pub command: String,
}

const SCHEMA: &str = "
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
const RESULTS_VIEW: &str = "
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
fn upgrade(conn: &mut Connection, path: &Path) -> Result<(), StoreError> {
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

fn sql_err(path: &Path) -> impl Fn(rusqlite::Error) -> StoreError + '_ {
    move |cause| StoreError::Sqlite {
        path: path.display().to_string(),
        cause,
    }
}

/// The store as its single writer sees it. Opening an existing store for
/// writing takes its writer lock ([`lock`]), released when this is dropped.
pub struct Store {
    conn: Connection,
    path: PathBuf,
    _lock: Option<lock::WriterLock>,
}

/// What one cell contributes to the `cells` table.
pub struct CellRow<'a> {
    /// Cell key.
    pub cell: &'a str,
    /// Index in the plan.
    pub index: usize,
    /// "I".."III" or None.
    pub arena: Option<&'a str>,
    /// N.
    pub robots: u32,
    /// rho_I.
    pub informed: f64,
    /// round(rho_I N).
    pub informed_count: u32,
    /// Profile name.
    pub profile: &'a str,
    /// Expected runs.
    pub replicates: u32,
    /// Axis values.
    pub params: &'a serde_json::Value,
    /// Resolved scenario.
    pub scenario_toml: String,
}

/// Checks the marks of an open database: roost's application id and a
/// schema version this build reads.
fn check_marks(conn: &Connection, path: &Path) -> Result<(), StoreError> {
    let not_roost = |why: String| StoreError::NotRoost {
        path: path.display().to_string(),
        why,
    };
    let app: i32 = conn
        .query_row("PRAGMA application_id", [], |r| r.get(0))
        .map_err(|e| not_roost(e.to_string()))?;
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

/// What is at a store path: nothing (a store is to be made), or a file to
/// open. An empty file or a symbolic link to nothing is refused with its
/// own message (creating a store over them would fail with "File exists").
fn probe(path: &Path) -> Result<bool, StoreError> {
    let shown = || path.display().to_string();
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(true),
        Err(cause) => {
            return Err(StoreError::Unusable {
                path: shown(),
                cause,
            })
        }
        Ok(_) => {}
    }
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(StoreError::Dangling {
            path: shown(),
            target: std::fs::read_link(path)
                .map_or_else(|_| "?".into(), |t| t.display().to_string()),
        }),
        Err(cause) => Err(StoreError::Unusable {
            path: shown(),
            cause,
        }),
        Ok(m) if m.is_dir() => Err(StoreError::NotAFile { path: shown() }),
        Ok(m) if m.is_file() && m.len() == 0 => Err(StoreError::Empty { path: shown() }),
        Ok(_) => Ok(false),
    }
}

/// Whether process `pid` exists on this machine; `None` where that cannot
/// be told (no `/proc`).
fn process_exists(pid: u32) -> Option<bool> {
    if !Path::new("/proc/self").exists() {
        return None;
    }
    Some(Path::new(&format!("/proc/{pid}")).exists())
}

/// Removes the `S.creating-PID` files (and their `-wal`, `-shm`,
/// `-journal`) that a process killed while creating store `S` left behind:
/// only those whose PID is no longer running.
fn remove_leftovers(path: &Path) {
    let (Some(name), dir) = (path.file_name(), path.parent()) else {
        return;
    };
    let dir = match dir {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let prefix = format!("{}.creating-", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name();
        let file = file.to_string_lossy();
        let Some(rest) = file.strip_prefix(&prefix) else {
            continue;
        };
        let digits = rest.split('-').next().unwrap_or("");
        let Ok(pid) = digits.parse::<u32>() else {
            continue;
        };
        let tail = &rest[digits.len()..];
        if !["", "-wal", "-shm", "-journal"].contains(&tail) {
            continue;
        }
        if pid != std::process::id() && process_exists(pid) == Some(false) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

impl Store {
    /// Opens the store at `path` for writing, creating it (and its folder)
    /// with `info` and `cells` if absent. An existing store must carry the
    /// same plan hash.
    pub fn open_or_create(
        path: &Path,
        info: &SweepInfo,
        cells: &[CellRow],
    ) -> Result<Store, StoreError> {
        Store::open_or_create_migrating(path, info, cells, None)
    }

    /// As [`Store::open_or_create`], also accepting a store that carries
    /// `legacy_hash`, the same plan's hash as an older roost computed it:
    /// its sweep row is then rewritten to `info.plan_hash`, so that later
    /// resumes and merges compare current hashes.
    pub fn open_or_create_migrating(
        path: &Path,
        info: &SweepInfo,
        cells: &[CellRow],
        legacy_hash: Option<&str>,
    ) -> Result<Store, StoreError> {
        remove_leftovers(path);
        if probe(path)? {
            Store::create_atomically(path, info, cells)?;
        }
        let mut store = Store::open_writable(path)?;
        let found = store.sweep_info()?;
        let legacy = legacy_hash.is_some_and(|h| h == found.plan_hash);
        if found.plan_hash != info.plan_hash && !legacy {
            return Err(StoreError::OtherPlan {
                path: path.display().to_string(),
                found: found.plan_hash,
                expected: info.plan_hash.clone(),
            });
        }
        store._lock = Some(lock::WriterLock::take(path)?);
        // Only the lock's holder upgrades a version-1 store.
        upgrade(&mut store.conn, path)?;
        if legacy {
            store
                .conn
                .execute(
                    "UPDATE sweep SET plan_hash = ?1 WHERE id = 1",
                    [&info.plan_hash],
                )
                .map_err(sql_err(path))?;
        }
        Ok(store)
    }

    /// Caps the file at `pages` database pages (`PRAGMA max_page_count`):
    /// further writes fail as on a full disk. For tests of that path.
    pub fn limit_pages(&self, pages: u64) -> Result<(), StoreError> {
        self.conn
            .query_row(&format!("PRAGMA max_page_count = {pages}"), [], |_| Ok(()))
            .map(|_| ())
            .map_err(sql_err(&self.path))
    }

    /// Builds a new store under a temporary name and links it into place,
    /// so that a reader (or a second sweep) never sees a half-made store:
    /// either no file or a complete one with its marks and sweep row.
    fn create_atomically(
        path: &Path,
        info: &SweepInfo,
        cells: &[CellRow],
    ) -> Result<(), StoreError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|cause| StoreError::CreateDir {
                path: dir.display().to_string(),
                cause,
            })?;
        }
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(format!(".creating-{}", std::process::id()));
        let tmp = PathBuf::from(tmp);
        let cleanup = |p: &Path| {
            for suffix in ["", "-wal", "-shm", "-journal"] {
                let mut f = p.as_os_str().to_owned();
                f.push(suffix);
                let _ = std::fs::remove_file(f);
            }
        };
        cleanup(&tmp);
        let made = (|| {
            let conn = Connection::open_with_flags(
                &tmp,
                OpenFlags::SQLITE_OPEN_READ_WRITE
                    | OpenFlags::SQLITE_OPEN_CREATE
                    | OpenFlags::SQLITE_OPEN_NO_MUTEX,
            )
            .map_err(sql_err(path))?;
            let mut store = Store {
                conn,
                path: path.to_path_buf(),
                _lock: None,
            };
            store.create(info, cells)?;
            // Closing checkpoints the WAL into the main file, so the file
            // alone is the whole store when it is linked into place.
            store.conn.close().map_err(|(_, e)| sql_err(path)(e))
        })();
        if let Err(e) = made {
            cleanup(&tmp);
            return Err(e);
        }
        // hard_link fails if the store appeared meanwhile: use that one.
        let linked = match std::fs::hard_link(&tmp, path) {
            Ok(()) => Ok(()),
            Err(e)
                if e.kind() == std::io::ErrorKind::AlreadyExists
                    && std::fs::metadata(path).is_ok_and(|m| m.len() > 0) =>
            {
                Ok(())
            }
            Err(cause) => Err(StoreError::Io {
                path: path.display().to_string(),
                cause,
            }),
        };
        cleanup(&tmp);
        linked
    }

    /// Opens an existing store for writing (merge into it).
    pub fn open_existing(path: &Path) -> Result<Store, StoreError> {
        if probe(path)? {
            return Err(StoreError::Missing {
                path: path.display().to_string(),
            });
        }
        let mut store = Store::open_writable(path)?;
        store._lock = Some(lock::WriterLock::take(path)?);
        // Only the lock's holder upgrades a version-1 store.
        upgrade(&mut store.conn, path)?;
        Ok(store)
    }

    /// Opens a file that must already be a roost store, read-write, with
    /// the store's pragmas.
    fn open_writable(path: &Path) -> Result<Store, StoreError> {
        let conn = Connection::open_with_flags(
            path,
            OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(sql_err(path))?;
        check_marks(&conn, path)?;
        let store = Store {
            conn,
            path: path.to_path_buf(),
            _lock: None,
        };
        store.pragmas()?;
        Ok(store)
    }

    fn pragmas(&self) -> Result<(), StoreError> {
        let e = sql_err(&self.path);
        self.conn
            .busy_timeout(Duration::from_secs(30))
            .map_err(&e)?;
        let mode: String = self
            .conn
            .query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0))
            .map_err(&e)?;
        if !mode.eq_ignore_ascii_case("wal") {
            return Err(StoreError::Corrupt {
                path: self.path.display().to_string(),
                message: format!("cannot switch to WAL journal (got {mode})"),
            });
        }
        self.conn
            .execute_batch("PRAGMA synchronous = FULL;")
            .map_err(&e)?;
        Ok(())
    }

    fn create(&mut self, info: &SweepInfo, cells: &[CellRow]) -> Result<(), StoreError> {
        self.pragmas()?;
        let e = sql_err(&self.path);
        let tx = self.conn.transaction().map_err(&e)?;
        tx.execute_batch(SCHEMA).map_err(&e)?;
        tx.execute_batch(&record::create_runs_sql()).map_err(&e)?;
        tx.execute_batch("CREATE INDEX runs_cell ON runs(cell);")
            .map_err(&e)?;
        tx.execute_batch(RESULTS_VIEW).map_err(&e)?;
        tx.execute_batch(&format!(
            "PRAGMA application_id = {APPLICATION_ID}; PRAGMA user_version = {SCHEMA_VERSION};"
        ))
        .map_err(&e)?;
        tx.execute(
            "INSERT INTO meta(key, value) VALUES ('schema_version', ?1), ('application', 'roost results store')",
            [SCHEMA_VERSION.to_string()],
        )
        .map_err(&e)?;
        insert_sweep(&tx, info).map_err(&e)?;
        {
            let mut st = tx
                .prepare(
                    "INSERT INTO cells(cell, cell_index, arena, robots, informed, informed_count, profile, replicates, params_json, scenario_toml) VALUES (?1,?2,?3,?4,?5,?6,?7,?8,?9,?10)",
                )
                .map_err(&e)?;
            for c in cells {
                st.execute(params![
                    c.cell,
                    c.index as i64,
                    c.arena,
                    c.robots,
                    c.informed,
                    c.informed_count,
                    c.profile,
                    c.replicates,
                    c.params.to_string(),
                    c.scenario_toml
                ])
                .map_err(&e)?;
            }
        }
        tx.commit().map_err(&e)
    }

    /// The store's `sweep` row.
    pub fn sweep_info(&self) -> Result<SweepInfo, StoreError> {
        query_sweep(&self.conn, &self.path)
    }

    /// Ids of the runs already in the store.
    pub fn run_ids(&self) -> Result<BTreeSet<u64>, StoreError> {
        let e = sql_err(&self.path);
        let mut st = self.conn.prepare("SELECT run_id FROM runs").map_err(&e)?;
        let mut raw = st.query([]).map_err(&e)?;
        let mut ids = BTreeSet::new();
        while let Some(r) = raw.next().map_err(&e)? {
            let c = Cols {
                row: r,
                names: &["run_id"],
            };
            let id = c
                .int(0, 0, i64::MAX)
                .map_err(|m| corrupt(&self.path, format!("runs table, a row: {m}")))?;
            ids.insert(id as u64);
        }
        Ok(ids)
    }

    /// Writes one finished run and its series in one transaction.
    pub fn insert_run(
        &mut self,
        row: &RunRow,
        run_key: &str,
        series: &Series,
    ) -> Result<(), StoreError> {
        let e = sql_err(&self.path);
        let blob = encode_counts(series, row.robots);
        let tx = self.conn.transaction().map_err(&e)?;
        let now = now_rfc3339();
        let values: Vec<rusqlite::types::Value> = record::RUN_COLUMNS
            .iter()
            .map(|c| sql_value(record::value_of(c, row, run_key, &now)))
            .collect();
        let marks: Vec<String> = (1..=values.len()).map(|k| format!("?{k}")).collect();
        tx.prepare_cached(&format!(
            "INSERT INTO runs({}) VALUES ({})",
            record::column_list(),
            marks.join(",")
        ))
        .map_err(&e)?
        .execute(rusqlite::params_from_iter(values))
        .map_err(&e)?;
        tx.prepare_cached("INSERT INTO series(run_id, sites, samples, count_bytes, counts) VALUES (?1,?2,?3,?4,?5)")
            .map_err(&e)?
            .execute(params![
                row.run_id as i64,
                series.sites as i64,
                series.len() as i64,
                blob.0,
                blob.1
            ])
            .map_err(&e)?;
        tx.commit().map_err(&e)
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// A record value as SQLite stores it (an unsigned integer as the i64 of
/// its bit pattern).
fn sql_value(d: record::Datum) -> rusqlite::types::Value {
    use record::Datum;
    use rusqlite::types::Value;
    match d {
        Datum::Null => Value::Null,
        Datum::Int(i) => Value::Integer(i),
        Datum::UInt(u) => Value::Integer(u as i64),
        Datum::Real(x) => Value::Real(x),
        Datum::Text(t) => Value::Text(t),
    }
}

/// A value of column `name` read from SQLite as a record value; a blob or
/// text that is not UTF-8 is refused with the column's message.
fn datum(v: ValueRef<'_>, name: &str, domain: record::Domain) -> Result<record::Datum, String> {
    use record::Datum;
    Ok(match v {
        ValueRef::Null => Datum::Null,
        ValueRef::Integer(i) => Datum::Int(i),
        ValueRef::Real(x) => Datum::Real(x),
        ValueRef::Text(t) => Datum::Text(
            std::str::from_utf8(t)
                .map_err(|_| format!("column {name} = text: expected UTF-8 text"))?
                .to_string(),
        ),
        ValueRef::Blob(_) => {
            return Err(format!(
                "column {name} = a blob: expected {}",
                record::expected(domain)
            ))
        }
    })
}

/// The columns of a store's `runs` table.
fn runs_columns_of(conn: &Connection, path: &Path) -> Result<Vec<String>, StoreError> {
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
fn add_missing_columns(conn: &Connection, path: &Path) -> Result<(), StoreError> {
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

fn insert_sweep(conn: &Connection, info: &SweepInfo) -> rusqlite::Result<usize> {
    conn.execute(
        "INSERT INTO sweep(id, plan_toml, plan_hash, roost_version, git_commit, master_seed, total_runs, created_at, command) VALUES (1,?1,?2,?3,?4,?5,?6,?7,?8)",
        params![
            info.plan_toml,
            info.plan_hash,
            info.roost_version,
            info.git_commit,
            info.master_seed as i64,
            info.total_runs as i64,
            info.created_at,
            info.command
        ],
    )
}

/// (bytes per count, little-endian sample-major counts).
fn encode_counts(series: &Series, robots: u32) -> (i64, Vec<u8>) {
    if robots <= u32::from(u16::MAX) {
        let mut b = Vec::with_capacity(series.counts.len() * 2);
        for &c in &series.counts {
            b.extend_from_slice(&(c as u16).to_le_bytes());
        }
        (2, b)
    } else {
        let mut b = Vec::with_capacity(series.counts.len() * 4);
        for &c in &series.counts {
            b.extend_from_slice(&c.to_le_bytes());
        }
        (4, b)
    }
}

/// The sampled ticks of a run of `ticks` ticks sampled every `k`.
pub fn sample_ticks(ticks: u64, k: u64) -> Vec<u64> {
    let mut v: Vec<u64> = (1..=ticks / k).map(|s| s * k).collect();
    if ticks % k != 0 {
        v.push(ticks);
    }
    v
}

/// A store opened read-only: a consistent view while a sweep writes.
pub struct Reader {
    conn: Connection,
    path: PathBuf,
}

impl Reader {
    /// Opens the store at `path` read-only.
    pub fn open(path: &Path) -> Result<Reader, StoreError> {
        Ok(Reader {
            conn: open_read(path)?,
            path: path.to_path_buf(),
        })
    }

    /// Every finished run, ordered by run id.
    pub fn runs(&self) -> Result<Vec<RunRow>, StoreError> {
        query_runs(&self.conn, &self.path, "")
    }

    /// The sampled series of run `run_id`.
    pub fn series(&self, run_id: u64) -> Result<Series, StoreError> {
        query_series(&self.conn, &self.path, run_id)
    }

    /// The `sweep` row.
    pub fn sweep_info(&self) -> Result<SweepInfo, StoreError> {
        query_sweep(&self.conn, &self.path)
    }
}

/// Opens a store read-only (safe while a sweep writes to it).
fn open_read(path: &Path) -> Result<Connection, StoreError> {
    if probe(path)? {
        return Err(StoreError::Missing {
            path: path.display().to_string(),
        });
    }
    let conn = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(sql_err(path))?;
    conn.busy_timeout(Duration::from_secs(30))
        .map_err(sql_err(path))?;
    check_marks(&conn, path)?;
    Ok(conn)
}

const SWEEP_COLUMNS: &[&str] = &[
    "plan_toml",
    "plan_hash",
    "roost_version",
    "git_commit",
    "master_seed",
    "total_runs",
    "created_at",
    "command",
];

/// The most runs a store's plan may have (roost-input's bound on plans).
pub const MAX_TOTAL_RUNS: i64 = 100_000_000;

fn query_sweep(conn: &Connection, path: &Path) -> Result<SweepInfo, StoreError> {
    let e = sql_err(path);
    let mut st = conn
        .prepare(
            "SELECT plan_toml, plan_hash, roost_version, git_commit, master_seed, total_runs, created_at, command FROM sweep WHERE id = 1",
        )
        .map_err(&e)?;
    let mut raw = st.query([]).map_err(&e)?;
    let r = raw
        .next()
        .map_err(&e)?
        .ok_or_else(|| corrupt(path, "the sweep table is empty".into()))?;
    let c = Cols {
        row: r,
        names: SWEEP_COLUMNS,
    };
    (|| {
        Ok::<_, String>(SweepInfo {
            plan_toml: c.text(0)?,
            plan_hash: c.text(1)?,
            roost_version: c.text(2)?,
            git_commit: c.text_opt(3)?,
            master_seed: c.int(4, i64::MIN, i64::MAX)? as u64,
            total_runs: c.int(5, 0, MAX_TOTAL_RUNS)? as u64,
            created_at: c.text(6)?,
            command: c.text(7)?,
        })
    })()
    .map_err(|m| corrupt(path, format!("sweep table: {m}")))
}

/// The `sweep` row of the store at `path`.
pub fn read_sweep_info(path: &Path) -> Result<SweepInfo, StoreError> {
    let conn = open_read(path)?;
    query_sweep(&conn, path)
}

fn corrupt(path: &Path, message: String) -> StoreError {
    StoreError::Corrupt {
        path: path.display().to_string(),
        message,
    }
}

/// The runs of an open store, ordered by run id; `extra_sql` (a `WHERE`
/// clause of this crate's, never user input) narrows them. Every value is
/// checked (see [`run_row`]): a row outside the schema's domain is
/// [`StoreError::Corrupt`], naming the table, the run and the column. A
/// version-1 store's runs get their kinds and winner derived.
fn query_runs(conn: &Connection, path: &Path, extra_sql: &str) -> Result<Vec<RunRow>, StoreError> {
    let e = sql_err(path);
    // By name, so that any column order reads, and a column the store
    // lacks (a version-1 name, a metric added since) is found or NULL.
    let have = runs_columns_of(conn, path)?;
    let read: Vec<&record::Column> = record::RUN_COLUMNS
        .iter()
        .filter(|c| !matches!(c.source, record::Source::Store))
        .collect();
    let mut names = Vec::with_capacity(read.len());
    let mut select = Vec::with_capacity(read.len());
    for c in &read {
        let found = [Some(c.name), c.v1_name]
            .into_iter()
            .flatten()
            .find(|n| have.iter().any(|h| h == n));
        match found {
            Some(n) => {
                select.push(n.to_string());
                names.push(n);
            }
            None if c.nullable => {
                select.push("NULL".into());
                names.push(c.name);
            }
            None => {
                return Err(corrupt(
                    path,
                    format!(
                        "runs table: no column {}: not a table this roost wrote",
                        c.name
                    ),
                ))
            }
        }
    }
    let mut st = conn
        .prepare(&format!(
            "SELECT {} FROM runs {extra_sql} ORDER BY run_id",
            select.join(", ")
        ))
        .map_err(&e)?;
    let mut raw = st.query([]).map_err(&e)?;
    let mut rows = Vec::new();
    while let Some(r) = raw.next().map_err(&e)? {
        let row =
            run_row(r, &read, &names).map_err(|m| corrupt(path, format!("runs table, {m}")))?;
        rows.push(row);
    }
    Ok(rows)
}

/// What a column must hold, for messages.
fn type_name(v: ValueRef<'_>) -> &'static str {
    match v {
        ValueRef::Null => "NULL",
        ValueRef::Integer(_) => "an integer",
        ValueRef::Real(_) => "a real",
        ValueRef::Text(_) => "text",
        ValueRef::Blob(_) => "a blob",
    }
}

/// Reads the columns of one row by index, each checked, with messages that
/// name the column (`column ticks = -1: expected an integer ≥ 1`).
struct Cols<'a, 'r> {
    row: &'a rusqlite::Row<'r>,
    names: &'static [&'static str],
}

impl Cols<'_, '_> {
    fn raw(&self, i: usize) -> Result<ValueRef<'_>, String> {
        self.row
            .get_ref(i)
            .map_err(|x| format!("column {}: {x}", self.names[i]))
    }

    fn bad(&self, i: usize, value: impl std::fmt::Display, expected: &str) -> String {
        format!("column {} = {value}: expected {expected}", self.names[i])
    }

    fn int_opt(&self, i: usize, lo: i64, hi: i64) -> Result<Option<i64>, String> {
        let expected = || match (lo, hi) {
            (lo, i64::MAX) => format!("an integer ≥ {lo}"),
            (lo, hi) => format!("an integer in {lo}..={hi}"),
        };
        match self.raw(i)? {
            ValueRef::Null => Ok(None),
            ValueRef::Integer(v) if (lo..=hi).contains(&v) => Ok(Some(v)),
            ValueRef::Integer(v) => Err(self.bad(i, v, &expected())),
            other => Err(self.bad(i, type_name(other), &expected())),
        }
    }

    fn int(&self, i: usize, lo: i64, hi: i64) -> Result<i64, String> {
        self.int_opt(i, lo, hi)?
            .ok_or_else(|| self.bad(i, "NULL", &format!("an integer in {lo}..={hi}")))
    }

    /// A real in [lo, hi] (an integer is read as a real, as SQLite may
    /// store whole reals).
    fn real(&self, i: usize, lo: f64, hi: f64) -> Result<f64, String> {
        let expected = if hi.is_finite() {
            format!("a number in [{lo}, {hi}]")
        } else {
            format!("a finite number ≥ {lo}")
        };
        let v = match self.raw(i)? {
            ValueRef::Real(v) => v,
            ValueRef::Integer(v) => v as f64,
            other => return Err(self.bad(i, type_name(other), &expected)),
        };
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(self.bad(i, v, &expected))
        }
    }

    fn text_opt(&self, i: usize) -> Result<Option<String>, String> {
        match self.raw(i)? {
            ValueRef::Null => Ok(None),
            ValueRef::Text(t) => std::str::from_utf8(t)
                .map(|t| Some(t.to_string()))
                .map_err(|_| self.bad(i, "text", "UTF-8 text")),
            other => Err(self.bad(i, type_name(other), "text")),
        }
    }

    fn text(&self, i: usize) -> Result<String, String> {
        self.text_opt(i)?.ok_or_else(|| self.bad(i, "NULL", "text"))
    }
}

/// One `runs` row: every column checked against its domain in the record
/// ([`record::RUN_COLUMNS`]), then across columns: informed_count ≤
/// robots, first_tick_over_90 ≤ ticks, final_counts and site_kinds of the
/// same length with counts summing to at most robots; every site's kind and
/// the winner among the kinds of kinds_json, each kind's largest aggregate
/// at most robots and its Phi in [0, 1]. A version-1 row's kinds and winner
/// are derived from its final counts.
fn run_row(
    r: &rusqlite::Row<'_>,
    columns: &[&record::Column],
    names: &[&str],
) -> Result<RunRow, String> {
    let mut row = RunRow {
        run_id: 0,
        cell: String::new(),
        arena: None,
        robots: 0,
        informed: 0.0,
        informed_count: 0,
        profile: String::new(),
        replicate: 0,
        seed: 0,
        ticks: 0,
        sample_every: 0,
        params: serde_json::Value::Null,
        phi_b: 0.0,
        phi_w: 0.0,
        first_tick_over_90: None,
        final_counts: Vec::new(),
        site_kinds: Vec::new(),
        kinds: Vec::new(),
        winner: None,
        wall_seconds: 0.0,
        metrics: Vec::new(),
    };
    let mut run_id: Option<u64> = None;
    for (k, c) in columns.iter().enumerate() {
        let at = |m: String| match run_id {
            Some(id) => format!("run {id}: {m}"),
            None => format!("a row: {m}"),
        };
        let raw = r
            .get_ref(k)
            .map_err(|x| at(format!("column {}: {x}", c.name)))?;
        let v = datum(raw, names[k], c.domain).map_err(at)?;
        let v = record::check(c, v).map_err(|m| at(m.replacen(c.name, names[k], 1)))?;
        record::set(c, &mut row, v).map_err(|m| at(m.replacen(c.name, names[k], 1)))?;
        if c.name == "run_id" {
            run_id = Some(row.run_id);
        }
    }
    let at = |m: String| format!("run {}: {m}", row.run_id);
    let robots = u64::from(row.robots);
    if u64::from(row.informed_count) > robots {
        return Err(at(format!(
            "column informed_count = {}: expected an integer in 0..={robots}",
            row.informed_count
        )));
    }
    if let Some(t) = row.first_tick_over_90.filter(|&t| t > row.ticks) {
        return Err(at(format!(
            "column first_tick_over_90 = {t}: expected an integer in 1..={}",
            row.ticks
        )));
    }
    let site_name = names[columns
        .iter()
        .position(|c| c.name == "site_kinds")
        .unwrap_or(0)];
    if row.final_counts.len() != row.site_kinds.len() {
        return Err(at(format!(
            "column final_counts has {} sites and {site_name} {}: expected the same number",
            row.final_counts.len(),
            row.site_kinds.len()
        )));
    }
    let sum: u64 = row.final_counts.iter().map(|&n| u64::from(n)).sum();
    if sum > robots {
        return Err(at(format!(
            "column final_counts sums to {sum}: expected at most robots ({robots})"
        )));
    }
    if row.kinds.is_empty() {
        // Version 1, or a version-1 run merged in before its backfill.
        let (kinds, winner) = default_kind_stats(&row.final_counts, &row.site_kinds, row.robots);
        row.kinds = kinds;
        row.winner = winner;
    }
    for k in &row.kinds {
        if u64::from(k.largest) > robots || !(0.0..=1.0).contains(&k.phi) {
            return Err(at(format!(
                "column kinds_json: kind {} has largest = {} and phi = {}: expected at most robots ({robots}) and a number in [0, 1]",
                k.name, k.largest, k.phi
            )));
        }
    }
    let known = |name: &str| row.kinds.iter().any(|k| k.name == name);
    if let Some(s) = row.site_kinds.iter().find(|s| !known(s)) {
        return Err(at(format!(
            "column {site_name}: kind {s:?}: expected one of the kinds of kinds_json"
        )));
    }
    if let Some(w) = row.winner.as_deref().filter(|w| !known(w)) {
        return Err(at(format!(
            "column winner = {w:?}: expected one of the kinds of kinds_json"
        )));
    }
    Ok(row)
}

/// A cell of the store's plan as the `cells` table keeps it.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredCell {
    /// The cell key (`arena=I;robots=20;informed=0.1`).
    pub cell: String,
    /// Its index in the plan.
    pub index: u64,
    /// "I".."III", or `None` for a custom arena.
    pub arena: Option<String>,
    /// N.
    pub robots: u32,
    /// rho_I.
    pub informed: f64,
    /// The profile its parameters start from.
    pub profile: String,
    /// Runs the plan asks for.
    pub replicates: u32,
    /// The fully resolved scenario, as a scenario file.
    pub scenario_toml: String,
}

const CELL_COLUMNS: &[&str] = &[
    "cell",
    "cell_index",
    "arena",
    "robots",
    "informed",
    "profile",
    "replicates",
    "scenario_toml",
];

/// Every cell of the store at `path`, in plan order, each checked: index
/// ≥ 0, 1 ≤ robots ≤ the simulator's bound, informed in [0, 1],
/// replicates ≥ 0.
pub fn read_cells(path: &Path) -> Result<Vec<StoredCell>, StoreError> {
    let conn = open_read(path)?;
    let e = sql_err(path);
    let mut stmt = conn
        .prepare(
            "SELECT cell, cell_index, arena, robots, informed, profile, replicates, scenario_toml \
             FROM cells ORDER BY cell_index",
        )
        .map_err(&e)?;
    let mut raw = stmt.query([]).map_err(&e)?;
    let mut cells = Vec::new();
    while let Some(r) = raw.next().map_err(&e)? {
        let c = Cols {
            row: r,
            names: CELL_COLUMNS,
        };
        let cell = (|| {
            let key = c.text(0).map_err(|m| format!("a row: {m}"))?;
            let at = |m: String| format!("cell {key}: {m}");
            Ok::<_, String>(StoredCell {
                index: c.int(1, 0, i64::MAX).map_err(at)? as u64,
                arena: c.text_opt(2).map_err(at)?,
                robots: c
                    .int(3, 1, roost_core::scenario::MAX_ROBOTS as i64)
                    .map_err(at)? as u32,
                informed: c.real(4, 0.0, 1.0).map_err(at)?,
                profile: c.text(5).map_err(at)?,
                replicates: c.int(6, 0, i64::from(u32::MAX)).map_err(at)? as u32,
                scenario_toml: c.text(7).map_err(at)?,
                cell: key,
            })
        })()
        .map_err(|m| corrupt(path, format!("cells table, {m}")))?;
        cells.push(cell);
    }
    Ok(cells)
}

/// Every finished run in the store at `path`, ordered by run id.
pub fn read_runs(path: &Path) -> Result<Vec<RunRow>, StoreError> {
    let conn = open_read(path)?;
    query_runs(&conn, path, "")
}

/// Samples a series without sites may claim (its blob is empty, so its
/// length bounds nothing): 10^7 ticks, 80 MB.
const MAX_SAMPLES_WITHOUT_SITES: u64 = 10_000_000;

/// Most sites a stored series may have.
const MAX_SITES: i64 = 1 << 20;

/// Number of sampled ticks of a run of `ticks` ticks sampled every `k`
/// (`k` ≥ 1), without listing them.
pub fn sample_count(ticks: u64, k: u64) -> u64 {
    ticks / k + u64::from(ticks % k != 0)
}

const SERIES_COLUMNS: &[&str] = &[
    "ticks",
    "sample_every",
    "sites",
    "samples",
    "count_bytes",
    "counts",
];

/// The sampled series of one run of an open store. Its sizes are checked
/// against the run and the blob before anything is allocated for them.
fn query_series(conn: &Connection, path: &Path, run_id: u64) -> Result<Series, StoreError> {
    let e = sql_err(path);
    let mut st = conn
        .prepare_cached(
            "SELECT r.ticks, r.sample_every, s.sites, s.samples, s.count_bytes, s.counts FROM series s JOIN runs r USING (run_id) WHERE run_id = ?1",
        )
        .map_err(&e)?;
    let mut raw = st.query([run_id as i64]).map_err(&e)?;
    let r = raw
        .next()
        .map_err(&e)?
        .ok_or_else(|| corrupt(path, format!("no series for run {run_id}")))?;
    let bad = |m: String| corrupt(path, format!("series table, run {run_id}: {m}"));
    let c = Cols {
        row: r,
        names: SERIES_COLUMNS,
    };
    let ticks = c.int(0, 1, i64::MAX).map_err(&bad)? as u64;
    let k = c.int(1, 1, i64::MAX).map_err(&bad)? as u64;
    let sites = c.int(2, 0, MAX_SITES).map_err(&bad)? as usize;
    let samples = c.int(3, 0, i64::MAX).map_err(&bad)? as u64;
    let width = c.int(4, 2, 4).map_err(&bad)?;
    if width == 3 {
        return Err(bad(c.bad(4, 3, "2 or 4")));
    }
    let blob = match c.raw(5).map_err(&bad)? {
        ValueRef::Blob(b) => b,
        other => return Err(bad(c.bad(5, type_name(other), "a blob"))),
    };
    let expected = sample_count(ticks, k);
    if samples != expected {
        return Err(bad(format!(
            "column samples = {samples}: expected {expected} for {ticks} ticks sampled every {k}"
        )));
    }
    let bytes = (samples as u128) * (sites as u128) * (width as u128);
    if bytes != blob.len() as u128 {
        return Err(bad(format!(
            "series has {samples} samples of {sites} sites in {} bytes",
            blob.len()
        )));
    }
    if sites == 0 && samples > MAX_SAMPLES_WITHOUT_SITES {
        return Err(bad(format!(
            "column samples = {samples}: expected at most {MAX_SAMPLES_WITHOUT_SITES} for a series without sites"
        )));
    }
    // Bounded now: samples ≤ blob length / 2, or the bound above.
    let counts = if width == 2 {
        blob.chunks_exact(2)
            .map(|c| u32::from(u16::from_le_bytes([c[0], c[1]])))
            .collect()
    } else {
        blob.chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    };
    Ok(Series {
        sites,
        ticks: sample_ticks(ticks, k),
        counts,
    })
}

/// The sampled series of the runs `run_ids` (in that order).
pub fn read_series(path: &Path, run_ids: &[u64]) -> Result<Vec<(u64, Series)>, StoreError> {
    let conn = open_read(path)?;
    run_ids
        .iter()
        .map(|&id| query_series(&conn, path, id).map(|s| (id, s)))
        .collect()
}

/// The current time, UTC, RFC 3339 to the second.
pub fn now_rfc3339() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil-from-days (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// SQLite failures and I/O on an existing store are run-time failures;
/// a store that cannot be used as given (missing, another plan's, not a
/// store, corrupt, locked by another writer) is bad input.
impl roost_core::Classify for StoreError {
    fn class(&self) -> roost_core::ErrorClass {
        use roost_core::ErrorClass;
        match self {
            StoreError::Sqlite { .. } | StoreError::Io { .. } => ErrorClass::Runtime,
            StoreError::CreateDir { cause, .. } => roost_core::Classify::class(cause),
            _ => ErrorClass::Input,
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            StoreError::CreateDir { cause, .. }
            | StoreError::Io { cause, .. }
            | StoreError::Unusable { cause, .. } => Some(cause),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_ticks_follow_the_core() {
        assert_eq!(sample_ticks(300, 100), [100, 200, 300]);
        assert_eq!(sample_ticks(250, 100), [100, 200, 250]);
    }

    /// A copy of the committed version-1 store (the report's fixture,
    /// written before sites had kinds).
    fn v1_store(test: &str) -> std::path::PathBuf {
        let src =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../roost-report/tests/data/small.sqlite");
        let dir = std::env::temp_dir().join(format!("roost-store-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let dst = dir.join("v1.sqlite");
        std::fs::copy(src, &dst).unwrap();
        dst
    }

    fn user_version(path: &Path) -> i64 {
        Connection::open(path)
            .unwrap()
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .unwrap()
    }

    #[test]
    fn a_version_1_store_reads_with_its_kinds_derived_and_upgrades_when_opened_to_write() {
        let path = v1_store("v1");
        assert_eq!(user_version(&path), 1);
        let rows = read_runs(&path).unwrap();
        assert_eq!(rows.len(), 10);
        // Read as it is: no upgrade by a reader.
        assert_eq!(user_version(&path), 1);
        for r in &rows {
            assert!(r.site_kinds.iter().all(|k| k == "black" || k == "white"));
            let names: Vec<&str> = r.kinds.iter().map(|k| k.name.as_str()).collect();
            assert_eq!(names, ["black", "white"]);
            assert_eq!(r.kinds[0].phi, r.phi_b, "run {}", r.run_id);
            assert_eq!(r.kinds[1].phi, r.phi_w, "run {}", r.run_id);
            let over = |phi: f64| (phi * f64::from(r.robots)).round() > 0.9 * f64::from(r.robots);
            let want = if over(r.phi_b) {
                Some("black")
            } else if over(r.phi_w) {
                Some("white")
            } else {
                None
            };
            assert_eq!(r.winner.as_deref(), want, "run {}", r.run_id);
        }
        // 19 of 20 on black wins; 18 of 20 (exactly 90 %) does not.
        assert_eq!(rows[0].winner.as_deref(), Some("black"));
        assert_eq!(rows[3].winner, None);
        // Opening it to write upgrades it in place; the runs read the same.
        let store = Store::open_existing(&path).unwrap();
        drop(store);
        assert_eq!(user_version(&path), SCHEMA_VERSION);
        assert_eq!(read_runs(&path).unwrap(), rows);
        let consensus: Vec<Option<String>> = Connection::open(&path)
            .unwrap()
            .prepare("SELECT consensus FROM results ORDER BY run_id")
            .unwrap()
            .query_map([], |r| r.get(0))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        let winners: Vec<Option<String>> = rows.iter().map(|r| r.winner.clone()).collect();
        assert_eq!(consensus, winners);
        std::fs::remove_dir_all(path.parent().unwrap()).ok();
        // A version-1 store's values are validated too, by its own names.
        for (sql, needle) in [
            (
                "UPDATE runs SET site_colours = '[\"grey\", \"white\"]' WHERE run_id = 1",
                "runs table, run 1: column site_colours:",
            ),
            (
                "UPDATE runs SET final_counts = '[1, 0, 0]' WHERE run_id = 1",
                "run 1: column final_counts has 3 sites and site_colours 2",
            ),
            (
                "UPDATE runs SET ticks = 0 WHERE run_id = 1",
                "run 1: column ticks = 0",
            ),
        ] {
            let bad = v1_store("v1-bad");
            Connection::open(&bad).unwrap().execute_batch(sql).unwrap();
            match read_runs(&bad) {
                Err(StoreError::Corrupt { message, .. }) => {
                    assert!(message.contains(needle), "{sql}: {message}")
                }
                other => panic!("{sql}: {other:?}"),
            }
            std::fs::remove_dir_all(bad.parent().unwrap()).ok();
        }
    }

    #[test]
    fn timestamp_shape() {
        let t = now_rfc3339();
        assert_eq!(t.len(), 20, "{t}");
        assert!(t.starts_with("20") && t.ends_with('Z'));
    }

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("roost-store-unit-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn info() -> SweepInfo {
        SweepInfo {
            plan_toml: "# test plan".into(),
            plan_hash: "h".into(),
            roost_version: "test".into(),
            git_commit: None,
            master_seed: 1,
            total_runs: 3,
            created_at: "2026-01-01T00:00:00Z".into(),
            command: "store unit test".into(),
        }
    }

    /// A store with one cell and runs 0..3 (run i: i robots on black,
    /// 250 ticks sampled every 100).
    fn small_store(path: &Path) {
        let params = serde_json::json!({});
        let cell = CellRow {
            cell: "base",
            index: 0,
            arena: Some("I"),
            robots: 20,
            informed: 0.0,
            informed_count: 0,
            profile: "paper",
            replicates: 3,
            params: &params,
            scenario_toml: "version = 1\n".into(),
        };
        let mut s = Store::open_or_create(path, &info(), &[cell]).unwrap();
        for i in 0..3u64 {
            let row = RunRow {
                run_id: i,
                cell: "base".into(),
                arena: Some("I".into()),
                robots: 20,
                informed: 0.0,
                informed_count: 0,
                profile: "paper".into(),
                replicate: i as u32,
                seed: 7 + i,
                ticks: 250,
                sample_every: 100,
                params: serde_json::json!({}),
                phi_b: i as f64 / 20.0,
                phi_w: 0.0,
                first_tick_over_90: None,
                final_counts: vec![i as u32, 0],
                site_kinds: vec!["black".into(), "white".into()],
                kinds: default_kind_stats(&[i as u32, 0], &["black".into(), "white".into()], 20).0,
                winner: None,
                wall_seconds: 0.5,
                metrics: Vec::new(),
            };
            let mut series = Series::new(2);
            for t in [100, 200, 250] {
                series.push(t, &[i as u32, 0]);
            }
            s.insert_run(&row, &format!("base;rep={i}"), &series)
                .unwrap();
        }
    }

    fn poke(path: &Path, sql: &str) {
        let c = Connection::open(path).unwrap();
        c.execute_batch("PRAGMA foreign_keys = OFF").unwrap();
        c.execute_batch(sql).unwrap();
    }

    #[test]
    fn every_out_of_domain_value_is_refused_naming_table_row_and_column() {
        let d = scratch("corrupt");
        let good = d.join("good.sqlite");
        small_store(&good);
        assert_eq!(read_runs(&good).unwrap().len(), 3);
        assert_eq!(read_series(&good, &[0, 1, 2]).unwrap().len(), 3);
        assert_eq!(read_cells(&good).unwrap().len(), 1);
        let runs = |p: &Path| read_runs(p).map(drop);
        let series = |p: &Path| read_series(p, &[1]).map(drop);
        let cells = |p: &Path| read_cells(p).map(drop);
        let sweep = |p: &Path| read_sweep_info(p).map(drop);
        type Read = fn(&Path) -> Result<(), StoreError>;
        let cases: &[(&str, Read, &str)] = &[
            (
                "UPDATE runs SET ticks = -1 WHERE run_id = 1",
                runs,
                "runs table, run 1: column ticks = -1: expected an integer ≥ 1",
            ),
            (
                "UPDATE runs SET ticks = 0 WHERE run_id = 1",
                runs,
                "column ticks = 0",
            ),
            (
                "UPDATE runs SET sample_every = 0 WHERE run_id = 2",
                runs,
                "run 2: column sample_every = 0: expected an integer ≥ 1",
            ),
            (
                "UPDATE runs SET run_id = -5 WHERE run_id = 0",
                runs,
                "runs table, a row: column run_id = -5: expected an integer ≥ 0",
            ),
            (
                "UPDATE runs SET robots = 0 WHERE run_id = 1",
                runs,
                "run 1: column robots = 0: expected an integer in 1..=50000000",
            ),
            (
                "UPDATE runs SET robots = 4294967296 WHERE run_id = 1",
                runs,
                "column robots = 4294967296",
            ),
            (
                "UPDATE runs SET informed = 1.5 WHERE run_id = 1",
                runs,
                "run 1: column informed = 1.5: expected a number in [0, 1]",
            ),
            (
                "UPDATE runs SET informed_count = 21 WHERE run_id = 1",
                runs,
                "column informed_count = 21: expected an integer in 0..=20",
            ),
            (
                "UPDATE runs SET replicate = -1 WHERE run_id = 1",
                runs,
                "column replicate = -1",
            ),
            (
                "UPDATE runs SET phi_b = 2 WHERE run_id = 1",
                runs,
                "column phi_b = 2: expected a number in [0, 1]",
            ),
            (
                "UPDATE runs SET phi_w = 'x' WHERE run_id = 1",
                runs,
                "column phi_w = text: expected a number in [0, 1]",
            ),
            (
                "UPDATE runs SET first_tick_over_90 = 251 WHERE run_id = 1",
                runs,
                "column first_tick_over_90 = 251: expected an integer in 1..=250",
            ),
            (
                "UPDATE runs SET final_counts = '[1, 0, 0]' WHERE run_id = 1",
                runs,
                "run 1: column final_counts has 3 sites and site_kinds 2",
            ),
            (
                "UPDATE runs SET final_counts = '[15, 6]' WHERE run_id = 1",
                runs,
                "column final_counts sums to 21: expected at most robots (20)",
            ),
            (
                "UPDATE runs SET final_counts = '[-1, 0]' WHERE run_id = 1",
                runs,
                "run 1: column final_counts:",
            ),
            (
                "UPDATE runs SET site_kinds = '[\"grey\", \"white\"]' WHERE run_id = 1",
                runs,
                "run 1: column site_kinds: kind \"grey\": expected one of the kinds of kinds_json",
            ),
            (
                "UPDATE runs SET site_kinds = '[1, 2]' WHERE run_id = 1",
                runs,
                "run 1: column site_kinds:",
            ),
            (
                "UPDATE runs SET winner = 'grey' WHERE run_id = 1",
                runs,
                "run 1: column winner = \"grey\": expected one of the kinds of kinds_json",
            ),
            (
                "UPDATE runs SET kinds_json = '[{\"name\": \"black\", \"reading\": 0, \"largest\": 21, \"phi\": 1.05}, {\"name\": \"white\", \"reading\": 1, \"largest\": 0, \"phi\": 0}]' WHERE run_id = 1",
                runs,
                "run 1: column kinds_json: kind black has largest = 21",
            ),
            (
                "UPDATE runs SET kinds_json = '{}' WHERE run_id = 1",
                runs,
                "run 1: column kinds_json:",
            ),
            (
                "UPDATE runs SET wall_seconds = -1 WHERE run_id = 1",
                runs,
                "column wall_seconds = -1",
            ),
            (
                "UPDATE runs SET cell = x'ff' WHERE run_id = 1",
                runs,
                "column cell = a blob: expected text",
            ),
            (
                "UPDATE runs SET profile = CAST(x'ff' AS TEXT) WHERE run_id = 1",
                runs,
                "column profile = text: expected UTF-8 text",
            ),
            (
                "UPDATE runs SET ticks = 9223372036854775807 WHERE run_id = 1",
                series,
                "series table, run 1: column samples = 3: expected 92233720368547759 for",
            ),
            (
                "UPDATE series SET samples = 1000000000000000000 WHERE run_id = 1",
                series,
                "column samples = 1000000000000000000: expected 3",
            ),
            (
                "UPDATE series SET sites = -1 WHERE run_id = 1",
                series,
                "column sites = -1",
            ),
            (
                "UPDATE series SET count_bytes = 3 WHERE run_id = 1",
                series,
                "column count_bytes = 3: expected 2 or 4",
            ),
            (
                "UPDATE series SET counts = x'00' WHERE run_id = 1",
                series,
                "series has 3 samples of 2 sites in 1 bytes",
            ),
            (
                "UPDATE series SET counts = 'text' WHERE run_id = 1",
                series,
                "column counts = text: expected a blob",
            ),
            (
                "UPDATE cells SET replicates = -5",
                cells,
                "cells table, cell base: column replicates = -5",
            ),
            (
                "UPDATE cells SET robots = 0",
                cells,
                "cell base: column robots = 0",
            ),
            (
                "UPDATE cells SET informed = -0.5",
                cells,
                "cell base: column informed = -0.5",
            ),
            (
                "UPDATE cells SET cell_index = -1",
                cells,
                "cell base: column cell_index = -1",
            ),
            (
                "UPDATE sweep SET total_runs = -1",
                sweep,
                "sweep table: column total_runs = -1: expected an integer in 0..=100000000",
            ),
            (
                "UPDATE sweep SET plan_hash = x'00'",
                sweep,
                "sweep table: column plan_hash = a blob: expected text",
            ),
        ];
        for (k, (sql, read, needle)) in cases.iter().enumerate() {
            let bad = d.join(format!("bad-{k}.sqlite"));
            std::fs::copy(&good, &bad).unwrap();
            poke(&bad, sql);
            match read(&bad) {
                Err(StoreError::Corrupt { message, .. }) => {
                    assert!(message.contains(needle), "{sql}: {message}")
                }
                other => panic!("{sql}: {other:?}"),
            }
        }
        // A sites-less series claiming 10^18 samples is refused without
        // listing them.
        let bad = d.join("no-sites.sqlite");
        std::fs::copy(&good, &bad).unwrap();
        poke(
            &bad,
            "UPDATE runs SET ticks = 1000000000000000000, sample_every = 1 WHERE run_id = 1;
             UPDATE series SET sites = 0, samples = 1000000000000000000, counts = x'' WHERE run_id = 1",
        );
        let e = read_series(&bad, &[1]).unwrap_err().to_string();
        assert!(
            e.contains("expected at most 10000000 for a series without sites"),
            "{e}"
        );
        // The merge's runs id list is checked too.
        let bad = d.join("ids.sqlite");
        std::fs::copy(&good, &bad).unwrap();
        poke(&bad, "UPDATE runs SET run_id = -3 WHERE run_id = 2");
        let e = crate::merge::merge(&d.join("m.sqlite"), &[bad])
            .unwrap_err()
            .to_string();
        assert!(e.contains("column run_id = -3"), "{e}");
    }

    #[test]
    fn the_writer_lock_refuses_a_second_writer_and_replaces_stale_locks() {
        let d = scratch("lock");
        let path = d.join("s.sqlite");
        small_store(&path);
        // Released when the writer is dropped.
        assert_eq!(lock::holder(&path).unwrap(), None);
        let first = Store::open_or_create(&path, &info(), &[]).unwrap();
        let (pid, since) = lock::holder(&path).unwrap().unwrap();
        assert_eq!(pid, std::process::id());
        let e = Store::open_or_create(&path, &info(), &[]).err().unwrap();
        assert!(matches!(e, StoreError::Locked { .. }), "{e}");
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!(
                "store {} is being written by process {pid} since {since}",
                path.display()
            )),
            "{msg}"
        );
        assert!(Store::open_existing(&path).is_err());
        drop(first);
        assert_eq!(lock::holder(&path).unwrap(), None);
        if !Path::new("/proc/self/stat").exists() {
            return; // stale locks cannot be recognised without /proc
        }
        // A lock of a process that no longer runs is replaced...
        let gone = std::process::Command::new("true").spawn().unwrap();
        let dead = gone.id();
        let mut gone = gone;
        gone.wait().unwrap();
        poke(
            &path,
            &format!(
                "INSERT INTO writer_lock VALUES (1, {dead}, '{}', 'x', 'then')",
                lock_host()
            ),
        );
        drop(Store::open_or_create(&path, &info(), &[]).unwrap());
        // ... and so is one whose PID now belongs to another process (here:
        // this one, started at another time).
        poke(
            &path,
            &format!(
                "INSERT INTO writer_lock VALUES (1, {}, '{}', 'other-boot:1', 'then')",
                std::process::id(),
                lock_host()
            ),
        );
        drop(Store::open_or_create(&path, &info(), &[]).unwrap());
        // A lock from another host cannot be checked: respected, with the
        // way to clear it.
        poke(
            &path,
            "INSERT INTO writer_lock VALUES (1, 1, 'elsewhere', NULL, 'then')",
        );
        let e = Store::open_or_create(&path, &info(), &[])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("process 1 on host elsewhere since then")
                && e.contains("DELETE FROM writer_lock"),
            "{e}"
        );
    }

    fn lock_host() -> String {
        std::fs::read_to_string("/proc/sys/kernel/hostname")
            .map(|h| h.trim().to_string())
            .unwrap_or_else(|_| "localhost".into())
    }

    #[test]
    fn empty_files_dangling_links_and_leftovers_are_named() {
        let d = scratch("paths");
        let empty = d.join("empty.sqlite");
        std::fs::write(&empty, b"").unwrap();
        for e in [
            Store::open_or_create(&empty, &info(), &[]).err().unwrap(),
            read_runs(&empty).unwrap_err(),
        ] {
            assert!(matches!(e, StoreError::Empty { .. }), "{e}");
            assert!(
                e.to_string().contains("empty.sqlite is an empty file"),
                "{e}"
            );
        }
        assert_eq!(std::fs::metadata(&empty).unwrap().len(), 0, "left alone");
        #[cfg(unix)]
        {
            let link = d.join("link.sqlite");
            std::os::unix::fs::symlink(d.join("nowhere/s.sqlite"), &link).unwrap();
            for e in [
                Store::open_or_create(&link, &info(), &[]).err().unwrap(),
                read_runs(&link).unwrap_err(),
            ] {
                let msg = e.to_string();
                assert!(
                    msg.contains("link.sqlite is a symbolic link to")
                        && msg.contains("nowhere/s.sqlite, which does not exist"),
                    "{msg}"
                );
            }
        }
        // Leftovers of a creation killed midway: removed if their process
        // is gone, kept if it runs (here: the test harness that started
        // this test).
        let path = d.join("s.sqlite");
        let gone = std::process::Command::new("true").spawn().unwrap();
        let dead = gone.id();
        let mut gone = gone;
        gone.wait().unwrap();
        let stale: Vec<PathBuf> = ["", "-wal", "-shm"]
            .iter()
            .map(|x| d.join(format!("s.sqlite.creating-{dead}{x}")))
            .collect();
        #[cfg(unix)]
        let live = d.join(format!(
            "s.sqlite.creating-{}",
            std::os::unix::process::parent_id()
        ));
        #[cfg(not(unix))]
        let live = d.join("s.sqlite.creating-x");
        let other = d.join("s.sqlite.creating-notes");
        for f in stale.iter().chain([&live, &other]) {
            std::fs::write(f, b"junk").unwrap();
        }
        small_store(&path);
        if Path::new("/proc/self").exists() {
            for f in &stale {
                assert!(!f.exists(), "{} left", f.display());
            }
        }
        assert!(live.exists() && other.exists());
    }
}
