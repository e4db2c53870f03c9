"""
Benchmark 8: a fleet in one simulator process beside its floor, and today's way beside both.

Each run is a fresh child process (``python bench/bench_fleet.py child KIND N DT SECONDS``)
spinning an EventsExecutor (the fleet's default executor) and reporting JSON:

- ``fleet``: one SimulatorNode with robot_count N, publish_tf false;
- ``floor``: one bare rclpy node whose timer publishes the same N Odometry messages (made once)
  on N topics per tick: the cost of publishing alone;
- ``nodes``: N SimulatorNodes in one process, today's way.

Ticks lost = expected - achieved timer ticks. In the fleet and nodes runs a probe in the same
process changes the command of a sampled robot every 0.3 s and times the first odometry that
shows it (cmd_vel -> odom latency). The start-up, the closed loop and the TF estimate run the
installed executables as processes.
"""

import json
import os
import re
import statistics
import subprocess
import sys
import time

from common import percentile, ros_environment, spin_measured, table
from mobile_robot_kinematics.ros.node_common import executable_path


def child(kind, count, dt, seconds):
    """Run one measurement and print its JSON line."""
    import rclpy
    from geometry_msgs.msg import Twist, Vector3
    from mobile_robot_kinematics.ros.conversions import make_odometry
    from mobile_robot_kinematics.ros.node_main import make_executor
    from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
    from nav_msgs.msg import Odometry
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    rclpy.init()
    ticks = []
    params = [Parameter('dt', value=dt), Parameter('cmd_timeout', value=0.0),
              Parameter('publish_tf', value=False)]

    class Floor(Node):
        """The floor: one timer publishing the same N Odometry messages on N topics."""

        def __init__(self):
            super().__init__('floor')
            self.pubs = [self.create_publisher(Odometry, f'robot_{i}/odom', 10)
                         for i in range(count)]
            self.msgs = [make_odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), None,
                                       f'robot_{i}/odom', f'robot_{i}/base_link')
                         for i in range(count)]
            self.create_timer(dt, self.on_timer)

        def on_timer(self):
            for pub, msg in zip(self.pubs, self.msgs):
                pub.publish(msg)

    t0 = time.monotonic()
    nodes, sampled = [], None
    if kind == 'floor':
        nodes.append(Floor())
    elif kind == 'fleet':
        nodes.append(SimulatorNode(parameter_overrides=params + [
            Parameter('robot_count', value=count)]))
        sampled = f'/robot_{count // 2}/' if count > 1 else '/'  # one robot: plain names
    else:
        for i in range(count):
            nodes.append(SimulatorNode(namespace=f'/robot_{i}', parameter_overrides=params))
        sampled = f'/robot_{count // 2}/'
    for node in nodes:
        for timer in node.timers:
            def counted(inner=timer.callback):
                inner()
                ticks.append(0)
            timer.callback = counted
    built = time.monotonic() - t0
    executor = make_executor('events')
    for node in nodes:
        executor.add_node(node)
    latencies, pending = [], {}
    if sampled:
        probe = rclpy.create_node('probe')
        cmd = probe.create_publisher(Twist, f'{sampled}cmd_vel', 10)

        def on_odom(msg):
            sent = pending.pop(msg.twist.twist.linear.x, None)
            if sent is not None:
                latencies.append(time.monotonic() - sent)
        probe.create_subscription(Odometry, f'{sampled}odom', on_odom, 10)

        def on_probe_timer(k=[0]):
            k[0] += 1
            u = 0.001 * k[0]
            pending.clear()
            pending[u] = time.monotonic()
            cmd.publish(Twist(linear=Vector3(x=u)))
        # A period prime to dt: the commands fall at every phase of the simulator's tick.
        probe.create_timer(0.2931, on_probe_timer)
        executor.add_node(probe)
    cpu, wall = spin_measured(executor, 1.0, seconds, ticks.clear, step=0.02)
    timers = len(nodes)
    print(json.dumps({
        'kind': kind, 'count': count, 'dt': dt, 'built_s': built, 'cpu_percent': 100 * cpu,
        'achieved': len(ticks), 'expected': timers * wall / dt,
        'latency_p99_ms': 1e3 * percentile(latencies, 99) if latencies else float('nan'),
        'latency_p50_ms': 1e3 * percentile(latencies, 50) if latencies else float('nan'),
        'latency_samples': len(latencies)}))
    executor.shutdown()
    rclpy.try_shutdown()


