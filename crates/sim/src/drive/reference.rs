//! Torque reference → d-q current reference, within the drive's limits.
//!
//! Steady-state operating points of eq. (30) with the *nominal* motor (the firmware does not
//! know the plant's deviations), torque `T = k i_q (φ_m + ΔL i_d)` with `k = 1.5 n_p`,
//! `ΔL = L_d − L_q ≤ 0`:
//!
//! - base speed: MTPA, `i_d = −2 L' i_q² / (φ_m + √(φ_m² + 4 L'² i_q²))` with `L' = L_q − L_d`
//!   (the MTPA condition `φ_m i_d + ΔL (i_d² − i_q²) = 0` solved in a cancellation-free form;
//!   Morimoto et al., IEEE Trans. Ind. Appl. 26(5), 1990), or `i_d = 0`;
//! - limits: `|i| ≤ i_max`, `|T| ≤ t_max`, `|T ω_r| ≤ p_max`;
//! - field weakening: where the steady voltage of eq. (30), resistance included, exceeds
//!   `voltage_headroom · v_dc/√3` less the dead-time error `(4/3) t_d f_sw v_dc`, the point moves along the constant-torque curve towards
//!   negative `i_d` until it meets the voltage limit (the least-current point that fits the
//!   voltage); if no point of the curve inside the current circle fits, the torque is reduced
//!   (maximum torque per volt near the top). This is the analytic voltage-ellipse method of
//!   Morimoto (1990) solved numerically because the resistive drop (half the voltage of the lab
//!   motor at `i_max`) is kept.
//!
//! The attainable torque depends on speed only; it is tabulated once over
//! `[−max_speed, max_speed]` and interpolated.

use super::ipmsm::PlantParams;
use super::params::{CurrentStrategy, MotorParams};
use wheeldiag_core::math::park::Dq;

/// Grid points of the torque-limit table over `[−max_speed, max_speed]`.
const TABLE_LEN: usize = 257;
const BISECTIONS: usize = 36;
const GOLDEN_STEPS: usize = 36;
const INV_GOLDEN: f64 = 0.618_033_988_749_894_8;

std::thread_local! {
    /// The generator built last on this thread (its table is reused by [`ReferenceGenerator::new`]).
    static LAST_BUILT: core::cell::RefCell<Option<ReferenceGenerator>> =
        const { core::cell::RefCell::new(None) };
}

/// Computes current references from torque references (nominal motor).
#[derive(Clone, Debug)]
pub struct ReferenceGenerator {
    m: PlantParams,
    strategy: CurrentStrategy,
    i_max: f64,
    t_max: f64,
    p_max: f64,
    v_lim: f64,
    omega_e_max: f64,
    /// Largest positive torque the voltage and current limits allow at electrical speed
    /// `−ω_e,max + k·step`, N·m (`t_max` included, power limit not).
    table: [f64; TABLE_LEN],
    /// The last base-speed point `(t, i_d)`: the torque command of a drive changes far less
    /// often than its speed, and the MTPA Newton iteration is the costly part of [`Self::solve`].
    base_cache: core::cell::Cell<(f64, f64)>,
}

impl ReferenceGenerator {
    /// The generator of a validated parameter set.
    pub fn new(p: &MotorParams) -> Self {
        let mut g = ReferenceGenerator {
            m: PlantParams {
                r: p.r,
                ld: p.ld,
                lq: p.lq,
                phi_m: p.phi_m,
                np: f64::from(p.np),
            },
            strategy: p.control,
            i_max: p.i_max,
            t_max: p.t_max,
            p_max: p.p_max,
            // The controller must also make up the inverter's dead-time error vector, of
            // magnitude (4/3) t_d f_sw v_dc (inverter.rs), out of the same voltage.
            v_lim: (p.voltage_headroom * p.voltage_limit()
                - 4.0 / 3.0 * p.dead_time * p.switching_frequency * p.v_dc)
                .max(0.0),
            omega_e_max: f64::from(p.np) * p.max_speed,
            table: [0.0; TABLE_LEN],
            base_cache: core::cell::Cell::new((f64::NAN, 0.0)),
        };
        // The table costs ~5 ms (257 bisections on the torque); a campaign builds four equal
        // drives per run, so the last table built on this thread is reused when the limits
        // it was computed from are the same.
        let cached = LAST_BUILT.with(|last| {
            last.try_borrow()
                .ok()
                .and_then(|l| l.as_ref().filter(|c| c.same_limits(&g)).map(|c| c.table))
        });
        match cached {
            Some(table) => g.table = table,
            None => {
                for k in 0..TABLE_LEN {
                    let w = g.grid_speed(k);
                    let t = g.torque_limit_at(w);
                    if let Some(slot) = g.table.get_mut(k) {
                        *slot = t;
                    }
                }
                LAST_BUILT.with(|last| {
                    if let Ok(mut l) = last.try_borrow_mut() {
                        *l = Some(g.clone());
                    }
                });
            }
        }
        g
    }

