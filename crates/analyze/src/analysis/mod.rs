//! The whole analysis of a model: decomposition, signature tables and their checks,
//! detectability and isolability (model, implemented residuals, with the proposed tests), MSO
//! sets per scope, test selection, the pairs that stay non-isolable and why. [`analyze`]
//! returns it as one serialisable [`Analysis`]; [`crate::format`] prints it.
//!
//! Modules: [`report`] (the serialisable result), `scope` (the scopes and their MSO sets),
//! `propose` (test selection), `reason` (why a pair stays non-isolable).

mod propose;
mod reason;
pub mod report;
mod scope;

pub use report::*;

use crate::isolability::{self, Isolability};
use crate::model::Model;
use crate::mso::{TooMany, mso_sets};
use crate::selection::{Candidate, DETECT};
use crate::set::Set;
use crate::structure::dm;
use crate::tables;
use propose::{cheapest_per_signature, directed, proposal, required};
use reason::{reason, signature_reason};
use scope::{Scope, mso_info, scopes};

/// Settings of [`analyze`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// Largest number of MSO sets enumerated in one scope; a scope with more reports none.
    pub mso_limit: usize,
    /// Node budget of the exact test-selection search.
    pub search_budget: usize,
    /// Largest test proposed, in equations: by default that of the largest implemented
    /// residual (r1-r4, 39). A pair that only bigger tests isolate is reported with its reason.
    pub max_test_equations: usize,
    /// Directed searches per required pair with a randomised local removal order.
    pub samples: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            mso_limit: 2_000_000,
            search_budget: 200_000,
            max_test_equations: 39,
            samples: 16,
        }
    }
}

/// Why the analysis cannot run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// The model has more faults than a mask holds.
    #[error("the model has {0} faults; at most 32 are supported")]
    TooManyFaults(usize),
}

/// Selection weight of an equation: 1, plus 3 for an assumption (a test on it also fires when
/// the assumption fails), plus 2 for a relation the core does not use yet.
pub fn weight(e: &crate::model::Equation) -> u32 {
    1 + if e.assumed { 3 } else { 0 } + if e.core.is_empty() { 2 } else { 0 }
}

struct Ctx<'a> {
    model: &'a Model,
    rows: Vec<Set>,
    /// The unknowns each equation can be solved for.
    invertible: Vec<Set>,
    /// Equations with a measured signal (preferred as residual equations).
    measured: Set,
    names: Vec<String>,
    weights: Vec<u32>,
}

impl Ctx<'_> {
    fn fault_names(&self, mask: u32) -> Vec<String> {
        (0..self.names.len())
            .filter(|f| mask & (1 << f) != 0)
            .map(|f| self.names[f].clone())
            .collect()
    }

    fn eq_names(&self, s: &Set) -> Vec<String> {
        s.iter()
            .filter_map(|e| self.model.equations.get(e))
            .map(|e| e.id.clone())
            .collect()
    }

    fn matrix(&self, im: &Isolability) -> Matrix {
        let n = self.names.len();
        Matrix {
            isolable: (0..n)
                .map(|i| (0..n).map(|j| u8::from(im.isolable(i, j))).collect())
                .collect(),
            undetectable: self.fault_names(!im.detectable & ((1u64 << n) - 1) as u32),
            counts: im.counts(),
        }
    }

    fn cost(&self, s: &Set) -> u32 {
        s.iter()
            .map(|e| self.weights.get(e).copied().unwrap_or(1))
            .sum()
    }

    fn candidate(&self, s: Set) -> Candidate {
        Candidate {
            equations: s,
            signature: self.model.faults_of(&s),
            cost: self.cost(&s),
        }
    }

    fn pair(&self, (i, j): (usize, usize)) -> (String, String) {
        let f = self.names.get(i).cloned().unwrap_or_default();
        let g = if j == DETECT {
            "detection".to_string()
        } else {
            self.names.get(j).cloned().unwrap_or_default()
        };
        (f, g)
    }
}

