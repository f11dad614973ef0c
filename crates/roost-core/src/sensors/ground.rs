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

    /// How far robot i's centre can move with every ground sensor staying
    /// on the grey floor: the gap between its sensors' reach and the
    /// nearest site, less a margin far above rounding; 0 or less when a
    /// sensor may be on a site now ([`FastPath::Cruise`]).
    pub fn ground_room(&self, i: usize) -> f64 {
        const MARGIN: f64 = 1e-7;
        let (px, py) = (self.x[i], self.y[i]);
        let reach = self.cfg.ground_reach;
        let nearest = self
            .sites
            .iter()
            .map(|site| {
                let (dx, dy) = (px - site.x, py - site.y);
                (dx * dx + dy * dy).sqrt() - site.radius
            })
            .fold(f64::INFINITY, f64::min);
        nearest - reach - MARGIN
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

    /// Up to `n` robots at uniform poses in the fixture's 3.8 m disc:
    /// on grey, inside sites and on their borders.
    fn scattered(rng: &mut Pcg32, n: usize) -> Vec<(f64, f64, f64)> {
        (0..n)
            .map(|_| {
                (
                    7.6 * rng.uniform() - 3.8,
                    7.6 * rng.uniform() - 3.8,
                    7.0 * rng.uniform(),
                )
            })
            .filter(|&(x, y, _)| x.hypot(y) < 3.8)
            .collect()
    }

    /// The twin: every sensor against every site gives the sites of each
    /// combination of the ground's fast paths, for robots anywhere (on
    /// grey, inside sites and on their borders), and each path is taken.
    #[test]
    fn the_fast_ground_test_is_its_brute_force_twin() {
        let paths = [FastPath::GroundFarCell, FastPath::GroundInside];
        let robots = scattered(&mut Pcg32::new(3, 3), 4000);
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

    /// The room is what a cruise relies on: a robot moved by less than it,
    /// in any direction and at any heading, still has every sensor on the
    /// grey floor; one with a sensor on a site has none; and the room is
    /// not far short (moved towards the nearest site by the room and two
    /// sensor reaches more, every sensor is on it).
    #[test]
    fn the_ground_room_keeps_every_sensor_on_grey_and_is_not_far_short() {
        let mut rng = Pcg32::new(5, 5);
        let robots = scattered(&mut rng, 3000);
        let f = Fixture::new(&robots, vec![State::RandomWalk; robots.len()]);
        let v = f.view();
        let (mut roomy, mut on) = (0, 0);
        for (i, &(x, y, _)) in robots.iter().enumerate() {
            let room = v.ground_room(i);
            if v.ground_sites_each(i).iter().any(Option::is_some) {
                assert!(room <= 0.0, "robot {i} is on a site with room {room}");
                on += 1;
                continue;
            }
            if room <= 0.0 {
                continue;
            }
            roomy += 1;
            for _ in 0..8 {
                let (a, d) = (7.0 * rng.uniform(), room * rng.uniform());
                let moved = [(x + d * a.cos(), y + d * a.sin(), 7.0 * rng.uniform())];
                let g = Fixture::new(&moved, vec![State::RandomWalk]);
                let under = g.view().ground_sites_each(0);
                assert_eq!(under, [None; 4], "robot {i} moved {d} of {room}");
            }
            // Towards the nearest site by the room and two reaches: on it.
            let site = f
                .sites
                .iter()
                .min_by(|a, b| {
                    let da = (x - a.x).hypot(y - a.y) - a.radius;
                    let db = (x - b.x).hypot(y - b.y) - b.radius;
                    da.total_cmp(&db)
                })
                .unwrap();
            let (dx, dy) = (site.x - x, site.y - y);
            let step = (room + 3.0 * f.cfg.ground_reach) / dx.hypot(dy);
            let moved = [(x + step * dx, y + step * dy, 7.0 * rng.uniform())];
            let g = Fixture::new(&moved, vec![State::RandomWalk]);
            let under = g.view().ground_sites_each(0);
            assert!(under.iter().all(Option::is_some), "robot {i}: {under:?}");
        }
        assert!(roomy > 500 && on > 200, "{roomy} with room, {on} on a site");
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
