#!/usr/bin/env python3
"""Logs as real loggers write them (issue 18): wheeldiag against files made by outside tools.

Run by scripts/logs-interop.sh, which makes the virtual environment (asammdf, cantools,
python-can, pinned) and builds the binary. A simulated drive is recorded as CSV and replayed:
the reference events. Then the same recording, written by the outside tools, must replay to
the same events (same target, kind and level; times within one sample of the slowest channel
involved: the vehicle period, or the GPS period for `sensor.vx_gps`):

1. MDF4 as loggers write it (asammdf 8.8.28): ONE file holding the vehicle and the four
   motors, in channel groups at their own rates (IMU and wheels at 1 kHz, GPS at 10 Hz with
   only its fixes, each motor at 20 kHz), every master named `time`, compressed (transposed
   deflate, MDF 4.10; deflate, MDF 4.20); conversions as CANape writes them (linear,
   rational), an enum with a value-to-text table and a VLSD string that are not used.
2. CAN logs (cantools 45.1.0 encodes, python-can 4.6.1 writes BLF and ASC) of the vehicle
   channels, with a DBC written here: Intel and Motorola, signed and unsigned, factor and
   offset, a 64-bit float, a multiplexed message, an extended identifier; the GPS message sent
   only at its fixes. The motor logs stay CSV. CAN carries quantised values: the replay must
   also give exactly the events of the CSV replay of the values cantools decodes from the
   frames (the same recording as the bus carries it).
3. Named errors, no panic: a damaged multi-group MDF4 file, a DBC that does not match the log,
   a map naming a signal the DBC does not have.

`--write-fixtures DIR` writes the multi-group fixtures of crates/logs/tests/fixtures instead.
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

import can
import cantools
import numpy as np
from asammdf import MDF, Signal

SCENARIO = """
name = "logs-interop"
duration = 4.0
seed = 1

[initial]
vx = 5.5556

[driver]
throttle = 0.2

[[fault]]
target = "sensor.yaw_rate"
kind = "offset"
value = 0.05
start = 1.0
end = 1.5

[[fault]]
target = "sensor.ax"
kind = "offset"
value = 9.8
start = 2.0
end = 2.5

