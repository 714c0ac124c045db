//! Reading an MDF4 file as a row stream: the identification block, the header block's data
//! group list, the one channel group holding the log's records (sorted; a record id is skipped
//! and checked), its numeric channels (names from `##TX`), then the records, decoded straight
//! from a buffer refilled block by block.

use super::blocks::{Block, Blocks, Fault, ID_LEN, Visited, bad};
use super::data::DataStream;
use super::decode::{Conversion, Decoder, Raw, raw_layout};
use crate::{LogError, RowSource};
use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::{Path, PathBuf};

/// Record bytes buffered at a time.
const CHUNK: usize = 256 << 10;
/// Largest record accepted (records of real loggers are bytes to kilobytes).
const RECORD_CAP: u64 = 16 << 20;

/// An MDF4 log being read, one record at a time.
pub struct Mf4Source<R = BufReader<File>> {
    path: PathBuf,
    blocks: Blocks<R>,
    stream: DataStream,
    columns: Vec<String>,
    decoders: Vec<Decoder>,
    skipped: Vec<(String, String)>,
    record_len: usize,
    record_id: Option<(usize, u64)>,
    rows: u64,
    index: u64,
    buf: Vec<u8>,
    lo: usize,
    hi: usize,
}

impl Mf4Source {
    /// Opens `path` and reads its channel list.
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let file = File::open(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_reader(BufReader::with_capacity(1 << 16, file), path)
    }
}

impl<R: Read + Seek> Mf4Source<R> {
    /// Reads the MDF4 file in `reader` (whole file, from offset 0); `path` names it in errors.
    pub fn from_reader(reader: R, path: &Path) -> Result<Self, LogError> {
        let fault = |f: Fault| match f {
            Fault::Bad(reason) => LogError::Malformed {
                path: path.to_path_buf(),
                reason,
            },
            Fault::Io(source) => LogError::Io {
                path: path.to_path_buf(),
                source,
            },
        };
        let mut blocks = Blocks::new(reader).map_err(fault)?;
        let layout = layout(&mut blocks).map_err(fault)?;
        let stream = DataStream::new(&mut blocks, layout.data).map_err(fault)?;
        Ok(Mf4Source {
            path: path.to_path_buf(),
            blocks,
            stream,
            columns: layout.columns,
            decoders: layout.decoders,
            skipped: layout.skipped,
            record_len: layout.record_len,
            record_id: layout.record_id,
            rows: layout.rows,
            index: 0,
            buf: Vec::new(),
            lo: 0,
            hi: 0,
        })
    }

    /// Channels of the group that are not numbers this reader decodes (strings, byte arrays,
    /// text conversions, ...), with the reason; they are not among [`RowSource::columns`].
    pub fn skipped(&self) -> &[(String, String)] {
        &self.skipped
    }

    fn malformed(&self, reason: String) -> LogError {
        LogError::Malformed {
            path: self.path.clone(),
            reason,
        }
    }

    /// Makes at least one record available in `buf[lo..hi]`; `false` if the data ends first.
    fn refill(&mut self) -> Result<bool, LogError> {
        let need = self.record_len;
        if self.buf.is_empty() {
            self.buf = vec![0; CHUNK.max(2 * need)];
        }
        self.buf.copy_within(self.lo..self.hi, 0);
        self.hi -= self.lo;
        self.lo = 0;
        while self.hi < need {
            let dst = self.buf.get_mut(self.hi..).unwrap_or_default();
            let n = self
                .stream
                .read(&mut self.blocks, dst)
                .map_err(|f| match f {
                    Fault::Bad(reason) => LogError::Malformed {
                        path: self.path.clone(),
                        reason,
                    },
                    Fault::Io(source) => LogError::Io {
                        path: self.path.clone(),
                        source,
                    },
                })?;
            if n == 0 {
                return Ok(false);
            }
            self.hi += n;
        }
        Ok(true)
    }
}

