//! Reading a store: read-only connections (safe while a sweep writes), every value checked against its domain, with messages that name the table, the row and the column.

use std::path::{Path, PathBuf};
use std::time::Duration;

use roost_core::metrics::Series;
use rusqlite::types::ValueRef;
use rusqlite::{Connection, OpenFlags};

use crate::schema::{check_marks, runs_columns_of};
use crate::write::probe;
use crate::{
    corrupt, default_kind_stats, record, sample_count, sample_ticks, sql_err, RunRow, StoreError,
    SweepInfo, MAX_TOTAL_RUNS,
};

/// A value of column `name` read from SQLite as a record value; a blob or
/// text that is not UTF-8 is refused with the column's message.
pub(crate) fn datum(
    v: ValueRef<'_>,
    name: &str,
    domain: record::Domain,
) -> Result<record::Datum, String> {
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
pub(crate) fn open_read(path: &Path) -> Result<Connection, StoreError> {
    if probe(path)? {
        return Err(StoreError::Missing {
            path: path.display().to_string(),
        });
    }
    let open = |immutable: bool| -> Result<Connection, StoreError> {
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conn = if immutable {
            Connection::open_with_flags(immutable_uri(path), flags | OpenFlags::SQLITE_OPEN_URI)
        } else {
            Connection::open_with_flags(path, flags)
        }
        .map_err(sql_err(path))?;
        conn.busy_timeout(Duration::from_secs(30))
            .map_err(sql_err(path))?;
        check_marks(&conn, path)?;
        Ok(conn)
    };
    match open(false) {
        // A reader of a WAL store writes its `-shm` index beside it: in a
        // folder it may not write, read the file as it stands instead,
        // which is exact unless runs still sit in a `-wal` file.
        Err(StoreError::Sqlite { cause, .. }) if crate::schema::read_only_error(&cause) => {
            let mut wal = path.as_os_str().to_owned();
            wal.push("-wal");
            if std::fs::metadata(&wal).is_ok_and(|m| m.len() > 0) {
                return Err(StoreError::ReadOnly {
                    path: path.display().to_string(),
                });
            }
            open(true)
        }
        other => other,
    }
}

/// `file:` URI of `path` with `immutable=1`: SQLite reads it without
/// locks or a WAL index.
fn immutable_uri(path: &Path) -> String {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut uri = String::from("file:");
    for c in abs.to_string_lossy().chars() {
        match c {
            '%' | '?' | '#' => uri.push_str(&format!("%{:02X}", c as u32)),
            _ => uri.push(c),
        }
    }
    uri.push_str("?immutable=1");
    uri
}

pub(crate) const SWEEP_COLUMNS: &[&str] = &[
    "plan_toml",
    "plan_hash",
    "roost_version",
    "git_commit",
    "master_seed",
    "total_runs",
    "created_at",
    "command",
];

pub(crate) fn query_sweep(conn: &Connection, path: &Path) -> Result<SweepInfo, StoreError> {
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

/// The runs of an open store, ordered by run id; `extra_sql` (a `WHERE`
/// clause of this crate's, never user input) narrows them. Every value is
/// checked (see [`run_row`]): a row outside the schema's domain is
/// [`StoreError::Corrupt`], naming the table, the run and the column. A
/// version-1 store's runs get their kinds and winner derived.
pub(crate) fn query_runs(
    conn: &Connection,
    path: &Path,
    extra_sql: &str,
) -> Result<Vec<RunRow>, StoreError> {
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
pub(crate) fn type_name(v: ValueRef<'_>) -> &'static str {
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
pub(crate) struct Cols<'a, 'r> {
    pub(crate) row: &'a rusqlite::Row<'r>,
    pub(crate) names: &'static [&'static str],
}

impl Cols<'_, '_> {
    pub(crate) fn raw(&self, i: usize) -> Result<ValueRef<'_>, String> {
        self.row
            .get_ref(i)
            .map_err(|x| format!("column {}: {x}", self.names[i]))
    }

    pub(crate) fn bad(&self, i: usize, value: impl std::fmt::Display, expected: &str) -> String {
        format!("column {} = {value}: expected {expected}", self.names[i])
    }

    pub(crate) fn int_opt(&self, i: usize, lo: i64, hi: i64) -> Result<Option<i64>, String> {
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

    pub(crate) fn int(&self, i: usize, lo: i64, hi: i64) -> Result<i64, String> {
        self.int_opt(i, lo, hi)?
            .ok_or_else(|| self.bad(i, "NULL", &format!("an integer in {lo}..={hi}")))
    }

    /// A real in [lo, hi] (an integer is read as a real, as SQLite may
    /// store whole reals).
    pub(crate) fn real(&self, i: usize, lo: f64, hi: f64) -> Result<f64, String> {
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

    pub(crate) fn text_opt(&self, i: usize) -> Result<Option<String>, String> {
        match self.raw(i)? {
            ValueRef::Null => Ok(None),
            ValueRef::Text(t) => std::str::from_utf8(t)
                .map(|t| Some(t.to_string()))
                .map_err(|_| self.bad(i, "text", "UTF-8 text")),
            other => Err(self.bad(i, type_name(other), "text")),
        }
    }

    pub(crate) fn text(&self, i: usize) -> Result<String, String> {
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
pub(crate) fn run_row(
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
    /// The cell's axis values (JSON object, keyed by axis).
    pub params: serde_json::Value,
}

pub(crate) const CELL_COLUMNS: &[&str] = &[
    "cell",
    "cell_index",
    "arena",
    "robots",
    "informed",
    "profile",
    "replicates",
    "scenario_toml",
    "params_json",
];

/// Every cell of the store at `path`, in plan order, each checked: index
/// ≥ 0, 1 ≤ robots ≤ the simulator's bound, informed in [0, 1],
/// replicates ≥ 0, params_json a JSON value.
pub fn read_cells(path: &Path) -> Result<Vec<StoredCell>, StoreError> {
    let conn = open_read(path)?;
    let e = sql_err(path);
    let mut stmt = conn
        .prepare(
            "SELECT cell, cell_index, arena, robots, informed, profile, replicates, scenario_toml, \
             params_json FROM cells ORDER BY cell_index",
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
                params: serde_json::from_str(&c.text(8).map_err(at)?)
                    .map_err(|x| at(format!("column params_json: {x}")))?,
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
pub(crate) const MAX_SAMPLES_WITHOUT_SITES: u64 = 10_000_000;

/// Most sites a stored series may have.
pub(crate) const MAX_SITES: i64 = 1 << 20;

pub(crate) const SERIES_COLUMNS: &[&str] = &[
    "ticks",
    "sample_every",
    "sites",
    "samples",
    "count_bytes",
    "counts",
];

/// The sampled series of one run of an open store. Its sizes are checked
/// against the run and the blob before anything is allocated for them.
pub(crate) fn query_series(
    conn: &Connection,
    path: &Path,
    run_id: u64,
) -> Result<Series, StoreError> {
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
