//! Bad logs never panic (issue 6): truncated, bit-flipped and garbage variants of valid logs of
//! every format are read to their end or refused with a [`LogError`]; every value a reader
//! hands out is a finite number or `NaN` (a missing sample), never an infinity or a value
//! outside the row; a reader never loops (more rows than its bytes can hold). Through the
//! replay, a damaged recording is an error or is diagnosed with its missing samples flagged.
//!
//! The variants are deterministic (a fixed xorshift sequence), so a failure replays exactly.

use super::csv::CsvSource;
use super::mf4::{Compression, Mf4Options, Mf4Sink, Mf4Source};
use super::{LogError, RowSink, RowSource};
use std::io::Cursor;
use std::path::Path;

const COLUMNS: [&str; 7] = ["t", "ia", "ib", "theta", "omega_r", "vd", "vq"];
const ROWS: usize = 400;

/// A motor-like log with missing samples.
fn rows() -> Vec<[f64; 7]> {
    (0..ROWS)
        .map(|i| {
            let t = i as f64 * 5e-5;
            let th = (t * 2000.0) % std::f64::consts::TAU;
            let gap = |k: usize| if i % k == 0 { f64::NAN } else { 1.0 };
            [
                t,
                40.0 * th.sin() * gap(13),
                40.0 * (th - 2.1).sin(),
                th * gap(29),
                300.0 + t,
                12.0 * th.cos(),
                80.0 + t * gap(7),
            ]
        })
        .collect()
}

/// xorshift64: a fixed stream of variants.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// A reader over bytes held in memory, or why it refused them.
type Opened<'a> = Result<Box<dyn RowSource + 'a>, LogError>;

/// A log format under test: a name and a reader of bytes held in memory.
struct Format {
    name: &'static str,
    open: fn(&[u8]) -> Opened<'_>,
}

fn open_csv(b: &[u8]) -> Opened<'_> {
    Ok(Box::new(CsvSource::from_reader(
        b,
        Path::new("bad.csv"),
        Some(b.len() as u64),
    )?))
}

fn open_mf4(b: &[u8]) -> Opened<'_> {
    Ok(Box::new(Mf4Source::from_reader(
        Cursor::new(b),
        Path::new("bad.mf4"),
    )?))
}

#[cfg(feature = "parquet")]
fn open_parquet(b: &[u8]) -> Opened<'_> {
    Ok(Box::new(super::parquet::ParquetSource::from_bytes(
        b.to_vec(),
        Path::new("bad.parquet"),
    )?))
}

/// Valid logs of each format, each with its reader.
fn seeds() -> Vec<(Format, Vec<u8>)> {
    let data = rows();
    let mut out = Vec::new();
    let dir = std::env::temp_dir().join(format!("wd-robust-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = |ext: &str| {
        let path = dir.join(format!("motor.{ext}"));
        let mut sink = super::create(&path, &COLUMNS).unwrap();
        for r in &data {
            sink.write_row(r).unwrap();
        }
        sink.finish().unwrap();
        std::fs::read(&path).unwrap()
    };
    out.push((
        Format {
            name: "csv",
            open: open_csv,
        },
        file("csv"),
    ));
    #[cfg(feature = "parquet")]
    out.push((
        Format {
            name: "parquet",
            open: open_parquet,
        },
        file("parquet"),
    ));
    std::fs::remove_dir_all(&dir).ok();
    for compression in [
        Compression::None,
        Compression::Deflate,
        Compression::TransposedDeflate,
    ] {
        let opts = Mf4Options {
            compression,
            block_bytes: 4096,
        };
        let mut sink =
            Mf4Sink::new(Cursor::new(Vec::new()), Path::new("m.mf4"), &COLUMNS, opts).unwrap();
        for r in &data {
            sink.write_row(r).unwrap();
        }
        out.push((
            Format {
                name: "mf4",
                open: open_mf4,
            },
            sink.finish_into().unwrap().into_inner(),
        ));
    }
    out
}

fn open_mf4_groups(b: &[u8]) -> Opened<'_> {
    Ok(Box::new(Mf4Source::from_reader_channels(
        Cursor::new(b),
        Path::new("bad.mf4"),
        "t",
        &["ax", "vx_gps", "gear", "temp"],
    )?))
}

