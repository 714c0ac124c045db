//! Vector BLF (binary logging format) CAN logs, as python-can and Vector's tools write them
//! (no public specification; the layout of python-can's `can.io.blf` and Toby Lorenz's
//! `vector_blf`): a 144-byte-or-longer `LOGG` file header, then `LOBJ` objects, mostly
//! `LOG_CONTAINER`s (type 10) holding a zlib stream (or raw bytes) of further objects, which
//! may continue from one container into the next. CAN frames are `CAN_MESSAGE` (1),
//! `CAN_MESSAGE2` (86), `CAN_FD_MESSAGE` (100) and `CAN_FD_MESSAGE_64` (101); their header's
//! timestamp counts 10 µs (flag 1) or 1 ns (flag 2) from the measurement's start. Every other
//! object (error frames, events, markers) is skipped by its size.
//!
//! Memory is bounded by one container (a container announcing more than 64 MiB is refused);
//! errors name the byte offset of the container or object.

use super::frame::{Frame, FrameReader, fd_len};
use crate::LogError;
use flate2::{Decompress, FlushDecompress, Status};
use std::fs::File;
use std::io::{BufReader, Read, Write};
use std::path::{Path, PathBuf};

const FILE_HEADER_LEN: usize = 144;
const OBJ_BASE_LEN: usize = 16;
const LOG_CONTAINER: u32 = 10;
const CAN_MESSAGE: u32 = 1;
const CAN_MESSAGE2: u32 = 86;
const CAN_FD_MESSAGE: u32 = 100;
const CAN_FD_MESSAGE_64: u32 = 101;
/// Largest container inflated (python-can writes 128 KiB, Vector's tools about as much).
const CONTAINER_CAP: usize = 64 << 20;
/// Largest object outside a container read whole.
const OBJECT_CAP: usize = 1 << 20;

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

/// A BLF log being read.
pub struct BlfReader<R = BufReader<File>> {
    path: PathBuf,
    reader: R,
    /// File offset of the next top-level object.
    pos: u64,
    /// Objects of the containers read so far, not yet parsed: `buf[at..]`.
    buf: Vec<u8>,
    at: usize,
    /// File offset of the container the bytes at `buf[0]` came from (for messages).
    origin: u64,
    input: Vec<u8>,
    eof: bool,
}

impl BlfReader {
    /// Opens `path`.
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let file = File::open(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        BlfReader::from_reader(BufReader::with_capacity(1 << 16, file), path)
    }
}

impl<R: Read + Send> BlfReader<R> {
    /// Reads the BLF log in `reader` from its start; `path` names it in errors.
    pub fn from_reader(mut reader: R, path: &Path) -> Result<Self, LogError> {
        let mut h = [0u8; FILE_HEADER_LEN];
        let bad = |reason: String| LogError::Malformed {
            path: path.to_path_buf(),
            reason,
        };
        read_full(&mut reader, &mut h, path)?
            .then_some(())
            .ok_or_else(|| bad("too short for a BLF file header".into()))?;
        if h.get(..4) != Some(b"LOGG") {
            return Err(bad("not a BLF file (no \"LOGG\" at byte 0)".into()));
        }
        let header_len = u32_at(&h, 4).unwrap_or(0) as usize;
        if !(FILE_HEADER_LEN..=1 << 16).contains(&header_len) {
            return Err(bad(format!("file header of {header_len} bytes")));
        }
        let mut rest = vec![0u8; header_len - FILE_HEADER_LEN];
        read_full(&mut reader, &mut rest, path)?
            .then_some(())
            .ok_or_else(|| bad("the file ends inside its header".into()))?;
        Ok(BlfReader {
            path: path.to_path_buf(),
            reader,
            pos: header_len as u64,
            buf: Vec::new(),
            at: 0,
            origin: header_len as u64,
            input: Vec::new(),
            eof: false,
        })
    }

    fn bad(&self, reason: String) -> LogError {
        LogError::Malformed {
            path: self.path.clone(),
            reason,
        }
    }

