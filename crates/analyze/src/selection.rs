//! Test selection: a small, cheap set of added tests (MSO sets) that, with the implemented
//! residuals, makes every required ordered pair of faults isolable.
//!
//! A test with fault signature `s` isolates fault `i` from fault `j` (covers the pair
//! `(i, j)`) when `i ∈ s` and `j ∉ s`; detecting an undetected fault `i` is the pair
//! `(i, DETECT)`. Choosing the cheapest tests that cover every pair is a weighted set-cover
//! problem (a test costs the weights of its equations plus [`TEST_COST`]): the greedy rule, each
//! step the test with most newly covered pairs per cost (V. Chvátal, "A greedy heuristic for the
//! set-covering problem", Mathematics of Operations Research 4(3), 1979), gives a cover within a
//! factor `H(max pairs per test)` of the optimum; redundant tests are then dropped, and a
//! branch-and-bound search with a node budget looks for a cheaper cover (the hitting-set view of
//! faultdiagnosistoolbox's `TestSelection`).
//!
//! Where the MSO sets are too many to enumerate, candidates come from a directed search
//! ([`mso_containing`]): Krysander, Åslund and Nyberg's top-down step (remove an equation, keep
//! the over-determined part) followed along one branch, so that the result is an MSO set that
//! contains the fault's equation and avoids the other's. The order in which equations are tried
//! for removal steers the result: expensive equations first gives a cheap test, the other
//! faults' equations first a test with a narrow signature.

use crate::set::Set;
use crate::structure::plus;

/// The pseudo-fault of a detection requirement: `(i, DETECT)` is covered by any test
/// sensitive to `i`.
pub const DETECT: usize = usize::MAX;

/// A candidate test: an MSO set, its fault signature and its cost.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Candidate {
    /// The equations.
    pub equations: Set,
    /// The faults it is sensitive to.
    pub signature: u32,
    /// Sum of its equations' weights.
    pub cost: u32,
}

/// Whether a test of signature `s` covers the pair `(i, j)`.
pub fn covers(s: u32, (i, j): (usize, usize)) -> bool {
    s & (1 << i) != 0 && (j == DETECT || s & (1 << j) == 0)
}

/// The MSO set inside `start`'s over-determined part that contains equation `must`, found by
/// trying the equations of `order` for removal (each removal keeps the over-determined part and
/// must keep `must` in it); `None` if `must` is not over-determined in `start`. One pass
/// suffices: `M+` is monotone, so an equation that could not be removed never can later, and a
/// PSO set with redundancy above one always has a removable equation (the MSO sets inside it
/// that contain `must` leave some out).
pub fn mso_containing(rows: &[Set], start: &Set, must: usize, order: &[usize]) -> Option<Set> {
    let mut s = plus(rows, start);
    if !s.contains(must) {
        return None;
    }
    for &e in order {
        if e == must || !s.contains(e) {
            continue;
        }
        let mut t = s;
        t.remove(e);
        let t = plus(rows, &t);
        if t.contains(must) {
            s = t;
        }
    }
    Some(s)
}

/// Cost of a test beyond its equations: each added residual needs its own threshold model,
/// debouncing and column of the extended Table 2, as much work as about five equations.
pub const TEST_COST: u32 = 5;

/// A residual equation of the MSO set `mso` whose removal leaves a just-determined set that
/// can be solved for all its unknowns with invertible steps only (`invertible[e]`: the
/// unknowns equation `e` may be solved for): a perfect matching of the remaining equations and
/// the unknowns on invertible edges. Equations in `prefer` are tried first. `None`: no
/// residual generator without a non-invertible step (M. Blanke, M. Kinnaert, J. Lunze and
/// M. Staroswiecki, "Diagnosis and Fault-Tolerant Control", Springer, 2006, ch. 5).
pub fn residual_equation(
    rows: &[Set],
    invertible: &[Set],
    mso: &Set,
    prefer: &Set,
) -> Option<usize> {
    let vars = mso
        .iter()
        .filter_map(|e| rows.get(e))
        .fold(Set::EMPTY, |a, v| a.union(v));
    let first = mso.intersection(prefer);
    let then = mso.difference(prefer);
    for e in first.iter().chain(then.iter()) {
        let mut rest = *mso;
        rest.remove(e);
        let m = crate::structure::maximum_matching(invertible, &rest);
        if m.size() == vars.len() {
            return Some(e);
        }
    }
    None
}

