//! Average-value voltage-source inverter with dead time.
//!
//! Over a PWM period the inverter applies the commanded voltage, limited to the linear
//! space-vector modulation circle `|v| ≤ v_dc/√3`, plus the dead-time error: each phase loses
//! `t_d f_sw v_dc` volt against the direction of its current (Murai, Watanabe & Iwasaki, IEEE
//! Trans. Ind. Appl. 23(5), 1987), falling linearly to zero inside `±dead_time_current_band`
//! where the switches' output capacitance carries the current during the dead time. The
//! common-mode part of the three phase errors does not reach the star-connected winding and is
//! removed before the Clarke transform (`crates/core` park.rs).

use super::params::{MotorParams, SQRT_3};
use wheeldiag_core::math::park::{AlphaBeta, clarke};

/// The inverter of one drive.
#[derive(Clone, Debug, PartialEq)]
pub struct Inverter {
    v_max: f64,
    dv: f64,
    inv_band: f64,
}

impl Inverter {
    /// The inverter of a validated parameter set.
    pub fn new(p: &MotorParams) -> Self {
        Inverter {
            v_max: p.v_dc / SQRT_3,
            dv: p.dead_time * p.switching_frequency * p.v_dc,
            inv_band: 1.0 / p.dead_time_current_band,
        }
    }

    /// Magnitude of the per-phase dead-time voltage error at large current, V.
    pub fn dead_time_voltage(&self) -> f64 {
        self.dv
    }

    /// Voltage applied over the step (α-β, V) for command `v` with the phase currents
    /// `ia`, `ib` (A; `ic = −ia − ib`) at the start of the step.
    #[inline]
    pub fn apply(&self, v: AlphaBeta, ia: f64, ib: f64) -> AlphaBeta {
        let mut out = limit(v, self.v_max);
        if self.dv > 0.0 {
            let ic = -ia - ib;
            let e = |i: f64| -self.dv * (i * self.inv_band).clamp(-1.0, 1.0);
            let (ea, eb, ec) = (e(ia), e(ib), e(ic));
            let mean = (ea + eb + ec) * (1.0 / 3.0);
            let err = clarke(ea - mean, eb - mean);
            out = limit(
                AlphaBeta {
                    alpha: out.alpha + err.alpha,
                    beta: out.beta + err.beta,
                },
                self.v_max,
            );
        }
        out
    }
}

#[inline]
fn limit(v: AlphaBeta, v_max: f64) -> AlphaBeta {
    let m2 = v.alpha * v.alpha + v.beta * v.beta;
    if m2 > v_max * v_max {
        let s = v_max / libm::sqrt(m2);
        AlphaBeta {
            alpha: v.alpha * s,
            beta: v.beta * s,
        }
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::{PresetKind, load};

    #[test]
    fn dead_time_error_opposes_the_current_with_the_textbook_magnitude() {
        let p: MotorParams = load(PresetKind::Motor, "ac6-100kw-ipmsm").unwrap();
        let inv = Inverter::new(&p);
        let dv = 2e-6 * 10e3 * 288.0;
        assert!((inv.dead_time_voltage() - dv).abs() < 1e-12);
        // Current in phase a out, b and c back (all beyond the band): the error vector lies
        // on −α with magnitude (4/3) ΔV (six-step error vector of Murai et al.).
        let v = inv.apply(AlphaBeta::default(), 100.0, -50.0);
        assert!((v.alpha + 4.0 / 3.0 * dv).abs() < 1e-9, "{v:?}");
        assert!(v.beta.abs() < 1e-9);
        // Inside the band the error shrinks linearly.
        let small = inv.apply(AlphaBeta::default(), 2.0, -1.0);
        assert!(small.alpha < 0.0 && small.alpha.abs() < 4.0 / 3.0 * dv * 0.5);
    }

    #[test]
    fn output_stays_in_the_linear_circle() {
        let p: MotorParams = load(PresetKind::Motor, "ac6-100kw-ipmsm").unwrap();
        let inv = Inverter::new(&p);
        let v = inv.apply(
            AlphaBeta {
                alpha: 500.0,
                beta: -300.0,
            },
            0.0,
            0.0,
        );
        assert!((v.alpha.hypot(v.beta) - 288.0 / SQRT_3).abs() < 1e-9);
    }
}
