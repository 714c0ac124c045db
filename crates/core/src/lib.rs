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
//!   first-order filters, angle wrapping;
//! - [`vehicle`], [`motor`]: the diagnoser's models of the car (eqs. 1-9) and of an IPMSM
//!   (eqs. 30-41);
//! - [`plausibility`]: range, rate and flatline checks of every sensor channel in front of the
//!   residuals; what they find becomes its sensor's event through the same debounce;
//! - [`residual`]: r1-r12 (eqs. 10-29) and what they learn (k_x, offsets, radii, mass);
//! - [`threshold`]: the adaptive thresholds (section 2.7) and their generalised drivers;
//! - [`sequential`]: the CUSUM on `|r| / th` beside the thresholds;
//! - [`isolation`]: Table 2's matrix, matching and the debounced events;
//! - [`highlevel`], [`lowlevel`]: the two diagnosers (sections 2 and 3);
//! - [`integrated`]: Table 6, the decision of both levels together;
//! - [`dem`]: the event memory: AUTOSAR DEM / ISO 14229-1 DTC status bytes per operation
//!   cycle (pending, confirmed, healing, aging) from the debounced test results.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod id;
pub mod math;
pub mod sample;

pub use id::{FaultKind, FaultTarget, MotorId, ParseIdError, Wheel};
pub use sample::{MotorSample, VehicleSample};
pub mod dem;
pub mod highlevel;
pub mod integrated;
pub mod isolation;
pub mod lowlevel;
pub mod motor;
pub mod plausibility;
pub mod residual;
pub mod sequential;
pub mod threshold;
pub mod vehicle;
