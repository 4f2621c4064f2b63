"""The controller node's own settings (beside the controller's parameters), in the parameter
model so that they are ROS parameters with descriptions and ranges like the controller's, and
changed through it (:func:`overridden`)."""

from __future__ import annotations

import math
from typing import Any

import pydantic

from ..controllers.observation import GOAL_TOLERANCE
from ..core.errors import ParameterError, SidestepError
from ..core.params import Invalid, Spec, override, param, params_model, validate
from ..robot.dynamics import RobotModel, Unicycle

RADIUS = 0.2  # m: the body's radius while neither node.radius nor a footprint gives one


@params_model
class NodeSettings(Spec):
    """How ``sidestep ros2 controller`` meets the robot: rates, frames, the body, the scan mount."""

    control_rate: float = param(
        20.0, "control rate (Hz): a command is published this often", gt=0, le=1000
    )
    timeout: float = param(0.5, "scan or odometry older than this (s) stops the robot", gt=0)
    stamped: bool = param(False, "publish cmd_vel as geometry_msgs/TwistStamped, not Twist")
    odom_frame: str = param("odom", "frame of the odometry pose, the goal and the map")
    base_frame: str = param("base_link", "the robot's frame (the TwistStamped header)")
    radius: float | None = param(
        None,
        "robot body radius (m); none: the circumscribed radius of the footprint topic's "
        f"polygon ({RADIUS:g} m until one arrives)",
        gt=0,
    )
    goal_tolerance: float = param(
        GOAL_TOLERANCE,
        "the goal is reached within this distance (m); the controller's observation carries it",
        gt=0,
    )
    max_speed: float = param(1.0, "top speed v_max (m/s)", gt=0)
    min_speed: float = param(0.0, "lowest speed (m/s); negative: it may reverse", le=0)
    max_omega: float = param(2.0, "top turn rate ω_max (rad/s)", gt=0)
    max_accel: float = param(2.0, "acceleration limit (m/s²)", gt=0)
    max_angular_accel: float = param(4.0, "angular acceleration limit (rad/s²)", gt=0)
    compensate_delay: bool = param(
        True,
        "plan from the pose predicted to when the command acts (the odometry's age and the "
        "step's time, under the commands in flight: dead-time compensation), not the pose read, "
        "with dt the steps' actual period when they come slower than control_rate",
    )
    plant: str | None = param(
        None,
        "a plant preset (jackal, …) or YAML file whose figures the controller is told: the "
        "actuators' response and limits, the pose noise, the lidar's range noise; the delay is "
        "the node's own measurement (ros2/declared.py); none: the ideal loop's",
    )
    scan_x: float = param(0.0, "scan frame's x in the base frame (m)")
    scan_y: float = param(0.0, "scan frame's y in the base frame (m)")
    scan_yaw: float = param(
        0.0, "scan frame's yaw in the base frame (rad)", ge=-math.pi, le=math.pi
    )
    max_range: float | None = param(
        None, "use the scan up to this range (m); none: its range_max", gt=0
    )
    max_odom_jump: float = param(
        0.5,
        "odometry that moves this much (m) further than the "
        "top speed allows is a jump: stop, and start the controller "
        "afresh",
        gt=0,
    )
    map_threshold: int = param(
        65, "map cells of occupancy ≥ this (0…100) are obstacles", ge=0, le=100
    )
    unknown_occupied: bool = param(False, "map cells of unknown occupancy (−1) are obstacles")

    @property
    def robot(self) -> RobotModel:
        """The robot with ``radius``, or ``RADIUS`` when it is unset."""
        return self.model(None)

    def model(self, footprint_radius: float | None) -> RobotModel:
        """The robot with ``radius`` when set, else ``footprint_radius``, else ``RADIUS``."""
        radius = self.radius if self.radius is not None else footprint_radius
        return RobotModel(
            Unicycle(
                max_speed=self.max_speed,
                min_speed=self.min_speed,
                max_omega=self.max_omega,
                max_accel=self.max_accel,
                max_angular_accel=self.max_angular_accel,
            ),
            RADIUS if radius is None else radius,
        )

    @pydantic.field_validator("plant")
    @classmethod
    def _plant_readable(cls, value: str | None) -> str | None:
        if value is not None:
            from .declared import declared_plant

            try:
                declared_plant(value)
            except SidestepError as e:
                raise ValueError(str(e)) from None
        return value

    @property
    def scan_offset(self) -> tuple[float, float, float]:
        return self.scan_x, self.scan_y, self.scan_yaw


def overridden(settings: NodeSettings, changes: dict[str, Any]) -> NodeSettings:
    """``settings`` with ``changes`` (field → value) applied and validated again."""
    try:
        return override(validate(NodeSettings, settings), changes)
    except Invalid as e:
        raise ParameterError(f"node setting {e}") from None


__all__ = ["RADIUS", "NodeSettings", "overridden"]
