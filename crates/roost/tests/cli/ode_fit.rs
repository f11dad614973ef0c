//! `roost ode fit` and `roost ode compare` on small stores made here by
//! `roost sweep` (a few short runs): the outputs they promise, and the
//! exit status and message of each kind of bad input.

use std::path::{Path, PathBuf};

use crate::roost;

fn tmp(name: &str) -> PathBuf {
    crate::scratch("ode-fit", name)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A store swept from a plan whose `[base]` and `[axes]` are given.
fn store(dir: &Path, base: &str, axes: &str) -> PathBuf {
    let plan = dir.join("plan.toml");
    std::fs::write(
        &plan,
        format!("version = 1\nmaster_seed = 3\nreplicates = 2\n[base]\n{base}\n[axes]\n{axes}\n"),
    )
    .unwrap();
    let store = dir.join("s.sqlite");
    let o = roost(&[
        "sweep",
        "--plan",
        plan.to_str().unwrap(),
        "--store",
        store.to_str().unwrap(),
        "--quiet",
        "--jobs",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    store
}

fn arena_i(dir: &Path) -> PathBuf {
    store(
        dir,
        "arena = \"I\"\nrobots = 20\nticks = 3000\nsample_every = 100",
        "informed = [0.0, 0.5]",
    )
}

#[test]
fn fit_writes_its_fits_figures_and_diagram() {
    let d = tmp("ok");
    let s = arena_i(&d);
    let out = d.join("out");
    let o = roost(&[
        "ode",
        "fit",
        "--store",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--bootstrap",
        "20",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let fits = v["fits"].as_array().unwrap();
    // One condition (N = 20, paper), both routes.
    assert_eq!(fits.len(), 2, "{v}");
    for f in fits {
        assert_eq!(f["robots"], 20);
        assert!(f["fit"]["params"]["mu"].as_f64().unwrap() > 0.0, "{f}");
        assert!(f["nearest_log"].is_array(), "{f}");
    }
    for name in [
        "fits.csv",
        "fits.json",
        "fit-bifurcation.svg",
        "fit-bifurcation.png",
        "fit-courses-N20.svg",
    ] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
}

#[test]
fn fsm_model_and_compare_run_on_a_small_store() {
    let d = tmp("fsm");
    let s = arena_i(&d);
    let out = d.join("fsm");
    let o = roost(&[
        "ode",
        "fit",
        "--model",
        "fsm",
        "--store",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let der = &v["conditions"][0]["derivation"];
    assert!(der["encounter_rate"].as_f64().unwrap() > 0.0, "{der}");
    assert!(out.join("fsm-bifurcation.svg").is_file());
    let cmp = d.join("cmp");
    let o = roost(&[
        "ode",
        "compare",
        "--store",
        s.to_str().unwrap(),
        "--out",
        cmp.to_str().unwrap(),
        "--bootstrap",
        "20",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let models: Vec<&str> = v["comparisons"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["model"].as_str().unwrap())
        .collect();
    assert_eq!(models, ["Amé, time courses", "Amé, final states", "FSM"]);
    assert!(cmp.join("compare-paper.svg").is_file());
}

#[test]
fn a_store_without_arena_i_exits_2_and_says_so() {
    let d = tmp("no-arena-i");
    let s = store(
        &d,
        "arena = \"II\"\nrobots = 20\nticks = 300",
        "informed = [0.0]",
    );
    let cases: [&[&str]; 3] = [&["fit"], &["compare"], &["master", "--arena", "I"]];
    for args in cases {
        let cmd = args[0];
        let out = d.join(cmd);
        let mut all = vec!["ode"];
        all.extend(args);
        all.extend([
            "--store",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let o = roost(&all);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {e}");
        assert!(
            e.contains("no runs in arena I") && e.contains("--store"),
            "{cmd}: {e}"
        );
    }
}

#[test]
fn a_store_without_time_courses_exits_2_and_names_the_other_route() {
    let d = tmp("no-courses");
    // Samples every 1000 ticks in runs of 300: only the final state is kept.
    let s = store(
        &d,
        "arena = \"I\"\nrobots = 20\nticks = 300\nsample_every = 1000",
        "informed = [0.0]",
    );
    let o = roost(&[
        "ode",
        "fit",
        "--route",
        "time-courses",
        "--store",
        s.to_str().unwrap(),
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("time course") && e.contains("--route final-states"),
        "{e}"
    );
    // The final states alone can be fitted.
    let o = roost(&[
        "ode",
        "fit",
        "--route",
        "final-states",
        "--bootstrap",
        "0",
        "--store",
        s.to_str().unwrap(),
        "--out",
        d.join("f").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

#[test]
fn a_fit_that_does_not_converge_exits_1() {
    let d = tmp("no-conv");
    let s = arena_i(&d);
    let o = roost(&[
        "ode",
        "fit",
        "--route",
        "time-courses",
        "--max-iterations",
        "1",
        "--bootstrap",
        "0",
        "--store",
        s.to_str().unwrap(),
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("did not converge"), "{e}");
}

#[test]
fn bad_flags_exit_2_naming_the_flag_and_value() {
    let d = tmp("flags");
    let s = arena_i(&d);
    let st = s.to_str().unwrap();
    let cases: [(&[&str], &str); 4] = [
        (
            &["ode", "fit", "--store", "/nonexistent/x.sqlite"],
            "--store /nonexistent/x.sqlite: no such file",
        ),
        (
            &["ode", "fit", "--store", st, "--horizon", "0"],
            "--horizon 0",
        ),
        (&["ode", "fit", "--store", st, "--mu", "-1"], "--mu"),
        (
            &["ode", "compare", "--store", st, "--gamma", "nan"],
            "--gamma",
        ),
    ];
    for (args, want) in cases {
        let o = roost(args);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(want), "{args:?}: {e:?} lacks {want:?}");
    }
}

#[test]
fn the_report_of_an_arena_i_store_has_the_ode_page() {
    let d = tmp("report");
    let s = arena_i(&d);
    let out = d.join("report");
    let o = roost(&[
        "report",
        "--store",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--ode-bootstrap",
        "20",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        html.contains("ODE models against the simulation (arena I)"),
        "no ODE page"
    );
    assert!(out.join("figures/ode-compare-paper.svg").is_file());
    // The master equation's tables, one row per cell.
    assert!(
        html.contains("Master equation of the FSM models: the targets"),
        "no master equation table"
    );
    assert_eq!(
        html.matches(">FSM, derived<").count(),
        1 + 2,
        "targets row and two cells"
    );
    // --no-ode leaves it out.
    let out2 = d.join("report2");
    let o = roost(&[
        "report",
        "--store",
        s.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
        "--no-ode",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let html = std::fs::read_to_string(out2.join("index.html")).unwrap();
    assert!(!html.contains("ODE models against the simulation"));
}

#[test]
fn master_sets_both_models_against_every_cell_and_writes_its_tables() {
    let d = tmp("master");
    let s = arena_i(&d);
    let out = d.join("out");
    let o = roost(&[
        "ode",
        "master",
        "--store",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--bootstrap",
        "200",
        "--measure",
        "2",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let conds = v["conditions"].as_array().unwrap();
    let names: Vec<(String, String)> = conds
        .iter()
        .map(|c| {
            (
                c["model"].as_str().unwrap().to_string(),
                c["pool"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let want = [
        ("FSM, derived", "mixed"),
        ("FSM, derived", "exact"),
        ("FSM, measured rates", "mixed"),
        ("FSM, measured rates", "exact"),
    ];
    assert_eq!(
        names,
        want.map(|(a, b)| (a.to_string(), b.to_string())).to_vec()
    );
    for c in conds {
        let cells = c["cells"].as_array().unwrap();
        assert_eq!(cells.len(), 2, "{c}");
        for cell in cells {
            // Two runs per cell, each one of them counted.
            assert_eq!(cell["black"]["of"], 2);
            for k in ["black", "white", "consensus"] {
                let p = cell[k]["p"].as_f64().unwrap();
                let m = cell[k]["model"].as_f64().unwrap();
                assert!(
                    (0.0..=1.0).contains(&p) && (0.0..=1.0).contains(&m),
                    "{cell}"
                );
            }
            let d = cell["largest"]["d"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&d), "{cell}");
        }
        // The runs are 300 s long: nobody, model or run, has a median time.
        assert!(cells[0]["model_median"].is_null());
    }
    for f in ["master-cells.csv", "master-targets.csv", "master.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn master_solves_the_three_and_four_site_arenas_and_skips_chains_over_the_limit() {
    let d = tmp("master-sites");
    let s = store(
        &d,
        "robots = 20\nticks = 3000\nsample_every = 100",
        "arena = [\"II\", \"III\"]\ninformed = [0.0, 0.5]",
    );
    let o = roost(&[
        "ode",
        "master",
        "--store",
        s.to_str().unwrap(),
        "--out",
        d.join("out").to_str().unwrap(),
        "--bootstrap",
        "100",
        "--pool",
        "exact",
        "--max-states",
        "5000",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let conds = v["conditions"].as_array().unwrap();
    let names: Vec<&str> = conds
        .iter()
        .map(|c| c["condition"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["arena II, N = 20, paper", "arena III, N = 20, paper"],
        "{v}"
    );
    // Arena II: one black site and two exchangeable white ones, solved;
    // arena III at rho_I = 0.5 has about 66 · 1001 / 4 states: over 5,000.
    let ii = &conds[0];
    assert_eq!(ii["sites"].as_array().unwrap().len(), 3);
    assert!(ii["unsolved"].is_null(), "{ii}");
    assert_eq!(ii["cells"].as_array().unwrap().len(), 2);
    let iii = &conds[1];
    assert!(iii["cells"].as_array().unwrap().is_empty());
    let why = iii["unsolved"].as_str().unwrap();
    assert!(why.contains("states") && why.contains("5000"), "{why}");
    let targets = std::fs::read_to_string(d.join("out/master-targets.csv")).unwrap();
    assert!(targets.contains("not solved"), "{targets}");
}

#[test]
fn master_forecasts_the_arenas_with_their_white_share() {
    let p = |arena: &str| {
        let o = roost(&[
            "ode", "master", "--arena", arena, "--robots", "20", "--pool", "mixed", "--json",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["scenario"]["arena"], arena);
        let f = &v["forecasts"][0];
        (
            f["p_black"].as_f64().unwrap(),
            f["p_white"].as_f64().unwrap(),
            f["states"].as_u64().unwrap(),
        )
    };
    // With no informed robot every site is alike: arena II's two white
    // sites win about twice as often as its black one, arena III is even.
    let (b2, w2, n2) = p("II");
    assert!((w2 / b2 - 2.0).abs() < 0.05 && b2 > 0.2, "{b2} {w2}");
    let (b3, w3, n3) = p("III");
    assert!((w3 - b3).abs() < 1e-9 && b3 > 0.2, "{b3} {w3}");
    // The lumped chains: C(23, 3) / 2 and C(24, 4) / 4, rounded up by the
    // arrangements with equal counts.
    assert!(
        (886..1000).contains(&n2) && (2656..3400).contains(&n3),
        "{n2} {n3}"
    );
    let o = roost(&["ode", "master", "--arena", "I,II"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--arena"), "{}", text(&o.stderr));
}

#[test]
fn master_without_a_store_forecasts_one_scenario_and_refuses_bad_flags() {
    let o = roost(&[
        "ode",
        "master",
        "--robots",
        "20",
        "--informed",
        "0.5",
        "--pool",
        "exact",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let f = &v["forecasts"][0];
    assert_eq!(v["scenario"]["informed_count"], 10);
    // 11 informed counts × the triangle of 10 others: 11 · 66 states.
    assert_eq!(f["states"], 726);
    let (b, w) = (
        f["p_black"].as_f64().unwrap(),
        f["p_white"].as_f64().unwrap(),
    );
    assert!(b > w && b + w <= 1.0 + 1e-9, "{f}");
    for (args, flag) in [
        (
            vec!["--robots", "3000", "--pool", "mixed"],
            "--robots: robots = 3000",
        ),
        (vec!["--informed", "1.5"], "--informed"),
        (vec!["--profile", "argos"], "--profile argos"),
        (vec!["--grid", "0"], "--grid: grid = 0"),
        (vec!["--duration", "-1"], "--duration: duration = -1"),
    ] {
        let mut all = vec!["ode", "master"];
        all.extend(&args);
        let o = roost(&all);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(flag), "{args:?}: {e}");
    }
    let o = roost(&["ode", "master", "--robots", "3000", "--pool", "mixed"]);
    let e = text(&o.stderr);
    assert!(e.contains("4504501 states") && e.contains("MB"), "{e}");
}

#[test]
fn existence_reads_a_resting_start_store_and_refuses_any_other() {
    let d = tmp("existence");
    let s = store(
        &d,
        "arena = \"I\"\nrobots = 20\nticks = 3000\nsample_every = 100\nresting_on = \"white\"",
        "informed = [0.2, 0.6]",
    );
    let out = d.join("out");
    let o = roost(&[
        "ode",
        "existence",
        "--store",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = &v["conditions"][0];
    let cells = c["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 2);
    for cell in cells {
        assert_eq!(cell["runs"], 2);
        let p = cell["models"][0]["survives"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&p), "{cell}");
    }
    // 300 s after a start on white with 16 or 8 non-informed robots there:
    // the white aggregate lasts in runs and model alike.
    assert_eq!(cells[0]["survived"], 2, "{}", cells[0]);
    let models: Vec<&str> = c["models"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["model"].as_str().unwrap())
        .collect();
    assert_eq!(
        models,
        [
            "ODE, FSM, derived",
            "ODE, two-population, FSM, derived",
            "ODE at 300 s, FSM, derived",
            "ODE, two-population at 300 s, FSM, derived",
            "master, FSM, derived, exact"
        ]
    );
    // Integrated from the start on white for the runs' 300 s, both ODEs
    // still hold it at both cells, as the runs do.
    for m in &c["models"].as_array().unwrap()[2..4] {
        assert_eq!(m["bracket"]["last"], 0.6, "{m}");
        assert!(m["bracket"]["next"].is_null(), "{m}");
    }
    for f in [
        "existence-brackets.csv",
        "existence-cells.csv",
        "existence.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // A store whose runs start walking is refused, naming the start.
    let plain = arena_i(&tmp("existence-plain"));
    let o = roost(&[
        "ode",
        "existence",
        "--store",
        plain.to_str().unwrap(),
        "--out",
        d.join("o2").to_str().unwrap(),
    ]);
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("resting_on = \"white\""), "{e}");
}
