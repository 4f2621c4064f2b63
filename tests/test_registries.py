"""The extension points besides controllers: sensors, dynamics models, obstacle motions and bench
suites. Every registered entry passes its registry's contract, and a user's class, written to a
module of its own, is named ``package.module:Class`` from a scenario file and the command line."""

from __future__ import annotations

import gc
import importlib
import json
import sys
import textwrap
import types
from pathlib import Path

import numpy as np
import pytest
import yaml

from sidestep.bench import SUITES, Settings, plan
from sidestep.bench.execute import execute, world_of
from sidestep.bench.suites import robots
from sidestep.cli import main
from sidestep.core.errors import ParameterError, ScenarioError
from sidestep.robot.dynamics import DYNAMICS, MODELS
from sidestep.scenarios import load, parse
from sidestep.sensors import SENSORS, SensorModel
from sidestep.world.geometry import Circle, Geometry, rectangle, wrap_angle
from sidestep.world.obstacles import MOTIONS, Obstacle, World

STATUSES = {"reached", "collided", "stuck", "timeout", "unreachable"}


# ------------------------------------------------------------------------------- contracts
def _reachable(root: object, limit: int = 20000) -> list[object]:
    """The objects reachable from ``root`` through containers, arrays and instances (not
    through classes, modules or functions, which reach everything)."""
    skip = (type, types.ModuleType, types.FunctionType, types.BuiltinFunctionType, types.MethodType)
    seen, out, todo = set(), [], [root]
    while todo and len(out) < limit:
        o = todo.pop()
        if id(o) in seen or isinstance(o, skip):
            continue
        seen.add(id(o))
        out.append(o)
        todo.extend(gc.get_referents(o))
        if isinstance(o, np.ndarray) and o.base is not None:
            todo.append(o.base)
    return out


def _refers_to(root: object, *targets: object) -> bool:
    arrays = [t for t in targets if isinstance(t, np.ndarray)]
    for o in _reachable(root):
        if any(o is t for t in targets):
            return True
        if isinstance(o, np.ndarray) and any(np.shares_memory(o, a) for a in arrays):
            return True
    return False


def check_sensor(sensor: SensorModel) -> None:
    """A sensor's contract: a reading of its declared class and shapes, finite where it saw
    something, the same from the same seed, blind to its own agent's disc, and holding no
    reference to the robot's pose or the world (nor the sensor to them)."""
    world = World(
        (
            Obstacle(Circle((1.0, 0.0), 0.3), 0.05),
            Obstacle(rectangle((-0.5, 1.2), (1.0, 0.4)), 0.05),
            Obstacle(Circle((0.0, -1.0), 0.2), 0.0),
        )
    )
    pose = np.array([0.1, 0.05, 0.4])
    reading = sensor.measure(world, pose, 0.0, np.random.default_rng(3), -1)
    assert isinstance(reading, type(sensor).reading), type(reading)
    shapes = sensor.shape()
    assert shapes, "a sensor declares the arrays of its reading"
    for field, shape in shapes.items():
        arr = np.asarray(getattr(reading, field))
        assert arr.ndim == len(shape), (field, arr.shape, shape)
        assert all(d is None or d == n for d, n in zip(shape, arr.shape)), (field, arr.shape, shape)
        if arr.dtype.kind == "f":
            assert np.isfinite(arr).all(), field
    again = sensor.measure(world, pose.copy(), 0.0, np.random.default_rng(3), -1)
    for field in shapes:
        np.testing.assert_array_equal(getattr(again, field), getattr(reading, field))
    # its own disc, agent 0 at the pose, is not seen
    geom = Geometry.concat(
        [world.geometry(0.0), Geometry.discs(pose[None, :2], np.array([0.2]), np.array([0]))]
    )
    own = sensor.measure(geom, pose, 0.0, np.random.default_rng(3), 0)
    for field in shapes:
        np.testing.assert_array_equal(getattr(own, field), getattr(reading, field))
    assert not _refers_to(reading, pose, world, sensor), "a reading refers back to the robot"
    assert not _refers_to(sensor, pose, world, reading), "the sensor keeps a reference"


@pytest.mark.parametrize("name", SENSORS.names())
def test_every_sensor_passes_the_sensor_contract(name: str) -> None:
    check_sensor(SENSORS.get(name)())


