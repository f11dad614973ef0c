//! roost's flocking controller against ARGoS's foot-bot flocking example,
//! in the CI suite: roost runs (fixed seeds) of flocking.argos with N = 10
//! and 50 against the committed references (tests/data/argos/flocking-*,
//! scripts/argos/flocking.py), with `roost compare`'s flocking tests. The
//! real controller must keep every difference inside its equivalence
//! margin (docs/VALIDATION.md §4; its time to the light differs from
//! ARGoS's by 2 %, which these sample sizes detect, so the test asks for
//! the margins, not for "no difference"); two perturbations of its
//! parameters, at N = 10, must not.

use std::path::Path;

use roost_core::{ParamValue, Scenario};
use roost_report::flock_compare::{
    flock_setup_difference, flock_table, FlockComparison, FlockOutcome, FlockReference,
};

/// roost's runs of a scenario, seeds 1..=runs, on two threads, and their
/// mean stepping time, s.
fn roost_runs(scenario: &Scenario, runs: u64) -> (Vec<FlockOutcome>, f64) {
    let seeds: Vec<u64> = (1..=runs).collect();
    let out = roost_testkit::on_two_threads(&seeds, |seed| {
        let r = roost_core::run(scenario, seed).unwrap();
        let f = r.flock.as_ref().expect("a run with a light");
        let last = f.last().unwrap();
        let o = FlockOutcome {
            reach_tick: f.reach_tick,
            polarisation: last.polarisation,
            cohesion: last.cohesion,
        };
        (o, r.wall_seconds)
    });
    let seconds = out.iter().map(|o| o.1).sum::<f64>() / out.len() as f64;
    (out.into_iter().map(|(o, _)| o).collect(), seconds)
}

/// roost's runs of each of `conditions` (N, runs), its scenario changed
/// by `change`, against the reference of that N.
fn comparisons(conditions: &[(u32, u64)], change: impl Fn(&mut Scenario)) -> Vec<FlockComparison> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/argos");
    conditions
        .iter()
        .map(|&(robots, runs)| {
            let reference =
                FlockReference::read(&data.join(format!("flocking-N{robots}.jsonl"))).unwrap();
            let mut scenario = Scenario::flocking(robots, 1.0).unwrap();
            scenario.ticks = 3000;
            assert_eq!(
                flock_setup_difference(&scenario, &reference.setup),
                None,
                "N = {robots}"
            );
            assert!(reference.runs.len() >= 40);
            change(&mut scenario);
            let (roost, seconds) = roost_runs(&scenario, runs);
            FlockComparison::new(&reference, "in memory", roost, Some(seconds))
        })
        .collect()
}

fn set(scenario: &mut Scenario, name: &str, value: f64) {
    scenario.controller.params.retain(|p| p.name != name);
    scenario
        .controller
        .params
        .push(roost_core::ControllerParam {
            name: name.into(),
            value: ParamValue::Number(value),
        });
}

#[test]
fn the_flocking_controller_stays_within_the_margins_of_argos_and_perturbations_do_not() {
    let real = comparisons(&[(10, 200), (50, 200)], |_| {});
    println!("{}", flock_table(&real).to_text());
    for c in &real {
        assert_eq!(
            c.tests().outside_margins(),
            Vec::<&str>::new(),
            "{}",
            c.name
        );
    }
    // A target distance of 60 cm instead of 75: a tighter flock.
    let tight = comparisons(&[(10, 200)], |s| set(s, "target_distance", 60.0));
    println!("{}", flock_table(&tight).to_text());
    assert!(tight
        .iter()
        .all(|c| c.tests().outside_margins().contains(&"cohesion")));
    // A top speed of 8 cm/s instead of 10: a slower flock.
    let slow = comparisons(&[(10, 200)], |s| set(s, "max_speed", 8.0));
    println!("{}", flock_table(&slow).to_text());
    assert!(slow.iter().all(|c| !c.tests().outside_margins().is_empty()));
}
