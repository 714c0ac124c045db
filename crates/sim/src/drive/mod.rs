//! Four in-wheel IPMSM drives under field-oriented control (seed paper eqs. 30-32), and one
//! motor on a dynamometer bench.
//!
//! - [`params`]: [`MotorParams`], deserialised from the `[motor]` presets (Tables 4 and 5 plus
//!   ratings, tuning, inverter and the plant's deviations from the nominal motor);
//! - [`ipmsm`]: the plant, eq. (30), integrated exactly over a control step;
//! - [`reference`]: torque → current references (MTPA or `i_d = 0`, limits, field weakening);
//! - [`current_control`]: d-q PI current loops with decoupling and anti-windup;
//! - [`inverter`]: average-value inverter with dead time;
//! - [`drive`](mod@drive): [`Drive`], all of it at the motor-control rate;
//! - [`bench`]: [`Bench`], torque or speed control on a dynamometer.
//!
//! Park/Clarke transforms are those of `wheeldiag_core::math::park` (q-on-a, eq. 31).

pub mod bench;
pub mod current_control;
// `drive::drive` is the drive itself; the folder holds its parts (the project's module plan).
#[allow(clippy::module_inception)]
pub mod drive;
pub mod inverter;
pub mod ipmsm;
pub mod params;
pub mod reference;

#[cfg(test)]
mod tests;

pub use bench::{Bench, BenchControl, BenchOutput};
pub use drive::{Drive, DriveError, DriveMeasurement, DriveOutput};
pub use params::{CurrentStrategy, MotorParams, ParamError};
