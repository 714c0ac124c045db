//! `wheeldiag._native`: the Python bindings of wheeldiag (pyo3), the binding layer only. Every
//! computation is the library crates': a scenario run is `wheeldiag_session::simulate`, a
//! diagnosis of a folder or of arrays is `wheeldiag_session::diagnose::diagnose_in_memory`
//! (arrays through `wheeldiag_session::memory`), the streaming `Diagnoser` is
//! `wheeldiag_session::stream`, a campaign is `wheeldiag_campaign`. The Rust work runs with the
//! GIL released. The Python package `wheeldiag` (python/wheeldiag/) wraps these functions
//! (pandas frames, the `Run` class) and re-exports the `Diagnoser` class and the exceptions.

mod convert;
mod errors;
mod stream;

use convert::{Source, columns_dict, serde_to_py, table_to_py, toml_to_py};
use errors::Class;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use wheeldiag_campaign::exec::ExecOptions;
use wheeldiag_session::diagnose::diagnose_in_memory;
use wheeldiag_session::diagnosis::DiagnosisFile;
use wheeldiag_session::memory::MemoryLog;
use wheeldiag_session::replay::{Recording, parse_map};
use wheeldiag_session::simulate::{SimulateConfig, meta_text, run_keeping};
use wheeldiag_session::{Error, ErrorKind};
use wheeldiag_sim::preset::{Preset, PresetKind, names};
use wheeldiag_sim::scenario::{Meta, parse_meta};

/// Origins that errors name for a scenario or meta given as text or as a dict.
const SCENARIO_TEXT: &str = "scenario";
const SCENARIO_DICT: &str = "scenario (dict)";

/// An error about a dict: line numbers refer to TOML text the caller never saw; the key stays.
pub(crate) fn without_lines(e: Error) -> Error {
    match e.into_kind() {
        ErrorKind::Scenario { origin, mut error } => {
            error.line = None;
            ErrorKind::Scenario { origin, error }.into()
        }
        other => other.into(),
    }
}

fn toml_text(t: &toml::Table, class: Class) -> PyResult<String> {
    toml::to_string(t).map_err(|e| errors::input(class, format!("cannot write TOML: {e}")))
}

/// A meta (`meta.toml`) from a path, text or dict, with its origin.
pub(crate) fn load_meta(src: Source) -> PyResult<(Meta, String)> {
    let (text, origin, dict) = match src {
        Source::Path(p) => {
            let text = std::fs::read_to_string(&p).map_err(|e| {
                errors::input(
                    Class::Recording,
                    format!("cannot read {}: {e}", p.display()),
                )
            })?;
            (text, p.display().to_string(), false)
        }
        Source::Text(t) => (t, "meta".to_string(), false),
        Source::Table(t) => (
            toml_text(&t, Class::Scenario)?,
            "meta (dict)".to_string(),
            true,
        ),
    };
    match parse_meta(&text) {
        Ok(m) => Ok((m, origin)),
        Err(error) => {
            let e: Error = ErrorKind::Scenario {
                origin: origin.clone(),
                error,
            }
            .into();
            let e = if dict { without_lines(e) } else { e };
            Err(errors::session(e, Class::Scenario))
        }
    }
}

/// Named columns (a log or a trace).
type Columns = Vec<(&'static str, Vec<f64>)>;
/// Named columns per motor.
type PerMotor = Vec<(&'static str, Columns)>;

/// The kept columns of a run (plain vectors, made without the GIL).
struct SimOutput {
    diagnosis: DiagnosisFile,
    kind: &'static str,
    vehicle: Option<Columns>,
    motors: PerMotor,
    vehicle_truth: Option<Columns>,
    motor_truth: PerMotor,
    residuals: Option<Columns>,
    low_residuals: PerMotor,
    meta: Option<String>,
    seconds: f64,
}

fn run_scenario(cfg: &SimulateConfig, record: bool) -> wheeldiag_session::Result<SimOutput> {
    let started = std::time::Instant::now();
    let mut run = run_keeping(cfg, Some(record))?;
    let seconds = started.elapsed().as_secs_f64();
    let names = run.collector.motor_names.clone();
    let kept = run.collector.kept.take();
    let (vehicle, motors, vehicle_truth, motor_truth) = match kept {
        Some(k) => (
            k.vehicle.map(|t| t.into_columns()),
            names
                .iter()
                .copied()
                .zip(k.motors.into_iter().map(|t| t.into_columns()))
                .collect(),
            k.vehicle_truth.map(|t| t.into_columns()),
            names
                .iter()
                .copied()
                .zip(k.motor_truth.into_iter().map(|t| t.into_columns()))
                .collect(),
        ),
        None => (None, Vec::new(), None, Vec::new()),
    };
    let copy = |t: &wheeldiag_session::table::Table| {
        t.columns()
            .map(|(n, c)| (n, c.to_vec()))
            .collect::<Vec<_>>()
    };
    let (residuals, low_residuals) = match &run.collector.diagnosis {
        Some(d) => (
            d.high_trace().map(copy),
            d.low_traces().map(|(n, t)| (n, copy(t))).collect(),
        ),
        None => (None, Vec::new()),
    };
    let meta = if record {
        Some(meta_text(&cfg.scenario, &cfg.setup.motor)?)
    } else {
        None
    };
    Ok(SimOutput {
        diagnosis: run.diagnosis,
        kind: cfg.scenario.kind.as_str(),
        vehicle,
        motors,
        vehicle_truth,
        motor_truth,
        residuals,
        low_residuals,
        meta,
        seconds,
    })
}

fn nested<'py>(py: Python<'py>, per_motor: PerMotor) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, cols) in per_motor {
        d.set_item(name, columns_dict(py, cols)?)?;
    }
    Ok(d)
}

