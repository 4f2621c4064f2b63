"""Scenario files: YAML validated into frozen dataclasses, and the built-in scenarios.

A scenario names a world, one or more agents (start, goal, dynamics, sensors, controller) and
the simulation settings. Any unknown key, wrong type, non-finite number, self-intersecting
polygon, or start or goal inside an obstacle is a :class:`~sidestep.core.errors.ScenarioError` that
names the file and the key path. Files are read with ``yaml.safe_load`` (no code is evaluated).
So is input that would hang or overflow: a number beyond ±``MAX_NUMBER`` (1e9; seeds and
controller parameters aside), more than ``MAX_VALUES`` values with the YAML aliases expanded,
more random discs than ``MAX_DISCS`` or than fit in their region (and, in the parameter models,
more than ``sim.MAX_STEPS`` steps or 100000 beams).

Schema (every key but ``agents`` optional)::

    name: mitjans_bug
    description: one line
    world:
      margin: 0.1                      # safety contour of every obstacle (m)
      bounds: [xmin, ymin, xmax, ymax]
      obstacles:
        - rectangle: {center: [0, 0.5], size: [1, 2], angle: 0}
        - polygon: {vertices: [[0, 0], [1, 0], [0, 1]]}
        - circle: {center: [2, 0], radius: 0.3}
          margin: 0.2                  # this obstacle's own margin
          motion: {velocity: [0, 0.5]}  # or {waypoints: [[0, -3]], speed: 0.4}: a loop of offsets
      random_discs:                    # a forest; seed defaults to the run's seed
        - {count: 25, radius: [0.15, 0.35], region: [-3, -3, 3, 3], seed: 4}
      barn: {file: barn_train.npz, index: 0}
    controller: {name: potential_field, params: {k_rep: 0.5}}   # default for every agent
    agents:
      - name: robot
        start: [-3, 0, -0.349]         # x, y (m), heading (rad)
        goal: [3, 1]
        radius: 0.2
        goal_tolerance: 0.1
        dynamics: {model: unicycle, max_speed: 1.0, max_omega: 2.0}
        sensors:
          scan: {n_beams: 72, max_range: 1.5}       # RangeFinder
          proximity: {}                              # ProximitySensor
        controller: {name: bug2}
        map: world                     # the static world is known in advance (Observation.map)
    sim: {dt: 0.1, t_max: 60, stuck_window: 10}
    safety: {time_to_collision: 1.0}   # a collision monitor over every controller ({}: defaults)

Layer: above sim. May import: core, world, robot, sensors, controllers, sim.
"""

from __future__ import annotations

from .discs import _random_discs  # noqa: F401 - the name tests and users had
from .loader import MAX_NUMBER, MAX_VALUES, builtin, builtin_names, load, parse
from .scenario import AgentSpec, Scenario
from .schema import (  # noqa: F401 - the schema is part of this package's API
    MAX_DISCS,
    AgentFileSpec,
    BarnSpec,
    Box,
    CircleSpec,
    ControllerSpec,
    MotionSpec,
    ObstacleSpec,
    PolygonSpec,
    Positive,
    RandomDiscsSpec,
    RectangleSpec,
    ScenarioFile,
    Vec2,
    WorldSpec,
)

__all__ = [
    "MAX_NUMBER",
    "MAX_VALUES",
    "AgentSpec",
    "Scenario",
    "builtin",
    "builtin_names",
    "load",
    "parse",
]
