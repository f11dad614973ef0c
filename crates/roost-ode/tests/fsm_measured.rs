//! The FSM model's rates (docs/ODE.md §11) against independent measurements
//! in the simulator: a lone robot on the empty arena I, its site entries per
//! second (the encounter rate ν) and the share of its visits to an empty
//! site that end in a join (p_J(0)). Neither measurement uses the model's
//! code; both use only roost-core's World.

use roost_core::{Experiment, Profile, Scenario, State, World};
use roost_ode::fsm::{derive, Options};

/// A lone robot walked for `ticks`: (entries per second per site while in
/// random walk, joins per visit). With `never_stay`, P_stay is 0, so the
/// robot is always a free walker and every entry is a visit.
fn lone_robot(
    profile: Profile,
    robots: u32,
    ticks: u64,
    seed: u64,
    never_stay: bool,
) -> (f64, f64, u64) {
    let mut sc = Scenario::preset(Experiment::I, robots, 0.0, profile).unwrap();
    sc.robots = 1;
    if never_stay {
        sc.params.controller.stay_base = 0.0;
        sc.params.controller.stay_gain = 0.0;
    }
    sc.ticks = ticks;
    let mut w = World::new(&sc, seed).unwrap();
    let mut prev: Option<u16> = None;
    let (mut entries, mut joins) = (0u64, 0u64);
    let mut visiting = false;
    let mut free_ticks = 0u64;
    for _ in 0..ticks {
        let before = w.states()[0];
        w.step();
        let now_state = w.states()[0];
        if before == State::RandomWalk {
            free_ticks += 1;
        }
        let under = w.ground_under(0);
        let site = match sc.params.controller.perception {
            roost_core::params::Perception::AllSensors => (under[0].is_some()
                && under.iter().all(|&k| k == under[0]))
            .then_some(under[0])
            .flatten(),
            roost_core::params::Perception::AnySensor => under.iter().flatten().next().copied(),
        };
        if before == State::RandomWalk
            && now_state == State::RandomWalk
            && site.is_some()
            && prev.is_none()
        {
            entries += 1;
            visiting = true;
        }
        if visiting && now_state == State::Stay {
            joins += 1;
            visiting = false;
        }
        if visiting && site.is_none() {
            visiting = false;
        }
        prev = site;
    }
    let secs = free_ticks as f64 / 10.0;
    (
        entries as f64 / secs / 2.0,
        joins as f64 / entries.max(1) as f64,
        entries,
    )
}

#[test]
fn encounter_rate_matches_a_lone_robot_on_the_empty_arena() {
    // Under `argos-2018` a robot over a site holds its wheel command
    // (`hold-command`): with P_stay = 0 one caught turning there would spin
    // for ever, so that profile is measured with its real P_stay, counting
    // entries per second of random walk.
    for (profile, never_stay) in [(Profile::Paper, true), (Profile::Argos2018, false)] {
        let tol = 0.15;
        let sc = Scenario::preset(Experiment::I, 20, 0.0, profile).unwrap();
        let m = derive(&sc, &Options::default()).unwrap();
        let (measured, _, entries) = lone_robot(profile, 20, 1_500_000, 11, never_stay);
        let nu = m.derivation.encounter_rate;
        eprintln!(
            "{profile:?}: nu derived {nu:.5}/s, measured {measured:.5}/s over {entries} entries"
        );
        assert!(entries > 300, "{profile:?}: only {entries} entries");
        assert!(
            (nu / measured - 1.0).abs() < tol,
            "{profile:?}: derived nu = {nu:.5}/s, measured {measured:.5}/s ({entries} entries)"
        );
    }
}

#[test]
fn join_probability_per_crossing_of_an_empty_site_matches_the_simulator() {
    for profile in [Profile::Paper, Profile::Argos2018] {
        let sc = Scenario::preset(Experiment::I, 20, 0.0, profile).unwrap();
        let m = derive(&sc, &Options::default()).unwrap();
        let pj0 = m.derivation.join[0];
        let (_, measured, visits) = lone_robot(profile, 20, 1_500_000, 5, false);
        // Binomial standard error of the measured share, plus 15 % of the
        // model's value for its approximations (docs/ODE.md §11.3).
        let se = (measured * (1.0 - measured) / visits as f64).sqrt();
        eprintln!("{profile:?}: p_J(0) derived {pj0:.3}, measured {measured:.3} +- {se:.3} over {visits} visits");
        assert!(visits > 200, "{profile:?}: only {visits} visits");
        assert!(
            (pj0 - measured).abs() < 3.0 * se + 0.15 * pj0,
            "{profile:?}: derived p_J(0) = {pj0:.3}, measured {measured:.3} over {visits} visits"
        );
    }
}
