//! One run from start to end: build the world, step it, sample the metrics.
//! The result is a pure function of (scenario, seed).

use std::ops::ControlFlow;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::control::Controller;
use crate::error::ScenarioError;
use crate::flock::{self, FlockResult};
use crate::metrics::{self, Series};
use crate::registry;
use crate::scenario::{KindId, Scenario};
use crate::world::{Swarm, World};

/// What one run produces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The run's seed.
    pub seed: u64,
    /// Ticks simulated.
    pub ticks: u64,
    /// Swarm size.
    pub robots: u32,
    /// The paper's informed robots, round(rho_I N).
    pub informed: u32,
    /// Robots of each informed group of [`Scenario::all_groups`].
    pub group_counts: Vec<u32>,
    /// Per-site counts at the last tick.
    pub final_counts: Vec<u32>,
    /// Phi_b at the last tick (0 in an arena without black).
    pub phi_b: f64,
    /// Phi_w at the last tick (0 in an arena without white).
    pub phi_w: f64,
    /// The largest aggregate of each kind at the last tick, robots.
    pub largest: Vec<u32>,
    /// Φ of each kind at the last tick: `largest` / N.
    pub phi: Vec<f64>,
    /// The kind of a > 90 % aggregate at the last tick, if any.
    pub winner: Option<KindId>,
    /// First sampled tick at which the largest aggregate held more than
    /// 90 % of the swarm.
    pub first_tick_over_90: Option<u64>,
    /// The sampled time course.
    pub series: Series,
    /// The flocking metrics, in a scenario with lights (docs/MODEL.md
    /// §10.4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flock: Option<FlockResult>,
    /// Wall time of the stepping alone (set-up excluded), s. Not part of
    /// the run's identity: it varies between machines.
    pub wall_seconds: f64,
}

impl RunResult {
    /// Robot-ticks per second of wall time.
    pub fn robot_ticks_per_second(&self) -> f64 {
        f64::from(self.robots) * self.ticks as f64 / self.wall_seconds.max(1e-12)
    }
}

/// How to step a run.
#[derive(Clone, Copy, Debug, Default)]
pub enum Stepping<'p> {
    /// On the calling thread.
    #[default]
    Serial,
    /// Sensing and control of large swarms spread over a pool.
    Pool(&'p crate::world::Pool),
}

/// Runs `scenario` with `seed` to its end, calling `observe` after every
/// tick (for recording or live viewing; pass `|_| {}` otherwise).
pub fn run_observed(
    scenario: &Scenario,
    seed: u64,
    stepping: Stepping,
    mut observe: impl FnMut(&Swarm),
) -> Result<RunResult, ScenarioError> {
    let result = run_until(scenario, seed, stepping, |w| {
        observe(w);
        ControlFlow::Continue(())
    })?;
    Ok(result.expect("a run that is never stopped finishes"))
}

/// [`run_observed`] that stops when `observe` breaks (Ctrl-C in Python):
/// `None` then, else the same result, bit for bit. The scenario's
/// `[controller]` decides what the robots run: the built-in aggregation
/// controller directly, any other through [`crate::registry`].
pub fn run_until(
    scenario: &Scenario,
    seed: u64,
    stepping: Stepping,
    mut observe: impl FnMut(&Swarm) -> ControlFlow<()>,
) -> Result<Option<RunResult>, ScenarioError> {
    if scenario.controller.name == registry::AGGREGATION {
        drive(
            World::new(scenario, seed)?,
            scenario,
            stepping,
            &mut observe,
        )
    } else if scenario.controller.name == crate::flocking::FLOCKING {
        let controller = crate::flocking::Flocking::from_scenario(scenario)?;
        let spatial = scenario.robots as usize >= crate::world::SPATIAL_LAYOUT_THRESHOLD;
        drive(
            World::with_controller(scenario, seed, controller, spatial)?,
            scenario,
            stepping,
            &mut observe,
        )
    } else {
        registry::lookup(&scenario.controller.name)?.run(scenario, seed, stepping, &mut observe)
    }
}

