//! The high-level diagnosis of the seed paper (section 2) as one entry point: residuals r1-r12,
//! adaptive thresholds, isolation by Table 2 and debounced events, one [`HighLevelDiagnoser::step`]
//! per vehicle sample, no allocation.
//!
//! Per step: conditioning of the channels (missing ones flagged and held) → residuals
//! ([`crate::residual`]) → thresholds ([`crate::threshold`]) → pattern of evaluable residuals
//! over threshold (or, with `sequential.*` set, whose CUSUM on `|r| / th` passed its decision
//! threshold, [`crate::sequential`]) → isolation ([`crate::isolation::matching`]) → one debounce slot per matrix
//! column plus one for `unknown` ([`crate::isolation::debounce`]).
//!
//! A confirmed fault whose column still contains every residual over threshold, and which has
//! seen each of them over threshold while it was the decision, stays the decision
//! (hysteresis), so that the decaying tail of its residuals is not taken for a fault with a
//! smaller column; a residual it never raised, or a pattern that grows into exactly another
//! full column, starts a new isolation (sequential faults, as in the paper's figure 6). Reports to the slots: the isolated column's slot gets PreFailed; a column among the
//! candidates of an `unknown` decision is not judged (NotEvaluable) while the `unknown` slot gets
//! PreFailed; every other column gets PrePassed if all of its residuals are evaluable, and
//! NotEvaluable otherwise, so a dropout or the speed gate holds a confirmed fault instead of
//! healing it. The `unknown` slot gets PrePassed on any other decision.
//!
//! A lost signal is evidence of its own: a sensor channel that has delivered good samples and
//! then goes missing (NaN, an empty log field) for [`LOST_SIGNAL_TIME`] without a break
//! reports PreFailed to its own column's slot for as long as it stays missing, through the same
//! debounce, so a dropout longer than `LOST_SIGNAL_TIME + debounce.fail_time` raises an event
//! on that sensor, while scattered missing samples never add up to one (the "signal invalid" event of a
//! production diagnostic manager), not a residual pattern. A channel that has never delivered
//! (a GPS before its first fix) is unavailable, not failed. The torque commands are the
//! controller's own outputs, not sensors, and have no such column.

pub mod config;
pub mod error;
mod learnt;

pub use config::{DebounceTimes, HighLevelConfig};
pub use error::{ConfigError, ConfigErrorKind};

use crate::id::FaultTarget;
use crate::isolation::debounce::{
    DebounceParams, EventChanges, EventContext, EventManager, Report,
};
use crate::isolation::matching::{Isolation, isolate};
use crate::isolation::matrix::{COLUMNS, SignatureMatrix, TABLE2};
use crate::plausibility::MISSING;
use crate::plausibility::vehicle::{SENSORS, VehicleLimits, VehiclePlausibility};
use crate::residual::inputs::InputConditioner;
use crate::residual::{COUNT, ResidualGenerator, ResidualValues, bit, excitation, mass};
use crate::sample::VehicleSample;
use crate::sequential::{self, Cusum};
use crate::threshold::{Drivers, Excitation, ExcitationBank};
use crate::vehicle::VehicleModelParams;

/// A fault id of the high level: a target of the matrix, or `unknown` (`diagnosis.json`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum HighLevelFault {
    /// An isolated target.
    Target(FaultTarget),
    /// Residuals fire that no single column explains better than another; the event's
    /// `candidates` holds the column mask (see [`HighLevelDiagnoser::matrix`]).
    Unknown,
}

/// Number of debounce slots: one per column, one for `unknown`.
pub const SLOTS: usize = COLUMNS + 1;

/// Slot of the `unknown` fault.
pub const UNKNOWN_SLOT: usize = COLUMNS;

/// An event of the high level.
pub type HighLevelEvent = crate::isolation::Event<HighLevelFault>;

/// Everything one step produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HighLevelOutput {
    /// Time of the sample, s.
    pub t: f64,
    /// Residuals, thresholds, model quantities of this step. `values.r[j]` is r_{j+1}.
    pub values: ResidualValues,
    /// Threshold of each residual (same units).
    pub thresholds: [f64; COUNT],
    /// Evaluable residuals over their threshold (`|r| > th`), bit j = r_{j+1}.
    pub over: u16,
    /// Channels finite in this sample ([`crate::residual::inputs::channel`] bits).
    pub valid: u16,
    /// Channels usable (finite for the recovery time).
    pub usable: u16,
    /// The isolation decision of this step (before debouncing).
    pub decision: Isolation,
    /// Events that began or ended in this step.
    pub changes: EventChanges<HighLevelFault, SLOTS>,
}

