//! The low-level diagnosis of the seed paper (section 3) for one motor: parity residuals r13,
//! r14 ([`residual`], eqs. 33-41), their adaptive threshold ([`threshold`]), the position
//! residual `r_θ` ([`position`], the d row of eq. 40 with its own threshold), the flags of
//! eqs. (45)-(46), isolation by Table 3 and debounced events, one [`LowLevelDiagnoser::step`]
//! per motor-control sample, no allocation.
//!
//! Table 3: r13 watches `i_a` and `θ`, r14 watches `i_b` and `θ`; a single fault is isolated
//! from the flag pattern `(L1, L2)`: `(1, 0)` phase-a sensor, `(0, 1)` phase-b sensor, `(1, 1)`
//! position sensor. The flag compares the residual's envelope (peak of `|r|` with the decay
//! `lowlevel.envelope.tc`) with the threshold, because an angle or gain fault gives a residual
//! at the electrical frequency whose zero crossings must not heal the debouncer.
//!
//! Why a third flag: r13, r14 see a 0.1 rad position offset (a constant d-q bias, a rotating
//! vector in the phases) with the same gain as the model errors they must tolerate (the hot
//! magnet's 3 % flux error is as large at speed as `φ_m ω_e · 0.1`; on the lab motor the hot
//! winding's `ΔR i` is larger), so `(1, 1)` is not reached. The d component of the same
//! parity vector (eq. 40 before eq. 41's transform) is blind to the flux error and sees the
//! resistance and dead-time errors only by the d share of the current, so the offset stands out
//! there (see [`position`]). The decision, Table 3 extended by `f(L_θ)` ([`LT`]):
//!
//! | flags | phase envelopes | isolated |
//! | --- | --- | --- |
//! | `L_θ` (any `L1`, `L2`) | balanced | position (Table 3's θ column: both residuals moved alike) |
//! | `L1` only / `L2` only (any unbalanced `L_θ`) | - | phase-a / phase-b current sensor |
//! | `L1` and `L2` | - | position (Table 3) |
//! | `L_θ` only | unbalanced | the sensor of the phase with the larger envelope |
//!
//! "Balanced": the smaller envelope is at least `lowlevel.position.balance` (0.5) of the
//! larger; a constant d-q bias moves both phases by the same amplitude, a single sensor's
//! offset or gain fault one phase only. A position event names r13 and r14 (its column of
//! Table 3). A confirmed fault keeps the decision while the flags stay inside its
//! [`HOLD_PATTERNS`] (a position fault whose r14 envelope dips is not re-isolated as a
//! phase-a fault).
//!
//! With `lowlevel.sequential.*` set, a CUSUM on each envelope over its threshold
//! ([`crate::sequential`]) runs beside the three comparisons and sets the same flag when its sum
//! passes its decision threshold: a persistent fault under the threshold is flagged after
//! `h / (z − ν)` seconds and isolated by the same table.
//!
//! Missing channels (NaN) are held (the angle is extrapolated with the held speed); steps with
//! a missing channel, and `lowlevel.gate.recovery_time` after one, are not evaluable: the
//! debounce counters hold, so a short dropout neither raises nor heals. A sensor that has
//! delivered and then stays missing for [`LOST_SIGNAL_TIME`] is a lost signal: its own slot
//! (phase a, phase b; the position sensor for a missing angle or speed, which the resolver
//! gives both) gets PreFailed for as long as it stays missing, so the event names the sensor
//! after `LOST_SIGNAL_TIME + lowlevel.debounce.fail_time`; the other slots hold. A channel that
//! never delivered is unavailable, not failed.

pub mod config;
pub mod position;
pub mod residual;
pub mod threshold;
pub mod voltage_error;

pub use config::LowLevelConfig;

use crate::highlevel::ConfigError;
use crate::id::{FaultTarget, MotorId};
use crate::isolation::debounce::{
    DebounceParams, EventChanges, EventContext, EventManager, Report,
};
use crate::math::angle::wrap_2pi;
use crate::math::park::Dq;
use crate::motor::MotorModel;
use crate::plausibility::motor::{MotorLimits, MotorPlausibility};
use crate::plausibility::{MISSING, RANGE};
use crate::sample::{MotorSample, bounded};
use crate::sequential::{self, Cusum};
use position::{PositionResidual, PositionThreshold};
use residual::{Corrections, ResidualGenerator};
use threshold::{Threshold, Uncertainty};
use voltage_error::VoltageErrorLearner;

