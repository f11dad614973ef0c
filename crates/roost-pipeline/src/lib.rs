//! roost-pipeline: the study's commands as library calls. Each takes typed
//! options, an [`Observer`] for progress and messages, and a
//! [`StopToken`]; it checks its limits (threads, memory, sizes) before
//! anything runs, and returns a typed outcome or an [`Error`] whose class
//! ([`roost_core::Classify`]) says whose fault it is.
//!
//! The command line (`roost paper`, `study`, `sweep`, `report`,
//! `calibrate`, `compare`) and the Python package (`roost.paper`, …) are
//! thin adapters over these calls: the same options, the same checks, the
//! same files. Neither prints anything the pipeline decides; both render
//! the [`Event`]s they are sent.
//!
//! - [`sweep()`]: a plan's missing runs into a store (roost-sweep), with the
//!   thread and memory limits.
//! - [`study()`] and [`paper()`]: sweep, then the report; the paper's
//!   preset grid also gets the ODE bifurcation diagrams.
//! - [`report()`]: a store's report, with the page of the ODE models
//!   against the simulation when the store covers arena I.
//! - [`calibrate()`]: the four stages of the calibration, plans built as
//!   values.
//! - [`compare()`]: a store against reference runs.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod calibrate;
mod compare;
pub mod limits;
mod report;
mod study;
mod sweep;

use std::fmt;
use std::path::{Path, PathBuf};

use roost_core::{Classify, ErrorClass};

pub use calibrate::{
    calibrate, score_stores, CalibrateOptions, Calibration, ScoreSummary, StoreScore,
    SCORE_RESAMPLES,
};
pub use compare::{compare, CompareOptions, Comparisons};
pub use report::{report, ReportRequest};
pub use roost_report::ReportSummary;
pub use roost_sweep::{Progress, StopToken, SweepSummary};
pub use study::{paper, study, PaperOptions, StudyOptions, StudyOutcome};
pub use sweep::{sweep, SweepRequest};

/// What a pipeline tells its front end while it works. The command line
/// prints them to stderr (a bar for [`Event::Sweep`]); Python shows a tqdm
/// bar and writes the lines to `sys.stderr`.
#[derive(Clone, Copy, Debug)]
pub enum Event<'a> {
    /// A stage begins or ends: one line for a log, e.g.
    /// `sweep: 1980 runs (quick study, profile paper) into out/roost.sqlite`.
    Line(&'a str),
    /// Where a sweep stands (called from the sweep's writer thread).
    Sweep(&'a Progress),
    /// Something the user should know, though the result is still made.
    Warning(&'a str),
}

/// Receives a pipeline's [`Event`]s; any `Fn(&Event) + Sync` is one.
pub type Observer<'a> = &'a (dyn Fn(&Event<'_>) + Sync);

/// An observer that drops every event.
pub fn quiet(_: &Event<'_>) {}

/// Why a pipeline stopped. What was finished is kept: stored runs stay in
/// their store, and a rerun resumes.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A plan could not be read or built.
    #[error(transparent)]
    Plan(#[from] roost_input::plan::PlanError),
    /// A sweep failed (its finished runs are stored).
    #[error(transparent)]
    Sweep(#[from] roost_sweep::SweepError),
    /// A store could not be read.
    #[error(transparent)]
    Store(#[from] roost_store::StoreError),
    /// The report failed.
    #[error(transparent)]
    Report(#[from] roost_report::ReportError),
    /// The comparison with reference runs failed.
    #[error(transparent)]
    Compare(#[from] roost_report::compare::CompareError),
    /// A calibration target could not be read.
    #[error(transparent)]
    Target(#[from] roost_report::calibrate::TargetError),
    /// The ODE analysis failed.
    #[error(transparent)]
    Ode(#[from] roost_ode::OdeError),
    /// A file refused by the output guard, or not written.
    #[error(transparent)]
    Output(#[from] roost_io::IoError),
    /// A file could not be written or read.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// An operating-system error whose path the context around it names.
    #[error("{0}")]
    Os(std::io::Error),
    /// An option out of its range (a count, a limit of this machine).
    #[error("{field} = {value}: expected {expected}")]
    Invalid {
        /// The option, as the Python keyword and the plan key spell it
        /// (the command line's flag is `--` and the same word).
        field: String,
        /// The value given.
        value: String,
        /// What it accepts.
        expected: String,
    },
    /// What the pipeline was doing when `cause` happened.
    #[error("{context}: {cause}")]
    Context {
        /// What was being done.
        context: String,
        /// The error.
        cause: Box<Error>,
    },
}

impl Classify for Error {
    fn class(&self) -> ErrorClass {
        match self {
            Error::Plan(e) => e.class(),
            Error::Sweep(e) => e.class(),
            Error::Store(e) => e.class(),
            Error::Report(e) => e.class(),
            Error::Compare(e) => e.class(),
            Error::Target(e) => e.class(),
            Error::Ode(e) => e.class(),
            Error::Output(e) => e.class(),
            Error::Io { cause, .. } => cause.class(),
            Error::Os(cause) => cause.class(),
            Error::Invalid { .. } => ErrorClass::Input,
            Error::Context { cause, .. } => cause.class(),
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            Error::Plan(e) => e.io_error(),
            Error::Sweep(e) => e.io_error(),
            Error::Store(e) => e.io_error(),
            Error::Report(e) => e.io_error(),
            Error::Compare(e) => e.io_error(),
            Error::Target(e) => e.io_error(),
            Error::Ode(e) => e.io_error(),
            Error::Output(e) => e.io_error(),
            Error::Io { cause, .. } | Error::Os(cause) => Some(cause),
            Error::Invalid { .. } => None,
            Error::Context { cause, .. } => cause.io_error(),
        }
    }
}

impl Error {
    /// `field = value: expected …`.
    pub fn invalid(field: &str, value: impl fmt::Display, expected: impl Into<String>) -> Error {
        Error::Invalid {
            field: field.to_string(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}

/// A pipeline's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Adds what the pipeline was doing to an error.
trait Doing<T> {
    fn doing(self, context: impl FnOnce() -> String) -> Result<T>;
}

impl<T, E: Into<Error>> Doing<T> for std::result::Result<T, E> {
    fn doing(self, context: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| Error::Context {
            context: context(),
            cause: Box::new(e.into()),
        })
    }
}

/// Refuses an output folder that cannot be created or written, before any
/// work, so that the user gets one clear message (bad input).
pub fn check_writable(dir: &Path) -> Result<()> {
    roost_io::check_folder(dir)?;
    std::fs::create_dir_all(dir)
        .map_err(Error::Os)
        .doing(|| format!("cannot create the output folder {}", dir.display()))?;
    let probe = dir.join(".roost-write-test");
    std::fs::write(&probe, b"")
        .map_err(Error::Os)
        .doing(|| format!("the output folder {} is not writable", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}
