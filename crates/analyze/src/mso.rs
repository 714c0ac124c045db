//! Minimal structurally overdetermined (MSO) sets, by the algorithm of M. Krysander, J. Åslund
//! and M. Nyberg, "An efficient algorithm for finding minimal overconstrained subsystems for
//! model-based diagnosis", IEEE Trans. Systems, Man, and Cybernetics, Part A 38(1), 197-206,
//! 2008 (the "improved algorithm" with structural reduction, their Algorithm 2).
//!
//! An equation set `M` is structurally overdetermined when `|M+| > |vars(M+)|` ([`crate::structure`]),
//! and MSO when it is so and no proper subset is: an MSO set has redundancy one and yields one
//! residual (a test) whose fault sensitivity is the faults of its equations. The algorithm
//! walks down from the model's `M+`, removing one equation at a time and keeping the
//! over-determined part, and finds each MSO set once:
//!
//! ```text
//! FindMSO(M, R):                      M a PSO set (M = M+), R the equations that may be removed
//!   if φ(M) = 1: report M
//!   else
//!     lump: every equivalence class [e] = M \ (M \ {e})+ (its equations are in exactly the same
//!           MSO sets) becomes one equation; it may be removed if all of [e] may
//!     for each removable lumped E, in order: FindMSO((M' \ {E})+, removable lumped after E)
//! ```
//!
//! Removing a matched equation from a PSO set with a matching that covers every variable needs
//! one augmenting path from the freed variable, so each `(M \ {e})+` costs one path search and
//! one alternating-path sweep, not a new matching.

use crate::set::{CAPACITY, Set};
use crate::structure::{Matching, NONE, maximum_matching, plus_with};

/// The enumeration stopped at its limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("more than {limit} MSO sets")]
pub struct TooMany {
    /// The limit that was reached.
    pub limit: usize,
}

/// A node of a lumped structure: the original equations it stands for and its variables.
#[derive(Clone, Copy, Debug)]
struct Node {
    eqs: Set,
    vars: Set,
}

/// A lumped structure with a matching that covers all its variables.
struct Lumped {
    nodes: Vec<Node>,
    rows: Vec<Set>,
    /// Rows containing each variable.
    var_rows: Vec<Set>,
    all: Set,
    matching: Matching,
}

impl Lumped {
    fn new(nodes: Vec<Node>) -> Lumped {
        let rows: Vec<Set> = nodes.iter().map(|n| n.vars).collect();
        let mut var_rows = vec![Set::EMPTY; CAPACITY];
        for (r, vars) in rows.iter().enumerate() {
            for v in vars.iter() {
                if let Some(s) = var_rows.get_mut(v) {
                    s.insert(r);
                }
            }
        }
        let all = Set::first(nodes.len());
        let matching = maximum_matching(&rows, &all);
        Lumped {
            nodes,
            rows,
            var_rows,
            all,
            matching,
        }
    }

    fn vars(&self, rows: &Set) -> Set {
        rows.iter()
            .filter_map(|r| self.rows.get(r))
            .fold(Set::EMPTY, |a, v| a.union(v))
    }

    /// `(M \ {e})+` (rows of this structure).
    fn plus_without(&self, e: usize) -> Set {
        let mut active = self.all;
        active.remove(e);
        let mut m = self.matching.clone();
        let v = m.row[e];
        if v != NONE {
            m.row[e] = NONE;
            m.var[v as usize] = NONE;
            let mut seen = Set::EMPTY;
            seen.insert(e);
            self.augment_var(&mut m, &active, v as usize, &mut seen);
        }
        plus_with(&self.rows, &active, &m).0
    }

    /// Rematches variable `v` by an alternating path ending at an unmatched row.
    fn augment_var(&self, m: &mut Matching, active: &Set, v: usize, seen: &mut Set) -> bool {
        let Some(adj) = self.var_rows.get(v) else {
            return false;
        };
        for r in adj.intersection(active).iter() {
            if seen.contains(r) {
                continue;
            }
            seen.insert(r);
            let w = m.row[r];
            if w == NONE || self.augment_var(m, active, w as usize, seen) {
                m.row[r] = v as u16;
                m.var[v] = r as u16;
                return true;
            }
        }
        false
    }
}

/// Every MSO subset of the equations `active` of a structure (`rows[e]` = the unknown
/// variables of equation `e`), as sets of equation indices; at most `limit` of them.
pub fn mso_sets(rows: &[Set], active: &Set, limit: usize) -> Result<Vec<Set>, TooMany> {
    let m = maximum_matching(rows, active);
    let (plus, _) = plus_with(rows, active, &m);
    if plus.is_empty() {
        return Ok(Vec::new());
    }
    let nodes: Vec<Node> = plus
        .iter()
        .filter_map(|e| {
            rows.get(e).map(|v| Node {
                eqs: Set::of([e]),
                vars: *v,
            })
        })
        .collect();
    let removable = vec![true; nodes.len()];
    let mut out = Vec::new();
    find(nodes, &removable, &mut out, limit)?;
    Ok(out)
}

