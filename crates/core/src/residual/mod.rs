//! The high-level residuals r1-r12 of the seed paper (section 2, eqs. 10-29), computed in one
//! pass per vehicle sample by [`ResidualGenerator`].
//!
//! Index `j` (0-based) of every array is residual `r_{j+1}`; bit `j` of every residual mask is
//! `r_{j+1}`. Units: r1-r4 and r9-r12 rad/s², r5 rad/s, r6-r7 m/s², r8 m/s.
//!
//! A residual is *evaluable* in a step when every channel it depends on ([`CHANNEL_DEPS`]) is
//! usable (see [`inputs`]) and, for the residuals built on slips or on eq. (20), the speed is at
//! or above the speed gate. A residual that is not evaluable still has a finite value (its
//! filters run on held inputs) but must count neither as over nor as below its threshold.

pub mod gps;
pub mod inputs;
pub mod kx;
pub mod lateral;
pub mod wheel;

use crate::math::tanh::tanh4;
use crate::vehicle::VehicleModelParams;
use crate::vehicle::load::LoadTransfer;
use crate::vehicle::slip::{longitudinal_slips, wheel_centre_speeds};
use crate::vehicle::wheel::ROLLING_FADE_SPEED;
use inputs::{ConditionedInputs, channel as ch};
use kx::{KxEstimator, KxSettings};

/// Number of high-level residuals.
pub const COUNT: usize = 12;

/// Residual names as in `diagnosis.json`.
pub const NAMES: [&str; COUNT] = [
    "r1", "r2", "r3", "r4", "r5", "r6", "r7", "r8", "r9", "r10", "r11", "r12",
];

/// Mask of r1-r4.
pub const R1_R4: u16 = 0b1111;
/// Mask of r9-r12.
pub const R9_R12: u16 = 0b1111 << 8;
/// Mask of every residual.
pub const ALL: u16 = (1 << COUNT) - 1;

/// Bit of residual `r_n` (n = 1..=12).
pub const fn bit(n: u32) -> u16 {
    1 << (n - 1)
}

/// Residuals gated below the speed gate: all but r8.
pub const SPEED_GATED: u16 = ALL & !bit(8);

const WHEEL_COMMON: u16 = ch::AX | ch::AY | ch::YAW_RATE | ch::VX;

/// Channels each residual needs to be evaluable ([`inputs::channel`] bits). r1-r4 need only
/// their own wheel's speed and torque: the online `k_x` holds while another wheel speed is
/// missing.
pub const CHANNEL_DEPS: [u16; COUNT] = [
    WHEEL_COMMON | ch::OMEGA_FL | ch::TORQUE_FL,
    WHEEL_COMMON | (ch::OMEGA_FL << 1) | (ch::TORQUE_FL << 1),
    WHEEL_COMMON | (ch::OMEGA_FL << 2) | (ch::TORQUE_FL << 2),
    WHEEL_COMMON | (ch::OMEGA_FL << 3) | (ch::TORQUE_FL << 3),
    ch::YAW_RATE | ch::VX | ch::STEER,
    ch::AX | ch::YAW_RATE | ch::VX | ch::STEER,
    ch::AY | ch::YAW_RATE | ch::VX | ch::STEER,
    ch::VX | ch::VX_GPS,
    WHEEL_COMMON | ch::OMEGA_FL | ch::TORQUE_FL,
    WHEEL_COMMON | (ch::OMEGA_FL << 1) | (ch::TORQUE_FL << 1),
    WHEEL_COMMON | (ch::OMEGA_FL << 2) | (ch::TORQUE_FL << 2),
    WHEEL_COMMON | (ch::OMEGA_FL << 3) | (ch::TORQUE_FL << 3),
];

/// Channels behind the `k_x` regression (eq. 12).
pub const KX_DEPS: u16 = WHEEL_COMMON | ch::STEER | ch::OMEGA_ALL;

/// The inputs that excite the residuals, for the adaptive thresholds (section 2.7). Only
/// commands and the speed enter, never a sensor that a residual watches, so that a sensor fault
/// cannot raise its own threshold (apart from `v_x`, which scales the lateral ones).
pub mod excitation {
    /// Number of exciting inputs.
    pub const COUNT: usize = 7;
    /// Wheel i (0..4): `T_m,i / I_ω`, rad/s² (for r_{i+1} and r_{i+9}).
    pub const WHEEL_FL: usize = 0;
    /// Kinematic yaw rate `v_x δ / l`, rad/s (for r5).
    pub const YAW: usize = 4;
    /// Kinematic lateral acceleration `v_x² δ / l`, m/s² (for r7).
    pub const LATERAL: usize = 5;
    /// Commanded acceleration `Σ T_m / (r_eff m)`, m/s² (for r6 and r8).
    pub const LONGITUDINAL: usize = 6;
    /// The exciting input of each residual.
    pub const OF_RESIDUAL: [usize; super::COUNT] = [
        0,
        1,
        2,
        3,
        YAW,
        LONGITUDINAL,
        LATERAL,
        LONGITUDINAL,
        0,
        1,
        2,
        3,
    ];
}

