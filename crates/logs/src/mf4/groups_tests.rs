//! Multi-group MDF4 files as loggers and asammdf write them (issue 18): the fixtures are three
//! channel groups of asammdf 8.8.28 (`scripts/logs_interop.py --write-fixtures`): `IMU` at
//! 1 kHz (`ax` float64 with invalidation bits, `yaw_raw` int16 with a linear conversion),
//! `GPS` at 10 Hz from 20.5 ms (`vx_gps` float32, `fix_text` a VLSD string) and `State` at
//! 100 Hz from 3 ms (`gear` uint8 with a value-to-text table, `temp` int16 with a rational
//! conversion), every master named `time`, in MDF 4.00, 4.10 (transposed deflate) and 4.20
//! (deflate).

use super::Mf4Source;
use crate::{LogError, RowSource};
use std::io::Cursor;
use std::path::Path;

const FIXTURES: [(&str, &[u8]); 3] = [
    (
        "4.00",
        include_bytes!("../../tests/fixtures/asammdf_groups_v400.mf4"),
    ),
    (
        "4.10",
        include_bytes!("../../tests/fixtures/asammdf_groups_v410_c2.mf4"),
    ),
    (
        "4.20",
        include_bytes!("../../tests/fixtures/asammdf_groups_v420_c1.mf4"),
    ),
];

fn open<'a>(bytes: &'a [u8], channels: &[&str]) -> Result<Mf4Source<Cursor<&'a [u8]>>, LogError> {
    Mf4Source::from_reader_channels(Cursor::new(bytes), Path::new("g.mf4"), "t", channels)
}

fn read_all(src: &mut dyn RowSource) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    let mut row = vec![0.0; src.columns().len()];
    while src.next_row(&mut row).unwrap() {
        out.push(row.clone());
    }
    out
}

/// What the fixtures hold at row `k` (time `k` ms): ax, yaw, vx_gps, gear, temp.
fn expected(k: usize) -> [f64; 5] {
    let t = k as f64 * 1e-3;
    let ax = if k % 17 == 5 {
        f64::NAN
    } else {
        k as f64 * 0.01 - 1.0
    };
    let yaw = (3 * k as i64 - 300) as f64 * 0.001;
    // The latest sample at or before `t` of a group sampled at `i * dt + t0` (as numpy
    // computed the times).
    let latest = |n: usize, dt: f64, t0: f64| (0..n).rev().find(|&i| i as f64 * dt + t0 <= t);
    let gps = match latest(2, 0.1, 0.0205) {
        None => f64::NAN,
        Some(0) => 12.5,
        Some(_) => 12.75,
    };
    let (gear, temp) = match latest(20, 0.01, 0.003) {
        None => (f64::NAN, f64::NAN),
        Some(j) => ((j % 4) as f64, (10 * j) as f64 / 4.0),
    };
    [ax, yaw, gps, gear, temp]
}

#[test]
fn channels_of_three_groups_merge_on_the_fastest_groups_clock_in_mdf_4_00_4_10_and_4_20() {
    for (version, bytes) in FIXTURES {
        let mut src = open(bytes, &["ax", "yaw_raw", "vx_gps", "gear", "temp"]).unwrap();
        // The masters are named `time`: found by their type, given back as `t`.
        assert_eq!(
            src.columns(),
            ["t", "ax", "yaw_raw", "vx_gps", "gear", "temp"]
        );
        assert_eq!(src.rows_hint(), Some(200));
        let rows = read_all(&mut src);
        assert_eq!(rows.len(), 200, "{version}");
        for (k, row) in rows.iter().enumerate() {
            assert!(
                (row[0] - k as f64 * 1e-3).abs() < 1e-12,
                "{version} row {k}"
            );
            for (c, (got, want)) in row[1..].iter().zip(expected(k)).enumerate() {
                assert!(
                    (got.is_nan() && want.is_nan()) || (got - want).abs() < 1e-9,
                    "{version} row {k} column {}: {got} != {want}",
                    src.columns()[c + 1]
                );
            }
        }
        // Held: vx_gps in 179 rows from 21 ms, fresh in 2; gear and temp in 197 rows from
        // 3 ms, fresh in 20.
        let a = src.alignment().unwrap();
        assert_eq!(a.clock, "channel group 1 (\"IMU\")", "{version}");
        assert_eq!(
            a.held,
            [
                ("vx_gps".to_string(), 177),
                ("gear".to_string(), 177),
                ("temp".to_string(), 177)
            ],
            "{version}"
        );
        assert_eq!(a.gap_rows, 0);
    }
}

