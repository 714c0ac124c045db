"""Vehicle recordings from CommonRoad's multi-body model (commonroad-vehicle-models 3.0.2,
`vehicle_dynamics_mb`), vehicles 1 (Ford Escort) and 3 (VW Vanagon) only: vehicle 2 (BMW 320i)
is reserved for acceptance tests and is never run here.

In-wheel drive: the stock acceleration input stays 0 (engine and brake torques 0) and each
wheel's drive torque enters its spin equation, I_y_w domega/dt = T - R_w F_x: T_i / I_y_w is added
to derivatives 23-26 and the stock clamp against negative wheel spin re-applied
(FOREIGN-PLANTS.md). A torque fault delivers (1 - loss) T while the command T is logged.

Our own simple controllers drive it: a PI speed controller with feed-forward giving four equal
torque commands, and a steering servo (CommonRoad's input is the steering rate).

The model is SAE J670 (y right, z down); the logs are ISO 8855 (y left, z up): yaw rate,
steering angle and lateral acceleration change sign. a_x = dv_x/dt - r v_y, a_y = dv_y/dt + r v_x
of the sprung mass, as a level-mounted IMU at the centre of gravity measures them (no gravity
component from roll: a roll-compensated sensor cluster).
"""

import math

import numpy as np

from recording import apply_fault, quantise

DT = 1e-3  # s, log and control period (1 kHz)
SUBSTEPS = 2  # RK4 steps per control period (0.5 ms)
SETTLE = 2.0  # s simulated before the log starts (the model's initial state is not at rest
# in its suspension: a moving start)
GRAVITY_CR = 9.81  # the model's own g


def params(vehicle, stock_tyre=False):
    if vehicle == 1:
        from vehiclemodels.parameters_vehicle1 import parameters_vehicle1 as f
    elif vehicle == 3:
        from vehiclemodels.parameters_vehicle3 import parameters_vehicle3 as f
    else:
        raise ValueError("only CommonRoad vehicles 1 and 3 are used (2 is reserved for acceptance)")
    p = f()
    if not stock_tyre:
        # The stock lateral formula's camber terms jump when the camber crosses 0 and make a
        # torque-free car oscillate near 1.6 Hz (FOREIGN-PLANTS.md). One stock case is kept.
        p.tire.p_vy1 = 0.0
        p.tire.p_hy1 = 0.0
    return p


NAMES = {1: "Ford Escort (CommonRoad vehicle 1)", 3: "VW Vanagon (CommonRoad vehicle 3)"}


