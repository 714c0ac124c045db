//! Fault injection: the kinds of `spec/scenario.md` applied to one signal.
//!
//! Each measured channel (and each drive's delivered torque) owns the [`SignalFaults`] that name
//! its target. A fault acts on `start <= t < end`; overlapping faults on one signal compose in
//! file order. The healthy signal a fault starts from is the sensor's normal output (with its
//! noise and quantisation), so that `offset` adds exactly `value` to what the logger records.

use crate::scenario::FaultSpec;
use crate::sensor::noise::{GaussStream, stream};
use wheeldiag_core::{FaultKind, FaultTarget};

#[derive(Clone, Debug)]
struct ActiveFault {
    kind: FaultKind,
    value: f64,
    start: f64,
    end: f64,
    noise: GaussStream,
    stuck: Option<f64>,
}

impl ActiveFault {
    #[inline]
    fn apply(&mut self, t: f64, x: f64) -> f64 {
        if t < self.start || t >= self.end {
            self.stuck = None;
            return x;
        }
        match self.kind {
            FaultKind::Offset => x + self.value,
            FaultKind::Gain => x * self.value,
            FaultKind::Stuck => *self.stuck.get_or_insert(x),
            FaultKind::Drift => x + self.value * (t - self.start),
            FaultKind::Noise => x + self.value * self.noise.draw(),
            FaultKind::Dropout => f64::NAN,
        }
    }
}

/// The faults acting on one signal. Empty for a healthy channel (then [`apply`] is a no-op).
///
/// [`apply`]: SignalFaults::apply
#[derive(Clone, Debug, Default)]
pub struct SignalFaults {
    faults: Vec<ActiveFault>,
}

impl SignalFaults {
    /// The faults of `all` whose target is `target`; `seed` seeds their noise streams (one per
    /// fault, by its index in the scenario).
    pub fn for_target(all: &[FaultSpec], target: FaultTarget, seed: u64) -> Self {
        let faults = all
            .iter()
            .enumerate()
            .filter(|(_, f)| f.target == target)
            .map(|(i, f)| ActiveFault {
                kind: f.kind,
                value: f.value,
                start: f.start,
                end: f.end.unwrap_or(f64::INFINITY),
                noise: GaussStream::new(seed, stream::FAULT + i as u64),
                stuck: None,
            })
            .collect();
        SignalFaults { faults }
    }

    /// `true` if no fault names this signal.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// The faulty signal at time `t` (s) given the healthy one. `NaN` for a dropout.
    #[inline]
    pub fn apply(&mut self, t: f64, healthy: f64) -> f64 {
        let mut x = healthy;
        for f in &mut self.faults {
            x = f.apply(t, x);
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wheeldiag_core::Wheel;

    fn spec(kind: FaultKind, value: f64) -> FaultSpec {
        FaultSpec {
            target: FaultTarget::WheelSpeed(Wheel::Fl),
            kind,
            value,
            start: 1.0,
            end: Some(2.0),
            line: 1,
        }
    }

    fn run(kind: FaultKind, value: f64) -> Vec<(f64, f64, f64)> {
        let mut f =
            SignalFaults::for_target(&[spec(kind, value)], FaultTarget::WheelSpeed(Wheel::Fl), 3);
        (0..30)
            .map(|k| {
                let t = k as f64 * 0.1;
                let healthy = 10.0 + t;
                (t, healthy, f.apply(t, healthy))
            })
            .collect()
    }

    fn inside(t: f64) -> bool {
        (1.0 - 1e-12..2.0 - 1e-12).contains(&t)
    }

    #[test]
    fn every_kind_changes_the_signal_as_the_spec_says_and_only_inside_its_window() {
        for (t, h, y) in run(FaultKind::Offset, 0.5) {
            assert_eq!(y, if inside(t) { h + 0.5 } else { h }, "t={t}");
        }
        for (t, h, y) in run(FaultKind::Gain, 2.0) {
            assert_eq!(y, if inside(t) { h * 2.0 } else { h }, "t={t}");
        }
        for (t, h, y) in run(FaultKind::Drift, 3.0) {
            let want = if inside(t) { h + 3.0 * (t - 1.0) } else { h };
            assert!((y - want).abs() < 1e-12, "t={t}");
        }
        let stuck = run(FaultKind::Stuck, 0.0);
        let at_start = stuck.iter().find(|(t, ..)| inside(*t)).unwrap().1;
        for (t, h, y) in stuck {
            assert_eq!(y, if inside(t) { at_start } else { h }, "t={t}");
        }
        for (t, h, y) in run(FaultKind::Dropout, 0.0) {
            assert_eq!(y.is_nan(), inside(t), "t={t}");
            if !inside(t) {
                assert_eq!(y, h);
            }
        }
    }

    #[test]
    fn noise_fault_adds_zero_mean_noise_of_the_given_std() {
        let mut f = SignalFaults::for_target(
            &[FaultSpec {
                end: None,
                ..spec(FaultKind::Noise, 0.2)
            }],
            FaultTarget::WheelSpeed(Wheel::Fl),
            9,
        );
        let d: Vec<f64> = (0..20_000)
            .map(|k| f.apply(1.0 + k as f64 * 1e-3, 5.0) - 5.0)
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let std = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((std - 0.2).abs() < 0.01, "{std}");
    }

    #[test]
    fn other_targets_are_untouched() {
        let mut f = SignalFaults::for_target(&[spec(FaultKind::Offset, 1.0)], FaultTarget::Ax, 0);
        assert!(f.is_empty());
        assert_eq!(f.apply(1.5, 4.0), 4.0);
    }
}
