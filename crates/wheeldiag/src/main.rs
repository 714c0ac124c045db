//! The `wheeldiag` binary: parse arguments, run one command, report errors.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = wheeldiag::cli::Cli::parse();
    match wheeldiag::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
