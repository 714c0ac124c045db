//! One field-oriented-controlled IPMSM drive: torque reference → current references →
//! current controllers acting on the *measured* currents and angle → inverter → plant
//! (eq. 30 with the plant's parameters) at the true rotor speed.
//!
//! A step at time `t` (length `dt`):
//! 1. the controller transforms the measured `i_a`, `i_b` with the measured angle (eq. 32);
//!    non-finite measurements are replaced by the last valid ones, as drive firmware holds a
//!    sample that failed its plausibility check;
//! 2. the current loops give the d-q command `v_dq`, which is reported and applied from `t` to
//!    `t + dt`;
//! 3. the command goes to α-β with the measured angle advanced by half a step, `θ + ω_e dt/2`
//!    (the usual compensation of the rotation during the PWM period; Bae & Sul, IEEE Trans.
//!    Ind. Appl. 39(3), 2003), so that a fault-free drive applies `v_dq` itself in the rotor
//!    frame, averaged over the step;
//! 4. the inverter adds its dead-time error and limits the voltage;
//! 5. the plant sees the α-β voltage in its true frame at mid-step and integrates one step at
//!    the true speed (exact discretisation, `ipmsm.rs`); the true angle advances.
//!
//! Only step 5 uses the plant's (true) parameters and state; a current or position sensor
//! fault therefore changes the delivered torque as it would in a real drive.

use super::current_control::CurrentController;
use super::inverter::Inverter;
use super::ipmsm::{Ipmsm, PlantParams};
use super::params::{MotorParams, ParamError};
use super::reference::ReferenceGenerator;
use core::f64::consts::TAU;
use wheeldiag_core::math::angle::wrap_2pi;
use wheeldiag_core::math::park::{Dq, SinCos, ab_to_dq, dq_to_ab, inverse_park, park};
use wheeldiag_core::math::trig::sincos;

/// What the drive's controller measures at the start of a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveMeasurement {
    /// Phase-a current, A.
    pub ia: f64,
    /// Phase-b current, A.
    pub ib: f64,
    /// Electrical rotor angle, rad, q-on-a (eq. 31).
    pub theta: f64,
    /// Mechanical rotor speed, rad/s.
    pub omega_r: f64,
}

/// The result of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveOutput {
    /// d voltage command in the controller's frame, applied from now until the next step, V.
    pub vd: f64,
    /// q voltage command in the controller's frame, V.
    pub vq: f64,
    /// Electromagnetic torque, average over the step, N·m.
    pub te: f64,
    /// Torque on the shaft, `te − F ω_r`, N·m.
    pub shaft_torque: f64,
    /// True d current at the end of the step, A.
    pub id: f64,
    /// True q current at the end of the step, A.
    pub iq: f64,
    /// d current reference, A.
    pub id_ref: f64,
    /// q current reference, A.
    pub iq_ref: f64,
}

/// Errors of building a drive.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DriveError {
    /// A motor parameter is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The control step is unusable.
    #[error("control step dt = {0} s must be finite and > 0")]
    Step(f64),
    /// The current loops are too fast for the control step.
    #[error(
        "current_loop_bandwidth * dt = {0} must be below 1 (the bandwidth must stay well below the sampling rate)"
    )]
    Bandwidth(f64),
}

/// Measurements beyond this many times `i_max` are clipped (an ADC's finite range); keeps all
/// arithmetic finite whatever a faulty sensor reports.
const ADC_RANGE: f64 = 100.0;

/// Steps between exact recomputations of the true angle's sin and cos.
const RESYNC_STEPS: u64 = 256;

/// Last valid measurement, substituted for non-finite ones.
#[derive(Clone, Copy, Debug)]
struct Hold {
    last: DriveMeasurement,
    i_clip: f64,
    w_clip: f64,
}

impl Hold {
    #[inline]
    fn accept(&mut self, m: &DriveMeasurement) -> DriveMeasurement {
        let pick = |new: f64, old: f64, clip: f64| {
            if new.is_finite() {
                new.clamp(-clip, clip)
            } else {
                old
            }
        };
        self.last = DriveMeasurement {
            ia: pick(m.ia, self.last.ia, self.i_clip),
            ib: pick(m.ib, self.last.ib, self.i_clip),
            theta: pick(m.theta, self.last.theta, f64::MAX),
            omega_r: pick(m.omega_r, self.last.omega_r, self.w_clip),
        };
        self.last
    }
}

/// `INV[n] = 1/n` for the series coefficients (a multiplication instead of a division).
pub(crate) const INV: [f64; 157] = {
    let mut t = [0.0; 157];
    let mut n = 1;
    while n < 157 {
        t[n] = 1.0 / n as f64;
        n += 1;
    }
    t
};

