//! Campaign metrics (`metrics.json`), scored by the rules of spec/diagnosis-output.md through
//! [`wheeldiag_session::score`]. Definitions:
//!
//! - `faults`: injected faults of the runs that ran; `detection_rate` = detected / faults;
//!   `isolation_accuracy` = isolated / detected (of the faults caught, the share named
//!   exactly); `isolation_rate` = isolated / faults;
//! - `false_alarms`: events of any run that answer no fault and lie outside every
//!   `[start, end + 1 s]` window; `fault_free_hours`: the time in which a false alarm can
//!   happen (all of each fault-free run, and of each faulty run outside those windows), h;
//!   `false_alarms_per_hour` = false_alarms / fault_free_hours;
//! - `delay_ms`: detection delays (earliest answering event − start) of the detected faults,
//!   nearest-rank percentiles (Hyndman & Fan 1996, definition 1), ms;
//! - `confusion`: injected target → what the earliest answering event names (a target,
//!   `unknown`, or `missed`) → count;
//! - `fdti`: per FTTI group (`[ftti]` of the campaign file, [`crate::spec::FTTI_GROUPS`]) the
//!   fault-detection times (the detection delays of the full diagnoser) against the group's
//!   FTTI: their statistics, and how many faults were detected within `FTTI - reaction`
//!   (`within_budget`; its share of all the group's faults, a miss counting as late).
//!
//! Every sum runs over the records in index order, so the file is the same byte for byte
//! however the runs were scheduled or sharded.

use crate::exec::{RunRecord, Variant};
use crate::spec::{FTTI_GROUPS, Ftti, family, ftti_group};
use serde::Serialize;
use std::collections::BTreeMap;
use wheeldiag_session::score::{InjectedFault, RunScore, score};

/// The schema id of `metrics.json`.
pub const SCHEMA: &str = "wheeldiag.campaign-metrics.v1";

/// Delay statistics, ms.
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
pub struct Delays {
    /// Number of delays.
    pub count: usize,
    /// Median.
    pub p50: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
    /// Mean.
    pub mean: Option<f64>,
}

/// The nearest-rank `p`-quantile (0 < p <= 1) of sorted `v`.
pub fn nearest_rank(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted.get(rank - 1).copied()
}

impl Delays {
    /// Statistics of `delays_s` (s), reported in ms.
    pub fn of(delays_s: &[f64]) -> Self {
        let mut v: Vec<f64> = delays_s.iter().map(|d| d * 1e3).collect();
        v.sort_by(f64::total_cmp);
        Delays {
            count: v.len(),
            p50: nearest_rank(&v, 0.5),
            p90: nearest_rank(&v, 0.9),
            p99: nearest_rank(&v, 0.99),
            max: v.last().copied(),
            mean: (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64),
        }
    }
}

/// Counts and rates of one group of faults (all, one target, one kind).
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
pub struct Rates {
    /// Injected faults.
    pub faults: usize,
    /// Detected.
    pub detected: usize,
    /// Isolated.
    pub isolated: usize,
    /// detected / faults.
    pub detection_rate: Option<f64>,
    /// isolated / detected.
    pub isolation_accuracy: Option<f64>,
    /// isolated / faults.
    pub isolation_rate: Option<f64>,
    /// Detection delays.
    pub delay_ms: Delays,
}

fn ratio(a: usize, b: usize) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

#[derive(Default)]
struct Tally {
    faults: usize,
    detected: usize,
    isolated: usize,
    delays: Vec<f64>,
}

impl Tally {
    fn rates(&self) -> Rates {
        Rates {
            faults: self.faults,
            detected: self.detected,
            isolated: self.isolated,
            detection_rate: ratio(self.detected, self.faults),
            isolation_accuracy: ratio(self.isolated, self.detected),
            isolation_rate: ratio(self.isolated, self.faults),
            delay_ms: Delays::of(&self.delays),
        }
    }
}

/// One target's metrics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TargetMetrics {
    /// Counts and rates.
    #[serde(flatten)]
    pub rates: Rates,
    /// Diagnosed target (or `unknown`, `missed`) → count.
    pub confusion: BTreeMap<String, u64>,
}