/// The high-level diagnoser.
#[derive(Clone, Debug)]
pub struct HighLevelDiagnoser {
    dt: f64,
    fixed: bool,
    thresholds: [crate::threshold::ThresholdConstants; COUNT],
    inputs: InputConditioner,
    residuals: ResidualGenerator,
    excitation: ExcitationBank<{ excitation::COUNT }>,
    /// Whether any residual has a sequential test ([`crate::sequential`]).
    sequential: bool,
    cusum: Cusum<COUNT>,
    events: EventManager<HighLevelFault, SLOTS>,
    /// Slots with an event in progress (bit k = slot k).
    failed: u16,
    /// Slots whose debouncer is passed and holds no event (bit k = slot k): a PrePassed or
    /// NotEvaluable report leaves them unchanged, so they are reported to only on PreFailed.
    settled: u16,
    /// Per slot: the residuals seen over threshold while the slot was the decision (reset when
    /// it is neither the decision nor holds an event); the hysteresis holds a slot only for
    /// patterns inside it.
    seen: [u16; SLOTS],
    /// Bumped whenever `seen` of a failed slot changes (part of the decision cache key).
    seen_version: u32,
    /// `over` of the last step.
    last_over: u16,
    /// The full column the pattern grew into, while the pattern is still it (0 otherwise).
    fresh: u16,
    /// The isolation decision of the last step and what it was computed from
    /// (`over`, `evaluable`, `failed`, `seen_version`, `fresh`); the decision is a function of
    /// those.
    decided: Option<(DecisionKey, Isolation)>,
    /// Channels that have delivered at least one good sample (bits of `inputs::channel`).
    delivered: u16,
    /// Consecutive missing samples per channel, saturating.
    missing_run: [u16; crate::residual::inputs::CHANNELS],
    /// [`LOST_SIGNAL_TIME`] in samples.
    lost_after: u16,
    /// The plausibility checks in front of the residuals (`None`: switched off).
    plausibility: Option<VehiclePlausibility>,
    /// The plausibility checks of each slot's channels in this step ([`crate::plausibility`]).
    slot_checks: [u8; SLOTS],
    /// The wheels whose drive has a sensor in doubt ([`HighLevelDiagnoser::drives_in_doubt`]).
    drives_in_doubt: u8,
    /// Another part of the diagnoser has a fault open ([`HighLevelDiagnoser::hold_learning`]).
    external_hold: bool,
    /// The online `k_x` was frozen in the last step.
    kx_frozen: bool,
    /// An event was open in the last step (here or, by `external_hold`, in a low level).
    event_was_open: bool,
    out: HighLevelOutput,
}

/// Time a delivered channel must stay missing without a break before it counts as lost, s:
/// long enough that a CAN frame or two lost (10-20 ms at 1 kHz) is a gap, not a failure.
pub const LOST_SIGNAL_TIME: f64 = 0.05;

/// The sensor target of each channel, in channel bit order ([`crate::residual::inputs`]);
/// `None` for the torque commands.
const LOST_SIGNAL_TARGET: [Option<FaultTarget>; crate::residual::inputs::CHANNELS] = {
    use crate::id::Wheel;
    [
        Some(FaultTarget::Ax),
        Some(FaultTarget::Ay),
        Some(FaultTarget::YawRate),
        Some(FaultTarget::Vx),
        Some(FaultTarget::VxGps),
        Some(FaultTarget::Steer),
        Some(FaultTarget::WheelSpeed(Wheel::Fl)),
        Some(FaultTarget::WheelSpeed(Wheel::Fr)),
        Some(FaultTarget::WheelSpeed(Wheel::Rl)),
        Some(FaultTarget::WheelSpeed(Wheel::Rr)),
        None,
        None,
        None,
        None,
    ]
};

/// The slots (bit c = column c) of the sensor channels in `lost` (channel bits).
fn lost_signal_slots(lost: u16) -> u16 {
    let mut slots = 0u16;
    for (bit, target) in LOST_SIGNAL_TARGET.iter().enumerate() {
        let column = target.and_then(|t| TABLE2.column_of(t));
        if let (Some(c), true) = (column, lost & (1 << bit) != 0) {
            slots |= 1 << c;
        }
    }
    slots
}

