//! ARGoS's foot-bot flocking controller (argos3-examples
//! `controllers/footbot_flocking`), step for step, as the second built-in
//! client of the controller API (docs/MODEL.md §10).
//!
//! Each robot lights its beacon and steers by the sum of two vectors:
//! - **to the light**: the sum of its 24 light readings as polar vectors,
//!   scaled to a quarter of the top speed (zero when it senses no light);
//! - **flocking**: for each blob of the followed colour nearer than
//!   1.8 × the target distance, the generalised Lennard-Jones force
//!   −gain / d × ((T/d)^2e − (T/d)^e) along the blob's angle, averaged
//!   over those blobs and clamped to the top speed.
//!
//! The heading of the sum chooses the wheels through ARGoS's three turning
//! modes (hard: turn in place at the top speed; soft: both wheels forward,
//! one faster; none: straight) with hysteresis between them. Lengths and
//! speeds are in ARGoS's units, cm and cm/s, as the example's parameters
//! are; the wheels are commanded in m/s.

use crate::control::{Command, Controller, Io, Sensors};
use crate::error::ScenarioError;
use crate::rng::Pcg32;
use crate::scenario::Scenario;
use crate::sensors::camera::{ground_half_range, Led};
use crate::sensors::light::{sensor_directions, LIGHT_SENSORS};
use crate::state::{Motion, State};

/// The name scenario files give it.
pub const FLOCKING: &str = "flocking";

/// The controller's parameters, by their names in flocking.argos (angles
/// in degrees, lengths in cm, speeds in cm/s), with the example's values.
pub const PARAMS: [(&str, f64); 8] = [
    ("hard_turn_angle_threshold", 90.0),
    ("soft_turn_angle_threshold", 70.0),
    ("no_turn_angle_threshold", 10.0),
    ("max_speed", 10.0),
    ("target_distance", 75.0),
    ("gain", 1000.0),
    ("exponent", 2.0),
    ("camera_aperture", 80.0),
];

/// The turning mode (ARGoS's `ETurningMechanism`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Turning {
    /// Straight.
    #[default]
    None,
    /// Both wheels forward at different speeds.
    Soft,
    /// Opposite wheel speeds.
    Hard,
}

/// One robot: its turning mode (the controller draws no random numbers).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Boid {
    /// The turning mode of the last step.
    pub turning: Turning,
}

/// The flocking controller with its parameters.
#[derive(Clone, Debug)]
pub struct Flocking {
    hard: f64,
    soft: f64,
    no_turn: f64,
    max_speed: f64,
    target: f64,
    gain: f64,
    exponent: f64,
    half_range: f64,
    beacon: Led,
    follows: Led,
}

impl Flocking {
    /// From a scenario's `[controller.params]`, each checked: angles in
    /// (0°, 180°] with no_turn ≤ soft ≤ hard, a top speed in (0, cruise],
    /// a positive target distance, gain and exponent, an aperture in
    /// (0°, 89°], and the beacon's and followed colours by name.
    pub fn from_scenario(scenario: &Scenario) -> Result<Flocking, ScenarioError> {
        let spec = &scenario.controller;
        let mut known: Vec<&str> = PARAMS.iter().map(|(n, _)| *n).collect();
        known.extend(["beacon", "follows"]);
        spec.only(&known)?;
        let get = |name: &str, lo: f64, hi: f64| {
            let default = PARAMS
                .iter()
                .find(|(n, _)| *n == name)
                .expect("a parameter")
                .1;
            spec.number(name, default, lo, hi)
        };
        let hard = get("hard_turn_angle_threshold", 1e-9, 180.0)?;
        let soft = get("soft_turn_angle_threshold", 1e-9, hard)?;
        let no_turn = get("no_turn_angle_threshold", 0.0, soft)?;
        let cruise = scenario.params.robot.wheel_speed * 100.0;
        let max_speed = get("max_speed", 1e-9, cruise)?;
        let target = get("target_distance", 1e-9, 1e4)?;
        let gain = get("gain", 0.0, 1e12)?;
        let exponent = get("exponent", 1e-9, 100.0)?;
        let aperture = get("camera_aperture", 1e-9, 89.0)?;
        let colour = |name: &str| match spec.get(name) {
            None => Ok(Led::Red),
            Some(crate::ParamValue::Text(t))
                if Led::from_name(t).is_some_and(|c| c != Led::Off) =>
            {
                Ok(Led::from_name(t).expect("checked"))
            }
            Some(v) => Err(ScenarioError::Invalid {
                field: format!("controller.params.{name}"),
                value: v.to_string(),
                expected: "an LED colour: red, green, blue, yellow or white (flocking controller)"
                    .into(),
            }),
        };
        if scenario.arena.lights.is_empty() {
            return Err(ScenarioError::Invalid {
                field: "arena.lights".into(),
                value: "none".into(),
                expected: "at least one light: the flocking controller steers to the light".into(),
            });
        }
        if !scenario.arena.sites.is_empty() {
            return Err(ScenarioError::Invalid {
                field: "arena.sites".into(),
                value: format!("{} sites", scenario.arena.sites.len()),
                expected: "no sites: the flocking controller neither senses nor counts them (leave [[arena.sites]] out)".into(),
            });
        }
        Ok(Flocking {
            hard: hard.to_radians(),
            soft: soft.to_radians(),
            no_turn: no_turn.to_radians(),
            max_speed,
            target,
            gain,
            exponent,
            half_range: ground_half_range(aperture.to_radians()),
            beacon: colour("beacon")?,
            follows: colour("follows")?,
        })
    }

