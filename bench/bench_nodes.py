"""
Benchmarks 3, 5 (CPU) and 6: the nodes' tick rate, jitter, CPU and memory beside a bare node.

Each measurement runs in a fresh child process (``python bench/bench_nodes.py child ...``) that
spins one executor for a fixed time and reports JSON; the parent alternates the node under test
with the floor: a bare rclpy node whose timer builds and publishes an Odometry and nothing else.
"""

import argparse
import json
import os
import subprocess
import sys

from common import percentile, ros_environment, spin_measured, table


def _rss_mb():
    with open('/proc/self/status') as stream:
        for line in stream:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return float('nan')


def child(kind, dt, duration, executor_name, count):
    """Run ``count`` nodes of ``kind`` for ``duration`` s; print a JSON line of figures."""
    import rclpy
    from mobile_robot_kinematics.ros.controller_node import ControllerNode
    from mobile_robot_kinematics.ros.conversions import make_odometry
    from mobile_robot_kinematics.ros.node_common import executable_path
    from mobile_robot_kinematics.ros.node_main import make_executor
    from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
    from nav_msgs.msg import Odometry
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    rclpy.init()
    ticks = [[] for _ in range(count)]
    processes = []

    class Bare(Node):
        """The floor: a timer that builds and publishes an Odometry, nothing else."""

        def __init__(self, index):
            super().__init__('bare', namespace=f'/b{index}')
            self.pub = self.create_publisher(Odometry, 'odom', 10)
            self.index = index
            self.create_timer(dt, self.on_timer)

        def on_timer(self):
            now = self.get_clock().now()
            ticks[self.index].append(now.nanoseconds)
            self.pub.publish(make_odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), now.to_msg(),
                                           'odom', 'base_link'))

    def record_ticks(node, series, stamp):
        """Append stamp() to series after each run of the node's timers (rclpy's Timer API)."""
        for timer in node.timers:
            def wrapped(inner=timer.callback):
                inner()
                series.append(stamp())
            timer.callback = wrapped

    nodes = []
    params = [Parameter('dt', value=dt), Parameter('cmd_timeout', value=0.0)]
    for i in range(count):
        if kind == 'bare':
            nodes.append(Bare(i))
        elif kind == 'simulator':
            node = SimulatorNode(namespace=f'/s{i}', parameter_overrides=params)
            record_ticks(node, ticks[i], lambda node=node: node.plant.time_ns or 0)
            nodes.append(node)
        else:
            node = ControllerNode(namespace=f'/c{i}', parameter_overrides=[
                Parameter('dt', value=dt), Parameter('loop', value=True),
                Parameter('odom_timeout', value=5.0)])
            record_ticks(node, ticks[i], lambda node=node: node.get_clock().now().nanoseconds)
            nodes.append(node)
            processes.append(subprocess.Popen(
                [executable_path('simulator'), '--ros-args', '-r', f'__ns:=/c{i}',
                 '-p', f'dt:={dt!r}'], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    executor = make_executor(executor_name)
    for node in nodes:
        executor.add_node(node)
    cpu, wall = spin_measured(executor, 3.0 if kind == 'controller' else 0.5, duration,
                              lambda: [series.clear() for series in ticks])
    jitter = []
    achieved = 0
    for series in ticks:
        achieved += len(series)
        jitter += [abs((b - a) * 1e-9 - dt) for a, b in zip(series, series[1:])]
    print(json.dumps({
        'kind': kind, 'dt': dt, 'executor': executor_name, 'count': count,
        'achieved': achieved, 'expected': count * wall / dt,
        'jitter_p50_ms': 1e3 * percentile(jitter, 50),
        'jitter_p99_ms': 1e3 * percentile(jitter, 99),
        'jitter_max_ms': 1e3 * max(jitter) if jitter else float('nan'),
        'cpu_percent': 100.0 * cpu, 'rss_mb': _rss_mb()}))
    for process in processes:
        process.terminate()
        process.wait()
    executor.shutdown()
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown()


def measure(kind, dt, duration, executor='single_threaded', count=1):
    """Run one child and return its figures."""
    done = subprocess.run(
        [sys.executable, os.path.abspath(__file__), 'child', kind, repr(dt), repr(duration),
         executor, str(count)], capture_output=True, text=True, env=ros_environment(),
        timeout=duration + 60)
    if done.returncode != 0:
        raise RuntimeError(f'benchmark child {kind} failed: {done.stderr[-2000:]}')
    return json.loads(done.stdout.strip().splitlines()[-1])


def node_rows(duration, dts=(0.1, 0.01, 0.001), executors=('single_threaded', 'events')):
    """Benchmark 3: simulator vs bare node, for each dt and executor, run alternately."""
    rows = []
    for dt in dts:
        for executor in executors:
            sim = measure('simulator', dt, duration, executor)
            bare = measure('bare', dt, duration, executor)
            for label, r in (('simulator', sim), ('bare node', bare)):
                rows.append([f'{dt:g}', executor, label,
                             f"{r['achieved']} / {r['expected']:.0f}",
                             f"{r['jitter_p50_ms']:.3f} / {r['jitter_p99_ms']:.3f} / "
                             f"{r['jitter_max_ms']:.2f}", f"{r['cpu_percent']:.1f}",
                             f"{r['rss_mb']:.0f}",
                             f"**{sim['cpu_percent'] / bare['cpu_percent']:.2f}**"
                             if label == 'simulator' else ''])
            print(f"  dt={dt:g} {executor}: simulator cpu {sim['cpu_percent']:.1f}% vs bare "
                  f"{bare['cpu_percent']:.1f}%, ticks {sim['achieved']}/{sim['expected']:.0f}, "
                  f"p99 jitter {sim['jitter_p99_ms']:.2f} ms", file=sys.stderr)
    return table(['dt [s]', 'executor', 'node', 'ticks achieved / expected',
                  'jitter p50 / p99 / max [ms]', 'CPU [% of a core]', 'RSS [MB]',
                  'CPU ratio to bare'], rows)


def controller_rows(duration, dt=0.01):
    """Benchmark 5 (CPU): the controller at dt = 0.01 beside the bare floor."""
    rows = []
    for executor in ('single_threaded', 'events'):
        ctl = measure('controller', dt, duration, executor)
        bare = measure('bare', dt, duration, executor)
        for label, r in (('controller', ctl), ('bare node', bare)):
            per_tick = r['cpu_percent'] / 100.0 * dt * 1e6
            rows.append([label, executor, f"{r['achieved']} / {r['expected']:.0f}",
                         f"{r['cpu_percent']:.1f}", f'{per_tick:.0f}',
                         f"{r['jitter_p99_ms']:.3f}",
                         f"**{ctl['cpu_percent'] / bare['cpu_percent']:.2f}**"
                         if label == 'controller' else ''])
        print(f"  controller ({executor}) cpu {ctl['cpu_percent']:.1f}% vs bare "
              f"{bare['cpu_percent']:.1f}%", file=sys.stderr)
    return table(['node (dt = 0.01 s)', 'executor', 'ticks achieved / expected',
                  'CPU [% of a core]', 'CPU per tick [us]', 'jitter p99 [ms]',
                  'CPU ratio to bare'], rows)


def scale_rows(duration, counts=(1, 10, 50), dt=0.02):
    """Benchmark 6: N namespaced simulators in one process at dt = 0.02."""
    rows = []
    for count in counts:
        r = measure('simulator', dt, duration, count=count)
        lost = max(0.0, 1.0 - r['achieved'] / r['expected'])
        rows.append([count, f"{r['achieved']} / {r['expected']:.0f}", f'{100 * lost:.1f}',
                     f"{r['cpu_percent']:.1f}", f"{r['jitter_p99_ms']:.2f}", f"{r['rss_mb']:.0f}"])
        print(f"  {count} simulators: cpu {r['cpu_percent']:.1f}%, lost {100 * lost:.1f}%",
              file=sys.stderr)
    return table(['simulators', 'ticks achieved / expected', 'ticks lost [%]',
                  'CPU [% of a core]', 'jitter p99 [ms]', 'RSS [MB]'], rows)


if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] == 'child':
        _, _, kind, dt, duration, executor, count = sys.argv
        child(kind, float(dt), float(duration), executor, int(count))
    else:
        parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
        parser.add_argument('--duration', type=float, default=5.0, help='seconds per run')
        args = parser.parse_args()
        print(node_rows(args.duration))
        print()
        print(controller_rows(args.duration))
        print()
        print(scale_rows(args.duration))
