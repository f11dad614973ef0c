//! The commands a page sends (JSON text messages), parsed and bounded here
//! before anything touches a simulation.
//!
//! Every command is an object with a `type`; unknown types, unknown fields,
//! wrong types and out-of-range values are refused with a message that
//! names the field and the bound. Robot indices are checked against the
//! swarm by the session, which knows N.

use roost_core::{Experiment, Motion, Profile};
use serde::Deserialize;

use crate::MAX_ROBOTS;

/// The largest client message accepted, bytes. Commands are tens of bytes;
/// anything near this is garbage or an attack.
pub const MAX_MESSAGE_BYTES: usize = 4096;
/// Hard limit of the WebSocket layer: larger messages are not even buffered
/// and close the connection (code 1009). Between the two limits the page
/// gets an error reply and the connection stays open.
pub const HARD_MESSAGE_BYTES: usize = 64 * 1024;
/// Fastest paced speed, ticks per simulated-time second of wall time;
/// `0` asks for as fast as possible instead.
pub const MAX_SPEED: u32 = 1_000_000;
/// Most ticks one `step` command may ask for (a second of stepping at the
/// largest N, during which the tab's other commands wait).
pub const MAX_STEP: u32 = 1000;

/// Pacing of a playing run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speed {
    /// This many ticks per wall-clock second (10 = real time).
    TicksPerSecond(u32),
    /// As many ticks as the machine manages.
    Max,
}

/// A validated restart request from the pickers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Configure {
    /// Arena of the paper.
    pub arena: Experiment,
    /// Swarm size, 1..=[`MAX_ROBOTS`].
    pub robots: u32,
    /// rho_I in [0, 1].
    pub informed: f64,
    /// Parameter profile.
    pub profile: Profile,
    /// Seed; `None` keeps the current one.
    pub seed: Option<u64>,
}

/// A validated command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// Start or continue.
    Play,
    /// Stop stepping.
    Pause,
    /// Advance this many ticks (live) or frames (replay), then pause.
    Step(u32),
    /// Change the pacing.
    Speed(Speed),
    /// Restart the same scenario with a new seed (`None`: the next seed).
    Reset(Option<u64>),
    /// Restart with another arena, N, rho_I or profile.
    Configure(Configure),
    /// Select a robot (highlighted in frames) or clear the selection.
    Select(Option<u32>),
    /// Move a robot (dragging).
    Place {
        /// Robot index.
        robot: u32,
        /// Target x, metres.
        x: f64,
        /// Target y, metres.
        y: f64,
    },
    /// Tele-operate a robot with a wheel command, overriding its controller.
    Drive {
        /// Robot index.
        robot: u32,
        /// The wheel command.
        motion: Motion,
    },
    /// Mark a robot informed or not.
    SetInformed {
        /// Robot index.
        robot: u32,
        /// Informed from now on?
        informed: bool,
    },
    /// Hand a robot back to its controller.
    Release(u32),
    /// Replay: jump to a frame.
    Seek(u32),
}

/// Why a message was refused (sent back to the page as is).
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{0}")]
pub struct ProtocolError(pub String);

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum Raw {
    // Struct variants, not unit ones: serde ignores extra fields on unit
    // variants of an internally tagged enum, even with deny_unknown_fields.
    Play {},
    Pause {},
    Step {
        #[serde(default)]
        ticks: Option<u32>,
    },
    Speed {
        ticks_per_second: u32,
    },
    Reset {
        #[serde(default)]
        seed: Option<u64>,
    },
    Configure {
        arena: u8,
        robots: u32,
        informed: f64,
        profile: String,
        #[serde(default)]
        seed: Option<u64>,
    },
    Select {
        robot: Option<u32>,
    },
    Place {
        robot: u32,
        x: f64,
        y: f64,
    },
    Drive {
        robot: u32,
        motion: String,
    },
    Informed {
        robot: u32,
        value: bool,
    },
    Release {
        robot: u32,
    },
    Seek {
        frame: u32,
    },
}

fn err<T>(msg: impl Into<String>) -> Result<T, ProtocolError> {
    Err(ProtocolError(msg.into()))
}

