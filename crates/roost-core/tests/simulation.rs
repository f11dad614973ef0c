//! Whole-run properties of the simulator: invariants over long runs,
//! bitwise determinism, and the behaviour docs/MODEL.md §3 promises.

use proptest::prelude::*;
use roost_core::scenario::ALL_KINDS;
use roost_core::{max_overlap, OVERLAP_TOLERANCE};
use roost_core::{Colour, Experiment, Profile, Scenario, State, World};

fn preset(exp: Experiment, n: u32, rho: f64, profile: Profile, ticks: u64) -> Scenario {
    let mut s = Scenario::preset(exp, n, rho, profile).unwrap();
    s.ticks = ticks;
    s
}

/// Steps a world and checks every invariant every `every` ticks; returns
/// the number of ticks an informed robot spent in Stay on white (must be 0).
fn check_invariants(scenario: &Scenario, seed: u64, every: u64) {
    let mut world = World::new(scenario, seed).unwrap();
    let n = scenario.robots as usize;
    let r = scenario.params.robot.body_radius;
    let limit = scenario.arena.radius - r + 1e-9;
    let sites = &scenario.arena.sites;
    let site_kinds = world.site_kinds();
    let mut counts = vec![0; sites.len()];
    let mut standing_on_white = vec![false; n];
    for tick in 1..=scenario.ticks {
        world.step();
        // Every tick: an informed robot never stands still on a white site
        // for two ticks running (its walk-in may cross one, since the code's
        // walk-in does not look at colours, and may end there, or turn there
        // to avoid an obstacle; the ground check of the next standing tick
        // sends it away).
        for (i, was) in standing_on_white.iter_mut().enumerate() {
            let (x, y) = (world.xs()[i], world.ys()[i]);
            // On a site of a kind it rejects (white, for the paper's).
            let accepts = world.accepts()[i];
            let on_white = sites
                .iter()
                .any(|s| accepts & (1 << s.kind) == 0 && s.contains(x, y));
            let now = accepts != ALL_KINDS
                && world.states()[i] == State::Stay
                && world.brains()[i].standing()
                && world.brains()[i].wheels == roost_core::Motion::Still
                && on_white;
            assert!(
                !(now && *was),
                "tick {tick}: informed robot {i} standing on white"
            );
            *was = now;
        }
        if tick % every != 0 {
            continue;
        }
        let (hx, hy) = world.heading_vectors();
        for i in 0..n {
            let (x, y) = (world.xs()[i], world.ys()[i]);
            assert!(x.is_finite() && y.is_finite(), "tick {tick}: robot {i} NaN");
            assert!(
                x.hypot(y) <= limit,
                "tick {tick}: robot {i} at radius {} beyond the wall limit {limit}",
                x.hypot(y)
            );
            assert!((hx[i].hypot(hy[i]) - 1.0).abs() < 1e-9, "heading not unit");
        }
        let overlap = max_overlap(world.xs(), world.ys(), r);
        assert!(
            overlap <= OVERLAP_TOLERANCE.max(1e-3),
            "tick {tick}: overlap {overlap} m (seed {seed})"
        );
        let by_state = [State::RandomWalk, State::Stay, State::Leave]
            .map(|s| world.states().iter().filter(|&&t| t == s).count());
        assert_eq!(by_state.iter().sum::<usize>(), n);
        world.site_counts(&mut counts);
        let (b, w) =
            roost_core::metrics::phis(&counts, &site_kinds, &scenario.arena.kinds, scenario.robots);
        assert!(b + w <= 1.0 && b >= 0.0 && w >= 0.0 && b.is_finite());
    }
}

