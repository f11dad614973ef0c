//! One of the benchmark runs of docs/PERFORMANCE.md, for instruction
//! counts (scripts/check-instructions.py runs each under callgrind):
//!
//!     cargo run --release -p roost-core --example benchmark -- RUN PROFILE
//!
//! RUN is `aggregated` (arena I, N = 100, rho_I = 0, the full 100,000
//! ticks), `walking` (arena II, N = 100, rho_I = 0.5, its first 30,000
//! ticks, before any aggregate forms) or `flocking` (the flocking preset,
//! N = 100, its first 500 ticks); PROFILE is `paper` or `argos-2018`
//! (flocking's controller reads no profile parameter); the seed is 1. It prints the run's outcome with every bit of its
//! proportions, so that a count is only compared between runs that did the
//! same work.
use std::process::ExitCode;

use roost_core::{Experiment, Profile, Scenario};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(profile) = args.get(1).and_then(|p| Profile::from_name(p)) else {
        eprintln!(
            "benchmark: PROFILE = {:?}: expected \"paper\" or \"argos-2018\"",
            args.get(1)
        );
        return ExitCode::from(2);
    };
    let preset = |experiment, informed, ticks| {
        let mut s = Scenario::preset(experiment, 100, informed, profile).expect("a preset");
        s.ticks = ticks;
        s
    };
    let scenario = match args.first().map(String::as_str) {
        Some("aggregated") => preset(Experiment::I, 0.0, 100_000),
        Some("walking") => preset(Experiment::II, 0.5, 30_000),
        Some("flocking") => {
            let mut s = Scenario::flocking(100, 1.0).expect("the flocking preset");
            s.ticks = 500;
            s
        }
        other => {
            eprintln!(
                "benchmark: RUN = {other:?}: expected \"aggregated\", \"walking\" or \"flocking\""
            );
            return ExitCode::from(2);
        }
    };
    let r = roost_core::run(&scenario, 1).expect("a valid preset runs");
    match r.flock.as_ref().and_then(|f| f.samples.last()) {
        Some(last) => println!(
            "centroid {:?} polarisation {:?} cohesion {:?}",
            last.centroid, last.polarisation, last.cohesion
        ),
        None => println!(
            "phi_b {:?} phi_w {:?} counts {:?} first90 {:?}",
            r.phi_b, r.phi_w, r.final_counts, r.first_tick_over_90
        ),
    }
    ExitCode::SUCCESS
}
