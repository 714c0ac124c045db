//! The position residual `r_θ`: the d-axis row of the parity vector of eq. (40) (the d-axis
//! voltage balance of eq. 30 evaluated on the measured currents), low-passed, V.
//!
//! Eq. (40) is the parity vector `r = V_ry y + V_ru u` in voltage units; r13, r14 are its
//! eq. (41) transform into phase currents. Before that transform its d component is
//!
//! ```text
//! r_θ = v_d + Δv_dt,d − (R i_d + L_d di_d/dt − ω_e L_q i_q)      (eq. 30, d row; y in the measured frame)
//! ```
//!
//! Why this component: each model error acts in its own direction of the rotor-frame voltage.
//! A resistance error (winding temperature) and a dead-time error act along the current
//! vector (`ΔR i`, and the dead-time vector opposes the current); the magnet's temperature
//! moves only the q axis (`ω_e Δφ_m`). A position offset `Δθ` turns the back-EMF out of the q
//! axis, `ω_e φ_m sin Δθ` on the d axis, plus the saliency term `ω_e (L_d − L_q) Δθ` times the
//! current (the inductance matrix seen in a frame turned by `Δθ`). So `r_θ` is blind to the
//! flux error and sees the resistance and dead-time errors only by the share `|i_d|/|i|` of
//! the current on the d axis (`i_d = 0` control: none); its threshold
//! ([`PositionThreshold`]) leaves out the flux term that dominates the phase residuals'
//! threshold at speed. For the AC6 motor at 150 rad/s a 0.1 rad offset gives about 4 V against
//! about 1 V of uncertainty, where the phase residuals see 24 A against about 25 A.
//!
//! A current-sensor offset `f` is a constant in the stationary frame; in `r_θ` it shows as
//! `R f` (the winding's stationary DC impedance) rotating at `ω_e` and attenuated by the
//! low-pass. A gain fault of a phase sensor gives a large `r_θ` as well (its positive-sequence
//! part is a constant d-q current error, seen through `ω_e L`); the decision therefore asks,
//! besides `r_θ`, that the phase residuals be balanced (a rotating residual vector moves both
//! phases alike, a single-phase fault does not; see [`super`]).
//!
//! Discrete form: with the voltage held over the step, the trapezoidal rule on eq. (30)
//! between samples `k` and `k + 1`,
//! `r_θ,k = u_d,k − L_d (y_d,k+1 − y_d,k)/h − R ȳ_d + ω_e,k L_q ȳ_q`, `ȳ = (y_k + y_k+1)/2`,
//! is exact to `O((ω_e h)²/12)` of the inductive voltage (below 10 mV for the AC6 at 500 A and
//! 150 rad/s); `u_d` is the command with the learned resistance and the dead-time error, here
//! evaluated on the measured current: the free-running model's current is off by the residual
//! itself (about 10 A on the AC6 with its hot winding and magnet), which at the 20-50 A of a
//! cruising in-wheel drive turns the dead-time vector by tens of degrees (volts on the d
//! axis). A faulty current sensor does enter through it; the decision does not rely on `r_θ`
//! alone for those ([`super`]). The first-order low-pass (`lowlevel.position.tc`) removes the differentiated
//! sensor noise: for white current noise `σ` its output noise is about `σ L_d / tc`
//! (the differences telescope) plus `R σ √(h / 2 tc)`.

use crate::math::park::Dq;
use crate::motor::MotorModel;

use super::LowLevelConfig;
use super::threshold::Uncertainty;

/// The d-axis parity residual of one motor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionResidual {
    r: f64,
    ld: f64,
    ld_h: f64,
    lq: f64,
    lq_h: f64,
    phi_m: f64,
    lp: f64,
    prev: Option<Prev>,
    value: f64,
    balance: Option<Dq>,
}

/// What step `k` leaves for step `k + 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Prev {
    y: Dq,
    u: Dq,
    omega_e: f64,
}

impl PositionResidual {
    /// The residual of motor `m` at step `h` (s) with low-pass time constant `tc` (s).
    pub fn new(m: &MotorModel, h: f64, tc: f64) -> Self {
        PositionResidual {
            r: m.r,
            ld: m.ld,
            ld_h: m.ld / h,
            lq: m.lq,
            lq_h: m.lq / h,
            phi_m: m.phi_m,
            lp: if tc > 0.0 { libm::exp(-h / tc) } else { 0.0 },
            prev: None,
            value: 0.0,
            balance: None,
        }
    }

    /// Forgets the history (after a dropout); the filter restarts at 0.
    pub fn reset(&mut self) {
        self.prev = None;
        self.value = 0.0;
        self.balance = None;
    }

