//! One diagnosis session: the integrated diagnoser of `wheeldiag-core` fed sample by sample
//! (from a live simulation or a recording), its residuals, thresholds and flags kept as a
//! trace, its events collected for `diagnosis.json`. Live runs and replays use this same type,
//! so they diagnose alike.

use crate::collect::motor_slot;
use crate::dem::{PassLog, event_memory, log_mask};
use crate::diagnosis::{Event, EventMemory};
use crate::scheme::Scheme;
use crate::table::Table;
use crate::{ErrorKind, Result, SettingError};
use std::path::Path;
use wheeldiag_core::dem::{DemConfig, UNKNOWN_DTC, dtc_fault, dtc_index};
use wheeldiag_core::integrated::{
    DiagnosedEvent, DiagnosedFault, Diagnoser, DiagnoserConfig, residual_names,
};
use wheeldiag_core::isolation::debounce::{EventChange, EventChanges};
use wheeldiag_core::isolation::matching::Isolation;
use wheeldiag_core::lowlevel::{LowLevelDiagnoser, LowLevelOutput, SLOTS};
use wheeldiag_core::motor::MotorModel;
use wheeldiag_core::vehicle::VehicleModelParams;
use wheeldiag_core::{FaultTarget, MotorId, MotorSample, VehicleSample};
use wheeldiag_sim::drive::MotorParams;
use wheeldiag_sim::scenario::{Cycle, Inverter, Override};

/// High-level residual trace columns (vehicle rate).
pub const RESIDUAL_TRACE: [&str; 52] = [
    "t",
    "r1",
    "r2",
    "r3",
    "r4",
    "r5",
    "r6",
    "r7",
    "r8",
    "r9",
    "r10",
    "r11",
    "r12", //
    "th1",
    "th2",
    "th3",
    "th4",
    "th5",
    "th6",
    "th7",
    "th8",
    "th9",
    "th10",
    "th11",
    "th12", //
    "over",
    "evaluable",
    "kx",
    "kx_observable", //
    "fx_est_fl",
    "fx_est_fr",
    "fx_est_rl",
    "fx_est_rr", //
    "fz_est_fl",
    "fz_est_fr",
    "fz_est_rl",
    "fz_est_rr", //
    "kappa_est_fl",
    "kappa_est_fr",
    "kappa_est_rl",
    "kappa_est_rr", //
    "vy_est",
    "yaw_rate_est",
    "decision",
    "active", //
    "flag_fl",
    "flag_fr",
    "flag_rl",
    "flag_rr",
    "speed_ok",
    "valid",
    "mass_est",
];

/// Low-level residual trace columns (motor rate, decimated for vehicle runs).
pub const LOWLEVEL_TRACE: [&str; 15] = [
    "t",
    "r13",
    "r14",
    "level13",
    "level14",
    "th13",
    "th14",
    "flag_l1",
    "flag_l2",
    "r_theta",
    "th_theta",
    "flag_lt",
    "dead_time_est",
    "flux_error_est",
    "resistance_error_est",
];

/// The diagnoser's nominal motor model: the preset's nominal (cold, datasheet) constants and
/// its inverter's dead-time voltage `t_d f_sw v_dc`; the plant runs hotter (`*_plant_factor`).
pub fn motor_model(m: &MotorParams) -> MotorModel {
    MotorModel {
        r: m.r,
        ld: m.ld,
        lq: m.lq,
        phi_m: m.phi_m,
        np: f64::from(m.np),
        i_max: m.i_max,
        dead_time_voltage: m.dead_time * m.switching_frequency * m.v_dc,
        dead_time_band: m.dead_time_current_band,
        v_dc: m.v_dc,
        dead_time_declared: true,
    }
}

/// The diagnoser's motor model for a recording: the preset's constants with the inverter that
/// the recording's `meta.toml` declares (spec/channels.md); an undeclared one is unknown, with
/// no dead time to start from (the low level learns it), never the preset's.
pub fn recording_motor_model(m: &MotorParams, inverter: &Inverter) -> MotorModel {
    let mut model = motor_model(m);
    match *inverter {
        Inverter::Declared {
            dead_time,
            switching_frequency,
            v_dc,
            current_band,
        } => {
            let f = switching_frequency.unwrap_or(m.switching_frequency);
            let v = v_dc.unwrap_or(m.v_dc);
            model.dead_time_voltage = dead_time * f * v;
            model.dead_time_band = current_band.unwrap_or(m.dead_time_current_band);
            model.v_dc = v;
        }
        Inverter::Unknown => {
            model.dead_time_voltage = 0.0;
            model.dead_time_declared = false;
        }
    }
    model
}