def describe(vehicle):
    """The diagnoser's model of the car from its CommonRoad parameter set, as an engineer
    writes it from a data sheet: (key, value, where it comes from). Nothing here is fitted to
    a residual."""
    p = params(vehicle)  # the data-sheet tyre (stock coefficients) for the tyre numbers
    stock = params(vehicle, stock_tyre=True)
    t = stock.tire
    l = p.a + p.b
    g = GRAVITY_CR
    fz_f = p.m * g * p.b / l / 2.0  # static load per front wheel
    fz_r = p.m * g * p.a / l / 2.0
    k_phi_f = p.K_sf * p.T_f**2 / 2.0 - p.K_tsf
    k_phi_r = p.K_sr * p.T_r**2 / 2.0 - p.K_tsr
    share = k_phi_f / (k_phi_f + k_phi_r)
    mu_x, slope_x = t.p_dx1, t.p_kx1
    mu_y, slope_y = t.p_dy1, abs(t.p_ky1)
    v = [
        ("mass", p.m, "p.m, total mass"),
        ("sprung_mass", p.m_s, "p.m_s"),
        ("lf", p.a, "p.a, CG to front axle"),
        ("lr", p.b, "p.b, CG to rear axle"),
        ("track_f", p.T_f, "p.T_f"),
        ("track_r", p.T_r, "p.T_r"),
        ("h_s", p.h_s, "p.h_s, sprung-mass CG height (longitudinal load transfer acts there)"),
        ("i_z", p.I_z, "p.I_z"),
        ("r_eff", p.R_w, "p.R_w, the model's wheel radius (slip 1 - R_w omega / u)"),
        ("i_w", p.I_y_w, "p.I_y_w, wheel spin inertia (the in-wheel rotor is inside this number)"),
        ("k_x", mu_x, "tanh tyre k_x = Magic Formula peak D_x/F_z = p_dx1 (load-independent here)"),
        ("eps_x", slope_x / mu_x, "tanh tyre eps_x = slip stiffness per load p_kx1 / peak p_dx1 (slope at 0 matched)"),
        ("eps_x_load", 0.0, "the model's K_x/F_z = p_kx1 does not depend on load"),
        ("k_y", mu_y, "tanh tyre k_y = lateral peak D_y/F_z = p_dy1"),
        ("eps_y", slope_y / mu_y, "tanh tyre eps_y = |p_ky1| / p_dy1 (cornering stiffness per load / peak)"),
        ("c_alpha_f", 2 * slope_y * fz_f, "2 |p_ky1| F_z,front static, F_z = m g b / (2 l)"),
        ("c_alpha_r", 2 * slope_y * fz_r, "2 |p_ky1| F_z,rear static, F_z = m g a / (2 l)"),
        ("k_f", share, f"front roll-stiffness share: K_sf T_f^2/2 - K_tsf = {k_phi_f:.0f} N m/rad against rear {k_phi_r:.0f}"),
        ("k_r", 1.0 - share, "1 - k_f"),
        ("g", g, "the model's gravity constant"),
        ("f_roll", 0.0, "the model has no rolling resistance"),
        ("f_roll_speed", 0.0, "the model has no rolling resistance"),
        ("aero_drag", 0.0, "the model has no aerodynamic drag"),
        ("drive_friction", 0.0, "the drive torque enters the spin equation without friction"),
        ("compliance_steer_f", 0.0, "the model's steering is rigid"),
    ]
    return v


def vehicle_meta(name, vehicle, comment, stock_tyre):
    """meta.toml of a vehicle recording: [vehicle] overrides where the preset has the quantity
    (for the plots and anything else read from the preset), and the diagnoser's model set in
    full under [diagnosis] model.*, each number with its source."""
    p = params(vehicle)
    lines = [
        f"# Recording {name}: {comment}",
        f"# Plant: {NAMES[vehicle]}, commonroad-vehicle-models 3.0.2 multi-body model, in-wheel torques on the spin equations.",
        "# Written by scripts/foreign (issue 12). Vehicle-only recording: no motor logs.",
        'kind = "vehicle"',
        f'scenario = "{name}"',
        "",
        "[vehicle]",
        'preset = "e-class-sedan"',
        "# Overrides from the CommonRoad parameter set (names of `wheeldiag presets`):",
        f"mass = {p.m!r}  # p.m",
        f"unsprung_mass = {p.m_uf!r}  # p.m_uf, per corner",
        f"lf = {p.a!r}  # p.a",
        f"lr = {p.b!r}  # p.b",
        f"track_front = {p.T_f!r}  # p.T_f",
        f"track_rear = {p.T_r!r}  # p.T_r",
        f"cg_height = {p.h_cg!r}  # p.h_cg",
        f"yaw_inertia = {p.I_z!r}  # p.I_z",
        f"wheel_radius = {p.R_w!r}  # p.R_w",
        f"wheel_inertia = {p.I_y_w!r}  # p.I_y_w",
        "drag_coefficient = 0.0  # the model has no aerodynamic drag",
        "rolling_resistance = 0.0  # the model has no rolling resistance",
        "rolling_resistance_speed = 0.0",
        "compliance_steer_front = 0.0  # rigid steering",
        "",
        "[motor]",
        "# The in-wheel drives' rating (torque limits); no motor logs are recorded.",
        'preset = "ac6-100kw-ipmsm"',
        "",
        "[diagnosis]",
        "# The diagnoser's vehicle model, from the CommonRoad data (never fitted to residuals).",
    ]
    if stock_tyre:
        lines.append(
            "# The plant runs the stock tyre here (camber terms p_vy1, p_hy1 on): a disturbance test."
        )
    for key, value, src in describe(vehicle):
        lines.append(f'"model.{key}" = {float(value)!r}  # {src}')
    lines += [
        "",
        "[rates]",
        "motor_control = 20000.0",
        "vehicle = 1000.0",
        "gps = 10.0",
        "",
    ]
    return "\n".join(lines)


