//! Errors of the plotting layer.

use std::fmt;
use std::io;
use std::path::PathBuf;

/// Why a figure could not be rendered or written.
#[derive(Debug)]
#[non_exhaustive]
pub enum PlotError {
    /// Image size outside `MIN_SIZE..=MAX_SIZE` pixels per side.
    InvalidSize {
        /// Requested width, px.
        width: u32,
        /// Requested height, px.
        height: u32,
    },
    /// The image is too small for the number of panels.
    TooSmall {
        /// Image width, px.
        width: u32,
        /// Image height, px.
        height: u32,
        /// Number of panels.
        panels: usize,
    },
    /// A series whose `x` and `y` differ in length.
    LengthMismatch {
        /// The series' label.
        label: String,
        /// Length of `x`.
        x_len: usize,
        /// Length of `y`.
        y_len: usize,
    },
    /// A fixed axis range that is not finite or not increasing.
    InvalidRange {
        /// Which axis: `"x"` or the panel's y label.
        axis: String,
        /// Requested lower bound.
        lo: f64,
        /// Requested upper bound.
        hi: f64,
    },
    /// The embedded font could not be parsed or registered.
    Font,
    /// The drawing backend failed.
    Draw(String),
    /// PNG encoding failed.
    Encode(String),
    /// Writing the output file failed.
    Io {
        /// File being written.
        path: PathBuf,
        /// Underlying error.
        source: io::Error,
    },
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidSize { width, height } => write!(
                f,
                "image size {width}x{height} px is outside {min}..={max} px per side",
                min = super::MIN_SIZE,
                max = super::MAX_SIZE
            ),
            Self::TooSmall {
                width,
                height,
                panels,
            } => write!(
                f,
                "a {width}x{height} px image is too small for {panels} panel(s)"
            ),
            Self::LengthMismatch {
                label,
                x_len,
                y_len,
            } => write!(
                f,
                "series '{label}' has {x_len} x samples but {y_len} y samples"
            ),
            Self::InvalidRange { axis, lo, hi } => write!(
                f,
                "axis '{axis}': range ({lo}, {hi}) must be finite with lo < hi"
            ),
            Self::Font => write!(f, "the embedded font could not be loaded"),
            Self::Draw(msg) => write!(f, "drawing failed: {msg}"),
            Self::Encode(msg) => write!(f, "PNG encoding failed: {msg}"),
            Self::Io { path, source } => write!(f, "writing {}: {source}", path.display()),
        }
    }
}

impl std::error::Error for PlotError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
