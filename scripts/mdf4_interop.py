#!/usr/bin/env python3
"""MDF4 interoperability of wheeldiag with asammdf, the reference Python MDF library (issue 6).

Run by scripts/mdf4-interop.sh, which makes the virtual environment and builds the binaries.
Checks, each with exact f64 equality (NaN where a sample is missing), exit status 1 on any
mismatch:

1. asammdf -> wheeldiag, data types: a log of float64/float32/int16 with a linear conversion/
   uint8/int64/uint32 channels, invalidation bits and NaN values, written by asammdf with
   compression 0, 1 and 2 and small data blocks (so ##DL, ##HL, ##DZ and transposed ##DZ
   appear), read through `log_dump` (wheeldiag_logs::open).
2. asammdf -> wheeldiag, recordings: the CSV recording of a simulated drive converted to MDF4 by
   asammdf (vehicle.mf4 and motor_W.mf4, `t` as master, missing GPS samples as invalidation
   bits), compressions 0/1/2; `log_dump` must give the CSV's values, and `wheeldiag diagnose`
   of the converted folder the same events and residual trace as the diagnosis of the CSV one.
3. wheeldiag -> asammdf: `simulate --record --format mf4` of the same scenario; asammdf must
   read the values of the CSV recording, with `t` as the master channel.

`--write-fixtures DIR` writes the small test fixtures of crates/logs/tests (check 1's
layout, 64 rows) instead.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from asammdf import MDF, Signal

UNITS = {
    "t": "s", "ax": "m/s^2", "ay": "m/s^2", "yaw_rate": "rad/s", "vx": "m/s", "vx_gps": "m/s",
    "steer": "rad", "ia": "A", "ib": "A", "theta": "rad", "omega_r": "rad/s", "vd": "V", "vq": "V",
}

SCENARIO = """
name = "mdf4-interop"
duration = 0.4
seed = 11

[initial]
vx = 12.0

[driver]
throttle = 0.3
steer = 0.01

[[fault]]
target = "sensor.yaw_rate"
kind = "offset"
value = 0.2
start = 0.1
end = 0.3
"""

failures: list[str] = []


def fail(msg: str) -> None:
    failures.append(msg)
    print("MISMATCH:", msg, file=sys.stderr)


# ---- the data-type log (check 1 and the committed fixtures) ----

TYPES_ROWS = 64


def types_columns(n: int = TYPES_ROWS) -> dict[str, np.ndarray]:
    """Expected physical values by channel; NaN where missing. Mirrored in the Rust test."""
    i = np.arange(n)
    f64 = i * 0.25 - 3.0
    f64[i % 10 == 3] = np.nan  # invalidation bit
    nan = i * 1.5
    nan[i % 7 == 0] = np.nan  # a NaN value, no invalidation bit
    return {
        "t": i * 0.01,
        "f64": f64,
        "f32": (np.arange(n, dtype=np.float32) * np.float32(0.1)).astype(np.float64),
        "i16_lin": 0.5 * (i * 7 - 100) + 1.0,
        "u8": (i % 256).astype(np.float64),
        "i64": ((i - 32) * 1_000_000_007).astype(np.float64),
        "u32": (i * i * 1000).astype(np.float64),
        "nan": nan,
    }


def write_types(path: Path, compression: int, n: int = TYPES_ROWS) -> None:
    i = np.arange(n)
    t = i * 0.01
    m = ("t", 1)
    inv = i % 10 == 3
    nan = i * 1.5
    nan[i % 7 == 0] = np.nan
    signals = [
        Signal(i * 0.25 - 3.0, t, name="f64", unit="m", master_metadata=m, invalidation_bits=inv),
        Signal(np.arange(n, dtype=np.float32) * np.float32(0.1), t, name="f32", master_metadata=m),
        Signal((i * 7 - 100).astype(np.int16), t, name="i16_lin", conversion={"a": 0.5, "b": 1.0},
               master_metadata=m),
        Signal((i % 256).astype(np.uint8), t, name="u8", master_metadata=m),
        Signal(((i - 32) * 1_000_000_007).astype(np.int64), t, name="i64", master_metadata=m),
        Signal((i * i * 1000).astype(np.uint32), t, name="u32", master_metadata=m),
        Signal(nan, t, name="nan", master_metadata=m),
    ]
    mdf = MDF(version="4.10")
    # Small data blocks: the 64 rows span several, listed by a ##DL (under a ##HL if zipped).
    mdf.configure(write_fragment_size=1024)
    mdf.append(signals)
    mdf.save(path, overwrite=True, compression=compression)
    mdf.close()


# ---- helpers ----

def read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    cols = {h: np.empty(len(rows) - 1) for h in header}
    for r, row in enumerate(rows[1:]):
        for h, v in zip(header, row):
            cols[h][r] = float(v) if v.strip() else math.nan
    return cols


def log_dump(tool: Path, path: Path) -> dict[str, np.ndarray]:
    out = subprocess.run([str(tool), str(path)], check=True, capture_output=True, text=True)
    lines = out.stdout.splitlines()
    header = lines[0].split(",")
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]]).reshape(-1, len(header))
    return {h: data[:, k] for k, h in enumerate(header)}


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit-exact equality of two f64 arrays, NaN equal to NaN."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        return False
    na, nb = np.isnan(a), np.isnan(b)
    return bool(np.array_equal(na, nb) and np.array_equal(a[~na].view(np.uint64), b[~nb].view(np.uint64)))


def compare(what: str, got: dict[str, np.ndarray], want: dict[str, np.ndarray]) -> None:
    if list(got) != list(want):
        fail(f"{what}: channels {list(got)} != {list(want)}")
        return
    for name in want:
        if not same(got[name], want[name]):
            g, w = np.asarray(got[name]), np.asarray(want[name])
            bad = [k for k in range(min(len(g), len(w))) if not same(g[k:k + 1], w[k:k + 1])][:3]
            fail(f"{what}: channel {name}: {len(g)} vs {len(w)} values, first differences at rows {bad}")


def asammdf_read(path: Path) -> dict[str, np.ndarray]:
    """All channels of the file's one channel group by asammdf, NaN where invalid."""
    mdf = MDF(path)
    group = mdf.groups[0]
    out: dict[str, np.ndarray] = {}
    master = None
    for k, ch in enumerate(group.channels):
        sig = mdf.get(ch.name, 0, k, ignore_invalidation_bits=True)
        x = np.asarray(sig.samples, dtype=np.float64).copy()
        if sig.invalidation_bits is not None:
            x[np.asarray(sig.invalidation_bits, dtype=bool)] = np.nan
        if ch.channel_type == 2:
            master = ch.name
        out[ch.name] = x
    mdf.close()
    if master != "t":
        fail(f"{path}: master channel is {master!r}, expected 't'")
    return out


