//! The campaign file (`campaigns/NAME.toml`, documented in `docs/campaigns.md`): what to sample
//! and how many runs. Parsing validates everything before any run starts; errors name the key,
//! the value and the line, like scenario errors. Unknown keys are errors.

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;
use wheeldiag_core::{FaultKind, FaultTarget};
use wheeldiag_sim::preset::{Preset, PresetKind};

/// A closed interval `[lo, hi]` sampled uniformly (`lo == hi`: a constant).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Range {
    /// A constant.
    pub const fn constant(v: f64) -> Self {
        Range { lo: v, hi: v }
    }

    /// A range from `lo` to `hi`.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Range { lo, hi }
    }
}

/// The longitudinal modes of the sampled driver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Longitudinal {
    /// Constant throttle with one step at a random time.
    Throttle,
    /// Target-speed ramp followed by the built-in speed controller.
    Speed,
}

/// The steering manoeuvres of the sampled driver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Manoeuvre {
    /// No steering.
    Straight,
    /// A sine steer from a random time on.
    Sine,
    /// One full sine period (left, then right), a lane change.
    LaneChange,
    /// A ramp to a constant angle (steady cornering).
    StepSteer,
}

impl Manoeuvre {
    /// Every manoeuvre.
    pub const ALL: [Manoeuvre; 4] = [
        Manoeuvre::Straight,
        Manoeuvre::Sine,
        Manoeuvre::LaneChange,
        Manoeuvre::StepSteer,
    ];

    fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.as_str() == s)
    }

    /// The name used in campaign files.
    pub const fn as_str(self) -> &'static str {
        match self {
            Manoeuvre::Straight => "straight",
            Manoeuvre::Sine => "sine",
            Manoeuvre::LaneChange => "lane-change",
            Manoeuvre::StepSteer => "step-steer",
        }
    }
}

/// The sampled driver (`[driver]`).
#[derive(Clone, Debug, PartialEq)]
pub struct DriverRanges {
    /// `modes`: chosen uniformly.
    pub modes: Vec<Longitudinal>,
    /// `throttle`: fraction of the maximum torque.
    pub throttle: Range,
    /// `throttle_step`: change of the throttle at a random time in the run's middle half.
    pub throttle_step: Range,
    /// `speed_change`: the target speed ramps from the initial speed by this much, m/s.
    pub speed_change: Range,
    /// `manoeuvres`: chosen uniformly.
    pub manoeuvres: Vec<Manoeuvre>,
    /// `steer_amplitude`, rad (front-wheel angle).
    pub steer_amplitude: Range,
    /// `lateral_acceleration`, m/s²: instead of `steer_amplitude`, the peak lateral
    /// acceleration of the manoeuvre, turned into a front-wheel angle at the run's initial
    /// speed by the steady-state single-track gain of `steer_model`.
    pub lateral_acceleration: Option<Range>,
    /// `steer_frequency`, Hz (sine and lane change).
    pub steer_frequency: Range,
    /// The single-track model that turns `lateral_acceleration` into a steering angle.
    pub steer_model: SteerModel,
}

/// Steady-state single-track steering (Gillespie ch. 6): `δ = a_y (l + K v²) / v²`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteerModel {
    /// Wheelbase `l`, m.
    pub wheelbase: f64,
    /// Understeer gradient `K = m/l (l_r/C_αf − l_f/C_αr)`, rad/(m/s²).
    pub understeer: f64,
}

impl SteerModel {
    /// The model of the diagnoser's nominal vehicle `m`.
    pub fn of(m: &wheeldiag_core::vehicle::VehicleModelParams) -> Self {
        let l = m.lf + m.lr;
        SteerModel {
            wheelbase: l,
            understeer: m.mass / l * (m.lr / m.c_alpha_f - m.lf / m.c_alpha_r),
        }
    }

    /// The front-wheel angle (rad) for a steady lateral acceleration `ay` (m/s²) at speed
    /// `v` (m/s), with the speed floored at 1 m/s.
    pub fn steer_for(&self, ay: f64, v: f64) -> f64 {
        let v2 = v.max(1.0).powi(2);
        ay * (self.wheelbase + self.understeer * v2) / v2
    }
}

/// The sampled faults (`[faults]`).
#[derive(Clone, Debug, PartialEq)]
pub struct FaultRanges {
    /// Targets that may fail, in [`FaultTarget::VEHICLE_TARGETS`] order.
    pub targets: Vec<FaultTarget>,
    /// Kinds that may occur.
    pub kinds: Vec<FaultKind>,
    /// `onset`: start time, s.
    pub onset: Range,
    /// `duration`: how long a fault lasts, s.
    pub duration: Range,
    /// `permanent`: fraction of faults without end.
    pub permanent: f64,
    /// `magnitude."FAMILY".KIND` overrides of [`default_magnitude`].
    pub magnitude: BTreeMap<(String, String), Range>,
}

