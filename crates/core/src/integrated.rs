//! The integrated diagnosis of the seed paper (section 4, eq. 44, Table 6): the one entry point
//! [`Diagnoser`], combining the high-level diagnoser ([`crate::highlevel`], vehicle rate) with
//! one low-level diagnoser per motor ([`crate::lowlevel`], motor rate).
//!
//! Table 6 as implemented, per wheel W (`H_W`: the high level has confirmed `motor.W.torque`,
//! eq. 44; `L`: the low level has confirmed a sensor fault from the flags of eqs. 45-46):
//!
//! | low level | `H_W` | reported |
//! | --- | --- | --- |
//! | `L1` only | 0 / 1 | `motor.W.current_a`, tolerable / intolerable |
//! | `L2` only | 0 / 1 | `motor.W.current_b`, tolerable / intolerable |
//! | `L1` and `L2` | 0 / 1 | `motor.W.position`, tolerable / intolerable |
//! | none | 1 | `motor.W.torque`, intolerable (cause not isolated) |
//!
//! A sensor event in progress when `H_W` is confirmed ends and begins again as intolerable
//! (same target, `detected_at` = the time of the escalation); it stays intolerable until it
//! clears (the vehicle has shown the degradation once). When the sensor event clears while
//! `H_W` is still confirmed, `motor.W.torque` begins only if `H_W` is still confirmed
//! `2 × debounce.heal_time` later: the high level's residual filters and debouncer take about
//! that long to forget the sensor fault's torque disturbance, which is not a second fault (an
//! `H_W` that begins within that time after the sensor event cleared waits likewise). A
//! `motor.W.torque` event in progress when the low level isolates a sensor fault of W ends and the sensor event begins, so that
//! the high level's view of a motor sensor fault is reported as that sensor fault.
//!
//! A motor-sensor fault disturbs the torque of its wheel, and the yaw moment it makes can give
//! the high level a pattern that is another column (`sensor.yaw_rate`) or `unknown`. So any
//! other high-level event that begins while a sensor event of wheel W is in progress (or
//! within the grace after it cleared) and whose residuals include W's own wheel residuals
//! (`r_W` or `r_{8+W}`) is taken as `H_W`, the high level's view of that sensor fault, as if it
//! had named `motor.W.torque`; it is not reported itself. This is the single-fault assumption
//! of the seed paper: the low level's isolation is specific, the high level's confirms.
//! The other high-level events (vehicle sensors, `unknown`) pass unchanged.
//!
//! Vehicle mode: the diagnosis is the stream of [`DiagnoserOutput::changes`] of
//! [`Diagnoser::step_vehicle`]; the motor-sensor events of the motor steps since the previous
//! vehicle step are delivered there with their own times. Bench mode (a `motor-bench`
//! scenario): only the low level runs; its events, tolerable by definition, are the
//! [`LowLevelOutput::changes`] of [`Diagnoser::step_motor`].
//!
//! Residual masks (`Event::residuals`): bits 0-11 are r1-r12, then r13, r14 of each motor in
//! wheel order ([`crate::lowlevel::r13_bit`]); [`residual_names`] gives the names of
//! `diagnosis.json` (`r13.fl`, ..., `r13.bench`).

use crate::dem::DemConfig;
use crate::highlevel::{
    ConfigError, HighLevelConfig, HighLevelDiagnoser, HighLevelFault, HighLevelOutput,
};
use crate::id::{FaultTarget, MotorId, Wheel};
use crate::isolation::debounce::{Event, EventChange, EventChanges};
use crate::lowlevel::{LowLevelConfig, LowLevelDiagnoser, LowLevelOutput, SLOTS};
use crate::motor::MotorModel;
use crate::sample::{MotorSample, VehicleSample};

/// A diagnosed fault: a target, or `unknown` (the event's `candidates` are Table 2 columns).
pub type DiagnosedFault = HighLevelFault;

/// An event of the integrated diagnosis.
pub type DiagnosedEvent = Event<DiagnosedFault>;

/// Capacity of the changes of one vehicle step.
pub const MAX_CHANGES: usize = 48;

