//! The probabilistic finite-state controller of docs/MODEL.md §3: Random
//! Walk, Stay (with its walk-in) and Leave, with obstacle avoidance and the
//! P_stay / P_leave draws.
//!
//! The machine is the authors' controller (`footbot_aggregation.cpp`)
//! step for step: the same counters, updated in the same order, with the
//! same wheel command kept from tick to tick unless something sets a new
//! one. Each difference between the paper's text and that code is a
//! parameter ([`ControllerParams`]), so that both profiles, and any mix of
//! them, run through the one machine.
//!
//! It is the first client of the controller API ([`crate::control`]):
//! [`Aggregation`] holds the constants all robots share, and each robot's
//! state is a small [`Brain`] value. A tick of control reads the senses
//! through [`Io`] (lazily) and returns the wheel command for the tick. All
//! randomness comes from the robot's own stream.
//!
//! A robot standing on a floor it has confirmed, with noiseless sensors,
//! does nothing until it is disturbed but wait for its P_leave draws. It
//! reads its stream ahead (on a copy) to see which of its coming draws it
//! survives with the messages it hears now, and promises quiet until the
//! first it might not, ended early by a change in its neighbourhood seen at
//! one of the draws before. When it is next stepped it catches up from the
//! tick it is given: the ticks it waited, and the draws it survived.

use crate::control::{Command, Controller, Io, Sensors};
use crate::params::{
    ControllerParams, MemoryScope, ObstacleReaction, OverSiteWalk, Params, Perception,
    RejectedSite, RememberAt, StepCounter, TurnEnd, TurnExecution, Walk, WalkInLimit,
};
use crate::rng::{wrapped_cauchy, HighSays, Pcg32, Threshold};
use crate::scenario::{KindMask, ALL_KINDS};
pub use crate::state::{Motion, State};

/// The aggregation controller: the constants derived once from
/// [`ControllerParams`].
#[derive(Clone, Debug)]
pub struct Aggregation {
    params: ControllerParams,
    turn_per_tick: f64,
    /// P_stay(n) for n = 0..len (n capped; ends where it stops changing).
    stay_table: Vec<f64>,
    /// P_leave(n) likewise.
    leave_table: Vec<f64>,
    /// With ground noise: the probability that k sensors over a site all
    /// miss it, for k = 0..=4 (`None`: no noise, nothing is drawn).
    miss_all: Option<[f64; 5]>,
    /// The largest n a count can give (after the cap): the limit of the
    /// counts a remembering law needs in full.
    n_max: u32,
    /// Which robots leave by the count they remember, in this run
    /// (`None`: none, and nothing is remembered).
    remembering: Option<MemoryScope>,
    /// When they take it.
    remember_at: RememberAt,
}

impl Aggregation {
    /// Derives the controller constants; `robots` bounds n when uncapped.
    pub fn new(params: &Params, robots: u32) -> Aggregation {
        let c = params.controller.clone();
        let n_max = c.capped(robots.saturating_sub(1));
        let miss_all = (c.ground_noise > 0.0).then(|| {
            // A sensor over a site reads the site's value plus N(0, sigma)
            // and recognises it within the tolerance.
            let hit = libm::erf(c.ground_tolerance / (c.ground_noise * std::f64::consts::SQRT_2));
            std::array::from_fn(|k| (1.0 - hit).powi(k as i32))
        });
        Aggregation {
            stay_table: probability_table(n_max, |n| c.p_stay(n), |n| c.stay_settled(n)),
            leave_table: probability_table(n_max, |n| c.p_leave(n), |n| c.leave_settled(n)),
            turn_per_tick: params.robot.turn_per_tick(),
            miss_all,
            n_max,
            remembering: c.law.remembers(),
            remember_at: c.law.remembers_at().unwrap_or_default(),
            params: c,
        }
    }

    /// The controller of `scenario`'s runs: [`Aggregation::new`], with the
    /// run's informed robots known to a law whose scope depends on them.
    pub fn for_scenario(scenario: &crate::scenario::Scenario) -> Aggregation {
        let informed = scenario.group_counts().iter().any(|&n| n > 0);
        Aggregation::new(&scenario.params, scenario.robots).with_informed(informed)
    }

    /// This controller in a run with informed robots (`informed`) or
    /// without: under [`MemoryScope::UninformedIfInformed`], a run without
    /// has no robot that remembers.
    pub fn with_informed(mut self, informed: bool) -> Aggregation {
        if self.remembering == Some(MemoryScope::UninformedIfInformed) && !informed {
            self.remembering = None;
        }
        self
    }

    /// Whether a robot accepting `accepts` leaves by the count it
    /// remembers.
    fn remembers_for(&self, accepts: KindMask) -> bool {
        match self.remembering {
            None => false,
            Some(MemoryScope::All) => true,
            Some(MemoryScope::Uninformed | MemoryScope::UninformedIfInformed) => {
                accepts == ALL_KINDS
            }
        }
    }

    /// The parameters this was derived from.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// Whether a standing robot's ground check is random (then it must be
    /// stepped every tick).
    pub fn noisy_ground(&self) -> bool {
        self.miss_all.is_some()
    }

    /// Smallest n with P_stay(n) > u: the robot joins iff it receives at
    /// least that many Stay messages. `None`: it cannot join.
    fn join_threshold(&self, u: f64) -> Option<u32> {
        self.stay_table
            .iter()
            .position(|&p| u < p)
            .map(|m| m as u32)
    }

    /// Smallest n with P_leave(n) ≤ u: the robot leaves iff it receives
    /// fewer. `None`: it leaves whatever n is.
    fn leave_threshold(&self, u: f64) -> Option<u32> {
        self.leave_table
            .iter()
            .position(|&p| u >= p)
            .map(|m| m as u32)
    }

    /// The turn angle of a walk other than the paper's, rad in (−π, π].
    fn walk_turn(&self, rng: &mut Pcg32) -> f64 {
        let p = &self.params;
        match p.walk {
            Walk::WrappedCauchy => wrapped_cauchy(rng, p.cauchy_rho),
            Walk::Correlated => {
                let theta = p.walk_sigma * rng.normal();
                // Wrapped onto (−π, π].
                let w = theta.rem_euclid(std::f64::consts::TAU);
                if w > std::f64::consts::PI {
                    w - std::f64::consts::TAU
                } else {
                    w
                }
            }
            Walk::Levy => std::f64::consts::PI * (2.0 * rng.uniform() - 1.0),
        }
    }

    /// A Lévy step's length, ticks: the Pareto quantile l = l₀ u^(−1/(μ−1))
    /// of the density ∝ l^(−μ) on l ≥ l₀ = `step_ticks`, capped at
    /// `levy_max_ticks`.
    fn levy_step(&self, rng: &mut Pcg32) -> u32 {
        let p = &self.params;
        let u = 1.0 - rng.uniform(); // in (0, 1]
        let l = f64::from(p.step_ticks) * libm::pow(u, -1.0 / (p.levy_mu - 1.0));
        l.min(f64::from(p.levy_max_ticks)).floor() as u32
    }

    fn turn_ticks(&self, theta: f64) -> u32 {
        let a = theta.abs();
        match self.params.turn_execution {
            TurnExecution::Exact => (a / self.turn_per_tick).round() as u32,
            TurnExecution::Argos2018 => {
                ((40.0 * a).round_ties_even() / std::f64::consts::PI).trunc() as u32
            }
        }
    }

    /// The walk-in budget a robot gets back on a random-walk tick off a site.
    fn fresh_budget(&self) -> u32 {
        match self.params.walk_in_limit {
            WalkInLimit::Fixed => self.params.walk_in_max,
            WalkInLimit::StepLength => self.params.step_ticks,
        }
    }
}

/// P(n) for n = 0..=n_max, cut where the law has `settled` (for the
/// exponential law, where its exponential term has vanished): beyond that
/// index P(n) is exactly P(last), so a count need never go further (and an
/// uncapped million-robot swarm needs no million-entry table). The laws
/// never let P_stay fall or P_leave rise with n, which the thresholds
/// below rely on.
fn probability_table(
    n_max: u32,
    p: impl Fn(u32) -> f64,
    settled: impl Fn(u32) -> bool,
) -> Vec<f64> {
    let mut table = vec![p(0)];
    for n in 1..=n_max {
        if settled(n) {
            break;
        }
        table.push(p(n));
    }
    table
}

