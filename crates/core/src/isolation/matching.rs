//! Isolation: matching the pattern of residuals over threshold against the columns of a
//! [`SignatureMatrix`].
//!
//! A fault need not raise its whole column at once (ERRATA, section 4), so exact column
//! matching is not enough. With `F` the residuals over threshold and `E` the evaluable ones
//! (both restricted to `E`):
//!
//! 1. `F` empty: no fault.
//! 2. Candidates: the columns `c` with `F ⊆ c` (they explain every residual over threshold).
//!    Of those, the best leave the fewest residuals unexplained, `|c ∩ E \ F|` (column
//!    residuals that are evaluable and below threshold; a residual that cannot be evaluated
//!    counts for no column). One best column: isolated. Several: `Unknown` with them as
//!    candidates, never a guess.
//! 3. No column contains `F` (simultaneous faults, or a pattern the matrix does not know):
//!    `Unknown` with the columns that explain most of `F` as candidates.
//!
//! For a full column this is exact matching; for the motor-torque column of wheel i it is
//! eq. (44): `r_i`, `r_{8+i}` over threshold and all others below is matched by the torque
//! column with nothing unexplained, while the wheel-speed column of wheel i would leave the
//! other three of r1-r4 unexplained.

use super::matrix::SignatureMatrix;
use crate::id::FaultTarget;

/// The isolation decision of one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Isolation {
    /// No evaluable residual over its threshold.
    #[default]
    NoFault,
    /// One column fits best.
    Isolated {
        /// Column index into the matrix.
        column: u8,
        /// The column's target.
        target: FaultTarget,
    },
    /// Several columns fit equally well, or none explains the pattern.
    Unknown {
        /// The candidate columns (bit c = column c).
        candidates: u16,
    },
}

