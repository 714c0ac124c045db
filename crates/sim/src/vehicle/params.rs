//! Vehicle parameters: chassis, suspension, aerodynamics, rolling resistance and the Pacejka
//! tire, all plain SI numbers deserialised from a `[vehicle]` preset (`presets/vehicle/*.toml`).
//!
//! Conventions: ISO 8855 axes (x forward, y left, z up); tracks are FULL tracks (the moment arm
//! of a wheel about the centre line is half of it); `mass` is the whole vehicle including the
//! four unsprung masses; `lf`, `lr` and `cg_height` locate the CG of the whole vehicle.

use serde::{Deserialize, Serialize};

use super::tire::MagicFormula;

/// Standard gravity (m/s²), ISO 80000-3.
pub const GRAVITY: f64 = 9.80665;

/// A parameter set that does not describe a physical vehicle.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("vehicle parameter {field} = {value}: {reason}")]
pub struct ParamError {
    /// The offending field (as named in the preset), or `mu`, `vx0`, `rotor_inertia`.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must satisfy.
    pub reason: &'static str,
}

/// Everything the vehicle plant needs to know about the car. Every field is SI.
///
/// Tire coefficients follow the Pacejka 2002 (MF 5.2) Magic Formula, Pacejka, *Tire and Vehicle
/// Dynamics*, 3rd ed. (2012), sec. 4.3.2, without camber, turn slip and the horizontal/vertical
/// shifts (ply-steer, conicity: a symmetric car must not pull). Lateral coefficients are given
/// with the sign that makes `F_y = +K_y α` for the slip angle defined in [`super::tire`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Total vehicle mass including the four unsprung masses (kg).
    pub mass: f64,
    /// Unsprung mass of one corner: wheel, tire, hub, brake, upright, motor stator share (kg).
    pub unsprung_mass: f64,
    /// Distance from the CG to the front axle (m).
    pub lf: f64,
    /// Distance from the CG to the rear axle (m).
    pub lr: f64,
    /// Front track, full (m).
    pub track_front: f64,
    /// Rear track, full (m).
    pub track_rear: f64,
    /// CG height of the whole vehicle above the road (m).
    pub cg_height: f64,
    /// Front roll-centre height above the road (m).
    pub roll_centre_height_front: f64,
    /// Rear roll-centre height above the road (m).
    pub roll_centre_height_rear: f64,
    /// Yaw moment of inertia of the whole vehicle about the vertical axis through the CG (kg·m²).
    pub yaw_inertia: f64,
    /// Effective rolling radius (m): wheel-centre speed / spin speed of a free-rolling wheel.
    pub wheel_radius: f64,
    /// Spin inertia of tire + rim + hub + brake disc about the wheel axis, without the motor
    /// rotor (kg·m²).
    pub wheel_inertia: f64,
    /// Aerodynamic drag coefficient `C_d` (-).
    pub drag_coefficient: f64,
    /// Frontal area `A` (m²).
    pub frontal_area: f64,
    /// Air density `ρ` (kg/m³).
    pub air_density: f64,
    /// Rolling resistance coefficient at zero speed `f_0` (-).
    pub rolling_resistance: f64,
    /// Speed dependence of rolling resistance `f_1` in `f = f_0 + f_1 |ω r|` (s/m).
    pub rolling_resistance_speed: f64,
    /// Wheel-periphery speed below which the rolling-resistance moment fades smoothly to zero,
    /// so that it can stop a wheel but never turn it backwards (m/s).
    pub rolling_resistance_fade_speed: f64,
    /// Share of the elastic roll moment taken by the front axle (-), 0..1.
    pub roll_stiffness_front_share: f64,
    /// Undamped natural frequency of the sprung-mass roll mode (Hz).
    pub roll_frequency: f64,
    /// Damping ratio of the roll mode (-).
    pub roll_damping_ratio: f64,
    /// Undamped natural frequency of the sprung-mass pitch mode (Hz).
    pub pitch_frequency: f64,
    /// Damping ratio of the pitch mode (-).
    pub pitch_damping_ratio: f64,
    /// Lateral-force compliance steer of each front wheel: steer angle change per newton of its
    /// lateral force, positive toward understeer (rad/N).
    pub compliance_steer_front: f64,
    /// Tire nominal load `F_z0` (N).
    pub tire_fz0: f64,
    /// Longitudinal shape factor `p_Cx1` (-).
    pub tire_pcx1: f64,
    /// Longitudinal friction at nominal load `p_Dx1` (-), on the reference surface.
    pub tire_pdx1: f64,
    /// Variation of longitudinal friction with load `p_Dx2` (-).
    pub tire_pdx2: f64,
    /// Longitudinal curvature at nominal load `p_Ex1` (-).
    pub tire_pex1: f64,
    /// Variation of longitudinal curvature with load `p_Ex2` (-).
    pub tire_pex2: f64,
    /// Variation of longitudinal curvature with load squared `p_Ex3` (-).
    pub tire_pex3: f64,
    /// Slip stiffness `K_x/F_z` at nominal load `p_Kx1` (-).
    pub tire_pkx1: f64,
    /// Variation of slip stiffness with load `p_Kx2` (-).
    pub tire_pkx2: f64,
    /// Exponent of slip stiffness with load `p_Kx3` (-).
    pub tire_pkx3: f64,
    /// Lateral shape factor `p_Cy1` (-).
    pub tire_pcy1: f64,
    /// Lateral friction at nominal load `p_Dy1` (-), on the reference surface.
    pub tire_pdy1: f64,
    /// Variation of lateral friction with load `p_Dy2` (-).
    pub tire_pdy2: f64,
    /// Lateral curvature at nominal load `p_Ey1` (-).
    pub tire_pey1: f64,
    /// Variation of lateral curvature with load `p_Ey2` (-).
    pub tire_pey2: f64,
    /// Maximum cornering stiffness `K_y/F_z0` `p_Ky1` (-).
    pub tire_pky1: f64,
    /// Load at which cornering stiffness peaks, in units of `F_z0`, `p_Ky2` (-).
    pub tire_pky2: f64,
    /// Combined slip: `F_x` reduction stiffness `r_Bx1` (-).
    pub tire_rbx1: f64,
    /// Combined slip: its variation with `κ`, `r_Bx2` (-).
    pub tire_rbx2: f64,
    /// Combined slip: `F_x` reduction shape `r_Cx1` (-).
    pub tire_rcx1: f64,
    /// Combined slip: `F_y` reduction stiffness `r_By1` (-).
    pub tire_rby1: f64,
    /// Combined slip: its variation with `α`, `r_By2` (-).
    pub tire_rby2: f64,
    /// Combined slip: `F_y` reduction shape `r_Cy1` (-).
    pub tire_rcy1: f64,
    /// Longitudinal relaxation length `σ_κ` (m).
    pub tire_relaxation_long: f64,
    /// Lateral relaxation length `σ_α` (m).
    pub tire_relaxation_lat: f64,
    /// Longitudinal carcass damping, in parallel with the carcass spring `K_x/σ_κ` (N·s/m).
    pub tire_damping_long: f64,
    /// Lateral carcass damping, in parallel with the carcass spring `K_y/σ_α` (N·s/m).
    pub tire_damping_lat: f64,
    /// Speed `V_low` above which both carcass dampings are switched off (m/s). They fade as
    /// `½ (1 + cos(π |V_cx| / V_low))`, MF-Tyre's low-speed damping (Pacejka 3rd ed. sec. 8.6).
    /// At speed the relaxation itself damps the tread (rate `|V_cx|/σ`), and a damping kept on
    /// would turn the slip-to-force gain `K - d |V_cx|` negative above `K/d`.
    pub tire_damping_fade_speed: f64,
}

