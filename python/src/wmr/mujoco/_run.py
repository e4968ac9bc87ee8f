"""The closed loop: wmr's controller against the MuJoCo plant (docs/mujoco.md)."""

from __future__ import annotations

import math
import os
import time
from typing import Any, Dict, List, Optional

import numpy as np

from . import _model

#: MuJoCo's bound on a control value (``mjMAXVAL``): a torque beyond it, or NaN, is zeroed.
_MAX_TORQUE = 1e10
#: Bounds beyond which a state is unphysical (the run stops as ``diverged``), as wmr's plant.
_STATE_BOUNDS = (1e6, 1e3, 1e3)  # position m, speed m/s, turning rate rad/s


def _mujoco():
    try:
        import mujoco  # noqa: PLC0415
    except ImportError as e:  # pragma: no cover - exercised without the extra
        raise ImportError(
            "wmr.mujoco.run needs MuJoCo: pip install './python[mujoco]' (or pip install mujoco==4.0.1)"
        ) from e
    return mujoco


def _scenario(scenario):
    import wmr  # noqa: PLC0415

    return scenario if isinstance(scenario, wmr.Scenario) else wmr.load(scenario)


class Plant:
    """The MuJoCo plant of a scenario: model, data and the indices the loop reads.

    ``Plant(scenario, **params)`` compiles :func:`wmr.mujoco.model_xml`'s MJCF and puts the
    robot in the scenario's initial state (pose and velocities, wheels rolling).
    """

    def __init__(self, scenario, **params: Any) -> None:
        mujoco = _mujoco()
        self.scenario = _scenario(scenario)
        self.params = _model.Params(**params)
        self.xml, self.world = _model.build(self.scenario.to_dict(), self.params)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.chassis = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "chassis")
        self.footprint = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "footprint")
        self.ground = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ground")
        self.wheels = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("wheel_r", "wheel_l", "caster")]
        self.obstacle_geoms = {
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g): i
            for i, names in enumerate(self.world.obstacle_geoms)
            for g in names
        }
        self.movers = [
            (int(m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"mover{i}")]), v)
            for i, v in self.world.moving
        ]
        self.reset()

    def reset(self) -> None:
        """Back to the scenario's initial state, on wheels that already carry the robot's weight.

        The soft contacts need a few milliseconds to build up their normal forces from a
        robot placed exactly on the ground; during them the wheels would spin without grip. So
        the robot first settles at rest for ``Params.settle`` seconds (no torque, no
        external force), then gets the scenario's pose and velocities (wheels rolling) and
        the clock starts at 0.
        """
        mujoco = _mujoco()
        m, d, w = self.model, self.data, self.world
        mujoco.mj_resetData(m, d)
        init = self.scenario.to_dict()["robot"]["initial"]
        th, v, om = math.radians(init["heading_deg"]), float(init["v"]), float(init["omega"])
        b, r = w.half_track, w.wheel_radius
        for _ in range(int(round(self.params.settle / m.opt.timestep))):
            mujoco.mj_step(m, d)
        d.qpos[0] = float(init["x"])
        d.qpos[1] = float(init["y"])
        d.qpos[7:9] = 0.0
        d.qvel[:] = 0.0
        d.qvel[0:6] = [v * math.cos(th), v * math.sin(th), 0.0, 0.0, 0.0, om]
        d.qvel[6] = (v + b * om) / r
        d.qvel[7] = (v - b * om) / r
        d.qacc_warmstart[:] = 0.0
        d.time = 0.0
        for mid, _ in self.movers:
            d.mocap_pos[mid] = 0.0
        mujoco.mj_forward(m, d)

    def check(self) -> Dict[str, Any]:
        """The robot's mass properties as MuJoCo computes them (``mj_forward``, ``mj_fullM``).

        Returns ``mass`` (``body_subtreemass``, kg), ``com_offset`` (``subtree_com`` ahead of P0
        along the heading, m), ``com_lateral`` (m), ``yaw_inertia`` (the free joint's yaw entry of
        the joint-space inertia matrix, wheels locked: the inertia about the vertical through P0,
        kg m^2), ``effective`` (``G^T M G`` for the rolling map ``G: (v, omega) -> qvel``: the
        2x2 inertia seen by ``(v, omega)``), ``coriolis`` (``g_lat^T M g_omega``: ``M d`` of S1's
        Coriolis term, kg m) and ``wheel_spin`` (each wheel's inertia about its axle, kg m^2).
        """
        mujoco = _mujoco()
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        _full_m(mujoco, m, d, full)
        q = d.qpos
        th = _yaw(q[3], q[4], q[5], q[6])
        c, s = math.cos(th), math.sin(th)
        com = d.subtree_com[self.chassis] - d.xpos[self.chassis]
        b, r = self.world.half_track, self.world.wheel_radius
        g = np.zeros((m.nv, 2))
        g[0, 0], g[1, 0] = c, s
        g[5, 1] = 1.0
        g[6] = [1 / r, b / r]
        g[7] = [1 / r, -b / r]
        g_lat = np.zeros(m.nv)
        g_lat[0], g_lat[1] = -s, c
        eff = g.T @ full @ g
        wr = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "wheel_r")
        return {
            "mass": float(m.body_subtreemass[self.chassis]),
            "com_offset": float(com[0] * c + com[1] * s),
            "com_lateral": float(-com[0] * s + com[1] * c),
            "yaw_inertia": float(full[5, 5]),
            "effective": eff,
            "coriolis": float(g_lat @ full @ g[:, 1]),
            "wheel_spin": float(full[m.jnt_dofadr[wr], m.jnt_dofadr[wr]]),
        }


