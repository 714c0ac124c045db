"""Recordings per spec/channels.md from a foreign simulation: sensor models (noise, ADC and
encoder quantisation), faults injected into the logs, CSV logs and meta.toml."""

import math
from pathlib import Path

import numpy as np

TWO_PI = 2.0 * math.pi


def quantise(x, lsb):
    return np.round(np.asarray(x) / lsb) * lsb


def fault_mask(t, f):
    end = f.get("end", math.inf)
    return (t >= f["start"]) & (t <= end)


def apply_fault(x, t, f):
    """The faulty signal (spec/scenario.md fault kinds) from the true one, in place of x."""
    m = fault_mask(t, f)
    y = np.array(x, dtype=float)
    kind, v = f["kind"], f.get("value", 0.0)
    if kind == "offset":
        y[m] += v
    elif kind == "gain":
        y[m] *= v
    elif kind == "drift":
        y[m] += v * (t[m] - f["start"])
    elif kind == "stuck":
        k0 = np.argmax(m)
        y[m] = y[k0]
    else:
        raise ValueError(f"fault kind {kind} not supported by the harness")
    return y


# --- drives ------------------------------------------------------------------------------


def motor_sensors(p):
    """Sensor models of a drive recording (chosen; see README): phase-current sensors on a
    12-bit ADC over +-1.5 i_max with white noise, a 12-bit encoder per electrical turn and
    the drive's speed signal with a little noise."""
    table4 = p["preset"] == "ac6-100kw-ipmsm"
    return dict(
        # 0.3 A for the 500 A motor (issue 12); 0.03 A for the 10 A lab motor (0.3 % of i_max,
        # a small Hall sensor on a lab bench).
        current_noise=0.3 if table4 else 0.03,
        current_lsb=3.0 * p["i_max"] / 4096.0,
        theta_lsb=TWO_PI / 4096.0,
        omega_noise=0.05,
    )


def drive_logs(p, d, faults, seed):
    """motor_bench.csv columns from a drive simulation: phase currents from the true d-q
    currents and the same row's angle (inverse d-on-a Park, amplitude-invariant), faults on
    the sensor signals, then noise and quantisation."""
    rng = np.random.default_rng(seed)
    s = motor_sensors(p)
    t = d["t"]
    th = np.mod(d["theta_e"], TWO_PI)
    i_a = d["i_d"] * np.cos(th) - d["i_q"] * np.sin(th)
    i_b = d["i_d"] * np.cos(th - TWO_PI / 3) - d["i_q"] * np.sin(th - TWO_PI / 3)
    sig = {"current_a": i_a, "current_b": i_b, "position": th}
    for f in faults:
        what = f["target"].split(".")[-1]
        sig[what] = apply_fault(sig[what], t, f)
    n = len(t)
    full = 1.5 * p["i_max"]
    ia = np.clip(quantise(sig["current_a"] + s["current_noise"] * rng.standard_normal(n), s["current_lsb"]), -full, full)
    ib = np.clip(quantise(sig["current_b"] + s["current_noise"] * rng.standard_normal(n), s["current_lsb"]), -full, full)
    theta = np.mod(quantise(np.mod(sig["position"], TWO_PI), s["theta_lsb"]), TWO_PI)
    omega = d["omega_m"] + s["omega_noise"] * rng.standard_normal(n)
    return dict(t=t, ia=ia, ib=ib, theta=theta, omega_r=omega, vd=d["vd"], vq=d["vq"])


def write_csv(path, cols, names, fmt="%.9g"):
    arr = np.column_stack([np.asarray(cols[c], float) for c in names])
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        np.savetxt(f, arr, fmt=fmt, delimiter=",")


def write_csv_nan_empty(path, cols, names):
    """As write_csv, with NaN written as an empty field (a missing sample, spec/channels.md)."""
    arr = np.column_stack([np.asarray(cols[c], float) for c in names])
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in arr:
            f.write(",".join("" if math.isnan(x) else format(x, ".9g") for x in row) + "\n")


def drive_meta(name, sim, p, d, inverter_table, comment):
    lines = [
        f"# Recording {name}: {comment}",
        "# Written by scripts/foreign (issue 12): a plant nobody here wrote, replayed by `wheeldiag diagnose`.",
        'kind = "motor-bench"',
        f'scenario = "{name}"',
        f"# {sim} uses the d-on-a Park transform (d axis on phase a at angle 0, q leads d).",
        'park = "d-on-a"',
    ]
    if d["voltage_delay_samples"]:
        lines.append(
            "# motulator's drive model applies the controller's voltage one sample later "
            "(computational delay, Model(delay=1)); vd, vq are the controller's command."
        )
    else:
        lines.append(
            "# gem applies the voltage over the step that follows the row's sample; vd, vq are the voltage of that step."
        )
    lines.append(f"voltage_delay_samples = {d['voltage_delay_samples']}")
    lines += [
        "",
        "[motor]",
        f"# The simulator was given this preset's nominal values (r, ld, lq, phi_m, j, np).",
        f'preset = "{p["preset"]}"',
    ]
    if inverter_table:
        lines += [
            "",
            "# The simulator's inverter is ideal: no dead time, no voltage distortion.",
            "[inverter]",
            "dead_time = 0.0",
        ]
    else:
        lines.insert(
            lines.index("[motor]") + 1,
            "# TODO(issue 12): move to [inverter] dead_time = 0.0 once the binary accepts [inverter].\n"
            "# The simulator's inverter is ideal: no dead time.\ndead_time = 0.0",
        )
    lines += [
        "",
        "[rates]",
        "motor_control = 20000.0",
        "vehicle = 1000.0",
        "gps = 10.0",
        "",
    ]
    return "\n".join(lines)


def write_drive_recording(out, name, sim, p, d, faults, seed, inverter_table, comment):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    logs = drive_logs(p, d, faults, seed)
    write_csv(out / "motor_bench.csv", logs, ["t", "ia", "ib", "theta", "omega_r", "vd", "vq"])
    (out / "meta.toml").write_text(drive_meta(name, sim, p, d, inverter_table, comment))
    return out
