//! Running a campaign's runs: each sampled run becomes scenario text, is validated like a
//! scenario file, simulated once and diagnosed by every diagnoser variant at the same time
//! (one observer feeding several [`DiagnosisRun`]s), all in memory. Runs go in parallel over
//! a rayon pool; results come back sorted by run index, so they do not depend on `--jobs`.

use crate::sample::{RunPlan, fault_free_flags, plan};
use crate::spec::CampaignSpec;
use crate::{Chain, Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use wheeldiag_core::integrated::DiagnoserConfig;
use wheeldiag_core::vehicle::VehicleModelParams;
use wheeldiag_core::{FaultTarget, MotorId, MotorSample, VehicleSample};
use wheeldiag_session::diagnose_run::{DiagnosisRun, TraceSpec};
use wheeldiag_session::diagnosis::Event;
use wheeldiag_session::scheme::Scheme;
use wheeldiag_session::simulate::SimulateConfig;
use wheeldiag_sim::run::{MotorTrace, Observer, VehicleTrace};
use wheeldiag_sim::scenario::ScenarioKind;

/// The diagnoser variants of `--baseline`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// The integrated diagnoser as the run configures it (seed paper section 4), with its
    /// `[diagnosis]` table's threshold scheme ([`Scheme::DEFAULT`] unless it names one).
    Full,
    /// The integrated diagnoser with the seed paper's adaptive thresholds of section 2.7 and
    /// the project's hand-set coefficients (`thresholds = "paper"`).
    Paper,
    /// The paper's variant with fixed thresholds at both levels (`threshold.fixed_mode`,
    /// `lowlevel.threshold.fixed_mode`) instead of the adaptive ones (the position residual,
    /// which has no fixed mode, keeps its own).
    Fixed,
    /// The high level alone with the wheel residuals r1-r4 only, the prior art the seed paper
    /// cites as [30, 31], on the paper's thresholds: r5-r12 and the low level (r13, r14 and the
    /// position residual) get infinite thresholds and never fire.
    HighR1R4,
    /// The low level alone: the motor-sensor events as the low level raises them, tolerable
    /// ones counted as diagnoses, without high-level confirmation (derived from the full run).
    LowOnly,
    /// The integrated diagnoser with the thresholds fitted to fault-free data
    /// (`thresholds = "calibrated"`: `campaigns/calibrated.toml`, [`Scheme::Calibrated`])
    /// without its sequential test.
    Calibrated,
    /// The calibrated thresholds with the sequential test (CUSUM on `|r| / th`,
    /// [`wheeldiag_core::sequential`]) of `campaigns/calibrated.toml` beside them
    /// (`thresholds = "sequential"`).
    Sequential,
}

impl Variant {
    /// Every variant, in report order.
    pub const ALL: [Variant; 7] = [
        Variant::Full,
        Variant::Paper,
        Variant::Fixed,
        Variant::HighR1R4,
        Variant::LowOnly,
        Variant::Calibrated,
        Variant::Sequential,
    ];

