//! The whole analysis of a model: decomposition, signature tables and their checks,
//! detectability and isolability (model, implemented residuals, with the proposed tests), MSO
//! sets per scope, test selection, the pairs that stay non-isolable and why. [`analyze`]
//! returns it as one serialisable [`Analysis`]; [`crate::format`] prints it.

use crate::isolability::{self, Isolability, PairCounts};
use crate::model::Model;
use crate::mso::{TooMany, mso_sets};
use crate::selection::{self, Candidate, DETECT, covers};
use crate::set::Set;
use crate::structure::dm;
use crate::tables::{self, Difference};
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};

/// Version tag of the JSON output.
pub const SCHEMA: &str = "wheeldiag.analysis.v1";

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

/// Model size and redundancy.
#[derive(Clone, Debug, Serialize)]
pub struct ModelInfo {
    /// Name.
    pub name: String,
    /// What it models.
    pub description: String,
    /// Equations.
    pub equations: usize,
    /// Unknown variables.
    pub unknowns: usize,
    /// Known variables.
    pub known: usize,
    /// Faults.
    pub faults: usize,
}

/// An implemented residual and its fault signature.
#[derive(Clone, Debug, Serialize)]
pub struct ResidualInfo {
    /// Name.
    pub name: String,
    /// Source.
    pub paper: String,
    /// What it compares.
    pub text: String,
    /// The core module computing it.
    pub core: String,
    /// Its equations.
    pub equations: Vec<String>,
    /// The faults it is sensitive to.
    pub faults: Vec<String>,
}

/// The Dulmage-Mendelsohn decomposition of the whole model.
#[derive(Clone, Debug, Serialize)]
pub struct DmInfo {
    /// Equations of the under-determined part.
    pub minus: Vec<String>,
    /// Equations of the just-determined part.
    pub zero: Vec<String>,
    /// Number of equations of the over-determined part.
    pub plus: usize,
    /// Its unknown variables.
    pub plus_unknowns: usize,
    /// Structural redundancy `|M+| − |vars(M+)|`.
    pub redundancy: usize,
}

/// An isolability matrix for printing and comparing.
#[derive(Clone, Debug, Serialize)]
pub struct Matrix {
    /// `isolable[i][j] = 1`: fault i isolable from fault j (faults in [`Analysis::faults`]'
    /// order; the diagonal is 0). The toolbox's `IsolabilityAnalysis` matrix is `1 − this`
    /// off the diagonal.
    pub isolable: Vec<Vec<u8>>,
    /// The undetectable faults.
    pub undetectable: Vec<String>,
    /// Pair counts.
    pub counts: PairCounts,
}

/// One ordered pair of faults.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Pair {
    /// The fault to isolate.
    pub fault: String,
    /// From this one.
    pub from: String,
}

/// The implemented residuals' isolability, with the one-way and the never-isolable pairs.
#[derive(Clone, Debug, Serialize)]
pub struct Implemented {
    /// Isolability of r1-r14 and r_θ.
    pub matrix: Matrix,
    /// `fault` is isolable from `from` but not the other way.
    pub one_way: Vec<Pair>,
    /// Isolable neither way (each pair once).
    pub neither: Vec<Pair>,
}

/// One-way pairs of the core's Table 2 as a fault signature matrix.
#[derive(Clone, Debug, Serialize)]
pub struct Table2Pairs {
    /// The paper's 13 columns.
    pub paper: PairCounts,
    /// [`wheeldiag_core::isolation::TABLE2`]'s 14 columns (the steering angle added).
    pub core: PairCounts,
}

/// MSO sets of a scope.
#[derive(Clone, Debug, Serialize)]
pub struct MsoInfo {
    /// How many (`None`: more than the limit).
    pub count: Option<usize>,
    /// The enumeration limit.
    pub limit: usize,
    /// Number of MSO sets by size (equations).
    pub sizes: BTreeMap<usize, usize>,
    /// Per fault (in [`Analysis::faults`]' order): the MSO sets sensitive to it.
    pub per_fault: Vec<usize>,
}

