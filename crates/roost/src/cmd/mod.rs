//! One module per subcommand: flag parsing, validation, and output formatting.

pub mod ode;
pub mod paper;
pub mod report;
pub mod render;
pub mod run;
pub mod view;
pub mod export;
pub mod merge;
pub mod slurm;
pub mod sweep;
