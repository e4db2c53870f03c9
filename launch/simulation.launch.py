"""
Start the simulator, the controller, robot_state_publisher and rviz2 for one robot.

    ros2 launch mobile_robot_kinematics simulation.launch.py drive:=mecanum rviz:=true

``ros2 launch mobile_robot_kinematics simulation.launch.py --show-args`` lists the arguments;
what starts with which parameters is decided by ``mobile_robot_kinematics.ros.launch_plan``.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare
from mobile_robot_kinematics.ros.launch_nodes import launch_nodes
from mobile_robot_kinematics.ros.launch_plan import ARGUMENTS, PACKAGE, plan


def generate_launch_description():
    """Declare every argument (with its default and description), then start the nodes."""
    params_file = PathJoinSubstitution([FindPackageShare(PACKAGE), 'config', 'simulation.yaml'])
    arguments = [DeclareLaunchArgument(name, default_value=params_file if default is None
                                       else default, description=description)
                 for name, default, description in ARGUMENTS]
    return LaunchDescription(arguments + [OpaqueFunction(function=launch_nodes,
                                                         args=[ARGUMENTS, plan])])