    /// The name in `metrics.json`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Variant::Full => "full",
            Variant::Paper => "paper",
            Variant::Fixed => "fixed",
            Variant::HighR1R4 => "high-r1-r4",
            Variant::LowOnly => "low-only",
            Variant::Calibrated => "calibrated",
            Variant::Sequential => "sequential",
        }
    }

    /// A one-line description for the report.
    pub const fn describe(self) -> &'static str {
        match self {
            Variant::Full => "integrated diagnoser as configured (its threshold scheme)",
            Variant::Paper => "integrated diagnoser, adaptive thresholds (seed paper)",
            Variant::Fixed => "integrated diagnoser, fixed thresholds",
            Variant::HighR1R4 => "high level alone, r1-r4 only (prior art [30,31])",
            Variant::LowOnly => "low level alone, no high-level confirmation",
            Variant::Calibrated => "integrated diagnoser, thresholds fitted to fault-free data",
            Variant::Sequential => {
                "integrated diagnoser, fitted thresholds and a sequential test (CUSUM) beside them"
            }
        }
    }

    /// The threshold scheme this variant forces over the run's own (`None`: the run's).
    pub const fn scheme(self) -> Option<Scheme> {
        match self {
            Variant::Full | Variant::LowOnly => None,
            Variant::Paper | Variant::Fixed | Variant::HighR1R4 => Some(Scheme::Paper),
            Variant::Calibrated => Some(Scheme::Calibrated),
            Variant::Sequential => Some(Scheme::Sequential),
        }
    }

    /// The diagnoser settings of this variant for the run `cfg` (`None`: derived, not run, or
    /// its scheme does not apply).
    pub fn config(self, cfg: &SimulateConfig) -> Option<DiagnoserConfig> {
        let mut c = match self.scheme() {
            None => cfg.diagnosis,
            Some(s) => cfg.diagnosis_with(s).ok()?,
        };
        match self {
            Variant::Full | Variant::Paper | Variant::Calibrated | Variant::Sequential => {}
            Variant::Fixed => {
                c.high.fixed_thresholds = true;
                c.low.fixed_threshold = true;
            }
            Variant::HighR1R4 => {
                for t in c.high.thresholds.iter_mut().skip(4) {
                    t.c0 = f64::INFINITY;
                    t.fixed = f64::INFINITY;
                }
                c.low.fixed_threshold = true;
                c.low.fixed = f64::INFINITY;
                c.low.position_v0 = f64::INFINITY;
            }
            Variant::LowOnly => return None,
        }
        Some(c)
    }
}

/// The low-level-alone events of a full diagnosis: its motor-sensor events, without the
/// re-raised copy that Table 6's escalation makes (same target, beginning when the tolerable
/// one cleared), i.e. the events as the low level raised them.
pub fn low_level_events(full: &[Event]) -> Vec<Event> {
    let sensor = |e: &Event| {
        e.fault
            .parse::<FaultTarget>()
            .is_ok_and(FaultTarget::is_motor_sensor)
    };
    let mut out: Vec<Event> = Vec::new();
    for e in full.iter().filter(|e| sensor(e)) {
        let continued = out.iter_mut().rev().find(|o| {
            o.fault == e.fault && o.cleared_at == Some(e.detected_at) && o.tolerable && !e.tolerable
        });
        match continued {
            Some(o) => o.cleared_at = e.cleared_at,
            None => out.push(Event {
                tolerable: true,
                ..e.clone()
            }),
        }
    }
    out
}

/// The result of one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// What was sampled.
    pub plan: RunPlan,
    /// Events per variant name (`diagnosis.json` events).
    pub events: BTreeMap<String, Vec<Event>>,
    /// Why the run could not be simulated (it is then left out of the metrics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// A campaign ready to run: the spec, its fault-free set and the nominal diagnoser model.
pub struct Campaign {
    /// The validated file.
    pub spec: CampaignSpec,
    /// The campaign file's text (copied into the output).
    pub text: String,
    /// Fault-free flag per run index.
    pub fault_free: Vec<bool>,
    /// The diagnoser's model of the un-deviated presets.
    pub nominal: VehicleModelParams,
}

impl Campaign {
    /// Validates `text` (the file `origin`).
    pub fn new(text: &str, origin: &str) -> Result<Self> {
        let mut spec = CampaignSpec::parse(text, origin)?;
        let probe = plan(&spec, 0, true);
        let base = RunPlan {
            vehicle: Vec::new(),
            ..probe
        };
        let cfg = SimulateConfig::from_text(&base.scenario_toml(&spec, None), origin)?;
        spec.driver.steer_model = crate::spec::SteerModel::of(&cfg.model);
        Ok(Campaign {
            fault_free: fault_free_flags(&spec),
            nominal: cfg.model,
            spec,
            text: text.to_string(),
        })
    }

