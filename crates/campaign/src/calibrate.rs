//! `wheeldiag calibrate FILE --false-alarms-per-hour L --margin M`: thresholds from fault-free
//! runs. Every run of the campaign is simulated without its fault; along each run the
//! diagnoser's own residuals and thresholds give, per residual, the *sustained ratio*
//! `s(t) = min over the last fail_time of |r| / th` (the debouncer raises an event only after
//! `fail_time` of uninterrupted exceedance, AUTOSAR jump-down), and its peak over the run.
//! A threshold scaled by `k > peak` never fires in that run. With `H` fault-free hours and a
//! target of `L` false alarms per hour shared by the 13 residual groups (r1-r12 and the
//! low level's r13/r14), each residual may exceed in `m = floor(L H / 13)` runs: its scale is
//! `k = M · (the (m+1)-th largest run peak)`, i.e. the observed rate with a margin `M` on the
//! threshold. All constants of a threshold (c0, c1, c2, cv, cl, cy, fixed; the low level's c0, c_r,
//! c_r_learned, c_phi, c_dt, v0, fixed) scale by its `k`, which scales the threshold exactly
//! (it is linear in them). The debounce time is chosen among candidates: the shortest whose
//! thresholds (geometric mean of the k) are within 10 % of the longest candidate's, since a
//! longer debounce only adds delay beyond that point.

use crate::exec::Campaign;
use crate::fit::{Fit, Samples, fit_quantile};
use crate::sample::plan;
use crate::{Error, Result};
use rayon::prelude::*;
use std::collections::VecDeque;
use std::fmt::Write;
use std::ops::ControlFlow;
use wheeldiag_core::integrated::{Diagnoser, DiagnoserConfig};
use wheeldiag_core::residual::COUNT;
use wheeldiag_core::sequential::{self, Cusum, SequentialSettings};
use wheeldiag_core::threshold::ThresholdConstants;
use wheeldiag_core::{MotorId, MotorSample, VehicleSample};
use wheeldiag_session::scheme::Scheme;
use wheeldiag_session::simulate::SimulateConfig;
use wheeldiag_sim::run::{MotorTrace, Observer, VehicleTrace};

/// Residual groups sharing the false-alarm budget: r1-r12 and the low level.
pub const GROUPS: usize = COUNT + 1;

/// Calibration settings.
#[derive(Clone, Debug)]
pub struct CalibrateOptions {
    /// Target false alarms per fault-free hour.
    pub false_alarms_per_hour: f64,
    /// Factor on the thresholds above the observed peaks (≥ 1).
    pub margin: f64,
    /// Candidate high-level debounce times, s.
    pub fail_times: Vec<f64>,
    /// Worker threads (`None`: all cores).
    pub jobs: Option<usize>,
    /// Fit the high-level thresholds' shapes first, to this quantile of the fault-free
    /// sustained residuals ([`crate::fit`]); `None`: scale the given shapes only.
    pub fit: Option<f64>,
    /// Also choose the sequential test ([`wheeldiag_core::sequential`]) from a third pass over
    /// the runs with the calibrated thresholds: per residual the drift ν of [`DRIFTS`] (those
    /// up to this one) that flags a fault holding `|r| / th` at [`DESIGN_LEVEL`] soonest,
    /// `h / (level − ν)`, with `h` the margin times the fault-free runs' peak sum at that
    /// drift; `None`: no sequential test.
    pub sequential: Option<f64>,
}

/// Smallest decision threshold of a sequential test, s: a residual whose sum never left zero
/// in the fault-free runs is still tested, but only after 0.1 s of its whole threshold's
/// excess over ν (the data say nothing about a margin there).
pub const MIN_SEQUENTIAL_H: f64 = 0.1;

/// The drifts `calibrate --sequential` chooses among, shares of the threshold.
pub const DRIFTS: [f64; 5] = [0.3, 0.4, 0.5, 0.6, 0.7];

/// The level of `|r| / th` (under the threshold) at which a persistent fault should be flagged
/// soonest: the design point of the drift's choice.
pub const DESIGN_LEVEL: f64 = 0.85;

/// Sliding-window maximum of the running minimum over `n` samples (monotonic deque).
#[derive(Clone, Debug)]
pub struct SustainedPeak {
    n: usize,
    i: usize,
    window: VecDeque<(usize, f64)>,
    /// Largest windowed minimum so far.
    pub peak: f64,
}

