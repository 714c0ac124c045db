//! The TOML schema of `spec/scenario.md` as serde structs, with spans for the error messages.
//! Unknown keys are errors (`deny_unknown_fields`). Validation lives in [`super::validate`].

use super::signal::RawSignal;
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// Overrides of a preset by name, each with its span.
pub(crate) type RawOverrides = BTreeMap<Spanned<String>, Spanned<toml::Value>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScenario {
    pub name: Spanned<String>,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub kind: Option<Spanned<String>>,
    pub duration: Spanned<f64>,
    #[serde(default)]
    pub seed: Option<Spanned<i64>>,
    #[serde(default)]
    pub vehicle: Option<Spanned<RawOverrides>>,
    #[serde(default)]
    pub motor: Option<Spanned<RawOverrides>>,
    #[serde(default)]
    pub road: Option<RawRoad>,
    #[serde(default)]
    pub initial: Option<RawInitial>,
    #[serde(default)]
    pub driver: Option<Spanned<RawDriver>>,
    #[serde(default)]
    pub bench: Option<Spanned<RawBench>>,
    #[serde(default)]
    pub sensors: Option<Spanned<RawOverrides>>,
    #[serde(default)]
    pub rates: Option<RawRates>,
    #[serde(default)]
    pub diagnosis: Option<Spanned<RawOverrides>>,
    #[serde(default)]
    pub fault: Vec<Spanned<RawFault>>,
    #[serde(default)]
    pub cycle: Vec<Spanned<RawCycle>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCycle {
    pub start: Spanned<f64>,
    pub end: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRoad {
    pub mu: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawInitial {
    pub vx: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDriver {
    pub throttle: Option<Spanned<RawSignal>>,
    pub speed: Option<Spanned<RawSignal>>,
    pub steer: Option<Spanned<RawSignal>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBench {
    pub control: Spanned<String>,
    pub reference: Spanned<RawSignal>,
    pub load_torque: Option<Spanned<RawSignal>>,
    pub speed: Option<Spanned<RawSignal>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRates {
    pub motor_control: Option<Spanned<f64>>,
    pub vehicle: Option<Spanned<f64>>,
    pub gps: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFault {
    pub target: Spanned<String>,
    pub kind: Spanned<String>,
    pub value: Option<Spanned<f64>>,
    pub start: Spanned<f64>,
    pub end: Option<Spanned<f64>>,
}
