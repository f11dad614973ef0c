//! Every fast path, alone or in any company, gives the bits of the plain
//! stepping (docs/FASTPATHS.md).
//!
//! Each case draws, from its own seed, a scenario (either profile or a mix
//! of the two, P_leave and P_stay periods of 1 to 64 ticks, ground noise,
//! message noise and drops, every robot or only the informed counted as
//! neighbours, the authors' rules 3, 4, 2 as a table and 5, one to 2,000
//! robots, best-of-n kinds and
//! informed groups, robots large enough to make the scan query a square,
//! proximity reaches long enough to overflow its list of robots in front,
//! the random-walk variants) and a controller (aggregation, or a second
//! controller written here on the public API), and a random subset of the
//! fast paths; it steps that world and the plain one side by side and
//! compares every robot's pose and broadcast state on every tick, and
//! every controller state at the end. Over the suite, every path must have
//! been taken.
//!
//!     cargo test -p roost-core --features counters --test fastpaths
//!     ROOST_PROPTEST_LONG=1 cargo test -p roost-core --features counters --test fastpaths   # 25 times the cases
//!
//! A failure names its case seed; `ROOST_FASTPATH_CASE=<seed>` reruns that
//! case alone, and with `ROOST_FASTPATH_MINIMISE=1` as well, drops paths
//! one at a time while it still fails and names the smallest set left.

use roost_core::control::{Command, Controller, Io, Sensors};
use roost_core::fastpath::{Counters, FastPath, FastPaths, ALL_PATHS};
use roost_core::params::Params;
use roost_core::rng::Pcg32;
use roost_core::scenario::Group;
use roost_core::Flocking;
use roost_core::{Experiment, Meddle, Motion, Profile, Scenario, State, World};

/// A second controller, on the public API only: walk straight, turn away
/// from obstacles, and on a site with a Stay neighbour in earshot (or by
/// chance), rest for a random time, quiet; a resting robot whose
/// neighbours all fall silent leaves at once, so its quiet subscribes to
/// its RAB neighbourhood. It cruises through its turns (reading nothing)
/// and over the grey floor (while nothing is in its way).
#[derive(Clone, Debug)]
struct Resting {
    rest_chance: f64,
    longest_rest: u32,
}

#[derive(Clone, Debug, PartialEq)]
struct Rester {
    rng: Pcg32,
    /// Turning away from an obstacle until this tick.
    turn_until: u64,
    rest_until: u64,
}

impl Controller for Resting {
    type Robot = Rester;
    const SENSORS: Sensors = Sensors::ALL;

    fn name(&self) -> &str {
        "resting"
    }

    fn robot(&self, _id: u32, rng: Pcg32) -> Rester {
        Rester {
            rng,
            turn_until: 0,
            rest_until: 0,
        }
    }

    fn step(&self, r: &mut Rester, io: &mut Io<'_, '_, Self>) -> Command {
        let tick = io.tick();
        if r.rest_until > tick {
            // Resting: only a silence ends it early.
            if io.stay_messages(1) == 0 {
                r.rest_until = 0;
                return Command::drive(Motion::Forward);
            }
            return Command::quiet_until(r.rest_until).or_rab_change(tick);
        }
        if r.turn_until > tick {
            return Command::cruise_until(Motion::TurnLeft, r.turn_until, Sensors::NONE);
        }
        if io.obstacle() {
            r.turn_until = tick + 1 + u64::from(r.rng.range_inclusive(3, 12));
            return Command::drive(Motion::TurnRight);
        }
        let on_site = io.ground().iter().any(Option::is_some);
        if !on_site {
            let clear = Sensors::PROXIMITY.and(Sensors::GROUND);
            return Command::cruise_until(Motion::Forward, u64::MAX, clear);
        }
        let heard = on_site && io.stay_messages(1) > 0;
        if on_site && (heard || r.rng.chance(self.rest_chance)) {
            let rest = r.rng.range_inclusive(2, self.longest_rest);
            r.rest_until = tick + u64::from(rest);
            if !heard {
                // Resting in silence, it leaves at its next step: a quiet
                // promised on the neighbourhood would be broken.
                return Command::drive(Motion::Still);
            }
            return Command::quiet_until(r.rest_until).or_rab_change(tick);
        }
        Command::drive(Motion::Forward)
    }

    fn broadcast(&self, r: &Rester) -> State {
        if r.rest_until > 0 {
            State::Stay
        } else {
            State::RandomWalk
        }
    }

