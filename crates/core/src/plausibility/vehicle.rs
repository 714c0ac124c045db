//! Plausibility of the vehicle channels (high level, [`crate::plausibility`]). Limits, from the
//! vehicle model preset ([`VehicleModelParams`]: `g`, `r_eff`, the wheelbase, the mass and yaw
//! inertia) and stated physics:
//!
//! | channel | range | rate limit + floor | flatline witness (moved by) |
//! | --- | --- | --- | --- |
//! | `ax`, `ay` | ±2 g: no road tyre gives 1.5 g | 1000 m/s³ + 0.3 g | `ax`: wheel speed − `ax`·t (0.2 m/s); `ay`: v² δ / L (0.5 m/s²) |
//! | `yaw_rate` | ±π rad/s | `YAW_ACC` + 0.05 rad/s | v δ / L (0.05 rad/s) |
//! | `vx`, `vx_gps` | ±[`SPEED_MAX`] | 60 m/s² + 0.5 m/s | `vx`: the wheels' mean speed (0.5 m/s); GPS: none (held between fixes) |
//! | `steer` | ±0.8 rad (road-wheel lock is about 0.6) | 1.5 rad/s + 0.02 rad | none: a steering wheel may stay put |
//! | `omega_W` | ±[`SPEED_MAX`] / `r_eff` | 2000 rad/s² + 2 rad/s | the other wheels' mean (2 rad/s), only while \|ω\| > 1 rad/s |
//!
//! A rate is judged between a channel's changes ([`super::ChannelLimits::judge`]), so a signal
//! held between updates is judged over the time since its last one. The speeds' 60 m/s²: the
//! tyres' 1.5 g plus the `v ψ̇` a spinning car's body-frame speed changes by (30 m/s at
//! 1.5 rad/s).
//! `YAW_ACC` is twice the yaw acceleration of a full friction couple, `2 μ m g l / I_z` at
//! μ = 1.2 with `l` the longer axle distance. The wheel step allows a wheel's spin-up or lock
//! on ice (2000 rad/s² is 2400 N·m on a 1.2 kg·m² wheel) and the speed sensors' pulse jitter;
//! v in the witnesses is the wheels' mean speed times `r_eff`. Every flatline needs
//! [`FLAT_TIME`] of exact repetition. A wheel reading exactly zero or about it is not judged
//! flat: a locked or stopped wheel reads that way. The torque commands are the controller's
//! own outputs, not judged.

use super::flatline::Flatline;
use super::{ChannelLimits, FLATLINE, LastChange, RANGE, RATE, RateHold};
use crate::sample::VehicleSample;
use crate::vehicle::VehicleModelParams;

/// The sensor channels judged (bits 0..10 of [`crate::residual::inputs::channel`]).
pub const SENSORS: usize = 10;

/// How long a vehicle channel must repeat exactly before it can be flat, s.
pub const FLAT_TIME: f64 = 0.2;

/// How long a rate violation keeps a vehicle channel implausible, s.
pub const RATE_HOLD: f64 = 0.05;

/// Largest plausible speed of a car, either way (a car spun round at speed slides backwards),
/// m/s: 324 km/h.
pub const SPEED_MAX: f64 = 90.0;

/// Smallest wheel speed a flatline is judged at, rad/s.
const FLAT_MIN_OMEGA: f64 = 1.0;

/// The limits of the vehicle channels, in channel bit order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleLimits {
    /// Range and step limits per sensor channel.
    pub channels: [ChannelLimits; SENSORS],
    /// How far each channel's flatline witness must move, in its unit (`inf`: no check).
    pub flat_move: [f64; SENSORS],
    /// Wheelbase, m.
    pub wheelbase: f64,
    /// Effective rolling radius, m.
    pub r_eff: f64,
}

