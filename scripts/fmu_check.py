"""FMU checks with fmpy (issue 16), run by scripts/fmu-check.sh.

1. `fmpy.validation.validate_fmu` finds no problem in any of the four FMUs (motor and vehicle
   units, FMI 2.0 and 3.0).
2. `fmpy.simulate_fmu` fed with a recording's channels gives the events `wheeldiag diagnose`
   gives on it: the four motor units on the motor logs (each unit's events: the same targets,
   onsets within one motor step), then the vehicle unit on the vehicle log plus the motor
   units' `fault.*` outputs (the integrated events: the same targets and tolerability, onsets
   within one vehicle step); and a motor unit on a motor-bench recording. The vehicle unit fed
   the same rows exactly (fmpy's raw interface: simulate_fmu interpolates its inputs between
   rows, which moved one onset by a sample) gives the high-level events exactly.
3. Wrong call orders, bad parameter values, a wrong GUID, a wrong communication point return
   an error status (fmpy raises FMICallException, or instantiation fails); the process lives
   on and `reset` makes the instance usable again.
4. Two instances of one loaded library, stepped in turn on different drives, give what each
   gives alone; a saved FMU state restored gives the same outputs again.
5. A co-simulation master of our own (fmpy's raw interface) runs the five units wired as in
   docs/fmu.md on a Table 6 escalation and gets the events of `wheeldiag diagnose`.

Prints one line per check and a closing 'N passed, N failed'; exits non-zero on any failure.
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

WHEELS = ["fl", "fr", "rl", "rr"]
SLOTS = ["current_a", "current_b", "position"]
MOTOR_IN = ["ia", "ib", "theta", "omega_r", "vd", "vq"]
VEHICLE_IN = ["ax", "ay", "yaw_rate", "vx", "vx_gps", "steer"] + [
    f"omega_{w}" for w in WHEELS
] + [f"torque_cmd_{w}" for w in WHEELS]

passed = 0
failed = 0


def check(name, ok, detail=""):
    global passed, failed
    if ok:
        passed += 1
        print(f"ok   {name}")
        if os.environ.get("FMU_CHECK_VERBOSE"):
            print(f"     {detail}")
    else:
        failed += 1
        print(f"FAIL {name}: {detail}")


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def read_csv(path):
    """A CSV log as a structured array (empty fields NaN), the time column renamed 'time'."""
    with open(path) as f:
        names = f.readline().strip().split(",")
    data = np.genfromtxt(path, delimiter=",", skip_header=1, filling_values=np.nan)
    names = ["time" if n == "t" else n for n in names]
    arr = np.zeros(data.shape[0], dtype=[(n, np.float64) for n in names])
    for i, n in enumerate(names):
        arr[n] = data[:, i]
    return arr


def events_of(result, column, fault):
    """Events of one status column of a simulate_fmu result. The outputs at a row come from
    the step that started at the previous row's time, so that time is the onset."""
    t = result["time"]
    y = result[column]
    out = []
    open_ev = None
    for i in range(1, len(t)):
        a, b = int(y[i - 1]), int(y[i])
        if a == b:
            continue
        at = float(t[i - 1])
        if a != 0 and open_ev is not None:
            open_ev["cleared_at"] = at
            out.append(open_ev)
            open_ev = None
        if b != 0:
            open_ev = {"fault": fault, "tolerable": b == 1, "detected_at": at, "cleared_at": None}
    if open_ev is not None:
        out.append(open_ev)
    return out


