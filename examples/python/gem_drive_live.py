"""Diagnose a gym-electric-motor drive live: wheeldiag's streaming Diagnoser inside gem's loop.

gym-electric-motor 3.0.3 simulates the seed paper's Table 4 IPMSM (the preset
``ac6-100kw-ipmsm``, given to gem with its data-sheet values) on a dynamometer at 150 rad/s,
under gem_controllers' d-q PI current controller; the torque steps 0 -> 100 N m. Each control
step (20 kHz) the drive's sensor signals go to ``Diagnoser.step_motor``: phase currents with
0.3 A noise on a 12-bit ADC, a 12-bit encoder, the controller's d-q voltage. From 40 % of the
run the phase-a current sensor reads +25 A too much (the controller does not see it).

    python examples/python/gem_drive_live.py [--duration 0.25] [--offset 25]

Needs ``pip install gym-electric-motor==3.0.3 control-block-diagram==0.0.1 ipython`` (the
pinned set: scripts/foreign/requirements.txt). gem's conventions (FOREIGN-PLANTS.md): d-on-a
Park, ``epsilon`` the electrical angle, ``omega`` the mechanical speed; the voltage of step k is
reported in the state after it, and its phase currents are rotated with the previous angle, so
they are recomputed from ``i_sd``, ``i_sq`` and the same step's angle.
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
import drives  # noqa: E402  (the harness's motor data and MTPA references)

TS = 50e-6  # s: gem's step, the drive's control and sampling period


def make_env(p):
    """gem's PMSM plant under current control, the dyno holding 150 rad/s."""
    import gym_electric_motor as gem
    from gym_electric_motor.physical_systems.electric_motors import (
        PermanentMagnetSynchronousMotor,
    )
    from gym_electric_motor.physical_systems.mechanical_loads import ExternalSpeedLoad
    from gym_electric_motor.physical_systems.solvers import EulerSolver
    from gym_electric_motor.reference_generators import ConstReferenceGenerator

    limits = dict(
        omega=1.2 * p["max_speed"], i=1.5 * p["i_max"], u=p["v_dc"],
        torque=2.0 * p["t_max"], epsilon=math.pi,
    )
    motor = PermanentMagnetSynchronousMotor(
        motor_parameter=dict(
            p=p["np"], l_d=p["ld"], l_q=p["lq"], j_rotor=p["j"], r_s=p["r"], psi_p=p["phi_m"]
        ),
        limit_values=limits,
        nominal_values=dict(limits),
    )
    gen = ConstReferenceGenerator("i_sq", 0.0)
    gen._reference_names = ["i_sq"]  # gem 3.0.3 bug: a string split into characters
    return gem.make(
        "Cont-CC-PMSM-v0",
        tau=TS,
        motor=motor,
        load=ExternalSpeedLoad(speed_profile=lambda t: 150.0, tau=TS),
        supply=dict(u_nominal=p["v_dc"]),
        ode_solver=EulerSolver(),
        reference_generator=gen,
        constraints=(),
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.25, help="s of drive (default 0.25)")
    ap.add_argument("--offset", type=float, default=25.0, help="phase-a sensor offset, A")
    args = ap.parse_args(argv)

    import gem_controllers as gc

    p = drives.motor_params("table4")
    env = make_env(p)
    ctrl = gc.GemController.make(
        env, env_id="Cont-CC-PMSM-v0", block_diagram=False, plot_references=False
    )
    ps = env.unwrapped.physical_system
    lim = ps.limits
    col = {s: i for i, s in enumerate(ps.state_names)}
    n = int(round(args.duration / TS))
    t_ref = np.where(np.arange(n) * TS < 0.05, 0.0, 100.0)  # N m
    i_d_ref, i_q_ref = drives.mtpa(p, t_ref)

    # The recording's hardware: the Table 4 motor, gem's ideal inverter, gem's angle convention.
    diag = wheeldiag.Diagnoser.bench(
        motor="ac6-100kw-ipmsm", park="d-on-a", inverter={"dead_time": 0.0}
    )
    rng = np.random.default_rng(1)
    lsb_i, lsb_theta = 3.0 * p["i_max"] / 4096.0, 2.0 * math.pi / 4096.0
    fault_start = 0.4 * args.duration

    (state, _), _ = env.reset()
    ctrl.reset()
    x = state * lim
    ref = np.zeros(2)
    i_norm = lim[col["i_sd"]]
    events, stepping = [], 0.0
    for k in range(n):
        t = k * TS
        ref[:] = i_d_ref[k] / i_norm, i_q_ref[k] / i_norm
        (state, _), _, term, _, _ = env.step(ctrl.control(state, ref))
        if term:
            raise RuntimeError(f"gem stopped at step {k} (a limit was hit)")
        after = state * lim
        # Row k: currents, angle and speed at t_k; the voltage applied over step k.
        eps, i_d, i_q = x[col["epsilon"]], x[col["i_sd"]], x[col["i_sq"]]
        ia = i_d * math.cos(eps) - i_q * math.sin(eps)
        ib = i_d * math.cos(eps - 2 * math.pi / 3) - i_q * math.sin(eps - 2 * math.pi / 3)
        if t >= fault_start:
            ia += args.offset
        ia = round((ia + 0.3 * rng.standard_normal()) / lsb_i) * lsb_i
        ib = round((ib + 0.3 * rng.standard_normal()) / lsb_i) * lsb_i
        theta = round((eps % (2 * math.pi)) / lsb_theta) * lsb_theta % (2 * math.pi)
        omega, vd, vq = float(x[col["omega"]]), float(after[col["u_sd"]]), float(after[col["u_sq"]])
        started = time.perf_counter()
        changes = diag.step_motor("bench", t, ia, ib, theta, omega, vd, vq)
        stepping += time.perf_counter() - started
        for c in changes:
            at = c["detected_at"] if c["change"] == "began" else c["cleared_at"]
            print(f"{at:8.4f} s  {c['change']:5}  {c['fault']}  {c['residuals']}")
        events += changes
        x = after

    print(
        f"{n} gem steps ({args.duration} s); step_motor took {1e6 * stepping / n:.2f} us a step; "
        f"phase-a offset {args.offset} A from {fault_start:.3f} s"
    )
    for e in diag.events:
        print(f"event: {e['fault']} detected at {e['detected_at']:.4f} s (tolerable: {e['tolerable']})")
    found = any(e["fault"] == "motor.bench.current_a" for e in diag.events)
    print("phase-a sensor fault isolated" if found else "phase-a sensor fault NOT isolated")
    return 0 if found or args.offset == 0.0 else 1


if __name__ == "__main__":
    sys.exit(main())
