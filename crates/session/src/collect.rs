//! The observer of a simulation run: writes the trace (true states beside measurements and
//! commands) and, with `--record`, the measurement logs; keeps decimated columns for the plots.

use crate::diagnose_run::{DiagnosisRun, TraceSpec};
use crate::record::{MOTOR_COLUMNS, Recorder, VEHICLE_COLUMNS, motor_row, vehicle_row};
use crate::table::Table;
use crate::{Error, Result};
use std::ops::ControlFlow;
use std::path::Path;
use wheeldiag_core::{MotorId, MotorSample, VehicleSample};
use wheeldiag_logs::Format;
use wheeldiag_sim::run::{MotorTrace, Observer, VehicleTrace};
use wheeldiag_sim::scenario::{Scenario, ScenarioKind};

/// Vehicle trace columns: `m_` = measured, the rest is plant truth or command.
pub const VEHICLE_TRACE: [&str; 51] = [
    "t",
    "vx",
    "vy",
    "yaw_rate",
    "ax",
    "ay",
    "x",
    "y",
    "psi",
    "steer", //
    "omega_fl",
    "omega_fr",
    "omega_rl",
    "omega_rr", //
    "kappa_fl",
    "kappa_fr",
    "kappa_rl",
    "kappa_rr", //
    "alpha_fl",
    "alpha_fr",
    "alpha_rl",
    "alpha_rr", //
    "fx_fl",
    "fx_fr",
    "fx_rl",
    "fx_rr", //
    "fy_fl",
    "fy_fr",
    "fy_rl",
    "fy_rr", //
    "fz_fl",
    "fz_fr",
    "fz_rl",
    "fz_rr", //
    "torque_cmd",
    "torque_fl",
    "torque_fr",
    "torque_rl",
    "torque_rr", //
    "m_ax",
    "m_ay",
    "m_yaw_rate",
    "m_vx",
    "m_vx_gps",
    "m_steer", //
    "m_omega_fl",
    "m_omega_fr",
    "m_omega_rl",
    "m_omega_rr", //
    "vx_kmh",
    "m_vx_kmh",
];

/// Motor trace columns: `m_` = measured (what the controller sees), the rest is truth.
pub const MOTOR_TRACE: [&str; 18] = [
    "t",
    "ia",
    "ib",
    "theta_e",
    "omega_mech",
    "id",
    "iq",
    "id_ref",
    "iq_ref",
    "te",
    "shaft_torque",
    "vd",
    "vq", //
    "m_ia",
    "m_ib",
    "m_theta",
    "m_omega_r",
    "ic",
];

/// Full-rate copies of a run kept in memory ([`Collector::keep_in_memory`]; the Python
/// package's `Run`): the measurement logs of spec/channels.md and the truth traces.
pub struct Kept {
    /// The vehicle log ([`VEHICLE_COLUMNS`]), every sample (vehicle runs).
    pub vehicle: Option<Table>,
    /// The motor logs ([`MOTOR_COLUMNS`]), every sample, in [`Collector::motor_names`] order
    /// (empty unless asked for: 20 kHz per motor).
    pub motors: Vec<Table>,
    /// The vehicle trace ([`VEHICLE_TRACE`]), every sample (vehicle runs).
    pub vehicle_truth: Option<Table>,
    /// The motor traces ([`MOTOR_TRACE`]) at the trace files' rate (the vehicle rate in a
    /// vehicle run, every sample on the bench).
    pub motor_truth: Vec<Table>,
}

