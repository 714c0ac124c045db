//! Logs held in memory: named columns of `f64` (the channels of `spec/channels.md`, or any
//! names a `[channels]` map points at) that a replay reads as it reads a log file, row by row
//! through [`wheeldiag_logs::RowSource`], its channels looked up by name as in a file
//! ([`MemoryLog::open_channels`]). The Python package hands its numpy arrays and pandas
//! frames in this form, so that arrays and files go through the same replay and diagnose alike.

use crate::{ErrorKind, Result};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use wheeldiag_logs::{LogError, RowSource};

/// A log in memory: columns of equal length. Non-finite values read as missing (`NaN`), as an
/// infinity in a file does.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryLog {
    name: PathBuf,
    columns: Vec<String>,
    data: Vec<Vec<f64>>,
    rows: usize,
}

impl MemoryLog {
    /// A log named `name` (what errors call it, e.g. `vehicle` or `motors["fl"]`) of the
    /// `columns` given as (channel, values). Every column must have as many values as the first.
    pub fn new(name: &str, columns: Vec<(String, Vec<f64>)>) -> Result<Self> {
        let rows = columns.first().map_or(0, |(_, v)| v.len());
        let first = columns.first().map(|(c, _)| c.clone()).unwrap_or_default();
        if let Some((channel, v)) = columns.iter().find(|(_, v)| v.len() != rows) {
            return Err(ErrorKind::ColumnLength {
                log: name.to_string(),
                channel: channel.clone(),
                len: v.len(),
                first,
                expected: rows,
            }
            .into());
        }
        let (columns, data) = columns.into_iter().unzip();
        Ok(MemoryLog {
            name: PathBuf::from(name),
            columns,
            data,
            rows,
        })
    }

    /// The name errors use.
    pub fn name(&self) -> &Path {
        &self.name
    }

    /// The channel names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Values of `channel`, if present.
    pub fn column(&self, channel: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .position(|c| c == channel)
            .and_then(|i| self.data.get(i))
            .map(Vec::as_slice)
    }

    /// A row stream over all of this log's columns (shared, not copied).
    pub fn source(self: &Arc<Self>) -> MemorySource {
        MemorySource {
            log: Arc::clone(self),
            columns: self.columns.clone(),
            index: (0..self.columns.len()).collect(),
            next: 0,
        }
    }

    /// A row stream of the channels a replay needs, by name, the time first, as
    /// [`wheeldiag_logs::open_channels`] gives them from a file: the stream's columns are
    /// exactly `time`, then `channels`; a channel that is not there is a
    /// [`LogError::MissingChannel`] naming this log and the channels it has.
    pub fn open_channels(
        self: &Arc<Self>,
        time: &str,
        channels: &[&str],
    ) -> Result<MemorySource, LogError> {
        let mut index = Vec::with_capacity(channels.len() + 1);
        for name in std::iter::once(&time).chain(channels) {
            let Some(i) = self.columns.iter().position(|c| c == name) else {
                return Err(LogError::MissingChannel {
                    path: self.name.clone(),
                    channel: name.to_string(),
                    present: self.columns.join(", "),
                });
            };
            index.push(i);
        }
        Ok(MemorySource {
            log: Arc::clone(self),
            columns: std::iter::once(&time)
                .chain(channels)
                .map(|c| c.to_string())
                .collect(),
            index,
            next: 0,
        })
    }
}

/// A [`RowSource`] reading some or all columns of a [`MemoryLog`].
pub struct MemorySource {
    log: Arc<MemoryLog>,
    /// The stream's column names.
    columns: Vec<String>,
    /// For each of them, its column in the log.
    index: Vec<usize>,
    next: usize,
}

impl RowSource for MemorySource {
    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn next_row(&mut self, row: &mut [f64]) -> Result<bool, LogError> {
        if self.next >= self.log.rows {
            return Ok(false);
        }
        let i = self.next;
        let mut slots = row.iter_mut();
        for (slot, &c) in slots.by_ref().zip(&self.index) {
            *slot = match self.log.data.get(c).and_then(|col| col.get(i)) {
                Some(v) if v.is_finite() => *v,
                _ => f64::NAN,
            };
        }
        slots.for_each(|s| *s = f64::NAN);
        self.next += 1;
        Ok(true)
    }

    fn rows_hint(&self) -> Option<u64> {
        Some(self.log.rows as u64)
    }

    fn path(&self) -> &Path {
        &self.log.name
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_rows_in_order_with_infinities_missing() {
        let log = Arc::new(
            MemoryLog::new(
                "vehicle",
                vec![
                    ("t".into(), vec![0.0, 0.001]),
                    ("ax".into(), vec![f64::INFINITY, 2.0]),
                ],
            )
            .unwrap(),
        );
        let mut s = log.source();
        assert_eq!(s.columns(), ["t", "ax"]);
        assert_eq!(s.rows_hint(), Some(2));
        let mut row = [0.0; 2];
        assert!(s.next_row(&mut row).unwrap());
        assert_eq!(row[0], 0.0);
        assert!(row[1].is_nan());
        assert!(s.next_row(&mut row).unwrap());
        assert_eq!(row, [0.001, 2.0]);
        assert!(!s.next_row(&mut row).unwrap());
    }

    #[test]
    fn channels_are_looked_up_by_name_in_the_order_asked() {
        let log = Arc::new(
            MemoryLog::new(
                "motors[\"fl\"]",
                vec![
                    ("Ia".into(), vec![1.0, 2.0]),
                    ("time".into(), vec![0.0, 0.001]),
                    ("unused".into(), vec![9.0, 9.0]),
                    ("Ib".into(), vec![-1.0, f64::NEG_INFINITY]),
                ],
            )
            .unwrap(),
        );
        let mut s = log.open_channels("time", &["Ib", "Ia"]).unwrap();
        assert_eq!(s.columns(), ["time", "Ib", "Ia"]);
        assert_eq!(s.rows_hint(), Some(2));
        assert_eq!(s.path(), Path::new("motors[\"fl\"]"));
        let mut row = [0.0; 3];
        assert!(s.next_row(&mut row).unwrap());
        assert_eq!(row, [0.0, -1.0, 1.0]);
        assert!(s.next_row(&mut row).unwrap());
        assert_eq!(row[0], 0.001);
        assert!(row[1].is_nan());
        assert_eq!(row[2], 2.0);
        assert!(!s.next_row(&mut row).unwrap());
    }

    #[test]
    fn a_channel_not_in_memory_is_named_with_those_present() {
        let log = Arc::new(
            MemoryLog::new(
                "vehicle",
                vec![("t".into(), vec![0.0]), ("ax".into(), vec![0.0])],
            )
            .unwrap(),
        );
        let e = log.open_channels("t", &["ax", "ay"]).err().unwrap();
        assert_eq!(
            e.to_string(),
            "vehicle: missing channel `ay` (channels present: t, ax)"
        );
    }

    #[test]
    fn columns_of_unequal_length_are_refused_by_name() {
        let e = MemoryLog::new(
            "motors[\"fl\"]",
            vec![("t".into(), vec![0.0, 1.0]), ("ia".into(), vec![0.0])],
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "motors[\"fl\"]: channel `ia` has 1 values, `t` has 2"
        );
    }
}
