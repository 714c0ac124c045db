//! What can go wrong in making an FMU (the C functions report through FMI status codes and the
//! logger instead).

use std::path::PathBuf;
use wheeldiag_core::highlevel::ConfigError;

/// Why an FMU could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file cannot be read or written (`action` says which).
    #[error("cannot {action} {}", path.display())]
    File {
        /// What was tried.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The `--meta` file does not validate.
    #[error("{}: {message}", path.display())]
    Meta {
        /// The file.
        path: PathBuf,
        /// Where in it and why.
        message: String,
    },
    /// A recording convention that the FMU's inputs do not have.
    #[error("{}: {message}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is not supported and what to do.
        message: String,
    },
    /// The diagnoser refuses a parameter value.
    #[error("parameter {0}")]
    Parameter(ConfigError),
    /// The shared library of the FMU was not found.
    #[error(
        "the FMU library {name} was not found (looked in: {tried}); build it with `cargo build --release -p wheeldiag-fmu` or give --library PATH (or WHEELDIAG_FMU_LIBRARY)"
    )]
    LibraryNotFound {
        /// The file name looked for.
        name: &'static str,
        /// The places tried.
        tried: String,
    },
}

/// A result of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