/// What a site test found under the robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Found {
    /// No site (grey floor, or a site the noisy readings missed).
    Nothing,
    /// A site the robot may rest on.
    Acceptable,
    /// A site the robot, informed, rejects.
    Rejected,
}

/// One robot's controller state: the authors' variables, named.
/// Equality compares what the robot does, not how far ahead it reads its
/// stream (`quiet_since`, `quiet_for`, `ahead`: bookkeeping for the world's
/// skipping, which a robot stepped every tick keeps differently).
#[derive(Clone, Debug)]
pub struct Brain {
    /// The robot's own random stream.
    pub rng: Pcg32,
    /// The controller state (broadcast at the end of the tick).
    pub state: State,
    /// The wheel command in force: it stays until something sets another.
    pub wheels: Motion,
    /// Ticks of the current avoidance turn still to come; control is
    /// suspended until they are done.
    avoid: u32,
    /// Ticks of the current straight step done, or of the current turn.
    counter: u32,
    /// Ticks of the current straight step (`step_ticks` but in a Lévy
    /// walk).
    step_len: u32,
    /// The random-walk turn in progress: counter-clockwise?, its ticks.
    turn: Option<(bool, u32)>,
    /// Over an acceptable site on the previous random-walk tick (for the
    /// periodic P_stay draws).
    over_site: bool,
    /// Ticks since the last P_stay draw over the site.
    since_draw: u32,
    /// Walk-in ticks done (w).
    walked: u32,
    /// Walk-in budget (B).
    budget: u32,
    /// Border-turn ticks done (t).
    border: u32,
    /// Joined without a random-walk tick off the site since it last left
    /// (the code's `spotFlag`): no border turns then.
    rejoined: bool,
    /// Standing ticks since the last P_leave draw.
    waited: u32,
    /// The last step ended with the ground confirmed acceptable under a
    /// still robot: only then may its waiting ticks be skipped (a walk-in
    /// can end, on an obstacle, over a site it does not accept).
    grounded: bool,
    /// The tick it last promised quiet at ([`NOT_QUIET`]: it did not).
    quiet_since: u64,
    /// How long that quiet was to last, ticks.
    quiet_for: u32,
    /// How many coming draws it reads ahead when it settles: doubled each
    /// time a quiet runs its course, none after the neighbourhood cut one
    /// short (reading ahead pays only where the neighbourhood is stable).
    ahead: u8,
    /// X, the neighbours it counted at its P_stay draw (or at its
    /// walk-in's end), for a law that remembers it (the code's
    /// `numOfNeighboursWhileJoining`; −1: none).
    remembered: i32,
}

impl PartialEq for Brain {
    fn eq(&self, other: &Brain) -> bool {
        fn behaviour(b: &Brain) -> impl PartialEq + '_ {
            (
                (
                    &b.rng, b.state, b.wheels, b.avoid, b.counter, b.turn, b.step_len,
                ),
                (b.over_site, b.since_draw, b.walked, b.budget, b.border),
                (b.rejoined, b.waited, b.grounded, b.remembered),
            )
        }
        behaviour(self) == behaviour(other)
    }
}

/// [`Brain`]'s `quiet_since` when its last step promised nothing.
const NOT_QUIET: u64 = u64::MAX;

impl Brain {
    /// A robot at the start of a run: in random walk, at the start of a
    /// straight step.
    pub fn new(rng: Pcg32, cfg: &Aggregation) -> Brain {
        Brain {
            rng,
            state: State::RandomWalk,
            wheels: Motion::Still,
            avoid: 0,
            counter: 0,
            step_len: cfg.params.step_ticks,
            turn: None,
            over_site: false,
            since_draw: 0,
            walked: 0,
            budget: cfg.params.walk_in_max,
            border: 0,
            rejoined: false,
            waited: 0,
            grounded: false,
            quiet_since: NOT_QUIET,
            quiet_for: 0,
            ahead: 0,
            remembered: -1,
        }
    }

    /// Whether its variables are sure to be those of the last tick: false
    /// from a promise (quiet or cruising) to its next step, since the
    /// world may skip it meanwhile and it brings itself up to date only
    /// then.
    pub fn is_current(&self) -> bool {
        self.quiet_since == NOT_QUIET
    }

    /// Whether the robot is standing still in Stay (its walk-in is over).
    pub fn standing(&self) -> bool {
        self.state == State::Stay && self.walked >= self.budget
    }

    /// One tick of control for a robot that rests only on the kinds in
    /// `io.accepts()` ([`ALL_KINDS`] unless it is informed).
    #[inline(always)]
    pub fn step(&mut self, s: &mut Io<Aggregation>, cfg: &Aggregation) -> Motion {
        let p = &cfg.params;
        // Standing on a floor confirmed at its last step, and not disturbed
        // since: the floor is as it was, so only the P_leave draws matter
        // (the general path below, shortened).
        if self.grounded
            && self.avoid == 0
            && self.state == State::Stay
            && self.walked >= self.budget
            && !s.disturbed()
            && !cfg.noisy_ground()
        {
            self.border = 0;
            if self.waited + 1 < p.leave_period {
                self.waited += 1;
            } else {
                self.waited = 0;
                if self.leave_draw(s, cfg) {
                    self.grounded = false;
                    self.leave(s, cfg);
                    return self.wheels;
                }
            }
            self.wheels = Motion::Still;
            return Motion::Still;
        }
        let accepts = s.accepts();
        let was_grounded = std::mem::replace(&mut self.grounded, false);
        if self.avoid > 0 {
            self.avoid -= 1;
            return self.wheels;
        }
        match self.state {
            State::RandomWalk => self.walk_step(s, cfg, accepts),
            State::Stay => self.stay_step(s, cfg, accepts, was_grounded),
            State::Leave => self.leave_step(s, cfg, accepts),
        }
        self.wheels
    }

    /// The site test: which site the ground sensors report, under `rule`,
    /// with the controller's reading noise, and whether this robot (which
    /// accepts the kinds `accepts`) may rest on it.
    #[inline(always)]
    fn find(
        &mut self,
        s: &mut Io<Aggregation>,
        cfg: &Aggregation,
        accepts: KindMask,
        rule: Perception,
    ) -> Found {
        let under = s.ground();
        let site = match (rule, cfg.miss_all) {
            (Perception::AllSensors, miss) => {
                let first = under[0];
                let all = first.is_some() && under.iter().all(|&k| k == first);
                // Every sensor must recognise it.
                let seen = all && miss.is_none_or(|m| self.rng.uniform() < all_hit(m));
                first.filter(|_| seen)
            }
            (Perception::AnySensor, None) => under.iter().flatten().next().copied(),
            (Perception::AnySensor, Some(miss)) => {
                // The code tests black readings first, then white: kinds in
                // the arena's order, each with one draw for the sensors on
                // it. Sites of one kind never lie under the sensors together.
                let mut found = None;
                let mut tested: KindMask = 0;
                loop {
                    // The lowest kind under a sensor not yet tested.
                    let next = under
                        .iter()
                        .flatten()
                        .map(|&k| s.kind(k))
                        .filter(|&kind| tested & (1 << kind) == 0)
                        .min();
                    let Some(kind) = next else { break };
                    tested |= 1 << kind;
                    let mut on = under.iter().flatten().filter(|&&k| s.kind(k) == kind);
                    let Some(&k) = on.next() else { continue };
                    let sensors = 1 + on.count();
                    if self.rng.uniform() >= miss[sensors] {
                        found = Some(k);
                        break;
                    }
                }
                found
            }
        };
        match site {
            None => Found::Nothing,
            Some(k) if accepts != ALL_KINDS && accepts & (1 << s.kind(k)) == 0 => Found::Rejected,
            Some(_) => Found::Acceptable,
        }
    }

