"""The harness's recordings: drive operating points, vehicle manoeuvres and the faults injected,
for the short (CI) and full (README) sets. Times are in seconds of the recording."""

import math

G = 9.80665

# --- drives ------------------------------------------------------------------------------

# Operating points, written for a duration D (scaled by `drive_op`). torque: piecewise-constant
# table of the torque request (N m); speed: piecewise-linear shaft speed held by the dyno
# (mechanical rad/s); voltage_use: the controllers' usable share of the voltage (gem: of u_dc/2,
# motulator: its k_u of u_dc/sqrt 3); base_speed for motulator's field-weakening gain.
DRIVE_OPS = {
    "table4": {
        "torque-steps": dict(torque=[(0, 0.0), (0.05, 60.0), (0.3, 150.0), (0.85, 100.0)], speed=[(0, 150.0), (1, 150.0)]),
        "speed-ramp": dict(torque=[(0, 0.0), (0.05, 100.0)], speed=[(0, 50.0), (0.1, 50.0), (0.9, 280.0), (1, 280.0)]),
        "field-weakening": dict(torque=[(0, 0.0), (0.05, 40.0), (0.3, 80.0)], speed=[(0, 500.0), (1, 500.0)]),
        "regen": dict(torque=[(0, 0.0), (0.05, -60.0), (0.35, -120.0)], speed=[(0, 200.0), (1, 200.0)]),
    },
    "lab": {
        "torque-steps": dict(torque=[(0, 0.0), (0.05, 0.02), (0.3, 0.05), (0.85, 0.035)], speed=[(0, 150.0), (1, 150.0)]),
        "speed-ramp": dict(torque=[(0, 0.0), (0.05, 0.04)], speed=[(0, 100.0), (0.1, 100.0), (0.9, 800.0), (1, 800.0)]),
        # The lab motor's voltage (24 V) never runs out below its 1000 rad/s top speed; both
        # controllers are given 35 % of it, so that they weaken the field at 950 rad/s.
        "field-weakening": dict(torque=[(0, 0.0), (0.05, 0.02), (0.3, 0.035)], speed=[(0, 950.0), (1, 950.0)], voltage_use=0.35),
        "regen": dict(torque=[(0, 0.0), (0.05, -0.03), (0.35, -0.05)], speed=[(0, 300.0), (1, 300.0)]),
    },
}
BASE_SPEED = {"table4": 292.0, "lab": 900.0}  # rad/s (Table 4: the preset's notes)

# Faults injected into the drive logs (spec/scenario.md targets on the bench motor): the
# paper's sizes and larger. Window [0.5 D, 0.5 D + 0.2 s] (the paper's 0.2 s).
DRIVE_FAULTS = {
    "table4": [
        ("ia-offset-25", "current_a", "offset", 25.0),
        ("ia-offset-100", "current_a", "offset", 100.0),
        ("ib-gain-1.5", "current_b", "gain", 1.5),
        ("ib-gain-2", "current_b", "gain", 2.0),
        ("pos-offset-0.15", "position", "offset", 0.15),
        ("pos-offset-0.3", "position", "offset", 0.3),
    ],
    "lab": [
        ("ia-offset-5", "current_a", "offset", 5.0),
        ("ia-offset-8", "current_a", "offset", 8.0),
        ("ib-gain-1.5", "current_b", "gain", 1.5),
        ("ib-gain-2", "current_b", "gain", 2.0),
        ("pos-offset-0.15", "position", "offset", 0.15),
        ("pos-offset-0.3", "position", "offset", 0.3),
    ],
}


def drive_op(motor, op, duration):
    o = dict(DRIVE_OPS[motor][op])
    o["torque"] = [(f * duration, v) for f, v in o["torque"]]
    o["speed"] = [(f * duration, v) for f, v in o["speed"]]
    o["base_speed"] = BASE_SPEED[motor]
    return o


def drive_faults(motor, duration, which):
    out = []
    for name, tgt, kind, value in DRIVE_FAULTS[motor]:
        if which == "paper" and name not in ("ia-offset-25", "ia-offset-5", "ib-gain-1.5", "pos-offset-0.15"):
            continue
        out.append((name, [dict(target=f"motor.bench.{tgt}", kind=kind, value=value, start=0.5 * duration, end=0.5 * duration + 0.2)]))
    return out


