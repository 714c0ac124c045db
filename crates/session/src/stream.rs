//! The diagnosis session fed one sample at a time by the caller's own loop (the Python
//! package's `wheeldiag.Diagnoser`, inside a gym-electric-motor or CommonRoad simulation). It
//! is the session a replay runs ([`crate::diagnose::DiagnosisSetup`], [`DiagnosisRun`]), with
//! a recording's conventions applied to each motor row as a replay applies them
//! ([`MotorInput`]: `park`, `voltage_delay_samples`), so that streaming a recording's rows in
//! replay order (at one instant the vehicle sample first, then the motors in wheel order)
//! gives the batch diagnosis, sample for sample. Unlike a replay it inserts nothing for gaps:
//! what the caller steps is what the diagnoser sees. Times must increase per stream.

use crate::diagnose::DiagnosisSetup;
use crate::diagnose_run::{Change, DiagnosisRun, TraceSpec};
use crate::diagnosis::{DiagnosisFile, Event};
use crate::replay::{MotorInput, motor_of};
use crate::{ErrorKind, Result};
use wheeldiag_core::{MotorId, VehicleSample};
use wheeldiag_sim::scenario::{Meta, ScenarioKind};

/// A streaming diagnosis.
pub struct StreamDiagnosis {
    run: DiagnosisRun,
    setup: DiagnosisSetup,
    origin: String,
    name: String,
    inputs: [MotorInput; 4],
    last_vehicle: f64,
    last_motor: [f64; 4],
    /// The last sample period of the main stream (the vehicle's, the motor's on the bench).
    main_dt: f64,
}

impl StreamDiagnosis {
    /// The diagnosis that `meta` describes (as a recording's `meta.toml`); errors name
    /// `origin`, the key and the line.
    pub fn new(meta: &Meta, origin: &str) -> Result<Self> {
        let setup = DiagnosisSetup::of(meta, origin)?;
        let trace = TraceSpec {
            dir: None,
            vehicle_samples: 0,
            motor_samples: 0,
            motor_stride: 1,
            traces: false,
        };
        let mut run = setup.diagnosis_run(&trace)?;
        run.keep_changes();
        let input = MotorInput::new(meta);
        Ok(StreamDiagnosis {
            run,
            setup,
            origin: origin.to_string(),
            name: meta.scenario.clone().unwrap_or_else(|| "stream".into()),
            inputs: [input.clone(), input.clone(), input.clone(), input],
            last_vehicle: f64::NEG_INFINITY,
            last_motor: [f64::NEG_INFINITY; 4],
            main_dt: 0.0,
        })
    }

    /// Vehicle or motor bench.
    pub fn kind(&self) -> ScenarioKind {
        self.setup.kind
    }

    /// The setup (models, settings, rates).
    pub fn setup(&self) -> &DiagnosisSetup {
        &self.setup
    }

    /// The motor called `name` (`fl`, `fr`, `rl`, `rr` on a vehicle, `bench` on a bench), or
    /// the error naming what it may be.
    pub fn motor(&self, name: &str) -> Result<MotorId> {
        motor_of(self.setup.kind, name, &self.origin)
    }

    /// Takes `t` as the stream's latest time if it is finite and later than `last`.
    #[inline]
    fn check_time(stream: impl FnOnce() -> String, last: &mut f64, t: f64) -> Result<()> {
        if t > *last && t.is_finite() {
            *last = t;
            return Ok(());
        }
        let stream = stream();
        Err(if t.is_finite() {
            ErrorKind::TimeOrder {
                stream,
                from: *last,
                to: t,
            }
        } else {
            ErrorKind::BadTime { stream, t }
        }
        .into())
    }

    /// Diagnoses one vehicle sample (vehicle diagnosers only).
    pub fn vehicle(&mut self, s: &VehicleSample) -> Result<()> {
        if self.setup.kind == ScenarioKind::MotorBench {
            return Err(ErrorKind::BenchHasNoVehicle {
                origin: self.origin.clone(),
            }
            .into());
        }
        let before = self.last_vehicle;
        Self::check_time(|| "vehicle".to_string(), &mut self.last_vehicle, s.t)?;
        if before.is_finite() {
            self.main_dt = s.t - before;
        }
        self.run.vehicle_sample(s)
    }

    /// Diagnoses one row of `motor` (`t, ia, ib, theta, omega_r, vd, vq` as logged: `theta`
    /// in the meta's Park convention, the voltages as the meta's delay says).
    #[inline]
    pub fn motor_row(&mut self, motor: MotorId, row: &[f64; 7]) -> Result<()> {
        let slot = motor.index().min(3);
        if let Some(last) = self.last_motor.get_mut(slot) {
            let before = *last;
            Self::check_time(|| format!("motor {motor}"), last, row[0])?;
            if self.setup.kind == ScenarioKind::MotorBench && before.is_finite() {
                self.main_dt = row[0] - before;
            }
        }
        let Some(input) = self.inputs.get_mut(slot) else {
            return Ok(());
        };
        let s = input.sample(row);
        self.run.motor_sample(motor, &s)
    }

