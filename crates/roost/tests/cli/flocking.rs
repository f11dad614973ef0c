//! Flocking from the command line: the flocking.argos preset runs from
//! README's command, its JSON carries the flocking metrics, and bad
//! flocking input exits 2 naming the field.

use crate::{roost_cmd, run_ok, scratch};

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

/// The JSON of a `roost` command that must succeed.
fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&run_ok(args)).unwrap()
}

#[test]
fn the_flocking_preset_runs_and_reaches_the_light() {
    let json = json(&[
        "run",
        "--scenario",
        &repo("scenarios/flocking.toml"),
        "--seed",
        "3",
        "--json",
    ]);
    let flock = &json["flock"];
    assert_eq!(json["controller"]["name"], "flocking");
    // flocking.argos's ten robots reach the light in 200 to 250 s in
    // ARGoS (200 runs, tests/data/argos/flocking-N10.jsonl).
    let reach = flock["reach_tick"].as_u64().expect("reached");
    assert!((1500..=2500).contains(&reach), "{reach}");
    assert_eq!(flock["reached"], 0);
    assert!(flock["lights"][0]["distance"].as_f64().unwrap() < 0.5);
    assert_eq!(flock["groups"], 1);
    assert_eq!(flock["series"]["ticks"].as_array().unwrap().len(), 300);
    let cohesion = flock["cohesion"].as_f64().unwrap();
    assert!((0.55..0.8).contains(&cohesion), "{cohesion}");
}

