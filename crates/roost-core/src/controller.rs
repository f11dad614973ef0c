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
//! Each robot's controller is a small [`Brain`] value. A tick of control
//! reads the tick's snapshot through [`Senses`] (lazily) and returns the
//! wheel command for the tick. All randomness comes from the robot's own
//! stream.

use crate::params::{
    ControllerParams, ObstacleReaction, OverSiteWalk, Params, Perception, RejectedSite,
    StepCounter, TurnEnd, TurnExecution, WalkInLimit,
};
use crate::rng::{wrapped_cauchy, Pcg32};
use crate::scenario::{KindId, KindMask, ALL_KINDS};
use crate::sensors::{Near, Scan, View};
use crate::stamps::CountCache;
pub use crate::state::{Motion, State};

/// Constants derived once from [`ControllerParams`].
#[derive(Clone, Debug)]
pub struct ControllerConfig {
    params: ControllerParams,
    turn_per_tick: f64,
    /// P_stay(n) for n = 0..len (n capped; ends where it stops changing).
    stay_table: Vec<f64>,
    /// P_leave(n) likewise.
    leave_table: Vec<f64>,
    /// With ground noise: the probability that k sensors over a site all
    /// miss it, for k = 0..=4 (`None`: no noise, nothing is drawn).
    miss_all: Option<[f64; 5]>,
}

