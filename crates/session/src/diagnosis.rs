//! `diagnosis.json`, exactly as `spec/diagnosis-output.md` says.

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
        }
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
        };
        let f = DiagnosisFile::new("x", 1.0, vec![e(0.5), e(0.2)]);
        assert_eq!(f.events[0].detected_at, 0.2);
        assert!(f.to_json().unwrap().contains("\"cleared_at\": null"));
    }
}
