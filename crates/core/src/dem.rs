//! Event status per operation cycle, in the style of the AUTOSAR Diagnostic Event Manager
//! (AUTOSAR CP SWS DiagnosticEventManager, "UDS status byte") and the DTC status byte of
//! ISO 14229-1 (UDS), Annex D. One [`DtcRecord`] per diagnostic trouble code (DTC): here one
//! per fault target of the integrated diagnoser and one for `unknown` ([`dtc_index`]).
//!
//! The monitors (the debouncers of [`crate::isolation::debounce`]) hand the DEM *qualified*
//! results ([`Dem::report`]: failed or passed, after debouncing, as `Dem_SetEventStatus`
//! with `DEM_EVENT_STATUS_FAILED` / `_PASSED`); [`Dem::start_cycle`] and [`Dem::end_cycle`]
//! mark the operation cycle (`Dem_SetOperationCycleState`, ignition on and off). Results
//! outside an operation cycle are ignored. Status bits ([`status`]) and their transitions:
//!
//! | bit | name | set | cleared |
//! | --- | --- | --- | --- |
//! | 0 | testFailed | a failed result | a passed result |
//! | 1 | testFailedThisOperationCycle | a failed result | cycle start |
//! | 2 | pendingDTC | a failed result | end of a cycle that completed the test without failing |
//! | 3 | confirmedDTC | the failed result of the `confirmation_cycles`-th failed cycle in a row | aging: `aging_cycles` cycles without failure |
//! | 4 | testNotCompletedSinceLastClear | clear | any result |
//! | 5 | testFailedSinceLastClear | a failed result | clear |
//! | 6 | testNotCompletedThisOperationCycle | cycle start (and clear) | any result |
//! | 7 | warningIndicatorRequested | with confirmedDTC | healing: `healing_cycles` passed cycles in a row |
//!
//! Counters per DTC ([`DtcRecord`]): `failed_cycles` (failed cycles in a row, the
//! confirmation counter, reset by a passed cycle), `healing` (passed cycles in a row since the
//! last failure) and `aging` (cycles without failure since the last one, counted while
//! confirmedDTC is set). A *passed cycle* is one whose test completed (bit 6 clear at its end)
//! without a failure (bit 1 clear). An aging cycle is a passed cycle, or with
//! `aging_requires_tested_cycle = false` any cycle without failure. A cycle that never
//! completed the test (bit 6 still set at its end) neither heals nor confirms and, by
//! default, does not age.
//!
//! Fixed size (`N` records, a few bytes each), no allocation, no panics: it runs in the
//! vehicle controller beside the diagnoser.

use crate::highlevel::ConfigError;
use crate::highlevel::HighLevelFault;
use crate::id::{FaultTarget, MotorId};

/// The bits of the DTC status byte (ISO 14229-1 D.2).
pub mod status {
    /// Bit 0: the most recent result failed.
    pub const TEST_FAILED: u8 = 1 << 0;
    /// Bit 1: a failed result in the current operation cycle.
    pub const TEST_FAILED_THIS_OPERATION_CYCLE: u8 = 1 << 1;
    /// Bit 2: failed in this or the last completed cycle (not yet healed).
    pub const PENDING_DTC: u8 = 1 << 2;
    /// Bit 3: confirmed (stored), until it ages out.
    pub const CONFIRMED_DTC: u8 = 1 << 3;
    /// Bit 4: no result since the last clear.
    pub const TEST_NOT_COMPLETED_SINCE_LAST_CLEAR: u8 = 1 << 4;
    /// Bit 5: a failed result since the last clear.
    pub const TEST_FAILED_SINCE_LAST_CLEAR: u8 = 1 << 5;
    /// Bit 6: no result yet in the current operation cycle.
    pub const TEST_NOT_COMPLETED_THIS_OPERATION_CYCLE: u8 = 1 << 6;
    /// Bit 7: the warning indicator is requested (confirmed, not yet healed).
    pub const WARNING_INDICATOR_REQUESTED: u8 = 1 << 7;

    /// The status of a DTC after a clear (and before any cycle): `0x50`.
    pub const CLEARED: u8 =
        TEST_NOT_COMPLETED_SINCE_LAST_CLEAR | TEST_NOT_COMPLETED_THIS_OPERATION_CYCLE;

    /// The names of the bits, bit 0 first (the names of ISO 14229-1).
    pub const NAMES: [&str; 8] = [
        "testFailed",
        "testFailedThisOperationCycle",
        "pendingDTC",
        "confirmedDTC",
        "testNotCompletedSinceLastClear",
        "testFailedSinceLastClear",
        "testNotCompletedThisOperationCycle",
        "warningIndicatorRequested",
    ];

    /// The names of the bits set in `byte`, bit 0 first.
    pub fn names(byte: u8) -> impl Iterator<Item = &'static str> {
        NAMES
            .iter()
            .enumerate()
            .filter(move |(i, _)| byte & (1 << i) != 0)
            .map(|(_, n)| *n)
    }
}

use status::*;

