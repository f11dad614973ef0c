//! The world state of one run and its tick: robots as parallel columns, and
//! the pipeline sensing → control → actuation → contacts → re-binning.
//!
//! Sensing reads the state at the start of tick t (positions, and the states
//! robots broadcast at the end of tick t − 1: the RAB's one tick of latency);
//! control writes each robot's own controller state and wheel command;
//! actuation and contacts then write tick t + 1. No robot reads another's
//! half-updated state, so the order of robots — or the number of threads
//! stepping them — cannot change a single bit.
//!
//! The world is generic over its [`Controller`]: [`World`] alone is the
//! aggregation controller's. What observers see of it, whatever the
//! controller, is its [`Swarm`] (the world dereferences to it). Every
//! change made to a robot from outside (a drag, a new heading,
//! tele-operation, re-informing) goes through [`World::meddle`], which
//! always disturbs the robot: it ends any quiet ([`crate::control`]).

use std::ops::Deref;

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use crate::aggregation::Aggregation;
use crate::calendar::Calendar;
use crate::control::{rab_changed, Command, Controller, Fault, Io, Misstep, Sensors};
use crate::error::ScenarioError;
use crate::fastpath::{Counters, FastPath, FastPaths};
use crate::params::StartArea;
use crate::physics::{self, Contacts};
use crate::poses::{PoseMut, Poses, PosesMut};
use crate::rng::Pcg32;
use crate::scenario::{KindId, KindMask, Scenario, ALL_KINDS};
use crate::sensors::camera::Led;
use crate::sensors::{Near, Optics, SensorConfig, View};
use crate::spatial::{Bins, Grid};
use crate::stamps::{CountCache, StampBins, Stamps};
use crate::state::{Motion, State};
use crate::wheels::{self, Drive};

/// The thread pool large swarms step on: rayon's, or (without the
/// `parallel` feature) a type with no values.
#[cfg(feature = "parallel")]
pub type Pool = rayon::ThreadPool;
/// The thread pool large swarms step on: without the `parallel` feature, a
/// type with no values.
#[cfg(not(feature = "parallel"))]
#[derive(Debug)]
pub enum Pool {}

/// Robots per parallel work item: large enough to amortise scheduling,
/// small enough to balance two to a few dozen threads (a larger item left
/// a 10⁴-robot swarm too few items for two threads).
#[cfg(feature = "parallel")]
const PARALLEL_CHUNK: usize = 512;

/// Swarms at least this large are stored in spatial order.
pub const SPATIAL_LAYOUT_THRESHOLD: usize = 20_000;
/// The run-level stream of the resting start's places.
const RESTING_PURPOSE: u64 = 2;

/// Swarms at least this large step in parallel when a pool is available.
pub const PARALLEL_THRESHOLD: usize = 8_192;

/// What anyone may see of a world, whatever its controller: the scenario,
/// the tick, and the robots' poses, broadcast states and informed groups.
#[derive(Clone, Debug)]
pub struct Swarm {
    scenario: Scenario,
    seed: u64,
    tick: u64,
    /// Centres and headings.
    poses: Poses,
    /// Whether each robot is in an informed group.
    informed: Vec<bool>,
    /// The kinds each robot may rest on ([`ALL_KINDS`] outside every group).
    accepts: Vec<KindMask>,
    /// The identity of the robot stored in each slot: its random stream and
    /// informed group were assigned by identity, and every order that can
    /// matter (contacts, message noise) is taken by identity, so the storage
    /// order is free to follow space.
    ids: Vec<u32>,
    /// States as broadcast at the end of the previous tick.
    broadcast: Vec<State>,
    /// Each robot's beacon LED, as set at the end of the previous tick.
    beacons: Vec<Led>,
    /// The lights each robot senses (bit l: light l).
    light_masks: Vec<u8>,
}

impl Swarm {
    /// The identity of the robot in each slot (`ids()[i] == i` unless the
    /// world was built with the spatial layout).
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }

    /// The scenario being run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The run's seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Ticks stepped so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Number of robots.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether the swarm is empty (never, for a valid scenario).
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// Centre x of every robot, m.
    pub fn xs(&self) -> &[f64] {
        &self.poses.x
    }

    /// Centre y of every robot, m.
    pub fn ys(&self) -> &[f64] {
        &self.poses.y
    }

    /// Heading of robot i, rad in (−pi, pi].
    pub fn heading(&self, i: usize) -> f64 {
        libm::atan2(self.poses.hy[i], self.poses.hx[i])
    }

    /// Heading unit vectors (x components, y components).
    pub fn heading_vectors(&self) -> (&[f64], &[f64]) {
        (&self.poses.hx, &self.poses.hy)
    }

    /// Controller state of every robot (as broadcast this tick).
    pub fn states(&self) -> &[State] {
        &self.broadcast
    }

    /// Each robot's beacon LED ([`Led::Off`] unless its controller lights
    /// it).
    pub fn beacons(&self) -> &[Led] {
        &self.beacons
    }

    /// The lights each robot senses, as bit sets (bit l: light l).
    pub fn light_masks(&self) -> &[u8] {
        &self.light_masks
    }

    /// Which robots are informed (in some informed group).
    pub fn informed(&self) -> &[bool] {
        &self.informed
    }

    /// The kinds each robot may rest on, as bit sets.
    pub fn accepts(&self) -> &[KindMask] {
        &self.accepts
    }

    /// Per-site counts of aggregated robots (docs/MODEL.md §6): in Stay (walk-in
    /// included) with the centre inside the site's disc.
    pub fn site_counts(&self, counts: &mut [u32]) {
        let sites = &self.scenario.arena.sites;
        counts.fill(0);
        for ((&s, &x), &y) in self.broadcast.iter().zip(&self.poses.x).zip(&self.poses.y) {
            if s == State::Stay {
                if let Some(k) = sites.iter().position(|site| site.contains(x, y)) {
                    counts[k] += 1;
                }
            }
        }
    }

    /// The flocking metrics of the current snapshot ([`crate::flock`]),
    /// groups at `range`, computed in identity order (the same bits in
    /// either storage layout).
    pub fn flock_snapshot(&self, range: f64) -> crate::flock::Snapshot {
        let n = self.ids.len();
        let mut by_id = vec![[0.0; 4]; n];
        for (i, &id) in self.ids.iter().enumerate() {
            let p = &self.poses;
            by_id[id as usize] = [p.x[i], p.y[i], p.hx[i], p.hy[i]];
        }
        let col = |k: usize| by_id.iter().map(|r| r[k]).collect::<Vec<f64>>();
        crate::flock::snapshot(
            &col(0),
            &col(1),
            &col(2),
            &col(3),
            &self.scenario.arena.lights,
            range,
        )
    }

    /// The kind of every site, in order.
    pub fn site_kinds(&self) -> Vec<KindId> {
        self.scenario.arena.site_kinds()
    }
}

/// A change made to a robot from outside its controller: by a viewer's
/// user, a Python script or a test. Each disturbs the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Meddle {
    /// Move it to (x, y), clamped inside the wall; overlaps are resolved as
    /// for any move.
    Place {
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
    },
    /// Turn it to a heading, rad.
    Heading(f64),
    /// Override its controller with a fixed wheel command, or hand control
    /// back (`None`): tele-operation.
    Drive(Option<Motion>),
    /// Mark it informed (it accepts what the `informed` shorthand's robots
    /// do, [`Scenario::informed_mask`]) or not (every kind).
    Informed(bool),
}

