//! Turns a TOML source into a validated [`Scenario`], or a [`ScenarioError`] naming the key,
//! the value and the line.

use super::error::{Lines, ScenarioError};
use super::raw::{RawBench, RawCycle, RawFault, RawOverrides, RawScenario};
use super::signal::{RawSignal, Signal};
use super::*;
use crate::preset::{Preset, PresetKind};
use toml::Spanned;

/// Parses and validates a scenario file's text.
pub fn parse(src: &str) -> Result<Scenario, ScenarioError> {
    let lines = Lines::new(src);
    let raw: RawScenario =
        crate::tomlde::from_str(src).map_err(|e| ScenarioError::from_toml(&lines, e))?;
    Validator { lines: &lines }.scenario(raw)
}

pub(crate) struct Validator<'a> {
    lines: &'a Lines,
}

impl<'a> Validator<'a> {
    pub(crate) fn new(lines: &'a Lines) -> Self {
        Validator { lines }
    }

    pub(crate) fn line<T>(&self, s: &Spanned<T>) -> usize {
        self.lines.line_of(s.span().start)
    }

    pub(crate) fn err<T>(
        &self,
        at: &Spanned<T>,
        key: &str,
        msg: impl Into<String>,
    ) -> ScenarioError {
        ScenarioError::new(Some(self.line(at)), key, msg)
    }

    fn number(
        &self,
        v: &Spanned<f64>,
        key: &str,
        ok: impl Fn(f64) -> bool,
        rule: &str,
    ) -> Result<f64, ScenarioError> {
        let x = *v.get_ref();
        if x.is_finite() && ok(x) {
            Ok(x)
        } else {
            Err(self.err(v, key, format!("must be {rule}, got {x}")))
        }
    }

    fn signal(&self, s: Spanned<RawSignal>, key: &str) -> Result<(Signal, usize), ScenarioError> {
        let line = self.line(&s);
        let sig = s
            .into_inner()
            .validate()
            .map_err(|m| ScenarioError::new(Some(line), key, m))?;
        Ok((sig, line))
    }

