//! Pacejka 2002 (MF 5.2) Magic Formula tire forces, steady state, without camber, turn slip or
//! shifts: Pacejka, *Tire and Vehicle Dynamics*, 3rd ed. (2012), sec. 4.3.2. The subset used here is
//! written out on each function.
//!
//! Slip definitions (wheel frame, `V_cx`, `V_cy` the contact-centre velocity, `Ω` the spin
//! speed, `r` the effective rolling radius):
//! - longitudinal slip `κ = (Ω r - V_cx) / |V_cx|`, positive when driving;
//! - slip angle `α = -V_cy / |V_cx|` (the tangent of the geometric slip angle, Pacejka's `α*`),
//!   positive when the force it makes points to the left (`F_y = +K_y α` near zero).
//!
//! Road friction: `mu` is the peak longitudinal friction coefficient of the road at the tire's
//! nominal load. The coefficients describe the tire on the reference surface on which it was
//! measured (peak `p_Dx1`); both peak factors are scaled by `λ_μ = mu / p_Dx1` (Pacejka's
//! `λ_μx = λ_μy`, sec. 4.3.2), the slip stiffnesses are not (as in MF 5.2), so a slippery road
//! saturates earlier with the same initial slope.

use super::params::VehicleParams;

/// Magic Formula coefficients of one tire (the same tire at all four corners).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagicFormula {
    fz0: f64,
    pcx1: f64,
    pdx1: f64,
    pdx2: f64,
    pex1: f64,
    pex2: f64,
    pex3: f64,
    pkx1: f64,
    pkx2: f64,
    pkx3: f64,
    pcy1: f64,
    pdy1: f64,
    pdy2: f64,
    pey1: f64,
    pey2: f64,
    pky1: f64,
    pky2: f64,
    rbx1: f64,
    rbx2: f64,
    rcx1: f64,
    rby1: f64,
    rby2: f64,
    rcy1: f64,
}

/// The pure-slip curves of one tire at one load and road friction: `y = D sin(C atan(B x -
/// E (B x - atan(B x))))` for each direction, with the slip stiffness `K = B C D`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadedTire {
    /// Longitudinal `B_x`, `C_x`, `D_x` (N), `E_x`.
    pub bx: f64,
    /// Longitudinal shape factor `C_x`.
    pub cx: f64,
    /// Longitudinal peak force `D_x` (N).
    pub dx: f64,
    /// Longitudinal curvature `E_x`.
    pub ex: f64,
    /// Slip stiffness `K_x = dF_x/dκ` at `κ = 0` (N).
    pub kx: f64,
    /// Lateral `B_y`.
    pub by: f64,
    /// Lateral shape factor `C_y`.
    pub cy: f64,
    /// Lateral peak force `D_y` (N).
    pub dy: f64,
    /// Lateral curvature `E_y`.
    pub ey: f64,
    /// Cornering stiffness `K_y = dF_y/dα` at `α = 0` (N/rad).
    pub ky: f64,
}

/// `D sin(C atan(B x - E (B x - atan(B x))))`, the Magic Formula.
#[inline]
fn magic(b: f64, c: f64, d: f64, e: f64, x: f64) -> f64 {
    let bx = b * x;
    d * (c * (bx - e * (bx - bx.atan())).atan()).sin()
}

/// `cos(C atan(B x))`, the combined-slip weighting of MF 5.2 without shift and curvature,
/// held at zero where a shape factor above 1 would turn it negative at extreme slip.
#[inline]
fn weight(b: f64, c: f64, x: f64) -> f64 {
    (c * (b * x).atan()).cos().max(0.0)
}

