//! Conditioning of the measured channels before residual generation: a missing sample (`NaN`,
//! ±∞) is flagged and replaced by the channel's last good value, so that every filter and model
//! downstream stays finite; a channel counts as *usable* only once it has been good for a
//! recovery time, so that the jump at the end of a dropout (and the filters' start-up) cannot
//! reach a residual that is being evaluated.
//!
//! Every channel then passes a median-of-three spike filter (optional, on by default): a
//! single-sample outlier never reaches the residuals, where a filtered derivative (eq. 10) or
//! the `k_x` memory (eq. 13) would stretch it over tens of milliseconds. On a monotonic signal
//! the median of the last three samples is the middle one, a pure delay of one sample; all
//! channels get the same delay, so the residuals stay consistent.

use crate::math::filter::all_finite;
use crate::sample::VehicleSample;

/// Bits of the channel masks ([`ConditionedInputs::valid`], [`ConditionedInputs::usable`]).
pub mod channel {
    /// `ax`.
    pub const AX: u16 = 1 << 0;
    /// `ay`.
    pub const AY: u16 = 1 << 1;
    /// `yaw_rate`.
    pub const YAW_RATE: u16 = 1 << 2;
    /// `vx`.
    pub const VX: u16 = 1 << 3;
    /// `vx_gps`.
    pub const VX_GPS: u16 = 1 << 4;
    /// `steer`.
    pub const STEER: u16 = 1 << 5;
    /// `omega_fl`; wheel `i` is `OMEGA_FL << i`.
    pub const OMEGA_FL: u16 = 1 << 6;
    /// All four wheel speeds.
    pub const OMEGA_ALL: u16 = 0b1111 << 6;
    /// `torque_cmd_fl`; wheel `i` is `TORQUE_FL << i`.
    pub const TORQUE_FL: u16 = 1 << 10;
    /// Every channel.
    pub const ALL: u16 = (1 << super::CHANNELS) - 1;
    /// Channel names in bit order (`spec/channels.md`).
    pub const NAMES: [&str; super::CHANNELS] = [
        "ax",
        "ay",
        "yaw_rate",
        "vx",
        "vx_gps",
        "steer",
        "omega_fl",
        "omega_fr",
        "omega_rl",
        "omega_rr",
        "torque_cmd_fl",
        "torque_cmd_fr",
        "torque_cmd_rl",
        "torque_cmd_rr",
    ];
}

/// Number of vehicle channels the high level reads.
pub const CHANNELS: usize = 14;

/// One sample with every channel finite (missing ones held at their last good value, 0 before
/// the first) and its validity masks.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ConditionedInputs {
    /// Time, s.
    pub t: f64,
    /// Longitudinal acceleration sensor, m/s².
    pub ax: f64,
    /// Lateral acceleration sensor, m/s².
    pub ay: f64,
    /// Yaw-rate sensor, rad/s.
    pub yaw_rate: f64,
    /// Longitudinal speed, m/s.
    pub vx: f64,
    /// GPS speed, m/s.
    pub vx_gps: f64,
    /// Steering angle, rad.
    pub steer: f64,
    /// Wheel speeds FL, FR, RL, RR, rad/s.
    pub omega: [f64; 4],
    /// Torque commands FL, FR, RL, RR, N·m.
    pub torque: [f64; 4],
    /// Channels that are finite in this sample ([`channel`] bits).
    pub valid: u16,
    /// Channels that have been finite for at least the recovery time ([`channel`] bits).
    pub usable: u16,
}

/// Holds last good values and counts how long each channel has been good.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputConditioner {
    held: [f64; CHANNELS],
    /// The two samples before the current one of each channel (median); `prev[older]` is
    /// the older one, which the current sample replaces.
    prev: [[f64; CHANNELS]; 2],
    older: usize,
    /// Consecutive good samples, counted up to `recovery` (usable at `recovery`).
    good_for: [u32; CHANNELS],
    recovery: u32,
    median: bool,
    started: bool,
    /// Every channel is usable (`good_for == recovery` everywhere): a sample with every
    /// channel finite then changes no counter.
    all_usable: bool,
}

/// The median of three finite numbers: `c` clamped to `[min(a, b), max(a, b)]`, written as
/// compare-and-select so that it vectorises (`minpd`/`maxpd`).
#[inline(always)]
fn median3(a: f64, b: f64, c: f64) -> f64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    let upper = if hi < c { hi } else { c };
    if lo > upper { lo } else { upper }
}

/// The channels of a sample in bit order.
#[inline(always)]
fn channels(s: &VehicleSample) -> [f64; CHANNELS] {
    let [o0, o1, o2, o3] = s.omega;
    let [t0, t1, t2, t3] = s.torque_cmd;
    // A value beyond any sensor's range is missing (`sample::bounded`).
    [
        s.ax, s.ay, s.yaw_rate, s.vx, s.vx_gps, s.steer, o0, o1, o2, o3, t0, t1, t2, t3,
    ]
    .map(crate::sample::bounded)
}