def check_dynamics(model: object) -> None:
    """A dynamics model's contract: a zero input stays put, ``clip`` keeps within the bounds,
    ``deriv`` is ``step``'s rate for a small dt, both broadcast over robots, and (v, ω) goes
    there and back."""
    cls = type(model)
    rng = np.random.default_rng(0)
    n_u = cls.n_u
    lo, hi = np.asarray(model.u_low, dtype=float), np.asarray(model.u_high, dtype=float)
    assert lo.shape == hi.shape == (n_u,) and (lo <= hi).all()
    x0 = np.array([0.3, -0.2, 0.7])
    np.testing.assert_allclose(model.step(x0, np.zeros(n_u), 0.1), x0, atol=1e-12)
    span = np.maximum(np.abs(lo), np.abs(hi))
    for _ in range(50):
        u = rng.uniform(-10 * span, 10 * span)
        c = np.asarray(model.clip(u))
        assert c.shape == (n_u,) and (c >= lo - 1e-12).all() and (c <= hi + 1e-12).all(), (u, c)
        np.testing.assert_allclose(model.clip(c), c, atol=1e-12)
    xs = np.column_stack([rng.uniform(-3, 3, (20, 2)), rng.uniform(-np.pi, np.pi, 20)])
    us = np.array([model.clip(rng.uniform(lo, hi)) for _ in range(20)])
    h = 1e-6
    for x, u in zip(xs, us):
        d = np.asarray(model.deriv(x, u))
        x1 = np.asarray(model.step(x, u, h))
        assert d.shape == x1.shape == (3,) and np.isfinite(x1).all()
        assert -np.pi < x1[2] <= np.pi
        fd = np.array([*(x1[:2] - x[:2]) / h, wrap_angle(x1[2] - x[2]) / h])
        k = 2 if cls.heading_from_motion else 3
        np.testing.assert_allclose(fd[:k], d[:k], atol=1e-4 * (1 + np.abs(d[:k]).max()))
    np.testing.assert_allclose(
        model.step(xs, us, 0.3),
        np.array([model.step(x, u, 0.3) for x, u in zip(xs, us)]),
        atol=1e-12,
    )
    np.testing.assert_allclose(
        model.deriv(xs, us), np.array([model.deriv(x, u) for x, u in zip(xs, us)]), atol=1e-12
    )
    v = 0.5 * float(model.max_speed)
    u = np.asarray(model.from_unicycle(x0, v, 0.0))
    np.testing.assert_allclose(model.clip(u), u, atol=1e-12)
    np.testing.assert_allclose(model.to_unicycle(x0, u), (v, 0.0), atol=1e-9)


@pytest.mark.parametrize("name", DYNAMICS.names())
def test_every_dynamics_model_passes_the_dynamics_contract(name: str) -> None:
    assert MODELS is DYNAMICS and name in MODELS
    check_dynamics(DYNAMICS.get(name)())


def check_motion(motion: object) -> None:
    """A motion's contract: no displacement at t = 0, finite and continuous, never faster than
    its ``speed``, the same after a ``period`` when it loops, ``velocity · t`` when constant."""
    ts = np.linspace(0.0, 30.0, 3001)
    off = np.array([motion.offset(float(t)) for t in ts])
    assert off.shape == (len(ts), 2) and np.isfinite(off).all()
    np.testing.assert_allclose(off[0], 0.0, atol=1e-12)
    speed = float(motion.speed)
    assert np.isfinite(speed) and speed >= 0
    step = np.hypot(*np.diff(off, axis=0).T)
    assert (step <= speed * np.diff(ts) * (1 + 1e-9) + 1e-12).all(), step.max()
    period = motion.period
    if period is not None:
        assert period > 0
        back = np.array([motion.offset(float(t) + period) for t in ts[::50]])
        np.testing.assert_allclose(back, off[::50], atol=1e-9)
    if motion.velocity is not None:
        np.testing.assert_allclose(off, np.outer(ts, motion.velocity), atol=1e-9)
    # an obstacle that moves so is a world's moving obstacle
    w = World((Obstacle(Circle((0.0, 0.0), 0.2), 0.0, motion),))
    assert len(w.moving) == 1 and w.geometry(ts[-1]).circles[0, :2] == pytest.approx(off[-1])


