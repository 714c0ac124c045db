//! Property tests of the integrated diagnoser (`Diagnoser`: four low levels at the motor
//! rate between the high level's vehicle steps, Table 6): any interleaved sample sequences
//! give well-formed integrated events of known targets, no lost changes and no allocation;
//! the bench form likewise.

mod props;

use props::*;
use proptest::prelude::*;
use wheeldiag_core::highlevel::HighLevelFault;
use wheeldiag_core::id::{FaultTarget, MotorId, Wheel};
use wheeldiag_core::integrated::{Diagnoser, DiagnoserConfig, MAX_CHANGES};
use wheeldiag_core::vehicle::VehicleModelParams;

#[global_allocator]
static ALLOC: Counting = Counting;

const VEHICLE_DT: f64 = 1e-3;
/// Motor samples per vehicle sample (a 20 kHz drive under a 1 kHz vehicle bus).
const PER_VEHICLE: usize = 20;
const MOTOR_DT: f64 = VEHICLE_DT / PER_VEHICLE as f64;

fn known(f: &HighLevelFault) -> bool {
    match f {
        HighLevelFault::Unknown => true,
        HighLevelFault::Target(t) => FaultTarget::VEHICLE_TARGETS.contains(t),
    }
}

/// The motor samples of one motor: `segments` flattened, as many as `n` (cycled).
fn motor_stream(segments: &[Segment<MotorSample>], n: usize) -> Vec<MotorSample> {
    let ts = times(segments, MOTOR_DT);
    let mut one = Vec::new();
    let mut i = 0;
    for s in segments {
        for k in 0..s.len {
            one.push(motor_at(s, k, ts[i], MOTOR_DT));
            i += 1;
        }
    }
    (0..n).map(|j| one[j % one.len()]).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Vehicle mode: any vehicle samples, and for each wheel any motor samples.
    #[test]
    fn any_interleaving_gives_well_formed_events(
        vehicle in prop::collection::vec(vehicle_segment(), 1..6),
        motors in prop::collection::vec(prop::collection::vec(motor_segment(), 1..4), 4),
    ) {
        let mut d = Diagnoser::new_vehicle(
            VehicleModelParams::default(),
            ac6(),
            DiagnoserConfig::default(),
            VEHICLE_DT,
            MOTOR_DT,
        )
        .expect("default configuration");
        let vt = times(&vehicle, VEHICLE_DT);
        let n = vt.len().min(800);
        let streams: Vec<Vec<MotorSample>> =
            motors.iter().map(|m| motor_stream(m, n * PER_VEHICLE)).collect();
        let mut log = EventLog::default();
        let mut i = 0;
        'run: for s in &vehicle {
            for k in 0..s.len {
                if i == n {
                    break 'run;
                }
                let before = allocations();
                for (w, stream) in Wheel::ALL.iter().zip(&streams) {
                    for m in &stream[i * PER_VEHICLE..(i + 1) * PER_VEHICLE] {
                        let out = d.step_motor(MotorId::Wheel(*w), m);
                        prop_assert!(all_finite(&out.r) && all_finite(&out.threshold));
                    }
                }
                let out = *d.step_vehicle(&vehicle_at(s, k, vt[i]));
                prop_assert_eq!(allocations(), before, "a step allocated");
                prop_assert_eq!(out.lost_changes, 0, "changes lost");
                prop_assert!(out.changes.len() <= MAX_CHANGES);
                for c in out.changes.iter() {
                    log.apply(c, known).map_err(TestCaseError::fail)?;
                }
                let high = d.high_level().expect("vehicle mode");
                prop_assert!(all_finite(&high.output().values.r) && all_finite(&high.output().thresholds));
                i += 1;
            }
        }
        // At most one event per target and `unknown` in progress.
        prop_assert!(log.open.len() <= FaultTarget::VEHICLE_TARGETS.len() + 1);
    }

    /// Bench mode: the single motor's events are tolerable, of its own sensors, well formed.
    #[test]
    fn bench_events_are_well_formed(segments in prop::collection::vec(motor_segment(), 1..10)) {
        let mut d = Diagnoser::new_bench(ac6(), DiagnoserConfig::default(), MOTOR_DT)
            .expect("default configuration");
        let bench = |f: &FaultTarget| {
            matches!(f, FaultTarget::CurrentA(MotorId::Bench) | FaultTarget::CurrentB(MotorId::Bench) | FaultTarget::Position(MotorId::Bench))
        };
        let ts = times(&segments, MOTOR_DT);
        let mut log = EventLog::default();
        let mut i = 0;
        for s in &segments {
            for k in 0..s.len {
                let before = allocations();
                let out = *d.step_motor(MotorId::Bench, &motor_at(s, k, ts[i], MOTOR_DT));
                prop_assert_eq!(allocations(), before, "the step allocated");
                i += 1;
                for c in out.changes.iter() {
                    let e = match c {
                        wheeldiag_core::isolation::debounce::EventChange::Began(e)
                        | wheeldiag_core::isolation::debounce::EventChange::Ended(e) => e,
                    };
                    prop_assert!(e.tolerable, "a bench event is tolerable: {:?}", e);
                    log.apply(c, bench).map_err(TestCaseError::fail)?;
                }
            }
        }
    }
}
