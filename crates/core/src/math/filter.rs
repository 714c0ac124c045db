//! First-order discrete filters, discretised exactly for a zero-order-held input
//! (`a = exp(-dt/T)`), so that their step response matches the continuous filter at the sample
//! instants whatever the rate.
//!
//! None of them accepts a non-finite input: `update` with `NaN` or ±∞ keeps the state and
//! returns the last output, so a dropout cannot poison a filter (the caller flags the sample).

/// Whether every value is finite: `0 · x` is `±0` for finite `x` and `NaN` for `±∞` and `NaN`,
/// and a sum is `NaN` if any term is. Branch-free, so that the banks below can test all lanes at
/// once and then update them without a select per lane.
#[inline(always)]
pub fn all_finite<const N: usize>(x: &[f64; N]) -> bool {
    let mut acc = [0.0f64; 2];
    for pair in x.chunks(2) {
        for (a, v) in acc.iter_mut().zip(pair) {
            *a += 0.0 * v;
        }
    }
    let [a, b] = acc;
    a + b == 0.0
}

/// Low-pass `1 / (T s + 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass {
    a: f64,
    y: f64,
    primed: bool,
}

/// The discrete pole `exp(-dt/T)` of a first-order lag of time constant `T` (s) sampled every
/// `dt` (s), with `T <= 0` meaning "no filter" (a = 0).
#[inline]
pub fn pole(dt: f64, time_constant: f64) -> f64 {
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

/// `N` low-passes of one time constant updated together. Lane `i` behaves exactly as a
/// [`LowPass`] fed with `x[i]` (its first finite input initialises it, a non-finite input holds
/// it), but once every lane is initialised an update is one branch-free pass over the lanes
/// that the compiler vectorises.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPassBank<const N: usize> {
    a: f64,
    y: [f64; N],
    primed: [bool; N],
    all_primed: bool,
}

impl<const N: usize> LowPassBank<N> {
    /// `N` low-passes of time constant `time_constant` (s) sampled every `dt` (s).
    pub fn new(dt: f64, time_constant: f64) -> Self {
        LowPassBank {
            a: pole(dt, time_constant),
            y: [0.0; N],
            primed: [false; N],
            all_primed: false,
        }
    }

    /// Feeds one sample per lane, returns the filtered values.
    #[inline]
    pub fn update(&mut self, x: &[f64; N]) -> [f64; N] {
        if self.all_primed && all_finite(x) {
            let a = self.a;
            for (y, x) in self.y.iter_mut().zip(x) {
                *y = x + a * (*y - x);
            }
        } else {
            self.prime(x);
        }
        self.y
    }

    /// The update lane by lane ([`LowPass::update`]): while some lane has not seen a finite
    /// input yet, or when an input is not finite.
    #[cold]
    fn prime(&mut self, x: &[f64; N]) {
        for ((y, p), x) in self.y.iter_mut().zip(self.primed.iter_mut()).zip(x) {
            if !x.is_finite() {
                continue;
            }
            *y = if *p { x + self.a * (*y - x) } else { *x };
            *p = true;
        }
        self.all_primed = self.primed.iter().all(|p| *p);
    }

    /// The last outputs.
    #[inline]
    pub fn values(&self) -> &[f64; N] {
        &self.y
    }
}

/// `N` filtered derivatives of one time constant updated together; lane `i` behaves exactly as
/// a [`Derivative`] fed with `x[i]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DerivativeBank<const N: usize> {
    lp: LowPassBank<N>,
    time_constant: f64,
    y: [f64; N],
}

impl<const N: usize> DerivativeBank<N> {
    /// `N` filtered derivatives of time constant `time_constant` (s) sampled every `dt` (s).
    pub fn new(dt: f64, time_constant: f64) -> Self {
        let one = Derivative::new(dt, time_constant);
        DerivativeBank {
            lp: LowPassBank {
                a: one.lp.a,
                ..LowPassBank::new(dt, time_constant)
            },
            time_constant: one.time_constant,
            y: [0.0; N],
        }
    }

    /// Feeds one sample per lane, returns the filtered derivatives (input unit per second).
    #[inline]
    pub fn update(&mut self, x: &[f64; N]) -> [f64; N] {
        let lp = self.lp.update(x);
        let tc = self.time_constant;
        if all_finite(x) {
            for ((y, x), l) in self.y.iter_mut().zip(x).zip(&lp) {
                *y = (x - l) / tc;
            }
        } else {
            for ((y, x), l) in self.y.iter_mut().zip(x).zip(&lp) {
                if x.is_finite() {
                    *y = (x - l) / tc;
                }
            }
        }
        self.y
    }

    /// The last outputs.
    #[inline]
    pub fn values(&self) -> &[f64; N] {
        &self.y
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

    #[test]
    fn banks_equal_their_scalar_filters_bit_for_bit() {
        let (dt, tc) = (1e-3, 0.02);
        let mut bank = LowPassBank::<3>::new(dt, tc);
        let mut dbank = DerivativeBank::<3>::new(dt, tc);
        let mut one = [LowPass::new(dt, tc); 3];
        let mut done = [Derivative::new(dt, tc); 3];
        let mut seed = 3u64;
        for k in 0..5000 {
            let mut x = [0.0; 3];
            for (i, v) in x.iter_mut().enumerate() {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                *v = (seed >> 11) as f64 / (1u64 << 53) as f64 + i as f64;
                // Lane 2 starts missing (its first finite input comes late); dropouts later.
                if (i == 2 && k < 10) || (seed >> 59) == 0 {
                    *v = if seed & 1 == 0 {
                        f64::NAN
                    } else {
                        f64::INFINITY
                    };
                }
            }
            let y = bank.update(&x);
            let d = dbank.update(&x);
            for i in 0..3 {
                assert_eq!(y[i].to_bits(), one[i].update(x[i]).to_bits(), "{k} {i}");
                assert_eq!(d[i].to_bits(), done[i].update(x[i]).to_bits(), "{k} {i}");
            }
            assert_eq!(bank.values(), &y);
            assert_eq!(dbank.values(), &d);
        }
    }
}
