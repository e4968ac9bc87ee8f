"""The MJCF of a scenario's robot and world (docs/mujoco.md), and its checks with MuJoCo.

Text only: this module does not import MuJoCo, so ``model_xml`` works without it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple
from xml.sax.saxutils import quoteattr

#: Height of the obstacle prisms and of the chassis' footprint cylinder, m (the world is
#: planar: any height that keeps the footprint off the ground and inside the obstacles works).
OBSTACLE_HEIGHT = 0.4
#: Bottom and top of the footprint cylinder above the ground, m.
FOOTPRINT_Z = (0.12, 0.22)
#: Radius of the smallest geom made for a point obstacle or a wall of zero thickness, m.
MIN_SIZE = 1e-3
#: Collision groups (MuJoCo: two geoms collide if ``contype1 & conaffinity2`` or the reverse).
_GROUND, _WHEEL, _FOOT = 1, 2, 4
#: The geom group (MuJoCo's ``group``, 0-5) of the obstacles: the lidar's rays
#: (``mj_multiRay``'s ``geomgroup``) see this group only, never the ground or the robot.
OBSTACLE_GROUP = 3
#: Height of the lidar's rays above the ground, m: mid-height of the obstacle prisms.
LIDAR_Z = OBSTACLE_HEIGHT / 2


@dataclass(frozen=True)
class Params:
    """The MuJoCo model's own parameters (everything the scenario does not say).

    ``inertia``: ``"body"`` makes the rigid bodies match the scenario (total mass ``m``, centre
    of mass ``d`` ahead of P0, yaw inertia ``J`` about P0, wheels locked); the spinning wheels
    then add ``2 I_s / r^2`` and ``2 I_s b^2 / r^2`` to the inertia seen by ``(v, omega)``.
    ``"effective"`` makes the chassis lighter so that the effective values are the scenario's:
    ``M + 2 I_s/r^2 = m``, ``J_body + 2 I_s b^2/r^2 = J`` and ``M d' = m d`` (the Coriolis term
    of S1).
    """

    #: ``"body"`` or ``"effective"`` (see above).
    inertia: str = "body"
    #: Wheel-ground friction coefficient; None: the scenario's ``robot.ground_friction``, or 1.
    friction: Optional[float] = None
    #: Mass of each driven wheel, kg (a solid disc: spin inertia ``m_w r^2 / 2``).
    wheel_mass: float = 0.25
    #: Width of each wheel, m (enters the wheel's inertia about its diameter).
    wheel_width: float = 0.03
    #: Caster position ahead of P0, m: far enough ahead of the centre of mass that the driven
    #: wheels carry most of the weight (0.5 m with the paper's 0.17 m: two thirds, 32 N each,
    #: enough for 1.6 N m per wheel at mu = 1; docs/mujoco.md).
    caster_offset: float = 0.5
    #: Radius of the frictionless caster sphere, m.
    caster_radius: float = 0.02
    #: A second frictionless caster behind the axle, ``rear_caster`` m behind P0, held
    #: ``rear_caster_gap`` above the ground so that it only touches when the chassis pitches
    #: back (a wheelie bar). ``"auto"``: at the footprint's rear edge when the chassis' weight
    #: cannot hold the motors' reaction, ``m g d < 2 torque_limit`` (the robot would flip over
    #: backwards under full torque: the Jackal of ``sweeps/jackal.toml``, 17 kg with its centre
    #: of mass 0.02 m ahead of the axle and 8 N m per wheel), else none; None: never.
    rear_caster: Any = "auto"
    #: The rear caster's clearance above the ground at rest, m.
    rear_caster_gap: float = 0.005
    #: Height of the chassis' centre of mass above the axle, m.
    com_height: float = 0.0
    #: MuJoCo steps per control period: the MuJoCo timestep is ``simulation.step / substeps``.
    substeps: int = 1
    #: Contact ``solref`` (time constant s, damping ratio) of the wheels and the caster.
    solref: Tuple[float, float] = (0.002, 1.0)
    #: Time the robot settles on its wheels at rest before the run starts, s (see ``Plant.reset``).
    settle: float = 0.2
    #: MuJoCo's integrator.
    integrator: str = "implicitfast"
    #: Gravity, m/s^2.
    gravity: float = 9.81

    def check(self) -> None:
        """Raise ValueError naming the parameter that cannot make a model."""
        if self.inertia not in ("body", "effective"):
            raise ValueError(f"inertia: expected 'body' or 'effective', got {self.inertia!r}")
        for name in ("wheel_mass", "wheel_width", "caster_radius", "gravity"):
            val = getattr(self, name)
            if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
                raise ValueError(f"{name}: must be a positive finite number, got {val!r}")
        if self.friction is not None and not (math.isfinite(self.friction) and self.friction > 0):
            raise ValueError(f"friction: must be a positive finite number, got {self.friction!r}")
        if not (isinstance(self.substeps, int) and 1 <= self.substeps <= 1000):
            raise ValueError(f"substeps: must be an integer in 1..1000, got {self.substeps!r}")
        if not (math.isfinite(self.settle) and 0 <= self.settle <= 10):
            raise ValueError(f"settle: must be in 0..10 s, got {self.settle!r}")
        if not math.isfinite(self.com_height):
            raise ValueError(f"com_height: must be finite, got {self.com_height!r}")
        tc, dr = self.solref
        if not (tc > 0 and dr > 0):
            raise ValueError(f"solref: time constant and damping ratio must be positive, got {self.solref!r}")
        if self.integrator not in ("Euler", "implicit", "implicitfast"):
            raise ValueError(f"integrator: expected Euler, implicit or implicitfast, got {self.integrator!r}")


@dataclass(frozen=True)
class Inertia:
    """The mass properties the MJCF is built from (SI units)."""

    #: Total mass of the rigid bodies, kg.
    mass: float
    #: Their centre of mass ahead of P0, m.
    com_offset: float
    #: Their yaw inertia about P0 with the wheels locked, kg m^2.
    yaw_inertia: float
    #: Mass (kg), centre-of-mass position ahead of P0 (m) and own yaw inertia (kg m^2) of the chassis.
    chassis: Tuple[float, float, float]
    #: Wheel mass (kg), spin inertia (kg m^2) and inertia about a diameter (kg m^2).
    wheel: Tuple[float, float, float]
    #: The inertia seen by ``(v, omega)`` with the wheels rolling: ``diag(m_eff, J_eff)``.
    effective: Tuple[float, float]
    #: ``M d``, the coefficient of S1's Coriolis term, kg m.
    coriolis: float


@dataclass
class World:
    """What the MJCF is made of: the scenario's numbers the loop needs as well."""

    params: Params
    inertia: Inertia
    friction: float
    half_track: float
    wheel_radius: float
    footprint: float
    step: float
    #: Obstacle geom names per obstacle index, and the moving ones' velocity (m/s).
    obstacle_geoms: List[List[str]] = field(default_factory=list)
    moving: List[Tuple[int, Tuple[float, float]]] = field(default_factory=list)
    #: The footprint polygon (robot frame about P0, m), or None for the cylinder of
    #: ``footprint``'s radius.
    polygon: Optional[List[Tuple[float, float]]] = None
    #: True if the model has the lidar's site (the scenario has ``[sensors.lidar]``).
    lidar: bool = False


