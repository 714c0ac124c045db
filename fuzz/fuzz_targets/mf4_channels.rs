//! Fuzz target: multi-group MDF4 (issue 18): any bytes given to the reader of channels across
//! channel groups (merged by time onto the fastest group's clock) are read to the end or
//! refused with a `LogError`, never a panic or an endless loop.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::io::Cursor;
use std::path::Path;
use wheeldiag_logs::RowSource;
use wheeldiag_logs::mf4::Mf4Source;

fuzz_target!(|data: &[u8]| {
    let Ok(mut src) = Mf4Source::from_reader_channels(
        Cursor::new(data),
        Path::new("fuzz.mf4"),
        "t",
        &["ax", "vx_gps", "gear"],
    ) else {
        return;
    };
    let mut row = vec![0.0; src.columns().len()];
    let mut rows = 0u64;
    while let Ok(true) = src.next_row(&mut row) {
        rows += 1;
        // A record's time may open a gap of at most 10^6 inserted rows; records take at least
        // one byte of (possibly compressed) input.
        assert!(
            rows <= 1_001_100 * data.len().max(1) as u64,
            "{rows} rows from {} bytes",
            data.len()
        );
        assert!(row.iter().all(|v| v.is_finite() || v.is_nan()));
    }
});
