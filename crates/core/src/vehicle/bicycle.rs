//! The linear bicycle (single-track) model of eq. (20), run as an open-loop estimator of the
//! lateral speed and yaw rate from the steering angle and the longitudinal speed.

use super::params::VehicleModelParams;

/// State of eq. (20): lateral speed `v_y,est` (m/s) and yaw rate `ψ̇_est` (rad/s).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Bicycle {
    /// Estimated lateral speed, m/s.
    pub vy: f64,
    /// Estimated yaw rate, rad/s.
    pub yaw_rate: f64,
}

/// The continuous system of eq. (20) at one speed: `ẋ = A x + B δ`, `x = [v_y, ψ̇]`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Linear {
    a: [[f64; 2]; 2],
    b: [f64; 2],
}

/// The speed-independent factors of eq. (20), computed once per parameter set, so that the
/// system at a new speed costs one division:
/// `A = [[−(C_f+C_r)/m, (−C_f l_f + C_r l_r)/m], [−(C_f l_f − C_r l_r)/I_z,
/// −(C_f l_f² + C_r l_r²)/I_z]] / v − [[0, v], [0, 0]]`, `B = [C_f/m, l_f C_f/I_z]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BicycleCoefficients {
    /// `A v + [[0, v²], [0, 0]]`: the entries of `A` times the speed (m/s², m/s, 1/s, 1/s per
    /// m/s as applicable).
    a_v: [[f64; 2]; 2],
    b: [f64; 2],
}

impl BicycleCoefficients {
    /// The factors for the parameters `p` (axle cornering stiffnesses `F_y = C_α α`).
    pub fn new(p: &VehicleModelParams) -> Self {
        let (cf, cr, m, iz, lf, lr) = (p.c_alpha_f, p.c_alpha_r, p.mass, p.i_z, p.lf, p.lr);
        BicycleCoefficients {
            a_v: [
                [-(cf + cr) / m, (-cf * lf + cr * lr) / m],
                [
                    -(cf * lf - cr * lr) / iz,
                    -(cf * lf * lf + cr * lr * lr) / iz,
                ],
            ],
            b: [cf / m, lf * cf / iz],
        }
    }

    /// Eq. (20) at speed `vx` (> 0, m/s).
    #[inline]
    fn at(&self, vx: f64) -> Linear {
        let inv = 1.0 / vx;
        let [[a11, a12], [a21, a22]] = self.a_v;
        Linear {
            a: [[a11 * inv, a12 * inv - vx], [a21 * inv, a22 * inv]],
            b: self.b,
        }
    }
}

impl Linear {
    #[inline]
    fn rates(&self, x: [f64; 2], steer: f64) -> [f64; 2] {
        let [[a11, a12], [a21, a22]] = self.a;
        let [b1, b2] = self.b;
        [
            a11 * x[0] + a12 * x[1] + b1 * steer,
            a21 * x[0] + a22 * x[1] + b2 * steer,
        ]
    }
}

impl Bicycle {
    /// `[v̇_y,est, ψ̈_est]` of eq. (20) at the current state, speed `vx` (> 0, m/s) and steering
    /// angle `steer` (rad).
    pub fn rates(&self, p: &VehicleModelParams, vx: f64, steer: f64) -> [f64; 2] {
        BicycleCoefficients::new(p)
            .at(vx)
            .rates([self.vy, self.yaw_rate], steer)
    }

    /// Advances eq. (20) by `dt` with the trapezoidal rule (Tustin), A-stable at every speed and
    /// step: `x⁺ = (I − h A)⁻¹ [(I + h A) x + h B (δ + δ⁺)]`, `h = dt/2`, with `A` frozen at
    /// the current `vx` (> 0, m/s). `steer_prev`, `steer` are δ at the start and end of the
    /// step (rad). Returns the rates at the new state.
    pub fn step(
        &mut self,
        p: &VehicleModelParams,
        vx: f64,
        steer_prev: f64,
        steer: f64,
        dt: f64,
    ) -> [f64; 2] {
        self.step_with(&BicycleCoefficients::new(p), vx, steer_prev, steer, dt)
    }

