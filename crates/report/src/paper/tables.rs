//! The seed paper's Tables 1, 2, 3 and 6 as the diagnoser holds them, each compared cell by
//! cell with the table as printed in the paper.
//!
//! Tables 1-3 are read from the diagnoser's own data: Table 2 from
//! [`wheeldiag_core::isolation::matrix::TABLE2`] (Table 1 is its rows r1-r4 restricted to the
//! paper's Table 1 columns), Table 3 from [`wheeldiag_core::lowlevel::PATTERNS`]. Table 6 is
//! the decision documented in `wheeldiag_core::integrated` (module docs), held here as
//! [`TABLE6`] and checked against [`Diagnoser`](wheeldiag_core::integrated::Diagnoser) by the
//! unit tests.

use serde::Serialize;
use wheeldiag_core::id::{FaultTarget, MotorId, Wheel};
use wheeldiag_core::isolation::matrix::TABLE2;
use wheeldiag_core::lowlevel::{L1, L2, PATTERNS, SLOTS};
use wheeldiag_core::residual::{ALL, R1_R4, R9_R12, bit};

/// One cell of a fault table, diagnoser against paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mark {
    /// X in both.
    Both,
    /// X in the diagnoser only (a column or cell the paper does not have).
    DiagnoserOnly,
    /// X in the paper only.
    PaperOnly,
    /// Empty in both.
    Empty,
}

impl Mark {
    fn of(implemented: bool, paper: bool) -> Mark {
        match (implemented, paper) {
            (true, true) => Mark::Both,
            (true, false) => Mark::DiagnoserOnly,
            (false, true) => Mark::PaperOnly,
            (false, false) => Mark::Empty,
        }
    }
}

/// A column of a fault table: one fault, the rows (residuals) it moves.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Column {
    /// Header as HTML (a symbol with subscripts; built from constants only).
    pub symbol: String,
    /// Fault targets of the column (spec/scenario.md names), for the tooltip.
    pub targets: String,
}

/// A row of a fault table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Residual name.
    pub label: String,
    /// One mark per column.
    pub cells: Vec<Mark>,
}

/// A fault table: columns = faults, rows = residuals.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MarkTable {
    /// The columns.
    pub columns: Vec<Column>,
    /// The rows.
    pub rows: Vec<Row>,
    /// Number of cells where the diagnoser differs from the paper.
    pub differences: usize,
}

/// One column to compare: its header, the rows it marks in the diagnoser (bit i = row i) and
/// in the paper (`None`: the paper has no such column).
struct Compared {
    symbol: String,
    targets: Vec<FaultTarget>,
    implemented: u32,
    paper: Option<u32>,
}

fn build(rows: &[String], columns: Vec<Compared>) -> MarkTable {
    let rows: Vec<Row> = rows
        .iter()
        .enumerate()
        .map(|(i, label)| Row {
            label: label.clone(),
            cells: columns
                .iter()
                .map(|c| {
                    Mark::of(
                        c.implemented & (1 << i) != 0,
                        c.paper.unwrap_or(0) & (1 << i) != 0,
                    )
                })
                .collect(),
        })
        .collect();
    let differences = rows
        .iter()
        .flat_map(|r| &r.cells)
        .filter(|m| matches!(m, Mark::DiagnoserOnly | Mark::PaperOnly))
        .count();
    MarkTable {
        columns: columns
            .into_iter()
            .map(|c| Column {
                symbol: c.symbol,
                targets: c
                    .targets
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join(", "),
            })
            .collect(),
        rows,
        differences,
    }
}

fn sub(base: &str, index: &str) -> String {
    format!("{base}<sub>{index}</sub>")
}

/// The paper's symbol of a fault target (HTML).
pub fn symbol(t: FaultTarget) -> String {
    match t {
        FaultTarget::Ax => sub("a", "x"),
        FaultTarget::Ay => sub("a", "y"),
        FaultTarget::Vx => sub("v", "x"),
        FaultTarget::VxGps => sub("v", "x,GPS"),
        FaultTarget::YawRate => "ψ̇".to_string(),
        FaultTarget::Steer => sub("δ", "f"),
        FaultTarget::WheelSpeed(w) => sub("ω", w.as_str()),
        FaultTarget::MotorTorque(m) => sub("T", &format!("m{m}")),
        FaultTarget::CurrentA(_) => sub("i", "a"),
        FaultTarget::CurrentB(_) => sub("i", "b"),
        FaultTarget::Position(_) => "θ".to_string(),
    }
}

