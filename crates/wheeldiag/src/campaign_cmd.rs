//! `wheeldiag campaign` (with `merge`) and `wheeldiag calibrate`: arguments to the campaign
//! crate's calls, the summary lines, the progress bar.

use crate::cli::{CalibrateArgs, CampaignAction, CampaignArgs};
use anyhow::{Context, Result, anyhow};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use wheeldiag_campaign::exec::{ExecOptions, Shard};
use wheeldiag_campaign::{CampaignReport, calibrate as cal, load, merge, run, shard_env, write};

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
pub fn campaign(args: CampaignArgs, quiet: bool) -> Result<()> {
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
    let shard = shard_of(args.shard, args.shard_count)?;
    let c = load(&file)?;
    let out = args.out.unwrap_or_else(|| {
        let base = PathBuf::from("out").join(format!("campaign-{}", c.spec.name));
        match shard {
            Some(s) => base.join(format!("shard-{}-of-{}", s.k, s.n)),
            None => base,
        }
    });
    let opts = ExecOptions {
        jobs: args.jobs,
        shard,
        baseline: args.baseline,
    };
    let report = if quiet {
        run(&file, &out, &opts, &())?
    } else {
        run(&file, &out, &opts, &crate::progress::RunsBar::new()?)?
    };
    if !quiet {
        summary(&report);
    }
    Ok(())
}

/// Runs `wheeldiag calibrate`.
pub fn calibrate(args: CalibrateArgs, quiet: bool) -> Result<()> {
    let c = load(&args.file)?;
    let opts = cal::CalibrateOptions {
        false_alarms_per_hour: args.false_alarms_per_hour,
        margin: args.margin,
        fail_times: args.debounce,
        jobs: args.jobs,
        fit: args.fit,
        sequential: args.sequential,
    };
    let cal = cal::calibrate(&c, &opts)?;
    let text = cal.to_toml(&args.file.display().to_string(), &opts);
    match args.out {
        Some(p) => {
            wheeldiag_session::output::write_file(&p, text.as_bytes())?;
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

/// `--shard`, or the array job's from the environment (`wheeldiag_campaign::shard_env`);
/// variables that are not valid Unicode are not ours and are left out.
fn shard_of(shard: Option<Shard>, shard_count: Option<u64>) -> Result<Option<Shard>> {
    let env: HashMap<String, String> = std::env::vars_os()
        .filter_map(|(k, v)| Some((k.into_string().ok()?, v.into_string().ok()?)))
        .collect();
    shard_env::resolve(shard, shard_count, &env)
        .context("--shard is not given and the array job's environment gives no valid shard")
}
