//! Text and markdown renderings of an [`Analysis`] (the JSON one is its serde form).
//!
//! Both print the same sections: the model, the fault signatures of the implemented residuals
//! (Tables 1-3 and 6 as implemented, with their check against the core), detectability and
//! isolability (the model, the implemented residuals, with the proposed tests), the one-way
//! pairs, the MSO sets per scope, the proposed tests and the pairs that stay non-isolable.
//! Markdown adds each proposed test's equations in plain form.

use crate::analysis::{Analysis, Matrix, Proposal};
use crate::model::Model;
use std::fmt::Write;

/// A short column label of a fault target (`ax`, `ω.fl`, `T.rr`, `ia.fl`, ...).
pub fn short(fault: &str) -> String {
    let w = |s: &str| s.rsplit('.').next().unwrap_or("").to_string();
    match fault {
        "sensor.ax" => "ax".into(),
        "sensor.ay" => "ay".into(),
        "sensor.yaw_rate" => "ψ̇".into(),
        "sensor.vx" => "vx".into(),
        "sensor.vx_gps" => "gps".into(),
        "sensor.steer" => "δ".into(),
        f if f.starts_with("sensor.wheel_speed.") => format!("ω.{}", w(f)),
        f if f.ends_with(".torque") => format!("T.{}", f.split('.').nth(1).unwrap_or("")),
        f if f.ends_with(".current_a") => format!("ia.{}", f.split('.').nth(1).unwrap_or("")),
        f if f.ends_with(".current_b") => format!("ib.{}", f.split('.').nth(1).unwrap_or("")),
        f if f.ends_with(".position") => format!("θ.{}", f.split('.').nth(1).unwrap_or("")),
        f => f.to_string(),
    }
}

/// Display width of a label: combining marks (the dot of `ψ̇`) take no column.
fn width(s: &str) -> usize {
    s.chars()
        .filter(|c| !('\u{0300}'..='\u{036F}').contains(c))
        .count()
}

fn pad(s: &str, n: usize) -> String {
    let len = width(s);
    if len >= n {
        s.to_string()
    } else {
        format!("{s}{}", " ".repeat(n - len))
    }
}

/// The fault signature table: one row per residual, `X` where it is sensitive.
fn signature_table(a: &Analysis, md: bool) -> String {
    let labels: Vec<String> = a.faults.iter().map(|f| short(f)).collect();
    let mut s = String::new();
    if md {
        let _ = writeln!(s, "| residual | {} |", labels.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(labels.len()));
        for r in &a.residuals {
            let cells: Vec<&str> = a
                .faults
                .iter()
                .map(|f| if r.faults.contains(f) { "X" } else { "" })
                .collect();
            let _ = writeln!(s, "| {} | {} |", r.name, cells.join(" | "));
        }
    } else {
        let _ = writeln!(
            s,
            "{} {}",
            pad("", 10),
            labels.iter().map(|l| pad(l, 6)).collect::<String>()
        );
        for r in &a.residuals {
            let cells: String = a
                .faults
                .iter()
                .map(|f| pad(if r.faults.contains(f) { "X" } else { "." }, 6))
                .collect();
            let _ = writeln!(s, "{} {cells}", pad(&r.name, 10));
        }
    }
    s
}

/// An isolability matrix: `X` where the row's fault is NOT isolable from the column's (the
/// toolbox's picture), `·` where it is, `-` on the diagonal.
fn matrix(a: &Analysis, m: &Matrix, md: bool) -> String {
    let labels: Vec<String> = a.faults.iter().map(|f| short(f)).collect();
    let mut s = String::new();
    let cell = |i: usize, j: usize| -> &'static str {
        if i == j {
            "-"
        } else if m.isolable[i][j] == 1 {
            "·"
        } else {
            "X"
        }
    };
    if md {
        let _ = writeln!(s, "| fault \\ from | {} |", labels.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(labels.len()));
        for (i, l) in labels.iter().enumerate() {
            let row: Vec<&str> = (0..labels.len()).map(|j| cell(i, j)).collect();
            let _ = writeln!(s, "| {l} | {} |", row.join(" | "));
        }
    } else {
        let _ = writeln!(
            s,
            "{} {}",
            pad("", 7),
            labels.iter().map(|l| pad(l, 6)).collect::<String>()
        );
        for (i, l) in labels.iter().enumerate() {
            let row: String = (0..labels.len()).map(|j| pad(cell(i, j), 6)).collect();
            let _ = writeln!(s, "{} {row}", pad(l, 7));
        }
    }
    s
}

