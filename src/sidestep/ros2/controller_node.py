"""Any sidestep controller as a ROS 2 node: scan, odometry, a goal (and a map) in, cmd_vel out.

The node is a thin adapter around the same controller object the simulator drives: its
callbacks only keep the latest message, and one timer at ``control_rate`` (on the node's clock,
so sim time when ``use_sim_time`` is set) builds the :class:`~sidestep.controllers.Observation`
(:func:`sidestep.ros2.messages.observation_from`: the messages converted, then the simulator's
own builder, with the node's ``goal_tolerance``), calls ``controller.compute`` and publishes
the command (:mod:`.outputs` builds the messages out). Topics (relative, so that a namespace
or ``-r old:=new`` remaps them):

    in   scan (sensor_msgs/LaserScan)   odom (nav_msgs/Odometry): best effort, keep the last 1
         goal_pose (geometry_msgs/PoseStamped, transient local)
         footprint (geometry_msgs/PolygonStamped, transient local: the radius when
                    ``node.radius`` is unset)
         map (nav_msgs/OccupancyGrid, transient local; read by controllers that need a map)
    out  cmd_vel (geometry_msgs/Twist, or TwistStamped with ``stamped``)
         plan (nav_msgs/Path: the arc, horizon or band the controller chose, where it has one)
         status (std_msgs/String, transient local: JSON {state, reason, t, goal, distance,
                 radius, latency}; on each change of state and once a second while running)

Real time: the scan and odometry queues hold one message each, so a step that outlasts the
control period is followed by one on the newest scan, never by a queue of old ones worked
through in order; the controller has stepped on made-up scans before the node subscribes
(:mod:`.warmup`), so its first obstacle does not cost seconds of compiling while the robot
drives on. The scan-to-command latency (:mod:`.latency`) is in the status and said at exit.

The body: ``node.radius``, else the ``footprint`` polygon's circumscribed radius (:mod:`.footprint`).

Safety: the command is zero while there is no goal, when the scan or the odometry is older than
``timeout`` (checked on the node's clock and, by a second timer, on the steady clock, so a
stopped simulator's frozen sim time stops the robot too), when a message cannot be read (an
empty scan, ranges that do not match the angles, a non-finite pose, a goal or map in another
frame, an odometry jump), when the controller raises or returns a non-finite command, on goal
reached, and at shutdown. Each change of state is logged once, with its reason.

A node that subscribes this node's cmd_vel with another type (a simulator that takes
TwistStamped while ``stamped`` is false, or Twist while it is true) gets none of its commands:
the ROS graph is read once a second and each such subscriber is warned of once, with the fix.
"""

from __future__ import annotations

import math
import re
import statistics
from collections import deque
from dataclasses import replace
from typing import Any

import numpy as np
from geometry_msgs.msg import PolygonStamped, PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Header, String

from ..controllers.base import ControllerFailure, controller_class
from . import graph
from . import messages as m
from . import outputs as out
from .declared import declare, declared_plant
from .delay import InFlight
from .footprint import Footprinted
from .latency import Latency, age
from .node_parameters import Parameters
from .outputs import LATCHED, NEWEST
from .parameters import ros_fields
from .settings import NodeSettings
from .warmup import warmed

_FIGURES = re.compile(r"[-+]?\d+(\.\d+)?")


