//! Fuzz target: any bytes given to the Parquet reader are read to the end or refused with a
//! `LogError`, never a panic. libfuzzer-sys aborts on a panic before unwinding, so a decoder
//! panic that `ParquetSource` would catch and report as a malformed file still shows up here.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use wheeldiag_logs::RowSource;
use wheeldiag_logs::parquet::ParquetSource;

fuzz_target!(|data: &[u8]| {
    let Ok(mut src) = ParquetSource::from_bytes(data.to_vec(), Path::new("fuzz.parquet")) else {
        return;
    };
    let mut row = vec![0.0; src.columns().len()];
    while let Ok(true) = src.next_row(&mut row) {}
});
