//! Integration tests of the report: golden tables of a small fixed store
//! (built through roost-sweep's public store API, so it follows the store's
//! schema but not the simulator), figure files (PNG size and content, SVG
//! well-formedness), links of the HTML page, and bad input.
//!
//! `ROOST_BLESS=1 cargo test -p roost-report` rewrites the golden file and
//! the fixture stores in `tests/data/`.

use std::path::{Path, PathBuf};

use roost_core::metrics::Series;
use roost_input::plan::Plan;
use roost_report::{build_report, load, ReportOptions};
use roost_store::{sample_ticks, CellRow, RunRow, Store, SweepInfo};

const PLAN: &str = r#"version = 1
name = "fixture"
master_seed = 1
replicates = 4
[base]
robots = 20
ticks = 300
sample_every = 100
[axes]
arena = ["I", "II"]
informed = [0.0, 0.5]
"#;

/// Final counts of the fixture runs per cell index (plan order: I/0,
/// I/0.5, II/0, II/0.5). Cell II/0 has 2 of 4 runs and II/0.5 none, so the
/// report must list both as missing. Chosen so that every table cell can
/// be checked by hand: e.g. I/0 has one > 90 % run on black (19/20), one on
/// white (20/20), and two below (10/20, and 18/20 = exactly 90 %).
fn fixture_counts() -> Vec<Vec<Vec<u32>>> {
    vec![
        vec![vec![19, 0], vec![0, 20], vec![10, 5], vec![18, 1]],
        vec![vec![20, 0], vec![19, 1], vec![17, 0], vec![20, 0]],
        vec![vec![0, 15, 2], vec![19, 0, 0]],
        vec![],
    ]
}

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn bless() -> bool {
    std::env::var_os("ROOST_BLESS").is_some_and(|v| v == "1")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("roost-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes a store of the fixture plan with the given runs per cell.
fn write_store(path: &Path, counts: &[Vec<Vec<u32>>]) {
    write_plan_store(path, PLAN, counts)
}

/// Writes a store of `plan_text` with the given runs per cell.
fn write_plan_store(path: &Path, plan_text: &str, counts: &[Vec<Vec<u32>>]) {
    let _ = std::fs::remove_file(path);
    let plan = Plan::from_toml_str(plan_text).unwrap();
    let info = SweepInfo {
        plan_toml: plan.to_toml(),
        plan_hash: plan.hash(),
        roost_version: "0.1.0".into(),
        git_commit: None,
        master_seed: plan.master_seed,
        total_runs: plan.total_runs(),
        created_at: "2025-01-01T00:00:00Z".into(),
        command: "fixture (crates/roost-report/tests/report.rs)".into(),
    };
    let specs = plan.cells();
    let cells: Vec<CellRow> = specs.iter().map(roost_sweep::cell_row).collect();
    let mut store = Store::open_or_create(path, &info, &cells).unwrap();
    for (c, runs) in specs.iter().zip(counts) {
        let site_kinds = c.scenario.arena.site_kinds();
        let names: Vec<String> = (0..site_kinds.len())
            .map(|k| c.scenario.arena.kind_name(k).to_string())
            .collect();
        for (rep, fc) in runs.iter().enumerate() {
            let run_id = c.index as u64 * u64::from(plan.replicates) + rep as u64;
            let (phi_b, phi_w) =
                roost_core::metrics::phis(fc, &site_kinds, &c.scenario.arena.kinds, c.robots);
            let (kinds, winner) = roost_store::default_kind_stats(fc, &names, c.robots);
            // A time course that grows linearly to the final counts.
            let mut series = Series::new(fc.len());
            let ticks = sample_ticks(300, 100);
            let mut first = None;
            for (s, &t) in ticks.iter().enumerate() {
                let f = (s + 1) as f64 / ticks.len() as f64;
                let now: Vec<u32> = fc
                    .iter()
                    .map(|&n| (f64::from(n) * f).floor() as u32)
                    .collect();
                if first.is_none() && roost_core::metrics::over_90(&now, c.robots) {
                    first = Some(t);
                }
                series.push(t, &now);
            }
            let row = RunRow {
                run_id,
                cell: c.key.clone(),
                arena: c.arena.clone(),
                robots: c.robots,
                informed: c.informed,
                informed_count: c.informed_count,
                profile: c.profile.clone(),
                replicate: rep as u32,
                seed: run_id + 1,
                ticks: 300,
                sample_every: 100,
                params: c.params.clone(),
                phi_b,
                phi_w,
                first_tick_over_90: first,
                final_counts: fc.clone(),
                site_kinds: names.clone(),
                kinds,
                winner,
                wall_seconds: 0.0,
                metrics: Vec::new(),
            };
            store
                .insert_run(&row, &format!("{};rep={rep}", c.key), &series)
                .unwrap();
        }
    }
}

/// The committed fixture stores (rewritten with ROOST_BLESS=1), written
/// once per test process: tests run in parallel and must not write the
/// same SQLite file at once.
fn fixtures() -> &'static (PathBuf, PathBuf) {
    static F: std::sync::OnceLock<(PathBuf, PathBuf)> = std::sync::OnceLock::new();
    F.get_or_init(|| {
        let small = data_dir().join("small.sqlite");
        let empty = data_dir().join("empty.sqlite");
        if bless() || !small.exists() {
            write_store(&small, &fixture_counts());
        }
        if bless() || !empty.exists() {
            write_store(&empty, &[]);
        }
        for f in [&small, &empty] {
            for ext in ["sqlite-wal", "sqlite-shm"] {
                let _ = std::fs::remove_file(f.with_extension(ext));
            }
        }
        (small, empty)
    })
}

/// A private copy of a fixture: SQLite readers create `-wal`/`-shm` files
/// beside the database, which must not litter `tests/data/`.
fn copy_of(src: &Path, test: &str) -> PathBuf {
    let dst = tmp(&format!("store-{test}")).join(src.file_name().unwrap());
    std::fs::copy(src, &dst).unwrap();
    dst
}

fn small_store(test: &str) -> PathBuf {
    copy_of(&fixtures().0, test)
}

fn empty_store(test: &str) -> PathBuf {
    copy_of(&fixtures().1, test)
}

fn opts() -> ReportOptions {
    ReportOptions {
        time_course_arena: roost_core::Experiment::I,
        time_course_robots: 20,
        time_course_rhos: vec![0.0, 0.5],
        command: "roost report (test)".into(),
        ode: None,
        confront: None,
    }
}

/// Line diff good enough to read a golden mismatch.
fn diff(want: &str, got: &str) -> String {
    let (w, g): (Vec<&str>, Vec<&str>) = (want.lines().collect(), got.lines().collect());
    let mut out = String::new();
    for i in 0..w.len().max(g.len()) {
        let (a, b) = (w.get(i), g.get(i));
        if a != b {
            out.push_str(&format!(
                "line {}:\n- {}\n+ {}\n",
                i + 1,
                a.unwrap_or(&"<none>"),
                b.unwrap_or(&"<none>")
            ));
        }
    }
    out
}

fn golden(name: &str, got: &str) {
    let path = data_dir().join(name);
    if bless() {
        std::fs::write(&path, got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path)
        .unwrap_or_else(|_| panic!("{} missing: run with ROOST_BLESS=1", path.display()));
    assert!(
        want == got,
        "{} differs (- golden, + now); ROOST_BLESS=1 regenerates it if the change is intended:\n{}",
        path.display(),
        diff(&want, got)
    );
}

#[test]
fn tables_of_the_small_store_match_the_golden_file() {
    let study = load(
        &small_store("golden"),
        roost_core::Experiment::I,
        20,
        &[0.0, 0.5],
    )
    .unwrap();
    assert_eq!(study.runs.len(), 10);
    let out = tmp("golden");
    let s = build_report(&study, &out, &opts()).unwrap();
    let text = std::fs::read_to_string(out.join("tables.txt")).unwrap();
    golden("small-tables.txt", &text);
    // Hand checks of the golden numbers, so that blessing cannot hide a bug.
    let cons = std::fs::read_to_string(out.join("data/arena-I-consensus.csv")).unwrap();
    assert!(cons.contains("\n20,4,1,1,2,50.0,15.0,85.0\n"), "{cons}");
    let acc = std::fs::read_to_string(out.join("data/arena-I-accuracy.csv")).unwrap();
    // rho 0.5: Phi_b > 0.9 in 3/4 (17/20 is not), > 0.8 in 4/4.
    assert!(
        acc.contains("\n20,0.5,4,4,75.0,30.1,95.4,100.0,51.0,100.0\n"),
        "{acc}"
    );
    let missing: Vec<String> = s
        .missing_cells
        .iter()
        .map(|m| format!("{} {}/{}", m.0.label(), m.1, m.2))
        .collect();
    assert_eq!(
        missing,
        [
            "arena II, N = 20, rho_I = 0 2/4",
            "arena II, N = 20, rho_I = 0.5 0/4"
        ]
    );
    let html = std::fs::read_to_string(&s.index).unwrap();
    assert!(
        html.contains("arena II, N = 20, rho_I = 0.5 (0/4 runs)"),
        "the page lists the missing cells"
    );
}

/// Width and height from a PNG's IHDR, and whether the image has more than
/// one colour (decoded).
fn png_info(path: &Path) -> (u32, u32, bool) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let px = info.color_type.samples();
    let data = &buf[..info.buffer_size()];
    let first = &data[..px];
    let varied = data.chunks_exact(px).filter(|p| *p != first).count();
    // A figure has axes, text and marks: far more than a handful of pixels.
    (info.width, info.height, varied > 1000)
}

/// Minimal XML well-formedness: every tag closes in order, attributes are
/// quoted, and text holds no stray '<'. Enough to catch a truncated or
/// garbled SVG without an XML crate.
fn check_xml(text: &str) -> Result<(), String> {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = text;
    let mut root_seen = false;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        let end = rest.find('>').ok_or("unterminated tag")?;
        let tag = &rest[..end];
        rest = &rest[end + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let open = stack
                .pop()
                .ok_or(format!("</{name}> without an opening tag"))?;
            if open != name.trim() {
                return Err(format!("<{open}> closed by </{name}>"));
            }
            continue;
        }
        let self_closing = tag.ends_with('/');
        let body = tag.trim_end_matches('/');
        let name = body
            .split_whitespace()
            .next()
            .ok_or("empty tag")?
            .to_string();
        if body.matches('"').count() % 2 != 0 {
            return Err(format!("unbalanced quotes in <{name}>"));
        }
        if stack.is_empty() {
            if root_seen {
                return Err("more than one root element".into());
            }
            root_seen = true;
        }
        if !self_closing {
            stack.push(name);
        }
    }
    if let Some(open) = stack.pop() {
        return Err(format!("<{open}> never closed"));
    }
    root_seen.then_some(()).ok_or("no element".into())
}

