//! What protects a results store: `roost export` never overwrites its input
//! or any SQLite file and replaces outputs whole; one writer at a time
//! (two real sweeps, a merge into a store being swept, a stale lock after
//! `kill -9`); corrupt rows are refused with exit 2 naming table, run and
//! column; empty files, dangling links and leftovers of a killed creation.

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

use crate::{roost, start_slow_sweep, Reads};
use roost_store::read_runs;

fn tmp(name: &str) -> PathBuf {
    crate::scratch("store", name)
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn fails_with(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "expected exit 2; stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
}

/// A plan of 2 arenas × 2 rho × `reps` runs of 20 robots, 2,000 ticks.
fn plan(dir: &Path, reps: u32) -> PathBuf {
    let path = dir.join("plan.toml");
    std::fs::write(
        &path,
        format!(
            "version = 1\nname = \"store-test\"\nmaster_seed = 5\nreplicates = {reps}\n\
             [base]\nrobots = 20\nticks = 2000\nsample_every = 100\n\
             [axes]\narena = [\"I\", \"III\"]\ninformed = [0.0, 0.5]\n"
        ),
    )
    .unwrap();
    path
}

/// A finished store of `plan(dir, 1)` at `store`.
fn store_at(dir: &Path, store: &Path) {
    let plan = plan(dir, 1);
    ok(&roost(&[
        "sweep",
        "--plan",
        p(&plan),
        "--store",
        p(store),
        "--quiet",
    ]));
}

fn export(store: &Path, format: &str, out: &Path) -> Output {
    roost(&[
        "export",
        "--store",
        p(store),
        "--format",
        format,
        "--out",
        p(out),
    ])
}

#[test]
fn export_never_writes_over_its_store_or_another_database() {
    let d = tmp("export");
    let store = d.join("s.sqlite");
    store_at(&d, &store);
    let before = std::fs::read(&store).unwrap();
    let intact = |what: &str| {
        assert_eq!(
            std::fs::read(&store).unwrap(),
            before,
            "{what}: store changed"
        );
        assert_eq!(read_runs(&store).unwrap().len(), 4, "{what}");
    };
    for format in ["csv", "parquet"] {
        // The store itself, as --out.
        fails_with(
            &export(&store, format, &store),
            &["refusing to write", "s.sqlite", "the store being exported"],
        );
        intact("--out = store");
        // Through a symbolic link, and through a relative path to it.
        #[cfg(unix)]
        {
            let link = d.join(format!("link-{format}.csv"));
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink(&store, &link).unwrap();
            fails_with(
                &export(&store, format, &link),
                &[
                    "refusing to write",
                    "resolves to",
                    "the store being exported",
                ],
            );
            intact("--out = a link to the store");
            // The derived series name as a link to the store: nothing at
            // all is written, not even the runs table.
            let series = d.join(format!("x-{format}.series.csv"));
            let _ = std::fs::remove_file(&series);
            std::os::unix::fs::symlink(&store, &series).unwrap();
            let out = d.join(format!("x-{format}.csv"));
            fails_with(
                &export(&store, format, &out),
                &[
                    "refusing to write",
                    "x-",
                    ".series.csv",
                    "the store being exported",
                ],
            );
            assert!(
                !out.exists(),
                "the runs table was written before the refusal"
            );
            intact("series name = a link to the store");
        }
        fails_with(
            &export(&store, format, &d.join(".").join("s.sqlite")),
            &["the store being exported"],
        );
        intact("--out = ./store");
    }
    // A store whose own name is the derived series name of --out.
    let derived = d.join("runs.series.csv");
    std::fs::copy(&store, &derived).unwrap();
    fails_with(
        &export(&derived, "csv", &d.join("runs.csv")),
        &["runs.series.csv", "the store being exported"],
    );
    assert!(!d.join("runs.csv").exists());
    // Its WAL file, and any other SQLite file.
    let mut wal = store.clone().into_os_string();
    wal.push("-wal");
    fails_with(
        &export(&store, "csv", Path::new(&wal)),
        &["-wal file of the database"],
    );
    let other = d.join("other.sqlite");
    std::fs::copy(&store, &other).unwrap();
    let other_before = std::fs::read(&other).unwrap();
    fails_with(
        &export(&store, "csv", &other),
        &["other.sqlite", "an SQLite database"],
    );
    assert_eq!(std::fs::read(&other).unwrap(), other_before);
    // A folder as an output.
    std::fs::create_dir_all(d.join("dir.series.csv")).unwrap();
    fails_with(
        &export(&store, "csv", &d.join("dir.csv")),
        &["dir.series.csv", "a folder"],
    );
    assert!(!d.join("dir.csv").exists());
    // Nothing temporary is left behind.
    let left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("roost-tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn export_replaces_an_existing_output_whole_by_a_rename() {
    let d = tmp("atomic");
    let store = d.join("s.sqlite");
    store_at(&d, &store);
    let out = d.join("runs.csv");
    std::fs::write(&out, "old runs\n").unwrap();
    // A second name for the old file: truncating and rewriting `out`
    // would change it too; a rename leaves it as it was.
    let old = d.join("old.csv");
    std::fs::hard_link(&out, &old).unwrap();
    ok(&export(&store, "csv", &out));
    assert_eq!(std::fs::read_to_string(&old).unwrap(), "old runs\n");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("run_id,"), "{text}");
    assert_eq!(text.lines().count(), 5);
    // A link to an output: the file it points to is replaced, the link
    // stays.
    #[cfg(unix)]
    {
        let real = d.join("real.csv");
        std::fs::write(&real, "old\n").unwrap();
        let link = d.join("link.csv");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        ok(&export(&store, "csv", &link));
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(std::fs::read_to_string(&real)
            .unwrap()
            .starts_with("run_id,"));
    }
}

#[test]
fn one_writer_at_a_time_and_a_killed_writer_does_not_block_resume() {
    let d = tmp("lock");
    let plan = plan(&d, 4);
    let store = d.join("s.sqlite");
    let mut first = start_slow_sweep(&plan, &store, 1, ("1", "300"), Reads::Tolerant);
    let pid = first.id();
    let (holder, since) = roost_store::lock::holder(&store).unwrap().expect("a lock");
    assert_eq!(holder, pid);
    // A second sweep is refused at once, naming the first and since when.
    let t = Instant::now();
    let o = roost(&["sweep", "--plan", p(&plan), "--store", p(&store), "--quiet"]);
    fails_with(
        &o,
        &[
            "s.sqlite",
            &format!("is being written by process {pid} since {since}"),
        ],
    );
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    // So is a merge into it.
    let shard = d.join("shard.sqlite");
    ok(&roost(&[
        "sweep",
        "--plan",
        p(&plan),
        "--store",
        p(&shard),
        "--quiet",
        "--shard",
        "0/8",
    ]));
    fails_with(
        &roost(&["merge", "--out", p(&store), p(&shard)]),
        &[&format!("is being written by process {pid}")],
    );
    // kill -9 leaves the lock behind; it is stale, and resuming replaces it.
    first.kill().unwrap();
    first.wait().unwrap();
    let left = roost_store::lock::holder(&store).unwrap();
    assert_eq!(
        left.map(|l| l.0),
        Some(pid),
        "the killed sweep's lock stays"
    );
    let done = read_runs(&store).unwrap().len();
    let o = roost(&["sweep", "--plan", p(&plan), "--store", p(&store)]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("{done} already there")), "{err}");
    assert_eq!(read_runs(&store).unwrap().len(), 16);
    assert_eq!(roost_store::lock::holder(&store).unwrap(), None, "released");
}