def measure(kind, count, dt, seconds):
    """Run one child and return its figures."""
    done = subprocess.run(
        [sys.executable, os.path.abspath(__file__), 'child', kind, str(count), repr(dt),
         repr(seconds)], capture_output=True, text=True, env=ros_environment(),
        timeout=seconds + 300)
    if done.returncode != 0:
        raise RuntimeError(f'fleet benchmark child {kind} {count} failed: {done.stderr[-2000:]}')
    return json.loads(done.stdout.strip().splitlines()[-1])


def _lost(r):
    return max(0, round(r['expected']) - r['achieved'])


def floor_rows(seconds=20.0):
    """1000 robots at 10 Hz and 100 at 100 Hz: the fleet beside its floor, alternately."""
    rows = []
    for count, dt in ((1000, 0.1), (100, 0.01)):
        fleet, floor = measure('fleet', count, dt, seconds), measure('floor', count, dt, seconds)
        ratio = fleet['cpu_percent'] / floor['cpu_percent']
        for label, r in (('simulator (fleet)', fleet), ('floor: bare publisher', floor)):
            rows.append([count, f'{1 / dt:g}', label, f"{r['achieved']} / {r['expected']:.0f}",
                         _lost(r), f"{r['cpu_percent']:.1f}",
                         f'**{ratio:.2f}**' if r is fleet else ''])
        print(f'  {count} robots at {1 / dt:g} Hz: fleet {fleet["cpu_percent"]:.1f}% vs floor '
              f'{floor["cpu_percent"]:.1f}% ({ratio:.2f}x), lost {_lost(fleet)}', file=sys.stderr)
    return table(['robots', 'Hz', 'process', 'ticks achieved / expected', 'ticks lost',
                  'CPU [% of a core]', 'CPU ratio to the floor'], rows)


def scaling_rows(seconds=5.0, dt=0.05, counts=(1, 10, 100, 1000), today=(1, 10, 100)):
    """
    N = 1 .. 1000 at 20 Hz: the fleet node, and N simulator nodes in one process.

    1000 simulator nodes in one process take over five minutes to construct on a 2-core
    machine (64 s on a faster one): that row is left out by default.
    """
    rows, today = [], counts if today is None else today
    for count in counts:
        runs = [('one fleet node', measure('fleet', count, dt, seconds))]
        if count in today:
            try:
                runs.append(('N simulator nodes', measure('nodes', count, dt, seconds)))
            except subprocess.TimeoutExpired:  # 1000 nodes in one process on a slow machine
                rows.append([count, 'N simulator nodes', '> 300 (did not finish)', '-', '-',
                             '-', '-', '-'])
        for label, r in runs:
            per_robot_tick = r['cpu_percent'] / 100 * dt / count * 1e6
            rows.append([count, label, f'{r["built_s"]:.2f}', f"{r['cpu_percent']:.1f}",
                         f'{per_robot_tick:.1f}', _lost(r), f"{r['latency_p50_ms']:.1f}",
                         f"{r['latency_p99_ms']:.1f}"])
            print(f'  N={count} {label}: cpu {r["cpu_percent"]:.1f}%, '
                  f'{per_robot_tick:.1f} us per robot-tick, lost {_lost(r)}', file=sys.stderr)
    return table(['N', 'how', 'construct [s]', 'CPU [% of a core]', 'CPU per robot-tick [us]',
                  'ticks lost', 'cmd_vel -> odom p50 [ms]', 'p99 [ms]'], rows)


