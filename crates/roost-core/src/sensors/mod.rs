//! Sensing: what a robot perceives of the world at the start of a tick,
//! one module per sensor: [`proximity`] (the ring of 24 rays), [`ground`]
//! (the four ground sensors) and [`rab`] (the range-and-bearing messages
//! of neighbours: range, occlusion, noise, the count's cap). Each answers
//! its queries by a fast path and by a brute-force twin, the plain
//! stepping the fast paths are tested against ([`crate::fastpath`]).
//!
//! Adding a sensor is one module here (its queries on [`View`], its twin,
//! its tests) and its registration: a [`crate::control::Sensors`] bit and
//! the [`crate::control::Io`] method that reads it.
//!
//! Everything here reads the tick's snapshot ([`View`]) and writes nothing,
//! so robots can be sensed in any order or in parallel. The controller only
//! ever needs three derived facts (is the front blocked? which site is
//! perceived? are at least m neighbours in Stay?), and each is computed
//! exactly but lazily, with early exits, instead of simulating all 24 rays
//! and all messages for every robot on every tick.
//!
//! **Telling kinds apart by reading** (docs/MODEL.md §3.4). A ground sensor
//! over a site of kind k reads k's reading, on grey floor 0.498; it takes a
//! reading r for kind k when |r − reading_k| < `ground_tolerance` (τ).
//! [`crate::Scenario::validate`] admits only kinds whose windows are
//! disjoint and clear of grey (every reading farther than τ from 0.498,
//! any two at least 2τ apart; closer kinds are refused, naming both), so a
//! noiseless reading always names the kind under the sensor and no other.
//! The sensors therefore find the site under each sensor geometrically and
//! look its kind up ([`View::kind`]): one byte per site, the same work for
//! two kinds as for eight.

pub mod camera;
pub mod ground;
pub mod light;
pub mod proximity;
pub mod rab;

pub use proximity::{obstacle_distance, ray_angle, Scan, PROXIMITY_RAYS};
pub use rab::NEAR_SENDERS;

use std::f64::consts::PI;

use crate::fastpath::{Counters, FastPath, FastPaths};
use crate::params::{Params, Perception};
use crate::scenario::{Kind, KindId, Light, Site};
use crate::spatial::Grid;
use crate::stamps::{AroundMemo, Stamps};
use crate::state::State;
use camera::Led;

/// Constants derived once from the parameters for fast sensing.
#[derive(Clone, Debug)]
pub struct SensorConfig {
    pub(crate) body_radius: f64,
    /// Unit vectors of the rays in the body frame (x forward, y left).
    pub(crate) rays: [[f64; 2]; PROXIMITY_RAYS],
    /// Indices of the rays in the front half (−90°, 90°).
    pub(crate) front_rays: Vec<usize>,
    pub(crate) proximity_range: f64,
    /// Hits closer than this (beyond the body edge) are obstacles.
    pub(crate) obstacle_reach: Option<f64>,
    pub(crate) ground: [[f64; 2]; 4],
    /// max |ground sensor offset|, for the all-in / all-out shortcut.
    pub(crate) ground_reach: f64,
    /// The paper's or the code's site perception (the sensors' tests read
    /// it; the controller applies its own).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) perception: Perception,
    /// Centre distance under which two robots may touch by the end of a tick.
    pub(crate) contact_reach: f64,
    /// The cruise wheel speed, m/s: the fastest a centre may move.
    pub(crate) cruise_speed: f64,
    pub(crate) rab_range: f64,
    pub(crate) line_of_sight: bool,
    pub(crate) rab_noise: f64,
    pub(crate) rab_drop: f64,
    /// Every robot in range counts, not only those broadcasting Stay
    /// ([`crate::params::RabCounted::EveryRobot`]).
    pub(crate) count_every_robot: bool,
    /// Only informed robots broadcasting Stay count
    /// ([`crate::params::RabCounted::InformedStay`]).
    pub(crate) count_informed_only: bool,
    /// Senders closer than this cannot be hidden by a third robot that
    /// overlaps neither end by more than [`crate::physics::OVERLAP_TOLERANCE`]
    /// (see [`unblockable_distance`]); at most [`NEAR_SENDERS`].
    pub(crate) unblockable: f64,
}

