//! `wheeldiag campaign FILE --out DIR`: Monte Carlo campaigns (docs/campaigns.md). A campaign
//! file ([`spec`]) is expanded into runs by seeded sampling ([`sample`]); the runs are
//! simulated and diagnosed in parallel ([`exec`]), scored into `metrics.json` ([`metrics`])
//! and shown in `index.html` ([`html`]). `--shard K/N` runs one slice, [`merge`] combines
//! slices; [`calibrate`] chooses thresholds from fault-free runs.
//!
//! The output folder holds `campaign.toml` (the campaign file as given), `runs.jsonl` (one
//! line per run: what was sampled, the events of each variant), `metrics.json`, `index.html`
//! and `worst/NAME.toml` (the worst runs as scenario files, for `wheeldiag simulate`).

pub mod calibrate;
pub mod exec;
pub mod html;
pub mod merge;
pub mod metrics;
pub mod sample;
pub mod spec;

use anyhow::{Context, Result, anyhow};
use exec::{Campaign, ExecOptions, RunRecord, Shard};
use std::io::Write;
use std::path::{Path, PathBuf};
use wheeldiag_session::output::OutputDir;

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
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Campaign::new(&text, &path.display().to_string())
}

/// Runs the campaign file at `path` (or one shard of it) and writes `out`.
pub fn run(path: &Path, out: &Path, opts: &ExecOptions) -> Result<CampaignReport> {
    let c = load(path)?;
    let started = std::time::Instant::now();
    let records = exec::execute(&c, opts)?;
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
    std::fs::write(p.join("campaign.toml"), &c.text)?;
    if let Some(s) = shard {
        std::fs::write(p.join("shard.txt"), format!("{}/{}\n", s.k, s.n))?;
    }
    let mut f = std::io::BufWriter::new(std::fs::File::create(p.join("runs.jsonl"))?);
    f.write_all(records_jsonl(records)?.as_bytes())?;
    f.flush()?;
    let m = metrics::metrics(&c.spec.name, c.spec.seed, records);
    std::fs::write(
        p.join("metrics.json"),
        serde_json::to_string_pretty(&m)? + "\n",
    )?;
    let worst = p.join("worst");
    std::fs::create_dir_all(&worst)?;
    for w in &m.worst {
        std::fs::write(worst.join(format!("{}.toml", w.name)), c.scenario(w.index))?;
    }
    let page = html::render(c, records, &m, shard).map_err(|e| anyhow!("index.html: {e:#}"))?;
    std::fs::write(p.join("index.html"), page)?;
    Ok((dir.commit()?, m))
}

/// `wheeldiag campaign` arguments.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct CampaignArgs {
    /// `merge`: combine shard outputs.
    #[command(subcommand)]
    pub action: Option<CampaignAction>,
    /// The campaign file (TOML, docs/campaigns.md).
    #[arg(required = true)]
    pub file: Option<PathBuf>,
    /// Output folder (replaced if it exists); default out/campaign-NAME.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads; default: all cores.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Also run the baseline diagnosers (fixed thresholds, r1-r4 only, low level alone).
    #[arg(long)]
    pub baseline: bool,
    /// Run only slice K of N (K = 1..N); combine the slices with `campaign merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
}

/// Subcommands of `wheeldiag campaign`.
#[derive(Debug, clap::Subcommand)]
pub enum CampaignAction {
    /// Combine the output folders of `--shard` slices into one result.
    Merge {
        /// The slice folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder of the merged result.
        #[arg(long)]
        out: PathBuf,
    },
}

