"""
Benchmark 7b-7d: the pytest kit, a lock-step tick and a 1000-robot tick, beside the code before.

7b: a user package outside the repository (a temporary folder) holds a typical rclpy node:
typed nav_msgs/Odometry in, geometry_msgs/Twist out, five parameters read with get_parameter in
its callback. The kit ticks one robot at dt 0.1 for 60 simulated seconds with it. The floor is
the same user node answering a bare Odometry publisher on one executor (so the floor holds the
node's own work). 7c: a lock-step figure8 lap (both nodes in one process). Each is run in a
fresh process, today's code alternated with the code before issue 27 (``baseline/previous.py``)
and with the floor. 7d: one tick of a 1000-robot simulator (``tick``, nothing subscribed), both
codes in one process (the code before under another package name), blocks alternated.

``python bench_kit.py measure MODE EXECUTOR`` is one such process; it prints seconds per tick.
"""

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from common import ros_environment, table

HERE = os.path.dirname(os.path.abspath(__file__))
TICKS = 600  # 60 simulated seconds at dt 0.1
USER_NODE = '''
"""A user's node as users write it: Odometry in, Twist out, its parameters read each time."""

import math

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node

PARAMETERS = (('gain', 1.5), ('speed', 0.3), ('max_turn', 1.0), ('goal_x', 1000.0),
              ('goal_y', 0.5))


class Follower(Node):

    def __init__(self, **kwargs):
        super().__init__('follower', **kwargs)
        for name, value in PARAMETERS:
            self.declare_parameter(name, value)
        self.pub = self.create_publisher(Twist, 'cmd_vel', 10)
        self.create_subscription(Odometry, 'odom', self.on_odom, 10)

    def on_odom(self, msg):
        gain, speed, max_turn, goal_x, goal_y = (
            self.get_parameter(name).value for name, _ in PARAMETERS)
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        psi = 2.0 * math.atan2(q.z, q.w)
        error = math.atan2(goal_y - p.y, goal_x - p.x) - psi
        error = math.atan2(math.sin(error), math.cos(error))
        cmd = Twist()
        cmd.linear.x = speed
        cmd.angular.z = max(-max_turn, min(max_turn, gain * error))
        self.pub.publish(cmd)
'''


def _follower():
    """Return the user's node class, from the package outside the repository."""
    import importlib
    sys.path.insert(0, os.environ['MRK_USER_PACKAGE'])
    return importlib.import_module('follower').Follower


def _context():
    import rclpy
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context)
    return context


def kit_tick(executor_name):
    """Seconds per kit tick: one robot at dt 0.1 and the user's node, 60 simulated seconds."""
    from mobile_robot_kinematics.testing import SimWorld
    context = _context()
    world = SimWorld(context, executor_name)
    try:
        world.add_robot(dt=0.1)
        world.add_node(_follower())
        world.advance(1.0)
        start = time.perf_counter()
        world.advance(TICKS * 0.1)
        return (time.perf_counter() - start) / TICKS
    finally:
        world.close()
        context.try_shutdown()


def floor_tick(executor_name):
    """Seconds per round trip: a bare Odometry publisher and the user's node on one executor."""
    from geometry_msgs.msg import Twist
    from mobile_robot_kinematics.ros.node_main import make_executor
    from nav_msgs.msg import Odometry
    import rclpy
    context = _context()
    bare = rclpy.create_node('bare_odometry', context=context)
    user = _follower()(context=context)
    pub = bare.create_publisher(Odometry, 'odom', 10)
    msg, answers = Odometry(), []
    msg.header.frame_id, msg.child_frame_id, msg.pose.pose.orientation.w = 'odom', 'base_link', 1.0

    def on_twist(twist):
        answers.append(1)
        msg.header.stamp.nanosec = len(answers)
        pub.publish(msg)
    bare.create_subscription(Twist, 'cmd_vel', on_twist, 10)
    executor = make_executor(executor_name, context=context)
    executor.add_node(bare)
    executor.add_node(user)
    try:
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 1 or user.pub.get_subscription_count() < 1:
            executor.spin_once(timeout_sec=0.01)
            assert time.monotonic() < deadline, 'the floor never matched'
        pub.publish(msg)
        while len(answers) < 10:
            executor.spin_once(timeout_sec=0.1)
        count, start = len(answers), time.perf_counter()
        while len(answers) < count + TICKS:
            executor.spin_once(timeout_sec=0.1)
        return (time.perf_counter() - start) / TICKS
    finally:
        executor.shutdown()
        bare.destroy_node()
        user.destroy_node()
        context.try_shutdown()


def lockstep_tick(executor_name):
    """Seconds per tick of a lock-step figure8 lap, both nodes in this process (1000 ticks)."""
    from bench_clock import one_process_lap, TICKS as LAP_TICKS
    return one_process_lap(executor_name)[0] / LAP_TICKS


