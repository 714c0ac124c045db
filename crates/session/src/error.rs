//! The errors of a session. Each names what it is about (file, key, line); wrapped errors stay
//! reachable through [`std::error::Error::source`], so `{:#}` of an `anyhow` error built from
//! one prints the whole chain.

use std::path::PathBuf;
use wheeldiag_core::highlevel::ConfigError;
use wheeldiag_logs::LogError;
use wheeldiag_sim::run::RunError;
use wheeldiag_sim::scenario::ScenarioError;

/// An error from a caller's hook (the figures of a run).
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// A result of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why a run, a replay or its output failed: an [`ErrorKind`], boxed, so that a `Result` of
/// the per-sample calls stays one word (as `anyhow`'s was) and costs nothing on the way up the
/// observers of a run.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct Error(Box<ErrorKind>);

impl Error {
    /// What went wrong.
    pub fn kind(&self) -> &ErrorKind {
        &self.0
    }

    /// What went wrong, by value.
    pub fn into_kind(self) -> ErrorKind {
        *self.0
    }
}

macro_rules! from {
    ($($t:ty),*) => {$(
        impl From<$t> for Error {
            fn from(e: $t) -> Self {
                Error(Box::new(e.into()))
            }
        }
    )*};
}

from!(
    ErrorKind,
    std::io::Error,
    LogError,
    RunError,
    serde_json::Error,
    toml::ser::Error
);

