//! Pure math that plant and diagnoser may share (DESIGN.md: transforms and filters hide no
//! model error).

pub mod angle;
pub mod filter;
pub mod park;
pub mod tanh;
pub mod trig;
