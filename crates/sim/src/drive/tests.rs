//! Closed-loop tests of the drive and the bench against hand calculations (module `drive`).

use super::*;
use crate::preset::{PresetKind, load};
use core::f64::consts::{PI, TAU};
use wheeldiag_core::math::park::{SinCos, ab_to_dq};

const DT: f64 = 50e-6; // 20 kHz

fn params(name: &str) -> MotorParams {
    load(PresetKind::Motor, name).unwrap()
}

/// Ideal sensors: the true phase currents, angle and speed.
fn ideal(d: &Drive, omega: f64) -> DriveMeasurement {
    let (ia, ib) = d.phase_currents();
    DriveMeasurement {
        ia,
        ib,
        theta: d.theta_e(),
        omega_r: omega,
    }
}

fn plant_torque(d: &Drive, id: f64, iq: f64) -> f64 {
    let p = d.plant_params();
    1.5 * p.np * iq * (p.phi_m + (p.ld - p.lq) * id)
}

/// Time (s) at which `x` first reaches `level`, linearly interpolated between samples taken
/// at the ends of the steps.
fn crossing(x: &[f64], level: f64) -> f64 {
    let mut prev = 0.0;
    for (k, &v) in x.iter().enumerate() {
        if v >= level {
            let frac = (level - prev) / (v - prev);
            return (k as f64 + frac) * DT;
        }
        prev = v;
    }
    f64::INFINITY
}

#[test]
fn current_step_rises_with_the_designed_bandwidth() {
    for (name, omega, t_ref) in [
        // Steps small enough that K_p e stays inside the voltage circle (a 250 N·m step
        // would be slew-limited by v_dc/√3 over L_q, a physical limit, not the loop's).
        ("ac6-100kw-ipmsm", 0.0, 30.0),
        ("ac6-100kw-ipmsm", 100.0, 30.0),
        ("lab-pmsm", 0.0, 0.05),
        ("lab-pmsm", 300.0, 0.05),
    ] {
        let mut p = params(name);
        p.dead_time = 0.0; // the step response of the loops alone
        let wbw = p.current_loop_bandwidth;
        let mut d = Drive::new(&p, DT).unwrap();
        d.set_theta(0.7);
        // Settle the zero-torque operating point first (back-EMF at speed).
        for _ in 0..200 {
            let m = ideal(&d, omega);
            d.step(&m, omega);
        }
        d.set_torque_reference(t_ref, omega);
        let r = d.current_reference();
        let (mut id, mut iq) = (vec![], vec![]);
        for _ in 0..400 {
            let m = ideal(&d, omega);
            let o = d.step(&m, omega);
            id.push(o.id);
            iq.push(o.iq);
        }
        // First order: 63.2 % at 1/ω_bw (0.4 ms = 8 steps); within 20 %.
        let t63 = crossing(&iq, (1.0 - (-1.0f64).exp()) * r.q);
        assert!(
            (t63 * wbw - 1.0).abs() < 0.2,
            "{name} ω={omega}: t63·ω_bw = {}",
            t63 * wbw
        );
        let over = iq.iter().fold(0.0f64, |a, &b| a.max(b)) / r.q - 1.0;
        assert!(over < 0.01, "{name} ω={omega}: overshoot {over}");
        if r.d != 0.0 {
            let t63d = crossing(&id.iter().map(|x| -x).collect::<Vec<_>>(), -0.632 * r.d);
            assert!(
                (t63d * wbw - 1.0).abs() < 0.2,
                "{name}: d t63·ω_bw = {}",
                t63d * wbw
            );
        }
        let last = iq.last().copied().unwrap();
        assert!(
            (last - r.q).abs() < 1e-3 * r.q.abs(),
            "{name}: {last} vs {}",
            r.q
        );
    }
}