@pytest.mark.parametrize("name", MOTIONS.names())
def test_every_motion_passes_the_motion_contract(name: str) -> None:
    check_motion(MOTIONS.get(name).example())


def check_suite(name: str, controller: str = "goal") -> list[dict]:
    """A suite's contract: it plans tasks for every controller, and its first task runs to an
    outcome (no error) with one record per robot, in a world the figures can draw."""
    p = plan([name], [controller], Settings(sim={"t_max": 2.0}), seeds=1)
    assert p.tasks and all(t.suite == name and t.controller == controller for t in p.tasks)
    assert len({t.id for t in p.tasks}) == len(p.tasks)
    task = p.tasks[0]
    records = execute(task)
    assert [r["status"] for r in records if r["status"] not in STATUSES] == [], records
    assert len(records) == robots(task) and all(r["suite"] == name for r in records)
    assert isinstance(world_of(task), World)
    return records


@pytest.mark.parametrize("name", SUITES.names())
def test_every_suite_passes_the_suite_contract(name: str) -> None:
    records = check_suite(name)
    if SUITES.get(name).scored:
        assert all(isinstance(r["score_k2"], float) for r in records)


# --------------------------------------------------------------------------- user classes
@pytest.fixture
def user_package(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Write ``mypkg`` (sensors, robots, motion, suites, ctl) to tmp_path, on sys.path."""

    def write(files: dict[str, str]) -> Path:
        pkg = tmp_path / "mypkg"
        pkg.mkdir(exist_ok=True)
        (pkg / "__init__.py").write_text("", encoding="utf-8")
        for mod, text in files.items():
            (pkg / f"{mod}.py").write_text(textwrap.dedent(text), encoding="utf-8")
        monkeypatch.syspath_prepend(str(tmp_path))
        importlib.invalidate_caches()
        return tmp_path

    yield write
    for m in [m for m in sys.modules if m == "mypkg" or m.startswith("mypkg.")]:
        del sys.modules[m]


SONAR = """
    from typing import ClassVar

    from sidestep.core.params import param, params_model
    from sidestep.sensors import RangeFinder


    @params_model
    class Sonar(RangeFinder):
        '''A ring of 12 sonars of 2 m.'''

        n_beams: int = param(12, "sonars", ge=1)
        max_range: float = param(2.0, "range (m)", gt=0)
        name: ClassVar[str] = "sonar"
"""

TANK = """
    from typing import ClassVar

    import numpy as np

    from sidestep.controllers import Controller
    from sidestep.core.params import param, params_model
    from sidestep.robot.dynamics import DynamicsModel, unicycle_step


    @params_model
    class Tank(DynamicsModel):
        '''Two tracks ``gauge`` m apart; u = their speeds [left, right] (m/s).'''

        gauge: float = param(0.4, "distance between the tracks (m)", gt=0)
        max_track_speed: float = param(0.6, "top track speed (m/s)", gt=0)
        name: ClassVar[str] = "tank"

        @property
        def u_low(self):
            return np.full(2, -self.max_track_speed)

        @property
        def u_high(self):
            return np.full(2, self.max_track_speed)

        @property
        def max_speed(self):
            return self.max_track_speed

        def _vw(self, u):
            u = np.asarray(u, dtype=float)
            return (u[..., 0] + u[..., 1]) / 2, (u[..., 1] - u[..., 0]) / self.gauge

        def deriv(self, x, u):
            v, w = self._vw(u)
            th = np.asarray(x, dtype=float)[..., 2]
            return np.stack([v * np.cos(th), v * np.sin(th), w], axis=-1)

        def step(self, x, u, dt):
            v, w = self._vw(u)
            return unicycle_step(x, v, w, dt)

        def to_unicycle(self, x, u):
            v, w = self._vw(u)
            return float(v), float(w)

        def from_unicycle(self, x, v, w):
            u = np.array([v - w * self.gauge / 2, v + w * self.gauge / 2])
            peak = np.abs(u).max()
            return u * min(1.0, self.max_track_speed / peak) if peak > 0 else u


    class TankDriver(Controller):
        '''Turn toward the goal and drive.'''

        name = "tank_driver"
        supports = frozenset({"tank"})

        def compute(self, obs):
            d = obs.goal - obs.pose[:2]
            err = np.arctan2(d[1], d[0]) - obs.pose[2]
            err = (err + np.pi) % (2 * np.pi) - np.pi
            v = self.robot.dynamics.max_speed * max(0.0, np.cos(err))
            return self.robot.dynamics.from_unicycle(obs.pose, v, 2.0 * err)
"""

ORBIT = """
    from typing import ClassVar

    import numpy as np

    from sidestep.core.params import Spec, param, params_model
    from sidestep.world.obstacles import MotionModel


    @params_model
    class Orbit(Spec, MotionModel):
        '''Round a circle of ``radius`` m through the start at ``omega`` rad/s.'''

        radius: float = param(0.5, "radius (m)", gt=0)
        omega: float = param(0.5, "angular speed (rad/s)", gt=0)
        name: ClassVar[str] = "orbit"

        @property
        def speed(self):
            return self.radius * self.omega

        @property
        def period(self):
            return 2 * np.pi / self.omega

        def offset(self, t):
            a = self.omega * t
            return self.radius * np.array([np.cos(a) - 1.0, np.sin(a)])
"""

SUITE = """
    from sidestep.bench.registry import Suite, digest
    from sidestep.scenarios import load


    class Pair(Suite):
        '''Two built-in scenarios, two seeds each.'''

        name = "pair"
        default_seeds = 2

        def plan(self, planner, suite):
            for name in ("mitjans_bug", "corridor"):
                planner.add(suite, name, name, digest(load(name).source),
                            planner.seeds or self.default_seeds)
"""

CTL = """
    import numpy as np

    from sidestep.controllers import Controller


    class Straight(Controller):
        '''Full speed at the goal, whatever is in the way.'''

        name = "straight"

        def compute(self, obs):
            d = obs.goal - obs.pose[:2]
            return self.robot.dynamics.from_unicycle(
                obs.pose, 1.0, 3.0 * float(np.arctan2(np.sin(np.arctan2(d[1], d[0]) - obs.pose[2]),
                                                      np.cos(np.arctan2(d[1], d[0]) - obs.pose[2]))))
"""


def _scenario(tmp_path: Path, agent: dict, world: dict | None = None, name: str = "mine") -> Path:
    doc = {
        "name": name,
        "world": world or {},
        "sim": {"dt": 0.1, "t_max": 20.0},
        "agents": [{"start": [0.0, 0.0, 0.0], "goal": [2.0, 0.0], **agent}],
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


def test_a_users_sensor_loads_by_its_path_and_is_what_the_controller_reads(tmp_path, user_package):
    user_package({"sensors": SONAR})
    path = _scenario(
        tmp_path,
        {
            "sensors": {"ring": {"type": "mypkg.sensors:Sonar", "max_range": 1.5}},
            "controller": {"name": "bug2"},
        },
    )
    sc = load(path)
    ring = sc.agents[0].sensors["ring"]
    assert type(ring).__module__ == "mypkg.sensors" and (ring.n_beams, ring.max_range) == (12, 1.5)
    check_sensor(ring)
    (ep,) = sc.run()
    assert ep.status == "reached" and len(ep.scans[0].ranges) == 12


def test_a_users_dynamics_model_and_controller_load_by_their_paths_and_drive(
    tmp_path, user_package
):
    user_package({"robots": TANK})
    path = _scenario(
        tmp_path,
        {
            "dynamics": {"model": "mypkg.robots:Tank", "gauge": 0.5},
            "controller": {"name": "mypkg.robots:TankDriver"},
        },
    )
    sc = load(path)
    tank = sc.agents[0].dynamics
    assert type(tank).__name__ == "Tank" and tank.gauge == 0.5
    check_dynamics(tank)
    (ep,) = sc.run()
    assert ep.status == "reached"
    # a built-in controller that does not drive it says so
    with pytest.raises(ParameterError, match="cannot drive a tank robot"):
        sc.run("goal")


def test_a_users_motion_loads_by_its_path_and_moves_the_obstacle(tmp_path, user_package):
    user_package({"motion": ORBIT})
    world = {
        "obstacles": [
            {
                "circle": {"center": [1.0, 1.5], "radius": 0.2},
                "motion": {"type": "mypkg.motion:Orbit", "radius": 0.4},
            }
        ]
    }
    sc = load(_scenario(tmp_path, {"sensors": {"scan": {}}, "controller": {"name": "bug2"}}, world))
    orbit = sc.world().obstacles[0].motion
    assert type(orbit).__name__ == "Orbit" and orbit.radius == 0.4
    check_motion(orbit)
    assert sc.world().geometry(orbit.period / 2).circles[0, :2] == pytest.approx([0.2, 1.5])
    (ep,) = sc.run()
    assert ep.status in STATUSES


def test_a_users_suite_and_controller_run_from_the_command_line(tmp_path, user_package, capsys):
    user_package({"suites": SUITE, "ctl": CTL})
    out = tmp_path / "out"
    assert (
        main(
            [
                "bench",
                "mypkg.suites:Pair",
                "-c",
                "goal,mypkg.ctl:Straight",
                "--out",
                str(out),
                "-j",
                "1",
                "--no-plots",
                "-q",
            ]
        )
        == 0
    )
    records = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert len(records) == 2 * 2 * 2
    assert {r["suite"] for r in records} == {"mypkg.suites:Pair"}
    assert {r["controller"] for r in records} == {"goal", "mypkg.ctl:Straight"}
    assert {r["scenario"] for r in records} == {"mitjans_bug", "corridor"}
    assert all(r["status"] in STATUSES for r in records)
    capsys.readouterr()
    assert main(["run", "mitjans_bug", "--controller", "mypkg.ctl:Straight"]) == 0
    assert "mitjans_bug" in capsys.readouterr().out


# ---------------------------------------------------------------------------------- errors
def _refusal(capsys, *argv: str) -> str:
    capsys.readouterr()
    rc = main(list(argv))
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err, (rc, err)
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("sidestep: error: "), err
    return lines[0]


@pytest.mark.parametrize(
    "agent, key, says",
    [
        (
            {"sensors": {"ring": {"type": "sonr"}}},
            "agents[0].sensors.ring.type",
            "unknown sensor 'sonr' (known: proximity, scan",
        ),
        (
            {"sensors": {"ring": {}}},
            "agents[0].sensors.ring",
            "names start with 'proximity', 'scan'",
        ),
        (
            {"sensors": {"ring": {"type": "nopkg.sensors:Sonar"}}},
            "agents[0].sensors.ring.type",
            "cannot import 'nopkg.sensors'",
        ),
        (
            {"dynamics": {"model": "tank"}},
            "agents[0].dynamics.model",
            "unknown model 'tank' (known: bicycle, differential_drive, single_integrator, unicycle",
        ),
        (
            {"dynamics": {"model": "sidestep.robot.dynamics:Tank"}},
            "agents[0].dynamics.model",
            "has no 'Tank'",
        ),
        (
            {"dynamics": {"model": "sidestep.sensors:RangeFinder"}},
            "agents[0].dynamics.model",
            "not a DynamicsModel class",
        ),
        ({"controller": {"name": "nopkg.ctl:X"}}, "agents[0].controller.name", "cannot import"),
    ],
)
def test_a_bad_entry_name_is_one_line_naming_the_file_and_key(tmp_path, capsys, agent, key, says):
    path = _scenario(tmp_path, agent)
    line = _refusal(capsys, "run", str(path))
    assert f"{path}: {key}: " in line and says in line, line


def test_a_bad_motion_type_names_the_key_and_the_known_motions(tmp_path, capsys):
    world = {
        "obstacles": [
            {"circle": {"center": [1.0, 1.5], "radius": 0.2}, "motion": {"type": "spiral"}}
        ]
    }
    path = _scenario(tmp_path, {}, world)
    line = _refusal(capsys, "run", str(path))
    assert (
        f"{path}: world.obstacles[0].motion.type: unknown motion 'spiral' (known: keyframes, linear, loop"
        in line
    ), line
    world["obstacles"][0]["motion"] = {"type": "loop", "velocity": [1, 0]}
    path = _scenario(tmp_path, {}, world)
    assert f"{path}: world.obstacles[0].motion" in _refusal(capsys, "run", str(path))


def test_a_bad_suite_or_controller_path_is_one_line(tmp_path, capsys):
    out = str(tmp_path / "out")
    line = _refusal(capsys, "bench", "nopkg.suites:Pair", "-c", "goal", "--out", out)
    assert "suite 'nopkg.suites:Pair': cannot import 'nopkg.suites'" in line, line
    line = _refusal(capsys, "bench", "builtin", "-c", "sidestep.sensors:RangeFinder", "--out", out)
    assert "not a Controller class" in line, line
    line = _refusal(capsys, "run", "mitjans_bug", "--controller", "nopkg:X")
    assert "controller 'nopkg:X': cannot import" in line, line


def test_without_a_type_a_sensor_key_or_motion_keys_choose_the_built_in():
    sc = parse(
        {
            "world": {
                "obstacles": [
                    {
                        "circle": {"center": [1, 1.5], "radius": 0.2},
                        "motion": {"velocity": [0, 0.1], "speed": 3},
                    },
                    {
                        "circle": {"center": [-1, 1.5], "radius": 0.2},
                        "motion": {"waypoints": [[0, 1]], "speed": 0.2},
                    },
                    {"circle": {"center": [1, -1.5], "radius": 0.2}, "motion": {"type": "linear"}},
                ]
            },
            "agents": [
                {
                    "start": [0, 0],
                    "goal": [2, 0],
                    "sensors": {
                        "scan_front": {"fov": 1.0},
                        "proximity": None,
                        "far": {"type": "proximity", "max_range": 9},
                    },
                }
            ],
        }
    )
    kinds = [type(o.motion).__name__ for o in sc.world().obstacles]
    assert kinds == ["Linear", "Loop", "Linear"]
    assert {k: type(s).__name__ for k, s in sc.agents[0].sensors.items()} == {
        "scan_front": "RangeFinder",
        "proximity": "ProximitySensor",
        "far": "ProximitySensor",
    }
    with pytest.raises(ScenarioError, match=r"world.obstacles\[0\].motion: give either velocity"):
        parse(
            {
                "world": {"obstacles": [{"circle": {"center": [1, 1]}, "motion": {}}]},
                "agents": [{"start": [0, 0], "goal": [2, 0]}],
            }
        )


def test_the_scenario_schema_describes_the_built_ins_and_accepts_a_users_class(capsys):
    import jsonschema

    assert main(["schema", "scenario"]) == 0
    schema = json.loads(capsys.readouterr().out)
    agent = {"start": [0, 0], "goal": [1, 0]}

    def ok(**kw: object) -> bool:
        try:
            jsonschema.validate({"agents": [{**agent, **kw}]}, schema)
        except jsonschema.ValidationError:
            return False
        return True

    assert ok(dynamics={"model": "bicycle", "wheelbase": 0.4})
    assert ok(dynamics={"max_speed": 0.5})  # a unicycle
    assert not ok(dynamics={"model": "bicycle", "max_omega": 1.0})  # a unicycle's key
    assert not ok(dynamics={"model": "tank"})
    assert ok(dynamics={"model": "mypkg.robots:Tank", "gauge": 0.4})
    assert ok(sensors={"scan_rear": {"n_beams": 8}, "proximity": None})
    assert not ok(sensors={"scan": {"n_beam": 8}})
    assert not ok(sensors={"ring": {"n_beams": 8}})
    assert ok(sensors={"ring": {"type": "mypkg.sensors:Sonar", "cones": 8}})
    assert ok(sensors={"ring": {"type": "scan", "n_beams": 8}})

    def world_ok(motion: dict) -> bool:
        doc = {
            "agents": [agent],
            "world": {"obstacles": [{"circle": {"center": [1, 1]}, "motion": motion}]},
        }
        try:
            jsonschema.validate(doc, schema)
        except jsonschema.ValidationError:
            return False
        return True

    assert world_ok({"velocity": [0, 1]}) and world_ok({"waypoints": [[0, 1]], "speed": 0.2})
    assert world_ok({"type": "mypkg.motion:Orbit", "radius": 1}) and not world_ok({"type": "orbit"})
    assert not world_ok({"velocity": [0, 1], "speeed": 1})
