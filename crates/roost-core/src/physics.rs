//! Physics: rigid-disc contacts with the other robots and the circular
//! wall (the wheels, which move robots, are [`crate::wheels`]). Only
//! robots that moved can create an overlap, so contact
//! resolution starts from them; contacts push both discs apart along their
//! normal by half the overlap each — no bounce, sliding allowed, and a
//! standing robot can be pushed.

use crate::poses::Poses;
use crate::spatial::Grid;

/// Largest overlap left after contact resolution, m (docs/MODEL.md §4 asks ≤ 1 mm).
pub const OVERLAP_TOLERANCE: f64 = 1e-4;

/// Most Gauss–Seidel sweeps per tick. Crowds converge in a few; the cap
/// only guards pathological input, and hitting it is counted
/// ([`Contacts::cap_hits`]).
pub const MAX_CONTACT_SWEEPS: usize = 256;

/// Keeps a centre within `limit` of the arena centre (the wall's inner face
/// minus a body radius), sliding along the wall.
#[inline]
pub fn clamp_to_wall(x: &mut f64, y: &mut f64, limit: f64) {
    let d2 = *x * *x + *y * *y;
    if d2 > limit * limit {
        let k = limit / d2.sqrt();
        *x *= k;
        *y *= k;
    }
}

/// Contact resolution for one world: the bodies' radius, the wall limit,
/// and scratch buffers allocated once.
#[derive(Clone, Debug, Default)]
pub struct Contacts {
    radius: f64,
    wall_limit: f64,
    active: Vec<u32>,
    next_active: Vec<u32>,
    touched: Vec<bool>,
    found: Vec<u32>,
    pushed: Vec<u32>,
    /// Where each robot the resolution moved stood before it (first push).
    start: Vec<(u32, f64, f64)>,
    /// Per robot: in `start`.
    started: Vec<bool>,
    /// How far the last resolution moved any robot, m.
    push_reach: f64,
    cap_hits: u64,
}

impl Contacts {
    /// For `robots` discs of `radius` inside the wall limit `wall_limit`
    /// (the wall's inner radius minus a body radius).
    pub fn new(robots: usize, radius: f64, wall_limit: f64) -> Contacts {
        Contacts {
            radius,
            wall_limit,
            touched: vec![false; robots],
            started: vec![false; robots],
            ..Contacts::default()
        }
    }

    /// How many resolutions stopped at [`MAX_CONTACT_SWEEPS`] with overlaps
    /// left (never, in any run measured; a non-zero count means overlaps
    /// beyond the tolerance may remain).
    pub fn cap_hits(&self) -> u64 {
        self.cap_hits
    }

    /// The robots the last resolution pushed (possibly with repeats).
    pub fn pushed(&self) -> &[u32] {
        &self.pushed
    }

    /// How far the last resolution moved any robot, m (0 when it moved
    /// none): with the wheels' step, a bound on how far a robot moved in
    /// the tick, which [`crate::sensors::View::scan_kept`] relies on.
    pub fn push_reach(&self) -> f64 {
        self.push_reach
    }

    /// Bytes held (for memory reports).
    pub fn heap_bytes(&self) -> usize {
        self.touched.len()
            + self.started.len()
            + 20 * self.start.capacity()
            + 4 * (self.active.capacity()
                + self.next_active.capacity()
                + self.found.capacity()
                + self.pushed.capacity())
    }