const VEHICLE_NAMES: [&str; 20] = [
    "r1", "r2", "r3", "r4", "r5", "r6", "r7", "r8", "r9", "r10", "r11", "r12", "r13.fl", "r14.fl",
    "r13.fr", "r14.fr", "r13.rl", "r14.rl", "r13.rr", "r14.rr",
];

/// The names of the residuals in `mask` (layout in the module doc), in bit order; `bench`
/// names the motor residuals `r13.bench`, `r14.bench`.
pub fn residual_names(mask: u32, bench: bool) -> impl Iterator<Item = &'static str> {
    VEHICLE_NAMES
        .iter()
        .enumerate()
        .filter(move |(j, _)| mask & (1 << j) != 0)
        .map(move |(j, n)| match (bench, j) {
            (true, 12) => "r13.bench",
            (true, 13) => "r14.bench",
            _ => n,
        })
}

/// Settings of both levels and of the event memory. [`DiagnoserConfig::set`] sends
/// `lowlevel.*` names to [`LowLevelConfig::set`], `dem.*` names to [`DemConfig::set`] and
/// every other name to [`HighLevelConfig::set`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DiagnoserConfig {
    /// High level.
    pub high: HighLevelConfig,
    /// Low level (the same for every motor).
    pub low: LowLevelConfig,
    /// The event memory's operation-cycle status ([`crate::dem`]).
    pub dem: DemConfig,
}

impl DiagnoserConfig {
    /// Overrides one setting by name (a scenario's `[diagnosis]` table); the error names the key.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ConfigError> {
        if name.starts_with("lowlevel.") {
            self.low.set(name, value)
        } else if name.starts_with("dem.") {
            self.dem.set(name, value)
        } else {
            self.high.set(name, value)
        }
    }
}

/// What one vehicle step produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiagnoserOutput {
    /// Time of the vehicle sample, s.
    pub t: f64,
    /// `H_W` per wheel: the high level's `motor.W.torque` event is in progress.
    pub high_level_flags: [bool; 4],
    /// Integrated events that began or ended since the previous vehicle step.
    pub changes: EventChanges<DiagnosedFault, MAX_CHANGES>,
    /// Changes lost because `changes` was full (0 unless something is badly wrong).
    pub lost_changes: u32,
}

/// The integrated diagnoser.
#[derive(Clone, Debug)]
pub struct Diagnoser {
    high: Option<HighLevelDiagnoser>,
    low: [LowLevelDiagnoser; 4],
    /// `H_W` confirmed, and the high level's torque event (for its residuals).
    h_event: [Option<Event<HighLevelFault>>; 4],
    torque_reported: [Option<DiagnosedEvent>; 4],
    sensor_reported: [Option<DiagnosedEvent>; 4],
    /// `H_W` outlived the sensor event of W that explained it: the torque event begins at
    /// this time if `H_W` is still confirmed then.
    torque_due: [Option<f64>; 4],
    /// When the last sensor event of W cleared.
    sensor_cleared: [Option<f64>; 4],
    /// High-level events taken as `H_W` of a motor-sensor fault (module documentation): the
    /// fault they named, per wheel.
    absorbed: [Option<HighLevelFault>; 4],
    grace: f64,
    /// The last finite time handed in (a non-finite one is replaced by it).
    last_t: f64,
    pending: EventChanges<DiagnosedFault, MAX_CHANGES>,
    lost: u32,
    out: DiagnoserOutput,
}

fn target(e: &Event<FaultTarget>, tolerable: bool) -> DiagnosedEvent {
    Event {
        fault: HighLevelFault::Target(e.fault),
        tolerable,
        detected_at: e.detected_at,
        cleared_at: e.cleared_at,
        residuals: e.residuals,
        candidates: e.candidates,
        plausibility: e.plausibility,
    }
}

fn ended(mut e: DiagnosedEvent, t: f64) -> EventChange<DiagnosedFault> {
    e.cleared_at = Some(crate::isolation::debounce::cleared_time(e.detected_at, t));
    EventChange::Ended(e)
}

