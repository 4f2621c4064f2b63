"""The ROS 2 nodes over real DDS on this machine: the simulator and a controller in two
processes close the loop; the watchdog, bad messages and the parameter services are exercised
from a probe node in the test process. Each test bounds its time and ends what it started;
the ROS tests skip when rclpy (``pip install "sidestep[ros]"``) is not installed."""

from __future__ import annotations

import array
import json
import math
import sys
import time
from pathlib import Path
from types import SimpleNamespace as NS

import numpy as np
import pytest
import yaml
from _ros import Probe, Procs, closed_loop, nodes, outcome

from sidestep.cli.app import main
from sidestep.data import barn_train
from sidestep.planning import OccupancyGrid
from sidestep.ros2 import messages as m
from sidestep.ros2.env import rclpy_location

ROOT = Path(__file__).resolve().parents[2]
BARN = barn_train()
needs_ros = pytest.mark.skipif(
    rclpy_location() is None, reason='rclpy absent: pip install "sidestep[ros]"'
)


# ------------------------------------------------------------------------ without ROS at all
def test_occupancy_grid_both_ways():
    occ = np.zeros((3, 4), dtype=bool)
    occ[0, 1] = occ[2, 3] = True
    g = OccupancyGrid(occ, 0.5, (-1.0, 2.0))
    f = m.occupancy_fields(g)
    info = NS(
        width=f["width"],
        height=f["height"],
        resolution=f["resolution"],
        origin=NS(
            position=NS(x=f["origin"][0], y=f["origin"][1]),
            orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0),
        ),
    )
    back = m.grid_from_occupancy(NS(info=info, data=f["data"]))
    assert (
        np.array_equal(back.occupied, occ) and back.resolution == 0.5 and back.origin == (-1.0, 2.0)
    )
    # the cell of world point (−0.25, 2.2) is row 0, column 1: the occupied one
    assert back.occupied[tuple(back.cell(np.array([-0.25, 2.2])))]
    unknown = NS(info=info, data=[-1] * 12)
    assert not m.grid_from_occupancy(unknown).occupied.any()
    assert m.grid_from_occupancy(unknown, unknown_occupied=True).occupied.all()
    with pytest.raises(m.MessageError, match="11 cells for a 4 x 3 grid"):
        m.grid_from_occupancy(NS(info=info, data=[0] * 11))


def test_scan_whose_ranges_do_not_match_its_angles_is_refused():
    msg = NS(
        ranges=[1.0] * 10,
        angle_min=-1.0,
        angle_max=1.0,
        angle_increment=2.0 / 9,
        range_min=0.1,
        range_max=5.0,
    )
    assert m.scan_from_laserscan(msg).ranges.size == 10
    msg.ranges = [1.0] * 7
    with pytest.raises(m.MessageError, match="7 ranges"):
        m.scan_from_laserscan(msg)


def test_plan_of_a_controller_info():
    assert m.plan_of(NS(arc=np.zeros((5, 3)))).shape == (5, 3)
    assert m.plan_of(NS(band=np.ones((4, 2)), predicted=None)).shape == (4, 2)
    assert m.plan_of(NS(histogram=np.zeros(3))) is None