proptest! {
    #![proptest_config(roost_testkit::config(3))]

    #[test]
    fn invariants_hold_in_arena_one(seed in 1u64..u64::MAX, rho in 0.0f64..=1.0) {
        check_invariants(&preset(Experiment::I, 20, rho, Profile::Paper, 30_000), seed, 100);
    }

    #[test]
    fn invariants_hold_in_arena_two(seed in 1u64..u64::MAX, rho in 0.0f64..=1.0) {
        check_invariants(&preset(Experiment::II, 50, rho, Profile::Paper, 15_000), seed, 250);
    }

    #[test]
    fn invariants_hold_in_arena_three(seed in 1u64..u64::MAX, rho in 0.0f64..=1.0) {
        check_invariants(&preset(Experiment::III, 100, rho, Profile::Paper, 8_000), seed, 400);
    }

    #[test]
    fn invariants_hold_with_the_authors_profile(seed in 1u64..u64::MAX, exp in 1u8..=3) {
        let exp = Experiment::from_number(exp).unwrap();
        check_invariants(&preset(exp, 50, 0.5, Profile::Argos2018, 15_000), seed, 250);
    }
}

#[test]
fn same_seed_same_bits_different_seed_different_run() {
    let s = preset(Experiment::I, 20, 0.2, Profile::Paper, 20_000);
    let a = roost_core::run(&s, 42).unwrap();
    let b = roost_core::run(&s, 42).unwrap();
    assert_eq!(a.series, b.series);
    assert_eq!(a.final_counts, b.final_counts);
    assert_eq!(a.first_tick_over_90, b.first_tick_over_90);
    let c = roost_core::run(&s, 43).unwrap();
    assert_ne!(a.series, c.series, "seeds 42 and 43 gave identical series");

    // Bit for bit, positions included.
    let mut w1 = World::new(&s, 7).unwrap();
    let mut w2 = World::new(&s, 7).unwrap();
    for _ in 0..5_000 {
        w1.step();
        w2.step();
    }
    let bits =
        |w: &World| -> Vec<u64> { w.xs().iter().chain(w.ys()).map(|v| v.to_bits()).collect() };
    assert_eq!(bits(&w1), bits(&w2));
}

#[test]
fn parallel_stepping_is_bit_identical_for_any_thread_count() {
    let s = preset(Experiment::I, 30_000, 0.1, Profile::Paper, 60);
    let mut serial = World::new(&s, 5).unwrap();
    let pools: Vec<rayon::ThreadPool> = [2, 3]
        .iter()
        .map(|&t| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
        })
        .collect();
    let mut parallel: Vec<World> = pools.iter().map(|_| World::new(&s, 5).unwrap()).collect();
    for tick in 1..=s.ticks {
        serial.step();
        for (w, pool) in parallel.iter_mut().zip(&pools) {
            w.step_in(pool);
        }
        if tick % 20 == 0 {
            for (w, pool) in parallel.iter().zip(&pools) {
                let threads = pool.current_num_threads();
                for i in 0..w.len() {
                    assert!(
                        w.xs()[i].to_bits() == serial.xs()[i].to_bits()
                            && w.ys()[i].to_bits() == serial.ys()[i].to_bits()
                            && w.states()[i] == serial.states()[i],
                        "diverged at tick {tick} with {threads} threads, robot {i}"
                    );
                }
            }
        }
    }
}

#[test]
fn all_informed_robots_aggregate_on_black() {
    // docs/MODEL.md §3: informed robots never rest on white. With rho_I = 1 in arena
    // I (N = 20), most runs must end with more than 80 % on black.
    let s = preset(Experiment::I, 20, 1.0, Profile::Paper, 100_000);
    let runs = 10;
    let on_black = (1..=runs)
        .filter(|&seed| {
            let r = roost_core::run(&s, seed).unwrap();
            assert_eq!(
                r.phi_w, 0.0,
                "seed {seed}: informed robots aggregated on white"
            );
            r.phi_b > 0.8
        })
        .count();
    assert!(
        on_black >= 7,
        "only {on_black}/{runs} runs ended > 80 % on black"
    );
}