    /// Separates overlapping discs, starting from the robots in `moved`.
    /// Returns the number of sweeps made; [`Contacts::pushed`] lists the
    /// robots it moved.
    ///
    /// Projected Gauss–Seidel: robots are visited in identity order (`ids`),
    /// and each robot's overlapping neighbours in identity order, each overlap removed at
    /// once (both discs move half of it along the normal, then the wall
    /// clamp). That is what ARGoS's dynamics2d does between foot-bots: both
    /// hold their commanded velocity with the same maximum force, so a robot
    /// driving into a standing one pushes it at half its speed (measured, see
    /// `tests/simulation.rs`). Chains of contacts converge in a few sweeps, where a Jacobi
    /// scheme needs as many sweeps as the chain is long. Every order involved
    /// is an identity order, so the result is fixed by the state alone, not by
    /// the grid's internal order or the storage layout. Without a grid every robot is considered (the
    /// reference stepping). `grid` may be stale by the motion of this tick;
    /// `slack` bounds how far any robot has moved since it was binned, so that
    /// a query with reach 2 r + slack still finds every disc that can touch.
    pub fn resolve(
        &mut self,
        moved: &[u32],
        poses: &mut Poses,
        ids: &[u32],
        grid: Option<&Grid>,
        slack: f64,
    ) -> usize {
        let Contacts {
            radius,
            wall_limit,
            active,
            next_active,
            touched,
            found,
            pushed,
            start,
            started,
            push_reach,
            cap_hits,
        } = self;
        let (radius, wall_limit) = (*radius, *wall_limit);
        let (x, y) = (&mut poses.x, &mut poses.y);
        pushed.clear();
        active.clear();
        active.extend_from_slice(moved);
        active.sort_unstable_by_key(|&i| ids[i as usize]);
        let min_dist = 2.0 * radius;
        // Overlaps below this are left: far below the 1 mm tolerance, and
        // chasing them would only cost sweeps.
        let settle = min_dist - 0.1 * OVERLAP_TOLERANCE;
        let reach = min_dist + slack;
        let mut sweeps = 0;
        while !active.is_empty() && sweeps < MAX_CONTACT_SWEEPS {
            sweeps += 1;
            next_active.clear();
            for &i in active.iter() {
                let i = i as usize;
                found.clear();
                let (px, py) = (x[i], y[i]);
                let mut consider = |j: u32| {
                    let dx = x[j as usize] - px;
                    let dy = y[j as usize] - py;
                    if j as usize != i && dx * dx + dy * dy < settle * settle {
                        found.push(j);
                    }
                    true
                };
                match grid {
                    Some(grid) => grid.for_each_near(px, py, reach, consider),
                    None => (0..x.len() as u32).for_each(|j| {
                        consider(j);
                    }),
                }
                if found.is_empty() {
                    continue;
                }
                found.sort_unstable_by_key(|&j| ids[j as usize]);
                for &j in found.iter() {
                    let j = j as usize;
                    let dx = x[j] - x[i];
                    let dy = y[j] - y[i];
                    let d2 = dx * dx + dy * dy;
                    if d2 >= settle * settle {
                        continue;
                    }
                    let d = d2.sqrt();
                    let (nx, ny) = if d > 1e-12 {
                        (dx / d, dy / d)
                    } else {
                        // Coincident centres: separate along x.
                        (1.0, 0.0)
                    };
                    for k in [i, j] {
                        if !started[k] {
                            started[k] = true;
                            start.push((k as u32, x[k], y[k]));
                        }
                    }
                    let half = 0.5 * (min_dist - d);
                    x[i] -= half * nx;
                    y[i] -= half * ny;
                    x[j] += half * nx;
                    y[j] += half * ny;
                    for k in [i, j] {
                        clamp_to_wall(&mut x[k], &mut y[k], wall_limit);
                        if !touched[k] {
                            touched[k] = true;
                            next_active.push(k as u32);
                        }
                    }
                }
            }
            for &k in next_active.iter() {
                touched[k as usize] = false;
            }
            pushed.extend_from_slice(next_active);
            next_active.sort_unstable_by_key(|&i| ids[i as usize]);
            std::mem::swap(active, next_active);
        }
        if !active.is_empty() {
            *cap_hits += 1;
        }
        *push_reach = 0.0;
        for &(k, sx, sy) in start.iter() {
            let k = k as usize;
            started[k] = false;
            *push_reach = push_reach.max((x[k] - sx).hypot(y[k] - sy));
        }
        start.clear();
        sweeps
    }
}

