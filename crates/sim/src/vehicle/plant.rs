//! The vehicle plant: planar rigid body (`v_x`, `v_y`, yaw rate, position, heading), four wheel
//! spin degrees of freedom, first-order transient tire slip, Pacejka forces and
//! suspension-lagged load transfer.
//!
//! Equations (ISO 8855 body axes, wheel `i` at `(x_i, y_i)` = `(l_f, ±t_f/2)`, `(-l_r, ±t_r/2)`,
//! steered by `δ_i`, wheel-frame forces `F_xi`, `F_yi`):
//! - body: `m (v̇_x - r v_y) = Σ (F_xi cos δ_i - F_yi sin δ_i) - ½ ρ C_d A v_x |v_x|`,
//!   `m (v̇_y + r v_x) = Σ (F_xi sin δ_i + F_yi cos δ_i)`,
//!   `I_z ṙ = Σ x_i (F_xi sin δ_i + F_yi cos δ_i) - y_i (F_xi cos δ_i - F_yi sin δ_i)`;
//! - wheels: `J ω̇_i = T_i - r_e F_xi - M_rr,i`, `J` = wheel + motor rotor inertia;
//! - rolling resistance: `M_rr = (f_0 + f_1 |ω r_e|) F_z r_e s(ω r_e / v_fade)` with
//!   `s(x) = x/√(1+x²)`, smooth and zero at standstill, so it stops a wheel but never turns it;
//! - transient slip (Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., sec. 7.2, first-order
//!   relaxation model): `σ_κ κ̇' + |V_cx| κ' = Ω r_e - V_cx`, `σ_α α̇' + |V_cx| α' = -V_cy`.
//!   `σ κ'` is the tread deflection: at standstill the tire is a spring of stiffness `K/σ`
//!   instead of a singular slip, which is what makes the model valid down to zero speed;
//! - carcass damping in parallel with that spring (the role of MF-Tyre's low-speed damping,
//!   Pacejka sec. 8, but without changing steady-state slip): the Magic Formula is evaluated at
//!   `κ_eff = κ' + (d_x/K_x) σ_κ κ̇'`, `α_eff = α' + (d_y/K_y) σ_α α̇'`, with both dampings
//!   faded out as `½ (1 + cos(π |V_cx| / V_low))` below `V_low` and zero above, as MF-Tyre does
//!   with its low-speed damping: kept on at speed, the term `-d |V_cx| α'` would exceed `K α'`
//!   above `K/d` and reverse the tire's response to its own slip (the straight-running
//!   instability found at 130 km/h, regression test `straight_cruise_at_130_kmh_stays_straight`);
//! - front lateral-force compliance steer: `δ_i = δ - e_f F_yi`;
//! - wheel loads from [`LoadTransfer`].
//!
//! Integrator: semi-implicit Euler with one force evaluation per sub-step. Velocities
//! (body, wheels, suspension modes) are advanced with the forces of the sub-step's start and
//! positions/angles with the new velocities (symplectic Euler, no artificial damping of the
//! lightly damped wheel and suspension modes); the relaxation equations, whose rate `|V_cx|/σ`
//! reaches 200 1/s at 150 km/h, are advanced linearly implicitly (backward Euler, exact for
//! their linear form, unconditionally stable). A second-order method would double the costly
//! Magic Formula evaluations for no gain at the 0.2 ms step, which is far below the fastest time
//! constant left explicit (the wheel/tire torsional mode, `1/ω_n` about 5 ms, damped at about
//! 4 ms). `step` sub-divides a step longer than the stability bound computed from the
//! parameters (1.8 ms for the E-class preset). Steady states are those of the continuous model
//! exactly (the discrete fixed points coincide). The accelerations that set the load transfer are those of the previous sub-step
//! (one sub-step lag, 0.2 ms, breaks the algebraic loop), as is the compliance steer.

use super::load_transfer::LoadTransfer;
use super::params::{ParamError, VehicleParams};
use super::tire::MagicFormula;

