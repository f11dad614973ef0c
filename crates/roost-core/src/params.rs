//! Model parameters: the robot, the range-and-bearing channel and the
//! controller, each a plain struct with a documented unit and default.
//!
//! A *profile* (docs/MODEL.md §8) is a named value of [`Params`], never a code path:
//! [`Params::paper`] and [`Params::argos_2018`] differ only in field values,
//! and every field can be overridden from a scenario file or a sweep axis.
//!
//! Each field's doc gives its unit, its valid range and its default;
//! [`crate::Scenario::validate`] refuses a value outside the range, naming
//! the field, the value and the range.

use serde::{Deserialize, Serialize};

/// One simulated tick, in seconds (docs/MODEL.md: 10 ticks per simulated second).
pub const TICK_SECONDS: f64 = 0.1;

/// The named parameter sets of docs/MODEL.md §8.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Profile {
    /// The paper's text (default).
    #[serde(rename = "paper")]
    Paper,
    /// The authors' public ARGoS code of 2018.
    #[serde(rename = "argos-2018")]
    Argos2018,
}

impl Profile {
    /// Every profile, in the order the CLI lists them.
    pub const ALL: [Profile; 2] = [Profile::Paper, Profile::Argos2018];

    /// The name used on the command line, in files and in the store.
    pub fn name(self) -> &'static str {
        match self {
            Profile::Paper => "paper",
            Profile::Argos2018 => "argos-2018",
        }
    }

    /// Parses a profile name as written by [`Profile::name`].
    pub fn from_name(name: &str) -> Option<Profile> {
        Profile::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The full parameter set of this profile.
    pub fn params(self) -> Params {
        match self {
            Profile::Paper => Params::paper(),
            Profile::Argos2018 => Params::argos_2018(),
        }
    }
}

impl std::fmt::Display for Profile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The foot-bot's body, drive and sensors (docs/MODEL.md §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// Body radius, m, in (0, 1]. Default 0.085036758.
    pub body_radius: f64,
    /// Distance between the wheels, m, in (0, 1]. Default 0.14.
    pub wheel_distance: f64,
    /// Wheel speed when cruising and when turning in place, m/s, in
    /// (0, 10]. Default 0.10.
    pub wheel_speed: f64,
    /// Proximity ray length beyond the body edge, m, in (0, 1]. Default 0.10.
    pub proximity_range: f64,
    /// A front ray reading above this value is an obstacle, in [0, 1].
    /// Default 0.5.
    pub obstacle_threshold: f64,
    /// Ground sensor offsets in the body frame (x forward, y left), m.
    /// Each must lie strictly inside the body disc. Default (±0.063, ±0.0116).
    pub ground_sensors: [[f64; 2]; 4],
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            body_radius: 0.085036758,
            wheel_distance: 0.14,
            wheel_speed: 0.10,
            proximity_range: 0.10,
            obstacle_threshold: 0.5,
            ground_sensors: [
                [0.063, 0.0116],
                [-0.063, 0.0116],
                [-0.063, -0.0116],
                [0.063, -0.0116],
            ],
        }
    }
}

impl RobotParams {
    /// Distance travelled per tick when cruising, m (1 cm by default).
    pub fn step_length(&self) -> f64 {
        self.wheel_speed * TICK_SECONDS
    }

    /// Heading change per tick when turning in place, rad (0.142857 by default).
    pub fn turn_per_tick(&self) -> f64 {
        2.0 * self.wheel_speed / self.wheel_distance * TICK_SECONDS
    }
}

/// The range-and-bearing channel (docs/MODEL.md §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RabParams {
    /// Reception range between robot centres, m, in [0, 100]. Default 1.0
    /// (the authors' setting; ARGoS's default would be 3 m).
    pub range: f64,
    /// Whether a third robot's body on the segment between two robots blocks
    /// their messages. Default true.
    pub line_of_sight: bool,
    /// Standard deviation of the multiplicative noise on the measured
    /// distance (relative, dimensionless); a message whose noisy distance
    /// exceeds the range is lost. In [0, 10]. Default 0.
    pub distance_noise: f64,
    /// Probability that a message is dropped, per message per tick, in
    /// [0, 1]. Default 0.
    pub packet_drop: f64,
    /// Which robots a receiver counts as its neighbours n. Default
    /// `stay`: those that broadcast Stay.
    #[serde(skip_serializing_if = "RabCounted::is_stay")]
    pub counted: RabCounted,
}

impl Default for RabParams {
    fn default() -> Self {
        RabParams {
            range: 1.0,
            line_of_sight: true,
            distance_noise: 0.0,
            packet_drop: 0.0,
            counted: RabCounted::Stay,
        }
    }
}

