//! Python controllers: an object called once per control tick with the
//! observations of every robot as numpy arrays, answering every robot's
//! wheels (roost_core::batch). The same object runs in `roost.World`,
//! `roost.run` and `roost.sweep`: it is registered in roost-core's
//! registry as `python:<name>`, so its name and parameters are part of
//! each scenario's identity.

use std::sync::Arc;

use numpy::{PyArray1, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use roost_core::batch::{Batched, Observations};
use roost_core::control::{Fault, Sensors};
use roost_core::registry::{self, Observe, Runner};
use roost_core::run::{RunResult, Stepping};
use roost_core::{ground_half_range, Led, LIGHT_SENSORS};
use roost_core::{
    ControllerParam, ControllerSpec, Motion, ParamValue, Scenario, ScenarioError, State, World,
};

/// The prefix of a Python controller's registered name.
pub const PREFIX: &str = "python:";

/// A Python controller: the object, its registered name, the sensors its
/// observations carry and its parameters.
pub struct PyController {
    pub name: String,
    pub sensors: Sensors,
    pub params: Vec<ControllerParam>,
    /// The camera's ground half range, m, from the `camera_aperture`
    /// parameter (degrees).
    camera_half_range: f64,
    object: Py<PyAny>,
}

/// The camera aperture, degrees, without a `camera_aperture` parameter:
/// the flocking controller's (flocking.argos's).
fn default_aperture() -> f64 {
    roost_core::flocking::PARAMS
        .iter()
        .find(|(name, _)| *name == "camera_aperture")
        .map_or(80.0, |&(_, degrees)| degrees)
}

fn bad(field: &str, value: String, expected: &str) -> PyErr {
    PyValueError::new_err(format!("controller.{field} = {value}: expected {expected}"))
}

impl PyController {
    /// Reads `object`'s `name` (str), `sensors` (names) and `params`
    /// (a dict of numbers, booleans and strings, optional); it must be
    /// callable.
    pub fn from_object(object: &Bound<'_, PyAny>) -> PyResult<PyController> {
        if !object.is_callable() {
            return Err(bad(
                "object",
                object.repr()?.to_string(),
                "a callable: controller(observations) -> wheels",
            ));
        }
        let name: String = match object.getattr("name") {
            Ok(n) => n
                .cast::<PyString>()
                .map_err(|_| {
                    bad(
                        "name",
                        n.repr().map_or_else(|_| "?".into(), |r| r.to_string()),
                        "a string",
                    )
                })?
                .to_string(),
            Err(_) => {
                return Err(bad(
                    "name",
                    "(missing)".into(),
                    "a `name` attribute: the controller's name in scenarios and stores",
                ))
            }
        };
        let full = format!("{PREFIX}{name}");
        let mut sensors = Sensors::NONE;
        if let Ok(list) = object.getattr("sensors") {
            for item in list.try_iter()? {
                let item = item?;
                let s: String = item
                    .extract()
                    .map_err(|_| bad("sensors", item.to_string(), "sensor names"))?;
                let sensor = Sensors::from_name(&s).ok_or_else(|| {
                    bad(
                        "sensors",
                        format!("{s:?}"),
                        &format!("sensor names among {}", Sensors::ALL.names().join(", ")),
                    )
                })?;
                sensors = sensors.and(sensor);
            }
        }
        let mut params = Vec::new();
        if let Ok(p) = object.getattr("params") {
            if !p.is_none() {
                let d = p.cast::<PyDict>().map_err(|_| {
                    bad(
                        "params",
                        p.to_string(),
                        "a dict of numbers, booleans and strings",
                    )
                })?;
                for (k, v) in d.iter() {
                    let key: String = k
                        .extract()
                        .map_err(|_| bad("params", k.to_string(), "string keys"))?;
                    let value = if let Ok(b) = v.extract::<bool>() {
                        ParamValue::Bool(b)
                    } else if let Ok(x) = v.extract::<f64>() {
                        ParamValue::Number(x)
                    } else if let Ok(s) = v.extract::<String>() {
                        ParamValue::Text(s)
                    } else {
                        return Err(bad(
                            &format!("params.{key}"),
                            v.to_string(),
                            "a number, a boolean or a string",
                        ));
                    };
                    params.push(ControllerParam { name: key, value });
                }
            }
        }
        let spec = ControllerSpec::new(&full, params);
        spec.validate().map_err(crate::scenario_err)?;
        let aperture = match spec.params.iter().find(|p| p.name == "camera_aperture") {
            None => default_aperture(),
            Some(p) => match p.value {
                ParamValue::Number(a) if a > 0.0 && a <= 89.0 => a,
                ref v => {
                    return Err(bad(
                        "params.camera_aperture",
                        v.to_string(),
                        "the camera's aperture in degrees, in (0, 89]",
                    ))
                }
            },
        };
        Ok(PyController {
            name: full,
            sensors,
            params: spec.params,
            camera_half_range: ground_half_range(aperture.to_radians()),
            object: object.clone().unbind(),
        })
    }

    /// The scenario's controller section for this controller.
    pub fn spec(&self) -> ControllerSpec {
        ControllerSpec::new(&self.name, self.params.clone())
    }

    /// Registers it (replacing an earlier object of the same name).
    pub fn register(self: &Arc<Self>) -> PyResult<()> {
        registry::register(Arc::new(PyRunner(self.clone()))).map_err(crate::scenario_err)
    }

    /// A world of `scenario` and `seed` run by this controller.
    pub fn world(&self, scenario: &Scenario, seed: u64) -> Result<World<Batched>, ScenarioError> {
        let spatial = scenario.robots as usize >= roost_core::world::SPATIAL_LAYOUT_THRESHOLD;
        let batched = Batched::new(
            &self.name,
            self.sensors,
            self.camera_half_range,
            scenario.robots,
        );
        World::with_controller(scenario, seed, batched, spatial)
    }

    /// One control tick: observe every robot, call the object once, check
    /// its answer and command the swarm. Anything wrong is a fault naming
    /// the controller and the field.
    pub fn decide(
        &self,
        py: Python<'_>,
        world: &mut World<Batched>,
        obs: &mut Observations,
    ) -> Result<(), Fault> {
        world.observe(self.sensors, self.camera_half_range, obs);
        let fault = |field: &str, problem: String| Fault {
            controller: self.name.clone(),
            field: field.into(),
            problem,
        };
        let n = obs.robots;
        let dict =
            observations(py, world, obs).map_err(|e| fault("observations", e.to_string()))?;
        // Ctrl-C during the call ends the run too: the caller raises
        // KeyboardInterrupt for it (`raised`).
        let reply = self
            .object
            .bind(py)
            .call1((dict,))
            .map_err(|e| fault("__call__", format!("raised {}", describe(py, &e))))?;
        let (wheels, resting, leds) = reply_parts(reply).map_err(|p| fault("reply", p))?;
        let speed = world.scenario().params.robot.wheel_speed;
        let motions = wheels_of(&wheels, n, speed).map_err(|p| fault("wheels", p))?;
        let states = match resting {
            None => vec![State::RandomWalk; n],
            Some(r) => resting_of(&r, n).map_err(|p| fault("resting", p))?,
        };
        let beacons = match leds {
            None => None,
            Some(l) => Some(leds_of(&l, n).map_err(|p| fault("leds", p))?),
        };
        world.command(&motions, &states, beacons.as_deref())
    }
}

/// The parts of a reply: the wheels, and the resting flags and the LED
/// colours if given. A reply is the wheels alone, a tuple (wheels,
/// resting), or a dict with `wheels` and optionally `resting` and `leds`.
#[allow(clippy::type_complexity)]
fn reply_parts<'py>(
    reply: Bound<'py, PyAny>,
) -> Result<
    (
        Bound<'py, PyAny>,
        Option<Bound<'py, PyAny>>,
        Option<Bound<'py, PyAny>>,
    ),
    String,
