//! Online estimate of the three voltage errors of the low level's model that an unknown or
//! warm drive brings: the inverter's dead-time voltage `Δv_dt` (V per phase,
//! [`crate::motor::inverter`]), the magnet's flux-linkage error `Δφ` (V·s) and the winding's
//! resistance error `ΔR` (Ω).
//!
//! Why: the logged `v_d`, `v_q` are the controller's command. An inverter's dead time takes
//! `Δv_dt = t_d f_sw v_dc` from every phase against its current (5.8 V on the AC6 drive at
//! 2 µs, 10 kHz, 288 V); a magnet 25 K warmer than its data sheet has 3 % less flux, `0.03 φ_m
//! ω_e` of back-EMF (1.3 V on the AC6 at 600 rad/s); a winding 25 K warm has 10 % more
//! resistance (0.7 V at 10 A on the lab motor). Through the free-running model's admittance
//! `1/(ω_e L)` an error of either size is tens of amperes of r13, r14. A recording that does
//! not say what its inverter does must not inherit ours, and none of the errors must raise the flags;
//! learnt, they no longer need the wide thresholds that cover them unlearnt.
//!
//! How: the model applies `u = v + Δv̂ s − ω_e Δφ̂ q̂ − ΔR̂ y`, with `s` the dead-time vector of 1 V
//! per phase in the rotor frame (`|s| = 4/3` outside the band, Murai et al. 1987) and `q̂` the
//! q axis. The voltage balance of eq. (30) on the measured currents over one step
//! ([`super::position::PositionResidual::balance`], both rows) leaves
//!
//! ```text
//! e = u − (R ȳ + L Δy/h + ω_e J L ȳ + ω_e φ_m q̂) = A (θ − θ̂) + n,   A = [−s, ω_e q̂, y],  θ = [Δv_dt, Δφ, ΔR]
//! ```
//!
//! so `z = e + A θ̂ = A θ + n` measures the true `θ` whatever the model applied. The estimate is
//! the regularised least-squares fit of `z` (a Bayesian linear regression with the prior
//! `θ₀ = [declared, 0, 0]` of standard deviations `σ₀ = [U_dt, c_φ φ_m, c_R R]`):
//!
//! ```text
//! P = (diag(1/σ₀²) + Σ λᵏ Āᵀ Ā / σ_b²)⁻¹,   θ̂ = P (diag(1/σ₀²) θ₀ + Σ λᵏ Āᵀ z̄ / σ_b²)
//! ```
//!
//! over block means `Ā`, `z̄` of [`BLOCK`] samples (exact for the linear model; the block mean
//! of the differentiated current noise telescopes to its end points), with the block noise
//! `σ_b²` the larger of `var(ē_k − ē_{k−1}) / 2` (white noise; differences remove a slowly
//! varying misfit) and the innovation beyond the estimate's own spread, `(|ē|² − tr(Ā P Āᵀ))/2`
//! (a misfit of the model: a block the model cannot explain must not pull the estimates; a
//! misfit at 15 A of a cruise once set the resistance 29 % low, which showed at 300 A), rising
//! at once and decaying over 50 ms from `(0.01 v_dc)²` (the first blocks of a run, a speed
//! controller's start-up among them, once set a 3 % weak magnet at +4 % for good; a start from
//! the dead-time prior's variance, 0 for a declared ideal inverter, set the lab motor's
//! resistance 31 % high in its first millisecond of current);
//! and forgetting `λ` of time constant
//! `lowlevel.inverter.memory` (slow changes, a warming magnet, are followed). The estimates are
//! clamped to `0 ≤ Δv̂ ≤ Δv_max`, `|Δφ̂| ≤ c_φ φ_m`, `|ΔR̂| ≤ 2 c_R R`.
//!
//! Why a joint fit and not a gradient per parameter: while motoring with the current near the
//! q axis `s ≈ −(4/3) q̂`, so the two columns of `A` are alike. A gradient step per parameter then
//! split the error between them (a 3 % weak magnet was learnt as 1.6 V less dead time and a
//! stronger magnet), which a torque reversal showed as 40 A of r13, r14. The fit uses the d
//! row too (the dead-time vector has a d part whenever `i_d ≠ 0`), and where the data cannot
//! tell them apart, the posterior `P` says so: the thresholds use its marginal standard
//! deviations ([`VoltageErrorLearner::uncertainty`]), so they stay wide until the data decide.
//! The resistance error lies along the current like the dead time; the two part by the
//! current's magnitude (a constant voltage against a proportional one). Without it, a lab
//! motor's 10 % warm winding at its start-up current was learnt as twice the dead time, which
//! showed at the lower current after the start. The flux enters the fit at every speed: a
//! first form left it out below 5 % of `v_dc` of back-EMF, and the fit then took a 3 % weak
//! magnet's 0.27 V at 126 rad/s for 0.2 V less dead time, which a torque reversal doubled.
//!
//! The fit takes only samples whose three phase currents are outside the dead-time band (the
//! error is then the six-step vector of full magnitude) and whose current exceeds
//! `lowlevel.inverter.min_current` (10 % of `i_max`): inside the band the vector is steep
//! (`Δv_dt / i_b`, 1.2 Ω on the AC6 inverter) and a current sensor's calibration offset moves
//! it, and at a few band widths the phases are in the band much of the period. With samples
//! down to twice the band, a cruise at 10-25 A once set the dead time 9 % low and a 3 % weak
//! magnet at +4 %, which a torque reversal showed as a position fault; at 20-40 A of a lane
//! change's start, a 3 % weak magnet was still learnt as dead time, and the reversal to braking
//! raised r13, r14 to 50 A against 39.
//!
//! What it does not learn: a phase-sensor offset is a vector turning at `ω_e` in the rotor
//! frame and averages out over the electrical periods of the memory; a gain fault's constant
//! d-q part is a scaled current, which `Z` turns by about 90° at speed, mostly away from `s`
//! and `q̂`; a position offset moves the back-EMF onto the d axis, across `q̂`, and reaches `s`
//! by the d share of the current. The learning is held while any low-level flag is raised or an
//! event is in progress ([`VoltageErrorLearner::hold`]), so a fault seen is not absorbed, and
//! the clamps and the prior limit what a fault below the thresholds can move.