class Lidar:
    """The scenario's 2-D lidar (``[sensors.lidar]``) cast by MuJoCo's own ray caster.

    One ``mj_multiRay`` per scan from the model's ``lidar`` site (the mount, at mid-height of the
    obstacles), along the beams of ``geometry`` (``wmr.Controller.lidar``: REP 117's
    ``angle_min + i * angle_increment`` in the sensor's frame, turned with the chassis' full
    orientation), against the obstacle geoms only: ``geomgroup`` keeps the obstacles' group
    (``_model.OBSTACLE_GROUP``), which neither the ground nor any of the robot's geoms is in,
    and the chassis body is excluded as well. A ray that hits nothing within ``range_max``
    reads ``+inf``; a hit nearer than ``range_min`` ``-inf``; beyond ``range_max`` ``+inf``;
    with ``noise`` the scenario's ``noise_std`` (Gaussian, added to a hit before it is
    classified) and ``dropout`` (a NaN) apply, drawn from NumPy's generator seeded with
    ``simulation.seed`` (not wmr's stream: the scans are MuJoCo's, not copies of wmr's).

    Scan ``k`` is due at ``k / rate``, taken at the first tick at or after it, at most one per
    tick, stamped with that tick's time, as wmr's lidar.
    """

    def __init__(self, plant: "Plant", geometry: Dict[str, Any], params: Dict[str, Any], seed: int, noise: bool = True):
        mujoco = _mujoco()
        m = plant.model
        self.site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "lidar")
        if self.site < 0:
            raise ValueError("the model has no lidar site: the scenario has no [sensors.lidar]")
        self.chassis = plant.chassis
        a = geometry["angle_min"] + geometry["angle_increment"] * np.arange(int(params["beams"]), dtype=np.float64)
        self.local = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
        n = len(a)
        self.n = n
        self.vec = np.zeros(3 * n)
        self.dist = np.zeros(n)
        self.geomid = np.zeros(n, dtype=np.int32)
        #: The last scan's ranges, m (REP 117), float64: handed to the controller in place.
        self.ranges = np.full(n, np.inf)
        self.group = np.zeros(6, dtype=np.uint8)
        self.group[_model.OBSTACLE_GROUP] = 1
        self.range_min, self.range_max = float(geometry["range_min"]), float(geometry["range_max"])
        self.rate = float(params["rate"])
        self.noise_std = float(params.get("noise_std", 0.0)) if noise else 0.0
        self.dropout = float(params.get("dropout", 0.0)) if noise else 0.0
        self.rng = np.random.default_rng([int(seed), 50])
        self.next = 0
        self.scans = 0
        self._kin = mujoco.mj_kinematics
        self._ray = mujoco.mj_multiRay

    def due(self, t: float) -> bool:
        at = self.next / self.rate
        return t >= at - 1e-9 * max(abs(at), 1.0)

    def scan(self, m, d, t: float) -> np.ndarray:
        """Cast a scan from the current state (positions brought up to date first)."""
        while self.due(t):
            self.next += 1
        self._kin(m, d)
        rot = d.site_xmat[self.site].reshape(3, 3)
        self.vec[:] = (self.local @ rot.T).reshape(-1)
        self._ray(
            m, d, d.site_xpos[self.site], self.vec, self.group, 1, self.chassis, self.geomid, self.dist, None,
            self.n, self.range_max,
        )
        r = self.ranges
        r[:] = self.dist
        hit = self.geomid >= 0
        if self.noise_std > 0:
            r[hit] += self.rng.normal(0.0, self.noise_std, int(hit.sum()))
        r[~hit] = np.inf
        r[hit & (r < self.range_min)] = -np.inf
        r[hit & (r > self.range_max)] = np.inf
        if self.dropout > 0:
            r[self.rng.random(self.n) < self.dropout] = np.nan
        self.scans += 1
        return r