impl SustainedPeak {
    /// A tracker over windows of `n ≥ 1` samples.
    pub fn new(n: usize) -> Self {
        SustainedPeak {
            n: n.max(1),
            i: 0,
            window: VecDeque::new(),
            peak: 0.0,
        }
    }

    /// Feeds one ratio.
    pub fn push(&mut self, x: f64) {
        while self.window.back().is_some_and(|b| b.1 >= x) {
            self.window.pop_back();
        }
        self.window.push_back((self.i, x));
        while self.window.front().is_some_and(|f| f.0 + self.n <= self.i) {
            self.window.pop_front();
        }
        if self.i + 1 >= self.n
            && let Some(f) = self.window.front()
        {
            self.peak = self.peak.max(f.1);
        }
        self.i += 1;
    }
}

struct Probe {
    diag: Diagnoser,
    high: Vec<[SustainedPeak; COUNT]>,
    low: SustainedPeak,
}

impl Observer for Probe {
    fn vehicle(&mut self, s: &VehicleSample, _: &VehicleTrace) -> ControlFlow<()> {
        self.diag.step_vehicle(s);
        if let Some(h) = self.diag.high_level() {
            let o = h.output();
            for set in &mut self.high {
                for (j, p) in set.iter_mut().enumerate() {
                    let ok = o.values.evaluable & (1 << j) != 0;
                    let (r, th) = (o.values.r[j].abs(), o.thresholds[j]);
                    p.push(if ok && th > 0.0 && r.is_finite() {
                        r / th
                    } else {
                        0.0
                    });
                }
            }
        }
        ControlFlow::Continue(())
    }

    fn motor(&mut self, m: MotorId, s: &MotorSample, _: &MotorTrace) -> ControlFlow<()> {
        let o = self.diag.step_motor(m, s);
        let ratio = if o.evaluable {
            o.level
                .iter()
                .zip(&o.threshold)
                .map(|(l, t)| if *t > 0.0 { l / t } else { 0.0 })
                .fold(0.0, f64::max)
        } else {
            0.0
        };
        // One tracker for the four motors is enough: ratios of a motor come every 4th sample,
        // so its window counts samples of all four (n is scaled accordingly).
        self.low.push(ratio);
        ControlFlow::Continue(())
    }
}

/// The sequential test's sums along a fault-free run for every drift of [`DRIFTS`],
/// unclamped, and their peaks: per high-level residual; for the low level the phases' (r13,
/// r14) and the position residual's, over the four motors.
struct SequentialProbe {
    diag: Diagnoser,
    high: [Cusum<COUNT>; DRIFTS.len()],
    low: [[Cusum<3>; 4]; DRIFTS.len()],
    high_peak: [[f64; COUNT]; DRIFTS.len()],
    low_peak: [[f64; 2]; DRIFTS.len()],
}

/// Peaks of the sums of one run, per drift of [`DRIFTS`].
type SequentialPeaks = ([[f64; COUNT]; DRIFTS.len()], [[f64; 2]; DRIFTS.len()]);

impl Observer for SequentialProbe {
    fn vehicle(&mut self, s: &VehicleSample, _: &VehicleTrace) -> ControlFlow<()> {
        self.diag.step_vehicle(s);
        if let Some(h) = self.diag.high_level() {
            let o = h.output();
            let z: [f64; COUNT] =
                std::array::from_fn(|j| sequential::normalised(o.values.r[j], o.thresholds[j]));
            for (c, peak) in self.high.iter_mut().zip(&mut self.high_peak) {
                c.accumulate(&z, u32::from(o.values.evaluable));
                for (p, g) in peak.iter_mut().zip(c.sums()) {
                    *p = p.max(*g);
                }
            }
        }
        ControlFlow::Continue(())
    }