/// Settings of the residual generator (filter time constants, gates), SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResidualSettings {
    /// Time constant of the filtered derivatives and of the equal model-side low-passes (r1-r4,
    /// r6, r9-r12), s.
    pub filter_tc: f64,
    /// Low-pass of r5 and r7, s.
    pub lateral_tc: f64,
    /// Low-pass of r8, s.
    pub gps_tc: f64,
    /// Time after which an unchanged GPS value releases the held `v_x` in r8, s.
    pub gps_stale_time: f64,
    /// Speed gate: below it the slip-based and bicycle-model residuals are not evaluable and
    /// the slip divisors are floored to it, m/s.
    pub speed_gate: f64,
    /// Online `k_x` estimator.
    pub kx: KxSettings,
}

/// Everything one step of the residual generator yields.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ResidualValues {
    /// r1..r12.
    pub r: [f64; COUNT],
    /// Evaluable residuals (bit j = r_{j+1}).
    pub evaluable: u16,
    /// The exciting inputs ([`excitation`]).
    pub excitation: [f64; excitation::COUNT],
    /// Online estimate of `k_x` (eq. 13).
    pub kx: f64,
    /// Whether `k_x` was updated in this step (observable).
    pub kx_observable: bool,
    /// Longitudinal slips FL, FR, RL, RR (eq. 6).
    pub kappa: [f64; 4],
    /// Longitudinal forces with the online `k_x` (eq. 14), N.
    pub fx: [f64; 4],
    /// Longitudinal forces with the nominal `k_x` (eq. 25), N.
    pub fx_nominal: [f64; 4],
    /// Vertical loads (eq. 8), N.
    pub fz: [f64; 4],
    /// Bicycle-model lateral speed (eq. 20), m/s.
    pub vy_est: f64,
    /// Bicycle-model yaw rate (eq. 20), rad/s.
    pub yaw_rate_est: f64,
    /// Whether the speed gate was open (`v_x >= speed_gate` and `v_x` usable).
    pub speed_ok: bool,
}

/// Factors of the models that depend on the parameters only, computed once (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived {
    half_tracks: [f64; 2],
    loads: LoadTransfer,
    /// `f_roll r_eff / ω_fade`: rolling-resistance moment per N of load per rad/s below the
    /// fade speed, m·s/rad.
    rolling: f64,
    /// `1 / I_ω`, 1/(kg·m²).
    inv_i_w: f64,
    /// `1 / l`, 1/m.
    inv_wheelbase: f64,
    /// `1 / (r_eff m)`, 1/(kg·m).
    inv_r_m: f64,
}

impl Derived {
    fn new(p: &VehicleModelParams) -> Self {
        Derived {
            half_tracks: p.half_tracks(),
            loads: LoadTransfer::new(p),
            rolling: p.f_roll * p.r_eff,
            inv_i_w: 1.0 / p.i_w,
            inv_wheelbase: 1.0 / p.wheelbase(),
            inv_r_m: 1.0 / (p.r_eff * p.mass),
        }
    }
}

/// Computes r1-r12 from conditioned samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResidualGenerator {
    p: VehicleModelParams,
    s: ResidualSettings,
    d: Derived,
    dt: f64,
    kx: KxEstimator,
    wheel: wheel::WheelResiduals,
    lateral: lateral::LateralResiduals,
    gps: gps::GpsResidual,
}

impl ResidualGenerator {
    /// A generator for step `dt` (s). Parameters are assumed validated.
    pub fn new(p: VehicleModelParams, s: ResidualSettings, dt: f64) -> Self {
        ResidualGenerator {
            kx: KxEstimator::new(&s.kx, p.k_x, dt, p.mass * p.g),
            wheel: wheel::WheelResiduals::new(dt, s.filter_tc),
            lateral: lateral::LateralResiduals::new(&p, dt, s.filter_tc, s.lateral_tc),
            gps: gps::GpsResidual::new(dt, s.gps_tc, s.gps_stale_time),
            d: Derived::new(&p),
            p,
            s,
            dt,
        }
    }