def compare(name, ours, ref, step, tolerability=True):
    """Same targets (and tolerability), onsets and clearings within one step."""
    key = (lambda e: (e["fault"], e["tolerable"])) if tolerability else (lambda e: e["fault"])
    ours = sorted(ours, key=lambda e: (key(e), e["detected_at"]))
    ref = sorted(ref, key=lambda e: (key(e), e["detected_at"]))
    ok = [key(e) for e in ours] == [key(e) for e in ref]
    worst = 0.0
    if ok:
        for a, b in zip(ours, ref):
            worst = max(worst, abs(a["detected_at"] - b["detected_at"]))
            ca, cb = a["cleared_at"], b["cleared_at"]
            if (ca is None) != (cb is None):
                ok = False
            elif ca is not None:
                worst = max(worst, abs(ca - cb))
        ok = ok and worst <= step * (1 + 1e-6)
    fmt = lambda es: ", ".join(
        f"{e['fault']}{'' if e['tolerable'] else ' (intolerable)'} {e['detected_at']:.5f}"
        f"-{'open' if e['cleared_at'] is None else format(e['cleared_at'], '.5f')}"
        for e in es
    )
    check(
        f"{name}: {len(ref)} events as wheeldiag diagnose (max |dt| {worst * 1e3:.3f} ms, tolerance {step * 1e3:.3f} ms)",
        ok,
        f"\n  fmu:       {fmt(ours)}\n  reference: {fmt(ref)}",
    )


def merged(events):
    """Events of one target that end where the next begins (Table 6's escalation: tolerable,
    then intolerable) as one: what a motor unit alone (no high level) reports."""
    out = []
    for e in sorted(events, key=lambda e: (e["fault"], e["detected_at"])):
        if out and out[-1]["fault"] == e["fault"] and out[-1]["cleared_at"] == e["detected_at"]:
            out[-1] = dict(out[-1], cleared_at=e["cleared_at"])
        else:
            out.append(dict(e))
    return out


def reference(wheeldiag, rec, work, name):
    out = os.path.join(work, name + "-diagnosis")
    run([wheeldiag, "--quiet", "diagnose", rec, "--out", out, "--no-plots"])
    with open(os.path.join(out, "diagnosis.json")) as f:
        return json.load(f)["events"]


def motor_run(fmu, log, stop, dt):
    inp = np.zeros(len(log), dtype=[(n, np.float64) for n in ["time"] + MOTOR_IN] + [("degraded", np.bool_)])
    for n in ["time"] + MOTOR_IN:
        inp[n] = log[n]
    outputs = [f"fault.{s}" for s in SLOTS] + ["r13", "r14", "L1", "L2"]
    return simulate_fmu(
        fmu, start_time=0.0, stop_time=stop, output_interval=dt, input=inp, output=outputs
    )


