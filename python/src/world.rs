//! `roost.World`: a steppable simulation with the viewer's human-in-the-loop
//! commands, numpy views of its columns (copies) and snapshots.

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyTuple, PyType};
use roost_core::batch::{Batched, Observations};
use roost_core::world::{onto_floor, PARALLEL_THRESHOLD};
use roost_core::{metrics, Meddle, Swarm, World};

use crate::args;
use crate::controller::PyController;

/// A simulation that Python steps and steers. See roost/_roost.pyi.
#[pyclass(module = "roost._roost", name = "World")]
pub struct PyWorld {
    sim: Sim,
    /// The pool large swarms step on (None: on the calling thread).
    pool: Option<Arc<rayon::ThreadPool>>,
}

/// The world and its controller: the built-in aggregation controller, or
/// a Python object deciding for all robots each tick.
#[derive(Clone)]
enum Sim {
    Aggregation(Box<World>),
    Python(Box<PythonSim>),
}

#[derive(Clone)]
struct PythonSim {
    world: World<Batched>,
    controller: Arc<PyController>,
    obs: Observations,
}

impl Sim {
    fn swarm(&self) -> &Swarm {
        match self {
            Sim::Aggregation(w) => w,
            Sim::Python(p) => &p.world,
        }
    }

    fn meddle(&mut self, i: usize, change: Meddle) {
        match self {
            Sim::Aggregation(w) => w.meddle(i, change),
            Sim::Python(p) => p.world.meddle(i, change),
        }
    }
}

/// A saved state of a World, for branching runs.
#[pyclass(module = "roost._roost", name = "Snapshot", frozen)]
pub struct Snapshot {
    sim: Sim,
}

#[pymethods]
impl Snapshot {
    /// Ticks stepped when the snapshot was taken.
    #[getter]
    fn tick(&self) -> u64 {
        self.sim.swarm().tick()
    }

    /// Number of robots.
    #[getter]
    fn robots(&self) -> usize {
        self.sim.swarm().len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<roost.Snapshot tick={} robots={}>",
            self.sim.swarm().tick(),
            self.sim.swarm().len()
        )
    }
}

impl PyWorld {
    fn index(&self, i: &Bound<'_, PyAny>) -> PyResult<usize> {
        let n = self.sim.swarm().len() as i128;
        let v = args::int_in("robot", i, i128::MIN, i128::MAX, "an index")?;
        // Negative indices count from the end, as for a list.
        let k = if v < 0 { v + n } else { v };
        if !(0..n).contains(&k) {
            return Err(robot_index_error(
                i.py(),
                format!("robot {v} does not exist: N = {n}"),
            ));
        }
        Ok(k as usize)
    }

    fn step_n(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let every = crate::ticks_per_check(self.sim.swarm().len());
        let pool = self.pool.as_deref();
        match &mut self.sim {
            Sim::Aggregation(world) => {
                let mut left = n;
                while left > 0 {
                    let chunk = left.min(every);
                    py.detach(|| {
                        for _ in 0..chunk {
                            match pool {
                                Some(p) => world.step_in(p),
                                None => world.step(),
                            }
                        }
                    });
                    left -= chunk;
                    if left > 0 {
                        py.check_signals()?;
                    }
                }
            }
            // One call of the Python object per tick, with the GIL held;
            // the tick itself steps with it released.
            Sim::Python(p) => {
                for done in 1..=n {
                    let PythonSim {
                        world,
                        controller,
                        obs,
                    } = &mut **p;
                    controller.decide(py, world, obs).map_err(|f| {
                        let e = roost_core::ScenarioError::Controller(Box::new(f));
                        crate::controller::raised(py, crate::scenario_err(e))
                    })?;
                    py.detach(|| match pool {
                        Some(pool) => world.step_in(pool),
                        None => world.step(),
                    });
                    if done % every == 0 {
                        py.check_signals()?;
                    }
                }
            }
        }
        Ok(())
    }
}

/// `roost.RobotIndexError`: a robot index out of range. Both an
/// IndexError (as for a list) and a ValueError (a bad argument), as
/// numpy's AxisError is; made at import (PyO3 exceptions have one base).
static ROBOT_INDEX_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

fn robot_index_error(py: Python<'_>, message: String) -> PyErr {
    match ROBOT_INDEX_ERROR.get(py) {
        Some(t) => PyErr::from_type(t.bind(py).clone(), message),
        None => PyIndexError::new_err(message),
    }
}

fn make_robot_index_error(py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
    let bases = PyTuple::new(
        py,
        [py.get_type::<PyIndexError>(), py.get_type::<PyValueError>()],
    )?;
    let ns = PyDict::new(py);
    ns.set_item("__module__", "roost")?;
    ns.set_item(
        "__doc__",
        "A robot index out of range: both an IndexError and a ValueError.",
    )?;
    let t = py
        .get_type::<PyType>()
        .call1(("RobotIndexError", bases, ns))?
        .cast_into::<PyType>()?;
    Ok(t)
}

