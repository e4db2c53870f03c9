"""
Benchmark 4: command-to-odometry latency of the installed simulator, beside a transport floor.

A probe in this process publishes Twist changes at random times and timestamps them; the
latency is until the first Odometry whose twist shows the new command. The floor, measured in
the same run, is an echo process that answers each Twist with an Odometry at once.
"""

import os
import random
import subprocess
import sys
import time

from common import percentile, ros_environment, table


def echo():
    """Answer every cmd_vel with an Odometry carrying it (the transport floor)."""
    import rclpy
    from geometry_msgs.msg import Twist
    from mobile_robot_kinematics.ros.conversions import make_odometry, twist_to_zeta
    from nav_msgs.msg import Odometry
    rclpy.init()
    node = rclpy.create_node('echo')
    pub = node.create_publisher(Odometry, 'odom', 10)
    node.create_subscription(Twist, 'cmd_vel', lambda msg: pub.publish(make_odometry(
        (0.0, 0.0, 0.0), twist_to_zeta(msg), node.get_clock().now().to_msg(), 'odom',
        'base_link')), 10)
    try:
        rclpy.spin(node)
    except Exception:  # noqa: B902  (Ctrl-C or external shutdown ends the floor process)
        pass
    rclpy.try_shutdown()


def measure(command, samples, gap):
    """Start ``command``, send ``samples`` command changes ``gap`` s apart; return latencies."""
    import rclpy
    from geometry_msgs.msg import Twist, Vector3
    from nav_msgs.msg import Odometry
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    process = subprocess.Popen(command, env=ros_environment(), stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node('latency_probe', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    pending = {}
    latencies = []

    def on_odom(msg):
        sent = pending.pop(msg.twist.twist.linear.x, None)
        if sent is not None:
            latencies.append(time.monotonic() - sent)
    node.create_subscription(Odometry, 'odom', on_odom, 100)
    pub = node.create_publisher(Twist, 'cmd_vel', 10)
    rng = random.Random(5)
    try:
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        for k in range(samples + 3):
            value = round(0.1 + 0.001 * k, 6)
            next_at = time.monotonic() + rng.uniform(*gap)
            while time.monotonic() < next_at:
                executor.spin_once(timeout_sec=max(0.0, min(0.005, next_at - time.monotonic())))
            pending.clear()
            pending[value] = time.monotonic()
            pub.publish(Twist(linear=Vector3(x=value)))
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
    finally:
        process.terminate()
        process.wait(timeout=10)
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    return latencies[3:]


def latency_rows(samples=60):
    """Latency p50 / p99 at dt = 0.01 and 0.1, beside the echo floor."""
    from mobile_robot_kinematics.ros.node_common import executable_path
    floor = measure([sys.executable, os.path.abspath(__file__), 'echo'], samples, (0.02, 0.05))
    rows = [['echo (floor)', '-', len(floor), f'{1e3 * percentile(floor, 50):.2f}',
             f'{1e3 * percentile(floor, 99):.2f}', '-', '-']]
    for dt, gap in ((0.01, (0.03, 0.08)), (0.1, (0.15, 0.35))):
        lat = measure([executable_path('simulator'), '--ros-args', '-p', f'dt:={dt!r}',
                       '-p', 'cmd_timeout:=0.0'], samples if dt < 0.05 else samples // 2, gap)
        p99 = percentile(lat, 99)
        rows.append(['simulator', f'{dt:g}', len(lat), f'{1e3 * percentile(lat, 50):.2f}',
                     f'{1e3 * p99:.2f}', f'{1e3 * (dt + 0.002):.1f}',
                     'yes' if p99 <= dt + 0.002 else '**no**'])
        print(f'  latency dt={dt:g}: p50 {1e3 * percentile(lat, 50):.2f} ms, p99 '
              f'{1e3 * p99:.2f} ms', file=sys.stderr)
    return table(['node', 'dt [s]', 'samples', 'p50 [ms]', 'p99 [ms]', 'target p99 <= dt + 2 ms',
                  'met'], rows)


if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] == 'echo':
        echo()
    else:
        print(latency_rows())