class ControllerNode(Parameters, Footprinted, Node):
    """``controller`` (a registered name) with validated ``params`` (None: its defaults) and
    node ``settings``; ``node_kw`` go to ``rclpy.node.Node`` (``context=``, ``namespace=``)."""

    def __init__(
        self,
        controller: str,
        params: Any,
        settings: NodeSettings,
        node_name: str = "sidestep_controller",
        **node_kw: Any,
    ) -> None:
        super().__init__(node_name, **node_kw)
        self.cls = controller_class(controller)
        params = self.cls.Params() if params is None else params
        self.prefix = f"{controller}."
        self._fields = {
            self.prefix + f.doc.name: ("controller", f) for f in ros_fields(self.cls.Params)
        }
        self._fields |= {f.doc.name: ("node", f) for f in ros_fields(NodeSettings)}
        params, settings = self._declare(params, settings)
        self.settings = settings
        self.controller = warmed(self.cls, params, settings)
        self.goal: np.ndarray | None = None
        self.scan_msg: Any = None
        self.scan_at = (-math.inf, -math.inf)  # receipt: node clock (s), steady clock (s)
        self.scan_age: float | None = None  # its stamp's age at receipt (s); None: foreign
        self.latency = Latency()
        self.footprint_radius: float | None = None
        self._said: set[Any] = set()  # the clock and radius mismatches warned of
        self.odom: tuple[np.ndarray, np.ndarray] | None = None
        self.odom_at = (-math.inf, -math.inf)
        self.odom_time = -math.inf
        self.inflight = InFlight()  # the commands sent: the robot's motion since its odometry
        self.compute_s: deque[float] = deque(maxlen=50)  # the steps' own times (steady clock)
        self.began_s: deque[float] = deque(maxlen=21)  # when the last steps began (node clock)
        self.problem = ""  # a message that could not be read; cleared by the next good one
        self.map_msg: Any = None
        self._map: tuple[Any, Any] = (None, None)  # (message, converted grid)
        self.state, self.reason = "", ""
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_subscription(LaserScan, "scan", self._on_scan, NEWEST)
        self.create_subscription(Odometry, "odom", self._on_odom, NEWEST)
        self.create_subscription(PoseStamped, "goal_pose", self._on_goal, LATCHED)
        self.footprint_sub = self.create_subscription(
            PolygonStamped, "footprint", self._on_footprint, LATCHED
        )
        self.create_subscription(OccupancyGrid, "map", self._on_map, LATCHED)
        self.cmd_pub = self.create_publisher(
            TwistStamped if settings.stamped else Twist, "cmd_vel", 10
        )
        self.plan_pub = self.create_publisher(Path, "plan", 10)
        self.status_pub = self.create_publisher(String, "status", LATCHED)
        self._start_timers()
        self._mismatched: set[tuple[str, str]] = set()  # (node, type) of subscribers said
        self.create_timer(1.0, self._check_subscribers, clock=self.steady)
        self.create_timer(1.0, self._report, clock=self.steady)
        self.add_on_set_parameters_callback(self._on_set)
        self._set_state("waiting", "no goal yet (goal_pose)")

    def _start_timers(self) -> None:
        for t in getattr(self, "_timer_list", []):
            self.destroy_timer(t)
        period = 1.0 / self.settings.control_rate
        self._timer_list = [
            self.create_timer(period, self._tick),
            self.create_timer(period, self._watchdog, clock=self.steady),
        ]

    def _check_subscribers(self) -> None:
        """Warn once of each node that subscribes cmd_vel with a type other than the one this
        node publishes: DDS delivers it nothing."""
        mine = graph.cmd_type(self.settings.stamped)
        topic = self.cmd_pub.topic_name
        others = [
            e
            for e in self.get_subscriptions_info_by_topic(topic)
            if e.topic_type != mine and (graph.node_name(e), e.topic_type) not in self._mismatched
        ]
        if not others:
            return
        self._mismatched |= {(graph.node_name(e), e.topic_type) for e in others}
        self.get_logger().warning(graph.subscriber_mismatch(topic, self.settings.stamped, others))

    # -------------------------------------------------------------------------- callbacks
    def _times(self) -> tuple[float, float]:
        return (self.get_clock().now().nanoseconds * 1e-9, self.steady.now().nanoseconds * 1e-9)

    def _on_scan(self, msg: LaserScan) -> None:
        self.scan_msg, self.scan_at = msg, self._times()
        self.scan_age = age(self.scan_at[0], m.stamp_seconds(msg.header.stamp))
        if self.scan_age is None and "clock" not in self._said:
            self._said.add("clock")
            self.get_logger().warning(
                f"the scan is stamped {m.stamp_seconds(msg.header.stamp):.2f} s and this node's "
                f"clock reads {self.scan_at[0]:.2f} s: they are not one clock (a simulator's "
                "/clock? start the node with -p use_sim_time:=true); the scan-to-command "
                "latency counts from each scan's receipt"
            )

    def _on_odom(self, msg: Odometry) -> None:
        at = self._times()
        # when the pose was measured, on the node's clock (its receipt if stamped on another)
        self.odom_time = at[0] - (age(at[0], m.stamp_seconds(msg.header.stamp)) or 0.0)
        try:
            pose, vel = m.pose_from_odometry(msg)
        except m.MessageError as e:
            self.odom, self.problem = None, str(e)
            return
        if msg.header.frame_id not in ("", self.settings.odom_frame):
            self.odom = None
            self.problem = (
                f"odometry in frame {msg.header.frame_id!r}, not the odom frame "
                f"{self.settings.odom_frame!r}"
            )
            return
        if self.odom is not None:
            s = self.settings
            dt = max(0.0, at[0] - self.odom_at[0])
            moved = float(np.hypot(*(pose[:2] - self.odom[0][:2])))
            if moved > s.max_odom_jump + s.max_speed * dt:
                self.problem = (
                    f"odometry jumped {moved:.2f} m in {dt:.2f} s; the controller starts afresh"
                )
                if self.goal is not None:
                    self.controller.reset(self.goal, self.robot)
                self.odom, self.odom_at = (pose, vel), at
                return
        if self.problem.startswith("odometry"):
            self.problem = ""
        self.odom, self.odom_at = (pose, vel), at

    def _on_goal(self, msg: PoseStamped) -> None:
        try:
            goal = m.goal_from_pose(msg)
            if msg.header.frame_id not in ("", self.settings.odom_frame):
                raise m.MessageError(
                    f"goal in frame {msg.header.frame_id!r}, not the odom frame "
                    f"{self.settings.odom_frame!r} (no transform is looked up)"
                )
        except m.MessageError as e:
            self.goal = None
            self._stop("refused", str(e))
            return
        self.goal = goal
        self.controller.reset(goal, self.robot)
        self._set_state("running", f"goal ({goal[0]:.2f}, {goal[1]:.2f})")

    def _on_map(self, msg: OccupancyGrid) -> None:
        self.map_msg = msg

    # ------------------------------------------------------------------------------ control
    def _grid(self) -> Any:
        """The map as the controller reads it (converted once per message)."""
        msg = self.map_msg
        if msg is None:
            return None
        if self._map[0] is not msg:
            s = self.settings
            if msg.header.frame_id not in ("", s.odom_frame):
                raise m.MessageError(f"map in frame {msg.header.frame_id!r}, not {s.odom_frame!r}")
            self._map = (msg, m.grid_from_occupancy(msg, s.map_threshold, s.unknown_occupied))
        return self._map[1]

    def _stale(self, index: int, scan: bool = True) -> str:
        now = self._times()[index]
        for what, at in (("scan", self.scan_at), ("odometry", self.odom_at)):
            if what == "scan" and not (scan and "scan" in self.controller.needs):
                continue
            if now - at[index] > self.settings.timeout:
                age = (
                    "never received"
                    if not math.isfinite(at[index])
                    else f"{now - at[index]:.2f} s old"
                )
                return f"{what} {age} (timeout {self.settings.timeout:g} s)"
        return ""

    def _watchdog(self) -> None:
        stale = self._stale(1)
        if stale and self.state == "running":
            self._stop("stale", stale)

    def _tick(self) -> None:
        if self.goal is None:
            self._command(0.0, 0.0)
            return
        if self.state not in ("running", "stale", "unsafe"):
            self._command(0.0, 0.0)  # reached, failed: still until a new goal
            return
        # the goal is reached on fresh odometry alone (a simulator that ended the run there
        # publishes no more scans)
        fresh = self.odom is not None and not (self._stale(0, False) or self._stale(1, False))
        if fresh and not self.problem and self.odom is not None:
            distance = float(np.hypot(*(self.goal - self.odom[0][:2])))
            if distance <= self.settings.goal_tolerance:
                self._stop("reached", f"goal reached, {distance:.2f} m from it")
                self.get_logger().info(f"goal reached ({distance:.2f} m)")
                return
        stale = self._stale(0) or self._stale(1)
        if stale or self.problem or self.odom is None:
            self._stop("stale" if stale else "unsafe", stale or self.problem or "no odometry")
            return
        pose = self.odom[0]
        distance = float(np.hypot(*(self.goal - pose[:2])))
        s = self.settings
        try:
            needs = self.controller.needs
            obs = m.observation_from(
                self._times()[0],
                self.odom,
                self.goal,
                self.scan_msg,
                s,
                needs,
                map=self._grid() if "map" in needs else None,
            )
        except m.MessageError as e:
            self._stop("unsafe", str(e))
            return
        obs = declare(obs, *declared_plant(s.plant))  # node.plant: what the robot declares
        began = self._times()[1]
        if s.compensate_delay:
            obs = self.inflight.predicted(obs, s.robot.dynamics, self.odom_time, self._due())
            # the window of velocities reachable before the next command: the steps' actual
            # period when they come slower than control_rate (a loaded machine)
            self.began_s.append(self._times()[0])  # on the node's clock: sim time in lockstep
            if len(self.began_s) > 2:
                b = self.began_s
                period = statistics.median(b[k] - b[k - 1] for k in range(1, len(b)))
                obs = replace(obs, dt=min(max(obs.dt, period), 5 * obs.dt))
        try:
            u = np.asarray(self.controller.compute(obs), dtype=float)
            self.compute_s.append(self._times()[1] - began)
        except ControllerFailure as e:
            self._stop("failed", f"{type(e).__name__}: {e}")
            return
        except Exception as e:
            self._stop("unsafe", f"controller raised {type(e).__name__}: {e}")
            return
        robot = self.controller.robot
        if u.shape != (robot.dynamics.n_u,) or not np.all(np.isfinite(u)):
            self._stop("unsafe", f"controller returned a non-finite or ill-shaped command {u!r}")
            return
        v, w = robot.dynamics.to_unicycle(obs.pose, robot.dynamics.clip(u))
        self._command(v, w)
        if "scan" in needs:
            self.latency.add((self.scan_age or 0.0) + self._times()[1] - self.scan_at[1])
        self._plan()
        self._set_state("running", f"{distance:.2f} m to the goal")

    # ------------------------------------------------------------------------------ outputs
    def _header(self, frame: str) -> Header:
        """A header stamped now on the node's clock."""
        return Header(stamp=self.get_clock().now().to_msg(), frame_id=frame)

    def _due(self) -> float:
        """When (node clock) the command of this step will act: now, plus the steps' median
        compute time on wall time (on sim time the node's clock stands still while it steps)."""
        now = self._times()[0]
        if self.get_parameter("use_sim_time").value or not self.compute_s:
            return now
        return now + statistics.median(self.compute_s)

    def _command(self, v: float, w: float) -> None:
        self.inflight.add(self._times()[0], v, w)
        header = self._header(self.settings.base_frame) if self.settings.stamped else None
        self.cmd_pub.publish(out.command(v, w, header))

    def _plan(self) -> None:
        points = m.plan_of(self.controller.info)
        if points is not None:
            self.plan_pub.publish(out.path(points, self._header(self.settings.odom_frame)))

    def _stop(self, state: str, reason: str) -> None:
        self._command(0.0, 0.0)
        self._set_state(state, reason)

    def stop(self) -> None:
        """Command zero (at shutdown) and say the scan-to-command latency."""
        self._stop("stopped", "node shut down")
        self.get_logger().info(self.latency.text())

    def _report(self) -> None:
        """The status again while running: the distance and the latency move on."""
        if self.state == "running":
            self._publish_status()

    def _set_state(self, state: str, reason: str) -> None:
        # a reason that differs in its figures only (a stale scan's age) is said once
        changed = state != self.state or (
            state != "running" and _FIGURES.sub("#", reason) != _FIGURES.sub("#", self.reason)
        )
        if state == "running" and self.state == "running":
            self.reason = reason
            return
        self.state, self.reason = state, reason
        if not changed:
            return
        if state in ("stale", "unsafe", "refused", "failed"):
            self.get_logger().warning(f"{state}: {reason} — commanding zero")
        else:
            self.get_logger().info(f"{state}: {reason}")
        self._publish_status()

    def _publish_status(self) -> None:
        pose = self.odom[0] if self.odom is not None else None
        self.status_pub.publish(
            out.controller_status(
                self.state,
                self.reason,
                self.cls.name,
                self._times()[0],
                self.goal,
                pose,
                radius=self.robot.radius,
                radius_from=self.radius_source,
                latency=self.latency.summary(),
                plant=self.settings.plant,  # declared to the controller (node.plant)
            )
        )


__all__ = ["ControllerNode", "NodeSettings"]
