//! Test selection for one scope: the pairs the implemented residuals lack
//! ([`required`]), candidate tests from a directed MSO search ([`directed`]) and from the
//! scopes' MSO sets, the realizable ones per fault signature, and the weighted cover
//! ([`selection::cover`]) that becomes a [`Proposal`].

use super::{Ctx, NonIsolable, Options, PairTests, Proposal, TestInfo};
use crate::isolability::{self, Isolability};
use crate::selection::{self, Candidate, DETECT, covers};
use crate::set::Set;
use std::collections::HashMap;

/// Per fault signature, the cheapest candidate that has a residual generator without a
/// non-invertible step ([`selection::residual_equation`]), with that residual equation.
pub(super) fn realizable_per_signature(
    ctx: &Ctx,
    cands: impl IntoIterator<Item = Candidate>,
) -> Vec<(Candidate, usize)> {
    let mut groups: HashMap<u32, Vec<Candidate>> = HashMap::new();
    for c in cands {
        groups.entry(c.signature).or_default().push(c);
    }
    let mut out = Vec::new();
    for (_, mut g) in groups {
        g.sort_by_key(|c| (c.cost, c.equations));
        g.dedup();
        for c in g {
            if let Some(r) = selection::residual_equation(
                &ctx.rows,
                &ctx.invertible,
                &c.equations,
                &ctx.measured,
            ) {
                out.push((c, r));
                break;
            }
        }
    }
    out.sort_by_key(|(c, _)| (c.cost, c.signature));
    out
}

/// The cheapest candidate per fault signature.
pub(super) fn cheapest_per_signature(cands: impl IntoIterator<Item = Candidate>) -> Vec<Candidate> {
    let mut best: HashMap<u32, Candidate> = HashMap::new();
    for c in cands {
        best.entry(c.signature)
            .and_modify(|b| {
                if (c.cost, c.equations) < (b.cost, b.equations) {
                    *b = c;
                }
            })
            .or_insert(c);
    }
    let mut v: Vec<Candidate> = best.into_values().collect();
    v.sort_by_key(|c| (c.cost, c.signature));
    v
}

/// Equations of `scope` by their distance from `from` in the structure graph (two equations
/// are neighbours when they share an unknown); unreachable ones get `usize::MAX`.
pub(super) fn distances(ctx: &Ctx, scope: &Set, from: usize) -> Vec<usize> {
    let mut d = vec![usize::MAX; ctx.rows.len()];
    let mut frontier = vec![from];
    d[from] = 0;
    let mut k = 0;
    while !frontier.is_empty() {
        k += 1;
        let vars = frontier
            .iter()
            .fold(Set::EMPTY, |a, e| a.union(&ctx.rows[*e]));
        frontier = scope
            .iter()
            .filter(|e| d[*e] == usize::MAX && ctx.rows[*e].intersects(&vars))
            .collect();
        for e in &frontier {
            d[*e] = k;
        }
    }
    d
}

/// A small deterministic pseudo-random sequence (xorshift64*), for reproducible removal orders.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
}

/// Candidates from the directed search in `scope` ([`selection::mso_containing`]): per
/// required pair, an MSO set with the fault's equation and without the other's, found with
/// several removal orders: expensive equations first (a cheap test), the other faults'
/// equations first (a narrow signature), and the equations farthest from the fault's first
/// with random ties (small, local tests; `samples` of them); per fault, its narrowest test.
pub(super) fn directed(
    ctx: &Ctx,
    scope: &Set,
    required: &[(usize, usize)],
    samples: usize,
) -> Vec<Candidate> {
    let fe = &ctx.model.fault_equation;
    let mut by_cost: Vec<usize> = scope.iter().collect();
    by_cost.sort_by_key(|e| (std::cmp::Reverse(ctx.weights[*e]), *e));
    let narrow = |keep: usize| -> Vec<usize> {
        let mut o: Vec<usize> = fe.iter().copied().filter(|e| *e != keep).collect();
        o.extend(by_cost.iter().copied());
        o
    };
    let mut out = Vec::new();
    let mut push = |s: Option<Set>| {
        if let Some(s) = s {
            out.push(ctx.candidate(s));
        }
    };
    for &(i, j) in required {
        let mut start = *scope;
        if j != DETECT {
            start.remove(fe[j]);
        }
        for order in [by_cost.clone(), narrow(fe[i])] {
            push(selection::mso_containing(&ctx.rows, &start, fe[i], &order));
        }
        let dist = distances(ctx, &start, fe[i]);
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ ((i as u64) << 32) ^ j as u64);
        for _ in 0..samples {
            let mut order: Vec<(usize, u64, usize)> =
                start.iter().map(|e| (dist[e], rng.next(), e)).collect();
            order.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
            let order: Vec<usize> = order.into_iter().map(|(_, _, e)| e).collect();
            push(selection::mso_containing(&ctx.rows, &start, fe[i], &order));
        }
    }
    for &e in fe {
        push(selection::mso_containing(&ctx.rows, scope, e, &narrow(e)));
    }
    out
}

