//! Sensing: what a robot perceives of the world at the start of a tick —
//! the proximity ring, the four ground sensors and the range-and-bearing
//! (RAB) messages of its neighbours.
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

use std::f64::consts::PI;

use crate::params::{Params, Perception};
use crate::rng::mix64;
use crate::scenario::{Kind, KindId, Site, GREY_READING};
use crate::spatial::Grid;
use crate::stamps::{AroundMemo, Stamps};
use crate::state::State;

/// Number of proximity rays.
pub const PROXIMITY_RAYS: usize = 24;

/// Angle of proximity ray `k` in the body frame, rad (7.5° + 15° k,
/// counter-clockwise from straight ahead).
pub fn ray_angle(k: usize) -> f64 {
    (7.5 + 15.0 * k as f64).to_radians()
}

/// ARGoS's foot-bot proximity reading for an object at distance `d` (m)
/// beyond the body edge; `None` for no hit within range.
pub fn proximity_reading(d: Option<f64>) -> f64 {
    match d {
        None => 0.0,
        Some(d) if d < 0.009_889_556 => 1.0,
        Some(d) => (0.010_052_7 / (d + 0.000_163_144)).clamp(0.0, 1.0),
    }
}

/// The largest hit distance beyond the body edge whose reading exceeds
/// `threshold`, or `None` if no reading can (threshold ≥ 1).
pub fn obstacle_distance(threshold: f64, range: f64) -> Option<f64> {
    if threshold >= 1.0 {
        None
    } else if threshold <= 0.0 {
        Some(range)
    } else {
        Some((0.010_052_7 / threshold - 0.000_163_144).min(range))
    }
}

/// Distance along a ray (origin o, unit direction u) to a disc of radius
/// `rad` centred at c; `Some(0)` if the origin is inside it.
#[inline]
pub fn ray_disc(ox: f64, oy: f64, ux: f64, uy: f64, cx: f64, cy: f64, rad: f64) -> Option<f64> {
    let wx = cx - ox;
    let wy = cy - oy;
    let c = wx * wx + wy * wy - rad * rad;
    if c <= 0.0 {
        return Some(0.0);
    }
    let b = wx * ux + wy * uy;
    if b <= 0.0 {
        return None;
    }
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    Some(b - disc.sqrt())
}

/// Distance along a ray from a point inside a circle (the wall) to it.
#[inline]
pub fn ray_wall(ox: f64, oy: f64, ux: f64, uy: f64, radius: f64) -> f64 {
    let b = ox * ux + oy * uy;
    let c = ox * ox + oy * oy - radius * radius;
    // c ≤ 0 inside the wall, so the root is real and ≥ 0.
    (-b + (b * b - c).max(0.0).sqrt()).max(0.0)
}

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
    pub(crate) perception: Perception,
    /// Centre distance under which two robots may touch by the end of a tick.
    pub(crate) contact_reach: f64,
    pub(crate) rab_range: f64,
    pub(crate) line_of_sight: bool,
    pub(crate) rab_noise: f64,
    pub(crate) rab_drop: f64,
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
            rab_range: params.rab.range,
            line_of_sight: params.rab.line_of_sight,
            rab_noise: params.rab.distance_noise,
            rab_drop: params.rab.packet_drop,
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
    /// The identity of the robot in each slot (for order-free noise draws).
    pub ids: &'a [u32],
    /// Robots binned by position.
    pub grid: &'a Grid,
    /// Run seed (for the counter-based message noise).
    pub seed: u64,
    /// The tick being computed.
    pub tick: u64,
    /// Answer every query by brute force over all robots and all rays (the
    /// reference stepping that the fast paths are tested against).
    pub reference: bool,
    /// Change stamps, when a robot may reuse its message count (not in the
    /// reference stepping, nor with message noise or drops).
    pub stamps: Option<&'a Stamps>,
    /// No two robots overlap by more than the contact tolerance (every
    /// contact resolution so far converged), so the nearest senders need
    /// no line-of-sight test.
    pub separated: bool,
}

/// What one neighbourhood scan of a robot found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scan {
    /// A front ray reads above the obstacle threshold.
    pub obstacle: bool,
    /// Another robot is within two body radii plus two steps: after this
    /// tick's motion the two could touch.
    pub crowded: bool,
}