def drive_cases(mode):
    """(sim, motor, op, duration, fault set) of the set."""
    if mode == "short":
        d = 0.6
        return [
            ("gem", "table4", "torque-steps", d, "paper"),
            ("gem", "table4", "field-weakening", d, "paper"),
            ("motulator", "table4", "torque-steps", d, "paper"),
            ("motulator", "table4", "field-weakening", d, "paper"),
            ("gem", "lab", "torque-steps", d, "paper"),
        ]
    d = 2.0
    return [
        (sim, motor, op, d, "all")
        for motor in ("table4", "lab")
        for sim in ("gem", "motulator")
        for op in DRIVE_OPS[motor]
    ]


# --- vehicles ----------------------------------------------------------------------------


def steer_sine(amplitude, freq, start, periods=None):
    def f(t):
        if t < start:
            return 0.0
        if periods is not None and t > start + periods / freq:
            return 0.0
        return amplitude * math.sin(2 * math.pi * freq * (t - start))

    return f


def steer_step(value, start):
    return lambda t: value if t >= start else 0.0


def manoeuvre(name, d):
    """v0 (m/s), speed table (m/s), steer (ISO rad, function of t)."""
    flat = lambda v: [(0.0, v), (d, v)]
    ramp = lambda a, b: [(0.0, a), (1.0, a), (d - 1.0, b), (d, b)]
    zero = lambda t: 0.0
    m = {
        "straight-accel": dict(v0=15.0, speed=ramp(15.0, 22.0), steer=zero),
        "straight-cruise": dict(v0=20.0, speed=flat(20.0), steer=zero),
        "straight-brake": dict(v0=22.0, speed=ramp(22.0, 14.0), steer=zero),
        "sine": dict(v0=15.0, speed=flat(15.0), steer=steer_sine(0.025, 0.5, 1.0)),
        "sine-accel": dict(v0=15.0, speed=ramp(15.0, 20.0), steer=steer_sine(0.02, 0.5, 1.0)),
        "lane-change": dict(v0=20.0, speed=flat(20.0), steer=steer_sine(0.02, 0.4, 2.0, periods=1)),
        "step-steer": dict(v0=15.0, speed=flat(15.0), steer=steer_step(0.02, 2.0)),
    }[name]
    m["name"] = name
    return m


def sensor_faults(d, with_ay):
    """The seed paper's Fig. 6 sensor faults (yaw rate +0.05 rad/s, a_x +g, a_y +g, FL wheel speed
    +1 km/h) and a GPS speed offset of 1 m/s (within the broad campaign's 0.5-3 m/s), each
    0.5 s long, one after the other."""
    r_w = 0.344  # CommonRoad vehicles 1 and 3: 1 km/h at the wheel radius in rad/s
    seq = [
        ("sensor.yaw_rate", 0.05),
        ("sensor.ax", G),
    ]
    if with_ay:
        seq.append(("sensor.ay", G))
    seq += [
        ("sensor.wheel_speed.fl", (1.0 / 3.6) / r_w),
        ("sensor.vx_gps", 1.0),
    ]
    return [dict(target=tgt, kind="offset", value=v, start=1.0 + i, end=1.5 + i) for i, (tgt, v) in enumerate(seq)]


def vehicle_cases(mode):
    """(vehicle, manoeuvre, duration, list of fault variants). A variant: (name, faults,
    needs_resimulation). The clean recording of each manoeuvre is always made."""
    def torque_loss(w, loss, start, end):
        return dict(target=f"motor.{w}.torque", kind="gain", value=1.0 - loss, start=start, end=end)

    if mode == "short":
        d = 6.0
        return [
            (1, "straight-accel", d, [
                ("sensors", sensor_faults(d, with_ay=False), False),
                ("rr-torque-loss-30", [torque_loss("rr", 0.3, 2.0, 4.0)], True),
            ], False),
            (3, "sine", d, [], False),
        ]
    d = 8.0
    out = []
    for v in (1, 3):
        for man in ("straight-accel", "straight-cruise", "straight-brake", "sine", "sine-accel", "lane-change", "step-steer"):
            variants = []
            if man in ("straight-accel", "straight-cruise", "sine"):
                variants.append(("sensors", sensor_faults(d, with_ay=True), False))
            if man == "straight-accel":
                variants.append(("rr-torque-loss-30", [torque_loss("rr", 0.3, 3.0, 5.0)], True))
            if man == "straight-brake":
                variants.append(("fl-torque-loss-40", [torque_loss("fl", 0.4, 3.0, 5.0)], True))
            if man == "sine-accel":
                variants.append(("fr-torque-loss-35", [torque_loss("fr", 0.35, 3.0, 5.0)], True))
            out.append((v, man, d, variants, False))
        # one stock-tyre case (the camber-term quirk kept as a disturbance test)
        out.append((v, "straight-cruise", d, [], True))
    return out
