//! The controller API: what a robot's behaviour is to the world.
//!
//! A [`Controller`] holds what all robots share (its parameters) and makes
//! one [`Controller::Robot`] value per robot: that robot's own state, its
//! own random stream included. Each tick the world calls
//! [`Controller::step`] for a robot with an [`Io`]: the senses the
//! controller declared ([`Sensors`]), read lazily from the tick's
//! snapshot, and the facts the world knows about the robot (tick, the
//! kinds it accepts, whether it was disturbed). The step returns a
//! [`Command`]: the wheel command for the tick, and optionally a promise
//! of quiescence.
//!
//! **The quiescence contract.** A command with [`Command::quiet_until`]
//! `t` promises: if nothing disturbs the robot, stepping it on any tick
//! before `t` would change nothing (not its state, not its stream, not
//! its broadcast) and would command [`Motion::Still`]. The world may then
//! leave it unstepped until `t`. A *disturbance* ends the promise at once:
//! being moved or turned other than by its own wheels (a push, a drag, a
//! new heading), driven or released by tele-operation, re-informed, and,
//! if the command subscribed to it ([`Command::or_rab_change`]), a change
//! in its range-and-bearing neighbourhood that could change what its step
//! read of its receiver (each count of Stay messages up to the limit it
//! asked for: a count that reached its limit among senders no third robot
//! can hide holds while they stay), checked on every tick or on a
//! schedule the controller gives ([`Command::or_rab_change_at`]: a robot
//! that reads its receiver only every P ticks needs only those checked).
//! The world may always step a
//! robot earlier than `t`: a quiet controller reads the time from
//! [`Io::tick`], never assumes it is stepped every tick, and brings its
//! own state up to date when it is stepped again (a counter of waiting
//! ticks, a stream it would have drawn from). That is the
//! whole of what a controller knows about skipping: the world's calendar,
//! its skipping loops and its reuse of message counts are built on this
//! contract alone, and any controller that honours it gets them.
//!
//! **Cruising.** A moving robot can promise the same of a stretch of
//! ticks whose steps are known in advance ([`Command::cruise_until`]): on
//! every tick before `t` it would command the same wheels and change
//! nothing else, as long as the sensors it names read *clear*. Clear is,
//! for [`Sensors::PROXIMITY`], no obstacle ([`Io::obstacle`] false); for
//! [`Sensors::GROUND`], the grey floor under every ground sensor
//! ([`Io::ground`] all `None`). It reads no other sensor in those ticks.
//! The world moves it by its wheels and steps it again at `t`, at the
//! first disturbance, or at the first tick on which a clear sensor might
//! no longer read clear (it bounds how far any robot can have moved).
//!
//! Built-in controllers are type parameters of the world
//! ([`crate::World`]), so a step is a direct, inlinable call: no dynamic
//! dispatch per robot-tick.

use crate::fastpath::FastPath;
use crate::rng::Pcg32;
use crate::scenario::{KindId, KindMask};
use crate::sensors::camera::{Blob, Led};
use crate::sensors::light::LIGHT_SENSORS;
use crate::sensors::{Near, View};
use crate::stamps::CountCache;
use crate::state::{Motion, State};

/// The sensors a controller reads, as a set: the world computes only
/// these, and reading another is a fault that stops the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Sensors(u8);

impl Sensors {
    /// No sensor.
    pub const NONE: Sensors = Sensors(0);
    /// The proximity ring: the obstacle test and the 24 readings.
    pub const PROXIMITY: Sensors = Sensors(1);
    /// The four ground sensors.
    pub const GROUND: Sensors = Sensors(2);
    /// The range-and-bearing receiver: the Stay messages of neighbours.
    pub const RAB: Sensors = Sensors(4);
    /// The 24 light sensors.
    pub const LIGHT: Sensors = Sensors(8);
    /// The coloured-blob omnidirectional camera.
    pub const CAMERA: Sensors = Sensors(16);
    /// Every sensor.
    pub const ALL: Sensors = Sensors(31);

    /// The union of two sets.
    pub const fn and(self, other: Sensors) -> Sensors {
        Sensors(self.0 | other.0)
    }

    /// Whether every sensor of `other` is in the set.
    pub const fn contains(self, other: Sensors) -> bool {
        self.0 & other.0 == other.0
    }

