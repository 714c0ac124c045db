//! `wheeldiag diagnose RECORDING --out DIR`: replays a recording folder (`spec/channels.md`)
//! through the same diagnosis session, trace writers and plots (the caller's
//! [`DrawFigures`]) as `simulate`, so a recording of a simulated run gives the live run's
//! `diagnosis.json` events. [`diagnose_in_memory`] is the same replay and diagnosis with no
//! output at all (the Python package's `diagnose`, of a folder or of arrays), and
//! [`DiagnosisSetup`] the diagnoser a recording's `meta.toml` describes, shared with the
//! streaming session ([`crate::stream`]).

use crate::collect::{Collector, motor_slot, motor_trace_row};
use crate::diagnose_run::{
    DiagnosisRun, LowLevelLane, TraceSpec, configure, recording_motor_model,
};
use crate::diagnosis::DiagnosisFile;
use crate::output::OutputDir;
use crate::replay::{
    MotorLane, Recording, ReplaySummary, SampleSink, parse_map, replay, rows_hint,
};
use crate::simulate::DrawFigures;
use crate::table::Table;
use crate::{ErrorKind, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;
use wheeldiag_core::integrated::DiagnoserConfig;
use wheeldiag_core::isolation::debounce::EventChanges;
use wheeldiag_core::lowlevel::SLOTS;
use wheeldiag_core::motor::MotorModel;
use wheeldiag_core::vehicle::VehicleModelParams;
use wheeldiag_core::{FaultTarget, MotorId, MotorSample, VehicleSample};
use wheeldiag_sim::drive::{DriveOutput, MotorParams};
use wheeldiag_sim::preset::PresetKind;
use wheeldiag_sim::run::{MotorTrace, Observer, VehicleTrace};
use wheeldiag_sim::scenario::Cycle;
use wheeldiag_sim::scenario::Meta;
use wheeldiag_sim::scenario::{DriverSpec, Longitudinal, Rates, Scenario, ScenarioKind, Signal};
use wheeldiag_sim::setup::resolve;
use wheeldiag_sim::vehicle::{VehicleParams, VehicleState};

/// A validated `diagnose` invocation.
pub struct DiagnoseConfig {
    /// The recording folder.
    pub recording: Recording,
    /// Output folder.
    pub out: PathBuf,
    /// Draw the PNG plots.
    pub plots: bool,
}

/// What a finished `diagnose` did.
pub struct DiagnoseReport {
    /// What was read.
    pub replay: ReplaySummary,
    /// Wall-clock time, s.
    pub seconds: f64,
    /// The diagnosis written.
    pub diagnosis: DiagnosisFile,
    /// The output folder.
    pub out: PathBuf,
}

impl DiagnoseConfig {
    /// Opens and validates the recording before any work.
    pub fn new(dir: &Path, out: Option<&Path>, map: &[String], plots: bool) -> Result<Self> {
        let recording = Recording::open(dir, parse_map(map)?)?;
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "recording".into());
        let out = out
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("out").join(format!("{name}-diagnosis")));
        Ok(DiagnoseConfig {
            recording,
            out,
            plots,
        })
    }
}

const NAN4: [f64; 4] = [f64::NAN; 4];

/// The plant truth a recording does not have.
fn no_truth() -> (VehicleTrace, MotorTrace) {
    let state = VehicleState {
        vx: f64::NAN,
        vy: f64::NAN,
        yaw_rate: f64::NAN,
        ax: f64::NAN,
        ay: f64::NAN,
        x: f64::NAN,
        y: f64::NAN,
        psi: f64::NAN,
        omega: NAN4,
        kappa: NAN4,
        alpha: NAN4,
        fx: NAN4,
        fy: NAN4,
        fz: NAN4,
        wheel_torque: NAN4,
    };
    let v = VehicleTrace {
        state,
        steer: f64::NAN,
        torque_delivered: NAN4,
    };
    let m = MotorTrace {
        ia: f64::NAN,
        ib: f64::NAN,
        theta_e: f64::NAN,
        omega_mech: f64::NAN,
        drive: DriveOutput {
            vd: f64::NAN,
            vq: f64::NAN,
            te: f64::NAN,
            shaft_torque: f64::NAN,
            id: f64::NAN,
            iq: f64::NAN,
            id_ref: f64::NAN,
            iq_ref: f64::NAN,
        },
    };
    (v, m)
}

