"""Type stubs of wheeldiag's native module (crates/python, pyo3). Use the `wheeldiag` package:
it re-exports `Diagnoser` and the exceptions and wraps the functions below."""

import os
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

class WheeldiagError(ValueError):
    """Base of wheeldiag's exceptions (a ValueError): bad input, named in the message."""

class ScenarioError(WheeldiagError):
    """A scenario, meta.toml or [diagnosis] table that does not validate; the message names the
    key and line."""

class RecordingError(WheeldiagError):
    """A recording (folder, log file or arrays) that cannot be diagnosed; the message names the
    log, channel and row."""

class SampleError(WheeldiagError):
    """A sample streamed into a Diagnoser that it cannot take (time not increasing, unknown
    wheel)."""

class CampaignError(WheeldiagError):
    """A campaign file that does not validate or a campaign that cannot run."""

Event = Dict[str, Any]
"""An event of diagnosis.json: ``fault``, ``tolerable``, ``detected_at``, ``cleared_at``,
``residuals`` (and ``candidates`` for ``unknown``; ``dem``, the DTC status, where an event
memory ran; ``plausibility``, the checks that raised it: ``range``, ``rate``, ``flatline``,
``missing``)."""

Change = Dict[str, Any]
"""An event change of one step: the event's fields plus ``change``: ``"began"`` or
``"ended"``."""

Hardware = Union[str, Mapping[str, Any]]
"""A preset name, or a dict ``{"preset": name, field: override, ...}``."""

def simulate(scenario: Union[str, Mapping[str, Any]], record: bool = False) -> Dict[str, Any]:
    """Simulates and diagnoses a scenario; the parts of a `wheeldiag.Run` as a dict."""

def diagnose_folder(recording: Union[str, os.PathLike[str]], map: List[str] = ...) -> Dict[str, Any]:
    """Diagnoses a recording folder; the diagnosis.json dict."""

def diagnose_arrays(
    vehicle: Optional[Dict[str, npt.NDArray[np.float64]]],
    motors: Dict[str, Dict[str, npt.NDArray[np.float64]]],
    meta: Union[str, Mapping[str, Any]],
) -> Dict[str, Any]:
    """Diagnoses logs held as float64 arrays; the diagnosis.json dict."""

def campaign(
    path: str, jobs: Optional[int] = None, baseline: bool = False, out: Optional[str] = None
) -> Dict[str, Any]:
    """Runs a campaign file; the metrics.json dict."""

def presets() -> Dict[str, Dict[str, Any]]:
    """The built-in presets by kind and name, with every parameter's value, unit and source."""

class Diagnoser:
    """The streaming diagnoser: the integrated diagnoser of a vehicle (or the low level of one
    motor on a bench) fed one sample per call from your own simulation loop.

    Build it from a recording's meta (a dict in the form of meta.toml, a path to one, or its
    TOML text): ``Diagnoser(meta)``; or by its parts: ``Diagnoser(vehicle="e-class-sedan",
    motor="ac6-100kw-ipmsm", diagnosis={...})``; or ``Diagnoser.bench(motor=...)``.
    ``park`` (``"q-on-a"``, the default, or ``"d-on-a"``), ``rates`` (Hz), ``inverter``
    (``{"dead_time": 0.0}`` for an ideal one; undeclared, its dead time is learnt) and
    ``voltage_delay_samples`` are the meta.toml entries of the same names.

    Each step returns the event changes of that step. On a vehicle, the integrated decision
    over a motor's events (seed paper Table 6) is taken at the next vehicle step, so
    ``step_motor`` returns ``[]`` there; on a bench, events come from ``step_motor``. Stepped
    in a recording's order (at one instant the vehicle sample first, then the motors in wheel
    order) it gives ``wheeldiag.diagnose``'s events exactly.

    Raises:
        ScenarioError: the meta or a keyword does not validate.
        SampleError: (from the steps) a time that does not increase, an unknown wheel.
    """

    def __init__(
        self,
        meta: Union[None, str, os.PathLike[str], Mapping[str, Any]] = None,
        *,
        vehicle: Optional[Hardware] = None,
        motor: Optional[Hardware] = None,
        diagnosis: Optional[Mapping[str, Union[float, bool]]] = None,
        park: Optional[Literal["q-on-a", "d-on-a"]] = None,
        rates: Optional[Mapping[str, float]] = None,
        inverter: Optional[Mapping[str, float]] = None,
        voltage_delay_samples: Optional[int] = None,
    ) -> None: ...
    @staticmethod
    def bench(
        motor: Optional[Hardware] = None,
        *,
        diagnosis: Optional[Mapping[str, Union[float, bool]]] = None,
        park: Optional[Literal["q-on-a", "d-on-a"]] = None,
        rates: Optional[Mapping[str, float]] = None,
        inverter: Optional[Mapping[str, float]] = None,
        voltage_delay_samples: Optional[int] = None,
    ) -> "Diagnoser":
        """A motor-bench diagnoser (the low level of one motor, named ``"bench"``)."""
    @property
    def kind(self) -> Literal["vehicle", "motor-bench"]:
        """``"vehicle"`` or ``"motor-bench"``."""
    @property
    def wheels(self) -> List[str]:
        """The motor names this diagnoser takes: ``["fl", "fr", "rl", "rr"]`` or ``["bench"]``."""
    def step_vehicle(
        self,
        t: float,
        ax: float,
        ay: float,
        yaw_rate: float,
        vx: float,
        vx_gps: Optional[float],
        steer: float,
        omega: Sequence[float],
        torque_cmd: Sequence[float],
    ) -> List[Change]:
        """Diagnoses one vehicle sample (SI units; ``omega``, ``torque_cmd`` in fl, fr, rl, rr
        order; ``vx_gps`` None or NaN before the first fix); the event changes of this step."""
    def step_motor(
        self,
        wheel: str,
        t: float,
        ia: float,
        ib: float,
        theta: float,
        omega_r: float,
        vd: float,
        vq: float,
    ) -> List[Change]:
        """Diagnoses one sample of motor ``wheel`` (``"fl"`` ... ``"rr"``, or ``"bench"``):
        phase currents (A), electrical rotor angle (rad, ``park`` convention), mechanical speed
        (rad/s), d-q voltage command (V); the event changes of this step."""
    @property
    def events(self) -> List[Event]:
        """The events so far, as in diagnosis.json (sorted by ``detected_at``)."""
    def residuals(self) -> Dict[str, float]:
        """The latest residuals and thresholds: the columns of residuals.csv (``r1`` ...
        ``r12``, ``th1`` ... ``th12``, ...; vehicles only) and of lowlevel_W.csv with the motor
        appended (``r13.fl``, ``th13.fl``, ..., ``r13.bench``)."""