/// Which received messages a robot counts as neighbours (docs/MODEL.md
/// §8.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RabCounted {
    /// The messages of robots that broadcast Stay (the paper, and the
    /// authors' code up to September 2018, a706ebd).
    #[serde(rename = "stay")]
    Stay,
    /// Every robot in range and in sight, whatever it broadcasts: the
    /// authors' code from 407593e (November 2018) to fa256f8 (April 2019),
    /// where both branches of `CountNeighbours`' state test increment the
    /// count.
    #[serde(rename = "every-robot")]
    EveryRobot,
    /// The messages of robots that broadcast Stay and are informed (in an
    /// informed group): the authors' code at a1c87d3 (20 April 2019),
    /// whose `CountNeighbours` counts a message only with `Data[0] ==
    /// STATE_STAY` and `Data[1] == 1`, the informed robots' flag.
    #[serde(rename = "informed-stay")]
    InformedStay,
}

impl RabCounted {
    /// The default, left out of a scenario's canonical text so that
    /// scenarios written before the field existed keep their identity.
    pub fn is_stay(&self) -> bool {
        *self == RabCounted::Stay
    }
}

/// How a robot reacts to an obstacle in front (docs/MODEL.md §3 and §8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", deny_unknown_fields)]
pub enum ObstacleReaction {
    /// Stop, turn in place by an angle uniform in [0, pi] in a random
    /// direction, re-check (the paper).
    #[serde(rename = "random-turn")]
    RandomTurn,
    /// Turn counter-clockwise in place for a uniform number of ticks in
    /// `min_ticks..=max_ticks` with control suspended, re-check (the
    /// authors' code: 10..=29).
    #[serde(rename = "timed-ccw")]
    TimedCcw {
        /// Shortest turn, ticks, in 0..=10^6.
        min_ticks: u32,
        /// Longest turn, ticks, in max(1, min_ticks)..=10^6.
        max_ticks: u32,
    },
}

/// How a drawn random-walk turn angle becomes a number of turning ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TurnExecution {
    /// round(|theta| / turn_per_tick): the drawn angle (the paper).
    #[serde(rename = "exact")]
    Exact,
    /// trunc(rint(40 |theta|) / pi) ticks: about 1.82 × the drawn angle
    /// (the authors' code).
    #[serde(rename = "argos-2018")]
    Argos2018,
}

/// When a robot perceives a site from its four ground sensors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Perception {
    /// All four sensors off-grey, on the same site (the paper).
    #[serde(rename = "all-sensors")]
    AllSensors,
    /// Any sensor off-grey (the authors' code).
    #[serde(rename = "any-sensor")]
    AnySensor,
}

/// What the random walk does while the robot is over an acceptable site.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum OverSiteWalk {
    /// Steps and turns go on as anywhere else (the paper).
    #[serde(rename = "continue")]
    Continue,
    /// No motion command at all: no obstacle test, the wheels keep their
    /// last command (a robot that was turning keeps turning) and the step
    /// counter is frozen; only the P_stay draws run (the authors' code).
    #[serde(rename = "hold-command")]
    HoldCommand,
}

/// Where the walk-in budget B comes from. It is reset on every
/// random-walk tick off a site (and starts at `walk_in_max`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum WalkInLimit {
    /// B = `walk_in_max` (the paper's "limited time").
    #[serde(rename = "fixed")]
    Fixed,
    /// B = `step_ticks`: the authors' code overwrites its walk-in setting
    /// with the straight-step length on every tick off a site, so only a
    /// robot that joins before ever leaving a site uses `walk_in_max`.
    #[serde(rename = "step-length")]
    StepLength,
}

/// The random walk's exploration strategy (docs/MODEL.md §3.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Walk {
    /// Straight steps of `step_ticks`, turns from a wrapped Cauchy
    /// distribution of `cauchy_rho` (the paper).
    #[default]
    #[serde(rename = "wrapped-cauchy")]
    WrappedCauchy,
    /// Straight steps of `step_ticks`, turns from a wrapped normal
    /// distribution of standard deviation `walk_sigma`.
    #[serde(rename = "correlated")]
    Correlated,
    /// Straight steps of power-law length, P(l) ∝ l^(−`levy_mu`) for
    /// `step_ticks` ≤ l ≤ `levy_max_ticks`, turns uniform.
    #[serde(rename = "levy")]
    Levy,
}

impl Walk {
    /// Whether it is the default (left out of the canonical text).
    pub fn is_default(&self) -> bool {
        *self == Walk::default()
    }
}

/// The default of [`ControllerParams::walk_sigma`].
pub const DEFAULT_WALK_SIGMA: f64 = 0.5;
/// The default of [`ControllerParams::levy_mu`].
pub const DEFAULT_LEVY_MU: f64 = 2.0;
/// The default of [`ControllerParams::levy_max_ticks`].
pub const DEFAULT_LEVY_MAX_TICKS: u32 = 10_000;

fn is_default_walk_sigma(v: &f64) -> bool {
    v.to_bits() == DEFAULT_WALK_SIGMA.to_bits()
}

fn is_default_levy_mu(v: &f64) -> bool {
    v.to_bits() == DEFAULT_LEVY_MU.to_bits()
}

