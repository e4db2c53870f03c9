"""
The floor of a lock-step tick: a bare round trip, one nav_msgs/Odometry out, one Twist back.

``python bench_floor.py ping|echo EXECUTOR COUNT NAMESPACE`` are the two processes of the floor;
``round_trip(executor, count, processes)`` runs them (or both nodes in this process, on one
executor) and returns the seconds per round trip. The lock-step lap (section 7) and the test
kit (section 7b) are measured beside it, alternately, in the same run and on the same executor.
"""

import json
import os
import statistics
import subprocess
import sys
import time

from common import ros_environment


def _nodes(context, namespace):
    """Return (ping, echo): ping sends Odometry and counts Twists back; echo answers each."""
    from geometry_msgs.msg import Twist
    from mobile_robot_kinematics.ros.conversions import make_odometry
    from nav_msgs.msg import Odometry
    from rclpy.node import Node

    class Ping(Node):

        def __init__(self):
            super().__init__('floor_ping', namespace=namespace, context=context)
            self.pub = self.create_publisher(Odometry, 'odom', 10)
            self.msg = make_odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), None, 'odom', 'base_link')
            self.create_subscription(Twist, 'cmd_vel', self.on_twist, 10)
            self.answers = 0
            self.running = False  # while warming up, an answer is counted, not answered

        def send(self):
            self.msg.header.stamp.nanosec = self.answers
            self.pub.publish(self.msg)

        def on_twist(self, msg):
            self.answers += 1
            if self.running:
                self.send()

    class Echo(Node):

        def __init__(self):
            super().__init__('floor_echo', namespace=namespace, context=context)
            self.pub = self.create_publisher(Twist, 'cmd_vel', 10)
            self.create_subscription(Odometry, 'odom', self.on_odom, 10)

        def on_odom(self, msg):
            self.pub.publish(Twist())

    return Ping, Echo


def _run(executor, ping, count, timeout=60.0):
    """Wait for the match, send the first Odometry, spin until ``count`` answers: wall s each."""
    deadline = time.monotonic() + timeout
    while ping.pub.get_subscription_count() < 1 or ping.count_publishers('cmd_vel') < 1:
        executor.spin_once(timeout_sec=0.01)
        if time.monotonic() > deadline:
            raise RuntimeError('the floor: the echo never appeared')
    while ping.answers == 0 and time.monotonic() < deadline:  # discovery done on both sides
        ping.send()
        quiet = time.monotonic() + 0.1
        while ping.answers == 0 and time.monotonic() < quiet:
            executor.spin_once(timeout_sec=0.01)
    quiet = time.monotonic() + 0.2  # the answers to every warm-up message are in: one in flight
    while time.monotonic() < quiet:
        executor.spin_once(timeout_sec=0.01)
    ping.answers, ping.running = 0, True
    start = time.perf_counter()
    ping.send()
    while ping.answers < count and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    return (time.perf_counter() - start) / count


def child(role, executor_name, count, namespace):
    """One process of the two-process floor; ping prints its seconds per round trip."""
    import rclpy
    from mobile_robot_kinematics.ros.node_main import make_executor
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context)
    ping_class, echo_class = _nodes(context, namespace)
    node = ping_class() if role == 'ping' else echo_class()
    executor = make_executor(executor_name, context=context)
    executor.add_node(node)
    if role == 'ping':
        print(json.dumps({'round_trip': _run(executor, node, count)}), flush=True)
    else:
        while context.ok():
            executor.spin_once(timeout_sec=0.1)


def round_trip(executor_name, count=1000, processes=True):
    """Return the seconds per bare round trip: two processes, or two nodes on one executor."""
    namespace = f'/floor_{os.getpid()}_{time.monotonic_ns() % 100000}'
    if processes:
        here = os.path.abspath(__file__)
        env = ros_environment()
        echo = subprocess.Popen([sys.executable, here, 'echo', executor_name, str(count),
                                 namespace], env=env)
        try:
            out = subprocess.run([sys.executable, here, 'ping', executor_name, str(count),
                                  namespace], env=env, capture_output=True, text=True,
                                 timeout=120, check=True).stdout
        finally:
            echo.terminate()
            echo.wait(timeout=20)
        return json.loads(out.strip().splitlines()[-1])['round_trip']
    import rclpy
    from mobile_robot_kinematics.ros.node_main import make_executor
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context)
    ping_class, echo_class = _nodes(context, namespace)
    ping, echo = ping_class(), echo_class()
    executor = make_executor(executor_name, context=context)
    executor.add_node(ping)
    executor.add_node(echo)
    try:
        return _run(executor, ping, count)
    finally:
        executor.shutdown()
        ping.destroy_node()
        echo.destroy_node()
        context.try_shutdown()


def alternate_with_floor(measure, executor_name, processes, repeats=3, count=1000):
    """Return (median candidate s per tick, median floor s per round trip), alternated."""
    candidate, floor = [], []
    for _ in range(repeats):
        floor.append(round_trip(executor_name, count, processes))
        candidate.append(measure())
    return statistics.median(candidate), statistics.median(floor)


if __name__ == '__main__':
    child(sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4])
