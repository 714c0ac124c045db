//! wheeldiag-logs: measurement logs in any of the formats of `spec/channels.md` (CSV, Parquet,
//! MDF4, behind the same two traits): a log is a stream of rows of named `f64` channels, each a
//! finite number or `NaN` where a sample is missing (an infinity in a file reads as missing).
//! Readers stream (constant memory whatever the log's length); writers append row by row. No
//! diagnosis here: the session crate maps these rows onto samples.
//!
//! - [`open`], [`create`]: a log by its extension ([`Format`]), as a [`RowSource`] or
//!   [`RowSink`]; every error is a [`LogError`] naming the file;
//! - [`open_channels`]: the channels a replay needs, by name, the time first (in MDF4 looked
//!   up across channel groups, each group's time its master);
//! - `align`: channels at different rates onto one clock, held, never interpolated
//!   ([`Alignment`] says what was held);
//! - [`csv`]: CSV with a header row, shortest round-trip numbers;
//! - [`mf4`]: ASAM MDF 4 (several channel groups, sorted, optionally deflate-compressed data
//!   blocks);
//! - [`can`]: CAN logs (BLF, ASC, candump) decoded with a DBC file, as rows of signals;
//! - `parquet` (feature `parquet`, on by default): Apache Parquet through the arrow reader and
//!   writer; without the feature `.parquet` files give [`LogError::Unsupported`];
//! - `robustness_tests`: damaged files of every format are refused, never a panic.

mod align;
pub mod can;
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
    /// A channel the log has but cannot give (it is in several channel groups, it is not a
    /// number, its channel group cannot be read, ...).
    #[error("{path}: channel `{channel}`: {reason}")]
    Channel {
        /// The file.
        path: PathBuf,
        /// The channel asked for.
        channel: String,
        /// Why it cannot be read.
        reason: String,
    },
    /// A CAN log and a DBC file that do not fit together (none of the mapped messages in the
    /// log, frames shorter than their signals, a mapped message that never comes).
    #[error("{path}: does not match {}: {reason}", dbc.display())]
    Mismatch {
        /// The CAN log.
        path: PathBuf,
        /// The DBC file.
        dbc: PathBuf,
        /// What does not fit, and where.
        reason: String,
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
    /// How channels at different rates were put onto the rows' clock so far (logs that hold
    /// several rates: multi-group MDF4, CAN); `None` for a log of one rate.
    fn alignment(&self) -> Option<Alignment> {
        None
    }
}

/// How a log's channels at different rates were put onto one clock, so far
/// (`docs/extensions/channels.md`, "Channels at different rates").
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Alignment {
    /// What clocks the rows (a channel group, a CAN message).
    pub clock: String,
    /// The clock's period, s, once known (a CAN log's from its pre-scan).
    pub period: Option<f64>,
    /// For each column that held a value between its samples: its name and the rows in which
    /// it did.
    pub held: Vec<(String, u64)>,
    /// Rows with at least one held value.
    pub held_rows: u64,
    /// Rows inserted where a sample of the clock was missing (its channels missing there).
    pub gap_rows: u64,
}

impl Alignment {
    /// The state of `aligner`, whose columns are `columns` after the time.
    pub(crate) fn of(aligner: &align::Aligner, columns: &[String], clock: &str) -> Self {
        Alignment {
            clock: clock.to_string(),
            period: aligner.base_period(),
            held: columns
                .iter()
                .skip(1)
                .zip(aligner.held())
                .filter(|(_, n)| **n > 0)
                .map(|(c, n)| (c.clone(), *n))
                .collect(),
            held_rows: aligner.held_rows(),
            gap_rows: aligner.gap_rows(),
        }
    }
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

/// Opens the log `path` for reading the channels a replay needs: the time, then `channels`,
/// by their names in the log; the source's columns are exactly these (the time named `time`).
/// In CSV and Parquet logs they are columns by name. In MDF4 files each channel is looked up in
/// every channel group and its time is its group's master (found by its type, whatever its
/// name); channels of several groups come merged onto the clock of the fastest of them
/// ([`mf4::Mf4Source::open_channels`]). A channel that is not there is a
/// [`LogError::MissingChannel`].
pub fn open_channels(
    path: &Path,
    time: &str,
    channels: &[&str],
) -> Result<Box<dyn RowSource>, LogError> {
    if Format::of(path) == Some(Format::Mf4) {
        return Ok(Box::new(mf4::Mf4Source::open_channels(
            path, time, channels,
        )?));
    }
    Ok(Box::new(Projected::new(open(path)?, time, channels)?))
}

/// The names of the channels in the log `path` (in an MDF4 file, of every channel group,
/// masters left out), to see what a file holds before choosing channels.
pub fn channel_names(path: &Path) -> Result<Vec<String>, LogError> {
    if Format::of(path) == Some(Format::Mf4) {
        return mf4::Mf4Source::channel_names(path);
    }
    Ok(open(path)?.columns().to_vec())
}

/// Some columns of a log, by name, in a given order.
struct Projected {
    src: Box<dyn RowSource>,
    columns: Vec<String>,
    index: Vec<usize>,
    raw: Vec<f64>,
}

impl Projected {
    fn new(src: Box<dyn RowSource>, time: &str, channels: &[&str]) -> Result<Self, LogError> {
        let cols = src.columns();
        let mut index = Vec::with_capacity(channels.len() + 1);
        for name in std::iter::once(&time).chain(channels) {
            let Some(i) = cols.iter().position(|c| c == name) else {
                return Err(LogError::MissingChannel {
                    path: src.path().to_path_buf(),
                    channel: name.to_string(),
                    present: cols.join(", "),
                });
            };
            index.push(i);
        }
        let raw = vec![f64::NAN; cols.len()];
        let columns = std::iter::once(&time)
            .chain(channels)
            .map(|c| c.to_string())
            .collect();
        Ok(Projected {
            src,
            columns,
            index,
            raw,
        })
    }
}

impl RowSource for Projected {
    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn next_row(&mut self, row: &mut [f64]) -> Result<bool, LogError> {
        if !self.src.next_row(&mut self.raw)? {
            return Ok(false);
        }
        let mut slots = row.iter_mut();
        for (slot, &i) in slots.by_ref().zip(&self.index) {
            *slot = self.raw.get(i).copied().unwrap_or(f64::NAN);
        }
        slots.for_each(|s| *s = f64::NAN);
        Ok(true)
    }

    fn rows_hint(&self) -> Option<u64> {
        self.src.rows_hint()
    }

    fn path(&self) -> &Path {
        self.src.path()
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
