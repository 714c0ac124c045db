//! `wheeldiag paper [--scenarios DIR] [--out DIR]`: runs every scenario of a folder (by default
//! `scenarios/paper/`, the seed paper's experiments) as `simulate` does, and writes one
//! self-contained HTML page `OUT/index.html` (figures as base64 PNG data URIs, CSS inline) next
//! to each run's own output folder `OUT/<scenario name>/`.
//!
//! The page shows, per experiment: the scenario's description, the injected faults, the
//! diagnosed events of `diagnosis.json`, a verdict per fault by the scoring rules of
//! `spec/diagnosis-output.md` ([`wheeldiag_session::score`]) and the run's figures; at the top
//! a summary table, the seed paper's Tables 1, 2, 3 and 6 as the diagnoser holds them
//! ([`tables`]), the structural analysis of `wheeldiag analyze` (signatures, isolability with
//! each non-isolable pair's reason, MSO sets, proposed tests: [`analysis`]) and figure 2, the
//! tire fit ([`tirefit`]). `OUT` appears whole or not at all.

pub mod analysis;
pub mod tables;
pub mod tirefit;

use crate::{Error, Result};
use base64::Engine;
use base64::engine::general_purpose::STANDARD;
use serde::Serialize;
use std::path::{Path, PathBuf};
use wheeldiag_core::FaultKind;
use wheeldiag_core::id::FaultTarget;
use wheeldiag_session::diagnosis::{DiagnosisFile, Event};
use wheeldiag_session::output::OutputDir;
use wheeldiag_session::score::{EventRole, InjectedFault, RunScore, Verdict, score};
use wheeldiag_session::simulate::{SimulateConfig, execute as simulate};
use wheeldiag_sim::scenario::{FaultSpec, Scenario, ScenarioKind};

/// The page template (minijinja), embedded in the binary.
const TEMPLATE: &str = include_str!("../../templates/paper.html");

/// Figures of a vehicle run, in page order, with their captions.
const VEHICLE_FIGURES: [(&str, &str); 7] = [
    (
        "vehicle.png",
        "Vehicle motion: speed, accelerations, yaw rate and steering angle, true and measured.",
    ),
    (
        "diagnosis_forces.png",
        "Longitudinal tire force per wheel, plant against the diagnoser's estimate (eq. 14); \
         paper figs. 5(a-c), 6(a-c).",
    ),
    (
        "residuals_r1_r4.png",
        "r1-r4: wheel dynamics with the online k_x (eq. 10) and their adaptive thresholds; \
         paper fig. 5(d).",
    ),
    (
        "residuals_r5_r8.png",
        "r5-r8: bicycle-model yaw rate, accelerations, GPS speed (eqs. 21-24); paper fig. 5(e).",
    ),
    (
        "residuals_r9_r12.png",
        "r9-r12: wheel dynamics with the nominal k_x (eqs. 26-29); paper fig. 5(f).",
    ),
    (
        "diagnosis_flags.png",
        "Eq. (44) flags H_i, the isolation decision before debouncing, the online k_x.",
    ),
    (
        "torques.png",
        "Drive torque per wheel: command against delivered.",
    ),
];

/// Figures of a motor-bench run.
const BENCH_FIGURES: [(&str, &str); 2] = [
    (
        "motor_bench.png",
        "Bench motor: torque, phase and d-q currents, d-q voltages, rotor speed.",
    ),
    (
        "lowlevel_bench.png",
        "Low-level diagnosis: r13, r14 with envelope and threshold, flags f(L1), f(L2) \
         (eqs. 40-46); paper figs. 9-13 / 15-19.",
    ),
];

/// A validated `paper` invocation.
#[derive(Debug, Clone)]
pub struct PaperConfig {
    /// The scenario folder.
    pub scenarios: PathBuf,
    /// The report folder.
    pub out: PathBuf,
    /// One `simulate` configuration per scenario file, in file-name order.
    pub runs: Vec<SimulateConfig>,
}

