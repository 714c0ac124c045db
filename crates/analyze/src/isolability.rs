//! Structural detectability and single-fault isolability, of a model and of a set of tests.
//!
//! Of a model (M. Krysander and E. Frisk, "Sensor placement for fault diagnosis", IEEE Trans.
//! SMC-A 38(6), 2008; E. Frisk et al., "Diagnosability analysis considering causal
//! interpretations for differential constraints", IEEE Trans. SMC-A 42(5), 2012, mixed
//! causality): fault `f_i` is detectable when its equation `e_i` lies in the over-determined
//! part `M+`; it is isolable from `f_j` when `e_i` lies in `(M \ {e_j})+`, i.e. some test that
//! does not use `f_j`'s equation is sensitive to `f_i`. This is what faultdiagnosistoolbox's
//! `DetectabilityAnalysis` and `IsolabilityAnalysis` compute.
//!
//! Of a set of tests with known fault signatures (`IsolabilityAnalysisFSM` there): `f_i` is
//! isolable from `f_j` when some test is sensitive to `f_i` and not to `f_j`.
//!
//! Faults are indices `0..n` (n ≤ 32); a row is a mask of faults.

use crate::set::Set;
use crate::structure::plus;

/// An isolability matrix: `rows[i]` has bit `j` set when fault `i` is isolable from fault `j`
/// (this crate's convention: 1 = isolable; faultdiagnosistoolbox's matrices use 1 = not
/// isolable).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Isolability {
    /// Number of faults.
    pub n: usize,
    /// The detectable faults.
    pub detectable: u32,
    /// Row `i`: the faults that fault `i` is isolable from.
    pub rows: Vec<u32>,
}

/// How many ordered pairs are isolable both ways, one way only, or neither.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize)]
pub struct PairCounts {
    /// Unordered pairs isolable in both directions.
    pub both: usize,
    /// Unordered pairs isolable in one direction only (the one-way ordered pairs).
    pub one_way: usize,
    /// Unordered pairs isolable in neither direction.
    pub neither: usize,
}

impl Isolability {
    /// Whether fault `i` is isolable from fault `j`.
    pub fn isolable(&self, i: usize, j: usize) -> bool {
        self.rows.get(i).is_some_and(|r| r & (1 << j) != 0)
    }

    /// The ordered pairs `(i, j)`, `i ≠ j`, with `i` not isolable from `j`.
    pub fn not_isolable(&self) -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        for i in 0..self.n {
            for j in 0..self.n {
                if i != j && !self.isolable(i, j) {
                    v.push((i, j));
                }
            }
        }
        v
    }

    /// Pair counts.
    pub fn counts(&self) -> PairCounts {
        let mut c = PairCounts::default();
        for i in 0..self.n {
            for j in 0..i {
                match (self.isolable(i, j), self.isolable(j, i)) {
                    (true, true) => c.both += 1,
                    (false, false) => c.neither += 1,
                    _ => c.one_way += 1,
                }
            }
        }
        c
    }

    /// Whether every pair is isolable both ways and every fault detectable.
    pub fn complete(&self) -> bool {
        let all = if self.n >= 32 {
            u32::MAX
        } else {
            (1 << self.n) - 1
        };
        self.detectable == all && (0..self.n).all(|i| self.rows[i] | (1 << i) == all)
    }
}

/// Structural isolability of the equations `active` of a model whose fault `f` enters
/// equation `fault_equation[f]` (rows = the unknowns of each equation).
pub fn of_model(rows: &[Set], active: &Set, fault_equation: &[usize]) -> Isolability {
    let n = fault_equation.len();
    let faults_in = |s: &Set| {
        fault_equation
            .iter()
            .enumerate()
            .filter(|(_, e)| s.contains(**e))
            .fold(0u32, |m, (f, _)| m | (1 << f))
    };
    let detectable = faults_in(&plus(rows, active));
    let mut out = vec![0u32; n];
    for (j, ej) in fault_equation.iter().enumerate() {
        let mut without = *active;
        without.remove(*ej);
        let seen = faults_in(&plus(rows, &without)) & !(1 << j);
        for (i, r) in out.iter_mut().enumerate() {
            if seen & (1 << i) != 0 {
                *r |= 1 << j;
            }
        }
    }
    Isolability {
        n,
        detectable,
        rows: out,
    }
}

/// Isolability of tests with fault signatures `signatures` (bit f: the test is sensitive to
/// fault f) for `n` faults.
pub fn of_signatures(signatures: &[u32], n: usize) -> Isolability {
    let mut rows = vec![0u32; n];
    let mut detectable = 0;
    for s in signatures {
        detectable |= s;
        for (i, r) in rows.iter_mut().enumerate() {
            if s & (1 << i) != 0 {
                *r |= !s;
            }
        }
    }
    let all = if n >= 32 { u32::MAX } else { (1u32 << n) - 1 };
    for (i, r) in rows.iter_mut().enumerate() {
        *r &= all & !(1 << i);
    }
    Isolability {
        n,
        detectable: detectable & all,
        rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signatures_give_one_way_pairs_for_nested_columns() {
        // f0 ⊂ f1 (f0's tests all see f1), f2 alone.
        let sigs = [0b011, 0b010, 0b100];
        let im = of_signatures(&sigs, 3);
        assert!(!im.isolable(0, 1) && im.isolable(1, 0));
        assert!(im.isolable(2, 0) && im.isolable(0, 2));
        assert_eq!(
            im.counts(),
            PairCounts {
                both: 2,
                one_way: 1,
                neither: 0
            }
        );
        assert_eq!(im.not_isolable(), [(0, 1)]);
        assert_eq!(im.detectable, 0b111);
        assert!(!im.complete());
        assert!(of_signatures(&[0b01, 0b10], 2).complete());
    }

    #[test]
    fn model_isolability_by_removing_the_fault_equation() {
        // x0 measured by e0 (f0) and e1 (f1); e2 (f2): x0 measured a third time.
        let rows: Vec<Set> = vec![Set::of([0]), Set::of([0]), Set::of([0])];
        let im = of_model(&rows, &Set::first(3), &[0, 1, 2]);
        assert!(im.complete());
        // Two sensors only: f0 and f1 detectable, not isolable from each other.
        let im = of_model(&rows, &Set::of([0, 1]), &[0, 1, 2]);
        assert_eq!(im.detectable, 0b011);
        assert!(!im.isolable(0, 1) && !im.isolable(1, 0));
    }
}
