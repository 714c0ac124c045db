//! wheeldiag: the library side of the `wheeldiag` command-line tool. `main.rs` parses the
//! arguments ([`cli`]) and calls one command module; everything else is here so that the
//! integration tests (`tests/cli.rs`) and benchmarks reach it.
//!
//! - [`cli`]: arguments (clap) and dispatch;
//! - [`simulate`]: `wheeldiag simulate`, with [`collect`] (the run observer writing traces and
//!   logs), [`figures`] (the PNG plots of a run), [`record`] (logs of spec/channels.md);
//! - [`diagnose`]: `wheeldiag diagnose`, replaying a recording ([`replay`]: logs merged by time
//!   into live sample order) through the same [`diagnose_run`] session as `simulate`;
//! - [`presets_cmd`]: `wheeldiag presets`;
//! - [`paper`]: `wheeldiag paper`, every paper scenario run and reported on one HTML page,
//!   scored by [`score`] (the scoring rules of spec/diagnosis-output.md);
//! - [`diagnosis`]: `diagnosis.json` (spec/diagnosis-output.md);
//! - [`plot`]: figures on plotters with an embedded font;
//! - measurement logs (CSV, Parquet, MDF4) are the `wheeldiag-logs` crate;
//! - [`output`], [`table`]: atomic output folders, trace tables.

pub mod campaign;
pub mod cli;
pub mod collect;
pub mod diagnose;
pub mod diagnose_run;
pub mod diagnosis;
pub mod figures;
pub mod output;
pub mod paper;
pub mod plot;
pub mod presets_cmd;
pub mod record;
pub mod replay;
pub mod score;
pub mod simulate;
pub mod table;
