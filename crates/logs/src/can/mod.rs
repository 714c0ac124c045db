//! CAN logs decoded with a DBC file (issue 18): Vector BLF and ASC, candump `-l` logs, read
//! frame by frame ([`frame::FrameReader`]: [`blf`], [`text`]), their frames' signals decoded
//! by the DBC ([`dbc`], [`signal`]: Intel and Motorola bit order, signedness, IEEE floats,
//! factor and offset, multiplexing) and put onto the clock of one message ([`source`]), as a
//! [`crate::RowSource`] of the channels asked for.
//!
//! `docs/extensions/channels.md` ("CAN logs: `[can]`") describes what a replay makes of them:
//! each message (each multiplexed value of one) is a source of its own rate; the fastest
//! mapped message clocks the rows; the others' values are held until they are 1.5 of their
//! periods old, then missing; a missing frame of the clock is a flagged gap.

pub mod blf;
pub mod dbc;
pub mod frame;
pub mod signal;
pub mod source;
pub mod text;

#[cfg(test)]
mod robustness_tests;

pub use source::{CanOptions, CanSource, open};

use std::path::Path;

/// A CAN log format, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogFormat {
    /// Vector BLF (`.blf`).
    Blf,
    /// Vector ASC (`.asc`).
    Asc,
    /// candump `-l` (`.log`).
    Candump,
}

impl LogFormat {
    /// The format of `path` by its extension.
    pub fn of(path: &Path) -> Option<LogFormat> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "blf" => Some(LogFormat::Blf),
            "asc" => Some(LogFormat::Asc),
            "log" => Some(LogFormat::Candump),
            _ => None,
        }
    }
}