impl MagicFormula {
    /// The tire of a vehicle parameter set.
    pub fn from_params(p: &VehicleParams) -> MagicFormula {
        MagicFormula {
            fz0: p.tire_fz0,
            pcx1: p.tire_pcx1,
            pdx1: p.tire_pdx1,
            pdx2: p.tire_pdx2,
            pex1: p.tire_pex1,
            pex2: p.tire_pex2,
            pex3: p.tire_pex3,
            pkx1: p.tire_pkx1,
            pkx2: p.tire_pkx2,
            pkx3: p.tire_pkx3,
            pcy1: p.tire_pcy1,
            pdy1: p.tire_pdy1,
            pdy2: p.tire_pdy2,
            pey1: p.tire_pey1,
            pey2: p.tire_pey2,
            pky1: p.tire_pky1,
            pky2: p.tire_pky2,
            rbx1: p.tire_rbx1,
            rbx2: p.tire_rbx2,
            rcx1: p.tire_rcx1,
            rby1: p.tire_rby1,
            rby2: p.tire_rby2,
            rcy1: p.tire_rcy1,
        }
    }

    /// Nominal load `F_z0` (N).
    #[inline]
    pub fn nominal_load(&self) -> f64 {
        self.fz0
    }

    /// Slip stiffness `K_x = F_z (p_Kx1 + p_Kx2 df_z) exp(p_Kx3 df_z)` (N per unit slip), with
    /// `df_z = (F_z - F_z0)/F_z0`. Zero for `F_z <= 0`.
    pub fn slip_stiffness(&self, fz: f64) -> f64 {
        if fz <= 0.0 {
            return 0.0;
        }
        let dfz = (fz - self.fz0) / self.fz0;
        (fz * (self.pkx1 + self.pkx2 * dfz) * (self.pkx3 * dfz).exp()).max(0.0)
    }

    /// Cornering stiffness `K_y = p_Ky1 F_z0 sin(2 atan(F_z/(p_Ky2 F_z0)))` (N/rad) (MF 5.2 without camber), evaluated as `2u/(1+u²)`. Zero for `F_z <= 0`.
    pub fn cornering_stiffness(&self, fz: f64) -> f64 {
        if fz <= 0.0 {
            return 0.0;
        }
        let u = fz / (self.pky2 * self.fz0);
        self.pky1 * self.fz0 * 2.0 * u / (1.0 + u * u)
    }

    /// Both pure-slip curves at load `fz` (N) on a road of peak friction `mu`.
    pub fn at_load(&self, fz: f64, mu: f64) -> LoadedTire {
        if fz <= 0.0 || mu <= 0.0 || !fz.is_finite() || !mu.is_finite() {
            return LoadedTire::default();
        }
        let dfz = (fz - self.fz0) / self.fz0;
        let lambda = mu / self.pdx1;
        let dx = lambda * (self.pdx1 + self.pdx2 * dfz).max(0.0) * fz;
        let dy = lambda * (self.pdy1 + self.pdy2 * dfz).max(0.0) * fz;
        let kx = self.slip_stiffness(fz);
        let ky = self.cornering_stiffness(fz);
        let (cx, cy) = (self.pcx1, self.pcy1);
        let ex = (self.pex1 + self.pex2 * dfz + self.pex3 * dfz * dfz).min(1.0);
        let ey = (self.pey1 + self.pey2 * dfz).min(1.0);
        let b = |k: f64, c: f64, d: f64| if d > 0.0 { k / (c * d) } else { 0.0 };
        LoadedTire {
            bx: b(kx, cx, dx),
            cx,
            dx,
            ex,
            kx,
            by: b(ky, cy, dy),
            cy,
            dy,
            ey,
            ky,
        }
    }

    /// Pure longitudinal force `F_x0(κ)` (N):
    /// `D_x = λ_μ (p_Dx1 + p_Dx2 df_z) F_z`, `C_x = p_Cx1`,
    /// `E_x = p_Ex1 + p_Ex2 df_z + p_Ex3 df_z²` (≤ 1), `B_x = K_x/(C_x D_x)`.
    pub fn fx_pure(&self, kappa: f64, fz: f64, mu: f64) -> f64 {
        let t = self.at_load(fz, mu);
        magic(t.bx, t.cx, t.dx, t.ex, kappa)
    }