    /// Random walk: the site test; off a site, the walk; over a site, the
    /// P_stay draws (and the walk, if the profile goes on walking).
    fn walk_step(&mut self, s: &mut Io<Aggregation>, cfg: &Aggregation, accepts: KindMask) {
        let p = &cfg.params;
        let over = match self.find(s, cfg, accepts, p.perception) {
            Found::Nothing => false,
            Found::Acceptable => true,
            Found::Rejected => p.rejected_site == RejectedSite::DrawAndLeave,
        };
        if !over {
            self.off_site(cfg);
            self.walk_motion(s, cfg);
            return;
        }
        let draw = !self.over_site || self.since_draw + 1 >= p.stay_period;
        self.since_draw = if draw { 0 } else { self.since_draw + 1 };
        self.over_site = true;
        if draw && self.join_draw(s, cfg) {
            self.state = State::Stay;
            self.over_site = false;
            self.confirm_stay(s, cfg, accepts, false);
            return;
        }
        if p.over_site_walk == OverSiteWalk::Continue {
            self.walk_motion(s, cfg);
        }
    }

    /// The P_stay draw, decided by the smallest count that joins: the same
    /// outcome as comparing u with P_stay(n) (tested), with no more
    /// messages counted than it needs.
    fn join_draw(&mut self, s: &mut Io<Aggregation>, cfg: &Aggregation) -> bool {
        let u = self.rng.uniform();
        if cfg.remembering.is_some() && self.remembered < 0 && cfg.remember_at == RememberAt::Join {
            // The code takes X in the P_stay computation, for every robot.
            self.remembered = s.stay_messages(cfg.n_max) as i32;
        }
        match cfg.join_threshold(u) {
            None => false,
            Some(0) => true,
            Some(m) => s.stay_messages(m) >= m,
        }
    }

    /// The P_leave draw, likewise.
    fn leave_draw(&mut self, s: &mut Io<Aggregation>, cfg: &Aggregation) -> bool {
        let u = self.rng.uniform();
        // One test on the hot path; the laws that remember, out of line.
        if cfg.remembering.is_some() {
            if let Some(leaves) = self.remembering_leave(s, cfg, u) {
                return leaves;
            }
        }
        match cfg.leave_threshold(u) {
            None => true,
            Some(m) => s.stay_messages(m) < m,
        }
    }

    /// The P_leave draw u under a law that remembers X: the decision, or
    /// `None` for a robot outside its scope (which draws e^(−b n)).
    #[cold]
    #[inline(never)]
    fn remembering_leave(
        &mut self,
        s: &mut Io<Aggregation>,
        cfg: &Aggregation,
        u: f64,
    ) -> Option<bool> {
        if self.remembered < 0 && cfg.remember_at == RememberAt::WalkInEnd {
            // The code's join draw at the walk-in's end (P = 1): it takes X
            // and stays, for every robot.
            self.remembered = s.stay_messages(cfg.n_max) as i32;
            return Some(false);
        }
        if !cfg.remembers_for(s.accepts()) {
            return None;
        }
        let n = s.stay_messages(cfg.n_max);
        if n == 0 && s.accepts() == ALL_KINDS && cfg.params.law.lone_leaves() {
            return Some(true);
        }
        Some(u < cfg.params.p_leave_remembering(n, self.remembered))
    }

    /// The turn of a walk other than the paper's, out of the hot loop's
    /// line (drawn once per step); a Lévy walk draws the length of the
    /// step after the turn with it.
    #[cold]
    #[inline(never)]
    fn other_walk_turn(&mut self, cfg: &Aggregation) -> f64 {
        let theta = cfg.walk_turn(&mut self.rng);
        if cfg.params.walk == Walk::Levy {
            self.step_len = cfg.levy_step(&mut self.rng);
        }
        theta
    }

    /// The random walk's motion: a straight step of `step_len`, then a
    /// turn, then the next step.
    #[inline(always)]
    fn walk_motion(&mut self, s: &mut Io<Aggregation>, cfg: &Aggregation) {
        if self.turn.is_none() && self.counter < self.step_len {
            let avoiding = self.move_step(s, cfg);
            if avoiding && cfg.params.step_counter == StepCounter::Restart {
                self.counter = 0;
            } else {
                self.counter += 1;
            }
            return;
        }
        let (left, ticks) = match self.turn {
            Some(turn) => turn,
            None => {
                self.counter = 0;
                let theta = if cfg.params.walk == Walk::WrappedCauchy {
                    wrapped_cauchy(&mut self.rng, cfg.params.cauchy_rho)
                } else {
                    self.other_walk_turn(cfg)
                };
                let turn = (theta > 0.0, cfg.turn_ticks(theta));
                self.turn = Some(turn);
                turn
            }
        };
        if self.counter < ticks {
            self.wheels = turn_motion(left);
            self.counter += 1;
            return;
        }
        self.counter = 0;
        self.turn = None;
        if cfg.params.turn_end == TurnEnd::Immediate {
            self.walk_motion(s, cfg);
        }
    }

    /// Forward with the obstacle test (the code's `MoveStep`). Returns
    /// whether it started an avoidance turn.
    #[inline(always)]
    fn move_step(&mut self, s: &mut Io<Aggregation>, cfg: &Aggregation) -> bool {
        if !s.obstacle() {
            self.wheels = Motion::Forward;
            return false;
        }
        let p = &cfg.params;
        let ticks = match p.obstacle {
            ObstacleReaction::RandomTurn => {
                let angle = std::f64::consts::PI * self.rng.uniform();
                let left = self.rng.coin();
                let ticks = (angle / cfg.turn_per_tick).round() as u32;
                self.wheels = if ticks == 0 {
                    Motion::Still
                } else {
                    turn_motion(left)
                };
                // This tick is the turn's first.
                ticks.saturating_sub(1)
            }
            ObstacleReaction::TimedCcw {
                min_ticks,
                max_ticks,
            } => {
                self.wheels = Motion::TurnLeft;
                self.rng.range_inclusive(min_ticks, max_ticks)
            }
        };
        self.avoid = ticks;
        if !self.rejoined {
            self.border = 0;
        }
        if self.walked > p.walk_in_min {
            self.walked = self.budget;
        }
        true
    }

    /// Stay: the walk-in until its budget is spent, then standing with the
    /// P_leave draws.
    fn stay_step(
        &mut self,
        s: &mut Io<Aggregation>,
        cfg: &Aggregation,
        accepts: KindMask,
        was_grounded: bool,
    ) {
        let p = &cfg.params;
        if self.walked < self.budget {
            self.move_step(s, cfg);
            self.walked += 1;
            if self.walked > p.walk_in_min && !self.rejoined {
                if s.ground().contains(&None) {
                    if self.border < p.border_turn_max {
                        self.wheels = Motion::TurnRight;
                        self.border += 1;
                    }
                    self.budget = border_budget(p.border_budget_factor, self.walked);
                } else if self.border > 0 && self.border < p.border_turn_max {
                    self.wheels = Motion::TurnRight;
                    self.border += 1;
                }
            } else if self.find(s, cfg, accepts, p.perception) == Found::Nothing {
                self.state = State::RandomWalk;
                self.move_step(s, cfg);
                self.border = 0;
                self.restart_step(cfg);
            }
            return;
        }
        self.border = 0;
        if self.waited + 1 < p.leave_period {
            self.waited += 1;
            self.confirm_stay(s, cfg, accepts, was_grounded);
        } else {
            self.waited = 0;
            if self.leave_draw(s, cfg) {
                self.leave(s, cfg);
            } else {
                self.confirm_stay(s, cfg, accepts, was_grounded);
            }
        }
    }

    /// Stay confirmed on the ground (the code's `UpdateState(STAY)`): still
    /// wheels if any sensor is on an acceptable site, else Leave.
    ///
    /// `was_grounded`: the previous step confirmed the ground. With
    /// noiseless sensors the check then reads what it read, unless the
    /// robot was disturbed since ([`Io::disturbed`]): the check is skipped.
    fn confirm_stay(
        &mut self,
        s: &mut Io<Aggregation>,
        cfg: &Aggregation,
        accepts: KindMask,
        was_grounded: bool,
    ) {
        self.state = State::Stay;
        let known = was_grounded && !cfg.noisy_ground() && !s.disturbed();
        if known || self.find(s, cfg, accepts, Perception::AnySensor) == Found::Acceptable {
            self.wheels = Motion::Still;
            self.grounded = true;
        } else {
            self.leave(s, cfg);
        }
    }

