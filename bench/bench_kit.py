"""
Benchmark 7b-7d: the pytest kit, a lock-step tick and a 1000-robot tick, beside the code before.

7b: a user package outside the repository (a temporary folder) holds a typical rclpy node:
typed nav_msgs/Odometry in, geometry_msgs/Twist out, five parameters read with get_parameter in
its callback. The kit ticks one robot at dt 0.1 for 60 simulated seconds with it. The floor is
the same user node answering a bare Odometry publisher on one executor (so the floor holds the
node's own work). The floor, today's kit and the kit before issue 27 (``baseline/previous.py``,
under another package name) share one process, each on its own Context and namespace, and run
in alternated blocks of ticks: from one process to the next here the same code ran up to 2x
slower, within one process all three meet the same heap and CPU. 7c: a lock-step figure8 lap
(both nodes in one process), both codes in one process, whole laps alternated. 7d: one tick of
a 1000-robot simulator (``tick``, nothing subscribed), both codes in one process, blocks
alternated.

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


class _Floor:
    """The floor of 7b: the user's node answering a bare Odometry publisher, in ``namespace``."""

    def __init__(self, executor_name, namespace):
        from geometry_msgs.msg import Twist
        from mobile_robot_kinematics.ros.node_main import make_executor
        from nav_msgs.msg import Odometry
        import rclpy
        self.context = _context()
        self.nodes = [rclpy.create_node('bare_odometry', context=self.context,
                                        namespace=namespace),
                      _follower()(context=self.context, namespace=namespace)]
        bare, user = self.nodes
        pub = bare.create_publisher(Odometry, 'odom', 10)
        msg, self.answers = Odometry(), []
        msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
        msg.pose.pose.orientation.w = 1.0

        def on_twist(twist):
            self.answers.append(1)
            msg.header.stamp.nanosec = len(self.answers)
            pub.publish(msg)
        bare.create_subscription(Twist, 'cmd_vel', on_twist, 10)
        self.executor = make_executor(executor_name, context=self.context)
        for node in self.nodes:
            self.executor.add_node(node)
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 1 or user.pub.get_subscription_count() < 1:
            self.executor.spin_once(timeout_sec=0.01)
            assert time.monotonic() < deadline, 'the floor never matched'
        pub.publish(msg)
        self.run(10)

    def run(self, ticks):
        """Answer ``ticks`` round trips."""
        count = len(self.answers)
        while len(self.answers) < count + ticks:
            self.executor.spin_once(timeout_sec=0.1)

    def close(self):
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        self.context.try_shutdown()


class _Kit:
    """One robot at dt 0.1 and the user's node in a SimWorld of ``testing`` (either code)."""

    def __init__(self, testing, executor_name, namespace):
        self.context = _context()
        self.world = testing.SimWorld(self.context, executor_name)
        self.world.add_robot(namespace, dt=0.1)
        self.world.add_node(_follower(), namespace=namespace)
        self.world.advance(1.0)

    def run(self, ticks):
        """Tick ``ticks`` times."""
        self.world.advance(ticks * 0.1)

    def close(self):
        self.world.close()
        self.context.try_shutdown()


def kit_pair(executor_name, block=50, rounds=12):
    """
    Return {floor, now, before}: seconds per tick, medians of alternated blocks in this process.

    ``block`` ticks of each in turn, ``rounds`` times (two more first, to warm up): 600 ticks,
    60 simulated seconds of each code, as the issue times them.
    """
    import importlib
    before = importlib.import_module(os.environ['MRK_BEFORE_NAME'] + '.testing')
    from mobile_robot_kinematics import testing
    subjects = {'floor': _Floor(executor_name, 'floor'),
                'now': _Kit(testing, executor_name, 'now'),
                'before': _Kit(before, executor_name, 'before')}
    times = {key: [] for key in subjects}
    try:
        for round_ in range(rounds + 2):
            for key, subject in subjects.items():
                start = time.perf_counter()
                subject.run(block)
                if round_ >= 2:
                    times[key].append((time.perf_counter() - start) / block)
        return {key: statistics.median(values) for key, values in times.items()}
    finally:
        for subject in subjects.values():
            subject.close()


def lockstep_pair(executor_name, rounds=6):
    """
    Return (now, before): seconds per tick of a lock-step figure8 lap, both codes here.

    Whole laps (1000 ticks, both nodes on one executor) alternate between the two codes, each
    lap on a fresh Context in a domain of its code's own, ``rounds`` laps of each after one to
    warm up; medians.
    """
    from bench_clock import one_process_lap, TICKS as LAP_TICKS
    base = int(os.environ.get('ROS_DOMAIN_ID', '0'))
    packages = ('mobile_robot_kinematics', os.environ['MRK_BEFORE_NAME'])
    times = ([], [])
    for round_ in range(rounds + 1):
        for k, package in enumerate(packages):
            wall = one_process_lap(executor_name, package, (base + 1 + k) % 100)[0]
            if round_ >= 1:
                times[k].append(wall / LAP_TICKS)
    return statistics.median(times[0]), statistics.median(times[1])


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