/// Applies a scenario's (or recording's) `[diagnosis]` table: first its threshold scheme
/// (`thresholds = "NAME"`, [`crate::scheme`]; [`Scheme::DEFAULT`] if it names none), then
/// `model.NAME` overrides a nominal vehicle parameter, `lowlevel.*` a low-level setting, every
/// other key a high-level setting (names in the documentation of
/// `wheeldiag_core::highlevel::config` and `wheeldiag_core::lowlevel::config`), whatever their
/// order. Booleans count as 1/0. Errors name the key and its line. Returns the scheme.
pub fn configure(
    model: &mut VehicleModelParams,
    config: &mut DiagnoserConfig,
    overrides: &[Override],
) -> Result<Scheme, SettingError> {
    configure_with(model, config, overrides, None)
}

/// [`configure`] with the scheme `forced` in place of the table's own (a campaign's variants).
pub fn configure_with(
    model: &mut VehicleModelParams,
    config: &mut DiagnoserConfig,
    overrides: &[Override],
    forced: Option<Scheme>,
) -> Result<Scheme, SettingError> {
    let mut flat: Vec<Override> = Vec::with_capacity(overrides.len());
    for o in overrides {
        flatten(&o.key, &o.value, o.line, &mut flat);
    }
    let mut scheme = Scheme::DEFAULT;
    if let Some(o) = flat.iter().find(|o| o.key == crate::scheme::KEY) {
        scheme = o
            .value
            .as_str()
            .and_then(Scheme::from_name)
            .ok_or_else(|| SettingError::NotAScheme {
                line: o.line,
                value: o.value.clone(),
            })?;
    }
    let scheme = forced.unwrap_or(scheme);
    *config = scheme.apply(config).map_err(SettingError::Table)?;
    for o in flat.iter().filter(|o| o.key != crate::scheme::KEY) {
        let value = match &o.value {
            toml::Value::Float(x) => *x,
            toml::Value::Integer(i) => *i as f64,
            toml::Value::Boolean(b) => f64::from(u8::from(*b)),
            other => {
                return Err(SettingError::NotANumber {
                    line: o.line,
                    key: o.key.clone(),
                    value: other.clone(),
                });
            }
        };
        let r = match o.key.strip_prefix("model.") {
            Some(name) => model.set(name, value),
            None => config.set(&o.key, value),
        };
        r.map_err(|error| SettingError::Refused {
            line: o.line,
            key: o.key.clone(),
            error,
        })?;
    }
    model.validate().map_err(SettingError::Model)?;
    Ok(scheme)
}

/// A sub-table of `[diagnosis]` (`[diagnosis.dem]`) as dotted keys (`dem.aging_cycles`).
fn flatten(key: &str, value: &toml::Value, line: usize, out: &mut Vec<Override>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                flatten(&format!("{key}.{k}"), v, line, out);
            }
        }
        v => out.push(Override {
            line,
            key: key.to_string(),
            value: v.clone(),
        }),
    }
}

/// Where the traces of a session go and how long it is expected to be.
pub struct TraceSpec<'a> {
    /// Folder of `residuals.csv` and `lowlevel_W.csv` (no files if `None`).
    pub dir: Option<&'a Path>,
    /// Expected vehicle samples (0 on the bench).
    pub vehicle_samples: u64,
    /// Expected motor samples per motor.
    pub motor_samples: u64,
    /// Every how many motor samples one goes to the low-level CSV trace.
    pub motor_stride: u64,
    /// Keep residual traces at all (`false`: events only, as a campaign needs: no table is
    /// made, `dir` is ignored).
    pub traces: bool,
}

/// One row of a low-level trace ([`LOWLEVEL_TRACE`]).
pub fn low_trace_row(out: &LowLevelOutput) -> [f64; 15] {
    let f = |bit: u8| f64::from(u8::from(out.flags & bit != 0));
    [
        out.t,
        out.r[0],
        out.r[1],
        out.level[0],
        out.level[1],
        out.threshold[0],
        out.threshold[1],
        f(wheeldiag_core::lowlevel::L1),
        f(wheeldiag_core::lowlevel::L2),
        out.r_theta,
        out.threshold_theta,
        f(wheeldiag_core::lowlevel::LT),
        out.learnt[0],
        out.learnt[1],
        out.learnt[2],
    ]
}

