//! Reading an MDF4 file as a row stream. The file's channel groups are catalogued
//! ([`super::catalog`]); a log is then either one channel group's records as they are, or
//! channels of several groups, each group read in time order by its own master, merged onto
//! the clock of the fastest of them by [`crate::align`] (held, never interpolated).
//!
//! - [`Mf4Source::open`]: every channel. A file with one channel group with records reads as
//!   that group (all its numeric channels in file order, master included, under their own
//!   names); a file with several gives the fastest group's master first, then every other
//!   numeric channel of every group (a name already taken is skipped).
//! - [`Mf4Source::open_channels`]: the channels a replay needs, looked up by name across all
//!   groups (`docs/extensions/channels.md`, "MDF4 as loggers write it").

use super::blocks::{Blocks, Fault};
use super::catalog::{self, Catalog, GroupInfo};
use super::decode::Decoder;
use super::group::GroupReader;
use crate::align::Aligner;
use crate::{Alignment, LogError, RowSource};
use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::{Path, PathBuf};

/// An MDF4 log being read, one row at a time.
pub struct Mf4Source<R = BufReader<File>> {
    path: PathBuf,
    blocks: Blocks<R>,
    columns: Vec<String>,
    skipped: Vec<(String, String)>,
    rows_hint: u64,
    plan: Plan,
}

/// How rows are made.
enum Plan {
    /// One group's records, decoded by `decoders` (one per column).
    One {
        group: GroupReader,
        decoders: Vec<Decoder>,
    },
    /// Several groups merged by time: column 0 is the time, the rest fed by the inputs.
    Many {
        inputs: Vec<Input>,
        aligner: Aligner,
        clock: String,
        done: bool,
    },
}

/// One group of a merged log.
struct Input {
    group: GroupReader,
    master: Decoder,
    decoders: Vec<Decoder>,
    /// Its next record: time and values, read ahead.
    next: Option<(f64, Vec<f64>)>,
    last_t: f64,
}

fn fault_to(path: &Path) -> impl Fn(Fault) -> LogError + '_ {
    move |f| match f {
        Fault::Bad(reason) => LogError::Malformed {
            path: path.to_path_buf(),
            reason,
        },
        Fault::Io(source) => LogError::Io {
            path: path.to_path_buf(),
            source,
        },
    }
}