    /// Reads the next top-level object; its objects (a container's, or itself) are appended
    /// to `buf`. `false` at the end of the file.
    fn read_object(&mut self) -> Result<bool, LogError> {
        let at = self.pos;
        let mut base = [0u8; OBJ_BASE_LEN];
        let mut got = 0;
        while got < base.len() {
            let n = self
                .reader
                .read(base.get_mut(got..).unwrap_or_default())
                .map_err(|source| LogError::Io {
                    path: self.path.clone(),
                    source,
                })?;
            if n == 0 {
                break;
            }
            got += n;
        }
        if got == 0 || base.get(..got).is_some_and(|b| b.iter().all(|&x| x == 0)) {
            // The end (some writers pad the file with zeros).
            return Ok(false);
        }
        if got < base.len() {
            return Err(self.bad(format!("byte {at}: the file ends inside an object header")));
        }
        if base.get(..4) != Some(b"LOBJ") {
            return Err(self.bad(format!("byte {at}: expected an object (\"LOBJ\")")));
        }
        let size = u32_at(&base, 8).unwrap_or(0) as usize;
        let kind = u32_at(&base, 12).unwrap_or(0);
        if size < OBJ_BASE_LEN {
            return Err(self.bad(format!("byte {at}: object of {size} bytes")));
        }
        let cap = if kind == LOG_CONTAINER {
            CONTAINER_CAP
        } else {
            OBJECT_CAP
        };
        if size > cap {
            return Err(self.bad(format!(
                "byte {at}: object of {size} bytes exceeds this reader's limit ({cap})"
            )));
        }
        self.input.resize(size - OBJ_BASE_LEN, 0);
        if !read_full(&mut self.reader, &mut self.input, &self.path)? {
            return Err(self.bad(format!(
                "byte {at}: the file ends inside an object of {size} bytes"
            )));
        }
        // Padding to 4 bytes (absent after the last object of some files).
        let mut pad = [0u8; 4];
        let _ = read_full(
            &mut self.reader,
            pad.get_mut(..size % 4).unwrap_or_default(),
            &self.path,
        )?;
        self.pos += (size + size % 4) as u64;
        // Keep what is not parsed yet, then append.
        self.buf.drain(..self.at.min(self.buf.len()));
        self.at = 0;
        self.origin = at;
        if kind != LOG_CONTAINER {
            // A frame outside any container: parse it like one inside.
            self.buf.extend_from_slice(&base);
            self.buf
                .extend_from_slice(self.input.get(..size - OBJ_BASE_LEN).unwrap_or_default());
            return Ok(true);
        }
        let body = self.input.get(..size - OBJ_BASE_LEN).unwrap_or_default();
        let method = u16_at(body, 0).ok_or_else(|| LogError::Malformed {
            path: self.path.clone(),
            reason: format!("byte {at}: container too short"),
        })?;
        let announced = u32_at(body, 8).unwrap_or(0) as usize;
        let data = body.get(16..).unwrap_or_default();
        match method {
            0 => self.buf.extend_from_slice(data),
            2 => {
                if announced > CONTAINER_CAP {
                    return Err(self.bad(format!(
                        "byte {at}: container of {announced} bytes exceeds this reader's limit ({CONTAINER_CAP})"
                    )));
                }
                let start = self.buf.len();
                self.buf.resize(start + announced.max(1), 0);
                let mut z = Decompress::new(true);
                let status = z
                    .decompress(
                        data,
                        self.buf.get_mut(start..).unwrap_or_default(),
                        FlushDecompress::Finish,
                    )
                    .map_err(|e| LogError::Malformed {
                        path: self.path.clone(),
                        reason: format!("byte {at}: container: bad zlib data: {e}"),
                    })?;
                let out = z.total_out() as usize;
                if !matches!(status, Status::StreamEnd) {
                    return Err(self.bad(format!(
                        "byte {at}: container does not inflate to the {announced} bytes it announces"
                    )));
                }
                self.buf.truncate(start + out);
            }
            m => {
                return Err(self.bad(format!(
                    "byte {at}: container compressed by method {m} (0 and 2, zlib, are read)"
                )));
            }
        }
        Ok(true)
    }