[[fault]]
target = "sensor.wheel_speed.fl"
kind = "offset"
value = 0.8763
start = 3.0
end = 3.5
"""

WHEELS = ["fl", "fr", "rl", "rr"]
VEHICLE_DT = 1e-3
GPS_DT = 0.1

failures: list[str] = []


def fail(msg: str) -> None:
    failures.append(msg)
    print("MISMATCH:", msg, file=sys.stderr)


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    cols = {h: np.empty(len(rows) - 1) for h in header}
    for r, row in enumerate(rows[1:]):
        for h, v in zip(header, row):
            cols[h][r] = float(v) if v.strip() else math.nan
    return cols


def write_csv(path: Path, cols: dict[str, np.ndarray]) -> None:
    names = list(cols)
    n = len(cols[names[0]])
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for i in range(n):
            w.writerow(["" if math.isnan(cols[c][i]) else repr(float(cols[c][i])) for c in names])


def run(args: list[str], expect_ok: bool = True) -> subprocess.CompletedProcess:
    p = subprocess.run(args, capture_output=True, text=True)
    if expect_ok and p.returncode != 0:
        fail(f"{' '.join(args)} exited {p.returncode}: {p.stderr.strip()}")
        raise SystemExit(report())
    return p


def events(folder: Path) -> list[dict]:
    return json.loads((folder / "diagnosis.json").read_text())["events"]


def same_events(what: str, got: list[dict], want: list[dict]) -> None:
    """Same events (target, kind, level, order); times within one sample of the slowest
    channel involved."""
    key = lambda e: {k: v for k, v in e.items() if not isinstance(v, float)}
    if [key(e) for e in got] != [key(e) for e in want]:
        fail(f"{what}: events differ:\n  got  {got}\n  want {want}")
        return
    for g, w in zip(got, want):
        tol = GPS_DT if "vx_gps" in json.dumps(w) else VEHICLE_DT
        for k, v in w.items():
            if isinstance(v, float) and abs(g[k] - v) > tol + 1e-9:
                fail(f"{what}: event {w} at {k} = {g[k]} (more than {tol} s off)")
    print(f"   {what}: {len(got)} events, as the CSV replay")


def report() -> int:
    if failures:
        print(f"logs interop: {len(failures)} mismatches", file=sys.stderr)
        return 1
    print("logs interop: all checks passed")
    return 0


# ---- 1. multi-group MDF4 ----


def fix_rows(gps: np.ndarray) -> np.ndarray:
    """Rows at which a GPS fix arrived: the first valid row, then every GPS period (two fixes
    in a row may hold the same value, so a change of value does not find them all)."""
    valid = np.nonzero(~np.isnan(gps))[0]
    if len(valid) == 0:
        return valid
    step = round(GPS_DT / VEHICLE_DT)
    return np.arange(valid[0], len(gps), step)


def write_groups_mdf(rec: Path, dst: Path, version: str, compression: int) -> None:
    """The recording as a logger writes it: one file, one channel group per rate."""
    v = read_csv(rec / "vehicle.csv")
    t = v["t"]
    imu = [
        # CANape-style conversions, exact in binary: raw 2 x with a linear 0.5, raw 4 x with a
        # rational x / 4.
        Signal(v["ax"] * 2.0, t, name="LongAccel_raw", unit="m/s^2", conversion={"a": 0.5, "b": 0.0}),
        Signal(v["ay"] * 4.0, t, name="LatAccel_raw", unit="m/s^2",
               conversion={"P1": 0.0, "P2": 1.0, "P3": 0.0, "P4": 0.0, "P5": 0.0, "P6": 4.0}),
        Signal(v["yaw_rate"], t, name="yaw_rate", unit="rad/s"),
        Signal(v["vx"], t, name="vx", unit="m/s"),
        Signal(v["steer"], t, name="steer", unit="rad"),
        Signal((np.arange(len(t)) // 250 % 3).astype(np.uint8), t, name="DriveMode",
               conversion={"val_0": 0, "text_0": b"ECO", "val_1": 1, "text_1": b"NORMAL",
                           "val_2": 2, "text_2": b"SPORT", "default": b"?"}),
    ]
    wheels = [Signal(v[f"omega_{w}"], t, name=f"omega_{w}", unit="rad/s") for w in WHEELS]
    wheels += [Signal(v[f"torque_cmd_{w}"], t, name=f"torque_cmd_{w}", unit="N*m") for w in WHEELS]
    k = fix_rows(v["vx_gps"])
    gps = [
        Signal(v["vx_gps"][k], t[k], name="vx_gps", unit="m/s"),
        Signal(np.array([b"3D fix"] * len(k)), t[k], name="FixType", encoding="utf-8"),
    ]
    mdf = MDF(version=version)
    mdf.append(imu, acq_name="IMU")
    mdf.append(wheels, acq_name="Wheels")
    mdf.append(gps, acq_name="GPS")
    for w in WHEELS:
        m = read_csv(rec / f"motor_{w}.csv")
        sigs = [Signal(m[c], m["t"], name=f"{c}_{w}") for c in ("ia", "ib", "theta", "omega_r", "vd", "vq")]
        mdf.append(sigs, acq_name=f"Motor {w.upper()}")
    mdf.save(dst, overwrite=True, compression=compression)
    mdf.close()


def groups_folder(rec: Path, folder: Path, version: str, compression: int) -> None:
    folder.mkdir()
    meta = (rec / "meta.toml").read_text()
    meta += '\n[channels]\nax = "LongAccel_raw"\nay = "LatAccel_raw"\n'
    (folder / "meta.toml").write_text(meta)
    write_groups_mdf(rec, folder / "vehicle.mf4", version, compression)
    # One file holds everything: no motor logs beside it.
    mdf = MDF(folder / "vehicle.mf4")
    masters = {g.channels[0].name for g in mdf.groups}
    kinds = {g.channels[0].channel_type for g in mdf.groups}
    mdf.close()
    if masters != {"time"} or kinds != {2}:
        fail(f"{folder}: asammdf wrote masters {masters} of types {kinds}, expected `time` (2)")


# ---- 2. CAN ----

DBC = """VERSION ""

NS_ :

BS_:

BU_: Car

BO_ 768 Gps: 8 Car
 SG_ GpsSpeed : 0|16@1+ (0.002,-10) [-10|121] "m/s" Car

