//! Apache Parquet logs (cargo feature `parquet`).
//!
//! Written: one nullable `DOUBLE` (Arrow `Float64`) column per channel, in the given order; a
//! missing sample (any non-finite value) is a Parquet null. Values are stored with the PLAIN
//! encoding (no dictionary), so they read back bit for bit; pages are Snappy-compressed; the
//! file is streamed in row groups of [`ROW_GROUP_ROWS`] rows, so the writer holds at most one
//! row group in memory.
//!
//! Read, including files of other tools: every top-level column of a numeric type (`Float64`,
//! `Float32`, `Float16`, signed and unsigned integers of 8 to 64 bits) is a channel, in the
//! file's column order, cast to `f64` (integers beyond 2^53 round to the nearest `f64`). Other
//! columns (strings, booleans, decimals, timestamps, dates, nested types) are skipped: only
//! numeric columns are supported, so time must be a numeric column `t` in seconds (or another
//! numeric column mapped to `t`, with a scale, by `meta.toml`'s channel map). Nulls and `NaN`
//! are missing samples. The reader decodes one record batch of [`BATCH_ROWS`] rows at a time
//! into one `f64` buffer per column (the decoder's own buffer for a `Float64` column without
//! nulls) and hands rows out by index: memory does not grow with the log's length. Pages may be uncompressed or Snappy, zstd, gzip or LZ4 compressed (the
//! defaults of pyarrow/pandas, polars, DuckDB and Spark); Brotli pages are reported as
//! malformed.
//!
//! A corrupt or truncated file gives [`LogError::Malformed`] naming the file. The decoder is a
//! third-party library fed untrusted bytes; should it panic on some input, the panic is caught
//! at this boundary and reported as a malformed file as well.

use super::{LogError, RowSink, RowSource};
use ::parquet::arrow::ArrowWriter;
use ::parquet::arrow::ProjectionMask;
use ::parquet::arrow::arrow_reader::{ParquetRecordBatchReader, ParquetRecordBatchReaderBuilder};
use ::parquet::basic::Compression;
use ::parquet::errors::ParquetError;
use ::parquet::file::metadata::ParquetMetaData;
use ::parquet::file::properties::WriterProperties;
use ::parquet::file::reader::ChunkReader;
use arrow_array::builder::Float64Builder;
use arrow_array::cast::AsArray;
use arrow_array::types::{
    ArrowPrimitiveType, Float16Type, Float32Type, Float64Type, Int8Type, Int16Type, Int32Type,
    Int64Type, UInt8Type, UInt16Type, UInt32Type, UInt64Type,
};
use arrow_array::{Array, ArrayRef, RecordBatch};
use arrow_buffer::ScalarBuffer;
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use std::fs::File;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per row group written (64 Ki rows: 3.4 s of a 20 kHz motor log, 0.5 MiB a column).
pub const ROW_GROUP_ROWS: usize = 1 << 16;

/// Rows decoded per record batch when reading.
pub const BATCH_ROWS: usize = 1 << 13;

fn malformed(path: &Path, reason: impl std::fmt::Display) -> LogError {
    LogError::Malformed {
        path: path.to_path_buf(),
        reason: format!("not a readable Parquet log: {reason}"),
    }
}

fn io(path: &Path, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> LogError {
    LogError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    }
}

/// Runs `f` on untrusted input, turning a panic of the decoder into an error.
fn guarded<T>(path: &Path, f: impl FnOnce() -> Result<T, LogError>) -> Result<T, LogError> {
    catch_unwind(AssertUnwindSafe(f))
        .unwrap_or_else(|_| Err(malformed(path, "the Parquet decoder failed on this file")))
}

/// Whether a column of this type is read as a channel.
fn is_numeric(t: &DataType) -> bool {
    matches!(
        t,
        DataType::Float64
            | DataType::Float32
            | DataType::Float16
            | DataType::Int8
            | DataType::Int16
            | DataType::Int32
            | DataType::Int64
            | DataType::UInt8
            | DataType::UInt16
            | DataType::UInt32
            | DataType::UInt64
    )
}

/// The values of `a` (of primitive type `T`), converted by `f`.
fn convert<T: ArrowPrimitiveType>(a: &dyn Array, f: impl Fn(T::Native) -> f64) -> Option<Vec<f64>> {
    Some(
        a.as_primitive_opt::<T>()?
            .values()
            .iter()
            .map(|&v| f(v))
            .collect(),
    )
}

