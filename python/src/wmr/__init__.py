"""wmr from Python: trajectory tracking and obstacle avoidance of a nonholonomic wheeled
mobile robot at the torque level, with an extended state observer.

The package wraps the Rust crates of the project (it does not reimplement them): the same
scenario files, overrides, validation messages, simulator and metrics as the ``wmr`` command.

>>> import wmr
>>> r = wmr.run("paper")                                   # the paper's 60 s simulation
>>> round(r.summary["final_e_x"], 2)                        # SPEC S9 names
-0.4
>>> r.trajectory["x"].shape                                # SPEC S11 columns, NumPy float64
(60001,)
>>> s = wmr.load("paper", **{"robot.mass": 12.0})          # dotted keys as --set
>>> s = wmr.load("paper", robot__mass=12.0)                # or `__` for `.`
>>> wmr.run(s, law="pd").summary["jitter"] >= 0.0
True

The controller is also a component for your own loop (docs/embedding.md): ``Controller``
steps the scenario's controller once per period, ``Plant`` is the scenario's simulated robot.

>>> c, p = wmr.Controller("paper"), wmr.Plant("paper")
>>> for k in range(3):
...     tau = c.step(k * c.period, *p.measure())
...     p.step(*tau)
>>> c.status
'ok'

Runs release the GIL: Python threads (``concurrent.futures.ThreadPoolExecutor``) run
episodes in parallel. ``compare`` and ``sweep`` run in parallel on their own.
"""

from ._wmr import (
    COLUMNS,
    Controller,
    Plant,
    Result,
    Scenario,
    ScenarioError,
    ScenarioWarning,
    WheelLoop,
    __version__,
    _scenario_from_parts,
    compare,
    laws,
    load,
    loads,
    run,
    scenarios,
    sweep,
)

__all__ = [
    "COLUMNS",
    "Controller",
    "Plant",
    "Result",
    "Scenario",
    "ScenarioError",
    "ScenarioWarning",
    "WheelLoop",
    "__version__",
    "compare",
    "laws",
    "load",
    "loads",
    "run",
    "scenarios",
    "sweep",
]


def _restore_scenario(source, origin, overrides):
    """Rebuild a pickled :class:`Scenario` (its text, origin and overrides)."""
    return _scenario_from_parts(source, origin, list(overrides))
