//! Scenarios: the arena, its sites, the swarm and the parameters of one run,
//! built from the paper's presets (docs/MODEL.md §5) or read from a versioned TOML
//! file, and validated once so that stepping can never fail.

use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;
use crate::params::{Params, Profile, StartArea, StartLayout, WallLayout};
use crate::registry::ControllerSpec;

/// The scenario file format this build reads and writes.
pub const SCENARIO_VERSION: u32 = 1;

/// Default run length, ticks (10,000 s).
pub const DEFAULT_TICKS: u64 = 100_000;

/// Default metric sampling period, ticks.
pub const DEFAULT_SAMPLE_EVERY: u64 = 100;

/// The largest swarm a scenario may have: 50 million robots, about 15 GiB
/// of memory at [`BYTES_PER_ROBOT`]. The binary also refuses a swarm that
/// needs more memory than the machine has (see `roost run`).
pub const MAX_ROBOTS: u32 = 50_000_000;

/// The longest run and sampling period a scenario may have, ticks (10^11 s
/// of simulated time): every tick count then fits the signed 64-bit
/// integers of TOML files and of the store.
pub const MAX_TICKS: u64 = 1_000_000_000_000;

/// An upper bound on the memory one robot of a [`crate::World`] needs,
/// bytes: its columns (poses, brain, broadcast state, control slot), its
/// share of the neighbour grid (at most 8 cells per robot) and of the
/// contact solver, and the scratch of the initial placement. Measured from
/// `World::heap_bytes` (312 bytes per robot at N = 1,000 in arena III;
/// a test keeps this bound above it).
pub const BYTES_PER_ROBOT: u64 = 320;

/// Memory a world needs regardless of its size (the grid's minimum of 4,096
/// cells and small buffers), bytes.
pub const BYTES_PER_WORLD: u64 = 1 << 20;

const GIB: f64 = (1u64 << 30) as f64;

/// A number as messages write it: plain decimals in the usual range,
/// scientific notation for huge and tiny values (`1e300`, not 301 digits).
pub fn number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// The paper's two floor colours: the default kinds of every arena
/// (docs/MODEL.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Colour {
    /// Black: ground sensors read 0. The paper's informed robots rest only here.
    Black,
    /// White: ground sensors read 1.
    White,
}

impl Colour {
    /// "black" or "white".
    pub fn name(self) -> &'static str {
        match self {
            Colour::Black => "black",
            Colour::White => "white",
        }
    }

    /// The ground-sensor reading of this colour.
    pub fn reading(self) -> f64 {
        match self {
            Colour::Black => 0.0,
            Colour::White => 1.0,
        }
    }

    /// This colour as a kind.
    pub fn kind(self) -> Kind {
        Kind {
            name: self.name().to_string(),
            reading: self.reading(),
        }
    }

    /// Its index among the default kinds ([`Kind::defaults`]).
    pub fn id(self) -> KindId {
        match self {
            Colour::Black => 0,
            Colour::White => 1,
        }
    }
}

/// Ground-sensor reading of the grey floor outside sites (a 50 % grey).
pub const GREY_READING: f64 = 0.498;

/// Index of a kind in [`Arena::kinds`].
pub type KindId = u8;

/// A set of kinds, bit k for kind k: what a robot accepts.
pub type KindMask = u32;

/// Every kind: what a robot outside every informed group accepts.
pub const ALL_KINDS: KindMask = KindMask::MAX;

/// Most kinds an arena may declare (the bits of a [`KindMask`]).
pub const MAX_KINDS: usize = 32;

/// Kind names that the exports' per-kind columns would make clash with
/// the paper's columns (`phi_b`, `phi_w`).
pub const RESERVED_KIND_NAMES: [&str; 2] = ["b", "w"];

/// Readings closer than this to a limit still pass it (float slack in
/// checks such as 0.83 − 0.65 ≥ 0.18).
const READING_SLACK: f64 = 1e-9;

/// A kind of site: a name and the reading its floor gives the ground
/// sensors (docs/MODEL.md §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Kind {
    /// Name, unique in the arena ("black", "white", "k3").
    pub name: String,
    /// Ground-sensor reading of its floor, in [0, 1].
    pub reading: f64,
}

impl Kind {
    /// The default kinds of every arena: black (0) and white (1), in that
    /// order.
    pub fn defaults() -> Vec<Kind> {
        vec![Colour::Black.kind(), Colour::White.kind()]
    }

    /// The kinds of a best-of-n arena (docs/MODEL.md §5): black, white,
    /// then k3 (0.2), k4 (0.8), k5 (0.4), k6 (0.6); `n` ≤ 6.
    pub fn best_of(n: usize) -> Vec<Kind> {
        let extra = [("k3", 0.2), ("k4", 0.8), ("k5", 0.4), ("k6", 0.6)];
        let mut kinds = Kind::defaults();
        kinds.truncate(n);
        kinds.extend(
            extra
                .iter()
                .take(n.saturating_sub(2))
                .map(|&(name, reading)| Kind {
                    name: name.to_string(),
                    reading,
                }),
        );
        kinds
    }
}

/// A circular aggregation site.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Site {
    /// Its kind, an index into [`Arena::kinds`].
    pub kind: KindId,
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Radius, m.
    pub radius: f64,
}

impl Site {
    /// Whether the point (x, y) lies on the site (closed disc).
    #[inline]
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let dx = x - self.x;
        let dy = y - self.y;
        dx * dx + dy * dy <= self.radius * self.radius
    }
}

/// A site as files write it: its kind by name, under `kind`, or under
/// `colour` (the spelling of the paper's two colours, and the one written
/// for arenas with the default kinds, so that their text is unchanged).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteSpec {
    /// The kind's name (arenas with the default kinds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub colour: Option<String>,
    /// The kind's name (arenas that declare kinds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Radius, m.
    pub radius: f64,
}

/// A light in the arena (ARGoS's light entity), sensed by the robots'
/// light sensors (docs/MODEL.md §10).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Height above the floor, m (flocking.argos: 0.5).
    #[serde(default = "Light::default_height")]
    pub height: f64,
    /// Intensity: ARGoS divides the distance by it (flocking.argos: 3).
    #[serde(default = "Light::default_intensity")]
    pub intensity: f64,
    /// The swarm has reached the light when its centroid is this close,
    /// m (the flocking metrics).
    #[serde(default = "Light::default_reach")]
    pub reach: f64,
    /// Who senses it: every robot (`None`), or the robots of one informed
    /// group, by name (`"informed"`: the `informed` shorthand's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seen_by: Option<String>,
}

impl Light {
    /// A light at (x, y) with the defaults of flocking.argos (0.5 m up,
    /// intensity 3), a reach of 0.5 m, sensed by every robot.
    pub fn at(x: f64, y: f64) -> Light {
        Light {
            x,
            y,
            height: Light::default_height(),
            intensity: Light::default_intensity(),
            reach: Light::default_reach(),
            seen_by: None,
        }
    }

    fn default_height() -> f64 {
        0.5
    }
    fn default_intensity() -> f64 {
        3.0
    }
    fn default_reach() -> f64 {
        0.5
    }
}

/// The distance of the conflict preset's lights from the start, m: the
/// flocking preset's, from (4.5, 4.5) to (8.9, 2.7).
pub const CONFLICT_DISTANCE: f64 = 4.753_946;

/// The most lights an arena may hold (a robot's set of lights is a byte).
pub const MAX_LIGHTS: usize = 8;

/// A circular walled arena with its kinds, sites and lights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "ArenaSpec", try_from = "ArenaSpec")]
pub struct Arena {
    /// Radius of the wall's inner face, m.
    pub radius: f64,
    /// The kinds of site, [`Kind::defaults`] unless the arena declares its own.
    pub kinds: Vec<Kind>,
    /// The aggregation sites.
    pub sites: Vec<Site>,
    /// Whether the wall is there: `false` is an open arena (flocking.argos
    /// has no walls), where the radius is only the edge of the modelled
    /// floor: nothing senses it, and a robot that reaches it stops there.
    pub walls: bool,
    /// The lights.
    pub lights: Vec<Light>,
}