/// One column of a batch as `f64`, nulls as `NaN`. A `Float64` column without nulls is shared
/// with the decoder's buffer; any other is converted into a new buffer.
fn column_to_f64(a: &dyn Array) -> Option<ScalarBuffer<f64>> {
    let nulls = a.nulls().filter(|n| n.null_count() > 0);
    let mut out = match a.data_type() {
        DataType::Float64 => {
            let values = a.as_primitive_opt::<Float64Type>()?.values();
            if nulls.is_none() {
                return Some(values.clone());
            }
            values.to_vec()
        }
        DataType::Float32 => convert::<Float32Type>(a, f64::from)?,
        DataType::Float16 => convert::<Float16Type>(a, f64::from)?,
        DataType::Int8 => convert::<Int8Type>(a, f64::from)?,
        DataType::Int16 => convert::<Int16Type>(a, f64::from)?,
        DataType::Int32 => convert::<Int32Type>(a, f64::from)?,
        DataType::Int64 => convert::<Int64Type>(a, |v| v as f64)?,
        DataType::UInt8 => convert::<UInt8Type>(a, f64::from)?,
        DataType::UInt16 => convert::<UInt16Type>(a, f64::from)?,
        DataType::UInt32 => convert::<UInt32Type>(a, f64::from)?,
        DataType::UInt64 => convert::<UInt64Type>(a, |v| v as f64)?,
        _ => return None,
    };
    if let Some(nulls) = nulls {
        for (slot, valid) in out.iter_mut().zip(nulls.iter()) {
            if !valid {
                *slot = f64::NAN;
            }
        }
    }
    Some(out.into())
}

/// Checks that every column chunk lies inside the file of `size` bytes (the decoder asserts
/// non-negative offsets rather than reporting them).
fn check_chunks(meta: &ParquetMetaData, size: u64) -> Result<(), String> {
    for (g, rg) in meta.row_groups().iter().enumerate() {
        if rg.num_rows() < 0 {
            return Err(format!("row group {g}: {} rows", rg.num_rows()));
        }
        for c in rg.columns() {
            let start = c.dictionary_page_offset().unwrap_or(c.data_page_offset());
            let inside = u64::try_from(start)
                .ok()
                .zip(u64::try_from(c.compressed_size()).ok())
                .and_then(|(s, n)| s.checked_add(n))
                .is_some_and(|end| end <= size);
            if !inside {
                return Err(format!(
                    "row group {g}, column `{}`: {} bytes at offset {start}, outside the file of {size} bytes",
                    c.column_path(),
                    c.compressed_size()
                ));
            }
        }
    }
    Ok(())
}

/// A Parquet log being read, one record batch at a time.
pub struct ParquetSource {
    path: PathBuf,
    /// `None` once the end is reached or the file failed.
    reader: Option<ParquetRecordBatchReader>,
    columns: Vec<String>,
    /// The current batch, one buffer per column.
    buffers: Vec<ScalarBuffer<f64>>,
    /// Rows in the current batch, and the next one to hand out.
    len: usize,
    pos: usize,
    rows_hint: Option<u64>,
}

impl ParquetSource {
    /// Opens `path` and reads its footer (schema and row groups).
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let file = File::open(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_reader(file, path)
    }

    /// Reads a Parquet log held in memory; `name` names it in errors.
    pub fn from_bytes(bytes: Vec<u8>, name: &Path) -> Result<Self, LogError> {
        Self::from_reader(bytes::Bytes::from(bytes), name)
    }