    fn motor(&mut self, m: MotorId, s: &MotorSample, _: &MotorTrace) -> ControlFlow<()> {
        let o = self.diag.step_motor(m, s);
        let z = [
            sequential::normalised(o.level[0], o.threshold[0]),
            sequential::normalised(o.level[1], o.threshold[1]),
            sequential::normalised(o.r_theta, o.threshold_theta),
        ];
        let evaluable = if o.evaluable { 0b111 } else { 0 };
        let w = m.index().min(3);
        for (motors, peak) in self.low.iter_mut().zip(&mut self.low_peak) {
            if let Some(c) = motors.get_mut(w) {
                c.accumulate(&z, evaluable);
                let g = c.sums();
                peak[0] = peak[0].max(g[0]).max(g[1]);
                peak[1] = peak[1].max(g[2]);
            }
        }
        ControlFlow::Continue(())
    }
}

/// The sequential test's peaks of fault-free run `index` under `config`, per drift.
fn sequential_run(c: &Campaign, index: u64, config: &DiagnoserConfig) -> Result<SequentialPeaks> {
    let (name, cfg, mut diagnosis) = fault_free_run(c, index, Some(config))?;
    diagnosis.low = config.low;
    diagnosis.high.debounce = config.high.debounce;
    let s = &cfg.scenario;
    let vdt = 1.0 / s.rates.vehicle;
    let mdt = 1.0 / s.rates.motor_control;
    let diag = Diagnoser::new_vehicle(cfg.model, cfg.motor_model, diagnosis, vdt, mdt)
        .map_err(|error| Error::Diagnoser { run: name, error })?;
    let mut probe = SequentialProbe {
        diag,
        high: DRIFTS.map(|d| {
            Cusum::new(
                SequentialSettings {
                    drift: [d; COUNT],
                    h: [f64::INFINITY; COUNT],
                },
                vdt,
            )
        }),
        low: DRIFTS.map(|d| {
            [Cusum::new(
                SequentialSettings {
                    drift: [d; 3],
                    h: [f64::INFINITY; 3],
                },
                mdt,
            ); 4]
        }),
        high_peak: [[0.0; COUNT]; DRIFTS.len()],
        low_peak: [[0.0; 2]; DRIFTS.len()],
    };
    wheeldiag_sim::run::run(&cfg.scenario, &cfg.setup, &mut probe)?;
    Ok((probe.high_peak, probe.low_peak))
}

/// One residual's sequential test from its runs' peaks per drift (`peaks[i][run]`): the drift
/// up to `max_drift` that flags [`DESIGN_LEVEL`] soonest, its `h`, and the peak it came from.
fn choose_sequential(
    peaks: &[Vec<f64>],
    allowed: usize,
    margin: f64,
    max_drift: f64,
) -> (f64, f64, f64) {
    let mut best = (DRIFTS[DRIFTS.len() - 1], f64::INFINITY, 0.0);
    let mut best_time = f64::INFINITY;
    for (d, p) in DRIFTS.iter().zip(peaks) {
        if *d > max_drift + 1e-12 {
            continue;
        }
        let peak = kth_largest(p.clone(), allowed);
        let h = (margin * peak).max(MIN_SEQUENTIAL_H);
        let time = h / (DESIGN_LEVEL - d);
        if time < best_time {
            best_time = time;
            best = (*d, h, peak);
        }
    }
    best
}

/// Peaks of one fault-free run: per candidate fail time, per residual; and the low level's.
struct RunPeaks {
    hours: f64,
    high: Vec<[f64; COUNT]>,
    low: f64,
}

/// Run `index` of the campaign without its fault, and the diagnoser's settings for it:
/// `thresholds`' high-level thresholds, if given, over the run's own settings.
fn fault_free_run(
    c: &Campaign,
    index: u64,
    thresholds: Option<&DiagnoserConfig>,
) -> Result<(String, SimulateConfig, DiagnoserConfig)> {
    let p = plan(&c.spec, index, true);
    let text = p.scenario_toml(&c.spec, Some(&c.nominal));
    let cfg = SimulateConfig::from_text(&text, &p.name)?;
    // The fits start from the paper's forms, whatever the default scheme: a calibration must
    // not depend on the table an earlier one wrote.
    let mut diagnosis = cfg.diagnosis_with(Scheme::Paper)?;
    if let Some(t) = thresholds {
        diagnosis.high.thresholds = t.high.thresholds;
    }
    Ok((p.name, cfg, diagnosis))
}