/// Steps `world`, made from `scenario`, to the scenario's end and samples
/// the metrics: the body of every run, whatever its controller. A
/// controller fault ends the run with [`ScenarioError::Controller`].
pub fn drive<C: Controller>(
    world: World<C>,
    scenario: &Scenario,
    stepping: Stepping,
    observe: &mut registry::Observe<'_>,
) -> Result<Option<RunResult>, ScenarioError> {
    drive_with(world, scenario, stepping, |_| Ok(()), observe)
}

/// [`drive`] that calls `before` ahead of every tick: where a batched
/// controller ([`crate::batch`]) observes and commands the swarm. A fault
/// from `before` ends the run as a fault of the world does.
pub fn drive_with<C: Controller>(
    mut world: World<C>,
    scenario: &Scenario,
    stepping: Stepping,
    mut before: impl FnMut(&mut World<C>) -> Result<(), crate::control::Fault>,
    observe: &mut registry::Observe<'_>,
) -> Result<Option<RunResult>, ScenarioError> {
    let site_kinds = world.site_kinds();
    let sites = site_kinds.len();
    let mut series = Series::new(sites);
    let mut counts = vec![0u32; sites];
    let mut first_over = None;
    let k = scenario.sample_every;
    let lights = &scenario.arena.lights;
    let range = flock::group_range(scenario);
    let mut flock =
        (!lights.is_empty()).then(|| FlockResult::new(world.flock_snapshot(range).centroid));
    let start = Instant::now();
    for tick in 1..=scenario.ticks {
        before(&mut world).map_err(|f| ScenarioError::Controller(Box::new(f)))?;
        match stepping {
            Stepping::Serial => world.step(),
            Stepping::Pool(pool) => world.step_in(pool),
        }
        if let Some(fault) = world.fault() {
            return Err(ScenarioError::Controller(Box::new(fault.clone())));
        }
        if observe(world.swarm()).is_break() {
            return Ok(None);
        }
        if tick % k == 0 || tick == scenario.ticks {
            world.site_counts(&mut counts);
            series.push(tick, &counts);
            if first_over.is_none() && metrics::over_90(&counts, scenario.robots) {
                first_over = Some(tick);
            }
            if let Some(flock) = &mut flock {
                flock.push(tick, world.flock_snapshot(range), lights);
            }
        }
    }
    let wall_seconds = start.elapsed().as_secs_f64();
    let mut result = result(
        scenario,
        world.seed(),
        &site_kinds,
        counts,
        first_over,
        series,
        wall_seconds,
    );
    result.flock = flock;
    Ok(Some(result))
}

/// The run's result from its final counts and sampled series.
pub fn result(
    scenario: &Scenario,
    seed: u64,
    site_kinds: &[KindId],
    counts: Vec<u32>,
    first_over: Option<u64>,
    series: Series,
    wall_seconds: f64,
) -> RunResult {
    let kinds = &scenario.arena.kinds;
    let largest = metrics::largest_per_kind(&counts, site_kinds, kinds.len());
    let (phi_b, phi_w) = metrics::PaperKinds::of(kinds).phis(&largest, scenario.robots);
    let n = f64::from(scenario.robots);
    RunResult {
        seed,
        ticks: scenario.ticks,
        robots: scenario.robots,
        informed: scenario.informed_count(),
        group_counts: scenario.group_counts(),
        winner: metrics::winner(&counts, site_kinds, scenario.robots),
        final_counts: counts,
        phi_b,
        phi_w,
        phi: largest.iter().map(|&c| f64::from(c) / n).collect(),
        largest,
        first_tick_over_90: first_over,
        series,
        flock: None,
        wall_seconds,
    }
}

/// Runs `scenario` with `seed` on the calling thread.
pub fn run(scenario: &Scenario, seed: u64) -> Result<RunResult, ScenarioError> {
    run_observed(scenario, seed, Stepping::Serial, |_| {})
}
