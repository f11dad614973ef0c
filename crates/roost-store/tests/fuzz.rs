//! Property tests ("fuzzing") of the store readers (`Reader`, `read_runs`,
//! `read_series`, `read_cells`, `read_sweep_info`) on files that are not
//! the stores they claim to be: arbitrary bytes, bytes after a valid SQLite
//! header, a real small store truncated or with flipped or overwritten
//! bytes, and a real store whose values were replaced (through SQL) by
//! hostile ones: negative, huge, of the wrong type, inconsistent. Every
//! read must give a value or an error: no panic, no hang (each case is
//! timed), and no allocation beyond a small multiple of the file (a
//! counting allocator measures the peak of each call; SQLite's own
//! allocations go through its C allocator and are bounded by its limits).
//!
//! By default each property runs a few hundred cases, so that the crate's
//! tests stay within seconds in the ci profile. The long mode runs as many
//! as asked through proptest's own variable, e.g.
//!
//! ```text
//! PROPTEST_CASES=100000 cargo test --profile ci -p roost-store --test fuzz
//! ```

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::Duration;

use proptest::prelude::*;
use proptest::sample::Index;
use roost_core::metrics::Series;
use roost_store::{
    read_cells, read_runs, read_series, read_sweep_info, CellRow, Reader, RunRow, Store, SweepInfo,
};
use roost_testkit::{config, measured, Counting};

// The counting allocator (roost-testkit) measures the peak bytes of each call.
#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// What reading a store file of `len` bytes may hold at once: the file a
/// few times over plus a fixed allowance.
fn allowance(len: usize) -> usize {
    (1 << 20) + 32 * len
}

/// No case may take this long (they take about a millisecond).
const CASE_TIME: Duration = Duration::from_secs(5);

// ---------- files ----------

fn dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("roost-store-fuzz-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

/// A fresh path for one case (with no -wal or -shm beside it).
fn case_path() -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    dir().join(format!("case-{}.sqlite", N.fetch_add(1, Ordering::Relaxed)))
}

fn remove(path: &Path) {
    for suffix in ["", "-wal", "-shm", "-journal"] {
        let mut f = path.as_os_str().to_owned();
        f.push(suffix);
        let _ = std::fs::remove_file(f);
    }
}

/// A real store: two cells, five runs with series, checkpointed into the
/// main file (its bytes are the whole store).
fn store_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let path = dir().join("real.sqlite");
        let info = SweepInfo {
            plan_toml: "version = 1\n".into(),
            plan_hash: "fuzz".into(),
            roost_version: "test".into(),
            git_commit: Some("abc".into()),
            master_seed: 3,
            total_runs: 6,
            created_at: "2026-01-01T00:00:00Z".into(),
            command: "fuzz".into(),
        };
        let params = serde_json::json!({"informed": 0.5});
        let cells: Vec<CellRow> = (0..2)
            .map(|i| CellRow {
                cell: if i == 0 {
                    "informed=0.0"
                } else {
                    "informed=0.5"
                },
                index: i,
                arena: Some("I"),
                robots: 20,
                informed: 0.5 * i as f64,
                informed_count: 10 * i as u32,
                profile: "paper",
                replicates: 3,
                params: &params,
                scenario_toml: "version = 1\n".into(),
            })
            .collect();
        let mut s = Store::open_or_create(&path, &info, &cells).unwrap();
        for id in 0..5u64 {
            let mut series = Series::new(2);
            for t in [100, 200, 250] {
                series.push(t, &[id as u32, 1]);
            }
            let row = RunRow {
                run_id: id,
                cell: "informed=0.5".into(),
                arena: Some("I".into()),
                robots: 20,
                informed: 0.5,
                informed_count: 10,
                profile: "paper".into(),
                replicate: id as u32,
                seed: u64::MAX - id,
                ticks: 250,
                sample_every: 100,
                params: params.clone(),
                phi_b: id as f64 / 20.0,
                phi_w: 0.05,
                first_tick_over_90: (id == 4).then_some(200),
                final_counts: vec![id as u32, 1],
                site_kinds: vec!["black".into(), "white".into()],
                kinds: roost_store::default_kind_stats(
                    &[id as u32, 1],
                    &["black".into(), "white".into()],
                    20,
                )
                .0,
                winner: None,
                wall_seconds: 0.25,
                metrics: Vec::new(),
            };
            s.insert_run(&row, &format!("informed=0.5;rep={id}"), &series)
                .unwrap();
        }
        drop(s);
        let bytes = std::fs::read(&path).unwrap();
        remove(&path);
        bytes
    })
}