def test_without_rclpy_one_line_and_exit_2(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "rclpy", None)
    assert main(["ros2", "controller", "--controller", "dwa"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'pip install "sidestep[ros]"' in err


# --------------------------------------------------------------------------- ROS processes
@pytest.fixture
def ros(tmp_path, monkeypatch):
    """(processes, probe, namespace) on a DDS domain of this test's own."""
    yield from nodes(tmp_path, monkeypatch)


@needs_ros
def test_closed_loop_mitjans_bug_with_dwa_matches_the_in_process_run(ros):
    import sidestep

    (ep,) = sidestep.load("mitjans_bug").run("dwa")
    out, status = closed_loop(
        ros, "mitjans_bug", ["--controller", "dwa"], ["node.radius=0.15", "node.goal_tolerance=0.1"]
    )
    assert ep.status == "reached" and out["status"] == "reached", out["reason"]
    # the controller's first tick is one period after the clock starts: a step later at most
    assert abs(out["time_to_goal"] - ep.metrics()["time_to_goal"]) <= 0.3
    assert status[-1]["state"] == "reached" and status[-1]["controller"] == "dwa"


@needs_ros
@pytest.mark.slow
def test_closed_loop_bubble_band_reads_the_map_topic(ros):
    """bubble_band plans on the sim's OccupancyGrid (in process it reads the World itself)."""
    import sidestep

    (ep,) = sidestep.load("mitjans_bug").run("bubble_band", {"use_map": True}, prior_map="world")
    out, status = closed_loop(
        ros, "mitjans_bug", ["--controller", "bubble_band"], ["node.radius=0.15", "use_map=true"]
    )
    assert ep.status == "reached" and out["status"] == "reached", out["reason"]
    assert abs(out["time_to_goal"] - ep.metrics()["time_to_goal"]) <= 1.5
    assert status[-1]["state"] == "reached"


def _barn_file(tmp: Path, index: int) -> tuple[Path, object]:
    from sidestep.bench.suites import BarnRobot, barn_scenario

    sc = barn_scenario(str(BARN.resolve()), index)
    a, r = sc.agents[0], BarnRobot()
    data = {
        "name": sc.name,
        "world": {"barn": {"file": str(BARN.resolve()), "index": index}},
        "agents": [
            {
                "start": [float(v) for v in a.start],
                "goal": [float(v) for v in a.goal],
                "radius": r.radius,
                "goal_tolerance": float(a.goal_tolerance),
                "dynamics": {
                    "model": "unicycle",
                    "max_speed": r.max_speed,
                    "max_omega": r.max_omega,
                },
                "sensors": {"scan": {"n_beams": r.n_beams, "fov": r.fov, "max_range": r.max_range}},
            }
        ],
        "sim": {"dt": sc.sim.dt, "t_max": sc.sim.t_max},
    }
    path = tmp / f"{sc.name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path, sc


@needs_ros
@pytest.mark.parametrize(
    "controller, params",
    [
        ("dwa", {}),
        # a coarser NF1 grid than the default keeps it to half a minute (python -m pytest -m slow)
        pytest.param("global_dwa", {"resolution": 0.1, "nf1_period": 1.0}, marks=pytest.mark.slow),
    ],
)
def test_closed_loop_barn_world(ros, tmp_path, controller, params):
    from sidestep.bench.suites import BarnRobot, barn_params

    path, sc = _barn_file(tmp_path, 1)
    params = barn_params(controller, params)
    (ep,) = sc.run(controller, params)
    r, a = BarnRobot(), sc.agents[0]
    sets = [f"{k}={v}" for k, v in params.items()] + [
        f"node.radius={r.radius}",
        f"node.max_speed={r.max_speed}",
        f"node.max_omega={r.max_omega}",
        f"node.goal_tolerance={a.goal_tolerance}",
        f"node.control_rate={1 / sc.sim.dt:g}",
    ]
    out, status = closed_loop(ros, str(path), ["--controller", controller], sets)
    assert ep.status == "reached" and out["status"] == "reached", out["reason"]
    assert abs(out["time_to_goal"] - ep.metrics()["time_to_goal"]) <= 1.0
    assert status[-1]["state"] == "reached"


@needs_ros
def test_watchdog_stops_the_robot_when_the_simulator_stops(ros):
    from geometry_msgs.msg import Twist

    procs, probe, ns = ros
    cmds = probe.listen(Twist, "cmd_vel")
    common = ["--ros-args", "-r", f"__ns:={ns}"]
    sim = procs.start("sim", "sim", "mitjans_bug", "--speed", "1", *common)
    procs.start(
        "ctl",
        "controller",
        "--controller",
        "dwa",
        "--set=node.timeout=0.5",
        *common,
        "-p",
        "use_sim_time:=true",
    )
    assert probe.spin(40, until=lambda: any(c.linear.x > 0.2 for c in cmds)), (
        "the robot never moved"
    )
    procs.end(sim)
    stopped = time.monotonic()
    n = len(cmds)
    assert probe.spin(
        3.0, until=lambda: any(c.linear.x == 0.0 and c.angular.z == 0.0 for c in cmds[n:])
    )
    # within the timeout and a control period or two (the sim's frozen clock stops the node's
    # timer: the steady-clock watchdog is what stops the robot)
    assert time.monotonic() - stopped < 0.5 + 1.0
    assert cmds[-1].linear.x == 0.0


def _scan(n: int = 72, rng: float = math.inf, **kw):
    from sensor_msgs.msg import LaserScan

    s = LaserScan()
    s.header.frame_id = "base_link"
    s.angle_min, s.angle_increment = -math.pi, 2 * math.pi / max(n, 1)
    s.angle_max = s.angle_min + s.angle_increment * (n - 1)
    s.range_min, s.range_max = 0.05, 5.0
    s.ranges = array.array("f", [rng] * n)
    for k, v in kw.items():
        setattr(s, k, v)
    return s


def _odom(x: float = 0.0):
    from nav_msgs.msg import Odometry

    o = Odometry()
    o.header.frame_id, o.child_frame_id = "odom", "base_link"
    o.pose.pose.position.x, o.pose.pose.orientation.w = x, 1.0
    return o


def _goal(frame: str = "odom"):
    from geometry_msgs.msg import PoseStamped

    g = PoseStamped()
    g.header.frame_id = frame
    g.pose.position.x, g.pose.orientation.w = 3.0, 1.0
    return g


@needs_ros
def test_bad_messages_give_a_zero_command_and_a_warning_never_a_crash(ros):
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import Odometry
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import String

    from sidestep.ros2.controller_node import LATCHED

    procs, probe, ns = ros
    node = probe.node
    scan_pub = node.create_publisher(LaserScan, "scan", qos_profile_sensor_data)
    odom_pub = node.create_publisher(Odometry, "odom", qos_profile_sensor_data)
    goal_pub = node.create_publisher(PoseStamped, "goal_pose", LATCHED)
    cmds = probe.listen(Twist, "cmd_vel")
    status = probe.listen(String, "status", LATCHED)
    # the probe's odometry stands still whatever is commanded: a pose predicted from the
    # commands would drift from it, so the prediction is off here (tests/ros2/test_delay.py)
    ctl = procs.start(
        "ctl", "controller", "--controller", "dwa", "--set", "node.compensate_delay=false",
        "--ros-args", "-r", f"__ns:={ns}",
    )  # fmt: skip
    feed = {"scan": _scan(), "odom": _odom()}

    def each():
        scan_pub.publish(feed["scan"])
        odom_pub.publish(feed["odom"])

    def moving():
        return bool(cmds) and cmds[-1].linear.x > 0.05

    def stopped_for(word):
        return (
            bool(cmds)
            and cmds[-1].linear.x == 0.0
            and cmds[-1].angular.z == 0.0
            and bool(status)
            and word in status[-1].data
        )

    goal_pub.publish(_goal())
    assert probe.spin(30, until=moving, each=each), procs.text("ctl", "err")[-2000:]
    bad = [
        ("scan", _scan(0), "no ranges"),  # an empty scan
        ("scan", _scan(72, angle_max=0.5), "72 ranges"),  # ranges that do not match the angles
        ("odom", _odom(x=float("nan")), "non-finite"),
        ("odom", _odom(x=25.0), "jumped"),
    ]
    for key, msg, word in bad:
        good = feed[key]
        feed[key] = msg
        assert probe.spin(3, until=lambda w=word: stopped_for(w), each=each), (
            word,
            status[-1].data,
        )
        feed[key] = good if word != "jumped" else msg  # after a jump the new pose is the pose
        assert probe.spin(3, until=moving, each=each), (word, status[-1].data)
    # NaN and ±inf are no return (REP 117), not a fault: the robot keeps going, finitely
    feed["scan"] = _scan(72, ranges=array.array("f", [math.nan, math.inf, 4.0] * 24))
    assert probe.spin(1.0, each=each) is False and ctl.poll() is None and moving()
    # −inf is an object nearer than range_min (a hit there): all round, the robot brakes
    feed["scan"] = _scan(72, ranges=array.array("f", [-math.inf, 4.0] * 36))
    n = len(cmds)
    assert probe.spin(3.0, until=lambda: cmds[-1].linear.x < 0.05, each=each)
    assert all(math.isfinite(c.linear.x) and math.isfinite(c.angular.z) for c in cmds)
    assert all(cmds[k].linear.x <= cmds[k - 1].linear.x + 1e-9 for k in range(n + 1, len(cmds)))
    feed["scan"] = _scan()
    goal_pub.publish(_goal("map"))  # a frame the node cannot transform from
    assert probe.spin(3, until=lambda: stopped_for("goal in frame 'map'"), each=each)
    goal_pub.publish(_goal())
    assert probe.spin(3, until=moving, each=each)
    assert procs.end(ctl) == 0  # at shutdown the last command is zero
    probe.spin(0.3)
    assert cmds[-1].linear.x == 0.0 and cmds[-1].angular.z == 0.0
    warnings = procs.text("ctl", "err")
    for word in ("no ranges", "72 ranges", "non-finite", "jumped", "'map'"):
        assert word in warnings
    assert "Traceback" not in warnings


@needs_ros
def test_parameters_through_the_ros_services_validated_by_the_model(ros):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters

    procs, probe, ns = ros
    procs.start(
        "ctl",
        "controller",
        "--controller",
        "dwa",
        "--set",
        "horizon=2.0",
        "--ros-args",
        "-r",
        f"__ns:={ns}",
        "-p",
        "dwa.alpha:=0.7",
    )
    node = f"{ns}/sidestep_controller"

    def get(*names):
        r = probe.call(
            GetParameters, f"{node}/get_parameters", GetParameters.Request(names=list(names))
        )
        return [v.double_value for v in r.values]

    def set_double(name, value):
        p = Parameter(
            name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
        )
        return probe.call(
            SetParameters, f"{node}/set_parameters", SetParameters.Request(parameters=[p])
        ).results[0]

    assert get("dwa.horizon", "dwa.alpha", "control_rate") == [2.0, 0.7, 20.0]
    (d,) = probe.call(
        DescribeParameters,
        f"{node}/describe_parameters",
        DescribeParameters.Request(names=["dwa.horizon"]),
    ).descriptors
    assert "prediction horizon" in d.description and d.floating_point_range[0].from_value == 0.0
    assert set_double("dwa.horizon", 1.0).successful and get("dwa.horizon") == [1.0]
    # inside ROS's closed range [0, inf], refused by the model's strict bound (> 0)
    r = set_double("dwa.horizon", 0.0)
    assert not r.successful and "horizon" in r.reason and "greater than 0" in r.reason
    r = set_double("control_rate", 0.0)
    assert not r.successful and "control_rate" in r.reason
    assert not set_double("dwa.alpha", -1.0).successful  # outside the declared range
    assert get("dwa.horizon", "dwa.alpha", "control_rate") == [1.0, 0.7, 20.0]  # unchanged


@needs_ros
def test_multi_agent_sim_has_one_namespace_per_agent(ros):
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan

    import sidestep
    from sidestep.ros2.controller_node import LATCHED

    procs, probe, ns = ros
    agents = sidestep.load("swap").agents
    names = [a.name for a in agents]
    goals = {n: probe.listen(PoseStamped, f"{n}/goal_pose", LATCHED) for n in names}
    odoms = {n: probe.listen(Odometry, f"{n}/odom") for n in names}
    scans = probe.listen(LaserScan, "east/scan")
    pubs = [probe.node.create_publisher(Twist, f"{n}/cmd_vel", 10) for n in names]
    forward = Twist()
    forward.linear.x = 0.5
    sim = procs.start(
        "sim", "sim", "swap", "--speed", "5", "--json", "--ros-args", "-r", f"__ns:={ns}"
    )

    def moved(a, name):
        o = odoms[name]
        return (
            bool(o)
            and np.hypot(
                o[-1].pose.pose.position.x - a.start[0], o[-1].pose.pose.position.y - a.start[1]
            )
            > 0.2
        )

    assert probe.spin(
        30,
        until=lambda: all(moved(a, a.name) for a in agents),
        each=lambda: [p.publish(forward) for p in pubs],
    ), procs.text("sim", "err")[-2000:]
    for a in agents:
        g = goals[a.name][-1]
        assert (g.header.frame_id, g.pose.position.x, g.pose.position.y) == ("odom", *a.goal)
        assert odoms[a.name][-1].child_frame_id == f"{a.name}/base_link"
    assert scans[-1].header.frame_id == "east/base_link" and len(scans[-1].ranges) == 72
    procs.end(sim)


@needs_ros
def test_a_controller_that_raises_stops_the_robot_until_it_can_go_on(ros):
    """bubble_band told to use a map (``use_map``) raises while it has none; the node commands
    zero and says why, and goes on once a map arrives on ``map`` (an OccupancyGrid, transient local)."""
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import OccupancyGrid as GridMsg
    from nav_msgs.msg import Odometry
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import String

    from sidestep.ros2.controller_node import LATCHED

    procs, probe, ns = ros
    node = probe.node
    scan_pub = node.create_publisher(LaserScan, "scan", qos_profile_sensor_data)
    odom_pub = node.create_publisher(Odometry, "odom", qos_profile_sensor_data)
    goal_pub = node.create_publisher(PoseStamped, "goal_pose", LATCHED)
    map_pub = node.create_publisher(GridMsg, "map", LATCHED)
    cmds = probe.listen(Twist, "cmd_vel")
    status = probe.listen(String, "status", LATCHED)
    procs.start(
        "ctl",
        "controller",
        "--controller",
        "bubble_band",
        "--set",
        "use_map=true",
        "--set",
        "node.compensate_delay=false",  # the probe's odometry stands still whatever is commanded
        "--ros-args",
        "-r",
        f"__ns:={ns}",
    )

    def each():
        scan_pub.publish(_scan())
        odom_pub.publish(_odom())

    goal_pub.publish(_goal())
    assert probe.spin(30, each=each, until=lambda: bool(status) and "raised" in status[-1].data)
    assert (
        "needs a prior map" in status[-1].data and json.loads(status[-1].data)["state"] == "unsafe"
    )
    assert cmds and cmds[-1].linear.x == 0.0 and cmds[-1].angular.z == 0.0
    f = m.occupancy_fields(OccupancyGrid(np.zeros((80, 160), dtype=bool), 0.05, (-2.0, -2.0)))
    grid = GridMsg()
    grid.header.frame_id = "odom"
    grid.info.width, grid.info.height, grid.info.resolution = (
        f["width"],
        f["height"],
        f["resolution"],
    )
    grid.info.origin.position.x, grid.info.origin.position.y = f["origin"]
    grid.info.origin.orientation.w = 1.0
    grid.data = f["data"].tolist()
    map_pub.publish(grid)
    assert probe.spin(10, each=each, until=lambda: bool(cmds) and cmds[-1].linear.x > 0.05)
    assert "controller raised ValueError" in procs.text("ctl", "err")


# ----------------------------------------------------------------------- loud mismatches
def _said(procs: Procs, probe: Probe, name: str, text: str, seconds: float) -> bool:
    """Whether process ``name`` writes ``text`` to its stderr within ``seconds`` (the probe
    spinning meanwhile)."""
    return probe.spin(seconds, until=lambda: text in procs.text(name, "err"), period=0.1)


@needs_ros
def test_sim_says_whom_it_waits_for_and_that_no_command_ever_arrived(ros):
    from geometry_msgs.msg import Twist

    procs, probe, ns = ros
    sim = procs.start(
        "sim",
        "sim",
        "mitjans_bug",
        "--speed",
        "1",
        "--json",
        "--set",
        "sim.t_max=2.5",
        "--ros-args",
        "-r",
        f"__ns:={ns}",
    )
    # no publisher: the run waits for one, and says on which topic
    assert _said(procs, probe, "sim", f"waiting for a publisher on {ns}/cmd_vel", 30), procs.text(
        "sim", "err"
    )[-2000:]
    probe.node.create_publisher(Twist, "cmd_vel", 10)  # of the right type, and silent
    end = time.monotonic() + 30
    while sim.poll() is None and time.monotonic() < end:
        probe.spin(0.1)
    assert sim.poll() == 0, procs.text("sim", "err")[-2000:]
    err = procs.text("sim", "err")
    assert f"no command yet on {ns}/cmd_vel (agent robot) for 2." in err, err[-2000:]
    assert f"{ns}/probe (geometry_msgs/msg/Twist) publishes on it" in err
    assert err.count("no command yet") == 1  # once for the one silence
    out = outcome(procs, "sim")
    assert out["status"] == "timeout"
    assert out["reason"].startswith(f"no command ever arrived on {ns}/cmd_vel in 2.50 s ("), out[
        "reason"
    ]


@needs_ros
def test_twist_against_twist_stamped_is_named_on_both_sides_with_the_fix(ros):
    """The README's simulator line (--lockstep --stamped) with a controller that publishes a
    plain Twist: both sides name the mismatch and the fix, the simulator does not wait for
    commands that cannot arrive, and the robot that stood still ends stuck for want of them."""
    procs, probe, ns = ros
    common = ["--ros-args", "-r", f"__ns:={ns}"]
    procs.start("ctl", "controller", "--controller", "dwa", *common)
    assert probe.spin(30, until=lambda: probe.node.count_publishers(f"{ns}/cmd_vel") > 0)
    started = time.monotonic()
    sim = procs.start(
        "sim", "sim", "mitjans_bug", "--speed", "4", "--lockstep", "--stamped", "--json", *common
    )
    fix = (
        "start the controller with --set node.stamped=true, or run the simulator without --stamped"
    )
    ctl_said = f"{ns}/sidestep_sim (geometry_msgs/msg/TwistStamped) subscribes it"
    assert _said(procs, probe, "ctl", ctl_said, 30), procs.text("ctl", "err")[-2000:]
    ctl_err = procs.text("ctl", "err")
    assert (
        f"cmd_vel type mismatch on {ns}/cmd_vel: this node publishes geometry_msgs/msg/Twist "
        "(node.stamped=false)"
        in ctl_err
        and fix in ctl_err
    )
    end = time.monotonic() + 30
    while sim.poll() is None and time.monotonic() < end:
        probe.spin(0.1)
    assert sim.poll() == 0, procs.text("sim", "err")[-2000:]
    # 10 s of sim time to 'stuck' at 4x, not 0.5 s of --reply-timeout for each of 100 steps
    assert time.monotonic() - started < 25
    err = procs.text("sim", "err")
    mismatch = (
        f"the simulator subscribes geometry_msgs/msg/TwistStamped (--stamped), "
        f"{ns}/sidestep_controller (geometry_msgs/msg/Twist) publishes it"
    )
    assert f"cmd_vel type mismatch on {ns}/cmd_vel (agent robot): {mismatch}" in err, err[-2000:]
    assert f"no command yet on {ns}/cmd_vel (agent robot)" in err
    out = outcome(procs, "sim")
    assert out["status"] == "stuck" and "local minimum" not in out["reason"]
    assert out["reason"].startswith(f"no command ever arrived on {ns}/cmd_vel in 10.00 s ("), out[
        "reason"
    ]
    assert mismatch in out["reason"] and fix in out["reason"]


@needs_ros
def test_speed_above_real_time_without_lockstep_warns_at_the_start(ros):
    procs, probe, ns = ros
    procs.start(
        "fast", "sim", "mitjans_bug", "--speed", "4", "--ros-args", "-r", f"__ns:={ns}/fast"
    )
    procs.start(
        "real", "sim", "mitjans_bug", "--speed", "1", "--ros-args", "-r", f"__ns:={ns}/real"
    )
    said = (
        "--speed 4 without --lockstep: the simulation runs at 4x real time and does not wait "
        "for commands, so a controller that runs in real time sees fewer of its steps"
    )
    assert _said(procs, probe, "fast", said, 30), procs.text("fast", "err")[-2000:]
    assert "add --lockstep" in procs.text("fast", "err")
    # at real time there is nothing to say: its first warning is that no controller is there
    assert _said(procs, probe, "real", "waiting for a publisher", 30), procs.text("real", "err")[
        -2000:
    ]
    assert "--lockstep" not in procs.text("real", "err")


@needs_ros
def test_sim_publishes_the_moving_obstacles_as_markers_at_every_step(ros):
    from geometry_msgs.msg import Twist
    from visualization_msgs.msg import Marker, MarkerArray

    import sidestep
    from sidestep.ros2.controller_node import LATCHED
    from sidestep.ros2.messages import stamp_seconds

    procs, probe, ns = ros
    world = sidestep.load("crossing").world(0)
    got = probe.listen(MarkerArray, "obstacles")
    static = probe.listen(MarkerArray, "static_obstacles", LATCHED)
    pub = probe.node.create_publisher(Twist, "cmd_vel", 10)
    sim = procs.start(
        "sim", "sim", "crossing", "--speed", "5", "--json", "--ros-args", "-r", f"__ns:={ns}"
    )

    def steps():  # the instants published (t = 0 again while the sim waits for cmd_vel)
        return len(
            {(m.markers[0].header.stamp.sec, m.markers[0].header.stamp.nanosec) for m in got}
        )

    assert probe.spin(30, until=lambda: steps() >= 5, each=lambda: pub.publish(Twist())), (
        procs.text("sim", "err")[-2000:]
    )
    procs.end(sim)
    assert static and not static[-1].markers  # the crossing has no static obstacle
    stamps = []
    for msg in got:
        assert [(mk.ns, mk.id, mk.type) for mk in msg.markers] == [
            ("moving", 0, Marker.CYLINDER),
            ("moving", 1, Marker.CYLINDER),
        ]
        t = stamp_seconds(msg.markers[0].header.stamp)
        stamps.append(t)
        for mk in msg.markers:  # where the obstacle's motion puts it at the marker's stamp
            assert mk.header.frame_id == "odom" and stamp_seconds(mk.header.stamp) == t
            shape = world.obstacles[mk.id].at(t)
            assert [mk.pose.position.x, mk.pose.position.y] == pytest.approx(shape.center, abs=1e-9)
            assert mk.scale.x == pytest.approx(2 * shape.radius)
    assert np.all(np.diff(stamps) >= 0) and len(set(stamps)) >= 5