/// Number of low-level fault slots: phase-a sensor, phase-b sensor, position sensor.
pub const SLOTS: usize = 3;

/// [`LowLevelDiagnoser`]'s `idle`: no slot chosen.
const NO_SLOT: u8 = SLOTS as u8;
/// [`LowLevelDiagnoser`]'s `idle`: some counter is counting.
const NOT_IDLE: u8 = u8::MAX;

/// Every slot's sensor bit.
const ALL_SENSORS: u8 = (1 << SLOTS) - 1;

/// Time a delivered motor sensor must stay missing without a break to count as lost, s: 100
/// samples at 20 kHz, far longer than a lost ADC conversion or SPI frame.
pub const LOST_SIGNAL_TIME: f64 = 0.005;

/// Flag bit of `f(L1)` (r13 over threshold, eq. 45).
pub const L1: u8 = 1;
/// Flag bit of `f(L2)` (r14 over threshold, eq. 46).
pub const L2: u8 = 2;

/// Flag bit of `f(L_θ)`: the position residual `|r_θ|` over its threshold ([`position`]).
pub const LT: u8 = 4;

/// The flag pattern each slot stands for (Table 3), slot order current_a, current_b, position.
pub const PATTERNS: [u8; SLOTS] = [L1, L2, L1 | L2];

/// The flags under which a confirmed slot keeps its decision (Table 3 plus `L_θ`, which a
/// phase-sensor fault may raise too): a confirmed position fault keeps any non-empty
/// pattern, a confirmed phase fault its own flag with or without `L_θ`.
pub const HOLD_PATTERNS: [u8; SLOTS] = [L1 | LT, L2 | LT, L1 | L2 | LT];

/// Bit of `r13` of motor index `i` (0..4) in the diagnoser's residual masks: bits 0-11 are
/// r1-r12, then r13, r14 of each motor in wheel order.
pub const fn r13_bit(motor_index: usize) -> u32 {
    1 << (12 + 2 * motor_index)
}

/// Bit of `r14` of motor index `i` (see [`r13_bit`]).
pub const fn r14_bit(motor_index: usize) -> u32 {
    1 << (13 + 2 * motor_index)
}

/// Everything one step produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowLevelOutput {
    /// Time of the sample, s.
    pub t: f64,
    /// Residuals `[r13, r14]`: measured minus predicted phase current, filtered, A.
    pub r: [f64; 2],
    /// Envelopes of `|r13|`, `|r14|` that the flags compare, A.
    pub level: [f64; 2],
    /// `[th_ia, th_ib]` of eqs. (45)-(46), A.
    pub threshold: [f64; 2],
    /// Position residual `r_θ` (d row of eq. 40, low-passed), V.
    pub r_theta: f64,
    /// Its threshold, V.
    pub threshold_theta: f64,
    /// The phase envelopes are balanced (smaller ≥ `lowlevel.position.balance` × larger).
    pub balanced: bool,
    /// The model's voltage errors as learnt ([`voltage_error`]): dead-time voltage (V), flux
    /// error (V·s), resistance error (Ω).
    pub learnt: [f64; 3],
    /// Flags `f(L1)` ([`L1`]), `f(L2)` ([`L2`]), `f(L_θ)` ([`LT`]) of this step (0 when not
    /// evaluable).
    pub flags: u8,
    /// Every channel of this sample was finite.
    pub valid: bool,
    /// The flags were judged in this step.
    pub evaluable: bool,
    /// Events that began or ended in this step.
    pub changes: EventChanges<FaultTarget, SLOTS>,
}

/// Last valid value of every channel.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct Held {
    theta: f64,
    omega_r: f64,
    v: Dq,
}

