//! Longitudinal slips (eq. 6) and tire slip angles (eq. 7) of the four wheels, in the ISO 8855
//! vehicle frame (x forward, y left, yaw counter-clockwise). Arrays are FL, FR, RL, RR.
//!
//! Eq. (6) as printed uses `ω_wfl` in every line; each wheel's slip uses its own wheel speed
//! here (ERRATA). The moment arm `b` (the paper's `t_f`, `t_r`) is the half tread.
//!
//! Both equations divide by the wheel-centre speed `v_x ∓ b ψ̇`, which vanishes at standstill.
//! The divisor is regularised to `max(|v_c|, v_floor)` (`v_floor > 0`), so the results stay
//! finite at every speed; below `v_floor` they are no longer slips in the physical sense and the
//! diagnoser does not evaluate the residuals built on them (speed gate).

/// Longitudinal speeds of the four wheel centres, m/s: `v_x − b_f ψ̇`, `v_x + b_f ψ̇`,
/// `v_x − b_r ψ̇`, `v_x + b_r ψ̇` (left wheels lie at `y = +b`).
#[inline]
pub fn wheel_centre_speeds(vx: f64, yaw_rate: f64, half_tracks: [f64; 2]) -> [f64; 4] {
    let [bf, br] = half_tracks;
    [
        vx - bf * yaw_rate,
        vx + bf * yaw_rate,
        vx - br * yaw_rate,
        vx + br * yaw_rate,
    ]
}

/// Longitudinal speeds of the four wheel centres in each wheel's own frame, m/s: the front
/// wheels are steered by `δ`, so their rolling direction sees
/// `(v_x ∓ b_f ψ̇) cos δ + (v_y + l_f ψ̇) sin δ`; the rear ones `v_x ∓ b_r ψ̇`. Eq. (6) divides
/// by the vehicle-frame speed of [`wheel_centre_speeds`]; in a turn at `δ` = 0.03 rad the two
/// differ by `δ²/2 − α_f δ` ≈ 5e-4 of the speed, as much as the driving slip of a cruise, so the
/// wheel-frame speed is used for the front slips.
#[inline]
pub fn wheel_frame_speeds(
    vx: f64,
    vy: f64,
    yaw_rate: f64,
    steer: f64,
    lf: f64,
    half_tracks: [f64; 2],
) -> [f64; 4] {
    let [fl, fr, rl, rr] = wheel_centre_speeds(vx, yaw_rate, half_tracks);
    let (s, c) = (libm::sin(steer), libm::cos(steer));
    let lateral = (vy + lf * yaw_rate) * s;
    [fl * c + lateral, fr * c + lateral, rl, rr]
}

/// The regularised divisor `max(|v|, v_floor)`, m/s.
#[inline]
pub fn regularised_speed(v: f64, v_floor: f64) -> f64 {
    let a = libm::fabs(v);
    if a > v_floor { a } else { v_floor }
}

/// Eq. (6): `κ_i = (r ω_i − v_c,i) / max(|v_c,i|, v_floor)`, which is `r ω_i / v_c,i − 1` for a
/// forward-moving wheel above `v_floor`. `omega` in rad/s, `centre_speeds` from
/// [`wheel_centre_speeds`] in m/s, `r_eff` in m.
#[inline]
pub fn longitudinal_slips(
    r_eff: f64,
    omega: &[f64; 4],
    centre_speeds: &[f64; 4],
    v_floor: f64,
) -> [f64; 4] {
    let mut k = [0.0; 4];
    for ((k, w), vc) in k.iter_mut().zip(omega).zip(centre_speeds) {
        *k = (r_eff * w - vc) / regularised_speed(*vc, v_floor);
    }
    k
}