    /// Whether the last steps changed the diagnosis (changes wait for [`Self::take_changes`]).
    #[inline]
    pub fn has_changes(&self) -> bool {
        self.run.has_changes()
    }

    /// The changes since the last call. On a vehicle, the integrated decision (seed paper
    /// Table 6) over a motor's events is taken at the next vehicle step, so they appear there.
    pub fn take_changes(&mut self) -> Vec<Change> {
        self.run.take_changes()
    }

    /// Every event so far, sorted by `detected_at` (open ones with `cleared_at = null`), each
    /// with its DTC status as if the stream ended after its last sample (one operation cycle).
    pub fn events(&self) -> Vec<Event> {
        let last = match self.setup.kind {
            ScenarioKind::MotorBench => self.last_motor.iter().copied().fold(f64::NAN, f64::max),
            _ => self.last_vehicle,
        };
        let duration = if last.is_finite() {
            last + self.main_dt
        } else {
            0.0
        };
        let (events, _) = self.run.events_with_memory(&[], duration);
        DiagnosisFile::new(&self.name, 0.0, events).events
    }

    /// The session (its residual rows: [`DiagnosisRun::high_row`], [`DiagnosisRun::low_rows`]).
    pub fn run(&self) -> &DiagnosisRun {
        &self.run
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnose::diagnose_in_memory;
    use crate::memory::MemoryLog;
    use crate::replay::Recording;
    use crate::simulate::{SimulateConfig, meta_text, run_keeping};
    use wheeldiag_sim::scenario::parse_meta;

    const BENCH: &str = r#"
name = "bench-ia"
kind = "motor-bench"
duration = 0.8
seed = 3
[bench]
control = "torque"
reference = [[0.0, 0.0], [0.1, 150.0]]
speed = 150.0
[[fault]]
target = "motor.bench.current_a"
kind = "offset"
value = 100.0
start = 0.5
end = 0.7
"#;

    /// A live run, its logs replayed from memory, and the same rows streamed one by one all
    /// give the same events.
    #[test]
    fn live_memory_replay_and_stream_agree() {
        let cfg = SimulateConfig::from_text(BENCH, "bench").unwrap();
        let mut run = run_keeping(&cfg, Some(true)).unwrap();
        assert_eq!(run.diagnosis.events[0].fault, "motor.bench.current_a");
        let kept = run.collector.kept.take().unwrap();
        let log = kept.motors.into_iter().next().unwrap();
        let columns: Vec<(String, Vec<f64>)> = log
            .into_columns()
            .into_iter()
            .map(|(n, v)| (n.to_string(), v))
            .collect();
        let rows = columns[0].1.len();
        let meta = parse_meta(&meta_text(&cfg.scenario, &cfg.setup.motor).unwrap()).unwrap();

        let mem = MemoryLog::new("motors[\"bench\"]", columns.clone()).unwrap();
        let rec = Recording::from_memory(meta.clone(), "meta", None, vec![(MotorId::Bench, mem)])
            .unwrap();
        let (replayed, summary) = diagnose_in_memory(&rec).unwrap();
        assert_eq!(summary.motor_samples, rows as u64);
        assert_eq!(replayed.events, run.diagnosis.events);

        let mut s = StreamDiagnosis::new(&meta, "meta").unwrap();
        let motor = s.motor("bench").unwrap();
        let mut began = 0;
        for k in 0..rows {
            let row: [f64; 7] = std::array::from_fn(|c| columns[c].1[k]);
            s.motor_row(motor, &row).unwrap();
            began += s.take_changes().iter().filter(|c| c.began).count();
        }
        assert_eq!(s.events(), run.diagnosis.events);
        assert_eq!(began, run.diagnosis.events.len());
        let last = columns[0].1[rows - 1];
        let e = s.motor_row(motor, &[last, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(
            e.unwrap_err()
                .to_string()
                .contains("time goes back or repeats")
        );
        assert!(s.motor("fl").is_err());
        assert!(s.vehicle(&VehicleSample::missing(1.0)).is_err());
    }

    #[test]
    fn a_recording_in_memory_needs_the_log_of_its_kind() {
        let meta = parse_meta("kind = \"motor-bench\"\n").unwrap();
        let e = Recording::from_memory(meta, "meta", None, vec![]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "meta: a motor-bench recording needs the motor log `bench`"
        );
    }
}
