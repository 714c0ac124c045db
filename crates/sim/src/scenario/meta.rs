//! `meta.toml` of a recording folder (`spec/channels.md`): the hardware tables of a scenario
//! (`[vehicle]`, `[motor]`, `[diagnosis]`), the angle convention of `theta`, the voltage delay,
//! and extensions: `scenario` (the name of the run that was recorded), `[rates]` (nominal log
//! rates, Hz), `[channels]` (a channel map for logs whose names differ from ours) and
//! `[inverter]` (what lies between the logged `vd`, `vq` and the winding: [`Inverter`]) and
//! `[can]` (the vehicle channels from a CAN log decoded with a DBC file: [`CanSpec`]).
//!
//! A recording never inherits our plant's inverter: without `[inverter]` (and without a
//! `dead_time` under `[motor]`, which older recordings used), the drive's dead time is unknown
//! and the low level learns it from 0 ([`Inverter::Unknown`]).

use super::error::{Lines, ScenarioError};
use super::raw::{RawOverrides, RawRates};
use super::validate::Validator;
use super::{Override, PresetChoice, Rates, ScenarioKind};
use crate::preset::PresetKind;
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// The Park convention of a recording's `theta` channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParkConvention {
    /// Seed paper eq. 31: the q axis on phase a at θ = 0 (this project's convention).
    QOnA,
    /// Textbook / drive firmware: the d axis on phase a at θ = 0 (θ_q-on-a = θ_d-on-a + π/2).
    DOnA,
}

/// Where one of our channels comes from in a log whose names differ: `value = scale · raw +
/// offset` of the log's channel `name`.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelSource {
    /// The log's channel name.
    pub name: String,
    /// Unit scale factor to SI.
    pub scale: f64,
    /// Offset added after scaling, in SI units.
    pub offset: f64,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawChannel {
    Name(String),
    Full {
        name: String,
        #[serde(default)]
        scale: Option<f64>,
        #[serde(default)]
        offset: Option<f64>,
    },
}

/// The inverter of a recording's drive as its `meta.toml` declares it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Inverter {
    /// Declared: `vd`, `vq` reach the winding less the dead-time error of these values
    /// (`dead_time = 0`: an ideal inverter, or a controller that logs the compensated voltage).
    Declared {
        /// Dead time, s.
        dead_time: f64,
        /// Switching frequency, Hz (the motor preset's unless given).
        switching_frequency: Option<f64>,
        /// DC-link voltage, V (the motor preset's unless given).
        v_dc: Option<f64>,
        /// Current band of the dead-time error, A (the motor preset's unless given).
        current_band: Option<f64>,
    },
    /// Not declared: learnt online from 0 (`wheeldiag_core::lowlevel::voltage_error`).
    Unknown,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInverter {
    #[serde(default)]
    dead_time: Option<Spanned<f64>>,
    #[serde(default)]
    switching_frequency: Option<Spanned<f64>>,
    #[serde(default)]
    v_dc: Option<Spanned<f64>>,
    #[serde(default)]
    current_band: Option<Spanned<f64>>,
}

