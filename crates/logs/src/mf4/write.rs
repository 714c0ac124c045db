//! Writing an MDF 4.10 file that asammdf and other MDF4 tools read: one data group with one
//! channel group; every column a little-endian `f64` channel, `t` the time master channel
//! (cn_type 2, cn_sync_type 1), the others with an invalidation bit that marks missing
//! (non-finite) samples, whose value is written as `NaN`. Records stream into data blocks of
//! about 4 MiB (`##DT`, or `##DZ` when compressed) listed at the end by a `##DL` (under a
//! `##HL` when compressed); closing the file patches the record count and the data link.
//! The bytes depend on the rows only (the file's start time is 0), so runs are reproducible.

use super::zip;
use crate::{LogError, RowSink};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// How data blocks are stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Compression {
    /// `##DT` blocks.
    #[default]
    None,
    /// `##DZ` blocks, zip type 0 (deflate).
    Deflate,
    /// `##DZ` blocks, zip type 1 (transposition, then deflate).
    TransposedDeflate,
}

/// Options of [`Mf4Sink`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mf4Options {
    /// Data block storage.
    pub compression: Compression,
    /// Target size of one data block in bytes (rounded down to whole records, at least one).
    pub block_bytes: usize,
}

impl Default for Mf4Options {
    fn default() -> Self {
        Mf4Options {
            compression: Compression::None,
            block_bytes: 4 << 20,
        }
    }
}

/// The unit of a channel of spec/channels.md, written into the file for MDF4 tools.
fn unit_of(name: &str) -> &'static str {
    match name {
        "t" => "s",
        "ax" | "ay" => "m/s^2",
        "vx" | "vx_gps" => "m/s",
        "yaw_rate" | "omega_r" => "rad/s",
        n if n.starts_with("omega_") => "rad/s",
        "steer" | "theta" => "rad",
        n if n.starts_with("torque_cmd_") => "N*m",
        "ia" | "ib" => "A",
        "vd" | "vq" => "V",
        _ => "",
    }
}

const ID_AT: u64 = 0;
const HD_AT: u64 = 64;
const HD_LEN: u64 = 24 + 6 * 8 + 32;
const FH_LEN: u64 = 24 + 2 * 8 + 16;
const DG_LEN: u64 = 24 + 4 * 8 + 8;
const CG_LEN: u64 = 24 + 6 * 8 + 32;
const CN_LEN: u64 = 24 + 8 * 8 + 72;
const DZ_HEAD: u64 = 24 + 24;

/// An MDF4 log being written.
pub struct Mf4Sink<W: Write + Seek = BufWriter<File>> {
    path: PathBuf,
    out: W,
    /// Bytes written so far (the next block's offset, before alignment).
    pos: u64,
    opts: Mf4Options,
    /// Index of the master column (no invalidation bit), if any.
    master: Option<usize>,
    /// Invalidation bit position of each column (`None` for the master).
    inval: Vec<Option<usize>>,
    data_bytes: usize,
    record_len: usize,
    block_bytes: usize,
    block: Vec<u8>,
    blocks: Vec<(u64, u64)>,
    rows: u64,
    dg_at: u64,
    cg_at: u64,
    packed: Vec<u8>,
}

impl Mf4Sink {
    /// Creates `path` with `columns` (uncompressed).
    pub fn create(path: &Path, columns: &[&str]) -> Result<Self, LogError> {
        Self::create_with(path, columns, Mf4Options::default())
    }

