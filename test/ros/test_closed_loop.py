"""
SimulatorNode and ControllerNode in one executor: the closed loop.

One lap runs in real time on the nodes' timers; the rest run in lock-step (the simulator owns
the clock, the controller answers each odometry), the same loop many times faster.
"""

import math
import time

from mobile_robot_kinematics.core.tracker import State
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
from mobile_robot_kinematics.ros.controller_node import ControllerNode
from mobile_robot_kinematics.ros.conversions import make_path, odometry_to_state
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import Odometry, Path
import numpy as np
import pytest
from rclpy.time import Time


FIG8 = AnalyticTrajectory('figure8', size=1.0, period=20.0)
FIG8_START = list(FIG8.sample(0.0)[0])


LOCKSTEP = {'publish_clock': True, 'lockstep': True}
ANSWERING = {'use_sim_time': True, 'trigger': 'odometry'}


def close_loop(make_node, probe, executor, seconds=None, start=FIG8_START, holonomic=True,
               real_time=False, **controller):
    """Run both nodes until the controller finishes (or ``seconds`` of the trajectory)."""
    sim = make_node(SimulatorNode, dt=0.02, initial_pose=[float(c) for c in start],
                    integration_method='exact', holonomic=holonomic,
                    **({} if real_time else LOCKSTEP))
    params = {'dt': 0.02, 'trajectory': 'figure8', 'size': 1.0, 'period': 20.0,
              'holonomic': holonomic, **({} if real_time else ANSWERING)}
    params.update(controller)
    ctl = make_node(ControllerNode, **params)
    odom = []
    probe.create_subscription(Odometry, 'odom', odom.append, 2000)

    def done():
        if ctl.tracker.state is State.FINISHED:
            return True
        started = ctl.start_time is not None and odom
        return bool(seconds and started and Time.from_msg(odom[-1].header.stamp).nanoseconds
                    - ctl.start_time >= seconds * 1e9)
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and not done():
        executor.spin_once(timeout_sec=0.05)
    return sim, ctl, odom


def errors_over_time(ctl, odom, trajectory):
    """Return (tau, position error) of recorded odometry against the trajectory."""
    tau, error = [], []
    for msg in odom:
        stamp = Time.from_msg(msg.header.stamp).nanoseconds
        if ctl.start_time is None or stamp < ctl.start_time:
            continue
        eta, _ = odometry_to_state(msg)
        t = (stamp - ctl.start_time) * 1e-9
        eta_d, _ = trajectory.sample(t)
        tau.append(t)
        error.append(math.hypot(eta[0] - eta_d[0], eta[1] - eta_d[1]))
    return np.array(tau), np.array(error)


def test_figure8_on_trajectory_rms_under_1cm(make_node, probe, executor):
    """figure8, 1 m, 20 s, dt 0.02 on both timers, in real time: lap RMS error < 1 cm."""
    _, ctl, _ = close_loop(make_node, probe, executor, real_time=True)
    assert ctl.tracker.state is State.FINISHED
    summary = ctl.tracker.summaries[-1]
    assert summary['duration'] == pytest.approx(20.0, abs=0.05)
    assert summary['samples'] > 900
    assert summary['rms'] < 0.01
    assert summary['final'] < 0.01


def test_offset_start_decays_exponentially(make_node, probe, executor):
    """0.5 m and 90 degrees off: the error decays as exp(-k t), under 1 cm after 5 / k s."""
    k = 1.0
    start = (FIG8_START[0], FIG8_START[1] - 0.5, FIG8_START[2] + math.pi / 2)
    _, ctl, odom = close_loop(make_node, probe, executor, seconds=6.5, start=start,
                              gains=[k, k, k])
    tau, error = errors_over_time(ctl, odom, FIG8)
    assert error[0] == pytest.approx(0.5, abs=0.02)
    for t in (1.0, 2.0, 3.0):
        i = np.searchsorted(tau, t)
        assert error[i] == pytest.approx(0.5 * math.exp(-k * t), rel=0.25, abs=0.005)
    assert error[np.searchsorted(tau, 5.0 / k):].max() < 0.01


def test_zero_gains_keep_the_start_error(make_node, probe, executor):
    """Pure feedforward (the lecture's open loop): a 0.3 m start offset stays."""
    start = (FIG8_START[0] + 0.3, FIG8_START[1], FIG8_START[2])
    _, ctl, odom = close_loop(make_node, probe, executor, seconds=5.0, start=start,
                              gains=[0.0, 0.0, 0.0])
    tau, error = errors_over_time(ctl, odom, FIG8)
    late = error[tau > 2.0]
    assert late.size > 50
    np.testing.assert_allclose(late, 0.3, atol=0.01)


def test_differential_drive_lookahead_law(make_node, probe, executor):
    """A differential drive on both: the lookahead law tracks the figure8 < 1 cm RMS, v = 0."""
    sim, ctl, odom = close_loop(make_node, probe, executor, holonomic=False)
    assert ctl.tracker.state is State.FINISHED
    assert ctl.tracker.summaries[-1]['rms'] < 0.01
    assert all(msg.twist.twist.linear.y == 0.0 for msg in odom)


def test_csv_trajectory_tracked(make_node, probe, executor, tmp_path):
    """A sampled t,x,y,psi file (a circle) is tracked to within a few millimetres."""
    circle = AnalyticTrajectory('circle', size=0.5, period=8.0)
    t = np.linspace(0.0, 8.0, 161)
    eta, _ = circle.sample(t)
    path = tmp_path / 'circle.csv'
    path.write_text('t,x,y,psi\n' + '\n'.join(
        ','.join(repr(float(v)) for v in (a, *row)) for a, row in zip(t, eta)))
    _, ctl, _ = close_loop(make_node, probe, executor, start=list(eta[0]),
                           trajectory_file=str(path))
    assert ctl.tracker.state is State.FINISHED
    assert ctl.tracker.summaries[-1]['rms'] < 0.01


def test_path_topic_tracked(make_node, probe, executor):
    """A nav_msgs/Path with zero stamps (as RViz tools send) is tracked at path_speed."""
    sim = make_node(SimulatorNode, dt=0.02, integration_method='exact', **LOCKSTEP)
    ctl = make_node(ControllerNode, dt=0.02, trajectory='line', size=1e-3, period=1e3,
                    path_speed=0.3, **ANSWERING)
    pub = probe.create_publisher(Path, '/controller/path', 10)
    corners = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 0.5, 0.0]])
    dense = np.concatenate([np.linspace(a, b, 20, endpoint=False)
                            for a, b in zip(corners, corners[1:])] + [corners[-1:]])
    deadline = time.monotonic() + 5.0
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    pub.publish(make_path(dense, Time().to_msg(), 'odom'))
    deadline = time.monotonic() + 5.0
    while ctl.tracker.trajectory.duration != pytest.approx(5.0) and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    assert ctl.tracker.trajectory.duration == pytest.approx(1.5 / 0.3)
    deadline = time.monotonic() + 15.0
    while ctl.tracker.state is not State.FINISHED and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    assert ctl.tracker.state is State.FINISHED
    assert ctl.tracker.summaries[-1]['rms'] < 0.02
    assert math.hypot(sim.eta[0] - 0.0, sim.eta[1] - 0.5) < 0.02
