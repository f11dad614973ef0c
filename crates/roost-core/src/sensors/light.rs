//! The foot-bot light sensor: 24 readings of the arena's lights, as
//! ARGoS's `footbot_light` `rot_z_only` sensor computes them
//! (argos3 `footbot_light_rotzonly_sensor.cpp`, docs/MODEL.md §10).
//!
//! For each light the robot senses and sees, the ray from the robot's
//! origin (on the floor) to the light gives a distance d (in 3-D, divided
//! by the light's intensity) and an angle a relative to the heading. The
//! 13 sensors nearest a (the nearest and six either side) each add
//! exp(−2d) (0 beyond d = 2.5) × (1 − 2|a − aₖ| / π) (0 beyond π/2); each
//! reading is then clamped to [0, 1]. Sensor k points at π/24 + k π/12.
//!
//! **Occlusion** is ARGoS's too: dynamics2d tests the ray against every
//! other body's disc in the plane, and a body occludes when the ray enters
//! it at a height within the body's (0 to [`BODY_HEIGHT`]). The ray climbs
//! from the floor to the light, so only bodies on its first
//! `BODY_HEIGHT / height` of length can hide it. The fast version finds
//! those through the neighbour grid; its twin tests every robot.

use std::f64::consts::PI;

use crate::scenario::Light;

use super::View;
use crate::fastpath::{Counters, FastPath};

/// The number of light sensors.
pub const LIGHT_SENSORS: usize = 24;

/// The foot-bot body's height, m (argos3 `footbot_entity.cpp`,
/// `BODY_HEIGHT`): what dynamics2d tests rays against.
pub const BODY_HEIGHT: f64 = 0.146_899_733;

/// The angle of light sensor k, rad, counter-clockwise from ahead, in
/// ARGoS's signed range.
pub fn sensor_angle(k: usize) -> f64 {
    signed(PI / 24.0 + k as f64 * PI / 12.0)
}

/// (cos, sin) of each sensor's angle, as libm computes them, computed once:
/// a controller summing its readings as vectors needs them every step.
pub fn sensor_directions() -> &'static [(f64, f64); LIGHT_SENSORS] {
    static DIRECTIONS: std::sync::OnceLock<[(f64, f64); LIGHT_SENSORS]> =
        std::sync::OnceLock::new();
    DIRECTIONS.get_or_init(|| {
        std::array::from_fn(|k| {
            let a = sensor_angle(k);
            (libm::cos(a), libm::sin(a))
        })
    })
}

/// An angle wrapped into [−π, π], as ARGoS's `SignedNormalize`.
#[inline]
pub fn signed(mut a: f64) -> f64 {
    while a > PI {
        a -= 2.0 * PI;
    }
    while a < -PI {
        a += 2.0 * PI;
    }
    a
}

/// Where, along the segment from (ax, ay) to (bx, by), it enters the disc
/// of radius r at (cx, cy): Chipmunk's `circleSegmentQuery`, the t in
/// [0, 1] of the first crossing, `None` if the segment starts inside the
/// disc or misses it.
#[inline]
pub fn segment_enters_disc(
    (ax, ay): (f64, f64),
    (bx, by): (f64, f64),
    (cx, cy): (f64, f64),
    r: f64,
) -> Option<f64> {
    let (ax, ay, bx, by) = (ax - cx, ay - cy, bx - cx, by - cy);
    let aa = ax * ax + ay * ay;
    let ab = ax * bx + ay * by;
    let bb = bx * bx + by * by;
    let qa = aa - 2.0 * ab + bb;
    let qb = -2.0 * aa + 2.0 * ab;
    let qc = aa - r * r;
    let det = qb * qb - 4.0 * qa * qc;
    if det < 0.0 || qa == 0.0 {
        return None;
    }
    let t = (-qb - det.sqrt()) / (2.0 * qa);
    (0.0..=1.0).contains(&t).then_some(t)
}

/// Adds light `light`, seen from a robot at (x, y) with heading angle
/// `theta`, to `readings` (before clamping).
fn add_light(readings: &mut [f64; LIGHT_SENSORS], light: &Light, x: f64, y: f64, theta: f64) {
    let (dx, dy, dz) = (light.x - x, light.y - y, light.height);
    let d = (dx * dx + dy * dy + dz * dz).sqrt() / light.intensity;
    let a = libm::atan2(dy, dx) - theta;
    let at = (a - PI / 24.0) / (PI / 12.0);
    let nearest = if at > 0.0 { at + 0.5 } else { at - 0.5 } as i32;
    let reading = if d > 2.5 { 0.0 } else { libm::exp(-2.0 * d) };
    for offset in -6..7 {
        let k = (nearest + offset).rem_euclid(LIGHT_SENSORS as i32) as usize;
        let off = signed(a - sensor_angle(k)).abs();
        let scale = if off > PI / 2.0 {
            0.0
        } else {
            1.0 - 2.0 * off / PI
        };
        readings[k] += reading * scale;
    }
}