fn is_default_levy_max_ticks(v: &u32) -> bool {
    *v == DEFAULT_LEVY_MAX_TICKS
}

/// What restarts the random walk's straight step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StepCounter {
    /// A new full step after each obstacle avoidance and each return to
    /// random walk from Stay or Leave (the paper).
    #[serde(rename = "restart")]
    Restart,
    /// One counter of forward ticks that nothing restarts but the end of a
    /// step (the authors' code).
    #[serde(rename = "forward-only")]
    ForwardOnly,
}

/// What an informed robot does over a site whose kind it rejects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RejectedSite {
    /// It walks on as if the floor were grey (the paper).
    #[serde(rename = "ignore")]
    Ignore,
    /// It draws P_stay as over an acceptable site (so the random walk's
    /// over-site rule applies) and, on success, enters Leave (the
    /// authors' code).
    #[serde(rename = "draw-and-leave")]
    DrawAndLeave,
}

/// The tick on which a random-walk turn has run its ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TurnEnd {
    /// The next straight step starts on that tick (the paper).
    #[serde(rename = "immediate")]
    Immediate,
    /// No command that tick: the wheels keep turning, so every turn lasts
    /// one tick longer than computed (the authors' code).
    #[serde(rename = "idle")]
    Idle,
}

/// The probabilistic finite-state controller (docs/MODEL.md §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerParams {
    /// Length of a random-walk straight step, ticks, in 1..=10^7. Default 50.
    pub step_ticks: u32,
    /// rho of the wrapped Cauchy turn distribution, in [0, 1). Default 0.5.
    pub cauchy_rho: f64,
    /// How a drawn turn angle is executed. Default `exact`.
    pub turn_execution: TurnExecution,
    /// Obstacle reaction. Both suspend the controller until the turn is
    /// over. Default `random-turn`.
    pub obstacle: ObstacleReaction,
    /// When a site is perceived. Default `all-sensors`.
    pub perception: Perception,
    /// Random walk over an acceptable site. Default `continue`.
    pub over_site_walk: OverSiteWalk,
    /// The join and leave law. Default `exponential`, whose constants are
    /// `stay_base`, `stay_gain`, `a` and `b`.
    #[serde(skip_serializing_if = "Law::is_exponential")]
    pub law: Law,
    /// P_stay = stay_base + stay_gain (1 − e^(−a n)): base, in [0, 1].
    /// Default 0.03.
    pub stay_base: f64,
    /// P_stay gain, ≥ 0 with stay_base + stay_gain ≤ 1. Default 0.48.
    pub stay_gain: f64,
    /// a in P_stay, per robot, in [0, 100]. Default 2.6.
    pub a: f64,
    /// b in P_leave = e^(−b n), per robot, in [0, 100]. Default 2.2.
    pub b: f64,
    /// Ticks between P_stay draws over an acceptable site, in 1..=10^6.
    /// Default 20.
    pub stay_period: u32,
    /// Ticks between P_leave draws while standing, in 1..=10^6. Default 20.
    pub leave_period: u32,
    /// Cap on n, the count of Stay messages; `None` (written `"none"` in
    /// files) for no cap; a cap is in 0..=10^6. Default 12.
    #[serde(with = "n_cap_serde")]
    pub n_cap: Option<u32>,
    /// Minimum walk-in before the robot may stop, ticks, at most
    /// `walk_in_max`. Default 40.
    pub walk_in_min: u32,
    /// Walk-in budget B, ticks, with `walk_in_limit = "fixed"`, and the
    /// budget of a robot that joins before it was ever off a site, in
    /// walk_in_min..=10^7. Default 500.
    pub walk_in_max: u32,
    /// Longest right turn at the site border during walk-in, ticks, in
    /// 0..=10^6. Default 20.
    pub border_turn_max: u32,
    /// On every walk-in tick with a sensor on grey (after `walk_in_min`)
    /// the budget becomes floor(factor × ticks walked); in (0, 100].
    /// Default 1.5, i.e. B = w + floor(w / 2).
    pub border_budget_factor: f64,
    /// Where the walk-in budget comes from. Default `fixed`.
    pub walk_in_limit: WalkInLimit,
    /// What restarts the straight step. Default `restart`.
    pub step_counter: StepCounter,
    /// An informed robot over a rejected site. Default `ignore`.
    pub rejected_site: RejectedSite,
    /// The tick a random turn ends. Default `immediate`.
    pub turn_end: TurnEnd,
    /// Standard deviation of Gaussian noise added to each ground reading
    /// before the site test (not in the grey test of the walk-in), reading
    /// units, in [0, 1]. Default 0 in both profiles: the authors' controller calls
    /// ARGoS's `Gaussian(0, 0.05)`, whose first argument is the standard
    /// deviation, so it adds a constant 0.05 and its site test is exact.
    pub ground_noise: f64,
    /// A (noisy) reading within this distance of a site's reading is that
    /// site; in (0, 0.5] (0.5 would make grey a site). Default 0.09, the
    /// authors' threshold.
    pub ground_tolerance: f64,
    /// The random walk's exploration strategy. Default `wrapped-cauchy`.
    /// (This and the walk parameters below are left out of a scenario's
    /// canonical text at their defaults, so hashes made before they
    /// existed hold.)
    #[serde(skip_serializing_if = "Walk::is_default")]
    pub walk: Walk,
    /// Standard deviation of the correlated walk's turn, rad, in (0, 10].
    /// Default 0.5.
    #[serde(skip_serializing_if = "is_default_walk_sigma")]
    pub walk_sigma: f64,
    /// Exponent μ of the Lévy walk's step lengths, in (1, 3]. Default 2.
    #[serde(skip_serializing_if = "is_default_levy_mu")]
    pub levy_mu: f64,
    /// Longest Lévy step, ticks, in step_ticks..=10^7. Default 10,000.
    #[serde(skip_serializing_if = "is_default_levy_max_ticks")]
    pub levy_max_ticks: u32,
}