    fn scenario(&self, raw: RawScenario) -> Result<Scenario, ScenarioError> {
        let name = raw.name.get_ref().clone();
        let name_ok = !name.is_empty()
            && name
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-');
        if !name_ok {
            return Err(self.err(
                &raw.name,
                "name",
                format!("must match [a-z0-9-]+, got {name:?}"),
            ));
        }
        let kind = match &raw.kind {
            None => ScenarioKind::Vehicle,
            Some(k) => match k.get_ref().as_str() {
                "vehicle" => ScenarioKind::Vehicle,
                "motor-bench" => ScenarioKind::MotorBench,
                other => {
                    return Err(self.err(
                        k,
                        "kind",
                        format!("must be \"vehicle\" or \"motor-bench\", got {other:?}"),
                    ));
                }
            },
        };
        let duration = self.number(&raw.duration, "duration", |x| x > 0.0, "> 0 s")?;
        let seed = match &raw.seed {
            None => 0,
            Some(s) => u64::try_from(*s.get_ref())
                .map_err(|_| self.err(s, "seed", format!("must be >= 0, got {}", s.get_ref())))?,
        };

        let default_motor = match kind {
            ScenarioKind::Vehicle => "ac6-100kw-ipmsm",
            ScenarioKind::MotorBench => "ac6-100kw-ipmsm",
        };
        if kind == ScenarioKind::MotorBench
            && let Some(v) = &raw.vehicle
        {
            return Err(self.err(
                v,
                "vehicle",
                "a motor-bench scenario has no [vehicle] table",
            ));
        }
        let vehicle = self.preset(raw.vehicle, PresetKind::Vehicle, "e-class-sedan", &[])?;
        let motor = self.preset(raw.motor, PresetKind::Motor, default_motor, &[])?;
        let (sensors, noise) = self.sensors(raw.sensors)?;

        let mu = match raw.road.and_then(|r| r.mu) {
            None => 1.0,
            Some(m) => self.number(&m, "road.mu", |x| x > 0.0 && x <= 1.5, "in (0, 1.5]")?,
        };
        let vx0 = match raw.initial.and_then(|i| i.vx) {
            None => 0.0,
            Some(v) => self.number(
                &v,
                "initial.vx",
                |x| (0.0..=70.0).contains(&x),
                "in [0, 70] m/s",
            )?,
        };

        let driver = match (kind, raw.driver) {
            (ScenarioKind::MotorBench, Some(d)) => {
                return Err(self.err(&d, "driver", "a motor-bench scenario has no [driver] table"));
            }
            (ScenarioKind::MotorBench, None) => DriverSpec {
                longitudinal: Longitudinal::Throttle(Signal::Constant(0.0)),
                steer: Signal::Constant(0.0),
            },
            (ScenarioKind::Vehicle, d) => self.driver(d)?,
        };
        let bench = match (kind, raw.bench) {
            (ScenarioKind::MotorBench, Some(b)) => Some(self.bench(b)?),
            (ScenarioKind::MotorBench, None) => {
                return Err(ScenarioError::new(
                    None,
                    "bench",
                    "a motor-bench scenario needs a [bench] table",
                ));
            }
            (ScenarioKind::Vehicle, Some(b)) => {
                return Err(self.err(&b, "bench", "a vehicle scenario has no [bench] table"));
            }
            (ScenarioKind::Vehicle, None) => None,
        };

        let rates = self.rates(raw.rates)?;
        let diagnosis = match raw.diagnosis {
            None => Vec::new(),
            Some(d) => self.overrides(d.into_inner()),
        };
        let faults = raw
            .fault
            .into_iter()
            .enumerate()
            .map(|(i, f)| self.fault(i, f, kind, duration))
            .collect::<Result<Vec<_>, _>>()?;

        let cycles = self.cycles(raw.cycle, duration)?;
        Ok(Scenario {
            name,
            description: raw.description.unwrap_or_default(),
            kind,
            duration,
            seed,
            vehicle,
            motor,
            sensors,
            noise,
            mu,
            vx0,
            driver,
            bench,
            rates,
            diagnosis,
            faults,
            cycles,
        })
    }

    /// `[[cycle]]`: each `start` in `[0, duration)` after the previous cycle's end, each `end`
    /// after its start and at most the next start (default: the next start or `duration`).
    fn cycles(
        &self,
        raw: Vec<Spanned<RawCycle>>,
        duration: f64,
    ) -> Result<Vec<Cycle>, ScenarioError> {
        let mut out: Vec<Cycle> = Vec::with_capacity(raw.len());
        let starts: Vec<f64> = raw.iter().map(|c| *c.get_ref().start.get_ref()).collect();
        for (i, c) in raw.into_iter().enumerate() {
            let c = c.into_inner();
            let key = |k: &str| format!("cycle[{}].{k}", i + 1);
            let start = *c.start.get_ref();
            let earliest = out.last().map_or(0.0, |p| p.end);
            if !(start.is_finite() && start >= earliest && start < duration) {
                return Err(self.err(
                    &c.start,
                    &key("start"),
                    format!(
                        "must lie in [{earliest}, {duration}) s: after the previous cycle's end \
                         and before the end of the run"
                    ),
                ));
            }
            let next = starts.get(i + 1).copied().unwrap_or(duration).min(duration);
            let end = match &c.end {
                None if next <= start => {
                    return Err(self.err(
                        &c.start,
                        &key("start"),
                        format!("the next cycle starts at {next} s: cycles must be in time order"),
                    ));
                }
                None => next,
                Some(e) => {
                    let v = *e.get_ref();
                    if !(v.is_finite() && v > start && v <= next) {
                        return Err(self.err(
                            e,
                            &key("end"),
                            format!(
                                "must lie in ({start}, {next}] s: after its start, at most the \
                                 next cycle's start or the end of the run"
                            ),
                        ));
                    }
                    v
                }
            };
            out.push(Cycle { start, end });
        }
        Ok(out)
    }

