//! Time-series figures for the `simulate`, `diagnose` and `report` commands.
//!
//! A [`Figure`] is a stack of [`Panel`]s sharing one x axis (normally time in s); each panel
//! holds [`Series`] borrowed from the caller's sample buffers. Fault windows are
//! [`ShadedWindow`]s drawn as translucent bands across every panel.
//!
//! ```no_run
//! use wheeldiag_report::plot::{Figure, Panel, Series, render_png};
//!
//! let t: Vec<f64> = (0..1000).map(|i| i as f64 * 1e-3).collect();
//! let w_true: Vec<f64> = t.iter().map(|t| 50.0 * t).collect();
//! let w_est: Vec<f64> = t.iter().map(|t| 50.0 * t + 0.2).collect();
//! let r: Vec<f64> = w_true.iter().zip(&w_est).map(|(a, b)| b - a).collect();
//! let (tt, th) = ([0.0, 1.0], [0.5, 0.5]);
//! let fig = Figure::new("Front-left wheel", "time [s]")
//!     .with_panel(
//!         Panel::new("Rotor speed", "speed [rad/s]")
//!             .with(Series::solid("true", &t, &w_true))
//!             .with(Series::dashed("estimated", &t, &w_est)),
//!     )
//!     .with_panel(
//!         Panel::new("Residual", "r [rad/s]")
//!             .with(Series::solid("r", &t, &r))
//!             .with(Series::threshold("±threshold", &tt, &th, true)),
//!     )
//!     .with_shade(0.4, 0.6, "encoder fault");
//! render_png(&fig, "speed.png", 1200, 800)?;
//! # Ok::<(), wheeldiag_report::plot::PlotError>(())
//! ```
//!
//! Rendering never panics on data: NaN samples leave gaps, infinite samples are skipped,
//! empty series draw nothing, constant series get a band around their value, and series
//! longer than four samples per pixel column are reduced to each column's first, minimum,
//! maximum and last sample (M4 aggregation, Jugel et al., PVLDB 2014) before drawing, so a 10⁶-sample series
//! renders in milliseconds and still shows every spike. Files are written atomically
//! (temporary file in the same folder, then rename). Text uses the embedded DejaVu Sans, so
//! no system font library is needed.

mod decimate;
mod draw;
mod error;
mod font;
mod geometry;
mod model;
mod output;
mod palette;
mod scale;

#[cfg(test)]
mod tests;

pub use error::PlotError;
pub use model::{Figure, Panel, Series, SeriesStyle, ShadedWindow};
pub use output::{render_png, render_png_bytes, render_svg, render_svg_string};
pub use palette::{OKABE_ITO, Rgb, line_color};

/// Smallest accepted image side, px.
pub const MIN_SIZE: u32 = 64;
/// Largest accepted image side, px (a 16384² RGB buffer is 768 MiB).
pub const MAX_SIZE: u32 = 16384;