def equality(args, fmus, work):
    w = args.wheeldiag
    # A vehicle recording: the motor units, then the vehicle unit on their outputs.
    for scenario in args.vehicle_scenarios:
        name = os.path.splitext(os.path.basename(scenario))[0]
        sim = os.path.join(work, name)
        run([w, "--quiet", "simulate", scenario, "--out", sim, "--record", "--no-plots"])
        rec = os.path.join(sim, "record")
        ref = reference(w, rec, work, name)
        meta = os.path.join(rec, "meta.toml")
        for v in ["2", "3"]:
            mfmu = os.path.join(work, f"{name}-motor{v}.fmu")
            vfmu = os.path.join(work, f"{name}-vehicle{v}.fmu")
            run([w, "--quiet", "fmu", "motor", "--fmi", v, "--out", mfmu, "--meta", meta])
            run([w, "--quiet", "fmu", "vehicle", "--fmi", v, "--out", vfmu, "--meta", meta])
            md = read_model_description(mfmu)
            dt_m = md.defaultExperiment.stepSize and float(md.defaultExperiment.stepSize)
            dt_v = float(read_model_description(vfmu).defaultExperiment.stepSize)
            vlog = read_csv(os.path.join(rec, "vehicle.csv"))
            stop = float(vlog["time"][-1]) + dt_v
            low = {}
            for wheel in WHEELS:
                mlog = read_csv(os.path.join(rec, f"motor_{wheel}.csv"))
                if name in args.no_motor_runs:
                    # No motor fault in this recording (the reference has none): the motor
                    # units' statuses are 0 throughout, and simulating them is the longest
                    # part of the check.
                    low[wheel] = {"time": mlog["time"], **{f"fault.{s}": np.zeros(len(mlog), np.int32) for s in SLOTS}}
                    continue
                res = motor_run(mfmu, mlog, float(mlog["time"][-1]) + dt_m, dt_m)
                low[wheel] = res
                ours = []
                for s in SLOTS:
                    ours += events_of(res, f"fault.{s}", f"motor.{wheel}.{s}")
                want = merged([e for e in ref if e["fault"] in {f"motor.{wheel}.{s}" for s in SLOTS}])
                compare(
                    f"FMI {v}.0 motor unit on {name}/motor_{wheel}", ours, want, dt_m, tolerability=False
                )
            # The vehicle unit's input: the vehicle log with each motor unit's outputs held
            # (the value at the last motor communication point at or before each row).
            names = ["time"] + VEHICLE_IN + [f"lowlevel.{wh}.{s}" for wh in WHEELS for s in SLOTS]
            dtypes = [(n, np.float64) for n in ["time"] + VEHICLE_IN] + [
                (n, np.int32) for n in names[1 + len(VEHICLE_IN):]
            ]
            inp = np.zeros(len(vlog), dtype=dtypes)
            for n in ["time"] + VEHICLE_IN:
                inp[n] = vlog[n]
            for wh in WHEELS:
                r = low[wh]
                idx = np.searchsorted(r["time"], vlog["time"] + 1e-9, side="right") - 1
                idx = np.clip(idx, 0, len(r) - 1)
                for s in SLOTS:
                    inp[f"lowlevel.{wh}.{s}"] = r[f"fault.{s}"][idx]
            vout = [f"fault.{t}" for t in targets(vfmu)]
            res = simulate_fmu(
                vfmu, start_time=0.0, stop_time=stop, output_interval=dt_v, input=inp, output=vout
            )
            ours = []
            for col in vout:
                ours += events_of(res, col, col[len("fault."):])
            compare(f"FMI {v}.0 vehicle unit on {name} (with the four motor units)", ours, ref, dt_v)
            # The same rows set exactly (fmpy's raw interface, no input interpolation): the
            # high-level events are then exactly the reference's (within rounding), the
            # motor-sensor events within the vehicle step at which their status arrives.
            ours = raw_vehicle(vfmu, os.path.join(work, f"unzip-{name}-vehicle{v}"), inp, vout, dt_v)
            low_level = lambda e: e["fault"].split(".")[-1] in SLOTS
            compare(
                f"FMI {v}.0 vehicle unit on {name}, rows set exactly: high-level events",
                [e for e in ours if not low_level(e)], [e for e in ref if not low_level(e)], 1e-9,
            )
            compare(
                f"FMI {v}.0 vehicle unit on {name}, rows set exactly: motor-sensor events",
                [e for e in ours if low_level(e)], [e for e in ref if low_level(e)], dt_v,
            )
    # A motor-bench recording: the motor unit alone is the whole diagnosis.
    for scenario in args.bench_scenarios:
        name = os.path.splitext(os.path.basename(scenario))[0]
        sim = os.path.join(work, name)
        run([w, "--quiet", "simulate", scenario, "--out", sim, "--record", "--no-plots"])
        rec = os.path.join(sim, "record")
        ref = reference(w, rec, work, name)
        for v in ["2", "3"]:
            mfmu = os.path.join(work, f"{name}-motor{v}.fmu")
            run([w, "--quiet", "fmu", "motor", "--fmi", v, "--out", mfmu, "--meta", os.path.join(rec, "meta.toml")])
            dt_m = float(read_model_description(mfmu).defaultExperiment.stepSize)
            mlog = read_csv(os.path.join(rec, "motor_bench.csv"))
            res = motor_run(mfmu, mlog, float(mlog["time"][-1]) + dt_m, dt_m)
            ours = []
            for s in SLOTS:
                ours += events_of(res, f"fault.{s}", f"motor.bench.{s}")
            compare(f"FMI {v}.0 motor unit on {name} (bench)", ours, ref, dt_m)