fn probe_run(
    c: &Campaign,
    index: u64,
    fail_times: &[f64],
    thresholds: Option<&DiagnoserConfig>,
) -> Result<RunPeaks> {
    let (name, cfg, diagnosis) = fault_free_run(c, index, thresholds)?;
    let p = RunName { name };
    let s = &cfg.scenario;
    let vdt = 1.0 / s.rates.vehicle;
    let mdt = 1.0 / s.rates.motor_control;
    let diag = Diagnoser::new_vehicle(cfg.model, cfg.motor_model, diagnosis, vdt, mdt).map_err(
        |error| Error::Diagnoser {
            run: p.name.clone(),
            error,
        },
    )?;
    let n_of = |t: f64, dt: f64| ((t / dt).round() as usize).max(1);
    let low_n = 4 * n_of(diagnosis.low.debounce.fail_time, mdt);
    let mut probe = Probe {
        diag,
        high: fail_times
            .iter()
            .map(|&t| std::array::from_fn(|_| SustainedPeak::new(n_of(t, vdt))))
            .collect(),
        low: SustainedPeak::new(low_n),
    };
    wheeldiag_sim::run::run(&cfg.scenario, &cfg.setup, &mut probe)?;
    Ok(RunPeaks {
        hours: s.duration / 3600.0,
        high: probe
            .high
            .iter()
            .map(|set| std::array::from_fn(|j| set.get(j).map_or(0.0, |p| p.peak)))
            .collect(),
        low: probe.low.peak,
    })
}

struct RunName {
    name: String,
}

/// Sliding minimum of the last `n` values (monotonic deque): the sustained value an event
/// needs.
#[derive(Clone, Debug)]
struct SlidingMin {
    n: usize,
    i: usize,
    window: VecDeque<(usize, f64)>,
}

impl SlidingMin {
    fn new(n: usize) -> Self {
        SlidingMin {
            n: n.max(1),
            i: 0,
            window: VecDeque::new(),
        }
    }

    /// Feeds one value; the minimum of the last `n` once that many have come.
    fn push(&mut self, x: f64) -> Option<f64> {
        while self.window.back().is_some_and(|b| b.1 >= x) {
            self.window.pop_back();
        }
        self.window.push_back((self.i, x));
        while self.window.front().is_some_and(|f| f.0 + self.n <= self.i) {
            self.window.pop_front();
        }
        self.i += 1;
        if self.i >= self.n {
            self.window.front().map(|f| f.1)
        } else {
            None
        }
    }
}

/// Number of threshold terms ([`ThresholdConstants::terms`]).
const TERMS: usize = 10;

/// Keep one sample in this many (20 ms at 1 kHz) for the fit.
const FIT_DECIMATION: usize = 20;

/// Collects the fit's data of one run: per residual, its threshold's drivers and its sustained
/// magnitude over the debounce time (while it is evaluable throughout).
struct Collect {
    diag: Diagnoser,
    window: [SlidingMin; COUNT],
    step: usize,
    samples: Vec<Samples<TERMS>>,
}

impl Observer for Collect {
    fn vehicle(&mut self, s: &VehicleSample, _: &VehicleTrace) -> ControlFlow<()> {
        self.diag.step_vehicle(s);
        self.step += 1;
        if let Some(h) = self.diag.high_level() {
            let o = h.output();
            for (j, w) in self.window.iter_mut().enumerate() {
                let ok = o.values.evaluable & (1 << j) != 0 && o.values.r[j].is_finite();
                // A not evaluable sample breaks the window (infinite `|r|` never is the min
                // of an evaluable stretch, but a NaN-free sentinel is needed): use −1.
                let sustained = w.push(if ok { o.values.r[j].abs() } else { -1.0 });
                if self.step % FIT_DECIMATION == 0 {
                    if let (Some(y), Some(set)) = (sustained, self.samples.get_mut(j)) {
                        if y >= 0.0 {
                            let t = ThresholdConstants::terms(&h.drivers(j));
                            set.x.push(t.map(|v| v as f32));
                            set.y.push(y as f32);
                        }
                    }
                }
            }
        }
        ControlFlow::Continue(())
    }

    fn motor(&mut self, m: MotorId, s: &MotorSample, _: &MotorTrace) -> ControlFlow<()> {
        self.diag.step_motor(m, s);
        ControlFlow::Continue(())
    }
}