/// Largest rotation per call that the series of [`rotation`] covers, rad.
const SMALL_ANGLE: f64 = 0.1;

/// cos and sin of a small angle `delta` (|δ| < [`SMALL_ANGLE`]): 8th-order series, error
/// below 1e-16.
#[inline]
fn rotation(delta: f64) -> SinCos {
    let d2 = delta * delta;
    let c = 1.0 - d2 * 0.5 * (1.0 - d2 * INV[12] * (1.0 - d2 * INV[30] * (1.0 - d2 * INV[56])));
    let s = delta
        * (1.0 - d2 * INV[6] * (1.0 - d2 * INV[20] * (1.0 - d2 * INV[42] * (1.0 - d2 * INV[72]))));
    SinCos { sin: s, cos: c }
}

/// `sc` (sin and cos of some θ) rotated by the angle whose sin and cos are `r`.
#[inline]
fn rotate(sc: SinCos, r: SinCos) -> SinCos {
    SinCos {
        sin: sc.sin * r.cos + sc.cos * r.sin,
        cos: sc.cos * r.cos - sc.sin * r.sin,
    }
}

/// sin and cos of `θ + δ` from those of `θ` (a rotation for a small `δ`, else libm).
#[inline]
fn advance(sc: SinCos, theta: f64, delta: f64) -> SinCos {
    if delta.abs() >= SMALL_ANGLE {
        return SinCos::of(theta + delta);
    }
    rotate(sc, rotation(delta))
}

/// One IPMSM drive with its plant.
#[derive(Clone, Debug)]
pub struct Drive {
    dt: f64,
    np: f64,
    f: f64,
    reference: ReferenceGenerator,
    current: CurrentController,
    inverter: Inverter,
    plant: Ipmsm,
    hold: Hold,
    i_ref: Dq,
    t_ref: f64,
    theta: f64,
    sc: SinCos,
    ia: f64,
    ib: f64,
    omega_last: f64,
    steps: u64,
    /// Electrical speed the cached rotations are for, rad/s (NaN: none yet).
    rotation_we: f64,
    /// Rotation by half a step at `rotation_we`.
    r_half: SinCos,
    /// Rotation by a whole step at `rotation_we`.
    r_full: SinCos,
}