/// What went wrong in a run, a replay or its output.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ErrorKind {
    /// A file or folder cannot be read, created, replaced or moved (`action` says which).
    #[error("cannot {action} {}", path.display())]
    File {
        /// What was tried: `read`, `create`, `replace`, `move output into`.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// An output file cannot be written.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A log cannot be read or written.
    #[error(transparent)]
    Log(#[from] LogError),
    /// A scenario (or a recording's `meta.toml`) does not validate; `origin` names the file.
    #[error("{origin}: {error}")]
    Scenario {
        /// The file.
        origin: String,
        /// Where in it and why.
        error: ScenarioError,
    },
    /// A `[diagnosis]` table does not apply; `origin` names the file.
    #[error("{origin}: {error}")]
    Settings {
        /// The file.
        origin: String,
        /// Which setting and why.
        error: SettingError,
    },
    /// The diagnoser refused its settings.
    #[error("diagnosis: {0}")]
    Diagnoser(ConfigError),
    /// The simulation could not be built.
    #[error(transparent)]
    Run(#[from] RunError),
    /// `diagnosis.json` cannot be made.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A recording's `meta.toml` cannot be made.
    #[error(transparent)]
    Toml(#[from] toml::ser::Error),
    /// The output folder has no name (`..`, `/`).
    #[error("output folder {} has no name", .0.display())]
    Unnamed(PathBuf),
    /// The output path is a file.
    #[error("output {} exists and is not a folder", .0.display())]
    NotAFolder(PathBuf),
    /// A `--map` entry that cannot be used.
    #[error("--map {entry:?}: {problem}")]
    Map {
        /// The entry as given.
        entry: String,
        /// What is wrong with it.
        problem: MapProblem,
    },
    /// A vehicle recording without its vehicle log.
    #[error("{}: no vehicle log (vehicle.csv, vehicle.parquet or vehicle.mf4)", .0.display())]
    NoVehicleLog(PathBuf),
    /// A bench recording without its motor log.
    #[error("{}: no motor log (motor_bench.csv, .parquet or .mf4)", .0.display())]
    NoMotorLog(PathBuf),
    /// A recording's `[can]` table that cannot be used.
    #[error("{}: {message}", meta.display())]
    Can {
        /// The recording's `meta.toml`.
        meta: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The clock of a log's vehicle samples (a CAN message) is not at the vehicle rate.
    #[error("{}: the vehicle samples come every {:.3} ms ({clock}), but the vehicle rate is {rate} Hz ({:.3} ms): set `[rates] vehicle` in meta.toml", path.display(), period * 1e3, 1e3 / rate)]
    ClockRate {
        /// The log.
        path: PathBuf,
        /// What clocks its samples.
        clock: String,
        /// Its period, s.
        period: f64,
        /// `[rates] vehicle` (or the default), Hz.
        rate: f64,
    },
    /// A row of a log that cannot be replayed.
    #[error("{}: row {row}: {problem}", path.display())]
    Row {
        /// The log.
        path: PathBuf,
        /// 1-based data row.
        row: u64,
        /// What is wrong with it.
        problem: RowProblem,
    },
    /// [`crate::replay::replay`] was given another number of lanes than the recording has
    /// motor logs.
    #[error("{lanes} motor lanes for {logs} motor logs")]
    Lanes {
        /// Lanes given.
        lanes: usize,
        /// Motor logs.
        logs: usize,
    },
    /// A log's reader thread ended without saying so.
    #[error("a log's reader thread stopped without an end")]
    ReaderStopped,
    /// A motor log's reader thread panicked.
    #[error("a motor log's reader thread panicked")]
    ReaderPanicked,
    /// A log in memory ([`crate::memory::MemoryLog`]) whose columns differ in length.
    #[error("{log}: channel `{channel}` has {len} values, `{first}` has {expected}")]
    ColumnLength {
        /// The log's name.
        log: String,
        /// The column that differs.
        channel: String,
        /// Its length.
        len: usize,
        /// The first column.
        first: String,
        /// The first column's length.
        expected: usize,
    },
    /// A recording in memory without the log its kind needs.
    #[error("{origin}: a {kind} recording needs {needed}")]
    MissingLog {
        /// What describes the recording (its `meta.toml`).
        origin: String,
        /// `vehicle` or `motor-bench`.
        kind: &'static str,
        /// The log it needs.
        needed: &'static str,
    },
    /// A motor log or a motor step for a motor that this recording or diagnoser does not have.
    #[error("{origin}: no motor {motor:?} in a {kind} recording (motors: {expected})")]
    NoSuchMotor {
        /// What describes the recording or diagnoser.
        origin: String,
        /// The name given.
        motor: String,
        /// `vehicle` or `motor-bench`.
        kind: &'static str,
        /// The names it has.
        expected: &'static str,
    },
    /// A streamed sample whose time does not increase.
    #[error("{stream}: time goes back or repeats, from {from} s to {to} s")]
    TimeOrder {
        /// Which stream (`vehicle`, `motor fl`, ...).
        stream: String,
        /// The previous sample's time, s.
        from: f64,
        /// This sample's time, s.
        to: f64,
    },
    /// A streamed sample whose time is not a finite number.
    #[error("{stream}: time `t` is {t}, not a finite number")]
    BadTime {
        /// Which stream (`vehicle`, `motor fl`, ...).
        stream: String,
        /// The time given.
        t: f64,
    },
    /// A vehicle sample for a motor-bench diagnoser.
    #[error("{origin}: a motor-bench diagnoser takes motor samples only (motor `bench`)")]
    BenchHasNoVehicle {
        /// What describes the diagnoser.
        origin: String,
    },
    /// The figures of a run cannot be drawn (the caller's [`crate::simulate::DrawFigures`]).
    #[error(transparent)]
    Figures(BoxError),
}

/// A `[diagnosis]` setting that does not apply. Errors name the key and its line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SettingError {
    /// A value that is neither a number nor a boolean.
    #[error("line {line}: `diagnosis.{key}`: expected a number or a boolean, got {value}")]
    NotANumber {
        /// 1-based line.
        line: usize,
        /// The key, without `diagnosis.`.
        key: String,
        /// The value found.
        value: toml::Value,
    },
    /// A setting the diagnoser refuses.
    #[error("line {line}: `diagnosis.{key}`: {error}")]
    Refused {
        /// 1-based line.
        line: usize,
        /// The key, without `diagnosis.`.
        key: String,
        /// Why.
        error: ConfigError,
    },
    /// The nominal vehicle model, once every `model.*` setting is applied, is not valid.
    #[error("diagnosis model: {0}")]
    Model(ConfigError),
    /// `thresholds` names no scheme ([`crate::scheme`]).
    #[error(
        "line {line}: `diagnosis.thresholds`: expected \"paper\", \"calibrated\" or \"sequential\", got {value}"
    )]
    NotAScheme {
        /// 1-based line.
        line: usize,
        /// The value found.
        value: toml::Value,
    },
    /// The built-in table of the calibrated schemes does not apply (a broken build).
    #[error("{0}")]
    Table(String),
}

/// What is wrong with a `--map` entry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MapProblem {
    /// No `=`.
    #[error("expected OURS=THEIRS or OURS=THEIRS*SCALE")]
    Syntax,
    /// A scale that is not a finite non-zero number.
    #[error("scale {0:?} is not a finite non-zero number")]
    Scale(String),
    /// A name that is not one of ours.
    #[error("{0:?} is not a channel of spec/channels.md")]
    UnknownChannel(String),
}

/// What is wrong with a row of a replayed log.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RowProblem {
    /// `t` is missing.
    #[error("time `t` is missing")]
    NoTime,
    /// `t` does not increase.
    #[error("time goes back or repeats, from {from} s to {to} s")]
    Backwards {
        /// The previous row's time, s.
        from: f64,
        /// This row's time, s.
        to: f64,
    },
    /// A gap of more missing samples than a replay inserts.
    #[error("a gap of {0} s")]
    Gap(f64),
}
