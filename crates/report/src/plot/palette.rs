//! Colours. Lines cycle through the Okabe–Ito palette (M. Okabe, K. Ito, "Color Universal
//! Design", 2008), which stays distinguishable under the common colour-vision deficiencies;
//! its yellow is left out because it is too light on white.

use plotters::style::RGBColor;

/// An sRGB colour, 8 bits per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    pub(crate) fn to_plotters(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// Okabe–Ito colours in the order lines take them.
pub const OKABE_ITO: [Rgb; 7] = [
    Rgb(0x00, 0x72, 0xB2), // blue
    Rgb(0xD5, 0x5E, 0x00), // vermillion
    Rgb(0x00, 0x9E, 0x73), // bluish green
    Rgb(0xCC, 0x79, 0xA7), // reddish purple
    Rgb(0xE6, 0x9F, 0x00), // orange
    Rgb(0x56, 0xB4, 0xE9), // sky blue
    Rgb(0x00, 0x00, 0x00), // black
];

/// The `i`-th line colour, cycling.
pub fn line_color(i: usize) -> Rgb {
    OKABE_ITO[i % OKABE_ITO.len()]
}

/// Default colour of threshold lines.
pub const THRESHOLD: Rgb = Rgb(0x40, 0x40, 0x40);
/// Fill of shaded windows, drawn with [`SHADE_ALPHA`].
pub const SHADE: Rgb = Rgb(0xE6, 0x9F, 0x00);
/// Opacity of shaded windows.
pub const SHADE_ALPHA: f64 = 0.18;
/// Figure and plot background.
pub const BACKGROUND: Rgb = Rgb(0xFF, 0xFF, 0xFF);
/// Text and axis lines.
pub const INK: Rgb = Rgb(0x20, 0x20, 0x20);
/// Major grid lines.
pub const GRID_MAJOR: Rgb = Rgb(0xDD, 0xDD, 0xDD);
/// Minor grid lines.
pub const GRID_MINOR: Rgb = Rgb(0xF0, 0xF0, 0xF0);