/// The state of one run.
#[derive(Clone)]
pub struct World<C: Controller = Aggregation> {
    swarm: Swarm,
    controller: C,
    sensors: SensorConfig,
    drive: Drive,
    wall_limit: f64,
    robots: Vec<C::Robot>,
    /// What each robot's control decided this tick.
    slots: Vec<Slot>,
    /// The robots each tick must visit, when stepped on the calling thread
    /// (`None` when the controller's quiet is too short or unbounded for
    /// one to pay).
    calendar: Option<Calendar>,
    /// The longest quiet honoured, ticks (a longer one is woken early).
    longest_quiet: u64,
    /// Whether this tick steps the robots of the calendar only.
    calendar_on: bool,
    /// How many robots were due last tick.
    last_due: usize,
    /// The robots the calendar said were due this tick, in index order.
    due: Vec<u32>,
    /// Commands that override the controller (tele-operation), by slot;
    /// empty until the first.
    driven: Vec<Option<Motion>>,
    any_driven: bool,
    /// The fast paths on.
    paths: FastPaths,
    /// How often each was taken.
    counters: Counters,
    /// The first controller fault, which ends the run.
    fault: Option<Fault>,
    grid: Grid,
    /// Change stamps for reusing message counts; `None` with a noisy
    /// channel.
    stamps: Option<Stamps>,
    /// Robots whose broadcast Stay-ness changed this tick.
    flipped: Vec<u32>,
    /// Scratch for counting messages on the calling thread.
    near: Near,
    moved: Vec<Moved>,
    may_touch: Vec<u32>,
    contacts: Contacts,
    /// A bound on how far any robot has moved since the world began (or
    /// since the bound was last rebased), m: each tick adds the wheels'
    /// step and the farthest push ([`View::travel`]).
    travel: f64,
}

/// A scan's kept room is never more than this, m ([`View::scan_kept`]),
/// so that adding it to the travel invalidates every kept scan.
pub(crate) const MOST_ROOM: f64 = 1.0;

/// The travel at which it is rebased to 0 (every kept scan dropped), so
/// that it stays where rounding is far below the scans' margin.
const TRAVEL_REBASE: f64 = 1e6;

impl Swarm {
    /// The swarm of `scenario` and `seed` at tick 0, before any controller
    /// has stepped: the start that every run of them shares, whatever its
    /// controller (a recording's first frame).
    pub fn start(scenario: &Scenario, seed: u64) -> Result<Swarm, ScenarioError> {
        let spatial = scenario.robots as usize >= SPATIAL_LAYOUT_THRESHOLD;
        Ok(World::with_controller(scenario, seed, Idle, spatial)?.swarm)
    }
}

/// A controller that never moves: the placement of [`Swarm::start`].
#[derive(Clone)]
struct Idle;

impl Controller for Idle {
    type Robot = ();
    const SENSORS: crate::control::Sensors = crate::control::Sensors::NONE;
    fn name(&self) -> &str {
        "idle"
    }
    fn robot(&self, _: u32, _: crate::rng::Pcg32) {}
    fn step(
        &self,
        _: &mut (),
        _: &mut crate::control::Io<'_, '_, Self>,
    ) -> crate::control::Command {
        crate::control::Command::drive(Motion::Still)
    }
    fn broadcast(&self, _: &()) -> State {
        State::RandomWalk
    }
}

impl<C: Controller> Deref for World<C> {
    type Target = Swarm;
    fn deref(&self) -> &Swarm {
        &self.swarm
    }
}

impl World {
    /// Places the swarm (uniform positions without overlap, uniform
    /// headings) and initialises every robot's aggregation controller.
    /// The scenario must be valid. Swarms of [`SPATIAL_LAYOUT_THRESHOLD`]
    /// robots or more are stored in spatial order (see
    /// [`World::with_controller`]).
    pub fn new(scenario: &Scenario, seed: u64) -> Result<World, ScenarioError> {
        let spatial = scenario.robots as usize >= SPATIAL_LAYOUT_THRESHOLD;
        World::with_layout(scenario, seed, spatial)
    }

    /// [`World::new`] with an explicit storage layout.
    pub fn with_layout(
        scenario: &Scenario,
        seed: u64,
        spatial: bool,
    ) -> Result<World, ScenarioError> {
        if scenario.controller.name != crate::registry::AGGREGATION {
            return Err(ScenarioError::Invalid {
                field: "controller.name".into(),
                value: format!("{:?}", scenario.controller.name),
                expected: "aggregation for World::new (run another controller with roost_core::run, or build its World::with_controller)".into(),
            });
        }
        let controller = Aggregation::for_scenario(scenario);
        World::with_controller(scenario, seed, controller, spatial)
    }

    /// The controllers (for inspection and tests).
    pub fn brains(&self) -> &[crate::aggregation::Brain] {
        &self.robots
    }
}

impl<C: Controller> World<C> {
    /// Places the swarm and initialises each robot of `controller`. With
    /// `spatial`, robots are stored in the order of the grid cells they
    /// start in, so that neighbours in space are neighbours in memory: the
    /// difference between cache hits and misses for a million robots. Robot
    /// i of the accessors is then the robot in slot i, whose identity is
    /// `ids()[i]`. Both layouts give the same bits, identity for identity.
    pub fn with_controller(
        scenario: &Scenario,
        seed: u64,
        controller: C,
        spatial: bool,
    ) -> Result<World<C>, ScenarioError> {
        scenario.validate()?;
        let n = scenario.robots as usize;
        let params = &scenario.params;
        let radius = params.robot.body_radius;
        let resting = scenario.resting_robots();
        let mut poses = place_robots(scenario, seed, &resting)?;
        let acceptance = scenario.acceptance();
        // The stamp cells span a count's reach: senders within the range,
        // blockers within a body radius more.
        let (mut grid, tiles) = Grid::tiling(scenario.arena.radius, n, params.rab.range + radius);
        let mut ids: Vec<u32> = (0..n as u32).collect();
        if spatial {
            ids.sort_by_key(|&id| {
                let k = id as usize;
                (grid.cell_index(poses.x[k], poses.y[k]), id)
            });
            poses.permute(&ids);
        }
        grid.rebuild(&poses.x, &poses.y);
        // A ground sensor reaches `ground_reach` from the centre.
        let reach = SensorConfig::new(params).ground_reach;
        let site_reach: Vec<_> = (scenario.arena.sites.iter())
            .map(|s| (s.x, s.y, s.radius + reach))
            .collect();
        grid.mark_far_from(&site_reach);
        let quiet_channel = params.rab.packet_drop == 0.0 && params.rab.distance_noise == 0.0;
        let stamps = quiet_channel.then(|| Stamps::on_grid(&grid, tiles, &poses.x, &poses.y));
        let longest = controller.longest_quiet();
        let robots: Vec<C::Robot> = ids
            .iter()
            .map(|&id| {
                let rng = Pcg32::for_robot(seed, id);
                if resting[id as usize] {
                    controller
                        .resting(id, rng)
                        .ok_or_else(|| ScenarioError::Invalid {
                            field: "resting_on".into(),
                            value: format!("{:?}", scenario.resting_on.as_deref().unwrap_or("")),
                            expected: format!(
                                "no resting start with controller {:?}, which has no resting state",
                                scenario.controller.name
                            ),
                        })
                } else {
                    Ok(controller.robot(id, rng))
                }
            })
            .collect::<Result<_, _>>()?;
        let light_masks = scenario.light_masks();
        let beacons = if C::LEDS {
            robots.iter().map(|r| controller.beacon(r)).collect()
        } else {
            vec![Led::Off; n]
        };
        let broadcast = if resting.contains(&true) {
            robots.iter().map(|r| controller.broadcast(r)).collect()
        } else {
            vec![State::RandomWalk; n]
        };
        Ok(World {
            calendar: longest.and_then(|p| Calendar::new(n, p)),
            longest_quiet: longest.map_or(u64::MAX, u64::from),
            calendar_on: false,
            last_due: n,
            due: Vec::new(),
            stamps,
            flipped: Vec::new(),
            near: Near::new(),
            sensors: SensorConfig::new(params),
            drive: Drive::new(
                params.robot.step_length(),
                params.robot.turn_per_tick(),
                params.robot.wheel_distance,
            ),
            wall_limit: scenario.arena.radius - radius,
            robots,
            controller,
            slots: vec![Slot::default(); n],
            driven: Vec::new(),
            any_driven: false,
            paths: FastPaths::ALL,
            counters: Counters::default(),
            fault: None,
            grid,
            moved: Vec::with_capacity(n),
            may_touch: Vec::new(),
            contacts: Contacts::new(n, radius, scenario.arena.radius - radius),
            travel: 0.0,
            swarm: Swarm {
                informed: ids
                    .iter()
                    .map(|&id| acceptance[id as usize] != ALL_KINDS)
                    .collect(),
                accepts: ids.iter().map(|&id| acceptance[id as usize]).collect(),
                broadcast,
                beacons,
                light_masks: ids.iter().map(|&id| light_masks[id as usize]).collect(),
                ids,
                poses,
                tick: 0,
                seed,
                scenario: scenario.clone(),
            },
        })
    }

