//! `diagnosis.json`, exactly as `spec/diagnosis-output.md` says, with the event memory of
//! docs/extensions/diagnosis-output.md ([`EventMemory`], [`EventDem`]) added.

use serde::{Deserialize, Serialize};

/// The schema id of this file format.
pub const SCHEMA: &str = "wheeldiag.diagnosis.v1";

/// The whole file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiagnosisFile {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// Scenario name (or recording name for a replay).
    pub scenario: String,
    /// Duration of the run, s.
    pub duration: f64,
    /// Events sorted by `detected_at`.
    pub events: Vec<Event>,
    /// The event memory (an extension): operation cycles, DEM settings, DTC status.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub memory: Option<EventMemory>,
}

/// The event memory of a run (docs/extensions/diagnosis-output.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventMemory {
    /// The operation cycles (ignition on to off), s.
    pub operation_cycles: Vec<OperationCycle>,
    /// The `[diagnosis.dem]` settings in force.
    pub dem: DemSettings,
    /// Every monitored DTC at the end of the run, in DTC order.
    pub dtcs: Vec<DtcStatus>,
}

/// One operation cycle, s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OperationCycle {
    /// Ignition on.
    pub start: f64,
    /// Ignition off.
    pub end: f64,
}

/// One DTC's status at the end of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DtcStatus {
    /// The fault target (or `unknown`).
    pub fault: String,
    /// The ISO 14229-1 status byte.
    pub status: u8,
    /// The names of its bits set, bit 0 first.
    pub status_bits: Vec<String>,
    /// Failed cycles in a row (the confirmation counter).
    pub failed_cycles: u8,
    /// Passed cycles in a row since the last failure (the healing counter).
    pub healing_cycles: u8,
    /// Cycles without failure while confirmed (the aging counter).
    pub aging_cycles: u8,
    /// The status byte at the end of each operation cycle.
    pub history: Vec<u8>,
}

/// An event's DTC status (an extension).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventDem {
    /// The operation cycle (index into `operation_cycles`) of `detected_at`; `null` with the
    /// ignition off.
    pub cycle: Option<usize>,
    /// The status byte of the event's DTC at the end of the run.
    pub status: u8,
    /// The status byte at the end of the event's cycle.
    pub status_at_cycle_end: Option<u8>,
}
/// The `[diagnosis.dem]` settings as `diagnosis.json` states them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemSettings {
    /// Failed cycles in a row that confirm.
    pub confirmation_cycles: u8,
    /// Passed cycles in a row that switch the warning indicator off.
    pub healing_cycles: u8,
    /// Cycles without failure that clear confirmedDTC.
    pub aging_cycles: u8,
    /// Only cycles that completed the test age.
    pub aging_requires_tested_cycle: bool,
}

impl DemSettings {
    /// Of the core's settings.
    pub fn of(c: &wheeldiag_core::dem::DemConfig) -> Self {
        DemSettings {
            confirmation_cycles: c.confirmation_cycles,
            healing_cycles: c.healing_cycles,
            aging_cycles: c.aging_cycles,
            aging_requires_tested_cycle: c.aging_requires_tested_cycle,
        }
    }
}

/// One diagnosed fault.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// A fault target of spec/scenario.md, or `unknown`.
    pub fault: String,
    /// Seed paper Table 6: `true` when only the low level sees it.
    pub tolerable: bool,
    /// Time of the first report after debouncing, s.
    pub detected_at: f64,
    /// Time at which the report is withdrawn, s, or `null`.
    pub cleared_at: Option<f64>,
    /// Residuals over threshold at `detected_at` (`r1`..`r12`, `r13.fl`, ...).
    pub residuals: Vec<String>,
    /// For `unknown`: the targets that fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub candidates: Option<Vec<String>>,
    /// The DTC status of the event (an extension; absent where no event memory ran, as in
    /// a campaign's `runs.jsonl`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dem: Option<EventDem>,
    /// The plausibility checks that raised the event (an extension: `range`, `rate`,
    /// `flatline`, `missing`; absent for an event of the residuals alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plausibility: Option<Vec<String>>,
}

impl DiagnosisFile {
    /// A file with `events` sorted by `detected_at`.
    pub fn new(scenario: &str, duration: f64, mut events: Vec<Event>) -> Self {
        events.sort_by(|a, b| a.detected_at.total_cmp(&b.detected_at));
        DiagnosisFile {
            schema: SCHEMA.to_string(),
            scenario: scenario.to_string(),
            duration,
            events,
            memory: None,
        }
    }

    /// The file with the run's event memory.
    pub fn with_memory(mut self, memory: EventMemory) -> Self {
        self.memory = Some(memory);
        self
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> serde_json::Result<String> {
        serde_json::to_string_pretty(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_spec_example() {
        let f = DiagnosisFile::new(
            "paper-fig5-rr-torque-loss",
            10.0,
            vec![Event {
                fault: "motor.rr.torque".into(),
                tolerable: false,
                detected_at: 5.043,
                cleared_at: Some(7.081),
                residuals: vec!["r4".into(), "r12".into()],
                candidates: None,
                dem: None,
                plausibility: None,
            }],
        );
        let v: serde_json::Value = serde_json::from_str(&f.to_json().unwrap()).unwrap();
        let want: serde_json::Value = serde_json::from_str(
            r#"{"schema":"wheeldiag.diagnosis.v1","scenario":"paper-fig5-rr-torque-loss","duration":10.0,
            "events":[{"fault":"motor.rr.torque","tolerable":false,"detected_at":5.043,"cleared_at":7.081,"residuals":["r4","r12"]}]}"#,
        )
        .unwrap();
        assert_eq!(v, want);
    }

    #[test]
    fn no_events_is_an_empty_list_and_events_are_sorted() {
        let f = DiagnosisFile::new("x", 1.0, vec![]);
        assert!(f.to_json().unwrap().contains("\"events\": []"));
        let e = |t| Event {
            fault: "sensor.ax".into(),
            tolerable: false,
            detected_at: t,
            cleared_at: None,
            residuals: vec![],
            candidates: None,
            dem: None,
            plausibility: None,
        };
        let f = DiagnosisFile::new("x", 1.0, vec![e(0.5), e(0.2)]);
        assert_eq!(f.events[0].detected_at, 0.2);
        assert!(f.to_json().unwrap().contains("\"cleared_at\": null"));
    }
}
