//! What an MDF4 file holds: every channel group of every data group (ASAM MDF 4.1.1 sections
//! 6.13-6.18), each with its record layout, its channels and its master channel, found by its
//! type (cn_type 2 master or 3 virtual master) and not by its name. Loggers write one channel
//! group per raster or bus message, each with its own master; asammdf names every master
//! `time`.
//!
//! Structural damage (a link outside the file, a block too short, a channel outside its
//! record) is a [`Fault`]; what this reader does not decode (a VLSD channel group, an unsorted
//! data group, a master that is not a time) is noted in the group
//! ([`GroupInfo::unreadable`], [`GroupInfo::master`]) and only refused when a channel of that
//! group is asked for.

use super::blocks::{Block, Blocks, Fault, ID_LEN, Visited, bad};
use super::decode::{Conversion, Decoder, Raw, raw_layout};
use std::io::{Read, Seek};

/// Largest record accepted (records of real loggers are bytes to kilobytes).
const RECORD_CAP: u64 = 16 << 20;
/// Largest number of channels read from one file (CANape files hold thousands).
const CHANNEL_CAP: usize = 1 << 20;

/// The record layout of a channel group.
#[derive(Clone, Debug)]
pub(super) struct RecordLayout {
    /// Bytes per record, record id included.
    pub len: usize,
    /// Record id: its bytes at the start of each record and its value (sorted groups only).
    pub id: Option<(usize, u64)>,
    /// Records announced (cg_cycle_count).
    pub rows: u64,
    /// The data group's data link.
    pub data: u64,
}

/// One channel.
#[derive(Clone, Debug)]
pub(super) struct ChannelInfo {
    /// cn_tx_name.
    pub name: String,
    /// How to decode it, or why this reader does not.
    pub decoder: Result<Decoder, String>,
    /// cn_type 2 or 3.
    pub is_master: bool,
    /// cn_sync_type (1 = time).
    pub sync_type: u8,
}

/// One channel group.
#[derive(Clone, Debug)]
pub(super) struct GroupInfo {
    /// 1-based, in file order (data groups, then their channel groups), for messages.
    pub number: usize,
    /// cg_tx_acq_name, if any.
    pub acq_name: String,
    pub layout: RecordLayout,
    /// Why its records cannot be read, if so.
    pub unreadable: Option<String>,
    pub channels: Vec<ChannelInfo>,
    /// The index in `channels` of its time master; `Err` says why it has none.
    pub master: Result<usize, String>,
}

impl GroupInfo {
    /// "channel group 3 (`GPS`)", for messages.
    pub fn label(&self) -> String {
        if self.acq_name.is_empty() {
            format!("channel group {}", self.number)
        } else {
            format!("channel group {} ({:?})", self.number, self.acq_name)
        }
    }

    /// The group holds records this reader can read, with a time master.
    pub fn usable(&self) -> Result<usize, String> {
        if let Some(why) = &self.unreadable {
            return Err(format!("{}: {why}", self.label()));
        }
        self.master
            .clone()
            .map_err(|why| format!("{}: {why}", self.label()))
    }
}

/// The file's channel groups.
pub(super) struct Catalog {
    pub groups: Vec<GroupInfo>,
}

/// Reads the identification block, the header block and every channel group's metadata.
pub(super) fn read<R: Read + Seek>(blocks: &mut Blocks<R>) -> Result<Catalog, Fault> {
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
    let mut groups = Vec::new();
    let mut channels = 0usize;
    let mut dgs = Visited::default();
    let mut at = hd.link(0);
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
        let shared = in_dg.len();
        for cg in in_dg {
            let number = groups.len() + 1;
            let g = group(blocks, &cg, number, rec_id_len, dg.link(2), shared, version)?;
            channels += g.channels.len();
            if channels > CHANNEL_CAP {
                return bad!("more than {CHANNEL_CAP} channels: beyond this reader's limit");
            }
            groups.push(g);
        }
    }
    if groups.is_empty() {
        return bad!("no channel group: the file holds no log");
    }
    Ok(Catalog { groups })
}

/// Sizes of a record's parts.
struct Record {
    id_len: u64,
    data_bytes: u64,
    inval_bytes: u64,
}

