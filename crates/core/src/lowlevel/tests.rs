//! Closed-loop tests against an independent simulation of a FOC-driven IPMSM (fine RK4 of
//! eq. 30 in the rotor frame, dead-time inverter evaluated per sub-step, PI current control
//! on the measured signals, sensors with noise, offset and 12-bit quantisation). The plant
//! deviates from the diagnoser's nominal model: R × 1.10, φ_m × 0.97, dead-time band 0.6 ×.

extern crate std;

use super::*;
use crate::math::park::{AlphaBeta, SinCos, ab_to_dq, dq_to_ab, inverse_park, park};
use std::vec::Vec;

pub(crate) mod sim {
    use super::*;
    use core::f64::consts::TAU;

    /// A motor of the paper with its drive and sensor data.
    #[derive(Clone, Copy, Debug)]
    pub struct Spec {
        pub r: f64,
        pub ld: f64,
        pub lq: f64,
        pub phi_m: f64,
        pub np: f64,
        pub i_max: f64,
        pub v_dc: f64,
        pub dead_v: f64,
        pub band: f64,
        /// Current angle from the q axis towards −d (MTPA-like), rad.
        pub beta: f64,
    }

    /// Table 4 (AC6 100 kW IPMSM, 288 V, 2 µs dead time at 10 kHz).
    pub const AC6: Spec = Spec {
        r: 8.296e-3,
        ld: 0.174e-3,
        lq: 0.293e-3,
        phi_m: 71.115e-3,
        np: 4.0,
        i_max: 500.0,
        v_dc: 288.0,
        dead_v: 2e-6 * 10e3 * 288.0,
        band: 5.0,
        beta: 0.5,
    };

    /// Table 5 (lab PMSM, 24 V, 0.5 µs dead time at 20 kHz, i_d = 0).
    pub const LAB: Spec = Spec {
        r: 2.0 / 3.0,
        ld: 0.17e-3,
        lq: 0.17e-3,
        phi_m: 1.25e-3,
        np: 4.0,
        i_max: 10.0,
        v_dc: 24.0,
        dead_v: 0.5e-6 * 20e3 * 24.0,
        band: 0.2,
        beta: 0.0,
    };

    impl Spec {
        pub fn model(&self) -> MotorModel {
            MotorModel {
                r: self.r,
                ld: self.ld,
                lq: self.lq,
                phi_m: self.phi_m,
                np: self.np,
                i_max: self.i_max,
                dead_time_voltage: self.dead_v,
                dead_time_band: self.band,
                v_dc: self.v_dc,
                dead_time_declared: true,
            }
        }
    }

