//! Measurement logs of `spec/channels.md` (`simulate --record`): `vehicle.EXT`, `motor_W.EXT`
//! per wheel (or `motor_bench.EXT`) and `meta.toml`, in any format of [`wheeldiag_logs`].
//! Values are written exactly, so a replay reads back the very samples the live diagnoser saw.

use crate::{ErrorKind, Result};
use std::path::Path;
use wheeldiag_core::{MotorSample, VehicleSample};
use wheeldiag_logs::{self as log, Format, RowSink};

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

/// Writes a recording folder's logs in one format.
pub struct Recorder {
    vehicle: Option<Box<dyn RowSink>>,
    motors: Vec<Box<dyn RowSink>>,
}

impl Recorder {
    /// Opens the logs in `dir`: `vehicle.EXT` if `vehicle`, and `motor_NAME.EXT` for each motor
    /// name (`fl`, ..., or `bench`).
    pub fn create(dir: &Path, format: Format, vehicle: bool, motors: &[&str]) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|source| ErrorKind::File {
            action: "create",
            path: dir.to_path_buf(),
            source,
        })?;
        let ext = format.extension();
        let vehicle = if vehicle {
            Some(log::create(
                &dir.join(format!("vehicle.{ext}")),
                &VEHICLE_COLUMNS,
            )?)
        } else {
            None
        };
        let motors = motors
            .iter()
            .map(|m| log::create(&dir.join(format!("motor_{m}.{ext}")), &MOTOR_COLUMNS))
            .collect::<Result<_, _>>()?;
        Ok(Recorder { vehicle, motors })
    }

    /// Appends one vehicle sample.
    pub fn vehicle(&mut self, s: &VehicleSample) -> Result<()> {
        if let Some(log) = &mut self.vehicle {
            log.write_row(&vehicle_row(s))?;
        }
        Ok(())
    }

    /// Appends one sample of motor number `index` (in the order given to [`Recorder::create`]).
    pub fn motor(&mut self, index: usize, s: &MotorSample) -> Result<()> {
        if let Some(log) = self.motors.get_mut(index) {
            log.write_row(&motor_row(s))?;
        }
        Ok(())
    }

    /// Flushes every file.
    pub fn finish(self) -> Result<()> {
        if let Some(v) = self.vehicle {
            v.finish()?;
        }
        for m in self.motors {
            m.finish()?;
        }
        Ok(())
    }
}

/// A vehicle sample as a row of [`VEHICLE_COLUMNS`].
pub fn vehicle_row(s: &VehicleSample) -> [f64; 15] {
    let (o, c) = (s.omega, s.torque_cmd);
    [
        s.t, s.ax, s.ay, s.yaw_rate, s.vx, s.vx_gps, s.steer, o[0], o[1], o[2], o[3], c[0], c[1],
        c[2], c[3],
    ]
}

/// A motor sample as a row of [`MOTOR_COLUMNS`].
pub fn motor_row(s: &MotorSample) -> [f64; 7] {
    [s.t, s.ia, s.ib, s.theta, s.omega_r, s.vd, s.vq]
}
