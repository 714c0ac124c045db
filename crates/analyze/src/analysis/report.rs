//! The serialisable result of [`analyze`](super::analyze): what `wheeldiag analyze` prints and
//! writes as JSON (schema [`SCHEMA`]).

use crate::isolability::PairCounts;
use crate::tables::Difference;
use serde::Serialize;
use std::collections::BTreeMap;

/// Version tag of the JSON output.
pub const SCHEMA: &str = "wheeldiag.analysis.v1";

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
    /// The structure itself: every equation with its unknown and known variables and its
    /// fault, for other tools (`scripts/analyze/fdt_check.py` builds the same model in
    /// faultdiagnosistoolbox from it).
    pub structure: Vec<EquationInfo>,
}

/// One equation of the model's structure.
#[derive(Clone, Debug, Serialize)]
pub struct EquationInfo {
    /// Its id in the model file.
    pub id: String,
    /// The unknown variables it contains.
    pub unknowns: Vec<String>,
    /// The known variables (log channels, commands) it contains.
    pub known: Vec<String>,
    /// The fault that enters it, if any.
    pub fault: Option<String>,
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
    /// Every ordered pair the implemented residuals do not isolate, with why.
    pub not_isolable: Vec<NotIsolable>,
}

/// An ordered pair the implemented residuals do not isolate: `fault` is not isolable from
/// `from`.
#[derive(Clone, Debug, Serialize)]
pub struct NotIsolable {
    /// The fault that cannot be told from `from`.
    pub fault: String,
    /// The other fault.
    pub from: String,
    /// The residuals sensitive to `fault` (each also sensitive to `from`).
    pub residuals: Vec<String>,
    /// Whether the model allows a test that isolates the pair.
    pub model_allows: bool,
    /// The proposed tests (scope `full`) that isolate it.
    pub tests: Vec<String>,
    /// The structural reason, in words.
    pub reason: String,
}

/// Table 2 (r1-r12) alone as a fault signature matrix, the paper's and the core's, with their
/// pair counts.
#[derive(Clone, Debug, Serialize)]
pub struct Table2Pairs {
    /// The paper's 13 columns.
    pub paper: PairCounts,
    /// [`wheeldiag_core::isolation::TABLE2`]'s 14 columns (the steering angle added).
    pub core: PairCounts,
    /// The paper's matrix.
    pub paper_matrix: SignatureMatrix,
    /// The core's matrix.
    pub core_matrix: SignatureMatrix,
}

/// A fault signature matrix: `rows[r][c]` is 1 when residual `r` is sensitive to fault column
/// `c`.
#[derive(Clone, Debug, Serialize)]
pub struct SignatureMatrix {
    /// Fault targets of the columns (a Table 2 column per target).
    pub columns: Vec<String>,
    /// One row per residual r1-r12.
    pub rows: Vec<Vec<u8>>,
}

impl SignatureMatrix {
    /// The matrix of per-residual fault masks `rows` over `columns`.
    pub fn of(columns: &[wheeldiag_core::id::FaultTarget], rows: &[u32]) -> SignatureMatrix {
        SignatureMatrix {
            columns: columns.iter().map(ToString::to_string).collect(),
            rows: rows
                .iter()
                .map(|m| {
                    (0..columns.len())
                        .map(|c| u8::from(m & (1 << c) != 0))
                        .collect()
                })
                .collect(),
        }
    }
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
    /// Their ids.
    pub equation_ids: Vec<String>,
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
    /// Selection cost (sum of equation weights, [`weight`](super::weight)).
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

/// Everything [`analyze`](super::analyze) finds.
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