    /// What observers see: the scenario, tick, poses and states.
    pub fn swarm(&self) -> &Swarm {
        &self.swarm
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// Each robot's controller state.
    pub fn robots(&self) -> &[C::Robot] {
        &self.robots
    }

    /// The fault that stopped the run, if any: a controller read a sensor
    /// it did not declare. A world with a fault steps no further.
    pub fn fault(&self) -> Option<&Fault> {
        self.fault.as_ref()
    }

    /// Records a fault found outside the world (a controller in another
    /// language returned what the world cannot use): the world steps no
    /// further.
    pub fn set_fault(&mut self, fault: Fault) {
        self.fault.get_or_insert(fault);
    }

    /// How often each fast path was taken so far, in builds that count
    /// them ([`crate::fastpath::COUNTING`]: roost-core's `counters`
    /// feature); `None` in others.
    pub fn counters(&self) -> Option<&Counters> {
        crate::fastpath::COUNTING.then_some(&self.counters)
    }

    /// The fast paths on.
    pub fn fast_paths(&self) -> FastPaths {
        self.paths
    }

    /// Switches fast paths on or off ([`FastPaths::NONE`]: the plain
    /// stepping, every query by brute force, every robot stepped every
    /// tick). Every robot is disturbed. Any set gives the same bits
    /// (tested).
    pub fn set_fast_paths(&mut self, paths: FastPaths) {
        self.paths = paths;
        for k in 0..self.slots.len() {
            self.disturb(k, self.tick);
        }
    }

    /// Switches to (or from) the plain stepping: [`World::set_fast_paths`]
    /// with none (or all).
    pub fn set_reference(&mut self, reference: bool) {
        self.set_fast_paths(if reference {
            FastPaths::NONE
        } else {
            FastPaths::ALL
        });
    }

    /// The sensing snapshot of the current tick.
    pub(crate) fn view(&self) -> View<'_> {
        let sw = &self.swarm;
        View {
            cfg: &self.sensors,
            arena_radius: if sw.scenario.arena.walls {
                sw.scenario.arena.radius
            } else {
                f64::INFINITY
            },
            sites: &sw.scenario.arena.sites,
            kinds: &sw.scenario.arena.kinds,
            x: &sw.poses.x,
            y: &sw.poses.y,
            hx: &sw.poses.hx,
            hy: &sw.poses.hy,
            broadcast: &sw.broadcast,
            informed: &sw.informed,
            ids: &sw.ids,
            grid: &self.grid,
            seed: sw.seed,
            tick: sw.tick,
            paths: self.paths,
            stamps: if self.paths.has(FastPath::CountReuse) {
                self.stamps.as_ref()
            } else {
                None
            },
            separated: self.contacts.cap_hits() == 0,
            optics: Optics {
                lights: &sw.scenario.arena.lights,
                light_masks: &sw.light_masks,
                beacons: &sw.beacons,
            },
            travel: self.travel,
        }
    }

    /// The Stay messages each robot of `which` would hear, among robots at
    /// (`x`, `y`) that broadcast `states`, in this world's arena and with
    /// its RAB settings (range, line of sight, noise at the current tick):
    /// the plain stepping's count, every message counted (found through the
    /// neighbour grid, which gives the same count: tested). For analyses of
    /// constructed layouts (the ODE crate's FSM model); nothing of this
    /// world's robots enters it.
    pub fn stay_counts(&self, x: &[f64], y: &[f64], states: &[State], which: &[usize]) -> Vec<u32> {
        let m = x.len().min(y.len()).min(states.len());
        let (x, y, states) = (&x[..m], &y[..m], &states[..m]);
        let hx = vec![1.0; m];
        let hy = vec![0.0; m];
        let ids: Vec<u32> = (0..m as u32).collect();
        let mut grid = Grid::new(self.swarm.scenario.arena.radius, m);
        grid.rebuild(x, y);
        let view = View {
            x,
            y,
            hx: &hx,
            hy: &hy,
            broadcast: states,
            ids: &ids,
            grid: &grid,
            paths: FastPaths::of(&[FastPath::RabGrid]),
            stamps: None,
            separated: false,
            ..self.view()
        };
        let mut near = Near::new();
        which
            .iter()
            .filter(|&&i| i < m)
            .map(|&i| view.stay_messages(i, u32::MAX, &mut near))
            .collect()
    }

    /// Whether robot i's obstacle test (a front proximity ray above the
    /// threshold) fires in the current snapshot: for analyses of
    /// constructed layouts (the ODE crate's wall geometry).
    pub fn obstacle_ahead(&self, i: usize) -> bool {
        self.view().scan(i, &mut Near::new()).obstacle
    }

    /// The site under each of robot i's ground sensors (`None`: grey), in
    /// the current snapshot.
    pub fn ground_under(&self, i: usize) -> [Option<u16>; 4] {
        self.view().ground_sites(i, &mut Counters::default())
    }

    /// Robot i's 24 proximity readings in the current snapshot.
    pub fn proximity_readings(&self, i: usize) -> [f64; crate::sensors::PROXIMITY_RAYS] {
        self.view().proximity(i)
    }

    /// Robot i's four ground readings in the current snapshot.
    pub fn ground_readings(&self, i: usize) -> [f64; 4] {
        self.view().ground_readings(i, &mut Counters::default())
    }

    /// The slots' identities and the controller, to change: for the
    /// batched controller's commands only (a controller's parameters must
    /// not change under a quiet robot's promise).
    pub(crate) fn ids_and_controller_mut(&mut self) -> (&[u32], &mut C) {
        (&self.swarm.ids, &mut self.controller)
    }

    /// The Stay messages robot i hears in the current snapshot, every
    /// message counted.
    pub fn stay_messages_heard(&self, i: usize) -> u32 {
        self.view().stay_messages(i, u32::MAX, &mut Near::new())
    }

