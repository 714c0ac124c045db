//! `wheeldiag simulate FILE --out DIR [--record]`: runs one scenario and writes its trace,
//! plots (drawn by the caller's [`DrawFigures`]), `diagnosis.json` and (with `--record`) the
//! measurement logs of `spec/channels.md`.

use crate::collect::Collector;
use crate::diagnose_run::{DiagnosisRun, TraceSpec};
use crate::diagnosis::DiagnosisFile;
use crate::output::OutputDir;
use crate::scheme::Scheme;
use crate::{BoxError, ErrorKind, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;
use wheeldiag_core::integrated::DiagnoserConfig;
use wheeldiag_core::motor::MotorModel;
use wheeldiag_core::vehicle::VehicleModelParams;
use wheeldiag_logs::Format;
use wheeldiag_sim::run::{RunSummary, run};
use wheeldiag_sim::scenario::{Scenario, ScenarioKind, parse};
use wheeldiag_sim::setup::Setup;

/// A validated `simulate` invocation.
#[derive(Debug, Clone)]
pub struct SimulateConfig {
    /// The scenario file.
    pub path: PathBuf,
    /// Its validated content.
    pub scenario: Scenario,
    /// Resolved parameters.
    pub setup: Setup,
    /// Output folder.
    pub out: PathBuf,
    /// Write `record/` in this format.
    pub record: Option<Format>,
    /// Draw the PNG plots.
    pub plots: bool,
    /// The diagnoser's nominal vehicle model (preset fit plus `[diagnosis] model.*`).
    pub model: VehicleModelParams,
    /// The diagnoser's nominal motor model.
    pub motor_model: MotorModel,
    /// The diagnoser's settings (`[diagnosis]`).
    pub diagnosis: DiagnoserConfig,
    /// The threshold scheme they were built on (`[diagnosis] thresholds`).
    pub scheme: Scheme,
}

/// Draws the figures of a finished run into its output folder `dir`; returns the files
/// written. The session does not plot: the caller hands this in (the report crate's
/// `figures::draw`), and [`execute`] calls it if [`SimulateConfig::plots`] is set.
pub type DrawFigures<'a> =
    &'a dyn Fn(&Scenario, &Collector, &Path) -> std::result::Result<Vec<PathBuf>, BoxError>;

/// Reads a text file, naming it in the error.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| {
        ErrorKind::File {
            action: "read",
            path: path.to_path_buf(),
            source,
        }
        .into()
    })
}

/// Reads and validates a scenario file: every error names the file, line, key and value.
pub fn load_scenario(path: &Path) -> Result<(Scenario, Setup)> {
    let text = read_text(path)?;
    scenario_from_text(&text, &path.display().to_string())
}

/// Validates a scenario's text; `origin` (a file name) prefixes the errors.
pub fn scenario_from_text(text: &str, origin: &str) -> Result<(Scenario, Setup)> {
    let invalid = |error| ErrorKind::Scenario {
        origin: origin.to_string(),
        error,
    };
    let scenario = parse(text).map_err(invalid)?;
    let setup = Setup::of(&scenario).map_err(invalid)?;
    Ok((scenario, setup))
}

impl SimulateConfig {
    /// Validates the arguments before any work.
    pub fn new(
        path: &Path,
        out: Option<&Path>,
        record: Option<Format>,
        plots: bool,
    ) -> Result<Self> {
        let text = read_text(path)?;
        let mut cfg = Self::from_text(&text, &path.display().to_string())?;
        cfg.path = path.to_path_buf();
        if let Some(out) = out {
            cfg.out = out.to_path_buf();
        }
        cfg.record = record;
        cfg.plots = plots;
        Ok(cfg)
    }

    /// The integrated diagnoser for this scenario (vehicle or bench), tracing as `trace` says.
    pub fn diagnosis_run(&self, trace: &TraceSpec<'_>) -> Result<DiagnosisRun> {
        let motor_dt = 1.0 / self.scenario.rates.motor_control;
        match self.scenario.kind {
            ScenarioKind::Vehicle => {
                let vehicle_dt = 1.0 / self.scenario.rates.vehicle;
                DiagnosisRun::vehicle(
                    self.model,
                    self.motor_model,
                    self.diagnosis,
                    vehicle_dt,
                    motor_dt,
                    trace,
                )
            }
            ScenarioKind::MotorBench => {
                DiagnosisRun::bench(self.motor_model, self.diagnosis, motor_dt, trace)
            }
        }
    }

