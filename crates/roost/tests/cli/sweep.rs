//! `roost sweep`, `export`, `merge`, `slurm`: determinism across jobs and
//! shards, resume after a real `kill -9` and after Ctrl-C, concurrent
//! reading, and the bad-input contract (exit code 2, a message naming the
//! problem, finished rows intact).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::{roost, roost_cmd, start_slow_sweep, Reads};
use roost_store::{read_runs, read_series, RunRow};

fn tmp(name: &str) -> PathBuf {
    crate::scratch("sweep", name)
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// A small plan: 2 arenas × 2 rho × `reps` runs of 20 robots, 8,000 ticks.
fn plan(dir: &Path, reps: u32) -> PathBuf {
    let path = dir.join("plan.toml");
    std::fs::write(
        &path,
        format!(
            "version = 1\nname = \"cli-test\"\nmaster_seed = 11\nreplicates = {reps}\n\
             [base]\nrobots = 20\nticks = 8000\nsample_every = 100\n\
             [axes]\narena = [\"I\", \"III\"]\ninformed = [0.0, 0.5]\n"
        ),
    )
    .unwrap();
    path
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

/// Rows without timing, and every series, for bit-for-bit comparison.
fn contents(store: &Path) -> (Vec<RunRow>, Vec<(u64, roost_core::metrics::Series)>) {
    let mut rows = read_runs(store).unwrap();
    for r in &mut rows {
        r.wall_seconds = 0.0;
    }
    let ids: Vec<u64> = rows.iter().map(|r| r.run_id).collect();
    let series = read_series(store, &ids).unwrap();
    (rows, series)
}

fn assert_same(a: &Path, b: &Path, what: &str) {
    let (ra, sa) = contents(a);
    let (rb, sb) = contents(b);
    assert_eq!(ra.len(), rb.len(), "{what}: run counts differ");
    for (x, y) in ra.iter().zip(&rb) {
        assert_eq!(x, y, "{what}: run {} differs", x.run_id);
    }
    for (x, y) in sa.iter().zip(&sb) {
        assert_eq!(x, y, "{what}: series of run {} differs", x.0);
    }
}

fn sweep(plan: &Path, store: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sweep", "--plan", p(plan), "--store", p(store)];
    args.extend_from_slice(extra);
    roost(&args)
}

#[test]
fn jobs_and_shards_give_identical_stores() {
    let d = tmp("determinism");
    let plan = plan(&d, 3);
    let one = d.join("one.sqlite");
    let two = d.join("two.sqlite");
    ok(&sweep(&plan, &one, &["--jobs", "1"]));
    ok(&sweep(&plan, &two, &["--jobs", "2"]));
    let s0 = d.join("s0.sqlite");
    let s1 = d.join("s1.sqlite");
    ok(&sweep(&plan, &s0, &["--jobs", "2", "--shard", "0/2"]));
    ok(&sweep(&plan, &s1, &["--jobs", "1", "--shard", "1/2"]));
    assert_eq!(read_runs(&s0).unwrap().len(), 6);
    let merged = d.join("merged.sqlite");
    let o = roost(&["merge", "--complete", "--out", p(&merged), p(&s0), p(&s1)]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("12/12 runs"));
    let rows = read_runs(&one).unwrap();
    assert_eq!(rows.len(), 12);
    assert!(
        rows.iter().any(|r| r.final_counts.iter().any(|&c| c > 0)),
        "the plan should aggregate somewhere"
    );
    assert_eq!(rows[5].cell, "arena=I;informed=0.5");
    assert_eq!(rows[5].informed_count, 10);
    assert_eq!(rows[5].params["arena"], "I");
    assert_same(&one, &two, "--jobs 1 vs --jobs 2");
    assert_same(&one, &merged, "--jobs 1 vs two shards merged");

    // Merging again adds nothing and reports the duplicates.
    let o = roost(&["merge", "--out", p(&merged), p(&s0)]);
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("6 duplicated"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A lone shard: missing runs are reported; --complete makes it an error.
    let part = d.join("part.sqlite");
    let o = roost(&["merge", "--out", p(&part), p(&s1)]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing run ids: 0, 2, 4"));
    fails_with(
        &roost(&[
            "merge",
            "--complete",
            "--out",
            p(&d.join("p2.sqlite")),
            p(&s1),
        ]),
        &["missing"],
    );

    // Export: one row per run, one per run × sample; timing last.
    let csv = d.join("runs.csv");
    ok(&roost(&[
        "export",
        "--store",
        p(&one),
        "--format",
        "csv",
        "--out",
        p(&csv),
    ]));
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.starts_with("run_id,run_key,cell,arena,robots,informed,"),
        "{header}"
    );
    assert!(header.ends_with(",site_colours,wall_seconds"), "{header}");
    assert_eq!(text.lines().count(), 13);
    let series = std::fs::read_to_string(d.join("runs.series.csv")).unwrap();
    assert_eq!(series.lines().count(), 1 + 12 * 80);
    let pq = d.join("runs.parquet");
    ok(&roost(&[
        "export",
        "--store",
        p(&one),
        "--format",
        "parquet",
        "--out",
        p(&pq),
    ]));
    for f in [pq.clone(), d.join("runs.series.parquet")] {
        let bytes = std::fs::read(&f).unwrap();
        assert!(
            bytes.starts_with(b"PAR1") && bytes.ends_with(b"PAR1"),
            "{} is not parquet",
            f.display()
        );
    }
}

#[test]
fn resume_after_kill_9_is_identical_to_an_uninterrupted_sweep() {
    let d = tmp("kill9");
    let plan = plan(&d, 4);
    let reference = d.join("reference.sqlite");
    ok(&sweep(&plan, &reference, &["--jobs", "2", "--quiet"]));
    let store = d.join("killed.sqlite");
    let mut child = start_slow_sweep(&plan, &store, 3, ("2", "150"), Reads::Strict);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let after_kill = read_runs(&store).unwrap().len();
    assert!(
        (3..16).contains(&after_kill),
        "killed after {after_kill} of 16 runs"
    );
    let o = sweep(&plan, &store, &["--jobs", "2"]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("{after_kill} already there")),
        "{err}"
    );
    assert_same(&reference, &store, "killed and resumed vs uninterrupted");
    // A third run finds nothing to do.
    let o = sweep(&plan, &store, &[]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("(0 now, 16 already there)"));
}

#[test]
fn ctrl_c_stops_after_the_runs_in_flight() {
    let d = tmp("sigint");
    let plan = plan(&d, 4);
    let store = d.join("s.sqlite");
    let child = start_slow_sweep(&plan, &store, 2, ("2", "150"), Reads::Strict);
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let n = read_runs(&store).unwrap().len();
    assert!((2..16).contains(&n), "{n} runs after Ctrl-C");
    ok(&sweep(&plan, &store, &["--quiet"]));
    assert_eq!(read_runs(&store).unwrap().len(), 16);
}

/// Overwrites the 4-byte big-endian header field at `offset` of a closed
/// SQLite file (60: user_version, 68: application_id).
fn poke_header(path: &Path, offset: usize, value: u32) {
    let mut bytes = std::fs::read(path).unwrap();
    bytes[offset..offset + 4].copy_from_slice(&value.to_be_bytes());
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let d = tmp("bad");
    fails_with(
        &roost(&[
            "sweep",
            "--preset",
            "full",
            "--store",
            p(&d.join("x.sqlite")),
        ]),
        &["unknown preset `full`"],
    );
    let bad = d.join("bad.toml");
    std::fs::write(&bad, "version = 1\nreplicates = [\n").unwrap();
    fails_with(
        &sweep(&bad, &d.join("x.sqlite"), &[]),
        &["bad.toml", "line"],
    );
    std::fs::write(&bad, "version = 1\nreplicates = 2\ncombine = \"zip\"\n[axes]\nrobots = [10, 20]\ninformed = [0.0]\n").unwrap();
    fails_with(
        &sweep(&bad, &d.join("x.sqlite"), &[]),
        &["bad.toml", "axes.informed", "zip"],
    );
    std::fs::write(
        &bad,
        "version = 1\nreplicates = 2\n[axes]\ninformed = { from = 0.0, to = 1.0, step = -0.1 }\n",
    )
    .unwrap();
    fails_with(
        &sweep(&bad, &d.join("x.sqlite"), &[]),
        &["axes.informed.step", "-0.1"],
    );
    std::fs::write(
        &bad,
        "version = 1\nreplicates = 2\n[axes]\n\"controller.a\" = [-1.0]\n",
    )
    .unwrap();
    fails_with(
        &sweep(&bad, &d.join("x.sqlite"), &[]),
        &["controller.a", "-1"],
    );
    assert!(!d.join("x.sqlite").exists(), "no store for a bad plan");

    // A store of another plan.
    let plan = plan(&d, 1);
    let store = d.join("s.sqlite");
    ok(&sweep(&plan, &store, &["--quiet"]));
    let other = d.join("other.toml");
    std::fs::write(
        &other,
        std::fs::read_to_string(&plan)
            .unwrap()
            .replace("master_seed = 11", "master_seed = 12"),
    )
    .unwrap();
    fails_with(&sweep(&other, &store, &[]), &["s.sqlite", "another plan"]);
    fails_with(
        &roost(&[
            "merge",
            "--out",
            p(&d.join("m.sqlite")),
            p(&store),
            p(&{
                let s2 = d.join("s2.sqlite");
                ok(&sweep(&other, &s2, &["--quiet"]));
                s2
            }),
        ]),
        &["s2.sqlite", "another plan"],
    );
    assert_eq!(
        read_runs(&store).unwrap().len(),
        4,
        "refusal leaves the store alone"
    );

    // Not a roost store: a text file, a foreign SQLite file, a newer schema.
    let text = d.join("notes.sqlite");
    std::fs::write(&text, "just some notes, not a database at all ........................................................").unwrap();
    fails_with(
        &sweep(&plan, &text, &[]),
        &["notes.sqlite", "not a roost results store"],
    );
    fails_with(
        &roost(&[
            "export",
            "--store",
            p(&text),
            "--format",
            "csv",
            "--out",
            p(&d.join("e.csv")),
        ]),
        &["not a roost results store"],
    );
    let foreign = d.join("foreign.sqlite");
    std::fs::copy(&store, &foreign).unwrap();
    poke_header(&foreign, 68, 0);
    fails_with(
        &sweep(&plan, &foreign, &[]),
        &[
            "foreign.sqlite",
            "not a roost results store",
            "application_id",
        ],
    );
    let newer = d.join("newer.sqlite");
    std::fs::copy(&store, &newer).unwrap();
    poke_header(&newer, 60, 99);
    fails_with(
        &sweep(&plan, &newer, &[]),
        &["newer.sqlite", "schema version 99", "newer roost"],
    );

    // An output folder that cannot be created (its parent is a file; root
    // ignores permission bits, so a file is the portable way).
    let blocker = d.join("blocker");
    std::fs::write(&blocker, "x").unwrap();
    fails_with(
        &sweep(&plan, &blocker.join("out/s.sqlite"), &[]),
        &["blocker"],
    );
    // Bad shard and unknown store for export.
    let o = sweep(&plan, &d.join("y.sqlite"), &["--shard", "2/2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("2/2"));
    fails_with(
        &roost(&[
            "export",
            "--store",
            p(&d.join("none.sqlite")),
            "--format",
            "csv",
            "--out",
            p(&d.join("e.csv")),
        ]),
        &["none.sqlite", "no such file"],
    );
}

#[test]
fn disk_full_stops_with_exit_1_and_keeps_finished_runs() {
    let d = tmp("full");
    let path = d.join("plan.toml");
    // Dense sampling makes series big, so that few pages fill up quickly.
    std::fs::write(
        &path,
        "version = 1\nreplicates = 12\n[base]\nrobots = 10\nticks = 3000\nsample_every = 1\n",
    )
    .unwrap();
    let reference = d.join("ref.sqlite");
    ok(&sweep(&path, &reference, &["--quiet"]));
    let store = d.join("full.sqlite");
    let o = roost_cmd(&[
        "sweep",
        "--plan",
        p(&path),
        "--store",
        p(&store),
        "--jobs",
        "2",
    ])
    .env("ROOST_TEST_MAX_STORE_PAGES", "30")
    .output()
    .unwrap();
    // A failure at run time: exit 1 (the policy in the README), not 2 as
    // for bad input.
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "expected exit 1; stderr: {err}");
    for n in ["full.sqlite", "full", "rerun to resume"] {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
    let (rows, series) = contents(&store);
    assert!(
        !rows.is_empty() && rows.len() < 12,
        "{} runs kept",
        rows.len()
    );
    let (all, all_series) = contents(&reference);
    for (r, s) in rows.iter().zip(&series) {
        assert_eq!(r, &all[r.run_id as usize], "kept run {} intact", r.run_id);
        assert_eq!(s, &all_series[r.run_id as usize]);
    }
    // With room again, the same command completes the store.
    ok(&sweep(&path, &store, &["--quiet"]));
    assert_same(&reference, &store, "after disk full and resume");
}

#[test]
fn slurm_writes_a_job_array_over_shards() {
    let d = tmp("slurm");
    let plan = plan(&d, 2);
    let dir = d.join("job");
    let o = roost(&[
        "slurm",
        "--plan",
        p(&plan),
        "--shards",
        "3",
        "--store-dir",
        p(&dir),
    ]);
    ok(&o);
    let script = std::fs::read_to_string(dir.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-2\n"), "{script}");
    assert!(script.contains("$SLURM_ARRAY_TASK_ID/3"), "{script}");
    assert!(script.contains("logs/shard-%a.log"), "{script}");
    assert!(dir.join("logs").is_dir());
    // The written plan is the same plan (same hash, so shards merge).
    let a = d.join("a.sqlite");
    let b = d.join("b.sqlite");
    ok(&sweep(&plan, &a, &["--quiet", "--shard", "0/3"]));
    ok(&sweep(
        &dir.join("plan.toml"),
        &b,
        &["--quiet", "--shard", "1/3"],
    ));
    ok(&roost(&[
        "merge",
        "--out",
        p(&d.join("m.sqlite")),
        p(&a),
        p(&b),
    ]));
    fails_with(
        &roost(&["slurm", "--preset", "quick", "--shards", "0"]),
        &["--shards 0"],
    );
}

#[test]
fn slurm_options_are_checked_and_quoted() {
    let d = tmp("slurm-bad");
    let plan = plan(&d, 1); // 4 runs
    let job = d.join("job");
    let slurm = |extra: &[&str]| {
        let mut args = vec!["slurm", "--plan", p(&plan), "--store-dir", p(&job)];
        args.extend_from_slice(extra);
        roost(&args)
    };
    // Each refused before anything is written, naming the flag.
    for (extra, needles) in [
        (
            &["--shards", "2", "--partition", "gpu\necho INJECTED"][..],
            &["--partition", "INJECTED", "a Slurm partition name"][..],
        ),
        (
            &["--shards", "2", "--partition", "gpu;rm"][..],
            &["--partition \"gpu;rm\""][..],
        ),
        (
            &["--shards", "2", "--time", "banana"][..],
            &["--time \"banana\"", "a Slurm time limit"][..],
        ),
        (
            &["--shards", "2", "--time", "1:60"][..],
            &["--time \"1:60\""][..],
        ),
        (
            &["--shards", "2", "--time", "1-24"][..],
            &["--time \"1-24\""][..],
        ),
        (
            &["--shards", "2", "--time", "10\n#SBATCH --x"][..],
            &["--time"][..],
        ),
        (
            &["--shards", "1000000000"][..],
            &["--shards 1000000000: expected at most 4, the number of runs in the plan"][..],
        ),
        (
            &["--shards", "5"][..],
            &["--shards 5: expected at most 4"][..],
        ),
        (
            &["--shards", "2", "--cpus-per-task", "0"][..],
            &["--cpus-per-task \"0\"", "at least 1"][..],
        ),
        (&["--shards", "-1"][..], &["--shards", "-1"][..]),
    ] {
        fails_with(&slurm(extra), needles);
        assert!(!job.exists(), "{extra:?} wrote {}", job.display());
    }
    // A store folder an #SBATCH line cannot hold.
    fails_with(
        &roost(&[
            "slurm",
            "--plan",
            p(&plan),
            "--shards",
            "2",
            "--store-dir",
            p(&d.join("a\nb")),
        ]),
        &["--store-dir", "control characters"],
    );
    // Slurm's time formats, a partition list, and a folder with a space
    // and a %: values quoted where needed, the script valid shell.
    let spaced = d.join("my job %x");
    for time in [
        "90",
        "90:30",
        "02:00:00",
        "1-12",
        "1-12:30",
        "2-00:00:00",
        "UNLIMITED",
    ] {
        ok(&roost(&[
            "slurm",
            "--plan",
            p(&plan),
            "--shards",
            "4",
            "--store-dir",
            p(&spaced),
            "--time",
            time,
            "--partition",
            "gpu,long.q",
            "--cpus-per-task",
            "2",
        ]));
        let script = std::fs::read_to_string(spaced.join("sweep.sbatch")).unwrap();
        assert!(
            script.contains(&format!("#SBATCH --time={time}\n")),
            "{script}"
        );
    }
    let script = std::fs::read_to_string(spaced.join("sweep.sbatch")).unwrap();
    assert!(
        script.contains("#SBATCH --partition=gpu,long.q\n"),
        "{script}"
    );
    assert!(script.contains("#SBATCH --cpus-per-task=2\n"), "{script}");
    assert!(
        script.contains(&format!(
            "#SBATCH --output=\"{}/logs/shard-%a.log\"\n",
            spaced.display().to_string().replace('%', "%%")
        )),
        "{script}"
    );
    assert!(
        script.contains(&format!("'{}'/plan.toml", spaced.display())),
        "{script}"
    );
    let syntax = Command::new("bash")
        .arg("-n")
        .arg(spaced.join("sweep.sbatch"))
        .output()
        .unwrap();
    assert!(
        syntax.status.success(),
        "{}",
        String::from_utf8_lossy(&syntax.stderr)
    );
    // A plan name with a newline becomes a safe job name.
    let named = d.join("named.toml");
    std::fs::write(
        &named,
        std::fs::read_to_string(&plan)
            .unwrap()
            .replace("name = \"cli-test\"", "name = \"a\\nb c\""),
    )
    .unwrap();
    ok(&roost(&[
        "slurm",
        "--plan",
        p(&named),
        "--shards",
        "2",
        "--store-dir",
        p(&d.join("named")),
    ]));
    let script = std::fs::read_to_string(d.join("named/sweep.sbatch")).unwrap();
    assert!(
        script.contains("#SBATCH --job-name=roost-a-b-c\n"),
        "{script}"
    );
}
