//! wheeldiag-logs: measurement logs in any of the formats of `spec/channels.md` (CSV, Parquet,
//! MDF4, behind the same two traits): a log is a stream of rows of named `f64` channels, each a
//! finite number or `NaN` where a sample is missing (an infinity in a file reads as missing).
//! Readers stream (constant memory whatever the log's length); writers append row by row. No
//! diagnosis here: the session crate maps these rows onto samples.
//!
//! - [`open`], [`create`]: a log by its extension ([`Format`]), as a [`RowSource`] or
//!   [`RowSink`]; every error is a [`LogError`] naming the file;
//! - [`csv`]: CSV with a header row, shortest round-trip numbers;
//! - [`mf4`]: ASAM MDF 4 (sorted, optionally deflate-compressed data blocks);
//! - `parquet` (feature `parquet`, on by default): Apache Parquet through the arrow reader and
//!   writer; without the feature `.parquet` files give [`LogError::Unsupported`];
//! - `robustness_tests`: damaged files of every format are refused, never a panic.

pub mod csv;
pub mod mf4;
#[cfg(feature = "parquet")]
pub mod parquet;
#[cfg(test)]
mod robustness_tests;

use std::path::{Path, PathBuf};

/// A log format, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated values with a header row (`.csv`).
    Csv,
    /// Apache Parquet (`.parquet`).
    Parquet,
    /// ASAM MDF 4 (`.mf4`).
    Mf4,
}

impl Format {
    /// The file extension.
    pub const fn extension(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Parquet => "parquet",
            Format::Mf4 => "mf4",
        }
    }

    /// All formats, in the order a recording folder is searched.
    pub const ALL: [Format; 3] = [Format::Csv, Format::Parquet, Format::Mf4];

    /// The format of `path` by its extension.
    pub fn of(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Format::ALL.into_iter().find(|f| f.extension() == ext)
    }
}

/// Why a log cannot be read or written. Always names the file; rows are 1-based data rows.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    /// The file cannot be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a valid log of its format (truncated, corrupt, wrong header).
    #[error("{path}: {reason}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A value that is not a number.
    #[error("{path}: row {row}, channel `{channel}`: not a number: {value:?}")]
    BadValue {
        /// The file.
        path: PathBuf,
        /// 1-based data row.
        row: u64,
        /// Channel name.
        channel: String,
        /// The text found.
        value: String,
    },
    /// A channel the diagnoser needs is not in the log.
    #[error("{path}: missing channel `{channel}` (channels present: {present})")]
    MissingChannel {
        /// The file.
        path: PathBuf,
        /// The channel asked for (after the channel map).
        channel: String,
        /// What the file has.
        present: String,
    },
    /// This build cannot read or write the format.
    #[error("{path}: the {format} format is not available in this build")]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// The format's extension.
        format: &'static str,
    },
}

/// A stream of rows (`Send`: a replay reads each log on its own thread).
pub trait RowSource: Send {
    /// Channel names, in row order.
    fn columns(&self) -> &[String];
    /// Reads the next row into `row` (one value per column, `NaN` for a missing sample);
    /// `Ok(false)` at the end of the log.
    fn next_row(&mut self, row: &mut [f64]) -> Result<bool, LogError>;
    /// How many rows the log holds, if the format says so cheaply (or an estimate).
    fn rows_hint(&self) -> Option<u64>;
    /// The file being read.
    fn path(&self) -> &Path;
}

/// A log being written.
pub trait RowSink {
    /// Appends one row (one value per column; non-finite = missing).
    fn write_row(&mut self, row: &[f64]) -> Result<(), LogError>;
    /// Flushes and closes the file.
    fn finish(self: Box<Self>) -> Result<(), LogError>;
}

/// Opens the log `path` for reading, by its extension.
pub fn open(path: &Path) -> Result<Box<dyn RowSource>, LogError> {
    match Format::of(path) {
        Some(Format::Csv) => Ok(Box::new(csv::CsvSource::open(path)?)),
        Some(Format::Mf4) => Ok(Box::new(mf4::Mf4Source::open(path)?)),
        #[cfg(feature = "parquet")]
        Some(Format::Parquet) => Ok(Box::new(parquet::ParquetSource::open(path)?)),
        #[allow(unreachable_patterns)]
        Some(f) => Err(LogError::Unsupported {
            path: path.to_path_buf(),
            format: f.extension(),
        }),
        None => Err(LogError::Malformed {
            path: path.to_path_buf(),
            reason: "unknown log format (expected .csv, .parquet or .mf4)".into(),
        }),
    }
}

/// Creates the log `path` with `columns`, by its extension.
pub fn create(path: &Path, columns: &[&str]) -> Result<Box<dyn RowSink>, LogError> {
    match Format::of(path) {
        Some(Format::Csv) => Ok(Box::new(csv::CsvSink::create(path, columns)?)),
        Some(Format::Mf4) => Ok(Box::new(mf4::Mf4Sink::create(path, columns)?)),
        #[cfg(feature = "parquet")]
        Some(Format::Parquet) => Ok(Box::new(parquet::ParquetSink::create(path, columns)?)),
        #[allow(unreachable_patterns)]
        Some(f) => Err(LogError::Unsupported {
            path: path.to_path_buf(),
            format: f.extension(),
        }),
        None => Err(LogError::Malformed {
            path: path.to_path_buf(),
            reason: "unknown log format (expected .csv, .parquet or .mf4)".into(),
        }),
    }
}