/// Simulates and diagnoses a scenario (a path, TOML text or a dict of spec/scenario.md);
/// returns the parts of a `Run` as a dict (the Python `simulate` wraps it).
#[pyfunction]
#[pyo3(signature = (scenario, record = false))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    record: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let src = convert::source(scenario, "scenario", Class::Scenario)?;
    let dict = matches!(src, Source::Table(_));
    let cfg = match src {
        Source::Path(p) => SimulateConfig::new(&p, None, None, false),
        Source::Text(t) => SimulateConfig::from_text(&t, SCENARIO_TEXT),
        Source::Table(t) => {
            SimulateConfig::from_text(&toml_text(&t, Class::Scenario)?, SCENARIO_DICT)
        }
    }
    .map_err(|e| {
        let e = if dict { without_lines(e) } else { e };
        errors::session(e, Class::Scenario)
    })?;
    let out = py
        .detach(|| run_scenario(&cfg, record))
        .map_err(|e| errors::session(e, Class::Scenario))?;
    let d = PyDict::new(py);
    d.set_item("name", &cfg.scenario.name)?;
    d.set_item("kind", out.kind)?;
    d.set_item("duration", cfg.scenario.duration)?;
    d.set_item("seconds", out.seconds)?;
    d.set_item("diagnosis", serde_to_py(py, &out.diagnosis)?)?;
    let vehicle = match out.vehicle {
        Some(v) => Some(columns_dict(py, v)?),
        None => None,
    };
    d.set_item("vehicle", vehicle)?;
    d.set_item("motors", nested(py, out.motors)?)?;
    let trace = PyDict::new(py);
    let vt = match out.vehicle_truth {
        Some(v) => Some(columns_dict(py, v)?),
        None => None,
    };
    trace.set_item("vehicle", vt)?;
    trace.set_item("motors", nested(py, out.motor_truth)?)?;
    d.set_item("trace", trace)?;
    let res = PyDict::new(py);
    let high = match out.residuals {
        Some(v) => Some(columns_dict(py, v)?),
        None => None,
    };
    res.set_item("vehicle", high)?;
    res.set_item("motors", nested(py, out.low_residuals)?)?;
    d.set_item("residuals", res)?;
    let meta = match out.meta {
        Some(text) => {
            let t: toml::Table = text
                .parse()
                .map_err(|e| errors::input(Class::Scenario, format!("recording meta: {e}")))?;
            Some(table_to_py(py, &t)?)
        }
        None => None,
    };
    d.set_item("meta", meta)?;
    Ok(d)
}

/// Diagnoses a recording folder (spec/channels.md); `map` holds `--map` entries
/// (`OURS=THEIRS[*SCALE]`). Returns the `diagnosis.json` dict.
#[pyfunction]
#[pyo3(signature = (recording, map = Vec::new()))]
fn diagnose_folder<'py>(
    py: Python<'py>,
    recording: PathBuf,
    map: Vec<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let file = py
        .detach(|| {
            let rec = Recording::open(&recording, parse_map(&map)?)?;
            diagnose_in_memory(&rec)
        })
        .map_err(|e| errors::session(e, Class::Recording))?;
    serde_to_py(py, &file.0)
}

/// Columns of float64 arrays (a dict of channel name to 1-D array) as a log in memory.
fn memory_log(name: &str, d: &Bound<'_, PyDict>) -> PyResult<MemoryLog> {
    let mut cols = Vec::with_capacity(d.len());
    for (k, v) in d.iter() {
        let channel = k.str()?.to_cow()?.into_owned();
        let arr = v
            .extract::<numpy::PyReadonlyArray1<'_, f64>>()
            .map_err(|_| {
                errors::input(
                    Class::Recording,
                    format!("{name}: channel `{channel}`: expected a 1-D array of float64"),
                )
            })?;
        let values = match arr.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => arr.as_array().iter().copied().collect(),
        };
        cols.push((channel, values));
    }
    MemoryLog::new(name, cols).map_err(|e| errors::session(e, Class::Recording))
}

