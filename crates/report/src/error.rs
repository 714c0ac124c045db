//! The errors of figures and reports. Wrapped errors stay reachable through
//! [`std::error::Error::source`], so `{:#}` of an `anyhow` error built from one prints the whole
//! chain.

use crate::plot::PlotError;
use std::path::PathBuf;

/// A result of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why a figure or a report could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file or folder cannot be read or written (`action` says which).
    #[error("cannot {action} {}", path.display())]
    File {
        /// What was tried: `read`, `write`, `read scenario folder`.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A figure file cannot be drawn.
    #[error("cannot draw {}", path.display())]
    Draw {
        /// The figure file.
        path: PathBuf,
        /// The cause.
        source: PlotError,
    },
    /// A figure of figure 2 (the tire fit) cannot be drawn.
    #[error("cannot draw the tire-fit figure")]
    TireFit(#[source] PlotError),
    /// The page template does not parse.
    #[error("the paper template does not parse")]
    TemplateParse(#[source] minijinja::Error),
    /// The page cannot be rendered from its data.
    #[error("cannot render the paper template")]
    TemplateRender(#[source] minijinja::Error),
    /// The template engine failed.
    #[error(transparent)]
    Template(#[from] minijinja::Error),
    /// The scenario folder has no scenario file.
    #[error("no scenario files (*.toml) in {}", .0.display())]
    NoScenarios(PathBuf),
    /// Two scenario files of one name (their output folders would collide).
    #[error("{}: scenario name {name:?} is also used by {}", file.display(), other.display())]
    DuplicateName {
        /// The second file.
        file: PathBuf,
        /// The scenario name.
        name: String,
        /// The first file of that name.
        other: PathBuf,
    },
    /// The diagnoser's structural model does not load (its section of the report).
    #[error("the structural model of the diagnoser")]
    AnalysisModel(#[from] wheeldiag_analyze::ModelError),
    /// The structural analysis cannot run.
    #[error("the structural analysis of the diagnoser")]
    Analysis(#[from] wheeldiag_analyze::AnalysisError),
    /// No scenario to take the tire fit's vehicle from.
    #[error("no scenario to take the vehicle of the tire fit from")]
    NoVehicle,
    /// A scenario of the report failed (the file, then why).
    #[error("{}", path.display())]
    Scenario {
        /// The scenario file.
        path: PathBuf,
        /// Why.
        source: wheeldiag_session::Error,
    },
    /// A session step (validation, output folder) failed.
    #[error(transparent)]
    Session(#[from] wheeldiag_session::Error),
}