def derivatives(x, u, p, torques):
    from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb

    xx = list(x)
    f = vehicle_dynamics_mb(xx, u, p)
    for i in range(4):
        f[23 + i] += torques[i] / p.I_y_w
        if xx[23 + i] <= 0.0 and f[23 + i] < 0.0:
            f[23 + i] = 0.0
    return np.asarray(f)


def simulate(vehicle, man, duration, torque_faults=(), stock_tyre=False):
    """Runs a manoeuvre; returns the true signals at 1 kHz (ISO signs) and the commands.

    man: dict with v0 (m/s), speed (table [[t, m/s], ...] in log time), steer (function of log
    time, ISO rad).
    """
    from vehiclemodels.init_mb import init_mb

    p = params(vehicle, stock_tyre)
    v0 = man["v0"]
    x = np.asarray(init_mb([0.0, 0.0, 0.0, v0, 0.0, 0.0, 0.0], p), float)
    n_settle = int(round(SETTLE / DT))
    n = int(round(duration / DT))
    tt, vv = zip(*man["speed"])

    def v_ref(t):
        return float(np.interp(t, tt, vv)) if t >= 0 else v0

    def a_ref(t):
        h = 1e-3
        return (v_ref(t + h) - v_ref(t - h)) / (2 * h) if t >= 0 else 0.0

    kp, ki = 1.5, 0.5  # 1/s, 1/s^2: PI speed controller on the acceleration demand
    k_servo = 30.0  # 1/s: steering servo, about 5 Hz
    t_max = 250.0  # N m, the in-wheel drives' limit (preset ac6-100kw-ipmsm)
    integ = 0.0
    rows = np.zeros((n, 19))
    h = DT / SUBSTEPS
    for k in range(-n_settle, n):
        t = k * DT
        vx = x[3]
        err = v_ref(t) - vx
        a_cmd = a_ref(t) + kp * err + ki * integ
        integ += err * DT
        cmd = float(np.clip(p.m * a_cmd * p.R_w / 4.0, -t_max, t_max))
        cmds = [cmd] * 4
        delivered = list(cmds)
        for f in torque_faults:
            if f["start"] <= t <= f.get("end", math.inf):
                w = ["fl", "fr", "rl", "rr"].index(f["target"].split(".")[1])
                delivered[w] = cmds[w] * f["value"]
        delta_ref_sae = -(man["steer"](t) if t >= 0 else 0.0)
        rate = float(np.clip(k_servo * (delta_ref_sae - x[2]), p.steering.v_min, p.steering.v_max))
        u = [rate, 0.0]
        for sub in range(SUBSTEPS):
            k1 = derivatives(x, u, p, delivered)
            if sub == 0 and k >= 0:
                # the sample at t: the state and its derivatives (accelerations) at t
                r_sae, vy_sae = x[5], x[10]
                rows[k] = [
                    t,
                    k1[3] - r_sae * vy_sae,
                    -(k1[10] + r_sae * x[3]),
                    -r_sae,
                    x[3],
                    math.hypot(x[3], vy_sae),
                    -x[2],
                    *x[23:27],
                    *cmds,
                    *delivered,
                ]
            k2 = derivatives(x + 0.5 * h * k1, u, p, delivered)
            k3 = derivatives(x + 0.5 * h * k2, u, p, delivered)
            k4 = derivatives(x + h * k3, u, p, delivered)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            x[23:27] = np.maximum(x[23:27], 0.0)
    cols = [
        "t", "ax", "ay", "yaw_rate", "vx", "v_ground", "steer",
        "omega_fl", "omega_fr", "omega_rl", "omega_rr",
        "torque_cmd_fl", "torque_cmd_fr", "torque_cmd_rl", "torque_cmd_rr",
        "torque_fl", "torque_fr", "torque_rl", "torque_rr",
    ]
    return {c: rows[:, i] for i, c in enumerate(cols)}


