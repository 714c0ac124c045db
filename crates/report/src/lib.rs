//! wheeldiag-report: figures and HTML pages. It sits above the session crate: it draws a
//! finished run's traces ([`figures`]) and runs the paper's scenarios through
//! `wheeldiag_session::simulate` for its report ([`paper`]); the session knows nothing of it
//! (its commands take [`figures::draw`] as a hook). The campaign crate uses [`plot`] for the
//! figures of its own page.
//!
//! - [`plot`]: time-series figures on plotters with an embedded font (DejaVu Sans,
//!   `assets/fonts/`), PNG and SVG, atomic files;
//! - [`figures`]: the PNG plots of a run (vehicle, wheels, torques, residuals, flags, each
//!   drive's low level), fault windows shaded;
//! - [`paper`]: `wheeldiag paper`, every scenario of a folder run and reported on one
//!   self-contained page (`templates/paper.html`), with the seed paper's tables
//!   ([`paper::tables`]) and the tire fit of figure 2 ([`paper::tirefit`]);
//! - [`Error`]: what can go wrong, naming the file.

mod error;
pub mod figures;
pub mod paper;
pub mod plot;

pub use error::{Error, Result};
