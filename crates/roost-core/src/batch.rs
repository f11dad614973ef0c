//! Controllers that decide for every robot at once, outside the world: a
//! Python object that takes numpy arrays. Each control tick the world
//! fills one [`Observations`] (the declared senses of all robots, in slot
//! order), the caller decides, and [`World::command`] sets every robot's
//! wheels; the tick then steps as any other. One call per tick, not one
//! per robot, is what makes a controller in another language affordable.
//!
//! [`Batched`] is the world's side of it: a [`Controller`] whose step
//! reads nothing and returns the wheels last commanded. It never promises
//! quiet, so no fast path depends on what the outside decides.

use crate::control::{Command, Controller, Fault, Io, Sensors};
use crate::rng::Pcg32;
use crate::sensors::camera::Led;
use crate::sensors::light::LIGHT_SENSORS;
use crate::sensors::PROXIMITY_RAYS;
use crate::state::{Motion, State};
use crate::world::World;

/// The world's side of a batched controller.
#[derive(Clone, Debug)]
pub struct Batched {
    name: String,
    sensors: Sensors,
    /// The camera's ground half range, m ([`crate::sensors::camera::ground_half_range`]).
    camera_half_range: f64,
    /// The wheel command of each robot, by identity: a motion, and the
    /// speeds (left, right, m/s) of [`Motion::Wheels`].
    wheels: Vec<(Motion, [f32; 2])>,
    /// The state each robot broadcasts, by identity.
    states: Vec<State>,
    /// Each robot's beacon LED, by identity.
    beacons: Vec<Led>,
}

impl Batched {
    /// Controller `name` of `robots` robots that reads `sensors`, its
    /// camera seeing `camera_half_range` m either way; every robot starts
    /// still, its LEDs off.
    pub fn new(name: &str, sensors: Sensors, camera_half_range: f64, robots: u32) -> Batched {
        let n = robots as usize;
        Batched {
            name: name.into(),
            sensors,
            camera_half_range,
            wheels: vec![(Motion::Still, [0.0; 2]); n],
            states: vec![State::RandomWalk; n],
            beacons: vec![Led::Off; n],
        }
    }

    /// The sensors its observations carry.
    pub fn sensors(&self) -> Sensors {
        self.sensors
    }

    /// Its camera's ground half range, m.
    pub fn camera_half_range(&self) -> f64 {
        self.camera_half_range
    }
}

impl Controller for Batched {
    /// The robot's identity.
    type Robot = u32;
    /// Observations are made by [`World::observe`], outside the step.
    const SENSORS: Sensors = Sensors::NONE;
    const WHEELS: bool = true;
    const LEDS: bool = true;

    fn name(&self) -> &str {
        &self.name
    }

    fn robot(&self, id: u32, _rng: Pcg32) -> u32 {
        id
    }

    #[inline]
    fn step(&self, id: &mut u32, _io: &mut Io<'_, '_, Self>) -> Command {
        let (motion, speeds) = self.wheels[*id as usize];
        Command {
            speeds,
            ..Command::drive(motion)
        }
    }

    fn beacon(&self, id: &u32) -> Led {
        self.beacons[*id as usize]
    }

    fn broadcast(&self, id: &u32) -> State {
        self.states[*id as usize]
    }
}

/// The senses of every robot at one tick, in slot order (the order of
/// the swarm's position columns): only the declared ones are filled.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Observations {
    /// The tick about to be stepped.
    pub tick: u64,
    /// Robots.
    pub robots: usize,
    /// Whether each front proximity test fires (`proximity`).
    pub obstacle: Vec<bool>,
    /// The 24 proximity readings of each robot, row by row (`proximity`).
    pub proximity: Vec<f64>,
    /// The four ground readings of each robot, row by row (`ground`).
    pub ground: Vec<f64>,
    /// Whether each ground sensor is over a site the robot accepts, row
    /// by row (`ground`).
    pub on_accepted: Vec<bool>,
    /// The Stay messages each robot hears (`rab`).
    pub stay_messages: Vec<u32>,
    /// The 24 light readings of each robot, row by row (`light`).
    pub light: Vec<f64>,
    /// The camera's blobs (`camera`), one entry per blob in each of these
    /// five columns, grouped by the robot that sees them (in slot order)
    /// and, within a robot, in the seen robots' identity order: the row
    /// of the robot that sees it.
    pub blob_robot: Vec<u32>,
    /// The row of the robot whose LED it is.
    pub blob_seen: Vec<u32>,
    /// Its colour, as its index in [`Led::ALL`].
    pub blob_colour: Vec<u8>,
    /// Its distance, m.
    pub blob_distance: Vec<f64>,
    /// Its angle from the heading, rad, in (−π, π].
    pub blob_angle: Vec<f64>,
}