def fleet_pair(executor_name, robots=1000, block=20, rounds=15):
    """
    Return (now, before): CPU seconds per tick of 1000 robots, both codes in this process.

    The code before is the renamed package of ``baseline.previous`` (MRK_BEFORE_NAME on the
    path); blocks of ``block`` ticks alternate between the two nodes, so that both run on the
    same heap and CPU state (from one process to the next here the same code ran 3.6 or
    11.6 ms a tick). Medians of ``rounds`` blocks each.
    """
    import importlib
    from rclpy.parameter import Parameter
    before = importlib.import_module(os.environ['MRK_BEFORE_NAME'] + '.ros.simulator_node')
    from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
    context = _context()
    params = [Parameter('robot_count', value=robots), Parameter('dt', value=0.02),
              Parameter('use_sim_time', value=True)]
    nodes = [SimulatorNode(context=context, parameter_overrides=params, namespace='now'),
             before.SimulatorNode(context=context, parameter_overrides=params,
                                  namespace='before')]
    try:
        t, dt = 100 * 10 ** 9, 20_000_000
        for node in nodes:
            node.set_clock(t)
        times = ([], [])
        for round_ in range(rounds + 2):  # two rounds to warm up
            t += block * dt
            for k, node in enumerate(nodes):
                start = time.process_time()
                for i in range(block):
                    node.tick(t + i * dt)
                if round_ >= 2:
                    times[k].append((time.process_time() - start) / block)
        return statistics.median(times[0]), statistics.median(times[1])
    finally:
        for node in nodes:
            node.destroy_node()
        context.try_shutdown()


MODES = {'kit': kit_tick, 'floor': floor_tick, 'lockstep': lockstep_tick,
         'fleet_pair': fleet_pair}


def measure(mode, executor_name, package, user_package):
    """Run MODE in a fresh process on ``package`` (a baseline folder, or None: today's)."""
    env = ros_environment()
    env['MRK_USER_PACKAGE'] = user_package
    if package:
        env['PYTHONPATH'] = package + os.pathsep + env.get('PYTHONPATH', '')
    out = subprocess.run([sys.executable, os.path.abspath(__file__), 'measure', mode,
                          executor_name], env=env, capture_output=True, text=True, timeout=300)
    if out.returncode:
        raise RuntimeError(f'{mode} {executor_name}: {out.stderr[-2000:]}')
    return json.loads(out.stdout.strip().splitlines()[-1])


def _rows(cases, repeats, summary=statistics.median):
    """Alternate every case ``repeats`` times; one row per case of ``summary`` (the median)."""
    from baseline.previous import extract
    rows = []
    with tempfile.TemporaryDirectory() as user, tempfile.TemporaryDirectory() as before:
        with open(os.path.join(user, 'follower.py'), 'w') as stream:
            stream.write(USER_NODE)
        extract(before)
        for what, mode, executor_name, with_floor in cases:
            now, old, floor = [], [], []
            for _ in range(repeats):
                if with_floor:
                    floor.append(measure('floor', executor_name, None, user))
                now.append(measure(mode, executor_name, None, user))
                old.append(measure(mode, executor_name, before, user))
            now, old = summary(now), summary(old)
            row = [what, executor_name, f'{1e3 * now:.3f}', f'{1e3 * old:.3f}',
                   f'**{now / old:.2f}**']
            if with_floor:
                floor = statistics.median(floor)
                row += [f'{1e3 * floor:.3f}', f'**{now / floor:.2f}**', f'{old / floor:.2f}']
            else:
                row += ['', '', '']
            rows.append(row)
            print(f'  {row}', file=sys.stderr)
    return table(['what', 'executor', 'per tick [ms]', 'before issue 27 [ms]', 'now / before',
                  'floor [ms]', 'now / floor', 'before / floor'], rows)


def kit_rows(repeats=3):
    """7b: the kit's tick with a user node from outside, beside the floor and the code before."""
    return _rows([('kit tick, a user node from outside the package', 'kit', name, True)
                  for name in ('single_threaded', 'events')], repeats)


def world_rows(repeats=3):
    """
    7c/7d: a lock-step tick and a 1000-robot tick, beside the code before.

    The 1000-robot tick runs both codes in one process (the code before renamed), blocks of
    ticks alternating: from one process to the next here the same code ran 3.6 or 11.6 ms a
    tick, steady within one; in one process both meet the same heap and CPU.
    """
    from baseline.previous import extract
    lockstep = _rows([('lock-step lap tick, one process', 'lockstep', name, False)
                      for name in ('single_threaded', 'events')], repeats)
    pairs = []
    with tempfile.TemporaryDirectory() as before:
        extract(before, name='mrk_before')
        env = ros_environment()
        env['MRK_BEFORE_NAME'] = 'mrk_before'
        env['PYTHONPATH'] = before + os.pathsep + env.get('PYTHONPATH', '')
        for _ in range(repeats):
            out = subprocess.run([sys.executable, os.path.abspath(__file__), 'measure',
                                  'fleet_pair', 'events'], env=env, capture_output=True,
                                 text=True, timeout=600)
            if out.returncode:
                raise RuntimeError(f'fleet_pair: {out.stderr[-2000:]}')
            pairs.append(json.loads(out.stdout.strip().splitlines()[-1]))
            print(f'  fleet pair {pairs[-1]}', file=sys.stderr)
    now, old = (statistics.median(p[k] for p in pairs) for k in (0, 1))
    ratio = statistics.median(p[0] / p[1] for p in pairs)
    row = ('| one tick of 1000 robots (tick(), no subscriber; CPU; both codes in one process, '
           f'alternated blocks; median of {repeats} processes) | events | {1e3 * now:.3f} | '
           f'{1e3 * old:.3f} | **{ratio:.2f}** |  |  |  |')
    return lockstep + '\n' + row


if __name__ == '__main__':
    if sys.argv[1:2] == ['measure']:
        print(json.dumps(MODES[sys.argv[2]](sys.argv[3])))
    else:
        print(kit_rows())
        print(world_rows())
