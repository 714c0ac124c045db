//! A trace table: named columns written to CSV as rows arrive, with a decimated copy kept in
//! memory for the plots (at most about [`KEEP_ROWS`] rows, so memory stays flat however long
//! the run).

use crate::Result;
use std::path::Path;
use wheeldiag_logs::RowSink;
use wheeldiag_logs::csv::CsvSink;

/// Rows kept in memory for plotting, at most (about).
pub const KEEP_ROWS: u64 = 40_000;

/// A CSV trace with a plotting copy.
pub struct Table {
    names: Vec<&'static str>,
    csv: Option<CsvSink>,
    csv_stride: u64,
    keep_stride: u64,
    rows: u64,
    kept: Vec<Vec<f64>>,
}

impl Table {
    /// A table of `names` expecting about `expected_rows` rows. Every `csv_stride`-th row goes
    /// to the CSV file at `path` (none if `path` is `None`).
    pub fn new(
        names: Vec<&'static str>,
        path: Option<&Path>,
        expected_rows: u64,
        csv_stride: u64,
    ) -> Result<Self> {
        let csv = match path {
            Some(p) => Some(CsvSink::create(p, &names)?),
            None => None,
        };
        let keep_stride = expected_rows.div_ceil(KEEP_ROWS).max(1);
        let kept = names
            .iter()
            .map(|_| Vec::with_capacity((expected_rows / keep_stride + 1) as usize))
            .collect();
        Ok(Table {
            names,
            csv,
            csv_stride: csv_stride.max(1),
            keep_stride,
            rows: 0,
            kept,
        })
    }

    /// A table in memory only, keeping every `stride`-th row however many arrive (no cap:
    /// full-rate copies for a caller that asked for them, e.g. the Python package's `Run`).
    pub fn in_memory(names: Vec<&'static str>, expected_rows: u64, stride: u64) -> Self {
        let stride = stride.max(1);
        let kept = names
            .iter()
            .map(|_| Vec::with_capacity((expected_rows / stride + 1) as usize))
            .collect();
        Table {
            names,
            csv: None,
            csv_stride: 1,
            keep_stride: stride,
            rows: 0,
            kept,
        }
    }

    /// The column names.
    pub fn names(&self) -> &[&'static str] {
        &self.names
    }

    /// The kept copy of every column, in column order.
    pub fn columns(&self) -> impl Iterator<Item = (&'static str, &[f64])> {
        self.names
            .iter()
            .copied()
            .zip(self.kept.iter().map(Vec::as_slice))
    }

    /// The kept copy of every column, by value, in column order.
    pub fn into_columns(self) -> Vec<(&'static str, Vec<f64>)> {
        self.names.into_iter().zip(self.kept).collect()
    }

    /// Rows pushed so far (kept or not).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// A table of no columns and no file, to stand in for one moved elsewhere for a while.
    pub fn empty() -> Self {
        Table {
            names: Vec::new(),
            csv: None,
            csv_stride: 1,
            keep_stride: 1,
            rows: 0,
            kept: Vec::new(),
        }
    }

    /// Appends one row (`values` in column order).
    pub fn push(&mut self, values: &[f64]) -> Result<()> {
        if self.rows % self.csv_stride == 0
            && let Some(csv) = &mut self.csv
        {
            csv.write_row(values)?;
        }
        if self.rows % self.keep_stride == 0 {
            for (col, v) in self.kept.iter_mut().zip(values) {
                col.push(*v);
            }
        }
        self.rows += 1;
        Ok(())
    }

    /// The kept copy of column `name` (empty if there is no such column).
    pub fn column(&self, name: &str) -> &[f64] {
        self.names
            .iter()
            .position(|n| *n == name)
            .and_then(|i| self.kept.get(i))
            .map(Vec::as_slice)
            .unwrap_or(&[])
    }

    /// Flushes the CSV file.
    pub fn finish(&mut self) -> Result<()> {
        if let Some(csv) = self.csv.take() {
            Box::new(csv).finish()?;
        }
        Ok(())
    }
}
