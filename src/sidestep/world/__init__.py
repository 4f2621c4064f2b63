"""What the robot moves among: shapes (:mod:`.shapes`), flattened into arrays of primitives
(:mod:`.primitives`), their signed distances and clearances (:mod:`.clearance`; the three
gathered, with angle wrapping, in :mod:`.geometry`), exact analytic ray casting
(:mod:`.raycast`, with its compiled twin), obstacles and their motions (:mod:`.obstacles`: the
:data:`~.obstacles.MOTIONS` registry over the :class:`~.obstacles.MotionModel` protocol;
:mod:`.keyframes`, Gazebo's key-framed loops), and the BARN worlds as obstacles (:mod:`.barn`).

May import: :mod:`sidestep.core`. Layers above it: robot, sensors, planning, … .
"""

from __future__ import annotations

from .geometry import Circle, Geometry, Polygon, rectangle, wrap_angle
from .keyframes import Keyframes
from .obstacles import MOTIONS, Linear, Loop, Motion, MotionModel, Obstacle, World
from .raycast import cast_rays, cast_scan

__all__ = [
    "MOTIONS",
    "Circle",
    "Geometry",
    "Keyframes",
    "Linear",
    "Loop",
    "Motion",
    "MotionModel",
    "Obstacle",
    "Polygon",
    "World",
    "cast_rays",
    "cast_scan",
    "rectangle",
    "wrap_angle",
]
