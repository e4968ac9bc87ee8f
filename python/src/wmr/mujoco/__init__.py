"""MuJoCo as an independent plant for wmr's controller (docs/mujoco.md).

The scenario's robot becomes a MuJoCo model: a chassis on a free joint, two driven wheels on
hinges with torque motors, a frictionless caster, the obstacles as geoms. ``run`` closes the
loop with :class:`wmr.Controller` at the scenario's step, so the controller meets wheel-ground
contact, slip and rigid-body dynamics that wmr's own plant (the paper's reduced model with
ideal rolling) does not have.

An optional extra: ``pip install './python[mujoco]'`` (MuJoCo 4.0.1). Without MuJoCo,
``import wmr`` and ``import wmr.mujoco`` work and ``model_xml`` writes the MJCF; ``run``,
``Plant`` and ``compare`` raise ImportError saying what to install.

>>> import wmr.mujoco
>>> r = wmr.mujoco.run("paper-traction")              # doctest: +SKIP
>>> r.summary["final_e_x"], r.mujoco["max_slip"]      # doctest: +SKIP

Model parameters (keywords of ``model_xml``, ``Plant``, ``run``; see :class:`Params`):
``inertia`` ("body": the rigid bodies have the scenario's mass, centre of mass and yaw inertia
about P0; "effective": a lighter chassis so that the inertia seen by ``(v, omega)`` with the
wheels spinning is the scenario's), ``friction`` (ground friction; default the scenario's
``robot.ground_friction``, else 1), ``wheel_mass``, ``wheel_width``, ``caster_offset``,
``caster_radius``, ``com_height``, ``substeps``, ``solref``, ``integrator``, ``gravity``.
"""

from __future__ import annotations

from typing import Any

from . import _model
from ._model import Inertia, Params, World
from ._run import MujocoResult, Plant, run, run_many, sweep

__all__ = ["Inertia", "MujocoResult", "Params", "Plant", "World", "compare", "model_xml", "run", "run_many", "sweep"]

#: The MuJoCo release this module is written and tested against (``pip install ./python[mujoco]``).
MUJOCO_VERSION = "4.0.1"


def model_xml(scenario: Any, **params: Any) -> str:
    """The MJCF text of ``scenario``'s robot and obstacles (a Scenario, shipped name or path).

    Keywords are :class:`Params` fields. Needs no MuJoCo. Raises ValueError when the scenario's
    numbers cannot make this model (a chassis with no mass left, an inertia too small for the
    wheels) or a parameter is invalid, naming the key.
    """
    from ._run import _scenario

    return _model.build(_scenario(scenario).to_dict(), Params(**params))[0]


def compare(scenario: Any = "paper-traction", laws: Any = None, **kwargs: Any):
    """Both plants on one scenario, side by side (``python -m wmr.mujoco compare``).

    Runs each law (default: the scenario's own and ``enhanced``) on wmr's plant and on MuJoCo;
    returns ``rows`` (S9 metrics of both, MuJoCo's facts) and ``runs``; with ``out=DIR`` writes
    ``comparison.md/.csv/.json/.png/.svg`` and ``model.xml`` there. Other keywords are model
    parameters.
    """
    from ._compare import compare as _c

    return _c(scenario, laws, **kwargs)
