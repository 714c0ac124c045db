//! The errors of a campaign. Wrapped errors stay reachable through
//! [`std::error::Error::source`]; [`Chain`] prints an error with its sources as `anyhow`'s
//! `{:#}` does (a failed run's `error` in `runs.jsonl`).

use std::fmt;
use std::path::PathBuf;
use wheeldiag_core::highlevel::ConfigError;
use wheeldiag_report::plot::PlotError;

/// A result of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why a campaign, a merge or a calibration failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file cannot be read (`action` says what was tried).
    #[error("cannot {action} {}", path.display())]
    File {
        /// What was tried: `read`.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// An output file cannot be written.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The campaign file does not validate.
    #[error(transparent)]
    Spec(#[from] crate::spec::SpecError),
    /// A run's scenario, diagnosis or output failed.
    #[error(transparent)]
    Session(#[from] wheeldiag_session::Error),
    /// The simulation could not be built.
    #[error(transparent)]
    Run(#[from] wheeldiag_sim::run::RunError),
    /// JSON (`runs.jsonl`, `metrics.json`) cannot be made.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A run of a campaign is not a vehicle scenario.
    #[error("{origin}: campaigns run vehicle scenarios")]
    NotVehicle {
        /// The run's name.
        origin: String,
    },
    /// The diagnoser refused a run's settings.
    #[error("{run}: diagnosis: {error}")]
    Diagnoser {
        /// The run's name.
        run: String,
        /// Why.
        error: ConfigError,
    },
    /// The worker threads cannot be started.
    #[error("thread pool: {0}")]
    ThreadPool(rayon::ThreadPoolBuildError),
    /// A soak's options or page (`wheeldiag soak`).
    #[error("soak: {0}")]
    Soak(String),
    /// A figure of the page cannot be drawn.
    #[error("figure")]
    Figure(#[source] PlotError),
    /// The page template does not parse.
    #[error("the campaign template does not parse")]
    TemplateParse(#[source] minijinja::Error),
    /// The page cannot be rendered from its data.
    #[error("cannot render the campaign template")]
    TemplateRender(#[source] minijinja::Error),
    /// The template engine failed.
    #[error(transparent)]
    Template(#[from] minijinja::Error),
    /// `index.html` cannot be made (the error and its causes, on one line).
    #[error("index.html: {}", Chain(.0.as_ref()))]
    Page(Box<Error>),
    /// A line of `runs.jsonl` that is not a run record.
    #[error("{}: line {line}", path.display())]
    RunsLine {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// Why.
        source: serde_json::Error,
    },
    /// `merge` without folders.
    #[error("merge needs at least one campaign output folder")]
    NoFolders,
    /// Folders of different campaigns given to `merge`.
    #[error("{} holds another campaign than {} (campaign.toml differs)", dir.display(), first.display())]
    OtherCampaign {
        /// The folder that differs.
        dir: PathBuf,
        /// The first folder.
        first: PathBuf,
    },
    /// A run index the campaign does not have.
    #[error("{}: run {index} is beyond the campaign's {runs} runs", dir.display())]
    RunBeyond {
        /// The folder.
        dir: PathBuf,
        /// The run index.
        index: u64,
        /// Runs of the campaign.
        runs: u64,
    },
    /// A run given twice with different results.
    #[error("{}: run {index} differs from the same run in another folder", dir.display())]
    RunDiffers {
        /// The folder.
        dir: PathBuf,
        /// The run index.
        index: u64,
    },
    /// Debounce candidates that are not positive times.
    #[error("debounce candidates must be positive times, got {0:?}")]
    BadDebounce(Vec<f64>),
    /// A calibration margin below 1.
    #[error("margin must be >= 1, got {0}")]
    BadMargin(f64),
    /// A fit quantile outside (0, 1).
    #[error("--fit: the quantile must be within (0, 1), got {0}")]
    BadQuantile(f64),
    /// A largest sequential-test drift outside the grid.
    #[error("--sequential: the largest drift must be within 0.3..0.85 of the threshold, got {0}")]
    BadDrift(f64),
}

/// An error and its sources, joined by `: ` (what `anyhow` prints for `{:#}`).
pub struct Chain<'a>(pub &'a (dyn std::error::Error + 'static));

impl fmt::Display for Chain<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)?;
        let mut cause = self.0.source();
        while let Some(e) = cause {
            write!(f, ": {e}")?;
            cause = e.source();
        }
        Ok(())
    }
}
