//! The error of overriding a diagnoser parameter by name (a scenario's `[diagnosis]` table).
//! It owns a copy of the key (no heap: a fixed buffer), so that it can outlive the caller's
//! string and still name the bad key.

use core::fmt;

/// Longest key kept verbatim in a [`ConfigError`]; longer keys are cut and end in `...`.
pub const KEY_CAPACITY: usize = 48;

/// What was wrong with an override.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigErrorKind {
    /// No parameter has this name.
    UnknownKey,
    /// The value is not finite or lies outside the parameter's range.
    InvalidValue,
}

/// A rejected parameter override or an inconsistent parameter set: the key and why.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct ConfigError {
    kind: ConfigErrorKind,
    key: [u8; KEY_CAPACITY],
    len: u8,
    truncated: bool,
    reason: &'static str,
}

impl ConfigError {
    /// An error about `key`; `reason` says what the key accepts.
    pub fn new(kind: ConfigErrorKind, key: &str, reason: &'static str) -> Self {
        let mut buf = [0u8; KEY_CAPACITY];
        // Cut at a char boundary so that `key()` stays valid UTF-8.
        let mut n = key.len().min(KEY_CAPACITY);
        while n > 0 && !key.is_char_boundary(n) {
            n -= 1;
        }
        let src = key.as_bytes().get(..n).unwrap_or(&[]);
        for (d, s) in buf.iter_mut().zip(src) {
            *d = *s;
        }
        ConfigError {
            kind,
            key: buf,
            len: n as u8,
            truncated: n < key.len(),
            reason,
        }
    }

    /// An unknown key.
    pub fn unknown(key: &str) -> Self {
        Self::new(ConfigErrorKind::UnknownKey, key, "no such parameter")
    }

    /// A value out of range for `key`.
    pub fn invalid(key: &str, reason: &'static str) -> Self {
        Self::new(ConfigErrorKind::InvalidValue, key, reason)
    }

    /// What went wrong.
    pub fn kind(&self) -> ConfigErrorKind {
        self.kind
    }

    /// The offending key (cut to [`KEY_CAPACITY`] bytes).
    pub fn key(&self) -> &str {
        let bytes = self.key.get(..usize::from(self.len)).unwrap_or(&[]);
        core::str::from_utf8(bytes).unwrap_or("")
    }

    /// What the key accepts.
    pub fn reason(&self) -> &'static str {
        self.reason
    }
}

impl fmt::Debug for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ConfigError")
            .field("kind", &self.kind)
            .field("key", &self.key())
            .field("reason", &self.reason)
            .finish()
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let dots = if self.truncated { "..." } else { "" };
        match self.kind {
            ConfigErrorKind::UnknownKey => {
                write!(f, "unknown diagnosis parameter `{}{dots}`", self.key())
            }
            ConfigErrorKind::InvalidValue => write!(
                f,
                "invalid value for diagnosis parameter `{}{dots}`: {}",
                self.key(),
                self.reason
            ),
        }
    }
}

impl core::error::Error for ConfigError {}

/// Checks that `value` is finite and `> 0`.
pub(crate) fn positive(key: &str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::invalid(key, "must be finite and > 0"))
    }
}

/// Checks that `value` is finite and `>= 0`.
pub(crate) fn non_negative(key: &str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::invalid(key, "must be finite and >= 0"))
    }
}

/// Checks that `value` is finite and in `[0, 0.9]` (a relative deviation).
pub(crate) fn fraction(key: &str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && (0.0..=0.9).contains(&value) {
        Ok(value)
    } else {
        Err(ConfigError::invalid(
            key,
            "must be finite and within [0, 0.9]",
        ))
    }
}

/// Reads a switch: exactly `0` or `1`.
pub(crate) fn switch(key: &str, value: f64) -> Result<bool, ConfigError> {
    if value == 0.0 {
        Ok(false)
    } else if value == 1.0 {
        Ok(true)
    } else {
        Err(ConfigError::invalid(key, "a switch: 0 (off) or 1 (on)"))
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn the_message_names_the_key() {
        let e = ConfigError::unknown("threshold.r13.c0");
        assert_eq!(e.key(), "threshold.r13.c0");
        assert!(e.to_string().contains("threshold.r13.c0"));
        let long = "x".repeat(100);
        let e = ConfigError::invalid(&long, "must be > 0");
        assert_eq!(e.key().len(), KEY_CAPACITY);
        assert!(e.to_string().contains("..."));
        // A multi-byte character across the cut is dropped whole.
        let s = std::format!("{}é", "a".repeat(KEY_CAPACITY - 1));
        assert_eq!(ConfigError::unknown(&s).key().len(), KEY_CAPACITY - 1);
    }
}
