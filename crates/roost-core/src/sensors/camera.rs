//! The foot-bot's coloured-blob omnidirectional camera, as ARGoS's
//! `colored_blob_omnidirectional_camera` `rot_z_only` sensor computes it
//! (argos3 `colored_blob_omnidirectional_camera_rotzonly_sensor.cpp`,
//! docs/MODEL.md §10), and the LEDs it sees.
//!
//! The camera sits [`CAMERA_ELEVATION`] above the robot's centre and looks
//! down at a mirror: it sees the lit LEDs of other robots inside the
//! square, aligned with the arena's axes, of half side
//! `CAMERA_ELEVATION × tan(aperture)` around it (1.637 m at the
//! aperture of 80° that flocking.argos gives), and below it. Each is a
//! blob: its colour, its distance on the floor plane from the camera, and
//! its angle relative to the robot's heading, in (−π, π].
//!
//! Only a foot-bot's beacon LED (index 12 in ARGoS, on top at the centre,
//! [`BEACON_ELEVATION`]) is modelled: the flocking example lights only it.
//! **Occlusion** is ARGoS's: a body occludes when the ray from the camera
//! to the LED enters its disc at a height within the body's. Both ends of
//! that ray are above every foot-bot body, so between foot-bots nothing is
//! ever occluded, and the fast version skips the test; its twin makes it
//! for every robot (and the walls of a convex arena never cross the ray).
//!
//! Blobs come in the order of the robots' identities, so that sums over
//! them give the same bits whatever the storage layout.

use super::light::{segment_enters_disc, BODY_HEIGHT};
use super::View;
use crate::fastpath::{Counters, FastPath};

/// The camera's height above the floor, m (argos3 `footbot_entity.cpp`,
/// `OMNIDIRECTIONAL_CAMERA_ELEVATION`).
pub const CAMERA_ELEVATION: f64 = 0.288_699_733;

/// The beacon LED's height above the floor, m (`BEACON_ELEVATION`).
pub const BEACON_ELEVATION: f64 = 0.174_249_733;

/// An LED's colour: off, or one of ARGoS's named colours a controller
/// sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum Led {
    /// Off (ARGoS's black): no camera sees it.
    #[default]
    Off,
    /// Red.
    Red,
    /// Green.
    Green,
    /// Blue.
    Blue,
    /// Yellow.
    Yellow,
    /// White.
    White,
}

impl Led {
    /// Every colour, in order.
    pub const ALL: [Led; 6] = [
        Led::Off,
        Led::Red,
        Led::Green,
        Led::Blue,
        Led::Yellow,
        Led::White,
    ];

    /// Its name, as files and frames write it.
    pub fn name(self) -> &'static str {
        match self {
            Led::Off => "off",
            Led::Red => "red",
            Led::Green => "green",
            Led::Blue => "blue",
            Led::Yellow => "yellow",
            Led::White => "white",
        }
    }

    /// The colour named `name`.
    pub fn from_name(name: &str) -> Option<Led> {
        Led::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// One LED the camera sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blob {
    /// The robot whose LED it is (identity).
    pub robot: u32,
    /// Its colour.
    pub colour: Led,
    /// Distance on the floor plane from the camera, m (ARGoS reports cm).
    pub distance: f64,
    /// Angle from the robot's heading, rad, counter-clockwise, in (−π, π].
    pub angle: f64,
}

/// The half side of the square the camera sees on the floor, m, for an
/// aperture in rad.
pub fn ground_half_range(aperture: f64) -> f64 {
    CAMERA_ELEVATION * libm::tan(aperture)
}