/// Transient longitudinal slip is held within ±`KAPPA_MAX`: the tread cannot deflect further
/// than it would at full sliding (the force is past its peak long before).
const KAPPA_MAX: f64 = 1.5;
/// Transient slip-angle tangent is held within ±`ALPHA_MAX` (about 56°).
const ALPHA_MAX: f64 = 1.5;
/// Largest sub-step count per `step` (a step of 1 s at a 1 ms bound).
const MAX_SUBSTEPS: usize = 1000;
/// Highest speed the step-size bound is sized for (m/s), a margin over the 150 km/h target.
const SPEED_BOUND: f64 = 60.0;

/// The plant's state after a step. Angles in rad, speeds in m/s and rad/s, forces in N.
///
/// Wheel arrays are in the order FL, FR, RL, RR. `ax`, `ay`, `kappa`, `alpha`, `fx`, `fy` and
/// `fz` are the values the last sub-step's forces were computed from (its start), the others
/// are the state at its end.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VehicleState {
    /// Longitudinal velocity of the CG in the body frame (m/s).
    pub vx: f64,
    /// Lateral velocity of the CG in the body frame (m/s).
    pub vy: f64,
    /// Yaw rate, positive counter-clockwise seen from above (rad/s).
    pub yaw_rate: f64,
    /// Longitudinal acceleration an IMU at the CG senses on a flat road,
    /// `v̇_x - r v_y` (m/s²).
    pub ax: f64,
    /// Lateral acceleration an IMU at the CG senses on a flat road, `v̇_y + r v_x` (m/s²).
    pub ay: f64,
    /// Position of the CG in the earth frame (m), x along the initial heading.
    pub x: f64,
    /// Position of the CG in the earth frame (m), y to the initial left.
    pub y: f64,
    /// Heading (rad), not wrapped.
    pub psi: f64,
    /// Wheel spin speeds (rad/s).
    pub omega: [f64; 4],
    /// Longitudinal slips fed to the Magic Formula: transient slip plus carcass-damping term (-).
    pub kappa: [f64; 4],
    /// Slip angles (tangent) fed to the Magic Formula: transient plus carcass-damping term (-).
    pub alpha: [f64; 4],
    /// Longitudinal tire forces in the wheel frame (N).
    pub fx: [f64; 4],
    /// Lateral tire forces in the wheel frame (N).
    pub fy: [f64; 4],
    /// Vertical wheel loads (N).
    pub fz: [f64; 4],
    /// Hub torques applied in the last step (N·m).
    pub wheel_torque: [f64; 4],
}

/// The vehicle plant of the test bench. See the module documentation for the model.
#[derive(Clone, Debug)]
pub struct VehiclePlant {
    params: VehicleParams,
    tire: MagicFormula,
    load: LoadTransfer,
    mu: f64,
    state: VehicleState,
    /// Transient slips `κ'`, `α'` (the relaxation states).
    slip_long: [f64; 4],
    slip_lat: [f64; 4],
    pos_x: [f64; 4],
    pos_y: [f64; 4],
    inv_mass: f64,
    inv_yaw_inertia: f64,
    inv_spin_inertia: f64,
    drag_factor: f64,
    max_substep: f64,
}

/// Wheel-centre velocity in the wheel frame: (along the wheel heading, to its left).
#[inline]
fn wheel_velocity(vx: f64, vy: f64, r: f64, px: f64, py: f64, (s, c): (f64, f64)) -> (f64, f64) {
    let vxw = vx - r * py;
    let vyw = vy + r * px;
    (c * vxw + s * vyw, c * vyw - s * vxw)
}

/// Share (0..1) of the carcass damping left at wheel speed `speed` (m/s, not negative):
/// `½ (1 + cos(π speed / fade_speed))` below `fade_speed`, 0 above.
#[inline]
fn damping_fade(speed: f64, fade_speed: f64) -> f64 {
    if speed >= fade_speed {
        0.0
    } else {
        0.5 * (1.0 + (core::f64::consts::PI * speed / fade_speed).cos())
    }
}

