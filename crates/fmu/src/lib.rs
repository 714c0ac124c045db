//! # wheeldiag-fmu
//!
//! The diagnoser as FMI 2.0 and FMI 3.0 Co-Simulation FMUs (docs/fmu.md), in two units as it
//! is deployed:
//!
//! - **motor**: the low level of one drive ([`wheeldiag_core::lowlevel`]) at the motor-control
//!   rate: inputs `ia`, `ib`, `theta`, `omega_r`, `vd`, `vq`; outputs `r13`, `r14`, their
//!   thresholds, the flags `L1`, `L2` and the status of the `current_a`, `current_b` and
//!   `position` sensors;
//! - **vehicle**: the high level and the Table 6 integration
//!   ([`wheeldiag_core::integrated::Diagnoser`]) at the vehicle rate: inputs the vehicle
//!   channels and the four motor units' statuses; outputs `r1`-`r12`, their thresholds and a
//!   status per fault target.
//!
//! This crate is the binding layer only: the diagnosis is the core's.
//!
//! - [`layout`]: the variables of each unit (value references, types, causality);
//! - [`params`]: the parameters (the `[vehicle]`, `[motor]`, `[diagnosis]` values) and how
//!   they become the core's configurations; [`defaults`]: their defaults from `meta.toml` or
//!   the presets; [`units`]: their units;
//! - [`instance`]: one instance, FMI-version independent: state machine, sampling, diagnosis;
//! - [`ffi`]: the exported C functions of FMI 2.0 ([`ffi::fmi2`]) and FMI 3.0
//!   ([`ffi::fmi3`]), the only `unsafe` code;
//! - [`xml`]: modelDescription.xml; [`package`]: the `.fmu` archive ([`zip`]) and where the
//!   shared library comes from.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod defaults;
mod error;
#[allow(unsafe_code)]
pub mod ffi;
pub mod instance;
pub mod layout;
pub mod package;
pub mod params;
pub mod units;
pub mod xml;
pub mod zip;

pub use defaults::{Defaults, UnitKind};
pub use error::{Error, Result};
pub use xml::FmiVersion;