BO_ 784 Speed: 8 Car
 SG_ VehSpeed : 0|64@1- (1,0) [-100|100] "m/s" Car

BO_ 800 Imu: 8 Car
 SG_ LongAccel : 0|16@1- (0.0005,0) [-16|16] "m/s2" Car
 SG_ LatAccel : 16|16@1- (0.0005,0) [-16|16] "m/s2" Car
 SG_ YawRate : 39|16@0- (5E-005,0) [-1.6|1.6] "rad/s" Car
 SG_ SteerAngle : 55|16@0- (1E-005,0) [-0.3|0.3] "rad" Car

BO_ 816 Wheels: 8 Car
 SG_ WheelMux M : 0|8@1+ (1,0) [0|1] "" Car
 SG_ WhlSpd_FL m0 : 8|24@1+ (0.0001,-100) [-100|1500] "rad/s" Car
 SG_ WhlSpd_FR m0 : 32|24@1+ (0.0001,-100) [-100|1500] "rad/s" Car
 SG_ WhlSpd_RL m1 : 8|24@1+ (0.0001,-100) [-100|1500] "rad/s" Car
 SG_ WhlSpd_RR m1 : 32|24@1+ (0.0001,-100) [-100|1500] "rad/s" Car

BO_ 2566914880 TorqueCmd: 8 Car
 SG_ TrqCmd_FL : 7|16@0- (0.05,0) [-1600|1600] "N.m" Car
 SG_ TrqCmd_FR : 23|16@0- (0.05,0) [-1600|1600] "N.m" Car
 SG_ TrqCmd_RL : 39|16@0- (0.05,0) [-1600|1600] "N.m" Car
 SG_ TrqCmd_RR : 55|16@0- (0.05,0) [-1600|1600] "N.m" Car

