//! The two small vocabularies every stage of a tick shares: the controller
//! state a robot broadcasts, and the wheel command it gives. They live
//! apart from the controller so that sensing and physics depend on them,
//! not on the controller.

/// The broadcast controller state (docs/MODEL.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum State {
    /// Random walk with obstacle avoidance.
    #[default]
    RandomWalk = 0,
    /// Stay, walk-in included.
    Stay = 1,
    /// Leave the site.
    Leave = 2,
}

impl State {
    /// Short name for output.
    pub fn name(self) -> &'static str {
        match self {
            State::RandomWalk => "RW",
            State::Stay => "S",
            State::Leave => "L",
        }
    }
}

/// The wheel command in force during a tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum Motion {
    /// Both wheels stopped.
    #[default]
    Still = 0,
    /// Both wheels forward at cruise speed.
    Forward = 1,
    /// Turn counter-clockwise in place.
    TurnLeft = 2,
    /// Turn clockwise in place.
    TurnRight = 3,
    /// Any other pair of wheel speeds, given beside the command
    /// ([`crate::Command::wheels`]: left and right, m/s, ARGoS's
    /// `SetLinearVelocity` in m/s): the centre moves (left + right) / 2 ×
    /// 0.1 s along the heading the tick started with, and the heading turns
    /// by (right − left) / wheel distance × 0.1 s, as ARGoS's dynamics2d
    /// moves a foot-bot in one tick. The centre's speed may not exceed the
    /// cruise speed (the world refuses a faster command: sensing and
    /// contacts assume at most one step per tick). The speeds are kept
    /// apart, in single precision (10⁻⁸ of a speed is 10⁻¹⁰ m a tick), so
    /// that the command stays one byte in every robot's control slot.
    Wheels = 4,
}