/// A validated campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct CampaignSpec {
    /// `[a-z0-9-]+`.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Campaign seed: run `i` is a function of (`seed`, `i`) only.
    pub seed: u64,
    /// Number of runs.
    pub runs: u64,
    /// Fraction of the runs without fault.
    pub fault_free: f64,
    /// Duration of each run, s.
    pub duration: Range,
    /// Vehicle preset.
    pub vehicle_preset: String,
    /// Motor preset.
    pub motor_preset: String,
    /// Initial speed, m/s.
    pub vx: Range,
    /// Road friction.
    pub mu: Range,
    /// Driver.
    pub driver: DriverRanges,
    /// Relative uniform deviations of vehicle preset parameters (`[deviation]`): name ->
    /// (nominal preset value, ±fraction).
    pub deviation: BTreeMap<String, (f64, f64)>,
    /// Sensor noise on.
    pub noise: bool,
    /// `[diagnosis]` overrides passed to every run, as TOML values.
    pub diagnosis: BTreeMap<String, toml::Value>,
    /// Faults.
    pub faults: FaultRanges,
    /// `[ftti]`: the fault-tolerant time intervals the detection times are judged against.
    pub ftti: Ftti,
}

/// The target groups whose detection times are judged against an FTTI, in report order:
/// (`[ftti]` key, what it covers).
pub const FTTI_GROUPS: [(&str, &str); 5] = [
    ("torque", "motor.W.torque"),
    ("current", "motor.W.current_a, motor.W.current_b"),
    ("position", "motor.W.position"),
    ("wheel_speed", "sensor.wheel_speed.W"),
    ("vehicle", "sensor.ax, ay, yaw_rate, vx, vx_gps, steer"),
];

/// The FTTI group (a key of [`FTTI_GROUPS`]) of a target.
pub fn ftti_group(target: &str) -> &'static str {
    if target.ends_with(".torque") {
        "torque"
    } else if target.ends_with(".current_a") || target.ends_with(".current_b") {
        "current"
    } else if target.ends_with(".position") {
        "position"
    } else if target.starts_with("sensor.wheel_speed.") {
        "wheel_speed"
    } else {
        "vehicle"
    }
}

/// `[ftti]`: fault-tolerant time interval per target group and the reaction time, s. A fault
/// counts as detected in time if it was detected within `FTTI - reaction`.
#[derive(Clone, Debug, PartialEq)]
pub struct Ftti {
    /// Per group of [`FTTI_GROUPS`], in that order, s.
    pub groups: [f64; 5],
    /// The time the reaction to a detected fault needs (degradation, torque cut), s.
    pub reaction: f64,
}

impl Default for Ftti {
    /// 200 ms for drive torque (NXP's figure for EV traction over-torque at ASIL D), 500 ms
    /// for every other group; 50 ms reaction.
    fn default() -> Self {
        Ftti {
            groups: [0.2, 0.5, 0.5, 0.5, 0.5],
            reaction: 0.05,
        }
    }
}

impl Ftti {
    /// The FTTI of `group` (a key of [`FTTI_GROUPS`]), s.
    pub fn of(&self, group: &str) -> f64 {
        FTTI_GROUPS
            .iter()
            .position(|(g, _)| *g == group)
            .and_then(|i| self.groups.get(i).copied())
            .unwrap_or(0.5)
    }
}

/// A campaign that cannot run, with where and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {}{message}", place(*line, key))]
pub struct SpecError {
    /// The file.
    pub origin: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// Dotted key.
    pub key: String,
    /// What is wrong, with the value.
    pub message: String,
}