/// An arena as files write it: kinds only when they are not the default
/// ones, sites naming their kinds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArenaSpec {
    /// Radius of the wall's inner face, m.
    pub radius: f64,
    /// The kinds (`None`: black and white).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kinds: Option<Vec<Kind>>,
    /// The sites.
    #[serde(default)]
    pub sites: Vec<SiteSpec>,
    /// Whether the wall is there (default true).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub walls: bool,
    /// The lights.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lights: Vec<Light>,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

impl From<Arena> for ArenaSpec {
    fn from(a: Arena) -> ArenaSpec {
        let default = a.has_default_kinds();
        let sites = a
            .sites
            .iter()
            .map(|s| {
                let name = a
                    .kinds
                    .get(usize::from(s.kind))
                    .map_or_else(|| format!("#{}", s.kind), |k| k.name.clone());
                SiteSpec {
                    colour: default.then(|| name.clone()),
                    kind: (!default).then_some(name),
                    x: s.x,
                    y: s.y,
                    radius: s.radius,
                }
            })
            .collect();
        ArenaSpec {
            radius: a.radius,
            kinds: (!default).then_some(a.kinds),
            sites,
            walls: a.walls,
            lights: a.lights,
        }
    }
}

impl TryFrom<ArenaSpec> for Arena {
    type Error = ScenarioError;

    fn try_from(spec: ArenaSpec) -> Result<Arena, ScenarioError> {
        let mut arena = Arena::from_spec(spec.radius, spec.kinds, &spec.sites)?;
        arena.walls = spec.walls;
        arena.lights = spec.lights;
        Ok(arena)
    }
}

impl Arena {
    /// An arena from its file form: `kinds` (`None`: the defaults) and
    /// sites that name their kinds. Names are checked here (an unknown
    /// kind, both or neither of `kind` and `colour`); readings and
    /// geometry by [`Scenario::validate`].
    pub fn from_spec(
        radius: f64,
        kinds: Option<Vec<Kind>>,
        sites: &[SiteSpec],
    ) -> Result<Arena, ScenarioError> {
        let kinds = kinds.unwrap_or_else(Kind::defaults);
        if kinds.is_empty() || kinds.len() > MAX_KINDS {
            return Err(ScenarioError::Invalid {
                field: "arena.kinds".into(),
                value: format!("{} kinds", kinds.len()),
                expected: format!("1 to {MAX_KINDS} kinds"),
            });
        }
        for (i, k) in kinds.iter().enumerate() {
            if let Some(j) = kinds[..i].iter().position(|o| o.name == k.name) {
                return Err(ScenarioError::Invalid {
                    field: format!("arena.kinds[{i}].name"),
                    value: format!("{:?}", k.name),
                    expected: format!("a name no other kind has (arena.kinds[{j}] has it)"),
                });
            }
        }
        let names = || {
            kinds
                .iter()
                .map(|k| format!("{:?}", k.name))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let sites = sites
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let (key, name) = match (&s.kind, &s.colour) {
                    (Some(k), None) => ("kind", k),
                    (None, Some(c)) => ("colour", c),
                    _ => {
                        return Err(ScenarioError::Invalid {
                            field: format!("arena.sites[{i}]"),
                            value: format!("kind = {:?}, colour = {:?}", s.kind, s.colour),
                            expected: "exactly one of kind and colour, naming a kind".into(),
                        })
                    }
                };
                let kind = kinds.iter().position(|k| k.name == *name).ok_or_else(|| {
                    ScenarioError::Invalid {
                        field: format!("arena.sites[{i}].{key}"),
                        value: format!("{name:?}"),
                        expected: format!("a kind of the arena ({}): unknown kind", names()),
                    }
                })?;
                Ok(Site {
                    kind: kind as KindId,
                    x: s.x,
                    y: s.y,
                    radius: s.radius,
                })
            })
            .collect::<Result<Vec<Site>, ScenarioError>>()?;
        Ok(Arena {
            radius,
            kinds,
            sites,
            walls: true,
            lights: Vec::new(),
        })
    }

    /// Whether the kinds are the default black (0) and white (1).
    pub fn has_default_kinds(&self) -> bool {
        self.kinds == Kind::defaults()
    }

    /// The index of the kind named `name`.
    pub fn kind_named(&self, name: &str) -> Option<KindId> {
        self.kinds
            .iter()
            .position(|k| k.name == name)
            .map(|k| k as KindId)
    }

    /// The kind of every site, in order.
    pub fn site_kinds(&self) -> Vec<KindId> {
        self.sites.iter().map(|s| s.kind).collect()
    }

    /// The name of site k's kind.
    pub fn kind_name(&self, site: usize) -> &str {
        &self.kinds[usize::from(self.sites[site].kind)].name
    }

    /// Whether some site is of kind `kind`.
    pub fn has_site_of(&self, kind: KindId) -> bool {
        self.sites.iter().any(|s| s.kind == kind)
    }

    /// The best-of-n arena for N robots (docs/MODEL.md §5): n sites of the
    /// paper's radius for N, one of each of [`Kind::best_of`]`(n)`, evenly
    /// spaced on a ring (site k at angle π + 2πk/n) whose neighbouring
    /// centres lie as far apart as arena I's two (2 d), in a wall of arena
    /// I's radius or wider. n = 2 is arena I.
    pub fn best_of(n: usize, robots: u32) -> Arena {
        let r = site_radius(robots);
        let d0 = site_offset(robots);
        let n_f = n.max(2) as f64;
        let d = if n <= 2 {
            d0
        } else {
            d0 / (std::f64::consts::PI / n_f).sin()
        };
        let round = |v: f64| (v * 1e12).round() / 1e12 + 0.0;
        let sites = (0..n)
            .map(|k| {
                if n <= 2 {
                    // Arena I's sites, bit for bit.
                    let x = if k == 0 { -d0 } else { d0 };
                    return Site {
                        kind: k as KindId,
                        x,
                        y: 0.0,
                        radius: r,
                    };
                }
                let a = std::f64::consts::PI + 2.0 * std::f64::consts::PI * k as f64 / n_f;
                Site {
                    kind: k as KindId,
                    x: round(d * libm::cos(a)),
                    y: round(d * libm::sin(a)),
                    radius: r,
                }
            })
            .collect();
        let wall = Experiment::I.arena_radius(robots);
        let margin = wall - d0 - r;
        Arena {
            radius: if d + r + margin / 2.0 > wall {
                round(d + r + margin / 2.0)
            } else {
                wall
            },
            kinds: Kind::best_of(n),
            sites,
            walls: true,
            lights: Vec::new(),
        }
    }
}

/// The largest n of a best-of-n arena: the kinds [0, 1] holds at the
/// default tolerance.
pub const MAX_BEST_OF: usize = 6;

/// An informed group (docs/MODEL.md §3.9): a proportion of the swarm that
/// rests only on the kinds it accepts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Group {
    /// Name, unique among the groups; a plan axis `group.<name>` sets its
    /// proportion.
    pub name: String,
    /// Proportion of the swarm, in [0, 1]. Default 0.
    #[serde(default)]
    pub proportion: f64,
    /// The kinds its robots may rest on, by name; at least one, and at
    /// least one that some site of the arena has.
    pub accepts: Vec<String>,
}

/// The paper's three experiments (docs/MODEL.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Experiment {
    /// Two sites: one black, one white.
    #[serde(rename = "I")]
    I,
    /// Three sites: one black, two white.
    #[serde(rename = "II")]
    II,
    /// Four sites: two black, two white.
    #[serde(rename = "III")]
    III,
}

impl Experiment {
    /// All three, in order.
    pub const ALL: [Experiment; 3] = [Experiment::I, Experiment::II, Experiment::III];

    /// 1, 2 or 3, as on the command line.
    pub fn number(self) -> u8 {
        match self {
            Experiment::I => 1,
            Experiment::II => 2,
            Experiment::III => 3,
        }
    }