/// Multi-group MDF4 files of asammdf (three channel groups at 1 kHz, 10 Hz and 100 Hz, masters
/// named `time`, versions 4.00, 4.10 transposed-deflate and 4.20 deflate), read across groups.
fn group_seeds() -> Vec<(Format, Vec<u8>)> {
    [
        &include_bytes!("../tests/fixtures/asammdf_groups_v400.mf4")[..],
        &include_bytes!("../tests/fixtures/asammdf_groups_v410_c2.mf4")[..],
        &include_bytes!("../tests/fixtures/asammdf_groups_v420_c1.mf4")[..],
    ]
    .into_iter()
    .map(|b| {
        (
            Format {
                name: "mf4",
                open: open_mf4_groups,
            },
            b.to_vec(),
        )
    })
    .collect()
}

/// Every seed, the multi-group files included.
fn damage_seeds() -> Vec<(Format, Vec<u8>)> {
    seeds().into_iter().chain(group_seeds()).collect()
}

/// What reading a variant gave.
#[derive(Debug, PartialEq)]
enum Outcome {
    /// Read to the end: rows, and rows with a missing sample.
    Read(usize, usize),
    /// Refused after this many rows.
    Refused(usize),
}

/// Reads `bytes` to the end, checking every row; panics (fails the test) on a broken contract.
fn drain(format: &Format, bytes: &[u8], what: &str) -> Outcome {
    let mut src = match (format.open)(bytes) {
        Ok(s) => s,
        Err(e) => {
            check_error(&e, format, what);
            return Outcome::Refused(0);
        }
    };
    let width = src.columns().len();
    assert!(width > 0, "{what}: a log without channels was accepted");
    // One slot past the row: a reader must leave it alone.
    let mut row = vec![0.0; width + 1];
    let sentinel = 12345.678;
    let (mut n, mut flagged) = (0, 0);
    loop {
        row[width] = sentinel;
        match src.next_row(&mut row[..width]) {
            Ok(true) => {
                n += 1;
                // Deflate expands at most ~1032:1: more rows than that is a reader that loops.
                assert!(
                    n <= 1100 * bytes.len(),
                    "{what}: {n} rows out of {} bytes",
                    bytes.len()
                );
                assert_eq!(row[width], sentinel, "{what}: wrote past the row");
                for (k, v) in row[..width].iter().enumerate() {
                    assert!(
                        v.is_finite() || v.is_nan(),
                        "{what}: row {n}, column {k}: {v} is neither a number nor missing"
                    );
                }
                flagged += usize::from(row[..width].iter().any(|v| v.is_nan()));
            }
            Ok(false) => {
                // The end stays the end.
                assert!(
                    !matches!(src.next_row(&mut row[..width]), Ok(true)),
                    "{what}: a row after the end"
                );
                return Outcome::Read(n, flagged);
            }
            Err(e) => {
                check_error(&e, format, what);
                return Outcome::Refused(n);
            }
        }
    }
}

/// A refusal names the file and says why.
fn check_error(e: &LogError, format: &Format, what: &str) {
    let text = e.to_string();
    assert!(
        text.starts_with(&format!("bad.{}: ", format.name)),
        "{what}: error does not name the file: {text}"
    );
    assert!(
        text.len() > format.name.len() + 8,
        "{what}: error without a reason: {text}"
    );
}

