"""Wheeled drives in the nodes: wheel_cmd in, joint_states out, W^+ on cmd_vel, closed loop."""

import math
import time

from geometry_msgs.msg import Twist, Vector3
from helpers import publish_until, SimClock, spin_until
from mobile_robot_kinematics.core.tracker import State
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
from mobile_robot_kinematics.core.wheels import mecanum
from mobile_robot_kinematics.ros.controller_node import ControllerNode
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray


MECANUM = {'drive': 'mecanum', 'wheel_radius': 0.05, 'half_length': 0.2, 'half_width': 0.15}


def test_mecanum_wheel_cmd_and_joint_states(make_node, probe, executor):
    """Sideways wheel pattern -> pure v; joint angles are the integral of the wheel speeds."""
    sim = make_node(SimulatorNode, use_sim_time=True, cmd_timeout=0.0, **MECANUM)
    pub = probe.create_publisher(Float64MultiArray, 'wheel_cmd', 10)
    joints = []
    sub = probe.create_subscription(JointState, 'joint_states', joints.append, 10)
    clock = SimClock(probe, executor, [sim])
    clock.advance(10.0)
    omega = [-6.0, 6.0, 6.0, -6.0]
    publish_until(executor, pub, Float64MultiArray(data=omega), lambda: sim.omega == tuple(omega))
    np.testing.assert_allclose(sim.zeta, (0.0, 0.3, 0.0), atol=1e-12)
    assert spin_until(executor, lambda: sub.get_publisher_count() > 0)
    for k in range(1, 21):
        clock.advance(10.0 + 0.1 * k)
    np.testing.assert_allclose(sim.wheel_angles, np.array(omega) * 2.0, atol=1e-12)
    np.testing.assert_allclose(sim.eta, (0.0, 0.6, 0.0), atol=1e-12)
    assert spin_until(executor, lambda: joints and joints[-1].position[0] == pytest.approx(-12.0))
    msg = joints[-1]
    assert msg.name == ['front_left_wheel_joint', 'front_right_wheel_joint',
                        'rear_left_wheel_joint', 'rear_right_wheel_joint']
    assert list(msg.velocity) == omega


def test_bad_wheel_cmd_refused_and_stops(make_node, probe, executor):
    """A wrong length or a NaN: refused, counted, the robot stops."""
    sim = make_node(SimulatorNode, use_sim_time=True, **MECANUM)
    pub = probe.create_publisher(Float64MultiArray, 'wheel_cmd', 10)
    publish_until(executor, pub, Float64MultiArray(data=[1.0] * 4), lambda: sim.zeta[0] > 0)
    for k, bad in enumerate(([1.0, 1.0], [1.0, math.nan, 1.0, 1.0], [])):
        pub.publish(Float64MultiArray(data=bad))
        assert spin_until(executor, lambda: sim.refused_commands == k + 1)
        assert sim.zeta == (0.0, 0.0, 0.0) and sim.omega == (0.0,) * 4
        publish_until(executor, pub, Float64MultiArray(data=[1.0] * 4), lambda: sim.zeta[0] > 0)


def test_cmd_vel_through_w_pinv_and_projection(make_node, probe, executor):
    """A differential drive: cmd_vel -> wheel speeds; sideways is projected away."""
    sim = make_node(SimulatorNode, use_sim_time=True, drive='differential', wheel_radius=0.1,
                    track_width=0.4)
    pub = probe.create_publisher(Twist, 'cmd_vel', 10)
    publish_until(executor, pub, Twist(linear=Vector3(x=0.5, y=0.3), angular=Vector3(z=1.0)),
                  lambda: sim.zeta != (0.0, 0.0, 0.0))
    np.testing.assert_allclose(sim.zeta, (0.5, 0.0, 1.0), atol=1e-12)
    np.testing.assert_allclose(sim.omega, ((0.5 - 0.2) / 0.1, (0.5 + 0.2) / 0.1), atol=1e-12)


