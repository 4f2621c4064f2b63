"""sidestep's simulator as a ROS 2 robot (as Stage and Flatland are): a scenario's agents take
their commands from ``cmd_vel`` and publish what a robot's drivers publish.

Per agent (in a namespace of the agent's name when the scenario has several):

    out  scan (sensor_msgs/LaserScan)  odom (nav_msgs/Odometry: pose in the world frame,
         twist in the base frame)  map (nav_msgs/OccupancyGrid of the static obstacles as the
         scan sees them, transient local)  goal_pose (geometry_msgs/PoseStamped, transient local)
    in   cmd_vel (geometry_msgs/Twist, or TwistStamped with ``--stamped``)

and for all: ``/clock`` (rosgraph_msgs/Clock, the simulation time) and, where tf2_msgs is
installed, ``/tf`` (odom → base_link). The world frame is the odometry frame ``odom``; each
agent's base frame is ``base_link`` (``<agent>/base_link`` with several agents).

Each step of ``dt`` (the scenario's): the sensors are read at time t_k, the scans and
odometry are published stamped t_k, then the clock t_k; the agents apply the latest command
received for [t_k, t_k + dt] (the same :class:`~sidestep.sim.loop.Simulator` as ``sidestep run``:
dynamics, collisions, goal, stuck and time limit). With ``lockstep`` the simulator waits (at most
``reply_timeout`` s) for each agent's command after publishing — with ``--stamped``, for the
command stamped with this step's time, so a late answer is never taken for the next one — and
a controller ticking on sim time at 1/dt sees every step, however fast the loop runs (its first
tick comes at t_1, so the first step is driven by a zero command); ``speed`` is the real-time factor (0: as fast
as the loop goes). The run starts once every agent's cmd_vel has a publisher.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String

from ..controllers.base import Controller, Observation
from ..planning import OccupancyGrid as Grid
from ..robot.dynamics import SingleIntegrator
from ..sensors.range import RangeFinder, Scan
from ..sim.loop import Simulator
from ..world.geometry import Geometry
from ..world.obstacles import World
from . import messages as m

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)

try:  # /tf needs tf2_msgs, which ROS distributions have and the registry's wheels lack
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - depends on the installation
    TFMessage = None


class External(Controller):
    """An agent's controller that is outside the simulator: it applies the latest (v, ω) that
    arrived on the agent's cmd_vel (zero before the first)."""

    name = "ros2"
    summary = "the latest command of a ROS 2 cmd_vel topic"

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        self.command = np.zeros(3)  # v_x, v_y (base frame, m/s), ω (rad/s)
        self.received = 0
        self.stamp = -np.inf  # of the latest TwistStamped (s)

    def compute(self, obs: Observation) -> np.ndarray:
        vx, vy, w = self.command
        if isinstance(self.dynamics, SingleIntegrator):  # a holonomic robot: the planar twist
            c, s = np.cos(obs.pose[2]), np.sin(obs.pose[2])
            return self.dynamics.clip(np.array([c * vx - s * vy, s * vx + c * vy]))
        return self.drive(obs, vx, w)


@dataclass(frozen=True)
class SimOptions:
    speed: float = 1.0  # real-time factor; 0: as fast as possible
    lockstep: bool = False
    reply_timeout: float = 0.5  # s (wall clock) to wait for a command in lockstep
    stamped: bool = False
    map_resolution: float = 0.05  # m
    frame: str = "odom"