    fn longest_quiet(&self) -> Option<u32> {
        Some(self.longest_rest)
    }
}

/// One drawn case: the scenario, the seed of its run, the paths on, and
/// whether it runs the second controller.
#[derive(Debug)]
struct Case {
    scenario: Scenario,
    seed: u64,
    paths: FastPaths,
    resting: Option<Resting>,
    /// Ticks between changes made from outside (drags, turns,
    /// tele-operation, re-informing), if any.
    meddle_every: Option<u64>,
}

/// A uniform pick from a slice.
fn pick<T: Copy>(rng: &mut Pcg32, items: &[T]) -> T {
    items[rng.range_inclusive(0, items.len() as u32 - 1) as usize]
}

fn draw(case_seed: u64) -> Case {
    let mut rng = Pcg32::new(case_seed, 0xfa57);
    let large = rng.chance(0.08);
    let n: u32 = if large {
        rng.range_inclusive(500, 2000)
    } else {
        pick(&mut rng, &[1, 2, 5, 12, 20, 35, 60, 120])
    };
    let profile = pick(&mut rng, &[Profile::Paper, Profile::Argos2018]);
    let rho = pick(&mut rng, &[0.0, 0.0, 0.25, 0.5, 1.0]);
    let mut s = if rng.chance(0.2) {
        let k = rng.range_inclusive(2, 4) as usize;
        Scenario::best_of(k, n, rho, profile).unwrap()
    } else {
        let exp = pick(&mut rng, &Experiment::ALL);
        Scenario::preset(exp, n, rho, profile).unwrap()
    };
    // A mix of the profiles: each rule of the controller from either.
    if rng.chance(0.3) {
        let other = match profile {
            Profile::Paper => Params::argos_2018().controller,
            Profile::Argos2018 => Params::paper().controller,
        };
        let c = &mut s.params.controller;
        if rng.coin() {
            c.perception = other.perception;
        }
        if rng.coin() {
            c.obstacle = other.obstacle;
        }
        if rng.coin() {
            c.over_site_walk = other.over_site_walk;
        }
        if rng.coin() {
            c.turn_execution = other.turn_execution;
        }
        if rng.coin() {
            c.step_counter = other.step_counter;
        }
        if rng.coin() {
            c.rejected_site = other.rejected_site;
        }
        if rng.coin() {
            c.turn_end = other.turn_end;
        }
        if rng.coin() {
            c.walk_in_limit = other.walk_in_limit;
        }
    }
    let c = &mut s.params.controller;
    c.leave_period = rng.range_inclusive(1, 64);
    c.stay_period = rng.range_inclusive(1, 64);
    // Quick joins, so that short runs see aggregates form and dissolve.
    c.stay_base = pick(&mut rng, &[c.stay_base, 0.2, 0.5]);
    c.stay_gain = c.stay_gain.min(1.0 - c.stay_base);
    c.b = pick(&mut rng, &[c.b, 0.5, 1.0]);
    if rng.chance(0.25) {
        c.ground_noise = 0.02 + 0.06 * rng.uniform();
    }
    // The exploration strategies.
    c.walk = pick(
        &mut rng,
        &[
            c.walk,
            roost_core::params::Walk::Correlated,
            roost_core::params::Walk::Levy,
        ],
    );
    if c.walk == roost_core::params::Walk::Levy {
        c.levy_mu = 1.2 + 1.8 * rng.uniform();
        c.levy_max_ticks = c.step_ticks.max(2_000);
    }
    if rng.chance(0.15) {
        s.params.rab.distance_noise = 0.1;
    }
    if rng.chance(0.15) {
        s.params.rab.packet_drop = 0.2;
    }
    if rng.chance(0.1) {
        s.params.rab.line_of_sight = false;
    }
    // Long proximity reaches (many robots in front: the scan's list
    // overflows) and large bodies (the scan queries a square).
    if !large && rng.chance(0.12) {
        s.params.robot.proximity_range = 0.5;
        s.params.robot.obstacle_threshold = 0.02;
    }
    if !large && n <= 20 && rng.chance(0.1) {
        s.params.robot.body_radius = 0.26;
    }
    // An informed group on the arena's second kind.
    if rng.chance(0.25) && s.arena.kinds.len() > 1 && rho <= 0.5 {
        s.groups.push(Group {
            name: "g".into(),
            proportion: 0.2,
            accepts: vec![s.arena.kinds[1].name.clone()],
        });
    }
    // The flocking controller (light sensor and camera) in its open arena.
    if !large && rng.chance(0.15) {
        s = Scenario::flocking(n.min(60), rho).unwrap();
    }
    // Every robot in range counted as a neighbour, walkers too (the
    // authors' code of November 2018 to April 2019); drawn from a stream
    // of its own, so that the other draws of each case stay as they were.
    let mut versions = Pcg32::new(case_seed, 29);
    if versions.chance(0.2) {
        s.params.rab.counted = roost_core::params::RabCounted::EveryRobot;
    }
    // The authors' rules 3 and 4 (docs/MODEL.md §8.1).
    if s.controller.name != roost_core::flocking::FLOCKING {
        let integer = versions.coin();
        s.params.controller.law = pick(
            &mut versions,
            &[
                roost_core::params::Law::Exponential,
                roost_core::params::Law::Exponential,
                roost_core::params::Law::Exponential,
                roost_core::params::Law::CorrellMartinoli,
                roost_core::params::Law::Campo {
                    theta: 0.05,
                    rho: 100.0,
                    s: 3,
                    integer,
                },
            ],
        );
    }
    // The versions of 2019 (rule 2 as a table, rule 5, and only informed
    // robots counted), from a stream of their own again.
    let mut later = Pcg32::new(case_seed, 31);
    if later.chance(0.1) {
        // Who counts changes when a robot is re-informed.
        s.params.rab.counted = roost_core::params::RabCounted::InformedStay;
    }
    if s.controller.name != roost_core::flocking::FLOCKING && later.chance(0.25) {
        use roost_core::params::{Law, MemoryScope, RememberAt};
        s.params.controller.law = pick(
            &mut later,
            &[
                Law::RememberedTable {
                    scope: MemoryScope::All,
                },
                Law::RememberedBand {
                    k: 3,
                    scope: MemoryScope::UninformedIfInformed,
                    at: RememberAt::Join,
                    lone_leaves: false,
                },
                Law::RememberedBand {
                    k: 3,
                    scope: MemoryScope::All,
                    at: RememberAt::WalkInEnd,
                    lone_leaves: true,
                },
            ],
        );
    }
    // The plain stepping costs about N² per tick.
    let budget = 3.0e7 / f64::from(n.max(10)).powi(2);
    s.ticks = (budget as u64).clamp(20, 6000);
    s.sample_every = 1;
    // The paths added last (cruising and anchored counts) from a stream of
    // their own, so that the other draws of each case stay as they were.
    let added = [FastPath::Cruise, FastPath::CountAnchors];
    let mut later_paths = Pcg32::new(case_seed, 37);
    let paths = ALL_PATHS
        .into_iter()
        .filter(|path| !added.contains(path))
        .fold(FastPaths::NONE, |p, path| {
            p.with(path, rng.coin() || rng.coin())
        });
    let paths = added.into_iter().fold(paths, |p, path| {
        p.with(path, later_paths.coin() || later_paths.coin())
    });
    let resting = rng.chance(0.25).then(|| Resting {
        rest_chance: pick(&mut rng, &[0.01, 0.1]),
        longest_rest: pick(&mut rng, &[3, 40, 300]),
    });
    let meddle_every = rng
        .chance(0.5)
        .then(|| u64::from(rng.range_inclusive(1, 200)));
    Case {
        scenario: s,
        seed: rng.next_u32().into(),
        paths,
        resting,
        meddle_every,
    }
}