impl PaperConfig {
    /// Reads and validates every `*.toml` of `scenarios` before any work: a bad file fails
    /// with its name, two scenarios of one name fail (their folders would collide).
    pub fn new(scenarios: &Path, out: &Path) -> Result<Self> {
        let folder_error = |source| Error::File {
            action: "read scenario folder",
            path: scenarios.to_path_buf(),
            source,
        };
        let entries = std::fs::read_dir(scenarios).map_err(folder_error)?;
        let mut files = Vec::new();
        for entry in entries {
            let path = entry.map_err(folder_error)?.path();
            if path.is_file() && path.extension().is_some_and(|e| e == "toml") {
                files.push(path);
            }
        }
        files.sort();
        if files.is_empty() {
            return Err(Error::NoScenarios(scenarios.to_path_buf()));
        }
        let mut runs: Vec<SimulateConfig> = Vec::with_capacity(files.len());
        for f in &files {
            let mut cfg = SimulateConfig::new(f, None, None, true)?;
            if let Some(other) = runs.iter().find(|r| r.scenario.name == cfg.scenario.name) {
                return Err(Error::DuplicateName {
                    file: f.clone(),
                    name: cfg.scenario.name.clone(),
                    other: other.path.clone(),
                });
            }
            cfg.out = out.join(&cfg.scenario.name);
            runs.push(cfg);
        }
        Ok(PaperConfig {
            scenarios: scenarios.to_path_buf(),
            out: out.to_path_buf(),
            runs,
        })
    }
}

/// What a finished `paper` did, one line per experiment.
#[derive(Debug)]
pub struct PaperReport {
    /// The report folder.
    pub out: PathBuf,
    /// The page.
    pub index: PathBuf,
    /// Per experiment: name and score.
    pub experiments: Vec<(String, RunScore)>,
}

/// An embedded figure.
#[derive(Debug, Serialize)]
struct FigureView {
    file: String,
    caption: String,
    data_uri: String,
}

/// One injected fault with its verdict.
#[derive(Debug, Serialize)]
struct FaultView {
    number: usize,
    target: String,
    kind: String,
    value: String,
    window: String,
    verdict: Verdict,
    verdict_text: &'static str,
    diagnosed: String,
    delay: String,
}

/// One event of `diagnosis.json`.
#[derive(Debug, Serialize)]
struct EventView {
    fault: String,
    candidates: String,
    tolerable: bool,
    detected_at: String,
    cleared_at: String,
    residuals: String,
    role: String,
    false_alarm: bool,
}

/// One experiment section.
#[derive(Debug, Serialize)]
struct ExperimentView {
    anchor: String,
    name: String,
    file: String,
    description: String,
    kind: &'static str,
    duration: String,
    seed: u64,
    wall: String,
    faults: Vec<FaultView>,
    events: Vec<EventView>,
    false_alarms: usize,
    detected: usize,
    isolated: usize,
    mean_delay: String,
    figures: Vec<FigureView>,
    more_figures: Vec<FigureView>,
}

/// The whole page.
#[derive(Debug, Serialize)]
struct PageView {
    version: &'static str,
    scenarios: String,
    experiments: Vec<ExperimentView>,
    totals: Totals,
    table1: tables::MarkTable,
    table2: tables::MarkTable,
    table3: tables::MarkTable,
    table6: Vec<tables::Table6View>,
    analysis: analysis::AnalysisView,
    tire_label: String,
    tire_rows: Vec<tirefit::FitRow>,
    tire_figures: Vec<String>,
    answer_margin: f64,
    false_alarm_margin: f64,
}

#[derive(Debug, Serialize)]
struct Totals {
    faults: usize,
    detected: usize,
    isolated: usize,
    mean_delay: String,
    false_alarms: usize,
}

fn data_uri(png: &[u8]) -> String {
    format!("data:image/png;base64,{}", STANDARD.encode(png))
}

fn seconds(t: f64) -> String {
    format!("{t:.3} s")
}

fn delay_text(d: Option<f64>) -> String {
    d.map(|d| format!("{:.0} ms", d * 1e3))
        .unwrap_or_else(|| "–".into())
}

/// The unit of a fault target's signal (spec/scenario.md).
fn unit(t: FaultTarget) -> &'static str {
    match t {
        FaultTarget::Ax | FaultTarget::Ay => "m/s²",
        FaultTarget::YawRate | FaultTarget::WheelSpeed(_) => "rad/s",
        FaultTarget::Vx | FaultTarget::VxGps => "m/s",
        FaultTarget::Steer | FaultTarget::Position(_) => "rad",
        FaultTarget::MotorTorque(_) => "N·m",
        FaultTarget::CurrentA(_) | FaultTarget::CurrentB(_) => "A",
    }
}

