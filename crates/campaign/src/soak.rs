//! `wheeldiag soak`: hours of fault-free mixed driving through the diagnoser, to show that it
//! raises no false alarm, that what it learns stays finite and bounded, and that its memory
//! stays flat.
//!
//! The drive is a chain of ignition cycles ([`cycle_plan`]), each a scenario of its own drawn
//! from the seed and the cycle's index alone (so a soak is repeatable bit for bit): the car
//! starts at standstill, drives a random sequence of accelerations to new speeds, cruises,
//! speed changes, brakings to standstill and restarts, with sine steer, lane changes and step
//! steers during the cruises, and ends at standstill. Each cycle has its own road (`mu`) and
//! sensor-noise seed. Each cycle is simulated by `wheeldiag_sim::run::run` and streamed sample
//! by sample into the diagnoser: no sample is kept, so memory does not grow with the hours.
//!
//! An ignition cycle restarts the diagnoser ([`SoakOptions::keep_diagnoser`] off, the default):
//! a fresh diagnoser state per cycle, nothing learnt carried over (an ECU without non-volatile
//! memory of its learnt values). With `keep_diagnoser`, one diagnoser runs through every
//! cycle, its time continuing across them, so it learns for all the hours (an ECU that keeps
//! all of its state in memory over ignition off).
//!
//! Every simulated minute the learnt quantities of the high level (online and calibrated
//! `k_x`, mass, yaw-rate and accelerometer offsets, the four rolling-radius slip offsets) and
//! of each drive's low level (dead-time voltage, flux and resistance errors) are sampled and
//! checked against finite physical bounds ([`bounds`]), with the process's resident memory
//! (`VmRSS`, peak `VmHWM` of `/proc/self/status`; absent elsewhere). Every event is a false
//! alarm. The output folder (written whole or not at all, `wheeldiag_session::output`) holds
//! `summary.json`, `learnt.csv` (one row a minute), `false_alarms.csv`, `learnt.png`,
//! `memory.png` and `index.html`.

use crate::spec::SteerModel;
use crate::{Error, Result};
use rand::{Rng, RngExt};
use serde::Serialize;
use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use wheeldiag_core::integrated::Diagnoser;
use wheeldiag_core::motor::MotorModel;
use wheeldiag_core::{MotorId, MotorSample, VehicleSample, Wheel};
use wheeldiag_report::plot::{Figure, Panel, Series, render_png_bytes};
use wheeldiag_session::diagnose_run::{DiagnosisRun, TraceSpec};
use wheeldiag_session::output::{OutputDir, write_in};
use wheeldiag_session::simulate::SimulateConfig;
use wheeldiag_sim::run::{MotorTrace, Observer, VehicleTrace};
use wheeldiag_sim::scenario::MAX_STEER;

/// What to soak.
#[derive(Clone, Debug, PartialEq)]
pub struct SoakOptions {
    /// Simulated hours.
    pub hours: f64,
    /// Seed of the drive (every cycle is a function of it and the cycle's index).
    pub seed: u64,
    /// Shortest and longest ignition cycle, minutes.
    pub cycle_minutes: (f64, f64),
    /// One diagnoser through all cycles instead of a fresh one per cycle.
    pub keep_diagnoser: bool,
    /// Draw `learnt.png` and `memory.png`.
    pub plots: bool,
}

impl Default for SoakOptions {
    fn default() -> Self {
        SoakOptions {
            hours: 10.0,
            seed: 1,
            cycle_minutes: (20.0, 40.0),
            keep_diagnoser: false,
            plots: true,
        }
    }
}

impl SoakOptions {
    /// Checks the options, naming the one that is wrong.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &str| Err(Error::Soak(what.to_string()));
        if !(self.hours.is_finite() && self.hours > 0.0 && self.hours <= 1000.0) {
            return bad("--hours must lie in (0, 1000]");
        }
        let (lo, hi) = self.cycle_minutes;
        if !(lo.is_finite() && hi.is_finite() && lo >= 1.0 && hi >= lo && hi <= 600.0) {
            return bad("--cycle-minutes must be MIN,MAX with 1 <= MIN <= MAX <= 600");
        }
        Ok(())
    }
}

/// Hears how far a soak is (the binary's progress bar); `()` hears nothing.
pub trait SoakProgress {
    /// The soak of `minutes` simulated minutes starts.
    fn start(&self, minutes: u64) {
        let _ = minutes;
    }
    /// `done` simulated minutes are done, with `false_alarms` so far.
    fn minute(&self, done: u64, false_alarms: usize) {
        let _ = (done, false_alarms);
    }
    /// The soak ended.
    fn finish(&self) {}
}

