//! The diagnoser's own vehicle models (seed paper section 2): the planar two-track model
//! (eqs. 1-3), the tanh tire (eqs. 4-5), slips and slip angles (eqs. 6-7), static weight
//! transfer (eq. 8), wheel dynamics (eq. 9) and the linear bicycle model (eq. 20). They run on
//! nominal parameters ([`VehicleModelParams`]), never on the plant's true ones.

pub mod bicycle;
pub mod load;
pub mod params;
pub mod slip;
pub mod tire;
pub mod two_track;
pub mod wheel;

pub use bicycle::{Bicycle, BicycleCoefficients};
pub use params::VehicleModelParams;
pub use tire::TanhTire;
