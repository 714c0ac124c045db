//! A CSV file written row by row through one reused line buffer. Non-finite values are empty
//! fields; finite ones use Rust's shortest round-trip form (reading them back gives the same
//! `f64`).

use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// A CSV file written row by row through one reused line buffer.
pub struct CsvLog {
    out: BufWriter<File>,
    line: String,
}

impl CsvLog {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path, columns: &[&str]) -> Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut out = BufWriter::with_capacity(1 << 16, file);
        writeln!(out, "{}", columns.join(","))?;
        Ok(CsvLog {
            out,
            line: String::with_capacity(256),
        })
    }

    /// Appends one row.
    pub fn row(&mut self, values: &[f64]) -> Result<()> {
        self.line.clear();
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            if v.is_finite() {
                write!(self.line, "{v}")?;
            }
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())?;
        Ok(())
    }

    /// Flushes the file.
    pub fn finish(mut self) -> Result<()> {
        self.out.flush()?;
        Ok(())
    }
}
