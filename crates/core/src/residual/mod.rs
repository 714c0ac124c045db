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
pub mod hold;
pub mod inputs;
pub mod kx;
pub mod kx_calibration;
pub mod lateral;
pub mod learnt;
pub mod mass;
pub mod radius;
pub mod wheel;
pub mod yaw_offset;

use crate::math::tanh::tanh4;
use crate::vehicle::VehicleModelParams;
use crate::vehicle::load::LoadTransfer;
use crate::vehicle::slip::{longitudinal_slips, wheel_frame_speeds};
use crate::vehicle::wheel::ROLLING_FADE_SPEED;
use hold::Hold;
use inputs::{ConditionedInputs, channel as ch};
use kx::{KxEstimator, KxSettings};
use kx_calibration::KxCalibration;
use mass::{MassEstimator, MassSettings};
use radius::{RadiusSettings, RollingRadius};
use yaw_offset::{YawOffset, YawOffsetSettings};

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

/// Channels behind the yaw-rate offset estimate.
const YAW_DEPS: u16 = ch::YAW_RATE | ch::VX | ch::STEER;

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
    /// Time constant of the input filter of r1-r4, r9-r12 and the `k_x` regression
    /// ([`wheel`]), s.
    pub filter_tc: f64,
    /// Time constant of r6's filtered derivative of `v_x` and equal model-side low-pass, s.
    pub accel_tc: f64,
    /// Low-pass of r5 and r7, s.
    pub lateral_tc: f64,
    /// Low-pass of r8, s.
    pub gps_tc: f64,
    /// Time after which an unchanged GPS value releases the held `v_x` in r8, s.
    pub gps_stale_time: f64,
    /// Speed gate: below it the slip-based and bicycle-model residuals are not evaluable and
    /// the slip divisors are floored to it, m/s.
    pub speed_gate: f64,
    /// Slip gate: below it r1-r4, r9-r12 and the `k_x` update are not evaluable (a slip of
    /// 0.1-0.2 % is not measurable from production wheel-speed and `v_x` signals at walking
    /// pace), and the slip divisors are floored to it, m/s.
    pub slip_gate: f64,
    /// Online `k_x` estimator.
    pub kx: KxSettings,
    /// Yaw-rate offset compensation of the slips ([`yaw_offset`]).
    pub yaw_offset: YawOffsetSettings,
    /// Longitudinal-accelerometer offset compensation of the `k_x` regression and the loads
    /// ([`yaw_offset`] applied to r6: `a_x − v̇_x` while driving straight is the offset).
    pub ax_offset: YawOffsetSettings,
    /// Rolling-radius calibration of the slips ([`radius`]).
    pub radius: RadiusSettings,
    /// Online vehicle mass of the loads and the `k_x` regression ([`mass`]).
    pub mass: MassSettings,
    /// Largest steering angle at which the offsets are learnt, rad.
    pub straight_steer: f64,
    /// Time of straight-ahead steering before the offsets are learnt, s.
    pub straight_holdoff: f64,
}

/// `time / dt` rounded up, as a sample count (0 for a non-positive or non-finite time).
fn holdoff_samples(time: f64, dt: f64) -> u32 {
    let n = libm::ceil(time / dt);
    if n.is_finite() && n > 0.0 {
        n.min(1e9) as u32
    } else {
        0
    }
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
    /// Longitudinal forces with the known `k_x` of eq. (25) (calibrated, `kx_calibration`), N.
    pub fx_nominal: [f64; 4],
    /// Vertical loads (eq. 8, scaled by the online mass), N.
    pub fz: [f64; 4],
    /// Online vehicle mass of the loads ([`mass`]), kg.
    pub mass: f64,
    /// Bicycle-model lateral speed (eq. 20), m/s.
    pub vy_est: f64,
    /// Bicycle-model yaw rate (eq. 20), rad/s.
    pub yaw_rate_est: f64,
    /// Whether the speed gate was open (`v_x >= speed_gate` and `v_x` usable).
    pub speed_ok: bool,
    /// Yaw-rate offset estimate subtracted in the slips ([`yaw_offset`]), rad/s.
    pub yaw_offset: f64,
    /// `1 / max(v_x, v_slip)` with the slip gate speed, 1/(m/s) (threshold speed term).
    pub inv_speed: f64,
    /// What the thresholds of r_i and r_{8+i} must add for wheel i's uncalibrated slip offset
    /// ([`radius`]: `S_i σ₀ ρ_i`), rad/s².
    pub calibration_margin: [f64; 4],
}