/// Steps the case's world with its paths and with none; returns the
/// counters of the fast world.
fn check(case_seed: u64) -> Counters {
    check_case(case_seed, None)
}

/// [`check`] with only `paths` on.
fn check_with(case_seed: u64, paths: &[FastPath]) -> Counters {
    check_case(case_seed, Some(paths))
}

fn check_case(case_seed: u64, paths: Option<&[FastPath]>) -> Counters {
    let mut case = draw(case_seed);
    if let Some(p) = paths {
        case.paths = p.iter().fold(FastPaths::NONE, |f, &x| f.with(x, true));
    }
    if let Err(e) = case.scenario.validate() {
        panic!("case {case_seed} drew an invalid scenario: {e}");
    }
    let spatial = case.scenario.robots > 1000;
    if case.scenario.controller.name == roost_core::flocking::FLOCKING {
        return compare(&case, case_seed, |s, seed| {
            World::with_controller(s, seed, Flocking::from_scenario(s).unwrap(), spatial).unwrap()
        });
    }
    match &case.resting {
        Some(c) => compare(&case, case_seed, |s, seed| {
            World::with_controller(s, seed, c.clone(), spatial).unwrap()
        }),
        None => compare(&case, case_seed, |s, seed| {
            World::with_controller(s, seed, roost_core::Aggregation::for_scenario(s), spatial)
                .unwrap()
        }),
    }
}

