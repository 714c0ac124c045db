"""Foreign-plant harness (issue 12): recordings from gym-electric-motor, motulator and CommonRoad,
replayed by `wheeldiag diagnose`, scored per spec/diagnosis-output.md, and compared with our own
plant at the same operating points. Run through scripts/foreign.sh (which makes the venv)."""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cases  # noqa: E402
import drives  # noqa: E402
import recording  # noqa: E402
import score  # noqa: E402
import vehicles  # noqa: E402

# gem and gymnasium warn about a missing Jacobian and a degenerate observation bound: harmless.
warnings.filterwarnings("ignore", category=UserWarning)

SEED = 12  # noise seed base (issue 12); each recording adds its index


def log(msg):
    print(msg, flush=True)


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        raise RuntimeError(f"command failed ({r.returncode}): {' '.join(map(str, cmd))}\n{r.stderr.strip()}")
    return r


def diagnose(wd, rec, out):
    run([wd, "diagnose", str(rec), "--out", str(out), "--no-plots", "-q"])
    return json.loads((Path(out) / "diagnosis.json").read_text())


def inverter_table_accepted(wd):
    """Whether the binary accepts `[inverter] dead_time` in meta.toml (new key landing on main):
    a tiny recording is replayed once."""
    with tempfile.TemporaryDirectory() as tmp:
        rec = Path(tmp) / "rec"
        rec.mkdir()
        (rec / "meta.toml").write_text('kind = "motor-bench"\n[motor]\npreset = "lab-pmsm"\n[inverter]\ndead_time = 0.0\n')
        (rec / "motor_bench.csv").write_text(
            "t,ia,ib,theta,omega_r,vd,vq\n" + "".join(f"{k * 5e-5:.6f},0,0,0,0,0,0\n" for k in range(20))
        )
        r = subprocess.run([wd, "diagnose", str(rec), "--out", str(Path(tmp) / "out"), "--no-plots", "-q"], capture_output=True, text=True)
        if r.returncode == 0:
            return True
        if "inverter" in r.stderr:
            return False
        raise RuntimeError(f"wheeldiag diagnose failed on a probe recording: {r.stderr.strip()}")


def window_stats(trace_path, start, end, names, level=None):
    """Per residual: the largest |r| / threshold in [start, end] (with |r| and the threshold
    there), largest first: how far a fault's residuals got."""
    a = np.genfromtxt(trace_path, delimiter=",", names=True)
    m = (a["t"] >= start) & (a["t"] <= end)
    out = []
    for r in names:
        col = (level or {}).get(r, r)
        v = np.abs(a[col][m])
        th = a["th" + r[1:]][m]
        ok = th > 0
        if not np.any(ok):
            continue
        ratio = np.where(ok, v / np.where(ok, th, 1.0), 0.0)
        k = int(np.argmax(ratio))
        out.append(dict(residual=r, ratio=round(float(ratio[k]), 3), value=round(float(v[k]), 4), threshold=round(float(th[k]), 4), at=float(a["t"][m][k])))
    out.sort(key=lambda x: -x["ratio"])
    return out


def annotate(sc, trace_path, names, level=None, top=3):
    """Adds each fault's window residuals, and each false alarm's residuals at its time."""
    for f in sc["faults"]:
        f["window"] = window_stats(trace_path, f["start"], f["end"], names, level)[:top]
    for a in sc["false_alarms"]:
        t = a["detected_at"]
        a["window"] = window_stats(trace_path, t - 0.05, t, names, level)[:top]


# --- drives ------------------------------------------------------------------------------


def own_drive_scenario(name, motor, op, duration):
    """Our own plant at the same operating point: a motor-bench scenario under torque control with
    the same torque request and dyno speed."""
    p = drives.motor_params(motor)
    ref = []
    for k, (t, v) in enumerate(op["torque"]):
        if k > 0:
            ref.append((max(t - 1e-4, ref[-1][0] + 1e-6), ref[-1][1]))
        ref.append((t, v))
    ref.append((duration, ref[-1][1]))
    tbl = lambda rows: "[" + ", ".join(f"[{t!r}, {v!r}]" for t, v in rows) + "]"
    lines = [
        f'name = "{name}"',
        f'description = "our own plant at the operating point of the foreign recording {name}"',
        'kind = "motor-bench"',
        f"duration = {duration!r}",
        "seed = 1",
        "",
        "[motor]",
        f'preset = "{p["preset"]}"',
    ]
    if "voltage_use" in op:
        lines.append(f"voltage_headroom = {op['voltage_use']!r}")
    lines += [
        "",
        "[bench]",
        'control = "torque"',
        f"reference = {tbl(ref)}",
        f"speed = {tbl(op['speed'])}",
        "",
    ]
    return "\n".join(lines)


