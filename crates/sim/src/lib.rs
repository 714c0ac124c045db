//! # wheeldiag-sim
//!
//! The test bench that replaces the seed paper's CarSim + Simulink: scenario files
//! (`spec/scenario.md`), parameter presets, a vehicle plant of higher fidelity than the
//! diagnoser's models, four field-oriented-controlled IPMSM drives, sensors and fault injection,
//! and the multi-rate run loop that feeds the diagnoser [`wheeldiag_core::VehicleSample`] and
//! [`wheeldiag_core::MotorSample`].

mod bench_run;
pub mod drive;
pub mod driver;
pub mod fault;
pub mod nominal;
pub mod preset;
pub mod run;
pub mod scenario;
pub mod sensor;
pub mod setup;
pub mod tomlde;
pub mod vehicle;
