//! One module per subcommand: flag parsing, validation, and output formatting.

pub mod ode;
pub mod run;
