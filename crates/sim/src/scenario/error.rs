//! The error of reading a scenario: names the key, the value and the line.

use std::fmt;

/// A scenario that cannot run, with where and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// 1-based line in the scenario file, when known.
    pub line: Option<usize>,
    /// Dotted key path, e.g. `fault[2].end` (the second `[[fault]]`: elements count from 1) or
    /// `vehicle.mass`; empty for a syntax error.
    pub key: String,
    /// What is wrong, including the offending value.
    pub message: String,
}

impl ScenarioError {
    pub(crate) fn new(
        line: Option<usize>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        ScenarioError {
            line,
            key: key.into(),
            message: message.into(),
        }
    }

    /// A TOML syntax or schema error, with its dotted key and the line of its span.
    pub(crate) fn from_toml(lines: &Lines, e: crate::tomlde::TomlError) -> Self {
        let line = e.span.map(|s| lines.line_of(s.start));
        ScenarioError::new(line, e.key, e.message)
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.key.is_empty()) {
            (Some(l), false) => write!(f, "line {l}: `{}`: {}", self.key, self.message),
            (Some(l), true) => write!(f, "line {l}: {}", self.message),
            (None, false) => write!(f, "`{}`: {}", self.key, self.message),
            (None, true) => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for ScenarioError {}

/// Maps byte offsets of a TOML source to 1-based line numbers.
#[derive(Debug, Clone)]
pub(crate) struct Lines {
    starts: Vec<usize>,
}

impl Lines {
    pub(crate) fn new(src: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(src.match_indices('\n').map(|(i, _)| i + 1));
        Lines { starts }
    }

    pub(crate) fn line_of(&self, offset: usize) -> usize {
        self.starts.partition_point(|&s| s <= offset).max(1)
    }
}
