"""The installed node executables, run as `ros2 run` would run them, as separate processes."""

import signal
import subprocess

from conftest import installed, REPO, spin_until
from geometry_msgs.msg import Twist, Vector3
from nav_msgs.msg import Odometry
import pytest


def start(executable, *ros_args):
    """Start an installed executable after sourcing the workspace, as a ros2 run terminal."""
    command = f'source install/setup.bash && exec {installed(executable)} ' + ' '.join(ros_args)
    return subprocess.Popen(['bash', '-c', command], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def stop(process, sig=signal.SIGINT, timeout=20.0):
    """Send ``sig``, wait, and return (exit code, stderr)."""
    process.send_signal(sig)
    try:
        _, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        _, err = process.communicate()
        pytest.fail(f'process did not exit on {sig!r}: {err}')
    return process.returncode, err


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
    assert lines == [f"{executable}: parameter 'dt': Parameter dt out of range "
                     'Min: 0.0001, Max: 10.0, value: -1.0'], err


def test_installed_simulator_unknown_argument_exits_2():
    """A stray argument outside --ros-args is named; exit code 2."""
    process = start('simulator', '--speed', 'fast')
    _, err = process.communicate(timeout=30)
    assert process.returncode == 2
    assert err.strip().startswith("simulator: unknown argument '--speed'")