fn compare<C: Controller>(
    case: &Case,
    case_seed: u64,
    make: impl Fn(&Scenario, u64) -> World<C>,
) -> Counters
where
    C::Robot: PartialEq,
{
    let s = &case.scenario;
    let mut fast = make(s, case.seed);
    let mut plain = make(s, case.seed);
    fast.set_fast_paths(case.paths);
    plain.set_fast_paths(FastPaths::NONE);
    let name = fast.controller().name().to_string();
    let at = |tick: u64, what: &str, i: usize| {
        format!(
            "case {case_seed} diverged at tick {tick}, robot {i}: {what} \
             (paths {:?}, controller {}, N = {}; rerun with ROOST_FASTPATH_CASE={case_seed})",
            case.paths
                .list()
                .iter()
                .map(|p| p.name())
                .collect::<Vec<_>>(),
            name,
            s.robots,
        )
    };
    let mut meddling = Pcg32::new(case_seed, 0x3edd);
    let mut driven: Option<usize> = None;
    for tick in 1..=s.ticks {
        if let Some(every) = case.meddle_every {
            if tick % every == 0 {
                let i = meddling.range_inclusive(0, s.robots - 1) as usize;
                let change = match meddling.range_inclusive(0, 4) {
                    // Drag it a little (often off its site), or anywhere.
                    0 => Meddle::Place {
                        x: fast.xs()[i] + 0.3 * (meddling.uniform() - 0.5),
                        y: fast.ys()[i] + 0.3 * (meddling.uniform() - 0.5),
                    },
                    1 => Meddle::Place {
                        x: 8.0 * meddling.uniform() - 4.0,
                        y: 8.0 * meddling.uniform() - 4.0,
                    },
                    2 => Meddle::Heading(7.0 * meddling.uniform()),
                    // Drive one robot at a time, then hand it back.
                    3 => match driven {
                        Some(_) => Meddle::Drive(None),
                        None => {
                            driven = Some(i);
                            Meddle::Drive(Some(Motion::Forward))
                        }
                    },
                    _ => Meddle::Informed(meddling.coin()),
                };
                let i = match change {
                    Meddle::Drive(None) => driven.take().unwrap_or(i),
                    _ => i,
                };
                fast.meddle(i, change);
                plain.meddle(i, change);
            }
        }
        fast.step();
        plain.step();
        let (fh, ph) = (fast.heading_vectors(), plain.heading_vectors());
        for i in 0..fast.len() {
            let same = fast.xs()[i].to_bits() == plain.xs()[i].to_bits()
                && fast.ys()[i].to_bits() == plain.ys()[i].to_bits()
                && fh.0[i].to_bits() == ph.0[i].to_bits()
                && fh.1[i].to_bits() == ph.1[i].to_bits();
            assert!(same, "{}", at(tick, "pose", i));
            assert_eq!(
                fast.states()[i],
                plain.states()[i],
                "{}",
                at(tick, "state", i)
            );
        }
    }
    // A quiet robot's state catches up when it is next stepped: wake every
    // robot in both and step once more, then every state is the same.
    let counters = *fast.counters().expect("a build with the counters feature");
    fast.set_fast_paths(FastPaths::NONE);
    plain.set_fast_paths(FastPaths::NONE);
    fast.step();
    plain.step();
    for i in 0..fast.len() {
        assert!(
            fast.robots()[i] == plain.robots()[i],
            "{}",
            at(s.ticks + 1, "controller state", i)
        );
    }
    counters
}

fn cases() -> (u64, u32) {
    let config = roost_testkit::config(40);
    let seed = match config.rng_seed {
        proptest::test_runner::RngSeed::Fixed(s) => s,
        _ => roost_testkit::DEFAULT_SEED,
    };
    (seed, config.cases)
}

