//! The world's fast paths, by name: each a shortcut that must give the
//! bits of the plain way, switchable on its own, and counted each time it
//! is taken so that a test can tell that it ran. docs/FASTPATHS.md gives,
//! for each, its invariant, its gate, its counter and its test.
//!
//! All on is the default; all off ([`FastPaths::NONE`]) is the plain
//! stepping every other combination is tested against: brute-force
//! sensing and contacts, every robot stepped every tick, every message
//! counted.

/// One fast path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum FastPath {
    /// The neighbourhood scan (obstacle test, crowding) reads the grid
    /// cells around the robot, not every robot.
    ScanGrid = 0,
    /// The obstacle test casts rays only against the robots in front
    /// within the obstacle reach that the scan gathered.
    ScanFront,
    /// No robot in front within reach and no wall near: no obstacle,
    /// without casting a ray.
    ScanClear,
    /// A robot whose last scan found room around it is not scanned again
    /// until the robots could have used up that room.
    ScanCoast,
    /// A robot in a grid cell that no site comes near reads grey on every
    /// ground sensor, from one load.
    GroundFarCell,
    /// A robot whose centre lies deeper in a site than its sensors reach
    /// has every sensor on that site.
    GroundInside,
    /// Stay messages are counted over the robots the grid gathers within
    /// range, nearest first, not over every robot.
    RabGrid,
    /// Senders nearer than the unblockable distance are counted without a
    /// line-of-sight test (robots are separated).
    RabUnblockable,
    /// A count stops at the limit its decision needs.
    RabLimit,
    /// A robot's kept count is reused while no change stamp around it is
    /// newer than the count.
    CountReuse,
    /// The newest stamps around a cell are read once per tick and kept.
    StampMemo,
    /// A robot whose wheels were still and that nothing disturbed is told
    /// so ([`crate::control::Io::disturbed`]).
    Undisturbed,
    /// A quiet robot is not stepped until its quiet ends.
    Quiescence,
    /// Serial stepping visits only the robots due, from a calendar of
    /// quiet robots' wake ticks.
    Calendar,
    /// Only a robot whose scan found another close enough to touch, or
    /// that did not scan, enters contact resolution when it moves.
    ContactsCrowded,
    /// Contacts are searched through the grid, not against every robot.
    ContactsGrid,
    /// The light sensor tests for occlusion only the robots the grid
    /// gathers near the low part of the ray, not every robot.
    LightGrid,
    /// The camera looks at the robots the grid gathers within its range,
    /// not every robot, without an occlusion test (none can occlude).
    CameraGrid,
    /// A moving robot whose controller promised its command while its
    /// sensors read clear is not stepped until its promise ends or a
    /// sensor might no longer read clear.
    Cruise,
    /// A kept count that reached its limit among unblockable senders holds
    /// while neither they nor the receiver changed, whatever changed
    /// around them: reused, and a quiet subscribed to the neighbourhood
    /// goes on.
    CountAnchors,
}

/// Every fast path, in order.
pub const ALL_PATHS: [FastPath; 20] = [
    FastPath::ScanGrid,
    FastPath::ScanFront,
    FastPath::ScanClear,
    FastPath::ScanCoast,
    FastPath::GroundFarCell,
    FastPath::GroundInside,
    FastPath::RabGrid,
    FastPath::RabUnblockable,
    FastPath::RabLimit,
    FastPath::CountReuse,
    FastPath::StampMemo,
    FastPath::Undisturbed,
    FastPath::Quiescence,
    FastPath::Calendar,
    FastPath::ContactsCrowded,
    FastPath::ContactsGrid,
    FastPath::LightGrid,
    FastPath::CameraGrid,
    FastPath::Cruise,
    FastPath::CountAnchors,
];