/// The main thread's side of a replay: vehicle samples through the collector (high level,
/// Table 6, vehicle plots), the motors' event changes into the integrated decision.
struct Feed<'a> {
    collector: &'a mut Collector,
    truth: VehicleTrace,
}

impl SampleSink<Box<EventChanges<FaultTarget, SLOTS>>> for Feed<'_> {
    fn vehicle(&mut self, s: &VehicleSample) -> Result<()> {
        let _ = Observer::vehicle(self.collector, s, &self.truth);
        self.collector.take_error()
    }

    fn motor(
        &mut self,
        motor: MotorId,
        t: f64,
        changes: Box<EventChanges<FaultTarget, SLOTS>>,
    ) -> Result<()> {
        if let Some(d) = &mut self.collector.diagnosis {
            d.integrate_motor(motor, t, &changes);
        }
        Ok(())
    }
}

/// A motor's side of a replay, on its log's thread: the plot copy of its samples (what
/// `Collector` keeps of a live run's motor) and its low level with its trace.
struct Lane {
    motor: MotorId,
    plot: Table,
    low: Option<LowLevelLane>,
    truth: MotorTrace,
}

impl MotorLane for Lane {
    type Item = Box<EventChanges<FaultTarget, SLOTS>>;

    fn sample(&mut self, s: &MotorSample) -> Result<Option<Self::Item>> {
        let mut tr = self.truth;
        tr.drive.vd = s.vd;
        tr.drive.vq = s.vq;
        self.plot.push(&motor_trace_row(s, &tr))?;
        match &mut self.low {
            Some(l) => l.sample(s),
            None => Ok(None),
        }
    }
}

/// Moves each recorded motor's plot table and low level out of `collector` into a lane.
fn split_lanes(collector: &mut Collector, rec: &Recording, truth: MotorTrace) -> Vec<Lane> {
    rec.motors
        .iter()
        .map(|m| {
            let motor = &m.motor;
            let plot = collector
                .motors
                .get_mut(motor_slot(*motor))
                .map(|t| std::mem::replace(t, Table::empty()))
                .unwrap_or_else(Table::empty);
            let low = collector
                .diagnosis
                .as_mut()
                .map(|d| d.split_low_level(*motor));
            Lane {
                motor: *motor,
                plot,
                low,
                truth,
            }
        })
        .collect()
}

/// Puts the lanes' tables back into `collector` for the plots.
fn rejoin_lanes(collector: &mut Collector, lanes: Vec<Lane>) {
    for lane in lanes {
        if let Some(slot) = collector.motors.get_mut(motor_slot(lane.motor)) {
            *slot = lane.plot;
        }
        if let (Some(d), Some(low)) = (&mut collector.diagnosis, lane.low) {
            d.rejoin(low);
        }
    }
}

fn as_scenario(rec: &Recording, name: &str, duration: f64, rates: Rates) -> Scenario {
    let m = &rec.meta;
    Scenario {
        name: name.to_string(),
        description: format!("replay of {}", rec.dir.display()),
        kind: m.kind,
        duration,
        seed: 0,
        vehicle: m.vehicle.clone(),
        motor: m.motor.clone(),
        sensors: wheeldiag_sim::scenario::PresetChoice {
            preset: "production".into(),
            line: None,
            overrides: Vec::new(),
        },
        noise: true,
        mu: 1.0,
        vx0: 0.0,
        driver: DriverSpec {
            longitudinal: Longitudinal::Throttle(Signal::Constant(0.0)),
            steer: Signal::Constant(0.0),
        },
        bench: None,
        rates,
        diagnosis: m.diagnosis.clone(),
        faults: Vec::new(),
        cycles: Vec::new(),
    }
}

/// Prior uncertainty of a recorded car's slip offsets (`radius.prior`) unless its meta.toml
/// sets it: a data-sheet rolling radius is good to 0.1-0.5 %, and a tire may push at zero slip
/// (`wheeldiag_core::residual::radius`); our own `--record` writes 0 (the plant's own radius).
pub const RECORDING_RADIUS_PRIOR: f64 = 1e-3;

/// The diagnoser settings a recording starts from, before its `[diagnosis]` table: the
/// defaults, with the wheel radii taken as uncalibrated ([`RECORDING_RADIUS_PRIOR`]).
pub fn recording_config() -> DiagnoserConfig {
    let mut config = DiagnoserConfig::default();
    config.high.residual.radius.prior = RECORDING_RADIUS_PRIOR;
    config
}

