//! The nominal parameters the diagnoser's models use. They are *given to* the diagnoser (a
//! preset fit, or a scenario's overrides); they are not the plant's true values.

use crate::highlevel::error::{ConfigError, non_negative, positive};

/// Nominal vehicle parameters of the diagnoser's models (eqs. 1-9, 20), SI units.
///
/// Treads are **full** treads (wheel centre to wheel centre); the moment arm of a wheel about
/// the centre line, which eqs. (3), (6), (7) call `t_f`, `t_r`, is half of it (ERRATA,
/// section 2). [`Default`] is a ~1850 kg sedan with chosen round numbers for tests; real runs
/// pass numbers fitted to the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleModelParams {
    /// `mass`: total vehicle mass m, kg (eqs. 1-2, 11-13, 20).
    pub mass: f64,
    /// `sprung_mass`: sprung mass m_s, kg (eq. 8 weight transfer).
    pub sprung_mass: f64,
    /// `lf`: centre of gravity to front axle l_f, m.
    pub lf: f64,
    /// `lr`: centre of gravity to rear axle l_r, m.
    pub lr: f64,
    /// `track_f`: full front tread, m.
    pub track_f: f64,
    /// `track_r`: full rear tread, m.
    pub track_r: f64,
    /// `h_s`: sprung-mass centre-of-gravity height h_s, m (eq. 8).
    pub h_s: f64,
    /// `i_z`: yaw inertia I_z, kg·m² (eqs. 3, 20).
    pub i_z: f64,
    /// `r_eff`: effective rolling radius r_eff, m (eqs. 6, 9).
    pub r_eff: f64,
    /// `i_w`: spin inertia of one wheel including the motor rotor I_ω, kg·m² (eq. 9).
    pub i_w: f64,
    /// `k_x`: nominal longitudinal tanh-tire factor (eq. 4), dimensionless. r9-r12 use it as
    /// the "known value" of eq. (25); r1-r4 start from it and estimate it online (eq. 13).
    pub k_x: f64,
    /// `eps_x`: longitudinal tanh-tire slip factor ε_x (eq. 4), dimensionless.
    pub eps_x: f64,
    /// `eps_x_load`: load sensitivity of the slip factor, dimensionless: wheel i uses
    /// `ε_x (1 + eps_x_load (F_z,i / F_z0 − 1))` with `F_z0 = m g / 4`, so that the slip stiffness
    /// per unit load follows the tire's (a Magic Formula tire's `K_x / F_z` falls by ~10 % from
    /// the outer to the inner wheels in a 0.3 g turn; eq. 4 keeps it constant). 0 gives eq. (4).
    pub eps_x_load: f64,
    /// `k_y`: lateral tanh-tire factor (eq. 5), dimensionless.
    pub k_y: f64,
    /// `eps_y`: lateral tanh-tire slip factor ε_y (eq. 5), 1/rad.
    pub eps_y: f64,
    /// `c_alpha_f`: cornering stiffness of the front axle (both wheels) C_αf, N/rad (eq. 20).
    pub c_alpha_f: f64,
    /// `c_alpha_r`: cornering stiffness of the rear axle (both wheels) C_αr, N/rad (eq. 20).
    pub c_alpha_r: f64,
    /// `k_f`: share of the lateral weight shift carried by the front axle (eq. 8), 0..1.
    pub k_f: f64,
    /// `k_r`: share of the lateral weight shift carried by the rear axle (eq. 8), 0..1.
    pub k_r: f64,
    /// `g`: gravitational acceleration, m/s².
    pub g: f64,
    /// `f_roll`: rolling-resistance coefficient, dimensionless: `M_yrr = f_roll F_z r_eff`
    /// (eq. 9). The paper drops M_yrr (section 2.4); 0 gives its form.
    pub f_roll: f64,
    /// `f_roll_speed`: speed term of the rolling-resistance coefficient, s/m:
    /// `f = f_roll + f_roll_speed |v_x|` (Gillespie, *Fundamentals of Vehicle Dynamics*, ch. 4:
    /// `f = f_0 (1 + v / 160 km/h)`). 0 gives a constant coefficient.
    pub f_roll_speed: f64,
    /// `aero_drag`: aerodynamic drag factor `ρ c_d A / 2`, kg/m, so that the drag force is
    /// `aero_drag v_x²`. Eq. (11) neglects it; the `k_x` regression adds it to `m a_x` (at
    /// 130 km/h it is most of the drive force). 0 gives the paper's form.
    pub aero_drag: f64,
    /// `drive_friction`: viscous friction of each in-wheel drive (bearings, seals, iron
    /// losses), N·m·s/rad: the shaft delivers `T_m − F ω` of the commanded `T_m` (the friction
    /// coefficient `F` of the motor's parameter table, seed paper Table 4), so eq. (9) becomes
    /// `I_ω ω̇ = T_m − F ω − r_eff F_x − M_yrr`. At 100 km/h and `F = 0.02` it is 1.8 N·m, a
    /// wheel acceleration of 1.4 rad/s² on every wheel residual. 0 gives the paper's form.
    pub drive_friction: f64,
    /// `compliance_steer_f`: lateral-force compliance steer of each front wheel, rad/N: the
    /// wheel turns by `δ − e F_y` (steering system and bushing compliance, Gillespie ch. 6), used
    /// for the front wheel-frame speeds of the slips. 0: rigid steering.
    pub compliance_steer_f: f64,
}

