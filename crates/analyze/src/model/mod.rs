//! A structural model as data: known and unknown variables, equations (which variables each
//! relates, which fault enters it), and the implemented residuals as equation sets; read from
//! TOML ([`Model::parse`]) and validated.
//!
//! [`Model::wheeldiag`] is the diagnoser's own model, `model/wheeldiag.toml`, embedded. Why a
//! data file and not a Rust table: the same file is read by the toolbox check
//! (`scripts/fdt_check.py`, Python's `tomllib`), so both tools analyse one model by two
//! independent readers; each equation carries its text, source and the core module that uses it
//! for the reports; and toml's errors name the line.

mod error;
mod raw;

pub use error::ModelError;

use crate::set::{CAPACITY, Set};
use raw::{RawModel, expand_equations, expand_reasons, expand_residuals, expand_variables};
use std::collections::HashMap;
use wheeldiag_core::FaultTarget;

/// The diagnoser's model file, embedded.
pub const WHEELDIAG_TOML: &str = include_str!("../../model/wheeldiag.toml");

/// A known or unknown variable.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Variable {
    /// Its name in the model.
    pub name: String,
    /// For a known variable: the log channel (spec/channels.md).
    pub channel: Option<String>,
    /// What it is.
    pub text: String,
}

/// A differential constraint `derivative = d(of)/dt` (unknown-variable indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Differential {
    /// The derivative variable.
    pub derivative: usize,
    /// The variable it is the derivative of.
    pub of: usize,
}

/// One equation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Equation {
    /// Its id.
    pub id: String,
    /// Where it comes from (paper equation, ERRATA, the diagnoser's addition).
    pub paper: String,
    /// The relation, plain.
    pub text: String,
    /// The wheeldiag-core module that uses it ("" if none).
    pub core: String,
    /// An assumption rather than physics (a parameter taken as known, eq. 25's `k_x`).
    pub assumed: bool,
    /// Unknown variables (indices into [`Model::unknowns`]).
    pub unknowns: Set,
    /// Of those, the ones it cannot be solved for in a residual generator (not invertible or
    /// ill-conditioned there); only the test selection uses it.
    pub noninvertible: Set,
    /// Known variables (indices into [`Model::known`]).
    pub known: Vec<usize>,
    /// The fault that enters it (index into [`Model::faults`]).
    pub fault: Option<usize>,
    /// Set for a differential constraint.
    pub differential: Option<Differential>,
}

/// An implemented residual: a named equation set.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Residual {
    /// Its name (`r1`, `r13.fl`, `rtheta.fl`, ...).
    pub name: String,
    /// Where it comes from.
    pub paper: String,
    /// What it compares.
    pub text: String,
    /// The core module that computes it.
    pub core: String,
    /// Its equations.
    pub equations: Set,
}

/// Why fault `fault` cannot be isolated from the faults `from` in a scope (or only by tests
/// larger than the analysis proposes): the physics behind a structural result.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Reason {
    /// The fault (index into [`Model::faults`]).
    pub fault: usize,
    /// The faults it is not isolated from.
    pub from: Vec<usize>,
    /// `full`, `vehicle` or `any`.
    pub scope: String,
    /// The reason.
    pub text: String,
}

/// A validated structural model.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Model {
    /// Name.
    pub name: String,
    /// What it models.
    pub description: String,
    /// Known variables (measured signals, commands).
    pub known: Vec<Variable>,
    /// Unknown variables.
    pub unknowns: Vec<Variable>,
    /// Equations.
    pub equations: Vec<Equation>,
    /// The faults, in the order of [`FaultTarget::VEHICLE_TARGETS`].
    pub faults: Vec<FaultTarget>,
    /// The equation each fault enters.
    pub fault_equation: Vec<usize>,
    /// The implemented residuals.
    pub residuals: Vec<Residual>,
    /// Physical reasons for pairs that stay non-isolable.
    pub reasons: Vec<Reason>,
}

