//! The event memory of a session: the DTC status of `wheeldiag_core::dem` per operation
//! cycle, as `diagnosis.json` carries it (an extension of spec/diagnosis-output.md:
//! docs/extensions/diagnosis-output.md).
//!
//! The session logs, while it runs, when each monitor's test is *passing* (its debouncer
//! passed with valid inputs: `HighLevelDiagnoser::passing`, `LowLevelDiagnoser::passing`), as
//! intervals per DTC ([`PassLog`]); failures are the events themselves. At the end
//! [`event_memory`] replays both through the core's [`Dem`], cycle by cycle:
//!
//! - a *failed* result at the start of each event (or at the cycle's start for an event in
//!   progress when the cycle begins), a *passed* one when it clears;
//! - a *passed* result once a passing interval has lasted the monitor's heal window
//!   (`debounce.heal_time`, `lowlevel.debounce.heal_time`) inside the cycle: the test has
//!   completed. A monitor that never passed that long and never failed in a cycle keeps
//!   testNotCompletedThisOperationCycle (bit 6).
//!
//! Logging intervals rather than feeding a live DEM keeps a replay (whose low levels run on
//! their logs' threads) and a live run alike: both log the same intervals.

use crate::diagnosis::{DemSettings, DtcStatus, EventDem, EventMemory, OperationCycle};
use wheeldiag_core::dem::{
    DTC_COUNT, Dem, DemConfig, TestResult, UNKNOWN_DTC, dtc_fault, dtc_index, status,
};
use wheeldiag_core::integrated::{DiagnosedEvent, DiagnosedFault};
use wheeldiag_sim::scenario::Cycle;

/// Intervals in which each DTC's test was passing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PassLog {
    since: Vec<(usize, f64)>,
    intervals: Vec<(usize, f64, f64)>,
}

impl PassLog {
    /// Whether DTC `dtc` is passing from time `t` on.
    pub fn update(&mut self, t: f64, dtc: usize, passing: bool) {
        let open = self.since.iter().position(|(d, _)| *d == dtc);
        match (open, passing) {
            (None, true) => self.since.push((dtc, t)),
            (Some(i), false) => {
                let (_, from) = self.since.swap_remove(i);
                self.intervals.push((dtc, from, t));
            }
            _ => {}
        }
    }

    /// Takes in another log's intervals (a low-level lane's).
    pub fn merge(&mut self, other: PassLog) {
        self.intervals.extend(other.intervals);
        self.since.extend(other.since);
    }

    /// Every interval, those still open ending at infinity.
    fn all(&self) -> impl Iterator<Item = (usize, f64, f64)> + '_ {
        self.intervals
            .iter()
            .copied()
            .chain(self.since.iter().map(|(d, t)| (*d, *t, f64::INFINITY)))
    }
}

/// Logs the changes of a passing mask (`slots` → DTC by `dtc`).
pub fn log_mask(log: &mut PassLog, t: f64, old: u32, new: u32, dtc: impl Fn(usize) -> usize) {
    let mut changed = old ^ new;
    while changed != 0 {
        let k = changed.trailing_zeros() as usize;
        changed &= changed - 1;
        log.update(t, dtc(k), new & (1 << k) != 0);
    }
}

/// The DTCs a run's diagnoser monitors, in DTC order: the vehicle targets and `unknown`, or
/// the bench motor's three sensors.
pub fn monitored(bench: bool) -> Vec<usize> {
    if bench {
        (27..30).collect()
    } else {
        (0..26).chain([UNKNOWN_DTC]).collect()
    }
}

#[derive(Clone, Copy, PartialEq, PartialOrd)]
struct Report {
    t: f64,
    /// Passed before failed at the same instant (an event ending as its successor begins).
    failed: bool,
    dtc: usize,
}

/// The event memory of a run: `events` (ended and in progress), the passing intervals
/// `passes`, each DTC's heal window `window` (s), over the operation cycles `cycles` (empty =
/// one cycle over the run's `duration`). Returns the summary and, per event in the given
/// order, its status.
pub fn event_memory(
    config: DemConfig,
    events: &[DiagnosedEvent],
    passes: &PassLog,
    window: impl Fn(usize) -> f64,
    cycles: &[Cycle],
    duration: f64,
    bench: bool,
) -> (EventMemory, Vec<EventDem>) {
    let whole = [Cycle {
        start: 0.0,
        end: duration,
    }];
    let cycles = if cycles.is_empty() {
        &whole[..]
    } else {
        cycles
    };
    let dtcs = monitored(bench);
    let mut dem = Dem::<DTC_COUNT>::new(config);
    let mut history: Vec<Vec<u8>> = vec![Vec::new(); DTC_COUNT];
    let failed: Vec<(usize, f64, f64)> = events
        .iter()
        .map(|e| {
            (
                dtc_index(e.fault),
                e.detected_at,
                e.cleared_at.unwrap_or(f64::INFINITY),
            )
        })
        .collect();
    let failing = |d: usize, t: f64| failed.iter().any(|&(f, a, c)| f == d && a <= t && t < c);
    for c in cycles {
        dem.start_cycle();
        let mut reports: Vec<Report> = Vec::new();
        for &(dtc, a, cleared) in &failed {
            if a < c.end && cleared > c.start {
                reports.push(Report {
                    t: a.max(c.start),
                    failed: true,
                    dtc,
                });
            }
            if cleared >= c.start && cleared < c.end {
                reports.push(Report {
                    t: cleared,
                    failed: false,
                    dtc,
                });
            }
        }
        for (dtc, a, b) in passes.all() {
            let from = a.max(c.start);
            let done = from + window(dtc);
            if b.min(c.end) - from >= window(dtc) && done <= c.end && !failing(dtc, done) {
                reports.push(Report {
                    t: done,
                    failed: false,
                    dtc,
                });
            }
        }
        reports.sort_by(|x, y| x.partial_cmp(y).unwrap_or(std::cmp::Ordering::Equal));
        for r in reports {
            let result = if r.failed {
                TestResult::Failed
            } else {
                TestResult::Passed
            };
            dem.report(r.dtc, result);
        }
        dem.end_cycle();
        for (d, h) in history.iter_mut().enumerate() {
            h.push(dem.status(d));
        }
    }
    let per_event = failed
        .iter()
        .map(|&(dtc, a, _)| {
            let cycle = cycles.iter().position(|c| c.start <= a && a < c.end);
            EventDem {
                cycle,
                status: dem.status(dtc),
                status_at_cycle_end: cycle
                    .and_then(|k| history.get(dtc).and_then(|h| h.get(k)).copied()),
            }
        })
        .collect();
    let summary = EventMemory {
        operation_cycles: cycles
            .iter()
            .map(|c| OperationCycle {
                start: c.start,
                end: c.end,
            })
            .collect(),
        dem: DemSettings::of(&config),
        dtcs: dtcs
            .iter()
            .filter_map(|&d| {
                let r = dem.record(d)?;
                Some(DtcStatus {
                    fault: fault_name(dtc_fault(d)?),
                    status: r.status,
                    status_bits: status::names(r.status).map(str::to_string).collect(),
                    failed_cycles: r.failed_cycles,
                    healing_cycles: r.healing,
                    aging_cycles: r.aging,
                    history: history.get(d).cloned().unwrap_or_default(),
                })
            })
            .collect(),
    };
    (summary, per_event)
}

fn fault_name(f: DiagnosedFault) -> String {
    match f {
        DiagnosedFault::Target(t) => t.to_string(),
        DiagnosedFault::Unknown => "unknown".into(),
    }
}
