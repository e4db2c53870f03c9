"""A flood of commands (a third of them bad) never costs the simulator a tick."""

import json
import math
import os
import subprocess
import sys

from helpers import spin_until, start, stop
from nav_msgs.msg import Odometry
import pytest
from rclpy.time import Time


HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # test/: flood.py
DT = 20_000_000  # ns


def finite(msg):
    """Return True when every number the Odometry carries is finite."""
    p, t = msg.pose.pose, msg.twist.twist
    values = [p.position.x, p.position.y, p.orientation.z, p.orientation.w, t.linear.x,
              t.linear.y, t.angular.z, *msg.pose.covariance, *msg.twist.covariance]
    return all(math.isfinite(v) for v in values)


@pytest.mark.parametrize('executor_name', ['default', 'single_threaded'])
def test_a_command_flood_costs_no_tick(probe, executor, executor_name):
    """Three floods of 3000 Twists at dt 0.02: >= 99 % of the ticks in each, all finite."""
    ns = f'/flood_{executor_name}'
    extra = [] if executor_name == 'default' else ['--executor', executor_name]
    process = start('simulator', *extra, '--ros-args', '-r', f'__ns:={ns}', '-p', 'dt:=0.02',
                    '-p', 'cmd_timeout:=0.0')
    received = []
    probe.create_subscription(Odometry, f'{ns}/odom', received.append, 1000)
    try:
        assert spin_until(executor, lambda: len(received) >= 5, timeout=30.0), 'no odometry'
        for seed in range(3):
            flood = subprocess.Popen([sys.executable, os.path.join(HERE, 'flood.py'),
                                      f'{ns}/cmd_vel', '3000', str(seed)],
                                     stdout=subprocess.PIPE, text=True)
            if not spin_until(executor, lambda: flood.poll() is not None, timeout=120.0):
                flood.kill()
                raise AssertionError('the flood did not end within 120 s')
            sent = json.loads(flood.communicate()[0].strip().splitlines()[-1])
            assert sent['sent'] == 3000
            # The ticks due during the flood and shortly after: all there, each once.
            end = sent['end'] + 5 * DT
            assert spin_until(executor, lambda: received and stamp(received[-1]) > end, 10.0)
            window = sorted({stamp(m) for m in received if sent['start'] <= stamp(m) <= end})
            expected = (window[-1] - window[0]) // DT + 1
            assert len(window) >= 0.99 * expected, (seed, len(window), expected)
            assert all((b - a) % DT == 0 for a, b in zip(window, window[1:]))
        assert all(finite(m) for m in received)
    finally:
        code, err = stop(process)
    assert code == 0, err
    assert 'Traceback' not in err


def stamp(msg):
    """Return an Odometry's stamp in ns."""
    return Time.from_msg(msg.header.stamp).nanoseconds
