"""Fixtures of the Python package's tests: the repository, the CLI binary the results are
compared with (WHEELDIAG_BIN, or the debug build in CARGO_TARGET_DIR), CLI runs cached per
session."""

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _cli_path():
    env = os.environ.get("WHEELDIAG_BIN")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("debug", "release"):
        p = target / profile / "wheeldiag"
        if p.is_file():
            return p
    return None


@pytest.fixture(scope="session")
def repo():
    return REPO


class Cli:
    """The `wheeldiag` binary."""

    def __init__(self, path, work):
        self.path = path
        self.work = work

    def run(self, *args, check=True):
        r = subprocess.run(
            [str(self.path), "--quiet", *map(str, args)],
            capture_output=True,
            text=True,
            timeout=600,
        )
        if check and r.returncode != 0:
            raise AssertionError(f"wheeldiag {' '.join(map(str, args))} failed: {r.stderr}")
        return r

    def error(self, *args):
        """The CLI's error message for a failing command, without `error: `."""
        r = self.run(*args, check=False)
        assert r.returncode != 0, f"wheeldiag {args} succeeded"
        line = r.stderr.strip().splitlines()[-1]
        assert line.startswith("error: "), r.stderr
        return line[len("error: "):]

    def simulate(self, scenario, name, record=False):
        """Runs `simulate` (no plots) once per name; returns the output folder."""
        out = self.work / name
        if not (out / "diagnosis.json").is_file():
            args = ["simulate", scenario, "--out", out, "--no-plots"]
            if record:
                args.append("--record")
            self.run(*args)
        return out

    def diagnose(self, recording, name):
        out = self.work / name
        if not (out / "diagnosis.json").is_file():
            self.run("diagnose", recording, "--out", out, "--no-plots")
        return out


@pytest.fixture(scope="session")
def cli(tmp_path_factory):
    path = _cli_path()
    if path is None:
        pytest.skip("no wheeldiag binary (set WHEELDIAG_BIN or build it)")
    return Cli(path, tmp_path_factory.mktemp("cli"))


def load_json(path):
    with open(path) as f:
        return json.load(f)