class SimNode(Node):
    """Runs ``simulator`` (its agents' controllers replaced by :class:`External`)."""

    def __init__(self, simulator: Simulator, options: SimOptions, **node_kw: Any) -> None:
        super().__init__("sidestep_sim", **node_kw)
        self.sim, self.opt = simulator, options
        for a in simulator.agents:
            a.controller = External()
        simulator.reset()
        many = len(simulator.agents) > 1
        self.ns = [f"{a.name}/" if many else "" for a in simulator.agents]
        self.base = [f"{a.name}/base_link" if many else "base_link" for a in simulator.agents]
        cmd_type = TwistStamped if options.stamped else Twist
        self.pubs = []
        for i, ns in enumerate(self.ns):
            self.pubs.append({
                "scan": self.create_publisher(LaserScan, ns + "scan", 10),
                "odom": self.create_publisher(Odometry, ns + "odom", 10),
                "map": self.create_publisher(OccupancyGrid, ns + "map", LATCHED),
                "goal": self.create_publisher(PoseStamped, ns + "goal_pose", LATCHED),
            })
            self.create_subscription(cmd_type, ns + "cmd_vel", lambda msg, i=i: self._on_cmd(i, msg), 10)
        self.clock_pub = self.create_publisher(Clock, "/clock", 10)
        self.tf_pub = self.create_publisher(TFMessage, "/tf", 10) if TFMessage else None
        self.status_pub = self.create_publisher(String, "sim_status", LATCHED)
        self._latched()

    # ----------------------------------------------------------------------------- inputs
    def _on_cmd(self, i: int, msg: Any) -> None:
        c = self.sim.agents[i].controller
        if hasattr(msg, "twist"):  # TwistStamped: the stamp says which step it answers
            stamp = m.stamp_seconds(msg.header.stamp)
            if stamp < c.stamp:
                return  # an older command, overtaken
            c.stamp, t = stamp, msg.twist
        else:
            t = msg
        cmd = np.array([t.linear.x, t.linear.y, t.angular.z], dtype=float)
        c.command = cmd if np.all(np.isfinite(cmd)) else np.zeros(3)
        c.received += 1

    def _answered(self, i: int, received: int) -> bool:
        """Agent ``i`` has a command for this step: stamped now or later (TwistStamped), or
        any command since ``received`` (Twist)."""
        c = self.sim.agents[i].controller
        if self.opt.stamped:
            return c.stamp >= self.sim.t - 1e-9
        return c.received > received

    # ---------------------------------------------------------------------------- outputs
    def _stamp(self, header: Any, frame: str) -> None:
        header.stamp.sec, header.stamp.nanosec = m.seconds_stamp(self.sim.t)
        header.frame_id = frame

    def _latched(self) -> None:
        """The map of the static obstacles (as sensed: grown by their margins) and each goal."""
        w = self.sim.world
        static = World(w.static, w.bounds)
        lo = np.array(static.extent(), dtype=float)
        grid = Grid.from_world(static, self.opt.map_resolution, tuple(lo))
        f = m.occupancy_fields(grid)
        for i, a in enumerate(self.sim.agents):
            msg = OccupancyGrid()
            self._stamp(msg.header, self.opt.frame)
            msg.info.width, msg.info.height, msg.info.resolution = f["width"], f["height"], f["resolution"]
            msg.info.origin.position.x, msg.info.origin.position.y = f["origin"]
            msg.info.origin.orientation.w = 1.0
            msg.data = f["data"].tolist()
            self.pubs[i]["map"].publish(msg)
            goal = PoseStamped()
            self._stamp(goal.header, self.opt.frame)
            goal.pose.position.x, goal.pose.position.y = float(a.goal[0]), float(a.goal[1])
            goal.pose.orientation.w = 1.0
            self.pubs[i]["goal"].publish(goal)

    def _scans(self) -> dict[int, Scan]:
        """Every running agent's range finder at time t (other agents are discs to it)."""
        sim = self.sim
        tracks = sim.tracks
        geom = sim.world.geometry(sim.t, inflated=True)
        if len(tracks) > 1:
            pos = np.array([tr.x[:2] for tr in tracks])
            radii = np.array([tr.agent.radius for tr in tracks])
            geom = Geometry.concat([geom, Geometry.discs(pos, radii, np.arange(len(tracks)))])
        out = {}
        for tr in tracks:
            if tr.status != "running":
                continue
            rf = next((s for s in tr.agent.sensors.values() if isinstance(s, RangeFinder)), None)
            if rf is not None:
                out[tr.index] = rf.measure_batch(geom, tr.x[None], sim.rng, [tr.index])[0]
        return out

    def publish(self) -> None:
        """Scans, odometry and tf of every agent at the present time, then the clock."""
        scans = self._scans()
        transforms = []
        for tr in self.sim.tracks:
            i, x, vw = tr.index, tr.x, tr.vw
            if i in scans:
                msg = LaserScan()
                self._stamp(msg.header, self.base[i])
                f = m.laserscan_fields(scans[i])
                for k in ("angle_min", "angle_max", "angle_increment", "range_min", "range_max"):
                    setattr(msg, k, f[k])
                msg.scan_time = float(self.sim.config.dt)
                msg.ranges = f["ranges"]
                self.pubs[i]["scan"].publish(msg)
            odom = Odometry()
            self._stamp(odom.header, self.opt.frame)
            odom.child_frame_id = self.base[i]
            p = odom.pose.pose
            p.position.x, p.position.y = float(x[0]), float(x[1])
            q = m.quaternion_from_yaw(float(x[2]))
            p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = q
            odom.twist.twist.linear.x, odom.twist.twist.angular.z = float(vw[0]), float(vw[1])
            self.pubs[i]["odom"].publish(odom)
            if self.tf_pub is not None:
                from geometry_msgs.msg import TransformStamped

                tf = TransformStamped()
                tf.header, tf.child_frame_id = odom.header, self.base[i]
                tr_ = tf.transform
                tr_.translation.x, tr_.translation.y = p.position.x, p.position.y
                tr_.rotation = p.orientation
                transforms.append(tf)
        if self.tf_pub is not None and transforms:
            self.tf_pub.publish(TFMessage(transforms=transforms))
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = m.seconds_stamp(self.sim.t)
        self.clock_pub.publish(clock)

    def report(self, final: bool) -> None:
        eps = self.sim.episodes()
        out = [{"agent": e.agent, "status": e.status, "reason": e.reason,
                "t": float(e.t[-1]), "final": final} for e in eps]
        self.status_pub.publish(String(data=json.dumps(out)))

    # ------------------------------------------------------------------------------- loop
    def _controlled(self) -> list[int]:
        """The running agents whose cmd_vel has a publisher."""
        return [tr.index for tr in self.sim.tracks if tr.status == "running"
                and self.count_publishers(self.ns[tr.index] + "cmd_vel") > 0]

    def run(self, executor: Any, stopping: Any, settle: float = 0.5, linger: float = 0.5) -> None:
        """Publish the first readings until every agent's cmd_vel has had a publisher for
        ``settle`` s (discovery completes both ways), step to the end, publish the last
        readings and keep the node up ``linger`` s for them to go out."""
        spin = executor.spin_once
        n = len(self.sim.agents)
        announced, ready = -np.inf, np.inf
        while not stopping() and time.monotonic() < ready + settle:
            if time.monotonic() - announced >= 0.1:
                self.publish()
                announced = time.monotonic()
            spin(timeout_sec=0.02)
            if not np.isfinite(ready) and len(self._controlled()) == n:
                ready = time.monotonic()
        start = time.monotonic()
        while not stopping() and not self.sim.done:
            before = {i: self.sim.agents[i].controller.received for i in range(n)}
            self.publish()
            if self.opt.lockstep and self.sim.k > 0:  # a controller's first tick is at t_1
                waiting = set(self._controlled())
                until = time.monotonic() + self.opt.reply_timeout
                while waiting and time.monotonic() < until and not stopping():
                    spin(timeout_sec=0.002)
                    waiting = {i for i in waiting if not self._answered(i, before[i])}
            if self.opt.speed > 0:
                due = start + (self.sim.t + self.sim.config.dt) / self.opt.speed
                while time.monotonic() < due and not stopping():
                    spin(timeout_sec=max(0.0, min(0.01, due - time.monotonic())))
            spin(timeout_sec=0.0)
            self.sim.step()
        self.publish()  # where the run ended, so that each controller sees it (goal reached)
        self.report(final=True)
        end = time.monotonic() + linger
        while time.monotonic() < end and not stopping():
            spin(timeout_sec=0.02)


__all__ = ["External", "SimNode", "SimOptions"]
