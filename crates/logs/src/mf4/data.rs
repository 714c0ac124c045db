//! A data group's records as one byte stream, read block by block: a `##DT` block, a `##DZ`
//! block (deflate, or transposition + deflate; dz_org_block_type `DT`), or a `##DL` list of them
//! (possibly under a `##HL` header list), ASAM MDF 4.1.1 sections 6.22-6.26. Memory stays
//! bounded by one data block whatever the file's length: `##DT` content and plain `##DZ`
//! content stream through a small buffer; a transposed `##DZ` block is inflated whole (its
//! bytes are column-major) and capped.

use super::blocks::{Blocks, Fault, Visited, bad};
use super::zip;
use flate2::{Decompress, FlushDecompress, Status};
use std::io::{Read, Seek};

/// Largest transposed `##DZ` block inflated (asammdf writes 4 MiB blocks).
const TRANSPOSED_CAP: u64 = 256 << 20;
/// Deflate cannot expand by more than about 1032:1 (RFC 1951 longest match of 258 bytes per
/// 2 bits); a block claiming more is corrupt, and is refused before allocating.
const DEFLATE_MAX_RATIO: u64 = 1032;
/// Compressed bytes read at a time.
const INPUT_CHUNK: usize = 64 << 10;

/// The block currently being read.
enum Fragment {
    /// `##DT` content from `pos` to `end` (file offsets).
    Plain { pos: u64, end: u64 },
    /// A plain-deflate `##DZ` block being inflated.
    Deflate {
        inflater: Box<Decompress>,
        /// Next compressed byte to read from the file, and the end of the compressed data.
        pos: u64,
        end: u64,
        /// Compressed bytes read but not yet consumed: `input[lo..hi]`.
        lo: usize,
        hi: usize,
        /// Inflated size announced by the block.
        expect: u64,
        at: u64,
        /// The stream's end marker has been read.
        finished: bool,
    },
    /// Content decoded in memory (transposed `##DZ`): `ready[pos..]` is left.
    Ready { pos: usize },
}

/// The data blocks of one data group, in order.
enum BlockList {
    /// One block (or none left).
    Single(Option<u64>),
    /// A `##DL` chain: the data links of the current list from `idx` on, and the next list.
    List {
        links: Vec<u64>,
        idx: usize,
        next: u64,
        visited: Visited,
    },
}

/// The record bytes of a data group.
pub(super) struct DataStream {
    list: BlockList,
    current: Option<Fragment>,
    input: Vec<u8>,
    ready: Vec<u8>,
    scratch: Vec<u8>,
}

impl DataStream {
    /// Starts the stream at the data group's data link (`0`: no data).
    pub fn new<R: Read + Seek>(blocks: &mut Blocks<R>, data: u64) -> Result<Self, Fault> {
        let list = if data == 0 {
            BlockList::Single(None)
        } else {
            let h = blocks.header(
                data,
                &[
                    b"##DT", b"##DZ", b"##DL", b"##HL", b"##DV", b"##DI", b"##LD", b"##RD",
                ],
                "data group's data",
            )?;
            match &h.id {
                b"##DT" | b"##DZ" => BlockList::Single(Some(data)),
                b"##DL" => list_at(blocks, data, Visited::default())?,
                b"##HL" => {
                    let hl = blocks.block(data, &[b"##HL"], "header list")?;
                    let mut visited = Visited::default();
                    visited.visit(data, "header list")?;
                    match hl.link(0) {
                        0 => BlockList::Single(None),
                        dl => list_at(blocks, dl, visited)?,
                    }
                }
                _ => {
                    return bad!(
                        "{} data blocks (column-oriented MDF 4.2 storage) are not supported",
                        h.name()
                    );
                }
            }
        };
        Ok(DataStream {
            list,
            current: None,
            input: Vec::new(),
            ready: Vec::new(),
            scratch: Vec::new(),
        })
    }

    /// Reads record bytes into `out`; returns how many (0 only at the end of the data).
    pub fn read<R: Read + Seek>(
        &mut self,
        blocks: &mut Blocks<R>,
        out: &mut [u8],
    ) -> Result<usize, Fault> {
        if out.is_empty() {
            return Ok(0);
        }
        loop {
            if self.current.is_none() {
                let Some(at) = self.next_block(blocks)? else {
                    return Ok(0);
                };
                self.current = Some(self.start(blocks, at)?);
            }
            let n = match &mut self.current {
                Some(f) => read_fragment(f, blocks, out, &mut self.input, &self.ready)?,
                None => 0,
            };
            if n > 0 {
                return Ok(n);
            }
            self.current = None;
        }
    }

