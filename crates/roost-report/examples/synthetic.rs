//! Times the report of a synthetic study of the paper's full size (19,800
//! runs with their time courses), from a results store written through
//! roost-sweep's store API, so that reading the store is timed too:
//!
//! `cargo run --release -p roost-report --example synthetic -- OUT [REPLICATES]`
//!
//! writes OUT/roost.sqlite once (reused if present) and OUT/report/.

use std::path::Path;
use std::time::Instant;

use roost_core::{Experiment, Profile};
use roost_input::plan::Plan;
use roost_report::synthetic::{run, Spec};
use roost_report::{build_report, load, ReportOptions};
use roost_store::{CellRow, RunRow, Store, SweepInfo};

fn write_store(path: &Path, replicates: u32) {
    let mut plan_text = Plan::preset("paper", Profile::Paper).unwrap().to_toml();
    plan_text = plan_text.replace("replicates = 200", &format!("replicates = {replicates}"));
    let plan = Plan::from_toml_str(&plan_text).unwrap();
    let info = SweepInfo {
        plan_toml: plan.to_toml(),
        plan_hash: plan.hash(),
        roost_version: "synthetic".into(),
        git_commit: None,
        master_seed: 1,
        total_runs: plan.total_runs(),
        created_at: roost_store::now_rfc3339(),
        command: "synthetic example".into(),
    };
    let specs = plan.cells();
    let cells: Vec<CellRow> = specs.iter().map(roost_sweep::cell_row).collect();
    let mut store = Store::open_or_create(path, &info, &cells).unwrap();
    let spec = Spec {
        replicates,
        ticks: 100_000,
        sample_every: 100,
        series: true,
        seed: 7,
    };
    for c in &specs {
        let arena = match c.arena.as_deref() {
            Some("I") => Experiment::I,
            Some("II") => Experiment::II,
            _ => Experiment::III,
        };
        for rep in 0..replicates {
            let id = c.index as u64 * u64::from(replicates) + u64::from(rep);
            let (r, series) = run(arena, c.robots, c.informed, id, &spec);
            let row = RunRow {
                run_id: id,
                cell: c.key.clone(),
                arena: c.arena.clone(),
                robots: c.robots,
                informed: c.informed,
                informed_count: c.informed_count,
                profile: c.profile.clone(),
                replicate: rep,
                seed: id,
                ticks: r.ticks,
                sample_every: r.sample_every,
                params: c.params.clone(),
                phi_b: r.phi_b,
                phi_w: r.phi_w,
                first_tick_over_90: r.first_tick_over_90,
                final_counts: r.final_counts,
                site_kinds: r.site_kinds,
                kinds: r.kinds,
                winner: r.winner,
                wall_seconds: 0.0,
                metrics: Vec::new(),
            };
            store
                .insert_run(&row, &format!("{};rep={rep}", c.key), &series)
                .unwrap();
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let out = args.next().unwrap_or_else(|| "roost-out/synthetic".into());
    let replicates: u32 = args.next().map_or(200, |s| s.parse().expect("REPLICATES"));
    let out = Path::new(&out);
    let store = out.join("roost.sqlite");
    if !store.exists() {
        let t = Instant::now();
        write_store(&store, replicates);
        println!(
            "wrote {} in {:.1} s",
            store.display(),
            t.elapsed().as_secs_f64()
        );
    }
    let opts = ReportOptions {
        command: "synthetic example".into(),
        ..ReportOptions::default()
    };
    let t = Instant::now();
    let study = load(
        &store,
        opts.time_course_arena,
        opts.time_course_robots,
        &opts.time_course_rhos,
    )
    .expect("load");
    let loaded = t.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let summary = build_report(&study, &out.join("report"), &opts).expect("report");
    println!(
        "{} runs ({} time courses): store read in {:.2} s, report built in {:.2} s, total {:.2} s; {} files",
        study.runs.len(),
        study.series.len(),
        loaded,
        t2.elapsed().as_secs_f64(),
        t.elapsed().as_secs_f64(),
        summary.files.len()
    );
}
