"""ROS message fields to sidestep arrays: LaserScan read as REP 117 has it, odometry, goals."""

from types import SimpleNamespace as NS

import numpy as np
import pytest

from sidestep.ros2.messages import (
    MessageError,
    goal_from_pose,
    laserscan_fields,
    pose_from_odometry,
    quaternion_from_yaw,
    scan_from_laserscan,
    yaw_from_quaternion,
)
from sidestep.sensors.range import RangeFinder
from sidestep.world.geometry import Circle
from sidestep.world.obstacles import Obstacle, World


def _laserscan(ranges, angle_min=-1.0, inc=0.5, rmin=0.1, rmax=10.0):
    return NS(
        ranges=list(ranges),
        angle_min=angle_min,
        angle_increment=inc,
        range_min=rmin,
        range_max=rmax,
    )


def test_inf_and_nan_are_no_return_and_minus_inf_is_too_close():
    s = scan_from_laserscan(_laserscan([1.0, np.inf, np.nan, -np.inf, 0.05, 20.0]))
    np.testing.assert_allclose(s.angles, [-1.0, -0.5, 0.0, 0.5, 1.0, 1.5])
    np.testing.assert_allclose(s.ranges, [1.0, 10.0, 10.0, 0.1, 10.0, 10.0])
    assert s.hit.tolist() == [True, False, False, True, False, False]


def test_a_cap_below_range_max_turns_far_returns_into_no_return():
    s = scan_from_laserscan(_laserscan([1.0, 5.0]), max_range=3.0)
    assert s.max_range == 3.0 and s.hit.tolist() == [True, False]
    np.testing.assert_allclose(s.ranges, [1.0, 3.0])


def test_an_offset_scan_frame_sees_the_same_point_from_the_base():
    # a laser 0.2 m ahead of the base, turned by π/2: a return at 1 m straight along its beam 0
    s = scan_from_laserscan(_laserscan([1.0], angle_min=0.0, inc=0.0), offset=(0.2, 0.0, np.pi / 2))
    np.testing.assert_allclose(s.points()[0], [0.2, 1.0], atol=1e-12)


def test_the_simulators_scan_round_trips_through_laserscan_fields():
    world = World(obstacles=(Obstacle(Circle((2.0, 0.0), 0.5)),))
    sensor = RangeFinder(n_beams=360, max_range=5.0)
    scan = sensor.measure(world, np.array([0.0, 0.0, 0.3]))
    back = scan_from_laserscan(NS(**laserscan_fields(scan)))
    np.testing.assert_allclose(back.angles, scan.angles, atol=1e-12)
    np.testing.assert_allclose(back.ranges, scan.ranges, rtol=1e-6)
    assert (back.hit == scan.hit).all() and scan.hit.any() and not scan.hit.all()


@pytest.mark.parametrize("bad", [{"ranges": []}, {"inc": np.nan}, {"rmin": 5.0, "rmax": 1.0}])
def test_scans_that_place_no_beams_are_named(bad):
    kw = {"ranges": [1.0, 2.0]}
    kw.update(bad)
    with pytest.raises(MessageError, match="scan"):
        scan_from_laserscan(_laserscan(**kw))


def test_odometry_and_goal():
    x, y, z, w = quaternion_from_yaw(2.5)
    assert yaw_from_quaternion(NS(x=x, y=y, z=z, w=w)) == pytest.approx(2.5)
    odom = NS(
        pose=NS(pose=NS(position=NS(x=1.0, y=2.0, z=0.0), orientation=NS(x=x, y=y, z=z, w=w))),
        twist=NS(twist=NS(linear=NS(x=0.4, y=0, z=0), angular=NS(x=0, y=0, z=-0.2))),
    )
    pose, vel = pose_from_odometry(odom)
    np.testing.assert_allclose(pose, [1.0, 2.0, 2.5])
    np.testing.assert_allclose(vel, [0.4, -0.2])
    odom.pose.pose.position.x = np.nan
    with pytest.raises(MessageError, match="odometry"):
        pose_from_odometry(odom)
    goal = NS(pose=NS(position=NS(x=3.0, y=-1.0, z=0.0)))
    np.testing.assert_allclose(goal_from_pose(goal), [3.0, -1.0])