/// Factors of the models that depend on the parameters only, computed once (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived {
    half_tracks: [f64; 2],
    loads: LoadTransfer,
    /// `r_eff / ω_fade`: rolling-resistance moment per N of load, per unit coefficient, per
    /// rad/s below the fade speed, m·s/rad.
    rolling: f64,
    /// `1 / I_ω`, 1/(kg·m²).
    inv_i_w: f64,
    /// `1 / l`, 1/m.
    inv_wheelbase: f64,
    /// `1 / (r_eff m)`, 1/(kg·m).
    inv_r_m: f64,
    /// Lateral force of one front wheel per m/s² of lateral acceleration, `m l_r / (2 l)`, kg.
    front_lateral: f64,
    /// `m l_f / (l C_αr)`: rear slip angle per m/s² of lateral acceleration, s²/m.
    rear_lateral: f64,
    /// `m l_r / (l C_f)` with the front tires' own axle stiffness
    /// `C_f = C_αf / (1 − C_αf e / 2)`: front tire slip angle per m/s², s²/m.
    front_tire_lateral: f64,
    /// `1 / r_eff`, 1/m.
    inv_r_eff: f64,
    /// `1 / ε_x`.
    inv_eps_x: f64,
    /// `4 / (m g)`: inverse of the mean static wheel load, 1/N.
    inv_fz0: f64,
}

impl Derived {
    fn new(p: &VehicleModelParams) -> Self {
        Derived {
            half_tracks: p.half_tracks(),
            loads: LoadTransfer::new(p),
            rolling: p.r_eff,
            inv_i_w: 1.0 / p.i_w,
            inv_wheelbase: 1.0 / p.wheelbase(),
            inv_r_m: 1.0 / (p.r_eff * p.mass),
            inv_r_eff: 1.0 / p.r_eff,
            inv_eps_x: 1.0 / p.eps_x,
            inv_fz0: 4.0 / (p.mass * p.g),
            front_lateral: 0.5 * p.mass * p.lr / p.wheelbase(),
            rear_lateral: p.mass * p.lf / (p.wheelbase() * p.c_alpha_r),
            front_tire_lateral: {
                let soft = 1.0 - 0.5 * p.c_alpha_f * p.compliance_steer_f;
                let c_f = if soft > 0.1 {
                    p.c_alpha_f / soft
                } else {
                    p.c_alpha_f * 10.0
                };
                p.mass * p.lr / (p.wheelbase() * c_f)
            },
        }
    }
}

/// Candidates of the online `k_x` kept before one becomes its checkpoint
/// ([`ResidualGenerator::freeze_learning`]).
const KX_CANDIDATES: usize = 3;