def _robot_inertia(robot: Dict[str, Any], p: Params) -> Inertia:
    m, J, d = float(robot["mass"]), float(robot["inertia"]), float(robot["com_offset"])
    b, r = float(robot["half_track"]), float(robot["wheel_radius"])
    mw, w = p.wheel_mass, p.wheel_width
    i_spin = 0.5 * mw * r * r
    i_diam = 0.25 * mw * r * r + mw * w * w / 12.0
    add_m, add_j = 2.0 * i_spin / (r * r), 2.0 * i_spin * b * b / (r * r)
    if p.inertia == "effective":
        mass, yaw = m - add_m, J - add_j
        com = m * d / mass if mass > 0 else float("nan")
    else:
        mass, yaw, com = m, J, d
    mc = mass - 2.0 * mw
    if not mc > 0:
        raise ValueError(
            f"robot.mass = {m} kg leaves no mass for the chassis with two wheels of {mw} kg "
            f"(inertia={p.inertia!r}): use a lighter wheel_mass"
        )
    xc = mass * com / mc  # the wheels sit at P0's abscissa
    wheels_yaw = 2.0 * (i_diam + mw * b * b)
    jc = yaw - wheels_yaw - mc * xc * xc
    if not jc > 0:
        raise ValueError(
            f"robot.inertia = {J} kg m^2 is too small for this model: the wheels ({wheels_yaw:.4g}) and the "
            f"chassis' centre-of-mass term ({mc * xc * xc:.4g}) already need more (inertia={p.inertia!r})"
        )
    return Inertia(
        mass=mass,
        com_offset=com,
        yaw_inertia=yaw,
        chassis=(mc, xc, jc),
        wheel=(mw, i_spin, i_diam),
        effective=(mass + add_m, yaw + add_j),
        coriolis=mass * com,
    )


