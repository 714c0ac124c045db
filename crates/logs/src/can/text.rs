//! Text CAN logs, line by line:
//!
//! - Vector ASC (`.asc`, as CANalyzer and python-can write it): a header (`date`, `base hex|dec
//!   timestamps absolute|relative`, `Begin Triggerblock`), then one event per line. Classic
//!   frames `TIME CHANNEL ID[x] Rx|Tx d DLC BYTES...`, CAN FD frames `TIME CANFD CHANNEL Rx|Tx
//!   ID[x] [NAME] BRS ESI DLC LENGTH BYTES...`; remote frames (`r`), error frames, status lines
//!   and comments are skipped. `timestamps relative` adds each time to the one before.
//! - candump log files (`.log`, `candump -l`): `(SECONDS) IFACE ID#DATA`, `ID##F DATA` for CAN
//!   FD, `ID#R` remote (skipped); an id of 8 hex digits is extended. Times are made relative
//!   to the first frame's (candump writes epoch seconds); the bus is the interface's number
//!   plus 1 (`can0` = 1), or 0.
//!
//! Errors name the line.

use super::frame::{Frame, FrameReader, fd_len};
use crate::LogError;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

/// Which text format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dialect {
    /// Vector ASC.
    Asc,
    /// candump `-l`.
    Candump,
}

/// A frame line's bus, identifier, extended flag and data.
type Parsed = (u8, u32, bool, Vec<u8>);

/// Longest line read (a CAN FD line is about 300 characters).
const LINE_CAP: usize = 1 << 16;

/// A text CAN log being read.
pub struct TextReader<R = BufReader<File>> {
    path: PathBuf,
    reader: R,
    dialect: Dialect,
    line: String,
    number: u64,
    bytes: u64,
    hex: bool,
    relative: bool,
    last_t: f64,
    /// The first candump frame's time: whole seconds and fraction apart, so that times
    /// relative to it keep their microseconds.
    t0: Option<(i64, f64)>,
}

impl TextReader {
    /// Opens `path` as `dialect`.
    pub fn open(path: &Path, dialect: Dialect) -> Result<Self, LogError> {
        let file = File::open(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(TextReader::from_reader(
            BufReader::with_capacity(1 << 16, file),
            path,
            dialect,
        ))
    }
}

impl<R: BufRead + Send> TextReader<R> {
    /// Reads the log in `reader`; `path` names it in errors.
    pub fn from_reader(reader: R, path: &Path, dialect: Dialect) -> Self {
        TextReader {
            path: path.to_path_buf(),
            reader,
            dialect,
            line: String::new(),
            number: 0,
            bytes: 0,
            hex: true,
            relative: false,
            last_t: 0.0,
            t0: None,
        }
    }

    fn bad(&self, reason: impl Into<String>) -> LogError {
        LogError::Malformed {
            path: self.path.clone(),
            reason: format!("line {}: {}", self.number, reason.into()),
        }
    }

    /// Reads the next line into `self.line`; `false` at the end.
    fn read_line(&mut self) -> Result<bool, LogError> {
        self.line.clear();
        let mut raw = Vec::new();
        let n = std::io::Read::take(&mut self.reader, LINE_CAP as u64)
            .read_until(b'\n', &mut raw)
            .map_err(|source| LogError::Io {
                path: self.path.clone(),
                source,
            })?;
        if n == 0 {
            return Ok(false);
        }
        self.number += 1;
        self.bytes += n as u64;
        if n >= LINE_CAP && raw.last() != Some(&b'\n') {
            return Err(self.bad(format!("longer than {LINE_CAP} bytes")));
        }
        self.line = String::from_utf8_lossy(&raw).into_owned();
        Ok(true)
    }

    /// An ASC line as a frame: `Ok(true)` a frame, `Ok(false)` another line.
    fn asc(&mut self, f: &mut Frame) -> Result<bool, LogError> {
        let line = self.line.trim();
        let lower = line.to_ascii_lowercase();
        if lower.starts_with("base ") {
            let words: Vec<&str> = lower.split_whitespace().collect();
            self.hex = words.get(1) != Some(&"dec");
            self.relative = words.contains(&"relative");
            return Ok(false);
        }
        let mut w = line.split_whitespace();
        let Some(first) = w.next() else {
            return Ok(false);
        };
        let Ok(t) = first.parse::<f64>() else {
            // Header, comment, `Begin Triggerblock`, `End TriggerBlock`.
            return Ok(false);
        };
        let words: Vec<&str> = w.collect();
        let frame = if words
            .first()
            .is_some_and(|s| s.eq_ignore_ascii_case("CANFD"))
        {
            self.asc_fd(&words)?
        } else {
            self.asc_classic(&words)?
        };
        let Some((bus, id, extended, data)) = frame else {
            return Ok(false);
        };
        if !t.is_finite() {
            return Err(self.bad(format!("time {first}")));
        }
        let t = if self.relative { self.last_t + t } else { t };
        self.last_t = t;
        fill(f, t, id, extended, bus, &data);
        Ok(true)
    }