#[test]
fn corrupt_rows_exit_2_naming_table_run_and_column() {
    let d = tmp("corrupt");
    let store = d.join("s.sqlite");
    store_at(&d, &store);
    let c = rusqlite::Connection::open(&store).unwrap();
    c.execute("UPDATE runs SET ticks = -1 WHERE run_id = 2", [])
        .unwrap();
    drop(c);
    let o = export(&store, "csv", &d.join("e.csv"));
    fails_with(
        &o,
        &[
            "s.sqlite",
            "runs table, run 2: column ticks = -1: expected an integer ≥ 1",
        ],
    );
    assert!(!d.join("e.csv").exists());
    fails_with(
        &roost(&[
            "report",
            "--store",
            p(&store),
            "--out",
            p(&d.join("report")),
        ]),
        &["column ticks = -1"],
    );
    let c = rusqlite::Connection::open(&store).unwrap();
    c.execute_batch(
        "UPDATE runs SET ticks = 2000 WHERE run_id = 2;
         UPDATE series SET samples = 1000000000000000000 WHERE run_id = 3;",
    )
    .unwrap();
    drop(c);
    fails_with(
        &export(&store, "parquet", &d.join("e.parquet")),
        &["series table, run 3: column samples = 1000000000000000000: expected 20"],
    );
}

#[test]
fn empty_files_dangling_links_and_creation_leftovers() {
    let d = tmp("paths");
    let plan = plan(&d, 1);
    let empty = d.join("empty.sqlite");
    std::fs::write(&empty, b"").unwrap();
    let sweep =
        |store: &Path| roost(&["sweep", "--plan", p(&plan), "--store", p(store), "--quiet"]);
    fails_with(
        &sweep(&empty),
        &[
            "store",
            "empty.sqlite is an empty file, not a roost results store",
        ],
    );
    fails_with(
        &export(&empty, "csv", &d.join("e.csv")),
        &["empty.sqlite is an empty file"],
    );
    #[cfg(unix)]
    {
        let link = d.join("link.sqlite");
        std::os::unix::fs::symlink(d.join("gone.sqlite"), &link).unwrap();
        fails_with(
            &sweep(&link),
            &[
                "link.sqlite is a symbolic link to",
                "gone.sqlite, which does not exist",
            ],
        );
        fails_with(
            &export(&link, "csv", &d.join("e.csv")),
            &["gone.sqlite, which does not exist"],
        );
    }
    // A folder where the store should be: refused as such, and without
    // the claim that finished runs are kept (there is no store to keep
    // them in); it used to say "finished runs are kept".
    let folder = d.join("folder.sqlite");
    std::fs::create_dir_all(&folder).unwrap();
    let o = sweep(&folder);
    fails_with(
        &o,
        &["folder.sqlite is a folder, not a roost results store"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("kept"), "{err}");
    fails_with(
        &export(&folder, "csv", &d.join("f.csv")),
        &["folder.sqlite is a folder"],
    );
    // A creation killed midway left its temporary files: the next open
    // removes those whose process is gone.
    let store = d.join("s.sqlite");
    let mut gone = std::process::Command::new("true").spawn().unwrap();
    let dead = gone.id();
    gone.wait().unwrap();
    let stale = [
        d.join(format!("s.sqlite.creating-{dead}")),
        d.join(format!("s.sqlite.creating-{dead}-wal")),
    ];
    for f in &stale {
        std::fs::write(f, b"half a store").unwrap();
    }
    ok(&sweep(&store));
    for f in &stale {
        assert!(!f.exists(), "{} left", f.display());
    }
}