    /// Creates `path` with `columns` and `opts`.
    pub fn create_with(path: &Path, columns: &[&str], opts: Mf4Options) -> Result<Self, LogError> {
        let file = File::create(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Mf4Sink::new(BufWriter::with_capacity(1 << 16, file), path, columns, opts)
    }
}

/// Appends one block: header, links and data, padded with zeros to a multiple of 8 bytes
/// (the padding is not part of the block's length).
fn block(buf: &mut Vec<u8>, id: &[u8; 4], links: &[u64], data: &[u8]) {
    let len = 24 + 8 * links.len() + data.len();
    buf.extend_from_slice(id);
    buf.extend_from_slice(&[0; 4]);
    buf.extend_from_slice(&(len as u64).to_le_bytes());
    buf.extend_from_slice(&(links.len() as u64).to_le_bytes());
    for l in links {
        buf.extend_from_slice(&l.to_le_bytes());
    }
    buf.extend_from_slice(data);
    buf.resize(buf.len().next_multiple_of(8), 0);
}

/// Length of a `##TX`/`##MD` block holding `text`, NUL-terminated and padded to 8 bytes.
fn text_len(text: &str) -> u64 {
    24 + (text.len() as u64 + 1).next_multiple_of(8)
}

fn text_block(buf: &mut Vec<u8>, id: &[u8; 4], text: &str) {
    let mut data = text.as_bytes().to_vec();
    data.resize((text.len() + 1).next_multiple_of(8), 0);
    block(buf, id, &[], &data);
}

impl<W: Write + Seek> Mf4Sink<W> {
    /// Writes the file's metadata for `columns` into `out` (positioned at its start); `path`
    /// names the file in errors.
    pub fn new(out: W, path: &Path, columns: &[&str], opts: Mf4Options) -> Result<Self, LogError> {
        let master = columns.iter().position(|c| *c == "t");
        let mut next_bit = 0;
        let inval: Vec<Option<usize>> = (0..columns.len())
            .map(|i| {
                (Some(i) != master).then(|| {
                    next_bit += 1;
                    next_bit - 1
                })
            })
            .collect();
        let inval_bytes = next_bit.div_ceil(8);
        let data_bytes = 8 * columns.len();
        let record_len = data_bytes + inval_bytes;
        let block_bytes = (opts.block_bytes / record_len.max(1)).max(1) * record_len.max(1);

        // Layout: ID, HD, FH, MD, DG, CG, then per channel CN, TX name, TX unit.
        let comment = format!(
            "<FHcomment><TX>written by wheeldiag</TX><tool_id>wheeldiag</tool_id><tool_vendor>wheeldiag</tool_vendor><tool_version>{}</tool_version></FHcomment>",
            env!("CARGO_PKG_VERSION")
        );
        let fh_at = HD_AT + HD_LEN;
        let md_at = fh_at + FH_LEN;
        let dg_at = md_at + text_len(&comment);
        let cg_at = dg_at + DG_LEN;
        let mut at = cg_at + CG_LEN;
        let mut cn_at = Vec::with_capacity(columns.len());
        for c in columns {
            let name_at = at + CN_LEN;
            let unit_at = name_at + text_len(c);
            cn_at.push((at, name_at, unit_at));
            at = unit_at + text_len(unit_of(c));
        }

        let mut buf = Vec::with_capacity(at as usize);
        let mut id = Vec::with_capacity(64);
        id.extend_from_slice(b"MDF     4.10    wheeldia");
        id.extend_from_slice(&[0; 4]);
        id.extend_from_slice(&410u16.to_le_bytes());
        id.resize(64, 0);
        buf.extend_from_slice(&id);
        // HD: dg, fh, ch, at, ev, md; start time 0 ns, offsets 0, flags 0, angle and distance 0.
        block(&mut buf, b"##HD", &[dg_at, fh_at, 0, 0, 0, 0], &[0; 32]);
        block(&mut buf, b"##FH", &[0, md_at], &[0; 16]);
        text_block(&mut buf, b"##MD", &comment);
        block(&mut buf, b"##DG", &[0, cg_at, 0, 0], &[0; 8]);
        let mut cg = Vec::with_capacity(32);
        cg.extend_from_slice(&0u64.to_le_bytes()); // record id
        cg.extend_from_slice(&0u64.to_le_bytes()); // cycle count, patched at finish
        cg.extend_from_slice(&0u16.to_le_bytes()); // flags
        cg.extend_from_slice(&0u16.to_le_bytes()); // path separator
        cg.extend_from_slice(&[0; 4]);
        cg.extend_from_slice(&(data_bytes as u32).to_le_bytes());
        cg.extend_from_slice(&(inval_bytes as u32).to_le_bytes());
        let first_cn = cn_at.first().map_or(0, |c| c.0);
        block(&mut buf, b"##CG", &[0, first_cn, 0, 0, 0, 0], &cg);
        for (i, (c, &(_, name_at, unit_at))) in columns.iter().zip(&cn_at).enumerate() {
            let next = cn_at.get(i + 1).map_or(0, |n| n.0);
            let is_master = Some(i) == master;
            let mut cn = Vec::with_capacity(72);
            cn.push(if is_master { 2 } else { 0 }); // cn_type: master or fixed-length
            cn.push(if is_master { 1 } else { 0 }); // cn_sync_type: time
            cn.push(4); // float, little endian
            cn.push(0); // bit offset
            cn.extend_from_slice(&(8 * i as u32).to_le_bytes());
            cn.extend_from_slice(&64u32.to_le_bytes());
            let flags: u32 = if inval.get(i).copied().flatten().is_some() {
                2
            } else {
                0
            };
            cn.extend_from_slice(&flags.to_le_bytes());
            let bit = inval.get(i).copied().flatten().unwrap_or(0) as u32;
            cn.extend_from_slice(&bit.to_le_bytes());
            cn.extend_from_slice(&[0, 0, 0, 0]); // precision, reserved, attachment count
            cn.resize(72, 0); // value range and limits (flags say they are not valid)
            block(
                &mut buf,
                b"##CN",
                &[next, 0, name_at, 0, 0, 0, unit_at, 0],
                &cn,
            );
            debug_assert_eq!(buf.len() as u64, name_at);
            text_block(&mut buf, b"##TX", c);
            text_block(&mut buf, b"##TX", unit_of(c));
        }
        let mut out = out;
        let io = |source| LogError::Io {
            path: path.to_path_buf(),
            source,
        };
        out.seek(SeekFrom::Start(ID_AT)).map_err(io)?;
        out.write_all(&buf).map_err(io)?;
        Ok(Mf4Sink {
            path: path.to_path_buf(),
            out,
            pos: buf.len() as u64,
            opts,
            master,
            inval,
            data_bytes,
            record_len,
            block_bytes,
            block: Vec::with_capacity(block_bytes),
            blocks: Vec::new(),
            rows: 0,
            dg_at,
            cg_at,
            packed: Vec::new(),
        })
    }