    fn from_reader<T: ChunkReader + 'static>(input: T, path: &Path) -> Result<Self, LogError> {
        guarded(path, || {
            let size = input.len();
            let builder =
                ParquetRecordBatchReaderBuilder::try_new(input).map_err(|e| malformed(path, e))?;
            check_chunks(builder.metadata(), size).map_err(|e| malformed(path, e))?;
            let (keep, columns): (Vec<usize>, Vec<String>) = builder
                .schema()
                .fields()
                .iter()
                .enumerate()
                .filter(|(_, f)| is_numeric(f.data_type()))
                .map(|(i, f)| (i, f.name().clone()))
                .unzip();
            if columns.is_empty() {
                let found: Vec<String> = builder
                    .schema()
                    .fields()
                    .iter()
                    .map(|f| format!("{}: {}", f.name(), f.data_type()))
                    .collect();
                return Err(malformed(
                    path,
                    format!(
                        "no numeric column (columns present: {})",
                        if found.is_empty() {
                            "none".to_string()
                        } else {
                            found.join(", ")
                        }
                    ),
                ));
            }
            let rows_hint = u64::try_from(builder.metadata().file_metadata().num_rows()).ok();
            let mask = ProjectionMask::roots(builder.parquet_schema(), keep);
            let reader = builder
                .with_projection(mask)
                .with_batch_size(BATCH_ROWS)
                .build()
                .map_err(|e| malformed(path, e))?;
            Ok(ParquetSource {
                path: path.to_path_buf(),
                reader: Some(reader),
                buffers: Vec::with_capacity(columns.len()),
                columns,
                len: 0,
                pos: 0,
                rows_hint,
            })
        })
    }

    /// Decodes the next non-empty batch; `Ok(false)` at the end.
    fn fill(&mut self) -> Result<bool, LogError> {
        loop {
            let Some(reader) = self.reader.as_mut() else {
                return Ok(false);
            };
            let path = &self.path;
            let columns = self.columns.len();
            let buffers = &mut self.buffers;
            let next = guarded(path, || match reader.next() {
                None => Ok(None),
                Some(Err(e)) => Err(malformed(path, e)),
                Some(Ok(batch)) => {
                    if batch.num_columns() != columns {
                        return Err(malformed(path, "a record batch lacks columns"));
                    }
                    buffers.clear();
                    for a in batch.columns() {
                        buffers.push(column_to_f64(a.as_ref()).ok_or_else(|| {
                            malformed(path, format!("column of type {}", a.data_type()))
                        })?);
                    }
                    Ok(Some(batch.num_rows()))
                }
            });
            match next {
                Ok(Some(0)) => {}
                Ok(Some(n)) => {
                    self.len = n;
                    self.pos = 0;
                    return Ok(true);
                }
                Ok(None) => {
                    self.reader = None;
                    return Ok(false);
                }
                Err(e) => {
                    self.reader = None;
                    self.len = 0;
                    return Err(e);
                }
            }
        }
    }
}

impl RowSource for ParquetSource {
    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn next_row(&mut self, row: &mut [f64]) -> Result<bool, LogError> {
        if self.pos >= self.len && !self.fill()? {
            return Ok(false);
        }
        let pos = self.pos;
        self.pos += 1;
        let n = self.buffers.len().min(row.len());
        let (values, rest) = row.split_at_mut(n);
        for (slot, col) in values.iter_mut().zip(&self.buffers) {
            // An infinity is no measurement: missing, like a null.
            *slot = col
                .get(pos)
                .copied()
                .filter(|v| v.is_finite())
                .unwrap_or(f64::NAN);
        }
        rest.fill(f64::NAN);
        Ok(true)
    }

    fn rows_hint(&self) -> Option<u64> {
        self.rows_hint
    }

    fn path(&self) -> &Path {
        &self.path
    }
}

/// A Parquet log being written, one row group buffered at a time.
pub struct ParquetSink {
    path: PathBuf,
    writer: ArrowWriter<File>,
    schema: SchemaRef,
    builders: Vec<Float64Builder>,
    rows: usize,
    row_group_rows: usize,
}

impl ParquetSink {
    /// Creates `path` with one nullable `Float64` column per name, in row groups of
    /// [`ROW_GROUP_ROWS`] rows.
    pub fn create(path: &Path, columns: &[&str]) -> Result<Self, LogError> {
        Self::create_with(path, columns, ROW_GROUP_ROWS)
    }