impl<R: Read + Seek + Send> RowSource for Mf4Source<R> {
    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn next_row(&mut self, row: &mut [f64]) -> Result<bool, LogError> {
        if self.index >= self.rows {
            return Ok(false);
        }
        if self.hi - self.lo < self.record_len && !self.refill()? {
            return Err(self.malformed(format!(
                "data ends after {} of the {} records the channel group announces{}",
                self.index,
                self.rows,
                if self.hi > self.lo {
                    format!(" (and {} bytes of a partial record)", self.hi - self.lo)
                } else {
                    String::new()
                }
            )));
        }
        let rec = self
            .buf
            .get(self.lo..self.lo + self.record_len)
            .unwrap_or_default();
        if let Some((len, id)) = self.record_id {
            let got = rec
                .iter()
                .take(len)
                .rev()
                .fold(0u64, |acc, &b| (acc << 8) | u64::from(b));
            if got != id {
                return Err(self.malformed(format!(
                    "record {}: record id {got}, expected {id} (unsorted data groups are not supported)",
                    self.index + 1
                )));
            }
        }
        let mut slots = row.iter_mut();
        for (slot, d) in slots.by_ref().zip(&self.decoders) {
            let v = d.decode(rec, self.index);
            // An infinity (a float channel, a conversion's division by zero) is no measurement.
            *slot = if v.is_finite() { v } else { f64::NAN };
        }
        slots.for_each(|s| *s = f64::NAN);
        self.lo += self.record_len;
        self.index += 1;
        Ok(true)
    }

    fn rows_hint(&self) -> Option<u64> {
        Some(self.rows)
    }

    fn path(&self) -> &Path {
        &self.path
    }
}

/// What the metadata says about the log's records.
struct Layout {
    columns: Vec<String>,
    decoders: Vec<Decoder>,
    skipped: Vec<(String, String)>,
    record_len: usize,
    record_id: Option<(usize, u64)>,
    rows: u64,
    data: u64,
}

/// A channel group and the data group holding it.
struct Group {
    cg: Block,
    rec_id_len: u8,
    data: u64,
    groups_in_dg: usize,
}

/// Reads the identification and header blocks and the channel group of the log.
fn layout<R: Read + Seek>(blocks: &mut Blocks<R>) -> Result<Layout, Fault> {
    let mut id = [0u8; ID_LEN as usize];
    blocks.read_at(0, &mut id).map_err(|_| {
        Fault::Bad(format!(
            "{} bytes: too short for an MDF file",
            blocks.file_len
        ))
    })?;
    match id.get(..8) {
        Some(b"MDF     ") => {}
        Some(b"UnFinMF ") => {
            return bad!("unfinalised MDF file (the logger did not close it); finalise it first");
        }
        _ => return bad!("not an MDF file (no \"MDF\" identification at offset 0)"),
    }
    let version = u16::from_le_bytes([id[28], id[29]]);
    if !(400..500).contains(&version) {
        return bad!("MDF version {version}: only MDF 4.x is supported");
    }
    let hd = blocks.block(ID_LEN, &[b"##HD"], "header block")?;
    let group = log_group(blocks, hd.link(0))?;
    let cg = &group.cg;
    let f = cg.fields();
    let record_id = f.u64(0)?;
    let rows = f.u64(8)?;
    let cg_flags = f.u16(16)?;
    let data_bytes = u64::from(f.u32(24)?);
    let inval_bytes = u64::from(f.u32(28)?);
    if cg_flags & 1 != 0 {
        return bad!("the channel group holds variable-length signal data only");
    }
    let rec_id_len = u64::from(group.rec_id_len);
    let record_len = rec_id_len + data_bytes + inval_bytes;
    if record_len > RECORD_CAP {
        return bad!("records of {record_len} bytes exceed this reader's limit ({RECORD_CAP})");
    }
    if record_len == 0 && rows > 0 {
        return bad!("{rows} records of 0 bytes");
    }
    if group.groups_in_dg > 1 {
        return bad!(
            "unsorted data group ({} channel groups share its records): sort the file first (asammdf: MDF(path).save(out))",
            group.groups_in_dg
        );
    }
    let record_id = match group.rec_id_len {
        0 => None,
        1 | 2 | 4 | 8 => Some((usize::from(group.rec_id_len), record_id)),
        n => return bad!("record id of {n} bytes (1, 2, 4 or 8 allowed)"),
    };
    let mut columns = Vec::new();
    let mut decoders = Vec::new();
    let mut skipped = Vec::new();
    let mut visited = Visited::default();
    let mut at = cg.link(1);
    let record = Record {
        id_len: rec_id_len,
        data_bytes,
        inval_bytes,
    };
    while at != 0 {
        visited.visit(at, "channel list")?;
        let cn = blocks.block(at, &[b"##CN"], "channel list")?;
        at = cn.link(0);
        let name = blocks.text(cn.link(2), "channel name")?;
        match channel(blocks, &cn, &record)? {
            Ok(d) => {
                columns.push(name);
                decoders.push(d);
            }
            Err(why) => skipped.push((name, why)),
        }
    }
    Ok(Layout {
        columns,
        decoders,
        skipped,
        // Bounded by RECORD_CAP.
        record_len: record_len as usize,
        record_id,
        rows,
        data: group.data,
    })
}