    /// The one entry point for changing a robot from outside its
    /// controller: applies `change` to robot i and disturbs it.
    pub fn meddle(&mut self, i: usize, change: Meddle) {
        let tick = self.swarm.tick;
        match change {
            Meddle::Place { x, y } => {
                let (mut x, mut y) = (x, y);
                physics::clamp_to_wall(&mut x, &mut y, self.wall_limit);
                let poses = &mut self.swarm.poses;
                poses.x[i] = x;
                poses.y[i] = y;
                self.rebin(i, tick);
                self.disturb(i, tick);
                // A jump, which no kept scan allowed for.
                self.travel += 2.0 * MOST_ROOM;
                let moved = [i as u32];
                self.contacts.resolve(
                    &moved,
                    &mut self.swarm.poses,
                    &self.swarm.ids,
                    Some(&self.grid),
                    0.1,
                );
                self.rebin_pushed(tick);
            }
            Meddle::Heading(theta) => {
                self.swarm.poses.hx[i] = libm::cos(theta);
                self.swarm.poses.hy[i] = libm::sin(theta);
                self.disturb(i, tick);
            }
            Meddle::Drive(motion) => {
                if self.driven.is_empty() {
                    self.driven = vec![None; self.slots.len()];
                }
                self.driven[i] = motion;
                // Hand control back at once: a quiet robot must not keep
                // the driven command.
                self.disturb(i, tick);
                self.slots[i].motion = Motion::Still;
                self.slots[i].crowded = true;
                self.slots[i].count = CountCache::default();
                self.any_driven = self.driven.iter().any(Option::is_some);
            }
            Meddle::Informed(informed) => {
                // Whether it counts may change for its neighbours' counts.
                if let Some(stamps) = &mut self.stamps {
                    stamps.flipped(i, tick);
                }
                self.swarm.informed[i] = informed;
                self.swarm.accepts[i] = if informed {
                    self.swarm.scenario.informed_mask()
                } else {
                    ALL_KINDS
                };
                self.disturb(i, tick);
            }
        }
    }

    /// Marks robot i informed or not ([`Meddle::Informed`]).
    pub fn set_informed(&mut self, i: usize, informed: bool) {
        self.meddle(i, Meddle::Informed(informed));
    }

    /// Tele-operates robot i, or hands it back ([`Meddle::Drive`]).
    pub fn drive(&mut self, i: usize, motion: Option<Motion>) {
        self.meddle(i, Meddle::Drive(motion));
    }

    /// Moves robot i to (x, y) ([`Meddle::Place`]).
    pub fn place(&mut self, i: usize, x: f64, y: f64) {
        self.meddle(i, Meddle::Place { x, y });
    }

    /// Turns robot i to heading `theta`, rad ([`Meddle::Heading`]).
    pub fn set_heading(&mut self, i: usize, theta: f64) {
        self.meddle(i, Meddle::Heading(theta));
    }

    /// Re-bins the robots the last contact resolution pushed and disturbs
    /// them: a push ends a quiet.
    fn rebin_pushed(&mut self, next_tick: u64) {
        for n in 0..self.contacts.pushed().len() {
            let k = self.contacts.pushed()[n] as usize;
            self.rebin(k, next_tick);
            self.disturb(k, next_tick);
        }
    }

    /// Re-bins robot k in the grid, and stamps its move as of control
    /// tick `tick`.
    #[inline(always)]
    fn rebin(&mut self, k: usize, tick: u64) {
        let cell = self
            .grid
            .update(k, self.swarm.poses.x[k], self.swarm.poses.y[k]);
        if let Some(stamps) = &mut self.stamps {
            stamps.moved(k, cell, tick);
        }
    }

    /// Robot k is disturbed as of `tick`: it is stepped that tick, told it
    /// was disturbed, and its quiet is over.
    fn disturb(&mut self, k: usize, tick: u64) {
        let slot = &mut self.slots[k];
        if slot.wake >= tick {
            if let Some(calendar) = &mut self.calendar {
                calendar.woken(k as u32);
            }
        }
        slot.wake = 0;
        slot.rab_every = 0;
        slot.disturbed = true;
    }

    /// Advances one tick on the calling thread (nothing, once the world
    /// has a [`World::fault`]).
    pub fn step(&mut self) {
        if self.fault.is_some() {
            return;
        }
        self.control(None);
        self.finish_tick(None);
    }

    /// Advances one tick, sensing and control spread over `pool` for large
    /// swarms. Bit-identical to [`World::step`] for any pool size.
    pub fn step_in(&mut self, pool: &Pool) {
        if self.fault.is_some() {
            return;
        }
        #[cfg(feature = "parallel")]
        if let Some(pool) = self.parallel(Some(pool)) {
            self.step_on(pool);
            return;
        }
        self.control(Some(pool));
        self.finish_tick(Some(pool));
    }

    /// One tick on the pool's threads, which stay awake for all of it. A
    /// tick has two parallel loops with serial work around them, and a
    /// pool's idle threads fall asleep within microseconds, and waking
    /// them costs a good part of a large swarm's tick (docs/PERFORMANCE.md,
    /// parallel stepping). So every thread but one spins (running any loop
    /// chunks queued meanwhile) until the tick is done, and the serial work
    /// runs on a pool thread rather than on the caller's, which would
    /// compete with them for the cores.
    #[cfg(feature = "parallel")]
    fn step_on(&mut self, pool: &Pool) {
        use std::sync::atomic::{AtomicBool, Ordering};
        let done = AtomicBool::new(false);
        let helpers = pool.current_num_threads() - 1;
        pool.install(|| {
            rayon::scope(|scope| {
                for _ in 0..helpers {
                    scope.spawn(|_| {
                        while !done.load(Ordering::Acquire) {
                            if rayon::yield_now() != Some(rayon::Yield::Executed) {
                                std::hint::spin_loop();
                            }
                        }
                    });
                }
                self.control(Some(pool));
                self.finish_tick(Some(pool));
                done.store(true, Ordering::Release);
            });
        });
    }

