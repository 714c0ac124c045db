//! The embedded font. plotters' `ab_glyph` backend finds fonts only in its own registry, so
//! DejaVu Sans (Bitstream Vera licence, see `assets/fonts/LICENSE-DejaVu.txt`) is registered
//! once under the generic family name, which is also what SVG output names.

use std::sync::OnceLock;

use plotters::style::{FontStyle, register_font};

use super::PlotError;

/// Family name the font is registered under; SVG viewers fall back to their own sans-serif.
pub const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

static REGISTERED: OnceLock<bool> = OnceLock::new();

/// Registers the embedded font with plotters (idempotent, thread-safe).
pub fn ensure_registered() -> Result<(), PlotError> {
    let ok =
        *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok());
    if ok { Ok(()) } else { Err(PlotError::Font) }
}
