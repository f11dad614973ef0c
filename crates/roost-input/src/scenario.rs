//! Scenario files: versioned TOML for one run's arena, swarm, profile and
//! parameter overrides, read into (and written from) a [`Scenario`] of
//! roost-core, which itself knows no file format.

use std::path::Path;

use serde::{Deserialize, Serialize};

use roost_core::params::{Params, Profile, StartArea};
use roost_core::scenario::{
    Arena, Experiment, Group, Kind, Light, Scenario, SiteSpec, DEFAULT_SAMPLE_EVERY, DEFAULT_TICKS,
    SCENARIO_VERSION,
};
use roost_core::{ControllerParam, ControllerSpec, ParamValue, ScenarioError};

/// A TOML error as a [`ScenarioError`]: toml's message carries "TOML parse
/// error at line L, column C" and the offending line; keep it whole.
pub fn parse_error(err: toml::de::Error) -> ScenarioError {
    ScenarioError::Parse {
        message: err.to_string().trim_end().to_string(),
    }
}

/// The largest scenario file read: 1 MiB (a scenario takes a few kB).
pub const MAX_SCENARIO_FILE_BYTES: u64 = 1 << 20;

/// Reads and validates a scenario file (at most
/// [`MAX_SCENARIO_FILE_BYTES`]).
pub fn read_scenario(path: &Path) -> Result<Scenario, ScenarioError> {
    let text =
        crate::read_bounded(path, MAX_SCENARIO_FILE_BYTES).map_err(|cause| ScenarioError::Io {
            path: path.display().to_string(),
            cause,
        })?;
    parse_scenario(&text).map_err(|e| e.in_file(path))
}

/// Parses and validates a scenario from TOML text (format below; every
/// key but `version` is optional).
///
/// ```toml
/// version = 1
/// profile = "paper"        # base parameter set: paper | argos-2018
/// robots = 20
/// informed = 0.1           # proportion rho_I of the paper's informed robots (black only)
/// ticks = 100000
/// sample_every = 100
/// resting_on = "white"     # robots accepting this kind start on its first site, just joined
/// [[groups]]               # further informed groups, in identity order
/// name = "A"
/// proportion = 0.1
/// accepts = ["white"]      # kinds its robots may rest on
/// [arena]
/// preset = 1               # experiment I, II or III (1, 2, 3), or "best-of-4", for `robots` ...
/// radius = 4.0             # ... or an explicit wall radius, m
/// walls = false            # an open arena: the radius is the floor's edge, sensed by nothing
/// [[arena.lights]]         # lights, for the light sensor (docs/MODEL.md §10)
/// x = 8.9
/// y = 2.7
/// height = 0.5             # m (default 0.5)
/// intensity = 3.0          # default 3
/// reach = 0.5              # the swarm reaches it when its centroid is this close, m (default 0.5)
/// seen_by = "informed"     # only this informed group senses it (default: every robot)
/// [[arena.kinds]]          # kinds of site (default: black 0, white 1); with sites
/// name = "red"
/// reading = 0.25           # ground reading in [0, 1], off grey (0.498 ± tolerance)
/// [[arena.sites]]          # explicit sites replace the preset's
/// kind = "red"             # or colour = "black" with the default kinds
/// x = -1.5
/// y = 0.0
/// radius = 0.9
/// [start]
/// kind = "disc"            # or kind = "square", half_side = 2.0, or kind = "rect", x_min, y_min, x_max, y_max
/// [params.controller]      # any field of roost_core::params, by name
/// a = 2.6
/// ```
pub fn parse_scenario(text: &str) -> Result<Scenario, ScenarioError> {
    let file: ScenarioFile = toml::from_str(text).map_err(parse_error)?;
    // The overrides under [params] are merged onto the profile's values
    // below; reading them once as typed parameters first gives an unknown
    // or mistyped key its line and column.
    toml::from_str::<ParamsCheck>(text).map_err(parse_error)?;
    file.resolve()
}

