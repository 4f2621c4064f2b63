"""The MJCF model of a run on the MuJoCo plant (:mod:`.mujoco_plant`): the world's shapes as
geoms and every robot as a differential drive, written from the scenario (no MuJoCo import).

World (the true shapes collide, the shapes the sensors see are what the rays hit):

    circle            a cylinder of its radius, 1 m tall
    rectangle         a box (the grid worlds' merged runs of cells: ``World.from_occupancy``)
    convex polygon    a prism mesh; a non-convex one as the prisms of its constrained Delaunay
                      triangles (MuJoCo collides a mesh by its convex hull)
    margin m > 0      a ray-only envelope: the cylinder of radius + m, or the polygon's edges as
                      capsules of radius m at the lidar's height, whose section in that plane is
                      the Minkowski sum polygon ⊕ disc(m) exactly
    moving obstacle   the same geoms in a mocap body, moved each step to its motion's offset

Robot i (``r{i}``): a body on slide joints x, y, z and a hinge about z (roll and pitch held:
the 2D robot of the simulator, with gravity loading its wheels), its chassis the robot's disc
as a cylinder (what the 2D checks and the other robots' scans see), two wheels on hinges about
their axles ``track`` apart, driven by velocity actuators (torque = k_v (ω_cmd − ω)), and a
frictionless caster sphere behind them. A wheel touches the floor as a sphere of its radius:
one contact point under the axle (a tyre's patch, narrow beside the track; a cylinder's
several points across its width scrub on every turn, and MuJoCo's soft friction lets them
creep, about 20 % of the turn rate). The contact bits keep the wheels and the caster on the
floor only and the chassis on the obstacles and the other chassis only.

Geom groups: 0 the obstacles' true shapes, 1 the margins' envelopes, 2 the chassis (these three
are cast), 3 the floor, the wheels and the caster (never cast).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..world.obstacles import Obstacle, World
from ..world.shapes import Circle, Polygon
from .plant import PlantConfig

HEIGHT = 1.0  # m: every obstacle's height
LIDAR_Z = 0.2  # m above the floor: where the rays are cast
CHASSIS = (0.05, 0.35)  # m: the chassis cylinder's bottom and top above the floor
CASTER_RADIUS = 0.04  # m, assumed
WHEEL_MASS = 0.477  # kg each, assumed: the figure Jackal-derived wheel URDFs carry
# the Jackal's chassis inertia about its centre (kg·m²) for its 16.523 kg (jackal_description's
# base_link: ixx, iyy, izz), scaled to the chassis mass of the model
JACKAL_INERTIA = (0.3136, 0.3922, 0.4485, 16.523)
OBSTACLE_BITS = 'contype="4" conaffinity="0"'
ENVELOPE_BITS = 'contype="0" conaffinity="0" group="1"'
FLOOR_BITS = 'contype="2" conaffinity="2" group="3"'


@dataclass(frozen=True)
class RobotBody:
    """A robot of the model: its disc ``radius`` (m) and start pose (x, y, θ)."""

    radius: float
    start: tuple[float, float, float]


def _f(*xs: float) -> str:
    return " ".join(f"{x:.9g}" for x in xs)


def _rectangle(v: np.ndarray) -> tuple[np.ndarray, tuple[float, float], float] | None:
    """(centre, half sizes, angle) of a 4-vertex polygon that is a rectangle, else None."""
    if len(v) != 4:
        return None
    e = np.roll(v, -1, axis=0) - v
    n = np.hypot(e[:, 0], e[:, 1])
    if n.min() <= 0:
        return None
    cos = np.abs(np.sum(e * np.roll(e, -1, axis=0), axis=1)) / (n * np.roll(n, -1))
    if cos.max() > 1e-9:
        return None
    return v.mean(axis=0), (n[0] / 2, n[1] / 2), math.atan2(e[0, 1], e[0, 0])


def _convex(v: np.ndarray) -> bool:
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    return bool((cross >= -1e-12).all())


def _pieces(v: np.ndarray) -> list[np.ndarray]:
    """Convex pieces of a simple polygon: itself, or its constrained Delaunay triangles."""
    if _convex(v):
        return [v]
    import shapely

    tris = shapely.constrained_delaunay_triangles(shapely.Polygon(v))
    return [np.asarray(t.exterior.coords)[:3] for t in shapely.get_parts(tris)]


class _Writer:
    """The MJCF text of the world's geoms and its meshes."""

    def __init__(self) -> None:
        self.assets: list[str] = []

    def shape(self, shape: Circle | Polygon, margin: float, name: str) -> list[str]:
        """The geoms of one obstacle (its true shape, then the envelope of its margin)."""
        h = HEIGHT / 2
        out = []
        if isinstance(shape, Circle):
            cx, cy = shape.center
            out.append(
                f'<geom name="{name}" type="cylinder" size="{_f(shape.radius, h)}" '
                f'pos="{_f(cx, cy, h)}" {OBSTACLE_BITS}/>'
            )
            if margin > 0:
                out.append(
                    f'<geom name="{name}_m" type="cylinder" size="{_f(shape.radius + margin, h)}" '
                    f'pos="{_f(cx, cy, h)}" {ENVELOPE_BITS}/>'
                )
            return out
        v = np.asarray(shape.vertices, dtype=float)
        rect = _rectangle(v)
        if rect is not None:
            c, (hx, hy), a = rect
            out.append(
                f'<geom name="{name}" type="box" size="{_f(hx, hy, h)}" pos="{_f(c[0], c[1], h)}" '
                f'euler="{_f(0, 0, a)}" {OBSTACLE_BITS}/>'
            )
        else:
            for k, p in enumerate(_pieces(v)):
                c = p.mean(axis=0)
                q = p - c
                verts = [(x, y, z) for z in (-h, h) for x, y in q]
                mesh = f"{name}_p{k}"
                self.assets.append(f'<mesh name="{mesh}" vertex="{_f(*np.ravel(verts))}"/>')
                out.append(
                    f'<geom name="{mesh}" type="mesh" mesh="{mesh}" pos="{_f(c[0], c[1], h)}" '
                    f"{OBSTACLE_BITS}/>"
                )
        if margin > 0:
            for k, (a, b) in enumerate(zip(v, np.roll(v, -1, axis=0))):
                out.append(
                    f'<geom name="{name}_m{k}" type="capsule" size="{_f(margin)}" '
                    f'fromto="{_f(a[0], a[1], LIDAR_Z, b[0], b[1], LIDAR_Z)}" {ENVELOPE_BITS}/>'
                )
        return out