/// Detection against magnitude: one bin.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MagnitudeBin {
    /// Bin edges, in the signal's unit (gain: |g − 1|).
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Faults in the bin.
    pub faults: usize,
    /// Detected ones.
    pub detected: usize,
}

/// The metrics of one diagnoser variant.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VariantMetrics {
    /// Counts and rates over all faults.
    #[serde(flatten)]
    pub rates: Rates,
    /// False alarms (all runs).
    pub false_alarms: usize,
    /// False alarms in fault-free runs.
    pub false_alarms_fault_free_runs: usize,
    /// Fault-free runs with at least one event.
    pub fault_free_runs_alarmed: usize,
    /// Time in which a false alarm can occur, h.
    pub fault_free_hours: f64,
    /// false_alarms / fault_free_hours.
    pub false_alarms_per_hour: Option<f64>,
    /// Injected target → diagnosed → count.
    pub confusion: BTreeMap<String, BTreeMap<String, u64>>,
    /// Per injected target.
    pub per_target: BTreeMap<String, TargetMetrics>,
    /// Per fault kind.
    pub per_kind: BTreeMap<String, Rates>,
    /// Detection rate against magnitude: target family → kind → bins.
    pub detection_vs_magnitude: BTreeMap<String, BTreeMap<String, Vec<MagnitudeBin>>>,
}

/// Fault-detection times of one FTTI group against its FTTI.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FdtiGroup {
    /// The `[ftti]` key (`torque`, `current`, `position`, `wheel_speed`, `vehicle`).
    pub group: &'static str,
    /// The targets it covers.
    pub targets: &'static str,
    /// Its FTTI, ms.
    pub ftti_ms: f64,
    /// FTTI minus the reaction time: the detection-time budget, ms.
    pub budget_ms: f64,
    /// Injected faults of the group.
    pub faults: usize,
    /// Detected ones (their detection times are `fdti_ms`).
    pub detected: usize,
    /// The fault-detection times (detection delays), ms.
    pub fdti_ms: Delays,
    /// Faults detected within the budget.
    pub within_budget: usize,
    /// within_budget / faults.
    pub within_budget_share: Option<f64>,
    /// Faults detected within the FTTI itself.
    pub within_ftti: usize,
}

/// Fault-detection times against the FTTIs (`metrics.json` `fdti`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fdti {
    /// The reaction time stated, ms.
    pub reaction_ms: f64,
    /// The groups with at least one injected fault, in [`FTTI_GROUPS`] order.
    pub groups: Vec<FdtiGroup>,
}

/// Tolerance of the budget comparison, s (delays are differences of sample times).
const FDTI_TOLERANCE: f64 = 1e-9;

/// The FDTI statistics of `variant` over `records` (sorted by index).
pub fn fdti(records: &[RunRecord], variant: &str, ftti: &Ftti) -> Fdti {
    // Per group: faults, and the delays of the detected ones (s).
    let mut tally: Vec<(usize, Vec<f64>)> = vec![(0, Vec::new()); FTTI_GROUPS.len()];
    for r in records.iter().filter(|r| r.error.is_none()) {
        let faults = injected(r);
        let events = r.events.get(variant).map(Vec::as_slice).unwrap_or(&[]);
        let s = score(&faults, events, r.plan.duration);
        for (fs, pf) in s.faults.iter().zip(&r.plan.faults) {
            let g = ftti_group(&pf.target);
            let Some(t) = FTTI_GROUPS
                .iter()
                .position(|(n, _)| *n == g)
                .and_then(|i| tally.get_mut(i))
            else {
                continue;
            };
            t.0 += 1;
            t.1.extend(fs.delay);
        }
    }
    let groups = FTTI_GROUPS
        .iter()
        .zip(tally)
        .filter(|(_, (n, _))| *n > 0)
        .map(|(&(group, targets), (faults, delays))| {
            let f = ftti.of(group);
            // In ms first, so that 200 ms - 50 ms is 150 ms exactly.
            let budget_ms = f * 1e3 - ftti.reaction * 1e3;
            let budget = budget_ms / 1e3;
            let within = |limit: f64| {
                delays
                    .iter()
                    .filter(|d| **d <= limit + FDTI_TOLERANCE)
                    .count()
            };
            let within_budget = within(budget);
            FdtiGroup {
                group,
                targets,
                ftti_ms: f * 1e3,
                budget_ms,
                faults,
                detected: delays.len(),
                fdti_ms: Delays::of(&delays),
                within_budget,
                within_budget_share: ratio(within_budget, faults),
                within_ftti: within(f),
            }
        })
        .collect();
    Fdti {
        reaction_ms: ftti.reaction * 1e3,
        groups,
    }
}

