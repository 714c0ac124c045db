//! The progress bars on stderr (indicatif): `wheeldiag campaign`'s, as the campaign crate's
//! [`Progress`], made when the runs start, cleared when they end; `wheeldiag soak`'s
//! ([`MinutesBar`]).

use anyhow::{Result, anyhow};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::OnceLock;
use wheeldiag_campaign::exec::Progress;
use wheeldiag_campaign::soak::SoakProgress;

/// A bar of runs done.
pub struct RunsBar {
    style: ProgressStyle,
    bar: OnceLock<ProgressBar>,
}

impl RunsBar {
    /// A bar, shown once the runs start.
    pub fn new() -> Result<Self> {
        let style =
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {per_sec}  ETA {eta}  {msg}")
                .map_err(|e| anyhow!("progress bar: {e}"))?;
        Ok(RunsBar {
            style,
            bar: OnceLock::new(),
        })
    }
}

impl Progress for RunsBar {
    fn start(&self, runs: u64) {
        let bar = ProgressBar::new(runs);
        bar.set_style(self.style.clone());
        let _ = self.bar.set(bar);
    }

    fn run_done(&self) {
        if let Some(b) = self.bar.get() {
            b.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(b) = self.bar.get() {
            b.finish_and_clear();
        }
    }
}

/// The bar of `wheeldiag soak`: simulated minutes done, false alarms so far; hidden when
/// stderr is not a terminal or with `--quiet`.
pub struct MinutesBar {
    bar: ProgressBar,
}

impl MinutesBar {
    /// A bar, shown once the soak starts (unless `quiet` or stderr is not a terminal).
    pub fn new(quiet: bool) -> Result<Self> {
        let style = ProgressStyle::with_template(
            "{bar:40} {pos}/{len} simulated min  {per_sec}  ETA {eta}  {msg}",
        )
        .map_err(|e| anyhow!("progress bar: {e}"))?;
        let bar = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(0)
        };
        bar.set_style(style);
        Ok(MinutesBar { bar })
    }
}

impl SoakProgress for MinutesBar {
    fn start(&self, minutes: u64) {
        self.bar.set_length(minutes);
    }

    fn minute(&self, done: u64, false_alarms: usize) {
        self.bar.set_position(done);
        self.bar.set_message(format!("{false_alarms} false alarms"));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
