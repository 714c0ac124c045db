//! Seeded Gaussian noise streams.
//!
//! Every noisy quantity (each sensor channel, each fault of kind `noise`, each random bias)
//! draws from its own xoshiro256++ stream, seeded by SplitMix64 from the scenario's seed and a
//! fixed stream id. xoshiro256++ (Blackman & Vigna 2021) is fully specified integer arithmetic,
//! so it gives the same numbers on every platform, and it costs about a nanosecond per draw:
//! the bench samples four noisy channels per drive at 20 kHz. Separate streams keep a channel's
//! noise identical whether or not another channel is faulty or ideal: same file + seed = same
//! bytes.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// One independent stream of standard-normal numbers.
#[derive(Clone, Debug)]
pub struct GaussStream {
    rng: Xoshiro256PlusPlus,
}

impl GaussStream {
    /// The stream `stream` of the scenario seed `seed`.
    pub fn new(seed: u64, stream: u64) -> Self {
        // SplitMix64 inside `seed_from_u64` decorrelates neighbouring keys; the golden-ratio
        // multiplier spreads stream ids over the 64-bit key space first.
        let key = seed ^ stream.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        GaussStream {
            rng: Xoshiro256PlusPlus::seed_from_u64(key),
        }
    }

    /// A standard-normal draw.
    #[inline]
    pub fn draw(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }
}

/// Stream ids: one block per channel family, so adding a channel never renumbers another.
pub mod stream {
    /// Vehicle channels: `VEHICLE + channel index` (see `VehicleChannel`).
    pub const VEHICLE: u64 = 0x100;
    /// Static biases of vehicle channels.
    pub const VEHICLE_BIAS: u64 = 0x200;
    /// Motor channels: `MOTOR + 16 * motor + channel`.
    pub const MOTOR: u64 = 0x300;
    /// Static offsets of motor channels.
    pub const MOTOR_BIAS: u64 = 0x400;
    /// Faults of kind `noise`: `FAULT + index of the fault in the scenario`.
    pub const FAULT: u64 = 0x1000;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_and_stream_give_the_same_numbers_and_streams_differ() {
        let mut a = GaussStream::new(7, 3);
        let mut b = GaussStream::new(7, 3);
        let mut c = GaussStream::new(7, 4);
        let xa: Vec<f64> = (0..5).map(|_| a.draw()).collect();
        let xb: Vec<f64> = (0..5).map(|_| b.draw()).collect();
        let xc: Vec<f64> = (0..5).map(|_| c.draw()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    #[test]
    fn draws_have_unit_variance() {
        let mut g = GaussStream::new(1, 1);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| g.draw()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var - 1.0).abs() < 0.05, "{var}");
    }
}