    /// The names of the sensors in the set, as scenario files and messages
    /// write them.
    pub fn names(self) -> Vec<&'static str> {
        SENSOR_NAMES
            .iter()
            .filter(|(s, _)| self.contains(*s))
            .map(|(_, n)| *n)
            .collect()
    }

    /// The sensor named `name`.
    pub fn from_name(name: &str) -> Option<Sensors> {
        SENSOR_NAMES
            .iter()
            .find(|(_, n)| *n == name)
            .map(|(s, _)| *s)
    }
}

/// Every sensor with its name, in order.
pub const SENSOR_NAMES: [(Sensors, &str); 5] = [
    (Sensors::PROXIMITY, "proximity"),
    (Sensors::GROUND, "ground"),
    (Sensors::RAB, "rab"),
    (Sensors::LIGHT, "light"),
    (Sensors::CAMERA, "camera"),
];

/// A robot's behaviour. See the module documentation for the contract.
pub trait Controller: Clone + Send + Sync + 'static {
    /// One robot's state, its random stream included.
    type Robot: Clone + Send + Sync + std::fmt::Debug;

    /// The sensors the controller reads.
    const SENSORS: Sensors;

    /// The name scenario files give it.
    fn name(&self) -> &str;

    /// Robot `id` at the start of a run, with its own random stream.
    fn robot(&self, id: u32, rng: Pcg32) -> Self::Robot;

    /// Robot `id` at the start of a run that puts it on a site (a
    /// scenario's `resting_on`), as if it had just joined it; `None` (the
    /// default) when the controller has no such state, and the world then
    /// refuses the scenario.
    fn resting(&self, _id: u32, _rng: Pcg32) -> Option<Self::Robot> {
        None
    }

    /// One tick of control: read the senses, return the wheel command.
    fn step(&self, robot: &mut Self::Robot, io: &mut Io<'_, '_, Self>) -> Command;

    /// Whether the controller commands any wheel speeds
    /// ([`Command::wheels`], [`Motion::Wheels`]): the differential-drive
    /// actuator. Without it the world actuates the foot-bot's four named
    /// motions only, and refuses a [`Motion::Wheels`] command as a fault.
    const WHEELS: bool = false;

    /// Whether the controller sets LEDs ([`Controller::beacon`]): the LED
    /// actuator. Without it every beacon stays off and the world keeps
    /// none.
    const LEDS: bool = false;

    /// The colour of the robot's beacon LED at the end of a tick, seen by
    /// other robots' cameras on the next (read only when
    /// [`Controller::LEDS`]).
    fn beacon(&self, _robot: &Self::Robot) -> Led {
        Led::Off
    }

    /// The state the robot broadcasts at the end of a tick: what its
    /// neighbours' receivers hear on the next one, and what the metrics
    /// count (an aggregated robot is one in [`State::Stay`]).
    fn broadcast(&self, robot: &Self::Robot) -> State;

    /// The longest a quiet robot of this controller goes without a look
    /// from the world (to its quiet's end, or to its next RAB check),
    /// ticks, if it is bounded: it sizes the world's calendar. The world
    /// wakes a robot quiet for longer early, which the contract allows.
    fn longest_quiet(&self) -> Option<u32> {
        None
    }
}

/// What one step of control decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// The wheel command for the tick.
    pub wheels: Motion,
    /// Quiet until this tick (0: not quiet).
    pub until: u64,
    /// The first tick at which a change in the robot's RAB neighbourhood
    /// ends the quiet (0: none does).
    pub rab_first: u64,
    /// Ticks between such checks after the first.
    pub rab_every: u32,
    /// The wheel speeds (left, right), m/s, of [`Motion::Wheels`] (unused
    /// otherwise).
    pub speeds: [f32; 2],
    /// The sensors a cruise's promise depends on reading clear
    /// ([`Command::cruise_until`]; [`Sensors::NONE`] otherwise).
    pub clear: Sensors,
}

impl Command {
    /// Drive with `wheels`; step again next tick.
    #[inline]
    pub fn drive(wheels: Motion) -> Command {
        Command {
            wheels,
            until: 0,
            rab_first: 0,
            rab_every: 0,
            speeds: [0.0; 2],
            clear: Sensors::NONE,
        }
    }

    /// Drive with wheel speeds `left` and `right`, m/s ([`Motion::Wheels`]);
    /// step again next tick.
    #[inline]
    pub fn wheels(left: f64, right: f64) -> Command {
        Command {
            speeds: [left as f32, right as f32],
            ..Command::drive(Motion::Wheels)
        }
    }