impl SoakProgress for () {}

/// One ignition cycle: its scenario and what was drawn for it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CyclePlan {
    /// 0-based.
    pub index: u64,
    /// Start in the soak's time, s.
    pub start: f64,
    /// Length, s (whole seconds).
    pub duration: f64,
    /// Peak friction of its road.
    pub mu: f64,
    /// Sensor-noise seed.
    pub noise_seed: u64,
    /// Stops to standstill (with restart) inside the cycle, the final stop not counted.
    pub stops: u32,
    /// Sine-steer, lane-change and step-steer manoeuvres.
    pub manoeuvres: [u32; 3],
    /// The scenario file's text.
    #[serde(skip)]
    pub scenario: String,
}

fn uniform(rng: &mut impl Rng, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

fn table(points: &[(f64, f64)]) -> String {
    let items: Vec<String> = points
        .iter()
        .map(|(t, v)| format!("[{t:?}, {v:?}]"))
        .collect();
    format!("[{}]", items.join(", "))
}

/// Time to reach standstill from `v` at `decel` and wait `hold`.
fn stop_time(v: f64, decel: f64, hold: f64) -> f64 {
    v / decel + hold
}

/// Cycle `index` starting at `start` (s) and lasting at most `left` (s) of the soak: the
/// scenario is a function of `opts.seed` and `index` only.
pub fn cycle_plan(
    opts: &SoakOptions,
    steer: &SteerModel,
    index: u64,
    start: f64,
    left: f64,
) -> CyclePlan {
    let mut rng = crate::sample::run_rng(opts.seed ^ 0x50a6_50a6_50a6_50a6, index);
    let (lo, hi) = opts.cycle_minutes;
    let duration = (uniform(&mut rng, lo, hi) * 60.0)
        .round()
        .max(60.0)
        .min(left.round().max(1.0));
    let mu = (uniform(&mut rng, 0.5, 1.0) * 100.0).round() / 100.0;
    let noise_seed = u64::from(rng.random::<u32>());
    // Speed: piecewise-linear target (the built-in speed controller follows it).
    let mut speed = vec![(0.0, 0.0)];
    let mut steer_pts = vec![(0.0, 0.0)];
    let mut t = uniform(&mut rng, 3.0, 8.0);
    let mut v = 0.0f64;
    speed.push((t, 0.0));
    let mut stops = 0u32;
    let mut manoeuvres = [0u32; 3];
    let end_decel = 1.5;
    let end_hold = 8.0;
    loop {
        // A new speed, reached at a comfortable rate.
        let mut v1 = uniform(&mut rng, 8.0, 33.0);
        if (v1 - v).abs() < 3.0 {
            v1 = if v1 > 20.0 { v1 - 6.0 } else { v1 + 6.0 };
        }
        let rate = if v1 > v {
            uniform(&mut rng, 0.8, 2.0)
        } else {
            uniform(&mut rng, 0.8, 2.5)
        };
        let ramp = (v1 - v).abs() / rate;
        let cruise = uniform(&mut rng, 30.0, 150.0);
        if t + ramp + cruise + stop_time(v1, end_decel, end_hold) > duration {
            break;
        }
        t += ramp;
        v = v1;
        speed.push((t, v));
        // A lateral manoeuvre during the cruise, at a lateral acceleration the road allows.
        let kind = rng.random_range(0..4u32);
        let ay = uniform(&mut rng, 0.5, 3.0).min(0.6 * mu * 9.81);
        let amp =
            (if rng.random_bool(0.5) { 1.0 } else { -1.0 }) * steer.steer_for(ay, v).min(MAX_STEER);
        let t0 = t + uniform(&mut rng, 3.0, 8.0);
        let room = cruise - (t0 - t) - 3.0;
        match kind {
            0 => {
                let f = uniform(&mut rng, 0.2, 1.0);
                let periods = rng.random_range(2..=4u32);
                if f64::from(periods) / f < room {
                    let n = 12 * periods;
                    for k in 0..=n {
                        let tk = t0 + f64::from(k) / (12.0 * f);
                        let phase = std::f64::consts::TAU * f64::from(k) / 12.0;
                        steer_pts.push((tk, amp * phase.sin()));
                    }
                    steer_pts.push((t0 + f64::from(periods) / f + 0.5, 0.0));
                    manoeuvres[0] += 1;
                }
            }
            1 => {
                let p = 1.0 / uniform(&mut rng, 0.2, 0.6);
                if p < room {
                    steer_pts.extend([
                        (t0, 0.0),
                        (t0 + 0.25 * p, amp),
                        (t0 + 0.75 * p, -amp),
                        (t0 + p, 0.0),
                    ]);
                    manoeuvres[1] += 1;
                }
            }
            2 => {
                let hold = uniform(&mut rng, 2.0, 6.0);
                if hold + 1.0 < room {
                    steer_pts.extend([
                        (t0, 0.0),
                        (t0 + 0.5, amp),
                        (t0 + 0.5 + hold, amp),
                        (t0 + 1.0 + hold, 0.0),
                    ]);
                    manoeuvres[2] += 1;
                }
            }
            _ => {}
        }
        t += cruise;
        speed.push((t, v));
        // Sometimes a stop to standstill and a restart.
        if rng.random_bool(0.3) {
            let decel = uniform(&mut rng, 1.0, 3.0);
            let hold = uniform(&mut rng, 3.0, 15.0);
            if t + stop_time(v, decel, hold) + stop_time(33.0, end_decel, end_hold) < duration {
                t += v / decel;
                v = 0.0;
                speed.push((t, 0.0));
                t += hold;
                speed.push((t, 0.0));
                stops += 1;
            }
        }
    }
    // The final stop: the ignition goes off at standstill.
    if v > 0.0 {
        t += v / end_decel;
        speed.push((t, 0.0));
    }
    if duration > t {
        speed.push((duration, 0.0));
    }
    steer_pts.push((duration, 0.0));
    let mut text = String::new();
    let _ = writeln!(text, "name = \"soak-cycle-{index:04}\"");
    let _ = writeln!(
        text,
        "description = \"wheeldiag soak seed {}, ignition cycle {index}\"",
        opts.seed
    );
    let _ = writeln!(text, "duration = {duration:?}");
    let _ = writeln!(text, "seed = {noise_seed}");
    let _ = writeln!(text, "\n[road]\nmu = {mu:?}");
    let _ = writeln!(text, "\n[driver]\nspeed = {}", table(&speed));
    let _ = writeln!(text, "steer = {}", table(&steer_pts));
    CyclePlan {
        index,
        start,
        duration,
        mu,
        noise_seed,
        stops,
        manoeuvres,
        scenario: text,
    }
}

/// Names of the learnt quantities, the columns of `learnt.csv` after `t_h` and `cycle`.
pub fn quantity_names() -> Vec<String> {
    let mut v: Vec<String> = [
        "kx",
        "kx_calibrated",
        "mass",
        "yaw_offset",
        "ax_offset",
        "radius_offset_fl",
        "radius_offset_fr",
        "radius_offset_rl",
        "radius_offset_rr",
    ]
    .map(String::from)
    .to_vec();
    for w in Wheel::ALL {
        for q in ["dead_time", "flux", "resistance"] {
            v.push(format!("{q}_{w}"));
        }
    }
    v
}

/// Number of learnt quantities.
pub const QUANTITIES: usize = 9 + 12;

/// The learnt quantities in [`quantity_names`] order and their bounds `(lo, hi)`.
pub type Learnt = ([f64; QUANTITIES], [(f64, f64); QUANTITIES]);

/// The learnt quantities of `d` in [`quantity_names`] order, and their bounds `(lo, hi)`
/// (see [`bounds`]) for the drives' nominal model `mm`.
pub fn learnt(d: &Diagnoser, mm: &MotorModel) -> Option<Learnt> {
    let h = d.high_level()?.learnt();
    let mut v = [0.0; QUANTITIES];
    let mut b = [(0.0, 0.0); QUANTITIES];
    v[0] = h.kx;
    v[1] = h.kx_calibrated;
    v[2] = h.mass;
    v[3] = h.yaw_offset;
    v[4] = h.ax_offset;
    v[5..9].copy_from_slice(&h.radius_offset);
    let (k, m) = (h.kx_nominal, h.mass_nominal);
    b[0] = (0.25 * k, 4.0 * k);
    b[1] = (0.25 * k, 4.0 * k);
    b[2] = (0.5 * m, 2.0 * m);
    b[3] = (-h.yaw_offset_max, h.yaw_offset_max);
    b[4] = (-h.ax_offset_max, h.ax_offset_max);
    for slot in b.iter_mut().take(9).skip(5) {
        *slot = (-0.05, 0.05);
    }
    for (i, w) in Wheel::ALL.iter().enumerate() {
        let low = d.low_level(MotorId::Wheel(*w));
        let e = low.voltage_errors();
        let j = 9 + 3 * i;
        v[j] = e.dead_time();
        v[j + 1] = e.flux();
        v[j + 2] = e.resistance();
        b[j] = (-0.1 * mm.v_dc, 0.1 * mm.v_dc);
        b[j + 1] = (-0.5 * mm.phi_m, 0.5 * mm.phi_m);
        b[j + 2] = (-mm.r, 2.0 * mm.r);
    }
    Some((v, b))
}

/// Bounds of the learnt quantities for a diagnoser, `(lo, hi)`, in [`quantity_names`] order:
/// `k_x` (both) within 0.25-4 times nominal, the mass within 0.5-2 times nominal, the yaw-rate
/// and accelerometer offsets within their own plausibility bounds, the slip offsets within
/// ±5 %, a drive's dead-time voltage within ±10 % of `v_dc`, its flux error within ±50 % of
/// `φ_m`, its resistance error within −100 %..+200 % of `R`.
pub fn bounds(d: &Diagnoser, mm: &MotorModel) -> Option<[(f64, f64); QUANTITIES]> {
    learnt(d, mm).map(|(_, b)| b)
}

/// Resident memory of this process, kB: `(VmRSS, VmHWM)` of `/proc/self/status` (Linux);
/// `None` where there is none.
pub fn memory_kb() -> Option<(u64, u64)> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        line.split_whitespace().nth(1)?.parse().ok()
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

/// One row of `learnt.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct MinuteRow {
    /// Soak time, h.
    pub t_h: f64,
    /// The ignition cycle.
    pub cycle: u64,
    /// [`quantity_names`] order.
    pub values: [f64; QUANTITIES],
    /// `VmRSS`, kB (0: unknown).
    pub rss_kb: u64,
    /// `VmHWM`, kB (0: unknown).
    pub hwm_kb: u64,
}