fn residual_rows(range: std::ops::RangeInclusive<u32>) -> Vec<String> {
    range.map(|n| format!("r{n}")).collect()
}

const fn torque(w: Wheel) -> FaultTarget {
    FaultTarget::MotorTorque(MotorId::Wheel(w))
}

/// Seed paper Table 2 as printed (13 columns, no steering angle), column by column as
/// residual masks (bit j = r_{j+1}).
fn paper_table2(t: FaultTarget) -> Option<u16> {
    let wheel = |w: Wheel| bit(w.index() as u32 + 1);
    Some(match t {
        FaultTarget::Ax => R1_R4 | bit(6) | R9_R12,
        FaultTarget::Ay => R1_R4 | bit(7) | R9_R12,
        FaultTarget::Vx => ALL,
        FaultTarget::VxGps => bit(8),
        FaultTarget::YawRate => R1_R4 | bit(5) | bit(6) | bit(7) | R9_R12,
        FaultTarget::WheelSpeed(w) => R1_R4 | (wheel(w) << 8),
        FaultTarget::MotorTorque(MotorId::Wheel(w)) => wheel(w) | (wheel(w) << 8),
        _ => return None,
    })
}

/// Table 2: every column of [`TABLE2`] (including the steering angle the paper omits), rows
/// r1-r12.
pub fn table2() -> MarkTable {
    let columns = TABLE2
        .targets
        .iter()
        .zip(TABLE2.columns)
        .map(|(t, mask)| Compared {
            symbol: symbol(*t),
            targets: vec![*t],
            implemented: u32::from(mask),
            paper: paper_table2(*t).map(u32::from),
        })
        .collect();
    build(&residual_rows(1..=12), columns)
}

/// Table 1: rows r1-r4 of [`TABLE2`] under the paper's Table 1 columns (`a_x`, `a_y`, `δ_f`,
/// `ψ̇`, `v_x`, `ω_w`, `T_m` per wheel); the paper's single `ω_w` column is the union of the
/// four wheel-speed columns.
pub fn table1() -> MarkTable {
    let r14 = |targets: Vec<FaultTarget>| {
        targets
            .iter()
            .fold(0u32, |m, t| m | u32::from(TABLE2.signature(*t) & R1_R4))
    };
    let all_rows = u32::from(R1_R4);
    let mut columns: Vec<Compared> = [
        FaultTarget::Ax,
        FaultTarget::Ay,
        FaultTarget::Steer,
        FaultTarget::YawRate,
        FaultTarget::Vx,
    ]
    .into_iter()
    .map(|t| Compared {
        symbol: symbol(t),
        targets: vec![t],
        implemented: r14(vec![t]),
        paper: Some(all_rows),
    })
    .collect();
    let speeds: Vec<FaultTarget> = Wheel::ALL
        .into_iter()
        .map(FaultTarget::WheelSpeed)
        .collect();
    columns.push(Compared {
        symbol: sub("ω", "w"),
        implemented: r14(speeds.clone()),
        targets: speeds,
        paper: Some(all_rows),
    });
    for w in Wheel::ALL {
        let t = torque(w);
        columns.push(Compared {
            symbol: symbol(t),
            targets: vec![t],
            implemented: r14(vec![t]),
            paper: Some(1 << w.index()),
        });
    }
    build(&residual_rows(1..=4), columns)
}

/// The target of low-level slot `slot` of motor `m` (slot order of
/// [`wheeldiag_core::lowlevel::PATTERNS`]: current_a, current_b, position).
pub fn slot_target(slot: usize, m: MotorId) -> Option<FaultTarget> {
    match slot {
        0 => Some(FaultTarget::CurrentA(m)),
        1 => Some(FaultTarget::CurrentB(m)),
        2 => Some(FaultTarget::Position(m)),
        _ => None,
    }
}

/// Table 3: rows r13 (`f(L1)`), r14 (`f(L2)`), one column per low-level slot.
pub fn table3() -> MarkTable {
    let rows = |flags: u8| u32::from(flags & L1 != 0) | (u32::from(flags & L2 != 0) << 1);
    let columns = (0..SLOTS)
        .filter_map(|slot| {
            let t = slot_target(slot, MotorId::Wheel(Wheel::Fl))?;
            let paper = match t {
                FaultTarget::CurrentA(_) => 0b01,
                FaultTarget::CurrentB(_) => 0b10,
                _ => 0b11,
            };
            Some(Compared {
                symbol: symbol(t),
                targets: vec![t],
                implemented: rows(PATTERNS.get(slot).copied().unwrap_or(0)),
                paper: Some(paper),
            })
        })
        .collect();
    build(&["r13".to_string(), "r14".to_string()], columns)
}

