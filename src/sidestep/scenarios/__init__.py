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

    name: seed_bug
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

import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal, Mapping

import numpy as np
import yaml

from ..controllers import make
from ..controllers.base import controller_class, override_params, validate_params
from ..core.errors import ParameterError, ScenarioError, SidestepError
from ..core.params import Invalid, load_yaml, override, validate
from ..robot.dynamics import MODELS, Dynamics
from ..sensors.range import ProximitySensor, RangeFinder
from ..sim.loop import Agent, SimConfig, Simulator
from ..world.geometry import Circle, Polygon, clearance, polygon_problem, rectangle
from ..world.obstacles import Motion, Obstacle, World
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


# ------------------------------------------------------------------------ the loaded scenario
@dataclass(frozen=True, eq=False)
class AgentSpec:
    """One validated agent: a controller is made fresh from it for every run."""

    name: str
    start: np.ndarray
    goal: np.ndarray
    radius: float
    goal_tolerance: float
    dynamics: Dynamics
    sensors: dict[str, RangeFinder | ProximitySensor]
    controller: str
    params: Any  # the controller's validated Params
    map: str | None = None


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario; :meth:`simulator` builds a ready-to-run :class:`Simulator`."""

    name: str
    description: str
    source: str
    agents: tuple[AgentSpec, ...]
    sim: SimConfig
    world_spec: WorldSpec
    base_dir: str
    _fixed_world: World
    safety: Any = None  # SafetyParams of a collision monitor over every agent, or None

    def world(self, seed: int | None = 0) -> World:
        """The world, with random discs drawn from ``seed`` when their own seed is unset."""
        if not self.world_spec.random_discs:
            return self._fixed_world
        keep = [(a.start[:2], a.radius) for a in self.agents] + [(a.goal, a.radius) for a in self.agents]
        extra: list[Obstacle] = []
        for i, rd in enumerate(self.world_spec.random_discs):
            key = f"world.random_discs[{i}]"
            problem = _discs_problem(rd)
            if problem:
                raise ScenarioError(self.source, f"{key}.{problem[0]}", problem[1])
            s = rd.seed if rd.seed is not None else (0 if seed is None else seed) * 1000 + i
            discs = _random_discs(rd, np.random.default_rng(s), keep, self.world_spec.margin)
            if len(discs) < rd.count:
                raise ScenarioError(self.source, f"{key}.count", (
                    f"only {len(discs)} of {rd.count} discs fit in the region (seed {s}): ask for "
                    "fewer, or make the region larger, the discs smaller, or min_gap or clearance less"))
            extra += discs
        return World(self._fixed_world.obstacles + tuple(extra), self._fixed_world.bounds)

    def simulator(
        self,
        controller: str | None = None,
        params: Mapping[str, Any] | None = None,
        seed: int | None = 0,
        sim: Mapping[str, Any] | None = None,
        prior_map: Literal["world", "empty"] | None = None,
        safety: Any = None,
    ) -> Simulator:
        """A simulator for this scenario. ``controller`` replaces every agent's; ``params``
        (a mapping of overrides, or a validated ``Params``) is applied to each agent's
        parameters — the scenario's own when the controller is the scenario's; ``sim`` (a
        mapping of overrides or a :class:`SimConfig`) to the simulation settings, validated
        again; ``prior_map="world"`` gives every agent without a map of its own the static world
        as its prior map (as the agent key ``map: world`` does), ``"empty"`` gives an agent
        whose controller reads a map an empty one of the world's extent (a benchmark: the
        controller maps the obstacles with its scan). A controller that reads what its agent
        lacks is refused (:class:`~sidestep.core.errors.ParameterError`). ``safety`` wraps every
        controller in a collision monitor (True, a mapping of its parameters, or
        :class:`~sidestep.controllers.safety.SafetyParams`); None keeps the scenario's own
        ``safety`` key, False turns it off."""
        if prior_map not in (None, "world", "empty"):
            raise ParameterError(f"prior_map must be None, 'world' or 'empty', got {prior_map!r}")
        cfg = self.sim
        if isinstance(sim, SimConfig):
            cfg = sim
        elif sim:
            try:
                cfg = override(cfg, sim, "sim")
            except Invalid as e:
                raise ParameterError(f"{self.source}: override {e}") from None
        world = self.world(seed)
        guard = self.safety if safety is None else safety
        agents = [_agent(a, world, controller, params, prior_map, guard) for a in self.agents]
        try:
            return Simulator(world, agents, cfg, seed, scenario=self.name)
        except ParameterError as e:  # a controller that reads what its agent lacks: which file
            raise ParameterError(f"{self.source}: {e}") from None

    def run(self, controller: str | None = None, params: Mapping[str, Any] | None = None,
            seed: int | None = 0, sim: Mapping[str, Any] | None = None,
            prior_map: Literal["world", "empty"] | None = None, safety: Any = None) -> list:
        """Run to the end; the list of episodes, one per agent."""
        return self.simulator(controller, params, seed, sim, prior_map, safety).run()


def _agent(a: AgentSpec, world: World, controller: str | None, params: Any,
           prior_map: str | None, safety: Any = None) -> Agent:
    """A fresh agent of ``a`` (see :meth:`Scenario.simulator` for the arguments)."""
    name = controller or a.controller
    cls = controller_class(name)
    base = a.params if name == a.controller else cls.Params()
    if isinstance(params, cls.Params):
        p = params
    else:
        p = override_params(cls, base, params) if params else base
    ctrl = make(name, p, monitor=safety)
    choice = a.map or prior_map
    known = None
    if choice == "world":
        known = World(world.static, world.bounds)
    elif choice == "empty" and "map" in ctrl.needs:
        known = World((), world.extent())
    return Agent(controller=ctrl, start=a.start.copy(), goal=a.goal.copy(), dynamics=a.dynamics,
                 radius=a.radius, sensors=dict(a.sensors), goal_tolerance=a.goal_tolerance,
                 name=a.name, prior_map=known)


def _discs_problem(rd: RandomDiscsSpec) -> tuple[str, str] | None:
    """(key, message) of a ``random_discs`` entry that cannot be placed, or None (the count,
    radii and seed are bounded by the schema)."""
    x0, y0, x1, y1 = rd.region
    if not (x0 < x1 and y0 < y1) or not np.isfinite([x1 - x0, y1 - y0]).all():
        return "region", ("must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax, "
                          f"got {list(rd.region)}")
    return None


def _random_discs(
    rd: RandomDiscsSpec, rng: np.random.Generator, keep: list, margin: float
) -> list[Obstacle]:
    """Up to ``rd.count`` discs by rejection sampling from at most ``max(100 * count, 200000)``
    candidates; each candidate (x, y, radius) is kept if it clears every ``keep`` disc and every
    disc kept before it. Candidates are drawn and screened in batches, with the result of drawing
    them one by one."""
    from scipy.spatial import cKDTree

    x0, y0, x1, y1 = rd.region
    lo, hi = sorted(rd.radius)
    low, high = np.array([x0, y0, lo]), np.array([x1, y1, hi])
    kp = np.array([p for p, _ in keep], dtype=float).reshape(-1, 2)
    kr = np.array([rad for _, rad in keep], dtype=float)
    reach = (2 * hi + rd.min_gap) * (1 + 1e-6)  # no two discs farther apart than this conflict
    got = np.empty((0, 3))  # the kept discs: x, y, radius
    budget = max(100 * rd.count, 200_000)
    while len(got) < rd.count and budget > 0:
        n = min(budget, 1024)
        budget -= n
        c = low + (high - low) * rng.random((n, 3))  # what rng.uniform draws, candidate by candidate
        c = c[~(np.hypot(c[:, None, 0] - kp[:, 0], c[:, None, 1] - kp[:, 1])
                < c[:, None, 2] + kr + margin + rd.clearance).any(axis=1)]
        if len(got) and len(c):
            i, j = _near(cKDTree(c[:, :2]), cKDTree(got[:, :2]), reach)
            hit = np.hypot(c[i, 0] - got[j, 0], c[i, 1] - got[j, 1]) < c[i, 2] + got[j, 2] + rd.min_gap
            c = np.delete(c, i[hit], axis=0)
        # the survivors clear the discs kept before; now each other, in order
        clash = np.zeros((len(c), len(c)), dtype=bool)
        if len(c) > 1:
            i, j = _near(cKDTree(c[:, :2]), cKDTree(c[:, :2]), reach)
            i, j = i[j < i], j[j < i]
            clash[i, j] = np.hypot(c[i, 0] - c[j, 0], c[i, 1] - c[j, 1]) < c[i, 2] + c[j, 2] + rd.min_gap
        kept = np.zeros(len(c), dtype=bool)
        room = rd.count - len(got)
        for k in range(len(c)):
            if room == 0:
                break
            if not (clash[k, :k] & kept[:k]).any():
                kept[k] = True
                room -= 1
        got = np.vstack([got, c[kept]])
    return [Obstacle(Circle((float(x), float(y)), float(r)), margin) for x, y, r in got]


def _near(a: Any, b: Any, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (into ``a``, into ``b``) of the points of two KD-trees within ``reach``."""
    pairs = a.sparse_distance_matrix(b, reach, output_type="ndarray")
    return pairs["i"].astype(np.intp), pairs["j"].astype(np.intp)