/// A false alarm of the soak.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FalseAlarm {
    /// The ignition cycle.
    pub cycle: u64,
    /// Detection, s of soak time.
    pub detected_at: f64,
    /// Clearing, s of soak time (`None`: open at the cycle's or soak's end).
    pub cleared_at: Option<f64>,
    /// The fault id named.
    pub fault: String,
    /// The residuals of the event.
    pub residuals: Vec<String>,
}

/// Range and bound of one learnt quantity over the soak.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct QuantityRange {
    /// Its name ([`quantity_names`]).
    pub name: String,
    /// Smallest value sampled.
    pub min: f64,
    /// Largest value sampled.
    pub max: f64,
    /// Its last sample.
    pub last: f64,
    /// The lower bound checked.
    pub lower_bound: f64,
    /// The upper bound checked.
    pub upper_bound: f64,
    /// Minutes it was not finite or outside its bounds.
    pub violations: u64,
}

/// Memory over the soak.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MemorySummary {
    /// Whether `/proc/self/status` was read.
    pub measured: bool,
    /// `VmHWM` at the first minute, kB.
    pub hwm_first_kb: u64,
    /// `VmHWM` at 1 h (or the last minute of a shorter soak), kB.
    pub hwm_1h_kb: u64,
    /// `VmHWM` at the end, kB.
    pub hwm_last_kb: u64,
    /// `VmRSS` at the first minute, kB.
    pub rss_first_kb: u64,
    /// `VmRSS` at the end, kB.
    pub rss_last_kb: u64,
    /// `hwm_last / hwm_1h − 1`.
    pub hwm_growth_from_1h: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SoakSummary {
    /// `wheeldiag.soak.v1`.
    pub schema: &'static str,
    /// Seed of the drive.
    pub seed: u64,
    /// Simulated hours.
    pub hours: f64,
    /// Cycle lengths drawn from, min.
    pub cycle_minutes: (f64, f64),
    /// One diagnoser through all cycles (`true`) or a fresh one per cycle.
    pub keep_diagnoser: bool,
    /// The ignition cycles.
    pub cycles: Vec<CyclePlan>,
    /// Stops to standstill inside cycles, plus one per cycle at its end.
    pub standstills: u32,
    /// Sine-steer, lane-change, step-steer manoeuvres.
    pub manoeuvres: [u32; 3],
    /// Minutes sampled.
    pub minutes: u64,
    /// Every event (the drive is fault-free).
    pub false_alarms: Vec<FalseAlarm>,
    /// False alarms per simulated hour.
    pub false_alarms_per_hour: f64,
    /// The learnt quantities' ranges and bounds.
    pub learnt: Vec<QuantityRange>,
    /// Minutes with any learnt quantity not finite or outside its bounds.
    pub bound_violations: u64,
    /// Memory.
    pub memory: MemorySummary,
    /// Wall time, s.
    pub wall_seconds: f64,
    /// Simulated over wall time.
    pub real_time_factor: f64,
}

