//! The exit policy by class, command by command: a full disk is a failure
//! at run time (exit 1) and leaves no partial file; an unusable path is bad
//! input (exit 2); a failed stderr loses only messages; and every bounded
//! number, one past its bound, is refused naming the flag (exit 2) before
//! anything runs.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::{roost_cmd, scratch};

/// A small tmpfs at `dir`, filled to the last byte, or `None` where
/// mounting is not allowed (not root).
struct FullDisk(PathBuf);

impl FullDisk {
    fn new(dir: &Path) -> Option<FullDisk> {
        std::fs::create_dir_all(dir).unwrap();
        let mounted = Command::new("mount")
            .args([
                "-t",
                "tmpfs",
                "-o",
                "size=256k",
                "tmpfs",
                dir.to_str().unwrap(),
            ])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !mounted {
            return None;
        }
        // Fill it: the writes below find no byte free (a few inodes are).
        let _ = Command::new("dd")
            .args([
                "if=/dev/zero",
                &format!("of={}/fill", dir.display()),
                "bs=4096",
            ])
            .stderr(Stdio::null())
            .status();
        Some(FullDisk(dir.to_path_buf()))
    }
}

impl Drop for FullDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

fn run(args: &[String]) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_roost"))
        .args(args)
        .stdout(Stdio::null())
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

fn words(s: &str, dir: &Path, target: &Path) -> Vec<String> {
    s.replace("{dir}", dir.to_str().unwrap())
        .replace("{target}", target.to_str().unwrap())
        .split_whitespace()
        .map(str::to_string)
        .collect()
}

/// Commands that write, with `{target}` their output.
const WRITERS: &[&str] = &[
    "run --arena 1 --robots 5 --ticks 400 --sample-every 1 --series {target}",
    "run --arena 1 --robots 5 --ticks 400 --record {target}",
    "render --arena 1 --robots 5 --ticks 40 --out {target}",
    "export --store {dir}/s.sqlite --format csv --out {target}",
    "ode integrate --rho 0.1 --from 0.1,0.1 --until 100 --out {target}",
    "ode bifurcation --out {target}",
    "report --store {dir}/s.sqlite --no-ode --out {target}",
    "sweep --plan {dir}/plan.toml --store {target}",
    "slurm --plan {dir}/plan.toml --shards 2 --store-dir {target}",
];

fn fixtures(name: &str) -> PathBuf {
    let d = scratch("limits", name);
    std::fs::write(
        d.join("plan.toml"),
        "version = 1\nreplicates = 4\n[base]\nrobots = 8\nticks = 2000\nsample_every = 1\n[axes]\ninformed = [0.0, 0.5]\n",
    )
    .unwrap();
    let (code, err) = run(&words(
        "sweep --plan {dir}/plan.toml --store {dir}/s.sqlite --quiet",
        &d,
        &d,
    ));
    assert_eq!(code, Some(0), "{err}");
    d
}

#[test]
fn a_full_disk_exits_1_and_leaves_no_partial_file() {
    let d = fixtures("full");
    let Some(full) = FullDisk::new(&d.join("full")) else {
        eprintln!("mount is not allowed here (not root): skipped");
        return;
    };
    for (k, cmd) in WRITERS.iter().enumerate() {
        let target = full.0.join(format!("out-{k}"));
        let (code, err) = run(&words(cmd, &d, &target));
        assert_eq!(code, Some(1), "roost {cmd} on a full disk: {err}");
        assert!(err.starts_with("error: "), "{err}");
        // Nothing half-written under the target's name: no file, or an
        // empty folder, or (a store) one that says what it holds.
        let leftovers: Vec<_> = std::fs::read_dir(&full.0)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains("roost-tmp"))
            .collect();
        assert!(leftovers.is_empty(), "roost {cmd} left {leftovers:?}");
        if target.is_file() && !cmd.starts_with("sweep") {
            panic!("roost {cmd} left a partial {}", target.display());
        }
    }
}

