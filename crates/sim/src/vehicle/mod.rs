//! The vehicle plant: planar body with load-transfer dynamics, Pacejka tires, wheel dynamics.
