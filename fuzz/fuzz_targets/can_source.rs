//! Fuzz target: the rows of a CAN log (any bytes, read as BLF) decoded with a fixed DBC
//! (`crates/logs/src/can/robustness_seed.dbc`: Intel, Motorola, multiplexed, float signals),
//! and any bytes parsed as a DBC: rows of numbers or `NaN` to the end, or a `LogError`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::io::Cursor;
use std::path::Path;
use std::sync::OnceLock;
use wheeldiag_logs::RowSource;
use wheeldiag_logs::can::blf::BlfReader;
use wheeldiag_logs::can::dbc::Database;
use wheeldiag_logs::can::frame::FrameReader;
use wheeldiag_logs::can::{CanOptions, CanSource};
use wheeldiag_logs::LogError;

const DBC: &str = include_str!("../../crates/logs/src/can/robustness_seed.dbc");

fuzz_target!(|data: &[u8]| {
    let _ = Database::parse(data, Path::new("fuzz.dbc"));
    // The fixed DBC parsed once: its parse is most of an execution's cost, and it is
    // fuzzed by the line above.
    static SEED: OnceLock<Option<Database>> = OnceLock::new();
    let Some(db) = SEED
        .get_or_init(|| Database::parse(DBC.as_bytes(), Path::new("seed.dbc")).ok())
        .clone()
    else {
        return;
    };
    let bytes = data.to_vec();
    let open = move |p: &Path| -> Result<Box<dyn FrameReader>, LogError> {
        Ok(Box::new(BlfReader::from_reader(Cursor::new(bytes.clone()), p)?))
    };
    let Ok(mut src) = CanSource::with_database(
        Path::new("fuzz.blf"),
        Path::new("seed.dbc"),
        db,
        open,
        &CanOptions::default(),
        "t",
        &["LongAccel", "YawRate", "Front", "Rear", "Vx"],
    ) else {
        return;
    };
    let mut row = vec![0.0; src.columns().len()];
    let mut rows = 0u64;
    while let Ok(true) = src.next_row(&mut row) {
        rows += 1;
        assert!(rows <= 1_001_100 * data.len().max(1) as u64);
        assert!(row.iter().all(|v| v.is_finite() || v.is_nan()));
    }
});
