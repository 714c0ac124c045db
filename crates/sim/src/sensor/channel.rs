//! One measured channel: truth + static bias + white noise, quantised, then its faults.

use super::noise::GaussStream;
use crate::fault::SignalFaults;

/// A sensor channel. With `noise_std = bias = resolution = 0` it is ideal: it returns the truth
/// (then its faults).
#[derive(Clone, Debug)]
pub struct Channel {
    noise_std: f64,
    resolution: f64,
    bias: f64,
    gauss: GaussStream,
    faults: SignalFaults,
}

/// Rounds `x` to the nearest multiple of `resolution` (no-op for 0).
#[inline]
pub fn quantise(x: f64, resolution: f64) -> f64 {
    if resolution > 0.0 {
        (x / resolution).round() * resolution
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
            bias,
            gauss,
            faults,
        }
    }

    /// The healthy sensor output for `truth`, before faults.
    #[inline]
    pub fn healthy(&mut self, truth: f64) -> f64 {
        let noise = if self.noise_std > 0.0 {
            self.noise_std * self.gauss.next()
        } else {
            0.0
        };
        quantise(truth + self.bias + noise, self.resolution)
    }

    /// Applies this channel's faults at time `t` to an already measured value.
    #[inline]
    pub fn fault(&mut self, t: f64, measured: f64) -> f64 {
        if self.faults.is_empty() {
            measured
        } else {
            self.faults.apply(t, measured)
        }
    }

    /// Measures `truth` at time `t`: healthy output, then faults.
    #[inline]
    pub fn measure(&mut self, t: f64, truth: f64) -> f64 {
        let x = self.healthy(truth);
        self.fault(t, x)
    }

    /// The static bias drawn for this run.
    pub fn bias(&self) -> f64 {
        self.bias
    }
}
