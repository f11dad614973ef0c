//! Controllers by name. A scenario's `[controller]` section names the
//! behaviour its robots run ([`ControllerSpec`]); this module turns that
//! name into a run. `aggregation` (the paper's finite-state machine, whose
//! parameters are the scenario's `params`) is built in. Any other
//! controller is registered once per process, before scenarios naming it
//! are read: a Rust controller with [`register_native`] (a crate outside
//! roost-core, see `examples/beeclust`), a batched one (Python) with
//! [`register`] and its own [`Runner`].
//!
//! Dispatch by name happens once per run; inside the run the world is a
//! `World<C>` of the concrete controller, so a robot-tick costs no dynamic
//! call.

use std::ops::ControlFlow;
use std::sync::{Arc, RwLock};

use serde::{Deserialize, Serialize};

use crate::control::Controller;
use crate::error::ScenarioError;
use crate::run::{RunResult, Stepping};
use crate::scenario::Scenario;
use crate::world::{Swarm, World};

/// The name of the built-in controller.
pub const AGGREGATION: &str = "aggregation";

/// The longest controller or parameter name, bytes.
pub const MAX_NAME_LEN: usize = 64;

/// The most parameters a controller section may give.
pub const MAX_PARAMS: usize = 256;

/// Which controller a scenario's robots run, and its parameters: part of
/// the scenario, so of the plan hash and of every store's identity. The
/// default (`aggregation`, no parameters) is left out of the canonical
/// text, so scenarios written before controllers had names keep their
/// hashes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerSpec {
    /// The registered name.
    pub name: String,
    /// The controller's own parameters, sorted by name (aggregation takes
    /// its parameters from the scenario's `params` and has none here).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<ControllerParam>,
}

/// One controller parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerParam {
    /// Its name.
    pub name: String,
    /// Its value.
    pub value: ParamValue,
}

/// A controller parameter's value, as a scenario file writes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// `true` or `false`.
    Bool(bool),
    /// A number (integers are read as numbers too).
    Number(f64),
    /// A string.
    Text(String),
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Number(v) => write!(f, "{v}"),
            ParamValue::Text(s) => write!(f, "{s:?}"),
        }
    }
}

impl Default for ControllerSpec {
    fn default() -> Self {
        ControllerSpec {
            name: AGGREGATION.into(),
            params: Vec::new(),
        }
    }
}

impl ControllerSpec {
    /// Controller `name` with `params` (sorted here).
    pub fn new(name: &str, mut params: Vec<ControllerParam>) -> ControllerSpec {
        params.sort_by(|a, b| a.name.cmp(&b.name));
        ControllerSpec {
            name: name.into(),
            params,
        }
    }

    /// Whether this is the built-in aggregation controller with no
    /// parameters (left out of the canonical text).
    pub fn is_default(&self) -> bool {
        *self == ControllerSpec::default()
    }

    /// The value of parameter `name`, if given.
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.params
            .iter()
            .find(|p| p.name == name)
            .map(|p| &p.value)
    }

    /// Parameter `name` as a number in `[lo, hi]`, `default` if absent;
    /// an error names `controller.params.<name>` otherwise.
    pub fn number(&self, name: &str, default: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
        let field = format!("controller.params.{name}");
        match self.get(name) {
            None => Ok(default),
            Some(ParamValue::Number(v)) if (lo..=hi).contains(v) => Ok(*v),
            Some(v) => Err(ScenarioError::Invalid {
                field,
                value: v.to_string(),
                expected: format!("a number in [{lo}, {hi}] ({} controller)", self.name),
            }),
        }
    }

    /// Refuses a parameter not in `known`, naming it and the known ones.
    pub fn only(&self, known: &[&str]) -> Result<(), ScenarioError> {
        match self
            .params
            .iter()
            .find(|p| !known.contains(&p.name.as_str()))
        {
            None => Ok(()),
            Some(p) => Err(ScenarioError::Invalid {
                field: format!("controller.params.{}", p.name),
                value: p.value.to_string(),
                expected: if known.is_empty() {
                    format!("no parameters: controller {} takes none here", self.name)
                } else {
                    format!("one of {} (controller {})", known.join(", "), self.name)
                },
            }),
        }
    }

    /// The section's own checks: name and parameter names short and
    /// printable, no parameter twice, finite numbers.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let fine = |s: &str| {
            !s.is_empty()
                && s.len() <= MAX_NAME_LEN
                && s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_.:".contains(c))
        };
        let expected =
            format!("1 to {MAX_NAME_LEN} characters of letters, digits, '-', '_', '.' or ':'");
        if !fine(&self.name) {
            return Err(ScenarioError::Invalid {
                field: "controller.name".into(),
                value: format!("{:?}", self.name),
                expected,
            });
        }
        if self.params.len() > MAX_PARAMS {
            return Err(ScenarioError::Invalid {
                field: "controller.params".into(),
                value: format!("{} parameters", self.params.len()),
                expected: format!("at most {MAX_PARAMS}"),
            });
        }
        for (k, p) in self.params.iter().enumerate() {
            let field = format!("controller.params.{}", p.name);
            if !fine(&p.name) {
                return Err(ScenarioError::Invalid {
                    field,
                    value: format!("{:?}", p.name),
                    expected: format!("a parameter name of {expected}"),
                });
            }
            if self.params[..k].iter().any(|q| q.name == p.name) {
                return Err(ScenarioError::Invalid {
                    field,
                    value: p.value.to_string(),
                    expected: "each parameter once".into(),
                });
            }
            match &p.value {
                ParamValue::Number(v) if !v.is_finite() => {
                    return Err(ScenarioError::Invalid {
                        field,
                        value: v.to_string(),
                        expected: "a finite number".into(),
                    })
                }
                ParamValue::Text(s) if s.len() > 4096 => {
                    return Err(ScenarioError::Invalid {
                        field,
                        value: format!("{} bytes of text", s.len()),
                        expected: "at most 4096 bytes".into(),
                    })
                }
                _ => {}
            }
        }
        Ok(())
    }
}