    /// An injected sensor fault.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub enum Fault {
        None,
        OffsetA(f64),
        GainB(f64),
        Theta(f64),
    }

    /// Deterministic Gaussian noise (xorshift64* + Box-Muller).
    struct Noise(u64);
    impl Noise {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
            ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn gauss(&mut self) -> f64 {
            let (u, v) = (self.uniform(), self.uniform());
            libm::sqrt(-2.0 * libm::log(u)) * libm::cos(TAU * v)
        }
    }

    fn quantise(x: f64, lsb: f64) -> f64 {
        libm::round(x / lsb) * lsb
    }

    pub struct Bench {
        pub spec: Spec,
        h: f64,
        i: Dq,
        theta: f64,
        xi: Dq,
        noise: Noise,
        bias: (f64, f64),
        last: Option<MotorSample>,
    }

    pub const H: f64 = 50e-6;
    const SUB: usize = 8;
    const BW: f64 = 2500.0;

    impl Bench {
        pub fn new(spec: Spec, seed: u64) -> Self {
            let mut noise = Noise(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
            let fs = 1.5 * spec.i_max;
            let bias = (5e-4 * fs * noise.gauss(), 5e-4 * fs * noise.gauss());
            Bench {
                spec,
                h: H,
                i: Dq::default(),
                theta: 0.3,
                xi: Dq::default(),
                noise,
                bias,
                last: None,
            }
        }

        /// Rotor-frame derivative of eq. (30) with the plant's parameters.
        fn deriv(&self, i: Dq, v: Dq, w: f64) -> Dq {
            let s = &self.spec;
            let (r, phi) = (1.10 * s.r, 0.97 * s.phi_m);
            Dq {
                d: (v.d - r * i.d + w * s.lq * i.q) / s.ld,
                q: (v.q - r * i.q - w * (s.ld * i.d + phi)) / s.lq,
            }
        }

        fn dead_time(&self, i: Dq, sc: SinCos) -> AlphaBeta {
            let (ia, ib) = dq_to_ab(i, sc);
            let band = 0.6 * self.spec.band;
            let e = |x: f64| -self.spec.dead_v * (x / band).clamp(-1.0, 1.0);
            let (ea, eb, ec) = (e(ia), e(ib), e(-ia - ib));
            AlphaBeta {
                alpha: (2.0 * ea - eb - ec) / 3.0,
                beta: (eb - ec) / libm::sqrt(3.0),
            }
        }

        /// One control step: measure, control to `i_ref`, integrate `h` at mechanical speed
        /// `omega_m`. Returns the sample the diagnoser sees.
        pub fn step(&mut self, t: f64, i_mag: f64, omega_m: f64, fault: Fault) -> MotorSample {
            let s = self.spec;
            let fs = 1.5 * s.i_max;
            let lsb = 2.0 * fs / 4096.0;
            let sc_true = SinCos::of(self.theta);
            let (ia, ib) = dq_to_ab(self.i, sc_true);
            let mut ma = quantise(ia + self.bias.0 + 1e-3 * fs * self.noise.gauss(), lsb);
            let mut mb = quantise(ib + self.bias.1 + 1e-3 * fs * self.noise.gauss(), lsb);
            let mut th = quantise(self.theta + 1e-3 * self.noise.gauss(), TAU / 4096.0);
            match fault {
                Fault::None => {}
                Fault::OffsetA(f) => ma += f,
                Fault::GainB(g) => mb *= g,
                Fault::Theta(d) => th += d,
            }
            let th = crate::math::angle::wrap_2pi(th);
            let w_meas = omega_m + 0.05 * self.noise.gauss();
            // PI current control with decoupling on nominal parameters (IMC tuning).
            let sc = SinCos::of(th);
            let im = ab_to_dq(ma, mb, sc);
            let iref = Dq {
                d: -i_mag * libm::sin(s.beta),
                q: i_mag * libm::cos(s.beta),
            };
            let we_m = s.np * w_meas;
            let (ed, eq) = (iref.d - im.d, iref.q - im.q);
            let vd = -we_m * s.lq * im.q + s.ld * BW * ed + self.xi.d;
            let vq = we_m * (s.ld * im.d + s.phi_m) + s.lq * BW * eq + self.xi.q;
            let vmax = s.v_dc / libm::sqrt(3.0);
            let k = libm::fmin(1.0, vmax / libm::hypot(vd, vq));
            let v = Dq {
                d: vd * k,
                q: vq * k,
            };
            if k >= 1.0 {
                self.xi.d += s.r * BW * self.h * ed;
                self.xi.q += s.r * BW * self.h * eq;
            }
            let sample = MotorSample {
                t,
                ia: ma,
                ib: mb,
                theta: th,
                omega_r: w_meas,
                vd: v.d,
                vq: v.q,
            };
            // Inverter: command to α-β with the half-step advance, plant in its true frame.
            let we = s.np * omega_m;
            let v_ab = inverse_park(v, SinCos::of(th + we * 0.5 * self.h));
            let hs = self.h / SUB as f64;
            for _ in 0..SUB {
                let sc0 = SinCos::of(self.theta);
                let dt_v = self.dead_time(self.i, sc0);
                let ab = AlphaBeta {
                    alpha: v_ab.alpha + dt_v.alpha,
                    beta: v_ab.beta + dt_v.beta,
                };
                let vr = |tau: f64| park(ab, SinCos::of(self.theta + we * tau));
                let add = |a: Dq, b: Dq, c: f64| Dq {
                    d: a.d + c * b.d,
                    q: a.q + c * b.q,
                };
                let k1 = self.deriv(self.i, vr(0.0), we);
                let k2 = self.deriv(add(self.i, k1, hs / 2.0), vr(hs / 2.0), we);
                let k3 = self.deriv(add(self.i, k2, hs / 2.0), vr(hs / 2.0), we);
                let k4 = self.deriv(add(self.i, k3, hs), vr(hs), we);
                self.i = Dq {
                    d: self.i.d + hs / 6.0 * (k1.d + 2.0 * k2.d + 2.0 * k3.d + k4.d),
                    q: self.i.q + hs / 6.0 * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q),
                };
                self.theta += we * hs;
            }
            self.theta = crate::math::angle::wrap_2pi(self.theta);
            self.last = Some(sample);
            sample
        }
    }

    /// What a run shows.
    #[derive(Debug, Default)]
    pub struct Summary {
        /// Largest level / threshold outside the fault window (per residual).
        pub max_ratio_free: [f64; 2],
        /// Largest level (A) outside the fault window.
        pub max_level_free: [f64; 2],
        /// Smallest threshold seen outside the fault window (A).
        pub th_free: f64,
        /// Largest level / threshold in the second half of the fault window.
        pub max_ratio_fault: [f64; 2],
        /// Largest level (A) in the second half of the fault window.
        pub max_level_fault: [f64; 2],
        /// Threshold at the end of the fault window (A).
        pub th_fault: f64,
        /// Events (target, detected_at, began).
        pub events: Vec<(FaultTarget, f64, bool)>,
        pub any_nan: bool,
    }

    /// Runs `spec` for `t_end` s with the profile `(i_mag, omega_m)(t)` and `fault` in
    /// `[t0, t1)`.
    pub fn run(
        spec: Spec,
        profile: impl Fn(f64) -> (f64, f64),
        fault: Fault,
        window: (f64, f64),
        t_end: f64,
        dropout: impl Fn(usize) -> bool,
    ) -> Summary {
        run_with_model(spec, spec.model(), profile, fault, window, t_end, dropout)
    }

    /// [`run`] with the diagnoser's model `model` instead of the plant's nominal one.
    pub fn run_with_model(
        spec: Spec,
        model: MotorModel,
        profile: impl Fn(f64) -> (f64, f64),
        fault: Fault,
        window: (f64, f64),
        t_end: f64,
        dropout: impl Fn(usize) -> bool,
    ) -> Summary {
        let mut bench = Bench::new(spec, 7);
        let mut diag =
            LowLevelDiagnoser::new(MotorId::Bench, model, LowLevelConfig::default(), H).unwrap();
        let mut sum = Summary {
            th_free: f64::INFINITY,
            ..Summary::default()
        };
        let n = (t_end / H) as usize;
        let settle = window.0 + 0.5 * (window.1 - window.0);
        for k in 0..n {
            let t = k as f64 * H;
            let (i_mag, w) = profile(t);
            let f = if (window.0..window.1).contains(&t) {
                fault
            } else {
                Fault::None
            };
            let mut s = bench.step(t, i_mag, w, f);
            if dropout(k) {
                s = MotorSample::missing(t);
            }
            let o = diag.step(&s);
            if o.r
                .iter()
                .chain(&o.level)
                .chain(&o.threshold)
                .any(|x| !x.is_finite())
            {
                sum.any_nan = true;
            }
            for c in o.changes.iter() {
                match c {
                    crate::isolation::EventChange::Began(e) => {
                        sum.events.push((e.fault, e.detected_at, true))
                    }
                    crate::isolation::EventChange::Ended(e) => {
                        sum.events.push((e.fault, e.cleared_at.unwrap_or(t), false))
                    }
                }
            }
            if !o.evaluable {
                continue;
            }
            let th = o.threshold[0];
            let in_fault = (window.0..window.1 + 0.1).contains(&t);
            for j in 0..2 {
                let ratio = o.level[j] / th;
                if !in_fault && fault != Fault::None || fault == Fault::None {
                    sum.max_ratio_free[j] = sum.max_ratio_free[j].max(ratio);
                    sum.max_level_free[j] = sum.max_level_free[j].max(o.level[j]);
                    sum.th_free = sum.th_free.min(th);
                }
                if fault != Fault::None && (settle..window.1).contains(&t) {
                    sum.max_ratio_fault[j] = sum.max_ratio_fault[j].max(ratio);
                    sum.max_level_fault[j] = sum.max_level_fault[j].max(o.level[j]);
                    sum.th_fault = th;
                }
            }
        }
        sum
    }
}

