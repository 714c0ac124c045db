//! Log speed (BENCHMARKS.md): writing and reading motor logs (`t` + 6 channels, as
//! `spec/channels.md`) through `log::create` / `log::open`, in rows per second. An hour of a
//! vehicle with four 20 kHz drives is 288 M motor rows: replaying it 100x faster than real
//! time leaves the reader well under 30 ns a row.
//!
//! Each format is one entry of [`FORMATS`]; add a format by adding its extension there.

use std::path::PathBuf;
use wheeldiag_logs::{self as log, RowSink, RowSource};

fn main() {
    divan::main();
}

/// Rows per case: 1 s of one 20 kHz drive x 10.
const ROWS: usize = 200_000;
const COLUMNS: [&str; 7] = ["t", "ia", "ib", "theta", "omega_r", "vd", "vq"];
/// Formats benchmarked, by extension.
#[cfg(feature = "parquet")]
const FORMATS: &[&str] = &["csv", "mf4", "parquet"];
#[cfg(not(feature = "parquet"))]
const FORMATS: &[&str] = &["csv", "mf4"];

fn scratch(ext: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wd-bench-logs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(format!("motor.{ext}"))
}

/// A motor-like row: smooth signals with full-precision mantissas.
fn row(i: usize) -> [f64; 7] {
    let t = i as f64 * 5e-5;
    let th = (t * 2000.0) % std::f64::consts::TAU;
    [
        t,
        40.0 * th.sin(),
        40.0 * (th - 2.1).sin(),
        th,
        300.0 + t,
        12.0 * th.cos(),
        80.0 + t,
    ]
}

fn write(path: &std::path::Path) {
    let mut sink: Box<dyn RowSink> = log::create(path, &COLUMNS).unwrap();
    for i in 0..ROWS {
        sink.write_row(&row(i)).unwrap();
    }
    sink.finish().unwrap();
}

#[divan::bench(args = FORMATS, sample_count = 5)]
fn write_rows(bencher: divan::Bencher, ext: &str) {
    let path = scratch(ext);
    bencher
        .counter(divan::counter::ItemsCount::new(ROWS))
        .bench(|| write(&path));
    std::fs::remove_file(&path).ok();
}

#[divan::bench(args = FORMATS, sample_count = 5)]
fn read_rows(bencher: divan::Bencher, ext: &str) {
    let path = scratch(ext);
    write(&path);
    bencher
        .counter(divan::counter::ItemsCount::new(ROWS))
        .bench(|| {
            let mut src: Box<dyn RowSource> = log::open(&path).unwrap();
            let mut buf = [0.0; 7];
            let mut sum = 0.0;
            while src.next_row(&mut buf).unwrap() {
                sum += buf[1];
            }
            sum
        });
    std::fs::remove_file(&path).ok();
}