/// Applies a parameter override given as a dotted path into
/// [`Params`] (`controller.a`, `rab.range`, ...), one of the top-level
/// keys `robots`, `informed`, `ticks`, `sample_every`, `groups` (an array
/// of `{ name, proportion, accepts }` tables), or `group.<name>` (that
/// group's proportion). Re-validate afterwards.
pub fn set_parameter(
    scenario: &mut Scenario,
    path: &str,
    value: toml::Value,
) -> Result<(), ScenarioError> {
    let invalid = |expected: &str| ScenarioError::Invalid {
        field: path.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
    };
    match path {
        "robots" => {
            scenario.robots = value
                .as_integer()
                .and_then(|v| u32::try_from(v).ok())
                .ok_or_else(|| invalid("an integer in 1..=4294967295"))?
        }
        "informed" => scenario.informed = as_float(&value).ok_or_else(|| invalid("a number"))?,
        "ticks" => {
            scenario.ticks = value
                .as_integer()
                .and_then(|v| u64::try_from(v).ok())
                .ok_or_else(|| invalid("a positive integer"))?
        }
        "sample_every" => {
            scenario.sample_every = value
                .as_integer()
                .and_then(|v| u64::try_from(v).ok())
                .ok_or_else(|| invalid("a positive integer"))?
        }
        "groups" => {
            scenario.groups = value.clone().try_into().map_err(|e: toml::de::Error| {
                invalid(&format!(
                    "an array of groups {{ name, proportion, accepts = [kinds] }} ({})",
                    e.message().trim_end()
                ))
            })?
        }
        "resting_on" => {
            let kind = value
                .as_str()
                .ok_or_else(|| invalid("the name of a site kind (a string), e.g. \"white\""))?;
            scenario.resting_on = Some(kind.to_string());
        }
        "controller.name" => {
            let name = value
                .as_str()
                .ok_or_else(|| invalid("a controller name (a string)"))?;
            scenario.controller.name = name.to_string();
        }
        _ if path.starts_with("controller.params.") => {
            let name = &path["controller.params.".len()..];
            let v =
                param_value(&value).ok_or_else(|| invalid("a number, a boolean or a string"))?;
            let mut params = std::mem::take(&mut scenario.controller.params);
            params.retain(|p| p.name != name);
            params.push(ControllerParam {
                name: name.to_string(),
                value: v,
            });
            scenario.controller = ControllerSpec::new(&scenario.controller.name, params);
        }
        _ if path.starts_with("group.") => {
            let name = &path["group.".len()..];
            let p = as_float(&value).ok_or_else(|| invalid("a proportion in [0, 1]"))?;
            let known = scenario
                .groups
                .iter()
                .map(|g| format!("{:?}", g.name))
                .collect::<Vec<_>>()
                .join(", ");
            let group = scenario
                .groups
                .iter_mut()
                .find(|g| g.name == name)
                .ok_or_else(|| {
                    invalid(&format!(
                        "the proportion of a declared group (groups: {}): unknown group",
                        if known.is_empty() {
                            "none".to_string()
                        } else {
                            known
                        }
                    ))
                })?;
            group.proportion = p;
        }
        _ => {
            let path_in_params = path.strip_prefix("params.").unwrap_or(path);
            let mut table = toml::Table::new();
            insert_dotted(&mut table, path_in_params, value.clone());
            let layout = path_in_params.starts_with("layout.");
            scenario.params = merge_params(&scenario.params, table, "params").map_err(|e| {
                ScenarioError::Invalid {
                    field: format!("params.{path_in_params}"),
                    value: value.to_string(),
                    expected: match e {
                        ScenarioError::Parse { message } => {
                            expected_of(message.trim_start_matches("in [params]: ")).to_string()
                        }
                        other => other.to_string(),
                    },
                }
            })?;
            if layout {
                scenario.apply_layout();
            }
        }
    }
    Ok(())
}

/// What a value was expected to be, from a parser's message: serde's
/// "unknown variant `x`, expected `a` or `b`" says "`a` or `b`", since the
/// error names the field and its value already.
fn expected_of(message: &str) -> &str {
    message
        .strip_prefix("unknown variant `")
        .and_then(|m| m.split_once("`, expected "))
        .map_or(message, |(_, expected)| expected)
}