#: ``[controller.velocity]``'s ``time_constant`` default, s (crates/core/src/velocity.rs).
_TIME_CONSTANT_DEFAULT = 0.1


def _full_m(mujoco, m, d, out) -> None:
    """The dense joint-space inertia matrix (MuJoCo 4: ``mj_fullM(m, d, dst)``)."""
    try:
        mujoco.mj_fullM(m, d, out)
    except TypeError:  # MuJoCo 3: mj_fullM(m, dst, d.qM)
        mujoco.mj_fullM(m, out, d.qM)


def _yaw(w: float, x: float, y: float, z: float) -> float:
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


#: The per-tick columns ``wmr._wmr._external_result`` takes (the rest it computes itself).
_EXTERNAL_COLUMNS = (
    "t", "x", "y", "theta", "v", "omega", "v_r", "omega_r", "tau_r", "tau_l", "eso_v", "eso_omega",
    "eso_f_v", "eso_f_omega", "f_v", "f_omega", "e_heading", "potential",
)

#: What is logged per tick from the controller (name in the trajectory, key in the
#: ``diagnostics`` dict of a controller other than ``wmr.Controller``; a missing key logs 0), in
#: the order of ``wmr._wmr._step_logged``'s values after the torques. ``u_v``, ``u_omega``: the
#: applied ``C0^-1 tau_bar`` (the true lumped terms ``f`` are MuJoCo's accelerations minus it).
_DIAG = (
    ("v_r", "v_r"),
    ("omega_r", "omega_r"),
    ("eso_v", "eso_v"),
    ("eso_omega", "eso_omega"),
    ("eso_f_v", "eso_f_v"),
    ("eso_f_omega", "eso_f_omega"),
    ("e_heading", "e_heading"),
    ("potential", "potential"),
    ("u_v", "u_v"),
    ("u_omega", "u_omega"),
)


class MujocoResult:
    """A run on the MuJoCo plant: the same shape as :class:`wmr.Result` (``summary``,
    ``trajectory``, ``scenario``, ``law``, ``failure``, ``status``, ``ok``, ``to_pandas``,
    ``to_mcap``) plus ``mujoco``, the facts only this plant has (see :func:`wmr.mujoco.run`)."""

    def __init__(self, result: Any, facts: Dict[str, Any], plant: Plant) -> None:
        self._result = result
        #: MuJoCo's facts of the run (wheel slip, contact losses, resets, obstacle contacts, ...).
        self.mujoco = facts
        #: The plant the run used (its ``model``, ``data``, ``xml`` and ``world``).
        self.plant = plant

    def __getattr__(self, name: str) -> Any:
        return getattr(self._result, name)

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"<wmr.mujoco result {self.scenario.name!r} law={self.law!r} status={self.status} "
            f"final_e=({s['final_e_x']:.4f}, {s['final_e_y']:.4f}) m, peak slip {self.mujoco['max_slip']:.2e} m/s, "
            f"resets {self.mujoco['resets']}, obstacle contacts {self.mujoco['obstacle_contact_ticks']}>"
        )


