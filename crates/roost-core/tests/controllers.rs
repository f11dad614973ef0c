//! Controllers by name: the registry, dispatch, and the faults that stop a
//! run with a message naming the controller and the field.

use roost_core::control::{Command, Controller, Io, Sensors};
use roost_core::rng::Pcg32;
use roost_core::{
    ControllerParam, ControllerSpec, Experiment, Motion, ParamValue, Profile, Scenario,
    ScenarioError, State,
};

/// Declares the ground sensors, and from tick `peek_at` reads the
/// proximity ring as well.
#[derive(Clone)]
struct Peeker {
    peek_at: u64,
}

impl Controller for Peeker {
    type Robot = ();
    const SENSORS: Sensors = Sensors::GROUND;
    fn name(&self) -> &str {
        "peeker"
    }
    fn robot(&self, _: u32, _: Pcg32) {}
    fn step(&self, _: &mut (), io: &mut Io<'_, '_, Self>) -> Command {
        let _ = io.ground();
        if io.tick() >= self.peek_at && io.obstacle() {
            return Command::drive(Motion::TurnLeft);
        }
        Command::drive(Motion::Forward)
    }
    fn broadcast(&self, _: &()) -> State {
        State::RandomWalk
    }
}

fn peeker(s: &Scenario) -> Result<Peeker, ScenarioError> {
    s.controller.only(&["peek_at"])?;
    let peek_at = s.controller.number("peek_at", 1e9, 0.0, 1e12)? as u64;
    Ok(Peeker { peek_at })
}

fn scenario(name: &str, params: Vec<ControllerParam>) -> Scenario {
    let mut s = Scenario::preset(Experiment::I, 20, 0.0, Profile::Paper).unwrap();
    s.ticks = 300;
    s.controller = ControllerSpec::new(name, params);
    s
}

fn number(name: &str, v: f64) -> ControllerParam {
    ControllerParam {
        name: name.into(),
        value: ParamValue::Number(v),
    }
}

#[test]
fn a_registered_controller_runs_by_name_and_an_unknown_one_is_refused() {
    roost_core::registry::register_native("peeker", peeker).unwrap();
    assert!(roost_core::registry::names().contains(&"peeker".to_string()));
    let s = scenario("peeker", vec![]);
    let a = roost_core::run(&s, 4).unwrap();
    let b = roost_core::run(&s, 4).unwrap();
    assert_eq!(a.final_counts, b.final_counts);
    assert_eq!(a.series, b.series);
    // Nobody stays: the series of a controller that never broadcasts Stay
    // counts no robot.
    assert!(a.final_counts.iter().all(|&c| c == 0));

    let err = roost_core::run(&scenario("nobody", vec![]), 4)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with(
            "controller.name = \"nobody\": expected a registered controller: aggregation"
        ),
        "{err}"
    );
    assert!(err.contains("peeker"), "{err}");
    let err = roost_core::run(&scenario("peeker", vec![number("peek", 1.0)]), 4)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("controller.params.peek = 1: expected one of peek_at"),
        "{err}"
    );
    // The name aggregation is not for taking, and takes no controller.params.
    assert!(roost_core::registry::register_native("aggregation", peeker).is_err());
    let err = roost_core::run(&scenario("aggregation", vec![number("a", 1.0)]), 4)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("controller.params.a = 1: expected no controller.params"),
        "{err}"
    );
    // World::new builds the aggregation controller only.
    let err = roost_core::World::new(&s, 1).err().unwrap().to_string();
    assert!(err.starts_with("controller.name = \"peeker\""), "{err}");
}

#[test]
fn reading_an_undeclared_sensor_stops_the_run_naming_controller_and_sensor() {
    roost_core::registry::register_native("peeker", peeker).unwrap();
    let s = scenario("peeker", vec![number("peek_at", 100.0)]);
    let mut ticks = 0;
    let err = roost_core::run_observed(&s, 4, roost_core::Stepping::Serial, |w| ticks = w.tick())
        .unwrap_err();
    assert!(matches!(err, ScenarioError::Controller(_)), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.starts_with("controller peeker: sensor proximity: robot 0 read it at tick 100"),
        "{msg}"
    );
    assert!(msg.ends_with("declares only [ground]"), "{msg}");
    // It stopped at the tick of the first read, not at the end.
    assert!((99..=101).contains(&ticks), "{ticks}");
    assert_eq!(
        roost_core::ErrorClass::Input,
        roost_core::Classify::class(&err)
    );
}

/// Commands wheel speeds (left, right) = (`left`, 0.1 m/s) from tick 50,
/// with or without declaring the wheels actuator.
#[derive(Clone)]
struct Wheeler<const DECLARED: bool> {
    left: f64,
}

impl<const DECLARED: bool> Controller for Wheeler<DECLARED> {
    type Robot = ();
    const SENSORS: Sensors = Sensors::NONE;
    const WHEELS: bool = DECLARED;
    fn name(&self) -> &str {
        if DECLARED {
            "wheeler"
        } else {
            "undeclared-wheeler"
        }
    }
    fn robot(&self, _: u32, _: Pcg32) {}
    fn step(&self, _: &mut (), io: &mut Io<'_, '_, Self>) -> Command {
        if io.tick() >= 50 {
            Command::wheels(self.left, 0.1)
        } else {
            Command::drive(Motion::Forward)
        }
    }
    fn broadcast(&self, _: &()) -> State {
        State::RandomWalk
    }
}

#[test]
fn wheel_speeds_stop_the_run_when_undeclared_or_faster_than_cruise() {
    roost_core::registry::register_native("wheeler", |s| {
        Ok(Wheeler::<true> {
            left: s.controller.number("left", 0.1, -10.0, 10.0)?,
        })
    })
    .unwrap();
    roost_core::registry::register_native("undeclared-wheeler", |_| {
        Ok(Wheeler::<false> { left: 0.1 })
    })
    .unwrap();
    let run = |s: &Scenario| {
        let mut ticks = 0;
        let r = roost_core::run_observed(s, 4, roost_core::Stepping::Serial, |w| ticks = w.tick());
        (r, ticks)
    };
    // Declared, at cruise speed: it runs to the end.
    let (ok, _) = run(&scenario("wheeler", vec![]));
    assert!(ok.is_ok(), "{ok:?}");
    // Declared, but faster than cruise on average.
    let (err, ticks) = run(&scenario("wheeler", vec![number("left", 0.3)]));
    let msg = err.unwrap_err().to_string();
    assert!(
        msg.starts_with(
            "controller wheeler: wheels: robot 0 commanded wheel speeds (0.3, 0.1) m/s at tick 50"
        ),
        "{msg}"
    );
    assert!(msg.contains("at most the cruise speed"), "{msg}");
    assert!((49..=51).contains(&ticks), "{ticks}");
    // Undeclared: refused at the first such command, whatever the speeds.
    let (err, ticks) = run(&scenario("undeclared-wheeler", vec![]));
    let msg = err.unwrap_err().to_string();
    assert!(
        msg.starts_with("controller undeclared-wheeler: wheels: robot 0 commanded wheel speeds at tick 50, but the controller does not declare the wheels actuator"),
        "{msg}"
    );
    assert!((49..=51).contains(&ticks), "{ticks}");
}
