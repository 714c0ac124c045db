//! wheeldiag-campaign: Monte Carlo campaigns (docs/campaigns.md). A campaign file ([`spec`])
//! is expanded into runs by seeded sampling ([`sample`]); the runs are simulated and diagnosed
//! in parallel ([`exec`], rayon, in memory through `wheeldiag_session`), scored into
//! `metrics.json` ([`metrics`], by the session's scoring rules) and shown in `index.html`
//! ([`html`], figures drawn by `wheeldiag_report::plot`). `--shard K/N` runs one slice,
//! [`merge`] combines slices; [`calibrate`] chooses thresholds from fault-free runs (their
//! shapes fitted by [`fit`]); the table it chose is built into `wheeldiag_session::scheme`,
//! which `--baseline` runs as the `calibrated` and `sequential` variants. Arguments
//! and the progress bar are the binary's: [`exec::execute`] reports through [`exec::Progress`].
//!
//! The output folder holds `campaign.toml` (the campaign file as given), `runs.jsonl` (one
//! line per run: what was sampled, the events of each variant), `metrics.json`, `index.html`
//! and `worst/NAME.toml` (the worst runs as scenario files, for `wheeldiag simulate`).

pub mod calibrate;
mod error;
pub mod exec;
pub mod fit;
pub mod html;
pub mod merge;
pub mod metrics;
pub mod sample;
pub mod shard_env;
pub mod soak;
pub mod spec;

pub use error::{Chain, Error, Result};
use exec::{Campaign, ExecOptions, Progress, RunRecord, Shard};
use std::path::{Path, PathBuf};
use wheeldiag_session::output::{OutputDir, create_dir_in, write_in};

/// What a finished campaign (or merge) did.
#[derive(Debug)]
pub struct CampaignReport {
    /// The output folder.
    pub out: PathBuf,
    /// The metrics written.
    pub metrics: metrics::Metrics,
    /// Runs done here.
    pub runs: usize,
    /// Wall-clock time of the runs, s.
    pub seconds: f64,
}

/// Reads a campaign file.
pub fn load(path: &Path) -> Result<Campaign> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::File {
        action: "read",
        path: path.to_path_buf(),
        source,
    })?;
    Campaign::new(&text, &path.display().to_string())
}

/// Runs the campaign file at `path` (or one shard of it) and writes `out`; `progress` hears of
/// each finished run.
pub fn run(
    path: &Path,
    out: &Path,
    opts: &ExecOptions,
    progress: &dyn Progress,
) -> Result<CampaignReport> {
    let c = load(path)?;
    let started = std::time::Instant::now();
    let records = exec::execute(&c, opts, progress)?;
    let seconds = started.elapsed().as_secs_f64();
    let n = records.len();
    let (out, metrics) = write(&c, &records, out, opts.shard)?;
    Ok(CampaignReport {
        out,
        metrics,
        runs: n,
        seconds,
    })
}

/// One line per record.
pub fn records_jsonl(records: &[RunRecord]) -> Result<String> {
    let mut s = String::new();
    for r in records {
        s.push_str(&serde_json::to_string(r)?);
        s.push('\n');
    }
    Ok(s)
}

/// Writes the output folder of `records` (sorted by index) atomically.
pub fn write(
    c: &Campaign,
    records: &[RunRecord],
    out: &Path,
    shard: Option<Shard>,
) -> Result<(PathBuf, metrics::Metrics)> {
    let dir = OutputDir::create(out)?;
    let p = dir.path();
    write_in(&p.join("campaign.toml"), &c.text)?;
    if let Some(s) = shard {
        write_in(&p.join("shard.txt"), format!("{}/{}\n", s.k, s.n))?;
    }
    write_in(&p.join("runs.jsonl"), records_jsonl(records)?)?;
    let m = metrics::metrics_with(&c.spec.name, c.spec.seed, records, &c.spec.ftti);
    write_in(
        &p.join("metrics.json"),
        serde_json::to_string_pretty(&m)? + "\n",
    )?;
    let worst = p.join("worst");
    create_dir_in(&worst)?;
    for w in &m.worst {
        write_in(&worst.join(format!("{}.toml", w.name)), c.scenario(w.index))?;
    }
    let page = html::render(c, records, &m, shard).map_err(|e| Error::Page(Box::new(e)))?;
    write_in(&p.join("index.html"), page)?;
    Ok((dir.commit()?, m))
}
