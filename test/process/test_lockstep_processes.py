"""Lock-step across processes: the same numbers every run, and the faults it survives."""

import signal

from helpers import spin_for, spin_until, start, stop
from mobile_robot_kinematics.core.tracker import State
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
from mobile_robot_kinematics.ros.controller_node import ControllerNode
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Log
from rclpy.time import Time


START = 100 * 10 ** 9
FIG8_START = [float(c) for c in AnalyticTrajectory('figure8', 1.0, 20.0).sample(0.0)[0]]
SIMULATOR = ['-p', 'dt:=0.02', '-p', 'publish_clock:=true', '-p', 'lockstep:=true',
             '-p', 'integration_method:=exact', '-p',
             'initial_pose:=[' + ', '.join(repr(c) for c in FIG8_START) + ']']
CONTROLLER = ['-p', 'dt:=0.02', '-p', 'use_sim_time:=true', '-p', 'trigger:=odometry']


def record_lap(probe, executor, namespace):
    """Run simulator and controller processes in lock-step for one lap; return the odometry."""
    odom = {}

    def on_odom(msg):
        pose, twist = msg.pose.pose, msg.twist.twist
        odom[Time.from_msg(msg.header.stamp).nanoseconds] = (
            pose.position.x, pose.position.y, pose.orientation.z, pose.orientation.w,
            twist.linear.x, twist.linear.y, twist.angular.z)
    sub = probe.create_subscription(Odometry, f'{namespace}/odom', on_odom, 2000)
    remap = ['--ros-args', '-r', f'__ns:={namespace}']
    processes = [start('simulator', *remap, *SIMULATOR)]
    try:
        # The clock stands at clock_start until the controller answers: record from there.
        assert spin_until(executor, lambda: START in odom, timeout=30.0)
        processes.append(start('controller', *remap, *CONTROLLER))
        end = START + int(20.5e9)
        assert spin_until(executor, lambda: odom and max(odom) >= end, timeout=60.0), \
            f'no lap: last stamp {max(odom, default=None)}'
    finally:
        codes = [stop(process) for process in processes]
        probe.destroy_subscription(sub)
    assert [code for code, _ in codes] == [0, 0], codes
    return {stamp: values for stamp, values in odom.items() if stamp <= end}


def test_two_lockstep_runs_publish_bit_identical_odometry(probe, executor):
    """Two lock-step laps of simulator and controller processes: the same stamps and poses."""
    first = record_lap(probe, executor, '/run_a')
    second = record_lap(probe, executor, '/run_b')
    assert min(first) == START and len(first) >= 1025
    assert first == second


def warnings_of(probe, name):
    """Return a list that fills with the warning texts of the node called ``name``."""
    texts = []
    probe.create_subscription(Log, '/rosout', lambda m: texts.append(m.msg)
                              if m.name.endswith(name) and m.level >= 30 else None, 100)
    return texts


def test_controller_killed_and_restarted(make_node, probe, executor):
    """
    Controller killed: lock-step goes on after lockstep_timeout; restarted: lock-step resumes.

    One warning; the robot stops at cmd_timeout of simulated time.
    """
    sim = make_node(SimulatorNode, dt=0.02, publish_clock=True, lockstep=True,
                    lockstep_timeout=0.5, cmd_timeout=0.5, initial_pose=FIG8_START)
    warnings = warnings_of(probe, 'simulator')
    controller = start('controller', '--ros-args', *CONTROLLER)
    try:
        assert spin_until(executor, lambda: (sim.plant.time_ns or 0) > START + 2 * 10 ** 9,
                          timeout=30.0)
        assert sim.zeta != (0.0, 0.0, 0.0)
        controller.send_signal(signal.SIGKILL)
        controller.wait()
        killed_at = sim.plant.time_ns
        assert spin_until(executor, lambda: sim.zeta == (0.0, 0.0, 0.0), timeout=10.0)
        assert sim.timeouts == 1
        # cmd_timeout (0.5 s of sim time) after its last command, a tick or a few before the kill
        assert 0.4e9 <= sim.plant.time_ns - killed_at <= 0.52e9
        free = sim.plant.time_ns  # free-running at speed_factor 1: 25 ticks, no more warnings
        assert spin_until(executor, lambda: sim.plant.time_ns >= free + 25 * 20 * 10 ** 6)
        assert sum('no answer within lockstep_timeout' in w for w in warnings) == 1
        controller = start('controller', '--ros-args', *CONTROLLER)
        assert spin_until(executor, lambda: any('answers are back' in w for w in warnings),
                          timeout=30.0)
        assert spin_until(executor, lambda: sim.zeta != (0.0, 0.0, 0.0), timeout=10.0)
    finally:
        code, err = stop(controller)
    assert 'Traceback' not in err


def test_simulator_killed_and_restarted(make_node, probe, executor):
    """Simulator killed: the controller goes silent, then starts again on the new time base."""
    ctl = make_node(ControllerNode, dt=0.02, use_sim_time=True, trigger='odometry')
    commands = []
    probe.create_subscription(Odometry, 'controller/reference', commands.append, 1000)
    simulator = start('simulator', '--ros-args', *SIMULATOR)
    try:
        assert spin_until(executor, lambda: ctl.tracker.state is State.TRACKING and
                          len(commands) > 150, timeout=30.0)
        first_start = ctl.start_time
        simulator.send_signal(signal.SIGKILL)
        simulator.wait()
        spin_for(executor, 0.3)
        count = len(commands)
        last = Time.from_msg(commands[-1].header.stamp).nanoseconds
        spin_for(executor, 1.0)
        assert len(commands) == count  # its clock stands still: nothing new
        simulator = start('simulator', '--ros-args', *SIMULATOR)
        assert spin_until(executor, lambda: len(commands) > count + 50, timeout=30.0)
        assert ctl.tracker.state is State.TRACKING
        newest = Time.from_msg(commands[-1].header.stamp).nanoseconds
        assert newest < last  # the new time base, from clock_start again
        assert ctl.start_time == first_start  # and, in lock-step, the very same start
    finally:
        code, err = stop(simulator)
    assert code == 0 and 'Traceback' not in err