impl<C: Controller> World<C> {
    /// Fills `out` with every robot's `sensors` in the current snapshot:
    /// what each would sense if stepped now, its camera (if among them)
    /// seeing `camera_half_range` m either way.
    pub fn observe(&self, sensors: Sensors, camera_half_range: f64, out: &mut Observations) {
        let n = self.len();
        out.tick = self.tick();
        out.robots = n;
        let fill = |on: Sensors, len: usize| if sensors.contains(on) { len } else { 0 };
        out.obstacle.clear();
        out.proximity.clear();
        out.ground.clear();
        out.on_accepted.clear();
        out.stay_messages.clear();
        out.light.clear();
        out.blob_robot.clear();
        out.blob_seen.clear();
        out.blob_colour.clear();
        out.blob_distance.clear();
        out.blob_angle.clear();
        out.obstacle.reserve(fill(Sensors::PROXIMITY, n));
        out.proximity
            .reserve(fill(Sensors::PROXIMITY, n * PROXIMITY_RAYS));
        out.ground.reserve(fill(Sensors::GROUND, n * 4));
        out.on_accepted.reserve(fill(Sensors::GROUND, n * 4));
        out.stay_messages.reserve(fill(Sensors::RAB, n));
        out.light.reserve(fill(Sensors::LIGHT, n * LIGHT_SENSORS));
        // A blob names a robot by identity; observations by row.
        let mut row_of = Vec::new();
        if sensors.contains(Sensors::CAMERA) {
            row_of = vec![0u32; n];
            for (row, &id) in self.ids().iter().enumerate() {
                row_of[id as usize] = row as u32;
            }
        }
        let (mut blobs, mut keys) = (Vec::new(), Vec::new());
        let accepts = self.accepts();
        let kinds = self.site_kinds();
        let view = self.view();
        let mut near = crate::sensors::Near::new();
        let mut around = Vec::new();
        let mut counters = crate::fastpath::Counters::default();
        for (i, &accepts) in accepts.iter().enumerate() {
            if sensors.contains(Sensors::PROXIMITY) {
                out.obstacle.push(view.scan(i, &mut near).obstacle);
                out.proximity
                    .extend_from_slice(&view.proximity_with(i, &mut around));
            }
            if sensors.contains(Sensors::GROUND) {
                out.ground
                    .extend_from_slice(&view.ground_readings(i, &mut counters));
                for site in view.ground_sites(i, &mut counters) {
                    out.on_accepted
                        .push(site.is_some_and(|s| accepts & (1 << kinds[usize::from(s)]) != 0));
                }
            }
            if sensors.contains(Sensors::RAB) {
                out.stay_messages
                    .push(view.stay_messages(i, u32::MAX, &mut near));
            }
            if sensors.contains(Sensors::LIGHT) {
                out.light.extend_from_slice(&view.light(i, &mut counters));
            }
            if sensors.contains(Sensors::CAMERA) {
                view.camera(i, camera_half_range, &mut blobs, &mut keys, &mut counters);
                for b in &blobs {
                    out.blob_robot.push(i as u32);
                    out.blob_seen.push(row_of[b.robot as usize]);
                    out.blob_colour.push(b.colour as u8);
                    out.blob_distance.push(b.distance);
                    out.blob_angle.push(b.angle);
                }
            }
        }
    }
}

impl World<Batched> {
    /// Sets the wheels, broadcast states and beacon LEDs of every robot, in
    /// slot order, for the next step: one entry per robot in each (no
    /// `beacons`: every LED off). A wheel command is a motion and, for
    /// [`Motion::Wheels`], its speeds (left, right), m/s; the step checks
    /// those against the cruise speed.
    pub fn command(
        &mut self,
        wheels: &[(Motion, [f32; 2])],
        states: &[State],
        beacons: Option<&[Led]>,
    ) -> Result<(), Fault> {
        let n = self.len();
        let lit = beacons.map_or(n, <[Led]>::len);
        for (field, len) in [
            ("wheels", wheels.len()),
            ("states", states.len()),
            ("leds", lit),
        ] {
            if len != n {
                return Err(Fault {
                    controller: self.controller().name().to_string(),
                    field: field.into(),
                    problem: format!("{len} rows for {n} robots"),
                });
            }
        }
        let (ids, c) = self.ids_and_controller_mut();
        for (i, &id) in ids.iter().enumerate() {
            c.wheels[id as usize] = wheels[i];
            c.states[id as usize] = states[i];
            c.beacons[id as usize] = beacons.map_or(Led::Off, |b| b[i]);
        }
        Ok(())
    }
}
