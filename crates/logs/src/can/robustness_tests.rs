//! Damaged CAN logs and DBC files never panic (issue 18): truncated, bit-flipped and garbage
//! variants of a valid BLF, ASC and candump log are read to their end or refused with a
//! [`LogError`] naming the file; every frame read has at most 64 bytes; a reader never loops
//! (more frames than its bytes can hold). The same for the rows of a CAN source, and for DBC
//! text. Deterministic (a fixed xorshift sequence).

use super::blf::{BlfReader, BlfWriter};
use super::dbc::Database;
use super::frame::{Frame, FrameReader};
use super::text::{Dialect, TextReader};
use crate::LogError;
use std::io::Cursor;
use std::path::Path;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const FRAMES: u32 = 3000;

fn blf() -> Vec<u8> {
    let mut w = BlfWriter::new(Vec::new()).unwrap();
    for k in 0..FRAMES {
        let data = k.to_le_bytes();
        w.frame(
            f64::from(k) * 1e-4,
            0x100 + k % 5,
            k % 7 == 0,
            1,
            &data[..(k % 5) as usize],
        )
        .unwrap();
    }
    w.finish().unwrap()
}

fn asc() -> Vec<u8> {
    let mut s = String::from(
        "date Wed Dec 16 10:00:00.000 2026\nbase hex  timestamps absolute\nBegin Triggerblock\n",
    );
    for k in 0..300 {
        s += &format!(
            "{:>11.6} 1  {:X}             Rx   d 4 {:02X} {:02X} 00 FF\n",
            f64::from(k) * 1e-3,
            0x100 + k % 3,
            k % 256,
            k / 256
        );
        if k % 50 == 0 {
            s += &format!(
                "{:>11.6} CANFD   1 Rx        1A3                                   1 0 9 12 00 01 02 03 04 05 06 07 08 09 0A 0B        0    0   3000 0 0 0 0 0\n",
                f64::from(k) * 1e-3
            );
        }
    }
    s += "End TriggerBlock\n";
    s.into_bytes()
}

fn candump() -> Vec<u8> {
    let mut s = String::new();
    for k in 0..300 {
        s += &format!(
            "(1700000000.{:06}) can0 {:03X}#{:02X}00FF\n",
            k * 1000,
            0x100 + k % 3,
            k % 256
        );
    }
    s.into_bytes()
}

#[derive(Clone, Copy)]
enum Kind {
    Blf,
    Asc,
    Candump,
}

fn reader(kind: Kind, b: &[u8]) -> Result<Box<dyn FrameReader + '_>, LogError> {
    Ok(match kind {
        Kind::Blf => Box::new(BlfReader::from_reader(
            Cursor::new(b),
            Path::new("bad.blf"),
        )?),
        Kind::Asc => Box::new(TextReader::from_reader(
            b,
            Path::new("bad.blf"),
            Dialect::Asc,
        )),
        Kind::Candump => Box::new(TextReader::from_reader(
            b,
            Path::new("bad.blf"),
            Dialect::Candump,
        )),
    })
}

/// Frames read, or `None` if refused (the error checked).
fn drain(kind: Kind, b: &[u8], what: &str) -> Option<usize> {
    let mut r = match reader(kind, b) {
        Ok(r) => r,
        Err(e) => {
            check(&e, what);
            return None;
        }
    };
    let mut f = Frame::empty();
    let mut n = 0;
    loop {
        match r.next_frame(&mut f) {
            Ok(true) => {
                n += 1;
                assert!(
                    f.len <= 64 && f.payload().len() == usize::from(f.len),
                    "{what}"
                );
                // A BLF frame object takes 48 bytes before deflate's ~1032:1; a text line 10.
                assert!(
                    n <= 1100 * b.len().max(1),
                    "{what}: {n} frames from {} bytes",
                    b.len()
                );
            }
            Ok(false) => return Some(n),
            Err(e) => {
                check(&e, what);
                return None;
            }
        }
    }
}

fn check(e: &LogError, what: &str) {
    let text = e.to_string();
    assert!(text.starts_with("bad.blf: "), "{what}: {text}");
    assert!(text.len() > 12, "{what}: {text}");
}

fn seeds() -> Vec<(Kind, Vec<u8>, usize)> {
    vec![
        (Kind::Blf, blf(), FRAMES as usize),
        (Kind::Asc, asc(), 306),
        (Kind::Candump, candump(), 300),
    ]
}

#[test]
fn valid_logs_read_whole() {
    for (kind, b, n) in seeds() {
        assert_eq!(drain(kind, &b, "seed"), Some(n));
    }
}

#[test]
fn truncated_flipped_and_garbage_logs_are_refused_or_read_never_a_panic() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    for (kind, b, _) in seeds() {
        let len = b.len();
        for k in 0..64 {
            drain(kind, &b[..k * len / 64], "cut");
        }
        for k in 0..200 {
            let mut v = b.clone();
            for _ in 0..=rng.below(6) {
                let i = rng.below(v.len());
                v[i] ^= 1 << rng.below(8);
            }
            drain(kind, &v, &format!("flip {k}"));
        }
        for k in 0..40 {
            let n = [0, 1, 7, 16, 144, 200, 5000][k % 7];
            let mut v: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
            if k % 2 == 1 {
                v.splice(0..0, b[..len.min(160)].iter().copied());
            }
            drain(kind, &v, &format!("garbage {k}"));
        }
    }
}

#[test]
fn damaged_dbc_text_is_refused_or_parsed_never_a_panic() {
    let dbc = include_str!("robustness_seed.dbc");
    let mut rng = Rng(99);
    assert!(Database::parse(dbc.as_bytes(), Path::new("s.dbc")).is_ok());
    for k in 0..300 {
        let mut v = dbc.as_bytes().to_vec();
        match k % 3 {
            0 => v.truncate(rng.below(v.len())),
            1 => {
                let i = rng.below(v.len());
                v[i] ^= 1 << rng.below(8);
            }
            _ => {
                let i = rng.below(v.len());
                v.insert(i, rng.next() as u8);
            }
        }
        if let Err(e) = Database::parse(&v, Path::new("bad.dbc")) {
            assert!(e.to_string().starts_with("bad.dbc: "), "{e}");
        }
    }
}