impl FastPath {
    /// The path's name, as docs/FASTPATHS.md and messages write it.
    pub fn name(self) -> &'static str {
        match self {
            FastPath::ScanGrid => "scan-grid",
            FastPath::ScanFront => "scan-front",
            FastPath::ScanClear => "scan-clear",
            FastPath::ScanCoast => "scan-coast",
            FastPath::GroundFarCell => "ground-far-cell",
            FastPath::GroundInside => "ground-inside",
            FastPath::RabGrid => "rab-grid",
            FastPath::RabUnblockable => "rab-unblockable",
            FastPath::RabLimit => "rab-limit",
            FastPath::CountReuse => "count-reuse",
            FastPath::StampMemo => "stamp-memo",
            FastPath::Undisturbed => "undisturbed",
            FastPath::Quiescence => "quiescence",
            FastPath::Calendar => "calendar",
            FastPath::ContactsCrowded => "contacts-crowded",
            FastPath::ContactsGrid => "contacts-grid",
            FastPath::LightGrid => "light-grid",
            FastPath::CameraGrid => "camera-grid",
            FastPath::Cruise => "cruise",
            FastPath::CountAnchors => "count-anchors",
        }
    }

    /// The path named `name`.
    pub fn from_name(name: &str) -> Option<FastPath> {
        ALL_PATHS.into_iter().find(|p| p.name() == name)
    }
}

/// A set of fast paths.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FastPaths(u32);

impl FastPaths {
    /// Every path: the default stepping.
    pub const ALL: FastPaths = FastPaths((1 << ALL_PATHS.len()) - 1);
    /// No path: the plain stepping.
    pub const NONE: FastPaths = FastPaths(0);

    /// Whether `path` is on.
    #[inline(always)]
    pub fn has(self, path: FastPath) -> bool {
        self.0 & (1 << path as u32) != 0
    }

    /// The set with `path` on or off.
    #[must_use]
    pub fn with(self, path: FastPath, on: bool) -> FastPaths {
        if on {
            FastPaths(self.0 | 1 << path as u32)
        } else {
            FastPaths(self.0 & !(1 << path as u32))
        }
    }

    /// The paths of `paths`.
    pub fn of(paths: &[FastPath]) -> FastPaths {
        paths
            .iter()
            .fold(FastPaths::NONE, |set, &p| set.with(p, true))
    }

    /// The paths on, in order.
    pub fn list(self) -> Vec<FastPath> {
        ALL_PATHS.into_iter().filter(|&p| self.has(p)).collect()
    }
}

impl Default for FastPaths {
    fn default() -> FastPaths {
        FastPaths::ALL
    }
}

/// Whether this build counts the fast paths taken: with the `counters`
/// feature (roost-core's tests turn it on), and in roost-core's unit tests.
/// Counting costs an instruction or two on the hottest paths of every
/// robot-tick, so other builds leave it out.
pub const COUNTING: bool = cfg!(any(test, feature = "counters"));

/// The paths a [`Counters`] holds counts of: none in a build that does not
/// count, so that the per-tick scratch the world moves and merges is small.
const COUNTED: usize = if COUNTING { ALL_PATHS.len() } else { 0 };

/// How often each fast path was taken (always 0 in a build that does not
/// count, [`COUNTING`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters([u64; COUNTED]);

impl Counters {
    /// Counts one use of `path`.
    #[inline(always)]
    pub(crate) fn hit(&mut self, path: FastPath) {
        if COUNTING {
            self.0[path as usize] += 1;
        }
    }

    /// Counts `n` uses of `path`.
    #[inline(always)]
    pub(crate) fn add(&mut self, path: FastPath, n: u64) {
        if COUNTING {
            self.0[path as usize] += n;
        }
    }

    /// How often `path` was taken.
    pub fn get(&self, path: FastPath) -> u64 {
        if COUNTING {
            self.0[path as usize]
        } else {
            0
        }
    }

    /// Adds another set of counts.
    pub fn absorb(&mut self, other: &Counters) {
        for (a, b) in self.0.iter_mut().zip(other.0) {
            *a += b;
        }
    }

    /// Takes the counts, leaving zeros.
    pub(crate) fn take(&mut self) -> Counters {
        std::mem::take(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_sets_hold_what_they_were_given() {
        for p in ALL_PATHS {
            assert_eq!(FastPath::from_name(p.name()), Some(p));
            assert!(FastPaths::ALL.has(p) && !FastPaths::NONE.has(p));
            assert_eq!(FastPaths::NONE.with(p, true).list(), vec![p]);
            assert!(!FastPaths::ALL.with(p, false).has(p));
        }
        assert_eq!(FastPaths::of(&ALL_PATHS), FastPaths::ALL);
    }
}
