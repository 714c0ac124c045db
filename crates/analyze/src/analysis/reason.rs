//! Why a pair of faults is not isolable: the model's own `[[reason]]` text, else the
//! structural fact from the Dulmage-Mendelsohn decomposition without the other fault's
//! equation.

use super::Ctx;
use crate::set::Set;
use crate::structure::dm;

/// The reason a pair is not isolable in a scope: the model's `[[reason]]` text if it has
/// one, else the structural fact.
pub(super) fn reason(ctx: &Ctx, name: &str, scope: &Set, i: usize, j: usize) -> String {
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

/// Why the implemented residuals do not isolate fault `i` from fault `j`: every residual
/// sensitive to `i` (`sigs`, one fault mask per residual) is sensitive to `j` too, so no
/// pattern of fired residuals points at `i` and away from `j` (a column of the fault
/// signature matrix inside another's). `tests` are the proposed tests that would isolate it;
/// `model_allows` whether the model has such a test at all (else `why` is its reason).
pub(super) fn signature_reason(
    ctx: &Ctx,
    sigs: &[u32],
    (i, j): (usize, usize),
    model_allows: bool,
    tests: &[String],
    why: Option<&str>,
) -> (Vec<String>, String) {
    let residuals: Vec<String> = sigs
        .iter()
        .zip(&ctx.model.residuals)
        .filter(|(s, _)| **s & (1 << i) != 0)
        .map(|(_, r)| r.name.clone())
        .collect();
    let (fi, fj) = (&ctx.names[i], &ctx.names[j]);
    let seen = if residuals.is_empty() {
        format!("no implemented residual is sensitive to {fi}")
    } else {
        format!(
            "every residual sensitive to {fi} ({}) is sensitive to {fj} too",
            residuals.join(", ")
        )
    };
    let fix = match (model_allows, tests.is_empty(), why) {
        (false, _, Some(w)) => format!("; the model allows no such test: {w}"),
        (false, _, None) => "; the model allows no such test".to_string(),
        (true, false, _) => format!("; proposed tests that isolate it: {}", tests.join(", ")),
        (true, true, Some(w)) => format!("; the model allows a test, none is proposed: {w}"),
        (true, true, None) => "; the model allows a test, none is proposed".to_string(),
    };
    (residuals, format!("{seen}{fix}"))
}