    /// Pure lateral force `F_y0(α)` (N), without camber:
    /// `D_y = λ_μ (p_Dy1 + p_Dy2 df_z) F_z`, `C_y = p_Cy1`, `E_y = p_Ey1 + p_Ey2 df_z` (≤ 1),
    /// `B_y = K_y/(C_y D_y)`.
    pub fn fy_pure(&self, alpha: f64, fz: f64, mu: f64) -> f64 {
        let t = self.at_load(fz, mu);
        magic(t.by, t.cy, t.dy, t.ey, alpha)
    }

    /// Combined-slip weighting of `F_x`, `G_xα = cos(r_Cx1 atan(B_xα α))` with
    /// `B_xα = r_Bx1 cos(atan(r_Bx2 κ))`, MF 5.2 without shift and curvature; 1 at `α = 0`, clamped at 0.
    pub fn g_xa(&self, kappa: f64, alpha: f64) -> f64 {
        let rb = self.rbx2 * kappa;
        weight(self.rbx1 / (1.0 + rb * rb).sqrt(), self.rcx1, alpha)
    }

    /// Combined-slip weighting of `F_y`, `G_yκ = cos(r_Cy1 atan(B_yκ κ))` with
    /// `B_yκ = r_By1 cos(atan(r_By2 α))`, MF 5.2 without shift, curvature and the κ-induced side force `S_Vyκ`; 1 at `κ = 0`, clamped at 0.
    pub fn g_yk(&self, kappa: f64, alpha: f64) -> f64 {
        let rb = self.rby2 * alpha;
        weight(self.rby1 / (1.0 + rb * rb).sqrt(), self.rcy1, kappa)
    }

    /// Combined-slip forces `(F_x, F_y) = (G_xα F_x0(κ), G_yκ F_y0(α))` (N) at a load already
    /// evaluated with [`MagicFormula::at_load`].
    #[inline]
    pub fn combined_loaded(&self, t: &LoadedTire, kappa: f64, alpha: f64) -> (f64, f64) {
        let fx0 = if kappa == 0.0 {
            0.0
        } else {
            magic(t.bx, t.cx, t.dx, t.ex, kappa)
        };
        if alpha == 0.0 {
            return (fx0, 0.0);
        }
        let fy0 = magic(t.by, t.cy, t.dy, t.ey, alpha);
        if kappa == 0.0 {
            return (0.0, fy0);
        }
        (fx0 * self.g_xa(kappa, alpha), fy0 * self.g_yk(kappa, alpha))
    }

