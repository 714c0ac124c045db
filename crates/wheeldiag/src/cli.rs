//! Command-line arguments (clap) and dispatch. Raw arguments become a validated configuration
//! (e.g. [`wheeldiag_session::simulate::SimulateConfig`]) before any work starts; the commands
//! themselves are the library crates' (session, report, campaign), their output lines are
//! printed here.

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Fault diagnosis for electric vehicles with in-wheel motors.
#[derive(Debug, Parser)]
#[command(name = "wheeldiag", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// Print nothing but errors.
    #[arg(long, short, global = true)]
    pub quiet: bool,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario file (spec/scenario.md): trace, plots, diagnosis.json, optional recording.
    Simulate {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Output folder (replaced if it exists); default out/NAME.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write the measurement logs of spec/channels.md into OUT/record/.
        #[arg(long)]
        record: bool,
        /// Format of the recorded logs.
        #[arg(long, value_enum, default_value = "csv", requires = "record")]
        format: LogFormat,
        /// Skip the PNG plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Run every scenario of a folder (the seed paper's experiments) and write one
    /// self-contained HTML report, OUT/index.html, next to each run's output folder.
    Paper {
        /// Report folder (replaced if it exists).
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
        /// Folder of scenario files (*.toml).
        #[arg(long, default_value = "scenarios/paper")]
        scenarios: PathBuf,
    },
    /// Diagnose a recording folder (spec/channels.md: vehicle and motor logs in CSV, Parquet or
    /// MDF4, and meta.toml): diagnosis.json, residual traces and plots, as `simulate` writes them.
    Diagnose {
        /// The recording folder (e.g. OUT/record of `simulate --record`).
        recording: PathBuf,
        /// Output folder (replaced if it exists); default out/NAME-diagnosis.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Channel map for logs whose names differ: OURS=THEIRS or OURS=THEIRS*SCALE (unit
        /// factor to SI), e.g. `--map yaw_rate=YawRate_deg*0.0174533`. Repeatable; overrides
        /// meta.toml's [channels].
        #[arg(long = "map", value_name = "OURS=THEIRS[*SCALE]")]
        map: Vec<String>,
        /// Skip the PNG plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Run a Monte Carlo campaign (docs/campaigns.md): metrics.json, index.html; `merge` combines shards.
    Campaign(CampaignArgs),
    /// Choose thresholds and debounce from a campaign's runs without faults.
    Calibrate(CalibrateArgs),
    /// Structural analysis of the diagnoser (docs/analysis.md): fault signatures of r1-r14 and
    /// r_θ, detectability, isolability, MSO sets, proposed tests, the pairs that stay
    /// non-isolable and why.
    Analyze {
        /// A structural model file (TOML, the schema of crates/analyze/model/wheeldiag.toml;
        /// default: that model, the diagnoser's, built in).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Also write analysis.txt, analysis.md and analysis.json into this folder (replaced
        /// if it exists).
        #[arg(long)]
        out: Option<PathBuf>,
        /// What to print.
        #[arg(long, value_enum, default_value = "text")]
        format: AnalyzeFormat,
        /// Largest number of MSO sets enumerated in one scope (a scope with more reports none).
        #[arg(long, default_value_t = 2_000_000)]
        mso_limit: usize,
    },
    /// Write the diagnoser as an FMI Co-Simulation FMU for linux x86-64 (docs/fmu.md): the
    /// `motor` unit (low level of one drive) or the `vehicle` unit (high level and Table 6).
    Fmu {
        /// Which unit.
        #[arg(value_enum)]
        unit: FmuUnit,
        /// FMI version: 2 (FMI 2.0) or 3 (FMI 3.0).
        #[arg(long, value_parser = clap::value_parser!(u8).range(2..=3))]
        fmi: u8,
        /// The FMU file to write (replaced atomically if it exists).
        #[arg(long)]
        out: PathBuf,
        /// A recording's meta.toml whose [vehicle], [motor], [inverter], [diagnosis] and
        /// [rates] give the parameter defaults (default: the presets).
        #[arg(long)]
        meta: Option<PathBuf>,
        /// The compiled libwheeldiag_fmu.so (default: $WHEELDIAG_FMU_LIBRARY, else next to
        /// this executable or in ../lib from it).
        #[arg(long)]
        library: Option<PathBuf>,
    },
    /// Drive N simulated hours of fault-free mixed driving through the diagnoser (ignition
    /// cycles, stops, sine / lane-change / step steer, changing roads): false alarms, the
    /// learnt quantities every minute, memory; OUT/summary.json, learnt.csv, index.html.
    Soak(SoakArgs),
    /// List the built-in vehicle, motor and sensor presets with every parameter, unit and source.
    Presets {
        /// Show only this preset.
        name: Option<String>,
    },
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
    /// Run only slice K of N (K = 1..N); combine the slices with `campaign merge`. Without it,
    /// an array job's variables give K/N (docs/campaigns.md, "K/N from the array job"): Slurm's
    /// SLURM_ARRAY_TASK_ID (K = id - SLURM_ARRAY_TASK_MIN + 1) of SLURM_ARRAY_TASK_COUNT, a
    /// Kubernetes indexed Job's JOB_COMPLETION_INDEX (0-based) of --shard-count or
    /// WHEELDIAG_SHARD_COUNT, AWS Batch's AWS_BATCH_JOB_ARRAY_INDEX (0-based) of
    /// AWS_BATCH_JOB_ARRAY_SIZE; none set: the whole campaign.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<wheeldiag_campaign::exec::Shard>,
    /// The number of shards N of a Kubernetes indexed Job (its `completions`), which
    /// JOB_COMPLETION_INDEX does not tell; overrides WHEELDIAG_SHARD_COUNT.
    #[arg(long, value_name = "N", conflicts_with = "shard")]
    pub shard_count: Option<u64>,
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

/// `wheeldiag soak` arguments.
#[derive(Debug, clap::Args)]
pub struct SoakArgs {
    /// Simulated hours.
    #[arg(long, default_value_t = 10.0)]
    pub hours: f64,
    /// Simulated minutes instead of hours (a short soak).
    #[arg(long, conflicts_with = "hours")]
    pub minutes: Option<f64>,
    /// Seed of the drive: the same seed gives the same soak.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Shortest and longest ignition cycle, minutes.
    #[arg(long, value_delimiter = ',', default_value = "20,40")]
    pub cycle_minutes: Vec<f64>,
    /// One diagnoser through all cycles (learnt quantities carried over) instead of a fresh
    /// diagnoser per ignition cycle.
    #[arg(long)]
    pub keep_diagnoser: bool,
    /// Output folder (replaced if it exists).
    #[arg(long, default_value = "out/soak")]
    pub out: PathBuf,
    /// Skip the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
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
    /// Fit the high-level thresholds' shapes (all their terms) to this quantile of the
    /// fault-free sustained residuals first, then scale them to the false-alarm budget.
    #[arg(long, value_name = "QUANTILE")]
    pub fit: Option<f64>,
    /// Also choose the sequential test (CUSUM on |r| / threshold) from the fault-free runs: per
    /// residual a drift among 0.3-0.7 of the threshold, up to this one (e.g. 0.7), and its
    /// decision threshold from the runs' peak sums.
    #[arg(long, value_name = "DRIFT")]
    pub sequential: Option<f64>,
    /// Write the `[diagnosis]` table here (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The output of `analyze --format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum AnalyzeFormat {
    /// Plain text.
    Text,
    /// JSON (schema `wheeldiag.analysis.v1`, with the model's structure; read by
    /// scripts/analyze/fdt_check.py).
    Json,
    /// Markdown, with the proposed tests' equations (docs/analysis.md).
    Markdown,
}

/// A unit of `fmu`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FmuUnit {
    /// The low level of one drive, at the motor-control rate.
    Motor,
    /// The high level and the Table 6 integration, at the vehicle rate.
    Vehicle,
}

/// A log format of `--format` (the formats of [`wheeldiag_logs::Format`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    /// Comma-separated values with a header row (`.csv`).
    Csv,
    /// Apache Parquet (`.parquet`).
    Parquet,
    /// ASAM MDF 4 (`.mf4`).
    Mf4,
}

