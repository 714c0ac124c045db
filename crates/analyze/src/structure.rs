//! Bipartite structure of a model (rows = equations, columns = unknown variables), maximum
//! matchings and the Dulmage-Mendelsohn decomposition.
//!
//! The Dulmage-Mendelsohn decomposition (A. L. Dulmage and N. S. Mendelsohn, "Coverings of
//! bipartite graphs", Canadian Journal of Mathematics 10, 1958) splits a structure, by any
//! maximum matching, into an under-determined part `M−` (the equations reached from an
//! unmatched variable by alternating paths), an over-determined part `M+` (the equations
//! reached from an unmatched equation) and the just-determined rest `M0`. For diagnosis
//! `M+` is what matters (M. Krysander, J. Åslund and M. Nyberg, "An efficient algorithm for
//! finding minimal overconstrained subsystems for model-based diagnosis", IEEE Trans. SMC-A
//! 38(1), 2008; M. Krysander and E. Frisk, "Sensor placement for fault diagnosis", IEEE Trans.
//! SMC-A 38(6), 2008): only its equations can be tested, so a fault is structurally detectable
//! exactly when its equation lies in `M+`, and its structural redundancy is
//! `φ(M) = |M+| − |vars(M+)|`.
//!
//! Matchings are found by augmenting paths (Kuhn's method); the models here have a few hundred
//! edges, so no asymptotically faster method is needed.

use crate::set::{CAPACITY, Set};

/// No partner in a [`Matching`].
pub const NONE: u16 = u16::MAX;

/// A matching of rows (indices into the structure) and variables.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Matching {
    /// The variable matched to each row, or [`NONE`].
    pub row: Vec<u16>,
    /// The row matched to each variable, or [`NONE`].
    pub var: Vec<u16>,
}

impl Matching {
    fn empty(rows: usize) -> Matching {
        Matching {
            row: vec![NONE; rows],
            var: vec![NONE; CAPACITY],
        }
    }

    /// Number of matched pairs.
    pub fn size(&self) -> usize {
        self.row.iter().filter(|v| **v != NONE).count()
    }
}

/// Tries to match row `r` by an augmenting path, rows restricted to `active`.
fn augment(rows: &[Set], active: &Set, m: &mut Matching, r: usize, seen: &mut Set) -> bool {
    let Some(vars) = rows.get(r) else {
        return false;
    };
    for v in vars.iter() {
        if seen.contains(v) {
            continue;
        }
        seen.insert(v);
        let partner = m.var[v];
        let free = partner == NONE;
        if free
            || (active.contains(partner as usize)
                && augment(rows, active, m, partner as usize, seen))
        {
            m.var[v] = r as u16;
            m.row[r] = v as u16;
            return true;
        }
    }
    false
}

/// A maximum matching of the rows in `active`.
pub fn maximum_matching(rows: &[Set], active: &Set) -> Matching {
    let mut m = Matching::empty(rows.len());
    for r in active.iter() {
        let mut seen = Set::EMPTY;
        augment(rows, active, &mut m, r, &mut seen);
    }
    m
}

/// The over-determined part of the rows in `active`, given a maximum matching `m` of them:
/// the rows reached from the unmatched rows by alternating paths (row → any of its variables →
/// the row matched to it), and their variables.
pub fn plus_with(rows: &[Set], active: &Set, m: &Matching) -> (Set, Set) {
    let mut seen_rows = Set::EMPTY;
    let mut seen_vars = Set::EMPTY;
    let mut stack: Vec<usize> = active.iter().filter(|r| m.row[*r] == NONE).collect();
    for r in &stack {
        seen_rows.insert(*r);
    }
    while let Some(r) = stack.pop() {
        let Some(vars) = rows.get(r) else { continue };
        for v in vars.iter() {
            if seen_vars.contains(v) {
                continue;
            }
            seen_vars.insert(v);
            let p = m.var[v];
            if p != NONE && active.contains(p as usize) && !seen_rows.contains(p as usize) {
                seen_rows.insert(p as usize);
                stack.push(p as usize);
            }
        }
    }
    (seen_rows, seen_vars)
}

/// The over-determined part `M+` of the rows in `active`.
pub fn plus(rows: &[Set], active: &Set) -> Set {
    let m = maximum_matching(rows, active);
    plus_with(rows, active, &m).0
}