impl Drive {
    /// A drive at rest (zero current, angle 0) stepping every `dt` seconds.
    pub fn new(params: &MotorParams, dt: f64) -> Result<Drive, DriveError> {
        params.validate()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DriveError::Step(dt));
        }
        let wh = params.current_loop_bandwidth * dt;
        if wh >= 1.0 {
            return Err(DriveError::Bandwidth(wh));
        }
        let plant = PlantParams {
            r: params.r * params.r_plant_factor,
            ld: params.ld * params.ld_plant_factor,
            lq: params.lq * params.lq_plant_factor,
            phi_m: params.phi_m * params.phi_m_plant_factor,
            np: f64::from(params.np),
        };
        Ok(Drive {
            dt,
            np: f64::from(params.np),
            f: params.f,
            reference: ReferenceGenerator::new(params),
            current: CurrentController::new(
                params.r,
                params.ld,
                params.lq,
                params.phi_m,
                params.current_loop_bandwidth,
                dt,
                params.voltage_limit(),
            ),
            inverter: Inverter::new(params),
            plant: Ipmsm::new(plant, dt),
            hold: Hold {
                last: DriveMeasurement::default(),
                i_clip: ADC_RANGE * params.i_max,
                w_clip: ADC_RANGE * params.max_speed,
            },
            i_ref: Dq::default(),
            t_ref: 0.0,
            theta: 0.0,
            sc: SinCos::of(0.0),
            ia: 0.0,
            ib: 0.0,
            omega_last: 0.0,
            steps: 0,
            rotation_we: f64::NAN,
            r_half: SinCos::of(0.0),
            r_full: SinCos::of(0.0),
        })
    }

    /// Sets the true electrical angle (rad, q-on-a), e.g. the initial rotor position. The
    /// controller's held angle starts there too.
    pub fn set_theta(&mut self, theta_e: f64) {
        if theta_e.is_finite() {
            self.theta = wrap_2pi(theta_e);
            self.sc = SinCos::of(self.theta);
            self.hold.last.theta = self.theta;
            self.update_phase_currents();
        }
    }

    /// New torque reference (N·m) at measured mechanical speed `omega_r_meas` (rad/s), called
    /// at the vehicle rate. It is clamped to the torque available at that speed (current,
    /// voltage, torque and power limits) and turned into current references (MTPA or `i_d = 0`
    /// with field weakening). A non-finite input keeps the previous reference.
    pub fn set_torque_reference(&mut self, t_ref: f64, omega_r_meas: f64) {
        if !(t_ref.is_finite() && omega_r_meas.is_finite()) {
            return;
        }
        let (i, t) = self.reference.reference(t_ref, omega_r_meas);
        self.i_ref = i;
        self.t_ref = t;
    }

    /// The torque reference after clamping, N·m.
    pub fn torque_reference(&self) -> f64 {
        self.t_ref
    }

    /// The current reference, A.
    pub fn current_reference(&self) -> Dq {
        self.i_ref
    }

    /// Torque magnitude available in both directions at mechanical speed `omega_mech`
    /// (rad/s), N·m.
    pub fn max_torque(&self, omega_mech: f64) -> f64 {
        self.reference.max_torque(omega_mech)
    }

    /// True phase currents `(i_a, i_b)` now, A (for the sensor models).
    pub fn phase_currents(&self) -> (f64, f64) {
        (self.ia, self.ib)
    }

    /// True d-q currents now, A.
    pub fn currents(&self) -> Dq {
        self.plant.currents()
    }

    /// True electrical angle now, rad, wrapped to [0, 2π).
    pub fn theta_e(&self) -> f64 {
        self.theta
    }

    /// True electromagnetic torque now, N·m.
    pub fn torque(&self) -> f64 {
        self.plant.torque()
    }

    /// The plant's (true) parameters.
    pub fn plant_params(&self) -> &PlantParams {
        self.plant.params()
    }

    /// The control step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    fn update_phase_currents(&mut self) {
        let (a, b) = dq_to_ab(self.plant.currents(), self.sc);
        self.ia = a;
        self.ib = b;
    }

    /// One control step: the controller acts on `meas`, the plant integrates `dt` at the true
    /// mechanical speed `omega_mech` (rad/s; a non-finite value keeps the previous one).
    pub fn step(&mut self, meas: &DriveMeasurement, omega_mech: f64) -> DriveOutput {
        let m = self.hold.accept(meas);
        let we_meas = self.np * m.omega_r;
        let sc_meas = sincos(m.theta);
        let i_meas = ab_to_dq(m.ia, m.ib, sc_meas);
        let v_cmd = self.current.step(self.i_ref, i_meas, we_meas);
        let half = 0.5 * self.dt;
        let v_ab = inverse_park(v_cmd, advance(sc_meas, m.theta, we_meas * half));
        let v_ab = self.inverter.apply(v_ab, self.ia, self.ib);

        if omega_mech.is_finite() {
            self.omega_last = omega_mech;
        }
        let we = self.np * self.omega_last;
        // The true angle's rotation over half a step (to mid-step) and over the whole step;
        // the speed changes only when the vehicle plant steps, so both are kept until then.
        let small = (we * self.dt).abs() < SMALL_ANGLE;
        if we.to_bits() != self.rotation_we.to_bits() {
            self.rotation_we = we;
            self.r_half = rotation(we * half);
            // Twice the half-step angle: cos 2h = c² − s², sin 2h = 2 s c.
            let (c, s) = (self.r_half.cos, self.r_half.sin);
            self.r_full = SinCos {
                sin: 2.0 * s * c,
                cos: (c - s) * (c + s),
            };
        }
        let r_half = self.r_half;
        let sc_mid = if small {
            rotate(self.sc, r_half)
        } else {
            SinCos::of(self.theta + we * half)
        };
        let v_plant = park(v_ab, sc_mid);
        let te = self.plant.step(v_plant, we);

        let theta_old = self.theta;
        let th = self.theta + we * self.dt;
        self.theta = if (0.0..TAU).contains(&th) {
            th
        } else {
            wrap_2pi(th)
        };
        // Rotate sin/cos by the step's angle; recompute exactly now and then so that rounding
        // cannot drift (the rotation's error is ~1e-16 per step).
        self.steps += 1;
        self.sc = if self.steps % RESYNC_STEPS == 0 {
            SinCos::of(self.theta)
        } else if small {
            rotate(self.sc, self.r_full)
        } else {
            SinCos::of(theta_old + we * self.dt)
        };
        self.update_phase_currents();
        let i = self.plant.currents();
        DriveOutput {
            vd: v_cmd.d,
            vq: v_cmd.q,
            te,
            shaft_torque: te - self.f * self.omega_last,
            id: i.d,
            iq: i.q,
            id_ref: self.i_ref.d,
            iq_ref: self.i_ref.q,
        }
    }
}
