//! Sections 3-4: low-level residuals and the integrated decision against the simulator.
//!
//! [`probe`] runs a scenario through the simulator and the core [`Diagnoser`] directly (the
//! same diagnoser `simulate` builds) so that, besides the events, the margins are visible:
//! per motor the largest level/threshold of r13, r14 and `r_θ` outside the fault windows.

use std::ops::ControlFlow;
use wheeldiag_core::highlevel::HighLevelFault;
use wheeldiag_core::integrated::{DiagnosedEvent, Diagnoser};
use wheeldiag_core::isolation::debounce::EventChange;
use wheeldiag_core::lowlevel::{L1, L2, PATTERNS};
use wheeldiag_core::{MotorId, MotorSample, VehicleSample, Wheel};
use wheeldiag_session::simulate::SimulateConfig;
use wheeldiag_sim::run::{MotorTrace, Observer, VehicleTrace, run};
use wheeldiag_sim::scenario::ScenarioKind;

use crate::common::repo_scenario;

/// Largest level/threshold of one motor's residuals over a set of samples.
#[derive(Clone, Copy, Debug, Default)]
pub struct Margin {
    /// r13, r14 (envelope / th_ia), `|r_θ|` / th_θ.
    pub ratio: [f64; 3],
    /// Time of each maximum, s.
    pub at: [f64; 3],
}

impl Margin {
    fn add(&mut self, t: f64, r: [f64; 3]) {
        for ((x, best), at) in r.iter().zip(&mut self.ratio).zip(&mut self.at) {
            if *x > *best {
                *best = *x;
                *at = t;
            }
        }
    }
    /// The largest of the three ratios.
    pub fn max(&self) -> f64 {
        self.ratio.iter().copied().fold(0.0, f64::max)
    }
}

/// What [`probe`] saw.
#[derive(Debug, Default)]
pub struct Probe {
    /// Events of the integrated diagnosis (vehicle: delivered at the vehicle steps; bench: the
    /// low level's), in order of their changes.
    pub began: Vec<DiagnosedEvent>,
    /// Per motor (wheel order; the bench is index 0): margins outside every fault window
    /// (plus 0.5 s after it, for the envelopes and model transients).
    pub free: [Margin; 4],
    /// Per fault window (scenario order), per motor: margins in its second half.
    pub fault: Vec<[Margin; 4]>,
    /// Per wheel: `H_W` (eq. 44) was confirmed at a vehicle step while the low level had a
    /// sensor fault of W confirmed.
    pub high: [bool; 4],
}

struct ProbeObserver {
    diag: Diagnoser,
    windows: Vec<(f64, f64)>,
    out: Probe,
}

impl ProbeObserver {
    fn record(&mut self, c: &EventChange<wheeldiag_core::integrated::DiagnosedFault>) {
        if let EventChange::Began(e) = c {
            self.out.began.push(*e);
        }
    }
}

impl Observer for ProbeObserver {
    fn vehicle(&mut self, s: &VehicleSample, _: &VehicleTrace) -> ControlFlow<()> {
        let out = *self.diag.step_vehicle(s);
        for (w, wheel) in Wheel::ALL.iter().enumerate() {
            let low = self.diag.low_level(MotorId::Wheel(*wheel)).confirmed();
            if out.high_level_flags[w] && low.is_some() {
                self.out.high[w] = true;
            }
        }
        let changes: Vec<_> = out.changes.iter().copied().collect();
        for c in &changes {
            self.record(c);
        }
        ControlFlow::Continue(())
    }

    fn motor(&mut self, motor: MotorId, s: &MotorSample, _: &MotorTrace) -> ControlFlow<()> {
        let bench = self.diag.is_bench();
        let o = *self.diag.step_motor(motor, s);
        if bench {
            for c in o.changes.iter() {
                let lifted = match c {
                    EventChange::Began(e) => EventChange::Began(lift(e)),
                    EventChange::Ended(e) => EventChange::Ended(lift(e)),
                };
                self.record(&lifted);
            }
        }
        if !o.evaluable {
            return ControlFlow::Continue(());
        }
        let r = [
            o.level[0] / o.threshold[0],
            o.level[1] / o.threshold[1],
            o.r_theta.abs() / o.threshold_theta,
        ];
        let i = if bench { 0 } else { motor.index() };
        let t = s.t;
        let free = self.windows.iter().all(|(a, b)| t < *a || t > b + 0.5);
        if free {
            self.out.free[i].add(t, r);
        }
        for (k, (a, b)) in self.windows.iter().enumerate() {
            if t > 0.5 * (a + b) && t < *b {
                if let Some(m) = self.out.fault.get_mut(k) {
                    m[i].add(t, r);
                }
            }
        }
        ControlFlow::Continue(())
    }
}