SIG_VALTYPE_ 784 VehSpeed : 2;
"""

CAN_MAP = {
    "vx_gps": "Gps.GpsSpeed",
    "vx": "VehSpeed",
    "ax": "Imu.LongAccel",
    "ay": "LatAccel",
    "yaw_rate": "YawRate",
    "steer": "SteerAngle",
    "omega_fl": "WhlSpd_FL",
    "omega_fr": "WhlSpd_FR",
    "omega_rl": "WhlSpd_RL",
    "omega_rr": "WhlSpd_RR",
    "torque_cmd_fl": "TrqCmd_FL",
    "torque_cmd_fr": "TrqCmd_FR",
    "torque_cmd_rl": "TrqCmd_RL",
    "torque_cmd_rr": "TrqCmd_RR",
}

# Frames of one 1 ms bus cycle, in order, 20 us apart; the GPS message only at its fixes.
CYCLE = [
    ("Gps", None, ["vx_gps"]),
    ("Speed", None, ["vx"]),
    ("Imu", None, ["ax", "ay", "yaw_rate", "steer"]),
    ("Wheels", 0, ["omega_fl", "omega_fr"]),
    ("Wheels", 1, ["omega_rl", "omega_rr"]),
    ("TorqueCmd", None, [f"torque_cmd_{w}" for w in WHEELS]),
]
SLOT = 20e-6


def can_frames(rec: Path) -> list[can.Message]:
    db = cantools.database.load_string(DBC, database_format="dbc")
    v = read_csv(rec / "vehicle.csv")
    fixes = set(fix_rows(v["vx_gps"]).tolist())
    out = []
    for i, t in enumerate(v["t"]):
        for slot, (name, mux, ours) in enumerate(CYCLE):
            if name == "Gps" and i not in fixes:
                continue
            msg = db.get_message_by_name(name)
            vals = {CAN_MAP[c].split(".")[-1]: float(v[c][i]) for c in ours}
            if any(math.isnan(x) for x in vals.values()):
                continue
            if mux is not None:
                vals["WheelMux"] = mux
            data = msg.encode(vals, scaling=True, strict=False)
            out.append(can.Message(timestamp=float(t) + slot * SLOT, arbitration_id=msg.frame_id,
                                   is_extended_id=msg.is_extended_frame, data=data, channel=0))
    return out


def decoded_csv(rec: Path, frames: list[can.Message], dst: Path) -> None:
    """The vehicle log as the bus carries it: each row's values decoded by cantools from its
    frames (held, as a logger would, for the GPS)."""
    db = cantools.database.load_string(DBC, database_format="dbc")
    v = read_csv(rec / "vehicle.csv")
    out = {c: v[c].copy() for c in v}
    by_sig = {sig.split(".")[-1]: ours for ours, sig in CAN_MAP.items()}
    row = -1
    t = v["t"]
    for m in frames:
        while row + 1 < len(t) and m.timestamp >= t[row + 1] - 1e-9:
            row += 1
        d = db.decode_message(m.arbitration_id, m.data, decode_choices=False)
        for s, x in d.items():
            if s in by_sig:
                out[by_sig[s]][row] = float(x)
    # The GPS value is held between fixes, as in the CSV.
    g = out["vx_gps"]
    fixes = fix_rows(v["vx_gps"])
    held = np.full(len(t), np.nan)
    for a, b in zip(fixes, list(fixes[1:]) + [len(t)]):
        held[a:b] = g[a]
    out["vx_gps"] = held
    write_csv(dst, out)


def can_folder(rec: Path, folder: Path, log_name: str, frames: list[can.Message],
               mapping: dict[str, str] | None = None, dbc: str = DBC) -> None:
    folder.mkdir()
    for w in WHEELS:
        shutil.copy(rec / f"motor_{w}.csv", folder / f"motor_{w}.csv")
    (folder / "car.dbc").write_text(dbc)
    lines = [f'{k} = "{v}"' for k, v in (mapping or CAN_MAP).items()]
    meta = (rec / "meta.toml").read_text()
    meta += f'\n[can]\nlog = "{log_name}"\ndbc = "car.dbc"\n[can.channels]\n' + "\n".join(lines) + "\n"
    (folder / "meta.toml").write_text(meta)
    path = folder / log_name
    if log_name.endswith(".blf"):
        with can.BLFWriter(path) as w:
            for m in frames:
                w.on_message_received(m)
    else:
        with can.ASCWriter(path) as w:
            for m in frames:
                w.on_message_received(m)


# ---- fixtures ----


def write_group_fixtures(dst: Path) -> None:
    """Three channel groups at 1 kHz, 10 Hz and 100 Hz (crates/logs/src/mf4/groups_tests.rs)."""
    dst.mkdir(parents=True, exist_ok=True)
    for version, compression, name in (("4.00", 0, "asammdf_groups_v400.mf4"),
                                       ("4.10", 2, "asammdf_groups_v410_c2.mf4"),
                                       ("4.20", 1, "asammdf_groups_v420_c1.mf4")):
        n = 200
        i = np.arange(n)
        t = i * 1e-3
        imu = [
            Signal(i * 0.01 - 1.0, t, name="ax", unit="m/s^2", invalidation_bits=i % 17 == 5),
            Signal((i * 3 - 300).astype(np.int16), t, name="yaw_raw", conversion={"a": 0.001, "b": 0.0},
                   unit="rad/s"),
        ]
        tg = np.arange(2) * 0.1 + 0.0205
        gps = [
            Signal(np.array([12.5, 12.75], dtype=np.float32), tg, name="vx_gps", unit="m/s"),
            Signal(np.array([b"fix", b"no fix yet"]), tg, name="fix_text", encoding="utf-8"),
        ]
        ts = np.arange(20) * 0.01 + 0.003
        k = np.arange(20)
        state = [
            Signal((k % 4).astype(np.uint8), ts, name="gear",
                   conversion={"val_0": 0, "text_0": b"P", "val_1": 1, "text_1": b"R",
                               "val_2": 2, "text_2": b"N", "default": b"D"}),
            Signal((k * 10).astype(np.int16), ts, name="temp",
                   conversion={"P1": 0.0, "P2": 1.0, "P3": 0.0, "P4": 0.0, "P5": 0.0, "P6": 4.0}),
        ]
        mdf = MDF(version=version)
        mdf.append(imu, acq_name="IMU")
        mdf.append(gps, acq_name="GPS")
        mdf.append(state, acq_name="State")
        mdf.save(dst / name, overwrite=True, compression=compression)
        mdf.close()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--wheeldiag", type=Path)
    ap.add_argument("--work", type=Path, default=Path("/tmp/wheeldiag-logs-interop"))
    ap.add_argument("--write-fixtures", type=Path, metavar="DIR")
    a = ap.parse_args()
    if a.write_fixtures:
        write_group_fixtures(a.write_fixtures)
        return 0

    work = a.work
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    wd = str(a.wheeldiag)

    scenario = work / "s.toml"
    scenario.write_text(SCENARIO)
    run([wd, "simulate", str(scenario), "--out", str(work / "live"), "--record", "--no-plots"])
    rec = work / "live" / "record"
    run([wd, "diagnose", str(rec), "--out", str(work / "replay-csv"), "--no-plots"])
    want = events(work / "replay-csv")
    if not want:
        fail("the CSV replay found no event: the comparison would prove nothing")

    # 1. multi-group MDF4
    print("1. multi-group MDF4 of asammdf (vehicle and motors in one file, masters `time`):")
    for version, compression in (("4.10", 2), ("4.20", 1)):
        folder = work / f"groups-{version}-c{compression}"
        groups_folder(rec, folder, version, compression)
        out = work / f"replay-groups-{version}"
        p = run([wd, "diagnose", str(folder), "--out", str(out), "--no-plots"])
        if "held between their samples" not in p.stdout or "vx_gps in" not in p.stdout:
            fail(f"diagnose of {folder.name} does not report the held GPS channel: {p.stdout}")
        same_events(f"MDF {version}, compression {compression}", events(out), want)

    # 2. CAN
    print("2. CAN logs of python-can, encoded by cantools with a DBC written here:")
    frames = can_frames(rec)
    quantised = work / "quantised"
    quantised.mkdir()
    for w in WHEELS:
        shutil.copy(rec / f"motor_{w}.csv", quantised / f"motor_{w}.csv")
    shutil.copy(rec / "meta.toml", quantised / "meta.toml")
    decoded_csv(rec, frames, quantised / "vehicle.csv")
    run([wd, "diagnose", str(quantised), "--out", str(work / "replay-quantised"), "--no-plots"])
    want_q = events(work / "replay-quantised")
    for log_name in ("vehicle.blf", "vehicle.asc"):
        folder = work / f"can-{log_name.split('.')[1]}"
        can_folder(rec, folder, log_name, frames)
        out = work / f"replay-{log_name.split('.')[1]}"
        run([wd, "diagnose", str(folder), "--out", str(out), "--no-plots"])
        same_events(f"{log_name} against the CSV of the values the bus carries", events(out), want_q)
        same_events(f"{log_name} against the CSV recording", events(out), want)

    # 3. named errors, no panic
    print("3. named errors:")
    bad = work / "damaged"
    shutil.copytree(work / "groups-4.10-c2", bad)
    data = (bad / "vehicle.mf4").read_bytes()
    (bad / "vehicle.mf4").write_bytes(data[: len(data) * 2 // 3])
    cases = [
        ("a damaged multi-group MDF4 file", bad, "vehicle.mf4: "),
    ]
    other = DBC.replace("BO_ 768 Gps", "BO_ 1768 Gps").replace("BO_ 784 Speed", "BO_ 1784 Speed") \
        .replace("BO_ 800 Imu", "BO_ 1800 Imu").replace("BO_ 816 Wheels", "BO_ 1816 Wheels") \
        .replace("BO_ 2566914880", "BO_ 2566914881").replace("SIG_VALTYPE_ 784", "SIG_VALTYPE_ 1784")
    folder = work / "can-wrong-dbc"
    can_folder(rec, folder, "vehicle.blf", frames, dbc=other)
    cases.append(("a DBC that does not match the log", folder, "does not match"))
    folder = work / "can-absent-signal"
    can_folder(rec, folder, "vehicle.blf", frames, mapping={**CAN_MAP, "ax": "Imu.LongAccl"})
    cases.append(("a map naming an absent signal", folder, "missing channel `Imu.LongAccl (for ax)`"))
    for what, folder, needle in cases:
        p = run([wd, "diagnose", str(folder), "--out", str(work / "err-out"), "--no-plots"], expect_ok=False)
        err = p.stderr.strip()
        if p.returncode == 0:
            fail(f"{what}: diagnose succeeded")
        elif "panicked" in err or needle not in err:
            fail(f"{what}: error without {needle!r}: {err}")
        else:
            print(f"   {what}: {err.splitlines()[-1][:160]}")
    return report()


if __name__ == "__main__":
    sys.exit(main())