impl View<'_> {
    /// The 24 light readings of robot i: through the grid with
    /// [`FastPath::LightGrid`] (counted), else by brute force.
    pub fn light(&self, i: usize, counters: &mut Counters) -> [f64; LIGHT_SENSORS] {
        if self.fast(FastPath::LightGrid) {
            counters.hit(FastPath::LightGrid);
            self.light_readings(i)
        } else {
            self.light_readings_reference(i)
        }
    }

    /// The 24 light readings of robot i (ARGoS's formula above), from the
    /// lights its mask names.
    pub fn light_readings(&self, i: usize) -> [f64; LIGHT_SENSORS] {
        let mut readings = [0.0; LIGHT_SENSORS];
        let (x, y) = (self.x[i], self.y[i]);
        let theta = libm::atan2(self.hy[i], self.hx[i]);
        let mask = self.optics.light_masks[i];
        for (l, light) in self.optics.lights.iter().enumerate() {
            if mask & (1 << l) == 0 || self.light_hidden(i, light) {
                continue;
            }
            add_light(&mut readings, light, x, y, theta);
        }
        readings.map(|v| v.clamp(0.0, 1.0))
    }

    /// The readings by brute force: every robot tested for occlusion.
    pub fn light_readings_reference(&self, i: usize) -> [f64; LIGHT_SENSORS] {
        let mut readings = [0.0; LIGHT_SENSORS];
        let (x, y) = (self.x[i], self.y[i]);
        let theta = libm::atan2(self.hy[i], self.hx[i]);
        let mask = self.optics.light_masks[i];
        for (l, light) in self.optics.lights.iter().enumerate() {
            let hidden = (0..self.x.len()).any(|j| j != i && self.hides(j, (x, y), light));
            if mask & (1 << l) == 0 || hidden {
                continue;
            }
            add_light(&mut readings, light, x, y, theta);
        }
        readings.map(|v| v.clamp(0.0, 1.0))
    }

    /// Whether robot j's body hides `light` from a sensor at `from` on the
    /// floor: the ray enters j's disc at a height within the body's.
    fn hides(&self, j: usize, from: (f64, f64), light: &Light) -> bool {
        let r = self.cfg.body_radius;
        segment_enters_disc(from, (light.x, light.y), (self.x[j], self.y[j]), r)
            .is_some_and(|t| t * light.height <= BODY_HEIGHT)
    }

    /// [`View::hides`] for every robot that can: those binned near the part
    /// of the ray low enough to meet a body.
    fn light_hidden(&self, i: usize, light: &Light) -> bool {
        let (x, y) = (self.x[i], self.y[i]);
        let low = (BODY_HEIGHT / light.height).min(1.0);
        let (ex, ey) = (x + low * (light.x - x), y + low * (light.y - y));
        let (mx, my) = ((x + ex) / 2.0, (y + ey) / 2.0);
        let reach = ((ex - x).abs().max((ey - y).abs())) / 2.0 + self.cfg.body_radius;
        let mut hidden = false;
        self.grid.for_each_near(mx, my, reach, |j| {
            let j = j as usize;
            hidden = j != i && self.hides(j, (x, y), light);
            !hidden
        });
        hidden
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::fixture::Fixture;
    use crate::state::State;

    /// ARGoS's numbers, computed by hand from its source: a robot at the
    /// origin heading +x, a light 2 m ahead at 0.5 m, intensity 3: d =
    /// √4.25 / 3 = 0.68718, exp(−2d) = 0.25298; a = 0 lies between sensors
    /// 0 (7.5°) and 23 (−7.5°), each 1 − 2 (π/24) / π = 0.91667 of it.
    #[test]
    fn readings_follow_argos_formula() {
        let f = Fixture::new(&[(0.0, 0.0, 0.0)], vec![State::RandomWalk])
            .with_lights(vec![Light::at(2.0, 0.0)]);
        let r = f.view().light_readings(0);
        let peak = (-2.0 * 4.25f64.sqrt() / 3.0).exp() * (1.0 - 2.0 * (PI / 24.0) / PI);
        assert!(
            (r[0] - peak).abs() < 1e-12 && (r[23] - peak).abs() < 1e-12,
            "{r:?}"
        );
        assert!((peak - 0.231_9).abs() < 1e-3);
        // Sensor 5 points at 82.5°: 1 − 2 (82.5°) / 180° of the reading.
        let side = (-2.0 * 4.25f64.sqrt() / 3.0).exp() * (1.0 - 82.5 / 90.0);
        assert!((r[5] - side).abs() < 1e-12, "{}", r[5]);
        // The back half reads nothing: 13 sensors only, each within 90°.
        for (k, &v) in r.iter().enumerate().take(18).skip(6) {
            assert_eq!(v, 0.0, "sensor {k}");
        }
        // Beyond 2.5 intensity-scaled metres: nothing at all.
        let far = Fixture::new(&[(0.0, 0.0, 0.0)], vec![State::RandomWalk])
            .with_lights(vec![Light::at(7.6, 0.0)]);
        assert!(far.view().light_readings(0).iter().all(|&v| v == 0.0));
    }

    #[test]
    fn the_reading_turns_with_the_robot() {
        // Heading +y: the light 2 m along +x is at −90°, between sensors
        // 17 (−97.5°) and 18 (−82.5°).
        let f = Fixture::new(&[(0.0, 0.0, PI / 2.0)], vec![State::RandomWalk])
            .with_lights(vec![Light::at(2.0, 0.0)]);
        let r = f.view().light_readings(0);
        assert!((r[17] - r[18]).abs() < 1e-12 && r[17] > 0.2, "{r:?}");
        let best = (0..24).max_by(|&a, &b| r[a].total_cmp(&r[b])).unwrap();
        assert!(best == 17 || best == 18);
    }

    #[test]
    fn a_robot_low_on_the_ray_hides_the_light_a_far_one_does_not() {
        // The ray climbs 0.5 m over 2 m: it is below the body's 0.147 m for
        // its first 0.59 m. A robot at 0.4 m hides the light, one at 1.2 m
        // (the ray 0.3 m up) does not.
        let states = vec![State::RandomWalk; 2];
        for (bx, hidden) in [(0.4, true), (1.2, false), (-0.4, false)] {
            let f = Fixture::new(&[(0.0, 0.0, 0.0), (bx, 0.0, 0.0)], states.clone())
                .with_lights(vec![Light::at(2.0, 0.0)]);
            let v = f.view();
            let r = v.light_readings(0);
            assert_eq!(r.iter().all(|&x| x == 0.0), hidden, "blocker at {bx}");
            assert_eq!(r, v.light_readings_reference(0), "blocker at {bx}");
        }
    }

    #[test]
    fn readings_equal_their_brute_force_twin_and_masks_hold() {
        let mut rng = crate::rng::Pcg32::new(11, 3);
        for trial in 0..60 {
            let robots: Vec<(f64, f64, f64)> = (0..40)
                .map(|_| {
                    (
                        6.0 * rng.uniform() - 3.0,
                        6.0 * rng.uniform() - 3.0,
                        6.3 * rng.uniform(),
                    )
                })
                .collect();
            let lights = vec![
                Light::at(3.5 * rng.uniform() - 1.7, 2.0),
                Light::at(-2.0, -1.0),
            ];
            let mut f = Fixture::new(&robots, vec![State::RandomWalk; 40]).with_lights(lights);
            f.light_masks = (0..40).map(|k| (k % 4) as u8).collect();
            let v = f.view();
            for i in 0..40 {
                let r = v.light_readings(i);
                assert_eq!(r, v.light_readings_reference(i), "trial {trial}, robot {i}");
                if i % 4 == 0 {
                    assert!(r.iter().all(|&x| x == 0.0), "robot {i} senses no light");
                }
                assert!(r.iter().all(|&x| (0.0..=1.0).contains(&x)));
            }
        }
    }

    #[test]
    fn the_segment_query_is_chipmunks() {
        // Enters the unit disc at x = −1 along the segment (−2, 0)–(2, 0).
        let t = segment_enters_disc((-2.0, 0.0), (2.0, 0.0), (0.0, 0.0), 1.0).unwrap();
        assert!((t - 0.25).abs() < 1e-12);
        // Starting inside: no hit (a robot's own body never hides).
        assert_eq!(
            segment_enters_disc((0.0, 0.0), (2.0, 0.0), (0.0, 0.0), 1.0),
            None
        );
        // Missing, or ending before the disc.
        assert_eq!(
            segment_enters_disc((-2.0, 1.5), (2.0, 1.5), (0.0, 0.0), 1.0),
            None
        );
        assert_eq!(
            segment_enters_disc((-3.0, 0.0), (-2.0, 0.0), (0.0, 0.0), 1.0),
            None
        );
    }
}