/// A run worth a look, with how to re-run it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorstRun {
    /// Run index.
    pub index: u64,
    /// Scenario name (`worst/NAME.toml` in the output).
    pub name: String,
    /// What went wrong.
    pub reason: String,
    /// Injected (target kind magnitude), or `fault-free`.
    pub injected: String,
    /// What the diagnosis said first (or the false alarms).
    pub diagnosed: String,
    /// Badness, for ordering (larger is worse).
    pub badness: f64,
}

/// `metrics.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Always [`SCHEMA`].
    pub schema: &'static str,
    /// Campaign name.
    pub campaign: String,
    /// Campaign seed.
    pub seed: u64,
    /// Runs scored.
    pub runs: usize,
    /// Runs that could not be simulated (left out).
    pub failed_runs: usize,
    /// Fault-free runs scored.
    pub fault_free_runs: usize,
    /// The full diagnoser.
    #[serde(flatten)]
    pub full: VariantMetrics,
    /// Every variant run (`--baseline`), by name; the full one repeated as `full`.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub variants: BTreeMap<String, VariantMetrics>,
    /// The worst runs of the full diagnoser, worst first.
    pub worst: Vec<WorstRun>,
    /// Fault-detection times of the full diagnoser against the FTTIs.
    pub fdti: Fdti,
}

/// How many worst runs are listed.
pub const WORST: usize = 20;
/// Magnitude bins per (family, kind).
pub const BINS: usize = 5;

fn injected(r: &RunRecord) -> Vec<InjectedFault> {
    r.plan
        .faults
        .iter()
        .map(|f| InjectedFault {
            target: f.target.clone(),
            start: f.start,
            end: f.end,
        })
        .collect()
}

/// Length of the union of `[start, min(end + 1, duration)]` windows, s.
fn excused_time(faults: &[InjectedFault], duration: f64) -> f64 {
    let mut w: Vec<(f64, f64)> = faults
        .iter()
        .map(|f| {
            (
                f.start,
                (f.end.unwrap_or(duration) + wheeldiag_session::score::FALSE_ALARM_MARGIN)
                    .min(duration),
            )
        })
        .collect();
    w.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut total, mut cur): (f64, Option<(f64, f64)>) = (0.0, None);
    for (a, b) in w {
        cur = match cur {
            Some((c0, c1)) if a <= c1 => Some((c0, c1.max(b))),
            Some((c0, c1)) => {
                total += c1 - c0;
                Some((a, b))
            }
            None => Some((a, b)),
        };
    }
    total + cur.map_or(0.0, |(a, b)| (b - a).max(0.0))
}