use crate::math::park::Dq;

/// Samples per block of the least-squares fit (1 ms at 20 kHz).
pub const BLOCK: u32 = 20;

/// Number of estimated parameters: dead time, flux, resistance.
const N: usize = 3;

/// Settings of the learner, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoltageErrorSettings {
    /// Declared dead-time voltage (the prior mean), V.
    pub declared: f64,
    /// Upper bound of the dead-time estimate, V (the lower bound is 0).
    pub max: f64,
    /// Prior standard deviation of the dead-time voltage, V.
    pub dead_time_sigma: f64,
    /// Relative uncertainty left of a learnt dead-time voltage, -.
    pub dead_time_floor: f64,
    /// Prior standard deviation of the flux error (`c_phi φ_m`), V·s; also the bound of `|Δφ̂|`.
    pub flux_sigma: f64,
    /// Flux uncertainty left once learnt (`c_phi_learned φ_m`), V·s.
    pub flux_floor: f64,
    /// Prior standard deviation of the resistance error (`c_r R`), Ω; twice it bounds `|ΔR̂|`.
    pub resistance_sigma: f64,
    /// Resistance uncertainty left once learnt (`c_r_learned R`), Ω.
    pub resistance_floor: f64,
    /// Memory of the fit, s (0: no learning; the declared values are used as they are).
    pub memory: f64,
    /// Hold after the last flag, s.
    pub hold_time: f64,
    /// Smallest current magnitude of a sample the fit takes, A.
    pub min_current: f64,
    /// Noise variance a block's balance starts with, V² (the data show a smaller one within
    /// 50 ms).
    pub noise0: f64,
}

/// What the thresholds must cover of each voltage error: the floor of a learnt value plus the
/// posterior standard deviation (the prior's before any data).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoltageUncertainty {
    /// Dead-time voltage, V.
    pub dead_time: f64,
    /// Flux linkage, V·s (times `|ω_e|` in volts).
    pub flux: f64,
    /// Resistance, Ω (times the current in volts).
    pub resistance: f64,
}