    /// Parses the next object of `buf` into `frame` if it is a CAN data frame: `Some(true)` a
    /// frame, `Some(false)` another object (skipped), `None` if `buf` holds no whole object.
    fn parse(&mut self, frame: &mut Frame) -> Result<Option<bool>, LogError> {
        let b = self.buf.get(self.at..).unwrap_or_default();
        // Objects are padded to 4 bytes (writers differ in how): find the next signature.
        let Some(skip) = b.windows(4).take(8).position(|w| w == b"LOBJ") else {
            if b.len() < 12 {
                return Ok(None);
            }
            return Err(self.bad(format!(
                "container at byte {}: no object at byte {} of its data",
                self.origin, self.at
            )));
        };
        let o = skip;
        let (Some(header_len), Some(version), Some(size), Some(kind)) = (
            u16_at(b, o + 4),
            u16_at(b, o + 6),
            u32_at(b, o + 8),
            u32_at(b, o + 12),
        ) else {
            return Ok(None);
        };
        let size = size as usize;
        if size < OBJ_BASE_LEN {
            return Err(self.bad(format!(
                "container at byte {}: object of {size} bytes at byte {} of its data",
                self.origin,
                self.at + o
            )));
        }
        let Some(obj) = b.get(o..o + size) else {
            if size > CONTAINER_CAP {
                return Err(self.bad(format!(
                    "container at byte {}: object of {size} bytes exceeds this reader's limit",
                    self.origin
                )));
            }
            return Ok(None);
        };
        let t_scale = |flags: u32| if flags == 1 { 1e-5 } else { 1e-9 };
        let (stamp, body) = match version {
            1 => (
                u32_at(obj, 16)
                    .zip(u64_at(obj, 24))
                    .map(|(f, t)| t as f64 * t_scale(f)),
                32,
            ),
            2 => (
                u32_at(obj, 16)
                    .zip(u64_at(obj, 24))
                    .map(|(f, t)| t as f64 * t_scale(f)),
                40,
            ),
            _ => (None, 0),
        };
        let header_len = usize::from(header_len).max(body);
        let payload = obj.get(header_len..).unwrap_or_default();
        let mut got = false;
        if let Some(t) = stamp {
            got = match kind {
                CAN_MESSAGE | CAN_MESSAGE2 => classic(payload, t, frame),
                CAN_FD_MESSAGE => fd(payload, t, frame),
                CAN_FD_MESSAGE_64 => fd64(payload, obj.len().saturating_sub(header_len), t, frame),
                _ => false,
            };
        }
        self.at += o + size;
        Ok(Some(got))
    }
}

/// `CAN_MESSAGE`: channel u16, flags u8 (0x80 remote), dlc u8, id u32 (bit 31 extended),
/// 8 data bytes.
fn classic(p: &[u8], t: f64, f: &mut Frame) -> bool {
    let (Some(ch), Some(&flags), Some(&dlc), Some(id)) =
        (u16_at(p, 0), p.get(2), p.get(3), u32_at(p, 4))
    else {
        return false;
    };
    if flags & 0x80 != 0 {
        return false;
    }
    let len = dlc.min(8);
    let Some(data) = p.get(8..8 + usize::from(len)) else {
        return false;
    };
    set(f, t, id, ch, data)
}

/// `CAN_FD_MESSAGE`: channel u16, flags u8, dlc u8, id u32, frame length u32, bit count u8,
/// FD flags u8, valid bytes u8, 5 reserved, 64 data bytes.
fn fd(p: &[u8], t: f64, f: &mut Frame) -> bool {
    let (Some(ch), Some(&flags), Some(&dlc), Some(id), Some(&valid)) =
        (u16_at(p, 0), p.get(2), p.get(3), u32_at(p, 4), p.get(14))
    else {
        return false;
    };
    if flags & 0x80 != 0 {
        return false;
    }
    // The valid bytes, or the DLC's length where a writer left them 0.
    let len = if valid > 0 {
        valid.min(64)
    } else {
        fd_len(dlc & 0xF)
    };
    let Some(data) = p.get(20..20 + usize::from(len)) else {
        return false;
    };
    set(f, t, id, ch, data)
}