fn collect_run(c: &Campaign, index: u64, fail_time: f64) -> Result<Vec<Samples<TERMS>>> {
    let (name, cfg, diagnosis) = fault_free_run(c, index, None)?;
    let s = &cfg.scenario;
    let vdt = 1.0 / s.rates.vehicle;
    let mdt = 1.0 / s.rates.motor_control;
    let diag = Diagnoser::new_vehicle(cfg.model, cfg.motor_model, diagnosis, vdt, mdt)
        .map_err(|error| Error::Diagnoser { run: name, error })?;
    let n = ((fail_time / vdt).round() as usize).max(1);
    let mut probe = Collect {
        diag,
        window: std::array::from_fn(|_| SlidingMin::new(n)),
        step: 0,
        samples: (0..COUNT).map(|_| Samples::default()).collect(),
    };
    wheeldiag_sim::run::run(&cfg.scenario, &cfg.setup, &mut probe)?;
    Ok(probe.samples)
}

/// The fitted shape of each high-level residual's threshold.
pub type Shapes = [Fit<TERMS>; COUNT];

/// Fits every high-level threshold's shape to the `q` quantile of the campaign's fault-free
/// sustained residuals (over `fail_time`), from `base`'s coefficients.
pub fn fit_shapes(c: &Campaign, base: &DiagnoserConfig, q: f64, fail_time: f64) -> Result<Shapes> {
    let runs: Vec<Vec<Samples<TERMS>>> = (0..c.spec.runs)
        .into_par_iter()
        .map(|i| collect_run(c, i, fail_time))
        .collect::<Result<_>>()?;
    let mut all: Vec<Samples<TERMS>> = (0..COUNT).map(|_| Samples::default()).collect();
    for run in runs {
        for (a, s) in all.iter_mut().zip(run) {
            a.extend(s);
        }
    }
    let fits: Vec<Fit<TERMS>> = all
        .par_iter()
        .zip(base.high.thresholds.par_iter())
        .map(|(s, t)| {
            fit_quantile(s, q, [true; TERMS], t.coefficients()).unwrap_or(Fit {
                c: t.coefficients(),
                above: 0.0,
                loss: 0.0,
                samples: 0,
            })
        })
        .collect();
    let mut out = [Fit {
        c: [0.0; TERMS],
        above: 0.0,
        loss: 0.0,
        samples: 0,
    }; COUNT];
    for (o, f) in out.iter_mut().zip(fits) {
        *o = f;
    }
    Ok(out)
}

/// The result of a calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// Fault-free hours simulated.
    pub hours: f64,
    /// Runs.
    pub runs: usize,
    /// Exceedances allowed per residual.
    pub allowed: usize,
    /// Chosen high-level debounce time, s.
    pub fail_time: f64,
    /// Threshold scale per residual r1..r12.
    pub scale: [f64; COUNT],
    /// Scale of the low level's r13/r14 threshold.
    pub low_scale: f64,
    /// The calibrated settings.
    pub config: DiagnoserConfig,
    /// The fitted shapes and their quantile, with `--fit`.
    pub shapes: Option<(f64, Shapes)>,
    /// With `--sequential`: the fault-free peaks of the sequential test's sums (s) at the
    /// chosen drifts, per high-level residual, and the low level's (phases, position).
    pub sequential_peaks: Option<([f64; COUNT], [f64; 2])>,
}

fn kth_largest(mut v: Vec<f64>, k: usize) -> f64 {
    v.sort_by(|a, b| b.total_cmp(a));
    v.get(k).or(v.last()).copied().unwrap_or(0.0)
}

