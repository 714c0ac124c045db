//! The hold of a slowly learnt estimate: after a residual was over threshold, the estimate
//! must not learn for a while, so that the filtered inputs carry no trace of what caused it
//! when learning resumes (`k_x`, the calibrated `k_x`, the rolling radii, the mass, the sensor
//! offsets).

/// Counts down the steps for which an estimate is held.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Hold {
    left: u32,
    length: u32,
}

impl Hold {
    /// A hold of `length` steps per [`Hold::start`], not started.
    pub const fn new(length: u32) -> Self {
        Hold { left: 0, length }
    }

    /// Holds for the hold length from now.
    #[inline]
    pub fn start(&mut self) {
        self.left = self.length;
    }

    /// Counts one step: `true` while held (this step must not learn).
    #[inline]
    pub fn tick(&mut self) -> bool {
        let held = self.left > 0;
        self.left = self.left.saturating_sub(1);
        held
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_for_its_length_after_each_start() {
        let mut h = Hold::new(3);
        assert!(!h.tick(), "not started");
        h.start();
        assert_eq!(
            [h.tick(), h.tick(), h.tick(), h.tick()],
            [true, true, true, false]
        );
        h.start();
        assert!(h.tick());
        h.start();
        assert_eq!(
            [h.tick(), h.tick(), h.tick(), h.tick()],
            [true, true, true, false]
        );
        let mut none = Hold::new(0);
        none.start();
        assert!(!none.tick());
    }
}
