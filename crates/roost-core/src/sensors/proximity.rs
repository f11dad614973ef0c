//! The proximity ring: 24 infrared rays around the body, ARGoS's reading
//! formula, and the obstacle test the controller uses (a front ray above
//! the threshold), with whether another robot may touch this one by the
//! end of the tick. Fast: one pass over the grid cells around the robot,
//! rays cast only against robots in front within reach. Twin: every front
//! ray against the wall and every robot.

use super::{Near, View};
#[cfg(test)]
use crate::fastpath::Counters;
use crate::fastpath::FastPath;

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

/// What one neighbourhood scan of a robot found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scan {
    /// A front ray reads above the obstacle threshold.
    pub obstacle: bool,
    /// Another robot is within two body radii plus two steps: after this
    /// tick's motion the two could touch.
    pub crowded: bool,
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
    /// `reach`, against the wall and other robots: those the grid finds
    /// near with [`FastPath::ScanGrid`], else every robot.
    fn ray_hit(&self, i: usize, k: usize, reach: f64) -> Option<f64> {
        let (ox, oy, ux, uy) = self.ray(i, k);
        let r = self.cfg.body_radius;
        let mut best = ray_wall(ox, oy, ux, uy, self.arena_radius);
        let mut cast = |j: usize| {
            if j != i {
                if let Some(t) = ray_disc(ox, oy, ux, uy, self.x[j], self.y[j], r) {
                    best = best.min(t);
                }
            }
        };
        if self.fast(FastPath::ScanGrid) {
            let (px, py) = (self.x[i], self.y[i]);
            self.grid.for_each_near(px, py, 2.0 * r + reach, |j| {
                cast(j as usize);
                true
            });
        } else {
            (0..self.x.len()).for_each(cast);
        }
        (best <= reach).then_some(best)
    }

    /// All 24 proximity readings of robot i (ARGoS's formula).
    pub fn proximity(&self, i: usize) -> [f64; PROXIMITY_RAYS] {
        self.proximity_with(i, &mut Vec::new())
    }

    /// [`View::proximity`] with a scratch list for the robots within
    /// reach, gathered once for all 24 rays (each ray's query is the same
    /// disc around the robot): the same readings, bit for bit.
    pub fn proximity_with(&self, i: usize, around: &mut Vec<u32>) -> [f64; PROXIMITY_RAYS] {
        let range = self.cfg.proximity_range;
        if !self.fast(FastPath::ScanGrid) {
            return std::array::from_fn(|k| proximity_reading(self.ray_hit(i, k, range)));
        }
        let r = self.cfg.body_radius;
        around.clear();
        self.grid
            .for_each_near(self.x[i], self.y[i], 2.0 * r + range, |j| {
                if j as usize != i {
                    around.push(j);
                }
                true
            });
        std::array::from_fn(|k| {
            let (ox, oy, ux, uy) = self.ray(i, k);
            let mut best = ray_wall(ox, oy, ux, uy, self.arena_radius);
            for &j in around.iter() {
                let j = j as usize;
                if let Some(t) = ray_disc(ox, oy, ux, uy, self.x[j], self.y[j], r) {
                    best = best.min(t);
                }
            }
            proximity_reading((best <= range).then_some(best))
        })
    }

    /// One pass over robot i's neighbourhood: the obstacle test (a
    /// front-half ray reading above the threshold; exact, since only
    /// objects within the obstacle reach can produce one), and whether any
    /// robot is close enough to touch it by the end of the tick.
    #[inline]
    pub fn scan(&self, i: usize, near: &mut Near) -> Scan {
        let mut unkept = f64::NEG_INFINITY;
        self.scan_kept(i, near, &mut unkept)
    }

    /// [`View::scan`] for a robot that keeps `clear`: the world's
    /// [`View::travel`] up to which its last scan is known to hold. Below
    /// it, no other robot can have come within the scan's reach, nor the
    /// robot near the wall, so the scan finds nothing
    /// ([`FastPath::ScanCoast`]). A scan that finds nothing sets `clear`
    /// from the room it found: half the gap between the scan's reach and
    /// the nearest robot (both may have moved), and the gap to where the
    /// wall comes near.
    #[inline]
    pub fn scan_kept(&self, i: usize, near: &mut Near, clear: &mut f64) -> Scan {
        let coast = self.fast(FastPath::ScanCoast);
        if coast && self.travel < *clear {
            near.counters.hit(FastPath::ScanCoast);
            return Scan {
                obstacle: false,
                crowded: false,
            };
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
        let mut nearest2 = f64::INFINITY;
        let mut visit = |j: u32| {
            if j as usize == i {
                return;
            }
            let dx = self.x[j as usize] - px;
            let dy = self.y[j as usize] - py;
            let d2 = dx * dx + dy * dy;
            nearest2 = nearest2.min(d2);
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
        let counters = &mut near.counters;
        // Every robot not visited is at least this far away.
        let unvisited = if !self.fast(FastPath::ScanGrid) {
            (0..self.x.len() as u32).for_each(&mut visit);
            f64::INFINITY
        } else if scan_reach <= self.grid.cell_size() {
            counters.hit(FastPath::ScanGrid);
            self.grid.for_each_around(i, &mut visit);
            // Beyond the 3 × 3 cells: more than a cell side away.
            self.grid.cell_size()
        } else {
            counters.hit(FastPath::ScanGrid);
            self.grid.for_each_near(px, py, scan_reach, |j| {
                visit(j);
                true
            });
            0.0
        };
        // The distance from the centre within which the wall is not near.
        let inner = reach.map_or(f64::INFINITY, |reach| {
            (self.arena_radius - r - reach).max(0.0)
        });
        if coast && !crowded && n_front == 0 && !overflow {
            // Nothing within the scan's reach: how long that lasts. Robots
            // approach each other at most twice as fast as the travel
            // grows, the wall once; the margin is far above rounding.
            const MARGIN: f64 = 1e-7;
            let robots = 0.5 * (nearest2.sqrt().min(unvisited) - scan_reach);
            let wall = inner - (px * px + py * py).sqrt();
            let room = robots.min(wall).min(crate::world::MOST_ROOM) - MARGIN;
            if room > 0.0 {
                *clear = self.travel + room;
            }
        }
        let Some(reach) = reach else {
            return Scan {
                obstacle: false,
                crowded,
            };
        };
        let wall_near = px * px + py * py > inner * inner;
        if !wall_near && n_front == 0 && self.fast(FastPath::ScanClear) {
            counters.hit(FastPath::ScanClear);
            return Scan {
                obstacle: false,
                crowded,
            };
        }
        let obstacle = if overflow || !self.fast(FastPath::ScanFront) {
            self.cfg
                .front_rays
                .iter()
                .any(|&k| self.ray_hit(i, k, reach).is_some_and(|d| d < reach))
        } else {
            counters.hit(FastPath::ScanFront);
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

    /// The obstacle test alone (tests).
    #[cfg(test)]
    pub fn obstacle(&self, i: usize) -> bool {
        self.scan(i, &mut Near::new()).obstacle
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fastpath::{FastPaths, ALL_PATHS};
    use crate::rng::Pcg32;
    use crate::sensors::fixture::Fixture;
    use crate::state::State;
    use std::f64::consts::PI;

    /// n robots uniform in the disc of radius `spread`, random headings.
    fn crowd(rng: &mut Pcg32, n: usize, spread: f64) -> Vec<(f64, f64, f64)> {
        (0..n)
            .map(|_| {
                let (a, d) = (2.0 * PI * rng.uniform(), spread * rng.uniform().sqrt());
                (d * a.cos(), d * a.sin(), 2.0 * PI * rng.uniform())
            })
            .collect()
    }

    /// The twin: the scan with no fast path gives the obstacle test of
    /// every combination of the scan's paths, on random crowds (sparse and
    /// packed, some overlapping, near the wall), and each path is taken.
    #[test]
    fn the_fast_scan_is_its_brute_force_twin() {
        let scan_paths = [FastPath::ScanGrid, FastPath::ScanFront, FastPath::ScanClear];
        let mut rng = Pcg32::new(5, 9);
        let mut taken = Counters::default();
        for trial in 0..60 {
            let spread = if trial % 3 == 0 { 0.8 } else { 3.5 };
            let n = 20 + (trial * 7) % 80;
            let robots = crowd(&mut rng, n, spread);
            let f = Fixture::new(&robots, vec![State::RandomWalk; n]);
            let plain = View {
                paths: FastPaths::NONE,
                ..f.view()
            };
            for mask in 0..8u32 {
                let paths = scan_paths
                    .iter()
                    .enumerate()
                    .fold(FastPaths::NONE, |p, (b, &path)| {
                        p.with(path, mask & (1 << b) != 0)
                    });
                let v = View { paths, ..f.view() };
                let mut near = Near::new();
                for i in 0..n {
                    let (a, b) = (v.scan(i, &mut near), plain.scan(i, &mut Near::new()));
                    assert_eq!(
                        a.obstacle, b.obstacle,
                        "trial {trial}, paths {mask:b}, robot {i}"
                    );
                    // Crowding may only be reported where it can happen.
                    assert!(a.crowded || !b.crowded, "trial {trial}, robot {i}");
                    // The 24 readings, gathered once or ray by ray.
                    assert_eq!(
                        v.proximity_with(i, &mut Vec::new()).map(f64::to_bits),
                        plain.proximity(i).map(f64::to_bits),
                        "trial {trial}, paths {mask:b}, robot {i}"
                    );
                }
                taken.absorb(&near.counters);
            }
        }
        for p in scan_paths {
            assert!(
                taken.get(p) > 100,
                "{} taken {} times",
                p.name(),
                taken.get(p)
            );
        }
        let _ = ALL_PATHS;
    }

    /// The room a clear scan keeps is safe against the worst motion it
    /// allows: every other robot driving straight at the robot by the
    /// room while it drives at the nearest by as much, or it driving
    /// straight at the wall by the room. The plain scan then still finds
    /// nothing. Most clear scans keep some room, and a robot with a
    /// neighbour within reach keeps none.
    #[test]
    fn a_kept_clear_scan_survives_the_worst_motion_it_allows() {
        let mut rng = Pcg32::new(11, 3);
        let (mut kept, mut clear_scans) = (0, 0);
        for trial in 0..200 {
            let n = 2 + trial % 30;
            let spread = 3.9 * rng.uniform().sqrt();
            let robots = crowd(&mut rng, n, spread);
            let f = Fixture::new(&robots, vec![State::RandomWalk; n]);
            let v = f.view();
            let plain = View {
                paths: FastPaths::NONE,
                ..f.view()
            };
            for i in 0..n {
                let mut clear = f64::NEG_INFINITY;
                let scan = v.scan_kept(i, &mut Near::new(), &mut clear);
                assert_eq!(scan, plain.scan(i, &mut Near::new()));
                if scan.obstacle || scan.crowded {
                    assert_eq!(clear, f64::NEG_INFINITY, "trial {trial}, robot {i}");
                    continue;
                }
                clear_scans += 1;
                let room = clear - v.travel;
                if room <= 0.0 {
                    continue;
                }
                kept += 1;
                let (px, py, _) = robots[i];
                let toward = |(x, y, h): (f64, f64, f64), (tx, ty): (f64, f64), d: f64| {
                    let len = (tx - x).hypot(ty - y).max(1e-12);
                    (x + d * (tx - x) / len, y + d * (ty - y) / len, h)
                };
                let nearest = (0..n)
                    .filter(|&j| j != i)
                    .min_by(|&a, &b| {
                        let da = (robots[a].0 - px).hypot(robots[a].1 - py);
                        let db = (robots[b].0 - px).hypot(robots[b].1 - py);
                        da.total_cmp(&db)
                    })
                    .map(|j| (robots[j].0, robots[j].1));
                let mut closing = robots.clone();
                for (j, pose) in closing.iter_mut().enumerate() {
                    *pose = if j == i {
                        nearest.map_or(*pose, |to| toward(*pose, to, room))
                    } else {
                        toward(*pose, (px, py), room)
                    };
                }
                let out = (px * 2.0, py * 2.0);
                let mut outward = robots.clone();
                outward[i] = toward(robots[i], out, room);
                for moved in [closing, outward] {
                    let g = Fixture::new(&moved, vec![State::RandomWalk; n]);
                    let plain = View {
                        paths: FastPaths::NONE,
                        ..g.view()
                    };
                    let after = plain.scan(i, &mut Near::new());
                    assert!(
                        !after.obstacle && !after.crowded,
                        "trial {trial}, robot {i}: room {room} was too much"
                    );
                }
            }
        }
        assert!(
            kept > clear_scans / 2,
            "room kept in {kept} of {clear_scans} clear scans"
        );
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
}