/// Eq. (7): slip angles, rad. Front: `δ − (v_y + l_f ψ̇)/(v_x ∓ b_f ψ̇)`; rear:
/// `−(v_y − l_r ψ̇)/(v_x ∓ b_r ψ̇)`, each divisor regularised as in [`regularised_speed`]
/// (the paper's small-angle form, the tangent of the velocity angle rather than its arctangent).
#[inline]
pub fn slip_angles(
    steer: f64,
    vy: f64,
    yaw_rate: f64,
    lf: f64,
    lr: f64,
    centre_speeds: &[f64; 4],
    v_floor: f64,
) -> [f64; 4] {
    let [cfl, cfr, crl, crr] = *centre_speeds;
    let front = vy + lf * yaw_rate;
    let rear = vy - lr * yaw_rate;
    [
        steer - front / regularised_speed(cfl, v_floor),
        steer - front / regularised_speed(cfr, v_floor),
        -rear / regularised_speed(crl, v_floor),
        -rear / regularised_speed(crr, v_floor),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn slips_match_hand_calculations() {
        // v_x = 10 m/s, yaw 0.5 rad/s, b = 0.8 m: centre speeds 9.6, 10.4, 9.6, 10.4.
        let vc = wheel_centre_speeds(10.0, 0.5, [0.8, 0.8]);
        assert_eq!(vc, [9.6, 10.4, 9.6, 10.4]);
        let omega = [31.0, 33.0, 30.0, 32.5];
        let k = longitudinal_slips(0.32, &omega, &vc, 1.0);
        assert_relative_eq!(k[0], 0.32 * 31.0 / 9.6 - 1.0, epsilon = 1e-12);
        assert_relative_eq!(k[1], 0.32 * 33.0 / 10.4 - 1.0, epsilon = 1e-12);
        assert_relative_eq!(k[2], 0.32 * 30.0 / 9.6 - 1.0, epsilon = 1e-12);
        assert_relative_eq!(k[3], 0.32 * 32.5 / 10.4 - 1.0, epsilon = 1e-12);
        let a = slip_angles(0.05, 0.2, 0.5, 1.4, 1.5, &vc, 1.0);
        assert_relative_eq!(a[0], 0.05 - (0.2 + 0.7) / 9.6, epsilon = 1e-12);
        assert_relative_eq!(a[1], 0.05 - (0.2 + 0.7) / 10.4, epsilon = 1e-12);
        assert_relative_eq!(a[2], -(0.2 - 0.75) / 9.6, epsilon = 1e-12);
        assert_relative_eq!(a[3], -(0.2 - 0.75) / 10.4, epsilon = 1e-12);
    }

    #[test]
    fn front_wheel_frame_speeds_include_the_steering_angle() {
        // δ = 0.1, v_y = 0.2, ψ̇ = 0.5, l_f = 1.4, b = 0.8: (10 ∓ 0.4) cos 0.1 + 0.9 sin 0.1.
        let v = wheel_frame_speeds(10.0, 0.2, 0.5, 0.1, 1.4, [0.8, 0.8]);
        let (s, c) = (0.1f64.sin(), 0.1f64.cos());
        assert_relative_eq!(v[0], 9.6 * c + 0.9 * s, epsilon = 1e-12);
        assert_relative_eq!(v[1], 10.4 * c + 0.9 * s, epsilon = 1e-12);
        assert_eq!([v[2], v[3]], [9.6, 10.4]);
        assert_eq!(
            wheel_frame_speeds(10.0, 0.2, 0.5, 0.0, 1.4, [0.8, 0.8]),
            wheel_centre_speeds(10.0, 0.5, [0.8, 0.8])
        );
    }

    #[test]
    fn standstill_gives_finite_slips() {
        let vc = wheel_centre_speeds(0.0, 0.0, [0.8, 0.8]);
        let k = longitudinal_slips(0.32, &[0.0, 1.0, 0.0, 0.0], &vc, 1.5);
        assert!(k.iter().all(|x| x.is_finite()));
        assert_relative_eq!(k[1], 0.32 / 1.5, epsilon = 1e-12);
        let a = slip_angles(0.1, 0.0, 0.0, 1.4, 1.5, &vc, 1.5);
        assert!(a.iter().all(|x| x.is_finite()));
    }
}