    /// The offset of the next data block, following the `##DL` chain.
    fn next_block<R: Read + Seek>(&mut self, blocks: &mut Blocks<R>) -> Result<Option<u64>, Fault> {
        loop {
            match &mut self.list {
                BlockList::Single(at) => return Ok(at.take()),
                BlockList::List {
                    links,
                    idx,
                    next,
                    visited,
                } => {
                    if let Some(&at) = links.get(*idx) {
                        *idx += 1;
                        if at == 0 {
                            return bad!("data list: a nil data block link");
                        }
                        return Ok(Some(at));
                    }
                    if *next == 0 {
                        return Ok(None);
                    }
                    let v = std::mem::take(visited);
                    self.list = list_at(blocks, *next, v)?;
                }
            }
        }
    }

    /// Opens the data block at `at`.
    fn start<R: Read + Seek>(
        &mut self,
        blocks: &mut Blocks<R>,
        at: u64,
    ) -> Result<Fragment, Fault> {
        let h = blocks.header(at, &[b"##DT", b"##DZ"], "data list entry")?;
        if &h.id == b"##DT" {
            return Ok(Fragment::Plain {
                pos: h.data_at(),
                end: h.data_at() + h.data_len(),
            });
        }
        let mut z = [0u8; 24];
        if h.data_len() < 24 {
            return bad!("##DZ block at {at:#x}: length {} is too small", h.len);
        }
        blocks.read_at(h.data_at(), &mut z)?;
        let org_type = [z[0], z[1]];
        let zip_type = z[2];
        let param = u32::from_le_bytes([z[4], z[5], z[6], z[7]]);
        let org_len = u64::from_le_bytes([z[8], z[9], z[10], z[11], z[12], z[13], z[14], z[15]]);
        let zip_len = u64::from_le_bytes([z[16], z[17], z[18], z[19], z[20], z[21], z[22], z[23]]);
        if &org_type != b"DT" {
            return bad!(
                "##DZ block at {at:#x}: holds a {:?} block; only DT data is supported here",
                super::blocks::id_text(&org_type)
            );
        }
        if zip_len > h.data_len() - 24 {
            return bad!(
                "##DZ block at {at:#x}: {zip_len} compressed bytes do not fit in its length {}",
                h.len
            );
        }
        if org_len > zip_len.saturating_mul(DEFLATE_MAX_RATIO).saturating_add(64) {
            return bad!(
                "##DZ block at {at:#x}: {zip_len} compressed bytes cannot inflate to {org_len}"
            );
        }
        let pos = h.data_at() + 24;
        match zip_type {
            0 => Ok(Fragment::Deflate {
                inflater: Box::new(Decompress::new(true)),
                pos,
                end: pos + zip_len,
                lo: 0,
                hi: 0,
                expect: org_len,
                at,
                finished: false,
            }),
            1 => {
                if org_len > TRANSPOSED_CAP {
                    return bad!(
                        "##DZ block at {at:#x}: transposed block of {org_len} bytes exceeds this reader's limit ({TRANSPOSED_CAP})"
                    );
                }
                // Both bounded by the checks above (zip_len by the file length).
                self.input.resize(zip_len as usize, 0);
                blocks.read_at(pos, &mut self.input)?;
                self.scratch.resize(org_len as usize, 0);
                inflate_exact(&self.input, &mut self.scratch)
                    .map_err(|e| Fault::Bad(format!("##DZ block at {at:#x}: {e}")))?;
                self.ready.resize(org_len as usize, 0);
                zip::untranspose(&self.scratch, &mut self.ready, param as usize)
                    .map_err(|e| Fault::Bad(format!("##DZ block at {at:#x}: {e}")))?;
                Ok(Fragment::Ready { pos: 0 })
            }
            2..=5 => bad!(
                "##DZ block at {at:#x}: zip type {zip_type} (LZ4/Zstandard, MDF 4.3) is not supported; deflate (0) and transposed deflate (1) are"
            ),
            t => bad!("##DZ block at {at:#x}: unknown zip type {t}"),
        }
    }
}

