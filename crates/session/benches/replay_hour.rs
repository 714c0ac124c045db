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
//!
//! Issue 18, vehicle channels only (no motor logs): `--formats blf-vehicle,mf4-vehicle`. An hour
//! of the vehicle log alone is simulated (`mf4-vehicle-Nmin/`, one channel group) and encoded
//! into a BLF log of five CAN messages with a DBC (`blf-vehicle-Nmin/`: Intel and Motorola
//! integers with factors and offsets, a float, a multiplexed message, an extended identifier,
//! the GPS message at its fixes only; 5 frames per ms), replayed through `[can]`.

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

/// What is replayed.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// The full recording (vehicle and four motors) in a log format.
    Full(Format),
    /// The vehicle log alone, in one MDF4 channel group.
    VehicleMf4,
    /// The vehicle channels in a BLF log with a DBC.
    VehicleBlf,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Full(f) => f.extension(),
            Kind::VehicleMf4 => "mf4-vehicle",
            Kind::VehicleBlf => "blf-vehicle",
        }
    }
}

struct Args {
    formats: Vec<Kind>,
    minutes: Option<u32>,
    cache: PathBuf,
    evict: Option<bool>,
}

fn args() -> Result<Args> {
    let mut a = Args {
        formats: vec![
            Kind::Full(Format::Mf4),
            Kind::Full(Format::Parquet),
            Kind::Full(Format::Csv),
        ],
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
                        "csv" => Ok(Kind::Full(Format::Csv)),
                        "parquet" => Ok(Kind::Full(Format::Parquet)),
                        "mf4" => Ok(Kind::Full(Format::Mf4)),
                        "mf4-vehicle" => Ok(Kind::VehicleMf4),
                        "blf-vehicle" => Ok(Kind::VehicleBlf),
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
                    "replay_hour [--formats mf4,parquet,csv,mf4-vehicle,blf-vehicle] [--minutes N] [--cache DIR] [--evict|--no-evict]"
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

fn simulate(dir: &Path, format: Format, minutes: u32, motors: bool) -> Result<()> {
    let text = scenario(minutes);
    let (scenario, setup) = wheeldiag_session::simulate::scenario_from_text(&text, "bench")?;
    let wheels: &[&str] = if motors {
        &["fl", "fr", "rl", "rr"]
    } else {
        &[]
    };
    let rec = Recorder::create(dir, format, true, wheels)?;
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
        None => simulate(&dir, format, minutes, true)?,
    }
    Ok(dir)
}

/// The cached recording of `kind`, made if needed.
fn ensure_kind(cache: &Path, kind: Kind, minutes: u32, evict: bool) -> Result<PathBuf> {
    let vehicle_dir = cache.join(format!("mf4-vehicle-{minutes}min"));
    if matches!(kind, Kind::VehicleMf4 | Kind::VehicleBlf) && !complete(&vehicle_dir) {
        if vehicle_dir.exists() {
            std::fs::remove_dir_all(&vehicle_dir)?;
        }
        simulate(&vehicle_dir, Format::Mf4, minutes, false)?;
    }
    match kind {
        Kind::Full(f) => ensure(cache, f, minutes, evict),
        Kind::VehicleMf4 => Ok(vehicle_dir),
        Kind::VehicleBlf => {
            let dir = cache.join(format!("blf-vehicle-{minutes}min"));
            if !complete(&dir) {
                if dir.exists() {
                    std::fs::remove_dir_all(&dir)?;
                }
                can_bench::encode(&vehicle_dir, &dir)?;
            }
            Ok(dir)
        }
    }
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
        "| format | recording | size | diagnose wall | x real time | ns / row (motor rows, or vehicle rows without motors) | events |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for kind in a.formats {
        let minutes = a.minutes.unwrap_or(match kind {
            Kind::Full(f) => default_minutes(f),
            _ => 60,
        });
        let evict = a.evict.unwrap_or(minutes >= 30);
        let rec = ensure_kind(&a.cache, kind, minutes, evict)?;
        let out = a.cache.join(format!("out-{}", kind.name()));
        let cfg = DiagnoseConfig::new(&rec, Some(&out), &[], false)?;
        let started = Instant::now();
        // No plots: `DiagnoseConfig::new(.., false)` never calls the figures.
        let report = execute(&cfg, &|_, _, _| Ok(Vec::new()))?;
        let wall = started.elapsed().as_secs_f64();
        let r = report.replay;
        println!(
            "| {} | {:.0} s ({} vehicle + {} motor rows) | {:.2} GB | {wall:.2} s | {:.0}x | {:.1} | {} |",
            kind.name(),
            r.duration,
            r.vehicle_samples,
            r.motor_samples,
            size_of(&rec) as f64 / 1e9,
            r.duration / wall,
            wall * 1e9 / (r.motor_samples.max(r.vehicle_samples).max(1)) as f64,
            report.diagnosis.events.len()
        );
        std::fs::remove_dir_all(&out).ok();
    }
    Ok(())
}