/// What a soak did.
#[derive(Debug)]
pub struct SoakReport {
    /// The output folder.
    pub out: PathBuf,
    /// Its `summary.json`.
    pub summary: SoakSummary,
}

/// The observer of one cycle: feeds the diagnoser, samples every minute.
struct Feed<'a> {
    run: &'a mut DiagnosisRun,
    motor: MotorModel,
    /// Soak time of the cycle's t = 0, s.
    offset: f64,
    /// Shift the samples' times by `offset` (one diagnoser across cycles).
    shift: bool,
    cycle: u64,
    next_minute: &'a mut u64,
    rows: &'a mut Vec<MinuteRow>,
    progress: &'a dyn SoakProgress,
    alarms_before: usize,
    error: Option<wheeldiag_session::Error>,
}

impl Feed<'_> {
    fn minute(&mut self, t: f64) {
        while t >= *self.next_minute as f64 * 60.0 {
            let values =
                learnt(self.run.diagnoser(), &self.motor).map_or([f64::NAN; QUANTITIES], |l| l.0);
            let (rss_kb, hwm_kb) = memory_kb().unwrap_or((0, 0));
            self.rows.push(MinuteRow {
                t_h: *self.next_minute as f64 / 60.0,
                cycle: self.cycle,
                values,
                rss_kb,
                hwm_kb,
            });
            *self.next_minute += 1;
            let alarms = self.alarms_before + self.run.events().len();
            self.progress.minute(*self.next_minute - 1, alarms);
        }
    }
}

