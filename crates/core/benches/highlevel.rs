//! Speed of one `HighLevelDiagnoser::step` (12 residuals, thresholds, isolation, debounce) on a
//! prepared sample stream, so that only `step` is timed (BENCH_NOTES_highlevel.md).
//!
//! `cargo bench -p wheeldiag-core --bench highlevel`
//!
//! Each case steps a diagnoser that has been warmed up on the first 2 s of its stream through
//! the following 8 s (8000 samples, 0.96 MB, read in order); at the end of the stream it is
//! reset to its warmed-up state (one clone per 8000 steps).

#[path = "highlevel/stream.rs"]
mod stream;

use divan::{Bencher, black_box};
use stream::{DT, Injected, generate};
use wheeldiag_core::FaultTarget;
use wheeldiag_core::VehicleSample;
use wheeldiag_core::highlevel::{HighLevelConfig, HighLevelDiagnoser, HighLevelFault};
use wheeldiag_core::vehicle::VehicleModelParams;

fn main() {
    divan::main();
}

const WARM_UP: usize = 2000;
const TIMED: usize = 8000;
/// A fault starts at 1.3 s, after the diagnoser's start-up (`gate.recovery_time`, 1 s), so that
/// its event is confirmed (and the transients of its onset are over) before the timed part.
const FAULT_FROM: f64 = 1.3;

/// The warmed-up diagnoser and the samples it will be stepped through. Checks that the stream
/// does what the case says: the events in progress after the warm-up are `expect`, and no
/// event begins or ends in the timed part.
fn prepare(
    fault: Injected,
    expect: Option<FaultTarget>,
    config: HighLevelConfig,
) -> (HighLevelDiagnoser, Vec<VehicleSample>) {
    let samples = generate(WARM_UP + TIMED, fault, FAULT_FROM);
    let mut d = HighLevelDiagnoser::new(VehicleModelParams::default(), config, DT).unwrap();
    let (warm, timed) = samples.split_at(WARM_UP);
    for s in warm {
        d.step(s);
    }
    let active: Vec<_> = d.active_events().map(|e| e.fault).collect();
    let want: Vec<_> = expect.map(HighLevelFault::Target).into_iter().collect();
    assert_eq!(active, want, "events in progress after the warm-up");
    let mut check = d.clone();
    for s in timed {
        let changes = &check.step(s).changes;
        assert!(
            changes.is_empty(),
            "{:?}",
            changes.iter().collect::<Vec<_>>()
        );
    }
    (d, timed.to_vec())
}

fn run(b: Bencher, fault: Injected, expect: Option<FaultTarget>) {
    run_with(b, fault, expect, HighLevelConfig::default());
}

fn run_with(b: Bencher, fault: Injected, expect: Option<FaultTarget>, config: HighLevelConfig) {
    let (start, samples) = prepare(fault, expect, config);
    let mut d = start.clone();
    let mut k = 0usize;
    b.bench_local(|| {
        if k == samples.len() {
            k = 0;
            d = start.clone();
        }
        let s = samples.get(k).unwrap();
        k += 1;
        black_box(d.step(black_box(s)).over)
    });
}

/// Fault-free driving: accelerating, braking and a steering sine, sensor noise.
#[divan::bench(sample_count = 200, sample_size = 2000)]
fn fault_free(b: Bencher) {
    run(b, Injected::None, None);
}

/// The same with the sequential test (`wheeldiag_core::sequential`, a CUSUM per residual) on
/// all twelve residuals, as the default `sequential` threshold scheme runs it.
#[divan::bench(sample_count = 200, sample_size = 2000)]
fn fault_free_sequential(b: Bencher) {
    let mut c = HighLevelConfig::default();
    c.set("sequential.drift", 0.5).unwrap();
    c.set("sequential.r1-r12.h", 0.1).unwrap();
    assert!(c.sequential.any());
    run_with(b, Injected::None, None, c);
}

/// The same drive with a front-left wheel-speed offset of 1 km/h from t = 1.3 s: the fault is
/// isolated in every step (r1-r4, r9 over threshold) and its event stays confirmed.
#[divan::bench(sample_count = 200, sample_size = 2000)]
fn wheel_speed_fault(b: Bencher) {
    use wheeldiag_core::Wheel;
    run(
        b,
        Injected::WheelSpeedOffset(0, 1.0 / 3.6 / 0.32),
        Some(FaultTarget::WheelSpeed(Wheel::Fl)),
    );
}
