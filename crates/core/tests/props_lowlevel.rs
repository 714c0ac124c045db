//! Property tests of the low-level diagnoser (`LowLevelDiagnoser::step`, motor rate): any
//! sequence of motor samples gives finite residuals, levels, thresholds and learnt voltage
//! errors, well-formed events of the motor's own sensor targets, and steps that do not
//! allocate.

mod props;

use props::*;
use proptest::prelude::*;
use wheeldiag_core::id::{FaultTarget, MotorId, Wheel};
use wheeldiag_core::lowlevel::{LowLevelConfig, LowLevelDiagnoser, SLOTS};

#[global_allocator]
static ALLOC: Counting = Counting;

const DT: f64 = 5e-5;

fn check(
    motor: MotorId,
    segments: &[Segment<MotorSample>],
) -> Result<EventLog<FaultTarget>, TestCaseError> {
    let mut d = LowLevelDiagnoser::new(motor, ac6(), LowLevelConfig::default(), DT)
        .expect("default configuration");
    let known = |f: &FaultTarget| matches!(f, FaultTarget::CurrentA(m) | FaultTarget::CurrentB(m) | FaultTarget::Position(m) if *m == motor);
    let ts = times(segments, DT);
    let mut log = EventLog::default();
    let mut i = 0;
    for s in segments {
        for k in 0..s.len {
            let sample = motor_at(s, k, ts[i], DT);
            i += 1;
            let before = allocations();
            let out = *d.step(&sample);
            prop_assert_eq!(allocations(), before, "the step allocated");
            prop_assert!(
                all_finite(&out.r) && all_finite(&out.level),
                "residual {:?} level {:?} at {:?}",
                out.r,
                out.level,
                sample
            );
            prop_assert!(
                out.r_theta.is_finite(),
                "r_theta {} at {:?}",
                out.r_theta,
                sample
            );
            prop_assert!(
                all_finite(&out.threshold) && out.threshold_theta.is_finite(),
                "thresholds {:?} {} at {:?}",
                out.threshold,
                out.threshold_theta,
                sample
            );
            prop_assert!(
                all_finite(&out.learnt),
                "learnt {:?} at {:?}",
                out.learnt,
                sample
            );
            prop_assert!(out.changes.len() <= SLOTS);
            for c in out.changes.iter() {
                log.apply(c, known).map_err(TestCaseError::fail)?;
            }
            prop_assert_eq!(d.events().active().count(), log.open.len());
            prop_assert_eq!(d.confirmed().is_some(), !log.open.is_empty());
            if let Some(f) = d.confirmed() {
                prop_assert!(log.open.iter().any(|e| e.fault == f), "{:?} not open", f);
            }
        }
    }
    Ok(log)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Any motor sample sequence, on a wheel or the bench.
    #[test]
    fn any_sequence_is_diagnosed_finitely(
        bench in any::<bool>(),
        segments in prop::collection::vec(motor_segment(), 1..10),
    ) {
        let motor = if bench { MotorId::Bench } else { MotorId::Wheel(Wheel::Rl) };
        check(motor, &segments)?;
    }
}

fn seg(sample: MotorSample, len: usize) -> Segment<MotorSample> {
    Segment {
        sample,
        jitter: 0.0,
        len,
        clock: Clock::Nominal,
    }
}

const STILL: MotorSample = MotorSample {
    t: 0.0,
    ia: 0.0,
    ib: 0.0,
    theta: 0.0,
    omega_r: 0.0,
    vd: 0.0,
    vq: 0.0,
};

/// Found by `any_sequence_is_diagnosed_finitely`: `ib = 1e300` (finite, beyond any sensor)
/// made the thresholds infinite. Such a value is now missing.
#[test]
fn ib_1e300_gives_finite_thresholds() {
    check(
        MotorId::Wheel(Wheel::Rl),
        &[
            seg(MotorSample { ib: 1e300, ..STILL }, 400),
            seg(STILL, 400),
        ],
    )
    .expect("finite");
}

/// Found by `any_sequence_is_diagnosed_finitely`: `omega_r = 1.6e8 rad/s` (32 000 rad per
/// sample) made the discretised model, and so the thresholds, diverge to infinity. A speed
/// beyond `MAX_TURN_PER_STEP` is now missing; held long enough, its loss is an event.
#[test]
fn omega_r_1_6e8_gives_finite_thresholds() {
    let log = check(
        MotorId::Wheel(Wheel::Rl),
        &[
            seg(STILL, 1),
            seg(
                MotorSample {
                    omega_r: 161255853.93127236,
                    ..STILL
                },
                4000,
            ),
        ],
    )
    .expect("finite");
    assert!(log.began >= 1, "the speed's loss is an event: {log:?}");
}