/// Walks the data groups and picks the channel group of the log: the only one, or the only
/// one with records.
fn log_group<R: Read + Seek>(blocks: &mut Blocks<R>, first: u64) -> Result<Group, Fault> {
    let mut found: Vec<Group> = Vec::new();
    let mut dgs = Visited::default();
    let mut at = first;
    while at != 0 {
        dgs.visit(at, "data group list")?;
        let dg = blocks.block(at, &[b"##DG"], "data group list")?;
        at = dg.link(0);
        let rec_id_len = dg.fields().u8(0)?;
        let mut cgs = Visited::default();
        let mut cg_at = dg.link(1);
        let mut in_dg = Vec::new();
        while cg_at != 0 {
            cgs.visit(cg_at, "channel group list")?;
            let cg = blocks.block(cg_at, &[b"##CG"], "channel group list")?;
            cg_at = cg.link(0);
            in_dg.push(cg);
        }
        let n = in_dg.len();
        found.extend(in_dg.into_iter().map(|cg| Group {
            cg,
            rec_id_len,
            data: dg.link(2),
            groups_in_dg: n,
        }));
    }
    let with_rows = |g: &Group| g.cg.fields().u64(8).is_ok_and(|r| r > 0);
    let mut candidates: Vec<usize> = (0..found.len())
        .filter(|&i| found.get(i).is_some_and(with_rows))
        .collect();
    if candidates.is_empty() {
        candidates = (0..found.len()).collect();
    }
    match candidates.as_slice() {
        [] => bad!("no channel group: the file holds no log"),
        [i] => Ok(found.swap_remove(*i)),
        many => bad!(
            "{} channel groups hold records; wheeldiag reads one log (one channel group) per file",
            many.len()
        ),
    }
}

/// Sizes of a record's parts.
struct Record {
    id_len: u64,
    data_bytes: u64,
    inval_bytes: u64,
}

/// The decoder of channel `cn`, `Ok(Err(why))` if it is not a number this reader decodes.
fn channel<R: Read + Seek>(
    blocks: &mut Blocks<R>,
    cn: &Block,
    record: &Record,
) -> Result<Result<Decoder, String>, Fault> {
    let f = cn.fields();
    let cn_type = f.u8(0)?;
    let data_type = f.u8(2)?;
    let bit_offset = f.u8(3)?;
    let byte_offset = u64::from(f.u32(4)?);
    let bit_count = f.u32(8)?;
    let flags = f.u32(12)?;
    let inval_pos = u64::from(f.u32(16)?);
    let at = cn.header.at;
    if cn.link(1) != 0 {
        return Ok(Err("composed channel (structure or array)".into()));
    }
    let raw = match cn_type {
        0 | 2 => match raw_layout(data_type, bit_offset, bit_count) {
            Ok(r) => r,
            Err(why) => return Ok(Err(why)),
        },
        3 | 6 => Raw::Index,
        1 => return Ok(Err("variable-length signal data".into())),
        t => return Ok(Err(format!("channel type {t}"))),
    };
    let offset = record.id_len + byte_offset;
    let mut d = Decoder {
        // Bounded by the record length check below.
        offset: offset as usize,
        raw,
        conversion: Conversion::Identity,
        invalid: None,
        all_invalid: flags & 1 != 0,
    };
    if raw != Raw::Index && byte_offset + d.width() as u64 > record.data_bytes {
        return bad!(
            "channel at {at:#x}: bytes {byte_offset}..{} lie outside the record's {} data bytes",
            byte_offset + d.width() as u64,
            record.data_bytes
        );
    }
    if flags & 2 != 0 {
        if inval_pos / 8 >= record.inval_bytes {
            return bad!(
                "channel at {at:#x}: invalidation bit {inval_pos} lies outside the record's {} invalidation bytes",
                record.inval_bytes
            );
        }
        d.invalid = Some((
            (record.id_len + record.data_bytes + inval_pos / 8) as usize,
            1u8 << (inval_pos % 8),
        ));
    }
    let cc_at = cn.link(4);
    if cc_at != 0 {
        let cc = blocks.block(cc_at, &[b"##CC"], "channel conversion")?;
        let f = cc.fields();
        let cc_type = f.u8(0)?;
        let val_count = usize::from(f.u16(6)?);
        let vals = (0..val_count)
            .map(|i| f.f64(24 + 8 * i))
            .collect::<Result<Vec<f64>, Fault>>()?;
        match Conversion::from_cc(cc_type, &vals) {
            Some(c) => d.conversion = c,
            None => return Ok(Err(format!("conversion type {cc_type} is not numeric"))),
        }
    }
    Ok(Ok(d))
}
