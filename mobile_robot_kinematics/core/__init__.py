"""
The ROS-free core: the kinematic model, its integrators, the plant and the tracker (numpy only).

Nothing here imports rclpy, opens a file, logs, sleeps or reads a clock: times come in as
arguments (integer nanoseconds for the plant, the tracker and the clock rules), text and arrays
come in read by the caller (``mobile_robot_kinematics.resources``), and what happened goes out
as ``Event`` values. The ROS side (``mobile_robot_kinematics.ros``) adapts these to messages.
"""

from mobile_robot_kinematics.core.control import (
    body_error, lookahead_command, pose_error, rate_limit, saturate, tracking_command)
from mobile_robot_kinematics.core.events import ClockEvent, Event, PlantEvent, TrackerEvent
from mobile_robot_kinematics.core.integrators import (
    euler_step, exact_step, increments, METHODS, ramp_increments, rk4_step, step_function,
    twist_jacobian)
from mobile_robot_kinematics.core.kinematics import (
    body_to_world, jacobian, jacobian_inv, world_to_body, wrap_angle)
from mobile_robot_kinematics.core.offline import closed_loop, Run
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.realism import Realism
from mobile_robot_kinematics.core.robot_description import urdf
from mobile_robot_kinematics.core.sim_clock import SimulatedClock
from mobile_robot_kinematics.core.simulation import (
    inverse_kinematics, simulate, simulate_loop, SimulationResult)
from mobile_robot_kinematics.core.tracker import Output, State, Tracker, TrackerConfig
from mobile_robot_kinematics.core.trajectories import (
    AnalyticTrajectory, SampledTrajectory, Trajectory, trajectory_from_csv)
from mobile_robot_kinematics.core.wheels import (
    differential, make_drive, mecanum, omni, skid_steer, WheelConfiguration)

__all__ = [
    'AnalyticTrajectory', 'body_error', 'body_to_world', 'ClockEvent', 'closed_loop',
    'differential', 'euler_step', 'Event', 'exact_step', 'increments', 'inverse_kinematics',
    'jacobian', 'jacobian_inv', 'lookahead_command', 'make_drive',
    'mecanum', 'METHODS', 'omni', 'Output', 'Plant', 'PlantConfig', 'PlantEvent', 'pose_error',
    'ramp_increments', 'rate_limit', 'Realism', 'rk4_step', 'Run', 'SampledTrajectory', 'saturate',
    'simulate', 'simulate_loop', 'SimulatedClock', 'SimulationResult', 'skid_steer', 'State',
    'step_function', 'Tracker', 'TrackerConfig', 'TrackerEvent', 'tracking_command', 'Trajectory',
    'trajectory_from_csv', 'twist_jacobian', 'urdf', 'WheelConfiguration', 'world_to_body',
    'wrap_angle',
]
