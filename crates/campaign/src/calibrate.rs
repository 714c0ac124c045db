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
use wheeldiag_core::threshold::ThresholdConstants;
use wheeldiag_core::{MotorId, MotorSample, VehicleSample};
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
}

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
    let mut diagnosis = cfg.diagnosis;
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
    let mut base = SimulateConfig::from_text(&c.scenario(0), "calibrate")?.diagnosis;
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
    Ok(Calibration {
        hours,
        runs: peaks.len(),
        allowed,
        fail_time: config.high.debounce.fail_time,
        scale,
        low_scale,
        config,
        shapes,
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
            "# wheeldiag calibrate {campaign}: {} fault-free runs, {:.3} h; target {} false alarms/h, margin {}\n\
             # (each residual may exceed in {} of the runs; debounce chosen among {:?} s)",
            self.runs, self.hours, o.false_alarms_per_hour, o.margin, self.allowed, o.fail_times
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
    fn kth_largest_counts_from_the_top() {
        assert_eq!(kth_largest(vec![1.0, 5.0, 3.0], 0), 5.0);
        assert_eq!(kth_largest(vec![1.0, 5.0, 3.0], 1), 3.0);
        assert_eq!(kth_largest(vec![1.0], 4), 1.0);
    }
}
