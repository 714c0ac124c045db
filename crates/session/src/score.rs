//! Scoring a run against what was injected, by the rules of `spec/diagnosis-output.md` ("How a
//! run is scored"), shared by the `paper` report and campaign metrics:
//!
//! - an event *answers* an injected fault if `start <= detected_at <= end + 0.5 s`;
//! - the fault is *detected* if an event answers it, *isolated* if the earliest answering event
//!   names its target exactly (`unknown` counts as detected, not isolated); the detection
//!   delay is that event's `detected_at - start`;
//! - a *false alarm* is an event that answers no injected fault and whose `detected_at` lies
//!   outside every `[start, end + 1.0 s]` window;
//! - a fault without `end` lasts to the end of the run.

use crate::diagnosis::Event;
use serde::Serialize;

/// How long after a fault's end an event still answers it, s.
pub const ANSWER_MARGIN: f64 = 0.5;
/// How long after a fault's end an unrelated event is still not a false alarm, s.
pub const FALSE_ALARM_MARGIN: f64 = 1.0;

/// One injected fault, as the scenario's `[[fault]]` table gives it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InjectedFault {
    /// Fault target (spec/scenario.md), e.g. `motor.rr.torque`.
    pub target: String,
    /// Start time, s.
    pub start: f64,
    /// End time, s; `None`: the end of the run.
    pub end: Option<f64>,
}

/// The three outcomes of one injected fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Detected, and the earliest answering event names the target.
    Isolated,
    /// Detected, but the earliest answering event names another target or `unknown`.
    DetectedNotIsolated,
    /// No event answers the fault.
    Missed,
}

/// The score of one injected fault.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FaultScore {
    /// The fault.
    pub fault: InjectedFault,
    /// Its end, with a missing end resolved to the run's duration, s.
    pub end: f64,
    /// Outcome.
    pub verdict: Verdict,
    /// Index (in the events given) of the earliest answering event.
    pub answered_by: Option<usize>,
    /// What that event names (`unknown` or a target).
    pub diagnosed: Option<String>,
    /// `detected_at - start` of that event, s.
    pub delay: Option<f64>,
}

impl FaultScore {
    /// An event answers the fault.
    pub fn detected(&self) -> bool {
        self.verdict != Verdict::Missed
    }

    /// The earliest answering event names the target.
    pub fn isolated(&self) -> bool {
        self.verdict == Verdict::Isolated
    }
}

/// What one diagnosed event is, against the injected faults.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventRole {
    /// It answers these injected faults (indices in the order given).
    Answers(Vec<usize>),
    /// It answers none, but lies within `[start, end + 1 s]` of one: not a false alarm.
    Excused,
    /// A false alarm.
    FalseAlarm,
}

/// The score of a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunScore {
    /// One entry per injected fault, in the order given.
    pub faults: Vec<FaultScore>,
    /// One entry per event, in the order given.
    pub events: Vec<EventRole>,
    /// Indices (in the events given) of the false alarms, in order.
    pub false_alarms: Vec<usize>,
}

impl RunScore {
    /// Number of detected faults.
    pub fn detected(&self) -> usize {
        self.faults.iter().filter(|f| f.detected()).count()
    }

    /// Number of isolated faults.
    pub fn isolated(&self) -> usize {
        self.faults.iter().filter(|f| f.isolated()).count()
    }