/// Index of the packed upper triangle of a symmetric 3x3 matrix.
const fn sym(i: usize, j: usize) -> usize {
    match (i, j) {
        (0, 0) => 0,
        (0, 1) | (1, 0) => 1,
        (0, 2) | (2, 0) => 2,
        (1, 1) => 3,
        (1, 2) | (2, 1) => 4,
        _ => 5,
    }
}

/// The learner of one motor's dead-time voltage, flux error and resistance error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoltageErrorLearner {
    theta: [f64; N],
    theta0: [f64; N],
    /// Prior information `1/σ₀²`.
    prior: [f64; N],
    /// Bounds: `0..max[0]`, `±max[1]`, `±max[2]`.
    max: [f64; N],
    /// `dead_time_floor` (relative), `flux_floor` (V·s), `resistance_floor` (Ω).
    floor: [f64; N],
    /// Data information `Σ λ Āᵀ Ā / σ_b²` (packed symmetric).
    info: [f64; 6],
    /// `Σ λ Āᵀ z̄ / σ_b²`.
    rhs: [f64; N],
    /// Posterior covariance (packed symmetric).
    p: [f64; 6],
    /// Block sums of the columns of `A` (each a d, q pair) and of `z`.
    sum_a: [[f64; 2]; N],
    sum_z: [f64; 2],
    n: u32,
    /// Mean `e` of the last block (for the noise estimate).
    last_e: Option<Dq>,
    /// `σ_b²` estimate, V²; it starts at `noise0`, so that the first blocks (a start-up
    /// transient, a few noisy samples) cannot outweigh the later ones.
    noise: f64,
    noise_k: f64,
    lambda: f64,
    learning: bool,
    /// `min_current²`, A².
    i_min_sq: f64,
    /// Regressor columns at the start of the step in progress (if informative).
    start: Option<[[f64; 2]; N]>,
    hold_steps: u32,
    held: u32,
}

impl VoltageErrorLearner {
    /// A learner with settings `s` at step `h` (s).
    pub fn new(s: &VoltageErrorSettings, h: f64) -> Self {
        let learning = s.memory > 0.0;
        let hold = libm::ceil(s.hold_time / h);
        let var = [
            s.dead_time_sigma.max(1e-9),
            s.flux_sigma.max(1e-12),
            s.resistance_sigma.max(1e-12),
        ]
        .map(|x| x * x);
        VoltageErrorLearner {
            theta: [s.declared, 0.0, 0.0],
            theta0: [s.declared, 0.0, 0.0],
            prior: var.map(|v| 1.0 / v),
            max: [
                s.max.max(s.declared),
                s.flux_sigma,
                2.0 * s.resistance_sigma,
            ],
            floor: [s.dead_time_floor, s.flux_floor, s.resistance_floor],
            info: [0.0; 6],
            rhs: [0.0; N],
            p: [var[0], 0.0, 0.0, var[1], 0.0, var[2]],
            sum_a: [[0.0; 2]; N],
            sum_z: [0.0; 2],
            n: 0,
            last_e: None,
            noise: s.noise0.max(1e-12),
            noise_k: 1.0 - libm::exp(-f64::from(BLOCK) * h / 0.05),
            lambda: if learning {
                libm::exp(-f64::from(BLOCK) * h / s.memory)
            } else {
                1.0
            },
            learning,
            i_min_sq: s.min_current * s.min_current,
            start: None,
            hold_steps: if hold.is_finite() {
                hold.clamp(0.0, 1e9) as u32
            } else {
                0
            },
            held: 0,
        }
    }

    /// Whether the estimates move at all (`memory > 0`).
    pub fn learning(&self) -> bool {
        self.learning
    }

    /// The dead-time voltage `Δv̂`, V.
    #[inline]
    pub fn dead_time(&self) -> f64 {
        self.theta[0]
    }

    /// The flux error `Δφ̂` (drive minus nominal), V·s.
    #[inline]
    pub fn flux(&self) -> f64 {
        self.theta[1]
    }

