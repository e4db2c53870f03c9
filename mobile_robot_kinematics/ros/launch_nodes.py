"""
What the launch files share: a plan's node entries made launch_ros Nodes (only launch imports it).

Each launch file declares its plan's ``ARGUMENTS`` and hands ``launch_nodes`` to an
``OpaqueFunction``; the plans themselves (``launch_plan``, ``loopback_plan``,
``multirobot_plan``) stay plain data, testable without launch.
"""

from mobile_robot_kinematics.ros.launch_plan import PACKAGE


def as_parameters(entries):
    """Keep strings (the URDF, paths) strings: launch_ros would read them as YAML."""
    from launch_ros.parameter_descriptions import ParameterValue
    return [{key: ParameterValue(value, value_type=str) if isinstance(value, str) else value
             for key, value in entry.items()} if isinstance(entry, dict) else entry
            for entry in entries]


def launch_nodes(context, arguments, plan):
    """Return the launch_ros Nodes of ``plan(values, share)`` for the arguments' values."""
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node
    from launch_ros.substitutions import FindPackageShare
    values = {name: LaunchConfiguration(name).perform(context) for name, _, _ in arguments}
    share = FindPackageShare(PACKAGE).perform(context)
    return [Node(**dict(entry, parameters=as_parameters(entry['parameters'])))
            for entry in plan(values, share)]