impl Default for ControllerParams {
    fn default() -> Self {
        ControllerParams {
            step_ticks: 50,
            cauchy_rho: 0.5,
            walk: Walk::WrappedCauchy,
            walk_sigma: DEFAULT_WALK_SIGMA,
            levy_mu: DEFAULT_LEVY_MU,
            levy_max_ticks: DEFAULT_LEVY_MAX_TICKS,
            turn_execution: TurnExecution::Exact,
            obstacle: ObstacleReaction::RandomTurn,
            perception: Perception::AllSensors,
            over_site_walk: OverSiteWalk::Continue,
            law: Law::Exponential,
            stay_base: 0.03,
            stay_gain: 0.48,
            a: 2.6,
            b: 2.2,
            stay_period: 20,
            leave_period: 20,
            n_cap: Some(12),
            walk_in_min: 40,
            walk_in_max: 500,
            border_turn_max: 20,
            border_budget_factor: 1.5,
            walk_in_limit: WalkInLimit::Fixed,
            step_counter: StepCounter::Restart,
            rejected_site: RejectedSite::Ignore,
            turn_end: TurnEnd::Immediate,
            ground_noise: 0.0,
            ground_tolerance: 0.09,
        }
    }
}

impl ControllerParams {
    /// P_stay for n Stay messages (n already capped).
    pub fn p_stay(&self, n: u32) -> f64 {
        match self.law {
            Law::Exponential => {
                self.stay_base + self.stay_gain * (1.0 - libm::exp(-self.a * f64::from(n)))
            }
            Law::CorrellMartinoli => CORRELL_MARTINOLI_STAY[cm_index(n)],
            Law::Campo { .. } | Law::RememberedTable { .. } | Law::RememberedBand { .. } => 1.0,
        }
    }

    /// P_leave for n Stay messages (n already capped); under the laws that
    /// remember a count, that of the robots outside their scope.
    pub fn p_leave(&self, n: u32) -> f64 {
        match self.law {
            Law::Exponential | Law::RememberedTable { .. } | Law::RememberedBand { .. } => {
                libm::exp(-self.b * f64::from(n))
            }
            Law::CorrellMartinoli => CORRELL_MARTINOLI_LEAVE[cm_index(n)],
            Law::Campo {
                theta,
                rho,
                s,
                integer,
            } => {
                let q = if integer {
                    f64::from(n / s)
                } else {
                    f64::from(n) / f64::from(s)
                };
                theta / (1.0 + rho * q * q)
            }
        }
    }

    /// P_leave of a robot inside the scope of a law that remembers a count
    /// ([`Law::remembers`]), for n Stay messages (n already capped) and the
    /// count x it remembers (−1: none yet, as the code's initial value).
    /// The laws' arithmetic is the code's: n unsigned, x an `int`.
    pub fn p_leave_remembering(&self, n: u32, x: i32) -> f64 {
        match self.law {
            Law::RememberedTable { .. } => {
                // `n == X - d || n == X + d` for d = 0..7, in the code's
                // unsigned comparison: a negative X − d matches no n.
                let d = (i64::from(n) - i64::from(x)).unsigned_abs();
                REMEMBERED_TABLE_LEAVE[(d as usize).min(REMEMBERED_TABLE_LEAVE.len() - 1)]
            }
            Law::RememberedBand { k, .. } => {
                // `Exp(-b * (K - Abs(n - X)))`: n − X and K − |…| in
                // unsigned 32-bit integers (`Abs` of an unsigned is itself).
                let e = k.wrapping_sub(n.wrapping_sub(x as u32));
                libm::exp(-self.b * f64::from(e)).min(1.0)
            }
            _ => self.p_leave(n),
        }
    }

