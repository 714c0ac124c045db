//! The diagnoser's model of one IPMSM drive (seed paper section 3.1): the d-q voltage equations
//! (eq. 30) in the state-space form of eq. (37), discretised for one control step, and the
//! average dead-time error of the voltage-source inverter that feeds it.
//!
//! Only nominal parameters enter ([`MotorModel`]); the plant of the test bench deviates from them
//! (resistance, flux linkage), which is the model error the low-level thresholds must cover.

pub mod discrete;
pub mod inverter;
pub mod params;

pub use discrete::DqModel;
pub use inverter::DeadTime;
pub use params::MotorModel;