def low_trace(path):
    a = np.genfromtxt(path, delimiter=",", names=True)
    return a


def drive_peaks(trace_path, skip=0.0):
    a = low_trace(trace_path)
    m = a["t"] >= skip
    out = {}
    for r in ("r13", "r14"):
        v = np.abs(a[r][m])
        k = int(np.nanargmax(v))
        th = a["th" + r[1:]][m][k]
        out[r] = dict(peak=float(v[k]), at=float(a["t"][m][k]), threshold=float(th), ratio=float(v[k] / th) if th > 0 else None)
    return out


def recorded_one_step(p, rec_dir, delay):
    """The one-step prediction check of FOREIGN-PLANTS.md on the recording's own rows: d-q
    currents from the measured phase currents and angle (d-on-a), eq. 30 one step ahead."""
    a = np.genfromtxt(Path(rec_dir) / "motor_bench.csv", delimiter=",", names=True)
    th = a["theta"]
    ia, ib = a["ia"], a["ib"]
    i_al = ia
    i_be = (ia + 2 * ib) / math.sqrt(3)
    i_d = i_al * np.cos(th) + i_be * np.sin(th)
    i_q = -i_al * np.sin(th) + i_be * np.cos(th)
    d = dict(i_d=i_d, i_q=i_q, vd=a["vd"], vq=a["vq"], omega_m=a["omega_r"], voltage_delay_samples=delay)
    ed, eq = drives.one_step_error(p, d)
    return max(ed, eq)


def run_drives(args, wd, out, inverter, results):
    for idx, (sim, motor, opname, dur, which) in enumerate(cases.drive_cases(args.mode)):
        base = f"{sim}-{motor}-{opname}"
        op = cases.drive_op(motor, opname, dur)
        t0 = time.time()
        p, d = drives.run(sim, motor, op, dur)
        sim_s = time.time() - t0
        truth_err = drives.one_step_error(p, d)
        variants = [("clean", [])] + cases.drive_faults(motor, dur, which)
        own_name = f"own-{motor}-{opname}"
        own_dir = out / "own" / own_name
        if not (own_dir / "trace").exists():
            (out / "own").mkdir(parents=True, exist_ok=True)
            sc = out / "own" / f"{own_name}.toml"
            sc.write_text(own_drive_scenario(own_name, motor, op, dur))
            run([wd, "simulate", str(sc), "--out", str(own_dir), "--no-plots", "-q"])
        own_peaks = drive_peaks(own_dir / "trace" / "lowlevel_bench.csv")
        for vi, (vname, faults) in enumerate(variants):
            name = f"{base}-{vname}"
            rec = out / "rec" / name
            comment = f"{sim} {motor} motor ({p['preset']}), {opname}, {dur} s" + (
                "; faults injected into the logs: " + ", ".join(f"{f['target']} {f['kind']} {f['value']} [{f['start']}, {f['end']}] s" for f in faults)
                if faults else "; clean"
            )
            recording.write_drive_recording(rec, name, sim, p, d, faults, SEED + 100 * idx + vi, inverter, comment)
            diag = diagnose(wd, rec, out / "diag" / name)
            sc = score.score(diag["events"], faults, diag["duration"])
            annotate(sc, out / "diag" / name / "trace" / "lowlevel_bench.csv", ["r13", "r14"], level={"r13": "level13", "r14": "level14"})
            entry = dict(
                plant=f"{sim}-{motor}",
                kind="drive",
                sim=sim,
                motor=motor,
                op=opname,
                variant=vname,
                name=name,
                duration=dur,
                faults=faults,
                events=diag["events"],
                score=sc,
                sim_seconds=round(sim_s, 1),
            )
            if not faults:
                entry["peaks"] = drive_peaks(out / "diag" / name / "trace" / "lowlevel_bench.csv")
                entry["own"] = dict(name=own_name, peaks=own_peaks)
                entry["one_step_error_truth"] = [round(x, 4) for x in truth_err]
                entry["one_step_error_recorded"] = round(recorded_one_step(p, rec, d["voltage_delay_samples"]), 3)
            results.append(entry)
            log(f"  {name}: {score.line(sc)}" + (f"  peaks r13 {entry['peaks']['r13']['peak']:.2f} r14 {entry['peaks']['r14']['peak']:.2f} A (own {own_peaks['r13']['peak']:.2f}, {own_peaks['r14']['peak']:.2f})" if not faults else ""))
        log(f"  ({base}: simulated in {sim_s:.1f} s)")