    pub(crate) fn overrides(&self, table: RawOverrides) -> Vec<Override> {
        table
            .into_iter()
            .map(|(k, v)| Override {
                line: self.line(&k),
                key: k.into_inner(),
                value: v.into_inner(),
            })
            .collect()
    }

    /// A `[vehicle]`/`[motor]`/`[sensors]` table: `preset = "..."` plus overrides, each checked
    /// against the preset's parameter names and types. `extra` keys are taken out first.
    pub(crate) fn preset(
        &self,
        table: Option<Spanned<RawOverrides>>,
        kind: PresetKind,
        default: &str,
        extra: &[&str],
    ) -> Result<PresetChoice, ScenarioError> {
        let section = kind.table();
        let Some(table) = table else {
            return Ok(PresetChoice {
                preset: default.to_string(),
                line: None,
                overrides: Vec::new(),
            });
        };
        let header_line = self.line(&table);
        let mut overrides = self.overrides(table.into_inner());
        let mut preset_name = default.to_string();
        let mut line = Some(header_line);
        if let Some(i) = overrides.iter().position(|o| o.key == "preset") {
            let o = overrides.remove(i);
            let key = format!("{section}.preset");
            preset_name = o
                .value
                .as_str()
                .ok_or_else(|| {
                    ScenarioError::new(
                        Some(o.line),
                        &key,
                        format!("must be a string, got {}", o.value),
                    )
                })?
                .to_string();
            line = Some(o.line);
        }
        overrides.retain(|o| !extra.contains(&o.key.as_str()));
        let preset = Preset::builtin(kind, &preset_name)
            .map_err(|e| ScenarioError::new(line, format!("{section}.preset"), e.to_string()))?;
        for o in &overrides {
            let key = format!("{section}.{}", o.key);
            let Some(p) = preset.param(&o.key) else {
                let known: Vec<_> = preset.params.iter().map(|p| p.name.as_str()).collect();
                return Err(ScenarioError::new(
                    Some(o.line),
                    key,
                    format!(
                        "unknown parameter of {section} preset {preset_name:?} (known: {})",
                        known.join(", ")
                    ),
                ));
            };
            let same_type = matches!(
                (&p.value, &o.value),
                (
                    toml::Value::Float(_),
                    toml::Value::Float(_) | toml::Value::Integer(_)
                ) | (toml::Value::Integer(_), toml::Value::Integer(_))
                    | (toml::Value::String(_), toml::Value::String(_))
                    | (toml::Value::Boolean(_), toml::Value::Boolean(_))
            );
            if !same_type {
                return Err(ScenarioError::new(
                    Some(o.line),
                    key,
                    format!(
                        "expected a {} ({}), got {}",
                        p.value.type_str(),
                        p.unit,
                        o.value
                    ),
                ));
            }
        }
        Ok(PresetChoice {
            preset: preset_name,
            line,
            overrides,
        })
    }

    fn sensors(
        &self,
        table: Option<Spanned<RawOverrides>>,
    ) -> Result<(PresetChoice, bool), ScenarioError> {
        let mut noise = true;
        if let Some(t) = &table
            && let Some((k, v)) = t.get_ref().iter().find(|(k, _)| k.get_ref() == "noise")
        {
            noise = v.get_ref().as_bool().ok_or_else(|| {
                self.err(
                    k,
                    "sensors.noise",
                    format!("must be true or false, got {}", v.get_ref()),
                )
            })?;
        }
        let choice = self.preset(table, PresetKind::Sensors, "production", &["noise"])?;
        Ok((choice, noise))
    }