/// `CAN_FD_MESSAGE_64`: channel u8, dlc u8, valid bytes u8, tx count u8, id u32, frame length
/// u32, flags u32 (0x10 remote), 5 more u32, bit count u16, direction u8, extended data offset
/// u8, crc u32 (40 bytes), then the data; bytes beyond the object are zeros (as CANoe does).
fn fd64(p: &[u8], obj_body: usize, t: f64, f: &mut Frame) -> bool {
    let (Some(&ch), Some(&valid), Some(id), Some(flags)) =
        (p.first(), p.get(2), u32_at(p, 4), u32_at(p, 12))
    else {
        return false;
    };
    if flags & 0x10 != 0 {
        return false;
    }
    let valid = usize::from(valid.min(64));
    let avail = obj_body.saturating_sub(40).min(valid);
    let data = p.get(40..40 + avail).unwrap_or_default();
    let mut full = [0u8; 64];
    full.iter_mut().zip(data).for_each(|(d, s)| *d = *s);
    set(
        f,
        t,
        id,
        u16::from(ch),
        full.get(..valid).unwrap_or_default(),
    )
}

fn set(f: &mut Frame, t: f64, id: u32, ch: u16, data: &[u8]) -> bool {
    f.t = t;
    f.id = id & 0x1FFF_FFFF;
    f.extended = id & 0x8000_0000 != 0;
    f.bus = u8::try_from(ch).unwrap_or(u8::MAX);
    f.len = data.len().min(64) as u8;
    f.data.iter_mut().zip(data).for_each(|(d, s)| *d = *s);
    true
}