    /// The pool this tick's loops run on: `pool` for a swarm large enough
    /// to pay for it, else none (the calling thread).
    #[allow(clippy::unused_self)]
    fn parallel<'p>(&self, pool: Option<&'p Pool>) -> Option<&'p Pool> {
        #[cfg(feature = "parallel")]
        if let Some(pool) = pool {
            if self.robots.len() >= PARALLEL_THRESHOLD && pool.current_num_threads() > 1 {
                return Some(pool);
            }
        }
        let _ = pool;
        None
    }

    fn control(&mut self, pool: Option<&Pool>) {
        // Control writes only the robots, slots and calendar; moving them
        // out (free: a pointer swap) lets the rest of the world be read as
        // one View.
        let pool = self.parallel(pool);
        let mut robots = std::mem::take(&mut self.robots);
        let mut slots = std::mem::take(&mut self.slots);
        let mut near = std::mem::take(&mut self.near);
        let mut calendar = self.calendar.take();
        // The calendar pays only while most robots wait: visiting a robot
        // through it costs more than passing it in the loop over all
        // (docs/PERFORMANCE.md, the calendar). Switch on below a quarter
        // due, off above a half, so as not to rebuild it often.
        let n = slots.len();
        let threshold = if self.calendar_on { n / 2 } else { n / 4 };
        self.calendar_on = pool.is_none()
            && calendar.is_some()
            && self.paths.has(FastPath::Calendar)
            && self.paths.has(FastPath::Quiescence)
            && self.last_due <= threshold;
        let mut faults = Vec::new();
        match (&mut calendar, self.calendar_on) {
            (Some(calendar), true) => {
                near.counters.hit(FastPath::Calendar);
                let mut due = std::mem::take(&mut self.due);
                self.control_due(&mut robots, &mut slots, &mut near, calendar, &mut due);
                self.last_due = due.len();
                self.due = due;
            }
            (Some(calendar), false) => {
                calendar.invalidate();
                self.last_due =
                    self.control_all::<true>(&mut robots, &mut slots, &mut near, pool, &mut faults);
            }
            (None, _) => {
                self.control_all::<false>(&mut robots, &mut slots, &mut near, pool, &mut faults);
            }
        }
        if let Some(fault) = near.fault.take() {
            faults.push(fault);
        }
        self.counters.absorb(&near.counters.take());
        self.counters
            .add(FastPath::StampMemo, std::mem::take(&mut near.around.hits));
        self.robots = robots;
        self.slots = slots;
        self.near = near;
        self.calendar = calendar;
        if let Some(&(i, misstep)) = faults.iter().min_by_key(|f| self.swarm.ids[f.0]) {
            let (id, tick) = (self.swarm.ids[i], self.swarm.tick);
            let (field, problem) = match misstep {
                Misstep::Undeclared(sensor) => (
                    format!("sensor {}", sensor.names().join(", ")),
                    format!(
                        "robot {id} read it at tick {tick}, but the controller declares only [{}]",
                        C::SENSORS.names().join(", ")
                    ),
                ),
                Misstep::UndeclaredWheels => (
                    "wheels".to_string(),
                    format!(
                        "robot {id} commanded wheel speeds at tick {tick}, but the controller does not declare the wheels actuator (Controller::WHEELS)"
                    ),
                ),
                Misstep::TooFast([left, right]) => (
                    "wheels".to_string(),
                    format!(
                        "robot {id} commanded wheel speeds ({left}, {right}) m/s at tick {tick}: expected finite speeds whose mean is at most the cruise speed, {} m/s",
                        self.swarm.scenario.params.robot.wheel_speed
                    ),
                ),
            };
            self.fault = Some(Fault {
                controller: self.controller.name().to_string(),
                field,
                problem,
            });
        }
        if self.any_driven {
            let tick = self.swarm.tick;
            for k in 0..self.slots.len() {
                if let Some(d) = self.driven[k] {
                    // Its wheels are not its controller's: it must step
                    // every tick and check the ground it is driven over.
                    self.disturb(k, tick + 1);
                    self.slots[k].motion = d;
                    self.slots[k].crowded = true;
                }
            }
        }
    }

    /// Steps robot i's controller, unless it is quiet (and, if it
    /// subscribed to its RAB neighbourhood, nothing changed there): then it
    /// is marked skipped, and its slot still says Still.
    // Inlined into both loops: a call per robot-tick costs what skipping a
    // robot does.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn control_one(
        view: &View,
        controller: &C,
        longest_quiet: u64,
        accepts: KindMask,
        i: usize,
        robot: &mut C::Robot,
        slot: &mut Slot,
        near: &mut Near,
    ) {
        let tick = view.tick;
        if slot.wake > tick {
            if slot.motion != Motion::Still {
                // Cruising: on, while its clear sensors cannot have changed.
                if view.travel < slot.limit {
                    slot.skipped = true;
                    return;
                }
            } else {
                // Quiet: look only at the checks of its neighbourhood it
                // asked for, and step it if one finds a change.
                let check = slot.rab_every != 0 && tick >= slot.next_check;
                if !check || !rab_changed(view, i, slot.since, &slot.count, slot.anchored, near) {
                    if check {
                        slot.next_check += u64::from(slot.rab_every);
                    }
                    slot.skipped = true;
                    return;
                }
            }
        }
        slot.skipped = false;
        let disturbed = slot.disturbed || !view.fast(FastPath::Undisturbed);
        let mut io = Io::<C>::new(
            view,
            i,
            near,
            &mut slot.count,
            &mut slot.clear,
            accepts,
            disturbed,
        );
        let command = controller.step(robot, &mut io);
        slot.crowded = io.crowded();
        let most = io.rab_most();
        if let Some(sensor) = io.undeclared() {
            near.fault.get_or_insert((i, Misstep::Undeclared(sensor)));
        }
        if command.wheels == Motion::Wheels {
            slot.speeds = command.speeds;
            if !C::WHEELS {
                near.fault.get_or_insert((i, Misstep::UndeclaredWheels));
            } else if !wheels::within_cruise(command.speeds, view.cfg.cruise_speed) {
                near.fault
                    .get_or_insert((i, Misstep::TooFast(command.speeds)));
            }
        }
        if !disturbed {
            near.counters.hit(FastPath::Undisturbed);
        }
        slot.motion = command.wheels;
        slot.disturbed = false;
        slot.wake = 0;
        if command.until <= tick + 1 {
            return;
        }
        if command.wheels != Motion::Still {
            if view.fast(FastPath::Cruise) {
                grant_cruise(view, i, slot, &command, near);
            }
        } else if command.clear == Sensors::NONE && view.fast(FastPath::Quiescence) {
            near.counters.hit(FastPath::Quiescence);
            // No look further apart than the calendar's ring: a later
            // check or wake comes earlier, which the contract allows.
            let horizon = tick.saturating_add(longest_quiet);
            slot.since = tick;
            let c = &slot.count;
            slot.anchored = most > 0 && c.n >= most && c.anchors.robots().len() == c.n as usize;
            slot.rab_every = command
                .rab_every
                .min(longest_quiet.min(u64::from(u32::MAX)) as u32);
            slot.next_check = command.rab_first.clamp(tick + 1, horizon);
            slot.wake = if command.rab_every != 0 && slot.next_check < command.until {
                command.until
            } else {
                slot.rab_every = 0;
                command.until.min(horizon)
            };
        }
    }

    /// Control of the robots the calendar says are due; the others are
    /// quiet and are not looked at.
    fn control_due(
        &self,
        robots: &mut [C::Robot],
        slots: &mut [Slot],
        near: &mut Near,
        calendar: &mut Calendar,
        due: &mut Vec<u32>,
    ) {
        let view = self.view();
        let tick = self.swarm.tick;
        calendar.take_due(tick, |k| slots[k].wake_for_calendar(), due);
        // The calendar is a cache of the slots' wake ticks: check it.
        debug_assert!(
            due.iter()
                .map(|&k| k as usize)
                .eq((0..slots.len()).filter(|&k| slots[k].wake_for_calendar() <= tick)),
            "tick {tick}: the calendar lost or invented a due robot"
        );
        for &i in due.iter() {
            let k = i as usize;
            let (robot, slot) = (&mut robots[k], &mut slots[k]);
            World::control_one(
                &view,
                &self.controller,
                self.longest_quiet,
                self.swarm.accepts[k],
                k,
                robot,
                slot,
                near,
            );
            calendar.file(i, tick, slot.wake_for_calendar());
        }
    }

    /// Control of every robot, spread over `pool` when given. Returns how
    /// many were due (all of them when in parallel, none counted unless
    /// `COUNT`: only a world with a calendar needs the count, and counting
    /// would cost a controller whose quiet is too short for one on every
    /// robot-tick).
    fn control_all<const COUNT: bool>(
        &self,
        robots: &mut [C::Robot],
        slots: &mut [Slot],
        near: &mut Near,
        pool: Option<&Pool>,
        faults: &mut Vec<(usize, Misstep)>,
    ) -> usize {
        let view = self.view();
        let controller = &self.controller;
        let accepts = &self.swarm.accepts;
        let longest = self.longest_quiet;
        let tick = self.swarm.tick;
        let control_range =
            |offset: usize, robots: &mut [C::Robot], slots: &mut [Slot], near: &mut Near| {
                let mut due = 0;
                let pairs = robots.iter_mut().zip(slots.iter_mut());
                for (k, ((robot, slot), &accepts)) in pairs.zip(&accepts[offset..]).enumerate() {
                    if COUNT {
                        due += usize::from(slot.wake_for_calendar() <= tick);
                    }
                    let i = offset + k;
                    World::control_one(&view, controller, longest, accepts, i, robot, slot, near);
                }
                due
            };
        match pool {
            #[cfg(feature = "parallel")]
            Some(pool) => {
                // Each work item's scratch comes back with what it counted.
                let parts: Vec<Near> = pool.install(|| {
                    robots
                        .par_chunks_mut(PARALLEL_CHUNK)
                        .zip(slots.par_chunks_mut(PARALLEL_CHUNK))
                        .enumerate()
                        .map(|(c, (r, t))| {
                            let mut near = Near::new();
                            control_range(c * PARALLEL_CHUNK, r, t, &mut near);
                            near
                        })
                        .collect()
                });
                for part in parts {
                    near.counters.absorb(&part.counters);
                    near.around.hits += part.around.hits;
                    faults.extend(part.fault);
                }
                robots.len()
            }
            _ => {
                let _ = faults;
                control_range(0, robots, slots, near)
            }
        }
    }

    fn finish_tick(&mut self, pool: Option<&Pool>) {
        let crowded_only = self.paths.has(FastPath::ContactsCrowded);
        let act = Actuation {
            drive: self.drive,
            wall_limit: self.wall_limit,
            crowded_only,
            bins: self.grid.bins(),
            stamp_bins: self.stamps.as_ref().map(Stamps::bins),
        };
        let mut lists = Lists {
            moved: std::mem::take(&mut self.moved),
            may_touch: std::mem::take(&mut self.may_touch),
            flipped: std::mem::take(&mut self.flipped),
        };
        lists.moved.clear();
        lists.may_touch.clear();
        lists.flipped.clear();
        let parallel = self.parallel(pool);
        let controller = &self.controller;
        let sw = &mut self.swarm;
        match (parallel, self.calendar_on) {
            #[cfg(feature = "parallel")]
            (Some(pool), _) => {
                let c = PARALLEL_CHUNK;
                let parts: Vec<Lists> = pool.install(|| {
                    self.slots
                        .par_chunks(c)
                        .zip(self.robots.par_chunks(c))
                        .zip(sw.broadcast.par_chunks_mut(c))
                        .zip(sw.poses.par_chunks_mut(c))
                        .enumerate()
                        .map(|(k, (((slots, robots), broadcast), poses))| {
                            let mut part = Lists::default();
                            act.range(
                                k * c,
                                controller,
                                slots,
                                robots,
                                broadcast,
                                poses,
                                &mut part,
                            );
                            part
                        })
                        .collect()
                });
                for part in parts {
                    lists.moved.extend(part.moved);
                    lists.may_touch.extend(part.may_touch);
                    lists.flipped.extend(part.flipped);
                }
            }
            // Only the robots control visited can have anything to do
            // (tele-operated ones are disturbed every tick, so they are
            // among them).
            (None, true) => {
                let poses = &mut sw.poses;
                for &i in &self.due {
                    let i = i as usize;
                    let pose = PoseMut {
                        x: &mut poses.x[i],
                        y: &mut poses.y[i],
                        hx: &mut poses.hx[i],
                        hy: &mut poses.hy[i],
                    };
                    let state = controller.broadcast(&self.robots[i]);
                    act.one::<C>(
                        i,
                        &self.slots[i],
                        state,
                        &mut sw.broadcast[i],
                        pose,
                        &mut lists,
                    );
                }
            }
            _ => act.range(
                0,
                controller,
                &self.slots,
                &self.robots,
                &mut sw.broadcast,
                sw.poses.as_mut(),
                &mut lists,
            ),
        }
        if C::LEDS {
            for (beacon, robot) in sw.beacons.iter_mut().zip(&self.robots) {
                *beacon = controller.beacon(robot);
            }
        }
        self.moved = lists.moved;
        self.may_touch = lists.may_touch;
        self.flipped = lists.flipped;
        let seen_at = sw.tick + 1;
        // Actuation binned each moved robot: what is left is serial, and
        // short. One loop per case, since the compiler keeps a stamps
        // test inside a shared loop.
        match &mut self.stamps {
            Some(stamps) => {
                for m in &self.moved {
                    self.grid.settle(m.robot as usize, m.cell);
                    stamps.moved_to(m.robot as usize, m.stamp, seen_at);
                }
                // Moves are binned first, so a flipped robot's cell is current.
                for &i in &self.flipped {
                    stamps.flipped(i as usize, seen_at);
                }
            }
            None => {
                for m in &self.moved {
                    self.grid.settle(m.robot as usize, m.cell);
                }
            }
        }
        let mut push = 0.0;
        if !self.may_touch.is_empty() {
            if crowded_only {
                self.counters.add(
                    FastPath::ContactsCrowded,
                    (self.moved.len() - self.may_touch.len()) as u64,
                );
            }
            // Pushes are at most half an overlap, itself at most one step.
            let slack = 4.0 * self.drive.step + 0.01;
            let grid = self.paths.has(FastPath::ContactsGrid);
            if grid {
                self.counters.hit(FastPath::ContactsGrid);
            }
            self.contacts.resolve(
                &self.may_touch,
                &mut self.swarm.poses,
                &self.swarm.ids,
                grid.then_some(&self.grid),
                slack,
            );
            self.rebin_pushed(self.swarm.tick + 1);
            push = self.contacts.push_reach();
        }
        // The wheels move a centre by at most a step (wheel speeds are
        // held to the cruise speed, to within 1e-6), the wall clamp and
        // the pushes are projections that add at most the push.
        self.travel += self.drive.step * (1.0 + 1e-5) + push;
        if self.travel > TRAVEL_REBASE {
            self.travel = 0.0;
            for slot in &mut self.slots {
                slot.clear = f64::NEG_INFINITY;
                slot.limit = f64::NEG_INFINITY;
            }
        }
        self.swarm.tick += 1;
    }

    /// Ticks whose contact resolution stopped at its sweep cap with overlaps
    /// left (`physics::MAX_CONTACT_SWEEPS`); expected to stay 0.
    pub fn contact_cap_hits(&self) -> u64 {
        self.contacts.cap_hits()
    }

    /// Approximate heap bytes held per robot (columns, controller, grid, scratch).
    pub fn heap_bytes(&self) -> usize {
        let n = self.len();
        n * (4 * 8
            + 4
            + 4
            + 1
            + 1
            + std::mem::size_of::<C::Robot>()
            + std::mem::size_of::<Slot>()
            + 1
            + 1
            + 1
            + 4)
            + self.driven.len() * std::mem::size_of::<Option<Motion>>()
            + self.grid.heap_bytes()
            + self.contacts.heap_bytes()
            + self.stamps.as_ref().map_or(0, Stamps::heap_bytes)
            + self.calendar.as_ref().map_or(0, Calendar::heap_bytes)
    }
}