# Production sensor preset (crates/sim/presets/sensors/production.toml): noise std, resolution.
SENSORS = dict(
    ax=(0.02, 0.05, 0.002),  # noise, bias std, resolution
    ay=(0.02, 0.05, 0.002),
    yaw_rate=(0.002, 0.002, 0.0002),
    vx=(0.005, 0.0, 0.01),
    steer=(0.00005, 0.0, 0.00011),
    wheel=(0.02, 0.0, 0.014),
    gps=(0.05, 0.0, 0.001),
)
GPS_PERIOD = 0.1
GPS_LATENCY = 0.05


def vehicle_logs(truth, faults, seed):
    """vehicle.csv columns: faults on the true sensor signals, then noise, biases (drawn once)
    and quantisation of the production sensor preset; GPS speed at 10 Hz with 50 ms latency,
    held, empty before the first fix."""
    rng = np.random.default_rng(seed)
    t = truth["t"]
    n = len(t)
    sig = {
        "ax": truth["ax"],
        "ay": truth["ay"],
        "yaw_rate": truth["yaw_rate"],
        "vx": truth["vx"],
        "steer": truth["steer"],
        **{f"omega_{w}": truth[f"omega_{w}"] for w in ("fl", "fr", "rl", "rr")},
    }
    # GPS: the fix of time t_fix (true ground speed) arrives at t_fix + latency and is held.
    gps = np.full(n, np.nan)
    fix_times = np.arange(0.0, t[-1] + 1e-9, GPS_PERIOD)
    gps_noise = SENSORS["gps"][0] * rng.standard_normal(len(fix_times))
    values = np.interp(fix_times, t, truth["v_ground"]) + gps_noise
    # a GPS fault acts on the fix taken in its window
    for f in faults:
        if f["target"] == "sensor.vx_gps":
            values = apply_fault(values, fix_times, f)
    values = quantise(values, SENSORS["gps"][2])
    idx = np.searchsorted(fix_times + GPS_LATENCY, t + 1e-12, side="right") - 1
    ok = idx >= 0
    gps[ok] = values[idx[ok]]
    key = {
        "sensor.ax": "ax",
        "sensor.ay": "ay",
        "sensor.yaw_rate": "yaw_rate",
        "sensor.vx": "vx",
        "sensor.steer": "steer",
    }
    for f in faults:
        tgt = f["target"]
        if tgt in key:
            sig[key[tgt]] = apply_fault(sig[key[tgt]], t, f)
        elif tgt.startswith("sensor.wheel_speed."):
            w = tgt.split(".")[-1]
            sig[f"omega_{w}"] = apply_fault(sig[f"omega_{w}"], t, f)
    out = {"t": t, "vx_gps": gps}
    for c in ("ax", "ay", "yaw_rate", "vx", "steer"):
        noise, bias, res = SENSORS[c]
        b = bias * rng.standard_normal()
        out[c] = quantise(sig[c] + b + noise * rng.standard_normal(n), res)
    noise, _, res = SENSORS["wheel"]
    for w in ("fl", "fr", "rl", "rr"):
        out[f"omega_{w}"] = quantise(sig[f"omega_{w}"] + noise * rng.standard_normal(n), res)
        out[f"torque_cmd_{w}"] = truth[f"torque_cmd_{w}"]
    return out


VEHICLE_COLUMNS = [
    "t", "ax", "ay", "yaw_rate", "vx", "vx_gps", "steer",
    "omega_fl", "omega_fr", "omega_rl", "omega_rr",
    "torque_cmd_fl", "torque_cmd_fr", "torque_cmd_rl", "torque_cmd_rr",
]