#[test]
fn delivered_torque_follows_the_torque_equation_and_the_reference() {
    for factors in [false, true] {
        let mut p = params("ac6-100kw-ipmsm");
        p.dead_time = 0.0;
        if !factors {
            p.r_plant_factor = 1.0;
            p.phi_m_plant_factor = 1.0;
        }
        let omega = 60.0;
        let mut d = Drive::new(&p, DT).unwrap();
        d.set_torque_reference(180.0, omega);
        let mut o = DriveOutput::default();
        for _ in 0..1000 {
            let m = ideal(&d, omega);
            o = d.step(&m, omega);
        }
        // T_e = 1.5 n_p (φ_m i_q + (L_d − L_q) i_d i_q) with the plant's parameters.
        let pp = d.plant_params();
        let hand = 1.5 * 4.0 * o.iq * (pp.phi_m + (pp.ld - pp.lq) * o.id);
        assert!((o.te - hand).abs() < 1e-6 * hand, "{} vs {hand}", o.te);
        assert!((o.id - o.id_ref).abs() < 1e-6 && (o.iq - o.iq_ref).abs() < 1e-6);
        assert!((o.shaft_torque - (o.te - p.f * omega)).abs() < 1e-12);
        if factors {
            // Currents are right, torque is short by the hotter magnet's flux (3 %).
            let want = plant_torque(&d, o.id_ref, o.iq_ref);
            assert!((o.te - want).abs() < 1e-6 * want);
            assert!(o.te < 180.0 * 0.985 && o.te > 180.0 * 0.96, "{}", o.te);
        } else {
            assert!((o.te - 180.0).abs() < 1e-6 * 180.0, "{}", o.te);
        }
    }
}

/// Amplitude of the component of `x` at `cycles` cycles per record (DFT bin).
fn dft_amplitude(x: &[f64], cycles: f64) -> f64 {
    let n = x.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let a = TAU * cycles * k as f64 / n;
        re += v * a.cos();
        im -= v * a.sin();
    }
    2.0 * re.hypot(im) / n
}

#[test]
fn phase_a_offset_makes_the_predicted_torque_ripple_at_the_electrical_frequency() {
    // Theory: an offset Δ on the measured i_a is the α-β error (Δ, Δ/√3), of magnitude 2Δ/√3,
    // seen in the rotor frame as a vector turning at −ω_e. The loops (ω_bw = 2500 rad/s ≫
    // ω_e = 78.5 rad/s: |T(jω_e)| = 0.9995) drive the measured d-q currents to the reference,
    // so the true currents carry the opposite error and the torque ripples at f_e with
    // amplitude 1.5 n_p |(ΔL i_q, φ_m + ΔL i_d)| · 2Δ/√3 (first order; the ΔL δi_d δi_q term
    // lies at 0 and 2 f_e).
    let mut p = params("ac6-100kw-ipmsm");
    p.dead_time = 0.0;
    let f_e = 12.5; // Hz: a period of exactly 1600 steps
    let omega = TAU * f_e / 4.0;
    let delta = 100.0; // A, the paper's fault
    let mut d = Drive::new(&p, DT).unwrap();
    d.set_torque_reference(150.0, omega);
    let r = d.current_reference();
    let mut te = vec![];
    for k in 0..(400 + 3200) {
        let mut m = ideal(&d, omega);
        m.ia += delta;
        let o = d.step(&m, omega);
        if k >= 400 {
            te.push(o.te);
        }
    }
    let pp = *d.plant_params();
    let dl = pp.ld - pp.lq;
    let grad = (dl * r.q).hypot(pp.phi_m + dl * r.d);
    let want = 1.5 * pp.np * grad * 2.0 * delta / 3f64.sqrt();
    let got = dft_amplitude(&te, 2.0);
    assert!(
        (got / want - 1.0).abs() < 0.1,
        "ripple {got} N·m, theory {want} N·m"
    );
    // The mean torque stays near the fault-free value (second-order effect only).
    let mean = te.iter().sum::<f64>() / te.len() as f64;
    assert!(
        (mean - plant_torque(&d, r.d, r.q)).abs() < 0.05 * mean,
        "{mean}"
    );
}