#[test]
fn channels_of_one_group_read_as_that_group_and_a_slow_group_alone_on_its_own_clock() {
    let (_, bytes) = FIXTURES[1];
    let mut src = open(bytes, &["yaw_raw"]).unwrap();
    assert!(src.alignment().is_none());
    assert_eq!(read_all(&mut src).len(), 200);
    let mut src = open(bytes, &["gear", "temp"]).unwrap();
    let rows = read_all(&mut src);
    assert_eq!(rows.len(), 20);
    assert!((rows[1][0] - 0.013).abs() < 1e-12);
    assert_eq!(&rows[5][1..], &[1.0, 12.5]);
}

#[test]
fn every_channel_of_a_multi_group_file_reads_with_the_vlsd_string_skipped() {
    for (version, bytes) in FIXTURES {
        let mut src = Mf4Source::from_reader(Cursor::new(bytes), Path::new("g.mf4")).unwrap();
        assert_eq!(
            src.columns(),
            ["time", "ax", "yaw_raw", "vx_gps", "gear", "temp"],
            "{version}"
        );
        let skipped: Vec<&str> = src.skipped().iter().map(|s| s.0.as_str()).collect();
        assert_eq!(skipped, ["fix_text"], "{version}");
        assert!(src.skipped()[0].1.contains("VLSD"), "{:?}", src.skipped());
        assert_eq!(read_all(&mut src).len(), 200);
    }
}

#[test]
fn a_missing_an_undecodable_and_a_string_channel_are_named_errors() {
    let (_, bytes) = FIXTURES[1];
    let e = open(bytes, &["ax", "ay"]).err().unwrap();
    assert!(
        matches!(&e, LogError::MissingChannel { channel, present, .. }
            if channel == "ay" && present.contains("vx_gps") && !present.contains("time")),
        "{e}"
    );
    let e = open(bytes, &["fix_text"]).err().unwrap();
    assert!(
        matches!(&e, LogError::Channel { channel, reason, .. }
            if channel == "fix_text" && reason.contains("GPS") && reason.contains("VLSD")),
        "{e}"
    );
    assert!(
        e.to_string().starts_with("g.mf4: channel `fix_text`: "),
        "{e}"
    );
}

#[test]
fn a_damaged_multi_group_file_is_malformed_naming_the_group() {
    let (_, bytes) = FIXTURES[0];
    // Shorten the GPS group's data: its second record is cut.
    let mut b = bytes.to_vec();
    // The GPS group's channel group block announces 2 records: make it 3.
    let cgs: Vec<usize> = b
        .windows(4)
        .enumerate()
        .filter(|(_, w)| *w == b"##CG")
        .map(|(i, _)| i)
        .collect();
    assert_eq!(cgs.len(), 3);
    let at = cgs[1];
    let links = u64::from_le_bytes(b[at + 16..at + 24].try_into().unwrap()) as usize;
    let count_at = at + 24 + 8 * links + 8;
    assert_eq!(
        u64::from_le_bytes(b[count_at..count_at + 8].try_into().unwrap()),
        2
    );
    b[count_at] = 3;
    let mut src = open(&b, &["ax", "vx_gps"]).unwrap();
    let mut row = [0.0; 3];
    let e = loop {
        match src.next_row(&mut row) {
            Ok(true) => {}
            Ok(false) => panic!("read a damaged file to its end"),
            Err(e) => break e,
        }
    };
    let text = e.to_string();
    assert!(matches!(e, LogError::Malformed { .. }), "{text}");
    assert!(
        text.starts_with("g.mf4: channel group 2 (\"GPS\"): data ends after 2 of the 3 records"),
        "{text}"
    );
}
