//! One run as its front ends describe it: the options of `roost run` (and
//! of `roost view`, `roost render` and the Python package's `roost.run` and
//! `roost.World`) that make its scenario, and the JSON object of its
//! result. One mapping, so that the command line and Python give the same
//! scenario, hence the same bits, for the same options.

use std::path::PathBuf;

use roost_core::{Experiment, Profile, RunResult, Scenario, ScenarioError};

use crate::scenario::{parse_scenario, read_scenario, set_parameter, ArenaPreset};

/// Where a run's scenario comes from when it is not a paper preset.
#[derive(Clone, Debug, PartialEq)]
pub enum ScenarioSource {
    /// A scenario file (TOML, versioned).
    File(PathBuf),
    /// The text of a scenario file (Python passes a dict as TOML).
    Toml(String),
}

/// The options that define one run's scenario. Every field is optional;
/// what is left out takes the default of `roost run` (arena I, 20 robots,
/// rho_I = 0, profile paper, 100,000 ticks sampled every 100; the
/// flocking presets: 10 robots, rho_I = 1, 3,000 ticks sampled every 10)
/// or, with a scenario file, the file's value.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunOptions {
    /// A preset arena (the paper's I, II, III, best-of-n, flocking,
    /// conflict-θ: [`ArenaPreset`]). Not with `scenario`.
    pub arena: Option<ArenaPreset>,
    /// A scenario file or its text; the options below then override it.
    pub scenario: Option<ScenarioSource>,
    /// Swarm size N. With a preset, the arena is sized for it.
    pub robots: Option<u32>,
    /// Proportion of informed robots rho_I in [0, 1].
    pub informed: Option<f64>,
    /// Parameter profile. Not with `scenario` (the file names its own).
    pub profile: Option<Profile>,
    /// Run length, ticks of 0.1 s.
    pub ticks: Option<u64>,
    /// Metric sampling period, ticks.
    pub sample_every: Option<u64>,
    /// Parameter overrides by dotted path (`controller.a`, `rab.range`),
    /// applied last, in order (see [`set_parameter`]).
    pub overrides: Vec<(String, toml::Value)>,
}

fn invalid(field: &str, value: impl ToString, expected: &str) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

impl RunOptions {
    /// The validated scenario these options describe.
    pub fn scenario(&self) -> Result<Scenario, ScenarioError> {
        let mut scenario = match &self.scenario {
            Some(source) => {
                if let Some(a) = self.arena {
                    return Err(invalid(
                        "arena",
                        a.name(),
                        "no arena with a scenario (the scenario sets its arena)",
                    ));
                }
                if let Some(p) = self.profile {
                    return Err(invalid(
                        "profile",
                        p.name(),
                        "no profile with a scenario (set profile in the scenario)",
                    ));
                }
                match source {
                    ScenarioSource::File(path) => read_scenario(path)?,
                    ScenarioSource::Toml(text) => parse_scenario(text)?,
                }
            }
            None => {
                let preset = self.arena.unwrap_or(ArenaPreset::Paper(Experiment::I));
                // flocking.argos's swarm: ten robots, every one sensing the light.
                let flocking = matches!(preset, ArenaPreset::Flocking | ArenaPreset::Conflict(_));
                let robots = self.robots.unwrap_or(if flocking { 10 } else { 20 });
                if robots == 0 {
                    // Before the preset, whose arena would have radius 0.
                    return Err(invalid("robots", 0, "at least 1 robot"));
                }
                let informed = self.informed.unwrap_or(if flocking { 1.0 } else { 0.0 });
                let profile = self.profile.unwrap_or(Profile::Paper);
                // The conflict splits its informed robots into groups as
                // it is built: it needs rho_I now.
                if !(0.0..=1.0).contains(&informed) {
                    return Err(invalid("informed", informed, "a proportion in [0, 1]"));
                }
                preset.scenario(robots, informed, profile)?
            }
        };
        if let Some(n) = self.robots {
            scenario.robots = n;
        }
        // A preset was built with rho_I (the conflict's groups hold it).
        if let (Some(rho), Some(_)) = (self.informed, &self.scenario) {
            scenario.informed = rho;
        }
        if let Some(t) = self.ticks {
            scenario.ticks = t;
        }
        if let Some(k) = self.sample_every {
            scenario.sample_every = k;
        }
        for (key, value) in &self.overrides {
            set_parameter(&mut scenario, key, value.clone())?;
        }
        scenario.validate()?;
        Ok(scenario)
    }
}

