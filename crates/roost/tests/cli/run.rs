//! `roost run`: the JSON contract, the series CSV, and bad input.

use crate::{roost_cmd, run_ok};

/// Runs roost expecting exit code 2; returns stderr.
fn run_bad(args: &[&str]) -> String {
    let out = roost_cmd(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "roost {args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

#[test]
fn json_has_the_documented_keys() {
    let out = run_ok(&[
        "run",
        "--arena",
        "2",
        "--robots",
        "20",
        "--informed",
        "0.25",
        "--ticks",
        "3000",
        "--json",
    ]);
    assert_eq!(out.lines().count(), 1, "exactly one JSON object: {out}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "phi_b",
        "phi_w",
        "sites",
        "ticks",
        "seed",
        "robots",
        "informed",
        "profile",
        "first_tick_over_90",
        "wall_seconds",
        "robot_ticks_per_second",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["ticks"], 3000);
    assert_eq!(v["seed"], 1);
    assert_eq!(v["robots"], 20);
    assert_eq!(v["informed"], 5);
    assert_eq!(v["profile"], "paper");
    let sites = v["sites"].as_array().unwrap();
    assert_eq!(sites.len(), 3);
    for s in sites {
        for key in ["colour", "x", "y", "radius", "count"] {
            assert!(s.get(key).is_some(), "site without {key}: {s}");
        }
    }
    assert_eq!(sites[0]["colour"], "black");
    assert!(v["robot_ticks_per_second"].as_f64().unwrap() > 0.0);
}

#[test]
fn same_seed_same_json_results() {
    let args = [
        "run",
        "--robots",
        "20",
        "--ticks",
        "4000",
        "--seed",
        "9",
        "--json",
        "--profile",
        "argos-2018",
    ];
    let strip = |s: String| {
        let mut v: serde_json::Value = serde_json::from_str(&s).unwrap();
        v.as_object_mut().unwrap().remove("wall_seconds");
        v.as_object_mut().unwrap().remove("robot_ticks_per_second");
        v
    };
    assert_eq!(strip(run_ok(&args)), strip(run_ok(&args)));
}

#[test]
fn series_csv_has_header_and_one_row_per_sample() {
    let dir = std::env::temp_dir().join(format!("roost-run-series-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.csv");
    run_ok(&[
        "run",
        "--arena",
        "3",
        "--robots",
        "20",
        "--ticks",
        "1000",
        "--sample-every",
        "50",
        "--series",
        path.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("tick,phi_b,phi_w,site_0,site_1,site_2,site_3")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 20);
    assert!(rows[0].starts_with("50,"));
    assert!(rows[19].starts_with("1000,"));
    for row in rows {
        assert_eq!(row.split(',').count(), 7);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn human_summary_names_the_result() {
    let out = run_ok(&["run", "--robots", "20", "--ticks", "500"]);
    assert!(out.contains("Phi_b"), "{out}");
    assert!(out.contains("robot-ticks/s"), "{out}");
}

#[test]
fn bad_command_line_values_exit_2_with_the_field_named() {
    assert!(run_bad(&["run", "--arena", "4"]).contains("--arena"));
    assert!(run_bad(&["run", "--profile", "fast"]).contains("--profile"));
    assert!(run_bad(&["run", "--robots", "0"]).contains("robots = 0"));
    assert!(run_bad(&["run", "--informed", "1.5"]).contains("informed = 1.5"));
    assert!(run_bad(&["run", "--informed=-0.1"]).contains("informed = -0.1"));
    assert!(run_bad(&["run", "--ticks", "0"]).contains("ticks = 0"));
    assert!(run_bad(&["run", "--sample-every", "0"]).contains("sample_every = 0"));
    let e = run_bad(&["run", "--ticks", "10", "--series", "/nonexistent-dir/s.csv"]);
    assert!(e.contains("--series"), "{e}");
}

#[test]
fn bad_scenario_files_exit_2_with_the_problem_named() {
    let dir = std::env::temp_dir().join(format!("roost-run-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases: &[(&str, &str, &[&str])] = &[
        ("version.toml", "version = 7\n", &["version 7"]),
        ("unknown.toml", "version = 1\nrobots = 20\nspeed = 3\n", &["unknown field `speed`", "line 3"]),
        ("malformed.toml", "version = 1\nrobots = \n", &["line 2", "column"]),
        ("crowded.toml", "version = 1\nrobots = 500\n[arena]\nradius = 2.0\n", &["robots = 500", "at most"]),
        (
            "outside.toml",
            "version = 1\n[arena]\nradius = 3.0\n[[arena.sites]]\ncolour = \"black\"\nx = 2.5\ny = 0.0\nradius = 1.0\n",
            &["arena.sites[0]", "inside the arena"],
        ),
        (
            "overlap.toml",
            "version = 1\n[arena]\nradius = 5.0\n[[arena.sites]]\ncolour = \"black\"\nx = 0.0\ny = 0.0\nradius = 1.0\n[[arena.sites]]\ncolour = \"white\"\nx = 1.0\ny = 0.0\nradius = 1.0\n",
            &["arena.sites[1]", "overlap"],
        ),
        (
            "radius.toml",
            "version = 1\n[arena]\nradius = 3.0\n[[arena.sites]]\ncolour = \"black\"\nx = 0.0\ny = 0.0\nradius = -1.0\n",
            &["arena.sites[0].radius = -1"],
        ),
        ("wallradius.toml", "version = 1\n[arena]\nradius = 0\n", &["arena.radius = 0"]),
        ("param.toml", "version = 1\n[params.controller]\ncauchy_rho = 1.5\n", &["cauchy_rho = 1.5"]),
        ("paramkey.toml", "version = 1\n[params.controller]\nbeta = 1.5\n", &["unknown field `beta`"]),
    ];
    for (name, text, needles) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let e = run_bad(&["run", "--scenario", path.to_str().unwrap(), "--ticks", "10"]);
        for needle in *needles {
            assert!(e.contains(needle), "{name}: expected {needle:?} in: {e}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn scenario_file_runs_and_options_override_it() {
    let dir = std::env::temp_dir().join(format!("roost-run-scen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.toml");
    std::fs::write(
        &path,
        "version = 1\nprofile = \"argos-2018\"\nrobots = 30\ninformed = 0.5\n[arena]\nradius = 4.0\n\
         [[arena.sites]]\ncolour = \"black\"\nx = 0.0\ny = 1.5\nradius = 1.0\n\
         [[arena.sites]]\ncolour = \"white\"\nx = 0.0\ny = -1.5\nradius = 0.7\n\
         [[arena.sites]]\ncolour = \"white\"\nx = 2.5\ny = 0.0\nradius = 0.5\n\
         [params.controller]\na = 3.0\n",
    )
    .unwrap();
    let out = run_ok(&[
        "run",
        "--scenario",
        path.to_str().unwrap(),
        "--ticks",
        "2000",
        "--robots",
        "25",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["robots"], 25);
    assert_eq!(v["informed"], 13);
    assert_eq!(v["profile"], "argos-2018");
    assert_eq!(v["sites"].as_array().unwrap().len(), 3);
    std::fs::remove_dir_all(&dir).ok();
}

/// Three kinds of site (the defaults' black, and red, green) in a wall of
/// 5 m, for the kinds tests; `extra` goes after the top-level keys.
fn kinds_scenario(kinds: &str, sites: &str, extra: &str) -> String {
    format!("version = 1\nrobots = 20\n{extra}\n[arena]\nradius = 5.0\n{kinds}{sites}")
}

const THREE_KINDS: &str = "[[arena.kinds]]\nname = \"black\"\nreading = 0.0\n\
     [[arena.kinds]]\nname = \"red\"\nreading = 0.25\n\
     [[arena.kinds]]\nname = \"green\"\nreading = 0.8\n";

const THREE_SITES: &str = "[[arena.sites]]\nkind = \"black\"\nx = -2.5\ny = 0.0\nradius = 0.9\n\
     [[arena.sites]]\nkind = \"red\"\nx = 1.2\ny = 2.0\nradius = 0.9\n\
     [[arena.sites]]\nkind = \"green\"\nx = 1.2\ny = -2.0\nradius = 0.9\n";

#[test]
fn kinds_and_groups_bad_input_exits_2_with_the_field_named() {
    let dir = std::env::temp_dir().join(format!("roost-run-kinds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let two = |a: f64, b: f64| {
        format!(
            "[[arena.kinds]]\nname = \"a\"\nreading = {a:?}\n[[arena.kinds]]\nname = \"c\"\nreading = {b:?}\n"
        )
    };
    let ab_sites = "[[arena.sites]]\nkind = \"a\"\nx = -2.0\ny = 0.0\nradius = 0.9\n\
         [[arena.sites]]\nkind = \"c\"\nx = 2.0\ny = 0.0\nradius = 0.9\n";
    let group = |p: &str, accepts: &str| {
        format!("[[groups]]\nname = \"A\"\nproportion = {p}\naccepts = {accepts}\n")
    };
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "unknown-kind.toml",
            kinds_scenario(
                THREE_KINDS,
                "[[arena.sites]]\nkind = \"blue\"\nx = 0.0\ny = 0.0\nradius = 0.9\n",
                "",
            ),
            vec!["arena.sites[0].kind = \"blue\"", "unknown kind", "\"red\""],
        ),
        (
            // Its phi_b and largest_b columns would clash with Phi_b.
            "reserved-name.toml",
            kinds_scenario(
                "[[arena.kinds]]\nname = \"a\"\nreading = 0.2\n[[arena.kinds]]\nname = \"b\"\nreading = 0.8\n",
                "[[arena.sites]]\nkind = \"a\"\nx = -2.0\ny = 0.0\nradius = 0.9\n[[arena.sites]]\nkind = \"b\"\nx = 2.0\ny = 0.0\nradius = 0.9\n",
                "",
            ),
            vec!["arena.kinds[1].name = \"b\"", "other than b or w", "phi_b"],
        ),
        (
            "duplicate-reading.toml",
            kinds_scenario(&two(0.2, 0.2), ab_sites, ""),
            vec!["arena.kinds[1].reading = 0.2", "duplicate reading", "\"a\"", "\"c\""],
        ),
        (
            "too-close.toml",
            kinds_scenario(&two(0.2, 0.3), ab_sites, ""),
            vec![
                "arena.kinds[1].reading = 0.3",
                "kinds \"a\" (0.2) and \"c\" (0.3)",
                "closer than the ground sensors can tell apart",
            ],
        ),
        (
            "grey.toml",
            kinds_scenario(&two(0.45, 1.0), ab_sites, ""),
            vec!["arena.kinds[0].reading = 0.45", "grey"],
        ),
        (
            "duplicate-name.toml",
            kinds_scenario(
                "[[arena.kinds]]\nname = \"a\"\nreading = 0.0\n[[arena.kinds]]\nname = \"a\"\nreading = 1.0\n",
                ab_sites,
                "",
            ),
            vec!["arena.kinds[1].name = \"a\""],
        ),
        (
            "sum.toml",
            kinds_scenario(
                THREE_KINDS,
                THREE_SITES,
                &format!("informed = 0.6\n{}", group("0.5", "[\"red\"]")),
            ),
            vec!["groups = informed 0.6 + A 0.5 = 1.1", "sum to at most 1"],
        ),
        (
            "proportion.toml",
            kinds_scenario(THREE_KINDS, THREE_SITES, &group("1.5", "[\"red\"]")),
            vec!["groups[0].proportion = 1.5"],
        ),
        (
            "empty-accepts.toml",
            kinds_scenario(THREE_KINDS, THREE_SITES, &group("0.2", "[]")),
            vec!["groups[0].accepts = []", "at least one kind"],
        ),
        (
            "unknown-accepts.toml",
            kinds_scenario(THREE_KINDS, THREE_SITES, &group("0.2", "[\"blue\"]")),
            vec!["groups[0].accepts = \"blue\"", "unknown kind"],
        ),
        (
            "absent-kind.toml",
            kinds_scenario(
                THREE_KINDS,
                "[[arena.sites]]\nkind = \"black\"\nx = -2.5\ny = 0.0\nradius = 0.9\n",
                &group("0.2", "[\"green\"]"),
            ),
            vec!["groups[0].accepts = [\"green\"]", "a site of the arena has"],
        ),
        (
            "no-black.toml",
            kinds_scenario(&two(0.2, 0.9), ab_sites, "informed = 0.2"),
            vec!["informed = 0.2", "black site"],
        ),
    ];
    for (name, text, needles) in &cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let e = run_bad(&["run", "--scenario", path.to_str().unwrap(), "--ticks", "10"]);
        for needle in needles {
            assert!(e.contains(needle), "{name}: expected {needle:?} in: {e}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn kinds_and_groups_run_and_report_each_kind() {
    let dir = std::env::temp_dir().join(format!("roost-run-kinds-ok-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.toml");
    let groups = "[[groups]]\nname = \"R\"\nproportion = 0.25\naccepts = [\"red\"]\n\
         [[groups]]\nname = \"G\"\nproportion = 0.1\naccepts = [\"green\", \"black\"]\n";
    std::fs::write(
        &path,
        kinds_scenario(
            THREE_KINDS,
            THREE_SITES,
            &format!("informed = 0.1\n{groups}"),
        ),
    )
    .unwrap();
    let out = run_ok(&[
        "run",
        "--scenario",
        path.to_str().unwrap(),
        "--ticks",
        "3000",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let kinds = v["kinds"].as_array().unwrap();
    let names: Vec<&str> = kinds.iter().map(|k| k["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["black", "red", "green"]);
    assert_eq!(v["sites"][1]["colour"], "red");
    let groups = v["groups"].as_array().unwrap();
    // The shorthand first, then the declared groups in file order.
    let g: Vec<(&str, u64)> = groups
        .iter()
        .map(|g| (g["name"].as_str().unwrap(), g["robots"].as_u64().unwrap()))
        .collect();
    assert_eq!(g, [("informed", 2), ("R", 5), ("G", 2)]);
    // Φ of each kind is its largest aggregate over N.
    for k in kinds {
        assert_eq!(
            k["phi"].as_f64().unwrap(),
            k["largest"].as_f64().unwrap() / 20.0
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn negative_numbers_reach_the_range_checks() {
    // `-0.1` is the flag's value, not an unknown flag `-0`.
    let e = run_bad(&["run", "--informed", "-0.1"]);
    assert!(
        e.contains("informed = -0.1: expected a proportion in [0, 1]"),
        "{e}"
    );
    let e = run_bad(&["run", "--robots", "-5"]);
    assert!(e.contains("--robots") && e.contains("-5"), "{e}");
    assert!(!e.contains("unexpected argument"), "{e}");
}

#[test]
fn sizes_beyond_the_bounds_are_refused_before_allocating() {
    let t = std::time::Instant::now();
    let e = run_bad(&["run", "--robots", "1000000000", "--ticks", "10"]);
    assert!(
        e.contains("robots = 1000000000: expected at most 50000000 robots") && e.contains("GiB"),
        "{e}"
    );
    // The same bound in a scenario file, and for the other commands that
    // build a world.
    let e = run_bad(&[
        "render",
        "--robots",
        "60000000",
        "--out",
        "/nonexistent-dir/x.gif",
    ]);
    assert!(e.contains("robots = 60000000"), "{e}");
    let e = run_bad(&["view", "--robots", "60000000"]);
    assert!(e.contains("robots = 60000000"), "{e}");
    for (args, flag) in [
        (
            &["run", "--threads", "100000", "--ticks", "10"][..],
            "threads = 100000",
        ),
        (
            &["run", "--threads", "1025", "--ticks", "10"][..],
            "threads = 1025",
        ),
        (
            &[
                "sweep",
                "--preset",
                "quick",
                "--jobs",
                "100000",
                "--store",
                "/nonexistent-dir/s.sqlite",
            ][..],
            "jobs = 100000",
        ),
        (
            &[
                "calibrate",
                "--jobs",
                "5000",
                "--target",
                "/nonexistent-dir/published.toml",
                "--out",
                "/nonexistent-dir/out",
            ][..],
            "jobs = 5000",
        ),
        (
            &[
                "paper",
                "--quick",
                "--jobs",
                "5000",
                "--out",
                "/nonexistent-dir/out",
            ][..],
            "jobs = 5000",
        ),
    ] {
        let e = run_bad(args);
        assert!(e.contains(flag) && e.contains("expected at most"), "{e}");
    }
    assert!(
        t.elapsed() < std::time::Duration::from_secs(20),
        "{:?}",
        t.elapsed()
    );
}

#[test]
fn a_sweep_whose_workers_together_need_more_memory_than_the_machine_is_refused() {
    // Each worker steps its own world: 49,000,000 robots need about
    // 12.4 GiB each, so enough workers exceed any machine's memory while
    // one world alone is within the fixed bound. The sweep used to start
    // them and abort in the allocator.
    let Some(available) = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        m.lines().find_map(|l| {
            let kb = l.strip_prefix("MemAvailable:")?.trim().strip_suffix("kB")?;
            kb.trim().parse::<u64>().ok().map(|kb| kb * 1024)
        })
    }) else {
        eprintln!("no MemAvailable in /proc/meminfo: skipped");
        return;
    };
    let world = 49_000_000u64 * roost_core::scenario::BYTES_PER_ROBOT;
    let jobs = available / world + 1;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    if jobs > 4 * cores || jobs < 2 {
        eprintln!("{jobs} workers needed to exceed the memory: skipped");
        return;
    }
    let d = crate::scratch("run", "sweep-memory");
    let plan = d.join("plan.toml");
    std::fs::write(
        &plan,
        "version = 1\nreplicates = 64\n[base]\nrobots = 49000000\nticks = 1\nsample_every = 1\n",
    )
    .unwrap();
    let store = d.join("s.sqlite");
    let jobs = jobs.to_string();
    let e = run_bad(&[
        "sweep",
        "--plan",
        plan.to_str().unwrap(),
        "--store",
        store.to_str().unwrap(),
        "--jobs",
        &jobs,
    ]);
    assert!(
        e.contains("robots = 49000000")
            && e.contains(&format!("{jobs} at once"))
            && e.contains("GiB available (MemAvailable"),
        "{e}"
    );
    assert!(!store.exists(), "the store was created before the refusal");
}

#[test]
fn bench_refuses_flags_that_never_end_or_name_the_wrong_field() {
    for seconds in ["nan", "inf", "0", "-1", "1e9"] {
        let e = run_bad(&[
            "bench",
            "--seconds",
            seconds,
            "--runs",
            "1",
            "--ticks",
            "10",
        ]);
        assert!(
            e.contains(&format!("--seconds {seconds}")) || e.contains("--seconds "),
            "{e}"
        );
        assert!(
            e.contains("expected a number of seconds in (0, 86400]"),
            "{e}"
        );
    }
    let e = run_bad(&["bench", "--large", "0", "--runs", "1", "--ticks", "10"]);
    assert!(
        e.contains("--large 0: expected swarm sizes of at least 1 robot"),
        "{e}"
    );
    assert!(!e.contains("arena.radius"), "{e}");
    let e = run_bad(&["bench", "--large", "100,1000000000"]);
    assert!(
        e.contains("--large 1000000000") && e.contains("at most 50000000"),
        "{e}"
    );
    assert!(run_bad(&["bench", "--runs", "0"]).contains("--runs 0"));
    assert!(run_bad(&["bench", "--ticks", "0"]).contains("--ticks 0"));
}

/// `roost bench --json` with short runs and `extra` flags, parsed.
fn bench_json(extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "bench",
        "--runs",
        "1",
        "--ticks",
        "50",
        "--seconds",
        "0.05",
        "--json",
    ];
    args.extend_from_slice(extra);
    serde_json::from_str(&run_ok(&args)).unwrap()
}

#[test]
fn bench_times_both_profiles_and_projects_both_studies() {
    let v = bench_json(&["--large", "100", "--kinds", "2"]);
    let grid = v["paper_grid"].as_array().unwrap();
    assert_eq!(grid.len(), 18, "9 cells × 2 profiles");
    for profile in ["paper", "argos-2018"] {
        assert_eq!(grid.iter().filter(|r| r["profile"] == profile).count(), 9);
        let s = v["projected_study_seconds"][profile].as_f64().unwrap();
        assert!(s.is_finite() && s > 0.0, "{profile}: {s}");
    }
    assert_eq!(
        v["kinds"].as_array().unwrap().len(),
        3,
        "2 kinds: three group settings"
    );
    let v = bench_json(&["--profile", "argos-2018", "--large", "100", "--kinds"]);
    assert_eq!(v["paper_grid"].as_array().unwrap().len(), 9);
    assert_eq!(v["profile"], "argos-2018");
    assert!(v["projected_study_seconds"]["paper"].is_null());
    assert_eq!(
        v["kinds"].as_array().unwrap().len(),
        0,
        "--kinds with no value skips them"
    );
    let v = bench_json(&["--profile", "paper", "--large", "--kinds"]);
    assert_eq!(
        v["large"].as_array().unwrap().len(),
        0,
        "--large with no value skips them"
    );
}