/// Reads the store at `path` every way the readers offer, and checks what
/// a successful read promises.
fn read_all(path: &Path) {
    let _ = read_sweep_info(path);
    if let Ok(cells) = read_cells(path) {
        for c in cells {
            assert!(c.robots >= 1 && (0.0..=1.0).contains(&c.informed));
        }
    }
    if let Ok(rows) = read_runs(path) {
        for r in &rows {
            assert!(r.robots >= 1 && r.ticks >= 1 && r.sample_every >= 1);
            assert!((0.0..=1.0).contains(&r.phi_b) && (0.0..=1.0).contains(&r.phi_w));
            assert_eq!(r.final_counts.len(), r.site_kinds.len());
            for k in &r.kinds {
                assert!(k.largest <= r.robots && (0.0..=1.0).contains(&k.phi));
            }
            assert!(r
                .site_kinds
                .iter()
                .all(|s| r.kinds.iter().any(|k| &k.name == s)));
            let sum: u64 = r.final_counts.iter().map(|&c| u64::from(c)).sum();
            assert!(sum <= u64::from(r.robots));
        }
        let ids: Vec<u64> = rows.iter().map(|r| r.run_id).collect();
        if let Ok(series) = read_series(path, &ids) {
            for (_, s) in series {
                assert_eq!(s.counts.len(), s.len() * s.sites);
            }
        }
    }
    if let Ok(reader) = Reader::open(path) {
        let _ = reader.runs();
        for id in [0, 1, 4, 5, u64::MAX] {
            let _ = reader.series(id);
        }
    }
}

fn check_file(bytes: &[u8]) {
    let path = case_path();
    std::fs::write(&path, bytes).unwrap();
    let ((), peak, time) = measured(|| read_all(&path));
    remove(&path);
    assert!(
        peak <= allowance(bytes.len()),
        "{peak} bytes for a file of {} bytes",
        bytes.len()
    );
    assert!(time < CASE_TIME, "{time:?}");
}

/// Applies `sql` to a copy of the real store and reads it.
fn check_edited(sql: &str) {
    let path = case_path();
    std::fs::write(&path, store_bytes()).unwrap();
    {
        let c = rusqlite::Connection::open(&path).unwrap();
        c.execute_batch("PRAGMA foreign_keys = OFF").unwrap();
        // SQLite refuses some edits itself (NOT NULL, the integer primary
        // key): the store is then read as it was.
        let _ = c.execute_batch(sql);
    }
    let len = std::fs::metadata(&path).map_or(0, |m| m.len() as usize);
    let ((), peak, time) = measured(|| read_all(&path));
    remove(&path);
    assert!(
        peak <= allowance(len.max(store_bytes().len())),
        "{sql}: {peak} bytes"
    );
    assert!(time < CASE_TIME, "{sql}: {time:?}");
}

// ---------- generators ----------

/// One damage to a whole file.
#[derive(Clone, Debug)]
enum Damage {
    Truncate(Index),
    Flip(Index, u8),
    Overwrite(Index, Vec<u8>),
    /// A header field (offset, width) set to these bytes.
    Field(usize, Vec<u8>),
}

fn damage() -> impl Strategy<Value = Damage> {
    // Page size, reserved bytes, payload fractions, change counter, page
    // count, freelist, schema cookie and format, cache size, user version,
    // vacuum, encoding, application id.
    let field = prop::sample::select(vec![
        (16usize, 2usize),
        (20, 1),
        (21, 3),
        (24, 4),
        (28, 4),
        (32, 8),
        (40, 4),
        (44, 4),
        (48, 4),
        (56, 4),
        (60, 4),
        (64, 4),
        (68, 4),
    ]);
    prop_oneof![
        any::<Index>().prop_map(Damage::Truncate),
        (any::<Index>(), 1u8..=255).prop_map(|(i, x)| Damage::Flip(i, x)),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..32))
            .prop_map(|(i, v)| Damage::Overwrite(i, v)),
        field.prop_flat_map(|(at, width)| {
            prop_oneof![
                Just(vec![0u8; width]),
                Just(vec![0xffu8; width]),
                prop::collection::vec(any::<u8>(), width),
            ]
            .prop_map(move |v| Damage::Field(at, v))
        }),
    ]
}

fn apply(bytes: &mut Vec<u8>, d: &Damage) {
    if bytes.is_empty() {
        return;
    }
    match d {
        Damage::Truncate(i) => bytes.truncate(i.index(bytes.len())),
        Damage::Flip(i, x) => {
            let k = i.index(bytes.len());
            bytes[k] ^= x;
        }
        Damage::Overwrite(i, v) => {
            let k = i.index(bytes.len());
            for (j, b) in v.iter().enumerate() {
                if let Some(slot) = bytes.get_mut(k + j) {
                    *slot = *b;
                }
            }
        }
        Damage::Field(at, v) => {
            if bytes.len() >= at + v.len() {
                bytes[*at..at + v.len()].copy_from_slice(v);
            }
        }
    }
}