impl VehicleLimits {
    /// The limits of the module table for the model `m`.
    pub fn of(m: &VehicleModelParams) -> Self {
        let g = if m.g.is_finite() && m.g > 0.0 {
            m.g
        } else {
            9.81
        };
        let r = if m.r_eff.is_finite() && m.r_eff > 0.0 {
            m.r_eff
        } else {
            0.3
        };
        let l_arm = if m.lf > m.lr { m.lf } else { m.lr };
        let yaw_acc = {
            let a = 2.0 * 2.0 * 1.2 * m.mass * g * l_arm / m.i_z;
            if a.is_finite() && a > 0.0 { a } else { 30.0 }
        };
        let accel = ChannelLimits {
            min: -2.0 * g,
            max: 2.0 * g,
            max_rate: 1000.0,
            floor: 0.3 * g,
        };
        let speed = ChannelLimits {
            min: -SPEED_MAX,
            max: SPEED_MAX,
            max_rate: 60.0,
            floor: 0.5,
        };
        let wheel = ChannelLimits {
            min: -SPEED_MAX / r,
            max: SPEED_MAX / r,
            max_rate: 2000.0,
            floor: 2.0,
        };
        let wheelbase = m.lf + m.lr;
        VehicleLimits {
            channels: [
                accel,
                accel,
                ChannelLimits {
                    min: -core::f64::consts::PI,
                    max: core::f64::consts::PI,
                    max_rate: yaw_acc,
                    floor: 0.05,
                },
                speed,
                speed,
                ChannelLimits {
                    min: -0.8,
                    max: 0.8,
                    max_rate: 1.5,
                    floor: 0.02,
                },
                wheel,
                wheel,
                wheel,
                wheel,
            ],
            flat_move: [
                0.2,
                0.5,
                0.05,
                0.5,
                f64::INFINITY,
                f64::INFINITY,
                2.0,
                2.0,
                2.0,
                2.0,
            ],
            wheelbase: if wheelbase.is_finite() && wheelbase > 0.0 {
                wheelbase
            } else {
                2.7
            },
            r_eff: r,
        }
    }
}

/// What the checks found in one sample.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct VehicleVerdict {
    /// Implausible channels (bits of [`crate::residual::inputs::channel`]).
    pub implausible: u16,
    /// The checks each channel failed, in channel bit order.
    pub checks: [u8; SENSORS],
    /// The channels to read as missing: out of range or flat (a wrong value). A jump is not
    /// masked: the spike filter keeps single spikes out of the residuals, and a masked channel
    /// is unusable for `gate.recovery_time`.
    pub masked: u16,
}

impl VehicleVerdict {
    /// `s` with the masked channels missing (`NaN`).
    pub fn apply(&self, s: &VehicleSample) -> VehicleSample {
        let mut out = *s;
        let m = |k: usize| self.masked & (1 << k) != 0;
        for (k, v) in [
            &mut out.ax,
            &mut out.ay,
            &mut out.yaw_rate,
            &mut out.vx,
            &mut out.vx_gps,
            &mut out.steer,
        ]
        .into_iter()
        .enumerate()
        {
            if m(k) {
                *v = f64::NAN;
            }
        }
        for (i, w) in out.omega.iter_mut().enumerate() {
            if m(6 + i) {
                *w = f64::NAN;
            }
        }
        out
    }
}

/// The plausibility checks of the vehicle channels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehiclePlausibility {
    limits: VehicleLimits,
    last: [LastChange; SENSORS],
    rate: [RateHold; SENSORS],
    flat: [Flatline; SENSORS],
}

fn sensors(s: &VehicleSample) -> [f64; SENSORS] {
    [
        s.ax, s.ay, s.yaw_rate, s.vx, s.vx_gps, s.steer, s.omega[0], s.omega[1], s.omega[2],
        s.omega[3],
    ]
}

/// The mean of the finite wheel speeds but wheel `skip` (none: `usize::MAX`), rad/s.
fn wheel_mean(s: &VehicleSample, skip: usize) -> f64 {
    let (mut sum, mut n) = (0.0, 0.0);
    for (i, w) in s.omega.iter().enumerate() {
        if i != skip && w.is_finite() {
            sum += w;
            n += 1.0;
        }
    }
    if n > 0.0 { sum / n } else { f64::NAN }
}