    /// The resistance error `ΔR̂` (drive minus nominal), Ω.
    #[inline]
    pub fn resistance(&self) -> f64 {
        self.theta[2]
    }

    /// Posterior over prior standard deviation of each estimate (dead time, flux,
    /// resistance): 1 with nothing learnt, towards 0 as data come.
    pub fn unlearnt(&self) -> [f64; N] {
        [
            libm::sqrt(self.p[0] * self.prior[0]),
            libm::sqrt(self.p[3] * self.prior[1]),
            libm::sqrt(self.p[5] * self.prior[2]),
        ]
    }

    /// What the thresholds must cover of each error.
    #[inline]
    pub fn uncertainty(&self) -> VoltageUncertainty {
        VoltageUncertainty {
            dead_time: self.floor[0] * self.theta[0] + libm::sqrt(self.p[0]),
            flux: self.floor[1] + libm::sqrt(self.p[3]),
            resistance: self.floor[2] + libm::sqrt(self.p[5]),
        }
    }

    /// Holds the learning from now for the hold time when `hold` (a flag or an event of this
    /// motor); the block in progress is dropped.
    #[inline]
    pub fn hold(&mut self, hold: bool) {
        if hold {
            self.held = self.hold_steps.max(1);
        }
    }

    /// One step with the voltage balance `e` of the step just completed (V, rotor frame,
    /// [`super::position::PositionResidual::balance`]), and for the step that begins now the
    /// regressors `(s, y)`: the dead-time vector of 1 V per phase and the current it belongs to
    /// (A), from a sample whose noise is not in the balance
    /// ([`super::residual::ResidualStep::regressors`]), and the electrical speed `omega_e`
    /// (rad/s); `None` where a value is missing (nothing is learnt from a balance whose start
    /// had none).
    #[inline]
    pub fn update(&mut self, e: Option<Dq>, regressors: Option<(Dq, Dq)>, omega_e: f64) {
        if !self.learning {
            return;
        }
        let start = self.start.take();
        if let Some((s, y)) = regressors {
            if y.d * y.d + y.q * y.q >= self.i_min_sq {
                self.start = Some([[-s.d, -s.q], [0.0, omega_e], [y.d, y.q]]);
            }
        }
        if self.held > 0 {
            self.held -= 1;
            self.sum_a = [[0.0; 2]; N];
            self.sum_z = [0.0; 2];
            self.n = 0;
            return;
        }
        let (Some(e), Some(a)) = (e, start) else {
            return;
        };
        let mut z = [e.d, e.q];
        for (col, t) in a.iter().zip(self.theta) {
            z[0] += col[0] * t;
            z[1] += col[1] * t;
        }
        for (sum, col) in self.sum_a.iter_mut().zip(a) {
            sum[0] += col[0];
            sum[1] += col[1];
        }
        self.sum_z[0] += z[0];
        self.sum_z[1] += z[1];
        self.n += 1;
        if self.n >= BLOCK {
            self.solve();
        }
    }

