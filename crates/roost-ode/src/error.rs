//! The library's error type. Every message names the offending field, its
//! value and what was expected, so that the binary can print it unchanged.

use std::path::PathBuf;

/// Everything that can go wrong in the ODE analysis.
#[derive(Debug, thiserror::Error)]
pub enum OdeError {
    /// A file could not be written through the output guard.
    #[error(transparent)]
    Output(#[from] roost_io::IoError),
    /// A parameter or setting is out of its domain.
    #[error("{name} = {value}: {expected}")]
    Invalid {
        /// Field name, spelled like the command-line flag (`mu`, `rho-min`).
        name: &'static str,
        /// The offending value as given.
        value: String,
        /// What was expected instead.
        expected: String,
    },
    /// The step size of the integrator underflowed (should not happen for
    /// valid parameters; reported rather than looping forever).
    #[error("integration failed at t = {t}: step size {h:e} below the minimum")]
    StepSize {
        /// Time reached, in seconds.
        t: f64,
        /// Rejected step, in seconds.
        h: f64,
    },
    /// A fit did not converge (a failure at run time: exit 1).
    #[error("the {route} fit did not converge: {why}")]
    NoConvergence {
        /// The route (`time-courses`, `final-states`).
        route: &'static str,
        /// What happened.
        why: String,
    },
    /// The data cannot be fitted as asked (bad input: exit 2).
    #[error("{why}")]
    NoData {
        /// What is missing.
        why: String,
    },
    /// Writing an output file failed.
    #[error("writing {}: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause (in the message, so not a source: it prints once).
        cause: std::io::Error,
    },
    /// Drawing a figure failed.
    #[error("drawing {}: {msg}", path.display())]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// The backend's message.
        msg: String,
    },
}

impl OdeError {
    /// Shorthand for [`OdeError::Invalid`].
    pub fn invalid(name: &'static str, value: impl ToString, expected: impl ToString) -> Self {
        OdeError::Invalid {
            name,
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }
}

impl roost_core::Classify for OdeError {
    fn class(&self) -> roost_core::ErrorClass {
        use roost_core::ErrorClass;
        match self {
            OdeError::Invalid { .. } | OdeError::NoData { .. } => ErrorClass::Input,
            OdeError::Output(e) => roost_core::Classify::class(e),
            OdeError::Io { cause, .. } => roost_core::Classify::class(cause),
            OdeError::StepSize { .. } | OdeError::NoConvergence { .. } | OdeError::Plot { .. } => {
                ErrorClass::Runtime
            }
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            OdeError::Io { cause, .. } => roost_core::Classify::io_error(cause),
            OdeError::Output(e) => roost_core::Classify::io_error(e),
            _ => None,
        }
    }
}