use sim::{AC6, Bench, Fault, H, LAB, run, run_with_model};

/// Speed ramps and current (torque) steps, standstill included.
fn drive_cycle(spec: sim::Spec) -> impl Fn(f64) -> (f64, f64) {
    let w_top = if spec.i_max > 100.0 { 150.0 } else { 200.0 };
    let i = spec.i_max;
    move |t: f64| {
        let w = if t < 0.12 {
            0.0
        } else if t < 0.3 {
            w_top * (t - 0.12) / 0.18
        } else {
            w_top
        };
        let m = match t {
            t if t < 0.03 => 0.0,
            t if t < 0.08 => 0.6 * i,
            t if t < 0.16 => 0.2 * i,
            t if t < 0.35 => 0.8 * i,
            t if t < 0.42 => 0.0,
            t if t < 0.5 => 0.5 * i,
            _ => -0.4 * i,
        };
        (m, w)
    }
}

#[test]
fn fault_free_runs_raise_no_flag_across_speeds_steps_and_standstill() {
    for spec in [AC6, LAB] {
        let s = run(
            spec,
            drive_cycle(spec),
            Fault::None,
            (0.0, 0.0),
            0.6,
            |_| false,
        );
        std::println!(
            "i_max {}: max level {:?} A, max level/th {:?}, min th {:.3} A",
            spec.i_max,
            s.max_level_free,
            s.max_ratio_free,
            s.th_free
        );
        assert!(!s.any_nan);
        assert!(s.events.is_empty(), "{:?}", s.events);
        assert!(
            s.max_ratio_free.iter().all(|r| *r < 1.0),
            "{:?}",
            s.max_ratio_free
        );
    }
}