    /// The generalised Lennard-Jones force at distance `d`, cm (ARGoS's
    /// `GeneralizedLennardJones`).
    pub fn lennard_jones(&self, d: f64) -> f64 {
        let x = (self.target / d).powf(self.exponent);
        -self.gain / d * (x * x - x)
    }

    /// The vector to the light: the readings summed as polar vectors, a
    /// quarter of the top speed long (zero if none reads).
    fn to_light(&self, readings: &[f64; LIGHT_SENSORS]) -> (f64, f64) {
        let (mut x, mut y) = (0.0, 0.0);
        for (&v, &(cos, sin)) in readings.iter().zip(sensor_directions()) {
            x += v * cos;
            y += v * sin;
        }
        let len = (x * x + y * y).sqrt();
        if len > 0.0 {
            let scale = 0.25 * self.max_speed / len;
            (x * scale, y * scale)
        } else {
            (0.0, 0.0)
        }
    }

    /// The wheel speeds (left, right), cm/s, for heading vector `v`, and
    /// the new turning mode (ARGoS's `SetWheelSpeedsFromVector`).
    pub fn wheels(&self, turning: Turning, (vx, vy): (f64, f64)) -> (f64, f64, Turning) {
        let angle = crate::sensors::light::signed(libm::atan2(vy, vx));
        let base = (vx * vx + vy * vy).sqrt().min(self.max_speed);
        let off = angle.abs();
        let mut mode = turning;
        if mode == Turning::Hard && off <= self.soft {
            mode = Turning::Soft;
        }
        if mode == Turning::Soft {
            if off > self.hard {
                mode = Turning::Hard;
            } else if off <= self.no_turn {
                mode = Turning::None;
            }
        }
        if mode == Turning::None {
            if off > self.hard {
                mode = Turning::Hard;
            } else if off > self.no_turn {
                mode = Turning::Soft;
            }
        }
        let (s1, s2) = match mode {
            Turning::None => (base, base),
            Turning::Soft => {
                let factor = (self.hard - off) / self.hard;
                (base - base * (1.0 - factor), base + base * (1.0 - factor))
            }
            Turning::Hard => (-self.max_speed, self.max_speed),
        };
        if angle > 0.0 {
            (s1, s2, mode)
        } else {
            (s2, s1, mode)
        }
    }
}

impl Controller for Flocking {
    type Robot = Boid;
    const SENSORS: Sensors = Sensors::LIGHT.and(Sensors::CAMERA);
    const WHEELS: bool = true;
    const LEDS: bool = true;

    fn name(&self) -> &str {
        FLOCKING
    }

    fn robot(&self, _id: u32, _rng: Pcg32) -> Boid {
        Boid::default()
    }

