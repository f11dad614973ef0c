//! roost-core: the foot-bot aggregation simulator of docs/MODEL.md.
//!
//! The pipeline of a tick, one module per stage: [`scenario`] (what is
//! simulated) → [`world`] (robot columns) → `sensors` (proximity, ground,
//! range-and-bearing, light, camera) → a [`control::Controller`] (the probabilistic
//! finite-state machine of [`aggregation`], ARGoS's [`flocking`], or another) → [`wheels`] (the drive) → `physics` (contacts) → [`metrics`] (aggregates, Φ
//! per kind, Phi_b, Phi_w) → [`run()`] (one run from start to end).
//! [`params`] holds every constant and the two profiles; [`rng`] the
//! version-stable random streams. The hot loop's own structures are
//! private to the crate: `spatial` (the neighbour grid), `stamps` (the
//! change stamps for reusing message counts), `calendar` (the wake ticks of
//! robots waiting for a draw) and `poses` (the pose columns). This crate
//! parses no command line and prints nothing.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod aggregation;
pub mod batch;
pub(crate) mod calendar;
pub mod control;
pub mod error;
pub mod fastpath;
pub mod flock;
pub mod flocking;
pub mod metrics;
pub mod params;
pub(crate) mod physics;
pub(crate) mod poses;
pub mod registry;
pub mod rng;
pub mod run;
pub mod scenario;
pub(crate) mod sensors;
pub(crate) mod spatial;
pub(crate) mod stamps;
pub mod state;
pub mod wheels;
pub mod world;

pub use aggregation::Aggregation;
pub use batch::{Batched, Observations};
pub use control::{Command, Controller, Fault, Io, Sensors};
pub use error::{Classify, ErrorClass, ScenarioError};
pub use fastpath::{Counters, FastPath, FastPaths};
pub use flocking::Flocking;
pub use params::{Params, Profile};
pub use physics::{max_overlap, OVERLAP_TOLERANCE};
pub use registry::{ControllerParam, ControllerSpec, ParamValue};
pub use run::{run, run_observed, run_until, RunResult, Stepping};
pub use scenario::{Colour, Experiment, Group, Kind, KindId, KindMask, Light, Scenario, Site};
pub use sensors::camera::{ground_half_range, Blob, Led};
pub use sensors::light::LIGHT_SENSORS;
pub use state::{Motion, State};
pub use world::{Meddle, Swarm, World};
