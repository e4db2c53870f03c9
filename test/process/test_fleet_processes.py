"""One fleet split over two simulator processes, driven by one controller process, over DDS."""

from helpers import spin_until, start, stop
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
from nav_msgs.msg import Odometry
import numpy as np


COUNT, HALF, COLUMNS = 6, 3, 3
NAMESPACE = ['--ros-args', '-r', '__ns:=/fleet']
FLEET = ['-p', f'formation_columns:={COLUMNS}', '-p', 'formation_spacing:=2.0', '-p',
         'dt:=0.02']
FIGURE8 = AnalyticTrajectory('figure8', 0.3, 4.0)


def test_two_simulators_and_one_controller_track_every_robot(probe, executor):
    """robot_0..2 in one simulator, robot_3..5 in another, one controller for all six."""
    paths = {i: [] for i in range(COUNT)}
    for i in range(COUNT):
        probe.create_subscription(
            Odometry, f'/fleet/robot_{i}/odom',
            lambda msg, i=i: paths[i].append((msg.pose.pose.position.x,
                                              msg.pose.pose.position.y)), 1000)
    processes = [
        start('simulator', *NAMESPACE, '-r', '__node:=simulator_a', *FLEET,
              '-p', f'robot_count:={HALF}', '-p', 'integration_method:=exact'),
        start('simulator', *NAMESPACE, '-r', '__node:=simulator_b', *FLEET,
              '-p', f'robot_count:={HALF}', '-p', f'robot_offset:={HALF}',
              '-p', 'integration_method:=exact'),
    ]
    try:
        assert spin_until(executor, lambda: all(paths.values()), timeout=30.0)
        processes.append(start('controller', *NAMESPACE, *FLEET, '-p', f'robot_count:={COUNT}',
                               '-p', 'size:=0.3', '-p', 'period:=4.0',
                               # DDS may match one of the six odom subscriptions seconds late
                               # on a busy machine: a robot not heard in odom_timeout starts
                               # late (lost, then joins), off its curve
                               '-p', 'odom_timeout:=6.0'))
        starts = {i: paths[i][-1] for i in paths}
        assert spin_until(executor, lambda: all(
            len(paths[i]) > 200 and np.hypot(*np.subtract(paths[i][-1], starts[i])) > 0.1
            for i in paths), timeout=30.0), {i: paths[i][-1] for i in paths}
        counts = {i: len(paths[i]) for i in paths}
        assert spin_until(executor, lambda: all(len(paths[i]) > counts[i] + 250 for i in paths),
                          timeout=30.0)  # 5 s more: the 4 s lap is over
    finally:
        results = [stop(process) for process in reversed(processes)]
    controller_code, controller_log = results[0]
    assert [code for code, _ in results] == [0, 0, 0], results
    assert 'finished: 6 robots' in controller_log, controller_log
    assert '6 of 6 within goal_tolerance' in controller_log, controller_log
    curve, _ = FIGURE8.sample(np.linspace(0.0, 4.0, 4001))
    for i in range(COUNT):
        start_pose = np.array([2.0 * (i % COLUMNS), 2.0 * (i // COLUMNS)])
        assert np.allclose(paths[i][0], start_pose), (i, paths[i][0])
        shifted = curve[:, :2] - curve[0, :2] + start_pose
        path = np.array(paths[i])
        distance = np.min(np.hypot(path[:, None, 0] - shifted[None, :, 0],
                                   path[:, None, 1] - shifted[None, :, 1]), axis=1)
        assert distance.max() < 0.01, (i, distance.max())  # every robot on its own figure8
        assert np.ptp(path[:, 0]) > 0.5  # and around it: the figure8 is 0.6 m wide


def test_a_fleet_in_lock_step(probe, executor):
    """A lock-step simulator of 4 robots and a controller answering odometry: a whole lap."""
    laps = []
    probe.create_subscription(Odometry, '/lockfleet/robot_3/odom',
                              lambda msg: laps.append(msg.header.stamp.sec), 1000)
    namespace = ['--ros-args', '-r', '__ns:=/lockfleet', '-p', 'robot_count:=4', '-p',
                 'dt:=0.02', '-p', 'formation_spacing:=3.0']
    processes = [start('simulator', *namespace, '-p', 'publish_clock:=true', '-p',
                       'lockstep:=true', '-p', 'integration_method:=exact'),
                 start('controller', *namespace, '-p', 'use_sim_time:=true', '-p',
                       'trigger:=odometry', '-p', 'size:=0.5', '-p', 'period:=4.0')]
    try:
        # 100 s is clock_start: 4 s of lap and more in lock-step, far faster than real time.
        assert spin_until(executor, lambda: laps and laps[-1] >= 106, timeout=60.0), laps[-1:]
    finally:
        results = [stop(process) for process in reversed(processes)]
    assert [code for code, _ in results] == [0, 0], results
    summary = next(line for line in results[0][1].splitlines() if 'finished: 4 robots' in line)
    assert '4 of 4 within goal_tolerance' in summary, summary
    assert float(summary.split('RMS ')[1].split(' mm')[0]) < 0.5, summary  # no late commands
