//! The probabilistic finite-state controller of SPEC §3: Random Walk, Stay
//! (with its walk-in) and Leave, with obstacle avoidance and the P_stay /
//! P_leave draws.
//!
//! Each robot's controller is a small [`Brain`] value. A tick of control
//! reads the tick's snapshot through [`Senses`] (lazily: a standing robot
//! between draws senses nothing) and returns the wheel command for the
//! tick. All randomness comes from the robot's own stream.

use crate::params::{ControllerParams, ObstacleReaction, OverSiteWalk, Params, TurnExecution};
use crate::rng::{wrapped_cauchy, Pcg32};
use crate::scenario::Colour;
use crate::sensors::{Ground, Scan, View};

/// The broadcast controller state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum State {
    /// Random walk with obstacle avoidance.
    #[default]
    RandomWalk = 0,
    /// Stay, walk-in included.
    Stay = 1,
    /// Leave the site.
    Leave = 2,
}

impl State {
    /// Short name for output.
    pub fn name(self) -> &'static str {
        match self {
            State::RandomWalk => "RW",
            State::Stay => "S",
            State::Leave => "L",
        }
    }
}

/// The motor command of one tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Motion {
    /// Both wheels stopped.
    #[default]
    Still = 0,
    /// Both wheels forward at cruise speed.
    Forward = 1,
    /// Turn counter-clockwise in place.
    TurnLeft = 2,
    /// Turn clockwise in place.
    TurnRight = 3,
}

/// What the current motion segment is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Phase {
    /// Going straight (a random-walk step, or forward in Leave).
    #[default]
    Straight,
    /// A random-walk turn.
    Turn,
    /// An obstacle-avoidance turn.
    Avoid,
    /// Walk-in forward motion (Stay).
    WalkIn,
    /// Walk-in right turn at the site border.
    BorderTurn,
    /// Standing still in Stay.
    Standing,
}

/// Constants derived once from [`ControllerParams`].
#[derive(Clone, Debug)]
pub struct ControllerConfig {
    params: ControllerParams,
    turn_per_tick: f64,
    /// P_stay(n) for n = 0..len (n capped; ends where it stops changing).
    stay_table: Vec<f64>,
    /// P_leave(n) likewise.
    leave_table: Vec<f64>,
}

impl ControllerConfig {
    /// Derives the controller constants; `robots` bounds n when uncapped.
    pub fn new(params: &Params, robots: u32) -> ControllerConfig {
        let c = params.controller.clone();
        let n_max = c.capped(robots.saturating_sub(1));
        ControllerConfig {
            stay_table: probability_table(n_max, |n| c.p_stay(n), c.a),
            leave_table: probability_table(n_max, |n| c.p_leave(n), c.b),
            turn_per_tick: params.robot.turn_per_tick(),
            params: c,
        }
    }