impl Observer for Feed<'_> {
    fn vehicle(&mut self, sample: &VehicleSample, _: &VehicleTrace) -> ControlFlow<()> {
        let t = self.offset + sample.t;
        let r = if self.shift {
            let mut s = *sample;
            s.t = t;
            self.run.vehicle_sample(&s)
        } else {
            self.run.vehicle_sample(sample)
        };
        let flow = wheeldiag_session::collect::keep_error(&mut self.error, r);
        self.minute(t);
        flow
    }

    fn motor(&mut self, motor: MotorId, sample: &MotorSample, _: &MotorTrace) -> ControlFlow<()> {
        let r = if self.shift {
            let mut s = *sample;
            s.t += self.offset;
            self.run.motor_sample(motor, &s)
        } else {
            self.run.motor_sample(motor, sample)
        };
        wheeldiag_session::collect::keep_error(&mut self.error, r)
    }
}

fn new_run(cfg: &SimulateConfig) -> Result<DiagnosisRun> {
    let trace = TraceSpec {
        dir: None,
        vehicle_samples: 0,
        motor_samples: 0,
        motor_stride: 1,
        traces: false,
    };
    Ok(cfg.diagnosis_run(&trace)?)
}

fn alarms_of(run: &DiagnosisRun, cycle: u64, offset: f64) -> Vec<FalseAlarm> {
    run.events()
        .into_iter()
        .map(|e| FalseAlarm {
            cycle,
            detected_at: e.detected_at + offset,
            cleared_at: e.cleared_at.map(|c| c + offset),
            fault: e.fault,
            residuals: e.residuals,
        })
        .collect()
}