fn bad(name: &str, text: &str, field: &str) {
    let dir = scratch("flocking", name);
    let file = dir.join("s.toml");
    std::fs::write(&file, text).unwrap();
    let out = roost_cmd(&["run", "--scenario", file.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
    assert!(
        stderr.contains(field) && !stderr.contains("panicked"),
        "{name}: {stderr}"
    );
}

const HEAD: &str = "version = 1\nrobots = 10\nticks = 100\n[start]\nkind = \"rect\"\nx_min = 4\ny_min = 4\nx_max = 5\ny_max = 5\n[controller]\nname = \"flocking\"\n";

#[test]
fn bad_flocking_input_exits_2_naming_the_field() {
    bad(
        "sites-no-light",
        &format!("{HEAD}[arena]\nradius = 15\n[[arena.sites]]\ncolour = \"black\"\nx = 0\ny = 0\nradius = 1\n"),
        "arena.lights = none: expected at least one light",
    );
    bad(
        "light-outside",
        &format!("{HEAD}[arena]\nradius = 15\nwalls = false\n[[arena.lights]]\nx = 20\ny = 2.7\n"),
        "arena.lights[0].x",
    );
    bad(
        "camera-zero",
        &format!("{HEAD}[controller.params]\ncamera_aperture = 0\n[arena]\nradius = 15\nwalls = false\n[[arena.lights]]\nx = 8.9\ny = 2.7\n"),
        "controller.params.camera_aperture = 0",
    );
    bad(
        "too-fast",
        &format!("{HEAD}[controller.params]\nmax_speed = 15\n[arena]\nradius = 15\nwalls = false\n[[arena.lights]]\nx = 8.9\ny = 2.7\n"),
        "controller.params.max_speed = 15",
    );
    bad(
        "theta",
        "version = 1\nrobots = 10\ninformed = 0.5\n[arena]\npreset = \"conflict-200\"\n",
        "arena.preset = \"conflict-200\"",
    );
    bad(
        "seen-by",
        &format!("{HEAD}[arena]\nradius = 15\nwalls = false\n[[arena.lights]]\nx = 8.9\ny = 2.7\nseen_by = \"nobody\"\n"),
        "arena.lights[0].seen_by = \"nobody\"",
    );
}

#[test]
fn a_flocking_sweep_compares_with_the_argos_references() {
    let dir = scratch("flocking", "compare");
    let plan = dir.join("plan.toml");
    std::fs::write(
        &plan,
        "version = 1\nname = \"fp\"\nmaster_seed = 1\nreplicates = 40\n[base]\narena = \"flocking\"\ninformed = 1.0\nticks = 3000\nsample_every = 10\n[axes]\nrobots = [10]\n",
    )
    .unwrap();
    let store = dir.join("s.sqlite");
    run_ok(&[
        "sweep",
        "--plan",
        plan.to_str().unwrap(),
        "--store",
        store.to_str().unwrap(),
    ]);
    let text = run_ok(&[
        "compare",
        "--store",
        store.to_str().unwrap(),
        "--reference",
        &repo("tests/data/argos/flocking-N10.jsonl"),
        "--out",
        dir.join("cmp").to_str().unwrap(),
    ]);
    assert!(
        text.contains("flocking-N10") && text.contains("40 / 200"),
        "{text}"
    );
    // The export carries the flocking metrics (and an aggregation
    // store's does not: tests/cli/sweep.rs).
    let runs = dir.join("runs.csv");
    run_ok(&[
        "export",
        "--store",
        store.to_str().unwrap(),
        "--format",
        "csv",
        "--out",
        runs.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&runs).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.contains(",flock_reach_tick,") && header.contains(",flock_cohesion,"),
        "{header}"
    );
    let csv = std::fs::read_to_string(dir.join("cmp/compare-flocking.csv")).unwrap();
    assert!(
        csv.lines().count() == 2 && csv.contains("Δ cohesion"),
        "{csv}"
    );
    // A store without flocking cells is refused, naming the nearest.
    let aggregation = dir.join("a.sqlite");
    let agg_plan = dir.join("agg.toml");
    std::fs::write(
        &agg_plan,
        "version = 1\nname = \"agg\"\nmaster_seed = 1\nreplicates = 1\n[base]\nticks = 50\n[axes]\nrobots = [10]\n",
    )
    .unwrap();
    run_ok(&[
        "sweep",
        "--plan",
        agg_plan.to_str().unwrap(),
        "--store",
        aggregation.to_str().unwrap(),
    ]);
    let out = roost_cmd(&[
        "compare",
        "--store",
        aggregation.to_str().unwrap(),
        "--reference",
        &repo("tests/data/argos/flocking-N10.jsonl"),
    ])
    .output()
    .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("controller: aggregation here, flocking there"),
        "{stderr}"
    );
}

#[test]
fn a_flocking_study_reports_its_metrics_per_cell() {
    let dir = scratch("flocking", "study");
    let plan = dir.join("plan.toml");
    std::fs::write(
        &plan,
        "version = 1\nname = \"fs\"\nmaster_seed = 1\nreplicates = 4\n[base]\narena = \"flocking\"\nticks = 2600\nsample_every = 10\n[axes]\nrobots = [10]\ninformed = [0.0, 1.0]\n",
    )
    .unwrap();
    let out_dir = dir.join("out");
    run_ok(&[
        "study",
        "--plan",
        plan.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(out_dir.join("report/data/study-flocking.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2, "{csv}");
    // Nobody senses the light: nobody reaches it; everybody: all four do.
    assert_eq!(
        (rows[0][1], rows[0][2], rows[0][3]),
        ("0.0", "4", "0.0"),
        "{csv}"
    );
    assert_eq!(
        (rows[1][1], rows[1][2], rows[1][3]),
        ("1.0", "4", "100.0"),
        "{csv}"
    );
}

#[test]
fn the_arena_flag_takes_every_preset_a_plan_takes() {
    // `--arena flocking` is flocking.argos: ten robots, every one sensing
    // the light, the bits of scenarios/flocking.toml.
    let preset = json(&["run", "--arena", "flocking", "--seed", "3", "--json"]);
    let file = json(&[
        "run",
        "--scenario",
        &repo("scenarios/flocking.toml"),
        "--seed",
        "3",
        "--json",
    ]);
    assert_eq!(preset["robots"], 10);
    // The file's light is seen by all, the preset's by the informed, here
    // every robot: the same run.
    for key in ["series", "reach_tick", "centroid", "polarisation"] {
        assert_eq!(preset["flock"][key], file["flock"][key], "{key}");
    }
    // The conflict splits rho_I N = 10 informed robots 6 : 4.
    let conflict = json(&[
        "run",
        "--arena",
        "conflict-60",
        "--robots",
        "20",
        "--informed",
        "0.5",
        "--ticks",
        "200",
        "--json",
    ]);
    assert_eq!(conflict["flock"]["lights"].as_array().unwrap().len(), 2);
    let best_of = json(&["run", "--arena", "best-of-3", "--ticks", "200", "--json"]);
    assert_eq!(best_of["sites"].as_array().unwrap().len(), 3);
    // A bad one exits 2 listing what is accepted.
    let out = roost_cmd(&["run", "--arena", "conflict-200"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--arena") && stderr.contains("\"flocking\", or \"conflict-θ\""),
        "{stderr}"
    );
}
