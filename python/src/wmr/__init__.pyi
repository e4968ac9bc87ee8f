"""Type stubs of the wmr package (the extension module ``wmr._wmr``)."""

import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: The columns of ``Result.trajectory`` and of the CLI's ``trajectory.csv``, in order; the
#: first 21 are SPEC S11's.
COLUMNS: Tuple[str, ...]

#: A value for an override: written as TOML, except a top-level ``str``, which is the text
#: after ``=`` in ``--set key=TEXT``.
OverrideValue = Union[bool, int, float, str, Sequence[Any], Mapping[str, Any], np.generic, npt.NDArray[Any]]
#: Overrides as a dict of dotted keys, or a list of ``"key=value"`` strings.
Overrides = Union[Mapping[str, OverrideValue], Sequence[str]]
#: Anything that names a scenario.
ScenarioLike = Union["Scenario", str, os.PathLike[str]]

class ScenarioError(ValueError):
    """A scenario that cannot be used; the message is the one ``wmr run`` prints."""

    #: Where the text came from: a shipped name, a path, or ``loads``'s origin.
    origin: str
    #: Every finding: dicts with ``severity`` ("error"/"warning"), ``key``, ``message`` and
    #: ``set`` (the override it is about, or None).
    diagnostics: List[Dict[str, Optional[str]]]

class ScenarioWarning(UserWarning):
    """A scenario that runs, but probably not as meant."""

class Scenario:
    """A loaded, validated scenario (``load``, ``loads``)."""

    @property
    def name(self) -> str:
        """The scenario's ``name``."""
    @property
    def description(self) -> str:
        """The scenario's ``description``."""
    @property
    def origin(self) -> str:
        """Where the text came from."""
    @property
    def overrides(self) -> List[str]:
        """The overrides applied so far, as ``--set`` arguments (``key=value``)."""
    @property
    def warnings(self) -> List[str]:
        """Warnings found when loading, as the CLI prints them."""
    @property
    def source(self) -> str:
        """The text the scenario was read from, before overrides."""
    def set(self, key: str, value: OverrideValue) -> "Scenario":
        """Override ``key`` as ``--set key=value`` does; validates again, returns ``self``.

        Raises ScenarioError (and changes nothing) if the result is not a valid scenario.
        """
    def replace(self, overrides: Optional[Overrides] = None, /, **kwargs: OverrideValue) -> "Scenario":
        """A copy with more overrides (``__`` in a keyword stands for ``.``)."""
    def copy(self) -> "Scenario":
        """An independent copy."""
    def to_toml(self) -> str:
        """The resolved scenario as TOML (what ``wmr show`` prints)."""
    def to_dict(self) -> Dict[str, Any]:
        """The resolved scenario as nested dicts and lists."""
    def __copy__(self) -> "Scenario": ...
    def __deepcopy__(self, memo: Optional[Dict[int, Any]] = None) -> "Scenario": ...
    def __eq__(self, other: object) -> bool: ...

class Result:
    """The outcome of one run (``run``)."""

    #: SPEC S9's metrics under their names, as in ``summary.json`` (plus ``status``,
    #: ``reason``/``stopped_at`` when diverged, ``steps``, ``wall_seconds``).
    summary: Dict[str, Any]
    #: One float64 array per column of ``COLUMNS``, keyed by SPEC S11's names; empty when
    #: run with ``trajectory=False``.
    trajectory: Dict[str, npt.NDArray[np.float64]]
    #: The scenario as run: resolved, with the law preset applied.
    scenario: Scenario
    #: The law preset given to ``run``, or None.
    law: Optional[str]
    #: Why ``wmr run`` would exit with status 1, or None.
    failure: Optional[str]
    @property
    def status(self) -> str:
        """``"completed"`` or ``"diverged"``."""
    @property
    def ok(self) -> bool:
        """True when ``failure`` is None."""
    def to_pandas(self) -> Any:
        """The trajectory as a ``pandas.DataFrame`` (needs pandas)."""
    def to_mcap(self, path: Union[str, os.PathLike[str]], *, every: int = 1) -> None:
        """Write the trajectory as an MCAP recording for Foxglove or Lichtblick (docs/recordings.md).

        The writer behind ``wmr run --mcap`` (the same run gives the same bytes as its
        ``run.mcap``): Foxglove's well-known schemas for the poses, transforms and scene, and
        every column as a field of one of eight topics grouped by meaning (``/wmr/error.e_x``).
        ``every``: record every ``every``-th row (and the last).
        Written atomically. Raises ValueError without a trajectory or for ``every < 1``, OSError
        when the file cannot be written.
        """