    /// From 1, 2 or 3.
    pub fn from_number(n: u8) -> Option<Experiment> {
        Experiment::ALL.into_iter().find(|e| e.number() == n)
    }

    /// "I", "II" or "III".
    pub fn roman(self) -> &'static str {
        match self {
            Experiment::I => "I",
            Experiment::II => "II",
            Experiment::III => "III",
        }
    }

    /// Arena radius from Table 1; other N scale the N = 20 value by
    /// sqrt(N / 20) (constant density).
    pub fn arena_radius(self, robots: u32) -> f64 {
        let row = match self {
            Experiment::I => [4.00, 6.32, 8.94],
            Experiment::II => [4.17, 6.47, 9.16],
            Experiment::III => [4.19, 6.62, 9.38],
        };
        table_or_scaled(row, robots)
    }

    /// The arena and sites of this experiment for N robots.
    pub fn arena(self, robots: u32) -> Arena {
        self.arena_with_radius(robots, self.arena_radius(robots))
    }

    fn arena_with_radius(self, robots: u32, radius: f64) -> Arena {
        let r = site_radius(robots);
        let d = site_offset(robots);
        let site = |colour: Colour, x, y| Site {
            kind: colour.id(),
            x,
            y,
            radius: r,
        };
        let sites = match self {
            Experiment::I => vec![site(Colour::Black, -d, 0.0), site(Colour::White, d, 0.0)],
            Experiment::II => vec![
                site(Colour::Black, -d, 0.0),
                site(Colour::White, d, d),
                site(Colour::White, d, -d),
            ],
            Experiment::III => vec![
                site(Colour::Black, -d, d),
                site(Colour::Black, -d, -d),
                site(Colour::White, d, d),
                site(Colour::White, d, -d),
            ],
        };
        Arena {
            radius,
            kinds: Kind::defaults(),
            sites,
            walls: true,
            lights: Vec::new(),
        }
    }
}

/// round(p N), halves away from zero.
fn count_of(p: f64, robots: u32) -> u32 {
    (p * f64::from(robots)).round() as u32
}

fn table_or_scaled(row: [f64; 3], robots: u32) -> f64 {
    match robots {
        20 => row[0],
        50 => row[1],
        100 => row[2],
        n => row[0] * (f64::from(n) / 20.0).sqrt(),
    }
}

/// Site radius r for N robots (Table 1, scaled for other N).
pub fn site_radius(robots: u32) -> f64 {
    table_or_scaled([0.9, 1.4, 2.0], robots)
}

/// Site-centre offset d for N robots (docs/MODEL.md §5, scaled for other N).
pub fn site_offset(robots: u32) -> f64 {
    table_or_scaled([1.5, 2.3, 3.5], robots)
}

/// Thickness of the 50 wall boxes of the authors' loop functions, m: their
/// centres lie on the arena II radius, so their inner faces are half of it
/// closer.
pub const ARGOS_WALL_THICKNESS: f64 = 0.05;

/// The `argos-2018` wall radius for N robots: the inner face of the
/// authors' wall, built on the arena II radius for every experiment.
pub fn argos_wall_radius(robots: u32) -> f64 {
    Experiment::II.arena_radius(robots) - ARGOS_WALL_THICKNESS / 2.0
}

/// Half side of the `argos-2018` start square for N robots.
pub fn argos_start_half_side(robots: u32) -> f64 {
    table_or_scaled([2.0, 4.3, 6.2], robots)
}

/// Everything one run needs apart from its seed. Construct with
/// [`Scenario::preset`] or from a scenario file (roost-input), then
/// [`Scenario::validate`] (both constructors validate).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// The arena and its sites.
    pub arena: Arena,
    /// Swarm size N.
    pub robots: u32,
    /// Proportion of the paper's informed robots rho_I in [0, 1], which
    /// accept black only: the shorthand for a first group `informed`
    /// (docs/MODEL.md §3.9). Robots 0 .. round(rho_I N) − 1.
    pub informed: f64,
    /// Further informed groups, in identity order after the `informed`
    /// shorthand's robots.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub groups: Vec<Group>,
    /// The profile the parameters started from (kept for reports).
    pub profile: Profile,
    /// Model parameters (the profile's values plus any overrides).
    pub params: Params,
    /// Where robots start.
    pub start: StartArea,
    /// Run length, ticks.
    pub ticks: u64,
    /// Metric sampling period, ticks.
    pub sample_every: u64,
    /// The paper's experiment this arena comes from, if any.
    pub experiment: Option<Experiment>,
    /// The controller the robots run (default: the built-in aggregation
    /// controller, left out of the canonical text).
    #[serde(default, skip_serializing_if = "ControllerSpec::is_default")]
    pub controller: ControllerSpec,
    /// A site kind whose first site every robot that accepts the kind
    /// starts resting on, as if it had just joined it (docs/MODEL.md §4):
    /// the existence plan's start. `None` (left out of the canonical
    /// text): every robot starts in the start area, walking.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resting_on: Option<String>,
}

impl Scenario {
    /// The paper's experiment `experiment` with N robots, proportion
    /// `informed` and profile `profile` (docs/MODEL.md §5 and §8).
    pub fn preset(
        experiment: Experiment,
        robots: u32,
        informed: f64,
        profile: Profile,
    ) -> Result<Scenario, ScenarioError> {
        let mut scenario = Scenario {
            arena: experiment.arena(robots),
            robots,
            informed,
            groups: Vec::new(),
            profile,
            params: profile.params(),
            start: StartArea::Disc,
            ticks: DEFAULT_TICKS,
            sample_every: DEFAULT_SAMPLE_EVERY,
            experiment: Some(experiment),
            controller: ControllerSpec::default(),
            resting_on: None,
        };
        scenario.apply_layout();
        scenario.validate()?;
        Ok(scenario)
    }

    /// ARGoS's flocking example (argos3-examples experiments/flocking.argos)
    /// with N robots: an open arena (no walls; the floor modelled to 15 m
    /// from the centre, inside ARGoS's 30 m square, or for a swarm whose
    /// start square reaches past 9 m, to [`FLOOR_MARGIN`] beyond its
    /// farthest corner), the light at
    /// (8.9, 2.7), 0.5 m up, intensity 3, and the flocking controller with
    /// the example's parameters. Its 10 robots start uniform in the square
    /// (4, 4) to (5, 5); N robots in the square of the same centre and N/10
    /// times its area (1 m² cannot hold 50 foot-bots). 3,000 ticks (300 s),
    /// sampled every 10.
    ///
    /// The light is sensed by the informed robots only, a proportion
    /// `informed` of the swarm (identities 0 .. round(ρ_I N) − 1): at
    /// ρ_I = 1 every robot, as in flocking.argos; below it, the others
    /// only flock (the implicit leaders of docs/STUDIES.md).
    pub fn flocking(robots: u32, informed: f64) -> Result<Scenario, ScenarioError> {
        let half = 0.5 * (f64::from(robots) / 10.0).sqrt();
        let scenario = Scenario {
            arena: Arena {
                radius: open_floor_radius(4.5, half),
                kinds: Kind::defaults(),
                sites: Vec::new(),
                walls: false,
                lights: vec![Light {
                    seen_by: Some("informed".into()),
                    ..Light::at(8.9, 2.7)
                }],
            },
            robots,
            informed,
            groups: Vec::new(),
            profile: Profile::Paper,
            params: Profile::Paper.params(),
            start: StartArea::Rect {
                x_min: 4.5 - half,
                y_min: 4.5 - half,
                x_max: 4.5 + half,
                y_max: 4.5 + half,
            },
            ticks: 3_000,
            sample_every: 10,
            experiment: None,
            controller: crate::registry::ControllerSpec::new(crate::flocking::FLOCKING, Vec::new()),
            resting_on: None,
        };
        scenario.validate()?;
        Ok(scenario)
    }

