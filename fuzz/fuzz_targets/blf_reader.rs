//! Fuzz target: any bytes given to the BLF reader give frames of at most 64 bytes to the end,
//! or a `LogError`; never a panic or an endless loop.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::io::Cursor;
use std::path::Path;
use wheeldiag_logs::can::blf::BlfReader;
use wheeldiag_logs::can::frame::{Frame, FrameReader};

fuzz_target!(|data: &[u8]| {
    let Ok(mut r) = BlfReader::from_reader(Cursor::new(data), Path::new("fuzz.blf")) else {
        return;
    };
    let mut f = Frame::empty();
    let mut n = 0usize;
    while let Ok(true) = r.next_frame(&mut f) {
        n += 1;
        assert!(f.len <= 64);
        assert!(n <= 1100 * data.len().max(1), "{n} frames from {} bytes", data.len());
    }
});