/// Structural redundancy `φ = |M+| − |vars(M+)|` of the rows in `active`.
pub fn redundancy(rows: &[Set], active: &Set) -> usize {
    let m = maximum_matching(rows, active);
    let (p, v) = plus_with(rows, active, &m);
    p.len() - v.len()
}

/// The Dulmage-Mendelsohn decomposition of the rows in `active`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Dm {
    /// Rows of the under-determined part `M−`.
    pub minus: Set,
    /// Its variables.
    pub minus_vars: Set,
    /// Rows of the just-determined part `M0`.
    pub zero: Set,
    /// Its variables.
    pub zero_vars: Set,
    /// Rows of the over-determined part `M+`.
    pub plus: Set,
    /// Its variables.
    pub plus_vars: Set,
}

impl Dm {
    /// Structural redundancy of the model, `|M+| − |vars(M+)|`.
    pub fn redundancy(&self) -> usize {
        self.plus.len() - self.plus_vars.len()
    }
}

/// The Dulmage-Mendelsohn decomposition of the rows in `active`.
pub fn dm(rows: &[Set], active: &Set) -> Dm {
    let m = maximum_matching(rows, active);
    let (plus, plus_vars) = plus_with(rows, active, &m);
    let all_vars = active
        .iter()
        .filter_map(|r| rows.get(r))
        .fold(Set::EMPTY, |a, v| a.union(v));
    // Under-determined: from unmatched variables, variable → any active row containing it →
    // that row's matched variable.
    let mut minus = Set::EMPTY;
    let mut minus_vars = Set::EMPTY;
    let mut stack: Vec<usize> = all_vars.iter().filter(|v| m.var[*v] == NONE).collect();
    for v in &stack {
        minus_vars.insert(*v);
    }
    while let Some(v) = stack.pop() {
        for r in active.iter() {
            if minus.contains(r) || !rows.get(r).is_some_and(|x| x.contains(v)) {
                continue;
            }
            minus.insert(r);
            let w = m.row[r];
            if w != NONE && !minus_vars.contains(w as usize) {
                minus_vars.insert(w as usize);
                stack.push(w as usize);
            }
        }
    }
    let zero = active.difference(&plus).difference(&minus);
    let zero_vars = all_vars.difference(&plus_vars).difference(&minus_vars);
    Dm {
        minus,
        minus_vars,
        zero,
        zero_vars,
        plus,
        plus_vars,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows as sets of variable indices.
    fn rows(r: &[&[usize]]) -> Vec<Set> {
        r.iter().map(|v| Set::of(v.iter().copied())).collect()
    }

    #[test]
    fn decomposes_into_minus_zero_and_plus() {
        // e0: x0 x1 (under-determined together with e1: three variables, two equations)
        // e1: x1 x2
        // e2: x3 (just determined)
        // e3: x4; e4: x4; e5: x4 x5; e6: x5 (over-determined, redundancy 2)
        let r = rows(&[&[0, 1], &[1, 2], &[3], &[4], &[4], &[4, 5], &[5]]);
        let d = dm(&r, &Set::first(r.len()));
        assert_eq!(d.minus, Set::of([0, 1]));
        assert_eq!(d.minus_vars, Set::of([0, 1, 2]));
        assert_eq!(d.zero, Set::of([2]));
        assert_eq!(d.zero_vars, Set::of([3]));
        assert_eq!(d.plus, Set::of([3, 4, 5, 6]));
        assert_eq!(d.plus_vars, Set::of([4, 5]));
        assert_eq!(d.redundancy(), 2);
        assert_eq!(plus(&r, &Set::of([3, 5, 6])), Set::of([3, 5, 6]));
        assert_eq!(plus(&r, &Set::of([3, 5])), Set::EMPTY);
        assert_eq!(redundancy(&r, &Set::of([3, 4, 5, 6])), 2);
    }

    #[test]
    fn a_matching_is_maximum() {
        // A path that needs an augmentation: e0 takes x0 first, e1 must push it to x1.
        let r = rows(&[&[0, 1], &[0], &[1, 2]]);
        let m = maximum_matching(&r, &Set::first(3));
        assert_eq!(m.size(), 3);
    }
}
