//! The seeded expansion of a campaign into runs. Run `i` depends only on the campaign seed and
//! `i` (its own xoshiro256++ stream, seeded with `seed ^ splitmix64(i)`), so any run can be
//! re-made alone, on any machine, in any order; each run is written as scenario text
//! (spec/scenario.md), the same text `wheeldiag simulate` accepts.

use crate::spec::{CampaignSpec, Longitudinal, Manoeuvre, Range};
use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use wheeldiag_core::vehicle::VehicleModelParams;
use wheeldiag_core::{FaultKind, FaultTarget};
use wheeldiag_sim::scenario::MAX_STEER;

/// One sampled fault.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedFault {
    /// Target (spec/scenario.md).
    pub target: String,
    /// Kind.
    pub kind: String,
    /// The scenario's `value` (0 for stuck and dropout).
    pub value: f64,
    /// Size of the fault (|offset|, |gain - 1|, |drift rate|, noise σ; 0 for stuck, dropout).
    pub magnitude: f64,
    /// Start, s.
    pub start: f64,
    /// End, s (`None`: to the end).
    pub end: Option<f64>,
}

/// One sampled run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunPlan {
    /// Index in the campaign.
    pub index: u64,
    /// Scenario name, `CAMPAIGN-NNNNNN`.
    pub name: String,
    /// Duration, s.
    pub duration: f64,
    /// Noise seed of the scenario.
    pub noise_seed: u64,
    /// Initial speed, m/s.
    pub vx: f64,
    /// Road friction.
    pub mu: f64,
    /// `throttle` or `speed`.
    pub longitudinal: String,
    /// Steering manoeuvre.
    pub manoeuvre: String,
    /// `[driver]` lines of the scenario.
    pub driver_toml: String,
    /// Plant parameter overrides (name, value).
    pub vehicle: Vec<(String, f64)>,
    /// Injected faults (empty: a fault-free run).
    pub faults: Vec<PlannedFault>,
}

/// SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
/// OOPSLA 2014): decorrelates neighbouring run indices before they seed a stream.
pub const fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The random stream of run `index` of a campaign seeded `seed`.
pub fn run_rng(seed: u64, index: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed ^ splitmix64(index))
}

fn uniform(rng: &mut impl Rng, r: Range) -> f64 {
    if r.hi > r.lo {
        rng.random_range(r.lo..=r.hi)
    } else {
        r.lo
    }
}

fn pick<T: Copy>(rng: &mut impl Rng, items: &[T]) -> Option<T> {
    if items.is_empty() {
        return None;
    }
    items.get(rng.random_range(0..items.len())).copied()
}

fn sign(rng: &mut impl Rng) -> f64 {
    if rng.random_bool(0.5) { 1.0 } else { -1.0 }
}

/// Which runs are fault-free: the `round(runs * fault_free)` runs with the lowest keyed hash of
/// their index, so the share is exact and every shard computes the same set.
pub fn fault_free_flags(spec: &CampaignSpec) -> Vec<bool> {
    let n_free = (spec.runs as f64 * spec.fault_free).round() as usize;
    let key = |i: u64| splitmix64(spec.seed.rotate_left(17) ^ splitmix64(i ^ 0x5eed));
    let mut order: Vec<u64> = (0..spec.runs).collect();
    order.sort_by_key(|&i| (key(i), i));
    let mut flags = vec![false; order.len()];
    for &i in order.iter().take(n_free) {
        if let Some(f) = flags.get_mut(i as usize) {
            *f = true;
        }
    }
    flags
}

fn table(points: &[(f64, f64)]) -> String {
    let items: Vec<String> = points
        .iter()
        .map(|(t, v)| format!("[{t:?}, {v:?}]"))
        .collect();
    format!("[{}]", items.join(", "))
}