    /// Whether `other` was built from the same limits, so that its torque table is this one's.
    fn same_limits(&self, other: &Self) -> bool {
        self.m == other.m
            && self.strategy == other.strategy
            && self.i_max.to_bits() == other.i_max.to_bits()
            && self.t_max.to_bits() == other.t_max.to_bits()
            && self.p_max.to_bits() == other.p_max.to_bits()
            && self.v_lim.to_bits() == other.v_lim.to_bits()
            && self.omega_e_max.to_bits() == other.omega_e_max.to_bits()
    }

    fn grid_speed(&self, k: usize) -> f64 {
        let step = 2.0 * self.omega_e_max / (TABLE_LEN - 1) as f64;
        -self.omega_e_max + step * k as f64
    }

    #[inline]
    fn k(&self) -> f64 {
        1.5 * self.m.np
    }

    /// `i_q` that gives torque `t` at `id`, A.
    #[inline]
    fn iq_for(&self, t: f64, id: f64) -> f64 {
        t / (self.k() * (self.m.phi_m + (self.m.ld - self.m.lq) * id))
    }

    #[inline]
    fn v2(&self, id: f64, iq: f64, omega_e: f64) -> f64 {
        let v = self.m.steady_voltage(Dq { d: id, q: iq }, omega_e);
        v.d * v.d + v.q * v.q
    }

    /// MTPA `i_d` for a given `i_q`, A (≤ 0).
    #[inline]
    fn mtpa_id_of_iq(&self, iq: f64) -> f64 {
        let l = self.m.lq - self.m.ld;
        let phi = self.m.phi_m;
        -2.0 * l * iq * iq / (phi + libm::sqrt(phi * phi + 4.0 * l * l * iq * iq))
    }

    /// Base-speed `i_d` for torque `t ≥ 0`, A.
    fn base_id(&self, t: f64) -> f64 {
        let (t_last, id_last) = self.base_cache.get();
        if t.to_bits() == t_last.to_bits() {
            return id_last;
        }
        let id = self.base_id_uncached(t);
        self.base_cache.set((t, id));
        id
    }

    fn base_id_uncached(&self, t: f64) -> f64 {
        match self.strategy {
            CurrentStrategy::Id0 => 0.0,
            CurrentStrategy::Mtpa => {
                let (k, phi, dl) = (self.k(), self.m.phi_m, self.m.ld - self.m.lq);
                let l = -dl;
                let target = t / k;
                // Newton on f(i_q) = i_q (φ + ΔL i_d(i_q)) − T/k, increasing and convex.
                let mut iq = target / phi;
                for _ in 0..40 {
                    let id = self.mtpa_id_of_iq(iq);
                    let s = libm::sqrt(phi * phi + 4.0 * l * l * iq * iq);
                    let did = -2.0 * l * iq / s;
                    let f = iq * (phi + dl * id) - target;
                    let df = phi + dl * id + iq * dl * did;
                    let next = iq - f / df;
                    let done = (next - iq).abs() <= 1e-13 * (1.0 + iq.abs());
                    iq = next;
                    if done {
                        break;
                    }
                }
                self.mtpa_id_of_iq(iq)
            }
        }
    }