/// Ordered pairs (and detection requirements) that `have` lacks but `can` allows.
pub(super) fn required(have: &Isolability, can: &Isolability) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    for i in 0..have.n {
        if can.detectable & (1 << i) != 0 && have.detectable & (1 << i) == 0 {
            v.push((i, DETECT));
        }
        for j in 0..have.n {
            if i != j && can.isolable(i, j) && !have.isolable(i, j) {
                v.push((i, j));
            }
        }
    }
    v
}

#[allow(clippy::too_many_arguments)]
pub(super) fn proposal(
    ctx: &Ctx,
    scope: &str,
    description: &str,
    implemented: &[usize],
    can: &Isolability,
    candidates: Vec<Candidate>,
    prefix: &str,
    vehicle_msos: Option<&[Set]>,
    opts: &Options,
) -> Proposal {
    let n = ctx.names.len();
    let sigs: Vec<u32> = implemented
        .iter()
        .map(|r| ctx.model.faults_of(&ctx.model.residuals[*r].equations))
        .collect();
    let have = isolability::of_signatures(&sigs, n);
    let req = required(&have, can);
    let realizable = realizable_per_signature(
        ctx,
        candidates
            .into_iter()
            .filter(|c| c.equations.len() <= opts.max_test_equations),
    );
    let cands: Vec<Candidate> = realizable.iter().map(|(c, _)| *c).collect();
    let cover = selection::cover(&req, &cands, opts.search_budget);
    let chosen: Vec<Candidate> = cover.chosen.iter().map(|c| cands[*c]).collect();
    let residual_eq: Vec<usize> = cover.chosen.iter().map(|c| realizable[*c].1).collect();
    let tests: Vec<TestInfo> = chosen
        .iter()
        .enumerate()
        .map(|(k, c)| TestInfo {
            name: format!("{prefix}{}", k + 1),
            residual_equation: ctx.model.equations[residual_eq[k]].id.clone(),
            equations: ctx.eq_names(&c.equations),
            signals: ctx
                .model
                .known_of(&c.equations)
                .iter()
                .filter_map(|z| ctx.model.known.get(*z))
                .map(|v| v.channel.clone().unwrap_or_else(|| v.name.clone()))
                .collect(),
            faults: ctx.fault_names(c.signature),
            new_equations: c
                .equations
                .iter()
                .filter(|e| ctx.model.equations[*e].core.is_empty())
                .map(|e| ctx.model.equations[e].id.clone())
                .collect(),
            assumed: c
                .equations
                .iter()
                .filter(|e| ctx.model.equations[*e].assumed)
                .map(|e| ctx.model.equations[e].id.clone())
                .collect(),
            cost: c.cost,
            covers: req.iter().filter(|p| covers(c.signature, **p)).count(),
        })
        .collect();
    let mut all_sigs = sigs.clone();
    all_sigs.extend(chosen.iter().map(|c| c.signature));
    let with = isolability::of_signatures(&all_sigs, n);
    let vehicle_sigs: Option<Vec<u32>> =
        vehicle_msos.map(|m| m.iter().map(|s| ctx.model.faults_of(s)).collect());
    let pairs = req
        .iter()
        .map(|p| {
            let (fault, from) = ctx.pair(*p);
            PairTests {
                fault,
                from,
                tests: chosen
                    .iter()
                    .zip(&tests)
                    .filter(|(c, _)| covers(c.signature, *p))
                    .map(|(_, t)| t.name.clone())
                    .collect(),
                vehicle_msos: vehicle_sigs
                    .as_ref()
                    .map(|v| v.iter().filter(|s| covers(**s, *p)).count()),
            }
        })
        .collect();
    Proposal {
        scope: scope.to_string(),
        description: description.to_string(),
        implemented: implemented
            .iter()
            .map(|r| ctx.model.residuals[*r].name.clone())
            .collect(),
        required: req.len(),
        candidates: cands.len(),
        tests,
        minimal: cover.minimal,
        with_tests: ctx.matrix(&with),
        uncovered: cover
            .uncovered
            .iter()
            .map(|&(i, j)| {
                let (fault, from) = ctx.pair((i, j));
                NonIsolable {
                    scope: scope.to_string(),
                    fault,
                    from,
                    reason: ctx
                        .model
                        .reason(scope, i, j)
                        .map(str::to_string)
                        .unwrap_or_else(|| {
                            format!(
                                "no test of at most {} equations isolates it",
                                opts.max_test_equations
                            )
                        }),
                }
            })
            .collect(),
        pairs,
    }
}
