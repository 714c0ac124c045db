//! wheeldiag: the library side of the `wheeldiag` command-line tool. `main.rs` parses the
//! arguments ([`cli`]) and calls one command; the runs themselves (simulate, diagnose, traces,
//! recordings, `diagnosis.json`, scoring) are the `wheeldiag-session` crate, the logs the
//! `wheeldiag-logs` crate, the figures and the paper report the `wheeldiag-report` crate.
//!
//! - [`cli`]: arguments (clap) and dispatch;
//! - [`presets_cmd`]: `wheeldiag presets`;
//! - [`campaign`]: `wheeldiag campaign` and `calibrate`.

pub mod campaign;
pub mod cli;
pub mod presets_cmd;