def run(
    scenario,
    law: Optional[str] = None,
    *,
    controller=None,
    lidar_noise: bool = True,
    wheel_speeds: str = "encoders",
    **params: Any,
) -> MujocoResult:
    """Close the loop of ``scenario`` with wmr's controller on the MuJoCo plant.

    ``scenario``: a Scenario, shipped name or path; ``law``: a law preset (``wmr.laws()``; None
    keeps the scenario's own). ``controller``: another controller to test instead of
    ``wmr.Controller(scenario, law)``: any object with ``step(t, x, y, theta, v, omega) ->
    (tau_r, tau_l)`` (its ``diagnostics`` dict, if it has one, is logged under the names of
    ``wmr.COLUMNS``). Other keywords are the model's parameters (:class:`wmr.mujoco.Params`).

    Every ``simulation.step`` (SPEC S2's tick order): measure MuJoCo's state at ``t_k`` (P0,
    heading, ``v``, ``omega``), step the controller, hold its wheel torques on the motors and the
    scenario's friction and disturbance as an external force and torque on the chassis, advance
    MuJoCo by ``substeps`` steps in C. The run stops early (status ``diverged``, ``reason`` says
    why) when MuJoCo resets itself, the controller refuses a step, its torques are not finite,
    or the state leaves physical bounds.

    With ``[sensors.lidar]`` and ``sensors.perception = "lidar"`` the controller sees the world
    through :class:`Lidar`, MuJoCo's own rays (``mj_multiRay``) against the obstacle geoms: at
    each tick a scan is due, it is cast from MuJoCo's state at ``t_k`` and handed to the step
    of that tick (``lidar_noise=False``: exact ranges, no dropouts). With a goal reference
    (``kind = "goal"``) the run ends at the tick the robot is within the goal's tolerance, as
    ``wmr run`` ends it.

    With ``robot.drive = "velocity"`` (docs/velocity.md) the robot takes body velocities: every
    ``Controller.period`` (``robot.command_rate``) the controller's ``step_velocity`` gives
    ``(v, omega)``, held until the next, and every tick :class:`wmr.WheelLoop` (wmr's per-wheel PI
    speed loop, its gains, anti-windup and torque limit) turns it into the motors' torques from
    the wheels' measured speeds: ``wheel_speeds="encoders"`` (the default) the hinges' speeds, as
    a motor controller reads its encoders; ``"rolling"`` the speeds ``(v +- b omega) / r`` of
    rolling without slip at the chassis' measured velocity, as on wmr's plant. Not with a lidar
    yet (``step_velocity`` takes no scan).

    Returns a :class:`MujocoResult`: ``summary`` (S9, the keys of ``wmr.run``'s; ``collided``
    from MuJoCo's contacts between the footprint and the obstacle geoms), ``trajectory`` (S11,
    ``wmr.COLUMNS``), ``scenario``, ``law``, ``failure``, ``status``, ``ok``, and ``mujoco``:
    ``max_slip``/``rms_slip`` (wheel contact point's speed over the ground, m/s; ``slip`` per
    tick), ``max_lateral_speed``, ``max_rim_speed`` (m/s), ``contact_losses`` (ticks with a
    wheel or the caster off the ground), ``obstacle_contact_ticks``, ``obstacles_touched``,
    ``geometric_collision_ticks``, ``resets``, ``warnings`` (MuJoCo's counters), ``timestep``,
    ``substeps``, ``wall_seconds`` and ``cpu_seconds`` (the loop's). Raises ImportError without MuJoCo,
    ScenarioError/ValueError for a scenario or law that cannot be used, ValueError for a
    model parameter that cannot make a model.
    """
    import wmr  # noqa: PLC0415

    from .. import _wmr  # noqa: PLC0415

    mujoco = _mujoco()
    plant = Plant(scenario, **params)
    s = plant.scenario
    sd = s.to_dict()
    ctrl = controller if controller is not None else wmr.Controller(s, law)
    # wmr's controller: one call per tick gives the torques and what the trajectory logs
    fast = isinstance(ctrl, getattr(wmr, "Controller", ()))
    step_logged = _wmr._step_logged
    m, d, w = plant.model, plant.data, plant.world
    dt = w.step
    nsub = plant.params.substeps
    n = int(round(sd["simulation"]["duration"] / dt))
    fr = sd["friction"]
    cv, fc, sv = float(fr["viscous_v"]), float(fr["coulomb_v"]), float(fr["smoothing_v"])
    cw, tc, sw = float(fr["viscous_omega"]), float(fr["coulomb_omega"]), float(fr["smoothing_omega"])
    # the disturbance held over [t_k, t_k+1): its mean by Simpson's rule (wmr's RK4 stages)
    ts = np.arange(2 * n + 1, dtype=np.float64) * (0.5 * dt)
    dv, dw = _wmr._disturbance(s, ts)
    hold_v = ((dv[0:-1:2] + 4.0 * dv[1::2] + dv[2::2]) / 6.0).tolist() + [float(dv[-1])]
    hold_w = ((dw[0:-1:2] + 4.0 * dw[1::2] + dw[2::2]) / 6.0).tolist() + [float(dw[-1])]
    qpos, qvel, ctrl_in = d.qpos, d.qvel, d.ctrl
    nq, nv = m.nq, m.nv
    xfrc = d.xfrc_applied[plant.chassis]
    movers = plant.movers
    mocap = d.mocap_pos
    step = ctrl.step
    mj_step = mujoco.mj_step
    # seeing through a lidar: MuJoCo's rays, the geometry the controller expects
    sensors = sd.get("sensors") or {}
    lidar = None
    if sensors.get("perception") == "lidar" and w.lidar:
        if not fast:
            raise ValueError("a lidar scenario needs wmr.Controller (its scans go through Controller.step)")
        lidar = Lidar(plant, ctrl.lidar, sensors["lidar"], int(sd["simulation"].get("seed", 0)), lidar_noise)
    # a velocity-driven robot (docs/velocity.md): the controller's (v, omega) every
    # `command_every` ticks, held, through wmr's wheel-speed loop on the motors every tick
    wheel_loop = None
    if sd["robot"].get("drive") == "velocity":
        if lidar is not None:
            raise ValueError(
                "a velocity-driven robot seeing through a lidar is not supported on MuJoCo yet "
                "(Controller.step_velocity takes no scan)"
            )
        if not hasattr(ctrl, "step_velocity"):
            raise ValueError("a velocity-driven scenario needs a controller with step_velocity(t, x, y, theta, v, omega)")
        wheel_loop = wmr.WheelLoop(s)  # wmr's own loop (crates/sim/src/wheel_loop.rs), step Ts = dt
        if wheel_speeds not in ("encoders", "rolling"):
            raise ValueError(f"wheel_speeds must be \"encoders\" or \"rolling\", not {wheel_speeds!r}")
        encoders = wheel_speeds == "encoders"
        period = float(getattr(ctrl, "period", dt))
        command_every = max(1, int(round(period / dt)))
        vc = sd["controller"].get("velocity") or {}
        tv = float(vc.get("time_constant", _TIME_CONSTANT_DEFAULT))
        tw = float(vc.get("turn_time_constant") or tv)
        held = (0.0, 0.0)
        held_diag = [0.0] * (len(_DIAG) - 2)
    ref = sd["reference"]
    goal = (float(ref["goal"][0]), float(ref["goal"][1]), float(ref["tolerance"])) if ref.get("kind") == "goal" else None
    atan2, sin, cos, tanh = math.atan2, math.sin, math.cos, math.tanh
    two_pi = 2.0 * math.pi
    pos_bound, v_bound, w_bound = _STATE_BOUNDS
    # per tick, flat: the state (qpos, qvel), the continuous heading, the torques, the diagnostics
    rec_q: List[float] = []
    rec_v: List[float] = []
    rec_theta: List[float] = []
    rec_tau: List[float] = []
    rec_diag: List[float] = []
    odd: List[tuple] = []  # (tick, geom1s, geom2s) where the contacts are not the three ground ones
    diag_keys = [k for _, k in _DIAG]
    ground_contacts = 3
    theta = None
    stopped = None
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(n + 1):
        t = k * dt
        q = qpos.tolist()
        qv = qvel.tolist()
        qw, qx, qy, qz = q[3], q[4], q[5], q[6]
        yaw = atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        if theta is None:
            theta = yaw
        else:  # a continuous heading, as wmr's trajectory has
            dth = yaw - theta
            theta += dth - two_pi * round(dth / two_pi)
        c, sn = cos(yaw), sin(yaw)
        v = qv[0] * c + qv[1] * sn
        # the turning rate in the world: the z row of the chassis' rotation times its local
        # angular velocity (the free joint's angular dofs are in the body frame)
        om = (
            2.0 * (qx * qz - qw * qy) * qv[3]
            + 2.0 * (qy * qz + qw * qx) * qv[4]
            + (1.0 - 2.0 * (qx * qx + qy * qy)) * qv[5]
        )
        if not (abs(q[0]) < pos_bound and abs(q[1]) < pos_bound and abs(v) < v_bound and abs(om) < w_bound):
            stopped = (t, f"the MuJoCo state left physical bounds (x={q[0]:.4g}, y={q[1]:.4g}, v={v:.4g}, omega={om:.4g})")
            break
        if wheel_loop is not None:
            if k % command_every == 0:
                held = ctrl.step_velocity(t, q[0], q[1], theta, v, om)
                dg = getattr(ctrl, "diagnostics", None) or {}
                if dg.get("status", "ok") != "ok":
                    stopped = (t, f"the controller refused the step ({dg.get('status')}) and gave zero velocity")
                    break
                # logged as wmr logs a velocity-driven run: the command held as v_r, omega_r, the
                # observer's estimates of the last command instant
                held_diag = [float(held[0]), float(held[1])] + [float(dg.get(key, 0.0)) for key in diag_keys[2:-2]]
            # the motor controller measures its wheels: their encoders (the hinges' speeds), or
            # the speeds of rolling without slip at the chassis' velocity, as on wmr's plant
            wheels = (qv[6], qv[7]) if encoders else wheel_loop.wheel_speeds(v, om)
            tau_r, tau_l = wheel_loop.step(held, wheels)
            rec_diag.extend(held_diag)
            # `u` such that f = nu' - u is the lumped term of the velocity observer's model
            rec_diag.append((held[0] - v) / tv)
            rec_diag.append((held[1] - om) / tw)
        elif fast:
            if lidar is not None and lidar.due(t):
                for mid, (vx, vy) in movers:  # the movers where they are at t_k
                    mocap[mid, 0] = vx * t
                    mocap[mid, 1] = vy * t
                row = step_logged(ctrl, t, q[0], q[1], theta, v, om, lidar.scan(m, d, t))
            else:
                row = step_logged(ctrl, t, q[0], q[1], theta, v, om)
            if row[2] != 1.0:
                stopped = (t, f"the controller refused the step ({ctrl.status}) and gave zero torque")
                break
            tau_r, tau_l = row[0], row[1]
            rec_diag.extend(row[3:])
        else:
            tau_r, tau_l = step(t, q[0], q[1], theta, v, om)
            dg = getattr(ctrl, "diagnostics", None) or {}
            rec_diag.extend([float(dg.get(key, 0.0)) for key in diag_keys])
        rec_q.extend(q)
        rec_v.extend(qv)
        rec_theta.append(theta)
        rec_tau.append(tau_r)
        rec_tau.append(tau_l)
        if k == n or (goal is not None and math.hypot(q[0] - goal[0], q[1] - goal[1]) <= goal[2]):
            break
        if not (abs(tau_r) < _MAX_TORQUE and abs(tau_l) < _MAX_TORQUE):
            # MuJoCo would zero them with only a warning (mjWARN_BADCTRL) and go on
            stopped = (t, f"the controller's torques are not finite or beyond MuJoCo's range ({tau_r!r}, {tau_l!r})")
            break
        ctrl_in[0] = tau_r
        ctrl_in[1] = tau_l
        f = -(cv * v + fc * tanh(v / sv) + hold_v[k])
        xfrc[0] = f * c
        xfrc[1] = f * sn
        xfrc[5] = -(cw * om + tc * tanh(om / sw) + hold_w[k])
        if movers:
            for mid, (vx, vy) in movers:
                mocap[mid, 0] = vx * t
                mocap[mid, 1] = vy * t
        mj_step(m, d, nsub)
        if d.ncon != ground_contacts:
            odd.append((k, d.contact.geom1.tolist(), d.contact.geom2.tolist()))
        if abs(d.time - (k + 1) * dt) > 0.5 * dt:
            # MuJoCo reset the simulation (a bad acceleration, velocity or position): the state
            # is the model's initial one again, so the run cannot go on
            stopped = ((k + 1) * dt, "MuJoCo reset the simulation (unstable: bad acceleration, velocity or position)")
            break
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rows = len(rec_theta)
    rec = {
        "q": np.array(rec_q, dtype=np.float64).reshape(rows, nq),
        "v": np.array(rec_v, dtype=np.float64).reshape(rows, nv),
        "theta": np.array(rec_theta, dtype=np.float64),
        "tau": np.array(rec_tau, dtype=np.float64).reshape(rows, 2),
        "diag": np.array(rec_diag, dtype=np.float64).reshape(rows, len(_DIAG)),
    }
    return _finish(plant, s, law, dt, rec, odd, stopped, wall, cpu, lidar)