    /// Torque at the current limit on the base-speed curve, N·m.
    fn current_limited_torque(&self) -> f64 {
        let i = self.i_max;
        let id = match self.strategy {
            CurrentStrategy::Id0 => 0.0,
            CurrentStrategy::Mtpa => {
                let l = self.m.lq - self.m.ld;
                let phi = self.m.phi_m;
                -2.0 * l * i * i / (phi + libm::sqrt(phi * phi + 8.0 * l * l * i * i))
            }
        };
        let iq = libm::sqrt((i * i - id * id).max(0.0));
        self.k() * iq * (self.m.phi_m + (self.m.ld - self.m.lq) * id)
    }

    /// The most negative `i_d` on the constant-torque curve of `t ≥ 0` inside the current
    /// circle, A (the curve's `|i|` grows monotonically away from its base point).
    fn circle_id(&self, t: f64, id_base: f64) -> f64 {
        let i2 = self.i_max * self.i_max;
        let (mut lo, mut hi) = (-self.i_max, id_base);
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            let iq = self.iq_for(t, mid);
            if mid * mid + iq * iq > i2 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }

    /// `i_d` of least voltage on the curve of torque `t` between `lo` and `hi` (golden section;
    /// the voltage along a constant-torque curve has one minimum, the MTPV point).
    fn min_voltage_id(&self, t: f64, omega_e: f64, mut lo: f64, mut hi: f64) -> f64 {
        let f = |id: f64| self.v2(id, self.iq_for(t, id), omega_e);
        let mut a = hi - INV_GOLDEN * (hi - lo);
        let mut b = lo + INV_GOLDEN * (hi - lo);
        let (mut fa, mut fb) = (f(a), f(b));
        for _ in 0..GOLDEN_STEPS {
            if fa < fb {
                hi = b;
                b = a;
                fb = fa;
                a = hi - INV_GOLDEN * (hi - lo);
                fa = f(a);
            } else {
                lo = a;
                a = b;
                fa = fb;
                b = lo + INV_GOLDEN * (hi - lo);
                fb = f(b);
            }
        }
        // The ends are candidates too (monotonic voltage along the searched part).
        let mid = 0.5 * (lo + hi);
        [lo, mid, hi]
            .into_iter()
            .fold((mid, f64::INFINITY), |best, x| {
                let v = f(x);
                if v < best.1 { (x, v) } else { best }
            })
            .0
    }

    /// Operating point `(i_d, i_q)` for torque `t ≥ 0` at electrical speed `omega_e` (any
    /// sign): the least-current point of the constant-torque curve that fits the voltage, or
    /// the least-voltage point if none fits. `t` must not exceed the current-limited torque.
    fn solve(&self, t: f64, omega_e: f64) -> Dq {
        let vl2 = self.v_lim * self.v_lim;
        let id_base = self.base_id(t);
        let iq_base = self.iq_for(t, id_base);
        if self.v2(id_base, iq_base, omega_e) <= vl2 {
            return Dq {
                d: id_base,
                q: iq_base,
            };
        }
        let id_circ = self.circle_id(t, id_base);
        let id_mtpv = self.min_voltage_id(t, omega_e, id_circ, id_base);
        if self.v2(id_mtpv, self.iq_for(t, id_mtpv), omega_e) > vl2 {
            return Dq {
                d: id_mtpv,
                q: self.iq_for(t, id_mtpv),
            };
        }
        // Voltage rises monotonically from the MTPV point to the base point: bisect.
        let (mut lo, mut hi) = (id_mtpv, id_base);
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if self.v2(mid, self.iq_for(t, mid), omega_e) <= vl2 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Dq {
            d: lo,
            q: self.iq_for(t, lo),
        }
    }

    fn feasible(&self, t: f64, omega_e: f64) -> bool {
        let i = self.solve(t, omega_e);
        self.v2(i.d, i.q, omega_e) <= self.v_lim * self.v_lim * (1.0 + 1e-12)
    }