/// Runs the soak and writes its output folder `out` (whole or not at all).
pub fn run(opts: &SoakOptions, out: &Path, progress: &dyn SoakProgress) -> Result<SoakReport> {
    opts.validate()?;
    let dir = OutputDir::create(out)?;
    let total = (opts.hours * 3600.0).round();
    let started = std::time::Instant::now();
    progress.start((total / 60.0).floor() as u64 + 1);
    let mut rows: Vec<MinuteRow> = Vec::new();
    let mut next_minute = 0u64;
    let mut cycles = Vec::new();
    let mut alarms: Vec<FalseAlarm> = Vec::new();
    let mut kept: Option<DiagnosisRun> = None;
    let mut start = 0.0;
    let mut steer: Option<SteerModel> = None;
    let mut index = 0u64;
    let mut bounds_now = None;
    while start < total - 0.5 {
        let model = steer.unwrap_or_else(|| {
            SteerModel::of(&wheeldiag_core::vehicle::VehicleModelParams::default())
        });
        let plan = cycle_plan(opts, &model, index, start, total - start);
        let cfg = SimulateConfig::from_text(&plan.scenario, &format!("soak cycle {index}"))?;
        if steer.is_none() {
            // The steering model of the vehicle driven (the first cycle's, the same for all);
            // the first cycle is drawn again with it.
            steer = Some(SteerModel::of(&cfg.model));
            continue;
        }
        let mut fresh;
        let run = match (&mut kept, opts.keep_diagnoser) {
            (Some(r), true) => r,
            (slot, true) => slot.insert(new_run(&cfg)?),
            (_, false) => {
                fresh = new_run(&cfg)?;
                &mut fresh
            }
        };
        if bounds_now.is_none() {
            bounds_now = bounds(run.diagnoser(), &cfg.motor_model);
        }
        let mut feed = Feed {
            run,
            motor: cfg.motor_model,
            offset: start,
            shift: opts.keep_diagnoser,
            cycle: index,
            next_minute: &mut next_minute,
            rows: &mut rows,
            progress,
            alarms_before: alarms.len(),
            error: None,
        };
        wheeldiag_sim::run::run(&cfg.scenario, &cfg.setup, &mut feed)?;
        if let Some(e) = feed.error.take() {
            return Err(e.into());
        }
        if !opts.keep_diagnoser {
            alarms.extend(alarms_of(feed.run, index, start));
        }
        start += plan.duration;
        cycles.push(plan);
        index += 1;
    }
    if let Some(r) = &kept {
        alarms = r
            .events()
            .into_iter()
            .map(|e| {
                let cycle = cycles
                    .iter()
                    .rev()
                    .find(|c| c.start <= e.detected_at)
                    .map_or(0, |c| c.index);
                FalseAlarm {
                    cycle,
                    detected_at: e.detected_at,
                    cleared_at: e.cleared_at,
                    fault: e.fault,
                    residuals: e.residuals,
                }
            })
            .collect();
    }
    alarms.sort_by(|a, b| a.detected_at.total_cmp(&b.detected_at));
    let wall = started.elapsed().as_secs_f64();
    progress.finish();
    let bounds_now = bounds_now.unwrap_or([(f64::NEG_INFINITY, f64::INFINITY); QUANTITIES]);
    let summary = summarise(opts, cycles, alarms, &rows, &bounds_now, total, wall);
    let p = dir.path();
    write_in(
        &p.join("summary.json"),
        serde_json::to_string_pretty(&summary)? + "\n",
    )?;
    write_in(&p.join("learnt.csv"), learnt_csv(&rows))?;
    write_in(
        &p.join("false_alarms.csv"),
        alarms_csv(&summary.false_alarms),
    )?;
    let mut figures = Vec::new();
    if opts.plots && !rows.is_empty() {
        let c = columns(&rows);
        for (name, fig) in [
            ("learnt.png", learnt_figure(&c)),
            ("memory.png", memory_figure(&c)),
        ] {
            let bytes = render_png_bytes(&fig, 1200, 1500).map_err(Error::Figure)?;
            write_in(&p.join(name), bytes)?;
            figures.push(name);
        }
    }
    write_in(&p.join("index.html"), page(&summary, &figures)?)?;
    let out = dir.commit()?;
    Ok(SoakReport { out, summary })
}

