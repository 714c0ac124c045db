//! The plausibility layer in front of the residuals, as a production controller's signal
//! qualification has it: per channel a **range** limit, a **rate** limit (the largest change
//! one sample can show) and, for channels that must move, a **flatline** check (the value
//! repeats exactly while another signal shows that it cannot). Limits come from the
//! diagnoser's model presets and the physical reason for each is in [`vehicle`] and
//! [`motor`].
//!
//! A channel that fails a check is *implausible* for that sample. Out of range or flat, the
//! diagnoser reads it as missing (the residuals hold it, as they hold a dropout); a jump is not
//! masked (the spike filter keeps single spikes out of the residuals, and a masked channel
//! stays unusable for the recovery time after it). Either way its sensor's debounce slot gets
//! PreFailed through the same counter-based debounce as the residuals' decisions
//! ([`crate::isolation::debounce`]), so an implausible signal that persists for
//! `debounce.fail_time` becomes an event of that sensor; a single spike never does. A rate
//! violation keeps the channel implausible for a hold time (`RATE_HOLD` of each level), so a
//! signal whose noise keeps jumping further than physics allows (a noise fault) stays
//! implausible, while one jump (an offset's onset) is a short gap.
//!
//! The event records which checks set it ([`crate::isolation::Event::plausibility`], bits
//! below; `diagnosis.json`'s `plausibility`, docs/extensions/diagnosis-output.md), with
//! [`MISSING`] for a lost signal (the levels' `LOST_SIGNAL_TIME`).
//!
//! - [`flatline`]: the one-channel stuck detector with its witness signal;
//! - [`vehicle`]: the vehicle channels' limits and checks (high level);
//! - [`motor`]: a drive's current and position channels' limits and checks (low level).

pub mod flatline;
pub mod motor;
pub mod vehicle;

/// Check bit: the value lies outside the channel's range.
pub const RANGE: u8 = 1;
/// Check bit: the value changed further in one sample than the channel's rate limit allows.
pub const RATE: u8 = 2;
/// Check bit: the value repeated exactly while a witness signal showed it must move.
pub const FLATLINE: u8 = 4;
/// Check bit: a delivered signal stayed missing for the level's lost-signal time.
pub const MISSING: u8 = 8;

/// The names of the check bits (`diagnosis.json`), in bit order.
pub const CHECK_NAMES: [&str; 4] = ["range", "rate", "flatline", "missing"];

/// The names of the checks in `bits`, in bit order.
pub fn check_names(bits: u8) -> impl Iterator<Item = &'static str> {
    CHECK_NAMES
        .iter()
        .enumerate()
        .filter(move |(k, _)| bits & (1 << k) != 0)
        .map(|(_, n)| *n)
}

/// Range and rate limits of one channel, in the channel's SI unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelLimits {
    /// Smallest plausible value.
    pub min: f64,
    /// Largest plausible value.
    pub max: f64,
    /// Largest plausible rate of change, unit/s.
    pub max_rate: f64,
    /// What noise and quantisation add to a change, unit.
    pub floor: f64,
}

/// The last value a channel changed to, and when, s: a rate is judged between changes, so a
/// signal held between its updates (a 10 Hz GPS speed sampled at 1 kHz) is judged over the
/// time since its last update, not per sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LastChange {
    value: f64,
    t: f64,
}

impl Default for LastChange {
    fn default() -> Self {
        Self::new()
    }
}

impl LastChange {
    /// Nothing seen yet.
    pub const fn new() -> Self {
        LastChange {
            value: f64::NAN,
            t: 0.0,
        }
    }
}

impl ChannelLimits {
    /// The checks the sample `x` at `t` (s) fails: [`RANGE`]; [`RATE`] when it differs from the
    /// last value by more than `max_rate` times the time since that value came, plus `floor`.
    /// A missing `x` fails none (missing is its own state) and the next value after it is not
    /// judged for its rate (a gap's jump).
    #[inline(always)]
    pub fn judge(&self, x: f64, t: f64, last: &mut LastChange) -> u8 {
        if !x.is_finite() {
            last.value = f64::NAN;
            return 0;
        }
        let mut bits = 0;
        if x < self.min || x > self.max {
            bits = RANGE;
        }
        if x != last.value {
            let elapsed = t - last.t;
            // Not after a missing sample (`last.value` NaN), nor against a clock gone back.
            if libm::fabs(x - last.value) > self.max_rate * elapsed + self.floor && elapsed >= 0.0 {
                bits |= RATE;
            }
            *last = LastChange { value: x, t };
        }
        bits
    }
}

/// One channel's rate hold: implausible for `hold` s after its last rate violation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RateHold {
    until: f64,
}

impl RateHold {
    pub(crate) const fn new() -> Self {
        RateHold {
            until: f64::NEG_INFINITY,
        }
    }

    /// Whether the channel is held implausible at `t` after a violation now (`violated`).
    #[inline(always)]
    pub(crate) fn update(&mut self, violated: bool, t: f64, hold: f64) -> bool {
        if violated {
            self.until = t + hold;
            return true;
        }
        if t < self.until {
            // A clock that went back by more than the hold ends it.
            if self.until - t > hold {
                self.until = f64::NEG_INFINITY;
                return false;
            }
            return true;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_outside_the_range_or_a_jump_fails_and_missing_fails_nothing() {
        let l = ChannelLimits {
            min: -1.0,
            max: 1.0,
            max_rate: 100.0,
            floor: 0.05,
        };
        let mut last = LastChange::new();
        assert_eq!(
            l.judge(0.4, 0.0, &mut last),
            0,
            "no previous value, no rate"
        );
        assert_eq!(l.judge(0.45, 1e-3, &mut last), 0);
        assert_eq!(l.judge(1.5, 2e-3, &mut last), RANGE | RATE);
        assert_eq!(l.judge(1.45, 3e-3, &mut last), RANGE);
        assert_eq!(l.judge(f64::NAN, 4e-3, &mut last), 0);
        assert_eq!(
            l.judge(0.0, 5e-3, &mut last),
            0,
            "after a missing sample, no rate"
        );
        // Held for 10 ms, then 0.9 higher: within 100/s over 10 ms plus the floor.
        for k in 6..15 {
            assert_eq!(l.judge(0.0, k as f64 * 1e-3, &mut last), 0);
        }
        assert_eq!(l.judge(0.9, 15e-3, &mut last), 0);
        assert_eq!(l.judge(0.0, 16e-3, &mut last), RATE);
        let mut names = check_names(RANGE | FLATLINE);
        assert_eq!(
            (names.next(), names.next(), names.next()),
            (Some("range"), Some("flatline"), None)
        );
    }

    #[test]
    fn a_rate_violation_holds_the_channel_for_the_hold_time() {
        let mut h = RateHold::new();
        assert!(!h.update(false, 0.0, 0.05));
        assert!(h.update(true, 1.0, 0.05));
        assert!(h.update(false, 1.04, 0.05));
        assert!(!h.update(false, 1.06, 0.05));
        assert!(h.update(true, 2.0, 0.05));
        assert!(!h.update(false, 0.0, 0.05), "clock back: the hold ends");
    }
}
