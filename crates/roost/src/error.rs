//! The binary's error: the chain of messages a user reads, and the exit
//! code of ARCHITECTURE.md's policy. A library error enters through
//! [`From`], which asks the error its [`ErrorClass`] ([`Classify`], which
//! every library error implements next to its variants): the binary keeps
//! no list of error types, and a library error without a class does not
//! compile here. The binary's own refusals (flags that do not fit together)
//! are bad input: [`bail!`](crate::bail).

use std::fmt::Display;

use roost_core::{Classify, ErrorClass};

/// How the process ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    /// Bad usage or bad input: exit 2.
    Input,
    /// A failure at run time: exit 1.
    Runtime,
    /// Stopped by Ctrl-C after the runs in flight were stored: exit 130.
    Interrupted,
}

impl From<ErrorClass> for Exit {
    fn from(c: ErrorClass) -> Exit {
        match c {
            ErrorClass::Input => Exit::Input,
            ErrorClass::Runtime => Exit::Runtime,
        }
    }
}

/// An error of a command: its exit class and its messages, outermost
/// context first.
#[derive(Debug)]
pub struct Error {
    exit: Exit,
    chain: anyhow::Error,
}

/// A command's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl<E> From<E> for Error
where
    E: Classify + std::error::Error + Send + Sync + 'static,
{
    fn from(e: E) -> Error {
        Error {
            exit: e.class().into(),
            chain: anyhow::Error::new(e),
        }
    }
}

impl Error {
    /// Bad usage or bad input, in the binary's own words.
    pub fn input(message: impl Display + std::fmt::Debug + Send + Sync + 'static) -> Error {
        Error {
            exit: Exit::Input,
            chain: anyhow::Error::msg(message),
        }
    }

    /// A failure at run time outside the libraries (a thread pool that
    /// cannot start), with its cause.
    pub fn runtime(message: impl Display + std::fmt::Debug + Send + Sync + 'static) -> Error {
        Error {
            exit: Exit::Runtime,
            chain: anyhow::Error::msg(message),
        }
    }

    /// A failed JSON write: its I/O error where it has one (a closed pipe
    /// ends quietly, a full disk exits 1).
    pub fn json(e: serde_json::Error) -> Error {
        if e.is_io() {
            let kind = e.io_error_kind().unwrap_or(std::io::ErrorKind::Other);
            return std::io::Error::new(kind, e.to_string()).into();
        }
        Error::runtime(e.to_string())
    }

    /// A command stopped by Ctrl-C after storing its runs in flight.
    pub fn interrupted(message: impl Display + std::fmt::Debug + Send + Sync + 'static) -> Error {
        Error {
            exit: Exit::Interrupted,
            chain: anyhow::Error::msg(message),
        }
    }

    /// The exit code: the class's, or 0 for a closed stdout (`roost ode …
    /// | head` ends quietly, as in ripgrep).
    pub fn code(&self) -> u8 {
        if self.is_closed_pipe() {
            return 0;
        }
        match self.exit {
            Exit::Input => 2,
            Exit::Runtime => 1,
            Exit::Interrupted => 130,
        }
    }

    fn is_closed_pipe(&self) -> bool {
        self.chain.chain().any(|c| {
            c.downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
        })
    }

    fn context(self, c: impl Display + Send + Sync + 'static) -> Error {
        Error {
            exit: self.exit,
            chain: self.chain.context(c),
        }
    }
}

/// The messages, outermost first (`a: b: c`).
impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#}", self.chain)
    }
}

/// anyhow's `context`, keeping the class of the error it wraps.
pub trait Context<T> {
    /// Wraps the error with `c`.
    fn context<C: Display + Send + Sync + 'static>(self, c: C) -> Result<T>;
    /// Wraps the error with the message `f` makes, only on failure.
    fn with_context<C: Display + Send + Sync + 'static, F: FnOnce() -> C>(self, f: F) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context<C: Display + Send + Sync + 'static>(self, c: C) -> Result<T> {
        self.map_err(|e| e.into().context(c))
    }

    fn with_context<C: Display + Send + Sync + 'static, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.map_err(|e| e.into().context(f()))
    }
}

/// Returns early with a bad-input error made by `format!`.
#[macro_export]
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::error::Error::input(format!($($arg)*)))
    };
}

/// `bail!` unless the condition holds.
#[macro_export]
macro_rules! ensure {
    ($cond:expr, $($arg:tt)*) => {
        if !$cond {
            $crate::bail!($($arg)*);
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn io(kind: std::io::ErrorKind) -> Error {
        std::io::Error::from(kind).into()
    }

    #[test]
    fn the_class_of_the_library_error_decides_the_code_through_any_context() {
        let full = Err::<(), _>(std::io::Error::from(std::io::ErrorKind::StorageFull))
            .context("writing out.csv")
            .context("roost export")
            .unwrap_err();
        assert_eq!(full.code(), 1);
        assert!(
            full.to_string()
                .starts_with("roost export: writing out.csv: "),
            "{full}"
        );
        assert_eq!(io(std::io::ErrorKind::NotFound).code(), 2);
        assert_eq!(io(std::io::ErrorKind::PermissionDenied).code(), 2);
        assert_eq!(io(std::io::ErrorKind::BrokenPipe).code(), 0);
        let plan: Error = roost_input::plan::PlanError::UnknownPreset("x".into()).into();
        assert_eq!(plan.code(), 2);
        assert_eq!(Error::input("--jobs 9: too many").code(), 2);
        assert_eq!(Error::interrupted("stopped").code(), 130);
    }
}