> {
    if let Ok(d) = reply.cast::<PyDict>() {
        let mut parts = [None, None, None];
        for (k, v) in d.iter() {
            let key: String = k.extract().unwrap_or_default();
            match ["wheels", "resting", "leds"].iter().position(|&n| n == key) {
                Some(p) => parts[p] = Some(v),
                None => {
                    return Err(format!(
                        "a dict with key {}: expected the keys wheels, resting and leds",
                        k.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                    ))
                }
            }
        }
        let [wheels, resting, leds] = parts;
        let wheels = wheels.ok_or("a dict without `wheels`: expected the wheels at least")?;
        return Ok((wheels, resting, leds));
    }
    match reply.cast::<pyo3::types::PyTuple>() {
        Ok(t) if t.len() == 2 => Ok((
            t.get_item(0).expect("len 2"),
            Some(t.get_item(1).expect("len 2")),
            None,
        )),
        _ => Ok((reply, None, None)),
    }
}

/// An exception as "Type: message".
fn describe(py: Python<'_>, e: &PyErr) -> String {
    let t = e
        .get_type(py)
        .name()
        .map_or_else(|_| "an exception".into(), |n| n.to_string());
    format!("{t}: {}", e.value(py))
}

/// The observation dict of one tick: `tick`, `seed`, `informed` always;
/// the declared sensors' arrays.
fn observations<'py>(
    py: Python<'py>,
    world: &World<Batched>,
    obs: &Observations,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = obs.robots;
    d.set_item("tick", obs.tick)?;
    d.set_item("seed", world.seed())?;
    d.set_item("wheel_speed", world.scenario().params.robot.wheel_speed)?;
    d.set_item("informed", PyArray1::from_slice(py, world.informed()))?;
    let sensors = world.controller().sensors();
    if sensors.contains(Sensors::PROXIMITY) {
        d.set_item("obstacle", PyArray1::from_slice(py, &obs.obstacle))?;
        d.set_item(
            "proximity",
            PyArray1::from_slice(py, &obs.proximity).reshape([n, 24])?,
        )?;
    }
    if sensors.contains(Sensors::GROUND) {
        d.set_item(
            "ground",
            PyArray1::from_slice(py, &obs.ground).reshape([n, 4])?,
        )?;
        d.set_item(
            "on_site",
            PyArray1::from_slice(py, &obs.on_accepted).reshape([n, 4])?,
        )?;
    }
    if sensors.contains(Sensors::RAB) {
        d.set_item(
            "stay_messages",
            PyArray1::from_slice(py, &obs.stay_messages),
        )?;
    }
    if sensors.contains(Sensors::LIGHT) {
        d.set_item(
            "light",
            PyArray1::from_slice(py, &obs.light).reshape([n, LIGHT_SENSORS])?,
        )?;
    }
    if sensors.contains(Sensors::CAMERA) {
        d.set_item("blob_robot", PyArray1::from_slice(py, &obs.blob_robot))?;
        d.set_item("blob_seen", PyArray1::from_slice(py, &obs.blob_seen))?;
        d.set_item("blob_colour", PyArray1::from_slice(py, &obs.blob_colour))?;
        d.set_item(
            "blob_distance",
            PyArray1::from_slice(py, &obs.blob_distance),
        )?;
        d.set_item("blob_angle", PyArray1::from_slice(py, &obs.blob_angle))?;
    }
    Ok(d)
}

