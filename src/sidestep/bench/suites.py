"""Suites of runs: which scenarios, which controllers, which seeds, and how one run is built.

A :class:`Task` is one run — a scenario, a controller with its parameters, a seed — small and
picklable, so that it travels to a process pool or a Dask worker; :func:`execute` runs it and
returns its records. Suites:

- ``builtin``: every built-in scenario;
- ``forest``: random disc forests of a set density (discs per m²), one world per seed;
- ``barn``: the BARN worlds (Perille et al., SSRR 2020) of a ``.npz`` file, with the BARN
  Challenge robot: a disc of radius 0.27 m on a unicycle limited to 2 m/s, a 270° lidar of 720
  beams and 30 m range, goal tolerance and time limit from the file;
- any scenario file (or a folder of them).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..controllers.base import controller_class, validate_params
from ..core.errors import ParameterError, SidestepError
from ..core.params import Spec, as_dict, overrides_from, param, params_model, validate
from ..data import barn_train
from ..sim.config import SimConfig

SUITES = ("builtin", "forest", "barn")
BARN_ENV = "SIDESTEP_BARN"
# wall_s, cpu_s: the whole run, wall-clock and CPU time of its process (s)
TIMING_KEYS = ("compute_ms_median", "compute_ms_p95", "wall_s", "cpu_s")
MAX_PATH_POINTS = 200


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


@dataclass(frozen=True)
class Settings:
    """What a command line fixes for every task: overrides and suite options."""

    params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    sim: Mapping[str, Any] = field(default_factory=dict)
    robot: Mapping[str, Any] = field(default_factory=dict)
    safety: Mapping[str, Any] | None = None  # a collision monitor's parameters; None: off


@dataclass(frozen=True)
class Task:
    """One run: ``scenario`` of ``suite`` (``source`` locates it, ``digest`` pins its content,
    ``index`` is the BARN world's position in its file) driven by ``controller`` with its
    validated ``params`` from ``seed``; ``sim``/``robot`` override settings."""

    suite: str
    scenario: str
    source: str
    digest: str
    controller: str
    params: Any  # the controller's validated Params
    seed: int
    index: int = -1
    sim: Mapping[str, Any] = field(default_factory=dict)
    robot: Mapping[str, Any] = field(default_factory=dict)
    record: str = field(default="", compare=False)  # a folder to record the run in (not in id)
    record_format: str = field(default="foxglove", compare=False)
    safety: Mapping[str, Any] | None = None  # the collision monitor's parameters; None: off

    @property
    def id(self) -> str:
        key = {
            "suite": self.suite, "scenario": self.scenario, "digest": self.digest,
            "index": self.index, "controller": self.controller, "params": as_dict(self.params),
            "seed": self.seed, "sim": dict(self.sim), "robot": dict(self.robot),
        }
        if self.safety is not None:  # runs without a monitor keep the ids they had
            key["safety"] = dict(self.safety)
        text = json.dumps(key, sort_keys=True, default=str)
        return hashlib.sha1(text.encode()).hexdigest()[:16]


@dataclass
class Plan:
    """The tasks of a command, and the scenario files that could not be loaded."""

    tasks: list[Task]
    problems: list[tuple[str, str]]
    barn_path: str | None = None


# ------------------------------------------------------------------------------ validation
def parse_controllers(text: str) -> list[str]:
    """``a,b,c`` or ``all``; every name must be registered."""
    from ..controllers import names

    if text.strip() == "all":
        return names()
    chosen = [c.strip() for c in text.split(",") if c.strip()]
    if not chosen:
        raise ParameterError("--controllers: no controller named")
    for c in chosen:
        controller_class(c)
    if len(set(chosen)) != len(chosen):
        raise ParameterError(f"--controllers {text!r}: a controller is named twice")
    return chosen


def parse_settings(items: Sequence[str], controllers: Sequence[str],
                   params_file: str | None = None, monitor: bool = False) -> Settings:
    """``--params FILE`` and ``--set`` items in the one override grammar
    (:func:`sidestep.core.params.parse_overrides`): ``CONTROLLER.key=value`` (one of
    ``controllers``; a bare ``key=value`` when only one is benchmarked), ``sim.key=value`` or
    ``robot.key=value`` (the BARN robot), each validated now so that a typo fails before any
    run starts. ``monitor`` (``--safety``) or any ``safety.key=value`` puts a collision monitor
    over every controller."""
    ov = overrides_from(items, params_file)
    one = len(controllers) == 1
    allowed = ["sim", "robot", "safety", *controllers] + ([None, "controller"] if one else [])
    for t in ov.targets():
        if t not in allowed:
            what = ("a bare key needs a target: expected CONTROLLER.key=value, sim.key=value or "
                    "robot.key=value") if t is None else (
                f"{t!r} is not one of the benchmarked controllers ({', '.join(controllers)}) "
                "nor 'sim' or 'robot'")
            raise ParameterError(f"{ov.origin(t)}: {what}")
    params = {c: ov.controller(c) if one else ov.get(c) for c in controllers}
    for c in controllers:
        cls = controller_class(c)
        ov.validated(cls.Params(), [None, "controller", c] if one else [c],
                     what=f"controller {c!r}: parameter ")
    ov.validated(SimConfig(), ["sim"], "sim")
    ov.validated(BarnRobot(), ["robot"], "robot")
    safety = None
    if "safety" in ov.targets() or monitor:
        from ..controllers.safety import SafetyParams

        safety = as_dict(ov.validated(SafetyParams(), ["safety"], "safety",
                                      "collision monitor: parameter "))
    return Settings(params, ov.get("sim"), ov.get("robot"), safety)


def parse_worlds(text: str | None) -> set[int] | None:
    """BARN world ids: ``3,7,10-20``."""
    if not text:
        return None
    out: set[int] = set()
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part:
                a, b = part.split("-", 1)
                out.update(range(int(a), int(b) + 1))
            elif part:
                out.add(int(part))
    except ValueError:
        raise ParameterError(f"--worlds {text!r}: expected ids like 3,7,10-20") from None
    return out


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


def _digest(path: Path) -> str:
    return hashlib.sha1(path.read_bytes()).hexdigest()[:12]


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


def _validated(controller: str, params: Mapping[str, Any]) -> Any:
    return validate_params(controller_class(controller), params)


# -------------------------------------------------------------------------------- planning
class _Tasks:
    """The tasks of a plan as its suites add them: every controller, every seed."""

    def __init__(self, controllers: Sequence[str], settings: Settings) -> None:
        self.controllers, self.settings = controllers, settings
        self.tasks: list[Task] = []

    def add(self, suite: str, scenario: str, source: str, digest: str, n_seeds: int,
            index: int = -1, robot: Mapping[str, Any] | None = None) -> None:
        for c in self.controllers:
            user = dict(self.settings.params.get(c, {}))
            p = _validated(c, barn_params(c, user) if suite == "barn" else user)
            for s in range(n_seeds):
                self.tasks.append(Task(suite, scenario, source, digest, c, p, s, index,
                                       dict(self.settings.sim), dict(robot or {}),
                                       safety=self.settings.safety))


def _plan_forests(tasks: _Tasks, densities: Sequence[float], seeds: int | None) -> None:
    for d in densities:
        try:
            spec = ForestSpec(density=d)
        except Exception as e:  # pydantic's ValidationError
            raise ParameterError(f"--density {d!r}: must be a positive number") from e
        tasks.add("forest", f"forest_d{d:g}", repr(spec.density), "", seeds or 10)


def _plan_barn(tasks: _Tasks, data: str | None, worlds: set[int] | None, seeds: int | None) -> str:
    """The BARN worlds (those of ``worlds`` only, when given); the data file's path."""
    path = resolve_barn(data)
    bd = _barn(str(path))
    digest = _digest(path)
    ids = [int(i) for i in bd.world_id]
    if worlds is not None:
        missing = sorted(worlds - set(ids))
        if missing:
            raise SidestepError(f"{path}: no BARN world with id {missing[0]}")
    for k, wid in enumerate(ids):
        if worlds is None or wid in worlds:
            tasks.add("barn", f"barn_{wid:03d}", str(path), digest, seeds or 1, k,
                      robot=tasks.settings.robot)
    return str(path)


def _scenario_files(entry: str, problems: list[tuple[str, str]]) -> list[Path]:
    """The scenario files an entry names: a file, or every .yaml of a folder."""
    p = Path(entry)
    if p.is_dir():
        found = sorted([*p.glob("*.yaml"), *p.glob("*.yml")])
        if not found:
            problems.append((entry, "folder holds no .yaml scenario file"))
        return found
    if p.suffix in (".yaml", ".yml") or p.exists():
        return [p]
    raise SidestepError(
        f"{entry!r}: not a suite ({', '.join(SUITES)}) nor a scenario file or folder"
    )


def plan(
    suites: Sequence[str],
    controllers: Sequence[str],
    settings: Settings | None = None,
    seeds: int | None = None,
    data: str | None = None,
    worlds: set[int] | None = None,
    densities: Sequence[float] = (0.15,),
) -> Plan:
    """Every (scenario, controller, seed) of ``suites``; broken scenario files are reported in
    ``problems`` and left out, the rest still planned."""
    from ..scenarios import builtin_names, load

    tasks = _Tasks(controllers, settings or Settings())
    problems: list[tuple[str, str]] = []
    barn_path: str | None = None
    files: list[Path] = []
    for entry in suites:
        if entry == "builtin":
            for name in builtin_names():
                path = Path(load(name).source)
                tasks.add("builtin", name, name, _digest(path), seeds or 1)
        elif entry == "forest":
            _plan_forests(tasks, densities, seeds)
        elif entry == "barn":
            barn_path = _plan_barn(tasks, data, worlds, seeds)
        else:
            files.extend(_scenario_files(entry, problems))
    for f in files:
        try:
            sc = load(str(f))
        except SidestepError as e:
            problems.append((str(f), str(e)))
            continue
        tasks.add("files", sc.name, str(f.resolve()), _digest(f), seeds or 1)
    out = tasks.tasks
    ids = [t.id for t in out]
    if len(set(ids)) != len(ids):
        seen: set[str] = set()
        out = [t for t in out if not (t.id in seen or seen.add(t.id))]
    return Plan(out, problems, barn_path)


def robots(task: Task) -> int:
    """The robots of ``task``'s scenario: a run gives one record per robot (BARN and forest
    worlds have one)."""
    if task.suite in ("barn", "forest"):
        return 1
    return len(_scenario(task.source).agents)


# ------------------------------------------------------------------------------- execution
@lru_cache(maxsize=4)
def _barn(path: str) -> Any:
    from ..world.barn import load_barn

    return load_barn(path)


@lru_cache(maxsize=64)
def _scenario(source: str) -> Any:
    from ..scenarios import load

    return load(source)


@lru_cache(maxsize=64)
def barn_scenario(path: str, index: int, robot: tuple[tuple[str, Any], ...] = ()) -> Any:
    """BARN world ``index`` of ``path`` as a scenario: the challenge's robot (``robot``
    overrides :class:`BarnRobot`) from the file's start to its goal, the file's time limit."""
    from ..scenarios import parse

    bd = _barn(path)
    r = validate(BarnRobot, dict(robot), "robot")
    data = {
        "name": f"barn_{int(bd.world_id[index]):03d}",
        "description": f"BARN world {int(bd.world_id[index])} of {Path(path).name}",
        "world": {"barn": {"file": str(path), "index": index}},
        "agents": [{
            "start": [float(v) for v in bd.start_pose], "goal": [float(v) for v in bd.goal_xy],
            "radius": r.radius, "goal_tolerance": float(bd.goal_tolerance),
            "dynamics": {"model": "unicycle", "max_speed": r.max_speed, "max_omega": r.max_omega},
            "sensors": {"scan": {"n_beams": r.n_beams, "fov": r.fov, "max_range": r.max_range}},
        }],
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
    count = int(round(density * f.length * f.width))
    data = {
        "name": f"forest_d{density:g}",
        "description": f"{count} random discs in {f.length:g} x {f.width:g} m ({density:g} per m²)",
        "world": {
            "margin": 0.05,
            "bounds": [-hx - 3, -hy - 1, hx + 3, hy + 1],
            "random_discs": [{"count": count, "radius": list(f.radius),
                              "region": [-hx, -hy, hx, hy], "clearance": 0.4}],
        },
        "agents": [{
            "start": [-hx - 2, 0.0, 0.0], "goal": [hx + 2, 0.0], "radius": 0.2,
            "goal_tolerance": 0.2,
            "sensors": {"scan": {"n_beams": 90, "max_range": 3.0}, "proximity": {"max_range": 3.0}},
        }],
        "sim": {"dt": 0.05, "t_max": 60.0},
    }
    return parse(data, data["name"])


__all__ = ["Task", "Plan", "Settings", "BarnRobot", "ForestSpec", "SUITES", "TIMING_KEYS", "plan",
           "parse_controllers", "parse_settings", "parse_worlds", "resolve_barn", "barn_params",
           "barn_scenario", "forest_scenario", "robots"]
