//! The IPMSM's electrical dynamics in the rotor frame, seed paper eq. (30), integrated exactly
//! over one control step.
//!
//! ```text
//! v_d = R i_d + L_d di_d/dt − ω_e L_q i_q
//! v_q = R i_q + L_q di_q/dt + ω_e L_d i_d + ω_e φ_m        (ω_e = n_p ω_r)
//! ```
//!
//! With the electrical speed `ω_e` and the voltage held over the step (the speed changes
//! little in 50 µs, and the inverter holds its average voltage over a PWM period), eq. (30) is
//! linear time-invariant over the step, `ẋ = A x + B u` with `x = [i_d, i_q]`,
//! `A = [[−R/L_d, ω_e L_q/L_d], [−ω_e L_d/L_q, −R/L_q]]`, `B = diag(1/L_d, 1/L_q)`,
//! `u = [v_d, v_q − ω_e φ_m]`. It is integrated exactly: `x⁺ = e^{A h} x + h φ₁(A h) B u` with
//! `φ₁(M) = (e^M − I) M⁻¹`. Unlike explicit schemes this stays exact for the lab motor, whose
//! electrical time constant `L/R = 0.26 ms` is only five control steps.
//!
//! Closed form used at every step: with `σ = R (1/L_d + 1/L_q)/2`, `δ = R (1/L_d − 1/L_q)/2`,
//! `A = −σ I + N` where `N = [[−δ, ω_e L_q/L_d], [−ω_e L_d/L_q, δ]]` satisfies
//! `N² = (δ² − ω_e²) I`, hence `e^{A h} = e^{−σh} (C I + h S N)` with `y = (δ² − ω_e²) h²`,
//! `C = Σ yᵏ/(2k)!` (= cos or cosh of `√|y|`) and `S = Σ yᵏ/(2k+1)!`; and
//! `h φ₁(A h) B = A⁻¹ (e^{A h} − I) B`, with `e^{A h} − I` formed without cancellation. Where
//! `|y| > 0.04` (a coarse step or a very high speed) the Taylor series of `φ₁` with scaling and
//! squaring is used instead (Higham, *Functions of Matrices*, SIAM 2008, ch. 10).

use super::drive::INV;
use wheeldiag_core::math::park::Dq;

/// Plant parameters (nominal × plant factors), SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParams {
    /// Stator resistance, Ω.
    pub r: f64,
    /// d-axis inductance, H.
    pub ld: f64,
    /// q-axis inductance, H.
    pub lq: f64,
    /// Magnet flux linkage, V·s.
    pub phi_m: f64,
    /// Pole pairs.
    pub np: f64,
}

impl PlantParams {
    /// Electromagnetic torque at `i`, N·m: `1.5 n_p (φ_m i_q + (L_d − L_q) i_d i_q)` (ERRATA.md).
    #[inline]
    pub fn torque(&self, i: Dq) -> f64 {
        1.5 * self.np * i.q * (self.phi_m + (self.ld - self.lq) * i.d)
    }

    /// Steady-state voltage of eq. (30) at current `i` and electrical speed `omega_e`, V.
    #[inline]
    pub fn steady_voltage(&self, i: Dq, omega_e: f64) -> Dq {
        Dq {
            d: self.r * i.d - omega_e * self.lq * i.q,
            q: self.r * i.q + omega_e * (self.ld * i.d + self.phi_m),
        }
    }
}

type M2 = [[f64; 2]; 2];

const I2: M2 = [[1.0, 0.0], [0.0, 1.0]];

#[inline]
fn mul(a: &M2, b: &M2) -> M2 {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

/// Largest scaled norm for which the truncated series is used directly.
const SERIES_NORM: f64 = 0.25;
/// Relative truncation error accepted, -.
const SERIES_TOL: f64 = 1e-15;

/// `e^{A h}` and `h φ₁(A h)` for one step: the exact zero-order-hold discretisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Discretization {
    /// State transition `e^{A h}`.
    pub phi: M2,
    /// Input matrix `h φ₁(A h) B`.
    pub gamma: M2,
}

/// Largest `|y|` for which the closed form's series in `y` are used (error < 1e-17).
const CLOSED_FORM_Y: f64 = 0.04;

/// `e^{−σh}` and `e^{−σh} − 1` of a plant and step (speed-independent).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Decay {
    sigma: f64,
    delta: f64,
    e: f64,
    em1: f64,
    r_ld: f64,
    r_lq: f64,
    lq_ld: f64,
    ld_lq: f64,
    inv_ld: f64,
    inv_lq: f64,
}

