//! Built-in parameter presets (vehicle, motor, sensors), embedded TOML files with the unit and
//! the source of every number (DESIGN.md: parameters live in presets, not in code).
//!
//! A preset file looks like
//!
//! ```toml
//! name = "e-class-sedan"
//! description = "what it models"
//! [param]
//! mass = { value = 1850.0, unit = "kg", source = "where the number comes from" }
//! ```
//!
//! [`Preset::values`] flattens `[param]` to `{ mass = 1850.0, ... }`, the table that a
//! parameter struct (`VehicleParams`, `MotorParams`, ...) deserialises from, after a scenario's
//! overrides by name have been laid over it.

use serde::de::DeserializeOwned;

/// Which family of presets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PresetKind {
    /// `[vehicle]`: chassis, tires, aerodynamics.
    Vehicle,
    /// `[motor]`: IPMSM, inverter and current controller.
    Motor,
    /// `[sensors]`: noise, bias and quantisation of every measured channel.
    Sensors,
}

impl PresetKind {
    /// The scenario table this kind of preset configures.
    pub const fn table(self) -> &'static str {
        match self {
            PresetKind::Vehicle => "vehicle",
            PresetKind::Motor => "motor",
            PresetKind::Sensors => "sensors",
        }
    }
}

const VEHICLE: &[(&str, &str)] = &[(
    "e-class-sedan",
    include_str!("../../presets/vehicle/e-class-sedan.toml"),
)];
const MOTOR: &[(&str, &str)] = &[
    (
        "ac6-100kw-ipmsm",
        include_str!("../../presets/motor/ac6-100kw-ipmsm.toml"),
    ),
    (
        "lab-pmsm",
        include_str!("../../presets/motor/lab-pmsm.toml"),
    ),
];
const SENSORS: &[(&str, &str)] = &[(
    "production",
    include_str!("../../presets/sensors/production.toml"),
)];

/// Names of the built-in presets of a kind, in listing order.
pub fn names(kind: PresetKind) -> impl Iterator<Item = &'static str> {
    table_of(kind).iter().map(|(n, _)| *n)
}

fn table_of(kind: PresetKind) -> &'static [(&'static str, &'static str)] {
    match kind {
        PresetKind::Vehicle => VEHICLE,
        PresetKind::Motor => MOTOR,
        PresetKind::Sensors => SENSORS,
    }
}

/// One parameter of a preset: value, unit and literature source.
#[derive(Clone, Debug, PartialEq)]
pub struct PresetParam {
    /// Field name, as a scenario overrides it.
    pub name: String,
    /// The value (a float, integer, string or boolean).
    pub value: toml::Value,
    /// SI unit, `-` for dimensionless.
    pub unit: String,
    /// Where the number comes from.
    pub source: String,
}

/// A parsed preset file.
#[derive(Clone, Debug, PartialEq)]
pub struct Preset {
    /// Preset name.
    pub name: String,
    /// What it models.
    pub description: String,
    /// Parameters in file order.
    pub params: Vec<PresetParam>,
}

/// Errors of finding, parsing or applying a preset.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PresetError {
    /// No built-in preset of that name.
    #[error("unknown {kind} preset {name:?} (built-in: {known})")]
    Unknown {
        /// `vehicle`, `motor` or `sensors`.
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// Comma-separated built-in names.
        known: String,
    },
    /// A built-in preset file is malformed (a bug of the project, caught by its tests).
    #[error("preset {name}: {reason}")]
    Malformed {
        /// Preset name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// The parameters do not form a valid parameter set.
    #[error("{kind} preset {name}: {reason}")]
    Invalid {
        /// `vehicle`, `motor` or `sensors`.
        kind: &'static str,
        /// Preset name.
        name: String,
        /// What is wrong, naming the field.
        reason: String,
    },
}