#[pymethods]
impl PyWorld {
    #[new]
    #[pyo3(signature = (*, arena=None, robots=None, informed=None, profile=None, scenario=None, seed=None, ticks=None, sample_every=None, params=None, threads=0, controller=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        arena: Option<&Bound<'_, PyAny>>,
        robots: Option<&Bound<'_, PyAny>>,
        informed: Option<f64>,
        profile: Option<&Bound<'_, PyAny>>,
        scenario: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        ticks: Option<&Bound<'_, PyAny>>,
        sample_every: Option<&Bound<'_, PyAny>>,
        params: Option<&Bound<'_, PyAny>>,
        threads: usize,
        controller: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyWorld> {
        let opts = args::run_options(
            arena,
            robots,
            informed,
            profile,
            scenario,
            ticks,
            sample_every,
            params,
        )?;
        let seed = seed.filter(|s| !s.is_none()).map_or(Ok(1), args::seed)?;
        let controller = crate::controller::registered(controller)?;
        let mut scenario = py.detach(|| opts.scenario()).map_err(crate::scenario_err)?;
        crate::check_limits(threads, &scenario)?;
        let sim = match controller {
            None => Sim::Aggregation(Box::new(
                py.detach(|| World::new(&scenario, seed))
                    .map_err(crate::scenario_err)?,
            )),
            Some(controller) => {
                scenario.controller = controller.spec();
                let world = py
                    .detach(|| controller.world(&scenario, seed))
                    .map_err(crate::scenario_err)?;
                Sim::Python(Box::new(PythonSim {
                    world,
                    controller,
                    obs: Observations::default(),
                }))
            }
        };
        let pool = if sim.swarm().len() >= PARALLEL_THRESHOLD && threads != 1 {
            Some(crate::pool(threads)?)
        } else {
            None
        };
        Ok(PyWorld { sim, pool })
    }