/// Reads one channel group `cg` of a data group with record ids of `rec_id_len` bytes, data at
/// `data`, shared by `shared` channel groups.
fn group<R: Read + Seek>(
    blocks: &mut Blocks<R>,
    cg: &Block,
    number: usize,
    rec_id_len: u8,
    data: u64,
    shared: usize,
    version: u16,
) -> Result<GroupInfo, Fault> {
    let f = cg.fields();
    let record_id = f.u64(0)?;
    let rows = f.u64(8)?;
    let cg_flags = f.u16(16)?;
    let data_bytes = u64::from(f.u32(24)?);
    let inval_bytes = u64::from(f.u32(28)?);
    let acq_name = blocks.text(cg.link(2), "channel group name")?;
    let mut unreadable = None;
    if cg_flags & 1 != 0 {
        unreadable = Some("holds the variable-length data of another group's channel".into());
    } else if version >= 420 && cg_flags & 8 != 0 {
        unreadable = Some("takes its master from another channel group (MDF 4.2 remote master), which this reader does not support".into());
    } else if shared > 1 {
        unreadable = Some(format!(
            "unsorted data group ({shared} channel groups share its records): sort the file first (asammdf: MDF(path).save(out))"
        ));
    }
    let id = match rec_id_len {
        0 => None,
        1 | 2 | 4 | 8 => Some((usize::from(rec_id_len), record_id)),
        n => return bad!("record id of {n} bytes (1, 2, 4 or 8 allowed)"),
    };
    let id_len = u64::from(rec_id_len);
    let len = id_len + data_bytes + inval_bytes;
    if unreadable.is_none() {
        if len > RECORD_CAP {
            return bad!(
                "channel group {number}: records of {len} bytes exceed this reader's limit ({RECORD_CAP})"
            );
        }
        if len == 0 && rows > 0 {
            return bad!("channel group {number}: {rows} records of 0 bytes");
        }
    }
    let record = Record {
        id_len,
        data_bytes,
        inval_bytes,
    };
    let mut channels = Vec::new();
    let mut visited = Visited::default();
    let mut at = cg.link(1);
    while at != 0 {
        visited.visit(at, "channel list")?;
        let cn = blocks.block(at, &[b"##CN"], "channel list")?;
        at = cn.link(0);
        let name = blocks.text(cn.link(2), "channel name")?;
        let f = cn.fields();
        let cn_type = f.u8(0)?;
        let sync_type = f.u8(1)?;
        let decoder = if unreadable.is_some() {
            Err("its channel group is not read".to_string())
        } else {
            channel(blocks, &cn, &record)?
        };
        channels.push(ChannelInfo {
            name,
            decoder,
            is_master: matches!(cn_type, 2 | 3),
            sync_type,
        });
        if channels.len() > CHANNEL_CAP {
            return bad!("more than {CHANNEL_CAP} channels: beyond this reader's limit");
        }
    }
    let master = master_of(&channels);
    Ok(GroupInfo {
        number,
        acq_name,
        // Bounded by RECORD_CAP (or unreadable).
        layout: RecordLayout {
            len: len.min(RECORD_CAP) as usize,
            id,
            rows,
            data,
        },
        unreadable,
        channels,
        master,
    })
}

/// The group's time master: its one channel of cn_type 2 or 3, with cn_sync_type 1 (time).
fn master_of(channels: &[ChannelInfo]) -> Result<usize, String> {
    let masters: Vec<usize> = channels
        .iter()
        .enumerate()
        .filter(|(_, c)| c.is_master)
        .map(|(i, _)| i)
        .collect();
    let (&[i], Some(m)) = (
        masters.as_slice(),
        masters.first().and_then(|&i| channels.get(i)),
    ) else {
        return Err(if masters.is_empty() {
            "no master channel (cn_type 2 or 3)".into()
        } else {
            format!("{} master channels", masters.len())
        });
    };
    let name = &m.name;
    match (m.sync_type, &m.decoder) {
        (1, Ok(_)) => Ok(i),
        (1, Err(why)) => Err(format!("its master `{name}` cannot be decoded: {why}")),
        (2, _) => Err(format!(
            "its master `{name}` is an angle, not a time (cn_sync_type 2)"
        )),
        (3, _) => Err(format!(
            "its master `{name}` is a distance, not a time (cn_sync_type 3)"
        )),
        (4, _) => Err(format!(
            "its master `{name}` is an index, not a time (cn_sync_type 4)"
        )),
        (s, _) => Err(format!(
            "its master `{name}` has sync type {s}, not a time (1)"
        )),
    }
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
        1 => return Ok(Err("variable-length signal data (VLSD), skipped".into())),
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
    match conversion(blocks, cn.link(4), 0)? {
        Ok(c) => d.conversion = c,
        Err(why) => return Ok(Err(why)),
    }
    Ok(Ok(d))
}

/// The conversion of the `##CC` block at `at` (nil: identity); `Ok(Err(why))` if it does not
/// give a number. `depth` counts nested conversions (the default of a value-to-text table).
fn conversion<R: Read + Seek>(
    blocks: &mut Blocks<R>,
    at: u64,
    depth: u8,
) -> Result<Result<Conversion, String>, Fault> {
    if at == 0 {
        return Ok(Ok(Conversion::Identity));
    }
    let cc = blocks.block(at, &[b"##CC"], "channel conversion")?;
    let f = cc.fields();
    let cc_type = f.u8(0)?;
    let val_count = usize::from(f.u16(6)?);
    let vals = (0..val_count)
        .map(|i| f.f64(24 + 8 * i))
        .collect::<Result<Vec<f64>, Fault>>()?;
    // Value-to-text (7), value-range-to-text (8) and bit-field-text (11, MDF 4.2) tables name
    // the raw values of an enum: the channel reads as its numeric code. A value outside a
    // value-to-text table goes through the table's default conversion when that is a `##CC`
    // (cc_ref links: 4 fixed links, then the texts, the default last).
    if matches!(cc_type, 7 | 8 | 11) {
        let default_at = if cc_type == 7 {
            cc.links.get(4 + val_count).copied().unwrap_or(0)
        } else {
            0
        };
        let fallback = if default_at != 0 && depth == 0 {
            let h = blocks.header(
                default_at,
                &[b"##TX", b"##MD", b"##CC"],
                "conversion default",
            )?;
            if &h.id == b"##CC" {
                match conversion(blocks, default_at, depth + 1)? {
                    Ok(c) => Some(Box::new(c)),
                    Err(why) => return Ok(Err(format!("value-to-text default: {why}"))),
                }
            } else {
                None
            }
        } else {
            None
        };
        return Ok(Ok(Conversion::Codes {
            keys: if cc_type == 7 { vals } else { Vec::new() },
            fallback,
        }));
    }
    Ok(Conversion::from_cc(cc_type, &vals)
        .ok_or_else(|| format!("conversion type {cc_type} is not numeric")))
}