fn summarise(
    opts: &SoakOptions,
    cycles: Vec<CyclePlan>,
    false_alarms: Vec<FalseAlarm>,
    rows: &[MinuteRow],
    b: &[(f64, f64); QUANTITIES],
    total: f64,
    wall: f64,
) -> SoakSummary {
    let names = quantity_names();
    let mut violations_any = 0u64;
    let mut learnt: Vec<QuantityRange> = names
        .iter()
        .zip(b)
        .map(|(n, &(lo, hi))| QuantityRange {
            name: n.clone(),
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            last: f64::NAN,
            lower_bound: lo,
            upper_bound: hi,
            violations: 0,
        })
        .collect();
    for r in rows {
        let mut bad = false;
        for (q, &v) in learnt.iter_mut().zip(&r.values) {
            if v.is_finite() {
                q.min = q.min.min(v);
                q.max = q.max.max(v);
            }
            q.last = v;
            if !(v.is_finite() && v >= q.lower_bound && v <= q.upper_bound) {
                q.violations += 1;
                bad = true;
            }
        }
        violations_any += u64::from(bad);
    }
    for q in &mut learnt {
        // JSON has no infinity: a quantity never finite has no range (NaN is written as null).
        if q.min > q.max {
            q.min = f64::NAN;
            q.max = f64::NAN;
        }
    }
    let measured = rows.iter().any(|r| r.hwm_kb > 0);
    let first = rows.first();
    let last = rows.last();
    let at_1h = rows.iter().find(|r| r.t_h >= 1.0).or(last);
    let hwm = |r: Option<&MinuteRow>| r.map_or(0, |r| r.hwm_kb);
    let rss = |r: Option<&MinuteRow>| r.map_or(0, |r| r.rss_kb);
    let memory = MemorySummary {
        measured,
        hwm_first_kb: hwm(first),
        hwm_1h_kb: hwm(at_1h),
        hwm_last_kb: hwm(last),
        rss_first_kb: rss(first),
        rss_last_kb: rss(last),
        hwm_growth_from_1h: if hwm(at_1h) > 0 {
            hwm(last) as f64 / hwm(at_1h) as f64 - 1.0
        } else {
            f64::NAN
        },
    };
    let standstills = cycles.iter().map(|c| c.stops + 1).sum();
    let manoeuvres = cycles.iter().fold([0; 3], |a, c| {
        [
            a[0] + c.manoeuvres[0],
            a[1] + c.manoeuvres[1],
            a[2] + c.manoeuvres[2],
        ]
    });
    let hours = total / 3600.0;
    SoakSummary {
        schema: "wheeldiag.soak.v1",
        seed: opts.seed,
        hours,
        cycle_minutes: opts.cycle_minutes,
        keep_diagnoser: opts.keep_diagnoser,
        standstills,
        manoeuvres,
        cycles,
        minutes: rows.len() as u64,
        false_alarms_per_hour: false_alarms.len() as f64 / hours.max(1e-9),
        false_alarms,
        learnt,
        bound_violations: violations_any,
        memory,
        wall_seconds: wall,
        real_time_factor: total / wall.max(1e-9),
    }
}

fn learnt_csv(rows: &[MinuteRow]) -> String {
    let mut s = String::from("t_h,cycle,");
    s.push_str(&quantity_names().join(","));
    s.push_str(",vm_rss_kb,vm_hwm_kb\n");
    for r in rows {
        let _ = write!(s, "{:?},{}", r.t_h, r.cycle);
        for v in &r.values {
            let _ = write!(s, ",{v:?}");
        }
        let _ = writeln!(s, ",{},{}", r.rss_kb, r.hwm_kb);
    }
    s
}

fn alarms_csv(alarms: &[FalseAlarm]) -> String {
    let mut s = String::from("cycle,detected_at_s,cleared_at_s,fault,residuals\n");
    for a in alarms {
        let _ = writeln!(
            s,
            "{},{:?},{},{},{}",
            a.cycle,
            a.detected_at,
            a.cleared_at.map(|c| format!("{c:?}")).unwrap_or_default(),
            a.fault,
            a.residuals.join(" ")
        );
    }
    s
}

struct Columns {
    t: Vec<f64>,
    q: Vec<Vec<f64>>,
    rss: Vec<f64>,
    hwm: Vec<f64>,
}

fn columns(rows: &[MinuteRow]) -> Columns {
    Columns {
        t: rows.iter().map(|r| r.t_h).collect(),
        q: (0..QUANTITIES)
            .map(|j| rows.iter().map(|r| r.values[j]).collect())
            .collect(),
        rss: rows.iter().map(|r| r.rss_kb as f64 / 1024.0).collect(),
        hwm: rows.iter().map(|r| r.hwm_kb as f64 / 1024.0).collect(),
    }
}

fn learnt_figure(c: &Columns) -> Figure<'_> {
    let names = quantity_names();
    let mut fig = Figure::new(
        "Learnt quantities, sampled every simulated minute",
        "time [h]",
    );
    let groups: [(&str, &str, Vec<usize>); 6] = [
        ("k_x: online and calibrated", "k_x [-]", vec![0, 1]),
        ("vehicle mass", "mass [kg]", vec![2]),
        ("sensor offsets", "offset [rad/s, m/s2]", vec![3, 4]),
        (
            "rolling-radius slip offsets",
            "offset [-]",
            vec![5, 6, 7, 8],
        ),
        ("dead-time voltage per drive", "dv [V]", vec![9, 12, 15, 18]),
        (
            "flux (V s) and resistance (ohm) errors per drive",
            "error",
            vec![10, 13, 16, 19, 11, 14, 17, 20],
        ),
    ];
    for (title, unit, idx) in groups {
        let mut panel = Panel::new(title, unit);
        for j in idx {
            if let (Some(y), Some(n)) = (c.q.get(j), names.get(j)) {
                panel = panel.with(Series::solid(n.clone(), &c.t, y));
            }
        }
        fig = fig.with_panel(panel);
    }
    fig
}

