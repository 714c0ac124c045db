"""The Python package against the CLI (issue 15): the same events from `simulate` on the paper
scenarios, `diagnose` of arrays equal to `diagnose` of the folder, the streaming `Diagnoser`
equal to the batch diagnosis sample for sample, bad input raising with the culprit named."""

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import wheeldiag
from conftest import load_json

PAPER = sorted((Path(__file__).resolve().parents[2] / "scenarios" / "paper").glob("*.toml"))
WHEELS = ["fl", "fr", "rl", "rr"]


def shortened(repo, tmp, name, duration, faults=True):
    """A paper scenario with a shorter duration (and without its faults), written to `tmp`."""
    text = (repo / "scenarios" / "paper" / name).read_text()
    if not faults:
        text = text.split("[[fault]]")[0]
    text, n = re.subn(r"(?m)^duration = .*$", f"duration = {duration}", text, count=1)
    assert n == 1
    path = tmp / name
    path.write_text(text)
    return path


@pytest.fixture(scope="session")
def vehicle_rec(repo, tmp_path_factory, cli):
    """A vehicle recording written by the CLI: figure 5 (RR torque loss from 5 s), 5.6 s."""
    tmp = tmp_path_factory.mktemp("vehicle")
    scen = shortened(repo, tmp, "fig5-throttle-0.2.toml", 5.6)
    out = cli.simulate(scen, "vehicle-sim", record=True)
    return scen, out


@pytest.fixture(scope="session")
def bench_rec(repo, tmp_path_factory, cli):
    """A bench recording written by the CLI: figure 9 (three motor-sensor faults), 1.75 s."""
    tmp = tmp_path_factory.mktemp("bench")
    scen = shortened(repo, tmp, "fig9-ac6-torque-control.toml", 1.75)
    out = cli.simulate(scen, "bench-sim", record=True)
    return scen, out


def read_log(path):
    """A log of a recording folder as a DataFrame (empty fields: NaN)."""
    return pd.read_csv(path)


def folder_frames(rec):
    """The logs of a recording folder as DataFrames: (vehicle or None, {wheel: motor})."""
    vehicle = read_log(rec / "vehicle.csv") if (rec / "vehicle.csv").is_file() else None
    motors = {
        p.stem[len("motor_"):]: read_log(p) for p in sorted(rec.glob("motor_*.csv"))
    }
    return vehicle, motors


# --- the package itself ------------------------------------------------------------------


def test_version_is_the_workspace_version(repo):
    cargo = (repo / "Cargo.toml").read_text()
    version = re.search(r'(?m)^version = "([^"]+)"', cargo).group(1)
    assert wheeldiag.__version__ == version


def test_exceptions_are_value_errors():
    for e in (
        wheeldiag.ScenarioError,
        wheeldiag.RecordingError,
        wheeldiag.SampleError,
        wheeldiag.CampaignError,
    ):
        assert issubclass(e, wheeldiag.WheeldiagError)
        assert issubclass(e, ValueError)


def test_presets_list_every_parameter_with_unit_and_source():
    p = wheeldiag.presets()
    assert set(p) == {"vehicle", "motor", "sensors"}
    sedan = p["vehicle"]["e-class-sedan"]
    assert sedan["description"]
    mass = sedan["parameters"]["mass"]
    assert mass["unit"] == "kg" and mass["source"] and mass["value"] > 1000
    assert "ac6-100kw-ipmsm" in p["motor"] and "lab-pmsm" in p["motor"]


# --- simulate ------------------------------------------------------------------------------


@pytest.mark.parametrize("scenario", PAPER, ids=[p.stem for p in PAPER])
def test_simulate_gives_the_cli_diagnosis_on_the_paper_scenarios(scenario, cli):
    want = load_json(cli.simulate(scenario, f"paper-{scenario.stem}") / "diagnosis.json")
    run = wheeldiag.simulate(scenario)
    assert run.diagnosis == want
    assert run.events == want["events"]
    assert run.name == want["scenario"]