    /// As [`ParquetSink::create`], with row groups of `row_group_rows` rows (at least 1).
    pub fn create_with(
        path: &Path,
        columns: &[&str],
        row_group_rows: usize,
    ) -> Result<Self, LogError> {
        if columns.is_empty() {
            return Err(malformed(path, "a log needs at least one column"));
        }
        let row_group_rows = row_group_rows.max(1);
        let schema = Arc::new(Schema::new(
            columns
                .iter()
                .map(|c| Field::new(*c, DataType::Float64, true))
                .collect::<Vec<_>>(),
        ));
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_dictionary_enabled(false)
            .set_max_row_group_row_count(Some(row_group_rows))
            .build();
        let file = File::create(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let writer =
            ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(|e| io(path, e))?;
        let capacity = row_group_rows.min(ROW_GROUP_ROWS);
        Ok(ParquetSink {
            path: path.to_path_buf(),
            writer,
            schema,
            builders: (0..columns.len())
                .map(|_| Float64Builder::with_capacity(capacity))
                .collect(),
            rows: 0,
            row_group_rows,
        })
    }

    /// Encodes the buffered rows as one row group.
    fn flush_group(&mut self) -> Result<(), LogError> {
        if self.rows == 0 {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = self
            .builders
            .iter_mut()
            .map(|b| Arc::new(b.finish()) as ArrayRef)
            .collect();
        self.rows = 0;
        let path = &self.path;
        let batch = RecordBatch::try_new(self.schema.clone(), arrays).map_err(|e| io(path, e))?;
        self.writer
            .write(&batch)
            .map_err(|e| write_error(path, e))?;
        self.writer.flush().map_err(|e| write_error(path, e))
    }
}

fn write_error(path: &Path, e: ParquetError) -> LogError {
    match e {
        ParquetError::External(source) => io(path, source),
        other => io(path, other),
    }
}

impl RowSink for ParquetSink {
    fn write_row(&mut self, row: &[f64]) -> Result<(), LogError> {
        if row.len() != self.builders.len() {
            return Err(malformed(
                &self.path,
                format!(
                    "a row of {} values for {} columns",
                    row.len(),
                    self.builders.len()
                ),
            ));
        }
        for (b, &v) in self.builders.iter_mut().zip(row) {
            if v.is_finite() {
                b.append_value(v);
            } else {
                b.append_null();
            }
        }
        self.rows += 1;
        if self.rows >= self.row_group_rows {
            self.flush_group()?;
        }
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> Result<(), LogError> {
        self.flush_group()?;
        let path = &self.path;
        self.writer
            .into_inner()
            .map(drop)
            .map_err(|e| write_error(path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("wd-parquet-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Writes `rows` through the `RowSink` trait object, as `log::create` hands it out.
    fn write(path: &Path, columns: &[&str], rows: &[Vec<f64>], group: usize) {
        let mut sink: Box<dyn RowSink> =
            Box::new(ParquetSink::create_with(path, columns, group).unwrap());
        for r in rows {
            sink.write_row(r).unwrap();
        }
        sink.finish().unwrap();
    }

    fn read_all(src: &mut dyn RowSource) -> Result<Vec<Vec<f64>>, LogError> {
        let mut out = Vec::new();
        let mut buf = vec![0.0; src.columns().len()];
        while src.next_row(&mut buf)? {
            out.push(buf.clone());
        }
        Ok(out)
    }

    /// Awkward values (subnormal, signed zero, extremes) and missing samples (NaN, ±inf).
    fn awkward_rows(n: usize) -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 5e-5;
                vec![
                    t,
                    (0.1 + 0.2) * i as f64,
                    if i % 7 == 3 { f64::NAN } else { -0.0 },
                    [5e-324, f64::MAX, f64::MIN_POSITIVE, 1.0 / 3.0][i % 4],
                    if i % 11 == 0 {
                        f64::INFINITY
                    } else {
                        (t * 1e3).sin()
                    },
                ]
            })
            .collect()
    }

    #[test]
    fn rows_round_trip_bit_for_bit_with_nulls_across_row_groups_and_batches() {
        let dir = scratch("rt");
        let path = dir.join("x.parquet");
        let cols = ["t", "a", "b", "c", "d"];
        // Row groups of 1000 rows and batches of BATCH_ROWS: both boundaries are crossed.
        let rows = awkward_rows(2 * BATCH_ROWS + 123);
        write(&path, &cols, &rows, 1000);
        let mut src = ParquetSource::open(&path).unwrap();
        assert_eq!(src.columns(), cols);
        assert_eq!(src.rows_hint(), Some(rows.len() as u64));
        let back = read_all(&mut src).unwrap();
        assert_eq!(back.len(), rows.len());
        for (a, b) in back.iter().zip(&rows) {
            // Every non-finite value was written as a null, which reads back as NaN.
            let missing = |y: f64| if y.is_finite() { y } else { f64::NAN };
            assert!(
                a.iter().zip(b).all(|(x, y)| same(*x, missing(*y))),
                "{a:?} vs {b:?}"
            );
        }
        // Reading on after the end stays at the end.
        assert!(!src.next_row(&mut [0.0; 5]).unwrap());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn missing_samples_are_parquet_nulls_in_snappy_row_groups() {
        let dir = scratch("nulls");
        let path = dir.join("x.parquet");
        let rows = awkward_rows(2500);
        write(&path, &["t", "a", "b", "c", "d"], &rows, 1000);
        let file = File::open(&path).unwrap();
        let b = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
        let meta = b.metadata();
        assert_eq!(meta.num_row_groups(), 3);
        assert_eq!(meta.row_group(0).num_rows(), 1000);
        for f in b.schema().fields() {
            assert_eq!(f.data_type(), &DataType::Float64);
            assert!(f.is_nullable());
        }
        let rg = meta.row_group(0);
        assert!(
            rg.columns()
                .iter()
                .all(|c| c.compression() == Compression::SNAPPY)
        );
        // Column b: NaN at i % 7 == 3; column d: +inf at i % 11 == 0. Both are nulls.
        let expect_b = (0..2500).filter(|i| i % 7 == 3).count();
        let expect_d = (0..2500).filter(|i| i % 11 == 0).count();
        let (mut nb, mut nd) = (0, 0);
        for batch in b.build().unwrap() {
            let batch = batch.unwrap();
            nb += batch.column(2).null_count();
            nd += batch.column(4).null_count();
        }
        assert_eq!((nb, nd), (expect_b, expect_d));
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A file as other tools write it: mixed numeric types, a string column, nulls and NaN,
    /// dictionary encoding (the writer's default) and `compression`.
    fn write_foreign(path: &Path, compression: Compression) {
        use arrow_array::{
            Float32Array, Float64Array, Int16Array, Int64Array, StringArray, UInt32Array,
        };
        let schema = Arc::new(Schema::new(vec![
            Field::new("name", DataType::Utf8, true),
            Field::new("ia", DataType::Float32, true),
            Field::new("count", DataType::Int64, false),
            Field::new("t", DataType::Float64, false),
            Field::new("code", DataType::Int16, true),
            Field::new("raw", DataType::UInt32, true),
        ]));
        let batch = RecordBatch::try_new(
            schema.clone(),
            vec![
                Arc::new(StringArray::from(vec![Some("x"), None, Some("z")])),
                Arc::new(Float32Array::from(vec![Some(1.5f32), None, Some(f32::NAN)])),
                Arc::new(Int64Array::from(vec![1i64 << 53, -7, 0])),
                Arc::new(Float64Array::from(vec![0.0, 5e-5, 1e-4])),
                Arc::new(Int16Array::from(vec![Some(-3i16), Some(4), None])),
                Arc::new(UInt32Array::from(vec![u32::MAX, 0, 1])),
            ],
        )
        .unwrap();
        let props = WriterProperties::builder()
            .set_compression(compression)
            .build();
        let mut w = ArrowWriter::try_new(File::create(path).unwrap(), schema, Some(props)).unwrap();
        w.write(&batch).unwrap();
        w.close().unwrap();
    }

    #[test]
    fn foreign_files_cast_numeric_columns_and_skip_the_rest() {
        let dir = scratch("foreign");
        let path = dir.join("x.parquet");
        for compression in [
            Compression::UNCOMPRESSED,
            Compression::ZSTD(Default::default()),
            Compression::GZIP(Default::default()),
            Compression::LZ4_RAW,
        ] {
            write_foreign(&path, compression);
            let mut src = ParquetSource::open(&path).unwrap();
            assert_eq!(src.columns(), ["ia", "count", "t", "code", "raw"]);
            let back = read_all(&mut src).unwrap();
            let expect = [
                [1.5, 9007199254740992.0, 0.0, -3.0, 4294967295.0],
                [f64::NAN, -7.0, 5e-5, 4.0, 0.0],
                [f64::NAN, 0.0, 1e-4, f64::NAN, 1.0],
            ];
            assert_eq!(back.len(), 3, "{compression}");
            for (a, b) in back.iter().zip(&expect) {
                assert!(a.iter().zip(b).all(|(x, y)| same(*x, *y)), "{a:?} vs {b:?}");
            }
        }
        let mut src = ParquetSource::open(&path).unwrap();
        assert_eq!(src.columns(), ["ia", "count", "t", "code", "raw"]);
        let back = read_all(&mut src).unwrap();
        let expect = [
            [1.5, 9007199254740992.0, 0.0, -3.0, 4294967295.0],
            [f64::NAN, -7.0, 5e-5, 4.0, 0.0],
            [f64::NAN, 0.0, 1e-4, f64::NAN, 1.0],
        ];
        assert_eq!(back.len(), 3);
        for (a, b) in back.iter().zip(&expect) {
            assert!(a.iter().zip(b).all(|(x, y)| same(*x, *y)), "{a:?} vs {b:?}");
        }
        // A longer row buffer is filled with NaN past the columns.
        let mut src = ParquetSource::open(&path).unwrap();
        let mut wide = [0.0; 7];
        assert!(src.next_row(&mut wide).unwrap());
        assert!(wide[5].is_nan() && wide[6].is_nan() && wide[0] == 1.5);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_file_without_numeric_columns_or_not_parquet_is_malformed_naming_it() {
        let name = Path::new("some/log.parquet");
        for bytes in [Vec::new(), b"PAR1".to_vec(), b"t,ax\n0,1\n".to_vec()] {
            let e = ParquetSource::from_bytes(bytes, name).err().unwrap();
            assert!(matches!(e, LogError::Malformed { .. }), "{e}");
            assert!(e.to_string().starts_with("some/log.parquet: "), "{e}");
        }
        let dir = scratch("strings");
        let path = dir.join("x.parquet");
        let schema = Arc::new(Schema::new(vec![Field::new("s", DataType::Utf8, false)]));
        let batch = RecordBatch::try_new(
            schema.clone(),
            vec![Arc::new(arrow_array::StringArray::from(vec!["a"]))],
        )
        .unwrap();
        let mut w = ArrowWriter::try_new(File::create(&path).unwrap(), schema, None).unwrap();
        w.write(&batch).unwrap();
        w.close().unwrap();
        let e = ParquetSource::open(&path).err().unwrap().to_string();
        assert!(
            e.contains("no numeric column") && e.contains("s: Utf8"),
            "{e}"
        );
        // A row of the wrong width is refused, not padded.
        let mut sink = ParquetSink::create(&dir.join("y.parquet"), &["t", "a"]).unwrap();
        assert!(sink.write_row(&[0.0]).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn an_empty_log_reads_as_no_rows() {
        let dir = scratch("empty");
        let path = dir.join("x.parquet");
        write(&path, &["t", "ia"], &[], 10);
        let mut src = ParquetSource::open(&path).unwrap();
        assert_eq!(src.columns(), ["t", "ia"]);
        assert_eq!(src.rows_hint(), Some(0));
        assert!(!src.next_row(&mut [0.0; 2]).unwrap());
        std::fs::remove_dir_all(&dir).ok();
    }

    /// SplitMix64 (Steele, Lea & Flood 2014): a seeded stream for the mutations.
    struct Mix(u64);
    impl Mix {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next() % n.max(1) as u64) as usize
        }
    }

    #[test]
    fn thousands_of_mutated_files_give_errors_or_rows_never_a_panic() {
        let dir = scratch("mutate");
        let (ours, theirs) = (dir.join("ours.parquet"), dir.join("theirs.parquet"));
        write(
            &ours,
            &["t", "ia", "ib", "theta", "vd"],
            &awkward_rows(300),
            100,
        );
        write_foreign(&theirs, Compression::ZSTD(Default::default()));
        let bases = [
            std::fs::read(&ours).unwrap(),
            std::fs::read(&theirs).unwrap(),
        ];
        std::fs::remove_dir_all(&dir).ok();
        let name = Path::new("mutated.parquet");
        let mut rng = Mix(6);
        let (mut rejected, mut read) = (0, 0);
        for k in 0..3000 {
            let good = &bases[k % 2];
            let mut bytes = good.clone();
            match rng.below(4) {
                // Truncation anywhere.
                0 => bytes.truncate(rng.below(good.len())),
                // A few random bytes replaced.
                1 => {
                    for _ in 0..=rng.below(4) {
                        let i = rng.below(bytes.len());
                        bytes[i] = rng.next() as u8;
                    }
                }
                // One bit flipped in the footer (the thrift metadata and its length).
                2 => {
                    let i = good.len() - 1 - rng.below(good.len().min(600));
                    bytes[i] ^= 1 << rng.below(8);
                }
                // A run of bytes overwritten with 0xFF (huge lengths, counts, offsets).
                _ => {
                    let i = rng.below(bytes.len());
                    let end = (i + 1 + rng.below(8)).min(bytes.len());
                    bytes[i..end].fill(0xFF);
                }
            }
            let outcome = ParquetSource::from_bytes(bytes, name).and_then(|mut s| read_all(&mut s));
            match outcome {
                Ok(_) => read += 1,
                Err(e) => {
                    assert!(matches!(e, LogError::Malformed { .. }), "{e}");
                    assert!(e.to_string().starts_with("mutated.parquet: "), "{e}");
                    rejected += 1;
                }
            }
        }
        // Both outcomes occur: the mutations reach the decoder, not only the magic bytes.
        assert!(
            rejected > 1000 && read > 100,
            "rejected {rejected}, read {read}"
        );
    }
}
