"""
Start the simulator in the place of nav2_loopback_sim (the same arguments, the same node name).

    ros2 launch mobile_robot_kinematics nav2_loopback.launch.py params_file:=<nav2_params.yaml>

In nav2_bringup's loopback launch files, include this file instead of nav2_loopback_sim's
``loopback_simulation.launch.py``; what starts is decided by
``mobile_robot_kinematics.ros.loopback_plan``.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare
from mobile_robot_kinematics.ros.launch_nodes import launch_nodes
from mobile_robot_kinematics.ros.loopback_plan import ARGUMENTS, PACKAGE, plan


def generate_launch_description():
    """Declare params_file and scan_frame_id, then start the simulator as loopback_simulator."""
    params_file = PathJoinSubstitution([FindPackageShare(PACKAGE), 'config',
                                        'nav2_loopback.yaml'])
    arguments = [DeclareLaunchArgument(name, default_value=params_file if default is None
                                       else default, description=description)
                 for name, default, description in ARGUMENTS]
    return LaunchDescription(arguments + [OpaqueFunction(function=launch_nodes,
                                                         args=[ARGUMENTS, plan])])
