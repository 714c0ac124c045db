//! Fuzz target: any bytes given to the MDF4 reader are read to the end or refused with a
//! `LogError`, never a panic, an endless loop or an allocation beyond the input's size class.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::io::Cursor;
use std::path::Path;
use wheeldiag_logs::RowSource;
use wheeldiag_logs::mf4::Mf4Source;

fuzz_target!(|data: &[u8]| {
    let Ok(mut src) = Mf4Source::from_reader(Cursor::new(data), Path::new("fuzz.mf4")) else {
        return;
    };
    let mut row = vec![0.0; src.columns().len()];
    let mut rows = 0usize;
    while let Ok(true) = src.next_row(&mut row) {
        rows += 1;
        // Every record takes at least one byte of (possibly compressed) input... up to deflate's
        // expansion ratio.
        assert!(
            rows <= 1100 * data.len().max(1),
            "{rows} rows from {} bytes",
            data.len()
        );
    }
});
