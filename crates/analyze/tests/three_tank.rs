//! The three-tank example of faultdiagnosistoolbox's documentation ("Basic Usage": 12
//! equations, unknowns p1-p3, q0-q3, dp1-dp3, sensors y1 = p1, y2 = q2, y3 = q0, six faults),
//! whose results the documentation states: 6 MSO sets; fT1, fT2 and fV1 uniquely isolable,
//! fT3, fV2 and fV3 detectable but not isolable from each other.

use wheeldiag_analyze::isolability::of_model;
use wheeldiag_analyze::mso::mso_sets;
use wheeldiag_analyze::set::Set;
use wheeldiag_analyze::structure::{dm, redundancy};

// Unknowns: p1 p2 p3 q0 q1 q2 q3 dp1 dp2 dp3 = 0..10.
const P1: usize = 0;
const P2: usize = 1;
const P3: usize = 2;
const Q0: usize = 3;
const Q1: usize = 4;
const Q2: usize = 5;
const Q3: usize = 6;
const DP1: usize = 7;
const DP2: usize = 8;
const DP3: usize = 9;

fn rows() -> Vec<Set> {
    [
        &[Q1, P1, P2][..], // e1: q1 = (p1 - p2)/Rv1 + fV1
        &[Q2, P2, P3],     // e2: fV2
        &[Q3, P3],         // e3: fV3
        &[DP1, Q0, Q1],    // e4: fT1
        &[DP2, Q1, Q2],    // e5: fT2
        &[DP3, Q2, Q3],    // e6: fT3
        &[P1],             // e7: y1 = p1
        &[Q2],             // e8: y2 = q2
        &[Q0],             // e9: y3 = q0
        &[DP1, P1],        // e10: dp1 = d p1/dt
        &[DP2, P2],        // e11
        &[DP3, P3],        // e12
    ]
    .iter()
    .map(|r| Set::of(r.iter().copied()))
    .collect()
}

/// Faults fV1, fV2, fV3, fT1, fT2, fT3 enter e1..e6.
const FAULT_EQUATIONS: [usize; 6] = [0, 1, 2, 3, 4, 5];

#[test]
fn three_tank_has_six_mso_sets_and_redundancy_two() {
    let r = rows();
    let all = Set::first(12);
    assert_eq!(redundancy(&r, &all), 2);
    let d = dm(&r, &all);
    assert!(d.minus.is_empty() && d.zero.is_empty());
    let msos = mso_sets(&r, &all, 100).unwrap();
    assert_eq!(msos.len(), 6);
    // Each MSO set has redundancy one and none contains another.
    for m in &msos {
        assert_eq!(redundancy(&r, m), 1);
        assert!(!msos.iter().any(|o| o != m && o.is_subset(m)));
    }
}

#[test]
fn three_tank_isolability_is_the_documented_one() {
    let im = of_model(&rows(), &Set::first(12), &FAULT_EQUATIONS);
    assert_eq!(im.detectable, 0b11_1111);
    let (fv1, fv2, fv3, ft1, ft2, ft3) = (0, 1, 2, 3, 4, 5);
    for f in [ft1, ft2, fv1] {
        for g in 0..6 {
            if f != g {
                assert!(im.isolable(f, g), "{f} from {g}");
            }
        }
    }
    for f in [ft3, fv2, fv3] {
        for g in [ft3, fv2, fv3] {
            if f != g {
                assert!(!im.isolable(f, g), "{f} from {g}");
            }
        }
    }
}