def raw_vehicle(fmu, unzipdir, inp, outputs, dt):
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzipdir)
    u = Unit(fmu, unzipdir, "raw")
    u.init()
    lows = [n for n in inp.dtype.names if n.startswith("lowlevel.")]
    set_int = u.fmu.setInt32 if u.v3 else u.fmu.setInteger
    low_vrs = [u.vr[n] for n in lows]
    prev = [0] * len(outputs)
    began = [None] * len(outputs)
    events = []
    for row in inp:
        t = float(row["time"])
        u.set_real(VEHICLE_IN, [float(row[c]) for c in VEHICLE_IN])
        set_int(low_vrs, [int(row[n]) for n in lows])
        u.step(t, dt)
        now = u.get_int(outputs)
        for j, (a, b) in enumerate(zip(prev, now)):
            if a == b:
                continue
            if a != 0 and began[j] is not None:
                began[j]["cleared_at"] = t
                events.append(began[j])
                began[j] = None
            if b != 0:
                began[j] = {"fault": outputs[j][len("fault."):], "tolerable": b == 1, "detected_at": t, "cleared_at": None}
        prev = now
    events += [e for e in began if e is not None]
    u.free()
    return events


def targets(fmu):
    md = read_model_description(fmu)
    return [v.name[len("fault."):] for v in md.modelVariables if v.name.startswith("fault.")]