/// A part of the model: the equations whose known signals come from one set of logs.
#[derive(Clone, Debug, Serialize)]
pub struct ScopeInfo {
    /// Name.
    pub name: String,
    /// Which signals.
    pub description: String,
    /// Equations in the scope.
    pub equations: usize,
    /// Of those, in its over-determined part.
    pub plus: usize,
    /// Its structural redundancy.
    pub redundancy: usize,
    /// Its MSO sets.
    pub mso: MsoInfo,
    /// Structural isolability within the scope.
    pub isolability: Matrix,
}

/// A proposed added test.
#[derive(Clone, Debug, Serialize)]
pub struct TestInfo {
    /// `T1`, `T2`, ... (`V1`, ... for the vehicle-log proposal).
    pub name: String,
    /// Its equations (an MSO set).
    pub equations: Vec<String>,
    /// The equation evaluated as the residual; the others, solved in turn with invertible steps
    /// only, give its unknowns.
    pub residual_equation: String,
    /// The measured signals and commands it compares (log channels).
    pub signals: Vec<String>,
    /// The faults it is sensitive to.
    pub faults: Vec<String>,
    /// Of its equations: those the core does not use yet.
    pub new_equations: Vec<String>,
    /// Of its equations: the assumptions (eq. 25's known `k_x`).
    pub assumed: Vec<String>,
    /// Selection cost (sum of equation weights, [`weight`]).
    pub cost: u32,
    /// Required pairs it covers.
    pub covers: usize,
}

/// A required pair and the tests that isolate it.
#[derive(Clone, Debug, Serialize)]
pub struct PairTests {
    /// The fault to isolate.
    pub fault: String,
    /// From this one ("detection" for a detection requirement).
    pub from: String,
    /// The proposed tests that do it.
    pub tests: Vec<String>,
    /// How many MSO sets of the vehicle-log scope do it (all of them enumerated).
    pub vehicle_msos: Option<usize>,
}

/// A test selection for one scope.
#[derive(Clone, Debug, Serialize)]
pub struct Proposal {
    /// Scope name.
    pub scope: String,
    /// What it assumes.
    pub description: String,
    /// The residuals taken as implemented.
    pub implemented: Vec<String>,
    /// Ordered pairs to make isolable (and faults to make detectable).
    pub required: usize,
    /// Distinct candidate tests considered.
    pub candidates: usize,
    /// The chosen tests.
    pub tests: Vec<TestInfo>,
    /// Whether no smaller set of candidates does it (the exact search finished).
    pub minimal: bool,
    /// Isolability with the implemented residuals and these tests.
    pub with_tests: Matrix,
    /// Required pairs that no test within the size limit isolates, with the reason.
    pub uncovered: Vec<NonIsolable>,
    /// Each required pair.
    pub pairs: Vec<PairTests>,
}

/// A pair that the model cannot isolate, with the reason.
#[derive(Clone, Debug, Serialize)]
pub struct NonIsolable {
    /// Scope.
    pub scope: String,
    /// The fault.
    pub fault: String,
    /// Not isolable from this one.
    pub from: String,
    /// Why.
    pub reason: String,
}