fn paper_case(spec: sim::Spec, fault: Fault) -> sim::Summary {
    // Paper operating points: AC6 150 rad/s at ~140 N m; lab 200 rad/s at the 0.02 N m load.
    let (w, i) = if spec.i_max > 100.0 {
        (150.0, 300.0)
    } else {
        (200.0, 0.02 / (1.5 * 4.0 * 1.25e-3))
    };
    let ramp = move |t: f64| (if t < 0.02 { 0.0 } else { i }, w);
    run(spec, ramp, fault, (0.15, 0.35), 0.5, |_| false)
}

fn expect(spec: sim::Spec, fault: Fault, target: FaultTarget) {
    let s = paper_case(spec, fault);
    std::println!(
        "{fault:?}: fault level {:?} A (th {:.3}), ratio {:?}; free ratio {:?}; events {:?}",
        s.max_level_fault,
        s.th_fault,
        s.max_ratio_fault,
        s.max_ratio_free,
        s.events
    );
    let began: Vec<_> = s.events.iter().filter(|e| e.2).collect();
    assert_eq!(began.len(), 1, "{:?}", s.events);
    assert_eq!(began[0].0, target);
    assert!(
        (0.15..0.2).contains(&began[0].1),
        "detected at {}",
        began[0].1
    );
    assert!(
        s.max_ratio_free.iter().all(|r| *r < 1.0),
        "{:?}",
        s.max_ratio_free
    );
}

#[test]
fn table4_current_faults_raise_the_flags_of_table3() {
    let b = MotorId::Bench;
    expect(AC6, Fault::OffsetA(100.0), FaultTarget::CurrentA(b));
    expect(AC6, Fault::GainB(2.0), FaultTarget::CurrentB(b));
}

#[test]
fn table5_current_faults_raise_the_flags_of_table3() {
    let b = MotorId::Bench;
    expect(LAB, Fault::OffsetA(5.0), FaultTarget::CurrentA(b));
    expect(LAB, Fault::GainB(2.0), FaultTarget::CurrentB(b));
}