fn open_file(path: &Path) -> Result<BufReader<File>, LogError> {
    let file = File::open(path).map_err(|source| LogError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(BufReader::with_capacity(1 << 16, file))
}

impl Mf4Source {
    /// Opens `path` with every channel.
    pub fn open(path: &Path) -> Result<Self, LogError> {
        Self::from_reader(open_file(path)?, path)
    }

    /// The names of the channels of every channel group of `path`, masters left out, in file
    /// order.
    pub fn channel_names(path: &Path) -> Result<Vec<String>, LogError> {
        let fault = fault_to(path);
        let mut blocks = Blocks::new(open_file(path)?).map_err(&fault)?;
        let cat = catalog::read(&mut blocks).map_err(&fault)?;
        Ok(cat
            .groups
            .iter()
            .flat_map(|g| g.channels.iter().filter(|c| !c.is_master))
            .map(|c| c.name.clone())
            .collect())
    }

    /// Opens `path` with the channels `channels`, by name, after the time (see
    /// [`Mf4Source::from_reader_channels`]).
    pub fn open_channels(path: &Path, time: &str, channels: &[&str]) -> Result<Self, LogError> {
        Self::from_reader_channels(open_file(path)?, path, time, channels)
    }
}

/// A value that is not a finite number (an infinity of a float channel, a conversion's
/// division by zero) is no measurement.
#[inline]
fn finite(v: f64) -> f64 {
    if v.is_finite() { v } else { f64::NAN }
}

impl<R: Read + Seek> Mf4Source<R> {
    /// Reads the MDF4 file in `reader` (whole file, from offset 0) with every channel; `path`
    /// names it in errors.
    pub fn from_reader(reader: R, path: &Path) -> Result<Self, LogError> {
        let fault = fault_to(path);
        let mut blocks = Blocks::new(reader).map_err(&fault)?;
        let cat = catalog::read(&mut blocks).map_err(&fault)?;
        let with_rows: Vec<&GroupInfo> = cat
            .groups
            .iter()
            .filter(|g| g.layout.rows > 0 && g.unreadable.is_none())
            .collect();
        match with_rows.as_slice() {
            [] => {
                // No readable group with records: the only group (empty or why it is unreadable).
                let g = match cat.groups.as_slice() {
                    [g] => g,
                    _ => {
                        let why: Vec<String> = cat
                            .groups
                            .iter()
                            .filter_map(|g| {
                                g.unreadable.as_ref().map(|w| format!("{}: {w}", g.label()))
                            })
                            .collect();
                        return Err(fault(Fault::Bad(if why.is_empty() {
                            "no channel group holds records".into()
                        } else {
                            format!("no channel group can be read ({})", why.join("; "))
                        })));
                    }
                };
                if let Some(why) = &g.unreadable {
                    return Err(fault(Fault::Bad(format!("{}: {why}", g.label()))));
                }
                Self::whole_group(blocks, path, g)
            }
            [g] => {
                let g = (*g).clone();
                Self::whole_group(blocks, path, &g)
            }
            _ => {
                let mut columns: Vec<String> = Vec::new();
                let mut skipped = Vec::new();
                for g in &cat.groups {
                    for c in &g.channels {
                        if c.is_master {
                            continue;
                        }
                        match (&c.decoder, g.usable()) {
                            (_, Err(why)) => skipped.push((c.name.clone(), why)),
                            (Err(why), _) => skipped.push((c.name.clone(), why.clone())),
                            (Ok(_), Ok(_)) if columns.contains(&c.name) => skipped.push((
                                c.name.clone(),
                                format!("{}: a channel of this name is read already", g.label()),
                            )),
                            (Ok(_), Ok(_)) => columns.push(c.name.clone()),
                        }
                    }
                }
                let names: Vec<&str> = columns.iter().map(String::as_str).collect();
                let mut src = Self::merged(blocks, path, &cat, "", &names)?;
                src.skipped = skipped;
                Ok(src)
            }
        }
    }

    /// Reads the MDF4 file in `reader` with the time first, then `channels` (by their names in
    /// the file): each channel is looked up in every channel group (by its exact name, or by
    /// the part of it before a `\`, which CANape and INCA use for the source, if that is
    /// unique), and its time is its group's master, found by its type whatever its name.
    /// `time` is the name of the time column given back, and of a channel to take as the time
    /// in a group without a master. Channels of several groups are merged onto the clock of
    /// the group with the most records among them (`docs/extensions/channels.md`).
    pub fn from_reader_channels(
        reader: R,
        path: &Path,
        time: &str,
        channels: &[&str],
    ) -> Result<Self, LogError> {
        let fault = fault_to(path);
        let mut blocks = Blocks::new(reader).map_err(&fault)?;
        let cat = catalog::read(&mut blocks).map_err(&fault)?;
        Self::merged(blocks, path, &cat, time, channels)
    }

    /// One group with all its numeric channels, as they are.
    fn whole_group(mut blocks: Blocks<R>, path: &Path, g: &GroupInfo) -> Result<Self, LogError> {
        let group = GroupReader::new(&mut blocks, g).map_err(fault_to(path))?;
        let mut columns = Vec::new();
        let mut decoders = Vec::new();
        let mut skipped = Vec::new();
        for c in &g.channels {
            match &c.decoder {
                Ok(d) => {
                    columns.push(c.name.clone());
                    decoders.push(d.clone());
                }
                Err(why) => skipped.push((c.name.clone(), why.clone())),
            }
        }
        Ok(Mf4Source {
            path: path.to_path_buf(),
            blocks,
            columns,
            skipped,
            rows_hint: g.layout.rows,
            plan: Plan::One { group, decoders },
        })
    }

    /// The time, then `channels`, found across the groups of `cat`.
    fn merged(
        mut blocks: Blocks<R>,
        path: &Path,
        cat: &Catalog,
        time: &str,
        channels: &[&str],
    ) -> Result<Self, LogError> {
        let fault = fault_to(path);
        let channel_error = |channel: &str, reason: String| LogError::Channel {
            path: path.to_path_buf(),
            channel: channel.to_string(),
            reason,
        };
        // Each wanted channel: (group index, channel index).
        let mut found: Vec<(usize, usize)> = Vec::with_capacity(channels.len());
        for name in channels {
            let (gi, ci) = find(cat, name).map_err(|e| match e {
                Lookup::Missing => LogError::MissingChannel {
                    path: path.to_path_buf(),
                    channel: name.to_string(),
                    present: present(cat),
                },
                Lookup::Ambiguous(groups) => channel_error(
                    name,
                    format!("is in {} (name it by its full name)", groups.join(" and ")),
                ),
            })?;
            found.push((gi, ci));
        }
        // The groups involved, in file order, each with its time master.
        let mut groups: Vec<usize> = found.iter().map(|f| f.0).collect();
        if groups.is_empty() {
            // Only the time: the group with the most records.
            let best = (0..cat.groups.len())
                .filter(|&i| cat.groups.get(i).is_some_and(|g| g.usable().is_ok()))
                .max_by_key(|&i| cat.groups.get(i).map_or(0, |g| g.layout.rows));
            groups.extend(best);
        }
        groups.sort_unstable();
        groups.dedup();
        let mut masters = Vec::with_capacity(groups.len());
        for &gi in &groups {
            let Some(g) = cat.groups.get(gi) else {
                return Err(fault(Fault::Bad("channel group index".into())));
            };
            if let Some(why) = &g.unreadable {
                let names: Vec<&str> = channels
                    .iter()
                    .zip(&found)
                    .filter(|(_, f)| f.0 == gi)
                    .map(|(n, _)| *n)
                    .collect();
                return Err(channel_error(
                    names.first().copied().unwrap_or(time),
                    format!("{}: {why}", g.label()),
                ));
            }
            let master = match &g.master {
                Ok(m) => *m,
                // A group without a master may have a channel named as the time.
                Err(why) => g
                    .channels
                    .iter()
                    .position(|c| c.name == time && c.decoder.is_ok())
                    .ok_or_else(|| channel_error(time, format!("{}: {why}", g.label())))?,
            };
            masters.push(master);
        }
        let decoder = |gi: usize, ci: usize| -> Result<Decoder, LogError> {
            let g = cat.groups.get(gi);
            let c = g.and_then(|g| g.channels.get(ci));
            match c.map(|c| &c.decoder) {
                Some(Ok(d)) => Ok(d.clone()),
                Some(Err(why)) => Err(channel_error(
                    c.map_or("", |c| c.name.as_str()),
                    format!("{}: {why}", g.map(GroupInfo::label).unwrap_or_default()),
                )),
                None => Err(fault(Fault::Bad("channel index".into()))),
            }
        };
        let mut columns = Vec::with_capacity(channels.len() + 1);
        columns.push(time.to_string());
        columns.extend(channels.iter().map(|c| c.to_string()));
        if let (&[gi], &[mi]) = (groups.as_slice(), masters.as_slice()) {
            let Some(g) = cat.groups.get(gi) else {
                return Err(fault(Fault::Bad("channel group index".into())));
            };
            let mut decoders = vec![decoder(gi, mi)?];
            for &(_, ci) in &found {
                decoders.push(decoder(gi, ci)?);
            }
            let group = GroupReader::new(&mut blocks, g).map_err(&fault)?;
            if columns.first().is_some_and(String::is_empty) {
                columns[0] = g
                    .channels
                    .get(mi)
                    .map(|c| c.name.clone())
                    .unwrap_or_default();
            }
            return Ok(Mf4Source {
                path: path.to_path_buf(),
                blocks,
                columns,
                skipped: Vec::new(),
                rows_hint: g.layout.rows,
                plan: Plan::One { group, decoders },
            });
        }
        // Several groups: the clock is the one with the most records (then the most channels
        // asked for, then the first).
        let count = |gi: usize| found.iter().filter(|f| f.0 == gi).count();
        let base = (0..groups.len())
            .max_by(|&a, &b| {
                let (ga, gb) = (groups[a], groups[b]);
                let ra = cat.groups.get(ga).map_or(0, |g| g.layout.rows);
                let rb = cat.groups.get(gb).map_or(0, |g| g.layout.rows);
                ra.cmp(&rb).then(count(ga).cmp(&count(gb))).then(b.cmp(&a))
            })
            .unwrap_or(0);
        let mut inputs = Vec::with_capacity(groups.len());
        let mut cols = Vec::with_capacity(groups.len());
        for (&gi, &mi) in groups.iter().zip(&masters) {
            let Some(g) = cat.groups.get(gi) else {
                return Err(fault(Fault::Bad("channel group index".into())));
            };
            let mut decoders = Vec::new();
            let mut these = Vec::new();
            for (k, &(fg, ci)) in found.iter().enumerate() {
                if fg == gi {
                    decoders.push(decoder(gi, ci)?);
                    these.push(k);
                }
            }
            cols.push(these);
            inputs.push(Input {
                group: GroupReader::new(&mut blocks, g).map_err(&fault)?,
                master: decoder(gi, mi)?,
                decoders,
                next: None,
                last_t: f64::NEG_INFINITY,
            });
        }
        let base_group = groups.get(base).and_then(|&gi| cat.groups.get(gi));
        let clock = base_group.map(GroupInfo::label).unwrap_or_default();
        let rows_hint = base_group.map_or(0, |g| g.layout.rows);
        if columns.first().is_some_and(String::is_empty) {
            columns[0] = base_group
                .and_then(|g| g.master.as_ref().ok().and_then(|&m| g.channels.get(m)))
                .map(|c| c.name.clone())
                .unwrap_or_else(|| "t".into());
        }
        let aligner = Aligner::new(channels.len(), cols, vec![None; groups.len()], base);
        let mut src = Mf4Source {
            path: path.to_path_buf(),
            blocks,
            columns,
            skipped: Vec::new(),
            rows_hint,
            plan: Plan::Many {
                inputs,
                aligner,
                clock,
                done: false,
            },
        };
        src.prime()?;
        Ok(src)
    }

    /// Channels of the file that are not numbers this reader decodes (strings, byte arrays,
    /// VLSD data, text conversions, ...), or that it does not read, with the reason; they are
    /// not among [`RowSource::columns`].
    pub fn skipped(&self) -> &[(String, String)] {
        &self.skipped
    }

    /// Reads the first record of every input of a merged log.
    fn prime(&mut self) -> Result<(), LogError> {
        let Plan::Many { inputs, .. } = &mut self.plan else {
            return Ok(());
        };
        for input in inputs.iter_mut() {
            input.next = read_input(input, &mut self.blocks).map_err(fault_to(&self.path))?;
        }
        Ok(())
    }
}

/// The next record of `input`: its time and values, checked to go forward.
fn read_input<R: Read + Seek>(
    input: &mut Input,
    blocks: &mut Blocks<R>,
) -> Result<Option<(f64, Vec<f64>)>, Fault> {
    let Some((index, rec)) = input.group.next(blocks)? else {
        return Ok(None);
    };
    let t = input.master.decode(rec, index);
    let mut values = match input.next.take() {
        Some((_, v)) => v,
        None => Vec::with_capacity(input.decoders.len()),
    };
    values.clear();
    values.extend(input.decoders.iter().map(|d| finite(d.decode(rec, index))));
    if !t.is_finite() {
        return Err(Fault::Bad(format!(
            "{}: record {}: the master channel has no time",
            input.group.label(),
            index + 1
        )));
    }
    if t < input.last_t {
        return Err(Fault::Bad(format!(
            "{}: record {}: time goes back from {} s to {t} s",
            input.group.label(),
            index + 1,
            input.last_t
        )));
    }
    input.last_t = t;
    Ok(Some((t, values)))
}

/// Why a channel name does not give one channel.
enum Lookup {
    Missing,
    /// The groups holding a channel of that name.
    Ambiguous(Vec<String>),
}

/// The (group, channel) of the non-master channel `name`: by its exact name, else by the part
/// before a `\` (the source CANape and INCA append).
fn find(cat: &Catalog, name: &str) -> Result<(usize, usize), Lookup> {
    let matching = |pick: &dyn Fn(&str) -> bool| -> Vec<(usize, usize)> {
        cat.groups
            .iter()
            .enumerate()
            .flat_map(|(gi, g)| {
                g.channels
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| !c.is_master && pick(&c.name))
                    .map(move |(ci, _)| (gi, ci))
            })
            .collect()
    };
    let mut hits = matching(&|n| n == name);
    if hits.is_empty() && !name.contains('\\') {
        hits = matching(&|n| n.split_once('\\').is_some_and(|(short, _)| short == name));
    }
    match hits.as_slice() {
        [] => Err(Lookup::Missing),
        [one] => Ok(*one),
        many => Err(Lookup::Ambiguous(
            many.iter()
                .filter_map(|&(gi, ci)| {
                    let g = cat.groups.get(gi)?;
                    Some(format!("{} as `{}`", g.label(), g.channels.get(ci)?.name))
                })
                .collect(),
        )),
    }
}

