//! The scopes of the analysis: parts of the model whose known signals come from one set of logs
//! (the vehicle log alone, each drive alone), and the summary of their MSO sets.

use super::{Ctx, MsoInfo};
use crate::model::Model;
use crate::mso::TooMany;
use crate::set::Set;
use std::collections::BTreeMap;

/// A scope of the model: its equations and what it stands for.
pub(super) struct Scope {
    pub(super) name: String,
    pub(super) description: String,
    pub(super) equations: Set,
}

pub(super) fn scopes(model: &Model) -> Vec<Scope> {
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

pub(super) fn mso_info(ctx: &Ctx, sets: Result<&[Set], TooMany>, limit: usize) -> MsoInfo {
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
