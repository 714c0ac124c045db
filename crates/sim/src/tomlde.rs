//! Deserialising a TOML file so that a schema error names its dotted key as well as its place.
//!
//! `toml::from_str` reports where a wrong value is (a byte span) but not under which key: a
//! `kind = 5` gives "invalid type: integer `5`, expected a string". [`from_str`] runs the same
//! deserialisation through [`serde_path_to_error`], which records the path of map keys and
//! sequence indices down to the failure, and turns it into the dotted key the validators of the
//! scenario and campaign files use: `kind`, `driver.throttle`, `fault[2].value`,
//! `magnitude.sensor.ax.stuck` (keys are joined by `.` as written, without TOML's quotes, and
//! array elements are counted from 1, as those validators name them).
//!
//! [`toml::Spanned`] deserialises as a private map of `$__serde_spanned_private_*` fields; those
//! segments are dropped from the path (they are no key of the file).

use serde::de::{Deserialize, DeserializeOwned};
use serde_path_to_error::{Path, Segment};
use std::ops::Range;

/// A TOML file that does not parse or does not fit its schema.
#[derive(Debug, Clone, PartialEq)]
pub struct TomlError {
    /// Dotted key of the failing value (`fault[2].value`); for an unknown key, that key; for a
    /// missing key, the table that lacks it; empty for a syntax error or an error at the root.
    pub key: String,
    /// Byte range in the source, when toml knows it.
    pub span: Option<Range<usize>>,
    /// toml's (or serde's) message, e.g. "invalid type: integer `5`, expected a string".
    pub message: String,
}

impl std::fmt::Display for TomlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "`{}`: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for TomlError {}

impl TomlError {
    fn new(key: String, source: &toml::de::Error) -> Self {
        TomlError {
            key,
            span: source.span(),
            message: source.message().to_string(),
        }
    }
}

/// Parses `src` as TOML and deserialises a `T` from it; an error names the key (see
/// [`TomlError::key`]).
pub fn from_str<'de, T: Deserialize<'de>>(src: &'de str) -> Result<T, TomlError> {
    let de = toml::Deserializer::parse(src).map_err(|e| TomlError::new(String::new(), &e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let key = dotted(e.path());
        TomlError::new(key, e.inner())
    })
}

/// Deserialises a `T` from a TOML value (a table of overrides laid over a preset); an error
/// names the key. No source text: [`TomlError::span`] is `None`.
pub fn from_value<T: DeserializeOwned>(value: toml::Value) -> Result<T, TomlError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let key = dotted(e.path());
        TomlError::new(key, e.inner())
    })
}

/// The prefix of the fields through which `toml::Spanned` deserialises (serde_spanned's).
const SPANNED_FIELD: &str = "$__serde_spanned_private";

/// `path` as a dotted key: map keys joined by `.`, array elements as `[i]` counted from 1 (the
/// first `[[fault]]` is `fault[1]`, as the scenario validator counts), [`toml::Spanned`]'s own
/// fields left out.
pub fn dotted(path: &Path) -> String {
    let mut out = String::new();
    for seg in path.iter() {
        let key = match seg {
            Segment::Seq { index } => {
                out.push_str(&format!("[{}]", index + 1));
                continue;
            }
            Segment::Map { key } if key.starts_with(SPANNED_FIELD) => continue,
            Segment::Map { key } => key.as_str(),
            Segment::Enum { variant } => variant.as_str(),
            Segment::Unknown => "?",
        };
        if !out.is_empty() {
            out.push('.');
        }
        out.push_str(key);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;
    use std::collections::BTreeMap;
    use toml::Spanned;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        kind: Option<Spanned<String>>,
        #[serde(default)]
        item: Vec<Spanned<Item>>,
        table: Option<BTreeMap<String, Spanned<f64>>>,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Item {
        name: Spanned<String>,
        value: Option<Spanned<f64>>,
    }

    fn err(src: &str) -> TomlError {
        match from_str::<Doc>(src) {
            Ok(d) => panic!("{src:?} parsed: {d:?}"),
            Err(e) => e,
        }
    }

    #[test]
    fn a_wrong_type_names_its_key_through_spanned() {
        let e = err("\nkind = 5\n");
        assert_eq!(e.key, "kind");
        assert_eq!(e.message, "invalid type: integer `5`, expected a string");
        assert_eq!(e.span, Some(8..9));
    }

    #[test]
    fn array_of_tables_names_the_index() {
        let e = err("[[item]]\nname = 'a'\n[[item]]\nname = 'b'\nvalue = 'x'\n");
        assert_eq!(e.key, "item[2].value");
    }

    #[test]
    fn quoted_keys_are_joined_as_written() {
        let e = err("[table]\n\"drive.fl\" = true\n");
        assert_eq!(e.key, "table.drive.fl");
    }

    #[test]
    fn unknown_and_missing_keys() {
        assert_eq!(
            err("[[item]]\nname = 'a'\nbogus = 1\n").key,
            "item[1].bogus"
        );
        let e = err("[[item]]\nvalue = 1.0\n");
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            ("item[1]", "missing field `name`")
        );
    }

    #[test]
    fn a_syntax_error_has_no_key_but_a_span() {
        let e = err("kind = \n");
        assert_eq!(e.key, "");
        assert!(e.span.is_some());
    }

    #[test]
    fn from_value_names_the_key() {
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Params {
            mass: f64,
            wheel: BTreeMap<String, f64>,
        }
        let v: toml::Value = toml::from_str("mass = 1.0\n[wheel]\nradius = 'no'\n")
            .unwrap_or_else(|e| panic!("{e}"));
        let e = from_value::<Params>(v).err().map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("`wheel.radius`: invalid type: string \"no\", expected f64")
        );
    }
}