/// Parses one `KEY=VALUE` override of `roost run --set`: the value is read
/// as a TOML value (`2.5`, `true`, `[1, 2]`, `"none"`), or taken as a
/// string if it is not one (`--set controller.n_cap=none`).
pub fn parse_override(text: &str) -> Result<(String, toml::Value), ScenarioError> {
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| invalid("--set", text, "KEY=VALUE, e.g. controller.a=2.0"))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(invalid("--set", text, "KEY=VALUE with a parameter name"));
    }
    let value = value.trim();
    let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    Ok((key.to_string(), parsed))
}

/// The JSON object of `roost run --json`, a stable contract for scripts
/// (docs/guide/cli.md lists its keys). `roost.run` in Python has the same fields.
pub fn result_json(scenario: &Scenario, result: &RunResult) -> serde_json::Value {
    let sites: Vec<serde_json::Value> = scenario
        .arena
        .sites
        .iter()
        .zip(&result.final_counts)
        .map(|(s, &count)| {
            serde_json::json!({
                "colour": scenario.arena.kinds[usize::from(s.kind)].name,
                "x": s.x,
                "y": s.y,
                "radius": s.radius,
                "count": count,
            })
        })
        .collect();
    let kinds: Vec<serde_json::Value> = scenario
        .arena
        .kinds
        .iter()
        .enumerate()
        .map(|(k, kind)| {
            serde_json::json!({
                "name": kind.name,
                "reading": kind.reading,
                "largest": result.largest[k],
                "phi": result.phi[k],
            })
        })
        .collect();
    let groups: Vec<serde_json::Value> = scenario
        .all_groups()
        .iter()
        .zip(&result.group_counts)
        .map(|(g, &n)| {
            serde_json::json!({
                "name": g.name,
                "proportion": g.proportion,
                "robots": n,
                "accepts": g.accepts,
            })
        })
        .collect();
    let mut json = serde_json::json!({
        "roost_version": env!("CARGO_PKG_VERSION"),
        "phi_b": result.phi_b,
        "phi_w": result.phi_w,
        "sites": sites,
        "kinds": kinds,
        "winner": result.winner.map(|k| scenario.arena.kinds[usize::from(k)].name.clone()),
        "groups": groups,
        "ticks": result.ticks,
        "sample_every": scenario.sample_every,
        "seed": result.seed,
        "robots": result.robots,
        "informed": result.informed,
        "informed_fraction": scenario.informed,
        "profile": scenario.profile.name(),
        "controller": serde_json::to_value(&scenario.controller).expect("a controller section is plain data"),
        "arena": scenario.experiment.map(|e| e.roman()),
        "arena_radius": scenario.arena.radius,
        "first_tick_over_90": result.first_tick_over_90,
        "wall_seconds": result.wall_seconds,
        "robot_ticks_per_second": result.robot_ticks_per_second(),
    });
    if let (Some(flock), serde_json::Value::Object(map)) = (&result.flock, &mut json) {
        map.insert("flock".into(), flock_json(scenario, flock));
    }
    json
}