/// Runs the campaign fault-free and chooses thresholds and debounce.
pub fn calibrate(c: &Campaign, o: &CalibrateOptions) -> Result<Calibration> {
    if o.fail_times.is_empty() || o.fail_times.iter().any(|t| !(t.is_finite() && *t > 0.0)) {
        return Err(Error::BadDebounce(o.fail_times.clone()));
    }
    if !(o.margin >= 1.0 && o.margin.is_finite()) {
        return Err(Error::BadMargin(o.margin));
    }
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(j) = o.jobs {
        pool = pool.num_threads(j.max(1));
    }
    let pool = pool.build().map_err(Error::ThreadPool)?;
    let mut base =
        SimulateConfig::from_text(&c.scenario(0), "calibrate")?.diagnosis_with(Scheme::Paper)?;
    let shapes = match o.fit {
        None => None,
        Some(q) => {
            if !(q > 0.0 && q < 1.0) {
                return Err(Error::BadQuantile(q));
            }
            let fail_time = base.high.debounce.fail_time;
            let fits = pool.install(|| fit_shapes(c, &base, q, fail_time))?;
            for (t, f) in base.high.thresholds.iter_mut().zip(&fits) {
                t.set_coefficients(f.c);
            }
            Some((q, fits))
        }
    };
    let shaped = shapes.is_some().then_some(&base);
    let peaks: Vec<RunPeaks> = pool.install(|| {
        (0..c.spec.runs)
            .into_par_iter()
            .map(|i| probe_run(c, i, &o.fail_times, shaped))
            .collect::<Result<_>>()
    })?;
    let hours: f64 = peaks.iter().map(|p| p.hours).sum();
    let allowed = ((o.false_alarms_per_hour * hours / GROUPS as f64).floor() as usize)
        .min(peaks.len().saturating_sub(1));
    let scales: Vec<[f64; COUNT]> = (0..o.fail_times.len())
        .map(|ci| {
            std::array::from_fn(|j| {
                let v = peaks
                    .iter()
                    .map(|p| {
                        p.high
                            .get(ci)
                            .and_then(|a| a.get(j))
                            .copied()
                            .unwrap_or(0.0)
                    })
                    .collect();
                // A residual that never left zero keeps its threshold (scale 1 / margin floor).
                (o.margin * kth_largest(v, allowed)).max(1e-3)
            })
        })
        .collect();
    let geo = |s: &[f64; COUNT]| (s.iter().map(|x| x.ln()).sum::<f64>() / COUNT as f64).exp();
    let mut order: Vec<usize> = (0..o.fail_times.len()).collect();
    order.sort_by(|&a, &b| o.fail_times[a].total_cmp(&o.fail_times[b]));
    let longest = order.last().and_then(|&i| scales.get(i)).map_or(1.0, geo);
    let chosen = order
        .iter()
        .copied()
        .find(|&i| scales.get(i).is_some_and(|s| geo(s) <= 1.1 * longest))
        .unwrap_or(0);
    let scale = scales.get(chosen).copied().unwrap_or([1.0; COUNT]);
    let low_scale =
        (o.margin * kth_largest(peaks.iter().map(|p| p.low).collect(), allowed)).max(1e-3);
    let mut config = base;
    config.high.debounce.fail_time = o.fail_times.get(chosen).copied().unwrap_or(0.08);
    scale_thresholds(&mut config, &scale, low_scale);
    let sequential_peaks = match o.sequential {
        None => None,
        Some(max_drift) => {
            if !(DRIFTS[0]..DESIGN_LEVEL).contains(&max_drift) {
                return Err(Error::BadDrift(max_drift));
            }
            let runs: Vec<SequentialPeaks> = pool.install(|| {
                (0..c.spec.runs)
                    .into_par_iter()
                    .map(|i| sequential_run(c, i, &config))
                    .collect::<Result<_>>()
            })?;
            let pick = |get: &dyn Fn(&SequentialPeaks, usize) -> f64| {
                let per_drift: Vec<Vec<f64>> = (0..DRIFTS.len())
                    .map(|i| runs.iter().map(|r| get(r, i)).collect())
                    .collect();
                choose_sequential(&per_drift, allowed, o.margin, max_drift)
            };
            let high: [(f64, f64, f64); COUNT] = std::array::from_fn(|j| pick(&|r, i| r.0[i][j]));
            let low: [(f64, f64, f64); 2] = std::array::from_fn(|j| pick(&|r, i| r.1[i][j]));
            config.high.sequential = SequentialSettings {
                drift: high.map(|x| x.0),
                h: high.map(|x| x.1),
            };
            config.low.sequential = SequentialSettings {
                drift: [low[0].0, low[0].0, low[1].0],
                h: [low[0].1, low[0].1, low[1].1],
            };
            Some((high.map(|x| x.2), low.map(|x| x.2)))
        }
    };
    Ok(Calibration {
        hours,
        runs: peaks.len(),
        allowed,
        fail_time: config.high.debounce.fail_time,
        scale,
        low_scale,
        config,
        shapes,
        sequential_peaks,
    })
}