impl InputConditioner {
    /// A conditioner that makes a channel usable after `recovery_samples` consecutive good
    /// samples (at least 1), with the median-of-three spike filter if `median`.
    pub fn new(recovery_samples: u32, median: bool) -> Self {
        InputConditioner {
            held: [0.0; CHANNELS],
            prev: [[0.0; CHANNELS]; 2],
            older: 0,
            good_for: [0; CHANNELS],
            recovery: recovery_samples.max(1),
            median,
            started: false,
            all_usable: false,
        }
    }

    /// Conditions one sample.
    #[inline]
    pub fn condition(&mut self, s: &VehicleSample) -> ConditionedInputs {
        let raw = channels(s);
        let (valid, usable) = if self.all_usable && all_finite(&raw) {
            // The common case: every channel good and usable, counters at the recovery count.
            self.held = raw;
            (channel::ALL, channel::ALL)
        } else {
            self.count(&raw)
        };
        if !self.started {
            self.started = true;
            self.prev = [self.held; 2];
        }
        let v = if self.median {
            let mut v = [0.0; CHANNELS];
            let [p0, p1] = &self.prev;
            for (((o, a), b), h) in v.iter_mut().zip(p0).zip(p1).zip(&self.held) {
                *o = median3(*a, *b, *h);
            }
            if let Some(p) = self.prev.get_mut(self.older) {
                *p = self.held;
            }
            self.older ^= 1;
            v
        } else {
            self.held
        };
        let [
            ax,
            ay,
            yaw_rate,
            vx,
            vx_gps,
            steer,
            o0,
            o1,
            o2,
            o3,
            t0,
            t1,
            t2,
            t3,
        ] = v;
        ConditionedInputs {
            t: s.t,
            ax,
            ay,
            yaw_rate,
            vx,
            vx_gps,
            steer,
            omega: [o0, o1, o2, o3],
            torque: [t0, t1, t2, t3],
            valid,
            usable,
        }
    }

    /// Holds the good values, counts good samples per channel; returns `(valid, usable)`.
    #[cold]
    fn count(&mut self, raw: &[f64; CHANNELS]) -> (u16, u16) {
        let (mut valid, mut usable) = (0u16, 0u16);
        let state = self.held.iter_mut().zip(self.good_for.iter_mut());
        for (bit, (x, (h, n))) in raw.iter().zip(state).enumerate() {
            if x.is_finite() {
                *h = *x;
                *n = (*n + 1).min(self.recovery);
                valid |= 1 << bit;
            } else {
                *n = 0;
            }
            if *n >= self.recovery {
                usable |= 1 << bit;
            }
        }
        self.all_usable = usable == channel::ALL;
        (valid, usable)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    fn sample(t: f64) -> VehicleSample {
        VehicleSample {
            t,
            ax: 0.1,
            ay: 0.2,
            yaw_rate: 0.0,
            vx: 10.0,
            vx_gps: 10.0,
            steer: 0.0,
            omega: [31.25; 4],
            torque_cmd: [50.0; 4],
        }
    }

    #[test]
    fn the_median_removes_a_single_spike_and_delays_a_ramp_by_one_sample() {
        let mut c = InputConditioner::new(1, true);
        let mut out = std::vec::Vec::new();
        for k in 0..8 {
            let mut s = sample(k as f64);
            s.ax = k as f64;
            s.ay = if k == 4 { 100.0 } else { 0.0 };
            out.push(c.condition(&s));
        }
        assert!(out.iter().all(|o| o.ay == 0.0));
        let ramp: std::vec::Vec<f64> = out.iter().map(|o| o.ax).collect();
        assert_eq!(ramp, [0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(median3(3.0, 1.0, 2.0), 2.0);
        assert_eq!(median3(1.0, 3.0, 2.0), 2.0);
        assert_eq!(median3(2.0, 2.0, 9.0), 2.0);
    }

    #[test]
    fn missing_channels_are_held_and_recover_after_the_recovery_time() {
        let mut c = InputConditioner::new(3, false);
        let a = c.condition(&sample(0.0));
        assert_eq!((a.valid, a.usable), (channel::ALL, 0));
        c.condition(&sample(0.001));
        assert_eq!(c.condition(&sample(0.002)).usable, channel::ALL);
        let mut s = sample(0.003);
        s.ax = f64::NAN;
        s.omega[2] = f64::INFINITY;
        let b = c.condition(&s);
        assert_eq!(b.ax, 0.1);
        assert_eq!(b.omega[2], 31.25);
        let bad = channel::AX | (channel::OMEGA_FL << 2);
        assert_eq!(b.valid, channel::ALL & !bad);
        assert_eq!(b.usable, channel::ALL & !bad);
        c.condition(&sample(0.004));
        c.condition(&sample(0.005));
        assert_eq!(c.condition(&sample(0.006)).usable, channel::ALL);
        let m = c.condition(&VehicleSample::missing(0.007));
        assert_eq!((m.valid, m.usable), (0, 0));
        assert_eq!(m.vx, 10.0);
    }
}