    /// Combined-slip forces `(F_x, F_y)` (N) at slip `kappa`, slip angle `alpha`, load `fz`
    /// (N) and road friction `mu`.
    pub fn combined(&self, kappa: f64, alpha: f64, fz: f64, mu: f64) -> (f64, f64) {
        self.combined_loaded(&self.at_load(fz, mu), kappa, alpha)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::{self, PresetKind};

    fn tire() -> MagicFormula {
        let p: VehicleParams = preset::load(PresetKind::Vehicle, "e-class-sedan").unwrap();
        p.tire()
    }

    /// Central difference, step small against the curve's scale (1/B ~ 0.05).
    fn slope(f: impl Fn(f64) -> f64) -> f64 {
        let h = 1e-6;
        (f(h) - f(-h)) / (2.0 * h)
    }

    #[test]
    fn initial_slopes_are_the_stiffnesses() {
        let t = tire();
        for fz in [2000.0, 4000.0, 4500.0, 7000.0] {
            for mu in [1.0, 0.3] {
                let kx = slope(|k| t.fx_pure(k, fz, mu));
                let ky = slope(|a| t.fy_pure(a, fz, mu));
                assert!((kx / t.slip_stiffness(fz) - 1.0).abs() < 1e-6, "{fz} {mu}");
                assert!(
                    (ky / t.cornering_stiffness(fz) - 1.0).abs() < 1e-6,
                    "{fz} {mu}"
                );
            }
        }
        // Table A3.1 at nominal load: K_x = p_Kx1 F_z0, K_y = p_Ky1 F_z0 sin(2 atan(1/p_Ky2)).
        let fz0 = t.nominal_load();
        assert!((t.slip_stiffness(fz0) - t.pkx1 * fz0).abs() < 1e-9);
        let ky = t.pky1 * fz0 * (2.0 * (1.0 / t.pky2).atan()).sin();
        assert!((t.cornering_stiffness(fz0) - ky).abs() < 1e-6);
    }

    #[test]
    fn peaks_are_mu_times_d() {
        let t = tire();
        let fz0 = t.nominal_load();
        for mu in [1.0, 0.6, 0.3] {
            let peak_x = (0..4000)
                .map(|i| t.fx_pure(i as f64 * 2.5e-4, fz0, mu))
                .fold(0.0, f64::max);
            // At nominal load the longitudinal peak is mu F_z0 by the definition of mu.
            assert!((peak_x / (mu * fz0) - 1.0).abs() < 1e-4, "{mu}: {peak_x}");
            let peak_y = (0..4000)
                .map(|i| t.fy_pure(i as f64 * 2.5e-4, fz0, mu))
                .fold(0.0, f64::max);
            let dy = mu / t.pdx1 * t.pdy1 * fz0;
            assert!((peak_y / dy - 1.0).abs() < 1e-4, "{mu}: {peak_y}");
        }
        // Load sensitivity: friction coefficient falls with load (p_Dx2 < 0).
        let mu_at = |fz: f64| {
            (0..4000)
                .map(|i| t.fx_pure(i as f64 * 2.5e-4, fz, 1.0))
                .fold(0.0, f64::max)
                / fz
        };
        assert!(mu_at(6000.0) < mu_at(3000.0));
    }

    #[test]
    fn forces_are_odd_and_vanish_without_load_or_friction() {
        let t = tire();
        for s in [0.01, 0.1, 0.5] {
            assert_eq!(t.fx_pure(-s, 4000.0, 1.0), -t.fx_pure(s, 4000.0, 1.0));
            assert_eq!(t.fy_pure(-s, 4000.0, 1.0), -t.fy_pure(s, 4000.0, 1.0));
        }
        assert_eq!(t.combined(0.1, 0.05, 0.0, 1.0), (0.0, 0.0));
        assert_eq!(t.combined(0.1, 0.05, 4000.0, 0.0), (0.0, 0.0));
        assert_eq!(t.combined(0.1, 0.05, -10.0, 1.0), (0.0, 0.0));
    }

    #[test]
    fn combined_slip_trades_one_force_for_the_other() {
        let t = tire();
        let fz = 4500.0;
        let mut last = f64::INFINITY;
        for alpha in [0.0, 0.02, 0.05, 0.1, 0.2] {
            let (fx, _) = t.combined(0.05, alpha, fz, 1.0);
            assert!(fx < last, "F_x must fall as α grows: {alpha} {fx}");
            last = fx;
        }
        assert_eq!(t.combined(0.05, 0.0, fz, 1.0).0, t.fx_pure(0.05, fz, 1.0));
        let mut last = f64::INFINITY;
        for kappa in [0.0, 0.02, 0.05, 0.1, 0.3] {
            let (_, fy) = t.combined(kappa, 0.05, fz, 1.0);
            assert!(fy < last, "F_y must fall as κ grows: {kappa} {fy}");
            last = fy;
        }
        // The resultant stays within the friction ellipse's larger axis.
        for (k, a) in [(0.1, 0.1), (0.3, 0.2), (1.0, 0.5)] {
            let (fx, fy) = t.combined(k, a, fz, 1.0);
            assert!(fx.hypot(fy) <= 1.01 * t.at_load(fz, 1.0).dx, "{k} {a}");
        }
    }
}