    /// Ends a block: its means enter the fit, and `θ̂`, `P` are solved anew.
    #[cold]
    fn solve(&mut self) {
        let k = 1.0 / f64::from(self.n);
        let a = self.sum_a.map(|c| [c[0] * k, c[1] * k]);
        let z = [self.sum_z[0] * k, self.sum_z[1] * k];
        self.sum_a = [[0.0; 2]; N];
        self.sum_z = [0.0; 2];
        self.n = 0;
        // The block's mean balance under the estimate it was taken with: `ē = z̄ − Ā θ̂`.
        let mut e = z;
        for (col, t) in a.iter().zip(self.theta) {
            e[0] -= col[0] * t;
            e[1] -= col[1] * t;
        }
        let e = Dq { d: e[0], q: e[1] };
        // The block's noise: from the difference to the last block's balance (white noise,
        // robust to a slowly varying misfit), and from the innovation beyond what the
        // estimate's own uncertainty explains (`ē ē ᵀ − Ā P Āᵀ`: a misfit of the model, which
        // the data must not be trusted beyond). It rises at once and decays over 50 ms.
        let mut target = 0.0;
        if let Some(last) = self.last_e {
            let (dd, dq) = (e.d - last.d, e.q - last.q);
            target = 0.25 * (dd * dd + dq * dq);
        }
        self.last_e = Some(e);
        let mut spread = 0.0;
        for (i, ci) in a.iter().enumerate() {
            for (j, cj) in a.iter().enumerate() {
                spread += (ci[0] * cj[0] + ci[1] * cj[1]) * self.p[sym(i, j)];
            }
        }
        let innovation = 0.5 * (e.d * e.d + e.q * e.q - spread);
        if innovation > target {
            target = innovation;
        }
        if target > self.noise {
            self.noise = target;
        } else {
            self.noise += self.noise_k * (target - self.noise);
        }
        if !(self.noise > 0.0 && self.noise.is_finite() && z[0].is_finite() && z[1].is_finite()) {
            return;
        }
        let w = 1.0 / self.noise;
        let l = self.lambda;
        for i in 0..N {
            for j in i..N {
                let x = a[i][0] * a[j][0] + a[i][1] * a[j][1];
                let m = &mut self.info[sym(i, j)];
                *m = l * *m + w * x;
            }
            self.rhs[i] = l * self.rhs[i] + w * (a[i][0] * z[0] + a[i][1] * z[1]);
        }
        let mut m = self.info;
        for (i, pr) in self.prior.iter().enumerate() {
            m[sym(i, i)] += pr;
        }
        let Some(p) = inverse(&m) else {
            return;
        };
        self.p = p;
        let mut b = self.rhs;
        for (i, bi) in b.iter_mut().enumerate() {
            *bi += self.prior[i] * self.theta0[i];
        }
        let mut t = [0.0; N];
        for (i, ti) in t.iter_mut().enumerate() {
            *ti = (0..N).map(|j| p[sym(i, j)] * b[j]).sum();
        }
        self.theta = [
            t[0].clamp(0.0, self.max[0]),
            t[1].clamp(-self.max[1], self.max[1]),
            t[2].clamp(-self.max[2], self.max[2]),
        ];
    }
}