fn find(
    nodes: Vec<Node>,
    removable: &[bool],
    out: &mut Vec<Set>,
    limit: usize,
) -> Result<(), TooMany> {
    let s = Lumped::new(nodes);
    let phi = s.nodes.len().saturating_sub(s.vars(&s.all).len());
    if phi == 0 {
        return Ok(());
    }
    if phi == 1 {
        if out.len() >= limit {
            return Err(TooMany { limit });
        }
        out.push(s.nodes.iter().fold(Set::EMPTY, |a, n| a.union(&n.eqs)));
        return Ok(());
    }
    // Structural reduction: lump each equivalence class of a removable equation.
    let mut assigned = Set::EMPTY;
    let mut lumped: Vec<Node> = Vec::with_capacity(s.nodes.len());
    let mut lumped_removable: Vec<bool> = Vec::with_capacity(s.nodes.len());
    for e in 0..s.nodes.len() {
        if assigned.contains(e) || !removable.get(e).copied().unwrap_or(false) {
            continue;
        }
        let rest = s.plus_without(e);
        let class = s.all.difference(&rest);
        let vars = s.vars(&class).intersection(&s.vars(&rest));
        let eqs = class
            .iter()
            .filter_map(|c| s.nodes.get(c))
            .fold(Set::EMPTY, |a, n| a.union(&n.eqs));
        lumped.push(Node { eqs, vars });
        lumped_removable.push(
            class
                .iter()
                .all(|c| removable.get(c).copied().unwrap_or(false)),
        );
        assigned = assigned.union(&class);
    }
    for e in s.all.difference(&assigned).iter() {
        if let Some(n) = s.nodes.get(e) {
            lumped.push(*n);
            lumped_removable.push(false);
        }
    }
    let l = Lumped::new(lumped);
    let order: Vec<usize> = (0..l.nodes.len())
        .filter(|e| lumped_removable[*e])
        .collect();
    for (k, &e) in order.iter().enumerate() {
        let later = Set::of(order[k + 1..].iter().copied());
        let sub = l.plus_without(e);
        let nodes: Vec<Node> = sub.iter().filter_map(|i| l.nodes.get(i).copied()).collect();
        let rem: Vec<bool> = sub.iter().map(|i| later.contains(i)).collect();
        find(nodes, &rem, out, limit)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::structure::redundancy;

    fn rows(r: &[&[usize]]) -> Vec<Set> {
        r.iter().map(|v| Set::of(v.iter().copied())).collect()
    }

    /// Every MSO set by brute force over all subsets (small structures only).
    fn brute(r: &[Set]) -> Vec<Set> {
        let n = r.len();
        let mut so: Vec<Set> = Vec::new();
        for mask in 1u32..(1 << n) {
            let s = Set::of((0..n).filter(|i| mask & (1 << i) != 0));
            if redundancy(r, &s) > 0 && crate::structure::plus(r, &s) == s {
                so.push(s);
            }
        }
        let mut mso: Vec<Set> = so
            .iter()
            .filter(|s| !so.iter().any(|t| t != *s && t.is_subset(s)))
            .copied()
            .collect();
        mso.sort();
        mso
    }

    #[test]
    fn agrees_with_brute_force_on_small_structures() {
        // A chain with two sensors per variable and cross links (redundancy 4).
        let cases: Vec<Vec<Set>> = vec![
            rows(&[&[0], &[0], &[0, 1], &[1], &[1, 2], &[2], &[2], &[0, 2]]),
            rows(&[&[0, 1], &[1, 2], &[0], &[2], &[1], &[0, 2], &[3], &[3, 0]]),
            rows(&[&[0], &[0], &[0], &[0]]),
            rows(&[&[0, 1], &[0, 1], &[0, 1], &[2], &[2, 0]]),
        ];
        for r in cases {
            let mut got = mso_sets(&r, &Set::first(r.len()), 1000).unwrap();
            got.sort();
            assert_eq!(got, brute(&r), "{r:?}");
        }
    }

    #[test]
    fn the_limit_stops_the_enumeration() {
        let r = rows(&[&[0], &[0], &[0], &[0], &[0]]);
        assert_eq!(mso_sets(&r, &Set::first(5), 1000).unwrap().len(), 10);
        assert_eq!(mso_sets(&r, &Set::first(5), 4), Err(TooMany { limit: 4 }));
    }
}
