//! Plausibility of a drive's sensor channels (low level, [`crate::plausibility`]). Limits from
//! the motor preset ([`MotorModel`]: `i_max`, `v_dc`, `ld`, `lq`, `phi_m`, `np`); `dt` is the
//! motor sample period (s):
//!
//! | channel | slot | range | rate limit + floor | flatline witness (moved by) |
//! | --- | --- | --- | --- | --- |
//! | `ia`, `ib` | current_a, current_b | ±2.5 `i_max` (a current sensor's span is 1.5-2 times the rating) | 3 `v_dc` / min(`ld`, `lq`) + 0.05 `i_max` | the other phase's current (0.1 `i_max`) and the angle turned (1 rad) |
//! | `theta` | position | −2π..4π (an angle is read modulo 2π: only values no encoder gives) | none | the electrical angle turned, ∫ `np` ω_r dt (1 rad) |
//! | `omega_r` | position | ±4 `v_dc` / (`np` `phi_m`): four times the speed whose back-EMF is the bus voltage | none | none (a speed estimate may be held between its updates) |
//!
//! The current step: a phase current changes at most at `(v − e) / L`, and neither the applied
//! voltage nor the back-EMF a controlled drive sustains exceeds `v_dc` by much; three times
//! `v_dc` over the smaller inductance leaves room for both, and 5 % of the rating for noise and
//! the sensor's quantisation. A flatline needs [`FLAT_TIME`] of exact repetition: a phase
//! current that repeats while the other phase's swings by a tenth of the rating *and* the rotor
//! turned by a radian (at standstill a step of the current vector may leave one phase where it
//! was), an angle that repeats while the rotor turned by a radian.

use super::flatline::Flatline;
use super::{ChannelLimits, FLATLINE, LastChange, RANGE, RATE, RateHold};
use crate::motor::MotorModel;
use crate::sample::MotorSample;

/// How long a motor channel must repeat exactly before it can be flat, s (40 samples at
/// 20 kHz).
pub const FLAT_TIME: f64 = 0.002;

/// How long a rate violation keeps a motor channel implausible, s (50 samples at 20 kHz).
pub const RATE_HOLD: f64 = 0.0025;

/// Channels judged: `ia`, `ib`, `theta`, `omega_r`.
pub const CHANNELS: usize = 4;

/// The limits of a drive's channels (`ia`, `ib`, `theta`, `omega_r`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorLimits {
    /// Range and step limits per channel.
    pub channels: [ChannelLimits; CHANNELS],
    /// How far a phase current's witness (the other phase) must move, A.
    pub current_move: f64,
    /// How far the angle's witness (the angle turned) must move, rad.
    pub angle_move: f64,
    /// Pole pairs.
    pub np: f64,
    /// Sample period, s.
    pub dt: f64,
}

impl MotorLimits {
    /// The limits of the module table for the model `m` at sample period `dt` (s).
    pub fn of(m: &MotorModel, dt: f64) -> Self {
        let dt = if dt.is_finite() && dt > 0.0 { dt } else { 5e-5 };
        let l_min = if m.ld < m.lq { m.ld } else { m.lq };
        let rate = 3.0 * m.v_dc / l_min;
        let current = ChannelLimits {
            min: -2.5 * m.i_max,
            max: 2.5 * m.i_max,
            max_rate: if rate.is_finite() {
                rate
            } else {
                f64::INFINITY
            },
            floor: 0.05 * m.i_max,
        };
        let tau = core::f64::consts::TAU;
        let omega_max = 4.0 * m.v_dc / (m.np * m.phi_m);
        let omega_max = if omega_max.is_finite() && omega_max > 0.0 {
            omega_max
        } else {
            f64::INFINITY
        };
        MotorLimits {
            channels: [
                current,
                current,
                ChannelLimits {
                    min: -tau,
                    max: 2.0 * tau,
                    max_rate: f64::INFINITY,
                    floor: 0.0,
                },
                ChannelLimits {
                    min: -omega_max,
                    max: omega_max,
                    max_rate: f64::INFINITY,
                    floor: 0.0,
                },
            ],
            current_move: 0.1 * m.i_max,
            angle_move: 1.0,
            np: m.np,
            dt,
        }
    }
}