/// How far out a `place` may point, in arena radii: farther than a drag
/// past the wall can reach (the page zooms out to half size at most), near
/// enough that no arithmetic on it overflows.
pub const PLACE_REACH: f64 = 100.0;

/// The target of a `place` (the viewer's drag, Python's `World.place`): as given inside the wall; outside it, up to
/// [`PLACE_REACH`] radii from the centre, moved onto the wall along the
/// same direction (the core then keeps the whole body inside); farther, or
/// not finite, refused. (Squaring 1e300 overflowed the core's clamp to
/// infinity, which put the robot at the centre.)
pub fn onto_floor(x: f64, y: f64, radius: f64) -> Result<(f64, f64), String> {
    let d = x.hypot(y);
    if !d.is_finite() || d > PLACE_REACH * radius {
        return Err(format!(
            "place x = {}, y = {}: {} m from the centre; the wall is at {radius} m, \
             and points more than {PLACE_REACH} arena radii out are refused",
            metres(x),
            metres(y),
            metres(d)
        ));
    }
    Ok(if d > radius {
        (x * (radius / d), y * (radius / d))
    } else {
        (x, y)
    })
}

/// A length for a message: plain for everyday values, in exponent form
/// for huge ones (`1e300`, not 301 digits).
fn metres(v: f64) -> String {
    if v.is_finite() && v.abs() < 1e6 {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// What actuation needs to know of the world.
#[derive(Clone, Copy)]
struct Actuation<'a> {
    drive: Drive,
    wall_limit: f64,
    /// Whether only robots whose scan found another near may touch one
    /// ([`FastPath::ContactsCrowded`]).
    crowded_only: bool,
    /// How the grid bins a position.
    bins: Bins,
    /// How the change stamps bin a grid cell, when there are stamps.
    stamp_bins: Option<StampBins<'a>>,
}

/// A robot that moved this tick, with its new grid and stamp cells
/// (the stamp cell 0 when there are no stamps).
#[derive(Clone, Copy, Debug)]
struct Moved {
    robot: u32,
    cell: u32,
    stamp: u32,
}

impl Actuation<'_> {
    /// Broadcasts robot i's new state and applies its wheel command,
    /// listing it if it moved (and if it may touch another, and if its
    /// Stay-ness changed).
    #[inline(always)]
    fn one<C: Controller>(
        self,
        i: usize,
        slot: &Slot,
        state: State,
        broadcast: &mut State,
        pose: PoseMut,
        lists: &mut Lists,
    ) {
        // Skipped by control this tick: its controller state has not
        // changed since the tick its state was broadcast, and it stands
        // still (unless tele-operated): nothing to do.
        if slot.skipped && slot.motion == Motion::Still {
            debug_assert_eq!(*broadcast, state);
            return;
        }
        if (*broadcast == State::Stay) != (state == State::Stay) {
            lists.flipped.push(i as u32);
        }
        *broadcast = state;
        let PoseMut { x, y, hx, hy } = pose;
        // Without the wheels actuator the tick loop has no call to make: a
        // call's saved registers cost the named motions' loop more than
        // the call itself (docs/PERFORMANCE.md).
        let speeds = C::WHEELS.then_some(slot.speeds);
        if wheels::actuate(&self.drive, slot.motion, speeds, x, y, hx, hy) {
            physics::clamp_to_wall(x, y, self.wall_limit);
            let cell = self.bins.coords(*x, *y);
            lists.moved.push(Moved {
                robot: i as u32,
                cell: self.bins.index(cell),
                stamp: self.stamp_bins.map_or(0, |b| b.index(cell)),
            });
            if slot.crowded || !self.crowded_only {
                lists.may_touch.push(i as u32);
            }
        }
    }

    /// [`Actuation::one`] for a range of robots from `offset` on, in index
    /// order.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn range<C: Controller>(
        self,
        offset: usize,
        controller: &C,
        slots: &[Slot],
        robots: &[C::Robot],
        broadcast: &mut [State],
        mut poses: PosesMut,
        lists: &mut Lists,
    ) {
        let each = slots.iter().zip(robots).zip(broadcast.iter_mut());
        for (k, (((slot, robot), broadcast), pose)) in each.zip(poses.iter_mut()).enumerate() {
            let state = controller.broadcast(robot);
            self.one::<C>(offset + k, slot, state, broadcast, pose, lists);
        }
    }
}

