//! The world state of one run and its tick: robots as parallel columns, and
//! the pipeline sensing → control → actuation → contacts → re-binning.
//!
//! Sensing reads the state at the start of tick t (positions, and the states
//! robots broadcast at the end of tick t − 1: the RAB's one tick of latency);
//! control writes each robot's own brain and wheel command; actuation and
//! contacts then write tick t + 1. No robot reads another's half-updated
//! state, so the order of robots — or the number of threads stepping them —
//! cannot change a single bit.

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use crate::calendar::Calendar;
use crate::controller::{Brain, ControllerConfig, Senses};
use crate::error::ScenarioError;
use crate::params::StartArea;
use crate::physics::{self, Contacts, Drive};
use crate::poses::{PoseMut, Poses, PosesMut};
use crate::rng::Pcg32;
use crate::scenario::{KindId, KindMask, Scenario, ALL_KINDS};
use crate::sensors::{Near, SensorConfig, View};
use crate::spatial::Grid;
use crate::stamps::{CountCache, Stamps};
use crate::state::{Motion, State};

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

/// Swarms at least this large step in parallel when a pool is available.
pub const PARALLEL_THRESHOLD: usize = 8_192;

/// The state of one run.
#[derive(Clone)]
pub struct World {
    scenario: Scenario,
    seed: u64,
    sensors: SensorConfig,
    controller: ControllerConfig,
    drive: Drive,
    wall_limit: f64,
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
    brains: Vec<Brain>,
    /// What each robot's control decided this tick.
    slots: Vec<Slot>,
    /// The robots each tick must visit, when stepped on the calling thread
    /// (`None` for P_leave periods too long to keep one).
    calendar: Option<Calendar>,
    /// Whether this tick steps the robots of the calendar only.
    calendar_on: bool,
    /// How many robots were due last tick (stepped or drawing).
    last_due: usize,
    /// The robots the calendar said were due this tick, in index order.
    due: Vec<u32>,
    /// Commands that override the controller (tele-operation), if any.
    driven: Vec<Option<Motion>>,
    any_driven: bool,
    /// Straightforward stepping: brute-force sensing and contacts, no
    /// skipped robots, every draw decided by counting all messages.
    reference: bool,
    grid: Grid,
    /// Change stamps for reusing message counts; `None` in the reference
    /// stepping and with a noisy channel.
    stamps: Option<Stamps>,
    /// Robots whose broadcast Stay-ness changed this tick.
    flipped: Vec<u32>,
    /// Scratch for counting messages on the calling thread.
    near: Near,
    moved: Vec<u32>,
    may_touch: Vec<u32>,
    contacts: Contacts,
}

impl World {
    /// Places the swarm (uniform positions without overlap, uniform
    /// headings) and initialises every controller. The scenario must be
    /// valid. Swarms of [`SPATIAL_LAYOUT_THRESHOLD`] robots or more are
    /// stored in spatial order (see [`World::with_layout`]).
    pub fn new(scenario: &Scenario, seed: u64) -> Result<World, ScenarioError> {
        let spatial = scenario.robots as usize >= SPATIAL_LAYOUT_THRESHOLD;
        World::with_layout(scenario, seed, spatial)
    }

    /// [`World::new`] with an explicit storage layout. With `spatial`,
    /// robots are stored in the order of the grid cells they start in, so
    /// that neighbours in space are neighbours in memory: the difference
    /// between cache hits and misses for a million robots. Robot i of the
    /// accessors is then the robot in slot i, whose identity is
    /// `ids()[i]`. Both layouts give the same bits, identity for identity.
    pub fn with_layout(
        scenario: &Scenario,
        seed: u64,
        spatial: bool,
    ) -> Result<World, ScenarioError> {
        scenario.validate()?;
        let n = scenario.robots as usize;
        let params = &scenario.params;
        let radius = params.robot.body_radius;
        let controller = ControllerConfig::new(params, scenario.robots);
        let mut poses = place_robots(scenario, seed)?;
        let acceptance = scenario.acceptance();
        let mut grid = Grid::new(scenario.arena.radius, n);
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
        let stamps = quiet_channel.then(|| {
            Stamps::new(
                scenario.arena.radius,
                params.rab.range + radius,
                &poses.x,
                &poses.y,
            )
        });
        Ok(World {
            calendar: Calendar::new(n, controller.params().leave_period),
            calendar_on: false,
            last_due: n,
            due: Vec::new(),
            stamps,
            flipped: Vec::new(),
            near: Near::new(),
            seed,
            sensors: SensorConfig::new(params),
            drive: Drive::new(params.robot.step_length(), params.robot.turn_per_tick()),
            wall_limit: scenario.arena.radius - radius,
            tick: 0,
            poses,
            informed: ids
                .iter()
                .map(|&id| acceptance[id as usize] != ALL_KINDS)
                .collect(),
            accepts: ids.iter().map(|&id| acceptance[id as usize]).collect(),
            broadcast: vec![State::RandomWalk; n],
            brains: ids
                .iter()
                .map(|&id| Brain::new(Pcg32::for_robot(seed, id), &controller))
                .collect(),
            ids,
            controller,
            slots: vec![Slot::default(); n],
            driven: vec![None; n],
            any_driven: false,
            reference: false,
            grid,
            moved: Vec::with_capacity(n),
            may_touch: Vec::new(),
            contacts: Contacts::new(n, radius, scenario.arena.radius - radius),
            scenario: scenario.clone(),
        })
    }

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

