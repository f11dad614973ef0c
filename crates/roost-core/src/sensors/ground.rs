//! The four ground sensors: the site under each. Fast: a robot in a grid
//! cell no site comes near reads grey at once, one deep inside a site reads
//! it on every sensor. Twin: each sensor against every site.

use super::View;
use crate::fastpath::{Counters, FastPath};
#[cfg(test)]
use crate::params::Perception;
use crate::scenario::GREY_READING;

/// What the ground sensors of a robot report, under the sensing
/// configuration's perception rule (for tests of the sensors).
#[cfg(test)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ground {
    /// The site the robot perceives (according to the perception rule), if any.
    pub site: Option<u16>,
    /// At least one sensor reads grey.
    pub any_grey: bool,
}

impl View<'_> {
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
    #[inline]
    pub fn ground_sites(&self, i: usize, counters: &mut Counters) -> [Option<u16>; 4] {
        // Most of a walk is far from every site: the robot's cell says so.
        if self.fast(FastPath::GroundFarCell) && self.grid.far_from_discs(i) {
            counters.hit(FastPath::GroundFarCell);
            return [None; 4];
        }
        if !self.fast(FastPath::GroundInside) {
            return self.ground_sites_each(i);
        }
        counters.hit(FastPath::GroundInside);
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
    pub fn ground_readings(&self, i: usize, counters: &mut Counters) -> [f64; 4] {
        self.ground_sites(i, counters).map(|s| match s {
            Some(k) => self.kinds[usize::from(self.sites[k as usize].kind)].reading,
            None => GREY_READING,
        })
    }

    /// The site robot i perceives and whether any sensor reads grey.
    #[cfg(test)]
    pub fn ground(&self, i: usize) -> Ground {
        let sites = self.ground_sites(i, &mut Counters::default());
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fastpath::FastPaths;
    use crate::rng::Pcg32;
    use crate::scenario::Colour;
    use crate::sensors::fixture::Fixture;
    use crate::state::State;

    /// The twin: every sensor against every site gives the sites of each
    /// combination of the ground's fast paths, for robots anywhere (on
    /// grey, inside sites and on their borders), and each path is taken.
    #[test]
    fn the_fast_ground_test_is_its_brute_force_twin() {
        let paths = [FastPath::GroundFarCell, FastPath::GroundInside];
        let mut rng = Pcg32::new(3, 3);
        let robots: Vec<(f64, f64, f64)> = (0..4000)
            .map(|_| {
                (
                    7.6 * rng.uniform() - 3.8,
                    7.6 * rng.uniform() - 3.8,
                    7.0 * rng.uniform(),
                )
            })
            .filter(|&(x, y, _)| x.hypot(y) < 3.8)
            .collect();
        let mut f = Fixture::new(&robots, vec![State::RandomWalk; robots.len()]);
        let reach = f.cfg.ground_reach;
        let discs: Vec<_> = f
            .sites
            .iter()
            .map(|s| (s.x, s.y, s.radius + reach))
            .collect();
        f.grid.mark_far_from(&discs);
        let plain = View {
            paths: FastPaths::NONE,
            ..f.view()
        };
        let mut taken = Counters::default();
        for mask in 0..4u32 {
            let on = paths
                .iter()
                .enumerate()
                .fold(FastPaths::NONE, |p, (b, &path)| {
                    p.with(path, mask & (1 << b) != 0)
                });
            let v = View {
                paths: on,
                ..f.view()
            };
            for i in 0..robots.len() {
                assert_eq!(
                    v.ground_sites(i, &mut taken),
                    plain.ground_sites(i, &mut Counters::default()),
                    "paths {mask:b}, robot {i}"
                );
            }
        }
        for p in paths {
            assert!(
                taken.get(p) > 100,
                "{} taken {} times",
                p.name(),
                taken.get(p)
            );
        }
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
        assert_eq!(
            v.ground_readings(0, &mut Counters::default()),
            [GREY_READING; 4]
        );
        assert_eq!(
            v.ground(0),
            Ground {
                site: None,
                any_grey: true
            }
        );
        assert_eq!(v.ground_readings(1, &mut Counters::default()), [0.0; 4]);
        assert_eq!(
            v.ground(1),
            Ground {
                site: Some(0),
                any_grey: false
            }
        );
        assert_eq!(v.ground_readings(2, &mut Counters::default()), [1.0; 4]);
        assert_eq!(v.kind(v.ground(2).site.unwrap()), Colour::White.id());
        // On the border facing out: the front sensors are on grey, the back
        // ones on black. The paper's rule does not perceive the site; the
        // authors' "any sensor" rule does.
        assert_eq!(
            v.ground_readings(3, &mut Counters::default()),
            [GREY_READING, 0.0, 0.0, GREY_READING]
        );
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
}
