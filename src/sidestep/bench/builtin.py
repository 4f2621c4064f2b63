"""The built-in bench suites:

- ``builtin``: every built-in scenario;
- ``forest``: random disc forests of a set density (discs per m²), one world per seed;
- ``barn``: the BARN worlds (Perille et al., SSRR 2020) of a ``.npz`` file, with the BARN
  Challenge robot: a disc of radius 0.27 m on a unicycle limited to 2 m/s, a 270° lidar of 720
  beams and 30 m range, goal tolerance and time limit from the file.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

from ..controllers.base import controller_class, validate_params
from ..core.errors import ParameterError, SidestepError
from ..core.params import Spec, param, params_model, validate
from ..data import barn_train
from .registry import SUITES, Planner, Suite, digest
from .tasks import Task

BARN_ENV = "SIDESTEP_BARN"


@params_model
class BarnRobot(Spec):
    """The BARN Challenge robot (a Clearpath Jackal as a disc) and its lidar."""

    radius: float = param(0.27, "body radius (m): a circle around the Jackal's footprint", gt=0)
    max_speed: float = param(2.0, "top speed (m/s)", gt=0)
    max_omega: float = param(2.0, "top turn rate (rad/s)", gt=0)
    n_beams: int = param(720, "lidar beams", gt=0)
    fov: float = param(1.5 * math.pi, "lidar field of view (rad): 270°", gt=0)
    max_range: float = param(30.0, "lidar range (m)", gt=0)


@params_model
class ForestSpec(Spec):
    """A random disc forest between a start and a goal ``length`` m apart."""

    density: float = param(0.15, "discs per m² of the forest region", gt=0)
    length: float = param(8.0, "length of the forest region along start → goal (m)", gt=0)
    width: float = param(6.0, "width of the forest region (m)", gt=0)
    radius: tuple[float, float] = param((0.15, 0.3), "disc radius range [low, high] (m)")


def resolve_barn(data: str | None) -> Path:
    """``--data``, else $SIDESTEP_BARN, else the training split that ships with the package
    (:func:`sidestep.data.barn_train`)."""
    if data:
        p = Path(data)
    elif os.environ.get(BARN_ENV):
        p = Path(os.environ[BARN_ENV])
    else:
        p = barn_train()
    if not p.is_file():
        hint = "" if data else f" (give --data FILE or set {BARN_ENV})"
        raise SidestepError(f"{p}: BARN data file not found{hint}")
    return p.resolve()


def barn_params(controller: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """On BARN the robot has only its lidar: a controller with a ``sensing`` (or, as the MPCs,
    ``obstacles``) choice that offers ``scan`` uses it unless told otherwise
    (``potential_field`` would otherwise read a proximity sensor that sees every cylinder,
    through walls; the MPCs would find no proximity sensor at all)."""
    p = dict(params)
    cls = controller_class(controller)
    for key in ("sensing", "obstacles"):
        if key in cls.Params.__pydantic_fields__ and key not in p:
            try:
                validate_params(cls, {**p, key: "scan"})
            except ParameterError:
                continue
            p[key] = "scan"
            break
    return p


@lru_cache(maxsize=4)
def _barn(path: str) -> Any:
    from ..world.barn import load_barn

    return load_barn(path)


@lru_cache(maxsize=64)
def barn_scenario(path: str, index: int, robot: tuple[tuple[str, Any], ...] = ()) -> Any:
    """BARN world ``index`` of ``path`` as a scenario: the challenge's robot (``robot``
    overrides :class:`BarnRobot`) from the file's start to its goal, the file's time limit."""
    from ..scenarios import parse

    bd = _barn(path)
    r = validate(BarnRobot, dict(robot), "robot")
    data: dict[str, Any] = {
        "name": f"barn_{int(bd.world_id[index]):03d}",
        "description": f"BARN world {int(bd.world_id[index])} of {Path(path).name}",
        "world": {"barn": {"file": str(path), "index": index}},
        "agents": [
            {
                "start": [float(v) for v in bd.start_pose],
                "goal": [float(v) for v in bd.goal_xy],
                "radius": r.radius,
                "goal_tolerance": float(bd.goal_tolerance),
                "dynamics": {
                    "model": "unicycle",
                    "max_speed": r.max_speed,
                    "max_omega": r.max_omega,
                },
                "sensors": {"scan": {"n_beams": r.n_beams, "fov": r.fov, "max_range": r.max_range}},
            }
        ],
        "sim": {"dt": 0.1, "t_max": float(bd.time_limit_s), "record_scans": False},
    }
    return parse(data, data["name"])


@lru_cache(maxsize=16)
def forest_scenario(density: float) -> Any:
    """The forest of ``density`` discs/m²: a ``length`` × ``width`` m region of discs (drawn
    from the run's seed) between a start and a goal 2 m beyond each end."""
    from ..scenarios import parse

    f = ForestSpec(density=density)
    hx, hy = f.length / 2, f.width / 2
    count = round(density * f.length * f.width)
    data: dict[str, Any] = {
        "name": f"forest_d{density:g}",
        "description": f"{count} random discs in {f.length:g} x {f.width:g} m ({density:g} per m²)",
        "world": {
            "margin": 0.05,
            "bounds": [-hx - 3, -hy - 1, hx + 3, hy + 1],
            "random_discs": [
                {
                    "count": count,
                    "radius": list(f.radius),
                    "region": [-hx, -hy, hx, hy],
                    "clearance": 0.4,
                }
            ],
        },
        "agents": [
            {
                "start": [-hx - 2, 0.0, 0.0],
                "goal": [hx + 2, 0.0],
                "radius": 0.2,
                "goal_tolerance": 0.2,
                "sensors": {
                    "scan": {"n_beams": 90, "max_range": 3.0},
                    "proximity": {"max_range": 3.0},
                },
            }
        ],
        "sim": {"dt": 0.05, "t_max": 60.0},
    }
    return parse(data, data["name"])


@SUITES.register
class Builtin(Suite):
    """Every built-in scenario, one seed by default."""

    name = "builtin"
    summary = "every built-in scenario"

    def plan(self, planner: Planner, suite: str) -> None:
        from ..scenarios import builtin_names, load

        for name in builtin_names():
            path = Path(load(name).source)
            planner.add(suite, name, name, digest(path), planner.seeds or self.default_seeds)


@SUITES.register
class Forest(Suite):
    """Random disc forests of each of the planner's densities, one world per seed."""

    name = "forest"
    summary = "random disc forests (--density), one world per seed"
    default_seeds = 10

    def plan(self, planner: Planner, suite: str) -> None:
        for d in planner.densities:
            try:
                spec = ForestSpec(density=d)
            except Exception as e:  # pydantic's ValidationError
                raise ParameterError(f"--density {d!r}: must be a positive number") from e
            planner.add(
                suite, f"forest_d{d:g}", repr(spec.density), "", planner.seeds or self.default_seeds
            )

    def scenario(self, task: Task) -> Any:
        return forest_scenario(float(task.source))

    def robots(self, task: Task) -> int:
        return 1


@SUITES.register
class Barn(Suite):
    """The BARN worlds of the planner's data file (its ``worlds`` only, when given)."""

    name = "barn"
    summary = "the BARN worlds (--data, --worlds) with the BARN Challenge robot"
    scored = True
    robot_settings = True

    def plan(self, planner: Planner, suite: str) -> None:
        path = resolve_barn(planner.data)
        bd = _barn(str(path))
        pin = digest(path)
        ids = [int(i) for i in bd.world_id]
        if planner.worlds is not None:
            missing = sorted(planner.worlds - set(ids))
            if missing:
                raise SidestepError(f"{path}: no BARN world with id {missing[0]}")
        for k, wid in enumerate(ids):
            if planner.worlds is None or wid in planner.worlds:
                planner.add(
                    suite,
                    f"barn_{wid:03d}",
                    str(path),
                    pin,
                    planner.seeds or self.default_seeds,
                    k,
                    robot=planner.settings.robot,
                )
        planner.barn_path = str(path)

    def scenario(self, task: Task) -> Any:
        return barn_scenario(task.source, task.index, tuple(sorted(dict(task.robot).items())))

    def world(self, task: Task) -> Any:
        return _barn(task.source).world(task.index)

    def robots(self, task: Task) -> int:
        return 1

    def params(self, controller: str, params: Mapping[str, Any]) -> dict[str, Any]:
        return barn_params(controller, params)

    def record(self, task: Task, episode: Any, metrics: Mapping[str, Any]) -> dict[str, Any]:
        from ..world.barn import score

        bd = _barn(task.source)
        ot = float(bd.optimal_time_s[task.index])
        return {
            "world_id": int(bd.world_id[task.index]),
            "optimal_time": ot,
            "score_k2": score(episode.reached, metrics["time_to_goal"], ot, 2),
            "score_k4": score(episode.reached, metrics["time_to_goal"], ot, 4),
        }


__all__ = [
    "BARN_ENV",
    "Barn",
    "BarnRobot",
    "Builtin",
    "Forest",
    "ForestSpec",
    "barn_params",
    "barn_scenario",
    "forest_scenario",
    "resolve_barn",
]