/// The inverse of a symmetric positive definite 3x3 matrix (packed upper triangle), by its
/// adjugate; `None` if it is singular or not finite.
fn inverse(m: &[f64; 6]) -> Option<[f64; 6]> {
    let [a, b, c, d, e, f] = *m;
    // | a b c |
    // | b d e |
    // | c e f |
    let c00 = d * f - e * e;
    let c01 = c * e - b * f;
    let c02 = b * e - c * d;
    let det = a * c00 + b * c01 + c * c02;
    if !(det > 0.0 && det.is_finite()) {
        return None;
    }
    let inv = 1.0 / det;
    Some([
        c00 * inv,
        c01 * inv,
        c02 * inv,
        (a * f - c * c) * inv,
        (b * c - a * e) * inv,
        (a * d - b * b) * inv,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(declared: f64, sigma: f64) -> VoltageErrorSettings {
        VoltageErrorSettings {
            declared,
            max: 8.64,
            dead_time_sigma: sigma,
            dead_time_floor: 0.1,
            flux_sigma: 0.04 * 71e-3,
            flux_floor: 0.015 * 71e-3,
            resistance_sigma: 0.2 * 8.3e-3,
            resistance_floor: 0.05 * 8.3e-3,
            memory: 10.0,
            hold_time: 0.01,
            min_current: 20.0,
            noise0: 8.3,
        }
    }

    /// Deterministic noise in ±1.
    fn noise(k: u64) -> f64 {
        let x = k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
        (x as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// Feeds `steps` samples of the balance of eq. (30) against a drive with errors
    /// `[dv, dphi, dr]`, with differentiated noise of amplitude `amp` V; `point(k)` gives
    /// `(y, s, ω)`.
    fn feed(
        l: &mut VoltageErrorLearner,
        steps: u64,
        truth: [f64; 3],
        amp: f64,
        point: impl Fn(u64) -> (Dq, Dq, f64),
    ) {
        let [dv, dphi, dr] = truth;
        let mut prev: Option<(Dq, Dq, f64)> = None;
        for k in 0..steps {
            let (y, s, w) = point(k);
            let e = prev.map(|(y0, s0, w0)| {
                let n = amp * (noise(2 * k) - noise(2 * k - 2));
                let m = amp * (noise(2 * k + 1) - noise(2 * k - 1));
                let (ev, er) = (dv - l.dead_time(), dr - l.resistance());
                Dq {
                    d: -ev * s0.d + er * y0.d + n,
                    q: -ev * s0.q + w0 * (dphi - l.flux()) + er * y0.q + m,
                }
            });
            l.update(e, Some((s, y)), w);
            prev = Some((y, s, w));
        }
    }

    /// Motoring 14° off the q axis, the current stepping between 100 A and 300 A every 50 ms.
    fn motoring(k: u64) -> (Dq, Dq, f64) {
        let m = if (k / 1000) % 2 == 0 { 1.0 } else { 3.0 };
        (
            Dq {
                d: -25.0 * m,
                q: 100.0 * m,
            },
            Dq { d: 0.32, q: -1.29 },
            600.0,
        )
    }

    #[test]
    fn an_undeclared_dead_time_a_weak_magnet_and_a_warm_winding_are_learnt_jointly() {
        // 5.76 V of dead time, a magnet 3 % weak and a winding 10 % warm, while motoring only
        // (the current 14° off the q axis): the d row separates the flux, the current's
        // steps the resistance from the dead time.
        let mut l = VoltageErrorLearner::new(&settings(0.0, 8.64), 50e-6);
        let dphi = -0.03 * 71e-3;
        feed(&mut l, 20_000, [5.76, dphi, 0.1 * 8.3e-3], 1.5, motoring);
        assert!((l.dead_time() - 5.76).abs() < 0.1, "{}", l.dead_time());
        assert!((l.flux() - dphi).abs() < 0.1 * dphi.abs(), "{}", l.flux());
        assert!(
            (l.resistance() - 0.1 * 8.3e-3).abs() < 0.2 * 0.1 * 8.3e-3,
            "{}",
            l.resistance()
        );
        let [a, b, _] = l.unlearnt();
        assert!(a < 0.05 && b < 0.2, "{a} {b}");
        assert!(l.uncertainty().dead_time < 0.1 * 5.76 + 0.05 * 8.64);
    }

    #[test]
    fn a_declared_value_that_is_right_stays_and_its_uncertainty_falls() {
        let mut l = VoltageErrorLearner::new(&settings(5.76, 0.25 * 5.76), 50e-6);
        let before = l.uncertainty().dead_time;
        assert!((before - (0.1 * 5.76 + 0.25 * 5.76)).abs() < 1e-12);
        feed(&mut l, 10_000, [5.76, 0.0, 0.0], 1.5, motoring);
        assert!((l.dead_time() - 5.76).abs() < 0.05, "{}", l.dead_time());
        assert!(l.flux().abs() < 0.05 * 0.04 * 71e-3, "{}", l.flux());
        assert!(l.uncertainty().dead_time < 0.5 * before);
    }

    #[test]
    fn the_estimates_stay_within_their_bounds_and_hold() {
        let mut l = VoltageErrorLearner::new(&settings(2.0, 8.64), 50e-6);
        feed(&mut l, 20_000, [100.0, 1.0, 0.0], 0.1, motoring);
        assert_eq!((l.dead_time(), l.flux()), (8.64, 0.04 * 71e-3));
        let before = (l.dead_time(), l.flux(), l.unlearnt());
        l.hold(true);
        feed(&mut l, 150, [-100.0, -1.0, 0.0], 0.1, motoring);
        assert_eq!((l.dead_time(), l.flux(), l.unlearnt()), before);
    }

    #[test]
    fn without_learning_nothing_moves() {
        let s = VoltageErrorSettings {
            memory: 0.0,
            ..settings(5.76, 0.25 * 5.76)
        };
        let mut l = VoltageErrorLearner::new(&s, 50e-6);
        feed(&mut l, 1_000, [0.0; 3], 0.1, motoring);
        assert!(!l.learning());
        assert_eq!(
            (l.dead_time(), l.flux(), l.unlearnt()),
            (5.76, 0.0, [1.0; 3])
        );
    }
}
