//! Wheel loads: static weight plus longitudinal and lateral load transfer through the
//! suspension, with the sprung mass lagging in pitch and roll.
//!
//! Load transfer has three paths (Milliken & Milliken, *Race Car Vehicle Dynamics*, ch. 18;
//! Gillespie, *Fundamentals of Vehicle Dynamics*, ch. 8):
//! - the unsprung masses (CG at wheel-centre height `r`) transfer load at once:
//!   `4 m_u r a_x / L` between the axles, `2 m_u r a_y / t` across each axle;
//! - the sprung mass's lateral force is carried through the roll centres at once (geometric
//!   transfer): `m_s,axle a_y h_rc / t` per axle, `m_s,axle` its share by position;
//! - the rest goes through springs and dampers (elastic transfer): the roll moment
//!   `m_s a_y (h_s - h_ra)` (`h_ra` the roll-axis height under the sprung CG), split between the
//!   axles by `roll_stiffness_front_share`, and the pitch moment `h_s (m_s a_x + F_drag)` (drag
//!   acting on the body at its CG height; no anti-dive/anti-squat geometry).
//!
//! Each elastic path is a sprung-mass mode `I θ'' + C θ' + K θ = M(t)`. What reaches the road is
//! the suspension force `K θ + C θ'`; with `q = K θ` (N·m) the mode reads
//! `q'' + 2ζω q' + ω² q = ω² M` and transfers `q + (2ζ/ω) q'`, so only the natural frequency and
//! damping ratio are needed. In steady state the three paths sum to `m h a_x / L` and `m h a_y`,
//! and the four loads always sum to `m g` (no heave; a lifted wheel is held at zero load).

use super::params::VehicleParams;

/// One sprung-mass mode driven by a moment, in the normalised form of the module doc.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Mode {
    omega2: f64,
    two_zeta_omega: f64,
    lead: f64,
    q: f64,
    q_dot: f64,
}

impl Mode {
    fn new(frequency_hz: f64, damping_ratio: f64) -> Mode {
        let omega = 2.0 * core::f64::consts::PI * frequency_hz;
        Mode {
            omega2: omega * omega,
            two_zeta_omega: 2.0 * damping_ratio * omega,
            lead: 2.0 * damping_ratio / omega,
            q: 0.0,
            q_dot: 0.0,
        }
    }

    /// Moment the springs and dampers pass to the road (N·m).
    #[inline]
    fn transmitted(&self) -> f64 {
        self.q + self.lead * self.q_dot
    }

    /// Semi-implicit (symplectic) Euler step towards `target` (N·m).
    #[inline]
    fn advance(&mut self, h: f64, target: f64) {
        self.q_dot += h * (self.omega2 * (target - self.q) - self.two_zeta_omega * self.q_dot);
        self.q += h * self.q_dot;
    }

    /// Fastest rate of the mode (1/s), for the step-size bound.
    fn rate(&self) -> f64 {
        self.omega2.sqrt() + self.two_zeta_omega
    }
}

/// Wheel-load model of one vehicle, with its pitch and roll states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadTransfer {
    static_loads: [f64; 4],
    wheelbase: f64,
    track_front: f64,
    track_rear: f64,
    /// `4 m_u r` (kg·m).
    unsprung_long: f64,
    /// `2 m_u r + m_s,f h_rcf` (kg·m): instantaneous roll moment of the front axle per m/s².
    direct_lat_front: f64,
    /// `2 m_u r + m_s,r h_rcr` (kg·m).
    direct_lat_rear: f64,
    /// `m_s (h_s - h_ra)` (kg·m).
    roll_arm: f64,
    /// `m_s h_s` (kg·m).
    pitch_arm: f64,
    /// `h_s` (m).
    sprung_cg_height: f64,
    front_share: f64,
    pitch: Mode,
    roll: Mode,
}

impl LoadTransfer {
    /// At static equilibrium (no transfer, suspension at rest).
    pub fn new(p: &VehicleParams) -> LoadTransfer {
        let ms = p.sprung_mass();
        let hs = p.sprung_cg_height();
        let l = p.wheelbase();
        let (a_s, b_s) = (p.sprung_cg_to_front(), p.sprung_cg_to_rear());
        let ms_front = ms * b_s / l;
        let ms_rear = ms * a_s / l;
        let roll_axis = p.roll_centre_height_front
            + (p.roll_centre_height_rear - p.roll_centre_height_front) * a_s / l;
        let unsprung_axle = 2.0 * p.unsprung_mass * p.wheel_radius;
        LoadTransfer {
            static_loads: p.static_wheel_loads(),
            wheelbase: l,
            track_front: p.track_front,
            track_rear: p.track_rear,
            unsprung_long: 2.0 * unsprung_axle,
            direct_lat_front: unsprung_axle + ms_front * p.roll_centre_height_front,
            direct_lat_rear: unsprung_axle + ms_rear * p.roll_centre_height_rear,
            roll_arm: ms * (hs - roll_axis),
            pitch_arm: ms * hs,
            sprung_cg_height: hs,
            front_share: p.roll_stiffness_front_share,
            pitch: Mode::new(p.pitch_frequency, p.pitch_damping_ratio),
            roll: Mode::new(p.roll_frequency, p.roll_damping_ratio),
        }
    }

