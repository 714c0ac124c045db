//! Replay speed over an hour (BENCHMARKS.md, issue 6): an hour of recording (vehicle log at
//! 1 kHz, four motor logs at 20 kHz) through the whole `wheeldiag diagnose` path (reading,
//! time merge, integrated diagnosis, `diagnosis.json` and the residual traces, no plots), in
//! each log format, reported as wall time, times real time and nanoseconds per motor row.
//!
//! The recording is made once by the project's simulator (a varied drive: a 5-minute
//! urban/extra-urban speed cycle, a lane change every minute, a fault every 10 minutes) and
//! cached under `--cache` (default `/var/tmp/wheeldiag-bench-hour/`) as `FORMAT-Nmin/`; a format
//! not cached yet is converted from one that is (values are copied exactly, so every format
//! holds the same samples) or simulated if none is. An hour is 16 GB in MDF4, 12 GB in Parquet
//! and 32 GB in CSV: with `--evict` (the default for recordings of 30 minutes and more) a
//! conversion deletes its source, so that one hour-long recording is on disk at a time.
//!
//! ```sh
//! cargo bench -p wheeldiag-session --bench replay_hour   # mf4, parquet: 60 min; csv: 5 min
//! cargo bench -p wheeldiag-session --bench replay_hour -- --formats mf4 --minutes 1
//! ```

use anyhow::{Context, Result, bail};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;
use wheeldiag_core::{MotorId, MotorSample, VehicleSample};
use wheeldiag_logs::{self as log, Format};
use wheeldiag_session::diagnose::{DiagnoseConfig, execute};
use wheeldiag_session::record::Recorder;
use wheeldiag_sim::run::{MotorTrace, Observer, VehicleTrace, run};

/// Default recording length per format, minutes: an hour where the disk holds it.
fn default_minutes(f: Format) -> u32 {
    match f {
        Format::Csv => 5,
        Format::Parquet | Format::Mf4 => 60,
    }
}

struct Args {
    formats: Vec<Format>,
    minutes: Option<u32>,
    cache: PathBuf,
    evict: Option<bool>,
}

fn args() -> Result<Args> {
    let mut a = Args {
        formats: vec![Format::Mf4, Format::Parquet, Format::Csv],
        minutes: None,
        cache: PathBuf::from("/var/tmp/wheeldiag-bench-hour"),
        evict: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--formats" => {
                let v = it.next().context("--formats needs a value")?;
                a.formats = v
                    .split(',')
                    .map(|s| match s {
                        "csv" => Ok(Format::Csv),
                        "parquet" => Ok(Format::Parquet),
                        "mf4" => Ok(Format::Mf4),
                        o => bail!("unknown format {o:?}"),
                    })
                    .collect::<Result<_>>()?;
            }
            "--minutes" => a.minutes = Some(it.next().context("--minutes N")?.parse()?),
            "--cache" => a.cache = it.next().context("--cache DIR")?.into(),
            "--evict" => a.evict = Some(true),
            "--no-evict" => a.evict = Some(false),
            // `cargo bench` passes `--bench`.
            "--bench" => {}
            "--help" | "-h" => {
                println!(
                    "replay_hour [--formats mf4,parquet,csv] [--minutes N] [--cache DIR] [--evict|--no-evict]"
                );
                std::process::exit(0);
            }
            o => bail!("unknown argument {o:?} (try --help)"),
        }
    }
    Ok(a)
}

/// The scenario of an `minutes`-long varied drive.
fn scenario(minutes: u32) -> String {
    let duration = f64::from(minutes) * 60.0;
    // A 5-minute cycle: urban stop-and-go, then extra-urban and motorway speeds (m/s).
    let cycle = [
        (0.0, 8.0),
        (40.0, 14.0),
        (60.0, 5.0),
        (90.0, 16.0),
        (120.0, 22.0),
        (150.0, 30.0),
        (210.0, 33.0),
        (240.0, 25.0),
        (270.0, 12.0),
    ];
    let mut speed = Vec::new();
    let mut steer = vec!["[0.0, 0.0]".to_string()];
    let mut faults = String::new();
    let mut t0 = 0.0;
    while t0 < duration {
        for (t, v) in cycle {
            if t0 + t <= duration {
                speed.push(format!("[{:.1}, {v:.1}]", t0 + t));
            }
        }
        t0 += 300.0;
    }
    // A lane change (single sine-like steer, 0.02 rad) every minute.
    for k in 0..minutes {
        let t = f64::from(k) * 60.0 + 30.0;
        for (dt, a) in [(0.0, 0.0), (0.8, 0.02), (2.0, -0.02), (2.8, 0.0)] {
            steer.push(format!("[{:.1}, {a}]", t + dt));
        }
    }
    let kinds = [
        ("sensor.yaw_rate", "offset", 0.2),
        ("motor.fl.current_a", "gain", 0.8),
        ("sensor.wheel_speed.rr", "offset", 0.9),
        ("motor.rl.position", "offset", 0.3),
        ("sensor.ax", "offset", 1.0),
        ("motor.fr.current_b", "gain", 1.2),
    ];
    let mut k = 0;
    let mut start = 45.0;
    while start + 2.0 < duration {
        let (target, kind, value) = kinds[k % kinds.len()];
        faults += &format!(
            "[[fault]]\ntarget = \"{target}\"\nkind = \"{kind}\"\nvalue = {value}\nstart = {start:.1}\nend = {:.1}\n",
            start + 2.0
        );
        k += 1;
        start += 600.0;
    }
    format!(
        "name = \"bench-{minutes}min\"\nduration = {duration:.1}\nseed = 42\n[initial]\nvx = 8.0\n[driver]\nspeed = [{}]\nsteer = [{}]\n{faults}",
        speed.join(", "),
        steer.join(", ")
    )
}