impl Decay {
    fn new(p: &PlantParams, h: f64) -> Self {
        let sigma = 0.5 * p.r * (1.0 / p.ld + 1.0 / p.lq);
        Decay {
            sigma,
            delta: 0.5 * p.r * (1.0 / p.ld - 1.0 / p.lq),
            e: libm::exp(-sigma * h),
            em1: libm::expm1(-sigma * h),
            r_ld: p.r / p.ld,
            r_lq: p.r / p.lq,
            lq_ld: p.lq / p.ld,
            ld_lq: p.ld / p.lq,
            inv_ld: 1.0 / p.ld,
            inv_lq: 1.0 / p.lq,
        }
    }
}

impl Discretization {
    /// Closed form (module docs), `None` where `|y|` is too large for its short series.
    #[inline]
    fn closed_form(dec: &Decay, omega_e: f64, h: f64) -> Option<Self> {
        let y = (dec.delta * dec.delta - omega_e * omega_e) * h * h;
        if y.abs() > CLOSED_FORM_Y {
            return None;
        }
        // C − 1 = y/2! + y²/4! + …, S = 1 + y/3! + y²/5! + … (six terms each).
        let cm1 = y
            * 0.5
            * (1.0
                + y * INV[12]
                    * (1.0
                        + y * INV[30]
                            * (1.0 + y * INV[56] * (1.0 + y * INV[90] * (1.0 + y * INV[132])))));
        let s = 1.0
            + y * INV[6]
                * (1.0
                    + y * INV[20]
                        * (1.0
                            + y * INV[42]
                                * (1.0
                                    + y * INV[72] * (1.0 + y * INV[110] * (1.0 + y * INV[156])))));
        let c = 1.0 + cm1;
        let (n01, n10) = (omega_e * dec.lq_ld, -omega_e * dec.ld_lq);
        let ehs = dec.e * h * s;
        // e^{Ah} − I, diagonal as (e^{−σh} − 1) C + (C − 1) ∓ e^{−σh} h S δ.
        let base = dec.em1 * c + cm1;
        let d00 = base - ehs * dec.delta;
        let d11 = base + ehs * dec.delta;
        let (d01, d10) = (ehs * n01, ehs * n10);
        // A⁻¹ = adj(A)/det(A), A = [[−R/L_d, ω L_q/L_d], [−ω L_d/L_q, −R/L_q]].
        let (a00, a01, a10, a11) = (-dec.r_ld, n01, n10, -dec.r_lq);
        let inv_det = 1.0 / (a00 * a11 - a01 * a10);
        let (i00, i01, i10, i11) = (a11 * inv_det, -a01 * inv_det, -a10 * inv_det, a00 * inv_det);
        let (bd, bq) = (dec.inv_ld, dec.inv_lq);
        Some(Discretization {
            phi: [[1.0 + d00, d01], [d10, 1.0 + d11]],
            gamma: [
                [(i00 * d00 + i01 * d10) * bd, (i00 * d01 + i01 * d11) * bq],
                [(i10 * d00 + i11 * d10) * bd, (i10 * d01 + i11 * d11) * bq],
            ],
        })
    }