/// Scales every high-level threshold `j` by `scale[j]` and the low level's by `low_scale`:
/// each constant of a threshold is multiplied, so the threshold is multiplied exactly (it is
/// linear in them).
pub fn scale_thresholds(config: &mut DiagnoserConfig, scale: &[f64; COUNT], low_scale: f64) {
    for (t, k) in config.high.thresholds.iter_mut().zip(scale) {
        t.set_coefficients(t.coefficients().map(|c| c * k));
        t.fixed *= k;
    }
    let l = &mut config.low;
    for x in [
        &mut l.c0,
        &mut l.c_r,
        &mut l.c_r_learned,
        &mut l.c_phi,
        &mut l.c_phi_learned,
        &mut l.c_dt,
        &mut l.c_dt_learned,
        &mut l.v0,
        &mut l.fixed,
    ] {
        *x *= low_scale;
    }
}

impl Calibration {
    /// The `[diagnosis]` table for a scenario or campaign file, with how it was made.
    pub fn to_toml(&self, campaign: &str, o: &CalibrateOptions) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# wheeldiag calibrate {campaign}{}{}: {} fault-free runs, {:.3} h; target {} false alarms/h, margin {}\n\
             # (each residual may exceed in {} of the runs; debounce chosen among {:?} s)",
            o.fit.map(|q| format!(" --fit {q}")).unwrap_or_default(),
            o.sequential
                .map(|d| format!(" --sequential {d}"))
                .unwrap_or_default(),
            self.runs,
            self.hours,
            o.false_alarms_per_hour,
            o.margin,
            self.allowed,
            o.fail_times
        );
        let _ = writeln!(s, "[diagnosis]");
        let _ = writeln!(s, "\"debounce.fail_time\" = {:?}", self.fail_time);
        for (j, (t, k)) in self
            .config
            .high
            .thresholds
            .iter()
            .zip(self.scale)
            .enumerate()
        {
            let n = j + 1;
            match &self.shapes {
                Some((q, f)) => {
                    if let Some(f) = f.get(j) {
                        let _ = writeln!(
                            s,
                            "# r{n}: shape fitted to the {q} quantile of {} fault-free samples (sustained |r| over the debounce; {:.4} of them above it, mean pinball loss {:.4}), then scaled by {k:.3}",
                            f.samples, f.above, f.loss
                        );
                    }
                }
                None => {
                    let _ = writeln!(s, "# r{n}: scale {k:.3} of the default");
                }
            }
            let terms = ThresholdConstants::TERMS.iter().zip(t.coefficients());
            for (f, v) in terms.chain([(&"fixed", t.fixed)]) {
                let _ = writeln!(s, "\"threshold.r{n}.{f}\" = {v:?}");
            }
        }
        let l = &self.config.low;
        let _ = writeln!(
            s,
            "# low level r13/r14: scale {:.3} of the default",
            self.low_scale
        );
        for (f, v) in [
            ("threshold.c0", l.c0),
            ("threshold.c_r", l.c_r),
            ("threshold.c_r_learned", l.c_r_learned),
            ("threshold.c_phi", l.c_phi),
            ("threshold.c_phi_learned", l.c_phi_learned),
            ("threshold.c_dt", l.c_dt),
            ("inverter.c_dt_learned", l.c_dt_learned),
            ("threshold.v0", l.v0),
            ("threshold.fixed", l.fixed),
        ] {
            let _ = writeln!(s, "\"lowlevel.{f}\" = {v:?}");
        }
        if let Some((high, low)) = &self.sequential_peaks {
            let q = &self.config.high.sequential;
            let _ = writeln!(
                s,
                "# sequential test (CUSUM on |r| / th): per residual the drift of {DRIFTS:?} that flags |r| / th = {DESIGN_LEVEL} soonest, h = margin x the fault-free runs' peak sum at it ({}-th largest), at least {MIN_SEQUENTIAL_H} s",
                self.allowed + 1
            );
            for (j, ((h, d), p)) in q.h.iter().zip(&q.drift).zip(high).enumerate() {
                let n = j + 1;
                let _ = writeln!(s, "\"sequential.r{n}.drift\" = {d:?}");
                let _ = writeln!(s, "\"sequential.r{n}.h\" = {h:?} # peak {p:.4} s");
            }
            let l = &self.config.low.sequential;
            for (name, lane, p) in [("phase", 0, low[0]), ("position", 2, low[1])] {
                let (d, h) = (l.drift[lane], l.h[lane]);
                let _ = writeln!(s, "\"lowlevel.sequential.{name}_drift\" = {d:?}");
                let _ = writeln!(
                    s,
                    "\"lowlevel.sequential.{name}_h\" = {h:?} # peak {p:.4} s"
                );
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: the speed and lateral terms (cv, cl) were left unscaled, so a calibrated
    /// threshold was not the scaled one at low speed or in a turn.
    #[test]
    fn scaling_scales_every_threshold_exactly() {
        use wheeldiag_core::threshold::{Drivers, Excitation};
        let base = DiagnoserConfig::default();
        let mut scaled = base;
        let scale: [f64; COUNT] = core::array::from_fn(|j| 0.5 + 0.25 * j as f64);
        scale_thresholds(&mut scaled, &scale, 1.7);
        let e = Excitation {
            level: 3.0,
            dynamic: 2.0,
        };
        let lat = Excitation {
            level: 1.0,
            dynamic: 4.0,
        };
        let yaw = Excitation {
            level: 0.3,
            dynamic: 0.1,
        };
        let lon = Excitation {
            level: 0.7,
            dynamic: 0.2,
        };
        let d = Drivers {
            own: e,
            lateral: lat,
            yaw,
            longitudinal: lon,
            inv_speed: 0.2,
        };
        for (j, (a, b)) in base
            .high
            .thresholds
            .iter()
            .zip(&scaled.high.thresholds)
            .enumerate()
        {
            let (ta, tb) = (a.threshold_with(&d), b.threshold_with(&d));
            assert!((tb / ta - scale[j]).abs() < 1e-12, "r{}", j + 1);
            assert!((b.fixed / a.fixed - scale[j]).abs() < 1e-12);
        }
        assert!((scaled.low.c0 / base.low.c0 - 1.7).abs() < 1e-12);
    }

    #[test]
    fn sustained_peak_is_the_best_window_minimum() {
        let mut p = SustainedPeak::new(3);
        for x in [0.5, 2.0, 3.0, 2.5, 0.1, 4.0, 4.0] {
            p.push(x);
        }
        // Windows of 3: min(0.5,2,3)=0.5, min(2,3,2.5)=2, min(3,2.5,0.1)=0.1, 0.1, 0.1.
        assert_eq!(p.peak, 2.0);
        let mut one = SustainedPeak::new(1);
        for x in [0.2, 0.9, 0.4] {
            one.push(x);
        }
        assert_eq!(one.peak, 0.9);
    }

    #[test]
    fn the_drift_that_flags_the_design_level_soonest_is_chosen() {
        // Peaks of one run per drift 0.3..0.7: large at low drifts, zero from 0.5 on.
        let peaks: Vec<Vec<f64>> = [2.0, 0.5, 0.0, 0.0, 0.0].iter().map(|p| vec![*p]).collect();
        // Times to flag 0.85: 0.3: 2.4/0.55 = 4.4 s; 0.4: 0.6/0.45 = 1.3 s; 0.5: 0.1/0.35 =
        // 0.29 s; 0.6: 0.1/0.25; 0.7: 0.1/0.15: the drift 0.5 at the floor h.
        let (d, h, p) = choose_sequential(&peaks, 0, 1.2, 0.7);
        assert_eq!((d, h, p), (0.5, MIN_SEQUENTIAL_H, 0.0));
        // Capped at 0.4, the best there is 0.4 with h = 1.2 * 0.5.
        let (d, h, _) = choose_sequential(&peaks, 0, 1.2, 0.4);
        assert_eq!(d, 0.4);
        assert!((h - 0.6).abs() < 1e-12);
    }

    #[test]
    fn kth_largest_counts_from_the_top() {
        assert_eq!(kth_largest(vec![1.0, 5.0, 3.0], 0), 5.0);
        assert_eq!(kth_largest(vec![1.0, 5.0, 3.0], 1), 3.0);
        assert_eq!(kth_largest(vec![1.0], 4), 1.0);
    }
}