/// Scores the records (sorted by index) for one variant.
pub fn variant_metrics(records: &[RunRecord], variant: &str) -> VariantMetrics {
    let mut all = Tally::default();
    let mut targets: BTreeMap<String, (Tally, BTreeMap<String, u64>)> = BTreeMap::new();
    let mut kinds: BTreeMap<String, Tally> = BTreeMap::new();
    let mut confusion: BTreeMap<String, BTreeMap<String, u64>> = BTreeMap::new();
    let mut mags: BTreeMap<(String, String), Vec<(f64, bool)>> = BTreeMap::new();
    let (mut fa, mut fa_free, mut alarmed, mut free_s) = (0, 0, 0, 0.0);
    for r in records.iter().filter(|r| r.error.is_none()) {
        let faults = injected(r);
        let events = r.events.get(variant).map(Vec::as_slice).unwrap_or(&[]);
        let s: RunScore = score(&faults, events, r.plan.duration);
        fa += s.false_alarms.len();
        free_s += r.plan.duration - excused_time(&faults, r.plan.duration);
        if faults.is_empty() {
            fa_free += s.false_alarms.len();
            alarmed += usize::from(!events.is_empty());
        }
        for (fs, pf) in s.faults.iter().zip(&r.plan.faults) {
            let diagnosed = fs.diagnosed.clone().unwrap_or_else(|| "missed".into());
            let (t, row) = targets.entry(pf.target.clone()).or_default();
            for tally in [&mut all, t, kinds.entry(pf.kind.clone()).or_default()] {
                tally.faults += 1;
                tally.detected += usize::from(fs.detected());
                tally.isolated += usize::from(fs.isolated());
                tally.delays.extend(fs.delay);
            }
            *row.entry(diagnosed.clone()).or_default() += 1;
            *confusion
                .entry(pf.target.clone())
                .or_default()
                .entry(diagnosed)
                .or_default() += 1;
            if pf.magnitude > 0.0 {
                mags.entry((family(&pf.target), pf.kind.clone()))
                    .or_default()
                    .push((pf.magnitude, fs.detected()));
            }
        }
    }
    let hours = free_s / 3600.0;
    let mut detection_vs_magnitude: BTreeMap<String, BTreeMap<String, Vec<MagnitudeBin>>> =
        BTreeMap::new();
    for ((fam, kind), v) in mags {
        detection_vs_magnitude
            .entry(fam)
            .or_default()
            .insert(kind, bins(&v));
    }
    VariantMetrics {
        rates: all.rates(),
        false_alarms: fa,
        false_alarms_fault_free_runs: fa_free,
        fault_free_runs_alarmed: alarmed,
        fault_free_hours: hours,
        false_alarms_per_hour: (hours > 0.0).then(|| fa as f64 / hours),
        confusion,
        per_target: targets
            .into_iter()
            .map(|(k, (t, c))| {
                (
                    k,
                    TargetMetrics {
                        rates: t.rates(),
                        confusion: c,
                    },
                )
            })
            .collect(),
        per_kind: kinds.into_iter().map(|(k, t)| (k, t.rates())).collect(),
        detection_vs_magnitude,
    }
}

fn bins(v: &[(f64, bool)]) -> Vec<MagnitudeBin> {
    let lo = v.iter().map(|x| x.0).fold(f64::INFINITY, f64::min);
    let hi = v.iter().map(|x| x.0).fold(f64::NEG_INFINITY, f64::max);
    let n = if hi > lo { BINS } else { 1 };
    let w = (hi - lo) / n as f64;
    let mut out: Vec<MagnitudeBin> = (0..n)
        .map(|i| MagnitudeBin {
            lo: lo + w * i as f64,
            hi: if i + 1 == n {
                hi
            } else {
                lo + w * (i + 1) as f64
            },
            faults: 0,
            detected: 0,
        })
        .collect();
    for &(m, d) in v {
        let i = if w > 0.0 {
            (((m - lo) / w) as usize).min(n - 1)
        } else {
            0
        };
        if let Some(b) = out.get_mut(i) {
            b.faults += 1;
            b.detected += usize::from(d);
        }
    }
    out
}