def test_a_scenario_as_text_or_dict_is_the_same_run():
    text = """
name = "paper-fig9-ac6-torque-control"
kind = "motor-bench"
duration = 0.8
seed = 1
[motor]
preset = "ac6-100kw-ipmsm"
[bench]
control = "torque"
reference = [[0.0, 0.0], [0.1, 150.0]]
speed = 150.0
[[fault]]
target = "motor.bench.current_a"
kind = "offset"
value = 100.0
start = 0.5
end = 0.7
"""
    from_text = wheeldiag.simulate(text)
    as_dict = {
        "name": "paper-fig9-ac6-torque-control",
        "kind": "motor-bench",
        "duration": 0.8,
        "seed": 1,
        "motor": {"preset": "ac6-100kw-ipmsm"},
        "bench": {"control": "torque", "reference": [[0.0, 0.0], [0.1, 150.0]], "speed": 150.0},
        "fault": [
            {"target": "motor.bench.current_a", "kind": "offset", "value": 100.0,
             "start": 0.5, "end": 0.7},
        ],
    }
    from_dict = wheeldiag.simulate(as_dict)
    assert from_dict.diagnosis == from_text.diagnosis
    assert [e["fault"] for e in from_dict.events] == ["motor.bench.current_a"]
    assert from_dict.kind == "motor-bench" and from_dict.vehicle is None


def test_a_run_holds_the_logs_and_the_truth(repo, tmp_path):
    scen = shortened(repo, tmp_path, "fig5-throttle-0.2.toml", 0.5, faults=False)
    run = wheeldiag.simulate(scen, record=True)
    assert set(run.vehicle) == {
        "t", "ax", "ay", "yaw_rate", "vx", "vx_gps", "steer",
        *[f"omega_{w}" for w in WHEELS], *[f"torque_cmd_{w}" for w in WHEELS],
    }
    assert len(run.vehicle["t"]) == 500
    assert set(run.motors) == set(WHEELS)
    assert list(run.motors["fl"]) == ["t", "ia", "ib", "theta", "omega_r", "vd", "vq"]
    assert len(run.motors["fl"]["t"]) == 10_000
    assert run.motors["fl"]["t"].dtype == np.float64
    # Truth beside the measurement: the plant's speed and the speed sensor agree closely.
    vx, m_vx = run.trace["vehicle"]["vx"], run.trace["vehicle"]["m_vx"]
    assert np.nanmax(np.abs(vx - m_vx)) < 0.5
    assert "iq" in run.trace["motors"]["rr"]
    assert "r1" in run.residuals["vehicle"] and "r13" in run.residuals["motors"]["fl"]
    assert run.meta["kind"] == "vehicle" and run.meta["park"] == "q-on-a"
    # Without record the motor logs are not kept.
    assert wheeldiag.simulate(scen).motors == {}


# --- diagnose: arrays and folders -------------------------------------------------------------


def test_diagnose_of_a_folder_is_the_cli_diagnose(vehicle_rec, cli):
    _, out = vehicle_rec
    want = load_json(cli.diagnose(out / "record", "vehicle-diag") / "diagnosis.json")
    got = wheeldiag.diagnose(out / "record")
    assert got == want
    assert [e["fault"] for e in got["events"]] == ["motor.rr.torque"]
    # ... which is the live run's diagnosis (spec/channels.md).
    assert got["events"] == load_json(out / "diagnosis.json")["events"]


@pytest.mark.parametrize("which", ["vehicle", "bench", "gem-fixture"])
def test_diagnose_on_arrays_equals_diagnose_on_the_folder(which, vehicle_rec, bench_rec, repo):
    rec = {
        "vehicle": vehicle_rec[1] / "record",
        "bench": bench_rec[1] / "record",
        # d-on-a angles, a [motor] dead time: the meta's conventions apply to arrays too.
        "gem-fixture": repo / "crates/session/tests/fixtures/foreign/gem-table4-ia-offset-25",
    }[which]
    folder = wheeldiag.diagnose(rec)
    assert folder["events"], "the recording has faults"
    vehicle, motors = folder_frames(rec)
    # pandas DataFrames ...
    frames = wheeldiag.diagnose(vehicle=vehicle, motors=motors, meta=rec / "meta.toml")
    assert frames == folder
    # ... and dicts of numpy arrays, with the meta as TOML text.
    arrays = wheeldiag.diagnose(
        vehicle=None if vehicle is None else {c: vehicle[c].to_numpy() for c in vehicle},
        motors={w: {c: m[c].to_numpy() for c in m} for w, m in motors.items()},
        meta=(rec / "meta.toml").read_text(),
    )
    assert arrays == folder


def test_a_simulated_run_replays_from_its_arrays(repo, tmp_path):
    scen = shortened(repo, tmp_path, "fig9-ac6-torque-control.toml", 1.75)
    run = wheeldiag.simulate(scen, record=True)
    again = wheeldiag.diagnose(vehicle=run.vehicle, motors=run.motors, meta=run.meta)
    assert again["events"] == run.events
    # A replay ends one measured period after its last row (as `wheeldiag diagnose`): 1.75 to
    # the last bit or two.
    assert again["duration"] == pytest.approx(run.diagnosis["duration"], rel=1e-12)


