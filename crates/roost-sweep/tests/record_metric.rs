//! Adding a per-run metric is one entry of the run record: the dummy
//! metric `test_double_ticks` (roost-store's feature `test-metric`, an entry
//! of `RUN_COLUMNS` and nothing else) reaches the store, the validated read,
//! the CSV and Parquet exports and the tidy table the Python package's
//! DataFrame is made of, and older stores without it still read and resume.
//!
//!     cargo test -p roost-sweep --features test-metric,parquet --test record_metric
#![cfg(all(feature = "test-metric", feature = "parquet"))]

use std::path::PathBuf;

use roost_input::plan::Plan;
use roost_store::record::{tidy_runs, Datum, TidyData};
use roost_sweep::export::{export, Format};
use roost_sweep::{run_sweep, SweepOptions};

const PLAN: &str = "version = 1\nreplicates = 2\n[base]\nrobots = 6\nticks = 300\nsample_every = 100\n[axes]\ninformed = [0.0, 0.5]\n";

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("roost-record-metric-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn metric(r: &roost_store::RunRow) -> &Datum {
    &r.metrics
        .iter()
        .find(|(n, _)| *n == "test_double_ticks")
        .expect("the metric is read")
        .1
}

#[test]
fn a_metric_entry_reaches_the_store_the_exports_and_the_tidy_table() {
    let d = scratch("reach");
    let plan = Plan::from_toml_str(PLAN).unwrap();
    let store = d.join("s.sqlite");
    run_sweep(&plan, &store, &SweepOptions::default()).unwrap();

    let rows = roost_store::read_runs(&store).unwrap();
    assert_eq!(rows.len(), 4);
    for r in &rows {
        assert_eq!(metric(r), &Datum::UInt(600), "run {}", r.run_id);
    }

    // The tidy table (CSV, Parquet, Python's DataFrame): just before the
    // timing column, typed as an integer.
    let table = tidy_runs(&rows);
    let names: Vec<&str> = table.iter().map(|c| c.name.as_str()).collect();
    let k = names
        .iter()
        .position(|n| *n == "test_double_ticks")
        .expect("in the tidy table");
    assert_eq!(names[k + 1], "wall_seconds");
    assert_eq!(table[k].data, TidyData::U64(vec![Some(600); 4]));

    let csv = d.join("runs.csv");
    export(&store, Format::Csv, &csv).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "test_double_ticks")
        .expect("a CSV column");
    for line in text.lines().skip(1) {
        assert_eq!(line.split(',').nth(col), Some("600"), "{line}");
    }

    let pq = d.join("runs.parquet");
    export(&store, Format::Parquet, &pq).unwrap();
    let file = std::fs::File::open(&pq).unwrap();
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap();
    let mut seen = 0;
    for batch in reader {
        let batch = batch.unwrap();
        let column = batch
            .column_by_name("test_double_ticks")
            .expect("a Parquet column");
        let values = column
            .as_any()
            .downcast_ref::<arrow_array::UInt64Array>()
            .expect("UInt64");
        assert!(values.iter().all(|v| v == Some(600)));
        seen += values.len();
    }
    assert_eq!(seen, 4);
}

#[test]
fn a_store_made_before_the_metric_reads_and_resumes() {
    let d = scratch("older");
    let plan = Plan::from_toml_str(PLAN).unwrap();
    let store = d.join("s.sqlite");
    let first = SweepOptions {
        shard: Some((0, 2)),
        ..SweepOptions::default()
    };
    run_sweep(&plan, &store, &first).unwrap();
    // As a store written before the metric existed.
    rusqlite::Connection::open(&store)
        .unwrap()
        .execute_batch("ALTER TABLE runs DROP COLUMN test_double_ticks")
        .unwrap();
    let rows = roost_store::read_runs(&store).unwrap();
    assert_eq!(rows.len(), 2);
    assert!(rows.iter().all(|r| metric(r) == &Datum::Null));
    // Resuming adds the column; old runs keep NULL, new runs have values.
    run_sweep(&plan, &store, &SweepOptions::default()).unwrap();
    let rows = roost_store::read_runs(&store).unwrap();
    let values: Vec<&Datum> = rows.iter().map(metric).collect();
    assert_eq!(
        values,
        [
            &Datum::Null,
            &Datum::UInt(600),
            &Datum::Null,
            &Datum::UInt(600)
        ]
    );
    let table = tidy_runs(&rows);
    let c = table
        .iter()
        .find(|c| c.name == "test_double_ticks")
        .unwrap();
    assert!(c.nullable);
}