/// Samples run `index` of `spec` (`fault_free` from [`fault_free_flags`]).
pub fn plan(spec: &CampaignSpec, index: u64, fault_free: bool) -> RunPlan {
    let mut rng = run_rng(spec.seed, index);
    let duration = uniform(&mut rng, spec.duration);
    let vx = uniform(&mut rng, spec.vx);
    let mu = uniform(&mut rng, spec.mu);
    let d = &spec.driver;
    let mode = pick(&mut rng, &d.modes).unwrap_or(Longitudinal::Throttle);
    let mut driver = String::new();
    match mode {
        Longitudinal::Throttle => {
            let t0 = uniform(&mut rng, d.throttle);
            let step = uniform(&mut rng, d.throttle_step);
            let ts = rng.random_range(0.25..=0.75) * duration;
            if step == 0.0 {
                let _ = writeln!(driver, "throttle = {t0:?}");
            } else {
                let t1 = (t0 + step).clamp(-1.0, 1.0);
                let pts = [(0.0, t0), (ts, t0), (ts + 0.2, t1)];
                let _ = writeln!(driver, "throttle = {}", table(&pts));
            }
        }
        Longitudinal::Speed => {
            let change = uniform(&mut rng, d.speed_change);
            let v1 = (vx + change).max(0.0);
            if change == 0.0 {
                let _ = writeln!(driver, "speed = {vx:?}");
            } else {
                let _ = writeln!(driver, "speed = {}", table(&[(0.0, vx), (duration, v1)]));
            }
        }
    }
    let manoeuvre = pick(&mut rng, &d.manoeuvres).unwrap_or(Manoeuvre::Straight);
    // A lateral acceleration asked of a slow car may need more angle than the rack has.
    let amp = sign(&mut rng)
        * match d.lateral_acceleration {
            Some(ay) => d.steer_model.steer_for(uniform(&mut rng, ay), vx),
            None => uniform(&mut rng, d.steer_amplitude),
        }
        .min(MAX_STEER);
    let freq = uniform(&mut rng, d.steer_frequency);
    let ts = rng.random_range(0.1..=0.5) * duration;
    match manoeuvre {
        Manoeuvre::Straight => {}
        Manoeuvre::Sine => {
            let _ = writeln!(
                driver,
                "steer = {{ sine = {{ amplitude = {amp:?}, frequency = {freq:?}, start = {ts:?} }} }}"
            );
        }
        Manoeuvre::LaneChange => {
            let p = 1.0 / freq;
            let pts = [
                (0.0, 0.0),
                (ts, 0.0),
                (ts + 0.25 * p, amp),
                (ts + 0.75 * p, -amp),
                (ts + p, 0.0),
            ];
            let _ = writeln!(driver, "steer = {}", table(&pts));
        }
        Manoeuvre::StepSteer => {
            let pts = [(0.0, 0.0), (ts, 0.0), (ts + 0.5, amp)];
            let _ = writeln!(driver, "steer = {}", table(&pts));
        }
    }
    let vehicle = spec
        .deviation
        .iter()
        .map(|(k, &(nominal, rel))| {
            let f = 1.0 + uniform(&mut rng, Range::new(-rel, rel));
            (k.clone(), nominal * f)
        })
        .collect();
    let noise_seed = rng.random::<u32>().into();
    let mut faults = Vec::new();
    if !fault_free {
        let f = &spec.faults;
        let target = pick(&mut rng, &f.targets).unwrap_or(FaultTarget::Ax);
        let kind = pick(&mut rng, &f.kinds).unwrap_or(FaultKind::Offset);
        let start = uniform(&mut rng, f.onset).min(duration * 0.95);
        let len = uniform(&mut rng, f.duration);
        let permanent = rng.random_bool(f.permanent);
        let end = (!permanent && start + len < duration).then_some(start + len);
        let magnitude = spec
            .magnitude(target, kind)
            .map_or(0.0, |r| uniform(&mut rng, r));
        let s = sign(&mut rng);
        let value = match kind {
            FaultKind::Gain => 1.0 + s * magnitude,
            FaultKind::Offset | FaultKind::Drift => s * magnitude,
            FaultKind::Noise => magnitude,
            FaultKind::Stuck | FaultKind::Dropout => 0.0,
        };
        faults.push(PlannedFault {
            target: target.to_string(),
            kind: kind.to_string(),
            value,
            magnitude,
            start,
            end,
        });
    }
    RunPlan {
        index,
        name: format!("{}-{index:06}", spec.name),
        duration,
        noise_seed,
        vx,
        mu,
        longitudinal: match mode {
            Longitudinal::Throttle => "throttle".into(),
            Longitudinal::Speed => "speed".into(),
        },
        manoeuvre: manoeuvre.as_str().into(),
        driver_toml: driver,
        vehicle,
        faults,
    }
}

