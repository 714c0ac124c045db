//! A CAN frame as a log holds it, and what every CAN log reader gives: frames in file order.

use crate::LogError;

/// One CAN or CAN FD data frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Time, s, from the log's start (as the log counts it).
    pub t: f64,
    /// Identifier, 11 or 29 bits.
    pub id: u32,
    /// 29-bit identifier.
    pub extended: bool,
    /// Bus (channel), 1-based as Vector tools count them; 0 where the log does not say.
    pub bus: u8,
    /// Payload bytes: `data[..len]`.
    pub data: [u8; 64],
    /// Payload length, bytes (0-64).
    pub len: u8,
}

impl Frame {
    /// An empty frame (time 0, id 0, no data).
    pub fn empty() -> Self {
        Frame {
            t: 0.0,
            id: 0,
            extended: false,
            bus: 0,
            data: [0; 64],
            len: 0,
        }
    }

    /// The payload.
    pub fn payload(&self) -> &[u8] {
        self.data.get(..usize::from(self.len)).unwrap_or_default()
    }
}

/// A CAN log read frame by frame. Remote frames, error frames and events are skipped.
pub trait FrameReader: Send {
    /// The next data frame into `frame`; `Ok(false)` at the end of the log.
    fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, LogError>;
    /// Where the reader is, for messages: "byte 1234" or "line 56".
    fn position(&self) -> String;
    /// Bytes of the file read so far (for estimates of the log's length).
    fn bytes_read(&self) -> u64;
}

/// The payload length of a CAN FD DLC code (0-15).
pub fn fd_len(dlc: u8) -> u8 {
    match dlc {
        0..=8 => dlc,
        9 => 12,
        10 => 16,
        11 => 20,
        12 => 24,
        13 => 32,
        14 => 48,
        _ => 64,
    }
}
