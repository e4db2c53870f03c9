"""
Benchmark 7b-7d: the pytest kit, a lock-step tick and a 1000-robot tick, beside the code before.

7b: a user package outside the repository (a temporary folder) holds a typical rclpy node:
typed nav_msgs/Odometry in, geometry_msgs/Twist out, five parameters read with get_parameter in
its callback. The kit ticks one robot at dt 0.1 for 60 simulated seconds with it. The floor is
the same user node (use_sim_time) answering a bare publisher of one /clock and one Odometry a
round trip (so the floor holds the node's own work). The kit and the floor each run alone in a
process of their own, as a user's test runs, the processes alternated. 7c-7e beside the code
before issue 35 (``baseline/previous.py``, under another package name): 7c a lock-step
figure8 lap (both nodes in one process), whole laps alternated; 7d one tick of a 1000-robot
simulator (``tick``, nothing subscribed), blocks alternated; 7e the same robots scanning in the
warehouse every tick.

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
    """
    The floor of 7b: the user's node (use_sim_time) answering a bare publisher, in ``namespace``.

    Each round trip the bare node sends one /clock and one Odometry, 0.1 s of simulated time
    on; the user's node answers with its Twist: the kit's work, less the kit.
    """

    def __init__(self, executor_name, namespace):
        from geometry_msgs.msg import Twist
        from mobile_robot_kinematics.ros.node_main import make_executor
        from nav_msgs.msg import Odometry
        import rclpy
        from rclpy.parameter import Parameter
        from rosgraph_msgs.msg import Clock
        self.context = _context()
        self.nodes = [rclpy.create_node('bare_odometry', context=self.context,
                                        namespace=namespace),
                      _follower()(context=self.context, namespace=namespace,
                                  parameter_overrides=[Parameter('use_sim_time', value=True)])]
        bare, user = self.nodes
        pub = bare.create_publisher(Odometry, 'odom', 10)
        clock_pub, clock = bare.create_publisher(Clock, '/clock', 10), Clock()
        msg, self.answers = Odometry(), []
        msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
        msg.pose.pose.orientation.w = 1.0

        def on_twist(twist):
            self.answers.append(1)
            t_ns = 100 * 10 ** 9 + len(self.answers) * 10 ** 8
            clock.clock.sec = msg.header.stamp.sec = t_ns // 10 ** 9
            clock.clock.nanosec = msg.header.stamp.nanosec = t_ns % 10 ** 9
            clock_pub.publish(clock)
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


def _alone(make, block=50, rounds=12):
    """Return the median seconds per tick of ``rounds`` blocks of ``make()``, two to warm up."""
    subject, times = make(), []
    try:
        for round_ in range(rounds + 2):
            start = time.perf_counter()
            subject.run(block)
            if round_ >= 2:
                times.append((time.perf_counter() - start) / block)
        return statistics.median(times)
    finally:
        subject.close()


def kit_alone(executor_name):
    """Return seconds per tick of today's kit, alone in this process (as a user's test runs)."""
    from mobile_robot_kinematics import testing
    return _alone(lambda: _Kit(testing, executor_name, 'kit'))


def floor_alone(executor_name):
    """Return seconds per round trip of the floor, alone in this process."""
    return _alone(lambda: _Floor(executor_name, 'floor'))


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


def _tick_pair(values, dt, block, rounds):
    """
    Return (now, before): CPU seconds per tick of a simulator of ``values``, both codes here.

    The code before is the renamed package of ``baseline.previous`` (MRK_BEFORE_NAME on the
    path); blocks of ``block`` ticks of ``dt`` alternate between the two nodes, so that both run
    on the same heap and CPU state (from one process to the next here the same code ran 3.6 or
    11.6 ms a tick). Medians of ``rounds`` blocks each, after two to warm up.
    """
    import importlib
    from rclpy.parameter import Parameter
    before = importlib.import_module(os.environ['MRK_BEFORE_NAME'] + '.ros.simulator_node')
    from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
    context = _context()
    params = [Parameter(name, value=value) for name, value in values.items()]
    params.append(Parameter('use_sim_time', value=True))
    nodes = [SimulatorNode(context=context, parameter_overrides=params, namespace='now'),
             before.SimulatorNode(context=context, parameter_overrides=params,
                                  namespace='before')]
    try:
        t, dt_ns = 100 * 10 ** 9, int(round(dt * 1e9))
        for node in nodes:
            node.set_clock(t)
        times = ([], [])
        for round_ in range(rounds + 2):
            t += block * dt_ns
            for k, node in enumerate(nodes):
                start = time.process_time()
                for i in range(block):
                    node.tick(t + i * dt_ns)
                if round_ >= 2:
                    times[k].append((time.process_time() - start) / block)
        return statistics.median(times[0]), statistics.median(times[1])
    finally:
        for node in nodes:
            node.destroy_node()
        context.try_shutdown()


def fleet_pair(executor_name, robots=1000):
    """Return (now, before): CPU seconds per tick of 1000 robots, both codes in this process."""
    return _tick_pair({'robot_count': robots, 'dt': 0.02}, 0.02, block=20, rounds=15)


def scan_pair(executor_name, robots=1000):
    """
    Return (now, before): CPU seconds per tick of 1000 robots scanning in the warehouse.

    Every tick a scan (scan_publish_dur = dt), walls and the other robots, published with
    nobody subscribed; the robots placed as 12a places them, clear of walls and each other.
    """
    from bench_scan import free_poses
    from mobile_robot_kinematics.resources import load
    world = 'package://mobile_robot_kinematics/worlds/warehouse.yaml'
    poses = free_poses(load(world), robots)
    return _tick_pair({'robot_count': robots, 'dt': 0.1, 'scan_publish_dur': 0.1,
                       'initial_poses': poses.ravel().tolist(), 'world': world}, 0.1,
                      block=10, rounds=12)


MODES = {'lockstep_pair': lockstep_pair, 'fleet_pair': fleet_pair, 'kit_alone': kit_alone,
         'floor_alone': floor_alone, 'scan_pair': scan_pair}


def kit_rows(repeats=9):
    """
    7b: the kit's tick with a user node from outside, beside its floor.

    The kit and the floor each run alone in a process of their own, as a user's test runs
    (a floor sharing a process with other participants is slowed by their DDS threads);
    the two processes alternate, ``repeats`` pairs per executor. The ratio is the median of
    the pairs' ratios, the times the medians of their times.
    """
    rows = []
    for executor_name in ('single_threaded', 'events'):
        kits, floors = [], []
        for _ in range(repeats):
            floors.append(_pairs('floor_alone', executor_name, 1)[0])
            kits.append(_pairs('kit_alone', executor_name, 1)[0])
        ratio = statistics.median(k / f for k, f in zip(kits, floors))
        rows.append(['kit tick, a user node from outside the package (the kit and the floor '
                     f'each alone in a process; {repeats} alternated pairs)', executor_name,
                     f'{1e3 * statistics.median(kits):.3f}',
                     f'{1e3 * statistics.median(floors):.3f}', f'**{ratio:.2f}**'])
    return table(['what', 'executor', 'per tick [ms]', 'floor [ms]', 'kit / floor'], rows)


def _pairs(mode, executor_name, repeats):
    """
    Run MODE in ``repeats`` processes; return their results.

    The code before (main before issue 35) is the renamed package of ``baseline.previous``, the
    user's node a module in a folder outside the repository; both go on the processes' path.
    """
    from baseline.previous import extract, ISSUE_35_COMMIT
    results = []
    with tempfile.TemporaryDirectory() as user, tempfile.TemporaryDirectory() as before:
        with open(os.path.join(user, 'follower.py'), 'w') as stream:
            stream.write(USER_NODE)
        extract(before, name='mrk_before', commit=ISSUE_35_COMMIT)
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
    7c-7e: a lock-step tick, a 1000-robot tick and 1000 robots scanning, beside the code before.

    The code before: main before issue 35. Both codes in one process (the code before renamed,
    with the same built scan kernel), alternated: whole laps for the lock-step tick, blocks of
    ticks for the 1000 robots. From one process to the next here the same code ran 3.6 or 11.6
    ms a tick, steady within one. Ratios: medians of the processes'.
    """
    cases = [(f'lock-step lap tick, one process (both codes in one process, alternated laps; '
              f'median of {repeats} processes)', 'lockstep_pair', name)
             for name in ('single_threaded', 'events')]
    cases.append(('one tick of 1000 robots (tick(), no subscriber; CPU; both codes in one '
                  f'process, alternated blocks; median of {repeats} processes)', 'fleet_pair',
                  'events'))
    cases.append(('one tick of 1000 robots scanning in the warehouse (241 beams each, walls and '
                  'robots, published, no subscriber; CPU; as above)', 'scan_pair', 'events'))
    rows = []
    for what, mode, executor_name in cases:
        pairs = _pairs(mode, executor_name, repeats)
        now, old = (statistics.median(p[k] for p in pairs) for k in (0, 1))
        ratio = statistics.median(p[0] / p[1] for p in pairs)
        rows.append([what, executor_name, f'{1e3 * now:.3f}', f'{1e3 * old:.3f}',
                     f'**{ratio:.2f}**'])
    return table(['what', 'executor', 'per tick [ms]', 'before issue 35 [ms]', 'now / before'],
                 rows)


if __name__ == '__main__':
    if sys.argv[1:2] == ['measure']:
        print(json.dumps(MODES[sys.argv[2]](sys.argv[3])))
    else:
        print(kit_rows())
        print(world_rows())