#[test]
fn the_xml_check_catches_broken_files() {
    assert!(check_xml("<svg a=\"1\"><g><path d=\"M0\"/></g></svg>").is_ok());
    assert!(check_xml("<svg><g></svg>").is_err());
    assert!(check_xml("<svg><g>").is_err());
    assert!(check_xml("<svg a=\"1></svg>").is_err());
}

#[test]
fn figures_exist_with_their_size_and_are_not_blank() {
    let study = load(
        &small_store("figures"),
        roost_core::Experiment::I,
        20,
        &[0.0, 0.5],
    )
    .unwrap();
    let out = tmp("figures");
    let s = build_report(&study, &out, &opts()).unwrap();
    let mut pngs = 0;
    for f in &s.files {
        match f.extension().and_then(|e| e.to_str()) {
            Some("png") => {
                pngs += 1;
                let (w, h, varied) = png_info(f);
                let name = f.file_name().unwrap().to_string_lossy();
                let want = if name.starts_with("time-course") {
                    roost_report::figures::COURSE_SIZE
                } else {
                    roost_report::figures::PANELS_SIZE
                };
                assert_eq!((w, h), want, "{name}");
                assert!(varied, "{name} is blank");
            }
            Some("svg") => {
                let text = std::fs::read_to_string(f).unwrap();
                check_xml(&text).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                assert!(text.contains("<svg"), "{}", f.display());
            }
            _ => {}
        }
    }
    // Arenas I and II (figures 1, 2) and the time course.
    assert_eq!(pngs, 5);
}

