//! Calibrated `k_x` of r9-r12: the "known" friction factor of eq. (25), learnt slowly.
//!
//! r9-r12 take `k_x` as a known value (eq. 25), so that wheel i's `r_{8+i}` sees only its own
//! wheel speed and torque (Table 2). A datasheet `k_x` is not known that well: the tanh fit's
//! slope, the load on each wheel (a payload of 7 % moves every `F_z`), the rolling resistance
//! (±20 % with pressure and temperature) and the drive's torque constant (a hot magnet gives
//! ~3 % less) each leave a force error common to all four wheels, which the online `k_x` of
//! r1-r4 absorbs within `kx.tc` but the nominal one does not: at 110 km/h under light throttle
//! they put every `r_{8+i}` at about its threshold without any fault.
//!
//! This estimate is the online `k_x` (eq. 13) averaged slowly: a running mean over the first
//! `kx.calibration_tc` seconds of observable updates, an exponential mean of that time
//! constant after, held while any residual is over threshold (and for the rolling-radius hold
//! time after, [`super::ResidualGenerator::hold_radius`]). A fault is seen within the debounce
//! time, two orders of magnitude faster, so Table 2 still holds: a torque fault does not move
//! the online `k_x` (the slips stay true) and so neither this one; a wheel-speed fault moves
//! the online `k_x`, hence the other wheels' r1-r4 at once, but this estimate only once the
//! fault has been learnt for `kx.calibration_tc`, and not at all while it is over threshold.
//! `kx.calibration_tc = 0` gives the paper's form, the nominal `model.k_x`.

/// The calibrated `k_x`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KxCalibration {
    value: f64,
    /// Observable updates so far (saturates at `start`).
    n: u32,
    /// Updates of the running-mean start.
    start: u32,
    /// Weight of one update after the start.
    alpha: f64,
    hold: super::hold::Hold,
}

impl KxCalibration {
    /// A calibration starting from the nominal `k_x`, time constant `tc` (s, 0: off), at step
    /// `dt` (s), held for `hold_samples` steps after each [`KxCalibration::hold`].
    pub fn new(nominal: f64, tc: f64, dt: f64, hold_samples: u32) -> Self {
        let start = if tc > 0.0 && dt > 0.0 {
            libm::ceil(tc / dt).clamp(1.0, 1.0e9) as u32
        } else {
            0
        };
        KxCalibration {
            value: nominal,
            n: 0,
            start,
            alpha: if start > 0 {
                1.0 / f64::from(start)
            } else {
                0.0
            },
            hold: super::hold::Hold::new(hold_samples),
        }
    }

    /// The `k_x` r9-r12 use now.
    #[inline]
    pub fn value(&self) -> f64 {
        self.value
    }

    /// Learns from the online estimate `kx` when it was `observable` (updated) in this step.
    #[inline]
    pub fn update(&mut self, kx: f64, observable: bool) {
        if self.hold.tick() {
            return;
        }
        if self.start == 0 || !observable || !kx.is_finite() {
            return;
        }
        if self.n < self.start {
            self.n += 1;
            self.value += (kx - self.value) / f64::from(self.n);
        } else {
            self.value += self.alpha * (kx - self.value);
        }
    }

    /// Stops learning for the hold time from now (a residual is over threshold).
    #[inline]
    pub fn hold(&mut self) {
        self.hold.start();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_to_the_online_value_and_holds_when_told() {
        let dt = 1e-3;
        let mut c = KxCalibration::new(0.95, 2.0, dt, 1000);
        // Unobservable steps teach nothing.
        for _ in 0..500 {
            c.update(1.2, false);
        }
        assert_eq!(c.value(), 0.95);
        // The running mean takes the first observable value at once.
        c.update(1.04, true);
        assert!((c.value() - 1.04).abs() < 1e-12);
        for _ in 0..3000 {
            c.update(1.04, true);
        }
        assert!((c.value() - 1.04).abs() < 1e-9);
        // Held: a fault's k_x of 0.8 is not learnt for the hold time.
        c.hold();
        for _ in 0..1000 {
            c.update(0.8, true);
        }
        assert!((c.value() - 1.04).abs() < 1e-9);
        // After the start, one time constant takes 63 % of a step.
        for _ in 0..2000 {
            c.update(0.8, true);
        }
        let moved = (1.04 - c.value()) / (1.04 - 0.8);
        assert!((moved - 0.632).abs() < 0.01, "{moved}");
    }

    #[test]
    fn zero_time_constant_keeps_the_nominal() {
        let mut c = KxCalibration::new(0.95, 0.0, 1e-3, 10);
        for _ in 0..100 {
            c.update(1.3, true);
        }
        assert_eq!(c.value(), 0.95);
    }
}
