//! The fault signature matrix of seed paper Table 2, held as data, extended with the steering
//! angle column that the paper omits (ERRATA).
//!
//! Column `c` lists, as a residual mask (bit j = r_{j+1}), the residuals that a fault of
//! [`TABLE2`]`.targets[c]` moves. The columns follow the residual forms implemented in
//! [`crate::residual`]:
//!
//! | fault | residuals | why |
//! | --- | --- | --- |
//! | `sensor.ax` | r1-r4, r6, r9-r12 | `F_z` (eq. 8) in every wheel force; `k̂_x` numerator; eq. 22 |
//! | `sensor.ay` | r1-r4, r7, r9-r12 | `F_z` (eq. 8); eq. 23 |
//! | `sensor.vx` | r1-r12 | slips (eq. 6); eq. 20 speed; eqs. 22-24 |
//! | `sensor.vx_gps` | r8 | eq. 24 |
//! | `sensor.yaw_rate` | r1-r7, r9-r12 | wheel-centre speeds of eq. 6; eqs. 21-23 |
//! | `sensor.steer` | r5, r6, r7 | eq. 20 input (not in Table 2) |
//! | `sensor.wheel_speed.W` | r1-r4, r_{8+i} | own slip; the others through `k̂_x` (eq. 13) |
//! | `motor.W.torque` | r_i, r_{8+i} | `T_m` of eqs. 10, 26-29 only |
//!
//! The steering angle also enters r1-r4 through `cos δ` in eq. (12); a steering offset moves
//! that term only to second order (`1 − cos Δδ ≈ Δδ²/2`, 0.1 % at 0.05 rad), far below any
//! threshold, so the column leaves r1-r4 out: listing them would make the steering column a
//! subset of the yaw-rate one and let a yaw-rate fault that raises part of its column be taken
//! for a steering fault. A drive-torque column lies inside its wheel-speed sensor's column
//! (ERRATA; one-way isolable): the torque fault is isolated only while r1-r4 other than r_i stay
//! below threshold, which is eq. (44).

use crate::id::{FaultTarget, MotorId, Wheel};
use crate::residual::{R1_R4, R9_R12, bit};

/// Number of columns (fault targets) of the high-level matrix.
pub const COLUMNS: usize = 14;

/// A fault signature matrix: one residual mask per fault target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignatureMatrix {
    /// The target of each column.
    pub targets: [FaultTarget; COLUMNS],
    /// The residuals each column's fault moves (bit j = r_{j+1}).
    pub columns: [u16; COLUMNS],
}

const fn torque(w: Wheel) -> FaultTarget {
    FaultTarget::MotorTorque(MotorId::Wheel(w))
}

/// Seed paper Table 2 with the steering column (column order: a_x, a_y, v_x, v_x,GPS, ψ̇, δ,
/// wheel speeds FL..RR, drive torques FL..RR).
pub const TABLE2: SignatureMatrix = SignatureMatrix {
    targets: [
        FaultTarget::Ax,
        FaultTarget::Ay,
        FaultTarget::Vx,
        FaultTarget::VxGps,
        FaultTarget::YawRate,
        FaultTarget::Steer,
        FaultTarget::WheelSpeed(Wheel::Fl),
        FaultTarget::WheelSpeed(Wheel::Fr),
        FaultTarget::WheelSpeed(Wheel::Rl),
        FaultTarget::WheelSpeed(Wheel::Rr),
        torque(Wheel::Fl),
        torque(Wheel::Fr),
        torque(Wheel::Rl),
        torque(Wheel::Rr),
    ],
    columns: [
        R1_R4 | bit(6) | R9_R12,
        R1_R4 | bit(7) | R9_R12,
        crate::residual::ALL,
        bit(8),
        R1_R4 | bit(5) | bit(6) | bit(7) | R9_R12,
        bit(5) | bit(6) | bit(7),
        R1_R4 | bit(9),
        R1_R4 | bit(10),
        R1_R4 | bit(11),
        R1_R4 | bit(12),
        bit(1) | bit(9),
        bit(2) | bit(10),
        bit(3) | bit(11),
        bit(4) | bit(12),
    ],
};

impl SignatureMatrix {
    /// The column of `target`, if the matrix has one.
    pub fn column_of(&self, target: FaultTarget) -> Option<usize> {
        self.targets.iter().position(|t| *t == target)
    }

    /// The residual mask of `target` (0 if it has no column).
    pub fn signature(&self, target: FaultTarget) -> u16 {
        self.column_of(target)
            .and_then(|c| self.columns.get(c).copied())
            .unwrap_or(0)
    }

    /// The targets of a column mask (bit c = column c), in column order.
    pub fn targets_of(&self, mask: u16) -> impl Iterator<Item = FaultTarget> + '_ {
        self.targets
            .iter()
            .enumerate()
            .filter(move |(c, _)| mask & (1 << c) != 0)
            .map(|(_, t)| *t)
    }
}