def _finish(plant, s, law, dt, rec, odd, stopped, wall, cpu, lidar=None):
    from .. import _wmr  # noqa: PLC0415

    q, qv, th, tau, diag = rec["q"], rec["v"], rec["theta"], rec["tau"], rec["diag"]
    rows = len(th)
    w = plant.world
    b, r = w.half_track, w.wheel_radius
    c, sn = np.cos(th), np.sin(th)
    v = qv[:, 0] * c + qv[:, 1] * sn
    v_lat = -qv[:, 0] * sn + qv[:, 1] * c
    qw, qx, qy, qz = q[:, 3], q[:, 4], q[:, 5], q[:, 6]
    rz = np.stack([2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)], axis=1)
    om = np.einsum("ij,ij->i", rz, qv[:, 3:6])
    # the true accelerations under the held input: MuJoCo's integrators (Euler, implicit with
    # no velocity-dependent forces) advance qvel by timestep * qacc, so the change of the
    # velocities over a period is its mean acceleration (exactly qacc at t_k with 1 substep);
    # the last tick has no step after it and repeats the one before
    acc_v = np.zeros(rows)
    acc_w = np.zeros(rows)
    if rows > 1:
        acc_v[:-1] = np.diff(v) / dt
        acc_w[:-1] = np.diff(om) / dt
        acc_v[-1], acc_w[-1] = acc_v[-2], acc_w[-2]
    names = [nm for nm, _ in _DIAG]
    col = {nm: diag[:, i].copy() for i, nm in enumerate(names)}
    t = np.arange(rows, dtype=np.float64) * dt
    cols = {
        "t": t,
        "x": q[:, 0].copy(),
        "y": q[:, 1].copy(),
        "theta": th,
        "v": v,
        "omega": om,
        "tau_r": tau[:, 0].copy(),
        "tau_l": tau[:, 1].copy(),
        "f_v": acc_v - col["u_v"],
        "f_omega": acc_w - col["u_omega"],
    }
    for nm in names[:8]:
        cols[nm] = col[nm]
    # wheel slip: the contact point's velocity over the ground (the rim's speed against the
    # ground's along the wheel, and the sideways speed; the wheels sit on the axle through P0)
    slip_r = np.hypot(r * qv[:, 6] - (v + b * om), v_lat)
    slip_l = np.hypot(r * qv[:, 7] - (v - b * om), v_lat)
    collided = np.zeros(rows, dtype=bool)
    lost = np.zeros((rows, 3), dtype=bool)
    obstacles_hit = set()
    for k, g1, g2 in odd:
        if k >= rows:
            continue
        pairs = list(zip(g1, g2))
        for gi, g in enumerate(plant.wheels):
            if not any(g in p and plant.ground in p for p in pairs):
                lost[k, gi] = True
        for p in pairs:
            if plant.footprint in p:
                other = p[1] if p[0] == plant.footprint else p[0]
                if other in plant.obstacle_geoms:
                    collided[k] = True
                    obstacles_hit.add(plant.obstacle_geoms[other])
    mj = _mujoco()
    warn = {
        nm: int(plant.data.warning[getattr(mj.mjtWarning, nm)].number)
        for nm in ("mjWARN_BADQACC", "mjWARN_BADQVEL", "mjWARN_BADQPOS", "mjWARN_BADCTRL", "mjWARN_CONTACTFULL", "mjWARN_CNSTRFULL")
    }
    resets = warn["mjWARN_BADQACC"] + warn["mjWARN_BADQVEL"] + warn["mjWARN_BADQPOS"]
    if resets and stopped is None:
        stopped = (rows * dt, "MuJoCo reported an unstable simulation (it resets the state)")
    result = _wmr._external_result(s, law, cols, collided, wall, stopped)
    facts = {
        "max_slip": float(max(slip_r.max(initial=0.0), slip_l.max(initial=0.0))),
        "max_slip_after_1s": float(
            max(slip_r[t >= 1.0].max(initial=0.0), slip_l[t >= 1.0].max(initial=0.0))
        ),
        "rms_slip": float(np.sqrt(np.mean(np.concatenate([slip_r, slip_l]) ** 2))) if rows else 0.0,
        "max_lateral_speed": float(np.abs(v_lat).max(initial=0.0)),
        "max_rim_speed": float(r * np.abs(qv[:, 6:8]).max(initial=0.0)),
        "contact_loss_ticks": {nm: int(lost[:, i].sum()) for i, nm in enumerate(("wheel_r", "wheel_l", "caster"))},
        "contact_losses": int(lost.any(axis=1).sum()),
        "obstacle_contact_ticks": int(collided.sum()),
        "obstacles_touched": sorted(obstacles_hit),
        "geometric_collision_ticks": int(np.sum(result.trajectory["clearance"] < 0.0)) if rows else 0,
        "resets": resets,
        "warnings": warn,
        "scans": lidar.scans if lidar is not None else 0,
        "timestep": float(plant.model.opt.timestep),
        "substeps": plant.params.substeps,
        "wall_seconds": wall,
        "cpu_seconds": cpu,
        "slip": {"t": t, "right": slip_r, "left": slip_l, "lateral": v_lat},
    }
    return MujocoResult(result, facts, plant)