/// The low-level diagnoser of one motor.
#[derive(Clone, Debug)]
pub struct LowLevelDiagnoser {
    motor: MotorId,
    np: f64,
    h: f64,
    generator: ResidualGenerator,
    learner: VoltageErrorLearner,
    /// Output-injection gain while an undeclared dead time is unlearnt (0: none).
    start_injection: f64,
    /// `L_d / h`, Ω (virtual resistance per unit of injection gain).
    ld_h: f64,
    /// `lowlevel.threshold.c_dt`: the dead-time uncertainty inside the band, where the fit
    /// does not look.
    c_dt: f64,
    /// The dead-time current band, A.
    band: f64,
    threshold: Threshold,
    position: PositionResidual,
    position_threshold: PositionThreshold,
    balance: f64,
    env_decay: f64,
    held: Held,
    recovery_steps: u32,
    recovery: u32,
    /// Whether the sequential test runs ([`crate::sequential`]).
    sequential: bool,
    /// Its sums of the r13, r14 and `|r_θ|` envelopes.
    cusum: Cusum<3>,
    dropped: bool,
    /// Sensors (slot bits) that have delivered a good sample.
    delivered: u8,
    /// Consecutive missing samples per slot's sensor, saturating.
    missing_run: [u32; SLOTS],
    /// [`LOST_SIGNAL_TIME`] in samples.
    lost_after: u32,
    /// The plausibility checks in front of the residuals (`None`: switched off).
    plausibility: Option<MotorPlausibility>,
    /// The slots implausible in the last step.
    implausible: u8,
    events: EventManager<FaultTarget, SLOTS>,
    /// The choice ([`Self::choose`], [`NO_SLOT`] for none) whose reports would change no
    /// debounce state: every slot passed and (if a slot) that one failed at its threshold.
    /// [`NOT_IDLE`] while a counter is between its thresholds.
    idle: u8,
    failed: u8,
    tolerable: bool,
    out: LowLevelOutput,
}