    /// Mean detection delay over the detected faults, s (`None` if none was detected).
    pub fn mean_delay(&self) -> Option<f64> {
        let d: Vec<f64> = self.faults.iter().filter_map(|f| f.delay).collect();
        (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
    }
}

/// Scores `events` (of `diagnosis.json`) against `faults` for a run of `duration` s.
pub fn score(faults: &[InjectedFault], events: &[Event], duration: f64) -> RunScore {
    let windows: Vec<(f64, f64)> = faults
        .iter()
        .map(|f| (f.start, f.end.unwrap_or(duration)))
        .collect();
    let answers = |e: &Event, (start, end): (f64, f64)| {
        start <= e.detected_at && e.detected_at <= end + ANSWER_MARGIN
    };
    let scores = faults
        .iter()
        .zip(&windows)
        .map(|(f, &w)| {
            let first = events
                .iter()
                .enumerate()
                .filter(|(_, e)| answers(e, w))
                .min_by(|(_, a), (_, b)| a.detected_at.total_cmp(&b.detected_at));
            let verdict = match first {
                None => Verdict::Missed,
                Some((_, e)) if e.fault == f.target => Verdict::Isolated,
                Some(_) => Verdict::DetectedNotIsolated,
            };
            FaultScore {
                fault: f.clone(),
                end: w.1,
                verdict,
                answered_by: first.map(|(i, _)| i),
                diagnosed: first.map(|(_, e)| e.fault.clone()),
                delay: first.map(|(_, e)| e.detected_at - f.start),
            }
        })
        .collect();
    let roles: Vec<EventRole> = events
        .iter()
        .map(|e| {
            let answered: Vec<usize> = windows
                .iter()
                .enumerate()
                .filter(|(_, w)| answers(e, **w))
                .map(|(i, _)| i)
                .collect();
            let excused = windows.iter().any(|&(start, end)| {
                start <= e.detected_at && e.detected_at <= end + FALSE_ALARM_MARGIN
            });
            if !answered.is_empty() {
                EventRole::Answers(answered)
            } else if excused {
                EventRole::Excused
            } else {
                EventRole::FalseAlarm
            }
        })
        .collect();
    let false_alarms = roles
        .iter()
        .enumerate()
        .filter(|(_, r)| **r == EventRole::FalseAlarm)
        .map(|(i, _)| i)
        .collect();
    RunScore {
        faults: scores,
        events: roles,
        false_alarms,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(target: &str, start: f64, end: Option<f64>) -> InjectedFault {
        InjectedFault {
            target: target.into(),
            start,
            end,
        }
    }

    fn event(fault: &str, detected_at: f64) -> Event {
        Event {
            fault: fault.into(),
            tolerable: false,
            detected_at,
            cleared_at: None,
            residuals: vec![],
            candidates: None,
            dem: None,
            plausibility: None,
        }
    }

    #[test]
    fn a_fault_without_events_is_missed() {
        let s = score(&[fault("sensor.ax", 2.0, Some(2.5))], &[], 10.0);
        assert_eq!(s.faults[0].verdict, Verdict::Missed);
        assert_eq!((s.faults[0].delay, s.faults[0].answered_by), (None, None));
        assert_eq!((s.detected(), s.isolated(), s.mean_delay()), (0, 0, None));
        assert!(s.false_alarms.is_empty());
    }

    #[test]
    fn the_exact_target_is_isolated_with_its_delay() {
        let s = score(
            &[fault("motor.rr.torque", 5.0, Some(7.0))],
            &[event("motor.rr.torque", 5.043)],
            10.0,
        );
        let f = &s.faults[0];
        assert_eq!(f.verdict, Verdict::Isolated);
        assert!((f.delay.unwrap() - 0.043).abs() < 1e-12);
        assert_eq!(f.diagnosed.as_deref(), Some("motor.rr.torque"));
        assert!(s.false_alarms.is_empty());
    }

    #[test]
    fn another_target_is_detected_but_not_isolated() {
        let s = score(
            &[fault("sensor.wheel_speed.fl", 4.0, Some(4.5))],
            &[event("motor.fl.torque", 4.1)],
            10.0,
        );
        assert_eq!(s.faults[0].verdict, Verdict::DetectedNotIsolated);
        assert_eq!((s.detected(), s.isolated()), (1, 0));
    }

    #[test]
    fn unknown_counts_as_detected_not_isolated_and_only_the_earliest_answer_counts() {
        let s = score(
            &[fault("sensor.ay", 3.0, Some(3.5))],
            // Out of order on purpose: the earliest answering event decides.
            &[event("sensor.ay", 3.2), event("unknown", 3.1)],
            10.0,
        );
        let f = &s.faults[0];
        assert_eq!(f.verdict, Verdict::DetectedNotIsolated);
        assert_eq!(f.answered_by, Some(1));
        assert!((f.delay.unwrap() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_late_detection_counts_up_to_half_a_second_after_the_end() {
        let faults = [fault("sensor.yaw_rate", 1.0, Some(1.5))];
        let in_time = score(&faults, &[event("sensor.yaw_rate", 1.9)], 10.0);
        assert_eq!(in_time.faults[0].verdict, Verdict::Isolated);
        assert!((in_time.faults[0].delay.unwrap() - 0.9).abs() < 1e-12);
        // 0.7 s after the end: too late to answer, but inside [start, end + 1]: no false alarm.
        let late = score(&faults, &[event("sensor.yaw_rate", 2.2)], 10.0);
        assert_eq!(late.faults[0].verdict, Verdict::Missed);
        assert!(late.false_alarms.is_empty());
        assert_eq!(late.events, vec![EventRole::Excused]);
        // Before the start: neither an answer nor excused.
        let early = score(&faults, &[event("sensor.yaw_rate", 0.9)], 10.0);
        assert_eq!(early.faults[0].verdict, Verdict::Missed);
        assert_eq!(early.false_alarms, vec![0]);
    }

    #[test]
    fn an_event_outside_every_window_is_a_false_alarm() {
        let s = score(
            &[fault("sensor.ax", 2.0, Some(2.5))],
            &[
                event("unknown", 0.268),
                event("sensor.ax", 2.1),
                event("sensor.vx", 3.6),
            ],
            10.0,
        );
        assert_eq!(s.faults[0].verdict, Verdict::Isolated);
        assert_eq!(s.false_alarms, vec![0, 2]);
        assert_eq!(
            s.events,
            vec![
                EventRole::FalseAlarm,
                EventRole::Answers(vec![0]),
                EventRole::FalseAlarm
            ]
        );
        // A run without faults: every event is a false alarm.
        let clean = score(&[], &[event("sensor.vx", 1.0)], 10.0);
        assert_eq!(clean.false_alarms, vec![0]);
    }

    #[test]
    fn a_fault_without_end_lasts_to_the_end_of_the_run() {
        let faults = [fault("motor.fl.current_a", 1.0, None)];
        let s = score(&faults, &[event("motor.fl.current_a", 8.0)], 8.0);
        assert_eq!(s.faults[0].end, 8.0);
        assert_eq!(s.faults[0].verdict, Verdict::Isolated);
        let s = score(&faults, &[event("motor.fl.current_a", 8.6)], 8.0);
        assert_eq!(s.faults[0].verdict, Verdict::Missed);
    }

    #[test]
    fn one_event_may_answer_overlapping_faults() {
        let s = score(
            &[
                fault("motor.fl.torque", 1.0, Some(3.0)),
                fault("sensor.wheel_speed.fl", 2.0, Some(2.5)),
            ],
            &[event("motor.fl.torque", 2.1)],
            5.0,
        );
        assert_eq!(s.events, vec![EventRole::Answers(vec![0, 1])]);
        assert_eq!(s.faults[0].verdict, Verdict::Isolated);
        assert_eq!(s.faults[1].verdict, Verdict::DetectedNotIsolated);
    }

    #[test]
    fn the_mean_delay_averages_the_detected_faults_only() {
        let s = score(
            &[
                fault("sensor.ax", 2.0, Some(2.5)),
                fault("sensor.ay", 3.0, Some(3.5)),
                fault("sensor.vx_gps", 6.0, Some(6.5)),
            ],
            &[event("sensor.ax", 2.1), event("unknown", 3.3)],
            10.0,
        );
        assert_eq!((s.detected(), s.isolated()), (2, 1));
        assert!((s.mean_delay().unwrap() - 0.2).abs() < 1e-12);
    }
}