    /// Whether P_stay(n) and every P_stay beyond it equal P_stay(n − 1),
    /// so that a table of the law may end before n.
    pub fn stay_settled(&self, n: u32) -> bool {
        match self.law {
            Law::Exponential => self.a == 0.0 || libm::exp(-self.a * f64::from(n - 1)) == 0.0,
            Law::CorrellMartinoli => n as usize >= CORRELL_MARTINOLI_STAY.len(),
            Law::Campo { .. } | Law::RememberedTable { .. } | Law::RememberedBand { .. } => true,
        }
    }

    /// The same for P_leave.
    pub fn leave_settled(&self, n: u32) -> bool {
        match self.law {
            Law::Exponential | Law::RememberedTable { .. } | Law::RememberedBand { .. } => {
                self.b == 0.0 || libm::exp(-self.b * f64::from(n - 1)) == 0.0
            }
            Law::CorrellMartinoli => n as usize >= CORRELL_MARTINOLI_LEAVE.len(),
            Law::Campo { theta, rho, .. } => theta == 0.0 || rho == 0.0,
        }
    }

    /// n after the cap.
    pub fn capped(&self, n: u32) -> u32 {
        self.n_cap.map_or(n, |cap| n.min(cap))
    }
}

/// The join and leave laws of the authors' controller (docs/MODEL.md §3.5,
/// §3.8 and §8.1). n is the number of neighbours, the robot itself
/// excluded, after `n_cap`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", deny_unknown_fields)]
pub enum Law {
    /// P_stay = stay_base + stay_gain (1 − e^(−a n)), P_leave = e^(−b n):
    /// the paper, and the authors' rule 2.
    #[serde(rename = "exponential")]
    Exponential,
    /// The authors' rule 3 (after Correll and Martinoli), June to July
    /// 2018: P_stay = 0.03, 0.42, 0.5, 0.51, 0.51 and P_leave = 1, 0.02,
    /// 0.00236, 0.0014, 0.000766 for n = 0, 1, 2, 3 and ≥ 4.
    #[serde(rename = "correll-martinoli")]
    CorrellMartinoli,
    /// The authors' rule 4 (after Campo et al.), November 2018:
    /// P_stay = 1, P_leave = θ / (1 + ρ (n/S)²).
    #[serde(rename = "campo")]
    Campo {
        /// θ, in [0, 1] (407593e: 0.01).
        theta: f64,
        /// ρ, in [0, 10^9] (407593e: 1,667).
        rho: f64,
        /// S, the template's `countMaxNeighbors`, in 1..=10^6 (407593e: 6).
        s: u32,
        /// n/S in integers, as 407593e and 85cb6d7 compute it (an `int`
        /// divisor), or in reals, as from 1fdd25e.
        integer: bool,
    },
    /// The authors' rule 2 as a table, January to February 2019 (9f14223
    /// … 7433fcc): P_stay = 1; a robot in `scope` leaves with
    /// [`REMEMBERED_TABLE_LEAVE`]\[|n − X|\] (1 beyond the table), where
    /// X is the n it heard at its first P_stay draw of the run (the code
    /// resets it only in a function it never calls); the others leave
    /// with e^(−b n).
    #[serde(rename = "remembered-table")]
    RememberedTable {
        /// Which robots use the table.
        scope: MemoryScope,
    },
    /// The authors' rule 5, February to April 2019 (5229c9e … a1c87d3):
    /// P_stay = 1; a robot in `scope` leaves with min(1, e^(−b (K −
    /// |n − X|))) in the code's unsigned arithmetic (e^(−b (K + X − n))
    /// below X, 0 above X + K), where X is the n it heard at its P_stay
    /// draw (or at the end of its walk-in) since it last left; the others
    /// leave with e^(−b n).
    #[serde(rename = "remembered-band")]
    RememberedBand {
        /// K, in 0..=10^6 (5229c9e: 6; 2425be3: 15).
        k: u32,
        /// Which robots use the band.
        scope: MemoryScope,
        /// When X is taken (default: at the P_stay draw).
        #[serde(default, skip_serializing_if = "RememberAt::is_join")]
        at: RememberAt,
        /// An uninformed robot that hears no one leaves at its draw
        /// (a1c87d3's `if (n > 0) … else return 1`). Default false.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        lone_leaves: bool,
    },
}

/// When a robot of [`Law::RememberedBand`] takes the count it remembers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum RememberAt {
    /// At its P_stay draw (5229c9e … 3e7c3be).
    #[default]
    #[serde(rename = "join")]
    Join,
    /// At the first P_leave draw after its walk-in, which then keeps it
    /// whatever it draws (0ffdb08 … a1c87d3, where a robot joins on
    /// arrival and the draw at the walk-in's end is the join's).
    #[serde(rename = "walk-in-end")]
    WalkInEnd,
}

impl RememberAt {
    fn is_join(&self) -> bool {
        *self == RememberAt::Join
    }
}

