//! Integration tests of the `roost` binary, one module per subcommand.

mod ode;
mod report;
mod run;
mod sweep;
mod view;