def _one(job):
    scenario, law, params = job
    try:
        r = run(scenario, law, **params)
    except Exception as e:  # noqa: BLE001 - reported per run
        return {"summary": None, "mujoco": None, "failure": None, "error": f"{type(e).__name__}: {e}"}
    facts = {k: v for k, v in r.mujoco.items() if k != "slip"}
    return {"summary": r.summary, "mujoco": facts, "failure": r.failure, "error": None}


def run_many(scenarios, law: Optional[str] = None, *, processes: Optional[int] = None, **params: Any) -> List[Dict[str, Any]]:
    """Run each scenario on MuJoCo (as :func:`run`), in ``processes`` worker processes (default:
    one per core; 1: in this process). Returns one dict per scenario, in order: ``summary``,
    ``mujoco`` (the facts without the per-tick slip arrays), ``failure`` and ``error`` (the
    exception's text when the run could not be made, else None)."""
    jobs = [(s, law, params) for s in scenarios]
    n = processes or os.cpu_count() or 1
    if n <= 1 or len(jobs) <= 1:
        return [_one(j) for j in jobs]
    from concurrent.futures import ProcessPoolExecutor  # noqa: PLC0415

    with ProcessPoolExecutor(max_workers=n) as ex:
        return list(ex.map(_one, jobs, chunksize=1))


