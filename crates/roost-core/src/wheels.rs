//! The wheels: the foot-bot's differential drive, as the actuator every
//! controller commands ([`Motion`]).
//!
//! The commands are the foot-bot's four: still, both wheels forward at
//! cruise speed, or turning in place either way. Their kinematics are
//! exact without sub-steps: a straight tick moves the centre one step
//! (wheel speed × 0.1 s, 1 cm) along the heading; a turning tick rotates
//! the heading by 2 × wheel speed / wheel distance × 0.1 s (0.142857 rad)
//! and leaves the centre, and so the footprint, in place. The heading is
//! kept as a unit vector rotated by a precomputed cos and sin; the twin
//! in the tests is the differential drive's closed form in angles.

use crate::state::Motion;

/// Constants of the drive.
#[derive(Clone, Copy, Debug)]
pub struct Drive {
    /// Distance per straight tick, m.
    pub step: f64,
    /// The distance between the wheels, m.
    pub wheel_distance: f64,
    /// cos of the heading change per turning tick.
    pub turn_cos: f64,
    /// sin of the heading change per turning tick.
    pub turn_sin: f64,
}

impl Drive {
    /// From the step length (m), the turn per tick (rad) and the wheel
    /// distance (m).
    pub fn new(step: f64, turn: f64, wheel_distance: f64) -> Drive {
        Drive {
            step,
            wheel_distance,
            turn_cos: libm::cos(turn),
            turn_sin: libm::sin(turn),
        }
    }
}

/// Applies one tick of `motion` to a robot's pose, with `speeds` (left,
/// right, m/s) for [`Motion::Wheels`] when the controller declares them
/// (`None`: it does not, and such a command leaves the pose as it is).
/// Returns whether the footprint moved.
#[inline(always)]
pub fn actuate(
    drive: &Drive,
    motion: Motion,
    speeds: Option<[f32; 2]>,
    x: &mut f64,
    y: &mut f64,
    hx: &mut f64,
    hy: &mut f64,
) -> bool {
    match motion {
        Motion::Still => false,
        Motion::Forward => {
            *x += drive.step * *hx;
            *y += drive.step * *hy;
            true
        }
        Motion::TurnLeft | Motion::TurnRight => {
            let s = if motion == Motion::TurnLeft {
                drive.turn_sin
            } else {
                -drive.turn_sin
            };
            let nx = *hx * drive.turn_cos - *hy * s;
            let ny = *hx * s + *hy * drive.turn_cos;
            // Renormalise so that headings never drift off the unit circle.
            let inv = 1.0 / (nx * nx + ny * ny).sqrt();
            *hx = nx * inv;
            *hy = ny * inv;
            false
        }
        Motion::Wheels => {
            speeds.is_some_and(|[left, right]| wheels_tick(drive, left, right, x, y, hx, hy))
        }
    }
}

/// One tick of any wheel speeds (m/s): out of line, so that the foot-bot's
/// four named motions inline into the tick loop alone.
#[inline(never)]
fn wheels_tick(
    drive: &Drive,
    left: f32,
    right: f32,
    x: &mut f64,
    y: &mut f64,
    hx: &mut f64,
    hy: &mut f64,
) -> bool {
    let (left, right) = (f64::from(left), f64::from(right));
    let dt = crate::params::TICK_SECONDS;
    let advance = (left + right) / 2.0 * dt;
    *x += advance * *hx;
    *y += advance * *hy;
    let turn = (right - left) / drive.wheel_distance * dt;
    if turn != 0.0 {
        let (s, c) = (libm::sin(turn), libm::cos(turn));
        let nx = *hx * c - *hy * s;
        let ny = *hx * s + *hy * c;
        let inv = 1.0 / (nx * nx + ny * ny).sqrt();
        *hx = nx * inv;
        *hy = ny * inv;
    }
    advance != 0.0
}

/// Whether wheel speeds (left, right), m/s, move the centre by at most
/// one cruise step, to within rounding: the bound sensing and contacts
/// assume.
pub fn within_cruise([left, right]: [f32; 2], cruise: f64) -> bool {
    let mean = (f64::from(left) + f64::from(right)) / 2.0;
    left.is_finite() && right.is_finite() && mean.abs() <= cruise * (1.0 + 1e-6)
}