impl From<LogFormat> for wheeldiag_logs::Format {
    fn from(f: LogFormat) -> Self {
        match f {
            LogFormat::Csv => wheeldiag_logs::Format::Csv,
            LogFormat::Parquet => wheeldiag_logs::Format::Parquet,
            LogFormat::Mf4 => wheeldiag_logs::Format::Mf4,
        }
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate {
            scenario,
            out,
            record,
            format,
            no_plots,
        } => {
            let record = record.then_some(format.into());
            let cfg = wheeldiag_session::simulate::SimulateConfig::new(
                &scenario,
                out.as_deref(),
                record,
                !no_plots,
            )?;
            let report = wheeldiag_session::simulate::execute(&cfg, &draw_figures)?;
            if !cli.quiet {
                let r = &report.run;
                println!(
                    "{}: {:.3} s simulated ({} vehicle samples, {} motor ticks x {} motors) in {:.3} s wall ({:.0}x real time)",
                    cfg.scenario.name,
                    r.duration,
                    r.vehicle_samples,
                    r.motor_ticks,
                    if cfg.scenario.kind == wheeldiag_sim::scenario::ScenarioKind::Vehicle {
                        4
                    } else {
                        1
                    },
                    report.seconds,
                    r.duration / report.seconds.max(1e-9)
                );
                print_events(&report.diagnosis);
                println!("wrote {}", report.out.display());
            }
            Ok(())
        }
        Command::Paper { out, scenarios } => {
            let cfg = wheeldiag_report::paper::PaperConfig::new(&scenarios, &out)?;
            let quiet = cli.quiet;
            let report = wheeldiag_report::paper::execute(&cfg, |name| {
                if !quiet {
                    println!("running {name}");
                }
            })?;
            if !quiet {
                for (name, s) in &report.experiments {
                    println!(
                        "  {name}: {} faults, {} detected, {} isolated, {} false alarms",
                        s.faults.len(),
                        s.detected(),
                        s.isolated(),
                        s.false_alarms.len()
                    );
                }
                println!("wrote {}", report.index.display());
            }
            Ok(())
        }
        Command::Diagnose {
            recording,
            out,
            map,
            no_plots,
        } => {
            let cfg = wheeldiag_session::diagnose::DiagnoseConfig::new(
                &recording,
                out.as_deref(),
                &map,
                !no_plots,
            )?;
            let report = wheeldiag_session::diagnose::execute(&cfg, &draw_figures)?;
            if !cli.quiet {
                let r = &report.replay;
                println!(
                    "{}: {:.3} s of recording ({} vehicle + {} motor samples, {} flagged) in {:.3} s wall",
                    report.diagnosis.scenario,
                    r.duration,
                    r.vehicle_samples,
                    r.motor_samples,
                    r.flagged,
                    report.seconds
                );
                if !r.clocks.is_empty() {
                    let held: Vec<String> =
                        r.held.iter().map(|(c, n)| format!("{c} in {n}")).collect();
                    println!(
                        "  clocked by {}; held between their samples: {}",
                        r.clocks.join(", "),
                        if held.is_empty() {
                            "none".to_string()
                        } else {
                            held.join(", ")
                        }
                    );
                }
                print_events(&report.diagnosis);
                println!("wrote {}", report.out.display());
            }
            Ok(())
        }
        Command::Campaign(args) => crate::campaign_cmd::campaign(args, cli.quiet),
        Command::Calibrate(args) => crate::campaign_cmd::calibrate(args, cli.quiet),
        Command::Soak(args) => crate::soak_cmd::soak(args, cli.quiet),
        Command::Analyze {
            model,
            out,
            format,
            mso_limit,
        } => crate::analyze_cmd::analyze(model.as_deref(), out.as_deref(), format, mso_limit),
        Command::Fmu {
            unit,
            fmi,
            out,
            meta,
            library,
        } => {
            let kind = match unit {
                FmuUnit::Motor => wheeldiag_fmu::UnitKind::Motor,
                FmuUnit::Vehicle => wheeldiag_fmu::UnitKind::Vehicle,
            };
            let version = if fmi == 2 {
                wheeldiag_fmu::FmiVersion::V2
            } else {
                wheeldiag_fmu::FmiVersion::V3
            };
            let r = wheeldiag_fmu::package::make(
                kind,
                version,
                meta.as_deref(),
                library.as_deref(),
                &out,
            )?;
            if !cli.quiet {
                println!(
                    "wrote {} (FMI {fmi}.0 Co-Simulation, {} unit: {} variables, {} parameters, {} bytes)",
                    r.path.display(),
                    kind.as_str(),
                    r.variables,
                    r.parameters,
                    r.bytes
                );
            }
            Ok(())
        }
        Command::Presets { name } => {
            print!("{}", crate::presets_cmd::listing(name.as_deref())?);
            Ok(())
        }
    }
}

/// The plots of a run (`simulate`, `diagnose`).
fn draw_figures(
    scenario: &wheeldiag_sim::scenario::Scenario,
    run: &wheeldiag_session::collect::Collector,
    dir: &std::path::Path,
) -> Result<Vec<PathBuf>, wheeldiag_session::BoxError> {
    Ok(wheeldiag_report::figures::draw(scenario, run, dir)?)
}

/// Prints a diagnosis's events, one a line.
fn print_events(d: &wheeldiag_session::diagnosis::DiagnosisFile) {
    for e in &d.events {
        println!(
            "  {:8.3} s  {}{}{}",
            e.detected_at,
            e.fault,
            if e.tolerable { " (tolerable)" } else { "" },
            e.cleared_at
                .map(|c| format!(", cleared at {c:.3} s"))
                .unwrap_or_default()
        );
    }
    if d.events.is_empty() {
        println!("  no fault diagnosed");
    }
}