    /// Stand still, and promise to do nothing before tick `tick` unless
    /// disturbed (the module's contract).
    #[inline]
    pub fn quiet_until(tick: u64) -> Command {
        Command {
            wheels: Motion::Still,
            until: tick,
            rab_first: 0,
            rab_every: 0,
            speeds: [0.0; 2],
            clear: Sensors::NONE,
        }
    }

    /// Drive with `wheels` (not [`Motion::Still`]: a still robot promises
    /// [`Command::quiet_until`]), and promise to command the same, and
    /// change nothing else, on every tick before `tick`, while the sensors
    /// in `clear` read clear and nothing disturbs the robot (the module's
    /// contract, "cruising"). Wheel speeds ([`Motion::Wheels`]) are those
    /// of [`Command::wheels`]: set [`Command::speeds`].
    #[inline]
    pub fn cruise_until(wheels: Motion, tick: u64, clear: Sensors) -> Command {
        debug_assert_ne!(wheels, Motion::Still, "a still robot promises quiet");
        Command {
            until: tick,
            clear,
            ..Command::drive(wheels)
        }
    }

    /// The same quiet, ended also by a change in the robot's RAB
    /// neighbourhood (a robot moving in, out or within it, or starting or
    /// stopping broadcasting Stay) that could change a count of Stay
    /// messages its step read, on any tick: the robot is stepped on the
    /// first tick that sees one.
    #[inline]
    pub fn or_rab_change(self, now: u64) -> Command {
        self.or_rab_change_at(now + 1, 1)
    }

    /// The same quiet, ended by a change in the robot's RAB neighbourhood
    /// seen at one of the ticks `first`, `first + every`, …: the robot is
    /// stepped at the first such tick that sees a change since the quiet
    /// began. The promise is then that, between those ticks, stepping it
    /// would change nothing even after such a change (it reads the RAB only
    /// at those ticks).
    #[inline]
    pub fn or_rab_change_at(mut self, first: u64, every: u32) -> Command {
        self.rab_first = first;
        self.rab_every = every.max(1);
        self
    }
}

/// A controller's fault: it read a sensor it did not declare, or (a
/// controller in another language) returned what the world cannot use.
/// The run stops with it; runs already stored are kept.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("controller {controller}: {field}: {problem}")]
pub struct Fault {
    /// The controller's name.
    pub controller: String,
    /// What it got wrong: the sensor, or the returned field.
    pub field: String,
    /// What was wrong with it.
    pub problem: String,
}

/// How a robot's step broke the controller contract: what the world turns
/// into a [`Fault`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Misstep {
    /// It read a sensor it did not declare.
    Undeclared(Sensors),
    /// It commanded wheels that move the centre faster than the cruise
    /// speed (or are not finite).
    TooFast([f32; 2]),
    /// It commanded wheel speeds without declaring [`Controller::WHEELS`].
    UndeclaredWheels,
}

/// One robot's inputs for one step of controller `C`: its senses, read
/// lazily and memoised from the tick's snapshot (or from a [`Script`] in
/// tests), and what the world knows of it. Reading a sensor outside
/// `C::SENSORS` returns nothing useful and stops the run; for a sensor
/// inside, the check costs nothing (it is decided at compile time).
pub struct Io<'v, 'a, C> {
    source: Source<'v, 'a>,
    scan: Option<crate::sensors::Scan>,
    ground: Option<[Option<u16>; 4]>,
    /// The first undeclared sensor read this step.
    undeclared: Sensors,
    /// The largest count of Stay messages asked for this step.
    rab_most: u32,
    accepts: KindMask,
    tick: u64,
    disturbed: bool,
    controller: std::marker::PhantomData<fn() -> C>,
}

enum Source<'v, 'a> {
    World {
        view: &'v View<'a>,
        i: usize,
        near: &'v mut Near,
        count: &'v mut CountCache,
        /// The travel up to which the robot's last scan holds
        /// ([`View::scan_kept`]).
        clear: &'v mut f64,
    },
    Script(&'v Script<'v>),
}

