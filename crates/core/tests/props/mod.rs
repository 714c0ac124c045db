//! Shared parts of the property tests (`props_*.rs`): sample-sequence strategies, a counting
//! allocator (the step must not allocate), and the checks of a well-formed event stream.
#![allow(dead_code)]

use proptest::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use wheeldiag_core::isolation::debounce::{Event, EventChange};
use wheeldiag_core::motor::MotorModel;
pub use wheeldiag_core::{MotorSample, VehicleSample};

/// Counts the allocations of the current thread (proptest allocates on its own, so only the
/// calls between [`allocations`] readings are compared).
pub struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; the counter is a thread-local `Cell`.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations made by this thread so far.
pub fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// One channel value: plausible, implausible in magnitude, or not a number.
pub fn value(plausible: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -plausible..plausible,
        1 => (3.0..12.0f64, any::<bool>()).prop_map(|(e, neg)| if neg { -(10f64.powf(e)) } else { 10f64.powf(e) }),
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(f64::MAX), Just(f64::MIN)],
        1 => prop_oneof![Just(0.0), Just(-0.0), Just(f64::MIN_POSITIVE), Just(5e-324)],
        2 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
    ]
}

/// How time moves at the start of a segment (then by `dt` per sample).
#[derive(Clone, Copy, Debug)]
pub enum Clock {
    /// On by the nominal period.
    Nominal,
    /// The same time again for the whole segment.
    Repeated,
    /// Back by this many seconds, then on.
    Back(f64),
    /// A gap of this many seconds, then on.
    Gap(f64),
    /// A jump to this absolute time (any finite value), then on.
    Jump(f64),
    /// Every sample of the segment has this non-finite time; then on from before it.
    Lost(f64),
}

pub fn clock() -> impl Strategy<Value = Clock> {
    prop_oneof![
        6 => Just(Clock::Nominal),
        1 => Just(Clock::Repeated),
        1 => (1e-6..100.0f64).prop_map(Clock::Back),
        1 => (1e-3..1e4f64).prop_map(Clock::Gap),
        1 => (-1e9..1e9f64).prop_map(Clock::Jump),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]
            .prop_map(Clock::Lost),
    ]
}

/// A run of `len` samples of the same channel values (`jitter`: a small ramp added per
/// sample, so that held values still move) under one clock.
#[derive(Clone, Debug)]
pub struct Segment<S> {
    pub sample: S,
    pub jitter: f64,
    pub len: usize,
    pub clock: Clock,
}

/// The times of a sequence of segments, starting at 0 with period `dt`.
pub fn times<S>(segments: &[Segment<S>], dt: f64) -> Vec<f64> {
    let mut t = 0.0;
    let mut out = Vec::new();
    for s in segments {
        match s.clock {
            Clock::Nominal | Clock::Repeated | Clock::Lost(_) => {}
            Clock::Back(b) => t -= b,
            Clock::Gap(g) => t += g,
            Clock::Jump(j) => t = j,
        }
        for _ in 0..s.len {
            out.push(match s.clock {
                Clock::Lost(x) => x,
                _ => t,
            });
            if !matches!(s.clock, Clock::Repeated) {
                t += dt;
            }
        }
    }
    out
}

pub fn vehicle_sample() -> impl Strategy<Value = VehicleSample> {
    (
        [
            value(15.0),
            value(15.0),
            value(2.0),
            value(60.0),
            value(60.0),
            value(0.6),
        ],
        [value(200.0), value(200.0), value(200.0), value(200.0)],
        [value(3000.0), value(3000.0), value(3000.0), value(3000.0)],
    )
        .prop_map(|(a, omega, torque_cmd)| VehicleSample {
            t: 0.0,
            ax: a[0],
            ay: a[1],
            yaw_rate: a[2],
            vx: a[3],
            vx_gps: a[4],
            steer: a[5],
            omega,
            torque_cmd,
        })
}

/// A consistent straight-ahead cruise at `vx` (m/s): what a healthy car would log.
pub fn cruise(vx: f64) -> VehicleSample {
    let omega = vx / 0.32;
    VehicleSample {
        t: 0.0,
        ax: 0.0,
        ay: 0.0,
        yaw_rate: 0.0,
        vx,
        vx_gps: vx,
        steer: 0.0,
        omega: [omega; 4],
        // Rolling resistance: f_roll m g r / 4 of the default model.
        torque_cmd: [0.010 * 1850.0 * 9.806_65 * 0.32 / 4.0; 4],
    }
}

pub fn vehicle_segment() -> impl Strategy<Value = Segment<VehicleSample>> {
    (
        prop_oneof![
            3 => vehicle_sample(),
            1 => (0.0..50.0f64).prop_map(cruise),
        ],
        prop_oneof![Just(0.0), -1e-2..1e-2f64],
        1usize..400,
        clock(),
    )
        .prop_map(|(sample, jitter, len, clock)| Segment {
            sample,
            jitter,
            len,
            clock,
        })
}

