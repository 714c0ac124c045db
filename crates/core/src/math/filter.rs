//! First-order discrete filters, discretised exactly for a zero-order-held input
//! (`a = exp(-dt/T)`), so that their step response matches the continuous filter at the sample
//! instants whatever the rate.
//!
//! None of them accepts a non-finite input: `update` with `NaN` or ±∞ keeps the state and
//! returns the last output, so a dropout cannot poison a filter (the caller flags the sample).

/// Low-pass `1 / (T s + 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass {
    a: f64,
    y: f64,
    primed: bool,
}

/// `exp(-dt/T)` with `T <= 0` meaning "no filter" (a = 0).
#[inline]
fn pole(dt: f64, time_constant: f64) -> f64 {
    if time_constant > 0.0 && dt > 0.0 {
        libm::exp(-dt / time_constant)
    } else {
        0.0
    }
}

impl LowPass {
    /// A low-pass of time constant `time_constant` (s) sampled every `dt` (s). The first input
    /// initialises the state, so there is no start-up transient.
    pub fn new(dt: f64, time_constant: f64) -> Self {
        LowPass {
            a: pole(dt, time_constant),
            y: 0.0,
            primed: false,
        }
    }

    /// Feeds one sample, returns the filtered value.
    #[inline]
    pub fn update(&mut self, x: f64) -> f64 {
        if !x.is_finite() {
            return self.y;
        }
        if self.primed {
            self.y = x + self.a * (self.y - x);
        } else {
            self.y = x;
            self.primed = true;
        }
        self.y
    }

    /// The last output.
    #[inline]
    pub fn value(&self) -> f64 {
        self.y
    }

    /// Forgets the state; the next input initialises it again.
    pub fn reset(&mut self) {
        self.primed = false;
        self.y = 0.0;
    }
}

/// High-pass `T s / (T s + 1)`: the input minus its low-pass. Starts at zero output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HighPass {
    lp: LowPass,
    y: f64,
}

impl HighPass {
    /// A high-pass of time constant `time_constant` (s) sampled every `dt` (s).
    pub fn new(dt: f64, time_constant: f64) -> Self {
        HighPass {
            lp: LowPass::new(dt, time_constant),
            y: 0.0,
        }
    }

    /// Feeds one sample, returns the filtered value.
    #[inline]
    pub fn update(&mut self, x: f64) -> f64 {
        if !x.is_finite() {
            return self.y;
        }
        let prev = self.lp.value();
        let primed = self.lp.primed;
        self.lp.update(x);
        // Compare with the low-pass state *before* this sample so that a step passes in full.
        self.y = if primed { x - prev } else { 0.0 };
        self.y
    }
}

/// Filtered derivative `s / (T s + 1)` (a DT1 element): `(x - lowpass(x)) / T_d`, where
/// `T_d = a dt / (1 - a)` is the steady-state lag of the discrete low-pass on a ramp (≈ T - dt/2),
/// so that a ramp of slope s gives exactly s.
///
/// Used for the time derivatives that eqs. (10) and (22) need of measured signals; the model
/// side of those residuals goes through [`LowPass`] of the same `T`, so that both sides carry
/// the same lag (ERRATA, section 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivative {
    lp: LowPass,
    time_constant: f64,
    y: f64,
}

impl Derivative {
    /// A filtered derivative of time constant `time_constant` (s, > 0) sampled every `dt` (s).
    pub fn new(dt: f64, time_constant: f64) -> Self {
        let tc = if time_constant > dt {
            time_constant
        } else {
            dt
        };
        let lp = LowPass::new(dt, tc);
        let lag = lp.a * dt / (1.0 - lp.a);
        Derivative {
            lp,
            time_constant: if lag > 0.0 { lag } else { dt },
            y: 0.0,
        }
    }

    /// Feeds one sample, returns the filtered derivative (input unit per second).
    #[inline]
    pub fn update(&mut self, x: f64) -> f64 {
        if !x.is_finite() {
            return self.y;
        }
        let lp = self.lp.update(x);
        self.y = (x - lp) / self.time_constant;
        self.y
    }

    /// The last output.
    #[inline]
    pub fn value(&self) -> f64 {
        self.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn low_pass_step_response_matches_the_continuous_filter() {
        let (dt, tc) = (1e-3, 0.05);
        let mut f = LowPass::new(dt, tc);
        f.update(0.0);
        let mut y = 0.0;
        for _ in 0..50 {
            y = f.update(1.0);
        }
        // After t = T the continuous response is 1 - 1/e.
        assert_relative_eq!(y, 1.0 - libm::exp(-1.0), epsilon = 1e-9);
    }

    #[test]
    fn derivative_of_a_ramp_converges_to_its_slope() {
        let (dt, tc) = (1e-3, 0.02);
        let mut d = Derivative::new(dt, tc);
        let mut y = 0.0;
        for k in 0..1000 {
            y = d.update(3.0 * k as f64 * dt);
        }
        assert_relative_eq!(y, 3.0, epsilon = 1e-9);
    }

    #[test]
    fn high_pass_removes_a_constant() {
        let mut h = HighPass::new(1e-3, 0.1);
        let mut y = 1.0;
        for _ in 0..5000 {
            y = h.update(4.0);
        }
        assert!(y.abs() < 1e-9);
    }

    #[test]
    fn non_finite_input_holds_the_state() {
        let mut f = LowPass::new(1e-3, 0.01);
        f.update(2.0);
        assert_eq!(f.update(f64::NAN), 2.0);
        assert_eq!(f.update(f64::INFINITY), 2.0);
        let mut d = Derivative::new(1e-3, 0.01);
        d.update(1.0);
        assert!(d.update(f64::NAN).is_finite());
    }
}
