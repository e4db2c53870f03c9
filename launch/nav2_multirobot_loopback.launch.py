"""
Start one simulator as the loopback of a whole Nav2 fleet, in nav2_bringup's multi-robot layout.

    ros2 launch mobile_robot_kinematics nav2_multirobot_loopback.launch.py \
        robots:='robot1={x: 0.0, y: 0.0, yaw: 0.0}; robot2={x: 0.0, y: 2.0, yaw: 1.5707}'

Each robot's topics and TF live in its namespace (``/robot1/cmd_vel``, ``/robot1/tf`` ...),
with plain frame ids, on one /clock; what starts is decided by
``mobile_robot_kinematics.ros.multirobot_plan``.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare
from mobile_robot_kinematics.ros.launch_nodes import launch_nodes
from mobile_robot_kinematics.ros.multirobot_plan import ARGUMENTS, DEFAULT_FILES, PACKAGE, plan


def generate_launch_description():
    """Declare robots, map, params_file and use_sim_time, then start the fleet's nodes."""
    arguments = [DeclareLaunchArgument(
        name, default_value=PathJoinSubstitution([FindPackageShare(PACKAGE),
                                                  *DEFAULT_FILES[name]])
        if default is None else default, description=description)
        for name, default, description in ARGUMENTS]
    return LaunchDescription(arguments + [OpaqueFunction(function=launch_nodes,
                                                         args=[ARGUMENTS, plan])])
