//! The nominal parameters handed to the diagnoser, derived from the presets the way an
//! engineer derives them from a vehicle's data sheet: geometry and masses as specified, the
//! diagnoser's tanh tire model (eqs. 4-5) fitted to the plant's Magic Formula tire (the seed
//! paper's figure 2), effective axle cornering stiffnesses for the bicycle model (eq. 20), the
//! motor's nominal (cold, datasheet) electrical constants. The plant itself keeps its own,
//! richer models (load-transfer dynamics, transient slip, combined slip, compliance steer,
//! hot winding and magnet), so the diagnoser's model error is real.
//!
//! ## The tire fit (figure 2)
//!
//! `F = k F_z tanh(ε s)` is fitted to the Magic Formula at the mean static wheel load, on a
//! road of `μ = 1`, over slips `s ∈ [0, s_max]` (`κ` up to 0.3 longitudinally, `α` up to
//! 0.3 rad laterally). The slope at zero is matched exactly, `k ε = C / F_z` with `C` the
//! Magic Formula's slip (cornering) stiffness, because the residuals live in the small-slip
//! range where a slope error becomes a force error proportional to the drive torque; `k` (the
//! saturation level) then minimises the squared force error over the range (golden-section
//! search, the error being unimodal in `k`).

use crate::drive::MotorParams;
use crate::vehicle::{GRAVITY, MagicFormula, VehicleParams};
use wheeldiag_core::vehicle::VehicleModelParams;

/// Largest longitudinal slip of the fit, -.
pub const FIT_KAPPA_MAX: f64 = 0.3;
/// Largest slip angle of the fit, rad.
pub const FIT_ALPHA_MAX: f64 = 0.3;
const FIT_POINTS: usize = 121;

/// A fitted tanh tire curve and how well it fits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TanhFit {
    /// `k` of eq. (4) or (5), -.
    pub k: f64,
    /// `ε` of eq. (4) or (5), 1/(unit of slip).
    pub eps: f64,
    /// Load the fit was made at, N.
    pub fz: f64,
    /// Largest slip of the fit range.
    pub slip_max: f64,
    /// RMS force error over the range, N.
    pub rms_error: f64,
    /// Largest force error over the range, N.
    pub max_error: f64,
}

impl TanhFit {
    /// The fitted force at slip `s` (N).
    pub fn force(&self, s: f64) -> f64 {
        self.k * self.fz * (self.eps * s).tanh()
    }
}