#[test]
fn unusable_paths_exit_2() {
    let d = fixtures("unusable");
    // Paths below a file: no folder can be made there (root included).
    let below_a_file = d.join("plan.toml").join("x.out");
    let dangling = d.join("dangling");
    std::os::unix::fs::symlink(d.join("plan.toml").join("y"), &dangling).unwrap();
    for cmd in WRITERS {
        for target in [below_a_file.as_path(), dangling.as_path()] {
            let (code, err) = run(&words(cmd, &d, target));
            assert_eq!(code, Some(2), "roost {cmd} to {}: {err}", target.display());
        }
    }
}

#[test]
fn a_failed_stderr_never_stops_a_command() {
    // `2>/dev/full`: every message fails to write; the runs are stored.
    let d = scratch("limits", "stderr");
    std::fs::write(
        d.join("plan.toml"),
        "version = 1\nreplicates = 3\n[base]\nrobots = 6\nticks = 300\n",
    )
    .unwrap();
    let store = d.join("s.sqlite");
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let status = roost_cmd(&[
        "sweep",
        "--plan",
        d.join("plan.toml").to_str().unwrap(),
        "--store",
        store.to_str().unwrap(),
    ])
    .env("ROOST_PROGRESS_SECONDS", "0")
    .stderr(full)
    .status()
    .unwrap();
    assert_eq!(status.code(), Some(0));
    assert_eq!(roost_store::read_runs(&store).unwrap().len(), 3);
    // An error, printed to a failed stderr, still exits with its code.
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let status = roost_cmd(&["run", "--robots", "0"])
        .stderr(full)
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(2));
}

/// Flags one past their bound, each refused naming the flag and its bound
/// (exit 2), before anything runs or is allocated.
const OVER: &[(&str, &str)] = &[
    (
        "run --arena 1 --ticks 1000000000001",
        "ticks = 1000000000001",
    ),
    (
        "run --arena 1 --sample-every 1000000000001",
        "sample_every = 1000000000001",
    ),
    (
        "run --arena 1 --robots 50000001 --ticks 1",
        "robots = 50000001",
    ),
    ("run --arena 1 --ticks 1 --threads 1025", "threads = 1025"),
    (
        "run --arena 1 --ticks 18446744073709551615 --record {dir}/t.trj",
        "ticks = 18446744073709551615",
    ),
    (
        "sweep --preset quick --store {dir}/x.sqlite --jobs 1025",
        "jobs = 1025",
    ),
    (
        "paper --quick --runs 50505051 --out {dir}/p",
        "runs = 50505051",
    ),
    (
        "paper --quick --runs 1 --ticks 1000000000001 --out {dir}/p",
        "ticks = 1000000000001",
    ),
    (
        "paper --quick --ode-bootstrap 100001 --out {dir}/p",
        "ode_bootstrap = 100001",
    ),
    (
        "report --store {dir}/s.sqlite --ode-bootstrap 100001 --out {dir}/r",
        "ode_bootstrap = 100001",
    ),
    (
        "ode fit --store {dir}/s.sqlite --bootstrap 100001 --out {dir}/f",
        "bootstrap = 100001",
    ),
    (
        "ode compare --store {dir}/s.sqlite --bootstrap 100000000000 --out {dir}/f",
        "bootstrap = 100000000000",
    ),
    (
        "ode fold-curve --vary gamma --from 100 --to 200 --points 100001 --out {dir}/fc",
        "points = 100001",
    ),
    (
        "calibrate --refine-factors 16 --out {dir}/c",
        "refine_factors = 16",
    ),
    ("calibrate --refine-runs 0 --out {dir}/c", "refine_runs = 0"),
    ("calibrate --ticks 0 --out {dir}/c", "ticks = 0"),
    (
        "calibrate --screen-runs 4294967295 --ticks 10 --out {dir}/c",
        "replicates",
    ),
    ("bench --runs 1001", "--runs 1001"),
    ("bench --ticks 1000000000001", "--ticks 1000000000001"),
    ("bench --seconds 86401", "--seconds 86401"),
    ("bench --seconds -inf", "--seconds -inf"),
    ("bench --kinds-robots 0", "--kinds-robots 0"),
    (
        "render --arena 1 --size 4097 --out {dir}/r.gif",
        "--size 4097",
    ),
];

