//! Fault signature tables of the implemented residuals, derived from the model (a residual is
//! sensitive to the faults of its equations), and their checks against the tables the core
//! holds: Table 2 ([`wheeldiag_core::isolation::TABLE2`], r1-r12 and 14 columns, the steering
//! column added), Table 3 ([`wheeldiag_core::lowlevel::PATTERNS`], r13, r14 for the phase-a,
//! phase-b and position sensors; r_θ, the extension by `f(L_θ)`, sees all three) and Table 6
//! (`wheeldiag_core::integrated`: a motor-sensor fault reaches the high level as its wheel's
//! torque column `H_W`, r_W and r_{8+W}; a torque fault reaches no low-level residual). Table 1
//! is Table 2's rows r1-r4.

use crate::model::Model;
use wheeldiag_core::id::{FaultTarget, MotorId, Wheel};
use wheeldiag_core::isolation::matrix::{COLUMNS, TABLE2};
use wheeldiag_core::lowlevel::{L1, L2, PATTERNS};

/// One cell where the model and the core's table disagree.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Difference {
    /// Which table.
    pub table: &'static str,
    /// The residual (row).
    pub residual: String,
    /// The fault (column).
    pub fault: String,
    /// Whether the model's residual is sensitive to the fault.
    pub model: bool,
    /// Whether the core's table marks it.
    pub core: bool,
}

/// The fault signature of every implemented residual (bit f = `model.faults[f]`).
pub fn signatures(model: &Model) -> Vec<u32> {
    model
        .residuals
        .iter()
        .map(|r| model.faults_of(&r.equations))
        .collect()
}

fn sensitive(model: &Model, residual: &str, t: FaultTarget) -> Option<bool> {
    let r = model.residual(residual)?;
    let f = model.fault(t)?;
    Some(model.faults_of(&r.equations) & (1 << f) != 0)
}

fn push(
    out: &mut Vec<Difference>,
    table: &'static str,
    residual: &str,
    t: FaultTarget,
    model: Option<bool>,
    core: bool,
) {
    let m = model.unwrap_or(false);
    if model.is_none() || m != core {
        out.push(Difference {
            table,
            residual: residual.to_string(),
            fault: t.to_string(),
            model: m,
            core,
        });
    }
}

/// Cells of Table 2 (r1-r12 × [`TABLE2`]'s 14 columns) where the model's residuals differ from
/// [`TABLE2`] (a residual missing from the model counts as a difference).
pub fn table2_differences(model: &Model) -> Vec<Difference> {
    let mut out = Vec::new();
    for c in 0..COLUMNS {
        let t = TABLE2.targets[c];
        for j in 0..12u32 {
            let name = format!("r{}", j + 1);
            let core = TABLE2.columns[c] & (1 << j) != 0;
            push(
                &mut out,
                "Table 2",
                &name,
                t,
                sensitive(model, &name, t),
                core,
            );
        }
    }
    out
}

/// The three low-level sensor targets of motor `m`, in [`PATTERNS`]' slot order.
fn slots(m: MotorId) -> [FaultTarget; 3] {
    [
        FaultTarget::CurrentA(m),
        FaultTarget::CurrentB(m),
        FaultTarget::Position(m),
    ]
}

/// Cells of Table 3 (r13, r14, r_θ of each motor × its three sensors) where the model differs
/// from [`PATTERNS`] (and from r_θ seeing every sensor of its motor).
pub fn table3_differences(model: &Model) -> Vec<Difference> {
    let mut out = Vec::new();
    for w in Wheel::ALL {
        let m = MotorId::Wheel(w);
        for (slot, t) in slots(m).into_iter().enumerate() {
            let p = PATTERNS.get(slot).copied().unwrap_or(0);
            for (name, core) in [
                (format!("r13.{w}"), p & L1 != 0),
                (format!("r14.{w}"), p & L2 != 0),
                (format!("rtheta.{w}"), true),
            ] {
                push(
                    &mut out,
                    "Table 3",
                    &name,
                    t,
                    sensitive(model, &name, t),
                    core,
                );
            }
        }
    }
    out
}

/// Cells of Table 6's structure where the model differs: each motor sensor of wheel W reaches
/// r1-r12 exactly as W's torque column of [`TABLE2`] (`H_W`), and W's torque fault reaches none
/// of the low-level residuals.
pub fn table6_differences(model: &Model) -> Vec<Difference> {
    let mut out = Vec::new();
    for w in Wheel::ALL {
        let m = MotorId::Wheel(w);
        let h = TABLE2.signature(FaultTarget::MotorTorque(m));
        for t in slots(m) {
            for j in 0..12u32 {
                let name = format!("r{}", j + 1);
                push(
                    &mut out,
                    "Table 6",
                    &name,
                    t,
                    sensitive(model, &name, t),
                    h & (1 << j) != 0,
                );
            }
        }
        let torque = FaultTarget::MotorTorque(m);
        for x in Wheel::ALL {
            for name in [
                format!("r13.{x}"),
                format!("r14.{x}"),
                format!("rtheta.{x}"),
            ] {
                push(
                    &mut out,
                    "Table 6",
                    &name,
                    torque,
                    sensitive(model, &name, torque),
                    false,
                );
            }
        }
    }
    out
}

/// The paper's Table 2 as a fault signature matrix: [`TABLE2`] without the steering column,
/// which is the printed table (checked cell by cell in wheeldiag-report's `paper::tables`).
/// Returns the 13 targets and, per residual r1-r12, its mask over them.
pub fn paper_table2() -> (Vec<FaultTarget>, Vec<u32>) {
    let cols: Vec<usize> = (0..COLUMNS)
        .filter(|c| TABLE2.targets[*c] != FaultTarget::Steer)
        .collect();
    let targets = cols.iter().map(|c| TABLE2.targets[*c]).collect();
    let rows = (0..12)
        .map(|j| {
            cols.iter()
                .enumerate()
                .filter(|(_, c)| TABLE2.columns[**c] & (1 << j) != 0)
                .fold(0u32, |m, (k, _)| m | (1 << k))
        })
        .collect();
    (targets, rows)
}

/// [`TABLE2`] (14 columns) as a fault signature matrix: targets and per-residual masks.
pub fn core_table2() -> (Vec<FaultTarget>, Vec<u32>) {
    let targets = TABLE2.targets.to_vec();
    let rows = (0..12)
        .map(|j| {
            (0..COLUMNS)
                .filter(|c| TABLE2.columns[*c] & (1 << j) != 0)
                .fold(0u32, |m, c| m | (1 << c))
        })
        .collect();
    (targets, rows)
}