#[test]
fn a_lone_robot_never_stays() {
    // P_leave = 1 for n = 0: a lone robot leaves at its first draw, so it
    // never stands for more than one leave period (its walk-in, which
    // goes on while it is over grey floor, may last longer).
    let mut s = preset(Experiment::I, 1, 0.0, Profile::Paper, 30_000);
    s.arena.radius = 2.0;
    s.arena.sites = vec![roost_core::Site {
        kind: Colour::Black.id(),
        x: 0.0,
        y: 0.0,
        radius: 1.5,
    }];
    let mut world = World::new(&s, 3).unwrap();
    let mut stay_run = 0;
    let mut longest = 0;
    let mut ever = false;
    for _ in 0..s.ticks {
        world.step();
        if world.states()[0] == State::Stay && world.brains()[0].standing() {
            stay_run += 1;
            ever = true;
            longest = longest.max(stay_run);
        } else {
            stay_run = 0;
        }
    }
    assert!(ever, "the robot never stood on a site in 3,000 s");
    let c = &s.params.controller;
    assert!(longest <= c.leave_period, "stayed {longest} ticks alone");
}

#[test]
fn placement_has_no_overlap_and_a_million_robots_place() {
    let s = preset(Experiment::II, 100, 0.0, Profile::Paper, 1);
    let w = World::new(&s, 9).unwrap();
    assert!(max_overlap(w.xs(), w.ys(), s.params.robot.body_radius) <= 0.0);
    let s = preset(Experiment::I, 1_000_000, 0.1, Profile::Paper, 1);
    let w = World::new(&s, 9).unwrap();
    assert_eq!(w.len(), 1_000_000);
    assert_eq!(w.informed().iter().filter(|&&b| b).count(), 100_000);
}

/// Steps a world the fast way and the reference way (brute-force
/// sensing and contacts, no skipped robots, draws decided by counting every
/// message) side by side and demands the same bits.
fn assert_fast_equals_reference(scenario: &Scenario, seed: u64) -> u32 {
    assert_fast_equals_reference_with(scenario, seed, 50, |_, _| {})
}

/// [`assert_fast_equals_reference`] with `meddle` applied to both worlds
/// before each tick (as a viewer user or a Python script would), compared
/// every `every` ticks.
fn assert_fast_equals_reference_with(
    scenario: &Scenario,
    seed: u64,
    every: u64,
    mut meddle: impl FnMut(u64, &mut World),
) -> u32 {
    let mut fast = World::new(scenario, seed).unwrap();
    let mut reference = World::new(scenario, seed).unwrap();
    reference.set_reference(true);
    for tick in 1..=scenario.ticks {
        meddle(tick, &mut fast);
        meddle(tick, &mut reference);
        fast.step();
        reference.step();
        if tick % every == 0 || tick == scenario.ticks {
            for i in 0..fast.len() {
                let same_pose = fast.xs()[i].to_bits() == reference.xs()[i].to_bits()
                    && fast.ys()[i].to_bits() == reference.ys()[i].to_bits()
                    && fast.heading(i).to_bits() == reference.heading(i).to_bits();
                // A standing robot's brain is fast-forwarded to its next draw
                // in the fast stepping, and a skipped robot's brings itself
                // up to date at its next step: brains compare only when
                // moving and current (and all of them at the end).
                let current = !fast.brains()[i].standing() && fast.brains()[i].is_current();
                let same_brain = !current || fast.brains()[i] == reference.brains()[i];
                assert!(
                    same_pose && same_brain && fast.states()[i] == reference.states()[i],
                    "fast and reference stepping diverged at tick {tick}, robot {i} (seed {seed})"
                );
            }
        }
    }
    // Every robot stepped once more, each brain brought up to date.
    fast.set_reference(true);
    fast.step();
    reference.step();
    for i in 0..fast.len() {
        assert!(
            fast.brains()[i] == reference.brains()[i],
            "fast and reference brains differ at the end, robot {i} (seed {seed})"
        );
    }
    let mut a = vec![0; scenario.arena.sites.len()];
    let mut b = a.clone();
    fast.site_counts(&mut a);
    reference.site_counts(&mut b);
    assert_eq!(a, b);
    a.iter().sum()
}

#[test]
fn fast_stepping_equals_reference_stepping_arena_one() {
    for (rho, seed) in [(0.0, 1), (0.2, 2)] {
        let aggregated = assert_fast_equals_reference(
            &preset(Experiment::I, 20, rho, Profile::Paper, 20_000),
            seed,
        );
        // The comparison covered joining, staying and leaving.
        assert!(aggregated >= 10, "only {aggregated} robots aggregated");
    }
}