impl View<'_> {
    /// Whether robot i's camera sees robot j's beacon.
    #[inline]
    fn sees(&self, i: usize, j: usize, half_range: f64) -> bool {
        let (dx, dy) = (self.x[j] - self.x[i], self.y[j] - self.y[i]);
        j != i
            && self.optics.beacons[j] != Led::Off
            && dx.abs() < half_range
            && dy.abs() < half_range
    }

    /// The blob of robot j's beacon in robot i's camera, its heading
    /// `theta`.
    #[inline]
    fn blob_of(&self, i: usize, j: usize, theta: f64) -> Blob {
        let (dx, dy) = (self.x[j] - self.x[i], self.y[j] - self.y[i]);
        Blob {
            robot: self.ids[j],
            colour: self.optics.beacons[j],
            distance: (dx * dx + dy * dy).sqrt(),
            angle: super::light::signed(libm::atan2(dy, dx) - theta),
        }
    }

    /// The blobs robot i's camera sees with ground half range
    /// `half_range` (m), in identity order, into `out`: through the grid
    /// with [`FastPath::CameraGrid`] (counted), else by brute force; `keys`
    /// is scratch.
    pub fn camera(
        &self,
        i: usize,
        half_range: f64,
        out: &mut Vec<Blob>,
        keys: &mut Vec<u64>,
        counters: &mut Counters,
    ) {
        if self.fast(FastPath::CameraGrid) {
            counters.hit(FastPath::CameraGrid);
            self.blobs(i, half_range, out, keys);
        } else {
            *out = self.blobs_reference(i, half_range);
        }
    }

    /// The blobs robot i's camera sees with ground half range
    /// `half_range` (m), in identity order, into `out`; `keys` is scratch.
    /// The robots seen are put in order as (identity, slot) keys, a third
    /// of a blob's size, and their blobs made in that order: sorting the
    /// blobs themselves cost more (docs/PERFORMANCE.md).
    pub fn blobs(&self, i: usize, half_range: f64, out: &mut Vec<Blob>, keys: &mut Vec<u64>) {
        out.clear();
        keys.clear();
        self.grid
            .for_each_near(self.x[i], self.y[i], half_range, |j| {
                let j = j as usize;
                if self.sees(i, j, half_range) {
                    keys.push(u64::from(self.ids[j]) << 32 | j as u64);
                }
                true
            });
        keys.sort_unstable();
        let theta = libm::atan2(self.hy[i], self.hx[i]);
        out.extend(
            keys.iter()
                .map(|&k| self.blob_of(i, (k & 0xffff_ffff) as usize, theta)),
        );
    }

    /// The blobs by brute force: every robot, each ray tested against every
    /// body.
    pub fn blobs_reference(&self, i: usize, half_range: f64) -> Vec<Blob> {
        let theta = libm::atan2(self.hy[i], self.hx[i]);
        let r = self.cfg.body_radius;
        let n = self.x.len();
        let camera = (self.x[i], self.y[i]);
        let mut out: Vec<Blob> = (0..n)
            .filter(|&j| self.sees(i, j, half_range))
            .map(|j| (j, self.blob_of(i, j, theta)))
            .filter(|&(j, _)| {
                !(0..n).any(|k| {
                    k != i
                        && segment_enters_disc(
                            camera,
                            (self.x[j], self.y[j]),
                            (self.x[k], self.y[k]),
                            r,
                        )
                        .is_some_and(|t| {
                            CAMERA_ELEVATION + t * (BEACON_ELEVATION - CAMERA_ELEVATION)
                                <= BODY_HEIGHT
                        })
                })
            })
            .map(|(_, b)| b)
            .collect();
        out.sort_unstable_by_key(|b| b.robot);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::fixture::Fixture;
    use crate::state::State;
    use std::f64::consts::PI;

    #[test]
    fn the_range_is_argos_square_at_80_degrees() {
        let h = ground_half_range(80f64.to_radians());
        assert!((h - 1.637_3).abs() < 1e-4, "{h}");
        // ARGoS's own documentation: 70° gives 0.794 m.
        assert!((ground_half_range(70f64.to_radians()) - 0.793_2).abs() < 1e-3);
        // A square: (1.5, 1.5) is seen, 2.12 m away; (1.7, 0) is not.
        let f = Fixture::new(
            &[
                (0.0, 0.0, 0.0),
                (1.5, 1.5, 0.0),
                (1.7, 0.0, 0.0),
                (-0.5, 0.0, 0.0),
            ],
            vec![State::RandomWalk; 4],
        )
        .with_beacons(vec![Led::Red, Led::Red, Led::Red, Led::Off]);
        let mut out = Vec::new();
        f.view().blobs(0, h, &mut out, &mut Vec::new());
        assert_eq!(out.len(), 1, "{out:?}");
        assert_eq!(out[0].robot, 1);
        assert!((out[0].distance - 1.5 * 2f64.sqrt()).abs() < 1e-12);
        assert!((out[0].angle - PI / 4.0).abs() < 1e-12);
    }

    #[test]
    fn angles_are_relative_to_the_heading_and_own_leds_unseen() {
        // Heading +y: a robot at +x is at −90°, one at −y at ±180°.
        let f = Fixture::new(
            &[(0.0, 0.0, PI / 2.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0)],
            vec![State::RandomWalk; 3],
        )
        .with_beacons(vec![Led::Red, Led::Green, Led::Red]);
        let mut out = Vec::new();
        f.view().blobs(0, 1.6, &mut out, &mut Vec::new());
        assert_eq!(out.iter().map(|b| b.robot).collect::<Vec<_>>(), [1, 2]);
        assert_eq!(out[0].colour, Led::Green);
        assert!((out[0].angle + PI / 2.0).abs() < 1e-12);
        assert!((out[1].angle.abs() - PI).abs() < 1e-12);
    }

    #[test]
    fn blobs_equal_their_brute_force_twin() {
        let mut rng = crate::rng::Pcg32::new(4, 1);
        for trial in 0..40 {
            let robots: Vec<(f64, f64, f64)> = (0..60)
                .map(|_| {
                    (
                        6.0 * rng.uniform() - 3.0,
                        6.0 * rng.uniform() - 3.0,
                        6.3 * rng.uniform(),
                    )
                })
                .collect();
            let beacons = (0..60).map(|k| Led::ALL[k % 3]).collect();
            let f = Fixture::new(&robots, vec![State::RandomWalk; 60]).with_beacons(beacons);
            let v = f.view();
            let mut out = Vec::new();
            for i in 0..60 {
                for h in [0.3, 0.794, 1.637] {
                    v.blobs(i, h, &mut out, &mut Vec::new());
                    assert_eq!(
                        out,
                        v.blobs_reference(i, h),
                        "trial {trial}, robot {i}, range {h}"
                    );
                }
            }
        }
    }

    #[test]
    fn led_names_read_back() {
        for c in Led::ALL {
            assert_eq!(Led::from_name(c.name()), Some(c));
        }
        assert_eq!(Led::from_name("purple"), None);
    }
}