/// A vehicle log encoded into CAN frames with a DBC, as `scripts/logs_interop.py` does with
/// cantools (the same DBC and bus cycle), for the BLF replay.
mod can_bench {
    use anyhow::{Context, Result};
    use std::io::BufWriter;
    use std::path::Path;
    use wheeldiag_logs::can::blf::BlfWriter;

    pub const DBC: &str = r#"VERSION ""

NS_ :

BS_:

BU_: Car

BO_ 768 Gps: 8 Car
 SG_ GpsSpeed : 0|16@1+ (0.002,-10) [-10|121] "m/s" Car

BO_ 784 Speed: 8 Car
 SG_ VehSpeed : 0|64@1- (1,0) [-100|100] "m/s" Car

BO_ 800 Imu: 8 Car
 SG_ LongAccel : 0|16@1- (0.0005,0) [-16|16] "m/s2" Car
 SG_ LatAccel : 16|16@1- (0.0005,0) [-16|16] "m/s2" Car
 SG_ YawRate : 39|16@0- (5E-005,0) [-1.6|1.6] "rad/s" Car
 SG_ SteerAngle : 55|16@0- (1E-005,0) [-0.3|0.3] "rad" Car

BO_ 816 Wheels: 8 Car
 SG_ WheelMux M : 0|8@1+ (1,0) [0|1] "" Car
 SG_ WhlSpd_FL m0 : 8|24@1+ (0.0001,-100) [-100|1500] "rad/s" Car
 SG_ WhlSpd_FR m0 : 32|24@1+ (0.0001,-100) [-100|1500] "rad/s" Car
 SG_ WhlSpd_RL m1 : 8|24@1+ (0.0001,-100) [-100|1500] "rad/s" Car
 SG_ WhlSpd_RR m1 : 32|24@1+ (0.0001,-100) [-100|1500] "rad/s" Car

BO_ 2566914880 TorqueCmd: 8 Car
 SG_ TrqCmd_FL : 7|16@0- (0.05,0) [-1600|1600] "N.m" Car
 SG_ TrqCmd_FR : 23|16@0- (0.05,0) [-1600|1600] "N.m" Car
 SG_ TrqCmd_RL : 39|16@0- (0.05,0) [-1600|1600] "N.m" Car
 SG_ TrqCmd_RR : 55|16@0- (0.05,0) [-1600|1600] "N.m" Car

SIG_VALTYPE_ 784 VehSpeed : 2;
"#;

    const MAP: &str = r#"[can]
log = "vehicle.blf"
dbc = "car.dbc"
[can.channels]
vx_gps = "GpsSpeed"
vx = "VehSpeed"
ax = "LongAccel"
ay = "LatAccel"
yaw_rate = "YawRate"
steer = "SteerAngle"
omega_fl = "WhlSpd_FL"
omega_fr = "WhlSpd_FR"
omega_rl = "WhlSpd_RL"
omega_rr = "WhlSpd_RR"
torque_cmd_fl = "TrqCmd_FL"
torque_cmd_fr = "TrqCmd_FR"
torque_cmd_rl = "TrqCmd_RL"
torque_cmd_rr = "TrqCmd_RR"
"#;

