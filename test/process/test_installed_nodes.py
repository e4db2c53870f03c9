"""The installed node executables, run as `ros2 run` would run them, as separate processes."""

import random
import signal
import time

from geometry_msgs.msg import Twist, Vector3
from helpers import call, spin_until, start, stop
from nav_msgs.msg import Odometry
import pytest
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter
from rclpy.time import Time
from sim_client import Client, STATE
from simulation_interfaces import msg as sim_msg


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_installed_simulator_answers_and_exits_cleanly(probe, executor, sig):
    """The simulator process publishes odometry, obeys cmd_vel, and exits 0 on a signal."""
    process = start('simulator', '--ros-args', '-r', '__ns:=/proc_robot', '-p', 'dt:=0.05',
                    '-p', 'cmd_timeout:=0.0')
    try:
        odom = []
        probe.create_subscription(Odometry, '/proc_robot/odom', odom.append, 10)
        cmd = probe.create_publisher(Twist, '/proc_robot/cmd_vel', 10)
        assert spin_until(executor, lambda: len(odom) >= 3, timeout=30.0), 'no odometry'
        assert odom[-1].header.frame_id == 'odom'

        def moving():
            cmd.publish(Twist(linear=Vector3(x=0.5)))
            return odom[-1].twist.twist.linear.x == 0.5 and odom[-1].pose.pose.position.x > 0
        assert spin_until(executor, moving, timeout=10.0)
    finally:
        code, err = stop(process, sig)
    assert code == 0, err
    assert 'Traceback' not in err


@pytest.mark.parametrize('executable', ['simulator', 'controller'])
def test_installed_node_bad_parameter_exits_2_with_one_line(executable):
    """A bad start-up parameter: exit 2, one line naming it, no traceback."""
    process = start(executable, '--ros-args', '-p', 'dt:=-1.0')
    _, err = process.communicate(timeout=30)
    assert process.returncode == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines == [f"{executable}: parameter 'dt': must be in 0.0001 .. 10 (got -1)"], err


def test_installed_simulator_empty_list_exits_2():
    """An empty list has no type in rclpy: one line naming the parameter, exit code 2."""
    process = start('simulator', '--ros-args', '-p', 'initial_pose:=[]')
    _, err = process.communicate(timeout=30)
    assert process.returncode == 2, err
    assert err.strip() == ("simulator: parameter 'initial_pose': has no value (an empty list "
                           'has no type; expected a list of numbers such as [1.0, 2.0])'), err


@pytest.mark.parametrize('args,words', [
    (['-p', 'world:=/nowhere/room.yaml'], "parameter 'world': /nowhere/room.yaml: cannot be read"),
    (['-p', 'world:=package://mobile_robot_kinematics/worlds/room.yaml', '-p', 'robot_count:=4',
      '-p', 'formation_spacing:=2.5', '-p', 'formation_columns:=4'],
     "parameter 'world': robot 'robot_2': x=5.000 y=0.000 is in a wall of 'room'"),
])
def test_installed_simulator_bad_world_exits_2_with_one_line(args, words):
    """A world that cannot load, or a launched robot in a wall: one line, exit code 2."""
    process = start('simulator', '--ros-args', *args)
    _, err = process.communicate(timeout=30)
    lines = [line for line in err.splitlines() if line.strip()]
    assert process.returncode == 2 and len(lines) == 1 and words in lines[0], err


def test_installed_simulator_unknown_argument_exits_2():
    """A stray argument outside --ros-args is named; exit code 2."""
    process = start('simulator', '--speed', 'fast')
    _, err = process.communicate(timeout=30)
    assert process.returncode == 2
    assert err.strip().startswith("simulator: unknown argument '--speed'")