    /// The diagnoser's settings with the threshold scheme `scheme` in place of the scenario's
    /// (its other `[diagnosis]` keys applied over it as usual): a campaign's variants.
    pub fn diagnosis_with(&self, scheme: Scheme) -> Result<DiagnoserConfig> {
        let mut model =
            wheeldiag_sim::nominal::vehicle_model(&self.setup.vehicle, &self.setup.motor);
        let mut diagnosis = DiagnoserConfig::default();
        crate::diagnose_run::configure_with(
            &mut model,
            &mut diagnosis,
            &self.scenario.diagnosis,
            Some(scheme),
        )
        .map_err(|error| ErrorKind::Settings {
            origin: self.path.display().to_string(),
            error,
        })?;
        Ok(diagnosis)
    }

    /// A configuration from a scenario's text (no file): output `out/NAME`, no recording, plots.
    pub fn from_text(text: &str, origin: &str) -> Result<Self> {
        let (scenario, setup) = scenario_from_text(text, origin)?;
        let out = PathBuf::from("out").join(&scenario.name);
        let mut model = wheeldiag_sim::nominal::vehicle_model(&setup.vehicle, &setup.motor);
        let mut diagnosis = DiagnoserConfig::default();
        let scheme =
            crate::diagnose_run::configure(&mut model, &mut diagnosis, &scenario.diagnosis)
                .map_err(|error| ErrorKind::Settings {
                    origin: origin.to_string(),
                    error,
                })?;
        Ok(SimulateConfig {
            motor_model: crate::diagnose_run::motor_model(&setup.motor),
            model,
            diagnosis,
            scheme,
            path: PathBuf::from(origin),
            scenario,
            setup,
            out,
            record: None,
            plots: true,
        })
    }
}

/// What a finished `simulate` did.
#[derive(Debug)]
pub struct SimulateReport {
    /// The run loop's summary.
    pub run: RunSummary,
    /// Wall-clock time of the simulation loop (with trace writing), s.
    pub seconds: f64,
    /// The output folder.
    pub out: PathBuf,
    /// Plot files, relative to `out`.
    pub plots: Vec<PathBuf>,
    /// The diagnosis written to `diagnosis.json`.
    pub diagnosis: DiagnosisFile,
}

/// Writes `meta.toml` of a recording: the hardware tables of the scenario and the plant's
/// inverter `motor` (spec/channels.md).
pub fn write_meta(
    dir: &Path,
    s: &Scenario,
    motor: &wheeldiag_sim::drive::MotorParams,
) -> Result<()> {
    crate::output::write_in(&dir.join("meta.toml"), meta_text(s, motor)?)?;
    Ok(())
}

/// The text of a recording's `meta.toml` ([`write_meta`]).
pub fn meta_text(s: &Scenario, motor: &wheeldiag_sim::drive::MotorParams) -> Result<String> {
    let mut doc = toml::Table::new();
    doc.insert("kind".into(), s.kind.as_str().into());
    doc.insert("scenario".into(), s.name.clone().into());
    doc.insert("park".into(), "q-on-a".into());
    doc.insert("voltage_delay_samples".into(), toml::Value::Integer(0));
    let table = |c: &wheeldiag_sim::scenario::PresetChoice| {
        let mut t = c.override_table();
        t.insert("preset".into(), c.preset.clone().into());
        toml::Value::Table(t)
    };
    if s.kind == ScenarioKind::Vehicle {
        doc.insert("vehicle".into(), table(&s.vehicle));
    }
    doc.insert("motor".into(), table(&s.motor));
    let mut inverter = toml::Table::new();
    inverter.insert("dead_time".into(), motor.dead_time.into());
    inverter.insert(
        "switching_frequency".into(),
        motor.switching_frequency.into(),
    );
    inverter.insert("v_dc".into(), motor.v_dc.into());
    inverter.insert("current_band".into(), motor.dead_time_current_band.into());
    doc.insert("inverter".into(), toml::Value::Table(inverter));
    let mut rates = toml::Table::new();
    rates.insert("motor_control".into(), s.rates.motor_control.into());
    rates.insert("vehicle".into(), s.rates.vehicle.into());
    rates.insert("gps".into(), s.rates.gps.into());
    doc.insert("rates".into(), toml::Value::Table(rates));
    // The diagnoser of the live run knows the plant's own wheel radii (calibrated); a replay
    // would otherwise take them as uncalibrated (`diagnose::RECORDING_RADIUS_PRIOR`).
    let mut d: toml::Table = toml::Table::new();
    d.insert("radius.prior".into(), 0.0.into());
    for o in &s.diagnosis {
        d.insert(o.key.clone(), o.value.clone());
    }
    doc.insert("diagnosis".into(), toml::Value::Table(d));
    let text = format!(
        "# Recording of scenario {:?} by wheeldiag {} (spec/channels.md)\n{}",
        s.name,
        env!("CARGO_PKG_VERSION"),
        toml::to_string(&doc)?
    );
    Ok(text)
}

