//! wheeldiag: the library side of the `wheeldiag` command-line tool. `main.rs` parses the
//! arguments ([`cli`]) and calls one command module; everything else is here so that the
//! integration tests (`tests/cli.rs`) and benchmarks reach it.
//!
//! - [`cli`]: arguments (clap) and dispatch;
//! - [`simulate`]: `wheeldiag simulate`, with [`collect`] (the run observer writing traces and
//!   logs), [`figures`] (the PNG plots of a run), [`record`] (logs of spec/channels.md);
//! - [`paper`]: `wheeldiag paper`, every paper experiment in one HTML report, scored by [`score`]
//!   (the rules of spec/diagnosis-output.md);
//! - [`presets_cmd`]: `wheeldiag presets`;
//! - [`diagnosis`]: `diagnosis.json` (spec/diagnosis-output.md);
//! - [`plot`]: figures on plotters with an embedded font;
//! - [`diagnose`]: `wheeldiag diagnose`, replaying a recording ([`replay`]: logs merged by time
//!   into live sample order) through the same [`diagnose_run`] session as `simulate`;
//! - [`log`]: measurement logs as streams of named rows (CSV; Parquet and MDF4 plug in);
//! - [`output`], [`table`]: atomic output folders, trace tables.

pub mod cli;
pub mod collect;
pub mod diagnose;
pub mod diagnose_run;
pub mod diagnosis;
pub mod figures;
pub mod log;
pub mod output;
pub mod paper;
pub mod plot;
pub mod presets_cmd;
pub mod record;
pub mod replay;
pub mod score;
pub mod simulate;
pub mod table;