/// `wheeldiag calibrate` arguments.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// The campaign file whose runs, without their faults, are the fault-free data.
    pub file: PathBuf,
    /// Target false alarms per fault-free hour.
    #[arg(long, default_value_t = 1.0)]
    pub false_alarms_per_hour: f64,
    /// Factor on the thresholds above the observed peaks.
    #[arg(long, default_value_t = 1.2)]
    pub margin: f64,
    /// Candidate debounce times of the high level, s.
    #[arg(long, value_delimiter = ',', default_value = "0.04,0.08,0.16")]
    pub debounce: Vec<f64>,
    /// Worker threads; default: all cores.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Write the `[diagnosis]` table here (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn summary(r: &CampaignReport) {
    let f = &r.metrics.full;
    let pct = |x: Option<f64>| x.map_or("-".into(), |v| format!("{:.1} %", 100.0 * v));
    println!(
        "{} runs in {:.1} s ({:.1} runs/s): {} faults, detected {}, isolation accuracy {}, {} false alarms ({} per fault-free hour), delay p50 {} ms p90 {} ms",
        r.runs,
        r.seconds,
        r.runs as f64 / r.seconds.max(1e-9),
        f.rates.faults,
        pct(f.rates.detection_rate),
        pct(f.rates.isolation_accuracy),
        f.false_alarms,
        f.false_alarms_per_hour
            .map_or("-".into(), |x| format!("{x:.1}")),
        f.rates
            .delay_ms
            .p50
            .map_or("-".into(), |x| format!("{x:.0}")),
        f.rates
            .delay_ms
            .p90
            .map_or("-".into(), |x| format!("{x:.0}")),
    );
    println!("wrote {}", r.out.display());
}

/// Runs `wheeldiag campaign`.
pub fn command(args: CampaignArgs, quiet: bool) -> Result<()> {
    if let Some(CampaignAction::Merge { dirs, out }) = args.action {
        let refs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
        let (c, records, missing) = merge::combine(&refs)?;
        if !missing.is_empty() {
            eprintln!(
                "warning: {} of {} runs are in none of the folders (first missing: {})",
                missing.len(),
                c.spec.runs,
                missing.first().copied().unwrap_or(0)
            );
        }
        let (out, metrics) = write(&c, &records, &out, None)?;
        if !quiet {
            summary(&CampaignReport {
                out,
                metrics,
                runs: records.len(),
                seconds: 0.0,
            });
        }
        return Ok(());
    }
    let file = args
        .file
        .ok_or_else(|| anyhow!("a campaign file is required"))?;
    let c = load(&file)?;
    let out = args.out.unwrap_or_else(|| {
        let base = PathBuf::from("out").join(format!("campaign-{}", c.spec.name));
        match args.shard {
            Some(s) => base.join(format!("shard-{}-of-{}", s.k, s.n)),
            None => base,
        }
    });
    let opts = ExecOptions {
        jobs: args.jobs,
        shard: args.shard,
        baseline: args.baseline,
        progress: !quiet,
    };
    let report = run(&file, &out, &opts)?;
    if !quiet {
        summary(&report);
    }
    Ok(())
}

/// Runs `wheeldiag calibrate`.
pub fn calibrate_command(args: CalibrateArgs, quiet: bool) -> Result<()> {
    let c = load(&args.file)?;
    let opts = calibrate::CalibrateOptions {
        false_alarms_per_hour: args.false_alarms_per_hour,
        margin: args.margin,
        fail_times: args.debounce,
        jobs: args.jobs,
    };
    let cal = calibrate::calibrate(&c, &opts)?;
    let text = cal.to_toml(&args.file.display().to_string(), &opts);
    match args.out {
        Some(p) => {
            std::fs::write(&p, &text).with_context(|| format!("cannot write {}", p.display()))?;
            if !quiet {
                println!(
                    "{} fault-free runs ({:.3} h): debounce {} s, threshold scales {:?}, low level {:.3}; wrote {}",
                    cal.runs,
                    cal.hours,
                    cal.fail_time,
                    cal.scale.map(|k| (k * 1000.0).round() / 1000.0),
                    cal.low_scale,
                    p.display()
                );
            }
        }
        None => print!("{text}"),
    }
    Ok(())
}