    /// Discretises eq. (30) for the plant `p` at electrical speed `omega_e` (rad/s) over
    /// `h` seconds (general method: Taylor series of `φ₁` with scaling and squaring).
    pub fn new(p: &PlantParams, omega_e: f64, h: f64) -> Self {
        let m: M2 = [
            [-p.r / p.ld * h, omega_e * p.lq / p.ld * h],
            [-omega_e * p.ld / p.lq * h, -p.r / p.lq * h],
        ];
        let norm = (m[0][0].abs() + m[1][0].abs()).max(m[0][1].abs() + m[1][1].abs());
        // Halve until the series converges fast; `squarings` is small for any sane step.
        let mut squarings = 0u32;
        let mut scale = 1.0;
        while norm * scale > SERIES_NORM && squarings < 60 {
            scale *= 0.5;
            squarings += 1;
        }
        let ms: M2 = [
            [m[0][0] * scale, m[0][1] * scale],
            [m[1][0] * scale, m[1][1] * scale],
        ];
        // Number of terms: the first omitted term ‖M‖^(n+1)/(n+2)! must be below SERIES_TOL.
        let x = norm * scale;
        let mut n = 1u32;
        let mut term = x / 2.0;
        while term > SERIES_TOL && n < 30 {
            n += 1;
            term *= x / f64::from(n + 1);
        }
        // Horner: φ₁ = I + M/2 (I + M/3 (… (I + M/(n+1)))).
        let mut p1 = I2;
        for k in (2..=n + 1).rev() {
            let mp = mul(&ms, &p1);
            let c = 1.0 / f64::from(k);
            p1 = [
                [1.0 + mp[0][0] * c, mp[0][1] * c],
                [mp[1][0] * c, 1.0 + mp[1][1] * c],
            ];
        }
        let mp = mul(&ms, &p1);
        let mut e = [[1.0 + mp[0][0], mp[0][1]], [mp[1][0], 1.0 + mp[1][1]]];
        // φ₁(2M) = φ₁(M) (I + e^M) / 2, e^{2M} = (e^M)².
        for _ in 0..squarings {
            let ipe = [[1.0 + e[0][0], e[0][1]], [e[1][0], 1.0 + e[1][1]]];
            let q = mul(&p1, &ipe);
            p1 = [
                [0.5 * q[0][0], 0.5 * q[0][1]],
                [0.5 * q[1][0], 0.5 * q[1][1]],
            ];
            e = mul(&e, &e);
        }
        let (bd, bq) = (h / p.ld, h / p.lq);
        Discretization {
            phi: e,
            gamma: [
                [p1[0][0] * bd, p1[0][1] * bq],
                [p1[1][0] * bd, p1[1][1] * bq],
            ],
        }
    }
}

/// The IPMSM plant: eq. (30) with the plant's (true) parameters and state.
#[derive(Clone, Debug)]
pub struct Ipmsm {
    params: PlantParams,
    dt: f64,
    decay: Decay,
    i: Dq,
    disc: Discretization,
    disc_omega: f64,
    /// Torque at the current `i`, N·m.
    torque: f64,
}

impl Ipmsm {
    /// A plant at rest with zero current, integrated with step `dt` (s).
    pub fn new(params: PlantParams, dt: f64) -> Self {
        Ipmsm {
            params,
            dt,
            decay: Decay::new(&params, dt),
            i: Dq::default(),
            disc: Discretization::new(&params, 0.0, dt),
            disc_omega: 0.0,
            torque: 0.0,
        }
    }

    /// The plant parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// True d-q currents now, A.
    #[inline]
    pub fn currents(&self) -> Dq {
        self.i
    }

    /// Sets the d-q currents, A (initial condition).
    pub fn set_currents(&mut self, i: Dq) {
        self.i = i;
        self.torque = self.params.torque(i);
    }

    /// Electromagnetic torque now, N·m.
    #[inline]
    pub fn torque(&self) -> f64 {
        self.torque
    }