@pytest.mark.parametrize('executor_name', ['single_threaded', 'events'])
def test_installed_simulator_on_each_executor(probe, executor, executor_name):
    """--executor events too: odometry at its rate, parameters answered, SIGINT exit 0."""
    ns = f'/exec_{executor_name}'
    process = start('simulator', '--executor', executor_name, '--ros-args', '-r',
                    f'__ns:={ns}', '-p', 'dt:=0.02')
    try:
        odom = []
        probe.create_subscription(Odometry, f'{ns}/odom', odom.append, 100)
        assert spin_until(executor, lambda: len(odom) >= 5, timeout=30.0), 'no odometry'
        first = len(odom)
        assert spin_until(executor, lambda: len(odom) - first >= 50, timeout=30.0)
        stamps = [Time.from_msg(m.header.stamp).nanoseconds for m in odom[first - 1:]]
        # Every tick on the timer's grid, each once: 50 Hz, whatever the scheduling jitter.
        assert {b - a for a, b in zip(stamps, stamps[1:])} == {20_000_000}
        got = call(probe, executor, f'{ns}/simulator/get_parameters', GetParameters,
                   GetParameters.Request(names=['dt']), resend=2.0)
        assert got.values[0].double_value == 0.02
        request = SetParameters.Request(parameters=[
            Parameter('max_linear_speed', value=0.5).to_parameter_msg()])
        assert call(probe, executor, f'{ns}/simulator/set_parameters', SetParameters,
                    request, resend=2.0).results[0].successful  # the same value twice: harmless
    finally:
        code, err = stop(process)
    assert code == 0, err
    assert 'Traceback' not in err


@pytest.mark.parametrize('executor_name', ['single_threaded', 'events'])
def test_installed_controller_on_each_executor(probe, executor, executor_name):
    """The controller answers its parameter service on either executor and exits 0."""
    ns = f'/ctl_{executor_name}'
    process = start('controller', '--executor', executor_name, '--ros-args', '-r',
                    f'__ns:={ns}')
    try:
        got = call(probe, executor, f'{ns}/controller/get_parameters', GetParameters,
                   GetParameters.Request(names=['trajectory']), resend=2.0)
        assert got.values[0].string_value == 'figure8'
    finally:
        code, err = stop(process)
    assert code == 0, err
    assert 'Traceback' not in err


@pytest.mark.parametrize('executable', ['simulator', 'controller'])
def test_two_signals_at_random_moments_exit_0(probe, executor, executable):
    """Two SIGINTs (or SIGINT then SIGTERM) a few ms apart, as under ros2 launch: exit 0."""
    rng = random.Random(11)
    for trial in range(3):
        ns = f'/twice_{executable}_{trial}'
        process = start(executable, '--ros-args', '-r', f'__ns:={ns}', '-p', 'dt:=0.01')
        topic = f'{ns}/odom' if executable == 'simulator' else f'{ns}/controller/desired_path'
        assert spin_until(executor, lambda: probe.count_publishers(topic) > 0, timeout=30.0)
        time.sleep(rng.uniform(0.0, 0.5))
        process.send_signal(signal.SIGINT)
        time.sleep(rng.uniform(0.0, 0.02))
        second = signal.SIGTERM if trial == 2 else signal.SIGINT
        try:
            process.send_signal(second)
        except ProcessLookupError:
            pass  # already gone
        _, err = process.communicate(timeout=20)
        assert process.returncode == 0, err
        assert 'Traceback' not in err and 'KeyboardInterrupt' not in err, err


def test_installed_simulator_quits_on_request(probe, executor):
    """The installed simulator: spawn through the service, then QUITTING is a clean exit 0."""
    process = start('simulator', '--ros-args', '-p', 'publish_clock:=true')
    try:
        client = Client(probe, executor)
        assert client.spawn('visitor', pose=(1.0, 2.0, 0.0)).result.result == \
            sim_msg.Result.RESULT_OK
        assert client.entities() == ['robot', 'visitor']
        state = client.entity_state('visitor').state
        assert (state.pose.position.x, state.pose.position.y) == (1.0, 2.0)
        assert client.set_state(STATE.STATE_QUITTING).result == sim_msg.Result.RESULT_OK
        code = process.wait(timeout=20)
        assert code == 0, process.stderr.read()
    finally:
        if process.poll() is None:
            stop(process)