/// The DEM settings (`[diagnosis.dem]` of a scenario or recording; [`DemConfig::set`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DemConfig {
    /// `dem.confirmation_cycles` (DemEventConfirmationThreshold): failed cycles in a row that
    /// confirm a DTC; 1 confirms at the first failure. 1..=255, default 1.
    pub confirmation_cycles: u8,
    /// `dem.healing_cycles` (DemIndicatorHealingCycleCounterThreshold): passed cycles in a row
    /// that switch the warning indicator off. 1..=255, default 3 (the OBD practice).
    pub healing_cycles: u8,
    /// `dem.aging_cycles` (DemAgingCycleCounterThreshold): cycles without failure that clear
    /// confirmedDTC. 1..=255, default 40 (the OBD practice of 40 warm-up cycles).
    pub aging_cycles: u8,
    /// `dem.aging_requires_tested_cycle` (DemAgingRequiresTestedCycle): only cycles that
    /// completed the test age (default 1 = true).
    pub aging_requires_tested_cycle: bool,
}

impl Default for DemConfig {
    fn default() -> Self {
        DemConfig {
            confirmation_cycles: 1,
            healing_cycles: 3,
            aging_cycles: 40,
            aging_requires_tested_cycle: true,
        }
    }
}

impl DemConfig {
    /// Overrides one setting by its full name (`dem.confirmation_cycles`, ...); the error names
    /// the key.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ConfigError> {
        let count = |v: f64| {
            if (1.0..=255.0).contains(&v) && libm::trunc(v) == v {
                Ok(v as u8)
            } else {
                Err(ConfigError::invalid(
                    name,
                    "a whole number of cycles, 1..255",
                ))
            }
        };
        match name.strip_prefix("dem.") {
            Some("confirmation_cycles") => self.confirmation_cycles = count(value)?,
            Some("healing_cycles") => self.healing_cycles = count(value)?,
            Some("aging_cycles") => self.aging_cycles = count(value)?,
            Some("aging_requires_tested_cycle") => {
                self.aging_requires_tested_cycle = if value == 0.0 {
                    false
                } else if value == 1.0 {
                    true
                } else {
                    return Err(ConfigError::invalid(name, "a switch: 0 (off) or 1 (on)"));
                }
            }
            _ => return Err(ConfigError::unknown(name)),
        }
        Ok(())
    }
}

/// A qualified (debounced) test result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TestResult {
    /// The monitor's debouncer is failed (an event is in progress).
    Failed,
    /// The monitor's debouncer is passed: evaluated with valid inputs and no evidence.
    Passed,
}

/// The status of one DTC and its counters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DtcRecord {
    /// The status byte ([`status`]).
    pub status: u8,
    /// Failed cycles in a row (the confirmation counter).
    pub failed_cycles: u8,
    /// Passed cycles in a row since the last failure (the healing counter).
    pub healing: u8,
    /// Cycles without failure since the last one while confirmed (the aging counter).
    pub aging: u8,
}

impl DtcRecord {
    /// A cleared record: status `0x50`, counters 0.
    pub const CLEARED: DtcRecord = DtcRecord {
        status: status::CLEARED,
        failed_cycles: 0,
        healing: 0,
        aging: 0,
    };

    fn has(&self, bit: u8) -> bool {
        self.status & bit != 0
    }

    fn report(&mut self, r: TestResult, config: &DemConfig) {
        self.status &=
            !(TEST_NOT_COMPLETED_THIS_OPERATION_CYCLE | TEST_NOT_COMPLETED_SINCE_LAST_CLEAR);
        match r {
            TestResult::Passed => self.status &= !TEST_FAILED,
            TestResult::Failed => {
                if !self.has(TEST_FAILED_THIS_OPERATION_CYCLE) {
                    self.failed_cycles = self.failed_cycles.saturating_add(1);
                }
                self.status |= TEST_FAILED
                    | TEST_FAILED_THIS_OPERATION_CYCLE
                    | PENDING_DTC
                    | TEST_FAILED_SINCE_LAST_CLEAR;
                self.healing = 0;
                self.aging = 0;
                if self.failed_cycles >= config.confirmation_cycles {
                    self.status |= CONFIRMED_DTC | WARNING_INDICATOR_REQUESTED;
                }
            }
        }
    }

    fn end_cycle(&mut self, config: &DemConfig) {
        let tested = !self.has(TEST_NOT_COMPLETED_THIS_OPERATION_CYCLE);
        let failed = self.has(TEST_FAILED_THIS_OPERATION_CYCLE);
        if failed {
            return;
        }
        if tested {
            // A passed cycle: pending heals at once, the indicator after `healing_cycles`.
            self.status &= !PENDING_DTC;
            self.failed_cycles = 0;
            self.healing = self.healing.saturating_add(1);
            if self.healing >= config.healing_cycles {
                self.status &= !WARNING_INDICATOR_REQUESTED;
            }
        }
        if self.has(CONFIRMED_DTC) && (tested || !config.aging_requires_tested_cycle) {
            self.aging = self.aging.saturating_add(1);
            if self.aging >= config.aging_cycles {
                self.status &= !CONFIRMED_DTC;
                self.aging = 0;
            }
        }
    }