/// What a decision is computed from: `over`, `evaluable`, `failed`, `seen_version`, `fresh`.
type DecisionKey = (u16, u16, u16, u32, u16);

/// Every slot's bit.
const ALL_SLOTS: u16 = (1 << SLOTS) - 1;

impl HighLevelDiagnoser {
    /// A diagnoser with nominal model `model` and settings `config` for samples every `dt` (s).
    pub fn new(
        model: VehicleModelParams,
        config: HighLevelConfig,
        dt: f64,
    ) -> Result<Self, ConfigError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ConfigError::invalid("dt", "must be finite and > 0"));
        }
        model.validate()?;
        config.validate()?;
        let recovery = libm::ceil(config.recovery_time / dt);
        let recovery = if recovery.is_finite() {
            recovery.clamp(1.0, 1e9) as u32
        } else {
            1
        };
        let d = &config.debounce;
        let params =
            DebounceParams::from_times(dt, d.fail_time, d.heal_time, d.jump_up, d.jump_down);
        let mut ids = [HighLevelFault::Unknown; SLOTS];
        for (id, t) in ids.iter_mut().zip(TABLE2.targets) {
            *id = HighLevelFault::Target(t);
        }
        Ok(HighLevelDiagnoser {
            dt,
            fixed: config.fixed_thresholds,
            thresholds: config.thresholds,
            inputs: InputConditioner::new(recovery, config.spike_median),
            residuals: ResidualGenerator::new(model, config.residual, dt),
            excitation: ExcitationBank::new(dt, config.threshold_t_hp, config.threshold_t_lp),
            sequential: config.sequential.any(),
            cusum: Cusum::new(config.sequential, dt),
            events: EventManager::new(params, ids),
            failed: 0,
            seen: [0; SLOTS],
            seen_version: 0,
            last_over: 0,
            fresh: 0,
            settled: ALL_SLOTS,
            decided: None,
            delivered: 0,
            missing_run: [0; crate::residual::inputs::CHANNELS],
            lost_after: {
                let n = libm::ceil(LOST_SIGNAL_TIME / dt);
                if n.is_finite() {
                    n.clamp(1.0, 60_000.0) as u16
                } else {
                    1
                }
            },
            plausibility: config
                .plausibility
                .then(|| VehiclePlausibility::new(VehicleLimits::of(&model))),
            slot_checks: [0; SLOTS],
            drives_in_doubt: 0,
            external_hold: false,
            kx_frozen: false,
            event_was_open: false,
            out: HighLevelOutput {
                t: 0.0,
                values: ResidualValues::default(),
                thresholds: [0.0; COUNT],
                over: 0,
                valid: 0,
                usable: 0,
                decision: Isolation::NoFault,
                changes: EventChanges::default(),
            },
        })
    }

    /// The signature matrix the isolation uses (column masks of `unknown` candidates).
    pub fn matrix(&self) -> &'static SignatureMatrix {
        &TABLE2
    }

    /// The sample period, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Events in progress.
    pub fn active_events(&self) -> impl Iterator<Item = &HighLevelEvent> {
        self.events.active()
    }

    /// The debounce state of all slots (slot c = column c, [`UNKNOWN_SLOT`]).
    pub fn events(&self) -> &EventManager<HighLevelFault, SLOTS> {
        &self.events
    }

    /// The slots whose test passed in the last step (bit k = slot k): the debouncer is
    /// passed and every residual of the slot's Table 2 column was evaluable (for `unknown`:
    /// some residual was). What the event memory ([`crate::dem`]) counts as a completed test.
    pub fn passing(&self) -> u16 {
        let evaluable = self.out.values.evaluable;
        let passed = self.events.passed();
        let mut mask = 0u16;
        for c in 0..SLOTS {
            let ok = match TABLE2.columns.get(c) {
                Some(col) => col & evaluable == *col,
                None => evaluable != 0,
            };
            if ok && passed & (1 << c) != 0 {
                mask |= 1 << c;
            }
        }
        mask
    }

    /// The output of the last step.
    pub fn output(&self) -> &HighLevelOutput {
        &self.out
    }

    /// The drivers of residual `r_{j+1}`'s threshold in the last step ([`crate::threshold`]):
    /// what the terms of its adaptive threshold multiply (for a threshold fitted to data).
    pub fn drivers(&self, j: usize) -> Drivers {
        let own = excitation::OF_RESIDUAL
            .get(j)
            .map_or(Excitation::default(), |e| self.excitation.get(*e));
        Drivers {
            own,
            lateral: self.excitation.get(excitation::LATERAL),
            yaw: self.excitation.get(excitation::YAW),
            longitudinal: self.excitation.get(excitation::LONGITUDINAL),
            inv_speed: self.out.values.inv_speed,
        }
    }

    /// Holds everything the diagnoser learns (k_x, its calibration, the rolling radii, the
    /// mass, the sensor offsets) in the coming steps while `hold`: another part of the
    /// diagnoser (a motor's low level, Table 6) has a fault open whose wrong signal reaches the
    /// vehicle model. Stays as set until set again.
    #[inline]
    pub fn hold_learning(&mut self, hold: bool) {
        self.external_hold = hold;
    }

    /// Tells the plausibility checks which wheels' drives have a sensor in doubt (bit i =
    /// wheel i, [`crate::lowlevel::LowLevelDiagnoser::in_doubt`]): their wheel speeds' range
    /// and rate are not blamed on the wheel-speed sensors. Stays as set until set again.
    #[inline]
    pub fn drives_in_doubt(&mut self, wheels: u8) {
        self.drives_in_doubt = wheels;
    }

    /// Diagnoses one vehicle sample.
    pub fn step(&mut self, s: &VehicleSample) -> &HighLevelOutput {
        // A time that is not a number is the last one (events carry finite times).
        let held;
        let s = if s.t.is_finite() {
            s
        } else {
            held = VehicleSample {
                t: self.out.t,
                ..*s
            };
            &held
        };
        // The plausibility checks: an implausible channel is missing from here on, and its
        // sensor's slot gets PreFailed below.
        let checked;
        let (s, implausible, checks) = match self.plausibility.as_mut() {
            Some(p) => {
                let v = p.check(s, self.drives_in_doubt);
                if v.masked != 0 {
                    checked = v.apply(s);
                    (&checked, v.implausible, v.checks)
                } else {
                    (s, v.implausible, v.checks)
                }
            }
            None => (s, 0, [0; SENSORS]),
        };
        let x = self.inputs.condition(s);
        // The online k_x is held while r6 fired in the last step (and for the hold time
        // after): an accelerometer fault corrupts eq. (13)'s numerator.
        self.residuals.hold_kx(self.out.over & bit(6) != 0);
        // Learning stops while a fault may be in the data: an event is open, here or in a
        // motor's low level. A fault's residual dips under its threshold between confirmation
        // and clearing, and what is learnt then alarms for seconds after the fault ended. The
        // rolling radii and the calibrated k_x also hold while any residual is over threshold;
        // the offsets freeze unless the four wheels are alike, a road or load change
        // ([`mass::common_mode`]); the online k_x and the mass freeze for a fault in eq. 13's
        // own inputs only: a drive's torque path (a motor sensor's: a wrong current is a wrong
        // drive torque; or a drive torque event) or the vehicle speed, every slip's reference
        // (broad-000988: a stuck `vx` took k_x into its clamp). Both restart from their last
        // clean values, k_x from a checkpoint older than what a fault may have reached, and
        // k_x from it again when the last event closes (`ResidualGenerator::freeze_learning`).
        // A `vx` fault moves the four wheels alike, as a road change does, but once isolated
        // it is no road change: it freezes them even so.
        let high_open = self.events.active().next().is_some();
        let drive_open = self
            .events
            .active()
            .any(|e| matches!(e.fault, HighLevelFault::Target(FaultTarget::MotorTorque(_))));
        let vx_open = self
            .events
            .active()
            .any(|e| e.fault == HighLevelFault::Target(FaultTarget::Vx));
        let event_open = self.external_hold || high_open;
        let (over, r, th) = (self.out.over, &self.out.values.r, &self.out.thresholds);
        let alike = mass::common_mode(over, r, th);
        self.residuals.hold_radius(over != 0 || event_open);
        // A freeze outlasts its cause while residuals stay over threshold: a wheel that a
        // misled controller spun up is still spinning when the sensor event clears
        // (broad-000442: r2 at 1,000 rad/s² for a second after a current dropout), and a k_x
        // learnt from it took the four wheels' r1-r4 to a common offset.
        let freeze_kx = ((self.external_hold || drive_open) && !alike)
            || vx_open
            || (self.kx_frozen && over != 0 && !alike);
        self.kx_frozen = freeze_kx;
        let ended = self.event_was_open && !event_open;
        self.event_was_open = event_open;
        self.residuals.freeze_learning(
            event_open && !alike,
            freeze_kx,
            over == 0 && !event_open,
            ended,
        );
        self.residuals.hold_mass(over, r, th);
        let out = &mut self.out;
        out.t = s.t;
        out.valid = x.valid;
        out.usable = x.usable;
        self.residuals.step(&x, &mut out.values);
        let v = &out.values;

        // Thresholds (fixed, or adaptive on the filtered exciting inputs).
        if self.fixed {
            for (th, c) in out.thresholds.iter_mut().zip(&self.thresholds) {
                *th = c.fixed;
            }
        } else {
            self.excitation.update(&v.excitation);
            let mut d = Drivers {
                own: Excitation::default(),
                lateral: self.excitation.get(excitation::LATERAL),
                yaw: self.excitation.get(excitation::YAW),
                longitudinal: self.excitation.get(excitation::LONGITUDINAL),
                inv_speed: v.inv_speed,
            };
            let per_residual = self.thresholds.iter().zip(excitation::OF_RESIDUAL);
            for (th, (c, e)) in out.thresholds.iter_mut().zip(per_residual) {
                d.own = self.excitation.get(e);
                *th = c.threshold_with(&d);
            }
        }
        // An uncalibrated wheel's slip offset (`residual::radius`), in both modes.
        for (i, m) in v.calibration_margin.iter().enumerate() {
            out.thresholds[i] += m;
            out.thresholds[8 + i] += m;
        }
        let mut over = 0u16;
        for (j, (th, r)) in out.thresholds.iter().zip(&v.r).enumerate() {
            if libm::fabs(*r) > *th {
                over |= 1 << j;
            }
        }
        let evaluable = v.evaluable;
        if self.sequential {
            let z: [f64; COUNT] =
                core::array::from_fn(|j| sequential::normalised(v.r[j], out.thresholds[j]));
            over |= self.cusum.update(&z, u32::from(evaluable)) as u16;
        }
        over &= evaluable;
        out.over = over;

        // `fresh`: the pattern grew (a residual came over threshold) into exactly a full
        // column; kept while the pattern stays that column.
        if over != self.fresh {
            let grew = over & !self.last_over != 0;
            self.fresh = if grew
                && TABLE2
                    .columns
                    .iter()
                    .any(|c| *c == over && c & evaluable == *c)
            {
                over
            } else {
                0
            };
        }
        self.last_over = over;
        let key = (over, evaluable, self.failed, self.seen_version, self.fresh);
        let decision = match self.decided {
            Some((k, d)) if k == key => d,
            _ => {
                let d = decide(over, evaluable, self.failed, &self.seen, self.fresh);
                self.decided = Some((key, d));
                d
            }
        };
        out.decision = decision;

        let (chosen, candidates) = match decision {
            Isolation::NoFault => (0u16, 0u16),
            Isolation::Isolated { column, .. } => (1 << column, 0),
            Isolation::Unknown { candidates } => (1 << UNKNOWN_SLOT, candidates),
        };
        self.delivered |= x.valid;
        let mut lost = 0u16;
        if x.valid & self.delivered != self.delivered {
            for (bit, run) in self.missing_run.iter_mut().enumerate() {
                let b = 1u16 << bit;
                if self.delivered & !x.valid & b != 0 {
                    *run = run.saturating_add(1);
                    if *run >= self.lost_after {
                        lost |= b;
                    }
                } else {
                    *run = 0;
                }
            }
        } else if self.missing_run.iter().any(|r| *r != 0) {
            self.missing_run = [0; crate::residual::inputs::CHANNELS];
        }
        // A masked channel is implausible, not lost.
        let lost = lost & !implausible;
        let chosen = if lost | implausible == 0 {
            if self.slot_checks != [0; SLOTS] {
                self.slot_checks = [0; SLOTS];
            }
            chosen
        } else {
            self.slot_checks = [0; SLOTS];
            for (bit, c) in checks.iter().enumerate() {
                let missing = if lost & (1 << bit) != 0 { MISSING } else { 0 };
                let column = LOST_SIGNAL_TARGET
                    .get(bit)
                    .copied()
                    .flatten()
                    .and_then(|t| TABLE2.column_of(t));
                if let Some(slot) = column.and_then(|c| self.slot_checks.get_mut(c)) {
                    *slot |= c | missing;
                }
            }
            chosen | lost_signal_slots(lost | implausible)
        };
        for (c, seen) in self.seen.iter_mut().enumerate() {
            let bit = 1u16 << c;
            let new = if chosen & bit != 0 {
                *seen | over
            } else if self.failed & bit == 0 {
                0
            } else {
                *seen
            };
            if new != *seen && self.failed & bit != 0 {
                self.seen_version = self.seen_version.wrapping_add(1);
            }
            *seen = new;
        }
        out.changes.clear();
        // Only slots that can change: not settled, or about to get PreFailed. Ascending slot
        // order, so that the changes come in slot order.
        let mut work = (!self.settled | chosen) & ALL_SLOTS;
        if work == 0 {
            return &self.out;
        }
        let pass_threshold = self.events.params().pass_threshold;
        let mut ctx = EventContext {
            t: s.t,
            residuals: u32::from(over),
            candidates: 0,
            tolerable: false,
            plausibility: 0,
        };
        while work != 0 {
            let c = work.trailing_zeros() as usize;
            work &= work - 1;
            let bit = 1u16 << c;
            let report = if c == UNKNOWN_SLOT {
                ctx.candidates = u32::from(candidates);
                if chosen & bit != 0 {
                    Report::PreFailed
                } else {
                    Report::PrePassed
                }
            } else if chosen & bit != 0 {
                Report::PreFailed
            } else {
                let col = TABLE2.columns.get(c).copied().unwrap_or(0);
                if candidates & bit != 0 || col & evaluable != col {
                    Report::NotEvaluable
                } else {
                    Report::PrePassed
                }
            };
            ctx.plausibility = self.slot_checks.get(c).copied().unwrap_or(0);
            if let Some(ch) = self.events.report(c, report, &ctx) {
                self.failed ^= bit;
                out.changes.push(ch);
            }
            let settled = self
                .events
                .debouncer(c)
                .is_some_and(|d| !d.is_failed() && d.counter() <= pass_threshold);
            if settled {
                self.settled |= bit;
            } else {
                self.settled &= !bit;
            }
        }
        &self.out
    }
}