impl Diagnoser {
    fn build(
        high: Option<HighLevelDiagnoser>,
        motor: MotorModel,
        low: LowLevelConfig,
        motor_dt: f64,
        ids: [MotorId; 4],
        grace: f64,
    ) -> Result<Self, ConfigError> {
        let mk = |id| LowLevelDiagnoser::new(id, motor, low, motor_dt);
        let [a, b, c, d] = ids;
        Ok(Diagnoser {
            high,
            low: [mk(a)?, mk(b)?, mk(c)?, mk(d)?],
            h_event: [None; 4],
            torque_reported: [None; 4],
            sensor_reported: [None; 4],
            torque_due: [None; 4],
            sensor_cleared: [None; 4],
            absorbed: [None; 4],
            grace,
            last_t: 0.0,
            pending: EventChanges::default(),
            lost: 0,
            out: DiagnoserOutput {
                t: 0.0,
                high_level_flags: [false; 4],
                changes: EventChanges::default(),
                lost_changes: 0,
            },
        })
    }

    /// A vehicle diagnoser: the high level on `vehicle` at `vehicle_dt` (s) and four motors
    /// with the nominal model `motor` at `motor_dt` (s).
    pub fn new_vehicle(
        vehicle: crate::vehicle::VehicleModelParams,
        motor: MotorModel,
        config: DiagnoserConfig,
        vehicle_dt: f64,
        motor_dt: f64,
    ) -> Result<Self, ConfigError> {
        let high = HighLevelDiagnoser::new(vehicle, config.high, vehicle_dt)?;
        let ids = Wheel::ALL.map(MotorId::Wheel);
        let grace = 2.0 * config.high.debounce.heal_time;
        Self::build(Some(high), motor, config.low, motor_dt, ids, grace)
    }

    /// A motor-bench diagnoser: the low level of the single motor [`MotorId::Bench`].
    pub fn new_bench(
        motor: MotorModel,
        config: DiagnoserConfig,
        motor_dt: f64,
    ) -> Result<Self, ConfigError> {
        Self::build(None, motor, config.low, motor_dt, [MotorId::Bench; 4], 0.0)
    }

    /// Whether this is a bench diagnoser.
    pub fn is_bench(&self) -> bool {
        self.high.is_none()
    }

    /// The high-level diagnoser (vehicle mode).
    pub fn high_level(&self) -> Option<&HighLevelDiagnoser> {
        self.high.as_ref()
    }

    /// The low-level diagnoser of `motor` ([`MotorId::Bench`] on the bench).
    pub fn low_level(&self, motor: MotorId) -> &LowLevelDiagnoser {
        // `min(3)`: the bench motor (index 4) uses slot 3, and the index needs no bounds check.
        &self.low[motor.index().min(3)]
    }

    /// `t` if finite (and remembered), else the last finite time: an event time is never
    /// `NaN` or infinite.
    fn clock(&mut self, t: f64) -> f64 {
        if t.is_finite() {
            self.last_t = t;
            t
        } else {
            self.last_t
        }
    }

    fn push(&mut self, c: EventChange<DiagnosedFault>) {
        if !self.pending.push(c) {
            self.lost = self.lost.saturating_add(1);
        }
    }

    /// Diagnoses one motor-rate sample of `motor` (a wheel, or [`MotorId::Bench`]).
    pub fn step_motor(&mut self, motor: MotorId, s: &MotorSample) -> &LowLevelOutput {
        let w = motor.index().min(3);
        let bench = self.high.is_none();
        let h_w = self.h_event.get(w).is_some_and(Option::is_some);
        let low = &mut self.low[w];
        low.set_tolerable(bench || !h_w);
        let out = low.step(s);
        // The changes are copied (to release the borrow) only in the rare step that has some.
        if !bench && !out.changes.is_empty() {
            let changes = out.changes;
            self.integrate_low_level(motor, s.t, &changes);
        }
        self.low[w].output()
    }

