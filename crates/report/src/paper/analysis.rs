//! The report's "Structural analysis" section: what `wheeldiag analyze` finds
//! ([`wheeldiag_analyze::analyze`] on the diagnoser's model, `crates/analyze/model/wheeldiag.toml`),
//! as tables for the page: the fault signatures of r1-r14 and r_θ (Tables 1-3 and 6 as
//! implemented), detectability, the isolability matrix with each pair the residuals do not
//! isolate and its structural reason, the MSO sets per scope and the proposed added tests.

use crate::Result;
use serde::Serialize;
use wheeldiag_analyze::format::short;
use wheeldiag_analyze::{Analysis, Model, Options};

/// One row of a 0/1 table.
#[derive(Clone, Debug, Serialize)]
pub struct CellRow {
    /// Row label.
    pub label: String,
    /// Cells: `x` (marked), `` (not), `-` (diagonal).
    pub cells: Vec<&'static str>,
}

/// A pair the implemented residuals do not isolate.
#[derive(Clone, Debug, Serialize)]
pub struct PairView {
    /// The fault that cannot be told from `from`.
    pub fault: String,
    /// The other fault.
    pub from: String,
    /// Why, and what would isolate it.
    pub reason: String,
}

/// A scope's MSO sets.
#[derive(Clone, Debug, Serialize)]
pub struct ScopeView {
    /// Scope name.
    pub name: String,
    /// Which signals.
    pub description: String,
    /// Number of MSO sets (or "more than N").
    pub count: String,
    /// Smallest and largest, in equations.
    pub sizes: String,
    /// Structural redundancy.
    pub redundancy: usize,
}

/// A proposed added test.
#[derive(Clone, Debug, Serialize)]
pub struct TestView {
    /// `T1`, ...
    pub name: String,
    /// Its fault signature (short labels).
    pub faults: String,
    /// The signals it compares.
    pub signals: String,
    /// Number of equations.
    pub equations: usize,
}

/// The whole section.
#[derive(Clone, Debug, Serialize)]
pub struct AnalysisView {
    /// Model size and redundancy, one sentence.
    pub model: String,
    /// Short fault labels, the tables' columns.
    pub columns: Vec<String>,
    /// Full fault target names, the columns' tooltips.
    pub targets: Vec<String>,
    /// The fault signature table: one row per residual.
    pub signatures: Vec<CellRow>,
    /// Whether the signatures equal the core's Tables 2, 3 and 6 cell by cell.
    pub tables_equal: bool,
    /// Pair counts: the model, the implemented residuals, with the proposed tests.
    pub counts: Vec<(String, String)>,
    /// Undetectable faults of the implemented residuals (empty: none).
    pub undetectable: Vec<String>,
    /// The isolability matrix of the implemented residuals (`x`: row not isolable from column).
    pub isolability: Vec<CellRow>,
    /// The ordered pairs the implemented residuals do not isolate, with the reason.
    pub not_isolable: Vec<PairView>,
    /// MSO sets per scope.
    pub scopes: Vec<ScopeView>,
    /// The proposed tests with every signal.
    pub tests: Vec<TestView>,
    /// Pairs no proposed test isolates, with the reason.
    pub uncovered: Vec<PairView>,
}

fn counts_text(c: &wheeldiag_analyze::isolability::PairCounts) -> String {
    format!(
        "{} both ways, {} one way only, {} neither",
        c.both, c.one_way, c.neither
    )
}

fn matrix_rows(labels: &[String], m: &[Vec<u8>]) -> Vec<CellRow> {
    labels
        .iter()
        .enumerate()
        .map(|(i, l)| CellRow {
            label: l.clone(),
            cells: (0..labels.len())
                .map(|j| match (i == j, m.get(i).and_then(|r| r.get(j))) {
                    (true, _) => "-",
                    (false, Some(1)) => "",
                    _ => "x",
                })
                .collect(),
        })
        .collect()
}

/// The section's data from an analysis.
pub fn view(a: &Analysis) -> AnalysisView {
    let columns: Vec<String> = a.faults.iter().map(|f| short(f)).collect();
    let signatures = a
        .residuals
        .iter()
        .map(|r| CellRow {
            label: r.name.clone(),
            cells: a
                .faults
                .iter()
                .map(|f| if r.faults.contains(f) { "x" } else { "" })
                .collect(),
        })
        .collect();
    let mut counts = vec![
        (
            "the model (every test it allows)".to_string(),
            counts_text(&a.model_isolability.counts),
        ),
        (
            "the implemented residuals r1–r14, r<sub>θ</sub>".to_string(),
            counts_text(&a.implemented.matrix.counts),
        ),
    ];
    let full = a.proposals.first();
    if let Some(p) = full {
        counts.push((
            format!("with the {} proposed tests", p.tests.len()),
            counts_text(&p.with_tests.counts),
        ));
    }
    let pair = |fault: &str, from: &str, reason: &str| PairView {
        fault: fault.to_string(),
        from: from.to_string(),
        reason: reason.to_string(),
    };
    AnalysisView {
        model: format!(
            "{} equations in {} unknowns, {} known signals, {} faults; structural redundancy {}.",
            a.model.equations, a.model.unknowns, a.model.known, a.model.faults, a.dm.redundancy
        ),
        columns: columns.clone(),
        targets: a.faults.clone(),
        signatures,
        tables_equal: a.table_differences.is_empty(),
        counts,
        undetectable: a.implemented.matrix.undetectable.clone(),
        isolability: matrix_rows(&columns, &a.implemented.matrix.isolable),
        not_isolable: a
            .implemented
            .not_isolable
            .iter()
            .map(|p| pair(&p.fault, &p.from, &p.reason))
            .collect(),
        scopes: a
            .scopes
            .iter()
            .map(|s| ScopeView {
                name: s.name.clone(),
                description: s.description.clone(),
                count: s
                    .mso
                    .count
                    .map_or_else(|| format!("more than {}", s.mso.limit), |c| c.to_string()),
                sizes: match (s.mso.sizes.keys().next(), s.mso.sizes.keys().last()) {
                    (Some(lo), Some(hi)) => format!("{lo}–{hi}"),
                    _ => "–".into(),
                },
                redundancy: s.redundancy,
            })
            .collect(),
        tests: full
            .map(|p| {
                p.tests
                    .iter()
                    .map(|t| TestView {
                        name: t.name.clone(),
                        faults: t
                            .faults
                            .iter()
                            .map(|f| short(f))
                            .collect::<Vec<_>>()
                            .join(" "),
                        signals: t.signals.join(" "),
                        equations: t.equations.len(),
                    })
                    .collect()
            })
            .unwrap_or_default(),
        uncovered: full
            .map(|p| {
                p.uncovered
                    .iter()
                    .map(|u| pair(&u.fault, &u.from, &u.reason))
                    .collect()
            })
            .unwrap_or_default(),
    }
}

/// Analyses the diagnoser's built-in model, for the page.
pub fn diagnoser() -> Result<AnalysisView> {
    let model = Model::wheeldiag()?;
    let a = wheeldiag_analyze::analyze(&model, &Options::default())?;
    Ok(view(&a))
}