#[test]
fn one_past_every_bound_is_refused_naming_the_flag() {
    let d = fixtures("over");
    for (cmd, needle) in OVER {
        let t = std::time::Instant::now();
        let (code, err) = run(&words(cmd, &d, &d));
        assert_eq!(code, Some(2), "roost {cmd}: {err}");
        assert!(
            err.contains(needle),
            "roost {cmd}: expected {needle:?} in {err}"
        );
        assert!(
            t.elapsed().as_secs() < 20,
            "roost {cmd} ran before refusing"
        );
    }
    // Nothing was written by the refusals.
    for out in ["p", "r", "f", "fc", "c", "x.sqlite", "t.trj", "r.gif"] {
        assert!(
            !d.join(out).exists(),
            "{out} was written before the refusal"
        );
    }
}

/// A read-only tmpfs at `dir` holding a copy of `files`, or `None` where
/// mounting is not allowed.
fn read_only_copy(dir: &Path, files: &[&Path]) -> Option<FullDisk> {
    std::fs::create_dir_all(dir).unwrap();
    let mount = |args: &[&str]| {
        Command::new("mount")
            .args(args)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if !mount(&[
        "-t",
        "tmpfs",
        "-o",
        "size=8m",
        "tmpfs",
        dir.to_str().unwrap(),
    ]) {
        return None;
    }
    let guard = FullDisk(dir.to_path_buf());
    for f in files {
        std::fs::copy(f, dir.join(f.file_name().unwrap())).unwrap();
    }
    assert!(mount(&["-o", "remount,ro", dir.to_str().unwrap()]));
    Some(guard)
}

#[test]
fn a_store_in_a_read_only_folder_is_read_as_it_stands() {
    let d = fixtures("read-only");
    let Some(ro) = read_only_copy(&d.join("ro"), &[&d.join("s.sqlite")]) else {
        eprintln!("mount is not allowed here (not root): skipped");
        return;
    };
    let store = ro.0.join("s.sqlite");
    for cmd in [
        "report --store {target} --no-ode --out {dir}/report",
        "export --store {target} --format csv --out {dir}/runs.csv",
        "ode fit --store {target} --route final-states --bootstrap 0 --out {dir}/fit",
    ] {
        let (code, err) = run(&words(cmd, &d, &store));
        assert!(
            matches!(code, Some(0 | 1))
                && !err.contains("readonly")
                && !err.contains("not a roost"),
            "roost {cmd}: {code:?} {err}"
        );
    }
    let rows = std::fs::read_to_string(d.join("runs.csv")).unwrap();
    assert_eq!(rows.lines().count(), 9, "8 runs and the header");
    drop(ro);

    // A store whose runs still sit in its -wal file (its writer was
    // killed): reading it exactly needs its folder; the message says so.
    let live = d.join("live.sqlite");
    std::fs::copy(d.join("s.sqlite"), &live).unwrap();
    let conn = rusqlite::Connection::open(&live).unwrap();
    conn.execute_batch("PRAGMA journal_mode = WAL; PRAGMA wal_autocheckpoint = 0; INSERT INTO meta(key, value) VALUES ('test', 'x');")
        .unwrap();
    let wal = d.join("live.sqlite-wal");
    assert!(std::fs::metadata(&wal).unwrap().len() > 0);
    let Some(ro) = read_only_copy(&d.join("ro2"), &[&live, &wal]) else {
        return;
    };
    drop(conn);
    let (code, err) = run(&words(
        "report --store {target} --no-ode --out {dir}/report2",
        &d,
        &ro.0.join("live.sqlite"),
    ));
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("-wal") && err.contains("cannot write"),
        "{err}"
    );
}