/// The flatline witness of channel `k` (module table), read only while `k` repeats.
fn witness(l: &VehicleLimits, s: &VehicleSample, k: usize) -> f64 {
    let v = || wheel_mean(s, usize::MAX) * l.r_eff;
    match k {
        0 => v() - s.ax * s.t,
        1 => {
            let v = v();
            v * v * s.steer / l.wheelbase
        }
        2 => v() * s.steer / l.wheelbase,
        3 => v(),
        6..=9 => wheel_mean(s, k - 6),
        _ => f64::NAN,
    }
}

impl VehiclePlausibility {
    /// Checks with the limits `limits`.
    pub fn new(limits: VehicleLimits) -> Self {
        VehiclePlausibility {
            limits,
            last: [LastChange::new(); SENSORS],
            rate: [RateHold::new(); SENSORS],
            flat: [Flatline::new(); SENSORS],
        }
    }

    /// The limits in force.
    pub fn limits(&self) -> &VehicleLimits {
        &self.limits
    }

    /// Judges one sample (its time finite). `drives_in_doubt`: the wheels (bit i = wheel i)
    /// whose drive has a sensor in doubt at the low level. A wheel-speed sensor is not blamed
    /// for the range or rate of such a wheel's speed: a drive misled by a faulty current or
    /// position sensor can spin its wheel up or lock it faster than any healthy drive.
    pub fn check(&mut self, s: &VehicleSample, drives_in_doubt: u8) -> VehicleVerdict {
        let x = sensors(s);
        let t = s.t;
        let l = &self.limits;
        let mut checks = [0u8; SENSORS];
        let mut any = 0u8;
        let judged = checks
            .iter_mut()
            .zip(&x)
            .zip(l.channels.iter().zip(&mut self.last).zip(&mut self.rate));
        for ((c, x), ((limits, last), hold)) in judged {
            let j = limits.judge(*x, t, last);
            let rate = hold.update(j & RATE != 0, t, RATE_HOLD);
            *c = (j & RANGE) | if rate { RATE } else { 0 };
            any |= *c;
        }
        let flats = checks
            .iter_mut()
            .zip(&x)
            .zip(l.flat_move.iter().zip(&mut self.flat));
        for (k, ((c, x), (m, flat))) in flats.enumerate() {
            // No witness (GPS, steering); a wheel at about zero may be locked or stopped.
            if m.is_finite()
                && flat.update(t, *x, FLAT_TIME, [*m, 0.0], || [witness(l, s, k), 0.0])
                && (k < 6 || libm::fabs(*x) > FLAT_MIN_OMEGA)
            {
                *c |= FLATLINE;
                any |= FLATLINE;
            }
        }
        if any == 0 {
            return VehicleVerdict::default();
        }
        for (i, c) in checks[6..].iter_mut().enumerate() {
            if drives_in_doubt & (1 << i) != 0 {
                *c &= !(RANGE | RATE);
            }
        }
        let mut v = VehicleVerdict {
            checks,
            ..VehicleVerdict::default()
        };
        for (k, c) in checks.iter().enumerate() {
            if *c != 0 {
                v.implausible |= 1 << k;
            }
            if *c & !RATE != 0 {
                v.masked |= 1 << k;
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checks() -> VehiclePlausibility {
        VehiclePlausibility::new(VehicleLimits::of(&VehicleModelParams::default()))
    }

    /// An accelerating car in a gentle sine steer, with a little noise on every channel
    /// (a deterministic dither), its wheel `stuck` frozen from 1 s.
    fn sample(k: usize, stuck: Option<usize>) -> VehicleSample {
        let t = k as f64 * 1e-3;
        let dither = |c: usize| 1e-3 * (((k * 7 + c * 13) % 11) as f64 - 5.0);
        let v = 10.0 + 1.5 * t;
        let steer = 0.02 * libm::sin(2.0 * t);
        let r = VehicleModelParams::default().r_eff;
        let mut omega = [
            v / r + dither(6),
            v / r + dither(7),
            v / r + dither(8),
            v / r + dither(9),
        ];
        if let Some(w) = stuck {
            if t >= 1.0 {
                omega[w] = 11.5 / r;
            }
        }
        VehicleSample {
            t,
            ax: 1.5 + dither(0),
            ay: v * v * steer / 2.7 + dither(1),
            yaw_rate: v * steer / 2.7 + dither(2),
            vx: v + dither(3),
            vx_gps: v,
            steer: steer + dither(5),
            omega,
            torque_cmd: [100.0; 4],
        }
    }

    #[test]
    fn a_healthy_drive_is_plausible_throughout() {
        let mut p = checks();
        for k in 0..5000 {
            let v = p.check(&sample(k, None), 0);
            assert_eq!(v.implausible, 0, "sample {k}: {:?}", v.checks);
            assert_eq!(v.masked, 0);
        }
    }

    #[test]
    fn a_wheel_speed_frozen_while_the_car_accelerates_is_flat_and_masked() {
        let mut p = checks();
        let mut first = None;
        for k in 0..4000 {
            let v = p.check(&sample(k, Some(2)), 0);
            if v.implausible != 0 && first.is_none() {
                first = Some(k);
            }
            if k >= 1500 {
                assert_eq!(v.implausible, 1 << 8, "only omega_rl, sample {k}");
                assert_eq!(v.checks[8], FLATLINE);
                let m = v.apply(&sample(k, Some(2)));
                assert!(m.omega[2].is_nan() && m.omega[1].is_finite());
            }
        }
        // Frozen at 1 s; the others gain 2 rad/s within 0.4 s at 1.5 m/s² on r_eff ≈ 0.3 m.
        let at = first.map_or(f64::NAN, |k| k as f64 * 1e-3);
        assert!((1.2..1.5).contains(&at), "flagged at {at} s");
    }

    #[test]
    fn a_steady_cruise_with_exactly_repeating_channels_is_not_flat() {
        // A noise-free, quantised log of a steady cruise: every channel repeats exactly.
        let mut p = checks();
        let s = VehicleSample {
            t: 0.0,
            ax: 0.0,
            ay: 0.0,
            yaw_rate: 0.0,
            vx: 20.0,
            vx_gps: 20.0,
            steer: 0.0,
            omega: [66.0; 4],
            torque_cmd: [50.0; 4],
        };
        for k in 0..10_000 {
            let v = p.check(
                &VehicleSample {
                    t: k as f64 * 1e-3,
                    ..s
                },
                0,
            );
            assert_eq!(v.implausible, 0);
        }
    }

    #[test]
    fn out_of_range_and_a_noisy_yaw_rate_are_implausible_a_single_jump_briefly() {
        let mut p = checks();
        for k in 0..1000 {
            p.check(&sample(k, None), 0);
        }
        let mut s = sample(1000, None);
        s.ay = 40.0;
        let v = p.check(&s, 0);
        assert_eq!(v.checks[1] & RANGE, RANGE);
        assert!(v.apply(&s).ay.is_nan());
        // One jump of the yaw rate by 0.5 rad/s: implausible for RATE_HOLD, then not.
        let mut held = 0;
        for k in 1001..1200 {
            let mut s = sample(k, None);
            if k == 1001 {
                s.yaw_rate += 0.5;
            }
            let v = p.check(&s, 0);
            if v.checks[2] & RATE != 0 {
                held += 1;
            }
        }
        // The jump and the jump back, each held for 50 samples (overlapping).
        assert!((50..=52).contains(&held), "{held} samples held");
        // Noise of 0.3 rad/s on the yaw rate: jumps all the time, implausible throughout.
        let mut flagged = 0;
        for k in 1200..2200 {
            let mut s = sample(k, None);
            s.yaw_rate += if k % 2 == 0 { 0.3 } else { -0.3 };
            if p.check(&s, 0).checks[2] & RATE != 0 {
                flagged += 1;
            }
        }
        assert_eq!(flagged, 1000);
    }

    #[test]
    fn a_wheel_whose_drive_is_in_doubt_may_spin_up_without_blaming_its_sensor() {
        let mut p = checks();
        for k in 0..1000 {
            p.check(&sample(k, None), 0);
        }
        let mut s = sample(1000, None);
        s.omega[1] += 30.0;
        assert_eq!(p.check(&s, 0b0010).implausible, 0);
        s = sample(1001, None);
        s.omega[1] += 60.0;
        let v = p.check(&s, 0);
        assert_eq!((v.implausible, v.checks[7]), (1 << 7, RATE));
    }
}