/// Computes r1-r12 from conditioned samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResidualGenerator {
    p: VehicleModelParams,
    s: ResidualSettings,
    d: Derived,
    dt: f64,
    kx: KxEstimator,
    wheel: wheel::WheelFilter,
    lateral: lateral::LateralResiduals,
    gps: gps::GpsResidual,
    yaw_offset: YawOffset,
    ax_offset: YawOffset,
    radius: RollingRadius,
    /// The calibrated `k_x` of r9-r12.
    kx_cal: KxCalibration,
    /// The online mass of the loads and the `k_x` regression.
    mass: MassEstimator,
    /// `LP{v_c}`: the wheel-frame speeds through the input filter's low-pass.
    vc_filter: crate::math::filter::LowPassBank<4>,
    /// r6 of the previous step, m/s².
    last_r6: f64,
    /// The hold of the online `k_x` (see [`ResidualGenerator::hold_kx`]).
    kx_hold: Hold,
    /// Freeze of the offsets and the mass ([`Self::freeze_learning`]) and its tail.
    learn_hold: Hold,
    /// Freeze of the online `k_x` ([`Self::freeze_learning`]) and its tail.
    kx_freeze: Hold,
    /// The `k_x` freeze was asked for in the last step.
    frozen: bool,
    /// The online `k_x` of the last clean step ([`Self::freeze_learning`]).
    kx_clean: f64,
    /// The checkpointed online `k_x` ([`Self::freeze_learning`]): the candidate that left
    /// `kx_candidates`, once one has (`kx_checked`).
    kx_safe: f64,
    /// Whether `kx_safe` holds a checkpoint.
    kx_checked: bool,
    /// The last candidates of the online `k_x` since the last step that was not clean, the
    /// newest last (`kx_candidate_count` of them).
    kx_candidates: [f64; KX_CANDIDATES],
    /// How many of `kx_candidates` are taken.
    kx_candidate_count: usize,
    /// Observable `k_x` updates since the last candidate or the last step that was not clean.
    clean_updates: u32,
    /// Observable updates between candidates (`T_kx / 2`).
    kx_renewal: u32,
    /// Consecutive samples with straight-ahead steering.
    straight_for: u32,
    /// Samples of straight-ahead steering before the offsets are learnt.
    straight_holdoff: u32,
    /// `ψ̇_est` of the previous step, rad/s.
    last_yaw_est: f64,
}

impl ResidualGenerator {
    /// A generator for step `dt` (s). Parameters are assumed validated.
    pub fn new(p: VehicleModelParams, s: ResidualSettings, dt: f64) -> Self {
        ResidualGenerator {
            kx: KxEstimator::new(&s.kx, p.k_x, dt, p.mass * p.g),
            wheel: wheel::WheelFilter::new(dt, s.filter_tc),
            lateral: lateral::LateralResiduals::new(&p, dt, s.accel_tc, s.lateral_tc),
            gps: gps::GpsResidual::new(dt, s.gps_tc, s.gps_stale_time),
            yaw_offset: YawOffset::new(&s.yaw_offset, dt),
            ax_offset: YawOffset::new(&s.ax_offset, dt),
            radius: RollingRadius::new(&s.radius, dt),
            kx_cal: KxCalibration::new(
                p.k_x,
                s.kx.calibration_tc,
                dt,
                holdoff_samples(s.radius.hold_time, dt),
            ),
            mass: MassEstimator::new(&s.mass, p.mass, dt, holdoff_samples(s.radius.hold_time, dt)),
            vc_filter: crate::math::filter::LowPassBank::new(dt, s.filter_tc),
            last_r6: 0.0,
            kx_hold: Hold::new(holdoff_samples(s.kx.hold_time, dt)),
            learn_hold: Hold::new(holdoff_samples(s.radius.hold_time, dt)),
            kx_freeze: Hold::new(holdoff_samples(s.radius.hold_time, dt)),
            frozen: false,
            kx_clean: p.k_x,
            kx_safe: p.k_x,
            kx_checked: false,
            kx_candidates: [p.k_x; KX_CANDIDATES],
            kx_candidate_count: 0,
            clean_updates: 0,
            kx_renewal: holdoff_samples(0.5 * s.kx.tc, dt),
            straight_holdoff: holdoff_samples(s.straight_holdoff, dt),
            // A run counts as having started straight, but the first half of the hold-off
            // is waited for all the same: the filters' start-up transient is not an offset.
            straight_for: holdoff_samples(0.5 * s.straight_holdoff, dt),
            last_yaw_est: 0.0,
            d: Derived::new(&p),
            p,
            s,
            dt,
        }
    }

    /// Holds the online `k_x` (no update) from now for the `k_x` hold time when `hold` is
    /// true, so that the filtered inputs carry no trace of what caused it when updates resume.
    #[inline]
    pub fn hold_kx(&mut self, hold: bool) {
        if hold {
            self.kx_hold.start();
        }
    }