/// The flocking metrics of a run with lights: the last sample, the light
/// reached first and when, and the time course.
fn flock_json(scenario: &Scenario, flock: &roost_core::flock::FlockResult) -> serde_json::Value {
    let last = flock.last();
    let lights: Vec<serde_json::Value> = (scenario.arena.lights.iter().enumerate())
        .map(|(l, light)| {
            serde_json::json!({
                "x": light.x,
                "y": light.y,
                "reach": light.reach,
                "seen_by": light.seen_by,
                "distance": last.map(|s| s.light_distance[l]),
            })
        })
        .collect();
    serde_json::json!({
        "lights": lights,
        "reached": flock.reached,
        "reach_tick": flock.reach_tick,
        "bearing": flock.bearing(),
        "centroid": last.map(|s| [s.centroid.0, s.centroid.1]),
        "polarisation": last.map(|s| s.polarisation),
        "cohesion": last.map(|s| s.cohesion),
        "groups": last.map(|s| s.groups),
        "largest_group": last.map(|s| s.largest_group),
        "series": {
            "ticks": flock.ticks,
            "light_distance": flock.samples.iter().map(|s| s.light_distance.clone()).collect::<Vec<_>>(),
            "polarisation": flock.samples.iter().map(|s| s.polarisation).collect::<Vec<_>>(),
            "cohesion": flock.samples.iter().map(|s| s.cohesion).collect::<Vec<_>>(),
            "groups": flock.samples.iter().map(|s| s.groups).collect::<Vec<_>>(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_command_lines() {
        let s = RunOptions::default().scenario().unwrap();
        assert_eq!(
            s,
            Scenario::preset(Experiment::I, 20, 0.0, Profile::Paper).unwrap()
        );
    }

    #[test]
    fn options_and_overrides_apply_in_order() {
        let opts = RunOptions {
            arena: Some(ArenaPreset::Paper(Experiment::III)),
            robots: Some(50),
            informed: Some(0.2),
            profile: Some(Profile::Argos2018),
            ticks: Some(500),
            sample_every: Some(7),
            overrides: vec![
                parse_override("controller.a=2.5").unwrap(),
                parse_override("rab.range = 1.5").unwrap(),
                parse_override("controller.n_cap=none").unwrap(),
            ],
            ..RunOptions::default()
        };
        let s = opts.scenario().unwrap();
        assert_eq!(s.arena.sites.len(), 4);
        assert_eq!(
            (s.robots, s.informed, s.ticks, s.sample_every),
            (50, 0.2, 500, 7)
        );
        assert_eq!(s.profile, Profile::Argos2018);
        assert_eq!(s.params.controller.a, 2.5);
        assert_eq!(s.params.rab.range, 1.5);
        assert_eq!(s.params.controller.n_cap, None);
    }

    #[test]
    fn the_flocking_presets_default_to_flocking_argos_swarm() {
        let s = RunOptions {
            arena: Some(ArenaPreset::Flocking),
            ..RunOptions::default()
        }
        .scenario()
        .unwrap();
        assert_eq!(s, Scenario::flocking(10, 1.0).unwrap());
        let s = RunOptions {
            arena: Some(ArenaPreset::Conflict(90)),
            robots: Some(50),
            informed: Some(0.4),
            ..RunOptions::default()
        }
        .scenario()
        .unwrap();
        assert_eq!(s, Scenario::flocking_conflict(50, 0.4, 90.0).unwrap());
    }

    #[test]
    fn bad_options_name_the_field() {
        let err = |o: RunOptions| o.scenario().unwrap_err().to_string();
        let e = err(RunOptions {
            robots: Some(0),
            ..RunOptions::default()
        });
        assert_eq!(e, "robots = 0: expected at least 1 robot");
        // rho_I is checked before the conflict splits it into groups.
        let e = err(RunOptions {
            arena: Some(ArenaPreset::Conflict(60)),
            informed: Some(1.5),
            ..RunOptions::default()
        });
        assert_eq!(e, "informed = 1.5: expected a proportion in [0, 1]");
        let e = err(RunOptions {
            informed: Some(1.5),
            ..RunOptions::default()
        });
        assert_eq!(e, "informed = 1.5: expected a proportion in [0, 1]");
        let e = err(RunOptions {
            scenario: Some(ScenarioSource::Toml("version = 1\n".into())),
            arena: Some(ArenaPreset::Paper(Experiment::I)),
            ..RunOptions::default()
        });
        assert!(e.starts_with("arena = I: expected no arena"), "{e}");
        let e = err(RunOptions {
            overrides: vec![parse_override("controller.nope=1").unwrap()],
            ..RunOptions::default()
        });
        assert!(e.contains("params.controller.nope"), "{e}");
        assert!(parse_override("controller.a").is_err());
        assert!(parse_override("=3").is_err());
    }
}
