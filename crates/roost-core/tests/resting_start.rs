//! The resting start (`resting_on`, docs/MODEL.md §4): the robots that
//! accept the named kind start on its first site as if they had just
//! joined it, the others in the start area; after their walk-in the
//! aggregate looks like one the swarm builds itself.

use roost_core::{Experiment, Profile, Scenario, State, World};

fn resting(n: u32, rho: f64, profile: Profile) -> Scenario {
    let mut s = Scenario::preset(Experiment::I, n, rho, profile).unwrap();
    s.resting_on = Some("white".into());
    s
}

/// Robots in Stay on `site`: their count, their mean capped Stay messages
/// and their mean distance to the nearest other one (m).
fn aggregate(w: &World, sc: &Scenario, site: usize) -> (usize, f64, f64) {
    let s = &sc.arena.sites[site];
    let c = &sc.params.controller;
    let (xs, ys) = (w.xs(), w.ys());
    let on: Vec<usize> = (0..w.len())
        .filter(|&i| w.states()[i] == State::Stay && s.contains(xs[i], ys[i]))
        .collect();
    let k = on.len().max(1) as f64;
    let n = on
        .iter()
        .map(|&i| f64::from(c.capped(w.stay_messages_heard(i))))
        .sum::<f64>()
        / k;
    let nearest = |i: usize| {
        on.iter()
            .filter(|&&j| j != i)
            .map(|&j| (xs[i] - xs[j]).hypot(ys[i] - ys[j]))
            .fold(f64::INFINITY, f64::min)
    };
    (on.len(), n, on.iter().map(|&i| nearest(i)).sum::<f64>() / k)
}

#[test]
fn the_accepting_robots_start_on_the_site_the_others_walk_and_nobody_overlaps() {
    let sc = resting(100, 0.3, Profile::Paper);
    let w = World::new(&sc, 5).unwrap();
    let white = &sc.arena.sites[1];
    let r = sc.params.robot.body_radius;
    for i in 0..w.len() {
        let informed = w.ids()[i] < 30;
        let on_white = white.contains(w.xs()[i], w.ys()[i]);
        if informed {
            assert_eq!(w.states()[i], State::RandomWalk, "robot {i}");
        } else {
            assert_eq!(w.states()[i], State::Stay, "robot {i}");
            assert!(on_white, "robot {i} at ({}, {})", w.xs()[i], w.ys()[i]);
        }
        for j in 0..i {
            let d = (w.xs()[i] - w.xs()[j]).hypot(w.ys()[i] - w.ys()[j]);
            assert!(d >= 2.0 * r - 1e-12, "robots {i} and {j} overlap: {d}");
        }
        assert!(w.xs()[i].hypot(w.ys()[i]) <= sc.arena.radius - r + 1e-12);
    }
    // The broadcast is Stay from the first tick: neighbours hear it.
    assert_eq!(aggregate(&w, &sc, 1).0, 70);
    assert!(aggregate(&w, &sc, 1).1 > 5.0);
}

#[test]
fn after_the_walk_in_the_start_looks_like_an_aggregate_the_swarm_builds() {
    // Against the larger aggregate of uninformed runs at the end of 10^4 s
    // (k ≥ 0.75 N), pooled over three seeds each: the start keeps at least
    // 85 % of its robots through the walk-in, and its mean Stay messages
    // and nearest-neighbour distance are within 1 message and 2 cm.
    for profile in [Profile::Paper, Profile::Argos2018] {
        let own_sc = Scenario::preset(Experiment::I, 50, 0.0, profile).unwrap();
        let start_sc = resting(50, 0.0, profile);
        let (mut own, mut start) = (Vec::new(), Vec::new());
        for seed in 1..=6 {
            let mut w = World::new(&own_sc, seed).unwrap();
            for _ in 0..100_000 {
                w.step();
            }
            let (a, b) = (aggregate(&w, &own_sc, 0), aggregate(&w, &own_sc, 1));
            let big = if a.0 >= b.0 { a } else { b };
            if big.0 >= 38 {
                own.push(big);
            }
        }
        for seed in 1..=3 {
            let mut w = World::new(&start_sc, seed).unwrap();
            for _ in 0..300 {
                w.step();
            }
            start.push(aggregate(&w, &start_sc, 1));
        }
        assert!(own.len() >= 2, "{}: {own:?}", profile.name());
        let mean = |v: &[(usize, f64, f64)], f: fn(&(usize, f64, f64)) -> f64| {
            v.iter().map(f).sum::<f64>() / v.len() as f64
        };
        let kept = mean(&start, |a| a.0 as f64);
        assert!(kept >= 0.85 * 50.0, "{}: kept {kept}", profile.name());
        let (n_own, n_start) = (mean(&own, |a| a.1), mean(&start, |a| a.1));
        let (d_own, d_start) = (mean(&own, |a| a.2), mean(&start, |a| a.2));
        assert!(
            (n_own - n_start).abs() <= 1.0,
            "{}: messages {n_start} against {n_own}",
            profile.name()
        );
        assert!(
            (d_own - d_start).abs() <= 0.02,
            "{}: nearest {d_start} against {d_own}",
            profile.name()
        );
    }
}

#[test]
fn a_resting_start_that_cannot_be_built_is_refused_naming_the_field() {
    let mut sc = resting(20, 0.0, Profile::Paper);
    sc.resting_on = Some("red".into());
    let e = sc.validate().unwrap_err().to_string();
    assert!(
        e.contains("resting_on") && e.contains("\"red\"") && e.contains("black, white"),
        "{e}"
    );
    let mut sc = resting(100, 0.0, Profile::Paper);
    sc.arena.sites[1].radius = 0.4;
    let e = World::new(&sc, 1).err().expect("refused").to_string();
    assert!(
        e.contains("resting_on") && e.contains("100 resting robots"),
        "{e}"
    );
}

#[test]
fn the_resting_start_is_a_function_of_the_seed() {
    let sc = resting(50, 0.2, Profile::Argos2018);
    let a = roost_core::run(&sc, 9).unwrap();
    let b = roost_core::run(&sc, 9).unwrap();
    assert_eq!(a.final_counts, b.final_counts);
    assert_eq!(a.phi_w.to_bits(), b.phi_w.to_bits());
}