fn fit(curve: impl Fn(f64) -> f64, slope: f64, fz: f64, slip_max: f64) -> TanhFit {
    let slips: Vec<f64> = (0..FIT_POINTS)
        .map(|i| slip_max * i as f64 / (FIT_POINTS - 1) as f64)
        .collect();
    let target: Vec<f64> = slips.iter().map(|s| curve(*s)).collect();
    let sse = |k: f64| -> f64 {
        let eps = slope / (k * fz);
        slips
            .iter()
            .zip(&target)
            .map(|(s, f)| (k * fz * (eps * s).tanh() - f).powi(2))
            .sum()
    };
    let peak = target.iter().cloned().fold(0.0, f64::max) / fz;
    let (mut lo, mut hi) = (0.3 * peak, 2.0 * peak);
    let g = 0.618_033_988_749_894_8;
    for _ in 0..80 {
        let a = hi - g * (hi - lo);
        let b = lo + g * (hi - lo);
        if sse(a) < sse(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    let k = 0.5 * (lo + hi);
    let eps = slope / (k * fz);
    let errors: Vec<f64> = slips
        .iter()
        .zip(&target)
        .map(|(s, f)| k * fz * (eps * s).tanh() - f)
        .collect();
    TanhFit {
        k,
        eps,
        fz,
        slip_max,
        rms_error: (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt(),
        max_error: errors.iter().fold(0.0, |m, e| m.max(e.abs())),
    }
}

/// Mean static wheel load of the vehicle, N.
fn mean_static_load(v: &VehicleParams) -> f64 {
    v.static_wheel_loads().iter().sum::<f64>() / 4.0
}

/// The longitudinal tanh fit (eq. 4) to the plant's tire.
pub fn longitudinal_fit(v: &VehicleParams) -> TanhFit {
    let tire: MagicFormula = v.tire();
    let fz = mean_static_load(v);
    fit(
        |k| tire.fx_pure(k, fz, 1.0),
        tire.slip_stiffness(fz),
        fz,
        FIT_KAPPA_MAX,
    )
}

/// The lateral tanh fit (eq. 5) to the plant's tire.
pub fn lateral_fit(v: &VehicleParams) -> TanhFit {
    let tire: MagicFormula = v.tire();
    let fz = mean_static_load(v);
    fit(
        |a| tire.fy_pure(a, fz, 1.0),
        tire.cornering_stiffness(fz),
        fz,
        FIT_ALPHA_MAX,
    )
}

/// Load sensitivity of the slip stiffness per unit load, for `model.eps_x_load`: the secant
/// slope of `(K_x/F_z)(F_z) / (K_x/F_z)(F_z0)` against `F_z/F_z0` over `F_z0 (1 ± 0.4)`
/// (the range of the wheel loads in a 0.4 g turn or stop), `F_z0` the mean static load.
pub fn slip_stiffness_load_sensitivity(v: &VehicleParams) -> f64 {
    let tire: MagicFormula = v.tire();
    let fz0 = mean_static_load(v);
    let per_load = |fz: f64| tire.slip_stiffness(fz) / fz;
    let (lo, hi) = (0.6 * fz0, 1.4 * fz0);
    (per_load(hi) - per_load(lo)) / (0.8 * per_load(fz0))
}

/// Effective axle cornering stiffness with the front wheels' lateral-force compliance steer
/// `e` (rad/N per wheel): `F = C_w (α − e F)` per wheel gives `C_axle = C / (1 + C e / 2)`.
fn with_compliance(c_axle: f64, e: f64) -> f64 {
    c_axle / (1.0 + 0.5 * c_axle * e)
}

/// The diagnoser's nominal vehicle model for the plant `v` with motors `m` (the rotor turns
/// with the wheel and adds to its spin inertia).
pub fn vehicle_model(v: &VehicleParams, m: &MotorParams) -> VehicleModelParams {
    let lon = longitudinal_fit(v);
    let lat = lateral_fit(v);
    VehicleModelParams {
        mass: v.mass,
        sprung_mass: v.sprung_mass(),
        lf: v.lf,
        lr: v.lr,
        track_f: v.track_front,
        track_r: v.track_rear,
        h_s: v.sprung_cg_height(),
        i_z: v.yaw_inertia,
        r_eff: v.wheel_radius,
        i_w: v.wheel_inertia + m.j,
        k_x: lon.k,
        eps_x: lon.eps,
        eps_x_load: slip_stiffness_load_sensitivity(v),
        k_y: lat.k,
        eps_y: lat.eps,
        c_alpha_f: with_compliance(v.cornering_stiffness_front(), v.compliance_steer_front),
        c_alpha_r: v.cornering_stiffness_rear(),
        k_f: v.roll_stiffness_front_share,
        k_r: 1.0 - v.roll_stiffness_front_share,
        g: GRAVITY,
        f_roll: v.rolling_resistance,
        f_roll_speed: v.rolling_resistance_speed,
        aero_drag: 0.5 * v.air_density * v.drag_coefficient * v.frontal_area,
        drive_friction: m.f,
        compliance_steer_f: v.compliance_steer_front,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::{PresetKind, load};

    fn presets() -> (VehicleParams, MotorParams) {
        (
            load(PresetKind::Vehicle, "e-class-sedan").unwrap(),
            load(PresetKind::Motor, "ac6-100kw-ipmsm").unwrap(),
        )
    }

    #[test]
    fn the_fit_matches_the_slope_at_zero_and_the_curve_within_a_few_percent_of_the_peak() {
        let (v, _) = presets();
        let tire = v.tire();
        for (fit, slope, peak) in [
            (
                longitudinal_fit(&v),
                tire.slip_stiffness(mean_static_load(&v)),
                tire.fx_pure(0.1, mean_static_load(&v), 1.0),
            ),
            (
                lateral_fit(&v),
                tire.cornering_stiffness(mean_static_load(&v)),
                tire.fy_pure(0.15, mean_static_load(&v), 1.0),
            ),
        ] {
            let s = 1e-6;
            assert!((fit.force(s) / s - slope).abs() < 1e-3 * slope, "{fit:?}");
            assert!(fit.rms_error < 0.08 * peak.abs(), "{fit:?} vs peak {peak}");
            assert!(fit.k > 0.5 && fit.k < 1.5, "{fit:?}");
        }
    }

    #[test]
    fn the_load_sensitive_slip_factor_follows_the_magic_formula_stiffness() {
        let (v, m) = presets();
        let n = vehicle_model(&v, &m);
        let tire = v.tire();
        // The diagnoser's F_z0 = m g / 4 (the fit is at the mean static load, the same).
        let fz0 = n.mass * n.g / 4.0;
        let q = n.eps_x_load;
        assert!(q.abs() > 0.02 && q.abs() < 0.9, "{q}");
        for share in [0.6, 0.8, 1.0, 1.2, 1.4] {
            let fz = share * fz0;
            let model = n.k_x * n.eps_x * (1.0 + q * (share - 1.0)) * fz;
            let plant = tire.slip_stiffness(fz);
            assert!(
                (model / plant - 1.0).abs() < 0.03,
                "F_z = {fz}: model slope {model} vs Magic Formula {plant}"
            );
        }
        // Without the sensitivity the same model is off by more at the ends of the range.
        let flat = n.k_x * n.eps_x * 0.6 * fz0;
        assert!((flat / tire.slip_stiffness(0.6 * fz0) - 1.0).abs() > 0.05);
    }

    #[test]
    fn the_nominal_model_carries_the_preset_geometry_and_a_valid_parameter_set() {
        let (v, m) = presets();
        let n = vehicle_model(&v, &m);
        n.validate().unwrap();
        assert_eq!((n.mass, n.lf, n.lr), (v.mass, v.lf, v.lr));
        assert!((n.i_w - (v.wheel_inertia + m.j)).abs() < 1e-12);
        // Compliance steer makes the effective front axle softer than the tires alone.
        assert!(n.c_alpha_f < v.cornering_stiffness_front());
        // The bicycle model's understeer gradient equals the plant's.
        let l = v.wheelbase();
        let k_us = n.mass / l * (n.lr / n.c_alpha_f - n.lf / n.c_alpha_r);
        assert!(
            (k_us - v.understeer_gradient()).abs() < 0.05 * v.understeer_gradient(),
            "{k_us}"
        );
    }
}