/// The isolation decision for the residuals `over` threshold among the `evaluable` ones, with
/// the slots `failed` holding an event and the residuals `seen` over threshold while each was
/// the decision, and `fresh` the full column the pattern last grew into: [`isolate`] by
/// Table 2, then the hysteresis of the module doc.
fn decide(over: u16, evaluable: u16, failed: u16, seen: &[u16; SLOTS], fresh: u16) -> Isolation {
    let mut decision = isolate(&TABLE2, over, evaluable);
    // A pattern that grew into exactly one full column (every residual of it evaluable and
    // over threshold, nothing else) is a new fault, not a tail: `fresh` is that column's mask
    // while the pattern stays it (a pattern that shrank into a column, e.g. a wheel-speed
    // fault's r1-r4 + r_{8+i} into the torque column r_i + r_{8+i}, stays a tail).
    let exact = fresh != 0 && over == fresh;
    // Hysteresis: a confirmed fault whose column still contains every residual over
    // threshold, and which has seen each of them over threshold while it was the decision,
    // keeps explaining them, so the decaying tail of its residuals (a subset of its column)
    // is not re-isolated as a smaller column; a residual it never raised starts a new
    // isolation (sequential faults).
    if over != 0 && failed != 0 && !exact {
        let mut sticky = 0u16;
        for (c, (col, seen)) in TABLE2.columns.iter().zip(seen).enumerate() {
            if failed & (1 << c) != 0 && over & !col == 0 && over & !seen == 0 {
                sticky |= 1 << c;
            }
        }
        if sticky.count_ones() == 1 {
            let c = sticky.trailing_zeros() as usize;
            if let Some(t) = TABLE2.targets.get(c) {
                decision = Isolation::Isolated {
                    column: c as u8,
                    target: *t,
                };
            }
        }
    }
    decision
}

#[cfg(test)]
mod tests;
