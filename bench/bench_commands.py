"""
Benchmark 3b: what one command costs the simulator, beside what one tick costs.

In one process: the simulator's own callbacks called directly (no DDS), alternated in rounds,
so the three figures come from the same moments of the machine: a valid Twist, a refused one
(NaN: counted, the warning throttled) and one tick (advance and publish the odometry).
"""

import math
import statistics
import time

from common import table


def command_rows(rounds=15, calls=2000):
    """Return the table of per-call costs (median over rounds), the tick as the baseline."""
    import rclpy
    from geometry_msgs.msg import Twist, Vector3
    from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from rclpy.serialization import serialize_message
    context = Context()
    rclpy.init(context=context)
    node = SimulatorNode(context=context, parameter_overrides=[
        Parameter('dt', value=0.02), Parameter('cmd_timeout', value=0.0)])
    node.set_clock(100_000_000_000)
    valid = serialize_message(Twist(linear=Vector3(x=0.5), angular=Vector3(z=0.2)))
    refused = serialize_message(Twist(linear=Vector3(x=math.nan)))  # the node takes raw CDR
    clock = [100_000_000_000]

    def commands(msg):
        def run():
            for _ in range(calls):
                node._on_cmd_vel(msg)
        return run

    def ticks():
        for _ in range(calls):
            clock[0] += 20_000_000
            node.tick(clock[0])

    cases = {'valid command (Twist)': commands(valid),
             'refused command (NaN, counted, warning throttled)': commands(refused),
             'one tick (advance, publish odom)': ticks}
    times = {name: [] for name in cases}
    for _ in range(rounds):
        for name, run in cases.items():
            start = time.perf_counter()
            run()
            times[name].append((time.perf_counter() - start) / calls)
    node.destroy_node()
    context.try_shutdown()
    tick = statistics.median(times['one tick (advance, publish odom)'])
    rows = [[name, f'{1e6 * statistics.median(t):.1f}',
             f'{statistics.median(t) / tick:.2f}'] for name, t in times.items()]
    return table(['callback (dt 0.02, one robot)', 'us per call (median)', 'ratio to a tick'],
                 rows)


if __name__ == '__main__':
    print(command_rows())