fn lift(
    e: &wheeldiag_core::isolation::debounce::Event<wheeldiag_core::FaultTarget>,
) -> DiagnosedEvent {
    DiagnosedEvent {
        fault: HighLevelFault::Target(e.fault),
        tolerable: e.tolerable,
        detected_at: e.detected_at,
        cleared_at: e.cleared_at,
        residuals: e.residuals,
        candidates: e.candidates,
        plausibility: e.plausibility,
    }
}

/// Simulates `text` and diagnoses it with the integrated diagnoser, keeping the margins.
pub fn probe(text: &str) -> Probe {
    let cfg = SimulateConfig::from_text(text, "test").unwrap_or_else(|e| panic!("{e:#}"));
    let motor_dt = 1.0 / cfg.scenario.rates.motor_control;
    let diag = match cfg.scenario.kind {
        ScenarioKind::Vehicle => Diagnoser::new_vehicle(
            cfg.model,
            cfg.motor_model,
            cfg.diagnosis,
            1.0 / cfg.scenario.rates.vehicle,
            motor_dt,
        ),
        ScenarioKind::MotorBench => Diagnoser::new_bench(cfg.motor_model, cfg.diagnosis, motor_dt),
    }
    .unwrap();
    let windows: Vec<(f64, f64)> = cfg
        .scenario
        .faults
        .iter()
        .map(|f| (f.start, f.end.unwrap_or(cfg.scenario.duration)))
        .collect();
    let out = Probe {
        fault: vec![[Margin::default(); 4]; windows.len()],
        ..Probe::default()
    };
    let mut obs = ProbeObserver { diag, windows, out };
    run(&cfg.scenario, &cfg.setup, &mut obs).unwrap();
    obs.out
}

/// A vehicle scenario: E-class sedan with four AC6 drives starting at `vx0` (m/s), `driver`
/// the body of the `[driver]` table, faults `(target, kind, value, start, end)`.
pub fn vehicle(
    name: &str,
    duration: f64,
    vx0: f64,
    driver: &str,
    faults: &[(&str, &str, f64, f64, f64)],
) -> String {
    let mut s = format!(
        "name = \"{name}\"\nduration = {duration}\nseed = 3\n[initial]\nvx = {vx0}\n[driver]\n{driver}\n"
    );
    for (target, kind, value, start, end) in faults {
        s += &format!(
            "[[fault]]\ntarget = \"{target}\"\nkind = \"{kind}\"\nvalue = {value}\nstart = {start}\nend = {end}\n"
        );
    }
    s
}

fn name(e: &DiagnosedEvent) -> String {
    match e.fault {
        HighLevelFault::Target(t) => t.to_string(),
        HighLevelFault::Unknown => "unknown".into(),
    }
}

fn show(label: &str, p: &Probe) {
    println!("{label}");
    for e in &p.began {
        println!(
            "  {} at {:.4} s, tolerable {}",
            name(e),
            e.detected_at,
            e.tolerable
        );
    }
    for (w, m) in p.free.iter().enumerate() {
        println!(
            "  motor {w}: fault-free max level/th r13 r14 r_theta {:.2?}",
            m.ratio
        );
    }
}

/// The paper's three sensor faults on both benches (Tables 4 and 5): each isolated to its
/// sensor, in order, within 25 ms (10 ms debounce plus the filters), nothing else; the
/// fault-free parts keep every residual below 0.7 of its threshold.
#[test]
fn bench_paper_faults_are_isolated_with_bounded_delays() {
    for path in [
        "scenarios/paper/fig9-ac6-torque-control.toml",
        "scenarios/paper/fig15-lab-speed-control.toml",
    ] {
        let text = repo_scenario(path);
        let p = probe(&text);
        show(path, &p);
        let cfg = wheeldiag_session::simulate::SimulateConfig::from_text(&text, path).unwrap();
        let faults = &cfg.scenario.faults;
        let got: Vec<(String, bool)> = p.began.iter().map(|e| (name(e), e.tolerable)).collect();
        let want: Vec<(String, bool)> = faults
            .iter()
            .map(|f| (f.target.to_string(), true))
            .collect();
        assert_eq!(got, want, "{path}");
        for (e, f) in p.began.iter().zip(faults) {
            let delay = e.detected_at - f.start;
            println!("  {}: delay {:.1} ms", f.target, 1e3 * delay);
            assert!(
                (0.009..0.025).contains(&delay),
                "{path} {}: {delay}",
                f.target
            );
        }
        assert!(p.free[0].max() < 0.7, "{path}: {:?}", p.free[0]);
    }
}

