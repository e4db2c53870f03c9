"""
A separate process that floods one cmd_vel with Twists back to back.

``python flood.py TOPIC COUNT SEED``: waits for a subscriber, publishes COUNT Twists as fast as
one rclpy publisher can (30 % of the fields NaN, +-inf or +-1e308), then prints a JSON line:
{"sent": COUNT, "start": wall ns, "end": wall ns}.
"""

import json
import math
import random
import sys
import time

BAD = [math.nan, math.inf, -math.inf, 1e308, -1e308]


def main(topic, count, seed):
    """Publish ``count`` Twists on ``topic`` back to back; print what was sent and when."""
    import rclpy
    from geometry_msgs.msg import Twist
    rng = random.Random(seed)
    rclpy.init()
    node = rclpy.create_node('flood')
    pub = node.create_publisher(Twist, topic, 10)
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline and not pub.get_subscription_count():
        time.sleep(0.01)
    messages = []
    for _ in range(count):
        msg = Twist()
        values = [rng.choice(BAD) if rng.random() < 0.3 else rng.uniform(-1.0, 1.0)
                  for _ in range(6)]
        (msg.linear.x, msg.linear.y, msg.linear.z,
         msg.angular.x, msg.angular.y, msg.angular.z) = values
        messages.append(msg)
    start = time.time_ns()
    for msg in messages:
        pub.publish(msg)
    end = time.time_ns()
    print(json.dumps({'sent': count, 'start': start, 'end': end}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