/// What actuating a range of robots found: the robots that moved, those of
/// them that may touch another, and those whose broadcast Stay-ness
/// changed, each in index order.
#[derive(Default)]
struct Lists {
    moved: Vec<Moved>,
    may_touch: Vec<u32>,
    flipped: Vec<u32>,
}

/// The outcome of one robot's control in a tick.
#[derive(Clone, Copy, Debug)]
struct Slot {
    /// The wheel command.
    motion: Motion,
    /// Whether its scan found a robot close enough to touch after moving:
    /// a robot that moves without one cannot create a contact.
    crowded: bool,
    /// Control skipped the robot this tick (it is quiet).
    skipped: bool,
    /// Something other than its wheels changed it since its last step.
    disturbed: bool,
    /// Ticks between the checks of its RAB neighbourhood that can end its
    /// quiet (0: none).
    rab_every: u32,
    /// Quiet until this tick (0: stepped every tick).
    wake: u64,
    /// The next check of its RAB neighbourhood.
    next_check: u64,
    /// The tick it went quiet.
    since: u64,
    /// What its last step read of its receiver is settled by its kept
    /// count's anchors (`rab_changed`).
    anchored: bool,
    /// Its last count of Stay messages, for reuse.
    count: CountCache,
    /// The wheel speeds of [`Motion::Wheels`], m/s.
    speeds: [f32; 2],
    /// The world's travel up to which its last scan holds
    /// ([`View::scan_kept`]).
    clear: f64,
    /// The world's travel up to which its cruise holds (while `wake` is
    /// ahead and it moves).
    limit: f64,
}

/// Grants robot i's promise to cruise ([`Command::cruise_until`]) as
/// far as its clear sensors allow: until the travel reaches the room
/// its last scan kept (proximity) and the room to the nearest site
/// (ground). A sensor the world cannot bound, or no room, and the robot
/// is stepped as usual.
#[inline(always)]
fn grant_cruise(view: &View, i: usize, slot: &mut Slot, command: &Command, near: &mut Near) {
    let clear = command.clear;
    if !Sensors::PROXIMITY.and(Sensors::GROUND).contains(clear) {
        return;
    }
    let mut limit = f64::INFINITY;
    if clear.contains(Sensors::PROXIMITY) {
        limit = slot.clear;
    }
    if clear.contains(Sensors::GROUND) {
        limit = limit.min(view.travel + view.ground_room(i));
    }
    if limit <= view.travel {
        return;
    }
    near.counters.hit(FastPath::Cruise);
    // Without the scan's room the robot may come near another while
    // it cruises: contacts must look at it.
    slot.crowded |= !clear.contains(Sensors::PROXIMITY);
    slot.limit = limit;
    slot.wake = command.until;
}

impl Slot {
    /// The tick the calendar files the robot under: its wake tick, or its
    /// next check if that comes first.
    #[inline(always)]
    fn wake_for_calendar(&self) -> u64 {
        if self.motion != Motion::Still {
            // Moving, cruising or not: actuated on every tick.
            0
        } else if self.rab_every != 0 {
            self.wake.min(self.next_check)
        } else {
            self.wake
        }
    }
}

impl Default for Slot {
    fn default() -> Slot {
        Slot {
            motion: Motion::Still,
            crowded: true,
            skipped: false,
            disturbed: false,
            rab_every: 0,
            wake: 0,
            next_check: 0,
            since: 0,
            anchored: false,
            count: CountCache::default(),
            speeds: [0.0; 2],
            clear: f64::NEG_INFINITY,
            limit: f64::NEG_INFINITY,
        }
    }
}

/// Uniform positions without overlap (rejection sampling against a coarse
/// grid, so a million robots place in well under a second) and uniform
/// headings, from the run's placement stream.
/// Centres placed one after another without overlap. The grid's cells are
/// at least 2 r wide, so a candidate is tested only against the robots of
/// the 3 × 3 cells around it; which candidates are accepted does not
/// depend on the grid, only how fast.
struct Scatter {
    lo: f64,
    cell: f64,
    side: usize,
    head: Vec<u32>,
    next: Vec<u32>,
    x: Vec<f64>,
    y: Vec<f64>,
    min_d2: f64,
}

