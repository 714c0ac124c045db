use super::*;

const TF: u8 = TEST_FAILED;
const TFTOC: u8 = TEST_FAILED_THIS_OPERATION_CYCLE;
const PDTC: u8 = PENDING_DTC;
const CDTC: u8 = CONFIRMED_DTC;
const TNCSLC: u8 = TEST_NOT_COMPLETED_SINCE_LAST_CLEAR;
const TFSLC: u8 = TEST_FAILED_SINCE_LAST_CLEAR;
const TNCTOC: u8 = TEST_NOT_COMPLETED_THIS_OPERATION_CYCLE;
const WIR: u8 = WARNING_INDICATOR_REQUESTED;

fn config(confirmation: u8, healing: u8, aging: u8) -> DemConfig {
    DemConfig {
        confirmation_cycles: confirmation,
        healing_cycles: healing,
        aging_cycles: aging,
        aging_requires_tested_cycle: true,
    }
}

/// One cycle with the given results of DTC 0; returns its status at the end of the cycle.
fn cycle(dem: &mut Dem<2>, results: &[TestResult]) -> u8 {
    dem.start_cycle();
    for r in results {
        dem.report(0, *r);
    }
    dem.end_cycle();
    dem.status(0)
}

use TestResult::{Failed, Passed};

#[test]
fn a_cleared_dtc_is_0x50_and_a_cycle_without_a_result_keeps_bit_6() {
    let mut dem = Dem::<2>::new(config(1, 1, 3));
    assert_eq!(dem.status(0), 0x50);
    assert_eq!(cycle(&mut dem, &[]), TNCSLC | TNCTOC);
    // A result outside a cycle (ignition off) is ignored.
    dem.report(0, Failed);
    assert_eq!(dem.status(0), 0x50);
    // The other DTC is untouched by DTC 0's results.
    assert_eq!(cycle(&mut dem, &[Passed]), 0x00);
    assert_eq!(dem.status(1), 0x50);
}

#[test]
fn a_fault_appears_pending_then_confirmed_after_the_configured_failed_cycles() {
    let mut dem = Dem::<2>::new(config(2, 1, 40));
    dem.start_cycle();
    assert_eq!(dem.status(0), TNCSLC | TNCTOC);
    dem.report(0, Passed);
    assert_eq!(dem.status(0), 0x00);
    dem.report(0, Failed);
    // First failed cycle: failed, pending, not yet confirmed.
    assert_eq!(dem.status(0), TF | TFTOC | PDTC | TFSLC);
    assert_eq!(dem.record(0).map(|r| r.failed_cycles), Some(1));
    // Failing again in the same cycle does not count a second cycle.
    dem.report(0, Failed);
    assert_eq!(dem.record(0).map(|r| r.failed_cycles), Some(1));
    dem.end_cycle();
    assert_eq!(dem.status(0), TF | TFTOC | PDTC | TFSLC);
    // Next cycle: bit 1 cleared and bit 6 set at its start; the fault still latched (bit 0).
    dem.start_cycle();
    assert_eq!(dem.status(0), TF | PDTC | TFSLC | TNCTOC);
    dem.report(0, Failed);
    // Second failed cycle in a row: confirmed, warning indicator on.
    assert_eq!(dem.status(0), TF | TFTOC | PDTC | CDTC | TFSLC | WIR);
    dem.end_cycle();
    assert_eq!(dem.status(0), 0xAF);
}

#[test]
fn confirmation_threshold_1_confirms_at_once_and_a_passed_cycle_resets_the_count() {
    let mut dem = Dem::<2>::new(config(1, 1, 40));
    assert_eq!(cycle(&mut dem, &[Failed]) & CDTC, CDTC);

    let mut dem = Dem::<2>::new(config(2, 1, 40));
    assert_eq!(cycle(&mut dem, &[Failed, Passed]), PDTC | TFTOC | TFSLC);
    // A passed cycle in between: pending healed, the confirmation count starts again.
    assert_eq!(cycle(&mut dem, &[Passed]), TFSLC);
    assert_eq!(cycle(&mut dem, &[Failed, Passed]) & CDTC, 0);
    // A cycle without a completed test neither heals nor resets the count.
    assert_eq!(cycle(&mut dem, &[]), PDTC | TFSLC | TNCTOC);
    assert_eq!(cycle(&mut dem, &[Failed]) & CDTC, CDTC);
}