fn value_text(f: &FaultSpec) -> String {
    let u = unit(f.target);
    match f.kind {
        FaultKind::Offset => format!("{:+} {u}", f.value),
        FaultKind::Gain => format!("× {}", f.value),
        FaultKind::Drift => format!("{:+} {u}/s", f.value),
        FaultKind::Noise => format!("σ = {} {u}", f.value),
        FaultKind::Stuck | FaultKind::Dropout => "–".into(),
    }
}

fn injected(s: &Scenario) -> Vec<InjectedFault> {
    s.faults
        .iter()
        .map(|f| InjectedFault {
            target: f.target.to_string(),
            start: f.start,
            end: f.end,
        })
        .collect()
}

fn verdict_text(v: Verdict) -> &'static str {
    match v {
        Verdict::Isolated => "detected and isolated",
        Verdict::DetectedNotIsolated => "detected, not isolated",
        Verdict::Missed => "missed",
    }
}

fn fault_views(s: &Scenario, sc: &RunScore) -> Vec<FaultView> {
    s.faults
        .iter()
        .zip(&sc.faults)
        .enumerate()
        .map(|(i, (f, r))| FaultView {
            number: i + 1,
            target: f.target.to_string(),
            kind: f.kind.to_string(),
            value: value_text(f),
            window: format!(
                "{:.3} – {} s",
                f.start,
                f.end
                    .map(|e| format!("{e:.3}"))
                    .unwrap_or_else(|| format!("end ({:.3})", r.end))
            ),
            verdict: r.verdict,
            verdict_text: verdict_text(r.verdict),
            diagnosed: r.diagnosed.clone().unwrap_or_else(|| "–".into()),
            delay: delay_text(r.delay),
        })
        .collect()
}

fn event_views(events: &[Event], sc: &RunScore) -> Vec<EventView> {
    events
        .iter()
        .zip(&sc.events)
        .map(|(e, role)| EventView {
            fault: e.fault.clone(),
            candidates: e
                .candidates
                .as_ref()
                .map(|c| c.join(", "))
                .unwrap_or_default(),
            tolerable: e.tolerable,
            detected_at: seconds(e.detected_at),
            cleared_at: e.cleared_at.map(seconds).unwrap_or_else(|| "–".into()),
            residuals: e.residuals.join(", "),
            role: match role {
                EventRole::Answers(f) => {
                    let n: Vec<String> = f.iter().map(|i| format!("#{}", i + 1)).collect();
                    format!("answers fault {}", n.join(", "))
                }
                EventRole::Excused => "within 1 s after a fault (not scored)".into(),
                EventRole::FalseAlarm => "false alarm".into(),
            },
            false_alarm: *role == EventRole::FalseAlarm,
        })
        .collect()
}

/// The figures `simulate` wrote into `dir` that the page shows: the main ones, and (vehicle
/// runs) the low-level figure of each motor.
fn figures(kind: ScenarioKind, dir: &Path) -> Result<(Vec<FigureView>, Vec<FigureView>)> {
    let read = |file: &str, caption: String| -> Result<Option<FigureView>> {
        let path = dir.join(file);
        if !path.is_file() {
            return Ok(None);
        }
        let png = std::fs::read(&path).map_err(|source| Error::File {
            action: "read",
            path: path.clone(),
            source,
        })?;
        Ok(Some(FigureView {
            file: file.to_string(),
            caption,
            data_uri: data_uri(&png),
        }))
    };
    let list: &[(&str, &str)] = match kind {
        ScenarioKind::Vehicle => &VEHICLE_FIGURES,
        ScenarioKind::MotorBench => &BENCH_FIGURES,
    };
    let mut main = Vec::new();
    for (file, caption) in list {
        main.extend(read(file, (*caption).to_string())?);
    }
    let mut more = Vec::new();
    if kind == ScenarioKind::Vehicle {
        for w in wheeldiag_core::Wheel::ALL {
            let file = format!("lowlevel_{w}.png");
            let caption = format!(
                "Low-level diagnosis of the {} motor: torque, d-q voltages and currents, r13, \
                 r14, flags (paper figs. 9-13).",
                w.as_str().to_uppercase()
            );
            more.extend(read(&file, caption)?);
        }
    }
    Ok((main, more))
}

fn anchor(name: &str) -> String {
    let a: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    format!("exp-{a}")
}

/// Renders the page from its data.
fn render(page: &PageView) -> Result<String> {
    let mut env = minijinja::Environment::new();
    env.add_template("paper.html", TEMPLATE)
        .map_err(Error::TemplateParse)?;
    let tmpl = env.get_template("paper.html")?;
    tmpl.render(minijinja::value::Serde(page))
        .map_err(Error::TemplateRender)
}