#[test]
fn the_valid_seeds_read_back_whole_with_their_missing_samples() {
    let want_flagged = rows()
        .iter()
        .filter(|r| r.iter().any(|v| v.is_nan()))
        .count();
    for (format, bytes) in seeds() {
        assert_eq!(
            drain(&format, &bytes, format.name),
            Outcome::Read(ROWS, want_flagged),
            "{}",
            format.name
        );
    }
    // 200 rows at 1 kHz; a channel is missing in every row before the first GPS sample and
    // where `ax` is invalid.
    for (format, bytes) in group_seeds() {
        assert!(
            matches!(drain(&format, &bytes, "mf4 groups"), Outcome::Read(200, n) if n > 20),
            "multi-group seed"
        );
    }
}

#[test]
fn truncated_logs_are_refused_or_read_as_a_prefix() {
    for (format, bytes) in damage_seeds() {
        let len = bytes.len();
        // Every 1/64th of the file, and each of the last 16 bytes (the footer of Parquet, the
        // last record of CSV and MDF4).
        let cuts = (0..64)
            .map(|k| k * len / 64)
            .chain(len.saturating_sub(16)..len);
        let mut refused = 0;
        for cut in cuts {
            let what = format!("{} cut at {cut} of {len}", format.name);
            match drain(&format, &bytes[..cut], &what) {
                // Only a CSV log cut in its last line end (or last number) reads whole.
                Outcome::Read(n, _) => {
                    assert!(n < ROWS || format.name == "csv", "{what}: {n} rows")
                }
                Outcome::Refused(_) => refused += 1,
            }
        }
        // MDF4 and Parquet know their length and refuse every cut; a CSV log cut at a line end
        // is a shorter log, cut inside a row it is a short row (refused) or a shorter number.
        if format.name != "csv" {
            assert_eq!(refused, 64 + 16, "{}", format.name);
        } else {
            assert!(refused > 10, "csv: {refused} cuts refused");
        }
    }
}

#[test]
fn bit_flipped_logs_are_refused_or_read_with_numbers_or_missing_samples() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for (format, bytes) in damage_seeds() {
        let (mut refused, mut read) = (0, 0);
        for k in 0..150 {
            let mut b = bytes.clone();
            for _ in 0..=rng.below(4) {
                let i = rng.below(b.len());
                b[i] ^= 1 << rng.below(8);
            }
            let what = format!("{} flip variant {k}", format.name);
            match drain(&format, &b, &what) {
                Outcome::Read(..) => read += 1,
                Outcome::Refused(_) => refused += 1,
            }
        }
        // In CSV most bytes are digits: flips there are read. (In Snappy pages, deflate
        // streams and MDF4 blocks many flips break the structure instead.)
        if format.name == "csv" {
            assert!(
                read > 0 && refused > 0,
                "csv: {read} read, {refused} refused"
            );
        }
    }
}

#[test]
fn garbage_is_refused_or_read_without_breaking_the_contract() {
    let mut rng = Rng(7);
    for (format, bytes) in damage_seeds() {
        let mut refused = 0;
        for k in 0..40 {
            let len = [0, 1, 7, 8, 64, 300, 4096][k % 7];
            let mut b: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
            // Half of them start like a valid file: the format's magic, then garbage.
            if k % 2 == 1 {
                let keep = bytes.len().min(64 + rng.below(256));
                b.splice(0..0, bytes[..keep].iter().copied());
            }
            let what = format!("{} garbage {k} ({} bytes)", format.name, b.len());
            if let Outcome::Refused(_) = drain(&format, &b, &what) {
                refused += 1;
            }
        }
        // Binary formats refuse nearly all garbage; random bytes can still be one CSV column.
        let min = if format.name == "csv" { 5 } else { 35 };
        assert!(
            refused >= min,
            "{}: only {refused} of 40 refused",
            format.name
        );
    }
}

#[test]
fn infinities_read_as_missing_samples() {
    let csv = b"t,a,b\n0,inf,1\n0.001,-Infinity,2\n0.002,1e400,3\n";
    let f = Format {
        name: "csv",
        open: open_csv,
    };
    assert_eq!(drain(&f, csv, "csv infinities"), Outcome::Read(3, 3));
}