    fn driver(
        &self,
        d: Option<Spanned<super::raw::RawDriver>>,
    ) -> Result<DriverSpec, ScenarioError> {
        let Some(d) = d else {
            return Ok(DriverSpec {
                longitudinal: Longitudinal::Throttle(Signal::Constant(0.0)),
                steer: Signal::Constant(0.0),
            });
        };
        let header = self.line(&d);
        let d = d.into_inner();
        let longitudinal = match (d.throttle, d.speed) {
            (Some(_), Some(s)) => {
                return Err(self.err(
                    &s,
                    "driver.speed",
                    "give exactly one of `throttle` or `speed`",
                ));
            }
            (Some(t), None) => {
                let (sig, line) = self.signal(t, "driver.throttle")?;
                let (lo, hi) = sig.range();
                if lo < -1.0 || hi > 1.0 {
                    return Err(ScenarioError::new(
                        Some(line),
                        "driver.throttle",
                        format!("must lie in -1..1, got values from {lo} to {hi}"),
                    ));
                }
                Longitudinal::Throttle(sig)
            }
            (None, Some(s)) => {
                let (sig, line) = self.signal(s, "driver.speed")?;
                let (lo, hi) = sig.range();
                if lo < 0.0 || hi > 70.0 {
                    return Err(ScenarioError::new(
                        Some(line),
                        "driver.speed",
                        format!("must lie in 0..70 m/s, got values from {lo} to {hi}"),
                    ));
                }
                Longitudinal::Speed(sig)
            }
            (None, None) => {
                return Err(ScenarioError::new(
                    Some(header),
                    "driver",
                    "give exactly one of `throttle` or `speed`",
                ));
            }
        };
        let steer = match d.steer {
            None => Signal::Constant(0.0),
            Some(s) => {
                let (sig, line) = self.signal(s, "driver.steer")?;
                let (lo, hi) = sig.range();
                if lo < -MAX_STEER || hi > MAX_STEER {
                    return Err(ScenarioError::new(
                        Some(line),
                        "driver.steer",
                        format!(
                            "front-wheel angle must lie in -{MAX_STEER}..{MAX_STEER} rad, got values from {lo} to {hi}"
                        ),
                    ));
                }
                sig
            }
        };
        Ok(DriverSpec {
            longitudinal,
            steer,
        })
    }

    fn bench(&self, b: Spanned<RawBench>) -> Result<BenchSpec, ScenarioError> {
        let b = b.into_inner();
        let control = match b.control.get_ref().as_str() {
            "speed" => BenchControl::Speed,
            "torque" => BenchControl::Torque,
            other => {
                return Err(self.err(
                    &b.control,
                    "bench.control",
                    format!("must be \"speed\" or \"torque\", got {other:?}"),
                ));
            }
        };
        let (reference, _) = self.signal(b.reference, "bench.reference")?;
        let load_torque = match b.load_torque {
            None => Signal::Constant(0.0),
            Some(s) => self.signal(s, "bench.load_torque")?.0,
        };
        let speed = match b.speed {
            None => Signal::Constant(0.0),
            Some(s) => {
                if control == BenchControl::Speed {
                    return Err(self.err(
                        &s,
                        "bench.speed",
                        "only for control = \"torque\" (the dyno holds this speed); speed control follows `reference`",
                    ));
                }
                self.signal(s, "bench.speed")?.0
            }
        };
        Ok(BenchSpec {
            control,
            reference,
            load_torque,
            speed,
        })
    }

