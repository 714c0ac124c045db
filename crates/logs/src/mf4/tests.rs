//! Round trips, files written by asammdf (tests/fixtures, made by scripts/mdf4_interop.py
//! `--write-fixtures`), corrupt files, and random mutations of valid files.

use super::*;
use crate::{LogError, RowSink, RowSource};
use rand::{Rng, RngExt, SeedableRng};
use std::io::Cursor;
use std::path::Path;

const COLUMNS: [&str; 4] = ["t", "a", "b", "c"];

/// Rows with awkward values: full mantissas, subnormals, signed zero, missing samples.
fn rows(n: usize) -> Vec<[f64; 4]> {
    (0..n)
        .map(|i| {
            let x = i as f64;
            [
                x * 1e-3,
                (x * 0.7).sin() * 1e3,
                if i % 5 == 2 {
                    f64::NAN
                } else {
                    1.0 / (x + 3.0)
                },
                match i % 7 {
                    0 => -0.0,
                    1 => 5e-324,
                    3 => f64::INFINITY,
                    _ => -x * 1e300,
                },
            ]
        })
        .collect()
}

fn write_mem(rows: &[[f64; 4]], opts: Mf4Options, split: Option<usize>) -> Vec<u8> {
    let mut sink = Mf4Sink::new(
        Cursor::new(Vec::new()),
        Path::new("mem.mf4"),
        &COLUMNS,
        opts,
    )
    .unwrap();
    if let Some(b) = split {
        sink = sink.split_every(b);
    }
    for r in rows {
        sink.write_row(r).unwrap();
    }
    sink.finish_into().unwrap().into_inner()
}

fn read_mem(bytes: &[u8]) -> Result<(Vec<String>, Vec<Vec<f64>>), LogError> {
    let mut src = Mf4Source::from_reader(Cursor::new(bytes), Path::new("mem.mf4"))?;
    let cols = src.columns().to_vec();
    let mut out = Vec::new();
    let mut row = vec![0.0; cols.len()];
    while src.next_row(&mut row)? {
        out.push(row.clone());
    }
    Ok((cols, out))
}

/// Bit-exact, with every non-finite value of a non-master column read back as NaN (missing).
fn assert_same(got: &[Vec<f64>], want: &[[f64; 4]]) {
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        for (k, (a, b)) in g.iter().zip(w).enumerate() {
            let ok = if !b.is_finite() && k > 0 {
                a.is_nan()
            } else {
                a.to_bits() == b.to_bits()
            };
            assert!(ok, "row {i} column {k}: {a:?} != {b:?}");
        }
    }
}

const ALL: [Compression; 3] = [
    Compression::None,
    Compression::Deflate,
    Compression::TransposedDeflate,
];

#[test]
fn rows_round_trip_bit_for_bit_in_every_storage_and_block_split() {
    let want = rows(1000);
    for compression in ALL {
        let opts = Mf4Options {
            compression,
            block_bytes: 4096,
        };
        // One block, record-aligned blocks in a ##DL (##HL when zipped), and blocks that split
        // records (33 bytes per record: 4 f64 and one invalidation byte).
        for (split, blocks) in [(None, 1), (Some(4096 / 33 * 33), 9), (Some(1000), 33)] {
            let opts = Mf4Options {
                block_bytes: if split.is_none() {
                    1 << 20
                } else {
                    opts.block_bytes
                },
                ..opts
            };
            let bytes = write_mem(&want, opts, split);
            let (cols, got) = read_mem(&bytes).unwrap();
            assert_eq!(cols, COLUMNS);
            assert_same(&got, &want);
            let id = if compression == Compression::None {
                b"##DT"
            } else {
                b"##DZ"
            };
            let n = bytes.windows(4).filter(|w| w == id).count();
            assert_eq!(n, blocks, "{compression:?} {split:?}");
        }
    }
    // No rows at all.
    let (cols, got) = read_mem(&write_mem(&[], Mf4Options::default(), None)).unwrap();
    assert_eq!((cols.len(), got.len()), (4, 0));
}

