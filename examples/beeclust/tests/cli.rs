//! BEECLUST, a controller from outside roost's crates, through `roost run`,
//! `roost sweep`, the store and `roost report`; and the errors a scenario
//! naming it gets where it is not registered, or with a bad parameter.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_roost-beeclust");

fn here(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(file)
}

fn roost(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the binary starts")
}

/// `roost(args)`, asserting that it succeeded (its stderr otherwise).
fn roost_ok(args: &[&str]) -> Output {
    let out = roost(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roost-beeclust-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_run_names_the_controller_and_is_a_pure_function_of_the_seed() {
    let scenario = here("beeclust.toml");
    let run = |seed: &str| {
        let out = roost_ok(&[
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--seed",
            seed,
            "--json",
        ]);
        let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v.as_object_mut().unwrap().remove("wall_seconds");
        v.as_object_mut().unwrap().remove("robot_ticks_per_second");
        v
    };
    let a = run("3");
    assert_eq!(a["controller"]["name"], "beeclust");
    assert_eq!(a["controller"]["params"][0]["name"], "turn_max");
    assert_eq!(a, run("3"));
    assert_ne!(a["sites"], run("4")["sites"], "another seed, another run");
    // Waiting robots on sites are counted, and an informed robot never
    // rests on white: with every robot informed, white stays empty, while
    // black gathers some over five seeds.
    let mut black = 0;
    for seed in 1..=5 {
        let out = roost_ok(&[
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--seed",
            &seed.to_string(),
            "--set",
            "informed=1.0",
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["sites"][1]["count"], 0, "{v}");
        black += v["sites"][0]["count"].as_u64().unwrap();
    }
    assert!(black > 0);
}

#[test]
fn a_sweep_stores_its_runs_and_roost_report_reads_them() {
    let dir = scratch("sweep");
    let store = dir.join("s.sqlite");
    let plan = here("plan.toml");
    roost_ok(&[
        "sweep",
        "--plan",
        plan.to_str().unwrap(),
        "--quick",
        "--store",
        store.to_str().unwrap(),
    ]);
    let db = rusqlite::Connection::open(&store).unwrap();
    let runs: i64 = db
        .query_row("SELECT COUNT(*) FROM runs", [], |r| r.get(0))
        .unwrap();
    assert_eq!(runs, 12);
    let plan_toml: String = db
        .query_row("SELECT plan_toml FROM sweep", [], |r| r.get(0))
        .unwrap();
    assert!(
        plan_toml.contains("beeclust"),
        "the stored plan names its controller: {plan_toml}"
    );
    // Resuming runs nothing new.
    let again = roost(&[
        "sweep",
        "--plan",
        plan.to_str().unwrap(),
        "--quick",
        "--store",
        store.to_str().unwrap(),
    ]);
    assert!(
        String::from_utf8_lossy(&again.stderr).contains("(0 now, 12 already there)"),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    // The plain roost binary reads the store too: reading needs no controller.
    let plain = Path::new(BIN).with_file_name("roost");
    let report = dir.join("report");
    let reporter = if plain.exists() {
        plain
    } else {
        PathBuf::from(BIN)
    };
    let out = Command::new(reporter)
        .args([
            "report",
            "--store",
            store.to_str().unwrap(),
            "--out",
            report.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(report.join("index.html").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_store_of_another_controller_is_another_plan() {
    // The same plan with the aggregation controller: the plan hash differs,
    // so resuming into the BEECLUST store is refused, never merged.
    let dir = scratch("identity");
    let store = dir.join("s.sqlite");
    let plan = here("plan.toml");
    roost_ok(&[
        "sweep",
        "--plan",
        plan.to_str().unwrap(),
        "--quick",
        "--store",
        store.to_str().unwrap(),
    ]);
    let scenario = std::fs::read_to_string(here("beeclust.toml")).unwrap();
    let plain = scenario.split("[controller]").next().unwrap();
    std::fs::write(dir.join("beeclust.toml"), plain).unwrap();
    let text = std::fs::read_to_string(&plan).unwrap();
    std::fs::write(dir.join("plan.toml"), text).unwrap();
    let out = roost(&[
        "sweep",
        "--plan",
        dir.join("plan.toml").to_str().unwrap(),
        "--quick",
        "--store",
        store.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_parameters_and_unregistered_controllers_exit_2_naming_the_field() {
    let dir = scratch("bad");
    let scenario = std::fs::read_to_string(here("beeclust.toml")).unwrap();
    let cases = [
        (
            "wait_on_site = 600",
            "wait_on_site = -1",
            "controller.params.wait_on_site = -1",
        ),
        (
            "turn_max = 40",
            "turn_max = 2.5",
            "controller.params.turn_max = 2.5",
        ),
        ("turn_max = 40", "turn = 40", "controller.params.turn = 40"),
        (
            "name = \"beeclust\"",
            "name = \"beeclust2\"",
            "controller.name = \"beeclust2\"",
        ),
    ];
    for (from, to, message) in cases {
        let path = dir.join("s.toml");
        std::fs::write(&path, scenario.replace(from, to)).unwrap();
        let out = roost(&["run", "--scenario", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{to}: {err}");
        assert!(err.contains(message), "{to}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_of_it_renders_and_records() {
    let dir = scratch("render");
    let scenario = here("beeclust.toml");
    let gif = dir.join("bee.gif");
    roost_ok(&[
        "render",
        "--scenario",
        scenario.to_str().unwrap(),
        "--set",
        "ticks=300",
        "--out",
        gif.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&gif).unwrap();
    assert!(
        bytes.starts_with(b"GIF89a") && bytes.len() > 1000,
        "{} bytes",
        bytes.len()
    );
    let rec = dir.join("bee.rec");
    roost_ok(&[
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--set",
        "ticks=300",
        "--record",
        rec.to_str().unwrap(),
    ]);
    assert!(std::fs::metadata(&rec).unwrap().len() > 1000);
    let _ = std::fs::remove_dir_all(&dir);
}