# ----------------------------------------------------------------------------------- loading
def _obstacle(spec: ObstacleSpec, default_margin: float, path: str) -> Obstacle:
    given = [k for k in ("rectangle", "polygon", "circle") if getattr(spec, k) is not None]
    if len(given) != 1:
        raise Invalid(path, "an obstacle needs exactly one of rectangle, polygon, circle")
    if spec.rectangle is not None:
        r = spec.rectangle
        shape: Circle | Polygon = rectangle(r.center, r.size, r.angle)
        problem = polygon_problem(shape.vertices)
        if problem:
            raise Invalid(f"{path}.rectangle.size", problem.replace("polygon", "rectangle"))
    elif spec.polygon is not None:
        problem = polygon_problem(np.array(spec.polygon.vertices))
        if problem:
            raise Invalid(f"{path}.polygon.vertices", problem)
        shape = Polygon(np.array(spec.polygon.vertices))
        v = shape.vertices
        if not (np.hypot(*(np.roll(v, -1, axis=0) - v).T) > 1e-9).all():
            raise Invalid(f"{path}.polygon.vertices", "two consecutive vertices are the same point")
    else:
        shape = Circle(spec.circle.center, spec.circle.radius)
    motion = None
    if spec.motion is not None:
        m = spec.motion
        if (m.velocity is None) == (m.waypoints is None):
            raise Invalid(f"{path}.motion", "give either velocity or waypoints (with speed)")
        motion = Motion(
            velocity=m.velocity,
            waypoints=None if m.waypoints is None else np.array(m.waypoints, dtype=float),
            speed=m.speed,
        )
    return Obstacle(shape, default_margin if spec.margin is None else spec.margin, motion)