/// What the ground sensors of a robot report.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ground {
    /// The site the robot perceives (according to the perception rule), if any.
    pub site: Option<u16>,
    /// At least one sensor reads grey.
    pub any_grey: bool,
}

impl View<'_> {
    /// Ray `k` of robot `i` in the world frame: origin on the body edge and
    /// unit direction.
    #[inline]
    fn ray(&self, i: usize, k: usize) -> (f64, f64, f64, f64) {
        let [cx, cy] = self.cfg.rays[k];
        let ux = self.hx[i] * cx - self.hy[i] * cy;
        let uy = self.hy[i] * cx + self.hx[i] * cy;
        let r = self.cfg.body_radius;
        (self.x[i] + r * ux, self.y[i] + r * uy, ux, uy)
    }

    /// Hit distance of ray k of robot i beyond the body edge, within
    /// `reach`, against the wall and other robots.
    fn ray_hit(&self, i: usize, k: usize, reach: f64) -> Option<f64> {
        let (ox, oy, ux, uy) = self.ray(i, k);
        let r = self.cfg.body_radius;
        let mut best = ray_wall(ox, oy, ux, uy, self.arena_radius);
        let (px, py) = (self.x[i], self.y[i]);
        self.grid.for_each_near(px, py, 2.0 * r + reach, |j| {
            let j = j as usize;
            if j != i {
                if let Some(t) = ray_disc(ox, oy, ux, uy, self.x[j], self.y[j], r) {
                    best = best.min(t);
                }
            }
            true
        });
        (best <= reach).then_some(best)
    }

    /// All 24 proximity readings of robot i (ARGoS's formula).
    pub fn proximity(&self, i: usize) -> [f64; PROXIMITY_RAYS] {
        let range = self.cfg.proximity_range;
        std::array::from_fn(|k| proximity_reading(self.ray_hit(i, k, range)))
    }

    /// Whether any front-half ray of robot i reads above the obstacle
    /// threshold. Exact: only objects within the obstacle reach can produce
    /// such a reading, so only those are ray-cast.
    pub fn obstacle(&self, i: usize) -> bool {
        self.scan(i).obstacle
    }

    /// One pass over robot i's neighbourhood: the obstacle test, and whether
    /// any robot is close enough to touch it by the end of the tick.
    pub fn scan(&self, i: usize) -> Scan {
        if self.reference {
            return self.scan_reference(i);
        }
        let r = self.cfg.body_radius;
        let (px, py) = (self.x[i], self.y[i]);
        let (hx, hy) = (self.hx[i], self.hy[i]);
        let reach = self.cfg.obstacle_reach;
        let front_near = reach.map_or(0.0, |d| 2.0 * r + d);
        let contact = self.cfg.contact_reach;
        let scan_reach = front_near.max(contact);
        // Robots in front within the obstacle reach: the only ones a front
        // ray reading above the threshold can come from.
        let mut front = [0u32; 8];
        let mut n_front = 0;
        let mut overflow = false;
        let mut crowded = false;
        let mut visit = |j: u32| {
            if j as usize == i {
                return;
            }
            let dx = self.x[j as usize] - px;
            let dy = self.y[j as usize] - py;
            let d2 = dx * dx + dy * dy;
            crowded |= d2 < contact * contact;
            // Behind the robot cannot meet a front ray.
            if d2 < front_near * front_near && dx * hx + dy * hy > -r {
                if n_front < front.len() {
                    front[n_front] = j;
                    n_front += 1;
                } else {
                    overflow = true;
                }
            }
        };
        // The grid's cells are at least the reach of the paper's robots, so
        // their 3 × 3 block around the robot holds every robot within it;
        // robots made larger by their parameters query the square instead.
        if scan_reach <= self.grid.cell_size() {
            self.grid.for_each_around(i, &mut visit);
        } else {
            self.grid.for_each_near(px, py, scan_reach, |j| {
                visit(j);
                true
            });
        }
        let Some(reach) = reach else {
            return Scan {
                obstacle: false,
                crowded,
            };
        };
        let wall_near = px * px + py * py > (self.arena_radius - r - reach).max(0.0).powi(2);
        if !wall_near && n_front == 0 {
            return Scan {
                obstacle: false,
                crowded,
            };
        }
        let obstacle = if overflow {
            self.cfg
                .front_rays
                .iter()
                .any(|&k| self.ray_hit(i, k, reach).is_some_and(|d| d < reach))
        } else {
            self.cfg.front_rays.iter().any(|&k| {
                let (ox, oy, ux, uy) = self.ray(i, k);
                let mut best = if wall_near {
                    ray_wall(ox, oy, ux, uy, self.arena_radius)
                } else {
                    f64::INFINITY
                };
                for &j in &front[..n_front] {
                    let j = j as usize;
                    if let Some(t) = ray_disc(ox, oy, ux, uy, self.x[j], self.y[j], r) {
                        best = best.min(t);
                    }
                }
                best < reach
            })
        };
        Scan { obstacle, crowded }
    }

    /// [`View::scan`] by brute force: every front ray against the wall and
    /// every other robot; `crowded` is always (safely) true.
    fn scan_reference(&self, i: usize) -> Scan {
        let r = self.cfg.body_radius;
        let obstacle = self.cfg.obstacle_reach.is_some_and(|reach| {
            self.cfg.front_rays.iter().any(|&k| {
                let (ox, oy, ux, uy) = self.ray(i, k);
                let mut best = ray_wall(ox, oy, ux, uy, self.arena_radius);
                for j in (0..self.x.len()).filter(|&j| j != i) {
                    if let Some(t) = ray_disc(ox, oy, ux, uy, self.x[j], self.y[j], r) {
                        best = best.min(t);
                    }
                }
                best < reach
            })
        });
        Scan {
            obstacle,
            crowded: true,
        }
    }

    /// Position of ground sensor s of robot i.
    #[inline]
    fn ground_point(&self, i: usize, s: usize) -> (f64, f64) {
        let [gx, gy] = self.cfg.ground[s];
        (
            self.x[i] + self.hx[i] * gx - self.hy[i] * gy,
            self.y[i] + self.hy[i] * gx + self.hx[i] * gy,
        )
    }

    /// Site under each ground sensor of robot i.
    pub fn ground_sites(&self, i: usize) -> [Option<u16>; 4] {
        if self.reference {
            return self.ground_sites_each(i);
        }
        // Most of a walk is far from every site: the robot's cell says so.
        if self.grid.far_from_discs(i) {
            return [None; 4];
        }
        let (px, py) = (self.x[i], self.y[i]);
        let reach = self.cfg.ground_reach;
        let mut on_a_border = false;
        for (k, site) in self.sites.iter().enumerate() {
            let (dx, dy) = (px - site.x, py - site.y);
            let d2 = dx * dx + dy * dy;
            let outer = site.radius + reach;
            if d2 > outer * outer {
                continue;
            }
            let inner = site.radius - reach;
            if inner > 0.0 && d2 < inner * inner {
                return [Some(k as u16); 4];
            }
            on_a_border = true;
            break;
        }
        if !on_a_border {
            return [None; 4];
        }
        self.ground_sites_each(i)
    }

    /// Each sensor tested against every site.
    fn ground_sites_each(&self, i: usize) -> [Option<u16>; 4] {
        std::array::from_fn(|s| {
            let (gx, gy) = self.ground_point(i, s);
            self.sites
                .iter()
                .position(|site| site.contains(gx, gy))
                .map(|k| k as u16)
        })
    }

    /// Ground-sensor readings of robot i: the reading of the kind of the
    /// site under each sensor (0 black, 1 white), 0.498 on grey.
    pub fn ground_readings(&self, i: usize) -> [f64; 4] {
        self.ground_sites(i).map(|s| match s {
            Some(k) => self.kinds[usize::from(self.sites[k as usize].kind)].reading,
            None => GREY_READING,
        })
    }

    /// The site robot i perceives and whether any sensor reads grey.
    pub fn ground(&self, i: usize) -> Ground {
        let sites = self.ground_sites(i);
        let any_grey = sites.iter().any(Option::is_none);
        let site = match self.cfg.perception {
            Perception::AllSensors => {
                let first = sites[0];
                (first.is_some() && sites.iter().all(|&s| s == first))
                    .then_some(first)
                    .flatten()
            }
            Perception::AnySensor => sites.iter().flatten().next().copied(),
        };
        Ground { site, any_grey }
    }

    /// The kind of site k.
    #[inline]
    pub fn kind(&self, site: u16) -> KindId {
        self.sites[site as usize].kind
    }

    /// Whether the message of j survives the channel's drop and distance
    /// noise; both come from a counter-based hash of (seed, tick, i, j), so
    /// the answer never depends on visiting order.
    fn survives_noise(&self, i: usize, j: usize, dist2: f64) -> bool {
        let cfg = self.cfg;
        if cfg.rab_drop <= 0.0 && cfg.rab_noise <= 0.0 {
            return true;
        }
        let unit = |bits: u64| (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        let key = mix64(
            self.seed
                ^ mix64(
                    self.tick.wrapping_mul(0x9e37_79b9)
                        ^ (u64::from(self.ids[i]) << 32 | u64::from(self.ids[j])),
                ),
        );
        if unit(key) < cfg.rab_drop {
            return false;
        }
        if cfg.rab_noise > 0.0 {
            let key2 = mix64(key);
            let v1 = 1.0 - unit(key2);
            let v2 = unit(mix64(key2));
            let z = libm::sqrt(-2.0 * libm::log(v1)) * libm::cos(2.0 * PI * v2);
            let noisy = dist2.sqrt() * (1.0 + cfg.rab_noise * z);
            if noisy >= cfg.rab_range {
                return false;
            }
        }
        true
    }

    /// Whether robot k's body cuts the segment from robot i to robot j.
    #[inline]
    fn cuts(&self, i: usize, j: usize, k: usize) -> bool {
        let r = self.cfg.body_radius;
        let (ax, ay) = (self.x[i], self.y[i]);
        let (dx, dy) = (self.x[j] - ax, self.y[j] - ay);
        let (wx, wy) = (self.x[k] - ax, self.y[k] - ay);
        let t = ((wx * dx + wy * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        let (ex, ey) = (wx - t * dx, wy - t * dy);
        ex * ex + ey * ey < r * r
    }

    /// min(n, limit), where n is the number of Stay messages robot i
    /// receives this tick (robots within RAB range, in line of sight, that
    /// broadcast Stay on the previous tick; itself excluded). Stops as soon
    /// as `limit` is reached: the controller asks only for as many as its
    /// random draw needs (usually one).
    ///
    /// Two exact passes. The first looks only at senders closer than
    /// [`NEAR_SENDERS`]: in a packed aggregate those are the immediate
    /// neighbours, which no third robot can hide (it would have to overlap
    /// one of the two), and they usually settle the draw. Only if they do
    /// not is the whole RAB range gathered. A robot can block a sender only
    /// if it is nearer than that sender plus a body radius, so each pass
    /// gathers exactly the robots its line-of-sight tests need.
    pub fn stay_messages(&self, i: usize, limit: u32, near: &mut Near) -> u32 {
        if limit == 0 {
            return 0;
        }
        if self.reference {
            return self.stay_messages_reference(i).min(limit);
        }
        let range = self.cfg.rab_range;
        if range > NEAR_SENDERS {
            let n = if self.separated && self.cfg.line_of_sight {
                self.count_unblockable(i, limit)
            } else {
                self.count_stay(i, limit, NEAR_SENDERS, &mut near.robots)
            };
            if n >= limit {
                return n;
            }
        }
        self.count_stay(i, limit, range, &mut near.robots)
    }

    /// min(n, limit) for the senders closer than the unblockable distance:
    /// no gathering, no sorting, no line-of-sight test, and it stops at the
    /// limit. Exact only while robots are separated ([`View::separated`]).
    fn count_unblockable(&self, i: usize, limit: u32) -> u32 {
        let reach = self.cfg.unblockable;
        let (px, py) = (self.x[i], self.y[i]);
        let mut n = 0;
        self.grid.for_each_near(px, py, reach, |j| {
            let j = j as usize;
            let dx = self.x[j] - px;
            let dy = self.y[j] - py;
            let d2 = dx * dx + dy * dy;
            if j != i
                && d2 < reach * reach
                && self.broadcast[j] == State::Stay
                && self.survives_noise(i, j, d2)
            {
                n += 1;
            }
            n < limit
        });
        n
    }

    /// n by brute force: every robot as a sender, every robot as a blocker.
    pub fn stay_messages_reference(&self, i: usize) -> u32 {
        let range = self.cfg.rab_range;
        let n = self.x.len();
        let mut count = 0;
        for j in (0..n).filter(|&j| j != i && self.broadcast[j] == State::Stay) {
            let (dx, dy) = (self.x[j] - self.x[i], self.y[j] - self.y[i]);
            let d2 = dx * dx + dy * dy;
            if d2 >= range * range || !self.survives_noise(i, j, d2) {
                continue;
            }
            let blocked =
                self.cfg.line_of_sight && (0..n).any(|k| k != i && k != j && self.cuts(i, j, k));
            if !blocked {
                count += 1;
            }
        }
        count
    }

    /// min(n, limit) for the senders closer than `senders` (≤ the RAB range).
    fn count_stay(&self, i: usize, limit: u32, senders: f64, near: &mut Vec<(f64, u32)>) -> u32 {
        let r = self.cfg.body_radius;
        let los = self.cfg.line_of_sight;
        let (px, py) = (self.x[i], self.y[i]);
        let gather = if los { senders + r } else { senders };
        near.clear();
        let mut senders_near = false;
        self.grid.for_each_near(px, py, gather, |j| {
            let dx = self.x[j as usize] - px;
            let dy = self.y[j as usize] - py;
            let d2 = dx * dx + dy * dy;
            if j as usize != i && d2 < gather * gather {
                near.push((d2, j));
                senders_near |= d2 < senders * senders && self.broadcast[j as usize] == State::Stay;
            }
            true
        });
        // Nobody in range broadcasts Stay (a walker far from any
        // aggregate): n = 0 without sorting or line-of-sight tests.
        if !senders_near {
            return 0;
        }
        // Nearest first: the nearest senders are the likeliest in sight, so
        // the count reaches its limit soonest, and a sender's possible
        // blockers (nearer than it plus a body radius) are a prefix of the
        // list. min(n, limit) does not depend on the order: n counts a set.
        if los {
            near.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        }
        let mut n = 0;
        for &(d2, j) in near.iter() {
            if d2 >= senders * senders {
                if los {
                    break; // sorted: every further robot is out of range
                }
                continue;
            }
            let j = j as usize;
            if self.broadcast[j] != State::Stay || !self.survives_noise(i, j, d2) {
                continue;
            }
            if los {
                let horizon = (d2.sqrt() + r).powi(2);
                let blocked = near
                    .iter()
                    .take_while(|&&(dk2, _)| dk2 < horizon)
                    .any(|&(_, k)| k as usize != j && self.cuts(i, j, k as usize));
                if blocked {
                    continue;
                }
            }
            n += 1;
            if n >= limit {
                break;
            }
        }
        n
    }
}

/// Scratch of one thread of control, reused every tick: the robots near a
/// receiver with their squared distances ([`View::stay_messages`]), and the
/// newest change stamps around the cells read this tick.
#[derive(Clone, Debug, Default)]
pub struct Near {
    robots: Vec<(f64, u32)>,
    /// For [`crate::stamps::CountCache::holds`].
    pub around: AroundMemo,
}

impl Near {
    /// Empty scratch.
    pub fn new() -> Near {
        Near::default()
    }
}

/// Sender distance of the first, cheap pass of [`View::stay_messages`], m:
/// beyond the touching distance of two foot-bots (0.17 m) and below the
/// 0.29 m under which no third disc fits between two without overlap.
pub const NEAR_SENDERS: f64 = 0.28;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::scenario::Colour;

    #[test]
    fn a_worlds_stay_counts_of_a_layout_are_the_brute_force_counts() {
        // A packed aggregate of 60 robots around a site, most resting: the
        // line of sight matters, and the grid's cells are crowded.
        let s = crate::Scenario::preset(crate::Experiment::I, 20, 0.0, crate::Profile::Argos2018)
            .unwrap();
        let world = crate::World::new(&s, 3).unwrap();
        let mut rng = crate::rng::Pcg32::for_robot(7, 0);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        while x.len() < 60 {
            let (px, py) = (
                -1.5 + 1.6 * (rng.uniform() - 0.5),
                1.6 * (rng.uniform() - 0.5),
            );
            if x.iter()
                .zip(&y)
                .all(|(a, b): (&f64, &f64)| (a - px).hypot(b - py) > 0.17)
            {
                x.push(px);
                y.push(py);
            }
        }
        let states: Vec<State> = (0..60)
            .map(|i| {
                if i % 5 == 0 {
                    State::RandomWalk
                } else {
                    State::Stay
                }
            })
            .collect();
        let which: Vec<usize> = (0..60).collect();
        let counts = world.stay_counts(&x, &y, &states, &which);
        let hx = vec![1.0; 60];
        let hy = vec![0.0; 60];
        let ids: Vec<u32> = (0..60).collect();
        let mut grid = Grid::new(s.arena.radius, 60);
        grid.rebuild(&x, &y);
        let view = View {
            x: &x,
            y: &y,
            hx: &hx,
            hy: &hy,
            broadcast: &states,
            ids: &ids,
            grid: &grid,
            reference: true,
            stamps: None,
            separated: false,
            ..world.view()
        };
        let brute: Vec<u32> = which
            .iter()
            .map(|&i| view.stay_messages_reference(i))
            .collect();
        assert_eq!(counts, brute);
        assert!(brute.iter().any(|&n| n >= 8), "a crowded layout: {brute:?}");
    }

    struct Fixture {
        cfg: SensorConfig,
        x: Vec<f64>,
        y: Vec<f64>,
        hx: Vec<f64>,
        hy: Vec<f64>,
        states: Vec<State>,
        ids: Vec<u32>,
        grid: Grid,
        sites: Vec<Site>,
        kinds: Vec<Kind>,
    }

    impl Fixture {
        fn new(robots: &[(f64, f64, f64)], states: Vec<State>) -> Fixture {
            let params = Params::paper();
            let x: Vec<f64> = robots.iter().map(|r| r.0).collect();
            let y: Vec<f64> = robots.iter().map(|r| r.1).collect();
            let mut grid = Grid::new(4.0, robots.len());
            grid.rebuild(&x, &y);
            Fixture {
                cfg: SensorConfig::new(&params),
                hx: robots.iter().map(|r| r.2.cos()).collect(),
                hy: robots.iter().map(|r| r.2.sin()).collect(),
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
            }
        }

        fn view(&self) -> View<'_> {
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
                ids: &self.ids,
                grid: &self.grid,
                seed: 1,
                tick: 0,
                reference: false,
                stamps: None,
                separated: crate::physics::max_overlap(&self.x, &self.y, self.cfg.body_radius)
                    < crate::physics::OVERLAP_TOLERANCE,
            }
        }
    }

    #[test]
    fn proximity_formula_matches_argos() {
        assert_eq!(proximity_reading(None), 0.0);
        assert_eq!(proximity_reading(Some(0.0)), 1.0);
        assert_eq!(proximity_reading(Some(0.005)), 1.0);
        // Continuous at the knee.
        assert!((proximity_reading(Some(0.009_889_556)) - 1.0).abs() < 1e-6);
        let d = 0.05;
        assert!((proximity_reading(Some(d)) - 0.010_052_7 / (d + 0.000_163_144)).abs() < 1e-15);
        assert!((proximity_reading(Some(0.1)) - 0.1003).abs() < 1e-3);
        // The obstacle threshold 0.5 is reached at about 2 cm.
        let reach = obstacle_distance(0.5, 0.1).unwrap();
        assert!((reach - 0.019_942_3).abs() < 1e-6);
        assert!((proximity_reading(Some(reach)) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn proximity_rays_see_robots_and_walls() {
        let r = 0.085036758;
        // Robot 1 straight ahead of robot 0 with a 3 cm gap between bodies.
        let f = Fixture::new(
            &[(0.0, 0.0, 0.0), (2.0 * r + 0.03, 0.0, 0.0)],
            vec![State::RandomWalk; 2],
        );
        let v = f.view();
        let p = v.proximity(0);
        // Rays 0 and 23 (±7.5°) hit slightly beyond 3 cm.
        assert!(p[0] > 0.25 && p[0] < 0.33, "{p:?}");
        assert!((p[0] - p[23]).abs() < 1e-12);
        // Rays pointing backwards see nothing.
        assert_eq!(p[12], 0.0);
        assert!(!v.obstacle(0), "3 cm is beyond the 2 cm obstacle reach");
        // Robot 1 sees robot 0 behind it, not in front.
        assert!(v.proximity(1)[12] > 0.25);
        assert!(!v.obstacle(1));

        let f = Fixture::new(
            &[(0.0, 0.0, 0.0), (2.0 * r + 0.015, 0.0, 0.0)],
            vec![State::RandomWalk; 2],
        );
        assert!(f.view().obstacle(0));
        // Facing away from the neighbour: no obstacle.
        let f = Fixture::new(
            &[(0.0, 0.0, PI), (2.0 * r + 0.015, 0.0, 0.0)],
            vec![State::RandomWalk; 2],
        );
        assert!(!f.view().obstacle(0));

        // The wall 1.5 cm ahead is an obstacle; 5 cm ahead is seen but is not.
        let f = Fixture::new(&[(4.0 - r - 0.015, 0.0, 0.0)], vec![State::RandomWalk]);
        assert!(f.view().obstacle(0));
        let f = Fixture::new(&[(4.0 - r - 0.05, 0.0, 0.0)], vec![State::RandomWalk]);
        let v = f.view();
        assert!(!v.obstacle(0));
        assert!(v.proximity(0)[0] > 0.15);
    }

    #[test]
    fn ground_sensors_on_grey_black_white_and_border() {
        let f = Fixture::new(
            &[
                (0.0, 0.0, 0.0),
                (-1.5, 0.0, 0.3),
                (1.5, 0.2, 1.0),
                (-1.5 + 0.9, 0.0, 0.0),
            ],
            vec![State::RandomWalk; 4],
        );
        let v = f.view();
        assert_eq!(v.ground_readings(0), [GREY_READING; 4]);
        assert_eq!(
            v.ground(0),
            Ground {
                site: None,
                any_grey: true
            }
        );
        assert_eq!(v.ground_readings(1), [0.0; 4]);
        assert_eq!(
            v.ground(1),
            Ground {
                site: Some(0),
                any_grey: false
            }
        );
        assert_eq!(v.ground_readings(2), [1.0; 4]);
        assert_eq!(v.kind(v.ground(2).site.unwrap()), Colour::White.id());
        // On the border facing out: the front sensors are on grey, the back
        // ones on black. The paper's rule does not perceive the site; the
        // authors' "any sensor" rule does.
        assert_eq!(v.ground_readings(3), [GREY_READING, 0.0, 0.0, GREY_READING]);
        assert_eq!(
            v.ground(3),
            Ground {
                site: None,
                any_grey: true
            }
        );
        let mut any = f.cfg.clone();
        any.perception = Perception::AnySensor;
        let v = View {
            cfg: &any,
            ..f.view()
        };
        assert_eq!(
            v.ground(3),
            Ground {
                site: Some(0),
                any_grey: true
            }
        );
    }

    #[test]
    fn line_of_sight_is_blocked_by_a_robot_between_but_not_beside() {
        use State::*;
        // 0 listens; 1 is in Stay 0.8 m away; 2 sits between them.
        let f = Fixture::new(
            &[(0.0, 0.0, 0.0), (0.8, 0.0, 0.0), (0.4, 0.0, 0.0)],
            vec![RandomWalk, Stay, RandomWalk],
        );
        assert_eq!(f.view().stay_messages(0, 12, &mut Near::new()), 0);
        // The same robot 0.2 m beside the line does not block.
        let f = Fixture::new(
            &[(0.0, 0.0, 0.0), (0.8, 0.0, 0.0), (0.4, 0.2, 0.0)],
            vec![RandomWalk, Stay, RandomWalk],
        );
        assert_eq!(f.view().stay_messages(0, 12, &mut Near::new()), 1);
        // Grazing: 0.08 m beside the line, within a body radius, blocks.
        let f = Fixture::new(
            &[(0.0, 0.0, 0.0), (0.8, 0.0, 0.0), (0.4, 0.08, 0.0)],
            vec![RandomWalk, Stay, RandomWalk],
        );
        assert_eq!(f.view().stay_messages(0, 12, &mut Near::new()), 0);
    }

    #[test]
    fn stay_messages_respect_range_state_and_limit() {
        use State::*;
        let f = Fixture::new(
            &[
                (0.0, 0.0, 0.0),
                (0.0, 0.5, 0.0),
                (0.0, -0.5, 0.0),
                (0.5, 0.0, 0.0),
                (-0.5, 0.0, 0.0),
                (1.2, 0.0, 0.0),
            ],
            vec![Stay, Stay, Stay, Leave, Stay, Stay],
        );
        let v = f.view();
        // 1, 2 and 4 are in Stay and in range; 3 is leaving; 5 is too far;
        // 0 itself is excluded.
        assert_eq!(v.stay_messages(0, 12, &mut Near::new()), 3);
        assert_eq!(v.stay_messages(0, 2, &mut Near::new()), 2);
        assert_eq!(v.stay_messages(0, 0, &mut Near::new()), 0);
    }

    #[test]
    fn no_third_foot_bot_can_hide_a_sender_closer_than_the_unblockable_distance() {
        let r = 0.085;
        let d = unblockable_distance(r);
        assert!(d > NEAR_SENDERS && d < 2.0 * 3f64.sqrt() * r, "{d}");
        // The farthest point from both ends within r of the segment: a disc
        // there is just under the contact distance from each end.
        let from_end = ((d / 2.0).powi(2) + r * r).sqrt();
        assert!(from_end < 2.0 * r - crate::physics::OVERLAP_TOLERANCE);
    }

    #[test]
    fn the_unblockable_pass_counts_exactly_in_packed_crowds() {
        use crate::rng::Pcg32;
        let mut rng = Pcg32::new(11, 3);
        for trial in 0..200 {
            // A dense random packing without overlaps, in a 1.2 m square.
            let mut robots: Vec<(f64, f64, f64)> = Vec::new();
            for _ in 0..2000 {
                let (x, y) = (1.2 * rng.uniform() - 0.6, 1.2 * rng.uniform() - 0.6);
                if robots.iter().all(|&(a, b, _)| (a - x).hypot(b - y) >= 0.17) {
                    robots.push((x, y, 0.0));
                }
            }
            let states = robots
                .iter()
                .map(|_| {
                    if rng.uniform() < 0.6 {
                        State::Stay
                    } else {
                        State::RandomWalk
                    }
                })
                .collect();
            let f = Fixture::new(&robots, states);
            let v = f.view();
            assert!(v.separated, "trial {trial}");
            let mut near = Near::new();
            for i in 0..robots.len() {
                let n = v.stay_messages_reference(i);
                for limit in [1, 2, 3, 12] {
                    assert_eq!(
                        v.stay_messages(i, limit, &mut near),
                        n.min(limit),
                        "trial {trial}, robot {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn overlapping_robots_get_the_line_of_sight_test_for_near_senders_too() {
        use State::*;
        // 2 overlaps both 0 and 1, 0.27 m apart, and hides 1 from 0.
        let f = Fixture::new(
            &[(0.0, 0.0, 0.0), (0.27, 0.0, 0.0), (0.135, 0.0, 0.0)],
            vec![RandomWalk, Stay, RandomWalk],
        );
        assert!(!f.view().separated);
        assert_eq!(f.view().stay_messages(0, 1, &mut Near::new()), 0);
        assert_eq!(f.view().stay_messages_reference(0), 0);
    }

    #[test]
    fn packet_drop_one_silences_everyone() {
        use State::*;
        let mut f = Fixture::new(&[(0.0, 0.0, 0.0), (0.3, 0.0, 0.0)], vec![Stay, Stay]);
        f.cfg.rab_drop = 1.0;
        assert_eq!(f.view().stay_messages(0, 12, &mut Near::new()), 0);
        f.cfg.rab_drop = 0.0;
        f.cfg.rab_noise = 0.2;
        // With noise the count is random but bounded and reproducible.
        let a = f.view().stay_messages(0, 12, &mut Near::new());
        assert_eq!(a, f.view().stay_messages(0, 12, &mut Near::new()));
        assert!(a <= 1);
    }
}
