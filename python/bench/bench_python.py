"""Speed of the Python package (BENCHMARKS.md, issue 15): the streaming Diagnoser's step_motor
called from a Python loop, and batch diagnose of numpy arrays against the CLI on the same
recording.

    python python/bench/bench_python.py --recording DIR --cli PATH/TO/wheeldiag [--reps 5]
    python python/bench/bench_python.py --recording DIR --only step --calls N   # for callgrind

DIR is a vehicle recording (``wheeldiag simulate FILE --record``); the bench part uses its
``motor_fl`` log on a motor-bench diagnoser of the same motor. Wall times are medians of
``--reps`` repetitions (the machine is shared: the spread is printed too).
"""

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

import wheeldiag

COLS = ["t", "ia", "ib", "theta", "omega_r", "vd", "vq"]


def rows_of(frame):
    cols = [frame[c].to_numpy(dtype=float).tolist() for c in COLS]
    return list(zip(*cols))


def step_loop(d, wheel, rows):
    """Wall and CPU time (this thread's: on a shared machine the wall time includes the time
    other processes held the core) of calling `d.step_motor` once per row."""
    step = d.step_motor
    wall, cpu = time.perf_counter(), time.thread_time()
    for r in rows:
        step(wheel, *r)
    return time.perf_counter() - wall, time.thread_time() - cpu


def empty_loop(rows):
    """The same loop calling a Python function that does nothing (the loop's own cost)."""

    def f(w, t, ia, ib, theta, omega_r, vd, vq):
        return None

    wall, cpu = time.perf_counter(), time.thread_time()
    for r in rows:
        f("fl", *r)
    return time.perf_counter() - wall, time.thread_time() - cpu


def median_spread(xs):
    return statistics.median(xs), min(xs), max(xs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--recording", type=Path, required=True)
    ap.add_argument("--cli", type=Path)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--only", choices=["step", "diagnose"])
    ap.add_argument("--calls", type=int, help="step_motor calls (default: the whole motor log)")
    args = ap.parse_args()
    rec = args.recording
    meta = (rec / "meta.toml").read_text()

    if args.only in (None, "step"):
        rows = rows_of(pd.read_csv(rec / "motor_fl.csv"))
        if args.calls:
            rows = (rows * (args.calls // len(rows) + 1))[: args.calls]
            # strictly increasing times for repeated rows
            dt = rows[1][0] - rows[0][0]
            rows = [(k * dt,) + r[1:] for k, r in enumerate(rows)]
        n = len(rows)
        res = {"bench": [], "vehicle": [], "empty": []}
        for _ in range(args.reps):
            b = wheeldiag.Diagnoser.bench(motor="ac6-100kw-ipmsm", inverter={"dead_time": 2e-6})
            res["bench"].append(step_loop(b, "bench", rows))
            v = wheeldiag.Diagnoser(meta)
            res["vehicle"].append(step_loop(v, "fl", rows))
            res["empty"].append(empty_loop(rows))
        for k, xs in res.items():
            wall = median_spread([w / n for w, _ in xs])
            cpu = median_spread([c / n for _, c in xs])
            print(
                f"step_motor {k:8}: wall {1e9 * wall[0]:5.0f} ns per call (min {1e9 * wall[1]:.0f}), "
                f"cpu {1e9 * cpu[0]:5.0f} ns (min {1e9 * cpu[1]:.0f}); {n} calls"
            )

    if args.only in (None, "diagnose"):
        vehicle = pd.read_csv(rec / "vehicle.csv")
        motors = {p.stem[len("motor_"):]: pd.read_csv(p) for p in sorted(rec.glob("motor_*.csv"))}
        arrays_v = {c: vehicle[c].to_numpy() for c in vehicle}
        arrays_m = {w: {c: m[c].to_numpy() for c in m} for w, m in motors.items()}
        times = {"arrays": [], "frames": [], "folder": [], "cli": []}
        want = wheeldiag.diagnose(rec)
        for _ in range(args.reps):
            t0 = time.perf_counter()
            got = wheeldiag.diagnose(vehicle=arrays_v, motors=arrays_m, meta=rec / "meta.toml")
            times["arrays"].append(time.perf_counter() - t0)
            assert got["events"] == want["events"]
            t0 = time.perf_counter()
            wheeldiag.diagnose(vehicle=vehicle, motors=motors, meta=rec / "meta.toml")
            times["frames"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            wheeldiag.diagnose(rec)
            times["folder"].append(time.perf_counter() - t0)
            if args.cli:
                with tempfile.TemporaryDirectory() as tmp:
                    t0 = time.perf_counter()
                    subprocess.run(
                        [str(args.cli), "--quiet", "diagnose", str(rec), "--out", f"{tmp}/o", "--no-plots"],
                        check=True,
                    )
                    times["cli"].append(time.perf_counter() - t0)
        for k, xs in times.items():
            if xs:
                m, lo, hi = median_spread(xs)
                print(f"diagnose {k:7}: {m:7.3f} s (min {lo:.3f}, max {hi:.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
