"""The MuJoCo plant (sidestep.sim.mujoco_plant): the differential drive on MuJoCo's physics
drives the distance and the arcs its commands ask for, its lidar reads what the 2D ray caster
reads, a wall stops it, and a controller reaches its goal on it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from _controllers import Constant

import sidestep
from sidestep.bench import read_records
from sidestep.bench.suites import parse_settings
from sidestep.cli.app import main
from sidestep.core.errors import ParameterError
from sidestep.robot.dynamics import Bicycle
from sidestep.sensors.range import RangeFinder
from sidestep.sensors.sweep import beam_times, cast_sweep, poses_at
from sidestep.sim.loop import Agent, SimConfig, Simulator
from sidestep.sim.mujoco_model import RobotBody
from sidestep.sim.mujoco_plant import MujocoPlant
from sidestep.sim.plant import make_plant
from sidestep.world.geometry import Geometry
from sidestep.world.obstacles import Linear, Obstacle, World
from sidestep.world.shapes import Circle, Polygon, rectangle

MUJOCO = make_plant("mujoco")


def drive(u, t_max, world=None, sensors=None, plant=MUJOCO, dt=0.1, start=(0.0, 0.0, 0.0)):
    a = Agent(Constant(u), start=list(start), goal=[50.0, 50.0], sensors=sensors or {})
    sim = Simulator(world or World(), [a], SimConfig(dt=dt, t_max=t_max, plant=plant), seed=1)
    (ep,) = sim.run()
    return ep


def test_the_mujoco_preset_is_the_jackal_on_the_physics_engine():
    assert MUJOCO.engine == "mujoco" and not MUJOCO.ideal
    assert (MUJOCO.mass, MUJOCO.wheel_radius, MUJOCO.track) == (17.0, 0.098, 0.37559)
    assert make_plant("ideal", {"mass": 20.0}).ideal  # a physics key alone keeps the ideal loop
    s = parse_settings(["plant.mass=20"], ["dwa"], plant="mujoco")
    assert s.sim["plant"]["engine"] == "mujoco" and s.sim["plant"]["mass"] == 20.0


def test_a_straight_command_drives_v_times_t():
    v, t = 1.0, 3.0
    ep = drive([v, 0.0], t)
    assert ep.status == "timeout"
    # the robot spins up within its tyres' grip (about 0.1 s), then runs at v: x = v t − lag
    lag = v * t - ep.x[-1, 0]
    assert 0.0 < lag < 0.1
    speed = np.diff(ep.x[10:, 0]) / 0.1
    np.testing.assert_allclose(speed, v, rtol=2e-3)
    assert np.abs(ep.x[:, 1]).max() < 1e-6 and np.abs(ep.x[:, 2]).max() < 1e-6
    np.testing.assert_allclose(ep.vw[10:, 0], v, rtol=2e-3)  # the encoders' velocity


@pytest.mark.parametrize(("v", "w"), [(0.5, 1.0), (1.0, -0.5)])
def test_an_arcs_radius_is_v_over_omega(v, w):
    ep = drive([v, w], 8.0)
    xy = ep.x[10:, :2]  # after the spin-up: a circle x² + y² = 2ax + 2by + c
    a, b, c = np.linalg.lstsq(np.column_stack([2 * xy, np.ones(len(xy))]), (xy**2).sum(1))[0]
    radius = np.sqrt(c + a**2 + b**2)
    assert radius == pytest.approx(v / abs(w), rel=5e-3)
    assert np.sign(b) == np.sign(w)  # turning left (ω > 0): the centre is on the left


def test_the_lidar_reads_what_the_2d_ray_caster_reads():
    walls = (
        Obstacle(Circle((2.0, 0.5), 0.3)),
        Obstacle(rectangle((-1.5, 0.0), (0.4, 2.0), 0.3)),
        Obstacle(Polygon(np.array([[0, 2], [1, 2.2], [1.5, 3], [0.5, 2.5], [-0.5, 3.0]]))),
        Obstacle(Polygon(np.array([[0.5, -2], [1.5, -1.5], [0.8, -1.0]]))),
    )
    poses = np.array([[0.1, 0.2, 0.4], [-0.3, -1.25, 0.05]])  # no beam through a vertex
    radii = np.array([0.2, 0.25])
    s = RangeFinder(n_beams=720, max_range=4.0)
    for margin in (0.0, 0.1):  # the sensors see the margins: the rays hit their envelopes
        world = World(tuple(Obstacle(o.shape, margin) for o in walls))
        m = MujocoPlant(world, [RobotBody(r, tuple(p)) for r, p in zip(radii, poses)], MUJOCO)
        sensed = Geometry.concat([world.geometry(0.0), Geometry.discs(poses[:, :2], radii, [0, 1])])
        for i in (0, 1):
            got = m.scan(i, s, m.pose(i), None)
            want = s.measure(sensed, poses[i], 0.0, None, i)
            assert got.hit.sum() > 100
            np.testing.assert_array_equal(got.hit, want.hit)
            np.testing.assert_allclose(got.ranges, want.ranges, atol=1e-3)


def test_a_moving_obstacle_is_where_its_motion_puts_it():
    disc = Obstacle(Circle((3.0, -1.0), 0.3), motion=Linear(velocity=(0.0, 1.0)))
    s = RangeFinder(n_beams=360, max_range=5.0)
    ep = drive([0.0, 0.0], 2.0, World((disc,)), {"scan": s})
    for k in (0, 10, 19):  # the scan of step k: the disc at t = k dt
        want = s.measure(World((disc,)).geometry(0.1 * k), ep.x[k])
        np.testing.assert_allclose(ep.scans[k].ranges, want.ranges, atol=1e-3)
    bearing = [s.angles[np.argmin(ep.scans[k].ranges)] for k in (0, 19)]
    assert bearing[0] < -0.2 and bearing[1] > 0.2  # it passed from the right to the left


def test_a_robot_driven_into_a_wall_is_stopped_by_it():
    wall = World.from_shapes([rectangle((2.0, 0.0), (0.2, 4.0))])
    m = MujocoPlant(wall, [RobotBody(0.2, (0.0, 0.0, 0.0))], MUJOCO)
    m.drive(0, 1.0, 0.0)
    for _ in range(6):
        m.step(500)  # 1 s
    front = 2.0 - 0.1 - 0.2  # where the chassis touches the wall
    x = m.pose(0)[0]
    assert front - 0.01 < x < front + 0.01  # pushed against it, not through it
    assert m.data.ncon > 3  # the wheels, the caster and the chassis on the wall
    assert abs(m.velocity(0)[0]) > 0.5  # the wheels still spin: they slip on the floor
    ep = drive([1.0, 0.0], 5.0, wall)  # the 2D check on the true pose judges it
    assert ep.status == "collided" and ep.x[-1, 0] < front + 0.01


def test_dwa_reaches_the_goal_of_a_scenario_on_the_mujoco_plant():
    (ep,) = sidestep.load("corridor").run(controller="dwa", sim={"plant": MUJOCO})
    assert ep.status == "reached" and ep.extra["plant"] == "mujoco"
    assert ep.metrics()["min_clearance"] > 0


def test_the_bench_and_a_scenario_file_name_the_mujoco_plant(tmp_path):
    out = tmp_path / "b"
    args = ["bench", "barn", "-c", "dwa", "--plant", "mujoco", "--set", "plant.mass=20"]
    main([*args, "--worlds", "2", "--out", str(out), "-j", "1", "--no-plots", "-q"])
    (rec,) = read_records(out)
    assert rec["status"] == "reached" and rec["plant"] == "mujoco"
    src = Path(sidestep.load("corridor").source).read_text(encoding="utf-8")
    f = tmp_path / "corridor_mujoco.yaml"
    f.write_text(src + "\nplant: {preset: mujoco, friction: 0.8}\n", encoding="utf-8")
    sc = sidestep.load(str(f))
    assert (sc.sim.plant.engine, sc.sim.plant.friction) == ("mujoco", 0.8)
    (ep,) = sc.run(controller="dwa")
    assert ep.status == "reached" and ep.extra["plant"] == "mujoco"


def test_what_the_mujoco_engine_cannot_run_is_named():
    a = Agent(Constant([1.0, 0.0]), start=[0.0, 0.0, 0.0], goal=[5.0, 0.0])
    odd = SimConfig(dt=0.1, plant=make_plant("mujoco", {"timestep": 0.003}))
    with pytest.raises(ParameterError, match="timestep.*must divide dt"):
        Simulator(World(), [a], odd)
    car = Agent(Constant([1.0, 0.0]), start=[0.0, 0.0, 0.0], goal=[5.0, 0.0], dynamics=Bicycle())
    with pytest.raises(ParameterError, match="bicycle.*differential drive"):
        Simulator(World(), [car], SimConfig(plant=MUJOCO))


def test_a_sweeping_lidar_on_mujoco_casts_each_beam_from_its_own_pose():
    # a robot driving at 1 m/s and turning at 2 rad/s through a 10 Hz sweep completed at 1.0 s:
    # beam k, fired at t_k = 1 − (a_last − a_k)/(2π·10), is cast from the pose it had then
    world = World((Obstacle(rectangle((3.0, 0.0), (0.4, 8.0))), Obstacle(Circle((0.0, 2.5), 0.5))))
    s = RangeFinder(n_beams=90, fov=1.5 * np.pi, max_range=8.0, rate=10.0, sweep=True)
    poses = poses_at(
        np.array([0.8, 1.0]), np.array([[-0.2, 0.0, -0.4], [0.0, 0.0, 0.0]]), beam_times(s, 1.0)
    )
    m = MujocoPlant(world, [RobotBody(0.2, (0.0, 0.0, 0.0))], MUJOCO)
    got = m.sweep(0, s, poses, None, 1.0)
    want = cast_sweep(s, world.geometry(0.0), poses, 1.0)
    assert got.stamp == 1.0 and got.hit.sum() > 40
    np.testing.assert_array_equal(got.hit, want.hit)
    np.testing.assert_allclose(got.ranges, want.ranges, atol=1e-3)
    # the distortion is real: the one-pose scan at the stamp reads otherwise
    assert np.abs(m.scan(0, s, poses[-1], None).ranges - got.ranges).max() > 0.1


def test_a_controller_reaches_with_the_jackals_sweeping_lidar_on_mujoco():
    plant = make_plant("mujoco", {"scan_rate": 40.0, "scan_sweep": True, "scan_noise": 0.015})
    (ep,) = sidestep.load("corridor").run(controller="dwa", sim={"plant": plant})
    assert ep.status == "reached" and ep.metrics()["min_clearance"] > 0
