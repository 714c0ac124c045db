//! The parity residuals r13, r14 of one motor (seed paper eqs. 33-41).
//!
//! Eqs. (40)-(41) amount to `r' = y − C x̂`: the measured phase currents minus the phase
//! currents that the d-q model (eq. 37) predicts from the applied voltage, the rotor speed and
//! the measured angle (ERRATA, section 3); r13 is the phase-a part, r14 the phase-b part, and
//! a current-sensor offset `f` appears in them as `f` itself (`r' = I f`, eq. 41).
//!
//! Discrete form chosen: the model runs on its own predicted current (a simulator, the exact
//! one-step discretisation of [`crate::motor::discrete`] with `ω_e` held), in the controller's
//! frame (the measured angle), and the residual is taken in the phase frame:
//!
//! ```text
//! x̂(k+1) = Φ(ω_e) [x̂(k) + K ν(k)] + Γ(ω_e) (v(k) + Δv_dt(x̂(k)) − [0, ω_e φ_m])
//! ν(k) = P(θ_k) y(k) − x̂(k),     [r13, r14](k) = LP(P(θ_k)⁻¹ ν(k))
//! ```
//!
//! Why not the one-step parity relation `y(k+1) − Φ y(k) − Γ v(k)` on measured currents: an
//! offset `Δ` enters both terms and leaves only `(I − Φ R(−ω_e h)) Δ ≈ (R h / L) Δ`, 0.2 % of
//! the offset for the AC6 motor (R h/L = 2.4·10⁻³): a 100 A offset would give 0.24 A, under the
//! sensor noise. Driven by its own prediction, the model keeps the fault out of its input, and
//! a constant offset gives `ν = Δ` once the model's transient (L/R, 35 ms for AC6) has passed.
//!
//! Trade-off: a voltage error `Δv` of the model (resistance, flux, dead time) is no longer
//! cancelled by the measurement; it gives a bounded residual `|Δv| |Y(ω_e)|` through the
//! stable plant dynamics instead (no drift: the model's poles are the motor's,
//! `|λ| = e^{−R h/L}`). At speed `|Y| ≈ 1/(ω_e L)` keeps it small (a 3 % flux error gives
//! `0.03 φ_m / L_d`, 12 A on the 500 A AC6 motor, 0.2 A on the 10 A lab motor); at standstill
//! `|Y| = 1/R` and a resistance error of 10 % gives 10 % of the current, which the adaptive
//! threshold covers ([`super::threshold`]). The optional output injection `K` (time constant
//! `lowlevel.observer.correction_tc`) trades sensitivity for robustness: it adds a virtual
//! resistance `R_c = L_d K/h` and scales a constant offset's residual by `R/(R + R_c)`.
//!
//! The dead-time error of the inverter is part of the model ([`crate::motor::inverter`]),
//! evaluated on the model current, and transformed with the mid-step angle (the drive applies
//! the command with a half-step advance, so the voltage it reports is the rotor-frame average).
//! Its magnitude `Δv̂` and the magnet's flux error `Δφ̂` come from the caller, which learns
//! them online ([`super::voltage_error`]).
//!
//! Per step: one `sincos` ([`crate::math::trig`]), no division. The phase residual is taken as
//! `y_ab − C x̂` directly (the measured phase currents minus the model's, eq. 41's `C` being
//! the inverse of eq. 32), which equals `C ν` without transforming `ν` back; the model's
//! phase currents `C x̂` serve the dead-time model as well.

use crate::math::park::{AlphaBeta, Dq, SinCos, ab_to_dq, dq_to_ab, park};
use crate::motor::{DeadTime, DqModel, MotorModel};

/// One motor's model and residual filter state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResidualGenerator {
    model: DqModel,
    /// The dead-time vector of 1 V per phase (scaled by the model's `Δv̂`).
    dead: DeadTime,
    np: f64,
    half_h: f64,
    k: f64,
    lp: f64,
    kr: f64,
    r_lim: f64,
    i0_sq: f64,
    dr: f64,
    learn_rate: f64,
    learned: f64,
    /// Output injection or resistance learning is on (`k > 0` or `kr > 0`).
    observer: bool,
    /// The dead-time model is on (declared, or learnt).
    dead_time: bool,
    x: Dq,
    primed: bool,
    r: [f64; 2],
    /// The measured current of the previous step, if valid.
    last_y: Option<Dq>,
}