/// What the integrated diagnoser reports for one combination of flags of wheel W.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reported {
    /// `motor.W.current_a`.
    CurrentA,
    /// `motor.W.current_b`.
    CurrentB,
    /// `motor.W.position`.
    Position,
    /// `motor.W.torque`: the drive deviates, no monitored motor sensor explains it.
    Torque,
}

impl Reported {
    /// The reported target for motor `m`.
    pub fn target(self, m: MotorId) -> FaultTarget {
        match self {
            Reported::CurrentA => FaultTarget::CurrentA(m),
            Reported::CurrentB => FaultTarget::CurrentB(m),
            Reported::Position => FaultTarget::Position(m),
            Reported::Torque => FaultTarget::MotorTorque(m),
        }
    }
}

/// One row of Table 6 as implemented.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Table6Row {
    /// The low-level flags confirmed for motor W ([`L1`], [`L2`] bits of eqs. 45-46).
    pub low: u8,
    /// `f(H_W)`: the high level has confirmed `motor.W.torque` (eq. 44).
    pub high: bool,
    /// What `diagnosis.json` names.
    pub reported: Reported,
    /// Its `tolerable` field.
    pub tolerable: bool,
    /// The paper's words for this row.
    pub paper: &'static str,
}

/// Seed paper Table 6 as the integrated diagnoser decides it (`wheeldiag_core::integrated`,
/// module docs); the all-zero row reports nothing.
pub const TABLE6: [Table6Row; 7] = [
    Table6Row {
        low: L1,
        high: true,
        reported: Reported::CurrentA,
        tolerable: false,
        paper: "W motor: i_a current sensor",
    },
    Table6Row {
        low: L2,
        high: true,
        reported: Reported::CurrentB,
        tolerable: false,
        paper: "W motor: i_b current sensor",
    },
    Table6Row {
        low: L1 | L2,
        high: true,
        reported: Reported::Position,
        tolerable: false,
        paper: "W motor: position sensor",
    },
    Table6Row {
        low: 0,
        high: true,
        reported: Reported::Torque,
        tolerable: false,
        paper: "intolerable and not isolatable",
    },
    Table6Row {
        low: L1,
        high: false,
        reported: Reported::CurrentA,
        tolerable: true,
        paper: "tolerable and isolatable",
    },
    Table6Row {
        low: L2,
        high: false,
        reported: Reported::CurrentB,
        tolerable: true,
        paper: "tolerable and isolatable",
    },
    Table6Row {
        low: L1 | L2,
        high: false,
        reported: Reported::Position,
        tolerable: true,
        paper: "tolerable and isolatable",
    },
];

/// A row of Table 6 ready to print.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table6View {
    /// `f(L1,W)`, `f(L2,W)`, `f(H_W)` as 0/1.
    pub l1: u8,
    /// See `l1`.
    pub l2: u8,
    /// See `l1`.
    pub h: u8,
    /// The reported target with `W` for the wheel.
    pub reported: String,
    /// `tolerable` of `diagnosis.json`.
    pub tolerable: bool,
    /// The paper's words.
    pub paper: &'static str,
}

