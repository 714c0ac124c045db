"""Drive simulations in two foreign simulators, each under its own field-oriented control.

gym-electric-motor 3.0.3 ("gem"): the "Cont-CC-PMSM-v0" plant (continuous B6 bridge, ideal) under
gem_controllers' d-q PI current controller with decoupling, as `GemController.make` tunes it. Its
torque-control stage (`Cont-TC-...`) fails to tune for a PMSM in this version (IndexError in
`TorqueController.tune`, SquaredClippingStage has no action range), so the current references
come from `references()` below: MTPA for the torque, and, where the voltage runs out, the d-axis
current along the constant-torque curve that fits the voltage (field weakening).

motulator 0.5.0 ("motulator"): `model.Drive(VoltageSourceConverter, SynchronousMachine,
ExternalRotorSpeed)` under `control.sm.CurrentVectorControl` with its own reference generation
(MTPA, field weakening from the voltage reference, current limit), sensored.

In both the dynamometer imposes the shaft speed (a speed profile), as on the seed paper's bench
(Table 4 motor under torque control at a held speed).

Each returns the plant's true signals at the control samples (20 kHz): the d-q currents and the
electrical angle at the sampling instant (d-on-a Park: d axis on phase a at angle 0, q leads d,
amplitude-invariant), the mechanical speed, and the current controller's d-q voltage with the
number of samples after which the plant applies it. Nothing here is our plant.
"""

import math
import tomllib
from pathlib import Path

import numpy as np

TS = 50e-6  # s, 20 kHz control and sampling, as our presets
REPO = Path(__file__).resolve().parents[2]
PRESETS = REPO / "crates" / "sim" / "presets" / "motor"

# Which preset each motor name of the harness uses.
MOTORS = {"table4": "ac6-100kw-ipmsm", "lab": "lab-pmsm"}


def motor_params(motor):
    """The preset's nominal (data-sheet) values: what the foreign simulators are given."""
    preset = MOTORS[motor]
    with open(PRESETS / f"{preset}.toml", "rb") as f:
        raw = tomllib.load(f)["param"]
    p = {k: v["value"] for k, v in raw.items()}
    p["preset"] = preset
    p["np"] = int(p["np"])
    return p


def torque(p, i_d, i_q):
    return 1.5 * p["np"] * (p["phi_m"] + (p["ld"] - p["lq"]) * i_d) * i_q


def mtpa(p, t_ref):
    """MTPA currents for the torques `t_ref` (array), by bisection on the current magnitude."""
    t_ref = np.asarray(t_ref, float)
    dl = p["lq"] - p["ld"]
    psi = p["phi_m"]

    def currents(i_s):
        if dl <= 0:
            return np.zeros_like(i_s), i_s
        i_d = (psi - np.sqrt(psi**2 + 8 * dl**2 * i_s**2)) / (4 * dl)
        i_q = np.sqrt(np.maximum(i_s**2 - i_d**2, 0.0))
        return i_d, i_q

    mag = np.abs(t_ref)
    lo, hi = np.zeros_like(mag), np.full_like(mag, 1.5 * p["i_max"])
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        i_d, i_q = currents(mid)
        over = torque(p, i_d, i_q) > mag
        hi = np.where(over, mid, hi)
        lo = np.where(over, lo, mid)
    i_d, i_q = currents(0.5 * (lo + hi))
    return i_d, np.sign(t_ref) * i_q


def field_weakened(p, t_ref, omega_e, v_lim):
    """MTPA currents, moved along the constant-torque curve to more negative i_d where the
    steady-state voltage would exceed `v_lim` (a grid search, 0.5 % of i_max steps); where no
    current within i_max meets it, the one of the smallest voltage."""
    i_d, i_q = mtpa(p, t_ref)
    r, ld, lq, psi = p["r"], p["ld"], p["lq"], p["phi_m"]
    grid = -np.linspace(0.0, p["i_max"], 201)
    for k in range(len(t_ref)):
        if t_ref[k] == 0.0 and omega_e[k] == 0.0:
            continue

        def vmag(idd, iqq):
            vd = r * idd - omega_e[k] * lq * iqq
            vq = r * iqq + omega_e[k] * (ld * idd + psi)
            return math.hypot(vd, vq)

        best = vmag(i_d[k], i_q[k])
        if best <= v_lim:
            continue
        for idd in grid[grid < i_d[k]]:
            iqq = t_ref[k] / (1.5 * p["np"] * (psi + (ld - lq) * idd))
            if math.hypot(idd, iqq) > p["i_max"]:
                break
            v = vmag(idd, iqq)
            if v < best:
                # where the voltage cannot be met within i_max, as close as the current allows
                best, i_d[k], i_q[k] = v, idd, iqq
            if v <= v_lim:
                break
    return i_d, i_q


