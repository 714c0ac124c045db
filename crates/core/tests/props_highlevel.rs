//! Property tests of the high-level diagnoser (`HighLevelDiagnoser::step`, vehicle rate):
//! any sequence of samples (plausible and implausible values, NaN, ±inf, held values, time
//! repeated, going back, gaps and jumps) gives finite residuals and thresholds, well-formed
//! events of the matrix's targets, and steps that neither allocate nor overflow their
//! fixed-capacity outputs.

mod props;

use props::*;
use proptest::prelude::*;
use wheeldiag_core::highlevel::{HighLevelConfig, HighLevelDiagnoser, HighLevelFault, SLOTS};
use wheeldiag_core::vehicle::VehicleModelParams;

#[global_allocator]
static ALLOC: Counting = Counting;

const DT: f64 = 1e-3;

fn diagnoser() -> HighLevelDiagnoser {
    HighLevelDiagnoser::new(
        VehicleModelParams::default(),
        HighLevelConfig::default(),
        DT,
    )
    .expect("default configuration")
}

/// Runs `segments` and checks every step; returns the event log.
fn check(segments: &[Segment<VehicleSample>]) -> Result<EventLog<HighLevelFault>, TestCaseError> {
    let mut d = diagnoser();
    let targets = *d.matrix();
    let known = |f: &HighLevelFault| match f {
        HighLevelFault::Unknown => true,
        HighLevelFault::Target(t) => targets.targets.contains(t),
    };
    let ts = times(segments, DT);
    let mut log = EventLog::default();
    let mut i = 0;
    for s in segments {
        for k in 0..s.len {
            let sample = vehicle_at(s, k, ts[i]);
            i += 1;
            let before = allocations();
            let out = *d.step(&sample);
            prop_assert_eq!(allocations(), before, "the step allocated");
            prop_assert!(
                all_finite(&out.values.r),
                "residual {:?} at {:?}",
                out.values.r,
                sample
            );
            prop_assert!(
                all_finite(&out.thresholds) && out.thresholds.iter().all(|&th| th >= 0.0),
                "threshold {:?} at {:?}",
                out.thresholds,
                sample
            );
            let v = &out.values;
            prop_assert!(
                v.kx.is_finite() && v.mass.is_finite() && v.yaw_offset.is_finite(),
                "learnt k_x {} mass {} yaw offset {} at {:?}",
                v.kx,
                v.mass,
                v.yaw_offset,
                sample
            );
            prop_assert!(v.mass > 0.0 && v.kx > 0.0, "k_x {} mass {}", v.kx, v.mass);
            prop_assert!(out.changes.len() <= SLOTS);
            for c in out.changes.iter() {
                log.apply(c, known).map_err(TestCaseError::fail)?;
            }
            prop_assert_eq!(d.active_events().count(), log.open.len());
            prop_assert!(log.open.len() <= SLOTS);
        }
    }
    Ok(log)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// Any sample sequence: finite residuals, thresholds and learnt quantities, well-formed
    /// events, no allocation.
    #[test]
    fn any_sequence_is_diagnosed_finitely(segments in prop::collection::vec(vehicle_segment(), 1..12)) {
        check(&segments)?;
    }

    /// Healthy cruising interrupted by bad segments: the events that the bad data raise are
    /// well formed, and the diagnoser comes back to finite values afterwards.
    #[test]
    fn bad_segments_between_cruises(
        vx in 5.0..40.0f64,
        bad in prop::collection::vec(vehicle_segment(), 1..4),
    ) {
        let good = Segment { sample: cruise(vx), jitter: 0.0, len: 1500, clock: Clock::Nominal };
        let mut segments = vec![good.clone()];
        segments.extend(bad);
        segments.push(good);
        check(&segments)?;
    }
}

fn seg(sample: VehicleSample, len: usize, clock: Clock) -> Segment<VehicleSample> {
    Segment {
        sample,
        jitter: 0.0,
        len,
        clock,
    }
}

/// Wheels spinning at 3× the speed of the car for 2 s, between cruises: an event begins and
/// ends, and the checker of this file sees both.
#[test]
fn spinning_wheels_raise_and_clear_an_event() {
    let spin = VehicleSample {
        omega: [3.0 * 20.0 / 0.32; 4],
        ..cruise(20.0)
    };
    let log = check(&[
        seg(cruise(20.0), 2000, Clock::Nominal),
        seg(spin, 2000, Clock::Nominal),
        seg(cruise(20.0), 4000, Clock::Nominal),
    ])
    .expect("well formed");
    assert!(log.began >= 1, "{log:?}");
    assert_eq!(log.began, log.ended, "{log:?}");
}

/// Found by `bad_segments_between_cruises`: `ax = 1e300` (finite, beyond any sensor) for
/// 97 samples overflowed the online mass to `NaN`. Such a value is now missing.
#[test]
fn ax_1e300_keeps_the_mass_finite() {
    let bad = VehicleSample {
        ax: 1e300,
        ..cruise(0.0)
    };
    check(&[
        seg(cruise(5.0), 1500, Clock::Nominal),
        seg(bad, 97, Clock::Nominal),
        seg(cruise(5.0), 1500, Clock::Nominal),
    ])
    .expect("finite");
}

/// Found by `bad_segments_between_cruises`: an event detected at 1.198 s cleared at 0.3 s
/// after the clock went back. An event now never clears before its detection.
#[test]
fn clock_going_back_never_clears_an_event_before_its_detection() {
    let spin = VehicleSample {
        omega: [3.0 * 20.0 / 0.32; 4],
        ..cruise(20.0)
    };
    let log = check(&[
        seg(cruise(20.0), 1000, Clock::Nominal),
        seg(spin, 2000, Clock::Nominal),
        seg(cruise(20.0), 4000, Clock::Back(2.9)),
    ])
    .expect("well formed");
    assert!(log.ended >= 1, "{log:?}");
}

/// A sample time of NaN or ±inf: the events carry the last finite time.
#[test]
fn nan_time_gives_finite_event_times() {
    let spin = VehicleSample {
        omega: [3.0 * 20.0 / 0.32; 4],
        ..cruise(20.0)
    };
    let log = check(&[
        seg(cruise(20.0), 1000, Clock::Nominal),
        seg(spin, 2000, Clock::Lost(f64::NAN)),
        seg(cruise(20.0), 4000, Clock::Lost(f64::INFINITY)),
    ])
    .expect("well formed");
    assert!(log.began >= 1 && log.ended >= 1, "{log:?}");
}
