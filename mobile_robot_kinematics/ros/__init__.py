"""
The ROS 2 side: the simulator and controller nodes, and what only nodes need.

Adapters around the core: parameters (``Spec`` rows) -> frozen configs -> core objects ->
messages (``conversions`` is the one module that knows both messages and arrays).
"""

from mobile_robot_kinematics.ros.controller_node import ControllerNode
from mobile_robot_kinematics.ros.node_common import executable_path, scoped
from mobile_robot_kinematics.ros.node_main import make_executor, run
from mobile_robot_kinematics.ros.parameters import ParameterError
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode

__all__ = ['ControllerNode', 'executable_path', 'make_executor', 'ParameterError', 'run',
           'scoped', 'SimulatorNode']
