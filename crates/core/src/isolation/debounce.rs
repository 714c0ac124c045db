//! Debouncing and events, in the style of the AUTOSAR Diagnostic Event Manager's counter-based
//! debouncing (AUTOSAR CP SWS DiagnosticEventManager, "Counter based debounce algorithm"):
//! generic over the fault id, so that the high-level diagnoser and the integrated one (low-level
//! flags, motor-sensor targets) share it.
//!
//! Each monitored fault has a fault detection counter. Every step the monitor reports, per
//! fault, one of [`Report::PreFailed`] (the evidence points at this fault), [`Report::PrePassed`]
//! (it does not) or [`Report::NotEvaluable`] (it cannot be judged: a residual it depends on is
//! not evaluable; the counter holds, so a dropout neither raises nor heals). Parameters
//! ([`DebounceParams`], AUTOSAR names in brackets):
//!
//! - `step_up` (DemDebounceCounterIncrementStepSize): added per PreFailed;
//! - `step_down` (DemDebounceCounterDecrementStepSize): subtracted per PrePassed;
//! - `fail_threshold` (DemDebounceCounterFailedThreshold, > 0): at or above it the fault is
//!   *failed*: its event begins;
//! - `pass_threshold` (DemDebounceCounterPassedThreshold, < 0): at or below it the fault is
//!   *passed*: an event in progress ends (healing), which gives `cleared_at`;
//! - `jump_up` (DemDebounceCounterJumpUp, value 0): the first PreFailed after a negative
//!   counter jumps it to 0, so a fault is confirmed `fail_threshold / step_up` steps after its
//!   evidence appears whatever the history;
//! - `jump_down` (DemDebounceCounterJumpDown, value 0): the first PrePassed after a positive
//!   counter jumps it to 0, so healing takes `|pass_threshold| / step_down` steps.
//!
//! The counter stays within `[pass_threshold, fail_threshold]`. Between the thresholds the
//! status is PreFailed or PrePassed after the last report; a single PreFailed sample can only
//! reach the failed state if `step_up >= fail_threshold`, which [`DebounceParams::from_times`]
//! never produces (it needs `fail_threshold >= 2`).

/// Counter-based debounce parameters (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DebounceParams {
    /// Increment per PreFailed report.
    pub step_up: i32,
    /// Decrement per PrePassed report.
    pub step_down: i32,
    /// Failed at or above this counter value (> 0).
    pub fail_threshold: i32,
    /// Passed at or below this counter value (< 0).
    pub pass_threshold: i32,
    /// Jump to 0 on the first PreFailed while the counter is negative.
    pub jump_up: bool,
    /// Jump to 0 on the first PrePassed while the counter is positive.
    pub jump_down: bool,
}

impl DebounceParams {
    /// Parameters from times at step `dt`: with steps of 1 and both jumps, a fault is failed
    /// after `fail_time` (s) of uninterrupted evidence and passed after `heal_time` (s) without
    /// it. Each threshold is at least 2 steps.
    pub fn from_times(
        dt: f64,
        fail_time: f64,
        heal_time: f64,
        jump_up: bool,
        jump_down: bool,
    ) -> Self {
        let steps = |t: f64| {
            let n = if dt > 0.0 { libm::round(t / dt) } else { 0.0 };
            if n.is_finite() {
                (n as i64).clamp(2, 1 << 30) as i32
            } else {
                2
            }
        };
        DebounceParams {
            step_up: 1,
            step_down: 1,
            fail_threshold: steps(fail_time),
            pass_threshold: -steps(heal_time),
            jump_up,
            jump_down,
        }
    }
}

/// A monitor's judgement of one fault in one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Report {
    /// The evidence points at the fault.
    PreFailed,
    /// The evidence does not point at the fault.
    PrePassed,
    /// The fault cannot be judged in this step (counter holds).
    NotEvaluable,
}

/// Debounce status of one fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DebounceStatus {
    /// Confirmed healthy (counter at the pass threshold).
    Passed,
    /// Counting towards passed.
    PrePassed,
    /// Counting towards failed.
    PreFailed,
    /// Confirmed failed (counter at the fail threshold).
    Failed,
}

/// One fault's detection counter and latched failed flag.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Debouncer {
    counter: i32,
    failed: bool,
    status: DebounceStatus,
}

/// A change of the latched failed flag.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transition {
    /// The fault became failed.
    Failed,
    /// The failed fault became passed (healed).
    Healed,
}

impl Debouncer {
    /// A debouncer starting passed.
    pub fn new(p: &DebounceParams) -> Self {
        Debouncer {
            counter: p.pass_threshold,
            failed: false,
            status: DebounceStatus::Passed,
        }
    }