    fn leave(&mut self, s: &mut Io<Aggregation>, cfg: &Aggregation) {
        self.state = State::Leave;
        self.rejoined = true;
        if cfg.params.law.forgets_on_leave() {
            self.remembered = -1;
        }
        self.move_step(s, cfg);
    }

    /// Leave: forward until the site is no longer perceived, then (with no
    /// new command that tick) random walk.
    fn leave_step(&mut self, s: &mut Io<Aggregation>, cfg: &Aggregation, accepts: KindMask) {
        if self.find(s, cfg, accepts, cfg.params.perception) == Found::Acceptable {
            self.move_step(s, cfg);
        } else {
            self.state = State::RandomWalk;
            self.restart_step(cfg);
        }
    }

    fn restart_step(&mut self, cfg: &Aggregation) {
        if cfg.params.step_counter == StepCounter::Restart {
            self.counter = 0;
            self.turn = None;
        }
    }

    /// Whether the robot stands on a floor it confirmed at this step, with
    /// noiseless sensors: until it is disturbed, it then does nothing but
    /// wait for its P_leave draws.
    fn settled(&self, cfg: &Aggregation) -> bool {
        self.standing() && self.grounded && !cfg.noisy_ground()
    }

    /// How many of its coming P_leave draws keep the robot whatever they
    /// draw, given the Stay messages it hears now: its stream is read
    /// ahead (on a copy) for up to [`LOOKAHEAD`] draws, the messages are
    /// counted as far as the largest threshold among them needs, and the
    /// draws that count reaches are certain stays while the neighbourhood
    /// stays as it is.
    fn certain_stays(&self, cfg: &Aggregation, io: &mut Io<Aggregation>) -> u32 {
        let ahead = usize::from(self.ahead);
        // A remembered count makes P_leave rise with n as well as fall:
        // no draw is certain.
        if ahead == 0 || cfg.remembers_for(io.accepts()) {
            return 0;
        }
        let mut rng = self.rng.clone();
        let mut high = [0u32; LOOKAHEAD];
        let mut lowest = u32::MAX;
        for hi in &mut high[..ahead] {
            *hi = rng.uniform_high();
            lowest = lowest.min(*hi);
        }
        // P_leave(n) does not increase with n (b >= 0), so a draw u is a
        // stay at the count heard exactly when u >= P_leave(heard), and the
        // lowest draw needs the most messages: one table search, not one a
        // draw (on the lowest high output, a lower bound of the lowest
        // draw, which can only count further). A draw below every entry
        // leaves whatever it hears.
        let table = &cfg.leave_table;
        let floor = f64::from(lowest) * (1.0 / (1u64 << 32) as f64);
        let most = cfg.leave_threshold(floor).unwrap_or(table.len() as u32 - 1);
        let heard = (io.stay_messages(most) as usize).min(table.len() - 1);
        let stay = Threshold::new(table[heard]);
        let high = &high[..ahead];
        let certain = high
            .iter()
            .position(|&hi| stay.high(hi) != HighSays::AtLeast)
            .unwrap_or(ahead);
        if certain < ahead && stay.high(high[certain]) == HighSays::Undecided {
            // The low output of that draw decides (about one draw in 2³²):
            // read it again, and go on from there.
            let mut at = self.rng.clone();
            at.skip_uniforms(certain as u64);
            let (hi, lo) = (at.next_u32(), at.next_u32());
            if stay.decide(hi, lo) {
                return self.certain_after(certain + 1, stay, high);
            }
        }
        certain as u32
    }

    /// [`Brain::certain_stays`] on from draw `from`, a certain stay decided
    /// by its low output: the rare path, each draw in full.
    #[cold]
    fn certain_after(&self, from: usize, stay: Threshold, high: &[u32]) -> u32 {
        let mut at = self.rng.clone();
        at.skip_uniforms(from as u64);
        let mut certain = from;
        for _ in &high[from..] {
            let (hi, lo) = (at.next_u32(), at.next_u32());
            if !stay.decide(hi, lo) {
                break;
            }
            certain += 1;
        }
        certain as u32
    }

    /// The ticks ahead whose steps are known now, which the world may skip
    /// ([`Command::cruise_until`]): the rest of an avoidance turn, which
    /// reads nothing; the rest of a random walk's straight step, while the
    /// floor is grey and there is no obstacle; the rest of its turn, while
    /// the floor is grey.
    #[inline(always)]
    fn cruise(&mut self, tick: u64, wheels: Motion) -> Command {
        const STRAIGHT: Sensors = Sensors::PROXIMITY.and(Sensors::GROUND);
        let (ahead, clear) = if self.avoid > 0 {
            debug_assert_eq!(wheels, self.wheels);
            (self.avoid, Sensors::NONE)
        } else if self.state != State::RandomWalk {
            return Command::drive(wheels);
        } else {
            match self.turn {
                None if wheels == Motion::Forward => {
                    (self.step_len.saturating_sub(self.counter), STRAIGHT)
                }
                Some((left, ticks)) if wheels == turn_motion(left) => {
                    (ticks.saturating_sub(self.counter), Sensors::GROUND)
                }
                _ => return Command::drive(wheels),
            }
        };
        if ahead == 0 || wheels == Motion::Still {
            return Command::drive(wheels);
        }
        self.quiet_since = tick;
        Command::cruise_until(wheels, tick + u64::from(ahead) + 1, clear)
    }

    /// Brings a robot that promised at tick `since` to cruise up to tick
    /// `now` (before its step there), as if it had been stepped on every
    /// tick between: each was a tick of its avoidance turn, or a walk's
    /// tick on the grey floor (which resets the walk-in's variables) with
    /// the straight step or the turn going on.
    fn catch_up_cruise(&mut self, cfg: &Aggregation, since: u64, now: u64) {
        let gap = now.saturating_sub(since + 1) as u32;
        if gap == 0 {
            return;
        }
        self.grounded = false;
        if self.avoid > 0 {
            self.avoid -= gap;
            return;
        }
        self.counter += gap;
        self.off_site(cfg);
    }

    /// A random-walk tick off every site: the walk-in's variables reset.
    #[inline(always)]
    fn off_site(&mut self, cfg: &Aggregation) {
        self.walked = 0;
        self.waited = 0;
        self.border = 0;
        self.rejoined = false;
        self.budget = cfg.fresh_budget();
        self.over_site = false;
    }

    /// Brings a robot that promised quiet at tick `since` up to tick `now`
    /// (before its step there), as if it had been stepped on every tick
    /// between: each was a waiting tick, and each P_leave draw among them
    /// one it survived (the world steps it by the first it might not).
    fn catch_up(&mut self, cfg: &Aggregation, since: u64, now: u64) {
        let period = u64::from(cfg.params.leave_period);
        let gap = now - since - 1;
        let to_draw = period - u64::from(self.waited);
        if gap < to_draw {
            self.waited += gap as u32;
            return;
        }
        let after = gap - to_draw;
        self.rng.skip_uniforms(after / period + 1);
        self.waited = (after % period) as u32;
    }
}

/// The most P_leave draws a settled robot reads ahead.
const LOOKAHEAD: usize = 16;

impl Controller for Aggregation {
    type Robot = Brain;
    const SENSORS: Sensors = Sensors::PROXIMITY.and(Sensors::GROUND).and(Sensors::RAB);

    fn name(&self) -> &str {
        "aggregation"
    }

    fn robot(&self, _id: u32, rng: Pcg32) -> Brain {
        Brain::new(rng, self)
    }

    /// In Stay with its walk-in ahead of it, as on the tick it joined from
    /// the random walk: it walks in, then waits and draws P_leave.
    fn resting(&self, _id: u32, rng: Pcg32) -> Option<Brain> {
        let mut b = Brain::new(rng, self);
        b.state = State::Stay;
        b.budget = self.fresh_budget();
        Some(b)
    }

