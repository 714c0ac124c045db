//! MDF4 blocks as they sit in the file (ASAM MDF 4.1.1, section 5): every block starts with a
//! 24-byte header (`##XX` id, 4 reserved bytes, `u64` length including the header, `u64` link
//! count), then its links (`u64` file offsets, 0 = nil), then its data section. Integers are
//! little endian. This module reads those blocks from any `Read + Seek`, checking every offset
//! and length against the file's length before it reads or allocates.

use std::collections::HashSet;
use std::io::{Read, Seek, SeekFrom};

/// Why a file cannot be read: corrupt content, or the operating system's error.
#[derive(Debug)]
pub(super) enum Fault {
    /// The content is not valid MDF4 (or uses a feature this reader lacks); says what.
    Bad(String),
    /// Reading failed.
    Io(std::io::Error),
}

impl From<std::io::Error> for Fault {
    fn from(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            Fault::Bad("unexpected end of file".into())
        } else {
            Fault::Io(e)
        }
    }
}

/// `Err(Fault::Bad(format!(...)))`.
macro_rules! bad {
    ($($arg:tt)*) => { Err($crate::mf4::blocks::Fault::Bad(format!($($arg)*))) };
}
pub(super) use bad;

/// Size of the block header.
pub(super) const HEADER_LEN: u64 = 24;
/// Size of the identification block at offset 0.
pub(super) const ID_LEN: u64 = 64;
/// Largest metadata block read whole (names, channel lists, data lists). Data blocks are
/// streamed, whatever their size.
const META_CAP: u64 = 16 << 20;

/// A block header.
#[derive(Clone, Copy, Debug)]
pub(super) struct Header {
    /// The 4-byte id, e.g. `*b"##DT"`.
    pub id: [u8; 4],
    /// Offset of the block in the file.
    pub at: u64,
    /// Length of the block including its header.
    pub len: u64,
    /// Number of links.
    pub links: u64,
}

impl Header {
    /// Offset of the data section (after the links).
    pub fn data_at(&self) -> u64 {
        self.at + HEADER_LEN + 8 * self.links
    }

    /// Length of the data section.
    pub fn data_len(&self) -> u64 {
        self.len - HEADER_LEN - 8 * self.links
    }

    /// The id as text, for messages.
    pub fn name(&self) -> String {
        id_text(&self.id)
    }
}

/// A 4-byte block id as printable text.
pub(super) fn id_text(id: &[u8]) -> String {
    id.iter()
        .map(|&b| if b.is_ascii_graphic() { b as char } else { '?' })
        .collect()
}

/// A block read whole: its links and its data section.
pub(super) struct Block {
    pub header: Header,
    pub links: Vec<u64>,
    pub data: Vec<u8>,
}

impl Block {
    /// Link `i`, or nil if the block has fewer links.
    pub fn link(&self, i: usize) -> u64 {
        self.links.get(i).copied().unwrap_or(0)
    }

    /// A little-endian field reader over the data section that checks its bounds.
    pub fn fields(&self) -> Fields<'_> {
        Fields {
            data: &self.data,
            header: self.header,
        }
    }
}

/// Reads fixed-offset fields of a block's data section; a short block is [`Fault::Bad`].
pub(super) struct Fields<'a> {
    data: &'a [u8],
    header: Header,
}

impl Fields<'_> {
    fn bytes<const N: usize>(&self, at: usize) -> Result<[u8; N], Fault> {
        self.data
            .get(at..at + N)
            .and_then(|s| s.try_into().ok())
            .ok_or_else(|| {
                Fault::Bad(format!(
                    "{} block at {:#x} is too short ({} data bytes)",
                    self.header.name(),
                    self.header.at,
                    self.data.len()
                ))
            })
    }
    pub fn u8(&self, at: usize) -> Result<u8, Fault> {
        Ok(self.bytes::<1>(at)?[0])
    }
    pub fn u16(&self, at: usize) -> Result<u16, Fault> {
        self.bytes(at).map(u16::from_le_bytes)
    }
    pub fn u32(&self, at: usize) -> Result<u32, Fault> {
        self.bytes(at).map(u32::from_le_bytes)
    }
    pub fn u64(&self, at: usize) -> Result<u64, Fault> {
        self.bytes(at).map(u64::from_le_bytes)
    }
    pub fn f64(&self, at: usize) -> Result<f64, Fault> {
        self.bytes(at).map(f64::from_le_bytes)
    }
}

/// A file of blocks: a reader and the file's length, against which every offset is checked.
pub(super) struct Blocks<R> {
    pub reader: R,
    pub file_len: u64,
}