/// Everything [`analyze`] finds.
#[derive(Clone, Debug, Serialize)]
pub struct Analysis {
    /// [`SCHEMA`].
    pub schema: &'static str,
    /// The model.
    pub model: ModelInfo,
    /// The faults, in matrix order.
    pub faults: Vec<String>,
    /// The implemented residuals with their fault signatures (Tables 1-3 and 6 as
    /// implemented).
    pub residuals: Vec<ResidualInfo>,
    /// Cells where the signatures differ from the core's tables (empty: they agree).
    pub table_differences: Vec<Difference>,
    /// Decomposition of the whole model.
    pub dm: DmInfo,
    /// Structural isolability of the whole model.
    pub model_isolability: Matrix,
    /// The implemented residuals' isolability.
    pub implemented: Implemented,
    /// One-way pairs of Table 2 alone.
    pub table2: Table2Pairs,
    /// Scopes with their MSO sets.
    pub scopes: Vec<ScopeInfo>,
    /// Test selections.
    pub proposals: Vec<Proposal>,
    /// Pairs no test can isolate, per scope, with reasons.
    pub non_isolable: Vec<NonIsolable>,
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

/// A scope of the model: its equations and what it stands for.
struct Scope {
    name: String,
    description: String,
    equations: Set,
}

fn scopes(model: &Model) -> Vec<Scope> {
    let channel = |v: &crate::model::Variable| v.channel.clone().unwrap_or_default();
    let mut v = vec![Scope {
        name: "vehicle".into(),
        description: "the vehicle log only (spec/channels.md: accelerations, yaw rate, speeds, \
                      steering, wheel speeds, torque commands), as the high level at the \
                      vehicle rate sees it"
            .into(),
        equations: model.equations_with_known(|k| !channel(k).starts_with("motor_")),
    }];
    for w in wheeldiag_core::Wheel::ALL {
        let own = format!("motor_{w}.");
        let cmd = format!("torque_cmd_{w}");
        v.push(Scope {
            name: format!("drive.{w}"),
            description: format!(
                "drive {w} alone: its motor log (i_a, i_b, θ, ω_r, v_d, v_q) and its torque \
                 command, as the low level sees it"
            ),
            equations: model.equations_with_known(|k| {
                let c = channel(k);
                c.starts_with(&own) || c == cmd
            }),
        });
    }
    v
}

fn mso_info(ctx: &Ctx, sets: Result<&[Set], TooMany>, limit: usize) -> MsoInfo {
    let n = ctx.names.len();
    match sets {
        Err(_) => MsoInfo {
            count: None,
            limit,
            sizes: BTreeMap::new(),
            per_fault: Vec::new(),
        },
        Ok(sets) => {
            let mut sizes = BTreeMap::new();
            let mut per_fault = vec![0usize; n];
            for s in sets {
                *sizes.entry(s.len()).or_insert(0) += 1;
                let sig = ctx.model.faults_of(s);
                for (f, c) in per_fault.iter_mut().enumerate() {
                    if sig & (1 << f) != 0 {
                        *c += 1;
                    }
                }
            }
            MsoInfo {
                count: Some(sets.len()),
                limit,
                sizes,
                per_fault,
            }
        }
    }
}

/// Per fault signature, the cheapest candidate that has a residual generator without a
/// non-invertible step ([`selection::residual_equation`]), with that residual equation.
fn realizable_per_signature(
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
fn cheapest_per_signature(cands: impl IntoIterator<Item = Candidate>) -> Vec<Candidate> {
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
fn distances(ctx: &Ctx, scope: &Set, from: usize) -> Vec<usize> {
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
fn directed(ctx: &Ctx, scope: &Set, required: &[(usize, usize)], samples: usize) -> Vec<Candidate> {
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
fn required(have: &Isolability, can: &Isolability) -> Vec<(usize, usize)> {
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
fn proposal(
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

/// The reason a pair is not isolable in a scope: the model's `[[reason]]` text if it has
/// one, else the structural fact.
fn reason(ctx: &Ctx, name: &str, scope: &Set, i: usize, j: usize) -> String {
    if let Some(r) = ctx.model.reason(name, i, j) {
        return r.to_string();
    }
    let fe = &ctx.model.fault_equation;
    let mut without = *scope;
    without.remove(fe[j]);
    let d = dm(&ctx.rows, &without);
    let part = if d.zero.contains(fe[i]) {
        "just-determined"
    } else if d.minus.contains(fe[i]) {
        "under-determined"
    } else {
        "outside the scope"
    };
    let eq = |e: usize| ctx.model.equations[e].id.clone();
    format!(
        "without {}'s equation {}, {}'s equation {} is {}: every test that sees {} uses {}",
        ctx.names[j],
        eq(fe[j]),
        ctx.names[i],
        eq(fe[i]),
        part,
        ctx.names[i],
        eq(fe[j])
    )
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
        },
        table2: Table2Pairs {
            paper: isolability::of_signatures(&pr, pt.len()).counts(),
            core: isolability::of_signatures(&cr, ct.len()).counts(),
        },
        scopes: scope_infos,
        proposals,
        non_isolable: non,
    })
}
