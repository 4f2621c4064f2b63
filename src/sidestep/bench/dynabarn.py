"""The ``dynabarn`` suite: the DynaBARN worlds (Nair et al., "DynaBARN: Benchmarking Metric
Ground Navigation in Dynamic Environments", SSRR 2022), the moving-obstacle part of the BARN
Challenge since 2024, with the challenge's task (its ``run.py``):

- the BARN robot (:class:`~sidestep.bench.builtin.BarnRobot`: a 0.27 m disc, 2 m/s, a 270°
  lidar of 720 beams and 30 m) from (11, 0) heading π to (−9, 0), reached within 1 m, in
  100 s; a collision ends the run, and nothing else does before the limit (no ``stuck``);
- the three walls as static boxes, each cylinder (radius 0.5 m) on its looping key frames
  (the ``keyframes`` motion, :mod:`sidestep.world.keyframes`: Gazebo's spline);
- the BARN score with the optimal time of the straight 20 m at 2 m/s, 10 s.

The data is ``--data FILE`` (a JSON file of the format of ``dynabarn_train.json``, see
``src/sidestep/data/README.md``), else the 30 training worlds that ship with the package
(:func:`sidestep.data.dynabarn_train`). ``--worlds`` picks DynaBARN indexes (0–59). Records add
``world_id`` (the index), ``level`` (easy, medium, hard; the summary's rows by level),
``optimal_time``, ``score_k2`` and ``score_k4``.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, ClassVar

from ..core.errors import SidestepError
from ..core.params import validate
from ..data import dynabarn_train
from .builtin import BarnRobot, barn_params
from .registry import SUITES, Planner, Suite, digest
from .tasks import Task

START = (11.0, 0.0, math.pi)
GOAL = (-9.0, 0.0)
GOAL_TOLERANCE = 1.0
TIME_LIMIT = 100.0
OPTIMAL_TIME = 10.0  # the straight 20 m at 2 m/s
LEVELS = ("easy", "medium", "hard")
BOUNDS = (-10.5, -10.5, 12.0, 10.5)


@dataclass(frozen=True)
class DynaBarnData:
    """A DynaBARN file: its path and its worlds by index."""

    path: str
    worlds: Mapping[int, Mapping[str, Any]]


def _bad(path: Path, key: str, what: str) -> SidestepError:
    return SidestepError(f"{path}: {key}: {what}" if key else f"{path}: {what}")


def _check_world(path: Path, key: str, w: Any) -> None:
    """The keys a world needs, each checked enough for its error to name it."""
    if not isinstance(w, Mapping):
        raise _bad(path, key, "must be a mapping with level, obstacles and walls")
    if w.get("level") not in LEVELS:
        raise _bad(
            path, f"{key}.level", f"must be one of {', '.join(LEVELS)}, got {w.get('level')!r}"
        )
    for name, need in (
        ("obstacles", ("radius", "period", "keyframes")),
        ("walls", ("pose", "size")),
    ):
        items = w.get(name)
        if not isinstance(items, list):
            raise _bad(path, f"{key}.{name}", "must be a list")
        for i, item in enumerate(items):
            if not isinstance(item, Mapping):
                raise _bad(path, f"{key}.{name}[{i}]", "must be a mapping")
            for k in need:
                if k not in item:
                    raise _bad(path, f"{key}.{name}[{i}].{k}", "required key is missing")


@lru_cache(maxsize=4)
def load_dynabarn(path: str | Path) -> DynaBarnData:
    """Read a DynaBARN JSON file; a missing or malformed one is an error naming it (and the
    key)."""
    p = Path(path)
    if not p.is_file():
        raise SidestepError(f"{p}: DynaBARN data file not found")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise SidestepError(f"{p}: not a readable DynaBARN JSON file ({e})") from None
    if not isinstance(data, Mapping) or not isinstance(data.get("worlds"), Mapping):
        raise _bad(p, "", "not a DynaBARN file: no 'worlds' mapping of index → world")
    worlds: dict[int, Mapping[str, Any]] = {}
    for key, w in data["worlds"].items():
        try:
            index = int(key)
        except ValueError:
            raise _bad(p, f"worlds.{key}", "a world's key must be its index") from None
        _check_world(p, f"worlds.{key}", w)
        worlds[index] = w
    if not worlds:
        raise _bad(p, "worlds", "holds no world")
    return DynaBarnData(str(p), dict(sorted(worlds.items())))


def resolve_dynabarn(data: str | None) -> Path:
    """``--data``, else the training split that ships with the package."""
    p = Path(data) if data else dynabarn_train()
    if not p.is_file():
        raise SidestepError(f"{p}: DynaBARN data file not found")
    return p.resolve()


def world_data(path: str, index: int, robot: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """World ``index`` of the file ``path`` as a scenario mapping (the scenario-file format):
    the walls first, then the cylinders."""
    w = load_dynabarn(path).worlds[index]
    r = validate(BarnRobot, dict(robot or {}), "robot")
    walls = [
        {
            "rectangle": {
                "center": [float(x) for x in wall["pose"][:2]],
                "size": [float(s) for s in wall["size"][:2]],
                "angle": float(wall["pose"][5]) if len(wall["pose"]) > 5 else 0.0,
            }
        }
        for wall in w["walls"]
    ]
    cylinders = [
        {
            "circle": {
                "center": [float(v) for v in o["keyframes"][0][1:3]],
                "radius": float(o["radius"]),
            },
            "motion": {
                "type": "keyframes",
                "period": float(o["period"]),
                "keyframes": [[float(v) for v in k] for k in o["keyframes"]],
            },
        }
        for o in w["obstacles"]
    ]
    return {
        "name": f"dynabarn_{index:02d}",
        "description": f"DynaBARN world {index} ({w['level']}, {len(cylinders)} cylinders) of "
        f"{Path(path).name}",
        "world": {"bounds": list(BOUNDS), "obstacles": walls + cylinders},
        "agents": [
            {
                "start": list(START),
                "goal": list(GOAL),
                "radius": r.radius,
                "goal_tolerance": GOAL_TOLERANCE,
                "dynamics": {
                    "model": "unicycle",
                    "max_speed": r.max_speed,
                    "max_omega": r.max_omega,
                },
                "sensors": {"scan": {"n_beams": r.n_beams, "fov": r.fov, "max_range": r.max_range}},
            }
        ],
        "sim": {"dt": 0.1, "t_max": TIME_LIMIT, "stuck_window": TIME_LIMIT, "record_scans": False},
    }


@lru_cache(maxsize=64)
def dynabarn_scenario(path: str, index: int, robot: tuple[tuple[str, Any], ...] = ()) -> Any:
    """DynaBARN world ``index`` of ``path`` as a scenario (``robot`` overrides
    :class:`~sidestep.bench.builtin.BarnRobot`)."""
    from ..core.errors import ScenarioError
    from ..scenarios import parse

    data = world_data(path, index, dict(robot))
    try:
        return parse(data, data["name"])
    except ScenarioError as e:  # named as the file names it: walls[i] or obstacles[j]
        key, n = e.key, len(load_dynabarn(path).worlds[index]["walls"])
        m = re.match(r"world\.obstacles\[(\d+)\](.*)", key)
        if m:
            i = int(m.group(1))
            key = (f"walls[{i}]" if i < n else f"obstacles[{i - n}]") + m.group(2)
        raise SidestepError(f"{path}: worlds.{index}.{key}: {e.message}") from None


@SUITES.register
class DynaBarn(Suite):
    """The DynaBARN worlds of the planner's data file (its ``worlds`` only, when given)."""

    name = "dynabarn"
    summary = "the DynaBARN worlds (--data, --worlds): moving cylinders, the BARN robot"
    scored = True
    robot_settings = True
    group_by: ClassVar[str | None] = "level"

    def plan(self, planner: Planner, suite: str) -> None:
        path = resolve_dynabarn(planner.data)
        db = load_dynabarn(str(path))
        if planner.worlds is not None:
            missing = sorted(planner.worlds - set(db.worlds))
            if missing:
                raise SidestepError(
                    f"{path}: no DynaBARN world with index {missing[0]} (it "
                    f"holds {', '.join(map(str, db.worlds))})"
                )
        pin = digest(path)
        for index in db.worlds:
            if planner.worlds is None or index in planner.worlds:
                dynabarn_scenario(str(path), index, tuple(sorted(planner.settings.robot.items())))
                planner.add(
                    suite,
                    f"dynabarn_{index:02d}",
                    str(path),
                    pin,
                    planner.seeds or self.default_seeds,
                    index,
                    robot=planner.settings.robot,
                )

    def scenario(self, task: Task) -> Any:
        return dynabarn_scenario(task.source, task.index, tuple(sorted(dict(task.robot).items())))

    def world(self, task: Task) -> Any:
        return self.scenario(task).world(task.seed)

    def robots(self, task: Task) -> int:
        return 1

    def params(self, controller: str, params: Mapping[str, Any]) -> dict[str, Any]:
        return barn_params(controller, params)

    def record(self, task: Task, episode: Any, metrics: Mapping[str, Any]) -> dict[str, Any]:
        from ..world.barn import score

        level = load_dynabarn(task.source).worlds[task.index]["level"]
        t = metrics["time_to_goal"]
        return {
            "world_id": task.index,
            "level": level,
            "optimal_time": OPTIMAL_TIME,
            "score_k2": score(episode.reached, t, OPTIMAL_TIME, 2),
            "score_k4": score(episode.reached, t, OPTIMAL_TIME, 4),
        }


__all__ = [
    "GOAL",
    "LEVELS",
    "OPTIMAL_TIME",
    "START",
    "DynaBarn",
    "DynaBarnData",
    "dynabarn_scenario",
    "load_dynabarn",
    "resolve_dynabarn",
    "world_data",
]
