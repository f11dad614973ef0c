//! Expansion: the axes of a plan into cells (one resolved scenario each,
//! with its canonical key), first axis outermost.

use roost_core::{Profile, Scenario, ScenarioError};

use crate::scenario::ArenaPreset;

use super::{Axis, Base, CellSpec, Combine, PlanError, STRUCTURAL};

fn to_json(v: &toml::Value) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

pub(super) fn expand(
    base: &Base,
    axes: &[Axis],
    combine: Combine,
    replicates: u32,
) -> Result<Vec<CellSpec>, PlanError> {
    // Index tuples into the axes, first axis outermost.
    let mut tuples: Vec<Vec<usize>> = Vec::new();
    match combine {
        Combine::Zip => {
            let n = axes.first().map_or(1, |a| a.values.len());
            tuples.extend((0..n).map(|i| vec![i; axes.len()]));
        }
        Combine::Product => {
            tuples.push(Vec::new());
            for a in axes {
                tuples = tuples
                    .into_iter()
                    .flat_map(|t| {
                        (0..a.values.len()).map(move |i| {
                            let mut t = t.clone();
                            t.push(i);
                            t
                        })
                    })
                    .collect();
            }
        }
    }
    let mut cells = Vec::with_capacity(tuples.len());
    for (index, t) in tuples.into_iter().enumerate() {
        let vals: Vec<(&str, &toml::Value)> = axes
            .iter()
            .zip(&t)
            .map(|(a, &i)| (a.key.as_str(), &a.values[i]))
            .collect();
        let key = if vals.is_empty() {
            "base".to_string()
        } else {
            vals.iter()
                .map(|(k, v)| format!("{k}={}", crate::canonical::key_value(v)))
                .collect::<Vec<_>>()
                .join(";")
        };
        let scenario = cell_scenario(base, &vals).map_err(|cause| PlanError::Cell {
            cell: key.clone(),
            cause,
            at: None,
        })?;
        let params = serde_json::Value::Object(
            vals.iter()
                .map(|(k, v)| (k.to_string(), to_json(v)))
                .collect(),
        );
        cells.push(CellSpec {
            index,
            key,
            arena: match scenario.experiment {
                Some(e) => Some(e.roman().to_string()),
                None if base.scenario_toml.is_none() => {
                    let get = |k: &str| vals.iter().find(|(key, _)| *key == k).map(|(_, v)| *v);
                    Some(
                        get("arena")
                            .and_then(ArenaPreset::parse)
                            .unwrap_or(base.arena)
                            .name(),
                    )
                }
                None => None,
            },
            robots: scenario.robots,
            informed: scenario.informed,
            informed_count: scenario.informed_count(),
            profile: scenario.profile.name().to_string(),
            replicates,
            params,
            scenario,
        });
    }
    Ok(cells)
}

fn cell_scenario(base: &Base, vals: &[(&str, &toml::Value)]) -> Result<Scenario, ScenarioError> {
    let get = |k: &str| vals.iter().find(|(key, _)| *key == k).map(|(_, v)| *v);
    // Axis counts were checked against the field's range when the plan was
    // read; an out-of-range value is refused here too, never wrapped.
    let robots = match get("robots").and_then(|v| v.as_integer()) {
        None => base.robots,
        Some(i) => u32::try_from(i).map_err(|_| ScenarioError::Invalid {
            field: "robots".into(),
            value: i.to_string(),
            expected: format!("at most {} robots", roost_core::scenario::MAX_ROBOTS),
        })?,
    };
    let informed = get("informed")
        .and_then(|v| v.as_float())
        .unwrap_or(base.informed);
    let mut scenario = match &base.scenario_toml {
        Some(text) => {
            let mut s = crate::scenario::parse_scenario(text)?;
            s.robots = robots;
            s.informed = informed;
            s
        }
        None => {
            let arena = get("arena")
                .and_then(ArenaPreset::parse)
                .unwrap_or(base.arena);
            let profile = get("profile")
                .and_then(|v| v.as_str())
                .and_then(Profile::from_name)
                .unwrap_or(base.profile);
            if robots == 0 {
                return Err(ScenarioError::Invalid {
                    field: "robots".into(),
                    value: "0".into(),
                    expected: "at least 1 robot".into(),
                });
            }
            arena.scenario(robots, informed, profile)?
        }
    };
    scenario.ticks = base.ticks;
    scenario.sample_every = base.sample_every;
    // Groups first: `group.<name>` overrides set their proportions.
    let (groups, others): (Vec<_>, Vec<_>) =
        base.overrides.iter().partition(|(k, _)| k == "groups");
    for (k, v) in groups.into_iter().chain(others) {
        crate::scenario::set_parameter(&mut scenario, k, v.clone())?;
    }
    for (k, v) in vals {
        if !STRUCTURAL.contains(k) {
            crate::scenario::set_parameter(&mut scenario, k, (*v).clone())?;
        }
    }
    if base.scenario_toml.is_none()
        && matches!(
            get("arena")
                .and_then(ArenaPreset::parse)
                .unwrap_or(base.arena),
            ArenaPreset::BestOf(_)
        )
    {
        // The ring's start area follows the final layout parameters.
        scenario.apply_start_layout();
    }
    scenario.validate()?;
    Ok(scenario)
}