#[test]
fn high_speed_stays_within_voltage_and_torque_limits() {
    let p = params("ac6-100kw-ipmsm");
    let v_lim = p.voltage_limit();
    for omega in [300.0, 450.0, 600.0, 800.0] {
        let mut b = Bench::new(&p, DT, BenchControl::Torque).unwrap();
        let t_max = b.drive().max_torque(omega);
        let mut te = vec![];
        for k in 0..600 {
            let d = b.drive();
            let m = ideal(d, omega);
            let o = b.step(&m, 250.0, omega);
            let od = o.drive;
            for x in [od.vd, od.vq, od.te, od.id, od.iq, od.id_ref, od.iq_ref] {
                assert!(x.is_finite(), "ω={omega}");
            }
            assert!(od.vd.hypot(od.vq) <= v_lim * (1.0 + 1e-12), "ω={omega}");
            if k >= 400 {
                te.push(od.te);
            }
        }
        let mean = te.iter().sum::<f64>() / te.len() as f64;
        assert!(mean <= t_max * 1.005, "ω={omega}: {mean} > {t_max}");
        if omega <= 628.3 {
            // Within the rated speed the limit is delivered, less the hotter magnet's 3 % and
            // the dead time's share of the voltage.
            assert!(mean >= 0.9 * t_max, "ω={omega}: {mean} vs {t_max}");
        }
        let i = b.drive().currents();
        assert!(i.d.hypot(i.q) <= p.i_max * 1.05, "ω={omega}: {i:?}");
    }
    let b = Bench::new(&p, DT, BenchControl::Torque).unwrap();
    assert!(b.drive().max_torque(450.0) < 250.0);
}

#[test]
fn bench_speed_control_reaches_the_reference() {
    let p = params("lab-pmsm");
    let mut b = Bench::new(&p, DT, BenchControl::Speed).unwrap();
    let mut peak = 0.0f64;
    let mut w = 0.0;
    for _ in 0..4000 {
        let m = ideal(b.drive(), b.omega_mech());
        w = b.step(&m, 100.0, 0.002).omega_mech;
        peak = peak.max(w);
    }
    assert!((w - 100.0).abs() < 0.5, "{w}");
    assert!(peak < 105.0, "overshoot to {peak}");
}

#[test]
fn bench_torque_control_holds_the_torque_at_the_dyno_speed() {
    let p = params("ac6-100kw-ipmsm");
    let mut b = Bench::new(&p, DT, BenchControl::Torque).unwrap();
    let mut te = vec![];
    for k in 0..1000 {
        // The dyno speed follows a slow ramp given each step.
        let w = 100.0 + 20.0 * k as f64 * DT;
        let m = ideal(b.drive(), w);
        let o = b.step(&m, 120.0, w);
        assert_eq!(o.omega_mech, w);
        if k >= 600 {
            te.push(o.drive.te);
        }
    }
    let r = b.drive().current_reference();
    let want = plant_torque(b.drive(), r.d, r.q);
    let mean = te.iter().sum::<f64>() / te.len() as f64;
    assert!((mean - want).abs() < 0.01 * want, "{mean} vs {want}");
    assert!((want - 120.0).abs() < 0.04 * 120.0);
}