def startup_rows(count=1000, repeats=3):
    """Wall time from starting the installed simulator to robot_<N-1>'s first odometry."""
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node('startup_probe', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    times = []
    for _ in range(repeats):
        seen = []  # a new subscription per run: nothing of the last process can arrive late
        sub = node.create_subscription(Odometry, f'/robot_{count - 1}/odom', seen.append, 10)
        t0 = time.monotonic()
        process = subprocess.Popen(
            [executable_path('simulator'), '--ros-args', '-p', f'robot_count:={count}', '-p',
             'publish_tf:=false'], env=ros_environment(), stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL)
        while not seen and time.monotonic() < t0 + 60:
            executor.spin_once(timeout_sec=0.01)
        times.append(time.monotonic() - t0 if seen else float('nan'))
        process.terminate()
        process.wait()
        node.destroy_subscription(sub)
    executor.shutdown()
    context.try_shutdown()
    print(f'  start-up of {count} robots: {times}', file=sys.stderr)
    return table(['robots', "start to the last robot's first odometry [s] (each run)",
                  'median [s]'], [[count, ', '.join(f'{t:.2f}' for t in times),
                                  f'{sorted(times)[len(times) // 2]:.2f}']])


def _lap(count, dt, period, busy):
    """One real-time lap of ``count`` robots, with ``busy`` spinning processes beside it."""
    common = ['--ros-args', '-p', f'robot_count:={count}', '-p', f'dt:={dt!r}', '-p',
              'formation_spacing:=3.0']
    load = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(busy)]
    sim = subprocess.Popen([executable_path('simulator'), *common, '-p', 'publish_tf:=false', '-p',
                            'integration_method:=exact'], env=ros_environment(),
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ctl = subprocess.Popen([executable_path('controller'), *common, '-p', f'period:={period!r}'],
                           env=ros_environment(), stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, text=True)
    line, deadline = '', time.monotonic() + period + 90
    try:
        while time.monotonic() < deadline:
            line = ctl.stderr.readline()
            if 'finished:' in line or not line:
                break
    finally:
        for process in (ctl, sim, *load):
            process.terminate()
            process.wait()
    match = re.search(r'RMS ([\d.]+) mm over the fleet, max ([\d.]+) mm, worst (\S+) '
                      r'\(RMS ([\d.]+) mm\); (\d+) of (\d+)', line)
    if not match:
        raise RuntimeError(f'no fleet summary from the controller: {line!r}')
    return match.groups()


def closed_loop_rows(count=100, dt=0.05, period=10.0, repeats=5):
    """100 robots at 20 Hz in real time, quiet and beside a busy loop, alternately: RMS."""
    rows, quiet, loaded = [], [], []
    for k in range(repeats):
        for busy, runs in ((0, quiet), (1, loaded)):
            rms, worst_max, worst, worst_rms, reached, robots = _lap(count, dt, period, busy)
            runs.append(float(rms))
            rows.append([f'{k + 1}', 'one busy loop' if busy else 'quiet', rms, worst_max,
                         f'{worst} ({worst_rms} mm)', f'{reached} of {robots}'])
            print(f'  closed loop {count} robots, busy {busy}: RMS {rms} mm', file=sys.stderr)
    q, b = statistics.median(quiet), statistics.median(loaded)
    rows.append(['median', 'loaded / quiet', f'{q:.3f} / {b:.3f}', '', f'**{b / q:.2f}**', ''])
    return table(['run', 'machine', 'fleet RMS [mm]', 'max [mm]', 'worst robot (its RMS)',
                  'within goal_tolerance'], rows)


def tf_rows(count=1000, repeats=20):
    """Measure what one TFMessage of N transforms per tick would add: build, publish a proxy."""
    import rclpy
    from geometry_msgs.msg import Pose, PoseArray
    from mobile_robot_kinematics.ros.conversions import make_transform
    from rclpy.context import Context
    from rclpy.time import Time
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node('tf_cost', context=context)
    sink = []
    node.create_subscription(PoseArray, 'tf_proxy', sink.append, 10)
    pub = node.create_publisher(PoseArray, 'tf_proxy', 10)
    stamp = Time(nanoseconds=1).to_msg()
    names = [(f'r{i}/odom', f'r{i}/base_link') for i in range(count)]
    build, publish = [], []
    proxy = PoseArray(poses=[Pose() for _ in range(count)])
    for _ in range(repeats):
        t0 = time.perf_counter()
        [make_transform((1.0, 2.0, 0.3), stamp, *frames) for frames in names]
        build.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        pub.publish(proxy)
        publish.append(time.perf_counter() - t0)
    node.destroy_node()
    context.try_shutdown()
    b, p = 1e3 * sorted(build)[repeats // 2], 1e3 * sorted(publish)[repeats // 2]
    return table(['per tick, N = 1000', 'median [ms]', 'at 10 Hz [% of a core]'],
                 [['build 1000 TransformStamped (make_transform)', f'{b:.2f}', f'{b:.1f}'],
                  ['publish one message of 1000 poses (PoseArray: the proxy for one TFMessage)',
                   f'{p:.2f}', f'{p:.1f}']])


def fleet_rows():
    """All of benchmark 8, as Markdown."""
    parts = [
        ('8a. 1000 robots at 10 Hz and 100 at 100 Hz for 20 s, beside the floor', floor_rows),
        ('8b. Scaling at 20 Hz (5 s per run)', scaling_rows),
        ('8c. Start-up of 1000 robots (the installed simulator as a process)', startup_rows),
        ('8d. Closed loop: 100 robots at 20 Hz (10 s laps), quiet and beside one busy loop',
         closed_loop_rows),
        ('8e. What TF would add for 1000 robots (tf2_ros is not on these machines)', tf_rows),
    ]
    text = []
    for title, run in parts:
        print(f' {title} ...', file=sys.stderr)
        text += [f'### {title}', '', run(), '']
    return '\n'.join(text)


if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] == 'child':
        _, _, kind, count, dt, seconds = sys.argv
        child(kind, int(count), float(dt), float(seconds))
    else:
        print(fleet_rows())