    /// Largest positive torque at electrical speed `omega_e` within current, voltage and
    /// `t_max` limits, N·m (bisection on the torque; the feasible torques form an interval).
    fn torque_limit_at(&self, omega_e: f64) -> f64 {
        let t_hi = self.t_max.min(self.current_limited_torque());
        if self.feasible(t_hi, omega_e) {
            return t_hi;
        }
        if !self.feasible(0.0, omega_e) {
            return 0.0;
        }
        let (mut lo, mut hi) = (0.0, t_hi);
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if self.feasible(mid, omega_e) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Interpolated table value at electrical speed `omega_e`, held beyond `max_speed`.
    fn table_limit(&self, omega_e: f64) -> f64 {
        let step = 2.0 * self.omega_e_max / (TABLE_LEN - 1) as f64;
        let x = ((omega_e + self.omega_e_max) / step).clamp(0.0, (TABLE_LEN - 1) as f64);
        let k = (x as usize).min(TABLE_LEN - 2);
        let frac = x - k as f64;
        let a = self.table.get(k).copied().unwrap_or(0.0);
        let b = self.table.get(k + 1).copied().unwrap_or(a);
        a + (b - a) * frac
    }

    /// Largest torque magnitude of sign `sign` (±1) available at mechanical speed
    /// `omega_mech` (rad/s), N·m. Braking at positive speed is the mirror image of motoring at
    /// negative speed (eq. 30 is symmetric under `i_q → −i_q, ω → −ω`).
    pub fn signed_limit(&self, sign: f64, omega_mech: f64) -> f64 {
        let power = if omega_mech == 0.0 {
            f64::INFINITY
        } else {
            self.p_max / omega_mech.abs()
        };
        self.table_limit(sign * self.m.np * omega_mech).min(power)
    }

    /// Torque magnitude available in both directions at `omega_mech` (rad/s), N·m.
    pub fn max_torque(&self, omega_mech: f64) -> f64 {
        self.signed_limit(1.0, omega_mech)
            .min(self.signed_limit(-1.0, omega_mech))
    }

    /// Current reference for torque reference `t_ref` (N·m, finite) at measured mechanical
    /// speed `omega_mech` (rad/s). Returns the reference and the torque it was clamped to.
    pub fn reference(&self, t_ref: f64, omega_mech: f64) -> (Dq, f64) {
        let sign = if t_ref < 0.0 { -1.0 } else { 1.0 };
        let t = t_ref.abs().min(self.signed_limit(sign, omega_mech));
        let i = self.solve(t, sign * self.m.np * omega_mech);
        (
            Dq {
                d: i.d,
                q: sign * i.q,
            },
            sign * t,
        )
    }

    /// Steady-state voltage magnitude the nominal motor needs at `i` and `omega_mech`, V.
    pub fn steady_voltage_magnitude(&self, i: Dq, omega_mech: f64) -> f64 {
        libm::sqrt(self.v2(i.d, i.q, self.m.np * omega_mech))
    }

    /// The voltage the references may use, V (`voltage_headroom · v_dc/√3` less the dead-time
    /// error vector).
    pub fn voltage_budget(&self) -> f64 {
        self.v_lim
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::{PresetKind, load};

    fn generator(name: &str) -> (MotorParams, ReferenceGenerator) {
        let p: MotorParams = load(PresetKind::Motor, name).unwrap();
        let g = ReferenceGenerator::new(&p);
        (p, g)
    }

    #[test]
    fn reused_table_equals_a_fresh_one_and_changes_with_the_limits() {
        let (p, g) = generator("ac6-100kw-ipmsm");
        let again = ReferenceGenerator::new(&p);
        assert_eq!(g.table, again.table);
        let mut weaker = p.clone();
        weaker.v_dc *= 0.5;
        let w = ReferenceGenerator::new(&weaker);
        // Half the DC link: less torque at top speed, the same at standstill.
        assert!(w.max_torque(p.max_speed) < 0.8 * g.max_torque(p.max_speed));
        assert_eq!(w.max_torque(0.0), g.max_torque(0.0));
        let back = ReferenceGenerator::new(&p);
        assert_eq!(back.table, g.table);
    }

    #[test]
    fn mtpa_point_uses_least_current_of_a_scan() {
        let (p, g) = generator("ac6-100kw-ipmsm");
        for t in [20.0, 100.0, 200.0, 250.0] {
            let (i, tc) = g.reference(t, 0.0);
            assert_eq!(tc, t);
            assert!((p.nominal_torque(i.d, i.q) - t).abs() < 1e-9 * t);
            let mag = i.d.hypot(i.q);
            // Scan i_d in 0.1 A steps over [-i_max, 0]; no point needs less current.
            let best = (0..=5000)
                .map(|k| -0.1 * k as f64)
                .map(|id| id.hypot(g.iq_for(t, id)))
                .fold(f64::INFINITY, f64::min);
            assert!(mag <= best + 1e-9, "T={t}: |i|={mag} scan {best}");
            // and the scan's optimum is within its resolution of ours.
            assert!(best - mag < 1e-3, "T={t}: {best} vs {mag}");
        }
        // Hand check at the current limit (Python): i_d = -234.4 A, i_q = 441.6 A, 262.4 N·m.
        assert!((g.current_limited_torque() - 262.4).abs() < 0.1);
    }

    #[test]
    fn lab_motor_uses_id_zero() {
        let (p, g) = generator("lab-pmsm");
        let (i, _) = g.reference(0.05, 100.0);
        assert_eq!(i.d, 0.0);
        assert!((i.q - 0.05 / (1.5 * 4.0 * p.phi_m)).abs() < 1e-12);
    }

    #[test]
    fn limits_clamp_the_torque() {
        let (p, g) = generator("ac6-100kw-ipmsm");
        // t_max below base speed, both directions.
        assert_eq!(g.reference(400.0, 50.0).1, 250.0);
        assert_eq!(g.reference(-400.0, 50.0).1, -250.0);
        assert_eq!(g.max_torque(0.0), 250.0);
        // Power limit above base speed: never above p_max / ω.
        for w in [300.0, 400.0, 500.0, 600.0] {
            let t = g.max_torque(w);
            assert!(t * w <= p.p_max * (1.0 + 1e-12) && t > 0.0, "ω={w}: {t}");
            // The reference of the limit fits current and voltage.
            let (i, _) = g.reference(t, w);
            assert!(i.d.hypot(i.q) <= p.i_max * (1.0 + 1e-6));
            let v = g.steady_voltage_magnitude(i, w);
            assert!(v <= g.voltage_budget() * (1.0 + 1e-3), "ω={w}: {v}");
        }
        // Limit decreases with speed above base speed (292 rad/s at i_max, hand calculation).
        assert!(g.max_torque(250.0) == 250.0);
        assert!(g.max_torque(400.0) < g.max_torque(300.0));
    }

    #[test]
    fn field_weakening_point_sits_on_the_voltage_limit() {
        let (p, g) = generator("ac6-100kw-ipmsm");
        let w = 400.0;
        let t = 0.9 * g.max_torque(w);
        let (i, tc) = g.reference(t, w);
        assert_eq!(tc, t);
        assert!((p.nominal_torque(i.d, i.q) - t).abs() < 1e-6 * t);
        let v = g.steady_voltage_magnitude(i, w);
        assert!((v - g.voltage_budget()).abs() < 1e-6 * v, "{v}");
        // MTPA for this torque would need more voltage than allowed.
        let id0 = g.base_id(t);
        let v_mtpa = g.steady_voltage_magnitude(
            Dq {
                d: id0,
                q: g.iq_for(t, id0),
            },
            w,
        );
        assert!(v_mtpa > g.voltage_budget() && i.d < id0);
        // Zero torque at a speed where the magnet's EMF alone exceeds the budget: pure i_d.
        let w_hi = 1.1 * g.voltage_budget() / (4.0 * p.phi_m);
        let (i0, _) = g.reference(0.0, w_hi);
        assert!(i0.q == 0.0 && i0.d < 0.0);
        let v0 = g.steady_voltage_magnitude(i0, w_hi);
        assert!((v0 - g.voltage_budget()).abs() < 1e-6 * v0);
    }
}