impl VehiclePlant {
    /// A plant at speed `vx0` (m/s) driving straight on a road of peak friction `mu`: wheels
    /// rolling freely at `vx0 / r_e`, loads at static equilibrium, `v_y` = yaw rate = 0, at the
    /// origin heading along x. `rotor_inertia` (kg·m²) is the in-wheel motor's rotor, added to
    /// each wheel's spin inertia.
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming the field when `params` fail [`VehicleParams::validate`], or
    /// `mu` outside [0, 3], `vx0` not finite or above 60 m/s in magnitude, `rotor_inertia`
    /// negative or not finite.
    pub fn new(
        params: &VehicleParams,
        mu: f64,
        vx0: f64,
        rotor_inertia: f64,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        let bad = |field, value, reason| {
            Err(ParamError {
                field,
                value,
                reason,
            })
        };
        if !(mu.is_finite() && (0.0..=3.0).contains(&mu)) {
            return bad("mu", mu, "must lie in [0, 3]");
        }
        if !(vx0.is_finite() && vx0.abs() <= SPEED_BOUND) {
            return bad("vx0", vx0, "must be finite and at most 60 m/s in magnitude");
        }
        if !(rotor_inertia.is_finite() && rotor_inertia >= 0.0) {
            return bad(
                "rotor_inertia",
                rotor_inertia,
                "must be finite and not negative",
            );
        }
        let p = params;
        let (hf, hr) = (0.5 * p.track_front, 0.5 * p.track_rear);
        let spin_inertia = p.wheel_inertia + rotor_inertia;
        let load = LoadTransfer::new(p);
        let omega0 = vx0 / p.wheel_radius;
        let state = VehicleState {
            vx: vx0,
            omega: [omega0; 4],
            fz: p.static_wheel_loads(),
            ..VehicleState::default()
        };
        let mut plant = VehiclePlant {
            params: p.clone(),
            tire: p.tire(),
            load,
            mu,
            state,
            slip_long: [0.0; 4],
            slip_lat: [0.0; 4],
            pos_x: [p.lf, p.lf, -p.lr, -p.lr],
            pos_y: [hf, -hf, hr, -hr],
            inv_mass: 1.0 / p.mass,
            inv_yaw_inertia: 1.0 / p.yaw_inertia,
            inv_spin_inertia: 1.0 / spin_inertia,
            drag_factor: 0.5 * p.air_density * p.drag_coefficient * p.frontal_area,
            max_substep: 0.0,
        };
        plant.max_substep = plant.stable_substep(spin_inertia);
        Ok(plant)
    }

    /// Step-size bound (s) from the fastest explicitly integrated rates at twice the largest
    /// static load: the wheel/tire torsional mode `√(K_x r²/(σ_κ J))`, the damping rates of
    /// carcass and rolling resistance on the wheel, the lateral carcass spring and damper on
    /// the body, and the suspension modes. The factor 0.8 keeps `h λ` well inside the
    /// symplectic-Euler stability limit of 2.
    fn stable_substep(&self, spin_inertia: f64) -> f64 {
        let p = &self.params;
        let fz_hi = 2.0 * self.state.fz.iter().fold(0.0_f64, |a, &b| a.max(b));
        let r2 = p.wheel_radius * p.wheel_radius;
        let kx = self.tire.slip_stiffness(fz_hi);
        let ky = self.tire.cornering_stiffness(fz_hi);
        let torsion = (kx * r2 / (p.tire_relaxation_long * spin_inertia)).sqrt();
        let f_rr = p.rolling_resistance + p.rolling_resistance_speed * SPEED_BOUND;
        let wheel_damping = (p.tire_damping_long * r2
            + f_rr * fz_hi * r2 / p.rolling_resistance_fade_speed)
            / spin_inertia;
        let arm2 = p.lf.max(p.lr).powi(2) + 0.25 * p.track_front.max(p.track_rear).powi(2);
        let body_mass = p.mass.min(p.yaw_inertia / arm2);
        let lateral_spring = (4.0 * ky / (p.tire_relaxation_lat * body_mass)).sqrt();
        let lateral_damping = 4.0 * p.tire_damping_lat / body_mass;
        let rate = torsion
            .max(wheel_damping)
            .max(lateral_spring)
            .max(lateral_damping)
            .max(self.load.max_rate());
        0.8 / rate
    }

