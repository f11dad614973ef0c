//! `argos-2018` against real ARGoS running the authors' controller, in the
//! CI suite: 100 full-length roost runs (fixed seeds, on two threads) of
//! each committed reference condition at N = 20 (tests/data/argos/,
//! scripts/argos/), compared as `roost compare` does. The suite decides
//! with every test of every condition, and the pooled ones, as one family
//! (Bonferroni at 1 %): the real profile must pass, and two moderate
//! perturbations must fail. A straight step of 1,000 ticks instead of
//! 1,500 is not one: both exceed the arena, and 1,000 roost runs of each
//! differ by under 1 pp in the consensus share (docs/VALIDATION.md §1), so
//! the perturbation on the walk is a step of 150 ticks (1.5 m).

use std::path::Path;

use roost_core::{Experiment, Profile, Scenario};
use roost_report::compare::{comparison_text, family_p, Comparison, Outcome, SIGNIFICANCE};
use roost_report::reference::Reference;

/// The N = 20 reference conditions: file, arena, informed share.
const CONDITIONS: [(&str, Experiment, f64); 7] = [
    ("I-N20-rho0", Experiment::I, 0.0),
    ("I-N20-rho0.2", Experiment::I, 0.2),
    ("I-N20-rho0.5", Experiment::I, 0.5),
    ("sites3-N20-rho0", Experiment::II, 0.0),
    ("sites4-N20-rho0", Experiment::III, 0.0),
    ("sites3-N20-rho0.3", Experiment::II, 0.3),
    ("sites4-N20-rho0.3", Experiment::III, 0.3),
];

/// roost's runs of a scenario, seeds 1..=runs, on two threads.
fn roost_runs(scenario: &Scenario, runs: u64) -> Vec<Outcome> {
    let seeds: Vec<u64> = (1..=runs).collect();
    roost_testkit::on_two_threads(&seeds, |seed| {
        let r = roost_core::run(scenario, seed).unwrap();
        Outcome::new(r.phi_b, r.phi_w, r.first_tick_over_90, r.robots)
    })
}

/// Every condition, roost's scenario changed by `change`, against its
/// reference file.
fn comparisons(label: &str, change: impl Fn(&mut Scenario)) -> Vec<Comparison> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/argos");
    CONDITIONS
        .iter()
        .map(|&(name, arena, informed)| {
            let reference = Reference::read(&data.join(format!("{name}.jsonl"))).unwrap();
            let mut scenario = Scenario::preset(arena, 20, informed, Profile::Argos2018).unwrap();
            // The set-up is the reference's own.
            assert_eq!(
                roost_report::compare::setup_difference(&scenario, &reference.setup),
                None,
                "{name}"
            );
            assert!(
                reference.runs.len() >= 20,
                "{name}: {} reference runs",
                reference.runs.len()
            );
            change(&mut scenario);
            Comparison::new(&reference, label, "argos-2018", roost_runs(&scenario, 100))
        })
        .collect()
}

/// Whether the suite tells the runs apart from the references.
fn told_apart(comparisons: &[Comparison]) -> bool {
    let (p, tests) = family_p(comparisons);
    eprintln!(
        "{}: corrected p = {p:.2e} over {tests} tests",
        comparisons[0].cell
    );
    p < SIGNIFICANCE
}

#[test]
fn argos_2018_is_not_told_apart_from_argos_and_two_moderate_perturbations_are() {
    let real = comparisons("argos-2018", |_| {});
    assert!(
        !told_apart(&real),
        "roost differs from ARGoS:\n{}",
        comparison_text(&real)
    );
    // A leave period of 20 ticks (the paper's, not the code's 2).
    let leave = comparisons("leave period 20", |s| s.params.controller.leave_period = 20);
    assert!(
        told_apart(&leave),
        "a leave period of 20 passed as ARGoS:\n{}",
        comparison_text(&leave)
    );
    // Straight steps of 150 ticks (1.5 m) instead of 1,500.
    let step = comparisons("straight step 150", |s| {
        s.params.controller.step_ticks = 150
    });
    assert!(
        told_apart(&step),
        "straight steps of 150 ticks passed as ARGoS:\n{}",
        comparison_text(&step)
    );
}
