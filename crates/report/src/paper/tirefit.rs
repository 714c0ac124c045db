//! Seed paper figure 2: the diagnoser's tanh tire curves `F = k F_z tanh(ε s)` (eqs. 4-5)
//! against the plant's Magic Formula (Pacejka 2002, `crates/sim/src/vehicle/tire.rs`) at the
//! mean static wheel load on a road of `μ = 1`, with the fit of `wheeldiag_sim::nominal`.

use crate::plot::{Figure, Panel, Series, line_color, render_png_bytes};
use crate::{Error, Result};
use serde::Serialize;
use wheeldiag_sim::nominal::{TanhFit, lateral_fit, longitudinal_fit};
use wheeldiag_sim::vehicle::{MagicFormula, VehicleParams};

/// The curves are drawn to this multiple of the fit range, to show how the fit extrapolates.
const RANGE_FACTOR: f64 = 5.0 / 3.0;
const POINTS: usize = 401;
const WIDTH: u32 = 1400;
const HEIGHT: u32 = 640;

/// One direction of the fit, as the report prints it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitRow {
    /// `longitudinal F_x(κ)` or `lateral F_y(α)`.
    pub direction: &'static str,
    /// Slip symbol and unit, e.g. `κ [-]`.
    pub slip: &'static str,
    /// The fit.
    pub fit: FitNumbers,
}

/// The numbers of a [`TanhFit`] and the slip stiffness they match.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FitNumbers {
    /// `k`, -.
    pub k: f64,
    /// `ε`, 1/(slip unit).
    pub eps: f64,
    /// Load of the fit, N.
    pub fz: f64,
    /// Initial slope `k ε F_z` (= the Magic Formula's slip or cornering stiffness), N/(slip unit).
    pub slope: f64,
    /// Upper end of the fit range.
    pub slip_max: f64,
    /// RMS force error over the fit range, N.
    pub rms_error: f64,
    /// Largest force error over the fit range, N.
    pub max_error: f64,
    /// RMS error relative to the Magic Formula's largest force in the range, %.
    pub rms_percent: f64,
}

/// The fits of one vehicle and their figures.
#[derive(Clone, Debug, PartialEq)]
pub struct TireFit {
    /// Longitudinal, then lateral.
    pub rows: Vec<FitRow>,
    /// One PNG per row (forces and fit error against slip).
    pub figures: Vec<Vec<u8>>,
}

fn numbers(fit: &TanhFit, peak: f64) -> FitNumbers {
    FitNumbers {
        k: fit.k,
        eps: fit.eps,
        fz: fit.fz,
        slope: fit.k * fit.eps * fit.fz,
        slip_max: fit.slip_max,
        rms_error: fit.rms_error,
        max_error: fit.max_error,
        rms_percent: 100.0 * fit.rms_error / peak.max(f64::MIN_POSITIVE),
    }
}

/// Samples of slip, Magic Formula force, tanh force and their difference.
struct Curves {
    slip: Vec<f64>,
    plant: Vec<f64>,
    fitted: Vec<f64>,
    error: Vec<f64>,
}

fn curves(fit: &TanhFit, plant: impl Fn(f64) -> f64) -> Curves {
    let s_end = fit.slip_max * RANGE_FACTOR;
    let slip: Vec<f64> = (0..POINTS)
        .map(|i| s_end * i as f64 / (POINTS - 1) as f64)
        .collect();
    let plant: Vec<f64> = slip.iter().map(|s| plant(*s)).collect();
    let fitted: Vec<f64> = slip.iter().map(|s| fit.force(*s)).collect();
    let error = fitted.iter().zip(&plant).map(|(f, p)| f - p).collect();
    Curves {
        slip,
        plant,
        fitted,
        error,
    }
}

fn peak_in_range(c: &Curves, slip_max: f64) -> f64 {
    c.slip
        .iter()
        .zip(&c.plant)
        .filter(|(s, _)| **s <= slip_max)
        .fold(0.0, |m, (_, f)| f64::max(m, f.abs()))
}