    /// Which robots are informed (in some informed group).
    pub fn informed(&self) -> &[bool] {
        &self.informed
    }

    /// The kinds each robot may rest on, as bit sets.
    pub fn accepts(&self) -> &[KindMask] {
        &self.accepts
    }

    /// The controllers (for inspection and tests).
    pub fn brains(&self) -> &[Brain] {
        &self.brains
    }

    /// The sensing snapshot of the current tick.
    pub fn view(&self) -> View<'_> {
        View {
            cfg: &self.sensors,
            arena_radius: self.scenario.arena.radius,
            sites: &self.scenario.arena.sites,
            kinds: &self.scenario.arena.kinds,
            x: &self.poses.x,
            y: &self.poses.y,
            hx: &self.poses.hx,
            hy: &self.poses.hy,
            broadcast: &self.broadcast,
            ids: &self.ids,
            grid: &self.grid,
            seed: self.seed,
            tick: self.tick,
            reference: self.reference,
            stamps: if self.reference {
                None
            } else {
                self.stamps.as_ref()
            },
            separated: self.contacts.cap_hits() == 0,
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
        let mut grid = Grid::new(self.scenario.arena.radius, m);
        grid.rebuild(x, y);
        let view = View {
            x,
            y,
            hx: &hx,
            hy: &hy,
            broadcast: states,
            ids: &ids,
            grid: &grid,
            reference: false,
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

    /// Switches to (or from) the reference stepping: every query by brute
    /// force, no skipped robots, draws decided by counting every message.
    /// Orders of magnitude slower; the fast stepping is tested to give the
    /// same bits.
    pub fn set_reference(&mut self, reference: bool) {
        self.reference = reference;
        for k in 0..self.slots.len() {
            self.wake(k, self.tick);
        }
    }

    /// Marks robot i informed or not (viewer: human in the loop): an
    /// informed robot accepts what the `informed` shorthand's robots do
    /// ([`Scenario::informed_mask`]), the others every kind.
    pub fn set_informed(&mut self, i: usize, informed: bool) {
        self.informed[i] = informed;
        self.accepts[i] = if informed {
            self.scenario.informed_mask()
        } else {
            ALL_KINDS
        };
        self.wake(i, self.tick);
    }

    /// Overrides robot i's controller with a fixed wheel command, or hands
    /// it back with `None` (tele-operation).
    pub fn drive(&mut self, i: usize, motion: Option<Motion>) {
        self.driven[i] = motion;
        // Hand control back at once: a skipped robot must not keep the
        // driven command.
        self.wake(i, self.tick);
        self.slots[i] = Slot::default();
        self.any_driven = self.driven.iter().any(Option::is_some);
    }

    /// Moves robot i to (x, y) (dragging in the viewer), clamped inside the
    /// wall; overlaps are resolved as for any move.
    pub fn place(&mut self, i: usize, x: f64, y: f64) {
        let (mut x, mut y) = (x, y);
        physics::clamp_to_wall(&mut x, &mut y, self.wall_limit);
        self.poses.x[i] = x;
        self.poses.y[i] = y;
        self.grid.update(i, x, y);
        if let Some(stamps) = &mut self.stamps {
            stamps.moved(i, x, y, self.tick);
        }
        self.wake(i, self.tick);
        let moved = [i as u32];
        self.contacts
            .resolve(&moved, &mut self.poses, &self.ids, Some(&self.grid), 0.1);
        self.rebin_pushed(self.tick);
    }

    /// Re-bins the robots the last contact resolution pushed and wakes any
    /// that were skipped: a standing robot checks its ground again when moved.
    fn rebin_pushed(&mut self, next_tick: u64) {
        for n in 0..self.contacts.pushed().len() {
            let k = self.contacts.pushed()[n] as usize;
            self.grid.update(k, self.poses.x[k], self.poses.y[k]);
            if let Some(stamps) = &mut self.stamps {
                stamps.moved(k, self.poses.x[k], self.poses.y[k], next_tick);
            }
            self.wake(k, next_tick);
        }
    }

    /// Makes robot k step again from `tick` on, after something other than
    /// its wheels moved, turned or re-informed it: a skipped standing
    /// robot's brain, fast-forwarded to its draw, is set back to where
    /// stepping it every tick would have left it, and the ground it
    /// confirmed is checked again.
    fn wake(&mut self, k: usize, tick: u64) {
        let slot = &mut self.slots[k];
        if slot.wake >= tick {
            if let Some(calendar) = &mut self.calendar {
                calendar.woken(k as u32);
            }
        }
        if slot.wake > tick {
            self.brains[k].rewind_standing((slot.wake - tick) as u32);
        }
        slot.wake = 0;
        self.brains[k].unground();
    }

    /// Turns robot i to heading `theta`, rad (viewer, Python).
    pub fn set_heading(&mut self, i: usize, theta: f64) {
        self.poses.hx[i] = libm::cos(theta);
        self.poses.hy[i] = libm::sin(theta);
        self.wake(i, self.tick);
    }

    /// Advances one tick on the calling thread.
    pub fn step(&mut self) {
        self.control(None);
        self.finish_tick(None);
    }

    /// Advances one tick, sensing and control spread over `pool` for large
    /// swarms. Bit-identical to [`World::step`] for any pool size.
    pub fn step_in(&mut self, pool: &Pool) {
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
    /// pool's idle threads sleep within microseconds: on this project's
    /// virtual machine waking a sleeping thread took about 70 µs, a quarter
    /// of a 10⁴-robot tick's parallel work, twice a tick. So every thread
    /// but one spins (running any loop chunks queued meanwhile) until the
    /// tick is done, and the serial work runs on a pool thread rather than
    /// on the caller's, which would compete with them for the cores.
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
            if self.brains.len() >= PARALLEL_THRESHOLD && pool.current_num_threads() > 1 {
                return Some(pool);
            }
        }
        let _ = pool;
        None
    }

    fn control(&mut self, pool: Option<&Pool>) {
        // Control writes only the brains, slots and calendar; moving them
        // out (free: a pointer swap) lets the rest of the world be read as
        // one View.
        let pool = self.parallel(pool);
        let mut brains = std::mem::take(&mut self.brains);
        let mut slots = std::mem::take(&mut self.slots);
        let mut near = std::mem::take(&mut self.near);
        let mut calendar = self.calendar.take();
        // The calendar pays only while most robots wait: visiting a robot
        // through it costs more than passing it in the loop over all
        // (docs/PERFORMANCE.md, the calendar). Switch on below a quarter
        // due, off above a half, so as not to rebuild it often.
        let n = slots.len();
        let threshold = if self.calendar_on { n / 2 } else { n / 4 };
        self.calendar_on = pool.is_none() && calendar.is_some() && self.last_due <= threshold;
        match (&mut calendar, self.calendar_on) {
            (Some(calendar), true) => {
                let mut due = std::mem::take(&mut self.due);
                self.control_due(&mut brains, &mut slots, &mut near, calendar, &mut due);
                self.last_due = due.len();
                self.due = due;
            }
            (Some(calendar), false) => {
                calendar.invalidate();
                self.last_due = self.control_all::<true>(&mut brains, &mut slots, &mut near, pool);
            }
            (None, _) => {
                self.control_all::<false>(&mut brains, &mut slots, &mut near, pool);
            }
        }
        self.brains = brains;
        self.slots = slots;
        self.near = near;
        self.calendar = calendar;
        if self.any_driven {
            for k in 0..self.slots.len() {
                if let Some(d) = self.driven[k] {
                    // Its wheels are not its brain's: it must step every
                    // tick and check the ground it is driven over.
                    self.wake(k, self.tick + 1);
                    self.slots[k].motion = d;
                    self.slots[k].crowded = true;
                }
            }
        }
    }

    /// Steps robot i's controller, unless it is standing between draws (or
    /// its due draw keeps it, which needs no step): then it is marked
    /// skipped, and its slot still says Still.
    // Inlined into both loops: a call per robot-tick costs what skipping a
    // robot does.
    #[inline(always)]
    fn control_one(
        view: &View,
        controller: &ControllerConfig,
        accepts: KindMask,
        i: usize,
        brain: &mut Brain,
        slot: &mut Slot,
        near: &mut Near,
    ) {
        // Hoisted out of the robot loops by hand: the loads were not.
        let (tick, period) = (view.tick, u64::from(controller.params().leave_period));
        if slot.wake > tick {
            slot.skipped = true;
            return;
        }
        // Its draw is due: if the count it kept still holds and the draw
        // keeps it, the draw is all there is to do.
        if slot.wake == tick {
            let count = slot.count;
            let holds = view
                .stamps
                .is_some_and(|s| count.holds(s, i, tick, &mut near.around));
            if holds && brain.certain_stay(controller, count) {
                slot.wake = tick + period;
                slot.skipped = true;
                return;
            }
        }
        slot.skipped = false;
        let mut senses = Senses::new(view, i, near, &mut slot.count);
        slot.motion = brain.step(&mut senses, controller, accepts);
        slot.crowded = senses.crowded();
        if let Some(wait) = brain.standing_wait(controller) {
            if wait > 0 && !view.reference {
                brain.fast_forward_standing(wait);
                slot.wake = tick + 1 + u64::from(wait);
            }
        }
    }

    /// Control of the robots the calendar says are due; the others stand
    /// between draws and are not looked at.
    fn control_due(
        &self,
        brains: &mut [Brain],
        slots: &mut [Slot],
        near: &mut Near,
        calendar: &mut Calendar,
        due: &mut Vec<u32>,
    ) {
        let view = self.view();
        let tick = self.tick;
        calendar.take_due(tick, |k| slots[k].wake, due);
        // The calendar is a cache of the slots' wake ticks: check it.
        debug_assert!(
            due.iter()
                .map(|&k| k as usize)
                .eq((0..slots.len()).filter(|&k| slots[k].wake <= tick)),
            "tick {tick}: the calendar lost or invented a due robot"
        );
        for &i in due.iter() {
            let k = i as usize;
            let (brain, slot) = (&mut brains[k], &mut slots[k]);
            World::control_one(
                &view,
                &self.controller,
                self.accepts[k],
                k,
                brain,
                slot,
                near,
            );
            calendar.file(i, tick, slot.wake);
        }
    }

    /// Control of every robot, spread over `pool` when given. Returns how
    /// many were due (all of them when in parallel, none counted unless
    /// `COUNT`: only a world with a calendar needs the count, and counting
    /// would cost `argos-2018`, which has none, on every robot-tick).
    fn control_all<const COUNT: bool>(
        &self,
        brains: &mut [Brain],
        slots: &mut [Slot],
        near: &mut Near,
        pool: Option<&Pool>,
    ) -> usize {
        let view = self.view();
        let controller = &self.controller;
        let accepts = &self.accepts;
        let tick = self.tick;
        let control_range =
            |offset: usize, brains: &mut [Brain], slots: &mut [Slot], near: &mut Near| {
                let mut due = 0;
                let robots = brains.iter_mut().zip(slots.iter_mut());
                for (k, ((brain, slot), &accepts)) in robots.zip(&accepts[offset..]).enumerate() {
                    if COUNT {
                        due += usize::from(slot.wake <= tick);
                    }
                    let i = offset + k;
                    World::control_one(&view, controller, accepts, i, brain, slot, near);
                }
                due
            };
        match pool {
            #[cfg(feature = "parallel")]
            Some(pool) => {
                pool.install(|| {
                    brains
                        .par_chunks_mut(PARALLEL_CHUNK)
                        .zip(slots.par_chunks_mut(PARALLEL_CHUNK))
                        .enumerate()
                        .for_each(|(c, (b, t))| {
                            control_range(c * PARALLEL_CHUNK, b, t, &mut Near::new());
                        });
                });
                brains.len()
            }
            _ => control_range(0, brains, slots, near),
        }
    }

    fn finish_tick(&mut self, pool: Option<&Pool>) {
        let act = Actuation {
            drive: self.drive,
            wall_limit: self.wall_limit,
            reference: self.reference,
        };
        let mut lists = Lists {
            moved: std::mem::take(&mut self.moved),
            may_touch: std::mem::take(&mut self.may_touch),
            flipped: std::mem::take(&mut self.flipped),
        };
        lists.moved.clear();
        lists.may_touch.clear();
        lists.flipped.clear();
        match (self.parallel(pool), self.calendar_on) {
            #[cfg(feature = "parallel")]
            (Some(pool), _) => {
                let c = PARALLEL_CHUNK;
                let parts: Vec<Lists> = pool.install(|| {
                    self.slots
                        .par_chunks(c)
                        .zip(self.brains.par_chunks(c))
                        .zip(self.broadcast.par_chunks_mut(c))
                        .zip(self.poses.par_chunks_mut(c))
                        .enumerate()
                        .map(|(k, (((slots, brains), broadcast), poses))| {
                            let mut part = Lists::default();
                            act.range(k * c, slots, brains, broadcast, poses, &mut part);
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
            // (tele-operated ones are woken every tick, so they are among
            // them).
            (None, true) => {
                let poses = &mut self.poses;
                for &i in &self.due {
                    let i = i as usize;
                    let pose = PoseMut {
                        x: &mut poses.x[i],
                        y: &mut poses.y[i],
                        hx: &mut poses.hx[i],
                        hy: &mut poses.hy[i],
                    };
                    let (slot, brain) = (&self.slots[i], &self.brains[i]);
                    act.one(i, slot, brain, &mut self.broadcast[i], pose, &mut lists);
                }
            }
            _ => act.range(
                0,
                &self.slots,
                &self.brains,
                &mut self.broadcast,
                self.poses.as_mut(),
                &mut lists,
            ),
        }
        self.moved = lists.moved;
        self.may_touch = lists.may_touch;
        self.flipped = lists.flipped;
        let seen_at = self.tick + 1;
        if let Some(stamps) = &mut self.stamps {
            for &i in &self.moved {
                let i = i as usize;
                stamps.moved(i, self.poses.x[i], self.poses.y[i], seen_at);
            }
            // Moves are binned first, so a flipped robot's cell is current.
            for &i in &self.flipped {
                stamps.flipped(i as usize, seen_at);
            }
        }
        for &i in &self.moved {
            let i = i as usize;
            self.grid.update(i, self.poses.x[i], self.poses.y[i]);
        }
        if !self.may_touch.is_empty() {
            // Pushes are at most half an overlap, itself at most one step.
            let slack = 4.0 * self.drive.step + 0.01;
            self.contacts.resolve(
                &self.may_touch,
                &mut self.poses,
                &self.ids,
                (!self.reference).then_some(&self.grid),
                slack,
            );
            self.rebin_pushed(self.tick + 1);
        }
        self.tick += 1;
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

    /// The kind of every site, in order.
    pub fn site_kinds(&self) -> Vec<KindId> {
        self.scenario.arena.site_kinds()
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
            + std::mem::size_of::<Brain>()
            + std::mem::size_of::<Slot>()
            + 1
            + 4)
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
struct Actuation {
    drive: Drive,
    wall_limit: f64,
    reference: bool,
}

impl Actuation {
    /// Broadcasts robot i's new state and applies its wheel command,
    /// listing it if it moved (and if it may touch another, and if its
    /// Stay-ness changed).
    #[inline(always)]
    fn one(
        self,
        i: usize,
        slot: &Slot,
        brain: &Brain,
        broadcast: &mut State,
        pose: PoseMut,
        lists: &mut Lists,
    ) {
        // Skipped by control this tick: its brain has not changed since the
        // tick its state was broadcast, and it stands still (unless
        // tele-operated): nothing to do.
        if slot.skipped && slot.motion == Motion::Still {
            debug_assert_eq!(*broadcast, brain.state);
            return;
        }
        if (*broadcast == State::Stay) != (brain.state == State::Stay) {
            lists.flipped.push(i as u32);
        }
        *broadcast = brain.state;
        let PoseMut { x, y, hx, hy } = pose;
        if physics::actuate(&self.drive, slot.motion, x, y, hx, hy) {
            physics::clamp_to_wall(x, y, self.wall_limit);
            lists.moved.push(i as u32);
            if slot.crowded || self.reference {
                lists.may_touch.push(i as u32);
            }
        }
    }
}

impl Actuation {
    /// [`Actuation::one`] for a range of robots from `offset` on, in index
    /// order.
    #[inline(always)]
    fn range(
        self,
        offset: usize,
        slots: &[Slot],
        brains: &[Brain],
        broadcast: &mut [State],
        mut poses: PosesMut,
        lists: &mut Lists,
    ) {
        let robots = slots.iter().zip(brains).zip(broadcast.iter_mut());
        for (k, (((slot, brain), broadcast), pose)) in robots.zip(poses.iter_mut()).enumerate() {
            self.one(offset + k, slot, brain, broadcast, pose, lists);
        }
    }
}

/// What actuating a range of robots found: the robots that moved, those of
/// them that may touch another, and those whose broadcast Stay-ness
/// changed, each in index order.
#[derive(Default)]
struct Lists {
    moved: Vec<u32>,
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
    /// The robot is standing and has nothing to do before this tick.
    wake: u64,
    /// Control skipped the robot this tick (it is waiting for its draw).
    skipped: bool,
    /// Its last count of Stay messages, for reuse.
    count: CountCache,
}

impl Default for Slot {
    fn default() -> Slot {
        Slot {
            motion: Motion::Still,
            crowded: true,
            wake: 0,
            skipped: false,
            count: CountCache::default(),
        }
    }
}

/// Uniform positions without overlap (rejection sampling against a coarse
/// grid, so a million robots place in well under a second) and uniform
/// headings, from the run's placement stream.
fn place_robots(scenario: &Scenario, seed: u64) -> Result<Poses, ScenarioError> {
    let n = scenario.robots as usize;
    let r = scenario.params.robot.body_radius;
    let wall = scenario.arena.radius - r;
    let mut rng = Pcg32::for_purpose(seed, 1);
    let (lo, hi) = match scenario.start {
        StartArea::Disc => (-wall, wall),
        // Centres anywhere in the square, as ARGoS's `distribute` places them.
        StartArea::Square { half_side } => {
            let h = half_side.min(wall);
            (-h, h)
        }
    };
    let min_d2 = 4.0 * r * r;
    // Cells of at least 2 r: a new robot can only overlap robots in the 3 × 3
    // cells around it.
    let extent = hi - lo;
    let cell = (2.0 * r).max(extent / ((4 * n) as f64).sqrt());
    let side = ((extent / cell).ceil() as usize).max(1);
    let mut head = vec![u32::MAX; side * side];
    let mut next = Vec::with_capacity(n);
    let coord = |v: f64| (((v - lo) / cell) as usize).min(side - 1);
    let mut x = Vec::with_capacity(n);
    let mut y = Vec::with_capacity(n);
    let max_attempts = 1000 * n as u64 + 100_000;
    let mut attempts = 0u64;
    while x.len() < n {
        attempts += 1;
        if attempts > max_attempts {
            return Err(ScenarioError::Invalid {
                field: "robots".into(),
                value: n.to_string(),
                expected: format!(
                    "a swarm that fits the start area without overlap (placed {} before giving up)",
                    x.len()
                ),
            });
        }
        let px = lo + extent * rng.uniform();
        let py = lo + extent * rng.uniform();
        if px * px + py * py > wall * wall {
            continue;
        }
        let (cx, cy) = (coord(px), coord(py));
        let mut free = true;
        'cells: for gy in cy.saturating_sub(1)..=(cy + 1).min(side - 1) {
            for gx in cx.saturating_sub(1)..=(cx + 1).min(side - 1) {
                let mut j = head[gy * side + gx];
                while j != u32::MAX {
                    let dx: f64 = x[j as usize] - px;
                    let dy: f64 = y[j as usize] - py;
                    if dx * dx + dy * dy < min_d2 {
                        free = false;
                        break 'cells;
                    }
                    j = next[j as usize];
                }
            }
        }
        if !free {
            continue;
        }
        let c = cy * side + cx;
        next.push(head[c]);
        head[c] = x.len() as u32;
        x.push(px);
        y.push(py);
    }
    let mut hx = Vec::with_capacity(n);
    let mut hy = Vec::with_capacity(n);
    for _ in 0..n {
        let a = 2.0 * std::f64::consts::PI * rng.uniform();
        hx.push(libm::cos(a));
        hy.push(libm::sin(a));
    }
    Ok(Poses { x, y, hx, hy })
}