impl SensorConfig {
    /// Derives the sensing constants from the parameters.
    pub fn new(params: &Params) -> SensorConfig {
        let robot = &params.robot;
        let rays = std::array::from_fn(|k| {
            let a = ray_angle(k);
            [libm::cos(a), libm::sin(a)]
        });
        let front_rays = (0..PROXIMITY_RAYS)
            .filter(|&k| {
                let a = ray_angle(k);
                !(PI / 2.0..=1.5 * PI).contains(&a)
            })
            .collect();
        let ground_reach = robot
            .ground_sensors
            .iter()
            .map(|[x, y]| x.hypot(*y))
            .fold(0.0, f64::max);
        SensorConfig {
            body_radius: robot.body_radius,
            rays,
            front_rays,
            proximity_range: robot.proximity_range,
            obstacle_reach: obstacle_distance(robot.obstacle_threshold, robot.proximity_range),
            ground: robot.ground_sensors,
            ground_reach,
            perception: params.controller.perception,
            contact_reach: 2.0 * robot.body_radius + 2.0 * robot.step_length() + 1e-9,
            cruise_speed: robot.wheel_speed,
            rab_range: params.rab.range,
            line_of_sight: params.rab.line_of_sight,
            rab_noise: params.rab.distance_noise,
            rab_drop: params.rab.packet_drop,
            count_every_robot: params.rab.counted == crate::params::RabCounted::EveryRobot,
            count_informed_only: params.rab.counted == crate::params::RabCounted::InformedStay,
            unblockable: unblockable_distance(robot.body_radius).min(NEAR_SENDERS),
        }
    }
}

/// The distance below which no third disc of radius r can cut the segment
/// between two robots' centres without overlapping one of them by more
/// than the contact tolerance. A disc cuts the segment when its centre is
/// within r of it; the point within r of a segment of length d that is
/// farthest from both ends lies r off its midpoint, sqrt(d²/4 + r²) from
/// each. So with every centre at least R = 2r − tolerance from the others,
/// nothing cuts a segment shorter than 2 sqrt(R² − r²) (0.294 m for the
/// foot-bot). A small margin keeps rounding on the safe side.
pub fn unblockable_distance(r: f64) -> f64 {
    let min_gap = 2.0 * r - crate::physics::OVERLAP_TOLERANCE;
    0.999 * 2.0 * (min_gap * min_gap - r * r).max(0.0).sqrt()
}

/// A read-only snapshot of the world at the start of a tick.
#[derive(Clone, Copy)]
pub struct View<'a> {
    /// Sensing constants.
    pub cfg: &'a SensorConfig,
    /// Wall radius, m.
    pub arena_radius: f64,
    /// The sites.
    pub sites: &'a [Site],
    /// The kinds of site.
    pub kinds: &'a [Kind],
    /// Centre x of every robot, m.
    pub x: &'a [f64],
    /// Centre y, m.
    pub y: &'a [f64],
    /// Heading unit vector, x component.
    pub hx: &'a [f64],
    /// Heading unit vector, y component.
    pub hy: &'a [f64],
    /// The state each robot broadcast on the previous tick.
    pub broadcast: &'a [State],
    /// Whether each robot is informed (for `rab.counted = "informed-stay"`).
    pub informed: &'a [bool],
    /// The identity of the robot in each slot (for order-free noise draws).
    pub ids: &'a [u32],
    /// Robots binned by position.
    pub grid: &'a Grid,
    /// Run seed (for the counter-based message noise).
    pub seed: u64,
    /// The tick being computed.
    pub tick: u64,
    /// The fast paths on ([`FastPaths::NONE`]: every query by brute force).
    pub paths: FastPaths,
    /// Change stamps, when a robot may reuse its message count (not
    /// without [`FastPath::CountReuse`], nor with message noise or drops).
    pub stamps: Option<&'a Stamps>,
    /// No two robots overlap by more than the contact tolerance (every
    /// contact resolution so far converged), so the nearest senders need
    /// no line-of-sight test.
    pub separated: bool,
    /// What the light sensor and the camera see.
    pub optics: Optics<'a>,
    /// How far, at most, any robot may have moved since the world began
    /// (m, a bound that only grows): what a robot's kept clear scan is
    /// measured against ([`View::scan_kept`]).
    pub travel: f64,
}

/// The lights and LEDs of a snapshot.
#[derive(Clone, Copy)]
pub struct Optics<'a> {
    /// The arena's lights.
    pub lights: &'a [Light],
    /// The lights each robot senses (bit l: light l), by slot.
    pub light_masks: &'a [u8],
    /// Each robot's beacon LED, as set at the end of the previous tick.
    pub beacons: &'a [Led],
}

impl View<'_> {
    /// Whether fast path `path` is on.
    #[inline(always)]
    pub fn fast(&self, path: FastPath) -> bool {
        self.paths.has(path)
    }

    /// The kind of site k.
    #[inline]
    pub fn kind(&self, site: u16) -> KindId {
        self.sites[site as usize].kind
    }
}