    fn io(&self) -> impl Fn(std::io::Error) -> LogError + '_ {
        |source| LogError::Io {
            path: self.path.clone(),
            source,
        }
    }

    /// Test hook: data blocks of exactly `bytes` bytes, records split across blocks (valid
    /// MDF4, which real loggers write, but not what this writer does by default).
    #[cfg(test)]
    pub(super) fn split_every(mut self, bytes: usize) -> Self {
        self.block_bytes = bytes.max(1);
        self
    }

    /// Writes the first `n` buffered bytes as one data block.
    fn flush_block(&mut self, n: usize) -> Result<(), LogError> {
        let n = n.min(self.block.len());
        if n == 0 {
            return Ok(());
        }
        let org_len = n as u64;
        let data = self.block.get(..n).unwrap_or_default();
        let mut head = Vec::with_capacity(DZ_HEAD as usize);
        let at = self.pos;
        let payload: &[u8] = match self.opts.compression {
            Compression::None => {
                head.extend_from_slice(b"##DT\0\0\0\0");
                head.extend_from_slice(&(24 + org_len).to_le_bytes());
                head.extend_from_slice(&0u64.to_le_bytes());
                data
            }
            c => {
                let (zip_type, param) = match c {
                    Compression::TransposedDeflate => {
                        zip::transpose(data, &mut self.packed, self.record_len);
                        (1u8, self.record_len as u32)
                    }
                    _ => {
                        self.packed.clear();
                        self.packed.extend_from_slice(data);
                        (0u8, 0)
                    }
                };
                self.packed = zip::deflate(&self.packed).map_err(self.io())?;
                head.extend_from_slice(b"##DZ\0\0\0\0");
                head.extend_from_slice(&(DZ_HEAD + self.packed.len() as u64).to_le_bytes());
                head.extend_from_slice(&0u64.to_le_bytes());
                head.extend_from_slice(b"DT");
                head.push(zip_type);
                head.push(0);
                head.extend_from_slice(&param.to_le_bytes());
                head.extend_from_slice(&org_len.to_le_bytes());
                head.extend_from_slice(&(self.packed.len() as u64).to_le_bytes());
                &self.packed
            }
        };
        let len = head.len() + payload.len();
        let pad = len.next_multiple_of(8) - len;
        self.out
            .write_all(&head)
            .and_then(|()| self.out.write_all(payload))
            .and_then(|()| self.out.write_all(&[0u8; 8][..pad]))
            .map_err(|source| LogError::Io {
                path: self.path.clone(),
                source,
            })?;
        self.pos += (len + pad) as u64;
        self.blocks.push((at, org_len));
        self.block.copy_within(n.., 0);
        self.block.truncate(self.block.len() - n);
        Ok(())
    }