    /// `CHANNEL ID[x] Rx|Tx d DLC BYTES...`; `None` for other events.
    fn asc_classic(&self, w: &[&str]) -> Result<Option<Parsed>, LogError> {
        let (Some(ch), Some(id), Some(_dir), Some(kind)) =
            (w.first(), w.get(1), w.get(2), w.get(3))
        else {
            return Ok(None);
        };
        let Ok(bus) = ch.parse::<u8>() else {
            return Ok(None);
        };
        if !kind.eq_ignore_ascii_case("d") {
            return Ok(None);
        }
        let (id, extended) = self.id(id)?;
        let dlc = w
            .get(4)
            .and_then(|d| u8::from_str_radix(d, 16).ok())
            .ok_or_else(|| self.bad("no DLC after `d`"))?;
        let len = usize::from(dlc.min(8));
        let data = self.bytes_of(w.get(5..5 + len), len)?;
        Ok(Some((bus, id, extended, data)))
    }

    /// `CANFD CHANNEL Rx|Tx ID[x] [NAME] BRS ESI DLC LENGTH BYTES...`.
    fn asc_fd(&self, w: &[&str]) -> Result<Option<Parsed>, LogError> {
        let (Some(ch), Some(dir), Some(id)) = (w.get(1), w.get(2), w.get(3)) else {
            return Ok(None);
        };
        if !(dir.eq_ignore_ascii_case("rx") || dir.eq_ignore_ascii_case("tx")) {
            return Ok(None);
        }
        let bus = ch
            .parse::<u8>()
            .map_err(|_| self.bad(format!("channel {ch}")))?;
        let (id, extended) = self.id(id)?;
        // An optional symbolic name comes before BRS (0/1) and ESI (0/1).
        let mut k = 4;
        let is_bit = |s: Option<&&str>| matches!(s, Some(&"0") | Some(&"1"));
        if !(is_bit(w.get(k)) && is_bit(w.get(k + 1))) {
            k += 1;
        }
        let dlc = w
            .get(k + 2)
            .and_then(|d| u8::from_str_radix(d, 16).ok())
            .ok_or_else(|| self.bad("no DLC"))?;
        let len = w
            .get(k + 3)
            .and_then(|d| d.parse::<usize>().ok())
            .unwrap_or(usize::from(fd_len(dlc & 0xF)))
            .min(64);
        let data = self.bytes_of(w.get(k + 4..k + 4 + len), len)?;
        Ok(Some((bus, id, extended, data)))
    }

    fn id(&self, s: &str) -> Result<(u32, bool), LogError> {
        let (digits, extended) = match s.strip_suffix(['x', 'X']) {
            Some(d) => (d, true),
            None => (s, false),
        };
        let id = if self.hex {
            u32::from_str_radix(digits, 16)
        } else {
            digits.parse::<u32>()
        }
        .map_err(|_| self.bad(format!("identifier {s:?}")))?;
        Ok((id & 0x1FFF_FFFF, extended || id > 0x7FF))
    }

    fn bytes_of(&self, words: Option<&[&str]>, len: usize) -> Result<Vec<u8>, LogError> {
        let words = words.ok_or_else(|| self.bad(format!("fewer than {len} data bytes")))?;
        words
            .iter()
            .map(|b| u8::from_str_radix(b, 16).map_err(|_| self.bad(format!("data byte {b:?}"))))
            .collect()
    }

