//! The core's error type, and the error classes every library's errors
//! belong to. Every message names the field, the value and what was
//! expected, so that a front end can print it as is; its [`ErrorClass`]
//! tells the front end whether the user's input was at fault (the command
//! line exits 2) or the run-time environment (exit 1).

use std::path::Path;

/// Whose fault an error is: the exit policy of ARCHITECTURE.md.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorClass {
    /// Bad usage or bad input: a flag, a file's contents, a store of another
    /// plan, a path that cannot be used. Fixing the input fixes it.
    Input,
    /// A failure at run time: a full disk, an I/O or SQLite error, a figure
    /// that could not be drawn, a fit that did not converge. The same input
    /// may succeed on another machine or another day.
    Runtime,
}

/// An error that knows its [`ErrorClass`]. Every library error type of
/// roost implements it, next to its variants, so that a front end asks the
/// error instead of keeping a list of types; a wrapping error answers with
/// the class of what it wraps.
pub trait Classify {
    /// The class of this error.
    fn class(&self) -> ErrorClass;

    /// The operating-system error at its root, if it has one (a front end
    /// picks its exception by it: Python's FileNotFoundError, …). The cause
    /// is in the message, never a `source`, so that it prints once.
    fn io_error(&self) -> Option<&std::io::Error> {
        None
    }
}

/// An operating-system error by its kind: a path that cannot be used (no
/// such file, no permission, a folder where a file was expected, a
/// read-only file system, a name too long) is bad input; anything else
/// (a full disk, a quota, a device error) is a failure at run time.
impl Classify for std::io::Error {
    fn class(&self) -> ErrorClass {
        use std::io::ErrorKind as K;
        if self.raw_os_error().is_some_and(unusable_path_errno) {
            return ErrorClass::Input;
        }
        match self.kind() {
            K::NotFound
            | K::PermissionDenied
            | K::AlreadyExists
            | K::InvalidInput
            | K::InvalidData
            | K::NotADirectory
            | K::IsADirectory
            | K::DirectoryNotEmpty
            | K::ReadOnlyFilesystem
            | K::Unsupported => ErrorClass::Input,
            _ => ErrorClass::Runtime,
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        Some(self)
    }
}

/// ENAMETOOLONG and ELOOP, which have no stable `ErrorKind`.
#[cfg(target_os = "linux")]
fn unusable_path_errno(code: i32) -> bool {
    matches!(code, 36 | 40)
}

#[cfg(not(target_os = "linux"))]
fn unusable_path_errno(_: i32) -> bool {
    false
}

impl Classify for ScenarioError {
    fn class(&self) -> ErrorClass {
        match self {
            ScenarioError::Io { cause, .. } => cause.class(),
            ScenarioError::InFile { inner, .. } => inner.class(),
            _ => ErrorClass::Input,
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            ScenarioError::Io { cause, .. } => Some(cause),
            ScenarioError::InFile { inner, .. } => inner.io_error(),
            _ => None,
        }
    }
}

/// What can be wrong with a scenario. Stepping a validated scenario cannot fail.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// A field has a value outside its domain.
    #[error("{field} = {value}: expected {expected}")]
    Invalid {
        /// Dotted path of the field, as in a scenario file.
        field: String,
        /// The offending value.
        value: String,
        /// What the field accepts.
        expected: String,
    },
    /// The file is not valid TOML or has unknown keys (message with line and column).
    #[error("{message}")]
    Parse {
        /// The parser's message.
        message: String,
    },
    /// The file declares a format version this build does not read.
    #[error("scenario version {found} is not supported: this build reads version {supported}")]
    Version {
        /// The file's `version`.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {cause}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// A controller fault stopped the run: a sensor read but not
    /// declared, or (a batched controller) a reply the world cannot use.
    #[error("{0}")]
    Controller(Box<crate::control::Fault>),
    /// Any of the above, in a file.
    #[error("{path}: {inner}")]
    InFile {
        /// The path as given.
        path: String,
        /// The error.
        inner: Box<ScenarioError>,
    },
}

impl ScenarioError {
    /// This error, in the file at `path`.
    pub fn in_file(self, path: &Path) -> ScenarioError {
        ScenarioError::InFile {
            path: path.display().to_string(),
            inner: Box::new(self),
        }
    }
}