/// The diagnoser that a recording's `meta.toml` describes: its presets resolved, its
/// settings those of a recording ([`recording_config`]) with its `[diagnosis]` table applied,
/// its inverter (never the preset's: [`recording_motor_model`]).
#[derive(Clone, Copy, Debug)]
pub struct DiagnosisSetup {
    /// Vehicle or motor bench.
    pub kind: ScenarioKind,
    /// The diagnoser's nominal vehicle model.
    pub model: VehicleModelParams,
    /// The diagnoser's motor model.
    pub motor_model: MotorModel,
    /// The diagnoser's settings.
    pub config: DiagnoserConfig,
    /// The recording's nominal rates (`[rates]`, or the defaults).
    pub rates: Rates,
}

impl DiagnosisSetup {
    /// The setup of `meta`; errors name `origin` (the `meta.toml` file), the key and line.
    pub fn of(meta: &Meta, origin: &str) -> Result<Self> {
        let invalid = |error| ErrorKind::Scenario {
            origin: origin.to_string(),
            error,
        };
        let vehicle: VehicleParams =
            resolve(&meta.vehicle, PresetKind::Vehicle).map_err(invalid)?;
        let motor: MotorParams = resolve(&meta.motor, PresetKind::Motor).map_err(invalid)?;
        let mut model = wheeldiag_sim::nominal::vehicle_model(&vehicle, &motor);
        let mut config = recording_config();
        configure(&mut model, &mut config, &meta.diagnosis).map_err(|error| {
            ErrorKind::Settings {
                origin: origin.to_string(),
                error,
            }
        })?;
        Ok(DiagnosisSetup {
            kind: meta.kind,
            model,
            motor_model: recording_motor_model(&motor, &meta.inverter),
            config,
            rates: meta.rates.unwrap_or_default(),
        })
    }

    /// A diagnosis session of this setup, tracing as `trace` says.
    pub fn diagnosis_run(&self, trace: &TraceSpec<'_>) -> Result<DiagnosisRun> {
        let motor_dt = 1.0 / self.rates.motor_control;
        match self.kind {
            ScenarioKind::Vehicle => DiagnosisRun::vehicle(
                self.model,
                self.motor_model,
                self.config,
                1.0 / self.rates.vehicle,
                motor_dt,
                trace,
            ),
            ScenarioKind::MotorBench => {
                DiagnosisRun::bench(self.motor_model, self.config, motor_dt, trace)
            }
        }
    }
}

/// The main thread's side of [`diagnose_in_memory`]: vehicle samples and the motors' event
/// changes into the session.
struct RunFeed<'a>(&'a mut DiagnosisRun);

impl SampleSink<Box<EventChanges<FaultTarget, SLOTS>>> for RunFeed<'_> {
    fn vehicle(&mut self, s: &VehicleSample) -> Result<()> {
        self.0.vehicle_sample(s)
    }

    fn motor(
        &mut self,
        motor: MotorId,
        t: f64,
        changes: Box<EventChanges<FaultTarget, SLOTS>>,
    ) -> Result<()> {
        self.0.integrate_motor(motor, t, &changes);
        Ok(())
    }
}

impl MotorLane for LowLevelLane {
    type Item = Box<EventChanges<FaultTarget, SLOTS>>;

    fn sample(&mut self, s: &MotorSample) -> Result<Option<Self::Item>> {
        LowLevelLane::sample(self, s)
    }
}

/// Replays and diagnoses `rec` (a folder or logs in memory) as [`execute`] does, keeping no
/// trace and writing nothing: the `diagnosis.json` document and what was read.
pub fn diagnose_in_memory(rec: &Recording) -> Result<(DiagnosisFile, ReplaySummary)> {
    let setup = DiagnosisSetup::of(&rec.meta, &rec.meta_origin)?;
    let trace = TraceSpec {
        dir: None,
        vehicle_samples: 0,
        motor_samples: 0,
        motor_stride: 1,
        traces: false,
    };
    let mut run = setup.diagnosis_run(&trace)?;
    let lanes: Vec<LowLevelLane> = rec
        .motors
        .iter()
        .map(|m| run.split_low_level(m.motor))
        .collect();
    let (summary, lanes) = replay(rec, lanes, &mut RunFeed(&mut run))?;
    for lane in lanes {
        run.rejoin(lane);
    }
    let cycles = ignition_cycles(rec, summary.duration)?;
    let (events, memory) = run.finish_with_memory(&cycles, summary.duration)?;
    let name = rec
        .meta
        .scenario
        .clone()
        .unwrap_or_else(|| "recording".into());
    let file = DiagnosisFile::new(&name, summary.duration, events).with_memory(memory);
    Ok((file, summary))
}