    /// The parameters this was derived from.
    pub fn params(&self) -> &ControllerParams {
        &self.params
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

/// Lazy, memoised access to what robot `i` senses this tick.
pub struct Senses<'v, 'a> {
    view: &'v View<'a>,
    i: usize,
    scan: Option<Scan>,
    ground: Option<Ground>,
}

impl<'v, 'a> Senses<'v, 'a> {
    /// Senses of robot `i` in `view`.
    pub fn new(view: &'v View<'a>, i: usize) -> Self {
        Senses {
            view,
            i,
            scan: None,
            ground: None,
        }
    }

    fn obstacle(&mut self) -> bool {
        self.scan
            .get_or_insert_with(|| self.view.scan(self.i))
            .obstacle
    }

    /// Whether another robot may touch this one by the end of the tick;
    /// `true` (the safe answer) if the controller never looked.
    pub fn crowded(&self) -> bool {
        self.scan.is_none_or(|s| s.crowded)
    }

    fn ground(&mut self) -> Ground {
        *self.ground.get_or_insert_with(|| self.view.ground(self.i))
    }

    fn stay_messages(&self, limit: u32) -> u32 {
        self.view.stay_messages(self.i, limit)
    }

    /// Whether to decide draws the straightforward way (count all, compare).
    fn reference(&self) -> bool {
        self.view.reference
    }
}

/// One robot's controller state.
#[derive(Clone, Debug, PartialEq)]
pub struct Brain {
    /// The robot's own random stream.
    pub rng: Pcg32,
    /// Ticks left in the current motion segment.
    timer: u32,
    /// Ticks since entering Stay (walk-in length so far).
    walked: u32,
    /// Walk-in budget, ticks.
    budget: u32,
    /// Ticks since the last periodic P_stay / P_leave draw.
    since_draw: u32,
    /// The broadcast state.
    pub state: State,
    /// The current motion segment.
    pub phase: Phase,
    /// Turn direction of the current turn: true = counter-clockwise.
    left: bool,
    /// Was over an acceptable site on the previous tick of Random Walk.
    on_site: bool,
    /// The site being walked in (Stay).
    site: u16,
}

impl Brain {
    /// A robot starting a random-walk straight step.
    pub fn new(rng: Pcg32, cfg: &ControllerConfig) -> Brain {
        Brain {
            rng,
            timer: cfg.params.step_ticks,
            walked: 0,
            budget: 0,
            since_draw: 0,
            state: State::RandomWalk,
            phase: Phase::Straight,
            left: false,
            on_site: false,
            site: 0,
        }
    }

    /// One tick of control for a robot (`informed` ignores white sites).
    pub fn step(&mut self, s: &mut Senses, cfg: &ControllerConfig, informed: bool) -> Motion {
        // The authors' obstacle turn suspends control altogether.
        if self.phase == Phase::Avoid
            && self.timer > 0
            && matches!(cfg.params.obstacle, ObstacleReaction::TimedCcw { .. })
        {
            self.timer -= 1;
            return self.turn_motion();
        }
        match self.state {
            State::RandomWalk => self.random_walk(s, cfg, informed),
            State::Stay if self.phase == Phase::Standing => self.standing(s, cfg),
            State::Stay => self.walk_in(s, cfg),
            State::Leave => self.leave(s, cfg),
        }
    }

    fn turn_motion(&self) -> Motion {
        if self.left {
            Motion::TurnLeft
        } else {
            Motion::TurnRight
        }
    }

    fn start_straight(&mut self, cfg: &ControllerConfig) {
        self.phase = Phase::Straight;
        self.timer = cfg.params.step_ticks;
    }

    fn start_turn(&mut self, cfg: &ControllerConfig) {
        let theta = wrapped_cauchy(&mut self.rng, cfg.params.cauchy_rho);
        self.phase = Phase::Turn;
        self.left = theta > 0.0;
        self.timer = cfg.turn_ticks(theta);
    }

    fn start_avoid(&mut self, cfg: &ControllerConfig) {
        self.phase = Phase::Avoid;
        match cfg.params.obstacle {
            ObstacleReaction::RandomTurn => {
                let angle = std::f64::consts::PI * self.rng.uniform();
                self.left = self.rng.coin();
                self.timer = (angle / cfg.turn_per_tick).round() as u32;
            }
            ObstacleReaction::TimedCcw {
                min_ticks,
                max_ticks,
            } => {
                self.left = true;
                self.timer = self.rng.range_inclusive(min_ticks, max_ticks);
            }
        }
    }

    fn random_walk(&mut self, s: &mut Senses, cfg: &ControllerConfig, informed: bool) -> Motion {
        let ground = s.ground();
        let acceptable = ground
            .site
            .filter(|&k| !informed || s.view.colour(k) == Colour::Black);
        if let Some(site) = acceptable {
            let draw = if self.on_site {
                self.since_draw += 1;
                self.since_draw >= cfg.params.stay_period
            } else {
                true
            };
            self.on_site = true;
            if draw {
                self.since_draw = 0;
                let u = self.rng.uniform();
                let join = if s.reference() {
                    let n = cfg.params.capped(s.stay_messages(u32::MAX));
                    u < cfg.params.p_stay(n)
                } else {
                    match cfg.join_threshold(u) {
                        None => false,
                        Some(0) => true,
                        Some(m) => s.stay_messages(m) >= m,
                    }
                };
                if join {
                    self.state = State::Stay;
                    self.phase = Phase::WalkIn;
                    self.walked = 0;
                    self.budget = cfg.params.walk_in_max;
                    self.site = site;
                    self.on_site = false;
                    return self.walk_in(s, cfg);
                }
            }
        } else {
            self.on_site = false;
        }
        let hold = acceptable.is_some() && cfg.params.over_site_walk == OverSiteWalk::HoldCommand;
        self.walk_motion(s, cfg, hold)
    }

    /// The random walk's motion for this tick. With `hold`, segments never
    /// end (the authors' wheels keep their last command over a site).
    fn walk_motion(&mut self, s: &mut Senses, cfg: &ControllerConfig, hold: bool) -> Motion {
        // A few segment changes can happen in one tick (a zero-tick turn);
        // bounded so that a pathological draw sequence costs one still tick.
        for _ in 0..6 {
            match self.phase {
                Phase::Straight => {
                    if s.obstacle() {
                        self.start_avoid(cfg);
                    } else if self.timer > 0 || hold {
                        if !hold {
                            self.timer -= 1;
                        }
                        return Motion::Forward;
                    } else {
                        self.start_turn(cfg);
                    }
                }
                Phase::Turn => {
                    if self.timer > 0 || hold {
                        if !hold {
                            self.timer -= 1;
                        }
                        return self.turn_motion();
                    }
                    self.start_straight(cfg);
                }
                Phase::Avoid => {
                    if self.timer > 0 {
                        self.timer -= 1;
                        return self.turn_motion();
                    }
                    if s.obstacle() {
                        self.start_avoid(cfg);
                    } else {
                        self.start_straight(cfg);
                    }
                }
                _ => self.start_straight(cfg),
            }
        }
        Motion::Still
    }

    /// Forward with obstacle avoidance, with no step timer (walk-in, leave).
    fn forward_avoiding(
        &mut self,
        s: &mut Senses,
        cfg: &ControllerConfig,
        forward: Phase,
    ) -> Motion {
        for _ in 0..6 {
            if self.phase == Phase::Avoid {
                if self.timer > 0 {
                    self.timer -= 1;
                    return self.turn_motion();
                }
                self.phase = forward;
            }
            if s.obstacle() {
                self.start_avoid(cfg);
            } else {
                self.phase = forward;
                return Motion::Forward;
            }
        }
        Motion::Still
    }

    fn back_to_random_walk(&mut self, s: &mut Senses, cfg: &ControllerConfig) -> Motion {
        self.state = State::RandomWalk;
        self.on_site = false;
        self.start_straight(cfg);
        self.walk_motion(s, cfg, false)
    }

    fn stand(&mut self) -> Motion {
        self.phase = Phase::Standing;
        self.since_draw = 0;
        Motion::Still
    }

    fn walk_in(&mut self, s: &mut Senses, cfg: &ControllerConfig) -> Motion {
        let p = &cfg.params;
        self.walked += 1;
        let ground = s.ground();
        if self.walked <= p.walk_in_min {
            // Not yet allowed to stop: leaving the site aborts the walk-in.
            if ground.site != Some(self.site) {
                return self.back_to_random_walk(s, cfg);
            }
            return self.forward_avoiding(s, cfg, Phase::WalkIn);
        }
        if self.walked > self.budget {
            return self.stand();
        }
        match self.phase {
            Phase::BorderTurn if ground.any_grey && self.timer > 0 => {
                self.timer -= 1;
                return Motion::TurnRight;
            }
            Phase::Avoid if self.timer > 0 => {
                self.timer -= 1;
                return self.turn_motion();
            }
            _ => self.phase = Phase::WalkIn,
        }
        if s.obstacle() {
            return self.stand();
        }
        if ground.any_grey {
            // Reached the border: turn back in and shorten the walk-in.
            let budget = (p.border_budget_factor * f64::from(self.walked)) as u32;
            self.budget = self.budget.min(budget);
            self.phase = Phase::BorderTurn;
            if p.border_turn_max == 0 {
                return self.stand();
            }
            self.timer = p.border_turn_max - 1;
            return Motion::TurnRight;
        }
        Motion::Forward
    }

    fn standing(&mut self, s: &mut Senses, cfg: &ControllerConfig) -> Motion {
        self.since_draw += 1;
        if self.since_draw < cfg.params.leave_period {
            return Motion::Still;
        }
        self.since_draw = 0;
        let u = self.rng.uniform();
        let leave = if s.reference() {
            let n = cfg.params.capped(s.stay_messages(u32::MAX));
            u < cfg.params.p_leave(n)
        } else {
            match cfg.leave_threshold(u) {
                None => true,
                Some(m) => s.stay_messages(m) < m,
            }
        };
        if !leave {
            return Motion::Still;
        }
        self.state = State::Leave;
        self.phase = Phase::Straight;
        self.leave(s, cfg)
    }

    fn leave(&mut self, s: &mut Senses, cfg: &ControllerConfig) -> Motion {
        if s.ground().site.is_none() {
            return self.back_to_random_walk(s, cfg);
        }
        self.forward_avoiding(s, cfg, Phase::Straight)
    }

    /// For a robot standing between draws: the number of coming ticks in
    /// which it will do nothing but wait (its next step is then its draw).
    pub fn standing_wait(&self, cfg: &ControllerConfig) -> Option<u32> {
        (self.state == State::Stay && self.phase == Phase::Standing)
            .then(|| cfg.params.leave_period.saturating_sub(1 + self.since_draw))
    }

    /// Skips `ticks` waiting ticks of a standing robot at once: afterwards
    /// the brain is as if it had been stepped that many times.
    pub fn fast_forward_standing(&mut self, ticks: u32) {
        debug_assert!(self.phase == Phase::Standing);
        self.since_draw += ticks;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