/// What the checks found in one motor sample.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MotorVerdict {
    /// Implausible slots (bit k = slot k: current_a, current_b, position).
    pub implausible: u8,
    /// The checks each slot failed.
    pub checks: [u8; 3],
    /// The slots whose channels are to be read as missing (out of range or flat: a wrong
    /// value; a jump is not masked, since a masked channel restarts the model and leaves the
    /// residuals unevaluable for `lowlevel.gate.recovery_time`).
    pub masked: u8,
}

impl MotorVerdict {
    /// `s` with the masked slots' channels missing (`NaN`; the position slot masks the angle
    /// and the speed).
    pub fn apply(&self, s: &MotorSample) -> MotorSample {
        let mut out = *s;
        if self.masked & 1 != 0 {
            out.ia = f64::NAN;
        }
        if self.masked & 2 != 0 {
            out.ib = f64::NAN;
        }
        if self.masked & 4 != 0 {
            out.theta = f64::NAN;
            out.omega_r = f64::NAN;
        }
        out
    }
}

/// The plausibility checks of one drive's channels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorPlausibility {
    limits: MotorLimits,
    last: [LastChange; 2],
    rate: [RateHold; 2],
    /// Flatlines of `ia` and `ib` (witnesses: the other phase, the angle turned) and of
    /// `theta` (the angle turned).
    flat: [Flatline; 3],
    /// Electrical angle turned while some channel repeats, rad (the angle's witness; only
    /// differences over a repetition are read).
    turned: f64,
}

impl MotorPlausibility {
    /// Checks with the limits `limits`.
    pub fn new(limits: MotorLimits) -> Self {
        MotorPlausibility {
            limits,
            last: [LastChange::new(); 2],
            rate: [RateHold::new(); 2],
            flat: [Flatline::new(); 3],
            turned: 0.0,
        }
    }

    /// The limits in force.
    pub fn limits(&self) -> &MotorLimits {
        &self.limits
    }

