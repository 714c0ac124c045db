//! Yaw-rate sensor offset compensation while driving straight, for the slips of eq. (6).
//!
//! Eq. (6) corrects each wheel-centre speed by `∓ b ψ̇` (b the half tread). A gyro offset `Δψ̇`
//! left after the sensor's standstill compensation (about 0.002 rad/s, 0.1 °/s, for ESC-class
//! gyros, `sim/presets/sensors/production.toml`) is then a slip error `± b Δψ̇ / v_x` of
//! opposite sign left and right: 3e-4 at 20 km/h, a quarter of the driving slip at throttle 0.2
//! and, through the slip stiffness, ±7 rad/s² on r1-r4 and r9-r12. Production ESC units
//! compensate the offset while driving as well, from the model yaw rate during straight
//! driving (van Zanten, "Bosch ESP Systems: 5 Years of Experience", SAE 2000-01-1633, sensor
//! offset compensation). The same is done here:
//!
//! `b̂ ← b̂ + g_n (ψ̇ − ψ̇_est − b̂)`, `g_n = max(1/n, Δt / T_b)` (n-th update: the running mean
//! of the first `T_b / Δt` updates, exponential forgetting after that, so the estimate is
//! usable a few hundred milliseconds into a drive) while `v_x` is above the speed gate,
//! `|ψ̇_est| < ψ̇_straight` (driving straight by the bicycle model, eq. 20) and
//! `|ψ̇ − ψ̇_est| < Δψ̇_max` (a plausible offset); held otherwise, and clamped to `±Δψ̇_max`.
//!
//! The plausibility gate keeps a yaw-rate *fault* (the paper's +0.05 rad/s is 25 times the
//! offset) out of the estimate, so the fault reaches the slips in full and the estimate is not
//! left wrong after it; r5-r7 use the raw yaw rate (the offset is far below their thresholds).

/// Settings of [`YawOffset`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YawOffsetSettings {
    /// Time constant T_b of the estimate, s (0 disables the compensation).
    pub tc: f64,
    /// Largest plausible offset Δψ̇_max, rad/s: larger errors are not learnt.
    pub max: f64,
    /// Straight-driving gate on `|ψ̇_est|`, rad/s.
    pub straight: f64,
}

/// The offset estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YawOffset {
    gain: f64,
    max: f64,
    straight: f64,
    offset: f64,
    /// Updates so far (saturates at `1 / gain`).
    n: f64,
}

impl YawOffset {
    /// An estimator at step `dt` (s), starting at 0.
    pub fn new(s: &YawOffsetSettings, dt: f64) -> Self {
        let gain = if s.tc > 0.0 {
            (dt / s.tc).min(1.0)
        } else {
            0.0
        };
        YawOffset {
            gain,
            max: s.max,
            straight: s.straight,
            offset: 0.0,
            n: 0.0,
        }
    }

    /// One update with the (conditioned) yaw rate and the bicycle model's `ψ̇_est` (rad/s);
    /// `ok` is false below the speed gate or while the yaw rate is not usable. Returns the
    /// offset estimate, rad/s. The same gated mean serves the accelerometer offset, fed with
    /// r6 and 0 (then the straight gate acts on 0: the caller gates on driving straight).
    #[inline]
    pub fn update(&mut self, yaw_rate: f64, yaw_rate_est: f64, ok: bool) -> f64 {
        let e = yaw_rate - yaw_rate_est;
        if self.gain > 0.0
            && ok
            && libm::fabs(yaw_rate_est) < self.straight
            && libm::fabs(e) < self.max
        {
            if self.n * self.gain < 1.0 {
                self.n += 1.0;
            }
            let g = if self.n * self.gain < 1.0 {
                1.0 / self.n
            } else {
                self.gain
            };
            self.offset += g * (e - self.offset);
            self.offset = self.offset.clamp(-self.max, self.max);
        }
        self.offset
    }

    /// The same estimator without the running-mean start: exponential forgetting with
    /// `Δt / T_b` from the first update, so the estimate starts from 0 (the nominal) and a
    /// fault present at the start is learnt only at that slow rate.
    pub fn without_running_mean(mut self) -> Self {
        if self.gain > 0.0 {
            self.n = 1.0 / self.gain;
        }
        self
    }

    /// The current estimate, rad/s.
    #[inline]
    pub fn value(&self) -> f64 {
        self.offset
    }

    /// The plausibility bound `Δψ̇_max`.
    pub fn max(&self) -> f64 {
        self.max
    }

    /// Sets the estimate (clamped to `±Δψ̇_max`): a caller that forms it otherwise, e.g. a
    /// calibration's running mean, hands it over.
    pub fn set(&mut self, offset: f64) {
        self.offset = offset.clamp(-self.max, self.max);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: YawOffsetSettings = YawOffsetSettings {
        tc: 1.0,
        max: 0.01,
        straight: 0.02,
    };

    #[test]
    fn learns_a_plausible_offset_and_ignores_a_fault_and_turns() {
        let mut y = YawOffset::new(&S, 1e-3);
        for _ in 0..5000 {
            y.update(0.003, 0.0, true);
        }
        // The running mean of the first second: exact on constant data.
        assert!((y.value() - 0.003).abs() < 1e-12, "{}", y.value());
        // A fault of 0.05 rad/s is not plausible: held.
        for _ in 0..1000 {
            y.update(0.053, 0.0, true);
        }
        assert!((y.value() - 0.003).abs() < 1e-4);
        // Turning (|ψ̇_est| above the straight gate) or below the speed gate: held.
        for _ in 0..1000 {
            y.update(0.3, 0.3, true);
            y.update(0.0, 0.0, false);
        }
        assert!((y.value() - 0.003).abs() < 1e-4);
    }
}