def sweep(path_or_text, law: Optional[str] = None, *, processes: Optional[int] = None, **params: Any) -> Dict[str, Any]:
    """A sweep's episodes (``wmr sweep FILE``) under one law, on MuJoCo.

    Each episode's scenario is built as ``wmr sweep`` builds it (law preset, ``[set]``, sampled
    values, random obstacles) and run by :func:`run_many`; each is judged by the sweep's
    ``[success]`` criteria as ``wmr sweep`` judges its episodes. ``law``: one of the sweep's
    laws (default its first). Returns ``episodes`` (one dict per episode: ``episode``,
    ``summary``, ``mujoco``, ``failure`` (None for a success, else ``diverged``, ``collided``,
    ``violated``, ``stuck``, ``final_error``, ``invalid``), ``error``), ``successes``,
    ``contact_episodes`` (episodes with a footprint-obstacle contact) and ``resets``.
    """
    import json  # noqa: PLC0415

    import wmr  # noqa: PLC0415

    from .. import _wmr  # noqa: PLC0415

    source = str(path_or_text) if isinstance(path_or_text, os.PathLike) else path_or_text
    built = _wmr._sweep_scenarios(source, law)
    runnable = [i for i, s in enumerate(built) if isinstance(s, wmr.Scenario)]
    # the episode scenarios have the law applied already (preset, then the sweep's overrides)
    results = run_many([built[i] for i in runnable], None, processes=processes, **params)
    episodes: List[Dict[str, Any]] = [
        {"episode": i, "summary": None, "mujoco": None, "failure": "invalid", "error": s}
        for i, s in enumerate(built)
    ]
    done = [(i, r) for i, r in zip(runnable, results) if r["error"] is None]
    failures = _wmr._sweep_failures(source, [json.dumps(r["summary"]) for _, r in done])
    for (i, r), f in zip(done, failures):
        episodes[i] = {"episode": i, "summary": r["summary"], "mujoco": r["mujoco"], "failure": f, "error": None}
    for i, r in zip(runnable, results):
        if r["error"] is not None:
            episodes[i] = {"episode": i, "summary": None, "mujoco": None, "failure": "error", "error": r["error"]}
    ran = [e for e in episodes if e["mujoco"] is not None]
    return {
        "episodes": episodes,
        "successes": sum(e["failure"] is None for e in episodes),
        "contact_episodes": sum(e["mujoco"]["obstacle_contact_ticks"] > 0 for e in ran),
        "resets": sum(e["mujoco"]["resets"] for e in ran),
    }