/// The checked wheel speeds: a float64 array of shape (N, 2), m/s, each
/// row's mean at most the cruise speed s. A row that is one of the
/// foot-bot's four motions is that motion (the same bits as a built-in
/// controller commanding it); any other is [`Motion::Wheels`].
fn wheels_of(
    reply: &Bound<'_, PyAny>,
    n: usize,
    s: f64,
) -> Result<Vec<(Motion, [f32; 2])>, String> {
    let array = reply.cast::<PyUntypedArray>().map_err(|_| {
        format!(
            "a {}: expected a numpy float64 array of shape ({n}, 2)",
            type_name(reply)
        )
    })?;
    let dtype = array.dtype().to_string();
    let shape = array.shape().to_vec();
    if shape != [n, 2] {
        return Err(format!(
            "shape {shape:?}: expected ({n}, 2), one row (left, right) per robot"
        ));
    }
    let typed = array
        .cast::<numpy::PyArray2<f64>>()
        .map_err(|_| format!("dtype {dtype}: expected float64 wheel speeds in m/s"))?;
    let ro = typed.readonly();
    let v = ro.as_array();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (l, r) = (v[[i, 0]], v[[i, 1]]);
        if !l.is_finite() || !r.is_finite() {
            return Err(format!(
                "row {i} = ({l}, {r}): expected finite wheel speeds"
            ));
        }
        let command = match roost_core::wheels::motion_of(l, r, s) {
            Some(motion) => (motion, [0.0; 2]),
            None => {
                let speeds = [l as f32, r as f32];
                if !roost_core::wheels::within_cruise(speeds, s) {
                    return Err(format!(
                        "row {i} = ({l}, {r}) m/s: expected wheel speeds whose mean is at most the cruise speed, {s} m/s"
                    ));
                }
                (Motion::Wheels, speeds)
            }
        };
        out.push(command);
    }
    Ok(out)
}

/// The checked LED colours: one integer per robot, an index in
/// `roost.LED_COLOURS` (0 off, 1 red, 2 green, 3 blue, 4 yellow, 5 white).
fn leds_of(reply: &Bound<'_, PyAny>, n: usize) -> Result<Vec<Led>, String> {
    let codes: Vec<i64> = reply.extract().map_err(|_| {
        format!(
            "a {}: expected {n} integers, each an index in roost.LED_COLOURS",
            type_name(reply)
        )
    })?;
    if codes.len() != n {
        return Err(format!(
            "{} entries: expected {n}, one per robot",
            codes.len()
        ));
    }
    codes
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            usize::try_from(c)
                .ok()
                .and_then(|c| Led::ALL.get(c).copied())
                .ok_or_else(|| {
                    format!(
                        "row {i} = {c}: expected an index in roost.LED_COLOURS, 0 to {}",
                        Led::ALL.len() - 1
                    )
                })
        })
        .collect()
}