    pub(crate) fn rates(&self, r: Option<super::raw::RawRates>) -> Result<Rates, ScenarioError> {
        let mut rates = Rates::default();
        let Some(r) = r else { return Ok(rates) };
        let positive = |x: f64| x > 0.0;
        if let Some(v) = &r.motor_control {
            rates.motor_control = self.number(
                v,
                "rates.motor_control",
                |x| (1_000.0..=200_000.0).contains(&x),
                "in [1000, 200000] Hz",
            )?;
        }
        if let Some(v) = &r.vehicle {
            rates.vehicle = self.number(v, "rates.vehicle", positive, "> 0 Hz")?;
        }
        if let Some(v) = &r.gps {
            rates.gps = self.number(v, "rates.gps", positive, "> 0 Hz")?;
        }
        let divides = |fast: f64, slow: f64| {
            let n = fast / slow;
            n >= 1.0 && (n - n.round()).abs() < 1e-9 * n
        };
        if !divides(rates.motor_control, rates.vehicle) {
            let at = r.vehicle.as_ref().or(r.motor_control.as_ref());
            return Err(ScenarioError::new(
                at.map(|s| self.line(s)),
                "rates.vehicle",
                format!(
                    "must divide rates.motor_control ({} Hz) a whole number of times, got {} Hz",
                    rates.motor_control, rates.vehicle
                ),
            ));
        }
        if !divides(rates.vehicle, rates.gps) {
            let at = r.gps.as_ref().or(r.vehicle.as_ref());
            return Err(ScenarioError::new(
                at.map(|s| self.line(s)),
                "rates.gps",
                format!(
                    "must divide rates.vehicle ({} Hz) a whole number of times, got {} Hz",
                    rates.vehicle, rates.gps
                ),
            ));
        }
        Ok(rates)
    }

    fn fault(
        &self,
        index: usize,
        f: Spanned<RawFault>,
        kind: ScenarioKind,
        duration: f64,
    ) -> Result<FaultSpec, ScenarioError> {
        let line = self.line(&f);
        let f = f.into_inner();
        let key = |k: &str| format!("fault[{}].{k}", index + 1);
        let target: FaultTarget = f.target.get_ref().parse().map_err(|e| {
            self.err(
                &f.target,
                &key("target"),
                format!("{e}, got {:?}", f.target.get_ref()),
            )
        })?;
        let bench_motor = matches!(target.motor(), Some(wheeldiag_core::MotorId::Bench));
        match kind {
            ScenarioKind::Vehicle if bench_motor => {
                return Err(self.err(
                    &f.target,
                    &key("target"),
                    format!(
                        "{:?} names the bench motor; a vehicle scenario has motors fl, fr, rl, rr",
                        f.target.get_ref()
                    ),
                ));
            }
            ScenarioKind::MotorBench if !bench_motor || target.motor().is_none() => {
                return Err(self.err(
                    &f.target,
                    &key("target"),
                    format!(
                        "{:?} is not a target of a motor-bench scenario (motor.bench.current_a, current_b, position or torque)",
                        f.target.get_ref()
                    ),
                ));
            }
            _ => {}
        }
        let fkind: FaultKind = f.kind.get_ref().parse().map_err(|e| {
            self.err(
                &f.kind,
                &key("kind"),
                format!("{e}, got {:?}", f.kind.get_ref()),
            )
        })?;
        let value = match (fkind, &f.value) {
            (FaultKind::Stuck | FaultKind::Dropout, _) => 0.0,
            (_, None) => {
                return Err(ScenarioError::new(
                    Some(line),
                    key("value"),
                    format!("a {fkind} fault needs a value"),
                ));
            }
            (FaultKind::Noise, Some(v)) => {
                self.number(v, &key("value"), |x| x >= 0.0, "a standard deviation >= 0")?
            }
            (_, Some(v)) => self.number(v, &key("value"), |_| true, "finite")?,
        };
        let start = self.number(&f.start, &key("start"), |x| x >= 0.0, ">= 0 s")?;
        if start >= duration {
            return Err(self.err(
                &f.start,
                &key("start"),
                format!("must be before the end of the run ({duration} s), got {start}"),
            ));
        }
        let end = match &f.end {
            None => None,
            Some(e) => {
                let end = *e.get_ref();
                if !end.is_finite() || end <= start {
                    return Err(self.err(
                        e,
                        &key("end"),
                        format!("must be after start ({start} s), got {end}"),
                    ));
                }
                Some(end)
            }
        };
        Ok(FaultSpec {
            target,
            kind: fkind,
            value,
            start,
            end,
            line,
        })
    }
}