/// The file's channel names, for a missing-channel message (at most 60).
fn present(cat: &Catalog) -> String {
    let names: Vec<&str> = cat
        .groups
        .iter()
        .flat_map(|g| g.channels.iter().filter(|c| !c.is_master))
        .map(|c| c.name.as_str())
        .collect();
    let shown = names
        .iter()
        .take(60)
        .copied()
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > 60 {
        format!("{shown}, ... ({} in all)", names.len())
    } else {
        shown
    }
}

impl<R: Read + Seek + Send> RowSource for Mf4Source<R> {
    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn next_row(&mut self, row: &mut [f64]) -> Result<bool, LogError> {
        let fault = fault_to(&self.path);
        match &mut self.plan {
            Plan::One { group, decoders } => {
                let Some((index, rec)) = group.next(&mut self.blocks).map_err(fault)? else {
                    return Ok(false);
                };
                let mut slots = row.iter_mut();
                for (slot, d) in slots.by_ref().zip(decoders.iter()) {
                    *slot = finite(d.decode(rec, index));
                }
                slots.for_each(|s| *s = f64::NAN);
                Ok(true)
            }
            Plan::Many {
                inputs,
                aligner,
                done,
                clock,
            } => loop {
                let path = &self.path;
                let clock = &*clock;
                if aligner.pop(row).map_err(|why| LogError::Malformed {
                    path: path.clone(),
                    reason: format!("{clock}: {why}"),
                })? {
                    return Ok(true);
                }
                if *done {
                    return Ok(false);
                }
                // The input whose next record comes first (the first of equal times).
                let next = inputs
                    .iter()
                    .enumerate()
                    .filter_map(|(i, inp)| inp.next.as_ref().map(|n| (i, n.0)))
                    .fold(None, |best: Option<(usize, f64)>, (i, t)| match best {
                        Some((_, bt)) if bt <= t => best,
                        _ => Some((i, t)),
                    });
                let Some((i, t)) = next else {
                    aligner.finish();
                    *done = true;
                    continue;
                };
                let Some(input) = inputs.get_mut(i) else {
                    continue;
                };
                if let Some((_, values)) = &input.next {
                    aligner.push(i, t, values);
                }
                input.next = read_input(input, &mut self.blocks).map_err(&fault)?;
            },
        }
    }

    fn rows_hint(&self) -> Option<u64> {
        Some(self.rows_hint)
    }

    fn path(&self) -> &Path {
        &self.path
    }

    fn alignment(&self) -> Option<Alignment> {
        let Plan::Many { aligner, clock, .. } = &self.plan else {
            return None;
        };
        Some(Alignment::of(aligner, &self.columns, clock))
    }
}