def _f(x: float) -> str:
    return repr(float(x))


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


def _obstacle_geoms(i: int, o: Dict[str, Any]) -> Tuple[List[str], List[str]]:
    """The MJCF geoms (and assets) of obstacle ``i``, at its position at ``t = 0``."""
    h = OBSTACLE_HEIGHT / 2
    attrs = f'contype="0" conaffinity="{_FOOT}" group="{OBSTACLE_GROUP}" rgba="0.75 0.3 0.25 1"'
    kind = o["kind"]
    geoms: List[str] = []
    assets: List[str] = []
    name = f"obstacle{i}"
    if kind == "circle":
        cx, cy = o["center"]
        rad = max(float(o["radius"]), MIN_SIZE)
        geoms.append(f'<geom name="{name}" type="cylinder" size="{_v(rad, h)}" pos="{_v(cx, cy, h)}" {attrs}/>')
    elif kind == "rectangle":
        cx, cy = o["center"]
        wd, ht = o["size"]
        yaw = math.radians(float(o.get("rotation_deg", 0.0)))
        geoms.append(
            f'<geom name="{name}" type="box" size="{_v(wd / 2, ht / 2, h)}" pos="{_v(cx, cy, h)}" '
            f'euler="0 0 {_f(yaw)}" {attrs}/>'
        )
    elif kind == "polygon":
        # a convex prism: the vertices at the ground and at the top, relative to their mean
        vs = [(float(x), float(y)) for x, y in o["vertices"]]
        mx = sum(x for x, _ in vs) / len(vs)
        my = sum(y for _, y in vs) / len(vs)
        pts = [(x - mx, y - my, z) for z in (-h, h) for x, y in vs]
        assets.append(f'<mesh name="{name}" vertex="{" ".join(_v(*p) for p in pts)}"/>')
        geoms.append(f'<geom name="{name}" type="mesh" mesh="{name}" pos="{_v(mx, my, h)}" {attrs}/>')
    elif kind == "segment":
        (ax, ay), (bx, by) = o["start"], o["end"]
        t = max(float(o.get("thickness", 0.0)), 2 * MIN_SIZE)
        length = math.hypot(bx - ax, by - ay)
        yaw = math.atan2(by - ay, bx - ax)
        # the points within t/2 of the segment: a box and a cylinder at each end
        if length > 0:
            geoms.append(
                f'<geom name="{name}" type="box" size="{_v(length / 2, t / 2, h)}" '
                f'pos="{_v((ax + bx) / 2, (ay + by) / 2, h)}" euler="0 0 {_f(yaw)}" {attrs}/>'
            )
        for j, (ex, ey) in enumerate(((ax, ay), (bx, by))):
            geoms.append(
                f'<geom name="{name}_end{j}" type="cylinder" size="{_v(t / 2, h)}" pos="{_v(ex, ey, h)}" {attrs}/>'
            )
    else:
        raise ValueError(f"obstacles[{i}]: kind {kind!r} has no MuJoCo geometry here")
    return geoms, assets


