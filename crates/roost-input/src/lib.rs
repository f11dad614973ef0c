//! roost-input: what is simulated, as files. Scenario files describe one
//! run ([`scenario`]); plan files describe a sweep of many ([`plan`]), which
//! expands into cells and runs, each with a canonical key and a seed
//! derived from it ([`seed`]); [`run`] maps the options of one run (the
//! command line's, Python's) to a scenario. roost-core, the simulator, knows no file
//! format; this crate turns files into its types and back.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod canonical;
pub mod plan;
pub mod run;
pub mod scenario;
pub mod seed;

pub use scenario::{parse_scenario, read_scenario, scenario_to_toml, set_parameter};

/// The size-capped reader of every input file (roost-io's).
pub use roost_io::read_bounded;