#: The status of a ``Controller`` step.
StepStatus = str

class Controller:
    """The scenario's controller as a component for your own loop (docs/embedding.md).

    Built exactly as ``wmr run`` builds it: every law, the reference and the obstacle world.
    Tick order: measure at ``t_k``, ``step(t_k, ...)``, apply the torques over ``[t_k, t_k + Ts)``.
    Bad input (NaN/inf, a time that does not increase or skips more than 1.5 ``Ts``) gives
    ``(0.0, 0.0)`` and ``status`` says why; it does not raise.
    """

    def __init__(self, scenario_or_name: ScenarioLike, law: Optional[str] = None) -> None:
        """A controller of a Scenario, a shipped scenario's name or a scenario file, with the
        law preset ``law`` (``wmr.laws()``; None keeps the scenario's own). Raises
        ScenarioError for an invalid scenario, ValueError for an unknown law."""
    def step(
        self,
        t: float,
        x: float,
        y: float,
        theta: float,
        v: float,
        omega: float,
        scan: Optional[Union[npt.NDArray[np.float64], npt.NDArray[np.float32]]] = None,
        scan_time: Optional[float] = None,
    ) -> Tuple[float, float]:
        """One step at time ``t`` (s) with the measurement of P0 (m, m, rad, m/s, rad/s):
        the wheel torques ``(tau_r, tau_l)``, N m. ValueError for a velocity-driven scenario.

        ``scan``: the ranges of a scan taken for this step (m, REP 117: ``inf`` no return,
        ``-inf`` too near, NaN no reading), a contiguous 1-D float64 or float32 array read in
        place; its geometry is ``lidar`` (``set_lidar``), its time ``scan_time`` (default
        ``t``). A refused scan (length not the angles', a negative range, a time after ``t``,
        bad geometry, more beams than the controller takes) raises ValueError and changes
        nothing: the step is not made."""
    def step_velocity(self, t: float, x: float, y: float, theta: float, v: float, omega: float) -> Tuple[float, float]:
        """One step of a velocity-driven scenario (``drive == "velocity"``, docs/velocity.md):
        the body velocity command ``(v, omega)`` (m/s, rad/s) to hold one ``period`` (the
        command period); ``(0.0, 0.0)`` for a rejected step. ValueError for a torque-driven one."""
    @property
    def drive(self) -> str:
        """``"torque"`` (``step``) or ``"velocity"`` (``step_velocity``): what the robot takes."""
    @property
    def lidar(self) -> Optional[Dict[str, Any]]:
        """The scans' geometry: ``angle_min``, ``angle_increment``, ``angle_max`` (or None),
        rad; ``range_min``, ``range_max``, m; ``mount`` ``(x, y, yaw)`` on the robot. The
        scenario's ``[sensors.lidar]`` until ``set_lidar``; None without either."""
    def set_lidar(
        self,
        angle_min: float,
        angle_increment: float,
        range_min: float,
        range_max: float,
        mount: Tuple[float, float, float] = (0.0, 0.0, 0.0),
        angle_max: Optional[float] = None,
    ) -> None:
        """Describe a real sensor's scans (its ``LaserScan`` fields; the mount in m, m, rad)."""
    def set_goal(self, x: float, y: float, heading: Optional[float] = None) -> None:
        """Go to ``(x, y)`` (m), arriving with ``heading`` (rad, None: any), from the next
        step: replanned at once, with the scenario's tolerance and speed limit. ValueError for
        a controller that follows a clock's reference or a non-finite goal."""
    @property
    def goal(self) -> Optional[Dict[str, Any]]:
        """``x``, ``y``, ``heading`` (or None), ``tolerance``, ``speed_limit``; None for a
        controller that follows a clock's reference."""
    def step_array(self, t: float, measurement: Union[Sequence[float], npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
        """``step`` with ``[x, y, theta, v, omega]``; returns ``array([tau_r, tau_l])``.
        Raises ValueError unless there are exactly 5 values."""
    def reset(self) -> None:
        """Back to the state just after construction."""
    @property
    def status(self) -> StepStatus:
        """``ok``, ``not_started``, ``non_finite_time``, ``non_finite_measurement``,
        ``time_not_increasing``, ``time_skipped`` or ``non_finite_command``."""
    @property
    def period(self) -> float:
        """The control period ``Ts`` the controller is designed for, s."""
    @property
    def diagnostics(self) -> Dict[str, Any]:
        """The last accepted step: status, message, steps, t, measurement, reference, v_r,
        omega_r, e_heading, tau_r, tau_l, saturated, eso_v, eso_omega, eso_f_v, eso_f_omega,
        potential, clearance, known_obstacles."""

class Plant:
    """The scenario's simulated robot: true dynamics, disturbances, sensors, RK4 with the
    torques held over each period, as ``wmr run`` integrates it."""

    def __init__(self, scenario: ScenarioLike) -> None: ...
    def measure(self) -> Tuple[float, float, float, float, float]:
        """The sensors' ``(x, y, theta, v, omega)`` at the current time (once per period)."""
    def step(self, tau_r: float, tau_l: float) -> None:
        """Apply the wheel torques (N m) for one period. ValueError if not finite, or for a
        velocity-driven robot."""
    def step_velocity(self, v: float, omega: float) -> Tuple[float, float]:
        """A velocity-driven robot: command ``(v, omega)`` (m/s, rad/s) for one period; its
        wheel-speed loop makes the torques, returned ``(tau_r, tau_l)`` (N m). ValueError if not
        finite, or for a torque-driven robot."""
    def scan(self) -> Optional[npt.NDArray[np.float32]]:
        """The simulated lidar's ranges when this tick takes a scan (as ``wmr run``), else
        None; give them to this tick's ``Controller.step(..., scan=...)``. ValueError without
        ``[sensors.lidar]``."""
    def reset(self) -> None:
        """Back to ``t = 0`` and the initial state."""
    @property
    def t(self) -> float:
        """The current time, s."""
    @property
    def period(self) -> float:
        """The period ``Ts``, s."""
    @property
    def state(self) -> Tuple[float, float, float, float, float]:
        """The true state."""

class WheelLoop:
    """A velocity-driven robot's wheel-speed loop (the per-wheel PI with anti-windup and the
    torque limit that ``Plant.step_velocity`` runs), for another simulator's motors."""

    def __init__(self, scenario: ScenarioLike) -> None: ...
    def step(self, command: Tuple[float, float], wheel_speeds: Tuple[float, float]) -> Tuple[float, float]:
        """The wheel torques ``(tau_r, tau_l)`` (N m) for the command ``(v, omega)`` (m/s,
        rad/s) and the wheels' measured speeds ``(w_r, w_l)`` (rad/s)."""
    def wheel_speeds(self, v: float, omega: float) -> Tuple[float, float]:
        """The wheel speeds (rad/s) of rolling without slip at ``(v, omega)``."""
    def reset(self) -> None:
        """The integrators back to zero."""
    @property
    def limit(self) -> Optional[float]:
        """The per-wheel torque limit, N m (None: none)."""
    @property
    def integral(self) -> Tuple[float, float]:
        """The integrators ``(right, left)``, N m."""

def scenarios() -> Dict[str, str]:
    """The shipped scenarios: name to one-line summary."""

def laws() -> Dict[str, str]:
    """The control-law presets: name to one-line description."""

def load(name_or_path: Union[str, os.PathLike[str]], overrides: Optional[Overrides] = None, /, **kwargs: OverrideValue) -> Scenario:
    """Load a shipped scenario or a file with overrides (``--set``; ``__`` for ``.`` in keywords).

    Raises ScenarioError with the CLI's message.
    """

def loads(text: str, overrides: Optional[Overrides] = None, /, *, origin: str = "<string>", **kwargs: OverrideValue) -> Scenario:
    """Read a scenario from TOML text, with overrides as for ``load``."""

def run(scenario: ScenarioLike, law: Optional[str] = None, *, trajectory: bool = True) -> Result:
    """Run one scenario (without the GIL) and return its Result."""

def compare(
    scenarios: Optional[Union[ScenarioLike, Iterable[ScenarioLike]]] = None,
    laws: Optional[Union[str, Sequence[str]]] = None,
    *,
    trajectories: bool = False,
    threads: Optional[int] = None,
) -> Dict[str, Any]:
    """Every law on every scenario (``wmr compare``): a dict of columns, one row per (scenario, law)."""

def sweep(
    path_or_text: Union[str, os.PathLike[str]],
    overrides: Optional[Overrides] = None,
    /,
    *,
    threads: Optional[int] = None,
    **kwargs: OverrideValue,
) -> Dict[str, Any]:
    """Run a sweep file (or its text) as ``wmr sweep``: ``base``, ``laws``, ``episodes`` (columns) and ``aggregate``.

    Overrides are added to the sweep's ``[set]`` (``wmr sweep --set``).
    """

def _restore_scenario(source: str, origin: str, overrides: Sequence[str]) -> Scenario: ...