# --- vehicles ----------------------------------------------------------------------------

HIGH = [f"r{i}" for i in range(1, 13)]


def high_peaks(trace_path, skip=0.0):
    a = np.genfromtxt(trace_path, delimiter=",", names=True)
    m = a["t"] >= skip
    out = {}
    for r in HIGH:
        v = np.abs(a[r][m])
        th = a["th" + r[1:]][m]
        ratio = np.where(th > 0, v / np.where(th > 0, th, 1.0), np.nan)
        if np.all(np.isnan(ratio)):
            out[r] = None
            continue
        k = int(np.nanargmax(ratio))
        out[r] = dict(ratio=float(ratio[k]), at=float(a["t"][m][k]), value=float(a[r][m][k]), threshold=float(th[k]))
    worst = max((v["ratio"] for v in out.values() if v), default=None)
    return dict(residuals=out, worst=worst)


def own_vehicle_scenario(name, man, d):
    ts = np.arange(0.0, d + 1e-9, 0.05)
    steer = [(float(t), float(man["steer"](t))) for t in ts]
    # drop repeated values to keep the table short
    keep = [steer[0]] + [s for i, s in enumerate(steer[1:-1], 1) if not (s[1] == steer[i - 1][1] == steer[i + 1][1])] + [steer[-1]]
    tbl = lambda rows: "[" + ", ".join(f"[{t!r}, {v!r}]" for t, v in rows) + "]"
    return "\n".join([
        f'name = "{name}"',
        f'description = "our own plant (e-class-sedan) in the manoeuvre of the foreign recording {man["name"]}"',
        f"duration = {d!r}",
        "seed = 1",
        "",
        "[initial]",
        f"vx = {man['v0']!r}",
        "",
        "[driver]",
        f"speed = {tbl(man['speed'])}",
        f"steer = {tbl(keep)}",
        "",
    ])


def run_vehicles(args, wd, out, results):
    for idx, (veh, manname, dur, variants, stock) in enumerate(cases.vehicle_cases(args.mode)):
        man = cases.manoeuvre(manname, dur)
        base = f"cr{veh}-{manname}" + ("-stock-tyre" if stock else "")
        t0 = time.time()
        truth = vehicles.simulate(veh, man, dur, stock_tyre=stock)
        sim_s = time.time() - t0
        own_name = f"own-vehicle-{manname}"
        own_dir = out / "own" / own_name
        if not (own_dir / "trace").exists():
            (out / "own").mkdir(parents=True, exist_ok=True)
            sc = out / "own" / f"{own_name}.toml"
            sc.write_text(own_vehicle_scenario(own_name, man, dur))
            run([wd, "simulate", str(sc), "--out", str(own_dir), "--no-plots", "-q"])
        own = high_peaks(own_dir / "trace" / "residuals.csv")
        own_settled = high_peaks(own_dir / "trace" / "residuals.csv", skip=1.0)
        for vi, (vname, faults, resim) in enumerate([("clean", [], False)] + variants):
            name = f"{base}-{vname}"
            if resim:
                t1 = time.time()
                tr = vehicles.simulate(veh, man, dur, torque_faults=faults, stock_tyre=stock)
                sim_s += time.time() - t1
                log_faults = [f for f in faults if not f["target"].startswith("motor.")]
            else:
                tr = truth
                log_faults = faults
            rec = out / "rec" / name
            rec.mkdir(parents=True, exist_ok=True)
            logs = vehicles.vehicle_logs(tr, log_faults, SEED + 1000 + 100 * idx + vi)
            recording.write_csv_nan_empty(rec / "vehicle.csv", logs, vehicles.VEHICLE_COLUMNS)
            comment = f"{manname}, {dur} s" + (
                "; faults: " + ", ".join(f"{f['target']} {f['kind']} {f['value']:.4g} [{f['start']}, {f['end']}] s" for f in faults)
                if faults else "; clean"
            )
            (rec / "meta.toml").write_text(vehicles.vehicle_meta(name, veh, comment, stock))
            diag = diagnose(wd, rec, out / "diag" / name)
            sc = score.score(diag["events"], faults, diag["duration"])
            annotate(sc, out / "diag" / name / "trace" / "residuals.csv", HIGH)
            entry = dict(
                plant=f"commonroad-v{veh}",
                kind="vehicle",
                vehicle=veh,
                op=manname + ("-stock-tyre" if stock else ""),
                variant=vname,
                name=name,
                duration=dur,
                faults=faults,
                events=diag["events"],
                score=sc,
                sim_seconds=round(sim_s, 1),
            )
            if not faults:
                tp = out / "diag" / name / "trace" / "residuals.csv"
                entry["peaks"] = high_peaks(tp)
                entry["peaks_settled"] = high_peaks(tp, skip=1.0)
                entry["own"] = dict(name=own_name, peaks=own, peaks_settled=own_settled)
            results.append(entry)
            extra = ""
            if not faults:
                extra = f"  worst |r|/th {entry['peaks']['worst']:.2f} (after 1 s {entry['peaks_settled']['worst']:.2f}; own {own['worst']:.2f}, {own_settled['worst']:.2f})"
            log(f"  {name}: {score.line(sc)}{extra}")
        log(f"  ({base}: simulated in {sim_s:.1f} s)")