/// Isolates the pattern `over` (bit j = r_{j+1} over threshold) given the evaluable residuals.
pub fn isolate(m: &SignatureMatrix, over: u16, evaluable: u16) -> Isolation {
    let fired = over & evaluable;
    if fired == 0 {
        return Isolation::NoFault;
    }
    let mut best = u32::MAX;
    let mut candidates = 0u16;
    for (c, col) in m.columns.iter().enumerate() {
        if fired & !col != 0 {
            continue;
        }
        let unexplained = (col & evaluable & !fired).count_ones();
        if unexplained < best {
            best = unexplained;
            candidates = 1 << c;
        } else if unexplained == best {
            candidates |= 1 << c;
        }
    }
    if candidates == 0 {
        // No column explains everything: those that explain most.
        let mut most = 0u32;
        for (c, col) in m.columns.iter().enumerate() {
            let n = (col & fired).count_ones();
            if n > most {
                most = n;
                candidates = 1 << c;
            } else if n == most && n > 0 {
                candidates |= 1 << c;
            }
        }
        return Isolation::Unknown { candidates };
    }
    if candidates.count_ones() == 1 {
        let c = candidates.trailing_zeros() as usize;
        if let Some(t) = m.targets.get(c) {
            return Isolation::Isolated {
                column: c as u8,
                target: *t,
            };
        }
    }
    Isolation::Unknown { candidates }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::id::{MotorId, Wheel};
    use crate::isolation::matrix::{COLUMNS, TABLE2};
    use crate::residual::{ALL, R1_R4, bit};

    #[test]
    fn every_full_column_isolates_its_target_exactly() {
        for (c, (col, t)) in TABLE2.columns.iter().zip(&TABLE2.targets).enumerate() {
            assert_eq!(
                isolate(&TABLE2, *col, ALL),
                Isolation::Isolated {
                    column: c as u8,
                    target: *t
                },
                "{t}"
            );
        }
    }

    #[test]
    fn the_columns_are_distinct() {
        for a in 0..COLUMNS {
            for b in 0..a {
                assert_ne!(TABLE2.columns[a], TABLE2.columns[b]);
            }
        }
    }

    #[test]
    fn motor_torque_versus_wheel_speed() {
        let rr = Wheel::Rr;
        // Eq. (44): r4 and r12 alone is the RR drive torque.
        let d = isolate(&TABLE2, bit(4) | bit(12), ALL);
        assert_eq!(
            d,
            Isolation::Isolated {
                column: 13,
                target: FaultTarget::MotorTorque(MotorId::Wheel(rr))
            }
        );
        // With the other wheel residuals as well it is the RR wheel-speed sensor.
        let d = isolate(&TABLE2, R1_R4 | bit(12), ALL);
        assert_eq!(
            d,
            Isolation::Isolated {
                column: 9,
                target: FaultTarget::WheelSpeed(rr)
            }
        );
        // Part of the wheel-speed column (r2 missing): still the wheel speed (1 unexplained)
        // rather than a_x, a_y (6 unexplained each).
        let d = isolate(&TABLE2, bit(1) | bit(3) | bit(4) | bit(12), ALL);
        assert_eq!(
            d,
            Isolation::Isolated {
                column: 9,
                target: FaultTarget::WheelSpeed(rr)
            }
        );
    }

    #[test]
    fn partial_patterns_resolve_to_the_best_column_or_unknown_on_a_tie() {
        // A lateral-acceleration offset while driving straight: r7 and r9-r12 but r1-r4 below.
        // a_y leaves r1-r4 unexplained (4); v_x leaves r1-r6, r8 (7); yaw rate r1-r6 (6).
        let d = isolate(&TABLE2, bit(7) | crate::residual::R9_R12, ALL);
        assert_eq!(
            d,
            Isolation::Isolated {
                column: 1,
                target: FaultTarget::Ay
            }
        );
        // r8 alone with r1-r7, r9-r12 not evaluable (standstill): v_x and v_x,GPS tie.
        let d = isolate(&TABLE2, bit(8), bit(8));
        assert_eq!(
            d,
            Isolation::Unknown {
                candidates: (1 << 2) | (1 << 3)
            }
        );
        // r6 and r7 but not r5: a_x? no (r7); steering leaves r5 (1), yaw rate leaves 9.
        let d = isolate(&TABLE2, bit(6) | bit(7), ALL);
        assert_eq!(
            d,
            Isolation::Isolated {
                column: 5,
                target: FaultTarget::Steer
            }
        );
        // A non-evaluable residual is not unexplained: r1 and r9 with r2-r4 not evaluable
        // ties the FL torque and the FL wheel speed.
        let eval = ALL & !(bit(2) | bit(3) | bit(4));
        let d = isolate(&TABLE2, bit(1) | bit(9), eval);
        assert_eq!(
            d,
            Isolation::Unknown {
                candidates: (1 << 6) | (1 << 10)
            }
        );
        let names: std::vec::Vec<_> = match d {
            Isolation::Unknown { candidates } => TABLE2.targets_of(candidates).collect(),
            _ => unreachable!(),
        };
        assert_eq!(names.len(), 2);
    }

    #[test]
    fn no_fault_and_unexplainable_patterns() {
        assert_eq!(isolate(&TABLE2, 0, ALL), Isolation::NoFault);
        // Over threshold but not evaluable counts for nothing.
        assert_eq!(isolate(&TABLE2, bit(8), ALL & !bit(8)), Isolation::NoFault);
        // A matrix without the all-residual column: r8 and r9 together fit no column.
        let mut m = TABLE2;
        m.columns[2] = 0;
        let d = isolate(&m, bit(8) | bit(9), ALL);
        // GPS explains r8, the FL wheel speed and torque explain r9, a_x, a_y, yaw r9: tie at 1.
        match d {
            Isolation::Unknown { candidates } => {
                assert!(candidates & (1 << 3) != 0 && candidates & (1 << 10) != 0)
            }
            other => panic!("{other:?}"),
        }
    }

    extern crate std;
}