impl Preset {
    /// Parses a preset file.
    pub fn parse(text: &str) -> Result<Preset, PresetError> {
        let doc: toml::Table = toml::from_str(text).map_err(|e| PresetError::Malformed {
            name: "?".into(),
            reason: e.to_string(),
        })?;
        let name = doc
            .get("name")
            .and_then(|v| v.as_str())
            .unwrap_or("?")
            .to_string();
        let bad = |reason: String| PresetError::Malformed {
            name: name.clone(),
            reason,
        };
        let description = doc
            .get("description")
            .and_then(|v| v.as_str())
            .unwrap_or("")
            .to_string();
        let table = doc
            .get("param")
            .and_then(|v| v.as_table())
            .ok_or_else(|| bad("missing [param] table".into()))?;
        let mut params = Vec::with_capacity(table.len());
        for (key, entry) in table {
            let entry = entry
                .as_table()
                .ok_or_else(|| bad(format!("param {key}: expected {{ value, unit, source }}")))?;
            let value = entry
                .get("value")
                .cloned()
                .ok_or_else(|| bad(format!("param {key}: no value")))?;
            let text_of = |k: &str| -> Result<String, PresetError> {
                entry
                    .get(k)
                    .and_then(|v| v.as_str())
                    .map(str::to_string)
                    .ok_or_else(|| bad(format!("param {key}: no {k}")))
            };
            params.push(PresetParam {
                name: key.clone(),
                value,
                unit: text_of("unit")?,
                source: text_of("source")?,
            });
        }
        Ok(Preset {
            name,
            description,
            params,
        })
    }

    /// The built-in preset `name` of `kind`.
    pub fn builtin(kind: PresetKind, name: &str) -> Result<Preset, PresetError> {
        let found = table_of(kind).iter().find(|(n, _)| *n == name);
        match found {
            Some((_, text)) => Preset::parse(text),
            None => Err(PresetError::Unknown {
                kind: kind.table(),
                name: name.to_string(),
                known: names(kind).collect::<Vec<_>>().join(", "),
            }),
        }
    }

    /// The parameter called `name`, if any.
    pub fn param(&self, name: &str) -> Option<&PresetParam> {
        self.params.iter().find(|p| p.name == name)
    }

    /// `[param]` flattened to `{ name = value, ... }`.
    pub fn values(&self) -> toml::Table {
        self.params
            .iter()
            .map(|p| (p.name.clone(), p.value.clone()))
            .collect()
    }

    /// Deserialises the parameter struct `T` from this preset's values with `overrides` laid
    /// over them. The caller has checked that every override names a parameter of the preset.
    pub fn build<T: DeserializeOwned>(
        &self,
        kind: PresetKind,
        overrides: &toml::Table,
    ) -> Result<T, PresetError> {
        let mut values = self.values();
        for (k, v) in overrides {
            let v = match (values.get(k), v) {
                // An integer where the preset has a float is the same number to a user.
                (Some(toml::Value::Float(_)), toml::Value::Integer(i)) => {
                    toml::Value::Float(*i as f64)
                }
                _ => v.clone(),
            };
            values.insert(k.clone(), v);
        }
        crate::tomlde::from_value(toml::Value::Table(values)).map_err(|e| PresetError::Invalid {
            kind: kind.table(),
            name: self.name.clone(),
            reason: e.to_string(),
        })
    }
}

/// Loads the built-in preset `name` of `kind` without overrides.
pub fn load<T: DeserializeOwned>(kind: PresetKind, name: &str) -> Result<T, PresetError> {
    Preset::builtin(kind, name)?.build(kind, &toml::Table::new())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_preset_parses_with_unit_and_source() {
        for kind in [PresetKind::Vehicle, PresetKind::Motor, PresetKind::Sensors] {
            for name in names(kind) {
                let p = Preset::builtin(kind, name).unwrap();
                assert_eq!(p.name, name);
                assert!(!p.description.is_empty(), "{name}: description");
                for param in &p.params {
                    assert!(!param.unit.is_empty(), "{name}.{}: unit", param.name);
                    assert!(!param.source.is_empty(), "{name}.{}: source", param.name);
                }
            }
        }
    }

    #[test]
    fn unknown_preset_names_the_known_ones() {
        let e = Preset::builtin(PresetKind::Motor, "nope")
            .unwrap_err()
            .to_string();
        assert!(e.contains("nope") && e.contains("ac6-100kw-ipmsm"), "{e}");
    }
}