/// Which robots a law that remembers a count applies to; the rest leave
/// with e^(−b n). Informed means in an informed group.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MemoryScope {
    /// The uninformed robots, in a run that has informed robots (in a run
    /// without, none): `value >= numInformedRobot && numInformedRobot > 0`
    /// (9f14223, 63983bf, 5229c9e).
    #[serde(rename = "uninformed-if-informed")]
    UninformedIfInformed,
    /// The uninformed robots (db211c3, 22937ef).
    #[serde(rename = "uninformed")]
    Uninformed,
    /// Every robot (7433fcc, 2425be3 … 3e7c3be).
    #[serde(rename = "all")]
    All,
}

impl Law {
    /// The default, left out of a scenario's canonical text so that
    /// scenarios written before the field existed keep their identity.
    pub fn is_exponential(&self) -> bool {
        *self == Law::Exponential
    }

    /// Whether P_leave depends on a count the robot remembers, and which
    /// robots it applies to; `None` for the laws of n alone.
    pub fn remembers(&self) -> Option<MemoryScope> {
        match *self {
            Law::RememberedTable { scope } | Law::RememberedBand { scope, .. } => Some(scope),
            _ => None,
        }
    }

    /// Whether the remembered count is forgotten when the robot leaves.
    pub fn forgets_on_leave(&self) -> bool {
        matches!(self, Law::RememberedBand { .. })
    }

    /// Whether a lone uninformed robot leaves at its draw
    /// ([`Law::RememberedBand`]'s `lone_leaves`).
    pub fn lone_leaves(&self) -> bool {
        matches!(
            self,
            Law::RememberedBand {
                lone_leaves: true,
                ..
            }
        )
    }

    /// When the remembered count is taken (`None`: nothing is remembered).
    pub fn remembers_at(&self) -> Option<RememberAt> {
        match *self {
            Law::RememberedTable { .. } => Some(RememberAt::Join),
            Law::RememberedBand { at, .. } => Some(at),
            _ => None,
        }
    }
}

/// Rule 2's table of January 2019 (9f14223), P_leave by |n − X| for
/// 0 … 7 (7 and beyond: 1). Its entries are e^(−2.2 (7 − d)) but for
/// d = 1, which is e^(−2.2 · 7), as written.
pub const REMEMBERED_TABLE_LEAVE: [f64; 8] = [
    0.0,
    0.000_000_205_1,
    0.000_016_701_7,
    0.000_150_733_1,
    0.001_360_368,
    0.012_277_339_9,
    0.110_803_158_4,
    1.0,
];

/// Rule 3's P_stay by n (the last entry for every larger n).
pub const CORRELL_MARTINOLI_STAY: [f64; 5] = [0.03, 0.42, 0.5, 0.51, 0.51];
/// Rule 3's P_leave by n.
pub const CORRELL_MARTINOLI_LEAVE: [f64; 5] = [1.0, 0.02, 0.00236, 0.0014, 0.000766];

fn cm_index(n: u32) -> usize {
    (n as usize).min(CORRELL_MARTINOLI_STAY.len() - 1)
}

/// `n_cap` in files: an integer, or the string "none" (TOML has no null).
mod n_cap_serde {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(cap: &Option<u32>, s: S) -> Result<S::Ok, S::Error> {
        match cap {
            Some(n) => s.serialize_u32(*n),
            None => s.serialize_str("none"),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
        // Any integer or any string is taken, so that a value out of range
        // gets this message rather than serde's "did not match any variant".
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Count(i64),
            Word(String),
        }
        const EXPECTED: &str = "a count of messages in 0..=4294967295, or \"none\" for no cap";
        match Raw::deserialize(d).map_err(|_| serde::de::Error::custom(EXPECTED))? {
            Raw::Count(n) => u32::try_from(n)
                .map(Some)
                .map_err(|_| serde::de::Error::custom(EXPECTED)),
            Raw::Word(w) if w == "none" => Ok(None),
            Raw::Word(_) => Err(serde::de::Error::custom(EXPECTED)),
        }
    }
}

/// Where robots start (docs/MODEL.md §4 and §8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", deny_unknown_fields)]
pub enum StartArea {
    /// Uniform in the arena disc (the paper).
    #[serde(rename = "disc")]
    Disc,
    /// Centres uniform in the square |x|, |y| ≤ half_side, m (the authors'
    /// code; the square is not shrunk by the body radius).
    #[serde(rename = "square")]
    Square {
        /// Half the side of the square, m.
        half_side: f64,
    },
    /// Centres uniform in the rectangle [x_min, x_max] × [y_min, y_max], m,
    /// as ARGoS's `distribute` with `method="uniform"` places them
    /// (flocking.argos: (4, 4) to (5, 5)); it must lie in the arena.
    #[serde(rename = "rect")]
    Rect {
        /// Left edge, m.
        x_min: f64,
        /// Bottom edge, m.
        y_min: f64,
        /// Right edge, m.
        x_max: f64,
        /// Top edge, m.
        y_max: f64,
    },
}