#[test]
fn files_go_through_log_create_and_log_open() {
    let dir = std::env::temp_dir().join(format!("wd-mf4-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("motor_fl.mf4");
    let want = rows(300);
    let mut sink = crate::create(&path, &COLUMNS).unwrap();
    for r in &want {
        sink.write_row(r).unwrap();
    }
    sink.finish().unwrap();
    let mut src = crate::open(&path).unwrap();
    assert_eq!(src.rows_hint(), Some(300));
    let mut got = Vec::new();
    let mut row = [0.0; 4];
    while src.next_row(&mut row).unwrap() {
        got.push(row.to_vec());
    }
    assert_same(&got, &want);
    // Same rows, same bytes.
    let again = dir.join("again.mf4");
    let mut sink = crate::create(&again, &COLUMNS).unwrap();
    for r in &want {
        sink.write_row(r).unwrap();
    }
    sink.finish().unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        std::fs::read(&again).unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The values scripts/mdf4_interop.py (`types_columns`) wrote into the fixtures.
fn asammdf_expected(i: usize) -> [f64; 8] {
    let x = i as f64;
    let k = i as i64;
    [
        x * 0.01,
        if i % 10 == 3 {
            f64::NAN
        } else {
            x * 0.25 - 3.0
        },
        f64::from(i as f32 * 0.1f32),
        0.5 * (x * 7.0 - 100.0) + 1.0,
        (i % 256) as f64,
        ((k - 32) * 1_000_000_007) as f64,
        (k * k * 1000) as f64,
        if i % 7 == 0 { f64::NAN } else { x * 1.5 },
    ]
}

#[test]
fn files_written_by_asammdf_read_with_its_values_uncompressed_deflate_and_transposed() {
    let fixtures: [(&str, &[u8]); 3] = [
        (
            "c0",
            include_bytes!("../../tests/fixtures/asammdf_types_c0.mf4"),
        ),
        (
            "c1",
            include_bytes!("../../tests/fixtures/asammdf_types_c1.mf4"),
        ),
        (
            "c2",
            include_bytes!("../../tests/fixtures/asammdf_types_c2.mf4"),
        ),
    ];
    for (name, bytes) in fixtures {
        // Several data blocks in a ##DL; zipped ones under a ##HL; c2 transposed.
        let dl = bytes.windows(4).filter(|w| w == b"##DL").count();
        assert_eq!(dl, 1, "{name}");
        let dz = bytes.windows(4).filter(|w| w == b"##DZ").count();
        assert_eq!(dz > 1, name != "c0", "{name}");
        let (cols, got) = read_mem(bytes).unwrap();
        assert_eq!(
            cols,
            ["t", "f64", "f32", "i16_lin", "u8", "i64", "u32", "nan"],
            "{name}"
        );
        assert_eq!(got.len(), 64, "{name}");
        for (i, row) in got.iter().enumerate() {
            for (k, (a, b)) in row.iter().zip(asammdf_expected(i)).enumerate() {
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "{name} row {i} column {}: {a:?} != {b:?}",
                    cols[k]
                );
            }
        }
    }
}

fn malformed(bytes: &[u8]) -> String {
    match read_mem(bytes) {
        Err(e @ LogError::Malformed { .. }) => e.to_string(),
        Err(e) => panic!("not Malformed: {e}"),
        Ok(_) => panic!("read a corrupt file"),
    }
}

/// Offset of the first occurrence of `id`.
fn find(bytes: &[u8], id: &[u8]) -> usize {
    bytes.windows(id.len()).position(|w| w == id).unwrap()
}

#[test]
fn corrupt_files_are_malformed_naming_the_file_and_the_fault() {
    let good = write_mem(&rows(500), Mf4Options::default(), None);
    // Not MDF; shorter than the identification block.
    assert!(malformed(b"MDF     4.10").contains("too short"));
    let mut e = good.clone();
    e[0] = b'X';
    assert!(malformed(&e).contains("not an MDF file"));
    // A bad block id.
    let mut e = good.clone();
    let cg = find(&e, b"##CG");
    e[cg + 2] = b'X';
    let m = malformed(&e);
    assert!(
        m.starts_with("mem.mf4: ") && m.contains("expected a ##CG block"),
        "{m}"
    );
    // A link outside the file: the data group's data link.
    let mut e = good.clone();
    let dg = find(&e, b"##DG");
    e[dg + 40..dg + 48].copy_from_slice(&(1u64 << 40).to_le_bytes());
    assert!(
        malformed(&e).contains("outside the file"),
        "{}",
        malformed(&e)
    );
    // A truncated data block (the file ends inside it).
    let e = &good[..good.len() - 100];
    assert!(
        malformed(e).contains("runs past the end of the file"),
        "{}",
        malformed(e)
    );
    // A data block shorter than the records announced.
    let mut e = good.clone();
    let cg = find(&e, b"##CG");
    e[cg + 80..cg + 88].copy_from_slice(&501u64.to_le_bytes());
    let m = malformed(&e);
    assert!(m.contains("data ends after 500 of the 501 records"), "{m}");
    // Wrong sizes: a record larger than the limit; a channel outside the record.
    let mut e = good.clone();
    e[cg + 96..cg + 100].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(malformed(&e).contains("exceed this reader's limit"));
    let mut e = good.clone();
    let cn = find(&e, b"##CN");
    e[cn + 92..cn + 96].copy_from_slice(&40u32.to_le_bytes());
    assert!(
        malformed(&e).contains("lie outside the record"),
        "{}",
        malformed(&e)
    );
    // A loop in the channel list.
    let mut e = good.clone();
    e[cn + 24..cn + 32].copy_from_slice(&(cn as u64).to_le_bytes());
    assert!(malformed(&e).contains("loops back"));

    // Deflate: a bad zlib stream, and a wrong inflated size.
    let opts = Mf4Options {
        compression: Compression::Deflate,
        ..Mf4Options::default()
    };
    let zipped = write_mem(&rows(500), opts, None);
    let dz = find(&zipped, b"##DZ");
    let mut e = zipped.clone();
    e[dz + 48] ^= 0xff;
    assert!(
        malformed(&e).contains("bad deflate data"),
        "{}",
        malformed(&e)
    );
    let mut e = zipped.clone();
    let org = u64::from_le_bytes(e[dz + 32..dz + 40].try_into().unwrap());
    e[dz + 32..dz + 40].copy_from_slice(&(org + 8).to_le_bytes());
    assert!(malformed(&e).contains("header says"), "{}", malformed(&e));
    let mut e = zipped.clone();
    e[dz + 32..dz + 40].copy_from_slice(&(1u64 << 50).to_le_bytes());
    assert!(
        malformed(&e).contains("cannot inflate to"),
        "{}",
        malformed(&e)
    );
    let opts = Mf4Options {
        compression: Compression::TransposedDeflate,
        ..Mf4Options::default()
    };
    let mut e = write_mem(&rows(500), opts, None);
    let dz = find(&e, b"##DZ");
    e[dz + 60] ^= 0x55;
    let m = malformed(&e);
    assert!(m.contains("deflate") || m.contains("header says"), "{m}");
}

/// Applies one random corruption: byte flips, a truncation, or a bad length/link/count field.
fn mutate(rng: &mut impl Rng, bytes: &mut Vec<u8>) {
    let kinds = if bytes.len() < 8 { 2 } else { 4 };
    match rng.random_range(0..kinds) {
        0 => {
            for _ in 0..rng.random_range(1..8) {
                let i = rng.random_range(0..bytes.len());
                bytes[i] ^= 1 << rng.random_range(0..8);
            }
        }
        1 => {
            let n = rng.random_range(0..bytes.len());
            bytes.truncate(n);
        }
        _ => {
            // An 8-byte aligned field (block lengths, link counts, links, sizes) set to an
            // extreme or nearby value.
            let i = rng.random_range(0..bytes.len() / 8) * 8;
            let old = u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap());
            let v = match rng.random_range(0..5) {
                0 => 0,
                1 => u64::MAX,
                2 => old.wrapping_add(rng.random_range(1..64)),
                3 => old.wrapping_sub(rng.random_range(1..64)),
                _ => rng.random::<u64>() >> rng.random_range(0..64),
            };
            bytes[i..i + 8].copy_from_slice(&v.to_le_bytes());
        }
    }
}

#[test]
fn thousands_of_random_mutations_never_panic_nor_hang() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(6);
    let data = rows(200);
    let mut seeds = Vec::new();
    for compression in ALL {
        let opts = Mf4Options {
            compression,
            block_bytes: 2048,
        };
        seeds.push(write_mem(&data, opts, None));
        seeds.push(write_mem(&data, opts, Some(1000)));
    }
    seeds.extend([
        include_bytes!("../../tests/fixtures/asammdf_types_c0.mf4").to_vec(),
        include_bytes!("../../tests/fixtures/asammdf_types_c1.mf4").to_vec(),
        include_bytes!("../../tests/fixtures/asammdf_types_c2.mf4").to_vec(),
    ]);
    let (mut ok, mut bad) = (0, 0);
    for n in 0..4000 {
        let mut bytes = seeds[n % seeds.len()].clone();
        for _ in 0..rng.random_range(1..4) {
            if !bytes.is_empty() {
                mutate(&mut rng, &mut bytes);
            }
        }
        // Every row read is bounded by the file's bytes: a reader that loops is a failure.
        match read_mem(&bytes) {
            Ok((_, rows)) => {
                assert!(
                    rows.len() <= bytes.len(),
                    "mutation {n}: {} rows",
                    rows.len()
                );
                ok += 1;
            }
            Err(LogError::Malformed { reason, .. }) => {
                assert!(!reason.is_empty());
                bad += 1;
            }
            Err(e) => panic!("mutation {n}: {e}"),
        }
    }
    // Most mutations are detected, some hit values only.
    assert!(bad > 1000 && ok > 100, "{ok} read, {bad} malformed");
}