    /// The plan of run `index`.
    pub fn plan(&self, index: u64) -> RunPlan {
        let free = self
            .fault_free
            .get(index as usize)
            .copied()
            .unwrap_or(false);
        plan(&self.spec, index, free)
    }

    /// The scenario text of run `index`.
    pub fn scenario(&self, index: u64) -> String {
        self.plan(index)
            .scenario_toml(&self.spec, Some(&self.nominal))
    }
}

/// A slice `K/N` of a campaign: the runs with `index % N == K - 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1-based slice number.
    pub k: u64,
    /// Number of slices.
    pub n: u64,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("a shard is K/N with 1 <= K <= N, got {s:?}");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

impl Shard {
    /// The run indices of this slice out of `runs`.
    pub fn indices(self, runs: u64) -> impl Iterator<Item = u64> {
        (self.k - 1..runs).step_by(self.n as usize)
    }
}

/// How to run.
#[derive(Clone, Copy, Debug)]
pub struct ExecOptions {
    /// Worker threads (`None`: all cores).
    pub jobs: Option<usize>,
    /// One slice only.
    pub shard: Option<Shard>,
    /// Run every variant of [`Variant::ALL`], not only the full diagnoser.
    pub baseline: bool,
}

/// Hears how far [`execute`] is (the binary's progress bar); `()` hears nothing.
pub trait Progress: Sync {
    /// `runs` runs are about to start.
    fn start(&self, runs: u64) {
        let _ = runs;
    }
    /// One run finished (called from the worker threads, in any order).
    fn run_done(&self) {}
    /// Every run finished.
    fn finish(&self) {}
}

impl Progress for () {}

struct Multi {
    runs: Vec<DiagnosisRun>,
    error: Option<wheeldiag_session::Error>,
}

impl Multi {
    fn keep(&mut self, r: wheeldiag_session::Result<()>) -> ControlFlow<()> {
        wheeldiag_session::collect::keep_error(&mut self.error, r)
    }
}

impl Observer for Multi {
    fn vehicle(&mut self, sample: &VehicleSample, _: &VehicleTrace) -> ControlFlow<()> {
        let r = self
            .runs
            .iter_mut()
            .try_for_each(|d| d.vehicle_sample(sample));
        self.keep(r)
    }

    fn motor(&mut self, motor: MotorId, sample: &MotorSample, _: &MotorTrace) -> ControlFlow<()> {
        let r = self
            .runs
            .iter_mut()
            .try_for_each(|d| d.motor_sample(motor, sample));
        self.keep(r)
    }
}