    fn step(&self, boid: &mut Boid, io: &mut Io<'_, '_, Self>) -> Command {
        let (lx, ly) = self.to_light(&io.light());
        // ARGoS multiplies by the float literal 1.80f.
        let limit = self.target * f64::from(1.80f32);
        let (mut fx, mut fy, mut seen) = (0.0, 0.0, 0u32);
        for b in io.camera(self.half_range) {
            let d = b.distance * 100.0;
            if b.colour == self.follows && d < limit {
                let f = self.lennard_jones(d);
                fx += f * libm::cos(b.angle);
                fy += f * libm::sin(b.angle);
                seen += 1;
            }
        }
        if seen > 0 {
            fx /= f64::from(seen);
            fy /= f64::from(seen);
            let len = (fx * fx + fy * fy).sqrt();
            if len > self.max_speed {
                fx *= self.max_speed / len;
                fy *= self.max_speed / len;
            }
        }
        let (left, right, turning) = self.wheels(boid.turning, (lx + fx, ly + fy));
        boid.turning = turning;
        if left == 0.0 && right == 0.0 {
            Command::drive(Motion::Still)
        } else {
            Command::wheels(left / 100.0, right / 100.0)
        }
    }

    fn beacon(&self, _boid: &Boid) -> Led {
        self.beacon
    }

    fn broadcast(&self, _boid: &Boid) -> State {
        State::RandomWalk
    }
}