    /// Advances the plant by `dt` (s) under hub torques `wheel_torque` (N·m, FL, FR, RL, RR,
    /// positive driving forward) and front-wheel steering angle `steer` (rad, positive left).
    /// Sub-steps internally when `dt` exceeds the stability bound. A non-positive or non-finite
    /// `dt` leaves the plant unchanged; a non-finite torque or steering angle is taken as zero,
    /// so the state stays finite whatever the inputs.
    pub fn step(&mut self, dt: f64, wheel_torque: [f64; 4], steer: f64) {
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        let torque = wheel_torque.map(|t| if t.is_finite() { t } else { 0.0 });
        let steer = if steer.is_finite() { steer } else { 0.0 };
        let n = if dt <= self.max_substep {
            1
        } else {
            ((dt / self.max_substep).ceil() as usize).clamp(1, MAX_SUBSTEPS)
        };
        let h = dt / n as f64;
        for _ in 0..n {
            self.substep(h, &torque, steer);
        }
        self.state.wheel_torque = torque;
    }

    /// One semi-implicit Euler sub-step of length `h` (module documentation).
    fn substep(&mut self, h: f64, torque: &[f64; 4], steer: f64) {
        let p = &self.params;
        let s = &mut self.state;
        let r_e = p.wheel_radius;
        let front_steer = |fy: f64| (steer - p.compliance_steer_front * fy).sin_cos();
        let trig = [
            front_steer(s.fy[0]),
            front_steer(s.fy[1]),
            (0.0, 1.0),
            (0.0, 1.0),
        ];
        let fz = self.load.loads(s.ax, s.ay);
        let (mut sum_x, mut sum_y, mut yaw_moment) = (0.0, 0.0, 0.0);
        let mut fx = [0.0; 4];
        let mut fy = [0.0; 4];
        let mut kappa = [0.0; 4];
        let mut alpha = [0.0; 4];
        let mut omega_dot = [0.0; 4];
        for i in 0..4 {
            let (v_long, v_lat) = wheel_velocity(
                s.vx,
                s.vy,
                s.yaw_rate,
                self.pos_x[i],
                self.pos_y[i],
                trig[i],
            );
            let loaded = self.tire.at_load(fz[i], self.mu);
            let speed = v_long.abs();
            let rim = s.omega[i] * r_e;
            // Deflection rates σ κ̇', σ α̇' (m/s) of the relaxation equations.
            let mut defl_long = rim - v_long - speed * self.slip_long[i];
            let mut defl_lat = -v_lat - speed * self.slip_lat[i];
            // A tread held at its deflection limit is sliding: it deflects no further.
            if self.slip_long[i].abs() >= KAPPA_MAX && defl_long * self.slip_long[i] > 0.0 {
                defl_long = 0.0;
            }
            if self.slip_lat[i].abs() >= ALPHA_MAX && defl_lat * self.slip_lat[i] > 0.0 {
                defl_lat = 0.0;
            }
            let fade = damping_fade(speed, p.tire_damping_fade_speed);
            kappa[i] = self.slip_long[i];
            if loaded.kx > 0.0 {
                kappa[i] += fade * p.tire_damping_long / loaded.kx * defl_long;
            }
            alpha[i] = self.slip_lat[i];
            if loaded.ky > 0.0 {
                alpha[i] += fade * p.tire_damping_lat / loaded.ky * defl_lat;
            }
            (fx[i], fy[i]) = self.tire.combined_loaded(&loaded, kappa[i], alpha[i]);
            let x = rim / p.rolling_resistance_fade_speed;
            let f_rr = p.rolling_resistance + p.rolling_resistance_speed * rim.abs();
            let m_rr = f_rr * fz[i] * r_e * x / (1.0 + x * x).sqrt();
            omega_dot[i] = (torque[i] - r_e * fx[i] - m_rr) * self.inv_spin_inertia;
            let (sd, cd) = trig[i];
            let body_x = fx[i] * cd - fy[i] * sd;
            let body_y = fx[i] * sd + fy[i] * cd;
            sum_x += body_x;
            sum_y += body_y;
            yaw_moment += self.pos_x[i] * body_y - self.pos_y[i] * body_x;
        }
        let drag = self.drag_factor * s.vx * s.vx.abs();
        let ax = (sum_x - drag) * self.inv_mass;
        let ay = sum_y * self.inv_mass;
        let yaw_acc = yaw_moment * self.inv_yaw_inertia;

        let (vx, vy, r) = (s.vx, s.vy, s.yaw_rate);
        s.vx = vx + h * (ax + r * vy);
        s.vy = vy + h * (ay - r * vx);
        s.yaw_rate = r + h * yaw_acc;
        s.psi += h * s.yaw_rate;
        let (sp, cp) = s.psi.sin_cos();
        s.x += h * (s.vx * cp - s.vy * sp);
        s.y += h * (s.vx * sp + s.vy * cp);
        for i in 0..4 {
            s.omega[i] += h * omega_dot[i];
            let (v_long, v_lat) = wheel_velocity(
                s.vx,
                s.vy,
                s.yaw_rate,
                self.pos_x[i],
                self.pos_y[i],
                trig[i],
            );
            let speed = v_long.abs();
            let k = self.slip_long[i] + h * (s.omega[i] * r_e - v_long) / p.tire_relaxation_long;
            self.slip_long[i] =
                (k / (1.0 + h * speed / p.tire_relaxation_long)).clamp(-KAPPA_MAX, KAPPA_MAX);
            let a = self.slip_lat[i] - h * v_lat / p.tire_relaxation_lat;
            self.slip_lat[i] =
                (a / (1.0 + h * speed / p.tire_relaxation_lat)).clamp(-ALPHA_MAX, ALPHA_MAX);
        }
        self.load.advance(h, ax, ay, drag);
        s.ax = ax;
        s.ay = ay;
        s.fx = fx;
        s.fy = fy;
        s.fz = fz;
        s.kappa = kappa;
        s.alpha = alpha;
    }