def test_a_frame_indexed_by_time_counts_its_index(bench_rec):
    rec = bench_rec[1] / "record"
    m = read_log(rec / "motor_bench.csv").set_index("t")
    got = wheeldiag.diagnose(motors={"bench": m}, meta=rec / "meta.toml")
    assert got == wheeldiag.diagnose(rec)


# --- streaming --------------------------------------------------------------------------------


def rows(frame):
    """A DataFrame's columns as Python lists (NaN for missing)."""
    return {c: frame[c].to_numpy(dtype=float).tolist() for c in frame.columns}


def stream_recording(d, vehicle, motors, on_vehicle=None, on_motor=None):
    """Steps `d` through a recording's logs in replay order: at one instant the vehicle sample
    first, then the motors in wheel order. Returns every change the steps returned."""
    changes = []
    v = rows(vehicle) if vehicle is not None else None
    names = [w for w in WHEELS + ["bench"] if w in motors]
    ms = {w: rows(motors[w]) for w in names}
    n = len(ms[names[0]]["t"])
    assert all(len(ms[w]["t"]) == n for w in names)
    j = 0
    nv = len(v["t"]) if v else 0
    cols = ["t", "ia", "ib", "theta", "omega_r", "vd", "vq"]
    step_motor = d.step_motor
    for k in range(n):
        t = ms[names[0]]["t"][k]
        while j < nv and v["t"][j] <= t:
            changes += d.step_vehicle(
                v["t"][j], v["ax"][j], v["ay"][j], v["yaw_rate"][j], v["vx"][j],
                v["vx_gps"][j], v["steer"][j],
                [v[f"omega_{w}"][j] for w in WHEELS],
                [v[f"torque_cmd_{w}"][j] for w in WHEELS],
            )
            if on_vehicle:
                on_vehicle(j, d)
            j += 1
        for w in names:
            m = ms[w]
            changes += step_motor(w, *(m[c][k] for c in cols))
            if on_motor:
                on_motor(w, k, d)
    while j < nv:
        changes += d.step_vehicle(
            v["t"][j], v["ax"][j], v["ay"][j], v["yaw_rate"][j], v["vx"][j], v["vx_gps"][j],
            v["steer"][j], [v[f"omega_{w}"][j] for w in WHEELS],
            [v[f"torque_cmd_{w}"][j] for w in WHEELS],
        )
        if on_vehicle:
            on_vehicle(j, d)
        j += 1
    return changes


def same(a, b):
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def check_changes(changes, events):
    """The changes returned add up to the events: each began once, each cleared one ended."""
    began = [{k: v for k, v in c.items() if k != "change"} for c in changes if c["change"] == "began"]
    ended = [c for c in changes if c["change"] == "ended"]
    assert len(began) == len(events)
    assert len(ended) == sum(e["cleared_at"] is not None for e in events)
    for e in events:
        b = next(x for x in began if x["fault"] == e["fault"] and x["detected_at"] == e["detected_at"])
        assert b["residuals"] == e["residuals"]