/// The result of [`run_in_memory`].
pub struct MemoryRun {
    /// The diagnosis, as `diagnosis.json` would hold it.
    pub diagnosis: DiagnosisFile,
    /// The decimated traces (plant, measurements, residuals, thresholds).
    pub collector: Collector,
    /// The run loop's summary.
    pub run: RunSummary,
}

/// Simulates and diagnoses `cfg`'s scenario without writing any file (tests, campaigns).
pub fn run_in_memory(cfg: &SimulateConfig) -> Result<MemoryRun> {
    run_keeping(cfg, None)
}

/// [`run_in_memory`], keeping full-rate copies of the run in the collector's
/// [`Collector::kept`] if `keep` is `Some(motor_logs)` ([`Collector::keep_in_memory`]).
pub fn run_keeping(cfg: &SimulateConfig, keep: Option<bool>) -> Result<MemoryRun> {
    let make = |trace: &TraceSpec<'_>| cfg.diagnosis_run(trace);
    let mut collector = Collector::new(&cfg.scenario, None, None, Some(&make), false)?;
    if let Some(motor_logs) = keep {
        collector.keep_in_memory(&cfg.scenario, motor_logs);
    }
    let run = run(&cfg.scenario, &cfg.setup, &mut collector)?;
    collector.finish()?;
    Ok(MemoryRun {
        diagnosis: finish_diagnosis(&mut collector, &cfg.scenario)?,
        collector,
        run,
    })
}

/// The `diagnosis.json` of a finished run, with its event memory over the scenario's
/// `[[cycle]]`s (vehicle and bench runs alike).
fn finish_diagnosis(collector: &mut Collector, scenario: &Scenario) -> Result<DiagnosisFile> {
    Ok(match &mut collector.diagnosis {
        Some(d) => {
            let (events, memory) = d.finish_with_memory(&scenario.cycles, scenario.duration)?;
            DiagnosisFile::new(&scenario.name, scenario.duration, events).with_memory(memory)
        }
        None => DiagnosisFile::new(&scenario.name, scenario.duration, Vec::new()),
    })
}

/// Runs the simulation and writes everything, the plots by `figures` (if `cfg.plots`); the
/// output folder appears only if all succeeded.
pub fn execute(cfg: &SimulateConfig, figures: DrawFigures<'_>) -> Result<SimulateReport> {
    let out = OutputDir::create(&cfg.out)?;
    let dir = out.path().to_path_buf();
    let make = |trace: &TraceSpec<'_>| cfg.diagnosis_run(trace);
    let mut collector = Collector::new(&cfg.scenario, Some(&dir), cfg.record, Some(&make), true)?;
    let started = Instant::now();
    let summary = run(&cfg.scenario, &cfg.setup, &mut collector)?;
    collector.finish()?;
    let seconds = started.elapsed().as_secs_f64();
    if cfg.record.is_some() {
        write_meta(&dir.join("record"), &cfg.scenario, &cfg.setup.motor)?;
    }
    let diagnosis = finish_diagnosis(&mut collector, &cfg.scenario)?;
    crate::output::write_in(&dir.join("diagnosis.json"), diagnosis.to_json()? + "\n")?;
    if cfg.path.is_file() {
        crate::output::copy_in(&cfg.path, &dir.join("scenario.toml"))?;
    }
    let plots = if cfg.plots {
        figures(&cfg.scenario, &collector, &dir)
            .map_err(ErrorKind::Figures)?
            .into_iter()
            .filter_map(|p| p.file_name().map(PathBuf::from))
            .collect()
    } else {
        Vec::new()
    };
    let out = out.commit()?;
    Ok(SimulateReport {
        run: summary,
        seconds,
        out,
        plots,
        diagnosis,
    })
}