#[test]
fn a_fault_heals_failed_cleared_pending_cleared_after_a_passed_cycle_confirmed_stays() {
    let mut dem = Dem::<2>::new(config(1, 2, 40));
    assert_eq!(
        cycle(&mut dem, &[Failed]),
        TF | TFTOC | PDTC | CDTC | TFSLC | WIR
    );
    // The fault heals within the next cycle: testFailed cleared at once, pending and the
    // indicator still on inside the cycle.
    dem.start_cycle();
    dem.report(0, Passed);
    assert_eq!(dem.status(0), PDTC | CDTC | TFSLC | WIR);
    dem.end_cycle();
    // After the passed cycle: pending cleared; confirmed stays; the indicator needs 2.
    assert_eq!(dem.status(0), CDTC | TFSLC | WIR);
    assert_eq!(dem.record(0).map(|r| (r.healing, r.aging)), Some((1, 1)));
    assert_eq!(cycle(&mut dem, &[Passed]), CDTC | TFSLC);
    // Healing counts passed cycles in a row: a failure starts it again.
    assert_eq!(
        cycle(&mut dem, &[Failed, Passed]),
        TFTOC | PDTC | CDTC | TFSLC | WIR
    );
    assert_eq!(dem.record(0).map(|r| (r.healing, r.aging)), Some((0, 0)));
}

#[test]
fn a_confirmed_fault_ages_out_after_the_aging_threshold() {
    let mut dem = Dem::<2>::new(config(1, 1, 3));
    cycle(&mut dem, &[Failed]);
    cycle(&mut dem, &[Passed]);
    cycle(&mut dem, &[Passed]);
    assert_eq!(dem.status(0), CDTC | TFSLC);
    assert_eq!(dem.record(0).map(|r| r.aging), Some(2));
    // Untested cycles do not age (aging requires a tested cycle) ...
    cycle(&mut dem, &[]);
    assert_eq!(dem.status(0), CDTC | TFSLC | TNCTOC);
    assert_eq!(dem.record(0).map(|r| r.aging), Some(2));
    // ... the third passed cycle does: confirmedDTC cleared, testFailedSinceLastClear stays.
    assert_eq!(cycle(&mut dem, &[Passed]), TFSLC);
    assert_eq!(dem.record(0).map(|r| r.aging), Some(0));

    // Without that requirement every cycle without failure ages.
    let mut c = config(1, 1, 2);
    c.aging_requires_tested_cycle = false;
    let mut dem = Dem::<2>::new(c);
    cycle(&mut dem, &[Failed]);
    cycle(&mut dem, &[]);
    assert_eq!(dem.status(0) & CDTC, CDTC);
    cycle(&mut dem, &[]);
    assert_eq!(dem.status(0) & CDTC, 0);
}

#[test]
fn clear_restores_0x50_and_starting_a_cycle_ends_the_running_one() {
    let mut dem = Dem::<2>::new(config(1, 1, 2));
    cycle(&mut dem, &[Failed]);
    dem.clear(0);
    assert_eq!(dem.status(0), 0x50);
    assert_eq!(dem.record(0), Some(&DtcRecord::CLEARED));
    dem.start_cycle();
    dem.report(0, Failed);
    dem.report(0, Passed);
    // Starting a cycle while one runs ends it first (pending stays: the cycle failed).
    dem.start_cycle();
    assert_eq!(dem.status(0), PDTC | CDTC | TFSLC | WIR | TNCTOC);
    assert_eq!(dem.cycles(), 3);
    dem.clear(5);
    assert_eq!(dem.status(5), 0);
}

#[test]
fn settings_by_name_are_checked() {
    let mut c = DemConfig::default();
    assert_eq!(
        (c.confirmation_cycles, c.healing_cycles, c.aging_cycles),
        (1, 3, 40)
    );
    c.set("dem.aging_cycles", 5.0).unwrap();
    c.set("dem.confirmation_cycles", 2.0).unwrap();
    c.set("dem.aging_requires_tested_cycle", 0.0).unwrap();
    assert_eq!(c.aging_cycles, 5);
    assert_eq!(c.confirmation_cycles, 2);
    assert!(!c.aging_requires_tested_cycle);
    for (k, v) in [
        ("dem.aging_cycles", 0.0),
        ("dem.healing_cycles", 1.5),
        ("dem.healing_cycles", 256.0),
        ("dem.confirmation_cycles", f64::NAN),
        ("dem.aging_requires_tested_cycle", 2.0),
        ("dem.nope", 1.0),
    ] {
        let e = c.set(k, v).unwrap_err();
        assert_eq!(e.key(), k);
    }
}

#[test]
fn dtc_indices_cover_every_target_once() {
    for i in 0..DTC_COUNT {
        let f = dtc_fault(i).unwrap();
        assert_eq!(dtc_index(f), i);
    }
    assert_eq!(dtc_fault(DTC_COUNT), None);
    assert_eq!(dtc_index(HighLevelFault::Unknown), UNKNOWN_DTC);
    assert_eq!(
        dtc_index(HighLevelFault::Target(FaultTarget::Position(
            MotorId::Bench
        ))),
        29
    );
    let names: [&str; 3] = [NAMES[0], NAMES[3], NAMES[6]];
    assert_eq!(
        names,
        [
            "testFailed",
            "confirmedDTC",
            "testNotCompletedThisOperationCycle"
        ]
    );
    assert!(status::names(0x0C).eq(["pendingDTC", "confirmedDTC"]));
}
