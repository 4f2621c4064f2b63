"""sidestep on ROS 2: every controller as a node, and the simulator as a ROS 2 robot.

``sidestep ros2 controller --controller NAME`` (:mod:`.controller_node`) and ``sidestep ros2
sim SCENARIO`` (:mod:`.sim_node`). They need rclpy (``pip install "sidestep[ros]"``, or a ROS 2
distribution); only the node modules and what they alone use (:mod:`.outputs`, the messages
they publish; :mod:`.parameters`) import it, so ``import sidestep.ros2`` and the command line's
help (:mod:`sidestep.cli.ros2`) work without it. :mod:`.messages` converts the ROS messages'
fields to and from sidestep's arrays with no ROS runtime (the bag reader uses it too), and
:mod:`.graph` says who is on a topic and what to do when two ends disagree on its type.

Layer: an adapter. It may import every layer below it (core … scenarios); nothing below imports it.
"""