impl<R: Read + Seek> Blocks<R> {
    /// Wraps `reader`, measuring its length.
    pub fn new(mut reader: R) -> Result<Self, Fault> {
        let file_len = reader.seek(SeekFrom::End(0))?;
        Ok(Blocks { reader, file_len })
    }

    /// Reads `buf.len()` bytes at `at`, which must lie inside the file.
    pub fn read_at(&mut self, at: u64, buf: &mut [u8]) -> Result<(), Fault> {
        let end = at.checked_add(buf.len() as u64);
        if end.is_none_or(|e| e > self.file_len) {
            return bad!(
                "{} bytes at {at:#x} lie outside the file ({} bytes)",
                buf.len(),
                self.file_len
            );
        }
        self.reader.seek(SeekFrom::Start(at))?;
        self.reader.read_exact(buf)?;
        Ok(())
    }

    /// Reads and checks the header of the block at `at`, which must have one of the ids in
    /// `expect` (say which link pointed there in `what`).
    pub fn header(&mut self, at: u64, expect: &[&[u8; 4]], what: &str) -> Result<Header, Fault> {
        if at < ID_LEN {
            return bad!("{what}: link {at:#x} points into the identification block");
        }
        let mut h = [0u8; 24];
        self.read_at(at, &mut h)
            .map_err(|_| Fault::Bad(format!("{what}: link {at:#x} points outside the file")))?;
        let id: [u8; 4] = [h[0], h[1], h[2], h[3]];
        if !expect.iter().any(|e| **e == id) {
            let want: Vec<String> = expect.iter().map(|e| id_text(&e[..])).collect();
            return bad!(
                "{what}: expected a {} block at {at:#x}, found id {:?}",
                want.join(" or "),
                id_text(&id)
            );
        }
        let len = u64::from_le_bytes([h[8], h[9], h[10], h[11], h[12], h[13], h[14], h[15]]);
        let links = u64::from_le_bytes([h[16], h[17], h[18], h[19], h[20], h[21], h[22], h[23]]);
        let header = Header { id, at, len, links };
        let min = links.checked_mul(8).and_then(|l| l.checked_add(HEADER_LEN));
        if min.is_none_or(|m| len < m) {
            return bad!(
                "{} block at {at:#x}: length {len} is too small for its {links} links",
                header.name()
            );
        }
        if at.checked_add(len).is_none_or(|end| end > self.file_len) {
            return bad!(
                "{} block at {at:#x}: length {len} runs past the end of the file ({} bytes)",
                header.name(),
                self.file_len
            );
        }
        Ok(header)
    }

    /// Reads the whole block at `at` (see [`Blocks::header`]).
    pub fn block(&mut self, at: u64, expect: &[&[u8; 4]], what: &str) -> Result<Block, Fault> {
        let header = self.header(at, expect, what)?;
        if header.len > META_CAP {
            return bad!(
                "{} block at {at:#x}: length {} is beyond this reader's limit for metadata ({META_CAP})",
                header.name(),
                header.len
            );
        }
        // Both sizes are bounded by META_CAP, hence by the check above.
        let mut raw = vec![0u8; (header.len - HEADER_LEN) as usize];
        self.read_at(at + HEADER_LEN, &mut raw)?;
        let data = raw.split_off(8 * header.links as usize);
        let links = raw
            .chunks_exact(8)
            .map(|c| c.try_into().map(u64::from_le_bytes).unwrap_or(0))
            .collect();
        Ok(Block {
            header,
            links,
            data,
        })
    }

    /// The text of a `##TX` (or `##MD`) block: up to its first NUL, as UTF-8 (lossy); `""`
    /// for a nil link.
    pub fn text(&mut self, at: u64, what: &str) -> Result<String, Fault> {
        if at == 0 {
            return Ok(String::new());
        }
        let b = self.block(at, &[b"##TX", b"##MD"], what)?;
        let end = b.data.iter().position(|&c| c == 0).unwrap_or(b.data.len());
        Ok(
            String::from_utf8_lossy(b.data.get(..end).unwrap_or_default())
                .trim()
                .to_string(),
        )
    }
}

/// Guards a linked list against cycles: each offset may be visited once.
#[derive(Default)]
pub(super) struct Visited(HashSet<u64>);

impl Visited {
    /// Records `at`; a second visit is [`Fault::Bad`].
    pub fn visit(&mut self, at: u64, what: &str) -> Result<(), Fault> {
        if self.0.insert(at) {
            Ok(())
        } else {
            bad!("{what}: the list loops back to the block at {at:#x}")
        }
    }
}