/// `line N: `key`: ` of a [`SpecError`], each part only when known (a syntax error has no key).
fn place(line: Option<usize>, key: &str) -> String {
    let mut out = line.map(|l| format!("line {l}: ")).unwrap_or_default();
    if !key.is_empty() {
        out.push_str(&format!("`{key}`: "));
    }
    out
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawRange {
    One(f64),
    Two(Vec<f64>),
}

/// `[magnitude."FAMILY"]`: kind -> range.
type RawKindRanges = BTreeMap<String, Spanned<RawRange>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCampaign {
    name: Spanned<String>,
    description: Option<String>,
    seed: Option<Spanned<i64>>,
    runs: Spanned<i64>,
    fault_free: Option<Spanned<f64>>,
    duration: Option<Spanned<RawRange>>,
    vehicle: Option<RawPreset>,
    motor: Option<RawPreset>,
    initial: Option<RawInitial>,
    road: Option<RawRoad>,
    driver: Option<RawDriver>,
    deviation: Option<BTreeMap<String, Spanned<f64>>>,
    sensors: Option<RawSensors>,
    diagnosis: Option<BTreeMap<String, Spanned<toml::Value>>>,
    faults: Option<RawFaults>,
    magnitude: Option<BTreeMap<String, Spanned<RawKindRanges>>>,
    ftti: Option<BTreeMap<String, Spanned<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPreset {
    preset: Spanned<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInitial {
    vx: Option<Spanned<RawRange>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRoad {
    mu: Option<Spanned<RawRange>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSensors {
    noise: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDriver {
    modes: Option<Spanned<Vec<String>>>,
    throttle: Option<Spanned<RawRange>>,
    throttle_step: Option<Spanned<RawRange>>,
    speed_change: Option<Spanned<RawRange>>,
    manoeuvres: Option<Spanned<Vec<String>>>,
    steer_amplitude: Option<Spanned<RawRange>>,
    lateral_acceleration: Option<Spanned<RawRange>>,
    steer_frequency: Option<Spanned<RawRange>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFaults {
    targets: Option<Spanned<Vec<String>>>,
    kinds: Option<Spanned<Vec<String>>>,
    onset: Option<Spanned<RawRange>>,
    duration: Option<Spanned<RawRange>>,
    permanent: Option<Spanned<f64>>,
}

/// `[ftti]`: `default` (for the groups not named; 0.5 s), one key per group of
/// [`FTTI_GROUPS`] (`torque` 0.2 s unless given), `reaction` (0.05 s); every value finite and
/// > 0, the reaction shorter than every FTTI.
fn ftti(cx: &Ctx<'_>, raw: BTreeMap<String, Spanned<f64>>) -> Result<Ftti, SpecError> {
    let mut out = Ftti::default();
    let mut set = [false; 5];
    for (k, v) in &raw {
        let x = *v.get_ref();
        let key = format!("ftti.{k}");
        if !(x.is_finite() && x > 0.0) {
            return Err(cx.err(v, &key, format!("a time > 0 s, got {x}")));
        }
        match k.as_str() {
            "default" => {}
            "reaction" => out.reaction = x,
            g => match FTTI_GROUPS.iter().position(|(n, _)| *n == g) {
                Some(i) => {
                    if let (Some(slot), Some(done)) = (out.groups.get_mut(i), set.get_mut(i)) {
                        *slot = x;
                        *done = true;
                    }
                }
                None => {
                    return Err(cx.err(
                        v,
                        &key,
                        "unknown key (expected default, reaction, torque, current, position, \
                         wheel_speed or vehicle)",
                    ));
                }
            },
        }
    }
    if let Some(d) = raw.get("default") {
        for (i, (g, _)) in FTTI_GROUPS.iter().enumerate() {
            // The torque FTTI stays 200 ms unless named itself.
            if *g != "torque" && !set.get(i).copied().unwrap_or(true) {
                if let Some(slot) = out.groups.get_mut(i) {
                    *slot = *d.get_ref();
                }
            }
        }
    }
    if let Some((i, f)) = out
        .groups
        .iter()
        .enumerate()
        .find(|(_, f)| **f <= out.reaction)
    {
        let group = FTTI_GROUPS.get(i).map_or("", |g| g.0);
        let at = raw
            .get(group)
            .or_else(|| raw.get("reaction"))
            .or_else(|| raw.get("default"));
        let msg = format!(
            "the reaction time {} s must be shorter than the FTTI of {group} ({f} s)",
            out.reaction
        );
        return Err(match at {
            Some(v) => cx.err(v, "ftti.reaction", msg),
            None => SpecError {
                origin: cx.origin.to_string(),
                line: None,
                key: "ftti.reaction".into(),
                message: msg,
            },
        });
    }
    Ok(out)
}

/// The family of a target: the wheel replaced by `W` (`motor.W.torque`, `sensor.wheel_speed.W`).
pub fn family(target: &str) -> String {
    ["fl", "fr", "rl", "rr"]
        .iter()
        .fold(target.to_string(), |s, w| {
            s.replace(&format!(".{w}."), ".W.")
                .replace(&format!("wheel_speed.{w}"), "wheel_speed.W")
        })
}

/// Every target family, in [`FaultTarget::VEHICLE_TARGETS`] order.
pub fn families() -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for t in FaultTarget::VEHICLE_TARGETS {
        let f = family(&t.to_string());
        if !out.contains(&f) {
            out.push(f);
        }
    }
    out
}

/// The built-in magnitude range of `kind` faults on target family `family` (in the signal's
/// unit; for `gain` the deviation `|g - 1|`; `None` for `stuck` and `dropout`, which have none).
/// Chosen to span from about the sensor's noise and the model's uncertainty (hard to see) to a
/// clearly degrading fault; the campaign file can override every range.
pub fn default_magnitude(family: &str, kind: FaultKind) -> Option<Range> {
    let [offset, gain, drift, noise] = match family {
        "sensor.ax" | "sensor.ay" => [(0.3, 2.0), (0.1, 0.5), (0.1, 1.0), (0.1, 1.0)],
        "sensor.yaw_rate" => [(0.02, 0.15), (0.1, 0.5), (0.01, 0.05), (0.01, 0.05)],
        "sensor.vx" => [(0.5, 3.0), (0.05, 0.3), (0.2, 1.0), (0.2, 1.0)],
        "sensor.vx_gps" => [(0.5, 3.0), (0.05, 0.3), (0.2, 1.0), (0.3, 1.5)],
        "sensor.steer" => [(0.01, 0.05), (0.1, 0.5), (0.005, 0.02), (0.005, 0.02)],
        "sensor.wheel_speed.W" => [(0.5, 5.0), (0.03, 0.2), (0.3, 2.0), (0.3, 2.0)],
        "motor.W.torque" => [(20.0, 100.0), (0.2, 0.6), (10.0, 50.0), (10.0, 50.0)],
        "motor.W.current_a" | "motor.W.current_b" => {
            [(10.0, 60.0), (0.1, 0.5), (10.0, 50.0), (5.0, 30.0)]
        }
        "motor.W.position" => [(0.1, 0.5), (0.02, 0.1), (0.2, 1.0), (0.05, 0.3)],
        _ => return None,
    };
    let r = |(lo, hi): (f64, f64)| Some(Range::new(lo, hi));
    match kind {
        FaultKind::Offset => r(offset),
        FaultKind::Gain => r(gain),
        FaultKind::Drift => r(drift),
        FaultKind::Noise => r(noise),
        FaultKind::Stuck | FaultKind::Dropout => None,
    }
}

/// Matches `pattern` (`*` matches any run of characters) against `s`, in time linear in
/// `pattern.len() * s.len()` at worst: on a mismatch it resumes after the last `*` only (a
/// recursive match of each `*` took exponential time on `motor.****...t_b`, a fuzzer's
/// campaign file that hung `Campaign::new`).
pub fn glob(pattern: &str, s: &str) -> bool {
    let (p, s) = (pattern.as_bytes(), s.as_bytes());
    let (mut pi, mut si) = (0, 0);
    // After the last `*` seen: where the pattern goes on, and where in `s` that `*` ends.
    let mut resume: Option<(usize, usize)> = None;
    while si < s.len() {
        match (p.get(pi), s.get(si)) {
            (Some(b'*'), _) => {
                pi += 1;
                resume = Some((pi, si));
            }
            (Some(a), Some(b)) if a == b => {
                pi += 1;
                si += 1;
            }
            _ => match resume {
                Some((rp, rs)) => {
                    pi = rp;
                    si = rs + 1;
                    resume = Some((rp, rs + 1));
                }
                None => return false,
            },
        }
    }
    p.get(pi..)
        .is_some_and(|rest| rest.iter().all(|c| *c == b'*'))
}

struct Ctx<'a> {
    origin: &'a str,
    starts: Vec<usize>,
}

impl Ctx<'_> {
    fn line_of(&self, offset: usize) -> usize {
        self.starts.partition_point(|&s| s <= offset).max(1)
    }

    fn err<T>(&self, at: &Spanned<T>, key: &str, msg: impl Into<String>) -> SpecError {
        SpecError {
            origin: self.origin.to_string(),
            line: Some(self.line_of(at.span().start)),
            key: key.to_string(),
            message: msg.into(),
        }
    }

    fn range(
        &self,
        raw: Option<Spanned<RawRange>>,
        key: &str,
        default: Range,
        ok: impl Fn(f64) -> bool,
        rule: &str,
    ) -> Result<Range, SpecError> {
        let Some(raw) = raw else { return Ok(default) };
        let r = match raw.get_ref() {
            RawRange::One(v) => Range::constant(*v),
            RawRange::Two(v) => match v.as_slice() {
                [lo, hi] => Range::new(*lo, *hi),
                _ => {
                    return Err(self.err(
                        &raw,
                        key,
                        format!("a number or [lo, hi], got {} numbers", v.len()),
                    ));
                }
            },
        };
        if !(r.lo.is_finite() && r.hi.is_finite() && ok(r.lo) && ok(r.hi)) {
            return Err(self.err(
                &raw,
                key,
                format!("must be {rule}, got [{}, {}]", r.lo, r.hi),
            ));
        }
        if r.lo > r.hi {
            return Err(self.err(&raw, key, format!("lo {} above hi {}", r.lo, r.hi)));
        }
        Ok(r)
    }

    fn fraction(
        &self,
        raw: Option<Spanned<f64>>,
        key: &str,
        default: f64,
    ) -> Result<f64, SpecError> {
        match raw {
            None => Ok(default),
            Some(v) if (0.0..=1.0).contains(v.get_ref()) => Ok(*v.get_ref()),
            Some(v) => Err(self.err(&v, key, format!("must be in [0, 1], got {}", v.get_ref()))),
        }
    }

    fn choices<T: Copy>(
        &self,
        raw: Option<Spanned<Vec<String>>>,
        key: &str,
        default: &[T],
        parse: impl Fn(&str) -> Option<T>,
        allowed: &str,
    ) -> Result<Vec<T>, SpecError> {
        let Some(raw) = raw else {
            return Ok(default.to_vec());
        };
        let mut out = Vec::new();
        for s in raw.get_ref() {
            out.push(
                parse(s)
                    .ok_or_else(|| self.err(&raw, key, format!("{s:?} is not one of {allowed}")))?,
            );
        }
        if out.is_empty() {
            return Err(self.err(&raw, key, "must not be empty"));
        }
        Ok(out)
    }
}

/// The most runs a campaign may have: run names are `NAME-000123` (six digits), and the
/// campaign keeps a fault-free flag per run. Issue 17: `runs = 100000000000` aborted the
/// process (an 800 GB allocation of the fault-free shuffle) instead of an error.
pub const MAX_RUNS: u64 = 1_000_000;

fn positive(x: f64) -> bool {
    x > 0.0
}

impl CampaignSpec {
    /// Parses and validates a campaign file's text; `origin` (the file name) prefixes errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, SpecError> {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        let cx = Ctx { origin, starts };
        let raw: RawCampaign = wheeldiag_sim::tomlde::from_str(text).map_err(|e| SpecError {
            origin: origin.to_string(),
            line: e.span.map(|s| cx.line_of(s.start)),
            key: e.key,
            message: e.message,
        })?;
        let name = raw.name.get_ref().clone();
        if name.is_empty()
            || !name
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-')
        {
            return Err(cx.err(
                &raw.name,
                "name",
                format!("must match [a-z0-9-]+, got {name:?}"),
            ));
        }
        let seed = match &raw.seed {
            None => 0,
            Some(s) => u64::try_from(*s.get_ref())
                .map_err(|_| cx.err(s, "seed", format!("must be >= 0, got {}", s.get_ref())))?,
        };
        let runs = u64::try_from(*raw.runs.get_ref())
            .ok()
            .filter(|&r| r > 0 && r <= MAX_RUNS)
            .ok_or_else(|| {
                cx.err(
                    &raw.runs,
                    "runs",
                    format!(
                        "must be > 0 and at most {MAX_RUNS}, got {}",
                        raw.runs.get_ref()
                    ),
                )
            })?;
        let fault_free = cx.fraction(raw.fault_free, "fault_free", 0.2)?;
        let duration = cx.range(
            raw.duration,
            "duration",
            Range::constant(10.0),
            positive,
            "> 0 s",
        )?;
        let preset =
            |p: Option<RawPreset>, d: &str| p.map_or(d.to_string(), |p| p.preset.into_inner());
        let vehicle_preset = preset(raw.vehicle, "e-class-sedan");
        let motor_preset = preset(raw.motor, "ac6-100kw-ipmsm");
        let bad_preset = |key: &str, e: wheeldiag_sim::preset::PresetError| SpecError {
            origin: origin.to_string(),
            line: None,
            key: key.to_string(),
            message: e.to_string(),
        };
        let vehicle = Preset::builtin(PresetKind::Vehicle, &vehicle_preset)
            .map_err(|e| bad_preset("vehicle.preset", e))?;
        Preset::builtin(PresetKind::Motor, &motor_preset)
            .map_err(|e| bad_preset("motor.preset", e))?;
        let vx = cx.range(
            raw.initial.and_then(|i| i.vx),
            "initial.vx",
            Range::new(5.0, 30.0),
            |x| x >= 0.0,
            ">= 0 m/s",
        )?;
        let mu = cx.range(
            raw.road.and_then(|r| r.mu),
            "road.mu",
            Range::constant(1.0),
            |x| x > 0.0 && x <= 1.5,
            "in (0, 1.5]",
        )?;
        let d = raw.driver.unwrap_or(RawDriver {
            modes: None,
            throttle: None,
            throttle_step: None,
            speed_change: None,
            manoeuvres: None,
            steer_amplitude: None,
            lateral_acceleration: None,
            steer_frequency: None,
        });
        if let (Some(_), Some(la)) = (&d.steer_amplitude, &d.lateral_acceleration) {
            return Err(cx.err(
                la,
                "driver.lateral_acceleration",
                "give steer_amplitude or lateral_acceleration, not both",
            ));
        }
        let driver = DriverRanges {
            modes: cx.choices(
                d.modes,
                "driver.modes",
                &[Longitudinal::Throttle, Longitudinal::Speed],
                |s| match s {
                    "throttle" => Some(Longitudinal::Throttle),
                    "speed" => Some(Longitudinal::Speed),
                    _ => None,
                },
                "\"throttle\", \"speed\"",
            )?,
            throttle: cx.range(
                d.throttle,
                "driver.throttle",
                Range::new(0.05, 0.4),
                |x| x.abs() <= 1.0,
                "in [-1, 1]",
            )?,
            throttle_step: cx.range(
                d.throttle_step,
                "driver.throttle_step",
                Range::constant(0.0),
                |x| x.abs() <= 1.0,
                "in [-1, 1]",
            )?,
            speed_change: cx.range(
                d.speed_change,
                "driver.speed_change",
                Range::constant(0.0),
                f64::is_finite,
                "finite",
            )?,
            manoeuvres: cx.choices(
                d.manoeuvres,
                "driver.manoeuvres",
                &[Manoeuvre::Straight],
                Manoeuvre::parse,
                "\"straight\", \"sine\", \"lane-change\", \"step-steer\"",
            )?,
            steer_amplitude: cx.range(
                d.steer_amplitude,
                "driver.steer_amplitude",
                Range::new(0.005, 0.03),
                |x| (0.0..=0.5).contains(&x),
                "in [0, 0.5] rad",
            )?,
            lateral_acceleration: match d.lateral_acceleration {
                None => None,
                Some(raw) => Some(cx.range(
                    Some(raw),
                    "driver.lateral_acceleration",
                    Range::constant(0.0),
                    |x| (0.0..=10.0).contains(&x),
                    "in [0, 10] m/s²",
                )?),
            },
            steer_frequency: cx.range(
                d.steer_frequency,
                "driver.steer_frequency",
                Range::new(0.2, 1.0),
                positive,
                "> 0 Hz",
            )?,
            steer_model: SteerModel::of(&wheeldiag_core::vehicle::VehicleModelParams::default()),
        };
        let mut deviation = BTreeMap::new();
        for (k, v) in raw.deviation.unwrap_or_default() {
            let x = *v.get_ref();
            if !(0.0..1.0).contains(&x) {
                return Err(cx.err(
                    &v,
                    &format!("deviation.{k}"),
                    format!("a relative deviation in [0, 1), got {x}"),
                ));
            }
            let nominal = vehicle
                .param(&k)
                .and_then(|p| {
                    p.value
                        .as_float()
                        .or(p.value.as_integer().map(|i| i as f64))
                })
                .ok_or_else(|| {
                    cx.err(
                        &v,
                        &format!("deviation.{k}"),
                        format!("not a numeric parameter of vehicle preset {vehicle_preset:?}"),
                    )
                })?;
            deviation.insert(k, (nominal, x));
        }
        let noise = raw.sensors.and_then(|s| s.noise).unwrap_or(true);
        let diagnosis = raw
            .diagnosis
            .unwrap_or_default()
            .into_iter()
            .map(|(k, v)| (k, v.into_inner()))
            .collect();
        let f = raw.faults.unwrap_or(RawFaults {
            targets: None,
            kinds: None,
            onset: None,
            duration: None,
            permanent: None,
        });
        let targets = match f.targets {
            None => FaultTarget::VEHICLE_TARGETS.to_vec(),
            Some(pats) => {
                let mut chosen = Vec::new();
                for p in pats.get_ref() {
                    let hit: Vec<FaultTarget> = FaultTarget::VEHICLE_TARGETS
                        .into_iter()
                        .filter(|t| glob(p, &t.to_string()))
                        .collect();
                    if hit.is_empty() {
                        return Err(cx.err(
                            &pats,
                            "faults.targets",
                            format!("{p:?} matches no fault target of spec/scenario.md"),
                        ));
                    }
                    chosen.extend(hit);
                }
                FaultTarget::VEHICLE_TARGETS
                    .into_iter()
                    .filter(|t| chosen.contains(t))
                    .collect()
            }
        };
        let kinds = cx.choices(
            f.kinds,
            "faults.kinds",
            &FaultKind::ALL,
            |s| s.parse().ok(),
            "offset, gain, stuck, drift, noise, dropout",
        )?;
        let onset = cx.range(
            f.onset,
            "faults.onset",
            Range::new(2.0, 6.0),
            |x| x >= 0.0,
            ">= 0 s",
        )?;
        let fdur = cx.range(
            f.duration,
            "faults.duration",
            Range::new(0.5, 3.0),
            positive,
            "> 0 s",
        )?;
        let permanent = cx.fraction(f.permanent, "faults.permanent", 0.0)?;
        let known = families();
        let mut magnitude = BTreeMap::new();
        for (fam, table) in raw.magnitude.unwrap_or_default() {
            if !known.contains(&fam) {
                return Err(cx.err(
                    &table,
                    &format!("magnitude.{fam}"),
                    format!("not a target family (one of {})", known.join(", ")),
                ));
            }
            for (kind, r) in table.into_inner() {
                let key = format!("magnitude.{fam}.{kind}");
                let k: FaultKind = kind.parse().map_err(|_| {
                    cx.err(
                        &r,
                        &key,
                        "not a fault kind with a magnitude (offset, gain, drift, noise)",
                    )
                })?;
                if default_magnitude(&fam, k).is_none() {
                    return Err(cx.err(&r, &key, format!("{k} faults have no magnitude")));
                }
                let range = cx.range(Some(r), &key, Range::constant(0.0), |x| x >= 0.0, ">= 0")?;
                magnitude.insert((fam.clone(), kind), range);
            }
        }
        if onset.lo >= duration.lo {
            return Err(SpecError {
                origin: origin.to_string(),
                line: None,
                key: "faults.onset".into(),
                message: format!(
                    "onset from {} s must lie inside the shortest run ({} s)",
                    onset.lo, duration.lo
                ),
            });
        }
        let ftti = ftti(&cx, raw.ftti.unwrap_or_default())?;
        Ok(CampaignSpec {
            name,
            description: raw.description.unwrap_or_default(),
            seed,
            runs,
            fault_free,
            duration,
            vehicle_preset,
            motor_preset,
            vx,
            mu,
            driver,
            deviation,
            noise,
            diagnosis,
            faults: FaultRanges {
                targets,
                kinds,
                onset,
                duration: fdur,
                permanent,
                magnitude,
            },
            ftti,
        })
    }

    /// The magnitude range of `kind` on `target` (file override, else [`default_magnitude`]).
    pub fn magnitude(&self, target: FaultTarget, kind: FaultKind) -> Option<Range> {
        let fam = family(&target.to_string());
        default_magnitude(&fam, kind)?;
        self.faults
            .magnitude
            .get(&(fam.clone(), kind.as_str().to_string()))
            .copied()
            .or_else(|| default_magnitude(&fam, kind))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(extra: &str) -> Result<CampaignSpec, SpecError> {
        CampaignSpec::parse(&format!("name = \"x\"\nruns = 3\n{extra}"), "c")
    }

    #[test]
    fn ftti_defaults_and_overrides() {
        let f = spec("").unwrap().ftti;
        assert_eq!(f, Ftti::default());
        assert_eq!(
            (f.of("torque"), f.of("vehicle"), f.reaction),
            (0.2, 0.5, 0.05)
        );
        let f = spec("[ftti]\ndefault = 0.8\ncurrent = 0.3\nreaction = 0.02\n")
            .unwrap()
            .ftti;
        // `default` covers the groups not named, but not torque's 200 ms.
        assert_eq!(f.groups, [0.2, 0.3, 0.8, 0.8, 0.8]);
        assert_eq!(f.reaction, 0.02);
        assert_eq!(
            spec("[ftti]\ntorque = 0.1\n").unwrap().ftti.of("torque"),
            0.1
        );
        for (bad, key) in [
            ("[ftti]\ntorque = -0.1\n", "ftti.torque"),
            ("[ftti]\nsteering = 0.1\n", "ftti.steering"),
            ("[ftti]\nreaction = 0.3\n", "ftti.reaction"),
            ("[ftti]\ntorque = 0.04\n", "ftti.reaction"),
        ] {
            let e = spec(bad).unwrap_err();
            assert_eq!(e.key, key, "{bad}: {e}");
            assert!(e.line.is_some(), "{bad}: {e}");
        }
        assert_eq!(ftti_group("motor.rr.torque"), "torque");
        assert_eq!(ftti_group("motor.fl.current_b"), "current");
        assert_eq!(ftti_group("motor.fl.position"), "position");
        assert_eq!(ftti_group("sensor.wheel_speed.rl"), "wheel_speed");
        assert_eq!(ftti_group("sensor.vx_gps"), "vehicle");
    }

    #[test]
    fn a_minimal_file_takes_the_defaults() {
        let c = CampaignSpec::parse("name = \"x\"\nruns = 3\n", "x.toml").unwrap();
        assert_eq!((c.runs, c.seed, c.fault_free), (3, 0, 0.2));
        assert_eq!(c.faults.targets.len(), 26);
        assert_eq!(c.faults.kinds.len(), 6);
        assert_eq!(c.duration, Range::constant(10.0));
    }

    #[test]
    fn errors_name_the_key_and_the_line() {
        let e = CampaignSpec::parse(
            "name = \"x\"\nruns = 3\n[road]\nmu = [0.5, 2.0]\n",
            "c.toml",
        )
        .unwrap_err();
        assert_eq!((e.line, e.key.as_str()), (Some(4), "road.mu"));
        assert!(
            e.to_string().starts_with("c.toml: line 4: `road.mu`"),
            "{e}"
        );
        let e = CampaignSpec::parse("name = \"x\"\nruns = 3\nbogus = 1\n", "c.toml").unwrap_err();
        assert_eq!(e.line, Some(3));
        assert!(e.message.contains("bogus"), "{e}");
        let e = CampaignSpec::parse(
            "name = \"x\"\nruns = 3\n[faults]\ntargets = [\"sensor.nope\"]\n",
            "c",
        )
        .unwrap_err();
        assert_eq!((e.line, e.key.as_str()), (Some(4), "faults.targets"));
        let e = CampaignSpec::parse(
            "name = \"x\"\nruns = 3\n[magnitude.\"sensor.ax\"]\nstuck = [1, 2]\n",
            "c",
        )
        .unwrap_err();
        assert_eq!(e.key, "magnitude.sensor.ax.stuck");
    }

    /// Issue 17 (fuzzing of campaign files): `runs = 100000000000` aborted the process on an
    /// 800 GB allocation; it is an error naming the key and line, and the largest count works.
    #[test]
    fn runs_100000000000_is_an_error_not_an_abort() {
        let e = CampaignSpec::parse("name = \"x\"\nruns = 100000000000\n", "c.toml").unwrap_err();
        assert_eq!((e.line, e.key.as_str()), (Some(2), "runs"));
        assert!(e.message.contains("at most 1000000"), "{e}");
        let c = CampaignSpec::parse("name = \"x\"\nruns = 1000000\n", "c.toml").unwrap();
        assert_eq!(c.runs, MAX_RUNS);
        assert_eq!(crate::sample::fault_free_flags(&c).len(), 1_000_000);
    }

    /// Issue 17: a type error names its key as well as its line, nested ones included.
    #[test]
    fn a_wrong_type_names_its_key_and_line() {
        let e = CampaignSpec::parse("name = \"x\"\nruns = \"ten\"\n", "c.toml").unwrap_err();
        assert_eq!((e.line, e.key.as_str()), (Some(2), "runs"));
        assert_eq!(
            e.to_string(),
            "c.toml: line 2: `runs`: invalid type: string \"ten\", expected i64"
        );
        let e = CampaignSpec::parse(
            "name = \"x\"\nruns = 3\n[driver]\nmodes = [\"throttle\", 5]\n",
            "c.toml",
        )
        .unwrap_err();
        assert_eq!(
            (e.line, e.key.as_str()),
            (Some(4), "driver.modes[2]"),
            "{e}"
        );
        let e = CampaignSpec::parse("name = \"x\"\nruns = 3\n[vehicle]\npreset = 7\n", "c.toml")
            .unwrap_err();
        assert_eq!((e.line, e.key.as_str()), (Some(4), "vehicle.preset"), "{e}");
        let e = CampaignSpec::parse(
            "name = \"x\"\nruns = 3\n[deviation]\nmass = \"10 %\"\n",
            "c.toml",
        )
        .unwrap_err();
        assert_eq!((e.line, e.key.as_str()), (Some(4), "deviation.mass"), "{e}");
        // A syntax error has no key, and no empty one in its text.
        let e = CampaignSpec::parse("name = \n", "c.toml").unwrap_err();
        assert_eq!(e.key, "");
        assert!(!e.to_string().contains("``"), "{e}");
    }

    #[test]
    fn lateral_acceleration_becomes_a_speed_dependent_steering_angle() {
        let s = CampaignSpec::parse(
            "name = \"x\"\nruns = 3\n[driver]\nmanoeuvres = [\"sine\"]\nlateral_acceleration = [2.0, 2.0]\n",
            "t",
        )
        .unwrap();
        assert_eq!(s.driver.lateral_acceleration, Some(Range::constant(2.0)));
        let m = s.driver.steer_model;
        // Steady single-track: the yaw rate of the angle is a_y / v.
        let (l, k) = (m.wheelbase, m.understeer);
        assert!(k > 0.0 && l > 2.5, "{m:?}");
        for v in [8.0, 20.0, 35.0] {
            let delta = m.steer_for(2.0, v);
            let yaw = v * delta / (l + k * v * v);
            assert!((yaw * v / 2.0 - 1.0).abs() < 1e-12, "{v}: {delta}");
        }
        assert!(m.steer_for(2.0, 8.0) > 5.0 * m.steer_for(2.0, 35.0));
        let both = CampaignSpec::parse(
            "name = \"x\"\nruns = 3\n[driver]\nsteer_amplitude = 0.01\nlateral_acceleration = 2.0\n",
            "t",
        )
        .unwrap_err();
        assert_eq!(
            (both.key.as_str(), both.line),
            ("driver.lateral_acceleration", Some(5))
        );
    }

    #[test]
    fn target_patterns_and_families() {
        assert!(glob("motor.*.torque", "motor.rr.torque"));
        assert!(glob("*", "") && glob("**", "x") && !glob("x*", "") && glob("a*b*c", "aXbYbc"));
        assert!(!glob("a*b*c", "aXbYbd") && glob("*_b", "motor.fl.current_b"));
        assert!(!glob("motor.*.torque", "motor.rr.current_a"));
        assert!(glob("sensor.*", "sensor.wheel_speed.fl"));
        assert_eq!(family("motor.fl.current_a"), "motor.W.current_a");
        assert_eq!(family("sensor.wheel_speed.rr"), "sensor.wheel_speed.W");
        assert_eq!(families().len(), 11);
        let c = CampaignSpec::parse("name = \"x\"\nruns = 3\n[faults]\ntargets = [\"motor.*.torque\", \"sensor.ax\"]\n[magnitude.\"motor.W.torque\"]\ngain = [0.3, 0.3]\n", "c").unwrap();
        assert_eq!(c.faults.targets.len(), 5);
        assert_eq!(
            c.magnitude(FaultTarget::VEHICLE_TARGETS[10], FaultKind::Gain),
            Some(Range::constant(0.3))
        );
        assert_eq!(
            c.magnitude(FaultTarget::VEHICLE_TARGETS[10], FaultKind::Stuck),
            None
        );
    }

    #[test]
    fn a_target_pattern_of_many_stars_is_matched_at_once_not_in_exponential_time() {
        // fuzz/regressions/campaign_file/many-stars.toml: `motor.` and 41 stars before `t_b`
        // hung the recursive matcher (more than 10 s per target).
        let pattern = format!("motor.{}t_b", "*".repeat(41));
        let hits: Vec<String> = FaultTarget::VEHICLE_TARGETS
            .iter()
            .map(|t| t.to_string())
            .filter(|t| glob(&pattern, t))
            .collect();
        assert_eq!(
            hits,
            [
                "motor.fl.current_b",
                "motor.fr.current_b",
                "motor.rl.current_b",
                "motor.rr.current_b"
            ]
        );
        // The recursive matcher would not have finished this within a day.
        assert!(!glob(&format!("{}x", "*".repeat(60)), &"a".repeat(60)));
    }
}