/// The wall of a paper arena (docs/MODEL.md §5 and §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum WallLayout {
    /// The radius of Table 1, per arena (the paper).
    #[serde(rename = "table")]
    Table,
    /// The inner face of the authors' wall: 50 boxes 5 cm thick centred on
    /// the arena II radius, for every arena (the authors' code).
    #[serde(rename = "argos-2018")]
    Argos2018,
}

/// Where the robots of a paper arena start (docs/MODEL.md §5 and §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StartLayout {
    /// Uniform in the arena disc (the paper).
    #[serde(rename = "disc")]
    Disc,
    /// Centres uniform in the square of half side 2 / 4.3 / 6.2 m for
    /// N = 20 / 50 / 100 (the authors' run generator).
    #[serde(rename = "square")]
    Square,
}

/// How the paper's arenas are laid out: the two rows of docs/MODEL.md §8
/// that concern the arena rather than the robot. They apply to preset
/// arenas; a scenario file with its own wall and start area sets those.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LayoutParams {
    /// The wall. Default `table`.
    pub wall: WallLayout,
    /// The start area. Default `disc`.
    pub start: StartLayout,
}

impl Default for LayoutParams {
    fn default() -> Self {
        LayoutParams {
            wall: WallLayout::Table,
            start: StartLayout::Disc,
        }
    }
}

/// Everything that defines the model, apart from the arena and the swarm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// The robot.
    pub robot: RobotParams,
    /// The range-and-bearing channel.
    pub rab: RabParams,
    /// The controller.
    pub controller: ControllerParams,
    /// The layout of the paper's arenas.
    pub layout: LayoutParams,
}

impl Default for Params {
    fn default() -> Self {
        Params::paper()
    }
}

impl Params {
    /// The `paper` profile: the published text.
    pub fn paper() -> Params {
        Params {
            robot: RobotParams::default(),
            rab: RabParams::default(),
            controller: ControllerParams::default(),
            layout: LayoutParams::default(),
        }
    }

