"""The MuJoCo plant: the scenario's robots and world on a physics engine (``engine: mujoco``,
the ``mujoco`` preset; ``pip install sidestep[mujoco]``).

The model is written from the scenario (:mod:`.mujoco_model`) and stepped at its own
``timestep`` h, dt/h steps per control period. Each robot is a differential drive
(Siegwart, Nourbakhsh & Scaramuzza, *Introduction to Autonomous Mobile Robots*, 2011, §3.2):
the input the actuators hand on, as (v, ω), sets its wheels' velocity actuators to

    ω_L = (v − ω b/2) / r,   ω_R = (v + ω b/2) / r       (b the track, r the wheel radius)

and the motion follows from the motors' torques k_v (ω_cmd − ω_wheel), the masses, the wheels'
friction on the floor and the contacts with the obstacles. The pose is read from the robot's
joints; the velocity the controller is told is its wheel encoders', v = r (ω_R + ω_L)/2,
ω = r (ω_R − ω_L)/b. A scan is cast by MuJoCo's own ray casting (``mj_multiRay``) from the
robot's pose at the lidar's height, over the obstacles, their margins' envelopes and the other
robots' chassis, never the robot's own; a sweeping range finder (:mod:`sidestep.sensors.sweep`)
casts each beam by ``mj_ray`` from the pose the robot had when the beam was fired. Collisions
are judged as on every plant, by the 2D check of the robot's disc on its true pose (MuJoCo's
contacts push the robot back, and a contact shows there as a clearance below zero).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..core.errors import ParameterError
from ..sensors.range import RangeFinder, Scan
from ..world.obstacles import World
from .mujoco_model import LIDAR_Z, RobotBody, mjcf
from .plant import PlantConfig

CAST_GROUPS = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)  # obstacles, envelopes, chassis


def require_mujoco() -> Any:
    """The ``mujoco`` module, or a one-line error naming the extra."""
    try:
        import mujoco
    except ImportError:
        raise ParameterError(
            "plant engine mujoco: MuJoCo is not installed (pip install 'sidestep[mujoco]')"
        ) from None
    return mujoco


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class MujocoPlant:
    """The MuJoCo model and state of a run: ``world`` and robots ``robots`` (their discs and
    start poses) with ``plant``'s figures (its ``mass``, ``wheel_radius``, ``track``,
    ``friction``, ``timestep``, ``motor_gain``)."""

    def __init__(self, world: World, robots: Sequence[RobotBody], plant: PlantConfig) -> None:
        mj = require_mujoco()
        self.mj = mj
        self.plant = plant
        self.world = world
        self.xml = mjcf(world, robots, plant)
        self.model = mj.MjModel.from_xml_string(self.xml)
        self.data = mj.MjData(self.model)
        m = self.model

        def joint(name: str) -> tuple[int, int]:
            j = m.joint(name)
            return int(j.qposadr[0]), int(j.dofadr[0])

        self.qpos = np.array(
            [[joint(f"r{i}_{a}")[0] for a in ("x", "y", "yaw")] for i in range(len(robots))]
        )
        self.wheel_dof = np.array(
            [[joint(f"r{i}_{s}")[1] for s in ("left", "right")] for i in range(len(robots))]
        )
        self.ctrl = np.array(
            [[m.actuator(f"r{i}_{s}").id for s in ("left", "right")] for i in range(len(robots))]
        )
        self.chassis_body = [m.body(f"r{i}").id for i in range(len(robots))]
        self.movers = [o for o in world.obstacles if o.motion is not None]
        self.mocap = [int(m.body_mocapid[m.body(f"mover{k}").id]) for k in range(len(self.movers))]
        self._normals = True  # mj_multiRay takes a normals output (4.2 does; older may not)
        for i, r in enumerate(robots):
            self.data.qpos[self.qpos[i]] = r.start
        self.move_obstacles(0.0)
        mj.mj_forward(m, self.data)

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def drive(self, i: int, v: float, w: float) -> None:
        """Robot ``i``'s wheel speeds for (v, ω) (m/s, rad/s): ω_L,R = (v ∓ ω b/2)/r."""
        r, b = self.plant.wheel_radius, self.plant.track
        self.data.ctrl[self.ctrl[i]] = ((v - w * b / 2) / r, (v + w * b / 2) / r)

    def move_obstacles(self, t: float) -> None:
        """Every moving obstacle to its motion's offset at ``t`` (s)."""
        for o, k in zip(self.movers, self.mocap):
            assert o.motion is not None
            dx, dy = o.motion.offset(t)
            self.data.mocap_pos[k] = (dx, dy, 0.0)

    def step(self, n: int) -> None:
        """``n`` physics steps, then the geoms' positions of the new state (for the rays)."""
        self.mj.mj_step(self.model, self.data, nstep=n)
        self.mj.mj_kinematics(self.model, self.data)

    def pose(self, i: int) -> np.ndarray:
        """Robot ``i``'s pose (x, y, θ) (m, m, rad, θ wrapped)."""
        x, y, th = self.data.qpos[self.qpos[i]]
        return np.array([x, y, _wrap(th)])

    def velocity(self, i: int) -> np.ndarray:
        """Robot ``i``'s (v, ω) from its wheel encoders (m/s, rad/s)."""
        wl, wr = self.data.qvel[self.wheel_dof[i]]
        r, b = self.plant.wheel_radius, self.plant.track
        return np.array([r * (wr + wl) / 2, r * (wr - wl) / b])

    def ranges(self, i: int, pose: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        """The exact ranges (m; ``max_range`` where nothing is hit within it) of beams at
        robot-frame ``angles`` from ``pose``, robot ``i``'s own geoms excluded."""
        a = pose[2] + np.asarray(angles, dtype=float)
        n = len(a)
        vec = np.column_stack([np.cos(a), np.sin(a), np.zeros(n)]).ravel()
        dist = np.empty(n)
        geom = np.empty(n, dtype=np.int32)
        pnt = np.array([pose[0], pose[1], LIDAR_Z])
        body = self.chassis_body[i]
        args = (self.model, self.data, pnt, vec, CAST_GROUPS, 1, body, geom, dist)
        if self._normals:
            try:
                self.mj.mj_multiRay(*args, None, n, max_range)
            except TypeError:  # a MuJoCo whose mj_multiRay has no normals argument
                self._normals = False
        if not self._normals:
            self.mj.mj_multiRay(*args, n, max_range)
        return np.where((geom < 0) | (dist < 0) | (dist > max_range), max_range, dist)

    def scan(
        self,
        i: int,
        s: RangeFinder,
        pose: np.ndarray,
        rng: np.random.Generator | None,
        stamp: float | None = None,
    ) -> Scan:
        """Range finder ``s`` of robot ``i`` cast from ``pose``, with its noise and dropouts."""
        r, hit = s.degrade(self.ranges(i, pose, s.angles, s.max_range)[None], rng)
        return Scan(s.angles, r[0], s.max_range, hit[0], stamp, s.noise_std)

    def swept_ranges(
        self, i: int, poses: np.ndarray, angles: np.ndarray, max_range: float
    ) -> np.ndarray:
        """The exact ranges of beams at robot-frame ``angles``, beam k cast from ``poses[k]``
        (the pose at its firing time; B × 3), robot ``i``'s own geoms excluded."""
        poses = np.asarray(poses, dtype=float)
        a = poses[:, 2] + np.asarray(angles, dtype=float)
        out = np.full(len(a), float(max_range))
        pnt, vec = np.zeros(3), np.zeros(3)
        pnt[2] = LIDAR_Z
        geom = np.zeros(1, dtype=np.int32)
        body = self.chassis_body[i]
        for k in range(len(a)):
            pnt[0], pnt[1] = poses[k, 0], poses[k, 1]
            vec[0], vec[1] = math.cos(a[k]), math.sin(a[k])
            d = self.mj.mj_ray(self.model, self.data, pnt, vec, CAST_GROUPS, 1, body, geom)
            if geom[0] >= 0 and 0 <= d <= max_range:
                out[k] = d
        return out

    def sweep(
        self,
        i: int,
        s: RangeFinder,
        poses: np.ndarray,
        rng: np.random.Generator | None,
        stamp: float,
    ) -> Scan:
        """The sweep of range finder ``s`` of robot ``i`` completed at ``stamp``, each beam cast
        from its own pose ``poses`` (B × 3, :func:`sidestep.sensors.sweep.beam_times`), with
        its noise and dropouts."""
        r, hit = s.degrade(self.swept_ranges(i, poses, s.angles, s.max_range)[None], rng)
        return Scan(s.angles, r[0], s.max_range, hit[0], stamp, s.noise_std)


def check_engine(dt: float, plant: PlantConfig, sensors: Sequence[Any]) -> None:
    """A one-line error where a run cannot use the MuJoCo engine: dt not a multiple of the
    physics step."""
    n = dt / plant.timestep
    if abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise ParameterError(
            f"plant.timestep ({plant.timestep:g} s) must divide dt ({dt:g} s) on the mujoco engine"
        )


__all__ = ["MujocoPlant", "check_engine", "require_mujoco"]