/// The diagnoser's nominal model as `[diagnosis]` `model.*` keys, so that a run whose plant
/// deviates from its preset is still diagnosed with the preset's model (and so re-runs alike).
pub fn model_keys(m: &VehicleModelParams) -> Vec<(&'static str, f64)> {
    vec![
        ("mass", m.mass),
        ("sprung_mass", m.sprung_mass),
        ("lf", m.lf),
        ("lr", m.lr),
        ("track_f", m.track_f),
        ("track_r", m.track_r),
        ("h_s", m.h_s),
        ("i_z", m.i_z),
        ("r_eff", m.r_eff),
        ("i_w", m.i_w),
        ("k_x", m.k_x),
        ("eps_x", m.eps_x),
        ("eps_x_load", m.eps_x_load),
        ("k_y", m.k_y),
        ("eps_y", m.eps_y),
        ("c_alpha_f", m.c_alpha_f),
        ("c_alpha_r", m.c_alpha_r),
        ("k_f", m.k_f),
        ("k_r", m.k_r),
        ("g", m.g),
        ("f_roll", m.f_roll),
        ("f_roll_speed", m.f_roll_speed),
        ("aero_drag", m.aero_drag),
        ("drive_friction", m.drive_friction),
    ]
}

fn toml_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => format!("{x:?}"),
        other => other.to_string(),
    }
}