MODES = {'lockstep_pair': lockstep_pair, 'fleet_pair': fleet_pair, 'kit_pair': kit_pair}


def kit_rows(repeats=3):
    """
    7b: the kit's tick with a user node from outside, beside the floor and the code before.

    Each executor in ``repeats`` processes (``kit_pair``); the ratios are the medians of the
    processes' own ratios, the times the medians of their times.
    """
    rows = []
    for executor_name in ('single_threaded', 'events'):
        runs = _pairs('kit_pair', executor_name, repeats)
        now, old, floor = (statistics.median(run[key] for run in runs)
                           for key in ('now', 'before', 'floor'))
        ratio = {key: statistics.median(run[a] / run[b] for run in runs)
                 for key, a, b in (('now/old', 'now', 'before'), ('now/floor', 'now', 'floor'),
                                   ('old/floor', 'before', 'floor'))}
        rows.append(['kit tick, a user node from outside the package (the three in one '
                     f'process, alternated blocks; median of {repeats} processes)',
                     executor_name, f'{1e3 * now:.3f}', f'{1e3 * old:.3f}',
                     f'**{ratio["now/old"]:.2f}**', f'{1e3 * floor:.3f}',
                     f'**{ratio["now/floor"]:.2f}**', f'{ratio["old/floor"]:.2f}'])
    return table(['what', 'executor', 'per tick [ms]', 'before issue 27 [ms]', 'now / before',
                  'floor [ms]', 'now / floor', 'before / floor'], rows)


def _pairs(mode, executor_name, repeats):
    """
    Run MODE (both codes in one process) in ``repeats`` processes; return their results.

    The code before is the renamed package of ``baseline.previous``, the user's node a module
    in a folder outside the repository; both go on the processes' path.
    """
    from baseline.previous import extract
    results = []
    with tempfile.TemporaryDirectory() as user, tempfile.TemporaryDirectory() as before:
        with open(os.path.join(user, 'follower.py'), 'w') as stream:
            stream.write(USER_NODE)
        extract(before, name='mrk_before')
        env = ros_environment()
        env['MRK_USER_PACKAGE'], env['MRK_BEFORE_NAME'] = user, 'mrk_before'
        env['PYTHONPATH'] = before + os.pathsep + env.get('PYTHONPATH', '')
        for _ in range(repeats):
            out = subprocess.run([sys.executable, os.path.abspath(__file__), 'measure', mode,
                                  executor_name], env=env, capture_output=True, text=True,
                                 timeout=600)
            if out.returncode:
                raise RuntimeError(f'{mode} {executor_name}: {out.stderr[-2000:]}')
            results.append(json.loads(out.stdout.strip().splitlines()[-1]))
            print(f'  {mode} {executor_name} {results[-1]}', file=sys.stderr)
    return results


def world_rows(repeats=3):
    """
    7c/7d: a lock-step tick and a 1000-robot tick, beside the code before.

    Both codes in one process (the code before renamed), alternated: whole laps for the
    lock-step tick, blocks of ticks for the 1000 robots. From one process to the next here the
    same code ran 3.6 or 11.6 ms a tick, steady within one. Ratios: medians of the processes'.
    """
    cases = [(f'lock-step lap tick, one process (both codes in one process, alternated laps; '
              f'median of {repeats} processes)', 'lockstep_pair', name)
             for name in ('single_threaded', 'events')]
    cases.append(('one tick of 1000 robots (tick(), no subscriber; CPU; both codes in one '
                  f'process, alternated blocks; median of {repeats} processes)', 'fleet_pair',
                  'events'))
    rows = []
    for what, mode, executor_name in cases:
        pairs = _pairs(mode, executor_name, repeats)
        now, old = (statistics.median(p[k] for p in pairs) for k in (0, 1))
        ratio = statistics.median(p[0] / p[1] for p in pairs)
        rows.append([what, executor_name, f'{1e3 * now:.3f}', f'{1e3 * old:.3f}',
                     f'**{ratio:.2f}**'])
    return table(['what', 'executor', 'per tick [ms]', 'before issue 27 [ms]', 'now / before'],
                 rows)


if __name__ == '__main__':
    if sys.argv[1:2] == ['measure']:
        print(json.dumps(MODES[sys.argv[2]](sys.argv[3])))
    else:
        print(kit_rows())
        print(world_rows())