/// Table 3 derived from simulation: a residual "rises" for a fault if its envelope in the
/// fault window exceeds twice its fault-free maximum (AC6 bench, Table 4 faults). The pattern
/// is the one the diagnoser isolates with ([`PATTERNS`]: r13 ↔ `L1`, r14 ↔ `L2`).
#[test]
fn table3_signature_from_simulation_equals_the_diagnosers() {
    let p = probe(&repo_scenario(
        "scenarios/paper/fig9-ac6-torque-control.toml",
    ));
    let free = p.free[0].ratio;
    for (slot, window) in p.fault.iter().enumerate() {
        let m = window[0].ratio;
        let mut rose = 0u8;
        if m[0] > 2.0 * free[0] {
            rose |= L1;
        }
        if m[1] > 2.0 * free[1] {
            rose |= L2;
        }
        println!(
            "slot {slot}: fault {:.2?} vs free {:.2?}",
            &m[..2],
            &free[..2]
        );
        assert_eq!(Some(&rose), PATTERNS.get(slot), "slot {slot}");
    }
}

const WHEELS: [&str; 4] = ["fl", "fr", "rl", "rr"];

/// Every paper fault at every wheel in the vehicle (60 km/h, throttle 0.3: about 170 A per
/// drive; the offset keeps the paper's 0.2 i_max): the first event answering it names the
/// faulty motor's sensor, within 40 ms; events of other motors or targets do not occur
/// (`motor.W.torque` of the same wheel may follow when the high level sees the torque
/// disturbance, Table 6).
#[test]
fn vehicle_faults_are_isolated_to_their_motor_and_sensor_at_every_wheel() {
    for w in WHEELS {
        for (sensor, kind, value) in [
            ("current_a", "offset", 100.0),
            ("current_b", "gain", 2.0),
            ("position", "offset", 0.1),
        ] {
            let target = format!("motor.{w}.{sensor}");
            let p = probe(&vehicle(
                "v",
                0.8,
                16.667,
                "throttle = 0.3",
                &[(&target, kind, value, 0.3, 0.5)],
            ));
            let first = p
                .began
                .first()
                .unwrap_or_else(|| panic!("{target}: nothing"));
            let delay = first.detected_at - 0.3;
            println!("{target}: {} after {:.1} ms", name(first), 1e3 * delay);
            assert_eq!(name(first), target);
            assert!((0.009..0.04).contains(&delay), "{target}: {delay}");
            let torque = format!("motor.{w}.torque");
            for e in &p.began {
                assert!(
                    name(e) == target || name(e) == torque,
                    "{target}: {}",
                    name(e)
                );
            }
        }
    }
}

/// Fault-free driving raises nothing: standstill, throttle steps 0 → 0.8 → −0.5 → 0 from rest
/// and at 60 km/h, cruise at 30, 80 and 130 km/h, all with sensor noise, 12-bit current and
/// angle quantisation, the inverter's dead time and the plant's hot winding and magnet
/// (R × 1.10, φ_m × 0.97). Margin kept: every residual below 0.6 of its threshold.
#[test]
fn fault_free_vehicle_runs_raise_nothing() {
    let steps = "throttle = [[0.0, 0.0], [0.2, 0.0], [0.21, 0.8], [0.6, 0.8], [0.61, -0.5], [1.0, -0.5], [1.01, 0.0]]";
    let cases = [
        ("standstill", 0.0, "throttle = 0.0".to_string(), 0.5),
        ("steps-from-rest", 0.0, steps.to_string(), 1.2),
        ("steps-60", 16.667, steps.to_string(), 1.2),
        ("cruise-30", 8.333, "speed = 8.333".to_string(), 0.6),
        ("cruise-80", 22.222, "speed = 22.222".to_string(), 0.6),
        ("cruise-130", 36.111, "speed = 36.111".to_string(), 0.6),
    ];
    let mut worst = 0.0f64;
    for (label, vx, driver, duration) in cases {
        let p = probe(&vehicle(label, duration, vx, &driver, &[]));
        show(label, &p);
        assert!(p.began.is_empty(), "{label}: {:?}", p.began);
        for m in &p.free {
            worst = worst.max(m.max());
        }
    }
    println!("largest fault-free level/threshold: {worst:.2}");
    assert!(worst < 0.6, "{worst}");
    let p = probe(&repo_scenario(
        "scenarios/paper/vehicle-throttle-steps.toml",
    ));
    show("vehicle-throttle-steps", &p);
    assert!(p.began.is_empty(), "{:?}", p.began);
}

