//! wheeldiag: the library side of the `wheeldiag` command-line tool. `main.rs` parses the
//! arguments ([`cli`]) and calls one command module; everything else is here so that the
//! integration tests (`tests/cli.rs`) and benchmarks reach it.
//!
//! - [`cli`]: arguments (clap) and dispatch;
//! - [`simulate`]: `wheeldiag simulate`, with [`collect`] (the run observer writing traces and
//!   logs), [`figures`] (the PNG plots of a run), [`record`] (logs of spec/channels.md);
//! - [`presets_cmd`]: `wheeldiag presets`;
//! - [`diagnosis`]: `diagnosis.json` (spec/diagnosis-output.md);
//! - [`plot`]: figures on plotters with an embedded font;
//! - [`output`], [`table`], [`csvlog`]: atomic output folders, trace tables, CSV writing.

pub mod cli;
pub mod collect;
pub mod csvlog;
pub mod diagnose_run;
pub mod diagnosis;
pub mod figures;
pub mod output;
pub mod plot;
pub mod presets_cmd;
pub mod record;
pub mod simulate;
pub mod table;