/// The ignition channel of a vehicle log (docs/extensions/channels.md): on where > 0.5.
pub const IGNITION: &str = "ignition";

/// The operation cycles of a recording: the stretches in which its vehicle log's
/// [`IGNITION`] channel is on, each from the first sample on to the first sample off (or
/// `duration`); a missing value holds the last state. Empty (the whole recording one cycle)
/// without that channel, and for a CAN log or logs in memory.
pub fn ignition_cycles(rec: &Recording, duration: f64) -> Result<Vec<Cycle>> {
    let Some(crate::replay::VehicleLog::File(path)) = &rec.vehicle else {
        return Ok(Vec::new());
    };
    if !wheeldiag_logs::channel_names(path)?
        .iter()
        .any(|c| c == IGNITION)
    {
        return Ok(Vec::new());
    }
    let mut src = wheeldiag_logs::open_channels(path, "t", &[IGNITION])?;
    let mut row = [0.0f64; 2];
    let mut cycles: Vec<Cycle> = Vec::new();
    let mut on_since: Option<f64> = None;
    while src.next_row(&mut row)? {
        let [t, ignition] = row;
        if !t.is_finite() || ignition.is_nan() {
            continue;
        }
        match (on_since, ignition > 0.5) {
            (None, true) => on_since = Some(t),
            (Some(start), false) => {
                cycles.push(Cycle { start, end: t });
                on_since = None;
            }
            _ => {}
        }
    }
    if let Some(start) = on_since.filter(|s| *s < duration) {
        cycles.push(Cycle {
            start,
            end: duration,
        });
    }
    Ok(cycles)
}

/// Replays and diagnoses, the plots by `figures` (if `cfg.plots`); the output folder appears
/// only if everything succeeded.
pub fn execute(cfg: &DiagnoseConfig, figures: DrawFigures<'_>) -> Result<DiagnoseReport> {
    let rec = &cfg.recording;
    let meta = &rec.meta;
    let setup = DiagnosisSetup::of(meta, &rec.meta_origin)?;
    let rates = setup.rates;
    let (v_rows, m_rows) = rows_hint(rec)?;
    let name = meta.scenario.clone().unwrap_or_else(|| "recording".into());
    let estimate = match meta.kind {
        ScenarioKind::Vehicle => v_rows as f64 / rates.vehicle,
        ScenarioKind::MotorBench => m_rows as f64 / rates.motor_control,
    };
    let mut scenario = as_scenario(rec, &name, estimate.max(1e-3), rates);

    let out = OutputDir::create(&cfg.out)?;
    let dir = out.path().to_path_buf();
    let make = |trace: &TraceSpec<'_>| setup.diagnosis_run(trace);
    let mut collector = Collector::new(&scenario, Some(&dir), None, Some(&make), false)?;
    let started = Instant::now();
    let (vehicle_truth, motor_truth) = no_truth();
    let lanes = split_lanes(&mut collector, rec, motor_truth);
    let (summary, lanes) = {
        let mut feed = Feed {
            collector: &mut collector,
            truth: vehicle_truth,
        };
        replay(rec, lanes, &mut feed)?
    };
    rejoin_lanes(&mut collector, lanes);
    collector.finish()?;
    let seconds = started.elapsed().as_secs_f64();
    scenario.duration = summary.duration;
    let cycles = ignition_cycles(rec, summary.duration)?;
    let diagnosis = match &mut collector.diagnosis {
        Some(d) => {
            let (events, memory) = d.finish_with_memory(&cycles, summary.duration)?;
            DiagnosisFile::new(&name, summary.duration, events).with_memory(memory)
        }
        None => DiagnosisFile::new(&name, summary.duration, Vec::new()),
    };
    crate::output::write_in(&dir.join("diagnosis.json"), diagnosis.to_json()? + "\n")?;
    if cfg.plots {
        figures(&scenario, &collector, &dir).map_err(ErrorKind::Figures)?;
    }
    let out = out.commit()?;
    Ok(DiagnoseReport {
        replay: summary,
        seconds,
        diagnosis,
        out,
    })
}