def csv_to_mf4(src: Path, dst: Path, compression: int) -> None:
    cols = read_csv(src)
    t = cols["t"]
    signals = []
    for name, x in cols.items():
        if name == "t":
            continue
        missing = np.isnan(x)
        signals.append(Signal(np.where(missing, 0.0, x), t, name=name, unit=UNITS.get(name, ""),
                              master_metadata=("t", 1),
                              invalidation_bits=missing if missing.any() else None))
    mdf = MDF(version="4.10")
    mdf.append(signals)
    mdf.save(dst, overwrite=True, compression=compression)
    mdf.close()


def run(args: list[str]) -> None:
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"{' '.join(args)} exited {p.returncode}: {p.stderr.strip()}")
        raise SystemExit(report())


def events(folder: Path):
    return json.loads((folder / "diagnosis.json").read_text())["events"]


def report() -> int:
    if failures:
        print(f"mdf4 interop: {len(failures)} mismatches", file=sys.stderr)
        return 1
    print("mdf4 interop: all checks passed")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--wheeldiag", type=Path)
    ap.add_argument("--log-dump", type=Path)
    ap.add_argument("--work", type=Path, default=Path("/tmp/wheeldiag-mdf4-interop"))
    ap.add_argument("--write-fixtures", type=Path, metavar="DIR")
    a = ap.parse_args()

    if a.write_fixtures:
        a.write_fixtures.mkdir(parents=True, exist_ok=True)
        for c in (0, 1, 2):
            write_types(a.write_fixtures / f"asammdf_types_c{c}.mf4", c)
        return 0

    work = a.work
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)

    # 1. data types, compression 0/1/2
    want = types_columns()
    for c in (0, 1, 2):
        f = work / f"types_c{c}.mf4"
        write_types(f, c)
        compare(f"asammdf's own read of {f.name}", asammdf_read(f), want)
        compare(f"wheeldiag's read of {f.name}", log_dump(a.log_dump, f), want)
    print("1. asammdf-written data types (compression 0, 1, 2): read by wheeldiag")

    # 2. a simulated recording, CSV, converted by asammdf, replayed
    scenario = work / "s.toml"
    scenario.write_text(SCENARIO)
    live = work / "live"
    run([str(a.wheeldiag), "simulate", str(scenario), "--out", str(live), "--record", "--no-plots"])
    rec = live / "record"
    logs = sorted(p.name for p in rec.glob("*.csv"))
    replay_csv = work / "replay-csv"
    run([str(a.wheeldiag), "diagnose", str(rec), "--out", str(replay_csv), "--no-plots"])
    for c in (0, 1, 2):
        folder = work / f"asammdf-c{c}"
        folder.mkdir()
        shutil.copy(rec / "meta.toml", folder / "meta.toml")
        for name in logs:
            dst = folder / name.replace(".csv", ".mf4")
            csv_to_mf4(rec / name, dst, c)
            compare(f"wheeldiag's read of asammdf's {dst.name} (compression {c})",
                    log_dump(a.log_dump, dst), read_csv(rec / name))
        out = work / f"replay-c{c}"
        run([str(a.wheeldiag), "diagnose", str(folder), "--out", str(out), "--no-plots"])
        if events(out) != events(replay_csv):
            fail(f"diagnose of asammdf's logs (compression {c}): events differ from the CSV replay")
        if (out / "trace/residuals.csv").read_bytes() != (replay_csv / "trace/residuals.csv").read_bytes():
            fail(f"diagnose of asammdf's logs (compression {c}): residual trace differs from the CSV replay")
    print(f"2. asammdf-written recordings ({', '.join(logs)}; compression 0, 1, 2): "
          f"same values and same diagnosis as the CSV recording")

    # 3. wheeldiag's MDF4 recording read by asammdf
    live_mf4 = work / "live-mf4"
    run([str(a.wheeldiag), "simulate", str(scenario), "--out", str(live_mf4), "--record",
         "--format", "mf4", "--no-plots"])
    for name in logs:
        f = live_mf4 / "record" / name.replace(".csv", ".mf4")
        if not f.exists():
            fail(f"simulate --format mf4 did not write {f}")
            continue
        compare(f"asammdf's read of wheeldiag's {f.name}", asammdf_read(f), read_csv(rec / name))
    print("3. wheeldiag-written recording: read by asammdf with the CSV recording's values")
    return report()


if __name__ == "__main__":
    sys.exit(main())