/// Simulates scenario text once and diagnoses it with each variant; the events per variant.
pub fn diagnose_variants(
    text: &str,
    origin: &str,
    variants: &[Variant],
) -> Result<BTreeMap<String, Vec<Event>>> {
    let cfg = SimulateConfig::from_text(text, origin)?;
    if cfg.scenario.kind != ScenarioKind::Vehicle {
        return Err(Error::NotVehicle {
            origin: origin.to_string(),
        });
    }
    let s = &cfg.scenario;
    let trace = TraceSpec {
        dir: None,
        vehicle_samples: (s.duration * s.rates.vehicle).ceil() as u64 + 1,
        motor_samples: (s.duration * s.rates.motor_control).ceil() as u64 + 1,
        motor_stride: u64::from(s.rates.motor_steps_per_vehicle_sample()),
        traces: false,
    };
    let mut run_variants: Vec<(Variant, DiagnoserConfig)> = variants
        .iter()
        .filter_map(|v| Some((*v, v.config(&cfg)?)))
        .collect();
    if variants.contains(&Variant::LowOnly)
        && !run_variants.iter().any(|(v, _)| *v == Variant::Full)
    {
        run_variants.insert(0, (Variant::Full, cfg.diagnosis));
    }
    // Variants of the same settings (`full` is one of the schemes' variants) are diagnosed once.
    let mut configs: Vec<DiagnoserConfig> = Vec::new();
    let slot: Vec<usize> = run_variants
        .iter()
        .map(|(_, c)| {
            configs.iter().position(|d| d == c).unwrap_or_else(|| {
                configs.push(*c);
                configs.len() - 1
            })
        })
        .collect();
    let mut multi = Multi {
        runs: configs
            .iter()
            .map(|c| {
                let c = SimulateConfig {
                    diagnosis: *c,
                    ..cfg.clone()
                };
                c.diagnosis_run(&trace)
            })
            .collect::<Result<_, wheeldiag_session::Error>>()?,
        error: None,
    };
    wheeldiag_sim::run::run(&cfg.scenario, &cfg.setup, &mut multi)?;
    if let Some(e) = multi.error.take() {
        return Err(e.into());
    }
    let mut events = Vec::with_capacity(configs.len());
    for d in multi.runs.iter_mut() {
        let file =
            wheeldiag_session::diagnosis::DiagnosisFile::new(&s.name, s.duration, d.finish()?);
        events.push(file.events);
    }
    let mut out = BTreeMap::new();
    for ((v, _), i) in run_variants.iter().zip(slot) {
        out.insert(
            v.as_str().to_string(),
            events.get(i).cloned().unwrap_or_default(),
        );
    }
    if variants.contains(&Variant::LowOnly) {
        let low = out
            .get(Variant::Full.as_str())
            .map(|e| low_level_events(e))
            .unwrap_or_default();
        out.insert(Variant::LowOnly.as_str().to_string(), low);
        if !variants.contains(&Variant::Full) {
            out.remove(Variant::Full.as_str());
        }
    }
    Ok(out)
}

/// Runs one run of the campaign.
pub fn run_one(c: &Campaign, index: u64, variants: &[Variant]) -> RunRecord {
    let plan = c.plan(index);
    let text = plan.scenario_toml(&c.spec, Some(&c.nominal));
    match diagnose_variants(&text, &plan.name, variants) {
        Ok(events) => RunRecord {
            plan,
            events,
            error: None,
        },
        Err(e) => RunRecord {
            plan,
            events: BTreeMap::new(),
            error: Some(Chain(&e).to_string()),
        },
    }
}

