//! Why a model file cannot be used. Every variant names the entry (equation, variable,
//! residual) at fault; a TOML syntax or schema error carries toml's line and column.

/// An error in a structural model file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The file cannot be read.
    #[error("cannot read {file}: {source}")]
    Read {
        /// The file's name.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML or not of the schema (unknown keys are errors).
    #[error("{file}: {}{source}", if key.is_empty() { String::new() } else { format!("`{key}`: ") })]
    Toml {
        /// The file's name.
        file: String,
        /// Dotted key of a schema error (`equation[3].unknown`, elements counted from 1); empty
        /// for a syntax error.
        key: String,
        /// toml's error, with line and column (boxed: it is large).
        source: Box<toml::de::Error>,
    },
    /// A template's `wheels` names no wheel of spec/scenario.md.
    #[error("{entry}: unknown wheel {wheel:?} (expected fl, fr, rl, rr)")]
    UnknownWheel {
        /// The entry.
        entry: String,
        /// The word.
        wheel: String,
    },
    /// `{W}` outside a template with `wheels`.
    #[error("{entry}: uses {{W}} but has no `wheels`")]
    TemplateWithoutWheels {
        /// The entry.
        entry: String,
    },
    /// Two entries of one kind with one name.
    #[error("{kind} {name:?} is defined twice")]
    Duplicate {
        /// `equation`, `unknown`, `known` or `residual`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// An equation lists a variable that is not declared (or is declared of the other kind).
    #[error("equation {equation}: {name:?} is not a declared {kind} variable")]
    UndeclaredVariable {
        /// The equation.
        equation: String,
        /// The variable.
        name: String,
        /// `unknown` or `known`: the list it was given in.
        kind: &'static str,
    },
    /// A fault that is not one of the 26 vehicle targets of spec/scenario.md.
    #[error("equation {equation}: {target:?} is not a vehicle fault target of spec/scenario.md")]
    UnknownFault {
        /// The equation.
        equation: String,
        /// The string.
        target: String,
    },
    /// A fault enters two equations (the model must give each fault its own equation).
    #[error("fault {target} enters both {first} and {second}")]
    FaultTwice {
        /// The target.
        target: String,
        /// The first equation.
        first: String,
        /// The second equation.
        second: String,
    },
    /// A vehicle fault target enters no equation.
    #[error("fault {target} enters no equation")]
    FaultMissing {
        /// The target.
        target: String,
    },
    /// A differential constraint is malformed.
    #[error("equation {equation}: {reason}")]
    Differential {
        /// The equation.
        equation: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// A residual lists an equation that does not exist.
    #[error("residual {residual}: no equation {equation:?}")]
    ResidualEquation {
        /// The residual.
        residual: String,
        /// The equation id or pattern.
        equation: String,
    },
    /// A residual's equations are not a testable set: some equation is not in its
    /// over-determined part, or it has none.
    #[error(
        "residual {residual}: equations {equations:?} are not in the over-determined part of its set"
    )]
    ResidualNotTestable {
        /// The residual.
        residual: String,
        /// The equations outside `M+` (all of them if `M+` is empty).
        equations: Vec<String>,
    },
    /// A reason's scope is not `full`, `vehicle` or `any`.
    #[error("{reason}: scope {scope:?} is not full, vehicle or any")]
    ReasonScope {
        /// The reason entry.
        reason: String,
        /// The word.
        scope: String,
    },
    /// More equations or variables than the analysis holds.
    #[error("the model has {count} {what}; at most {max} are supported")]
    TooLarge {
        /// `equations`, `unknown variables` or `known variables`.
        what: &'static str,
        /// How many.
        count: usize,
        /// The limit.
        max: usize,
    },
}