fn describe(r: &RunRecord) -> String {
    match r.plan.faults.as_slice() {
        [] => "fault-free".into(),
        fs => fs
            .iter()
            .map(|f| {
                format!(
                    "{} {} {:.4} at {:.2} s",
                    f.target, f.kind, f.magnitude, f.start
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
    }
}

/// The worst runs of `variant`: missed faults (largest magnitude first, relative to the
/// campaign's range being unknown here, so by verdict), wrong isolations, false alarms,
/// slow detections.
pub fn worst_runs(records: &[RunRecord], variant: &str, n: usize) -> Vec<WorstRun> {
    let mut out: Vec<WorstRun> = Vec::new();
    for r in records.iter() {
        let inj = describe(r);
        if let Some(e) = &r.error {
            out.push(WorstRun {
                index: r.plan.index,
                name: r.plan.name.clone(),
                reason: format!("failed: {e}"),
                injected: inj,
                diagnosed: String::new(),
                badness: 4.0,
            });
            continue;
        }
        let faults = injected(r);
        let events = r.events.get(variant).map(Vec::as_slice).unwrap_or(&[]);
        let s = score(&faults, events, r.plan.duration);
        let alarms: Vec<String> = s
            .false_alarms
            .iter()
            .filter_map(|&i| events.get(i))
            .map(|e| format!("{} at {:.3} s", e.fault, e.detected_at))
            .collect();
        let mut push = |reason: String, diagnosed: String, badness: f64| {
            out.push(WorstRun {
                index: r.plan.index,
                name: r.plan.name.clone(),
                reason,
                injected: inj.clone(),
                diagnosed,
                badness,
            });
        };
        if let Some(f) = s.faults.iter().find(|f| !f.detected()) {
            let _ = f;
            push("missed".into(), alarms.join(", "), 3.0);
        } else if !alarms.is_empty() {
            push(
                format!("{} false alarm(s)", alarms.len()),
                alarms.join(", "),
                2.0 + alarms.len().min(9) as f64 / 10.0,
            );
        } else if let Some(f) = s.faults.iter().find(|f| f.detected() && !f.isolated()) {
            push(
                "wrong isolation".into(),
                f.diagnosed.clone().unwrap_or_default(),
                1.5,
            );
        } else if let Some(d) = s.faults.iter().filter_map(|f| f.delay).reduce(f64::max) {
            push(
                format!("slow: {:.0} ms", d * 1e3),
                String::new(),
                1.0 - 1.0 / (1.0 + d),
            );
        }
    }
    out.sort_by(|a, b| b.badness.total_cmp(&a.badness).then(a.index.cmp(&b.index)));
    out.truncate(n);
    out
}

/// The metrics of `records` (sorted by index), for every variant present, the detection
/// times judged against the default FTTIs ([`Ftti::default`]).
pub fn metrics(name: &str, seed: u64, records: &[RunRecord]) -> Metrics {
    metrics_with(name, seed, records, &Ftti::default())
}

/// [`metrics`] with the campaign's `[ftti]`.
pub fn metrics_with(name: &str, seed: u64, records: &[RunRecord], ftti: &Ftti) -> Metrics {
    let ok: Vec<&RunRecord> = records.iter().filter(|r| r.error.is_none()).collect();
    let full = Variant::Full.as_str();
    let mut names: Vec<String> = Vec::new();
    for r in &ok {
        for k in r.events.keys() {
            if !names.contains(k) {
                names.push(k.clone());
            }
        }
    }
    let order = |n: &String| Variant::ALL.iter().position(|v| v.as_str() == n);
    names.sort_by_key(order);
    let variants: BTreeMap<String, VariantMetrics> = if names.len() > 1 {
        names
            .iter()
            .map(|n| (n.clone(), variant_metrics(records, n)))
            .collect()
    } else {
        BTreeMap::new()
    };
    Metrics {
        schema: SCHEMA,
        campaign: name.to_string(),
        seed,
        runs: ok.len(),
        failed_runs: records.len() - ok.len(),
        fault_free_runs: ok.iter().filter(|r| r.plan.faults.is_empty()).count(),
        full: variants
            .get(full)
            .cloned()
            .unwrap_or_else(|| variant_metrics(records, full)),
        variants,
        worst: worst_runs(records, full, WORST),
        fdti: fdti(records, full, ftti),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::{PlannedFault, RunPlan};
    use wheeldiag_session::diagnosis::Event;

    fn ev(fault: &str, at: f64) -> Event {
        Event {
            fault: fault.into(),
            tolerable: false,
            detected_at: at,
            cleared_at: None,
            residuals: vec![],
            candidates: None,
            dem: None,
            plausibility: None,
        }
    }

    fn rec(index: u64, fault: Option<(&str, f64, f64)>, events: Vec<Event>) -> RunRecord {
        RunRecord {
            plan: RunPlan {
                index,
                name: format!("t-{index:06}"),
                duration: 10.0,
                noise_seed: 0,
                vx: 10.0,
                mu: 1.0,
                longitudinal: "throttle".into(),
                manoeuvre: "straight".into(),
                driver_toml: String::new(),
                vehicle: vec![],
                faults: fault
                    .map(|(t, s, e)| PlannedFault {
                        target: t.into(),
                        kind: "offset".into(),
                        value: 1.0,
                        magnitude: 1.0,
                        start: s,
                        end: Some(e),
                    })
                    .into_iter()
                    .collect(),
            },
            events: BTreeMap::from([("full".to_string(), events)]),
            error: None,
        }
    }

    /// The four hand-made cases of the issue: a miss, a wrong isolation, a false alarm, a
    /// late detection (inside and beyond the 0.5 s answer margin), plus a clean hit.
    #[test]
    fn scoring_rules_on_hand_made_runs() {
        let records = vec![
            // 0: a miss.
            rec(0, Some(("sensor.ax", 2.0, 3.0)), vec![]),
            // 1: a wrong isolation, 100 ms after the start.
            rec(
                1,
                Some(("sensor.wheel_speed.fl", 4.0, 5.0)),
                vec![ev("motor.fl.torque", 4.1)],
            ),
            // 2: a fault-free run with one false alarm.
            rec(2, None, vec![ev("sensor.vx", 1.0)]),
            // 3: a late detection, 0.4 s after the end: still answers (delay 1.4 s).
            rec(3, Some(("sensor.ay", 3.0, 4.0)), vec![ev("sensor.ay", 4.4)]),
            // 4: too late (0.8 s after the end): a miss, but no false alarm (inside end + 1 s).
            rec(4, Some(("sensor.ay", 3.0, 4.0)), vec![ev("sensor.ay", 4.8)]),
            // 5: a clean hit, 40 ms.
            rec(
                5,
                Some(("motor.rr.torque", 5.0, 7.0)),
                vec![ev("motor.rr.torque", 5.04)],
            ),
        ];
        let m = metrics("t", 1, &records);
        let f = &m.full;
        assert_eq!((m.runs, m.fault_free_runs), (6, 1));
        assert_eq!(
            (f.rates.faults, f.rates.detected, f.rates.isolated),
            (5, 3, 2)
        );
        assert_eq!(f.rates.detection_rate, Some(0.6));
        assert_eq!(f.rates.isolation_accuracy, Some(2.0 / 3.0));
        assert_eq!(
            (
                f.false_alarms,
                f.false_alarms_fault_free_runs,
                f.fault_free_runs_alarmed
            ),
            (1, 1, 1)
        );
        // Excused time: 2 s per faulty run (1 s fault + 1 s margin), 3 s for run 5.
        let free_s = 6.0 * 10.0 - (2.0 + 2.0 + 2.0 + 2.0 + 3.0);
        assert!((f.fault_free_hours - free_s / 3600.0).abs() < 1e-12);
        assert!((f.false_alarms_per_hour.unwrap() - 3600.0 / free_s).abs() < 1e-9);
        // Delays 40, 100, 1400 ms: nearest-rank median 100, p90 = p99 = max = 1400.
        let d = &f.rates.delay_ms;
        assert_eq!(d.count, 3);
        assert!((d.p50.unwrap() - 100.0).abs() < 1e-9);
        assert!((d.p90.unwrap() - 1400.0).abs() < 1e-9 && d.max == d.p99);
        assert_eq!(f.confusion["sensor.ax"]["missed"], 1);
        assert_eq!(f.confusion["sensor.wheel_speed.fl"]["motor.fl.torque"], 1);
        assert_eq!(f.confusion["sensor.ay"]["sensor.ay"], 1);
        assert_eq!(f.confusion["sensor.ay"]["missed"], 1);
        let ay = &f.per_target["sensor.ay"];
        assert_eq!((ay.rates.faults, ay.rates.detected), (2, 1));
        assert_eq!(f.per_kind["offset"].faults, 5);
        // Worst first: the misses (0 and 4), then the false alarm, then the wrong isolation.
        let order: Vec<u64> = m.worst.iter().map(|w| w.index).collect();
        assert_eq!(order[..4], [0, 4, 2, 1]);
        assert!(m.variants.is_empty());
    }

    /// FDTI on hand-made outcomes: torque faults detected after 40, 100, 180, 300 ms and
    /// one missed, against the default 200 ms FTTI and 50 ms reaction (budget 150 ms); a
    /// vehicle-sensor fault against a campaign's own FTTI.
    #[test]
    fn fdti_statistics_against_the_ftti_on_hand_made_runs() {
        let torque = |i: u64, delay: Option<f64>| {
            rec(
                i,
                Some(("motor.fl.torque", 2.0, 4.0)),
                delay
                    .map(|d| ev("motor.fl.torque", 2.0 + d))
                    .into_iter()
                    .collect(),
            )
        };
        let mut records = vec![
            torque(0, Some(0.04)),
            torque(1, Some(0.1)),
            torque(2, Some(0.18)),
            torque(3, Some(0.3)),
            torque(4, None),
            // A wrong isolation still detects: its delay counts.
            rec(5, Some(("sensor.ax", 1.0, 3.0)), vec![ev("sensor.ay", 1.2)]),
            rec(6, None, vec![]),
        ];
        let m = metrics("t", 1, &records);
        assert_eq!(m.fdti.reaction_ms, 50.0);
        let groups: Vec<&str> = m.fdti.groups.iter().map(|g| g.group).collect();
        assert_eq!(groups, ["torque", "vehicle"]);
        let t = &m.fdti.groups[0];
        assert_eq!((t.ftti_ms, t.budget_ms), (200.0, 150.0));
        assert_eq!((t.faults, t.detected), (5, 4));
        assert_eq!((t.within_budget, t.within_ftti), (2, 3));
        assert_eq!(t.within_budget_share, Some(0.4));
        let d = &t.fdti_ms;
        assert_eq!(d.count, 4);
        assert!((d.p50.unwrap() - 100.0).abs() < 1e-6, "{d:?}");
        assert!(
            (d.p90.unwrap() - 300.0).abs() < 1e-6 && d.max == d.p90,
            "{d:?}"
        );
        // sensor.ax after 200 ms: late for the default 500 ms? No: within 450 ms.
        let v = &m.fdti.groups[1];
        assert_eq!((v.ftti_ms, v.faults, v.within_budget), (500.0, 1, 1));
        // The campaign's own FTTI: vehicle 0.22 s, reaction 0.05 s: 200 ms is late for the
        // budget (170 ms) but within the FTTI.
        let ftti = Ftti {
            groups: [0.2, 0.5, 0.5, 0.5, 0.22],
            reaction: 0.05,
        };
        let m = metrics_with("t", 1, &records, &ftti);
        let v = &m.fdti.groups[1];
        assert_eq!((v.within_budget, v.within_ftti), (0, 1));
        assert_eq!(v.within_budget_share, Some(0.0));
        // A failed run is left out; no faults, no groups.
        records.truncate(0);
        records.push(rec(0, None, vec![]));
        assert!(metrics("t", 1, &records).fdti.groups.is_empty());
    }

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(nearest_rank(&v, 0.5), Some(50.0));
        assert_eq!(nearest_rank(&v, 0.99), Some(99.0));
        assert_eq!(nearest_rank(&[7.0], 0.9), Some(7.0));
        assert_eq!(nearest_rank(&[], 0.5), None);
    }

    #[test]
    fn overlapping_windows_are_counted_once() {
        let f = |s, e| InjectedFault {
            target: "sensor.ax".into(),
            start: s,
            end: Some(e),
        };
        assert!((excused_time(&[f(1.0, 2.0), f(2.5, 3.0)], 10.0) - 3.0).abs() < 1e-12);
        assert!((excused_time(&[f(8.0, 9.5)], 10.0) - 2.0).abs() < 1e-12);
    }
}