    /// Sets `size` bits of `raw` at DBC start bit `start` (Intel, or Motorola if `be`).
    fn put(p: &mut [u8; 8], start: u32, size: u32, be: bool, raw: u64) {
        for i in 0..size {
            let bit = (raw >> i) & 1;
            let pos = if be {
                // The MSB at `start` in the sawtooth numbering, LSB `size - 1` bits further.
                let msb = (start / 8) * 8 + (7 - start % 8);
                let lin = msb + size - 1 - i;
                (lin / 8) * 8 + (7 - lin % 8)
            } else {
                start + i
            };
            let (byte, b) = ((pos / 8) as usize, pos % 8);
            if let Some(x) = p.get_mut(byte) {
                *x |= (bit as u8) << b;
            }
        }
    }

    fn raw(v: f64, factor: f64, offset: f64, size: u32) -> u64 {
        let r = ((v - offset) / factor).round() as i64;
        (r as u64)
            & if size == 64 {
                u64::MAX
            } else {
                (1 << size) - 1
            }
    }

    /// Writes `to/vehicle.blf`, `to/car.dbc` and `to/meta.toml` from `from/vehicle.mf4`.
    pub fn encode(from: &Path, to: &Path) -> Result<()> {
        let started = std::time::Instant::now();
        std::fs::create_dir_all(to)?;
        let mut src = wheeldiag_logs::open(&from.join("vehicle.mf4"))?;
        let cols = src.columns().to_vec();
        let at = |n: &str| cols.iter().position(|c| c == n).context("column");
        let idx: Vec<usize> = wheeldiag_session::record::VEHICLE_COLUMNS
            .iter()
            .map(|c| at(c))
            .collect::<Result<_>>()?;
        let file = std::fs::File::create(to.join("vehicle.blf"))?;
        let mut w = BlfWriter::new(BufWriter::with_capacity(1 << 20, file))?;
        let mut row = vec![0.0; cols.len()];
        let mut first_fix: Option<u64> = None;
        let mut k = 0u64;
        let slot = 20e-6;
        while src.next_row(&mut row)? {
            let v = |i: usize| {
                idx.get(i)
                    .and_then(|&c| row.get(c))
                    .copied()
                    .unwrap_or(f64::NAN)
            };
            let t = v(0);
            // GPS at its fixes: from the first valid row, every 100th (10 Hz of 1 kHz).
            if !v(5).is_nan() && first_fix.is_none() {
                first_fix = Some(k);
            }
            if first_fix.is_some_and(|f| (k - f) % 100 == 0) {
                let mut p = [0u8; 8];
                put(&mut p, 0, 16, false, raw(v(5), 0.002, -10.0, 16));
                w.frame(t, 768, false, 1, &p)?;
            }
            w.frame(t + slot, 784, false, 1, &v(4).to_le_bytes())?;
            let mut p = [0u8; 8];
            put(&mut p, 0, 16, false, raw(v(1), 0.0005, 0.0, 16));
            put(&mut p, 16, 16, false, raw(v(2), 0.0005, 0.0, 16));
            put(&mut p, 39, 16, true, raw(v(3), 5e-5, 0.0, 16));
            put(&mut p, 55, 16, true, raw(v(6), 1e-5, 0.0, 16));
            w.frame(t + 2.0 * slot, 800, false, 1, &p)?;
            for (m, (a, b)) in [(7, 8), (9, 10)].into_iter().enumerate() {
                let mut p = [0u8; 8];
                p[0] = m as u8;
                put(&mut p, 8, 24, false, raw(v(a), 1e-4, -100.0, 24));
                put(&mut p, 32, 24, false, raw(v(b), 1e-4, -100.0, 24));
                w.frame(t + (3 + m) as f64 * slot, 816, false, 1, &p)?;
            }
            let mut p = [0u8; 8];
            for (j, start) in [7, 23, 39, 55].into_iter().enumerate() {
                put(&mut p, start, 16, true, raw(v(11 + j), 0.05, 0.0, 16));
            }
            w.frame(t + 5.0 * slot, 0x1900_0340, true, 1, &p)?;
            k += 1;
        }
        w.finish()?;
        std::fs::write(to.join("car.dbc"), DBC)?;
        let meta = std::fs::read_to_string(from.join("meta.toml"))?;
        std::fs::write(to.join("meta.toml"), format!("{meta}\n{MAP}"))?;
        eprintln!(
            "  encoded {} vehicle rows into {} in {:.0} s",
            k,
            to.join("vehicle.blf").display(),
            started.elapsed().as_secs_f64()
        );
        Ok(())
    }
}
