"""wheeldiag: fault diagnosis for electric vehicles with four in-wheel motors.

The seed paper's integrated diagnoser (vehicle-dynamics residuals r1-r12, IPMSM parity
residuals r13-r14 per motor, Table 6) and its test bench, computed in Rust:

- :func:`simulate` runs a scenario (spec/scenario.md) and returns a :class:`Run`;
- :func:`diagnose` diagnoses a recording folder (spec/channels.md), or arrays / pandas
  DataFrames with the same channel names, and returns the ``diagnosis.json`` dict;
- :class:`Diagnoser` is the streaming form, stepped from your own simulation loop;
- :func:`campaign` runs a Monte Carlo campaign and returns its ``metrics.json`` dict;
- :func:`presets` lists the built-in vehicle, motor and sensor presets.

Bad input raises a subclass of :class:`ValueError` (:class:`ScenarioError`,
:class:`RecordingError`, :class:`SampleError`, :class:`CampaignError`, all
:class:`WheeldiagError`) whose message is the command line's: it names the file, key, channel
and line.
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, List, Mapping, Optional, Union

import numpy as np

from . import _native
from ._native import (
    CampaignError,
    Diagnoser,
    RecordingError,
    SampleError,
    ScenarioError,
    WheeldiagError,
)

__version__: str = _native.__version__

__all__ = [
    "__version__",
    "simulate",
    "Run",
    "diagnose",
    "Diagnoser",
    "campaign",
    "presets",
    "WHEELS",
    "WheeldiagError",
    "ScenarioError",
    "RecordingError",
    "SampleError",
    "CampaignError",
]

#: Wheel names in the order of ``omega`` and ``torque_cmd``: front left, front right, rear
#: left, rear right.
WHEELS = ("fl", "fr", "rl", "rr")

PathLike = Union[str, "os.PathLike[str]"]
Arrays = Dict[str, np.ndarray]


class Run:
    """One simulated scenario: its diagnosis, its measurement logs and its true states.

    Attributes:
        name: the scenario's name.
        kind: ``"vehicle"`` or ``"motor-bench"``.
        duration: simulated time, s.
        seconds: wall-clock time of the simulation and diagnosis, s.
        diagnosis: the ``diagnosis.json`` document (spec/diagnosis-output.md) as a dict.
        events: its event list.
        vehicle: the vehicle log, channel name (spec/channels.md) to numpy array, one value per
            vehicle sample (None on a bench).
        motors: wheel name (``"fl"`` ... or ``"bench"``) to that motor's log (channels ``t, ia,
            ib, theta, omega_r, vd, vq``, every control sample); only with ``record=True``,
            else empty (20 kHz per motor).
        trace: the true states beside measurements: ``trace["vehicle"]`` (the columns of the
            CLI's ``trace/vehicle.csv``, every vehicle sample) and ``trace["motors"][W]`` (those
            of ``trace/motor_W.csv``, at the vehicle rate; every sample on a bench).
        residuals: the diagnoser's residual traces, ``residuals["vehicle"]`` (the columns of
            ``residuals.csv``) and ``residuals["motors"][W]`` (``lowlevel_W.csv``), kept for
            plotting: every sample up to 40,000 rows, evenly thinned beyond.
        meta: the recording's ``meta.toml`` as a dict (with ``record=True``), so that
            ``diagnose(vehicle=run.vehicle, motors=run.motors, meta=run.meta)`` replays it.
    """

    __slots__ = (
        "name",
        "kind",
        "duration",
        "seconds",
        "diagnosis",
        "vehicle",
        "motors",
        "trace",
        "residuals",
        "meta",
    )

    def __init__(self, parts: Mapping[str, Any]) -> None:
        self.name: str = parts["name"]
        self.kind: str = parts["kind"]
        self.duration: float = parts["duration"]
        self.seconds: float = parts["seconds"]
        self.diagnosis: Dict[str, Any] = parts["diagnosis"]
        self.vehicle: Optional[Arrays] = parts["vehicle"]
        self.motors: Dict[str, Arrays] = parts["motors"]
        self.trace: Dict[str, Any] = parts["trace"]
        self.residuals: Dict[str, Any] = parts["residuals"]
        self.meta: Optional[Dict[str, Any]] = parts["meta"]

    @property
    def events(self) -> List[Dict[str, Any]]:
        """The diagnosed events (``diagnosis["events"]``)."""
        return self.diagnosis["events"]

    def __repr__(self) -> str:
        return (
            f"Run(name={self.name!r}, kind={self.kind!r}, duration={self.duration}, "
            f"events={len(self.events)})"
        )


def simulate(scenario: Union[PathLike, str, Mapping[str, Any]], record: bool = False) -> Run:
    """Simulates and diagnoses one scenario, as ``wheeldiag simulate`` does.

    Args:
        scenario: a scenario file's path (a ``str`` or ``os.PathLike``), its TOML text (a
            ``str`` with a newline or an ``=``), or a dict in the form of spec/scenario.md
            (``{"name": ..., "duration": ..., "fault": [{...}]}``; errors about a dict name
            the key, without a line).
        record: also keep the motor logs (``Run.motors``) and the recording's meta
            (``Run.meta``), as ``--record`` writes them.

    Returns:
        The :class:`Run`.

    Raises:
        ScenarioError: the scenario does not validate (the message names the key and line).
    """
    return Run(_native.simulate(_plain(scenario), record))


def diagnose(
    recording: Optional[PathLike] = None,
    *,
    vehicle: Any = None,
    motors: Optional[Mapping[str, Any]] = None,
    meta: Any = None,
    map: Optional[Union[Mapping[str, str], List[str]]] = None,
) -> Dict[str, Any]:
    """Diagnoses a recording; returns the ``diagnosis.json`` dict (spec/diagnosis-output.md).

    Either ``diagnose(folder)``: a recording folder of spec/channels.md (``vehicle.csv``,
    ``motor_W.csv`` or their Parquet / MDF4 forms, and ``meta.toml``; also a logger's MDF4 file
    of several channel groups holding the motors too, or a CAN log with a DBC named by the
    meta's ``[can]`` table: docs/extensions/channels.md), with an optional channel
    ``map`` as the CLI's ``--map`` (``{"yaw_rate": "YawRate_deg*0.0174533"}`` or a list of
    ``"OURS=THEIRS[*SCALE]"``). Or ``diagnose(vehicle=..., motors=..., meta=...)``: the logs as
    dicts of 1-D arrays or as pandas DataFrames with the same channel names (``motors`` keyed
    by wheel name, ``"bench"`` on a bench; a frame indexed by ``t`` counts its index; missing
    samples are NaN), and ``meta`` as a dict in the form of meta.toml, a path to one or its TOML
    text. Gaps in the time column are filled with missing samples, as in a file. Both forms run
    the CLI's replay and diagnosis in Rust with the GIL released, and give the same events.

    Raises:
        RecordingError: a log is missing, lacks a channel, or its time does not increase.
        ScenarioError: the meta does not validate.
    """
    if recording is not None:
        if vehicle is not None or motors is not None or meta is not None:
            raise RecordingError(
                "diagnose: give a recording folder or vehicle=/motors=/meta=, not both"
            )
        entries = _map_entries(map)
        return _native.diagnose_folder(os.fspath(recording), entries)
    if map is not None:
        raise RecordingError("diagnose: map= applies to a recording folder (arrays have our names)")
    if meta is None:
        raise RecordingError("diagnose: meta= is needed with arrays (a dict of meta.toml or a path)")
    v = None if vehicle is None else _columns(vehicle, "vehicle")
    m = {}
    for wheel, log in (motors or {}).items():
        m[str(wheel)] = _columns(log, f"motors[{str(wheel)!r}]")
    return _native.diagnose_arrays(v, m, _plain(meta))


def campaign(
    path: PathLike,
    jobs: Optional[int] = None,
    *,
    baseline: bool = False,
    out: Optional[PathLike] = None,
) -> Dict[str, Any]:
    """Runs a campaign file (docs/campaigns.md); returns the ``metrics.json`` dict.

    Args:
        path: the campaign file.
        jobs: worker threads (default: all cores).
        baseline: also run the baseline diagnosers (as ``--baseline``).
        out: also write the CLI's output folder there (runs.jsonl, metrics.json, index.html).

    Raises:
        CampaignError: the campaign file does not validate or a run fails.
    """
    return _native.campaign(
        os.fspath(path), jobs, baseline, None if out is None else os.fspath(out)
    )


def presets() -> Dict[str, Dict[str, Any]]:
    """The built-in presets: ``{"vehicle" | "motor" | "sensors": {name: {"description": str,
    "parameters": {name: {"value": ..., "unit": str, "source": str}}}}}``."""
    return _native.presets()


def _plain(x: Any) -> Any:
    """A path-like as its string; dicts, strings and the rest unchanged."""
    if isinstance(x, os.PathLike):
        return os.fspath(x)
    return x


def _map_entries(map: Any) -> List[str]:
    if map is None:
        return []
    if isinstance(map, Mapping):
        return [f"{k}={v}" for k, v in map.items()]
    return [str(e) for e in map]


def _columns(log: Any, name: str) -> Arrays:
    """A dict or DataFrame of channels as contiguous float64 arrays."""
    cols: Dict[str, Any] = {}
    if hasattr(log, "columns") and hasattr(log, "index") and not isinstance(log, Mapping):
        index = log.index
        if getattr(index, "name", None) is not None and str(index.name) not in log.columns:
            cols[str(index.name)] = _as_float(np.asarray(index), name, str(index.name))
        for c in log.columns:
            series = log[c]
            values = series.to_numpy(dtype=np.float64, na_value=math.nan)
            cols[str(c)] = _as_float(values, name, str(c))
        return cols
    if not isinstance(log, Mapping):
        raise RecordingError(
            f"{name}: expected a dict of arrays or a pandas DataFrame, got {type(log).__name__}"
        )
    for c, v in log.items():
        cols[str(c)] = _as_float(v, name, str(c))
    return cols


def _as_float(v: Any, name: str, channel: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise RecordingError(f"{name}: channel `{channel}`: not numbers ({e})") from None
    if a.ndim != 1:
        raise RecordingError(
            f"{name}: channel `{channel}`: expected a 1-D array, got shape {a.shape}"
        )
    return np.ascontiguousarray(a)