    /// Holds the rolling-radius calibration of every wheel from now for its hold time
    /// when `hold` (a residual is over threshold or an event is open: whatever the fault, the
    /// slips it touches must not be learnt as radii).
    #[inline]
    pub fn hold_radius(&mut self, hold: bool) {
        if hold {
            self.radius.hold(0b1111);
            self.kx_cal.hold();
        }
    }

    /// Freezes the yaw-rate and accelerometer offsets while `freeze` and for the rolling-radius
    /// hold time after (a fault is open: a wrong `a_x`, `v_x` or yaw rate must not be learnt),
    /// and the online `k_x` and the mass while `freeze_kx` (a drive's torque path is faulty:
    /// its motor sensors or its torque, a wrong drive torque in eqs. (11)-(13); otherwise the
    /// mass follows its own hold, [`Self::hold_mass`], so that a heavier car whose wheels
    /// cross the threshold one by one is still learnt). `clean`: no residual over threshold
    /// and no event open in the last step.
    ///
    /// When a `k_x` freeze begins, the online `k_x`, whose 0.3 s memory the fault reached
    /// within the debounce, restarts from its checkpoint (below), or without one from its
    /// value of the last clean step: left alone, a `k_x` driven into its clamp stays there
    /// through every stretch of coasting after the fault (where it is not observable) and
    /// alarms r1-r4 seconds later. A high-level event does not freeze `k_x`: a wheel-speed
    /// fault reaches the other wheels' r1-r4 through it (Table 2), which is what tells it from
    /// a torque fault. When the last event closes (`ended`), `k_x` restarts from its checkpoint
    /// all the same: what it learnt during the fault is the fault (wide-000342: a 1 rad/s
    /// wheel-speed offset took it from 0.92 to 1.29 at 35 m/s, where cruising does not observe
    /// it again, and the rear wheels' r3, r4 alarmed for five seconds after the fault ended).
    ///
    /// The checkpoint is not the last clean step's value: a fault is learnt before its
    /// residuals cross their thresholds (wide-000342: the whole 0.92 to 1.29 in the 0.4 s
    /// before), and what a fault left in the memory is still there in the first clean steps
    /// after it. A candidate is taken every `T_kx / 2` of observable updates in clean steps;
    /// the last three are kept, and the one that leaves them is the checkpoint: at least
    /// `1.5 T_kx` of clean, observable driving (78 % of the memory renewed) before anything
    /// that was not clean, and there after `2 T_kx` of it (wide-000342 had 1.06 s of observable
    /// updates before its fault; a checkpoint every `2 T_kx`, the candidate before the last,
    /// needed 1.2 s and had none). A step that is not clean discards the candidates. Before the
    /// first checkpoint there is nothing to go back to on `ended`: the nominal `k_x` is not a
    /// clean value of this car (wide-000287: a car 12 % heavier than the nominal model learns
    /// 0.89 for its 0.95).
    #[inline]
    pub fn freeze_learning(&mut self, freeze: bool, freeze_kx: bool, clean: bool, ended: bool) {
        if clean {
            self.kx_clean = self.kx.value();
            if self.kx.observable() {
                self.clean_updates = self.clean_updates.saturating_add(1);
            }
            if self.clean_updates >= self.kx_renewal {
                self.take_kx_candidate();
                self.clean_updates = 0;
            }
        } else {
            self.kx_candidate_count = 0;
            self.clean_updates = 0;
        }
        if freeze {
            self.learn_hold.start();
        }
        if ended && self.kx_checked {
            self.kx.restart(self.kx_safe);
        }
        if freeze_kx {
            self.mass.hold();
            if !self.frozen {
                self.kx.restart(if self.kx_checked {
                    self.kx_safe
                } else {
                    self.kx_clean
                });
            }
            self.kx_freeze.start();
        }
        self.frozen = freeze_kx;
    }