/// The learnt corrections of the model for one step ([`super::voltage_error`]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Corrections {
    /// Dead-time voltage, V.
    pub dead_time: f64,
    /// Flux error (drive minus nominal), V·s.
    pub flux: f64,
    /// Resistance error (drive minus nominal), Ω.
    pub resistance: f64,
    /// Output-injection gain (0..1) on top of the configured one.
    pub inject: f64,
}

/// What one step of the generator gives.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ResidualStep {
    /// Filtered residuals `[r13, r14]`, A.
    pub r: [f64; 2],
    /// The model current (start of the step, after output injection), A.
    pub x: Dq,
    /// Learned resistance correction `ΔR̂`, Ω.
    pub dr: f64,
    /// Fraction of the resistance uncertainty learned so far, 0..1.
    pub learned: f64,
    /// The measured current in the measured frame, A (`None` if not valid).
    pub y: Option<Dq>,
    /// The model input applied from this step to the next (command, learned resistance,
    /// dead-time error), rotor frame, V.
    pub u: Dq,
    /// `u` with the learnt resistance and the dead-time error evaluated on the measured
    /// current instead of the model current (for the voltage balance of
    /// [`super::position`]), V.
    pub u_measured: Dq,
    /// The regressors of the voltage-error fit ([`super::voltage_error`]) for the step that
    /// begins: the dead-time vector of 1 V per phase and the current, both from the previous
    /// sample's measured current (rotor frame), not this one's: this sample's sensor noise is
    /// in the balance of the step (`L Δy / h`), and a regressor carrying it biases the fit
    /// (`E[y n] L / h`, 1.3 mΩ of resistance on the AC6 with 0.75 A of noise). `None` without
    /// a valid current in both samples, without the dead-time model, or while a phase current
    /// is inside the dead-time band ([`crate::motor::DeadTime::saturated`]).
    pub regressors: Option<(Dq, Dq)>,
}

/// sin, cos of `θ + δ` from those of `θ`, small `|δ|` (≤ 0.2 rad: error < 3·10⁻⁶ rad·δ):
/// Taylor polynomials `cos δ ≈ 1 − δ²/2 + δ⁴/24`, `sin δ ≈ δ − δ³/6 + δ⁵/120`.
#[inline]
fn rotate(sc: SinCos, delta: f64) -> SinCos {
    let d2 = delta * delta;
    let c = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0));
    let s = delta - (delta * d2) * (1.0 / 6.0 - d2 * (1.0 / 120.0));
    SinCos {
        sin: sc.sin * c + sc.cos * s,
        cos: sc.cos * c - sc.sin * s,
    }
}

impl ResidualGenerator {
    /// A generator for motor `m` at step `h` (s) with residual low-pass `filter_tc` (s),
    /// output-injection time constant `correction_tc` (s, 0: none), resistance-learning
    /// time constant `resistance_tc` (s, 0: none); `dead_time` switches the dead-time model on
    /// (declared or learnt).
    pub fn new(
        m: &MotorModel,
        h: f64,
        filter_tc: f64,
        correction_tc: f64,
        resistance_tc: f64,
        dead_time: bool,
    ) -> Self {
        let pole = |tc: f64| if tc > 0.0 { libm::exp(-h / tc) } else { 0.0 };
        ResidualGenerator {
            model: DqModel::new(m, h),
            dead: DeadTime::new(1.0, m.dead_time_band),
            np: m.np,
            half_h: 0.5 * h,
            k: if correction_tc > 0.0 {
                1.0 - pole(correction_tc)
            } else {
                0.0
            },
            lp: pole(filter_tc),
            kr: if resistance_tc > 0.0 {
                m.r * h / resistance_tc
            } else {
                0.0
            },
            r_lim: 0.5 * m.r,
            i0_sq: (0.05 * m.i_max) * (0.05 * m.i_max),
            dr: 0.0,
            learn_rate: if resistance_tc > 0.0 {
                h / resistance_tc
            } else {
                0.0
            },
            learned: 0.0,
            observer: correction_tc > 0.0 || resistance_tc > 0.0,
            dead_time,
            x: Dq::default(),
            primed: false,
            r: [0.0; 2],
            last_y: None,
        }
    }