/// The foot-bot motion that wheel speeds `(left, right)` (m/s) command,
/// with `cruise` the cruise wheel speed s: (0, 0) still, (s, s) forward,
/// (−s, s) turn left, (s, −s) turn right, each to within 10⁻⁹ s; `None`
/// for any other pair (a tele-operation or a Python controller's reply
/// names it in its error).
pub fn motion_of(left: f64, right: f64, cruise: f64) -> Option<Motion> {
    let tol = 1e-9 * cruise;
    let level = |v: f64| {
        if v.abs() <= tol {
            Some(0)
        } else if (v - cruise).abs() <= tol {
            Some(1)
        } else if (v + cruise).abs() <= tol {
            Some(-1)
        } else {
            None
        }
    };
    match (level(left)?, level(right)?) {
        (0, 0) => Some(Motion::Still),
        (1, 1) => Some(Motion::Forward),
        (-1, 1) => Some(Motion::TurnLeft),
        (1, -1) => Some(Motion::TurnRight),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    /// The twin: one tick (0.1 s) of the differential drive's kinematics
    /// in closed form, from wheel speeds (m/s), the wheel distance (m) and
    /// a heading angle.
    fn closed_form(
        distance: f64,
        (left, right): (f64, f64),
        (x, y, theta): (f64, f64, f64),
    ) -> (f64, f64, f64) {
        let dt = crate::params::TICK_SECONDS;
        let v = (left + right) / 2.0;
        let omega = (right - left) / distance;
        (
            x + v * dt * theta.cos(),
            y + v * dt * theta.sin(),
            theta + omega * dt,
        )
    }

    #[test]
    fn wheel_speeds_name_the_four_motions_and_nothing_else() {
        let s = 0.1;
        assert_eq!(motion_of(0.0, 0.0, s), Some(Motion::Still));
        assert_eq!(motion_of(s, s, s), Some(Motion::Forward));
        assert_eq!(motion_of(-s, s, s), Some(Motion::TurnLeft));
        assert_eq!(motion_of(s, -s, s), Some(Motion::TurnRight));
        for (l, r) in [
            (s, 0.0),
            (-s, -s),
            (0.05, 0.05),
            (s * 1.01, s),
            (f64::NAN, s),
        ] {
            assert_eq!(motion_of(l, r, s), None, "({l}, {r})");
        }
    }

    #[test]
    fn every_motion_is_the_differential_drive_in_closed_form() {
        let (speed, distance) = (0.10, 0.14);
        let dt = crate::params::TICK_SECONDS;
        let drive = Drive::new(speed * dt, 2.0 * speed / distance * dt, distance);
        let mut rng = Pcg32::new(3, 7);
        for trial in 0..200 {
            let theta0 = std::f64::consts::TAU * rng.uniform();
            let (mut x, mut y) = (rng.uniform() - 0.5, rng.uniform() - 0.5);
            let (mut hx, mut hy) = (theta0.cos(), theta0.sin());
            let mut twin = (x, y, theta0);
            for tick in 0..500 {
                let (motion, wheels) = match rng.range_inclusive(0, 3) {
                    0 => (Motion::Still, (0.0, 0.0)),
                    1 => (Motion::Forward, (speed, speed)),
                    2 => (Motion::TurnLeft, (-speed, speed)),
                    _ => (Motion::TurnRight, (speed, -speed)),
                };
                let moved = actuate(&drive, motion, None, &mut x, &mut y, &mut hx, &mut hy);
                assert_eq!(
                    moved,
                    motion == Motion::Forward,
                    "trial {trial}, tick {tick}"
                );
                twin = closed_form(distance, wheels, twin);
            }
            let (tx, ty, ttheta) = twin;
            assert!(
                (x - tx).abs() < 1e-9 && (y - ty).abs() < 1e-9,
                "trial {trial}: ({x}, {y}) against ({tx}, {ty})"
            );
            let dtheta = (hy.atan2(hx) - ttheta).rem_euclid(std::f64::consts::TAU);
            assert!(
                dtheta.min(std::f64::consts::TAU - dtheta) < 1e-9,
                "trial {trial}: heading off by {dtheta}"
            );
            assert!((hx * hx + hy * hy - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn any_wheel_speeds_move_as_argos_dynamics2d_does_in_one_tick() {
        // ARGoS sets the body's velocity once per tick from the heading the
        // tick starts with (dynamics2d_differentialsteering_control.cpp):
        // the centre goes straight along it, the heading turns at ω.
        let (distance, dt) = (0.14, crate::params::TICK_SECONDS);
        let drive = Drive::new(0.01, 2.0 * 0.1 / distance * dt, distance);
        let mut rng = Pcg32::new(5, 9);
        for trial in 0..2000 {
            let theta = std::f64::consts::TAU * rng.uniform();
            let (left, right) = (
                (0.2 * rng.uniform() - 0.1) as f32,
                (0.2 * rng.uniform() - 0.1) as f32,
            );
            let (mut x, mut y, mut hx, mut hy) = (0.3, -0.2, theta.cos(), theta.sin());
            let moved = actuate(
                &drive,
                Motion::Wheels,
                Some([left, right]),
                &mut x,
                &mut y,
                &mut hx,
                &mut hy,
            );
            let (left, right) = (f64::from(left), f64::from(right));
            let v = (left + right) / 2.0;
            let (tx, ty) = (0.3 + v * dt * theta.cos(), -0.2 + v * dt * theta.sin());
            let ttheta = theta + (right - left) / distance * dt;
            assert!(
                (x - tx).abs() < 1e-12 && (y - ty).abs() < 1e-12,
                "trial {trial}"
            );
            assert!(
                (hx - ttheta.cos()).abs() < 1e-12 && (hy - ttheta.sin()).abs() < 1e-12,
                "trial {trial}"
            );
            assert_eq!(moved, v != 0.0);
        }
        // The four named motions are Wheels at ±cruise, to rounding.
        for (m, (l, r)) in [
            (Motion::Forward, (0.1f32, 0.1f32)),
            (Motion::TurnLeft, (-0.1, 0.1)),
        ] {
            let (mut a, mut b) = ([0.0, 0.0, 0.6, 0.8], [0.0, 0.0, 0.6, 0.8]);
            let [x, y, hx, hy] = &mut a;
            actuate(&drive, m, None, x, y, hx, hy);
            let [x, y, hx, hy] = &mut b;
            actuate(&drive, Motion::Wheels, Some([l, r]), x, y, hx, hy);
            for k in 0..4 {
                assert!((a[k] - b[k]).abs() < 1e-8, "{m:?}");
            }
        }
        assert!(within_cruise([0.0, 0.2], 0.1));
        assert!(!within_cruise([0.15, 0.1], 0.1));
        assert!(within_cruise([0.1, 0.1], 0.1));
        assert!(!within_cruise([f32::NAN, 0.1], 0.1));
    }

    #[test]
    fn turning_keeps_headings_unit_and_position_fixed() {
        let drive = Drive::new(0.01, 0.142857142857, 0.14);
        let (mut x, mut y, mut hx, mut hy) = (1.0, 2.0, 1.0, 0.0);
        for _ in 0..100_000 {
            assert!(!actuate(
                &drive,
                Motion::TurnLeft,
                None,
                &mut x,
                &mut y,
                &mut hx,
                &mut hy
            ));
        }
        assert_eq!((x, y), (1.0, 2.0));
        assert!((hx * hx + hy * hy - 1.0).abs() < 1e-12);
        // 44 turning ticks ≈ 2 pi (44 × 0.142857 = 6.2857).
        let (mut hx, mut hy) = (1.0, 0.0);
        for _ in 0..44 {
            actuate(
                &drive,
                Motion::TurnRight,
                None,
                &mut x,
                &mut y,
                &mut hx,
                &mut hy,
            );
        }
        assert!((libm::atan2(hy, hx) + (6.2857142857 - 2.0 * std::f64::consts::PI)).abs() < 1e-6);
    }
}
