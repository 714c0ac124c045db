"""Diagnose a CommonRoad multi-body vehicle live: wheeldiag's streaming Diagnoser inside the loop.

commonroad-vehicle-models 3.0.2 simulates vehicle 1 (Ford Escort; or 3, the VW Vanagon) with its
multi-body model, each in-wheel drive's torque on its wheel's spin equation (as
scripts/foreign/vehicles.py does), a PI speed controller accelerating from 15 m/s. Every
millisecond the car's sensors (the production preset's noise and resolution) go to
``Diagnoser.step_vehicle``. The rear-right drive delivers 30 % less torque than commanded from
the middle of the run (the torque loss of the seed paper's figure 5). The diagnoser is built
from the meta.toml that the foreign-plant harness writes for this car: its model from the
CommonRoad parameter set, nothing fitted.

    python examples/python/commonroad_vehicle_live.py [--vehicle 1|3] [--duration 4]

Needs ``pip install commonroad-vehicle-models==3.0.2 scipy`` (the pinned set:
scripts/foreign/requirements.txt). Vehicle 2 (BMW 320i) is kept for acceptance tests.
"""

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

import wheeldiag

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts" / "foreign"))
import vehicles  # noqa: E402  (CommonRoad parameters, in-wheel derivatives, meta.toml)

DT = vehicles.DT  # 1 kHz: controllers, sensors and the diagnoser's vehicle rate
SUBSTEPS = vehicles.SUBSTEPS  # RK4 steps per millisecond
WHEELS = wheeldiag.WHEELS


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", type=int, default=1, choices=[1, 3])
    ap.add_argument("--duration", type=float, default=4.0, help="s of logged driving")
    ap.add_argument("--settle", type=float, default=1.0, help="s before the log starts")
    ap.add_argument("--loss", type=float, default=0.3, help="RR torque loss (fraction)")
    args = ap.parse_args(argv)

    from vehiclemodels.init_mb import init_mb

    p = vehicles.params(args.vehicle)
    meta = vehicles.vehicle_meta("commonroad-live", args.vehicle, "live example", False)
    diag = wheeldiag.Diagnoser(meta)
    rng = np.random.default_rng(7)
    sensors = {k: (noise, bias * rng.standard_normal(), res)
               for k, (noise, bias, res) in vehicles.SENSORS.items()}

    def sensor(name, value):
        noise, bias, res = sensors[name]
        return round((value + bias + noise * rng.standard_normal()) / res) * res

    v0, accel = 15.0, 1.0  # m/s, m/s^2 demanded after 0.5 s of logged driving
    x = np.asarray(init_mb([0.0, 0.0, 0.0, v0, 0.0, 0.0, 0.0], p), float)
    fault_start = 0.5 * args.duration
    integ, gps, events, stepping = 0.0, None, [], 0.0
    h = DT / SUBSTEPS
    n_settle, n = int(round(args.settle / DT)), int(round(args.duration / DT))
    for k in range(-n_settle, n):
        t = k * DT
        v_ref = v0 + accel * max(t - 0.5, 0.0)
        err = v_ref - x[3]
        a_cmd = (accel if t > 0.5 else 0.0) + 1.5 * err + 0.5 * integ
        integ += err * DT
        cmd = float(np.clip(p.m * a_cmd * p.R_w / 4.0, -250.0, 250.0))
        delivered = [cmd] * 4
        if t >= fault_start:
            delivered[3] = cmd * (1.0 - args.loss)
        u = [float(np.clip(-30.0 * x[2], p.steering.v_min, p.steering.v_max)), 0.0]
        for sub in range(SUBSTEPS):
            k1 = vehicles.derivatives(x, u, p, delivered)
            if sub == 0 and k >= 0:
                # The sample at t (ISO signs: y left, z up; the model is SAE J670).
                r, vy = -x[5], -x[10]
                ax = k1[3] - r * vy  # dv_x/dt - r v_y
                ay = -k1[10] + r * x[3]
                if k % 100 == 50:  # a GPS fix each 0.1 s, 50 ms late
                    gps = sensor("gps", math.hypot(x[3], vy))
                sample = (
                    t,
                    sensor("ax", ax),
                    sensor("ay", ay),
                    sensor("yaw_rate", r),
                    sensor("vx", x[3]),
                    gps,
                    sensor("steer", -x[2]),
                    [sensor("wheel", w) for w in x[23:27]],
                    [cmd] * 4,
                )
                started = time.perf_counter()
                changes = diag.step_vehicle(*sample)
                stepping += time.perf_counter() - started
                for c in changes:
                    at = c["detected_at"] if c["change"] == "began" else c["cleared_at"]
                    print(f"{at:8.3f} s  {c['change']:5}  {c['fault']}  {c['residuals']}")
                events += changes
            k2 = vehicles.derivatives(x + 0.5 * h * k1, u, p, delivered)
            k3 = vehicles.derivatives(x + 0.5 * h * k2, u, p, delivered)
            k4 = vehicles.derivatives(x + h * k3, u, p, delivered)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            x[23:27] = np.maximum(x[23:27], 0.0)

    print(
        f"{vehicles.NAMES[args.vehicle]}: {n} vehicle samples ({args.duration} s); "
        f"step_vehicle took {1e6 * stepping / max(n, 1):.1f} us a step; "
        f"RR torque -{100 * args.loss:.0f} % from {fault_start:.2f} s"
    )
    for e in diag.events:
        print(f"event: {e['fault']} at {e['detected_at']:.3f} s, cleared {e['cleared_at']}")
    r = diag.residuals()
    print("latest r4 / th4: {:.3g} / {:.3g}".format(r["r4"], r["th4"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