    /// Advances one step with rotor-frame voltage `v` (V) and electrical speed `omega_e`
    /// (rad/s) held over it. Returns the step-average torque (trapezoidal, N·m).
    #[inline]
    pub fn step(&mut self, v: Dq, omega_e: f64) -> f64 {
        if omega_e.to_bits() != self.disc_omega.to_bits() {
            self.disc = Discretization::closed_form(&self.decay, omega_e, self.dt)
                .unwrap_or_else(|| Discretization::new(&self.params, omega_e, self.dt));
            self.disc_omega = omega_e;
        }
        let t0 = self.torque;
        let u = [v.d, v.q - omega_e * self.params.phi_m];
        let (f, g, x) = (&self.disc.phi, &self.disc.gamma, self.i);
        self.i = Dq {
            d: f[0][0] * x.d + f[0][1] * x.q + g[0][0] * u[0] + g[0][1] * u[1],
            q: f[1][0] * x.d + f[1][1] * x.q + g[1][0] * u[0] + g[1][1] * u[1],
        };
        self.torque = self.params.torque(self.i);
        0.5 * (t0 + self.torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ac6() -> PlantParams {
        PlantParams {
            r: 8.296e-3,
            ld: 0.174e-3,
            lq: 0.293e-3,
            phi_m: 71.115e-3,
            np: 4.0,
        }
    }

    fn rhs(p: &PlantParams, x: Dq, v: Dq, w: f64) -> Dq {
        Dq {
            d: (v.d - p.r * x.d + w * p.lq * x.q) / p.ld,
            q: (v.q - p.r * x.q - w * p.ld * x.d - w * p.phi_m) / p.lq,
        }
    }

    /// RK4 with 1000 sub-steps: its error (h⁴ ≈ 1e-20 relative) is far below the tolerance.
    fn rk4(p: &PlantParams, x0: Dq, v: Dq, w: f64, h: f64) -> Dq {
        let n = 1000;
        let s = h / n as f64;
        let mut x = x0;
        let add = |a: Dq, b: Dq, c: f64| Dq {
            d: a.d + b.d * c,
            q: a.q + b.q * c,
        };
        for _ in 0..n {
            let k1 = rhs(p, x, v, w);
            let k2 = rhs(p, add(x, k1, s / 2.0), v, w);
            let k3 = rhs(p, add(x, k2, s / 2.0), v, w);
            let k4 = rhs(p, add(x, k3, s), v, w);
            x = Dq {
                d: x.d + s / 6.0 * (k1.d + 2.0 * k2.d + 2.0 * k3.d + k4.d),
                q: x.q + s / 6.0 * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q),
            };
        }
        x
    }

    #[test]
    fn exact_step_matches_fine_rk4_with_and_without_squaring() {
        let lab = PlantParams {
            r: 2.0 / 3.0,
            ld: 0.17e-3,
            lq: 0.17e-3,
            phi_m: 1.25e-3,
            np: 4.0,
        };
        // (plant, speed, step): the last cases need scaling and squaring (‖A h‖ > 0.25).
        for (p, w, h) in [
            (ac6(), 520.0, 50e-6),
            (lab, 4000.0, 50e-6),
            (lab, 4000.0, 1e-3),
            (ac6(), -2000.0, 2e-3),
        ] {
            let mut m = Ipmsm::new(p, h);
            let x0 = Dq { d: -30.0, q: 80.0 };
            m.set_currents(x0);
            let v = Dq { d: -12.0, q: 40.0 };
            m.step(v, w);
            let want = rk4(&p, x0, v, w, h);
            let got = m.currents();
            let scale = 1.0 + want.d.abs().max(want.q.abs());
            assert!(
                (got.d - want.d).abs() < 1e-9 * scale && (got.q - want.q).abs() < 1e-9 * scale,
                "w={w} h={h}: {got:?} vs {want:?}"
            );
        }
    }

    #[test]
    fn closed_form_equals_the_series() {
        let lab = PlantParams {
            r: 2.0 / 3.0,
            ld: 0.17e-3,
            lq: 0.17e-3,
            phi_m: 1.25e-3,
            np: 4.0,
        };
        let h = 50e-6;
        for (p, w) in [
            (ac6(), 0.0),
            (ac6(), 520.0),
            (ac6(), -3900.0),
            (lab, 0.0),
            (lab, 3000.0),
        ] {
            let dec = Decay::new(&p, h);
            let cf = Discretization::closed_form(&dec, w, h).unwrap();
            let se = Discretization::new(&p, w, h);
            for r in 0..2 {
                for c in 0..2 {
                    let (a, b) = (cf.phi[r][c], se.phi[r][c]);
                    assert!((a - b).abs() < 1e-14, "phi w={w}: {a} vs {b}");
                    let (a, b) = (cf.gamma[r][c], se.gamma[r][c]);
                    assert!(
                        (a - b).abs() < 1e-12 * se.gamma[r][r].abs(),
                        "gamma w={w}: {a} vs {b}"
                    );
                }
            }
        }
        // Out of its range it declines (the step falls back to the series).
        assert!(Discretization::closed_form(&Decay::new(&ac6(), 1e-3), 4000.0, 1e-3).is_none());
    }

    #[test]
    fn steady_state_satisfies_eq_30() {
        // Apply the steady voltage of eq. (30) for a current; the plant must converge to it.
        let p = ac6();
        let w = 4.0 * 100.0;
        let target = Dq {
            d: -100.0,
            q: 250.0,
        };
        let v = p.steady_voltage(target, w);
        let mut m = Ipmsm::new(p, 50e-6);
        for _ in 0..40_000 {
            m.step(v, w); // 2 s = 57 slowest time constants L_q/R
        }
        let i = m.currents();
        assert!(
            (i.d - target.d).abs() < 1e-6 && (i.q - target.q).abs() < 1e-6,
            "{i:?}"
        );
        let t = p.torque(i);
        let hand = 1.5 * 4.0 * (71.115e-3 * 250.0 + (0.174e-3 - 0.293e-3) * -100.0 * 250.0);
        assert!((t - hand).abs() < 1e-6, "{t} vs {hand}");
    }
}