impl Scatter {
    /// For `n` robots of radius `r` with centres in [lo, hi]².
    fn new(lo: f64, hi: f64, n: usize, r: f64) -> Scatter {
        let extent = hi - lo;
        let cell = (2.0 * r).max(extent / ((4 * n) as f64).sqrt());
        let side = ((extent / cell).ceil() as usize).max(1);
        Scatter {
            lo,
            cell,
            side,
            head: vec![u32::MAX; side * side],
            next: Vec::with_capacity(n),
            x: Vec::with_capacity(n),
            y: Vec::with_capacity(n),
            min_d2: 4.0 * r * r,
        }
    }

    fn coord(&self, v: f64) -> usize {
        (((v - self.lo) / self.cell) as usize).min(self.side - 1)
    }

    fn len(&self) -> usize {
        self.x.len()
    }

    /// Adds the centre if it overlaps no robot placed so far.
    fn try_push(&mut self, px: f64, py: f64) -> bool {
        let (cx, cy) = (self.coord(px), self.coord(py));
        for gy in cy.saturating_sub(1)..=(cy + 1).min(self.side - 1) {
            for gx in cx.saturating_sub(1)..=(cx + 1).min(self.side - 1) {
                let mut j = self.head[gy * self.side + gx];
                while j != u32::MAX {
                    let dx: f64 = self.x[j as usize] - px;
                    let dy: f64 = self.y[j as usize] - py;
                    if dx * dx + dy * dy < self.min_d2 {
                        return false;
                    }
                    j = self.next[j as usize];
                }
            }
        }
        let c = cy * self.side + cx;
        self.next.push(self.head[c]);
        self.head[c] = self.x.len() as u32;
        self.x.push(px);
        self.y.push(py);
        true
    }
}

/// The error of a placement that gave up: `field` = `value`, after
/// `placed` robots.
fn crowded(field: &str, value: String, what: &str, placed: usize) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        value,
        expected: format!("{what} without overlap (placed {placed} before giving up)"),
    }
}

fn place_robots(scenario: &Scenario, seed: u64, resting: &[bool]) -> Result<Poses, ScenarioError> {
    let n = scenario.robots as usize;
    let r = scenario.params.robot.body_radius;
    let wall = scenario.arena.radius - r;
    let mut rng = Pcg32::for_purpose(seed, 1);
    // The start area's box: x in lo.0 .. hi.0, y in lo.1 .. hi.1.
    let (lo, hi) = match scenario.start {
        StartArea::Disc => ((-wall, -wall), (wall, wall)),
        // Centres anywhere in the square, as ARGoS's `distribute` places them.
        StartArea::Square { half_side } => {
            let h = half_side.min(wall);
            ((-h, -h), (h, h))
        }
        StartArea::Rect {
            x_min,
            y_min,
            x_max,
            y_max,
        } => ((x_min, y_min), (x_max, y_max)),
    };
    let extent = (hi.0 - lo.0, hi.1 - lo.1);
    // The resting start's robots first (their own stream), so that the
    // others avoid them; the grid then spans their site too.
    let site = scenario.resting_site().filter(|_| resting.contains(&true));
    let (glo, ghi) = site.map_or((lo.0.min(lo.1), hi.0.max(hi.1)), |(s, _)| {
        (
            lo.0.min(lo.1).min(s.x - s.radius).min(s.y - s.radius),
            hi.0.max(hi.1).max(s.x + s.radius).max(s.y + s.radius),
        )
    });
    let mut scatter = Scatter::new(glo, ghi, n, r);
    let rest_heading = match site {
        Some((s, _)) => place_resting(scenario, s, seed, resting, &mut scatter)?,
        None => Vec::new(),
    };
    let preplaced = scatter.len();
    let max_attempts = 1000 * n as u64 + 100_000;
    let mut attempts = 0u64;
    while scatter.len() < n {
        attempts += 1;
        if attempts > max_attempts {
            return Err(crowded(
                "robots",
                n.to_string(),
                "a swarm that fits the start area",
                scatter.len(),
            ));
        }
        let px = lo.0 + extent.0 * rng.uniform();
        let py = lo.1 + extent.1 * rng.uniform();
        if px * px + py * py > wall * wall {
            continue;
        }
        scatter.try_push(px, py);
    }
    let (mut x, mut y) = (scatter.x, scatter.y);
    if preplaced > 0 {
        // Identity order: resting robots take the resting places in order,
        // the others the start area's.
        let (mut rest, mut walk) = (0..preplaced, preplaced..n);
        let order: Vec<usize> = resting
            .iter()
            .map(|&on| if on { rest.next() } else { walk.next() }.expect("counted"))
            .collect();
        x = order.iter().map(|&j| x[j]).collect();
        y = order.iter().map(|&j| y[j]).collect();
    }
    let mut hx = Vec::with_capacity(n);
    let mut hy = Vec::with_capacity(n);
    for _ in 0..n {
        let a = 2.0 * std::f64::consts::PI * rng.uniform();
        hx.push(libm::cos(a));
        hy.push(libm::sin(a));
    }
    let mut turned = rest_heading.into_iter();
    for (i, _) in resting.iter().enumerate().filter(|(_, &on)| on) {
        let a = turned.next().expect("one heading per resting robot");
        hx[i] = libm::cos(a);
        hy[i] = libm::sin(a);
    }
    Ok(Poses { x, y, hx, hy })
}

/// Places the resting start's robots in `scatter` and returns their
/// headings (rad), in identity order (docs/MODEL.md §3.1): centres uniform,
/// without overlap, in the disc where all ground sensors lie on `site`;
/// each heading towards the site's centre, turned by a uniform angle in
/// ±π/3, as a robot that has just entered would be, so its walk-in has the
/// site ahead of it. From the run's stream for this purpose. Errors: the
/// robots do not fit.
fn place_resting(
    scenario: &Scenario,
    site: &crate::scenario::Site,
    seed: u64,
    resting: &[bool],
    scatter: &mut Scatter,
) -> Result<Vec<f64>, ScenarioError> {
    let k = resting.iter().filter(|&&on| on).count();
    let named = || format!("{:?}", scenario.resting_on.as_deref().unwrap_or(""));
    let inner = site.radius - SensorConfig::new(&scenario.params).ground_reach;
    if inner <= 0.0 {
        return Err(ScenarioError::Invalid {
            field: "resting_on".into(),
            value: named(),
            expected: "a site wider than the robot's ground sensors reach".into(),
        });
    }
    let mut rng = Pcg32::for_purpose(seed, RESTING_PURPOSE);
    let max_attempts = 1000 * k as u64 + 100_000;
    let mut attempts = 0u64;
    while scatter.len() < k {
        attempts += 1;
        if attempts > max_attempts {
            return Err(crowded(
                "resting_on",
                named(),
                &format!("a site that holds its {k} resting robots"),
                scatter.len(),
            ));
        }
        let (u, v) = (2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0);
        if u * u + v * v <= 1.0 {
            scatter.try_push(site.x + inner * u, site.y + inner * v);
        }
    }
    Ok(scatter
        .x
        .iter()
        .zip(&scatter.y)
        .map(|(&px, &py)| {
            let inward = libm::atan2(site.y - py, site.x - px);
            inward + (2.0 * rng.uniform() - 1.0) * std::f64::consts::FRAC_PI_3
        })
        .collect())
}