def test_wheel_speed_limit_keeps_direction(make_node, probe, executor):
    """max_wheel_speed scales all wheels together: the twist keeps its direction."""
    sim = make_node(SimulatorNode, use_sim_time=True, max_wheel_speed=5.0, **MECANUM)
    pub = probe.create_publisher(Twist, 'cmd_vel', 10)
    publish_until(executor, pub, Twist(linear=Vector3(x=1.0, y=0.5), angular=Vector3(z=0.2)),
                  lambda: sim.zeta != (0.0, 0.0, 0.0))
    assert max(abs(w) for w in sim.omega) == pytest.approx(5.0)
    direction = np.array(sim.zeta) / np.linalg.norm(sim.zeta)
    np.testing.assert_allclose(direction, np.array([1.0, 0.5, 0.2]) / np.linalg.norm(
        [1.0, 0.5, 0.2]), atol=1e-12)


def test_controller_publishes_wheel_cmd(make_node, probe, executor):
    """With a wheeled drive the controller also sends omega = W^+ zeta_cmd."""
    make_node(ControllerNode, dt=0.02, **MECANUM)
    twists, wheels = [], []
    probe.create_subscription(Twist, 'cmd_vel', twists.append, 50)
    probe.create_subscription(Float64MultiArray, 'wheel_cmd', wheels.append, 50)
    odom = probe.create_publisher(Odometry, 'odom', 10)
    drive = mecanum(0.05, 0.2, 0.15)
    deadline = time.monotonic() + 5.0
    # Zero commands come first, while the start_delay runs; then the tracking ones.
    while not any(np.abs(m.data).max() > 0.1 for m in wheels) and time.monotonic() < deadline:
        msg = Odometry()
        msg.header.stamp = probe.get_clock().now().to_msg()
        msg.pose.pose.orientation.w = 1.0
        odom.publish(msg)
        spin_until(executor, lambda: False, timeout=0.02)
    assert len(wheels) >= 5 and len(twists) >= 5
    expected = [drive.to_wheels((t.linear.x, t.linear.y, t.angular.z)) for t in twists]
    for msg in wheels[1:]:  # each wheel command is W^+ of one of the twists sent
        assert any(np.allclose(msg.data, e, atol=1e-9) for e in expected)
    assert any(np.abs(msg.data).max() > 0.1 for msg in wheels)


FIG8 = AnalyticTrajectory('figure8', 1.0, 20.0)


def closed_loop(make_node, context, executor, drive, heading, **geometry):
    """Run one figure8 lap in lock-step, driven and answered by wheel_cmd only (no cmd_vel)."""
    start = [float(c) for c in FIG8.sample(0.0)[0]]
    if heading == 'fixed':
        start[2] = 0.0
    params = dict(drive=drive, **geometry)
    sim = make_node(SimulatorNode, dt=0.02, integration_method='exact', initial_pose=start,
                    publish_clock=True, lockstep=True, **params)
    ctl = ControllerNode(context=context, cli_args=['--ros-args', '-r', 'cmd_vel:=unused'],
                         parameter_overrides=[Parameter(k, value=v) for k, v in dict(
                             dt=0.02, trajectory='figure8', size=1.0, period=20.0,
                             heading=heading, use_sim_time=True, trigger='odometry',
                             **params).items()])
    executor.add_node(ctl)
    deadline = time.monotonic() + 45.0
    while ctl.tracker.state is not State.FINISHED and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return sim, ctl


@pytest.mark.parametrize('drive, geometry', [
    ('mecanum', {'half_length': 0.2, 'half_width': 0.15}),
    ('omni', {'base_radius': 0.2}),
])
def test_holonomic_wheels_track_figure8_with_fixed_heading(
        make_node, context, executor, drive, geometry):
    """Mecanum and omni follow the figure8 holding heading 0: under 1 cm RMS, by wheels only."""
    sim, ctl = closed_loop(make_node, context, executor, drive, 'fixed', **geometry)
    assert ctl.tracker.state is State.FINISHED and ctl.tracker.summaries[-1]['rms'] < 0.01
    assert abs(sim.eta[2]) < 0.01


def test_differential_wheels_track_figure8_by_lookahead(make_node, context, executor):
    """A differential drive follows the figure8 with tangent heading through its wheels."""
    sim, ctl = closed_loop(make_node, context, executor, 'differential', 'tangent',
                           track_width=0.3)
    assert ctl.tracker.state is State.FINISHED and ctl.tracker.summaries[-1]['rms'] < 0.01