#[test]
fn fast_stepping_equals_reference_stepping_arena_three_and_authors_profile() {
    assert_fast_equals_reference(&preset(Experiment::III, 50, 0.5, Profile::Paper, 6_000), 3);
    let aggregated = assert_fast_equals_reference(
        &preset(Experiment::II, 20, 0.3, Profile::Argos2018, 12_000),
        4,
    );
    assert!(aggregated > 0);
}

/// Standing robots skip their waiting ticks and their ground checks while
/// nothing but their own wheels could have moved them; dragging, turning,
/// driving and re-informing them must end both skips at once.
#[test]
fn fast_stepping_equals_reference_stepping_when_robots_are_moved_by_hand() {
    for profile in [Profile::Paper, Profile::Argos2018] {
        let s = preset(Experiment::I, 20, 0.0, profile, 30_000);
        // The first robot found standing from tick 2000 on, and when (the
        // same in both worlds, which are the same until then).
        let mut picked: Option<(u64, usize)> = None;
        assert_fast_equals_reference_with(&s, 2, 1, |tick, w| {
            if picked.is_none() && tick >= 2_000 {
                picked = (0..w.len())
                    .find(|&i| w.brains()[i].standing())
                    .map(|i| (tick, i));
            }
            let Some((t0, i)) = picked else { return };
            match tick - t0 {
                0 => w.set_heading(i, 1.0),
                1_000 => w.place(i, w.xs()[i] + 0.3, w.ys()[i]),
                2_000 => w.drive(i, Some(roost_core::Motion::Forward)),
                2_300 => w.drive(i, None),
                3_000 => w.place(i, 0.0, 3.5),
                4_000 => w.set_informed(i, true),
                5_000 => w.set_informed(i, false),
                _ => {}
            }
        });
        let (t0, _) = picked.expect("a robot stood");
        assert!(t0 + 5_000 < s.ticks, "{profile:?}: first stood at {t0}");
    }
}

/// A walk-in that ends on an obstacle, with a zero-tick avoidance turn,
/// leaves an informed robot still over white without a ground check that
/// tick; found by the invariant property test (CI, seed below). The fast
/// stepping skipped its waiting ticks as if its ground were confirmed, so it
/// stood on white until its next P_leave draw; the reference sent it away
/// at once.
#[test]
fn a_walk_in_ended_over_a_rejected_site_is_not_skipped_as_waiting() {
    let s = preset(
        Experiment::II,
        50,
        0.8016279950558621,
        Profile::Paper,
        5_100,
    );
    check_invariants(&s, 1285305931247051184, 100);
    assert_fast_equals_reference(&s, 1285305931247051184);
}

#[test]
fn fast_stepping_equals_reference_stepping_with_a_noisy_channel() {
    let mut s = preset(Experiment::I, 20, 0.1, Profile::Paper, 12_000);
    s.params.rab.packet_drop = 0.2;
    s.params.rab.distance_noise = 0.1;
    s.params.rab.range = 1.5;
    assert_fast_equals_reference(&s, 5);
}

#[test]
fn spatial_storage_layout_gives_the_same_bits_identity_for_identity() {
    let mut s = preset(Experiment::I, 3_000, 0.3, Profile::Paper, 3_000);
    s.params.rab.packet_drop = 0.1; // exercises the identity-keyed noise
    let mut plain = World::with_layout(&s, 11, false).unwrap();
    let mut spatial = World::with_layout(&s, 11, true).unwrap();
    assert!(spatial
        .ids()
        .iter()
        .enumerate()
        .any(|(i, &id)| id as usize != i));
    for tick in 1..=s.ticks {
        plain.step();
        spatial.step();
        if tick % 500 == 0 {
            for (slot, &id) in spatial.ids().iter().enumerate() {
                let id = id as usize;
                assert!(
                    spatial.xs()[slot].to_bits() == plain.xs()[id].to_bits()
                        && spatial.ys()[slot].to_bits() == plain.ys()[id].to_bits()
                        && spatial.states()[slot] == plain.states()[id]
                        && spatial.informed()[slot] == plain.informed()[id],
                    "layouts diverged at tick {tick} for robot {id}"
                );
            }
        }
    }
    let (mut a, mut b) = (vec![0; 2], vec![0; 2]);
    plain.site_counts(&mut a);
    spatial.site_counts(&mut b);
    assert_eq!(a, b);
}