    /// The `argos-2018` profile: the authors' public code (docs/MODEL.md §8).
    pub fn argos_2018() -> Params {
        let mut p = Params::paper();
        p.layout = LayoutParams {
            wall: WallLayout::Argos2018,
            start: StartLayout::Square,
        };
        let c = &mut p.controller;
        c.stay_period = 1;
        c.leave_period = 2;
        c.step_ticks = 1500;
        c.turn_execution = TurnExecution::Argos2018;
        c.obstacle = ObstacleReaction::TimedCcw {
            min_ticks: 10,
            max_ticks: 29,
        };
        c.perception = Perception::AnySensor;
        c.n_cap = None;
        c.walk_in_limit = WalkInLimit::StepLength;
        c.over_site_walk = OverSiteWalk::HoldCommand;
        c.step_counter = StepCounter::ForwardOnly;
        c.rejected_site = RejectedSite::DrawAndLeave;
        c.turn_end = TurnEnd::Idle;
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_stay_matches_spec_values() {
        let c = ControllerParams::default();
        assert!((c.p_stay(0) - 0.03).abs() < 1e-15);
        // 0.03 + 0.48 (1 - e^-2.6) = 0.03 + 0.48 * 0.925726...
        assert!((c.p_stay(1) - 0.474_348_5).abs() < 1e-6, "{}", c.p_stay(1));
        assert!((c.p_stay(12) - 0.51).abs() < 1e-12);
        assert_eq!(c.capped(40), 12);
    }

    #[test]
    fn the_authors_rules_3_and_4_give_their_codes_values() {
        // Rule 3 (footbot_aggregation.cpp at 6dab080, ComputeProba case 3):
        // `--n; if (n > 4) n = 4;` then pJoin[n] / pLeave[n].
        let cm = ControllerParams {
            law: Law::CorrellMartinoli,
            ..ControllerParams::default()
        };
        assert_eq!((cm.p_stay(0), cm.p_leave(0)), (0.03, 1.0));
        assert_eq!((cm.p_stay(2), cm.p_leave(2)), (0.5, 0.00236));
        assert_eq!((cm.p_stay(7), cm.p_leave(7)), (0.51, 0.000766));
        assert!(!cm.leave_settled(4) && cm.leave_settled(5));
        // Rule 4 at 407593e: `int S_local = countMaxNeighbors;` and
        // `theta / (1 + rho * (n / S_local) * (n / S_local))` with n
        // unsigned: n/S in integers. countMaxNeighbors = 6.
        let campo = |integer| ControllerParams {
            law: Law::Campo {
                theta: 0.01,
                rho: 1667.0,
                s: 6,
                integer,
            },
            ..ControllerParams::default()
        };
        let int = campo(true);
        assert_eq!(int.p_stay(0), 1.0);
        assert_eq!(int.p_leave(5), 0.01);
        assert_eq!(int.p_leave(6), 0.01 / 1668.0);
        assert_eq!(int.p_leave(13), 0.01 / (1.0 + 1667.0 * 4.0));
        // From 1fdd25e `double S_local`: real division.
        let real = campo(false);
        assert!((real.p_leave(3) - 0.01 / (1.0 + 1667.0 * 0.25)).abs() < 1e-18);
        assert!(real.stay_settled(1) && !real.leave_settled(500));
        // The default law keeps the exponential's values and is left out
        // of the canonical text.
        assert!(ControllerParams::default().law.is_exponential());
    }

    #[test]
    // The values are the code's, as printed (%.17g).
    #[allow(clippy::excessive_precision, clippy::unreadable_literal)]
    fn the_authors_2019_laws_give_their_codes_values() {
        // ComputeProba of 9f14223 (the table) and 5229c9e / 2425be3 (the
        // band with K = 6, b = 2.2 and K = 15, b = 0.7), compiled with
        // g++ from the code as written (`unsigned int n`, `int X`, the
        // result returned as a float) and printed: (X, n, table, band 6,
        // band 15). The float return is the only difference allowed.
        let traced: [(i32, u32, f64, f64, f64); 12] = [
            (
                -1,
                0,
                2.0509999387741118e-07,
                1.6701700587873347e-05,
                5.5451600928790867e-05,
            ),
            (-1, 5, 0.11080315709114075, 1.0, 0.0018363047856837511),
            (-1, 6, 1.0, 0.0, 0.0036978637799620628),
            (0, 0, 0.0, 1.850601165642729e-06, 2.7536449124454521e-05),
            (0, 13, 1.0, 0.0, 0.24659696221351624),
            (
                5,
                0,
                0.012277339585125446,
                3.0908189202483172e-11,
                8.3152872321079485e-07,
            ),
            (
                5,
                4,
                2.0509999387741118e-07,
                2.0505245856838883e-07,
                1.3674196452484466e-05,
            ),
            (5, 5, 0.0, 1.850601165642729e-06, 2.7536449124454521e-05),
            (
                5,
                7,
                1.6701700587873347e-05,
                0.0001507330744061619,
                0.00011166580952703953,
            ),
            (5, 11, 0.11080315709114075, 1.0, 0.0018363047856837511),
            (5, 12, 1.0, 0.0, 0.0036978637799620628),
            (5, 13, 1.0, 0.0, 0.0074465828947722912),
        ];
        let with = |law, b| ControllerParams {
            law,
            b,
            ..ControllerParams::default()
        };
        let scope = MemoryScope::All;
        let table = with(Law::RememberedTable { scope }, 2.2);
        let band6 = with(
            Law::RememberedBand {
                k: 6,
                scope,
                at: RememberAt::Join,
                lone_leaves: false,
            },
            2.2,
        );
        let band15 = with(
            Law::RememberedBand {
                k: 15,
                scope,
                at: RememberAt::Join,
                lone_leaves: false,
            },
            0.7,
        );
        let close = |ours: f64, theirs: f64| (ours - theirs).abs() <= 1e-7 * theirs;
        for (x, n, t, b6, b15) in traced {
            for (c, theirs) in [(&table, t), (&band6, b6), (&band15, b15)] {
                let ours = c.p_leave_remembering(n, x);
                assert!(
                    close(ours, theirs),
                    "{:?} X = {x}, n = {n}: {ours} against {theirs}",
                    c.law
                );
            }
        }
        // Outside the scope, and for P_stay: the exponential rule 2 with
        // P_stay = 1.
        assert!((band6.p_leave(3) - (-6.6f64).exp()).abs() < 1e-15);
        assert_eq!(table.p_stay(0), 1.0);
        assert!(table.law.remembers().is_some() && !table.law.forgets_on_leave());
        assert!(band6.law.forgets_on_leave());
        assert_eq!(Law::Exponential.remembers(), None);
    }

    #[test]
    fn p_leave_matches_spec_values() {
        let c = ControllerParams::default();
        assert_eq!(c.p_leave(0), 1.0);
        assert!((c.p_leave(1) - 0.110_803_2).abs() < 1e-6);
        assert!((c.p_leave(3) - (-6.6f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn turn_rate_is_one_point_four_rad_per_second() {
        let r = RobotParams::default();
        assert!((r.turn_per_tick() - 0.142_857_142_857).abs() < 1e-9);
        assert!((r.step_length() - 0.01).abs() < 1e-15);
    }

    #[test]
    fn argos_profile_differs_only_where_spec_says() {
        let a = Params::argos_2018();
        let p = Params::paper();
        assert_eq!(a.robot, p.robot);
        assert_eq!(a.rab, p.rab);
        assert_eq!(a.controller.a, p.controller.a);
        assert_eq!(a.controller.step_ticks, 1500);
        assert_eq!(a.controller.n_cap, None);
        assert_eq!(a.controller.stay_period, 1);
        assert_eq!(a.controller.leave_period, 2);
    }
}