    /// A candump line: `(SECONDS) IFACE ID#DATA`.
    fn candump(&mut self, f: &mut Frame) -> Result<bool, LogError> {
        let line = self.line.trim();
        if line.is_empty() || line.starts_with('#') {
            return Ok(false);
        }
        let mut w = line.split_whitespace();
        let (Some(stamp), Some(iface), Some(frame)) = (w.next(), w.next(), w.next()) else {
            return Err(self.bad("expected `(SECONDS) INTERFACE ID#DATA`"));
        };
        let (secs, frac) = stamp
            .strip_prefix('(')
            .and_then(|s| s.strip_suffix(')'))
            .and_then(|s| {
                let (whole, frac) = s.split_once('.').unwrap_or((s, "0"));
                let frac: f64 = format!("0.{frac}").parse().ok()?;
                Some((whole.parse::<i64>().ok()?, frac))
            })
            .ok_or_else(|| self.bad(format!("time {stamp:?}")))?;
        let (id_text, rest) = frame
            .split_once('#')
            .ok_or_else(|| self.bad(format!("frame {frame:?} has no `#`")))?;
        let id = u32::from_str_radix(id_text, 16)
            .map_err(|_| self.bad(format!("identifier {id_text:?}")))?;
        let extended = id_text.len() == 8;
        let hex = if let Some(fd) = rest.strip_prefix('#') {
            // One flags digit, then the data.
            fd.get(1..).unwrap_or_default()
        } else if rest.starts_with(['R', 'r']) {
            return Ok(false);
        } else {
            rest
        };
        if hex.len() % 2 != 0 || hex.len() > 128 {
            return Err(self.bad(format!("data {hex:?}")));
        }
        let data = (0..hex.len() / 2)
            .map(|i| {
                hex.get(2 * i..2 * i + 2)
                    .and_then(|b| u8::from_str_radix(b, 16).ok())
                    .ok_or_else(|| self.bad(format!("data {hex:?}")))
            })
            .collect::<Result<Vec<u8>, _>>()?;
        let (s0, f0) = *self.t0.get_or_insert((secs, frac));
        let t = secs.saturating_sub(s0) as f64 + (frac - f0);
        let bus = iface
            .trim_start_matches(|c: char| !c.is_ascii_digit())
            .parse::<u8>()
            .map_or(0, |n| n.saturating_add(1));
        fill(f, t, id & 0x1FFF_FFFF, extended, bus, &data);
        Ok(true)
    }
}

fn fill(f: &mut Frame, t: f64, id: u32, extended: bool, bus: u8, data: &[u8]) {
    f.t = t;
    f.id = id;
    f.extended = extended;
    f.bus = bus;
    f.len = data.len().min(64) as u8;
    f.data.iter_mut().zip(data).for_each(|(d, s)| *d = *s);
}

impl<R: BufRead + Send> FrameReader for TextReader<R> {
    fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, LogError> {
        while self.read_line()? {
            let got = match self.dialect {
                Dialect::Asc => self.asc(frame)?,
                Dialect::Candump => self.candump(frame)?,
            };
            if got {
                return Ok(true);
            }
        }
        Ok(false)
    }

    fn position(&self) -> String {
        format!("line {}", self.number)
    }

    fn bytes_read(&self) -> u64 {
        self.bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(text: &str, d: Dialect) -> Result<Vec<Frame>, LogError> {
        let mut r = TextReader::from_reader(text.as_bytes(), Path::new("t.log"), d);
        let mut out = Vec::new();
        let mut f = Frame::empty();
        while r.next_frame(&mut f)? {
            out.push(f.clone());
        }
        Ok(out)
    }

    #[test]
    fn asc_classic_fd_and_skipped_lines() {
        let asc = "date Wed Dec 16 10:00:00.000 2026\nbase hex  timestamps absolute\ninternal events logged\nBegin Triggerblock Wed Dec 16 10:00:00.000 2026\n   0.000000 Start of measurement\n   0.001000 1  101             Rx   d 8 01 02 03 04 05 06 07 08\n   0.001500 2  18FF0105x       Tx   d 2 0A 0B\n   0.002000 1  ErrorFrame\n   0.002500 1  200             Rx   r 8\n   0.003000 CANFD   1 Rx        1A3                                   1 0 c 24 00 01 02 03 04 05 06 07 08 09 0A 0B 0C 0D 0E 0F 10 11 12 13 14 15 16 17        0    0   3000 0 0 0 0 0\nEnd TriggerBlock\n";
        let f = frames(asc, Dialect::Asc).unwrap();
        assert_eq!(f.len(), 3);
        assert_eq!((f[0].t, f[0].id, f[0].bus, f[0].len), (0.001, 0x101, 1, 8));
        assert_eq!(
            (f[1].id, f[1].extended, f[1].payload()),
            (0x18FF0105, true, &[10u8, 11][..])
        );
        assert_eq!((f[2].id, f[2].len, f[2].data[23]), (0x1A3, 24, 0x17));
        let rel = "base dec timestamps relative\n0.5 1 257 Rx d 1 FF\n0.25 1 257 Rx d 1 01\n";
        let f = frames(rel, Dialect::Asc).unwrap();
        assert_eq!((f[1].t, f[1].id), (0.75, 257));
        let e = frames("0.1 1 101 Rx d 4 01 02\n", Dialect::Asc)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.log: line 1: fewer than 4 data bytes"),
            "{e}"
        );
    }

    #[test]
    fn candump_classic_fd_remote_and_extended() {
        let log = "(1700000000.100000) can0 101#0102\n(1700000000.100500) can1 18FF0105#AABB\n(1700000000.101000) can0 200#R\n(1700000000.102000) can0 1A3##1000102030405060708090A0B\n";
        let f = frames(log, Dialect::Candump).unwrap();
        assert_eq!(f.len(), 3);
        assert_eq!((f[0].t, f[0].bus, f[0].payload()), (0.0, 1, &[1u8, 2][..]));
        assert!((f[1].t - 0.0005).abs() < 1e-9);
        assert_eq!((f[1].id, f[1].extended, f[1].bus), (0x18FF0105, true, 2));
        assert_eq!((f[2].id, f[2].len), (0x1A3, 12));
        let e = frames("(1.0) can0 10X#00\n", Dialect::Candump)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1: identifier"), "{e}");
    }
}
