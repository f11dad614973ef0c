//! BEECLUST (Schmickl and Hamann, 2011), written against roost's
//! controller API from outside roost-core: the example of
//! docs/guide/controllers.md.
//!
//! A robot drives straight. When its front proximity rays see an
//! obstacle it stops and waits: long on a site of a kind it accepts, short
//! elsewhere. Then it turns in place for a random time and drives on. A
//! waiting robot on an accepted site broadcasts [`State::Stay`], so the
//! run's metrics count it as aggregated, and it promises quiet until its
//! wait ends ([`Command::quiet_until`]): the world then skips it, and no
//! line here knows how.
#![forbid(unsafe_code)]

use roost_core::control::{Command, Controller, Io, Sensors};
use roost_core::registry;
use roost_core::rng::Pcg32;
use roost_core::{Motion, Scenario, ScenarioError, State};

/// The name scenarios give it.
pub const NAME: &str = "beeclust";

/// The parameters, shared by all robots (`[controller.params]`).
#[derive(Clone, Debug, PartialEq)]
pub struct BeeClust {
    /// Ticks a robot waits after a collision on a site it accepts.
    pub wait_on_site: u32,
    /// Ticks it waits after a collision elsewhere.
    pub wait_off_site: u32,
    /// The longest turn after a wait, ticks (uniform in 1..=turn_max).
    pub turn_max: u32,
}

impl Default for BeeClust {
    fn default() -> Self {
        BeeClust {
            wait_on_site: 600,
            wait_off_site: 10,
            turn_max: 40,
        }
    }
}

/// The parameter names, as `[controller.params]` writes them.
pub const PARAMS: [&str; 3] = ["wait_on_site", "wait_off_site", "turn_max"];

impl BeeClust {
    /// The controller of `scenario`'s `[controller.params]`, each checked
    /// (an error names `controller.params.<name>`).
    pub fn from_scenario(scenario: &Scenario) -> Result<BeeClust, ScenarioError> {
        let spec = &scenario.controller;
        spec.only(&PARAMS)?;
        let d = BeeClust::default();
        let ticks = |name: &str, default: u32, lo: f64| {
            spec.number(name, f64::from(default), lo, 1e9)
                .and_then(|v| {
                    if v.fract() == 0.0 {
                        Ok(v as u32)
                    } else {
                        Err(ScenarioError::Invalid {
                            field: format!("controller.params.{name}"),
                            value: v.to_string(),
                            expected: "a whole number of ticks".into(),
                        })
                    }
                })
        };
        Ok(BeeClust {
            wait_on_site: ticks("wait_on_site", d.wait_on_site, 0.0)?,
            wait_off_site: ticks("wait_off_site", d.wait_off_site, 0.0)?,
            turn_max: ticks("turn_max", d.turn_max, 1.0)?,
        })
    }
}

/// Registers BEECLUST under [`NAME`].
pub fn register() -> Result<(), ScenarioError> {
    registry::register_native(NAME, BeeClust::from_scenario)
}

/// What a robot is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Driving straight.
    Drive,
    /// Stopped until the tick, on an accepted site or not.
    Wait {
        /// The first tick it may move again.
        until: u64,
        /// Whether it waits on a site it accepts.
        on_site: bool,
    },
    /// Turning in place until the tick.
    Turn {
        /// The tick the turn ends.
        until: u64,
        /// Counter-clockwise or not.
        left: bool,
    },
}

/// One robot.
#[derive(Clone, Debug)]
pub struct Bee {
    /// Its phase.
    pub phase: Phase,
    rng: Pcg32,
}

impl Controller for BeeClust {
    type Robot = Bee;
    const SENSORS: Sensors = Sensors::PROXIMITY.and(Sensors::GROUND);

    fn name(&self) -> &str {
        NAME
    }

    fn robot(&self, _id: u32, rng: Pcg32) -> Bee {
        Bee {
            phase: Phase::Drive,
            rng,
        }
    }

