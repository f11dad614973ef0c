//! The metrics of a moving group (docs/MODEL.md §10.4), sampled every K
//! ticks in a scenario with lights, whatever its controller:
//!
//! - the distance from the swarm's centroid to each light, and the first
//!   sampled tick at which it falls within a light's `reach` (the light
//!   reached first, if any);
//! - polarisation, the order parameter |Σ hᵢ| / N of the unit headings
//!   (1: all aligned; about 1/√N for random headings);
//! - cohesion, the mean distance to the centroid, m;
//! - the groups: the connected components of the graph whose edges join
//!   robots that see each other's beacon (the camera's square of half
//!   side `range`), their number and the share of the swarm in the
//!   largest.

use serde::{Deserialize, Serialize};

use crate::scenario::{Light, Scenario};

/// The group metrics of one snapshot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Distance from the centroid to each light, m.
    pub light_distance: Vec<f64>,
    /// |Σ hᵢ| / N.
    pub polarisation: f64,
    /// Mean distance to the centroid, m.
    pub cohesion: f64,
    /// Connected components at camera range.
    pub groups: u32,
    /// The share of the swarm in the largest component.
    pub largest_group: f64,
    /// The centroid, m.
    pub centroid: (f64, f64),
}

/// The flocking metrics of a run: the sampled time course, the last
/// sample, and the first light reached.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlockResult {
    /// The ticks sampled.
    pub ticks: Vec<u64>,
    /// The metrics at each sampled tick.
    pub samples: Vec<Snapshot>,
    /// The light whose reach the centroid entered first (index into the
    /// arena's lights), if any.
    pub reached: Option<u32>,
    /// The first sampled tick at which it did.
    pub reach_tick: Option<u64>,
    /// The centroid at the start, m.
    pub start: (f64, f64),
}

impl FlockResult {
    /// An empty record of a swarm whose centroid starts at `start`.
    pub fn new(start: (f64, f64)) -> FlockResult {
        FlockResult {
            ticks: Vec::new(),
            samples: Vec::new(),
            reached: None,
            reach_tick: None,
            start,
        }
    }

    /// The direction the centroid moved in from the start to the last
    /// sample, degrees counter-clockwise from +x, in (−180, 180].
    pub fn bearing(&self) -> Option<f64> {
        let (x, y) = self.last()?.centroid;
        let (dx, dy) = (x - self.start.0, y - self.start.1);
        (dx != 0.0 || dy != 0.0).then(|| libm::atan2(dy, dx).to_degrees())
    }

    /// The last sample.
    pub fn last(&self) -> Option<&Snapshot> {
        self.samples.last()
    }

    /// Records the snapshot at `tick`, and the first light reached.
    pub fn push(&mut self, tick: u64, snapshot: Snapshot, lights: &[Light]) {
        if self.reached.is_none() {
            let within =
                (snapshot.light_distance.iter().zip(lights)).position(|(&d, l)| d <= l.reach);
            if let Some(l) = within {
                self.reached = Some(l as u32);
                self.reach_tick = Some(tick);
            }
        }
        self.ticks.push(tick);
        self.samples.push(snapshot);
    }
}

/// The range at which robots see each other for the groups: the camera's
/// ground half range for the scenario's controller (its
/// `camera_aperture`, 80° by default, ARGoS's flocking value).
pub fn group_range(scenario: &Scenario) -> f64 {
    let aperture = match scenario.controller.get("camera_aperture") {
        Some(crate::ParamValue::Number(a)) => *a,
        _ => 80.0,
    };
    crate::sensors::camera::ground_half_range(aperture.to_radians())
}

/// The metrics of robots at (x, y) with unit headings (hx, hy).
pub fn snapshot(
    x: &[f64],
    y: &[f64],
    hx: &[f64],
    hy: &[f64],
    lights: &[Light],
    range: f64,
) -> Snapshot {
    let n = x.len();
    let nf = n.max(1) as f64;
    let (cx, cy) = (x.iter().sum::<f64>() / nf, y.iter().sum::<f64>() / nf);
    let (sx, sy) = (hx.iter().sum::<f64>(), hy.iter().sum::<f64>());
    let cohesion = x
        .iter()
        .zip(y)
        .map(|(&a, &b)| (a - cx).hypot(b - cy))
        .sum::<f64>()
        / nf;
    let (groups, largest) = components(x, y, range);
    Snapshot {
        light_distance: lights.iter().map(|l| (l.x - cx).hypot(l.y - cy)).collect(),
        polarisation: sx.hypot(sy) / nf,
        cohesion,
        groups,
        largest_group: largest as f64 / nf,
        centroid: (cx, cy),
    }
}

