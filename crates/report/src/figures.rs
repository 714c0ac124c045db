//! The plots of a simulation run: vehicle motion, wheels, torques, and each drive's currents
//! and voltages, with the scenario's fault windows shaded.

use crate::plot::{Figure, Panel, Series, line_color, render_png};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use wheeldiag_session::collect::Collector;
use wheeldiag_session::table::Table;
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
    match render_png(fig, &path, WIDTH, height) {
        Ok(()) => Ok(path),
        Err(source) => Err(Error::Draw { path, source }),
    }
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
    if let (Some(v), Some(d)) = (
        &c.vehicle,
        c.diagnosis.as_ref().and_then(|d| d.high_trace()),
    ) {
        files.extend(draw_diagnosis(scenario, v, d, dir)?);
    }
    if let Some(d) = &c.diagnosis {
        for ((name, low), m) in d.low_traces().zip(&c.motors) {
            files.push(draw_lowlevel(scenario, name, low, m, dir)?);
        }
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

const RESIDUAL_UNITS: [&str; 12] = [
    "rad/s²", "rad/s²", "rad/s²", "rad/s²", "rad/s", "m/s²", "m/s²", "m/s", "rad/s²", "rad/s²",
    "rad/s²", "rad/s²",
];
const RESIDUAL_MEANING: [&str; 12] = [
    "FL wheel dynamics, online k_x (eq. 10)",
    "FR wheel dynamics, online k_x (eq. 10)",
    "RL wheel dynamics, online k_x (eq. 10)",
    "RR wheel dynamics, online k_x (eq. 10)",
    "yaw rate vs bicycle model (eq. 21)",
    "a_x vs dv_x/dt (eq. 22)",
    "a_y vs bicycle model (eq. 23)",
    "v_x vs GPS (eq. 24)",
    "FL wheel dynamics, nominal k_x (eq. 26)",
    "FR wheel dynamics, nominal k_x (eq. 27)",
    "RL wheel dynamics, nominal k_x (eq. 28)",
    "RR wheel dynamics, nominal k_x (eq. 29)",
];

/// The seed paper's figures 5 and 6 for this run: estimated against true longitudinal force
/// per wheel, speed, r1-r4, r5-r8 and r9-r12 with their thresholds, flags.
fn draw_diagnosis(scenario: &Scenario, v: &Table, d: &Table, dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let (tv, td) = (v.column("t"), d.column("t"));
    let mut fig = Figure::new(
        format!(
            "{}: longitudinal force, plant vs diagnoser (fig. 5a-c)",
            scenario.name
        ),
        "time [s]",
    );
    for w in WHEELS {
        let (truth, est) = (format!("fx_{w}"), format!("fx_est_{w}"));
        fig = fig.with_panel(
            Panel::new(format!("{} wheel", w.to_uppercase()), "F_x [N]")
                .with(
                    Series::dashed("estimated (eq. 14)", td, d.column(&est))
                        .with_color(line_color(1)),
                )
                .with(Series::solid("plant", tv, v.column(&truth)).with_color(line_color(0))),
        );
    }
    fig = fig.with_panel(panel(
        v,
        "Vehicle speed",
        "v_x [km/h]",
        &[("vx_kmh", "true"), ("m_vx_kmh", "measured")],
    ));
    files.push(save(&shaded(fig, scenario), dir, "diagnosis_forces.png")?);

    let names: Vec<(String, String)> = (1..=12)
        .map(|n| (format!("r{n}"), format!("th{n}")))
        .collect();
    for (title, file, range) in [
        ("r1-r4 (fig. 5d)", "residuals_r1_r4.png", 0..4),
        ("r5-r8 (fig. 5e)", "residuals_r5_r8.png", 4..8),
        ("r9-r12 (fig. 5f)", "residuals_r9_r12.png", 8..12),
    ] {
        let mut fig = Figure::new(format!("{}: residuals {title}", scenario.name), "time [s]");
        for j in range {
            let (r, th) = &names[j];
            fig = fig.with_panel(
                Panel::new(
                    format!("{r}: {}", RESIDUAL_MEANING[j]),
                    format!("[{}]", RESIDUAL_UNITS[j]),
                )
                .with(Series::solid(r.as_str(), td, d.column(r)))
                .with(Series::threshold("±threshold", td, d.column(th), true)),
            );
        }
        files.push(save(&shaded(fig, scenario), dir, file)?);
    }

    let fig = Figure::new(format!("{}: diagnosis flags", scenario.name), "time [s]")
        .with_panel(
            Panel::new("Eq. 44 flags H_i (motor torque columns)", "flag")
                .with(Series::step("H_FL", td, d.column("flag_fl")))
                .with(Series::step("H_FR", td, d.column("flag_fr")))
                .with(Series::step("H_RL", td, d.column("flag_rl")))
                .with(Series::step("H_RR", td, d.column("flag_rr")))
                .with_y_range(-0.1, 1.1),
        )
        .with_panel(
            Panel::new(
                "Isolation before debouncing (Table 2 column + 1, -1 unknown) and events active",
                "",
            )
            .with(Series::step("decision", td, d.column("decision")))
            .with(Series::step("active events", td, d.column("active"))),
        )
        .with_panel(
            Panel::new("Online k_x (eq. 13)", "k_x [-]").with(Series::solid(
                "k_x",
                td,
                d.column("kx"),
            )),
        );
    files.push(save(&shaded(fig, scenario), dir, "diagnosis_flags.png")?);
    Ok(files)
}

/// The seed paper's figures 9-13 (and 15-19) for one motor: torque, d-q voltages and currents,
/// r13 and r14 with their thresholds, the flags of eqs. 45-46.
fn draw_lowlevel(
    scenario: &Scenario,
    name: &str,
    low: &Table,
    motor: &Table,
    dir: &Path,
) -> Result<PathBuf> {
    let t = low.column("t");
    let fig = Figure::new(
        format!(
            "{}: low-level diagnosis, motor {name} (figs. 9-13)",
            scenario.name
        ),
        "time [s]",
    )
    .with_panel(panel(
        motor,
        "Electromagnetic torque",
        "T_e [N·m]",
        &[("te", "T_e")],
    ))
    .with_panel(panel(
        motor,
        "d-q voltage commands",
        "[V]",
        &[("vd", "v_d"), ("vq", "v_q")],
    ))
    .with_panel(panel(
        motor,
        "d-q currents",
        "[A]",
        &[("id", "i_d"), ("iq", "i_q")],
    ))
    .with_panel(
        Panel::new("r13: phase-a current parity residual (eqs. 40-42)", "[A]")
            .with(Series::solid("r13", t, low.column("r13")))
            .with(Series::solid("envelope", t, low.column("level13")))
            .with(Series::threshold("±threshold", t, low.column("th13"), true)),
    )
    .with_panel(
        Panel::new("r14: phase-b current parity residual (eqs. 40-43)", "[A]")
            .with(Series::solid("r14", t, low.column("r14")))
            .with(Series::solid("envelope", t, low.column("level14")))
            .with(Series::threshold("±threshold", t, low.column("th14"), true)),
    )
    .with_panel(
        Panel::new("Flags f(L1), f(L2) (eqs. 45-46)", "flag")
            .with(Series::step("f(L1)", t, low.column("flag_l1")))
            .with(Series::step("f(L2)", t, low.column("flag_l2")))
            .with_y_range(-0.1, 1.1),
    );
    save(&shaded(fig, scenario), dir, &format!("lowlevel_{name}.png"))
}
