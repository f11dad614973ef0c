//! The single writer: creating a store atomically, opening one to resume or merge into (under its writer lock), and the insert of a finished run (one transaction per run).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Duration;

use roost_core::metrics::Series;
use rusqlite::{params, Connection, OpenFlags};

use crate::read::{query_sweep, Cols};
use crate::schema::{check_marks, upgrade, RESULTS_VIEW, SCHEMA};
use crate::{
    corrupt, lock, now_rfc3339, record, sql_err, RunRow, StoreError, SweepInfo, APPLICATION_ID,
    SCHEMA_VERSION,
};

/// The store as its single writer sees it. Opening an existing store for
/// writing takes its writer lock ([`crate::lock`]), released when this is dropped.
pub struct Store {
    pub(crate) conn: Connection,
    pub(crate) path: PathBuf,
    pub(crate) _lock: Option<lock::WriterLock>,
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

/// What is at a store path: nothing (a store is to be made), or a file to
/// open. An empty file or a symbolic link to nothing is refused with its
/// own message (creating a store over them would fail with "File exists").
pub(crate) fn probe(path: &Path) -> Result<bool, StoreError> {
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
        // A device or a FIFO is never opened: SQLite would block on a FIFO
        // or write to a device.
        Ok(m) if !m.is_file() => Err(StoreError::NotRegular {
            path: shown(),
            what: roost_io::special(&m).unwrap_or("not a regular file"),
        }),
        Ok(m) if m.is_file() && m.len() == 0 => Err(StoreError::Empty { path: shown() }),
        Ok(_) => Ok(false),
    }
}

/// Whether process `pid` exists on this machine; `None` where that cannot
/// be told (no `/proc`).
pub(crate) fn process_exists(pid: u32) -> Option<bool> {
    if !Path::new("/proc/self").exists() {
        return None;
    }
    Some(Path::new(&format!("/proc/{pid}")).exists())
}

/// Removes the `S.creating-PID` files (and their `-wal`, `-shm`,
/// `-journal`) that a process killed while creating store `S` left behind:
/// only those whose PID is no longer running.
pub(crate) fn remove_leftovers(path: &Path) {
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
pub(crate) fn sql_value(d: record::Datum) -> rusqlite::types::Value {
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

pub(crate) fn insert_sweep(conn: &Connection, info: &SweepInfo) -> rusqlite::Result<usize> {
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
pub(crate) fn encode_counts(series: &Series, robots: u32) -> (i64, Vec<u8>) {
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