def profile(table, t):
    """Piecewise-linear table [[t, value], ...] at times t."""
    tt, vv = zip(*table)
    return np.interp(t, tt, vv)


def profile_steps(table, t):
    """Piecewise-constant table [[t, value], ...] (value from t on) at times t."""
    tt, vv = zip(*table)
    idx = np.searchsorted(np.asarray(tt), t, side="right") - 1
    return np.asarray(vv)[np.clip(idx, 0, len(vv) - 1)]


def run_gem(p, op, duration):
    """gym-electric-motor: gem's plant and gem_controllers' PI current controller."""
    import gym_electric_motor as gem
    import gem_controllers as gc
    from gym_electric_motor.physical_systems.electric_motors import (
        PermanentMagnetSynchronousMotor,
    )
    from gym_electric_motor.physical_systems.mechanical_loads import ExternalSpeedLoad
    from gym_electric_motor.physical_systems.solvers import EulerSolver
    from gym_electric_motor.reference_generators import ConstReferenceGenerator

    n = int(round(duration / TS))
    t = np.arange(n) * TS
    omega_m = profile(op["speed"], t)
    t_ref = profile_steps(op["torque"], t)
    v_lim = op.get("voltage_use", 0.9) * p["v_dc"] / 2.0  # gem's B6 bridge: +-u_dc/2 per phase
    i_d_ref, i_q_ref = field_weakened(p, t_ref, p["np"] * omega_m, v_lim)

    i_lim = 1.5 * p["i_max"]
    limits = dict(
        omega=1.2 * p["max_speed"], i=i_lim, u=p["v_dc"], torque=2.0 * p["t_max"], epsilon=math.pi
    )
    motor = PermanentMagnetSynchronousMotor(
        motor_parameter=dict(
            p=p["np"], l_d=p["ld"], l_q=p["lq"], j_rotor=p["j"], r_s=p["r"], psi_p=p["phi_m"]
        ),
        limit_values=limits,
        nominal_values=dict(limits),
    )
    # Bug workaround (FOREIGN-PLANTS.md): reference_names as a list.
    gen = ConstReferenceGenerator("i_sq", 0.0)
    gen._reference_names = ["i_sq"]
    speed_table = op["speed"]
    load = ExternalSpeedLoad(
        speed_profile=lambda t: float(profile(speed_table, t)), tau=TS
    )
    env = gem.make(
        "Cont-CC-PMSM-v0",
        tau=TS,
        motor=motor,
        load=load,
        supply=dict(u_nominal=p["v_dc"]),
        ode_solver=EulerSolver(),
        reference_generator=gen,
        constraints=(),
    )
    ctrl = gc.GemController.make(
        env, env_id="Cont-CC-PMSM-v0", block_diagram=False, plot_references=False
    )
    ps = env.unwrapped.physical_system
    lim = ps.limits
    col = {s: ps.state_names.index(s) for s in ps.state_names}
    (state, _), _ = env.reset()
    ctrl.reset()
    out = np.zeros((n + 1, len(lim)))
    out[0] = state * lim
    ref = np.zeros(2)
    i_norm = lim[col["i_sd"]]
    for k in range(n):
        ref[0] = i_d_ref[k] / i_norm
        ref[1] = i_q_ref[k] / i_norm
        action = ctrl.control(state, ref)
        (state, _), _, term, trunc, _ = env.step(action)
        out[k + 1] = state * lim
        if term:
            raise RuntimeError(f"gem: episode terminated at step {k} (a limit was hit)")
    # Row k: currents, angle and speed at t_k (state before step k, i.e. after step k-1, all
    # end-of-step values), and the voltage applied during step k, which gem reports in the
    # state after step k (FOREIGN-PLANTS.md). gem's own i_a, i_b, i_c of a row are rotated with
    # the previous row's angle (the quirk): not used; the phase currents are recomputed from
    # i_sd, i_sq and the same row's epsilon by the recorder.
    return dict(
        t=t,
        i_d=out[:n, col["i_sd"]],
        i_q=out[:n, col["i_sq"]],
        theta_e=out[:n, col["epsilon"]],
        omega_m=out[:n, col["omega"]],
        vd=out[1 : n + 1, col["u_sd"]],
        vq=out[1 : n + 1, col["u_sq"]],
        i_d_ref=i_d_ref,
        i_q_ref=i_q_ref,
        voltage_delay_samples=0,
        te=torque(p, out[:n, col["i_sd"]], out[:n, col["i_sq"]]),
    )