fn index(
    kind: &'static str,
    names: impl Iterator<Item = String>,
) -> Result<HashMap<String, usize>, ModelError> {
    let mut m = HashMap::new();
    for (i, n) in names.enumerate() {
        if m.insert(n.clone(), i).is_some() {
            return Err(ModelError::Duplicate { kind, name: n });
        }
    }
    Ok(m)
}

fn check_size(what: &'static str, count: usize) -> Result<(), ModelError> {
    if count > CAPACITY {
        return Err(ModelError::TooLarge {
            what,
            count,
            max: CAPACITY,
        });
    }
    Ok(())
}

impl Model {
    /// The diagnoser's model ([`WHEELDIAG_TOML`]).
    pub fn wheeldiag() -> Result<Model, ModelError> {
        Model::parse(WHEELDIAG_TOML, "model/wheeldiag.toml")
    }

    /// Reads and validates the model file `path` (of the schema of [`WHEELDIAG_TOML`]).
    pub fn load(path: &std::path::Path) -> Result<Model, ModelError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Read {
            file: file.clone(),
            source,
        })?;
        Model::parse(&text, &file)
    }

    /// Reads and validates a model file's text (`file` names it in errors).
    pub fn parse(text: &str, file: &str) -> Result<Model, ModelError> {
        let raw: RawModel = from_toml(text, file)?;
        let known = expand_variables(&raw.known)?;
        let unknown = expand_variables(&raw.unknown)?;
        let equations = expand_equations(&raw.equation)?;
        let residuals = expand_residuals(&raw.residual)?;
        let reasons = expand_reasons(&raw.reason)?;
        check_size("equations", equations.len())?;
        check_size("unknown variables", unknown.len())?;
        check_size("known variables", known.len())?;
        let known_ix = index("known", known.iter().map(|v| v.name.clone()))?;
        let unknown_ix = index("unknown", unknown.iter().map(|v| v.name.clone()))?;
        let eq_ix = index("equation", equations.iter().map(|e| e.id.clone()))?;
        index("residual", residuals.iter().map(|r| r.name.clone()))?;

        let faults: Vec<FaultTarget> = FaultTarget::VEHICLE_TARGETS.to_vec();
        let mut fault_equation: Vec<Option<usize>> = vec![None; faults.len()];
        let mut eqs = Vec::with_capacity(equations.len());
        for (i, e) in equations.iter().enumerate() {
            let undeclared = |name: &str, kind| ModelError::UndeclaredVariable {
                equation: e.id.clone(),
                name: name.to_string(),
                kind,
            };
            let mut unknowns = Set::EMPTY;
            for u in &e.unknowns {
                unknowns.insert(*unknown_ix.get(u).ok_or_else(|| undeclared(u, "unknown"))?);
            }
            let mut noninvertible = Set::EMPTY;
            for u in &e.noninvertible {
                let x = *unknown_ix.get(u).ok_or_else(|| undeclared(u, "unknown"))?;
                if !unknowns.contains(x) {
                    return Err(undeclared(u, "unknown (of this equation)"));
                }
                noninvertible.insert(x);
            }
            let mut k = Vec::new();
            for z in &e.known {
                k.push(*known_ix.get(z).ok_or_else(|| undeclared(z, "known"))?);
            }
            let fault = match &e.fault {
                None => None,
                Some(f) => {
                    let bad = || ModelError::UnknownFault {
                        equation: e.id.clone(),
                        target: f.clone(),
                    };
                    let t: FaultTarget = f.parse().map_err(|_| bad())?;
                    let fi = faults.iter().position(|x| *x == t).ok_or_else(bad)?;
                    if let Some(first) = fault_equation[fi] {
                        return Err(ModelError::FaultTwice {
                            target: t.to_string(),
                            first: equations[first].id.clone(),
                            second: e.id.clone(),
                        });
                    }
                    fault_equation[fi] = Some(i);
                    Some(fi)
                }
            };
            let differential = match (&e.derivative, &e.of) {
                (None, None) => None,
                (Some(d), Some(o)) => {
                    let bad = |reason| ModelError::Differential {
                        equation: e.id.clone(),
                        reason,
                    };
                    let d = *unknown_ix
                        .get(d)
                        .ok_or_else(|| bad("`derivative` is not a declared unknown"))?;
                    let o = *unknown_ix
                        .get(o)
                        .ok_or_else(|| bad("`of` is not a declared unknown"))?;
                    if d == o || unknowns != Set::of([d, o]) || !k.is_empty() || fault.is_some() {
                        return Err(bad(
                            "a differential constraint relates exactly `derivative` and `of`",
                        ));
                    }
                    Some(Differential {
                        derivative: d,
                        of: o,
                    })
                }
                _ => {
                    return Err(ModelError::Differential {
                        equation: e.id.clone(),
                        reason: "`derivative` and `of` go together",
                    });
                }
            };
            eqs.push(Equation {
                id: e.id.clone(),
                paper: e.paper.clone(),
                text: e.text.clone(),
                core: e.core.clone(),
                assumed: e.assumed,
                unknowns,
                noninvertible,
                known: k,
                fault,
                differential,
            });
        }
        let mut fe = Vec::with_capacity(faults.len());
        for (t, e) in faults.iter().zip(&fault_equation) {
            fe.push(e.ok_or_else(|| ModelError::FaultMissing {
                target: t.to_string(),
            })?);
        }

        let mut res = Vec::with_capacity(residuals.len());
        for r in &residuals {
            let mut set = Set::EMPTY;
            for pat in &r.equations {
                let missing = || ModelError::ResidualEquation {
                    residual: r.name.clone(),
                    equation: pat.clone(),
                };
                if let Some(stem) = pat.strip_suffix('*') {
                    let mut any = false;
                    for w in wheeldiag_core::Wheel::ALL {
                        if let Some(i) = eq_ix.get(&format!("{stem}{w}")) {
                            set.insert(*i);
                            any = true;
                        }
                    }
                    if !any {
                        return Err(missing());
                    }
                } else {
                    set.insert(*eq_ix.get(pat).ok_or_else(missing)?);
                }
            }
            res.push(Residual {
                name: r.name.clone(),
                paper: r.paper.clone(),
                text: r.text.clone(),
                core: r.core.clone(),
                equations: set,
            });
        }
        let fault_index = |entry: &str, f: &str| -> Result<usize, ModelError> {
            let bad = || ModelError::UnknownFault {
                equation: entry.to_string(),
                target: f.to_string(),
            };
            let t: FaultTarget = f.parse().map_err(|_| bad())?;
            faults.iter().position(|x| *x == t).ok_or_else(bad)
        };
        let mut why = Vec::with_capacity(reasons.len());
        for r in &reasons {
            let entry = format!("reason for {}", r.fault);
            if !["full", "vehicle", "any"].contains(&r.scope.as_str()) {
                return Err(ModelError::ReasonScope {
                    reason: entry,
                    scope: r.scope.clone(),
                });
            }
            let mut from = Vec::new();
            for f in &r.from {
                from.push(fault_index(&entry, f)?);
            }
            why.push(Reason {
                fault: fault_index(&entry, &r.fault)?,
                from,
                scope: r.scope.clone(),
                text: r.text.clone(),
            });
        }
        let model = Model {
            name: raw.name,
            description: raw.description,
            known: known
                .into_iter()
                .map(|v| Variable {
                    name: v.name,
                    channel: v.channel,
                    text: v.text,
                })
                .collect(),
            unknowns: unknown
                .into_iter()
                .map(|v| Variable {
                    name: v.name,
                    channel: v.channel,
                    text: v.text,
                })
                .collect(),
            equations: eqs,
            faults,
            fault_equation: fe,
            residuals: res,
            reasons: why,
        };
        for r in &model.residuals {
            model.check_testable(r)?;
        }
        Ok(model)
    }

    /// A residual's equations must form a testable set: all of them in its over-determined
    /// part, which is not empty.
    fn check_testable(&self, r: &Residual) -> Result<(), ModelError> {
        let rows = self.rows();
        let plus = crate::structure::plus(&rows, &r.equations);
        let outside = if plus.is_empty() {
            r.equations
        } else {
            r.equations.difference(&plus)
        };
        if outside.is_empty() {
            return Ok(());
        }
        Err(ModelError::ResidualNotTestable {
            residual: r.name.clone(),
            equations: outside
                .iter()
                .map(|e| self.equations[e].id.clone())
                .collect(),
        })
    }

    /// The structure: the unknown variables of each equation.
    pub fn rows(&self) -> Vec<Set> {
        self.equations.iter().map(|e| e.unknowns).collect()
    }

    /// The structure restricted to the unknowns each equation can be solved for.
    pub fn invertible_rows(&self) -> Vec<Set> {
        self.equations
            .iter()
            .map(|e| e.unknowns.difference(&e.noninvertible))
            .collect()
    }

    /// Every equation.
    pub fn all(&self) -> Set {
        Set::first(self.equations.len())
    }

    /// The faults of the equations `eqs`, as a mask (bit f = [`Model::faults`]`[f]`).
    pub fn faults_of(&self, eqs: &Set) -> u32 {
        eqs.iter()
            .filter_map(|e| self.equations.get(e).and_then(|x| x.fault))
            .fold(0, |m, f| m | (1 << f))
    }

    /// The known variables of the equations `eqs`, in index order.
    pub fn known_of(&self, eqs: &Set) -> Vec<usize> {
        let s: Set = eqs
            .iter()
            .filter_map(|e| self.equations.get(e))
            .flat_map(|x| x.known.iter().copied())
            .collect();
        s.iter().collect()
    }

    /// The equation with id `id`.
    pub fn equation(&self, id: &str) -> Option<usize> {
        self.equations.iter().position(|e| e.id == id)
    }

    /// The residual named `name`.
    pub fn residual(&self, name: &str) -> Option<&Residual> {
        self.residuals.iter().find(|r| r.name == name)
    }

    /// The index of fault `t`.
    pub fn fault(&self, t: FaultTarget) -> Option<usize> {
        self.faults.iter().position(|f| *f == t)
    }

    /// The model's reason why `fault` is not isolated from `from` in `scope`, if it has one.
    pub fn reason(&self, scope: &str, fault: usize, from: usize) -> Option<&str> {
        self.reasons
            .iter()
            .find(|r| {
                (r.scope == scope || r.scope == "any") && r.fault == fault && r.from.contains(&from)
            })
            .map(|r| r.text.as_str())
    }

    /// The equations whose known variables all satisfy `keep` (a scope: e.g. the equations
    /// that need only the vehicle log).
    pub fn equations_with_known(&self, keep: impl Fn(&Variable) -> bool) -> Set {
        self.equations
            .iter()
            .enumerate()
            .filter(|(_, e)| {
                e.known
                    .iter()
                    .all(|k| self.known.get(*k).is_some_and(&keep))
            })
            .map(|(i, _)| i)
            .collect()
    }
}

#[cfg(test)]
mod tests;

/// Deserialises a model file, naming the dotted key of a schema error (through
/// `serde_path_to_error`; the elements of an array count from 1, as in the scenario files).
fn from_toml(text: &str, file: &str) -> Result<RawModel, ModelError> {
    let err = |key: String, mut source: toml::de::Error| {
        source.set_input(Some(text));
        ModelError::Toml {
            file: file.to_string(),
            key,
            source: Box::new(source),
        }
    };
    let de = toml::Deserializer::parse(text).map_err(|e| err(String::new(), e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let mut key = String::new();
        for seg in e.path().iter() {
            match seg {
                serde_path_to_error::Segment::Seq { index } => {
                    key.push_str(&format!("[{}]", index + 1));
                }
                serde_path_to_error::Segment::Map { key: k } => {
                    if !key.is_empty() {
                        key.push('.');
                    }
                    key.push_str(k);
                }
                serde_path_to_error::Segment::Enum { variant } => {
                    if !key.is_empty() {
                        key.push('.');
                    }
                    key.push_str(variant);
                }
                serde_path_to_error::Segment::Unknown => key.push_str(".?"),
            }
        }
        err(key, e.into_inner())
    })
}