impl Default for VehicleModelParams {
    /// A ~1850 kg sedan (chosen: test numbers of the lead's design notes; the tire factors are
    /// placeholders until the fit to the plant's Pacejka tire).
    fn default() -> Self {
        VehicleModelParams {
            mass: 1850.0,
            // chosen: 4 x 60 kg unsprung (wheel, brake, in-wheel motor stator and housing).
            sprung_mass: 1610.0,
            lf: 1.4,
            lr: 1.5,
            track_f: 1.6,
            track_r: 1.6,
            h_s: 0.55,
            i_z: 3000.0,
            r_eff: 0.32,
            i_w: 1.3,
            k_x: 1.0,
            eps_x: 17.0,
            eps_x_load: 0.0,
            k_y: 0.9,
            eps_y: 10.0,
            // chosen: about k_y ε_y F_z,axle with a mild understeer (rear stiffer).
            c_alpha_f: 85_000.0,
            c_alpha_r: 95_000.0,
            k_f: 0.55,
            k_r: 0.45,
            g: 9.806_65,
            // Wong, Theory of Ground Vehicles, 4th ed., table 1.1: passenger-car tires on
            // concrete 0.010-0.015.
            f_roll: 0.010,
            f_roll_speed: 0.0,
            aero_drag: 0.0,
            drive_friction: 0.0,
            compliance_steer_f: 0.0,
        }
    }
}

impl VehicleModelParams {
    /// Wheelbase l = l_f + l_r, m.
    #[inline]
    pub fn wheelbase(&self) -> f64 {
        self.lf + self.lr
    }

    /// Half treads `[front, rear]`: the wheel's lateral moment arm of eqs. (3), (6), (7), m.
    #[inline]
    pub fn half_tracks(&self) -> [f64; 2] {
        [0.5 * self.track_f, 0.5 * self.track_r]
    }

