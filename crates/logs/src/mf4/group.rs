//! The records of one channel group, one at a time, from a buffer refilled from the group's
//! data stream (sorted data groups: a record id, if any, is checked on every record).

use super::blocks::{Blocks, Fault, bad};
use super::catalog::{GroupInfo, RecordLayout};
use super::data::DataStream;
use std::io::{Read, Seek};

/// Record bytes buffered at a time.
const CHUNK: usize = 256 << 10;

/// A channel group's records being read.
pub(super) struct GroupReader {
    stream: DataStream,
    layout: RecordLayout,
    label: String,
    /// Records read so far.
    index: u64,
    buf: Vec<u8>,
    lo: usize,
    hi: usize,
}

impl GroupReader {
    /// Starts reading group `g` (which must be readable: [`GroupInfo::usable`]).
    pub fn new<R: Read + Seek>(blocks: &mut Blocks<R>, g: &GroupInfo) -> Result<Self, Fault> {
        Ok(GroupReader {
            stream: DataStream::new(blocks, g.layout.data)?,
            layout: g.layout.clone(),
            label: g.label(),
            index: 0,
            buf: Vec::new(),
            lo: 0,
            hi: 0,
        })
    }

    /// "channel group 3 (`GPS`)", for messages.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// The next record and its 0-based number; `None` after the announced number of records.
    pub fn next<R: Read + Seek>(
        &mut self,
        blocks: &mut Blocks<R>,
    ) -> Result<Option<(u64, &[u8])>, Fault> {
        let len = self.layout.len;
        if self.index >= self.layout.rows {
            return Ok(None);
        }
        if self.hi - self.lo < len && !self.refill(blocks)? {
            return bad!(
                "{}: data ends after {} of the {} records it announces{}",
                self.label,
                self.index,
                self.layout.rows,
                if self.hi > self.lo {
                    format!(" (and {} bytes of a partial record)", self.hi - self.lo)
                } else {
                    String::new()
                }
            );
        }
        let lo = self.lo;
        self.lo += len;
        self.index += 1;
        let rec = self.buf.get(lo..lo + len).unwrap_or_default();
        if let Some((n, id)) = self.layout.id {
            let got = rec
                .iter()
                .take(n)
                .rev()
                .fold(0u64, |acc, &b| (acc << 8) | u64::from(b));
            if got != id {
                return bad!(
                    "{}: record {}: record id {got}, expected {id} (unsorted data groups are not supported)",
                    self.label,
                    self.index
                );
            }
        }
        Ok(Some((self.index - 1, rec)))
    }

    /// Makes at least one record available in `buf[lo..hi]`; `false` if the data ends first.
    fn refill<R: Read + Seek>(&mut self, blocks: &mut Blocks<R>) -> Result<bool, Fault> {
        let need = self.layout.len;
        if self.buf.is_empty() {
            self.buf = vec![0; CHUNK.max(2 * need)];
        }
        self.buf.copy_within(self.lo..self.hi, 0);
        self.hi -= self.lo;
        self.lo = 0;
        while self.hi < need {
            let dst = self.buf.get_mut(self.hi..).unwrap_or_default();
            let n = self.stream.read(blocks, dst)?;
            if n == 0 {
                return Ok(false);
            }
            self.hi += n;
        }
        Ok(true)
    }
}