def _robot(i: int, r: RobotBody, p: PlantConfig) -> list[str]:
    R, b = p.wheel_radius, p.track
    m_chassis = max(p.mass - 2 * WHEEL_MASS, 0.1 * p.mass)
    ixx, iyy, izz, m0 = JACKAL_INERTIA
    s = m_chassis / m0
    lo, hi = CHASSIS
    caster_x = -min(0.2, 0.7 * r.radius)
    friction = _f(p.friction, 0.005, 0.0001)
    wheel = (
        f'type="sphere" size="{_f(R)}" mass="{_f(WHEEL_MASS)}" friction="{friction}" {FLOOR_BITS}'
    )
    return [
        f'<body name="r{i}" pos="{_f(0, 0, R)}">',
        f'  <joint name="r{i}_x" type="slide" axis="1 0 0"/>',
        f'  <joint name="r{i}_y" type="slide" axis="0 1 0"/>',
        f'  <joint name="r{i}_z" type="slide" axis="0 0 1"/>',
        f'  <joint name="r{i}_yaw" type="hinge" axis="0 0 1"/>',
        f'  <inertial pos="0 0 0" mass="{_f(m_chassis)}" diaginertia="{_f(ixx * s, iyy * s, izz * s)}"/>',
        f'  <geom name="r{i}_chassis" type="cylinder" size="{_f(r.radius, (hi - lo) / 2)}" '
        f'pos="{_f(0, 0, (hi + lo) / 2 - R)}" contype="1" conaffinity="5" group="2" mass="0"/>',
        f'  <geom name="r{i}_caster" type="sphere" size="{_f(CASTER_RADIUS)}" '
        f'pos="{_f(caster_x, 0, CASTER_RADIUS - R)}" mass="0" condim="1" priority="1" '
        f'friction="0 0 0" {FLOOR_BITS}/>',
        f'  <body name="r{i}_left" pos="{_f(0, b / 2, 0)}">',
        f'    <joint name="r{i}_left" type="hinge" axis="0 1 0"/>',
        f"    <geom {wheel}/>",
        "  </body>",
        f'  <body name="r{i}_right" pos="{_f(0, -b / 2, 0)}">',
        f'    <joint name="r{i}_right" type="hinge" axis="0 1 0"/>',
        f"    <geom {wheel}/>",
        "  </body>",
        "</body>",
    ]


def mjcf(world: World, robots: Sequence[RobotBody], plant: PlantConfig) -> str:
    """The MJCF text of ``world`` with ``robots`` (see the module); moving obstacle k is the
    mocap body ``mover{k}`` (its offset at t = 0: the origin)."""
    w = _Writer()
    body: list[str] = [
        f'<geom name="floor" type="plane" size="0 0 1" '
        f'friction="{_f(plant.friction, 0.005, 0.0001)}" {FLOOR_BITS}/>'
    ]
    moving: list[Obstacle] = []
    for k, o in enumerate(world.obstacles):
        if o.motion is None:
            body += w.shape(o.shape, o.margin, f"o{k}")
        else:
            moving.append(o)
    for k, o in enumerate(moving):
        body += [f'<body name="mover{k}" mocap="true" pos="0 0 0">']
        body += ["  " + g for g in w.shape(o.shape, o.margin, f"mover{k}_g")]
        body += ["</body>"]
    for i, r in enumerate(robots):
        body += _robot(i, r, plant)
    motors = [
        f'<velocity name="r{i}_{side}" joint="r{i}_{side}" kv="{_f(plant.motor_gain)}"/>'
        for i in range(len(robots))
        for side in ("left", "right")
    ]
    return "\n".join(
        [
            '<mujoco model="sidestep">',
            '<compiler angle="radian" autolimits="true"/>',
            f'<option timestep="{_f(plant.timestep)}" integrator="implicitfast"/>',
            "<asset>",
            *w.assets,
            "</asset>",
            "<worldbody>",
            *body,
            "</worldbody>",
            "<actuator>",
            *motors,
            "</actuator>",
            "</mujoco>",
        ]
    )


__all__ = ["LIDAR_Z", "RobotBody", "mjcf"]
