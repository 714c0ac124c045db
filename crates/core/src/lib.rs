//! # wheeldiag-core
//!
//! The diagnoser of wheeldiag and the vocabulary every other part shares, written to run on a
//! vehicle controller: `#![no_std]`, no heap, fixed cost per step, no panics.
//!
//! Module map (equation numbers are those of the seed paper, see `shared/seed/ERRATA.md`):
//!
//! - [`id`]: wheel ids, fault targets and kinds, parsed from and printed as the strings of
//!   `spec/scenario.md` and `spec/diagnosis-output.md`;
//! - [`sample`]: the measurement samples the diagnoser reads ([`sample::VehicleSample`] at the
//!   vehicle rate, [`sample::MotorSample`] at the motor-control rate). Live simulation and replay
//!   of a recording both hand the diagnoser these types and nothing else. A channel beyond
//!   [`sample::MAX_MAGNITUDE`] is missing, as `NaN` is; a non-finite sample time is the last
//!   finite one (`tests/props_*.rs`: property tests of the step functions on any sample
//!   sequence);
//! - [`math`]: pure math that plant and diagnoser may share: Clarke/Park transforms (eqs. 31-32),
//!   first-order filters, angle wrapping.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod id;
pub mod math;
pub mod sample;

pub use id::{FaultKind, FaultTarget, MotorId, ParseIdError, Wheel};
pub use sample::{MotorSample, VehicleSample};
pub mod highlevel;
pub mod integrated;
pub mod isolation;
pub mod lowlevel;
pub mod motor;
pub mod residual;
pub mod threshold;
pub mod vehicle;