/// Parses and validates one text message.
pub fn parse(text: &str) -> Result<Command, ProtocolError> {
    if text.len() > MAX_MESSAGE_BYTES {
        return err(format!(
            "message of {} bytes refused: at most {MAX_MESSAGE_BYTES} bytes",
            text.len()
        ));
    }
    let raw: Raw =
        serde_json::from_str(text).map_err(|e| ProtocolError(format!("malformed command: {e}")))?;
    Ok(match raw {
        Raw::Play {} => Command::Play,
        Raw::Pause {} => Command::Pause,
        Raw::Step { ticks } => {
            let n = ticks.unwrap_or(1);
            if !(1..=MAX_STEP).contains(&n) {
                return err(format!("step ticks = {n}: must be in 1..={MAX_STEP}"));
            }
            Command::Step(n)
        }
        Raw::Speed { ticks_per_second } => match ticks_per_second {
            0 => Command::Speed(Speed::Max),
            s if s <= MAX_SPEED => Command::Speed(Speed::TicksPerSecond(s)),
            s => {
                return err(format!(
                    "speed ticks_per_second = {s}: must be in 1..={MAX_SPEED}, or 0 for as fast as possible"
                ))
            }
        },
        Raw::Reset { seed } => Command::Reset(seed),
        Raw::Configure {
            arena,
            robots,
            informed,
            profile,
            seed,
        } => {
            let Some(arena) = Experiment::from_number(arena) else {
                return err(format!("arena = {arena}: must be 1, 2 or 3"));
            };
            if !(1..=MAX_ROBOTS).contains(&robots) {
                return err(format!("robots = {robots}: the viewer simulates 1 to {MAX_ROBOTS} robots"));
            }
            if !(informed.is_finite() && (0.0..=1.0).contains(&informed)) {
                return err(format!("informed = {informed}: must be in [0, 1]"));
            }
            let Some(profile) = Profile::from_name(&profile) else {
                return err(format!("profile = {profile:?}: must be \"paper\" or \"argos-2018\""));
            };
            Command::Configure(Configure {
                arena,
                robots,
                informed,
                profile,
                seed,
            })
        }
        Raw::Select { robot } => Command::Select(robot),
        Raw::Place { robot, x, y } => {
            if !(x.is_finite() && y.is_finite()) {
                return err("place: x and y must be finite numbers (metres)");
            }
            Command::Place { robot, x, y }
        }
        Raw::Drive { robot, motion } => {
            let motion = match motion.as_str() {
                "forward" => Motion::Forward,
                "left" => Motion::TurnLeft,
                "right" => Motion::TurnRight,
                "still" => Motion::Still,
                other => {
                    return err(format!(
                        "drive motion = {other:?}: must be \"forward\", \"left\", \"right\" or \"still\""
                    ))
                }
            };
            Command::Drive { robot, motion }
        }
        Raw::Informed { robot, value } => Command::SetInformed { robot, informed: value },
        Raw::Release { robot } => Command::Release(robot),
        Raw::Seek { frame } => Command::Seek(frame),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_commands_parse() {
        assert_eq!(parse(r#"{"type":"play"}"#), Ok(Command::Play));
        assert_eq!(parse(r#"{"type":"step"}"#), Ok(Command::Step(1)));
        assert_eq!(
            parse(r#"{"type":"speed","ticks_per_second":0}"#),
            Ok(Command::Speed(Speed::Max))
        );
        assert_eq!(
            parse(r#"{"type":"drive","robot":3,"motion":"left"}"#),
            Ok(Command::Drive {
                robot: 3,
                motion: Motion::TurnLeft
            })
        );
        assert!(matches!(
            parse(
                r#"{"type":"configure","arena":3,"robots":100,"informed":0.5,"profile":"argos-2018"}"#
            ),
            Ok(Command::Configure(Configure { robots: 100, .. }))
        ));
    }

    #[test]
    fn bad_commands_say_why() {
        let e = |t: &str| parse(t).unwrap_err().0;
        assert!(e("not json").starts_with("malformed command"));
        assert!(e(r#"{"type":"fly"}"#).contains("unknown variant"));
        assert!(e(r#"{"type":"play","extra":1}"#).contains("unknown field"));
        assert!(e(r#"{"type":"place","robot":-1,"x":0,"y":0}"#).starts_with("malformed"));
        assert!(e(
            r#"{"type":"configure","arena":1,"robots":20001,"informed":0,"profile":"paper"}"#
        )
        .contains("20000"));
        assert!(
            e(r#"{"type":"configure","arena":4,"robots":20,"informed":0,"profile":"paper"}"#)
                .contains("arena")
        );
        assert!(e(
            r#"{"type":"configure","arena":1,"robots":20,"informed":1.5,"profile":"paper"}"#
        )
        .contains("[0, 1]"));
        assert!(e(r#"{"type":"speed","ticks_per_second":2000000}"#).contains("1000000"));
        assert!(e(r#"{"type":"drive","robot":1,"motion":"up"}"#).contains("forward"));
        assert!(e(&" ".repeat(MAX_MESSAGE_BYTES + 1)).contains("at most 4096"));
    }
}