    /// The split form of [`Self::step_motor`], for a caller that runs `motor`'s low level
    /// elsewhere (a clone of [`Self::low_level`], stepped on a thread of its own): integrates
    /// the event changes of that low level's step at sample time `t` (s). Called for every
    /// step with changes, in the order `step_motor` would have been called (steps without
    /// changes need no call), it makes the same decisions; this diagnoser's own low level
    /// of `motor` is then not stepped (its [`Self::low_level`] output stays as it was).
    /// The events' `tolerable` is decided here (Table 6), whatever the caller's low level set.
    pub fn integrate_low_level(
        &mut self,
        motor: MotorId,
        t: f64,
        changes: &EventChanges<FaultTarget, SLOTS>,
    ) {
        if self.high.is_none() {
            return;
        }
        let t = self.clock(t);
        let w = motor.index().min(3);
        let h_w = self.h_event.get(w).is_some_and(Option::is_some);
        for ch in changes.iter() {
            self.on_low_change(w, ch, h_w, t);
        }
    }

    fn on_low_change(&mut self, w: usize, ch: &EventChange<FaultTarget>, h_w: bool, t: f64) {
        match ch {
            EventChange::Began(e) => {
                if let Some(due) = self.torque_due.get_mut(w) {
                    *due = None;
                }
                if let Some(te) = self.torque_reported.get_mut(w).and_then(Option::take) {
                    self.push(ended(te, e.detected_at));
                }
                let se = target(e, !h_w);
                if let Some(slot) = self.sensor_reported.get_mut(w) {
                    *slot = Some(se);
                }
                self.push(EventChange::Began(se));
            }
            EventChange::Ended(e) => {
                let cleared = e.cleared_at.unwrap_or(t);
                if let Some(se) = self.sensor_reported.get_mut(w).and_then(Option::take) {
                    self.push(ended(se, cleared));
                }
                if let Some(c) = self.sensor_cleared.get_mut(w) {
                    *c = Some(cleared);
                }
                // H_W without a low-level fault: the cause is not isolated (Table 6), once
                // the high level has had its heal time to forget the sensor fault.
                if h_w {
                    if let Some(due) = self.torque_due.get_mut(w) {
                        *due = Some(cleared + self.grace);
                    }
                }
            }
        }
    }

    /// The wheel whose motor-sensor fault a non-torque high-level event `e` is the view of
    /// (module documentation): on `began`, a wheel with a sensor event in progress or cleared
    /// within the grace whose residuals `r_W`, `r_{8+W}` are in `e`'s; on an end, the wheel
    /// that absorbed the event when it began.
    fn absorbing_wheel(&self, e: &Event<HighLevelFault>, began: bool) -> Option<usize> {
        if !began {
            return self.absorbed.iter().position(|a| *a == Some(e.fault));
        }
        (0..4).find(|&w| {
            let own = (1u32 << w) | (1u32 << (8 + w));
            let active = self.sensor_reported.get(w).is_some_and(Option::is_some);
            let recent = self
                .sensor_cleared
                .get(w)
                .copied()
                .flatten()
                .is_some_and(|c| c + self.grace > e.detected_at);
            let free = self.h_event.get(w).is_some_and(Option::is_none);
            e.residuals & own != 0 && (active || recent) && free
        })
    }

    fn begin_torque(&mut self, w: usize, he: Event<HighLevelFault>, t: f64) {
        let te = Event {
            detected_at: t.max(he.detected_at),
            cleared_at: None,
            tolerable: false,
            ..he
        };
        if let Some(slot) = self.torque_reported.get_mut(w) {
            *slot = Some(te);
        }
        self.push(EventChange::Began(te));
    }

    /// Diagnoses one vehicle-rate sample (vehicle mode; on the bench only the pending changes,
    /// none, are returned).
    pub fn step_vehicle(&mut self, s: &VehicleSample) -> &DiagnoserOutput {
        let changes = match self.high.as_mut() {
            Some(h) => {
                h.hold_learning(self.sensor_reported.iter().any(Option::is_some));
                let mut doubt = 0u8;
                for (i, low) in self.low.iter().enumerate() {
                    if low.in_doubt() || self.sensor_reported.get(i).is_some_and(Option::is_some) {
                        doubt |= 1 << i;
                    }
                }
                h.drives_in_doubt(doubt);
                let o: &HighLevelOutput = h.step(s);
                o.changes
            }
            None => EventChanges::default(),
        };
        self.apply_high_level(s.t, changes.iter())
    }

