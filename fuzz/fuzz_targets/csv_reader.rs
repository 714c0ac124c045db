//! Fuzz target: any bytes given to the CSV reader are read to the end or refused with a
//! `LogError`, never a panic; a value the reader hands out is a parsed number or `NaN`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use wheeldiag_logs::RowSource;
use wheeldiag_logs::csv::CsvSource;

fuzz_target!(|data: &[u8]| {
    let size = Some(data.len() as u64);
    let Ok(mut src) = CsvSource::from_reader(data, Path::new("fuzz.csv"), size) else {
        return;
    };
    assert!(!src.columns().is_empty());
    let mut row = vec![0.0; src.columns().len()];
    let mut rows = 0usize;
    while let Ok(true) = src.next_row(&mut row) {
        rows += 1;
        // Every row ends with a line terminator or the end of the input.
        assert!(rows <= data.len(), "{rows} rows from {} bytes", data.len());
    }
});