    /// Virtual resistance of the output injection, Ω (`L_d K / h`).
    pub fn injection_resistance(&self, m: &MotorModel) -> f64 {
        m.ld * self.k / self.model.h()
    }

    /// Forgets the model state: the next measured current initialises it.
    pub fn reset(&mut self) {
        self.primed = false;
        self.r = [0.0; 2];
        self.last_y = None;
    }

    /// One step. `current` is `Some((ia, ib))` if both phase currents are valid; `theta`
    /// (rad), `omega_r` (rad/s) and `v` (V) must be finite (the caller holds missing ones);
    /// `c` are the model's learnt corrections.
    #[inline]
    pub fn step(
        &mut self,
        current: Option<(f64, f64)>,
        theta: f64,
        omega_r: f64,
        v: Dq,
        c: &Corrections,
    ) -> ResidualStep {
        let (dv, dphi, inject) = (c.dead_time, c.flux, c.inject);
        let sc = crate::math::trig::sincos(theta);
        let mut x = self.x;
        let mut y_meas = None;
        // The model's phase currents `C x̂` (before the output injection).
        let mut x_ab = dq_to_ab(x, sc);
        if let Some((ia, ib)) = current {
            let y = ab_to_dq(ia, ib, sc);
            let (ra, rb) = if self.primed {
                (ia - x_ab.0, ib - x_ab.1)
            } else {
                // The first measurement initialises the model: no residual.
                x = y;
                x_ab = dq_to_ab(x, sc);
                self.primed = true;
                (0.0, 0.0)
            };
            let lp = self.lp;
            self.r[0] = ra + lp * (self.r[0] - ra);
            self.r[1] = rb + lp * (self.r[1] - rb);
            if self.observer || inject > 0.0 {
                let nu = Dq {
                    d: y.d - x.d,
                    q: y.q - x.q,
                };
                // Resistance learning: the part of ν along the model current is what a
                // resistance error leaves (ΔR i ∥ i); normalised so that at standstill ΔR̂
                // converges with `resistance_tc`. An offset or gain fault rotates in d-q and
                // averages out of it.
                if self.kr > 0.0 {
                    let x2 = x.d * x.d + x.q * x.q;
                    let nrm = 1.0 / (x2 + self.i0_sq);
                    let w = x2 * nrm;
                    let dot = nu.d * x.d + nu.q * x.q;
                    self.dr = (self.dr - self.kr * dot * nrm).clamp(-self.r_lim, self.r_lim);
                    self.learned += (1.0 - self.learned) * w * self.learn_rate;
                }
                let k = self.k + inject;
                if k > 0.0 {
                    x.d += k * nu.d;
                    x.q += k * nu.q;
                    x_ab = dq_to_ab(x, sc);
                }
            }
            y_meas = Some(y);
        }
        let omega_e = self.np * omega_r;
        // The resistance and back-EMF errors as voltages of the model input.
        let r_extra = self.dr + c.resistance;
        let mut u = Dq {
            d: v.d - r_extra * x.d,
            q: v.q - r_extra * x.q - omega_e * dphi,
        };
        let mut u_measured = match y_meas {
            Some(y) => Dq {
                d: v.d - r_extra * y.d,
                q: v.q - r_extra * y.q - omega_e * dphi,
            },
            None => u,
        };
        let mut regressors = None;
        if self.primed && self.dead_time {
            let unit: AlphaBeta = self.dead.error(x_ab.0, x_ab.1);
            let sc_mid = rotate(sc, omega_e * self.half_h);
            let s = park(unit, sc_mid);
            u.d += dv * s.d;
            u.q += dv * s.q;
            if let Some((ia, ib)) = current {
                let sm = park(self.dead.error(ia, ib), sc_mid);
                u_measured.d += dv * sm.d;
                u_measured.q += dv * sm.q;
                if let Some(yp) = self.last_y {
                    let (pa, pb) = dq_to_ab(yp, sc);
                    if self.dead.saturated(pa, pb) {
                        regressors = Some((park(self.dead.error(pa, pb), sc_mid), yp));
                    }
                }
            } else {
                u_measured = u;
            }
        }
        let out = ResidualStep {
            r: self.r,
            x,
            dr: self.dr,
            learned: self.learned,
            y: y_meas,
            u,
            u_measured,
            regressors,
        };
        self.last_y = y_meas;
        if self.primed {
            self.x = self.model.predict(x, u, omega_e);
        }
        out
    }
}