def test_streaming_equals_batch_sample_for_sample_on_a_vehicle(vehicle_rec, cli):
    rec = vehicle_rec[1] / "record"
    diag = cli.diagnose(rec, "vehicle-diag")
    high = read_log(diag / "trace" / "residuals.csv")
    low = {w: read_log(diag / "trace" / f"lowlevel_{w}.csv") for w in WHEELS}
    high_rows = high.to_numpy()
    low_rows = {w: f.to_numpy() for w, f in low.items()}
    high_cols, low_cols = list(high.columns), list(low["fl"].columns)
    mismatches = []

    def on_vehicle(j, d):
        r = d.residuals()
        got = [r[c] for c in high_cols]
        if not all(same(float(a), float(b)) for a, b in zip(got, high_rows[j])):
            mismatches.append(("vehicle", j))

    def on_motor(w, k, d):
        if k % 20 == 0:  # lowlevel_W.csv holds every 20th motor sample of a vehicle run
            r = d.residuals()
            got = [r[f"{c}.{w}"] for c in low_cols]
            if not all(same(float(a), float(b)) for a, b in zip(got, low_rows[w][k // 20])):
                mismatches.append((w, k))

    d = wheeldiag.Diagnoser(rec / "meta.toml")
    vehicle, motors = folder_frames(rec)
    changes = stream_recording(d, vehicle, motors, on_vehicle, on_motor)
    assert mismatches == [], mismatches[:5]
    batch = wheeldiag.diagnose(rec)
    assert d.events == batch["events"]
    check_changes(changes, d.events)


def test_streaming_equals_batch_sample_for_sample_on_a_bench(bench_rec, cli):
    rec = bench_rec[1] / "record"
    diag = cli.diagnose(rec, "bench-diag")
    low = read_log(diag / "trace" / "lowlevel_bench.csv")
    low_rows, cols = low.to_numpy(), list(low.columns)
    mismatches = []

    def on_motor(w, k, d):
        r = d.residuals()
        got = [r[f"{c}.bench"] for c in cols]
        if not all(same(float(a), float(b)) for a, b in zip(got, low_rows[k])):
            mismatches.append(k)

    # The keyword form, with the recording's own hardware and diagnosis tables (its threshold
    # scheme among them: the paper scenario says thresholds = "paper").
    tomllib = pytest.importorskip("tomllib")
    meta = tomllib.loads((rec / "meta.toml").read_text())
    d = wheeldiag.Diagnoser.bench(
        motor=meta["motor"],
        inverter=meta["inverter"],
        rates=meta["rates"],
        diagnosis=meta.get("diagnosis", {}),
    )
    _, motors = folder_frames(rec)
    changes = stream_recording(d, None, motors, on_motor=on_motor)
    assert mismatches == [], mismatches[:5]
    batch = wheeldiag.diagnose(rec)
    assert [e["fault"] for e in batch["events"]] == [
        "motor.bench.current_a", "motor.bench.current_b", "motor.bench.position"]
    assert d.events == batch["events"]
    check_changes(changes, d.events)
    # On a bench each change comes from the motor step of its time.
    assert changes[0]["change"] == "began" and changes[0]["fault"] == "motor.bench.current_a"


def test_diagnoser_from_keywords_matches_its_meta(bench_rec):
    meta = (bench_rec[1] / "record" / "meta.toml").read_text()
    a = wheeldiag.Diagnoser(meta)
    assert a.kind == "motor-bench" and a.wheels == ["bench"]
    v = wheeldiag.Diagnoser(vehicle="e-class-sedan", motor="ac6-100kw-ipmsm",
                            diagnosis={"debounce.fail_time": 0.08})
    assert v.kind == "vehicle" and v.wheels == WHEELS
    assert v.events == [] and v.step_motor("fl", 0.0, 0, 0, 0, 0, 0, 0) == []
    r = v.residuals()
    assert "r13.fl" in r and "th14.rr" in r


# --- bad input ------------------------------------------------------------------------------------


def test_a_bad_scenario_raises_the_cli_message(tmp_path, cli):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\nduration = 2.0\n\n[driver]\nthrottle = 0.2\nthrotle = 0.3\n')
    with pytest.raises(wheeldiag.ScenarioError) as e:
        wheeldiag.simulate(bad)
    msg = str(e.value)
    assert msg == cli.error("simulate", bad, "--out", tmp_path / "o")
    assert "line 6" in msg and "throtle" in msg
    with pytest.raises(ValueError, match=r"line 6.*throtle"):
        wheeldiag.simulate(bad.read_text())


def test_a_bad_dict_names_the_key():
    with pytest.raises(wheeldiag.ScenarioError, match=r"duration"):
        wheeldiag.simulate({"name": "x", "duration": -1.0})
    with pytest.raises(wheeldiag.ScenarioError, match=r"fault\[0\]\.target|target"):
        wheeldiag.simulate({"name": "x", "duration": 1.0, "fault": [
            {"target": "sensor.nope", "kind": "offset", "value": 1.0, "start": 0.1}]})
    with pytest.raises(wheeldiag.ScenarioError, match="cannot be written in TOML"):
        wheeldiag.simulate({"name": "x", "duration": 1.0, "seed": object()})


def test_bad_arrays_name_the_log_and_channel(bench_rec):
    rec = bench_rec[1] / "record"
    m = rows(read_log(rec / "motor_bench.csv"))
    meta = rec / "meta.toml"
    short = dict(m, ia=m["ia"][:-1])
    with pytest.raises(wheeldiag.RecordingError, match=r'motors\["bench"\]: channel `ia` has'):
        wheeldiag.diagnose(motors={"bench": short}, meta=meta)
    missing = {k: v for k, v in m.items() if k != "vq"}
    with pytest.raises(wheeldiag.RecordingError, match=r"missing channel `vq`"):
        wheeldiag.diagnose(motors={"bench": missing}, meta=meta)
    back = dict(m, t=list(reversed(m["t"])))
    with pytest.raises(wheeldiag.RecordingError, match=r"row 2: time goes back"):
        wheeldiag.diagnose(motors={"bench": back}, meta=meta)
    with pytest.raises(wheeldiag.RecordingError, match=r'no motor "fl" in a motor-bench'):
        wheeldiag.diagnose(motors={"fl": m}, meta=meta)
    with pytest.raises(wheeldiag.RecordingError, match="needs the motor log `bench`"):
        wheeldiag.diagnose(motors={}, meta=meta)
    with pytest.raises(wheeldiag.RecordingError, match="2-D|1-D"):
        wheeldiag.diagnose(motors={"bench": dict(m, ia=np.zeros((2, 2)))}, meta=meta)


def test_a_bad_recording_folder_raises_the_cli_message(tmp_path, bench_rec, cli):
    rec = tmp_path / "rec"
    rec.mkdir()
    src = bench_rec[1] / "record"
    (rec / "meta.toml").write_text((src / "meta.toml").read_text() + "\n[vehicle]\nmas = 1.0\n")
    (rec / "motor_bench.csv").write_text((src / "motor_bench.csv").read_text())
    with pytest.raises(wheeldiag.ScenarioError) as e:
        wheeldiag.diagnose(rec)
    assert str(e.value) == cli.error("diagnose", rec, "--out", tmp_path / "o")
    assert "mas" in str(e.value) and "meta.toml" in str(e.value)
    with pytest.raises(wheeldiag.RecordingError, match="cannot read"):
        wheeldiag.diagnose(tmp_path / "nowhere")


def test_bad_streamed_samples_raise_and_name_the_stream():
    d = wheeldiag.Diagnoser.bench(motor="lab-pmsm")
    d.step_motor("bench", 0.0, 0, 0, 0, 0, 0, 0)
    with pytest.raises(wheeldiag.SampleError, match=r"motor bench: time goes back or repeats"):
        d.step_motor("bench", 0.0, 0, 0, 0, 0, 0, 0)
    with pytest.raises(wheeldiag.SampleError, match=r"not a finite number"):
        d.step_motor("bench", math.nan, 0, 0, 0, 0, 0, 0)
    with pytest.raises(wheeldiag.SampleError, match=r'no motor "fl"'):
        d.step_motor("fl", 1.0, 0, 0, 0, 0, 0, 0)
    with pytest.raises(wheeldiag.SampleError, match="motor-bench diagnoser takes motor samples"):
        d.step_vehicle(0.0, 0, 0, 0, 0, None, 0, [0] * 4, [0] * 4)
    v = wheeldiag.Diagnoser()
    with pytest.raises(wheeldiag.SampleError, match=r'no motor "bench" in a vehicle'):
        v.step_motor("bench", 0.0, 0, 0, 0, 0, 0, 0)
    with pytest.raises(ValueError, match="omega"):
        v.step_vehicle(0.0, 0, 0, 0, 0, None, 0, [0] * 3, [0] * 4)


def test_bad_diagnoser_settings_name_the_key():
    with pytest.raises(wheeldiag.ScenarioError, match="nonsense"):
        wheeldiag.Diagnoser(diagnosis={"nonsense": 1.0})
    with pytest.raises(wheeldiag.ScenarioError, match="park"):
        wheeldiag.Diagnoser.bench(park="sideways")
    with pytest.raises(wheeldiag.ScenarioError, match="not both"):
        wheeldiag.Diagnoser({"kind": "vehicle"}, motor="lab-pmsm")


# --- campaign ---------------------------------------------------------------------------------


def test_campaign_returns_the_cli_metrics(repo, tmp_path, cli):
    text = (repo / "campaigns" / "quick.toml").read_text()
    text = re.sub(r"(?m)^runs = .*$", "runs = 3", text)
    text = re.sub(r"(?m)^duration = 5.0$", "duration = 1.5", text)
    text = re.sub(r"(?m)^onset = .*$", "onset = [0.5, 0.8]", text)
    text = re.sub(r"(?m)^duration = \[0.5, 1.5\]$", "duration = [0.2, 0.4]", text)
    path = tmp_path / "tiny.toml"
    path.write_text(text)
    cli.run("campaign", path, "--out", tmp_path / "cli", "--jobs", "1")
    want = load_json(tmp_path / "cli" / "metrics.json")
    got = wheeldiag.campaign(path, jobs=1)
    assert got == want
    assert got["runs"] == 3 and "detection_rate" in got and got["schema"].startswith("wheeldiag.")
    with pytest.raises(wheeldiag.CampaignError, match="tiny-bad.toml"):
        bad = tmp_path / "tiny-bad.toml"
        bad.write_text(text.replace("runs = 3", "runs = -3"))
        wheeldiag.campaign(bad)