/// The shipped vehicle scenarios: each fault isolated to its motor and sensor; Table 6 decides
/// `tolerable` by whether the high level confirmed `H_W` while it was reported.
#[test]
fn shipped_vehicle_scenarios_follow_table6() {
    for (path, target, wheel) in [
        (
            "scenarios/paper/vehicle-fl-current-a.toml",
            "motor.fl.current_a",
            0,
        ),
        (
            "scenarios/paper/vehicle-fr-current-b.toml",
            "motor.fr.current_b",
            1,
        ),
        (
            "scenarios/paper/vehicle-rr-position.toml",
            "motor.rr.position",
            3,
        ),
    ] {
        let p = probe(&repo_scenario(path));
        show(path, &p);
        let first = p.began.first().unwrap_or_else(|| panic!("{path}: nothing"));
        assert_eq!(name(first), target);
        assert!((0.5..0.54).contains(&first.detected_at), "{path}");
        let sensor: Vec<_> = p.began.iter().filter(|e| name(e) == target).collect();
        // Tolerable first; intolerable again only if H_W was confirmed (Table 6).
        assert!(sensor[0].tolerable || p.high[wheel], "{path}");
        if sensor.iter().any(|e| !e.tolerable) {
            assert!(p.high[wheel], "{path}");
        }
    }
}

/// Table 6 in the vehicle, rows the simulator can produce: a drive-torque loss (gain 0.7) that
/// no motor sensor explains is `motor.W.torque`, intolerable (the high level's H_W without a
/// low-level flag), and the low level stays silent; a large phase-current offset (300 A) gives
/// a torque ripple at the electrical frequency: reported as the current sensor, tolerable or
/// not as the high level decides.
#[test]
fn table6_rows_in_the_vehicle() {
    let p = probe(&vehicle(
        "torque",
        1.8,
        16.667,
        "throttle = 0.3",
        &[("motor.rr.torque", "gain", 0.7, 0.3, 1.3)],
    ));
    show("torque", &p);
    let first = p.began.first().expect("motor.rr.torque not detected");
    assert_eq!(
        (name(first).as_str(), first.tolerable),
        ("motor.rr.torque", false)
    );
    assert!(p.began.iter().all(|e| name(e) == "motor.rr.torque"));
    assert!(p.fault[0].iter().all(|m| m.max() < 1.0), "{:?}", p.fault[0]);

    let p = probe(&vehicle(
        "big-offset",
        1.3,
        16.667,
        "throttle = 0.3",
        &[("motor.fl.current_a", "offset", 300.0, 0.3, 0.8)],
    ));
    show("big-offset", &p);
    let first = p.began.first().expect("offset not detected");
    assert_eq!(name(first), "motor.fl.current_a");
    let intolerable = p
        .began
        .iter()
        .any(|e| name(e) == "motor.fl.current_a" && !e.tolerable);
    assert_eq!(intolerable, p.high[0], "{:?}", p.began);
}

/// Regression (broad campaign run 514): a speed-controlled cruise at 10 m/s, where a drive's
/// current hovers around the dead-time band at 130 rad/s electrical. The free-running model
/// there is off by 8-10 A once its dead time is learnt 3 % low (the fit cannot tell it from
/// the weak magnet at this speed; 1 V is 33 A here), and the position threshold took the
/// band's share of the period from that model current: it fell by half and raised
/// `motor.fr.position` at 1.678 s. Now the smaller of the model's and the measured current
/// counts. Fault-free: nothing is raised, and `r_θ` keeps a margin.
#[test]
fn a_cruise_at_ten_metres_per_second_raises_no_position_event() {
    let text = "name = \"cruise-10\"\nduration = 2.0\nseed = 3874578467\n\
        [vehicle]\ncg_height = 0.5796214194740269\nmass = 1818.1663085954185\n\
        rolling_resistance = 0.006023923442874493\nyaw_inertia = 4118.406400426686\n\
        [road]\nmu = 0.96\n[initial]\nvx = 10.32026789483433\n\
        [driver]\nspeed = [[0.0, 10.32026789483433], [10.0, 8.93299896078396]]\n";
    let p = probe(text);
    show("cruise-10", &p);
    assert!(p.began.is_empty(), "{:?}", p.began);
    for m in &p.free {
        assert!(m.ratio[2] < 0.95, "{m:?}");
    }
}