    /// A settled robot promises quiet until the first of its coming
    /// P_leave draws that is not a certain stay, with its neighbourhood
    /// checked at each draw before (a change there may change the count).
    #[inline(always)]
    fn step(&self, robot: &mut Brain, io: &mut Io<'_, '_, Self>) -> Command {
        let tick = io.tick();
        if robot.quiet_since != NOT_QUIET {
            // A quiet is still, a cruise moves, and a skipped robot's
            // wheels stay as they were.
            if robot.wheels != Motion::Still {
                robot.catch_up_cruise(self, robot.quiet_since, tick);
            } else {
                robot.catch_up(self, robot.quiet_since, tick);
                let ran_its_course = tick >= robot.quiet_since + u64::from(robot.quiet_for);
                robot.ahead = if ran_its_course {
                    (2 * robot.ahead).clamp(1, LOOKAHEAD as u8)
                } else {
                    0
                };
            }
            robot.quiet_since = NOT_QUIET;
        }
        let wheels = robot.step(io, self);
        if !robot.settled(self) {
            return robot.cruise(tick, wheels);
        }
        debug_assert_eq!(wheels, Motion::Still);
        let period = u64::from(self.params.leave_period);
        let first_draw = tick + period - u64::from(robot.waited);
        let certain = robot.certain_stays(self, io);
        let until = first_draw + period * u64::from(certain);
        if until <= tick + 1 {
            return Command::drive(wheels);
        }
        robot.quiet_since = tick;
        robot.quiet_for = u32::try_from(until - tick).unwrap_or(u32::MAX);
        let quiet = Command::quiet_until(until);
        if certain == 0 {
            quiet
        } else {
            quiet.or_rab_change_at(first_draw, self.params.leave_period)
        }
    }

    #[inline(always)]
    fn broadcast(&self, robot: &Brain) -> State {
        robot.state
    }

    fn longest_quiet(&self) -> Option<u32> {
        Some(self.params.leave_period)
    }
}

/// B after a grey tick at w ticks walked: floor(factor × w). An obstacle
/// on a grey tick sets w = B + 1 first, so B can grow geometrically in a
/// crowd at the rim. Past 2³¹ − 1 this ends the walk-in (B = 0); the
/// authors' code, whose B is unsigned, ends it at the next obstacle
/// instead (docs/MODEL.md §3.6).
fn border_budget(factor: f64, walked: u32) -> u32 {
    let budget = (factor * f64::from(walked)).floor();
    if budget > f64::from(i32::MAX) {
        0
    } else {
        budget as u32
    }
}

fn turn_motion(left: bool) -> Motion {
    if left {
        Motion::TurnLeft
    } else {
        Motion::TurnRight
    }
}

