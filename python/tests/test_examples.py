"""The examples of examples/python run, on short cases."""

import os
import subprocess
import sys

import pytest

from conftest import REPO

EXAMPLES = REPO / "examples" / "python"


def run_example(name, *args, timeout=300):
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    r = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        cwd=REPO,
    )
    assert r.returncode == 0, f"{name} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}"
    return r.stdout


def test_gem_drive_live_isolates_the_phase_a_sensor_fault():
    pytest.importorskip("gym_electric_motor")
    out = run_example("gem_drive_live.py", "--duration", "0.2")
    assert "event: motor.bench.current_a" in out
    assert "phase-a sensor fault isolated" in out


def test_commonroad_vehicle_live_runs():
    pytest.importorskip("vehiclemodels")
    out = run_example("commonroad_vehicle_live.py", "--vehicle", "1", "--duration", "3")
    assert "Ford Escort" in out and "step_vehicle took" in out


def test_pandas_recording_diagnoses_like_the_live_run():
    out = run_example("pandas_recording.py", "--duration", "5.8")
    assert "same as diagnosing the folder: True" in out
    assert "same events as the live run: True" in out
    assert "motor.rr.torque" in out


def test_pandas_recording_reads_a_foreign_fixture():
    fixture = REPO / "crates/session/tests/fixtures/foreign/gem-table4-ia-offset-25"
    out = run_example("pandas_recording.py", str(fixture))
    assert "motor.bench.current_a" in out
    assert "same as diagnosing the folder: True" in out