/// Table 3's position column: both residuals move by the same amount (a rotating residual
/// vector) but stay below their threshold (the 0.1 rad offset's back-EMF error `φ_m ω_e δ` is
/// of the size of the flux uncertainty the threshold must cover; on the lab motor the fault's
/// 0.1 V hides under the resistance error); the d-axis position residual `r_θ` isolates it.
#[test]
fn position_faults_move_both_residuals_alike_and_are_isolated_by_r_theta() {
    for spec in [AC6, LAB] {
        let s = paper_case(spec, Fault::Theta(0.1));
        let free = paper_case(spec, Fault::None);
        std::println!(
            "position: level {:?} A vs fault-free {:?} A, th {:.3} A, events {:?}",
            s.max_level_fault,
            free.max_level_free,
            s.th_fault,
            s.events
        );
        let [a, b] = s.max_level_fault;
        assert!((a - b).abs() < 0.15 * a.max(b), "{a} {b}");
        // On the lab motor the fault's residual vector is small beside the model error's.
        if spec.i_max > 100.0 {
            for j in 0..2 {
                assert!(s.max_level_fault[j] > 1.3 * free.max_level_free[j]);
            }
        }
        expect(
            spec,
            Fault::Theta(0.1),
            FaultTarget::Position(MotorId::Bench),
        );
    }
}

#[test]
fn dropouts_give_no_nan_and_raise_nothing() {
    for spec in [AC6, LAB] {
        // Bursts of 1..=40 missing samples every 10 ms, through steps and the speed ramp.
        let s = run(spec, drive_cycle(spec), Fault::None, (0.0, 0.0), 0.6, |k| {
            k % 200 < 1 + (k / 200) % 40
        });
        assert!(!s.any_nan);
        assert!(s.events.is_empty(), "{:?}", s.events);
    }
}

/// Events of 0.5 s at 300 A, 150 rad/s with `lose` blanking channels of the sample at `t`.
fn lost_signal_events(lose: impl Fn(f64, &mut MotorSample)) -> Vec<(FaultTarget, f64, bool)> {
    lost_signal_run(lose).0
}

/// [`lost_signal_events`] and the residual masks of the events that began.
fn lost_signal_run(
    lose: impl Fn(f64, &mut MotorSample),
) -> (Vec<(FaultTarget, f64, bool)>, Vec<u32>) {
    let mut bench = Bench::new(AC6, 11);
    let mut diag =
        LowLevelDiagnoser::new(MotorId::Bench, AC6.model(), LowLevelConfig::default(), H).unwrap();
    let mut events = Vec::new();
    let mut masks = Vec::new();
    for k in 0..(0.5 / H) as usize {
        let t = k as f64 * H;
        let i = if t < 0.02 { 0.0 } else { 300.0 };
        let mut s = bench.step(t, i, 150.0, Fault::None);
        lose(t, &mut s);
        for c in diag.step(&s).changes.iter() {
            match c {
                crate::isolation::EventChange::Began(e) => {
                    events.push((e.fault, e.detected_at, true));
                    masks.push(e.residuals);
                }
                crate::isolation::EventChange::Ended(e) => {
                    events.push((e.fault, e.cleared_at.unwrap_or(t), false))
                }
            }
        }
    }
    (events, masks)
}

#[test]
fn a_lost_sensor_signal_raises_an_event_on_that_sensor_and_heals() {
    let bench = MotorId::Bench;
    let fail = LowLevelConfig::default().debounce.fail_time;
    for (target, lose) in [
        (FaultTarget::CurrentB(bench), 1usize),
        (FaultTarget::CurrentA(bench), 0),
        (FaultTarget::Position(bench), 2),
    ] {
        let (events, masks) = lost_signal_run(|t, s| {
            if (0.2..0.25).contains(&t) {
                match lose {
                    0 => s.ia = f64::NAN,
                    1 => s.ib = f64::NAN,
                    _ => s.theta = f64::NAN,
                }
            }
        });
        assert_eq!(events.len(), 2, "{target}: {events:?}");
        let (f, at, began) = events[0];
        assert!(began && f == target, "{target}: {events:?}");
        // No residual is over threshold (none is evaluable) when a signal is lost.
        assert_eq!(masks, [0], "{target}");
        let expected = 0.2 + LOST_SIGNAL_TIME + fail;
        assert!(
            (at - expected).abs() < 3.0 * H,
            "{target}: {at} vs {expected}"
        );
        let (f, cleared, began) = events[1];
        assert!(
            !began && f == target && cleared > 0.25,
            "{target}: {events:?}"
        );
    }
}