/// Runs the analysis of `model`.
pub fn analyze(model: &Model, opts: &Options) -> Result<Analysis, AnalysisError> {
    let n = model.faults.len();
    if n > 32 {
        return Err(AnalysisError::TooManyFaults(n));
    }
    let ctx = Ctx {
        model,
        rows: model.rows(),
        invertible: model.invertible_rows(),
        measured: (0..model.equations.len())
            .filter(|e| !model.equations[*e].known.is_empty())
            .collect(),
        names: model.faults.iter().map(ToString::to_string).collect(),
        weights: model.equations.iter().map(weight).collect(),
    };
    let all = model.all();
    let d = dm(&ctx.rows, &all);
    let model_im = isolability::of_model(&ctx.rows, &all, &model.fault_equation);
    let sigs = tables::signatures(model);
    let impl_im = isolability::of_signatures(&sigs, n);
    let mut one_way = Vec::new();
    let mut neither = Vec::new();
    for i in 0..n {
        for j in 0..n {
            if i == j {
                continue;
            }
            let (a, b) = (impl_im.isolable(i, j), impl_im.isolable(j, i));
            let p = Pair {
                fault: ctx.names[i].clone(),
                from: ctx.names[j].clone(),
            };
            if a && !b {
                one_way.push(p);
            } else if !a && !b && i < j {
                neither.push(p);
            }
        }
    }
    let mut diffs = tables::table2_differences(model);
    diffs.extend(tables::table3_differences(model));
    diffs.extend(tables::table6_differences(model));
    let (pt, pr) = tables::paper_table2();
    let (ct, cr) = tables::core_table2();

    // Scopes and their MSO sets.
    let mut scope_infos = Vec::new();
    let mut scope_sets: Vec<(Scope, Result<Vec<Set>, TooMany>)> = Vec::new();
    for s in scopes(model) {
        let sets = mso_sets(&ctx.rows, &s.equations, opts.mso_limit);
        let sd = dm(&ctx.rows, &s.equations);
        let im = isolability::of_model(&ctx.rows, &s.equations, &model.fault_equation);
        scope_infos.push(ScopeInfo {
            name: s.name.clone(),
            description: s.description.clone(),
            equations: s.equations.len(),
            equation_ids: ctx.eq_names(&s.equations),
            plus: sd.plus.len(),
            redundancy: sd.redundancy(),
            mso: mso_info(&ctx, sets.as_deref().map_err(|e| *e), opts.mso_limit),
            isolability: ctx.matrix(&im),
        });
        scope_sets.push((s, sets));
    }
    let vehicle_msos: Option<&[Set]> = scope_sets
        .first()
        .and_then(|(_, r)| r.as_ref().ok())
        .map(|v| v.as_slice());

    // Proposal with every signal.
    let all_residuals: Vec<usize> = (0..model.residuals.len()).collect();
    let req_full = required(&impl_im, &model_im);
    let mut cands = directed(&ctx, &all, &req_full, opts.samples);
    for (_, sets) in &scope_sets {
        if let Ok(v) = sets {
            cands.extend(cheapest_per_signature(v.iter().map(|s| ctx.candidate(*s))));
        }
    }
    let mut proposals = vec![proposal(
        &ctx,
        "full",
        "every signal: the vehicle log and the four motor logs",
        &all_residuals,
        &model_im,
        cands,
        "T",
        vehicle_msos,
        opts,
    )];
    // Proposal from the vehicle log alone.
    if let Some((vs, Ok(sets))) = scope_sets.first() {
        let in_scope: Vec<usize> = (0..model.residuals.len())
            .filter(|r| model.residuals[*r].equations.is_subset(&vs.equations))
            .collect();
        let can = isolability::of_model(&ctx.rows, &vs.equations, &model.fault_equation);
        let cands = sets.iter().map(|s| ctx.candidate(*s)).collect();
        proposals.push(proposal(
            &ctx,
            "vehicle",
            "the vehicle log alone (no motor logs): r1-r12 and tests from the vehicle scope's MSO sets",
            &in_scope,
            &can,
            cands,
            "V",
            vehicle_msos,
            opts,
        ));
    }

    // Ordered pairs the implemented residuals do not isolate, and why.
    let full = proposals.first();
    let not_isolable = impl_im
        .not_isolable()
        .into_iter()
        .map(|(i, j)| {
            let (fault, from) = (ctx.names[i].clone(), ctx.names[j].clone());
            let tests: Vec<String> = full
                .and_then(|p| p.pairs.iter().find(|q| q.fault == fault && q.from == from))
                .map(|q| q.tests.clone())
                .unwrap_or_default();
            let why = full
                .and_then(|p| {
                    p.uncovered
                        .iter()
                        .find(|u| u.fault == fault && u.from == from)
                })
                .map(|u| u.reason.as_str());
            let allows = model_im.isolable(i, j);
            let (residuals, reason) = signature_reason(&ctx, &sigs, (i, j), allows, &tests, why);
            NotIsolable {
                fault,
                from,
                residuals,
                model_allows: allows,
                tests,
                reason,
            }
        })
        .collect();

    // Pairs the structure cannot isolate.
    let mut non = Vec::new();
    for (i, j) in model_im.not_isolable() {
        non.push(NonIsolable {
            scope: "full".into(),
            fault: ctx.names[i].clone(),
            from: ctx.names[j].clone(),
            reason: reason(&ctx, "full", &all, i, j),
        });
    }
    if let Some((vs, _)) = scope_sets.first() {
        let im = isolability::of_model(&ctx.rows, &vs.equations, &model.fault_equation);
        for (i, j) in im.not_isolable() {
            if im.detectable & (1 << i) == 0 {
                continue;
            }
            non.push(NonIsolable {
                scope: vs.name.clone(),
                fault: ctx.names[i].clone(),
                from: ctx.names[j].clone(),
                reason: reason(&ctx, &vs.name, &vs.equations, i, j),
            });
        }
    }

    Ok(Analysis {
        schema: SCHEMA,
        model: ModelInfo {
            name: model.name.clone(),
            description: model.description.clone(),
            equations: model.equations.len(),
            unknowns: model.unknowns.len(),
            known: model.known.len(),
            faults: n,
            structure: model
                .equations
                .iter()
                .map(|e| EquationInfo {
                    id: e.id.clone(),
                    unknowns: e
                        .unknowns
                        .iter()
                        .filter_map(|u| model.unknowns.get(u))
                        .map(|v| v.name.clone())
                        .collect(),
                    known: e
                        .known
                        .iter()
                        .filter_map(|k| model.known.get(*k))
                        .map(|v| v.name.clone())
                        .collect(),
                    fault: e.fault.and_then(|f| ctx.names.get(f)).cloned(),
                })
                .collect(),
        },
        faults: ctx.names.clone(),
        residuals: model
            .residuals
            .iter()
            .zip(&sigs)
            .map(|(r, s)| ResidualInfo {
                name: r.name.clone(),
                paper: r.paper.clone(),
                text: r.text.clone(),
                core: r.core.clone(),
                equations: ctx.eq_names(&r.equations),
                faults: ctx.fault_names(*s),
            })
            .collect(),
        table_differences: diffs,
        dm: DmInfo {
            minus: ctx.eq_names(&d.minus),
            zero: ctx.eq_names(&d.zero),
            plus: d.plus.len(),
            plus_unknowns: d.plus_vars.len(),
            redundancy: d.redundancy(),
        },
        model_isolability: ctx.matrix(&model_im),
        implemented: Implemented {
            matrix: ctx.matrix(&impl_im),
            one_way,
            neither,
            not_isolable,
        },
        table2: Table2Pairs {
            paper: isolability::of_signatures(&pr, pt.len()).counts(),
            core: isolability::of_signatures(&cr, ct.len()).counts(),
            paper_matrix: SignatureMatrix::of(&pt, &pr),
            core_matrix: SignatureMatrix::of(&ct, &cr),
        },
        scopes: scope_infos,
        proposals,
        non_isolable: non,
    })
}