/// A motor's low level and its trace, split off a [`DiagnosisRun`]
/// ([`DiagnosisRun::split_low_level`]).
pub struct LowLevelLane {
    motor: MotorId,
    low: LowLevelDiagnoser,
    trace: Option<Table>,
    /// The slots passing after the last step, their DTCs, and the log of them.
    passing: u8,
    dtcs: [usize; SLOTS],
    passes: PassLog,
}

impl LowLevelLane {
    /// Diagnoses one sample of the motor; returns the step's event changes, if any (boxed:
    /// they are rare, and the return value of every other step stays one word).
    pub fn sample(
        &mut self,
        s: &MotorSample,
    ) -> Result<Option<Box<EventChanges<FaultTarget, SLOTS>>>> {
        let out = self.low.step(s);
        if let Some(t) = &mut self.trace {
            t.push(&low_trace_row(out))?;
        }
        let (t, changes_empty) = (out.t, out.changes.is_empty());
        let passing = self.low.passing();
        if passing != self.passing {
            let dtcs = self.dtcs;
            log_mask(
                &mut self.passes,
                t,
                u32::from(self.passing),
                u32::from(passing),
                |k| dtcs.get(k).copied().unwrap_or(UNKNOWN_DTC),
            );
            self.passing = passing;
        }
        let out = self.low.output();
        Ok(if changes_empty {
            None
        } else {
            Some(Box::new(out.changes))
        })
    }
}

/// One change of a diagnosis: an event began (`began`) or ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    /// `true`: the event began; `false`: it ended (its `cleared_at` is set).
    pub began: bool,
    /// The event, as `diagnosis.json` holds it.
    pub event: Event,
}

/// A running diagnosis.
pub struct DiagnosisRun {
    diag: Diagnoser,
    open: Vec<DiagnosedEvent>,
    closed: Vec<DiagnosedEvent>,
    high_trace: Option<Table>,
    low_traces: Vec<Table>,
    low_names: Vec<&'static str>,
    /// `H_W` of the last vehicle step (the trace's `flag_W`).
    flags: [bool; 4],
    /// Every change since the last [`Self::take_changes`], if asked for ([`Self::keep_changes`]).
    changes: Option<Vec<EventChange<DiagnosedFault>>>,
    /// The event memory's settings and heal windows (high level, low level), s.
    dem: DemConfig,
    windows: (f64, f64),
    /// When each DTC's test was passing ([`crate::dem`]); the passing slots of the last
    /// vehicle step and of each motor's last step.
    passes: PassLog,
    high_passing: u16,
    low_passing: [u8; 4],
}

impl DiagnosisRun {
    /// A vehicle diagnosis at the given sample periods (s).
    pub fn vehicle(
        model: VehicleModelParams,
        motor: MotorModel,
        config: DiagnoserConfig,
        vehicle_dt: f64,
        motor_dt: f64,
        trace: &TraceSpec<'_>,
    ) -> Result<Self> {
        let diag = Diagnoser::new_vehicle(model, motor, config, vehicle_dt, motor_dt)
            .map_err(ErrorKind::Diagnoser)?;
        let high_trace = if trace.traces {
            Some(Table::new(
                RESIDUAL_TRACE.to_vec(),
                trace.dir.map(|d| d.join("residuals.csv")).as_deref(),
                trace.vehicle_samples,
                1,
            )?)
        } else {
            None
        };
        Self::build(
            diag,
            &config,
            high_trace,
            vec!["fl", "fr", "rl", "rr"],
            trace,
        )
    }

    /// A motor-bench diagnosis (low level only) at motor sample period `motor_dt` (s).
    pub fn bench(
        motor: MotorModel,
        config: DiagnoserConfig,
        motor_dt: f64,
        trace: &TraceSpec<'_>,
    ) -> Result<Self> {
        let diag = Diagnoser::new_bench(motor, config, motor_dt).map_err(ErrorKind::Diagnoser)?;
        Self::build(diag, &config, None, vec!["bench"], trace)
    }