/// Scratch of one thread of control, reused every tick: the robots near a
/// receiver with their squared distances ([`View::stay_messages`]), and the
/// newest change stamps around the cells read this tick.
#[derive(Clone, Debug, Default)]
pub struct Near {
    robots: Vec<(f64, u32)>,
    /// The senders of the last count, when it reached its limit among the
    /// unblockable ones ([`crate::stamps::CountCache::anchors`]).
    anchors: crate::stamps::Anchors,
    /// For [`crate::stamps::CountCache::holds`].
    pub around: AroundMemo,
    /// The fast paths taken on this thread since they were last collected.
    pub counters: Counters,
    /// The first robot whose controller broke the contract this tick, and
    /// how.
    pub fault: Option<(usize, crate::control::Misstep)>,
    /// The blobs of the last camera read.
    pub blobs: Vec<camera::Blob>,
    /// Scratch of [`View::blobs`].
    pub blob_keys: Vec<u64>,
}

impl Near {
    /// Empty scratch.
    pub fn new() -> Near {
        Near::default()
    }
}

/// A hand-made snapshot for the sensors' tests: robots at given poses and
/// states in a 4 m arena with a black and a white site.
#[cfg(test)]
pub(crate) mod fixture {
    use super::*;
    use crate::scenario::Colour;

    pub(crate) struct Fixture {
        pub(crate) cfg: SensorConfig,
        pub(crate) x: Vec<f64>,
        pub(crate) y: Vec<f64>,
        pub(crate) hx: Vec<f64>,
        pub(crate) hy: Vec<f64>,
        pub(crate) states: Vec<State>,
        pub(crate) informed: Vec<bool>,
        pub(crate) ids: Vec<u32>,
        pub(crate) grid: Grid,
        pub(crate) sites: Vec<Site>,
        pub(crate) kinds: Vec<Kind>,
        pub(crate) lights: Vec<Light>,
        pub(crate) light_masks: Vec<u8>,
        pub(crate) beacons: Vec<Led>,
    }

    impl Fixture {
        pub(crate) fn new(robots: &[(f64, f64, f64)], states: Vec<State>) -> Fixture {
            let params = Params::paper();
            let x: Vec<f64> = robots.iter().map(|r| r.0).collect();
            let y: Vec<f64> = robots.iter().map(|r| r.1).collect();
            let mut grid = Grid::new(4.0, robots.len());
            grid.rebuild(&x, &y);
            Fixture {
                cfg: SensorConfig::new(&params),
                hx: robots.iter().map(|r| r.2.cos()).collect(),
                hy: robots.iter().map(|r| r.2.sin()).collect(),
                informed: vec![false; x.len()],
                ids: (0..x.len() as u32).collect(),
                x,
                y,
                states,
                grid,
                sites: vec![
                    Site {
                        kind: Colour::Black.id(),
                        x: -1.5,
                        y: 0.0,
                        radius: 0.9,
                    },
                    Site {
                        kind: Colour::White.id(),
                        x: 1.5,
                        y: 0.0,
                        radius: 0.9,
                    },
                ],
                kinds: Kind::defaults(),
                lights: Vec::new(),
                light_masks: vec![0; robots.len()],
                beacons: vec![Led::Off; robots.len()],
            }
        }

        /// The same robots with `lights`, each sensed by every robot.
        pub(crate) fn with_lights(mut self, lights: Vec<Light>) -> Fixture {
            self.light_masks = vec![u8::MAX; self.x.len()];
            self.lights = lights;
            self
        }

        /// The same robots with these beacons lit.
        pub(crate) fn with_beacons(mut self, beacons: Vec<Led>) -> Fixture {
            self.beacons = beacons;
            self
        }

        pub(crate) fn view(&self) -> View<'_> {
            View {
                cfg: &self.cfg,
                arena_radius: 4.0,
                sites: &self.sites,
                kinds: &self.kinds,
                x: &self.x,
                y: &self.y,
                hx: &self.hx,
                hy: &self.hy,
                broadcast: &self.states,
                informed: &self.informed,
                ids: &self.ids,
                grid: &self.grid,
                seed: 1,
                tick: 0,
                paths: crate::fastpath::FastPaths::ALL,
                stamps: None,
                separated: crate::physics::max_overlap(&self.x, &self.y, self.cfg.body_radius)
                    < crate::physics::OVERLAP_TOLERANCE,
                optics: Optics {
                    lights: &self.lights,
                    light_masks: &self.light_masks,
                    beacons: &self.beacons,
                },
                travel: 0.0,
            }
        }
    }
}