    /// Couzin et al.'s conflict (Nature 433, 2005) for foot-bots: the
    /// flocking preset's swarm, starting in the square of N/10 m² at the
    /// centre, and two lights 4.75 m out (the flocking preset's distance) at
    /// ±θ/2 from +x. A proportion `informed` of the swarm is informed, in
    /// two groups: "A" (3/5 of the informed, robots first) senses only the
    /// light at +θ/2, "B" (2/5) only the one at −θ/2; the rest only flock.
    /// `theta` is in degrees, 0 to 180.
    pub fn flocking_conflict(
        robots: u32,
        informed: f64,
        theta: f64,
    ) -> Result<Scenario, ScenarioError> {
        if !(0.0..=180.0).contains(&theta) {
            return Err(ScenarioError::Invalid {
                field: "arena".into(),
                value: format!("conflict-{theta}"),
                expected:
                    "conflict-θ with θ, the angle between the two lights, in 0 to 180 degrees"
                        .into(),
            });
        }
        let mut s = Scenario::flocking(robots, 0.0)?;
        let half = 0.5 * (f64::from(robots) / 10.0).sqrt();
        s.arena.radius = open_floor_radius(0.0, half);
        s.start = StartArea::Rect {
            x_min: -half,
            y_min: -half,
            x_max: half,
            y_max: half,
        };
        let light = |angle: f64, group: &str| Light {
            seen_by: Some(group.into()),
            ..Light::at(
                CONFLICT_DISTANCE * libm::cos(angle.to_radians()),
                CONFLICT_DISTANCE * libm::sin(angle.to_radians()),
            )
        };
        s.arena.lights = vec![light(theta / 2.0, "A"), light(-theta / 2.0, "B")];
        s.groups = vec![
            Group {
                name: "A".into(),
                proportion: 0.6 * informed,
                accepts: Vec::new(),
            },
            Group {
                name: "B".into(),
                proportion: 0.4 * informed,
                accepts: Vec::new(),
            },
        ];
        s.validate()?;
        Ok(s)
    }

    /// An estimate (an upper bound) of the memory a world of this scenario
    /// needs, bytes: [`BYTES_PER_ROBOT`] per robot plus [`BYTES_PER_WORLD`].
    pub fn memory_bytes(&self) -> u64 {
        u64::from(self.robots) * BYTES_PER_ROBOT + BYTES_PER_WORLD
    }

    /// Rebuilds the wall and the start area of a paper arena from
    /// `params.layout` and N (after either changed); a custom arena keeps
    /// its own.
    pub fn apply_layout(&mut self) {
        let Some(experiment) = self.experiment else {
            return;
        };
        let n = self.robots;
        let layout = &self.params.layout;
        let radius = match layout.wall {
            WallLayout::Table => experiment.arena_radius(n),
            WallLayout::Argos2018 => argos_wall_radius(n),
        };
        self.arena = experiment.arena_with_radius(n, radius);
        self.start = match layout.start {
            StartLayout::Disc => StartArea::Disc,
            StartLayout::Square => StartArea::Square {
                half_side: argos_start_half_side(n),
            },
        };
    }

    /// The best-of-n arena ([`Arena::best_of`]) with N robots, the
    /// paper's informed robots in proportion `informed` and profile
    /// `profile`; the profile's start area applies, the wall is the
    /// arena's own.
    pub fn best_of(
        n: usize,
        robots: u32,
        informed: f64,
        profile: Profile,
    ) -> Result<Scenario, ScenarioError> {
        if !(2..=MAX_BEST_OF).contains(&n) {
            return Err(ScenarioError::Invalid {
                field: "arena".into(),
                value: format!("\"best-of-{n}\""),
                expected: format!("best-of-n with 2 ≤ n ≤ {MAX_BEST_OF}"),
            });
        }
        let params = profile.params();
        let mut scenario = Scenario {
            arena: Arena::best_of(n, robots),
            robots,
            informed,
            groups: Vec::new(),
            profile,
            start: StartArea::Disc,
            params,
            ticks: DEFAULT_TICKS,
            sample_every: DEFAULT_SAMPLE_EVERY,
            experiment: None,
            controller: ControllerSpec::default(),
            resting_on: None,
        };
        scenario.apply_start_layout();
        scenario.validate()?;
        Ok(scenario)
    }

    /// Sets the start area from `params.layout.start` and N (the custom
    /// arenas of presets such as best-of-n, after either changed).
    pub fn apply_start_layout(&mut self) {
        self.start = match self.params.layout.start {
            StartLayout::Disc => StartArea::Disc,
            StartLayout::Square => StartArea::Square {
                half_side: argos_start_half_side(self.robots),
            },
        };
    }

    /// Number of the paper's informed robots, round(rho_I N).
    pub fn informed_count(&self) -> u32 {
        count_of(self.informed, self.robots)
    }

    /// Every informed group in identity order: the `informed` shorthand
    /// (named "informed", accepting black) when rho_I > 0, then
    /// [`Scenario::groups`].
    pub fn all_groups(&self) -> Vec<Group> {
        let mut all = Vec::with_capacity(self.groups.len() + 1);
        if self.informed > 0.0 {
            all.push(Group {
                name: "informed".into(),
                proportion: self.informed,
                accepts: vec![Colour::Black.name().into()],
            });
        }
        all.extend(self.groups.iter().cloned());
        all
    }

    /// The robots of each group of [`Scenario::all_groups`]: round(p N).
    pub fn group_counts(&self) -> Vec<u32> {
        self.all_groups()
            .iter()
            .map(|g| count_of(g.proportion, self.robots))
            .collect()
    }

    /// What each group of [`Scenario::all_groups`] accepts, as a set of
    /// kinds, with its robot count. Names the scenario does not declare
    /// are left out (a validated scenario has none).
    pub fn group_masks(&self) -> Vec<(u32, KindMask)> {
        self.all_groups()
            .iter()
            .map(|g| {
                let mask = g
                    .accepts
                    .iter()
                    .filter_map(|a| self.arena.kind_named(a))
                    .fold(0, |m, k| m | 1 << k);
                (count_of(g.proportion, self.robots), mask)
            })
            .collect()
    }

    /// What robot `id` accepts: group 1 holds identities
    /// 0 .. n_1 − 1, group 2 the next n_2, and so on; the rest accept
    /// every kind.
    pub fn acceptance(&self) -> Vec<KindMask> {
        let mut out = Vec::with_capacity(self.robots as usize);
        for (count, mask) in self.group_masks() {
            let room = self.robots as usize - out.len();
            out.extend(std::iter::repeat_n(mask, (count as usize).min(room)));
        }
        out.resize(self.robots as usize, ALL_KINDS);
        out
    }

    /// The site the resting start puts robots on (the first of the kind
    /// `resting_on` names) and its kind, if the scenario has that start.
    pub fn resting_site(&self) -> Option<(&Site, KindId)> {
        let kind = self.arena.kind_named(self.resting_on.as_deref()?)?;
        self.arena
            .sites
            .iter()
            .find(|s| s.kind == kind)
            .map(|s| (s, kind))
    }

    /// Which robots (by identity) start resting: those that accept the
    /// kind of [`Scenario::resting_site`]. All false without that start.
    pub fn resting_robots(&self) -> Vec<bool> {
        match self.resting_site() {
            None => vec![false; self.robots as usize],
            Some((_, kind)) => self
                .acceptance()
                .into_iter()
                .map(|mask| mask & (1 << kind) != 0)
                .collect(),
        }
    }

    /// The lights each robot senses, by identity: bit l for light l.
    pub fn light_masks(&self) -> Vec<u8> {
        let groups = self.all_groups();
        let counts = self.group_counts();
        let mut masks = vec![0u8; self.robots as usize];
        for (l, light) in self.arena.lights.iter().enumerate() {
            let (lo, hi) = match &light.seen_by {
                None => (0, self.robots as usize),
                Some(name) => {
                    let Some(g) = groups.iter().position(|g| g.name == *name) else {
                        continue;
                    };
                    let lo: u32 = counts[..g].iter().sum();
                    (lo as usize, (lo + counts[g]).min(self.robots) as usize)
                }
            };
            for m in &mut masks[lo.min(hi)..hi] {
                *m |= 1 << l;
            }
        }
        masks
    }