    /// Overrides one parameter by the name given on its field (`mass`, `lf`, ...).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ConfigError> {
        let slot = match name {
            "mass" => &mut self.mass,
            "sprung_mass" => &mut self.sprung_mass,
            "lf" => &mut self.lf,
            "lr" => &mut self.lr,
            "track_f" => &mut self.track_f,
            "track_r" => &mut self.track_r,
            "h_s" => &mut self.h_s,
            "i_z" => &mut self.i_z,
            "r_eff" => &mut self.r_eff,
            "i_w" => &mut self.i_w,
            "k_x" => &mut self.k_x,
            "eps_x" => &mut self.eps_x,
            "k_y" => &mut self.k_y,
            "eps_y" => &mut self.eps_y,
            "c_alpha_f" => &mut self.c_alpha_f,
            "c_alpha_r" => &mut self.c_alpha_r,
            "g" => &mut self.g,
            "eps_x_load" => {
                if !value.is_finite() || value.abs() >= 1.0 {
                    return Err(ConfigError::invalid(name, "must be finite, |x| < 1"));
                }
                self.eps_x_load = value;
                return Ok(());
            }
            "k_f" | "k_r" | "f_roll" | "f_roll_speed" | "aero_drag" | "drive_friction"
            | "compliance_steer_f" => {
                let v = non_negative(name, value)?;
                match name {
                    "k_f" => self.k_f = v,
                    "k_r" => self.k_r = v,
                    "f_roll" => self.f_roll = v,
                    "f_roll_speed" => self.f_roll_speed = v,
                    "drive_friction" => self.drive_friction = v,
                    "compliance_steer_f" => self.compliance_steer_f = v,
                    _ => self.aero_drag = v,
                }
                return Ok(());
            }
            _ => return Err(ConfigError::unknown(name)),
        };
        *slot = positive(name, value)?;
        Ok(())
    }

    /// Checks the consistency that single overrides cannot: `sprung_mass <= mass`,
    /// `k_f, k_r <= 1`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positives = [
            ("mass", self.mass),
            ("sprung_mass", self.sprung_mass),
            ("lf", self.lf),
            ("lr", self.lr),
            ("track_f", self.track_f),
            ("track_r", self.track_r),
            ("h_s", self.h_s),
            ("i_z", self.i_z),
            ("r_eff", self.r_eff),
            ("i_w", self.i_w),
            ("k_x", self.k_x),
            ("eps_x", self.eps_x),
            ("k_y", self.k_y),
            ("eps_y", self.eps_y),
            ("c_alpha_f", self.c_alpha_f),
            ("c_alpha_r", self.c_alpha_r),
            ("g", self.g),
        ];
        for (k, v) in positives {
            positive(k, v)?;
        }
        for (k, v) in [("k_f", self.k_f), ("k_r", self.k_r)] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(ConfigError::invalid(k, "must lie in [0, 1]"));
            }
        }
        non_negative("f_roll", self.f_roll)?;
        non_negative("f_roll_speed", self.f_roll_speed)?;
        non_negative("drive_friction", self.drive_friction)?;
        if !(self.eps_x_load.is_finite() && self.eps_x_load.abs() < 1.0) {
            return Err(ConfigError::invalid(
                "eps_x_load",
                "must be finite, |x| < 1",
            ));
        }
        non_negative("aero_drag", self.aero_drag)?;
        non_negative("compliance_steer_f", self.compliance_steer_f)?;
        if self.sprung_mass > self.mass {
            return Err(ConfigError::invalid("sprung_mass", "must not exceed mass"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::highlevel::error::ConfigErrorKind;

    #[test]
    fn overrides_by_name_and_rejects_bad_keys_and_values() {
        let mut p = VehicleModelParams::default();
        p.set("mass", 2000.0).unwrap();
        p.set("k_f", 0.6).unwrap();
        assert_eq!(p.mass, 2000.0);
        assert_eq!(p.k_f, 0.6);
        let e = p.set("masss", 1.0).unwrap_err();
        assert_eq!((e.kind(), e.key()), (ConfigErrorKind::UnknownKey, "masss"));
        let e = p.set("i_w", -1.0).unwrap_err();
        assert_eq!((e.kind(), e.key()), (ConfigErrorKind::InvalidValue, "i_w"));
        assert!(p.set("lf", f64::NAN).is_err());
        // The slip factor's load sensitivity may be negative, not beyond ±1.
        p.set("eps_x_load", -0.3).unwrap();
        p.set("drive_friction", 0.01).unwrap();
        assert_eq!((p.eps_x_load, p.drive_friction), (-0.3, 0.01));
        let e = p.set("eps_x_load", 1.5).unwrap_err();
        assert_eq!(
            (e.kind(), e.key()),
            (ConfigErrorKind::InvalidValue, "eps_x_load")
        );
        assert_eq!(
            p.set("drive_friction", -1.0).unwrap_err().key(),
            "drive_friction"
        );
        assert!(p.validate().is_ok());
        p.sprung_mass = 2500.0;
        assert_eq!(p.validate().unwrap_err().key(), "sprung_mass");
    }
}