def _dynamics(d: Mapping[str, Any], path: str) -> Dynamics:
    d = dict(d)
    model = d.pop("model", "unicycle")
    if model not in MODELS:
        raise Invalid(f"{path}.model", f"unknown model {model!r} (known: {', '.join(MODELS)})")
    return validate(MODELS[model], d, path)


def _sensors(d: Mapping[str, Mapping[str, Any] | None], path: str) -> dict:
    out = {}
    for key, spec in d.items():
        kind = RangeFinder if key.startswith("scan") else ProximitySensor if key.startswith("proximity") else None
        if kind is None:
            raise Invalid(f"{path}.{key}", "unknown sensor (names start with 'scan' or 'proximity')")
        out[key] = validate(kind, spec or {}, f"{path}.{key}")
    return out


def _resolve_barn(spec: BarnSpec, base_dir: str, path: str) -> World:
    from ..world.barn import load_barn

    p = Path(spec.file)
    if not p.is_absolute():
        p = Path(base_dir) / p
    try:
        data = load_barn(p)
    except SidestepError as e:
        raise Invalid(f"{path}.file", str(e)) from None
    if not 0 <= spec.index < len(data):
        raise Invalid(f"{path}.index", f"must lie in [0, {len(data) - 1}]")
    return data.world(spec.index)


MAX_NUMBER = 1e9
"""No number of a scenario file is larger in magnitude (seeds and controller parameters aside):
coordinates, lengths, times and speeds beyond it are typos, and their squares would overflow."""


def _check_numbers(data: Any, path: str = "", seen: set[int] | None = None) -> None:
    """Every finite number within ±MAX_NUMBER (YAML aliases are walked once)."""
    seen = set() if seen is None else seen
    if id(data) in seen:
        return
    seen.add(id(data))
    if isinstance(data, Mapping):
        for k, v in data.items():
            if k not in ("seed", "params"):
                _check_numbers(v, f"{path}.{k}" if path else str(k), seen)
    elif isinstance(data, (list, tuple)):
        for k, v in enumerate(data):
            _check_numbers(v, f"{path}[{k}]", seen)
    elif isinstance(data, (int, float)) and not isinstance(data, bool) and abs(data) > MAX_NUMBER:
        if abs(data) <= sys.float_info.max:
            raise Invalid(path, f"must lie within ±{MAX_NUMBER:g}, got {float(data):.3g}")
        if isinstance(data, int):
            raise Invalid(path, f"must lie within ±{MAX_NUMBER:g}, got an integer beyond any float")