/// The columns the readers read, by table.
const COLUMNS: &[(&str, &[&str])] = &[
    (
        "runs",
        &[
            "run_id",
            "cell",
            "arena",
            "robots",
            "informed",
            "informed_count",
            "profile",
            "replicate",
            "seed",
            "ticks",
            "sample_every",
            "params_json",
            "phi_b",
            "phi_w",
            "first_tick_over_90",
            "final_counts",
            "site_kinds",
            "wall_seconds",
            "winner",
            "kinds_json",
        ],
    ),
    (
        "series",
        &["run_id", "sites", "samples", "count_bytes", "counts"],
    ),
    (
        "cells",
        &[
            "cell",
            "cell_index",
            "arena",
            "robots",
            "informed",
            "replicates",
            "scenario_toml",
        ],
    ),
    (
        "sweep",
        &["plan_hash", "master_seed", "total_runs", "git_commit"],
    ),
];

/// SQL literals of every type and range.
fn literal() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|v| v.to_string()),
        (-3i64..300).prop_map(|v| v.to_string()),
        any::<f64>()
            .prop_filter("finite", |v| v.is_finite())
            .prop_map(|v| format!("{v:e}")),
        prop::sample::select(vec![
            "NULL",
            "0",
            "-1",
            "1",
            "2",
            "3",
            "4",
            "9223372036854775807",
            "-9223372036854775808",
            "4294967296",
            "1e308",
            "-1e308",
            "1e999",
            "0.5",
            "1.5",
            "''",
            "'x'",
            "'[]'",
            "'[1,2]'",
            "'[4294967296, 0]'",
            "'[-1, 0]'",
            "'[\"black\"]'",
            "'[\"black\",\"white\",\"grey\"]'",
            "'{}'",
            "'{\"a\":[[[[[[1]]]]]]}'",
            "'not json'",
            "x''",
            "x'00'",
            "x'0000'",
            "x'ffffffffffff'",
            "zeroblob(1000)",
            "randomblob(12)",
            "char(0)",
        ])
        .prop_map(String::from),
    ]
}

/// One `UPDATE` of one column, in one row, every other row or all rows.
fn edit() -> impl Strategy<Value = String> {
    (
        0usize..COLUMNS.len(),
        any::<Index>(),
        literal(),
        prop::sample::select(vec!["", " WHERE rowid = 1", " WHERE rowid % 2 = 0"]),
    )
        .prop_map(|(t, c, v, w)| {
            let (table, cols) = COLUMNS[t];
            let col = cols[c.index(cols.len())];
            format!("UPDATE {table} SET {col} = {v}{w};")
        })
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn stores_from_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..8192)) {
        check_file(&bytes);
    }

    #[test]
    fn arbitrary_pages_after_a_valid_header(rest in prop::collection::vec(any::<u8>(), 0..8192)) {
        let mut bytes = store_bytes()[..100].to_vec();
        bytes.extend_from_slice(&rest);
        check_file(&bytes);
    }

    #[test]
    fn damaged_stores(damages in prop::collection::vec(damage(), 1..5)) {
        let mut bytes = store_bytes().to_vec();
        for d in &damages {
            apply(&mut bytes, d);
        }
        check_file(&bytes);
    }

    #[test]
    fn stores_with_hostile_values(edits in prop::collection::vec(edit(), 1..4)) {
        check_edited(&edits.concat());
    }
}

// ---------- deterministic cases ----------

#[test]
fn the_real_store_reads_back() {
    let path = case_path();
    std::fs::write(&path, store_bytes()).unwrap();
    assert_eq!(read_runs(&path).unwrap().len(), 5);
    assert_eq!(read_cells(&path).unwrap().len(), 2);
    assert_eq!(read_series(&path, &[0, 4]).unwrap()[1].1.len(), 3);
    remove(&path);
}

#[test]
fn claimed_sizes_are_refused_before_allocating() {
    for sql in [
        "UPDATE runs SET ticks = 9223372036854775807, sample_every = 1",
        "UPDATE runs SET ticks = 1000000000000000000, sample_every = 1; \
         UPDATE series SET samples = 1000000000000000000, sites = 0, counts = x''",
        "UPDATE series SET sites = 9223372036854775807",
        "UPDATE series SET samples = -1",
        "UPDATE runs SET final_counts = '[' || replace(hex(zeroblob(100000)), '00', '1,') || '1]'",
    ] {
        let path = case_path();
        std::fs::write(&path, store_bytes()).unwrap();
        rusqlite::Connection::open(&path)
            .unwrap()
            .execute_batch(sql)
            .unwrap();
        let len = std::fs::metadata(&path).unwrap().len() as usize;
        let (r, peak, _) = measured(|| {
            read_runs(&path).and_then(|rows| {
                let ids: Vec<u64> = rows.iter().map(|r| r.run_id).collect();
                read_series(&path, &ids)
            })
        });
        assert!(r.is_err(), "{sql}");
        assert!(peak <= allowance(len), "{sql}: {peak} bytes");
        remove(&path);
    }
}