/// The `k`-th sample of a segment at time `t`.
pub fn vehicle_at(s: &Segment<VehicleSample>, k: usize, t: f64) -> VehicleSample {
    let d = s.jitter * k as f64;
    let v = s.sample;
    VehicleSample {
        t,
        ax: v.ax + d,
        ay: v.ay - d,
        yaw_rate: v.yaw_rate + 0.01 * d,
        vx: v.vx + d,
        vx_gps: v.vx_gps,
        steer: v.steer + 0.001 * d,
        omega: v.omega.map(|w| w + d),
        torque_cmd: v.torque_cmd.map(|q| q - 10.0 * d),
    }
}

pub fn motor_sample() -> impl Strategy<Value = MotorSample> {
    ([
        value(600.0),
        value(600.0),
        value(7.0),
        value(300.0),
        value(300.0),
        value(300.0),
    ],)
        .prop_map(|(a,)| MotorSample {
            t: 0.0,
            ia: a[0],
            ib: a[1],
            theta: a[2],
            omega_r: a[3],
            vd: a[4],
            vq: a[5],
        })
}

pub fn motor_segment() -> impl Strategy<Value = Segment<MotorSample>> {
    (
        motor_sample(),
        prop_oneof![Just(0.0), -1e-1..1e-1f64],
        1usize..800,
        clock(),
    )
        .prop_map(|(sample, jitter, len, clock)| Segment {
            sample,
            jitter,
            len,
            clock,
        })
}

/// The `k`-th sample of a motor segment at time `t`: the angle turns with the segment's
/// speed (when finite), the other channels ramp by the jitter.
pub fn motor_at(s: &Segment<MotorSample>, k: usize, t: f64, dt: f64) -> MotorSample {
    let d = s.jitter * k as f64;
    let m = s.sample;
    let turn = if m.omega_r.is_finite() && m.omega_r.abs() < 1e4 {
        4.0 * m.omega_r * dt * k as f64
    } else {
        0.0
    };
    MotorSample {
        t,
        ia: m.ia + 10.0 * d,
        ib: m.ib - 10.0 * d,
        theta: if m.theta.is_finite() {
            (m.theta + turn).rem_euclid(core::f64::consts::TAU)
        } else {
            m.theta
        },
        omega_r: m.omega_r,
        vd: m.vd + d,
        vq: m.vq - d,
    }
}

/// The seed paper's AC6 motor (Table 5 of the low-level tests: 100 kW IPMSM, 288 V).
pub fn ac6() -> MotorModel {
    MotorModel {
        r: 8.296e-3,
        ld: 0.174e-3,
        lq: 0.293e-3,
        phi_m: 71.115e-3,
        np: 4.0,
        i_max: 500.0,
        dead_time_voltage: 2e-6 * 10e3 * 288.0,
        dead_time_band: 5.0,
        v_dc: 288.0,
        dead_time_declared: true,
    }
}

/// Follows a stream of event changes and checks it is well formed: an event begins (with no
/// `cleared_at`, finite `detected_at`) before it ends, ends once with `cleared_at` finite and
/// not before `detected_at`, and an event of a fault does not begin while one is in progress.
#[derive(Debug)]
pub struct EventLog<F> {
    pub open: Vec<Event<F>>,
    pub began: usize,
    pub ended: usize,
}

impl<F> Default for EventLog<F> {
    fn default() -> Self {
        EventLog {
            open: Vec::new(),
            began: 0,
            ended: 0,
        }
    }
}

impl<F: Copy + PartialEq + core::fmt::Debug> EventLog<F> {
    pub fn apply(&mut self, c: &EventChange<F>, known: impl Fn(&F) -> bool) -> Result<(), String> {
        match c {
            EventChange::Began(e) => {
                if !known(&e.fault) {
                    return Err(format!("unknown fault {:?}", e.fault));
                }
                if !e.detected_at.is_finite() || e.cleared_at.is_some() {
                    return Err(format!("malformed begin {e:?}"));
                }
                if self.open.iter().any(|o| o.fault == e.fault) {
                    return Err(format!("{:?} began twice", e.fault));
                }
                self.open.push(*e);
                self.began += 1;
            }
            EventChange::Ended(e) => {
                let Some(i) = self.open.iter().position(|o| o.fault == e.fault) else {
                    return Err(format!("{:?} ended but never began", e.fault));
                };
                let o = self.open.remove(i);
                let Some(c) = e.cleared_at else {
                    return Err(format!("end without cleared_at {e:?}"));
                };
                if !c.is_finite() || c < e.detected_at || o.detected_at != e.detected_at {
                    return Err(format!("malformed end {e:?} of {o:?}"));
                }
                self.ended += 1;
            }
        }
        Ok(())
    }
}

/// Every value finite.
pub fn all_finite(xs: &[f64]) -> bool {
    xs.iter().all(|x| x.is_finite())
}