/// Diagnoses logs held as arrays: `vehicle` (channel name to 1-D float64 array, or None),
/// `motors` (wheel name to such a dict), `meta` (a path, TOML text or dict of meta.toml).
/// Returns the `diagnosis.json` dict.
#[pyfunction]
#[pyo3(signature = (vehicle, motors, meta))]
fn diagnose_arrays<'py>(
    py: Python<'py>,
    vehicle: Option<Bound<'py, PyDict>>,
    motors: Bound<'py, PyDict>,
    meta: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let (meta, origin) = load_meta(convert::source(meta, "meta", Class::Scenario)?)?;
    let vehicle = match &vehicle {
        Some(v) => Some(memory_log("vehicle", v)?),
        None => None,
    };
    let mut logs = Vec::with_capacity(motors.len());
    for (k, v) in motors.iter() {
        let wheel = k.str()?.to_cow()?.into_owned();
        let name = format!("motors[{wheel:?}]");
        let d = v.cast::<PyDict>().map_err(|_| {
            errors::input(
                Class::Recording,
                format!("{name}: expected a dict of arrays or a DataFrame"),
            )
        })?;
        let id = wheeldiag_session::replay::motor_of(meta.kind, &wheel, &origin)
            .map_err(|e| errors::session(e, Class::Recording))?;
        logs.push((id, memory_log(&name, d)?));
    }
    let file = py
        .detach(|| {
            let rec = Recording::from_memory(meta, &origin, vehicle, logs)?;
            diagnose_in_memory(&rec)
        })
        .map_err(|e| errors::session(e, Class::Recording))?;
    serde_to_py(py, &file.0)
}

/// Runs a campaign file (docs/campaigns.md) on `jobs` threads (all cores if None), with the
/// baseline variants if `baseline`; writes the CLI's output folder too if `out` is given.
/// Returns the `metrics.json` dict.
#[pyfunction]
#[pyo3(signature = (path, jobs = None, baseline = false, out = None))]
fn campaign<'py>(
    py: Python<'py>,
    path: PathBuf,
    jobs: Option<usize>,
    baseline: bool,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    if jobs == Some(0) {
        return Err(errors::CampaignError::new_err("jobs: must be at least 1"));
    }
    let opts = ExecOptions {
        jobs,
        shard: None,
        baseline,
    };
    let metrics = py
        .detach(|| -> wheeldiag_campaign::Result<_> {
            let c = wheeldiag_campaign::load(&path)?;
            let records = wheeldiag_campaign::exec::execute(&c, &opts, &())?;
            match &out {
                Some(dir) => Ok(wheeldiag_campaign::write(&c, &records, dir, None)?.1),
                None => Ok(wheeldiag_campaign::metrics::metrics(
                    &c.spec.name,
                    c.spec.seed,
                    &records,
                )),
            }
        })
        .map_err(errors::campaign)?;
    serde_to_py(py, &metrics)
}

/// The built-in presets: `{kind: {name: {"description": str, "parameters": {name: {"value",
/// "unit", "source"}}}}}` for the kinds `vehicle`, `motor`, `sensors`.
#[pyfunction]
fn presets(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let all = PyDict::new(py);
    for kind in [PresetKind::Vehicle, PresetKind::Motor, PresetKind::Sensors] {
        let of_kind = PyDict::new(py);
        for name in names(kind) {
            let p = Preset::builtin(kind, name)
                .map_err(|e| errors::input(Class::Scenario, errors::message(&e)))?;
            let params = PyDict::new(py);
            for x in &p.params {
                let d = PyDict::new(py);
                d.set_item("value", toml_to_py(py, &x.value)?)?;
                d.set_item("unit", &x.unit)?;
                d.set_item("source", &x.source)?;
                params.set_item(&x.name, d)?;
            }
            let d = PyDict::new(py);
            d.set_item("description", &p.description)?;
            d.set_item("parameters", params)?;
            of_kind.set_item(name, d)?;
        }
        all.set_item(kind.table(), of_kind)?;
    }
    Ok(all)
}

/// wheeldiag's native module (pyo3): see the `wheeldiag` package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("WheeldiagError", py.get_type::<errors::WheeldiagError>())?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("RecordingError", py.get_type::<errors::RecordingError>())?;
    m.add("SampleError", py.get_type::<errors::SampleError>())?;
    m.add("CampaignError", py.get_type::<errors::CampaignError>())?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(diagnose_folder, m)?)?;
    m.add_function(wrap_pyfunction!(diagnose_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(campaign, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_class::<stream::Diagnoser>()?;
    Ok(())
}