/// Runs the campaign's runs (or one shard's) in parallel, telling `progress`; records sorted by
/// index.
pub fn execute(
    c: &Campaign,
    opts: &ExecOptions,
    progress: &dyn Progress,
) -> Result<Vec<RunRecord>> {
    let indices: Vec<u64> = match opts.shard {
        Some(s) => s.indices(c.spec.runs).collect(),
        None => (0..c.spec.runs).collect(),
    };
    let variants: &[Variant] = if opts.baseline {
        &Variant::ALL
    } else {
        &[Variant::Full]
    };
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(j) = opts.jobs {
        pool = pool.num_threads(j.max(1));
    }
    let pool = pool.build().map_err(Error::ThreadPool)?;
    progress.start(indices.len() as u64);
    let mut records: Vec<RunRecord> = pool.install(|| {
        indices
            .par_iter()
            .map(|&i| {
                let r = run_one(c, i, variants);
                progress.run_done();
                r
            })
            .collect()
    });
    progress.finish();
    records.sort_by_key(|r| r.plan.index);
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(fault: &str, tolerable: bool, at: f64, cleared: Option<f64>) -> Event {
        Event {
            fault: fault.into(),
            tolerable,
            detected_at: at,
            cleared_at: cleared,
            residuals: vec![],
            candidates: None,
            dem: None,
            plausibility: None,
        }
    }

    #[test]
    fn low_only_keeps_motor_sensor_events_and_undoes_escalation() {
        let full = [
            ev("motor.fl.current_a", true, 2.0, Some(2.3)),
            ev("motor.fl.current_a", false, 2.3, Some(3.0)),
            ev("motor.rr.torque", false, 4.0, None),
            ev("sensor.ax", false, 5.0, None),
            ev("motor.fr.position", false, 6.0, None),
        ];
        let low = low_level_events(&full);
        assert_eq!(low.len(), 2);
        assert_eq!((low[0].detected_at, low[0].cleared_at), (2.0, Some(3.0)));
        assert_eq!(low[1].fault, "motor.fr.position");
        assert!(low.iter().all(|e| e.tolerable));
    }

    #[test]
    fn shards_partition_the_runs() {
        let s: Shard = "2/3".parse().unwrap();
        assert_eq!(s.indices(8).collect::<Vec<_>>(), vec![1, 4, 7]);
        let all: Vec<u64> = (1..=3).flat_map(|k| Shard { k, n: 3 }.indices(8)).collect();
        let mut sorted = all.clone();
        sorted.sort();
        assert_eq!(sorted, (0..8).collect::<Vec<_>>());
        assert!("0/3".parse::<Shard>().is_err());
        assert!("4/3".parse::<Shard>().is_err());
    }

    /// A vehicle scenario with a `[diagnosis]` table of `extra` (TOML lines).
    fn scenario(extra: &str) -> SimulateConfig {
        let text = format!(
            "name = \"v\"\nduration = 1.0\n[vehicle]\npreset = \"e-class-sedan\"\n\
             [motor]\npreset = \"ac6-100kw-ipmsm\"\n[driver]\nthrottle = 0.2\n\
             [diagnosis]\n\"debounce.heal_time\" = 0.07\n{extra}\n"
        );
        SimulateConfig::from_text(&text, "v.toml").unwrap()
    }

    #[test]
    fn variants_change_only_what_they_say() {
        let cfg = scenario("thresholds = \"paper\"");
        let base = cfg.diagnosis;
        assert_eq!(base.high.debounce.heal_time, 0.07);
        assert_eq!(Variant::Full.config(&cfg), Some(base));
        assert_eq!(Variant::Paper.config(&cfg), Some(base));
        let f = Variant::Fixed.config(&cfg).unwrap();
        assert!(f.high.fixed_thresholds && f.low.fixed_threshold);
        let h = Variant::HighR1R4.config(&cfg).unwrap();
        assert!(h.low.fixed.is_infinite() && h.low.position_v0.is_infinite());
        assert_eq!(h.high.thresholds[..4], base.high.thresholds[..4]);
        assert!(
            h.high.thresholds[4..]
                .iter()
                .all(|t| t.c0.is_infinite() && t.fixed.is_infinite())
        );
        assert_eq!(Variant::LowOnly.config(&cfg), None);
        let c = Variant::Calibrated.config(&cfg).unwrap();
        assert_ne!(c.high.thresholds, base.high.thresholds);
        assert_eq!(
            (c.high.residual, c.high.fixed_thresholds),
            (base.high.residual, false)
        );
        // The scenario's other keys hold in every scheme.
        assert_eq!(c.high.debounce.heal_time, 0.07);
        let s = Variant::Sequential.config(&cfg).unwrap();
        assert!(s.high.sequential.any() && !c.high.sequential.any());
        assert_eq!(s.high.thresholds, c.high.thresholds);
    }

    #[test]
    fn full_is_the_scenarios_own_scheme_and_the_paper_variant_is_always_the_papers() {
        let default = scenario("");
        assert_eq!(default.scheme, Scheme::DEFAULT);
        let paper = scenario("thresholds = \"paper\"");
        assert_eq!(
            Variant::Paper.config(&default),
            Variant::Full.config(&paper)
        );
        for s in Scheme::ALL {
            let cfg = scenario(&format!("thresholds = \"{}\"", s.name()));
            assert_eq!(cfg.scheme, s);
            assert_eq!(Some(cfg.diagnosis), Variant::Full.config(&cfg));
            assert_eq!(cfg.diagnosis_with(s).unwrap(), cfg.diagnosis);
        }
    }
}