    /// Applies one report.
    #[inline]
    pub fn report(&mut self, p: &DebounceParams, r: Report) -> Option<Transition> {
        match r {
            Report::NotEvaluable => None,
            Report::PreFailed => {
                if p.jump_up && self.counter < 0 {
                    self.counter = 0;
                }
                self.counter = self.counter.saturating_add(p.step_up).min(p.fail_threshold);
                if self.counter >= p.fail_threshold {
                    self.status = DebounceStatus::Failed;
                    if !self.failed {
                        self.failed = true;
                        return Some(Transition::Failed);
                    }
                } else {
                    self.status = DebounceStatus::PreFailed;
                }
                None
            }
            Report::PrePassed => {
                if !self.failed && self.counter <= p.pass_threshold {
                    // Already passed: the common case, nothing changes.
                    return None;
                }
                if p.jump_down && self.counter > 0 {
                    self.counter = 0;
                }
                self.counter = self
                    .counter
                    .saturating_sub(p.step_down)
                    .max(p.pass_threshold);
                if self.counter <= p.pass_threshold {
                    self.status = DebounceStatus::Passed;
                    if self.failed {
                        self.failed = false;
                        return Some(Transition::Healed);
                    }
                } else {
                    self.status = DebounceStatus::PrePassed;
                }
                None
            }
        }
    }

    /// The current status.
    pub fn status(&self) -> DebounceStatus {
        self.status
    }

    /// The fault detection counter.
    pub fn counter(&self) -> i32 {
        self.counter
    }

    /// Whether the fault is confirmed (latched from failed until passed).
    pub fn is_failed(&self) -> bool {
        self.failed
    }
}

/// A diagnosed fault (`spec/diagnosis-output.md`), generic over the fault id `F`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event<F> {
    /// What is diagnosed.
    pub fault: F,
    /// Seed paper Table 6: `false` when the fault degrades the vehicle.
    pub tolerable: bool,
    /// Time the fault was confirmed (after debouncing), s.
    pub detected_at: f64,
    /// Time the confirmation was withdrawn, s; `None` while active.
    pub cleared_at: Option<f64>,
    /// Residuals over threshold at `detected_at` (the producer's bit layout).
    pub residuals: u32,
    /// For an unknown fault: the candidate columns at `detected_at` (the producer's layout).
    pub candidates: u32,
    /// The plausibility checks that failed at `detected_at` ([`crate::plausibility`] bits;
    /// 0: the residuals alone).
    pub plausibility: u8,
}

/// When an event detected at `detected_at` clears at sample time `t`: `t`, or `detected_at`
/// if `t` is earlier (a clock that went back; an event never clears before it was detected)
/// or not a number.
#[inline]
pub fn cleared_time(detected_at: f64, t: f64) -> f64 {
    if t >= detected_at { t } else { detected_at }
}

/// A begin or an end of an event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventChange<F> {
    /// An event began (`cleared_at` is `None`).
    Began(Event<F>),
    /// An event ended (`cleared_at` is set).
    Ended(Event<F>),
}

/// What an event records if it begins in this step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct EventContext {
    /// Time of the step, s.
    pub t: f64,
    /// Residuals over threshold.
    pub residuals: u32,
    /// Candidates (for an unknown fault).
    pub candidates: u32,
    /// Table 6 tolerability.
    pub tolerable: bool,
    /// The plausibility checks failed ([`crate::plausibility`] bits).
    pub plausibility: u8,
}

/// A fixed-capacity list of the event changes of one step (each slot changes at most once per
/// step, so capacity `N` = number of slots never overflows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventChanges<F, const N: usize> {
    items: [Option<EventChange<F>>; N],
    len: usize,
}

impl<F: Copy, const N: usize> Default for EventChanges<F, N> {
    fn default() -> Self {
        EventChanges {
            items: [None; N],
            len: 0,
        }
    }
}

impl<F: Copy, const N: usize> EventChanges<F, N> {
    /// Empties the list.
    #[inline]
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Appends a change; returns `false` (and drops it) if full.
    #[inline]
    pub fn push(&mut self, c: EventChange<F>) -> bool {
        match self.items.get_mut(self.len) {
            Some(slot) => {
                *slot = Some(c);
                self.len += 1;
                true
            }
            None => false,
        }
    }

    /// The changes in the order they happened.
    pub fn iter(&self) -> impl Iterator<Item = &EventChange<F>> {
        self.items.iter().take(self.len).flatten()
    }

    /// Number of changes.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// `N` debounced faults with their events.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventManager<F, const N: usize> {
    params: DebounceParams,
    ids: [F; N],
    debouncers: [Debouncer; N],
    active: [Option<Event<F>>; N],
}

impl<F: Copy, const N: usize> EventManager<F, N> {
    /// A manager of the faults `ids` (slot k = `ids[k]`), all passed.
    pub fn new(params: DebounceParams, ids: [F; N]) -> Self {
        EventManager {
            params,
            ids,
            debouncers: [Debouncer::new(&params); N],
            active: [None; N],
        }
    }

