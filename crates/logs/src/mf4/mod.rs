//! ASAM MDF 4 logs (`.mf4`, ASAM MDF 4.1.1): the format of vehicle data loggers and of
//! asammdf. A log is one channel group of one data group: numeric channels (float 16/32/64,
//! signed and unsigned integers of 1 to 64 bits, little or big endian) through `##CC`
//! conversions (identity, linear, rational, value tables, value ranges), `NaN` where the
//! invalidation bit of a sample is set; `t` (or whatever the file names it) is the master
//! channel. Data may be `##DT`, deflate or transposed-deflate `##DZ` blocks, in `##DL` lists,
//! under a `##HL` header list.
//!
//! - [`read`]: [`Mf4Source`], streaming the records block by block from any `Read + Seek`;
//! - [`write`]: [`Mf4Sink`], `f64` channels with invalidation bits, optionally compressed;
//! - `blocks` (block headers, bounds checks), `data` (the data block stream), `decode`
//!   (channel values and conversions), `zip` (deflate, transposition).
//!
//! A corrupt or truncated file is a [`crate::LogError::Malformed`] naming the file and what
//! is wrong; every size read from the file is checked against the file's length before it is
//! used to allocate.

mod blocks;
mod data;
mod decode;
pub mod read;
pub mod write;
mod zip;

pub use read::Mf4Source;
pub use write::{Compression, Mf4Options, Mf4Sink};

#[cfg(test)]
mod tests;