    /// Takes the online `k_x` as the newest candidate; the oldest, when all are taken, becomes
    /// the checkpoint ([`Self::freeze_learning`]).
    fn take_kx_candidate(&mut self) {
        if self.kx_candidate_count == KX_CANDIDATES {
            self.kx_safe = self.kx_candidates[0];
            self.kx_checked = true;
            self.kx_candidates.rotate_left(1);
            self.kx_candidate_count -= 1;
        }
        if let Some(c) = self.kx_candidates.get_mut(self.kx_candidate_count) {
            *c = self.kx.value();
            self.kx_candidate_count += 1;
        }
    }

    /// Holds the online mass fit for the rolling-radius hold time from now when residuals are
    /// over threshold (`over`, bit `n−1` for `r_n`, with their values `r` and thresholds `th`)
    /// in any pattern but a mass error's ([`mass::common_mode`]).
    #[inline]
    pub fn hold_mass(&mut self, over: u16, r: &[f64; COUNT], th: &[f64; COUNT]) {
        if over != 0 && !mass::common_mode(over, r, th) {
            self.mass.hold();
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
        let slip_gate = self.s.slip_gate;
        let slip_ok = usable & ch::VX != 0 && x.vx >= slip_gate;

        // Filtered inputs (see `wheel`), slips (eq. 6), loads (eq. 8), tanh terms of eq. (4).
        let f = self.wheel.update(x);
        // Straight ahead: the offsets are learnt only with the wheels (nearly) straight, before
        // any steering transient can reach the yaw rate or the accelerations.
        // The steering must have been straight for the hold-off time (the yaw and roll
        // transients of a manoeuvre have decayed). Validity, not usability, gates the learning, so it runs from the first sample.
        if libm::fabs(x.steer) < self.s.straight_steer {
            self.straight_for = self.straight_for.saturating_add(1);
        } else {
            self.straight_for = 0;
        }
        let learning_held = self.learn_hold.tick();
        let yaw_ok = self.straight_for >= self.straight_holdoff
            && x.valid & YAW_DEPS == YAW_DEPS
            && x.vx >= v_gate;
        let offset =
            self.yaw_offset
                .update(f.yaw_rate, self.last_yaw_est, yaw_ok && !learning_held);
        // Front wheels' angle to the body and the lateral speed, for the front wheel-frame
        // speeds, from the measured yaw rate and lateral acceleration by the steady axle
        // balances (not from the steering sensor, so that δ stays out of r1-r4, r9-r12 as in
        // Table 2): rear slip angle `α_r = m a_y l_f / (l C_αr)`, `v_y = l_r ψ̇ − v_x α_r`;
        // front wheel angle = direction of the front axle's velocity `l ψ̇ / v_x − α_r` plus
        // the front tires' slip angle `m a_y l_r / (l C_f)` (the tires' own stiffness, the
        // compliance steer taken out of the effective `C_αf`).
        let yaw = f.yaw_rate - offset;
        let alpha_r = d.rear_lateral * f.ay;
        let v_div = if f.vx > slip_gate { f.vx } else { slip_gate };
        let wheel_steer = p.wheelbase() * yaw / v_div - alpha_r + d.front_tire_lateral * f.ay;
        // The wheel-frame speeds are formed from this sample's conditioned inputs and then
        // filtered like `ω` (`LP{v_c}`), not formed from filtered inputs: `v_c` is a product
        // (`v_x cos δ_w`, `ψ̇ b`, `(v_y + l_f ψ̇) sin δ_w`), and a product of lagged signals is
        // not the lagged product. In a 0.3 Hz sine at 5 m/s that difference was a front slip
        // error of 5e-4, several times the driving slip; with both sides of the ratio lagged
        // alike (`LP{r ω} / LP{v_c}`) it cancels to first order.
        let raw_yaw = x.yaw_rate - offset;
        let raw_alpha_r = d.rear_lateral * x.ay;
        let raw_v_div = if x.vx > slip_gate { x.vx } else { slip_gate };
        let raw_steer =
            p.wheelbase() * raw_yaw / raw_v_div - raw_alpha_r + d.front_tire_lateral * x.ay;
        let raw_vy = p.lr * raw_yaw - x.vx * raw_alpha_r;
        let vc_raw = wheel_frame_speeds(x.vx, raw_vy, raw_yaw, raw_steer, p.lf, d.half_tracks);
        let vc = self.vc_filter.update(&vc_raw);
        let raw_kappa = longitudinal_slips(p.r_eff, &f.omega, &vc, slip_gate);
        let delta = self.radius.offsets();
        let kappa = [0, 1, 2, 3].map(|i| raw_kappa[i] - delta[i]);
        // r6 = a_x − v̇_x (+ ψ̇ v_y) while driving straight is the accelerometer's offset.
        let ax_ok = yaw_ok && !learning_held && x.valid & ch::AX != 0;
        let ax_offset = self.ax_offset.update(self.last_r6, 0.0, ax_ok);
        let ax = f.ax - ax_offset;
        // Eq. (8) scales with the mass (static loads, pitch and roll transfer alike).
        let rho = self.mass.ratio();
        let fz = d.loads.loads(ax, f.ay).map(|z| rho * z);
        // ε_x per wheel with the tire's load sensitivity (`model.eps_x_load`); the factor
        // kept within [0.2, 2] whatever load a faulty accelerometer implies.
        let eps =
            fz.map(|z| p.eps_x * (1.0 + p.eps_x_load * (z * d.inv_fz0 - 1.0)).clamp(0.2, 2.0));
        let th = tanh4([0, 1, 2, 3].map(|i| eps[i] * kappa[i]));
        let [t0, t1, t2, t3] = th;
        // The wheel residuals' sensitivity to a slip offset, `r_eff k_x F_z ε tanh' / I_ω`,
        // times the offset still uncalibrated.
        let margin = self.radius.margins();
        let calibration_margin = [0, 1, 2, 3].map(|i| {
            let slope = eps[i] * (1.0 - th[i] * th[i]);
            p.r_eff * self.kx_cal.value() * fz[i] * slope * d.inv_i_w * margin[i]
        });
        let [z0, z1, z2, z3] = fz;

        // Online k_x (eqs. 11-13), eq. (11) with the aerodynamic drag added.
        let phi = libm::cos(f.steer) * (z0 * t0 + z1 * t1) + z2 * t2 + z3 * t3;
        // Eq. (1) with the ERRATA sign: the front lateral force (quasi-static share of the
        // axle, `m a_y l_r / l`) pulls back by `F_yf sin δ`. Section 2.5 assumes the
        // longitudinal force larger than the lateral one: k_x is held otherwise.
        let mass = self.mass.value();
        let lateral = 2.0 * rho * d.front_lateral * f.ay;
        let aero = p.aero_drag * f.vx * libm::fabs(f.vx);
        let lateral_drag = lateral * libm::sin(wheel_steer);
        let y = mass * ax + aero + lateral_drag;
        // The lateral force `m ψ̇ v_x` by the bicycle model's yaw rate and by the gyro's, the
        // larger (not by the a_y sensor, so that an accelerometer fault does not hold k_x).
        // The model's yaw rate follows the steering at once, the car's lags it: after a lane
        // change at 5 m/s the steering is straight while the car still turns at 0.1-0.5 rad/s,
        // the front wheel-frame speeds are off by up to 1 %, and k_x learnt 0.21 for 0.94
        // (wide-000272). The price: in a sine, where the two cross zero apart, k_x is learnt
        // less often (broad-000683, fault-free at 28 m/s: 5 events with the paper's
        // thresholds, 2 before; none with the default).
        let turning = libm::fmax(libm::fabs(self.last_yaw_est), libm::fabs(yaw));
        let longitudinal = libm::fabs(y) > mass * turning * libm::fabs(f.vx);
        let kx_held = self.kx_hold.tick() | self.kx_freeze.tick();
        let kx_inputs = usable & KX_DEPS == KX_DEPS && slip_ok && longitudinal && !kx_held;
        let kx = self.kx.update(y, phi, kx_inputs);
        self.kx_cal.update(kx, self.kx.observable());
        let kx_known = self.kx_cal.value();

        // Model wheel accelerations (eq. 9) with both force estimates, minus the filtered
        // measured ones (eq. 10); the rolling-resistance moment as in
        // `vehicle::wheel::rolling_resistance`, its coefficient growing with speed; the drive's
        // own friction `F ω` taken off the commanded torque.
        let f_roll = (p.f_roll + p.f_roll_speed * libm::fabs(f.vx)) * d.rolling;
        let mut r_on = [0.0; 4];
        let mut r_nom = [0.0; 4];
        let mut fx = [0.0; 4];
        let mut fx_nom = [0.0; 4];
        let per_wheel = th
            .iter()
            .zip(&fz)
            .zip(f.torque.iter().zip(&f.omega).zip(&f.omega_dot));
        let outs = r_on
            .iter_mut()
            .zip(r_nom.iter_mut())
            .zip(fx.iter_mut().zip(fx_nom.iter_mut()));
        let mut u = [0.0; 4];
        for ((((t, z), ((tq, w), wd)), ((a, b), (fo, fnom))), u) in
            per_wheel.zip(outs).zip(u.iter_mut())
        {
            let base = z * t;
            *fo = kx * base;
            *fnom = kx_known * base;
            let s = (w * (1.0 / ROLLING_FADE_SPEED)).clamp(-1.0, 1.0);
            let free = tq - f_roll * z * s - p.drive_friction * w;
            *a = (free - p.r_eff * *fo) * d.inv_i_w - wd;
            *b = (free - p.r_eff * *fnom) * d.inv_i_w - wd;
            // The force the wheel's own dynamics give, as a share of the nominal peak
            // (rolling-radius calibration, `radius`).
            let fz_kx = p.k_x * z;
            *u = if fz_kx > 0.0 {
                (free - p.i_w * wd) * d.inv_r_eff / fz_kx
            } else {
                f64::INFINITY
            };
        }
        // The mass fit ([`mass`]): the wheels' total contact force from their own torque
        // balance against the body's `m (a_x + g f_r)`; the fade factor of the rolling
        // resistance as the wheels' mean.
        let mut driving = 0.0;
        let mut fade = 0.0;
        for ((tq, w), wd) in f.torque.iter().zip(&f.omega).zip(&f.omega_dot) {
            driving += tq - p.drive_friction * w - p.i_w * wd;
            fade += 0.25 * (w * (1.0 / ROLLING_FADE_SPEED)).clamp(-1.0, 1.0);
        }
        let mass_y = driving * d.inv_r_eff - aero - lateral_drag;
        let mass_phi = ax + p.g * (p.f_roll + p.f_roll_speed * libm::fabs(f.vx)) * fade;
        self.mass.update(
            mass_y,
            mass_phi,
            usable & KX_DEPS == KX_DEPS && slip_ok && longitudinal,
        );

        let mut radius_ok = 0u8;
        if yaw_ok && slip_ok && usable & WHEEL_COMMON == WHEEL_COMMON {
            for i in 0..4 {
                let own = (ch::OMEGA_FL | ch::TORQUE_FL) << i;
                if usable & own == own {
                    radius_ok |= 1 << i;
                }
            }
        }
        self.radius.update(&raw_kappa, &u, d.inv_eps_x, radius_ok);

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
        if !slip_ok {
            evaluable &= !(R1_R4 | R9_R12);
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
        out.mass = self.mass.value();
        out.vy_est = lat.vy_est;
        out.yaw_rate_est = lat.yaw_rate_est;
        self.last_yaw_est = lat.yaw_rate_est;
        self.last_r6 = lat.r6;
        out.yaw_offset = offset;
        out.speed_ok = speed_ok;
        out.inv_speed = 1.0 / if x.vx > slip_gate { x.vx } else { slip_gate };
        out.calibration_margin = calibration_margin;
    }
}