/// [`TABLE6`] for printing.
pub fn table6() -> Vec<Table6View> {
    TABLE6
        .iter()
        .map(|r| Table6View {
            l1: u8::from(r.low & L1 != 0),
            l2: u8::from(r.low & L2 != 0),
            h: u8::from(r.high),
            reported: r
                .reported
                .target(MotorId::Wheel(Wheel::Fl))
                .to_string()
                .replace(".fl.", ".W."),
            tolerable: r.tolerable,
            paper: r.paper,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use wheeldiag_core::highlevel::HighLevelFault;
    use wheeldiag_core::integrated::{Diagnoser, DiagnoserConfig};
    use wheeldiag_core::isolation::debounce::{Event, EventChange};
    use wheeldiag_core::lowlevel::LowLevelDiagnoser;
    use wheeldiag_core::sample::MotorSample;
    use wheeldiag_core::vehicle::VehicleModelParams;
    use wheeldiag_sim::preset::{PresetKind, load};

    fn motor_model() -> wheeldiag_core::motor::MotorModel {
        let m: wheeldiag_sim::drive::MotorParams =
            load(PresetKind::Motor, "ac6-100kw-ipmsm").unwrap();
        wheeldiag_session::diagnose_run::motor_model(&m)
    }

    fn count(t: &MarkTable, m: Mark) -> usize {
        t.rows
            .iter()
            .flat_map(|r| &r.cells)
            .filter(|c| **c == m)
            .count()
    }

    #[test]
    fn table2_equals_the_paper_but_for_the_added_steering_column() {
        let t = table2();
        assert_eq!((t.columns.len(), t.rows.len()), (14, 12));
        // The paper's Table 2 has 2*9 + 12 + 1 + 11 + 4*5 + 4*2 = 70 X marks.
        assert_eq!(count(&t, Mark::Both), 70);
        assert_eq!(count(&t, Mark::PaperOnly), 0);
        // The steering column: r5, r6, r7, all diagnoser-only.
        let steer = TABLE2.column_of(FaultTarget::Steer).unwrap();
        let marked: Vec<&str> = t
            .rows
            .iter()
            .filter(|r| r.cells[steer] == Mark::DiagnoserOnly)
            .map(|r| r.label.as_str())
            .collect();
        assert_eq!(marked, ["r5", "r6", "r7"]);
        assert_eq!(t.differences, 3);
    }

    #[test]
    fn table1_differs_from_the_paper_only_in_the_steering_column() {
        let t = table1();
        assert_eq!((t.columns.len(), t.rows.len()), (10, 4));
        // Paper: 6 sensor columns x 4 rows + one torque X per row.
        assert_eq!(count(&t, Mark::Both), 5 * 4 + 4);
        // δ_f enters r1-r4 only to second order (matrix.rs), so the diagnoser leaves it out.
        assert_eq!(count(&t, Mark::PaperOnly), 4);
        assert!(t.rows.iter().all(|r| r.cells[2] == Mark::PaperOnly));
        assert_eq!(t.columns[2].symbol, "δ<sub>f</sub>");
        // Each r_i marks its own wheel's torque only.
        for (i, r) in t.rows.iter().enumerate() {
            for w in 0..4 {
                let want = if w == i { Mark::Both } else { Mark::Empty };
                assert_eq!(r.cells[6 + w], want, "{} T_m{w}", r.label);
            }
        }
    }

    #[test]
    fn table3_equals_the_paper_and_its_slots_are_the_low_level_diagnosers() {
        let t = table3();
        assert_eq!(t.differences, 0);
        assert_eq!(count(&t, Mark::Both), 4);
        let symbols: Vec<&str> = t.columns.iter().map(|c| c.symbol.as_str()).collect();
        assert_eq!(symbols, ["i<sub>a</sub>", "i<sub>b</sub>", "θ"]);
        // The slot order assumed by `slot_target` is the low-level diagnoser's own.
        let m = MotorId::Wheel(Wheel::Rr);
        let low = LowLevelDiagnoser::new(m, motor_model(), Default::default(), 50e-6).unwrap();
        let ids = low.events().ids();
        for (slot, id) in ids.iter().enumerate() {
            assert_eq!(slot_target(slot, m), Some(*id));
        }
    }

    #[test]
    fn table6_rows_name_the_slot_of_their_flag_pattern() {
        for r in TABLE6 {
            if r.low == 0 {
                assert_eq!(r.reported, Reported::Torque);
                continue;
            }
            let slot = PATTERNS.iter().position(|p| *p == r.low).unwrap();
            let m = MotorId::Wheel(Wheel::Fr);
            assert_eq!(slot_target(slot, m), Some(r.reported.target(m)));
            assert_eq!(r.tolerable, !r.high);
        }
        let v = table6();
        assert_eq!(v[3].reported, "motor.W.torque");
        assert_eq!((v[2].l1, v[2].l2, v[2].h), (1, 1, 1));
    }

    /// The FL motor at standstill carrying a steady `i_q` = 200 A (`v_q = R i_q`, the model
    /// free of dead time so that the nominal model predicts the measurement exactly), with
    /// `fault` applied to the measurement from 0.1 s and `H_FL` confirmed from 0.2 s if
    /// `high`. Returns (fault, tolerable) of every event that began, in order.
    fn sensor_row(fault: impl Fn(&mut MotorSample), high: bool) -> Vec<(FaultTarget, bool)> {
        use wheeldiag_core::math::park::{Dq, SinCos, dq_to_ab};
        let mut model = motor_model();
        model.dead_time_voltage = 0.0;
        let mut d = Diagnoser::new_vehicle(
            VehicleModelParams::default(),
            model,
            DiagnoserConfig::default(),
            1e-3,
            50e-6,
        )
        .unwrap();
        let fl = MotorId::Wheel(Wheel::Fl);
        let (theta, iq) = (1.0, 200.0);
        let (ia, ib) = dq_to_ab(Dq { d: 0.0, q: iq }, SinCos::of(theta));
        let mut began = Vec::new();
        for k in 0..6000usize {
            let t = k as f64 * 50e-6;
            let mut s = MotorSample {
                t,
                ia,
                ib,
                theta,
                omega_r: 0.0,
                vd: 0.0,
                vq: model.r * iq,
            };
            if t >= 0.1 {
                fault(&mut s);
            }
            d.step_motor(fl, &s);
            if k % 20 == 19 {
                let h = (high && (0.2..0.2 + 1e-3).contains(&t))
                    .then(|| EventChange::Began(h_event(Wheel::Fl, t)));
                for c in d.apply_high_level(t, h.iter()).changes.iter() {
                    if let EventChange::Began(e) = c {
                        if let HighLevelFault::Target(f) = e.fault {
                            began.push((f, e.tolerable));
                        }
                    }
                }
            }
        }
        began
    }

    /// A sensor fault applied to a motor sample.
    type Corrupt = dyn Fn(&mut MotorSample);

    #[test]
    fn the_integrated_diagnoser_decides_the_sensor_rows_of_table6() {
        let fl = MotorId::Wheel(Wheel::Fl);
        let faults: [(u8, &Corrupt); 3] = [
            (L1, &|s| s.ia += 100.0),
            (L2, &|s| s.ib *= 2.0),
            // At standstill the position threshold is generous; a 0.5 rad offset moves both phase
            // residuals by about |i| 0.5 = 100 A, clearly over it (the row's logic is under test).
            (L1 | L2, &|s| s.theta += 0.5),
        ];
        for (low, fault) in faults {
            let row = |high: bool| {
                *TABLE6
                    .iter()
                    .find(|r| r.low == low && r.high == high)
                    .unwrap()
            };
            // H = 0: the sensor fault, tolerable.
            let r0 = row(false);
            assert_eq!(
                sensor_row(fault, false),
                [(r0.reported.target(fl), r0.tolerable)],
                "{low}"
            );
            // H = 1 while it lasts: re-issued as intolerable.
            let r1 = row(true);
            assert_eq!(
                sensor_row(fault, true),
                [
                    (r0.reported.target(fl), r0.tolerable),
                    (r1.reported.target(fl), r1.tolerable)
                ],
                "{low}"
            );
        }
    }

    fn h_event(w: Wheel, t: f64) -> Event<HighLevelFault> {
        Event {
            fault: HighLevelFault::Target(torque(w)),
            tolerable: false,
            detected_at: t,
            cleared_at: None,
            residuals: 0b1000_0000_1000,
            candidates: 0,
            plausibility: 0,
        }
    }

    #[test]
    fn the_integrated_diagnoser_reports_h_without_low_level_flags_as_an_intolerable_torque_fault() {
        let row = TABLE6.iter().find(|r| r.low == 0 && r.high).unwrap();
        let mut d = Diagnoser::new_vehicle(
            VehicleModelParams::default(),
            motor_model(),
            DiagnoserConfig::default(),
            1e-3,
            50e-6,
        )
        .unwrap();
        let began = [EventChange::Began(h_event(Wheel::Rr, 5.2))];
        let out = d.apply_high_level(5.2, began.iter());
        assert_eq!(out.high_level_flags, [false, false, false, true]);
        let changes: Vec<_> = out.changes.iter().copied().collect();
        assert_eq!(changes.len(), 1);
        let EventChange::Began(e) = changes[0] else {
            panic!("{changes:?}")
        };
        let m = MotorId::Wheel(Wheel::Rr);
        assert_eq!(e.fault, HighLevelFault::Target(row.reported.target(m)));
        assert_eq!(e.tolerable, row.tolerable);
        assert_eq!(e.detected_at, 5.2);
        // Withdrawn when the high level withdraws it.
        let mut ended = h_event(Wheel::Rr, 5.2);
        ended.cleared_at = Some(6.0);
        let out = d.apply_high_level(6.0, [EventChange::Ended(ended)].iter());
        assert!(matches!(
            out.changes.iter().next(),
            Some(EventChange::Ended(e)) if e.cleared_at == Some(6.0)
        ));
    }
}
