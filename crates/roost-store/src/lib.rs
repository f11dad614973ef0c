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
//! The crate: `record` (the run record, one table of columns that drives
//! the runs table, inserts, checked reads and the tidy exports), `schema`
//! (tables, marks, upgrades), `write` ([`Store`], the single writer), `read`
//! ([`Reader`] and the checked reads), [`merge`] and [`lock`]; this file
//! holds the types they share.
//!
//! Durability: WAL journal with `synchronous = FULL`, one transaction per
//! finished run. FULL costs one fsync per run (runs take 0.1–2 s, so this
//! is far below 1 %) and means a committed run survives a power cut, not
//! only a process crash, as the resume guarantee promises. Readers open the
//! file read-only and see a consistent snapshot while a sweep writes.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

use std::path::Path;

pub mod lock;
pub mod merge;
mod read;
pub mod record;
mod schema;
mod write;

pub use read::{read_cells, read_runs, read_series, read_sweep_info, Reader, StoredCell};
pub use write::{CellRow, Store};

use roost_core::Colour;
use serde::{Deserialize, Serialize};

/// The schema version this build writes and the newest it reads.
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
    /// The store's folder cannot be written and runs wait in its `-wal`
    /// file: reading it exactly needs write access to the folder.
    #[error("store {path} is in a folder this process cannot write, and runs still sit in its -wal file: read it where the folder is writable (or copy the store, its -wal and -shm files elsewhere)")]
    ReadOnly {
        /// The store.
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
    /// The path is a device, a FIFO or a socket: never a store.
    #[error("store {path} is {what}, not a roost results store file: choose a file path")]
    NotRegular {
        /// The path.
        path: String,
        /// What it is.
        what: &'static str,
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

fn sql_err(path: &Path) -> impl Fn(rusqlite::Error) -> StoreError + '_ {
    move |cause| StoreError::Sqlite {
        path: path.display().to_string(),
        cause,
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

/// The most runs a store's plan may have (roost-input's bound on plans).
pub const MAX_TOTAL_RUNS: i64 = 100_000_000;

fn corrupt(path: &Path, message: String) -> StoreError {
    StoreError::Corrupt {
        path: path.display().to_string(),
        message,
    }
}

/// Number of sampled ticks of a run of `ticks` ticks sampled every `k`
/// (`k` ≥ 1), without listing them.
pub fn sample_count(ticks: u64, k: u64) -> u64 {
    ticks / k + u64::from(ticks % k != 0)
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
    use std::path::PathBuf;

    use roost_core::metrics::Series;
    use rusqlite::Connection;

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
