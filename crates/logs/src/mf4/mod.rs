//! ASAM MDF 4 logs (`.mf4`, ASAM MDF 4.00-4.20 read, 4.10 written): the format of vehicle data
//! loggers (CANape, INCA) and of asammdf. A file holds channel groups, one per raster or bus
//! message, each with its own master channel, found by its type (cn_type 2 or 3, sync type
//! time) whatever its name. Numeric channels (float 16/32/64, signed and unsigned integers of
//! 1 to 64 bits, little or big endian) go through their `##CC` conversions (identity, linear,
//! rational, value tables, value ranges; value-to-text tables of enums give the numeric code),
//! `NaN` where the invalidation bit of a sample is set; strings, byte arrays and VLSD channels
//! are skipped. Data may be `##DT`, deflate or transposed-deflate `##DZ` blocks, in `##DL`
//! lists, under a `##HL` header list.
//!
//! - [`read`]: [`Mf4Source`], streaming records block by block from any `Read + Seek`: one
//!   channel group as it is, or channels looked up across groups and merged by time onto the
//!   fastest group's clock (`crate::align`);
//! - [`write`]: [`Mf4Sink`], one channel group of `f64` channels with invalidation bits,
//!   optionally compressed;
//! - `blocks` (block headers, bounds checks), `catalog` (the channel groups, their channels and
//!   masters), `group` (one group's records), `data` (the data block stream), `decode` (channel
//!   values and conversions), `zip` (deflate, transposition).
//!
//! A corrupt or truncated file is a [`crate::LogError::Malformed`] naming the file and what
//! is wrong (the block's offset, the channel group, the record); every size read from the file
//! is checked against the file's length before it is used to allocate.

mod blocks;
mod catalog;
mod data;
mod decode;
mod group;
pub mod read;
pub mod write;
mod zip;

pub use read::Mf4Source;
pub use write::{Compression, Mf4Options, Mf4Sink};

#[cfg(test)]
mod groups_tests;
#[cfg(test)]
mod tests;