    /// The state after the last step.
    #[inline]
    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// The parameters the plant was built from.
    #[inline]
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// Road peak friction coefficient.
    #[inline]
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// The internal sub-step bound (s): `step(dt)` with `dt` above it sub-steps.
    #[inline]
    pub fn max_substep(&self) -> f64 {
        self.max_substep
    }

    /// Total spin inertia of one wheel, tire to rotor (kg·m²).
    #[inline]
    pub fn spin_inertia(&self) -> f64 {
        1.0 / self.inv_spin_inertia
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::{self, PresetKind};
    use crate::vehicle::params::GRAVITY;

    /// Rotor inertia of an in-wheel motor of the 100 kW class (kg·m²), for the tests only.
    const ROTOR: f64 = 0.1;

    fn params() -> VehicleParams {
        preset::load(PresetKind::Vehicle, "e-class-sedan").unwrap()
    }

    fn plant(mu: f64, vx0: f64) -> VehiclePlant {
        VehiclePlant::new(&params(), mu, vx0, ROTOR).unwrap()
    }

    fn finite(s: &VehicleState) -> bool {
        let scalars = [s.vx, s.vy, s.yaw_rate, s.ax, s.ay, s.x, s.y, s.psi];
        scalars.iter().all(|v| v.is_finite())
            && [s.omega, s.kappa, s.alpha, s.fx, s.fy, s.fz]
                .iter()
                .flatten()
                .all(|v| v.is_finite())
    }

    /// Drag plus rolling resistance (N) at speed `v` on a straight road, wheels at `ω r = v`.
    fn resistance(p: &VehicleParams, v: f64) -> f64 {
        0.5 * p.air_density * p.drag_coefficient * p.frontal_area * v * v
            + (p.rolling_resistance + p.rolling_resistance_speed * v) * p.mass * GRAVITY
    }

    /// Equal hub torque (N·m) that balances the resistance at speed `v`.
    fn cruise_torque(p: &VehicleParams, v: f64) -> f64 {
        resistance(p, v) * p.wheel_radius / 4.0
    }

    fn run(pl: &mut VehiclePlant, dt: f64, t_end: f64, torque: f64, steer: f64) {
        let n = (t_end / dt).round() as usize;
        for _ in 0..n {
            pl.step(dt, [torque; 4], steer);
        }
    }

    #[test]
    fn cruise_at_100_kmh_holds_speed_with_the_balancing_torque() {
        let p = params();
        let v = 100.0 / 3.6;
        let t = cruise_torque(&p, v);
        let mut pl = plant(1.0, v);
        run(&mut pl, 2e-4, 2.0, t, 0.0);
        let s = pl.state();
        // Without torque the car would lose resistance/m_eq * 2 s, about 0.5 m/s; the balance
        // must hold to 1/250 of that (residual: the torque that spins the wheels up to the
        // driving slip, and f1 * slip).
        assert!((s.vx - v).abs() < 2e-3, "vx = {}", s.vx);
        assert!(s.ax.abs() < 2e-3, "ax = {}", s.ax);
        assert!(s.vy == 0.0 && s.yaw_rate == 0.0 && s.y == 0.0);
        assert!((s.x - 2.0 * v).abs() < 0.01);
        // Driving slip: F_x / K_x of the order of 1e-3.
        for i in 0..4 {
            assert!(s.kappa[i] > 0.0 && s.kappa[i] < 2e-3, "{:?}", s.kappa);
        }
    }

    #[test]
    fn torque_step_accelerates_as_newton_says() {
        let p = params();
        let v0 = 20.0;
        let torque = 400.0;
        let mut pl = plant(1.0, v0);
        run(&mut pl, 2e-4, 0.3, torque, 0.0);
        let (t0, v_a) = (0.3, pl.state().vx);
        run(&mut pl, 2e-4, 0.2, torque, 0.0);
        let v_b = pl.state().vx;
        let measured = (v_b - v_a) / 0.2;
        let v_mid = 0.5 * (v_a + v_b);
        let r = p.wheel_radius;
        let m_eq = p.mass + 4.0 * pl.spin_inertia() / (r * r);
        let expected = (4.0 * torque / r - resistance(&p, v_mid)) / m_eq;
        assert!(
            (measured / expected - 1.0).abs() < 0.02,
            "t0 {t0}: measured {measured}, expected {expected}"
        );
        // The IMU sees the same acceleration minus the wheels' share of the inertia.
        let imu = pl.state().ax;
        assert!((imu / expected - 1.0).abs() < 0.02, "imu {imu}");
    }

    #[test]
    fn steady_cornering_matches_the_linear_single_track_model() {
        let p = params();
        let v = 20.0;
        let k_us = p.understeer_gradient();
        let l = p.wheelbase();
        let ay_target = 1.5;
        let steer = ay_target * (l + k_us * v * v) / (v * v);
        let mut pl = plant(1.0, v);
        let t_ff = cruise_torque(&p, v);
        for _ in 0..(4.0 / 2e-4) as usize {
            let torque = t_ff + 200.0 * (v - pl.state().vx);
            pl.step(2e-4, [torque; 4], steer);
        }
        let s = *pl.state();
        let r_model = s.vx * steer / (l + k_us * s.vx * s.vx);
        assert!(
            (s.yaw_rate / r_model - 1.0).abs() < 0.03,
            "yaw rate {} vs bicycle {}",
            s.yaw_rate,
            r_model
        );
        assert!(
            (s.ay / (s.vx * s.yaw_rate) - 1.0).abs() < 0.01,
            "ay {}",
            s.ay
        );
        assert!((s.ay / ay_target - 1.0).abs() < 0.05, "ay {}", s.ay);
        // Left turn: the right (outer) wheels carry more load.
        assert!(s.fz[1] > s.fz[0] && s.fz[3] > s.fz[2]);
    }

    #[test]
    fn standstill_without_torque_stays_exactly_at_rest() {
        let mut pl = plant(1.0, 0.0);
        run(&mut pl, 2e-4, 1.0, 0.0, 0.1);
        let s = pl.state();
        assert!(finite(s));
        assert_eq!(
            (s.vx, s.vy, s.yaw_rate, s.x, s.y),
            (0.0, 0.0, 0.0, 0.0, 0.0)
        );
        assert_eq!(s.omega, [0.0; 4]);
        let sum: f64 = s.fz.iter().sum();
        assert!((sum - params().mass * GRAVITY).abs() < 1e-6);
    }

    #[test]
    fn standstill_start_moves_off_smoothly() {
        let p = params();
        let torque = 300.0;
        let mut pl = plant(1.0, 0.0);
        let dt = 2e-4;
        let mut last_vx = 0.0;
        for k in 0..(1.0 / dt) as usize {
            pl.step(dt, [torque; 4], 0.0);
            let s = pl.state();
            assert!(finite(s));
            assert!(s.vx >= last_vx, "speed must not fall at step {k}: {}", s.vx);
            assert!(s.ax >= 0.0, "no chatter: ax {} at step {k}", s.ax);
            last_vx = s.vx;
        }
        let r = p.wheel_radius;
        let m_eq = p.mass + 4.0 * pl.spin_inertia() / (r * r);
        let expected = (4.0 * torque / r - resistance(&p, last_vx)) / m_eq;
        let imu_expected = expected;
        assert!(
            (pl.state().ax / imu_expected - 1.0).abs() < 0.03,
            "{}",
            pl.state().ax
        );
    }

    #[test]
    fn coasting_car_stops_and_does_not_roll_back() {
        // At 1 ms, the slowest rate the run loop may use.
        let mut pl = plant(1.0, 10.0 / 3.6);
        let dt = 1e-3;
        let mut min_vx = f64::INFINITY;
        let mut min_omega = f64::INFINITY;
        for _ in 0..(60.0 / dt) as usize {
            pl.step(dt, [0.0; 4], 0.0);
            min_vx = min_vx.min(pl.state().vx);
            min_omega = pl.state().omega.iter().fold(min_omega, |a, &b| a.min(b));
        }
        let s = pl.state();
        assert!(finite(s));
        assert!(s.vx.abs() < 1e-4, "stopped: vx {}", s.vx);
        assert!(min_vx > -1e-6, "rolled back: {min_vx}");
        assert!(min_omega > -1e-6, "wheel turned back: {min_omega}");
    }

    #[test]
    fn cruise_at_150_kmh_is_finite_and_physical() {
        let p = params();
        let v = 150.0 / 3.6;
        let mut pl = plant(1.0, v);
        run(&mut pl, 2e-4, 1.0, cruise_torque(&p, v), 0.0);
        let s = pl.state();
        assert!(finite(s));
        assert!((s.vx - v).abs() < 5e-3, "{}", s.vx);
        for i in 0..4 {
            assert!((s.omega[i] * p.wheel_radius / v - 1.0).abs() < 5e-3);
            assert!(s.fz[i] > 0.8 * p.static_wheel_loads()[i]);
        }
        // Drag pitches the nose up a little: rear loads rise by D h_s / L.
        let drag = 0.5 * p.air_density * p.drag_coefficient * p.frontal_area * v * v;
        let rise = s.fz[2] + s.fz[3] - 2.0 * p.static_wheel_loads()[2];
        assert!(
            rise > 0.0 && rise < 1.2 * drag * p.cg_height / p.wheelbase(),
            "{rise}"
        );
    }

    /// Regression: with the carcass damping kept on at speed, a short left/right torque
    /// difference at 130 km/h left the front tires at a 3° slip angle and a_y 2.5 m/s² with
    /// no steering, for good.
    #[test]
    fn straight_cruise_at_130_kmh_stays_straight() {
        let p = params();
        for v in [130.0 / 3.6, 150.0 / 3.6, 180.0 / 3.6] {
            let mut pl = plant(1.0, v);
            let t0 = cruise_torque(&p, v);
            let dt = 5e-4;
            let mut worst_late = 0.0_f64;
            for k in 0..(3.0 / dt) as usize {
                let t = k as f64 * dt;
                let d = if t < 0.1 { 50.0 } else { 0.0 };
                let tq = t0 + 200.0 * (v - pl.state().vx);
                pl.step(dt, [tq + d, tq - d, tq, tq], 0.0);
                if t > 1.5 {
                    let s = pl.state();
                    worst_late = worst_late.max(s.ay.abs()).max(s.alpha[0].abs() * 100.0);
                }
            }
            let s = pl.state();
            assert!(finite(s));
            // The pulse yaws the car a little; then the straight running settles.
            assert!(
                worst_late < 0.02,
                "{v} m/s: |a_y| or 100|alpha| {worst_late}"
            );
            assert!(s.yaw_rate.abs() < 1e-3, "{v} m/s: yaw rate {}", s.yaw_rate);
        }
    }

    #[test]
    fn carcass_damping_fades_out_smoothly_with_speed() {
        assert_eq!(damping_fade(0.0, 5.0), 1.0);
        assert!((damping_fade(2.5, 5.0) - 0.5).abs() < 1e-12);
        assert_eq!(damping_fade(5.0, 5.0), 0.0);
        assert_eq!(damping_fade(40.0, 5.0), 0.0);
        // Continuous at the fade speed, and falling.
        assert!(damping_fade(4.999, 5.0) < 1e-6);
        assert!(damping_fade(1.0, 5.0) > damping_fade(2.0, 5.0));
    }

    #[test]
    fn spinning_on_ice_caps_acceleration_at_the_friction_limit() {
        let mu = 0.3;
        let mut pl = plant(mu, 5.0);
        let dt = 2e-4;
        let mut max_ax = 0.0_f64;
        for _ in 0..(1.0 / dt) as usize {
            pl.step(dt, [1500.0; 4], 0.0);
            max_ax = max_ax.max(pl.state().ax);
        }
        let s = pl.state();
        assert!(finite(s));
        assert!(max_ax < mu * GRAVITY, "ax {max_ax}");
        // Far past the peak the tread slides at the transient-slip limit: the force is the
        // Magic Formula's at KAPPA_MAX, about half the peak for this tire (C_x = 1.685).
        let p = pl.params();
        let tire = p.tire();
        let drag = 0.5 * p.air_density * p.drag_coefficient * p.frontal_area * s.vx * s.vx;
        let sliding: f64 = (0..4).map(|i| tire.fx_pure(KAPPA_MAX, s.fz[i], mu)).sum();
        let expected = (sliding - drag) / p.mass;
        assert!(
            (s.ax / expected - 1.0).abs() < 0.01,
            "ax {} vs {expected}",
            s.ax
        );
        assert!(expected < 0.6 * mu * GRAVITY);
        let r = pl.params().wheel_radius;
        for i in 0..4 {
            assert!(
                s.omega[i] * r > 1.5 * s.vx,
                "wheel {i} spins: {}",
                s.omega[i] * r
            );
        }
    }

    #[test]
    fn steady_acceleration_transfers_load_to_the_rear_axle() {
        let p = params();
        let mut pl = plant(1.0, 10.0);
        run(&mut pl, 5e-4, 2.5, 400.0, 0.0);
        let s = pl.state();
        let st = p.static_wheel_loads();
        let drag = 0.5 * p.air_density * p.drag_coefficient * p.frontal_area * s.vx * s.vx;
        let expected = (p.mass * s.ax * p.cg_height + drag * p.sprung_cg_height()) / p.wheelbase();
        let rise = s.fz[2] + s.fz[3] - st[2] - st[3];
        assert!((rise / expected - 1.0).abs() < 0.02, "{rise} vs {expected}");
        let sum: f64 = s.fz.iter().sum();
        assert!((sum / (p.mass * GRAVITY) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn one_millisecond_steps_agree_with_fine_steps() {
        let p = params();
        let manoeuvre = |dt: f64| {
            let mut pl = plant(1.0, 15.0);
            let n = (3.0 / dt).round() as usize;
            for k in 0..n {
                let t = k as f64 * dt;
                let steer = if t > 0.5 { 0.03 } else { 0.0 };
                pl.step(dt, [cruise_torque(&p, 15.0) + 150.0; 4], steer);
            }
            *pl.state()
        };
        let fine = manoeuvre(1e-4);
        let coarse = manoeuvre(1e-3);
        assert!(finite(&coarse));
        assert!((coarse.vx / fine.vx - 1.0).abs() < 1e-3);
        assert!((coarse.yaw_rate / fine.yaw_rate - 1.0).abs() < 0.01);
        assert!((coarse.psi / fine.psi - 1.0).abs() < 0.01);
    }

    #[test]
    fn bad_inputs_are_rejected_or_neutralised() {
        let p = params();
        assert_eq!(
            VehiclePlant::new(&p, -0.1, 0.0, 0.0).unwrap_err().field,
            "mu"
        );
        assert_eq!(
            VehiclePlant::new(&p, 1.0, f64::NAN, 0.0).unwrap_err().field,
            "vx0"
        );
        assert_eq!(
            VehiclePlant::new(&p, 1.0, 0.0, -1.0).unwrap_err().field,
            "rotor_inertia"
        );
        let mut pl = plant(1.0, 10.0);
        pl.step(2e-4, [f64::NAN, f64::INFINITY, 100.0, 100.0], f64::NAN);
        pl.step(f64::NAN, [0.0; 4], 0.0);
        pl.step(-1.0, [0.0; 4], 0.0);
        assert!(finite(pl.state()));
        assert_eq!(pl.state().wheel_torque, [0.0, 0.0, 100.0, 100.0]);
    }
}