/// Scripted senses for one tick: what a controller would read from the
/// world, given directly (unit tests of controllers).
#[derive(Clone, Debug)]
pub struct Script<'c> {
    /// A front ray reads above the obstacle threshold.
    pub obstacle: bool,
    /// The site under each ground sensor (`None`: grey floor).
    pub ground: [Option<u16>; 4],
    /// The kind of each site.
    pub kinds: &'c [KindId],
    /// The ground reading of each kind.
    pub readings: &'c [f64],
    /// Stay messages received.
    pub stay_messages: u32,
    /// The light readings.
    pub light: [f64; LIGHT_SENSORS],
    /// The blobs the camera sees.
    pub blobs: &'c [Blob],
    /// The tick.
    pub tick: u64,
    /// Whether the robot was disturbed since its last step.
    pub disturbed: bool,
}

impl<'v, 'a, C: Controller> Io<'v, 'a, C> {
    /// Robot `i`'s inputs in `view`, with the caller's scratch for counting
    /// messages and the robot's kept count.
    #[inline(always)]
    pub(crate) fn new(
        view: &'v View<'a>,
        i: usize,
        near: &'v mut Near,
        count: &'v mut CountCache,
        clear: &'v mut f64,
        accepts: KindMask,
        disturbed: bool,
    ) -> Self {
        Io {
            tick: view.tick,
            source: Source::World {
                view,
                i,
                near,
                count,
                clear,
            },
            scan: None,
            ground: None,
            undeclared: Sensors::NONE,
            rab_most: 0,
            accepts,
            disturbed,
            controller: std::marker::PhantomData,
        }
    }

    /// Inputs that read a script, for a robot that accepts `accepts`.
    pub fn scripted(script: &'v Script<'v>, accepts: KindMask) -> Self {
        Io {
            tick: script.tick,
            source: Source::Script(script),
            scan: None,
            ground: None,
            undeclared: Sensors::NONE,
            rab_most: 0,
            accepts,
            disturbed: script.disturbed,
            controller: std::marker::PhantomData,
        }
    }

    /// The tick being stepped (ticks are counted from 0).
    #[inline(always)]
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The kinds of site the robot may rest on, as a bit set
    /// ([`crate::scenario::ALL_KINDS`] unless it is informed).
    #[inline(always)]
    pub fn accepts(&self) -> KindMask {
        self.accepts
    }

    /// Whether, since its previous step, anything but its own wheels moved
    /// or turned the robot, drove it, or re-informed it. An undisturbed
    /// robot whose wheels were still reads the ground it read then.
    #[inline(always)]
    pub fn disturbed(&self) -> bool {
        self.disturbed
    }

    #[inline(always)]
    fn has(&mut self, sensor: Sensors) -> bool {
        if C::SENSORS.contains(sensor) {
            return true;
        }
        if self.undeclared == Sensors::NONE {
            self.undeclared = sensor;
        }
        false
    }

    /// The largest limit of this step's counts of Stay messages: what the
    /// step read of its receiver is min(n, that limit) at most.
    pub(crate) fn rab_most(&self) -> u32 {
        self.rab_most
    }

    /// The first sensor read this step that the controller did not declare.
    pub(crate) fn undeclared(&self) -> Option<Sensors> {
        (self.undeclared != Sensors::NONE).then_some(self.undeclared)
    }

    /// Whether a front proximity ray reads above the obstacle threshold.
    #[inline(always)]
    pub fn obstacle(&mut self) -> bool {
        if !self.has(Sensors::PROXIMITY) {
            return false;
        }
        match &mut self.source {
            Source::World {
                view,
                i,
                near,
                clear,
                ..
            } => {
                if let Some(scan) = self.scan {
                    return scan.obstacle;
                }
                let scan = view.scan_kept(*i, near, clear);
                self.scan = Some(scan);
                scan.obstacle
            }
            Source::Script(script) => script.obstacle,
        }
    }

    /// The 24 proximity readings (ARGoS's formula), ray k at 7.5° + 15° k
    /// counter-clockwise from ahead.
    pub fn proximity(&mut self) -> [f64; crate::sensors::PROXIMITY_RAYS] {
        if !self.has(Sensors::PROXIMITY) {
            return [0.0; crate::sensors::PROXIMITY_RAYS];
        }
        match &self.source {
            Source::World { view, i, .. } => view.proximity(*i),
            Source::Script(script) => {
                let reading = if script.obstacle { 1.0 } else { 0.0 };
                [reading; crate::sensors::PROXIMITY_RAYS]
            }
        }
    }