    fn build(
        diag: Diagnoser,
        config: &DiagnoserConfig,
        high_trace: Option<Table>,
        low_names: Vec<&'static str>,
        trace: &TraceSpec<'_>,
    ) -> Result<Self> {
        let kept: &[&'static str] = if trace.traces { &low_names } else { &[] };
        let low_traces = kept
            .iter()
            .map(|m| {
                Table::new(
                    LOWLEVEL_TRACE.to_vec(),
                    trace
                        .dir
                        .map(|d| d.join(format!("lowlevel_{m}.csv")))
                        .as_deref(),
                    trace.motor_samples,
                    trace.motor_stride,
                )
            })
            .collect::<Result<_>>()?;
        Ok(DiagnosisRun {
            diag,
            open: Vec::new(),
            closed: Vec::new(),
            high_trace,
            low_traces,
            low_names,
            flags: [false; 4],
            changes: None,
            dem: config.dem,
            windows: (
                config.high.debounce.heal_time,
                config.low.debounce.heal_time,
            ),
            passes: PassLog::default(),
            high_passing: 0,
            low_passing: [0; 4],
        })
    }

    /// The DTCs of `motor`'s low-level slots.
    fn low_dtcs(&self, motor: MotorId) -> [usize; SLOTS] {
        self.diag
            .low_level(motor)
            .events()
            .ids()
            .map(|t| dtc_index(DiagnosedFault::Target(t)))
    }

    /// The integrated diagnoser itself (read-only: its learnt quantities, its events).
    pub fn diagnoser(&self) -> &Diagnoser {
        &self.diag
    }

    /// From now on, keeps every change of the diagnosis for [`Self::take_changes`] (a caller
    /// that streams samples and wants each step's changes).
    pub fn keep_changes(&mut self) {
        self.changes.get_or_insert_with(Vec::new);
    }

    /// Whether changes are waiting for [`Self::take_changes`].
    pub fn has_changes(&self) -> bool {
        self.changes.as_ref().is_some_and(|c| !c.is_empty())
    }

    /// The changes since the last call, in order (none unless [`Self::keep_changes`]).
    pub fn take_changes(&mut self) -> Vec<Change> {
        let Some(kept) = self.changes.as_mut().filter(|c| !c.is_empty()) else {
            return Vec::new();
        };
        let kept = std::mem::take(kept);
        kept.iter()
            .map(|c| match c {
                EventChange::Began(e) => Change {
                    began: true,
                    event: self.event(e),
                },
                EventChange::Ended(e) => Change {
                    began: false,
                    event: self.event(e),
                },
            })
            .collect()
    }

    fn record<'a>(&mut self, changes: impl Iterator<Item = &'a EventChange<DiagnosedFault>>) {
        for c in changes {
            if let Some(kept) = &mut self.changes {
                kept.push(*c);
            }
            match c {
                EventChange::Began(e) => self.open.push(*e),
                EventChange::Ended(e) => {
                    self.open
                        .retain(|o| !(o.fault == e.fault && o.detected_at == e.detected_at));
                    self.closed.push(*e);
                }
            }
        }
    }

    /// Diagnoses one motor sample of `motor`. (`inline`: it runs 80 000 times per simulated
    /// second, and its callers are in other crates, e.g. the campaign's observer.)
    #[inline]
    pub fn motor_sample(&mut self, motor: MotorId, s: &MotorSample) -> Result<()> {
        let bench = self.diag.is_bench();
        // By reference: the output with its change list is a few hundred bytes, and this runs
        // 80 000 times per simulated second.
        let out = self.diag.step_motor(motor, s);
        if bench && !out.changes.is_empty() {
            let changes = out.changes;
            self.record_bench(&changes);
        }
        let low = self.diag.low_level(motor);
        let out = low.output();
        let slot = motor_slot(motor);
        if let Some(t) = self.low_traces.get_mut(slot) {
            t.push(&low_trace_row(out))?;
        }
        let passing = low.passing();
        let was = self.low_passing.get(slot).copied().unwrap_or(0);
        if passing != was {
            let t = out.t;
            let dtcs = self.low_dtcs(motor);
            log_mask(
                &mut self.passes,
                t,
                u32::from(was),
                u32::from(passing),
                |k| dtcs.get(k).copied().unwrap_or(UNKNOWN_DTC),
            );
            if let Some(p) = self.low_passing.get_mut(slot) {
                *p = passing;
            }
        }
        Ok(())
    }

    fn record_bench(&mut self, changes: &EventChanges<FaultTarget, SLOTS>) {
        let lifted: Vec<EventChange<DiagnosedFault>> = changes
            .iter()
            .map(|c| match c {
                EventChange::Began(e) => EventChange::Began(lift(e)),
                EventChange::Ended(e) => EventChange::Ended(lift(e)),
            })
            .collect();
        self.record(lifted.iter());
    }

