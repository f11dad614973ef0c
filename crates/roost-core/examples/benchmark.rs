//! One of the benchmark runs of docs/PERFORMANCE.md, for instruction
//! counts (scripts/check-instructions.py runs each under callgrind):
//!
//!     cargo run --release -p roost-core --example benchmark -- RUN PROFILE
//!
//! RUN is `aggregated` (arena I, N = 100, rho_I = 0, the full 100,000
//! ticks) or `walking` (arena II, N = 100, rho_I = 0.5, its first 30,000
//! ticks, before any aggregate forms); PROFILE is `paper` or `argos-2018`;
//! the seed is 1. It prints the run's outcome with every bit of its
//! proportions, so that a count is only compared between runs that did the
//! same work.
use std::process::ExitCode;

use roost_core::{Experiment, Profile, Scenario};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (experiment, informed, ticks) = match args.first().map(String::as_str) {
        Some("aggregated") => (Experiment::I, 0.0, 100_000),
        Some("walking") => (Experiment::II, 0.5, 30_000),
        other => {
            eprintln!("benchmark: RUN = {other:?}: expected \"aggregated\" or \"walking\"");
            return ExitCode::from(2);
        }
    };
    let Some(profile) = args.get(1).and_then(|p| Profile::from_name(p)) else {
        eprintln!(
            "benchmark: PROFILE = {:?}: expected \"paper\" or \"argos-2018\"",
            args.get(1)
        );
        return ExitCode::from(2);
    };
    let mut scenario = Scenario::preset(experiment, 100, informed, profile).expect("a preset");
    scenario.ticks = ticks;
    let r = roost_core::run(&scenario, 1).expect("a valid preset runs");
    println!(
        "phi_b {:?} phi_w {:?} counts {:?} first90 {:?}",
        r.phi_b, r.phi_w, r.final_counts, r.first_tick_over_90
    );
    ExitCode::SUCCESS
}