    /// Writes the remaining records and the data list, patches the record count and the data
    /// link, and returns the writer.
    pub fn finish_into(mut self) -> Result<W, LogError> {
        self.flush_block(self.block.len())?;
        let compressed = self.opts.compression != Compression::None;
        let data_link = match self.blocks.as_slice() {
            [] => 0,
            [(at, _)] => *at,
            many => {
                let mut tail = Vec::new();
                let dl_at = self.pos;
                let mut links = vec![0u64];
                links.extend(many.iter().map(|b| b.0));
                let mut data = vec![1u8, 0, 0, 0]; // equal length
                data.extend_from_slice(&(many.len() as u32).to_le_bytes());
                data.extend_from_slice(&many.first().map_or(0, |b| b.1).to_le_bytes());
                block(&mut tail, b"##DL", &links, &data);
                let mut link = dl_at;
                if compressed {
                    link = dl_at + tail.len() as u64;
                    let zip_type =
                        u8::from(self.opts.compression == Compression::TransposedDeflate);
                    block(
                        &mut tail,
                        b"##HL",
                        &[dl_at],
                        &[1, 0, zip_type, 0, 0, 0, 0, 0],
                    );
                }
                self.out.write_all(&tail).map_err(self.io())?;
                self.pos += tail.len() as u64;
                link
            }
        };
        let (dg_at, cg_at, rows) = (self.dg_at, self.cg_at, self.rows);
        let patch = |out: &mut W| -> std::io::Result<()> {
            out.seek(SeekFrom::Start(dg_at + 24 + 16))?;
            out.write_all(&data_link.to_le_bytes())?;
            out.seek(SeekFrom::Start(cg_at + 24 + 48 + 8))?;
            out.write_all(&rows.to_le_bytes())?;
            out.seek(SeekFrom::End(0))?;
            out.flush()
        };
        patch(&mut self.out).map_err(self.io())?;
        Ok(self.out)
    }
}

impl<W: Write + Seek> RowSink for Mf4Sink<W> {
    fn write_row(&mut self, row: &[f64]) -> Result<(), LogError> {
        if row.len() != self.inval.len() {
            return Err(LogError::Malformed {
                path: self.path.clone(),
                reason: format!(
                    "row of {} values for {} channels",
                    row.len(),
                    self.inval.len()
                ),
            });
        }
        let start = self.block.len();
        self.block.resize(start + self.record_len, 0);
        let rec = self.block.get_mut(start..).unwrap_or_default();
        let (values, inval) = rec.split_at_mut(self.data_bytes);
        for (i, ((v, dst), bit)) in row
            .iter()
            .zip(values.chunks_exact_mut(8))
            .zip(&self.inval)
            .enumerate()
        {
            let missing = !v.is_finite() && Some(i) != self.master;
            let value = if missing { f64::NAN } else { *v };
            dst.copy_from_slice(&value.to_le_bytes());
            if let (true, Some(bit)) = (missing, bit)
                && let Some(b) = inval.get_mut(bit / 8)
            {
                *b |= 1 << (bit % 8);
            }
        }
        self.rows += 1;
        while self.block.len() >= self.block_bytes {
            self.flush_block(self.block_bytes)?;
        }
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<(), LogError> {
        self.finish_into().map(|_| ())
    }
}
