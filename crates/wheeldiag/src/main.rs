//! The `wheeldiag` binary: parse arguments, run one command, report errors. A thin layer over
//! the library crates, as ripgrep's binary is:
//!
//! - [`cli`]: arguments (clap) to validated configurations, dispatch, the output lines;
//! - [`campaign_cmd`]: `campaign` (and `campaign merge`), `calibrate`;
//! - [`progress`]: the progress bars of `campaign` and `soak`;
//! - [`soak_cmd`]: the `soak` command;
//! - [`presets_cmd`]: the listing of `presets`;
//! - [`analyze_cmd`]: `analyze`, the structural analysis (`wheeldiag-analyze`).
//!
//! Below it: `wheeldiag-analyze` (the structural analysis), `wheeldiag-campaign` (campaigns),
//! `wheeldiag-report` (plots, the paper report with the structural analysis),
//! `wheeldiag-session` (one run: simulate, diagnose a recording, traces, `diagnosis.json`),
//! `wheeldiag-logs` (CSV / Parquet / MDF4), `wheeldiag-sim`, `wheeldiag-core`. Errors are
//! typed in those crates and become `anyhow` errors here; `{e:#}` prints each with its causes.

mod analyze_cmd;
mod campaign_cmd;
mod cli;
mod presets_cmd;
mod progress;
mod soak_cmd;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = cli::Cli::parse();
    match cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