    /// Checks the lights: at most [`MAX_LIGHTS`], inside the arena, height,
    /// intensity and reach positive, `seen_by` naming a group.
    fn validate_lights(&self) -> Result<(), ScenarioError> {
        let lights = &self.arena.lights;
        let fail = |field: String, value: String, expected: String| {
            Err(ScenarioError::Invalid {
                field,
                value,
                expected,
            })
        };
        if lights.len() > MAX_LIGHTS {
            return fail(
                "arena.lights".into(),
                format!("{} lights", lights.len()),
                format!("at most {MAX_LIGHTS}"),
            );
        }
        let groups = self.all_groups();
        for (l, light) in lights.iter().enumerate() {
            let at = |f: &str| format!("arena.lights[{l}].{f}");
            for (f, v) in [("x", light.x), ("y", light.y)] {
                if !v.is_finite() {
                    return fail(at(f), number(v), "a finite number, m".into());
                }
            }
            let d = light.x.hypot(light.y);
            if d > self.arena.radius {
                return fail(
                    at("x"),
                    format!("({}, {}), {d:.3} m from the centre", light.x, light.y),
                    format!("a light inside the arena (radius {} m)", self.arena.radius),
                );
            }
            for (f, v) in [
                ("height", light.height),
                ("intensity", light.intensity),
                ("reach", light.reach),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return fail(at(f), number(v), "a finite number > 0".into());
                }
            }
            if let Some(name) = &light.seen_by {
                // "informed" names the shorthand's group even at rho_I = 0
                // (then no robot senses the light).
                if name != "informed" && !groups.iter().any(|g| g.name == *name) {
                    let names: Vec<String> =
                        groups.iter().map(|g| format!("{:?}", g.name)).collect();
                    return fail(
                        at("seen_by"),
                        format!("{name:?}"),
                        format!(
                            "\"informed\" or an informed group of the scenario ({}), or no seen_by for every robot",
                            if names.is_empty() {
                                "it has none".to_string()
                            } else {
                                names.join(", ")
                            }
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    /// The mask the `informed` shorthand (and the viewer's informed
    /// toggle) gives: black, or the first kind when the arena has no black.
    pub fn informed_mask(&self) -> KindMask {
        1 << self.arena.kind_named(Colour::Black.name()).unwrap_or(0)
    }

    /// Checks the kinds: names, readings in [0, 1], farther than the
    /// tolerance from grey, and 2 × tolerance apart.
    fn validate_kinds(&self) -> Result<(), ScenarioError> {
        let fail = |field: String, value: String, expected: String| {
            Err(ScenarioError::Invalid {
                field,
                value,
                expected,
            })
        };
        let kinds = &self.arena.kinds;
        if kinds.is_empty() || kinds.len() > MAX_KINDS {
            return fail(
                "arena.kinds".into(),
                format!("{} kinds", kinds.len()),
                format!("1 to {MAX_KINDS} kinds"),
            );
        }
        let tol = self.params.controller.ground_tolerance;
        for (i, k) in kinds.iter().enumerate() {
            if k.name.is_empty() || k.name.contains([';', '=', ',']) {
                return fail(
                    format!("arena.kinds[{i}].name"),
                    format!("{:?}", k.name),
                    "a non-empty name without ';', '=' or ','".into(),
                );
            }
            if let Some(j) = kinds[..i].iter().position(|o| o.name == k.name) {
                return fail(
                    format!("arena.kinds[{i}].name"),
                    format!("{:?}", k.name),
                    format!("a name no other kind has (arena.kinds[{j}] has it)"),
                );
            }
            // The exports give each kind `phi_<name>` and `largest_<name>`
            // columns beside the paper's `phi_b` and `phi_w`.
            if RESERVED_KIND_NAMES.contains(&k.name.as_str()) {
                return fail(
                    format!("arena.kinds[{i}].name"),
                    format!("{:?}", k.name),
                    format!(
                        "a name other than {} (its columns phi_{} and largest_{} would clash with the paper's Phi_b and Phi_w in the store's exports)",
                        RESERVED_KIND_NAMES.join(" or "),
                        k.name,
                        k.name
                    ),
                );
            }
            if !(0.0..=1.0).contains(&k.reading) {
                return fail(
                    format!("arena.kinds[{i}].reading"),
                    k.reading.to_string(),
                    format!("a ground reading in [0, 1] (kind {:?})", k.name),
                );
            }
            if (k.reading - GREY_READING).abs() <= tol + READING_SLACK {
                return fail(
                    format!("arena.kinds[{i}].reading"),
                    k.reading.to_string(),
                    format!(
                        "a reading farther than controller.ground_tolerance ({tol}) from the grey floor's {GREY_READING}: the sensors would take grey floor for kind {:?}",
                        k.name
                    ),
                );
            }
            for o in &kinds[..i] {
                let gap = (k.reading - o.reading).abs();
                if gap < 2.0 * tol - READING_SLACK {
                    let what = if gap == 0.0 {
                        "duplicate reading".to_string()
                    } else {
                        format!("{gap:.4} apart")
                    };
                    return fail(
                        format!("arena.kinds[{i}].reading"),
                        k.reading.to_string(),
                        format!(
                            "a reading at least 2 × controller.ground_tolerance = {} from every other kind's: kinds {:?} ({}) and {:?} ({}) are {what}, closer than the ground sensors can tell apart",
                            2.0 * tol,
                            o.name,
                            o.reading,
                            k.name,
                            k.reading
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    /// Checks the informed groups: names, proportions (each in [0, 1],
    /// together at most 1 and at most N robots), acceptable kinds (known,
    /// not empty, at least one present in the arena).
    fn validate_groups(&self) -> Result<(), ScenarioError> {
        let fail = |field: String, value: String, expected: String| {
            Err(ScenarioError::Invalid {
                field,
                value,
                expected,
            })
        };
        let kinds = || {
            self.arena
                .kinds
                .iter()
                .map(|k| format!("{:?}", k.name))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let lit =
            |group: &str| (self.arena.lights.iter()).any(|l| l.seen_by.as_deref() == Some(group));
        if self.informed > 0.0 && !lit("informed") {
            let black = self.arena.kind_named(Colour::Black.name());
            if !black.is_some_and(|b| self.arena.has_site_of(b)) {
                return fail(
                    "informed".into(),
                    self.informed.to_string(),
                    "an arena with a black site (the informed robots accept black only; declare [[groups]] for other kinds), or a light with seen_by = \"informed\"".into(),
                );
            }
        }
        for (i, g) in self.groups.iter().enumerate() {
            let at = |f: &str| format!("groups[{i}].{f}");
            if g.name.is_empty() || g.name.contains([';', '=', ',', '.']) {
                return fail(
                    at("name"),
                    format!("{:?}", g.name),
                    "a non-empty name without ';', '=', ',' or '.'".into(),
                );
            }
            if g.name == "informed" {
                return fail(
                    at("name"),
                    "\"informed\"".into(),
                    "another name: \"informed\" is the shorthand's group".into(),
                );
            }
            if let Some(j) = self.groups[..i].iter().position(|o| o.name == g.name) {
                return fail(
                    at("name"),
                    format!("{:?}", g.name),
                    format!("a name no other group has (groups[{j}] has it)"),
                );
            }
            if !(0.0..=1.0).contains(&g.proportion) {
                return fail(
                    at("proportion"),
                    g.proportion.to_string(),
                    format!("a proportion in [0, 1] (group {:?})", g.name),
                );
            }
            if g.accepts.is_empty() && lit(&g.name) {
                continue;
            }
            if g.accepts.is_empty() {
                return fail(
                    at("accepts"),
                    "[]".into(),
                    format!(
                        "at least one kind the group's robots may rest on (group {:?}; kinds: {}), or a light the group sees",
                        g.name,
                        kinds()
                    ),
                );
            }
            for a in &g.accepts {
                if self.arena.kind_named(a).is_none() {
                    return fail(
                        at("accepts"),
                        format!("{a:?}"),
                        format!(
                            "a kind of the arena ({}): unknown kind (group {:?})",
                            kinds(),
                            g.name
                        ),
                    );
                }
            }
            let present = g
                .accepts
                .iter()
                .filter_map(|a| self.arena.kind_named(a))
                .any(|k| self.arena.has_site_of(k));
            if !present {
                return fail(
                    at("accepts"),
                    format!("{:?}", g.accepts),
                    format!(
                        "at least one kind that a site of the arena has (group {:?})",
                        g.name
                    ),
                );
            }
        }
        let all = self.all_groups();
        let sum: f64 = all.iter().map(|g| g.proportion).sum();
        let parts = || {
            all.iter()
                .map(|g| format!("{} {}", g.name, g.proportion))
                .collect::<Vec<_>>()
                .join(" + ")
        };
        if sum > 1.0 + READING_SLACK {
            return fail(
                "groups".into(),
                format!("{} = {sum}", parts()),
                "informed proportions that sum to at most 1".into(),
            );
        }
        let robots: u32 = self.group_counts().iter().sum();
        if robots > self.robots {
            return fail(
                "groups".into(),
                format!("{} = {robots} robots", parts()),
                format!(
                    "informed groups of at most N = {} robots in all (each group has round(p N))",
                    self.robots
                ),
            );
        }
        Ok(())
    }

    /// Checks every field; the error names the field, its value and what
    /// was expected. The valid range of each parameter is in its doc
    /// comment in [`crate::params`]; the swarm is at most [`MAX_ROBOTS`].
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let fail = |field: &str, value: String, expected: &str| {
            Err(ScenarioError::Invalid {
                field: field.to_string(),
                value,
                expected: expected.to_string(),
            })
        };
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                fail(field, number(v), "a finite number > 0")
            }
        };
        let probability = |field: &str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                fail(field, number(v), "a probability in [0, 1]")
            }
        };
        let at_least_one = |field: &str, v: u64| {
            if v >= 1 {
                Ok(())
            } else {
                fail(field, v.to_string(), "an integer ≥ 1")
            }
        };
        // A real number in (lo, hi] (`open_low`) or [lo, hi]; `expected`
        // spells the interval out with its unit.
        let real = |field: &str, v: f64, open_low: bool, lo: f64, hi: f64, expected: &str| {
            let low_ok = if open_low { v > lo } else { v >= lo };
            if low_ok && v <= hi {
                Ok(())
            } else {
                fail(field, number(v), expected)
            }
        };
        // An integer in lo..=hi ticks.
        let ticks = |field: &str, v: u64, lo: u64, hi: u64| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                fail(
                    field,
                    v.to_string(),
                    &format!("a number of ticks in {lo}..={hi}"),
                )
            }
        };

        positive("arena.radius", self.arena.radius)?;
        if self.robots == 0 {
            return fail("robots", "0".into(), "at least 1 robot");
        }
        if self.robots > MAX_ROBOTS {
            return fail(
                "robots",
                self.robots.to_string(),
                &format!(
                    "at most {MAX_ROBOTS} robots (a swarm needs about {BYTES_PER_ROBOT} bytes of memory per robot: {:.1} GiB for this one)",
                    self.memory_bytes() as f64 / GIB
                ),
            );
        }
        if !(0.0..=1.0).contains(&self.informed) {
            return fail("informed", number(self.informed), "a proportion in [0, 1]");
        }
        for (field, v) in [("ticks", self.ticks), ("sample_every", self.sample_every)] {
            at_least_one(field, v)?;
            if v > MAX_TICKS {
                return fail(
                    field,
                    v.to_string(),
                    &format!("at most {MAX_TICKS} ticks (10^11 s of simulated time)"),
                );
            }
        }

        let robot = &self.params.robot;
        real(
            "params.robot.body_radius",
            robot.body_radius,
            true,
            0.0,
            1.0,
            "a radius in (0, 1] m",
        )?;
        real(
            "params.robot.wheel_distance",
            robot.wheel_distance,
            true,
            0.0,
            1.0,
            "a distance in (0, 1] m",
        )?;
        real(
            "params.robot.wheel_speed",
            robot.wheel_speed,
            true,
            0.0,
            10.0,
            "a speed in (0, 10] m/s",
        )?;
        real(
            "params.robot.proximity_range",
            robot.proximity_range,
            true,
            0.0,
            1.0,
            "a range in (0, 1] m",
        )?;
        probability("params.robot.obstacle_threshold", robot.obstacle_threshold)?;
        for (k, [x, y]) in robot.ground_sensors.iter().enumerate() {
            if x.hypot(*y) >= robot.body_radius || !x.is_finite() || !y.is_finite() {
                return fail(
                    &format!("params.robot.ground_sensors[{k}]"),
                    format!("[{x}, {y}]"),
                    "a point inside the body disc",
                );
            }
        }
        let rab = &self.params.rab;
        real(
            "params.rab.range",
            rab.range,
            false,
            0.0,
            100.0,
            "a range in [0, 100] m",
        )?;
        real(
            "params.rab.distance_noise",
            rab.distance_noise,
            false,
            0.0,
            10.0,
            "a relative standard deviation in [0, 10]",
        )?;
        probability("params.rab.packet_drop", rab.packet_drop)?;

        let c = &self.params.controller;
        ticks(
            "params.controller.step_ticks",
            c.step_ticks.into(),
            1,
            10_000_000,
        )?;
        if !(0.0..1.0).contains(&c.cauchy_rho) {
            return fail(
                "params.controller.cauchy_rho",
                number(c.cauchy_rho),
                "a number in [0, 1)",
            );
        }
        real(
            "params.controller.walk_sigma",
            c.walk_sigma,
            true,
            0.0,
            10.0,
            "a standard deviation in (0, 10] rad",
        )?;
        real(
            "params.controller.levy_mu",
            c.levy_mu,
            true,
            1.0,
            3.0,
            "an exponent in (1, 3]",
        )?;
        if c.walk == crate::params::Walk::Levy {
            ticks(
                "params.controller.levy_max_ticks",
                c.levy_max_ticks.into(),
                c.step_ticks.into(),
                10_000_000,
            )?;
        }
        probability("params.controller.stay_base", c.stay_base)?;
        if !(c.stay_gain >= 0.0 && c.stay_base + c.stay_gain <= 1.0) {
            return fail(
                "params.controller.stay_gain",
                number(c.stay_gain),
                "≥ 0 with stay_base + stay_gain ≤ 1",
            );
        }
        real(
            "params.controller.a",
            c.a,
            false,
            0.0,
            100.0,
            "a rate in [0, 100] per robot",
        )?;
        real(
            "params.controller.b",
            c.b,
            false,
            0.0,
            100.0,
            "a rate in [0, 100] per robot",
        )?;
        if let crate::params::Law::RememberedBand { k, .. } = c.law {
            if k > 1_000_000 {
                return fail(
                    "params.controller.law.k",
                    k.to_string(),
                    "a neighbour count in 0..=1000000",
                );
            }
        }
        if let crate::params::Law::Campo { theta, rho, s, .. } = c.law {
            probability("params.controller.law.theta", theta)?;
            real(
                "params.controller.law.rho",
                rho,
                false,
                0.0,
                1e9,
                "a number in [0, 10^9]",
            )?;
            if !(1..=1_000_000).contains(&s) {
                return fail(
                    "params.controller.law.s",
                    s.to_string(),
                    "a neighbour count in 1..=1000000",
                );
            }
        }
        ticks(
            "params.controller.stay_period",
            c.stay_period.into(),
            1,
            1_000_000,
        )?;
        ticks(
            "params.controller.leave_period",
            c.leave_period.into(),
            1,
            1_000_000,
        )?;
        if let Some(cap) = c.n_cap {
            if cap > 1_000_000 {
                return fail(
                    "params.controller.n_cap",
                    cap.to_string(),
                    "a count in 0..=1000000, or \"none\"",
                );
            }
        }
        if c.walk_in_max < c.walk_in_min {
            return fail(
                "params.controller.walk_in_max",
                c.walk_in_max.to_string(),
                &format!("≥ walk_in_min ({})", c.walk_in_min),
            );
        }
        ticks(
            "params.controller.walk_in_max",
            c.walk_in_max.into(),
            0,
            10_000_000,
        )?;
        ticks(
            "params.controller.border_turn_max",
            c.border_turn_max.into(),
            0,
            1_000_000,
        )?;
        real(
            "params.controller.border_budget_factor",
            c.border_budget_factor,
            true,
            0.0,
            100.0,
            "a factor in (0, 100]",
        )?;
        real(
            "params.controller.ground_noise",
            c.ground_noise,
            false,
            0.0,
            1.0,
            "a standard deviation in [0, 1] (reading units)",
        )?;
        real(
            "params.controller.ground_tolerance",
            c.ground_tolerance,
            true,
            0.0,
            0.5,
            "a reading distance in (0, 0.5]",
        )?;
        if let crate::params::ObstacleReaction::TimedCcw {
            min_ticks,
            max_ticks,
        } = c.obstacle
        {
            ticks(
                "params.controller.obstacle.min_ticks",
                min_ticks.into(),
                0,
                1_000_000,
            )?;
            ticks(
                "params.controller.obstacle.max_ticks",
                max_ticks.into(),
                1,
                1_000_000,
            )?;
            if min_ticks > max_ticks {
                return fail(
                    "params.controller.obstacle.max_ticks",
                    max_ticks.to_string(),
                    &format!("≥ min_ticks ({min_ticks}) and ≥ 1"),
                );
            }
        }

        for (k, s) in self.arena.sites.iter().enumerate() {
            if usize::from(s.kind) >= self.arena.kinds.len() {
                return fail(
                    &format!("arena.sites[{k}].kind"),
                    s.kind.to_string(),
                    &format!("one of the arena's {} kinds", self.arena.kinds.len()),
                );
            }
            positive(&format!("arena.sites[{k}].radius"), s.radius)?;
            if !(s.x.is_finite() && s.y.is_finite()) {
                return fail(
                    &format!("arena.sites[{k}]"),
                    format!("({}, {})", s.x, s.y),
                    "a finite centre",
                );
            }
            if s.x.hypot(s.y) + s.radius > self.arena.radius + 1e-9 {
                return fail(
                    &format!("arena.sites[{k}]"),
                    format!("centre ({}, {}), radius {}", s.x, s.y, s.radius),
                    &format!(
                        "a site inside the arena (wall radius {} m)",
                        self.arena.radius
                    ),
                );
            }
            for (j, t) in self.arena.sites[..k].iter().enumerate() {
                if (s.x - t.x).hypot(s.y - t.y) < s.radius + t.radius {
                    return fail(
                        &format!("arena.sites[{k}]"),
                        format!("centre ({}, {}), radius {}", s.x, s.y, s.radius),
                        &format!("a site that does not overlap arena.sites[{j}]"),
                    );
                }
            }
        }

        self.validate_kinds()?;
        self.validate_groups()?;
        if let Some(kind) = &self.resting_on {
            if self.resting_site().is_none() {
                let names: Vec<&str> = self.arena.kinds.iter().map(|k| k.name.as_str()).collect();
                return fail(
                    "resting_on",
                    format!("{kind:?}"),
                    &format!(
                        "the kind of a site of the arena (its sites are of {})",
                        names.join(", ")
                    ),
                );
            }
        }

        self.validate_lights()?;
        if let StartArea::Rect {
            x_min,
            y_min,
            x_max,
            y_max,
        } = self.start
        {
            let edges = [
                ("start.x_min", x_min),
                ("start.y_min", y_min),
                ("start.x_max", x_max),
                ("start.y_max", y_max),
            ];
            for (field, v) in edges {
                if !v.is_finite() {
                    return fail(field, number(v), "a finite number, m");
                }
            }
            if x_max - x_min < robot.body_radius || y_max - y_min < robot.body_radius {
                return fail(
                    "start",
                    format!("({x_min}, {y_min}) to ({x_max}, {y_max})"),
                    "a rectangle at least one body radius wide and high, x_min < x_max, y_min < y_max",
                );
            }
            let wall = self.arena.radius - robot.body_radius;
            let corner = x_min
                .abs()
                .max(x_max.abs())
                .hypot(y_min.abs().max(y_max.abs()));
            if corner > wall {
                return fail(
                    "start",
                    format!("({x_min}, {y_min}) to ({x_max}, {y_max})"),
                    &format!(
                        "a rectangle inside the arena: its far corner is {corner:.3} m from the centre, and centres may lie at most {wall:.3} m out"
                    ),
                );
            }
        }
        if let StartArea::Square { half_side } = self.start {
            positive("start.half_side", half_side)?;
            if half_side < robot.body_radius {
                return fail(
                    "start.half_side",
                    number(half_side),
                    "at least one body radius",
                );
            }
        }
        let capacity = self.robot_capacity();
        if self.robots > capacity {
            return fail(
                "robots",
                self.robots.to_string(),
                &format!(
                    "at most {capacity} robots, which fill half of the start area without overlap"
                ),
            );
        }
        crate::registry::check(self)
    }

    /// The largest swarm that rejection sampling can place: robot discs may
    /// cover at most half of the start area.
    pub fn robot_capacity(&self) -> u32 {
        let r = self.params.robot.body_radius;
        let wall = (self.arena.radius - r).max(0.0);
        let area = match self.start {
            StartArea::Disc => std::f64::consts::PI * wall * wall,
            StartArea::Square { half_side } => {
                let h = half_side.min(wall);
                4.0 * h * h
            }
            StartArea::Rect {
                x_min,
                y_min,
                x_max,
                y_max,
            } => ((x_max - x_min) * (y_max - y_min)).max(0.0),
        };
        let per_robot = std::f64::consts::PI * r * r;
        ((0.5 * area / per_robot).floor()).min(f64::from(u32::MAX)) as u32
    }
}

/// How far the flocking presets' floor reaches beyond the start square's
/// farthest corner, m: a swarm that moves the preset's 4.75 m to its light,
/// with room to spare, never meets the edge.
pub const FLOOR_MARGIN: f64 = 6.0;

/// The radius of the flocking presets' open floor for a start square of
/// centre (c, c) and half side `half`: flocking.argos's 15 m, or
/// [`FLOOR_MARGIN`] beyond the square's farthest corner if that is more
/// (more than 138 robots in the flocking preset, 1,620 in the conflict).
fn open_floor_radius(c: f64, half: f64) -> f64 {
    let corner = (c.abs() + half) * std::f64::consts::SQRT_2;
    (corner + FLOOR_MARGIN).max(15.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_match_table_one() {
        let s = Scenario::preset(Experiment::II, 50, 0.0, Profile::Paper).unwrap();
        assert_eq!(s.arena.radius, 6.47);
        assert_eq!(s.arena.sites.len(), 3);
        assert_eq!(s.arena.sites[1].x, 2.3);
        assert_eq!(s.arena.sites[1].radius, 1.4);
        let s = Scenario::preset(Experiment::III, 100, 0.0, Profile::Paper).unwrap();
        assert_eq!(s.arena.radius, 9.38);
        assert_eq!(
            s.arena
                .sites
                .iter()
                .filter(|s| s.kind == Colour::Black.id())
                .count(),
            2
        );
    }

    #[test]
    fn other_swarm_sizes_scale_with_sqrt_n() {
        let s = Scenario::preset(Experiment::I, 80, 0.0, Profile::Paper).unwrap();
        assert!((s.arena.radius - 8.0).abs() < 1e-12);
        assert!((s.arena.sites[0].radius - 1.8).abs() < 1e-12);
        assert!((s.arena.sites[0].x + 3.0).abs() < 1e-12);
    }

    #[test]
    fn argos_profile_uses_the_inner_face_of_the_arena_two_wall_and_square_start() {
        let s = Scenario::preset(Experiment::I, 100, 0.0, Profile::Argos2018).unwrap();
        // Boxes 5 cm thick centred on 9.16 m.
        assert!((s.arena.radius - 9.135).abs() < 1e-12, "{}", s.arena.radius);
        assert_eq!(s.start, StartArea::Square { half_side: 6.2 });
    }

    #[test]
    fn informed_count_rounds() {
        let mut s = Scenario::preset(Experiment::I, 50, 0.1, Profile::Paper).unwrap();
        assert_eq!(s.informed_count(), 5);
        s.informed = 0.33;
        assert_eq!(s.informed_count(), 17);
    }

    type Edit = fn(&mut Scenario);

    #[test]
    fn every_parameter_outside_its_range_is_refused_by_name() {
        let cases: &[(Edit, &str)] = &[
            (
                |s| s.params.robot.wheel_speed = 1e300,
                "params.robot.wheel_speed = 1e300: expected a speed in (0, 10] m/s",
            ),
            (
                |s| s.params.robot.wheel_speed = 0.0,
                "params.robot.wheel_speed = 0: expected a speed in (0, 10] m/s",
            ),
            (
                |s| s.params.robot.body_radius = 2.0,
                "params.robot.body_radius = 2: expected a radius in (0, 1] m",
            ),
            (
                |s| s.params.robot.wheel_distance = f64::NAN,
                "params.robot.wheel_distance = NaN: expected a distance in (0, 1] m",
            ),
            (
                |s| s.params.robot.proximity_range = 1.5,
                "params.robot.proximity_range = 1.5: expected a range in (0, 1] m",
            ),
            (
                |s| s.params.rab.range = 101.0,
                "params.rab.range = 101: expected a range in [0, 100] m",
            ),
            (
                |s| s.params.rab.distance_noise = f64::INFINITY,
                "params.rab.distance_noise = inf: expected a relative standard deviation in [0, 10]",
            ),
            (
                |s| s.params.controller.step_ticks = 10_000_001,
                "params.controller.step_ticks = 10000001: expected a number of ticks in 1..=10000000",
            ),
            (
                |s| s.params.controller.cauchy_rho = 1.0,
                "params.controller.cauchy_rho = 1: expected a number in [0, 1)",
            ),
            (
                |s| s.params.controller.stay_period = 0,
                "params.controller.stay_period = 0: expected a number of ticks in 1..=1000000",
            ),
            (
                |s| s.params.controller.leave_period = u32::MAX,
                "params.controller.leave_period = 4294967295: expected a number of ticks in 1..=1000000",
            ),
            (
                |s| s.params.controller.walk_in_max = 20_000_000,
                "params.controller.walk_in_max = 20000000: expected a number of ticks in 0..=10000000",
            ),
            (
                |s| s.params.controller.border_turn_max = 1_000_001,
                "params.controller.border_turn_max = 1000001: expected a number of ticks in 0..=1000000",
            ),
            (
                |s| s.params.controller.ground_noise = 2.0,
                "params.controller.ground_noise = 2: expected a standard deviation in [0, 1] (reading units)",
            ),
            (
                |s| s.params.controller.ground_tolerance = 0.6,
                "params.controller.ground_tolerance = 0.6: expected a reading distance in (0, 0.5]",
            ),
            (
                |s| {
                    s.params.controller.obstacle = crate::params::ObstacleReaction::TimedCcw {
                        min_ticks: 10,
                        max_ticks: 2_000_000,
                    }
                },
                "params.controller.obstacle.max_ticks = 2000000: expected a number of ticks in 1..=1000000",
            ),
            (
                |s| s.params.controller.a = -1e-300,
                "params.controller.a = -1e-300: expected a rate in [0, 100] per robot",
            ),
            (
                |s| s.params.controller.b = 100.5,
                "params.controller.b = 100.5: expected a rate in [0, 100] per robot",
            ),
            (
                |s| {
                    s.params.controller.law = crate::params::Law::Campo {
                        theta: 1.5,
                        rho: 1667.0,
                        s: 6,
                        integer: true,
                    }
                },
                "params.controller.law.theta = 1.5: expected a probability in [0, 1]",
            ),
            (
                |s| {
                    s.params.controller.law = crate::params::Law::Campo {
                        theta: 0.01,
                        rho: 1667.0,
                        s: 0,
                        integer: true,
                    }
                },
                "params.controller.law.s = 0: expected a neighbour count in 1..=1000000",
            ),
            (
                |s| {
                    s.params.controller.law = crate::params::Law::RememberedBand {
                        k: 2_000_000,
                        scope: crate::params::MemoryScope::All,
                        at: crate::params::RememberAt::Join,
                        lone_leaves: false,
                    }
                },
                "params.controller.law.k = 2000000: expected a neighbour count in 0..=1000000",
            ),
            (
                |s| s.params.controller.border_budget_factor = 1e9,
                "params.controller.border_budget_factor = 1000000000: expected a factor in (0, 100]",
            ),
            (
                |s| s.params.controller.n_cap = Some(1_000_001),
                "params.controller.n_cap = 1000001: expected a count in 0..=1000000, or \"none\"",
            ),
            (
                |s| s.informed = -0.1,
                "informed = -0.1: expected a proportion in [0, 1]",
            ),
        ];
        for profile in Profile::ALL {
            let base = Scenario::preset(Experiment::I, 20, 0.0, profile).unwrap();
            for (edit, message) in cases {
                let mut s = base.clone();
                edit(&mut s);
                let e = s.validate().unwrap_err().to_string();
                assert_eq!(&e, message);
            }
        }
        // The ends of the ranges are accepted.
        let mut s = Scenario::preset(Experiment::I, 20, 0.0, Profile::Paper).unwrap();
        s.params.robot.wheel_speed = 10.0;
        s.params.rab.range = 0.0;
        s.params.controller.step_ticks = 10_000_000;
        s.params.controller.n_cap = Some(0);
        s.validate().unwrap();
        // ground_tolerance's end, 0.5, is within its range, but it leaves
        // black (0) within the tolerance of the grey floor (0.498): refused
        // by the kinds check with the default kinds; an arena of white
        // sites alone takes it.
        s.params.controller.ground_tolerance = 0.5;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.starts_with("arena.kinds[0].reading = 0"), "{e}");
        assert!(e.contains("grey floor"), "{e}");
        s.arena.kinds.retain(|k| k.name == "white");
        s.arena.sites.retain(|site| site.kind == 1);
        for site in &mut s.arena.sites {
            site.kind = 0;
        }
        s.validate().unwrap();
    }

    #[test]
    fn swarms_beyond_the_fixed_bound_are_refused_with_the_memory_they_need() {
        let e = Scenario::preset(Experiment::I, 1_000_000_000, 0.0, Profile::Paper)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("robots = 1000000000: expected at most 50000000 robots")
                && e.contains("320 bytes")
                && e.contains("298.0 GiB"),
            "{e}"
        );
        let s = Scenario::preset(Experiment::I, MAX_ROBOTS, 0.0, Profile::Paper).unwrap();
        assert!(s.memory_bytes() < 16 << 30);
    }

    #[test]
    fn the_memory_estimate_bounds_what_a_world_holds() {
        for n in [1u32, 20, 1_000, 25_000] {
            let s = Scenario::preset(Experiment::III, n, 0.2, Profile::Paper).unwrap();
            let mut w = crate::World::new(&s, 3).unwrap();
            for _ in 0..50 {
                w.step();
            }
            let held = w.heap_bytes() as u64;
            assert!(held <= s.memory_bytes(), "N = {n}: {held} bytes held");
            if n >= 1_000 {
                let per = held / u64::from(n);
                assert!(per <= BYTES_PER_ROBOT, "N = {n}: {per} bytes per robot");
            }
        }
    }

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(number(1e300), "1e300");
        assert_eq!(number(-1.0), "-1");
        assert_eq!(number(0.1), "0.1");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(2.5e-7), "2.5e-7");
    }
}