#[test]
fn the_page_references_only_files_that_exist() {
    let study = load(
        &small_store("links"),
        roost_core::Experiment::I,
        20,
        &[0.0, 0.5],
    )
    .unwrap();
    let out = tmp("links");
    let s = build_report(&study, &out, &opts()).unwrap();
    let html = std::fs::read_to_string(&s.index).unwrap();
    check_xml(&html).unwrap_or_else(|e| panic!("index.html: {e}"));
    let mut n = 0;
    for attr in ["href=\"", "src=\""] {
        for part in html.split(attr).skip(1) {
            let target = &part[..part.find('"').unwrap()];
            assert!(!target.contains("://"), "no network references: {target}");
            assert!(
                out.join(target).is_file(),
                "index.html references a missing file: {target}"
            );
            n += 1;
        }
    }
    assert!(n >= 15, "{n} references");
}

#[test]
fn an_empty_store_gives_an_empty_report_listing_every_cell_as_missing() {
    let study = load(
        &empty_store("empty"),
        roost_core::Experiment::I,
        100,
        &[0.1],
    )
    .unwrap();
    assert!(study.runs.is_empty());
    let out = tmp("empty");
    let s = build_report(&study, &out, &ReportOptions::default()).unwrap();
    assert_eq!(s.missing_cells.len(), 4);
    assert!(s
        .checks
        .iter()
        .all(|c| c.verdict == roost_report::Verdict::NoData));
    let html = std::fs::read_to_string(&s.index).unwrap();
    assert!(html.contains("The store holds no finished runs"));
}

