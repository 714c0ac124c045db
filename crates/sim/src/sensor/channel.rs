//! One measured channel: truth + static bias + white noise, quantised, then its faults.

use super::noise::GaussStream;
use crate::fault::SignalFaults;

/// A sensor channel. With `noise_std = bias = resolution = 0` it is ideal: it returns the truth
/// (then its faults).
#[derive(Clone, Debug)]
pub struct Channel {
    noise_std: f64,
    resolution: f64,
    inv_resolution: f64,
    bias: f64,
    gauss: GaussStream,
    faults: SignalFaults,
}

/// Rounds `x` to the nearest multiple of `resolution` (no-op for 0), ties to even.
#[inline]
pub fn quantise(x: f64, resolution: f64) -> f64 {
    if resolution > 0.0 {
        round_even(x / resolution) * resolution
    } else {
        x
    }
}

/// Round to nearest, ties to even, without a libm call: adding and subtracting 1.5·2⁵² makes
/// the FPU round the fraction away (exact for |x| < 2⁵¹; larger values are integers already).
#[inline]
fn round_even(x: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    if x.abs() < 2_251_799_813_685_248.0 {
        (x + MAGIC) - MAGIC
    } else {
        x
    }
}

impl Channel {
    /// A channel with the given noise (1σ), resolution and bias; `gauss` is its noise stream.
    pub fn new(
        noise_std: f64,
        resolution: f64,
        bias: f64,
        gauss: GaussStream,
        faults: SignalFaults,
    ) -> Self {
        Channel {
            noise_std,
            resolution,
            inv_resolution: if resolution > 0.0 {
                1.0 / resolution
            } else {
                0.0
            },
            bias,
            gauss,
            faults,
        }
    }

    /// The healthy sensor output for `truth`, before faults.
    #[inline(always)]
    pub fn healthy(&mut self, truth: f64) -> f64 {
        let noise = if self.noise_std > 0.0 {
            self.noise_std * self.gauss.draw()
        } else {
            0.0
        };
        let x = truth + self.bias + noise;
        if self.resolution > 0.0 {
            round_even(x * self.inv_resolution) * self.resolution
        } else {
            x
        }
    }

    /// Whether any fault acts on this channel (at some time).
    #[inline(always)]
    pub fn has_faults(&self) -> bool {
        !self.faults.is_empty()
    }

    /// Applies this channel's faults at time `t` to an already measured value.
    #[inline(always)]
    pub fn fault(&mut self, t: f64, measured: f64) -> f64 {
        if self.faults.is_empty() {
            measured
        } else {
            self.faults.apply(t, measured)
        }
    }

    /// Measures `truth` at time `t`: healthy output, then faults.
    #[inline(always)]
    pub fn measure(&mut self, t: f64, truth: f64) -> f64 {
        let x = self.healthy(truth);
        self.fault(t, x)
    }

    /// The static bias drawn for this run.
    pub fn bias(&self) -> f64 {
        self.bias
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_even_matches_std_rounding_to_even() {
        for x in [
            0.0,
            0.4,
            0.5,
            1.5,
            2.5,
            -0.5,
            -1.5,
            -2.6,
            1e10 + 0.5,
            3.0e15,
            -7.49999,
        ] {
            assert_eq!(round_even(x), x.round_ties_even(), "{x}");
        }
        assert_eq!(quantise(0.37, 0.1), 0.4);
    }
}