# --- fixtures ----------------------------------------------------------------------------


def write_fixtures(wd_unused, out, inverter):
    """A small clean and a small faulty gem Table 4 recording for a no-Python regression test."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    dur = 0.2
    op = dict(torque=[(0.0, 0.0), (0.01, 100.0)], speed=[(0.0, 150.0), (dur, 150.0)], base_speed=292.0)
    p, d = drives.run("gem", "table4", op, dur)
    sets = {
        "gem-table4-clean": [],
        "gem-table4-ia-offset-25": [dict(target="motor.bench.current_a", kind="offset", value=25.0, start=0.1, end=0.2)],
    }
    for i, (name, faults) in enumerate(sets.items()):
        rec = out / name
        if rec.exists():
            shutil.rmtree(rec)
        comment = "gem Table 4 motor, 100 N m at 150 rad/s, 0.2 s" + ("; " + json.dumps(faults) if faults else "; clean")
        recording.write_drive_recording(rec, name, "gem", p, d, faults, SEED + i, inverter, comment)
        (out / f"{name}.faults.json").write_text(json.dumps(dict(recording=name, faults=faults), indent=2) + "\n")
        log(f"wrote {rec} ({sum(f.stat().st_size for f in rec.iterdir()) / 1e6:.2f} MB)")


# --- main --------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--short", dest="mode", action="store_const", const="short")
    g.add_argument("--full", dest="mode", action="store_const", const="full")
    ap.set_defaults(mode="short")
    ap.add_argument("--wheeldiag", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--check", action="store_true", help="exit 1 when a criterion of issue 12 fails")
    ap.add_argument("--only", choices=["drives", "vehicles"], help="run one half (development)")
    ap.add_argument("--write-fixtures", metavar="DIR")
    args = ap.parse_args()
    wd = str(Path(args.wheeldiag).resolve())
    started = time.time()
    inverter = inverter_table_accepted(wd)
    if args.write_fixtures:
        write_fixtures(wd, args.write_fixtures, inverter)
        return 0
    out = Path(args.out)
    for sub in ("rec", "diag", "own"):
        if (out / sub).exists():
            shutil.rmtree(out / sub)
    out.mkdir(parents=True, exist_ok=True)
    log(f"== foreign plants ({args.mode}); wheeldiag {wd}; inverter table {'[inverter]' if inverter else '[motor] (fallback)'}")
    results = []
    if args.only in (None, "drives"):
        log("== drives: gym-electric-motor and motulator")
        run_drives(args, wd, out, inverter, results)
    if args.only in (None, "vehicles"):
        log("== vehicles: CommonRoad multi-body, vehicles 1 and 3")
        run_vehicles(args, wd, out, results)
    wall = time.time() - started
    summary = score.summarise(results, args.mode, wd, inverter, wall)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    md = score.markdown(summary)
    (out / "summary.md").write_text(md)
    print(md)
    log(f"== wrote {out}/summary.json, summary.md ({wall:.0f} s)")
    if args.check and not summary["criteria"]["all_pass"]:
        log("FAIL: foreign plants: a criterion of issue 12 fails (see summary.md)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