/// The largest overlap between any two robots (brute force; for tests and
/// invariant checks).
pub fn max_overlap(x: &[f64], y: &[f64], radius: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let d = (x[i] - x[j]).hypot(y[i] - y[j]);
            worst = worst.max(2.0 * radius - d);
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlapping_discs_are_separated_without_bounce() {
        let r = 0.085;
        let mut poses = Poses {
            x: vec![0.0, 0.16, 0.5],
            y: vec![0.0, 0.0, 0.0],
            hx: vec![1.0; 3],
            hy: vec![0.0; 3],
        };
        let mut grid = Grid::new(4.0, 3);
        grid.rebuild(&poses.x, &poses.y);
        let mut contacts = Contacts::new(3, r, 4.0 - r);
        contacts.resolve(&[0], &mut poses, &[0, 1, 2], Some(&grid), 0.05);
        let (x, y) = (&poses.x, &poses.y);
        let d = (x[1] - x[0]).hypot(y[1] - y[0]);
        assert!((d - 2.0 * r).abs() < 1e-12, "{d}");
        // Each moved half of the overlap, symmetric about the midpoint.
        assert!((x[0] + x[1] - 0.16).abs() < 1e-12);
        assert_eq!(x[2], 0.5);
    }

    #[test]
    fn a_crowd_resolves_within_tolerance_and_inside_the_wall() {
        let r = 0.085;
        // A row of robots squeezed against the wall.
        let n = 12;
        let mut poses = Poses {
            x: (0..n).map(|k| 1.0 - 0.15 * k as f64).collect(),
            y: vec![0.0; n],
            hx: vec![1.0; n],
            hy: vec![0.0; n],
        };
        let mut grid = Grid::new(1.0 + r, n);
        grid.rebuild(&poses.x, &poses.y);
        let moved: Vec<u32> = (0..n as u32).collect();
        let mut contacts = Contacts::new(n, r, 1.0);
        let sweeps = contacts.resolve(&moved, &mut poses, &moved, Some(&grid), 0.5);
        // This squeeze settles within the tolerance only after the cap: it
        // is reported.
        assert_eq!(contacts.cap_hits(), u64::from(sweeps == MAX_CONTACT_SWEEPS));
        let (x, y) = (&poses.x, &poses.y);
        assert!(
            max_overlap(x, y, r) < 1e-3,
            "{} after {sweeps} sweeps: {x:?}",
            max_overlap(x, y, r)
        );
        assert!(x.iter().zip(y).all(|(a, b)| a.hypot(*b) <= 1.0 + 1e-12));
    }

    /// The push reach is the farthest any robot was moved, however many
    /// times it was pushed (the kept scans rely on it), and a resolution
    /// that moves nobody reports 0.
    #[test]
    fn the_push_reach_is_the_farthest_any_robot_was_moved() {
        let r = 0.085;
        let mut rng = crate::rng::Pcg32::new(4, 4);
        for trial in 0..50 {
            let n = 40;
            let mut poses = Poses {
                x: (0..n).map(|_| 1.2 * rng.uniform() - 0.6).collect(),
                y: (0..n).map(|_| 1.2 * rng.uniform() - 0.6).collect(),
                hx: vec![1.0; n],
                hy: vec![0.0; n],
            };
            let before = poses.clone();
            let mut grid = Grid::new(1.0 + r, n);
            grid.rebuild(&poses.x, &poses.y);
            let moved: Vec<u32> = (0..n as u32).collect();
            let mut contacts = Contacts::new(n, r, 1.0);
            contacts.resolve(&moved, &mut poses, &moved, Some(&grid), 0.5);
            let farthest = (0..n)
                .map(|k| (poses.x[k] - before.x[k]).hypot(poses.y[k] - before.y[k]))
                .fold(0.0, f64::max);
            assert_eq!(contacts.push_reach(), farthest, "trial {trial}");
            assert!(farthest > 0.0);
            // Separated now: a second resolution moves nobody.
            contacts.resolve(&moved, &mut poses, &moved, Some(&grid), 0.5);
            assert_eq!(contacts.push_reach(), 0.0, "trial {trial}");
        }
    }
}