/// What the observer of a run sees after each tick.
pub type Observe<'o> = dyn FnMut(&Swarm) -> ControlFlow<()> + 'o;

/// A named controller's runs: what the registry holds.
pub trait Runner: Send + Sync {
    /// The name scenarios give it.
    fn name(&self) -> &str;

    /// Checks the scenario's controller parameters (and anything else the
    /// controller needs of the scenario), naming the field on error.
    fn check(&self, scenario: &Scenario) -> Result<(), ScenarioError>;

    /// One run of `scenario` with `seed`, calling `observe` after every
    /// tick; `None` if `observe` stopped it. A controller fault ends it
    /// with [`ScenarioError::Controller`].
    fn run(
        &self,
        scenario: &Scenario,
        seed: u64,
        stepping: Stepping,
        observe: &mut Observe<'_>,
    ) -> Result<Option<RunResult>, ScenarioError>;
}

/// A Rust controller under a name: built from the scenario by `make`, run
/// as a `World<C>`.
pub struct Native<C> {
    name: String,
    make: fn(&Scenario) -> Result<C, ScenarioError>,
}

impl<C: Controller> Native<C> {
    /// Controller `name`, built by `make` (which checks the parameters).
    pub fn new(name: &str, make: fn(&Scenario) -> Result<C, ScenarioError>) -> Native<C> {
        Native {
            name: name.into(),
            make,
        }
    }
}

impl<C: Controller> Runner for Native<C> {
    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self, scenario: &Scenario) -> Result<(), ScenarioError> {
        (self.make)(scenario).map(drop)
    }

    fn run(
        &self,
        scenario: &Scenario,
        seed: u64,
        stepping: Stepping,
        observe: &mut Observe<'_>,
    ) -> Result<Option<RunResult>, ScenarioError> {
        let controller = (self.make)(scenario)?;
        let spatial = scenario.robots as usize >= crate::world::SPATIAL_LAYOUT_THRESHOLD;
        let world = World::with_controller(scenario, seed, controller, spatial)?;
        crate::run::drive(world, scenario, stepping, observe)
    }
}

static REGISTRY: RwLock<Vec<Arc<dyn Runner>>> = RwLock::new(Vec::new());

/// Registers `runner` under its name, replacing one registered before
/// under the same name (a Python session redefining its controller).
/// The built-in name `aggregation` cannot be taken.
pub fn register(runner: Arc<dyn Runner>) -> Result<(), ScenarioError> {
    let name = runner.name().to_string();
    ControllerSpec::new(&name, Vec::new()).validate()?;
    if name == AGGREGATION || name == crate::flocking::FLOCKING {
        return Err(ScenarioError::Invalid {
            field: "controller.name".into(),
            value: format!("{name:?}"),
            expected: "a name other than the built-in aggregation and flocking".into(),
        });
    }
    let mut registry = REGISTRY.write().unwrap_or_else(|e| e.into_inner());
    registry.retain(|r| r.name() != name);
    registry.push(runner);
    Ok(())
}

/// Registers the Rust controller `C` under `name`, built by `make`.
pub fn register_native<C: Controller>(
    name: &str,
    make: fn(&Scenario) -> Result<C, ScenarioError>,
) -> Result<(), ScenarioError> {
    register(Arc::new(Native::new(name, make)))
}

/// Every controller name a scenario may give: `aggregation`, `flocking`, then the
/// registered ones in the order of registration.
pub fn names() -> Vec<String> {
    let registry = REGISTRY.read().unwrap_or_else(|e| e.into_inner());
    [AGGREGATION, crate::flocking::FLOCKING]
        .into_iter()
        .map(String::from)
        .chain(registry.iter().map(|r| r.name().to_string()))
        .collect()
}

/// The runner of a registered controller (not `aggregation`, which
/// [`crate::run::run_until`] runs directly).
pub fn lookup(name: &str) -> Result<Arc<dyn Runner>, ScenarioError> {
    let found = REGISTRY
        .read()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|r| r.name() == name)
        .cloned();
    found.ok_or_else(|| ScenarioError::Invalid {
        field: "controller.name".into(),
        value: format!("{name:?}"),
        expected: format!(
            "a registered controller: {} (a controller of another crate is registered by the program that runs it)",
            names().join(", ")
        ),
    })
}

/// Checks a scenario's controller section: a known name and parameters it
/// accepts.
pub fn check(scenario: &Scenario) -> Result<(), ScenarioError> {
    let spec = &scenario.controller;
    spec.validate()?;
    if spec.name == AGGREGATION {
        return spec.only(&[]).map_err(|e| match e {
            ScenarioError::Invalid { field, value, .. } => ScenarioError::Invalid {
                field,
                value,
                expected:
                    "no controller.params: aggregation's parameters are the scenario's [params]"
                        .into(),
            },
            other => other,
        });
    }
    if spec.name == crate::flocking::FLOCKING {
        return crate::flocking::Flocking::from_scenario(scenario).map(drop);
    }
    lookup(&spec.name)?.check(scenario)
}