/// Builds the diagnosis of a run once the trace files are known.
pub type MakeDiagnosis<'a> = &'a dyn Fn(&TraceSpec<'_>) -> Result<DiagnosisRun>;

/// Collects one run.
pub struct Collector {
    /// The vehicle trace (vehicle scenarios).
    pub vehicle: Option<Table>,
    /// One motor trace per motor, in [`Collector::motor_names`] order.
    pub motors: Vec<Table>,
    /// `fl`.. or `bench`.
    pub motor_names: Vec<&'static str>,
    /// The diagnosis of the run (vehicle scenarios).
    pub diagnosis: Option<DiagnosisRun>,
    recorder: Option<Recorder>,
    /// Full-rate copies, if asked for ([`Collector::keep_in_memory`]).
    pub kept: Option<Kept>,
    error: Option<Error>,
}

impl Collector {
    /// Opens the trace in `dir/trace/` and, if `record`, the logs in `dir/record/` (no files at
    /// all if `dir` is `None`: the decimated in-memory copies are still kept); runs the
    /// diagnosis made by `diagnosis` (given the trace specification). With `plant_trace =
    /// false` the plant and measurement traces (`trace/vehicle.csv`, `trace/motor_W.csv`) are
    /// not written (a replay has no plant, and its measurements are the recording itself).
    pub fn new(
        scenario: &Scenario,
        dir: Option<&Path>,
        record: Option<Format>,
        diagnosis: Option<MakeDiagnosis<'_>>,
        plant_trace: bool,
    ) -> Result<Self> {
        let trace_dir = dir.map(|d| d.join("trace"));
        if let Some(t) = &trace_dir {
            std::fs::create_dir_all(t)?;
        }
        let trace_file = |name: &str| {
            trace_dir
                .as_ref()
                .filter(|_| plant_trace)
                .map(|t| t.join(name))
        };
        let rates = scenario.rates;
        let vehicle_rows = (scenario.duration * rates.vehicle).ceil() as u64 + 1;
        let motor_rows = (scenario.duration * rates.motor_control).ceil() as u64 + 1;
        let (vehicle, motor_names, motor_stride) = match scenario.kind {
            ScenarioKind::Vehicle => (
                Some(Table::new(
                    VEHICLE_TRACE.to_vec(),
                    trace_file("vehicle.csv").as_deref(),
                    vehicle_rows,
                    1,
                )?),
                vec!["fl", "fr", "rl", "rr"],
                // The vehicle trace keeps the motor side at the vehicle rate; `--record` has every sample.
                u64::from(rates.motor_steps_per_vehicle_sample()),
            ),
            ScenarioKind::MotorBench => (None, vec!["bench"], 1),
        };
        let motors = motor_names
            .iter()
            .map(|m| {
                Table::new(
                    MOTOR_TRACE.to_vec(),
                    trace_file(&format!("motor_{m}.csv")).as_deref(),
                    motor_rows,
                    motor_stride,
                )
            })
            .collect::<Result<_>>()?;
        let recorder = if let (Some(format), Some(dir)) = (record, dir) {
            Some(Recorder::create(
                &dir.join("record"),
                format,
                vehicle.is_some(),
                &motor_names,
            )?)
        } else {
            None
        };
        let spec = TraceSpec {
            dir: trace_dir.as_deref(),
            vehicle_samples: if scenario.kind == ScenarioKind::Vehicle {
                vehicle_rows
            } else {
                0
            },
            motor_samples: motor_rows,
            motor_stride,
            traces: true,
        };
        let diagnosis = match diagnosis {
            Some(make) => Some(make(&spec)?),
            None => None,
        };
        Ok(Collector {
            vehicle,
            motors,
            motor_names,
            diagnosis,
            recorder,
            kept: None,
            error: None,
        })
    }

    /// From now on keeps full-rate copies of the run in [`Collector::kept`]: the vehicle log
    /// and trace, the motor traces at the trace's rate, and (if `motor_logs`) the motor logs at
    /// every sample.
    pub fn keep_in_memory(&mut self, scenario: &Scenario, motor_logs: bool) {
        let rates = scenario.rates;
        let vehicle_rows = (scenario.duration * rates.vehicle).ceil() as u64 + 1;
        let motor_rows = (scenario.duration * rates.motor_control).ceil() as u64 + 1;
        let vehicle = scenario.kind == ScenarioKind::Vehicle;
        let stride = if vehicle {
            u64::from(rates.motor_steps_per_vehicle_sample())
        } else {
            1
        };
        let n = self.motor_names.len();
        self.kept = Some(Kept {
            vehicle: vehicle.then(|| Table::in_memory(VEHICLE_COLUMNS.to_vec(), vehicle_rows, 1)),
            motors: if motor_logs {
                (0..n)
                    .map(|_| Table::in_memory(MOTOR_COLUMNS.to_vec(), motor_rows, 1))
                    .collect()
            } else {
                Vec::new()
            },
            vehicle_truth: vehicle
                .then(|| Table::in_memory(VEHICLE_TRACE.to_vec(), vehicle_rows, 1)),
            motor_truth: (0..n)
                .map(|_| Table::in_memory(MOTOR_TRACE.to_vec(), motor_rows, stride))
                .collect(),
        });
    }

    fn keep(&mut self, r: Result<()>) -> ControlFlow<()> {
        keep_error(&mut self.error, r)
    }

    /// The first error a callback met (it then stopped the run), if any.
    pub fn take_error(&mut self) -> Result<()> {
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Flushes every file; returns the first write error of the run, if any.
    pub fn finish(&mut self) -> Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if let Some(v) = &mut self.vehicle {
            v.finish()?;
        }
        for m in &mut self.motors {
            m.finish()?;
        }
        if let Some(r) = self.recorder.take() {
            r.finish()?;
        }
        Ok(())
    }

    fn vehicle_row(&mut self, s: &VehicleSample, tr: &VehicleTrace) -> Result<()> {
        let st = &tr.state;
        let q = tr.torque_delivered;
        let row: [f64; 51] = [
            s.t,
            st.vx,
            st.vy,
            st.yaw_rate,
            st.ax,
            st.ay,
            st.x,
            st.y,
            st.psi,
            tr.steer, //
            st.omega[0],
            st.omega[1],
            st.omega[2],
            st.omega[3], //
            st.kappa[0],
            st.kappa[1],
            st.kappa[2],
            st.kappa[3], //
            st.alpha[0],
            st.alpha[1],
            st.alpha[2],
            st.alpha[3], //
            st.fx[0],
            st.fx[1],
            st.fx[2],
            st.fx[3], //
            st.fy[0],
            st.fy[1],
            st.fy[2],
            st.fy[3], //
            st.fz[0],
            st.fz[1],
            st.fz[2],
            st.fz[3], //
            s.torque_cmd[0],
            q[0],
            q[1],
            q[2],
            q[3], //
            s.ax,
            s.ay,
            s.yaw_rate,
            s.vx,
            s.vx_gps,
            s.steer, //
            s.omega[0],
            s.omega[1],
            s.omega[2],
            s.omega[3], //
            st.vx * 3.6,
            s.vx * 3.6,
        ];
        if let Some(v) = &mut self.vehicle {
            v.push(&row)?;
        }
        if let Some(r) = &mut self.recorder {
            r.vehicle(s)?;
        }
        if let Some(k) = &mut self.kept {
            if let Some(v) = &mut k.vehicle {
                v.push(&vehicle_row(s))?;
            }
            if let Some(v) = &mut k.vehicle_truth {
                v.push(&row)?;
            }
        }
        if let Some(d) = &mut self.diagnosis {
            d.vehicle_sample(s)?;
        }
        Ok(())
    }

    fn motor_row(&mut self, motor: MotorId, s: &MotorSample, tr: &MotorTrace) -> Result<()> {
        let i = motor_slot(motor);
        let row = motor_trace_row(s, tr);
        if let Some(m) = self.motors.get_mut(i) {
            m.push(&row)?;
        }
        if let Some(r) = &mut self.recorder {
            r.motor(i, s)?;
        }
        if let Some(k) = &mut self.kept {
            if let Some(m) = k.motors.get_mut(i) {
                m.push(&motor_row(s))?;
            }
            if let Some(m) = k.motor_truth.get_mut(i) {
                m.push(&row)?;
            }
        }
        if let Some(d) = &mut self.diagnosis {
            d.motor_sample(motor, s)?;
        }
        Ok(())
    }
}

/// The slot of `motor` in [`Collector::motors`] (and in the diagnosis' low-level traces).
pub fn motor_slot(motor: MotorId) -> usize {
    match motor {
        MotorId::Wheel(w) => w.index(),
        MotorId::Bench => 0,
    }
}

/// One row of a motor trace ([`MOTOR_TRACE`]) from a sample and the drive's truth.
pub fn motor_trace_row(s: &MotorSample, tr: &MotorTrace) -> [f64; 18] {
    let d = &tr.drive;
    [
        s.t,
        tr.ia,
        tr.ib,
        tr.theta_e,
        tr.omega_mech,
        d.id,
        d.iq,
        d.id_ref,
        d.iq_ref,
        d.te,
        d.shaft_torque,
        d.vd,
        d.vq, //
        s.ia,
        s.ib,
        s.theta,
        s.omega_r,
        -tr.ia - tr.ib,
    ]
}

impl Observer for Collector {
    fn vehicle(&mut self, sample: &VehicleSample, truth: &VehicleTrace) -> ControlFlow<()> {
        let r = self.vehicle_row(sample, truth);
        self.keep(r)
    }

    fn motor(
        &mut self,
        motor: MotorId,
        sample: &MotorSample,
        truth: &MotorTrace,
    ) -> ControlFlow<()> {
        let r = self.motor_row(motor, sample, truth);
        self.keep(r)
    }
}

/// An observer callback's result as the run loop's answer: an error is kept in `slot` and
/// stops the run. (Generic, so that it inlines into the observers of other crates.)
pub fn keep_error<E>(slot: &mut Option<E>, r: Result<(), E>) -> ControlFlow<()> {
    match r {
        Ok(()) => ControlFlow::Continue(()),
        Err(e) => {
            *slot = Some(e);
            ControlFlow::Break(())
        }
    }
}