    /// Applies `report` to slot `slot`; returns the event change it causes, if any. An
    /// out-of-range slot is ignored.
    #[inline]
    pub fn report(
        &mut self,
        slot: usize,
        report: Report,
        ctx: &EventContext,
    ) -> Option<EventChange<F>> {
        let d = self.debouncers.get_mut(slot)?;
        let active = self.active.get_mut(slot)?;
        let id = *self.ids.get(slot)?;
        match d.report(&self.params, report)? {
            Transition::Failed => {
                let e = Event {
                    fault: id,
                    tolerable: ctx.tolerable,
                    detected_at: ctx.t,
                    cleared_at: None,
                    residuals: ctx.residuals,
                    candidates: ctx.candidates,
                    plausibility: ctx.plausibility,
                };
                *active = Some(e);
                Some(EventChange::Began(e))
            }
            Transition::Healed => {
                let mut e = active.take()?;
                e.cleared_at = Some(cleared_time(e.detected_at, ctx.t));
                Some(EventChange::Ended(e))
            }
        }
    }

    /// The events in progress (not yet cleared), in slot order.
    pub fn active(&self) -> impl Iterator<Item = &Event<F>> {
        self.active.iter().flatten()
    }

    /// Debounce state of a slot.
    pub fn debouncer(&self, slot: usize) -> Option<&Debouncer> {
        self.debouncers.get(slot)
    }

    /// The slots whose debouncer is [`DebounceStatus::Passed`] (bit k = slot k; slots past 31
    /// are not reported): the qualified "test passed" of the DEM ([`crate::dem`]).
    pub fn passed(&self) -> u32 {
        let mut mask = 0u32;
        for (k, d) in self.debouncers.iter().enumerate().take(32) {
            if d.status == DebounceStatus::Passed {
                mask |= 1 << k;
            }
        }
        mask
    }

    /// The fault id of each slot.
    pub fn ids(&self) -> &[F; N] {
        &self.ids
    }

    /// The debounce parameters.
    pub fn params(&self) -> &DebounceParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> DebounceParams {
        DebounceParams::from_times(1e-3, 0.05, 0.2, true, true)
    }

    fn ctx(t: f64) -> EventContext {
        EventContext {
            t,
            residuals: 0b1001,
            candidates: 0,
            tolerable: false,
            plausibility: 0,
        }
    }

    #[test]
    fn from_times_gives_counts() {
        let p = params();
        assert_eq!((p.fail_threshold, p.pass_threshold), (50, -200));
        assert_eq!(
            DebounceParams::from_times(1e-3, 0.0, f64::NAN, true, true).fail_threshold,
            2
        );
    }

    #[test]
    fn a_single_sample_spike_raises_nothing() {
        let mut m = EventManager::new(params(), ['a']);
        for k in 0..1000 {
            let r = if k % 10 == 3 {
                Report::PreFailed
            } else {
                Report::PrePassed
            };
            assert_eq!(m.report(0, r, &ctx(k as f64 * 1e-3)), None);
        }
        assert_eq!(m.active().count(), 0);
    }

    #[test]
    fn sustained_evidence_raises_after_the_debounce_time_and_heals_with_cleared_at() {
        let mut m = EventManager::new(params(), ['a', 'b']);
        let dt = 1e-3;
        let mut began = None;
        let mut ended = None;
        for k in 0..2000 {
            let t = k as f64 * dt;
            let r = if (1.0..1.5).contains(&t) {
                Report::PreFailed
            } else {
                Report::PrePassed
            };
            match m.report(0, r, &ctx(t)) {
                Some(EventChange::Began(e)) => began = Some(e),
                Some(EventChange::Ended(e)) => ended = Some(e),
                None => {}
            }
            assert_eq!(m.report(1, Report::PrePassed, &ctx(t)), None);
        }
        let b = began.unwrap();
        // Evidence from sample 1000 (t = 1.0); the 50th PreFailed is sample 1049.
        assert!((b.detected_at - 1.049).abs() < 1e-9, "{}", b.detected_at);
        assert_eq!((b.fault, b.residuals, b.cleared_at), ('a', 0b1001, None));
        let e = ended.unwrap();
        // Last PreFailed at 1.499; jump to 0, 200 PrePassed: 1.5 + 0.199.
        assert!(
            (e.cleared_at.unwrap() - 1.699).abs() < 1e-9,
            "{:?}",
            e.cleared_at
        );
        assert_eq!(e.detected_at, b.detected_at);
        assert_eq!(m.active().count(), 0);
    }

    #[test]
    fn not_evaluable_neither_raises_nor_heals() {
        let mut m = EventManager::new(params(), ['a']);
        for k in 0..60 {
            m.report(0, Report::PreFailed, &ctx(k as f64));
        }
        assert!(m.debouncer(0).unwrap().is_failed());
        for k in 0..10_000 {
            assert_eq!(m.report(0, Report::NotEvaluable, &ctx(k as f64)), None);
        }
        assert!(m.debouncer(0).unwrap().is_failed());
        assert_eq!(m.debouncer(0).unwrap().status(), DebounceStatus::Failed);
        // Interrupted evidence during healing restarts from 0 only with jump_up.
        m.report(0, Report::PrePassed, &ctx(0.0));
        assert_eq!(m.debouncer(0).unwrap().counter(), -1);
        assert_eq!(m.debouncer(0).unwrap().status(), DebounceStatus::PrePassed);
        assert!(m.report(7, Report::PreFailed, &ctx(0.0)).is_none());
    }
}