/// Writes the measurement logs of a run, nothing else.
struct Record {
    rec: Recorder,
    error: Option<wheeldiag_session::Error>,
}

impl Record {
    fn keep(&mut self, r: wheeldiag_session::Result<()>) -> ControlFlow<()> {
        wheeldiag_session::collect::keep_error(&mut self.error, r)
    }
}

impl Observer for Record {
    fn vehicle(&mut self, s: &VehicleSample, _: &VehicleTrace) -> ControlFlow<()> {
        let r = self.rec.vehicle(s);
        self.keep(r)
    }

    fn motor(&mut self, m: MotorId, s: &MotorSample, _: &MotorTrace) -> ControlFlow<()> {
        let r = self.rec.motor(m.index(), s);
        self.keep(r)
    }
}

fn folder(cache: &Path, f: Format, minutes: u32) -> PathBuf {
    cache.join(format!("{}-{minutes}min", f.extension()))
}

/// A cached recording is complete once its `meta.toml` is written (last).
fn complete(dir: &Path) -> bool {
    dir.join("meta.toml").is_file()
}

fn simulate(dir: &Path, format: Format, minutes: u32) -> Result<()> {
    let text = scenario(minutes);
    let (scenario, setup) = wheeldiag_session::simulate::scenario_from_text(&text, "bench")?;
    let rec = Recorder::create(dir, format, true, &["fl", "fr", "rl", "rr"])?;
    let mut obs = Record { rec, error: None };
    let started = Instant::now();
    run(&scenario, &setup, &mut obs)?;
    if let Some(e) = obs.error.take() {
        return Err(e.into());
    }
    obs.rec.finish()?;
    std::fs::write(dir.join("scenario.toml.txt"), &text)?;
    wheeldiag_session::simulate::write_meta(dir, &scenario, &setup.motor)?;
    eprintln!(
        "  simulated {minutes} min into {} in {:.0} s",
        dir.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Copies every log of `from` into `to` in `format`, value for value.
fn convert(from: &Path, to: &Path, format: Format) -> Result<()> {
    let started = Instant::now();
    std::fs::create_dir_all(to)?;
    for stem in ["vehicle", "motor_fl", "motor_fr", "motor_rl", "motor_rr"] {
        let src_path = Format::ALL
            .iter()
            .map(|f| from.join(format!("{stem}.{}", f.extension())))
            .find(|p| p.is_file())
            .with_context(|| format!("{}: no {stem} log", from.display()))?;
        let mut src = log::open(&src_path)?;
        let names: Vec<String> = src.columns().to_vec();
        let cols: Vec<&str> = names.iter().map(String::as_str).collect();
        let mut sink = log::create(&to.join(format!("{stem}.{}", format.extension())), &cols)?;
        let mut row = vec![0.0; cols.len()];
        while src.next_row(&mut row)? {
            sink.write_row(&row)?;
        }
        sink.finish()?;
    }
    std::fs::copy(from.join("meta.toml"), to.join("meta.toml"))?;
    eprintln!(
        "  converted {} into {} in {:.0} s",
        from.display(),
        to.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The cached recording of `format`, made if needed.
fn ensure(cache: &Path, format: Format, minutes: u32, evict: bool) -> Result<PathBuf> {
    let dir = folder(cache, format, minutes);
    if complete(&dir) {
        return Ok(dir);
    }
    if dir.exists() {
        std::fs::remove_dir_all(&dir)?;
    }
    let source = Format::ALL
        .into_iter()
        .map(|f| folder(cache, f, minutes))
        .find(|d| complete(d));
    match source {
        Some(src) => {
            convert(&src, &dir, format)?;
            if evict {
                std::fs::remove_dir_all(&src)?;
            }
        }
        None => simulate(&dir, format, minutes)?,
    }
    Ok(dir)
}

fn size_of(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok()?.metadata().ok())
                .map(|m| m.len())
                .sum()
        })
        .unwrap_or(0)
}

fn main() -> Result<()> {
    let a = args()?;
    std::fs::create_dir_all(&a.cache)?;
    println!(
        "| format | recording | size | diagnose wall | x real time | ns / motor row | events |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for format in a.formats {
        let minutes = a.minutes.unwrap_or_else(|| default_minutes(format));
        let evict = a.evict.unwrap_or(minutes >= 30);
        let rec = ensure(&a.cache, format, minutes, evict)?;
        let out = a.cache.join(format!("out-{}", format.extension()));
        let cfg = DiagnoseConfig::new(&rec, Some(&out), &[], false)?;
        let started = Instant::now();
        // No plots: `DiagnoseConfig::new(.., false)` never calls the figures.
        let report = execute(&cfg, &|_, _, _| Ok(Vec::new()))?;
        let wall = started.elapsed().as_secs_f64();
        let r = report.replay;
        println!(
            "| {} | {:.0} s ({} vehicle + {} motor rows) | {:.2} GB | {wall:.2} s | {:.0}x | {:.1} | {} |",
            format.extension(),
            r.duration,
            r.vehicle_samples,
            r.motor_samples,
            size_of(&rec) as f64 / 1e9,
            r.duration / wall,
            wall * 1e9 / r.motor_samples.max(1) as f64,
            report.diagnosis.events.len()
        );
        std::fs::remove_dir_all(&out).ok();
    }
    Ok(())
}