    /// Advances `n` ticks (0.1 s each) with the GIL released.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: i128) -> PyResult<()> {
        let n = u64::try_from(n).map_err(|_| args::value_error("n", n, "an integer ≥ 0"))?;
        self.step_n(py, n)
    }

    /// Ticks stepped so far.
    #[getter]
    fn tick(&self) -> u64 {
        self.sim.swarm().tick()
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.swarm().tick() as f64 * roost_core::params::TICK_SECONDS
    }

    /// Number of robots N.
    #[getter]
    fn robots(&self) -> usize {
        self.sim.swarm().len()
    }

    fn __len__(&self) -> usize {
        self.sim.swarm().len()
    }

    /// The run's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.sim.swarm().seed()
    }

    /// The scenario being simulated, as scenario-file TOML.
    #[getter]
    fn scenario_toml(&self) -> String {
        roost_input::scenario_to_toml(self.sim.swarm().scenario())
    }

    /// Wall radius, m.
    #[getter]
    fn arena_radius(&self) -> f64 {
        self.sim.swarm().scenario().arena.radius
    }

    /// The cruise wheel speed, m/s (what `drive` accepts).
    #[getter]
    fn wheel_speed(&self) -> f64 {
        self.sim.swarm().scenario().params.robot.wheel_speed
    }

    /// The sites: a list of dicts {colour, x, y, radius} (m).
    #[getter]
    fn sites<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        let scenario = self.sim.swarm().scenario();
        for s in &scenario.arena.sites {
            let d = PyDict::new(py);
            d.set_item("colour", &scenario.arena.kinds[usize::from(s.kind)].name)?;
            d.set_item("x", s.x)?;
            d.set_item("y", s.y)?;
            d.set_item("radius", s.radius)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// Robot centres, m: a new (N, 2) float64 array (a copy).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (x, y) = (self.sim.swarm().xs(), self.sim.swarm().ys());
        let mut v = Vec::with_capacity(2 * x.len());
        for (a, b) in x.iter().zip(y) {
            v.push(*a);
            v.push(*b);
        }
        PyArray1::from_vec(py, v).reshape([x.len(), 2])
    }

    /// Headings, rad in (−π, π]: a new float64 array (a copy).
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = (0..self.sim.swarm().len())
            .map(|i| self.sim.swarm().heading(i))
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Controller states, a new uint8 array (a copy): 0 random walk, 1 stay
    /// (walk-in included), 2 leave.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        let v: Vec<u8> = self.sim.swarm().states().iter().map(|s| *s as u8).collect();
        PyArray1::from_vec(py, v)
    }

    /// Which robots are informed, a new bool array (a copy).
    #[getter]
    fn informed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, self.sim.swarm().informed())
    }

    /// The identity of the robot in each slot, a new uint32 array (a copy):
    /// `ids[i] == i` below 20,000 robots; larger swarms are stored in
    /// spatial order.
    #[getter]
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_slice(py, self.sim.swarm().ids())
    }

    /// Moves robot i to (x, y), m; a point outside the wall goes onto it.
    fn place(&mut self, i: &Bound<'_, PyAny>, x: f64, y: f64) -> PyResult<()> {
        let i = self.index(i)?;
        let (x, y) = onto_floor(x, y, self.sim.swarm().scenario().arena.radius)
            .map_err(PyValueError::new_err)?;
        self.sim.meddle(i, Meddle::Place { x, y });
        Ok(())
    }

    /// Turns robot i to heading `theta`, rad.
    fn set_heading(&mut self, i: &Bound<'_, PyAny>, theta: f64) -> PyResult<()> {
        let i = self.index(i)?;
        if !theta.is_finite() {
            return Err(args::value_error("theta", theta, "a finite angle in rad"));
        }
        self.sim.meddle(i, Meddle::Heading(theta));
        Ok(())
    }

    /// Makes robot i informed or not.
    fn set_informed(&mut self, i: &Bound<'_, PyAny>, informed: bool) -> PyResult<()> {
        let i = self.index(i)?;
        self.sim.meddle(i, Meddle::Informed(informed));
        Ok(())
    }

    /// Overrides robot i's controller with wheel speeds (m/s): (0, 0)
    /// still, (s, s) forward, (−s, s) turn left, (s, −s) turn right, s the
    /// cruise speed; anything else is a ValueError.
    fn drive(&mut self, i: &Bound<'_, PyAny>, left: f64, right: f64) -> PyResult<()> {
        let i = self.index(i)?;
        let s = self.sim.swarm().scenario().params.robot.wheel_speed;
        let motion = roost_core::wheels::motion_of(left, right, s)
            .ok_or_else(|| PyValueError::new_err(format!(
                    "drive left = {left}, right = {right} m/s: expected one of the foot-bot's four \
                     motions, with s = {s} m/s the cruise wheel speed: (0, 0) still, (s, s) forward, \
                     (-s, s) turn left, (s, -s) turn right"
                )))?;
        self.sim.meddle(i, Meddle::Drive(Some(motion)));
        Ok(())
    }

    /// Hands robot i back to its controller.
    fn release(&mut self, i: &Bound<'_, PyAny>) -> PyResult<()> {
        let i = self.index(i)?;
        self.sim.meddle(i, Meddle::Drive(None));
        Ok(())
    }

    /// Robots aggregated on each site (in Stay with the centre on the
    /// site), a new uint32 array.
    fn site_counts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        let mut counts = vec![0u32; self.sim.swarm().scenario().arena.sites.len()];
        self.sim.swarm().site_counts(&mut counts);
        PyArray1::from_vec(py, counts)
    }

    /// (Φ_b, Φ_w): the largest black and white aggregates as fractions of N.
    fn phi(&self) -> (f64, f64) {
        let mut counts = vec![0u32; self.sim.swarm().scenario().arena.sites.len()];
        self.sim.swarm().site_counts(&mut counts);
        let scenario = self.sim.swarm().scenario();
        metrics::phis(
            &counts,
            &self.sim.swarm().site_kinds(),
            &scenario.arena.kinds,
            scenario.robots,
        )
    }

    /// Saves the whole state (a copy).
    fn snapshot(&self) -> Snapshot {
        Snapshot {
            sim: self.sim.clone(),
        }
    }

    /// Goes back to a saved state: stepping on gives the same bits as
    /// stepping on from where the snapshot was taken.
    fn restore(&mut self, snapshot: &Snapshot) {
        self.sim = snapshot.sim.clone();
    }

    /// An independent copy of this world.
    fn copy(&self) -> PyWorld {
        PyWorld {
            sim: self.sim.clone(),
            pool: self.pool.clone(),
        }
    }

    fn __copy__(&self) -> PyWorld {
        self.copy()
    }

    #[pyo3(signature = (_memo=None))]
    fn __deepcopy__(&self, _memo: Option<&Bound<'_, PyAny>>) -> PyWorld {
        self.copy()
    }

    fn __repr__(&self) -> String {
        let s = self.sim.swarm().scenario();
        format!(
            "<roost.World arena={} robots={} informed={} profile={} seed={} tick={}>",
            s.experiment.map_or("custom", |e| e.roman()),
            s.robots,
            s.informed,
            s.profile.name(),
            self.sim.swarm().seed(),
            self.sim.swarm().tick()
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyWorld>()?;
    m.add_class::<Snapshot>()?;
    let t = make_robot_index_error(m.py())?;
    m.add("RobotIndexError", &t)?;
    let _ = ROBOT_INDEX_ERROR.set(m.py(), t.unbind());
    Ok(())
}
