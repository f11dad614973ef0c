//! Builds the report of a synthetic study of the paper's full size (19,800
//! runs, time courses for figure 3) and prints how long each stage took:
//! `cargo run --release -p roost-report --example synthetic -- OUT [REPLICATES]`.

use std::time::Instant;

use roost_report::synthetic::{study, Spec};
use roost_report::{build_report, ReportOptions};

fn main() {
    let mut args = std::env::args().skip(1);
    let out = args.next().unwrap_or_else(|| "roost-out/synthetic".into());
    let replicates: u32 = args.next().map_or(200, |s| s.parse().expect("REPLICATES"));
    let t = Instant::now();
    let s = study(&Spec {
        replicates,
        ticks: 100_000,
        sample_every: 100,
        series: true,
        seed: 7,
    });
    let gen = t.elapsed();
    let t = Instant::now();
    let summary = build_report(
        &s,
        std::path::Path::new(&out),
        &ReportOptions {
            command: "synthetic example".into(),
            ..ReportOptions::default()
        },
    )
    .expect("report");
    println!(
        "{} runs: generated in {:.2} s, report in {:.2} s, {} files, {}",
        s.runs.len(),
        gen.as_secs_f64(),
        t.elapsed().as_secs_f64(),
        summary.files.len(),
        summary.index.display()
    );
}