#[test]
fn every_subset_of_fast_paths_gives_the_plain_steppings_bits() {
    if let Some(case) = std::env::var("ROOST_FASTPATH_CASE")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    {
        if std::env::var("ROOST_FASTPATH_MINIMISE").is_ok() {
            let mut on: Vec<FastPath> = draw(case).paths.list();
            let fails =
                |paths: &[FastPath]| std::panic::catch_unwind(|| check_with(case, paths)).is_err();
            let mut i = 0;
            while i < on.len() {
                let mut fewer = on.clone();
                fewer.remove(i);
                if fails(&fewer) {
                    on = fewer;
                } else {
                    i += 1;
                }
            }
            panic!(
                "case {case} fails with the paths {:?} on, and with any one of them off passes",
                on.iter().map(|p| p.name()).collect::<Vec<_>>()
            );
        }
        check(case);
        return;
    }
    let (seed, n) = cases();
    let mut taken = Counters::default();
    let mut mix = Pcg32::new(seed, 17);
    for _ in 0..n {
        let case_seed = u64::from(mix.next_u32()) << 32 | u64::from(mix.next_u32());
        taken.absorb(&check(case_seed));
    }
    // Every path ran somewhere in the suite.
    let never: Vec<&str> = ALL_PATHS
        .iter()
        .filter(|&&p| taken.get(p) == 0)
        .map(|p| p.name())
        .collect();
    assert!(
        never.is_empty(),
        "paths never taken: {never:?} ({n} cases from seed {seed})"
    );
    for p in ALL_PATHS {
        println!("{:>18}: taken {:>12} times", p.name(), taken.get(p));
    }
}

/// The paper's and the authors' profiles with every path on and then each
/// path off in turn: whole aggregating runs, each path counted where it is
/// on and never where it is off.
#[test]
fn each_path_alone_off_changes_no_bit_and_counts_only_when_on() {
    for profile in [Profile::Paper, Profile::Argos2018] {
        let mut s = Scenario::preset(Experiment::I, 30, 0.25, profile).unwrap();
        s.params.controller.stay_base = 0.5;
        s.params.controller.stay_gain = 0.5;
        s.ticks = 20_000;
        let case = |paths: FastPaths| {
            let mut w = World::new(&s, 7).unwrap();
            w.set_fast_paths(paths);
            for _ in 0..s.ticks {
                w.step();
            }
            w
        };
        let all = case(FastPaths::ALL);
        for path in ALL_PATHS {
            let without = case(FastPaths::ALL.with(path, false));
            assert_eq!(without.counters().unwrap().get(path), 0, "{}", path.name());
            // The authors' P_leave period (2 ticks) is too short for a
            // calendar to pay; every other path but the light sensor's and
            // the camera's (aggregation reads neither) is taken in both.
            let taken = all.counters().unwrap().get(path);
            let calendar_off = profile == Profile::Argos2018 && path == FastPath::Calendar;
            let expected = !(calendar_off || FLOCKING_ONLY.contains(&path));
            assert_eq!(
                taken > 0,
                expected,
                "{profile:?}: {} taken {taken} times",
                path.name()
            );
            assert_eq!(all.xs(), without.xs(), "{:?}: {} off", profile, path.name());
            assert_eq!(
                all.states(),
                without.states(),
                "{:?}: {} off",
                profile,
                path.name()
            );
        }
    }
}

/// The paths only the flocking controller's sensors take.
const FLOCKING_ONLY: [FastPath; 2] = [FastPath::LightGrid, FastPath::CameraGrid];

/// The flocking preset with every path on and then each path off in turn:
/// the same bits, the sensors' paths counted only where they are on.
#[test]
fn each_path_alone_off_changes_no_flocking_bit() {
    let mut s = Scenario::flocking(30, 0.5).unwrap();
    s.ticks = 1_500;
    let case = |paths: FastPaths| {
        let c = Flocking::from_scenario(&s).unwrap();
        let mut w = World::with_controller(&s, 3, c, false).unwrap();
        w.set_fast_paths(paths);
        for _ in 0..s.ticks {
            w.step();
        }
        w
    };
    let all = case(FastPaths::ALL);
    for path in FLOCKING_ONLY {
        assert!(all.counters().unwrap().get(path) > 0, "{}", path.name());
    }
    for path in ALL_PATHS {
        let without = case(FastPaths::ALL.with(path, false));
        assert_eq!(without.counters().unwrap().get(path), 0, "{}", path.name());
        assert_eq!(all.xs(), without.xs(), "{} off", path.name());
        assert_eq!(
            all.heading_vectors(),
            without.heading_vectors(),
            "{} off",
            path.name()
        );
    }
    let plain = case(FastPaths::NONE);
    assert_eq!(all.xs(), plain.xs());
}