impl LowLevelDiagnoser {
    /// A diagnoser of motor `motor` with nominal model `model` and settings `config` for
    /// samples every `dt` (s).
    pub fn new(
        motor: MotorId,
        model: MotorModel,
        config: LowLevelConfig,
        dt: f64,
    ) -> Result<Self, ConfigError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ConfigError::invalid("motor_dt", "must be finite and > 0"));
        }
        model.validate()?;
        let learning = config.voltage_error(&model);
        let learner = VoltageErrorLearner::new(&learning, dt);
        let generator = ResidualGenerator::new(
            &model,
            dt,
            config.filter_tc,
            config.correction_tc,
            config.resistance_tc,
            learner.learning() || learner.dead_time() > 0.0,
        );
        let r_c = generator.injection_resistance(&model);
        // After a dropout the model restarts from the measurement and needs three of its
        // slowest electrical time constants to forget that start (a sensor offset in it).
        let settle = 3.0 * model.ld.max(model.lq) / model.r;
        let steps = libm::ceil((config.recovery_time + settle) / dt);
        let d = &config.debounce;
        let params =
            DebounceParams::from_times(dt, d.fail_time, d.heal_time, d.jump_up, d.jump_down);
        Ok(LowLevelDiagnoser {
            motor,
            np: model.np,
            h: dt,
            generator,
            learner,
            start_injection: if !model.dead_time_declared
                && learner.learning()
                && config.dead_time_start_tc > 0.0
            {
                1.0 - libm::exp(-dt / config.dead_time_start_tc)
            } else {
                0.0
            },
            ld_h: model.ld / dt,
            c_dt: config.c_dt,
            band: model.dead_time_band,
            threshold: Threshold::new(&model, &config, r_c, dt),
            position: PositionResidual::new(&model, dt, config.position_tc),
            position_threshold: PositionThreshold::new(&model, &config, dt),
            balance: config.balance,
            env_decay: libm::exp(-dt / config.envelope_tc),
            held: Held::default(),
            recovery_steps: if steps.is_finite() {
                steps.clamp(0.0, 1e9) as u32
            } else {
                0
            },
            // Not evaluable until the model has been initialised and has settled once.
            recovery: u32::MAX,
            sequential: config.sequential.any(),
            cusum: Cusum::new(config.sequential, dt),
            dropped: false,
            delivered: 0,
            missing_run: [0; SLOTS],
            lost_after: {
                let n = libm::ceil(LOST_SIGNAL_TIME / dt);
                if n.is_finite() {
                    n.clamp(1.0, 1e9) as u32
                } else {
                    1
                }
            },
            plausibility: config
                .plausibility
                .then(|| MotorPlausibility::new(MotorLimits::of(&model, dt))),
            implausible: 0,
            events: EventManager::new(
                params,
                [
                    FaultTarget::CurrentA(motor),
                    FaultTarget::CurrentB(motor),
                    FaultTarget::Position(motor),
                ],
            ),
            idle: NO_SLOT,
            failed: 0,
            tolerable: true,
            out: LowLevelOutput {
                t: 0.0,
                r: [0.0; 2],
                level: [0.0; 2],
                threshold: [0.0; 2],
                r_theta: 0.0,
                threshold_theta: 0.0,
                balanced: false,
                learnt: [0.0; 3],
                flags: 0,
                valid: false,
                evaluable: false,
                changes: EventChanges::default(),
            },
        })
    }

    /// The motor this diagnoser watches.
    pub fn motor(&self) -> MotorId {
        self.motor
    }

    /// Table 6 context for events that begin from now on: `tolerable = false` while the high
    /// level flags this motor (the integrated diagnoser sets it; alone it stays `true`).
    pub fn set_tolerable(&mut self, tolerable: bool) {
        self.tolerable = tolerable;
    }

    /// The slots whose test passed in the last step (bit k = slot k): the flags were judged
    /// ([`LowLevelOutput::evaluable`]) and the slot's debouncer is passed. What the event
    /// memory ([`crate::dem`]) counts as a completed test.
    pub fn passing(&self) -> u8 {
        if self.out.evaluable {
            (self.events.passed() as u8) & ALL_SENSORS
        } else {
            0
        }
    }

    /// The output of the last step.
    pub fn output(&self) -> &LowLevelOutput {
        &self.out
    }

    /// Debounce state of the slots (current_a, current_b, position).
    pub fn events(&self) -> &EventManager<FaultTarget, SLOTS> {
        &self.events
    }

    /// The learnt voltage errors of the model (dead time, flux; [`voltage_error`]).
    pub fn voltage_errors(&self) -> &VoltageErrorLearner {
        &self.learner
    }

    /// Whether a sensor of this drive is in doubt: a slot's debounce is not passed, or a
    /// channel was implausible in the last step. The real torque of such a drive may be far
    /// from its command, and the wheel's speed may move faster than a healthy drive moves it.
    pub fn in_doubt(&self) -> bool {
        self.events.passed() as u8 & ALL_SENSORS != ALL_SENSORS || self.implausible != 0
    }

    /// The confirmed low-level fault, if any (the slot whose event is in progress).
    pub fn confirmed(&self) -> Option<FaultTarget> {
        self.events.active().next().map(|e| e.fault)
    }

    /// Diagnoses one motor sample.
    pub fn step(&mut self, s: &MotorSample) -> &LowLevelOutput {
        // A value beyond any sensor's range is missing (`sample::bounded`); a time that is not
        // a number is the last one (events carry finite times).
        let raw = s;
        let s = &MotorSample {
            t: if s.t.is_finite() { s.t } else { self.out.t },
            ia: bounded(s.ia),
            ib: bounded(s.ib),
            theta: bounded(s.theta),
            omega_r: if (s.omega_r * self.np * self.h).abs() <= MAX_TURN_PER_STEP {
                s.omega_r
            } else {
                f64::NAN
            },
            vd: bounded(s.vd),
            vq: bounded(s.vq),
        };
        // The plausibility checks: an implausible channel is missing from here on, and its
        // slot gets PreFailed below. A value that `bounded` dropped is out of range too.
        let (events, implausible) = (&self.events, self.implausible);
        let checked;
        let (verdict, s) = match self.plausibility.as_mut() {
            Some(p) => {
                let mut v = p.check(s, || events.passed() as u8 & !implausible);
                if !(s.ia + s.ib + s.theta + s.omega_r).is_finite() {
                    let beyond = [
                        raw.ia.is_finite() && !s.ia.is_finite(),
                        raw.ib.is_finite() && !s.ib.is_finite(),
                        (raw.theta.is_finite() && !s.theta.is_finite())
                            || (raw.omega_r.is_finite() && !s.omega_r.is_finite()),
                    ];
                    for (slot, b) in beyond.iter().enumerate() {
                        if *b {
                            v.checks[slot] |= RANGE;
                            v.implausible |= 1 << slot;
                        }
                    }
                }
                if v.masked != 0 {
                    checked = v.apply(s);
                    ((v.implausible, v.checks), &checked)
                } else {
                    ((v.implausible, v.checks), s)
                }
            }
            None => ((0u8, [0u8; SLOTS]), s),
        };
        self.implausible = verdict.0;
        // One test for the usual sample (every channel finite).
        let all_finite = ((nan_unless_finite(s.ia) + nan_unless_finite(s.ib))
            + (nan_unless_finite(s.theta) + nan_unless_finite(s.omega_r))
            + (nan_unless_finite(s.vd) + nan_unless_finite(s.vq)))
            == 0.0;
        let h = &mut self.held;
        let mut lost = 0u8;
        let (valid, currents) = if all_finite {
            *h = Held {
                theta: s.theta,
                omega_r: s.omega_r,
                v: Dq { d: s.vd, q: s.vq },
            };
            if self.delivered != ALL_SENSORS {
                self.delivered = ALL_SENSORS;
                self.missing_run = [0; SLOTS];
            } else if self.dropped {
                self.missing_run = [0; SLOTS];
            }
            (true, Some((s.ia, s.ib)))
        } else {
            let present = [
                s.ia.is_finite(),
                s.ib.is_finite(),
                s.theta.is_finite() && s.omega_r.is_finite(),
            ];
            for (slot, (run, ok)) in self.missing_run.iter_mut().zip(present).enumerate() {
                let bit = 1u8 << slot;
                if ok {
                    self.delivered |= bit;
                    *run = 0;
                } else if self.delivered & bit != 0 {
                    *run = run.saturating_add(1);
                    if *run >= self.lost_after {
                        lost |= bit;
                    }
                }
            }
            hold(h, s, self.np, self.h)
        };
        if !valid {
            self.dropped = true;
        } else if self.dropped {
            // First valid sample after a dropout: the model ran on held voltages; restart it.
            self.dropped = false;
            self.generator.reset();
            self.position.reset();
            self.out.level = [0.0; 2];
        }
        self.learner.hold(self.out.flags != 0 || self.failed != 0);
        // While an undeclared dead time is not learnt yet, the model follows the measurement
        // (its own free run would carry the unlearnt error for `L/R`), fading as it is learnt.
        let inject = self.start_injection * self.learner.unlearnt()[0];
        let g = self.generator.step(
            currents,
            h.theta,
            h.omega_r,
            h.v,
            &Corrections {
                dead_time: self.learner.dead_time(),
                flux: self.learner.flux(),
                resistance: self.learner.resistance(),
                inject,
            },
        );

        let out = &mut self.out;
        out.t = s.t;
        out.valid = valid;
        out.r = g.r;
        let d = self.env_decay;
        for (lvl, r) in out.level.iter_mut().zip(g.r) {
            let a = libm::fabs(r);
            let decayed = *lvl * d;
            *lvl = if a > decayed { a } else { decayed };
        }
        let omega_e = self.np * h.omega_r;
        let learnt = self.learner.uncertainty();
        // The fit learns the dead time while every phase is outside the band; the uncertainty
        // of the band's shape (`c_dt Δv̂`: a current-sensor offset of 0.4 A moves the dead-time
        // vector there by 0.4 V on the AC6) comes back as the share of the period a phase spends
        // in the band, about `2 i_b / |î|`, and in full below twice the band.
        let mag = libm::fabs(g.x.d) + libm::fabs(g.x.q);
        let in_band = if mag > 2.0 * self.band {
            2.0 * self.band / mag
        } else {
            1.0
        };
        let band_shape = self.c_dt * self.learner.dead_time() - learnt.dead_time;
        let uncertainty = Uncertainty {
            learned_r: g.learned,
            resistance: learnt.resistance,
            dead_time: learnt.dead_time + band_shape.max(0.0) * in_band,
            flux: learnt.flux,
            injection: self.ld_h * inject,
        };
        let th = self.threshold.update(g.x.d, g.x.q, omega_e, &uncertainty);
        out.threshold = [th, th];
        let y = if valid { g.y } else { None };
        let r_theta = self.position.step(y, g.u_measured, omega_e);
        self.learner.update(
            self.position.balance(),
            if valid { g.regressors } else { None },
            omega_e,
        );
        let th_theta = self.position_threshold.update(
            g.x.d,
            g.x.q,
            omega_e,
            self.learner.dead_time(),
            &uncertainty,
            y.map_or(f64::INFINITY, |y| libm::fabs(y.d) + libm::fabs(y.q)),
        );
        out.r_theta = r_theta;
        out.threshold_theta = th_theta;
        out.learnt = [
            self.learner.dead_time(),
            self.learner.flux(),
            self.learner.resistance(),
        ];
        let [l13, l14] = out.level;
        let (lo, hi) = if l13 < l14 { (l13, l14) } else { (l14, l13) };
        let balanced = lo >= self.balance * hi;
        out.balanced = balanced;

        if !valid {
            self.recovery = self.recovery_steps;
        } else if self.recovery == u32::MAX {
            // First valid sample: let the model settle for the recovery time.
            self.recovery = self.recovery_steps;
        } else if self.recovery > 0 {
            self.recovery -= 1;
        }
        let evaluable = valid && self.recovery == 0;
        out.evaluable = evaluable;
        let mut flags = 0u8;
        if evaluable {
            flags = (u8::from(l13 > th) * L1)
                | (u8::from(l14 > th) * L2)
                | (u8::from(libm::fabs(r_theta) > th_theta) * LT);
        }
        if self.sequential {
            let z = [
                sequential::normalised(l13, th),
                sequential::normalised(l14, th),
                sequential::normalised(r_theta, th_theta),
            ];
            let seq = self.cusum.update(&z, if evaluable { 0b111 } else { 0 });
            flags |= (u8::from(seq & 1 != 0) * L1)
                | (u8::from(seq & 2 != 0) * L2)
                | (u8::from(seq & 4 != 0) * LT);
        }
        out.flags = flags;
        out.changes.clear();
        let (implausible, mut checks) = verdict;
        // A masked channel is implausible, not lost.
        let lost = lost & !implausible;
        if lost | implausible != 0 {
            for (slot, c) in checks.iter_mut().enumerate() {
                if lost & (1 << slot) != 0 {
                    *c |= MISSING;
                }
            }
            self.report_lost(lost | implausible, &checks, s.t);
            return &self.out;
        }
        // Not evaluable: every slot's counter holds, nothing to report. A choice whose
        // reports change no counter (no flag while every slot is passed; a confirmed fault
        // still chosen) is not reported either.
        if evaluable && (flags != 0 || self.idle != NO_SLOT) {
            let chosen = self.choose(flags, balanced);
            if chosen.map_or(NO_SLOT, |c| c as u8) != self.idle {
                self.report(flags, chosen, s.t);
            }
        }
        &self.out
    }

    /// Table 3, extended by the position residual: the slot the flags of an evaluable step
    /// point at. A d-q bias that no model uncertainty explains and that moves both phases
    /// alike is a position fault; otherwise the phase flags decide as in Table 3. A confirmed
    /// slot keeps its decision while the flags stay within its hold pattern.
    fn choose(&self, flags: u8, balanced: bool) -> Option<usize> {
        let [l13, l14] = self.out.level;
        let position_by_theta = flags & LT != 0 && balanced;
        let mut chosen = if position_by_theta {
            Some(2)
        } else if flags == LT {
            // Unexplained voltage, one phase ahead: that phase's sensor (below its own
            // threshold, e.g. a gain fault at a small current).
            Some(usize::from(l14 > l13))
        } else {
            PATTERNS.iter().position(|p| *p == flags & (L1 | L2))
        };
        if flags != 0 {
            for (slot, p) in HOLD_PATTERNS.iter().enumerate() {
                if self.failed & (1 << slot) != 0 && flags & !p == 0 {
                    chosen = Some(slot);
                }
            }
        }
        chosen
    }

    /// A lost or implausible signal: PreFailed for the slots in `lost`, the others hold. The
    /// event names no residual (none is evaluable without the signal) and the `checks` of its
    /// slot ([`crate::plausibility`] bits).
    fn report_lost(&mut self, lost: u8, checks: &[u8; SLOTS], t: f64) {
        let mut ctx = EventContext {
            t,
            residuals: 0,
            candidates: 0,
            tolerable: self.tolerable,
            plausibility: 0,
        };
        for (slot, c) in checks.iter().enumerate() {
            if lost & (1 << slot) == 0 {
                continue;
            }
            ctx.plausibility = *c;
            if let Some(c) = self.events.report(slot, Report::PreFailed, &ctx) {
                self.failed ^= 1 << slot;
                self.out.changes.push(c);
            }
        }
        self.idle = NOT_IDLE;
    }

    /// The debounce of the three slots: PreFailed for `chosen`, PrePassed for the others.
    fn report(&mut self, flags: u8, chosen: Option<usize>, t: f64) {
        let idx = self.motor.index();
        let mut residuals = 0u32;
        if flags & L1 != 0 || (flags & LT != 0 && chosen != Some(1)) {
            residuals |= r13_bit(idx);
        }
        if flags & L2 != 0 || (flags & LT != 0 && chosen != Some(0)) {
            residuals |= r14_bit(idx);
        }
        let ctx = EventContext {
            t,
            residuals,
            candidates: 0,
            tolerable: self.tolerable,
            plausibility: 0,
        };
        for slot in 0..SLOTS {
            let report = if chosen == Some(slot) {
                Report::PreFailed
            } else {
                Report::PrePassed
            };
            if let Some(c) = self.events.report(slot, report, &ctx) {
                self.failed ^= 1 << slot;
                self.out.changes.push(c);
            }
        }
        // Idle: every slot passed except at most one failed at its fail threshold, where a
        // PreFailed report changes nothing (`Debouncer::report`).
        let p = *self.events.params();
        let mut idle = NO_SLOT;
        for slot in 0..SLOTS {
            let Some(d) = self.events.debouncer(slot) else {
                idle = NOT_IDLE;
                break;
            };
            if d.is_failed() && d.counter() >= p.fail_threshold && idle == NO_SLOT {
                idle = slot as u8;
            } else if d.is_failed() || d.counter() > p.pass_threshold {
                idle = NOT_IDLE;
                break;
            }
        }
        self.idle = idle;
    }
}

