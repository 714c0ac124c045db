//! wheeldiag: the library side of the `wheeldiag` command-line tool. `main.rs` parses the
//! arguments ([`cli`]) and calls one command; the runs themselves (simulate, diagnose, traces,
//! recordings, `diagnosis.json`, scoring) are the `wheeldiag-session` crate, the logs the
//! `wheeldiag-logs` crate.
//!
//! - [`cli`]: arguments (clap) and dispatch;
//! - [`figures`]: the PNG plots of a run, handed to the session's commands;
//! - [`presets_cmd`]: `wheeldiag presets`;
//! - [`paper`]: `wheeldiag paper`, every paper scenario run and reported on one HTML page;
//! - [`campaign`]: `wheeldiag campaign` and `calibrate`;
//! - [`plot`]: figures on plotters with an embedded font.

pub mod campaign;
pub mod cli;
pub mod figures;
pub mod paper;
pub mod plot;
pub mod presets_cmd;
