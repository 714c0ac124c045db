//! The flatline (stuck) check of one channel: the channel's value has repeated exactly for at
//! least `min_time` while a *witness*, a signal the channel's quantity moves with, has moved by
//! at least `min_move` since the repetition began. A live sensor's output carries noise or at
//! least a quantisation step once its quantity moves; an exact repetition while the witness
//! says the quantity moved is a frozen signal (a stuck sensor, a frozen CAN frame). A
//! quantity that did not move (standstill, steady cruise) is never flagged: the check cannot
//! tell a stuck sensor from a steady one, and says nothing. A check may need two witnesses to
//! have moved (a phase current: the other phase and the rotor angle).

/// State of one channel's flatline check. The repetition is timed from its first repeated
/// sample, and the witness is read only while the value repeats ([`Flatline::update`] takes
/// it as a closure): a channel whose value changes every sample costs one comparison.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flatline {
    value: f64,
    since: f64,
    witness0: [f64; 2],
    repeating: bool,
}

impl Default for Flatline {
    fn default() -> Self {
        Self::new()
    }
}

impl Flatline {
    /// A check that has seen nothing.
    pub const fn new() -> Self {
        Flatline {
            value: f64::NAN,
            since: 0.0,
            witness0: [f64::NAN; 2],
            repeating: false,
        }
    }

    /// Feeds the sample `x` at time `t` (s); `witness` gives the two witnesses' values now
    /// (a check with one passes 0 for the second and a `min_move` of 0). Returns whether the
    /// channel is flat: repeating for `min_time` while each witness moved by its `min_move`.
    /// A missing `x` ends the repetition; a missing witness judges nothing (the repetition goes
    /// on).
    #[inline(always)]
    pub fn update(
        &mut self,
        t: f64,
        x: f64,
        min_time: f64,
        min_move: [f64; 2],
        witness: impl FnOnce() -> [f64; 2],
    ) -> bool {
        if x != self.value {
            // Also for a missing x (NaN equals nothing): the repetition ends.
            self.value = x;
            self.repeating = false;
            return false;
        }
        self.judge(t, min_time, min_move, witness())
    }

    #[inline(never)]
    fn judge(&mut self, t: f64, min_time: f64, min_move: [f64; 2], w: [f64; 2]) -> bool {
        if !self.repeating {
            self.repeating = true;
            self.since = t;
            self.witness0 = w;
            return false;
        }
        let w0 = &mut self.witness0;
        if !(w0[0].is_finite() && w0[1].is_finite()) {
            *w0 = w;
            return false;
        }
        t - self.since >= min_time
            && libm::fabs(w[0] - w0[0]) >= min_move[0]
            && libm::fabs(w[1] - w0[1]) >= min_move[1]
    }

    /// Whether the value is repeating.
    pub fn repeating(&self) -> bool {
        self.repeating
    }

    /// The time of the first repeated sample of the current repetition, s.
    pub fn since(&self) -> f64 {
        self.since
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frozen_value_is_flat_once_the_witness_moved_and_the_time_passed() {
        let mut f = Flatline::new();
        let mut flagged_at = None;
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            // Frozen at 10 from 0.1 s while the witness ramps at 10 units/s.
            let x = if t < 0.1 { 10.0 - t } else { 9.9 };
            if f.update(t, x, 0.2, [1.0, 0.0], || [10.0 * t, 0.0]) && flagged_at.is_none() {
                flagged_at = Some(t);
            }
        }
        let at = flagged_at.unwrap_or(f64::NAN);
        assert!(
            (0.3..0.303).contains(&at),
            "flagged at {at}: 0.2 s after the first repeated sample (0.101 s)"
        );
    }

    #[test]
    fn a_steady_quantity_or_a_moving_value_is_never_flat() {
        let mut f = Flatline::new();
        for k in 0..5000 {
            let t = k as f64 * 1e-3;
            assert!(!f.update(t, 3.0, 0.2, [1.0, 0.0], || [
                7.0 + 1e-3 * (k % 3) as f64,
                0.0
            ]));
        }
        let mut g = Flatline::new();
        for k in 0..5000 {
            let t = k as f64 * 1e-3;
            assert!(!g.update(t, t, 0.2, [1.0, 0.0], || [10.0 * t, 0.0]));
        }
    }

    #[test]
    fn a_missing_sample_ends_the_repetition() {
        let mut f = Flatline::new();
        for k in 0..150 {
            f.update(k as f64 * 1e-3, 1.0, 0.2, [1.0, 0.0], || [k as f64, 0.0]);
        }
        assert!(f.repeating());
        f.update(0.15, f64::NAN, 0.2, [1.0, 0.0], || [150.0, 0.0]);
        assert!(!f.repeating());
        assert!(!f.update(0.151, 1.0, 0.2, [1.0, 0.0], || [151.0, 0.0]));
        assert!(!f.update(0.152, 1.0, 0.2, [1.0, 0.0], || [152.0, 0.0]));
        assert!((f.since() - 0.152).abs() < 1e-12);
    }
}