/// The result of [`cover`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cover {
    /// Indices of the chosen candidates.
    pub chosen: Vec<usize>,
    /// Pairs no candidate covers.
    pub uncovered: Vec<(usize, usize)>,
    /// Whether the exact search finished within its budget (then no cover of these candidates
    /// costs less).
    pub minimal: bool,
}

/// A cover's total cost: its tests' costs plus [`TEST_COST`] each.
fn total(chosen: &[usize], candidates: &[Candidate]) -> u64 {
    chosen
        .iter()
        .map(|c| u64::from(candidates[*c].cost + TEST_COST))
        .sum()
}

/// Chooses candidates covering `pairs` at the least total cost (each test's equation weights
/// plus [`TEST_COST`]): the weighted greedy rule (most newly covered pairs per cost), redundant
/// tests dropped, then a branch-and-bound search of at most `budget` nodes for a cheaper cover.
pub fn cover(pairs: &[(usize, usize)], candidates: &[Candidate], budget: usize) -> Cover {
    let coverable: Vec<(usize, usize)> = pairs
        .iter()
        .copied()
        .filter(|p| candidates.iter().any(|c| covers(c.signature, *p)))
        .collect();
    let uncovered: Vec<(usize, usize)> = pairs
        .iter()
        .copied()
        .filter(|p| !coverable.contains(p))
        .collect();
    let n = coverable.len();
    // Per candidate, the pairs it covers as a bitmap.
    let words = n.div_ceil(64);
    let masks: Vec<Vec<u64>> = candidates
        .iter()
        .map(|c| {
            let mut m = vec![0u64; words];
            for (k, p) in coverable.iter().enumerate() {
                if covers(c.signature, *p) {
                    m[k / 64] |= 1 << (k % 64);
                }
            }
            m
        })
        .collect();
    let count = |m: &[u64], open: &[u64]| -> u64 {
        m.iter()
            .zip(open)
            .map(|(a, b)| u64::from((a & b).count_ones()))
            .sum()
    };
    let mut open = vec![0u64; words];
    for k in 0..n {
        open[k / 64] |= 1 << (k % 64);
    }
    // Weighted greedy: the best ratio newly covered / cost, compared exactly.
    let mut chosen: Vec<usize> = Vec::new();
    while open.iter().any(|w| *w != 0) {
        let mut best: Option<(u64, u64, usize)> = None;
        for (c, m) in masks.iter().enumerate() {
            let k = count(m, &open);
            if k == 0 {
                continue;
            }
            let w = u64::from(candidates[c].cost + TEST_COST);
            let better = match best {
                None => true,
                Some((bk, bw, _)) => k * bw > bk * w || (k * bw == bk * w && w < bw),
            };
            if better {
                best = Some((k, w, c));
            }
        }
        let Some((_, _, c)) = best else { break };
        for (o, m) in open.iter_mut().zip(&masks[c]) {
            *o &= !m;
        }
        chosen.push(c);
    }
    // Drop redundant tests, most expensive first.
    let mut by_cost = chosen.clone();
    by_cost.sort_by_key(|c| std::cmp::Reverse(candidates[*c].cost));
    for c in by_cost {
        let others: Vec<usize> = chosen.iter().copied().filter(|x| *x != c).collect();
        if covered_all(&others, &masks, n) {
            chosen = others;
        }
    }
    // Branch and bound for a cheaper cover.
    let by_pair: Vec<Vec<usize>> = (0..n)
        .map(|k| {
            let mut v: Vec<usize> = (0..masks.len())
                .filter(|c| masks[*c][k / 64] & (1 << (k % 64)) != 0)
                .collect();
            v.sort_by_key(|c| (candidates[*c].cost, *c));
            v
        })
        .collect();
    let mut search = Search {
        masks: &masks,
        candidates,
        by_pair: &by_pair,
        best_cost: total(&chosen, candidates),
        best: chosen,
        nodes: 0,
        budget,
    };
    search.run(&mut Vec::new(), &vec![0u64; words], 0);
    let minimal = search.nodes < budget;
    let mut best = search.best;
    best.sort_by_key(|c| (candidates[*c].cost, *c));
    Cover {
        chosen: best,
        uncovered,
        minimal,
    }
}