fn memory_figure(c: &Columns) -> Figure<'_> {
    Figure::new("Resident memory against simulated time", "time [h]").with_panel(
        Panel::new("VmRSS and peak VmHWM of the process", "memory [MiB]")
            .with(Series::solid("VmRSS", &c.t, &c.rss))
            .with(Series::dashed("VmHWM (peak)", &c.t, &c.hwm)),
    )
}

const TEMPLATE: &str = include_str!("../templates/soak.html");

fn page(s: &SoakSummary, figures: &[&str]) -> Result<String> {
    let mut env = minijinja::Environment::new();
    env.add_template("soak", TEMPLATE)
        .map_err(|e| Error::Soak(format!("page template: {e}")))?;
    let t = env
        .get_template("soak")
        .map_err(|e| Error::Soak(format!("page template: {e}")))?;
    #[derive(Serialize)]
    struct Page<'a> {
        s: &'a SoakSummary,
        figures: &'a [&'a str],
    }
    t.render(minijinja::value::Serde(&Page { s, figures }))
        .map_err(|e| Error::Soak(format!("page: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> SteerModel {
        SteerModel::of(&wheeldiag_core::vehicle::VehicleModelParams::default())
    }

    #[test]
    fn a_cycle_is_a_valid_scenario_of_its_seed_and_index_that_ends_at_standstill() {
        let opts = SoakOptions::default();
        for i in 0..20 {
            let p = cycle_plan(&opts, &model(), i, 0.0, 1e9);
            assert_eq!(p, cycle_plan(&opts, &model(), i, 0.0, 1e9));
            assert!((1200.0..=2400.0).contains(&p.duration), "{}", p.duration);
            assert!((0.5..=1.0).contains(&p.mu));
            let cfg = SimulateConfig::from_text(&p.scenario, "cycle").unwrap();
            let s = &cfg.scenario;
            assert_eq!(s.duration, p.duration);
            let wheeldiag_sim::scenario::Longitudinal::Speed(v) = &s.driver.longitudinal else {
                panic!("a soak cycle follows a speed target");
            };
            assert_eq!(v.at(s.duration - 1.0), 0.0, "{}", p.scenario);
            assert_eq!(v.at(0.0), 0.0);
            assert!((0.0..=33.0).contains(&v.at(0.5 * s.duration)));
        }
        let other = SoakOptions {
            seed: 2,
            ..opts.clone()
        };
        assert_ne!(
            cycle_plan(&opts, &model(), 0, 0.0, 1e9).scenario,
            cycle_plan(&other, &model(), 0, 0.0, 1e9).scenario
        );
        // Over many cycles every manoeuvre and stops occur.
        let (mut m, mut stops) = ([0; 3], 0);
        for i in 0..20 {
            let p = cycle_plan(&opts, &model(), i, 0.0, 1e9);
            for (n, k) in m.iter_mut().zip(p.manoeuvres) {
                *n += k;
            }
            stops += p.stops;
        }
        assert!(m.iter().all(|&n| n > 5), "{m:?}");
        assert!(stops > 5, "{stops}");
        // The last cycle is cut to what is left of the soak.
        assert_eq!(cycle_plan(&opts, &model(), 3, 0.0, 300.0).duration, 300.0);
    }

    #[test]
    fn options_are_checked_by_name() {
        let bad = SoakOptions {
            hours: 0.0,
            ..SoakOptions::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("--hours"));
        let bad = SoakOptions {
            cycle_minutes: (30.0, 10.0),
            ..SoakOptions::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("--cycle-minutes")
        );
    }

    #[test]
    fn memory_is_read_on_linux() {
        if Path::new("/proc/self/status").exists() {
            let (rss, hwm) = memory_kb().unwrap();
            assert!(rss > 0 && hwm >= rss, "{rss} {hwm}");
        } else {
            assert!(memory_kb().is_none());
        }
    }
}