/// The angle thresholds in rad, for tests: (hard, soft, none).
#[cfg(test)]
impl Flocking {
    fn thresholds(&self) -> (f64, f64, f64) {
        (self.hard, self.soft, self.no_turn)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Script;
    use crate::sensors::camera::Blob;
    use std::f64::consts::PI;

    fn preset() -> Flocking {
        Flocking::from_scenario(&Scenario::flocking(10, 1.0).unwrap()).unwrap()
    }

    fn step(c: &Flocking, b: &mut Boid, light: [f64; 24], blobs: &[Blob]) -> Command {
        let script = Script {
            obstacle: false,
            ground: [None; 4],
            kinds: &[],
            readings: &[],
            stay_messages: 0,
            tick: 0,
            disturbed: false,
            light,
            blobs,
        };
        c.step(b, &mut Io::scripted(&script, 0))
    }

    #[test]
    fn lennard_jones_is_zero_at_the_target_and_attracts_beyond_it() {
        let c = preset();
        assert_eq!(c.lennard_jones(75.0), 0.0);
        assert!(c.lennard_jones(100.0) > 0.0 && c.lennard_jones(50.0) < 0.0);
        // −1000/50 × (1.5⁴ − 1.5²) = −56.25.
        assert!((c.lennard_jones(50.0) + 56.25).abs() < 1e-12);
    }

    #[test]
    fn the_turning_modes_follow_argos_with_hysteresis() {
        let c = preset();
        let (hard, soft, _) = c.thresholds();
        assert!((hard - PI / 2.0).abs() < 1e-15 && (soft - 70f64.to_radians()).abs() < 1e-15);
        let v = |deg: f64| (10.0 * deg.to_radians().cos(), 10.0 * deg.to_radians().sin());
        // Straight ahead: no turn, both wheels at the length (clamped to 10).
        assert_eq!(c.wheels(Turning::None, v(0.0)), (10.0, 10.0, Turning::None));
        // 45° left: soft, left slower: factor (90 − 45) / 90 = 0.5.
        let (l, r, m) = c.wheels(Turning::None, v(45.0));
        assert_eq!(m, Turning::Soft);
        assert!((l - 5.0).abs() < 1e-12 && (r - 15.0).abs() < 1e-12);
        // 120° right: hard, turning right in place.
        assert_eq!(
            c.wheels(Turning::None, v(-120.0)),
            (10.0, -10.0, Turning::Hard)
        );
        // Hysteresis: from hard, 80° stays hard; 60° becomes soft.
        assert_eq!(c.wheels(Turning::Hard, v(80.0)).2, Turning::Hard);
        assert_eq!(c.wheels(Turning::Hard, v(60.0)).2, Turning::Soft);
        // Hard to soft to none in one step at 5°.
        assert_eq!(c.wheels(Turning::Hard, v(5.0)).2, Turning::None);
    }

    #[test]
    fn a_robot_steers_to_the_light_and_keeps_its_distance() {
        let c = preset();
        let mut b = Boid::default();
        // The light behind on its left (sensors 8 and 9, 127.5° and 142.5°): it
        // turns left in place at the top speed, 10 cm/s, wheels opposite.
        let mut light = [0.0; 24];
        light[8] = 0.3;
        light[9] = 0.3;
        let cmd = step(&c, &mut b, light, &[]);
        assert_eq!((cmd.wheels, cmd.speeds), (Motion::Wheels, [-0.1, 0.1]));
        assert_eq!(b.turning, Turning::Hard);
        // A neighbour 40 cm ahead pushes it back: the vector points behind,
        // so it turns in place; one 120 cm ahead pulls it forward.
        let near = Blob {
            robot: 1,
            colour: Led::Red,
            distance: 0.4,
            angle: 0.0,
        };
        let mut b = Boid::default();
        let cmd = step(&c, &mut b, [0.0; 24], &[near]);
        assert!(cmd.wheels == Motion::Wheels && cmd.speeds[0] == -cmd.speeds[1]);
        let far = Blob {
            distance: 1.2,
            ..near
        };
        let mut b = Boid::default();
        let pull = (c.lennard_jones(120.0) / 100.0) as f32;
        assert!(pull > 0.0);
        let cmd = step(&c, &mut b, [0.0; 24], &[far]);
        assert_eq!((cmd.wheels, cmd.speeds), (Motion::Wheels, [pull, pull]));
        // Beyond 1.8 × 75 cm, or another colour: ignored, so it stands.
        let beyond = Blob {
            distance: 1.36,
            ..near
        };
        let green = Blob {
            colour: Led::Green,
            ..far
        };
        let mut b = Boid::default();
        assert_eq!(
            step(&c, &mut b, [0.0; 24], &[beyond, green]).wheels,
            Motion::Still
        );
    }

    #[test]
    fn bad_parameters_are_refused_naming_them() {
        let mut s = Scenario::flocking(10, 1.0).unwrap();
        let set = |s: &mut Scenario, name: &str, v: crate::ParamValue| {
            s.controller.params.retain(|p| p.name != name);
            s.controller.params.push(crate::ControllerParam {
                name: name.into(),
                value: v,
            });
        };
        set(&mut s, "max_speed", crate::ParamValue::Number(20.0));
        let e = Flocking::from_scenario(&s).unwrap_err().to_string();
        assert!(
            e.contains("controller.params.max_speed") && e.contains("[0.000000001, 10]"),
            "{e}"
        );
        let mut s = Scenario::flocking(10, 1.0).unwrap();
        set(&mut s, "camera_aperture", crate::ParamValue::Number(0.0));
        let e = Flocking::from_scenario(&s).unwrap_err().to_string();
        assert!(e.contains("controller.params.camera_aperture"), "{e}");
        let mut s = Scenario::flocking(10, 1.0).unwrap();
        set(&mut s, "beacon", crate::ParamValue::Text("off".into()));
        let e = Flocking::from_scenario(&s).unwrap_err().to_string();
        assert!(e.contains("controller.params.beacon"), "{e}");
        let mut s = Scenario::flocking(10, 1.0).unwrap();
        s.arena.lights.clear();
        let e = Flocking::from_scenario(&s).unwrap_err().to_string();
        assert!(e.contains("arena.lights"), "{e}");
    }

    #[test]
    fn the_floor_holds_the_start_square_and_room_to_reach_the_light_at_any_size() {
        use crate::params::StartArea;
        // flocking.argos's 15 m for the sizes of docs/STUDIES.md (their
        // runs keep their bits), more beyond.
        for n in [10, 50, 100, 138] {
            assert_eq!(Scenario::flocking(n, 1.0).unwrap().arena.radius, 15.0);
            assert_eq!(
                Scenario::flocking_conflict(n, 0.5, 60.0)
                    .unwrap()
                    .arena
                    .radius,
                15.0
            );
        }
        for s in [
            Scenario::flocking(10_000, 0.5).unwrap(),
            Scenario::flocking_conflict(10_000, 0.5, 90.0).unwrap(),
        ] {
            let StartArea::Rect { x_max, y_max, .. } = s.start else {
                panic!("a rect start")
            };
            let corner = x_max.hypot(y_max);
            assert!(
                s.arena.radius >= corner + 5.0,
                "{} vs {corner}",
                s.arena.radius
            );
            // Every robot is placed in the square, and the swarm steps.
            let mut w =
                crate::World::with_controller(&s, 1, Flocking::from_scenario(&s).unwrap(), true)
                    .unwrap();
            let (x, y) = (w.xs().to_vec(), w.ys().to_vec());
            let StartArea::Rect { x_min, y_min, .. } = s.start else {
                unreachable!()
            };
            assert!(x
                .iter()
                .zip(&y)
                .all(|(&x, &y)| (x_min..=x_max).contains(&x) && (y_min..=y_max).contains(&y)));
            for _ in 0..3 {
                w.step();
            }
            assert!(w.fault().is_none());
        }
    }
}
