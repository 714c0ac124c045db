//! Resolves a scenario's `[vehicle]`, `[motor]` and `[sensors]` choices into validated parameter
//! sets. An override that makes a set invalid is reported at its own line.

use crate::drive::MotorParams;
use crate::preset::{Preset, PresetKind};
use crate::scenario::{PresetChoice, Scenario, ScenarioError};
use crate::sensor::SensorParams;
use crate::vehicle::VehicleParams;
use serde::de::DeserializeOwned;

/// A parameter struct loaded from a preset and checked field by field.
pub trait ParamSet: DeserializeOwned {
    /// The first invalid field and what is wrong with it.
    fn check(&self) -> Result<(), (String, String)>;
}

impl ParamSet for MotorParams {
    fn check(&self) -> Result<(), (String, String)> {
        self.validate()
            .map_err(|e| (e.field.to_string(), e.to_string()))
    }
}

impl ParamSet for VehicleParams {
    fn check(&self) -> Result<(), (String, String)> {
        self.validate()
            .map_err(|e| (e.field.to_string(), e.to_string()))
    }
}

impl ParamSet for SensorParams {
    fn check(&self) -> Result<(), (String, String)> {
        self.validate().map_err(|(f, m)| (f.to_string(), m))
    }
}

/// Every parameter set of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    /// The vehicle (for motor-bench scenarios: the default preset, unused).
    pub vehicle: VehicleParams,
    /// The motor and drive, the same at every wheel.
    pub motor: MotorParams,
    /// The sensors.
    pub sensors: SensorParams,
}

/// Loads `choice` (a built-in preset plus overrides) as `T`.
pub fn resolve<T: ParamSet>(choice: &PresetChoice, kind: PresetKind) -> Result<T, ScenarioError> {
    let section = kind.table();
    let preset = Preset::builtin(kind, &choice.preset)
        .map_err(|e| ScenarioError::new(choice.line, format!("{section}.preset"), e.to_string()))?;
    let params: T = preset
        .build(kind, &choice.override_table())
        .map_err(|e| ScenarioError::new(choice.line, section, e.to_string()))?;
    params.check().map_err(|(field, message)| {
        let line = choice
            .overrides
            .iter()
            .find(|o| o.key == field)
            .map(|o| o.line)
            .or(choice.line);
        ScenarioError::new(line, format!("{section}.{field}"), message)
    })?;
    Ok(params)
}

impl Setup {
    /// Resolves every parameter set of `scenario`.
    pub fn of(scenario: &Scenario) -> Result<Setup, ScenarioError> {
        Ok(Setup {
            vehicle: resolve(&scenario.vehicle, PresetKind::Vehicle)?,
            motor: resolve(&scenario.motor, PresetKind::Motor)?,
            sensors: resolve(&scenario.sensors, PresetKind::Sensors)?,
        })
    }
}
