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
use crate::sensors::PROXIMITY_RAYS;
use crate::state::{Motion, State};
use crate::world::World;

/// The world's side of a batched controller.
#[derive(Clone, Debug)]
pub struct Batched {
    name: String,
    sensors: Sensors,
    /// The wheels of each robot, by identity.
    wheels: Vec<Motion>,
    /// The state each robot broadcasts, by identity.
    states: Vec<State>,
}

impl Batched {
    /// Controller `name` of `robots` robots that reads `sensors`; every
    /// robot starts still.
    pub fn new(name: &str, sensors: Sensors, robots: u32) -> Batched {
        Batched {
            name: name.into(),
            sensors,
            wheels: vec![Motion::Still; robots as usize],
            states: vec![State::RandomWalk; robots as usize],
        }
    }

    /// The sensors its observations carry.
    pub fn sensors(&self) -> Sensors {
        self.sensors
    }
}

impl Controller for Batched {
    /// The robot's identity.
    type Robot = u32;
    /// Observations are made by [`World::observe`], outside the step.
    const SENSORS: Sensors = Sensors::NONE;

    fn name(&self) -> &str {
        &self.name
    }

    fn robot(&self, id: u32, _rng: Pcg32) -> u32 {
        id
    }

    #[inline]
    fn step(&self, id: &mut u32, _io: &mut Io<'_, '_, Self>) -> Command {
        Command::drive(self.wheels[*id as usize])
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
}

impl<C: Controller> World<C> {
    /// Fills `out` with every robot's `sensors` in the current snapshot:
    /// what each would sense if stepped now.
    pub fn observe(&self, sensors: Sensors, out: &mut Observations) {
        let n = self.len();
        out.tick = self.tick();
        out.robots = n;
        let fill = |on: Sensors, len: usize| if sensors.contains(on) { len } else { 0 };
        out.obstacle.clear();
        out.proximity.clear();
        out.ground.clear();
        out.on_accepted.clear();
        out.stay_messages.clear();
        out.obstacle.reserve(fill(Sensors::PROXIMITY, n));
        out.proximity
            .reserve(fill(Sensors::PROXIMITY, n * PROXIMITY_RAYS));
        out.ground.reserve(fill(Sensors::GROUND, n * 4));
        out.on_accepted.reserve(fill(Sensors::GROUND, n * 4));
        out.stay_messages.reserve(fill(Sensors::RAB, n));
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
        }
    }
}

impl World<Batched> {
    /// Sets the wheels and broadcast states of every robot, in slot order,
    /// for the next step. `wheels` and `states` have one entry per robot.
    pub fn command(&mut self, wheels: &[Motion], states: &[State]) -> Result<(), Fault> {
        let n = self.len();
        for (field, len) in [("wheels", wheels.len()), ("states", states.len())] {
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
        }
        Ok(())
    }
}