fn panels<'a>(c: &'a Curves, force: &str, slip: &str) -> [Panel<'a>; 2] {
    [
        Panel::new(
            format!("{force}: plant Magic Formula vs diagnoser tanh fit"),
            format!("{force} [N]"),
        )
        .with(Series::solid("Magic Formula (plant)", &c.slip, &c.plant).with_color(line_color(0)))
        .with(
            Series::dashed("k F_z tanh(ε s) (diagnoser, eqs. 4-5)", &c.slip, &c.fitted)
                .with_color(line_color(1)),
        ),
        Panel::new(format!("Fit error against {slip}"), "tanh − MF [N]")
            .with(Series::solid("error", &c.slip, &c.error).with_color(line_color(2))),
    ]
}

fn render(c: &Curves, fit: &TanhFit, title: &str, x_label: &str, force: &str) -> Result<Vec<u8>> {
    let [a, b] = panels(c, force, x_label);
    let fig = Figure::new(title, x_label)
        .with_panel(a)
        .with_panel(b)
        .with_shade(0.0, fit.slip_max, "fit range");
    render_png_bytes(&fig, WIDTH, HEIGHT).map_err(Error::TireFit)
}

/// Fits the diagnoser's tire model to `vehicle`'s tire (as [`wheeldiag_session::simulate`]
/// hands it to the diagnoser) and draws figure 2; `label` names the vehicle in the titles.
pub fn tire_fit(vehicle: &VehicleParams, label: &str) -> Result<TireFit> {
    let tire: MagicFormula = vehicle.tire();
    let lon = longitudinal_fit(vehicle);
    let lat = lateral_fit(vehicle);
    let c_lon = curves(&lon, |k| tire.fx_pure(k, lon.fz, 1.0));
    let c_lat = curves(&lat, |a| tire.fy_pure(a, lat.fz, 1.0));
    let rows = vec![
        FitRow {
            direction: "longitudinal F_x(κ), eq. 4",
            slip: "κ [-]",
            fit: numbers(&lon, peak_in_range(&c_lon, lon.slip_max)),
        },
        FitRow {
            direction: "lateral F_y(α), eq. 5",
            slip: "α [rad]",
            fit: numbers(&lat, peak_in_range(&c_lat, lat.slip_max)),
        },
    ];
    let figures = vec![
        render(
            &c_lon,
            &lon,
            &format!(
                "{label}: longitudinal tire force at F_z = {:.0} N, μ = 1 (fig. 2)",
                lon.fz
            ),
            "longitudinal slip κ [-]",
            "F_x",
        )?,
        render(
            &c_lat,
            &lat,
            &format!(
                "{label}: lateral tire force at F_z = {:.0} N, μ = 1 (fig. 2)",
                lat.fz
            ),
            "slip angle α [rad]",
            "F_y",
        )?,
    ];
    Ok(TireFit { rows, figures })
}

#[cfg(test)]
mod tests {
    use super::*;
    use wheeldiag_sim::preset::{PresetKind, load};

    #[test]
    fn the_fit_numbers_are_the_nominal_models_and_the_figures_are_pngs() {
        let v: VehicleParams = load(PresetKind::Vehicle, "e-class-sedan").unwrap();
        let TireFit { rows, figures } = tire_fit(&v, "e-class-sedan").unwrap();
        let lon = longitudinal_fit(&v);
        let lat = lateral_fit(&v);
        assert_eq!((rows[0].fit.k, rows[0].fit.eps), (lon.k, lon.eps));
        assert_eq!((rows[1].fit.k, rows[1].fit.eps), (lat.k, lat.eps));
        // The initial slope is the Magic Formula's stiffness (the fit matches it exactly).
        let tire = v.tire();
        let kx = tire.slip_stiffness(lon.fz);
        assert!((rows[0].fit.slope - kx).abs() < 1e-9 * kx, "{rows:?}");
        let ky = tire.cornering_stiffness(lat.fz);
        assert!((rows[1].fit.slope - ky).abs() < 1e-9 * ky, "{rows:?}");
        // The relative error uses the MF peak in the range, which is below μ F_z.
        for r in &rows {
            let peak = r.fit.rms_error * 100.0 / r.fit.rms_percent;
            assert!(peak > 0.5 * r.fit.fz && peak <= 1.05 * r.fit.fz, "{r:?}");
        }
        assert_eq!(figures.len(), 2);
        for p in &figures {
            assert_eq!(&p[1..4], b"PNG");
        }
    }
}