/// `Err` unless `ok`.
fn check(
    ok: bool,
    field: &'static str,
    value: f64,
    reason: &'static str,
) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError {
            field,
            value,
            reason,
        })
    }
}

impl VehicleParams {
    /// Every field with its name, for the finiteness check.
    fn named_fields(&self) -> [(&'static str, f64); 53] {
        [
            ("mass", self.mass),
            ("unsprung_mass", self.unsprung_mass),
            ("lf", self.lf),
            ("lr", self.lr),
            ("track_front", self.track_front),
            ("track_rear", self.track_rear),
            ("cg_height", self.cg_height),
            ("roll_centre_height_front", self.roll_centre_height_front),
            ("roll_centre_height_rear", self.roll_centre_height_rear),
            ("yaw_inertia", self.yaw_inertia),
            ("wheel_radius", self.wheel_radius),
            ("wheel_inertia", self.wheel_inertia),
            ("drag_coefficient", self.drag_coefficient),
            ("frontal_area", self.frontal_area),
            ("air_density", self.air_density),
            ("rolling_resistance", self.rolling_resistance),
            ("rolling_resistance_speed", self.rolling_resistance_speed),
            (
                "rolling_resistance_fade_speed",
                self.rolling_resistance_fade_speed,
            ),
            (
                "roll_stiffness_front_share",
                self.roll_stiffness_front_share,
            ),
            ("roll_frequency", self.roll_frequency),
            ("roll_damping_ratio", self.roll_damping_ratio),
            ("pitch_frequency", self.pitch_frequency),
            ("pitch_damping_ratio", self.pitch_damping_ratio),
            ("compliance_steer_front", self.compliance_steer_front),
            ("tire_fz0", self.tire_fz0),
            ("tire_pcx1", self.tire_pcx1),
            ("tire_pdx1", self.tire_pdx1),
            ("tire_pdx2", self.tire_pdx2),
            ("tire_pex1", self.tire_pex1),
            ("tire_pex2", self.tire_pex2),
            ("tire_pex3", self.tire_pex3),
            ("tire_pkx1", self.tire_pkx1),
            ("tire_pkx2", self.tire_pkx2),
            ("tire_pkx3", self.tire_pkx3),
            ("tire_pcy1", self.tire_pcy1),
            ("tire_pdy1", self.tire_pdy1),
            ("tire_pdy2", self.tire_pdy2),
            ("tire_pey1", self.tire_pey1),
            ("tire_pey2", self.tire_pey2),
            ("tire_pky1", self.tire_pky1),
            ("tire_pky2", self.tire_pky2),
            ("tire_rbx1", self.tire_rbx1),
            ("tire_rbx2", self.tire_rbx2),
            ("tire_rcx1", self.tire_rcx1),
            ("tire_rby1", self.tire_rby1),
            ("tire_rby2", self.tire_rby2),
            ("tire_rcy1", self.tire_rcy1),
            ("tire_relaxation_long", self.tire_relaxation_long),
            ("tire_relaxation_lat", self.tire_relaxation_lat),
            ("tire_damping_long", self.tire_damping_long),
            ("tire_damping_lat", self.tire_damping_lat),
            ("tire_damping_fade_speed", self.tire_damping_fade_speed),
            ("wheelbase (lf + lr)", self.lf + self.lr),
        ]
    }

    /// Checks that the parameters describe a physical vehicle.
    ///
    /// # Errors
    ///
    /// The first violated condition, naming the field: every field finite; masses, lengths,
    /// inertias, frequencies, relaxation lengths and the tire's main coefficients positive;
    /// `0 < l_f < L` (both `lf`, `lr` positive); four unsprung masses lighter than the car;
    /// sprung CG above the road, roll centres below it, sprung CG within the wheelbase;
    /// `0 ≤ roll_stiffness_front_share ≤ 1`; Magic Formula curvatures `≤ 1`; friction and slip
    /// stiffness positive for loads up to `4 F_z0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, value) in self.named_fields() {
            check(value.is_finite(), field, value, "must be finite")?;
        }
        let positive = [
            ("mass", self.mass),
            ("lf", self.lf),
            ("lr", self.lr),
            ("track_front", self.track_front),
            ("track_rear", self.track_rear),
            ("cg_height", self.cg_height),
            ("yaw_inertia", self.yaw_inertia),
            ("wheel_radius", self.wheel_radius),
            ("wheel_inertia", self.wheel_inertia),
            (
                "rolling_resistance_fade_speed",
                self.rolling_resistance_fade_speed,
            ),
            ("roll_frequency", self.roll_frequency),
            ("pitch_frequency", self.pitch_frequency),
            ("tire_fz0", self.tire_fz0),
            ("tire_pcx1", self.tire_pcx1),
            ("tire_pdx1", self.tire_pdx1),
            ("tire_pkx1", self.tire_pkx1),
            ("tire_pcy1", self.tire_pcy1),
            ("tire_pdy1", self.tire_pdy1),
            ("tire_pky1", self.tire_pky1),
            ("tire_pky2", self.tire_pky2),
            ("tire_rcx1", self.tire_rcx1),
            ("tire_rcy1", self.tire_rcy1),
            ("tire_relaxation_long", self.tire_relaxation_long),
            ("tire_relaxation_lat", self.tire_relaxation_lat),
            ("tire_damping_fade_speed", self.tire_damping_fade_speed),
        ];
        for (field, value) in positive {
            check(value > 0.0, field, value, "must be positive")?;
        }
        let non_negative = [
            ("unsprung_mass", self.unsprung_mass),
            ("drag_coefficient", self.drag_coefficient),
            ("frontal_area", self.frontal_area),
            ("air_density", self.air_density),
            ("rolling_resistance", self.rolling_resistance),
            ("rolling_resistance_speed", self.rolling_resistance_speed),
            ("roll_damping_ratio", self.roll_damping_ratio),
            ("pitch_damping_ratio", self.pitch_damping_ratio),
            ("tire_rbx1", self.tire_rbx1),
            ("tire_rby1", self.tire_rby1),
            ("tire_damping_long", self.tire_damping_long),
            ("tire_damping_lat", self.tire_damping_lat),
        ];
        for (field, value) in non_negative {
            check(value >= 0.0, field, value, "must not be negative")?;
        }
        check(
            4.0 * self.unsprung_mass < self.mass,
            "unsprung_mass",
            self.unsprung_mass,
            "four unsprung masses must weigh less than the vehicle",
        )?;
        check(
            (0.0..=1.0).contains(&self.roll_stiffness_front_share),
            "roll_stiffness_front_share",
            self.roll_stiffness_front_share,
            "must lie in [0, 1]",
        )?;
        check(
            self.sprung_cg_height() > 0.0,
            "cg_height",
            self.cg_height,
            "leaves the sprung mass's CG below the road (unsprung masses sit at wheel_radius)",
        )?;
        let h_s = self.sprung_cg_height();
        for (field, value) in [
            ("roll_centre_height_front", self.roll_centre_height_front),
            ("roll_centre_height_rear", self.roll_centre_height_rear),
        ] {
            check(
                value < h_s && value > -h_s,
                field,
                value,
                "must lie between minus and plus the sprung-mass CG height",
            )?;
        }
        check(
            self.sprung_cg_to_front() > 0.0 && self.sprung_cg_to_rear() > 0.0,
            "unsprung_mass",
            self.unsprung_mass,
            "puts the sprung-mass CG outside the wheelbase",
        )?;
        for (field, value) in [("tire_pex1", self.tire_pex1), ("tire_pey1", self.tire_pey1)] {
            check(
                value <= 1.0,
                field,
                value,
                "Magic Formula curvature must not exceed 1",
            )?;
        }
        let dfz_max = 3.0; // 4 F_z0: beyond any wheel load of this car
        check(
            self.tire_pdx1 + self.tire_pdx2 * dfz_max > 0.0
                && self.tire_pdx1 - self.tire_pdx2 > 0.0,
            "tire_pdx2",
            self.tire_pdx2,
            "makes the longitudinal friction vanish at a load up to 4 F_z0",
        )?;
        check(
            self.tire_pdy1 + self.tire_pdy2 * dfz_max > 0.0
                && self.tire_pdy1 - self.tire_pdy2 > 0.0,
            "tire_pdy2",
            self.tire_pdy2,
            "makes the lateral friction vanish at a load up to 4 F_z0",
        )?;
        check(
            self.tire_pkx1 - self.tire_pkx2 > 0.0
                && self.tire_pkx1 + self.tire_pkx2 * dfz_max > 0.0,
            "tire_pkx2",
            self.tire_pkx2,
            "makes the slip stiffness vanish at a load up to 4 F_z0",
        )?;
        Ok(())
    }

    /// Wheelbase `L = l_f + l_r` (m).
    #[inline]
    pub fn wheelbase(&self) -> f64 {
        self.lf + self.lr
    }

    /// Sprung mass `m_s = m - 4 m_u` (kg).
    #[inline]
    pub fn sprung_mass(&self) -> f64 {
        self.mass - 4.0 * self.unsprung_mass
    }

    /// CG height of the sprung mass (m): `m h = m_s h_s + 4 m_u r`, the unsprung masses having
    /// their CG at the wheel centre.
    pub fn sprung_cg_height(&self) -> f64 {
        (self.mass * self.cg_height - 4.0 * self.unsprung_mass * self.wheel_radius)
            / self.sprung_mass()
    }

    /// Distance from the front axle back to the sprung-mass CG (m). Two unsprung masses sit on
    /// each axle, so the sprung CG is where `m_s a_s + 2 m_u L = m l_f`.
    pub fn sprung_cg_to_front(&self) -> f64 {
        (self.mass * self.lf - 2.0 * self.unsprung_mass * self.wheelbase()) / self.sprung_mass()
    }

    /// Distance from the sprung-mass CG back to the rear axle (m).
    pub fn sprung_cg_to_rear(&self) -> f64 {
        self.wheelbase() - self.sprung_cg_to_front()
    }

    /// Static wheel loads (N) on a flat road, FL, FR, RL, RR: `m g l_r / (2L)` front,
    /// `m g l_f / (2L)` rear. `mass` includes the unsprung masses, so they are in these loads.
    pub fn static_wheel_loads(&self) -> [f64; 4] {
        let w = self.mass * GRAVITY / (2.0 * self.wheelbase());
        let front = w * self.lr;
        let rear = w * self.lf;
        [front, front, rear, rear]
    }

    /// The tire model built from the `tire_*` coefficients.
    pub fn tire(&self) -> MagicFormula {
        MagicFormula::from_params(self)
    }

    /// Front-axle cornering stiffness (N/rad): both tires at static load.
    pub fn cornering_stiffness_front(&self) -> f64 {
        2.0 * self
            .tire()
            .cornering_stiffness(self.static_wheel_loads()[0])
    }

    /// Rear-axle cornering stiffness (N/rad): both tires at static load.
    pub fn cornering_stiffness_rear(&self) -> f64 {
        2.0 * self
            .tire()
            .cornering_stiffness(self.static_wheel_loads()[2])
    }

    /// Understeer gradient `K_us` (rad/(m/s²)) of the linear single-track model at static
    /// loads, `δ = L/R + K_us a_y` (Gillespie, *Fundamentals of Vehicle Dynamics*, eq. 6-15):
    /// `K_us = m/L (l_r/C_f - l_f/C_r) + e_f m l_r/(2L)`, the last term being the front
    /// lateral-force compliance steer (Gillespie sec. 6, "compliance steer").
    pub fn understeer_gradient(&self) -> f64 {
        let l = self.wheelbase();
        self.mass / l
            * (self.lr / self.cornering_stiffness_front()
                - self.lf / self.cornering_stiffness_rear())
            + self.compliance_steer_front * self.mass * self.lr / (2.0 * l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::{self, PresetKind};

    fn e_class() -> VehicleParams {
        preset::load(PresetKind::Vehicle, "e-class-sedan").unwrap()
    }

    #[test]
    fn preset_loads_and_is_valid() {
        let p = e_class();
        p.validate().unwrap();
        assert!((1800.0..=1900.0).contains(&p.mass));
    }

    #[test]
    fn static_loads_sum_to_weight_and_balance_moments() {
        let p = e_class();
        let fz = p.static_wheel_loads();
        let sum: f64 = fz.iter().sum();
        assert!((sum - p.mass * GRAVITY).abs() < 1e-9 * sum);
        // Moment about the CG: front loads * lf = rear loads * lr.
        assert!(((fz[0] + fz[1]) * p.lf - (fz[2] + fz[3]) * p.lr).abs() < 1e-9 * sum);
    }

    #[test]
    fn sprung_mass_geometry_recombines_to_the_whole_vehicle() {
        let p = e_class();
        let (ms, mu) = (p.sprung_mass(), p.unsprung_mass);
        let h = (ms * p.sprung_cg_height() + 4.0 * mu * p.wheel_radius) / p.mass;
        assert!((h - p.cg_height).abs() < 1e-12);
        let lf = (ms * p.sprung_cg_to_front() + 2.0 * mu * p.wheelbase()) / p.mass;
        assert!((lf - p.lf).abs() < 1e-12);
    }

    #[test]
    fn validate_names_the_bad_field() {
        let mut p = e_class();
        p.lf = -0.1;
        assert_eq!(p.validate().unwrap_err().field, "lf");
        let mut p = e_class();
        p.mass = f64::NAN;
        assert_eq!(p.validate().unwrap_err().field, "mass");
        let mut p = e_class();
        p.unsprung_mass = p.mass;
        assert_eq!(p.validate().unwrap_err().field, "unsprung_mass");
        let mut p = e_class();
        p.roll_stiffness_front_share = 1.5;
        let e = p.validate().unwrap_err();
        assert_eq!(e.field, "roll_stiffness_front_share");
        assert!(e.to_string().contains("roll_stiffness_front_share"), "{e}");
    }

    #[test]
    fn unknown_preset_field_is_rejected() {
        let mut over = toml::Table::new();
        over.insert("masss".into(), toml::Value::Float(1.0));
        let p = preset::Preset::builtin(PresetKind::Vehicle, "e-class-sedan").unwrap();
        let e = p
            .build::<VehicleParams>(PresetKind::Vehicle, &over)
            .unwrap_err()
            .to_string();
        assert!(e.contains("masss"), "{e}");
    }

    #[test]
    fn understeer_gradient_is_that_of_a_mildly_understeering_sedan() {
        // Passenger cars: roughly 1-4 deg/g (Gillespie ch. 6); in rad/(m/s²):
        let k = e_class().understeer_gradient();
        let deg_per_g = k.to_degrees() * GRAVITY;
        assert!((1.0..=4.0).contains(&deg_per_g), "{deg_per_g} deg/g");
    }
}