class Unit:
    """One instance through fmpy's raw interface, FMI 2.0 or 3.0 alike."""

    def __init__(self, fmu, unzipdir, name="u", guid=None):
        md = read_model_description(fmu)
        self.md = md
        self.v3 = md.fmiVersion.startswith("3")
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages = []
        cls = FMU3Slave if self.v3 else FMU2Slave
        mid = md.coSimulation.modelIdentifier
        self.fmu = cls(guid=guid or md.guid, unzipDirectory=unzipdir, modelIdentifier=mid, instanceName=name)
        if self.v3:
            def log(env, status, category, message):
                self.messages.append(message.decode())
            self.fmu.instantiate(logMessage=log)
        else:
            from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, calloc, free
            def log(env, instance, status, category, message):
                self.messages.append(message.decode())
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(log)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self._cb = cb
            self.fmu.instantiate(callbacks=cb)

    def setup(self, start=0.0):
        if self.v3:
            self.fmu.enterInitializationMode(startTime=start)
        else:
            self.fmu.setupExperiment(startTime=start)
            self.fmu.enterInitializationMode()

    def init(self, start=0.0):
        self.setup(start)
        self.fmu.exitInitializationMode()

    def set_real(self, names, values):
        vrs = [self.vr[n] for n in names]
        (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(vrs, list(values))

    def get_real(self, names):
        vrs = [self.vr[n] for n in names]
        return (self.fmu.getFloat64 if self.v3 else self.fmu.getReal)(vrs)

    def get_int(self, names):
        vrs = [self.vr[n] for n in names]
        return (self.fmu.getInt32 if self.v3 else self.fmu.getInteger)(vrs)

    def step(self, t, h):
        self.fmu.doStep(t, h)

    def get_state(self):
        return self.fmu.getFMUState() if self.v3 else self.fmu.getFMUstate()

    def set_state(self, s):
        (self.fmu.setFMUState if self.v3 else self.fmu.setFMUstate)(s)

    def free(self):
        self.fmu.fmi3FreeInstance(self.fmu.component) if self.v3 else self.fmu.fmi2FreeInstance(self.fmu.component)


def error_status(f):
    """The status of a call that must fail: fmpy raises FMICallException (status >= Error)."""
    try:
        f()
    except FMICallException as e:
        return e.status
    except Exception as e:  # instantiation failures
        return str(e)
    return None


def call_order(fmus, work):
    for v in ["2", "3"]:
        fmu = fmus[f"motor{v}"]
        d = os.path.join(work, f"unzip-motor{v}")
        with zipfile.ZipFile(fmu) as z:
            z.extractall(d)
        u = Unit(fmu, d)
        st = error_status(lambda: u.step(0.0, 5e-5))
        check(f"FMI {v}.0: doStep before initialisation -> error", st == 3, st)
        u.fmu.reset()
        st = error_status(lambda: u.fmu.exitInitializationMode())
        check(f"FMI {v}.0: exitInitializationMode before enter -> error", st == 3, st)
        u.fmu.reset()
        st = error_status(lambda: u.set_real(["motor.r"], [-1.0]))
        check(f"FMI {v}.0: motor.r = -1 -> error", st == 3 and any("motor.r" in m for m in u.messages), (st, u.messages[-1:]))
        u.fmu.reset()
        st = error_status(lambda: u.set_real(["motor_dt"], [float("nan")]))
        check(f"FMI {v}.0: motor_dt = NaN -> error", st == 3, st)
        u.fmu.reset()
        st = error_status(lambda: u.set_real(["r13"], [1.0]))
        check(f"FMI {v}.0: setting an output -> error", st == 3, st)
        u.fmu.reset()
        # Bad value reference, wrong type.
        st = error_status(lambda: (u.fmu.setFloat64 if u.v3 else u.fmu.setReal)([99999], [1.0]))
        check(f"FMI {v}.0: unknown value reference -> error", st == 3, st)
        u.fmu.reset()
        st = error_status(lambda: u.get_int(["r13"]))
        check(f"FMI {v}.0: Integer getter on a Real -> error", st == 3, st)
        u.fmu.reset()
        # After initialisation: parameters are fixed; the time must match; steps <= period.
        u.init()
        st = error_status(lambda: u.set_real(["motor.r"], [0.01]))
        check(f"FMI {v}.0: parameter after initialisation -> error", st == 3, st)
        u.fmu.reset()
        u.init()
        st = error_status(lambda: u.step(0.5, 5e-5))
        check(f"FMI {v}.0: doStep at a wrong communication point -> error", st == 3, st)
        u.fmu.reset()
        u.init()
        st = error_status(lambda: u.step(0.0, 1e-3))
        check(f"FMI {v}.0: step longer than the sample period -> error", st == 3, st)
        # After an error only getters, reset, set state, free: a step is refused...
        st = error_status(lambda: u.step(0.0, 5e-5))
        check(f"FMI {v}.0: doStep in the error state -> error", st == 3, st)
        # ...and reset gives a working instance back.
        u.fmu.reset()
        u.init()
        u.set_real(MOTOR_IN, [1.0, -0.5, 0.1, 50.0, 1.0, 10.0])
        for k in range(20):
            u.step(k * 5e-5, 5e-5)
        r = u.get_real(["r13", "r14"])
        check(f"FMI {v}.0: reset after errors -> steps again", all(math.isfinite(x) for x in r), r)
        # Inconsistent parameters are refused when initialisation ends.
        vfmu = fmus[f"vehicle{v}"]
        dv = os.path.join(work, f"unzip-vehicle{v}")
        with zipfile.ZipFile(vfmu) as z:
            z.extractall(dv)
        vu = Unit(vfmu, dv)
        vu.setup()
        vu.set_real(["model.sprung_mass"], [1e5])
        st = error_status(lambda: vu.fmu.exitInitializationMode())
        check(f"FMI {v}.0: sprung_mass > mass -> error at exitInitializationMode", st == 3 and any("sprung_mass" in m for m in vu.messages), (st, vu.messages[-1:]))
        vu.fmu.reset()
        st = error_status(lambda: (vu.fmu.setInt32 if vu.v3 else vu.fmu.setInteger)([vu.vr["lowlevel.fl.current_a"]], [7]))
        check(f"FMI {v}.0: low-level status 7 -> error", st == 3, st)
        vu.free()
        # A wrong GUID: instantiation fails (no instance), the process lives on.
        st = error_status(lambda: Unit(fmu, d, guid="{00000000-0000-0000-0000-000000000000}"))
        check(f"FMI {v}.0: wrong GUID -> no instance", isinstance(st, str), st)
        u.free()


def isolation(fmus, work, rec):
    """Two instances of one library on two drives, stepped in turn, against each alone; and a
    saved state restored."""
    logs = {w: read_csv(os.path.join(rec, f"motor_{w}.csv")) for w in ["fl", "fr"]}
    n = min(len(logs["fl"]), 11000)  # 0.55 s: the fl phase-a fault from 0.5 s, confirmed at 0.51
    outs = ["fault.current_a", "fault.current_b", "fault.position"]
    for v in ["2", "3"]:
        fmu = fmus[f"motor{v}"]
        d = os.path.join(work, f"unzip-motor{v}")

        def trace(units):
            for u in units.values():
                u.init()
            rows = {w: [] for w in units}
            for k in range(n):
                t = float(logs["fl"]["time"][k])
                for w, u in units.items():
                    row = logs[w][k]
                    u.set_real(MOTOR_IN, [float(row[c]) for c in MOTOR_IN])
                    u.step(t, 5e-5)
                    rows[w].append(tuple(u.get_real(["r13", "r14"])) + tuple(u.get_int(outs)))
            return rows

        both = trace({"fl": Unit(fmu, d, "a"), "fr": Unit(fmu, d, "b")})
        alone = {}
        for w in ["fl", "fr"]:
            alone.update(trace({w: Unit(fmu, d, w)}))
        same = all(both[w] == alone[w] for w in ["fl", "fr"])
        differ = both["fl"] != both["fr"] and any(r[2] != 0 for r in both["fl"])
        check(f"FMI {v}.0: two instances in one process give what each gives alone (bit for bit)", same and differ, (same, differ))
        # Get/SetFMUstate: run to k0, save, run to k1, restore, rerun to k1.
        u = Unit(fmu, d, "s")
        u.init()
        k0, k1 = 9000, 10600
        row = lambda k: [float(logs["fl"][k][c]) for c in MOTOR_IN]
        for k in range(k0):
            u.set_real(MOTOR_IN, row(k))
            u.step(float(logs["fl"]["time"][k]), 5e-5)
        s = u.get_state()
        first = []
        for k in range(k0, k1):
            u.set_real(MOTOR_IN, row(k))
            u.step(float(logs["fl"]["time"][k]), 5e-5)
            first.append(tuple(u.get_real(["r13", "r14"])) + tuple(u.get_int(outs)))
        u.set_state(s)
        again = []
        for k in range(k0, k1):
            u.set_real(MOTOR_IN, row(k))
            u.step(float(logs["fl"]["time"][k]), 5e-5)
            again.append(tuple(u.get_real(["r13", "r14"])) + tuple(u.get_int(outs)))
        check(f"FMI {v}.0: a restored FMU state gives the same outputs again", first == again and any(r[2] for r in first), len(first))


# Table 6's escalation: the rr phase-a sensor's gain fault is isolated by the low level
# (tolerable), then the high level confirms the rr torque deviation it causes and the event
# goes on as intolerable.
ESCALATION = """name = "fmu-check-rr-current-a-gain"
description = "rr phase-a current sensor gain 0.3 from 0.5 s to 1.8 s at 60 km/h, throttle 0.3: tolerable, then intolerable (Table 6)"
duration = 2.0
seed = 1
[initial]
vx = 16.667
[driver]
throttle = 0.3
[[fault]]
target = "motor.rr.current_a"
kind = "gain"
value = 0.3
start = 0.5
end = 1.8
"""


def cosim(fmus, work, rec, ref):
    """A co-simulation master (Jacobi, one communication step = the motor period): four motor
    units and the vehicle unit wired as docs/fmu.md says, including flag.W -> degraded. The
    vehicle unit's events are those of `wheeldiag diagnose`; the rr motor unit's own status
    follows Table 6 (1, then 2 once the vehicle unit flags the rr drive)."""
    mlogs = {w: read_csv(os.path.join(rec, f"motor_{w}.csv")) for w in WHEELS}
    vlog = read_csv(os.path.join(rec, "vehicle.csv"))
    for v in ["2", "3"]:
        mf, vf = fmus[f"motor{v}"], fmus[f"vehicle{v}"]
        dm, dv = os.path.join(work, f"cosim-motor{v}"), os.path.join(work, f"cosim-vehicle{v}")
        for f, d in [(mf, dm), (vf, dv)]:
            with zipfile.ZipFile(f) as z:
                z.extractall(d)
        motors = {w: Unit(mf, dm, w) for w in WHEELS}
        veh = Unit(vf, dv, "vehicle")
        for u in list(motors.values()) + [veh]:
            u.init()
        h = 5e-5
        per = 20
        outs = [f"fault.{t}" for t in targets(vf)]
        flags = [f"flag.{w}" for w in WHEELS]
        get_bool = lambda u, names: (u.fmu.getBoolean)([u.vr[n] for n in names])
        set_bool = lambda u, names, x: (u.fmu.setBoolean)([u.vr[n] for n in names], x)
        set_int = (veh.fmu.setInt32 if veh.v3 else veh.fmu.setInteger)
        low_vrs = [veh.vr[f"lowlevel.{w}.{s}"] for w in WHEELS for s in SLOTS]
        prev = [0] * len(outs)
        began = [None] * len(outs)
        events = []
        rr_status = []
        n = len(mlogs["fl"])
        for k in range(n):
            t = k * h
            # Outputs at t (of the steps that ended at t), then inputs at t, then the steps.
            flag = get_bool(veh, flags)
            status = []
            for w in WHEELS:
                status += motors[w].get_int([f"fault.{s}" for s in SLOTS])
            rr_status.append(status[9])
            now = veh.get_int(outs)
            for j, (a, b) in enumerate(zip(prev, now)):
                if a == b:
                    continue
                at = t - h  # the step that produced them began one step ago
                if a != 0 and began[j] is not None:
                    began[j]["cleared_at"] = at
                    events.append(began[j])
                    began[j] = None
                if b != 0:
                    began[j] = {"fault": outs[j][len("fault."):], "tolerable": b == 1, "detected_at": at, "cleared_at": None}
            prev = now
            for i, w in enumerate(WHEELS):
                row = mlogs[w][k]
                motors[w].set_real(MOTOR_IN, [float(row[c]) for c in MOTOR_IN])
                set_bool(motors[w], ["degraded"], [bool(flag[i])])
            if k % per == 0 and k // per < len(vlog):
                row = vlog[k // per]
                veh.set_real(VEHICLE_IN, [float(row[c]) for c in VEHICLE_IN])
            set_int(low_vrs, status)
            for w in WHEELS:
                motors[w].step(t, h)
            veh.step(t, h)
        events += [e for e in began if e is not None]
        compare(f"FMI {v}.0 co-simulation of 4 motor units + vehicle unit at 50 us (flag -> degraded)", events, ref, h)
        seq = [x for i, x in enumerate(rr_status) if i == 0 or rr_status[i - 1] != x]
        check(f"FMI {v}.0 co-simulation: the rr motor unit's status goes 0, 1, 2, 0 (Table 6 through degraded)", seq == [0, 1, 2, 0], seq)
        for u in list(motors.values()) + [veh]:
            u.free()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--wheeldiag", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--vehicle-scenarios", nargs="+", default=["scenarios/paper/vehicle-fl-current-a.toml", "scenarios/paper/fig6-throttle-0.2.toml"])
    ap.add_argument("--bench-scenarios", nargs="+", default=["scenarios/paper/fig9-ac6-torque-control.toml"])
    ap.add_argument("--no-motor-runs", nargs="*", default=["fig6-throttle-0.2"], help="vehicle scenarios without motor faults whose motor units are not simulated")
    args = ap.parse_args()
    work = args.work
    os.makedirs(work, exist_ok=True)
    escalation = os.path.join(work, "fmu-check-rr-current-a-gain.toml")
    with open(escalation, "w") as f:
        f.write(ESCALATION)
    args.vehicle_scenarios = args.vehicle_scenarios + [escalation]
    fmus = {}
    for unit in ["motor", "vehicle"]:
        for v in ["2", "3"]:
            path = os.path.join(work, f"{unit}{v}.fmu")
            run([args.wheeldiag, "--quiet", "fmu", unit, "--fmi", v, "--out", path])
            fmus[f"{unit}{v}"] = path
            problems = validate_fmu(path)
            check(f"validate_fmu {unit} FMI {v}.0: no problems", problems == [], problems)
    call_order(fmus, work)
    equality(args, fmus, work)
    isolation(fmus, work, os.path.join(work, "vehicle-fl-current-a", "record"))
    esc = os.path.join(work, "fmu-check-rr-current-a-gain")
    cosim(fmus, work, os.path.join(esc, "record"), reference(args.wheeldiag, os.path.join(esc, "record"), work, "cosim"))
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
