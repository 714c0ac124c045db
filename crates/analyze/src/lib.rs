//! # wheeldiag-analyze
//!
//! Structural analysis of the wheeldiag diagnoser (issue 14, `wheeldiag analyze`): its model as
//! data, and from it the fault signatures of the implemented residuals, detectability and
//! isolability, the minimal structurally overdetermined (MSO) sets and the added tests that
//! would make every pair of the 26 fault targets isolable.
//!
//! ## The model ([`model`], `model/wheeldiag.toml`)
//!
//! Equation numbers are the seed paper's (with `shared/seed/ERRATA.md`):
//!
//! - vehicle: the longitudinal balance of eq. (1) in eq. (11)'s form with the accelerometer's
//!   `a_x` (`e1`), the tanh tire of eqs. (4)/(14) (`e4_W`, `k_x` an unknown: the online
//!   estimate of eq. 13), the slips of eq. (6) with each wheel's own speed and wheel-centre
//!   speed (`e6_W`, `e_vc_W`), the loads of eq. (8) (`e8_W`), the wheel dynamics of eq. (9)
//!   (`e9_W`), eq. (25)'s "known" `k_x` (`e_kx`), the linear bicycle model of eq. (20)
//!   (`e20a`, `e20b`) and the accelerometers' kinematics of eqs. (22)-(23) (`e_ax`, `e_ay`);
//!   eqs. (2), (3), (5), (7) enter in their linear bicycle form, eq. (20), which is what the
//!   diagnoser runs (`wheeldiag_core::vehicle::bicycle`; listing both would add a spurious
//!   redundancy, one model of the lateral dynamics tested against another). The steady axle
//!   balances the core uses for the front wheels' angle and the lateral speed in the slips
//!   (`e_dss`, `e_vyss`) are marked quasi-static;
//! - sensors: `a_x`, `a_y`, `ψ̇`, `v_x`, `v_x,GPS` (eq. 24), `δ`, the wheel speeds `ω_W`;
//!   the torque commands `T_cmd,W` are known inputs;
//! - drives, per wheel: the d-q voltage equations (eq. 30, the state equation of eq. 37) with
//!   the commanded voltages acting in the frame of the measured angle, the phase currents of
//!   eq. (32) inverted (eq. 37's `C`), the electromagnetic torque (ERRATA), the delivered torque
//!   (`T_d = T_e − F ω`, Table 4's friction) and the current loops holding `T_e` at the command
//!   (`e_ctl_W`), the sensors `i_a`, `i_b`, `θ`, `ω_r`, and the rotor turning with the wheel;
//! - faults: each of the 26 targets of `spec/scenario.md` enters one equation. A phase-current
//!   or position sensor fault acts twice, in its measurement and, through the closed current
//!   loop, in the delivered torque; the model gives the sensor's error its own unknown
//!   (`ε_a`, `ε_b`, `ε_θ`) and the fault its own equation (`ε = f`), the standard rewriting that
//!   keeps one equation per fault (Krysander and Frisk 2008, section II);
//! - residuals: r1-r12 (eqs. 10, 19, 21-29), r13, r14 (eqs. 40-43) and the position residual
//!   `r_θ` per motor, each as the set of equations it uses.
//!
//! ## The analysis
//!
//! [`structure`] (maximum matching, Dulmage-Mendelsohn decomposition), [`mso`] (Krysander,
//! Åslund and Nyberg 2008), [`isolability`] (structural detectability and isolability of a
//! model and of a fault signature matrix), [`tables`] (Tables 1-3 and 6 as implemented, checked
//! against `wheeldiag_core::isolation::TABLE2` and `wheeldiag_core::lowlevel::PATTERNS`),
//! [`selection`] (directed MSO search and set cover), [`analysis`] (all of it, per scope:
//! the whole model, the vehicle log alone, each drive alone; its result in
//! [`analysis::report`], the test selection per scope in `analysis/propose.rs`, the reasons a
//! pair stays non-isolable in `analysis/reason.rs`), [`format`](mod@format) (text and markdown; JSON is
//! the serde form of [`Analysis`], with the model's structure for other tools).
//!
//! ## Module map
//!
//! | module | job |
//! | --- | --- |
//! | [`model`] | the model file: schema (`model/raw.rs`), per-wheel templates, validation with typed errors ([`ModelError`]) |
//! | [`set`] | fixed-size bit sets of equations and unknowns |
//! | [`structure`] | maximum matching, Dulmage-Mendelsohn decomposition, structural redundancy |
//! | [`mso`] | all MSO sets of a set of equations, with a limit |
//! | [`isolability`] | detectability and isolability of a model and of fault signatures |
//! | [`tables`] | Tables 1-3 and 6 as implemented, against the core's |
//! | [`selection`] | MSO sets through one equation, residual generators, weighted set cover |
//! | [`analysis`] | the whole analysis and its serialisable result |
//! | [`format`](mod@format) | text and markdown |
//!
//! `wheeldiag analyze` (the CLI) prints it; `wheeldiag paper` puts it into the report
//! (`wheeldiag_report::paper::analysis`); `scripts/analyze-check.sh` checks it against
//! faultdiagnosistoolbox 0.12.5.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod analysis;
pub mod format;
pub mod isolability;
pub mod model;
pub mod mso;
pub mod selection;
pub mod set;
pub mod structure;
pub mod tables;

pub use analysis::{Analysis, AnalysisError, Options, analyze};
pub use model::{Model, ModelError};