#[test]
fn non_finite_measurements_do_not_reach_the_plant() {
    let mut p = params("ac6-100kw-ipmsm");
    p.dead_time = 0.0; // no dead-time ripple: recovery is checked to 0.01 A
    let omega = 80.0;
    let mut d = Drive::new(&p, DT).unwrap();
    d.set_torque_reference(100.0, omega);
    for k in 0..1000 {
        let mut m = ideal(&d, omega);
        if (300..340).contains(&k) {
            m.ia = f64::NAN;
        }
        if (400..410).contains(&k) {
            m = DriveMeasurement {
                ia: f64::NAN,
                ib: f64::INFINITY,
                theta: f64::NAN,
                omega_r: f64::NAN,
            };
        }
        let o = d.step(&m, omega);
        for x in [o.vd, o.vq, o.te, o.shaft_torque, o.id, o.iq] {
            assert!(x.is_finite(), "step {k}");
        }
    }
    d.set_torque_reference(f64::NAN, omega);
    assert_eq!(d.torque_reference(), 100.0);
    let i = d.currents();
    let r = d.current_reference();
    assert!(
        (i.d - r.d).abs() < 0.01 && (i.q - r.q).abs() < 0.01,
        "{i:?} vs {r:?}"
    );
}

#[test]
fn dead_time_distorts_a_little_and_the_torque_still_tracks() {
    let omega = 30.0; // f_e = 19.1 Hz, sixth harmonic 115 Hz
    let mut spread = [0.0; 2];
    for (n, dead) in [0.0, 2e-6].into_iter().enumerate() {
        let mut p = params("ac6-100kw-ipmsm");
        p.dead_time = dead;
        let mut d = Drive::new(&p, DT).unwrap();
        d.set_torque_reference(100.0, omega);
        let mut te = vec![];
        for k in 0..3000 {
            let m = ideal(&d, omega);
            let o = d.step(&m, omega);
            assert!(o.te.is_finite() && o.vd.is_finite() && o.vq.is_finite());
            if k >= 1000 {
                te.push(o.te);
            }
        }
        let r = d.current_reference();
        let want = plant_torque(&d, r.d, r.q);
        let mean = te.iter().sum::<f64>() / te.len() as f64;
        assert!(
            (mean - want).abs() < 0.01 * want,
            "t_d={dead}: {mean} vs {want}"
        );
        let (lo, hi) = te
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        spread[n] = hi - lo;
    }
    // The dead time's 7.7 V error vector leaves a small ripple, the ideal inverter none.
    assert!(spread[0] < 1e-6, "{spread:?}");
    assert!(spread[1] > 0.01 && spread[1] < 0.05 * 100.0, "{spread:?}");
}

#[test]
fn phase_currents_and_angle_follow_the_park_convention() {
    let p = params("lab-pmsm");
    let mut d = Drive::new(&p, DT).unwrap();
    d.set_theta(-0.5);
    assert!((d.theta_e() - (TAU - 0.5)).abs() < 1e-12);
    let omega = 200.0;
    d.set_torque_reference(0.04, omega);
    for _ in 0..100 {
        let m = ideal(&d, omega);
        d.step(&m, omega);
    }
    let (ia, ib) = d.phase_currents();
    let i = ab_to_dq(ia, ib, SinCos::of(d.theta_e()));
    let t = d.currents();
    assert!((i.d - t.d).abs() < 1e-9 && (i.q - t.q).abs() < 1e-9);
    // The angle advanced by n_p ω t (mod 2π).
    let want = (TAU - 0.5 + 4.0 * omega * 100.0 * DT).rem_euclid(TAU);
    assert!((d.theta_e() - want).abs() < 1e-9);
    assert!((0.0..TAU).contains(&d.theta_e()) && PI > 0.0);
}

#[test]
fn construction_rejects_bad_steps() {
    let p = params("lab-pmsm");
    assert!(matches!(Drive::new(&p, 0.0), Err(DriveError::Step(_))));
    assert!(matches!(Drive::new(&p, f64::NAN), Err(DriveError::Step(_))));
    assert!(matches!(
        Drive::new(&p, 1e-3),
        Err(DriveError::Bandwidth(_))
    ));
    let mut bad = p.clone();
    bad.i_max = -1.0;
    assert!(matches!(Drive::new(&bad, DT), Err(DriveError::Param(e)) if e.field == "i_max"));
}
