//! The vehicle plant: planar body with load-transfer dynamics, Pacejka tires, wheel dynamics.
//!
//! Higher fidelity than the diagnoser's own models (seed paper eqs. 1-9), so that model error
//! is real: Magic Formula tires with combined slip and load sensitivity instead of `tanh`
//! (eqs. 4-5), transient slip through relaxation lengths, suspension-lagged load transfer with
//! unsprung masses instead of the static eq. (8), rolling resistance, aerodynamic drag and
//! compliance steer.
//!
//! - [`params`]: [`VehicleParams`] (a `[vehicle]` preset) and its validation;
//! - [`tire`]: the Magic Formula, [`MagicFormula`];
//! - [`load_transfer`]: wheel loads with pitch and roll dynamics;
//! - [`plant`]: [`VehiclePlant`], the integrated model, and its [`VehicleState`].

pub mod load_transfer;
pub mod params;
pub mod plant;
pub mod tire;

pub use params::{GRAVITY, ParamError, VehicleParams};
pub use plant::{VehiclePlant, VehicleState};
pub use tire::{LoadedTire, MagicFormula};