    /// One step: `y` the measured current in the measured frame (A) if valid, `u` the
    /// voltage applied from now to the next step (V, incl. the modelled dead-time and flux
    /// errors), `omega_e` the electrical speed (rad/s). Returns the filtered residual (V).
    #[inline]
    pub fn step(&mut self, y: Option<Dq>, u: Dq, omega_e: f64) -> f64 {
        let Some(y) = y else {
            self.prev = None;
            self.balance = None;
            return self.value;
        };
        self.balance = None;
        if let Some(p) = self.prev {
            let md = 0.5 * (p.y.d + y.d);
            let mq = 0.5 * (p.y.q + y.q);
            let w = p.omega_e;
            let raw = p.u.d - self.ld_h * (y.d - p.y.d) - self.r * md + w * self.lq * mq;
            let raw_q =
                p.u.q - self.lq_h * (y.q - p.y.q) - self.r * mq - w * (self.ld * md + self.phi_m);
            self.value = raw + self.lp * (self.value - raw);
            self.balance = Some(Dq { d: raw, q: raw_q });
        }
        self.prev = Some(Prev { y, u, omega_e });
        self.value
    }

    /// The unfiltered voltage balance of eq. (30), both rows, over the step that the last
    /// [`Self::step`] completed: applied minus needed voltage, V (`None` on a first sample).
    /// Its d row is `r_θ` before the low-pass; both rows teach the model its voltage errors
    /// ([`super::voltage_error`]).
    #[inline]
    pub fn balance(&self) -> Option<Dq> {
        self.balance
    }

    /// The filtered residual of the last step, V.
    pub fn value(&self) -> f64 {
        self.value
    }
}

/// The threshold of `|r_θ|`: the d-axis share of the voltage uncertainty, V.
///
/// ```text
/// th_θ = v_n + (c_R R |î| + (4/3) U_dt) |î_d| / (|î| + i_b) + v_b min(1, i_b / ((|î| + i_b) min(1, |ω_e| tc)))
///        + c_θ φ_m |ω_e| + c_L |ω_e| L_q |î_q|
/// ```
///
/// (`U_dt`: the dead-time uncertainty, `c_dt Δv_dt` once known; [`super::voltage_error`].)
///
/// The term `v_b = (4/3) Δv_dt min(1, δi / i_b)` is the dead-time error that a current-sensor
/// calibration offset `δi = lowlevel.position.current_offset · i_max` causes while the phase
/// currents are inside the band `i_b`, where the dead-time error is steep (`Δv_dt / i_b`, 1.2 Ω
/// on the AC6 inverter, 150 times its winding resistance); `i_b / (|î| + i_b)` is about the
/// share of the period a phase current spends there, raised by `1 / min(1, |ω_e| tc)` (at
/// most to 1) where the crossings are too slow for the low-pass to average them. Near zero
/// current or speed it dominates (a
/// 0.4 A offset gives 0.6 V), and there a position fault is not observable anyway (its
/// signature `ω_e φ_m Δθ` needs speed, and its effect on torque needs current).
///
/// with the model current `î`: the resistance and dead-time errors along the current
/// (`(4/3) Δv_dt` is the amplitude of the six-step dead-time vector, Murai et al. 1987; below
/// the band `i_b` it fades with the current), the residual angle offset after calibration
/// `c_θ` (rad, its back-EMF `φ_m ω_e c_θ`), an inductance error `c_L` (saturation; the cross
/// term `ω_e L_q i_q` of the d row), and the sensor-noise floor
/// `v_n = c0 i_max (R √(h/(2 tc)) + L_d / tc)` (the low-passed noise of a current noise
/// `c0 i_max`, see [`PositionResidual`]). `|î_d| + |î_q|` stands for `|î|` (no square root; at
/// most √2 too large). Peak hold with the envelope decay like the phase threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionThreshold {
    floor: f64,
    /// `v_r − v_r_learned`, V/A.
    v_r_unlearned: f64,
    v_r_learned: f64,
    /// `(4/3) min(1, δi / i_b)`: `v_b` per volt of dead-time voltage.
    band_share: f64,
    band: f64,
    tc: f64,
    v_theta: f64,
    l_q: f64,
    decay: f64,
    held: f64,
}

impl PositionThreshold {
    /// The threshold of motor `m` with settings `c` at step `h` (s).
    pub fn new(m: &MotorModel, c: &LowLevelConfig, h: f64) -> Self {
        let tc = c.position_tc.max(h);
        let band_share =
            (4.0 / 3.0) * (c.position_current_offset * m.i_max / m.dead_time_band).min(1.0);
        PositionThreshold {
            floor: c.c0 * m.i_max * (m.r * libm::sqrt(h / (2.0 * tc)) + m.ld / tc) + c.position_v0,
            v_r_unlearned: c.c_r * m.r - c.c_r_learned * m.r,
            v_r_learned: c.c_r_learned * m.r,
            band_share,
            band: m.dead_time_band,
            tc,
            v_theta: c.position_c_theta * m.phi_m,
            l_q: c.position_c_l * m.lq,
            decay: libm::exp(-h / c.envelope_tc),
            held: 0.0,
        }
    }

