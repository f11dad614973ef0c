//! The range-and-bearing receiver: the Stay messages a robot hears
//! (senders within range, in line of sight, through the channel's drop and
//! distance noise), counted up to the limit a decision needs. Fast: senders
//! gathered through the grid nearest first, the nearest counted without a
//! line-of-sight test, counts kept and reused while nothing changed around
//! the robot. Twin: every robot a sender, every robot a blocker.

use std::f64::consts::PI;

use super::{Near, View};
use crate::fastpath::FastPath;
use crate::rng::mix64;
use crate::stamps::{Anchors, CountCache};
use crate::state::State;

impl View<'_> {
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

    /// Whether robot j's message counts: it broadcast Stay on the previous
    /// tick (and is informed, where only the informed count), or every
    /// robot counts.
    #[inline(always)]
    fn counts(&self, j: usize) -> bool {
        self.cfg.count_every_robot
            || (self.broadcast[j] == State::Stay
                && (!self.cfg.count_informed_only || self.informed[j]))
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
    /// broadcast Stay on the previous tick, or every robot there under
    /// `rab.counted = "every-robot"`; itself excluded). Stops as soon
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
        if !self.fast(FastPath::RabGrid) {
            return self.stay_messages_reference(i).min(limit);
        }
        near.counters.hit(FastPath::RabGrid);
        let (count_to, rab_limit) = if self.fast(FastPath::RabLimit) {
            (limit, true)
        } else {
            (u32::MAX, false)
        };
        let range = self.cfg.rab_range;
        near.anchors = Anchors::NONE;
        if range > NEAR_SENDERS && self.fast(FastPath::RabUnblockable) {
            let n = if self.separated && self.cfg.line_of_sight {
                near.counters.hit(FastPath::RabUnblockable);
                self.count_unblockable(i, count_to, &mut near.anchors)
            } else {
                self.count_stay(i, count_to, NEAR_SENDERS, &mut near.robots)
            };
            if n >= count_to {
                near.counters.hit(FastPath::RabLimit);
                return n;
            }
            near.anchors = Anchors::NONE;
        }
        let n = self.count_stay(i, count_to, range, &mut near.robots);
        if rab_limit && n >= limit {
            near.counters.hit(FastPath::RabLimit);
        }
        n.min(limit)
    }

    /// [`View::stay_messages`] through the robot's kept count: reused while
    /// no change stamp around the robot is newer than it
    /// ([`FastPath::CountReuse`]), else counted and kept.
    #[inline(always)]
    pub fn stay_messages_kept(
        &self,
        i: usize,
        limit: u32,
        near: &mut Near,
        count: &mut CountCache,
    ) -> u32 {
        let Some(stamps) = self.stamps else {
            return self.stay_messages(i, limit, near);
        };
        let kept = *count;
        if (kept.exact || kept.n >= limit) && kept.at != crate::stamps::NEVER {
            if self.newest_stamp_around(stamps, i, near) <= kept.at {
                near.counters.hit(FastPath::CountReuse);
                return kept.n.min(limit);
            }
            if kept.n >= limit && self.anchored(stamps, i, &kept) {
                near.counters.hit(FastPath::CountAnchors);
                return limit;
            }
        }
        let n = self.stay_messages(i, limit, near);
        *count = CountCache {
            at: self.tick,
            n,
            exact: n < limit,
            anchors: if n >= limit {
                near.anchors
            } else {
                Anchors::NONE
            },
        };
        n
    }

    /// Whether robot i still hears at least the `n` of its kept count,
    /// whatever changed around it: the count reached `n` among senders
    /// nearer than the unblockable distance (its anchors), and neither
    /// they nor the receiver have moved or changed their broadcast since.
    /// With robots separated, no third robot can come between such a
    /// pair ([`FastPath::CountAnchors`]).
    #[inline]
    pub fn anchored(&self, stamps: &crate::stamps::Stamps, i: usize, kept: &CountCache) -> bool {
        self.fast(FastPath::CountAnchors)
            && self.separated
            && kept.n > 0
            && kept.anchors.robots().len() == kept.n as usize
            && kept.at != crate::stamps::NEVER
            && stamps.unchanged_since(i, &kept.anchors, kept.at)
    }

    /// The newest change stamp in the cells around robot i: through the
    /// thread's memo with [`FastPath::StampMemo`], else read.
    #[inline(always)]
    pub fn newest_stamp_around(
        &self,
        stamps: &crate::stamps::Stamps,
        i: usize,
        near: &mut Near,
    ) -> u64 {
        if self.fast(FastPath::StampMemo) {
            stamps.newest_around_memo(i, self.tick, &mut near.around)
        } else {
            stamps.newest_around(i)
        }
    }

    /// min(n, limit) for the senders closer than the unblockable distance:
    /// no gathering, no sorting, no line-of-sight test, and it stops at the
    /// limit. Exact only while robots are separated ([`View::separated`]).
    /// The senders counted are kept in `anchors` (as many as fit).
    fn count_unblockable(&self, i: usize, limit: u32, anchors: &mut Anchors) -> u32 {
        let reach = self.cfg.unblockable;
        let (px, py) = (self.x[i], self.y[i]);
        let mut n = 0;
        self.grid.for_each_near(px, py, reach, |j| {
            let k = j as usize;
            let dx = self.x[k] - px;
            let dy = self.y[k] - py;
            let d2 = dx * dx + dy * dy;
            if k != i && d2 < reach * reach && self.counts(k) && self.survives_noise(i, k, d2) {
                n += 1;
                anchors.push(j);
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
        for j in (0..n).filter(|&j| j != i && self.counts(j)) {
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
                senders_near |= d2 < senders * senders && self.counts(j as usize);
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
            // Squared distances are finite and not negative, so their bits
            // order as they do: an integer sort.
            near.sort_unstable_by_key(|a| a.0.to_bits());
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
            if !self.counts(j) || !self.survives_noise(i, j, d2) {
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

/// Sender distance of the first, cheap pass of [`View::stay_messages`], m:
/// beyond the touching distance of two foot-bots (0.17 m) and below the
/// 0.29 m under which no third disc fits between two without overlap.
pub const NEAR_SENDERS: f64 = 0.28;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::fixture::Fixture;
    use crate::sensors::unblockable_distance;
    use crate::spatial::Grid;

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
            paths: crate::fastpath::FastPaths::NONE,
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

    #[test]
    fn every_robot_in_range_and_in_sight_counts_when_every_robot_is_counted() {
        use State::*;
        // 0 listens; 1 rests 0.5 m away, 2 walks 0.6 m away, 3 walks
        // behind 1 (hidden), 4 walks 1.2 m away (out of range).
        let robots = [
            (0.0, 0.0, 0.0),
            (0.5, 0.0, 0.0),
            (0.0, 0.6, 0.0),
            (0.9, 0.0, 0.0),
            (-1.2, 0.0, 0.0),
        ];
        let states = vec![RandomWalk, Stay, RandomWalk, RandomWalk, Leave];
        let f = Fixture::new(&robots, states.clone());
        let count = |f: &Fixture| {
            let v = f.view();
            let fast = v.stay_messages(0, 12, &mut Near::new());
            assert_eq!(fast, v.stay_messages_reference(0));
            fast
        };
        assert_eq!(count(&f), 1);
        let mut f = Fixture::new(&robots, states);
        f.cfg.count_every_robot = true;
        assert_eq!(count(&f), 2);
        // Nobody rests: the shortcut for "no sender in range" must not
        // skip the walkers.
        let mut f = Fixture::new(&robots, vec![RandomWalk; 5]);
        f.cfg.count_every_robot = true;
        assert_eq!(count(&f), 2);
        let f = Fixture::new(&robots, vec![RandomWalk; 5]);
        assert_eq!(count(&f), 0);
        // Only informed robots in Stay (a1c87d3): 1 and 2 both rest, 2
        // alone is informed.
        let mut f = Fixture::new(&robots, vec![RandomWalk, Stay, Stay, RandomWalk, Leave]);
        assert_eq!(count(&f), 2);
        f.cfg.count_informed_only = true;
        assert_eq!(count(&f), 0);
        f.informed[2] = true;
        assert_eq!(count(&f), 1);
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

    /// A count that reached its limit among unblockable senders is reused
    /// while neither they nor the receiver changed, however much changed
    /// around them (another robot moving, a far sender's broadcast); it is
    /// not once one of them or the receiver moved, nor for a larger limit,
    /// nor when the count needed more senders than it keeps as anchors or
    /// any beyond the unblockable distance.
    #[test]
    fn an_anchored_count_holds_while_its_senders_and_receiver_hold() {
        use crate::stamps::ANCHORS;
        // The receiver, one more Stay neighbour within 0.28 m than a count
        // keeps as anchors, a Stay robot at 0.6 m and a walker.
        let l = ANCHORS as u32;
        let mut robots = vec![(0.0, 0.0, 0.0)];
        for k in 0..=ANCHORS {
            let a = std::f64::consts::TAU * k as f64 / (ANCHORS + 1) as f64;
            robots.push((0.2 * a.cos(), 0.2 * a.sin(), 0.0));
        }
        let (far, walker) = (robots.len(), robots.len() + 1);
        robots.push((0.0, -0.6, 0.0));
        robots.push((0.7, 0.7, 0.0));
        let mut states = vec![State::Stay; walker];
        states.push(State::RandomWalk);
        let f = Fixture::new(&robots, states);
        let mut stamps = crate::stamps::Stamps::on_grid(&f.grid, 2, &f.x, &f.y);
        let at = |stamps: &crate::stamps::Stamps, tick: u64, limit: u32, count: &mut CountCache| {
            let v = View {
                stamps: Some(stamps),
                tick,
                ..f.view()
            };
            let mut near = Near::new();
            let n = v.stay_messages_kept(0, limit, &mut near, count);
            (n, near.counters.get(FastPath::CountAnchors))
        };
        let mut count = CountCache::default();
        assert_eq!(at(&stamps, 1, l, &mut count), (l, 0));
        assert_eq!(count.anchors.robots().len(), ANCHORS);
        // The walker and the far sender change: the stamps around are
        // newer, the anchors hold, for the limit and any below it.
        stamps.moved(walker, f.grid.coords(0.75, 0.7), 2);
        stamps.flipped(far, 2);
        assert_eq!(at(&stamps, 3, l, &mut count), (l, 1));
        assert_eq!(at(&stamps, 3, 1, &mut count), (1, 1));
        assert_eq!(count.at, 1, "kept from tick 1");
        // One more sender than it keeps as anchors: counted in the near
        // pass, but not anchored.
        let mut more = count;
        assert_eq!(at(&stamps, 3, l + 1, &mut more), (l + 1, 0));
        stamps.flipped(far, 4);
        assert_eq!(at(&stamps, 5, l + 1, &mut more), (l + 1, 0));
        assert_eq!(more.at, 5, "counted anew");
        // Beyond the near pass (the far sender): no anchors at all.
        let mut farther = count;
        assert_eq!(at(&stamps, 5, l + 2, &mut farther), (l + 2, 0));
        assert!(farther.anchors.robots().is_empty());
        // An anchor moves: counted again.
        let mut moved = count;
        let anchor = count.anchors.robots()[0] as usize;
        let (ax, ay) = (f.x[anchor], f.y[anchor]);
        stamps.moved(anchor, f.grid.coords(ax * 1.01, ay * 1.01), 6);
        assert_eq!(at(&stamps, 7, l, &mut moved), (l, 0));
        assert_eq!(moved.at, 7, "counted anew");
        // The receiver moves: counted again.
        let mut own = moved;
        stamps.moved(0, f.grid.coords(0.01, 0.0), 8);
        assert_eq!(at(&stamps, 9, l, &mut own), (l, 0));
        assert_eq!(own.at, 9);
    }
}
