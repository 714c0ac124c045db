//! The file schema of a structural model (TOML, unknown keys are errors) and the expansion of
//! its per-wheel templates: an entry with `wheels = [...]` becomes one entry per wheel with
//! `{W}` replaced by the wheel's name.

use super::ModelError;
use serde::Deserialize;
use wheeldiag_core::Wheel;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModel {
    pub name: String,
    pub description: String,
    #[serde(default)]
    pub known: Vec<RawVariable>,
    #[serde(default)]
    pub unknown: Vec<RawVariable>,
    #[serde(default)]
    pub equation: Vec<RawEquation>,
    #[serde(default)]
    pub residual: Vec<RawResidual>,
    #[serde(default)]
    pub reason: Vec<RawReason>,
}

/// `[[reason]]`: why a pair of faults is not isolable (or only by large tests).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawReason {
    pub fault: String,
    pub from: Vec<String>,
    #[serde(default)]
    pub wheels: Option<Vec<String>>,
    /// `full`, `vehicle` or `any`.
    pub scope: String,
    pub text: String,
}

/// `[[known]]`, `[[unknown]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVariable {
    pub name: String,
    #[serde(default)]
    pub wheels: Option<Vec<String>>,
    #[serde(default)]
    pub channel: Option<String>,
    #[serde(default)]
    pub text: String,
}

/// `[[equation]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEquation {
    pub id: String,
    #[serde(default)]
    pub wheels: Option<Vec<String>>,
    #[serde(default)]
    pub paper: String,
    #[serde(default)]
    pub text: String,
    pub unknowns: Vec<String>,
    #[serde(default)]
    pub noninvertible: Vec<String>,
    #[serde(default)]
    pub known: Vec<String>,
    #[serde(default)]
    pub fault: Option<String>,
    #[serde(default)]
    pub derivative: Option<String>,
    #[serde(default)]
    pub of: Option<String>,
    #[serde(default)]
    pub core: String,
    #[serde(default)]
    pub assumed: bool,
}

/// `[[residual]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawResidual {
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub names: Option<Vec<String>>,
    #[serde(default)]
    pub wheels: Option<Vec<String>>,
    #[serde(default)]
    pub paper: String,
    #[serde(default)]
    pub text: String,
    #[serde(default)]
    pub core: String,
    pub equations: Vec<String>,
}

fn sub(s: &str, w: &str) -> String {
    s.replace("{W}", w)
}

fn sub_all(v: &[String], w: &str) -> Vec<String> {
    v.iter().map(|s| sub(s, w)).collect()
}

fn sub_opt(v: &Option<String>, w: &str) -> Option<String> {
    v.as_ref().map(|s| sub(s, w))
}

/// The wheels of a template, checked; `None` for a plain entry (which must not use `{W}`).
fn wheels(
    entry: &str,
    wheels: &Option<Vec<String>>,
    uses_w: bool,
) -> Result<Option<Vec<String>>, ModelError> {
    match wheels {
        None if uses_w => Err(ModelError::TemplateWithoutWheels {
            entry: entry.to_string(),
        }),
        None => Ok(None),
        Some(ws) => {
            for w in ws {
                if Wheel::parse(w).is_none() {
                    return Err(ModelError::UnknownWheel {
                        entry: entry.to_string(),
                        wheel: w.clone(),
                    });
                }
            }
            Ok(Some(ws.clone()))
        }
    }
}

/// Expands variable templates.
pub fn expand_variables(v: &[RawVariable]) -> Result<Vec<RawVariable>, ModelError> {
    let mut out = Vec::new();
    for x in v {
        let uses = x.name.contains("{W}");
        match wheels(&x.name, &x.wheels, uses)? {
            None => out.push(x.clone()),
            Some(ws) => out.extend(ws.iter().map(|w| RawVariable {
                name: sub(&x.name, w),
                wheels: None,
                channel: sub_opt(&x.channel, w),
                text: sub(&x.text, w),
            })),
        }
    }
    Ok(out)
}

/// Expands equation templates.
pub fn expand_equations(v: &[RawEquation]) -> Result<Vec<RawEquation>, ModelError> {
    let mut out = Vec::new();
    for e in v {
        let uses = e.id.contains("{W}")
            || e.unknowns.iter().chain(&e.known).any(|s| s.contains("{W}"))
            || e.fault.as_deref().is_some_and(|f| f.contains("{W}"));
        match wheels(&e.id, &e.wheels, uses)? {
            None => out.push(e.clone()),
            Some(ws) => out.extend(ws.iter().map(|w| RawEquation {
                id: sub(&e.id, w),
                wheels: None,
                paper: sub(&e.paper, w),
                text: sub(&e.text, w),
                unknowns: sub_all(&e.unknowns, w),
                noninvertible: sub_all(&e.noninvertible, w),
                known: sub_all(&e.known, w),
                fault: sub_opt(&e.fault, w),
                derivative: sub_opt(&e.derivative, w),
                of: sub_opt(&e.of, w),
                core: sub(&e.core, w),
                assumed: e.assumed,
            })),
        }
    }
    Ok(out)
}

/// One residual after expansion: name and equation ids or patterns (`NAME_*`).
#[derive(Clone, Debug)]
pub struct ExpandedResidual {
    pub name: String,
    pub paper: String,
    pub text: String,
    pub core: String,
    pub equations: Vec<String>,
}

/// Expands residual templates (`names` by position, or `name` with `{W}`).
pub fn expand_residuals(v: &[RawResidual]) -> Result<Vec<ExpandedResidual>, ModelError> {
    let mut out = Vec::new();
    for r in v {
        let label = r
            .name
            .clone()
            .or_else(|| r.names.as_ref().map(|n| n.join(",")))
            .unwrap_or_default();
        let uses = label.contains("{W}") || r.equations.iter().any(|s| s.contains("{W}"));
        match wheels(&label, &r.wheels, uses)? {
            None => out.push(ExpandedResidual {
                name: label,
                paper: r.paper.clone(),
                text: r.text.clone(),
                core: r.core.clone(),
                equations: r.equations.clone(),
            }),
            Some(ws) => {
                for (k, w) in ws.iter().enumerate() {
                    let name = match (&r.names, &r.name) {
                        (Some(n), _) => {
                            n.get(k)
                                .cloned()
                                .ok_or_else(|| ModelError::ResidualEquation {
                                    residual: label.clone(),
                                    equation: format!("names has no entry for wheel {w}"),
                                })?
                        }
                        (None, Some(n)) => sub(n, w),
                        (None, None) => String::new(),
                    };
                    out.push(ExpandedResidual {
                        name,
                        paper: sub(&r.paper, w),
                        text: sub(&r.text, w),
                        core: sub(&r.core, w),
                        equations: sub_all(&r.equations, w),
                    });
                }
            }
        }
    }
    Ok(out)
}

/// Expands reason templates.
pub fn expand_reasons(v: &[RawReason]) -> Result<Vec<RawReason>, ModelError> {
    let mut out = Vec::new();
    for r in v {
        let uses = r.fault.contains("{W}") || r.from.iter().any(|s| s.contains("{W}"));
        match wheels(&r.fault, &r.wheels, uses)? {
            None => out.push(r.clone()),
            Some(ws) => out.extend(ws.iter().map(|w| RawReason {
                fault: sub(&r.fault, w),
                from: sub_all(&r.from, w),
                wheels: None,
                scope: r.scope.clone(),
                text: sub(&r.text, w),
            })),
        }
    }
    Ok(out)
}