    /// The threshold (V) at model current `(id, iq)` (A) and electrical speed `omega_e`
    /// (rad/s), with the model's dead-time voltage `dv` (V) and its uncertainty `u`, and the
    /// measured current's magnitude `y_mag` (`|y_d| + |y_q|`, A; ∞ without a measurement);
    /// once per step.
    ///
    /// The share of the period in the band takes the smaller of the model's and the measured
    /// current: at a few amperes the free-running model can be 8-10 A off (a dead time learnt
    /// 3 % low at a cruise's low speed, where 1 V is 33 A), and the larger current halved the
    /// band term there (a position false alarm at 10 m/s); a position fault leaves `|y|` alone.
    #[inline]
    pub fn update(
        &mut self,
        id: f64,
        iq: f64,
        omega_e: f64,
        dv: f64,
        u: &Uncertainty,
        y_mag: f64,
    ) -> f64 {
        let w = libm::fabs(omega_e);
        let (ad, aq) = (libm::fabs(id), libm::fabs(iq));
        let mag = ad + aq;
        let v_r = (self.v_r_learned + self.v_r_unlearned * (1.0 - u.learned_r)).min(u.resistance);
        // (v_r |î| + v_dt) |î_d| / (|î| + band), with |î| ≈ |î_d| + |î_q|.
        // Below 1/tc the crossings of the band outlast the low-pass: no averaging.
        let slow = (w * self.tc).clamp(1e-3, 1.0);
        let inv = 1.0 / ((mag + self.band) * slow);
        let along = (v_r * mag + (4.0 / 3.0) * u.dead_time) * ad * inv * slow;
        // min(v_band band inv', v_band) (the operands are finite: no NaN case to handle).
        let v_band = self.band_share * dv;
        let band_mag = if y_mag < mag { y_mag } else { mag };
        let in_band = v_band * self.band / ((band_mag + self.band) * slow);
        let in_band = if in_band < v_band { in_band } else { v_band };
        let th = self.floor + along + in_band + w * (self.v_theta + self.l_q * aq);
        let decayed = self.held * self.decay;
        self.held = if th > decayed { th } else { decayed };
        self.held
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ac6() -> MotorModel {
        crate::motor::params::table4(5.76)
    }

    #[test]
    fn steady_state_of_eq_30_gives_zero_and_a_d_voltage_error_gives_itself() {
        // At a steady state of eq. (30) the d row balances: r_θ = 0; 1 V more on the applied
        // d voltage than the winding needs shows as 1 V after the filter has settled.
        let m = ac6();
        let h = 50e-6;
        let (w, i) = (
            600.0,
            Dq {
                d: -150.0,
                q: 260.0,
            },
        );
        let vd = m.r * i.d - w * m.lq * i.q;
        for (extra, want) in [(0.0, 0.0), (1.0, 1.0)] {
            let mut p = PositionResidual::new(&m, h, 4e-3);
            let mut r = 0.0;
            for _ in 0..4000 {
                r = p.step(
                    Some(i),
                    Dq {
                        d: vd + extra,
                        q: 0.0,
                    },
                    w,
                );
            }
            assert!((r - want).abs() < 1e-6, "{extra}: {r}");
        }
    }

    #[test]
    fn a_current_ramp_is_balanced_by_the_inductive_term() {
        // i_d rising at 1e5 A/s at standstill needs v_d = R i_d + L_d di_d/dt; with the
        // voltage at the step's mid-point current the trapezoidal rule is exact.
        let m = ac6();
        let h = 50e-6;
        let mut p = PositionResidual::new(&m, h, 1e-3);
        let slope = 1e5;
        let mut r = 0.0;
        for k in 0..400 {
            let id = slope * h * k as f64;
            let mid = id + 0.5 * slope * h;
            r = p.step(
                Some(Dq { d: id, q: 0.0 }),
                Dq {
                    d: m.r * mid + m.ld * slope,
                    q: 0.0,
                },
                0.0,
            );
        }
        assert!(r.abs() < 1e-9, "{r}");
    }

    #[test]
    fn threshold_has_no_flux_term_and_grows_with_the_d_current() {
        let m = ac6();
        let c = LowLevelConfig::default();
        let mut a = PositionThreshold::new(&m, &c, 50e-6);
        let mut b = PositionThreshold::new(&m, &c, 50e-6);
        let dv = m.dead_time_voltage;
        let u = Uncertainty {
            dead_time: c.c_dt * dv,
            resistance: c.c_r * m.r,
            ..Uncertainty::default()
        };
        let on_q = a.update(0.0, 300.0, 600.0, dv, &u, f64::INFINITY);
        let on_d = b.update(-300.0, 0.0, 600.0, dv, &u, f64::INFINITY);
        // The q current moves only the inductance term; a d current adds R and dead time.
        let floor =
            c.c0 * m.i_max * (m.r * libm::sqrt(50e-6 / 2.0 / c.position_tc) + m.ld / c.position_tc);
        // At 600 rad/s the band crossings are averaged (600 tc > 1): share 5 A / 305 A.
        let v_b = 4.0 / 3.0 * m.dead_time_voltage * (c.position_current_offset * m.i_max / 5.0);
        let want_q = floor
            + c.position_v0
            + v_b * 5.0 / 305.0
            + 600.0 * (c.position_c_theta * m.phi_m + c.position_c_l * m.lq * 300.0);
        assert!((on_q - want_q).abs() < 1e-12, "{on_q} {want_q}");
        assert!(on_d > on_q);
    }
}