/// Fills `buf` from `r`; `false` if the data ends first.
fn read_full(r: &mut impl Read, buf: &mut [u8], path: &Path) -> Result<bool, LogError> {
    let mut got = 0;
    while got < buf.len() {
        let n = r
            .read(buf.get_mut(got..).unwrap_or_default())
            .map_err(|source| LogError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        if n == 0 {
            return Ok(false);
        }
        got += n;
    }
    Ok(true)
}

impl<R: Read + Send> FrameReader for BlfReader<R> {
    fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, LogError> {
        loop {
            match self.parse(frame)? {
                Some(true) => return Ok(true),
                Some(false) => continue,
                None => {}
            }
            if self.eof || !self.read_object()? {
                self.eof = true;
                let left = self.buf.get(self.at..).unwrap_or_default();
                if left.iter().any(|&b| b != 0) {
                    return Err(self.bad(format!(
                        "the file ends inside an object ({} bytes of it in the container at byte {})",
                        left.len(),
                        self.origin
                    )));
                }
                return Ok(false);
            }
        }
    }

    fn position(&self) -> String {
        format!("container at byte {}", self.origin)
    }

    fn bytes_read(&self) -> u64 {
        self.pos
    }
}

/// Writes a BLF log of classic CAN frames (`CAN_MESSAGE` objects, 1 ns timestamps) in zlib
/// containers of 128 KiB, as python-can does: for tests, benchmarks and fuzzing seeds.
pub struct BlfWriter<W: Write> {
    out: W,
    buf: Vec<u8>,
    objects: u64,
}

impl<W: Write> BlfWriter<W> {
    /// Starts a log in `out` (its header's sizes are left 0, which readers accept).
    pub fn new(mut out: W) -> std::io::Result<Self> {
        let mut h = vec![0u8; FILE_HEADER_LEN];
        h[..4].copy_from_slice(b"LOGG");
        h[4..8].copy_from_slice(&(FILE_HEADER_LEN as u32).to_le_bytes());
        h[8] = 5; // application id
        out.write_all(&h)?;
        Ok(BlfWriter {
            out,
            buf: Vec::with_capacity(130 << 10),
            objects: 0,
        })
    }

    /// Appends a classic frame (`data` up to 8 bytes) at `t` seconds on bus `bus` (1-based).
    pub fn frame(
        &mut self,
        t: f64,
        id: u32,
        extended: bool,
        bus: u16,
        data: &[u8],
    ) -> std::io::Result<()> {
        let len = data.len().min(8);
        let size = 32 + 16;
        self.buf.extend_from_slice(b"LOBJ");
        self.buf.extend_from_slice(&32u16.to_le_bytes());
        self.buf.extend_from_slice(&1u16.to_le_bytes());
        self.buf.extend_from_slice(&(size as u32).to_le_bytes());
        self.buf.extend_from_slice(&CAN_MESSAGE.to_le_bytes());
        self.buf.extend_from_slice(&2u32.to_le_bytes()); // 1 ns
        self.buf.extend_from_slice(&[0; 4]);
        self.buf
            .extend_from_slice(&((t.max(0.0) * 1e9).round() as u64).to_le_bytes());
        self.buf.extend_from_slice(&bus.to_le_bytes());
        self.buf.push(0);
        self.buf.push(len as u8);
        let id = (id & 0x1FFF_FFFF) | if extended { 0x8000_0000 } else { 0 };
        self.buf.extend_from_slice(&id.to_le_bytes());
        let mut d = [0u8; 8];
        d.iter_mut().zip(data).for_each(|(a, b)| *a = *b);
        self.buf.extend_from_slice(&d);
        self.objects += 1;
        if self.buf.len() >= 128 << 10 {
            self.flush_container()?;
        }
        Ok(())
    }

    fn flush_container(&mut self) -> std::io::Result<()> {
        if self.buf.is_empty() {
            return Ok(());
        }
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
        z.write_all(&self.buf)?;
        let data = z.finish()?;
        let size = OBJ_BASE_LEN + 16 + data.len();
        self.out.write_all(b"LOBJ")?;
        self.out.write_all(&(OBJ_BASE_LEN as u16).to_le_bytes())?;
        self.out.write_all(&1u16.to_le_bytes())?;
        self.out.write_all(&(size as u32).to_le_bytes())?;
        self.out.write_all(&LOG_CONTAINER.to_le_bytes())?;
        self.out.write_all(&2u16.to_le_bytes())?;
        self.out.write_all(&[0; 6])?;
        self.out.write_all(&(self.buf.len() as u32).to_le_bytes())?;
        self.out.write_all(&[0; 4])?;
        self.out.write_all(&data)?;
        self.out.write_all(&vec![0u8; size % 4])?;
        self.buf.clear();
        Ok(())
    }

    /// Writes the last container; gives back the output.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.flush_container()?;
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn frames(bytes: &[u8]) -> Result<Vec<Frame>, LogError> {
        let mut r = BlfReader::from_reader(Cursor::new(bytes), Path::new("t.blf"))?;
        let mut out = Vec::new();
        let mut f = Frame::empty();
        while r.next_frame(&mut f)? {
            out.push(f.clone());
        }
        Ok(out)
    }

    #[test]
    fn frames_written_come_back_across_containers() {
        let mut w = BlfWriter::new(Vec::new()).unwrap();
        for k in 0..10_000u32 {
            w.frame(
                f64::from(k) * 1e-3,
                0x100 + k % 3,
                k % 3 == 2,
                1,
                &k.to_le_bytes(),
            )
            .unwrap();
        }
        let bytes = w.finish().unwrap();
        assert!(bytes.windows(4).filter(|w| *w == b"LOBJ").count() >= 4);
        let got = frames(&bytes).unwrap();
        assert_eq!(got.len(), 10_000);
        let f = &got[9_998];
        assert_eq!((f.id, f.extended, f.bus, f.len), (0x102, true, 1, 4));
        assert_eq!(f.payload(), &9_998u32.to_le_bytes());
        assert!((f.t - 9.998).abs() < 1e-9);
    }

    #[test]
    fn damaged_files_are_refused_naming_the_byte() {
        let mut w = BlfWriter::new(Vec::new()).unwrap();
        w.frame(0.0, 1, false, 1, &[1, 2]).unwrap();
        let bytes = w.finish().unwrap();
        let e = frames(&bytes[..bytes.len() - 5]).unwrap_err().to_string();
        assert!(
            e.starts_with("t.blf: byte 144: the file ends inside"),
            "{e}"
        );
        let mut b = bytes.clone();
        b[154] ^= 0xFF;
        let e = frames(&b).unwrap_err().to_string();
        assert!(e.starts_with("t.blf: byte 144: "), "{e}");
        assert!(frames(b"LOGX").is_err());
        assert!(frames(&[]).is_err());
    }
}