impl ControllerConfig {
    /// Derives the controller constants; `robots` bounds n when uncapped.
    pub fn new(params: &Params, robots: u32) -> ControllerConfig {
        let c = params.controller.clone();
        let n_max = c.capped(robots.saturating_sub(1));
        let miss_all = (c.ground_noise > 0.0).then(|| {
            // A sensor over a site reads the site's value plus N(0, sigma)
            // and recognises it within the tolerance.
            let hit = libm::erf(c.ground_tolerance / (c.ground_noise * std::f64::consts::SQRT_2));
            std::array::from_fn(|k| (1.0 - hit).powi(k as i32))
        });
        ControllerConfig {
            stay_table: probability_table(n_max, |n| c.p_stay(n), c.a),
            leave_table: probability_table(n_max, |n| c.p_leave(n), c.b),
            turn_per_tick: params.robot.turn_per_tick(),
            miss_all,
            params: c,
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

/// P(n) for n = 0..=n_max, cut where the exponential term has vanished:
/// beyond that index P(n) is exactly P(last), so a count need never go
/// further (and an uncapped million-robot swarm needs no million-entry table).
fn probability_table(n_max: u32, p: impl Fn(u32) -> f64, rate: f64) -> Vec<f64> {
    let mut table = vec![p(0)];
    for n in 1..=n_max {
        if rate == 0.0 || libm::exp(-rate * f64::from(n - 1)) == 0.0 {
            break;
        }
        table.push(p(n));
    }
    table
}

/// Lazy, memoised access to what robot `i` senses this tick: from the
/// world's snapshot, or from a script (unit tests of the controller).
pub struct Senses<'v, 'a> {
    source: Source<'v, 'a>,
    scan: Option<Scan>,
    ground: Option<[Option<u16>; 4]>,
}

enum Source<'v, 'a> {
    World {
        view: &'v View<'a>,
        i: usize,
        near: &'v mut Near,
        count: &'v mut CountCache,
    },
    Script(&'v Script<'v>),
}

/// Scripted senses for one tick: what the controller would read from the
/// world, given directly.
#[derive(Clone, Debug)]
pub struct Script<'c> {
    /// A front ray reads above the obstacle threshold.
    pub obstacle: bool,
    /// The site under each ground sensor (`None`: grey floor).
    pub ground: [Option<u16>; 4],
    /// The kind of each site.
    pub kinds: &'c [KindId],
    /// Stay messages received.
    pub stay_messages: u32,
}

impl<'v, 'a> Senses<'v, 'a> {
    /// Senses of robot `i` in `view`, with the caller's scratch for
    /// counting messages and the robot's kept count.
    pub fn new(
        view: &'v View<'a>,
        i: usize,
        near: &'v mut Near,
        count: &'v mut CountCache,
    ) -> Self {
        Senses {
            source: Source::World {
                view,
                i,
                near,
                count,
            },
            scan: None,
            ground: None,
        }
    }

    /// Senses that read a script.
    pub fn scripted(script: &'v Script<'v>) -> Self {
        Senses {
            source: Source::Script(script),
            scan: None,
            ground: None,
        }
    }

    fn obstacle(&mut self) -> bool {
        match &self.source {
            Source::World { view, i, .. } => {
                let (view, i) = (*view, *i);
                self.scan.get_or_insert_with(|| view.scan(i)).obstacle
            }
            Source::Script(script) => script.obstacle,
        }
    }

    /// Whether another robot may touch this one by the end of the tick;
    /// `true` (the safe answer) if the controller never looked.
    pub fn crowded(&self) -> bool {
        self.scan.is_none_or(|s| s.crowded)
    }

    /// The site under each ground sensor (`None`: grey floor).
    fn ground(&mut self) -> [Option<u16>; 4] {
        let source = &self.source;
        *self.ground.get_or_insert_with(|| match source {
            Source::World { view, i, .. } => view.ground_sites(*i),
            Source::Script(script) => script.ground,
        })
    }

    fn any_grey(&mut self) -> bool {
        self.ground().contains(&None)
    }

    #[inline]
    fn kind(&self, site: u16) -> KindId {
        match &self.source {
            Source::World { view, .. } => view.kind(site),
            Source::Script(script) => script.kinds[site as usize],
        }
    }

    /// min(n, limit) for the Stay messages received; a count kept from an
    /// earlier tick is reused while its neighbourhood has not changed.
    fn stay_messages(&mut self, limit: u32) -> u32 {
        match &mut self.source {
            Source::World {
                view,
                i,
                near,
                count,
            } => {
                let Some(stamps) = view.stamps else {
                    return view.stay_messages(*i, limit, near);
                };
                let kept = **count;
                if (kept.exact || kept.n >= limit)
                    && kept.holds(stamps, *i, view.tick, &mut near.around)
                {
                    return kept.n.min(limit);
                }
                let n = view.stay_messages(*i, limit, near);
                **count = CountCache {
                    at: view.tick,
                    n,
                    exact: n < limit,
                };
                n
            }
            Source::Script(script) => script.stay_messages.min(limit),
        }
    }

    /// Whether a ground check confirmed last tick still holds for a robot
    /// the world has not ungrounded since: in the world, unless stepping
    /// for reference; never for a script, whose readings are arbitrary.
    fn ground_persists(&self) -> bool {
        match &self.source {
            Source::World { view, .. } => !view.reference,
            Source::Script(_) => false,
        }
    }

    /// Whether to decide draws the straightforward way (count all, compare).
    fn reference(&self) -> bool {
        match &self.source {
            Source::World { view, .. } => view.reference,
            Source::Script(_) => false,
        }
    }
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
#[derive(Clone, Debug, PartialEq)]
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
}

impl Brain {
    /// A robot at the start of a run: in random walk, at the start of a
    /// straight step.
    pub fn new(rng: Pcg32, cfg: &ControllerConfig) -> Brain {
        Brain {
            rng,
            state: State::RandomWalk,
            wheels: Motion::Still,
            avoid: 0,
            counter: 0,
            turn: None,
            over_site: false,
            since_draw: 0,
            walked: 0,
            budget: cfg.params.walk_in_max,
            border: 0,
            rejoined: false,
            waited: 0,
            grounded: false,
        }
    }

    /// Whether the robot is standing still in Stay (its walk-in is over).
    pub fn standing(&self) -> bool {
        self.state == State::Stay && self.walked >= self.budget
    }

    /// One tick of control for a robot that rests only on the kinds in
    /// `accepts` ([`ALL_KINDS`] unless it is informed).
    pub fn step(&mut self, s: &mut Senses, cfg: &ControllerConfig, accepts: KindMask) -> Motion {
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
        s: &mut Senses,
        cfg: &ControllerConfig,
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
    fn walk_step(&mut self, s: &mut Senses, cfg: &ControllerConfig, accepts: KindMask) {
        let p = &cfg.params;
        let over = match self.find(s, cfg, accepts, p.perception) {
            Found::Nothing => false,
            Found::Acceptable => true,
            Found::Rejected => p.rejected_site == RejectedSite::DrawAndLeave,
        };
        if !over {
            self.walked = 0;
            self.waited = 0;
            self.border = 0;
            self.rejoined = false;
            self.budget = cfg.fresh_budget();
            self.over_site = false;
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

    fn join_draw(&mut self, s: &mut Senses, cfg: &ControllerConfig) -> bool {
        let u = self.rng.uniform();
        if s.reference() {
            let n = cfg.params.capped(s.stay_messages(u32::MAX));
            return u < cfg.params.p_stay(n);
        }
        match cfg.join_threshold(u) {
            None => false,
            Some(0) => true,
            Some(m) => s.stay_messages(m) >= m,
        }
    }

    fn leave_draw(&mut self, s: &mut Senses, cfg: &ControllerConfig) -> bool {
        let u = self.rng.uniform();
        if s.reference() {
            let n = cfg.params.capped(s.stay_messages(u32::MAX));
            return u < cfg.params.p_leave(n);
        }
        match cfg.leave_threshold(u) {
            None => true,
            Some(m) => s.stay_messages(m) < m,
        }
    }

    /// The random walk's motion: a straight step of `step_ticks`, then a
    /// turn, then the next step.
    #[inline(always)]
    fn walk_motion(&mut self, s: &mut Senses, cfg: &ControllerConfig) {
        if self.turn.is_none() && self.counter < cfg.params.step_ticks {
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
                let theta = wrapped_cauchy(&mut self.rng, cfg.params.cauchy_rho);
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
    fn move_step(&mut self, s: &mut Senses, cfg: &ControllerConfig) -> bool {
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
        s: &mut Senses,
        cfg: &ControllerConfig,
        accepts: KindMask,
        was_grounded: bool,
    ) {
        let p = &cfg.params;
        if self.walked < self.budget {
            self.move_step(s, cfg);
            self.walked += 1;
            if self.walked > p.walk_in_min && !self.rejoined {
                if s.any_grey() {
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
    /// robot was moved, turned or re-informed since, which the world tells
    /// by [`Brain::unground`]: the check is skipped.
    fn confirm_stay(
        &mut self,
        s: &mut Senses,
        cfg: &ControllerConfig,
        accepts: KindMask,
        was_grounded: bool,
    ) {
        self.state = State::Stay;
        let known = was_grounded && !cfg.noisy_ground() && s.ground_persists();
        if known || self.find(s, cfg, accepts, Perception::AnySensor) == Found::Acceptable {
            self.wheels = Motion::Still;
            self.grounded = true;
        } else {
            self.leave(s, cfg);
        }
    }

    fn leave(&mut self, s: &mut Senses, cfg: &ControllerConfig) {
        self.state = State::Leave;
        self.rejoined = true;
        self.move_step(s, cfg);
    }

    /// Leave: forward until the site is no longer perceived, then (with no
    /// new command that tick) random walk.
    fn leave_step(&mut self, s: &mut Senses, cfg: &ControllerConfig, accepts: KindMask) {
        if self.find(s, cfg, accepts, cfg.params.perception) == Found::Acceptable {
            self.move_step(s, cfg);
        } else {
            self.state = State::RandomWalk;
            self.restart_step(cfg);
        }
    }

    fn restart_step(&mut self, cfg: &ControllerConfig) {
        if cfg.params.step_counter == StepCounter::Restart {
            self.counter = 0;
            self.turn = None;
        }
    }

    /// For a robot standing between draws whose ground check cannot fail
    /// unless it is moved: the number of coming ticks in which it will do
    /// nothing but wait (its next step is then its draw).
    pub fn standing_wait(&self, cfg: &ControllerConfig) -> Option<u32> {
        (self.standing() && self.grounded && !cfg.noisy_ground())
            .then(|| cfg.params.leave_period.saturating_sub(1 + self.waited))
    }

    /// Skips `ticks` waiting ticks of a standing robot at once: afterwards
    /// the brain is as if it had been stepped that many times (without
    /// being moved).
    pub fn fast_forward_standing(&mut self, ticks: u32) {
        debug_assert!(self.standing());
        self.waited += ticks;
    }

    /// Forgets that the ground under the robot was confirmed: the world
    /// calls this whenever it moves, turns or re-informs a robot other than
    /// by the robot's own wheels.
    pub fn unground(&mut self) {
        self.grounded = false;
    }

    /// The P_leave draw of a standing robot fast-forwarded to it, made
    /// without stepping when its outcome is certain: with `count` of its
    /// Stay messages still exact, a draw that it survives. Then its stream
    /// moves on and it is fast-forwarded to its next draw, as stepping
    /// would leave it; otherwise (`false`) nothing changes and the robot
    /// must be stepped.
    pub fn certain_stay(&mut self, cfg: &ControllerConfig, count: CountCache) -> bool {
        debug_assert!(self.standing() && self.grounded);
        debug_assert_eq!(self.waited + 1, cfg.params.leave_period.max(1));
        let mut rng = self.rng.clone();
        // `count.n` is min(n, the limit it was made with): it reaches a
        // threshold exactly when n does.
        match cfg.leave_threshold(rng.uniform()) {
            Some(m) if count.n >= m => {
                self.rng = rng;
                true
            }
            _ => false,
        }
    }

    /// Undoes the last `ticks` of a fast-forward (the robot was moved
    /// before its draw).
    pub fn rewind_standing(&mut self, ticks: u32) {
        self.waited -= ticks;
    }
}

/// B after a grey tick at w ticks walked: floor(factor × w). An obstacle
/// on a grey tick sets w = B + 1 first, so B can grow geometrically in a
/// crowd at the rim; the code's 32-bit `int` then wraps negative, which
/// ends the walk-in, and so does this.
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

    /// Scripted ticks for the walk-in traces: two sites, 0 black and 1
    /// white.
    const KINDS: [KindId; 2] = [0, 1];
    /// An informed robot of the paper: black only.
    const BLACK_ONLY: KindMask = 1;
    const ON_BLACK: [Option<u16>; 4] = [Some(0); 4];
    const ON_WHITE: [Option<u16>; 4] = [Some(1); 4];
    const GREY: [Option<u16>; 4] = [None; 4];
    /// Front sensors on grey, back ones on black: the rim, facing out.
    const RIM: [Option<u16>; 4] = [None, Some(0), Some(0), None];

    /// The authors' profile with certain joins (P_stay = 1) and a standing
    /// robot that never leaves while it hears one neighbour.
    fn certain(mut params: Params) -> ControllerConfig {
        params.controller.stay_base = 1.0;
        params.controller.stay_gain = 0.0;
        params.controller.b = 60.0;
        ControllerConfig::new(&params, 20)
    }

    fn tick(
        brain: &mut Brain,
        cfg: &ControllerConfig,
        ground: [Option<u16>; 4],
        obstacle: bool,
    ) -> Motion {
        tick_as(brain, cfg, ground, obstacle, ALL_KINDS)
    }

    fn tick_as(
        brain: &mut Brain,
        cfg: &ControllerConfig,
        ground: [Option<u16>; 4],
        obstacle: bool,
        accepts: KindMask,
    ) -> Motion {
        let script = Script {
            obstacle,
            ground,
            kinds: &KINDS,
            stay_messages: 1,
        };
        brain.step(&mut Senses::scripted(&script), cfg, accepts)
    }

    /// A robot that has just joined the black site from the grey floor.
    fn joined(cfg: &ControllerConfig) -> Brain {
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

    /// A standing robot's draw made without stepping (the world's fast
    /// path) keeps it exactly when stepping it with that many messages does,
    /// and leaves it as stepping and fast-forwarding to the next draw do.
    #[test]
    fn a_certain_stay_is_a_draw_that_stepping_survives() {
        for (params, heard) in [
            (Params::argos_2018(), 1),
            (Params::argos_2018(), 2),
            (Params::paper(), 1),
        ] {
            let mut params = params;
            params.controller.stay_base = 1.0;
            params.controller.stay_gain = 0.0;
            let cfg = ControllerConfig::new(&params, 20);
            let script = Script {
                obstacle: false,
                ground: ON_BLACK,
                kinds: &KINDS,
                stay_messages: heard,
            };
            let count = CountCache {
                at: 0,
                n: heard,
                exact: true,
            };
            let (mut stayed, mut left) = (0, 0);
            for seed in 0..40 {
                let mut b = Brain::new(Pcg32::new(seed, 7), &cfg);
                tick(&mut b, &cfg, GREY, false);
                while !b.standing() || !b.grounded {
                    tick(&mut b, &cfg, ON_BLACK, false);
                }
                // Fast-forwarded to its draw, as the world leaves it.
                b.fast_forward_standing(b.standing_wait(&cfg).unwrap());
                for _ in 0..50 {
                    let mut quick = b.clone();
                    let certain = quick.certain_stay(&cfg, count);
                    b.step(&mut Senses::scripted(&script), &cfg, ALL_KINDS);
                    if b.state != State::Stay {
                        assert!(!certain, "seed {seed}: a leaving draw taken as certain");
                        left += 1;
                        break;
                    }
                    assert!(
                        certain,
                        "seed {seed}: a surviving draw not taken as certain"
                    );
                    b.fast_forward_standing(b.standing_wait(&cfg).unwrap());
                    assert_eq!(quick, b, "seed {seed}");
                    stayed += 1;
                }
            }
            assert!(stayed > 40 && left > 5, "{stayed} stays, {left} leaves");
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
        let cfg = ControllerConfig::new(&params, 20);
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
        let cfg = ControllerConfig::new(&params, 20);
        let mut b = Brain::new(Pcg32::new(1, 1), &cfg);
        assert_eq!(tick(&mut b, &cfg, ON_BLACK, false), Motion::Forward);
        assert_ne!(tick(&mut b, &cfg, ON_BLACK, true), Motion::Forward);
    }

    #[test]
    fn the_authors_step_counts_forward_ticks_through_avoidance_and_turns_last_one_tick_more() {
        let mut params = Params::argos_2018();
        params.controller.step_ticks = 10;
        let cfg = ControllerConfig::new(&params, 20);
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

    #[test]
    fn thresholds_decide_exactly_like_the_probabilities() {
        let cfg = ControllerConfig::new(&Params::paper(), 100);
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
        let cfg = ControllerConfig::new(&Params::argos_2018(), 1_000_000);
        assert!(cfg.stay_table.len() < 400, "{}", cfg.stay_table.len());
        assert!(cfg.leave_table.len() < 400);
        assert_eq!(*cfg.leave_table.last().unwrap(), 0.0);
    }

    #[test]
    fn argos_turns_are_about_1_82_times_the_angle() {
        let cfg = ControllerConfig::new(&Params::argos_2018(), 20);
        let ticks = cfg.turn_ticks(1.0);
        // trunc(rint(40) / pi) = 12 ticks of 0.142857 rad = 1.714 rad.
        assert_eq!(ticks, 12);
        let paper = ControllerConfig::new(&Params::paper(), 20);
        assert_eq!(paper.turn_ticks(1.0), 7);
        assert_eq!(paper.turn_ticks(-1.0), 7);
    }

    #[test]
    fn ground_noise_of_0_05_misses_a_site_under_one_sensor_seven_percent_of_the_time() {
        let mut params = Params::argos_2018();
        params.controller.ground_noise = 0.05;
        let cfg = ControllerConfig::new(&params, 20);
        let miss = cfg.miss_all.unwrap();
        // P(|N(0, 0.05)| >= 0.09) = 2 (1 − Phi(1.8)) = 0.0718606.
        assert!((miss[1] - 0.071_860_6).abs() < 1e-6, "{miss:?}");
        assert!((miss[4] - 0.071_860_6f64.powi(4)).abs() < 1e-9);
        assert_eq!(miss[0], 1.0);
        assert!(ControllerConfig::new(&Params::paper(), 20)
            .miss_all
            .is_none());
        assert!(ControllerConfig::new(&Params::argos_2018(), 20)
            .miss_all
            .is_none());
    }
}
