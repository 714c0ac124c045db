//! The default parameter values of the two units: those of a recording's `meta.toml` (the
//! `[vehicle]`, `[motor]`, `[inverter]`, `[diagnosis]` and `[rates]` tables, resolved exactly as
//! `wheeldiag diagnose` resolves them), or of the presets when there is none.

use crate::error::{Error, Result};
use crate::params::{MotorSetup, VehicleSetup};
use std::path::Path;
use wheeldiag_core::integrated::DiagnoserConfig;
use wheeldiag_session::diagnose_run::{configure, motor_model, recording_motor_model};
use wheeldiag_session::scheme::Scheme;
use wheeldiag_sim::drive::MotorParams;
use wheeldiag_sim::preset::PresetKind;
use wheeldiag_sim::scenario::{Meta, ParkConvention, PresetChoice, Rates, parse_meta};
use wheeldiag_sim::setup::resolve;
use wheeldiag_sim::vehicle::VehicleParams;

/// Vehicle preset without `--meta`.
pub const VEHICLE_PRESET: &str = "e-class-sedan";
/// Motor preset without `--meta`.
pub const MOTOR_PRESET: &str = "ac6-100kw-ipmsm";

/// Which unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnitKind {
    /// The low level of one drive, at the motor-control rate.
    Motor,
    /// The high level and the Table 6 integration, at the vehicle rate.
    Vehicle,
}

impl UnitKind {
    /// `motor` or `vehicle`.
    pub fn as_str(self) -> &'static str {
        match self {
            UnitKind::Motor => "motor",
            UnitKind::Vehicle => "vehicle",
        }
    }
}

/// The defaults of both units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Defaults {
    /// The motor unit's.
    pub motor: MotorSetup,
    /// The vehicle unit's.
    pub vehicle: VehicleSetup,
}

fn choice(name: &str) -> PresetChoice {
    PresetChoice {
        preset: name.to_string(),
        line: None,
        overrides: Vec::new(),
    }
}

impl Defaults {
    /// The defaults of a parsed `meta.toml` (`None`: the presets [`VEHICLE_PRESET`],
    /// [`MOTOR_PRESET`] with the motor preset's inverter, the default rates and settings, the
    /// default threshold scheme).
    /// `origin` names the file in errors.
    pub fn from_meta(meta: Option<(&Meta, &Path)>) -> Result<Self> {
        let origin = meta.map(|(_, p)| p.to_path_buf()).unwrap_or_default();
        let bad = |message: String| Error::Meta {
            path: origin.clone(),
            message,
        };
        let (vc, mc) = match meta {
            Some((m, _)) => (m.vehicle.clone(), m.motor.clone()),
            None => (choice(VEHICLE_PRESET), choice(MOTOR_PRESET)),
        };
        let vehicle: VehicleParams =
            resolve(&vc, PresetKind::Vehicle).map_err(|e| bad(e.to_string()))?;
        let motor: MotorParams = resolve(&mc, PresetKind::Motor).map_err(|e| bad(e.to_string()))?;
        let mut model = wheeldiag_sim::nominal::vehicle_model(&vehicle, &motor);
        let mut config = DiagnoserConfig::default();
        let (motor_model, rates) = match meta {
            Some((m, path)) => {
                if m.park != ParkConvention::QOnA {
                    return Err(Error::Unsupported {
                        path: path.to_path_buf(),
                        message: "park = \"d-on-a\": the FMU's theta input is the q-on-a angle of spec/channels.md (theta_q-on-a = theta_d-on-a + pi/2); convert it before the FMU".into(),
                    });
                }
                if m.voltage_delay_samples != 0 {
                    return Err(Error::Unsupported {
                        path: path.to_path_buf(),
                        message: format!(
                            "voltage_delay_samples = {}: the FMU's vd, vq inputs are the voltage applied from this sample on; delay them before the FMU",
                            m.voltage_delay_samples
                        ),
                    });
                }
                configure(&mut model, &mut config, &m.diagnosis).map_err(|e| bad(e.to_string()))?;
                (
                    recording_motor_model(&motor, &m.inverter),
                    m.rates.unwrap_or_default(),
                )
            }
            None => {
                config = Scheme::DEFAULT.apply(&config).map_err(bad)?;
                (motor_model(&motor), Rates::default())
            }
        };
        Ok(Defaults {
            motor: MotorSetup {
                model: motor_model,
                config: config.low,
                dt: 1.0 / rates.motor_control,
            },
            vehicle: VehicleSetup {
                model,
                config: config.high,
                dt: 1.0 / rates.vehicle,
            },
        })
    }

    /// The defaults of the `meta.toml` at `path`.
    pub fn from_meta_file(path: &Path) -> Result<Self> {
        let src = std::fs::read_to_string(path).map_err(|source| Error::File {
            action: "read",
            path: path.to_path_buf(),
            source,
        })?;
        let meta = parse_meta(&src).map_err(|e| Error::Meta {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_meta(Some((&meta, path)))
    }
}