    /// Integrates high-level event changes computed elsewhere (a replay of high-level events,
    /// or a test) at time `t`; [`Self::step_vehicle`] calls it with the high level's own.
    pub fn apply_high_level<'a>(
        &mut self,
        t: f64,
        changes: impl Iterator<Item = &'a EventChange<HighLevelFault>>,
    ) -> &DiagnoserOutput {
        let t = self.clock(t);
        for ch in changes {
            let (e, began) = match ch {
                EventChange::Began(e) => (*e, true),
                EventChange::Ended(e) => (*e, false),
            };
            let mut wheel = match e.fault {
                HighLevelFault::Target(FaultTarget::MotorTorque(MotorId::Wheel(w))) => {
                    Some(w.index())
                }
                _ => None,
            };
            let mut e = e;
            let absorbing = wheel.is_none().then(|| self.absorbing_wheel(&e, began));
            if let Some((w, &id)) = absorbing
                .flatten()
                .and_then(|w| Some(w).zip(Wheel::ALL.get(w)))
            {
                if let Some(slot) = self.absorbed.get_mut(w) {
                    *slot = began.then_some(e.fault);
                }
                e.fault = HighLevelFault::Target(FaultTarget::MotorTorque(MotorId::Wheel(id)));
                // Its checks judged another sensor's channel.
                e.plausibility = 0;
                wheel = Some(w);
            }
            let Some(w) = wheel else {
                self.push(*ch);
                continue;
            };
            if began {
                if let Some(slot) = self.h_event.get_mut(w) {
                    *slot = Some(e);
                }
                let sensor = self.sensor_reported.get(w).copied().flatten();
                match sensor {
                    Some(se) if se.tolerable => {
                        // Table 6: the high level confirms the degradation: escalate.
                        self.push(ended(se, e.detected_at));
                        let ne = Event {
                            tolerable: false,
                            detected_at: e.detected_at,
                            cleared_at: None,
                            residuals: se.residuals | e.residuals,
                            ..se
                        };
                        if let Some(slot) = self.sensor_reported.get_mut(w) {
                            *slot = Some(ne);
                        }
                        self.push(EventChange::Began(ne));
                    }
                    Some(_) => {}
                    None => {
                        // Raised within the grace after a sensor event of W: the high level's
                        // lagging view of that fault; wait whether it persists.
                        let recent = self
                            .sensor_cleared
                            .get(w)
                            .copied()
                            .flatten()
                            .map(|c| c + self.grace)
                            .filter(|due| *due > e.detected_at);
                        match recent {
                            Some(due) => {
                                if let Some(d) = self.torque_due.get_mut(w) {
                                    *d = Some(due);
                                }
                            }
                            None => self.begin_torque(w, e, e.detected_at),
                        }
                    }
                }
            } else {
                if let Some(slot) = self.h_event.get_mut(w) {
                    *slot = None;
                }
                if let Some(due) = self.torque_due.get_mut(w) {
                    *due = None;
                }
                if let Some(te) = self.torque_reported.get_mut(w).and_then(Option::take) {
                    self.push(ended(te, e.cleared_at.unwrap_or(t)));
                }
            }
        }
        for w in 0..4 {
            let due = self.torque_due.get(w).copied().flatten();
            let he = self.h_event.get(w).copied().flatten();
            if let (Some(due), Some(he)) = (due, he) {
                if t >= due {
                    if let Some(d) = self.torque_due.get_mut(w) {
                        *d = None;
                    }
                    self.begin_torque(w, he, t);
                }
            }
        }
        let out = &mut self.out;
        out.t = t;
        for (f, h) in out.high_level_flags.iter_mut().zip(&self.h_event) {
            *f = h.is_some();
        }
        out.changes = self.pending;
        out.lost_changes = self.lost;
        self.pending.clear();
        self.lost = 0;
        &self.out
    }
}

#[cfg(test)]
mod tests;
