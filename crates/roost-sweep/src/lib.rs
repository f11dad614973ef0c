//! `roost-sweep`: sweeps of many runs. A [`roost_input::plan::Plan`] expands
//! into runs with stable identities and seeds; [`run_sweep`] runs the
//! missing ones in parallel and writes each finished run to the SQLite
//! store ([`roost_store::Store`]) in its own
//! transaction, so that a sweep can be interrupted (Ctrl-C, `kill -9`,
//! power cut) and resumed with bit-identical results. Shards, merge, Slurm
//! job arrays and CSV/Parquet export build on the same store.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod export;
pub mod slurm;
mod sweep;

pub use sweep::{
    cell_row, merge, open_store, plan_hash_today, row_for, run_sweep, sweep_info, Progress,
    ProgressFn, StopToken, SweepError, SweepOptions, SweepSummary,
};

/// The roost version stored in the `sweep` table.
pub const ROOST_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit this library was built from, if known.
pub fn git_commit() -> Option<&'static str> {
    option_env!("ROOST_GIT_COMMIT")
}