fn counts(m: &Matrix) -> String {
    format!(
        "{} pairs isolable both ways, {} one way only, {} neither; undetectable: {}",
        m.counts.both,
        m.counts.one_way,
        m.counts.neither,
        if m.undetectable.is_empty() {
            "none".to_string()
        } else {
            m.undetectable.join(", ")
        }
    )
}

fn heading(s: &mut String, md: bool, level: usize, title: &str) {
    if md {
        let _ = writeln!(s, "\n{} {title}\n", "#".repeat(level));
    } else {
        let _ = writeln!(s, "\n== {title}");
    }
}

fn proposal(s: &mut String, p: &Proposal, model: Option<&Model>, md: bool) {
    let _ = writeln!(
        s,
        "{}: {} required pairs, {} candidate tests, {} chosen ({}); with them: {}.",
        p.description,
        p.required,
        p.candidates,
        p.tests.len(),
        if p.minimal {
            "the cheapest cover of these candidates"
        } else {
            "weighted greedy cover, the exact search did not finish"
        },
        counts(&p.with_tests)
    );
    for t in &p.tests {
        if md {
            let _ = writeln!(
                s,
                "\n**{}** ({} equations, residual equation `{}`, cost {}, covers {} pairs): \
                 sensitive to {}; compares {}.",
                t.name,
                t.equations.len(),
                t.residual_equation,
                t.cost,
                t.covers,
                t.faults
                    .iter()
                    .map(|f| format!("`{f}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
                t.signals
                    .iter()
                    .map(|f| format!("`{f}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            if let Some(m) = model {
                let _ = writeln!(s);
                for id in &t.equations {
                    if let Some(e) = m.equation(id).and_then(|i| m.equations.get(i)) {
                        let _ = writeln!(s, "- `{id}` ({}): {}", e.paper, e.text);
                    }
                }
            }
        } else {
            let _ = writeln!(
                s,
                "  {} [{} eqs, residual {}, cost {}, covers {}] faults: {}\n      signals: {}\n      equations: {}",
                t.name,
                t.equations.len(),
                t.residual_equation,
                t.cost,
                t.covers,
                t.faults
                    .iter()
                    .map(|f| short(f))
                    .collect::<Vec<_>>()
                    .join(" "),
                t.signals.join(" "),
                t.equations.join(" ")
            );
        }
    }
    if !p.uncovered.is_empty() {
        let _ = writeln!(s, "\nRequired pairs no proposed test isolates:");
        for u in &p.uncovered {
            let _ = writeln!(
                s,
                "{} {} from {}: {}",
                if md { "-" } else { " " },
                u.fault,
                u.from,
                u.reason
            );
        }
    }
}

fn render(a: &Analysis, model: Option<&Model>, md: bool) -> String {
    let mut s = String::new();
    if md {
        let _ = writeln!(
            s,
            "## `wheeldiag analyze`: the structural analysis of {}",
            a.model.name
        );
    } else {
        let _ = writeln!(s, "wheeldiag analyze: {}", a.model.name);
    }
    let _ = writeln!(
        s,
        "\nModel: {} equations, {} unknowns, {} known signals, {} faults; structural redundancy \
         {} (M+ {} equations in {} unknowns; M0: {}; M-: {}).",
        a.model.equations,
        a.model.unknowns,
        a.model.known,
        a.model.faults,
        a.dm.redundancy,
        a.dm.plus,
        a.dm.plus_unknowns,
        if a.dm.zero.is_empty() {
            "none".into()
        } else {
            a.dm.zero.join(" ")
        },
        if a.dm.minus.is_empty() {
            "none".into()
        } else {
            a.dm.minus.join(" ")
        },
    );

    heading(
        &mut s,
        md,
        3,
        "Fault signatures of the implemented residuals (Tables 1-3 and 6 as implemented)",
    );
    if md {
        s.push_str(&signature_table(a, true));
    } else {
        s.push_str(&signature_table(a, false));
    }
    let _ = writeln!(
        s,
        "\nAgainst the core's tables (Table 2 = isolation::TABLE2, Table 3 = lowlevel::PATTERNS, \
         Table 6's H_W): {}.",
        if a.table_differences.is_empty() {
            "equal, cell by cell".to_string()
        } else {
            format!("{} differences", a.table_differences.len())
        }
    );
    for d in &a.table_differences {
        let _ = writeln!(
            s,
            "  {}: {} / {}: model {}, core {}",
            d.table, d.residual, d.fault, d.model, d.core
        );
    }

    heading(&mut s, md, 3, "Detectability and isolability");
    let _ = writeln!(
        s,
        "- the model (every test it allows): {}",
        counts(&a.model_isolability)
    );
    let _ = writeln!(
        s,
        "- the implemented residuals: {}",
        counts(&a.implemented.matrix)
    );
    if let Some(p) = a.proposals.first() {
        let _ = writeln!(
            s,
            "- the implemented residuals and the proposed tests {}: {}",
            p.tests
                .iter()
                .map(|t| t.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            counts(&p.with_tests)
        );
    }
    let _ = writeln!(
        s,
        "- Table 2 alone as a fault signature matrix: the paper's 13 columns {} one-way pairs \
         (the toolbox's 42 of the issue), the core's 14 columns {}.",
        a.table2.paper.one_way, a.table2.core.one_way
    );
    let _ = writeln!(
        s,
        "\nPairs the implemented residuals do not isolate ({} ordered pairs; `A from B`: A is \
         not isolable from B), with the structural reason:\n",
        a.implemented.not_isolable.len()
    );
    for p in &a.implemented.not_isolable {
        let _ = writeln!(
            s,
            "{} {} from {}: {}",
            if md { "-" } else { " " },
            p.fault,
            p.from,
            p.reason
        );
    }
    let _ = writeln!(
        s,
        "\nIsolability matrix of the implemented residuals (X: the row's fault is not isolable from the column's):\n"
    );
    if md {
        s.push_str(&matrix(a, &a.implemented.matrix, true));
    } else {
        s.push_str(&matrix(a, &a.implemented.matrix, false));
    }
    if let Some(p) = a.proposals.first() {
        let _ = writeln!(
            s,
            "\nWith the proposed tests {}:\n",
            p.tests
                .iter()
                .map(|t| t.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
        s.push_str(&matrix(a, &p.with_tests, md));
    }

    heading(
        &mut s,
        md,
        3,
        "MSO sets (Krysander, Åslund and Nyberg 2008)",
    );
    for sc in &a.scopes {
        let count = match sc.mso.count {
            Some(c) => c.to_string(),
            None => format!("more than {}", sc.mso.limit),
        };
        let (lo, hi) = (
            sc.mso.sizes.keys().next().copied().unwrap_or(0),
            sc.mso.sizes.keys().last().copied().unwrap_or(0),
        );
        let _ = writeln!(
            s,
            "{} {}: {} MSO sets of {}-{} equations (redundancy {}, {} of {} equations over-determined); {}",
            if md { "-" } else { " " },
            sc.name,
            count,
            lo,
            hi,
            sc.redundancy,
            sc.plus,
            sc.equations,
            sc.description
        );
    }
    let lower: usize = a.scopes.iter().filter_map(|s| s.mso.count).sum();
    let _ = writeln!(
        s,
        "\nThe whole model (redundancy {}) is not enumerated: each wheel's alternatives (its \
         speed from the sensor or the rotor, its torque from the command or the motor model) \
         multiply through the shared k_x, speed and yaw rate. The scopes' MSO sets are MSO sets \
         of the whole model too, so it has more than {} of them. The proposed tests come from a \
         directed search (one MSO set per required pair and removal order) and from the \
         scopes' sets.",
        a.dm.redundancy, lower
    );

    for p in &a.proposals {
        heading(&mut s, md, 3, &format!("Proposed tests: {}", p.scope));
        proposal(&mut s, p, model, md);
    }

    heading(&mut s, md, 3, "Pairs the structure cannot isolate");
    if a.non_isolable.is_empty() {
        let _ = writeln!(s, "None.");
    }
    let mut last = String::new();
    for n in &a.non_isolable {
        if n.scope != last {
            let _ = writeln!(s, "\nScope {}:", n.scope);
            last = n.scope.clone();
        }
        let _ = writeln!(
            s,
            "{} {} from {}: {}",
            if md { "-" } else { " " },
            n.fault,
            n.from,
            n.reason
        );
    }
    s
}

/// Plain text for a terminal.
pub fn text(a: &Analysis) -> String {
    render(a, None, false)
}

/// Markdown, with the proposed tests' equations from `model` (docs/analysis.md).
pub fn markdown(a: &Analysis, model: &Model) -> String {
    render(a, Some(model), true)
}