    /// Wheel loads (N), FL, FR, RL, RR, at body accelerations `ax`, `ay` (m/s², IMU sense).
    #[inline]
    pub fn loads(&self, ax: f64, ay: f64) -> [f64; 4] {
        let long = (self.pitch.transmitted() + self.unsprung_long * ax) / self.wheelbase;
        let roll = self.roll.transmitted();
        let lat_f = (self.front_share * roll + self.direct_lat_front * ay) / self.track_front;
        let lat_r = ((1.0 - self.front_share) * roll + self.direct_lat_rear * ay) / self.track_rear;
        let s = &self.static_loads;
        [
            (s[0] - 0.5 * long - lat_f).max(0.0),
            (s[1] - 0.5 * long + lat_f).max(0.0),
            (s[2] + 0.5 * long - lat_r).max(0.0),
            (s[3] + 0.5 * long + lat_r).max(0.0),
        ]
    }

    /// Advances pitch and roll by `h` (s) under `ax`, `ay` (m/s²) and the aerodynamic drag
    /// `drag` (N, positive rearward on a car moving forward).
    #[inline]
    pub fn advance(&mut self, h: f64, ax: f64, ay: f64, drag: f64) {
        self.pitch
            .advance(h, self.pitch_arm * ax + drag * self.sprung_cg_height);
        self.roll.advance(h, self.roll_arm * ay);
    }

    /// The largest rate (1/s) of the suspension modes, for the step-size bound.
    pub fn max_rate(&self) -> f64 {
        self.pitch.rate().max(self.roll.rate())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::{self, PresetKind};
    use crate::vehicle::params::GRAVITY;

    fn params() -> VehicleParams {
        preset::load(PresetKind::Vehicle, "e-class-sedan").unwrap()
    }

    fn settle(lt: &mut LoadTransfer, ax: f64, ay: f64, drag: f64) {
        for _ in 0..20_000 {
            lt.advance(5e-4, ax, ay, drag);
        }
    }

    #[test]
    fn steady_transfer_is_the_rigid_body_moment() {
        let p = params();
        let mut lt = LoadTransfer::new(&p);
        let (ax, ay, drag) = (2.0, 3.0, 100.0);
        settle(&mut lt, ax, ay, drag);
        let fz = lt.loads(ax, ay);
        let s = p.static_wheel_loads();
        let rear_gain = fz[2] + fz[3] - s[2] - s[3];
        let expected = (p.mass * p.cg_height * ax + drag * p.sprung_cg_height()) / p.wheelbase();
        assert!(
            (rear_gain / expected - 1.0).abs() < 1e-6,
            "{rear_gain} {expected}"
        );
        // Lateral: sum over axles of transfer * track = m h ay.
        let roll = (fz[1] - fz[0] - (s[1] - s[0])) * 0.5 * p.track_front
            + (fz[3] - fz[2] - (s[3] - s[2])) * 0.5 * p.track_rear;
        assert!((roll / (p.mass * p.cg_height * ay) - 1.0).abs() < 1e-6);
        let sum: f64 = fz.iter().sum();
        assert!((sum - p.mass * GRAVITY).abs() < 1e-6);
    }

    #[test]
    fn sprung_share_lags_unsprung_share_does_not() {
        let p = params();
        let lt = LoadTransfer::new(&p);
        // A step in ax: at the first instant only the unsprung masses transfer load.
        let fz = lt.loads(2.0, 0.0);
        let s = p.static_wheel_loads();
        let instant = fz[2] + fz[3] - s[2] - s[3];
        let unsprung = 4.0 * p.unsprung_mass * p.wheel_radius * 2.0 / p.wheelbase();
        assert!((instant - unsprung).abs() < 1e-9);
    }

    #[test]
    fn pitch_mode_rings_at_its_natural_frequency() {
        // Step response of an underdamped mode: first peak at t = π/ω_d, overshoot
        // exp(-ζπ/sqrt(1-ζ²)) of the step (of the spring part q).
        let p = params();
        let mut m = Mode::new(p.pitch_frequency, p.pitch_damping_ratio);
        let h = 1e-5;
        let (mut t, mut peak, mut t_peak) = (0.0, 0.0, 0.0);
        while t < 1.0 / p.pitch_frequency {
            m.advance(h, 1.0);
            t += h;
            if m.q > peak {
                peak = m.q;
                t_peak = t;
            }
        }
        let z = p.pitch_damping_ratio;
        let wd = 2.0 * core::f64::consts::PI * p.pitch_frequency * (1.0 - z * z).sqrt();
        assert!(
            (t_peak * wd / core::f64::consts::PI - 1.0).abs() < 2e-3,
            "{t_peak}"
        );
        let overshoot = (-z * core::f64::consts::PI / (1.0 - z * z).sqrt()).exp();
        assert!((peak - 1.0 - overshoot).abs() < 2e-3, "{peak}");
    }
}