    /// One step; writes into `out`.
    #[inline]
    pub fn step(&mut self, x: &ConditionedInputs, out: &mut ResidualValues) {
        let p = &self.p;
        let d = &self.d;
        let usable = x.usable;
        let v_gate = self.s.speed_gate;
        let speed_ok = usable & ch::VX != 0 && x.vx >= v_gate;

        // Slips (eq. 6), loads (eq. 8), tanh terms of eq. (4).
        let vc = wheel_centre_speeds(x.vx, x.yaw_rate, d.half_tracks);
        let kappa = longitudinal_slips(p.r_eff, &x.omega, &vc, v_gate);
        let fz = d.loads.loads(x.ax, x.ay);
        let th = tanh4(kappa.map(|k| p.eps_x * k));
        let [t0, t1, t2, t3] = th;
        let [z0, z1, z2, z3] = fz;

        // Online k_x (eqs. 12-13).
        let phi = libm::cos(x.steer) * (z0 * t0 + z1 * t1) + z2 * t2 + z3 * t3;
        let kx_inputs = usable & KX_DEPS == KX_DEPS && speed_ok;
        let kx = self.kx.update(p.mass * x.ax, phi, kx_inputs);

        // Model wheel accelerations (eq. 9) with both force estimates; the rolling-resistance
        // moment as in `vehicle::wheel::rolling_resistance`.
        let mut online = [0.0; 4];
        let mut nominal = [0.0; 4];
        let mut fx = [0.0; 4];
        let mut fx_nom = [0.0; 4];
        let per_wheel = th.iter().zip(&fz).zip(x.torque.iter().zip(&x.omega));
        let outs = online
            .iter_mut()
            .zip(nominal.iter_mut())
            .zip(fx.iter_mut().zip(fx_nom.iter_mut()));
        for (((t, z), (tq, w)), ((a, b), (f, fnom))) in per_wheel.zip(outs) {
            let base = z * t;
            *f = kx * base;
            *fnom = p.k_x * base;
            let s = (w * (1.0 / ROLLING_FADE_SPEED)).clamp(-1.0, 1.0);
            let free = tq - d.rolling * z * s;
            *a = (free - p.r_eff * *f) * d.inv_i_w;
            *b = (free - p.r_eff * *fnom) * d.inv_i_w;
        }
        let mut r_on = [0.0; 4];
        let mut r_nom = [0.0; 4];
        self.wheel
            .update(&online, &nominal, &x.omega, &mut r_on, &mut r_nom);

        // r5-r7 (eqs. 20-23).
        let v_model = if x.vx > v_gate { x.vx } else { v_gate };
        let lat = self
            .lateral
            .update(self.dt, v_model, x.ax, x.ay, x.yaw_rate, x.vx, x.steer);

        // r8 (eq. 24).
        let gps_ok = usable & ch::VX_GPS != 0;
        let r8 = self.gps.update(self.dt, x.vx, x.vx_gps, gps_ok);

        let [a1, a2, a3, a4] = r_on;
        let [b1, b2, b3, b4] = r_nom;
        out.r = [a1, a2, a3, a4, lat.r5, lat.r6, lat.r7, r8, b1, b2, b3, b4];

        let mut evaluable = ALL;
        if usable != ch::ALL {
            evaluable = 0;
            for (j, deps) in CHANNEL_DEPS.iter().enumerate() {
                if usable & deps == *deps {
                    evaluable |= 1 << j;
                }
            }
        }
        if !speed_ok {
            evaluable &= !SPEED_GATED;
        }
        out.evaluable = evaluable;

        let [q0, q1, q2, q3] = x.torque;
        let yaw = x.vx * x.steer * d.inv_wheelbase;
        out.excitation = [
            q0 * d.inv_i_w,
            q1 * d.inv_i_w,
            q2 * d.inv_i_w,
            q3 * d.inv_i_w,
            yaw,
            x.vx * yaw,
            (q0 + q1 + q2 + q3) * d.inv_r_m,
        ];
        out.kx = kx;
        out.kx_observable = self.kx.observable();
        out.kappa = kappa;
        out.fx = fx;
        out.fx_nominal = fx_nom;
        out.fz = fz;
        out.vy_est = lat.vy_est;
        out.yaw_rate_est = lat.yaw_rate_est;
        out.speed_ok = speed_ok;
    }
}
