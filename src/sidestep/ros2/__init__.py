"""sidestep on ROS 2: every controller as a node, and the simulator as a ROS 2 robot.

``sidestep ros2 controller --controller NAME`` (:mod:`.controller_node`) and ``sidestep ros2
sim SCENARIO`` (:mod:`.sim_node`). They need rclpy (``pip install "sidestep[ros]"``, or a ROS 2
distribution); this package imports it only in the node modules, so ``import sidestep.ros2``
and the command line's help work without it.
"""

from __future__ import annotations

from .cli import add_cli

__all__ = ["add_cli"]