#[test]
fn an_unwritable_output_folder_is_an_error_naming_it() {
    let study = roost_report::Study::default();
    let file = tmp("unwritable").join("a-file");
    std::fs::write(&file, "").unwrap();
    let out = file.join("report");
    let e = build_report(&study, &out, &ReportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("a-file"), "{e}");
}

#[test]
fn a_synthetic_study_of_full_size_reports_sensibly() {
    // Small replicate count keeps this fast; the full-size timing is the
    // `synthetic` example.
    let s = roost_report::synthetic::study(&roost_report::synthetic::Spec {
        replicates: 20,
        ticks: 10_000,
        sample_every: 100,
        series: true,
        seed: 3,
    });
    let out = tmp("synthetic");
    let r = build_report(&s, &out, &ReportOptions::default()).unwrap();
    assert_eq!(r.runs, 1980);
    assert!(r.missing_cells.is_empty());
    assert_eq!(r.checks.len(), 47);
    // The answer first: the summary (its claims and the headline figure)
    // opens the page; the sections follow; the validation in full, the
    // decision rules and the provenance close it.
    let page = std::fs::read_to_string(&r.index).unwrap();
    let at = |needle: &str| {
        page.find(needle)
            .unwrap_or_else(|| panic!("no {needle:?} in the page"))
    };
    let order = [
        "<h2 id=\"summary\">",
        "The published claims",
        "figure 2: Φ_b and Φ_w against ρ_I",
        "<h2>Arena I</h2>",
        "<h2>Time evolution</h2>",
        "<h2 id=\"validation\">",
        "<h3 id=\"rules\">",
        "<h2 id=\"provenance\">",
    ];
    for w in order.windows(2) {
        assert!(at(w[0]) < at(w[1]), "{:?} comes after {:?}", w[0], w[1]);
    }
    // The summary counts each reading apart: 25 checks as stated, 22 as
    // drawn.
    let stated = roost_report::validate::Tally::of(r.checks.iter().filter(|c| !c.is_drawn()));
    let drawn = roost_report::validate::Tally::of(r.checks.iter().filter(|c| c.is_drawn()));
    assert_eq!((stated.total(), drawn.total()), (25, 22));
    assert!(
        page.contains(&format!(
            "as the text states them: {} of 25 reproduced, {} not reproduced",
            stated.reproduced, stated.not_reproduced
        )) && page.contains(&format!(
            "as the figures draw them: {} of 22 reproduced",
            drawn.reproduced
        )),
        "the summary's counts"
    );
}