    /// Judges one sample (its time finite). `settled` gives the slots (bit k = slot k) whose
    /// sensor the low level holds healthy (debounce passed, plausible in the last step); it is
    /// asked only when a check fails. A phase current's range and rate are blamed on its
    /// sensor only while the other phase and the position are settled and plausible now: when
    /// another sensor of the drive fails, the controller misled by it can drive the real
    /// currents far beyond the rating and faster than their rate limit, and the healthy phase
    /// measures them truly.
    #[inline]
    pub fn check(&mut self, s: &MotorSample, settled: impl FnOnce() -> u8) -> MotorVerdict {
        let l = &self.limits;
        let t = s.t;
        let [ca, cb, cth, com] = &l.channels;
        let ja = ca.judge(s.ia, t, &mut self.last[0]);
        let jb = cb.judge(s.ib, t, &mut self.last[1]);
        let out_of = |c: &ChannelLimits, x: f64| x < c.min || x > c.max;
        let mut p = if out_of(cth, s.theta) | out_of(com, s.omega_r) {
            RANGE
        } else {
            0
        };
        let rate_a = self.rate[0].update(ja & RATE != 0, t, RATE_HOLD);
        let rate_b = self.rate[1].update(jb & RATE != 0, t, RATE_HOLD);
        let mut a = (ja & RANGE) | if rate_a { RATE } else { 0 };
        let mut b = (jb & RANGE) | if rate_b { RATE } else { 0 };
        // A phase current must move when current flows (the other phase moved) and the rotor
        // turned: at standstill a current step may leave one phase where it was.
        let (turned, cm, am) = (self.turned, l.current_move, l.angle_move);
        let f = &mut self.flat;
        if f[0].update(t, s.ia, FLAT_TIME, [cm, am], || [s.ib, turned]) {
            a |= FLATLINE;
        }
        if f[1].update(t, s.ib, FLAT_TIME, [cm, am], || [s.ia, turned]) {
            b |= FLATLINE;
        }
        if f[2].update(t, s.theta, FLAT_TIME, [am, 0.0], || [turned, 0.0]) {
            p |= FLATLINE;
        }
        if (f[0].repeating() || f[1].repeating() || f[2].repeating()) && s.omega_r.is_finite() {
            self.turned += libm::fabs(l.np * s.omega_r) * l.dt;
        }
        if a | b | p == 0 {
            return MotorVerdict::default();
        }
        let settled = settled();
        let position_ok = p == 0 && settled & 4 != 0;
        if !(position_ok && b == 0 && settled & 2 != 0) {
            a &= !(RANGE | RATE);
        }
        if !(position_ok && a == 0 && settled & 1 != 0) {
            b &= !(RANGE | RATE);
        }
        let bit = |x: u8, k: u8| if x != 0 { 1 << k } else { 0 };
        let wrong = |x: u8| x & !RATE;
        MotorVerdict {
            implausible: bit(a, 0) | bit(b, 1) | bit(p, 2),
            checks: [a, b, p],
            masked: bit(wrong(a), 0) | bit(wrong(b), 1) | bit(wrong(p), 2),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table4() -> MotorModel {
        crate::motor::params::table4(0.0)
    }

    const DT: f64 = 5e-5;

    /// A drive at 100 A peak and an electrical speed of 300 rad/s, with a little dither.
    fn sample(k: usize) -> MotorSample {
        let t = k as f64 * DT;
        let m = table4();
        let th = libm::fmod(300.0 * t, core::f64::consts::TAU);
        let dither = 0.01 * ((k * 7 % 11) as f64 - 5.0);
        MotorSample {
            t,
            ia: 100.0 * libm::cos(th) + dither,
            ib: 100.0 * libm::cos(th - 2.0944) - dither,
            theta: th,
            omega_r: 300.0 / m.np,
            vd: -10.0,
            vq: 50.0,
        }
    }

    fn checks() -> MotorPlausibility {
        MotorPlausibility::new(MotorLimits::of(&table4(), DT))
    }

    #[test]
    fn a_healthy_drive_is_plausible_throughout() {
        let mut p = checks();
        for k in 0..40_000 {
            let v = p.check(&sample(k), || 0b111);
            assert_eq!(v.implausible, 0, "sample {k}: {:?}", v.checks);
        }
    }

    #[test]
    fn a_stuck_phase_current_or_angle_is_flat_in_its_own_slot() {
        for (slot, name) in [(0usize, "ia"), (2, "theta")] {
            let mut p = checks();
            let mut first = None;
            let mut frozen = sample(10_000);
            for k in 0..20_000 {
                let mut s = sample(k);
                if k >= 10_000 {
                    match slot {
                        0 => s.ia = frozen.ia,
                        _ => s.theta = frozen.theta,
                    }
                } else {
                    frozen = s;
                }
                let v = p.check(&s, || 0b111);
                if v.implausible != 0 {
                    assert_eq!(v.implausible, 1 << slot, "{name}: only its slot");
                    assert_eq!(v.checks[slot], FLATLINE);
                    first.get_or_insert(k);
                }
            }
            let at = first.map_or(f64::NAN, |k| (k - 10_000) as f64 * DT);
            assert!(
                (FLAT_TIME..FLAT_TIME + 0.004).contains(&at),
                "{name} flat after {at} s"
            );
        }
    }

    #[test]
    fn a_current_spike_is_implausible_for_the_rate_hold_only_and_a_standstill_never_flat() {
        let mut p = checks();
        let mut flagged = 0;
        for k in 0..2000 {
            let mut s = sample(k);
            if k == 1000 {
                s.ib += 3.0 * table4().i_max;
            }
            let v = p.check(&s, || 0b111);
            if v.implausible & 2 != 0 {
                flagged += 1;
                assert_ne!(v.checks[1] & RATE, 0);
            }
        }
        assert!((50..=52).contains(&flagged), "{flagged}");
        // Standstill with a constant current: every channel repeats, nothing turns.
        let mut p = checks();
        for k in 0..20_000 {
            let s = MotorSample {
                t: k as f64 * DT,
                ia: 40.0,
                ib: -20.0,
                theta: 1.0,
                omega_r: 0.0,
                vd: 1.0,
                vq: 0.5,
            };
            assert_eq!(p.check(&s, || 0b111).implausible, 0);
        }
    }

    #[test]
    fn a_wild_current_is_not_blamed_on_its_sensor_while_the_other_phase_is_suspect() {
        let mut p = checks();
        let mut s = sample(0);
        s.ia = 3.0 * table4().i_max;
        // Phase b's sensor is not settled (its debounce counts): a's over-current is real.
        assert_eq!(p.check(&s, || 0b101).implausible, 0);
        let v = p.check(&s, || 0b111);
        assert_eq!((v.implausible, v.checks[0], v.masked), (1, RANGE, 1));
        assert!(v.apply(&s).ia.is_nan() && v.apply(&s).ib.is_finite());
    }
}
