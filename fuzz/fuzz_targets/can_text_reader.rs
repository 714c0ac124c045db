//! Fuzz target: any text given to the ASC or candump reader (the first byte chooses) gives
//! frames of at most 64 bytes to the end, or a `LogError`; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use wheeldiag_logs::can::frame::{Frame, FrameReader};
use wheeldiag_logs::can::text::{Dialect, TextReader};

fuzz_target!(|data: &[u8]| {
    let Some((&first, text)) = data.split_first() else {
        return;
    };
    let dialect = if first % 2 == 0 {
        Dialect::Asc
    } else {
        Dialect::Candump
    };
    let mut r = TextReader::from_reader(text, Path::new("fuzz.asc"), dialect);
    let mut f = Frame::empty();
    let mut n = 0usize;
    while let Ok(true) = r.next_frame(&mut f) {
        n += 1;
        assert!(f.len <= 64);
        assert!(n <= text.len(), "{n} frames from {} bytes", text.len());
    }
});
