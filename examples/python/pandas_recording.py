"""Load a recording with pandas and diagnose it.

A recording folder (spec/channels.md: ``vehicle.csv``, ``motor_W.csv``, ``meta.toml``) read into
DataFrames, one channel a column, then diagnosed from the frames. Without an argument the
example makes its recording first: a short run of the seed paper's figure 5 (the rear-right
drive loses 30 % of its torque at 5 s), recorded by ``wheeldiag.simulate(..., record=True)``
and written out as CSV; or give any recording folder, e.g. one of ``wheeldiag simulate FILE
--record`` or of the foreign-plant harness
(crates/session/tests/fixtures/foreign/gem-table4-ia-offset-25).

    python examples/python/pandas_recording.py [RECORDING] [--duration 6.0]
"""

import argparse
import re
import sys
import tempfile
from pathlib import Path

import pandas as pd

import wheeldiag

REPO = Path(__file__).resolve().parents[2]


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(v)


def write_meta(meta, path):
    """A flat meta dict (values and one level of tables) as meta.toml."""
    lines = [f"{k} = {toml_value(v)}" for k, v in meta.items() if not isinstance(v, dict)]
    for k, table in meta.items():
        if isinstance(table, dict):
            lines.append(f"\n[{k}]")
            lines += [f'"{name}" = {toml_value(v)}' for name, v in table.items()]
    path.write_text("\n".join(lines) + "\n")


def make_recording(dir, duration):
    """Simulates figure 5 for `duration` s and writes its recording as CSV into `dir`."""
    text = (REPO / "scenarios" / "paper" / "fig5-throttle-0.2.toml").read_text()
    text = re.sub(r"(?m)^duration = .*$", f"duration = {duration}", text, count=1)
    run = wheeldiag.simulate(text, record=True)
    dir.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(run.vehicle).to_csv(dir / "vehicle.csv", index=False)
    for wheel, log in run.motors.items():
        pd.DataFrame(log).to_csv(dir / f"motor_{wheel}.csv", index=False)
    write_meta(run.meta, dir / "meta.toml")
    print(f"recorded {run.name} ({duration} s): live diagnosis {[e['fault'] for e in run.events]}")
    return run


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("recording", nargs="?", type=Path, help="a recording folder")
    ap.add_argument("--duration", type=float, default=6.0, help="s simulated without RECORDING")
    args = ap.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        rec = args.recording
        live = None
        if rec is None:
            rec = Path(tmp) / "record"
            live = make_recording(rec, args.duration)
        vehicle = pd.read_csv(rec / "vehicle.csv") if (rec / "vehicle.csv").is_file() else None
        motors = {p.stem[len("motor_"):]: pd.read_csv(p) for p in sorted(rec.glob("motor_*.csv"))}
        if vehicle is not None:
            print(f"vehicle.csv: {len(vehicle)} rows, {vehicle['t'].iloc[-1]:.3f} s")
            print(vehicle[["t", "ax", "vx", "omega_rr", "torque_cmd_rr"]].describe().loc[["mean", "max"]])
        for wheel, m in motors.items():
            print(f"motor_{wheel}.csv: {len(m)} rows")

        diagnosis = wheeldiag.diagnose(vehicle=vehicle, motors=motors, meta=rec / "meta.toml")
        events = pd.DataFrame(diagnosis["events"])
        print(f"diagnosis of {diagnosis['scenario']} ({diagnosis['duration']:.3f} s):")
        print(events.to_string() if len(events) else "  no fault diagnosed")
        same = diagnosis == wheeldiag.diagnose(rec)
        print("same as diagnosing the folder:", same)
        if live is not None:
            print("same events as the live run:", diagnosis["events"] == live.events)
            return 0 if same and diagnosis["events"] == live.events else 1
        return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