/// `[can]`: the vehicle channels come from a CAN log decoded with a DBC file
/// (`docs/extensions/channels.md`).
#[derive(Clone, Debug, PartialEq)]
pub struct CanSpec {
    /// The CAN log's file name in the recording folder (`.blf`, `.asc`, candump `.log`);
    /// `None`: the folder's only such file.
    pub log: Option<String>,
    /// The DBC file's name in the recording folder.
    pub dbc: String,
    /// Only frames of this bus (channel, 1-based as Vector tools count them).
    pub bus: Option<u8>,
    /// The message whose frames clock the vehicle samples; `None`: the fastest mapped one.
    pub clock: Option<String>,
    /// `[can.channels]`: our vehicle channel → the DBC signal (`MESSAGE.SIGNAL`, or `SIGNAL`
    /// where unique), with a unit scale and offset.
    pub channels: BTreeMap<String, ChannelSource>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCan {
    #[serde(default)]
    log: Option<String>,
    dbc: Spanned<String>,
    #[serde(default)]
    bus: Option<Spanned<i64>>,
    #[serde(default)]
    clock: Option<String>,
    #[serde(default)]
    channels: Option<BTreeMap<String, Spanned<RawChannel>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMeta {
    #[serde(default)]
    kind: Option<Spanned<String>>,
    #[serde(default)]
    park: Option<Spanned<String>>,
    #[serde(default)]
    voltage_delay_samples: Option<Spanned<i64>>,
    #[serde(default)]
    scenario: Option<String>,
    #[serde(default)]
    vehicle: Option<Spanned<RawOverrides>>,
    #[serde(default)]
    motor: Option<Spanned<RawOverrides>>,
    #[serde(default)]
    diagnosis: Option<Spanned<RawOverrides>>,
    #[serde(default)]
    rates: Option<RawRates>,
    #[serde(default)]
    channels: Option<BTreeMap<String, Spanned<RawChannel>>>,
    #[serde(default)]
    inverter: Option<Spanned<RawInverter>>,
    #[serde(default)]
    can: Option<RawCan>,
}

/// A validated `meta.toml`.
#[derive(Clone, Debug, PartialEq)]
pub struct Meta {
    /// Vehicle or motor bench.
    pub kind: ScenarioKind,
    /// Convention of `theta`.
    pub park: ParkConvention,
    /// Motor samples by which the drive applies `vd`, `vq` later than their row.
    pub voltage_delay_samples: u32,
    /// Name of the recorded run, if given.
    pub scenario: Option<String>,
    /// `[vehicle]`.
    pub vehicle: PresetChoice,
    /// `[motor]`.
    pub motor: PresetChoice,
    /// `[diagnosis]`.
    pub diagnosis: Vec<Override>,
    /// `[rates]`, if given.
    pub rates: Option<Rates>,
    /// `[channels]`: our channel name → the log's.
    pub channels: BTreeMap<String, ChannelSource>,
    /// `[inverter]`, or a `dead_time` under `[motor]`; [`Inverter::Unknown`] if neither.
    pub inverter: Inverter,
    /// `[can]`, if the vehicle channels come from a CAN log.
    pub can: Option<CanSpec>,
}

/// Parses and validates a `meta.toml`.
pub fn parse_meta(src: &str) -> Result<Meta, ScenarioError> {
    let lines = Lines::new(src);
    let raw: RawMeta =
        crate::tomlde::from_str(src).map_err(|e| ScenarioError::from_toml(&lines, e))?;
    let v = Validator::new(&lines);
    let kind = match &raw.kind {
        None => ScenarioKind::Vehicle,
        Some(k) => match k.get_ref().as_str() {
            "vehicle" => ScenarioKind::Vehicle,
            "motor-bench" => ScenarioKind::MotorBench,
            other => {
                return Err(v.err(
                    k,
                    "kind",
                    format!("must be \"vehicle\" or \"motor-bench\", got {other:?}"),
                ));
            }
        },
    };
    let park = match &raw.park {
        None => ParkConvention::QOnA,
        Some(p) => match p.get_ref().as_str() {
            "q-on-a" => ParkConvention::QOnA,
            "d-on-a" => ParkConvention::DOnA,
            other => {
                return Err(v.err(
                    p,
                    "park",
                    format!("must be \"q-on-a\" or \"d-on-a\", got {other:?}"),
                ));
            }
        },
    };
    let voltage_delay_samples = match &raw.voltage_delay_samples {
        None => 0,
        Some(d) => u32::try_from(*d.get_ref())
            .ok()
            .filter(|n| *n <= 100)
            .ok_or_else(|| {
                v.err(
                    d,
                    "voltage_delay_samples",
                    format!("must be 0..=100, got {}", d.get_ref()),
                )
            })?,
    };
    let vehicle = v.preset(raw.vehicle, PresetKind::Vehicle, "e-class-sedan", &[])?;
    let motor = v.preset(raw.motor, PresetKind::Motor, "ac6-100kw-ipmsm", &[])?;
    let diagnosis = raw
        .diagnosis
        .map(|d| v.overrides(d.into_inner()))
        .unwrap_or_default();
    let rates = match raw.rates {
        None => None,
        Some(r) => Some(v.rates(Some(r))?),
    };
    let channels = channel_map(&v, raw.channels.unwrap_or_default(), "channels")?;
    let can = match raw.can {
        None => None,
        Some(c) => {
            let bus = match &c.bus {
                None => None,
                Some(b) => Some(
                    u8::try_from(*b.get_ref())
                        .ok()
                        .filter(|n| *n >= 1)
                        .ok_or_else(|| {
                            v.err(
                                b,
                                "can.bus",
                                format!("must be 1..=255, got {}", b.get_ref()),
                            )
                        })?,
                ),
            };
            if c.dbc.get_ref().is_empty() {
                return Err(v.err(&c.dbc, "can.dbc", "needs the DBC file's name"));
            }
            Some(CanSpec {
                log: c.log,
                dbc: c.dbc.into_inner(),
                bus,
                clock: c.clock,
                channels: channel_map(&v, c.channels.unwrap_or_default(), "can.channels")?,
            })
        }
    };
    let inverter = match raw.inverter {
        Some(t) => inverter(&v, t)?,
        None => match motor.overrides.iter().find(|o| o.key == "dead_time") {
            Some(o) => Inverter::Declared {
                dead_time: o
                    .value
                    .as_float()
                    .or_else(|| o.value.as_integer().map(|i| i as f64))
                    .unwrap_or(0.0),
                switching_frequency: None,
                v_dc: None,
                current_band: None,
            },
            None => Inverter::Unknown,
        },
    };
    Ok(Meta {
        kind,
        park,
        voltage_delay_samples,
        scenario: raw.scenario,
        vehicle,
        motor,
        diagnosis,
        rates,
        channels,
        inverter,
        can,
    })
}

/// Validates a channel map (`[channels]`, `[can.channels]`; `table` names it in errors).
fn channel_map(
    v: &Validator<'_>,
    raw: BTreeMap<String, Spanned<RawChannel>>,
    table: &str,
) -> Result<BTreeMap<String, ChannelSource>, ScenarioError> {
    let mut channels = BTreeMap::new();
    for (ours, src) in raw {
        let line = v.line(&src);
        let key = format!("{table}.{ours}");
        let (name, scale, offset) = match src.into_inner() {
            RawChannel::Name(n) => (n, 1.0, 0.0),
            RawChannel::Full {
                name,
                scale,
                offset,
            } => (name, scale.unwrap_or(1.0), offset.unwrap_or(0.0)),
        };
        if name.is_empty() || !scale.is_finite() || scale == 0.0 || !offset.is_finite() {
            return Err(ScenarioError::new(
                Some(line),
                key,
                format!(
                    "needs a channel name and a finite, non-zero scale, got {name:?}, scale {scale}, offset {offset}"
                ),
            ));
        }
        channels.insert(
            ours,
            ChannelSource {
                name,
                scale,
                offset,
            },
        );
    }
    Ok(channels)
}

/// Validates `[inverter]`: every value finite, `dead_time ≥ 0` (required), the others `> 0`,
/// and `dead_time · switching_frequency < 0.5` when both are given.
fn inverter(v: &Validator<'_>, t: Spanned<RawInverter>) -> Result<Inverter, ScenarioError> {
    let header = v.line(&t);
    let t = t.into_inner();
    let num = |x: &Option<Spanned<f64>>, key: &str, zero_ok: bool| match x {
        None => Ok(None),
        Some(s) => {
            let val = *s.get_ref();
            if val.is_finite() && (val > 0.0 || (zero_ok && val == 0.0)) {
                Ok(Some(val))
            } else {
                let rule = if zero_ok { ">= 0" } else { "> 0" };
                Err(v.err(s, key, format!("must be finite and {rule}, got {val}")))
            }
        }
    };
    let dead_time = num(&t.dead_time, "inverter.dead_time", true)?.ok_or_else(|| {
        ScenarioError::new(
            Some(header),
            "inverter.dead_time",
            "is required in [inverter] (0 for an ideal inverter; leave out [inverter] if unknown)",
        )
    })?;
    let switching_frequency = num(
        &t.switching_frequency,
        "inverter.switching_frequency",
        false,
    )?;
    if let (Some(f), Some(s)) = (switching_frequency, &t.dead_time) {
        if dead_time * f >= 0.5 {
            return Err(v.err(
                s,
                "inverter.dead_time",
                format!(
                    "times switching_frequency must be < 0.5, got {}",
                    dead_time * f
                ),
            ));
        }
    }
    Ok(Inverter::Declared {
        dead_time,
        switching_frequency,
        v_dc: num(&t.v_dc, "inverter.v_dc", false)?,
        current_band: num(&t.current_band, "inverter.current_band", false)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spec_example_parses() {
        let m = parse_meta(
            "kind = \"vehicle\"\npark = \"q-on-a\"\n[vehicle]\npreset = \"e-class-sedan\"\n[motor]\npreset = \"ac6-100kw-ipmsm\"\n",
        )
        .unwrap();
        assert_eq!(m.kind, ScenarioKind::Vehicle);
        assert_eq!(m.park, ParkConvention::QOnA);
        assert_eq!(m.motor.preset, "ac6-100kw-ipmsm");
        assert!(m.channels.is_empty());
    }

    #[test]
    fn the_inverter_is_declared_by_its_table_or_a_motor_dead_time_and_else_unknown() {
        let m = parse_meta("[motor]\npreset = \"ac6-100kw-ipmsm\"\n").unwrap();
        assert_eq!(m.inverter, Inverter::Unknown);
        let m = parse_meta("[inverter]\ndead_time = 0.0\n").unwrap();
        assert_eq!(
            m.inverter,
            Inverter::Declared {
                dead_time: 0.0,
                switching_frequency: None,
                v_dc: None,
                current_band: None
            }
        );
        let m = parse_meta(
            "[inverter]\ndead_time = 2e-6\nswitching_frequency = 8000.0\nv_dc = 400.0\ncurrent_band = 3.0\n",
        )
        .unwrap();
        assert_eq!(
            m.inverter,
            Inverter::Declared {
                dead_time: 2e-6,
                switching_frequency: Some(8000.0),
                v_dc: Some(400.0),
                current_band: Some(3.0)
            }
        );
        let m = parse_meta("[motor]\ndead_time = 1e-6\n").unwrap();
        assert!(matches!(m.inverter, Inverter::Declared { dead_time, .. } if dead_time == 1e-6));
        for (src, key, line) in [
            ("[inverter]\nv_dc = 300.0\n", "inverter.dead_time", 1),
            ("\n[inverter]\ndead_time = -1.0\n", "inverter.dead_time", 3),
            (
                "[inverter]\ndead_time = 0.0\nv_dc = 0.0\n",
                "inverter.v_dc",
                3,
            ),
            (
                "[inverter]\ndead_time = 1e-4\nswitching_frequency = 1e4\n",
                "inverter.dead_time",
                2,
            ),
        ] {
            let e = parse_meta(src).unwrap_err();
            assert_eq!((e.key.as_str(), e.line), (key, Some(line)), "{src}: {e}");
        }
        let e = parse_meta("[inverter]\ndead_time = 0.0\ndeadtime = 1.0\n").unwrap_err();
        assert!(e.message.contains("deadtime"), "{e}");
    }

    /// Issue 17: a type error in a meta.toml names its key as well as its line.
    #[test]
    fn a_wrong_type_names_its_key_and_line() {
        let e = parse_meta("# recorded on the bench\nkind = 5\n").unwrap_err();
        assert_eq!((e.key.as_str(), e.line), ("kind", Some(2)), "{e}");
        assert_eq!(
            e.to_string(),
            "line 2: `kind`: invalid type: integer `5`, expected a string"
        );
        for (src, key, line) in [
            ("[inverter]\ndead_time = \"1us\"\n", "inverter.dead_time", 2),
            ("voltage_delay_samples = 1.5\n", "voltage_delay_samples", 1),
            ("[rates]\nvehicle = \"100 Hz\"\n", "rates.vehicle", 2),
            ("[can]\ndbc = \"car.dbc\"\nbus = \"one\"\n", "can.bus", 3),
            ("[inverter]\nbogus = 1.0\n", "inverter.bogus", 2),
        ] {
            let e = parse_meta(src).unwrap_err();
            assert_eq!((e.key.as_str(), e.line), (key, Some(line)), "{src}: {e}");
        }
    }

    #[test]
    fn a_channel_map_with_scale_parses_and_bad_entries_name_their_line() {
        let m = parse_meta(
            "park = \"d-on-a\"\n[channels]\nyaw_rate = { name = \"YawRate_deg\", scale = 0.0174533 }\nvx = \"VehSpd\"\n",
        )
        .unwrap();
        assert_eq!(m.park, ParkConvention::DOnA);
        assert_eq!(m.channels["yaw_rate"].name, "YawRate_deg");
        assert_eq!(m.channels["vx"].scale, 1.0);
        let e = parse_meta("[channels]\nvx = { name = \"V\", scale = 0.0 }\n").unwrap_err();
        assert_eq!((e.line, e.key.as_str()), (Some(2), "channels.vx"));
        let e = parse_meta("park = \"x-on-y\"\n").unwrap_err();
        assert_eq!(e.key, "park");
        let e = parse_meta("colour = 1\n").unwrap_err();
        assert!(e.message.contains("colour"), "{e}");
    }

    #[test]
    fn a_can_table_names_its_dbc_log_bus_clock_and_signals() {
        let m = parse_meta(
            "[can]\nlog = \"drive.blf\"\ndbc = \"car.dbc\"\nbus = 2\nclock = \"Wheels\"\n[can.channels]\nax = \"IMU.LongAccel\"\nyaw_rate = { name = \"IMU.YawRate\", scale = 0.0174533 }\n",
        )
        .unwrap();
        let can = m.can.unwrap();
        assert_eq!(can.log.as_deref(), Some("drive.blf"));
        assert_eq!(can.dbc, "car.dbc");
        assert_eq!((can.bus, can.clock.as_deref()), (Some(2), Some("Wheels")));
        assert_eq!(can.channels["ax"].name, "IMU.LongAccel");
        assert_eq!(can.channels["yaw_rate"].scale, 0.0174533);
        assert!(parse_meta("").unwrap().can.is_none());
        for (src, key, line) in [
            ("[can]\ndbc = \"a.dbc\"\nbus = 0\n", "can.bus", 3),
            ("[can]\ndbc = \"\"\n", "can.dbc", 2),
            (
                "[can]\ndbc = \"a.dbc\"\n[can.channels]\nax = { name = \"A.B\", scale = 0.0 }\n",
                "can.channels.ax",
                4,
            ),
        ] {
            let e = parse_meta(src).unwrap_err();
            assert_eq!((e.key.as_str(), e.line), (key, Some(line)), "{src}: {e}");
        }
        let e = parse_meta("[can]\nlog = \"x.blf\"\n").unwrap_err();
        assert!(e.message.contains("dbc"), "{e}");
    }
}