    fn step(&self, bee: &mut Bee, io: &mut Io<'_, '_, Self>) -> Command {
        let now = io.tick();
        if let Phase::Wait { until, .. } = bee.phase {
            if now < until {
                return Command::quiet_until(until);
            }
            let turn = bee.rng.range_inclusive(1, self.turn_max);
            bee.phase = Phase::Turn {
                until: now + u64::from(turn),
                left: bee.rng.coin(),
            };
        }
        if let Phase::Turn { until, left } = bee.phase {
            if now < until {
                return Command::drive(if left {
                    Motion::TurnLeft
                } else {
                    Motion::TurnRight
                });
            }
            bee.phase = Phase::Drive;
        }
        if !io.obstacle() {
            return Command::drive(Motion::Forward);
        }
        let accepts = io.accepts();
        let on_site = io
            .ground()
            .iter()
            .flatten()
            .any(|&site| accepts & (1 << io.kind(site)) != 0);
        let wait = if on_site {
            self.wait_on_site
        } else {
            self.wait_off_site
        };
        let until = now + u64::from(wait.max(1));
        bee.phase = Phase::Wait { until, on_site };
        Command::quiet_until(until)
    }

    fn broadcast(&self, bee: &Bee) -> State {
        match bee.phase {
            Phase::Wait { on_site: true, .. } => State::Stay,
            _ => State::RandomWalk,
        }
    }

    fn longest_quiet(&self) -> Option<u32> {
        Some(self.wait_on_site.max(self.wait_off_site).max(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use roost_core::control::Script;
    use roost_core::scenario::ALL_KINDS;

    fn script(obstacle: bool, ground: [Option<u16>; 4], tick: u64) -> Script<'static> {
        Script {
            obstacle,
            ground,
            kinds: &[0, 1],
            readings: &[0.0, 1.0],
            stay_messages: 0,
            tick,
            disturbed: false,
            light: [0.0; 24],
            blobs: &[],
        }
    }

    fn step(c: &BeeClust, bee: &mut Bee, s: &Script<'_>, accepts: u32) -> Command {
        c.step(bee, &mut Io::scripted(s, accepts))
    }

    #[test]
    fn a_collision_on_an_accepted_site_waits_the_long_wait_quietly_and_then_turns() {
        let c = BeeClust::default();
        let mut bee = c.robot(0, Pcg32::for_robot(1, 0));
        let free = script(false, [None; 4], 5);
        assert_eq!(step(&c, &mut bee, &free, ALL_KINDS).wheels, Motion::Forward);
        let hit = script(true, [Some(0), None, None, None], 6);
        let cmd = step(&c, &mut bee, &hit, ALL_KINDS);
        assert_eq!(cmd.until, 6 + 600);
        assert_eq!(cmd.wheels, Motion::Still);
        assert_eq!(c.broadcast(&bee), State::Stay);
        // Stepped early (the world may), it keeps its promise: same wait.
        let early = script(true, [Some(0), None, None, None], 300);
        assert_eq!(step(&c, &mut bee, &early, ALL_KINDS).until, 606);
        let done = script(true, [Some(0), None, None, None], 606);
        let cmd = step(&c, &mut bee, &done, ALL_KINDS);
        assert!(matches!(cmd.wheels, Motion::TurnLeft | Motion::TurnRight));
        assert_eq!(c.broadcast(&bee), State::RandomWalk);
    }

    #[test]
    fn a_site_it_does_not_accept_gets_the_short_wait_and_no_stay() {
        let c = BeeClust::default();
        let mut bee = c.robot(0, Pcg32::for_robot(1, 0));
        // Site 1 is of kind 1; the robot accepts kind 0 only.
        let hit = script(true, [Some(1); 4], 9);
        assert_eq!(step(&c, &mut bee, &hit, 1).until, 9 + 10);
        assert_eq!(c.broadcast(&bee), State::RandomWalk);
    }
}

/// The tutorial docs/guide/controllers.md, whose Rust blocks run here as
/// doc tests.
#[doc = include_str!("../../../docs/guide/controllers.md")]
pub mod tutorial {}
