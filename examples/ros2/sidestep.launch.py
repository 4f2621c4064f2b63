"""A ROS 2 launch file for users with ROS installed: sidestep's simulator as the robot and one
sidestep controller driving it, on sim time.

    ros2 launch examples/ros2/sidestep.launch.py scenario:=mitjans_bug controller:=dwa

For a real robot, drop the ``sim`` action and remap the controller's topics to the robot's
(``remappings=[("scan", "/front/scan"), ("odom", "/odometry/filtered")]``) and set
``use_sim_time`` to false.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration


def generate_launch_description() -> LaunchDescription:
    scenario = LaunchConfiguration("scenario")
    controller = LaunchConfiguration("controller")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "scenario",
                default_value="mitjans_bug",
                description="a built-in scenario or a scenario file",
            ),
            DeclareLaunchArgument(
                "controller",
                default_value="dwa",
                description="a sidestep controller (sidestep controllers)",
            ),
            ExecuteProcess(
                cmd=["sidestep", "ros2", "sim", scenario, "--speed", "1"], output="screen"
            ),
            ExecuteProcess(
                cmd=[
                    "sidestep",
                    "ros2",
                    "controller",
                    "--controller",
                    controller,
                    "--ros-args",
                    "-p",
                    "use_sim_time:=true",
                ],
                output="screen",
            ),
        ]
    )