/// The checked resting flags: a bool array of shape (N,); a resting robot
/// broadcasts Stay, and the metrics count it on its site.
fn resting_of(reply: &Bound<'_, PyAny>, n: usize) -> Result<Vec<State>, String> {
    let array = reply.cast::<PyUntypedArray>().map_err(|_| {
        format!(
            "a {}: expected a numpy bool array of shape ({n},)",
            type_name(reply)
        )
    })?;
    let dtype = array.dtype().to_string();
    if array.shape() != [n] {
        return Err(format!("shape {:?}: expected ({n},)", array.shape()));
    }
    let typed = array
        .cast::<PyArray1<bool>>()
        .map_err(|_| format!("dtype {dtype}: expected bool"))?;
    let ro = typed.readonly();
    Ok(ro
        .as_array()
        .iter()
        .map(|&r| if r { State::Stay } else { State::RandomWalk })
        .collect())
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "value".into(), |n| n.to_string())
}

/// The registry's side: runs of the controller (`roost.run`, `roost.sweep`).
struct PyRunner(Arc<PyController>);

impl Runner for PyRunner {
    fn name(&self) -> &str {
        &self.0.name
    }

    fn check(&self, scenario: &Scenario) -> Result<(), ScenarioError> {
        if scenario.controller.params != self.0.params {
            return Err(ScenarioError::Invalid {
                field: "controller.params".into(),
                value: format!(
                    "{:?}",
                    scenario
                        .controller
                        .params
                        .iter()
                        .map(|p| format!("{} = {}", p.name, p.value))
                        .collect::<Vec<_>>()
                ),
                expected: format!(
                    "the registered object's params ({} controller)",
                    self.0.name
                ),
            });
        }
        Ok(())
    }

    fn run(
        &self,
        scenario: &Scenario,
        seed: u64,
        stepping: Stepping,
        observe: &mut Observe<'_>,
    ) -> Result<Option<RunResult>, ScenarioError> {
        let world = self.0.world(scenario, seed)?;
        let mut obs = Observations::default();
        roost_core::run::drive_with(
            world,
            scenario,
            stepping,
            |w| Python::attach(|py| self.0.decide(py, w, &mut obs)),
            observe,
        )
    }
}

/// The controller object of a `controller=` argument, registered; `None`
/// for none (the built-in aggregation controller).
pub fn registered(object: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Arc<PyController>>> {
    match object.filter(|o| !o.is_none()) {
        None => Ok(None),
        Some(o) => {
            let c = Arc::new(PyController::from_object(o)?);
            c.register()?;
            Ok(Some(c))
        }
    }
}

/// A plan's TOML with `[base] controller` set to `c` (a plan given as a
/// dict runs the object given beside it).
pub fn with_controller(text: &str, c: &PyController) -> PyResult<String> {
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| PyValueError::new_err(format!("plan: {}", e.message())))?;
    let base = table
        .entry("base")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let toml::Value::Table(base) = base else {
        return Err(bad("plan.base", base.to_string(), "a table"));
    };
    let section = roost_input::scenario::controller_table(&c.spec());
    base.insert("controller".into(), toml::Value::Table(section));
    Ok(toml::to_string(&table).expect("a TOML table serialises"))
}

/// Refuses a plan (a file or preset) whose scenarios do not name `c`: the
/// object given must be the one the plan's runs record.
pub fn check_plan(plan: &roost_input::plan::Plan, c: &PyController) -> PyResult<()> {
    match plan.cell_specs().iter().find(|cell| cell.scenario.controller != c.spec()) {
        None => Ok(()),
        Some(cell) => Err(bad(
            "name",
            format!("{:?}", cell.scenario.controller.name),
            &format!(
                "{:?} in every cell of the plan (set [base] controller.name = {:?} in the plan file, or pass the plan as a dict)",
                c.name, c.name
            ),
        )),
    }
}

/// The exception for a run that stopped with `err`: KeyboardInterrupt if
/// Ctrl-C reached a Python controller's call (its fault says so), else
/// `err` itself.
pub fn raised(py: Python<'_>, err: PyErr) -> PyErr {
    let interrupted = err
        .value(py)
        .to_string()
        .contains(": __call__: raised KeyboardInterrupt");
    if interrupted {
        pyo3::exceptions::PyKeyboardInterrupt::new_err("run interrupted")
    } else {
        err
    }
}