    /// Splits off `motor`'s low level with its trace, to be run elsewhere (a replay runs each
    /// motor on its log's thread): feed it every sample of `motor` instead of
    /// [`Self::motor_sample`], hand its changes to [`Self::integrate_motor`] in sample order,
    /// and give it back with [`Self::rejoin`] before the traces are read.
    pub fn split_low_level(&mut self, motor: MotorId) -> LowLevelLane {
        let trace = self
            .low_traces
            .get_mut(motor_slot(motor))
            .map(|t| std::mem::replace(t, Table::empty()));
        LowLevelLane {
            motor,
            low: self.diag.low_level(motor).clone(),
            trace,
            passing: self
                .low_passing
                .get(motor_slot(motor))
                .copied()
                .unwrap_or(0),
            dtcs: self.low_dtcs(motor),
            passes: PassLog::default(),
        }
    }

    /// The event changes of a split-off low level's step at time `t` (s), in sample order.
    pub fn integrate_motor(
        &mut self,
        motor: MotorId,
        t: f64,
        changes: &EventChanges<FaultTarget, SLOTS>,
    ) {
        if self.diag.is_bench() {
            self.record_bench(changes);
        } else {
            self.diag.integrate_low_level(motor, t, changes);
        }
    }

    /// Takes back a split-off low level's trace.
    pub fn rejoin(&mut self, lane: LowLevelLane) {
        self.passes.merge(lane.passes);
        if let Some(p) = self.low_passing.get_mut(motor_slot(lane.motor)) {
            *p = lane.passing;
        }
        if let (Some(trace), Some(slot)) =
            (lane.trace, self.low_traces.get_mut(motor_slot(lane.motor)))
        {
            *slot = trace;
        }
    }

    /// Diagnoses one vehicle sample.
    pub fn vehicle_sample(&mut self, s: &VehicleSample) -> Result<()> {
        let out = self.diag.step_vehicle(s);
        self.flags = out.high_level_flags;
        if !out.changes.is_empty() {
            let changes = out.changes;
            self.record(changes.iter());
        }
        if let Some(h) = self.diag.high_level() {
            let passing = h.passing();
            if passing != self.high_passing {
                let m = h.matrix();
                let dtc = |c: usize| {
                    m.targets_of(1 << c)
                        .next()
                        .map_or(UNKNOWN_DTC, |t| dtc_index(DiagnosedFault::Target(t)))
                };
                let was = u32::from(self.high_passing);
                log_mask(&mut self.passes, s.t, was, u32::from(passing), dtc);
                self.high_passing = passing;
            }
        }
        if self.high_trace.is_none() {
            return Ok(());
        }
        match (self.high_row(), self.high_trace.as_mut()) {
            (Some(row), Some(trace)) => trace.push(&row),
            _ => Ok(()),
        }
    }

    /// The high level's latest residuals, thresholds and estimates as a row of
    /// [`RESIDUAL_TRACE`] (vehicle runs only).
    pub fn high_row(&self) -> Option<[f64; 52]> {
        let o = self.diag.high_level()?.output();
        let v = &o.values;
        let decision = match o.decision {
            Isolation::NoFault => 0.0,
            Isolation::Isolated { column, .. } => f64::from(column) + 1.0,
            Isolation::Unknown { .. } => -1.0,
        };
        let mut row = [0.0f64; 52];
        row[0] = o.t;
        row[1..13].copy_from_slice(&v.r);
        row[13..25].copy_from_slice(&o.thresholds);
        row[25] = f64::from(o.over);
        row[26] = f64::from(v.evaluable);
        row[27] = v.kx;
        row[28] = f64::from(u8::from(v.kx_observable));
        row[29..33].copy_from_slice(&v.fx);
        row[33..37].copy_from_slice(&v.fz);
        row[37..41].copy_from_slice(&v.kappa);
        row[41] = v.vy_est;
        row[42] = v.yaw_rate_est;
        row[43] = decision;
        row[44] = self.open.len() as f64;
        for (k, h) in self.flags.iter().enumerate() {
            row[45 + k] = f64::from(u8::from(*h));
        }
        row[49] = f64::from(u8::from(v.speed_ok));
        row[50] = f64::from(o.valid);
        row[51] = v.mass;
        Some(row)
    }

