//! Average dead-time voltage error of a voltage-source inverter (Murai, Watanabe & Iwasaki,
//! IEEE Trans. Ind. Appl. 23(5), 1987): each phase loses `Δv = t_d f_sw v_dc` against the
//! direction of its current, falling linearly to zero inside `±band` (output-capacitance
//! charging). The common-mode part does not reach a star-connected winding and is removed.
//!
//! The logged `v_d`, `v_q` are the controller's command; without this term the AC6 drive's
//! 5.8 V error (2 µs × 10 kHz × 288 V) would dwarf the 0.8 V that a 100 A offset leaves across
//! its 8.3 mΩ winding. The diagnoser evaluates it on the currents its own model predicts, so a
//! faulty current sensor cannot enter the model through this term.

use crate::math::park::AlphaBeta;

const SQRT3_INV: f64 = 0.577_350_269_189_625_8;

/// The dead-time model of one inverter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeadTime {
    dv: f64,
    inv_band: f64,
    /// `−dv / 3` and `−dv / √3`: the Clarke factors with the magnitude folded in.
    k_alpha: f64,
    k_beta: f64,
}

impl DeadTime {
    /// Error magnitude `dv` (V per phase) and linear band `band` (A, > 0).
    pub fn new(dv: f64, band: f64) -> Self {
        DeadTime {
            dv,
            inv_band: if band > 0.0 { 1.0 / band } else { 0.0 },
            k_alpha: -dv * (1.0 / 3.0),
            k_beta: -dv * SQRT3_INV,
        }
    }

    /// Whether the model is active (`dv > 0`).
    pub fn enabled(&self) -> bool {
        self.dv > 0.0
    }

    /// Whether every phase current of `ia`, `ib` (A; `ic = −ia − ib`) is outside the band, so
    /// that the error is the six-step vector of full magnitude and none of it is on the steep
    /// slope inside the band (`Δv / band`, 1.2 Ω on the AC6 inverter), where a current sensor's
    /// calibration offset moves it.
    #[inline]
    pub fn saturated(&self, ia: f64, ib: f64) -> bool {
        let lim = 1.0 / self.inv_band;
        self.inv_band > 0.0
            && libm::fabs(ia) > lim
            && libm::fabs(ib) > lim
            && libm::fabs(ia + ib) > lim
    }

    /// The α-β voltage error (V) for phase currents `ia`, `ib` (A; `ic = −ia − ib`).
    #[inline]
    pub fn error(&self, ia: f64, ib: f64) -> AlphaBeta {
        // Per phase −dv · sat(i / band); Clarke of the differential part: α = ea − mean,
        // β = (eb − ec)/√3, with −dv taken out of the sum.
        let sat = |i: f64| (i * self.inv_band).clamp(-1.0, 1.0);
        let (sa, sb, sc) = (sat(ia), sat(ib), sat(-ia - ib));
        AlphaBeta {
            alpha: self.k_alpha * ((sa + sa) - (sb + sc)),
            beta: self.k_beta * (sb - sc),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_step_error_vector_opposes_the_current() {
        // a out, b and c back, all beyond the band: −(4/3) Δv along α (Murai et al.).
        let d = DeadTime::new(5.76, 5.0);
        let e = d.error(100.0, -50.0);
        assert!((e.alpha + 4.0 / 3.0 * 5.76).abs() < 1e-12 && e.beta.abs() < 1e-12);
        assert_eq!(DeadTime::new(0.0, 5.0).error(100.0, -50.0).alpha, 0.0);
        assert!(d.saturated(100.0, -50.0));
        assert!(!d.saturated(100.0, -96.0) && !d.saturated(4.0, -50.0));
    }
}