impl RunPlan {
    /// The run as a scenario file. `nominal` is the diagnoser's model of the un-deviated
    /// preset (written as `model.*` when the plant deviates).
    pub fn scenario_toml(
        &self,
        spec: &CampaignSpec,
        nominal: Option<&VehicleModelParams>,
    ) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Run {} of campaign {:?} (seed {})",
            self.index, spec.name, spec.seed
        );
        let _ = writeln!(s, "name = {:?}", self.name);
        let _ = writeln!(s, "duration = {:?}", self.duration);
        let _ = writeln!(s, "seed = {}", self.noise_seed);
        let _ = writeln!(s, "\n[vehicle]\npreset = {:?}", spec.vehicle_preset);
        for (k, v) in &self.vehicle {
            let _ = writeln!(s, "{k} = {v:?}");
        }
        let _ = writeln!(s, "\n[motor]\npreset = {:?}", spec.motor_preset);
        let _ = writeln!(s, "\n[road]\nmu = {:?}", self.mu);
        let _ = writeln!(s, "\n[initial]\nvx = {:?}", self.vx);
        let _ = writeln!(s, "\n[driver]\n{}", self.driver_toml.trim_end());
        let _ = writeln!(s, "\n[sensors]\nnoise = {}", spec.noise);
        let model: Vec<(String, String)> = match (self.vehicle.is_empty(), nominal) {
            (false, Some(m)) => model_keys(m)
                .into_iter()
                .map(|(k, v)| (format!("model.{k}"), format!("{v:?}")))
                .collect(),
            _ => Vec::new(),
        };
        if !spec.diagnosis.is_empty() || !model.is_empty() {
            let _ = writeln!(s, "\n[diagnosis]");
            for (k, v) in &spec.diagnosis {
                let _ = writeln!(s, "{:?} = {}", k, toml_value(v));
            }
            for (k, v) in model
                .iter()
                .filter(|(k, _)| !spec.diagnosis.contains_key(k))
            {
                let _ = writeln!(s, "{k:?} = {v}");
            }
        }
        for f in &self.faults {
            let _ = writeln!(
                s,
                "\n[[fault]]\ntarget = {:?}\nkind = {:?}\nvalue = {:?}\nstart = {:?}",
                f.target, f.kind, f.value, f.start
            );
            if let Some(e) = f.end {
                let _ = writeln!(s, "end = {e:?}");
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(extra: &str) -> CampaignSpec {
        CampaignSpec::parse(&format!("name = \"t\"\nruns = 50\nseed = 9\n{extra}"), "t").unwrap()
    }

    #[test]
    fn a_run_depends_on_seed_and_index_only() {
        let s = spec("");
        let a = plan(&s, 7, false);
        assert_eq!(a, plan(&s, 7, false));
        assert_ne!(a, plan(&s, 8, false));
        let other = CampaignSpec {
            seed: 10,
            ..s.clone()
        };
        assert_ne!(a, plan(&other, 7, false));
    }

    #[test]
    fn the_fault_free_share_is_exact() {
        let s = spec("fault_free = 0.3\n");
        let n = fault_free_flags(&s).iter().filter(|f| **f).count();
        assert_eq!(n, 15);
    }

    #[test]
    fn every_sampled_run_is_a_valid_scenario() {
        let s = spec(
            "[driver]\nmodes = [\"throttle\", \"speed\"]\nthrottle_step = [-0.2, 0.2]\nspeed_change = [-3, 3]\nmanoeuvres = [\"straight\", \"sine\", \"lane-change\", \"step-steer\"]\n[deviation]\nmass = 0.1\n[diagnosis]\n\"debounce.fail_time\" = 0.1\n",
        );
        let nominal = VehicleModelParams::default();
        for i in 0..40 {
            let p = plan(&s, i, i % 5 == 0);
            assert_eq!(p.faults.is_empty(), i % 5 == 0);
            let text = p.scenario_toml(&s, Some(&nominal));
            let (sc, _) = wheeldiag_session::simulate::scenario_from_text(&text, "run")
                .unwrap_or_else(|e| panic!("{e}\n{text}"));
            assert_eq!(sc.faults.len(), p.faults.len());
            for f in &p.faults {
                assert!(f.start >= 2.0 && f.start <= 6.0, "{f:?}");
                let m = f.magnitude;
                match f.kind.as_str() {
                    "gain" => assert!(((f.value - 1.0).abs() - m).abs() < 1e-12),
                    "stuck" | "dropout" => assert_eq!((f.value, m), (0.0, 0.0)),
                    _ => assert_eq!(f.value.abs(), m),
                }
            }
        }
    }

    #[test]
    fn a_slow_car_asked_for_much_lateral_acceleration_steers_no_further_than_the_rack() {
        // calibration-000176: 4 m/s² at 3 m/s asked for 0.65 rad, and the run was refused.
        let s = spec(
            "[initial]\nvx = [3.0, 4.0]\n[driver]\nmanoeuvres = [\"sine\", \"step-steer\"]\nlateral_acceleration = 4.0\n",
        );
        let nominal = VehicleModelParams::default();
        for i in 0..20 {
            let text = plan(&s, i, true).scenario_toml(&s, Some(&nominal));
            let (sc, _) = wheeldiag_session::simulate::scenario_from_text(&text, "run")
                .unwrap_or_else(|e| panic!("{e}\n{text}"));
            let (lo, hi) = sc.driver.steer.range();
            assert!(
                lo >= -MAX_STEER && hi <= MAX_STEER && hi - lo > 0.5,
                "{lo} {hi}"
            );
        }
    }
}