/// The vehicle the tire fit is drawn for: the first vehicle scenario's (the default preset if
/// every scenario is a bench run), with its name.
fn fit_vehicle(cfg: &PaperConfig) -> Result<(String, wheeldiag_sim::vehicle::VehicleParams)> {
    let Some(r) = cfg
        .runs
        .iter()
        .find(|r| r.scenario.kind == ScenarioKind::Vehicle)
        .or(cfg.runs.first())
    else {
        return Err(Error::NoVehicle);
    };
    let v = &r.scenario.vehicle;
    let label = if v.overrides.is_empty() {
        v.preset.clone()
    } else {
        format!("{} (as overridden in {})", v.preset, r.scenario.name)
    };
    Ok((label, r.setup.vehicle.clone()))
}

/// Runs every scenario and writes the report; `progress` is called with each scenario's name
/// before it runs.
pub fn execute(cfg: &PaperConfig, mut progress: impl FnMut(&str)) -> Result<PaperReport> {
    let out = OutputDir::create(&cfg.out)?;
    let dir = out.path().to_path_buf();
    let mut experiments = Vec::new();
    let mut views = Vec::new();
    for run in &cfg.runs {
        progress(&run.scenario.name);
        let mut run = run.clone();
        run.out = dir.join(&run.scenario.name);
        let report =
            simulate(&run, &|s, c, d| Ok(crate::figures::draw(s, c, d)?)).map_err(|source| {
                Error::Scenario {
                    path: run.path.clone(),
                    source,
                }
            })?;
        let s = &run.scenario;
        let diagnosis: &DiagnosisFile = &report.diagnosis;
        let sc = score(&injected(s), &diagnosis.events, s.duration);
        let (main, more) = figures(s.kind, &report.out)?;
        views.push(ExperimentView {
            anchor: anchor(&s.name),
            name: s.name.clone(),
            file: run
                .path
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default(),
            description: s.description.clone(),
            kind: s.kind.as_str(),
            duration: seconds(s.duration),
            seed: s.seed,
            wall: format!("{:.2} s", report.seconds),
            faults: fault_views(s, &sc),
            events: event_views(&diagnosis.events, &sc),
            false_alarms: sc.false_alarms.len(),
            detected: sc.detected(),
            isolated: sc.isolated(),
            mean_delay: delay_text(sc.mean_delay()),
            figures: main,
            more_figures: more,
        });
        experiments.push((s.name.clone(), sc));
    }
    let all_delays: Vec<f64> = experiments
        .iter()
        .flat_map(|(_, s)| s.faults.iter().filter_map(|f| f.delay))
        .collect();
    let totals = Totals {
        faults: experiments.iter().map(|(_, s)| s.faults.len()).sum(),
        detected: experiments.iter().map(|(_, s)| s.detected()).sum(),
        isolated: experiments.iter().map(|(_, s)| s.isolated()).sum(),
        mean_delay: delay_text(
            (!all_delays.is_empty())
                .then(|| all_delays.iter().sum::<f64>() / all_delays.len() as f64),
        ),
        false_alarms: experiments.iter().map(|(_, s)| s.false_alarms.len()).sum(),
    };
    let (tire_label, vehicle) = fit_vehicle(cfg)?;
    let fit = tirefit::tire_fit(&vehicle, &tire_label)?;
    let page = PageView {
        version: env!("CARGO_PKG_VERSION"),
        scenarios: cfg.scenarios.display().to_string(),
        experiments: views,
        totals,
        table1: tables::table1(),
        table2: tables::table2(),
        table3: tables::table3(),
        table6: tables::table6(),
        analysis: analysis::diagnoser()?,
        tire_label,
        tire_rows: fit.rows,
        tire_figures: fit.figures.iter().map(|p| data_uri(p)).collect(),
        answer_margin: wheeldiag_session::score::ANSWER_MARGIN,
        false_alarm_margin: wheeldiag_session::score::FALSE_ALARM_MARGIN,
    };
    let html = render(&page)?;
    std::fs::write(dir.join("index.html"), html).map_err(|source| Error::File {
        action: "write",
        path: dir.join("index.html"),
        source,
    })?;
    let out = out.commit()?;
    Ok(PaperReport {
        index: out.join("index.html"),
        out,
        experiments,
    })
}