fn covered_all(chosen: &[usize], masks: &[Vec<u64>], n: usize) -> bool {
    (0..n).all(|k| {
        chosen
            .iter()
            .any(|c| masks[*c][k / 64] & (1 << (k % 64)) != 0)
    })
}

/// Depth-first branch and bound: branch on the open pair with the fewest candidates; prune
/// when the cost so far plus the cheapest test of the hardest open pair reaches the best.
struct Search<'a> {
    masks: &'a [Vec<u64>],
    candidates: &'a [Candidate],
    /// Per pair, the candidates covering it, cheapest first.
    by_pair: &'a [Vec<usize>],
    best: Vec<usize>,
    best_cost: u64,
    nodes: usize,
    budget: usize,
}

impl Search<'_> {
    fn weight(&self, c: usize) -> u64 {
        u64::from(self.candidates[c].cost + TEST_COST)
    }

    fn run(&mut self, chosen: &mut Vec<usize>, covered: &[u64], cost: u64) {
        if self.nodes >= self.budget || cost >= self.best_cost {
            return;
        }
        self.nodes += 1;
        let mut pick: Option<usize> = None;
        let mut bound = 0u64;
        for (k, cands) in self.by_pair.iter().enumerate() {
            if covered[k / 64] & (1 << (k % 64)) != 0 {
                continue;
            }
            if let Some(&c) = cands.first() {
                bound = bound.max(self.weight(c));
            }
            if pick.is_none_or(|p| cands.len() < self.by_pair[p].len()) {
                pick = Some(k);
            }
        }
        let Some(k) = pick else {
            self.best = chosen.clone();
            self.best_cost = cost;
            return;
        };
        if cost + bound >= self.best_cost {
            return;
        }
        for &c in self.by_pair[k].iter() {
            let next: Vec<u64> = covered
                .iter()
                .zip(&self.masks[c])
                .map(|(a, b)| a | b)
                .collect();
            chosen.push(c);
            self.run(chosen, &next, cost + self.weight(c));
            chosen.pop();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(signature: u32, cost: u32) -> Candidate {
        Candidate {
            equations: Set::EMPTY,
            signature,
            cost,
        }
    }

    #[test]
    fn one_narrow_test_beats_two_wide_ones() {
        // Pairs: f0 from f1, f0 from f2. {f0} covers both; {f0, f2} and {f0, f1} one each.
        let pairs = [(0, 1), (0, 2)];
        let c = [cand(0b101, 1), cand(0b011, 1), cand(0b001, 4)];
        let r = cover(&pairs, &c, 1000);
        assert_eq!(r.chosen, [2]);
        assert!(r.uncovered.is_empty() && r.minimal);
    }

    #[test]
    fn uncoverable_pairs_are_reported_and_detection_counts() {
        let pairs = [(0, 1), (1, DETECT), (2, 0)];
        let c = [cand(0b011, 1), cand(0b010, 1)];
        let r = cover(&pairs, &c, 1000);
        assert_eq!(r.uncovered, [(0, 1), (2, 0)]);
        assert_eq!(r.chosen.len(), 1);
        assert!(covers(0b010, (1, DETECT)));
    }

    #[test]
    fn the_directed_search_finds_an_mso_set_avoiding_an_equation() {
        // x0 measured by e0, e1, e2; x0 = x1 (e3), x1 measured by e4.
        let rows: Vec<Set> = vec![
            Set::of([0]),
            Set::of([0]),
            Set::of([0]),
            Set::of([0, 1]),
            Set::of([1]),
        ];
        // An MSO set with e0 but not e1: remove e1 from the start.
        let mut start = Set::first(5);
        start.remove(1);
        let m = mso_containing(&rows, &start, 0, &[2, 3, 4]).unwrap();
        assert_eq!(m, Set::of([0, 3, 4]));
        let m = mso_containing(&rows, &start, 0, &[4, 3, 2]).unwrap();
        assert_eq!(m, Set::of([0, 2]));
        assert_eq!(mso_containing(&rows, &Set::of([0, 3]), 0, &[]), None);
    }
}