#[test]
fn cells_that_differ_in_a_parameter_are_never_pooled() {
    // Two cells with the same arena, N and rho_I, differing in controller.a:
    // with a = 1 every run ends all on black, with a = 2.6 none forms a
    // > 90 % aggregate. Pooled, the consensus table would say 4 of 8.
    let plan = r#"version = 1
replicates = 4
[base]
arena = "I"
robots = 20
informed = 0.0
ticks = 300
sample_every = 100
[axes]
"controller.a" = [1.0, 2.6]
"#;
    let d = tmp("variants");
    let store = d.join("variants.sqlite");
    write_plan_store(&store, plan, &[vec![vec![20, 0]; 4], vec![vec![8, 7]; 4]]);
    let study = load(&store, roost_core::Experiment::I, 20, &[0.0]).unwrap();
    assert_eq!(study.variants, ["controller.a=1.0", "controller.a=2.6"]);
    let out = d.join("report");
    build_report(&study, &out, &ReportOptions::default()).unwrap();
    let tables = std::fs::read_to_string(out.join("tables.txt")).unwrap();
    let consensus: Vec<&str> = tables
        .split("\n\n")
        .filter(|t| t.contains("runs with a > 90 % aggregate"))
        .collect();
    assert_eq!(consensus.len(), 2, "{tables}");
    // N, runs, on black, on white, none, share.
    assert!(
        consensus[0].contains("[controller.a=1.0]")
            && consensus[0]
                .contains("20     4                4                0            0       100.0"),
        "{}",
        consensus[0]
    );
    assert!(
        consensus[1].contains("[controller.a=2.6]")
            && consensus[1]
                .contains("20     4                0                0            4         0.0"),
        "{}",
        consensus[1]
    );
    for f in [
        "arena-I-controller.a_1.0-histogram.png",
        "arena-I-controller.a_2.6-boxplot.svg",
    ] {
        assert!(out.join("figures").join(f).exists(), "{f}");
    }
    // The checks are per variant too.
    let validation = std::fs::read_to_string(out.join("data/validation.csv")).unwrap();
    assert!(
        validation.contains("I-a N=20 [controller.a=1.0]")
            && validation.contains("I-a N=20 [controller.a=2.6]")
    );
}

#[test]
fn a_study_of_two_group_axes_gets_heat_maps_a_cell_table_and_no_paper_figures_per_variant() {
    // Nine cells over (rho_A, rho_B) for N = 20, more than eight variants:
    // the study section draws them; the paper figures are left out.
    let plan = r#"version = 1
name = "conflict-test"
replicates = 2
[base]
arena = "I"
robots = 20
ticks = 300
sample_every = 100
groups = [{ name = "A", accepts = ["black"] }, { name = "B", accepts = ["white"] }]
[axes]
"group.A" = [0.0, 0.1, 0.2]
"group.B" = [0.0, 0.1, 0.2]
"#;
    let d = tmp("groups");
    let store = d.join("groups.sqlite");
    // Cell i (A outer, B inner): black wins when A > B, white when B > A,
    // a split otherwise.
    let counts: Vec<Vec<Vec<u32>>> = (0..9)
        .map(|i| {
            let (a, b) = (i / 3, i % 3);
            let c = if a > b {
                vec![19, 1]
            } else if b > a {
                vec![0, 20]
            } else {
                vec![10, 10]
            };
            vec![c; 2]
        })
        .collect();
    write_plan_store(&store, plan, &counts);
    let study = load(&store, roost_core::Experiment::I, 20, &[0.0]).unwrap();
    assert_eq!(study.variants.len(), 9);
    assert!(roost_report::beyond_paper(&study));
    let out = d.join("report");
    build_report(&study, &out, &ReportOptions::default()).unwrap();
    for f in [
        "figures/study-wins-black.svg",
        "figures/study-wins-black.png",
        "figures/study-wins-white.png",
        "figures/study-no-consensus.svg",
        "figures/study-time.png",
        "data/study-wins-black.csv",
        "data/study-cells.csv",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    assert!(!out.join("figures/arena-I-histogram.png").exists());
    let cells = std::fs::read_to_string(out.join("data/study-cells.csv")).unwrap();
    assert_eq!(cells.lines().count(), 1 + 9, "{cells}");
    let black = std::fs::read_to_string(out.join("data/study-wins-black.csv")).unwrap();
    // A = 0.2, B = 0.0: both runs won by black.
    assert!(
        black.lines().any(|l| l.contains(",0.2,0.0,2,2,1.0000,")),
        "{black}"
    );
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("Study: conflict-test"), "the study heading");
    assert!(page.contains("ρ_A") && page.contains("ρ_B"));
}