/// `scenario` as a TOML scenario file (the resolved values, so that
/// reading it back gives the same scenario).
pub fn scenario_to_toml(scenario: &Scenario) -> String {
    let file = ScenarioFileOut {
        version: SCENARIO_VERSION,
        profile: scenario.profile,
        robots: scenario.robots,
        informed: scenario.informed,
        groups: &scenario.groups,
        ticks: scenario.ticks,
        sample_every: scenario.sample_every,
        resting_on: scenario.resting_on.as_deref(),
        arena: &scenario.arena,
        start: scenario.start,
        params: &scenario.params,
        controller: (!scenario.controller.is_default())
            .then(|| controller_table(&scenario.controller)),
    };
    toml::to_string(&file).expect("a scenario always serialises to TOML")
}

fn as_float(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

fn insert_dotted(table: &mut toml::Table, path: &str, value: toml::Value) {
    match path.split_once('.') {
        None => {
            table.insert(path.to_string(), value);
        }
        Some((head, rest)) => {
            let entry = table
                .entry(head.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(inner) = entry {
                insert_dotted(inner, rest, value);
            }
        }
    }
}

/// Deep-merges `overrides` onto `base`; unknown keys are refused by serde
/// (`deny_unknown_fields`), so a typo never passes silently.
fn merge_params(
    base: &Params,
    overrides: toml::Table,
    section: &str,
) -> Result<Params, ScenarioError> {
    let mut merged = toml::Table::try_from(base).expect("Params always serialise to a table");
    deep_merge(&mut merged, overrides);
    toml::Value::Table(merged)
        .try_into()
        .map_err(|e: toml::de::Error| ScenarioError::Parse {
            message: format!("in [{section}]: {}", e.message()),
        })
}

fn deep_merge(base: &mut toml::Table, overrides: toml::Table) {
    for (key, value) in overrides {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => deep_merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// The scenario file as written by a user: everything optional but the
/// version, unknown keys refused.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    version: u32,
    profile: Option<String>,
    robots: Option<u32>,
    informed: Option<f64>,
    groups: Option<Vec<Group>>,
    ticks: Option<u64>,
    sample_every: Option<u64>,
    arena: Option<ArenaFile>,
    start: Option<StartArea>,
    resting_on: Option<String>,
    params: Option<toml::Table>,
    controller: Option<ControllerFile>,
}

/// A scenario file's `[controller]`: a registered name and the
/// controller's own parameters under `[controller.params]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerFile {
    name: String,
    params: Option<toml::Table>,
}

impl ControllerFile {
    fn resolve(self) -> Result<ControllerSpec, ScenarioError> {
        let params = self
            .params
            .unwrap_or_default()
            .into_iter()
            .map(|(name, v)| {
                let value = param_value(&v).ok_or_else(|| ScenarioError::Invalid {
                    field: format!("controller.params.{name}"),
                    value: v.to_string(),
                    expected: "a number, a boolean or a string".into(),
                })?;
                Ok(ControllerParam { name, value })
            })
            .collect::<Result<Vec<_>, ScenarioError>>()?;
        Ok(ControllerSpec::new(&self.name, params))
    }
}

/// A TOML value as a controller parameter, if it is a plain one.
fn param_value(v: &toml::Value) -> Option<ParamValue> {
    match v {
        toml::Value::Boolean(b) => Some(ParamValue::Bool(*b)),
        toml::Value::Integer(i) => Some(ParamValue::Number(*i as f64)),
        toml::Value::Float(f) => Some(ParamValue::Number(*f)),
        toml::Value::String(s) => Some(ParamValue::Text(s.clone())),
        _ => None,
    }
}

/// A scenario file's `[params]` as typed parameters (the other sections
/// are checked by [`ScenarioFile`]).
#[derive(Deserialize)]
struct ParamsCheck {
    #[serde(default)]
    #[allow(dead_code)]
    params: Option<Params>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ArenaFile {
    preset: Option<toml::Value>,
    radius: Option<f64>,
    kinds: Option<Vec<Kind>>,
    sites: Option<Vec<SiteSpec>>,
    walls: Option<bool>,
    lights: Option<Vec<Light>>,
}

#[derive(Serialize)]
struct ScenarioFileOut<'a> {
    version: u32,
    profile: Profile,
    robots: u32,
    informed: f64,
    #[serde(skip_serializing_if = "<[Group]>::is_empty")]
    groups: &'a [Group],
    ticks: u64,
    sample_every: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    resting_on: Option<&'a str>,
    start: StartArea,
    arena: &'a Arena,
    params: &'a Params,
    #[serde(skip_serializing_if = "Option::is_none")]
    controller: Option<toml::Table>,
}

/// A controller section as a TOML table: `name`, and `params` if it has
/// any (what a scenario file's `[controller]` holds).
pub fn controller_table(spec: &ControllerSpec) -> toml::Table {
    let params: toml::Table = spec
        .params
        .iter()
        .map(|p| {
            let v = match &p.value {
                ParamValue::Bool(b) => toml::Value::Boolean(*b),
                ParamValue::Number(x) => toml::Value::Float(*x),
                ParamValue::Text(t) => toml::Value::String(t.clone()),
            };
            (p.name.clone(), v)
        })
        .collect();
    let mut table = toml::Table::new();
    table.insert("name".into(), toml::Value::String(spec.name.clone()));
    if !params.is_empty() {
        table.insert("params".into(), toml::Value::Table(params));
    }
    table
}

/// A preset arena: one of the paper's three, or a best-of-n ring.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArenaPreset {
    /// Experiment I, II or III of the paper.
    Paper(Experiment),
    /// n sites of n kinds on a ring ([`Arena::best_of`]).
    BestOf(u8),
    /// ARGoS's flocking example ([`Scenario::flocking`]): an open arena
    /// with a light sensed by the informed robots, and the flocking
    /// controller.
    Flocking,
    /// Couzin's conflict with the lights θ degrees apart
    /// ([`Scenario::flocking_conflict`]).
    Conflict(u8),
}

impl ArenaPreset {
    /// Reads "I", "II", "III", 1, 2, 3, "best-of-n" (2 ≤ n ≤ 6),
    /// "flocking" or "conflict-θ" (θ whole degrees, 0 to 180).
    pub fn parse(v: &toml::Value) -> Option<ArenaPreset> {
        match v {
            toml::Value::Integer(i) => u8::try_from(*i)
                .ok()
                .and_then(Experiment::from_number)
                .map(ArenaPreset::Paper),
            toml::Value::String(s) => ArenaPreset::from_name(s),
            _ => None,
        }
    }

    /// [`ArenaPreset::parse`] of a name ("1" for arena I too).
    pub fn from_name(name: &str) -> Option<ArenaPreset> {
        let paper = |n: u8| Experiment::from_number(n).map(ArenaPreset::Paper);
        match name {
            "I" | "1" => paper(1),
            "II" | "2" => paper(2),
            "III" | "3" => paper(3),
            "flocking" => Some(ArenaPreset::Flocking),
            other if other.starts_with("conflict-") => {
                let theta: u8 = other.strip_prefix("conflict-")?.parse().ok()?;
                (theta <= 180).then_some(ArenaPreset::Conflict(theta))
            }
            other => {
                let n: u8 = other.strip_prefix("best-of-")?.parse().ok()?;
                (2..=roost_core::scenario::MAX_BEST_OF as u8)
                    .contains(&n)
                    .then_some(ArenaPreset::BestOf(n))
            }
        }
    }

    /// "I", "II", "III" or "best-of-n": the name in plans and cell keys.
    pub fn name(self) -> String {
        match self {
            ArenaPreset::Paper(e) => e.roman().to_string(),
            ArenaPreset::BestOf(n) => format!("best-of-{n}"),
            ArenaPreset::Flocking => "flocking".to_string(),
            ArenaPreset::Conflict(theta) => format!("conflict-{theta}"),
        }
    }

    /// What the presets accept, for error messages.
    pub const EXPECTED: &'static str =
        "an arena \"I\", \"II\", \"III\" (or 1, 2, 3), \"best-of-n\" with 2 ≤ n ≤ 6, \"flocking\", or \"conflict-θ\" with θ in 0 to 180 degrees (whole degrees)";

    /// The preset's scenario with N robots, rho_I and a profile.
    pub fn scenario(
        self,
        robots: u32,
        informed: f64,
        profile: Profile,
    ) -> Result<Scenario, ScenarioError> {
        match self {
            ArenaPreset::Paper(e) => Scenario::preset(e, robots, informed, profile),
            ArenaPreset::BestOf(n) => Scenario::best_of(usize::from(n), robots, informed, profile),
            ArenaPreset::Flocking | ArenaPreset::Conflict(_) => {
                let mut s = match self {
                    ArenaPreset::Conflict(theta) => {
                        Scenario::flocking_conflict(robots, informed, f64::from(theta))?
                    }
                    _ => Scenario::flocking(robots, informed)?,
                };
                s.profile = profile;
                s.params = profile.params();
                s.validate()?;
                Ok(s)
            }
        }
    }
}

impl ScenarioFile {
    fn resolve(self) -> Result<Scenario, ScenarioError> {
        if self.version != SCENARIO_VERSION {
            return Err(ScenarioError::Version {
                found: self.version,
                supported: SCENARIO_VERSION,
            });
        }
        let profile = match self.profile.as_deref() {
            None => Profile::Paper,
            Some(name) => Profile::from_name(name).ok_or_else(|| ScenarioError::Invalid {
                field: "profile".into(),
                value: format!("{name:?}"),
                expected: "\"paper\" or \"argos-2018\"".into(),
            })?,
        };
        let robots = self.robots.unwrap_or(20);
        let arena_file = self.arena.unwrap_or(ArenaFile {
            preset: Some(toml::Value::Integer(1)),
            radius: None,
            kinds: None,
            sites: None,
            walls: None,
            lights: None,
        });
        let preset = match &arena_file.preset {
            None => None,
            Some(v) => Some(ArenaPreset::parse(v).ok_or_else(|| ScenarioError::Invalid {
                field: "arena.preset".into(),
                value: v.to_string(),
                expected: ArenaPreset::EXPECTED.into(),
            })?),
        };
        // The conflict preset makes its informed groups from rho_I.
        let conflict = matches!(preset, Some(ArenaPreset::Conflict(_)));
        let preset_informed = if conflict {
            self.informed.unwrap_or(0.0)
        } else {
            0.0
        };
        let mut scenario = match preset {
            Some(p) => {
                let mut s = p.scenario(robots.max(1), preset_informed, profile)?;
                s.robots = robots;
                s
            }
            None => Scenario {
                arena: Arena {
                    radius: 0.0,
                    kinds: Kind::defaults(),
                    sites: Vec::new(),
                    walls: true,
                    lights: Vec::new(),
                },
                robots,
                informed: 0.0,
                groups: Vec::new(),
                profile,
                params: profile.params(),
                start: StartArea::Disc,
                ticks: DEFAULT_TICKS,
                sample_every: DEFAULT_SAMPLE_EVERY,
                experiment: None,
                controller: ControllerSpec::default(),
                resting_on: None,
            },
        };
        // Parameters first: their layout rebuilds a preset arena, and what
        // the file says of the wall, the sites and the start area then wins.
        if let Some(overrides) = self.params {
            scenario.params = merge_params(&scenario.params, overrides, "params")?;
            scenario.apply_layout();
            if matches!(preset, Some(ArenaPreset::BestOf(_))) {
                scenario.apply_start_layout();
            }
        }
        if let Some(r) = arena_file.radius {
            scenario.arena.radius = r;
        } else if preset.is_none() {
            return Err(ScenarioError::Invalid {
                field: "arena.radius".into(),
                value: "(missing)".into(),
                expected: "a wall radius in m, or arena.preset = 1, 2 or 3".into(),
            });
        }
        match (arena_file.kinds, arena_file.sites) {
            (kinds, Some(sites)) => {
                scenario.arena = Arena::from_spec(scenario.arena.radius, kinds, &sites)?;
                scenario.experiment = None;
            }
            (Some(kinds), None) => {
                return Err(ScenarioError::Invalid {
                    field: "arena.kinds".into(),
                    value: format!("{} kinds", kinds.len()),
                    expected: "[[arena.sites]] too: declared kinds are for the file's own sites (a preset's sites have the preset's kinds)".into(),
                })
            }
            (None, None) => {}
        }
        if let Some(walls) = arena_file.walls {
            scenario.arena.walls = walls;
        }
        if let Some(lights) = arena_file.lights {
            scenario.arena.lights = lights;
        }
        if arena_file.radius.is_some() || !scenario.arena.walls || !scenario.arena.lights.is_empty()
        {
            scenario.experiment = None;
        }
        if !conflict {
            scenario.informed = self.informed.unwrap_or(0.0);
        }
        if let Some(groups) = self.groups {
            scenario.groups = groups;
        } else if !conflict {
            scenario.groups = Vec::new();
        }
        scenario.ticks = self.ticks.unwrap_or(DEFAULT_TICKS);
        scenario.sample_every = self.sample_every.unwrap_or(DEFAULT_SAMPLE_EVERY);
        if let Some(start) = self.start {
            scenario.start = start;
        }
        scenario.resting_on = self.resting_on;
        if let Some(controller) = self.controller {
            scenario.controller = controller.resolve()?;
        }
        scenario.validate()?;
        Ok(scenario)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_round_trip() {
        let mut s = Scenario::preset(Experiment::III, 50, 0.3, Profile::Argos2018).unwrap();
        s.experiment = None;
        let back = parse_scenario(&scenario_to_toml(&s)).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn overrides_reach_the_params() {
        let s = parse_scenario(
            "version = 1\nrobots = 50\n[arena]\npreset = 2\n[params.controller]\na = 1.5\nn_cap = 6\n",
        )
        .unwrap();
        assert_eq!(s.params.controller.a, 1.5);
        assert_eq!(s.params.controller.n_cap, Some(6));
        assert_eq!(s.arena.radius, 6.47);
        let mut s = s;
        set_parameter(&mut s, "controller.b", toml::Value::Float(3.0)).unwrap();
        assert_eq!(s.params.controller.b, 3.0);
        set_parameter(&mut s, "params.rab.range", toml::Value::Float(2.0)).unwrap();
        assert_eq!(s.params.rab.range, 2.0);
        // A bad choice names the field, the value and the choices, once.
        let e = set_parameter(&mut s, "rab.counted", toml::Value::String("all".into()))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "params.rab.counted = \"all\": expected one of `stay`, `every-robot`, `informed-stay`"
        );
        set_parameter(
            &mut s,
            "rab.counted",
            toml::Value::String("every-robot".into()),
        )
        .unwrap();
        assert_eq!(
            s.params.rab.counted,
            roost_core::params::RabCounted::EveryRobot
        );
    }

    fn err(text: &str) -> String {
        parse_scenario(text).unwrap_err().to_string()
    }

    #[test]
    fn bad_files_name_the_problem() {
        assert!(err("version = 2\n").contains("version 2"));
        let e = err("version = 1\nrobotz = 3\n");
        assert!(e.contains("robotz"), "{e}");
        assert!(e.contains("line 2"), "{e}");
        let e = err("version = 1\nrobots = [\n");
        assert!(e.contains("line"), "{e}");
        let e = err("version = 1\n[params.controller]\naa = 3\n");
        assert!(e.contains("aa") && e.contains("line 3, column 1"), "{e}");
        let e = err("version = 1\nprofile = \"argos-2018\"\n[params]\nrab.range = \"far\"\n");
        assert!(e.contains("line 4") && e.contains("range"), "{e}");
        let e = err("version = 1\n[arena]\nradius = 3\n[[arena.sites]]\ncolour = \"black\"\nx = 2.5\ny = 0\nradius = 1\n");
        assert!(
            e.contains("arena.sites[0]") && e.contains("inside the arena"),
            "{e}"
        );
        let e = err("version = 1\n[arena]\nradius = 5\n[[arena.sites]]\ncolour = \"black\"\nx = 0\ny = 0\nradius = 1\n[[arena.sites]]\ncolour = \"white\"\nx = 1.5\ny = 0\nradius = 1\n");
        assert!(e.contains("overlap"), "{e}");
        let e = err("version = 1\n[arena]\nradius = -1\n");
        assert!(e.contains("arena.radius = -1"), "{e}");
        let e = err("version = 1\nrobots = 1000\n[arena]\nradius = 2\n");
        assert!(e.contains("robots = 1000") && e.contains("at most"), "{e}");
        let e = err("version = 1\ninformed = 1.5\n");
        assert!(e.contains("informed = 1.5"), "{e}");
        let e = err("version = 1\nprofile = \"fast\"\n");
        assert!(e.contains("profile"), "{e}");
    }
}
