"""
Start the simulator, the controller, robot_state_publisher and rviz2 for one robot.

    ros2 launch mobile_robot_kinematics simulation.launch.py drive:=mecanum rviz:=true

``ros2 launch mobile_robot_kinematics simulation.launch.py --show-args`` lists the arguments;
what starts with which parameters is decided by ``mobile_robot_kinematics.ros.launch_plan``.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare
from mobile_robot_kinematics.ros.launch_plan import ARGUMENTS, PACKAGE, plan


def _as_parameters(entries):
    """Keep strings (the URDF above all) strings: launch_ros would read them as YAML."""
    return [{key: ParameterValue(value, value_type=str) if isinstance(value, str) else value
             for key, value in entry.items()} if isinstance(entry, dict) else entry
            for entry in entries]


def _nodes(context):
    values = {name: LaunchConfiguration(name).perform(context) for name, _, _ in ARGUMENTS}
    share = FindPackageShare(PACKAGE).perform(context)
    return [Node(**dict(entry, parameters=_as_parameters(entry['parameters'])))
            for entry in plan(values, share)]


def generate_launch_description():
    """Declare every argument (with its default and description), then start the nodes."""
    params_file = PathJoinSubstitution([FindPackageShare(PACKAGE), 'config', 'simulation.yaml'])
    arguments = [DeclareLaunchArgument(name, default_value=params_file if default is None
                                       else default, description=description)
                 for name, default, description in ARGUMENTS]
    return LaunchDescription(arguments + [OpaqueFunction(function=_nodes)])