    fn start_cycle(&mut self) {
        self.status &= !TEST_FAILED_THIS_OPERATION_CYCLE;
        self.status |= TEST_NOT_COMPLETED_THIS_OPERATION_CYCLE;
    }
}

/// The event memory of `N` DTCs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dem<const N: usize> {
    config: DemConfig,
    records: [DtcRecord; N],
    in_cycle: bool,
    cycles: u32,
}

impl<const N: usize> Dem<N> {
    /// Every DTC cleared (`0x50`), no cycle started.
    pub fn new(config: DemConfig) -> Self {
        Dem {
            config,
            records: [DtcRecord::CLEARED; N],
            in_cycle: false,
            cycles: 0,
        }
    }

    /// The settings.
    pub fn config(&self) -> &DemConfig {
        &self.config
    }

    /// Whether an operation cycle is running.
    pub fn in_cycle(&self) -> bool {
        self.in_cycle
    }

    /// Operation cycles started so far.
    pub fn cycles(&self) -> u32 {
        self.cycles
    }

    /// Starts an operation cycle (ignition on); ends the running one first.
    pub fn start_cycle(&mut self) {
        if self.in_cycle {
            self.end_cycle();
        }
        for r in &mut self.records {
            r.start_cycle();
        }
        self.in_cycle = true;
        self.cycles = self.cycles.saturating_add(1);
    }

    /// Ends the running operation cycle (ignition off): pending, healing and aging are
    /// decided. Without a running cycle nothing happens.
    pub fn end_cycle(&mut self) {
        if !self.in_cycle {
            return;
        }
        let config = self.config;
        for r in &mut self.records {
            r.end_cycle(&config);
        }
        self.in_cycle = false;
    }

    /// A qualified result of DTC `dtc` (ignored outside a cycle or for an index `>= N`).
    pub fn report(&mut self, dtc: usize, result: TestResult) {
        if !self.in_cycle {
            return;
        }
        let config = self.config;
        if let Some(r) = self.records.get_mut(dtc) {
            r.report(result, &config);
        }
    }

    /// Clears DTC `dtc` (UDS ClearDiagnosticInformation): status `0x50`, counters 0 (the test
    /// counts as not completed in this cycle either).
    pub fn clear(&mut self, dtc: usize) {
        if let Some(r) = self.records.get_mut(dtc) {
            *r = DtcRecord::CLEARED;
        }
    }

    /// The record of DTC `dtc`.
    pub fn record(&self, dtc: usize) -> Option<&DtcRecord> {
        self.records.get(dtc)
    }

    /// The status byte of DTC `dtc` (0 for an index `>= N`).
    pub fn status(&self, dtc: usize) -> u8 {
        self.records.get(dtc).map_or(0, |r| r.status)
    }

    /// Every record, in DTC order.
    pub fn records(&self) -> &[DtcRecord; N] {
        &self.records
    }
}

/// Number of DTCs of the integrated diagnoser: the 26 vehicle targets
/// ([`FaultTarget::VEHICLE_TARGETS`]), the 4 bench targets, and `unknown`.
pub const DTC_COUNT: usize = 31;

const BENCH_TARGETS: [FaultTarget; 4] = [
    FaultTarget::MotorTorque(MotorId::Bench),
    FaultTarget::CurrentA(MotorId::Bench),
    FaultTarget::CurrentB(MotorId::Bench),
    FaultTarget::Position(MotorId::Bench),
];

/// The DTC of `unknown`.
pub const UNKNOWN_DTC: usize = DTC_COUNT - 1;

/// The DTC index of a diagnosed fault: its position in [`FaultTarget::VEHICLE_TARGETS`], then
/// the bench targets (`motor.bench.torque`, `.current_a`, `.current_b`, `.position`), then
/// `unknown` ([`UNKNOWN_DTC`]).
pub fn dtc_index(fault: HighLevelFault) -> usize {
    match fault {
        HighLevelFault::Unknown => UNKNOWN_DTC,
        HighLevelFault::Target(t) => FaultTarget::VEHICLE_TARGETS
            .iter()
            .position(|v| *v == t)
            .or_else(|| {
                BENCH_TARGETS
                    .iter()
                    .position(|v| *v == t)
                    .map(|i| i + FaultTarget::VEHICLE_TARGETS.len())
            })
            .unwrap_or(UNKNOWN_DTC),
    }
}

/// The diagnosed fault of DTC index `dtc` ([`dtc_index`]'s inverse).
pub fn dtc_fault(dtc: usize) -> Option<HighLevelFault> {
    let v = FaultTarget::VEHICLE_TARGETS.len();
    if dtc == UNKNOWN_DTC {
        return Some(HighLevelFault::Unknown);
    }
    FaultTarget::VEHICLE_TARGETS
        .get(dtc)
        .or_else(|| dtc.checked_sub(v).and_then(|i| BENCH_TARGETS.get(i)))
        .map(|t| HighLevelFault::Target(*t))
}

#[cfg(test)]
mod tests;