    /// Whether another robot may touch this one by the end of the tick;
    /// `true` (the safe answer) if the controller never scanned.
    #[inline(always)]
    pub(crate) fn crowded(&self) -> bool {
        self.scan.is_none_or(|s| s.crowded)
    }

    /// The site under each ground sensor (`None`: grey floor), in the
    /// order of the robot's ground sensors.
    #[inline(always)]
    pub fn ground(&mut self) -> [Option<u16>; 4] {
        if !self.has(Sensors::GROUND) {
            return [None; 4];
        }
        if let Some(under) = self.ground {
            return under;
        }
        let under = match &mut self.source {
            Source::World { view, i, near, .. } => view.ground_sites(*i, &mut near.counters),
            Source::Script(script) => script.ground,
        };
        self.ground = Some(under);
        under
    }

    /// The reading of each ground sensor: its site's kind's reading, or
    /// grey's (0.498).
    pub fn ground_readings(&mut self) -> [f64; 4] {
        let under = self.ground();
        under.map(|s| match (s, &self.source) {
            (Some(k), Source::World { view, .. }) => view.kinds[usize::from(view.kind(k))].reading,
            (Some(k), Source::Script(script)) => {
                script.readings[usize::from(script.kinds[k as usize])]
            }
            (None, _) => crate::scenario::GREY_READING,
        })
    }

    /// The kind of site `site`.
    #[inline]
    pub fn kind(&self, site: u16) -> KindId {
        match &self.source {
            Source::World { view, .. } => view.kind(site),
            Source::Script(script) => script.kinds[site as usize],
        }
    }

    /// min(n, limit), where n is the number of Stay messages the robot
    /// receives this tick (neighbours within RAB range and in line of
    /// sight that broadcast Stay at the end of the previous tick). Ask for
    /// no more than a decision needs: counting stops at the limit.
    #[inline(always)]
    pub fn stay_messages(&mut self, limit: u32) -> u32 {
        if !self.has(Sensors::RAB) {
            return 0;
        }
        self.rab_most = self.rab_most.max(limit);
        match &mut self.source {
            Source::World {
                view,
                i,
                near,
                count,
                ..
            } => view.stay_messages_kept(*i, limit, near, count),
            Source::Script(script) => script.stay_messages.min(limit),
        }
    }
}

impl<C: Controller> Io<'_, '_, C> {
    /// The 24 light readings (ARGoS's `footbot_light` `rot_z_only`,
    /// docs/MODEL.md §10.2), sensor k at π/24 + k π/12 counter-clockwise
    /// from ahead, each in [0, 1].
    pub fn light(&mut self) -> [f64; LIGHT_SENSORS] {
        if !self.has(Sensors::LIGHT) {
            return [0.0; LIGHT_SENSORS];
        }
        match &mut self.source {
            Source::World { view, i, near, .. } => view.light(*i, &mut near.counters),
            Source::Script(script) => script.light,
        }
    }

    /// The blobs the camera sees within the ground half range `half_range`
    /// (m; [`crate::ground_half_range`] of the aperture), in the order of
    /// the robots' identities (docs/MODEL.md §10.2).
    pub fn camera(&mut self, half_range: f64) -> &[Blob] {
        if !self.has(Sensors::CAMERA) {
            return &[];
        }
        match &mut self.source {
            Source::World { view, i, near, .. } => {
                let Near {
                    blobs,
                    blob_keys,
                    counters,
                    ..
                } = &mut **near;
                view.camera(*i, half_range, blobs, blob_keys, counters);
                &near.blobs
            }
            Source::Script(script) => script.blobs,
        }
    }
}

/// The messages of a quiet robot that subscribed to its RAB
/// neighbourhood: whether anything in it changed since `since` that could
/// change what its step read of its receiver. `anchored`: what it read was
/// at most min(n, `count.n`), and `count`, its kept count, reached that
/// among its anchors ([`View::anchored`]): then only they, or the robot
/// itself, changing can change it.
#[inline(always)]
pub(crate) fn rab_changed(
    view: &View,
    i: usize,
    since: u64,
    count: &CountCache,
    anchored: bool,
    near: &mut Near,
) -> bool {
    let Some(stamps) = view.stamps else {
        return true;
    };
    if anchored && view.anchored(stamps, i, count) {
        near.counters.hit(FastPath::CountAnchors);
        return false;
    }
    view.newest_stamp_around(stamps, i, near) > since
}