def run_motulator(p, op, duration):
    """motulator: its drive model and its CurrentVectorControl (own MTPA / field weakening)."""
    from motulator.drive import model, utils
    import motulator.drive.control.sm as sm

    par = utils.SynchronousMachinePars(
        n_p=p["np"], R_s=p["r"], L_d=p["ld"], L_q=p["lq"], psi_f=p["phi_m"]
    )
    speed_table = op["speed"]
    torque_table = op["torque"]
    mdl = model.Drive(
        model.VoltageSourceConverter(u_dc=p["v_dc"]),
        model.SynchronousMachine(par),
        model.ExternalRotorSpeed(w_M=lambda t: profile(speed_table, t)),
    )
    # Base speed for the field-weakening gain: where MTPA at i_max meets the voltage limit
    # (Table 4: 292 rad/s, from the preset's notes); the lab motor never needs it in its range.
    base = op.get("base_speed", 0.5 * p["max_speed"])
    cfg = sm.CurrentReferenceCfg(
        par, max_i_s=p["i_max"], nom_w_m=p["np"] * base, k_u=op.get("voltage_use", 0.95)
    )
    ctrl = sm.CurrentVectorControl(
        par, cfg, T_s=TS, J=None, sensorless=False, alpha_c=p["current_loop_bandwidth"]
    )
    ctrl.ref.tau_M = lambda t: float(profile_steps(torque_table, t))
    sim = model.Simulation(mdl, ctrl)
    sim.simulate(t_stop=duration - 0.5 * TS)
    fbk, ref = sim.ctrl.data.fbk, sim.ctrl.data.ref
    n = int(round(duration / TS))
    i_s = np.asarray(fbk.i_s)[:n]
    if len(i_s) < n:
        raise RuntimeError(f"motulator: {len(i_s)} control samples, expected {n}")
    t = np.asarray(ref.t)[:n]
    # The voltage the converter realises: the duty ratios (limited by the PWM's overmodulation
    # clipping when the voltage runs out, as in field weakening) times u_dc, in stator
    # coordinates, turned back into the d-q frame with the angle the PWM advanced it by
    # (theta_k + 1.5 T_s w_m). Without limiting this equals the controller's ref.u_s.
    d_abc = np.asarray(ref.d_abc)[:n]
    a = np.exp(2j * np.pi / 3)
    u_cs = (2.0 / 3.0) * (d_abc[:, 0] + a * d_abc[:, 1] + a * a * d_abc[:, 2]) * np.asarray(fbk.u_dc)[:n]
    w_m = np.asarray(fbk.w_m)[:n]
    theta_m = np.asarray(fbk.theta_m)[:n]
    u_s = np.exp(-1j * (theta_m + 1.5 * TS * w_m)) * u_cs
    unlimited = np.asarray(ref.u_s)[:n]
    # fbk.i_s = e^{-j theta_m} i_ss: d real, q imaginary (d-on-a, q leads d); theta_m is the
    # electrical angle sampled with the currents; fbk.w_m the electrical speed. ref.u_s is the
    # current controller's d-q voltage (before the PWM's limit); the drive model's one-sample computational delay
    # (Model(delay=1), the default) applies it over [t_k+1, t_k+2) (with the 1.5 T_s angle
    # compensation of the PWM keeping it in that d-q frame): voltage_delay_samples = 1. A
    # one-step prediction of the d-q model confirms it: 0.4 A error with delay 1 against 6-17
    # A with 0 or 2 at a torque step.
    return dict(
        t=t,
        i_d=i_s.real,
        i_q=i_s.imag,
        theta_e=np.asarray(fbk.theta_m)[:n],
        omega_m=np.asarray(fbk.w_m)[:n] / p["np"],
        vd=u_s.real,
        vq=u_s.imag,
        i_d_ref=np.asarray(ref.i_s)[:n].real,
        i_q_ref=np.asarray(ref.i_s)[:n].imag,
        voltage_delay_samples=1,
        voltage_limited_share=float(np.mean(np.abs(u_s - unlimited) > 1e-6 * p["v_dc"])),
        te=torque(p, i_s.real, i_s.imag),
    )


def run(sim, motor, op, duration):
    p = motor_params(motor)
    if sim == "gem":
        return p, run_gem(p, op, duration)
    if sim == "motulator":
        return p, run_motulator(p, op, duration)
    raise ValueError(sim)


def one_step_error(p, d):
    """Largest error of a one-step (Euler) prediction of the d-q model (seed eq. 30, d-on-a)
    from the true rows: the scale a clean parity residual should have."""
    delay = d["voltage_delay_samples"]
    i = d["i_d"] + 1j * d["i_q"]
    v = np.roll(d["vd"] + 1j * d["vq"], delay)
    w = p["np"] * d["omega_m"]
    r, ld, lq, psi = p["r"], p["ld"], p["lq"], p["phi_m"]
    did = (v.real - r * i.real + w * lq * i.imag) / ld
    diq = (v.imag - r * i.imag - w * ld * i.real - w * psi) / lq
    e = i[:-1] + TS * (did[:-1] + 1j * diq[:-1]) - i[1:]
    e = e[delay + 1 :]
    return float(np.abs(e.real).max()), float(np.abs(e.imag).max())
