//! wheeldiag-session: one diagnosis session, live or replayed. A simulated run or a recording
//! feeds the integrated diagnoser of `wheeldiag-core` the same samples in the same order, and
//! the same writers turn its output into traces, `diagnosis.json` and recordings, inside an
//! output folder that appears whole or not at all. Plots are not drawn here: the commands take
//! a [`simulate::DrawFigures`] from above (the report crate's `figures::draw`).
//!
//! - [`simulate`]: a scenario run (`wheeldiag simulate`): [`simulate::SimulateConfig`],
//!   [`simulate::execute`] (files) and [`simulate::run_in_memory`] (tests, campaigns);
//! - [`diagnose`]: a recording replayed (`wheeldiag diagnose`) through the same session;
//! - [`diagnose_run`]: the session itself, [`diagnose_run::DiagnosisRun`], fed sample by
//!   sample, with its residual traces and events; the `[diagnosis]` settings
//!   ([`diagnose_run::configure`]);
//! - [`scheme`]: the threshold schemes a `[diagnosis]` table chooses from (`thresholds =
//!   "paper" | "calibrated" | "sequential"`) and the built-in calibrated table;
//! - [`collect`]: the run observer writing the traces and the recording, keeping plot columns;
//! - [`replay`]: a recording's logs merged by time into live sample order, each log on its own
//!   thread (motor low levels there too: [`replay::MotorLane`]); each log a file or columns in
//!   memory ([`replay::VehicleLog`], [`replay::LogInput`]; [`memory`]: the Python package's
//!   arrays); the vehicle channels from a log, or from a CAN log with a DBC (`meta.toml`
//!   `[can]`), a motor's from its own log or from the vehicle's MDF4 file
//!   ([`replay::combined_motor_keys`]);
//! - [`stream`]: the same session fed one sample at a time by the caller's own loop (the
//!   Python package's streaming `Diagnoser`), with a recording's conventions applied;
//! - [`record`]: the logs of spec/channels.md (`--record`);
//! - [`diagnosis`]: `diagnosis.json` (spec/diagnosis-output.md); [`score`]: its scoring rules;
//! - [`dem`]: the event memory (DTC status per operation cycle, `wheeldiag_core::dem`) that
//!   `diagnosis.json` carries (docs/extensions/diagnosis-output.md);
//! - [`output`], [`table`]: atomic output folders, trace tables;
//! - [`Error`] ([`ErrorKind`]): what can go wrong, naming the file, key or line.

pub mod collect;
pub mod dem;
pub mod diagnose;
pub mod diagnose_run;
pub mod diagnosis;
mod error;
pub mod memory;
pub mod output;
pub mod record;
pub mod replay;
pub mod scheme;
pub mod score;
pub mod simulate;
pub mod stream;
pub mod table;

pub use error::{BoxError, Error, ErrorKind, MapProblem, Result, RowProblem, SettingError};