/// The probability that all four sensors recognise a site, from the table
/// of miss probabilities (miss[1] is one sensor's).
fn all_hit(miss: [f64; 5]) -> f64 {
    (1.0 - miss[1]).powi(4)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Script;
    use crate::params::Law;
    use crate::scenario::KindId;

    /// Scripted ticks for the walk-in traces: two sites, 0 black and 1
    /// white.
    const KINDS: [KindId; 2] = [0, 1];
    const READINGS: [f64; 2] = [0.0, 1.0];
    /// An informed robot of the paper: black only.
    const BLACK_ONLY: KindMask = 1;
    const ON_BLACK: [Option<u16>; 4] = [Some(0); 4];
    const ON_WHITE: [Option<u16>; 4] = [Some(1); 4];
    const GREY: [Option<u16>; 4] = [None; 4];
    /// Front sensors on grey, back ones on black: the rim, facing out.
    const RIM: [Option<u16>; 4] = [None, Some(0), Some(0), None];

    /// The authors' profile with certain joins (P_stay = 1) and a standing
    /// robot that never leaves while it hears one neighbour.
    fn certain(mut params: Params) -> Aggregation {
        params.controller.stay_base = 1.0;
        params.controller.stay_gain = 0.0;
        params.controller.b = 60.0;
        Aggregation::new(&params, 20)
    }

    fn tick(
        brain: &mut Brain,
        cfg: &Aggregation,
        ground: [Option<u16>; 4],
        obstacle: bool,
    ) -> Motion {
        tick_as(brain, cfg, ground, obstacle, ALL_KINDS)
    }

    fn tick_as(
        brain: &mut Brain,
        cfg: &Aggregation,
        ground: [Option<u16>; 4],
        obstacle: bool,
        accepts: KindMask,
    ) -> Motion {
        tick_with(brain, cfg, ground, obstacle, 1, accepts)
    }

    /// One scripted tick: `ground` under the sensors, an obstacle or not,
    /// `messages` Stay messages heard.
    fn tick_with(
        brain: &mut Brain,
        cfg: &Aggregation,
        ground: [Option<u16>; 4],
        obstacle: bool,
        messages: u32,
        accepts: KindMask,
    ) -> Motion {
        let script = Script {
            obstacle,
            ground,
            kinds: &KINDS,
            readings: &READINGS,
            stay_messages: messages,
            tick: 0,
            disturbed: true,
            light: [0.0; 24],
            blobs: &[],
        };
        brain.step(&mut Io::scripted(&script, accepts), cfg)
    }

    /// A robot that has just joined the black site from the grey floor.
    fn joined(cfg: &Aggregation) -> Brain {
        let mut b = Brain::new(Pcg32::new(7, 7), cfg);
        assert_eq!(tick(&mut b, cfg, GREY, false), Motion::Forward);
        // The join tick: state S at once, wheels at 0.
        assert_eq!(tick(&mut b, cfg, ON_BLACK, false), Motion::Still);
        assert_eq!(b.state, State::Stay);
        assert_eq!((b.walked, b.budget, b.border), (0, cfg.fresh_budget(), 0));
        b
    }

    #[test]
    fn walk_in_border_turn_runs_to_twenty_ticks_and_the_budget_is_assigned() {
        let cfg = certain(Params::argos_2018());
        let mut b = joined(&cfg);
        // w = 1..=45 on the site: straight ahead.
        for w in 1..=45 {
            assert_eq!(
                tick(&mut b, &cfg, ON_BLACK, false),
                Motion::Forward,
                "w = {w}"
            );
        }
        // w = 46 reaches grey: the border turn starts and B = 46 + 23.
        assert_eq!(tick(&mut b, &cfg, RIM, false), Motion::TurnRight);
        assert_eq!((b.walked, b.budget, b.border), (46, 69, 1));
        // Back on the site after one tick, the turn still runs to t = 20.
        for t in 2..=20 {
            assert_eq!(
                tick(&mut b, &cfg, ON_BLACK, false),
                Motion::TurnRight,
                "t = {t}"
            );
        }
        assert_eq!((b.walked, b.border), (65, 20));
        // One border turn per walk-in: grey again drives on, but B is
        // assigned again (not a minimum: it grows).
        assert_eq!(tick(&mut b, &cfg, RIM, false), Motion::Forward);
        assert_eq!((b.walked, b.budget, b.border), (66, 99, 20));
        for _ in 67..=99 {
            assert_eq!(tick(&mut b, &cfg, ON_BLACK, false), Motion::Forward);
        }
        // w = B: it stands, and stays standing.
        assert!(b.standing());
        for _ in 0..10 {
            assert_eq!(tick(&mut b, &cfg, ON_BLACK, false), Motion::Still);
            assert_eq!(b.state, State::Stay);
        }
    }

    #[test]
    fn an_obstacle_after_forty_ticks_ends_the_walk_in_once_its_turn_is_over() {
        let cfg = certain(Params::argos_2018());
        let mut b = joined(&cfg);
        for _ in 1..=50 {
            tick(&mut b, &cfg, ON_BLACK, false);
        }
        // The obstacle: a counter-clockwise turn of 1 + U{10..29} ticks with
        // control suspended, and w = B (+ 1 for this tick).
        assert_eq!(tick(&mut b, &cfg, ON_BLACK, true), Motion::TurnLeft);
        let turn = b.avoid;
        assert!((10..=29).contains(&turn), "{turn}");
        assert_eq!(b.walked, cfg.params.step_ticks + 1);
        for _ in 0..turn {
            assert_eq!(tick(&mut b, &cfg, ON_BLACK, false), Motion::TurnLeft);
        }
        assert_eq!(tick(&mut b, &cfg, ON_BLACK, false), Motion::Still);
        assert!(b.standing());
    }

    #[test]
    fn an_obstacle_resets_the_border_turn_and_on_grey_the_walk_in_goes_on() {
        let cfg = certain(Params::argos_2018());
        let mut b = joined(&cfg);
        for _ in 1..=45 {
            tick(&mut b, &cfg, ON_BLACK, false);
        }
        tick(&mut b, &cfg, RIM, false);
        for _ in 2..=20 {
            tick(&mut b, &cfg, ON_BLACK, false);
        }
        assert_eq!(b.border, 20);
        // Obstacle on a grey tick: t = 0, w = B + 1, then the grey rule turns
        // right again (overriding the avoidance wheels) and B = 1.5 w.
        let budget = b.budget;
        assert_eq!(tick(&mut b, &cfg, RIM, true), Motion::TurnRight);
        assert_eq!(b.border, 1);
        assert_eq!(b.walked, budget + 1);
        let w = budget + 1;
        assert_eq!(b.budget, w + w / 2);
        // The suspended avoidance keeps the right turn; then the border
        // turn resumes to t = 20.
        for _ in 0..b.avoid {
            assert_eq!(tick(&mut b, &cfg, ON_BLACK, false), Motion::TurnRight);
        }
        for t in 2..=20 {
            assert_eq!(
                tick(&mut b, &cfg, ON_BLACK, false),
                Motion::TurnRight,
                "t = {t}"
            );
        }
        assert_eq!(tick(&mut b, &cfg, ON_BLACK, false), Motion::Forward);
        assert!(!b.standing());
    }

    #[test]
    fn leaving_the_site_in_the_first_forty_ticks_aborts_the_walk_in() {
        let cfg = certain(Params::argos_2018());
        let mut b = joined(&cfg);
        for _ in 1..=30 {
            tick(&mut b, &cfg, ON_BLACK, false);
        }
        assert_eq!(tick(&mut b, &cfg, GREY, false), Motion::Forward);
        assert_eq!(b.state, State::RandomWalk);
        // The paper's rule perceives the site with all four sensors only.
        let cfg = certain(Params::paper());
        let mut b = joined(&cfg);
        assert_eq!(b.budget, 500);
        tick(&mut b, &cfg, RIM, false);
        assert_eq!(b.state, State::RandomWalk);
    }

    /// The quiescence contract: a robot that promised quiet and is stepped
    /// only when its quiet ends (or at any tick before) is, from then on,
    /// the robot stepped every tick, stream and counters included.
    #[test]
    fn a_quiet_robot_stepped_only_when_its_quiet_ends_is_the_robot_stepped_every_tick() {
        for (params, heard) in [
            (Params::argos_2018(), 1),
            (Params::argos_2018(), 2),
            (Params::paper(), 1),
            (Params::paper(), 3),
        ] {
            let mut params = params;
            params.controller.stay_base = 1.0;
            params.controller.stay_gain = 0.0;
            params.controller.leave_period = 7;
            let cfg = Aggregation::new(&params, 20);
            let at = |tick: u64| Script {
                obstacle: false,
                ground: ON_BLACK,
                kinds: &KINDS,
                readings: &READINGS,
                stay_messages: heard,
                tick,
                disturbed: false,
                light: [0.0; 24],
                blobs: &[],
            };
            let (mut quiet_ticks, mut looks, mut longest) = (0, 0, 0);
            for seed in 0..40 {
                let mut b = Brain::new(Pcg32::new(seed, 7), &cfg);
                tick(&mut b, &cfg, GREY, false);
                while !b.standing() || !b.grounded {
                    tick(&mut b, &cfg, ON_BLACK, false);
                }
                let mut every = b.clone();
                let mut t = 1_000;
                let mut due = t + 1;
                for _ in 0..200 {
                    t += 1;
                    let c = cfg.step(&mut every, &mut Io::scripted(&at(t), ALL_KINDS));
                    // The quiet robot is stepped when due, and also on some
                    // ticks before (the world may wake it early).
                    if t == due || (seed % 2 == 1 && (t + seed) % 5 == 0) {
                        let q = cfg.step(&mut b, &mut Io::scripted(&at(t), ALL_KINDS));
                        assert_eq!(q.wheels, c.wheels, "seed {seed}, tick {t}");
                        assert_eq!(b, every, "seed {seed}, tick {t}");
                        looks += u64::from(t == due);
                        longest = longest.max(q.until.saturating_sub(t));
                        due = if q.until > 0 { q.until } else { t + 1 };
                    } else {
                        assert_eq!(c.wheels, Motion::Still, "seed {seed}, tick {t}: not quiet");
                        quiet_ticks += 1;
                    }
                    if every.state != State::Stay {
                        break;
                    }
                }
            }
            // Quiet through several draws at once: the certain stays.
            let period = u64::from(params.controller.leave_period);
            assert!(
                quiet_ticks > 1000 && looks >= 40 && longest > 2 * period,
                "{quiet_ticks} quiet ticks, {looks} looks, longest quiet {longest}"
            );
        }
    }

    #[test]
    fn a_standing_robot_with_no_sensor_on_an_acceptable_site_leaves() {
        for params in [Params::argos_2018(), Params::paper()] {
            let cfg = certain(params);
            let mut b = joined(&cfg);
            // 45 ticks in, a border tick (B = 69), then on to B.
            for _ in 0..45 {
                tick(&mut b, &cfg, ON_BLACK, false);
            }
            tick(&mut b, &cfg, RIM, false);
            for _ in 0..30 {
                tick(&mut b, &cfg, ON_BLACK, false);
            }
            assert!(b.standing());
            // Pushed to the rim: two sensors still on black. It stays, in
            // both profiles (the standing check is the code's any-sensor rule).
            assert_eq!(tick(&mut b, &cfg, RIM, false), Motion::Still);
            assert_eq!(b.state, State::Stay);
            // Pushed off: Leave at once, driving forward.
            assert_eq!(tick(&mut b, &cfg, GREY, false), Motion::Forward);
            assert_eq!(b.state, State::Leave);
            // Off the site, Leave hands over to random walk with no new
            // command that tick.
            assert_eq!(tick(&mut b, &cfg, GREY, false), Motion::Forward);
            assert_eq!(b.state, State::RandomWalk);
        }
    }

    #[test]
    fn over_a_site_the_authors_walk_gives_no_command_and_tests_no_obstacle() {
        let mut params = Params::argos_2018();
        params.controller.stay_base = 0.0;
        params.controller.stay_gain = 0.0;
        let cfg = Aggregation::new(&params, 20);
        let mut b = Brain::new(Pcg32::new(1, 1), &cfg);
        b.wheels = Motion::TurnLeft;
        b.counter = 17;
        for _ in 0..100 {
            assert_eq!(tick(&mut b, &cfg, ON_BLACK, true), Motion::TurnLeft);
        }
        assert_eq!((b.counter, b.avoid), (17, 0));
        // The paper's walk goes on over the site, obstacle test included.
        let mut params = Params::paper();
        params.controller.stay_base = 0.0;
        params.controller.stay_gain = 0.0;
        let cfg = Aggregation::new(&params, 20);
        let mut b = Brain::new(Pcg32::new(1, 1), &cfg);
        assert_eq!(tick(&mut b, &cfg, ON_BLACK, false), Motion::Forward);
        assert_ne!(tick(&mut b, &cfg, ON_BLACK, true), Motion::Forward);
    }

    #[test]
    fn levy_steps_follow_their_power_law_and_correlated_turns_their_sigma() {
        let mut params = Params::paper();
        params.controller.walk = Walk::Levy;
        let cfg = Aggregation::new(&params, 20);
        let mut rng = Pcg32::new(9, 9);
        let l0 = f64::from(params.controller.step_ticks);
        let n = 100_000;
        let steps: Vec<u32> = (0..n).map(|_| cfg.levy_step(&mut rng)).collect();
        assert!(steps.iter().all(|&l| (50..=10_000).contains(&l)));
        // P(l ≥ k l0) = k^(1 − μ) = 1/k for μ = 2 (below the cap).
        for k in [2.0, 4.0, 10.0] {
            let share = steps.iter().filter(|&&l| f64::from(l) >= k * l0).count() as f64 / n as f64;
            // ±4 binomial standard errors.
            let sd = ((1.0 / k) * (1.0 - 1.0 / k) / n as f64).sqrt();
            assert!((share - 1.0 / k).abs() < 4.0 * sd, "k = {k}: {share}");
        }
        // Turns uniform on (−π, π]: the mean |θ| is π/2.
        let mean_abs = (0..n).map(|_| cfg.walk_turn(&mut rng).abs()).sum::<f64>() / n as f64;
        assert!(
            (mean_abs - std::f64::consts::FRAC_PI_2).abs() < 0.02,
            "{mean_abs}"
        );

        params.controller.walk = Walk::Correlated;
        params.controller.walk_sigma = 0.3;
        let cfg = Aggregation::new(&params, 20);
        let turns: Vec<f64> = (0..n).map(|_| cfg.walk_turn(&mut rng)).collect();
        let sd = (turns.iter().map(|t| t * t).sum::<f64>() / n as f64).sqrt();
        assert!((sd - 0.3).abs() < 0.005, "{sd}");
        // A walk's step then lasts its drawn length: a Lévy robot's steps
        // differ from one to the next.
        params.controller.walk = Walk::Levy;
        let cfg = Aggregation::new(&params, 20);
        let mut b = Brain::new(Pcg32::new(4, 4), &cfg);
        let mut lengths = std::collections::BTreeSet::new();
        for _ in 0..20_000 {
            tick(&mut b, &cfg, GREY, false);
            lengths.insert(b.step_len);
        }
        assert!(lengths.len() > 5, "{lengths:?}");
    }

    #[test]
    fn the_authors_step_counts_forward_ticks_through_avoidance_and_turns_last_one_tick_more() {
        let mut params = Params::argos_2018();
        params.controller.step_ticks = 10;
        let cfg = Aggregation::new(&params, 20);
        let mut b = Brain::new(Pcg32::new(3, 3), &cfg);
        let mut forward = 0;
        // Ticks 1-4 forward, an obstacle on tick 5 (it counts), then the
        // suspended turn, then the rest of the 10 forward ticks.
        for k in 1..=4 {
            assert_eq!(tick(&mut b, &cfg, GREY, false), Motion::Forward, "{k}");
            forward += 1;
        }
        assert_eq!(tick(&mut b, &cfg, GREY, true), Motion::TurnLeft);
        for _ in 0..b.avoid {
            assert_eq!(tick(&mut b, &cfg, GREY, false), Motion::TurnLeft);
        }
        while tick(&mut b, &cfg, GREY, false) == Motion::Forward {
            forward += 1;
        }
        assert_eq!(
            forward + 1,
            10,
            "the obstacle tick is one of the step's ticks"
        );
        // The random turn then runs its computed ticks plus one idle tick.
        let (_, ticks) = b.turn.unwrap();
        let mut turning = 1;
        while tick(&mut b, &cfg, GREY, false) != Motion::Forward {
            turning += 1;
        }
        assert_eq!(turning, ticks.max(1) + u32::from(ticks > 0));
    }

    #[test]
    fn an_informed_robot_over_white_draws_and_leaves_in_the_authors_code_only() {
        let cfg = certain(Params::argos_2018());
        let mut b = Brain::new(Pcg32::new(5, 5), &cfg);
        tick_as(&mut b, &cfg, GREY, false, BLACK_ONLY);
        // The join succeeds, the ground check refuses it: Leave, forward.
        assert_eq!(
            tick_as(&mut b, &cfg, ON_WHITE, false, BLACK_ONLY),
            Motion::Forward
        );
        assert_eq!(b.state, State::Leave);
        // Leave ends at once (white is not acceptable), with no command.
        assert_eq!(
            tick_as(&mut b, &cfg, ON_WHITE, false, BLACK_ONLY),
            Motion::Forward
        );
        assert_eq!(b.state, State::RandomWalk);
        // The paper: white is grey floor to an informed robot.
        let cfg = certain(Params::paper());
        let mut b = Brain::new(Pcg32::new(5, 5), &cfg);
        for _ in 0..100 {
            tick_as(&mut b, &cfg, ON_WHITE, false, BLACK_ONLY);
            assert_eq!(b.state, State::RandomWalk);
        }
    }

    /// One tick on `ground`, no obstacle, hearing `messages` Stay messages.
    fn tick_hearing(
        brain: &mut Brain,
        cfg: &Aggregation,
        ground: [Option<u16>; 4],
        messages: u32,
        accepts: KindMask,
    ) -> Motion {
        tick_with(brain, cfg, ground, false, messages, accepts)
    }

    /// A robot of `law` (the authors' code otherwise) that joined black
    /// hearing `x` messages and has walked in: standing, it remembers x.
    fn standing_after_joining(
        law: Law,
        cfg_informed: bool,
        x: u32,
        accepts: KindMask,
    ) -> (Aggregation, Brain) {
        let mut params = Params::argos_2018();
        params.controller.law = law;
        let cfg = Aggregation::new(&params, 20).with_informed(cfg_informed);
        let mut b = Brain::new(Pcg32::new(3, 3), &cfg);
        tick_hearing(&mut b, &cfg, GREY, 0, accepts);
        tick_hearing(&mut b, &cfg, ON_BLACK, x, accepts);
        assert_eq!(b.state, State::Stay, "P_stay is 1");
        assert_eq!(b.remembered, x as i32);
        for _ in 0..cfg.fresh_budget() + 1 {
            tick_hearing(&mut b, &cfg, ON_BLACK, x, accepts);
        }
        assert!(b.standing());
        (cfg, b)
    }

    /// Ticks (at most 1,000) until the robot leaves, hearing `n`.
    fn ticks_to_leave(b: &mut Brain, cfg: &Aggregation, n: u32, accepts: KindMask) -> Option<u32> {
        (1..=1000).find(|_| {
            tick_hearing(b, cfg, ON_BLACK, n, accepts);
            b.state == State::Leave
        })
    }

    #[test]
    fn the_2019_laws_remember_the_count_heard_at_the_join_and_leave_by_its_distance() {
        let scope = MemoryScope::All;
        let band = Law::RememberedBand {
            k: 6,
            scope,
            at: RememberAt::Join,
            lone_leaves: false,
        };
        // X = 5: n = X + 7 is past the band's end (P_leave = 0); n = X
        // leaves with P = e^(−13.2) a draw; n = X + K = 11 leaves at the
        // first draw (P = 1), and the count is forgotten.
        let (cfg, mut b) = standing_after_joining(band, true, 5, ALL_KINDS);
        assert_eq!(ticks_to_leave(&mut b, &cfg, 12, ALL_KINDS), None);
        assert_eq!(ticks_to_leave(&mut b, &cfg, 5, ALL_KINDS), None);
        assert!(ticks_to_leave(&mut b, &cfg, 11, ALL_KINDS).unwrap() <= 2);
        assert_eq!(b.remembered, -1);
        // The table keeps X for the run: |n − X| ≥ 7 leaves at once.
        let table = Law::RememberedTable { scope };
        let (cfg, mut b) = standing_after_joining(table, true, 5, ALL_KINDS);
        assert_eq!(ticks_to_leave(&mut b, &cfg, 5, ALL_KINDS), None);
        assert!(ticks_to_leave(&mut b, &cfg, 12, ALL_KINDS).unwrap() <= 2);
        assert_eq!(b.remembered, 5);
        // Outside the scope, e^(−b n): an informed robot hearing 11 stays
        // where an uninformed one leaves, and so does every robot of a run
        // without informed robots under "uninformed-if-informed".
        let uninformed = Law::RememberedBand {
            k: 6,
            scope: MemoryScope::Uninformed,
            at: RememberAt::Join,
            lone_leaves: false,
        };
        let (cfg, mut b) = standing_after_joining(uninformed, true, 5, BLACK_ONLY);
        assert_eq!(ticks_to_leave(&mut b, &cfg, 11, BLACK_ONLY), None);
        let (cfg, mut b) = standing_after_joining(uninformed, true, 5, ALL_KINDS);
        assert!(ticks_to_leave(&mut b, &cfg, 11, ALL_KINDS).is_some());
        let if_informed = Law::RememberedBand {
            k: 6,
            scope: MemoryScope::UninformedIfInformed,
            at: RememberAt::Join,
            lone_leaves: false,
        };
        let (cfg, mut b) = standing_after_joining(if_informed, true, 5, ALL_KINDS);
        assert!(ticks_to_leave(&mut b, &cfg, 11, ALL_KINDS).is_some());
        let mut params = Params::argos_2018();
        params.controller.law = if_informed;
        let cfg = Aggregation::new(&params, 20).with_informed(false);
        assert_eq!(cfg.remembering, None);
        // April 2019: X is taken at the first draw after the walk-in, which
        // stays whatever it draws; the draws go on every tick after it.
        params.controller.law = Law::RememberedBand {
            k: 6,
            scope,
            at: RememberAt::WalkInEnd,
            lone_leaves: false,
        };
        params.controller.leave_period = 1;
        let cfg = Aggregation::new(&params, 20);
        let mut b = Brain::new(Pcg32::new(3, 3), &cfg);
        tick_hearing(&mut b, &cfg, GREY, 0, ALL_KINDS);
        tick_hearing(&mut b, &cfg, ON_BLACK, 2, ALL_KINDS);
        assert_eq!((b.state, b.remembered), (State::Stay, -1));
        while !b.standing() {
            tick_hearing(&mut b, &cfg, ON_BLACK, 2, ALL_KINDS);
        }
        // Hearing X + K = 11 then would leave at once; as the first draw
        // it is remembered instead.
        tick_hearing(&mut b, &cfg, ON_BLACK, 11, ALL_KINDS);
        assert_eq!((b.state, b.remembered), (State::Stay, 11));
        assert_eq!(ticks_to_leave(&mut b, &cfg, 11, ALL_KINDS), None);
        assert_eq!(ticks_to_leave(&mut b, &cfg, 17, ALL_KINDS), Some(1));
        assert_eq!(b.remembered, -1);
        // a1c87d3: an uninformed robot that hears no one leaves at its next
        // draw, an informed one draws as before (X = 0, n = 0: e^(−13.2)).
        params.controller.law = Law::RememberedBand {
            k: 6,
            scope,
            at: RememberAt::WalkInEnd,
            lone_leaves: true,
        };
        let cfg = Aggregation::new(&params, 20);
        for (accepts, leaves) in [(ALL_KINDS, Some(1)), (BLACK_ONLY, None)] {
            let mut b = Brain::new(Pcg32::new(3, 3), &cfg);
            tick_hearing(&mut b, &cfg, GREY, 0, accepts);
            while !b.standing() {
                tick_hearing(&mut b, &cfg, ON_BLACK, 0, accepts);
            }
            tick_hearing(&mut b, &cfg, ON_BLACK, 0, accepts);
            assert_eq!(b.remembered, 0);
            assert_eq!(ticks_to_leave(&mut b, &cfg, 0, accepts), leaves);
        }
    }

    #[test]
    fn thresholds_decide_exactly_like_the_probabilities() {
        let cfg = Aggregation::new(&Params::paper(), 100);
        let c = cfg.params();
        for k in 0..=1000 {
            let u = k as f64 / 1000.0;
            for n in 0..=20u32 {
                let n_eff = c.capped(n);
                let join = match cfg.join_threshold(u) {
                    None => false,
                    Some(m) => n_eff.min(m) >= m,
                };
                assert_eq!(join, u < c.p_stay(n_eff), "u = {u}, n = {n}");
                let leave = match cfg.leave_threshold(u) {
                    None => true,
                    Some(m) => n_eff.min(m) < m,
                };
                assert_eq!(leave, u < c.p_leave(n_eff), "u = {u}, n = {n}");
            }
        }
    }

    #[test]
    fn uncapped_tables_stay_short() {
        let cfg = Aggregation::new(&Params::argos_2018(), 1_000_000);
        assert!(cfg.stay_table.len() < 400, "{}", cfg.stay_table.len());
        assert!(cfg.leave_table.len() < 400);
        assert_eq!(*cfg.leave_table.last().unwrap(), 0.0);
    }

    #[test]
    fn argos_turns_are_about_1_82_times_the_angle() {
        let cfg = Aggregation::new(&Params::argos_2018(), 20);
        let ticks = cfg.turn_ticks(1.0);
        // trunc(rint(40) / pi) = 12 ticks of 0.142857 rad = 1.714 rad.
        assert_eq!(ticks, 12);
        let paper = Aggregation::new(&Params::paper(), 20);
        assert_eq!(paper.turn_ticks(1.0), 7);
        assert_eq!(paper.turn_ticks(-1.0), 7);
    }

    #[test]
    fn ground_noise_of_0_05_misses_a_site_under_one_sensor_seven_percent_of_the_time() {
        let mut params = Params::argos_2018();
        params.controller.ground_noise = 0.05;
        let cfg = Aggregation::new(&params, 20);
        let miss = cfg.miss_all.unwrap();
        // P(|N(0, 0.05)| >= 0.09) = 2 (1 − Phi(1.8)) = 0.0718606.
        assert!((miss[1] - 0.071_860_6).abs() < 1e-6, "{miss:?}");
        assert!((miss[4] - 0.071_860_6f64.powi(4)).abs() < 1e-9);
        assert_eq!(miss[0], 1.0);
        assert!(Aggregation::new(&Params::paper(), 20).miss_all.is_none());
        assert!(Aggregation::new(&Params::argos_2018(), 20)
            .miss_all
            .is_none());
    }

    /// What the world does with a cruise, done by hand: a robot stepped
    /// only when its promise may have ended (at its end, or at the first
    /// tick on which a sensor it named does not read clear) ends each of
    /// its steps as the same robot stepped on every tick, and that robot
    /// commands the promised wheels on every tick it skipped. Straight
    /// steps, random-walk turns and avoidance turns, on grey floor with
    /// obstacles and on a site (joins, walk-ins, leaves), in both
    /// profiles.
    #[test]
    fn a_skipped_cruise_catches_up_to_the_robot_stepped_every_tick() {
        for mut params in [Params::paper(), Params::argos_2018()] {
            // No neighbours: a standing robot leaves at its first draw.
            params.controller.leave_period = 5;
            let cfg = certain(params);
            let mut every = Brain::new(Pcg32::new(3, 9), &cfg);
            let mut skipping = every.clone();
            let mut promise: Option<Command> = None;
            let (mut skipped, mut kinds) = (0, [0; 3]);
            for tick in 0..20_000u64 {
                let obstacle = tick % 97 < 2 || tick % 233 == 0;
                let ground = if (5_000..5_400).contains(&(tick % 8_000)) {
                    ON_BLACK
                } else {
                    GREY
                };
                let script = Script {
                    obstacle,
                    ground,
                    kinds: &KINDS,
                    readings: &READINGS,
                    stay_messages: 0,
                    tick,
                    disturbed: false,
                    light: [0.0; 24],
                    blobs: &[],
                };
                let a = cfg.step(&mut every, &mut Io::scripted(&script, ALL_KINDS));
                let holds = promise.is_some_and(|p| {
                    tick < p.until
                        && !(p.clear.contains(Sensors::PROXIMITY) && obstacle)
                        && !(p.clear.contains(Sensors::GROUND) && ground != GREY)
                });
                if holds {
                    let p = promise.unwrap();
                    assert_eq!(a.wheels, p.wheels, "tick {tick}: the promise broken");
                    skipped += 1;
                    continue;
                }
                let b = cfg.step(&mut skipping, &mut Io::scripted(&script, ALL_KINDS));
                assert_eq!(a.wheels, b.wheels, "tick {tick}");
                assert!(
                    every == skipping,
                    "tick {tick}: {every:?} against {skipping:?}"
                );
                promise = (b.until > tick + 1 && b.wheels != Motion::Still).then_some(b);
                if let Some(p) = promise {
                    let kind = if p.clear == Sensors::NONE {
                        0
                    } else if p.clear.contains(Sensors::PROXIMITY) {
                        1
                    } else {
                        2
                    };
                    kinds[kind] += 1;
                }
            }
            // Avoidance turns, straight steps and turns each cruised.
            assert!(
                skipped > 5_000 && kinds.iter().all(|&k| k > 3),
                "{skipped} {kinds:?}"
            );
        }
    }
}
