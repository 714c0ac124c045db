//! Measurement logs of `spec/channels.md` (`simulate --record`): `vehicle.csv`, `motor_W.csv`
//! per wheel (or `motor_bench.csv`) and `meta.toml`. A missing sample (NaN) is an empty field.
//! Numbers are written in Rust's shortest round-trip form, so a replay reads back the exact
//! values the live diagnoser saw.

use crate::csvlog::CsvLog;
use anyhow::{Context, Result};
use std::path::Path;
use wheeldiag_core::{MotorSample, VehicleSample};

/// Vehicle log columns, in order.
pub const VEHICLE_COLUMNS: [&str; 15] = [
    "t",
    "ax",
    "ay",
    "yaw_rate",
    "vx",
    "vx_gps",
    "steer",
    "omega_fl",
    "omega_fr",
    "omega_rl",
    "omega_rr",
    "torque_cmd_fl",
    "torque_cmd_fr",
    "torque_cmd_rl",
    "torque_cmd_rr",
];

/// Motor log columns, in order.
pub const MOTOR_COLUMNS: [&str; 7] = ["t", "ia", "ib", "theta", "omega_r", "vd", "vq"];

/// Writes a recording folder's logs.
pub struct CsvRecorder {
    vehicle: Option<CsvLog>,
    motors: Vec<(String, CsvLog)>,
}

impl CsvRecorder {
    /// Opens the logs in `dir`: `vehicle.csv` if `vehicle`, and `motor_NAME.csv` for each motor
    /// name (`fl`, ..., or `bench`).
    pub fn create(dir: &Path, vehicle: bool, motors: &[&str]) -> Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let vehicle = if vehicle {
            Some(CsvLog::create(&dir.join("vehicle.csv"), &VEHICLE_COLUMNS)?)
        } else {
            None
        };
        let motors = motors
            .iter()
            .map(|m| {
                Ok((
                    m.to_string(),
                    CsvLog::create(&dir.join(format!("motor_{m}.csv")), &MOTOR_COLUMNS)?,
                ))
            })
            .collect::<Result<_>>()?;
        Ok(CsvRecorder { vehicle, motors })
    }

    /// Appends one vehicle sample.
    pub fn vehicle(&mut self, s: &VehicleSample) -> Result<()> {
        if let Some(log) = &mut self.vehicle {
            let o = s.omega;
            let c = s.torque_cmd;
            log.row(&[
                s.t, s.ax, s.ay, s.yaw_rate, s.vx, s.vx_gps, s.steer, o[0], o[1], o[2], o[3], c[0],
                c[1], c[2], c[3],
            ])?;
        }
        Ok(())
    }

    /// Appends one sample of motor number `index` (in the order given to [`create`]).
    ///
    /// [`create`]: CsvRecorder::create
    pub fn motor(&mut self, index: usize, s: &MotorSample) -> Result<()> {
        if let Some((_, log)) = self.motors.get_mut(index) {
            log.row(&[s.t, s.ia, s.ib, s.theta, s.omega_r, s.vd, s.vq])?;
        }
        Ok(())
    }

    /// Flushes every file.
    pub fn finish(self) -> Result<()> {
        if let Some(v) = self.vehicle {
            v.finish()?;
        }
        for (_, m) in self.motors {
            m.finish()?;
        }
        Ok(())
    }
}