def parse(data: Any, source: str = "<scenario>", base_dir: str = ".") -> Scenario:
    """Validate a scenario mapping; errors name ``source`` and the key path."""
    try:
        _check_numbers(data)
        spec = validate(ScenarioFile, data)
        w = spec.world
        obstacles = tuple(
            _obstacle(o, w.margin, f"world.obstacles[{i}]") for i, o in enumerate(w.obstacles)
        )
        bounds = w.bounds
        if w.barn is not None:
            bw = _resolve_barn(w.barn, base_dir, "world.barn")
            obstacles = obstacles + tuple(
                Obstacle(o.shape, w.margin) for o in bw.obstacles
            )
            bounds = bounds or bw.bounds
        world = World(obstacles, bounds)
        for i, rd in enumerate(w.random_discs):
            problem = _discs_problem(rd)
            if problem:
                raise Invalid(f"world.random_discs[{i}].{problem[0]}", problem[1])
        sim = spec.sim
        true_geom = world.geometry(0.0, inflated=False)
        agents = []
        for i, a in enumerate(spec.agents):
            p = f"agents[{i}]"
            start = np.array(a.start + ((0.0,) if len(a.start) == 2 else ()), dtype=float)
            goal = np.array(a.goal, dtype=float)
            for key, pt in (("start", start[:2]), ("goal", goal)):
                if float(clearance(pt, true_geom)[0]) < a.radius:
                    raise Invalid(f"{p}.{key}", f"{tuple(pt.tolist())} lies inside an obstacle "
                                  f"(the robot's radius {a.radius} m included)")
            dyn = _dynamics(a.dynamics, f"{p}.dynamics")
            sensors = _sensors(a.sensors, f"{p}.sensors")
            cs = a.controller or spec.controller
            where = f"{p}.controller" if a.controller else "controller"
            try:
                cls = controller_class(cs.name)
            except ParameterError as e:
                raise Invalid(f"{where}.name", str(e)) from None
            try:
                params = validate_params(cls, cs.params)
            except ParameterError as e:
                raise Invalid(f"{where}.params", str(e)) from None
            name = a.name or ("robot" if len(spec.agents) == 1 else f"robot{i}")
            agents.append(AgentSpec(name, start, goal, a.radius, a.goal_tolerance, dyn, sensors,
                                    cs.name, params, a.map))
    except Invalid as e:
        raise ScenarioError(source, e.path, e.message) from None
    return Scenario(spec.name or Path(source).stem, spec.description, source, tuple(agents), sim,
                    spec.world, base_dir, world, spec.safety)


def load(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name, or a YAML file by path."""
    s = str(name_or_path)
    builtin = _builtin_dir() / f"{s}.yaml"
    if not s.endswith((".yaml", ".yml")) and builtin.is_file():
        path = builtin
    else:
        path = Path(s)
        if path.is_dir():
            raise ScenarioError(s, "", "is a directory, not a scenario file")
        if not path.is_file():
            known = ", ".join(builtin_names())
            raise ScenarioError(s, "", f"no such scenario file or built-in scenario (built-in: {known})")
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise ScenarioError(str(path), "", f"cannot read: {e.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = "\0"
    if "\0" in text:
        raise ScenarioError(str(path), "", "not a text file (a scenario is YAML in UTF-8)")
    try:
        data = load_yaml(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else ""
        problem = getattr(e, "problem", None) or getattr(e, "reason", None) or "unreadable"
        raise ScenarioError(str(path), where, f"not valid YAML ({problem})") from None
    if data is None:
        raise ScenarioError(str(path), "", "empty file")
    if _expanded_size(data, {}) > MAX_VALUES:
        raise ScenarioError(str(path), "", f"more than {MAX_VALUES} values once its YAML aliases "
                            "are expanded, or an alias inside itself")
    return parse(data, str(path), str(path.parent))


MAX_VALUES = 1_000_000
"""The most values (keys, items and scalars) of a scenario file, its YAML aliases expanded."""


def _expanded_size(data: Any, sizes: dict[int, int]) -> int:
    """The number of values of ``data`` with every alias expanded (each shared node counted
    once per use, measured once; a node that holds itself counts as too many)."""
    if id(data) not in sizes:
        sizes[id(data)] = MAX_VALUES + 1  # until measured: a cycle back to it is endless
        items = list(data.keys()) + list(data.values()) if isinstance(data, Mapping) else \
            data if isinstance(data, list) else ()
        sizes[id(data)] = 1 + sum(_expanded_size(v, sizes) for v in items)
    return sizes[id(data)]


def _builtin_dir() -> Path:
    return Path(str(resources.files(__name__)))


def builtin_names() -> list[str]:
    return sorted(p.stem for p in _builtin_dir().glob("*.yaml"))


def builtin() -> dict[str, str]:
    """Name → one-line description of every built-in scenario."""
    out = {}
    for n in builtin_names():
        data = load_yaml((_builtin_dir() / f"{n}.yaml").read_text(encoding="utf-8"))
        out[n] = str(data.get("description", "")).strip()
    return out


__all__ = ["Scenario", "AgentSpec", "load", "parse", "builtin", "builtin_names"]
