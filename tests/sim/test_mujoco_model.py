"""The MJCF model of the MuJoCo plant (sidestep.sim.mujoco_model): the world's shapes as few
geoms, the margins as ray-only envelopes, moving obstacles as mocap bodies, each robot a
differential drive; and the mujoco module imported only by a run that asks for it."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from sidestep.core.errors import ParameterError
from sidestep.sim.mujoco_model import RobotBody, mjcf
from sidestep.sim.mujoco_plant import require_mujoco
from sidestep.sim.plant import make_plant
from sidestep.world.obstacles import Linear, Obstacle, World
from sidestep.world.shapes import Circle, Polygon

MUJOCO = make_plant("mujoco")


def geoms(xml: str, where: str = "worldbody") -> list[ET.Element]:
    root = ET.fromstring(xml)
    body = root.find(where)
    assert body is not None
    return [g for g in body if g.tag == "geom"]


def test_a_grid_world_is_one_box_per_merged_block_of_cells():
    grid = np.zeros((20, 30), dtype=bool)
    grid[2:6, 3:13] = True  # one block of 40 cells
    grid[10, :] = True  # one row of 30
    grid[14:18, 20] = True  # one column of 4
    world = World.from_occupancy(grid, 0.15)
    boxes = [g for g in geoms(mjcf(world, [], MUJOCO)) if g.get("type") == "box"]
    assert len(boxes) == 3
    sizes = sorted(tuple(round(float(v), 6) for v in g.get("size", "").split()[:2]) for g in boxes)
    assert sizes == [(0.075, 0.3), (0.75, 0.3), (2.25, 0.075)]  # half sizes of 10×4, 30×1, 1×4


def test_circles_are_cylinders_and_a_concave_polygon_its_convex_pieces():
    concave = Polygon(np.array([[0, 0], [2, 0], [2, 2], [1, 0.5], [0, 2]]))
    world = World((Obstacle(Circle((1.0, 1.0), 0.3)), Obstacle(concave)))
    xml = mjcf(world, [], MUJOCO)
    kinds = [g.get("type") for g in geoms(xml)]
    assert kinds.count("cylinder") == 1
    assert kinds.count("mesh") == 3  # the constrained Delaunay triangles of 5 vertices
    meshes = ET.fromstring(xml).findall("asset/mesh")
    assert all(len(m.get("vertex", "").split()) == 18 for m in meshes)  # 3 vertices × 2 heights


def test_a_margin_is_an_envelope_the_rays_hit_and_the_robot_passes_through():
    world = World((Obstacle(Circle((1.0, 1.0), 0.3), 0.1),))
    true, env = geoms(mjcf(world, [], MUJOCO))[1:]  # after the floor
    assert float(true.get("size", "").split()[0]) == 0.3
    assert float(env.get("size", "").split()[0]) == pytest.approx(0.4)
    assert (env.get("contype"), env.get("conaffinity"), env.get("group")) == ("0", "0", "1")


def test_each_moving_obstacle_is_a_mocap_body_and_each_robot_drives_two_wheels():
    mover = Obstacle(Circle((0.0, 3.0), 0.2), motion=Linear(velocity=(1.0, 0.0)))
    xml = mjcf(World((mover,)), [RobotBody(0.27, (0.0, 0.0, 0.0))] * 2, MUJOCO)
    root = ET.fromstring(xml)
    bodies = {b.get("name"): b for b in root.iter("body")}
    assert bodies["mover0"].get("mocap") == "true"
    motors = root.findall("actuator/velocity")
    assert [m.get("joint") for m in motors] == ["r0_left", "r0_right", "r1_left", "r1_right"]
    assert {m.get("kv") for m in motors} == {"5"}
    wheel = bodies["r0_left"].find("geom")
    assert wheel is not None and float(wheel.get("size", "")) == MUJOCO.wheel_radius
    assert float(bodies["r0_left"].get("pos", "").split()[1]) == pytest.approx(MUJOCO.track / 2)


def test_the_model_compiles_in_mujoco():
    mujoco = pytest.importorskip("mujoco")
    concave = Polygon(np.array([[0, 0], [2, 0], [2, 2], [1, 0.5], [0, 2]]))
    world = World((Obstacle(concave, 0.05), Obstacle(Circle((4.0, 0.0), 0.3))))
    m = mujoco.MjModel.from_xml_string(mjcf(world, [RobotBody(0.2, (5.0, 5.0, 0.0))], MUJOCO))
    assert m.nu == 2 and m.opt.timestep == MUJOCO.timestep
    total = sum(m.body_mass[m.body(n).id] for n in ("r0", "r0_left", "r0_right"))
    assert total == pytest.approx(MUJOCO.mass)


def test_only_a_run_on_the_mujoco_engine_imports_mujoco():
    code = (
        "import sys, sidestep; sidestep.load('corridor').run(controller='dwa', "
        "sim={'t_max': 0.5, 'plant': sidestep.sim.plant.make_plant('jackal')}); "
        "print('mujoco' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_a_missing_mujoco_is_a_one_line_error_naming_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # what an install without it imports
    with pytest.raises(ParameterError, match=r"pip install 'sidestep\[mujoco\]'"):
        require_mujoco()