    /// Each motor's latest low-level residuals and thresholds as a row of [`LOWLEVEL_TRACE`],
    /// with the motor's name (`fl`, ..., or `bench`).
    pub fn low_rows(&self) -> impl Iterator<Item = (&'static str, [f64; 15])> + '_ {
        self.low_names.iter().map(|name| {
            let motor = MotorId::parse(name).unwrap_or(MotorId::Bench);
            (*name, low_trace_row(self.diag.low_level(motor).output()))
        })
    }

    /// The high-level residual trace (decimated copy for plots), vehicle runs only.
    pub fn high_trace(&self) -> Option<&Table> {
        self.high_trace.as_ref()
    }

    /// The low-level traces with their motor names.
    pub fn low_traces(&self) -> impl Iterator<Item = (&'static str, &Table)> {
        self.low_names.iter().copied().zip(&self.low_traces)
    }

    /// Flushes the traces and returns every event, open ones with `cleared_at = null`.
    pub fn finish(&mut self) -> Result<Vec<Event>> {
        if let Some(t) = &mut self.high_trace {
            t.finish()?;
        }
        for t in &mut self.low_traces {
            t.finish()?;
        }
        Ok(self.events())
    }

    /// [`Self::finish`] with the event memory over the operation `cycles` (empty: one cycle
    /// over `duration`): each event carries its DTC status ([`crate::dem`]).
    pub fn finish_with_memory(
        &mut self,
        cycles: &[Cycle],
        duration: f64,
    ) -> Result<(Vec<Event>, EventMemory)> {
        self.finish()?;
        Ok(self.events_with_memory(cycles, duration))
    }

    /// Every event so far with its DTC status over the operation `cycles` (empty: one cycle
    /// over `duration`), without finishing the traces: what [`Self::finish_with_memory`]
    /// gives if the run ended now.
    pub fn events_with_memory(&self, cycles: &[Cycle], duration: f64) -> (Vec<Event>, EventMemory) {
        let mut events = self.events();
        let raw: Vec<DiagnosedEvent> = self.closed.iter().chain(&self.open).copied().collect();
        let (low_w, high_w) = (self.windows.1, self.windows.0);
        let window = |d: usize| match dtc_fault(d) {
            Some(DiagnosedFault::Target(t)) if t.is_motor_sensor() => low_w,
            _ => high_w,
        };
        let bench = self.diag.is_bench();
        let (memory, per_event) = event_memory(
            self.dem,
            &raw,
            &self.passes,
            window,
            cycles,
            duration,
            bench,
        );
        for (e, d) in events.iter_mut().zip(per_event) {
            e.dem = Some(d);
        }
        (events, memory)
    }

    /// Every event so far (ended ones first, then those in progress, with `cleared_at =
    /// null`), as `diagnosis.json` holds them.
    pub fn events(&self) -> Vec<Event> {
        self.closed
            .iter()
            .chain(&self.open)
            .map(|e| self.event(e))
            .collect()
    }

    /// An event of the integrated diagnoser in the form of `diagnosis.json`.
    fn event(&self, e: &DiagnosedEvent) -> Event {
        let residuals = residual_names(e.residuals, self.diag.is_bench())
            .map(str::to_string)
            .collect();
        let (fault, candidates) = match e.fault {
            DiagnosedFault::Target(t) => (t.to_string(), None),
            DiagnosedFault::Unknown => (
                "unknown".to_string(),
                Some(
                    self.diag
                        .high_level()
                        .map(|h| {
                            h.matrix()
                                .targets_of(e.candidates as u16)
                                .map(|t| t.to_string())
                                .collect()
                        })
                        .unwrap_or_default(),
                ),
            ),
        };
        Event {
            fault,
            tolerable: e.tolerable,
            detected_at: e.detected_at,
            cleared_at: e.cleared_at,
            residuals,
            candidates,
            dem: None,
            plausibility: (e.plausibility != 0).then(|| {
                wheeldiag_core::plausibility::check_names(e.plausibility)
                    .map(str::to_string)
                    .collect()
            }),
        }
    }
}

fn lift(e: &wheeldiag_core::isolation::Event<FaultTarget>) -> DiagnosedEvent {
    DiagnosedEvent {
        fault: DiagnosedFault::Target(e.fault),
        tolerable: true,
        detected_at: e.detected_at,
        cleared_at: e.cleared_at,
        residuals: e.residuals,
        candidates: e.candidates,
        plausibility: e.plausibility,
    }
}
