//! CSV logs: a header row of channel names, one row per sample, empty field (or `NaN`) for a
//! missing sample. Numbers are written in their shortest round-trip form (`zmij`, the Ryū
//! family: `1.0`, `-0.25`, `1e-7`), so reading them back gives the very `f64` the simulation
//! produced.

use super::{LogError, RowSink, RowSource};
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// A CSV log being read, one record at a time, from a file (or any reader).
pub struct CsvSource<R = BufReader<File>> {
    path: PathBuf,
    reader: ::csv::Reader<R>,
    columns: Vec<String>,
    record: ::csv::ByteRecord,
    row: u64,
    rows_hint: Option<u64>,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> LogError + '_ {
    move |source| LogError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn malformed(path: &Path, e: ::csv::Error) -> LogError {
    LogError::Malformed {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

impl CsvSource {
    /// Opens `path` and reads its header.
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let file = File::open(path).map_err(io(path))?;
        let size = file.metadata().map(|m| m.len()).ok();
        Self::from_reader(BufReader::with_capacity(1 << 16, file), path, size)
    }
}

impl<R: Read> CsvSource<R> {
    /// Reads the CSV log in `input` and its header; `path` names it in errors, `size` (bytes,
    /// if known) gives the row-count estimate.
    pub fn from_reader(input: R, path: &Path, size: Option<u64>) -> Result<Self, LogError> {
        let mut reader = ::csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(false)
            .buffer_capacity(1 << 16)
            .from_reader(input);
        let header = reader.headers().map_err(|e| malformed(path, e))?;
        let columns: Vec<String> = header.iter().map(|h| h.trim().to_string()).collect();
        if columns.is_empty() || columns.iter().all(String::is_empty) {
            return Err(LogError::Malformed {
                path: path.to_path_buf(),
                reason: "no header row".into(),
            });
        }
        // About 12 bytes a value: a row-count estimate for plot decimation only.
        let rows_hint = size.map(|s| s / (12 * columns.len() as u64).max(1));
        Ok(CsvSource {
            path: path.to_path_buf(),
            reader,
            columns,
            record: ::csv::ByteRecord::new(),
            row: 0,
            rows_hint,
        })
    }
}

/// Parses one field: empty, `NaN` or an infinity (not a measurement) is missing.
fn parse_field(bytes: &[u8]) -> Option<f64> {
    let text = std::str::from_utf8(bytes).ok()?.trim();
    if text.is_empty() || text.eq_ignore_ascii_case("nan") {
        return Some(f64::NAN);
    }
    text.parse::<f64>()
        .ok()
        .map(|v| if v.is_finite() { v } else { f64::NAN })
}

impl<R: Read + Send> RowSource for CsvSource<R> {
    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn next_row(&mut self, row: &mut [f64]) -> Result<bool, LogError> {
        let more = self
            .reader
            .read_byte_record(&mut self.record)
            .map_err(|e| malformed(&self.path, e))?;
        if !more {
            return Ok(false);
        }
        self.row += 1;
        for (i, slot) in row.iter_mut().enumerate() {
            let field = self.record.get(i).unwrap_or(b"");
            *slot = match parse_field(field) {
                Some(v) => v,
                None => {
                    return Err(LogError::BadValue {
                        path: self.path.clone(),
                        row: self.row,
                        channel: self.columns.get(i).cloned().unwrap_or_default(),
                        value: String::from_utf8_lossy(field).into_owned(),
                    });
                }
            };
        }
        Ok(true)
    }

    fn rows_hint(&self) -> Option<u64> {
        self.rows_hint
    }

    fn path(&self) -> &Path {
        &self.path
    }
}

/// A CSV log being written through one reused line buffer.
pub struct CsvSink {
    path: PathBuf,
    out: BufWriter<File>,
    line: String,
}

impl CsvSink {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path, columns: &[&str]) -> Result<Self, LogError> {
        let file = File::create(path).map_err(io(path))?;
        let mut out = BufWriter::with_capacity(1 << 16, file);
        writeln!(out, "{}", columns.join(",")).map_err(io(path))?;
        Ok(CsvSink {
            path: path.to_path_buf(),
            out,
            line: String::with_capacity(256),
        })
    }
}

impl RowSink for CsvSink {
    fn write_row(&mut self, row: &[f64]) -> Result<(), LogError> {
        self.line.clear();
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            if v.is_finite() {
                self.line.push_str(zmij::Buffer::new().format_finite(*v));
            }
        }
        self.line.push('\n');
        self.out
            .write_all(self.line.as_bytes())
            .map_err(io(&self.path))
    }

    fn finish(mut self: Box<Self>) -> Result<(), LogError> {
        self.out.flush().map_err(io(&self.path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_bit_for_bit_with_missing_samples() {
        let dir = std::env::temp_dir().join(format!("wd-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.csv");
        let rows = [[0.0, 0.1 + 0.2, f64::NAN], [1e-300, -3.5, 1.0 / 3.0]];
        let mut sink: Box<dyn RowSink> =
            Box::new(CsvSink::create(&path, &["t", "a", "b"]).unwrap());
        for r in &rows {
            sink.write_row(r).unwrap();
        }
        sink.finish().unwrap();
        let mut src = CsvSource::open(&path).unwrap();
        assert_eq!(src.columns(), ["t", "a", "b"]);
        let mut buf = [0.0; 3];
        for r in &rows {
            assert!(src.next_row(&mut buf).unwrap());
            for (a, b) in buf.iter().zip(r) {
                assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
            }
        }
        assert!(!src.next_row(&mut buf).unwrap());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_bad_value_names_row_and_channel_and_a_short_row_is_malformed() {
        let dir = std::env::temp_dir().join(format!("wd-csv-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.csv");
        std::fs::write(&path, "t,ax\n0,1\n0.001,abc\n").unwrap();
        let mut src = CsvSource::open(&path).unwrap();
        let mut buf = [0.0; 2];
        assert!(src.next_row(&mut buf).unwrap());
        let e = src.next_row(&mut buf).unwrap_err().to_string();
        assert!(
            e.contains("row 2") && e.contains("`ax`") && e.contains("abc"),
            "{e}"
        );
        std::fs::write(&path, "t,ax\n0,1\n0.001\n").unwrap();
        let mut src = CsvSource::open(&path).unwrap();
        assert!(src.next_row(&mut buf).unwrap());
        assert!(src.next_row(&mut buf).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