/// The number of connected components of robots joined when both
/// |Δx| < range and |Δy| < range, and the size of the largest: union-find
/// over the pairs of neighbouring cells of side `range`.
pub fn components(x: &[f64], y: &[f64], range: f64) -> (u32, u32) {
    let n = x.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let cell = |v: f64| (v / range).floor() as i64;
    let mut cells: std::collections::BTreeMap<(i64, i64), Vec<usize>> = Default::default();
    for i in 0..n {
        cells.entry((cell(x[i]), cell(y[i]))).or_default().push(i);
    }
    for (&(gx, gy), members) in &cells {
        for dx in -1..=1 {
            for dy in -1..=1 {
                let Some(others) = cells.get(&(gx + dx, gy + dy)) else {
                    continue;
                };
                for &i in members {
                    for &j in others {
                        if i < j && (x[i] - x[j]).abs() < range && (y[i] - y[j]).abs() < range {
                            let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                            parent[a.max(b)] = a.min(b);
                        }
                    }
                }
            }
        }
    }
    let mut size = vec![0u32; n];
    for i in 0..n {
        let r = root(&mut parent, i);
        size[r] += 1;
    }
    let groups = size.iter().filter(|&&s| s > 0).count() as u32;
    (groups, size.into_iter().max().unwrap_or(0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aligned_robots_are_polarised_and_opposite_ones_are_not() {
        let (x, y) = ([0.0, 1.0, 2.0, 3.0], [0.0; 4]);
        let s = snapshot(&x, &y, &[1.0; 4], &[0.0; 4], &[Light::at(1.5, 4.0)], 1.6);
        assert_eq!(s.polarisation, 1.0);
        assert_eq!(s.cohesion, (1.5 + 0.5 + 0.5 + 1.5) / 4.0);
        assert_eq!(s.light_distance, vec![4.0]);
        assert_eq!((s.groups, s.largest_group), (1, 1.0));
        let s = snapshot(&x, &y, &[1.0, -1.0, 1.0, -1.0], &[0.0; 4], &[], 1.6);
        assert_eq!(s.polarisation, 0.0);
    }

    #[test]
    fn groups_are_the_components_at_camera_range_as_brute_force_finds_them() {
        // Two chains 3 m apart; a square neighbourhood joins (1.5, 1.5).
        let x = [0.0, 1.0, 2.0, 6.0, 7.5, 20.0];
        let y = [0.0, 0.0, 1.5, 0.0, 1.5, 0.0];
        assert_eq!(components(&x, &y, 1.6), (3, 3));
        assert_eq!(components(&x, &y, 0.9), (6, 1));
        // Against the pairwise closure on random layouts.
        let mut rng = crate::rng::Pcg32::new(2, 2);
        for _ in 0..50 {
            let n = 40;
            let x: Vec<f64> = (0..n).map(|_| 12.0 * rng.uniform() - 6.0).collect();
            let y: Vec<f64> = (0..n).map(|_| 12.0 * rng.uniform() - 6.0).collect();
            let mut label: Vec<usize> = (0..n).collect();
            loop {
                let mut changed = false;
                for i in 0..n {
                    for j in 0..n {
                        if (x[i] - x[j]).abs() < 1.6
                            && (y[i] - y[j]).abs() < 1.6
                            && label[j] < label[i]
                        {
                            label[i] = label[j];
                            changed = true;
                        }
                    }
                }
                if !changed {
                    break;
                }
            }
            let mut sizes = std::collections::BTreeMap::new();
            for &l in &label {
                *sizes.entry(l).or_insert(0u32) += 1;
            }
            let want = (sizes.len() as u32, *sizes.values().max().unwrap());
            assert_eq!(components(&x, &y, 1.6), want);
        }
    }

    #[test]
    fn the_first_light_within_reach_is_kept() {
        let lights = [Light::at(0.0, 0.0), Light::at(5.0, 0.0)];
        let mut r = FlockResult::new((0.0, 0.0));
        let at = |d0: f64, d1: f64| Snapshot {
            light_distance: vec![d0, d1],
            polarisation: 0.0,
            cohesion: 0.0,
            groups: 1,
            largest_group: 1.0,
            centroid: (0.0, -1.0),
        };
        r.push(10, at(3.0, 2.0), &lights);
        assert_eq!(r.reached, None);
        r.push(20, at(4.0, 0.4), &lights);
        r.push(30, at(0.1, 4.9), &lights);
        assert_eq!((r.reached, r.reach_tick), (Some(1), Some(20)));
        assert_eq!(r.ticks, vec![10, 20, 30]);
        assert_eq!(r.bearing(), Some(-90.0));
    }
}