def _rear_caster(robot: Dict[str, Any], p: Params, ine: Inertia, foot: float) -> Optional[float]:
    """How far behind P0 the rear caster sits (m), or None for none (``Params.rear_caster``)."""
    rc = p.rear_caster
    if rc is None:
        return None
    if rc != "auto":
        x = float(rc)
        if not (math.isfinite(x) and x > 0):
            raise ValueError(f"rear_caster: a positive distance behind P0 (m), 'auto' or None, got {rc!r}")
        return x
    limit = robot.get("torque_limit")
    if limit is None or not math.isfinite(float(limit)):
        return None
    if ine.mass * p.gravity * ine.com_offset >= 2.0 * float(limit):
        return None
    polygon = robot.get("footprint")
    return -min(float(x) for x, _ in polygon) if polygon else foot


def _geom_names(geoms: List[str]) -> List[str]:
    return [g.split('name="', 1)[1].split('"', 1)[0] for g in geoms]


def build(scenario: Dict[str, Any], p: Params) -> Tuple[str, World]:
    """The MJCF text of a resolved scenario (``Scenario.to_dict()``) and the facts the loop needs."""
    p.check()
    robot = scenario["robot"]
    sim = scenario["simulation"]
    r, b = float(robot["wheel_radius"]), float(robot["half_track"])
    foot = float(robot["footprint_radius"])
    mu = p.friction if p.friction is not None else float(robot.get("ground_friction", 1.0))
    ine = _robot_inertia(robot, p)
    mc, xc, jc = ine.chassis
    mw, i_spin, i_diam = ine.wheel
    caster_x = float(p.caster_offset)
    if not (math.isfinite(caster_x) and caster_x > ine.com_offset):
        raise ValueError(
            f"caster_offset = {caster_x} m: the caster must be ahead of the centre of mass "
            f"({ine.com_offset:.4g} m ahead of P0), or the robot tips over"
        )
    init = robot["initial"]
    yaw0 = math.radians(float(init["heading_deg"]))
    step = float(sim["step"])
    dt = step / p.substeps
    tc, dr = p.solref
    # a chassis plate's roll and pitch inertias (any positive values that satisfy the
    # triangle inequality; the planar motion does not see them)
    jxx = jyy = 0.6 * jc
    cz = p.com_height
    caster_z = p.caster_radius - r
    fz0, fz1 = FOOTPRINT_Z
    rear_x = _rear_caster(robot, p, ine, foot)
    rear = ""
    if rear_x is not None:
        rear = (
            f'<geom name="rear_caster" type="sphere" size="{_f(p.caster_radius)}" '
            f'pos="{_v(-rear_x, 0, caster_z + p.rear_caster_gap)}" contype="{_WHEEL}" conaffinity="0" condim="1" '
            f'priority="1" solref="{_v(tc, dr)}" mass="0" rgba="0.5 0.5 0.5 1"/>'
        )
    obstacles = scenario.get("obstacles", [])
    geoms: List[str] = []
    assets: List[str] = []
    world = World(params=p, inertia=ine, friction=mu, half_track=b, wheel_radius=r, footprint=foot, step=step)
    foot_attrs = f'contype="{_FOOT}" conaffinity="0" mass="0" rgba="0.2 0.4 0.8 0.4"'
    fz = (fz0 + fz1) / 2 - r
    polygon = robot.get("footprint")
    if polygon:
        # the footprint polygon as a convex prism (a collision with it is a collision in the
        # sense of the footprint's edge), its vertices relative to their mean as the obstacles'
        vs = [(float(x), float(y)) for x, y in polygon]
        mx = sum(x for x, _ in vs) / len(vs)
        my = sum(y for _, y in vs) / len(vs)
        hz = (fz1 - fz0) / 2
        pts = [(x - mx, y - my, z) for z in (-hz, hz) for x, y in vs]
        assets.append(f'<mesh name="footprint" vertex="{" ".join(_v(*q) for q in pts)}"/>')
        footprint_geom = f'<geom name="footprint" type="mesh" mesh="footprint" pos="{_v(mx, my, fz)}" {foot_attrs}/>'
        world.polygon = vs
    else:
        footprint_geom = (
            f'<geom name="footprint" type="cylinder" size="{_v(foot, (fz1 - fz0) / 2)}" pos="{_v(0, 0, fz)}" {foot_attrs}/>'
        )
    lidar = (scenario.get("sensors") or {}).get("lidar")
    lidar_site = ""
    if lidar:
        # the lidar's site at its mount, at the rays' height: rays start here (mj_multiRay)
        lx, ly, lyaw = (float(v) for v in lidar.get("mount", (0.0, 0.0, 0.0)))
        lidar_site = f'<site name="lidar" pos="{_v(lx, ly, LIDAR_Z - r)}" euler="0 0 {_f(math.radians(lyaw))}"/>'
        world.lidar = True
    bodies: List[str] = []
    for i, o in enumerate(obstacles):
        g, a = _obstacle_geoms(i, o)
        assets.extend(a)
        world.obstacle_geoms.append(_geom_names(g))
        vel = o.get("velocity")
        if vel is not None and (vel[0] != 0.0 or vel[1] != 0.0):
            # a moving obstacle: a mocap body moved by the loop, its geoms relative to it
            world.moving.append((i, (float(vel[0]), float(vel[1]))))
            bodies.append(f'<body name="mover{i}" mocap="true" pos="0 0 0">' + "".join(g) + "</body>")
        else:
            geoms.extend(g)
    wheel = (
        f'contype="{_WHEEL}" conaffinity="0" condim="3" friction="{_v(mu, 0, 0)}" '
        f'solref="{_v(tc, dr)}" priority="1" rgba="0.15 0.15 0.15 1"'
    )
    xml = f"""<mujoco model={quoteattr("wmr " + str(scenario.get("name", "")))}>
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{_f(dt)}" integrator="{p.integrator}" cone="elliptic" gravity="0 0 {_f(-p.gravity)}"/>
  <asset>
    {"".join(assets)}
  </asset>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" contype="{_GROUND}" conaffinity="{_WHEEL}" friction="{_v(mu, 0, 0)}" rgba="0.85 0.85 0.8 1"/>
    {"".join(geoms)}
    {"".join(bodies)}
    <body name="chassis" pos="{_v(init["x"], init["y"], r)}" euler="0 0 {_f(yaw0)}">
      <freejoint name="chassis"/>
      <inertial pos="{_v(xc, 0, cz)}" mass="{_f(mc)}" diaginertia="{_v(jxx, jyy, jc)}"/>
      {footprint_geom}
      <geom name="caster" type="sphere" size="{_f(p.caster_radius)}" pos="{_v(caster_x, 0, caster_z)}" contype="{_WHEEL}" conaffinity="0" condim="1" priority="1" solref="{_v(tc, dr)}" mass="0" rgba="0.5 0.5 0.5 1"/>
      {rear}
      <site name="p0" pos="0 0 0"/>
      {lidar_site}
      <body name="wheel_r" pos="{_v(0, -b, 0)}">
        <joint name="wheel_r" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0" mass="{_f(mw)}" diaginertia="{_v(i_diam, i_spin, i_diam)}"/>
        <geom name="wheel_r" type="sphere" size="{_f(r)}" {wheel}/>
      </body>
      <body name="wheel_l" pos="{_v(0, b, 0)}">
        <joint name="wheel_l" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0" mass="{_f(mw)}" diaginertia="{_v(i_diam, i_spin, i_diam)}"/>
        <geom name="wheel_l" type="sphere" size="{_f(r)}" {wheel}/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau_r" joint="wheel_r" gear="1"/>
    <motor name="tau_l" joint="wheel_l" gear="1"/>
  </actuator>
</mujoco>
"""
    return xml, world
