//! The progress bar of `wheeldiag campaign` on stderr (indicatif), as the campaign crate's
//! [`Progress`]: made when the runs start, cleared when they end.

use anyhow::{Result, anyhow};
use indicatif::{ProgressBar, ProgressStyle};
use std::sync::OnceLock;
use wheeldiag_campaign::exec::Progress;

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