/// Reads the `##DL` block at `at` and makes it the current list.
fn list_at<R: Read + Seek>(
    blocks: &mut Blocks<R>,
    at: u64,
    mut visited: Visited,
) -> Result<BlockList, Fault> {
    visited.visit(at, "data list")?;
    let dl = blocks.block(at, &[b"##DL"], "data list")?;
    let count = dl.fields().u32(4)? as usize;
    let data_links = dl.links.len().saturating_sub(1);
    if count > data_links {
        return bad!("##DL block at {at:#x}: says {count} data blocks but has {data_links} links");
    }
    Ok(BlockList::List {
        links: dl.links.get(1..1 + count).unwrap_or_default().to_vec(),
        idx: 0,
        next: dl.link(0),
        visited,
    })
}

/// Reads from one block into `out`; 0 when the block is done.
fn read_fragment<R: Read + Seek>(
    f: &mut Fragment,
    blocks: &mut Blocks<R>,
    out: &mut [u8],
    input: &mut Vec<u8>,
    ready: &[u8],
) -> Result<usize, Fault> {
    match f {
        Fragment::Plain { pos, end } => {
            let n = (out.len() as u64).min(*end - *pos) as usize;
            if n == 0 {
                return Ok(0);
            }
            let dst = out.get_mut(..n).unwrap_or_default();
            blocks.read_at(*pos, dst)?;
            *pos += n as u64;
            Ok(n)
        }
        Fragment::Ready { pos } => {
            let src = ready.get(*pos..).unwrap_or_default();
            let n = src.len().min(out.len());
            out.iter_mut().zip(src).for_each(|(d, s)| *d = *s);
            *pos += n;
            Ok(n)
        }
        Fragment::Deflate {
            inflater,
            pos,
            end,
            lo,
            hi,
            expect,
            at,
            finished,
        } => loop {
            if *finished {
                return Ok(0);
            }
            if *lo == *hi && *pos < *end {
                let n = (*end - *pos).min(INPUT_CHUNK as u64) as usize;
                input.resize(n, 0);
                blocks.read_at(*pos, input)?;
                *pos += n as u64;
                *lo = 0;
                *hi = n;
            }
            // Once the announced bytes are out, inflate into a 1-byte probe: the stream must
            // end without producing it.
            let mut probe = [0u8; 1];
            let left = *expect - inflater.total_out();
            let dst = if left == 0 {
                &mut probe[..]
            } else {
                let room = (out.len() as u64).min(left) as usize;
                out.get_mut(..room).unwrap_or_default()
            };
            let (before_in, before_out) = (inflater.total_in(), inflater.total_out());
            let src = input.get(*lo..*hi).unwrap_or_default();
            let status = inflater
                .decompress(src, dst, FlushDecompress::None)
                .map_err(|e| Fault::Bad(format!("##DZ block at {at:#x}: bad deflate data: {e}")))?;
            let consumed = (inflater.total_in() - before_in) as usize;
            let produced = (inflater.total_out() - before_out) as usize;
            *lo += consumed;
            if left == 0 && produced > 0 {
                return bad!(
                    "##DZ block at {at:#x}: inflates to more than the {expect} bytes its header says"
                );
            }
            if matches!(status, Status::StreamEnd) {
                if inflater.total_out() != *expect {
                    return bad!(
                        "##DZ block at {at:#x}: inflates to {} bytes, but its header says {expect}",
                        inflater.total_out()
                    );
                }
                *finished = true;
                return Ok(produced);
            }
            if produced > 0 {
                return Ok(produced);
            }
            if consumed == 0 && (*lo < *hi || *pos >= *end) {
                return bad!(
                    "##DZ block at {at:#x}: deflate data ends after {} of {expect} bytes",
                    inflater.total_out()
                );
            }
        },
    }
}

/// Inflates the zlib stream `src` into exactly `dst.len()` bytes.
fn inflate_exact(src: &[u8], dst: &mut [u8]) -> Result<(), String> {
    let mut d = Decompress::new(true);
    let status = d
        .decompress(src, dst, FlushDecompress::Finish)
        .map_err(|e| format!("bad deflate data: {e}"))?;
    let out = d.total_out();
    if !matches!(status, Status::StreamEnd) {
        if out < dst.len() as u64 {
            return Err(format!(
                "deflate data ends after {out} of {} bytes",
                dst.len()
            ));
        }
        return Err(format!(
            "inflates to more than the {} bytes its header says",
            dst.len()
        ));
    }
    if out != dst.len() as u64 {
        return Err(format!(
            "inflates to {out} bytes, but its header says {}",
            dst.len()
        ));
    }
    Ok(())
}