#[test]
fn a_sensor_that_never_delivered_raises_nothing() {
    let events = lost_signal_events(|_, s| s.ib = f64::NAN);
    assert!(events.is_empty(), "{events:?}");
}

/// Regression (foreign-plant recordings, issue 12): a recording that declares no inverter got
/// the plant preset's 2 µs dead time, a 5.8 V error that these ideal inverters don't have and
/// ±50 A of r13, r14. Now an undeclared inverter is taken as ideal and its own dead time is
/// learnt: here the plant has the AC6's 5.76 V (and the lab's 0.24 V) and the model is told
/// nothing. Fault-free: no flag over the drive cycle after the learning's start-up. The
/// paper's faults, injected after the start-up, are isolated as with a declared inverter.
#[test]
fn an_undeclared_dead_time_is_learnt_and_raises_nothing_nor_masks_a_fault() {
    for spec in [AC6, LAB] {
        let undeclared = MotorModel {
            dead_time_voltage: 0.0,
            dead_time_declared: false,
            ..spec.model()
        };
        let s = run_with_model(
            spec,
            undeclared,
            drive_cycle(spec),
            Fault::None,
            (0.0, 0.0),
            0.6,
            |_| false,
        );
        std::println!(
            "undeclared, i_max {}: max level {:?} A, ratio {:?}",
            spec.i_max,
            s.max_level_free,
            s.max_ratio_free
        );
        assert!(!s.any_nan);
        assert!(s.events.is_empty(), "{:?}", s.events);
        assert!(s.max_ratio_free.iter().all(|r| *r < 1.0));
    }
    let b = MotorId::Bench;
    for (spec, fault, target) in [
        (AC6, Fault::OffsetA(100.0), FaultTarget::CurrentA(b)),
        (AC6, Fault::GainB(2.0), FaultTarget::CurrentB(b)),
        (AC6, Fault::Theta(0.1), FaultTarget::Position(b)),
        (LAB, Fault::OffsetA(5.0), FaultTarget::CurrentA(b)),
        (LAB, Fault::GainB(2.0), FaultTarget::CurrentB(b)),
    ] {
        let (w, i) = if spec.i_max > 100.0 {
            (150.0, 300.0)
        } else {
            (200.0, 0.02 / (1.5 * 4.0 * 1.25e-3))
        };
        let undeclared = MotorModel {
            dead_time_voltage: 0.0,
            dead_time_declared: false,
            ..spec.model()
        };
        let ramp = move |t: f64| (if t < 0.02 { 0.0 } else { i }, w);
        let s = run_with_model(spec, undeclared, ramp, fault, (0.6, 0.8), 1.0, |_| false);
        std::println!(
            "undeclared {fault:?}: ratio {:?} free {:?} {:?}",
            s.max_ratio_fault,
            s.max_ratio_free,
            s.events
        );
        let began: Vec<_> = s.events.iter().filter(|e| e.2).collect();
        assert_eq!(began.len(), 1, "{fault:?}: {:?}", s.events);
        assert_eq!(began[0].0, target);
        assert!(
            (0.6..0.65).contains(&began[0].1),
            "{fault:?} at {}",
            began[0].1
        );
    }
}

/// A declared ideal inverter (the dead-time prior 0 V) on an ideal plant: nothing over the
/// drive cycle. (The regression on the gym-electric-motor recording where the fit's first block
/// once raised a position event is `crates/session/tests/foreign.rs`.)
#[test]
fn a_declared_ideal_inverter_raises_nothing_over_the_drive_cycle() {
    let spec = sim::Spec { dead_v: 0.0, ..LAB };
    let s = run(
        spec,
        drive_cycle(spec),
        Fault::None,
        (0.0, 0.0),
        0.6,
        |_| false,
    );
    std::println!(
        "ideal lab inverter: max level {:?} A, ratio {:?}",
        s.max_level_free,
        s.max_ratio_free
    );
    assert!(s.events.is_empty(), "{:?}", s.events);
    assert!(
        s.max_ratio_free.iter().all(|r| *r < 0.7),
        "{:?}",
        s.max_ratio_free
    );
}