/// The largest electrical angle (rad) the rotor may turn in one sample, `n_p |ω_r| h`: a
/// larger speed is outside the discretised model's validity (`motor::discrete`: its series
/// is good to 1.4·10⁻³ at 1 rad and diverges beyond a few) and is taken as missing (issue
/// 17: `ω_r = 1.6e8 rad/s` at 20 kHz made the prediction, and so the thresholds, infinite).
/// At 20 kHz with 4 pole pairs it is 5000 rad/s, ten times the seed paper's top speed.
pub const MAX_TURN_PER_STEP: f64 = 1.0;

/// 0 for a finite `x`, NaN for ±∞ and NaN (a sum of these is 0 exactly if all are finite).
#[inline(always)]
#[allow(clippy::eq_op, reason = "x − x is the finiteness test")]
fn nan_unless_finite(x: f64) -> f64 {
    x - x
}

/// Holds the last valid value of every channel of a sample with a missing channel (the angle
/// is extrapolated by `np ω_r dt`); returns whether the sample is valid and the currents if
/// they and the angle are usable.
#[cold]
fn hold(h: &mut Held, s: &MotorSample, np: f64, dt: f64) -> (bool, Option<(f64, f64)>) {
    let current_ok = s.ia.is_finite() && s.ib.is_finite();
    let valid = current_ok
        && s.theta.is_finite()
        && s.omega_r.is_finite()
        && s.vd.is_finite()
        && s.vq.is_finite();
    if s.omega_r.is_finite() {
        h.omega_r = s.omega_r;
    }
    // A missing angle is extrapolated with the held speed (the rotor keeps turning).
    h.theta = if s.theta.is_finite() {
        s.theta
    } else {
        wrap_2pi(h.theta + np * h.omega_r * dt)
    };
    if s.vd.is_finite() && s.vq.is_finite() {
        h.v = Dq { d: s.vd, q: s.vq };
    }
    let currents = (current_ok && s.theta.is_finite()).then_some((s.ia, s.ib));
    (valid, currents)
}

#[cfg(test)]
pub(crate) mod tests;