/// Two robots on an empty floor: one driving along +x, one held still,
/// their centres `offset` apart sideways. Returns both centres after each
/// of `ticks` ticks.
fn push_probe(offset: f64, ticks: usize) -> Vec<[(f64, f64); 2]> {
    let mut s = preset(Experiment::I, 2, 0.0, Profile::Argos2018, 1);
    s.arena.sites.clear();
    s.arena.radius = 5.0;
    let mut w = World::new(&s, 1).unwrap();
    w.place(0, -1.0, offset);
    w.set_heading(0, 0.0);
    w.place(1, 0.0, 0.0);
    w.drive(0, Some(roost_core::Motion::Forward));
    w.drive(1, Some(roost_core::Motion::Still));
    (0..ticks)
        .map(|_| {
            w.step();
            [(w.xs()[0], w.ys()[0]), (w.xs()[1], w.ys()[1])]
        })
        .collect()
}

#[test]
fn a_robot_pushes_a_standing_one_at_half_its_speed_as_in_argos() {
    // Measured in ARGoS 3.0.0-beta48 (dynamics2d, two foot-bots, one with
    // wheels at 10 cm/s, one at 0; positions after ticks 120, 200 and 300).
    // ARGoS applies a command one tick later than roost, so roost's tick
    // t − 1 is compared with ARGoS's tick t.
    let head_on = push_probe(0.0, 300);
    for (t, mover, stander) in [
        (120, 0.009_893, 0.179),
        (200, 0.409_893, 0.579),
        (300, 0.909_893, 1.079),
    ] {
        let [(mx, _), (sx, _)] = head_on[t - 2];
        assert!(
            (mx - mover).abs() < 0.01 && (sx - stander).abs() < 0.01,
            "tick {t}: mover {mx}, stander {sx}"
        );
    }
    // A glancing contact (centres 12 cm apart sideways): the mover slides
    // past and shoves the other aside. The sideways displacements agree to
    // 0.1 mm; roost's contacts have no friction, so along x the mover keeps
    // the 2.7 cm that ARGoS's friction (0.7) hands to the other robot.
    let glancing = push_probe(0.12, 200);
    let [(mx, my), (sx, sy)] = glancing[198];
    assert!(
        (my - 0.145_032).abs() < 1e-3 && (sy + 0.025_032).abs() < 1e-3,
        "({my}, {sy})"
    );
    assert!((mx - 0.947_716).abs() < 0.03, "mover x {mx}");
    assert!((sx - 0.041_177).abs() < 0.03, "stander x {sx}");
}

/// A world stepped now on one thread, now on a pool (as the viewer or a
/// Python user may), gives the bits of one stepped on one thread only: the
/// calendar of standing robots that the serial stepping keeps is rebuilt
/// after each parallel tick.
#[test]
fn switching_between_serial_and_parallel_stepping_changes_no_bit() {
    let s = preset(Experiment::I, 10_000, 0.1, Profile::Paper, 600);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut serial = World::new(&s, 8).unwrap();
    let mut mixed = World::new(&s, 8).unwrap();
    for tick in 1..=s.ticks {
        serial.step();
        // Runs of serial ticks of every length from 1 to 6 between
        // parallel ones.
        if tick % 7 < (tick / 7) % 7 {
            mixed.step_in(&pool);
        } else {
            mixed.step();
        }
    }
    let standing = serial.brains().iter().filter(|b| b.standing()).count();
    assert!(
        standing > 100,
        "only {standing} robots stand: the calendar was not exercised"
    );
    for i in 0..serial.len() {
        assert!(
            mixed.xs()[i].to_bits() == serial.xs()[i].to_bits()
                && mixed.ys()[i].to_bits() == serial.ys()[i].to_bits()
                && mixed.states()[i] == serial.states()[i]
                && (serial.brains()[i].standing() || mixed.brains()[i] == serial.brains()[i]),
            "robot {i} diverged"
        );
    }
}
