//! The plots of a simulation run: vehicle motion, wheels, torques, and each drive's currents
//! and voltages, with the scenario's fault windows shaded.

use crate::collect::Collector;
use crate::plot::{Figure, Panel, Series, line_color, render_png};
use crate::table::Table;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use wheeldiag_sim::scenario::Scenario;

const WIDTH: u32 = 1400;
const PANEL_HEIGHT: u32 = 260;
const WHEELS: [&str; 4] = ["fl", "fr", "rl", "rr"];

fn shaded<'a>(mut fig: Figure<'a>, scenario: &Scenario) -> Figure<'a> {
    for f in &scenario.faults {
        let end = f.end.unwrap_or(scenario.duration);
        fig = fig.with_shade(f.start, end, format!("{} {}", f.target, f.kind));
    }
    fig.with_x_range(0.0, scenario.duration)
}

fn save(fig: &Figure<'_>, dir: &Path, name: &str) -> Result<PathBuf> {
    let path = dir.join(name);
    let height = PANEL_HEIGHT * fig.panels.len().max(1) as u32 + 80;
    render_png(fig, &path, WIDTH, height)
        .with_context(|| format!("cannot draw {}", path.display()))?;
    Ok(path)
}

/// A panel of the columns `names` of `table` against its `t`, labelled by `labels`. Columns
/// starting with `m_` (measured), ending in `_ref` or naming the torque command are drawn
/// dashed, and first, so that the true signal stays visible on top of its noisy measurement.
fn panel<'a>(table: &'a Table, title: &str, y_label: &str, names: &[(&str, &str)]) -> Panel<'a> {
    let t = table.column("t");
    let dashed =
        |col: &str| col.starts_with("m_") || col.ends_with("_ref") || col.starts_with("torque_cmd");
    let series = |(col, label): &(&str, &str)| {
        let y = table.column(col);
        if dashed(col) {
            Series::dashed(*label, t, y)
        } else {
            Series::solid(*label, t, y)
        }
    };
    let mut p = Panel::new(title, y_label);
    for (i, n) in names.iter().enumerate() {
        // Colours follow the order of `names`, drawing order puts dashed series first.
        if dashed(n.0) {
            p = p.with(series(n).with_color(line_color(i)));
        }
    }
    for (i, n) in names.iter().enumerate() {
        if !dashed(n.0) {
            p = p.with(series(n).with_color(line_color(i)));
        }
    }
    p
}

/// `(column, label)` of one quantity at the four wheels, e.g. `omega_fl` labelled `FL`.
fn wheel_columns(prefix: &str, suffix: &str) -> Vec<(String, String)> {
    WHEELS
        .iter()
        .map(|w| {
            (
                format!("{prefix}_{w}"),
                format!("{}{suffix}", w.to_uppercase()),
            )
        })
        .collect()
}

fn pairs(v: &[(String, String)]) -> Vec<(&str, &str)> {
    v.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect()
}

/// Draws every figure of the run into `dir`; returns the files written.
pub fn draw(scenario: &Scenario, c: &Collector, dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    if let Some(v) = &c.vehicle {
        let fig = Figure::new(format!("{}: vehicle motion", scenario.name), "time [s]")
            .with_panel(panel(
                v,
                "Longitudinal speed",
                "v_x [km/h]",
                &[("vx_kmh", "true"), ("m_vx_kmh", "measured")],
            ))
            .with_panel(panel(
                v,
                "Accelerations",
                "[m/s²]",
                &[
                    ("ax", "a_x true"),
                    ("m_ax", "a_x measured"),
                    ("ay", "a_y true"),
                    ("m_ay", "a_y measured"),
                ],
            ))
            .with_panel(panel(
                v,
                "Yaw rate",
                "[rad/s]",
                &[("yaw_rate", "true"), ("m_yaw_rate", "measured")],
            ))
            .with_panel(panel(
                v,
                "Steering angle (front wheels)",
                "δ_f [rad]",
                &[("steer", "true"), ("m_steer", "measured")],
            ));
        files.push(save(&shaded(fig, scenario), dir, "vehicle.png")?);

        let mut omega = wheel_columns("omega", "");
        omega.extend(wheel_columns("m_omega", " measured"));
        let (kappa, fx, fz) = (
            wheel_columns("kappa", ""),
            wheel_columns("fx", ""),
            wheel_columns("fz", ""),
        );
        let fig = Figure::new(format!("{}: wheels", scenario.name), "time [s]")
            .with_panel(panel(v, "Wheel speeds", "ω [rad/s]", &pairs(&omega)))
            .with_panel(panel(v, "Longitudinal slip", "κ [-]", &pairs(&kappa)))
            .with_panel(panel(v, "Longitudinal tire forces", "F_x [N]", &pairs(&fx)))
            .with_panel(panel(v, "Normal loads", "F_z [N]", &pairs(&fz)));
        files.push(save(&shaded(fig, scenario), dir, "wheels.png")?);

        let mut fig = Figure::new(
            format!("{}: drive torques, command vs delivered", scenario.name),
            "time [s]",
        );
        for w in WHEELS {
            let col = format!("torque_{w}");
            fig = fig.with_panel(panel(
                v,
                &format!("{} wheel", w.to_uppercase()),
                "torque [N·m]",
                &[("torque_cmd", "command"), (col.as_str(), "delivered")],
            ));
        }
        files.push(save(&shaded(fig, scenario), dir, "torques.png")?);
    }
    for (name, m) in c.motor_names.iter().zip(&c.motors) {
        let fig = Figure::new(format!("{}: motor {name}", scenario.name), "time [s]")
            .with_panel(panel(
                m,
                "Electromagnetic torque",
                "T_e [N·m]",
                &[("te", "T_e"), ("shaft_torque", "shaft")],
            ))
            .with_panel(panel(
                m,
                "Phase currents",
                "[A]",
                &[
                    ("ia", "i_a true"),
                    ("ib", "i_b true"),
                    ("m_ia", "i_a measured"),
                    ("m_ib", "i_b measured"),
                ],
            ))
            .with_panel(panel(
                m,
                "d-q currents",
                "[A]",
                &[
                    ("id", "i_d"),
                    ("iq", "i_q"),
                    ("id_ref", "i_d ref"),
                    ("iq_ref", "i_q ref"),
                ],
            ))
            .with_panel(panel(
                m,
                "d-q voltage commands",
                "[V]",
                &[("vd", "v_d"), ("vq", "v_q")],
            ))
            .with_panel(panel(
                m,
                "Rotor speed",
                "ω_r [rad/s]",
                &[("omega_mech", "true"), ("m_omega_r", "measured")],
            ));
        files.push(save(
            &shaded(fig, scenario),
            dir,
            &format!("motor_{name}.png"),
        )?);
    }
    Ok(files)
}