    /// [`Bicycle::step`] with the factors of eq. (20) computed beforehand.
    #[inline]
    pub fn step_with(
        &mut self,
        c: &BicycleCoefficients,
        vx: f64,
        steer_prev: f64,
        steer: f64,
        dt: f64,
    ) -> [f64; 2] {
        let sys = c.at(vx);
        let h = 0.5 * dt;
        let [[a11, a12], [a21, a22]] = sys.a;
        let x = [self.vy, self.yaw_rate];
        let f = sys.rates(x, 0.5 * (steer_prev + steer));
        // With Δ = x⁺ − x the rule reads (I − h A) Δ = 2 h (A x + B (δ + δ⁺)/2) = 2 h f.
        let (r1, r2) = (2.0 * h * f[0], 2.0 * h * f[1]);
        let (m11, m12, m21, m22) = (1.0 - h * a11, -h * a12, -h * a21, 1.0 - h * a22);
        let det = m11 * m22 - m12 * m21;
        if det.is_finite() && libm::fabs(det) > 1e-12 {
            let inv = 1.0 / det;
            let d0 = (m22 * r1 - m12 * r2) * inv;
            let d1 = (m11 * r2 - m21 * r1) * inv;
            if d0.is_finite() && d1.is_finite() {
                self.vy += d0;
                self.yaw_rate += d1;
            }
        }
        sys.rates([self.vy, self.yaw_rate], steer)
    }

    /// The steady state of eq. (20) for constant `vx` (> 0) and `steer`: `x = −A⁻¹ B δ`.
    pub fn steady_state(p: &VehicleModelParams, vx: f64, steer: f64) -> Bicycle {
        let sys = BicycleCoefficients::new(p).at(vx);
        let [[a11, a12], [a21, a22]] = sys.a;
        let det = a11 * a22 - a12 * a21;
        let (b1, b2) = (sys.b[0] * steer, sys.b[1] * steer);
        if !(det.is_finite() && libm::fabs(det) > 1e-12) {
            return Bicycle::default();
        }
        Bicycle {
            vy: -(a22 * b1 - a12 * b2) / det,
            yaw_rate: -(a11 * b2 - a21 * b1) / det,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn steady_yaw_rate_matches_the_understeer_gradient() {
        // Textbook steady state (Rajamani, Vehicle Dynamics and Control, eq. 3.22 with per-axle
        // stiffnesses): ψ̇ = v δ / (l + K v²), K = m (l_r C_r − l_f C_f) / (l C_f C_r).
        let p = VehicleModelParams::default();
        let (v, d) = (20.0, 0.02);
        let l = p.wheelbase();
        let k =
            p.mass * (p.lr * p.c_alpha_r - p.lf * p.c_alpha_f) / (l * p.c_alpha_f * p.c_alpha_r);
        let ss = Bicycle::steady_state(&p, v, d);
        assert_relative_eq!(ss.yaw_rate, v * d / (l + k * v * v), max_relative = 1e-9);
        // Integration converges to it.
        let mut b = Bicycle::default();
        for _ in 0..5000 {
            b.step(&p, v, d, d, 1e-3);
        }
        assert_relative_eq!(b.yaw_rate, ss.yaw_rate, max_relative = 1e-6);
        assert_relative_eq!(b.vy, ss.vy, max_relative = 1e-6);
        let r = b.rates(&p, v, d);
        assert!(r[0].abs() < 1e-6 && r[1].abs() < 1e-6);
    }

    #[test]
    fn a_long_step_at_low_speed_stays_stable() {
        let p = VehicleModelParams::default();
        let mut b = Bicycle::default();
        for _ in 0..100 {
            b.step(&p, 0.5, 0.1, 0.1, 0.05);
        }
        let ss = Bicycle::steady_state(&p, 0.5, 0.1);
        assert_relative_eq!(b.yaw_rate, ss.yaw_rate, max_relative = 1e-6);
    }
}
